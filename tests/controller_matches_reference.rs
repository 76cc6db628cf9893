//! The generated controllers (taut-generated) against the same controller written over the
//! numeric reference model (`reference_controller`, nalgebra + clarabel), in closed loop.
//!
//! The plant is taut-model's rigid forward dynamics, integrated by RK4 at 0.1 ms (10
//! substeps per 1 ms cycle) with the cable forces of the **generated** controller held
//! over the cycle. Both controllers get the same measurements every cycle — lengths
//! `l(q)` and rates `J(q) q̇` of the true state, and the forces applied in the previous
//! cycle — so any difference is the controllers' own. Every cycle the outputs (cable speed,
//! forces, wrench, pose, rate, disturbance, status) and the states (pose, z₁, z₂, ū, the
//! last forces, the PI state, the first-cycle flag) must agree to 1e-9 relative, with the
//! scale `max(1, ‖reference‖∞)` per quantity; the one documented exception is `z₂` under
//! law A with ρ = 0.5 ([`LAW_A_TOLERANCES`]). The generated state is private; it is read
//! from the controller's `Debug` output (Rust prints `f64` round-trip exactly).
//!
//! The reference's forward kinematics converges fully (LM, 1e-15) where the generated one
//! runs 6 damped Gauss–Newton steps (both at the round-off floor: ≤ 1.2e-15 m and ≤ 3.2e-14
//! rad apart),
//! and its redistribution is the interior-point QP (tolerances 1e-12) where the generated
//! one is the closed form (r = 1) or the active set (r = 2): the forces agree to ~1e-12
//! relative, clarabel's wrench residual stays below 1e-12 N. The measured maxima are
//! printed (run with `--nocapture`).
//!
//! Scenarios: the paper robots (configurations 1 and 2) on a C³-smooth circle in the x–z
//! plane through home (radius 30 mm for configuration 1, whose wrench-feasible band at
//! pitch 0 is only ±6 cm wide in x, 100 mm for configuration 2), period 8 s, started by a
//! 7th-order smoothstep ramp of the angular rate over 2 s, for 10 s, with law B (the
//! descriptions' default) and law A; and the spatial 8-cable robot on a 20 mm smooth line
//! in x over 1.5 s, 2 s in all. The plant starts at rest slightly off home
//! ([`START_OFFSET`] says why). Also: tracking error below 2 mm, every force within
//! `[u_min, u_max]`, status `Ok` throughout.

mod reference_controller;

use nalgebra::DVector;
use reference_controller::{Measurements, Output, Params, Reference, ReferenceController, State};
use std::path::Path;
use taut_core::control::{Law, Status};
use taut_model::{Robot, dynamics, kinematics};

/// Agreement tolerance, relative to `max(1, ‖reference‖∞)` per quantity.
const TOLERANCE: f64 = 1e-9;
/// Bound on the position tracking error ‖p − p_d‖ (m).
const TRACKING_LIMIT: f64 = 2e-3;
/// RK4 substeps of the plant per control cycle.
const SUBSTEPS: usize = 10;

fn robot(name: &str) -> Robot {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("robots/{name}.toml"));
    taut_model::load(&path).expect("description loads")
}

// ---------------------------------------------------------------- generated adapters

/// A generated controller behind runtime-sized vectors.
trait Generated {
    /// The generated `Params` built from `params` equal the generated defaults.
    fn defaults_are(params: &Params) -> bool;
    fn new(params: &Params) -> Self;
    fn step(&mut self, measured: &Measurements, reference: &Reference) -> Output;
    fn state(&self) -> State;
}

fn arr<const K: usize>(v: &[f64]) -> [f64; K] {
    v.try_into().expect("dimension")
}

/// The text after `, name: ` in a `Debug` string, up to the end of the value.
fn debug_field<'a>(debug: &'a str, name: &str) -> &'a str {
    let key = format!(", {name}: ");
    let at = debug
        .find(&key)
        .unwrap_or_else(|| panic!("no field `{name}` in {debug}"))
        + key.len();
    let rest = &debug[at..];
    let end = if rest.starts_with('[') {
        rest.find(']').expect("closing bracket") + 1
    } else {
        rest.find([',', ' ', '}']).unwrap_or(rest.len())
    };
    &rest[..end]
}

fn debug_vector(debug: &str, name: &str) -> Vec<f64> {
    let text = debug_field(debug, name);
    text.trim_start_matches('[')
        .trim_end_matches(']')
        .split(", ")
        .map(|v| {
            v.parse()
                .unwrap_or_else(|_| panic!("`{name}`: cannot parse {v}"))
        })
        .collect()
}

macro_rules! generated {
    ($adapter:ident, $module:ident) => {
        struct $adapter(taut_generated::$module::Controller);

        impl $adapter {
            fn params(p: &Params) -> taut_generated::$module::Params {
                taut_generated::$module::Params {
                    law: p.law,
                    period: p.period,
                    u_min: p.u_min,
                    u_max: p.u_max,
                    alpha: arr(&p.alpha),
                    beta: arr(&p.beta),
                    alpha_bar: arr(&p.alpha_bar),
                    beta_bar: arr(&p.beta_bar),
                    beta1: arr(&p.beta1),
                    beta2: arr(&p.beta2),
                    rho_bar: arr(&p.rho_bar),
                    gamma1: p.gamma1,
                    gamma2: p.gamma2,
                    k1: arr(&p.k1),
                    k2: arr(&p.k2),
                    rho: p.rho,
                    unit: p.unit,
                    force_kp: p.force_kp,
                    force_ki: p.force_ki,
                    max_cable_speed: p.max_cable_speed,
                    // The reference implements the paper mode (laws A and B).
                    ..taut_generated::$module::params(taut_core::control::Mode::Paper)
                }
            }
        }

        impl Generated for $adapter {
            fn defaults_are(params: &Params) -> bool {
                Self::params(params)
                    == taut_generated::$module::params(taut_core::control::Mode::Paper)
            }

            fn new(params: &Params) -> Self {
                $adapter(
                    taut_generated::$module::Controller::new(Self::params(params))
                        .expect("valid parameters"),
                )
            }

            fn step(&mut self, measured: &Measurements, reference: &Reference) -> Output {
                use taut_generated::$module as g;
                let measured = g::Measurements {
                    lengths: arr(&measured.lengths),
                    cable_rates: arr(&measured.cable_rates),
                    forces: arr(&measured.forces),
                };
                let reference = g::Reference {
                    x: arr(&reference.x),
                    xd: arr(&reference.xd),
                    xdd: arr(&reference.xdd),
                    xddd: arr(&reference.xddd),
                };
                let o = self.0.step(&measured, &reference);
                Output {
                    cable_speed: o.cable_speed.to_vec(),
                    forces: o.forces.to_vec(),
                    wrench: o.wrench.to_vec(),
                    pose: o.pose.to_vec(),
                    rate: o.rate.to_vec(),
                    disturbance: o.disturbance.to_vec(),
                    status: o.status,
                }
            }

            fn state(&self) -> State {
                let debug = format!("{:?}", self.0);
                let first = debug_field(&debug, "first");
                State {
                    pose: debug_vector(&debug, "pose"),
                    z1: debug_vector(&debug, "z1"),
                    z2: debug_vector(&debug, "z2"),
                    ubar: debug_vector(&debug, "ubar"),
                    forces: debug_vector(&debug, "forces"),
                    pi: debug_vector(&debug, "pi"),
                    first: first.parse().unwrap_or_else(|_| panic!("first: {first}")),
                }
            }
        }
    };
}

generated!(Config1, paper_config1);
generated!(Config2, paper_config2);
generated!(Cube8, spatial_cube8);

// ---------------------------------------------------------------- trajectories

/// The 7th-order smoothstep `s(u) = 35u⁴ − 84u⁵ + 70u⁶ − 20u⁷` on [0, 1] (0 before, 1
/// after): `[S, s, s', s'', s''']` with `S = ∫₀ᵘ s` (`S = u − ½` after the ramp). s', s''
/// and s''' vanish at both ends.
fn smoothstep7(u: f64) -> [f64; 5] {
    if u <= 0.0 {
        return [0.0; 5];
    }
    if u >= 1.0 {
        return [u - 0.5, 1.0, 0.0, 0.0, 0.0];
    }
    let u2 = u * u;
    let u3 = u2 * u;
    let u4 = u3 * u;
    [
        u4 * u * (7.0 - 14.0 * u + 10.0 * u2 - 2.5 * u3),
        u4 * (35.0 - 84.0 * u + 70.0 * u2 - 20.0 * u3),
        u3 * (140.0 - 420.0 * u + 420.0 * u2 - 140.0 * u3),
        u2 * (420.0 - 1680.0 * u + 2100.0 * u2 - 840.0 * u3),
        u * (840.0 - 5040.0 * u + 8400.0 * u2 - 4200.0 * u3),
    ]
}

fn coordinate(robot: &Robot, name: &str) -> usize {
    robot
        .dof
        .coordinate_names()
        .iter()
        .position(|&c| c == name)
        .unwrap_or_else(|| panic!("no coordinate {name}"))
}

fn at_rest(home: &[f64]) -> Reference {
    let n = home.len();
    Reference {
        x: home.to_vec(),
        xd: vec![0.0; n],
        xdd: vec![0.0; n],
        xddd: vec![0.0; n],
    }
}

/// A circle of `radius` in the x–z plane through home (centre `radius` below home),
/// traversed counter-clockwise seen from +y… with period `period`; the angular rate ramps
/// up by [`smoothstep7`] over `ramp`: `φ̇ = ω s(t / ramp)`, so `φ = ω ramp S(t / ramp)`.
fn circle(robot: &Robot, radius: f64, period: f64, ramp: f64, t: f64) -> Reference {
    let (ix, iz) = (coordinate(robot, "x"), coordinate(robot, "z"));
    let omega = 2.0 * std::f64::consts::PI / period;
    let [big_s, s, s1, s2, _] = smoothstep7(t / ramp);
    let (phi, phi1, phi2, phi3) = (
        omega * ramp * big_s,
        omega * s,
        omega * s1 / ramp,
        omega * s2 / (ramp * ramp),
    );
    let (sin, cos) = phi.sin_cos();
    // Offset from home (x, z) = R (sin φ, cos φ − 1) and its φ-derivatives.
    let f0 = [radius * sin, radius * (cos - 1.0)];
    let f1 = [radius * cos, -radius * sin];
    let f2 = [-radius * sin, -radius * cos];
    let f3 = [-radius * cos, radius * sin];
    let mut r = at_rest(&robot.home_coordinates());
    for (c, k) in [ix, iz].into_iter().enumerate() {
        r.x[k] += f0[c];
        r.xd[k] = f1[c] * phi1;
        r.xdd[k] = f2[c] * phi1 * phi1 + f1[c] * phi2;
        r.xddd[k] = f3[c] * phi1.powi(3) + 3.0 * f2[c] * phi1 * phi2 + f1[c] * phi3;
    }
    r
}

/// A straight move of `distance` along x from home, by [`smoothstep7`] over `duration`.
fn line_x(robot: &Robot, distance: f64, duration: f64, t: f64) -> Reference {
    let ix = coordinate(robot, "x");
    let [_, s, s1, s2, s3] = smoothstep7(t / duration);
    let mut r = at_rest(&robot.home_coordinates());
    r.x[ix] += distance * s;
    r.xd[ix] = distance * s1 / duration;
    r.xdd[ix] = distance * s2 / duration.powi(2);
    r.xddd[ix] = distance * s3 / duration.powi(3);
    r
}

// ---------------------------------------------------------------- plant

fn acceleration(robot: &Robot, q: &DVector<f64>, qd: &DVector<f64>, u: &[f64]) -> DVector<f64> {
    let zero = vec![0.0; robot.n()];
    dynamics::forward_dynamics(robot, q.as_slice(), qd.as_slice(), u, &zero)
}

/// One RK4 step of `M q̈ + C q̇ + G = −Jᵀu` with `u` held.
fn rk4(robot: &Robot, q: &mut DVector<f64>, qd: &mut DVector<f64>, u: &[f64], h: f64) {
    let a1 = acceleration(robot, q, qd, u);
    let (q2, v2) = (&*q + &*qd * (0.5 * h), &*qd + &a1 * (0.5 * h));
    let a2 = acceleration(robot, &q2, &v2, u);
    let (q3, v3) = (&*q + &v2 * (0.5 * h), &*qd + &a2 * (0.5 * h));
    let a3 = acceleration(robot, &q3, &v3, u);
    let (q4, v4) = (&*q + &v3 * h, &*qd + &a3 * h);
    let a4 = acceleration(robot, &q4, &v4, u);
    *q += (&*qd + &v2 * 2.0 + &v3 * 2.0 + &v4) * (h / 6.0);
    *qd += (&a1 + &a2 * 2.0 + &a3 * 2.0 + &a4) * (h / 6.0);
}

// ---------------------------------------------------------------- the loop

/// A closed-loop run.
struct Scenario<'a> {
    robot: &'a Robot,
    law: Law,
    /// Overrides the description's ρ of law A.
    rho: Option<f64>,
    cycles: usize,
    /// Whether the plant starts at rest [`START_OFFSET`] off home instead of at home.
    offset_start: bool,
    /// Per-quantity tolerances that differ from [`TOLERANCE`], with the reason in the
    /// caller.
    tolerances: &'a [(&'static str, f64)],
}

/// The plant's start off home, per coordinate kind (m, rad), alternating in sign:
/// `+0.1 mm, −0.1 mm, …` for positions and `±0.5 mrad` for angles.
///
/// Why not start exactly at home, where the trajectory starts? There, from rest, the
/// start-up rule makes `ë = 0` and with `e = ė = 0` every `S̄` (law B) and `S` (law A) is
/// zero in exact arithmetic, and it stays at round-off level on the coordinates the
/// trajectory does not excite (the pitch β of the symmetric paper robots: the reference's
/// `S̄_β` is 2e-31 at cycle 1, the generated one exactly 0). `sign(·)` of a round-off
/// quantity is decided by the round-off, so two correct implementations differ there by
/// whole sign steps `T ρ̄/(1 + T ᾱ)` of ū (law B) or `K₁` of the acceleration (law A), and
/// in this test the difference never decays: the reference's observer sees its own forces,
/// which the plant never applies, so `z₂` and ū of the reference keep any offset (and the
/// PI integrates it). [`exact_start_is_a_sign_tie`] shows the tie. Off home, `S` is set by
/// the data from the first cycle and the sign arguments stay clear of the disagreement
/// level of the inputs (pose estimates ≤ 1.2e-15 m and ≤ 3.2e-14 rad apart, the round-off
/// floor of forward kinematics; the smallest |S̄| and |S| are printed).
const START_OFFSET: (f64, f64) = (1e-4, 5e-4);

/// Largest relative differences seen per quantity, with the cycle.
struct Worst<'a> {
    tolerances: &'a [(&'static str, f64)],
    entries: Vec<(&'static str, f64, usize)>,
    /// The reference's sign arguments of the cycle, for failure messages.
    context: String,
}

impl Worst<'_> {
    fn tolerance(&self, what: &str) -> f64 {
        self.tolerances
            .iter()
            .find(|t| t.0 == what)
            .map_or(TOLERANCE, |t| t.1)
    }

    /// Records `max |a − b| / max(1, ‖b‖∞)` and asserts it is within the tolerance.
    fn check(&mut self, what: &'static str, cycle: usize, generated: &[f64], reference: &[f64]) {
        assert_eq!(generated.len(), reference.len(), "{what}: dimensions");
        let scale = reference.iter().fold(1.0_f64, |s, v| s.max(v.abs()));
        let diff = generated
            .iter()
            .zip(reference)
            .fold(0.0_f64, |d, (a, b)| d.max((a - b).abs()));
        let relative = diff / scale;
        let tolerance = self.tolerance(what);
        assert!(
            relative <= tolerance,
            "cycle {cycle}: {what} differs by {relative:e} relative (scale {scale:e}, \
             tolerance {tolerance:e}):\n  generated {generated:?}\n  reference {reference:?}\n  \
             reference sign arguments {}",
            self.context
        );
        match self.entries.iter_mut().find(|e| e.0 == what) {
            Some(e) if relative > e.1 => *e = (what, relative, cycle),
            Some(_) => {}
            None => self.entries.push((what, relative, cycle)),
        }
    }

    fn state(&mut self, cycle: usize, g: &State, r: &State) {
        self.check("state.pose", cycle, &g.pose, &r.pose);
        self.check("state.z1", cycle, &g.z1, &r.z1);
        self.check("state.z2", cycle, &g.z2, &r.z2);
        self.check("state.ubar", cycle, &g.ubar, &r.ubar);
        self.check("state.forces", cycle, &g.forces, &r.forces);
        self.check("state.pi", cycle, &g.pi, &r.pi);
        assert_eq!(g.first, r.first, "cycle {cycle}: first");
    }
}

/// What a run saw.
struct Summary<'a> {
    worst: Worst<'a>,
    /// Largest ‖p − p_d‖ of the plant (m) and largest angle error (rad), over the run and
    /// over its last second.
    tracking: f64,
    tracking_last_second: f64,
    angle_tracking: f64,
    /// Per coordinate: the smallest |sign argument| of the reference after cycle 0, and
    /// the largest difference of the pose estimates, both in the sliding units.
    smallest_sign_argument: Vec<f64>,
    pose_difference: Vec<f64>,
    fk_max_iterations: u32,
}

/// The plant's state and the measurements it gives.
fn measure(robot: &Robot, q: &DVector<f64>, qd: &DVector<f64>, forces: &[f64]) -> Measurements {
    Measurements {
        lengths: kinematics::lengths(robot, q.as_slice()).as_slice().to_vec(),
        cable_rates: (kinematics::jacobian(robot, q.as_slice()) * qd)
            .as_slice()
            .to_vec(),
        forces: forces.to_vec(),
    }
}

/// The parameters of a scenario: the description's, with the law (and ρ) replaced, after
/// checking that the generated defaults are the description's.
fn scenario_params<G: Generated>(robot: &Robot, law: Law, rho: Option<f64>) -> Params {
    let description = Params::from_robot(robot);
    assert!(
        G::defaults_are(&description),
        "{}: the generated defaults differ from the description's",
        robot.name
    );
    Params {
        law,
        rho: rho.unwrap_or(description.rho),
        ..description
    }
}

/// Runs the scenario with the generated controller `G` and the reference, the plant
/// driven by the generated forces, and checks agreement, limits, status and tracking
/// every cycle.
fn run<'a, G: Generated>(
    scenario: &Scenario<'a>,
    trajectory: impl Fn(f64) -> Reference,
) -> Summary<'a> {
    let robot = scenario.robot;
    let params = scenario_params::<G>(robot, scenario.law, scenario.rho);
    let (u_min, u_max) = (params.u_min, params.u_max);
    let period = params.period;
    let mut generated = G::new(&params);
    let mut reference = ReferenceController::new(robot, params);
    let mut worst = Worst {
        tolerances: scenario.tolerances,
        entries: Vec::new(),
        context: String::new(),
    };
    worst.state(0, &generated.state(), reference.state());

    // The plant rests (at or near home), held by the static forces of the last cycle.
    let n = robot.n();
    let mut q = DVector::from_vec(robot.home_coordinates());
    if scenario.offset_start {
        for k in 0..n {
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            let (length, angle) = START_OFFSET;
            q[k] += sign * if robot.dof.is_angle(k) { angle } else { length };
        }
    }
    let mut qd = DVector::zeros(n);
    let mut applied = generated.state().forces;
    let positions: Vec<usize> = (0..n).filter(|&k| !robot.dof.is_angle(k)).collect();
    let last_second = scenario
        .cycles
        .saturating_sub((1.0 / period).round() as usize);
    let mut summary_tracking = (0.0_f64, 0.0_f64, 0.0_f64);
    let mut smallest_sign_argument = vec![f64::INFINITY; n];
    let mut pose_difference = vec![0.0_f64; n];
    let sigma: Vec<f64> = (0..n)
        .map(|k| {
            if robot.dof.is_angle(k) {
                1.0
            } else {
                1.0 / reference.params.unit
            }
        })
        .collect();
    for cycle in 0..scenario.cycles {
        let t = cycle as f64 * period;
        let desired = trajectory(t);
        let position_error = positions
            .iter()
            .map(|&k| (q[k] - desired.x[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(
            position_error < TRACKING_LIMIT,
            "cycle {cycle}: tracking error {position_error:e} m"
        );
        summary_tracking.0 = summary_tracking.0.max(position_error);
        if cycle >= last_second {
            summary_tracking.1 = summary_tracking.1.max(position_error);
        }
        for k in (0..n).filter(|&k| robot.dof.is_angle(k)) {
            summary_tracking.2 = summary_tracking.2.max((q[k] - desired.x[k]).abs());
        }

        let measured = measure(robot, &q, &qd, &applied);
        let out_g = generated.step(&measured, &desired);
        let out_r = reference.step(&measured, &desired);
        worst.context = format!("{:?}", reference.sign_arguments);
        for k in 0..n {
            if cycle > 0 {
                let a = reference.sign_arguments[k].abs();
                smallest_sign_argument[k] = smallest_sign_argument[k].min(a);
            }
            let d = sigma[k] * (out_g.pose[k] - out_r.pose[k]).abs();
            pose_difference[k] = pose_difference[k].max(d);
        }
        assert_eq!(out_g.status, Status::Ok, "cycle {cycle}: generated status");
        assert_eq!(out_r.status, Status::Ok, "cycle {cycle}: reference status");
        worst.check("forces", cycle, &out_g.forces, &out_r.forces);
        worst.check("wrench", cycle, &out_g.wrench, &out_r.wrench);
        worst.check("cable_speed", cycle, &out_g.cable_speed, &out_r.cable_speed);
        worst.check("pose", cycle, &out_g.pose, &out_r.pose);
        worst.check("rate", cycle, &out_g.rate, &out_r.rate);
        worst.check("disturbance", cycle, &out_g.disturbance, &out_r.disturbance);
        worst.state(cycle, &generated.state(), reference.state());
        for (what, forces) in [("generated", &out_g.forces), ("reference", &out_r.forces)] {
            assert!(
                forces.iter().all(|&u| (u_min..=u_max).contains(&u)),
                "cycle {cycle}: {what} forces {forces:?} outside [{u_min}, {u_max}]"
            );
        }

        applied = out_g.forces;
        let h = period / SUBSTEPS as f64;
        for _ in 0..SUBSTEPS {
            rk4(robot, &mut q, &mut qd, &applied, h);
        }
    }
    assert_eq!(
        reference.fk_failures, 0,
        "the reference forward kinematics missed its tolerance"
    );
    Summary {
        worst,
        tracking: summary_tracking.0,
        tracking_last_second: summary_tracking.1,
        angle_tracking: summary_tracking.2,
        smallest_sign_argument,
        pose_difference,
        fk_max_iterations: reference.fk_max_iterations,
    }
}

fn report(label: &str, s: &Summary<'_>) {
    println!(
        "{label}: tracking error ≤ {:.3e} m ({:.3e} m in the last second), angle error ≤ \
         {:.3e} rad; reference FK ≤ {} iterations",
        s.tracking, s.tracking_last_second, s.angle_tracking, s.fk_max_iterations
    );
    let short = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.1e}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!(
        "  per coordinate, sliding units: smallest |sign argument| [{}], largest pose \
         difference [{}]",
        short(&s.smallest_sign_argument),
        short(&s.pose_difference)
    );
    for (what, relative, cycle) in &s.worst.entries {
        println!("  {what:<13} max relative difference {relative:.2e} (cycle {cycle})");
    }
}

/// 10 s at 1 ms.
const CIRCLE_CYCLES: usize = 10_000;

/// Law A with the descriptions' ρ = 0.5: `K₂ sig^ρ(S)` has an infinite slope at `S = 0`, so
/// when S passes near zero (|S_β| comes down to 1.5e-11) the round-off-level difference of
/// the pose estimates (up to 3e-14 rad in pitch, the floor of forward kinematics; the
/// generated estimate is if anything the closer to the true pose) becomes up to ~1e-9
/// rad/s² in the commanded acceleration. The reference's observer
/// integrates that difference without restoring force (its own forces never reach the
/// plant: `Δz₂` follows `−(β₂/β₁) ∫ Δẍ_cmd`), so `z₂` drifts apart slowly: 1.6e-9 after
/// 10 s on configuration 1, 6.5e-10 on configuration 2. With ρ = 1 the same runs agree to
/// 5e-12 ([`paper_config1_law_a_lipschitz_circle_agrees`]), which pins the cause.
const LAW_A_TOLERANCES: &[(&str, f64)] = &[("state.z2", 3e-9)];

fn paper_circle<G: Generated>(
    name: &str,
    radius: f64,
    law: Law,
    rho: Option<f64>,
    tolerances: &[(&'static str, f64)],
) {
    let robot = robot(name);
    let scenario = Scenario {
        robot: &robot,
        law,
        rho,
        cycles: CIRCLE_CYCLES,
        offset_start: true,
        tolerances,
    };
    let summary = run::<G>(&scenario, |t| circle(&robot, radius, 8.0, 2.0, t));
    let rho = rho.map_or(String::new(), |r| format!(", ρ = {r}"));
    report(
        &format!("{name}, {law:?}{rho}, circle r = {radius} m"),
        &summary,
    );
}

#[test]
fn paper_config1_law_b_circle_agrees() {
    paper_circle::<Config1>("paper-config1", 0.03, Law::Integral, None, &[]);
}

#[test]
fn paper_config1_law_a_circle_agrees() {
    paper_circle::<Config1>("paper-config1", 0.03, Law::Terminal, None, LAW_A_TOLERANCES);
}

#[test]
fn paper_config1_law_a_lipschitz_circle_agrees() {
    // ρ = 1 (K₂ S): no infinite slope, every quantity agrees to 1e-9 (see LAW_A_TOLERANCES).
    paper_circle::<Config1>("paper-config1", 0.03, Law::Terminal, Some(1.0), &[]);
}

#[test]
fn paper_config2_law_b_circle_agrees() {
    paper_circle::<Config2>("paper-config2", 0.1, Law::Integral, None, &[]);
}

#[test]
fn paper_config2_law_a_circle_agrees() {
    paper_circle::<Config2>("paper-config2", 0.1, Law::Terminal, None, LAW_A_TOLERANCES);
}

#[test]
fn spatial_cube8_line_agrees() {
    let robot = robot("spatial-cube8");
    let scenario = Scenario {
        robot: &robot,
        law: Law::Integral,
        rho: None,
        cycles: 2_000,
        offset_start: true,
        tolerances: &[],
    };
    let summary = run::<Cube8>(&scenario, |t| line_x(&robot, 0.02, 1.5, t));
    report(
        "spatial-cube8, Integral, 20 mm line in x over 1.5 s",
        &summary,
    );
}

/// Why the runs start off home ([`START_OFFSET`]): from rest exactly at the start of the
/// trajectory, the pitch channel's `S̄` of law B is a round-off quantity at cycle 1, so its
/// sign is a tie that round-off breaks, and the two controllers may legitimately differ by
/// whole sign steps `M_ββ T ρ̄_β / (1 + T (ᾱ_β + Λ₂))` in the pitch moment.
#[test]
fn exact_start_is_a_sign_tie() {
    let robot = robot("paper-config1");
    let params = scenario_params::<Config1>(&robot, Law::Integral, None);
    let mut generated = Config1::new(&params);
    let mut reference = ReferenceController::new(&robot, params.clone());
    let home = robot.home_coordinates();
    let beta = coordinate(&robot, "beta");
    let (mut q, mut qd) = (DVector::from_vec(home.clone()), DVector::zeros(robot.n()));
    let mut applied = generated.state().forces;
    let mut worst = Worst {
        tolerances: &[],
        entries: Vec::new(),
        context: String::new(),
    };
    for cycle in 0..2 {
        let desired = circle(&robot, 0.03, 8.0, 2.0, cycle as f64 * params.period);
        let measured = measure(&robot, &q, &qd, &applied);
        let out_g = generated.step(&measured, &desired);
        let out_r = reference.step(&measured, &desired);
        if cycle == 0 {
            // Everything exactly zero by the start-up rule: both agree.
            assert!(reference.sign_arguments.iter().all(|&a| a == 0.0));
            worst.check("wrench", cycle, &out_g.wrench, &out_r.wrench);
            worst.check("forces", cycle, &out_g.forces, &out_r.forces);
        } else {
            let tie = reference.sign_arguments[beta];
            assert!(tie.abs() < 1e-20, "S̄_β = {tie:e} is not a round-off tie");
            let mass = dynamics::mass_matrix(&robot, &out_r.pose);
            let step = mass[(beta, beta)] * params.period * params.rho_bar[beta]
                / (1.0 + params.period * params.alpha_bar[beta]);
            let difference = (out_g.wrench[beta] - out_r.wrench[beta]).abs();
            let steps = difference / step;
            assert!(
                (steps - steps.round()).abs() < 1e-6 && steps.round() <= 2.0,
                "the pitch moments differ by {difference:e}, not by whole sign steps {step:e}"
            );
            println!(
                "exact start, cycle 1: reference S̄_β = {tie:e}; the pitch moments differ by \
                 {difference:e} N·m = {} sign step(s) of {step:e}",
                steps.round()
            );
        }
        applied = out_g.forces;
        for _ in 0..SUBSTEPS {
            rk4(
                &robot,
                &mut q,
                &mut qd,
                &applied,
                params.period / SUBSTEPS as f64,
            );
        }
    }
}

#[test]
fn trajectories_are_smooth_and_consistent() {
    // The analytic derivatives match central differences, and the start is at rest at home.
    let robot = robot("paper-config2");
    let home = robot.home_coordinates();
    let r0 = circle(&robot, 0.1, 8.0, 2.0, 0.0);
    assert_eq!(r0.x, home);
    assert!(
        r0.xd
            .iter()
            .chain(&r0.xdd)
            .chain(&r0.xddd)
            .all(|&v| v == 0.0)
    );
    let h = 1e-5;
    let close = |num: f64, ana: f64, what: &str, t: f64| {
        assert!(
            (num - ana).abs() <= 1e-6 * (1.0 + ana.abs()),
            "t = {t}: {what} numeric {num} analytic {ana}"
        );
    };
    for &t in &[0.3, 1.0, 1.9, 2.0, 2.4, 5.0, 9.7] {
        let (a, b, c) = (
            circle(&robot, 0.1, 8.0, 2.0, t - h),
            circle(&robot, 0.1, 8.0, 2.0, t),
            circle(&robot, 0.1, 8.0, 2.0, t + h),
        );
        for k in 0..robot.n() {
            close((c.x[k] - a.x[k]) / (2.0 * h), b.xd[k], "ẋ", t);
            close((c.xd[k] - a.xd[k]) / (2.0 * h), b.xdd[k], "ẍ", t);
            close((c.xdd[k] - a.xdd[k]) / (2.0 * h), b.xddd[k], "x⃛", t);
        }
    }
    let cube = self::robot("spatial-cube8");
    for &t in &[0.2, 0.75, 1.4, 1.8] {
        let (a, b, c) = (
            line_x(&cube, 0.02, 1.5, t - h),
            line_x(&cube, 0.02, 1.5, t),
            line_x(&cube, 0.02, 1.5, t + h),
        );
        close((c.x[0] - a.x[0]) / (2.0 * h), b.xd[0], "ẋ", t);
        close((c.xd[0] - a.xd[0]) / (2.0 * h), b.xdd[0], "ẍ", t);
        close((c.xdd[0] - a.xdd[0]) / (2.0 * h), b.xddd[0], "x⃛", t);
    }
}
