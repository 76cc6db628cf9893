//! Scenario files: which robot, which trajectory, which force limits, which disturbance,
//! which plant options, for how long.
//!
//! A scenario is a TOML file; unknown keys are errors, every error names
//! `file:line:column` and the field ([`ScenarioError`]). Every quantity is bounded, and
//! the run's memory and time are estimated and bounded before it starts
//! ([`Scenario::check_budget`]; the table of bounds is in docs/description-format.md,
//! "Scenarios and waypoint files"). All values are SI: m, rad, s, N (N·m for a moment). Paths are relative to the scenario file. The 16 files in `scenarios/`
//! (the paper's configurations 1 and 2 × circle and rectangle × scenarios 1–4) are the
//! examples; the keys:
//!
//! ```toml
//! description = "free text"                  # optional
//! robot = "../robots/paper-config1.toml"     # the description
//! duration = 24.0                            # s
//!
//! [limits]                                   # optional: the description's by default
//! u_min = 15.0                               # N, the controller's redistribution and the
//! u_max = 120.0                              # plant's initial pretension
//!
//! [trajectory]                               # shape = "circle" | "rectangle" | "waypoints" | "hold"
//! shape = "circle"
//! centre = { x = 0.0, z = 0.61 }             # optional (default: home); x y z alpha beta gamma
//! radius = 0.035                             # m
//! period = 8.0                               # s per turn at cruise speed
//! turns = 2.0
//! ramp = 1.0                                 # s, phase-rate ramp at each end
//! start_angle = 0.0                          # rad, optional
//! plane = "xz"                               # optional: "xz" | "xy" | "yz"
//! wait = 0.5                                 # s at rest at home first, optional
//! approach = 2.0                             # s, home → first point of the circle
//! # rectangle: centre, width, height (m), speed (m/s, mean per side), laps, plane, wait,
//! #            approach, dwell (s at each corner, optional)
//! # waypoints: file = "path.csv", length_unit = "m" | "mm", angle_unit = "rad" | "deg"
//! # hold:      no keys (stand at home)
//!
//! [[disturbance]]                            # any number; kind = "pulse" | "ramp" | "sinusoid" | "hand"
//! kind = "pulse"                             # smoothstep up over `rise`, hold, down over `rise`
//! start = 9.0                                # s
//! duration = 1.5                             # s, whole pulse
//! rise = 0.3                                 # s
//! force = { x = 20.0 }                       # external push on the body, N (N·m for angles)
//! # ramp:     start, duration (linear rise), force, end (optional: back to 0 at `end`)
//! # sinusoid: start, duration, force (amplitude), frequency (Hz), phase (rad, optional)
//! # hand:     start, duration, rise, stiffness (N/m), travel = { x = 0.01 } (m): a hand (or
//! #           an obstacle) that touches the body where its desired position is at `start`,
//! #           moves `travel` in and back out like a pulse, and pushes as a spring that only
//! #           pushes: stiffness · max(0, how far it is pressed in), through the centre of
//! #           mass. The push then depends on how much the body yields (compliance).
//!
//! [[fault]]                                  # any number: hardware faults injected into the
//! kind = "load_cell_gain"                    #   simulated plant (crate::plant::faults: every
//! start = 5.0                                #   kind, its value and duration); a scenario
//! cable = "2"                                #   with faults runs supervised in `taut sim`
//! value = 0.5                                # kind-dependent: factor, N, m or s
//! duration = 0.5                             # s, optional (default: the kind's)
//! ramp = 2.0                                 # s, optional: a gain or offset drifts in
//!
//! [plant]                                    # optional, defaults in PlantOptions
//! step = 1e-4                                # s
//! cable_damping = 5e-4                       # s
//! load_cell_noise = 0.05                     # N
//! load_cell_resolution = 0.01                # N
//! seed = 1
//! mass_scale = 1.0                           # model mismatch: mass and inertia
//! inertia_scale = 1.0                        # inertia only (× mass_scale)
//! anchor_offsets = [[0, 0, 0], ...]          # m, world frame, one per cable
//! attachment_offsets = [[0, 0, 0], ...]      # m, body frame, one per cable
//! cable_stiffness = 20000.0                  # N, the plant's EA (default: the description's)
//! load_cell_gain = 1.0                       # 1 = exact; or one per cable [1.0, 1.03, ...]
//! floor = true                               # the body lands on the description's [workspace] floor (default: false)
//! drive_time_constant_scale = 1.0            # factor on the drives' speed-loop τ
//! length_sensor = "encoder"                  # or "geometric", "geometric-quantised" (diagnosis)
//! encoder_zero = "plant"                     # or "description": zero to the description's spans
//!
//! [controller]                               # optional overrides of the generated Params
//! mode = "robust"                            # or "paper": start from that mode's parameters
//! law = "integral"                           # or "terminal", "compliant"
//! stiffness = [2.0, 2.0, 25.0]               # law C: N/mm for lengths, N·m/rad for angles
//! damping_ratio = [1.0, 1.0, 1.0]            # law C
//! contact_stiffness = [5.0, 5.0, 0.0]        # law C, instead of damping_ratio: the stiffest
//!                                            #   environment (N/mm, N·m/rad) to hold contact with
//! bandwidth = [16.0, 16.0, 3.0]              # law C: rad/s (default: the description's; with
//!                                            #   `stiffness` and none given, max(10, √(K/m)) ≤ 40
//!                                            #   for lengths, 3 for angles)
//! slack_floor = 2.0                          # N, the drive layer's (0: off)
//! observer = "measured"                      # or "commanded": the forces the observer sees
//! force_kp = 0.0018
//! force_ki = 0.02
//!
//! [supervision]                              # optional: over the description's [supervision]
//! length_drift = 0.0003                      # m: the length-drift check (a calibrated robot,
//!                                            #   or a plant that is the description); 0: off
//!                                            #   (a calibration tour after an anchor moved)
//!
//! [sensing]                                  # optional: the runtime's sensor conversion
//! stretch_compensation = true                # correct encoder lengths for stretch (load cells)
//!
//! [check]                                    # optional
//! step = 0.01                                # s between feasibility samples
//!
//! [metrics]                                  # optional
//! from = 0.0                                 # s: errors are measured from this time on
//! ```

use crate::error::{ScenarioError, TrajectoryError};
use crate::plant::faults::{Fault, FaultKind};
use crate::plant::{EncoderZero, LengthSensor, PlantOptions};
use crate::trajectory::{
    self, CircleSpec, POSE_NAMES, Plane, RectangleSpec, Trajectory, WaypointUnits,
};
use serde::Deserialize;
use std::ops::Range;
use std::path::{Path, PathBuf};
use taut_core::control::{Law, Mode, ObserverInput};
use taut_model::robot::{Limits, Robot};
pub use taut_runtime::controllers::ControllerOverrides;
use taut_runtime::reference::Plan;

/// Largest scenario file, bytes (1 MiB).
pub const MAX_SCENARIO_BYTES: usize = 1 << 20;

/// Longest free text (`description`), characters.
pub const MAX_TEXT_CHARS: usize = 4096;

/// Longest run (s): 1 h (the trajectory has the same bound,
/// [`crate::trajectory::MAX_TRAJECTORY_TIME`]).
pub const MAX_DURATION: f64 = 3600.0;

/// Smallest plant integration step (s); the largest is 1e-4 s.
pub const PLANT_STEP_MIN: f64 = 1e-6;

/// Most plant integration steps of one run: 4·10⁷, 1 h at the default 0.1 ms (about a
/// minute of computing).
pub const MAX_PLANT_STEPS: f64 = 4e7;

/// Bytes per logged value (an f64) in the run-time estimate of the log's memory.
pub const LOG_BYTES_PER_VALUE: f64 = 8.0;

/// Most memory the logs of one run may take, bytes (4 GiB; 1 h of the paper's robot at
/// 1 ms takes about 2 GiB).
pub const MAX_LOG_BYTES: f64 = 4.0 * (1u64 << 30) as f64;

/// Smallest and largest `[check] step` (s); the check also refines its step by the
/// trajectory's speed ([`crate::trajectory::check_feasible`]).
pub const CHECK_STEP_MIN: f64 = 1e-4;
/// See [`CHECK_STEP_MIN`].
pub const CHECK_STEP_MAX: f64 = 1.0;

/// Range of the plant's model-mismatch factors (`mass_scale`, `inertia_scale`,
/// `drive_time_constant_scale`, `load_cell_gain`).
pub const SCALE_MIN: f64 = 0.01;
/// See [`SCALE_MIN`].
pub const SCALE_MAX: f64 = 100.0;

/// Largest disturbance force (N) or moment (N·m) amplitude.
pub const MAX_DISTURBANCE_FORCE: f64 = 1e5;

/// Largest sinusoidal disturbance frequency (Hz): a tenth of the finest plant step's
/// sample rate at the default step.
pub const MAX_DISTURBANCE_FREQUENCY: f64 = 1e3;

/// A disturbance profile: an external generalized force on the body over time.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub enum Profile {
    /// Smoothstep rise over `rise`, plateau, smoothstep fall over `rise`; `duration` in all.
    Pulse {
        /// Start time (s).
        start: f64,
        /// Whole duration (s).
        duration: f64,
        /// Rise (and fall) time (s).
        rise: f64,
    },
    /// Linear rise from `start` over `duration`, then constant; back to zero at `end`.
    Ramp {
        /// Start time (s).
        start: f64,
        /// Rise time (s).
        duration: f64,
        /// Time the force stops (s), if it does.
        end: Option<f64>,
    },
    /// `sin(2π f (t − start) + phase)` for `duration` seconds.
    Sinusoid {
        /// Start time (s).
        start: f64,
        /// Duration (s).
        duration: f64,
        /// Frequency (Hz).
        frequency: f64,
        /// Phase (rad).
        phase: f64,
    },
}

impl Profile {
    /// The factor (0 to 1, or −1 to 1 for a sinusoid) at time `t`.
    pub fn at(&self, t: f64) -> f64 {
        match *self {
            Profile::Pulse {
                start,
                duration,
                rise,
            } => {
                let tau = t - start;
                if tau <= 0.0 || tau >= duration {
                    0.0
                } else if rise <= 0.0 {
                    1.0
                } else {
                    let up = trajectory::smoothstep7(tau / rise)[0];
                    let down = trajectory::smoothstep7((duration - tau) / rise)[0];
                    up.min(down)
                }
            }
            Profile::Ramp {
                start,
                duration,
                end,
            } => {
                if t <= start || end.is_some_and(|e| t >= e) {
                    0.0
                } else if duration <= 0.0 {
                    1.0
                } else {
                    ((t - start) / duration).min(1.0)
                }
            }
            Profile::Sinusoid {
                start,
                duration,
                frequency,
                phase,
            } => {
                let tau = t - start;
                if tau < 0.0 || tau > duration {
                    0.0
                } else {
                    (std::f64::consts::TAU * frequency * tau + phase).sin()
                }
            }
        }
    }
}

/// An external push on the body: `force · profile(t)`, or a hand's spring
/// ([`Contact`]) moved by `profile(t)`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Disturbance {
    /// Time profile.
    pub profile: Profile,
    /// Generalized force at full scale over the full pose `(x, y, z, α, β, γ)`: N along
    /// x, y, z; N·m about the angle axes (in the generalized coordinates' sense). Zero for
    /// a hand.
    pub force: [f64; 6],
    /// A hand pressing the body (`kind = "hand"`): its force depends on the pose.
    pub contact: Option<Contact>,
}

/// A hand (or an obstacle) pressing the body through its centre of mass: a spring of
/// `stiffness` that only pushes, whose end moves from `origin` along `direction` by
/// `travel · profile(t)`. The force on the body is `stiffness · max(0, s) · direction`
/// with `s = travel · profile(t) − (p − origin) · direction` (how far it is pressed in;
/// `p` the body's position).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Contact {
    /// Where the hand touches the body at the start: the desired position then (m).
    pub origin: [f64; 3],
    /// Unit direction of the push.
    pub direction: [f64; 3],
    /// How far the hand moves in at full profile (m).
    pub travel: f64,
    /// The hand's stiffness (N/m).
    pub stiffness: f64,
}

impl Contact {
    /// The force on the body (N along x, y, z) with the profile at `f` and the body at
    /// `position`.
    pub fn force(&self, f: f64, position: &[f64; 3]) -> [f64; 3] {
        let moved: f64 = (0..3)
            .map(|k| (position[k] - self.origin[k]) * self.direction[k])
            .sum();
        let pressed = (self.travel * f - moved).max(0.0);
        self.direction.map(|d| self.stiffness * pressed * d)
    }
}

impl Disturbance {
    /// The generalized force (full pose) at time `t` with the body at `pose` (full pose;
    /// only a hand's force depends on it).
    pub fn at(&self, t: f64, pose: &[f64; 6]) -> [f64; 6] {
        let f = self.profile.at(t);
        match &self.contact {
            None => self.force.map(|v| v * f),
            Some(c) => {
                let [x, y, z] = c.force(f, &[pose[0], pose[1], pose[2]]);
                [x, y, z, 0.0, 0.0, 0.0]
            }
        }
    }
}

/// How the runtime converts sensor readings into [`taut_core::control::Measurements`].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Sensing {
    /// Correct the encoder lengths for cable stretch with the load cells
    /// ([`taut_runtime::sensing::StretchCompensation`], EA of the description, encoders zeroed at
    /// home under the first readings). The encoders measure the cable paid out, blind to
    /// stretch; without this the forward kinematics sees every tension change as motion.
    /// Default **true** (docs/decisions/0002-stretch-compensation.md).
    pub stretch_compensation: bool,
}

impl Default for Sensing {
    fn default() -> Self {
        Sensing {
            stretch_compensation: true,
        }
    }
}

/// A loaded, checked scenario: what [`crate::sim::run`] simulates. Fields are public so a
/// caller can adjust a scenario (a shorter duration, another seed) before running it.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// The file it came from.
    pub file: PathBuf,
    /// Its name (the file stem, `config1-circle-s1`).
    pub name: String,
    /// Free text from the file.
    pub description: String,
    /// The robot description (the controller's model; the plant applies the mismatch of
    /// [`Self::plant`] to its copy).
    pub robot: Robot,
    /// Simulated time (s).
    pub duration: f64,
    /// Force limits of the controller's redistribution and of the initial pretension.
    pub limits: Limits,
    /// The desired trajectory.
    pub trajectory: Trajectory,
    /// External pushes on the body.
    pub disturbances: Vec<Disturbance>,
    /// Hardware faults injected into the simulated plant (`[[fault]]`,
    /// [`crate::plant::faults`]); a scenario with faults runs supervised in `taut sim`.
    pub faults: Vec<Fault>,
    /// Plant options.
    pub plant: PlantOptions,
    /// Controller overrides from `[controller]` (the limits are applied separately, from
    /// [`Self::limits`]).
    pub controller: ControllerOverrides,
    /// How the runtime turns raw sensor values into the controller's measurements.
    pub sensing: Sensing,
    /// Time between feasibility samples of the trajectory (s).
    pub check_step: f64,
    /// Errors are measured from this time on (s).
    pub metrics_from: f64,
}

impl Scenario {
    /// Reads and checks the scenario at `path` (and the robot description it names).
    /// At most [`MAX_SCENARIO_BYTES`] are read.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let text = taut_model::description::read_limited(path, MAX_SCENARIO_BYTES, "scenario")
            .map_err(|message| ScenarioError {
                file: path.to_path_buf(),
                line: 0,
                column: 0,
                field: String::new(),
                message,
            })?;
        Scenario::from_str(&text, path)
    }

    /// Parses and checks scenario text; `path` names it in errors and anchors relative
    /// paths. Every error names `file:line:column` and the field; every quantity is
    /// bounded ([`MAX_DURATION`], the plant and check steps, the trajectory's limits in
    /// [`crate::trajectory`]) and the run's memory and time are estimated and bounded
    /// ([`Scenario::check_budget`]) before anything runs.
    pub fn from_str(text: &str, path: &Path) -> Result<Scenario, ScenarioError> {
        let located = |offset: usize, field: String, message: String| {
            let (line, column) = taut_model::locate::line_column(text, offset);
            ScenarioError {
                file: path.to_path_buf(),
                line,
                column,
                field,
                message,
            }
        };
        if text.len() > MAX_SCENARIO_BYTES {
            return Err(located(
                0,
                String::new(),
                format!(
                    "the scenario is {} bytes, more than the limit of {MAX_SCENARIO_BYTES}",
                    text.len()
                ),
            ));
        }
        let tree = toml::de::DeTable::parse(text).map_err(|e| {
            let offset = e.span().map_or(0, |s| s.start);
            located(
                offset,
                taut_model::locate::field_near(text, offset),
                format!("TOML syntax error: {}", e.message().trim_end()),
            )
        })?;
        let error = |field: &str, message: String| {
            let offset = span_of(&tree, field).map_or(0, |s| s.start);
            located(offset, field.to_string(), message)
        };
        let file: ScenarioFile = toml::from_str(text).map_err(|e| {
            let offset = e.span().map_or(0, |s| s.start);
            located(
                offset,
                taut_model::locate::field_near(text, offset),
                format!("invalid scenario: {}", e.message().trim_end()),
            )
        })?;
        if let Some(d) = &file.description {
            if d.chars().count() > MAX_TEXT_CHARS {
                return Err(error(
                    "description",
                    format!("is longer than the limit of {MAX_TEXT_CHARS} characters"),
                ));
            }
        }
        let dir = path.parent().unwrap_or(Path::new("."));
        let robot_path = dir.join(&file.robot);
        let mut robot = taut_model::load(&robot_path)
            .map_err(|e| error("robot", format!("cannot load the robot: {e}")))?;
        match file.supervision.length_drift {
            None => {}
            // Off, whatever the description says: the run that measures a moved anchor
            // moves the residuals by millimetres.
            Some(0.0) => robot.length_drift = None,
            Some(d) => {
                // The description format's range.
                let (lo, hi) = taut_model::validate::LENGTH_DRIFT_RANGE;
                in_range(&error, "supervision.length_drift", d, lo, hi)?;
                robot.length_drift = Some(d);
            }
        }
        positive(&error, "duration", file.duration)?;
        if file.duration > MAX_DURATION {
            return Err(error(
                "duration",
                format!(
                    "{} s is more than the limit of {MAX_DURATION} s",
                    file.duration
                ),
            ));
        }
        let limits = Limits {
            u_min: file.limits.u_min.unwrap_or(robot.limits.u_min),
            u_max: file.limits.u_max.unwrap_or(robot.limits.u_max),
        };
        if !(limits.u_min.is_finite() && limits.u_min >= 0.0) {
            return Err(error(
                "limits.u_min",
                format!(
                    "u_min = {} N must be at least 0 (cables can only pull)",
                    limits.u_min
                ),
            ));
        }
        if limits.u_max.is_nan() || limits.u_max > taut_core::control::FORCE_MAX {
            return Err(error(
                "limits.u_max",
                format!(
                    "u_max = {} N must be finite and at most {} N",
                    limits.u_max,
                    taut_core::control::FORCE_MAX
                ),
            ));
        }
        if limits.u_min >= limits.u_max {
            let field = if file.limits.u_min.is_some() {
                "limits.u_min"
            } else {
                "limits.u_max"
            };
            return Err(error(
                field,
                format!(
                    "need 0 ≤ u_min < u_max, got [{}, {}] N",
                    limits.u_min, limits.u_max
                ),
            ));
        }
        let trajectory = build_trajectory(&file.trajectory, &robot, dir)
            .map_err(|e| trajectory_error(&error, e))?;
        let disturbances = file
            .disturbance
            .iter()
            .enumerate()
            .map(|(i, d)| d.resolve(&robot, &trajectory, &format!("disturbance[{i}]"), &error))
            .collect::<Result<Vec<_>, _>>()?;
        let faults = file
            .fault
            .iter()
            .enumerate()
            .map(|(i, f)| f.resolve(&robot, file.duration, &format!("fault[{i}]"), &error))
            .collect::<Result<Vec<_>, _>>()?;
        let defaults = PlantOptions::default();
        let p = &file.plant;
        let plant = PlantOptions {
            step: p.step.unwrap_or(defaults.step),
            cable_damping: p.cable_damping.unwrap_or(defaults.cable_damping),
            load_cell_noise: p.load_cell_noise.unwrap_or(defaults.load_cell_noise),
            load_cell_resolution: p
                .load_cell_resolution
                .unwrap_or(defaults.load_cell_resolution),
            seed: p.seed.unwrap_or(defaults.seed),
            mass_scale: p.mass_scale.unwrap_or(defaults.mass_scale),
            inertia_scale: p.inertia_scale.unwrap_or(defaults.inertia_scale),
            anchor_offsets: p.anchor_offsets.clone().unwrap_or_default(),
            attachment_offsets: p.attachment_offsets.clone().unwrap_or_default(),
            cable_stiffness: p.cable_stiffness,
            load_cell_gain: match &p.load_cell_gain {
                None => Vec::new(),
                Some(GainFile::All(g)) => vec![*g; robot.m()],
                Some(GainFile::Each(g)) => g.clone(),
            },
            drive_time_constant_scale: p
                .drive_time_constant_scale
                .unwrap_or(defaults.drive_time_constant_scale),
            length_sensor: p.length_sensor.unwrap_or_default(),
            encoder_zero: p.encoder_zero.unwrap_or_default(),
            floor: p.floor.unwrap_or(false),
        };
        // Range checks happen when the plant is built; check here too, to name the field.
        if !(plant.step >= PLANT_STEP_MIN && plant.step <= 1e-4 * (1.0 + 1e-12)) {
            return Err(error(
                "plant.step",
                format!("must be in [1e-6, 1e-4] s, got {}", plant.step),
            ));
        }
        for (name, v, max) in [
            ("plant.cable_damping", plant.cable_damping, 1.0),
            ("plant.load_cell_noise", plant.load_cell_noise, 1e4),
            (
                "plant.load_cell_resolution",
                plant.load_cell_resolution,
                1e4,
            ),
        ] {
            if !(v.is_finite() && v >= 0.0 && v <= max) {
                return Err(error(name, format!("must be in [0, {max}], got {v}")));
            }
        }
        for (name, v) in [
            ("plant.mass_scale", plant.mass_scale),
            ("plant.inertia_scale", plant.inertia_scale),
            (
                "plant.drive_time_constant_scale",
                plant.drive_time_constant_scale,
            ),
        ] {
            in_range(&error, name, v, SCALE_MIN, SCALE_MAX)?;
        }
        if let Some(ea) = plant.cable_stiffness {
            in_range(&error, "plant.cable_stiffness", ea, 1.0, 1e10)?;
        }
        for (name, len) in [
            ("plant.anchor_offsets", plant.anchor_offsets.len()),
            ("plant.attachment_offsets", plant.attachment_offsets.len()),
            ("plant.load_cell_gain", plant.load_cell_gain.len()),
        ] {
            if len != 0 && len != robot.m() {
                return Err(error(
                    name,
                    format!("has {len} entries, the robot has {} cables", robot.m()),
                ));
            }
        }
        for (name, offsets) in [
            ("plant.anchor_offsets", &plant.anchor_offsets),
            ("plant.attachment_offsets", &plant.attachment_offsets),
        ] {
            if let Some(v) = offsets
                .iter()
                .flatten()
                .find(|v| v.abs().is_nan() || v.abs() > 1.0)
            {
                return Err(error(
                    name,
                    format!("must be finite and at most 1 m in magnitude, got {v}"),
                ));
            }
        }
        for &g in &plant.load_cell_gain {
            in_range(&error, "plant.load_cell_gain", g, SCALE_MIN, SCALE_MAX)?;
        }
        let controller = controller_overrides(&file.controller, &robot, limits, &error)?;
        let sensing = Sensing {
            stretch_compensation: file.sensing.stretch_compensation.unwrap_or(true),
        };
        let check_step = file.check.step.unwrap_or(0.01);
        in_range(
            &error,
            "check.step",
            check_step,
            CHECK_STEP_MIN,
            CHECK_STEP_MAX,
        )?;
        let metrics_from = file.metrics.from.unwrap_or(0.0);
        if !(metrics_from.is_finite() && metrics_from >= 0.0 && metrics_from < file.duration) {
            return Err(error(
                "metrics.from",
                format!("must be in [0, duration), got {metrics_from}"),
            ));
        }
        let scenario = Scenario {
            file: path.to_path_buf(),
            name: path
                .file_stem()
                .map_or_else(String::new, |s| s.to_string_lossy().into_owned()),
            description: file.description.unwrap_or_default(),
            robot,
            duration: file.duration,
            limits,
            trajectory,
            disturbances,
            faults,
            plant,
            controller,
            sensing,
            check_step,
            metrics_from,
        };
        scenario.check_budget().map_err(|e| {
            let offset = span_of(&tree, &e.field).map_or(0, |s| s.start);
            located(offset, e.field, e.message)
        })?;
        Ok(scenario)
    }

    /// The control period the run will have (s): the `[controller]` override, else the
    /// description's.
    pub fn control_period(&self) -> f64 {
        self.controller.period.unwrap_or(self.robot.control.period)
    }

    /// Checks the run's memory and time before it starts: the per-cycle log
    /// (`duration / period` rows of about [`LOG_BYTES_PER_VALUE`] bytes per logged
    /// value, twice over for the runner's other logs) within [`MAX_LOG_BYTES`], the
    /// plant's integration steps within [`MAX_PLANT_STEPS`], the pre-motion check's
    /// samples within [`crate::trajectory::check_sample_limit`]. [`Scenario::from_str`]
    /// calls it; call it again after changing [`Self::duration`] or a step.
    pub fn check_budget(&self) -> Result<(), ScenarioError> {
        let error = |field: &str, message: String| ScenarioError {
            file: self.file.clone(),
            line: 0,
            column: 0,
            field: field.to_string(),
            message,
        };
        if !(self.duration.is_finite() && self.duration > 0.0 && self.duration <= MAX_DURATION) {
            return Err(error(
                "duration",
                format!(
                    "{} s must be positive and at most {MAX_DURATION} s",
                    self.duration
                ),
            ));
        }
        let period = self.control_period();
        let rows = self.duration / period;
        let (n, m) = (self.robot.n() as f64, self.robot.m() as f64);
        let bytes = 2.0 * rows * (LOG_BYTES_PER_VALUE * (6.0 * n + 4.0 * m + 1.0) + 1.0);
        if bytes.is_nan() || bytes > MAX_LOG_BYTES {
            return Err(error(
                "duration",
                format!(
                    "{} s at a period of {period} s is {rows:.0} cycles whose logs need about \
                     {:.1} GiB, more than the limit of {:.0} GiB: shorten the run or lengthen \
                     the period",
                    self.duration,
                    bytes / (1u64 << 30) as f64,
                    MAX_LOG_BYTES / (1u64 << 30) as f64
                ),
            ));
        }
        let steps = self.duration / self.plant.step.min(period);
        if steps.is_nan() || steps > MAX_PLANT_STEPS {
            return Err(error(
                "plant.step",
                format!(
                    "{} s in plant steps of {} s is {steps:.3e} steps, more than the limit of \
                     {MAX_PLANT_STEPS:e}: shorten the run or lengthen the step",
                    self.duration, self.plant.step
                ),
            ));
        }
        let samples = crate::trajectory::check_sample_estimate(&self.trajectory, self.check_step);
        let limit = crate::trajectory::check_sample_limit(&self.robot);
        if samples.is_nan() || samples > limit as f64 {
            return Err(error(
                "check.step",
                format!(
                    "the pre-motion check of the {:.1} s trajectory at steps of {} s needs \
                     about {samples:.3e} samples, more than the limit of {limit} for this \
                     robot: lengthen the step",
                    self.trajectory.end_time(),
                    self.check_step
                ),
            ));
        }
        Ok(())
    }

    /// The external generalized force on the body at time `t` with the body at `pose`
    /// (full pose), the sum of the disturbances.
    pub fn disturbance_at(&self, t: f64, pose: &[f64; 6]) -> [f64; 6] {
        let mut f = [0.0; 6];
        for d in &self.disturbances {
            for (a, b) in f.iter_mut().zip(d.at(t, pose)) {
                *a += b;
            }
        }
        f
    }

    /// The controller overrides including the scenario's limits where they differ from
    /// the description's (the generated defaults).
    pub fn controller_overrides(&self) -> ControllerOverrides {
        let mut o = self.controller.clone();
        if self.limits.u_min != self.robot.limits.u_min {
            o.u_min = Some(self.limits.u_min);
        }
        if self.limits.u_max != self.robot.limits.u_max {
            o.u_max = Some(self.limits.u_max);
        }
        o
    }

    /// The scenario as the plan of a run of the real-time loop (taut-runtime's
    /// [`Runner`](taut_runtime::runner::Runner)): its robot, limits, trajectory, duration,
    /// metrics window and sensing. The trajectory is checked separately
    /// ([`crate::dry_run::check_trajectory`]), before the motion.
    pub fn plan(&self) -> Plan<'_> {
        Plan {
            name: &self.name,
            robot: &self.robot,
            limits: self.limits,
            reference: &self.trajectory,
            duration: self.duration,
            metrics_from: self.metrics_from,
            stretch_compensation: self.sensing.stretch_compensation,
        }
    }
}

/// The `[controller]` table as overrides, checked (units of the description format:
/// stiffness in N/mm for lengths and N·m/rad for angles).
fn controller_overrides(
    c: &ControllerFile,
    robot: &Robot,
    limits: Limits,
    error: &impl Fn(&str, String) -> ScenarioError,
) -> Result<ControllerOverrides, ScenarioError> {
    let mode = match c.mode.as_deref() {
        None => None,
        Some("robust") => Some(Mode::Robust),
        Some("paper") => Some(Mode::Paper),
        Some(other) => {
            return Err(error(
                "controller.mode",
                format!("unknown mode `{other}` (expected \"robust\" or \"paper\")"),
            ));
        }
    };
    let law = match c.law.as_deref() {
        None => None,
        Some("integral") => Some(Law::Integral),
        Some("terminal") => Some(Law::Terminal),
        Some("compliant") => Some(Law::Compliant),
        Some(other) => {
            return Err(error(
                "controller.law",
                format!(
                    "unknown law `{other}` (expected \"integral\", \"terminal\" or \"compliant\")"
                ),
            ));
        }
    };
    let observer = match c.observer.as_deref() {
        None => None,
        Some("measured") => Some(ObserverInput::Measured),
        Some("commanded") => Some(ObserverInput::Commanded),
        Some(other) => {
            return Err(error(
                "controller.observer",
                format!(
                    "unknown observer input `{other}` (expected \"measured\" or \"commanded\")"
                ),
            ));
        }
    };
    // The ranges of the description format (model/src/validate.rs, RANGES) and of
    // `Params::validate`.
    for (name, v, max) in [
        ("controller.force_kp", c.force_kp, 10.0),
        ("controller.force_ki", c.force_ki, 1e3),
    ] {
        if let Some(v) = v {
            in_range(error, name, v, 0.0, max)?;
        }
    }
    if let Some(v) = c.slack_floor {
        if !(v.is_finite() && v >= 0.0 && v < limits.u_max) {
            return Err(error(
                "controller.slack_floor",
                format!(
                    "must be at least 0 N and below u_max = {} N, got {v}",
                    limits.u_max
                ),
            ));
        }
    }
    if let Some(v) = c.period {
        in_range(
            error,
            "controller.period",
            v,
            taut_core::control::PERIOD_MIN,
            taut_core::control::PERIOD_MAX,
        )?;
    }
    let n = robot.n();
    let vector = |name: &str,
                  v: &Option<Vec<f64>>,
                  allow_zero: bool,
                  to_si: &dyn Fn(usize, f64) -> f64|
     -> Result<Option<Vec<f64>>, ScenarioError> {
        let Some(v) = v else { return Ok(None) };
        if v.len() != n {
            return Err(error(
                name,
                format!(
                    "expected one entry per coordinate ({}), found {}",
                    robot.dof.coordinate_names().join(", "),
                    v.len()
                ),
            ));
        }
        if let Some(x) = v.iter().find(|x| {
            !x.is_finite()
                || **x < 0.0
                || (!allow_zero && **x == 0.0)
                || **x > taut_core::control::GAIN_MAX
        }) {
            let rule = if allow_zero {
                "non-negative"
            } else {
                "positive"
            };
            return Err(error(
                name,
                format!("every entry must be {rule} and at most 1e9, got {x}"),
            ));
        }
        Ok(Some(
            v.iter().enumerate().map(|(k, &x)| to_si(k, x)).collect(),
        ))
    };
    let same = |_: usize, x: f64| x;
    let per_mm = |k: usize, x: f64| if robot.dof.is_angle(k) { x } else { x * 1e3 };
    let stiffness = vector("controller.stiffness", &c.stiffness, false, &per_mm)?;
    let mut damping_ratio = vector("controller.damping_ratio", &c.damping_ratio, true, &same)?;
    // The description's rule: the damping ratio that holds contact with the stiffest
    // environment named, for the stiffness that will run (this table's or the
    // description's).
    if let Some(contact) = vector(
        "controller.contact_stiffness",
        &c.contact_stiffness,
        true,
        &per_mm,
    )? {
        if damping_ratio.is_some() {
            return Err(error(
                "controller.contact_stiffness",
                taut_model::description::DAMPING_OR_CONTACT.into(),
            ));
        }
        let k = stiffness.as_deref().unwrap_or(&robot.compliance.stiffness);
        damping_ratio = Some(taut_model::description::contact_damping_ratios(k, &contact));
    }
    let mut bandwidth = vector("controller.bandwidth", &c.bandwidth, false, &same)?;
    // The description's default: a bandwidth nobody gave follows the stiffness that runs
    // (`taut_model::description::tracking_bandwidth`).
    if let (None, Some(k), false) = (&bandwidth, &stiffness, robot.compliance.bandwidth_given) {
        bandwidth = Some(taut_model::description::tracking_bandwidths(
            &robot.dof,
            robot.mass,
            &robot.inertia,
            k,
        ));
    }
    Ok(ControllerOverrides {
        mode,
        u_min: None,
        u_max: None,
        law,
        force_kp: c.force_kp,
        force_ki: c.force_ki,
        period: c.period,
        stiffness,
        damping_ratio,
        bandwidth,
        slack_floor: c.slack_floor,
        observer,
    })
}

/// A trajectory error as a scenario error: a parameter at its key, a waypoint file's at
/// its own line (the error's file is then the CSV).
fn trajectory_error(
    error: &impl Fn(&str, String) -> ScenarioError,
    e: TrajectoryError,
) -> ScenarioError {
    match e {
        TrajectoryError::Parameter { field, message } => {
            error(&format!("trajectory.{field}"), message)
        }
        TrajectoryError::File {
            file,
            line,
            message,
        } => ScenarioError {
            file,
            line,
            column: usize::from(line > 0),
            field: "trajectory.file".to_string(),
            message,
        },
        other => error("trajectory", other.to_string()),
    }
}

/// The byte span of `field` (`trajectory.radius`, `disturbance[1].force.x`,
/// `plant.anchor_offsets`) in the parsed scenario, or of the deepest table on its path
/// that exists (a missing key is reported at its table); `None` at the top level.
fn span_of(tree: &toml::Spanned<toml::de::DeTable<'_>>, field: &str) -> Option<Range<usize>> {
    use toml::de::DeValue;
    let mut best = None;
    let mut current: Option<&toml::Spanned<DeValue<'_>>> = None;
    for part in field.split('.').filter(|p| !p.is_empty()) {
        let (key, indices) = part.split_once('[').unwrap_or((part, ""));
        let table = match current.map(|v| v.get_ref()) {
            None => tree.get_ref(),
            Some(DeValue::Table(t)) => t,
            Some(_) => return best,
        };
        let Some(mut value) = table.get(key) else {
            return best;
        };
        best = Some(value.span());
        for index in indices.split('[') {
            let Ok(i) = index.trim_end_matches(']').parse::<usize>() else {
                continue;
            };
            match value.get_ref() {
                DeValue::Array(a) => match a.get(i) {
                    Some(v) => {
                        value = v;
                        best = Some(v.span());
                    }
                    None => return best,
                },
                _ => return best,
            }
        }
        current = Some(value);
    }
    best
}

/// `v` finite and in `[lo, hi]`, else an error naming `field`.
fn in_range(
    error: &impl Fn(&str, String) -> ScenarioError,
    field: &str,
    v: f64,
    lo: f64,
    hi: f64,
) -> Result<(), ScenarioError> {
    if v >= lo && v <= hi {
        Ok(())
    } else {
        Err(error(field, format!("must be in [{lo}, {hi}], got {v}")))
    }
}

fn positive(
    error: &impl Fn(&str, String) -> ScenarioError,
    field: &str,
    v: f64,
) -> Result<(), ScenarioError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(error(
            field,
            format!("must be positive and finite, got {v}"),
        ))
    }
}

fn build_trajectory(
    t: &TrajectoryFile,
    robot: &Robot,
    dir: &Path,
) -> Result<Trajectory, TrajectoryError> {
    let home = robot.home;
    let centre = |c: &Option<PoseFile>| c.as_ref().map_or(home, |p| p.over(home));
    match t {
        TrajectoryFile::Circle {
            centre: c,
            radius,
            period,
            turns,
            ramp,
            start_angle,
            plane,
            wait,
            approach,
        } => trajectory::circle(&CircleSpec {
            start_pose: home,
            centre: centre(c),
            radius: *radius,
            period: *period,
            turns: *turns,
            ramp: *ramp,
            start_angle: start_angle.unwrap_or(0.0),
            plane: plane.unwrap_or(Plane::Xz),
            wait: wait.unwrap_or(0.0),
            approach: *approach,
        }),
        TrajectoryFile::Rectangle {
            centre: c,
            width,
            height,
            speed,
            laps,
            plane,
            wait,
            approach,
            dwell,
        } => trajectory::rectangle(&RectangleSpec {
            start_pose: home,
            centre: centre(c),
            width: *width,
            height: *height,
            speed: *speed,
            laps: *laps,
            plane: plane.unwrap_or(Plane::Xz),
            wait: wait.unwrap_or(0.0),
            approach: *approach,
            dwell: dwell.unwrap_or(0.0),
        }),
        TrajectoryFile::Waypoints {
            file,
            length_unit,
            angle_unit,
        } => {
            let length = match length_unit.as_deref().unwrap_or("m") {
                "m" => 1.0,
                "mm" => 1e-3,
                other => {
                    return Err(TrajectoryError::Parameter {
                        field: "length_unit",
                        message: format!("unknown unit `{other}` (expected \"m\" or \"mm\")"),
                    });
                }
            };
            let angle = match angle_unit.as_deref().unwrap_or("rad") {
                "rad" => 1.0,
                "deg" => std::f64::consts::PI / 180.0,
                other => {
                    return Err(TrajectoryError::Parameter {
                        field: "angle_unit",
                        message: format!("unknown unit `{other}` (expected \"rad\" or \"deg\")"),
                    });
                }
            };
            trajectory::read_waypoints(&dir.join(file), home, WaypointUnits { length, angle })
        }
        TrajectoryFile::Hold {} => Ok(Trajectory::hold(home)),
    }
}

// ---- the file's structure (serde) ----

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    description: Option<String>,
    robot: String,
    duration: f64,
    #[serde(default)]
    limits: LimitsFile,
    trajectory: TrajectoryFile,
    #[serde(default)]
    disturbance: Vec<DisturbanceFile>,
    #[serde(default)]
    fault: Vec<FaultFile>,
    #[serde(default)]
    plant: PlantFile,
    #[serde(default)]
    controller: ControllerFile,
    #[serde(default)]
    supervision: SupervisionFile,
    #[serde(default)]
    sensing: SensingFile,
    #[serde(default)]
    check: CheckFile,
    #[serde(default)]
    metrics: MetricsFile,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct LimitsFile {
    u_min: Option<f64>,
    u_max: Option<f64>,
}

/// A pose or generalized force by coordinate name; missing coordinates take a default.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct PoseFile {
    x: Option<f64>,
    y: Option<f64>,
    z: Option<f64>,
    alpha: Option<f64>,
    beta: Option<f64>,
    gamma: Option<f64>,
}

impl PoseFile {
    fn entries(&self) -> [Option<f64>; 6] {
        [self.x, self.y, self.z, self.alpha, self.beta, self.gamma]
    }

    /// `base` with the given coordinates replaced.
    fn over(&self, base: [f64; 6]) -> [f64; 6] {
        let mut p = base;
        for (v, e) in p.iter_mut().zip(self.entries()) {
            if let Some(e) = e {
                *v = e;
            }
        }
        p
    }
}

#[derive(Debug, Deserialize)]
#[serde(tag = "shape", rename_all = "lowercase", deny_unknown_fields)]
enum TrajectoryFile {
    Circle {
        centre: Option<PoseFile>,
        radius: f64,
        period: f64,
        turns: f64,
        ramp: f64,
        start_angle: Option<f64>,
        plane: Option<Plane>,
        wait: Option<f64>,
        approach: f64,
    },
    Rectangle {
        centre: Option<PoseFile>,
        width: f64,
        height: f64,
        speed: f64,
        laps: u32,
        plane: Option<Plane>,
        wait: Option<f64>,
        approach: f64,
        dwell: Option<f64>,
    },
    Waypoints {
        file: String,
        length_unit: Option<String>,
        angle_unit: Option<String>,
    },
    Hold {},
}

#[derive(Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
enum DisturbanceFile {
    Pulse {
        start: f64,
        duration: f64,
        rise: f64,
        force: PoseFile,
    },
    Ramp {
        start: f64,
        duration: f64,
        end: Option<f64>,
        force: PoseFile,
    },
    Sinusoid {
        start: f64,
        duration: f64,
        frequency: f64,
        phase: Option<f64>,
        force: PoseFile,
    },
    Hand {
        start: f64,
        duration: f64,
        rise: f64,
        stiffness: f64,
        travel: PoseFile,
    },
}

impl DisturbanceFile {
    fn resolve(
        &self,
        robot: &Robot,
        trajectory: &Trajectory,
        field: &str,
        error: &impl Fn(&str, String) -> ScenarioError,
    ) -> Result<Disturbance, ScenarioError> {
        // Times within the longest run; a frequency within the plant's resolution.
        let non_negative = |name: &str, v: f64| {
            let max = if name == "frequency" {
                MAX_DISTURBANCE_FREQUENCY
            } else {
                MAX_DURATION
            };
            if v.is_finite() && v >= 0.0 && v <= max {
                Ok(())
            } else {
                Err(error(
                    &format!("{field}.{name}"),
                    format!("must be in [0, {max}], got {v}"),
                ))
            }
        };
        // A pulse's times: up over `rise`, down over `rise`, within `duration`.
        let pulse = |start: f64, duration: f64, rise: f64| {
            non_negative("start", start)?;
            non_negative("duration", duration)?;
            non_negative("rise", rise)?;
            if 2.0 * rise > duration {
                return Err(error(
                    &format!("{field}.rise"),
                    format!("2 × rise ({rise} s) is longer than the pulse ({duration} s)"),
                ));
            }
            Ok(Profile::Pulse {
                start,
                duration,
                rise,
            })
        };
        let (profile, force) = match self {
            DisturbanceFile::Pulse {
                start,
                duration,
                rise,
                force,
            } => (pulse(*start, *duration, *rise)?, force),
            DisturbanceFile::Ramp {
                start,
                duration,
                end,
                force,
            } => {
                non_negative("start", *start)?;
                non_negative("duration", *duration)?;
                if let Some(e) = end {
                    if !(e.is_finite() && *e >= *start && *e <= MAX_DURATION) {
                        return Err(error(
                            &format!("{field}.end"),
                            format!("must be after the start, got {e}"),
                        ));
                    }
                }
                (
                    Profile::Ramp {
                        start: *start,
                        duration: *duration,
                        end: *end,
                    },
                    force,
                )
            }
            DisturbanceFile::Sinusoid {
                start,
                duration,
                frequency,
                phase,
                force,
            } => {
                non_negative("start", *start)?;
                non_negative("duration", *duration)?;
                non_negative("frequency", *frequency)?;
                (
                    Profile::Sinusoid {
                        start: *start,
                        duration: *duration,
                        frequency: *frequency,
                        phase: phase.unwrap_or(0.0),
                    },
                    force,
                )
            }
            DisturbanceFile::Hand {
                start,
                duration,
                rise,
                stiffness,
                travel,
            } => {
                let profile = pulse(*start, *duration, *rise)?;
                // It touches the body where its desired position is when it starts.
                let p = trajectory.sample(*start).pose;
                let origin = [p[0], p[1], p[2]];
                return hand(robot, field, profile, origin, *stiffness, travel, error);
            }
        };
        let active = robot.dof.active();
        let mut full = [0.0; 6];
        for (k, v) in force.entries().iter().enumerate() {
            if let Some(v) = v {
                if v.abs().is_nan() || v.abs() > MAX_DISTURBANCE_FORCE {
                    return Err(error(
                        &format!("{field}.force.{}", POSE_NAMES[k]),
                        format!(
                            "must be finite and at most {MAX_DISTURBANCE_FORCE} (N or N·m) in \
                             magnitude, got {v}"
                        ),
                    ));
                }
                if !active.contains(&k) {
                    return Err(error(
                        &format!("{field}.force.{}", POSE_NAMES[k]),
                        format!(
                            "the robot ({}) does not move along {}",
                            robot.dof.name(),
                            POSE_NAMES[k]
                        ),
                    ));
                }
                full[k] = *v;
            }
        }
        Ok(Disturbance {
            profile,
            force: full,
            contact: None,
        })
    }
}

/// Largest hand stiffness (N/m): 10 N/mm, a stiff obstacle; the plant's step resolves it
/// on any body of the description format's masses.
pub const MAX_HAND_STIFFNESS: f64 = 1e6;

/// Largest hand travel (m).
pub const MAX_HAND_TRAVEL: f64 = 1.0;

/// A `kind = "hand"` disturbance touching the body at `origin`: `travel` along
/// translational coordinates only (it pushes through the centre of mass).
fn hand(
    robot: &Robot,
    field: &str,
    profile: Profile,
    origin: [f64; 3],
    stiffness: f64,
    travel: &PoseFile,
    error: &impl Fn(&str, String) -> ScenarioError,
) -> Result<Disturbance, ScenarioError> {
    if !(stiffness.is_finite() && stiffness > 0.0 && stiffness <= MAX_HAND_STIFFNESS) {
        return Err(error(
            &format!("{field}.stiffness"),
            format!("must be in (0, {MAX_HAND_STIFFNESS}] N/m, got {stiffness}"),
        ));
    }
    let active = robot.dof.active();
    let mut v = [0.0; 3];
    for (k, t) in travel.entries().iter().enumerate() {
        let Some(t) = t else { continue };
        let name = format!("{field}.travel.{}", POSE_NAMES[k]);
        if k >= 3 {
            return Err(error(
                &name,
                "a hand pushes through the centre of mass: travel along x, y, z only".into(),
            ));
        }
        if !active.contains(&k) {
            return Err(error(
                &name,
                format!(
                    "the robot ({}) does not move along {}",
                    robot.dof.name(),
                    POSE_NAMES[k]
                ),
            ));
        }
        if !(t.is_finite() && t.abs() <= MAX_HAND_TRAVEL) {
            return Err(error(
                &name,
                format!("must be finite and at most {MAX_HAND_TRAVEL} m in magnitude, got {t}"),
            ));
        }
        v[k] = *t;
    }
    let length = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if length <= 0.0 {
        return Err(error(
            &format!("{field}.travel"),
            "must move the hand: give at least one of x, y, z non-zero".into(),
        ));
    }
    Ok(Disturbance {
        profile,
        force: [0.0; 6],
        contact: Some(Contact {
            origin,
            direction: v.map(|c| c / length),
            travel: length,
            stiffness,
        }),
    })
}

/// Most `[[fault]]` entries of one scenario.
pub const MAX_FAULTS: usize = 64;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FaultFile {
    kind: FaultKind,
    start: f64,
    cable: Option<String>,
    value: Option<f64>,
    duration: Option<f64>,
    ramp: Option<f64>,
}

impl FaultFile {
    /// The fault, checked: start within the run, the cable one of the robot's (named, for
    /// every kind but `cycle_stall`), a value where the kind takes one and in its range,
    /// a duration only where the kind takes one.
    fn resolve(
        &self,
        robot: &Robot,
        run: f64,
        field: &str,
        error: &impl Fn(&str, String) -> ScenarioError,
    ) -> Result<Fault, ScenarioError> {
        let kind = self.kind;
        let name = kind.name();
        let at = |key: &str| format!("{field}.{key}");
        if index_of(field) >= MAX_FAULTS {
            return Err(error(
                field,
                format!("more than {MAX_FAULTS} faults in one scenario"),
            ));
        }
        if !(self.start.is_finite() && self.start >= 0.0 && self.start < run) {
            return Err(error(
                &at("start"),
                format!(
                    "must be in [0, duration = {run}) s (a fault within the run), got {}",
                    self.start
                ),
            ));
        }
        let cable = match (&self.cable, kind.needs_cable()) {
            (Some(c), true) => match robot.cables.iter().position(|k| k.name == *c) {
                Some(i) => Some(i),
                None => {
                    let names: Vec<&str> = robot.cables.iter().map(|k| k.name.as_str()).collect();
                    return Err(error(
                        &at("cable"),
                        format!(
                            "no cable named `{c}` (the robot's cables: {})",
                            names.join(", ")
                        ),
                    ));
                }
            },
            (None, true) => {
                return Err(error(
                    field,
                    format!("{name} needs `cable` (the name of the cable it affects)"),
                ));
            }
            (Some(_), false) => {
                return Err(error(
                    &at("cable"),
                    format!("{name} is not about one cable: leave `cable` out"),
                ));
            }
            (None, false) => None,
        };
        let value = match (self.value, kind.value_unit()) {
            (Some(v), Some(unit)) => {
                let (lo, hi) = kind.value_range();
                if !(v >= lo && v <= hi) {
                    return Err(error(
                        &at("value"),
                        format!("{name}: must be in [{lo}, {hi}] {unit}, got {v}"),
                    ));
                }
                v
            }
            (None, Some(unit)) => {
                return Err(error(field, format!("{name} needs `value` ({unit})")));
            }
            (Some(_), None) => {
                return Err(error(&at("value"), format!("{name} takes no value")));
            }
            (None, None) => 0.0,
        };
        if let Some(d) = self.duration {
            if !kind.takes_duration() {
                return Err(error(&at("duration"), format!("{name} takes no duration")));
            }
            if !(d.is_finite() && d > 0.0 && d <= MAX_DURATION) {
                return Err(error(
                    &at("duration"),
                    format!("must be positive and at most {MAX_DURATION} s, got {d}"),
                ));
            }
        }
        if let Some(r) = self.ramp {
            if !kind.takes_ramp() {
                return Err(error(
                    &at("ramp"),
                    format!("{name} takes no ramp (only a load cell's gain or offset drifts)"),
                ));
            }
            if !(r.is_finite() && r > 0.0 && r <= MAX_DURATION) {
                return Err(error(
                    &at("ramp"),
                    format!("must be positive and at most {MAX_DURATION} s, got {r}"),
                ));
            }
        }
        Ok(Fault {
            kind,
            start: self.start,
            cable,
            value,
            duration: self.duration,
            ramp: self.ramp,
        })
    }
}

/// The index of `name[i]` (0 without one).
fn index_of(field: &str) -> usize {
    field
        .rsplit_once('[')
        .and_then(|(_, i)| i.trim_end_matches(']').parse().ok())
        .unwrap_or(0)
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct PlantFile {
    step: Option<f64>,
    cable_damping: Option<f64>,
    load_cell_noise: Option<f64>,
    load_cell_resolution: Option<f64>,
    seed: Option<u64>,
    mass_scale: Option<f64>,
    inertia_scale: Option<f64>,
    anchor_offsets: Option<Vec<[f64; 3]>>,
    attachment_offsets: Option<Vec<[f64; 3]>>,
    cable_stiffness: Option<f64>,
    load_cell_gain: Option<GainFile>,
    drive_time_constant_scale: Option<f64>,
    length_sensor: Option<LengthSensor>,
    encoder_zero: Option<EncoderZero>,
    floor: Option<bool>,
}

/// `load_cell_gain`: one gain for every cable, or one per cable.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum GainFile {
    All(f64),
    Each(Vec<f64>),
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct ControllerFile {
    mode: Option<String>,
    law: Option<String>,
    force_kp: Option<f64>,
    force_ki: Option<f64>,
    period: Option<f64>,
    stiffness: Option<Vec<f64>>,
    damping_ratio: Option<Vec<f64>>,
    contact_stiffness: Option<Vec<f64>>,
    bandwidth: Option<Vec<f64>>,
    slack_floor: Option<f64>,
    observer: Option<String>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct SupervisionFile {
    length_drift: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct SensingFile {
    stretch_compensation: Option<bool>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct CheckFile {
    step: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct MetricsFile {
    from: Option<f64>,
}
