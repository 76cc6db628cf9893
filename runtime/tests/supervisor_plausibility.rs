//! The supervisor's plausibility checks, the hold's treatment of suspect cables and the
//! tension governor, table-tested on the shared rig (`supervisor_rig.rs`) with a model
//! report: one row per check of the module docs' plausibility table, each asserting the
//! logged cause and the latency from the fault to the first frame with the hold against
//! the documented latency (the docs' number and `Config::plausibility_latencies_ns`).
//!
//! Latency convention as in `supervisor_checks.rs`: the fault occurs right after the last
//! clean report at `t0`; the first report that shows it is at `t0 + T`; the hold goes out
//! in the frame after the deciding report. Simulated time only.

#[path = "supervisor_rig.rs"]
mod rig;

use rig::{M, PERIOD, Rig};
use taut_runtime::supervisor::{
    Cause, Check, Config, ModelReport, State, govern, governed, hold_target, ramp,
};

/// The numbers (ms) of the latency column of the plausibility table in the row whose first
/// column is `check`.
fn documented_ms(check: &str) -> u64 {
    let docs = include_str!("../src/supervisor/mod.rs");
    let prefix = format!("//! | {check} |");
    let row = docs
        .lines()
        .find(|l| l.starts_with(&prefix))
        .unwrap_or_else(|| panic!("no row {check:?} in the docs table"));
    let latency = row
        .trim_end()
        .trim_end_matches('|')
        .rsplit('|')
        .next()
        .unwrap_or("");
    let words: Vec<&str> = latency.split_whitespace().collect();
    words
        .windows(2)
        .filter(|w| w[1].starts_with("ms"))
        .find_map(|w| w[0].parse().ok())
        .unwrap_or_else(|| panic!("no latency in {row:?}"))
}

fn listed(config: &Config, key: &str) -> u64 {
    config
        .plausibility_latencies_ns()
        .iter()
        .find(|&&(name, _)| name == key)
        .unwrap_or_else(|| panic!("{key:?} not in plausibility_latencies_ns"))
        .1
}

/// A running rig with a consistent model report (lengths still, set-points equal to the
/// readings); the load cells alternate by 10 mN, as live cells do.
fn running() -> Rig {
    running_at([60.0; M])
}

/// [`running`] with the cables at `base` (N).
fn running_at(base: [f64; M]) -> Rig {
    running_with(Config::default(), base, 20)
}

/// A running rig on `config` with the cables at `base` (N), primed with `prime` clean
/// reports.
fn running_with(config: Config, base: [f64; M], prime: u32) -> Rig {
    let mut rig = Rig::new(config);
    rig.forces = base;
    rig.model = Some(ModelReport {
        commanded_forces: base,
        ..ModelReport::nominal([0.7; M])
    });
    rig.start();
    // Prime the checks with clean reports.
    for k in 0..prime {
        jitter_around(&mut rig, k, base);
        assert_eq!(rig.cycle().state, State::Running);
    }
    assert_eq!(rig.sup.drain_faults().count(), 0);
    rig
}

/// The default configuration with the length-drift check on at 0.3 mm (a calibrated
/// description's).
fn drift_config() -> Config {
    let mut c = Config::default();
    c.plausibility.length_drift = Some(0.3e-3);
    c
}

/// Reports in the enable window (the first `enable_time` of Running).
fn enable_reports() -> u32 {
    (Config::default().plausibility.enable_time / (PERIOD as f64 * 1e-9)).ceil() as u32
}

/// The rig a row runs on: the length-drift row's has the check on and is primed past the
/// enable window (its reference is the residual at the window's end).
fn rig_for(row: &Row) -> Rig {
    if row.key == "length drift" {
        running_with(drift_config(), [60.0; M], enable_reports() + 20)
    } else {
        running()
    }
}

/// Live load cells: ±5 mN around 60 N.
fn jitter(rig: &mut Rig, k: u32) {
    jitter_around(rig, k, [60.0; M]);
}

/// Live load cells: ±5 mN around `base`.
fn jitter_around(rig: &mut Rig, k: u32, base: [f64; M]) {
    let d = if k % 2 == 0 { 0.005 } else { -0.005 };
    rig.forces = base.map(|u| u + d);
}

struct Row {
    doc: &'static str,
    key: &'static str,
    check: Check,
    cause: fn(&Cause) -> bool,
    /// Called before each cycle k ≥ 0 of the fault (k = 0: the first faulty report).
    inject: fn(&mut Rig, u32),
}

fn model(rig: &mut Rig) -> &mut ModelReport<M> {
    rig.model.as_mut().expect("model report")
}

fn rows() -> Vec<Row> {
    vec![
        Row {
            doc: "length consistency",
            key: "length consistency",
            check: Check::LengthInconsistent,
            cause: |c| matches!(*c, Cause::LengthInconsistent { cable: 2, residual } if residual == 0.012),
            inject: |r, k| {
                jitter(r, k);
                model(r).length_residual[2] = 0.012;
            },
        },
        Row {
            // 0.4 mm of change against the 0.3 mm bound, the residual 0 at enable.
            doc: "length drift",
            key: "length drift",
            check: Check::LengthDrift,
            cause: |c| matches!(*c, Cause::LengthDrift { cable: 2, drift } if drift == 0.0004),
            inject: |r, k| {
                jitter(r, k);
                model(r).length_residual[2] = 0.0004;
            },
        },
        Row {
            doc: "encoder / drive speed",
            key: "encoder / drive speed",
            check: Check::EncoderMismatch,
            // The encoder jumps 0.6 mm while its drive stands still.
            cause: |c| matches!(*c, Cause::EncoderMismatch { cable: 1, error } if (error - 0.0006).abs() < 1e-9),
            inject: |r, k| {
                jitter(r, k);
                model(r).encoder_lengths[1] = 0.7006;
            },
        },
        Row {
            // The load cells imply a 55 N push along x; the observer agrees (no jump).
            doc: "load-cell wrench",
            key: "load-cell wrench",
            check: Check::LoadCellImplausible,
            cause: |c| matches!(*c, Cause::LoadCellImplausible { residual, jump, .. } if residual == 55.0 && jump == 0.0),
            inject: |r, k| {
                jitter(r, k);
                model(r).residual[0] = 55.0;
                model(r).disturbance_estimate[0] = 55.0;
            },
        },
        Row {
            // At enable (the rig's first reports): 30 N implied along z, below the 50 N
            // and 40 N bounds of the rest of the run, the observer agreeing; the enable
            // bound is 10 N + 6 % of 4 × 60 N = 24.4 N.
            doc: "load-cell wrench at enable",
            key: "load-cell wrench at enable",
            check: Check::LoadCellImplausible,
            cause: |c| matches!(*c, Cause::LoadCellImplausible { residual, jump, at_enable: true, .. } if residual == 30.0 && jump == 0.0),
            inject: |r, k| {
                jitter(r, k);
                model(r).residual[2] = 30.0;
                model(r).disturbance_estimate[2] = 30.0;
            },
        },
        Row {
            // 30 N implied in z (below the 50 N bound), but the observer says −15 N.
            doc: "load-cell wrench",
            key: "load-cell wrench",
            check: Check::LoadCellImplausible,
            cause: |c| matches!(*c, Cause::LoadCellImplausible { residual, jump, .. } if residual == 30.0 && jump == 45.0),
            inject: |r, k| {
                jitter(r, k);
                model(r).residual[2] = 30.0;
                model(r).disturbance_estimate[2] = -15.0;
            },
        },
        Row {
            doc: "force step",
            key: "force step",
            check: Check::ForceStep,
            cause: |c| matches!(*c, Cause::ForceStep { cable: 3, to, .. } if to == 85.0),
            inject: |r, k| {
                jitter(r, k);
                r.forces[3] = 85.0;
            },
        },
        Row {
            // Frozen from the first faulty report on, while the set-point moves 2 N away.
            doc: "stuck load cell",
            key: "stuck load cell",
            check: Check::LoadCellStuck,
            cause: |c| matches!(*c, Cause::LoadCellStuck { cable: 0, force } if force == 60.3),
            inject: |r, k| {
                jitter(r, k);
                r.forces[0] = 60.3;
                model(r).commanded_forces[0] = 62.3;
            },
        },
        Row {
            // The drive runs at 0.1 m/s while it was sent 0.
            doc: "drive response",
            key: "drive response",
            check: Check::DriveResponse,
            cause: |c| matches!(*c, Cause::DriveResponse { drive: 1, measured, .. } if measured == 0.1),
            inject: |r, k| {
                jitter(r, k);
                r.measured[1] = 0.1;
                // Its encoder moves with it (the encoder check stays quiet).
                model(r).encoder_lengths[1] = 0.7 + 0.1e-3 * f64::from(k) + 0.05e-3;
            },
        },
        Row {
            doc: "tracking error",
            key: "tracking error",
            check: Check::TrackingError,
            cause: |c| matches!(*c, Cause::TrackingError { position, .. } if position == 0.05),
            inject: |r, k| {
                jitter(r, k);
                model(r).position_error = 0.05;
            },
        },
        Row {
            doc: "tracking error",
            key: "tracking error",
            check: Check::TrackingError,
            cause: |c| matches!(*c, Cause::TrackingError { angle, .. } if angle == 0.4),
            inject: |r, k| {
                jitter(r, k);
                model(r).angle_error = 0.4;
            },
        },
        Row {
            doc: "workspace",
            key: "workspace",
            check: Check::OutsideWorkspace,
            cause: |c| matches!(*c, Cause::OutsideWorkspace { excess, .. } if excess == 0.002),
            inject: |r, k| {
                jitter(r, k);
                model(r).workspace_excess = 0.002;
            },
        },
        Row {
            doc: "workspace",
            key: "workspace",
            check: Check::OutsideWorkspace,
            cause: |c| matches!(*c, Cause::OutsideWorkspace { angle, .. } if angle == 0.6),
            inject: |r, k| {
                jitter(r, k);
                model(r).angle = 0.6;
            },
        },
        Row {
            doc: "command",
            key: "command",
            check: Check::CommandImplausible,
            cause: |c| matches!(*c, Cause::CommandImplausible { cable: 2, commanded, .. } if commanded == 1.0),
            inject: |r, k| {
                jitter(r, k);
                r.commanded[2] = 1.0;
            },
        },
        Row {
            doc: "controller fault",
            key: "controller fault",
            check: Check::ControllerFault,
            cause: |c| *c == Cause::ControllerFault { status: 3 },
            inject: |r, k| {
                jitter(r, k);
                model(r).controller_fault = Some(3);
            },
        },
    ]
}

#[test]
fn every_plausibility_check_reaches_the_hold_within_its_documented_latency() {
    let rows = rows();
    // Every row of the docs' plausibility table has a test row.
    let docs = include_str!("../src/supervisor/mod.rs");
    let table: Vec<&str> = docs
        .lines()
        .skip_while(|l| !l.starts_with("//! | plausibility check |"))
        .skip(2)
        .take_while(|l| l.starts_with("//! | "))
        .map(|l| l["//! | ".len()..].split(" |").next().unwrap_or(""))
        .collect();
    assert_eq!(table.len(), 12, "{table:?}");
    for name in &table {
        assert!(rows.iter().any(|r| r.doc == *name), "no row for {name:?}");
    }
    let config = Config::default();
    assert_eq!(config.plausibility_latencies_ns().len(), table.len());

    for row in &rows {
        let mut rig = rig_for(row);
        let t0 = rig.time_ns - PERIOD;
        let mut decided = None;
        for k in 0..200 {
            (row.inject)(&mut rig, k);
            let t = rig.report_time();
            let out = rig.cycle();
            if out.state.is_fault_reaction() {
                decided = Some(t);
                break;
            }
        }
        let t = decided.unwrap_or_else(|| panic!("{}: no reaction", row.doc));
        let latency = t + PERIOD - t0;
        let faults: Vec<_> = rig.sup.drain_faults().collect();
        let first = faults.first().expect("logged");
        assert_eq!(first.cause.check(), row.check, "{}: {faults:?}", row.doc);
        assert!((row.cause)(&first.cause), "{}: {:?}", row.doc, first.cause);
        assert_eq!(first.time_ns, t, "{}", row.doc);
        assert_eq!(
            latency,
            listed(&config, row.key),
            "{}: measured vs listed",
            row.doc
        );
        assert_eq!(
            latency,
            documented_ms(row.doc) * 1_000_000,
            "{}: measured vs documented",
            row.doc
        );
        assert!(latency <= taut_runtime::supervisor::MAX_PLAUSIBILITY_LATENCY_NS);
        assert_eq!(
            rig.sup.stop_cause().map(|r| r.cause.check()),
            Some(row.check)
        );
    }
}

#[test]
fn values_just_inside_every_bound_are_not_faults() {
    let mut rig = running();
    let c = Config::default().plausibility;
    // The enable window (the rig's first 0.5 s of Running), then 300 reports after it.
    let enable_reports = (c.enable_time / (PERIOD as f64 * 1e-9)).ceil() as u32;
    // 10 N + 6 % of the four cells' sum (each within 5 mN of 60 N).
    let enable_bound = c.wrench_at_enable + c.wrench_at_enable_relative * (4.0 * 60.0 - 0.02);
    for k in 0..enable_reports + 300 {
        jitter(&mut rig, k);
        let m = model(&mut rig);
        m.length_residual = [0.99 * c.length_tolerance; M];
        let force = if k < enable_reports {
            0.99 * enable_bound
        } else {
            0.99 * c.wrench_force
        };
        m.residual = [force, 0.0, 0.0, 0.0, 0.99 * c.wrench_moment, 0.0];
        m.disturbance_estimate = m.residual;
        m.position_error = 0.99 * c.tracking_position;
        m.angle_error = 0.99 * c.tracking_angle;
        m.workspace_excess = 0.0;
        m.angle = 0.99 * c.max_angle;
        // A constant reading is not stuck while the set-point agrees with it.
        rig.forces[2] = 60.0;
        model(&mut rig).commanded_forces[2] = 60.5;
        // The drive runs as commanded and its encoder moves with it.
        rig.commanded[0] = 0.05;
        rig.measured[0] = 0.05;
        model(&mut rig).encoder_lengths[0] = 0.7 + 0.05e-3 * f64::from(k + 1);
        assert_eq!(rig.cycle().state, State::Running, "report {k}");
    }
    let faults: Vec<_> = rig.sup.drain_faults().collect();
    assert!(faults.is_empty(), "{faults:?}");
    let s = rig.sup.plausibility_stats();
    assert!(s.reports >= 300);
    assert!(
        s.wrench_at_enable > 0.98 * enable_bound,
        "{}",
        s.wrench_at_enable
    );
    assert!(s.length_residual > 0.9 * c.length_tolerance);
    // Half a period of 0.05 m/s where the speed starts (the trapezoid's error).
    assert!(s.encoder_error < 1e-4, "{}", s.encoder_error);
}

#[test]
fn the_checks_are_off_without_a_model_report_and_outside_running() {
    // Without a model report: a 40 N step and a drive that does not follow are not faults
    // of the plausibility checks (the rigs of the other tests send none).
    let mut rig = Rig::running(Config::default());
    rig.forces[1] = 100.0;
    rig.measured[2] = 0.3;
    for _ in 0..30 {
        assert_eq!(rig.cycle().state, State::Running);
    }
    assert_eq!(rig.sup.drain_faults().count(), 0);
    assert_eq!(rig.sup.plausibility_stats().reports, 0);
}

#[test]
fn the_hold_keeps_a_suspect_cable_still_and_steers_the_others() {
    // Cable 1 is really above u_release (it was all along: no step).
    let mut rig = running_at([60.0, 125.0, 60.0, 60.0]);
    // Cable 3's reading jumps to 150 N: a suspect load cell, not a tension to relieve.
    rig.forces[3] = 150.0;
    let out = rig.cycle();
    assert!(out.state.is_fault_reaction());
    let first = rig.sup.stop_cause().expect("stop cause");
    assert_eq!(first.cause.check(), Check::ForceStep);
    assert_eq!(rig.sup.suspect_cables(), &[false, false, false, true]);
    let hold = rig.config.hold;
    let dv = hold.decel_limit * rig.config.period_s();
    // Suspect cable 3 ramps towards 0; cable 1 follows the law (pays out), the cables in
    // the band stand still.
    assert_eq!(out.cable_speed[3], 0.0);
    assert_eq!(out.cable_speed[1], ramp(0.0, hold_target(125.0, &hold), dv));
    assert!(out.cable_speed[1] > 0.0);
    assert_eq!(out.cable_speed[0], 0.0);
    for _ in 0..50 {
        let out = rig.cycle();
        assert_eq!(out.cable_speed[3], 0.0, "the suspect cable stays still");
        assert!(out.cable_speed[1] > 0.0);
    }
}

#[test]
fn the_hold_stops_from_the_measured_speed_at_the_drives_deceleration() {
    // The controller asked for full pay-out; the drive has only reached 0.03 m/s when
    // the fault comes. The hold starts from 0.03, not from 2.19 m/s.
    let config = Config::default().with_drive(20_000.0, 0.35, 13.09, 0.002);
    let mut rig = Rig::running(config);
    rig.commanded = [2.19, 0.0, 0.0, 0.0];
    rig.cycle();
    rig.measured[0] = 0.03;
    rig.al[0] = taut_runtime::supervisor::AlState::SafeOp;
    let out = rig.cycle();
    assert!(matches!(out.state, State::SafeHold { .. }));
    let dv = 13.09 * config.period_s();
    assert!(
        (out.cable_speed[0] - (0.03 - dv)).abs() < 1e-12,
        "{:?}",
        out.cable_speed
    );
}

#[test]
fn the_governor_limits_what_running_sends() {
    let config = Config::default().with_drive(20_000.0, 0.35, 13.09, 0.002);
    let g = config.governor;
    assert!(g.enabled);
    assert_eq!(g.u_limit, 125.0);
    let mut rig = Rig::running(config);
    // Full reel-in on a cable at 125 N, full pay-out on one at 10 N, a modest command on
    // the others.
    rig.forces = [125.0, 10.0, 60.0, 60.0];
    rig.commanded = [-2.19, 2.19, -0.02, 0.02];
    let out = rig.cycle();
    assert_eq!(out.state, State::Running);
    assert!(out.controller_in_use);
    // No model report: the governor uses its fallback length.
    let mut expected = rig.commanded;
    govern(&mut expected, &rig.forces, &[true; M], &[f64::NAN; M], &g);
    assert_eq!(out.cable_speed, expected);
    assert_eq!(expected[0], governed(-2.19, 125.0, f64::NAN, &g));
    assert_eq!(expected[1], governed(2.19, 10.0, f64::NAN, &g));
    // Every reel-in is limited by the tightest cable's room (none left at 125 N).
    assert_eq!(out.cable_speed[2], 0.0);
    assert_eq!(out.cable_speed[3], 0.02);
}

#[test]
fn the_length_drift_check_is_off_by_default_and_judges_change_since_enable() {
    let bound = drift_config().plausibility.length_drift.expect("on");
    // Off by default: a residual that moves 5 mm after enable (below the 10 mm length
    // tolerance) stops nothing, and the statistics still record the change.
    let mut rig = running_with(Config::default(), [60.0; M], enable_reports() + 20);
    for k in 0..100 {
        jitter(&mut rig, k);
        model(&mut rig).length_residual[1] = 5e-3;
        assert_eq!(rig.cycle().state, State::Running);
    }
    assert_eq!(rig.sup.drain_faults().count(), 0);
    assert!(
        (rig.sup.plausibility_stats().length_drift - 5e-3).abs() < 1e-12,
        "{:?}",
        rig.sup.plausibility_stats()
    );

    // On: a residual of 5 mm already there in the enable window (geometry error the
    // description carries) and moving within the enable window is the reference, not a
    // fault; after the window, a change just inside the bound is not a fault either…
    let mut rig = running_with(drift_config(), [60.0; M], 0);
    for k in 0..enable_reports() {
        jitter(&mut rig, k);
        model(&mut rig).length_residual[1] = 5e-3 + 1e-3 * f64::from(k % 3);
        assert_eq!(rig.cycle().state, State::Running, "report {k}");
    }
    let reference = model(&mut rig).length_residual[1];
    for k in 0..300 {
        jitter(&mut rig, k);
        model(&mut rig).length_residual[1] = reference + 0.99 * bound;
        assert_eq!(rig.cycle().state, State::Running, "report {k}");
    }
    assert_eq!(rig.sup.drain_faults().count(), 0);
    // …and one just past it is, on the cable it shows on.
    for k in 0..3 {
        jitter(&mut rig, k);
        model(&mut rig).length_residual[1] = reference - 1.01 * bound;
        rig.cycle();
    }
    let faults: Vec<_> = rig.sup.drain_faults().collect();
    assert!(
        matches!(faults.first().map(|f| f.cause), Some(Cause::LengthDrift { cable: 1, drift }) if drift < 0.0),
        "{faults:?}"
    );
}

#[test]
fn a_non_positive_length_drift_bound_is_refused() {
    for bad in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        let mut c = Config::default();
        c.plausibility.length_drift = Some(bad);
        assert!(c.validate().is_err(), "{bad}");
    }
}
