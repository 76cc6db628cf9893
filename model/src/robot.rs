//! The validated robot, in SI units: what every later stage consumes.
//!
//! A [`Robot`] is only built by [`crate::load`] / [`crate::from_str`], which convert the
//! description's units and run every check of [`crate::validate`]; code that holds one may
//! assume the checks hold (positive mass, positive definite inertia, `0 ≤ u_min < u_max`,
//! full-rank J and a wrench-feasible home pose).

use nalgebra::{Matrix3, Vector3};
use std::path::PathBuf;
use taut_core::Dof;

/// One cable: where it leaves the frame and where it attaches to the body.
#[derive(Clone, Debug, PartialEq)]
pub struct Cable {
    /// Name used in tables and plots (e.g. `"1"`).
    pub name: String,
    /// Anchor `a_i` in the world frame, m.
    pub anchor: [f64; 3],
    /// Attachment `b_i` in the body frame, m.
    pub attachment: [f64; 3],
}

/// Cable-force limits, N.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Lower bound u_min ≥ 0 (keeps cables taut).
    pub u_min: f64,
    /// Upper bound u_max > u_min.
    pub u_max: f64,
}

/// Winch and drive parameters (paper Section II, V).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drive {
    /// Drum diameter, m.
    pub drum_diameter: f64,
    /// Helix pitch of the cable on the drum (advance per turn), m.
    pub helix_pitch: f64,
    /// Encoder counts per motor turn.
    pub encoder_counts: u32,
    /// Motor turns per drum turn.
    pub gear_ratio: f64,
    /// Largest motor speed the drive accepts, rad/s.
    pub max_motor_speed: f64,
    /// Largest motor acceleration, rad/s².
    pub max_motor_acceleration: f64,
    /// Time constant of the drive's own speed loop, s.
    pub speed_loop_time_constant: f64,
    /// Proportional gain of the force PI, cable speed per newton of force error, (m/s)/N.
    pub force_kp: f64,
    /// Integral gain of the force PI, (m/s)/(N·s).
    pub force_ki: f64,
}

impl Drive {
    /// Cable length paid out per drum turn: `√((π·d)² + pitch²)` (helix on the drum).
    pub fn cable_per_drum_turn(&self) -> f64 {
        let circumference = std::f64::consts::PI * self.drum_diameter;
        (circumference * circumference + self.helix_pitch * self.helix_pitch).sqrt()
    }

    /// Effective drum radius: cable length per drum radian, m/rad.
    pub fn effective_radius(&self) -> f64 {
        self.cable_per_drum_turn() / (2.0 * std::f64::consts::PI)
    }

    /// Cable length per encoder count, m.
    pub fn cable_per_count(&self) -> f64 {
        self.cable_per_drum_turn() / (self.gear_ratio * f64::from(self.encoder_counts))
    }
}

/// Which tracking law the controller uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Law {
    /// Law B: the integral, chattering-free sliding mode of eqs. (23–33).
    Integral,
    /// Law A: the nonsingular fast terminal sliding mode of eqs. (17–18).
    Terminal,
}

/// Length unit in which the sliding surfaces see the position error (controller-math.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LengthUnit {
    /// Metres.
    Metre,
    /// Millimetres (the unit the paper's gains were tuned in).
    Millimetre,
}

impl LengthUnit {
    /// Metres per unit.
    pub fn metres(self) -> f64 {
        match self {
            LengthUnit::Metre => 1.0,
            LengthUnit::Millimetre => 1e-3,
        }
    }
}

/// Which controller a description runs by default.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// taut's robust mode: law C (designed compliance, [`Compliance`]), the observer on
    /// the chosen forces, the drive layer's slack floor. The default.
    Robust,
    /// The paper's controller as printed: [`Control::law`] with the paper's observer
    /// input and drive layer, for reproduction.
    Paper,
}

/// Law C (the robust mode): the designed compliance and the drive layer's slack floor.
#[derive(Clone, Debug, PartialEq)]
pub struct Compliance {
    /// Stiffness per coordinate, SI: N/m for lengths, N·m/rad for angles (the
    /// description gives N/mm and N·m/rad).
    pub stiffness: Vec<f64>,
    /// Damping ratio per coordinate (1 = critically damped).
    pub damping_ratio: Vec<f64>,
    /// Bandwidth of the tracking loop per coordinate, rad/s.
    pub bandwidth: Vec<f64>,
    /// Whether the description gave `bandwidth`; otherwise it is the default of
    /// [`crate::description::tracking_bandwidth`], which follows the stiffness (a scenario
    /// that sets another stiffness gets the bandwidth that follows it).
    pub bandwidth_given: bool,
    /// Slack floor of the drive layer, N (0: off).
    pub slack_floor: f64,
    /// Whether the observer sees the load cells (else the commanded forces).
    pub observer_measured: bool,
}

/// Control-loop settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Control {
    /// Sample time T, s.
    pub period: f64,
    /// Which controller runs by default.
    pub mode: Mode,
    /// The paper mode's tracking law.
    pub law: Law,
    /// Length unit of e inside the sliding surfaces.
    pub sliding_length_unit: LengthUnit,
}

/// Controller gains, one entry per generalized coordinate where a vector (paper Section V).
#[derive(Clone, Debug, PartialEq)]
pub struct Gains {
    /// α of S (eq. 18).
    pub alpha: Vec<f64>,
    /// β of S (eq. 18).
    pub beta: Vec<f64>,
    /// ᾱ of S̄ (eq. 24), 1/s.
    pub alpha_bar: Vec<f64>,
    /// β̄ of S̄ (eq. 24).
    pub beta_bar: Vec<f64>,
    /// Observer gain β₁ (eq. 14), 1/s.
    pub beta1: Vec<f64>,
    /// Observer gain β₂ (eq. 14), 1/s².
    pub beta2: Vec<f64>,
    /// ε̄, bound on |ḟ| (eq. 30).
    pub epsilon_bar: Vec<f64>,
    /// γ̄, margin in ρ̄ = ε̄ + γ̄ (eq. 31).
    pub gamma_bar: Vec<f64>,
    /// Terminal exponent γ₁ > γ₂ (eq. 18).
    pub gamma1: f64,
    /// Terminal exponent 1 < γ₂ < 2 (eq. 18).
    pub gamma2: f64,
    /// K₁ of law A (eq. 17), not given in the paper.
    pub k1: Vec<f64>,
    /// K₂ of law A (eq. 17), not given in the paper.
    pub k2: Vec<f64>,
    /// Exponent ρ of K₂·sig^ρ(S) in law A, not given in the paper.
    pub rho: f64,
}

/// A validated robot description, SI units throughout.
#[derive(Clone, Debug, PartialEq)]
pub struct Robot {
    /// Name of the robot (module name of its generated code).
    pub name: String,
    /// The description file it came from.
    pub source: PathBuf,
    /// 64-bit FNV-1a hash of the description's bytes, for generated-file headers.
    pub source_hash: u64,
    /// Generalized coordinates.
    pub dof: Dof,
    /// Cables, at least n + 1.
    pub cables: Vec<Cable>,
    /// Body mass, kg.
    pub mass: f64,
    /// Inertia about the centre of mass in the body frame, kg·m², symmetric positive definite.
    pub inertia: Matrix3<f64>,
    /// Box outline of the body (x, y, z extents), m: for pictures, and what meets the
    /// simulated plant's floor.
    pub body_size: [f64; 3],
    /// Home pose `(x, y, z, α, β, γ)`, m and rad (inactive coordinates are zero).
    pub home: [f64; 6],
    /// Cable-force limits.
    pub limits: Limits,
    /// Cable axial stiffness EA, N.
    pub cable_stiffness: f64,
    /// Winch and drive.
    pub drive: Drive,
    /// Control loop.
    pub control: Control,
    /// Gains.
    pub gains: Gains,
    /// The robust mode's compliance.
    pub compliance: Compliance,
    /// Gravitational acceleration, m/s², acting along −z.
    pub gravity: f64,
    /// Height of the floor, m (`[workspace] floor`, default 0): the workspace box reaches
    /// down to it, which is what gives a suspended robot (every anchor above the body) a
    /// workspace at all.
    pub floor: f64,
    /// `[supervision] length_drift`, m: how far a cable's length residual may move from
    /// its value at enable before the supervisor stops (a load cell drifting in, seen
    /// through its cable's stretch compensation). Only for a description whose geometry
    /// and EA are calibrated; `None` (the default): no such check.
    pub length_drift: Option<f64>,
}

impl Robot {
    /// The box the body's attachment points must stay in, `(lower, upper)` corners, m: the
    /// anchors' bounding box, extended down to [`Robot::floor`] (for a robot with anchors
    /// at the floor, as every frame-mounted robot here, that is the bounding box itself).
    pub fn workspace_box(&self) -> ([f64; 3], [f64; 3]) {
        let mut lo = [f64::MAX; 3];
        let mut hi = [f64::MIN; 3];
        for c in &self.cables {
            for k in 0..3 {
                lo[k] = lo[k].min(c.anchor[k]);
                hi[k] = hi[k].max(c.anchor[k]);
            }
        }
        lo[2] = lo[2].min(self.floor);
        (lo, hi)
    }

    /// The eight corners of the body's box ([`Robot::body_size`], centred on the body
    /// origin), body frame, m: corner k is on the + side of axis i where bit i of k is set.
    pub fn body_corners(&self) -> [Vector3<f64>; 8] {
        let h = self.body_size.map(|s| 0.5 * s);
        std::array::from_fn(|k| {
            let side = |i: usize| if k & (1 << i) == 0 { -h[i] } else { h[i] };
            Vector3::new(side(0), side(1), side(2))
        })
    }

    /// Number of cables m.
    pub fn m(&self) -> usize {
        self.cables.len()
    }

    /// Number of generalized coordinates n.
    pub fn n(&self) -> usize {
        self.dof.n()
    }

    /// Redundancy r = m − n.
    pub fn redundancy(&self) -> usize {
        self.m() - self.n()
    }

    /// Generalized coordinates of a full pose (the active entries).
    pub fn coordinates(&self, pose: &[f64; 6]) -> Vec<f64> {
        self.dof.active().iter().map(|&k| pose[k]).collect()
    }

    /// Full pose from generalized coordinates; inactive entries are zero.
    ///
    /// `q` must have n entries (extra entries are ignored, missing ones are zero).
    pub fn pose(&self, q: &[f64]) -> [f64; 6] {
        let mut pose = [0.0; 6];
        for (&k, &v) in self.dof.active().iter().zip(q) {
            pose[k] = v;
        }
        pose
    }

    /// The characteristic length L of the body (m): the largest distance from the body
    /// origin to a cable attachment point, the longest moment arm a cable force can have.
    /// It converts moments (N·m) of the redistribution fallback's wrench error into the
    /// force units of the translational errors (`docs/redistribution.md`, "Weighting").
    pub fn characteristic_length(&self) -> f64 {
        self.cables
            .iter()
            .map(|c| c.attachment.iter().map(|x| x * x).sum::<f64>().sqrt())
            .fold(0.0, f64::max)
    }

    /// The weights W of the redistribution fallback's wrench error `‖W (Jᵀu + w)‖`, one per
    /// generalized coordinate: 1 for a translational coordinate, [`Self::characteristic_length`]
    /// for a rotational one (`taut_core::redistribution::wrench_weights`). A length of 0
    /// (every attachment at the origin, which validation rejects) gives weight 1.
    pub fn redistribution_weights(&self) -> Vec<f64> {
        let length = self.characteristic_length();
        let length = if length > 0.0 && length.is_finite() {
            length
        } else {
            1.0
        };
        (0..self.n())
            .map(|k| if self.dof.is_angle(k) { length } else { 1.0 })
            .collect()
    }

    /// Generalized coordinates of the home pose.
    pub fn home_coordinates(&self) -> Vec<f64> {
        self.coordinates(&self.home)
    }
}

/// 64-bit FNV-1a: a small, stable content hash (not cryptographic).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        hash ^= u64::from(b);
        hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
    }
    hash
}
