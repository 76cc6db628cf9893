//! Issue #14, "Results": nothing lost, nothing that looks complete when it is not. Output
//! files are written atomically (temporary file, then rename), `sim-summary.json` last;
//! a run interrupted by SIGINT leaves no earlier summary listing files as complete;
//! scenarios of the same file name in different folders write different files; and
//! `taut run` prints its summary and fault log when its files cannot be written.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("taut-out-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn hold_scenario(seconds: f64) -> String {
    format!(
        "robot = \"{}\"\nduration = {seconds}\n[trajectory]\nshape = \"hold\"\n",
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("robots/paper-config1.toml")
            .display()
    )
}

/// Every CSV in `dir` is whole: a header, rows with as many fields, a final newline.
fn assert_csvs_complete(dir: &Path) -> usize {
    let mut count = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "csv") {
            continue;
        }
        count += 1;
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.ends_with('\n'), "{} is cut", path.display());
        let mut lines = text.lines();
        let fields = lines.next().unwrap().split(',').count();
        for (k, line) in lines.enumerate() {
            assert_eq!(
                line.split(',').count(),
                fields,
                "{} row {k} is cut",
                path.display()
            );
        }
    }
    count
}

#[test]
fn scenarios_of_the_same_file_name_in_different_folders_write_different_files() {
    let dir = temp_dir("same-name");
    for folder in ["a", "b"] {
        std::fs::create_dir_all(dir.join(folder)).unwrap();
        std::fs::write(dir.join(folder).join("x.toml"), hold_scenario(0.3)).unwrap();
    }
    let out = dir.join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_taut"))
        .args(["sim", "--no-plots", "--out"])
        .arg(&out)
        .arg(dir.join("a/x.toml"))
        .arg(dir.join("b/x.toml"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The paper robot runs the paper mode by default, so each scenario also runs in the
    // robust mode (`-robust`).
    for name in ["a-x.csv", "b-x.csv", "a-x-robust.csv", "b-x-robust.csv"] {
        assert!(out.join(name).is_file(), "{name} written");
    }
    assert!(!out.join("x.csv").exists(), "no shared file");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sim-summary.json")).unwrap())
            .unwrap();
    let csvs: Vec<&str> = summary
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["csv"].as_str().unwrap())
        .collect();
    assert_eq!(csvs.len(), 4, "{csvs:?}");
    let mut distinct = csvs.clone();
    distinct.sort();
    distinct.dedup();
    assert_eq!(distinct.len(), 4, "{csvs:?}");
    for csv in csvs {
        assert!(
            Path::new(csv).is_file(),
            "the summary names files that exist: {csv}"
        );
    }
    assert_eq!(assert_csvs_complete(&out), 4);
    let hidden: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with('.'))
        .collect();
    assert!(hidden.is_empty(), "no temporary file left: {hidden:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sigint_during_sim_all_leaves_no_stale_summary_and_no_cut_csv() {
    let out = temp_dir("sigint");
    // A summary from an earlier run, listing files as complete.
    std::fs::write(out.join("sim-summary.json"), "[{\"csv\": \"old.csv\"}]\n").unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_taut"))
        .args(["sim", "--all", "--no-plots", "--jobs", "1", "--out"])
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Wait until the run has started (the stale summary is gone), then interrupt it.
    let started = Instant::now();
    while out.join("sim-summary.json").exists() && started.elapsed() < Duration::from_secs(20) {
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(700));
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let status = child.wait().unwrap();
    assert!(!status.success(), "the run was interrupted: {status:?}");
    assert!(
        !out.join("sim-summary.json").exists(),
        "no summary lists the interrupted run's files as complete"
    );
    assert_csvs_complete(&out);
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn taut_run_prints_its_summary_and_faults_when_the_files_cannot_be_written() {
    let dir = temp_dir("unwritable");
    // A folder below a regular file cannot be created, even by root.
    let blocker = dir.join("file");
    std::fs::write(&blocker, "not a folder").unwrap();
    let scenario = dir.join("hold.toml");
    std::fs::write(&scenario, hold_scenario(0.5)).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_taut"))
        .args(["run", "--dry-run", "--no-plots", "--out"])
        .arg(blocker.join("out"))
        .arg(&scenario)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stdout}\n{stderr}");
    assert!(
        stdout.contains("taut run paper-config1"),
        "the summary: {stdout}"
    );
    assert!(stdout.contains("| hold |"), "the metrics table: {stdout}");
    assert!(stdout.contains("faults ("), "the fault log: {stdout}");
    assert!(stdout.contains("written: nothing"), "{stdout}");
    assert!(
        stderr.contains("cannot write") && stderr.contains("only record"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
