//! Shared helpers for the `expr_*` integration tests: a random expression generator over a
//! few variables (domains kept valid), a plain recursive f64 evaluator of the same trees
//! (the naive reference that knows nothing about simplification), and a builder that
//! constructs the same tree through the [`Graph`].

#![allow(dead_code)]

use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use taut_modelgen::expr::{Expr, Graph};

/// An expression tree, as generated; evaluated naively or built into a graph.
#[derive(Clone, Debug)]
pub enum Tree {
    Const(f64),
    Var(usize),
    Add(Box<Tree>, Box<Tree>),
    Sub(Box<Tree>, Box<Tree>),
    Mul(Box<Tree>, Box<Tree>),
    Div(Box<Tree>, Box<Tree>),
    Neg(Box<Tree>),
    Sqrt(Box<Tree>),
    Sin(Box<Tree>),
    Cos(Box<Tree>),
    Powi(Box<Tree>, i32),
    Abs(Box<Tree>),
    Sign(Box<Tree>),
    Min(Box<Tree>, Box<Tree>),
    Max(Box<Tree>, Box<Tree>),
    Select(Box<Tree>, Box<Tree>, Box<Tree>),
}

use Tree::*;

fn b(t: Tree) -> Box<Tree> {
    Box::new(t)
}

/// Generator settings.
pub struct Gen {
    pub rng: SmallRng,
    pub nvars: usize,
    /// Whether abs, sign, min, max and select may appear.
    pub kinks: bool,
}

impl Gen {
    pub fn new(seed: u64, nvars: usize, kinks: bool) -> Self {
        Self {
            rng: SmallRng::seed_from_u64(seed),
            nvars,
            kinks,
        }
    }

    fn constant(&mut self) -> f64 {
        const SPECIAL: [f64; 7] = [0.0, 1.0, -1.0, 2.0, 0.5, -0.0, -2.0];
        if self.rng.random_bool(0.5) {
            SPECIAL[self.rng.random_range(0..SPECIAL.len())]
        } else {
            self.rng.random_range(-2.0..2.0)
        }
    }

    fn leaf(&mut self) -> Tree {
        if self.rng.random_bool(0.3) {
            Const(self.constant())
        } else {
            Var(self.rng.random_range(0..self.nvars))
        }
    }

    /// A tree that is ≥ 0.5 everywhere: `c + t²` with `c ≥ 0.5`.
    pub fn positive(&mut self, depth: u32) -> Tree {
        let c = self.rng.random_range(0.5..2.0);
        let t = self.tree(depth);
        Add(b(Const(c)), b(Powi(b(t), 2)))
    }

    /// A random tree of at most `depth` levels.
    pub fn tree(&mut self, depth: u32) -> Tree {
        if depth == 0 || self.rng.random_bool(0.15) {
            return self.leaf();
        }
        let d = depth - 1;
        let ops = if self.kinks { 22 } else { 17 };
        match self.rng.random_range(0..ops) {
            0 | 1 => Add(b(self.tree(d)), b(self.tree(d))),
            2 | 3 => Sub(b(self.tree(d)), b(self.tree(d))),
            4 | 5 => Mul(b(self.tree(d)), b(self.tree(d))),
            6 => Div(b(self.tree(d)), b(self.positive(d))),
            7 => Neg(b(self.tree(d))),
            8 => Sqrt(b(self.positive(d))),
            9 => Sin(b(self.tree(d))),
            10 => Cos(b(self.tree(d))),
            11 => {
                let n = [2, 3, 2, 4, 0, 1][self.rng.random_range(0..6)];
                Powi(b(self.tree(d)), n)
            }
            12 => Powi(
                b(self.positive(d)),
                [-1, -2, -3][self.rng.random_range(0..3)],
            ),
            // Shapes that the simplifier rewrites.
            13 => {
                let t = self.tree(d);
                match self.rng.random_range(0..4) {
                    0 => Sub(b(t.clone()), b(t)),
                    1 => Add(b(t.clone()), b(t)),
                    2 => Mul(b(t.clone()), b(Neg(b(t)))),
                    _ => Neg(b(Neg(b(t)))),
                }
            }
            14 => {
                let p = self.positive(d);
                match self.rng.random_range(0..3) {
                    0 => Div(b(p.clone()), b(p)),
                    1 => Mul(b(Sqrt(b(p.clone()))), b(Sqrt(b(p)))),
                    _ => Div(b(Const(0.0)), b(p)),
                }
            }
            15 => {
                let t = self.tree(d);
                match self.rng.random_range(0..4) {
                    0 => Mul(b(t), b(Const(-1.0))),
                    1 => Mul(b(Const(1.0)), b(t)),
                    2 => Add(b(Const(0.0)), b(t)),
                    _ => Powi(b(Powi(b(t), 2)), 3),
                }
            }
            16 => {
                let t = self.tree(d);
                Sqrt(b(Powi(b(t), 2)))
            }
            17 => Abs(b(self.tree(d))),
            18 => Sign(b(self.tree(d))),
            19 => Min(b(self.tree(d)), b(self.tree(d))),
            20 => Max(b(self.tree(d)), b(self.tree(d))),
            _ => Select(b(self.tree(d)), b(self.tree(d)), b(self.tree(d))),
        }
    }

    /// A random point with coordinates in `[-1.5, 1.5]`.
    pub fn point(&mut self) -> Vec<f64> {
        (0..self.nvars)
            .map(|_| self.rng.random_range(-1.5..1.5))
            .collect()
    }
}

/// A naive evaluation: value, a scale for the absolute rounding error of the value
/// (`|error| ≲ ε·scale`), and how close the evaluation came to a kink (the smallest
/// `|argument| / (1 + scale of argument)` of abs, sign, min, max, select; ∞ if none).
#[derive(Clone, Copy, Debug)]
pub struct Val {
    pub v: f64,
    pub s: f64,
    pub kink: f64,
}

pub fn naive(t: &Tree, x: &[f64]) -> Val {
    let leaf = |v: f64| Val {
        v,
        s: v.abs(),
        kink: f64::INFINITY,
    };
    let k2 = |a: Val, b: Val| a.kink.min(b.kink);
    let near = |arg: f64, s: f64| arg.abs() / (1.0 + s);
    match t {
        Const(c) => leaf(*c),
        Var(i) => leaf(x[*i]),
        Add(p, q) | Sub(p, q) => {
            let (a, c) = (naive(p, x), naive(q, x));
            let v = if matches!(t, Add(..)) {
                a.v + c.v
            } else {
                a.v - c.v
            };
            Val {
                v,
                s: a.s + c.s,
                kink: k2(a, c),
            }
        }
        Mul(p, q) => {
            let (a, c) = (naive(p, x), naive(q, x));
            Val {
                v: a.v * c.v,
                s: a.s * c.s,
                kink: k2(a, c),
            }
        }
        Div(p, q) => {
            let (a, c) = (naive(p, x), naive(q, x));
            let v = a.v / c.v;
            Val {
                v,
                s: a.s / c.v.abs() + v.abs() * c.s / c.v.abs(),
                kink: k2(a, c),
            }
        }
        Neg(p) => {
            let a = naive(p, x);
            Val { v: -a.v, ..a }
        }
        Sqrt(p) => {
            let a = naive(p, x);
            let v = a.v.sqrt();
            Val {
                v,
                s: v + a.s / (2.0 * v.max(1e-300)),
                kink: a.kink,
            }
        }
        Sin(p) | Cos(p) => {
            let a = naive(p, x);
            let v = if matches!(t, Sin(_)) {
                a.v.sin()
            } else {
                a.v.cos()
            };
            Val {
                v,
                s: 1.0 + a.s,
                kink: a.kink,
            }
        }
        Powi(p, n) => {
            let a = naive(p, x);
            let v = a.v.powi(*n);
            let m = f64::from(n.unsigned_abs());
            let s = v.abs() * (1.0 + m * a.s / a.v.abs().max(1e-300));
            Val {
                v,
                s: if *n == 0 { 1.0 } else { s.max(v.abs()) },
                kink: a.kink,
            }
        }
        Abs(p) => {
            let a = naive(p, x);
            Val {
                v: a.v.abs(),
                s: a.s,
                kink: a.kink.min(near(a.v, a.s)),
            }
        }
        Sign(p) => {
            let a = naive(p, x);
            let v = if a.v > 0.0 {
                1.0
            } else if a.v < 0.0 {
                -1.0
            } else {
                0.0
            };
            Val {
                v,
                s: 1.0,
                kink: a.kink.min(near(a.v, a.s)),
            }
        }
        Min(p, q) | Max(p, q) => {
            let (a, c) = (naive(p, x), naive(q, x));
            let v = if matches!(t, Min(..)) {
                a.v.min(c.v)
            } else {
                a.v.max(c.v)
            };
            Val {
                v,
                s: a.s.max(c.s),
                kink: k2(a, c).min(near(a.v - c.v, a.s + c.s)),
            }
        }
        Select(cond, p, q) => {
            let (cv, a, c) = (naive(cond, x), naive(p, x), naive(q, x));
            let v = if cv.v > 0.0 { a.v } else { c.v };
            let kink = k2(a, c).min(cv.kink).min(near(cv.v, cv.s));
            Val {
                v,
                s: a.s.max(c.s),
                kink,
            }
        }
    }
}

/// The variables `x0, x1, …` of a graph.
pub fn vars(g: &mut Graph, n: usize) -> Vec<Expr> {
    (0..n).map(|i| g.var(&format!("x{i}"))).collect()
}

/// Builds `t` through the graph's simplifying constructors.
pub fn build(g: &mut Graph, t: &Tree, vars: &[Expr]) -> Expr {
    match t {
        Const(c) => g.constant(*c),
        Var(i) => vars[*i],
        Add(p, q) => {
            let (a, c) = (build(g, p, vars), build(g, q, vars));
            g.add(a, c)
        }
        Sub(p, q) => {
            let (a, c) = (build(g, p, vars), build(g, q, vars));
            g.sub(a, c)
        }
        Mul(p, q) => {
            let (a, c) = (build(g, p, vars), build(g, q, vars));
            g.mul(a, c)
        }
        Div(p, q) => {
            let (a, c) = (build(g, p, vars), build(g, q, vars));
            g.div(a, c)
        }
        Neg(p) => {
            let a = build(g, p, vars);
            g.neg(a)
        }
        Sqrt(p) => {
            let a = build(g, p, vars);
            g.sqrt(a)
        }
        Sin(p) => {
            let a = build(g, p, vars);
            g.sin(a)
        }
        Cos(p) => {
            let a = build(g, p, vars);
            g.cos(a)
        }
        Powi(p, n) => {
            let a = build(g, p, vars);
            g.powi(a, *n)
        }
        Abs(p) => {
            let a = build(g, p, vars);
            g.abs(a)
        }
        Sign(p) => {
            let a = build(g, p, vars);
            g.sign(a)
        }
        Min(p, q) => {
            let (a, c) = (build(g, p, vars), build(g, q, vars));
            g.min(a, c)
        }
        Max(p, q) => {
            let (a, c) = (build(g, p, vars), build(g, q, vars));
            g.max(a, c)
        }
        Select(cond, p, q) => {
            let cv = build(g, cond, vars);
            let (a, c) = (build(g, p, vars), build(g, q, vars));
            g.select(cv, a, c)
        }
    }
}

/// `|a − b| ≤ tol · (1 + scale)`.
pub fn close(a: f64, b: f64, tol: f64, scale: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + scale)
}
