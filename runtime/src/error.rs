//! What can go wrong in a run of the real-time loop (on the simulated plant or on
//! hardware) before or around its cycles, named the way a user can act on it.

use crate::ethercat::BusError;
use crate::supervisor::ConfigError;
use std::path::PathBuf;

/// A run that could not be started, or a log that could not be written.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// No controller can run the robot (no current compiled one and no interpreter, or a
    /// hardware run without a current compiled one).
    #[error(transparent)]
    Controller(#[from] crate::controllers::ControllerError),
    /// The generated controller and the description disagree on the dimensions.
    #[error(
        "robot `{robot}`: the generated controller has n = {n}, m = {m}, the description \
         n = {n_description}, m = {m_description} (regenerate)"
    )]
    Dimensions {
        /// The robot.
        robot: String,
        /// n of the controller.
        n: usize,
        /// m of the controller.
        m: usize,
        /// n of the description.
        n_description: usize,
        /// m of the description.
        m_description: usize,
    },
    /// The controller's parameters after the scenario's overrides are out of range
    /// ([`taut_core::control::Params::validate`]).
    #[error(
        "the controller's parameters after the scenario's [controller] and [limits] \
         overrides: {source}"
    )]
    Params {
        /// The field and the rule.
        source: taut_core::control::ParamsError,
    },
    /// The supervisor refuses its configuration.
    #[error(transparent)]
    Supervisor(#[from] ConfigError),
    /// The supervisor cannot watch a run with these force limits (its default
    /// configuration is derived from them and refused): an input error.
    #[error(
        "the supervisor cannot watch this run with u in [{u_min}, {u_max}] N ({source}): its \
         slack check needs u_min > 0 — give the scenario's [limits] a positive u_min, run it \
         in the robust mode ([controller] mode = \"robust\": its slack floor is the \
         supervisor's least tension then), or run it unsupervised with `taut sim`"
    )]
    Limits {
        /// The run's u_min (N).
        u_min: f64,
        /// The run's u_max (N).
        u_max: f64,
        /// What the supervisor refused.
        source: ConfigError,
    },
    /// The EtherCAT bus could not be brought up.
    #[error(transparent)]
    Bus(#[from] BusError),
    /// The duration is not a positive finite number.
    #[error("duration = {0} s must be positive and finite")]
    Duration(f64),
    /// The run's log would not fit in [`crate::runner::MAX_LOG_BYTES`].
    #[error(
        "duration = {duration} s: the run's log (reserved before the first cycle) would \
         exceed 2 GiB; at most about {max:.0} s per run"
    )]
    TooLong {
        /// The duration asked for (s).
        duration: f64,
        /// About the longest that fits (s).
        max: f64,
    },
    /// Writing a log failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
}
