//! # taut-runtime
//!
//! Runs a generated controller. For now: the closed-loop **simulator** of the paper's
//! experiments.
//!
//! - [`plant`]: the simulated robot (reference-model rigid body, elastic cables with slack,
//!   speed-mode winches, encoder quantisation, noisy load cells, disturbances, mismatch);
//! - [`trajectory`]: C³ trajectories (circle, rectangle, CSV waypoints) and their check
//!   against the wrench-feasible workspace;
//! - [`scenario`]: scenario files (TOML) naming robot, trajectory, limits, disturbance and
//!   plant options;
//! - [`sim`]: the closed loop, its log, events and the paper's metrics (Tables II–V).
//! - [`sweep`]: Monte-Carlo robustness sweeps of plant model error over the closed loop.
//!
//! Main entry point: [`run_scenario`] (a scenario file → [`SimResult`]), then
//! [`write_csv`] for the log. It never depends on the symbolic engine; the plant uses the
//! numeric reference model of `taut-model`, never generated code.

#![warn(missing_docs)]

mod body;
pub mod controllers;
pub mod error;
pub mod ethercat;
pub mod io;
pub mod plant;
pub mod runner;
pub mod scenario;
pub mod sensing;
pub mod sim;
pub mod supervisor;
pub mod sweep;
pub mod trajectory;

pub use error::{PlantError, ScenarioError, SimError, TrajectoryError};
pub use scenario::Scenario;
pub use sim::{Events, Log, Metrics, SimResult, Supervision, run, run_scenario, write_csv};
