//! Property tests of the expression engine on random expressions: derivatives against
//! finite differences, simplification against a naive evaluator, and the IR against the
//! graph.

mod expr_support;

use expr_support::{Gen, build, close, naive, vars};
use taut_modelgen::expr::Graph;
use taut_modelgen::ir::{Program, ScheduleOptions};

const NVARS: usize = 3;

/// Central difference of `f` at `x` along coordinate `i`, Richardson-extrapolated.
fn finite_difference(f: &dyn Fn(&[f64]) -> f64, x: &[f64], i: usize, h: f64) -> f64 {
    let d = |h: f64| {
        let (mut xp, mut xm) = (x.to_vec(), x.to_vec());
        xp[i] += h;
        xm[i] -= h;
        (f(&xp) - f(&xm)) / (2.0 * h)
    };
    (4.0 * d(h / 2.0) - d(h)) / 3.0
}

#[test]
fn derivative_of_random_expressions_matches_finite_differences() {
    let mut gen_ = Gen::new(0x5eed_d1ff, NVARS, true);
    let mut g = Graph::new();
    let v = vars(&mut g, NVARS);
    let (mut checked, mut skipped) = (0usize, 0usize);
    for n in 0..1500 {
        let t = gen_.tree(4);
        let e = build(&mut g, &t, &v);
        for _ in 0..2 {
            let x = gen_.point();
            let val = naive(&t, &x);
            if val.kink < 1e-2 || !val.v.is_finite() {
                skipped += 1;
                continue;
            }
            let des: Vec<_> = v.iter().map(|&var| g.diff(e, var)).collect();
            let f = |p: &[f64]| g.eval(e, p);
            for (i, &de) in des.iter().enumerate() {
                let sym = g.eval(de, &x);
                let ok = [1e-3, 1e-4, 1e-5].iter().any(|&h| {
                    close(
                        finite_difference(&f, &x, i, h),
                        sym,
                        1e-8,
                        sym.abs() + val.s,
                    )
                });
                assert!(
                    ok,
                    "expression {n}: d/dx{i} of {} at {x:?}: symbolic {sym}, finite difference {}",
                    g.display(e),
                    finite_difference(&f, &x, i, 1e-4)
                );
                checked += 1;
            }
        }
    }
    assert!(
        checked > 7000,
        "only {checked} derivative checks ({skipped} points skipped)"
    );
}

#[test]
fn simplification_never_changes_a_value() {
    let mut gen_ = Gen::new(0x51a9_1e00, NVARS, true);
    let mut g = Graph::new();
    let v = vars(&mut g, NVARS);
    let mut checked = 0usize;
    for n in 0..3000 {
        let t = gen_.tree(5);
        let e = build(&mut g, &t, &v);
        for _ in 0..3 {
            let x = gen_.point();
            let val = naive(&t, &x);
            if val.kink < 1e-9 || !val.v.is_finite() {
                continue;
            }
            let got = g.eval(e, &x);
            assert!(
                close(got, val.v, 1e-12, val.s),
                "tree {n} {t:?}\nbuilt as {}\nat {x:?}: graph {got}, naive {}",
                g.display(e),
                val.v
            );
            checked += 1;
        }
    }
    assert!(checked > 8000, "only {checked} checks");
}

#[test]
fn time_derivative_of_random_expressions_matches_finite_differences_along_a_path() {
    let mut gen_ = Gen::new(0x7173, NVARS, false);
    let mut g = Graph::new();
    let q = vars(&mut g, NVARS);
    let qd: Vec<_> = (0..NVARS).map(|i| g.var(&format!("qd{i}"))).collect();
    let pairs: Vec<_> = q.iter().copied().zip(qd.iter().copied()).collect();
    for n in 0..300 {
        let t = gen_.tree(4);
        let e = build(&mut g, &t, &q);
        let ed = g.time_derivative(e, &pairs);
        let x0 = gen_.point();
        let rate = gen_.point();
        let env: Vec<f64> = x0.iter().chain(&rate).copied().collect();
        let sym = g.eval(ed, &env);
        let along = |s: &[f64]| {
            let p: Vec<f64> = x0.iter().zip(&rate).map(|(a, r)| a + r * s[0]).collect();
            g.eval(e, &p)
        };
        let scale = naive(&t, &x0).s;
        let ok = [1e-3, 1e-4, 1e-5].iter().any(|&h| {
            close(
                finite_difference(&along, &[0.0], 0, h),
                sym,
                1e-8,
                sym.abs() + scale,
            )
        });
        assert!(ok, "expression {n}: {} d/dt {sym}", g.display(e));
    }
}

/// Random expressions and their gradients as the outputs of one program.
fn random_program(
    seed: u64,
    count: usize,
    options: ScheduleOptions,
) -> (Graph, Program, Vec<taut_modelgen::expr::Expr>) {
    let mut gen_ = Gen::new(seed, NVARS, true);
    let mut g = Graph::new();
    let v = vars(&mut g, NVARS);
    let mut outs = Vec::new();
    for _ in 0..count {
        let t = gen_.tree(4);
        let e = build(&mut g, &t, &v);
        outs.push(e);
        let d = g.diff(e, v[0]);
        outs.push(d);
    }
    let named: Vec<(String, _)> = outs
        .iter()
        .enumerate()
        .map(|(i, &e)| (format!("o{i}"), e))
        .collect();
    let p = Program::schedule_with(&g, &v, &named, options).expect("schedules");
    (g, p, outs)
}

#[test]
fn ir_eval_equals_graph_eval_bit_exactly_without_reciprocal_rewrites() {
    for seed in 0..20 {
        let (g, p, outs) = random_program(seed, 40, ScheduleOptions::EXACT);
        let mut gen_ = Gen::new(seed + 1000, NVARS, true);
        for _ in 0..10 {
            let x = gen_.point();
            let want = g.eval_many(&outs, &x);
            let got = p.eval(&x);
            for (k, (a, b)) in got.iter().zip(&want).enumerate() {
                assert!(
                    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                    "seed {seed} output {k}: ir {a} graph {b}"
                );
            }
        }
    }
}

#[test]
fn ir_eval_equals_graph_eval_to_rounding_with_all_peepholes() {
    let mut differing = 0usize;
    for seed in 0..20 {
        let (g, p, outs) = random_program(seed, 40, ScheduleOptions::default());
        let mut gen_ = Gen::new(seed + 2000, NVARS, false);
        for _ in 0..10 {
            let x = gen_.point();
            let want = g.eval_many(&outs, &x);
            let got = p.eval(&x);
            // The same outputs evaluated with all magnitudes positive bound the rounding.
            for (k, (a, b)) in got.iter().zip(&want).enumerate() {
                if a.to_bits() != b.to_bits() {
                    differing += 1;
                }
                assert!(
                    (a - b).abs() <= 1e-14 * b.abs().max(1.0) || (a.is_nan() && b.is_nan()),
                    "seed {seed} output {k}: ir {a} graph {b}"
                );
            }
        }
    }
    // The rewrites did happen somewhere.
    assert!(differing > 0);
}

#[test]
fn scheduled_random_programs_validate_and_have_no_dead_code() {
    for seed in 100..120 {
        let (_, p, _) = random_program(seed, 30, ScheduleOptions::default());
        p.validate().expect("valid");
        assert_eq!(p.dead_code_eliminated(), p);
    }
}
