//! `FB_Controller` (the emitted ST, executed) and the compiled Rust controller run the same
//! closed loop in lockstep — 10⁴ cycles for every robot of the compiled registry
//! (`taut_generated::ROBOTS`: redundancy 1 with the closed-form `FB_Redistribute`, r ≥ 2
//! with the active-set one and its warm start) — and agree bit for bit (`f64::to_bits`)
//! every cycle: every output (cable speeds, forces, wrench, pose, rates, disturbance,
//! status) and the persistent pose estimate (the observer, law, PI and active-set states
//! are private to the Rust; any difference in them shows in the next outputs). The loop
//! tracks a 2 cm circle on a servo-like plant (the body follows the reference with a lag
//! and a wobble; encoders and load cells are noisy; the measured forces are the last
//! commanded ones) and goes through the events a PLC sees: NaN and infinite inputs (input
//! faults), absurd forces, single-sample length and force spikes (the plausibility checks),
//! parameters broken online (`fPeriod = 0`, `fUMin < 0`, a NaN gain, an infinite slack
//! floor: a ParamsFault) and restored, a `Reset` elsewhere, a switch between the laws,
//! u_min raised near u_max (into infeasibility: the fallback; under law B and again under
//! law C) and lowered online, the
//! period changed.

mod support;

use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use support::same;
use taut_core::control::{
    CableController, ControllerVisitor, Law, Measurements, Mode, ObserverInput, Reference, Status,
};

const CYCLES: usize = 10_000;

/// Compares one cycle; returns the first difference.
fn compare(cycle: usize, names: &[(&str, &[f64], &[f64])]) -> Result<(), String> {
    for (name, rust, st) in names {
        assert_eq!(rust.len(), st.len(), "{name}");
        for (i, (r, s)) in rust.iter().zip(*st).enumerate() {
            if !same(*r, *s) {
                return Err(format!(
                    "cycle {cycle}: {name}[{i}]: Rust {r:e} ({:#x}), ST {s:e} ({:#x})",
                    r.to_bits(),
                    s.to_bits()
                ));
            }
        }
    }
    Ok(())
}

/// One robot's lockstep run.
struct Lockstep {
    name: &'static str,
}

/// What a run saw: the statuses (ok, infeasible, degenerate, input fault, output fault,
/// params fault, length spike, force spike, length residual, pose jump) and the LREAL
/// operations of `FB_Controller` per cycle (total and most).
#[derive(Debug, PartialEq, Eq, PartialOrd, Ord)]
struct Run {
    statuses: [usize; 10],
    /// Infeasible cycles under law C.
    compliant_infeasible: usize,
    operations: u64,
    max_operations: u64,
}

impl ControllerVisitor for Lockstep {
    type Output = Run;

    fn visit<const N: usize, const M: usize, C: CableController<N, M>>(self, rust: C) -> Run {
        lockstep::<N, M, C>(self.name, rust)
    }
}

fn lockstep<const N: usize, const M: usize, C: CableController<N, M>>(
    name: &str,
    mut rust: C,
) -> Run {
    let module = name.replace('-', "_");
    let program = support::load(&module);
    let model = taut_generated::by_name(name).expect("in the registry");
    let cable_lengths = |q: &[f64; N]| -> [f64; M] {
        let mut l = [0.0; M];
        model.cable_lengths(q, &mut l).expect("dimensions");
        l
    };
    let cable_rates = |q: &[f64; N], qd: &[f64; N]| -> [f64; M] {
        let mut j = vec![0.0; M * N];
        model.jacobian(q, &mut j).expect("dimensions");
        std::array::from_fn(|i| (0..N).map(|k| j[i * N + k] * qd[k]).sum())
    };
    let mut fb = program.instance("FB_Controller").unwrap();
    // The paper mode first (this plant is a kinematic servo, deaf to forces, on which
    // law C's observer-driven compliance drifts), law C from cycle 5000.
    let home = rust.pose();
    let paper = rust.params_for(Mode::Paper);
    *rust.params_mut() = paper;
    rust.reset(home);
    let mut rng = SmallRng::seed_from_u64(7);
    let mut pose = home;
    let mut forces = rust
        .step(
            &Measurements {
                lengths: cable_lengths(&home),
                cable_rates: [0.0; M],
                forces: [0.0; M],
            },
            &Reference::at_rest(home),
        )
        .forces;
    // The ST's first call (reset at home, then the same step).
    let set = |fb: &mut stinterp::Instance, input: &str, v: &[f64]| {
        fb.set(&program, input, v)
            .unwrap_or_else(|e| panic!("{name}: {e}"))
    };
    set(&mut fb, "nLaw", &[f64::from(paper.law.code())]);
    set(&mut fb, "fObserverMeasured", &[0.0]);
    set(&mut fb, "fSlackFloor", &[0.0]);
    set(&mut fb, "aLengths", &cable_lengths(&home));
    set(&mut fb, "aCableRates", &[0.0; M]);
    set(&mut fb, "aForcesMeas", &[0.0; M]);
    set(&mut fb, "aPoseRef", &home);
    for r in ["aVelRef", "aAccRef", "aJerkRef"] {
        set(&mut fb, r, &[0.0; N]);
    }
    fb.run(&program).unwrap_or_else(|e| panic!("{name}: {e}"));
    let mut statuses = [0usize; 10];
    let mut compliant_infeasible = 0usize;
    let (mut operations, mut max_operations) = (0u64, 0u64);
    let mut rates = [0.0; M];
    let mut t = 0.0;
    // Near u_max: every robot's box is then too small for its wrench (the fallback).
    let u_high = 0.95 * paper.u_max;
    for cycle in 0..CYCLES {
        // Online changes, on both sides.
        match cycle {
            // u_min near u_max (into infeasibility: the fallback) under law B, and at
            // 5 400 under law C (from 5 000), and back.
            2_000 | 5_400 => {
                rust.params_mut().u_min = u_high;
                set(&mut fb, "fUMin", &[u_high]);
            }
            2_600 | 5_600 => {
                rust.params_mut().u_min = paper.u_min;
                set(&mut fb, "fUMin", &[paper.u_min]);
            }
            // Parameters broken online (a held ParamsFault), then restored.
            1_500 => {
                rust.params_mut().period = 0.0;
                set(&mut fb, "fPeriod", &[0.0]);
            }
            1_503 => {
                rust.params_mut().period = paper.period;
                set(&mut fb, "fPeriod", &[paper.period]);
            }
            2_800 => {
                rust.params_mut().u_min = -50.0;
                set(&mut fb, "fUMin", &[-50.0]);
            }
            2_803 => {
                rust.params_mut().u_min = paper.u_min;
                set(&mut fb, "fUMin", &[paper.u_min]);
            }
            3_500 => {
                let mut alpha = paper.alpha;
                alpha[N - 1] = f64::NAN;
                rust.params_mut().alpha = alpha;
                set(&mut fb, "aAlpha", &alpha);
            }
            3_501 => {
                rust.params_mut().alpha = paper.alpha;
                set(&mut fb, "aAlpha", &paper.alpha);
            }
            3_700 => {
                rust.params_mut().slack_floor = f64::INFINITY;
                set(&mut fb, "fSlackFloor", &[f64::INFINITY]);
            }
            3_701 => {
                rust.params_mut().slack_floor = 0.0;
                set(&mut fb, "fSlackFloor", &[0.0]);
            }
            4_000 => {
                let start: [f64; N] =
                    std::array::from_fn(|k| home[k] + rng.random_range(-0.005..0.005));
                rust.reset(start);
                fb.call_method(&program, "Reset", &start)
                    .unwrap_or_else(|e| panic!("{name}: {e}"));
                pose = start;
            }
            5_000 => {
                // Law C with the observer on the load cells and the slack floor.
                let p = rust.params_mut();
                p.law = Law::Compliant;
                p.observer = ObserverInput::Measured;
                p.slack_floor = 20.0;
                set(&mut fb, "nLaw", &[2.0]);
                set(&mut fb, "fObserverMeasured", &[1.0]);
                set(&mut fb, "fSlackFloor", &[20.0]);
            }
            6_000 => {
                let p = rust.params_mut();
                p.law = Law::Terminal;
                p.observer = ObserverInput::Commanded;
                p.slack_floor = 0.0;
                set(&mut fb, "nLaw", &[1.0]);
                set(&mut fb, "fObserverMeasured", &[0.0]);
                set(&mut fb, "fSlackFloor", &[0.0]);
            }
            7_000 => {
                rust.params_mut().law = Law::Integral;
                set(&mut fb, "nLaw", &[0.0]);
            }
            8_000 => {
                rust.params_mut().period = 2.0 * paper.period;
                set(&mut fb, "fPeriod", &[2.0 * paper.period]);
            }
            _ => {}
        }
        let dt = rust.params().period;
        // A 2 cm circle in the first two translations at 0.5 Hz, smooth to the jerk.
        let w = std::f64::consts::PI;
        let (s, c) = (w * t).sin_cos();
        let mut reference = Reference::at_rest(home);
        let amp = 0.02 * (1.0 - (-t).exp());
        reference.x[0] += amp * s;
        reference.xd[0] = amp * w * c;
        reference.xdd[0] = -amp * w * w * s;
        reference.xddd[0] = -amp * w * w * w * c;
        reference.x[1] += amp * (1.0 - c);
        reference.xd[1] = amp * w * s;
        reference.xdd[1] = amp * w * w * c;
        reference.xddd[1] = -amp * w * w * w * s;
        let mut lengths = cable_lengths(&pose);
        for l in &mut lengths {
            *l += rng.random_range(-2e-6..2e-6);
        }
        let mut measured_forces = forces;
        for f in &mut measured_forces {
            *f += rng.random_range(-0.5..0.5);
        }
        let mut measurements = Measurements {
            lengths,
            cable_rates: rates,
            forces: measured_forces,
        };
        // Faults and absurd inputs every now and then.
        if cycle % 997 == 500 {
            measurements.lengths[cycle % M] = f64::NAN;
        }
        if cycle % 1499 == 700 {
            reference.xdd[0] = f64::INFINITY;
        }
        if cycle % 1999 == 900 {
            measurements.forces[0] = 1e300;
        }
        // Single-sample spikes the plausibility checks reject.
        if cycle % 1301 == 600 {
            measurements.lengths[0] += 0.1;
        }
        if cycle % 1601 == 800 {
            measurements.lengths[M - 1] = 5e-324;
        }
        if cycle % 1201 == 1000 {
            measurements.forces[M - 1] += 2000.0;
        }
        let out = rust.step(&measurements, &reference);
        set(&mut fb, "aLengths", &measurements.lengths);
        set(&mut fb, "aCableRates", &measurements.cable_rates);
        set(&mut fb, "aForcesMeas", &measurements.forces);
        set(&mut fb, "aPoseRef", &reference.x);
        set(&mut fb, "aVelRef", &reference.xd);
        set(&mut fb, "aAccRef", &reference.xdd);
        set(&mut fb, "aJerkRef", &reference.xddd);
        let before = program.operations();
        fb.run(&program)
            .unwrap_or_else(|e| panic!("{name}, cycle {cycle}: {e}"));
        let ops = program.operations() - before;
        operations += ops;
        max_operations = max_operations.max(ops);
        let get = |output: &str| fb.get(&program, output).unwrap();
        let status = [out.status as u8 as f64];
        compare(
            cycle,
            &[
                ("cable_speed", &out.cable_speed, &get("aCableSpeed")),
                ("forces", &out.forces, &get("aForces")),
                ("wrench", &out.wrench, &get("aWrench")),
                ("pose", &out.pose, &get("aPose")),
                ("rate", &out.rate, &get("aVel")),
                ("disturbance", &out.disturbance, &get("aDisturbance")),
                ("status", &status, &get("eStatus")),
                ("state: pose estimate", &rust.pose(), &get("aEstimate")),
            ],
        )
        .unwrap_or_else(|e| panic!("{name}: {e}"));
        statuses[out.status as usize] += 1;
        if (5_000..6_000).contains(&cycle) && out.status == Status::Infeasible {
            compliant_infeasible += 1;
        }
        if !out.status.is_fault() {
            forces = out.forces;
        }
        // The plant: a stiff servo that follows the reference with a lag and a small
        // wobble; the encoders see its lengths and rates.
        let previous = pose;
        for k in 0..N {
            pose[k] += 0.05 * (reference.x[k] - pose[k]) + rng.random_range(-2e-6..2e-6);
            if !reference.x[k].is_finite() {
                pose[k] = previous[k];
            }
        }
        let qd: [f64; N] = std::array::from_fn(|k| (pose[k] - previous[k]) / dt);
        rates = cable_rates(&pose, &qd);
        t += dt;
    }
    Run {
        statuses,
        compliant_infeasible,
        operations,
        max_operations,
    }
}

#[test]
fn every_robot_controller_fb_equals_rust_every_cycle() {
    let robots = taut_generated::ROBOTS;
    assert!(robots.len() >= 8, "{robots:?}");
    // The robots on every core (each run is independent).
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..threads.min(robots.len()) {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(&name) = robots.get(k) else { break };
                    let run = taut_generated::visit_controller(name, Lockstep { name })
                        .expect("in the registry");
                    results.lock().unwrap().push((name, run));
                }
            });
        }
    });
    let mut results = results.into_inner().unwrap();
    results.sort();
    assert_eq!(results.len(), robots.len());
    for (name, run) in &results {
        let model = taut_generated::by_name(name).unwrap();
        let statuses = run.statuses;
        eprintln!(
            "{name} (redundancy {}): {CYCLES} cycles bit-identical; statuses (ok, infeasible, \
             degenerate, input fault, output fault, params fault, length spike, force spike, \
             length residual, pose jump) {statuses:?}; FB_Controller LREAL \
             operations per cycle {:.0} mean, {} max",
            model.redundancy(),
            run.operations as f64 / CYCLES as f64,
            run.max_operations
        );
        assert!(statuses[0] > CYCLES / 2, "{name}: mostly ok: {statuses:?}");
        assert!(
            statuses[3] > 0,
            "{name}: input faults exercised: {statuses:?}"
        );
        assert!(
            statuses[1] > 0,
            "{name}: the infeasible fallback exercised: {statuses:?}"
        );
        assert!(
            run.compliant_infeasible > 0,
            "{name}: law C through the infeasible fallback exercised: {statuses:?}"
        );
        for (code, what) in [
            (5, "params faults"),
            (6, "length spikes"),
            (7, "force spikes"),
        ] {
            assert!(statuses[code] > 0, "{name}: {what} exercised: {statuses:?}");
        }
    }
    assert!(
        results
            .iter()
            .any(|(n, _)| taut_generated::by_name(n).unwrap().redundancy() >= 2),
        "a robot of redundancy >= 2 is among them"
    );
}

/// A known difference, kept visible: a finite but absurd input (a 10³⁰⁰ m cable length)
/// overflows inside the forward kinematics. The Rust computes on (∞ and NaN) and the
/// plausibility checks reject the sample (no pose fits the lengths: `LengthResidual`, a
/// hold); on a PLC whose invalid-operation exception is enabled, the `0 · ∞` in the forward
/// kinematics stops the task first — the interpreter reports it as that exception. Inputs
/// within physical ranges never get there.
#[test]
fn an_absurd_finite_length_is_a_length_residual_in_rust_and_an_invalid_operation_in_st() {
    use taut_generated::paper_config1 as g;
    let program = support::load("paper_config1");
    let mut fb = program.instance("FB_Controller").unwrap();
    let mut rust = g::Controller::default();
    let mut lengths = g::cable_lengths(&g::defaults::HOME);
    lengths[0] = 1e300;
    let measured = g::Measurements {
        lengths,
        cable_rates: [0.0; g::M],
        forces: [50.0; g::M],
    };
    let reference = g::Reference::at_rest(g::defaults::HOME);
    let out = rust.step(&measured, &reference);
    assert_eq!(out.status, taut_core::control::Status::LengthResidual);
    assert_eq!(out.cable_speed, [0.0; g::M], "the hold");
    fb.set(&program, "aLengths", &lengths).unwrap();
    fb.set(&program, "aForcesMeas", &[50.0; g::M]).unwrap();
    fb.set(&program, "aPoseRef", &g::defaults::HOME).unwrap();
    let e = fb.run(&program).unwrap_err();
    assert_eq!(e.rule, stinterp::Rule::InvalidOperation, "{e}");
}
