//! Rigid-body dynamics `M(q) q̈ + C(q, q̇) q̇ + G + T_d = −Jᵀ u` (eq. 5; controller-math.md).
//!
//! Derived from the kinetic energy, not copied from eqs. (7–10):
//!
//! ```text
//! T = ½ m |ṗ|² + ½ ω_bᵀ I_b ω_b,      ω_b = Rᵀ ω = Rᵀ E(θ) θ̇
//!   ⇒ M_full = blockdiag(m I₃, Eᵀ R I_b Rᵀ E)                       (6 × 6)
//! ```
//!
//! restricted to the active coordinates (the inactive ones are held at zero, so their rows
//! and columns simply drop out). The Coriolis/centripetal matrix comes from the Christoffel
//! symbols of the first kind,
//!
//! ```text
//! C_kj = Σ_i ½ (∂M_kj/∂q_i + ∂M_ki/∂q_j − ∂M_ij/∂q_k) q̇_i,
//! ```
//!
//! which makes `Ṁ − 2C` skew-symmetric. The potential is `m g z` (centre of mass at the
//! body origin), so `G = ∂V/∂q = (0, 0, m g, 0, 0, 0)` restricted: positive, on the
//! left-hand side.

use crate::kinematics::jacobian;
use crate::pose::{
    angles, euler_rate_matrix, euler_rate_matrix_derivative, rotation, rotation_derivative,
};
use crate::robot::Robot;
use nalgebra::{DMatrix, DVector, Matrix3, Matrix6};

/// The 6 × 6 mass matrix of the full pose: `blockdiag(m I₃, Eᵀ R I_b Rᵀ E)`.
pub fn mass_matrix_full(robot: &Robot, pose: &[f64; 6]) -> Matrix6<f64> {
    let theta = angles(pose);
    let e = euler_rate_matrix(theta);
    let r = rotation(theta);
    let rotational = e.transpose() * r * robot.inertia * r.transpose() * e;
    // Symmetric by construction; symmetrise the round-off so M is exactly symmetric.
    let rotational = (rotational + rotational.transpose()) * 0.5;
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(Matrix3::identity() * robot.mass));
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&rotational);
    m
}

/// `∂M_full/∂x_c` for full-pose coordinate `c` (0..6): zero for the positions; for an
/// angle `θ_k` (c = 3 + k), with `H = Eᵀ R I_b Rᵀ E`, the product rule
/// `∂H/∂θ_k = E_kᵀ R I Rᵀ E + Eᵀ R_k I Rᵀ E + Eᵀ R I R_kᵀ E + Eᵀ R I Rᵀ E_k`,
/// `R_k = ∂R/∂θ_k`, `E_k = ∂E/∂θ_k`.
pub fn mass_matrix_full_partial(robot: &Robot, pose: &[f64; 6], c: usize) -> Matrix6<f64> {
    let mut out = Matrix6::zeros();
    if c < 3 {
        return out;
    }
    let k = c - 3;
    let theta = angles(pose);
    let e = euler_rate_matrix(theta);
    let r = rotation(theta);
    let ek = euler_rate_matrix_derivative(theta, k);
    let rk = rotation_derivative(theta, k);
    let i = robot.inertia;
    let d = ek.transpose() * r * i * r.transpose() * e
        + e.transpose() * rk * i * r.transpose() * e
        + e.transpose() * r * i * rk.transpose() * e
        + e.transpose() * r * i * r.transpose() * ek;
    out.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&((d + d.transpose()) * 0.5));
    out
}

/// Active rows and columns of a full-pose 6 × 6 matrix.
fn restrict(robot: &Robot, full: &Matrix6<f64>) -> DMatrix<f64> {
    let active = robot.dof.active();
    DMatrix::from_fn(active.len(), active.len(), |i, j| {
        full[(active[i], active[j])]
    })
}

/// The n × n mass matrix `M(q)`, symmetric positive definite.
pub fn mass_matrix(robot: &Robot, q: &[f64]) -> DMatrix<f64> {
    restrict(robot, &mass_matrix_full(robot, &robot.pose(q)))
}

/// `∂M/∂q_k` (n × n) for generalized coordinate `k`, analytic.
pub fn mass_matrix_partial(robot: &Robot, q: &[f64], k: usize) -> DMatrix<f64> {
    let c = robot.dof.active()[k];
    restrict(robot, &mass_matrix_full_partial(robot, &robot.pose(q), c))
}

/// `Ṁ = Σ_k ∂M/∂q_k q̇_k` (n × n).
pub fn mass_matrix_rate(robot: &Robot, q: &[f64], qdot: &[f64]) -> DMatrix<f64> {
    let n = robot.n();
    (0..n).fold(DMatrix::zeros(n, n), |acc, k| {
        acc + mass_matrix_partial(robot, q, k) * qdot[k]
    })
}

/// The Coriolis/centripetal matrix `C(q, q̇)` (n × n) from the Christoffel symbols:
/// `C_kj = Σ_i ½ (∂M_kj/∂q_i + ∂M_ki/∂q_j − ∂M_ij/∂q_k) q̇_i`.
pub fn coriolis(robot: &Robot, q: &[f64], qdot: &[f64]) -> DMatrix<f64> {
    let n = robot.n();
    let partials: Vec<DMatrix<f64>> = (0..n).map(|k| mass_matrix_partial(robot, q, k)).collect();
    DMatrix::from_fn(n, n, |k, j| {
        (0..n)
            .map(|i| {
                0.5 * (partials[i][(k, j)] + partials[j][(k, i)] - partials[k][(i, j)]) * qdot[i]
            })
            .sum()
    })
}

/// The gravity load `G` (n entries): `(0, 0, +m g, 0, 0, 0)` restricted to the active
/// coordinates. Positive: it sits on the left-hand side of eq. (5).
pub fn gravity(robot: &Robot, q: &[f64]) -> DVector<f64> {
    let _ = q; // the load is the same at every pose (centre of mass at the body origin)
    let full = [0.0, 0.0, robot.mass * robot.gravity, 0.0, 0.0, 0.0];
    DVector::from_iterator(robot.n(), robot.dof.active().iter().map(|&c| full[c]))
}

/// The wrench `−Jᵀu` must equal for the body to rest at `q`: `G(q)` (eq. 5 with q̇ = q̈ = 0,
/// T_d = 0).
pub fn static_wrench(robot: &Robot, q: &[f64]) -> DVector<f64> {
    gravity(robot, q)
}

/// Generalized acceleration from eq. (5): solves
/// `M(q) q̈ = −Jᵀ u − C(q, q̇) q̇ − G − T_d` (Cholesky; LU if M were not numerically SPD).
///
/// `forces` has m entries (N), `disturbance` n entries (`T_d`, same units as G). M is
/// singular only at the Euler-angle singularity `cos β = 0`, where the result is NaN.
pub fn forward_dynamics(
    robot: &Robot,
    q: &[f64],
    qdot: &[f64],
    forces: &[f64],
    disturbance: &[f64],
) -> DVector<f64> {
    let qdot_v = DVector::from_column_slice(qdot);
    let u = DVector::from_column_slice(forces);
    let td = DVector::from_column_slice(disturbance);
    let rhs = -jacobian(robot, q).transpose() * u
        - coriolis(robot, q, qdot) * qdot_v
        - gravity(robot, q)
        - td;
    let m = mass_matrix(robot, q);
    match m.clone().cholesky() {
        Some(chol) => chol.solve(&rhs),
        None => m
            .lu()
            .solve(&rhs)
            .unwrap_or_else(|| DVector::from_element(robot.n(), f64::NAN)),
    }
}

/// Kinetic energy `T = ½ q̇ᵀ M(q) q̇`, J.
pub fn kinetic_energy(robot: &Robot, q: &[f64], qdot: &[f64]) -> f64 {
    let v = DVector::from_column_slice(qdot);
    0.5 * (v.transpose() * mass_matrix(robot, q) * &v)[(0, 0)]
}
