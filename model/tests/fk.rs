//! Forward kinematics by Levenberg–Marquardt and the velocity estimate `q̇ = J⁺ l̇`.

mod common;

use common::{all_robots, random_pose, random_vector, rng};
use taut_model::Robot;
use taut_model::dynamics::static_wrench;
use taut_model::fk::{FkSettings, forward_kinematics, velocity_from_cable_rates};
use taut_model::kinematics::{jacobian, lengths};
use taut_model::redistribution::is_wrench_feasible;

const POSES: usize = 300;

/// Random poses in the wrench-feasible workspace (the static load is realisable within
/// [u_min, u_max]) within ±0.15 m and ±0.2 rad of home (±10° for the spatial robot).
/// (Outside it, paper config 1 has local minima of ‖l(q) − l_measured‖ that a cold start
/// from home can fall into.)
fn workspace_pose(robot: &Robot, rng: &mut rand::rngs::SmallRng) -> Vec<f64> {
    let da = match robot.dof {
        taut_core::Dof::PlanarXz => 0.2,
        taut_core::Dof::Spatial => 10f64.to_radians(),
    };
    loop {
        let q = random_pose(robot, rng, 0.15, da);
        if is_wrench_feasible(
            &jacobian(robot, &q),
            &static_wrench(robot, &q),
            robot.limits,
        ) {
            return q;
        }
    }
}

fn recover(robot: &Robot, truth: &[f64], guess: &[f64]) {
    let l = lengths(robot, truth);
    let result = forward_kinematics(robot, l.as_slice(), guess, &FkSettings::default());
    assert!(
        result.converged,
        "{}: not converged from {guess:?}: {result:?}",
        robot.name
    );
    let error = result
        .q
        .iter()
        .zip(truth)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        error <= 1e-9,
        "{}: |q − q_true|∞ = {error:e}, truth {truth:?}, {result:?}",
        robot.name
    );
    assert!(result.residual_norm <= 1e-12);
}

#[test]
fn forward_kinematics_recovers_poses_from_a_warm_start() {
    for (seed, robot) in all_robots().iter().enumerate() {
        let mut rng = rng(80 + seed as u64);
        for _ in 0..POSES {
            let truth = workspace_pose(robot, &mut rng);
            let guess: Vec<f64> = truth
                .iter()
                .zip(random_vector(robot.n(), &mut rng, 0.01))
                .map(|(a, d)| a + d)
                .collect();
            recover(robot, &truth, &guess);
        }
    }
}

#[test]
fn forward_kinematics_recovers_poses_from_home() {
    for (seed, robot) in all_robots().iter().enumerate() {
        let mut rng = rng(90 + seed as u64);
        for _ in 0..POSES {
            let truth = workspace_pose(robot, &mut rng);
            recover(robot, &truth, &robot.home_coordinates());
        }
    }
}

#[test]
fn forward_kinematics_from_the_true_pose_takes_no_iterations() {
    for robot in all_robots() {
        let q = robot.home_coordinates();
        let l = lengths(&robot, &q);
        let result = forward_kinematics(&robot, l.as_slice(), &q, &FkSettings::default());
        assert!(result.converged && result.iterations == 0 && result.residual_norm == 0.0);
    }
}

#[test]
fn forward_kinematics_of_inconsistent_lengths_converges_to_a_least_squares_pose() {
    // Lengths with ±0.1 mm noise (about five encoder counts): no pose fits them all; LM stops at a stationary point of
    // ½‖l(q) − l_measured‖², where Jᵀ f = 0.
    for (seed, robot) in all_robots().iter().enumerate() {
        let mut rng = rng(95 + seed as u64);
        for _ in 0..50 {
            let truth = workspace_pose(robot, &mut rng);
            let noisy: Vec<f64> = lengths(robot, &truth)
                .iter()
                .zip(random_vector(robot.m(), &mut rng, 1e-4))
                .map(|(l, d)| l + d)
                .collect();
            let result = forward_kinematics(robot, &noisy, &truth, &FkSettings::default());
            assert!(result.converged, "{result:?}");
            let f = lengths(robot, result.q.as_slice()) - nalgebra::DVector::from_vec(noisy);
            let gradient = jacobian(robot, result.q.as_slice()).transpose() * f;
            assert!(gradient.amax() <= 1e-13, "Jᵀf = {gradient}");
        }
    }
}

#[test]
fn velocity_estimate_inverts_the_jacobian_on_consistent_rates() {
    for (seed, robot) in all_robots().iter().enumerate() {
        let mut rng = rng(99 + seed as u64);
        for _ in 0..POSES {
            let q = workspace_pose(robot, &mut rng);
            let qdot = random_vector(robot.n(), &mut rng, 1.0);
            let ldot = jacobian(robot, &q) * nalgebra::DVector::from_column_slice(&qdot);
            let estimate = velocity_from_cable_rates(robot, &q, ldot.as_slice());
            let error = estimate
                .iter()
                .zip(&qdot)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(error <= 1e-10, "{}: {error:e}", robot.name);
        }
    }
}
