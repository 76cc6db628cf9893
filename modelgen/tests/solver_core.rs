//! The fixed-dimension active-set redistribution of `taut_core::redistribution` on every
//! robot (the spatial 8-cable robot has redundancy 2; the paper robots cross-check the
//! closed form in `solver_closed_form.rs`): KKT conditions, agreement with the clarabel
//! reference, the box, infeasibility, iteration counts, warm starts and continuity.

mod solver_support;

use nalgebra::DVector;
use rand::Rng;
use solver_support::*;
use taut_core::redistribution::{
    ActiveSet, Bound, RedistributionStatus, fallback_iteration_limit, iteration_limit,
};
use taut_model::Robot;
use taut_model::redistribution::RedistributionStatus as ReferenceStatus;

fn all_robots() -> Vec<Robot> {
    vec![
        robot("spatial-cube8"),
        robot("paper-config1"),
        robot("paper-config2"),
    ]
}

#[test]
fn core_meets_the_kkt_conditions_on_random_feasible_problems() {
    let problems = count("SOLVER_KKT_PROBLEMS", 100_000);
    for (seed, robot) in all_robots().iter().enumerate() {
        let mut rng = rng(110 + seed as u64);
        let (m, r) = (robot.m(), robot.redundancy());
        let (mut worst, mut at_bound, mut few_free) = (Kkt::default(), 0, 0);
        let (mut cold_max, mut cold_total) = (0, 0u64);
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
            worst.bounds = worst.bounds.max(k.bounds);
            worst.optimality = worst.optimality.max(k.optimality);
            at_bound += m - k.free;
            few_free += usize::from(k.free < robot.n());
            cold_max = cold_max.max(result.iterations);
            cold_total += u64::from(result.iterations);
        }
        println!(
            "{}: {problems} feasible problems, max KKT residuals: equality {:.2e}, bounds {:.2e}, \
             optimality {:.2e}; {at_bound} cables at a bound, {few_free} optima with fewer \
             free cables than coordinates; cold iterations max {cold_max}, mean {:.2}",
            robot.name,
            worst.equality,
            worst.bounds,
            worst.optimality,
            cold_total as f64 / problems as f64
        );
        assert!(
            at_bound > problems / 4,
            "the problems exercise active bounds"
        );
    }
}

#[test]
fn core_agrees_with_clarabel_on_feasible_problems() {
    let problems = count("SOLVER_CLARABEL_PROBLEMS", 5_000);
    for (seed, robot) in all_robots().iter().enumerate() {
        // The paper robots are compared in full by the closed-form test as well.
        let problems = if robot.m() == 8 {
            problems
        } else {
            problems / 5
        };
        let mut rng = rng(120 + seed as u64);
        let (m, r) = (robot.m(), robot.redundancy());
        let (mut worst, mut reference_failures, mut reference_inaccurate) = (0.0_f64, 0, 0);
        for p in 0..problems {
            let j = random_jacobian(robot, &mut rng);
            let draw = if p % 2 == 0 {
                Draw::Interior
            } else {
                Draw::Boundary
            };
            let w = wrench_of(&j, &target(m, r, robot.limits, draw, &mut rng));
            let result = core_cold(&j, &w, robot.limits);
            assert_eq!(result.status, RedistributionStatus::Solved);
            let (reference, reference_status) = clarabel(&j, &w, robot.limits);
            if reference_status == ReferenceStatus::SolverFailure {
                reference_failures += 1;
                continue;
            }
            assert_eq!(reference_status, ReferenceStatus::Solved);
            let d = max_diff(&result.u, &reference) / force_scale(robot.limits);
            if d > 1e-7 {
                // Beyond clarabel's usual accuracy: then clarabel's own KKT residual shows
                // that it is the one that is off.
                let theirs = kkt(&j, &w, &reference, robot.limits).max();
                let ours = kkt(&j, &w, &result.u, robot.limits).max();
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
fn core_never_leaves_the_box_and_never_returns_nan() {
    // 10⁶ problems: on the robots (random wrenches up to 10⁴ N, mostly infeasible, and
    // `Wide` targets), and wild inputs (J entries ±10^±8, wrenches up to 1e300).
    let problems = count("SOLVER_BOX_PROBLEMS", 1_000_000);
    let robots = all_robots();
    let mut rng = rng(130);
    let mut warms: Vec<Warm> = robots.iter().map(Warm::for_robot).collect();
    let mut statuses = [0usize; 3];
    let mut worst_iterations = [0u32; 2];
    let mut j = random_jacobian(&robots[0], &mut rng);
    for p in 0..problems {
        let which = p % 3;
        let robot = &robots[which];
        let (m, n) = (robot.m(), robot.n());
        if p % 10 < 3 {
            j = random_jacobian(robot, &mut rng);
        }
        if j.shape() != (m, n) {
            j = random_jacobian(robot, &mut rng);
        }
        let wild = p % 5 == 4;
        let (j, w, limits) = match p % 5 {
            4 => wild_problem(m, n, &mut rng),
            3 => {
                let u = target(m, m - n, robot.limits, Draw::Wide, &mut rng);
                (j.clone(), wrench_of(&j, &u), robot.limits)
            }
            _ => {
                let scale = 10f64.powf(rng.random_range(-1.0..2.0));
                let w = DVector::from_fn(n, |_, _| scale * rng.random_range(-100.0..100.0));
                (j.clone(), w, robot.limits)
            }
        };
        let result = if p % 2 == 0 {
            warms[which].solve(&j, &w, limits)
        } else {
            core_cold(&j, &w, limits)
        };
        assert!(
            in_box(&result.u, limits),
            "{:?} outside {limits:?} for J = {j}, w = {w}",
            result.u
        );
        statuses[result.status as usize] += 1;
        if !wild {
            // The robots' own Jacobians are regular and settle well within the limit.
            assert_ne!(
                result.status,
                RedistributionStatus::Degenerate,
                "J = {j}, w = {w}"
            );
            // The weighted fallback adds its two stages (limits 4 m each): compare the
            // least-norm solve alone with its limit.
            if result.status == RedistributionStatus::Solved {
                let slot = usize::from(m == 8);
                worst_iterations[slot] = worst_iterations[slot].max(result.iterations);
            } else {
                let cap = 2 * iteration_limit(m, n) + fallback_iteration_limit(m, n);
                assert!(result.iterations < cap, "{} ≥ {cap}", result.iterations);
            }
        }
    }
    println!(
        "{problems} problems: solved, infeasible, degenerate = {statuses:?}; max iterations \
         on the robots' Jacobians {} (4 cables), {} (8 cables)",
        worst_iterations[0], worst_iterations[1]
    );
    assert!(statuses.iter().all(|&s| s > 0));
    assert!(
        worst_iterations[0] < iteration_limit(4, 3) && worst_iterations[1] < iteration_limit(8, 6)
    );
}

#[test]
fn core_flags_every_infeasible_wrench_outside_the_tolerance_band() {
    let problems = count("SOLVER_INFEASIBLE_PROBLEMS", 2_000);
    let robot = robot("spatial-cube8");
    let mut rng = rng(140);
    let scale = force_scale(robot.limits);
    let band = 1e-9 * scale;
    let (mut infeasible, mut feasible, mut in_band, mut near) = (0, 0, 0, 0);
    let (mut worst_iterations, mut reference_checked, mut reference_failures) = (0, 0, 0);
    for (k, (j, w)) in boundary_problems(&robot, problems, &mut rng)
        .iter()
        .enumerate()
    {
        let t = margin(j, w, robot.limits);
        let result = core_cold(j, w, robot.limits);
        assert!(in_box(&result.u, robot.limits));
        worst_iterations = worst_iterations.max(result.iterations);
        if t.abs() <= band {
            in_band += 1;
            continue;
        }
        near += usize::from(t.abs() < 1e-5 * scale);
        let expected = if t > band {
            infeasible += 1;
            RedistributionStatus::Infeasible
        } else {
            feasible += 1;
            RedistributionStatus::Solved
        };
        assert_eq!(result.status, expected, "t* = {t:e}, J = {j}, w = {w}");
        if k % 5 == 0 && t.abs() > 1e-6 * scale {
            let (_, reference) = clarabel(j, w, robot.limits);
            let reference_expected = if t > band {
                ReferenceStatus::Infeasible
            } else {
                ReferenceStatus::Solved
            };
            if reference == ReferenceStatus::SolverFailure {
                // Clarabel's iteration limit at the tightened tolerances (about 1e-4 of all
                // problems, feasible or not, far from the boundary too).
                reference_failures += 1;
            } else {
                assert_eq!(reference, reference_expected, "clarabel at t* = {t:e}");
                reference_checked += 1;
            }
        }
    }
    println!(
        "{}: {infeasible} infeasible, {feasible} feasible ({near} within 1e-5 F of the \
         boundary), {in_band} inside the ±1e-9 F band; clarabel agreed on {reference_checked} \
         ({reference_failures} clarabel failures); max iterations {worst_iterations}",
        robot.name
    );
    assert!(
        reference_failures * 100 <= reference_checked,
        "clarabel fails too often"
    );
    assert!(infeasible > problems / 3 && feasible > problems / 10 && near > problems / 10);
}

#[test]
fn fallback_misses_the_wrench_by_at_most_the_margin_bound() {
    // Some box point (the clamped wrench-exact forces with the smallest largest violation
    // t*) misses the wrench by at most t* ‖J‖₁ in every coordinate; the weighted fallback
    // minimises ‖W (Jᵀu + w)‖₂ over the box, so its weighted error is at most
    // ‖W‖∞ √n t* ‖J‖₁.
    let robot = robot("spatial-cube8");
    let weights = test_weights(robot.dof);
    let w_max = weights.iter().copied().fold(0.0, f64::max);
    let mut rng = rng(150);
    let (mut checked, mut worst): (usize, f64) = (0, 0.0);
    while checked < 300 {
        let j = random_jacobian(&robot, &mut rng);
        let w = wrench_of(&j, &target(8, 2, robot.limits, Draw::Wide, &mut rng));
        let t = margin(&j, &w, robot.limits);
        if t <= 1e-6 * force_scale(robot.limits) {
            continue;
        }
        let result = core_cold(&j, &w, robot.limits);
        assert_eq!(result.status, RedistributionStatus::Infeasible);
        let u = DVector::from_column_slice(&result.u);
        let j_norm = (0..6)
            .map(|k| j.column(k).iter().map(|x| x.abs()).sum::<f64>())
            .fold(0.0, f64::max);
        let e = j.transpose() * &u + &w;
        let weighted = (0..6)
            .map(|k| (weights[k] * e[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        let bound = w_max * 6f64.sqrt() * t * j_norm;
        assert!(
            weighted <= bound * (1.0 + 1e-9) + 1e-9,
            "weighted wrench error {weighted} > {bound}"
        );
        worst = worst.max(weighted / bound);
        checked += 1;
    }
    println!("fallback weighted wrench error / (‖W‖∞ √n t* ‖J‖₁) ≤ {worst:.3}");
}

#[test]
fn warm_starts_change_the_iterations_not_the_forces() {
    let robot = robot("spatial-cube8");
    let mut rng = rng(160);
    let (mut cold_total, mut warm_total, mut worst) = (0u64, 0u64, 0.0_f64);
    let mut warm = ActiveSet::<8>::new();
    let problems = 20_000;
    for p in 0..problems {
        let j = random_jacobian(&robot, &mut rng);
        let draw = if p % 3 == 0 {
            Draw::Wide
        } else {
            Draw::Boundary
        };
        let w = wrench_of(&j, &target(8, 2, robot.limits, draw, &mut rng));
        // Also from arbitrary, even contradictory, active sets.
        if p % 7 == 0 {
            for i in 0..8 {
                let b = [Bound::Free, Bound::Lower, Bound::Upper][rng.random_range(0..3)];
                warm.set(i, b);
            }
        }
        let hot = core_fixed::<8, 6>(&j, &w, robot.limits, &mut warm);
        let cold = core_cold(&j, &w, robot.limits);
        assert_eq!(hot.status, cold.status);
        worst = worst.max(max_diff(&hot.u, &cold.u) / force_scale(robot.limits));
        cold_total += u64::from(cold.iterations);
        warm_total += u64::from(hot.iterations);
    }
    println!(
        "warm vs cold: max |Δu|/F = {worst:.2e}; mean iterations {:.2} warm (from the previous, \
         unrelated problem), {:.2} cold",
        warm_total as f64 / problems as f64,
        cold_total as f64 / problems as f64
    );
    assert!(worst <= 1e-9);
}

#[test]
fn core_is_lipschitz_along_a_smooth_trajectory_with_warm_starts() {
    for robot in all_robots() {
        let mut warm = Warm::for_robot(&robot);
        let mut iterations = Vec::new();
        let path = circle(&robot, 0.01, 20_000, |j, w| {
            let r = warm.solve(j, w, robot.limits);
            iterations.push(r.iterations);
            (r.u, r.status)
        });
        let (estimate, bound) = lipschitz(&path, robot.limits);
        let busy = iterations.iter().skip(1).filter(|&&i| i > 0).count();
        println!(
            "{}: L ≈ {estimate:.3} (bound (1 + √2 κ)/σ = {bound:.1}); warm-started iterations: \
             max {}, nonzero in {busy} of {} steps",
            robot.name,
            iterations.iter().skip(1).max().unwrap_or(&0),
            path.len() - 1
        );
        assert!(estimate.is_finite() && estimate <= bound);
        assert!(
            iterations
                .iter()
                .all(|&i| i < iteration_limit(robot.m(), robot.n()))
        );
    }
}

#[test]
fn fallback_is_continuous_across_the_feasibility_boundary() {
    // Along a straight wrench path from a feasible to an infeasible wrench the forces
    // move continuously, solved or fallback: no jump at the boundary.
    let robot = robot("spatial-cube8");
    let mut rng = rng(170);
    let mut worst: f64 = 0.0;
    let mut crossings = 0;
    while crossings < 50 {
        let j = random_jacobian(&robot, &mut rng);
        let inside = wrench_of(&j, &target(8, 2, robot.limits, Draw::Interior, &mut rng));
        let outside = wrench_of(&j, &target(8, 2, robot.limits, Draw::Wide, &mut rng));
        if margin(&j, &outside, robot.limits) <= 1e-3 {
            continue;
        }
        crossings += 1;
        let steps = 4000;
        let mut warm = ActiveSet::<8>::new();
        let mut previous: Option<Vec<f64>> = None;
        let mut seen = [false; 2];
        for k in 0..=steps {
            let s = k as f64 / steps as f64;
            let w = &inside * (1.0 - s) + &outside * s;
            let r = core_fixed::<8, 6>(&j, &w, robot.limits, &mut warm);
            seen[usize::from(r.status == RedistributionStatus::Infeasible)] = true;
            if let Some(p) = &previous {
                let dw = (&outside - &inside).norm() / steps as f64;
                let du = DVector::from_column_slice(&r.u) - DVector::from_column_slice(p);
                worst = worst.max(du.norm() / dw);
            }
            previous = Some(r.u);
        }
        assert!(seen[0] && seen[1], "the path crosses the boundary");
    }
    println!("max ‖Δu‖₂ / ‖Δw‖₂ across the boundary: {worst:.2}");
    assert!(worst.is_finite() && worst < 1e4);
}
