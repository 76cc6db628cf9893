//! The weighted redistribution fallback (docs/redistribution.md, "The fallback"): for a
//! wrench outside the wrench-feasible set both solvers return the box point minimising
//! `‖W (Jᵀu + w)‖²` (W from the robot: 1 for forces, the characteristic length L for
//! moments), least norm among the minimisers.
//!
//! Against a polished clarabel solution of the same problem, on every robot of `robots/`;
//! box and NaN on 10⁶ problems per robot; continuity at the boundary of the
//! wrench-feasible set; the KKT conditions; the generated r = 1 function against the core
//! solver; and the reason for the weighting (lift before pitch, configuration 1).

mod solver_support;

use nalgebra::{DMatrix, DVector};
use rand::Rng;
use rand::rngs::SmallRng;
use solver_support::*;
use std::time::Instant;
use taut_core::redistribution::{self as core_solver, ActiveSet, RedistributionStatus};
use taut_model::redistribution::{QpSettings, weighted_least_squares};
use taut_model::{Limits, Robot, dynamics, kinematics};

/// Every robot of `robots/` (a new description is covered without an edit here).
fn all_robots() -> Vec<Robot> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    taut_modelgen::emit::descriptions(&root)
        .expect("robots/ lists")
        .iter()
        .map(|path| taut_model::load(path).expect("loads"))
        .collect()
}

/// The core solver with `weights` for the dimensions of the robots in `robots/`.
fn core_weighted(
    j: &DMatrix<f64>,
    w: &DVector<f64>,
    limits: Limits,
    weights: &[f64],
) -> CoreResult {
    fn fixed<const M: usize, const N: usize>(
        j: &DMatrix<f64>,
        w: &DVector<f64>,
        limits: Limits,
        weights: &[f64],
    ) -> CoreResult {
        let ja: [[f64; N]; M] = std::array::from_fn(|i| std::array::from_fn(|k| j[(i, k)]));
        let wa: [f64; N] = std::array::from_fn(|k| w[k]);
        let wt: [f64; N] = std::array::from_fn(|k| weights[k]);
        let r = core_solver::redistribute(
            &ja,
            &wa,
            limits.u_min,
            limits.u_max,
            &wt,
            &mut ActiveSet::<M>::new(),
        );
        CoreResult {
            u: r.u.to_vec(),
            status: r.status,
            iterations: r.iterations,
        }
    }
    match j.shape() {
        (4, 3) => fixed::<4, 3>(j, w, limits, weights),
        (6, 3) => fixed::<6, 3>(j, w, limits, weights),
        (7, 6) => fixed::<7, 6>(j, w, limits, weights),
        (8, 3) => fixed::<8, 3>(j, w, limits, weights),
        (8, 6) => fixed::<8, 6>(j, w, limits, weights),
        (12, 6) => fixed::<12, 6>(j, w, limits, weights),
        (m, n) => panic!("no core instance for {m} × {n}"),
    }
}

/// `‖W (Jᵀu + w)‖²`.
fn objective(j: &DMatrix<f64>, w: &DVector<f64>, u: &[f64], weights: &[f64]) -> f64 {
    let e = j.transpose() * DVector::from_column_slice(u) + w;
    (0..w.len()).map(|k| (weights[k] * e[k]).powi(2)).sum()
}

/// An infeasible-looking wrench: `−Jᵀu*` with u* well outside the box, or the static load
/// scaled by 2–6.
fn infeasible_wrench(
    robot: &Robot,
    q: &[f64],
    j: &DMatrix<f64>,
    rng: &mut SmallRng,
) -> DVector<f64> {
    let l = robot.limits;
    if rng.random_bool(0.5) {
        let u: Vec<f64> = (0..robot.m())
            .map(|_| rng.random_range(l.u_min - 150.0..l.u_max + 150.0))
            .collect();
        wrench_of(j, &u)
    } else {
        dynamics::static_wrench(robot, q) * rng.random_range(2.0..6.0)
    }
}

/// The KKT residual of a box least-squares minimiser: with `g = J W² e`, a free cable needs
/// `g_i = 0`, one at `u_min` `g_i ≥ 0`, one at `u_max` `g_i ≤ 0`; the violation relative to
/// `‖W j_i‖ ‖W e‖`.
fn kkt_residual(
    j: &DMatrix<f64>,
    w: &DVector<f64>,
    u: &[f64],
    weights: &[f64],
    limits: Limits,
) -> f64 {
    let n = w.len();
    let e = j.transpose() * DVector::from_column_slice(u) + w;
    let we = (0..n)
        .map(|k| (weights[k] * e[k]).powi(2))
        .sum::<f64>()
        .sqrt();
    let mut worst: f64 = 0.0;
    for (i, &ui) in u.iter().enumerate() {
        let g: f64 = (0..n)
            .map(|k| j[(i, k)] * weights[k] * weights[k] * e[k])
            .sum();
        let norm = (0..n)
            .map(|k| (weights[k] * j[(i, k)]).powi(2))
            .sum::<f64>()
            .sqrt();
        let scale = (norm * we).max(f64::MIN_POSITIVE);
        // At a bound up to rounding: the least-norm stage F2 solves a degenerate polytope
        // and returns bounds to ~3e-8 F (docs/redistribution.md).
        let near = 1e-7 * limits.u_min.abs().max(limits.u_max.abs());
        let violation = if ui <= limits.u_min + near {
            (-g).max(0.0)
        } else if ui >= limits.u_max - near {
            g.max(0.0)
        } else {
            g.abs()
        };
        worst = worst.max(violation / scale);
    }
    worst
}

#[test]
fn fallback_agrees_with_clarabel_on_every_robot() {
    let problems = count("FALLBACK_CLARABEL_PROBLEMS", 300);
    let settings = QpSettings::default();
    for robot in all_robots() {
        let weights = robot.redistribution_weights();
        let scale = force_scale(robot.limits);
        let mut rng = rng(710);
        let (mut checked, mut worst_u, mut worst_objective, mut worst_kkt) =
            (0, 0.0_f64, 0.0_f64, 0.0_f64);
        let mut reference_failures = 0;
        let mut attempts = 0;
        while checked < problems && attempts < 20 * problems {
            attempts += 1;
            let q = random_pose(&robot, &mut rng);
            let j = kinematics::jacobian(&robot, &q);
            let w = infeasible_wrench(&robot, &q, &j, &mut rng);
            let ours = core_weighted(&j, &w, robot.limits, &weights);
            if ours.status != RedistributionStatus::Infeasible {
                continue;
            }
            assert!(in_box(&ours.u, robot.limits));
            let Some(reference) = weighted_least_squares(&j, &w, robot.limits, &weights, &settings)
            else {
                reference_failures += 1;
                continue;
            };
            let reference: Vec<f64> = reference.iter().copied().collect();
            let (o, r) = (
                objective(&j, &w, &ours.u, &weights),
                objective(&j, &w, &reference, &weights),
            );
            // Never worse than the reference, and the same point.
            let relative_objective = (o - r) / r.max(f64::MIN_POSITIVE);
            assert!(
                relative_objective <= 1e-9,
                "{}: objective {o} vs clarabel {r}",
                robot.name
            );
            worst_objective = worst_objective.max(relative_objective.abs());
            let d = max_diff(&ours.u, &reference) / scale;
            if d > 1e-9 {
                // Only where clarabel's own answer is measurably worse: a higher objective
                // or a violated KKT condition.
                let reference_kkt = kkt_residual(&j, &w, &reference, &weights, robot.limits);
                assert!(
                    relative_objective < -1e-9 || reference_kkt > 1e-9,
                    "{}: |Δu| = {d:e} F with clarabel's objective {r} ≤ ours {o}, its KKT {reference_kkt:e}",
                    robot.name
                );
                reference_failures += 1;
                continue;
            }
            worst_u = worst_u.max(d);
            worst_kkt = worst_kkt.max(kkt_residual(&j, &w, &ours.u, &weights, robot.limits));
            checked += 1;
        }
        println!(
            "{}: {checked} infeasible problems: max |u − u_clarabel|∞ / F = {worst_u:.2e}, \
             max relative objective difference {worst_objective:.2e}, KKT {worst_kkt:.2e} \
             ({reference_failures} clarabel failures or inaccurate answers, where ours is better)",
            robot.name
        );
        assert!(
            checked >= problems / 2,
            "{}: only {checked} infeasible problems",
            robot.name
        );
        assert!(worst_u <= 1e-9, "{}: {worst_u:e}", robot.name);
        assert!(worst_kkt <= 1e-9, "{}: KKT {worst_kkt:e}", robot.name);
        assert!(
            reference_failures <= problems / 20,
            "{}: {reference_failures} clarabel failures",
            robot.name
        );
    }
}

/// Pools of random Jacobians and random (mostly infeasible, sometimes wild) wrenches.
fn box_run(
    robot: &Robot,
    problems: usize,
    mut solve: impl FnMut(&DMatrix<f64>, &DVector<f64>) -> Vec<f64>,
) -> (usize, usize) {
    let mut rng = rng(910);
    let l = robot.limits;
    let poses: Vec<(Vec<f64>, DMatrix<f64>)> = (0..64)
        .map(|_| {
            let q = random_pose(robot, &mut rng);
            let j = kinematics::jacobian(robot, &q);
            (q, j)
        })
        .collect();
    let (mut violations, mut infeasible) = (0, 0);
    for p in 0..problems {
        let (q, j) = &poses[p % poses.len()];
        let w = match p % 5 {
            0 => dynamics::static_wrench(robot, q) * rng.random_range(-10.0..10.0),
            1 => DVector::from_fn(robot.n(), |_, _| {
                let e: f64 = rng.random_range(-3.0..12.0);
                rng.random_range(-1.0..1.0) * 10f64.powf(e)
            }),
            _ => {
                let u: Vec<f64> = (0..robot.m())
                    .map(|_| rng.random_range(l.u_min - 200.0..l.u_max + 200.0))
                    .collect();
                wrench_of(j, &u)
            }
        };
        let u = solve(j, &w);
        if !in_box(&u, l) {
            violations += 1;
        }
        if !taut_model::redistribution::wrench_residual(j, &w, &DVector::from_column_slice(&u))
            .is_finite()
        {
            violations += 1;
        }
        infeasible += usize::from(p % 5 != 0);
    }
    (violations, infeasible)
}

#[test]
fn fallback_stays_in_the_box_on_a_million_problems_per_robot() {
    // 10⁶ per robot, as the issue asks (TAUT_FALLBACK_BOX_PROBLEMS overrides): ≈ 150 s of
    // CPU in the test profile for the eight robots, spread over the cores (one thread per
    // robot). docs/redistribution.md, "Measured".
    let problems = count("FALLBACK_BOX_PROBLEMS", 1_000_000);
    let robots = all_robots();
    assert!(robots.len() >= 8, "every robot of robots/");
    let reports: Vec<(String, usize, [usize; 3], f64)> = std::thread::scope(|scope| {
        let runs: Vec<_> = robots
            .iter()
            .map(|robot| {
                scope.spawn(move || {
                    let weights = robot.redistribution_weights();
                    let start = Instant::now();
                    let mut statuses = [0usize; 3];
                    let (violations, _) = box_run(robot, problems, |j, w| {
                        let r = core_weighted(j, w, robot.limits, &weights);
                        statuses[usize::from(r.status.code())] += 1;
                        r.u
                    });
                    let seconds = start.elapsed().as_secs_f64();
                    (robot.name.clone(), violations, statuses, seconds)
                })
            })
            .collect();
        runs.into_iter()
            .map(|run| run.join().expect("no panic"))
            .collect()
    });
    for (name, violations, statuses, seconds) in &reports {
        println!(
            "{name} core: {problems} problems in {seconds:.1} s, {violations} box violations, \
             status solved/infeasible/degenerate {statuses:?}"
        );
        assert_eq!(*violations, 0, "{name}");
        assert!(
            statuses[1] > problems / 4,
            "{name}: too few infeasible problems"
        );
    }
    // The generated closed forms (r = 1), compiled.
    std::thread::scope(|scope| {
        for name in ["paper-config1", "paper-config2", "spatial-7"] {
            scope.spawn(move || {
                let robot = robot(name);
                let start = Instant::now();
                let (violations, _) = box_run(&robot, problems, |j, w| generated(&robot, j, w).0);
                println!(
                    "{name} generated: {problems} problems in {:.1} s, {violations} box \
                     violations",
                    start.elapsed().as_secs_f64()
                );
                assert_eq!(violations, 0, "{name}");
            });
        }
    });
}

/// The compiled generated `redistribute` of an r = 1 robot.
fn generated(
    robot: &Robot,
    j: &DMatrix<f64>,
    w: &DVector<f64>,
) -> (Vec<f64>, RedistributionStatus) {
    use taut_generated::{paper_config1, paper_config2, spatial_7};
    /// A generated `redistribute`.
    type Redistribute<const M: usize, const N: usize> =
        fn(&[[f64; N]; M], &[f64; N], f64, f64) -> ([f64; M], f64);
    fn call<const M: usize, const N: usize>(
        f: Redistribute<M, N>,
        j: &DMatrix<f64>,
        w: &DVector<f64>,
        limits: Limits,
    ) -> (Vec<f64>, RedistributionStatus) {
        let ja: [[f64; N]; M] = std::array::from_fn(|i| std::array::from_fn(|k| j[(i, k)]));
        let wa: [f64; N] = std::array::from_fn(|k| w[k]);
        let (u, status) = f(&ja, &wa, limits.u_min, limits.u_max);
        (
            u.to_vec(),
            RedistributionStatus::from_code(status).expect("status code"),
        )
    }
    match robot.name.as_str() {
        "paper-config1" => call(paper_config1::redistribute, j, w, robot.limits),
        "paper-config2" => call(paper_config2::redistribute, j, w, robot.limits),
        "spatial-7" => call(spatial_7::redistribute, j, w, robot.limits),
        other => panic!("{other} has no generated redistribute"),
    }
}

#[test]
fn generated_fallback_equals_the_core_fallback_on_the_four_cable_robots() {
    let problems = count("FALLBACK_CROSS_PROBLEMS", 100_000);
    for name in ["paper-config1", "paper-config2"] {
        let robot = robot(name);
        let weights = robot.redistribution_weights();
        let scale = force_scale(robot.limits);
        let mut rng = rng(1010);
        let (mut worst, mut infeasible, mut above) = (0.0_f64, 0, 0);
        for _ in 0..problems {
            let q = random_pose(&robot, &mut rng);
            let j = kinematics::jacobian(&robot, &q);
            let w = infeasible_wrench(&robot, &q, &j, &mut rng);
            let core = core_weighted(&j, &w, robot.limits, &weights);
            let (u, status) = generated(&robot, &j, &w);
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
            infeasible += usize::from(status == RedistributionStatus::Infeasible);
            let d = max_diff(&u, &core.u) / scale;
            above += usize::from(d > 1e-9);
            worst = worst.max(d);
        }
        println!(
            "{name}: {problems} problems ({infeasible} infeasible): max |u_generated − u_core|∞ \
             / F = {worst:.2e}, {above} above 1e-9"
        );
        assert!(infeasible > problems / 2);
        // Both end in the least-norm stage at a boundary wrench (a degenerate polytope),
        // solved differently (λ interval vs G–I + dual simplex): rounding there reaches
        // ~4e-8 F in a few problems per 10⁵ (docs/redistribution.md).
        assert!(
            above <= problems / 10_000 && worst <= 1e-7,
            "{name}: {worst:e}, {above} above 1e-9"
        );
    }
}

#[test]
fn fallback_is_continuous_at_the_boundary_of_the_wrench_feasible_set() {
    // Along the segment from a feasible wrench w₀ (interior u*) to an infeasible w₁, find
    // the boundary τ_b by bisection on the status, then step δ past it: the fallback must
    // approach the solved forces at the boundary, |u(τ_b + δ) − u(τ_b)| = O(δ).
    for robot in all_robots() {
        let weights = robot.redistribution_weights();
        let scale = force_scale(robot.limits);
        let mut rng = rng(1110);
        let (mut worst_ratio, mut worst_near, mut cases) = (0.0_f64, 0.0_f64, 0);
        while cases < 40 {
            let q = random_pose(&robot, &mut rng);
            let j = kinematics::jacobian(&robot, &q);
            let w0 = wrench_of(
                &j,
                &target(
                    robot.m(),
                    robot.redundancy(),
                    robot.limits,
                    Draw::Interior,
                    &mut rng,
                ),
            );
            let w1 = infeasible_wrench(&robot, &q, &j, &mut rng);
            let at = |tau: f64| &w0 + (&w1 - &w0) * tau;
            let solve = |tau: f64| core_weighted(&j, &at(tau), robot.limits, &weights);
            if solve(0.0).status != RedistributionStatus::Solved
                || solve(1.0).status != RedistributionStatus::Infeasible
            {
                continue;
            }
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if solve(mid).status == RedistributionStatus::Solved {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let boundary = solve(lo).u;
            let length = (&w1 - &w0).norm();
            for delta in [1e-2, 1e-4, 1e-6, 1e-8] {
                let r = solve(hi + delta);
                assert_eq!(r.status, RedistributionStatus::Infeasible);
                let d = max_diff(&r.u, &boundary);
                worst_ratio = worst_ratio.max(d / (delta * length));
                if delta == 1e-8 {
                    worst_near = worst_near.max(d / scale);
                }
            }
            cases += 1;
        }
        println!(
            "{}: {cases} boundary crossings: max |u(τ_b + δ) − u(τ_b)|∞ / (δ ‖w₁ − w₀‖) = \
             {worst_ratio:.2e}, at δ = 1e-8: {worst_near:.2e} F",
            robot.name
        );
        // δ = 1e-8 of a segment of some 10²–10³ N: the forces move by ~1e-6 F (linear in δ,
        // no jump).
        assert!(
            worst_near <= 1e-4,
            "{}: jump {worst_near:e} F at the boundary",
            robot.name
        );
        assert!(
            worst_ratio.is_finite() && worst_ratio <= 1e4,
            "{}: {worst_ratio:e}",
            robot.name
        );
    }
}

#[test]
fn fallback_meets_the_kkt_conditions_and_is_least_norm() {
    // Stationarity and sign conditions of the box least squares, and the tie-break: the
    // fallback is the least-norm solution of −Jᵀu = s* with its own achieved wrench s*.
    for robot in all_robots() {
        let weights = robot.redistribution_weights();
        let scale = force_scale(robot.limits);
        let mut rng = rng(1210);
        let (mut worst_kkt, mut worst_norm, mut checked) = (0.0_f64, 0.0_f64, 0);
        let (mut max_iterations, mut total_iterations) = (0u32, 0u64);
        while checked < 2000 {
            let q = random_pose(&robot, &mut rng);
            let j = kinematics::jacobian(&robot, &q);
            let w = infeasible_wrench(&robot, &q, &j, &mut rng);
            let r = core_weighted(&j, &w, robot.limits, &weights);
            if r.status != RedistributionStatus::Infeasible {
                continue;
            }
            let kkt = kkt_residual(&j, &w, &r.u, &weights, robot.limits);
            worst_kkt = worst_kkt.max(kkt);
            max_iterations = max_iterations.max(r.iterations);
            total_iterations += u64::from(r.iterations);
            let achieved = wrench_of(&j, &r.u);
            let again = core_weighted(&j, &achieved, robot.limits, &weights);
            worst_norm = worst_norm.max(max_diff(&again.u, &r.u) / scale);
            checked += 1;
        }
        println!(
            "{}: {checked} fallbacks: KKT residual {worst_kkt:.2e}, |u − least-norm(s*)|∞ / F = \
             {worst_norm:.2e}; iterations (first solve + stage 1 + stage 2) mean {:.1}, max \
             {max_iterations}",
            robot.name,
            total_iterations as f64 / checked as f64
        );
        // The three phases each have a limit of 4 m.
        assert!(max_iterations < 12 * robot.m() as u32);
        assert!(worst_kkt <= 1e-9, "{}: {worst_kkt:e}", robot.name);
        // The least-norm stage at a boundary wrench solves a degenerate polytope (generically
        // a single point): rounding moves it by up to ~3e-8 F (planar-6).
        assert!(worst_norm <= 1e-7, "{}: {worst_norm:e}", robot.name);
    }
}

#[test]
fn moments_weighted_by_the_length_keep_the_lift_in_configuration_1() {
    // Configuration 1 near the upper corners, the static load plus an upward acceleration
    // and a pitch demand beyond what the box allows: the fallback's vertical force error
    // (lift given up) with W_β = L against W_β = 1/L and W = I.
    let robot = robot("paper-config1");
    let length = robot.characteristic_length();
    let mut rng = rng(1310);
    let choices = [("L", length), ("1", 1.0), ("1/L", 1.0 / length)];
    let mut lift = [0.0_f64; 3];
    let mut pitch = [0.0_f64; 3];
    let mut cases = 0;
    while cases < 500 {
        let q = vec![
            rng.random_range(-0.3..0.3),
            rng.random_range(0.75..0.95),
            rng.random_range(-0.2..0.2),
        ];
        let j = kinematics::jacobian(&robot, &q);
        let mut w = dynamics::static_wrench(&robot, &q);
        w[1] *= rng.random_range(1.0..2.0);
        w[2] += rng.random_range(-8.0..8.0);
        let results: Vec<CoreResult> = choices
            .iter()
            .map(|&(_, wb)| core_weighted(&j, &w, robot.limits, &[1.0, 1.0, wb]))
            .collect();
        if results
            .iter()
            .any(|r| r.status != RedistributionStatus::Infeasible)
        {
            continue;
        }
        for (c, r) in results.iter().enumerate() {
            let e = j.transpose() * DVector::from_column_slice(&r.u) + &w;
            lift[c] += e[1].abs();
            pitch[c] += e[2].abs();
        }
        cases += 1;
    }
    for (c, (name, _)) in choices.iter().enumerate() {
        println!(
            "W_β = {name}: mean |lift error| {:.3} N, mean |pitch error| {:.3} N·m over {cases} infeasible problems",
            lift[c] / cases as f64,
            pitch[c] / cases as f64
        );
    }
    assert!(lift[0] < lift[1] && lift[1] < lift[2]);
}
