//! `taut sim` and `taut run` on descriptions without current compiled code, through the
//! interpreted controller: a new robot (a scratch copy under another name, never built)
//! with `[limits]` and `[controller]` overrides; an anchor edit of a compiled robot (same
//! name), which `taut sim` and `taut run --dry-run` report as stale and interpret, and
//! which a hardware run refuses before touching the hardware file or the network.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("taut-interp-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("robots")).expect("scratch dir");
    dir
}

fn taut(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_taut"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("taut runs")
}

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// `text` with `from` replaced by `to`, exactly once.
fn edit(text: &str, from: &str, to: &str) -> String {
    assert_eq!(text.matches(from).count(), 1, "`{from}`");
    text.replacen(from, to, 1)
}

fn config1() -> String {
    std::fs::read_to_string(root().join("robots/paper-config1.toml")).expect("config1")
}

/// Scenario 4 of configuration 1 (circle, 20 N push), shortened, for the robot file
/// `robot`, with `extra` appended.
fn scenario(robot: &str, extra: &str) -> String {
    let s4 = std::fs::read_to_string(root().join("scenarios/config1-circle-s4.toml")).unwrap();
    let s4 = edit(
        &s4,
        "robot = \"../robots/paper-config1.toml\"",
        &format!("robot = \"{robot}\""),
    );
    let s4 = edit(&s4, "duration = 25.0", "duration = 9.0");
    let s4 = edit(
        &s4,
        "start = 9.0             # s",
        "start = 4.0             # s",
    );
    format!("{s4}\n{extra}")
}

/// The cell `column` (0-based after the leading `|`) of the table row starting `prefix`.
fn cell(stdout: &str, prefix: &str, column: usize) -> String {
    let row = stdout
        .lines()
        .find(|l| l.starts_with(prefix))
        .unwrap_or_else(|| panic!("no row `{prefix}`:\n{stdout}"));
    row.split('|')
        .nth(column + 1)
        .expect("cell")
        .trim()
        .to_string()
}

fn number(cell: &str) -> f64 {
    cell.split_whitespace()
        .next()
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("not a number: {cell}"))
}

#[test]
fn a_new_robot_runs_interpreted_with_limit_and_controller_overrides() {
    let dir = scratch("new");
    // A robot nobody compiled: configuration 1 renamed, A4 moved 5 mm down.
    let robot = edit(
        &config1(),
        "name = \"paper-config1\"",
        "name = \"lab-cdpr\"",
    );
    let robot = edit(
        &robot,
        "anchor = [549.5, 0, 0]      # A4",
        "anchor = [549.5, 0, -5]     # A4",
    );
    std::fs::write(dir.join("robots/lab-cdpr.toml"), robot).unwrap();
    for (name, stiffness) in [("soft", 2.0), ("stiff", 8.0)] {
        let extra = format!(
            "[controller]\nmode = \"robust\"\nstiffness = [{stiffness}, {stiffness}, 25.0]\n"
        );
        let text = scenario("robots/lab-cdpr.toml", &extra);
        let text = edit(&text, "u_min = 15.0", "u_min = 10.0");
        std::fs::write(dir.join(format!("{name}.toml")), text).unwrap();
    }
    let o = taut(
        &dir,
        &[
            "sim",
            "soft.toml",
            "stiff.toml",
            "--no-plots",
            "--out",
            "out",
        ],
    );
    let (stdout, stderr) = text(&o);
    assert!(o.status.success(), "{stdout}\n{stderr}");
    assert_eq!(
        stderr
            .matches("robot `lab-cdpr` has no compiled controller")
            .count(),
        1,
        "one notice for the robot: {stderr}"
    );
    assert!(stderr.contains("interpreted"), "{stderr}");
    for name in ["soft", "stiff"] {
        let prefix = format!("| {name} | robust |");
        assert_eq!(cell(&stdout, &prefix, 2), "[10, 120]", "[limits] applied");
        let z = number(&cell(&stdout, &prefix, 5));
        assert!(z < 10.0, "{name}: Z max {z} mm\n{stdout}");
    }
    // [controller] stiffness applied: the push deviation falls with K.
    let soft = number(&cell(&stdout, "| soft | robust |", 3));
    let stiff = number(&cell(&stdout, "| stiff | robust |", 3));
    assert!(
        soft > 2.0 * stiff,
        "X max {soft} mm (2 N/mm) vs {stiff} mm (8 N/mm)"
    );
}

#[test]
fn an_edited_compiled_robot_is_stale_interpreted_in_simulation_and_refused_on_hardware() {
    let dir = scratch("stale");
    // The same robot name, A4 moved by 1 mm: the compiled module is stale.
    let robot = edit(
        &config1(),
        "anchor = [549.5, 0, 0]      # A4",
        "anchor = [550.5, 0, 0]      # A4",
    );
    std::fs::write(dir.join("robots/paper-config1.toml"), robot).unwrap();
    std::fs::write(
        dir.join("s4.toml"),
        scenario("robots/paper-config1.toml", ""),
    )
    .unwrap();

    let o = taut(&dir, &["sim", "s4.toml", "--no-plots", "--out", "out"]);
    let (stdout, stderr) = text(&o);
    assert!(o.status.success(), "{stdout}\n{stderr}");
    assert!(
        stderr.contains("robot `paper-config1` has a stale compiled controller")
            && stderr.contains("interpreted")
            && stderr.contains("taut-gen"),
        "{stderr}"
    );
    let z = number(&cell(&stdout, "| s4 | robust |", 5));
    assert!(z < 10.0, "Z max {z} mm\n{stdout}");

    let o = taut(
        &dir,
        &[
            "run",
            "s4.toml",
            "--dry-run",
            "--duration",
            "2",
            "--out",
            "out",
        ],
    );
    let (stdout, stderr) = text(&o);
    assert!(o.status.success(), "{stdout}\n{stderr}");
    assert!(
        stderr.contains("stale") && stderr.contains("interpreted"),
        "{stderr}"
    );

    // On hardware: refused, naming the fix, before the (missing) hardware file or the
    // (missing) interface are looked at.
    let o = taut(&dir, &["run", "s4.toml", "--iface", "does-not-exist0"]);
    let (stdout, stderr) = text(&o);
    assert!(!o.status.success(), "{stdout}\n{stderr}");
    assert!(
        stderr.contains("stale compiled controller")
            && stderr.contains("a run on hardware uses only a current compiled controller")
            && stderr.contains("taut-gen -- --all && cargo build --release"),
        "{stderr}"
    );
    assert!(
        !stderr.contains("hardware.toml") && !stderr.contains("does-not-exist0"),
        "{stderr}"
    );
}
