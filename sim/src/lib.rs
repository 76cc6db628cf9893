//! # taut-sim
//!
//! The closed-loop **simulator** of the paper's experiments, and the simulated world the
//! real-time loop of taut-runtime runs against in a dry run.
//!
//! - [`plant`]: the simulated robot (reference-model rigid body, elastic cables with slack,
//!   speed-mode winches, encoder quantisation, noisy load cells, disturbances, mismatch,
//!   injected hardware faults);
//! - [`trajectory`]: C³ trajectories (circle, rectangle, CSV waypoints) and their check
//!   against the wrench-feasible workspace (the pre-motion check, also before a run on
//!   hardware);
//! - [`scenario`]: scenario files (TOML) naming robot, trajectory, limits, disturbance,
//!   faults and plant options; a scenario is also the [`Plan`](taut_runtime::Plan) of a
//!   run of the real-time loop ([`Scenario::plan`]);
//! - [`sim`]: the closed loop and the paper's metrics (Tables II–V);
//! - [`sim_io`]: the simulated plant as an [`Io`](taut_runtime::io::Io) backend, and
//!   [`dry_run`]: the real-time loop and the supervisor over it on a simulated clock;
//! - [`sweep`]: Monte-Carlo robustness sweeps of plant model error over the closed loop.
//!
//! Main entry point: [`run_scenario`] (a scenario file → [`SimResult`]), then
//! [`write_csv`] for the log. It depends on taut-runtime (the `Io` contract, the runner,
//! the log types), never the other way; never on the symbolic engine nor on generated
//! code: the plant uses the numeric reference model of `taut-model`.

#![warn(missing_docs)]

pub mod dry_run;
pub mod error;
pub mod plant;
pub mod reaction;
pub mod scenario;
pub mod sim;
pub mod sim_io;
pub mod sweep;
pub mod trajectory;

pub use error::{PlantError, ScenarioError, SimError, TrajectoryError};
pub use scenario::Scenario;
pub use sim::{run, run_scenario};
pub use sim_io::SimIo;
pub use taut_runtime::log::{
    CoordinateError, Events, Log, Metrics, SimResult, Supervision, write_csv,
};
