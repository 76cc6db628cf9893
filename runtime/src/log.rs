//! What a run records: the per-cycle [`Log`], the paper's [`Metrics`], [`Events`], and the
//! [`SimResult`] that carries them — one form for the simulator's closed loop (taut-sim),
//! the dry run and a run on hardware ([`crate::runner`]), so that tables, CSV logs and
//! plots come out the same way.

use crate::error::RunError;
use crate::supervisor::Check;
use serde::Serialize;
use std::io::Write;
use std::path::Path;
use taut_core::control::Status;

/// Everything a run produced.
#[derive(Clone, Debug, Serialize)]
pub struct SimResult {
    /// The scenario's name (file stem).
    pub scenario: String,
    /// The robot's name.
    pub robot: String,
    /// The trajectory, in words.
    pub trajectory: String,
    /// The force limits `(u_min, u_max)` of the run (N).
    pub limits: (f64, f64),
    /// The tracking law that ran ([`law_name`]).
    pub law: String,
    /// Tracking errors and force extremes.
    pub metrics: Metrics,
    /// Counts of noteworthy cycles.
    pub events: Events,
    /// What the safety supervisor did, for a supervised run (a scenario with `[[fault]]`
    /// in `taut sim`, every `taut run`); `None` for the plain closed loop.
    pub supervision: Option<Supervision>,
    /// Every control cycle.
    pub log: Log,
}

/// What the safety supervisor did in a supervised run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Supervision {
    /// The injected faults, in words (taut-sim's `Fault::describe`; empty on hardware).
    pub injected: Vec<String>,
    /// How the run ended, in words.
    pub ending: String,
    /// The first fault the supervisor logged (why the robot stopped), in words.
    pub stop_cause: Option<String>,
    /// Every fault record, in words.
    pub faults: Vec<String>,
    /// Time of the first cycle in the safe hold (s).
    pub hold_from: Option<f64>,
    /// The reaction to the first injected fault (latency, true tensions, fall), when the
    /// run has a simulated truth.
    pub reaction: Option<Reaction>,
}

/// The supervisor's reaction to the first fault of a run, measured on its log
/// ([`Reaction::after`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Reaction {
    /// The fault's start (s, run time).
    pub start: f64,
    /// When the fault occurred for the latency (s): the last report that could not show
    /// it — one period before the start for a sensor or the loop (its first faulty report
    /// is at the start), the start itself for the plant and the drives (they change from
    /// the start on, the first report to show it is one period later).
    pub occurred: f64,
    /// The check that stopped the robot and when it logged it (s), if any did.
    pub detected: Option<(Check, f64)>,
    /// Every check logged from the start on, in order, with its time (s).
    pub logged: Vec<(Check, f64)>,
    /// Time of the first cycle in the safe hold (s).
    pub hold_from: Option<f64>,
    /// From the fault's occurrence to the first frame carrying the hold (s): the hold's
    /// report time plus one period, minus [`Self::occurred`].
    pub latency: Option<f64>,
    /// Largest true tension from the start to the end of the log (N), over the unbroken
    /// cables, and its cable (index).
    pub peak_tension: (f64, usize),
    /// Smallest true tension from the start to the end of the log (N), over the unbroken
    /// cables, and its cable.
    pub least_tension: (f64, usize),
    /// Smallest true tension over the unbroken cables from the hold's first frame to the
    /// end (N).
    pub least_tension_in_hold: f64,
    /// How far the body fell: the largest drop of the true z (or the last length
    /// coordinate for a robot without z) below its value at the start, moved along with
    /// the desired path until the hold began (m; 0 if it never went lower): what the
    /// path itself does before a slow fault is seen is no fall.
    pub drop: f64,
    /// Largest distance of the true position from the same reference (m).
    pub excursion: f64,
    /// Largest true tension before the start (N): the run's own level without the fault.
    pub peak_before: f64,
}

/// Tracking error of one coordinate.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CoordinateError {
    /// Coordinate name (`x`, `z`, `beta`).
    pub coordinate: String,
    /// Unit of the numbers: `mm` or `deg`.
    pub unit: String,
    /// Largest |true − desired|.
    pub max_abs: f64,
    /// Root mean square of true − desired.
    pub rmse: f64,
}

/// The paper's metrics (Tables II–V) and the force extremes.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Metrics {
    /// Per active coordinate, in order.
    pub errors: Vec<CoordinateError>,
    /// Smallest true cable tension over the run, every plant step (N).
    pub force_min: f64,
    /// Largest true cable tension over the run, every plant step (N).
    pub force_max: f64,
    /// Smallest force the redistribution commanded (N).
    pub commanded_force_min: f64,
    /// Largest force the redistribution commanded (N).
    pub commanded_force_max: f64,
    /// Errors are measured from this time on (s).
    pub from: f64,
    /// Control cycles the errors are measured over.
    pub samples: usize,
}

impl Metrics {
    /// The error of coordinate `name` (`"x"`, `"z"`, `"beta"`, …).
    pub fn error(&self, name: &str) -> Option<&CoordinateError> {
        self.errors.iter().find(|e| e.coordinate == name)
    }
}

/// Counts of control cycles in which something noteworthy happened.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Events {
    /// Control cycles run.
    pub cycles: u64,
    /// Cycles in which some cable was slack (tension exactly 0) at some plant step.
    pub slack_cycles: u64,
    /// Per cable: cycles in which it was slack at some plant step.
    pub slack_cycles_per_cable: Vec<u64>,
    /// Cycles in which some drive's speed command exceeded the motor speed limit.
    pub speed_saturation_cycles: u64,
    /// Cycles in which some drive's speed loop hit the acceleration limit.
    pub acceleration_saturation_cycles: u64,
    /// Cycles whose redistribution was infeasible ([`Status::Infeasible`]).
    pub infeasible_cycles: u64,
    /// Cycles with [`Status::Degenerate`].
    pub degenerate_cycles: u64,
    /// Cycles with a fault status ([`Status::is_fault`]: the controller held).
    pub fault_cycles: u64,
    /// Time of the first slack cable (s).
    pub first_slack: Option<f64>,
    /// Time of the first infeasible redistribution (s).
    pub first_infeasible: Option<f64>,
    /// Time of the first fault (s).
    pub first_fault: Option<f64>,
}

/// The per-cycle log, column-wise: `time[k]` and row k of every matrix (n entries per row
/// for poses, m for cables), row-major in flat vectors so logging does not allocate per
/// cycle. Use the accessors for one row.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Log {
    /// Names of the n generalized coordinates.
    pub coordinates: Vec<String>,
    /// Whether coordinate k is an angle (rad) rather than a length (m).
    pub angular: Vec<bool>,
    /// Names of the m cables.
    pub cables: Vec<String>,
    /// Control cycle times (s).
    pub time: Vec<f64>,
    /// True pose (laser tracker), n per row (m, rad).
    pub pose: Vec<f64>,
    /// Desired pose, n per row.
    pub desired: Vec<f64>,
    /// The controller's pose estimate (forward kinematics of the encoder lengths), n per row.
    pub estimated: Vec<f64>,
    /// True cable tensions, m per row (N).
    pub tension: Vec<f64>,
    /// Forces from the redistribution u_s, m per row (N).
    pub commanded_force: Vec<f64>,
    /// Load-cell readings, m per row (N): the raw force the controller saw (CSV
    /// `measured_i`).
    pub measured_force: Vec<f64>,
    /// Raw encoder lengths, m per row (m): the encoder's reading after zeroing and
    /// **before** the stretch compensation (CSV `encoder_i`). With the load cells and the
    /// encoder zero these are the only sensor truth on hardware; `taut calibrate` reads them.
    pub encoder_length: Vec<f64>,
    /// The encoder zero used, one per cable (m; CSV `encoder_zero_i`, repeated on every
    /// row): the length each encoder was set to read when it was zeroed (the plant's
    /// taut-sim's `Plant::encoder_zero` in `taut sim`, the
    /// first complete reading in `taut run`). Empty until known.
    pub encoder_zero: Vec<f64>,
    /// Cable speed commands, m per row (m/s, positive pays out).
    pub cable_speed: Vec<f64>,
    /// The law's wrench `w = −Jᵀu` the redistribution was asked for, n per row (N, N·m).
    pub wrench: Vec<f64>,
    /// External push on the body, n per row (N, N·m).
    pub disturbance: Vec<f64>,
    /// The observer's estimate T̂_d, n per row (eq. 5's sign: a push f shows as −f).
    pub disturbance_estimate: Vec<f64>,
    /// Status of each step ([`Status`] as `u8`: 0 ok, 1 infeasible, 2 degenerate, 3 input
    /// fault, 4 output fault, 5–9 the parameter and plausibility faults; [`status_name`]).
    pub status: Vec<u8>,
}

/// Name of a tracking law: `integral` (B), `terminal` (A), `compliant` (C).
pub fn law_name(law: taut_core::control::Law) -> &'static str {
    match law {
        taut_core::control::Law::Integral => "integral",
        taut_core::control::Law::Terminal => "terminal",
        taut_core::control::Law::Compliant => "compliant",
    }
}

/// Name of a logged status code ([`Status::name`]; `unknown` for a code no status has).
pub fn status_name(code: u8) -> &'static str {
    Status::from_code(code).map_or("unknown", Status::name)
}

impl Log {
    /// An empty log of `robot` (n coordinates, m cables) with room for `rows` rows, so
    /// that logging does not allocate per cycle.
    pub fn preallocated(robot: &taut_model::Robot, rows: usize) -> Log {
        let (n, m) = (robot.n(), robot.m());
        let mut log = Log {
            coordinates: robot
                .dof
                .coordinate_names()
                .iter()
                .map(|s| s.to_string())
                .collect(),
            angular: (0..n).map(|k| robot.dof.is_angle(k)).collect(),
            cables: robot.cables.iter().map(|c| c.name.clone()).collect(),
            ..Log::default()
        };
        for v in [
            &mut log.pose,
            &mut log.desired,
            &mut log.estimated,
            &mut log.wrench,
            &mut log.disturbance,
            &mut log.disturbance_estimate,
        ] {
            v.reserve_exact(rows * n);
        }
        for v in [
            &mut log.tension,
            &mut log.commanded_force,
            &mut log.measured_force,
            &mut log.encoder_length,
            &mut log.cable_speed,
        ] {
            v.reserve_exact(rows * m);
        }
        log.encoder_zero.reserve_exact(m);
        log.time.reserve_exact(rows);
        log.status.reserve_exact(rows);
        log
    }

    /// Number of logged cycles.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether nothing was logged.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    fn n(&self) -> usize {
        self.coordinates.len()
    }

    fn m(&self) -> usize {
        self.cables.len()
    }

    /// True pose at cycle k.
    pub fn pose_at(&self, k: usize) -> &[f64] {
        let n = self.n();
        &self.pose[k * n..(k + 1) * n]
    }

    /// Desired pose at cycle k.
    pub fn desired_at(&self, k: usize) -> &[f64] {
        let n = self.n();
        &self.desired[k * n..(k + 1) * n]
    }

    /// Estimated pose at cycle k.
    pub fn estimated_at(&self, k: usize) -> &[f64] {
        let n = self.n();
        &self.estimated[k * n..(k + 1) * n]
    }

    /// True tensions at cycle k.
    pub fn tension_at(&self, k: usize) -> &[f64] {
        let m = self.m();
        &self.tension[k * m..(k + 1) * m]
    }

    /// Commanded forces u_s at cycle k.
    pub fn commanded_force_at(&self, k: usize) -> &[f64] {
        let m = self.m();
        &self.commanded_force[k * m..(k + 1) * m]
    }

    /// Load-cell readings at cycle k.
    pub fn measured_force_at(&self, k: usize) -> &[f64] {
        let m = self.m();
        &self.measured_force[k * m..(k + 1) * m]
    }

    /// Raw encoder lengths (after zeroing, before stretch compensation) at cycle k.
    pub fn encoder_length_at(&self, k: usize) -> &[f64] {
        let m = self.m();
        &self.encoder_length[k * m..(k + 1) * m]
    }

    /// Cable speed commands at cycle k.
    pub fn cable_speed_at(&self, k: usize) -> &[f64] {
        let m = self.m();
        &self.cable_speed[k * m..(k + 1) * m]
    }

    /// The tracking errors of the cycles at or after `from` (s), in mm and degrees.
    pub fn errors(&self, from: f64) -> (Vec<CoordinateError>, usize) {
        let n = self.n();
        let mut max = vec![0.0_f64; n];
        let mut sq = vec![0.0_f64; n];
        let mut count = 0usize;
        for k in 0..self.len() {
            if self.time[k] < from {
                continue;
            }
            count += 1;
            for c in 0..n {
                let e = self.pose[k * n + c] - self.desired[k * n + c];
                max[c] = max[c].max(e.abs());
                sq[c] += e * e;
            }
        }
        let errors = (0..n)
            .map(|c| {
                let scale = if self.angular[c] {
                    180.0 / std::f64::consts::PI
                } else {
                    1e3
                };
                CoordinateError {
                    coordinate: self.coordinates[c].clone(),
                    unit: if self.angular[c] { "deg" } else { "mm" }.to_string(),
                    max_abs: max[c] * scale,
                    rmse: if count > 0 {
                        (sq[c] / count as f64).sqrt() * scale
                    } else {
                        0.0
                    },
                }
            })
            .collect();
        (errors, count)
    }
}

/// Writes the log as CSV to `path` (see [`write_csv_to`] for the columns).
pub fn write_csv(log: &Log, path: &Path) -> Result<(), RunError> {
    let io = |source| RunError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::create(path).map_err(io)?;
    let mut w = std::io::BufWriter::new(file);
    write_csv_to(log, &mut w).map_err(io)?;
    w.flush().map_err(io)
}

/// Writes the log as CSV: one header line, one row per control cycle. Columns, SI units:
/// `t`; per coordinate c `c_true`, `c_desired`, `c_estimated` (m or rad); per cable i
/// `tension_i`, `u_s_i`, `measured_i` (N), `speed_i` (m/s); per coordinate `wrench_c`
/// (the law's wrench), `push_c` (external push) and `td_hat_c` (observer estimate); the
/// raw sensors per cable i: `encoder_i` (m, the encoder's length after zeroing, before
/// stretch compensation) and `encoder_zero_i` (m, the encoder zero used, the same on every
/// row) — the raw load-cell force is `measured_i`; `status` last.
pub fn write_csv_to<W: Write>(log: &Log, w: &mut W) -> std::io::Result<()> {
    let mut header = vec!["t".to_string()];
    for suffix in ["true", "desired", "estimated"] {
        for c in &log.coordinates {
            header.push(format!("{c}_{suffix}"));
        }
    }
    for prefix in ["tension", "u_s", "measured", "speed"] {
        for c in &log.cables {
            header.push(format!("{prefix}_{c}"));
        }
    }
    for prefix in ["wrench", "push", "td_hat"] {
        for c in &log.coordinates {
            header.push(format!("{prefix}_{c}"));
        }
    }
    for prefix in ["encoder", "encoder_zero"] {
        for c in &log.cables {
            header.push(format!("{prefix}_{c}"));
        }
    }
    header.push("status".to_string());
    writeln!(w, "{}", header.join(","))?;
    let (n, m) = (log.n(), log.m());
    for k in 0..log.len() {
        write!(w, "{}", log.time[k])?;
        for block in [&log.pose, &log.desired, &log.estimated] {
            for v in &block[k * n..(k + 1) * n] {
                write!(w, ",{v}")?;
            }
        }
        for block in [
            &log.tension,
            &log.commanded_force,
            &log.measured_force,
            &log.cable_speed,
        ] {
            for v in &block[k * m..(k + 1) * m] {
                write!(w, ",{v}")?;
            }
        }
        for block in [&log.wrench, &log.disturbance, &log.disturbance_estimate] {
            for v in &block[k * n..(k + 1) * n] {
                write!(w, ",{v}")?;
            }
        }
        for i in 0..m {
            let v = log
                .encoder_length
                .get(k * m + i)
                .copied()
                .unwrap_or(f64::NAN);
            write!(w, ",{v}")?;
        }
        for i in 0..m {
            let v = log.encoder_zero.get(i).copied().unwrap_or(f64::NAN);
            write!(w, ",{v}")?;
        }
        writeln!(w, ",{}", status_name(log.status[k]))?;
    }
    Ok(())
}
