//! `exp` and `ln`: their derivatives, simplifications and IR lowering (used for the
//! fractional powers `|v|^γ = exp(γ ln |v|)` of the sliding-mode laws).

use taut_modelgen::expr::{Graph, Node};
use taut_modelgen::ir::Program;

fn central(f: impl Fn(f64, f64) -> f64, x: f64, y: f64, wrt_x: bool) -> f64 {
    let h = 1e-6;
    if wrt_x {
        (f(x + h, y) - f(x - h, y)) / (2.0 * h)
    } else {
        (f(x, y + h) - f(x, y - h)) / (2.0 * h)
    }
}

#[test]
fn derivatives_of_exp_and_ln_match_finite_differences() {
    let mut g = Graph::new();
    let (x, y) = (g.var("x"), g.var("y"));
    // e = exp(sin(x)·y) + ln(x² + y² + 1)
    let s = g.sin(x);
    let sy = g.mul(s, y);
    let ex = g.exp(sy);
    let xx = g.mul(x, x);
    let yy = g.mul(y, y);
    let one = g.one();
    let r = g.sum(&[xx, yy, one]);
    let lg = g.ln(r);
    let e = g.add(ex, lg);
    let dx = g.diff(e, x);
    let dy = g.diff(e, y);
    let f = |x: f64, y: f64| (x.sin() * y).exp() + (x * x + y * y + 1.0).ln();
    for &(px, py) in &[(0.3, -0.7), (1.2, 0.4), (-2.0, 1.5), (0.0, 0.0)] {
        let env = [px, py];
        let (gx, gy) = (g.eval(dx, &env[..]), g.eval(dy, &env[..]));
        assert!(
            (gx - central(f, px, py, true)).abs() < 1e-8,
            "d/dx at {px}, {py}"
        );
        assert!(
            (gy - central(f, px, py, false)).abs() < 1e-8,
            "d/dy at {px}, {py}"
        );
    }
}

#[test]
fn exp_of_ln_collapses_only_for_known_positive_arguments() {
    let mut g = Graph::new();
    let x = g.var("x");
    let lx = g.ln(x);
    // x may be negative: exp(ln x) is NaN there, not x.
    let elx = g.exp(lx);
    assert!(matches!(g.node(elx), Node::Exp(_)));
    let two = g.constant(2.0);
    let xx = g.mul(x, x);
    let p = g.add(xx, two); // known positive
    let lp = g.ln(p);
    assert_eq!(g.exp(lp), p);
    let ex = g.exp(x);
    assert_eq!(g.ln(ex), x);
    let zero = g.zero();
    let e0 = g.exp(zero);
    assert_eq!(g.as_const(e0), Some(1.0));
}

#[test]
fn exp_and_ln_are_ir_instructions_evaluated_like_the_graph() {
    let mut g = Graph::new();
    let v = g.var("v");
    let gamma = g.var("gamma");
    // |v|^γ = exp(γ ln |v|)
    let a = g.abs(v);
    let l = g.ln(a);
    let gl = g.mul(gamma, l);
    let pow = g.exp(gl);
    let program = Program::schedule(&g, &[v, gamma], &[("p", pow)]).expect("schedules");
    let count = program.op_count();
    assert_eq!((count.exp, count.ln), (1, 1));
    assert!(count.to_string().contains("exp 1") && count.to_string().contains("ln 1"));
    for &(x, e) in &[(0.5, 7.0 / 3.0), (-2.0, 5.0 / 3.0), (1e-3, 0.5)] {
        let ours = program.eval(&[x, e])[0];
        assert_eq!(ours.to_bits(), g.eval(pow, &[x, e][..]).to_bits());
        assert!((ours - f64::abs(x).powf(e)).abs() <= 1e-14 * ours.abs());
    }
}
