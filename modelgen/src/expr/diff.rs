//! Memoised symbolic differentiation over the DAG.
//!
//! Derivatives are cached per `(node, variable)`, so differentiating many expressions that
//! share subexpressions (the rows of J, the entries of M) costs one derivative per shared
//! node. Nodes are processed in ascending id order, which is a topological order, so no
//! recursion is needed however deep the expression.

use super::{Expr, Graph, Node};

impl Graph {
    /// `∂e/∂var`. `var` should be a variable; for any other node the result is 0 (no leaf
    /// of `e` is that node).
    ///
    /// Rules reuse existing nodes: `d√u = (½u')/√u` divides by the `√u` node itself,
    /// `d(a/b) = (a' − (a/b)·b')/b` reuses the quotient. Piecewise functions are
    /// differentiated piecewise: `d|u| = sign(u)·u'`, `d sign(u) = 0`,
    /// `d max(a, b) = select(a − b, a', b')`, `d min(a, b) = select(b − a, a', b')`,
    /// `d select(c, a, b) = select(c, a', b')`.
    pub fn diff(&mut self, e: Expr, var: Expr) -> Expr {
        if let Some(&d) = self.diff_cache.get(&(e, var)) {
            return d;
        }
        let order = {
            let cache = &self.diff_cache;
            self.reachable_until(&[e], |n| cache.contains_key(&(n, var)))
        };
        for n in order {
            if self.diff_cache.contains_key(&(n, var)) {
                continue;
            }
            let d = self.diff_node(n, var);
            self.diff_cache.insert((n, var), d);
        }
        self.diff_cache
            .get(&(e, var))
            .copied()
            .unwrap_or_else(|| self.zero())
    }

    /// Derivative of node `n` given that all its operands' derivatives are cached.
    fn diff_node(&mut self, n: Expr, var: Expr) -> Expr {
        let node = self.node(n);
        let zero = self.zero();
        let d = |g: &Self, x: Expr| g.diff_cache.get(&(x, var)).copied().unwrap_or(zero);
        match node {
            Node::Const(_) => return zero,
            Node::Var(_) => return if n == var { self.one() } else { zero },
            _ => {}
        }
        if node
            .operands()
            .as_slice()
            .iter()
            .all(|&x| d(self, x) == zero)
        {
            return zero;
        }
        match node {
            Node::Const(_) | Node::Var(_) | Node::Sign(_) => zero,
            Node::Add(a, b) => {
                let (da, db) = (d(self, a), d(self, b));
                self.add(da, db)
            }
            Node::Mul(a, b) => {
                let (da, db) = (d(self, a), d(self, b));
                let t1 = self.mul(da, b);
                let t2 = self.mul(a, db);
                self.add(t1, t2)
            }
            Node::Div(a, b) => {
                let (da, db) = (d(self, a), d(self, b));
                let t = self.mul(n, db);
                let num = self.sub(da, t);
                self.div(num, b)
            }
            Node::Neg(a) => {
                let da = d(self, a);
                self.neg(da)
            }
            Node::Sqrt(a) => {
                let da = d(self, a);
                let half = self.constant(0.5);
                let num = self.mul(half, da);
                self.div(num, n)
            }
            Node::Sin(a) => {
                let da = d(self, a);
                let c = self.cos(a);
                self.mul(c, da)
            }
            Node::Cos(a) => {
                let da = d(self, a);
                let s = self.sin(a);
                let m = self.mul(s, da);
                self.neg(m)
            }
            Node::Exp(a) => {
                // d exp(a) = exp(a)·a', reusing this node.
                let da = d(self, a);
                self.mul(n, da)
            }
            Node::Ln(a) => {
                let da = d(self, a);
                self.div(da, a)
            }
            Node::Abs(a) => {
                let da = d(self, a);
                let s = self.sign(a);
                self.mul(s, da)
            }
            Node::Powi(a, k) => {
                let da = d(self, a);
                let p = self.powi(a, k - 1);
                let c = self.constant(f64::from(k));
                let cp = self.mul(c, p);
                self.mul(cp, da)
            }
            Node::Min(a, b) => {
                let (da, db) = (d(self, a), d(self, b));
                let c = self.sub(b, a);
                self.select(c, da, db)
            }
            Node::Max(a, b) => {
                let (da, db) = (d(self, a), d(self, b));
                let c = self.sub(a, b);
                self.select(c, da, db)
            }
            Node::Select(c, a, b) => {
                let (da, db) = (d(self, a), d(self, b));
                self.select(c, da, db)
            }
        }
    }

    /// The gradient `[∂e/∂v for v in vars]`.
    pub fn gradient(&mut self, e: Expr, vars: &[Expr]) -> Vec<Expr> {
        vars.iter().map(|&v| self.diff(e, v)).collect()
    }

    /// The Jacobian `[[∂e_i/∂v_j for v_j in vars] for e_i in es]`.
    pub fn jacobian(&mut self, es: &[Expr], vars: &[Expr]) -> Vec<Vec<Expr>> {
        es.iter().map(|&e| self.gradient(e, vars)).collect()
    }

    /// The total time derivative `Σ ∂e/∂q_i · q̇_i` for `pairs = [(q_i, q̇_i)]`, summed in
    /// the order given. The `q̇_i` are ordinary variables (or any expressions).
    pub fn time_derivative(&mut self, e: Expr, pairs: &[(Expr, Expr)]) -> Expr {
        let mut acc = self.zero();
        for &(q, qd) in pairs {
            let de = self.diff(e, q);
            let t = self.mul(de, qd);
            acc = self.add(acc, t);
        }
        acc
    }
}
