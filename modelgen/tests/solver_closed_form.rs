//! The generated redundancy-1 redistribution (`taut_modelgen::solver`, evaluated by the IR
//! interpreter) on the paper robots: KKT conditions, agreement with the clarabel reference
//! and with the core active-set solver, the box, infeasibility, degenerate input and
//! continuity along trajectories.

mod solver_support;

use nalgebra::{DMatrix, DVector};
use rand::Rng;
use solver_support::*;
use taut_core::redistribution::RedistributionStatus;
use taut_model::redistribution::RedistributionStatus as ReferenceStatus;
use taut_model::{Limits, dynamics, kinematics};
use taut_modelgen::codegen::Function;
use taut_modelgen::solver::redistribution_function;

/// The generated function for the 4-cable planar robots.
fn function() -> Function {
    redistribution_function(3, 4, &test_weights(taut_core::Dof::PlanarXz)).expect("schedules")
}

/// `v / ‖v‖` with `v_i = (−1)^i det J_{−i}`, the unit null vector of Jᵀ (m = n + 1).
fn unit_null_vector(j: &DMatrix<f64>) -> Vec<f64> {
    let v: Vec<f64> = (0..j.nrows())
        .map(|i| {
            let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
            sign * j.clone().remove_row(i).determinant()
        })
        .collect();
    let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    v.iter().map(|x| x / norm).collect()
}

/// The generated function for `robot`'s dimensions.
fn function_for(robot: &taut_model::Robot) -> Function {
    redistribution_function(robot.n(), robot.m(), &test_weights(robot.dof)).expect("schedules")
}

#[test]
fn closed_form_meets_the_kkt_conditions_on_random_feasible_problems() {
    let problems = count("SOLVER_KKT_PROBLEMS", 100_000);
    for (seed, robot) in redundancy_one_robots().iter().enumerate() {
        let f = function_for(robot);
        let mut rng = rng(10 + seed as u64);
        let (mut worst, mut at_bound, mut few_free) = (Kkt::default(), 0, 0);
        for p in 0..problems {
            let j = random_jacobian(robot, &mut rng);
            let draw = if p % 2 == 0 {
                Draw::Interior
            } else {
                Draw::Boundary
            };
            let u_star = target(robot.m(), 1, robot.limits, draw, &mut rng);
            let w = wrench_of(&j, &u_star);
            let (u, status) = closed_form(&f, &j, &w, robot.limits);
            assert_eq!(status, RedistributionStatus::Solved, "{u_star:?}");
            let k = kkt(&j, &w, &u, robot.limits);
            assert!(k.max() <= 1e-9, "{}: {k:?} for u* = {u_star:?}", robot.name);
            few_free += usize::from(k.free < robot.n());
            worst.equality = worst.equality.max(k.equality);
            worst.bounds = worst.bounds.max(k.bounds);
            worst.optimality = worst.optimality.max(k.optimality);
            at_bound += robot.m() - k.free;
        }
        println!(
            "{}: {problems} feasible problems, max KKT residuals: equality {:.2e}, bounds {:.2e}, \
             optimality {:.2e}; {at_bound} cables at a bound, {few_free} optima with fewer \
             free cables than coordinates",
            robot.name, worst.equality, worst.bounds, worst.optimality
        );
        assert!(
            at_bound > problems / 4,
            "the problems exercise active bounds"
        );
    }
}

#[test]
fn closed_form_agrees_with_clarabel_on_feasible_problems() {
    let problems = count("SOLVER_CLARABEL_PROBLEMS", 5_000);
    for (seed, robot) in redundancy_one_robots().iter().enumerate() {
        let f = function_for(robot);
        let mut rng = rng(20 + seed as u64);
        let (mut worst, mut reference_failures, mut reference_inaccurate) = (0.0_f64, 0, 0);
        for p in 0..problems {
            let j = random_jacobian(robot, &mut rng);
            let draw = if p % 2 == 0 {
                Draw::Interior
            } else {
                Draw::Boundary
            };
            let w = wrench_of(&j, &target(robot.m(), 1, robot.limits, draw, &mut rng));
            let (u, status) = closed_form(&f, &j, &w, robot.limits);
            let (reference, reference_status) = clarabel(&j, &w, robot.limits);
            assert_eq!(status, RedistributionStatus::Solved);
            if reference_status == ReferenceStatus::SolverFailure {
                // Clarabel ran into its iteration limit at the tightened tolerances.
                reference_failures += 1;
                continue;
            }
            assert_eq!(reference_status, ReferenceStatus::Solved);
            let d = max_diff(&u, &reference) / force_scale(robot.limits);
            if d > 1e-7 {
                // Beyond clarabel's usual accuracy: then clarabel's own KKT residual shows
                // that it is the one that is off.
                let theirs = kkt(&j, &w, &reference, robot.limits).max();
                let ours = kkt(&j, &w, &u, robot.limits).max();
                assert!(
                    ours <= 1e-9 && theirs >= d / 10.0,
                    "{}: |u − u_clarabel|/F = {d:e}, KKT ours {ours:e}, clarabel {theirs:e}",
                    robot.name
                );
                reference_inaccurate += 1;
                continue;
            }
            worst = worst.max(d);
        }
        println!(
            "{}: {problems} problems, max |u − u_clarabel|∞ / F = {worst:.2e} \
             ({reference_failures} clarabel failures, {reference_inaccurate} where clarabel's own \
             KKT residual is larger than the difference)",
            robot.name
        );
        assert!(
            reference_failures * 1000 <= problems,
            "clarabel fails too often"
        );
    }
}

#[test]
fn closed_form_equals_the_core_solver_feasible_or_not() {
    let problems = count("SOLVER_CROSS_PROBLEMS", 60_000);
    for (seed, robot) in redundancy_one_robots().iter().enumerate() {
        let f = function_for(robot);
        let enumerated = taut_modelgen::solver::fallback_candidates(robot.m(), robot.n())
            <= taut_modelgen::solver::MAX_FALLBACK_CANDIDATES;
        let mut rng = rng(30 + seed as u64);
        let mut warm = Warm::for_robot(robot);
        let (mut worst_solved, mut worst_fallback, mut infeasible) = (0.0_f64, 0.0_f64, 0);
        let (mut ill_conditioned, mut worst_scaled) = (0, 0.0_f64);
        let scale = force_scale(robot.limits);
        for _ in 0..problems {
            let j = random_jacobian(robot, &mut rng);
            let w = wrench_of(
                &j,
                &target(robot.m(), 1, robot.limits, Draw::Wide, &mut rng),
            );
            let (u, status) = closed_form(&f, &j, &w, robot.limits);
            let core = warm.solve(&j, &w, robot.limits);
            let d = max_diff(&u, &core.u) / scale;
            if status != core.status {
                // Only inside the tolerance band of the feasibility decision.
                let t = margin(&j, &w, robot.limits);
                assert!(
                    t.abs() <= 1e-9 * scale,
                    "{status:?} vs {:?}, t* = {t:e}",
                    core.status
                );
                continue;
            }
            match status {
                RedistributionStatus::Solved => worst_solved = worst_solved.max(d),
                RedistributionStatus::Infeasible => {
                    infeasible += 1;
                    if !enumerated {
                        // spatial-7: the generated fallback is the clamped compromise, the
                        // core's the weighted one (docs/redistribution.md, "What is left").
                        continue;
                    }
                    if d <= 1e-9 {
                        worst_fallback = worst_fallback.max(d);
                        continue;
                    }
                    // The fallback λ* = (b_q − t*)/|v̂_q| is ill-conditioned when the binding
                    // cable's null-vector entry is tiny (its violation barely depends on λ):
                    // rounding in t* is divided by |v̂_q|. Allow that amplification.
                    let slope = unit_null_vector(&j)
                        .iter()
                        .fold(1.0_f64, |s, v| s.min(v.abs()));
                    assert!(
                        d <= 1e-11 / slope,
                        "fallbacks differ by {d:e} F with min |v̂_i| = {slope:e}"
                    );
                    ill_conditioned += 1;
                    worst_scaled = worst_scaled.max(d * slope);
                }
                RedistributionStatus::Degenerate => panic!("degenerate at a regular pose"),
            }
        }
        println!(
            "{}: {problems} problems ({infeasible} infeasible): max |u_closed − u_core|∞ / F = \
             {worst_solved:.2e} solved, {worst_fallback:.2e} fallback; {ill_conditioned} \
             ill-conditioned fallbacks above 1e-9 (max difference × min |v̂_i| = {worst_scaled:.1e})",
            robot.name
        );
        assert!(ill_conditioned * 1000 <= problems);
        assert!(worst_solved <= 1e-9 && worst_fallback <= 1e-9);
        assert!(infeasible > problems / 10 && problems - infeasible > problems / 100);
    }
}

#[test]
fn closed_form_never_leaves_the_box_and_never_returns_nan() {
    // 10⁶ problems through the interpreter (≈ 2.5 µs each): 80 % on the paper robots
    // (feasible or not, up to 100× the static load), 20 % wild.
    let f = function();
    let problems = count("SOLVER_BOX_PROBLEMS", 1_000_000);
    let robots = paper_robots();
    let mut rng = rng(40);
    let mut statuses = [0usize; 3];
    let mut j = random_jacobian(&robots[0], &mut rng);
    let mut wild = false;
    for p in 0..problems {
        let robot = &robots[p % 2];
        let (w, limits) = if p % 5 == 4 {
            let (wj, w, limits) = wild_problem(4, 3, &mut rng);
            (j, wild) = (wj, true);
            (w, limits)
        } else {
            if p % 10 < 2 || wild {
                (j, wild) = (random_jacobian(robot, &mut rng), false);
            }
            let scale = 10f64.powf(rng.random_range(-1.0..2.0));
            let w = DVector::from_fn(3, |_, _| scale * rng.random_range(-100.0..100.0));
            (w, robot.limits)
        };
        let (u, status) = closed_form(&f, &j, &w, limits);
        assert!(
            in_box(&u, limits),
            "{u:?} outside {limits:?} for J = {j}, w = {w}"
        );
        if !wild {
            assert_ne!(status, RedistributionStatus::Degenerate, "J = {j}, w = {w}");
        }
        statuses[status as usize] += 1;
    }
    println!("{problems} problems: solved, infeasible, degenerate = {statuses:?}");
    assert!(statuses.iter().all(|&s| s > 0));
}

#[test]
fn closed_form_flags_every_infeasible_wrench_outside_the_tolerance_band() {
    let problems = count("SOLVER_INFEASIBLE_PROBLEMS", 4_000);
    for (seed, robot) in redundancy_one_robots().iter().enumerate() {
        let f = function_for(robot);
        let mut rng = rng(50 + seed as u64);
        let band = 1e-9 * force_scale(robot.limits);
        let (mut infeasible, mut feasible, mut in_band, mut near) = (0, 0, 0, 0);
        let (mut reference_checked, mut reference_failures) = (0, 0);
        for (k, (j, w)) in boundary_problems(robot, problems, &mut rng)
            .iter()
            .enumerate()
        {
            let t = margin(j, w, robot.limits);
            let (u, status) = closed_form(&f, j, w, robot.limits);
            assert!(in_box(&u, robot.limits));
            if t.abs() <= band {
                in_band += 1;
                continue;
            }
            near += usize::from(t.abs() < 1e-5 * force_scale(robot.limits));
            let expected = if t > band {
                infeasible += 1;
                RedistributionStatus::Infeasible
            } else {
                feasible += 1;
                RedistributionStatus::Solved
            };
            assert_eq!(
                status, expected,
                "{}: t* = {t:e}, J = {j}, w = {w}",
                robot.name
            );
            // The reference agrees where it is decisive, |t*| > 1e-6 F (checked on every
            // fifth problem: clarabel is slow).
            if k % 5 == 0 && t.abs() > 1e-6 * force_scale(robot.limits) {
                let (_, reference) = clarabel(j, w, robot.limits);
                let reference_expected = if t > band {
                    ReferenceStatus::Infeasible
                } else {
                    ReferenceStatus::Solved
                };
                if reference == ReferenceStatus::SolverFailure {
                    // Clarabel's iteration limit at the tightened tolerances (about 1e-4 of
                    // all problems, feasible or not, far from the boundary too).
                    reference_failures += 1;
                } else {
                    assert_eq!(reference, reference_expected, "clarabel at t* = {t:e}");
                    reference_checked += 1;
                }
            }
        }
        println!(
            "{}: {infeasible} infeasible, {feasible} feasible ({near} within 1e-5 F of the \
             boundary), {in_band} inside the ±1e-9 F band; clarabel agreed on \
             {reference_checked} ({reference_failures} clarabel failures)",
            robot.name
        );
        assert!(infeasible > problems / 3 && feasible > problems / 10 && near > problems / 10);
        assert!(
            reference_failures * 100 <= reference_checked,
            "clarabel fails too often"
        );
    }
}

#[test]
fn closed_form_reports_rank_deficient_jacobians_and_degenerate_boxes() {
    let f = function();
    let robot = robot("paper-config1");
    let limits = robot.limits;
    let j = kinematics::jacobian(&robot, &robot.home_coordinates());
    let w = dynamics::static_wrench(&robot, &robot.home_coordinates());
    // A zero column, a dependent column, J = 0: rank < 3, every cable at u_min.
    let mut zero_column = j.clone();
    zero_column.column_mut(2).fill(0.0);
    let mut dependent = j.clone();
    let sum = j.column(0) + j.column(1) * 2.0;
    dependent.set_column(2, &sum);
    for bad in [zero_column, dependent, DMatrix::zeros(4, 3)] {
        let (u, status) = closed_form(&f, &bad, &w, limits);
        assert_eq!(status, RedistributionStatus::Degenerate, "J = {bad}");
        assert!(u.iter().all(|&x| x == limits.u_min));
        let core = core_cold(&bad, &w, limits);
        assert_eq!(core.status, RedistributionStatus::Degenerate);
        assert!(core.u.iter().all(|&x| x == limits.u_min));
    }
    // u_min = u_max: only −Jᵀ(u_min·1) is feasible.
    let point = Limits {
        u_min: 40.0,
        u_max: 40.0,
    };
    let w_point = wrench_of(&j, &[40.0; 4]);
    let (u, status) = closed_form(&f, &j, &w_point, point);
    assert_eq!(status, RedistributionStatus::Solved);
    assert_eq!(u, vec![40.0; 4]);
    let (u, status) = closed_form(&f, &j, &w, point);
    assert_eq!(status, RedistributionStatus::Infeasible);
    assert_eq!(u, vec![40.0; 4]);
    // Enormous wrenches: infeasible, finite, in the box.
    for scale in [1e6, 1e12, 1e100, 1e300] {
        let (u, status) = closed_form(&f, &j, &(&w * scale), limits);
        assert_eq!(status, RedistributionStatus::Infeasible, "{scale:e}");
        assert!(in_box(&u, limits));
    }
}

#[test]
fn closed_form_is_lipschitz_along_a_smooth_trajectory() {
    for robot in redundancy_one_robots() {
        let f = function_for(&robot);
        let path = circle(&robot, 0.01, 20_000, |j, w| {
            closed_form(&f, j, w, robot.limits)
        });
        let (estimate, bound) = lipschitz(&path, robot.limits);
        println!(
            "{}: L ≈ {estimate:.3} (bound (1 + √2 κ)/σ = {bound:.1}) over {} samples",
            robot.name,
            path.len()
        );
        assert!(estimate.is_finite() && estimate <= bound);
    }
}
