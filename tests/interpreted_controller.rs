//! The interpreted controller (`taut-interp`, programs built in-process by
//! `taut_modelgen::interpreted`) against the compiled one (`taut-generated`), for every
//! robot in `robots/` (the folder is listed, not a hand-written list): both run the same
//! closed loop in lockstep for 10⁴ cycles and agree bit for bit (`f64::to_bits`) on every
//! output and on the pose estimate, through the events a controller sees: NaN and
//! infinite inputs, an absurd force reading, single-sample length and force spikes (the
//! plausibility checks), parameters broken online (`period = 0`, `u_min < 0`, a NaN gain)
//! and restored, u_min raised into infeasibility and lowered back, a reset elsewhere, law switches (B or A → C, into infeasibility and back, → A → B), the observer input and
//! slack floor changed, the period doubled. The plant is a stiff servo that follows the
//! reference with a lag and a wobble, measured through the reference model's cable lengths
//! with noise; the measured forces are the last commanded ones with noise.

use std::path::PathBuf;
use std::sync::Arc;

use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use taut_core::control::{
    CableController, ControllerVisitor, Law, Measurements, Mode, ObserverInput, Output, Reference,
    Status,
};
use taut_interp::{ControllerProgram, Interpreted};
use taut_model::Robot;

const CYCLES: usize = 10_000;

fn robots() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("robots");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("robots/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 7, "robots/ has the robots: {files:?}");
    files
}

/// First differing scalar of two outputs, if any.
fn difference<const N: usize, const M: usize>(
    a: &Output<N, M>,
    b: &Output<N, M>,
) -> Option<String> {
    let fields: [(&str, &[f64], &[f64]); 6] = [
        ("cable_speed", &a.cable_speed, &b.cable_speed),
        ("forces", &a.forces, &b.forces),
        ("wrench", &a.wrench, &b.wrench),
        ("pose", &a.pose, &b.pose),
        ("rate", &a.rate, &b.rate),
        ("disturbance", &a.disturbance, &b.disturbance),
    ];
    if a.status != b.status {
        return Some(format!("status {:?} vs {:?}", a.status, b.status));
    }
    fields.iter().find_map(|(name, x, y)| {
        x.iter().zip(*y).enumerate().find_map(|(i, (p, q))| {
            (p.to_bits() != q.to_bits())
                .then(|| format!("{name}[{i}]: compiled {p:e}, interpreted {q:e}"))
        })
    })
}

struct Lockstep<'a> {
    robot: &'a Robot,
    program: Arc<ControllerProgram>,
}

impl ControllerVisitor for Lockstep<'_> {
    /// The statuses seen, and the infeasible cycles under law C.
    type Output = Result<([usize; 10], usize), String>;

    fn visit<const N: usize, const M: usize, C: CableController<N, M>>(
        self,
        mut compiled: C,
    ) -> Self::Output {
        let robot = self.robot;
        let mut interpreted = Interpreted::<N, M>::new(self.program).map_err(|e| e.to_string())?;
        // The defaults of both modes agree (every field of Params).
        for mode in [Mode::Robust, Mode::Paper] {
            if compiled.params_for(mode) != interpreted.params_for(mode) {
                return Err(format!("{mode:?} parameters differ"));
            }
        }
        if compiled.params() != interpreted.params() {
            return Err("default parameters differ".into());
        }
        // The paper mode first (this servo plant is deaf to forces; law C's compliance
        // drifts on it), law C from cycle 5000.
        let paper = compiled.params_for(Mode::Paper);
        *compiled.params_mut() = paper;
        interpreted.params = paper;
        let home_v = robot.home_coordinates();
        let home: [f64; N] = std::array::from_fn(|k| home_v[k]);
        compiled.reset(home);
        interpreted.reset(home);
        let lengths_at = |q: &[f64; N]| -> [f64; M] {
            let l = taut_model::kinematics::lengths(robot, q);
            std::array::from_fn(|i| l[i])
        };
        let mut rng = SmallRng::seed_from_u64(7);
        let mut pose = home;
        let mut lengths_prev = lengths_at(&home);
        let mut rates = [0.0; M];
        let mut forces = [0.0; M];
        let mut statuses = [0usize; 10];
        let mut compliant_infeasible = 0usize;
        let mut t = 0.0;
        let (u_min, u_max) = (paper.u_min, paper.u_max);
        for cycle in 0..CYCLES {
            let mut change = |f: &dyn Fn(&mut taut_core::control::Params<N>)| {
                f(compiled.params_mut());
                f(&mut interpreted.params);
            };
            match cycle {
                // Into infeasibility (the weighted fallback) and back: under the starting
                // law, and at 5 400 under law C (from 5 000).
                2_000 | 5_400 => change(&|p| p.u_min = 0.9 * u_max),
                3_000 | 5_600 => change(&|p| p.u_min = u_min),
                4_000 => {
                    let start: [f64; N] =
                        std::array::from_fn(|k| home[k] + rng.random_range(-0.005..0.005));
                    compiled.reset(start);
                    interpreted.reset(start);
                    pose = start;
                }
                5_000 => change(&|p| {
                    p.law = Law::Compliant;
                    p.observer = ObserverInput::Measured;
                    p.slack_floor = 20.0;
                }),
                6_000 => change(&|p| {
                    p.law = Law::Terminal;
                    p.observer = ObserverInput::Commanded;
                    p.slack_floor = 0.0;
                }),
                7_000 => change(&|p| p.law = Law::Integral),
                8_000 => change(&|p| p.period *= 2.0),
                // Parameters broken online (a held ParamsFault), then restored.
                1_500 => change(&|p| p.period = 0.0),
                2_500 => change(&|p| p.u_min = -50.0),
                3_500 => change(&|p| p.alpha[N - 1] = f64::NAN),
                1_503 => change(&|p| p.period = paper.period),
                2_503 => change(&|p| p.u_min = u_min),
                3_501 => change(&|p| p.alpha[N - 1] = paper.alpha[N - 1]),
                _ => {}
            }
            let dt = compiled.period();
            // A 2 cm circle in the first two coordinates at 0.5 Hz, smooth to the jerk.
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
            let mut lengths = lengths_at(&pose);
            for l in &mut lengths {
                *l += rng.random_range(-2e-6..2e-6);
            }
            let mut measured = Measurements {
                lengths,
                cable_rates: rates,
                forces: std::array::from_fn(|i| forces[i] + rng.random_range(-0.5..0.5)),
            };
            if cycle % 997 == 500 {
                measured.lengths[cycle % M] = f64::NAN;
            }
            if cycle % 1499 == 700 {
                reference.xdd[0] = f64::INFINITY;
            }
            if cycle % 1999 == 900 {
                measured.forces[0] = 1e300;
            }
            // Single-sample spikes the plausibility checks reject.
            if cycle % 1301 == 600 {
                measured.lengths[0] += 0.1;
            }
            if cycle % 1601 == 800 {
                measured.lengths[M - 1] = 5e-324;
            }
            if cycle % 1201 == 1000 {
                measured.forces[M - 1] += 2000.0;
            }
            let a = compiled.step(&measured, &reference);
            let b = interpreted.step(&measured, &reference);
            if let Some(d) = difference(&a, &b) {
                return Err(format!("cycle {cycle}: {d}"));
            }
            if compiled.pose().map(f64::to_bits) != interpreted.pose().map(f64::to_bits) {
                return Err(format!("cycle {cycle}: pose estimates differ"));
            }
            statuses[a.status as usize] += 1;
            if (5_000..6_000).contains(&cycle) && a.status == Status::Infeasible {
                compliant_infeasible += 1;
            }
            if !a.status.is_fault() {
                forces = a.forces;
            }
            let previous = pose;
            for k in 0..N {
                pose[k] += 0.05 * (reference.x[k] - pose[k]) + rng.random_range(-2e-6..2e-6);
                if !reference.x[k].is_finite() {
                    pose[k] = previous[k];
                }
            }
            let now = lengths_at(&pose);
            rates = std::array::from_fn(|i| (now[i] - lengths_prev[i]) / dt);
            lengths_prev = now;
            t += dt;
        }
        Ok((statuses, compliant_infeasible))
    }
}

#[test]
fn interpreted_controller_is_bit_identical_to_the_compiled_one_for_every_robot() {
    for file in robots() {
        let robot = taut_model::load(&file).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            taut_generated::source_hash(&robot.name),
            Some(robot.source_hash),
            "{}: the compiled module is current (else regenerate)",
            robot.name
        );
        let started = std::time::Instant::now();
        let program = taut_modelgen::interpreted::controller_program(&robot)
            .unwrap_or_else(|e| panic!("{}: {e}", robot.name));
        let built = started.elapsed();
        let (statuses, compliant_infeasible) = taut_generated::visit_controller(
            &robot.name,
            Lockstep {
                robot: &robot,
                program: Arc::new(program),
            },
        )
        .expect("compiled")
        .unwrap_or_else(|e| panic!("{}: {e}", robot.name));
        eprintln!(
            "{}: program built in {built:.2?}; statuses (ok, infeasible, degenerate, input \
             fault, output fault, params fault, length spike, force spike, length residual, \
             pose jump) {statuses:?}",
            robot.name
        );
        assert!(
            statuses[0] > CYCLES / 2,
            "{}: mostly ok: {statuses:?}",
            robot.name
        );
        assert!(
            statuses[1] > 0,
            "{}: infeasible exercised: {statuses:?}",
            robot.name
        );
        assert!(
            compliant_infeasible > 0,
            "{}: law C through the infeasible fallback exercised: {statuses:?}",
            robot.name
        );
        assert!(
            statuses[3] > 0,
            "{}: input faults exercised: {statuses:?}",
            robot.name
        );
        for (code, what) in [
            (5, "params faults"),
            (6, "length spikes"),
            (7, "force spikes"),
        ] {
            assert!(
                statuses[code] > 0,
                "{}: {what} exercised: {statuses:?}",
                robot.name
            );
        }
    }
}
