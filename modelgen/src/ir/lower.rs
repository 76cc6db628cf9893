//! Lowering a graph into a [`Program`]: three passes over a small hash-consed DAG of
//! [`Instr`]s.
//!
//! 1. lower every graph node reachable from the outputs (ascending id, a topological
//!    order), applying the local peephole rules (`a + (−b)`, `−(a − b)`, powers, `a·(1/b)`,
//!    `x·(−1)`);
//! 2. optionally share reciprocals among the divisions still reachable;
//! 3. emit the reachable instructions in depth-first post-order from the outputs.

use std::collections::{HashMap, HashSet};

use super::{Instr, IrError, Program, ScheduleOptions, Slot};
use crate::expr::{Expr, Graph, Node};

/// A hash-consed arena of instructions; operands always precede their users.
#[derive(Default)]
struct Dag {
    instrs: Vec<Instr>,
    lookup: HashMap<(u8, u64, u32, u32), Slot>,
}

impl Dag {
    fn intern(&mut self, instr: Instr) -> Slot {
        let instr = match instr {
            Instr::Add(a, b) if b < a => Instr::Add(b, a),
            Instr::Mul(a, b) if b < a => Instr::Mul(b, a),
            Instr::Min(a, b) if b < a => Instr::Min(b, a),
            Instr::Max(a, b) if b < a => Instr::Max(b, a),
            // Also turns −0.0 into 0.0.
            Instr::Const(0.0) => Instr::Const(0.0),
            other => other,
        };
        let key = instr.key();
        if let Some(&s) = self.lookup.get(&key) {
            return s;
        }
        let s = Slot(u32::try_from(self.instrs.len()).expect("fewer than 2^32 instructions"));
        self.instrs.push(instr);
        self.lookup.insert(key, s);
        s
    }

    fn konst(&mut self, c: f64) -> Slot {
        self.intern(Instr::Const(c))
    }

    fn as_const(&self, s: Slot) -> Option<f64> {
        match self.instrs[s.index()] {
            Instr::Const(c) => Some(c),
            _ => None,
        }
    }

    /// `a·b`, with `x·(−1)` as a negation.
    fn mul(&mut self, a: Slot, b: Slot) -> Slot {
        if self.as_const(b) == Some(-1.0) {
            self.intern(Instr::Neg(a))
        } else if self.as_const(a) == Some(-1.0) {
            self.intern(Instr::Neg(b))
        } else {
            self.intern(Instr::Mul(a, b))
        }
    }

    /// `x^n` (`n ≥ 1`) by repeated squaring, the order of `powi_by_squaring`.
    fn powi(&mut self, x: Slot, n: i32) -> Slot {
        let mut m = n.unsigned_abs();
        let mut base = x;
        let mut acc: Option<Slot> = None;
        while m > 0 {
            if m & 1 == 1 {
                acc = Some(match acc {
                    None => base,
                    Some(a) => self.mul(a, base),
                });
            }
            m >>= 1;
            if m > 0 {
                base = self.mul(base, base);
            }
        }
        let p = match acc {
            Some(p) => p,
            None => return self.konst(1.0),
        };
        if n < 0 {
            let one = self.konst(1.0);
            self.intern(Instr::Div(one, p))
        } else {
            p
        }
    }

    /// Marks the instructions reachable from `roots`.
    fn live(&self, roots: &[Slot]) -> Vec<bool> {
        let mut live = vec![false; self.instrs.len()];
        for r in roots {
            live[r.index()] = true;
        }
        for i in (0..self.instrs.len()).rev() {
            if live[i] {
                for s in self.instrs[i].operands() {
                    live[s.index()] = true;
                }
            }
        }
        live
    }
}

pub(super) fn schedule<S: AsRef<str>>(
    graph: &Graph,
    inputs: &[Expr],
    outputs: &[(S, Expr)],
    options: ScheduleOptions,
) -> Result<Program, IrError> {
    // The signature.
    let mut input_pos: HashMap<Expr, usize> = HashMap::new();
    let mut input_names = Vec::with_capacity(inputs.len());
    let mut seen_names = HashSet::new();
    for (index, &v) in inputs.iter().enumerate() {
        let name = graph.var_name(v).ok_or(IrError::NotAVariable { index })?;
        if input_pos.insert(v, index).is_some() || !seen_names.insert(name) {
            return Err(IrError::DuplicateInput(name.to_owned()));
        }
        input_names.push(name.to_owned());
    }
    let mut out_names = HashSet::new();
    for (name, _) in outputs {
        if !out_names.insert(name.as_ref()) {
            return Err(IrError::DuplicateOutput(name.as_ref().to_owned()));
        }
    }

    // Pass 1: lower.
    let roots: Vec<Expr> = outputs.iter().map(|(_, e)| *e).collect();
    let mut dag = Dag::default();
    let mut map: HashMap<Expr, Slot> = HashMap::new();
    for n in graph.reachable(&roots) {
        let l = |x: Expr| map.get(&x).copied().unwrap_or(Slot(u32::MAX));
        let recip_of = |x: Expr| match graph.node(x) {
            Node::Div(one, y) if graph.as_const(one) == Some(1.0) => Some(y),
            _ => None,
        };
        let slot = match graph.node(n) {
            Node::Const(c) => dag.konst(c),
            Node::Var(_) => match input_pos.get(&n) {
                Some(&k) => dag.intern(Instr::Input(k)),
                None => {
                    let name = graph.var_name(n).unwrap_or("?").to_owned();
                    return Err(IrError::UnboundVariable(name));
                }
            },
            Node::Add(a, b) => match (graph.node(a), graph.node(b)) {
                (_, Node::Neg(y)) => dag.intern(Instr::Sub(l(a), l(y))),
                (Node::Neg(x), _) => dag.intern(Instr::Sub(l(b), l(x))),
                _ => dag.intern(Instr::Add(l(a), l(b))),
            },
            Node::Mul(a, b) => {
                let fused = if options.fuse_reciprocal_mul {
                    match (recip_of(b), recip_of(a)) {
                        (Some(y), _) => Some(dag.intern(Instr::Div(l(a), l(y)))),
                        (None, Some(y)) => Some(dag.intern(Instr::Div(l(b), l(y)))),
                        (None, None) => None,
                    }
                } else {
                    None
                };
                match fused {
                    Some(s) => s,
                    None => dag.mul(l(a), l(b)),
                }
            }
            Node::Div(a, b) => dag.intern(Instr::Div(l(a), l(b))),
            Node::Neg(a) => match dag.instrs[l(a).index()] {
                // −(p − q) = q − p exactly; the subtraction p − q goes if nothing else uses it.
                Instr::Sub(p, q) => dag.intern(Instr::Sub(q, p)),
                _ => dag.intern(Instr::Neg(l(a))),
            },
            Node::Sqrt(a) => dag.intern(Instr::Sqrt(l(a))),
            Node::Sin(a) => dag.intern(Instr::Sin(l(a))),
            Node::Cos(a) => dag.intern(Instr::Cos(l(a))),
            Node::Exp(a) => dag.intern(Instr::Exp(l(a))),
            Node::Ln(a) => dag.intern(Instr::Ln(l(a))),
            Node::Abs(a) => dag.intern(Instr::Abs(l(a))),
            Node::Sign(a) => dag.intern(Instr::Sign(l(a))),
            Node::Powi(a, k) => dag.powi(l(a), k),
            Node::Min(a, b) => dag.intern(Instr::Min(l(a), l(b))),
            Node::Max(a, b) => dag.intern(Instr::Max(l(a), l(b))),
            Node::Select(c, a, b) => dag.intern(Instr::Select {
                cond: l(c),
                then: l(a),
                otherwise: l(b),
            }),
        };
        map.insert(n, slot);
    }
    let mut out_slots: Vec<Slot> = roots
        .iter()
        .map(|e| map.get(e).copied().unwrap_or(Slot(u32::MAX)))
        .collect();

    // Pass 2: one reciprocal per denominator that divides at least twice.
    if options.share_reciprocals {
        let live = dag.live(&out_slots);
        let mut uses: HashMap<Slot, usize> = HashMap::new();
        for (i, instr) in dag.instrs.iter().enumerate() {
            if let (true, Instr::Div(_, b)) = (live[i], instr) {
                *uses.entry(*b).or_insert(0) += 1;
            }
        }
        if uses.values().any(|&u| u >= 2) {
            let mut next = Dag::default();
            let mut remap = vec![Slot(u32::MAX); dag.instrs.len()];
            for (i, instr) in dag.instrs.iter().enumerate() {
                if !live[i] {
                    continue;
                }
                let m = |s: Slot| remap[s.index()];
                remap[i] = match *instr {
                    Instr::Div(a, b)
                        if uses.get(&b).copied().unwrap_or(0) >= 2
                            && dag.as_const(a) != Some(1.0) =>
                    {
                        let one = next.konst(1.0);
                        let r = next.intern(Instr::Div(one, m(b)));
                        next.mul(m(a), r)
                    }
                    Instr::Mul(a, b) => next.mul(m(a), m(b)),
                    other => next.intern(other.map_operands(m)),
                };
            }
            for s in &mut out_slots {
                *s = remap[s.index()];
            }
            dag = next;
        }
    }

    // Pass 3: depth-first post-order from the outputs, operands left to right.
    let mut slot_of: Vec<Option<Slot>> = vec![None; dag.instrs.len()];
    let mut instrs = Vec::new();
    let mut stack: Vec<(Slot, bool)> = Vec::new();
    for &root in &out_slots {
        stack.push((root, false));
        while let Some((s, expanded)) = stack.pop() {
            if slot_of[s.index()].is_some() {
                continue;
            }
            let instr = dag.instrs[s.index()];
            if expanded {
                let renamed = instr.map_operands(|o| slot_of[o.index()].unwrap_or(Slot(u32::MAX)));
                slot_of[s.index()] = Some(Slot(instrs.len() as u32));
                instrs.push(renamed);
            } else {
                stack.push((s, true));
                let ops: Vec<Slot> = instr.operands().collect();
                for &o in ops.iter().rev() {
                    if slot_of[o.index()].is_none() {
                        stack.push((o, false));
                    }
                }
            }
        }
    }
    let outputs = outputs
        .iter()
        .zip(&out_slots)
        .map(|((name, _), s)| {
            (
                name.as_ref().to_owned(),
                slot_of[s.index()].unwrap_or(Slot(u32::MAX)),
            )
        })
        .collect();
    Ok(Program {
        inputs: input_names,
        instrs,
        outputs,
    })
}
