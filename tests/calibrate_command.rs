//! `taut calibrate` end to end on one shared simulated run of configuration 1 with A4
//! moved: `plan` writes a scenario that loads and is feasible; the estimate as JSON in the
//! issue's format; `--write` keeps every comment and changes only A4's line; refusals
//! (no motion, every anchor free without a convention) and bad logs (missing columns, a
//! NaN row, another robot's log) are clear errors with their own exit codes.

mod calibrate_common;
mod common;

use calibrate_common::{planned, robots, simulate};
use common::taut;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// A4 of the plant, moved from the description's (549.5, 0, 0) mm.
const A4_OFFSET: [f64; 3] = [0.012, 0.0, -0.017];

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("taut-calib-cmd-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// The CSV log of the calibration tour of configuration 1 with A4 moved, made once.
fn log() -> &'static Path {
    static LOG: OnceLock<PathBuf> = OnceLock::new();
    LOG.get_or_init(|| {
        let (robot, _, scenario) = planned("paper-config1.toml", &[3], "cmd", |_| {});
        let mut offsets = vec![[0.0; 3]; robot.m()];
        offsets[3] = A4_OFFSET;
        let run = simulate(&scenario, &offsets, 7, None);
        let path = dir().join("config1-a4.csv");
        taut_sim::write_csv(&run.result.log, &path).expect("csv");
        path
    })
}

fn config1() -> String {
    robots().join("paper-config1.toml").display().to_string()
}

#[test]
fn plan_writes_a_robust_mode_scenario_that_loads_and_is_feasible() {
    let out = dir().join("plan").join("config1-a4.toml");
    let o = taut(&[
        "calibrate",
        "plan",
        &config1(),
        "--free",
        "4",
        "--out",
        &out.display().to_string(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(stdout.contains("8 dwell poses"), "{stdout}");
    let text = std::fs::read_to_string(&out).expect("scenario written");
    assert!(text.contains("mode = \"robust\""), "{text}");
    let scenario = taut_sim::scenario::Scenario::load(&out).expect("the scenario loads");
    taut_sim::trajectory::check_feasible(
        &scenario.trajectory,
        &scenario.robot,
        scenario.limits,
        0.01,
    )
    .expect("the tour is wrench-feasible for the description");
    assert!(out.with_file_name("config1-a4-waypoints.csv").exists());
}

#[test]
fn calibrate_prints_the_issue_json_and_writes_a_corrected_description_keeping_comments() {
    let new = dir().join("paper-config1-calibrated.toml");
    let o = taut(&[
        "calibrate",
        &config1(),
        "--log",
        &log().display().to_string(),
        "--free",
        "4",
        "--json",
        "--write",
        &new.display().to_string(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_str(&stdout).expect("JSON");
    let anchors = v["anchors"].as_array().expect("anchors");
    assert_eq!(anchors.len(), 1);
    assert_eq!(anchors[0]["cable"], "4");
    assert_eq!(anchors[0]["unit"], "m");
    let est: Vec<f64> = anchors[0]["estimate"]
        .as_array()
        .expect("estimate")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect();
    let truth = [0.5495 + A4_OFFSET[0], 0.0, A4_OFFSET[2]];
    for k in 0..3 {
        assert!(
            (est[k] - truth[k]).abs() < 0.5e-3,
            "A4[{k}] = {} vs {}",
            est[k],
            truth[k]
        );
    }
    assert_eq!(anchors[0]["sigma"].as_array().map(Vec::len), Some(3));
    assert_eq!(v["encoder_offsets"].as_array().map(Vec::len), Some(4));
    assert!(v["residual_rms"].as_f64().expect("rms") < 0.05e-3);
    assert!(
        v.get("ea").is_none(),
        "EA estimated without --estimate-ea: {stdout}"
    );
    assert!(!v["parameters"].to_string().contains("\"EA\""), "{stdout}");

    // The corrected description: loads, has the new A4, and differs from the original
    // on A4's anchor line only (comments and layout kept), with the length-drift check
    // appended (the fit explains the spans to 0.1 mm: a calibrated description).
    let old = std::fs::read_to_string(robots().join("paper-config1.toml")).expect("old");
    let text = std::fs::read_to_string(&new).expect("written");
    let robot = taut_model::load(&new).expect("the corrected description loads");
    for k in [0, 2] {
        assert!((robot.cables[3].anchor[k] - truth[k]).abs() < 0.5e-3);
    }
    assert!(
        v["residual_max"].as_f64().expect("max") <= 0.1e-3,
        "{stdout}"
    );
    assert_eq!(robot.length_drift, Some(0.3e-3));
    assert!(
        text.contains("\n[supervision]\n# Written by `taut calibrate`"),
        "{text}"
    );
    assert!(
        text.trim_end().ends_with("length_drift = 0.3   # mm"),
        "{text}"
    );
    let text = before_the_supervision_table(&text);
    assert_eq!(old.lines().count(), text.lines().count());
    let changed: Vec<(&str, &str)> = old
        .lines()
        .zip(text.lines())
        .filter(|(a, b)| a != b)
        .collect();
    assert_eq!(changed.len(), 1, "{changed:?}");
    assert!(
        changed[0].1.starts_with("anchor = [") && changed[0].1.ends_with("# A4"),
        "{changed:?}"
    );
}

#[test]
fn estimate_ea_prints_the_ea_entry_and_writes_the_axial_stiffness() {
    // The shared log's plant has the description's EA (20 000 N).
    let new = dir().join("paper-config1-calibrated-ea.toml");
    let args = |json: bool| {
        let mut a = vec![
            "calibrate".to_string(),
            config1(),
            "--log".into(),
            log().display().to_string(),
            "--free".into(),
            "4".into(),
            "--estimate-ea".into(),
        ];
        if json {
            a.extend(["--json".into(), "--write".into(), new.display().to_string()]);
        }
        a
    };
    let run = |a: Vec<String>| {
        let o = Command::new(env!("CARGO_BIN_EXE_taut"))
            .args(&a)
            .output()
            .expect("taut runs");
        let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
        assert!(
            o.status.success(),
            "{stdout}{}",
            String::from_utf8_lossy(&o.stderr)
        );
        stdout
    };
    let stdout = run(args(true));
    let v: serde_json::Value = serde_json::from_str(&stdout).expect("JSON");
    let ea = &v["ea"];
    assert_eq!(ea["unit"], "N", "{stdout}");
    assert_eq!(ea["described"].as_f64(), Some(20_000.0));
    let (est, sigma) = (
        ea["estimate"].as_f64().expect("estimate"),
        ea["sigma"].as_f64().expect("sigma"),
    );
    eprintln!("--estimate-ea on the shared log (plant EA 20000 N): EA {est:.1} ± {sigma:.1} N");
    assert!((est / 20_000.0 - 1.0).abs() < 0.002, "EA {est} ± {sigma} N");
    assert!(
        sigma > 0.0 && (est - 20_000.0).abs() <= 3.0 * sigma,
        "EA {est} ± {sigma} N"
    );
    assert_eq!(
        v["parameters"]
            .as_array()
            .and_then(|p| p.last())
            .and_then(|p| p.as_str()),
        Some("EA")
    );
    let a4 = &v["anchors"][0]["estimate"];
    let truth = [0.5495 + A4_OFFSET[0], 0.0, A4_OFFSET[2]];
    for k in [0, 2] {
        let e = a4[k].as_f64().expect("number");
        assert!((e - truth[k]).abs() < 0.5e-3, "A4[{k}] = {e}");
    }

    // --write: A4's line and the axial stiffness's line change, nothing else.
    let old = std::fs::read_to_string(robots().join("paper-config1.toml")).expect("old");
    let text = std::fs::read_to_string(&new).expect("written");
    let robot = taut_model::load(&new).expect("the corrected description loads");
    assert!(
        (robot.cable_stiffness - est.round()).abs() < 1e-9,
        "{}",
        robot.cable_stiffness
    );
    assert_eq!(robot.length_drift, Some(0.3e-3));
    let text = before_the_supervision_table(&text);
    let changed: Vec<(&str, &str)> = old
        .lines()
        .zip(text.lines())
        .filter(|(a, b)| a != b)
        .collect();
    assert_eq!(old.lines().count(), text.lines().count());
    assert_eq!(changed.len(), 2, "{changed:?}");
    assert!(changed[0].1.starts_with("anchor = ["), "{changed:?}");
    assert!(
        changed[1].1.starts_with("axial_stiffness = "),
        "{changed:?}"
    );

    // The text output reports it beside the description's value.
    let stdout = run(args(false));
    assert!(stdout.contains("axial stiffness EA:"), "{stdout}");
    assert!(stdout.contains("(described 20000 N"), "{stdout}");
}

#[test]
fn a_run_without_motion_is_refused_as_not_identifiable() {
    let path = dir().join("hold.toml");
    std::fs::write(
        &path,
        format!(
            "robot = \"{}\"\nduration = 3.0\n[trajectory]\nshape = \"hold\"\n[controller]\nmode = \"robust\"\n",
            config1()
        ),
    )
    .expect("scenario");
    let run = simulate(&path, &[[0.0; 3]; 4], 3, None);
    let csv = dir().join("hold.csv");
    taut_sim::write_csv(&run.result.log, &csv).expect("csv");
    let o = taut(&[
        "calibrate",
        &config1(),
        "--log",
        &csv.display().to_string(),
        "--free",
        "4",
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{stderr}");
    assert!(stderr.contains("not identifiable"), "{stderr}");
}

#[test]
fn every_anchor_free_without_a_convention_is_refused_naming_the_frame() {
    let o = taut(&[
        "calibrate",
        &config1(),
        "--log",
        &log().display().to_string(),
        "--frame",
        "none",
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{stderr}");
    assert!(stderr.contains("not identifiable"), "{stderr}");
    assert!(
        stderr.contains("A1.x") || stderr.contains("A1.z"),
        "{stderr}"
    );
}

/// The shared log with `edit` applied to its lines.
fn edited(name: &str, edit: impl Fn(usize, &str) -> Option<String>) -> String {
    let text = std::fs::read_to_string(log()).expect("log");
    let out: Vec<String> = text
        .lines()
        .enumerate()
        .filter_map(|(k, l)| edit(k, l))
        .collect();
    let path = dir().join(name);
    std::fs::write(&path, out.join("\n")).expect("write");
    path.display().to_string()
}

#[test]
fn a_log_without_the_raw_sensor_columns_names_the_missing_column() {
    let text = std::fs::read_to_string(log()).expect("log");
    let header: Vec<&str> = text.lines().next().expect("header").split(',').collect();
    let drop = header
        .iter()
        .position(|h| *h == "encoder_4")
        .expect("encoder_4 logged");
    let path = edited("missing.csv", |_, l| {
        Some(
            l.split(',')
                .enumerate()
                .filter(|(k, _)| *k != drop)
                .map(|(_, f)| f)
                .collect::<Vec<_>>()
                .join(","),
        )
    });
    let o = taut(&["calibrate", &config1(), "--log", &path, "--free", "4"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("no column `encoder_4`"), "{stderr}");
}

#[test]
fn a_nan_row_is_an_error_naming_line_and_column() {
    let text = std::fs::read_to_string(log()).expect("log");
    let header: Vec<&str> = text.lines().next().expect("header").split(',').collect();
    let column = header
        .iter()
        .position(|h| *h == "encoder_4")
        .expect("encoder_4 logged");
    let path = edited("nan.csv", |k, l| {
        if k == 500 {
            let mut f: Vec<&str> = l.split(',').collect();
            f[column] = "NaN";
            Some(f.join(","))
        } else {
            Some(l.to_string())
        }
    });
    let o = taut(&["calibrate", &config1(), "--log", &path, "--free", "4"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains(":501: column `encoder_4`: `NaN` is not a finite number"),
        "{stderr}"
    );
}

#[test]
fn another_robots_log_is_recognised() {
    let path = log().display().to_string();
    for (robot, says) in [
        ("paper-config2.toml", "another robot"),
        ("spatial-cube8.toml", "another robot"),
    ] {
        let o = taut(&[
            "calibrate",
            &robots().join(robot).display().to_string(),
            "--log",
            &path,
        ]);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{robot}: {stderr}");
        assert!(stderr.contains(says), "{robot}: {stderr}");
    }
}

#[test]
fn a_taut_run_dry_run_log_carries_the_raw_sensors_and_calibrates() {
    let (_, _, scenario) = planned("paper-config1.toml", &[3], "cmd-run", |_| {});
    let text = std::fs::read_to_string(&scenario).expect("scenario");
    let text = text
        .replace("# [plant]", "[plant]")
        .replace(
            "# anchor_offsets = [[0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0]]",
            "anchor_offsets = [[0, 0, 0], [0, 0, 0], [0, 0, 0], [-0.010, 0, 0.014]]",
        )
        .replace("# encoder_zero", "encoder_zero");
    assert!(text.contains("[-0.010, 0, 0.014]"), "{text}");
    std::fs::write(&scenario, text).expect("write");
    let out = dir().join("run-out");
    let o = taut(&[
        "run",
        "paper-config1",
        "--dry-run",
        "--trajectory",
        &scenario.display().to_string(),
        "--out",
        &out.display().to_string(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let log = out.join("tour-dry-run.csv");
    let o = taut(&[
        "calibrate",
        &config1(),
        "--log",
        &log.display().to_string(),
        "--free",
        "4",
        "--json",
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_str(&stdout).expect("JSON");
    let est = &v["anchors"][0]["estimate"];
    let (x, z) = (est[0].as_f64().expect("x"), est[2].as_f64().expect("z"));
    assert!(
        (x - 0.5395).abs() < 0.5e-3 && (z - 0.014).abs() < 0.5e-3,
        "A4 = ({x}, {z})"
    );
}

/// The written description without the `[supervision]` table `--write` appends (a
/// calibrated description's length-drift check): what must equal the original line for
/// line but for the estimated numbers.
fn before_the_supervision_table(text: &str) -> String {
    let kept = text
        .split("\n\n[supervision]\n")
        .next()
        .expect("before the appended table");
    format!("{kept}\n")
}
