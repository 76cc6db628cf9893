//! Desired trajectories, smooth to the jerk (law B needs `x⃛_d`), and their check against
//! the wrench-feasible workspace.
//!
//! A [`Trajectory`] is a chain of segments over the full pose `(x, y, z, α, β, γ)` (m, rad);
//! [`Trajectory::sample`] gives pose, velocity, acceleration and jerk at any time, and
//! [`TrajectoryPoint::restrict`] picks the robot's active coordinates. Every segment
//! starts and ends at rest (velocity, acceleration and jerk zero) unless it joins a
//! septic Hermite neighbour with matching end derivatives, so the chain is C³:
//!
//! - **hold**: stand still at a pose;
//! - **line**: from one pose to another with the 7th-order smoothstep
//!   `S(s) = 35s⁴ − 84s⁵ + 70s⁶ − 20s⁷` (first three derivatives zero at both ends);
//! - **circle**: an arc traversed with a phase whose rate ramps up from zero with the same
//!   smoothstep, cruises at `2π/period`, and ramps back down, so the circle starts and ends
//!   at rest ([`circle`]);
//! - **septic Hermite** pieces through CSV waypoints ([`waypoints`]).
//!
//! The rectangle ([`rectangle`]) is a chain of lines stopping at each corner: every
//! derivative is continuous (zero at the corners) at the price of stopping there, which is
//! also how a plotter draws a sharp corner.
//!
//! [`check_feasible`] refuses a trajectory whose wrench `M ẍ_d + C ẋ_d + G` leaves the
//! wrench-feasible set for `[u_min, u_max]`, naming the first time and pose where it does.

use crate::error::TrajectoryError;
use nalgebra::DVector;
use std::f64::consts::TAU;
use std::path::Path;
use taut_model::kinematics::{cable_states, jacobian};
use taut_model::robot::{Limits, Robot};
use taut_model::{dynamics, workspace};

pub use taut_runtime::reference::TrajectoryPoint;

/// 7th-order smoothstep and its first three derivatives at `s ∈ [0, 1]` (clamped).
pub fn smoothstep7(s: f64) -> [f64; 4] {
    if s <= 0.0 {
        return [0.0; 4];
    }
    if s >= 1.0 {
        return [1.0, 0.0, 0.0, 0.0];
    }
    let s2 = s * s;
    let s3 = s2 * s;
    let s4 = s3 * s;
    [
        s4 * (35.0 + s * (-84.0 + s * (70.0 - 20.0 * s))),
        s3 * (140.0 + s * (-420.0 + s * (420.0 - 140.0 * s))),
        s2 * (420.0 + s * (-1680.0 + s * (2100.0 - 840.0 * s))),
        s * (840.0 + s * (-5040.0 + s * (8400.0 - 4200.0 * s))),
    ]
}

/// `∫₀ˢ S(σ) dσ = 7s⁵ − 14s⁶ + 10s⁷ − 2.5s⁸` (½ at s = 1): the phase during a ramp.
fn smoothstep7_integral(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    let s5 = s.powi(5);
    s5 * (7.0 + s * (-14.0 + s * (10.0 - 2.5 * s)))
}

/// Phase φ(τ) of a circle, with the rate ramped up and down by the smoothstep.
#[derive(Clone, Copy, Debug, PartialEq)]
struct PhaseProfile {
    /// Cruise rate Ω (rad/s).
    rate: f64,
    /// Ramp time T_r (s), at each end.
    ramp: f64,
    /// Total time (s): cruise + 2 T_r.
    total: f64,
    /// Total phase Φ (rad).
    phase: f64,
}

impl PhaseProfile {
    /// φ, φ̇, φ̈, φ⃛ at τ (time since the segment started).
    fn at(&self, tau: f64) -> [f64; 4] {
        let (w, tr) = (self.rate, self.ramp);
        if tau <= 0.0 {
            return [0.0; 4];
        }
        if tau >= self.total {
            return [self.phase, 0.0, 0.0, 0.0];
        }
        if tau < tr {
            let s = tau / tr;
            let d = smoothstep7(s);
            [
                w * tr * smoothstep7_integral(s),
                w * d[0],
                w * d[1] / tr,
                w * d[2] / (tr * tr),
            ]
        } else if tau > self.total - tr {
            let s = (self.total - tau) / tr;
            let d = smoothstep7(s);
            [
                self.phase - w * tr * smoothstep7_integral(s),
                w * d[0],
                -w * d[1] / tr,
                w * d[2] / (tr * tr),
            ]
        } else {
            [w * tr / 2.0 + w * (tau - tr), w, 0.0, 0.0]
        }
    }
}

/// A septic polynomial in the normalised time `s = (t − t0)/h` per pose coordinate.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Septic {
    /// Coefficients `c_0 … c_7` of `s^k`, per coordinate.
    coefficients: [[f64; 8]; 6],
    /// Duration h (s).
    duration: f64,
}

impl Septic {
    /// The septic Hermite piece from `a` to `b` over `h` seconds: positions and the first
    /// three derivatives (per second) match at both ends.
    fn hermite(a: &TrajectoryPoint, b: &TrajectoryPoint, h: f64) -> Self {
        let mut coefficients = [[0.0; 8]; 6];
        for (k, c) in coefficients.iter_mut().enumerate() {
            c[0] = a.pose[k];
            c[1] = h * a.velocity[k];
            c[2] = h * h * a.acceleration[k] / 2.0;
            c[3] = h * h * h * a.jerk[k] / 6.0;
            // What the cubic part leaves for the end conditions at s = 1.
            let r0 = b.pose[k] - (c[0] + c[1] + c[2] + c[3]);
            let r1 = h * b.velocity[k] - (c[1] + 2.0 * c[2] + 3.0 * c[3]);
            let r2 = h * h * b.acceleration[k] - (2.0 * c[2] + 6.0 * c[3]);
            let r3 = h * h * h * b.jerk[k] - 6.0 * c[3];
            // Inverse of the 4 × 4 system for c_4 … c_7 (rows: value, 1st, 2nd, 3rd
            // derivative at s = 1).
            c[4] = 35.0 * r0 - 15.0 * r1 + 2.5 * r2 - r3 / 6.0;
            c[5] = -84.0 * r0 + 39.0 * r1 - 7.0 * r2 + r3 / 2.0;
            c[6] = 70.0 * r0 - 34.0 * r1 + 6.5 * r2 - r3 / 2.0;
            c[7] = -20.0 * r0 + 10.0 * r1 - 2.0 * r2 + r3 / 6.0;
        }
        Septic {
            coefficients,
            duration: h,
        }
    }

    fn at(&self, tau: f64) -> TrajectoryPoint {
        let h = self.duration;
        let s = (tau / h).clamp(0.0, 1.0);
        let mut p = TrajectoryPoint::default();
        for (k, c) in self.coefficients.iter().enumerate() {
            let (mut v0, mut v1, mut v2, mut v3) = (0.0, 0.0, 0.0, 0.0);
            for i in (0..8).rev() {
                let fi = i as f64;
                v0 = v0 * s + c[i];
                if i >= 1 {
                    v1 = v1 * s + fi * c[i];
                }
                if i >= 2 {
                    v2 = v2 * s + fi * (fi - 1.0) * c[i];
                }
                if i >= 3 {
                    v3 = v3 * s + fi * (fi - 1.0) * (fi - 2.0) * c[i];
                }
            }
            // Horner from the top down to i = r gives Σ_{i≥r} c_i i!/(i−r)! s^(i−r),
            // the r-th derivative in s.
            p.pose[k] = v0;
            p.velocity[k] = v1 / h;
            p.acceleration[k] = v2 / (h * h);
            p.jerk[k] = v3 / (h * h * h);
        }
        p
    }
}

/// One piece of a [`Trajectory`].
#[derive(Clone, Debug, PartialEq)]
enum Shape {
    /// At rest at a pose.
    Hold([f64; 6]),
    /// Smoothstep line between two poses.
    Line { from: [f64; 6], to: [f64; 6] },
    /// Arc of a circle: `centre + R (cos(φ0 + φ) e1 + sin(φ0 + φ) e2)` in the plane of the
    /// coordinates `axes`; the other coordinates stay at `centre`.
    Circle {
        centre: [f64; 6],
        radius: f64,
        axes: (usize, usize),
        start_angle: f64,
        phase: PhaseProfile,
    },
    /// Septic Hermite piece.
    Septic(Box<Septic>),
}

#[derive(Clone, Debug, PartialEq)]
struct Segment {
    start: f64,
    duration: f64,
    shape: Shape,
}

impl Segment {
    fn at(&self, t: f64) -> TrajectoryPoint {
        let tau = (t - self.start).clamp(0.0, self.duration);
        match &self.shape {
            Shape::Hold(pose) => TrajectoryPoint::at_rest(*pose),
            Shape::Line { from, to } => {
                let h = self.duration;
                let d = smoothstep7(tau / h);
                let mut p = TrajectoryPoint::default();
                for k in 0..6 {
                    let delta = to[k] - from[k];
                    p.pose[k] = from[k] + delta * d[0];
                    p.velocity[k] = delta * d[1] / h;
                    p.acceleration[k] = delta * d[2] / (h * h);
                    p.jerk[k] = delta * d[3] / (h * h * h);
                }
                p
            }
            Shape::Circle {
                centre,
                radius,
                axes,
                start_angle,
                phase,
            } => {
                let [phi, w, wd, wdd] = phase.at(tau);
                let (s, c) = (start_angle + phi).sin_cos();
                // u = (cos, sin), u⊥ = (−sin, cos); u̇ = φ̇ u⊥, u̇⊥ = −φ̇ u.
                let along = |a: f64, b: f64| (radius * a, radius * b);
                let mut p = TrajectoryPoint::at_rest(*centre);
                let (e1, e2) = *axes;
                let pos = along(c, s);
                let vel = along(-s * w, c * w);
                // a = R (φ̈ u⊥ − φ̇² u)
                let acc = along(-s * wd - c * w * w, c * wd - s * w * w);
                // j = R ((φ⃛ − φ̇³) u⊥ − 3 φ̇ φ̈ u)
                let k1 = wdd - w * w * w;
                let k2 = 3.0 * w * wd;
                let jerk = along(-s * k1 - c * k2, c * k1 - s * k2);
                p.pose[e1] += pos.0;
                p.pose[e2] += pos.1;
                p.velocity[e1] = vel.0;
                p.velocity[e2] = vel.1;
                p.acceleration[e1] = acc.0;
                p.acceleration[e2] = acc.1;
                p.jerk[e1] = jerk.0;
                p.jerk[e2] = jerk.1;
                p
            }
            Shape::Septic(poly) => poly.at(tau),
        }
    }

    fn end(&self) -> f64 {
        self.start + self.duration
    }
}

/// A desired trajectory over the full pose: a chain of C³-joined segments, at rest at its
/// last pose after it ends.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    segments: Vec<Segment>,
    /// What it is, for reports (`"circle r = 35.0 mm, period 8.0 s, 2 turns"`).
    pub description: String,
}

impl taut_runtime::reference::ReferenceSource for Trajectory {
    fn sample(&self, t: f64) -> TrajectoryPoint {
        Trajectory::sample(self, t)
    }

    fn description(&self) -> &str {
        &self.description
    }
}

impl Trajectory {
    /// Standing still at `pose` for ever.
    pub fn hold(pose: [f64; 6]) -> Self {
        Trajectory {
            segments: vec![Segment {
                start: 0.0,
                duration: 0.0,
                shape: Shape::Hold(pose),
            }],
            description: "hold".to_string(),
        }
    }

    /// The time the last segment ends (s); after it the trajectory rests.
    pub fn end_time(&self) -> f64 {
        self.segments.last().map_or(0.0, Segment::end)
    }

    /// Pose, velocity, acceleration and jerk at time `t` (s). Before 0 it is the first
    /// pose, after [`Self::end_time`] the last, at rest.
    pub fn sample(&self, t: f64) -> TrajectoryPoint {
        // Binary search (segments are in time order): a waypoint file of 10⁶ rows is
        // sampled in O(log n) per call, so a whole run stays linear in its length.
        let i = self
            .segments
            .partition_point(|s| s.start <= t)
            .saturating_sub(1);
        self.segments[i].at(t)
    }

    /// Number of segments (a waypoint trajectory has one per waypoint).
    pub fn segment_count(&self) -> usize {
        self.segments.len()
    }

    /// The times where one segment ends and the next starts, in order (the waypoints'
    /// times for a waypoint trajectory): [`check_feasible`] samples every one.
    pub fn boundaries(&self) -> impl Iterator<Item = f64> + '_ {
        self.segments.iter().map(|s| s.start)
    }

    /// Appends a segment that starts where the chain ends.
    fn push(&mut self, duration: f64, shape: Shape) {
        let start = self.end_time();
        self.segments.push(Segment {
            start,
            duration,
            shape,
        });
    }

    /// The pose the chain currently ends at.
    fn last_pose(&self) -> [f64; 6] {
        let end = self.end_time();
        self.segments.last().map_or([0.0; 6], |s| s.at(end).pose)
    }

    /// Appends a hold of `duration` seconds at the current end pose.
    pub fn then_hold(mut self, duration: f64) -> Self {
        if duration > 0.0 {
            let pose = self.last_pose();
            self.push(duration, Shape::Hold(pose));
        }
        self
    }

    /// Appends a smoothstep line from the current end pose to `to` in `duration` seconds
    /// (nothing when `duration` is not positive or the poses are equal).
    pub fn then_line(mut self, to: [f64; 6], duration: f64) -> Self {
        let from = self.last_pose();
        if duration > 0.0 && from != to {
            self.push(duration, Shape::Line { from, to });
        }
        self
    }
}

/// Longest trajectory (s): 1 h. The scenario's duration has the same bound
/// (`scenario::MAX_DURATION`); a longer trajectory would only be checked, never run.
pub const MAX_TRAJECTORY_TIME: f64 = 3600.0;

/// Most turns of a circle.
pub const MAX_TURNS: f64 = 1e4;

/// Most laps of a rectangle.
pub const MAX_LAPS: u32 = 10_000;

/// Largest radius, width or height of a shape (m): the descriptions' frame bound.
pub const MAX_SHAPE_SIZE: f64 = 100.0;

/// Largest mean speed of a rectangle's sides (m/s): ten times any cable robot's.
pub const MAX_SHAPE_SPEED: f64 = 10.0;

/// Most rows (waypoints) of a waypoint CSV.
pub const MAX_WAYPOINTS: usize = 1_000_000;

/// Largest waypoint CSV, bytes (64 MiB: 10⁶ rows of seven numbers).
pub const MAX_CSV_BYTES: usize = 64 << 20;

/// Most samples of one pre-motion check ([`check_feasible`]) for a robot of 4 cables and
/// redundancy 1; checked before the run (scenario loading estimates it from the check
/// step) and while checking. Robots whose check needs a QP get fewer, in proportion to
/// [`workspace::sample_cost`] ([`check_sample_limit`]): about 10 s of checking at most.
pub const MAX_CHECK_SAMPLES: usize = 4_000_000;

/// The sample limit of the pre-motion check of `robot`: [`MAX_CHECK_SAMPLES`] × 4 /
/// [`workspace::sample_cost`] (4 for the paper's robot), at most [`MAX_CHECK_SAMPLES`].
pub fn check_sample_limit(robot: &Robot) -> usize {
    let limit = MAX_CHECK_SAMPLES as f64 * 4.0 / workspace::sample_cost(robot).max(1.0);
    (limit as usize).clamp(1000, MAX_CHECK_SAMPLES)
}

/// The pre-motion check's sampling bound on translation (m): between two samples the
/// desired position moves at most about this far (step ≤ δ/|v| and ≤ √(2δ/|a|)).
pub const CHECK_DISPLACEMENT: f64 = 1e-3;

/// The same bound on rotation (rad), about 0.06°.
pub const CHECK_ROTATION: f64 = 1e-3;

/// Fewest samples of the pre-motion check inside one segment (besides its ends): a
/// waypoint piece starts and ends at rest, its motion is all in between.
pub const CHECK_SAMPLES_PER_SEGMENT: f64 = 3.0;

/// The smallest step the check's speed bound may take (s); a trajectory fast enough to
/// need less meets [`MAX_CHECK_SAMPLES`] or its dynamics long before.
pub const CHECK_STEP_MIN: f64 = 1e-5;

fn at_most(name: &'static str, v: f64, max: f64, unit: &str) -> Result<(), TrajectoryError> {
    if v <= max {
        Ok(())
    } else {
        Err(TrajectoryError::Parameter {
            field: name,
            message: format!("{v} {unit} is more than the limit of {max} {unit}"),
        })
    }
}

/// The trajectory's end within [`MAX_TRAJECTORY_TIME`], named by `field`.
fn check_end(t: &Trajectory, field: &'static str) -> Result<(), TrajectoryError> {
    let end = t.end_time();
    if end.is_finite() && end <= MAX_TRAJECTORY_TIME {
        Ok(())
    } else {
        Err(TrajectoryError::Parameter {
            field,
            message: format!(
                "the trajectory would end at t = {end} s, after the limit of \
                 {MAX_TRAJECTORY_TIME} s"
            ),
        })
    }
}

/// Plane of a circle or rectangle: which two pose coordinates span it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Plane {
    /// x (first axis) and z (second axis, up): the paper's plane.
    Xz,
    /// x and y.
    Xy,
    /// y and z.
    Yz,
}

impl Plane {
    /// Indices of the two axes into the full pose.
    pub fn axes(self) -> (usize, usize) {
        match self {
            Plane::Xz => (0, 2),
            Plane::Xy => (0, 1),
            Plane::Yz => (1, 2),
        }
    }
}

/// Parameters of [`circle`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CircleSpec {
    /// Where the body starts (at rest): normally the home pose.
    pub start_pose: [f64; 6],
    /// Centre of the circle (full pose; the orientation is held).
    pub centre: [f64; 6],
    /// Radius (m).
    pub radius: f64,
    /// Period of one turn at cruise speed (s).
    pub period: f64,
    /// Number of turns (phase 2π · turns), > 0.
    pub turns: f64,
    /// Ramp time of the phase rate at each end (s); `turns · period ≥ ramp`.
    pub ramp: f64,
    /// Angle of the starting point on the circle, from the first axis towards the second
    /// (rad).
    pub start_angle: f64,
    /// Plane of the circle.
    pub plane: Plane,
    /// Rest at `start_pose` before anything moves (s).
    pub wait: f64,
    /// Duration of the smoothstep line from `start_pose` to the starting point (s).
    pub approach: f64,
}

/// A circle: wait at the start pose, move to the circle's starting point on a smoothstep
/// line, go round `turns` times (rate ramped up and down), then rest.
pub fn circle(spec: &CircleSpec) -> Result<Trajectory, TrajectoryError> {
    let positive = |name: &'static str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(TrajectoryError::Parameter {
                field: name,
                message: format!("must be positive and finite, got {v}"),
            })
        }
    };
    positive("radius", spec.radius)?;
    positive("period", spec.period)?;
    positive("turns", spec.turns)?;
    positive("ramp", spec.ramp)?;
    non_negative("wait", spec.wait)?;
    non_negative("approach", spec.approach)?;
    at_most("radius", spec.radius, MAX_SHAPE_SIZE, "m")?;
    at_most("turns", spec.turns, MAX_TURNS, "turns")?;
    for (name, v) in [
        ("period", spec.period),
        ("ramp", spec.ramp),
        ("wait", spec.wait),
        ("approach", spec.approach),
    ] {
        at_most(name, v, MAX_TRAJECTORY_TIME, "s")?;
    }
    if !spec.start_angle.is_finite() {
        return Err(TrajectoryError::Parameter {
            field: "start_angle",
            message: format!("must be finite, got {}", spec.start_angle),
        });
    }
    if spec.turns * spec.period < spec.ramp {
        return Err(TrajectoryError::Parameter {
            field: "ramp",
            message: format!(
                "the ramp ({} s) is longer than the turns take at cruise speed ({} s)",
                spec.ramp,
                spec.turns * spec.period
            ),
        });
    }
    let axes = spec.plane.axes();
    let mut first = spec.centre;
    first[axes.0] += spec.radius * spec.start_angle.cos();
    first[axes.1] += spec.radius * spec.start_angle.sin();
    if spec.approach == 0.0 && !close(&first, &spec.start_pose) {
        return Err(TrajectoryError::Parameter {
            field: "approach",
            message: "is 0 but the circle does not start at the start pose".to_string(),
        });
    }
    let rate = TAU / spec.period;
    let phase = PhaseProfile {
        rate,
        ramp: spec.ramp,
        total: spec.turns * spec.period + spec.ramp,
        phase: TAU * spec.turns,
    };
    let mut t = Trajectory::hold(spec.start_pose)
        .then_hold(spec.wait)
        .then_line(first, spec.approach);
    t.push(
        phase.total,
        Shape::Circle {
            centre: spec.centre,
            radius: spec.radius,
            axes,
            start_angle: spec.start_angle,
            phase,
        },
    );
    t.description = format!(
        "circle r = {:.1} mm, period {} s, {} turns, ramp {} s",
        spec.radius * 1e3,
        spec.period,
        spec.turns,
        spec.ramp
    );
    check_end(&t, "turns")?;
    Ok(t)
}

/// Parameters of [`rectangle`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RectangleSpec {
    /// Where the body starts (at rest): normally the home pose.
    pub start_pose: [f64; 6],
    /// Centre of the rectangle (full pose; the orientation is held).
    pub centre: [f64; 6],
    /// Side along the plane's first axis (m).
    pub width: f64,
    /// Side along the plane's second axis (m).
    pub height: f64,
    /// Mean speed along each side (m/s): a side of length L takes L / speed seconds.
    pub speed: f64,
    /// Number of laps.
    pub laps: u32,
    /// Plane of the rectangle.
    pub plane: Plane,
    /// Rest at `start_pose` before anything moves (s).
    pub wait: f64,
    /// Duration of the line from `start_pose` to the first corner (s).
    pub approach: f64,
    /// Rest at each corner (s), ≥ 0 (0: stop and go on at once, still C³).
    pub dwell: f64,
}

/// A rectangle: wait, go to the corner (+w/2, −h/2) from the centre, then `laps` laps
/// counter-clockwise (seen with the first axis right and the second up), each side a
/// smoothstep line that stops at the corner.
pub fn rectangle(spec: &RectangleSpec) -> Result<Trajectory, TrajectoryError> {
    for (name, v) in [
        ("width", spec.width),
        ("height", spec.height),
        ("speed", spec.speed),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(TrajectoryError::Parameter {
                field: name,
                message: format!("must be positive and finite, got {v}"),
            });
        }
    }
    if spec.laps == 0 {
        return Err(TrajectoryError::Parameter {
            field: "laps",
            message: "must be at least 1".to_string(),
        });
    }
    non_negative("wait", spec.wait)?;
    non_negative("approach", spec.approach)?;
    non_negative("dwell", spec.dwell)?;
    at_most("width", spec.width, MAX_SHAPE_SIZE, "m")?;
    at_most("height", spec.height, MAX_SHAPE_SIZE, "m")?;
    at_most("speed", spec.speed, MAX_SHAPE_SPEED, "m/s")?;
    if spec.laps > MAX_LAPS {
        return Err(TrajectoryError::Parameter {
            field: "laps",
            message: format!("{} laps is more than the limit of {MAX_LAPS}", spec.laps),
        });
    }
    for (name, v) in [
        ("wait", spec.wait),
        ("approach", spec.approach),
        ("dwell", spec.dwell),
    ] {
        at_most(name, v, MAX_TRAJECTORY_TIME, "s")?;
    }
    // The lap time bounds the whole before anything is built.
    let lap = 2.0 * (spec.width + spec.height) / spec.speed + 4.0 * spec.dwell;
    let total = f64::from(spec.laps) * lap + spec.wait + spec.approach;
    if total.is_nan() || total > MAX_TRAJECTORY_TIME {
        return Err(TrajectoryError::Parameter {
            field: "laps",
            message: format!(
                "{} laps of {lap:.3} s take longer than the limit of {MAX_TRAJECTORY_TIME} s",
                spec.laps
            ),
        });
    }
    let (a, b) = spec.plane.axes();
    let corner = |u: f64, v: f64| {
        let mut p = spec.centre;
        p[a] += u * spec.width / 2.0;
        p[b] += v * spec.height / 2.0;
        p
    };
    let corners = [
        corner(1.0, -1.0),
        corner(1.0, 1.0),
        corner(-1.0, 1.0),
        corner(-1.0, -1.0),
    ];
    if spec.approach == 0.0 && !close(&corners[0], &spec.start_pose) {
        return Err(TrajectoryError::Parameter {
            field: "approach",
            message: "is 0 but the rectangle does not start at the start pose".to_string(),
        });
    }
    let mut t = Trajectory::hold(spec.start_pose)
        .then_hold(spec.wait)
        .then_line(corners[0], spec.approach);
    for _ in 0..spec.laps {
        for k in 1..=4 {
            let to = corners[k % 4];
            let length = if k % 2 == 1 { spec.height } else { spec.width };
            t = t.then_line(to, length / spec.speed).then_hold(spec.dwell);
        }
    }
    t.description = format!(
        "rectangle {:.1} × {:.1} mm, mean speed {} mm/s, {} laps",
        spec.width * 1e3,
        spec.height * 1e3,
        spec.speed * 1e3,
        spec.laps
    );
    Ok(t)
}

/// Pose coordinate names in CSV headers, in full-pose order.
pub const POSE_NAMES: [&str; 6] = ["x", "y", "z", "alpha", "beta", "gamma"];

/// Units of a waypoint file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WaypointUnits {
    /// Metres per length unit of the file (1 for m, 1e-3 for mm).
    pub length: f64,
    /// Radians per angle unit (1 for rad, π/180 for degrees).
    pub angle: f64,
}

/// A trajectory through waypoints `(t, pose)` by septic Hermite pieces.
///
/// At each interior waypoint the velocity is the central difference of its neighbours
/// (zero where the path turns back in that coordinate, so a coordinate never overshoots a
/// local extreme; zero at the first and last waypoint), acceleration and jerk are zero:
/// every piece matches its neighbours to the jerk, so the whole is C³. If the first time is
/// after 0, the body first moves from `start_pose` (at t = 0) to the first waypoint; if it
/// is 0 the first waypoint must be `start_pose` (within 1 µm / 1 µrad).
pub fn waypoints(
    start_pose: [f64; 6],
    points: &[(f64, [f64; 6])],
) -> Result<Trajectory, TrajectoryError> {
    if points.len() > MAX_WAYPOINTS {
        return Err(TrajectoryError::Parameter {
            field: "file",
            message: format!(
                "has {} waypoints, more than the limit of {MAX_WAYPOINTS}",
                points.len()
            ),
        });
    }
    let mut knots: Vec<(f64, [f64; 6])> = Vec::with_capacity(points.len() + 1);
    match points.first() {
        None => {
            return Err(TrajectoryError::Parameter {
                field: "file",
                message: "has no waypoints".to_string(),
            });
        }
        Some(&(t0, p0)) => {
            if t0 < 0.0 {
                return Err(TrajectoryError::Waypoint {
                    row: 1,
                    message: format!("time {t0} s is negative"),
                });
            }
            if t0 == 0.0 && !close(&p0, &start_pose) {
                return Err(TrajectoryError::Waypoint {
                    row: 1,
                    message: "starts at t = 0 away from the home pose: give it a later time \
                              so the body can get there"
                        .to_string(),
                });
            }
            if t0 > 0.0 {
                knots.push((0.0, start_pose));
            }
        }
    }
    for (row, &(t, p)) in points.iter().enumerate() {
        if let Some(&(tp, _)) = knots.last() {
            if t <= tp || t.is_nan() {
                return Err(TrajectoryError::Waypoint {
                    row: row + 1,
                    message: format!("time {t} s is not after the previous one ({tp} s)"),
                });
            }
        }
        if t.is_nan() || t > MAX_TRAJECTORY_TIME {
            return Err(TrajectoryError::Waypoint {
                row: row + 1,
                message: format!(
                    "time {t} s is after the limit of {MAX_TRAJECTORY_TIME} s for a trajectory"
                ),
            });
        }
        if let Some(k) = p
            .iter()
            .position(|v| v.abs().is_nan() || v.abs() > MAX_SHAPE_SIZE)
        {
            return Err(TrajectoryError::Waypoint {
                row: row + 1,
                message: format!(
                    "{} = {} is outside [-{MAX_SHAPE_SIZE}, {MAX_SHAPE_SIZE}] (m or rad)",
                    POSE_NAMES[k], p[k]
                ),
            });
        }
        knots.push((t, p));
    }
    let n = knots.len();
    let mut at_knots: Vec<TrajectoryPoint> = knots
        .iter()
        .map(|&(_, p)| TrajectoryPoint::at_rest(p))
        .collect();
    for i in 1..n.saturating_sub(1) {
        let (t0, p0) = knots[i - 1];
        let (_, p1) = knots[i];
        let (t2, p2) = knots[i + 1];
        for k in 0..6 {
            let (d0, d1) = (p1[k] - p0[k], p2[k] - p1[k]);
            at_knots[i].velocity[k] = if d0 * d1 > 0.0 {
                (p2[k] - p0[k]) / (t2 - t0)
            } else {
                0.0
            };
        }
    }
    let mut t = Trajectory::hold(knots[0].1);
    for i in 1..n {
        let h = knots[i].0 - knots[i - 1].0;
        t.push(
            h,
            Shape::Septic(Box::new(Septic::hermite(&at_knots[i - 1], &at_knots[i], h))),
        );
    }
    t.description = format!("{} waypoints", points.len());
    Ok(t)
}

/// Reads a waypoint CSV: a header naming `t` and some of `x, y, z, alpha, beta, gamma`,
/// then one row per waypoint (comma separated; `#` starts a comment line; a UTF-8 byte
/// order mark before the header is ignored). Coordinates the header does not name stay
/// at `start_pose`. At most [`MAX_CSV_BYTES`] bytes and [`MAX_WAYPOINTS`] rows; parsing
/// is one pass, linear in the file. Errors name the file and the line.
pub fn read_waypoints(
    path: &Path,
    start_pose: [f64; 6],
    units: WaypointUnits,
) -> Result<Trajectory, TrajectoryError> {
    let text = taut_model::description::read_limited(path, MAX_CSV_BYTES, "waypoint file")
        .map_err(|message| TrajectoryError::File {
            file: path.to_path_buf(),
            line: 0,
            message,
        })?;
    let file_error = |line: usize, message: String| TrajectoryError::File {
        file: path.to_path_buf(),
        line,
        message,
    };
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let (header_line, header) = lines
        .next()
        .ok_or_else(|| file_error(1, "is empty".to_string()))?;
    let mut columns: Vec<Option<usize>> = Vec::new(); // None: time
    let mut has_time = false;
    for name in header.split(',').map(str::trim) {
        if name == "t" || name == "time" {
            if has_time {
                return Err(file_error(header_line, "names the time twice".to_string()));
            }
            has_time = true;
            columns.push(None);
        } else if let Some(k) = POSE_NAMES.iter().position(|&p| p == name) {
            if columns.contains(&Some(k)) {
                return Err(file_error(header_line, format!("names `{name}` twice")));
            }
            columns.push(Some(k));
        } else {
            let shown: String = name.chars().take(40).collect();
            return Err(file_error(
                header_line,
                format!(
                    "unknown column `{}` (expected t, x, y, z, alpha, beta, gamma)",
                    shown.escape_debug()
                ),
            ));
        }
    }
    if !has_time {
        return Err(file_error(header_line, "has no `t` column".to_string()));
    }
    let mut points = Vec::new();
    // The CSV line of each waypoint, to name it in errors.
    let mut line_of = Vec::new();
    for (line, row) in lines {
        if points.len() == MAX_WAYPOINTS {
            return Err(file_error(
                line,
                format!("more than the limit of {MAX_WAYPOINTS} waypoints"),
            ));
        }
        let (mut time, mut pose) = (0.0, start_pose);
        let mut count = 0;
        for value in row.split(',').map(str::trim) {
            let Some(column) = columns.get(count) else {
                count += 1;
                continue;
            };
            count += 1;
            let v: f64 = value
                .parse()
                .ok()
                .filter(|v: &f64| v.is_finite())
                .ok_or_else(|| {
                    let shown: String = value.chars().take(40).collect();
                    file_error(
                        line,
                        format!("`{}` is not a finite number", shown.escape_debug()),
                    )
                })?;
            match column {
                None => time = v,
                Some(k) if *k < 3 => pose[*k] = v * units.length,
                Some(k) => pose[*k] = v * units.angle,
            }
        }
        if count != columns.len() {
            return Err(file_error(
                line,
                format!("has {count} values, the header {}", columns.len()),
            ));
        }
        points.push((time, pose));
        line_of.push(line);
    }
    waypoints(start_pose, &points).map_err(|e| match e {
        TrajectoryError::Waypoint { row, message } => TrajectoryError::File {
            file: path.to_path_buf(),
            line: line_of.get(row.wrapping_sub(1)).copied().unwrap_or(0),
            message: format!("waypoint {row}: {message}"),
        },
        other => other,
    })
}

fn non_negative(name: &'static str, v: f64) -> Result<(), TrajectoryError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(TrajectoryError::Parameter {
            field: name,
            message: format!("must be non-negative and finite, got {v}"),
        })
    }
}

fn close(a: &[f64; 6], b: &[f64; 6]) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-6)
}

/// Checks the trajectory against the wrench-feasible workspace of `robot` with forces in
/// `limits`, from 0 to its end, before anything moves.
///
/// Samples: every `step` seconds at most, every segment boundary (each waypoint of a
/// CSV, each corner of a rectangle) and [`CHECK_SAMPLES_PER_SEGMENT`] inside each
/// segment at least, the end, and more finely where the trajectory is
/// fast: the next sample comes after at most `δ/|v|` and `√(2δ/|a|)` with
/// δ = [`CHECK_DISPLACEMENT`] for the position and [`CHECK_ROTATION`] for the
/// orientation (never below [`CHECK_STEP_MIN`]), so the desired pose moves about 1 mm
/// or 1 mrad at most between two samples, whatever `step` says. More than
/// [`MAX_CHECK_SAMPLES`] samples is an error ([`TrajectoryError::CheckBudget`]): the
/// check is bounded in time.
///
/// At each sample the cables must all have positive length, the attachment points must lie
/// inside the workspace box (the anchors' bounding box down to the floor), and the wrench `w = M(x_d) ẍ_d + C(x_d, ẋ_d) ẋ_d + G`
/// (eq. 5 without disturbance) must be realisable by forces in `[u_min, u_max]`
/// ([`workspace::feasible_with_one_redundant_cable`]: exact for redundancy 1, the reference
/// QP otherwise). The error names the first time and pose that fail.
pub fn check_feasible(
    trajectory: &Trajectory,
    robot: &Robot,
    limits: Limits,
    step: f64,
) -> Result<(), TrajectoryError> {
    if !(step.is_finite() && step > 0.0) {
        return Err(TrajectoryError::Parameter {
            field: "check.step",
            message: format!("must be positive and finite, got {step}"),
        });
    }
    let end = trajectory.end_time();
    let boundaries: Vec<f64> = trajectory.boundaries().collect();
    let mut next_boundary = 0;
    let mut t = 0.0_f64;
    let mut samples = 0usize;
    let limit = check_sample_limit(robot);
    loop {
        let point = trajectory.sample(t);
        if let Err(reason) = feasible_at(robot, &point, limits) {
            return Err(TrajectoryError::Infeasible {
                time: t,
                pose: point.pose,
                limits: (limits.u_min, limits.u_max),
                reason,
            });
        }
        samples += 1;
        if t >= end {
            return Ok(());
        }
        if samples >= limit {
            return Err(TrajectoryError::CheckBudget { step, limit });
        }
        while next_boundary < boundaries.len() && boundaries[next_boundary] <= t {
            next_boundary += 1;
        }
        // The segment t lies in: at least CHECK_SAMPLES_PER_SEGMENT samples each (a
        // waypoint piece's knots are at rest; its motion is in between).
        let previous = next_boundary
            .checked_sub(1)
            .and_then(|i| boundaries.get(i))
            .copied()
            .unwrap_or(0.0);
        let following = boundaries.get(next_boundary).copied().unwrap_or(end);
        let mut h = check_step_at(&point, step);
        let length = following - previous;
        if length > 0.0 {
            h = h.min(length / CHECK_SAMPLES_PER_SEGMENT);
        }
        // Always forward, whatever the rounding.
        h = h.max(4.0 * f64::EPSILON * t.abs().max(1.0));
        t = (t + h).min(following).min(end);
    }
}

/// The step to the next check sample after `point`: `step`, shortened so that the pose
/// moves at most about [`CHECK_DISPLACEMENT`] / [`CHECK_ROTATION`] (from its speed and
/// acceleration), at least [`CHECK_STEP_MIN`].
fn check_step_at(point: &TrajectoryPoint, step: f64) -> f64 {
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let mut h = step;
    for (range, delta) in [(0..3, CHECK_DISPLACEMENT), (3..6, CHECK_ROTATION)] {
        let v = norm(&point.velocity[range.clone()]);
        let a = norm(&point.acceleration[range]);
        if v > 0.0 {
            h = h.min(delta / v);
        }
        if a > 0.0 {
            h = h.min((2.0 * delta / a).sqrt());
        }
    }
    if h.is_nan() {
        CHECK_STEP_MIN
    } else {
        h.max(CHECK_STEP_MIN)
    }
}

/// An estimate of the samples [`check_feasible`] takes for `trajectory` at `step`
/// before any is taken: one per step and per segment boundary (the speed bound may add
/// more; the check itself stops at [`MAX_CHECK_SAMPLES`]).
pub fn check_sample_estimate(trajectory: &Trajectory, step: f64) -> f64 {
    trajectory.end_time() / step
        + CHECK_SAMPLES_PER_SEGMENT * trajectory.segment_count() as f64
        + 1.0
}

/// Why the desired motion at `point` cannot be realised, if it cannot.
fn feasible_at(robot: &Robot, point: &TrajectoryPoint, limits: Limits) -> Result<(), String> {
    let states = cable_states(robot, &point.pose);
    if let Some(i) = states.iter().position(|s| s.length < 1e-6) {
        return Err(format!("cable {} has zero length", robot.cables[i].name));
    }
    let (lo, hi) = robot.workspace_box();
    for (s, c) in states.iter().zip(&robot.cables) {
        if (0..3)
            .any(|k| s.attachment_world[k] < lo[k] - 1e-12 || s.attachment_world[k] > hi[k] + 1e-12)
        {
            return Err(format!(
                "attachment of cable {} leaves the workspace box (the anchors' bounding box \
                 down to the floor)",
                c.name
            ));
        }
    }
    let active = robot.dof.active();
    let q: Vec<f64> = active.iter().map(|&k| point.pose[k]).collect();
    let qd: Vec<f64> = active.iter().map(|&k| point.velocity[k]).collect();
    let qdd = DVector::from_iterator(q.len(), active.iter().map(|&k| point.acceleration[k]));
    let w = dynamics::mass_matrix(robot, &q) * qdd
        + dynamics::coriolis(robot, &q, &qd) * DVector::from_column_slice(&qd)
        + dynamics::gravity(robot, &q);
    let j = jacobian(robot, &q);
    if workspace::feasible_with_one_redundant_cable(&j, &w, limits) {
        Ok(())
    } else {
        Err("the wrench M ẍ_d + C ẋ_d + G needs a cable force outside the limits".to_string())
    }
}
