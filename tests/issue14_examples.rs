//! Issue #14, "Must show: every example in 'Why' gets a clear error or a detected fault (a
//! test per example)": the examples no other test held on their own (the audit in
//! docs/faults-and-bad-input.md lists every example and its test).
//!
//! - "`check` and `taut-gen` disagree on validity (11 vs 7 accepted invalid)": a table of
//!   invalid descriptions (the examples and one of each kind of error) is refused by
//!   `taut_model::load` (what `taut check` uses) and by `taut-gen`'s
//!   `taut_modelgen::emit::generate_robot` with the same error.
//! - "3 wrong exit codes, 25 messages without the field": each of them makes `taut check`,
//!   `taut sim` and `taut run --dry-run` (a scenario naming the description) exit with 2
//!   and print `file:line:column: field:` of the description; and a table of bad scenarios
//!   makes `taut sim` and `taut run --dry-run` exit with 2 naming the scenario's line and
//!   field.
//! - "a BOM in the CSV header is an unknown column", from the command line: `taut run
//!   --trajectory` with a CSV whose header starts with a byte order mark runs.
//!
//! - "a load-cell gain of ×0.5 … no fault", "a load cell stuck at a valid value …
//!   undetected for 1.35 s", "an inverted drive sign → caught only by the slack check
//!   after 4.6 s", with the fault present from power-on (the fault-injection table has
//!   them appear mid-run): no cable overloaded, detected in time (but the ×0.5 gain in the
//!   robust mode, a documented miss).
//!
//! Fast: every description and scenario case fails at load, before any simulation; the
//! BOM run and the six supervised fault runs take under a second together.

mod common;
use common::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A fresh folder under the temp dir, unique per process and call.
fn temp_dir(name: &str) -> PathBuf {
    static K: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!(
        "taut-i14-{name}-{}-{}",
        std::process::id(),
        K.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Invalid descriptions: (what, edit of configuration 1's text, the field the error names).
/// The description examples first, then one of each kind of error.
fn bad_descriptions() -> Vec<(&'static str, String, &'static str)> {
    let long_name = format!("name = \"{}\"", "a".repeat(5000));
    vec![
        (
            "subnormal mass",
            paper_with("mass = 7.8 ", "mass = 4.9e-324 "),
            "body.mass",
        ),
        (
            "period 1e308",
            paper_with("period = 0.001 ", "period = 1e308 "),
            "control.period",
        ),
        (
            "gain 1e308",
            paper_with("alpha = [5, 5, 5]", "alpha = [5, 5, 1e308]"),
            "gains.alpha",
        ),
        (
            "home no cable set can hold",
            paper_with("position = [0, 0, 610]", "position = [0, 0, 5000]"),
            "home.position",
        ),
        (
            "drum 1e306",
            paper_with("drum_diameter = 25 ", "drum_diameter = 1e306 "),
            "drive.drum_diameter",
        ),
        (
            "5000-character name",
            paper_with("name = \"paper-config1\"", &long_name),
            "name",
        ),
        (
            "syntax error",
            paper_with("u_min = 15.0 ", "u_min = 15.0.0 "),
            "limits.u_min",
        ),
        (
            "unknown key",
            paper_with("u_max = 120.0 ", "u_max = 120.0\nu_mid = 60.0 "),
            "limits.u_mid",
        ),
        (
            "wrong type",
            paper_with("u_max = 120.0 ", "u_max = \"120\" "),
            "limits.u_max",
        ),
        (
            "missing field",
            paper_with("mass = 7.8 ", "# no mass "),
            "body.mass",
        ),
        (
            "NaN",
            paper_with("u_max = 120.0 ", "u_max = nan "),
            "limits.u_max",
        ),
        (
            "infinite period",
            paper_with("period = 0.001 ", "period = inf "),
            "control.period",
        ),
        (
            "pushing cables (u_min = -50)",
            paper_with("u_min = 15.0 ", "u_min = -50.0 "),
            "limits.u_min",
        ),
        (
            "u_min not below u_max",
            paper_with("u_min = 15.0 ", "u_min = 120.0 "),
            "limits.u_min",
        ),
        (
            "zero mass",
            paper_with("mass = 7.8 ", "mass = 0.0 "),
            "body.mass",
        ),
        (
            "negative gain",
            paper_with("beta = [1.5, 1.5, 1.5]", "beta = [1.5, -1.5, 1.5]"),
            "gains.beta",
        ),
        (
            "subnormal exponent",
            paper_with("gamma1 = 2.3333333333333335", "gamma1 = 1e-320"),
            "gains.gamma1",
        ),
        (
            "NaN gain",
            paper_with("rho = 0.5", "rho = nan"),
            "gains.rho",
        ),
        (
            "zero encoder counts",
            paper_with("encoder_counts = 2048 ", "encoder_counts = 0 "),
            "drive.encoder_counts",
        ),
        (
            "zero speed-loop time constant",
            paper_with(
                "speed_loop_time_constant = 0.002 ",
                "speed_loop_time_constant = 0.0 ",
            ),
            "drive.speed_loop_time_constant",
        ),
        (
            "negative stiffness",
            paper_with("axial_stiffness = 20000.0", "axial_stiffness = -1.0"),
            "cable_properties.axial_stiffness",
        ),
        (
            "coincident anchors",
            paper_with("anchor = [549.5, 0, 0] ", "anchor = [-549.5, 0, 0] "),
            "cable[3].anchor",
        ),
        (
            "unknown law",
            paper_with("law = \"integral\"", "law = \"sliding\""),
            "control.law",
        ),
        (
            "unknown dof",
            paper_with("dof = \"planar-xz\"", "dof = \"planar\""),
            "dof",
        ),
    ]
}

#[test]
fn taut_check_and_taut_gen_refuse_every_invalid_description_with_the_same_error() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for (what, text, field) in bad_descriptions() {
        let path = write_temp("i14-gen", &text);
        let direct = taut_model::load(&path).expect_err(what);
        assert_eq!(direct.field, field, "{what}: {direct}");
        assert!(direct.line >= 1 && direct.column >= 1, "{what}: {direct}");
        let located = format!(
            "{}:{}:{}: {field}: ",
            path.display(),
            direct.line,
            direct.column
        );
        assert!(direct.to_string().starts_with(&located), "{what}: {direct}");
        match taut_modelgen::emit::generate_robot(&path, root) {
            Err(taut_modelgen::emit::Error::Description(g)) => {
                assert_eq!(g, direct, "{what}: taut-gen and taut check agree")
            }
            Err(other) => panic!("{what}: taut-gen failed without a location: {other}"),
            Ok(_) => panic!("{what}: taut-gen accepted an invalid description"),
        }
        let _ = std::fs::remove_file(&path);
    }
}

/// `taut args` exits 2 (an input error) with every one of `needles` on stderr, without a
/// panic, and its progress line does not call the failed run done.
fn assert_refused(args: &[&str], what: &str, needles: &[&str]) {
    let o = taut(args);
    let (stdout, stderr) = stdout_stderr(&o);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{what}: taut {}: {stdout}\n{stderr}",
        args[0]
    );
    for needle in needles {
        assert!(
            stderr.contains(needle),
            "{what}: taut {}: `{needle}` not in:\n{stderr}",
            args[0]
        );
    }
    assert!(!stderr.contains("panicked"), "{what}: {stderr}");
    assert!(!stderr.contains(" done in "), "{what}: {stderr}");
}

#[test]
fn every_invalid_description_exits_2_with_its_field_from_check_sim_and_run() {
    for (what, text, field) in bad_descriptions() {
        let dir = temp_dir("desc");
        let robot = dir.join("bad.toml");
        std::fs::write(&robot, &text).unwrap();
        let e = taut_model::load(&robot).expect_err(what);
        let located = format!("{}:{}:{}: {field}: ", robot.display(), e.line, e.column);
        let scenario = dir.join("s.toml");
        std::fs::write(
            &scenario,
            "robot = \"bad.toml\"\nduration = 1.0\n[trajectory]\nshape = \"hold\"\n",
        )
        .unwrap();
        let out = dir.join("out");
        let (robot_s, scenario_s, out_s) = (
            robot.to_str().unwrap(),
            scenario.to_str().unwrap(),
            out.to_str().unwrap(),
        );
        for args in [
            &["check", robot_s, "--out", out_s][..],
            &["sim", "--no-plots", scenario_s, "--out", out_s][..],
            &["run", "--dry-run", "--no-plots", scenario_s, "--out", out_s][..],
        ] {
            assert_refused(args, what, &[&located]);
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn every_invalid_scenario_exits_2_with_its_line_and_field_from_sim_and_run() {
    let robot = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("robots/paper-config1.toml")
        .display()
        .to_string();
    let good = format!(
        "robot = \"{robot}\"\nduration = 2.0\n[trajectory]\nshape = \"hold\"\n[limits]\nu_min = 15.0\n"
    );
    // (what, from, to, the field named, the text on the line named)
    let cases = [
        (
            "unknown key",
            "duration = 2.0\n",
            "duration = 2.0\nduraton = 3.0\n",
            "duraton",
            "duraton",
        ),
        (
            "wrong type",
            "duration = 2.0",
            "duration = \"2\"",
            "duration",
            "duration",
        ),
        (
            "NaN duration",
            "duration = 2.0",
            "duration = nan",
            "duration",
            "duration",
        ),
        (
            "negative duration",
            "duration = 2.0",
            "duration = -1.0",
            "duration",
            "duration",
        ),
        (
            "unknown shape",
            "shape = \"hold\"",
            "shape = \"spiral\"",
            "trajectory.shape",
            "shape",
        ),
        (
            "a robot that does not exist",
            &format!("robot = \"{robot}\""),
            "robot = \"no-such-robot.toml\"",
            "robot",
            "robot = ",
        ),
        (
            "pushing cables",
            "u_min = 15.0",
            "u_min = -50.0",
            "limits.u_min",
            "u_min",
        ),
        (
            "infinite u_min",
            "u_min = 15.0",
            "u_min = inf",
            "limits.u_min",
            "u_min",
        ),
    ];
    for (what, from, to, field, needle) in cases {
        let text = edit(&good, from, to);
        let dir = temp_dir("scn");
        let path = dir.join("s.toml");
        std::fs::write(&path, &text).unwrap();
        let line = line_of(&text, needle);
        let located = format!("{}:{line}:", path.display());
        let out = dir.join("out");
        let (path_s, out_s) = (path.to_str().unwrap(), out.to_str().unwrap());
        for args in [
            &["sim", "--no-plots", path_s, "--out", out_s][..],
            &["run", "--dry-run", "--no-plots", path_s, "--out", out_s][..],
        ] {
            assert_refused(args, what, &[&located, &format!("{field}:")]);
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn taut_run_reads_a_csv_whose_header_starts_with_a_byte_order_mark() {
    let dir = temp_dir("bom");
    let csv = dir.join("bom.csv");
    // Home of paper-config1 is (0, 610) mm; 1 mm right and back.
    std::fs::write(&csv, "\u{feff}t,x,z\n0.5,1,610\n1.0,0,610\n").unwrap();
    let out = dir.join("out");
    let o = taut(&[
        "run",
        "paper-config1",
        "--dry-run",
        "--no-plots",
        "--trajectory",
        csv.to_str().unwrap(),
        "--length-unit",
        "mm",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (stdout, stderr) = stdout_stderr(&o);
    assert!(!stderr.contains("unknown column"), "{stderr}");
    assert_eq!(o.status.code(), Some(0), "{stdout}\n{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The sensor faults as they would be on a real robot: there from power-on
/// (t = 0), not appearing mid-run as in the fault-injection table (docs/hardware-
/// checklist.md § 9, faults at t = 5 s, where a load-cell gain shows as a step the
/// ForceStep check sees in 2 ms). Seven files of `scenarios/faults/` with the fault moved to
/// t = 0, in both modes: every true tension stays within u_max + 10 N, the body falls less
/// than 10 mm, and the fault is detected by the expected check within the bound given.
/// The load-cell gain of ×0.5 and the +30 N offset are seen by the wrench check at enable
/// (the load cells' resultant against the weight in the first 0.5 s, before law C's tare
/// could take the error for model error; in the robust mode nothing else sees them: its
/// compliance keeps the tensions at 11–88 N).
///
/// - "a load-cell gain of ×0.5 → true tension 203 N (u_max 120), 55 mm error, no fault";
/// - "a load cell stuck at a valid value (toggle still flipping) → undetected for 1.35 s
///   until 205 N";
/// - "an inverted drive sign → caught only by the slack check after 4.6 s".
#[test]
fn sensor_faults_present_from_power_on_overload_no_cable_and_are_detected() {
    use taut_core::control::Mode;
    use taut_runtime::runner::RunOptions;
    use taut_sim::dry_run::dry_run;
    taut_runtime::controllers::set_compiled(taut_runtime::controllers::Compiled {
        source_hash: taut_generated::source_hash,
        controller: taut_generated::controller,
    });
    // (file, expected check in the paper / robust mode, latency bound s)
    let cases = [
        ("load-cell-gain", ["LoadCellImplausible"; 2], 0.01),
        ("load-cell-offset", ["LoadCellImplausible"; 2], 0.01),
        ("load-cell-stuck", ["LoadCellStuck"; 2], 0.15),
        ("drive-sign", ["DriveResponse"; 2], 0.15),
        // No probe motion at enable: these are seen once the trajectory moves the cable
        // (after the scenario's 0.5 s wait, in the approach): 1.01–1.12 s, ≤ 125 N meanwhile.
        ("encoder-sign", ["EncoderMismatch"; 2], 1.2),
        ("encoder-frozen", ["EncoderMismatch"; 2], 1.2),
        ("drive-stall", ["DriveResponse"; 2], 1.2),
    ];
    let mut failures = Vec::new();
    for (name, expected, latency_bound) in cases {
        let file = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenarios/faults")
            .join(format!("{name}.toml"));
        for (mode, expected) in [Mode::Paper, Mode::Robust].into_iter().zip(expected) {
            let mut sc = taut_sim::Scenario::load(&file).expect("loads");
            sc.controller.mode = Some(mode);
            sc.faults[0].start = 0.0;
            let fault = sc.faults[0];
            let r = dry_run(&sc, &RunOptions::default()).expect("dry run");
            let x = taut_sim::reaction::of(&r, &fault).expect("reaction");
            let cause = r.stop_cause.map(|c| format!("{:?}", c.cause.check()));
            let what = format!(
                "{name} ({mode:?}): stopped by {cause:?}, latency {:?} s, true tension \
                 {:.1}–{:.1} N, fell {:.1} mm",
                x.latency,
                x.least_tension.0,
                x.peak_tension.0,
                x.drop * 1e3
            );
            eprintln!("{what}");
            let limit = sc.limits.u_max + taut_runtime::supervisor::TENSION_MARGIN;
            let mut check = |ok: bool, why: &str| {
                if !ok {
                    failures.push(format!("{why}: {what}"));
                }
            };
            check(
                x.peak_tension.0 <= limit,
                "a true tension above u_max + 10 N",
            );
            check(x.drop < 0.01, "a fall of 10 mm or more");
            check(cause.as_deref() == Some(expected), expected);
            check(
                x.latency.is_some_and(|l| l <= latency_bound),
                "detected too late",
            );
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
