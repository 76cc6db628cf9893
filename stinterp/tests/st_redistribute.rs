//! The active-set `FB_Redistribute` of every robot of redundancy r ≥ 2 (the emitted ST,
//! executed) equals taut-core's solver (`taut_core::redistribution::redistribute`, the
//! function the compiled Rust controller calls) bit for bit on ≥ 10⁴ problems per robot:
//! forces (`f64::to_bits`), status, iteration count and the warm-start active set after
//! every call. The robots are found in `robots/` (a new description is covered without
//! editing this file), their Jacobians come from the compiled registry
//! (`taut_generated::by_name`), the weights W of the fallback from the description.
//!
//! The problems come in runs that share one warm start, as in a controller: a pose that
//! drifts, with feasible wrenches (`−Jᵀu` for forces in the box, the gravity load),
//! wrenches just past and far past the wrench-feasible set, forces at the limits, a
//! point box (u_min = u_max), u_min = 0, exact zeros (home, a zero wrench, −0.0), a
//! rank-deficient J, NaN and ±∞ inputs; between runs the warm start is kept (an
//! unrelated problem) or cleared (`Reset`). Every status must occur, and the operation
//! count of every call must stay within the bound the block's header states.

use std::path::PathBuf;

use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use taut_core::control::{CableController, ControllerVisitor};
use taut_core::redistribution::{ActiveSet, Bound, RedistributionStatus, redistribute};

/// Problems per robot.
const PROBLEMS: usize = 10_000;

/// Problems per run (one warm start).
const RUN: usize = 40;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The robots of `robots/` with redundancy ≥ 2: (name, weights W of the fallback).
fn robots() -> Vec<(String, Vec<f64>)> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(root().join("robots"))
        .expect("robots/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    let mut out = Vec::new();
    for file in files {
        let robot = taut_model::load(&file).unwrap_or_else(|e| panic!("{e}"));
        let model = taut_generated::by_name(&robot.name)
            .unwrap_or_else(|| panic!("{}: not in the compiled registry", robot.name));
        if model.m() >= model.n() + 2 {
            out.push((robot.name.clone(), robot.redistribution_weights()));
        }
    }
    out
}

/// What one robot's comparison found.
#[derive(Debug, Default)]
struct Report {
    problems: usize,
    statuses: [usize; 3],
    max_iterations: u32,
    max_operations: u64,
    operations: u64,
    mismatches: Vec<String>,
}

struct Compare {
    name: String,
    weights: Vec<f64>,
}

impl ControllerVisitor for Compare {
    type Output = Report;

    fn visit<const N: usize, const M: usize, C: CableController<N, M>>(
        self,
        controller: C,
    ) -> Report {
        compare::<N, M>(&self.name, &self.weights, controller.pose())
    }
}

fn status_code(s: RedistributionStatus) -> f64 {
    f64::from(s.code())
}

fn bound_code(b: Bound) -> f64 {
    match b {
        Bound::Free => 0.0,
        Bound::Lower => -1.0,
        Bound::Upper => 1.0,
    }
}

fn compare<const N: usize, const M: usize>(name: &str, weights: &[f64], home: [f64; N]) -> Report {
    let module = name.replace('-', "_");
    let dir = root().join("generated/st").join(&module);
    let program = stinterp::load_dir(&dir).unwrap_or_else(|e| panic!("{name}: {e}"));
    let model = taut_generated::by_name(name).expect("registry");
    let weights: [f64; N] = weights.try_into().expect("n weights");
    let (bound, _) = taut_modelgen::emit::st::active_set_operations(M, N);
    let mut fb = program.instance("FB_Redistribute").unwrap();
    let mut warm = ActiveSet::<M>::new();
    let mut rng = SmallRng::seed_from_u64(0xac7_1e5e7 ^ (M * 31 + N) as u64);
    let mut report = Report::default();
    let jacobian = |q: &[f64; N]| -> [[f64; N]; M] {
        let mut flat = vec![0.0; M * N];
        model.jacobian(q, &mut flat).expect("dimensions");
        std::array::from_fn(|i| std::array::from_fn(|k| flat[i * N + k]))
    };
    let gravity = |q: &[f64; N]| -> [f64; N] {
        let mut g = [0.0; N];
        model.gravity(q, &mut g).expect("dimensions");
        g
    };
    let translations = if N == 3 { 2 } else { 3 };
    let mut pose;
    let mut run = 0;
    while report.problems < PROBLEMS {
        // A new run: a new pose (home for the first), the warm start kept or cleared.
        let spread = [0.0, 0.01, 0.05, 0.15][run % 4];
        pose = std::array::from_fn(|k| {
            let s = if k < translations {
                spread
            } else {
                3.0 * spread
            };
            home[k] + rng.random_range(-1.0..=1.0) * s
        });
        if run % 3 == 2 {
            warm.clear();
            fb.call_method(&program, "Reset", &[])
                .unwrap_or_else(|e| panic!("{name}: {e}"));
        }
        let (u_min, u_max) = match run % 7 {
            0 => (0.0, 100.0),
            1 => (50.0, 50.0),
            2 => (-5.0, 200.0),
            _ => (rng.random_range(1.0..20.0), rng.random_range(80.0..200.0)),
        };
        for step in 0..RUN {
            // The pose drifts along the run.
            for (k, x) in pose.iter_mut().enumerate() {
                let s = if k < translations { 1e-3 } else { 3e-3 };
                *x += rng.random_range(-s..=s);
            }
            let mut j = jacobian(&pose);
            let kind = (step + run) % 11;
            let u_box: [f64; M] = std::array::from_fn(|_| match kind {
                3 => {
                    if rng.random_bool(0.5) {
                        u_min
                    } else {
                        u_max
                    }
                }
                _ => rng.random_range(u_min..=u_max),
            });
            let feasible: [f64; N] =
                std::array::from_fn(|k| -(0..M).map(|i| j[i][k] * u_box[i]).sum::<f64>());
            let mut w = match kind {
                0 | 1 | 3 => feasible,
                2 => gravity(&pose),
                4 => feasible.map(|x| 1.05 * x),
                5 => feasible.map(|x| 3.0 * x),
                6 => std::array::from_fn(|_| rng.random_range(-1e4..=1e4)),
                7 => [0.0; N],
                // Negative zeros: the sign of a zero the solver passes on shows.
                10 => [-0.0; N],
                8 => {
                    // Past the boundary in one coordinate only.
                    let mut w = feasible;
                    let k = rng.random_range(0..N);
                    w[k] += rng.random_range(-200.0..=200.0);
                    w
                }
                _ => gravity(&pose).map(|x| x * rng.random_range(0.5..=2.5)),
            };
            let (mut lo, mut hi) = (u_min, u_max);
            // Now and then: a rank-deficient J, or a NaN or infinite input.
            match (report.problems * 7 + run) % 97 {
                0 => {
                    for row in j.iter_mut() {
                        row[N - 1] = 0.0;
                    }
                }
                1 => {
                    let row = j[0];
                    j[1] = row;
                    j[2] = row.map(|x| 2.0 * x);
                    for (i, r) in j.iter_mut().enumerate().take(M.min(N + 1)).skip(3) {
                        *r = row.map(|x| x * i as f64);
                    }
                }
                2 => w[0] = f64::NAN,
                3 => j[M - 1][0] = f64::INFINITY,
                4 => lo = f64::NEG_INFINITY,
                5 => hi = f64::NAN,
                _ => {}
            }
            let before = program.operations();
            let r = redistribute(&j, &w, lo, hi, &weights, &mut warm);
            let mut x: Vec<f64> = j.iter().flatten().copied().collect();
            x.extend(w);
            x.extend([lo, hi]);
            let have = fb
                .call(&program, &x)
                .unwrap_or_else(|e| panic!("{name}, problem {}: {e} on {x:?}", report.problems));
            let ops = program.operations() - before;
            report.max_operations = report.max_operations.max(ops);
            report.operations += ops;
            let mut want: Vec<f64> = r.u.to_vec();
            want.push(status_code(r.status));
            want.push(f64::from(r.iterations));
            let state = fb.get(&program, "aBound").expect("aBound");
            let warm_want: Vec<f64> = (0..M).map(|i| bound_code(warm.bound(i))).collect();
            let same = have.len() == want.len()
                && have
                    .iter()
                    .zip(&want)
                    .all(|(a, b)| a.to_bits() == b.to_bits())
                && state == warm_want;
            if !same && report.mismatches.len() < 5 {
                report.mismatches.push(format!(
                    "{name}, problem {} (run {run}, kind {kind}): Rust {want:?} warm {warm_want:?}, \
                     ST {have:?} warm {state:?}; input {x:?}",
                    report.problems
                ));
            }
            report.statuses[r.status.code() as usize] += 1;
            report.max_iterations = report.max_iterations.max(r.iterations);
            report.problems += 1;
        }
        run += 1;
    }
    assert!(
        report.max_operations <= bound,
        "{name}: a call took {} operations, the header's bound is {bound}",
        report.max_operations
    );
    report
}

#[test]
fn every_active_set_redistribution_equals_the_core_solver_bit_for_bit() {
    let robots = robots();
    assert!(
        robots.len() >= 5,
        "the robots of redundancy >= 2 in robots/: {robots:?}"
    );
    // The robots on every core (each comparison is independent).
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let next = std::sync::atomic::AtomicUsize::new(0);
    let reports = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..threads.min(robots.len()) {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some((name, weights)) = robots.get(k) else {
                        break;
                    };
                    let compare = Compare {
                        name: name.clone(),
                        weights: weights.clone(),
                    };
                    let report = taut_generated::visit_controller(name, compare).expect("registry");
                    reports.lock().unwrap().push((name.clone(), report));
                }
            });
        }
    });
    let mut reports = reports.into_inner().unwrap();
    reports.sort_by(|a, b| a.0.cmp(&b.0));
    assert_eq!(reports.len(), robots.len());
    let mut failures = Vec::new();
    for (name, report) in reports {
        eprintln!(
            "{name}: {} problems, statuses (solved, infeasible, degenerate) {:?}, at most {} \
             iterations, operations per call {:.0} mean, {} max",
            report.problems,
            report.statuses,
            report.max_iterations,
            report.operations as f64 / report.problems as f64,
            report.max_operations
        );
        assert!(report.problems >= PROBLEMS);
        assert!(
            report.statuses.iter().all(|&s| s > 0),
            "{name}: every status exercised: {:?}",
            report.statuses
        );
        failures.extend(report.mismatches);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// What the ST's `F_PositivePart` and `F_Max` reproduce: Rust's `x.max(0.0)` (a constant
/// second operand, compiled to `x > 0.0 ? x : 0.0`) gives +0.0 for −0.0, a `max` of two
/// run-time values keeps the first on a tie (−0.0) — and the ST helpers do the same.
#[test]
fn the_rust_max_of_a_negative_zero_and_the_st_helpers_agree() {
    use std::hint::black_box;
    let negative_zero = black_box(-0.0f64);
    let constant = negative_zero.max(0.0);
    let generic = negative_zero.max(black_box(0.0));
    assert!(constant.is_sign_positive(), "x.max(0.0) of -0.0");
    assert!(generic.is_sign_negative(), "a.max(b) of (-0.0, 0.0)");
    let mut s = stinterp::Sources::strict();
    let dir = root().join("generated/st/spatial_cube8");
    for file in [
        "U_LrealBits.TcDUT",
        "F_IsNaN.TcPOU",
        "F_IsPositive.TcPOU",
        "F_Max.TcPOU",
        "F_PositivePart.TcPOU",
    ] {
        let text = std::fs::read_to_string(dir.join(file)).unwrap();
        s.add_file(file, &text).unwrap();
    }
    s.add_pou(
        "FB_Probe",
        "FUNCTION_BLOCK FB_Probe
VAR_INPUT
    fX : LREAL;
END_VAR
VAR_OUTPUT
    fPositivePart : LREAL;
    fMax : LREAL;
END_VAR",
        "fPositivePart := F_PositivePart(fX);\nfMax := F_Max(fX, 0.0);",
    )
    .unwrap();
    let probe = s.check().unwrap();
    let out = probe
        .instance("FB_Probe")
        .unwrap()
        .call(&probe, &[-0.0])
        .unwrap();
    assert_eq!(out[0].to_bits(), constant.to_bits(), "F_PositivePart(-0.0)");
    assert_eq!(out[1].to_bits(), generic.to_bits(), "F_Max(-0.0, 0.0)");
}
