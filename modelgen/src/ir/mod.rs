//! The straight-line SSA IR that both emitters (Rust and IEC Structured Text) print.
//!
//! [`Program::schedule`] turns named outputs of a [`Graph`] into a
//! [`Program`]: a list of [`Instr`]uctions, each defining one [`Slot`] (instruction `i`
//! defines slot `i`), whose operands are earlier slots. Every node reachable from the
//! outputs is computed exactly once (common-subexpression elimination comes from the
//! hash-consed graph), in a deterministic order: depth-first post-order from the outputs,
//! in output order, operands left to right. The result never contains an unused slot.
//!
//! Peephole rules applied while lowering (each is counted by [`Program::op_count`]):
//! - `a + (−b)` becomes one subtraction `a − b`;
//! - `−(a − b)` becomes `b − a`;
//! - `x^n` becomes multiplications by repeated squaring (`x^2` is `x·x`; shared squares
//!   are computed once);
//! - `a·(1/b)` becomes `a/b` ([`ScheduleOptions::fuse_reciprocal_mul`]);
//! - several divisions by the same denominator become one reciprocal `1/b` and
//!   multiplications ([`ScheduleOptions::share_reciprocals`]): the unit vector
//!   `r = l/|l|` computes `1/|l|` once;
//! - `x·(−1)` becomes a negation.
//!
//! Without the two reciprocal rules, [`Program::eval`] agrees bit for bit with
//! [`Graph::eval_many`]; with them, to rounding.

mod lower;

use std::fmt;

use crate::expr::{Expr, Graph, sign};

/// The value defined by one instruction: slot `i` is the result of `instrs[i]`.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct Slot(pub u32);

impl Slot {
    /// The index of the defining instruction.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// One operation of a [`Program`]. Operands always name earlier slots. Floating-point
/// semantics are those of Rust's `f64` operators and methods named in each variant.
#[derive(Clone, Copy, Debug)]
pub enum Instr {
    /// A literal constant (never `-0.0`; non-finite only where the expression itself folded
    /// to infinity or NaN, e.g. `1/0`). Costs no operation.
    Const(f64),
    /// Input number `i` of the program (`Program::inputs[i]`). Costs no operation.
    Input(usize),
    /// `a + b`.
    Add(Slot, Slot),
    /// `a − b`.
    Sub(Slot, Slot),
    /// `a · b`.
    Mul(Slot, Slot),
    /// `a / b`.
    Div(Slot, Slot),
    /// `−a`.
    Neg(Slot),
    /// `a.sqrt()`.
    Sqrt(Slot),
    /// `a.sin()`.
    Sin(Slot),
    /// `a.cos()`.
    Cos(Slot),
    /// `exp(a)`.
    Exp(Slot),
    /// `ln(a)`, the natural logarithm.
    Ln(Slot),
    /// `a.abs()`.
    Abs(Slot),
    /// `sign(a)`: 1 if `a > 0`, −1 if `a < 0`, else 0 (also for NaN).
    Sign(Slot),
    /// `a.min(b)`.
    Min(Slot, Slot),
    /// `a.max(b)`.
    Max(Slot, Slot),
    /// `if cond > 0 { then } else { otherwise }` (NaN selects `otherwise`).
    Select {
        /// The condition, compared `> 0`.
        cond: Slot,
        /// The value when the condition holds.
        then: Slot,
        /// The value otherwise.
        otherwise: Slot,
    },
}

impl Instr {
    /// The operand slots, in order.
    pub fn operands(&self) -> impl Iterator<Item = Slot> {
        let (ops, n): ([Slot; 3], usize) = match *self {
            Instr::Const(_) | Instr::Input(_) => ([Slot(0); 3], 0),
            Instr::Neg(a)
            | Instr::Sqrt(a)
            | Instr::Sin(a)
            | Instr::Cos(a)
            | Instr::Exp(a)
            | Instr::Ln(a)
            | Instr::Abs(a)
            | Instr::Sign(a) => ([a, Slot(0), Slot(0)], 1),
            Instr::Add(a, b)
            | Instr::Sub(a, b)
            | Instr::Mul(a, b)
            | Instr::Div(a, b)
            | Instr::Min(a, b)
            | Instr::Max(a, b) => ([a, b, Slot(0)], 2),
            Instr::Select {
                cond,
                then,
                otherwise,
            } => ([cond, then, otherwise], 3),
        };
        ops.into_iter().take(n)
    }

    /// The same instruction with every operand replaced by `f(operand)`.
    pub fn map_operands(&self, mut f: impl FnMut(Slot) -> Slot) -> Instr {
        match *self {
            Instr::Const(c) => Instr::Const(c),
            Instr::Input(i) => Instr::Input(i),
            Instr::Add(a, b) => Instr::Add(f(a), f(b)),
            Instr::Sub(a, b) => Instr::Sub(f(a), f(b)),
            Instr::Mul(a, b) => Instr::Mul(f(a), f(b)),
            Instr::Div(a, b) => Instr::Div(f(a), f(b)),
            Instr::Neg(a) => Instr::Neg(f(a)),
            Instr::Sqrt(a) => Instr::Sqrt(f(a)),
            Instr::Sin(a) => Instr::Sin(f(a)),
            Instr::Cos(a) => Instr::Cos(f(a)),
            Instr::Exp(a) => Instr::Exp(f(a)),
            Instr::Ln(a) => Instr::Ln(f(a)),
            Instr::Abs(a) => Instr::Abs(f(a)),
            Instr::Sign(a) => Instr::Sign(f(a)),
            Instr::Min(a, b) => Instr::Min(f(a), f(b)),
            Instr::Max(a, b) => Instr::Max(f(a), f(b)),
            Instr::Select {
                cond,
                then,
                otherwise,
            } => Instr::Select {
                cond: f(cond),
                then: f(then),
                otherwise: f(otherwise),
            },
        }
    }

    /// A bit-exact identity (constants compared by bits).
    fn key(&self) -> (u8, u64, u32, u32) {
        let mut ops = [0u32; 3];
        for (i, s) in self.operands().enumerate() {
            ops[i] = s.0;
        }
        let tag = match self {
            Instr::Const(c) => return (0, c.to_bits(), 0, 0),
            Instr::Input(i) => return (1, *i as u64, 0, 0),
            Instr::Add(..) => 2,
            Instr::Sub(..) => 3,
            Instr::Mul(..) => 4,
            Instr::Div(..) => 5,
            Instr::Neg(_) => 6,
            Instr::Sqrt(_) => 7,
            Instr::Sin(_) => 8,
            Instr::Cos(_) => 9,
            Instr::Abs(_) => 10,
            Instr::Sign(_) => 11,
            Instr::Min(..) => 12,
            Instr::Max(..) => 13,
            Instr::Select { .. } => 14,
            Instr::Exp(_) => 15,
            Instr::Ln(_) => 16,
        };
        (tag, u64::from(ops[0]), ops[1], ops[2])
    }
}

impl PartialEq for Instr {
    fn eq(&self, other: &Self) -> bool {
        self.key() == other.key()
    }
}

impl Eq for Instr {}

/// Number of operations of a [`Program`] by kind. Constants and inputs cost nothing;
/// every other instruction costs one.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OpCount {
    /// Additions.
    pub add: usize,
    /// Subtractions.
    pub sub: usize,
    /// Multiplications.
    pub mul: usize,
    /// Divisions.
    pub div: usize,
    /// Negations.
    pub neg: usize,
    /// Square roots.
    pub sqrt: usize,
    /// Sines.
    pub sin: usize,
    /// Cosines.
    pub cos: usize,
    /// Exponentials.
    pub exp: usize,
    /// Natural logarithms.
    pub ln: usize,
    /// Absolute values.
    pub abs: usize,
    /// Sign functions.
    pub sign: usize,
    /// Minima.
    pub min: usize,
    /// Maxima.
    pub max: usize,
    /// Selects.
    pub select: usize,
}

impl OpCount {
    /// All operations together.
    pub fn total(&self) -> usize {
        self.add
            + self.sub
            + self.mul
            + self.div
            + self.neg
            + self.sqrt
            + self.sin
            + self.cos
            + self.exp
            + self.ln
            + self.abs
            + self.sign
            + self.min
            + self.max
            + self.select
    }
}

impl std::ops::Add for OpCount {
    type Output = OpCount;

    /// Kind-by-kind sum (the count of several programs together).
    fn add(self, o: OpCount) -> OpCount {
        OpCount {
            add: self.add + o.add,
            sub: self.sub + o.sub,
            mul: self.mul + o.mul,
            div: self.div + o.div,
            neg: self.neg + o.neg,
            sqrt: self.sqrt + o.sqrt,
            sin: self.sin + o.sin,
            cos: self.cos + o.cos,
            exp: self.exp + o.exp,
            ln: self.ln + o.ln,
            abs: self.abs + o.abs,
            sign: self.sign + o.sign,
            min: self.min + o.min,
            max: self.max + o.max,
            select: self.select + o.select,
        }
    }
}

impl std::ops::AddAssign for OpCount {
    fn add_assign(&mut self, o: OpCount) {
        *self = *self + o;
    }
}

impl fmt::Display for OpCount {
    /// `"<total> ops (add 3, mul 5, ...)"`, listing only kinds that occur, in a fixed order.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let kinds = [
            ("add", self.add),
            ("sub", self.sub),
            ("mul", self.mul),
            ("div", self.div),
            ("neg", self.neg),
            ("sqrt", self.sqrt),
            ("sin", self.sin),
            ("cos", self.cos),
            ("exp", self.exp),
            ("ln", self.ln),
            ("abs", self.abs),
            ("sign", self.sign),
            ("min", self.min),
            ("max", self.max),
            ("select", self.select),
        ];
        write!(f, "{} ops (", self.total())?;
        let mut first = true;
        for (name, n) in kinds {
            if n > 0 {
                if !first {
                    write!(f, ", ")?;
                }
                write!(f, "{name} {n}")?;
                first = false;
            }
        }
        write!(f, ")")
    }
}

/// Why a program could not be scheduled, or why [`Program::validate`] rejected one.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum IrError {
    /// Input number `index` of the list given to [`Program::schedule`] is not a variable.
    NotAVariable {
        /// Position in the input list.
        index: usize,
    },
    /// The same variable (or input name) was listed twice as an input.
    DuplicateInput(String),
    /// An output depends on this variable, which is not among the inputs.
    UnboundVariable(String),
    /// Two outputs have this name.
    DuplicateOutput(String),
    /// Instruction `instr` reads a slot that is not defined before it.
    InvalidOperand {
        /// The offending instruction.
        instr: usize,
    },
    /// Instruction `instr` reads an input index past the end of `inputs`.
    InputOutOfRange {
        /// The offending instruction.
        instr: usize,
    },
    /// The output with this name names a slot that does not exist.
    OutputOutOfRange(String),
    /// Slot `slot` is never used by a later instruction or an output.
    UnusedSlot {
        /// The unused slot.
        slot: usize,
    },
}

impl fmt::Display for IrError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            IrError::NotAVariable { index } => write!(f, "input {index} is not a variable"),
            IrError::DuplicateInput(n) => write!(f, "input `{n}` is listed twice"),
            IrError::UnboundVariable(n) => {
                write!(
                    f,
                    "an output depends on variable `{n}`, which is not an input"
                )
            }
            IrError::DuplicateOutput(n) => write!(f, "two outputs are named `{n}`"),
            IrError::InvalidOperand { instr } => {
                write!(f, "instruction {instr} reads a slot not defined before it")
            }
            IrError::InputOutOfRange { instr } => {
                write!(f, "instruction {instr} reads an input that does not exist")
            }
            IrError::OutputOutOfRange(n) => write!(f, "output `{n}` names a missing slot"),
            IrError::UnusedSlot { slot } => write!(f, "slot {slot} is never used"),
        }
    }
}

impl std::error::Error for IrError {}

/// Which optional peephole rules [`Program::schedule_with`] applies. Both change results
/// only by rounding; [`Default`] enables both.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ScheduleOptions {
    /// Rewrite `a·(1/b)` as `a/b`.
    pub fuse_reciprocal_mul: bool,
    /// Replace two or more divisions by the same denominator `b` by one reciprocal `1/b`
    /// and multiplications.
    pub share_reciprocals: bool,
}

impl Default for ScheduleOptions {
    fn default() -> Self {
        Self {
            fuse_reciprocal_mul: true,
            share_reciprocals: true,
        }
    }
}

impl ScheduleOptions {
    /// No value-changing rewrite: [`Program::eval`] then equals graph evaluation bit for bit.
    pub const EXACT: Self = Self {
        fuse_reciprocal_mul: false,
        share_reciprocals: false,
    };
}

/// A straight-line SSA program: see the [module docs](self).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Program {
    /// Input names in calling order; [`Instr::Input`] indexes into this list. Inputs that
    /// no output uses still appear here (they are part of the signature) but have no
    /// instruction.
    pub inputs: Vec<String>,
    /// The instructions; instruction `i` defines [`Slot`] `i`.
    pub instrs: Vec<Instr>,
    /// Named results in the order requested. Several outputs may share a slot.
    pub outputs: Vec<(String, Slot)>,
}

impl Program {
    /// Schedules `outputs` (name, expression) over the variables `inputs` (in calling
    /// order, named by their variable names) with the default peephole rules.
    pub fn schedule<S: AsRef<str>>(
        graph: &Graph,
        inputs: &[Expr],
        outputs: &[(S, Expr)],
    ) -> Result<Program, IrError> {
        Self::schedule_with(graph, inputs, outputs, ScheduleOptions::default())
    }

    /// [`Self::schedule`] with explicit peephole options.
    pub fn schedule_with<S: AsRef<str>>(
        graph: &Graph,
        inputs: &[Expr],
        outputs: &[(S, Expr)],
        options: ScheduleOptions,
    ) -> Result<Program, IrError> {
        lower::schedule(graph, inputs, outputs, options)
    }

    /// Operation count by kind (constants and inputs are free).
    pub fn op_count(&self) -> OpCount {
        let mut c = OpCount::default();
        for i in &self.instrs {
            match i {
                Instr::Const(_) | Instr::Input(_) => {}
                Instr::Add(..) => c.add += 1,
                Instr::Sub(..) => c.sub += 1,
                Instr::Mul(..) => c.mul += 1,
                Instr::Div(..) => c.div += 1,
                Instr::Neg(_) => c.neg += 1,
                Instr::Sqrt(_) => c.sqrt += 1,
                Instr::Sin(_) => c.sin += 1,
                Instr::Cos(_) => c.cos += 1,
                Instr::Exp(_) => c.exp += 1,
                Instr::Ln(_) => c.ln += 1,
                Instr::Abs(_) => c.abs += 1,
                Instr::Sign(_) => c.sign += 1,
                Instr::Min(..) => c.min += 1,
                Instr::Max(..) => c.max += 1,
                Instr::Select { .. } => c.select += 1,
            }
        }
        c
    }

    /// Interprets the program: `inputs[i]` is the value of input `i` (a missing one reads
    /// as NaN); returns the outputs in order.
    pub fn eval(&self, inputs: &[f64]) -> Vec<f64> {
        let mut v: Vec<f64> = Vec::with_capacity(self.instrs.len());
        for instr in &self.instrs {
            let s = |x: Slot| v.get(x.index()).copied().unwrap_or(f64::NAN);
            let r = match *instr {
                Instr::Const(c) => c,
                Instr::Input(i) => inputs.get(i).copied().unwrap_or(f64::NAN),
                Instr::Add(a, b) => s(a) + s(b),
                Instr::Sub(a, b) => s(a) - s(b),
                Instr::Mul(a, b) => s(a) * s(b),
                Instr::Div(a, b) => s(a) / s(b),
                Instr::Neg(a) => -s(a),
                Instr::Sqrt(a) => s(a).sqrt(),
                Instr::Sin(a) => s(a).sin(),
                Instr::Cos(a) => s(a).cos(),
                Instr::Exp(a) => s(a).exp(),
                Instr::Ln(a) => s(a).ln(),
                Instr::Abs(a) => s(a).abs(),
                Instr::Sign(a) => sign(s(a)),
                Instr::Min(a, b) => s(a).min(s(b)),
                Instr::Max(a, b) => s(a).max(s(b)),
                Instr::Select {
                    cond,
                    then,
                    otherwise,
                } => {
                    if s(cond) > 0.0 {
                        s(then)
                    } else {
                        s(otherwise)
                    }
                }
            };
            v.push(r);
        }
        self.outputs
            .iter()
            .map(|(_, s)| v.get(s.index()).copied().unwrap_or(f64::NAN))
            .collect()
    }

    /// Checks the invariants that [`Self::schedule`] guarantees: SSA order (operands
    /// defined earlier), input indices in range, output slots in range, distinct output
    /// names, and no unused slot.
    pub fn validate(&self) -> Result<(), IrError> {
        let mut used = vec![false; self.instrs.len()];
        for (i, instr) in self.instrs.iter().enumerate() {
            if let Instr::Input(k) = instr
                && *k >= self.inputs.len()
            {
                return Err(IrError::InputOutOfRange { instr: i });
            }
            for s in instr.operands() {
                if s.index() >= i {
                    return Err(IrError::InvalidOperand { instr: i });
                }
                used[s.index()] = true;
            }
        }
        let mut names = std::collections::HashSet::new();
        for (name, s) in &self.outputs {
            if !names.insert(name.as_str()) {
                return Err(IrError::DuplicateOutput(name.clone()));
            }
            match used.get_mut(s.index()) {
                Some(u) => *u = true,
                None => return Err(IrError::OutputOutOfRange(name.clone())),
            }
        }
        match used.iter().position(|u| !u) {
            Some(slot) => Err(IrError::UnusedSlot { slot }),
            None => Ok(()),
        }
    }

    /// The program without instructions that no output needs (order kept, slots
    /// renumbered). A scheduled program is already free of them, so for it this is the
    /// identity; it is for programs assembled or edited by hand.
    pub fn dead_code_eliminated(&self) -> Program {
        let n = self.instrs.len();
        let mut live = vec![false; n];
        for (_, s) in &self.outputs {
            if let Some(l) = live.get_mut(s.index()) {
                *l = true;
            }
        }
        for i in (0..n).rev() {
            if live[i] {
                for s in self.instrs[i].operands() {
                    if let Some(l) = live.get_mut(s.index()) {
                        *l = true;
                    }
                }
            }
        }
        let mut new_index = vec![Slot(u32::MAX); n];
        let mut instrs = Vec::new();
        for i in 0..n {
            if live[i] {
                new_index[i] = Slot(instrs.len() as u32);
                instrs.push(
                    self.instrs[i].map_operands(|s| {
                        new_index.get(s.index()).copied().unwrap_or(Slot(u32::MAX))
                    }),
                );
            }
        }
        let outputs = self
            .outputs
            .iter()
            .map(|(name, s)| {
                (
                    name.clone(),
                    new_index.get(s.index()).copied().unwrap_or(Slot(u32::MAX)),
                )
            })
            .collect();
        Program {
            inputs: self.inputs.clone(),
            instrs,
            outputs,
        }
    }
}

impl fmt::Display for Program {
    /// A readable listing: `t<i> = ...` per instruction, then `out <name> = t<i>`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "inputs: {}", self.inputs.join(", "))?;
        for (i, instr) in self.instrs.iter().enumerate() {
            write!(f, "t{i} = ")?;
            match *instr {
                Instr::Const(c) => writeln!(f, "{c:?}")?,
                Instr::Input(k) => {
                    let name = self.inputs.get(k).map(String::as_str).unwrap_or("?");
                    writeln!(f, "input {k} ({name})")?
                }
                Instr::Add(a, b) => writeln!(f, "t{} + t{}", a.0, b.0)?,
                Instr::Sub(a, b) => writeln!(f, "t{} - t{}", a.0, b.0)?,
                Instr::Mul(a, b) => writeln!(f, "t{} * t{}", a.0, b.0)?,
                Instr::Div(a, b) => writeln!(f, "t{} / t{}", a.0, b.0)?,
                Instr::Neg(a) => writeln!(f, "-t{}", a.0)?,
                Instr::Sqrt(a) => writeln!(f, "sqrt(t{})", a.0)?,
                Instr::Sin(a) => writeln!(f, "sin(t{})", a.0)?,
                Instr::Cos(a) => writeln!(f, "cos(t{})", a.0)?,
                Instr::Exp(a) => writeln!(f, "exp(t{})", a.0)?,
                Instr::Ln(a) => writeln!(f, "ln(t{})", a.0)?,
                Instr::Abs(a) => writeln!(f, "abs(t{})", a.0)?,
                Instr::Sign(a) => writeln!(f, "sign(t{})", a.0)?,
                Instr::Min(a, b) => writeln!(f, "min(t{}, t{})", a.0, b.0)?,
                Instr::Max(a, b) => writeln!(f, "max(t{}, t{})", a.0, b.0)?,
                Instr::Select {
                    cond,
                    then,
                    otherwise,
                } => writeln!(f, "select(t{} > 0, t{}, t{})", cond.0, then.0, otherwise.0)?,
            }
        }
        for (name, s) in &self.outputs {
            writeln!(f, "out {name} = t{}", s.0)?;
        }
        Ok(())
    }
}
