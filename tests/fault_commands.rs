//! Fault scenarios from the command line: `taut sim` runs a scenario with `[[fault]]`
//! supervised and prints the supervisor's account (the stop cause, the reaction), its JSON
//! summary carries it; `taut run --dry-run` injects the same fault and logs it; a wrong
//! `[[fault]]` entry exits 2 with file, line and field.

mod common;

use common::{stdout_stderr, taut};
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn out_dir(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("taut-faults-{name}-{}", std::process::id()))
}

#[test]
fn taut_sim_runs_a_fault_scenario_supervised_and_says_what_stopped_it() {
    let out = out_dir("sim");
    let out_s = out.display().to_string();
    let o = taut(&[
        "sim",
        "scenarios/faults/load-cell-spike.toml",
        "--out",
        &out_s,
        "--no-plots",
    ]);
    let (stdout, stderr) = stdout_stderr(&o);
    assert!(o.status.success(), "{stdout}\n{stderr}");
    assert!(
        stdout.contains("supervised: stopped by the supervisor"),
        "{stdout}"
    );
    assert!(
        stdout.contains("injected: load_cell_spike on cable 3 at 5.000 s, value 1500 N"),
        "{stdout}"
    );
    assert!(
        stdout.contains("stop cause: t = 5.0000 s: ForceStep (cable 3)"),
        "{stdout}"
    );
    assert!(
        stdout.contains("reaction: hold 2 ms after the fault"),
        "{stdout}"
    );
    let json = std::fs::read_to_string(out.join("sim-summary.json")).expect("summary");
    let v: serde_json::Value = serde_json::from_str(&json).expect("json");
    let s = &v[0]["supervision"];
    assert!(
        s["stop_cause"]
            .as_str()
            .is_some_and(|c| c.contains("ForceStep")),
        "{s}"
    );
    assert_eq!(
        s["reaction"]["latency"].as_f64().map(|l| (l * 1e3).round()),
        Some(2.0)
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn taut_run_dry_run_injects_the_fault_and_logs_it() {
    let out = out_dir("run");
    let out_s = out.display().to_string();
    let o = taut(&[
        "run",
        "paper-config1",
        "--dry-run",
        "--trajectory",
        "scenarios/faults/drive-sign.toml",
        "--out",
        &out_s,
    ]);
    let (stdout, stderr) = stdout_stderr(&o);
    // The run ended on a fault: not a success, but the summary and the fault log are out.
    assert!(!o.status.success(), "{stdout}\n{stderr}");
    assert!(stdout.contains("DriveResponse (cable 2)"), "{stdout}");
    let faults = std::fs::read_dir(&out)
        .expect("out")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| p.to_string_lossy().ends_with("-faults.csv"))
        .expect("fault log");
    let log = std::fs::read_to_string(faults).expect("fault log");
    assert!(
        log.lines()
            .nth(1)
            .is_some_and(|l| l.contains("DriveResponse")),
        "{log}"
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_wrong_fault_entry_exits_2_with_its_place() {
    let dir = out_dir("bad");
    std::fs::create_dir_all(&dir).expect("dir");
    let file = dir.join("bad-fault.toml");
    let robot = root().join("robots/paper-config1.toml");
    std::fs::write(
        &file,
        format!(
            "robot = \"{}\"\nduration = 5.0\n[trajectory]\nshape = \"hold\"\n[[fault]]\nkind = \"load_cell_gain\"\nstart = 1.0\ncable = \"9\"\nvalue = 0.5\n",
            robot.display()
        ),
    )
    .expect("write");
    let out_s = dir.join("out").display().to_string();
    let o = taut(&["sim", &file.display().to_string(), "--out", &out_s]);
    let (stdout, stderr) = stdout_stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{stdout}\n{stderr}");
    assert!(
        stderr.contains("bad-fault.toml:8:9: fault[0].cable: no cable named `9`"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_load_cell_wrong_from_power_on_is_stopped_at_enable_with_a_hint() {
    // scenarios/faults/load-cell-gain.toml with its fault at t = 0: load cell 2 reads half
    // from power-on.
    let dir = out_dir("enable");
    std::fs::create_dir_all(&dir).expect("dir");
    let text = std::fs::read_to_string(root().join("scenarios/faults/load-cell-gain.toml"))
        .expect("scenario");
    let robot = root().join("robots/paper-config1.toml");
    let text = text
        .replace(
            "robot = \"../../robots/paper-config1.toml\"",
            &format!("robot = \"{}\"", robot.display()),
        )
        .replace("start = 5.0", "start = 0.0");
    assert!(text.contains("start = 0.0"), "{text}");
    let file = dir.join("gain-from-power-on.toml");
    std::fs::write(&file, text).expect("write");
    let out_s = dir.join("out").display().to_string();
    let o = taut(&[
        "run",
        "paper-config1",
        "--dry-run",
        "--trajectory",
        &file.display().to_string(),
        "--out",
        &out_s,
    ]);
    let (stdout, stderr) = stdout_stderr(&o);
    assert!(!o.status.success(), "{stdout}\n{stderr}");
    let all = format!("{stdout}\n{stderr}");
    assert!(all.contains("LoadCellImplausible"), "{all}");
    assert!(all.contains("at_enable: true"), "{all}");
    assert!(
        all.contains("at enable the load cells' resultant disagrees with the description's weight"),
        "{all}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
