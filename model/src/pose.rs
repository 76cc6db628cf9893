//! Orientation: `R = Rz(γ)·Ry(β)·Rx(α)` and the Euler-rate matrix `E(θ)` with `ω = E θ̇`.

use nalgebra::{Matrix3, Vector3};

/// Rotation matrix `R = Rz(γ)·Ry(β)·Rx(α)` for `θ = (α, β, γ)` (roll, pitch, yaw).
pub fn rotation(theta: [f64; 3]) -> Matrix3<f64> {
    let [rx, ry, rz] = elementary_rotations(theta);
    rz * ry * rx
}

/// `[Rx(α), Ry(β), Rz(γ)]`.
fn elementary_rotations(theta: [f64; 3]) -> [Matrix3<f64>; 3] {
    let [a, b, g] = theta;
    let (sa, ca) = a.sin_cos();
    let (sb, cb) = b.sin_cos();
    let (sg, cg) = g.sin_cos();
    [
        Matrix3::new(1.0, 0.0, 0.0, 0.0, ca, -sa, 0.0, sa, ca),
        Matrix3::new(cb, 0.0, sb, 0.0, 1.0, 0.0, -sb, 0.0, cb),
        Matrix3::new(cg, -sg, 0.0, sg, cg, 0.0, 0.0, 0.0, 1.0),
    ]
}

/// Partial derivative `∂R/∂θ_k` (k = 0: α, 1: β, 2: γ).
pub fn rotation_derivative(theta: [f64; 3], k: usize) -> Matrix3<f64> {
    let [a, b, g] = theta;
    let (sa, ca) = a.sin_cos();
    let (sb, cb) = b.sin_cos();
    let (sg, cg) = g.sin_cos();
    let [rx, ry, rz] = elementary_rotations(theta);
    match k {
        0 => rz * ry * Matrix3::new(0.0, 0.0, 0.0, 0.0, -sa, -ca, 0.0, ca, -sa),
        1 => rz * Matrix3::new(-sb, 0.0, cb, 0.0, 0.0, 0.0, -cb, 0.0, -sb) * rx,
        _ => Matrix3::new(-sg, -cg, 0.0, cg, -sg, 0.0, 0.0, 0.0, 0.0) * ry * rx,
    }
}

/// Euler-rate matrix `E(θ)` of eq. (9): world angular velocity `ω = E(θ)·θ̇`.
pub fn euler_rate_matrix(theta: [f64; 3]) -> Matrix3<f64> {
    let [_, b, g] = theta;
    let (sb, cb) = b.sin_cos();
    let (sg, cg) = g.sin_cos();
    Matrix3::new(cb * cg, -sg, 0.0, cb * sg, cg, 0.0, -sb, 0.0, 1.0)
}

/// Partial derivative `∂E/∂θ_k` (k = 0: α, 1: β, 2: γ).
pub fn euler_rate_matrix_derivative(theta: [f64; 3], k: usize) -> Matrix3<f64> {
    let [_, b, g] = theta;
    let (sb, cb) = b.sin_cos();
    let (sg, cg) = g.sin_cos();
    match k {
        0 => Matrix3::zeros(),
        1 => Matrix3::new(-sb * cg, 0.0, 0.0, -sb * sg, 0.0, 0.0, -cb, 0.0, 0.0),
        _ => Matrix3::new(-cb * sg, -cg, 0.0, cb * cg, -sg, 0.0, 0.0, 0.0, 0.0),
    }
}

/// Position part `p` of a full pose.
pub fn position(pose: &[f64; 6]) -> Vector3<f64> {
    Vector3::new(pose[0], pose[1], pose[2])
}

/// Orientation part `θ = (α, β, γ)` of a full pose.
pub fn angles(pose: &[f64; 6]) -> [f64; 3] {
    [pose[3], pose[4], pose[5]]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn central<F: Fn([f64; 3]) -> Matrix3<f64>>(f: F, theta: [f64; 3], k: usize) -> Matrix3<f64> {
        let h = 1e-6;
        let mut plus = theta;
        let mut minus = theta;
        plus[k] += h;
        minus[k] -= h;
        (f(plus) - f(minus)) / (2.0 * h)
    }

    #[test]
    fn rotation_is_orthonormal_with_unit_determinant() {
        let r = rotation([0.3, -0.7, 1.1]);
        assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-14);
        assert!((r.determinant() - 1.0).abs() < 1e-14);
    }

    #[test]
    fn analytic_derivatives_match_central_differences() {
        let theta = [0.3, -0.7, 1.1];
        for k in 0..3 {
            let dr = rotation_derivative(theta, k) - central(rotation, theta, k);
            let de = euler_rate_matrix_derivative(theta, k) - central(euler_rate_matrix, theta, k);
            assert!(dr.norm() < 1e-9, "dR/dθ{k}: {dr}");
            assert!(de.norm() < 1e-9, "dE/dθ{k}: {de}");
        }
    }

    #[test]
    fn euler_rate_matrix_maps_angle_rates_to_world_angular_velocity() {
        // ω× = Ṙ Rᵀ; check ω = E θ̇ against it.
        let theta = [0.2, 0.4, -0.9];
        let rate = Vector3::new(0.5, -1.2, 0.8);
        let rdot: Matrix3<f64> = (0..3)
            .map(|k| rotation_derivative(theta, k) * rate[k])
            .sum();
        let w = rdot * rotation(theta).transpose();
        let omega = Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
        assert!((euler_rate_matrix(theta) * rate - omega).norm() < 1e-12);
    }
}
