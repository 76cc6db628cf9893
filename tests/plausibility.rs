//! Plausibility in the controller (issue 14, item 1): the examples of one bad
//! sample that used to corrupt the closed loop silently — one cycle of a cable length at
//! 5e-324, at −l₀ or 0.1 m long (the pitch estimate was left at 4π or 10π for ever), a
//! 0.2 m encoder glitch with law A (the body sent tens of millimetres off its path, status
//! Ok), load-cell readings of 1–2 kN (the force PI wound up and the cables paid out at
//! 2 m/s) — each in the simulated plant of a paper scenario with the compiled controller of
//! the paper robot (configuration 1): now detected with its own status, held for the cycle,
//! and harmless to the closed loop (its tracking error after the glitch as without it).
//! Then the checks themselves at their bounds (the generated `plausibility`), the force
//! PI's anti-windup (the generated `drive`), the angles' branch, and the parameters'
//! validation (construction refuses, the step holds).
//!
//! `cargo test --release --test plausibility -- --ignored --nocapture` measures the maxima
//! behind the bounds over the 16 paper scenarios and a robustness sweep (`SWEEP_D` mm,
//! default 2): what `taut_core::control`'s "Plausibility" constants quote.

use std::path::Path;

use taut_core::control::{CableController, Law, Measurements, Mode, Reference, Status};
use taut_generated::paper_config1 as robot;
use taut_runtime::sensing::StretchCompensation;
use taut_sim::Scenario;
use taut_sim::plant::Plant;

/// A robot's compiled controller and its cable lengths at a pose.
type ControllerAndLengths = (Box<dyn CableController<3, 4>>, fn(&[f64; 3]) -> [f64; 4]);

/// A named edit of the controller's parameters.
type ParamsEdit = (&'static str, fn(&mut taut_core::control::Params<3>));

/// What a run gives the tests: per cycle the status, the true pose error (m, rad), the
/// pose estimate, the cable speed commands and the true tensions.
#[derive(Default)]
#[allow(dead_code)] // each test reads a different part
struct Run {
    status: Vec<Status>,
    error: Vec<[f64; 3]>,
    estimate: Vec<[f64; 3]>,
    speed: Vec<[f64; 4]>,
    tension: Vec<[f64; 4]>,
    /// What each cycle's measurements and estimate did (for the measurement test).
    stats: Vec<CycleStats>,
}

/// One cycle against the previous one (the first cycle: zero changes).
#[derive(Clone, Copy, Debug, Default)]
struct CycleStats {
    /// max |Δl_i| of the controller's input (m).
    length_change: f64,
    /// max |l_i(q̂) − l_i| (m).
    residual: f64,
    /// |Δq̂_k| (m, rad).
    pose_change: [f64; 3],
    /// max |Δu_i| of the readings (N).
    force_change: f64,
    /// The lowest and highest reading (N).
    lowest: f64,
    highest: f64,
    /// Every reading at least `TAUT_READING`.
    taut: bool,
}

/// The worst of many cycles; `_taut` over the cycles with every cable taut.
#[derive(Clone, Copy, Debug)]
struct Worst {
    length_change: f64,
    residual: f64,
    residual_taut: f64,
    pose_change: [f64; 3],
    pose_change_taut: [f64; 3],
    force_change: f64,
    lowest: f64,
    highest: f64,
}

impl Default for Worst {
    fn default() -> Self {
        Worst {
            length_change: 0.0,
            residual: 0.0,
            residual_taut: 0.0,
            pose_change: [0.0; 3],
            pose_change_taut: [0.0; 3],
            force_change: 0.0,
            lowest: f64::INFINITY,
            highest: f64::NEG_INFINITY,
        }
    }
}

impl Worst {
    fn add(&mut self, c: &CycleStats) {
        self.length_change = self.length_change.max(c.length_change);
        self.residual = self.residual.max(c.residual);
        self.force_change = self.force_change.max(c.force_change);
        self.lowest = self.lowest.min(c.lowest);
        self.highest = self.highest.max(c.highest);
        for k in 0..3 {
            self.pose_change[k] = self.pose_change[k].max(c.pose_change[k]);
        }
        if c.taut {
            self.residual_taut = self.residual_taut.max(c.residual);
            for k in 0..3 {
                self.pose_change_taut[k] = self.pose_change_taut[k].max(c.pose_change[k]);
            }
        }
    }

    fn line(&self) -> String {
        format!(
            "dl {:.2} mm, residual {:.2} mm (taut {:.2}), dq {:.2} / {:.2} mm {:.4} rad (taut \
             {:.2} / {:.2} mm {:.4} rad), du {:.1} N, u in [{:.2}, {:.1}] N",
            self.length_change * 1e3,
            self.residual * 1e3,
            self.residual_taut * 1e3,
            self.pose_change[0] * 1e3,
            self.pose_change[1] * 1e3,
            self.pose_change[2],
            self.pose_change_taut[0] * 1e3,
            self.pose_change_taut[1] * 1e3,
            self.pose_change_taut[2],
            self.force_change,
            self.lowest,
            self.highest
        )
    }
}

impl Run {
    fn max_error_after(&self, cycle: usize, k: usize) -> f64 {
        self.error[cycle..]
            .iter()
            .map(|e| e[k].abs())
            .fold(0.0, f64::max)
    }

    fn max_speed_after(&self, cycle: usize) -> f64 {
        self.speed[cycle..]
            .iter()
            .flatten()
            .map(|v| v.abs())
            .fold(0.0, f64::max)
    }
}

/// Where a glitch enters: the raw sensors (before the stretch compensation, as a load cell
/// or an encoder would give it) or the controller's input.
#[derive(Clone, Copy, PartialEq)]
enum At {
    Raw,
    Controller,
}

/// Runs `scenario` (a file of `scenarios/`) for `seconds` with the paper robot's compiled
/// controller in `mode` (law `law` when given), `glitch` editing the measurements of each
/// cycle (`at` says where).
fn run(
    scenario: &str,
    mode: Mode,
    law: Option<Law>,
    seconds: f64,
    at: At,
    mut glitch: impl FnMut(usize, &mut Measurements<4>),
) -> Run {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(scenario);
    let scenario = Scenario::load(&path).expect("scenario loads");
    run_loaded(&scenario, mode, law, seconds, at, &mut glitch)
}

fn run_loaded(
    scenario: &Scenario,
    mode: Mode,
    law: Option<Law>,
    seconds: f64,
    at: At,
    glitch: &mut dyn FnMut(usize, &mut Measurements<4>),
) -> Run {
    // The scenario's robot: configuration 1 (the tests) or 2 (the measurement).
    let (mut controller, lengths_of): ControllerAndLengths = match scenario.robot.name.as_str() {
        "paper-config2" => (
            Box::new(taut_generated::paper_config2::Controller::default()),
            taut_generated::paper_config2::cable_lengths,
        ),
        _ => (Box::new(robot::Controller::default()), robot::cable_lengths),
    };
    let params = controller.params_for(mode);
    let p = controller.params_mut();
    *p = params;
    p.u_min = scenario.limits.u_min;
    p.u_max = scenario.limits.u_max;
    if let Some(law) = law {
        p.law = law;
    }
    let sim_robot = &scenario.robot;
    let home = sim_robot.home_coordinates();
    let home_q: [f64; 3] = std::array::from_fn(|k| home[k]);
    let mut plant = Plant::new(sim_robot, &home, scenario.limits, &scenario.plant).expect("plant");
    controller.reset(home_q);
    let period = controller.period();
    let substeps = ((period / scenario.plant.step) * (1.0 - 1e-12))
        .ceil()
        .max(1.0) as usize;
    let h = period / substeps as f64;
    let drive = plant.robot().drive;
    let to_motor = drive.gear_ratio / drive.effective_radius();
    let active = sim_robot.dof.active().to_vec();
    let ea = sim_robot.cable_stiffness;
    let mut stretch: Option<StretchCompensation<4>> = None;
    let mut m = Measurements {
        lengths: [0.0; 4],
        cable_rates: [0.0; 4],
        forces: [0.0; 4],
    };
    let mut out = Run::default();
    let mut td = vec![0.0; 3];
    let cycles = (seconds / period).round() as usize;
    let mut last: Option<(Measurements<4>, [f64; 3])> = None;
    for k in 0..cycles {
        let t = k as f64 * period;
        plant.read_sensors(&mut m.lengths, &mut m.cable_rates, &mut m.forces);
        if at == At::Raw {
            glitch(k, &mut m);
        }
        stretch
            .get_or_insert_with(|| StretchCompensation::zeroed_at(m.lengths, m.forces, ea))
            .apply(&mut m.lengths, &m.forces);
        if at == At::Controller {
            glitch(k, &mut m);
        }
        let (x, xd, xdd, xddd) = scenario.trajectory.sample(t).restrict::<3>(&active);
        let y = controller.step(&m, &Reference { x, xd, xdd, xddd });
        let q = plant.q();
        {
            let l = lengths_of(&y.pose);
            let residual = (0..4)
                .map(|i| (l[i] - m.lengths[i]).abs())
                .fold(0.0, f64::max);
            let lowest = m.forces.iter().copied().fold(f64::INFINITY, f64::min);
            let mut c = CycleStats {
                residual,
                lowest,
                highest: m.forces.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                taut: lowest >= taut_core::control::TAUT_READING,
                ..CycleStats::default()
            };
            if let Some((lm, lq)) = &last {
                c.length_change = (0..4)
                    .map(|i| (m.lengths[i] - lm.lengths[i]).abs())
                    .fold(0.0, f64::max);
                c.force_change = (0..4)
                    .map(|i| (m.forces[i] - lm.forces[i]).abs())
                    .fold(0.0, f64::max);
                c.pose_change = std::array::from_fn(|k| (y.pose[k] - lq[k]).abs());
            }
            out.stats.push(c);
            last = Some((m, y.pose));
        }
        out.status.push(y.status);
        out.error.push(std::array::from_fn(|c| q[c] - x[c]));
        out.estimate.push(y.pose);
        out.speed.push(y.cable_speed);
        out.tension
            .push(std::array::from_fn(|i| plant.tensions()[i]));
        let motor: Vec<f64> = y.cable_speed.iter().map(|v| v * to_motor).collect();
        for s in 0..substeps {
            let push = scenario.disturbance_at(t + s as f64 * h, &plant.pose());
            for (d, &c) in td.iter_mut().zip(&active) {
                *d = -push[c];
            }
            plant.step_by(h, &motor, &td);
        }
        assert!(plant.is_finite(), "plant diverged at {t} s");
    }
    out
}

/// The glitch cycle: 5 s, on the circle's first turn (config1-circle-s1).
const GLITCH: usize = 5000;

/// One run with a glitch at [`GLITCH`] against the same run without, and the checks every
/// example shares: the glitch cycle has status `expected`, no other cycle faults (the
/// rejected sample costs one held cycle), the tracking error from the glitch on is the
/// run's without the glitch within 0.2 mm, the cable speeds within 0.1 m/s of it, and the
/// pitch estimate ends on its branch.
fn glitch_is_harmless(
    scenario: &str,
    mode: Mode,
    law: Option<Law>,
    at_cycle: usize,
    at: At,
    expected: Status,
    glitch: impl Fn(&mut Measurements<4>),
) -> Run {
    let seconds = (at_cycle as f64 * 1e-3 + 3.0).max(8.0);
    let clean = run(scenario, mode, law, seconds, at, |_, _| {});
    let bad = run(scenario, mode, law, seconds, at, |k, m| {
        if k == at_cycle {
            glitch(m)
        }
    });
    let what = format!("{scenario} {mode:?} {law:?} at {at_cycle}");
    assert_eq!(bad.status[at_cycle], expected, "{what}: the glitch cycle");
    let faults: Vec<usize> = (0..bad.status.len())
        .filter(|&k| k != at_cycle && bad.status[k].is_fault())
        .collect();
    assert!(faults.is_empty(), "{what}: other faults at {faults:?}");
    assert!(
        clean.status.iter().all(|s| !s.is_fault()),
        "{what}: the run without the glitch faulted"
    );
    for c in 0..2 {
        let (with, without) = (
            bad.max_error_after(at_cycle, c),
            clean.max_error_after(at_cycle, c),
        );
        assert!(
            with <= without + 2e-4,
            "{what}: coordinate {c}: {:.2} mm after the glitch, {:.2} mm without",
            with * 1e3,
            without * 1e3
        );
    }
    let (with, without) = (
        bad.max_speed_after(at_cycle),
        clean.max_speed_after(at_cycle),
    );
    assert!(
        with <= without + 0.1,
        "{what}: cable speed {with:.3} m/s after the glitch, {without:.3} without"
    );
    let beta = bad.estimate.last().unwrap()[2];
    assert!(
        beta.abs() < 0.1,
        "{what}: the pitch estimate ends at {beta} rad"
    );
    bad
}

#[test]
fn one_cycle_of_a_length_at_5e_324_is_a_length_spike_and_the_pitch_stays_on_its_branch() {
    // Before: the pitch estimate ended at 25.1 rad (8π, paper mode) or 18.8 rad (6π,
    // robust mode), status Ok (paper) or infeasible for the rest of the run.
    for mode in [Mode::Paper, Mode::Robust] {
        glitch_is_harmless(
            "config1-circle-s1.toml",
            mode,
            None,
            GLITCH,
            At::Controller,
            Status::LengthSpike,
            |m| m.lengths[0] = 5e-324,
        );
    }
}

#[test]
fn one_cycle_of_a_negated_length_is_a_length_spike_and_the_pitch_stays_on_its_branch() {
    // Before: the pitch estimate ended at −62.8 rad (−20π) or 50.3 rad (16π).
    for mode in [Mode::Paper, Mode::Robust] {
        glitch_is_harmless(
            "config1-circle-s1.toml",
            mode,
            None,
            GLITCH,
            At::Controller,
            Status::LengthSpike,
            |m| m.lengths[0] = -m.lengths[0],
        );
    }
}

#[test]
fn one_cycle_of_a_length_0_1_m_long_is_a_length_spike_and_the_pitch_stays_on_its_branch() {
    // Before: the paper mode's pitch estimate ended at 25.1 rad (8π), status Ok.
    for mode in [Mode::Paper, Mode::Robust] {
        glitch_is_harmless(
            "config1-circle-s1.toml",
            mode,
            None,
            GLITCH,
            At::Controller,
            Status::LengthSpike,
            |m| m.lengths[0] += 0.1,
        );
    }
}

#[test]
fn a_0_2_m_encoder_glitch_with_law_a_is_a_length_spike_and_the_body_stays_on_its_path() {
    // Before (law A, status Ok or infeasible, no fault): the body went 60 mm off the
    // circle after a glitch at 3 s, 61 mm off the rectangle after one at 10 s, 57 mm off
    // the pushed circle (s4) at 1 ms.
    for (scenario, at_cycle) in [
        ("config1-circle-s1.toml", 3000),
        ("config1-rectangle-s1.toml", 10000),
        ("config1-circle-s4.toml", 1),
    ] {
        glitch_is_harmless(
            scenario,
            Mode::Paper,
            Some(Law::Terminal),
            at_cycle,
            At::Controller,
            Status::LengthSpike,
            |m| m.lengths[0] += 0.2,
        );
    }
}

#[test]
fn one_load_cell_reading_of_1_to_2_kn_is_a_force_spike() {
    // The reading enters the stretch compensation too (it lengthens its cable's span by
    // 40–80 mm): the force spike is the cause, and the status says so.
    for force in [1000.0, 2000.0] {
        for mode in [Mode::Paper, Mode::Robust] {
            for at in [At::Raw, At::Controller] {
                glitch_is_harmless(
                    "config1-circle-s1.toml",
                    mode,
                    None,
                    GLITCH,
                    at,
                    Status::ForceSpike,
                    |m| m.forces[0] = force,
                );
            }
        }
    }
}

#[test]
fn a_load_cell_reading_1_5_kn_for_70_cycles_is_held_and_never_pins_the_cable_speed() {
    // Before: the force PI wound up; 416 (paper) and 730 (robust) cycles at more than
    // 1 m/s after the spike, the body 350 and 630 mm off its path, true tensions 1.1 and
    // 1.8 kN. Now every spiked cycle is a force spike and a hold (zero speed), and the run
    // goes on from where it stopped.
    for mode in [Mode::Paper, Mode::Robust] {
        let spiked = GLITCH..GLITCH + 70;
        let r = run(
            "config1-circle-s1.toml",
            mode,
            None,
            10.0,
            At::Raw,
            |k, m| {
                if spiked.contains(&k) {
                    m.forces[0] = 1500.0;
                }
            },
        );
        for k in spiked.clone() {
            assert_eq!(r.status[k], Status::ForceSpike, "{mode:?} cycle {k}");
            assert_eq!(r.speed[k], [0.0; 4], "{mode:?} cycle {k}: the hold");
        }
        let other = (0..r.status.len())
            .filter(|k| !spiked.contains(k) && r.status[*k].is_fault())
            .count();
        assert_eq!(other, 0, "{mode:?}: faults outside the spike");
        let fast = r.speed[GLITCH..]
            .iter()
            .filter(|s| s.iter().any(|v| v.abs() > 0.2))
            .count();
        assert_eq!(
            fast, 0,
            "{mode:?}: cycles faster than 0.2 m/s after the spike"
        );
        let worst = r
            .max_error_after(GLITCH, 0)
            .max(r.max_error_after(GLITCH, 1));
        assert!(worst < 5e-3, "{mode:?}: {:.1} mm off the path", worst * 1e3);
        let peak = r.tension[GLITCH..]
            .iter()
            .flatten()
            .fold(0.0_f64, |a, &b| a.max(b));
        assert!(peak < 130.0, "{mode:?}: true tension {peak:.0} N");
    }
}

/// Calls the generated drive layer of the paper robot `cycles` times with a constant
/// force error `u_s − u_meas`; the commands and the PI integral after each.
fn drive_for(error: f64, cycles: usize, pi0: [f64; 4]) -> Vec<([f64; 4], [f64; 4])> {
    let p = robot::params(Mode::Paper);
    let mut pi = pi0;
    (0..cycles)
        .map(|_| {
            let (speed, next) = robot::drive(
                &[60.0; 4],
                &[60.0 - error; 4],
                &[0.01; 4],
                &pi,
                p.force_kp,
                p.force_ki,
                p.max_cable_speed,
                p.period,
                0.0,
            );
            pi = next;
            (speed, next)
        })
        .collect()
}

#[test]
fn the_force_pi_does_not_wind_up_while_the_cable_speed_saturates() {
    let v = robot::params(Mode::Paper).max_cable_speed;
    // A reading 1.44 kN above the set-point for 200 cycles: the speed saturates at +v_max
    // (pay out) at once; the integral does not move further into that saturation (before:
    // 0.029 m/s per cycle, −2.19 m/s after 76 cycles).
    let out = drive_for(-1440.0, 200, [0.0; 4]);
    for (k, (speed, pi)) in out.iter().enumerate() {
        assert_eq!(*speed, [v; 4], "cycle {k}: saturated pay-out");
        assert_eq!(*pi, [0.0; 4], "cycle {k}: the integral held");
    }
    // The error gone, the command is the feed-forward at once (before: pinned at v_max
    // until the integral unwound, over seconds).
    let (speed, _) = drive_for(0.0, 1, out.last().unwrap().1)[0];
    assert_eq!(speed, [0.01; 4]);
    // The same reeling in: a reading 1.44 kN below the set-point.
    let out = drive_for(1440.0, 200, [0.0; 4]);
    assert!(out.iter().all(|(s, pi)| *s == [-v; 4] && *pi == [0.0; 4]));
    // Out of saturation it integrates as before: k_i e T per cycle.
    let p = robot::params(Mode::Paper);
    let out = drive_for(2.0, 10, [0.0; 4]);
    let expected = 10.0 * p.force_ki * 2.0 * p.period;
    assert!((out[9].1[0] - expected).abs() < 1e-15, "{:?}", out[9].1);
    // A wound integral may move back out of the saturation: a saturated pay-out command
    // with the integral below zero and an error that raises it.
    let wound = [-v; 4];
    let (_, pi) = drive_for(-1000.0, 1, wound)[0];
    assert_eq!(pi, wound, "held: the error pushes deeper");
    let (_, pi) = drive_for(100.0, 1, wound)[0];
    assert!(pi[0] > wound[0], "released: {pi:?}");
}

/// The generated checks of the paper robot on one sample against a last accepted one
/// at home; returns the check code.
fn check_of(edit: impl FnOnce(&mut Sample)) -> f64 {
    let home = robot::defaults::HOME;
    let p = robot::params(Mode::Paper);
    let mut s = Sample {
        q: home,
        lengths: robot::cable_lengths(&home),
        forces: [66.0, 66.0, 15.0, 15.0],
        lengths_last: robot::cable_lengths(&home),
        forces_last: [66.0, 66.0, 15.0, 15.0],
        q_last: home,
        qd_last: [0.0; 3],
        xd: home,
        first: 0.0,
        cycles: 1.0,
        period: p.period,
        u_max: p.u_max,
        v_max: p.max_cable_speed,
    };
    edit(&mut s);
    robot::plausibility(
        &s.q,
        &s.lengths,
        &s.forces,
        &s.lengths_last,
        &s.forces_last,
        &s.q_last,
        &s.qd_last,
        &s.xd,
        s.first,
        s.cycles,
        s.period,
        s.u_max,
        s.v_max,
    )
    .1
}

struct Sample {
    q: [f64; 3],
    lengths: [f64; 4],
    forces: [f64; 4],
    lengths_last: [f64; 4],
    forces_last: [f64; 4],
    q_last: [f64; 3],
    qd_last: [f64; 3],
    xd: [f64; 3],
    first: f64,
    cycles: f64,
    period: f64,
    u_max: f64,
    v_max: f64,
}

#[test]
fn each_plausibility_check_fails_just_past_its_bound_and_not_before() {
    use taut_core::control::{
        FK_RESIDUAL_MAX, FORCE_JUMP, FORCE_READING_MAX, FORCE_READING_MIN, LENGTH_SPIKE_TOLERANCE,
        POSE_JUMP_ANGLE, POSE_JUMP_LENGTH,
    };
    assert_eq!(check_of(|_| {}), 0.0, "home, at rest");
    let p = robot::params(Mode::Paper);
    let wind = p.max_cable_speed * p.period + LENGTH_SPIKE_TOLERANCE;
    // Length spike (2): what the drive winds in the elapsed periods, plus the tolerance.
    // (The sample's own pose is kept at home: the residual stays below its bound.)
    assert_eq!(check_of(|s| s.lengths[1] += 0.99 * wind), 0.0);
    assert_eq!(check_of(|s| s.lengths[1] += 1.01 * wind), 2.0);
    assert_eq!(check_of(|s| s.lengths[1] -= 1.01 * wind), 2.0);
    assert_eq!(
        check_of(|s| {
            s.lengths[1] += 2.9 * wind;
            s.cycles = 3.0;
        }),
        0.0,
        "three periods since the last accepted sample"
    );
    assert_eq!(
        check_of(|s| {
            s.lengths[1] += 1.01 * wind;
            s.first = 1.0;
        }),
        0.0,
        "no sample accepted since the reset"
    );
    // Force spike (1): a jump of u_max, or a reading outside [−1, 5] u_max.
    let jump = FORCE_JUMP * p.u_max;
    assert_eq!(check_of(|s| s.forces[2] += 0.99 * jump), 0.0);
    assert_eq!(check_of(|s| s.forces[2] += 1.01 * jump), 1.0);
    assert_eq!(check_of(|s| s.forces[2] -= 1.01 * jump), 1.0);
    assert_eq!(
        check_of(|s| {
            s.forces[2] += 1.01 * jump;
            s.first = 1.0;
        }),
        0.0,
        "no jump test after a reset"
    );
    for (reading, check) in [
        (FORCE_READING_MAX * p.u_max * 1.001, 1.0),
        (FORCE_READING_MIN * p.u_max * 1.001, 1.0),
    ] {
        assert_eq!(
            check_of(|s| {
                s.forces[0] = reading;
                s.forces_last[0] = reading;
                s.first = 1.0;
            }),
            check,
            "reading {reading} N"
        );
    }
    // The force spike comes first: a load-cell spike also moves its stretch-compensated
    // length.
    assert_eq!(
        check_of(|s| {
            s.forces[0] = 1500.0;
            s.lengths[0] += 0.06;
        }),
        1.0
    );
    // Length residual (3): lengths no pose fits, even on the first cycle after a reset.
    assert_eq!(
        check_of(|s| {
            s.lengths[3] += 0.99 * FK_RESIDUAL_MAX;
            s.first = 1.0;
        }),
        0.0
    );
    assert_eq!(
        check_of(|s| {
            s.lengths[3] += 1.01 * FK_RESIDUAL_MAX;
            s.first = 1.0;
        }),
        3.0
    );
    // Pose jump (4): the estimate moved further than the rate and the bound allow.
    let moved = |s: &mut Sample, k: usize, d: f64| {
        s.q[k] += d;
        s.lengths = robot::cable_lengths(&s.q);
        s.lengths_last = s.lengths;
    };
    assert_eq!(check_of(|s| moved(s, 0, 0.99 * POSE_JUMP_LENGTH)), 0.0);
    assert_eq!(check_of(|s| moved(s, 0, 1.01 * POSE_JUMP_LENGTH)), 4.0);
    assert_eq!(check_of(|s| moved(s, 2, 0.99 * POSE_JUMP_ANGLE)), 0.0);
    assert_eq!(check_of(|s| moved(s, 2, -1.01 * POSE_JUMP_ANGLE)), 4.0);
    assert_eq!(
        check_of(|s| {
            moved(s, 1, 0.03);
            s.qd_last[1] = 15.0; // 15 mm per period on top of the 20 mm
        }),
        0.0
    );
    assert_eq!(
        check_of(|s| {
            moved(s, 1, 1.01 * POSE_JUMP_LENGTH);
            s.first = 1.0;
        }),
        0.0
    );
}

#[test]
fn a_pitch_estimate_whole_turns_off_comes_back_to_its_branch() {
    // The estimate, reset 2 turns off (the same physical pose: l(x) is 2π-periodic in the
    // pitch), steps back by one turn per cycle to within π of the reference; the x and z
    // estimates are untouched.
    let home = robot::defaults::HOME;
    let mut c = robot::Controller::default();
    c.reset([home[0], home[1], home[2] + 2.0 * std::f64::consts::TAU]);
    let m = Measurements {
        lengths: robot::cable_lengths(&home),
        cable_rates: [0.0; 4],
        forces: [66.0, 66.0, 15.0, 15.0],
    };
    let r = Reference::at_rest(home);
    let mut betas = Vec::new();
    for _ in 0..4 {
        let out = c.step(&m, &r);
        assert!(!out.status.is_fault(), "{:?}", out.status);
        betas.push(out.pose[2]);
        assert!((out.pose[0] - home[0]).abs() < 1e-9 && (out.pose[1] - home[1]).abs() < 1e-9);
    }
    assert!((betas[0] - std::f64::consts::TAU).abs() < 1e-6, "{betas:?}");
    for b in &betas[1..] {
        assert!(b.abs() < 1e-6, "{betas:?}");
    }
    // At π + 0.1 from the reference it is brought back to −π + 0.1.
    let mut c = robot::Controller::default();
    let off = std::f64::consts::PI + 0.1;
    c.reset([home[0], home[1], off]);
    let q = [home[0], home[1], off];
    let m = Measurements {
        lengths: robot::cable_lengths(&q),
        ..m
    };
    let b = c.step(&m, &r).pose[2];
    assert!((b - (off - std::f64::consts::TAU)).abs() < 1e-9, "{b}");
}

#[test]
fn the_first_cycle_after_a_reset_rejects_lengths_no_pose_fits() {
    // No sample to compare with: the length residual catches a cable reading 5e-324, its
    // negative length or one 0.3 m too long at once. (A single cable's error δ leaves a
    // residual of about n_i² δ, n the unit null vector of Jᵀ — n_i² = 0.25 on this robot:
    // the fit moves the pose to absorb the rest — so at the first cycle an error below
    // FK_RESIDUAL_MAX / 0.25 = 0.2 m need not be caught (from 0.1 m the four Gauss–Newton
    // steps from home may not converge and leave a residual that is); after it, the length
    // spike catches 3.2 mm.)
    let home = robot::defaults::HOME;
    let good = Measurements {
        lengths: robot::cable_lengths(&home),
        cable_rates: [0.0; 4],
        forces: [66.0, 66.0, 15.0, 15.0],
    };
    let r = Reference::at_rest(home);
    let v = robot::null_space(&home);
    let share = v[0] * v[0] / v.iter().map(|x| x * x).sum::<f64>();
    assert!((0.15..0.35).contains(&share), "n_0² = {share}");
    for bad in [5e-324, -good.lengths[0], good.lengths[0] + 0.3] {
        for mode in [Mode::Paper, Mode::Robust] {
            let mut c = robot::Controller::new(robot::params(mode)).expect("valid");
            let mut m = good;
            m.lengths[0] = bad;
            let out = c.step(&m, &r);
            assert_eq!(out.status, Status::LengthResidual, "{mode:?} {bad}");
            assert_eq!(out.cable_speed, [0.0; 4]);
            assert_eq!(c.pose(), home, "the estimate kept");
            assert_eq!(c.step(&good, &r).status, Status::Ok, "then a good sample");
        }
    }
    // The limit, kept visible: 0.05 m too long at the first cycle is absorbed by the fit
    // (the paper robot's weakly determined pitch takes it: the estimate tilts by about
    // 0.4 rad, every residual under 11 mm); only the next cycles' comparisons catch more.
    let mut c = robot::Controller::default();
    let mut m = good;
    m.lengths[0] += 0.05;
    let status = c.step(&m, &r).status;
    assert!(!status.is_fault(), "{status:?}");
    assert!(c.pose()[2].abs() > 0.1, "the pitch took it: {:?}", c.pose());
}

#[test]
fn invalid_parameters_are_refused_at_construction_and_held_in_the_step() {
    let edits: [ParamsEdit; 5] = [
        ("u_min", |p| p.u_min = -50.0),
        ("period", |p| p.period = 0.0),
        ("u_min", |p| p.u_min = p.u_max),
        ("alpha", |p| p.alpha[2] = f64::NAN),
        ("force_ki", |p| p.force_ki = f64::INFINITY),
    ];
    let home = robot::defaults::HOME;
    let m = Measurements {
        lengths: robot::cable_lengths(&home),
        cable_rates: [0.0; 4],
        forces: [66.0, 66.0, 15.0, 15.0],
    };
    let r = Reference::at_rest(home);
    let program = std::sync::Arc::new(
        taut_modelgen::interpreted::controller_program(
            &taut_model::load(
                &Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/paper-config1.toml"),
            )
            .expect("loads"),
        )
        .expect("program"),
    );
    for (field, edit) in edits {
        for mode in [Mode::Paper, Mode::Robust] {
            let mut p = robot::params(mode);
            edit(&mut p);
            // Construction: the field named, no controller.
            let e = robot::Controller::new(p).expect_err("refused");
            assert_eq!(e.field, field);
            let e = taut_interp::Interpreted::<3, 4>::with_params(program.clone(), p)
                .expect_err("refused");
            assert!(e.to_string().contains(field), "{e}");
            // Set after construction: the step holds, the state kept, then runs again.
            let mut c = robot::Controller::new(robot::params(mode)).expect("valid");
            assert_eq!(c.step(&m, &r).status, Status::Ok);
            let before = c.pose();
            let good = *c.params();
            *c.params_mut() = p;
            let out = c.step(&m, &r);
            assert_eq!(out.status, Status::ParamsFault, "{field}");
            assert_eq!(out.cable_speed, [0.0; 4]);
            assert_eq!(c.pose(), before);
            *c.params_mut() = good;
            assert_eq!(c.step(&m, &r).status, Status::Ok);
        }
    }
}

#[test]
fn every_generated_robot_s_parameters_are_valid_in_both_modes() {
    struct Check;
    impl taut_core::control::ControllerVisitor for Check {
        type Output = Result<(), String>;
        fn visit<const N: usize, const M: usize, C: CableController<N, M>>(
            self,
            c: C,
        ) -> Self::Output {
            for mode in [Mode::Robust, Mode::Paper] {
                c.params_for(mode)
                    .validate()
                    .map_err(|e| format!("{mode:?}: {e}"))?;
            }
            c.params().validate().map_err(|e| e.to_string())
        }
    }
    for name in taut_generated::ROBOTS {
        taut_generated::visit_controller(name, Check)
            .expect("generated")
            .unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

/// The measurement behind the bounds (module docs): per paper scenario and mode, nominal and `SWEEP_D`-mm sweep samples, the largest per-period length change,
/// FK residual, pose-estimate change and load-cell change, and the reading range; every
/// fault cycle is printed (none, in the runs the bounds were set on).
#[test]
#[ignore = "a measurement (minutes): cargo test --release --test plausibility -- --ignored"]
fn measure_what_the_bounds_must_allow() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .expect("scenarios/")
        .map(|e| e.expect("entry").path())
        .filter(|p| {
            p.extension().is_some_and(|e| e == "toml")
                && p.file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with("config"))
        })
        .collect();
    files.sort();
    let d: f64 = std::env::var("SWEEP_D").map_or(2.0, |v| v.parse().expect("SWEEP_D in mm"));
    let samples: i64 = std::env::var("SAMPLES").map_or(20, |v| v.parse().expect("SAMPLES"));
    let config = taut_sim::sweep::SweepConfig::new(samples, 1, d).expect("sweep");
    let mut all = Worst::default();
    for f in &files {
        let base = Scenario::load(f).expect("loads");
        for mode in [Mode::Paper, Mode::Robust] {
            for k in 0..=samples as usize {
                let sc = if k == 0 {
                    base.clone()
                } else {
                    taut_sim::sweep::sample_scenario(&base, &config, k - 1).0
                };
                let home = sc.robot.home_coordinates();
                if Plant::new(&sc.robot, &home, sc.limits, &sc.plant).is_err() {
                    continue; // the sweep refuses it too (limits the description cannot start in)
                }
                let r = run_loaded(&sc, mode, None, sc.duration, At::Controller, &mut |_, _| {});
                let mut w = Worst::default();
                for c in r.stats.iter().skip(1) {
                    w.add(c);
                    all.add(c);
                }
                let faults: Vec<(usize, Status)> = (0..r.status.len())
                    .filter(|&k| r.status[k].is_fault())
                    .map(|k| (k, r.status[k]))
                    .take(5)
                    .collect();
                println!(
                    "{} {mode:?} sample {k}: {}, z max {:.1} mm, faults {faults:?}",
                    base.name,
                    w.line(),
                    r.max_error_after(0, 1) * 1e3
                );
            }
        }
    }
    println!("all: {}", all.line());
}
