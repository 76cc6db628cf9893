//! `taut sim --sweep N`: the robustness sweep's table, JSON and plot, and its errors for
//! bad settings.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn taut(args: &[&str], out: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_taut"))
        .current_dir(root())
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .expect("taut runs")
}

fn temp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("taut-sweep-{name}-{}", std::process::id()))
}

#[test]
fn sweep_of_three_samples_prints_the_table_and_writes_json_and_plot() {
    let out = temp("three");
    let o = taut(
        &["sim", "--sweep", "3", "scenarios/config1-circle-s1.toml"],
        &out,
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success(),
        "taut sim --sweep failed:\n{stdout}\n{stderr}"
    );
    assert!(
        stdout.contains("| scenario | u [N] | survived | X max [mm] |"),
        "{stdout}"
    );
    let row = stdout
        .lines()
        .find(|l| l.starts_with("| config1-circle-s1 |"))
        .unwrap_or_else(|| panic!("a row for the scenario:\n{stdout}"));
    // X max p50 / p95 / max: positive and ordered (with the paper's gains some samples
    // fall, so no bound on the values here).
    let x: Vec<f64> = row
        .split('|')
        .nth(4)
        .expect("X max cell")
        .split('/')
        .map(|v| v.trim().parse().expect("number"))
        .collect();
    assert_eq!(x.len(), 3, "{row}");
    assert!(x[0] <= x[1] && x[1] <= x[2], "{x:?}");
    assert!(x[0] > 0.0, "{x:?}");
    assert!(
        stderr.contains("[########################] 3/3 "),
        "progress bar: {stderr}"
    );

    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("sweep-summary.json")).expect("JSON written"),
    )
    .expect("valid JSON");
    let s = &json["scenarios"][0];
    assert_eq!(s["scenario"], "config1-circle-s1");
    assert_eq!(s["samples"], 3);
    let outcomes = s["sample_outcomes"].as_array().expect("samples");
    let survived = outcomes.iter().filter(|o| o["survived"] == true).count();
    assert_eq!(s["survived"], survived);
    assert!(row.contains(&format!("| {survived}/3 (")), "{row}");
    for o in outcomes {
        // A sample survives exactly when its z error stays below 50 mm without faults.
        let m = &o["result"]["Ok"];
        let z = m["errors"][1]["max_abs"].as_f64().expect("z max");
        let faults = m["fault_cycles"].as_u64().expect("faults");
        assert_eq!(o["survived"] == true, z < 50.0 && faults == 0, "{o}");
    }
    assert_eq!(json["config"]["seed"], 1);
    assert_eq!(s["sample_outcomes"].as_array().map(Vec::len), Some(3));
    let z = &s["errors"][1];
    assert_eq!(z["coordinate"], "z");
    assert!(z["max_abs"]["p95"].as_f64().is_some_and(|v| v > 0.0), "{z}");
    assert!(
        s["force_max"]["max"].as_f64().is_some_and(|f| f > 15.0),
        "{s}"
    );
    // The samples differ (different perturbations), and are reproducible: the seeds are
    // those of the library.
    let seeds: Vec<u64> = s["sample_outcomes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o["perturbation"]["seed"].as_u64().unwrap())
        .collect();
    let expected: Vec<u64> = (0..3)
        .map(|k| taut_sim::sweep::sample_seed(1, "config1-circle-s1", k))
        .collect();
    assert_eq!(seeds, expected);
    let svg = std::fs::metadata(out.join("sweep-max-errors.svg")).expect("plot written");
    assert!(svg.len() > 1000, "{} bytes", svg.len());
    // No per-sample logs or plots.
    assert!(!out.join("config1-circle-s1.csv").exists());
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn bad_sweep_settings_are_clear_errors() {
    let out = temp("bad");
    for (args, expected) in [
        (
            vec!["sim", "--sweep", "0"],
            "--sweep: the number of samples",
        ),
        (
            vec!["sim", "--sweep", "-5"],
            "--sweep: the number of samples",
        ),
        (
            vec!["sim", "--sweep", "2", "--sweep-d", "-1"],
            "--sweep-d: the anchor/attachment spread",
        ),
        (
            vec!["sim", "--sweep", "2", "--sweep-d", "500"],
            "--sweep-d: the anchor/attachment spread",
        ),
        (vec!["sim", "--seed", "3"], "--seed need --sweep"),
    ] {
        let o = taut(&args, &out);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} should fail");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
    let _ = std::fs::remove_dir_all(&out);
}
