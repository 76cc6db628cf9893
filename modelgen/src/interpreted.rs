//! The interpreter's view of a robot: [`controller_program`] derives a description's
//! functions exactly as `taut-gen` does ([`crate::derive::robot_code`]) and hands them to
//! [`taut_interp`] as tapes, checked against the interpreter's calling convention
//! ([`taut_interp::program::SIGNATURES`]): the same programs the Rust and Structured Text
//! emitters print, so the interpreted controller computes the compiled one's bits.

use std::fmt;

use taut_core::control::{Law, Mode, ObserverInput};
use taut_interp::program::{self, Dim, Signature};
use taut_interp::{ControllerProgram, Defaults, Op, ProgramError, Tape, Tapes};
use taut_model::Robot;

use crate::codegen::{ControllerDefaults, Function, RobotCode, Shape};
use crate::emit::rust::FK_ITERATIONS;
use crate::ir::{Instr, IrError};

/// Why a description has no interpreted controller.
#[derive(Debug)]
pub enum InterpretError {
    /// Derivation failed.
    Derive(IrError),
    /// A derived function is missing or its signature is not the interpreter's.
    Signature {
        /// The function.
        function: &'static str,
        /// What differs.
        detail: String,
    },
    /// The controller defaults lack a value.
    Default(&'static str),
    /// The program could not be assembled.
    Program(ProgramError),
}

impl fmt::Display for InterpretError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            InterpretError::Derive(e) => write!(f, "derivation failed: {e}"),
            InterpretError::Signature { function, detail } => {
                write!(
                    f,
                    "generated `{function}` does not match the interpreter: {detail}"
                )
            }
            InterpretError::Default(name) => write!(f, "no controller default `{name}`"),
            InterpretError::Program(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for InterpretError {}

impl From<ProgramError> for InterpretError {
    fn from(e: ProgramError) -> Self {
        InterpretError::Program(e)
    }
}

/// The interpreted controller's program for `robot` (a validated description).
pub fn controller_program(robot: &Robot) -> Result<ControllerProgram, InterpretError> {
    let code = crate::derive::robot_code(robot, "").map_err(InterpretError::Derive)?;
    program_from_code(&code)
}

/// [`controller_program`] from already derived code.
pub fn program_from_code(code: &RobotCode) -> Result<ControllerProgram, InterpretError> {
    let (n, m) = (code.n, code.m);
    let tape = |sig: &Signature| -> Result<Tape, InterpretError> {
        let f = code
            .functions
            .iter()
            .find(|f| f.name == sig.name)
            .ok_or_else(|| InterpretError::Signature {
                function: sig.name,
                detail: "not derived".into(),
            })?;
        check_signature(f, sig, n, m)?;
        to_tape(f).map_err(|detail| InterpretError::Signature {
            function: sig.name,
            detail,
        })
    };
    let redundancy_one = if m == n + 1 {
        Some((
            tape(&program::REDISTRIBUTE_CLOSED_FORM)?,
            tape(&program::REDISTRIBUTE)?,
        ))
    } else {
        None
    };
    let tapes = Tapes {
        plausibility: tape(&program::PLAUSIBILITY)?,
        fk_step: tape(&program::FK_STEP)?,
        velocity: tape(&program::VELOCITY)?,
        jacobian: tape(&program::JACOBIAN)?,
        gravity: tape(&program::GRAVITY)?,
        cable_rates: tape(&program::CABLE_RATES)?,
        drive: tape(&program::DRIVE)?,
        law_integral: tape(&program::LAW_INTEGRAL)?,
        law_terminal: tape(&program::LAW_TERMINAL)?,
        law_compliant: tape(&program::LAW_COMPLIANT)?,
        redundancy_one,
    };
    let controller = code
        .controller
        .as_ref()
        .ok_or(InterpretError::Default("controller"))?;
    let weights = code
        .vector_constants
        .iter()
        .find(|(name, _, _)| name == "redistribution_weights")
        .map(|(_, v, _)| v.clone())
        .ok_or(InterpretError::Default("redistribution_weights"))?;
    let defaults = defaults(code, controller)?;
    Ok(ControllerProgram::new(
        &code.robot,
        n,
        m,
        code.source_hash,
        FK_ITERATIONS,
        weights,
        defaults,
        tapes,
    )?)
}

/// The description's defaults, from the same values the emitter prints into `defaults`.
fn defaults(code: &RobotCode, c: &ControllerDefaults) -> Result<Defaults, InterpretError> {
    let constant = |name: &'static str| -> Result<f64, InterpretError> {
        code.constants
            .iter()
            .find(|(k, _, _)| k == name)
            .map(|(_, v, _)| *v)
            .ok_or(InterpretError::Default(name))
    };
    let scalar = |name: &'static str| -> Result<f64, InterpretError> {
        c.scalars
            .iter()
            .find(|(k, _, _)| k == name)
            .map(|(_, v, _)| *v)
            .ok_or(InterpretError::Default(name))
    };
    let vector = |name: &'static str| -> Result<Vec<f64>, InterpretError> {
        c.vectors
            .iter()
            .find(|(k, _, _)| k == name)
            .map(|(_, v, _)| v.clone())
            .ok_or(InterpretError::Default(name))
    };
    Ok(Defaults {
        mode: if c.robust { Mode::Robust } else { Mode::Paper },
        paper_law: if c.integral_law {
            Law::Integral
        } else {
            Law::Terminal
        },
        robust_observer: if c.robust_observer_measured {
            ObserverInput::Measured
        } else {
            ObserverInput::Commanded
        },
        robust_slack_floor: c.robust_slack_floor,
        home: c.home.clone(),
        period: constant("period")?,
        u_min: constant("u_min")?,
        u_max: constant("u_max")?,
        alpha: vector("alpha")?,
        beta: vector("beta")?,
        alpha_bar: vector("alpha_bar")?,
        beta_bar: vector("beta_bar")?,
        beta1: vector("beta1")?,
        beta2: vector("beta2")?,
        rho_bar: vector("rho_bar")?,
        k1: vector("k1")?,
        k2: vector("k2")?,
        stiffness: vector("stiffness")?,
        damping_ratio: vector("damping_ratio")?,
        bandwidth: vector("bandwidth")?,
        gamma1: scalar("gamma1")?,
        gamma2: scalar("gamma2")?,
        rho: scalar("rho")?,
        unit: scalar("unit")?,
        force_kp: scalar("force_kp")?,
        force_ki: scalar("force_ki")?,
        max_cable_speed: scalar("max_cable_speed")?,
    })
}

/// Whether `shape` is the interpreter's `dim` for this robot.
fn same_shape(shape: Shape, dim: Dim, n: usize, m: usize) -> bool {
    match dim {
        Dim::Scalar => shape == Shape::Scalar,
        Dim::N => shape == Shape::Vector(n),
        Dim::M => shape == Shape::Vector(m),
        Dim::MxN => shape == Shape::Matrix(m, n),
    }
}

/// The derived function's arguments (names, shapes, order) and result shapes must be the
/// interpreter's calling convention.
fn check_signature(
    f: &Function,
    sig: &Signature,
    n: usize,
    m: usize,
) -> Result<(), InterpretError> {
    let err = |detail: String| InterpretError::Signature {
        function: sig.name,
        detail,
    };
    let args: Vec<&str> = f.args.iter().map(|a| a.name.as_str()).collect();
    let expected: Vec<&str> = sig.args.iter().map(|(name, _)| *name).collect();
    if args != expected {
        return Err(err(format!(
            "arguments ({}), expected ({})",
            args.join(", "),
            expected.join(", ")
        )));
    }
    if let Some((a, _)) = f
        .args
        .iter()
        .zip(sig.args)
        .find(|(a, (_, d))| !same_shape(a.shape, *d, n, m))
    {
        return Err(err(format!(
            "argument `{}` has shape {:?}",
            a.name, a.shape
        )));
    }
    if f.results.len() != sig.results.len()
        || f.results
            .iter()
            .zip(sig.results)
            .any(|(r, d)| !same_shape(r.shape, *d, n, m))
    {
        return Err(err("result shapes differ".into()));
    }
    Ok(())
}

/// The function's program as a tape (its inputs are its arguments' scalars in order): the
/// generated Rust function's bits, without compiling it (the ST tests check every robot's
/// blocks against these).
pub fn to_tape(f: &Function) -> Result<Tape, String> {
    let index = |s: crate::ir::Slot| s.0;
    let ops = f
        .program
        .instrs
        .iter()
        .map(|instr| match *instr {
            Instr::Const(c) => Op::Const(c),
            Instr::Input(i) => Op::Input(i as u32),
            Instr::Add(a, b) => Op::Add(index(a), index(b)),
            Instr::Sub(a, b) => Op::Sub(index(a), index(b)),
            Instr::Mul(a, b) => Op::Mul(index(a), index(b)),
            Instr::Div(a, b) => Op::Div(index(a), index(b)),
            Instr::Neg(a) => Op::Neg(index(a)),
            Instr::Sqrt(a) => Op::Sqrt(index(a)),
            Instr::Sin(a) => Op::Sin(index(a)),
            Instr::Cos(a) => Op::Cos(index(a)),
            Instr::Exp(a) => Op::Exp(index(a)),
            Instr::Ln(a) => Op::Ln(index(a)),
            Instr::Abs(a) => Op::Abs(index(a)),
            Instr::Sign(a) => Op::Sign(index(a)),
            Instr::Min(a, b) => Op::Min(index(a), index(b)),
            Instr::Max(a, b) => Op::Max(index(a), index(b)),
            Instr::Select {
                cond,
                then,
                otherwise,
            } => Op::Select(index(cond), index(then), index(otherwise)),
        })
        .collect();
    let outputs = f.program.outputs.iter().map(|(_, s)| index(*s)).collect();
    Tape::new(&f.name, f.program.inputs.len(), ops, outputs).map_err(|e| e.to_string())
}
