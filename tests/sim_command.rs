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
    assert_eq!(rows.len(), 4, "one table row per scenario:\n{stdout}");
    // Scenario 1's X max with the paper's 2.92 mm alongside: ours must be below it.
    let s1 = rows
        .iter()
        .find(|r| r.starts_with("| config1-circle-s1 |"))
        .expect("scenario 1 row");
    let x_max: f64 = s1
        .split('|')
        .nth(3)
        .and_then(|c| c.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .expect("X max cell");
    assert!(s1.contains("(2.92)"), "the paper's figure alongside: {s1}");
    assert!(x_max < 2.92, "scenario 1 X max {x_max} mm");

    for k in 1..=4 {
        let name = format!("config1-circle-s{k}");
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
    assert!(json.matches("\"config1-circle-s").count() >= 4, "{json}");
    let _ = std::fs::remove_dir_all(&work);
}
