//! `taut run --dry-run`: the runner over the simulated plant from the command line writes
//! the telemetry CSV with `taut sim`'s columns, the supervisor trace, the fault log and the
//! summary; wrong arguments fail with a message naming what is wrong. No network.

mod common;

use common::{stdout_stderr, taut};
use std::path::{Path, PathBuf};

fn out_dir(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("taut-run-{name}-{}", std::process::id()))
}

#[test]
fn dry_run_writes_the_csv_with_the_simulator_columns() {
    let out = out_dir("dry");
    let out_s = out.display().to_string();
    let o = taut(&[
        "run",
        "paper-config1",
        "--dry-run",
        "--trajectory",
        "scenarios/config1-circle-s1.toml",
        "--duration",
        "3",
        "--no-plots",
        "--out",
        &out_s,
    ]);
    let (stdout, stderr) = stdout_stderr(&o);
    assert!(o.status.success(), "taut run failed:\n{stdout}\n{stderr}");
    assert!(stdout.contains("drives enabled (Running)"), "{stdout}");
    assert!(stdout.contains("faults (0)"), "{stdout}");
    assert!(stdout.contains("| config1-circle-s1 |"), "{stdout}");

    let csv = std::fs::read_to_string(out.join("config1-circle-s1-dry-run.csv")).expect("csv");
    let mut lines = csv.lines();
    let header = lines.next().expect("header");
    // taut sim's columns for paper-config1 (n = 3: x, z, beta; m = 4 cables).
    let mut expected = vec!["t".to_string()];
    for suffix in ["true", "desired", "estimated"] {
        for c in ["x", "z", "beta"] {
            expected.push(format!("{c}_{suffix}"));
        }
    }
    for prefix in ["tension", "u_s", "measured", "speed"] {
        for c in ["1", "2", "3", "4"] {
            expected.push(format!("{prefix}_{c}"));
        }
    }
    for prefix in ["wrench", "push", "td_hat"] {
        for c in ["x", "z", "beta"] {
            expected.push(format!("{prefix}_{c}"));
        }
    }
    for prefix in ["encoder", "encoder_zero"] {
        for c in ["1", "2", "3", "4"] {
            expected.push(format!("{prefix}_{c}"));
        }
    }
    expected.push("status".to_string());
    assert_eq!(header, expected.join(","));
    let rows: Vec<&str> = lines.collect();
    // 3 s of trajectory at 1 ms after the enable sequence, then the drives brought down.
    assert!(
        rows.len() >= 3000 && rows.len() < 3000 + 500,
        "{} rows",
        rows.len()
    );
    for row in &rows {
        let cells: Vec<&str> = row.split(',').collect();
        assert_eq!(cells.len(), expected.len(), "{row}");
        assert!(
            cells.iter().all(|c| !c.is_empty()),
            "the dry run has a truth: {row}"
        );
        assert_eq!(cells.last(), Some(&"ok"), "{row}");
    }
    let last_t: f64 = rows
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(last_t > 3.0, "ran for 3 s of trajectory: {last_t}");

    let trace = std::fs::read_to_string(out.join("config1-circle-s1-dry-run-supervisor.csv"))
        .expect("supervisor trace");
    assert!(trace.starts_with("t,phase,wkc_expected,wkc,cycle_ns,late_ns,statusword_1"));
    assert!(trace.lines().nth(1).unwrap().contains(",starting,"));
    assert!(trace.contains(",running,"));
    let faults = std::fs::read_to_string(out.join("config1-circle-s1-dry-run-faults.csv"))
        .expect("fault log");
    assert_eq!(faults.lines().count(), 1, "no fault: {faults}");
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("config1-circle-s1-dry-run-summary.json"))
            .expect("summary"),
    )
    .expect("json");
    assert_eq!(summary["robot"], "paper-config1");
    assert_eq!(summary["has_truth"], true);
    assert!(summary["metrics"]["errors"][0]["max_abs"].as_f64().unwrap() < 2.0);
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_waypoint_csv_runs_for_its_own_duration() {
    let out = out_dir("csv");
    std::fs::create_dir_all(&out).unwrap();
    let csv = out.join("nudge.csv");
    // Home of paper-config1 is (0, 610) mm; move 10 mm right and back.
    std::fs::write(&csv, "t,x,z\n1.0,10,610\n2.0,0,610\n").unwrap();
    let out_s = out.display().to_string();
    let csv_s = csv.display().to_string();
    let o = taut(&[
        "run",
        "paper-config1",
        "--dry-run",
        "--trajectory",
        &csv_s,
        "--length-unit",
        "mm",
        "--no-plots",
        "--out",
        &out_s,
    ]);
    let (stdout, stderr) = stdout_stderr(&o);
    assert!(o.status.success(), "taut run failed:\n{stdout}\n{stderr}");
    let log = std::fs::read_to_string(out.join("nudge-dry-run.csv")).expect("csv");
    // 2 s of waypoints + 1 s settling.
    let rows = log.lines().count() - 1;
    assert!((3000..3500).contains(&rows), "{rows} rows");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn wrong_arguments_fail_with_a_clear_message() {
    let cases: [(&[&str], &str); 5] = [
        (&["run", "paper-config1", "--dry-run"], "--trajectory"),
        (&["run", "no-such-robot", "--dry-run"], "no-such-robot"),
        (
            &[
                "run",
                "paper-config2",
                "--dry-run",
                "--trajectory",
                "scenarios/config1-circle-s1.toml",
            ],
            "is for robot `paper-config1`",
        ),
        (
            &[
                "run",
                "paper-config1",
                "--dry-run",
                "--trajectory",
                "scenarios/config1-circle-s1.toml",
                "--duration",
                "0",
            ],
            "--duration",
        ),
        (
            &[
                "run",
                "paper-config1",
                "--dry-run",
                "--trajectory",
                "scenarios/config1-circle-s1.toml",
                "--duration",
                "1e9",
            ],
            "would exceed 2 GiB",
        ),
    ];
    for (args, needle) in cases {
        let o = taut(args);
        let (_, stderr) = stdout_stderr(&o);
        assert!(!o.status.success(), "{args:?} succeeded");
        assert!(
            stderr.contains(needle) && stderr.starts_with("error: "),
            "{args:?}: {stderr}"
        );
    }
}

/// A scenario with u_min = 0 (the paper's scenario 2) cannot run supervised: the
/// supervisor's slack check needs u_min > 0. `taut run` says so and what to do, with the
/// input-error exit code 2.
#[test]
fn a_scenario_with_u_min_0_is_refused_as_input_with_what_to_do() {
    let o = taut(&[
        "run",
        "paper-config1",
        "--dry-run",
        "--trajectory",
        "scenarios/config1-circle-s2.toml",
    ]);
    let (_, stderr) = stdout_stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    for needle in ["u in [0, 120] N", "u_min > 0", "[limits]", "taut sim"] {
        assert!(stderr.contains(needle), "{needle:?} not in: {stderr}");
    }
}

/// The hardware path refuses a hardware file that does not exist, naming it (before any
/// network access).
#[test]
fn hardware_run_names_a_missing_hardware_file() {
    let missing = Path::new("robots/hardware/no-such.hardware.toml");
    let o = taut(&[
        "run",
        "paper-config1",
        "--trajectory",
        "scenarios/config1-circle-s1.toml",
        "--hardware",
        missing.to_str().unwrap(),
        "--iface",
        "does-not-exist0",
    ]);
    let (_, stderr) = stdout_stderr(&o);
    assert!(!o.status.success());
    assert!(stderr.contains("no-such.hardware.toml"), "{stderr}");
}

/// A network interface that does not exist: the error names it and says why (no such
/// interface as root, `CAP_NET_RAW` without the capability). No frame is sent.
#[test]
fn hardware_run_names_a_missing_interface_or_the_missing_capability() {
    let o = taut(&[
        "run",
        "paper-config1",
        "--trajectory",
        "scenarios/config1-circle-s1.toml",
        "--iface",
        "taut-no-such0",
        "--out",
        &out_dir("iface").display().to_string(),
    ]);
    let (_, stderr) = stdout_stderr(&o);
    assert!(!o.status.success());
    assert!(
        stderr.contains("`taut-no-such0`")
            && (stderr.contains("no such interface") || stderr.contains("CAP_NET_RAW")),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(out_dir("iface"));
}
