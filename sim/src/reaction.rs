//! The supervisor's reaction to an injected fault ([`Reaction`], taut-runtime's
//! measurement on a run's log), with the fault's occurrence and broken cable from the
//! fault's kind.

use crate::plant::faults::{Fault, FaultKind};
use taut_runtime::runner::RunResult;
pub use taut_runtime::runner::reaction::Reaction;

/// The reaction of `result` to `fault` (a fault of its scenario; a cable it breaks is
/// left out of the tension extremes after the start). `None` when the run has no
/// simulated truth or ended before the fault started.
///
/// The fault occurred, for the latency, one period before its start for a sensor or the
/// loop (its first faulty report is at the start), at the start itself for the plant and
/// the drives (they change from the start on, the first report to show it is one period
/// later).
pub fn of(result: &RunResult, fault: &Fault) -> Option<Reaction> {
    let occurred = match fault.kind {
        FaultKind::CableBreak | FaultKind::DriveSign | FaultKind::DriveStall => fault.start,
        _ => fault.start - result.period,
    };
    let broken = if fault.kind == FaultKind::CableBreak {
        fault.cable
    } else {
        None
    };
    Reaction::after(result, fault.start, occurred, broken)
}

/// Where the body's box (the description's `size`, centred on the body origin) went over
/// a run, against the anchors' box extended down to the floor
/// ([`taut_model::robot::Robot::workspace_box`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxExtent {
    /// How far a corner went past the anchors' box sideways, in x or y (m; negative:
    /// it stayed inside by that much). On a frame whose posts carry the anchors, past
    /// the posts.
    pub past_sides: f64,
    /// How far a corner went below the anchors' box, the lowest anchors or the floor
    /// (m; negative: above).
    pub below_bottom: f64,
    /// How fast the lowest corner was falling when it first reached that level (m/s; 0
    /// if it never did): a landing's speed on a frame whose bottom is there.
    pub landing_speed: f64,
}

/// The [`BoxExtent`] of the true poses in `log`, a run of `robot`.
pub fn box_extent(robot: &taut_model::robot::Robot, log: &taut_runtime::log::Log) -> BoxExtent {
    let (lo, hi) = robot.workspace_box();
    let corners = robot.body_corners();
    let mut extent = BoxExtent {
        past_sides: f64::NEG_INFINITY,
        below_bottom: f64::NEG_INFINITY,
        landing_speed: 0.0,
    };
    let mut last_bottom = f64::INFINITY;
    for k in 0..log.len() {
        let pose = robot.pose(log.pose_at(k));
        let r = taut_model::pose::rotation([pose[3], pose[4], pose[5]]);
        let mut bottom = f64::INFINITY;
        for corner in &corners {
            let p = r * corner;
            let (x, y, z) = (pose[0] + p.x, pose[1] + p.y, pose[2] + p.z);
            let side = (lo[0] - x).max(x - hi[0]);
            // A planar robot's box has no extent to check along y.
            let side = if robot.dof.active().contains(&1) {
                side.max((lo[1] - y).max(y - hi[1]))
            } else {
                side
            };
            extent.past_sides = extent.past_sides.max(side);
            extent.below_bottom = extent.below_bottom.max(lo[2] - z);
            bottom = bottom.min(z);
        }
        if k > 0 && last_bottom >= lo[2] && bottom < lo[2] {
            let dt = log.time[k] - log.time[k - 1];
            if dt > 0.0 {
                extent.landing_speed = extent.landing_speed.max((last_bottom - bottom) / dt);
            }
        }
        last_bottom = bottom;
    }
    extent
}
