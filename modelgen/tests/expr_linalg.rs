//! The symbolic vector/matrix helpers against direct numeric formulas.

#![allow(clippy::needless_range_loop)] // index loops read like the matrix formulas

use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use taut_modelgen::expr::linalg::{
    cross, dot, euler_rate, mat_mul, mat_vec, rot_x, rot_y, rot_z, rotation_zyx, transpose, vconst,
    vsub,
};
use taut_modelgen::expr::{Graph, Node};

type M3 = [[f64; 3]; 3];

fn mm(a: M3, b: M3) -> M3 {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

fn numeric_rotation(a: f64, b: f64, c: f64) -> M3 {
    let rx = [
        [1.0, 0.0, 0.0],
        [0.0, a.cos(), -a.sin()],
        [0.0, a.sin(), a.cos()],
    ];
    let ry = [
        [b.cos(), 0.0, b.sin()],
        [0.0, 1.0, 0.0],
        [-b.sin(), 0.0, b.cos()],
    ];
    let rz = [
        [c.cos(), -c.sin(), 0.0],
        [c.sin(), c.cos(), 0.0],
        [0.0, 0.0, 1.0],
    ];
    mm(mm(rz, ry), rx)
}

#[test]
fn rotation_from_euler_angles_matches_numeric_rotation_matrices() {
    let mut g = Graph::new();
    let (a, b, c) = (g.var("alpha"), g.var("beta"), g.var("gamma"));
    let r = rotation_zyx(&mut g, a, b, c);
    let mut rng = SmallRng::seed_from_u64(42);
    for _ in 0..200 {
        let th = [0, 1, 2].map(|_| rng.random_range(-3.2..3.2));
        let want = numeric_rotation(th[0], th[1], th[2]);
        for i in 0..3 {
            for j in 0..3 {
                let got = g.eval(r[i][j], &th);
                assert!((got - want[i][j]).abs() < 1e-15, "R[{i}][{j}] at {th:?}");
            }
        }
        // Orthonormal: Rᵀ R = I.
        let rtr = mat_mul(&mut g, transpose(r), r);
        for i in 0..3 {
            for j in 0..3 {
                let v = g.eval(rtr[i][j], &th);
                assert!((v - if i == j { 1.0 } else { 0.0 }).abs() < 1e-14);
            }
        }
    }
}

#[test]
fn planar_rotation_folds_to_the_rotation_about_y() {
    let mut g = Graph::new();
    let beta = g.var("beta");
    let zero = g.zero();
    let r = rotation_zyx(&mut g, zero, beta, zero);
    assert_eq!(
        r,
        rot_y(&mut g, beta),
        "with α = γ = 0 the product folds away"
    );
    let (c, s) = (g.cos(beta), g.sin(beta));
    assert_eq!(r[0][0], c);
    assert_eq!(r[0][2], s);
    assert!(matches!(g.node(r[2][0]), Node::Neg(x) if x == s));
    assert_eq!(g.as_const(r[1][1]), Some(1.0));
    assert_eq!(g.as_const(r[0][1]), Some(0.0));
    let e = euler_rate(&mut g, beta, zero);
    assert_eq!(g.as_const(e[0][1]), Some(0.0));
    assert_eq!(g.as_const(e[1][1]), Some(1.0));
    assert_eq!(e[0][0], c);
}

#[test]
fn elementary_rotations_match_their_formulas() {
    let mut g = Graph::new();
    let t = g.var("t");
    let (x, y, z) = (rot_x(&mut g, t), rot_y(&mut g, t), rot_z(&mut g, t));
    let v = 0.7f64;
    let want_z = [
        [v.cos(), -v.sin(), 0.0],
        [v.sin(), v.cos(), 0.0],
        [0.0, 0.0, 1.0],
    ];
    let want_x = [
        [1.0, 0.0, 0.0],
        [0.0, v.cos(), -v.sin()],
        [0.0, v.sin(), v.cos()],
    ];
    let want_y = [
        [v.cos(), 0.0, v.sin()],
        [0.0, 1.0, 0.0],
        [-v.sin(), 0.0, v.cos()],
    ];
    for i in 0..3 {
        for j in 0..3 {
            assert_eq!(g.eval(x[i][j], &[v]), want_x[i][j]);
            assert_eq!(g.eval(y[i][j], &[v]), want_y[i][j]);
            assert_eq!(g.eval(z[i][j], &[v]), want_z[i][j]);
        }
    }
}

#[test]
fn euler_rate_matrix_maps_euler_rates_to_the_angular_velocity_of_the_rotation() {
    // [ω]× = Ṙ Rᵀ with Ṙ the symbolic time derivative of R(θ(t)).
    let mut g = Graph::new();
    let th = [g.var("a"), g.var("b"), g.var("c")];
    let thd = [g.var("ad"), g.var("bd"), g.var("cd")];
    let r = rotation_zyx(&mut g, th[0], th[1], th[2]);
    let pairs: Vec<_> = th.iter().copied().zip(thd).collect();
    let rdot = r.map(|row| row.map(|e| g.time_derivative(e, &pairs)));
    let w = mat_mul(&mut g, rdot, transpose(r));
    let e = euler_rate(&mut g, th[1], th[2]);
    let omega = mat_vec(&mut g, e, thd);
    let mut rng = SmallRng::seed_from_u64(7);
    for _ in 0..100 {
        let env: Vec<f64> = (0..6).map(|_| rng.random_range(-2.0..2.0)).collect();
        let om = omega.map(|o| g.eval(o, &env));
        let from_r = [
            g.eval(w[2][1], &env),
            g.eval(w[0][2], &env),
            g.eval(w[1][0], &env),
        ];
        for k in 0..3 {
            assert!((om[k] - from_r[k]).abs() < 1e-13, "ω[{k}] at {env:?}");
        }
        // And Ṙ Rᵀ is skew.
        for i in 0..3 {
            for j in 0..3 {
                let s = g.eval(w[i][j], &env) + g.eval(w[j][i], &env);
                assert!(s.abs() < 1e-13);
            }
        }
    }
}

#[test]
fn dot_cross_and_products_match_numeric_vectors() {
    let mut g = Graph::new();
    let v: Vec<_> = (0..6).map(|i| g.var(&format!("v{i}"))).collect();
    let a = [v[0], v[1], v[2]];
    let b = [v[3], v[4], v[5]];
    let c = cross(&mut g, a, b);
    let d = dot(&mut g, a, b);
    let k = vconst(&mut g, [1.0, 2.0, 3.0]);
    let diff = vsub(&mut g, a, k);
    let env = [1.0, -2.0, 0.5, 3.0, 0.25, -1.0];
    let (x, y) = ([1.0, -2.0, 0.5], [3.0, 0.25, -1.0]);
    let want_c = [
        x[1] * y[2] - x[2] * y[1],
        x[2] * y[0] - x[0] * y[2],
        x[0] * y[1] - x[1] * y[0],
    ];
    for i in 0..3 {
        assert_eq!(g.eval(c[i], &env), want_c[i]);
        assert_eq!(g.eval(diff[i], &env), x[i] - [1.0, 2.0, 3.0][i]);
    }
    assert_eq!(g.eval(d, &env), x[0] * y[0] + x[1] * y[1] + x[2] * y[2]);
    assert_eq!(cross(&mut g, a, a), [g.zero(); 3], "a × a = 0 symbolically");
}
