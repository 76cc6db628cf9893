//! What the runner follows: a reference trajectory over the full pose, sampled each cycle,
//! and the plan of a run (robot, force limits, duration, how to measure). The runtime
//! does not know where a trajectory comes from; taut-sim's scenarios and trajectories
//! (circle, rectangle, CSV waypoints) implement [`ReferenceSource`], for a dry run and for
//! a run on hardware alike.

use taut_model::robot::{Limits, Robot};

/// The desired motion at one instant, over the full pose `(x, y, z, α, β, γ)`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrajectoryPoint {
    /// Pose (m, rad).
    pub pose: [f64; 6],
    /// First time derivative.
    pub velocity: [f64; 6],
    /// Second time derivative.
    pub acceleration: [f64; 6],
    /// Third time derivative (jerk).
    pub jerk: [f64; 6],
}

impl TrajectoryPoint {
    /// At rest at `pose`.
    pub fn at_rest(pose: [f64; 6]) -> Self {
        TrajectoryPoint {
            pose,
            ..TrajectoryPoint::default()
        }
    }

    /// The active coordinates `active` (indices into the full pose) of pose, velocity,
    /// acceleration and jerk, as a controller reference `(x, ẋ, ẍ, x⃛)`.
    pub fn restrict<const N: usize>(
        &self,
        active: &[usize],
    ) -> ([f64; N], [f64; N], [f64; N], [f64; N]) {
        let pick = |v: &[f64; 6]| -> [f64; N] { core::array::from_fn(|k| v[active[k]]) };
        (
            pick(&self.pose),
            pick(&self.velocity),
            pick(&self.acceleration),
            pick(&self.jerk),
        )
    }
}

/// A reference trajectory the runner samples once per cycle.
pub trait ReferenceSource {
    /// The desired motion at trajectory time `t` (s, from the start of the motion).
    fn sample(&self, t: f64) -> TrajectoryPoint;

    /// The trajectory in words (for tables and logs).
    fn description(&self) -> &str;
}

/// What a run of the real-time loop follows and how it is measured.
#[derive(Clone, Copy)]
pub struct Plan<'a> {
    /// The run's name (a scenario's file stem), for tables and logs.
    pub name: &'a str,
    /// The robot description (the controller's model, the supervisor's plausibility
    /// model).
    pub robot: &'a Robot,
    /// Force limits of the supervisor's checks (N).
    pub limits: Limits,
    /// The reference trajectory.
    pub reference: &'a dyn ReferenceSource,
    /// Trajectory time to run (s) once the drives are enabled.
    pub duration: f64,
    /// Tracking errors are measured from this trajectory time on (s).
    pub metrics_from: f64,
    /// Correct the encoder lengths for cable stretch with the load cells
    /// ([`crate::sensing::StretchCompensation`]).
    pub stretch_compensation: bool,
}
