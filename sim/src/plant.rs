//! The simulated plant: a rigid body on elastic cables, wound by winches in speed mode,
//! seen through quantised encoders and noisy load cells.
//!
//! Built on the numeric reference model of `taut-model` (never on generated code), so a
//! closed-loop run checks the generated controller against an independent implementation.
//!
//! # Model
//!
//! **Body.** `M(q) q̈ + C(q, q̇) q̇ + G + T_d = −Jᵀ u` (eq. 5), evaluated allocation-free
//! by `taut_runtime::body` in Newton–Euler form and tested equal to the reference
//! [`taut_model::dynamics::forward_dynamics`], with `u` the cable tensions below and `T_d`
//! the disturbance in the equation's convention (an external push `f` on the body enters as
//! `T_d = −f`). Integrated by classical RK4 at [`PlantOptions::step`] (default 0.1 ms),
//! together with the winch states, as one ODE.
//!
//! **Cables.** Cable i is a straight elastic span from its anchor to its attachment with
//! unstretched length `l0_i` (paid out by its winch; the drum-to-anchor part is not
//! modelled). Its tension is Kelvin–Voigt, one-sided:
//!
//! ```text
//! u_i = max(0, EA/l0_i · (l_i(q) − l0_i) + η · EA/l0_i · (l̇_i − l̇0_i))   if l_i(q) > l0_i
//! u_i = 0                                                                 if l_i(q) ≤ l0_i (slack)
//! ```
//!
//! with `l̇ = J q̇`. The damping time constant η ([`PlantOptions::cable_damping`], default
//! 0.5 ms) is there for numerical sanity and realism: on the paper's robot the body rings
//! on its cables at 19–25 Hz (k = EA/l ≈ 29 kN/m per cable at home), and η = 0.5 ms gives
//! that mode a damping ratio of about 3 %. A damper never pushes: the tension is clamped
//! at 0.
//!
//! **Winches in speed mode.** Motor speed ω_i follows the command with the drive's own
//! speed loop, a first-order lag `τ ω̇ = ω_cmd − ω` (τ = `speed_loop_time_constant`), with
//! the command clipped to ±`max_motor_speed` and `ω̇` clipped to ±`max_motor_acceleration`.
//! The motor angle integrates ω; the drum turns `1/gear_ratio` as far, and the cable paid
//! out is `l0_i = effective_radius · φ_i / gear_ratio` (helix through
//! [`taut_model::robot::Drive::effective_radius`]). Positive speed pays cable out.
//!
//! **Sensors.** Cable length from the motor angle quantised to encoder counts (floor),
//! `l_meas = l_i(q₀) + (counts − counts₀) · cable_per_count`: it measures the cable paid
//! out, not the stretch, as the paper's motor encoders do. Cable rate from the drive's
//! speed `ω · effective_radius / gear_ratio` (unquantised, as a drive reports its speed
//! loop's velocity). Load cells: the true tension (times the cell's gain,
//! [`PlantOptions::load_cell_gain`], 1 by default) plus Gaussian noise
//! ([`PlantOptions::load_cell_noise`], default σ = 0.05 N) from a seeded xorshift64* with
//! Box–Muller, rounded to [`PlantOptions::load_cell_resolution`] (default 0.01 N).
//!
//! **Initial condition.** The body at rest at `q₀`; the tensions equal the redistribution
//! of the static load at `q₀` (the reference QP, with the run's `[u_min, u_max]`; for a
//! plant whose model error puts that load outside the limits while the description holds
//! its own within them — a robustness sample — the least-norm forces in
//! `[0, PERTURBED_START_FACTOR · u_max]`: such a robot still rests, and what the
//! controller makes of it is the sample's result), which
//! sets `l0_i = EA·l_i/(EA + u_i)` (exactly `u_i = EA/l0_i·(l_i − l0_i)`); motor angles
//! `φ_i = gear_ratio · l0_i / effective_radius`, motor speeds 0; the encoder zero makes the
//! measured length equal the true length at the start.
//!
//! **Floor** (only with [`PlantOptions::floor`]): the description's floor (`[workspace]
//! floor`, [`Robot::floor`]), a horizontal surface met by the eight corners of the body's
//! box ([`Robot::body_corners`]). A corner below it gets a normal force `max(0, k d − c ż)` (depth
//! d, [`FLOOR_STIFFNESS`], [`FLOOR_DAMPING`]) and friction `−μ N v / √(|v|² + v₀²)`
//! against its horizontal velocity ([`FLOOR_FRICTION`], [`FLOOR_SLIP_SPEED`]), applied at
//! the corner. For a body lowered onto the frame's bottom (a cable break's catch); the
//! cables and attachments pass through it.
//!
//! **Model mismatch** (robustness runs, `taut sim --sweep`): [`PlantOptions::mass_scale`]
//! scales the plant's mass and inertia, [`PlantOptions::inertia_scale`] the inertia once
//! more (so the inertia factor is `mass_scale · inertia_scale`),
//! [`PlantOptions::anchor_offsets`] and [`PlantOptions::attachment_offsets`] move its
//! anchors (world frame) and attachments (body frame), [`PlantOptions::cable_stiffness`]
//! replaces EA, [`PlantOptions::load_cell_gain`] scales each load cell's reading and
//! [`PlantOptions::drive_time_constant_scale`] the drives' speed-loop time constant. The
//! controller's baked model stays as generated. The encoders are zeroed on the plant's
//! own (perturbed) lengths at the initial pose, as with anchor offsets before: at the
//! start the controller reads the true lengths of the perturbed plant.

pub mod faults;

use crate::error::PlantError;
use nalgebra::Vector3;
use std::f64::consts::TAU;
use taut_model::dynamics::static_wrench;
use taut_model::kinematics::{cable_states, jacobian};
use taut_model::redistribution::{QpSettings, RedistributionStatus, redistribute};
use taut_model::robot::{Limits, Robot};
use taut_runtime::body::{Body, CableWrench, Trig};

/// Options of the simulated plant. Defaults: see each field.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PlantOptions {
    /// Integration step (s), at most 1e-4. Default 1e-4. The closed loop rounds it down so
    /// a whole number of steps fills a control period.
    pub step: f64,
    /// Cable damping time constant η (s): damping coefficient `η · EA / l0` per cable.
    /// Default 5e-4 (≈ 3 % damping of the body-on-cables mode of the paper's robot).
    pub cable_damping: f64,
    /// Load-cell noise standard deviation σ (N). Default 0.05.
    pub load_cell_noise: f64,
    /// Load-cell resolution (N); readings are rounded to it (0: not rounded). Default 0.01.
    pub load_cell_resolution: f64,
    /// Seed of the load-cell noise. Default 1.
    pub seed: u64,
    /// Factor on the plant's mass and inertia (model mismatch). Default 1.
    pub mass_scale: f64,
    /// Further factor on the plant's inertia only (model mismatch): the plant's inertia is
    /// the description's times `mass_scale · inertia_scale`. Default 1.
    pub inertia_scale: f64,
    /// Offsets added to the plant's anchors (m, world frame), one per cable, or empty (no
    /// offsets).
    pub anchor_offsets: Vec<[f64; 3]>,
    /// Offsets added to the plant's attachment points (m, body frame), one per cable, or
    /// empty (no offsets).
    pub attachment_offsets: Vec<[f64; 3]>,
    /// The plant's cable stiffness EA (N) instead of the description's, if set.
    pub cable_stiffness: Option<f64>,
    /// Gain of each load cell (1 = exact): a cable's reading is `gain · tension + noise`.
    /// One per cable, or empty (all exact). Default empty.
    pub load_cell_gain: Vec<f64>,
    /// Factor on the drives' speed-loop time constant
    /// ([`taut_model::robot::Drive::speed_loop_time_constant`]) in the plant. Default 1.
    pub drive_time_constant_scale: f64,
    /// What the length sensor measures. Default [`LengthSensor::Encoder`]; the others are
    /// for diagnosis.
    pub length_sensor: LengthSensor,
    /// Which length the encoders are zeroed to at the initial pose. Default
    /// [`EncoderZero::Plant`].
    pub encoder_zero: EncoderZero,
    /// Whether the body's box lands on the description's floor (`[workspace] floor`;
    /// module docs, "Floor"). Default false: the body passes through it.
    pub floor: bool,
}

/// Which length each encoder is set to read at the initial pose.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EncoderZero {
    /// The plant's own (perturbed) span: the encoders start exact, whatever the mismatch.
    #[default]
    Plant,
    /// The description's span at the initial pose, as a real robot homed with its old
    /// description is zeroed (`taut run` zeroes to the description's home lengths): after
    /// an anchor moved, the zero of its cable is off by the change of its span.
    Description,
}

/// What the controller's cable-length measurement is.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LengthSensor {
    /// The motor encoder: the cable paid out, quantised to counts (blind to stretch).
    #[default]
    Encoder,
    /// The true geometric length `l_i(q)`, unquantised: as if the stretch were measured
    /// and compensated perfectly (diagnosis).
    Geometric,
    /// The true geometric length rounded to `cable_per_count` (diagnosis: quantisation
    /// without the stretch error).
    GeometricQuantised,
}

impl Default for PlantOptions {
    fn default() -> Self {
        PlantOptions {
            step: 1e-4,
            cable_damping: 5e-4,
            load_cell_noise: 0.05,
            load_cell_resolution: 0.01,
            seed: 1,
            mass_scale: 1.0,
            inertia_scale: 1.0,
            anchor_offsets: Vec::new(),
            attachment_offsets: Vec::new(),
            cable_stiffness: None,
            load_cell_gain: Vec::new(),
            drive_time_constant_scale: 1.0,
            length_sensor: LengthSensor::Encoder,
            encoder_zero: EncoderZero::Plant,
            floor: false,
        }
    }
}

impl PlantOptions {
    /// The plant's robot: `robot` with the mismatch of these options applied.
    pub fn plant_robot(&self, robot: &Robot) -> Result<Robot, PlantError> {
        let mut plant = robot.clone();
        let positive = |field: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(PlantError::Option {
                    field,
                    message: format!("must be positive, got {v}"),
                })
            }
        };
        positive("mass_scale", self.mass_scale)?;
        positive("inertia_scale", self.inertia_scale)?;
        positive("drive_time_constant_scale", self.drive_time_constant_scale)?;
        plant.mass *= self.mass_scale;
        if let Some(ea) = self.cable_stiffness {
            plant.cable_stiffness = positive("cable_stiffness", ea)?;
        }
        plant.inertia *= self.mass_scale * self.inertia_scale;
        plant.drive.speed_loop_time_constant *= self.drive_time_constant_scale;
        let per_cable = |field: &'static str, len: usize| {
            if len == 0 || len == robot.m() {
                Ok(())
            } else {
                Err(PlantError::Option {
                    field,
                    message: format!("has {len} entries, the robot has {} cables", robot.m()),
                })
            }
        };
        per_cable("anchor_offsets", self.anchor_offsets.len())?;
        per_cable("attachment_offsets", self.attachment_offsets.len())?;
        per_cable("load_cell_gain", self.load_cell_gain.len())?;
        for (field, offsets) in [
            ("anchor_offsets", &self.anchor_offsets),
            ("attachment_offsets", &self.attachment_offsets),
        ] {
            if let Some(bad) = offsets.iter().flatten().find(|v| !v.is_finite()) {
                return Err(PlantError::Option {
                    field,
                    message: format!("must be finite, got {bad}"),
                });
            }
        }
        for &g in &self.load_cell_gain {
            positive("load_cell_gain", g)?;
        }
        for (cable, offset) in plant.cables.iter_mut().zip(&self.anchor_offsets) {
            for (a, d) in cable.anchor.iter_mut().zip(offset) {
                *a += d;
            }
        }
        for (cable, offset) in plant.cables.iter_mut().zip(&self.attachment_offsets) {
            for (b, d) in cable.attachment.iter_mut().zip(offset) {
                *b += d;
            }
        }
        Ok(plant)
    }

    fn validate(&self) -> Result<(), PlantError> {
        let check = |field: &'static str, ok: bool, v: f64| {
            if ok {
                Ok(())
            } else {
                Err(PlantError::Option {
                    field,
                    message: format!("out of range: {v}"),
                })
            }
        };
        check(
            "step",
            self.step.is_finite() && self.step > 0.0 && self.step <= 1e-4 * (1.0 + 1e-12),
            self.step,
        )?;
        check(
            "cable_damping",
            self.cable_damping.is_finite() && self.cable_damping >= 0.0,
            self.cable_damping,
        )?;
        check(
            "load_cell_noise",
            self.load_cell_noise.is_finite() && self.load_cell_noise >= 0.0,
            self.load_cell_noise,
        )?;
        check(
            "load_cell_resolution",
            self.load_cell_resolution.is_finite() && self.load_cell_resolution >= 0.0,
            self.load_cell_resolution,
        )
    }
}

/// What happened during one plant step, per cable as bit masks (bit i: cable i).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepFlags {
    /// Cables whose tension is exactly zero at the end of the step.
    pub slack: u64,
    /// Drives whose speed command exceeded the motor speed limit (clipped).
    pub speed_saturated: u64,
    /// Drives whose speed loop asked for more than the acceleration limit (clipped).
    pub acceleration_saturated: u64,
}

impl StepFlags {
    /// Union of two steps' flags.
    pub fn merge(self, other: StepFlags) -> StepFlags {
        StepFlags {
            slack: self.slack | other.slack,
            speed_saturated: self.speed_saturated | other.speed_saturated,
            acceleration_saturated: self.acceleration_saturated | other.acceleration_saturated,
        }
    }
}

/// A small deterministic PRNG (xorshift64*, Vigna 2016) with Gaussian draws by Box–Muller.
#[derive(Clone, Debug)]
pub struct Noise {
    state: u64,
    spare: Option<f64>,
}

impl Noise {
    /// Seeded generator (seed 0 is mapped to a fixed non-zero state).
    pub fn new(seed: u64) -> Self {
        let state = seed ^ 0x9E37_79B9_7F4A_7C15;
        Noise {
            state: if state == 0 {
                0x2545_F491_4F6C_DD1D
            } else {
                state
            },
            spare: None,
        }
    }

    /// Uniform in (0, 1).
    pub fn uniform(&mut self) -> f64 {
        let mut x = self.state;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.state = x;
        let r = x.wrapping_mul(0x2545_F491_4F6C_DD1D);
        ((r >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// Standard normal.
    pub fn gaussian(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let (u1, u2) = (self.uniform(), self.uniform());
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (TAU * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }
}

/// What the controller gets from the hardware, in SI units.
#[derive(Clone, Debug, PartialEq)]
pub struct Sensors {
    /// Cable lengths from the encoders (m).
    pub lengths: Vec<f64>,
    /// Cable rates from the drives' speeds (m/s).
    pub rates: Vec<f64>,
    /// Load-cell forces (N).
    pub forces: Vec<f64>,
}

/// The plant's ODE `ẏ = f(y, ω_cmd, T_d)` (module docs), allocation-free.
#[derive(Clone, Debug)]
struct Dynamics {
    body: Body,
    n: usize,
    m: usize,
    /// Cable paid out per motor radian (m): `effective_radius / gear_ratio`.
    length_per_motor_radian: f64,
    /// EA (N).
    ea: f64,
    /// Damping time constant η (s).
    damping: f64,
    drive: taut_model::robot::Drive,
    /// Broken cables (bit i: cable i carries no tension, [`Plant::break_cable`]).
    broken: u64,
    /// The floor's z (m), if any, and the body box's corners (body frame, m).
    floor: Option<f64>,
    corners: [Vector3<f64>; 8],
}

/// The floor's stiffness per corner of the body's box in contact (N/m): 100 N/mm, so the
/// paper robot's 7.8 kg body rests on two corners 0.4 mm deep.
pub const FLOOR_STIFFNESS: f64 = 1e5;
/// The floor's damping per corner in contact (N·s/m): a damping ratio of about 0.4 with
/// two corners under the paper robot's body.
pub const FLOOR_DAMPING: f64 = 500.0;
/// The floor's friction coefficient.
pub const FLOOR_FRICTION: f64 = 0.5;
/// The sliding speed (m/s) below which friction is viscous (`μ N v / √(v² + v₀²)`).
pub const FLOOR_SLIP_SPEED: f64 = 0.01;

/// The floor's force on a corner at world `point` moving at `velocity` (module docs,
/// "Floor"): none above `floor`; below it a spring-damper normal force that never pulls
/// and a regularised Coulomb friction against the sliding velocity.
fn floor_force(floor: f64, point: Vector3<f64>, velocity: Vector3<f64>) -> Vector3<f64> {
    let depth = floor - point.z;
    if depth <= 0.0 {
        return Vector3::zeros();
    }
    let normal = (FLOOR_STIFFNESS * depth - FLOOR_DAMPING * velocity.z).max(0.0);
    let slide =
        (velocity.x * velocity.x + velocity.y * velocity.y + FLOOR_SLIP_SPEED.powi(2)).sqrt();
    let friction = FLOOR_FRICTION * normal / slide;
    Vector3::new(-friction * velocity.x, -friction * velocity.y, normal)
}

impl Dynamics {
    /// The cables' resultant on the body at state `y` (whose angles' trigonometry is
    /// `trig`), with the tensions of the module docs (one-sided Kelvin–Voigt); `record(i,
    /// length, tension)` sees each cable's.
    fn cables(
        &self,
        y: &[f64],
        trig: &Trig,
        mut record: impl FnMut(usize, f64, f64),
    ) -> CableWrench {
        let (n, m) = (self.n, self.m);
        let (paid_out, paying_out) = (&y[2 * n + m..], &y[2 * n..2 * n + m]);
        let mut wrench = self
            .body
            .cables(&y[..n], &y[n..2 * n], trig, |i, l, l_rate| {
                let l0 = self.length_per_motor_radian * paid_out[i];
                let l0_rate = self.length_per_motor_radian * paying_out[i];
                let u = if l > l0 && l0 > 0.0 && self.broken & (1 << i.min(63)) == 0 {
                    let k = self.ea / l0;
                    (k * (l - l0) + self.damping * k * (l_rate - l0_rate)).max(0.0)
                } else {
                    0.0
                };
                record(i, l, u);
                u
            });
        if let Some(floor) = self.floor {
            self.body.add_point_forces(
                &y[..n],
                &y[n..2 * n],
                &mut wrench,
                &self.corners,
                |p, v| floor_force(floor, p, v),
            );
        }
        wrench
    }

    /// `ẏ` at state `y` whose cables' resultant is `wrench`, with the (saturated) speed
    /// commands `command` and the disturbance `T_d`.
    fn derivative(
        &self,
        y: &[f64],
        wrench: &CableWrench,
        command: &[f64],
        disturbance: &[f64],
        qdd: &mut [f64],
        dy: &mut [f64],
    ) {
        let (n, m) = (self.n, self.m);
        self.body.acceleration(wrench, disturbance, qdd);
        dy[..n].copy_from_slice(&y[n..2 * n]);
        dy[n..2 * n].copy_from_slice(qdd);
        let tau = self.drive.speed_loop_time_constant.max(1e-9);
        let a_max = self.drive.max_motor_acceleration;
        for i in 0..m {
            let omega = y[2 * n + i];
            dy[2 * n + i] = ((command[i] - omega) / tau).clamp(-a_max, a_max);
            dy[2 * n + m + i] = omega;
        }
    }
}

/// The simulated robot. See the module docs for the model.
#[derive(Clone, Debug)]
pub struct Plant {
    robot: Robot,
    options: PlantOptions,
    n: usize,
    m: usize,
    time: f64,
    /// State `[q (n), q̇ (n), ω (m), φ (m)]`.
    y: Vec<f64>,
    /// RK4 stages and the trial state.
    k: [Vec<f64>; 4],
    trial: Vec<f64>,
    /// Tensions, geometric lengths at the current state.
    tensions: Vec<f64>,
    lengths: Vec<f64>,
    /// The equations of motion ([`Dynamics`]).
    dynamics: Dynamics,
    /// The cables' resultant at the current state `y` (consistent with `tensions`,
    /// `lengths`) and the trigonometry of its angles.
    wrench: CableWrench,
    trig: Trig,
    /// The body's acceleration in one RK4 stage (a buffer, allocated once).
    qdd: Vec<f64>,
    /// Saturated speed command of the current step, per drive (rad/s).
    command: Vec<f64>,
    /// Encoder: counts at the start and the length they stand for.
    counts_zero: Vec<i64>,
    length_zero: Vec<f64>,
    noise: Noise,
    /// Effective drum radius (m/rad) and gear ratio.
    radius: f64,
    gear: f64,
}

/// Whether forces within `limits` hold `robot`'s body at rest at `q0`.
fn holds_at_rest(robot: &Robot, q0: &[f64], limits: Limits) -> bool {
    let (j, w) = (jacobian(robot, q0), static_wrench(robot, q0));
    redistribute(&j, &w, limits, &QpSettings::default()).status == RedistributionStatus::Solved
}

/// How far beyond `u_max` the pretension at the start may go for a plant whose model
/// error puts its static load at `q₀` outside the run's limits (module docs, "Initial
/// condition").
pub const PERTURBED_START_FACTOR: f64 = 2.0;

impl Plant {
    /// The plant at rest at generalized coordinates `q0`, pretensioned to the
    /// redistribution of the static load with forces in `limits` (module docs). `robot` is
    /// the description; the options' mismatch is applied to the plant's copy.
    pub fn new(
        robot: &Robot,
        q0: &[f64],
        limits: Limits,
        options: &PlantOptions,
    ) -> Result<Plant, PlantError> {
        options.validate()?;
        let description = robot;
        let robot = options.plant_robot(robot)?;
        let (n, m) = (robot.n(), robot.m());
        if q0.len() != n {
            return Err(PlantError::Option {
                field: "initial pose",
                message: format!("has {} coordinates, the robot {n}", q0.len()),
            });
        }
        let pose = robot.pose(q0);
        let j = jacobian(&robot, q0);
        let w = static_wrench(&robot, q0);
        let mut r = redistribute(&j, &w, limits, &QpSettings::default());
        if r.status == RedistributionStatus::Infeasible && holds_at_rest(description, q0, limits) {
            // A plant whose model error puts its static load outside the run's limits
            // still rests somewhere: the least-norm non-negative forces, up to
            // `PERTURBED_START_FACTOR · u_max` (module docs, "Initial condition").
            let wide = Limits {
                u_min: 0.0,
                u_max: PERTURBED_START_FACTOR * limits.u_max,
            };
            r = redistribute(&j, &w, wide, &QpSettings::default());
        }
        if r.status != RedistributionStatus::Solved {
            return Err(PlantError::InitialPoseInfeasible {
                pose,
                u_min: limits.u_min,
                u_max: limits.u_max,
            });
        }
        let drive = robot.drive;
        let (ea, radius, gear) = (
            robot.cable_stiffness,
            drive.effective_radius(),
            drive.gear_ratio,
        );
        let lengths: Vec<f64> = cable_states(&robot, &pose)
            .iter()
            .map(|s| s.length)
            .collect();
        let mut y = vec![0.0; 2 * n + 2 * m];
        y[..n].copy_from_slice(q0);
        let counts_per_radian = f64::from(drive.encoder_counts) / TAU;
        let mut counts_zero = Vec::with_capacity(m);
        for i in 0..m {
            let l0 = ea * lengths[i] / (ea + r.forces[i]);
            let phi = gear * l0 / radius;
            y[2 * n + m + i] = phi;
            counts_zero.push((phi * counts_per_radian).floor() as i64);
        }
        let dynamics = Dynamics {
            body: Body::new(&robot),
            n,
            m,
            length_per_motor_radian: radius / gear,
            ea,
            damping: options.cable_damping,
            drive,
            broken: 0,
            floor: options.floor.then_some(robot.floor),
            corners: robot.body_corners(),
        };
        let mut plant = Plant {
            dynamics,
            wrench: CableWrench::default(),
            trig: Trig::default(),
            qdd: vec![0.0; n],
            robot,
            options: options.clone(),
            n,
            m,
            time: 0.0,
            k: std::array::from_fn(|_| vec![0.0; y.len()]),
            trial: vec![0.0; y.len()],
            y,
            tensions: vec![0.0; m],
            lengths: lengths.clone(),
            command: vec![0.0; m],
            counts_zero,
            length_zero: match options.encoder_zero {
                EncoderZero::Plant => lengths,
                EncoderZero::Description => cable_states(description, &description.pose(q0))
                    .iter()
                    .map(|s| s.length)
                    .collect(),
            },
            noise: Noise::new(options.seed),
            radius,
            gear,
        };
        plant.refresh();
        Ok(plant)
    }

    /// The plant's robot (the description with the mismatch applied).
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The options it was built with.
    pub fn options(&self) -> &PlantOptions {
        &self.options
    }

    /// Simulation time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Generalized coordinates q (m, rad): the true pose, what a laser tracker measures.
    pub fn q(&self) -> &[f64] {
        &self.y[..self.n]
    }

    /// Generalized rates q̇.
    pub fn qd(&self) -> &[f64] {
        &self.y[self.n..2 * self.n]
    }

    /// The true full pose `(x, y, z, α, β, γ)`.
    pub fn pose(&self) -> [f64; 6] {
        self.robot.pose(self.q())
    }

    /// True cable tensions (N) at the current state.
    pub fn tensions(&self) -> &[f64] {
        &self.tensions
    }

    /// Geometric cable lengths `l_i(q)` (m) at the current state.
    pub fn cable_lengths(&self) -> &[f64] {
        &self.lengths
    }

    /// Motor speeds ω (rad/s).
    pub fn motor_speeds(&self) -> &[f64] {
        &self.y[2 * self.n..2 * self.n + self.m]
    }

    /// Motor angles φ (rad).
    pub fn motor_angles(&self) -> &[f64] {
        &self.y[2 * self.n + self.m..]
    }

    /// Unstretched length of cable i, `l0_i = effective_radius · φ_i / gear_ratio` (m).
    pub fn unstretched_length(&self, i: usize) -> f64 {
        self.radius * self.motor_angles()[i] / self.gear
    }

    /// Encoder count of drive i (absolute, floor of the motor angle in counts).
    pub fn encoder_count(&self, i: usize) -> i64 {
        let counts_per_radian = f64::from(self.robot.drive.encoder_counts) / TAU;
        (self.motor_angles()[i] * counts_per_radian).floor() as i64
    }

    /// The length the encoder of drive i was zeroed to read at the initial pose (m): the
    /// plant's span there, or the description's ([`PlantOptions::encoder_zero`]).
    pub fn encoder_zero(&self, i: usize) -> f64 {
        self.length_zero[i]
    }

    /// Cable length the encoder of drive i reports (m), without noise.
    pub fn encoder_length(&self, i: usize) -> f64 {
        self.length_zero[i]
            + (self.encoder_count(i) - self.counts_zero[i]) as f64
                * self.robot.drive.cable_per_count()
    }

    /// Breaks cable `i` (fault injection, [`faults`]): from now on it carries no tension;
    /// its winch, encoder and load cell go on (the load cell reads its noise). An index
    /// past the cables does nothing.
    pub fn break_cable(&mut self, i: usize) {
        if i < self.m {
            self.dynamics.broken |= 1 << i.min(63);
            self.refresh();
        }
    }

    /// Whether cable `i` is broken ([`Self::break_cable`]).
    pub fn is_broken(&self, i: usize) -> bool {
        i < self.m && self.dynamics.broken & (1 << i.min(63)) != 0
    }

    /// Whether every state entry is finite.
    pub fn is_finite(&self) -> bool {
        self.y.iter().all(|v| v.is_finite())
    }

    /// Reads the sensors into `lengths`, `rates` and `forces` (m entries each): encoder
    /// lengths, drive speeds as cable rates and noisy load cells (module docs). Draws
    /// noise, hence `&mut self`.
    pub fn read_sensors(&mut self, lengths: &mut [f64], rates: &mut [f64], forces: &mut [f64]) {
        let scale = self.radius / self.gear;
        for i in 0..self.m {
            lengths[i] = match self.options.length_sensor {
                LengthSensor::Encoder => self.encoder_length(i),
                LengthSensor::Geometric => self.lengths[i],
                LengthSensor::GeometricQuantised => {
                    let c = self.robot.drive.cable_per_count();
                    (self.lengths[i] / c).round() * c
                }
            };
            rates[i] = self.motor_speeds()[i] * scale;
            let gain = self.options.load_cell_gain.get(i).copied().unwrap_or(1.0);
            let noisy =
                gain * self.tensions[i] + self.options.load_cell_noise * self.noise.gaussian();
            let res = self.options.load_cell_resolution;
            forces[i] = if res > 0.0 {
                (noisy / res).round() * res
            } else {
                noisy
            };
        }
    }

    /// [`Self::read_sensors`] into a new [`Sensors`].
    pub fn sensors(&mut self) -> Sensors {
        let mut s = Sensors {
            lengths: vec![0.0; self.m],
            rates: vec![0.0; self.m],
            forces: vec![0.0; self.m],
        };
        self.read_sensors(&mut s.lengths, &mut s.rates, &mut s.forces);
        s
    }

    /// Advances one step of [`PlantOptions::step`] seconds with the motor speed commands
    /// `motor_speed` (rad/s, m entries, held over the step) and the disturbance
    /// `disturbance` (n entries, `T_d` of eq. 5: an external push `f` is `T_d = −f`).
    pub fn step(&mut self, motor_speed: &[f64], disturbance: &[f64]) -> StepFlags {
        let h = self.options.step;
        self.step_by(h, motor_speed, disturbance)
    }

    /// Like [`Self::step`] with an explicit step `h` (s).
    pub fn step_by(&mut self, h: f64, motor_speed: &[f64], disturbance: &[f64]) -> StepFlags {
        let drive = self.robot.drive;
        let mut flags = StepFlags::default();
        let tau = drive.speed_loop_time_constant.max(1e-9);
        for (i, &c) in motor_speed.iter().enumerate().take(self.m) {
            let limited = c.clamp(-drive.max_motor_speed, drive.max_motor_speed);
            if c.abs() > drive.max_motor_speed {
                flags.speed_saturated |= 1 << i;
            }
            self.command[i] = limited;
            let omega = self.y[2 * self.n + i];
            if ((limited - omega) / tau).abs() > drive.max_motor_acceleration {
                flags.acceleration_saturated |= 1 << i;
            }
        }
        // Classical RK4 on the whole state. Stage 1 is at the current state, whose
        // geometry and tensions `refresh` already holds.
        let (dynamics, qdd, k) = (&self.dynamics, &mut self.qdd, &mut self.k);
        dynamics.derivative(
            &self.y,
            &self.wrench,
            &self.command,
            disturbance,
            qdd,
            &mut k[0],
        );
        for stage in 1..4 {
            let factor = if stage == 3 { h } else { 0.5 * h };
            for ((t, y), d) in self.trial.iter_mut().zip(&self.y).zip(&k[stage - 1]) {
                *t = y + factor * d;
            }
            // The stage's angles are within h·θ̇ of the step's start: its trigonometry
            // follows from the start's by angle addition (Body::trig_near).
            let trig = dynamics
                .body
                .trig_near(&self.trial[..dynamics.n], &self.trig);
            // The stages need only the resultant, not the lengths and tensions.
            let wrench = dynamics.cables(&self.trial, &trig, |_, _, _| {});
            dynamics.derivative(
                &self.trial,
                &wrench,
                &self.command,
                disturbance,
                qdd,
                &mut k[stage],
            );
        }
        for (j, y) in self.y.iter_mut().enumerate() {
            *y += h / 6.0 * (k[0][j] + 2.0 * k[1][j] + 2.0 * k[2][j] + k[3][j]);
        }
        self.time += h;
        self.refresh();
        for (i, &u) in self.tensions.iter().enumerate() {
            if u == 0.0 {
                flags.slack |= 1 << i;
            }
        }
        flags
    }

    /// Recomputes the cached resultant, tensions and lengths at the current state.
    fn refresh(&mut self) {
        self.trig = self.dynamics.body.trig(&self.y[..self.n]);
        self.wrench = self
            .dynamics
            .cables(&self.y, &self.trig, |i, length, tension| {
                self.lengths[i] = length;
                self.tensions[i] = tension;
            });
    }
}
