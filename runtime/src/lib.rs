//! # taut-runtime
//!
//! What runs on the robot, and the contract the simulator plugs into:
//!
//! - [`io`]: the [`Io`](io::Io) contract between the control loop and the world
//!   (measurements, bus health, commands, the drives' and load cells' units);
//! - [`runner`]: the cyclic real-time loop of a generated controller and the safety
//!   [`supervisor`] over any [`Io`](io::Io) backend, along a [`Plan`] (a reference
//!   trajectory, [`ReferenceSource`], and how to measure it), and the run on hardware;
//! - [`ethercat`]: the ethercrab backend (EPOS4 drives, EK1100, EL3356 load cells);
//! - [`controllers`]: which controller runs a robot (compiled when current, else
//!   interpreted) and the parameters a run overrides ([`controllers::ControllerOverrides`]);
//! - [`log`]: what a run records (the per-cycle [`Log`], the paper's [`Metrics`]), in the
//!   same form for the simulator and the real-time loop;
//! - [`body`], [`sensing`]: the allocation-free rigid-body model (the plausibility checks,
//!   and taut-sim's plant) and the stretch compensation of the encoder lengths.
//!
//! The simulated plant, trajectories, scenarios, the simulated [`Io`](io::Io) and the
//! closed loop are in taut-sim, which depends on this crate (never the other way). It never
//! depends on the symbolic engine nor on generated code (the binary installs the compiled
//! controllers: [`controllers::set_compiled`]).

#![warn(missing_docs)]

pub mod body;
pub mod controllers;
pub mod error;
pub mod ethercat;
pub mod io;
pub mod log;
pub mod reference;
pub mod runner;
pub mod sensing;
pub mod supervisor;

pub use error::RunError;
pub use log::{Events, Log, Metrics, SimResult, Supervision, write_csv};
pub use reference::{Plan, ReferenceSource, TrajectoryPoint};
