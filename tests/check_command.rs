//! `taut check` on every robot in `robots/`: it validates, writes the workspace picture and
//! the JSON summary, and the numbers in them are the robot's.

use std::path::{Path, PathBuf};
use std::process::Command;

fn robots() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("robots/ exists")
        .map(|e| e.expect("readable entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
}

fn run_check(robot: &Path, out: &Path) -> serde_json::Value {
    let output = Command::new(env!("CARGO_BIN_EXE_taut"))
        .args(["check", "--json", "--resolution", "80", "--out"])
        .arg(out)
        .arg(robot)
        .output()
        .expect("taut runs");
    assert!(
        output.status.success(),
        "taut check {} failed: {}",
        robot.display(),
        String::from_utf8_lossy(&output.stderr)
    );
    serde_json::from_slice(&output.stdout).expect("stdout is the JSON summary")
}

#[test]
fn check_writes_picture_and_json_for_every_robot() {
    let out = std::env::temp_dir().join(format!("taut-check-{}", std::process::id()));
    let files = robots();
    assert!(
        files.len() >= 3,
        "the paper robots and a spatial robot are described"
    );
    for robot in &files {
        let summary = run_check(robot, &out);
        let name = summary["name"].as_str().expect("name").to_string();
        let svg = std::fs::read_to_string(out.join(format!("{name}-workspace.svg")))
            .expect("picture written");
        assert!(svg.contains("<svg") && svg.contains("wrench-feasible workspace"));
        let json: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join(format!("{name}-check.json"))).expect("json written"),
        )
        .expect("json file parses");
        assert_eq!(json, summary, "the file holds what stdout printed");
        let n = summary["n"].as_u64().unwrap();
        let m = summary["m"].as_u64().unwrap();
        assert_eq!(summary["redundancy"].as_u64().unwrap(), m - n);
        assert_eq!(
            summary["home_status"], "solved",
            "{name}: home is wrench-feasible"
        );
        let tensions = summary["home_tensions_n"].as_array().unwrap();
        assert_eq!(tensions.len() as u64, m);
        let (lo, hi) = (
            summary["u_min_n"].as_f64().unwrap(),
            summary["u_max_n"].as_f64().unwrap(),
        );
        for t in tensions {
            let t = t.as_f64().unwrap();
            assert!(
                t >= lo - 1e-6 && t <= hi + 1e-6,
                "{name}: tension {t} in [{lo}, {hi}]"
            );
        }
        assert!(summary["workspace"]["feasible_fraction"].as_f64().unwrap() > 0.0);
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn check_reports_the_narrow_band_of_configuration_1() {
    let out = std::env::temp_dir().join(format!("taut-check-c1-{}", std::process::id()));
    let robot = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/paper-config1.toml");
    let summary = run_check(&robot, &out);
    // At pitch 0 with [15, 120] N only a band around x = 0 holds the body.
    let width = summary["workspace"]["width_at_home_z_m"].as_f64().unwrap();
    assert!(width > 0.02 && width < 0.2, "band width {width} m");
    // Static tensions at the centre: the upper cables carry the weight, the lower ones sit
    // at u_min.
    let t: Vec<f64> = summary["home_tensions_n"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!(
        (t[2] - 15.0).abs() < 1e-6 && (t[3] - 15.0).abs() < 1e-6,
        "{t:?}"
    );
    assert!((t[0] - t[1]).abs() < 1e-6 && t[0] > 15.0, "{t:?}");
    let _ = std::fs::remove_dir_all(&out);
}

/// `taut check` reports the robust mode's compliance and the stiffest contact its damping
/// holds (the rule of `taut_model::description::contact_damping_ratio`), and a
/// description's `contact_stiffness` raises it to what it names.
#[test]
fn check_reports_the_compliance_and_the_contact_its_damping_holds() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::temp_dir().join(format!("taut-check-contact-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let base = std::fs::read_to_string(root.join("robots/paper-config1.toml")).unwrap();
    let path = dir.join("paper-config1.toml");
    std::fs::write(
        &path,
        format!("{base}\n[compliance]\nstiffness = [0.5, 2, 25]\ncontact_stiffness = [10, 0, 0]\n"),
    )
    .unwrap();
    let s = run_check(&path, &dir.join("out"));
    let c = s["compliance"].as_array().expect("compliance");
    assert_eq!(c.len(), 3);
    assert_eq!(
        (c[0]["coordinate"].as_str(), c[0]["unit"].as_str()),
        (Some("x"), Some("N/mm"))
    );
    let num = |v: &serde_json::Value| v.as_f64().expect("number");
    assert!((num(&c[0]["stiffness"]) - 0.5).abs() < 1e-12);
    assert!((num(&c[0]["contact_held"]) - 10.0).abs() < 1e-9, "{c:?}");
    assert!((num(&c[1]["damping_ratio"]) - 1.0).abs() < 1e-12);
    assert!(
        (num(&c[1]["contact_held"]) - 2.0 * (1.0 / 0.49 - 1.0)).abs() < 1e-9,
        "{c:?}"
    );
    assert_eq!(c[2]["unit"].as_str(), Some("N·m/rad"));
    // The tracking bandwidth follows the stiffness (`tracking_bandwidth`): x at its floor
    // (√(K/m) = 8 rad/s at 0.5 N/mm), z at √(K/m), the pitch at 3 rad/s, below its own.
    assert!((num(&c[0]["bandwidth"]) - 10.0).abs() < 1e-12, "{c:?}");
    assert!((num(&c[0]["own_frequency"]) - (500.0f64 / 7.8).sqrt()).abs() < 1e-9);
    assert!((num(&c[1]["bandwidth"]) - (2000.0f64 / 7.8).sqrt()).abs() < 1e-9);
    assert!((num(&c[2]["bandwidth"]) - 3.0).abs() < 1e-12);
    assert!(num(&c[2]["own_frequency"]) > 15.0, "{c:?}");
    // The text says the same.
    let output = Command::new(env!("CARGO_BIN_EXE_taut"))
        .args(["check", "--resolution", "40", "--out"])
        .arg(dir.join("out"))
        .arg(&path)
        .output()
        .expect("taut runs");
    let text = String::from_utf8_lossy(&output.stdout);
    assert!(
        text.contains("compliance x 0.500 N/mm ζ 3.21 ω 10.0 rad/s (contact ≤ 10.000 N/mm)"),
        "{text}"
    );
    assert!(text.contains("ζ 1.00 ω 3.0* rad/s"), "{text}");
}

/// `taut check` reports the largest push per coordinate the cables hold at home, at rest
/// (`taut_model::capacity`): on the paper's configuration 1 a 20 N push through the centre
/// of mass is held, but less than 1 N·m of pitch — a 20 N push 50 mm off centre is not —
/// and at rest it holds its weight only within about ±1.1° of pitch.
#[test]
fn check_reports_the_push_the_cables_hold_at_home() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::temp_dir().join(format!("taut-check-push-{}", std::process::id()));
    let s = run_check(&root.join("robots/paper-config1.toml"), &dir.join("out"));
    let p = s["push_capacity"].as_array().expect("push_capacity");
    let num = |v: &serde_json::Value| v.as_f64().expect("number");
    assert_eq!(p.len(), 3);
    assert_eq!(
        (p[0]["coordinate"].as_str(), p[0]["unit"].as_str()),
        (Some("x"), Some("N"))
    );
    assert!(
        num(&p[0]["positive"]) > 20.0 && num(&p[0]["negative"]) > 20.0,
        "{p:?}"
    );
    // Up, the top cables may unload to u_min; down, they reach u_max first.
    assert!(num(&p[1]["positive"]) > num(&p[1]["negative"]), "{p:?}");
    assert_eq!(p[2]["unit"].as_str(), Some("N·m"));
    let beta = num(&p[2]["positive"]);
    assert!(beta > 0.5 && beta < 1.0, "{p:?}");
    // And the pitch it holds its weight at: about ±1.1°.
    let t = s["tilt_range"].as_array().expect("tilt_range");
    assert_eq!(t.len(), 1);
    assert_eq!(t[0]["coordinate"].as_str(), Some("beta"));
    let (lo, hi) = (num(&t[0]["below_deg"]), num(&t[0]["above_deg"]));
    assert!(lo < -1.0 && lo > -1.3 && hi > 1.0 && hi < 1.3, "{t:?}");
    let output = Command::new(env!("CARGO_BIN_EXE_taut"))
        .args(["check", "--resolution", "40", "--out"])
        .arg(dir.join("out"))
        .arg(root.join("robots/paper-config1.toml"))
        .output()
        .expect("taut runs");
    let text = String::from_utf8_lossy(&output.stdout);
    assert!(
        text.contains(&format!("beta −{beta:.2}…+{beta:.2} N·m")),
        "{text}"
    );
    assert!(
        text.contains(&format!("tilt       beta {lo:+.2}…{hi:+.2}°")),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
