//! The Jacobian and its rate against finite differences of the cable lengths
//! (controller-math.md, "Kinematics and the Jacobian": `l̇ = J q̇`).

mod common;

use common::{all_robots, random_pose, random_vector, rng};
use nalgebra::DMatrix;
use taut_model::Robot;
use taut_model::kinematics::{cable_states, jacobian, jacobian_rate, lengths};

/// Poses per robot for the random checks.
const POSES: usize = 1000;

/// Random poses well inside each robot's frame (lengths stay far from zero).
fn poses(robot: &Robot, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = rng(seed);
    let (dp, da) = match robot.dof {
        taut_core::Dof::PlanarXz => (0.25, 0.5),
        taut_core::Dof::Spatial => (0.4, 0.5),
    };
    (0..POSES)
        .map(|_| random_pose(robot, &mut rng, dp, da))
        .collect()
}

/// `max |a − b| / max |b|`.
fn relative_error(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).amax() / b.amax()
}

/// Central differences of `l(q)`: column k is `(l(q + h e_k) − l(q − h e_k)) / 2h`.
fn length_differences(robot: &Robot, q: &[f64]) -> DMatrix<f64> {
    let h = 1e-6;
    let mut out = DMatrix::zeros(robot.m(), robot.n());
    for k in 0..robot.n() {
        let mut plus = q.to_vec();
        let mut minus = q.to_vec();
        plus[k] += h;
        minus[k] -= h;
        out.set_column(
            k,
            &((lengths(robot, &plus) - lengths(robot, &minus)) / (2.0 * h)),
        );
    }
    out
}

#[test]
fn jacobian_is_the_derivative_of_the_cable_lengths() {
    for (seed, robot) in all_robots().iter().enumerate() {
        let mut worst: f64 = 0.0;
        for q in poses(robot, 100 + seed as u64) {
            let error = relative_error(&length_differences(robot, &q), &jacobian(robot, &q));
            worst = worst.max(error);
        }
        assert!(
            worst <= 1e-7,
            "{}: worst relative error {worst:e}",
            robot.name
        );
    }
}

#[test]
fn jacobian_rate_is_the_derivative_of_the_jacobian_along_the_velocity() {
    for (seed, robot) in all_robots().iter().enumerate() {
        let mut rng = rng(200 + seed as u64);
        let mut worst: f64 = 0.0;
        for q in poses(robot, 300 + seed as u64) {
            let qdot = random_vector(robot.n(), &mut rng, 1.0);
            let h = 1e-6;
            let plus: Vec<f64> = q.iter().zip(&qdot).map(|(a, v)| a + h * v).collect();
            let minus: Vec<f64> = q.iter().zip(&qdot).map(|(a, v)| a - h * v).collect();
            let differences = (jacobian(robot, &plus) - jacobian(robot, &minus)) / (2.0 * h);
            let exact = jacobian_rate(robot, &q, &qdot);
            worst = worst.max(relative_error(&differences, &exact));
        }
        assert!(
            worst <= 1e-7,
            "{}: worst relative error {worst:e}",
            robot.name
        );
    }
}

#[test]
fn jacobian_rows_are_minus_unit_vector_and_moment() {
    // Row i = −[r_iᵀ, (R b_i × r_i)ᵀ E]; at θ = 0, E = I, so the angular part is the moment.
    for robot in all_robots() {
        let q = robot.home_coordinates();
        let j = jacobian(&robot, &q);
        let states = cable_states(&robot, &robot.home);
        for (i, s) in states.iter().enumerate() {
            let moment = s.lever.cross(&s.unit);
            let full = [s.unit.x, s.unit.y, s.unit.z, moment.x, moment.y, moment.z];
            for (k, &c) in robot.dof.active().iter().enumerate() {
                assert!(
                    (j[(i, k)] + full[c]).abs() < 1e-15,
                    "{} row {i}",
                    robot.name
                );
            }
        }
    }
}

#[test]
fn planar_jacobian_is_the_spatial_one_restricted_to_x_z_beta() {
    // The planar robot is the spatial model with y, α, γ held at zero.
    let planar = common::paper_config1();
    let mut spatial = planar.clone();
    spatial.dof = taut_core::Dof::Spatial;
    let mut rng = rng(7);
    for _ in 0..100 {
        let q = random_pose(&planar, &mut rng, 0.2, 0.4);
        let qdot = random_vector(3, &mut rng, 1.0);
        let full_q = [q[0], 0.0, q[1], 0.0, q[2], 0.0];
        let full_qdot = [qdot[0], 0.0, qdot[1], 0.0, qdot[2], 0.0];
        let jp = jacobian(&planar, &q);
        let js = jacobian(&spatial, &full_q);
        let jdp = jacobian_rate(&planar, &q, &qdot);
        let jds = jacobian_rate(&spatial, &full_q, &full_qdot);
        for (k, c) in [0, 2, 4].into_iter().enumerate() {
            assert_eq!(jp.column(k), js.column(c));
            assert_eq!(jdp.column(k), jds.column(c));
        }
    }
}
