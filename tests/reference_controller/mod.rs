//! A reference controller for the agreement test of the generated controllers
//! (`tests/controller_matches_reference.rs`).
//!
//! [`ReferenceController`] is a plain, runtime-sized implementation of the controller of
//! `controller-math.md` over taut-model's nalgebra reference model, written from the spec
//! and from the modelling choices `modelgen/src/control.rs` documents, not from the
//! generated code. Per cycle:
//!
//! 1. **Forward kinematics**: taut-model's Levenberg–Marquardt
//!    ([`taut_model::fk::forward_kinematics`]) warm-started from the last pose and run to
//!    convergence ([`FK_TOLERANCE`]); the generated code instead runs a fixed 6 damped
//!    Gauss–Newton steps (μ = 1e-9). Both reach the exact pose of consistent lengths to
//!    round-off from a warm start one cycle old (tens of µm away: quadratic convergence), and
//!    μ does not move the fixed point. Non-convergence is counted in
//!    [`ReferenceController::fk_failures`], which the test checks.
//! 2. **Velocity**: `q̇ = J⁺ l̇` by [`taut_model::fk::velocity_from_cable_rates`] (SVD).
//! 3. **Observer** (eq. 14), explicit Euler, with the forces this controller commanded in
//!    the last cycle (`u_prev`, the state `forces`; the paper's Fig. 5):
//!    `a = M⁻¹(−Jᵀu_prev − C q̇ − G)`, `ν = z₁ − ė`,
//!    `z₁⁺ = z₁ + T (z₂ + a − ẍ_d − β₁ ν)`, `z₂⁺ = z₂ − T β₂ ν`, `T̂_d = −M z₂⁺`.
//! 4. **Units**: lengths of `e`, `ė`, `ẍ_d`, `x⃛_d`, `f` and `ū` are divided by `unit`
//!    (metres per sliding unit, itself floored at 1e-12), angles are not.
//! 5. **Law B** (eqs. 23–33) with `f = M⁻¹(−C q̇ − G − T̂_d)`, `S = e + α sig^γ₁(e) +
//!    β sig^γ₂(ė)`, `Λ₁ = β̄ γ₁ α |e|^(γ₁−1)`, `Λ₂ = β̄ γ₂ β |ė|^(γ₂−1)`,
//!    `S̄ = ᾱ ė + (ū + f − ẍ_d) + β̄ S`, `ū̇ = c − (ᾱ + Λ₂) ū` with
//!    `c = −ρ̄ sign(S̄) − (β̄ + Λ₁) ė − (ᾱ + Λ₂)(f − ẍ_d) + x⃛_d`, discretised by backward
//!    Euler on the linear part: `ū⁺ = (ū + T c) / (1 + T (ᾱ + Λ₂))`; on the first cycle
//!    after a reset `ū` starts from `ẍ_d − f`. The wrench is `w = M ū⁺` (SI).
//!    **Law A** (eqs. 17–18): `ẍ_cmd = ẍ_d − (β γ₂)⁻¹ sig^(2−γ₂)(ė)(1 + α γ₁ |e|^(γ₁−1))
//!    − K₁ sign(S) − K₂ sig^ρ(S)`, `w = M ẍ_cmd + C q̇ + G + T̂_d`; ū is left alone.
//! 6. **Redistribution**: taut-model's clarabel QP
//!    ([`taut_model::redistribution::redistribute`], default settings: every tolerance
//!    1e-12). Status: `Solved` → [`Status::Ok`], `Infeasible` → [`Status::Infeasible`],
//!    `SolverFailure` → [`Status::Degenerate`] (the generated code's "could not certify").
//! 7. **Drive**: `l̇_d = J(x_d) ẋ_d`, `e_u = u_s − u_meas`,
//!    `π⁺ = clamp(π + T k_i e_u, ±v_max)`, `l̇_cmd = clamp(l̇_d − (k_p e_u + π⁺), ±v_max)`
//!    with `v_max = max(max_cable_speed, 0)`.
//!
//! Fractional powers: `|v|^γ` is 0 for `|v| ≤ 1e-300`, else `|v|.powf(γ)` (the generated
//! code evaluates `exp(γ ln |v|)`, the same number to a few ulps); `sign(0) = 0`. The
//! divisions control.rs guards (`1 + T a`, `β γ₂`, `unit`) are floored at 1e-12 here too.
//! The arguments of `sign(·)` of the last step (S̄ or S) are kept in
//! [`ReferenceController::sign_arguments`]: the test reports how close they come to zero.
//!
//! Non-finite inputs or results give a hold (zero cable speed, the measured forces, the
//! state kept), as the generated controller does.

use nalgebra::{DMatrix, DVector};
use taut_core::control::{Law, Status};
use taut_model::fk::{FkSettings, forward_kinematics, velocity_from_cable_rates};
use taut_model::redistribution::{QpSettings, RedistributionStatus, redistribute};
use taut_model::{Limits, Robot, dynamics, kinematics};

/// Magnitudes at or below this count as zero in `|v|^γ`.
pub const POW_FLOOR: f64 = 1e-300;
/// Floor of the guarded denominators.
pub const MIN_DENOMINATOR: f64 = 1e-12;
/// Convergence tolerance of the reference forward kinematics (residual or step, m / rad).
pub const FK_TOLERANCE: f64 = 1e-15;

/// Runtime parameters, the fields of the generated `Params`.
#[derive(Clone, Debug, PartialEq)]
pub struct Params {
    pub law: Law,
    pub period: f64,
    pub u_min: f64,
    pub u_max: f64,
    pub alpha: Vec<f64>,
    pub beta: Vec<f64>,
    pub alpha_bar: Vec<f64>,
    pub beta_bar: Vec<f64>,
    pub beta1: Vec<f64>,
    pub beta2: Vec<f64>,
    pub rho_bar: Vec<f64>,
    pub gamma1: f64,
    pub gamma2: f64,
    pub k1: Vec<f64>,
    pub k2: Vec<f64>,
    pub rho: f64,
    pub unit: f64,
    pub force_kp: f64,
    pub force_ki: f64,
    pub max_cable_speed: f64,
}

impl Params {
    /// The defaults a description gives: its gains, limits and period, `ρ̄ = ε̄ + γ̄`, the
    /// sliding length unit in metres and the cable speed limit of the motor speed limit
    /// through the gear and the drum (`ω_max / gear · r_eff`).
    pub fn from_robot(robot: &Robot) -> Self {
        let g = &robot.gains;
        let d = &robot.drive;
        Params {
            law: match robot.control.law {
                taut_model::Law::Integral => Law::Integral,
                taut_model::Law::Terminal => Law::Terminal,
            },
            period: robot.control.period,
            u_min: robot.limits.u_min,
            u_max: robot.limits.u_max,
            alpha: g.alpha.clone(),
            beta: g.beta.clone(),
            alpha_bar: g.alpha_bar.clone(),
            beta_bar: g.beta_bar.clone(),
            beta1: g.beta1.clone(),
            beta2: g.beta2.clone(),
            rho_bar: g
                .epsilon_bar
                .iter()
                .zip(&g.gamma_bar)
                .map(|(e, c)| e + c)
                .collect(),
            gamma1: g.gamma1,
            gamma2: g.gamma2,
            k1: g.k1.clone(),
            k2: g.k2.clone(),
            rho: g.rho,
            unit: robot.control.sliding_length_unit.metres(),
            force_kp: d.force_kp,
            force_ki: d.force_ki,
            max_cable_speed: d.max_motor_speed / d.gear_ratio * d.effective_radius(),
        }
    }
}

/// What the hardware gives the controller each cycle (SI).
#[derive(Clone, Debug, PartialEq)]
pub struct Measurements {
    pub lengths: Vec<f64>,
    pub cable_rates: Vec<f64>,
    pub forces: Vec<f64>,
}

/// The desired trajectory at this cycle, to the jerk.
#[derive(Clone, Debug, PartialEq)]
pub struct Reference {
    pub x: Vec<f64>,
    pub xd: Vec<f64>,
    pub xdd: Vec<f64>,
    pub xddd: Vec<f64>,
}

/// One cycle's result, the fields of the generated `Output`.
#[derive(Clone, Debug, PartialEq)]
pub struct Output {
    pub cable_speed: Vec<f64>,
    pub forces: Vec<f64>,
    pub wrench: Vec<f64>,
    pub pose: Vec<f64>,
    pub rate: Vec<f64>,
    pub disturbance: Vec<f64>,
    pub status: Status,
}

/// The controller state, the fields of the generated `Controller` (besides `params`).
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    pub pose: Vec<f64>,
    pub z1: Vec<f64>,
    pub z2: Vec<f64>,
    pub ubar: Vec<f64>,
    /// The forces commanded in the last cycle (`u_prev` of the observer).
    pub forces: Vec<f64>,
    pub pi: Vec<f64>,
    pub first: bool,
}

/// The reference controller (module docs).
#[derive(Clone, Debug)]
pub struct ReferenceController {
    robot: Robot,
    pub params: Params,
    state: State,
    /// Cycles whose forward kinematics did not meet [`FK_TOLERANCE`].
    pub fk_failures: usize,
    /// Most LM iterations one cycle's forward kinematics used.
    pub fk_max_iterations: u32,
    /// The arguments of the law's `sign(·)` in the last step: S̄ (law B) or S (law A),
    /// scaled units, per coordinate.
    pub sign_arguments: Vec<f64>,
}

/// `sign(v)` with `sign(0) = 0`.
fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// `|v|^γ`, 0 at (and below) the floor.
fn abs_pow(v: f64, gamma: f64) -> f64 {
    let a = v.abs();
    if a > POW_FLOOR { a.powf(gamma) } else { 0.0 }
}

/// `sig^γ(v) = sign(v)·|v|^γ`.
fn sig(v: f64, gamma: f64) -> f64 {
    sign(v) * abs_pow(v, gamma)
}

fn vector(v: &[f64]) -> DVector<f64> {
    DVector::from_column_slice(v)
}

fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

impl ReferenceController {
    /// A controller at the robot's home pose, holding the static load.
    pub fn new(robot: &Robot, params: Params) -> Self {
        let n = robot.n();
        let m = robot.m();
        let mut controller = ReferenceController {
            robot: robot.clone(),
            params,
            state: State {
                pose: robot.home_coordinates(),
                z1: vec![0.0; n],
                z2: vec![0.0; n],
                ubar: vec![0.0; n],
                forces: vec![0.0; m],
                pi: vec![0.0; m],
                first: true,
            },
            fk_failures: 0,
            fk_max_iterations: 0,
            sign_arguments: vec![0.0; n],
        };
        controller.reset(&robot.home_coordinates());
        controller
    }

    /// Restarts at `pose` with the body at rest: observer, law and PI cleared, the forces
    /// of the last cycle the static ones (the redistribution of `G(pose)`).
    pub fn reset(&mut self, pose: &[f64]) {
        let n = self.robot.n();
        let m = self.robot.m();
        let j = kinematics::jacobian(&self.robot, pose);
        let g = dynamics::gravity(&self.robot, pose);
        let (forces, _) = self.redistribute(&j, &g);
        self.state = State {
            pose: pose.to_vec(),
            z1: vec![0.0; n],
            z2: vec![0.0; n],
            ubar: vec![0.0; n],
            forces: forces.as_slice().to_vec(),
            pi: vec![0.0; m],
            first: true,
        };
    }

    /// The state after the last step.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// Eqs. (34–36) by the reference QP.
    fn redistribute(&self, j: &DMatrix<f64>, w: &DVector<f64>) -> (DVector<f64>, Status) {
        let limits = Limits {
            u_min: self.params.u_min,
            u_max: self.params.u_max,
        };
        let r = redistribute(j, w, limits, &QpSettings::default());
        let status = match r.status {
            RedistributionStatus::Solved => Status::Ok,
            RedistributionStatus::Infeasible => Status::Infeasible,
            RedistributionStatus::SolverFailure => Status::Degenerate,
        };
        (r.forces, status)
    }

    /// One control cycle.
    pub fn step(&mut self, measured: &Measurements, reference: &Reference) -> Output {
        let robot = &self.robot;
        let (n, m) = (robot.n(), robot.m());
        let hold = |status: Status, pose: &[f64]| Output {
            cable_speed: vec![0.0; m],
            forces: measured.forces.clone(),
            wrench: vec![0.0; n],
            pose: pose.to_vec(),
            rate: vec![0.0; n],
            disturbance: vec![0.0; n],
            status,
        };
        let inputs_finite = finite(&measured.lengths)
            && finite(&measured.cable_rates)
            && finite(&measured.forces)
            && finite(&reference.x)
            && finite(&reference.xd)
            && finite(&reference.xdd)
            && finite(&reference.xddd);
        if !inputs_finite {
            return hold(Status::InputFault, &self.state.pose);
        }
        let p = &self.params;
        let s = &self.state;

        // 1–2. Pose and rate estimates.
        let fk_settings = FkSettings {
            max_iterations: 100,
            tolerance: FK_TOLERANCE,
            initial_damping: 1e-3,
        };
        let fk = forward_kinematics(robot, &measured.lengths, &s.pose, &fk_settings);
        let fk_failed = !fk.converged;
        let fk_iterations = fk.iterations;
        let q = fk.q;
        let qd = velocity_from_cable_rates(robot, q.as_slice(), &measured.cable_rates);

        // The model at the estimate.
        let j = kinematics::jacobian(robot, q.as_slice());
        let mass = dynamics::mass_matrix(robot, q.as_slice());
        let c_qd = dynamics::coriolis(robot, q.as_slice(), qd.as_slice()) * &qd;
        let gravity = dynamics::gravity(robot, q.as_slice());
        let chol = mass.clone().cholesky().expect("M is positive definite");

        // 3. Observer, with the forces of the last cycle.
        let u_prev = vector(&s.forces);
        let accel = chol.solve(&(-(j.transpose() * &u_prev) - &c_qd - &gravity));
        let e_si = &q - vector(&reference.x);
        let ed_si = &qd - vector(&reference.xd);
        let mut z1 = DVector::zeros(n);
        let mut z2 = DVector::zeros(n);
        for k in 0..n {
            let innovation = s.z1[k] - ed_si[k];
            let dz1 = s.z2[k] + accel[k] - reference.xdd[k] - p.beta1[k] * innovation;
            let dz2 = -p.beta2[k] * innovation;
            z1[k] = s.z1[k] + p.period * dz1;
            z2[k] = s.z2[k] + p.period * dz2;
        }
        let disturbance = -(&mass * &z2);
        let f_si = chol.solve(&(-&c_qd - &gravity - &disturbance));

        // 4. The sliding units: σ = 1/unit for lengths, 1 for angles.
        let unit = p.unit.max(MIN_DENOMINATOR);
        let sigma: Vec<f64> = (0..n)
            .map(|k| {
                if robot.dof.is_angle(k) {
                    1.0
                } else {
                    1.0 / unit
                }
            })
            .collect();
        let e: Vec<f64> = (0..n).map(|k| sigma[k] * e_si[k]).collect();
        let ed: Vec<f64> = (0..n).map(|k| sigma[k] * ed_si[k]).collect();
        let f: Vec<f64> = (0..n).map(|k| sigma[k] * f_si[k]).collect();
        let xdd: Vec<f64> = (0..n).map(|k| sigma[k] * reference.xdd[k]).collect();
        let xddd: Vec<f64> = (0..n).map(|k| sigma[k] * reference.xddd[k]).collect();
        let surface =
            |k: usize| e[k] + p.alpha[k] * sig(e[k], p.gamma1) + p.beta[k] * sig(ed[k], p.gamma2);

        // 5. The law.
        let mut sign_arguments = vec![0.0; n];
        let (wrench, ubar) = match p.law {
            Law::Integral => {
                let mut ubar = vec![0.0; n];
                let mut u_si = DVector::zeros(n);
                for k in 0..n {
                    let u0 = if s.first { xdd[k] - f[k] } else { s.ubar[k] };
                    let lambda1 =
                        p.beta_bar[k] * p.gamma1 * p.alpha[k] * abs_pow(e[k], p.gamma1 - 1.0);
                    let lambda2 =
                        p.beta_bar[k] * p.gamma2 * p.beta[k] * abs_pow(ed[k], p.gamma2 - 1.0);
                    let edd = u0 + f[k] - xdd[k];
                    let sbar = p.alpha_bar[k] * ed[k] + edd + p.beta_bar[k] * surface(k);
                    sign_arguments[k] = sbar;
                    let a = p.alpha_bar[k] + lambda2;
                    let c = -p.rho_bar[k] * sign(sbar)
                        - (p.beta_bar[k] + lambda1) * ed[k]
                        - a * (f[k] - xdd[k])
                        + xddd[k];
                    ubar[k] = (u0 + p.period * c) / (1.0 + p.period * a).max(MIN_DENOMINATOR);
                    u_si[k] = ubar[k] / sigma[k];
                }
                (&mass * u_si, ubar)
            }
            Law::Compliant => {
                panic!("the reference controller implements the paper mode (laws A and B) only")
            }
            Law::Terminal => {
                let mut acc_si = DVector::zeros(n);
                for k in 0..n {
                    let sk = surface(k);
                    sign_arguments[k] = sk;
                    let terminal = sig(ed[k], 2.0 - p.gamma2)
                        * (1.0 + p.alpha[k] * p.gamma1 * abs_pow(e[k], p.gamma1 - 1.0))
                        / (p.beta[k] * p.gamma2).max(MIN_DENOMINATOR);
                    let cmd = xdd[k] - terminal - p.k1[k] * sign(sk) - p.k2[k] * sig(sk, p.rho);
                    acc_si[k] = cmd / sigma[k];
                }
                (
                    &mass * acc_si + &c_qd + &gravity + &disturbance,
                    s.ubar.clone(),
                )
            }
        };

        // 6. Redistribution.
        let (forces, status) = self.redistribute(&j, &wrench);

        // 7. Drive layer.
        let ld_d = kinematics::jacobian(robot, &reference.x) * vector(&reference.xd);
        let vmax = p.max_cable_speed.max(0.0);
        let mut cable_speed = vec![0.0; m];
        let mut pi = vec![0.0; m];
        for i in 0..m {
            let error = forces[i] - measured.forces[i];
            pi[i] = (s.pi[i] + p.period * p.force_ki * error).clamp(-vmax, vmax);
            cable_speed[i] = (ld_d[i] - (p.force_kp * error + pi[i])).clamp(-vmax, vmax);
        }

        let outputs_finite = finite(q.as_slice())
            && finite(qd.as_slice())
            && finite(wrench.as_slice())
            && finite(&ubar)
            && finite(z1.as_slice())
            && finite(z2.as_slice())
            && finite(forces.as_slice())
            && finite(&cable_speed)
            && finite(&pi);
        if !outputs_finite {
            return hold(Status::OutputFault, &self.state.pose);
        }
        if fk_failed {
            self.fk_failures += 1;
        }
        self.fk_max_iterations = self.fk_max_iterations.max(fk_iterations);
        self.sign_arguments = sign_arguments;
        self.state = State {
            pose: q.as_slice().to_vec(),
            z1: z1.as_slice().to_vec(),
            z2: z2.as_slice().to_vec(),
            ubar,
            forces: forces.as_slice().to_vec(),
            pi,
            first: false,
        };
        Output {
            cable_speed,
            forces: forces.as_slice().to_vec(),
            wrench: wrench.as_slice().to_vec(),
            pose: q.as_slice().to_vec(),
            rate: qd.as_slice().to_vec(),
            disturbance: disturbance.as_slice().to_vec(),
            status,
        }
    }
}
