//! `taut sim` with no arguments — the README's main command: Configuration 1's circle
//! through the paper's four scenarios, the table in the paper's form on stdout, a CSV log
//! and three plots per run and the JSON summary in `--out`. Run from outside the
//! repository, so the default scenarios are found without a `scenarios/` in the working
//! directory.

use std::process::Command;

#[test]
fn sim_without_arguments_runs_the_papers_four_scenarios_with_tables_logs_and_plots() {
    let work = std::env::temp_dir().join(format!("taut-sim-cwd-{}", std::process::id()));
    let out = work.join("out");
    std::fs::create_dir_all(&work).expect("temp dir");
    let o = Command::new(env!("CARGO_BIN_EXE_taut"))
        .current_dir(&work)
        .args(["sim", "--out"])
        .arg(&out)
        .output()
        .expect("taut runs");
    let stdout = String::from_utf8_lossy(&o.stdout);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "taut sim failed:\n{stdout}\n{stderr}");

    let rows: Vec<&str> = stdout
        .lines()
        .filter(|l| l.starts_with("| config1-circle-s"))
        .collect();
    assert_eq!(
        rows.len(),
        8,
        "one row per scenario in the paper mode and one in the robust mode:\n{stdout}"
    );
    let x_max = |row: &str| -> f64 {
        row.split('|')
            .nth(4)
            .and_then(|c| c.split_whitespace().next())
            .and_then(|v| v.parse().ok())
            .expect("X max cell")
    };
    // Scenario 1's X max with the paper's 2.92 mm alongside: ours must be below it, in
    // both modes.
    for mode in ["paper", "robust"] {
        let s1 = rows
            .iter()
            .find(|r| r.starts_with(&format!("| config1-circle-s1 | {mode} |")))
            .unwrap_or_else(|| panic!("scenario 1 row, {mode} mode:\n{stdout}"));
        assert!(s1.contains("(2.92)"), "the paper's figure alongside: {s1}");
        assert!(
            x_max(s1) < 2.92,
            "scenario 1 X max {} mm ({mode})",
            x_max(s1)
        );
    }

    for name in (1..=4).flat_map(|k| {
        [
            format!("config1-circle-s{k}"),
            format!("config1-circle-s{k}-robust"),
        ]
    }) {
        for file in [
            format!("{name}.csv"),
            format!("{name}-path.svg"),
            format!("{name}-errors.svg"),
            format!("{name}-forces.svg"),
        ] {
            let meta = std::fs::metadata(out.join(&file)).unwrap_or_else(|e| panic!("{file}: {e}"));
            assert!(meta.len() > 1000, "{file} is {} bytes", meta.len());
        }
    }
    let json = std::fs::read_to_string(out.join("sim-summary.json")).expect("JSON summary");
    assert!(json.matches("\"config1-circle-s").count() >= 8, "{json}");
    assert!(json.contains("\"mode\": \"robust\""), "{json}");
    let _ = std::fs::remove_dir_all(&work);
}
