//! taut-calib: self-calibration of a cable-driven parallel robot from its own sensors.
//!
//! After an anchor moved, the robot runs one short excitation tour ([`plan::plan`]) with
//! its old description; [`estimate::calibrate`] then finds the moved anchors and every
//! encoder's zero offset from the run's raw encoder lengths and load-cell forces
//! ([`log::SensorLog`]) by nonlinear least squares, with 1σ uncertainties and an
//! observability check that refuses what the data cannot determine; and
//! [`write::corrected_description`] writes the corrected description, comments kept.
//! `taut calibrate` is the command line over these; docs/calibration.md the method.

// Index loops are the clearest form of the small dense linear algebra here (rows, cables,
// coordinates indexing several arrays at once).
#![allow(clippy::needless_range_loop)]

pub mod estimate;
pub mod geometry;
pub mod log;
pub mod plan;
pub mod write;

pub use estimate::{CalibError, Calibration, EaEstimate, Frame, Options, calibrate};
pub use log::{LogError, SensorLog};
pub use plan::{Plan, PlanError, PlanOptions, plan};
