//! # taut-modelgen
//!
//! The generator: a small symbolic engine of our own ([`expr`]), symbolic derivation of
//! cable lengths, J, M, C and G for any description, common-subexpression elimination into
//! a straight-line SSA IR, and the emitters that print that IR as Rust (and, later,
//! Structured Text). See `docs/decisions/0001-symbolic-engine.md` for why the engine is ours.

pub mod codegen;
pub mod control;
pub mod derive;
pub mod emit;
pub mod expr;
pub mod interpreted;
pub mod ir;
pub mod solver;
pub mod symbolic;
