//! # taut-core
//!
//! The contract between generated code and the rest of taut: scalar helpers that generated
//! code calls and the degree-of-freedom selection shared by the generator, the reference
//! model and the runtime. `#![no_std]` and allocation-free, so generated controllers can
//! depend on it alone.
//!
//! The `Controller` trait and the measurement/command types arrive with the controller
//! issue; this crate starts with what the foundation needs.
#![no_std]
#![forbid(unsafe_code)]

pub mod control;
pub mod dof;
pub mod math;
pub mod model;
pub mod redistribution;
pub mod scalar;

pub use dof::Dof;
