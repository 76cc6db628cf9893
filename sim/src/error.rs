//! What can go wrong in the simulator, named the way a user can act on it.

use std::fmt;
use std::path::PathBuf;
use taut_runtime::error::RunError;

/// A trajectory that cannot be built or that the robot cannot follow.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TrajectoryError {
    /// A parameter is out of its range.
    #[error("trajectory.{field}: {message}")]
    Parameter {
        /// The parameter's name (`radius`, `period`, …).
        field: &'static str,
        /// What is wrong.
        message: String,
    },
    /// A waypoint is wrong (1-based row among the waypoints).
    #[error("waypoint {row}: {message}")]
    Waypoint {
        /// 1-based index of the waypoint.
        row: usize,
        /// What is wrong.
        message: String,
    },
    /// A waypoint file cannot be read or parsed.
    #[error("{}: {}{message}", file.display(), if *line > 0 { format!("line {line}: ") } else { String::new() })]
    File {
        /// The file.
        file: PathBuf,
        /// 1-based line of the CSV the error is on (0: not about one line).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The pre-motion check would take more samples than its budget allows.
    #[error(
        "the pre-motion workspace check needs more than {limit} samples (the trajectory is \
         too long or too fast for its check step of {step} s)"
    )]
    CheckBudget {
        /// The check step asked for (s).
        step: f64,
        /// The sample limit.
        limit: usize,
    },
    /// The trajectory leaves the wrench-feasible set.
    #[error(
        "the trajectory leaves the wrench-feasible set at t = {time:.3} s, pose {}: {reason} \
         (u in [{}, {}] N)",
        PoseDisplay(pose), limits.0, limits.1
    )]
    Infeasible {
        /// First sampled time where it fails (s).
        time: f64,
        /// The desired pose there (m, rad).
        pose: [f64; 6],
        /// The force limits `(u_min, u_max)` checked (N).
        limits: (f64, f64),
        /// Why (a cable force, a zero-length cable, the frame).
        reason: String,
    },
}

/// A full pose in mm and degrees.
pub struct PoseDisplay<'a>(pub &'a [f64; 6]);

impl fmt::Display for PoseDisplay<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let p = self.0;
        write!(
            f,
            "x = {:.1} mm, y = {:.1} mm, z = {:.1} mm, α = {:.2}°, β = {:.2}°, γ = {:.2}°",
            p[0] * 1e3,
            p[1] * 1e3,
            p[2] * 1e3,
            p[3].to_degrees(),
            p[4].to_degrees(),
            p[5].to_degrees()
        )
    }
}

/// A scenario file that is wrong: which file, where, which field, what.
///
/// Displays as `file:line:column: field: message` (the form of a description error),
/// or `file: field: message` when the place is unknown (`line` 0: a file that cannot be
/// read, a check that is not about one value).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub struct ScenarioError {
    /// The scenario file (or the waypoint CSV the error is in).
    pub file: PathBuf,
    /// 1-based line of the offending value (or of the table that lacks it); 0 if unknown.
    pub line: usize,
    /// 1-based column (characters); 0 if unknown.
    pub column: usize,
    /// Field path (`trajectory.radius`, `disturbance[0].force.x`, `plant.step`); for a
    /// TOML syntax error the field guessed from the text around it, maybe empty.
    pub field: String,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if self.line > 0 {
            write!(f, ":{}:{}", self.line, self.column.max(1))?;
        }
        f.write_str(": ")?;
        if !self.field.is_empty() {
            write!(f, "{}: ", self.field)?;
        }
        f.write_str(&self.message)
    }
}

/// The plant cannot be set up.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlantError {
    /// No cable forces in the limits hold the body at rest at the initial pose.
    #[error(
        "no cable forces in [{u_min}, {u_max}] N hold the body at rest at the initial pose \
         {}",
        PoseDisplay(pose)
    )]
    InitialPoseInfeasible {
        /// The initial pose.
        pose: [f64; 6],
        /// Lower force limit (N).
        u_min: f64,
        /// Upper force limit (N).
        u_max: f64,
    },
    /// An option is out of range.
    #[error("plant.{field}: {message}")]
    Option {
        /// The option's name.
        field: &'static str,
        /// What is wrong.
        message: String,
    },
}

/// A closed-loop run that could not be done.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The scenario file is wrong.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The plant cannot be set up.
    #[error("{}: {source}", file.display())]
    Plant {
        /// The scenario file.
        file: PathBuf,
        /// What is wrong.
        source: PlantError,
    },
    /// The trajectory is not followable (typically: it leaves the wrench-feasible set).
    #[error("{}: {source}", file.display())]
    Trajectory {
        /// The scenario file.
        file: PathBuf,
        /// What is wrong.
        source: TrajectoryError,
    },
    /// The controller, its parameters or its dimensions, or writing a log (the errors the
    /// real-time loop's side shares: [`RunError`]).
    #[error(transparent)]
    Run(#[from] RunError),
    /// A supervised run (a scenario with injected faults) could not start: the
    /// supervisor's configuration or the run's length.
    #[error("{}: the supervised run: {message}", file.display())]
    Supervised {
        /// The scenario file.
        file: PathBuf,
        /// Why.
        message: String,
    },
    /// The plant state stopped being finite.
    #[error("the plant diverged (non-finite state) at t = {time:.4} s")]
    Diverged {
        /// Simulation time (s).
        time: f64,
    },
}

impl From<taut_runtime::controllers::ControllerError> for SimError {
    fn from(e: taut_runtime::controllers::ControllerError) -> Self {
        SimError::Run(e.into())
    }
}
