//! # taut-interp
//!
//! Any robot's controller without a rebuild: the generator's straight-line programs as
//! [`Tape`]s ([`tape`]), one robot's set of them with its defaults
//! ([`ControllerProgram`], [`program`]), and the controller that runs them
//! ([`Interpreted`], [`controller`]) — the generated `Controller`'s cycle, bit for bit.
//!
//! The programs are built by `taut_modelgen::interpreted::controller_program` from a
//! description in milliseconds; this crate depends on `taut-core` alone, so the runtime
//! runs interpreted controllers without linking the symbolic engine.

pub mod controller;
pub mod dispatch;
pub mod program;
pub mod tape;

pub use controller::Interpreted;
pub use dispatch::{AnyController, Erased, SUPPORTED, supports, visit};
pub use program::{ControllerProgram, Defaults, ProgramError, Tapes};
pub use tape::{Op, Tape, TapeError};
