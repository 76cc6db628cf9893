//! The suspended 8-cable robot (`robots/suspended-8.toml`: every anchor above the body,
//! gravity the only pretension): its workspace reaches down to the floor, so `taut check`
//! maps it and the trajectory check accepts a circle at the home height; in closed loop
//! (the description's default robust mode, its compiled controller) it tracks a 100 mm
//! circle in the x–y plane within 5 mm in every length and 0.5° in every angle, in
//! `taut sim` and in the dry run of `taut run` (supervisor, simulated drives).

use std::path::PathBuf;
use std::process::Command;

use taut_sim::Scenario;

/// Installs the generated registry's compiled controllers, as the `taut` binary does (the
/// runtime does not depend on generated code).
fn install_compiled() {
    taut_runtime::controllers::set_compiled(taut_runtime::controllers::Compiled {
        source_hash: taut_generated::source_hash,
        controller: taut_generated::controller,
    });
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn scenario() -> Scenario {
    install_compiled();
    Scenario::load(&root().join("scenarios/robots/suspended8-circle-xy.toml"))
        .unwrap_or_else(|e| panic!("{e}"))
}

fn assert_tracks(metrics: &taut_sim::Metrics, what: &str) {
    assert_eq!(
        metrics.errors.len(),
        6,
        "{what}: every coordinate of the spatial robot"
    );
    for e in &metrics.errors {
        let bound = if e.unit == "deg" { 0.5 } else { 5.0 };
        assert!(
            e.max_abs.is_finite() && e.max_abs < bound,
            "{what}: {} max error {} {} (bound {bound})",
            e.coordinate,
            e.max_abs,
            e.unit
        );
    }
}

#[test]
fn every_anchor_above_the_body_and_the_workspace_reaches_the_floor() {
    let robot = taut_model::load(&root().join("robots/suspended-8.toml")).unwrap();
    let (lo, hi) = robot.workspace_box();
    assert!(
        robot
            .cables
            .iter()
            .all(|c| c.anchor[2] > robot.home[2] + 1.0)
    );
    assert_eq!((lo[2], hi[2]), (0.0, 2.5), "anchors' box down to the floor");
    assert!(taut_model::workspace::pose_is_feasible(&robot, &robot.home));
    let o = Command::new(env!("CARGO_BIN_EXE_taut"))
        .current_dir(root())
        .args(["check", "robots/suspended-8.toml", "--json", "--out"])
        .arg(std::env::temp_dir().join(format!("taut-suspended-{}", std::process::id())))
        .output()
        .expect("taut runs");
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let json: serde_json::Value = serde_json::from_str(&stdout).expect("json");
    let fraction = json["workspace"]["feasible_fraction"]
        .as_f64()
        .unwrap_or_else(|| panic!("feasible_fraction in {json}"));
    assert!(fraction > 0.5, "feasible fraction {fraction}");
}

#[test]
fn the_suspended_robot_tracks_an_xy_circle_within_5_mm_in_simulation() {
    let sc = scenario();
    assert_eq!(
        taut_runtime::controllers::source(&sc.robot),
        taut_runtime::controllers::Source::Compiled
    );
    let r = taut_sim::run(&sc).unwrap_or_else(|e| panic!("{e}"));
    assert_tracks(&r.metrics, "taut sim");
    assert_eq!(r.events.fault_cycles, 0);
    assert_eq!(r.events.slack_cycles, 0);
    assert!(r.metrics.force_min > 5.0 && r.metrics.force_max < 150.0);
}

#[test]
fn the_suspended_robot_completes_a_dry_run() {
    let sc = scenario();
    let r = taut_sim::dry_run::dry_run(&sc, &taut_runtime::runner::RunOptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(
        matches!(r.ending, taut_runtime::runner::Ending::Completed),
        "{:?}: {:?}",
        r.ending,
        r.stop_cause
    );
    assert_tracks(&r.sim.metrics, "taut run --dry-run");
}
