//! Forward kinematics (cable lengths → pose) and the velocity estimate (controller-math.md,
//! "Kinematics and the Jacobian").
//!
//! There is no closed form: solve `l(q) = l_measured` in the least-squares sense,
//! `min ½‖f(q)‖²`, `f(q) = l(q) − l_measured`, by Levenberg–Marquardt with the exact
//! Jacobian `∂f/∂q = J(q)` of [`crate::kinematics::jacobian`]:
//!
//! ```text
//! (JᵀJ + μ D) δ = −Jᵀ f,   D = diag(JᵀJ)      (Marquardt's scaling: unit independent)
//! accept q + δ if it lowers ‖f‖ (then μ ← μ/10), else reject it (μ ← 10 μ)
//! ```
//!
//! It stops when the residual or an accepted step is below the tolerance. In the last
//! iterations for noisy (inconsistent) lengths the cost decrease falls below the round-off
//! of `½‖f‖²`; there a step is accepted when the model predicts a decrease below that
//! round-off and the cost did not visibly grow, so the iteration finishes as Gauss–Newton
//! at a stationary point (`Jᵀf ≈ 0` to round-off) instead of stalling on cost comparisons.
//!
//! Near the solution μ → 0 and the step is Gauss–Newton's (quadratic convergence for
//! consistent lengths). The velocity estimate is `q̇ = J⁺ l̇_measured`.

use crate::kinematics::{jacobian, lengths};
use crate::robot::Robot;
use nalgebra::{DMatrix, DVector};

/// Settings of [`forward_kinematics`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FkSettings {
    /// Maximum number of LM iterations (each one Jacobian and one n × n solve, accepted or
    /// rejected).
    pub max_iterations: u32,
    /// Convergence tolerance: stop when the residual `‖l(q) − l_measured‖₂` (m) or the last
    /// accepted step `‖δ‖∞` (m and rad) is at most this.
    pub tolerance: f64,
    /// Initial damping μ of the LM step (relative to `diag(JᵀJ)`).
    pub initial_damping: f64,
}

impl Default for FkSettings {
    /// 100 iterations, tolerance 1e-13, initial damping 1e-3: from a warm start a few
    /// Gauss–Newton steps reach machine precision.
    fn default() -> Self {
        FkSettings {
            max_iterations: 100,
            tolerance: 1e-13,
            initial_damping: 1e-3,
        }
    }
}

/// The outcome of [`forward_kinematics`].
#[derive(Clone, Debug, PartialEq)]
pub struct FkResult {
    /// The pose estimate, generalized coordinates (n entries; m and rad).
    pub q: DVector<f64>,
    /// Iterations used (accepted and rejected steps).
    pub iterations: u32,
    /// `‖l(q) − l_measured‖₂` at `q`, m.
    pub residual_norm: f64,
    /// Whether the tolerance was met (residual or step) within the iteration limit.
    ///
    /// A small step means a stationary point of `½‖l(q) − l_measured‖²`: the pose for
    /// noisy lengths, but possibly a local minimum with a large residual from a poor initial
    /// guess (seen outside the wrench-feasible workspace of paper config 1). Compare
    /// `residual_norm` with the expected measurement error to tell them apart.
    pub converged: bool,
}

/// Solves `l(q) = measured_lengths` for q by Levenberg–Marquardt, from `initial_guess`
/// (the last pose, or home). Lengths in m, `initial_guess` has n entries.
///
/// # Panics
/// If `measured_lengths` has not m entries or `initial_guess` not n.
pub fn forward_kinematics(
    robot: &Robot,
    measured_lengths: &[f64],
    initial_guess: &[f64],
    settings: &FkSettings,
) -> FkResult {
    let (m, n) = (robot.m(), robot.n());
    assert_eq!(
        measured_lengths.len(),
        m,
        "forward_kinematics: need m lengths"
    );
    assert_eq!(
        initial_guess.len(),
        n,
        "forward_kinematics: need n coordinates"
    );
    let measured = DVector::from_column_slice(measured_lengths);
    let residual = |q: &DVector<f64>| lengths(robot, q.as_slice()) - &measured;

    let mut q = DVector::from_column_slice(initial_guess);
    let mut f = residual(&q);
    let mut norm = f.norm();
    let mut mu = settings.initial_damping;
    let mut iterations = 0;
    let mut converged = norm <= settings.tolerance;
    while !converged && iterations < settings.max_iterations {
        iterations += 1;
        let j = jacobian(robot, q.as_slice());
        let jtj = j.transpose() * &j;
        let gradient = j.transpose() * &f;
        // Marquardt scaling D = diag(JᵀJ), floored so a vanishing column stays regular.
        let floor = 1e-12 * jtj.diagonal().max().max(f64::MIN_POSITIVE);
        let mut lhs = jtj.clone();
        for k in 0..n {
            lhs[(k, k)] += mu * jtj[(k, k)].max(floor);
        }
        let Some(step) = solve_spd(lhs, &(-&gradient)) else {
            mu *= 10.0;
            continue;
        };
        // Decrease of ½‖f‖² the linearised model predicts for this step, and the round-off
        // of ½‖f‖² itself (each length carries ~ε·l of round-off, so ½‖f‖² carries
        // ~ε·‖l‖·‖f‖). Below that, comparing costs is meaningless: the step is trusted
        // (Gauss–Newton) as long as the cost did not visibly grow.
        let predicted = -gradient.dot(&step) - 0.5 * step.dot(&(&jtj * &step));
        let round_off = 16.0 * f64::EPSILON * (measured.norm() * norm + 0.5 * norm * norm);
        let candidate = &q + &step;
        let f_candidate = residual(&candidate);
        let norm_candidate = f_candidate.norm();
        let cost_change = 0.5 * (norm_candidate * norm_candidate - norm * norm);
        let accept = norm_candidate.is_finite()
            && (norm_candidate < norm || (predicted <= round_off && cost_change <= round_off));
        if accept {
            q = candidate;
            f = f_candidate;
            norm = norm_candidate;
            mu = (mu / 10.0).max(1e-15);
            converged = norm <= settings.tolerance || step.amax() <= settings.tolerance;
        } else {
            mu *= 10.0;
        }
    }
    FkResult {
        q,
        iterations,
        residual_norm: norm,
        converged,
    }
}

/// The velocity estimate `q̇ = J⁺(q) l̇` (least squares through the SVD; singular values
/// below 1e-12 of the largest are treated as zero).
pub fn velocity_from_cable_rates(robot: &Robot, q: &[f64], ldot: &[f64]) -> DVector<f64> {
    let j = jacobian(robot, q);
    let rates = DVector::from_column_slice(ldot);
    let svd = j.svd(true, true);
    let eps = 1e-12 * svd.singular_values.max();
    svd.solve(&rates, eps)
        .unwrap_or_else(|_| DVector::zeros(robot.n()))
}

/// Solves the symmetric positive definite system `A x = b` (Cholesky), `None` if A is not
/// numerically positive definite.
fn solve_spd(a: DMatrix<f64>, b: &DVector<f64>) -> Option<DVector<f64>> {
    a.cholesky().map(|c| c.solve(b))
}
