//! Issue #14, "Scenarios/CSV": every scenario example of the issue is refused before the
//! run with `file:line:column: field:` and exit code 2 (from `taut sim` and `taut run`),
//! or, for a run that diverges, ends with a verdict in the table and a non-zero exit; the
//! waypoint CSV is read in one linear pass and tolerates a byte order mark; the
//! pre-motion check cannot be stepped over.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};
use taut_sim::Scenario;
use taut_sim::trajectory::{WaypointUnits, check_feasible, read_waypoints};

/// Installs the generated registry's compiled controllers, as the `taut` binary does (the
/// runtime does not depend on generated code).
fn install_compiled() {
    taut_runtime::controllers::set_compiled(taut_runtime::controllers::Compiled {
        source_hash: taut_generated::source_hash,
        controller: taut_generated::controller,
    });
}

fn robot() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("robots/paper-config1.toml")
        .display()
        .to_string()
}

/// A short scenario of the paper robot: a 2 s hold, then what `extra` adds.
fn scenario(extra: &str) -> String {
    format!(
        "robot = \"{}\"\nduration = 2.0\n\n[trajectory]\nshape = \"hold\"\n{extra}",
        robot()
    )
}

const CIRCLE: &str = "[trajectory]\nshape = \"circle\"\nradius = 0.03\nperiod = 10.0\nturns = 1.0\nramp = 1.0\napproach = 2.0\n";

fn temp_dir(name: &str) -> PathBuf {
    static K: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!(
        "taut-scn-{name}-{}-{}",
        std::process::id(),
        K.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn taut(args: &[&str], file: &Path, out: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_taut"))
        .args(args)
        .arg(file)
        .arg("--out")
        .arg(out)
        .output()
        .expect("taut runs")
}

/// 1-based line of the unique `needle` in `text`.
fn line_of(text: &str, needle: &str) -> usize {
    assert_eq!(text.matches(needle).count(), 1, "`{needle}`");
    text[..text.find(needle).unwrap()].matches('\n').count() + 1
}

/// `Scenario::load` refuses `text` naming `field` on the line of `needle`, and `taut sim`
/// and `taut run --dry-run` exit with 2 saying `file:line:` and the field, quickly.
fn assert_refused(name: &str, text: &str, field: &str, needle: &str) {
    let dir = temp_dir(name);
    let path = write(&dir, &format!("{name}.toml"), text);
    let line = line_of(text, needle);
    let started = Instant::now();
    let e = Scenario::load(&path).expect_err("the scenario must be refused");
    assert!(
        started.elapsed() < Duration::from_secs(5),
        "{name}: refused at once"
    );
    assert_eq!(e.field, field, "{e}");
    assert_eq!(e.line, line, "{e}");
    let located = format!("{}:{line}:", path.display());
    assert!(e.to_string().starts_with(&located), "{e}");
    for args in [
        &["sim", "--no-plots"][..],
        &["run", "--dry-run", "--no-plots"][..],
    ] {
        let o = taut(args, &path, &dir.join("out"));
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "taut {args:?}: {stderr}");
        assert!(
            stderr.contains(&located) && stderr.contains(field),
            "{stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_duration_of_1e5_is_refused_not_aborted() {
    let text = scenario("").replace("duration = 2.0", "duration = 1e5");
    assert_refused("duration", &text, "duration", "duration = 1e5");
}

#[test]
fn a_check_step_of_1e_300_or_1000_is_refused() {
    for step in ["1e-300", "1000.0"] {
        let text = scenario(&format!("\n[check]\nstep = {step}\n"));
        assert_refused("check-step", &text, "check.step", &format!("step = {step}"));
    }
}

#[test]
fn a_billion_turns_are_refused() {
    let text = format!(
        "robot = \"{}\"\nduration = 2.0\n{}",
        robot(),
        CIRCLE.replace("turns = 1.0", "turns = 1e9")
    );
    assert_refused("turns", &text, "trajectory.turns", "turns = 1e9");
    let text = format!(
        "robot = \"{}\"\nduration = 2.0\n[trajectory]\nshape = \"rectangle\"\nwidth = 0.02\nheight = 0.02\nspeed = 0.01\nlaps = 1000000000\napproach = 1.0\n",
        robot()
    );
    assert_refused("laps", &text, "trajectory.laps", "laps = 1000000000");
}

#[test]
fn a_plant_step_of_1e_8_is_refused() {
    let text = scenario("\n[plant]\nstep = 1e-8\n");
    assert_refused("plant-step", &text, "plant.step", "step = 1e-8");
}

#[test]
fn a_floor_that_is_not_true_or_false_is_refused() {
    // The floor is the description's (`[workspace] floor`, bounded there); the scenario
    // only says whether the body lands on it.
    let text = scenario("\n[plant]\nfloor = -1e9\n");
    assert_refused("plant-floor", &text, "plant.floor", "floor = -1e9");
}

#[test]
fn a_controller_period_of_zero_or_pushing_limits_are_refused() {
    let text = scenario("\n[controller]\nperiod = 0.0\n");
    assert_refused("period", &text, "controller.period", "period = 0.0");
    let text = scenario("\n[limits]\nu_min = -50.0\n");
    assert_refused("u-min", &text, "limits.u_min", "u_min = -50.0");
}

#[test]
fn a_run_too_long_for_its_memory_is_refused_before_it_starts() {
    // 1 h at a 10 µs period: 3.6·10⁸ cycles of logs, far past the memory limit.
    let text =
        scenario("\n[controller]\nperiod = 1e-5\n").replace("duration = 2.0", "duration = 3600.0");
    let dir = temp_dir("memory");
    let e = Scenario::load(&write(&dir, "m.toml", &text)).unwrap_err();
    assert_eq!(e.field, "duration", "{e}");
    assert_eq!(e.line, line_of(&text, "duration = 3600.0"), "{e}");
    assert!(e.message.contains("GiB"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_one_row_csv_at_t_1e9_is_refused_at_its_line() {
    let dir = temp_dir("csv-late");
    let csv = write(&dir, "late.csv", "t,x,z\n1e9,0,0.61\n");
    let text = scenario("").replace(
        "shape = \"hold\"\n",
        "shape = \"waypoints\"\nfile = \"late.csv\"\n",
    );
    let path = write(&dir, "late.toml", &text);
    let e = Scenario::load(&path).unwrap_err();
    assert_eq!((e.field.as_str(), e.line), ("trajectory.file", 2), "{e}");
    assert_eq!(e.file, csv, "the error is located in the CSV: {e}");
    assert!(e.message.contains("after the limit of 3600 s"), "{e}");
    // taut run with the CSV as --trajectory: exit 2, the CSV's line named.
    let o = Command::new(env!("CARGO_BIN_EXE_taut"))
        .args([
            "run",
            "paper-config1",
            "--dry-run",
            "--no-plots",
            "--trajectory",
        ])
        .arg(&csv)
        .arg("--out")
        .arg(dir.join("out"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("late.csv:2:1: trajectory.file: "),
        "{stderr}"
    );
    // --duration past the limit is refused as well.
    let o = Command::new(env!("CARGO_BIN_EXE_taut"))
        .args(["run", "--dry-run", "--duration", "1e9"])
        .arg(&path)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

const HOME: [f64; 6] = [0.0, 0.0, 0.61, 0.0, 0.0, 0.0];
const METRES: WaypointUnits = WaypointUnits {
    length: 1.0,
    angle: 1.0,
};

#[test]
fn a_csv_header_with_a_byte_order_mark_is_read() {
    let dir = temp_dir("bom");
    let csv = write(
        &dir,
        "bom.csv",
        "\u{feff}t,x,z\n1.0,0.01,0.61\n2.0,0.0,0.61\n",
    );
    let t = read_waypoints(&csv, HOME, METRES).expect("a BOM is not an unknown column");
    assert!((t.sample(1.0).pose[0] - 0.01).abs() < 1e-12);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_large_csv_is_read_and_checked_in_linear_time() {
    // 2·10⁵ rows (10⁵ would take ~0.1 s; quadratic sampling took minutes for 10⁶).
    let rows = 200_000;
    let mut text = String::with_capacity(rows * 30);
    text.push_str("t,x,z\n");
    for k in 1..=rows {
        let x = 0.002 * ((k as f64) * 1e-3).sin();
        text.push_str(&format!("{},{x},0.61\n", k as f64 * 5e-3));
    }
    let dir = temp_dir("big");
    let csv = write(&dir, "big.csv", &text);
    let started = Instant::now();
    let t = read_waypoints(&csv, HOME, METRES).unwrap();
    assert_eq!(t.segment_count(), rows + 1);
    let robot = taut_model::load(Path::new(&robot())).unwrap();
    check_feasible(&t, &robot, robot.limits, 0.01).expect("a gentle path is feasible");
    let elapsed = started.elapsed();
    assert!(elapsed < Duration::from_secs(60), "{elapsed:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_4_ms_spike_cannot_slip_between_check_samples() {
    // At rest at home, then a 30 mm spike in x lasting 4 ms, then rest again: the
    // waypoints themselves are at rest and feasible, the motion between them is not.
    let dir = temp_dir("spike");
    let csv = write(
        &dir,
        "spike.csv",
        "t,x,z\n1.0,0,0.61\n1.002,0.03,0.61\n1.004,0,0.61\n3.0,0,0.61\n",
    );
    let t = read_waypoints(&csv, HOME, METRES).unwrap();
    let robot = taut_model::load(Path::new(&robot())).unwrap();
    // Even with the largest check step allowed, 1 s.
    let e = check_feasible(&t, &robot, robot.limits, 1.0).unwrap_err();
    match e {
        taut_sim::TrajectoryError::Infeasible { time, .. } => {
            assert!(
                time > 1.0 && time < 1.004,
                "caught inside the spike, t = {time}"
            );
        }
        other => panic!("{other}"),
    }
    // A slow path of the same size passes.
    let csv = write(
        &dir,
        "slow.csv",
        "t,x,z\n1.0,0,0.61\n3.0,0.01,0.61\n5.0,0,0.61\n",
    );
    let t = read_waypoints(&csv, HOME, METRES).unwrap();
    check_feasible(&t, &robot, robot.limits, 1.0).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_300_n_push_ends_with_a_diverged_verdict_or_a_hold_and_a_non_zero_exit() {
    let text = format!(
        "robot = \"{}\"\nduration = 12.0\n[limits]\nu_min = 0.0\n{}wait = 0.5\n\
         [[disturbance]]\nkind = \"pulse\"\nstart = 9.0\nduration = 1.5\nrise = 0.3\nforce = {{ x = 300.0 }}\n",
        robot(),
        CIRCLE.replace("turns = 1.0", "turns = 2.0")
    );
    let dir = temp_dir("push");
    let path = write(&dir, "push300.toml", &text);
    let out = dir.join("out");
    let o = taut(&["sim", "--no-plots"], &path, &out);
    let stdout = String::from_utf8_lossy(&o.stdout);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stdout}\n{stderr}");
    let rows: Vec<&str> = stdout
        .lines()
        .filter(|l| l.starts_with("| push300 |"))
        .collect();
    assert_eq!(rows.len(), 2, "{stdout}");
    for row in rows {
        // The paper mode diverges. The robust mode used to as well (X 6.7e7 mm); since the
        // controller's plausibility checks (a reading above 5 u_max is a ForceSpike) it
        // holds the cables instead, and the push stretches them: physical numbers (0.8 m,
        // 940 N, 7.8 u_max) with the held cycles counted — a result, not a divergence.
        if row.contains("| paper |") {
            assert!(
                row.contains("| DIVERGED |") && row.contains("diverged at t = "),
                "{row}"
            );
        } else {
            let faults: u64 = row
                .trim_end_matches(" |")
                .rsplit(" / ")
                .next()
                .and_then(|f| f.trim().parse().ok())
                .unwrap_or_else(|| panic!("fault cycles in {row}"));
            assert!(
                row.contains("| DIVERGED |") || faults > 0,
                "diverged, or the controller held: {row}"
            );
        }
        assert!(
            !row.contains("e14") && !row.contains("e+"),
            "no absurd number printed as a result: {row}"
        );
    }
    assert!(
        stderr.contains("diverged (their numbers are not results)"),
        "{stderr}"
    );
    let json = std::fs::read_to_string(out.join("sim-summary.json")).unwrap();
    assert!(json.contains("\"diverged\": \"diverged at t = "), "{json}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn params_are_validated_where_the_overrides_are_applied() {
    install_compiled();
    // A scenario changed in code after loading (as a tuning tool would): the runtime
    // refuses the controller instead of running pushing cables.
    let dir = temp_dir("params");
    let path = write(&dir, "p.toml", &scenario(""));
    let mut sc = Scenario::load(&path).unwrap();
    sc.controller.u_min = Some(-50.0);
    match taut_sim::run(&sc) {
        Err(taut_sim::SimError::Run(taut_runtime::RunError::Params { source })) => {
            assert_eq!((source.field, source.value), ("u_min", -50.0));
        }
        Err(other) => panic!("{other}"),
        Ok(_) => panic!("u_min = -50 ran"),
    }
    sc.controller.u_min = None;
    sc.controller.period = Some(0.0);
    let Err(e) = taut_sim::run(&sc) else {
        panic!("period 0 ran");
    };
    assert!(e.to_string().contains("period = 0"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every generated robot's parameters, in both modes, pass `Params::validate`: the check
/// the runtime applies after a scenario's overrides never refuses a description's own
/// defaults.
#[test]
fn every_generated_robots_default_parameters_are_valid() {
    use taut_core::control::{CableController, ControllerVisitor, Mode};
    struct Check;
    impl ControllerVisitor for Check {
        type Output = Result<(), String>;
        fn visit<const N: usize, const M: usize, C: CableController<N, M>>(
            self,
            controller: C,
        ) -> Self::Output {
            for p in [
                *controller.params(),
                controller.params_for(Mode::Robust),
                controller.params_for(Mode::Paper),
            ] {
                p.validate().map_err(|e| e.to_string())?;
            }
            Ok(())
        }
    }
    assert!(!taut_generated::ROBOTS.is_empty());
    for name in taut_generated::ROBOTS {
        let checked = taut_generated::visit_controller(name, Check).expect("registered");
        assert_eq!(checked, Ok(()), "{name}");
    }
}
