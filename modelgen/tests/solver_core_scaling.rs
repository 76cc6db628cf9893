//! The core active-set redistribution on the scaling robots of `robots/` with redundancy
//! above 2 (planar 6 and 8 cables, r = 3 and 5; spatial 12 cables, r = 6): KKT, clarabel,
//! the box, the status, iteration counts and continuity.

mod solver_support;

use nalgebra::DVector;
use rand::Rng;
use solver_support::*;
use taut_core::redistribution::{RedistributionStatus, iteration_limit};
use taut_model::dynamics;
use taut_model::redistribution::RedistributionStatus as ReferenceStatus;

#[test]
fn core_meets_the_kkt_conditions_on_the_scaling_robots() {
    let problems = count("SOLVER_SCALING_KKT_PROBLEMS", 50_000);
    for (seed, robot) in high_redundancy_robots().iter().enumerate() {
        let mut rng = rng(210 + seed as u64);
        let (m, r) = (robot.m(), robot.redundancy());
        let (mut worst, mut cold_max, mut cold_total) = (Kkt::default(), 0, 0u64);
        for p in 0..problems {
            let j = random_jacobian(robot, &mut rng);
            let draw = if p % 2 == 0 {
                Draw::Interior
            } else {
                Draw::Boundary
            };
            let u_star = target(m, r, robot.limits, draw, &mut rng);
            let w = wrench_of(&j, &u_star);
            let result = core_cold(&j, &w, robot.limits);
            assert_eq!(result.status, RedistributionStatus::Solved, "{u_star:?}");
            let k = kkt(&j, &w, &result.u, robot.limits);
            assert!(k.max() <= 1e-9, "{}: {k:?} for u* = {u_star:?}", robot.name);
            worst.equality = worst.equality.max(k.equality);
            worst.optimality = worst.optimality.max(k.optimality);
            cold_max = cold_max.max(result.iterations);
            cold_total += u64::from(result.iterations);
        }
        println!(
            "{} (r = {r}): {problems} feasible problems, max KKT residuals: equality {:.2e}, \
             optimality {:.2e}; cold iterations max {cold_max}, mean {:.2}",
            robot.name,
            worst.equality,
            worst.optimality,
            cold_total as f64 / problems as f64
        );
    }
}

#[test]
fn core_agrees_with_clarabel_on_the_scaling_robots() {
    let problems = count("SOLVER_SCALING_CLARABEL_PROBLEMS", 1_500);
    for (seed, robot) in high_redundancy_robots().iter().enumerate() {
        let mut rng = rng(220 + seed as u64);
        let (m, r) = (robot.m(), robot.redundancy());
        let (mut worst, mut reference_off) = (0.0_f64, 0);
        for p in 0..problems {
            let j = random_jacobian(robot, &mut rng);
            let draw = if p % 2 == 0 {
                Draw::Interior
            } else {
                Draw::Boundary
            };
            let w = wrench_of(&j, &target(m, r, robot.limits, draw, &mut rng));
            let result = core_cold(&j, &w, robot.limits);
            let (reference, status) = clarabel(&j, &w, robot.limits);
            let d = max_diff(&result.u, &reference) / force_scale(robot.limits);
            if status != ReferenceStatus::Solved || d > 1e-7 {
                // Clarabel's iteration limit, or an answer its own KKT residual disowns.
                let theirs = kkt(&j, &w, &reference, robot.limits).max();
                assert!(
                    status != ReferenceStatus::Solved || theirs >= d / 10.0,
                    "{}: |u − u_clarabel|/F = {d:e}, clarabel KKT {theirs:e}",
                    robot.name
                );
                reference_off += 1;
                continue;
            }
            worst = worst.max(d);
        }
        println!(
            "{}: {problems} problems, max |u − u_clarabel|∞ / F = {worst:.2e} ({reference_off} \
             clarabel failures or inaccurate answers)",
            robot.name
        );
        assert!(reference_off * 100 <= problems);
    }
}

#[test]
fn core_status_is_exact_on_the_scaling_robots() {
    // Against the brute-force margin where it is affordable (r = 3: 495 vertex systems;
    // r = 5: 8008), against clarabel on clearly feasible and clearly infeasible wrenches
    // for the 12-cable robot (r = 6 would need 346 104 systems per margin).
    for robot in high_redundancy_robots() {
        let mut rng = rng(230);
        let (m, r) = (robot.m(), robot.redundancy());
        let scale = force_scale(robot.limits);
        let band = 1e-9 * scale;
        let (mut infeasible, mut feasible, mut near) = (0, 0, 0);
        if r <= 3 {
            for (j, w) in boundary_problems(&robot, 600, &mut rng) {
                let t = margin(&j, &w, robot.limits);
                if t.abs() <= band {
                    continue;
                }
                let result = core_cold(&j, &w, robot.limits);
                near += usize::from(t.abs() < 1e-5 * scale);
                let expected = if t > 0.0 {
                    infeasible += 1;
                    RedistributionStatus::Infeasible
                } else {
                    feasible += 1;
                    RedistributionStatus::Solved
                };
                assert_eq!(result.status, expected, "{}: t* = {t:e}", robot.name);
            }
        } else {
            let problems = if r <= 5 { 60 } else { 450 };
            for p in 0..problems {
                let q = random_pose(&robot, &mut rng);
                let j = taut_model::kinematics::jacobian(&robot, &q);
                let (w, slack_or_infeasible) = match p % 3 {
                    0 => (dynamics::static_wrench(&robot, &q) * 10.0, None),
                    1 => {
                        let u = target(m, r, robot.limits, Draw::Interior, &mut rng);
                        let slack = u
                            .iter()
                            .map(|x| (x - robot.limits.u_min).min(robot.limits.u_max - x))
                            .fold(f64::INFINITY, f64::min);
                        (wrench_of(&j, &u), Some(slack))
                    }
                    _ => {
                        let u = target(m, r, robot.limits, Draw::Wide, &mut rng);
                        (wrench_of(&j, &u), None)
                    }
                };
                let result = core_cold(&j, &w, robot.limits);
                assert!(in_box(&result.u, robot.limits));
                let t = if r <= 5 {
                    Some(margin(&j, &w, robot.limits))
                } else {
                    None
                };
                let expected = match (t, slack_or_infeasible) {
                    (Some(t), _) if t.abs() <= band => continue,
                    (Some(t), _) => t > 0.0,
                    // Interior targets with slack: feasible by construction.
                    (None, Some(slack)) if slack > 1e-6 * scale => false,
                    (None, Some(_)) => continue,
                    // Otherwise trust clarabel where it is decisive.
                    (None, None) => match clarabel(&j, &w, robot.limits).1 {
                        ReferenceStatus::Infeasible => true,
                        ReferenceStatus::Solved => false,
                        ReferenceStatus::SolverFailure => continue,
                    },
                };
                if expected {
                    infeasible += 1;
                } else {
                    feasible += 1;
                }
                near += usize::from(t.is_some_and(|t| t.abs() < 1e-5 * scale));
                let expected = if expected {
                    RedistributionStatus::Infeasible
                } else {
                    RedistributionStatus::Solved
                };
                assert_eq!(result.status, expected, "{}: t* = {t:?}", robot.name);
            }
        }
        println!(
            "{} (r = {r}): status right on {infeasible} infeasible and {feasible} feasible \
             wrenches ({near} within 1e-5 F of the boundary)",
            robot.name
        );
        assert!(infeasible > 10 && feasible > 10);
    }
}

#[test]
fn core_never_leaves_the_box_on_the_scaling_robots() {
    let problems = count("SOLVER_SCALING_BOX_PROBLEMS", 50_000);
    for robot in high_redundancy_robots() {
        let (m, n) = (robot.m(), robot.n());
        let mut rng = rng(240);
        let mut warm = Warm::for_robot(&robot);
        let (mut statuses, mut worst_robot, mut worst_wild) = ([0usize; 3], 0, 0);
        let limit = iteration_limit(m, n);
        for p in 0..problems {
            let wild = p % 4 == 3;
            let (j, w, limits) = if wild {
                wild_problem(m, n, &mut rng)
            } else {
                let j = random_jacobian(&robot, &mut rng);
                let w = if p % 2 == 0 {
                    wrench_of(&j, &target(m, m - n, robot.limits, Draw::Wide, &mut rng))
                } else {
                    let scale = 10f64.powf(rng.random_range(-1.0..2.0));
                    DVector::from_fn(n, |_, _| scale * rng.random_range(-100.0..100.0))
                };
                (j, w, robot.limits)
            };
            let result = if p % 3 == 0 {
                warm.solve(&j, &w, limits)
            } else {
                core_cold(&j, &w, limits)
            };
            assert!(
                in_box(&result.u, limits),
                "{:?} outside {limits:?}",
                result.u
            );
            statuses[result.status as usize] += 1;
            if wild {
                worst_wild = worst_wild.max(result.iterations);
            } else {
                assert_ne!(result.status, RedistributionStatus::Degenerate);
                // Infeasible results include the weighted fallback's two stages.
                if result.status == RedistributionStatus::Solved {
                    worst_robot = worst_robot.max(result.iterations);
                } else {
                    assert!(result.iterations < 3 * limit);
                }
            }
        }
        println!(
            "{} (r = {}): {problems} problems: solved, infeasible, degenerate = {statuses:?}; max \
             iterations {worst_robot} on its Jacobians, {worst_wild} on wild input (limit {limit})",
            robot.name,
            m - n
        );
        assert!(worst_robot < limit);
    }
}

#[test]
fn core_is_lipschitz_on_the_scaling_robots() {
    for robot in high_redundancy_robots() {
        let mut warm = Warm::for_robot(&robot);
        let mut iterations = Vec::new();
        let path = circle(&robot, 0.01, 10_000, |j, w| {
            let r = warm.solve(j, w, robot.limits);
            iterations.push(r.iterations);
            (r.u, r.status)
        });
        let (estimate, bound) = lipschitz(&path, robot.limits);
        println!(
            "{}: L ≈ {estimate:.3} (bound (1 + √2 κ)/σ = {bound:.1}); warm-started iterations \
             max {}",
            robot.name,
            iterations.iter().skip(1).max().unwrap_or(&0)
        );
        assert!(estimate.is_finite() && estimate <= bound);
    }
}
