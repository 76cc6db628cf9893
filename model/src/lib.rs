//! # taut-model
//!
//! Robot descriptions and the numeric reference model.
//!
//! - [`load`] / [`from_str`] read a TOML description, convert its units to SI and validate
//!   it, returning a [`Robot`] or a [`DescriptionError`] that names file, line, column and
//!   field.
//! - [`kinematics`], [`dynamics`], [`fk`] and [`redistribution`] are the plain, runtime
//!   evaluated (nalgebra, dynamic sizes) twin of everything `taut-modelgen` generates: the
//!   reference the generated code is tested against, and the plant model of the simulator.
//!
//! Conventions (controller-math.md): pose `x = [p; θ]`, `R = Rz(γ)·Ry(β)·Rx(α)`, cable
//! vector `l_i = a_i − p − R·b_i`, `l̇ = J·ẋ`, dynamics `M ẍ + C ẋ + G + T_d = −Jᵀ u`.

pub mod capacity;
pub mod description;
pub mod dynamics;
pub mod error;
pub mod fk;
pub mod kinematics;
pub mod locate;
pub mod pose;
pub mod redistribution;
pub mod robot;
pub mod validate;
pub mod workspace;

pub use description::{from_str, load};
pub use error::DescriptionError;
pub use robot::{Cable, Compliance, Control, Drive, Gains, Law, LengthUnit, Limits, Mode, Robot};
