//! The runner over the real EtherCAT code path: ethercrab, taut's bring-up, `EthercatIo`
//! (PDO encode/decode, working counters, DC) against the emulated paper segment of
//! `taut-ecemu` with the simulated plant behind its drives and load cells — the rig of
//! `examples/emulated.rs`, on the segment's simulated clock (ethercrab's own timeouts are
//! wall-clock and generous; nothing here asserts wall-clock timing).

#[path = "../examples/emulated.rs"]
#[allow(dead_code)]
mod emulated;

mod common;

use taut_runtime::runner::{Ending, Phase};
use taut_sim::Scenario;

/// Configuration 1's circle, scenario 1, first 5 s (wait, approach, the start of the
/// circle) through the emulated bus, against `taut sim` on the same 5 s. The bus adds one
/// cycle of output delay (outputs written in cycle k travel with the frame of cycle k + 1)
/// and the load cells are read without noise, so the runs differ a little: measured when
/// written 0.50 / 0.24 mm / 0.63° (bus) against 0.46 / 0.25 mm / 0.63° (sim); the tolerance
/// is 0.15 mm on x and z, 0.1° on β, 2 N on the force extremes.
#[test]
fn the_runner_tracks_over_the_emulated_segment_like_the_simulator() {
    let sc = Scenario::load(&common::scenario_path("config1-circle-s1")).expect("scenario");
    let hw = common::root().join("robots/hardware/paper-config1.hardware.toml");
    let r = emulated::closed_loop(&sc, &hw, Some(5.0), false).expect("closed loop");
    let mut short = sc.clone();
    short.duration = 5.0;
    let sim = taut_sim::run(&short).expect("simulator");

    assert!(r.faults.is_empty(), "faults: {:?}", r.faults);
    assert_eq!(r.ending, Ending::Completed);
    assert!(r.has_truth);
    let t_run = r.trajectory_start.expect("the drives were enabled");
    assert!(t_run <= 0.020, "enabled at {t_run} s");
    assert_eq!(r.phase_at(0), Phase::Starting);
    // The working counter of the paper segment every cycle.
    assert!(r.trace.wkc.iter().all(|&w| w == 24), "working counter");
    assert!(r.trace.wkc_expected.iter().all(|&w| w == 24));

    for (c, tol) in [("x", 0.15), ("z", 0.15), ("beta", 0.1)] {
        let a = r.sim.metrics.error(c).expect("coordinate");
        let b = sim.metrics.error(c).expect("coordinate");
        assert!(
            (a.max_abs - b.max_abs).abs() < tol && (a.rmse - b.rmse).abs() < tol,
            "{c}: bus max {:.3} rmse {:.3}, sim max {:.3} rmse {:.3} ({})",
            a.max_abs,
            a.rmse,
            b.max_abs,
            b.rmse,
            a.unit
        );
    }
    let (rm, sm) = (&r.sim.metrics, &sim.metrics);
    assert!(
        (rm.force_min - sm.force_min).abs() < 2.0,
        "{rm:?} vs {sm:?}"
    );
    assert!(
        (rm.force_max - sm.force_max).abs() < 2.0,
        "{rm:?} vs {sm:?}"
    );
}
