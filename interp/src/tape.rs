//! A straight-line program in a form the interpreter runs quickly: [`Tape`].
//!
//! A tape is the generator's IR (`taut_modelgen::ir::Program`) with names stripped and
//! operands as indices: instruction `i` defines value `i`; operands name earlier values.
//! [`Tape::eval`] computes every instruction in order with exactly the operations the
//! generated Rust performs (`taut_core::math` and `taut_core::scalar`, IEEE `+ − × ÷`
//! without contraction), so an interpreted function returns the compiled function's bits.

use core::fmt;

use taut_core::{math, scalar};

/// One instruction. Operands are indices of earlier instructions' values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Op {
    /// A literal.
    Const(f64),
    /// Input number `i` of the tape.
    Input(u32),
    /// `a + b`.
    Add(u32, u32),
    /// `a − b`.
    Sub(u32, u32),
    /// `a · b`.
    Mul(u32, u32),
    /// `a / b`.
    Div(u32, u32),
    /// `−a`.
    Neg(u32),
    /// [`math::sqrt`].
    Sqrt(u32),
    /// [`math::sin`].
    Sin(u32),
    /// [`math::cos`].
    Cos(u32),
    /// [`math::exp`].
    Exp(u32),
    /// [`math::ln`].
    Ln(u32),
    /// [`scalar::abs`].
    Abs(u32),
    /// [`scalar::sign`].
    Sign(u32),
    /// [`scalar::min`].
    Min(u32, u32),
    /// [`scalar::max`].
    Max(u32, u32),
    /// [`scalar::select`]`(cond, then, otherwise)`.
    Select(u32, u32, u32),
}

impl Op {
    /// The operand indices, in order.
    fn operands(&self) -> ([u32; 3], usize) {
        match *self {
            Op::Const(_) | Op::Input(_) => ([0; 3], 0),
            Op::Neg(a)
            | Op::Sqrt(a)
            | Op::Sin(a)
            | Op::Cos(a)
            | Op::Exp(a)
            | Op::Ln(a)
            | Op::Abs(a)
            | Op::Sign(a) => ([a, 0, 0], 1),
            Op::Add(a, b)
            | Op::Sub(a, b)
            | Op::Mul(a, b)
            | Op::Div(a, b)
            | Op::Min(a, b)
            | Op::Max(a, b) => ([a, b, 0], 2),
            Op::Select(c, a, b) => ([c, a, b], 3),
        }
    }
}

/// Why a tape cannot be run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum TapeError {
    /// Instruction `instr` reads a value not defined before it.
    Operand {
        /// The tape.
        tape: String,
        /// The instruction.
        instr: usize,
    },
    /// Instruction `instr` reads an input the tape does not have.
    Input {
        /// The tape.
        tape: String,
        /// The instruction.
        instr: usize,
    },
    /// An output names a value the tape does not define.
    Output {
        /// The tape.
        tape: String,
        /// The output's position.
        output: usize,
    },
}

impl fmt::Display for TapeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TapeError::Operand { tape, instr } => {
                write!(f, "{tape}: instruction {instr} reads a later value")
            }
            TapeError::Input { tape, instr } => {
                write!(f, "{tape}: instruction {instr} reads a missing input")
            }
            TapeError::Output { tape, output } => {
                write!(f, "{tape}: output {output} names no instruction")
            }
        }
    }
}

impl std::error::Error for TapeError {}

/// A validated straight-line function: `inputs` scalars in, `outputs` scalars out.
///
/// Construct with [`Tape::new`], which checks every index, so [`Tape::eval`] never reads
/// out of bounds and never panics.
#[derive(Clone, Debug, PartialEq)]
pub struct Tape {
    name: String,
    inputs: usize,
    ops: Vec<Op>,
    outputs: Vec<u32>,
}

impl Tape {
    /// A tape called `name` (for messages) reading `inputs` scalars; `ops[i]` defines value
    /// `i`; `outputs` lists the values returned, in order.
    pub fn new(
        name: &str,
        inputs: usize,
        ops: Vec<Op>,
        outputs: Vec<u32>,
    ) -> Result<Tape, TapeError> {
        for (i, op) in ops.iter().enumerate() {
            if let Op::Input(k) = op
                && *k as usize >= inputs
            {
                return Err(TapeError::Input {
                    tape: name.into(),
                    instr: i,
                });
            }
            let (operands, count) = op.operands();
            if operands[..count].iter().any(|&a| a as usize >= i) {
                return Err(TapeError::Operand {
                    tape: name.into(),
                    instr: i,
                });
            }
        }
        if let Some(output) = outputs.iter().position(|&s| s as usize >= ops.len()) {
            return Err(TapeError::Output {
                tape: name.into(),
                output,
            });
        }
        Ok(Tape {
            name: name.into(),
            inputs,
            ops,
            outputs,
        })
    }

    /// The function's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Number of input scalars.
    pub fn inputs(&self) -> usize {
        self.inputs
    }

    /// Number of output scalars.
    pub fn outputs(&self) -> usize {
        self.outputs.len()
    }

    /// Number of instructions (the length of the scratch buffer [`Tape::eval`] needs).
    pub fn len(&self) -> usize {
        self.ops.len()
    }

    /// Whether the tape has no instruction.
    pub fn is_empty(&self) -> bool {
        self.ops.is_empty()
    }

    /// Runs the tape: `input` holds the inputs (a missing one reads as NaN), `values` is
    /// scratch space (grown to [`Tape::len`] on the first call, then reused: no allocation
    /// afterwards), and the outputs are written to `out` (extra outputs are dropped,
    /// missing ones leave `out` as it was).
    pub fn eval(&self, input: &[f64], values: &mut Vec<f64>, out: &mut [f64]) {
        if values.len() < self.ops.len() {
            values.resize(self.ops.len(), 0.0);
        }
        let v = &mut values[..self.ops.len()];
        for i in 0..v.len() {
            // Every operand index is below `i` (checked in `new`), so these reads are in
            // bounds; `get` keeps the interpreter panic-free regardless.
            let g = |v: &[f64], a: u32| v.get(a as usize).copied().unwrap_or(f64::NAN);
            let r = match self.ops[i] {
                Op::Const(c) => c,
                Op::Input(k) => input.get(k as usize).copied().unwrap_or(f64::NAN),
                Op::Add(a, b) => g(v, a) + g(v, b),
                Op::Sub(a, b) => g(v, a) - g(v, b),
                Op::Mul(a, b) => g(v, a) * g(v, b),
                Op::Div(a, b) => g(v, a) / g(v, b),
                Op::Neg(a) => -g(v, a),
                Op::Sqrt(a) => math::sqrt(g(v, a)),
                Op::Sin(a) => math::sin(g(v, a)),
                Op::Cos(a) => math::cos(g(v, a)),
                Op::Exp(a) => math::exp(g(v, a)),
                Op::Ln(a) => math::ln(g(v, a)),
                Op::Abs(a) => scalar::abs(g(v, a)),
                Op::Sign(a) => scalar::sign(g(v, a)),
                Op::Min(a, b) => scalar::min(g(v, a), g(v, b)),
                Op::Max(a, b) => scalar::max(g(v, a), g(v, b)),
                Op::Select(c, a, b) => scalar::select(g(v, c), g(v, a), g(v, b)),
            };
            v[i] = r;
        }
        for (o, &s) in out.iter_mut().zip(&self.outputs) {
            *o = v.get(s as usize).copied().unwrap_or(f64::NAN);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn evaluates_in_order_and_rejects_bad_indices() {
        // (x + y) · x, and sqrt of it.
        let ops = vec![
            Op::Input(0),
            Op::Input(1),
            Op::Add(0, 1),
            Op::Mul(2, 0),
            Op::Sqrt(3),
        ];
        let tape = Tape::new("t", 2, ops.clone(), vec![3, 4]).unwrap();
        let mut values = Vec::new();
        let mut out = [0.0; 2];
        tape.eval(&[3.0, 1.0], &mut values, &mut out);
        assert_eq!(out, [12.0, 12f64.sqrt()]);
        assert!(matches!(
            Tape::new("t", 1, ops.clone(), vec![3]),
            Err(TapeError::Input { instr: 1, .. })
        ));
        assert!(matches!(
            Tape::new("t", 2, vec![Op::Add(0, 1)], vec![0]),
            Err(TapeError::Operand { instr: 0, .. })
        ));
        assert!(matches!(
            Tape::new("t", 2, ops, vec![5]),
            Err(TapeError::Output { output: 0, .. })
        ));
    }

    #[test]
    fn missing_inputs_read_as_nan() {
        let tape = Tape::new("t", 1, vec![Op::Input(0)], vec![0]).unwrap();
        let mut out = [0.0];
        tape.eval(&[], &mut Vec::new(), &mut out);
        assert!(out[0].is_nan());
    }
}
