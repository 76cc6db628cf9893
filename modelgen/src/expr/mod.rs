//! The symbolic expression engine: an arena of hash-consed DAG nodes.
//!
//! A [`Graph`] owns every node; an [`Expr`] is a small `Copy` id into it. Nodes are
//! interned, so building the same expression twice gives the same id, and commutative
//! operations order their operands by id (`a + b` and `b + a` are one node). Every
//! constructor simplifies locally before interning: constant folding, the usual
//! identities (`x + 0`, `x·1`, `x·0`, `x·(−1) = −x`, `−(−x)`, `x − x`, …), negation pulled
//! out of products and quotients, and integer powers collapsed. Rules that are only valid
//! for part of the domain (`x/x = 1`, `0/x = 0`, `√x·√x = x`) are applied only where a tiny
//! per-node property ("known nonzero / positive / nonnegative", see [`Graph::is_known_nonzero`])
//! proves them. `x·0 = 0` and `x − x = 0` assume finite `x`, as everywhere in taut.
//!
//! Node ids are handed out in creation order and a node's operands always have smaller
//! ids than the node itself, so the same sequence of constructor calls always yields the
//! same ids (hash maps are used for lookup only). That order is also a topological order,
//! which [`Graph::eval_many`] and [`Graph::diff`] exploit to run without recursion.
//!
//! Also here: memoised symbolic differentiation ([`Graph::diff`],
//! [`Graph::time_derivative`], in `diff.rs`) and 3-vector / 3×3-matrix helpers
//! including the Euler-angle rotation and rate matrices ([`linalg`]).

mod diff;
pub mod linalg;

use std::collections::{HashMap, HashSet};
use std::fmt;

/// Id of a node in a [`Graph`]. Only meaningful together with the graph that made it.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct Expr(u32);

impl Expr {
    /// The position of the node in its graph's arena (creation order).
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// One node of the DAG. Operands are ids in the same graph, always smaller than the node's.
#[derive(Clone, Copy, Debug)]
pub enum Node {
    /// A numeric constant (`-0.0` is stored as `0.0`, every NaN as the same NaN).
    Const(f64),
    /// A variable; the payload is its ordinal (creation order, see [`Graph::var_index`]).
    Var(u32),
    /// `a + b` (operands ordered by id).
    Add(Expr, Expr),
    /// `a · b` (operands ordered by id).
    Mul(Expr, Expr),
    /// `a / b`.
    Div(Expr, Expr),
    /// `−a`.
    Neg(Expr),
    /// `√a`.
    Sqrt(Expr),
    /// `sin a`.
    Sin(Expr),
    /// `cos a`.
    Cos(Expr),
    /// `exp a`.
    Exp(Expr),
    /// `ln a` (natural logarithm).
    Ln(Expr),
    /// `|a|`.
    Abs(Expr),
    /// `sign a`: 1 for a > 0, −1 for a < 0, 0 otherwise (0 and NaN), as `taut_core::sign`.
    Sign(Expr),
    /// `a^n` for an integer `n ≥ 2` (smaller and negative powers are rewritten away);
    /// evaluated by repeated squaring, see [`powi_by_squaring`].
    Powi(Expr, i32),
    /// `min(a, b)` with `f64::min` semantics (operands ordered by id).
    Min(Expr, Expr),
    /// `max(a, b)` with `f64::max` semantics (operands ordered by id).
    Max(Expr, Expr),
    /// `if cond > 0 { then } else { otherwise }` (a NaN condition selects `otherwise`).
    Select(Expr, Expr, Expr),
}

impl Node {
    /// The operands of the node, in order.
    pub fn operands(&self) -> Operands {
        let mut ops = Operands {
            ids: [Expr(0); 3],
            len: 0,
        };
        let mut push = |e: Expr| {
            ops.ids[ops.len as usize] = e;
            ops.len += 1;
        };
        match *self {
            Node::Const(_) | Node::Var(_) => {}
            Node::Neg(a)
            | Node::Sqrt(a)
            | Node::Sin(a)
            | Node::Cos(a)
            | Node::Exp(a)
            | Node::Ln(a)
            | Node::Abs(a)
            | Node::Sign(a)
            | Node::Powi(a, _) => push(a),
            Node::Add(a, b)
            | Node::Mul(a, b)
            | Node::Div(a, b)
            | Node::Min(a, b)
            | Node::Max(a, b) => {
                push(a);
                push(b);
            }
            Node::Select(c, a, b) => {
                push(c);
                push(a);
                push(b);
            }
        }
        ops
    }

    /// A hashable, bit-exact identity of the node.
    fn key(&self) -> Key {
        let e = |x: Expr| u64::from(x.0);
        match *self {
            Node::Const(c) => Key(0, c.to_bits(), 0, 0),
            Node::Var(v) => Key(1, u64::from(v), 0, 0),
            Node::Add(a, b) => Key(2, e(a), e(b), 0),
            Node::Mul(a, b) => Key(3, e(a), e(b), 0),
            Node::Div(a, b) => Key(4, e(a), e(b), 0),
            Node::Neg(a) => Key(5, e(a), 0, 0),
            Node::Sqrt(a) => Key(6, e(a), 0, 0),
            Node::Sin(a) => Key(7, e(a), 0, 0),
            Node::Cos(a) => Key(8, e(a), 0, 0),
            Node::Abs(a) => Key(9, e(a), 0, 0),
            Node::Sign(a) => Key(10, e(a), 0, 0),
            Node::Powi(a, n) => Key(11, e(a), u64::from(n as u32), 0),
            Node::Min(a, b) => Key(12, e(a), e(b), 0),
            Node::Max(a, b) => Key(13, e(a), e(b), 0),
            Node::Select(c, a, b) => Key(14, e(c), e(a), e(b)),
            Node::Exp(a) => Key(15, e(a), 0, 0),
            Node::Ln(a) => Key(16, e(a), 0, 0),
        }
    }
}

/// The operands of a [`Node`] (at most three), iterable and sliceable.
#[derive(Clone, Copy, Debug)]
pub struct Operands {
    ids: [Expr; 3],
    len: u8,
}

impl Operands {
    /// The operands as a slice.
    pub fn as_slice(&self) -> &[Expr] {
        &self.ids[..self.len as usize]
    }
}

#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
struct Key(u8, u64, u64, u64);

const NONZERO: u8 = 1;
const NONNEG: u8 = 2;
const POSITIVE: u8 = 4 | NONZERO | NONNEG;

/// Integer power by repeated squaring, the exact operation sequence that the IR emits
/// for `x^n` (so graph evaluation and IR evaluation agree bit for bit). `n < 0` gives
/// `1 / x^|n|`, `n == 0` gives 1.
pub fn powi_by_squaring(x: f64, n: i32) -> f64 {
    let mut m = n.unsigned_abs();
    if m == 0 {
        return 1.0;
    }
    let mut base = x;
    let mut acc: Option<f64> = None;
    loop {
        if m & 1 == 1 {
            acc = Some(match acc {
                None => base,
                Some(a) => a * base,
            });
        }
        m >>= 1;
        if m == 0 {
            break;
        }
        base *= base;
    }
    let v = acc.unwrap_or(1.0);
    if n < 0 { 1.0 / v } else { v }
}

/// `sign` as used by the engine and the IR: 1, −1, or 0 for zero and NaN.
pub fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Values for the variables of a graph during [`Graph::eval`], looked up by variable
/// ordinal ([`Graph::var_index`]). Implemented for slices/vectors (a missing entry reads as
/// NaN) and for closures `Fn(usize) -> f64`.
pub trait Env {
    /// The value of the variable with ordinal `var`.
    fn value(&self, var: usize) -> f64;
}

impl Env for [f64] {
    fn value(&self, var: usize) -> f64 {
        self.get(var).copied().unwrap_or(f64::NAN)
    }
}

impl Env for Vec<f64> {
    fn value(&self, var: usize) -> f64 {
        self.as_slice().value(var)
    }
}

impl<const N: usize> Env for [f64; N] {
    fn value(&self, var: usize) -> f64 {
        self.as_slice().value(var)
    }
}

impl<F: Fn(usize) -> f64> Env for F {
    fn value(&self, var: usize) -> f64 {
        self(var)
    }
}

/// The arena of hash-consed expression nodes; see the [module docs](self).
#[derive(Clone, Debug, Default)]
pub struct Graph {
    nodes: Vec<Node>,
    props: Vec<u8>,
    lookup: HashMap<Key, Expr>,
    var_names: Vec<String>,
    var_nodes: Vec<Expr>,
    var_lookup: HashMap<String, Expr>,
    diff_cache: HashMap<(Expr, Expr), Expr>,
}

impl Graph {
    /// An empty graph.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of nodes in the arena.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the arena has no node yet.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The node behind an id.
    pub fn node(&self, e: Expr) -> Node {
        self.nodes[e.index()]
    }

    /// Every node with its id, in creation (= topological) order.
    pub fn nodes(&self) -> impl Iterator<Item = (Expr, Node)> + '_ {
        self.nodes
            .iter()
            .enumerate()
            .map(|(i, n)| (Expr(i as u32), *n))
    }

    /// The constant value of `e`, if it is a constant.
    pub fn as_const(&self, e: Expr) -> Option<f64> {
        match self.node(e) {
            Node::Const(c) => Some(c),
            _ => None,
        }
    }

    /// Whether `e` is known to be nonzero wherever it is defined (exact arithmetic).
    pub fn is_known_nonzero(&self, e: Expr) -> bool {
        self.props[e.index()] & NONZERO != 0
    }

    /// Whether `e` is known to be `≥ 0` (or NaN) everywhere.
    pub fn is_known_nonnegative(&self, e: Expr) -> bool {
        self.props[e.index()] & NONNEG != 0
    }

    /// Whether `e` is known to be `> 0` wherever it is defined (exact arithmetic).
    pub fn is_known_positive(&self, e: Expr) -> bool {
        self.props[e.index()] & POSITIVE == POSITIVE
    }

    /// The variable named `name`, created on first use (the same name gives the same id).
    pub fn var(&mut self, name: &str) -> Expr {
        if let Some(&e) = self.var_lookup.get(name) {
            return e;
        }
        let ordinal = u32::try_from(self.var_names.len()).expect("fewer than 2^32 variables");
        let e = self.intern(Node::Var(ordinal));
        self.var_names.push(name.to_owned());
        self.var_nodes.push(e);
        self.var_lookup.insert(name.to_owned(), e);
        e
    }

    /// The ordinal of variable `e` (its index into an [`Env`] slice), or `None` if `e` is
    /// not a variable.
    pub fn var_index(&self, e: Expr) -> Option<usize> {
        match self.node(e) {
            Node::Var(v) => Some(v as usize),
            _ => None,
        }
    }

    /// The name of variable `e`, or `None` if `e` is not a variable.
    pub fn var_name(&self, e: Expr) -> Option<&str> {
        self.var_index(e).map(|i| self.var_names[i].as_str())
    }

    /// The variable with name `name`, if it was created.
    pub fn find_var(&self, name: &str) -> Option<Expr> {
        self.var_lookup.get(name).copied()
    }

    /// All variables in ordinal order.
    pub fn vars(&self) -> &[Expr] {
        &self.var_nodes
    }

    fn intern(&mut self, node: Node) -> Expr {
        let key = node.key();
        if let Some(&e) = self.lookup.get(&key) {
            return e;
        }
        let e = Expr(u32::try_from(self.nodes.len()).expect("fewer than 2^32 nodes"));
        let p = self.compute_props(&node);
        self.nodes.push(node);
        self.props.push(p);
        self.lookup.insert(key, e);
        e
    }

    fn compute_props(&self, node: &Node) -> u8 {
        let p = |e: Expr| self.props[e.index()];
        let pos = |x: u8| x & POSITIVE == POSITIVE;
        match *node {
            Node::Const(c) => {
                let mut f = 0;
                if c != 0.0 && !c.is_nan() {
                    f |= NONZERO;
                }
                if c >= 0.0 {
                    f |= NONNEG;
                }
                if c > 0.0 {
                    f |= POSITIVE;
                }
                f
            }
            Node::Var(_) | Node::Sin(_) | Node::Cos(_) => 0,
            Node::Add(a, b) => {
                let (pa, pb) = (p(a), p(b));
                let mut f = pa & pb & NONNEG;
                if (pos(pa) && pb & NONNEG != 0) || (pos(pb) && pa & NONNEG != 0) {
                    f |= POSITIVE;
                }
                f
            }
            Node::Mul(a, b) => p(a) & p(b),
            Node::Div(a, b) => {
                let (pa, pb) = (p(a), p(b));
                let mut f = pa & NONZERO;
                if pos(pb) {
                    f |= pa & POSITIVE;
                }
                f
            }
            Node::Neg(a) => p(a) & NONZERO,
            Node::Sqrt(a) => NONNEG | (p(a) & POSITIVE),
            Node::Exp(_) => POSITIVE,
            Node::Abs(a) => {
                if p(a) & NONZERO != 0 {
                    POSITIVE
                } else {
                    NONNEG
                }
            }
            Node::Powi(a, n) if n % 2 == 0 => {
                if p(a) & NONZERO != 0 {
                    POSITIVE
                } else {
                    NONNEG
                }
            }
            Node::Powi(a, _) => p(a),
            Node::Sign(a) => p(a),
            Node::Min(a, b) => p(a) & p(b),
            Node::Max(a, b) => {
                let (pa, pb) = (p(a), p(b));
                if pos(pa) || pos(pb) {
                    POSITIVE
                } else {
                    (pa | pb) & NONNEG
                }
            }
            Node::Select(_, a, b) => p(a) & p(b),
            Node::Ln(_) => 0,
        }
    }

    /// The constant `v` (`-0.0` is normalised to `0.0`, NaN to one canonical NaN).
    pub fn constant(&mut self, v: f64) -> Expr {
        let v = if v == 0.0 {
            0.0
        } else if v.is_nan() {
            f64::NAN
        } else {
            v
        };
        self.intern(Node::Const(v))
    }

    /// The constant 0.
    pub fn zero(&mut self) -> Expr {
        self.constant(0.0)
    }

    /// The constant 1.
    pub fn one(&mut self) -> Expr {
        self.constant(1.0)
    }

    fn ordered(a: Expr, b: Expr) -> (Expr, Expr) {
        if a <= b { (a, b) } else { (b, a) }
    }

    /// `a + b`.
    pub fn add(&mut self, a: Expr, b: Expr) -> Expr {
        match (self.node(a), self.node(b)) {
            (Node::Const(x), Node::Const(y)) => return self.constant(x + y),
            (Node::Const(0.0), _) => return b,
            (_, Node::Const(0.0)) => return a,
            (Node::Neg(x), _) if x == b => return self.zero(),
            (_, Node::Neg(y)) if y == a => return self.zero(),
            (Node::Neg(x), Node::Neg(y)) => {
                let s = self.add(x, y);
                return self.neg(s);
            }
            _ => {}
        }
        if a == b {
            let two = self.constant(2.0);
            return self.mul(two, a);
        }
        let (a, b) = Self::ordered(a, b);
        self.intern(Node::Add(a, b))
    }

    /// `a − b`, represented as `a + (−b)` (the IR prints it as one subtraction).
    pub fn sub(&mut self, a: Expr, b: Expr) -> Expr {
        if a == b {
            return self.zero();
        }
        let nb = self.neg(b);
        self.add(a, nb)
    }

    /// `−a`.
    pub fn neg(&mut self, a: Expr) -> Expr {
        match self.node(a) {
            Node::Const(x) => self.constant(-x),
            Node::Neg(x) => x,
            _ => self.intern(Node::Neg(a)),
        }
    }

    /// `a · b`.
    pub fn mul(&mut self, a: Expr, b: Expr) -> Expr {
        match (self.node(a), self.node(b)) {
            (Node::Const(x), Node::Const(y)) => return self.constant(x * y),
            (Node::Const(c), _) => return self.mul_const(c, b),
            (_, Node::Const(c)) => return self.mul_const(c, a),
            (Node::Neg(x), _) => {
                let m = self.mul(x, b);
                return self.neg(m);
            }
            (_, Node::Neg(y)) => {
                let m = self.mul(a, y);
                return self.neg(m);
            }
            (Node::Powi(x, m), Node::Powi(y, n)) if x == y => {
                if let Some(k) = m.checked_add(n) {
                    return self.powi(x, k);
                }
            }
            (Node::Powi(x, m), _) if x == b => {
                if let Some(k) = m.checked_add(1) {
                    return self.powi(x, k);
                }
            }
            (_, Node::Powi(y, n)) if y == a => {
                if let Some(k) = n.checked_add(1) {
                    return self.powi(y, k);
                }
            }
            _ => {}
        }
        if a == b {
            return self.powi(a, 2);
        }
        let (a, b) = Self::ordered(a, b);
        self.intern(Node::Mul(a, b))
    }

    fn mul_const(&mut self, c: f64, x: Expr) -> Expr {
        if c == 0.0 {
            return self.zero();
        }
        if c == 1.0 {
            return x;
        }
        if c < 0.0 {
            let m = self.mul_const(-c, x);
            return self.neg(m);
        }
        match self.node(x) {
            Node::Neg(y) => {
                let m = self.mul_const(c, y);
                self.neg(m)
            }
            Node::Mul(p, q) if self.as_const(p).is_some() || self.as_const(q).is_some() => {
                let (k, y) = match self.as_const(p) {
                    Some(k) => (k, q),
                    None => (self.as_const(q).unwrap_or(1.0), p),
                };
                self.mul_const(c * k, y)
            }
            _ => {
                let cc = self.constant(c);
                let (a, b) = Self::ordered(cc, x);
                self.intern(Node::Mul(a, b))
            }
        }
    }

    /// `a / b`.
    pub fn div(&mut self, a: Expr, b: Expr) -> Expr {
        match (self.node(a), self.node(b)) {
            (Node::Const(x), Node::Const(y)) => return self.constant(x / y),
            (_, Node::Const(1.0)) => return a,
            (_, Node::Const(-1.0)) => return self.neg(a),
            (Node::Const(x), _) if x == 0.0 && self.is_known_nonzero(b) => return self.zero(),
            (Node::Neg(x), _) => {
                let q = self.div(x, b);
                return self.neg(q);
            }
            (_, Node::Neg(y)) => {
                let q = self.div(a, y);
                return self.neg(q);
            }
            (_, Node::Const(y)) => {
                // Dividing by a power of two is exactly multiplying by its reciprocal.
                let r = 1.0 / y;
                if is_power_of_two(y) && r.is_normal() {
                    return self.mul_const(r, a);
                }
            }
            _ => {}
        }
        if a == b && self.is_known_nonzero(b) {
            return self.one();
        }
        self.intern(Node::Div(a, b))
    }

    /// `√a`.
    pub fn sqrt(&mut self, a: Expr) -> Expr {
        match self.node(a) {
            Node::Const(x) => self.constant(x.sqrt()),
            Node::Powi(x, 2) => self.abs(x),
            Node::Powi(x, n) if n % 2 == 0 => {
                let h = self.powi(x, n / 2);
                self.abs(h)
            }
            _ => self.intern(Node::Sqrt(a)),
        }
    }

    /// `sin a`.
    pub fn sin(&mut self, a: Expr) -> Expr {
        match self.node(a) {
            Node::Const(x) => self.constant(x.sin()),
            _ => self.intern(Node::Sin(a)),
        }
    }

    /// `cos a`.
    pub fn cos(&mut self, a: Expr) -> Expr {
        match self.node(a) {
            Node::Const(x) => self.constant(x.cos()),
            _ => self.intern(Node::Cos(a)),
        }
    }

    /// `exp a`.
    pub fn exp(&mut self, a: Expr) -> Expr {
        match self.node(a) {
            Node::Const(x) => self.constant(x.exp()),
            Node::Ln(x) if self.is_known_positive(x) => x,
            _ => self.intern(Node::Exp(a)),
        }
    }

    /// `ln a` (natural logarithm).
    pub fn ln(&mut self, a: Expr) -> Expr {
        match self.node(a) {
            Node::Const(x) => self.constant(x.ln()),
            Node::Exp(x) => x,
            _ => self.intern(Node::Ln(a)),
        }
    }

    /// `|a|`.
    pub fn abs(&mut self, a: Expr) -> Expr {
        match self.node(a) {
            Node::Const(x) => self.constant(x.abs()),
            Node::Neg(x) => self.abs(x),
            _ if self.is_known_nonnegative(a) => a,
            _ => self.intern(Node::Abs(a)),
        }
    }

    /// `sign a` (1, −1, or 0 for zero and NaN). Its derivative is 0.
    pub fn sign(&mut self, a: Expr) -> Expr {
        match self.node(a) {
            Node::Const(x) => self.constant(sign(x)),
            Node::Neg(x) => {
                let s = self.sign(x);
                self.neg(s)
            }
            _ if self.is_known_positive(a) => self.one(),
            _ => self.intern(Node::Sign(a)),
        }
    }

    /// `a^n` for any integer `n` (`a^0 = 1`, negative powers become `1 / a^|n|`).
    pub fn powi(&mut self, a: Expr, n: i32) -> Expr {
        if n == 0 {
            return self.one();
        }
        if n == 1 {
            return a;
        }
        if n < 0 {
            let p = match n.checked_neg() {
                Some(m) => self.powi(a, m),
                None => {
                    let h = self.powi(a, 1 << 30);
                    self.powi(h, 2)
                }
            };
            let one = self.one();
            return self.div(one, p);
        }
        match self.node(a) {
            Node::Const(x) => self.constant(powi_by_squaring(x, n)),
            Node::Powi(x, m) if m.checked_mul(n).is_some() => self.powi(x, m * n),
            Node::Neg(x) => {
                let p = self.powi(x, n);
                if n % 2 == 0 { p } else { self.neg(p) }
            }
            Node::Abs(x) if n % 2 == 0 => self.powi(x, n),
            Node::Sqrt(x) if n % 2 == 0 && self.is_known_nonnegative(x) => self.powi(x, n / 2),
            _ => self.intern(Node::Powi(a, n)),
        }
    }

    /// `min(a, b)` (`f64::min` semantics).
    pub fn min(&mut self, a: Expr, b: Expr) -> Expr {
        if let (Some(x), Some(y)) = (self.as_const(a), self.as_const(b)) {
            return self.constant(x.min(y));
        }
        if a == b {
            return a;
        }
        let (a, b) = Self::ordered(a, b);
        self.intern(Node::Min(a, b))
    }

    /// `max(a, b)` (`f64::max` semantics).
    pub fn max(&mut self, a: Expr, b: Expr) -> Expr {
        if let (Some(x), Some(y)) = (self.as_const(a), self.as_const(b)) {
            return self.constant(x.max(y));
        }
        if a == b {
            return a;
        }
        let (a, b) = Self::ordered(a, b);
        self.intern(Node::Max(a, b))
    }

    /// `if cond > 0 { then } else { otherwise }`; a NaN condition selects `otherwise`.
    pub fn select(&mut self, cond: Expr, then: Expr, otherwise: Expr) -> Expr {
        if let Some(c) = self.as_const(cond) {
            return if c > 0.0 { then } else { otherwise };
        }
        if then == otherwise || self.is_known_positive(cond) {
            return then;
        }
        self.intern(Node::Select(cond, then, otherwise))
    }

    /// The sum of `terms`, added left to right (0 for none).
    pub fn sum(&mut self, terms: &[Expr]) -> Expr {
        let mut acc = self.zero();
        for &t in terms {
            acc = self.add(acc, t);
        }
        acc
    }

    /// The product of `factors`, multiplied left to right (1 for none).
    pub fn product(&mut self, factors: &[Expr]) -> Expr {
        let mut acc = self.one();
        for &f in factors {
            acc = self.mul(acc, f);
        }
        acc
    }

    /// All nodes reachable from `roots`, in ascending id order (a topological order:
    /// operands before users).
    pub fn reachable(&self, roots: &[Expr]) -> Vec<Expr> {
        self.reachable_until(roots, |_| false)
    }

    /// Like [`Self::reachable`], but does not descend below nodes for which `stop` holds
    /// (those nodes themselves are included).
    fn reachable_until(&self, roots: &[Expr], stop: impl Fn(Expr) -> bool) -> Vec<Expr> {
        let mut seen: HashSet<Expr> = HashSet::new();
        let mut stack: Vec<Expr> = Vec::new();
        let mut out = Vec::new();
        for &r in roots {
            if seen.insert(r) {
                stack.push(r);
            }
        }
        while let Some(e) = stack.pop() {
            out.push(e);
            if stop(e) {
                continue;
            }
            for &c in self.node(e).operands().as_slice() {
                if seen.insert(c) {
                    stack.push(c);
                }
            }
        }
        out.sort_unstable();
        out
    }

    /// Evaluates `e` with variable values from `env` (memoised over the DAG).
    pub fn eval<E: Env + ?Sized>(&self, e: Expr, env: &E) -> f64 {
        self.eval_many(&[e], env)[0]
    }

    /// Evaluates several expressions at once, sharing common subexpressions.
    pub fn eval_many<E: Env + ?Sized>(&self, es: &[Expr], env: &E) -> Vec<f64> {
        let order = self.reachable(es);
        let mut vals: HashMap<Expr, f64> = HashMap::with_capacity(order.len());
        for &n in &order {
            let v = |x: Expr| vals.get(&x).copied().unwrap_or(f64::NAN);
            let r = match self.node(n) {
                Node::Const(c) => c,
                Node::Var(i) => env.value(i as usize),
                Node::Add(a, b) => v(a) + v(b),
                Node::Mul(a, b) => v(a) * v(b),
                Node::Div(a, b) => v(a) / v(b),
                Node::Neg(a) => -v(a),
                Node::Sqrt(a) => v(a).sqrt(),
                Node::Sin(a) => v(a).sin(),
                Node::Cos(a) => v(a).cos(),
                Node::Exp(a) => v(a).exp(),
                Node::Ln(a) => v(a).ln(),
                Node::Abs(a) => v(a).abs(),
                Node::Sign(a) => sign(v(a)),
                Node::Powi(a, k) => powi_by_squaring(v(a), k),
                Node::Min(a, b) => v(a).min(v(b)),
                Node::Max(a, b) => v(a).max(v(b)),
                Node::Select(c, a, b) => {
                    if v(c) > 0.0 {
                        v(a)
                    } else {
                        v(b)
                    }
                }
            };
            vals.insert(n, r);
        }
        es.iter()
            .map(|e| vals.get(e).copied().unwrap_or(f64::NAN))
            .collect()
    }

    /// A printable form of `e` (infix, variables by name). The DAG is printed as a tree,
    /// so shared subexpressions repeat: meant for small expressions and debugging.
    pub fn display(&self, e: Expr) -> Display<'_> {
        Display {
            graph: self,
            expr: e,
        }
    }
}

fn is_power_of_two(y: f64) -> bool {
    let bits = y.abs().to_bits();
    // A normal number whose mantissa bits are all zero.
    y.is_normal() && bits & ((1u64 << 52) - 1) == 0
}

/// Infix printing of an expression, see [`Graph::display`].
pub struct Display<'g> {
    graph: &'g Graph,
    expr: Expr,
}

impl Display<'_> {
    fn write(&self, f: &mut fmt::Formatter<'_>, e: Expr) -> fmt::Result {
        let g = self.graph;
        let un = |f: &mut fmt::Formatter<'_>, name: &str, a: Expr| -> fmt::Result {
            write!(f, "{name}(")?;
            self.write(f, a)?;
            write!(f, ")")
        };
        let bin = |f: &mut fmt::Formatter<'_>, a: Expr, op: &str, b: Expr| -> fmt::Result {
            write!(f, "(")?;
            self.write(f, a)?;
            write!(f, " {op} ")?;
            self.write(f, b)?;
            write!(f, ")")
        };
        match g.node(e) {
            Node::Const(c) => write!(f, "{c:?}"),
            Node::Var(i) => write!(f, "{}", g.var_names[i as usize]),
            Node::Add(a, b) => match g.node(b) {
                Node::Neg(nb) => bin(f, a, "-", nb),
                _ => bin(f, a, "+", b),
            },
            Node::Mul(a, b) => bin(f, a, "*", b),
            Node::Div(a, b) => bin(f, a, "/", b),
            Node::Neg(a) => un(f, "-", a),
            Node::Sqrt(a) => un(f, "sqrt", a),
            Node::Sin(a) => un(f, "sin", a),
            Node::Cos(a) => un(f, "cos", a),
            Node::Exp(a) => un(f, "exp", a),
            Node::Ln(a) => un(f, "ln", a),
            Node::Abs(a) => un(f, "abs", a),
            Node::Sign(a) => un(f, "sign", a),
            Node::Powi(a, n) => {
                write!(f, "(")?;
                self.write(f, a)?;
                write!(f, ")^{n}")
            }
            Node::Min(a, b) => {
                write!(f, "min(")?;
                self.write(f, a)?;
                write!(f, ", ")?;
                self.write(f, b)?;
                write!(f, ")")
            }
            Node::Max(a, b) => {
                write!(f, "max(")?;
                self.write(f, a)?;
                write!(f, ", ")?;
                self.write(f, b)?;
                write!(f, ")")
            }
            Node::Select(c, a, b) => {
                write!(f, "select(")?;
                self.write(f, c)?;
                write!(f, " > 0, ")?;
                self.write(f, a)?;
                write!(f, ", ")?;
                self.write(f, b)?;
                write!(f, ")")
            }
        }
    }
}

impl fmt::Display for Display<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.write(f, self.expr)
    }
}
