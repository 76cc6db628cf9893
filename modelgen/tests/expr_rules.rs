//! The expression engine's construction rules: hash-consing, canonical order,
//! simplification identities (and where they must not fire), differentiation rules,
//! memoisation, evaluation and determinism.

use taut_modelgen::expr::{Expr, Graph, Node};

fn xy() -> (Graph, Expr, Expr) {
    let mut g = Graph::new();
    let x = g.var("x");
    let y = g.var("y");
    (g, x, y)
}

fn is_const(g: &Graph, e: Expr, v: f64) -> bool {
    g.as_const(e).map(f64::to_bits) == Some(v.to_bits())
}

#[test]
fn commutative_operations_are_one_node_whatever_the_operand_order() {
    let (mut g, x, y) = xy();
    assert_eq!(g.add(x, y), g.add(y, x));
    assert_eq!(g.mul(x, y), g.mul(y, x));
    assert_eq!(g.min(x, y), g.min(y, x));
    assert_eq!(g.max(x, y), g.max(y, x));
}

#[test]
fn building_the_same_expression_twice_gives_the_same_id() {
    let (mut g, x, y) = xy();
    let build = |g: &mut Graph| {
        let s = g.sin(x);
        let p = g.mul(s, y);
        let q = g.powi(p, 3);
        let r = g.sqrt(q);
        g.div(r, x)
    };
    let a = build(&mut g);
    let n = g.len();
    let b = build(&mut g);
    assert_eq!(a, b);
    assert_eq!(g.len(), n, "nothing new was created");
    assert_eq!(g.var("x"), x, "a variable is found by name");
    assert_eq!(g.var_name(y), Some("y"));
    assert_eq!(g.var_index(y), Some(1));
}

#[test]
fn constants_fold_and_negative_zero_is_zero() {
    let mut g = Graph::new();
    let (a, b) = (g.constant(3.0), g.constant(4.0));
    let s = g.add(a, b);
    assert!(is_const(&g, s, 7.0));
    let p = g.mul(a, b);
    assert!(is_const(&g, p, 12.0));
    let h = g.powi(b, 2);
    let r = g.sqrt(h);
    assert!(is_const(&g, r, 4.0));
    assert_eq!(g.constant(-0.0), g.constant(0.0));
    assert_eq!(g.constant(f64::NAN), g.constant(-f64::NAN));
    let z = g.zero();
    let c = g.cos(z);
    assert!(is_const(&g, c, 1.0));
}

#[test]
fn additive_and_multiplicative_identities_simplify() {
    let (mut g, x, y) = xy();
    let (zero, one, m1) = (g.zero(), g.one(), g.constant(-1.0));
    assert_eq!(g.add(x, zero), x);
    assert_eq!(g.add(zero, x), x);
    assert_eq!(g.mul(x, one), x);
    assert_eq!(g.mul(zero, x), zero);
    let nx = g.neg(x);
    assert_eq!(g.mul(x, m1), nx);
    assert_eq!(g.neg(nx), x);
    assert_eq!(g.sub(x, x), zero);
    let xy = g.mul(x, y);
    assert_eq!(g.sub(xy, xy), zero);
    assert_eq!(g.div(x, one), x);
    assert_eq!(g.div(x, m1), nx);
    // Negation moves out of products and quotients: (−x)·y = −(x·y).
    let nxy = g.mul(nx, y);
    let neg_xy = g.neg(xy);
    assert_eq!(nxy, neg_xy);
    assert_eq!(g.add(xy, nxy), zero);
    let q = g.div(nx, y);
    let xq = g.div(x, y);
    assert_eq!(q, g.neg(xq));
    // Division by a power of two is an exact multiplication.
    let two = g.constant(2.0);
    let half = g.constant(0.5);
    assert_eq!(g.div(x, two), g.mul(half, x));
}

#[test]
fn quotient_rules_fire_only_where_the_denominator_is_known_nonzero() {
    let (mut g, x, _) = xy();
    let zero = g.zero();
    let xx = g.div(x, x);
    assert!(
        matches!(g.node(xx), Node::Div(..)),
        "x/x must stay: x may be 0"
    );
    let zx = g.div(zero, x);
    assert!(matches!(g.node(zx), Node::Div(..)), "0/x must stay");
    let x2 = g.powi(x, 2);
    let one = g.one();
    let d = g.add(x2, one); // x² + 1 > 0
    assert!(g.is_known_positive(d));
    let t = g.div(d, d);
    assert!(is_const(&g, t, 1.0));
    assert_eq!(g.div(zero, d), zero);
    let s = g.sqrt(d);
    assert!(g.is_known_positive(s));
    let t = g.div(s, s);
    assert!(is_const(&g, t, 1.0));
}

#[test]
fn square_of_a_square_root_collapses_only_for_nonnegative_arguments() {
    let (mut g, x, _) = xy();
    let sx = g.sqrt(x);
    let p = g.mul(sx, sx);
    assert!(
        matches!(g.node(p), Node::Powi(_, 2)),
        "√x·√x must stay: x may be negative"
    );
    let x2 = g.powi(x, 2);
    let one = g.one();
    let d = g.add(x2, one);
    let sd = g.sqrt(d);
    assert_eq!(g.mul(sd, sd), d);
    assert_eq!(g.powi(sd, 4), g.powi(d, 2));
    // √(x²) = |x|, and |·| of something nonnegative vanishes.
    let ax = g.abs(x);
    assert_eq!(g.sqrt(x2), ax);
    assert_eq!(g.abs(d), d);
    let nx = g.neg(x);
    assert_eq!(g.abs(nx), ax);
}

#[test]
fn integer_powers_collapse() {
    let (mut g, x, _) = xy();
    let x2 = g.powi(x, 2);
    assert_eq!(g.mul(x, x), x2);
    let x3 = g.powi(x, 3);
    assert_eq!(g.mul(x, x2), x3);
    assert_eq!(g.mul(x2, x3), g.powi(x, 5));
    assert_eq!(g.powi(x2, 3), g.powi(x, 6));
    assert_eq!(g.powi(x, 1), x);
    let t = g.powi(x, 0);
    assert!(is_const(&g, t, 1.0));
    let one = g.one();
    let inv = g.div(one, x);
    assert_eq!(g.powi(x, -1), inv);
    let inv2 = g.div(one, x2);
    assert_eq!(g.powi(x, -2), inv2);
    let nx = g.neg(x);
    assert_eq!(g.powi(nx, 2), x2);
    let nx3 = g.neg(x3);
    assert_eq!(g.powi(nx, 3), nx3);
    // Huge and extreme exponents do not overflow or panic.
    let _ = g.powi(x, i32::MIN);
    let big = g.powi(x, 1 << 20);
    let _ = g.powi(big, 1 << 20);
    let x10 = g.powi(x, 10);
    assert_eq!(g.eval(x10, &[2.0]), 1024.0);
}

#[test]
fn derivative_rules_reuse_the_square_root_and_the_quotient_nodes() {
    let (mut g, x, y) = xy();
    let x2 = g.powi(x, 2);
    let u = g.add(x2, y);
    let s = g.sqrt(u);
    let ds = g.diff(s, x);
    assert!(
        g.reachable(&[ds]).contains(&s),
        "d√u divides by the √u node"
    );
    // d√(x²+y)/dx = x/√(x²+y): no leftover 2·…/2.
    let want = g.div(x, s);
    assert_eq!(ds, want);
    let sx = g.sin(x);
    let q = g.div(sx, y);
    let dq = g.diff(q, y);
    assert!(g.reachable(&[dq]).contains(&q), "d(a/b) reuses a/b");
    // Chain rule for sin, cos, powi.
    let cx = g.cos(x);
    assert_eq!(g.diff(sx, x), cx);
    let ncs = g.neg(sx);
    assert_eq!(g.diff(cx, x), ncs);
    let x3 = g.powi(x, 3);
    let three = g.constant(3.0);
    let want3 = g.mul(three, x2);
    assert_eq!(g.diff(x3, x), want3);
    // Derivatives of things that do not depend on the variable are zero.
    let zero = g.zero();
    assert_eq!(g.diff(sx, y), zero);
    assert_eq!(g.diff(x, x), g.one());
    assert_eq!(g.diff(y, x), zero);
    let c = g.constant(3.0);
    assert_eq!(
        g.diff(x, c),
        zero,
        "differentiating by a non-variable gives 0"
    );
}

#[test]
fn differentiation_is_memoised() {
    let (mut g, x, y) = xy();
    let mut e = g.mul(x, y);
    for _ in 0..50 {
        let s = g.sin(e);
        e = g.add(s, e);
    }
    let d1 = g.diff(e, x);
    let n = g.len();
    let d2 = g.diff(e, x);
    assert_eq!(d1, d2);
    assert_eq!(g.len(), n);
}

#[test]
fn deep_expressions_do_not_overflow_the_stack() {
    let (mut g, x, y) = xy();
    let mut e = x;
    for i in 0..200_000 {
        let c = g.constant(f64::from(i % 7) + 1.0);
        let t = g.mul(c, y);
        e = g.add(e, t);
        if i % 3 == 0 {
            e = g.sin(e);
        }
    }
    let d = g.diff(e, x);
    assert!(g.eval(d, &[0.1, 0.2]).is_finite());
}

#[test]
fn piecewise_functions_have_piecewise_derivatives() {
    let (mut g, x, y) = xy();
    let ax = g.abs(x);
    let dax = g.diff(ax, x);
    assert_eq!(g.eval(dax, &[-2.0, 0.0]), -1.0);
    assert_eq!(g.eval(dax, &[3.0, 0.0]), 1.0);
    let sx = g.sign(x);
    assert_eq!(g.diff(sx, x), g.zero());
    let m = g.max(x, y);
    let dm = g.diff(m, x);
    assert_eq!(g.eval(dm, &[2.0, 1.0]), 1.0);
    assert_eq!(g.eval(dm, &[0.0, 1.0]), 0.0);
    let n = g.min(x, y);
    let dn = g.diff(n, x);
    assert_eq!(g.eval(dn, &[2.0, 1.0]), 0.0);
    assert_eq!(g.eval(dn, &[0.0, 1.0]), 1.0);
    let x2 = g.powi(x, 2);
    let sel = g.select(y, x2, x);
    let dsel = g.diff(sel, x);
    assert_eq!(g.eval(dsel, &[3.0, 1.0]), 6.0);
    assert_eq!(g.eval(dsel, &[3.0, -1.0]), 1.0);
    assert_eq!(
        g.eval(sel, &[3.0, f64::NAN]),
        3.0,
        "NaN condition selects the else branch"
    );
}

#[test]
fn time_derivative_sums_partial_derivatives_times_rates() {
    let mut g = Graph::new();
    let (q0, q1) = (g.var("q0"), g.var("q1"));
    let (qd0, qd1) = (g.var("qd0"), g.var("qd1"));
    let s = g.sin(q0);
    let e = g.mul(s, q1); // sin(q0)·q1
    let ed = g.time_derivative(e, &[(q0, qd0), (q1, qd1)]);
    let env = [0.3, 2.0, 0.5, -1.5];
    let want = 0.3f64.cos() * 2.0 * 0.5 + 0.3f64.sin() * -1.5;
    assert!((g.eval(ed, &env) - want).abs() < 1e-15);
}

#[test]
fn evaluation_takes_slices_or_closures_and_reads_missing_variables_as_nan() {
    let (mut g, x, y) = xy();
    let e = g.sub(x, y);
    assert_eq!(g.eval(e, &[5.0, 3.0]), 2.0);
    assert_eq!(g.eval(e, &vec![5.0, 3.0]), 2.0);
    assert_eq!(g.eval(e, &|i: usize| i as f64 + 1.0), -1.0);
    assert!(g.eval(e, &[5.0]).is_nan());
    let v = g.eval_many(&[x, y, e], &[1.0, 4.0]);
    assert_eq!(v, vec![1.0, 4.0, -3.0]);
}

#[test]
fn the_same_construction_sequence_gives_the_same_ids_in_a_new_graph() {
    let build = || {
        let mut g = Graph::new();
        let v: Vec<Expr> = (0..4).map(|i| g.var(&format!("v{i}"))).collect();
        let mut acc = g.zero();
        for (i, &a) in v.iter().enumerate() {
            for &b in &v[i..] {
                let s = g.sin(a);
                let p = g.mul(s, b);
                let q = g.sqrt(p);
                acc = g.add(acc, q);
            }
        }
        let grads: Vec<Expr> = v.iter().map(|&x| g.diff(acc, x)).collect();
        let nodes: Vec<String> = g.nodes().map(|(e, n)| format!("{e:?} {n:?}")).collect();
        (grads, nodes)
    };
    assert_eq!(build(), build());
}

#[test]
fn display_prints_infix_with_variable_names() {
    let (mut g, x, y) = xy();
    let s = g.sub(x, y);
    let c = g.cos(s);
    assert_eq!(g.display(c).to_string(), "cos((x - y))");
}
