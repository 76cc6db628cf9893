//! The reference force redistribution (eqs. 34–36): known optima, the KKT conditions via the
//! active-set characterisation `u_i = clamp((J λ)_i, u_min, u_max)`, the closed form for
//! redundancy 1, bounds, and infeasibility.

mod common;

use common::{all_robots, paper_config1, paper_config2, random_pose, rng, spatial_cube8};
use nalgebra::{DMatrix, DVector};
use rand::Rng;
use rand::rngs::SmallRng;
use taut_model::dynamics::static_wrench;
use taut_model::kinematics::jacobian;
use taut_model::redistribution::{
    QpSettings, RedistributionStatus, is_wrench_feasible, redistribute, wrench_residual,
};
use taut_model::{Limits, Robot};

const PROBLEMS: usize = 300;

fn clamp(v: &DVector<f64>, limits: Limits) -> DVector<f64> {
    v.map(|x| x.clamp(limits.u_min, limits.u_max))
}

/// A random pose and a problem with a known optimum: pick target tensions spread over and
/// beyond the box, λ = J⁺ u_target, `u* = clamp(J λ)` and `w = −Jᵀ u*`. By the KKT
/// conditions (module docs of `redistribution`) u* is the unique optimum for w.
fn known_optimum(robot: &Robot, rng: &mut SmallRng) -> (DMatrix<f64>, DVector<f64>, DVector<f64>) {
    let q = random_pose(robot, rng, 0.15, 0.15);
    let j = jacobian(robot, &q);
    let target = DVector::from_fn(robot.m(), |_, _| rng.random_range(-20.0..150.0));
    let lambda = j.clone().svd(true, true).solve(&target, 1e-14).unwrap();
    let optimum = clamp(&(&j * lambda), robot.limits);
    let wrench = -j.transpose() * &optimum;
    (j, wrench, optimum)
}

#[test]
fn redistribution_finds_the_known_optimum() {
    for (seed, robot) in all_robots().iter().enumerate() {
        let mut rng = rng(40 + seed as u64);
        let (mut active, mut free) = (0, 0);
        for _ in 0..PROBLEMS {
            let (j, w, optimum) = known_optimum(robot, &mut rng);
            let r = redistribute(&j, &w, robot.limits, &QpSettings::default());
            assert_eq!(r.status, RedistributionStatus::Solved, "{}", robot.name);
            let error = (&r.forces - &optimum).amax();
            assert!(error <= 1e-7, "{}: |u − u*| = {error:e}", robot.name);
            for &u in optimum.iter() {
                if u == robot.limits.u_min || u == robot.limits.u_max {
                    active += 1;
                } else {
                    free += 1;
                }
            }
        }
        // The problems exercise both free cables and active bounds.
        assert!(
            active > PROBLEMS / 2 && free > PROBLEMS,
            "{active} active, {free} free"
        );
    }
}

#[test]
fn redistribution_satisfies_the_kkt_conditions_and_the_bounds() {
    // Optimality of min ½‖u‖² s.t. −Jᵀu = w, box ⇔ there is λ with u_i = (Jλ)_i for every free
    // cable, (Jλ)_i ≥ u_max at the upper bound and (Jλ)_i ≤ u_min at the lower bound. λ is
    // recovered from the free cables by least squares (unique when J_F has rank n).
    let tol = 1e-7;
    for (seed, robot) in all_robots().iter().enumerate() {
        let mut rng = rng(50 + seed as u64);
        let limits = robot.limits;
        let mut checked = 0;
        let (mut solved, mut attempts) = (0, 0);
        while solved < PROBLEMS {
            attempts += 1;
            assert!(
                attempts < 10 * PROBLEMS,
                "{}: too few feasible problems",
                robot.name
            );
            // A realistic wrench: the static load plus a random dynamic part.
            let q = random_pose(robot, &mut rng, 0.1, 0.1);
            let j = jacobian(robot, &q);
            let w = static_wrench(robot, &q)
                + DVector::from_fn(robot.n(), |k, _| {
                    let scale = if robot.dof.is_angle(k) { 1.0 } else { 15.0 };
                    rng.random_range(-scale..scale)
                });
            let r = redistribute(&j, &w, limits, &QpSettings::default());
            let u = &r.forces;
            if r.status != RedistributionStatus::Solved {
                continue;
            }
            solved += 1;
            assert!(
                u.iter()
                    .all(|&x| x >= limits.u_min - 1e-9 && x <= limits.u_max + 1e-9)
            );
            assert!(wrench_residual(&j, &w, u) <= 1e-8, "−Jᵀu = w");
            let free: Vec<usize> = (0..robot.m())
                .filter(|&i| u[i] > limits.u_min + tol && u[i] < limits.u_max - tol)
                .collect();
            let j_free = DMatrix::from_fn(free.len(), robot.n(), |a, k| j[(free[a], k)]);
            if free.len() < robot.n() || j_free.rank(1e-6) < robot.n() {
                continue; // λ not determined by the free cables (degenerate; rare)
            }
            let u_free = DVector::from_fn(free.len(), |a, _| u[free[a]]);
            let lambda = j_free.svd(true, true).solve(&u_free, 1e-14).unwrap();
            let ju = &j * &lambda;
            for i in 0..robot.m() {
                if free.contains(&i) {
                    assert!((u[i] - ju[i]).abs() <= tol, "stationarity, cable {i}");
                } else if u[i] >= limits.u_max - tol {
                    assert!(
                        ju[i] >= limits.u_max - tol,
                        "upper multiplier sign, cable {i}"
                    );
                } else {
                    assert!(
                        ju[i] <= limits.u_min + tol,
                        "lower multiplier sign, cable {i}"
                    );
                }
            }
            checked += 1;
        }
        assert!(
            checked >= PROBLEMS * 9 / 10,
            "{}: only {checked} checked",
            robot.name
        );
    }
}

#[test]
fn redundancy_one_matches_the_closed_form() {
    // r = 1: u = u_p + t·ν, ν spanning null(Jᵀ), u_p the least-norm solution (u_p ⟂ ν). The box
    // gives an interval for t; the optimum is t* = clamp(0, interval), infeasible if empty.
    for (seed, robot) in [paper_config1(), paper_config2()].iter().enumerate() {
        let mut rng = rng(60 + seed as u64);
        let limits = robot.limits;
        let (mut feasible, mut infeasible) = (0, 0);
        for _ in 0..PROBLEMS {
            let q = random_pose(robot, &mut rng, 0.1, 0.1);
            let j = jacobian(robot, &q);
            let g = static_wrench(robot, &q);
            let w = DVector::from_fn(3, |k, _| {
                g[k] + rng.random_range(-30.0..30.0) * if k == 2 { 0.1 } else { 1.0 }
            });
            let jt = j.transpose();
            let svd = jt.clone().svd(true, true);
            let u_p = svd.solve(&(-&w), 1e-14).unwrap();
            let v_t = svd.v_t.as_ref().unwrap();
            // Full SVD of the 3 × 4 Jᵀ: the null vector is orthogonal to the 3 rows of Vᵀ.
            let full = jt.clone().insert_row(3, 0.0).svd(true, true);
            let k = (0..4)
                .min_by(|&a, &b| full.singular_values[a].total_cmp(&full.singular_values[b]))
                .unwrap();
            let nu = full.v_t.as_ref().unwrap().row(k).transpose();
            assert!((&jt * &nu).amax() < 1e-12 && v_t.nrows() == 3);
            let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
            for i in 0..4 {
                let (a, b) = (
                    (limits.u_min - u_p[i]) / nu[i],
                    (limits.u_max - u_p[i]) / nu[i],
                );
                lo = lo.max(a.min(b));
                hi = hi.min(a.max(b));
            }
            let r = redistribute(&j, &w, limits, &QpSettings::default());
            if hi - lo > 1e-6 {
                let t = 0.0_f64.clamp(lo, hi);
                let expected = &u_p + &nu * t;
                assert_eq!(r.status, RedistributionStatus::Solved);
                assert!(
                    (&r.forces - &expected).amax() <= 1e-7,
                    "{} vs {expected}",
                    r.forces
                );
                feasible += 1;
            } else if hi - lo < -1e-6 {
                assert_eq!(
                    r.status,
                    RedistributionStatus::Infeasible,
                    "interval [{lo}, {hi}]"
                );
                infeasible += 1;
            }
            assert!(
                r.forces
                    .iter()
                    .all(|&x| x.is_finite() && (limits.u_min..=limits.u_max).contains(&x))
            );
        }
        assert!(
            feasible > PROBLEMS / 5 && infeasible > PROBLEMS / 5,
            "{feasible} feasible, {infeasible} infeasible"
        );
    }
}

#[test]
fn ten_times_gravity_is_infeasible_with_finite_forces_in_the_box() {
    for robot in all_robots() {
        let q = robot.home_coordinates();
        let j = jacobian(&robot, &q);
        let w = static_wrench(&robot, &q) * 10.0;
        let r = redistribute(&j, &w, robot.limits, &QpSettings::default());
        assert_eq!(r.status, RedistributionStatus::Infeasible, "{}", robot.name);
        assert!(!is_wrench_feasible(&j, &w, robot.limits));
        let limits = robot.limits;
        assert!(
            r.forces
                .iter()
                .all(|&x| x.is_finite() && (limits.u_min..=limits.u_max).contains(&x))
        );
        // The fallback is the box-constrained least-squares compromise: it misses w by no
        // more than the clamped least-norm solution does.
        let least_norm = (-j.transpose()).svd(true, true).solve(&w, 1e-14).unwrap();
        let clamped = clamp(&least_norm, limits);
        let miss = |u: &DVector<f64>| (j.transpose() * u + &w).norm();
        assert!(
            miss(&r.forces) <= miss(&clamped) + 1e-9,
            "{} vs {}",
            miss(&r.forces),
            miss(&clamped)
        );
    }
}

#[test]
fn non_finite_input_is_a_solver_failure_with_finite_forces() {
    let robot = spatial_cube8();
    let q = robot.home_coordinates();
    let j = jacobian(&robot, &q);
    let mut w = static_wrench(&robot, &q);
    w[0] = f64::NAN;
    let r = redistribute(&j, &w, robot.limits, &QpSettings::default());
    assert_eq!(r.status, RedistributionStatus::SolverFailure);
    assert!(r.forces.iter().all(|x| x.is_finite()));
}

#[test]
fn wrench_feasibility_agrees_with_redistribution_status() {
    let robot = spatial_cube8();
    let mut rng = rng(70);
    let (mut yes, mut no) = (0, 0);
    for _ in 0..100 {
        let q = random_pose(&robot, &mut rng, 0.2, 0.2);
        let j = jacobian(&robot, &q);
        let w = static_wrench(&robot, &q) * rng.random_range(0.0..8.0);
        let feasible = is_wrench_feasible(&j, &w, robot.limits);
        let r = redistribute(&j, &w, robot.limits, &QpSettings::default());
        assert_eq!(feasible, r.status == RedistributionStatus::Solved);
        if feasible { yes += 1 } else { no += 1 }
    }
    assert!(yes > 10 && no > 10, "{yes} feasible, {no} infeasible");
}
