//! Inverse kinematics and the Jacobian (eqs. 1, 3, 4, 6; controller-math.md).
//!
//! Cable vector from the body to the anchor `l_i = a_i − p − R b_i`, length `l_i = |l_i|`,
//! unit vector `r_i = l_i / l_i`, and the m × n Jacobian with `l̇ = J ẋ`:
//! `row i = −[r_iᵀ, (R b_i × r_i)ᵀ E(θ)]` restricted to the active coordinates.

use crate::pose::{angles, euler_rate_matrix, position, rotation};
use crate::robot::Robot;
use nalgebra::{DMatrix, DVector, Vector3};

/// The geometry of one cable at a pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CableState {
    /// Attachment point in the world frame, `p + R b_i`.
    pub attachment_world: Vector3<f64>,
    /// Attachment offset rotated into the world frame, `R b_i`.
    pub lever: Vector3<f64>,
    /// Cable vector from the body to the anchor, `l_i = a_i − p − R b_i`.
    pub vector: Vector3<f64>,
    /// Length `l_i = |l_i|`.
    pub length: f64,
    /// Unit vector `r_i = l_i / l_i` (zero for a zero-length cable).
    pub unit: Vector3<f64>,
}

/// Geometry of every cable at a full pose `(x, y, z, α, β, γ)`.
pub fn cable_states(robot: &Robot, pose: &[f64; 6]) -> Vec<CableState> {
    let p = position(pose);
    let r = rotation(angles(pose));
    robot
        .cables
        .iter()
        .map(|cable| {
            let lever = r * Vector3::from(cable.attachment);
            let vector = Vector3::from(cable.anchor) - p - lever;
            let length = vector.norm();
            let unit = if length > 0.0 {
                vector / length
            } else {
                Vector3::zeros()
            };
            CableState {
                attachment_world: p + lever,
                lever,
                vector,
                length,
                unit,
            }
        })
        .collect()
}

/// Cable lengths `l(q)` at generalized coordinates `q`.
pub fn lengths(robot: &Robot, q: &[f64]) -> DVector<f64> {
    let states = cable_states(robot, &robot.pose(q));
    DVector::from_iterator(states.len(), states.iter().map(|s| s.length))
}

/// The m × 6 Jacobian of the full pose, `l̇ = J_full · ẋ_full`.
pub fn jacobian_full(robot: &Robot, pose: &[f64; 6]) -> DMatrix<f64> {
    let e = euler_rate_matrix(angles(pose));
    let states = cable_states(robot, pose);
    let mut j = DMatrix::zeros(states.len(), 6);
    for (i, s) in states.iter().enumerate() {
        let moment = s.lever.cross(&s.unit);
        let angular = e.transpose() * moment;
        for k in 0..3 {
            j[(i, k)] = -s.unit[k];
            j[(i, 3 + k)] = -angular[k];
        }
    }
    j
}

/// The m × n Jacobian `J(q)` with `l̇ = J q̇` (the active columns of [`jacobian_full`]).
pub fn jacobian(robot: &Robot, q: &[f64]) -> DMatrix<f64> {
    let full = jacobian_full(robot, &robot.pose(q));
    let active = robot.dof.active();
    DMatrix::from_fn(full.nrows(), active.len(), |i, k| full[(i, active[k])])
}

/// The time derivative `J̇(q, q̇)`, by central differences of J along q̇.
///
/// Plain and obviously correct: `J̇ = Σ_k ∂J/∂q_k q̇_k`, each partial a central difference
/// with a step scaled to the coordinate; accurate to ~1e-8 relative, which is what the
/// reference for generated `J̇` (exact, symbolic) needs as a cross-check.
pub fn jacobian_rate(robot: &Robot, q: &[f64], qdot: &[f64]) -> DMatrix<f64> {
    let n = robot.n();
    let mut out = DMatrix::zeros(robot.m(), n);
    for k in 0..n {
        let h = 1e-5 * (1.0 + q[k].abs());
        let mut plus = q.to_vec();
        let mut minus = q.to_vec();
        plus[k] += h;
        minus[k] -= h;
        let d = (jacobian(robot, &plus) - jacobian(robot, &minus)) / (2.0 * h);
        out += d * qdot[k];
    }
    out
}
