//! Closed-loop runs: the generated controller on the simulated plant.

mod common;

use common::scenario_path;
use taut_sim::{Scenario, run, write_csv};

/// Scenario 1 of configuration 1 (circle), first 4 s: wait, approach and the start of the
/// circle, with the default sensing (encoder lengths corrected for stretch). Measured when
/// written (seed 1, 25 s run in tests/paper_scenarios.rs): x max 0.98 mm, z max 0.66 mm,
/// β max 0.70°, true tensions 14.94–79.1 N, no infeasible cycle, no slack, no fault.
#[test]
fn scenario_1_of_configuration_1_circle_runs_finite_taut_and_tracks() {
    let mut sc = Scenario::load(&scenario_path("config1-circle-s1")).unwrap();
    sc.duration = 4.0;
    let r = run(&sc).unwrap();
    let log = &r.log;
    assert_eq!(log.len(), 4000);
    for v in [
        &log.pose,
        &log.desired,
        &log.estimated,
        &log.tension,
        &log.commanded_force,
        &log.measured_force,
        &log.cable_speed,
        &log.wrench,
    ] {
        assert!(
            v.iter().all(|x| x.is_finite()),
            "NaN or infinity in the log"
        );
    }
    assert_eq!(r.events.fault_cycles, 0);
    assert_eq!(r.events.slack_cycles, 0);
    // The redistribution never leaves the box.
    let m = &r.metrics;
    assert!(m.commanded_force_min >= 15.0 - 1e-9 && m.commanded_force_max <= 120.0 + 1e-9);
    // True tensions: the brief's bound u_min − 1 N.
    assert!(m.force_min >= 14.0, "smallest tension {} N", m.force_min);
    assert!(m.force_max <= 121.0, "largest tension {} N", m.force_max);
    assert_eq!(r.events.infeasible_cycles, 0);
    let (x, z, beta) = (
        m.error("x").unwrap(),
        m.error("z").unwrap(),
        m.error("beta").unwrap(),
    );
    eprintln!(
        "config1 circle s1, 4 s: x max {:.2} rmse {:.2} mm, z max {:.2} rmse {:.2} mm, \
         β max {:.2} rmse {:.2}°, tensions {:.2}–{:.2} N, infeasible {}",
        x.max_abs,
        x.rmse,
        z.max_abs,
        z.rmse,
        beta.max_abs,
        beta.rmse,
        m.force_min,
        m.force_max,
        r.events.infeasible_cycles
    );
    assert!(x.max_abs < 2.0 && z.max_abs < 2.0, "{x:?} {z:?}");
    assert!(beta.max_abs < 1.5, "{beta:?}");
    assert_eq!((x.unit.as_str(), beta.unit.as_str()), ("mm", "deg"));

    // The result serialises, the log writes as CSV.
    let json = serde_json::to_string(&r.metrics).unwrap();
    assert!(json.contains("\"coordinate\":\"beta\""));
    serde_json::to_string(&r.events).unwrap();
    let path = std::env::temp_dir().join(format!("taut-closed-loop-{}.csv", std::process::id()));
    write_csv(log, &path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::remove_file(&path).ok();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    assert!(
        header.starts_with("t,x_true,z_true,beta_true,x_desired"),
        "{header}"
    );
    assert!(header.ends_with(",status"));
    assert_eq!(lines.count(), 4000);
}

/// The scenario's u_min reaches the generated controller (a parameter override).
#[test]
fn the_scenarios_force_limits_reach_the_controller() {
    let mut sc = Scenario::load(&scenario_path("config1-circle-s3")).unwrap();
    sc.duration = 0.2;
    let r = run(&sc).unwrap();
    assert_eq!(r.limits, (6.0, 120.0));
    let lowest = r.metrics.commanded_force_min;
    assert!(
        (lowest - 6.0).abs() < 1e-9,
        "bottom cables at u_min = 6 N, got {lowest}"
    );
}

/// Configuration 2 standing at home: with the encoder lengths corrected for stretch by the
/// load cells (the default) the loop holds the body; without the correction the forward
/// kinematics reads the tension changes the load-cell noise causes as motion; before the
/// weighted redistribution fallback the loop then diverged within a few seconds
/// (docs/decisions/0002-stretch-compensation.md), now it stays up, less precisely.
#[test]
fn configuration_2_holds_at_home_better_with_stretch_compensation() {
    let mut sc = Scenario::load(&scenario_path("config2-circle-s1")).unwrap();
    sc.trajectory = taut_sim::trajectory::Trajectory::hold(sc.robot.home);
    sc.duration = 5.0;
    assert!(sc.sensing.stretch_compensation, "the default");
    let r = run(&sc).unwrap();
    let m = &r.metrics;
    assert!(m.error("x").unwrap().max_abs < 0.1 && m.error("z").unwrap().max_abs < 0.1);
    assert!(m.error("beta").unwrap().max_abs < 0.2);
    assert_eq!(r.events.slack_cycles + r.events.infeasible_cycles, 0);

    sc.sensing.stretch_compensation = false;
    let r = run(&sc).unwrap();
    let m = &r.metrics;
    let (z, beta) = (
        m.error("z").unwrap().max_abs,
        m.error("beta").unwrap().max_abs,
    );
    eprintln!(
        "configuration 2 at home without the correction: z max {z:.1} mm, β max {beta:.1}°, \
         {} slack and {} infeasible cycles",
        r.events.slack_cycles, r.events.infeasible_cycles
    );
    // Before the weighted redistribution fallback this diverged (z > 10 mm, decision
    // 0002): the fallback that gave up lift let the body fall. With the weighted fallback
    // (docs/redistribution.md) the pose error of the uncorrected encoders still costs
    // infeasible cycles but the body stays up.
    assert!(
        z > m_with_correction(&sc) && z < 10.0,
        "without the correction: z max {z} mm"
    );
}

/// Z max of the same run with the stretch compensation on.
fn m_with_correction(sc: &Scenario) -> f64 {
    let mut sc = sc.clone();
    sc.sensing.stretch_compensation = true;
    run(&sc).unwrap().metrics.error("z").unwrap().max_abs
}
