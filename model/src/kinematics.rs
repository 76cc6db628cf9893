//! Inverse kinematics and the Jacobian (eqs. 1, 3, 4, 6; controller-math.md).
//!
//! Cable vector from the body to the anchor `l_i = a_i − p − R b_i`, length `l_i = |l_i|`,
//! unit vector `r_i = l_i / l_i`, and the m × n Jacobian with `l̇ = J ẋ`:
//! `row i = −[r_iᵀ, (R b_i × r_i)ᵀ E(θ)]` restricted to the active coordinates.

use crate::pose::{angles, euler_rate_matrix, euler_rate_matrix_derivative, position, rotation};
use crate::robot::Robot;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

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

/// The time derivative of [`jacobian_full`] along the full pose rate `ẋ_full`, exact.
///
/// Row i is `−[r_iᵀ, (R b_i × r_i)ᵀ E]`; with `ω = E θ̇` and `ρ_i = R b_i`:
///
/// ```text
/// ρ̇_i = ω × ρ_i                                  (rigid body)
/// l̇_vec,i = −ṗ − ρ̇_i                            (l_i = a_i − p − ρ_i)
/// ṙ_i = (l̇_vec,i − r_i (r_i · l̇_vec,i)) / l_i   (derivative of a unit vector)
/// Ė = Σ_k ∂E/∂θ_k θ̇_k
/// d/dt row i = −[ṙ_iᵀ, (ρ̇_i × r_i + ρ_i × ṙ_i)ᵀ E + (ρ_i × r_i)ᵀ Ė]
/// ```
pub fn jacobian_full_rate(robot: &Robot, pose: &[f64; 6], pose_rate: &[f64; 6]) -> DMatrix<f64> {
    let theta = angles(pose);
    let theta_dot = Vector3::new(pose_rate[3], pose_rate[4], pose_rate[5]);
    let p_dot = Vector3::new(pose_rate[0], pose_rate[1], pose_rate[2]);
    let e = euler_rate_matrix(theta);
    let e_dot: Matrix3<f64> = (0..3)
        .map(|k| euler_rate_matrix_derivative(theta, k) * theta_dot[k])
        .sum();
    let omega = e * theta_dot;
    let states = cable_states(robot, pose);
    let mut j_dot = DMatrix::zeros(states.len(), 6);
    for (i, s) in states.iter().enumerate() {
        let lever_dot = omega.cross(&s.lever);
        let vector_dot = -p_dot - lever_dot;
        let unit_dot = if s.length > 0.0 {
            (vector_dot - s.unit * s.unit.dot(&vector_dot)) / s.length
        } else {
            Vector3::zeros()
        };
        let moment = s.lever.cross(&s.unit);
        let moment_dot = lever_dot.cross(&s.unit) + s.lever.cross(&unit_dot);
        let angular_dot = e.transpose() * moment_dot + e_dot.transpose() * moment;
        for k in 0..3 {
            j_dot[(i, k)] = -unit_dot[k];
            j_dot[(i, 3 + k)] = -angular_dot[k];
        }
    }
    j_dot
}

/// The time derivative `J̇(q, q̇)` (m × n), exact: the active columns of
/// [`jacobian_full_rate`] with the inactive rates zero.
pub fn jacobian_rate(robot: &Robot, q: &[f64], qdot: &[f64]) -> DMatrix<f64> {
    let full = jacobian_full_rate(robot, &robot.pose(q), &robot.pose(qdot));
    let active = robot.dof.active();
    DMatrix::from_fn(full.nrows(), active.len(), |i, k| full[(i, active[k])])
}
