//! The real-time loop: a generated controller and the safety [`Supervisor`] over any
//! [`Io`] backend, paced by a [`CycleClock`].
//!
//! Each cycle k:
//!
//! 1. [`CycleClock::start_cycle`]: wait for the cycle's start (the wall clock sleeps until
//!    `start + k·T`; the simulated clock just sets `t = k·T`);
//! 2. [`Io::read`]: measurements and bus [`Health`]; the true state ([`Io::truth`], dry
//!    run only) is copied into the log now, before the plant moves on;
//! 3. stretch compensation of the encoder lengths by the load cells, exactly as
//!    taut-sim's closed loop does ([`StretchCompensation`], zeroed at the first reading,
//!    on unless the plan turns it off: [`Plan::stretch_compensation`]);
//! 4. the generated controller steps against the plan's reference trajectory
//!    ([`ReferenceSource`]) at `τ = t − t_run`, `t_run` being the time the supervisor
//!    reached `Running`. Until then (`Starting`) the controller is reset to the home pose
//!    every cycle and steps against the trajectory's start, so at `t_run` it is in exactly
//!    the state taut-sim's closed loop starts from;
//! 5. a [`CycleReport`] from the health and the measurements goes to
//!    [`Supervisor::step`]; its [`Outputs`] (controlwords and cable speeds: the
//!    controller's while `Running`, the safe hold after a fault) go to [`Io::write`];
//! 6. the cycle is logged (columns of `taut sim`, [`crate::log::write_csv`]), the
//!    supervisor's faults are drained into [`RunResult::faults`].
//!
//! The run ends when the trajectory time reaches the duration (then the drives are
//! brought down: speeds ramped to 0, quick stop, disable voltage, by the supervisor's
//! [`Sequencer`]; see [`Phase::Ending`]), when the supervisor reaches `Disabled` (after
//! a fault: hold, then disable), when the enable sequence does not finish within
//! [`RunOptions::start_allowance`], or when the backend fails ([`Ending::Io`]).
//!
//! # No allocation in the loop
//!
//! Every buffer (the log's columns, the supervisor telemetry, the fault list) is reserved
//! before the first cycle for the largest number of cycles the run can have; a row that
//! would not fit is dropped and counted ([`RunResult::rows_dropped`]), never grown into.
//! The controller and the supervisor never allocate; [`crate::ethercat::EthercatIo`]
//! does not either. (The simulated plant behind taut-sim's `SimIo` is the simulated world,
//! not the loop; it may use heap scratch of its own.)
//!
//! # What the log holds
//!
//! The same [`Log`] as `taut sim`, so its CSV, tables and plots come out the same way,
//! with these differences: `t` is the run's time (the enable sequence first; the
//! trajectory starts at [`RunResult::trajectory_start`]), `speed_i` is what was **sent**
//! (the supervisor's output, the controller's command only while running), and without a
//! simulated truth (hardware) the `c_true`, `tension_i` and `push_c` columns are NaN in
//! memory and **empty cells** in the CSV ([`write_csv`]; [`RunResult::has_truth`]), the
//! metrics then compare the *estimated* pose with the desired one and the force extremes
//! come from the load cells. The metrics cover the cycles in which the controller drove
//! the robot (`Running`, from [`Plan::metrics_from`] after the trajectory's start),
//! not a fault's hold or the end phase; the log has every cycle. Per-cycle supervisor
//! telemetry (state, working counter, cycle time, controlwords, statuswords) is in
//! [`SupervisorTrace`], written by [`write_trace_csv`].
//!
//! # What the runner does not do
//!
//! It does not know where the trajectory comes from, nor check it: the caller checks it
//! against the wrench-feasible workspace before the motion (taut-sim's
//! `trajectory::check_feasible`; the dry run, `taut run` and the examples do) and hands
//! the runner a [`Plan`]. The simulated plant as a backend and the dry run are taut-sim's
//! (`taut_sim::SimIo`, `taut_sim::dry_run`).

pub mod reaction;

use crate::body::Body;
use crate::controllers::ControllerOverrides;
pub use crate::error::RunError;
use crate::ethercat::bus::{BringUpOptions, BusError, bring_up};
use crate::ethercat::hardware::Hardware;
use crate::io::{Command, Exchange, Health, Io, MAX_DEVICES};
use crate::log::{Events, Log, Metrics, SimResult, Supervision};
pub use crate::reference::{Plan, ReferenceSource};
use crate::sensing::StretchCompensation;
use crate::supervisor::{
    self, Config, CycleReport, CycleStats, FaultRecord, Goal, LoadCell, ModelReport, Outputs,
    PlausibilityStats, Sequencer, State, Supervisor, Wkc,
};
use std::io::Write;
use std::path::Path;
use std::time::{Duration, Instant};
use taut_core::control::{
    CableController, ControllerVisitor, Law, Measurements, Output, Reference, Status,
};
use taut_model::robot::{Limits, Robot};

/// Largest log a run reserves (bytes): about 1.8 h of the paper's robot at 1 ms.
pub const MAX_LOG_BYTES: usize = 1 << 31;

/// Capacity of [`RunResult::faults`]; further records are counted in
/// [`RunResult::faults_dropped`].
pub const FAULT_CAPACITY: usize = 1024;

// ---------------------------------------------------------------------------------------
// Clocks
// ---------------------------------------------------------------------------------------

/// The start of one cycle as a [`CycleClock`] saw it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CycleStart {
    /// Time of the cycle's start (ns since the run's start).
    pub time_ns: u64,
    /// How late the start was against its deadline (ns; 0 on time).
    pub late_ns: u64,
}

/// What paces the loop: a simulated clock (dry runs, tests) or the wall clock (hardware).
pub trait CycleClock {
    /// Waits for the start of cycle `k` (0, 1, 2, … in order) and returns it.
    fn start_cycle(&mut self, k: u64) -> CycleStart;

    /// Time now (ns since the run's start): the runner measures the cycle's work with it
    /// (from [`CycleStart::time_ns`] to after the controller step).
    fn now_ns(&mut self) -> u64;

    /// The nominal period (ns).
    fn period_ns(&self) -> u64;

    /// Whether time is simulated (no sleeping, durations are not measured).
    fn is_simulated(&self) -> bool;

    /// Moves simulated time on by `ns` (the simulated host froze: [`Io::stall_ns`]); the
    /// wall clock does nothing (real time passes by itself).
    fn skip_ns(&mut self, ns: u64) {
        let _ = ns;
    }
}

/// Simulated time: cycle k starts at exactly `k · period`, never late; every cycle's work
/// takes [`SimClock::work_ns`] (default 0), so the supervisor's timing checks see what a
/// test decides, never the machine's stalls.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SimClock {
    period_ns: u64,
    /// Simulated duration of every cycle's work (ns).
    pub work_ns: u64,
    now_ns: u64,
    /// Time skipped by stalls (ns), added to every cycle's start.
    skipped_ns: u64,
}

impl SimClock {
    /// A simulated clock of period `period_ns`.
    pub fn new(period_ns: u64) -> Self {
        SimClock {
            period_ns,
            work_ns: 0,
            now_ns: 0,
            skipped_ns: 0,
        }
    }
}

impl CycleClock for SimClock {
    fn start_cycle(&mut self, k: u64) -> CycleStart {
        self.now_ns = k
            .saturating_mul(self.period_ns)
            .saturating_add(self.skipped_ns);
        CycleStart {
            time_ns: self.now_ns,
            late_ns: 0,
        }
    }

    fn now_ns(&mut self) -> u64 {
        self.now_ns.saturating_add(self.work_ns)
    }

    fn period_ns(&self) -> u64 {
        self.period_ns
    }

    fn is_simulated(&self) -> bool {
        true
    }

    fn skip_ns(&mut self, ns: u64) {
        self.skipped_ns = self.skipped_ns.saturating_add(ns);
    }
}

/// The wall clock (monotonic, [`Instant`]): cycle k's deadline is `start + k · period`;
/// [`CycleClock::start_cycle`] sleeps until `spin` before it and busy-waits the rest (the
/// OS's sleep granularity is typically 50–100 µs). A start more than one period late
/// re-bases the deadlines on now (no burst of catch-up cycles); the lateness is reported
/// and the supervisor counts it as an overrun.
///
/// With [`WallClock::aligned`] the next deadline comes from a [`CycleHint`] when one is
/// set (the DC-aligned wait of [`DcPaced`]), so the exchange stays at the SYNC0 shift
/// instead of drifting with the host's clock.
#[derive(Clone, Debug)]
pub struct WallClock {
    start: Instant,
    period: Duration,
    /// Time before each deadline spent busy-waiting instead of sleeping.
    pub spin: Duration,
    /// Added to the deadlines after a re-base (ns).
    offset_ns: u64,
    hint: Option<CycleHint>,
}

/// When the next cycle should start, as the bus says (ethercrab's `next_cycle_wait` after
/// the exchange); shared between [`DcPaced`] and [`WallClock::aligned`]. Taken once per
/// cycle.
pub type CycleHint = std::rc::Rc<std::cell::Cell<Option<Instant>>>;

/// [`EthercatIo`](crate::ethercat::EthercatIo) that records ethercrab's DC-aligned wait
/// ([`EthercatIo::next_cycle_wait`](crate::ethercat::EthercatIo::next_cycle_wait),
/// measured from the start of the exchange, as ethercrab's examples use it) into a
/// [`CycleHint`] for [`WallClock::aligned`]. Without DC there is no hint and the wall clock
/// keeps its own period.
pub struct DcPaced<'a, const M: usize> {
    /// The bus.
    pub io: crate::ethercat::EthercatIo<'a, M>,
    hint: CycleHint,
}

impl<'a, const M: usize> DcPaced<'a, M> {
    /// Wraps `io`; the returned hint goes to [`WallClock::aligned`].
    pub fn new(io: crate::ethercat::EthercatIo<'a, M>) -> (Self, CycleHint) {
        let hint = CycleHint::default();
        (
            DcPaced {
                io,
                hint: hint.clone(),
            },
            hint,
        )
    }
}

impl<const M: usize> Io<M> for DcPaced<'_, M> {
    fn read(
        &mut self,
        measured: &mut Measurements<M>,
        health: &mut Health<M>,
    ) -> Result<(), crate::io::IoError> {
        let before = Instant::now();
        self.io.read(measured, health)?;
        if let Some(wait) = self.io.next_cycle_wait() {
            self.hint.set(Some(before + wait));
        }
        Ok(())
    }

    fn write(&mut self, command: &Command<M>) -> Result<(), crate::io::IoError> {
        self.io.write(command)
    }
}

impl WallClock {
    /// A wall clock of period `period`, starting now.
    pub fn new(period: Duration) -> Self {
        WallClock {
            start: Instant::now(),
            period,
            spin: Duration::from_micros(100),
            offset_ns: 0,
            hint: None,
        }
    }

    /// A wall clock whose deadlines follow `hint` when it is set (a hint more than two
    /// periods ahead, or none, falls back to the own period).
    pub fn aligned(period: Duration, hint: CycleHint) -> Self {
        WallClock {
            hint: Some(hint),
            ..WallClock::new(period)
        }
    }

    fn elapsed_ns(&self) -> u64 {
        u64::try_from(self.start.elapsed().as_nanos()).unwrap_or(u64::MAX)
    }
}

impl CycleClock for WallClock {
    fn start_cycle(&mut self, k: u64) -> CycleStart {
        let period_ns = self.period_ns();
        let mut deadline = k.saturating_mul(period_ns).saturating_add(self.offset_ns);
        let now = self.elapsed_ns();
        if let Some(at) = self.hint.as_ref().and_then(|h| h.take()) {
            let at = u64::try_from(at.saturating_duration_since(self.start).as_nanos())
                .unwrap_or(u64::MAX);
            if at <= now.saturating_add(2 * period_ns) {
                deadline = at;
                // Later periodic deadlines continue from the aligned one.
                self.offset_ns = at.saturating_sub(k.saturating_mul(period_ns));
            }
        }
        if now < deadline {
            let wait = Duration::from_nanos(deadline - now);
            if wait > self.spin {
                std::thread::sleep(wait - self.spin);
            }
            while self.elapsed_ns() < deadline {
                std::hint::spin_loop();
            }
        }
        let now = self.elapsed_ns();
        let late = now.saturating_sub(deadline);
        if late > period_ns {
            // Re-base: the next deadline is one period from now.
            self.offset_ns = now.saturating_sub(k.saturating_mul(period_ns));
        }
        CycleStart {
            time_ns: now,
            late_ns: late,
        }
    }

    fn now_ns(&mut self) -> u64 {
        self.elapsed_ns()
    }

    fn period_ns(&self) -> u64 {
        u64::try_from(self.period.as_nanos()).unwrap_or(u64::MAX)
    }

    fn is_simulated(&self) -> bool {
        false
    }
}

// ---------------------------------------------------------------------------------------
// Options, results, errors
// ---------------------------------------------------------------------------------------

/// How to run.
#[derive(Clone, Copy, Debug)]
pub struct RunOptions {
    /// Trajectory time to run (s) once the drives are enabled; default the plan's
    /// duration ([`Plan::duration`]).
    pub duration: Option<f64>,
    /// Time allowed for the enable sequence (s); if the supervisor is not `Running` by
    /// then the run ends ([`Ending::NotEnabled`]). Default 2 s (the sequencer's own
    /// timeouts, 200 ms per transition and 3 fault resets, fire well before).
    pub start_allowance: f64,
    /// Time allowed for bringing the drives down at the end (s). Default 0.5 s.
    pub end_allowance: f64,
    /// The supervisor's configuration; default [`controller_config`] (from the plan's
    /// robot and limits, the controller's period and its parameters).
    pub supervisor: Option<Config>,
    /// Applied to that default configuration when `supervisor` is `None`: for tools that
    /// change a threshold and keep everything else as a real run has it
    /// (`sim/examples/supervised_runs.rs`).
    pub adjust_supervisor: Option<fn(&mut Config)>,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            duration: None,
            start_allowance: 2.0,
            end_allowance: 0.5,
            supervisor: None,
            adjust_supervisor: None,
        }
    }
}

/// Why the loop stopped.
#[derive(Clone, Debug, PartialEq)]
pub enum Ending {
    /// The trajectory ran to the end and the drives were brought down.
    Completed,
    /// The supervisor reached `Disabled` (a fault: hold, then disable).
    Disabled,
    /// The drives were not enabled within [`RunOptions::start_allowance`].
    NotEnabled,
    /// The backend failed (the message); the log holds the cycles before.
    Io(String),
}

/// The loop's phase (the supervisor's state, plus the runner's own end phase).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Supervisor `Starting` (code 0).
    Starting,
    /// Supervisor `Running` (1).
    Running,
    /// Supervisor `SafeHold` (2).
    SafeHold,
    /// Supervisor `Disabling` (3).
    Disabling,
    /// Supervisor `Disabled` (4).
    Disabled,
    /// The trajectory is done; the runner ramps the speeds to 0 and takes the drives to
    /// switch-on-disabled with the supervisor's [`Sequencer`] (quick stop, then disable
    /// voltage) (5).
    Ending,
}

impl Phase {
    /// The code in [`SupervisorTrace::phase`].
    pub const fn code(self) -> u8 {
        match self {
            Phase::Starting => 0,
            Phase::Running => 1,
            Phase::SafeHold => 2,
            Phase::Disabling => 3,
            Phase::Disabled => 4,
            Phase::Ending => 5,
        }
    }

    /// The phase of a code (unknown codes read as `Disabled`).
    pub const fn from_code(code: u8) -> Phase {
        match code {
            0 => Phase::Starting,
            1 => Phase::Running,
            2 => Phase::SafeHold,
            3 => Phase::Disabling,
            5 => Phase::Ending,
            _ => Phase::Disabled,
        }
    }

    /// Name for logs and tables.
    pub const fn name(self) -> &'static str {
        match self {
            Phase::Starting => "starting",
            Phase::Running => "running",
            Phase::SafeHold => "safe-hold",
            Phase::Disabling => "disabling",
            Phase::Disabled => "disabled",
            Phase::Ending => "ending",
        }
    }

    fn of(state: State) -> Phase {
        match state {
            State::Starting => Phase::Starting,
            State::Running => Phase::Running,
            State::SafeHold { .. } => Phase::SafeHold,
            State::Disabling { .. } => Phase::Disabling,
            State::Disabled => Phase::Disabled,
        }
    }
}

/// Per-cycle supervisor telemetry, column-wise like [`Log`] (same rows).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SupervisorTrace {
    /// Number of drives (entries per row of the per-drive columns).
    pub drives: usize,
    /// Cycle time (s, same as [`Log::time`]).
    pub time: Vec<f64>,
    /// [`Phase::code`] after the cycle.
    pub phase: Vec<u8>,
    /// Working counter expected.
    pub wkc_expected: Vec<u16>,
    /// Working counter returned (0 when the frame was lost).
    pub wkc: Vec<u16>,
    /// The cycle's work (ns): start to after the controller step, as the supervisor saw it
    /// (simulated: [`SimClock::work_ns`]).
    pub cycle_ns: Vec<u64>,
    /// Lateness of the cycle's start (ns).
    pub late_ns: Vec<u64>,
    /// Statusword per drive, `drives` per row.
    pub statusword: Vec<u16>,
    /// Controlword sent per drive, `drives` per row.
    pub controlword: Vec<u16>,
}

/// Wall-clock time of the loop's own work per cycle (read, controller, supervisor, write;
/// the pacing sleep excluded), measured in every mode for the summary only — the
/// supervisor never sees it in a simulated run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ComputeTime {
    /// Cycles measured.
    pub cycles: u64,
    /// Longest (ns).
    pub max_ns: u64,
    /// Sum (ns), for the mean.
    pub total_ns: u64,
}

impl ComputeTime {
    /// Mean per cycle (ns).
    pub fn mean_ns(&self) -> f64 {
        if self.cycles == 0 {
            0.0
        } else {
            self.total_ns as f64 / self.cycles as f64
        }
    }
}

/// Everything a run produced.
#[derive(Clone, Debug)]
pub struct RunResult {
    /// The run in `taut sim`'s form: names, metrics, events and the per-cycle [`Log`]
    /// (see the module docs for what differs).
    pub sim: SimResult,
    /// Whether the log's true-pose, tension and push columns are a simulated truth.
    pub has_truth: bool,
    /// Time (s, run time) at which the supervisor reached `Running` and the trajectory
    /// started; `None` if it never did.
    pub trajectory_start: Option<f64>,
    /// Why the loop stopped.
    pub ending: Ending,
    /// The supervisor's state at the end (it is not stepped in [`Phase::Ending`]).
    pub final_state: State,
    /// The loop's phase after the last cycle.
    pub final_phase: Phase,
    /// The first fault of the run (why the robot stopped), if any.
    pub stop_cause: Option<FaultRecord>,
    /// Every fault record, oldest first (times in ns of run time).
    pub faults: Vec<FaultRecord>,
    /// Records lost: the supervisor's log overflowed within a cycle, or
    /// [`FAULT_CAPACITY`] was reached.
    pub faults_dropped: u64,
    /// The supervisor's cycle statistics.
    pub stats: CycleStats,
    /// The largest value each plausibility signal reached while Running (the margins of
    /// the supervisor's plausibility checks in this run).
    pub plausibility: PlausibilityStats,
    /// The loop's own compute time.
    pub compute: ComputeTime,
    /// Per-cycle supervisor telemetry.
    pub trace: SupervisorTrace,
    /// Rows that did not fit in the preallocated log (should be 0).
    pub rows_dropped: u64,
    /// Control period (s).
    pub period: f64,
}

impl RunResult {
    /// Phase after cycle k.
    pub fn phase_at(&self, k: usize) -> Phase {
        Phase::from_code(self.trace.phase.get(k).copied().unwrap_or(4))
    }

    /// Time (s) of the first cycle whose phase is `phase`.
    pub fn first_time_in(&self, phase: Phase) -> Option<f64> {
        let code = phase.code();
        self.trace
            .phase
            .iter()
            .position(|&p| p == code)
            .and_then(|k| self.trace.time.get(k).copied())
    }
}

// ---------------------------------------------------------------------------------------
// The loop
// ---------------------------------------------------------------------------------------

/// The u_max (N) the plausibility checks' force bounds were chosen at (the paper robot's,
/// [`crate::supervisor::PlausibilityConfig::default`]); [`default_config`] scales them to a
/// robot's u_max.
pub const PLAUSIBILITY_REFERENCE_U_MAX: f64 = 120.0;

/// The supervisor's configuration for `robot` with force limits `limits` at period
/// `period_ns`: [`Config::new`] from the limits, with the robot's cables and drives
/// ([`Config::with_drive`]: the hold decelerates at the drives' limit, the tension
/// governor is on), the moment bound of the load-cell wrench check at u_max times the
/// body's characteristic length, the force bounds of the load-cell checks (wrench force
/// and jump, force step) scaled from the paper robot's by u_max / 120 N (a robot built
/// for ten times the tension takes ten times the push and steps ten times as large; the
/// paper robots keep 50 / 40 / 20 N), the enable-time bound from the weight, and a
/// calibrated description's length-drift bound.
pub fn default_config(robot: &Robot, limits: Limits, period_ns: u64) -> Config {
    let drive = robot.drive;
    let home = robot.home_coordinates();
    let shortest = taut_model::kinematics::lengths(robot, &home)
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    // Half the shortest cable at home: a stiffer cable than any the workspace has.
    let shortest = if shortest.is_finite() && shortest > 0.0 {
        0.5 * shortest
    } else {
        1.0
    };
    let acceleration = drive.max_motor_acceleration * drive.effective_radius() / drive.gear_ratio;
    let mut config = Config::new(limits.u_min, limits.u_max, period_ns).with_drive(
        robot.cable_stiffness,
        shortest,
        acceleration,
        drive.speed_loop_time_constant,
    );
    // The load cells' force bounds in proportion to the cables' rating.
    let scale = limits.u_max / PLAUSIBILITY_REFERENCE_U_MAX;
    if scale.is_finite() && scale > 0.0 {
        let reference = crate::supervisor::PlausibilityConfig::default();
        let p = &mut config.plausibility;
        p.wrench_force = reference.wrench_force * scale;
        p.wrench_jump = reference.wrench_jump * scale;
        p.force_step = reference.force_step * scale;
    }
    // Moments as the largest push at the longest lever: u_max at the characteristic
    // length.
    let arm = robot.characteristic_length();
    if arm.is_finite() && arm > 0.0 {
        config.plausibility.wrench_moment = limits.u_max * arm;
    }
    // At enable: 2 × a 10 % error of the weight (the gain part is per newton of the
    // tensions, PlausibilityConfig::wrench_at_enable_relative).
    let weight = robot.mass * robot.gravity;
    if weight.is_finite() && weight > 0.0 {
        config.plausibility.wrench_at_enable = 0.2 * weight;
    }
    // A calibrated description's length-drift bound (`[supervision] length_drift`).
    config.plausibility.length_drift = robot.length_drift;
    // The catch lets the cables anchored below their attachment (at home) go first.
    config.hold.catch.below = anchored_below(robot);
    config
}

/// The cables whose anchor is below their attachment point at home (bit i: cable i; the
/// world's z is up): they cannot lift the body ([`crate::supervisor::CatchConfig`]).
pub fn anchored_below(robot: &Robot) -> u64 {
    let pose = robot.pose(&robot.home_coordinates());
    taut_model::kinematics::cable_states(robot, &pose)
        .iter()
        .enumerate()
        .take(64)
        .filter(|(_, s)| s.unit[2] < 0.0)
        .fold(0, |mask, (i, _)| mask | (1 << i))
}

/// [`default_config`] for the controller that will run (what a run without an explicit
/// supervisor configuration uses). One with a drive-layer slack floor (the robust mode's,
/// `Params::slack_floor`) plans every cable at `max(u_min, floor)` or more — the
/// supervisor's least tension, which lets a description with u_min = 0 run supervised —
/// and holds a cable a push unloads at the floor, which the slack check must not call
/// slack ([`Config::with_slack_floor`]: its threshold becomes at most half the floor).
/// The paper mode (no floor) gets [`default_config`] as it is. Law C yields to a push by
/// design (F/K): its tracking bound is at least 1.5 × the largest push the load-cell
/// check lets through over the softest length stiffness (a 20 N push at K = 0.5 N/mm is
/// 40 mm of designed deviation, the default bound's; the default K ≈ 2 N/mm keeps the
/// 40 mm).
pub fn controller_config<const N: usize, const M: usize, C: CableController<N, M>>(
    robot: &Robot,
    limits: Limits,
    period_ns: u64,
    controller: &C,
) -> Config {
    let params = controller.params();
    let floor = params.slack_floor;
    let mut config =
        default_config(robot, planned_limits(limits, floor), period_ns).with_slack_floor(floor);
    if params.law == Law::Compliant {
        let softest = (0..N)
            .filter(|&k| !robot.dof.is_angle(k))
            .map(|k| params.stiffness[k])
            .fold(f64::INFINITY, f64::min);
        let p = &mut config.plausibility;
        let designed = COMPLIANCE_TRACKING_MARGIN * p.wrench_force / softest;
        if designed.is_finite() && designed > p.tracking_position {
            p.tracking_position = designed;
        }
    }
    config
}

/// The margin over law C's static yield to the largest accepted push (its peak under a
/// step push overshoots the static F/K by up to 20 %: 48 against 40 mm at 0.5 N/mm).
pub const COMPLIANCE_TRACKING_MARGIN: f64 = 1.5;

/// The force limits a controller plans in: `[max(u_min, slack_floor), u_max]` (the robust
/// mode's redistribution raises u_min to its drive layer's floor; a floor of 0, not
/// finite, or not below u_max leaves `limits` as they are).
pub fn planned_limits(limits: Limits, slack_floor: f64) -> Limits {
    if slack_floor.is_finite() && slack_floor > limits.u_min && slack_floor < limits.u_max {
        Limits {
            u_min: slack_floor,
            ..limits
        }
    } else {
        limits
    }
}

/// The model side of one cycle for the supervisor's plausibility checks
/// ([`ModelReport`]): the measured tensions' wrench and the stretch-compensated lengths
/// against the model at the controller's estimate, the tracking error, the workspace.
/// Allocation-free.
#[allow(clippy::too_many_arguments)]
fn model_report<const N: usize, const M: usize>(
    body: &Body,
    active: &[usize],
    angular: &[bool],
    workspace: &([f64; 3], [f64; 3]),
    raw_lengths: &[f64; M],
    measured: &Measurements<M>,
    out: &Output<N, M>,
    reference: &Reference<N>,
) -> ModelReport<M> {
    let mut spans = [0.0; M];
    let trig = body.trig(&out.pose);
    let wrench = body.cables(&out.pose, &out.rate, &trig, |i, l, _| {
        if let Some(s) = spans.get_mut(i) {
            *s = l;
        }
        measured.forces.get(i).copied().unwrap_or(0.0)
    });
    let mut r = [0.0; N];
    body.residual(&wrench, &reference.xdd, &mut r);
    let mut residual = [0.0; 6];
    let mut disturbance_estimate = [0.0; 6];
    let mut pose = [0.0; 6];
    let (mut position_error, mut angle_error, mut angle) = (0.0f64, 0.0f64, 0.0f64);
    for (k, &c) in active.iter().enumerate().take(N) {
        residual[c] = r[k];
        disturbance_estimate[c] = out.disturbance[k];
        pose[c] = out.pose[k];
        let e = (out.pose[k] - reference.x[k]).abs();
        let e = if e.is_nan() { f64::INFINITY } else { e };
        if angular.get(k).copied().unwrap_or(false) {
            angle_error = angle_error.max(e);
            angle = angle.max(if out.pose[k].is_nan() {
                f64::INFINITY
            } else {
                out.pose[k].abs()
            });
        } else {
            position_error = position_error.max(e);
        }
    }
    let (lo, hi) = workspace;
    let mut workspace_excess = f64::NEG_INFINITY;
    for &k in active.iter().filter(|&&c| c < 3) {
        let p = pose[k];
        let excess = if p.is_nan() {
            f64::INFINITY
        } else {
            (lo[k] - p).max(p - hi[k])
        };
        workspace_excess = workspace_excess.max(excess);
    }
    let length_residual: [f64; M] = core::array::from_fn(|i| measured.lengths[i] - spans[i]);
    // The spans' rates along the reference (for the governor: the motion the trajectory
    // asks the cables to follow).
    let mut planned_span_rates = [0.0; M];
    let planned_trig = body.trig(&reference.x);
    body.cables(&reference.x, &reference.xd, &planned_trig, |i, _, rate| {
        if let Some(p) = planned_span_rates.get_mut(i) {
            *p = rate;
        }
        0.0
    });
    ModelReport {
        encoder_lengths: *raw_lengths,
        commanded_forces: out.forces,
        length_residual,
        residual,
        disturbance_estimate,
        position_error,
        angle_error,
        workspace_excess,
        angle,
        infeasible: out.status == Status::Infeasible,
        controller_fault: out.status.is_fault().then_some(out.status as u8),
        planned_span_rates,
    }
}

/// Pushes `values` if the column has room (never reallocates).
fn put<T: Copy>(column: &mut Vec<T>, values: &[T]) {
    if column.capacity() - column.len() >= values.len() {
        column.extend_from_slice(values);
    }
}

/// The loop for a controller of known dimensions; build with [`Runner::new`], run over
/// any backend with [`Runner::run`].
pub struct Runner<'s, const N: usize, const M: usize, C: CableController<N, M>> {
    plan: Plan<'s>,
    controller: C,
    config: Config,
    duration: f64,
    options: RunOptions,
}

impl<'s, const N: usize, const M: usize, C: CableController<N, M>> Runner<'s, N, M, C> {
    /// The loop of `controller` (the robot's generated controller with the run's
    /// parameters) along `plan`'s reference trajectory (checked by the caller). Checks the
    /// dimensions against the description, the duration and the supervisor's
    /// configuration.
    pub fn new(plan: Plan<'s>, controller: C, options: &RunOptions) -> Result<Self, RunError> {
        let robot = plan.robot;
        if robot.n() != N || robot.m() != M {
            return Err(RunError::Dimensions {
                robot: robot.name.clone(),
                n: N,
                m: M,
                n_description: robot.n(),
                m_description: robot.m(),
            });
        }
        let duration = options.duration.unwrap_or(plan.duration);
        if !(duration.is_finite() && duration > 0.0) {
            return Err(RunError::Duration(duration));
        }
        let period_ns = (controller.period() * 1e9).round().max(1.0) as u64;
        let config = match options.supervisor {
            Some(config) => {
                config.validate()?;
                config
            }
            None => {
                let mut config = controller_config(robot, plan.limits, period_ns, &controller);
                if let Some(adjust) = options.adjust_supervisor {
                    adjust(&mut config);
                }
                config.validate().map_err(|source| RunError::Limits {
                    u_min: plan.limits.u_min,
                    u_max: plan.limits.u_max,
                    source,
                })?;
                config
            }
        };
        // The log is reserved up front: refuse a run whose log would not fit.
        let cycles = (duration + options.start_allowance.max(0.0) + options.end_allowance.max(0.0))
            / controller.period()
            + 2.0 * (config.hold.hold_time_ns + config.disable_timeout_ns) as f64
                / period_ns as f64;
        let bytes = cycles * Self::row_bytes() as f64;
        if bytes.is_nan() || bytes > MAX_LOG_BYTES as f64 {
            return Err(RunError::TooLong {
                duration,
                max: duration * MAX_LOG_BYTES as f64 / bytes,
            });
        }
        Ok(Runner {
            plan,
            controller,
            config,
            duration,
            options: *options,
        })
    }

    /// Bytes of log and trace per cycle.
    const fn row_bytes() -> usize {
        8 * (6 * N + 5 * M + 1) + 1 + (8 + 1 + 2 + 2 + 8 + 8 + 4 * M)
    }

    /// The supervisor's configuration in force.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// The control period (s).
    pub fn period(&self) -> f64 {
        self.controller.period()
    }

    /// Runs the loop over `io`, paced by `clock`, until the trajectory is done, the
    /// supervisor has disabled the drives, the enable sequence did not finish, or `io`
    /// failed. Never panics; does not allocate inside the loop.
    pub fn run<I: Io<M>, K: CycleClock>(mut self, io: &mut I, clock: &mut K) -> RunResult {
        let plan = self.plan;
        let robot = plan.robot;
        let active = robot.dof.active();
        let home = robot.home_coordinates();
        let home_q: [f64; N] = core::array::from_fn(|k| home.get(k).copied().unwrap_or(0.0));
        let period = self.controller.period();
        let period_ns = clock.period_ns();
        let cfg = self.config;
        let duration = self.duration;
        let start_cycles = (self.options.start_allowance.max(0.0) / period).ceil() as u64;
        let end_cycles = (self.options.end_allowance.max(0.0) / period).ceil() as u64 + 1;
        let hold_cycles = (cfg.hold.hold_time_ns + cfg.disable_timeout_ns) / period_ns.max(1) + 2;
        let run_cycles = (duration / period).round() as u64;
        // The most cycles the run can have: start, trajectory (or a fault's hold and
        // disabling, whichever is longer), end.
        let max_cycles = start_cycles + run_cycles.max(hold_cycles) + end_cycles + hold_cycles;
        let rows = usize::try_from(max_cycles).unwrap_or(usize::MAX / 64);

        let mut log = Log::preallocated(robot, rows);
        let mut trace = SupervisorTrace {
            drives: M,
            ..SupervisorTrace::default()
        };
        trace.time.reserve_exact(rows);
        trace.phase.reserve_exact(rows);
        trace.wkc_expected.reserve_exact(rows);
        trace.wkc.reserve_exact(rows);
        trace.cycle_ns.reserve_exact(rows);
        trace.late_ns.reserve_exact(rows);
        trace.statusword.reserve_exact(rows * M);
        trace.controlword.reserve_exact(rows * M);
        let mut faults: Vec<FaultRecord> = Vec::with_capacity(FAULT_CAPACITY);
        let mut faults_dropped = 0u64;
        let mut rows_dropped = 0u64;
        let mut events = Events {
            slack_cycles_per_cable: vec![0; M],
            ..Events::default()
        };

        // The model for the plausibility checks (built before the loop: it allocates).
        let body = Body::new(robot);
        let angular: Vec<bool> = (0..N).map(|k| robot.dof.is_angle(k)).collect();
        let workspace = robot.workspace_box();
        let mut supervisor = match Supervisor::<M>::new(cfg, 0) {
            Ok(s) => s,
            Err(e) => {
                // Validated in `new`; kept as an ending rather than a panic.
                return self.finish_early(log, trace, Ending::Io(e.to_string()));
            }
        };

        let mut measured = Measurements {
            lengths: [0.0; M],
            cable_rates: [0.0; M],
            forces: [0.0; M],
        };
        let mut health = Health::<M>::default();
        let mut al = [supervisor::AlState::Unknown(0); MAX_DEVICES];
        let mut stretch: Option<StretchCompensation<M>> = None;
        let ea = robot.cable_stiffness;
        let mut t_run: Option<f64> = None;
        let mut has_truth = true;
        let (mut cmd_min, mut cmd_max) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut compute = ComputeTime::default();
        let nan_n = [f64::NAN; N];
        let nan_m = [f64::NAN; M];
        // The end phase.
        let mut ending_since: Option<u64> = None;
        let mut sequencers = [Sequencer::new(cfg.sequencer); M];
        let mut last_sent = Command::<M>::idle();
        let dv = cfg.hold.decel_limit * period;
        let mut result_ending = Ending::Completed;
        let mut stop = false;
        let mut final_phase = Phase::Starting;
        // The first row after the controller drove the robot (a fault's hold, or the end
        // phase): the metrics cover the rows before it.
        let mut end_row: Option<usize> = None;

        let mut k: u64 = 0;
        loop {
            if k >= max_cycles {
                result_ending = if t_run.is_some() {
                    Ending::Completed
                } else {
                    Ending::NotEnabled
                };
                break;
            }
            let mut start = clock.start_cycle(k);
            let stall = io.stall_ns();
            if stall > 0 {
                // The (simulated) host froze before this cycle: its start is that much
                // later.
                clock.skip_ns(stall);
                start = clock.start_cycle(k);
            }
            let work = Instant::now();
            let t = start.time_ns as f64 * 1e-9;
            if let Err(e) = io.read(&mut measured, &mut health) {
                result_ending = Ending::Io(e.to_string());
                break;
            }

            // Truth at the cycle's start, before the plant moves on.
            let room = log.time.capacity() > log.time.len();
            match io.truth() {
                Some(truth) if truth.q.len() == N && truth.tensions.len() == M => {
                    if room {
                        put(&mut log.pose, truth.q);
                        put(&mut log.tension, truth.tensions);
                        if truth.push.len() == N {
                            put(&mut log.disturbance, truth.push);
                        } else {
                            put(&mut log.disturbance, &nan_n);
                        }
                    }
                    let mut slack = false;
                    for (i, &u) in truth.tensions.iter().enumerate() {
                        if u <= 0.0 {
                            slack = true;
                            if let Some(c) = events.slack_cycles_per_cable.get_mut(i) {
                                *c += 1;
                            }
                        }
                    }
                    if slack {
                        events.slack_cycles += 1;
                        events.first_slack.get_or_insert(t);
                    }
                }
                _ => {
                    has_truth = false;
                    if room {
                        put(&mut log.pose, &nan_n);
                        put(&mut log.tension, &nan_m);
                        put(&mut log.disturbance, &nan_n);
                    }
                }
            }

            // Raw encoder lengths, before the stretch compensation; the encoder zero used is
            // the first complete reading (the encoders are zeroed on it: the plant's own zero
            // in a dry run, `rezero` on hardware).
            if room {
                put(&mut log.encoder_length, &measured.lengths);
            }
            let raw_lengths = measured.lengths;
            if log.encoder_zero.is_empty()
                && health.wkc_ok()
                && measured.lengths.iter().all(|l| l.is_finite())
            {
                log.encoder_zero.extend_from_slice(&measured.lengths);
            }
            if plan.stretch_compensation {
                // The encoders were zeroed at home under the first load-cell readings (of
                // the first complete exchange: a lost frame's readings are stale).
                if stretch.is_none()
                    && health.wkc_ok()
                    && measured.forces.iter().all(|f| f.is_finite())
                {
                    stretch = Some(StretchCompensation::zeroed_at(
                        measured.lengths,
                        measured.forces,
                        ea,
                    ));
                }
                if let Some(comp) = &stretch {
                    comp.apply(&mut measured.lengths, &measured.forces);
                }
            }

            let tau = match t_run {
                Some(t0) => t - t0,
                None => {
                    // Until the drives are enabled the body stands at home: the controller
                    // starts over every cycle, as the simulator starts it.
                    self.controller.reset(home_q);
                    0.0
                }
            };
            let point = plan.reference.sample(tau);
            let (x, xd, xdd, xddd) = point.restrict::<N>(active);
            let reference = Reference { x, xd, xdd, xddd };
            let out: Output<N, M> = self.controller.step(&measured, &reference);
            let model = model_report(
                &body,
                active,
                &angular,
                &workspace,
                &raw_lengths,
                &measured,
                &out,
                &reference,
            );
            let cycle_ns = clock.now_ns().saturating_sub(start.time_ns);

            let exchange = if health.exchange == Exchange::Ok {
                Wkc {
                    expected: health.wkc_expected,
                    actual: health.wkc,
                }
            } else {
                // Lost or failed: nothing came back, whatever was expected.
                Wkc {
                    expected: health.wkc_expected.max(1),
                    actual: 0,
                }
            };
            let exchanges = [exchange];
            let devices = health.devices.min(MAX_DEVICES);
            al[..devices].copy_from_slice(&health.al_states[..devices]);
            let load_cells: [LoadCell; M] = core::array::from_fn(|i| LoadCell {
                status: health.load_cell_status[i],
                force: measured.forces[i],
            });

            let phase;
            let command = if let Some(since) = ending_since {
                // The trajectory is done: bring the drives down ourselves.
                phase = Phase::Ending;
                let mut c = Command::<M>::idle();
                let mut all_off = true;
                for (i, sequencer) in sequencers.iter_mut().enumerate() {
                    let sw = health.statusword[i];
                    c.controlword[i] = sequencer.step(sw, Goal::Disabled).controlword;
                    c.cable_speed[i] = supervisor::ramp(last_sent.cable_speed[i], 0.0, dv);
                    all_off &= supervisor::DriveState::decode(sw)
                        .is_some_and(supervisor::DriveState::is_power_disabled);
                }
                if all_off || k.saturating_sub(since) >= end_cycles {
                    // Log and send this cycle, then stop.
                    result_ending = Ending::Completed;
                    stop = true;
                }
                c
            } else {
                let report = CycleReport {
                    time_ns: start.time_ns,
                    cycle_duration_ns: cycle_ns,
                    overran: start.late_ns.saturating_add(cycle_ns) > period_ns,
                    exchanges: &exchanges,
                    al_states: &al[..devices],
                    statuswords: health.statusword,
                    load_cells,
                    commanded_speed: out.cable_speed,
                    measured_speed: measured.cable_rates,
                    model: Some(&model),
                };
                let outputs: Outputs<M> = *supervisor.step(&report);
                for record in supervisor.drain_faults() {
                    if faults.len() < faults.capacity() {
                        faults.push(record);
                    } else {
                        faults_dropped += 1;
                    }
                }
                phase = Phase::of(outputs.state);
                if phase == Phase::Running && t_run.is_none() {
                    t_run = Some(t);
                }
                Command {
                    cable_speed: outputs.cable_speed,
                    controlword: outputs.controlwords,
                }
            };

            if end_row.is_none() && t_run.is_some() && phase != Phase::Running {
                end_row = Some(log.len());
            }
            // Log the cycle (the truth columns are in already).
            if room {
                log.time.push(t);
                put(&mut log.desired, &x);
                put(&mut log.estimated, &out.pose);
                put(&mut log.commanded_force, &out.forces);
                put(&mut log.measured_force, &measured.forces);
                put(&mut log.cable_speed, &command.cable_speed);
                put(&mut log.wrench, &out.wrench);
                put(&mut log.disturbance_estimate, &out.disturbance);
                put(&mut log.status, &[out.status as u8]);
                put(&mut trace.time, &[t]);
                put(&mut trace.phase, &[phase.code()]);
                put(&mut trace.wkc_expected, &[exchange.expected]);
                put(&mut trace.wkc, &[exchange.actual]);
                put(&mut trace.cycle_ns, &[cycle_ns]);
                put(&mut trace.late_ns, &[start.late_ns]);
                put(&mut trace.statusword, &health.statusword);
                put(&mut trace.controlword, &command.controlword);
            } else {
                rows_dropped += 1;
            }
            events.cycles += 1;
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
            if !out.status.is_fault() && phase == Phase::Running {
                for &u in &out.forces {
                    cmd_min = cmd_min.min(u);
                    cmd_max = cmd_max.max(u);
                }
            }

            if let Err(e) = io.write(&command) {
                result_ending = Ending::Io(e.to_string());
                break;
            }
            last_sent = command;
            final_phase = phase;
            let spent = u64::try_from(work.elapsed().as_nanos()).unwrap_or(u64::MAX);
            compute.cycles += 1;
            compute.max_ns = compute.max_ns.max(spent);
            compute.total_ns = compute.total_ns.saturating_add(spent);

            if stop {
                break;
            }
            if phase == Phase::Disabled {
                result_ending = Ending::Disabled;
                break;
            }
            if ending_since.is_none() {
                if let Some(t0) = t_run {
                    // As the simulator: cycles at τ = 0, T, …, duration − T.
                    if phase == Phase::Running && t - t0 + 1.5 * period >= duration {
                        ending_since = Some(k + 1);
                    }
                } else if k + 1 >= start_cycles && phase == Phase::Starting {
                    result_ending = Ending::NotEnabled;
                    break;
                }
            }
            k += 1;
        }

        let from = t_run.unwrap_or(0.0) + plan.metrics_from;
        let mut view = truncated(&log, end_row.unwrap_or(log.len()));
        if !has_truth {
            // No truth: the estimate against the plan.
            view.pose.clone_from(&view.estimated);
        }
        let (errors, samples) = view.errors(from);
        // Force extremes over the trajectory's cycles: the truth, else the load cells.
        let forces = if has_truth {
            &view.tension
        } else {
            &view.measured_force
        };
        let (force_min, force_max) = forces
            .iter()
            .filter(|u| u.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &u| {
                (lo.min(u), hi.max(u))
            });
        let finite_or_nan = |v: f64| if v.is_finite() { v } else { f64::NAN };
        let metrics = Metrics {
            errors,
            force_min: finite_or_nan(force_min),
            force_max: finite_or_nan(force_max),
            commanded_force_min: finite_or_nan(cmd_min),
            commanded_force_max: finite_or_nan(cmd_max),
            from,
            samples,
        };
        faults_dropped += u64::from(supervisor.log().dropped());
        let mut result = RunResult {
            sim: SimResult {
                scenario: plan.name.to_string(),
                robot: robot.name.clone(),
                trajectory: plan.reference.description().to_string(),
                limits: (plan.limits.u_min, plan.limits.u_max),
                law: crate::log::law_name(self.controller.params().law).to_string(),
                metrics,
                events,
                supervision: None,
                log,
            },
            has_truth,
            trajectory_start: t_run,
            ending: result_ending,
            final_state: supervisor.state(),
            final_phase,
            stop_cause: supervisor.stop_cause(),
            faults,
            faults_dropped,
            stats: *supervisor.stats(),
            plausibility: *supervisor.plausibility_stats(),
            compute,
            trace,
            rows_dropped,
            period,
        };
        result.sim.supervision = Some(supervision(&result));
        result
    }

    fn finish_early(self, log: Log, trace: SupervisorTrace, ending: Ending) -> RunResult {
        let plan = self.plan;
        RunResult {
            sim: SimResult {
                scenario: plan.name.to_string(),
                robot: plan.robot.name.clone(),
                trajectory: plan.reference.description().to_string(),
                limits: (plan.limits.u_min, plan.limits.u_max),
                law: crate::log::law_name(self.controller.params().law).to_string(),
                metrics: Metrics {
                    errors: Vec::new(),
                    force_min: f64::NAN,
                    force_max: f64::NAN,
                    commanded_force_min: f64::NAN,
                    commanded_force_max: f64::NAN,
                    from: 0.0,
                    samples: 0,
                },
                events: Events::default(),
                supervision: None,
                log,
            },
            has_truth: false,
            trajectory_start: None,
            ending,
            final_state: State::Starting,
            final_phase: Phase::Starting,
            stop_cause: None,
            faults: Vec::new(),
            faults_dropped: 0,
            stats: CycleStats::new(),
            plausibility: PlausibilityStats::default(),
            compute: ComputeTime::default(),
            trace,
            rows_dropped: 0,
            period: self.controller.period(),
        }
    }
}

/// The first `rows` rows of a log (for the metrics: the hold or end phase left out).
fn truncated(log: &Log, rows: usize) -> Log {
    let rows = rows.min(log.len());
    let (n, m) = (log.coordinates.len(), log.cables.len());
    let cut = |v: &Vec<f64>, w: usize| v.get(..rows * w).unwrap_or(v).to_vec();
    Log {
        coordinates: log.coordinates.clone(),
        angular: log.angular.clone(),
        cables: log.cables.clone(),
        time: cut(&log.time, 1),
        pose: cut(&log.pose, n),
        desired: cut(&log.desired, n),
        estimated: cut(&log.estimated, n),
        tension: cut(&log.tension, m),
        commanded_force: cut(&log.commanded_force, m),
        measured_force: cut(&log.measured_force, m),
        encoder_length: cut(&log.encoder_length, m),
        encoder_zero: log.encoder_zero.clone(),
        cable_speed: cut(&log.cable_speed, m),
        wrench: cut(&log.wrench, n),
        disturbance: cut(&log.disturbance, n),
        disturbance_estimate: cut(&log.disturbance_estimate, n),
        status: log.status.get(..rows).unwrap_or(&log.status).to_vec(),
    }
}

// ---------------------------------------------------------------------------------------
// The EtherCAT backend
// ---------------------------------------------------------------------------------------

/// What the supervisor did in `result`, in words and numbers (no injected fault: the
/// simulator adds its own, [`Supervision::injected`] and [`Supervision::reaction`]).
pub fn supervision(result: &RunResult) -> Supervision {
    let cables = &result.sim.log.cables;
    Supervision {
        injected: Vec::new(),
        ending: ending_text(&result.ending),
        stop_cause: result.stop_cause.map(|r| describe_fault(&r, cables)),
        faults: result
            .faults
            .iter()
            .map(|r| describe_fault(r, cables))
            .collect(),
        hold_from: result.first_time_in(Phase::SafeHold),
        reaction: None,
    }
}

/// A fault record in words: `t = 5.0010 s: ForceStep (cable 1): ForceStep { … }`, with
/// the cause's hint ([`crate::supervisor::Cause::hint`]) after ` — ` where it has one.
pub fn describe_fault(record: &FaultRecord, cables: &[String]) -> String {
    let cable = record
        .cause
        .cable()
        .and_then(|i| cables.get(usize::from(i)))
        .map_or_else(String::new, |c| format!(" (cable {c})"));
    let hint = record
        .cause
        .hint()
        .map_or_else(String::new, |h| format!(" — {h}"));
    format!(
        "t = {:.4} s: {:?}{cable}: {:?}{hint}",
        record.time_ns as f64 * 1e-9,
        record.cause.check(),
        record.cause
    )
}

/// How a run ended, in words.
pub fn ending_text(e: &Ending) -> String {
    match e {
        Ending::Completed => "completed; drives brought down".to_string(),
        Ending::Disabled => "stopped by the supervisor (hold, then disabled)".to_string(),
        Ending::NotEnabled => "drives not enabled in time".to_string(),
        Ending::Io(m) => format!("backend failed: {m}"),
    }
}

struct OnEthercat<'a, 'm> {
    md: &'a ethercrab::MainDevice<'m>,
    hardware: &'a Hardware,
    plan: Plan<'a>,
    options: &'a RunOptions,
    bring_up: &'a BringUpOptions,
}

impl ControllerVisitor for OnEthercat<'_, '_> {
    type Output = Result<RunResult, RunError>;

    fn visit<const N: usize, const M: usize, C: CableController<N, M>>(
        self,
        controller: C,
    ) -> Self::Output {
        let runner = Runner::<N, M, C>::new(self.plan, controller, self.options)?;
        let robot = self.plan.robot;
        let home = robot.home_coordinates();
        let lengths = taut_model::kinematics::lengths(robot, &home);
        let home_lengths: [f64; M] =
            core::array::from_fn(|i| lengths.get(i).copied().unwrap_or(0.0));
        let mut options = *self.bring_up;
        options.period = Duration::from_nanos(runner.config().period_ns);
        let mut io = futures_lite::future::block_on(bring_up::<M>(
            self.md,
            self.hardware,
            robot,
            home_lengths,
            &options,
        ))?;
        // Zero the encoders again on one full exchange in OP (the bring-up zeroes them on
        // the inputs of its last cycle, which a drive may not have filled yet).
        let mut measured = Measurements {
            lengths: home_lengths,
            cable_rates: [0.0; M],
            forces: [0.0; M],
        };
        let mut health = Health::<M>::default();
        if io.read(&mut measured, &mut health).is_ok() && health.wkc_ok() {
            io.rezero(home_lengths);
        }
        let (mut io, hint) = DcPaced::new(io);
        let mut clock = WallClock::aligned(options.period, hint);
        let result = runner.run(&mut io, &mut clock);
        // Back to INIT; a failure here does not hide the run's result.
        let _ = futures_lite::future::block_on(io.io.shutdown());
        Ok(result)
    }
}

/// The run on the robot over the network interface `iface` (ethercrab's raw-socket
/// transport, which needs `CAP_NET_RAW`: run as root or `setcap cap_net_raw,cap_net_admin=eip`
/// the binary): the socket opened ([`crate::ethercat::spawn_raw_socket`]; its error names
/// `CAP_NET_RAW` or a missing interface), then [`run_ethercat`] with the hardware's 1 ms
/// defaults ([`BringUpOptions::default`], ethercrab's default timeouts). The frame storage
/// is leaked and the TX/RX thread runs until the process ends: call it once per process.
///
/// The plan's trajectory must have been checked against the wrench-feasible workspace
/// before (taut-sim's `trajectory::check_feasible`; `taut run` does).
pub fn run_on_interface(
    iface: &str,
    hardware: &Hardware,
    plan: Plan<'_>,
    overrides: &ControllerOverrides,
    options: &RunOptions,
) -> Result<RunResult, RunError> {
    let storage = crate::ethercat::leak_storage();
    let (tx, rx, pdu_loop) = storage.try_split().map_err(|()| BusError::Interface {
        iface: iface.to_string(),
        source: std::io::Error::other("ethercrab's frame storage was already split"),
    })?;
    let _txrx = crate::ethercat::spawn_raw_socket(iface, tx, rx)?;
    let md = ethercrab::MainDevice::new(
        pdu_loop,
        ethercrab::Timeouts::default(),
        ethercrab::MainDeviceConfig::default(),
    );
    run_ethercat(
        &md,
        hardware,
        plan,
        overrides,
        options,
        &BringUpOptions::default(),
    )
}

/// The run on the robot: the robot's current compiled controller with `overrides` (its
/// parameters validated first, as in simulation), the bus brought up on `md` (whose
/// transport must be running, e.g. [`crate::ethercat::spawn_raw_socket`]) as `hardware`
/// describes it, the encoders zeroed with the body at home, then the loop over
/// [`crate::ethercat::EthercatIo`] on the wall clock along `plan`, and the segment taken
/// back to INIT. The plan's trajectory must have been checked before, as for
/// [`run_on_interface`].
pub fn run_ethercat(
    md: &ethercrab::MainDevice<'_>,
    hardware: &Hardware,
    plan: Plan<'_>,
    overrides: &ControllerOverrides,
    options: &RunOptions,
    bring_up: &BringUpOptions,
) -> Result<RunResult, RunError> {
    // The overridden parameters validated first, as in simulation.
    crate::controllers::dispatch_compiled(
        plan.robot,
        overrides,
        crate::controllers::ValidateParams,
    )?
    .map_err(|source| RunError::Params { source })?;
    crate::controllers::dispatch_compiled(
        plan.robot,
        overrides,
        OnEthercat {
            md,
            hardware,
            plan,
            options,
            bring_up,
        },
    )?
}

// ---------------------------------------------------------------------------------------
// Output files
// ---------------------------------------------------------------------------------------

fn io_error(path: &Path) -> impl Fn(std::io::Error) -> RunError + '_ {
    move |source| RunError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes the log as CSV with `taut sim`'s columns ([`crate::log::write_csv_to`]);
/// non-finite values (the missing truth on hardware) become empty cells.
pub fn write_csv(result: &RunResult, path: &Path) -> Result<(), RunError> {
    let mut bytes = Vec::new();
    crate::log::write_csv_to(&result.sim.log, &mut bytes).map_err(io_error(path))?;
    let text = String::from_utf8_lossy(&bytes);
    let file = std::fs::File::create(path).map_err(io_error(path))?;
    let mut w = std::io::BufWriter::new(file);
    for line in text.lines() {
        let mut first = true;
        for field in line.split(',') {
            if !first {
                w.write_all(b",").map_err(io_error(path))?;
            }
            first = false;
            if !matches!(field, "NaN" | "inf" | "-inf") {
                w.write_all(field.as_bytes()).map_err(io_error(path))?;
            }
        }
        w.write_all(b"\n").map_err(io_error(path))?;
    }
    w.flush().map_err(io_error(path))
}

/// Writes the supervisor telemetry as CSV: `t, phase, wkc_expected, wkc, cycle_ns,
/// late_ns`, then `statusword_<cable>` and `controlword_<cable>` (hex) per drive.
pub fn write_trace_csv(result: &RunResult, path: &Path) -> Result<(), RunError> {
    let e = io_error(path);
    let file = std::fs::File::create(path).map_err(&e)?;
    let mut w = std::io::BufWriter::new(file);
    let tr = &result.trace;
    let cables = &result.sim.log.cables;
    let mut header = String::from("t,phase,wkc_expected,wkc,cycle_ns,late_ns");
    for prefix in ["statusword", "controlword"] {
        for c in cables {
            header.push_str(&format!(",{prefix}_{c}"));
        }
    }
    writeln!(w, "{header}").map_err(&e)?;
    let m = tr.drives;
    let rows = [
        tr.time.len(),
        tr.phase.len(),
        tr.wkc_expected.len(),
        tr.wkc.len(),
        tr.cycle_ns.len(),
        tr.late_ns.len(),
    ]
    .into_iter()
    .min()
    .unwrap_or(0);
    for k in 0..rows {
        write!(
            w,
            "{},{},{},{},{},{}",
            tr.time[k],
            Phase::from_code(tr.phase[k]).name(),
            tr.wkc_expected[k],
            tr.wkc[k],
            tr.cycle_ns[k],
            tr.late_ns[k]
        )
        .map_err(&e)?;
        for block in [&tr.statusword, &tr.controlword] {
            for v in block.get(k * m..(k + 1) * m).unwrap_or(&[]) {
                write!(w, ",{v:#06x}").map_err(&e)?;
            }
        }
        writeln!(w).map_err(&e)?;
    }
    w.flush().map_err(&e)
}

/// Writes the fault records as CSV: `t_s, check, cable, cause` (the cause in Rust's
/// debug form, with every value that tripped it).
pub fn write_faults_csv(result: &RunResult, path: &Path) -> Result<(), RunError> {
    let e = io_error(path);
    let file = std::fs::File::create(path).map_err(&e)?;
    let mut w = std::io::BufWriter::new(file);
    writeln!(w, "t_s,check,cable,cause").map_err(&e)?;
    for r in &result.faults {
        let cable = r
            .cause
            .cable()
            .and_then(|i| result.sim.log.cables.get(usize::from(i)).cloned())
            .unwrap_or_default();
        writeln!(
            w,
            "{},{:?},{},\"{:?}\"",
            r.time_ns as f64 * 1e-9,
            r.cause.check(),
            cable,
            r.cause
        )
        .map_err(&e)?;
    }
    w.flush().map_err(&e)
}
