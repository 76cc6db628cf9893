//! The closed loop: a generated controller driving the simulated plant along a scenario.
//!
//! Each control period T (the controller's `Params::period`, 1 ms for the paper's robot):
//!
//! 1. read the plant's sensors into [`Measurements`] (encoder lengths, drive speeds, load
//!    cells), optionally correcting the lengths for stretch
//!    ([`Sensing`](crate::scenario::Sensing));
//! 2. sample the trajectory at t as the [`Reference`] (pose, velocity, acceleration, jerk
//!    of the active coordinates);
//! 3. call [`CableController::step`] — generic over the robot: its compiled controller when
//!    current, else the interpreted one ([`crate::controllers`]), through a
//!    [`ControllerVisitor`];
//! 4. convert the cable speed commands (m/s, positive pays out) to motor speed commands,
//!    `ω_cmd = v / effective_radius · gear_ratio`, and hold them (zero-order hold) while
//!    the plant integrates T in steps of at most [`PlantOptions::step`](crate::plant::PlantOptions);
//! 5. log the cycle and count events.
//!
//! The command computed from the sensors at t acts from t on (no extra transport delay).
//!
//! Metrics follow the paper's Tables II–V: per coordinate the maximum |error| and the RMSE
//! of `error = true pose − desired pose` (what the laser tracker measured against the
//! plan), lengths in mm, angles in degrees; and the smallest and largest true cable
//! tension over the run (every plant step).

use crate::error::SimError;
use crate::plant::{Plant, StepFlags};
use crate::scenario::{ControllerOverrides, Scenario};
use crate::sensing::StretchCompensation;
use serde::Serialize;
use std::io::Write;
use std::path::Path;
use taut_core::control::{CableController, ControllerVisitor, Measurements, Reference, Status};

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
    /// The injected faults, in words ([`crate::plant::faults::Fault::describe`]).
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
    pub reaction: Option<crate::runner::reaction::Reaction>,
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
    /// [`Plant::encoder_zero`](crate::plant::Plant::encoder_zero) in `taut sim`, the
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
    pub(crate) fn preallocated(robot: &taut_model::Robot, rows: usize) -> Log {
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

/// Loads the scenario at `path` and runs it.
pub fn run_scenario(path: &Path) -> Result<SimResult, SimError> {
    let scenario = Scenario::load(path)?;
    run(&scenario)
}

/// Runs a loaded scenario: checks its trajectory against the wrench-feasible workspace,
/// builds the plant and the robot's generated controller (with the scenario's overrides),
/// and closes the loop for [`Scenario::duration`] seconds.
///
/// A scenario with injected faults (`[[fault]]`) runs **supervised**: the loop of
/// `taut run --dry-run` ([`crate::runner::dry_run`]: the safety supervisor, its checks,
/// hold and disable, the drives' enable sequence first), so that what detects a fault and
/// what the hold does shows; [`SimResult::supervision`] says it.
pub fn run(scenario: &Scenario) -> Result<SimResult, SimError> {
    if !scenario.faults.is_empty() {
        return crate::runner::supervised(scenario);
    }
    crate::trajectory::check_feasible(
        &scenario.trajectory,
        &scenario.robot,
        scenario.limits,
        scenario.check_step,
    )
    .map_err(|source| SimError::Trajectory {
        file: scenario.file.clone(),
        source,
    })?;
    let overrides = scenario.controller_overrides();
    dispatch(&scenario.robot, &overrides, ClosedLoop { scenario })?
}

/// Calls `visitor` with robot `robot`'s controller (compiled when current, else
/// interpreted: [`crate::controllers`]) with `overrides` applied to its parameters (every
/// robot: the parameters are one type, [`taut_core::control::Params`]).
pub(crate) fn dispatch<V: ControllerVisitor>(
    robot: &taut_model::Robot,
    overrides: &ControllerOverrides,
    visitor: V,
) -> Result<V::Output, SimError> {
    // The parameters after the overrides first, validated (`Params::validate`): an error
    // instead of a silently broken controller; then the run itself.
    crate::controllers::dispatch(robot, overrides, ValidateParams)?
        .map_err(|source| SimError::Params { source })?;
    Ok(crate::controllers::dispatch(robot, overrides, visitor)?)
}

/// A visitor that only checks the controller's parameters (after [`WithOverrides`]).
pub(crate) struct ValidateParams;

impl ControllerVisitor for ValidateParams {
    type Output = Result<(), taut_core::control::ParamsError>;

    fn visit<const N: usize, const M: usize, C: CableController<N, M>>(
        self,
        controller: C,
    ) -> Self::Output {
        controller.params().validate()
    }
}

/// A visitor that applies overrides to the controller before handing it on. Parameters
/// that the overrides make invalid are refused by [`dispatch`] before any run
/// ([`ValidateParams`]).
pub(crate) struct WithOverrides<'a, V> {
    pub(crate) overrides: &'a ControllerOverrides,
    pub(crate) visitor: V,
}

impl<V: ControllerVisitor> ControllerVisitor for WithOverrides<'_, V> {
    type Output = V::Output;

    fn visit<const N: usize, const M: usize, C: CableController<N, M>>(
        self,
        mut controller: C,
    ) -> Self::Output {
        // An error leaves the overridden (invalid) parameters in place, so that
        // `ValidateParams` sees and reports them; `dispatch` never runs past it.
        let _checked = self.overrides.apply(&mut controller);
        self.visitor.visit(controller)
    }
}

struct ClosedLoop<'a> {
    scenario: &'a Scenario,
}

impl ControllerVisitor for ClosedLoop<'_> {
    type Output = Result<SimResult, SimError>;

    fn visit<const N: usize, const M: usize, C: CableController<N, M>>(
        self,
        controller: C,
    ) -> Self::Output {
        simulate::<N, M, C>(self.scenario, controller)
    }
}

/// The closed loop with a controller of known dimensions.
fn simulate<const N: usize, const M: usize, C: CableController<N, M>>(
    scenario: &Scenario,
    mut controller: C,
) -> Result<SimResult, SimError> {
    let robot = &scenario.robot;
    if robot.n() != N || robot.m() != M {
        return Err(SimError::Dimensions {
            robot: robot.name.clone(),
            n: N,
            m: M,
            n_description: robot.n(),
            m_description: robot.m(),
        });
    }
    let active = robot.dof.active();
    let home = robot.home_coordinates();
    let home_q: [f64; N] = core::array::from_fn(|k| home[k]);
    let mut plant =
        Plant::new(robot, &home, scenario.limits, &scenario.plant).map_err(|source| {
            SimError::Plant {
                file: scenario.file.clone(),
                source,
            }
        })?;
    controller.reset(home_q);

    let period = controller.period();
    let substeps = ((period / scenario.plant.step) * (1.0 - 1e-12))
        .ceil()
        .max(1.0) as usize;
    let h = period / substeps as f64;
    let cycles = (scenario.duration / period).round() as usize;
    let drive = plant.robot().drive;
    let to_motor = drive.gear_ratio / drive.effective_radius();

    let mut log = Log::preallocated(robot, cycles);

    let mut events = Events {
        slack_cycles_per_cable: vec![0; M],
        ..Events::default()
    };
    let (mut force_min, mut force_max) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut cmd_min, mut cmd_max) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut measured = Measurements {
        lengths: [0.0; M],
        cable_rates: [0.0; M],
        forces: [0.0; M],
    };
    let mut motor = [0.0; M];
    let ea = robot.cable_stiffness;
    let mut stretch: Option<StretchCompensation<M>> = None;
    let mut td = vec![0.0; N];
    log.encoder_zero
        .extend((0..M).map(|i| plant.encoder_zero(i)));

    for k in 0..cycles {
        let t = k as f64 * period;
        plant.read_sensors(
            &mut measured.lengths,
            &mut measured.cable_rates,
            &mut measured.forces,
        );
        log.encoder_length.extend_from_slice(&measured.lengths);
        if scenario.sensing.stretch_compensation {
            // The encoders were zeroed at home under the first load-cell readings.
            stretch
                .get_or_insert_with(|| {
                    StretchCompensation::zeroed_at(measured.lengths, measured.forces, ea)
                })
                .apply(&mut measured.lengths, &measured.forces);
        }
        let point = scenario.trajectory.sample(t);
        let (x, xd, xdd, xddd) = point.restrict::<N>(active);
        let reference = Reference { x, xd, xdd, xddd };
        let out = controller.step(&measured, &reference);
        for (w, v) in motor.iter_mut().zip(&out.cable_speed) {
            *w = v * to_motor;
        }

        // Log the cycle (state at t, what the controller saw and decided).
        let push = scenario.disturbance_at(t);
        log.time.push(t);
        log.pose.extend_from_slice(plant.q());
        log.desired.extend_from_slice(&x);
        log.estimated.extend_from_slice(&out.pose);
        log.tension.extend_from_slice(plant.tensions());
        log.commanded_force.extend_from_slice(&out.forces);
        log.measured_force.extend_from_slice(&measured.forces);
        log.cable_speed.extend_from_slice(&out.cable_speed);
        log.wrench.extend_from_slice(&out.wrench);
        log.disturbance.extend(active.iter().map(|&c| push[c]));
        log.disturbance_estimate.extend_from_slice(&out.disturbance);
        log.status.push(out.status as u8);

        match out.status {
            Status::Ok => {}
            Status::Infeasible => {
                events.infeasible_cycles += 1;
                events.first_infeasible.get_or_insert(t);
            }
            Status::Degenerate => events.degenerate_cycles += 1,
            _ => {
                events.fault_cycles += 1;
                events.first_fault.get_or_insert(t);
            }
        }
        if !out.status.is_fault() {
            for &u in &out.forces {
                cmd_min = cmd_min.min(u);
                cmd_max = cmd_max.max(u);
            }
        }

        // Zero-order hold over the period.
        let mut flags = StepFlags::default();
        for s in 0..substeps {
            let ts = t + s as f64 * h;
            let push = scenario.disturbance_at(ts);
            for (d, &c) in td.iter_mut().zip(active) {
                *d = -push[c]; // eq. (5): T_d on the left-hand side
            }
            flags = flags.merge(plant.step_by(h, &motor, &td));
            for &u in plant.tensions() {
                force_min = force_min.min(u);
                force_max = force_max.max(u);
            }
        }
        if !plant.is_finite() {
            return Err(SimError::Diverged { time: t + period });
        }
        events.cycles += 1;
        if flags.slack != 0 {
            events.slack_cycles += 1;
            events.first_slack.get_or_insert(t);
            for (i, c) in events.slack_cycles_per_cable.iter_mut().enumerate() {
                if flags.slack & (1 << i) != 0 {
                    *c += 1;
                }
            }
        }
        if flags.speed_saturated != 0 {
            events.speed_saturation_cycles += 1;
        }
        if flags.acceleration_saturated != 0 {
            events.acceleration_saturation_cycles += 1;
        }
    }

    let (errors, samples) = log.errors(scenario.metrics_from);
    let finite_or_nan = |v: f64| if v.is_finite() { v } else { f64::NAN };
    let metrics = Metrics {
        errors,
        force_min: finite_or_nan(force_min),
        force_max: finite_or_nan(force_max),
        commanded_force_min: finite_or_nan(cmd_min),
        commanded_force_max: finite_or_nan(cmd_max),
        from: scenario.metrics_from,
        samples,
    };
    Ok(SimResult {
        scenario: scenario.name.clone(),
        robot: robot.name.clone(),
        trajectory: scenario.trajectory.description.clone(),
        limits: (scenario.limits.u_min, scenario.limits.u_max),
        law: law_name(controller.params().law).to_string(),
        metrics,
        events,
        supervision: None,
        log,
    })
}

/// Writes the log as CSV to `path` (see [`write_csv_to`] for the columns).
pub fn write_csv(log: &Log, path: &Path) -> Result<(), SimError> {
    let io = |source| SimError::Io {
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
