//! The [`Supervisor`]: checks every cycle's report, runs the fault reaction and produces
//! the controlwords and cable speeds to send.

use super::cia402::{
    CW_DISABLE_VOLTAGE, CW_ENABLE_OPERATION, CW_QUICK_STOP, DriveState, Goal, Sequencer,
    SequencerStatus,
};
use super::config::{Config, ConfigError};
use super::fault::{Cause, Drain, FaultLog, FaultRecord};
use super::governor::{agreed_rates, govern_moving};
use super::plausibility::{Finding, Plausibility, PlausibilityStats};
use super::report::CycleReport;
use super::stats::CycleStats;

/// The supervisor's state (the fault reaction's state machine).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum State {
    /// Enabling the drives; cable speeds 0, the controller's output is not used.
    Starting,
    /// Every drive in Operation enabled; the controller's output goes to the drives.
    Running,
    /// A fault happened: the hold overrides the controller (see [`super::HoldConfig`]).
    SafeHold {
        /// The fault that started the hold (the stop cause).
        cause: Cause,
        /// When (ns).
        since_ns: u64,
    },
    /// Quick stop, then disable voltage, until the drives confirm the power stage off
    /// or the disable timeout.
    Disabling {
        /// When Disabling started (ns).
        since_ns: u64,
    },
    /// Power stage off (controlword 0x0000, speeds 0). Stays until
    /// [`Supervisor::restart`].
    Disabled,
}

impl State {
    /// Whether the state is the fault reaction (SafeHold, Disabling or Disabled).
    pub const fn is_fault_reaction(&self) -> bool {
        matches!(
            self,
            State::SafeHold { .. } | State::Disabling { .. } | State::Disabled
        )
    }
}

/// What to send this cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outputs<const M: usize> {
    /// Controlword (0x6040) per drive.
    pub controlwords: [u16; M],
    /// Cable speed per drive (m/s, positive pays out): the controller's command while
    /// running, the hold / ramp otherwise, limited by the tension governor
    /// ([`super::governor`]) when it is on.
    pub cable_speed: [f64; M],
    /// The supervisor's state after this cycle.
    pub state: State,
    /// Whether `cable_speed` is the controller's command.
    pub controller_in_use: bool,
    /// Whether each cable's force reading was trusted this cycle (fresh, no error bits,
    /// finite, bus present).
    pub force_trusted: [bool; M],
}

/// Per-check memory: counters and "already reported" latches (each check logs on its
/// rising edge only, so a persisting condition does not fill the log).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Checks<const M: usize> {
    bus_lost: bool,
    /// Consecutive lost reports (reset by a report with anything on the bus).
    lost_in_row: u32,
    wkc: u64,
    al: u64,
    drive: [bool; M],
    /// Drives seen in Operation enabled since the start: only those can leave it.
    was_enabled: [bool; M],
    sequencer: [bool; M],
    toggle: [Option<bool>; M],
    same_toggle: [u32; M],
    stale: [bool; M],
    load_cell_error: [bool; M],
    force_nan: [bool; M],
    slack_count: [u32; M],
    slack: [bool; M],
    over_count: [u32; M],
    over: [bool; M],
    speed_count: [u32; M],
    speed: [bool; M],
    command_nan: [bool; M],
    watchdog: bool,
    overruns_in_row: u32,
    overrun: bool,
}

impl<const M: usize> Checks<M> {
    const fn new() -> Self {
        Checks {
            bus_lost: false,
            lost_in_row: 0,
            wkc: 0,
            al: 0,
            drive: [false; M],
            was_enabled: [false; M],
            sequencer: [false; M],
            toggle: [None; M],
            same_toggle: [0; M],
            stale: [false; M],
            load_cell_error: [false; M],
            force_nan: [false; M],
            slack_count: [0; M],
            slack: [false; M],
            over_count: [0; M],
            over: [false; M],
            speed_count: [0; M],
            speed: [false; M],
            command_nan: [false; M],
            watchdog: false,
            overruns_in_row: 0,
            overrun: false,
        }
    }
}

/// Sets `latch` to `condition`; true on its rising edge.
fn edge(latch: &mut bool, condition: bool) -> bool {
    let rising = condition && !*latch;
    *latch = condition;
    rising
}

/// Bit `index` (indices ≥ 63 share bit 63) of `mask` set to `condition`; true on its
/// rising edge.
fn edge_bit(mask: &mut u64, index: usize, condition: bool) -> bool {
    let bit = 1u64 << index.min(63);
    let mut latch = *mask & bit != 0;
    let rising = edge(&mut latch, condition);
    if latch {
        *mask |= bit;
    } else {
        *mask &= !bit;
    }
    rising
}

/// Index as the `u8` the causes carry (saturating).
fn idx(i: usize) -> u8 {
    u8::try_from(i).unwrap_or(u8::MAX)
}

/// The safety supervisor of an `M`-cable robot. Pure: no I/O, no clock reads, no
/// allocation, no panics; all time comes in through the reports.
///
/// # Each cycle
///
/// ```ignore
/// let report = CycleReport { time_ns, cycle_duration_ns, overran, exchanges: &wkcs,
///     al_states: &al, statuswords, load_cells, commanded_speed, measured_speed,
///     model: Some(&model_report) };
/// let out = supervisor.step(&report);          // or, with no inputs this cycle:
/// // let out = supervisor.check_watchdog(now_ns);
/// write_outputs(out.controlwords, out.cable_speed);
/// for record in supervisor.drain_faults() { log(record) }
/// ```
///
/// The controller may be stepped every cycle regardless; its output is used only while
/// [`Outputs::controller_in_use`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Supervisor<const M: usize> {
    config: Config,
    state: State,
    sequencers: [Sequencer; M],
    outputs: Outputs<M>,
    log: FaultLog,
    stop_cause: Option<FaultRecord>,
    stats: CycleStats,
    last_report_ns: u64,
    have_report: bool,
    bus_lost: bool,
    checks: Checks<M>,
    plausibility: Plausibility<M>,
    /// Cables whose sensors or drive a fault made suspect ([`Cause::suspects_cable`]):
    /// the hold keeps their winch still.
    suspect: [bool; M],
}

impl<const M: usize> Supervisor<M> {
    /// A supervisor in [`State::Starting`]; `now_ns` starts the watchdog. Refuses a
    /// configuration that fails [`Config::validate`].
    pub fn new(config: Config, now_ns: u64) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(Supervisor {
            config,
            state: State::Starting,
            sequencers: [Sequencer::new(config.sequencer); M],
            outputs: Outputs {
                controlwords: [CW_DISABLE_VOLTAGE; M],
                cable_speed: [0.0; M],
                state: State::Starting,
                controller_in_use: false,
                force_trusted: [false; M],
            },
            log: FaultLog::new(),
            stop_cause: None,
            stats: CycleStats::new(),
            last_report_ns: now_ns,
            have_report: false,
            bus_lost: false,
            checks: Checks::new(),
            plausibility: Plausibility::new(),
            suspect: [false; M],
        })
    }

    /// The largest value each plausibility signal reached while Running (the checks'
    /// margins in this run).
    pub const fn plausibility_stats(&self) -> &PlausibilityStats {
        &self.plausibility.stats
    }

    /// Cables a fault made suspect (the hold keeps their winch still).
    pub const fn suspect_cables(&self) -> &[bool; M] {
        &self.suspect
    }

    /// The configuration.
    pub const fn config(&self) -> &Config {
        &self.config
    }

    /// The current state.
    pub const fn state(&self) -> State {
        self.state
    }

    /// The outputs of the last call.
    pub const fn outputs(&self) -> &Outputs<M> {
        &self.outputs
    }

    /// The first fault since the start (or restart): why the robot stopped.
    pub const fn stop_cause(&self) -> Option<FaultRecord> {
        self.stop_cause
    }

    /// The fault log (records not yet drained).
    pub const fn log(&self) -> &FaultLog {
        &self.log
    }

    /// Removes the logged faults, oldest first.
    pub fn drain_faults(&mut self) -> Drain<'_> {
        self.log.drain()
    }

    /// Cycle-time statistics.
    pub const fn stats(&self) -> &CycleStats {
        &self.stats
    }

    /// Whether the last report showed the bus lost.
    pub const fn is_bus_lost(&self) -> bool {
        self.bus_lost
    }

    /// Consecutive reports, up to the last one, that showed the bus lost (0 when the
    /// last report had anything on the bus). At [`Config::bus_lost_cycles`] the hold
    /// gives up and the supervisor goes to Disabling.
    pub const fn lost_reports_in_row(&self) -> u32 {
        self.checks.lost_in_row
    }

    /// From [`State::Disabled`] only: back to [`State::Starting`] with fresh sequencers
    /// and checks; clears the stop cause (the log and statistics are kept). Returns
    /// whether it restarted.
    pub fn restart(&mut self, now_ns: u64) -> bool {
        if self.state != State::Disabled {
            return false;
        }
        self.state = State::Starting;
        for s in &mut self.sequencers {
            s.reset();
        }
        self.checks = Checks::new();
        self.plausibility.disarm();
        self.suspect = [false; M];
        self.stop_cause = None;
        self.last_report_ns = now_ns;
        self.have_report = false;
        self.bus_lost = false;
        self.outputs.state = State::Starting;
        true
    }

    /// One cycle with a report: runs every check, the state machine and computes the
    /// outputs.
    pub fn step(&mut self, report: &CycleReport<'_, M>) -> &Outputs<M> {
        let now = report.time_ns;
        let silent = now.saturating_sub(self.last_report_ns);
        if silent > self.config.watchdog_ns && !self.checks.watchdog {
            self.raise(now, Cause::Watchdog { silent_ns: silent });
        }
        self.checks.watchdog = false;
        if self.have_report {
            self.stats.record_interval(silent, self.config.period_ns);
        }
        self.last_report_ns = now;
        self.have_report = true;

        let trusted = self.check_report(report);
        self.transitions(now, Some(report));
        self.compute_outputs(now, Some(report), trusted);
        &self.outputs
    }

    /// One cycle without a report (no inputs came in): raises
    /// [`Cause::Watchdog`] once the last report is older than
    /// [`Config::watchdog_ns`], advances the time-based transitions and computes the
    /// outputs with no force trusted (the hold ramps every cable to zero). While running
    /// and before the watchdog trips, the last outputs are repeated.
    pub fn check_watchdog(&mut self, now_ns: u64) -> &Outputs<M> {
        self.stats.missed = self.stats.missed.saturating_add(1);
        let silent = now_ns.saturating_sub(self.last_report_ns);
        if edge(&mut self.checks.watchdog, silent > self.config.watchdog_ns) {
            self.raise(now_ns, Cause::Watchdog { silent_ns: silent });
        }
        self.transitions(now_ns, None);
        self.compute_outputs(now_ns, None, [false; M]);
        &self.outputs
    }

    /// Logs a fault and moves the state machine.
    fn raise(&mut self, now: u64, cause: Cause) {
        let record = FaultRecord {
            time_ns: now,
            cause,
        };
        self.log.push(record);
        if self.stop_cause.is_none() {
            self.stop_cause = Some(record);
        }
        if cause.suspects_cable() {
            if let Some(s) = cause
                .cable()
                .and_then(|i| self.suspect.get_mut(usize::from(i)))
            {
                *s = true;
            }
        }
        // Every fault, a lost bus included, starts the hold; a lost bus ends it early
        // (see `transitions`).
        if matches!(self.state, State::Starting | State::Running) {
            self.state = State::SafeHold {
                cause,
                since_ns: now,
            };
        }
    }

    fn enter_disabling(&mut self, now: u64) {
        self.state = State::Disabling { since_ns: now };
        for s in &mut self.sequencers {
            s.reset();
        }
    }

    /// Every check on one report; returns which forces are trusted.
    fn check_report(&mut self, r: &CycleReport<'_, M>) -> [bool; M] {
        let now = r.time_ns;
        let cfg = self.config;
        let mut trusted = [false; M];

        // Overruns (always, also with the bus lost).
        let overran = r.overran || r.cycle_duration_ns > cfg.period_ns;
        self.stats.record_duration(r.cycle_duration_ns, overran);
        self.checks.overruns_in_row = if overran {
            self.checks.overruns_in_row.saturating_add(1)
        } else {
            0
        };
        if edge(
            &mut self.checks.overrun,
            self.checks.overruns_in_row > cfg.overrun_tolerance,
        ) {
            self.raise(
                now,
                Cause::Overrun {
                    consecutive: self.checks.overruns_in_row,
                    duration_ns: r.cycle_duration_ns,
                },
            );
        }

        // The bus: nothing came back.
        let lost = r.exchanges.iter().all(|w| w.is_lost());
        self.bus_lost = lost;
        self.checks.lost_in_row = if lost {
            self.checks.lost_in_row.saturating_add(1)
        } else {
            0
        };
        if edge(&mut self.checks.bus_lost, lost) {
            self.raise(
                now,
                Cause::BusLost {
                    exchanges: idx(r.exchanges.len()),
                },
            );
        }
        if lost {
            // Inputs are not from this cycle: no further check can be trusted.
            return trusted;
        }

        for (i, w) in r.exchanges.iter().enumerate() {
            if edge_bit(&mut self.checks.wkc, i, !w.is_ok()) {
                self.raise(
                    now,
                    Cause::WorkingCounter {
                        exchange: idx(i),
                        expected: w.expected,
                        actual: w.actual,
                    },
                );
            }
        }

        for (i, &s) in r.al_states.iter().enumerate() {
            if edge_bit(&mut self.checks.al, i, !s.is_op()) {
                self.raise(
                    now,
                    Cause::AlState {
                        device: idx(i),
                        state: s,
                    },
                );
            }
        }

        // Drives: once running, any leave of Operation enabled is a fault. (While
        // starting, the sequencer handles faults with its bounded resets; while
        // disabling, leaving is the point. A drive that never got to Operation enabled,
        // in a hold that began while starting, has not left it: the sequencer's fault
        // already names it.)
        for (seen, &sw) in self.checks.was_enabled.iter_mut().zip(&r.statuswords) {
            *seen |= DriveState::decode(sw) == Some(DriveState::OperationEnabled);
        }
        if matches!(self.state, State::Running | State::SafeHold { .. }) {
            for i in 0..M {
                let sw = r.statuswords[i];
                let state = DriveState::decode(sw);
                let fault = state.is_some_and(DriveState::is_fault);
                let left = !fault && state != Some(DriveState::OperationEnabled);
                let off = self.checks.was_enabled[i] && (fault || left);
                if edge(&mut self.checks.drive[i], off) {
                    let drive = idx(i);
                    let cause = if fault {
                        Cause::DriveFault {
                            drive,
                            statusword: sw,
                        }
                    } else {
                        Cause::DriveLeftOperation {
                            drive,
                            statusword: sw,
                        }
                    };
                    self.raise(now, cause);
                }
            }
        }

        let force_checks = matches!(self.state, State::Running | State::SafeHold { .. });
        for (i, trust) in trusted.iter_mut().enumerate() {
            let lc = r.load_cells[i];
            let c = &mut self.checks;
            let t = lc.toggle();
            c.same_toggle[i] = if c.toggle[i] == Some(t) {
                c.same_toggle[i].saturating_add(1)
            } else {
                0
            };
            c.toggle[i] = Some(t);
            let same = c.same_toggle[i];
            let stale = same > cfg.stale_cycles;
            let error = lc.status & cfg.load_cell_error_mask != 0;
            let nan = !lc.force.is_finite();
            let rise_stale = edge(&mut c.stale[i], stale);
            let rise_error = edge(&mut c.load_cell_error[i], error);
            let rise_nan = edge(&mut c.force_nan[i], nan);
            *trust = !stale && !error && !nan;

            let f = lc.force;
            let (slack_n, over_n) = if *trust && force_checks {
                (
                    if f < cfg.slack_force {
                        c.slack_count[i].saturating_add(1)
                    } else {
                        0
                    },
                    if f > cfg.over_force {
                        c.over_count[i].saturating_add(1)
                    } else {
                        0
                    },
                )
            } else {
                (0, 0)
            };
            c.slack_count[i] = slack_n;
            c.over_count[i] = over_n;
            let rise_slack = edge(&mut c.slack[i], slack_n >= cfg.slack_cycles.max(1));
            let rise_over = edge(&mut c.over[i], over_n >= cfg.over_force_cycles.max(1));

            let v = r.measured_speed[i];
            let speed_n = if force_checks && (v.is_nan() || v.abs() > cfg.max_cable_speed) {
                c.speed_count[i].saturating_add(1)
            } else {
                0
            };
            c.speed_count[i] = speed_n;
            let rise_speed = edge(&mut c.speed[i], speed_n >= cfg.over_speed_cycles.max(1));

            let rise_command = edge(
                &mut c.command_nan[i],
                self.state == State::Running && !r.commanded_speed[i].is_finite(),
            );

            let cable = idx(i);
            if rise_stale {
                self.raise(
                    now,
                    Cause::LoadCellStale {
                        cable,
                        cycles: same,
                    },
                );
            }
            if rise_error {
                self.raise(
                    now,
                    Cause::LoadCellError {
                        cable,
                        status: lc.status,
                    },
                );
            }
            if rise_nan {
                self.raise(now, Cause::ForceNotFinite { cable });
            }
            if rise_slack {
                self.raise(now, Cause::Slack { cable, force: f });
            }
            if rise_over {
                self.raise(now, Cause::OverForce { cable, force: f });
            }
            if rise_speed {
                self.raise(now, Cause::OverSpeed { cable, speed: v });
            }
            if rise_command {
                self.raise(now, Cause::CommandNotFinite { cable });
            }
        }

        // The plausibility checks, when the runner sent the model's side: all of them
        // while Running; in the hold those that need neither the trajectory nor the
        // controller (a sensor that fails during the hold makes its cable suspect too).
        let running = self.state == State::Running;
        let holding = matches!(self.state, State::SafeHold { .. });
        if (running || holding) && r.model.is_some() {
            let forces: [f64; M] = core::array::from_fn(|i| r.load_cells[i].force);
            let sent = self.outputs.cable_speed;
            let mut findings: [Option<Finding>; 24] = [None; 24];
            let mut n = 0usize;
            self.plausibility.check(
                &cfg.plausibility,
                cfg.period_s(),
                &forces,
                &trusted,
                &r.measured_speed,
                &sent,
                &r.commanded_speed,
                r.model,
                running,
                |f| {
                    if let Some(slot) = findings.get_mut(n) {
                        *slot = Some(f);
                    }
                    n += 1;
                },
            );
            for f in findings.into_iter().flatten() {
                self.raise(now, cause_of(f));
            }
        } else {
            self.plausibility.disarm();
        }
        trusted
    }

    /// Time- and count-based transitions: end of the hold (its time is up, or the bus
    /// has been lost for [`Config::bus_lost_cycles`] reports), end of Disabling.
    fn transitions(&mut self, now: u64, report: Option<&CycleReport<'_, M>>) {
        match self.state {
            State::SafeHold { since_ns, .. } => {
                let held = now.saturating_sub(since_ns) >= self.config.hold.hold_time_ns;
                let gone = self.checks.lost_in_row >= self.config.bus_lost_cycles;
                if held || gone {
                    self.enter_disabling(now);
                }
            }
            State::Disabling { since_ns } => {
                let confirmed = match report {
                    Some(r) if !self.bus_lost => r.statuswords.iter().all(|&sw| {
                        DriveState::decode(sw).is_some_and(DriveState::is_power_disabled)
                    }),
                    _ => false,
                };
                if confirmed {
                    self.state = State::Disabled;
                } else if now.saturating_sub(since_ns) >= self.config.disable_timeout_ns {
                    let first = report
                        .and_then(|r| {
                            r.statuswords.iter().enumerate().find(|&(_, &sw)| {
                                !DriveState::decode(sw).is_some_and(DriveState::is_power_disabled)
                            })
                        })
                        .map_or((0u8, 0u16), |(i, &sw)| (idx(i), sw));
                    self.raise(
                        now,
                        Cause::DisableTimeout {
                            drive: first.0,
                            statusword: first.1,
                        },
                    );
                    self.state = State::Disabled;
                }
            }
            State::Starting | State::Running | State::Disabled => {}
        }
    }

    /// How fast each cable's span lengthens by the measurements (m/s): the drive's
    /// measured speed plus the stretch rate its load cell shows, `v + (l / EA) · du/dt`,
    /// `du` the change the plausibility checks saw since the last report; NaN where
    /// they saw none to trust (or outside Running and the hold, where they do not run) or
    /// the cable is not `counted`.
    fn measured_span_rates(
        &self,
        r: &CycleReport<'_, M>,
        lengths: &[f64; M],
        counted: &[bool; M],
    ) -> [f64; M] {
        let g = &self.config.governor;
        let period = self.config.period_s();
        core::array::from_fn(|i| {
            let l = if lengths[i].is_finite() && lengths[i] > 0.0 {
                lengths[i]
            } else {
                g.length
            };
            let du = self.plausibility.force_change[i];
            if counted[i] {
                r.measured_speed[i] + l / g.axial_stiffness * du / period
            } else {
                f64::NAN
            }
        })
    }

    /// The outputs of the current state.
    fn compute_outputs(
        &mut self,
        now: u64,
        report: Option<&CycleReport<'_, M>>,
        trusted: [bool; M],
    ) {
        let dv = self.config.hold.decel_limit * self.config.period_s();
        let last = self.outputs;
        let mut out = last;
        out.force_trusted = trusted;

        if self.state == State::Starting {
            out.controller_in_use = false;
            out.cable_speed = ramp_all(&last.cable_speed, &[0.0; M], dv);
            if let Some(r) = report.filter(|_| !self.bus_lost) {
                let mut all_reached = true;
                let mut failures: [Option<Cause>; M] = [None; M];
                for (i, failure) in failures.iter_mut().enumerate() {
                    let sw = r.statuswords[i];
                    let step = self.sequencers[i].step(sw, Goal::Enabled);
                    out.controlwords[i] = step.controlword;
                    let drive = idx(i);
                    let cause = match step.status {
                        SequencerStatus::Reached => None,
                        SequencerStatus::Busy => {
                            all_reached = false;
                            None
                        }
                        SequencerStatus::Timeout { .. } => {
                            all_reached = false;
                            Some(Cause::EnableTimeout {
                                drive,
                                statusword: sw,
                            })
                        }
                        SequencerStatus::ResetsExhausted => {
                            all_reached = false;
                            Some(Cause::FaultResetExhausted {
                                drive,
                                statusword: sw,
                            })
                        }
                    };
                    if edge(&mut self.checks.sequencer[i], cause.is_some()) {
                        *failure = cause;
                    }
                }
                for cause in failures.into_iter().flatten() {
                    self.raise(now, cause);
                }
                if all_reached && self.state == State::Starting {
                    self.state = State::Running;
                    // The command check ran before this transition (it is armed in
                    // Running only): check this cycle's command too, or a non-finite
                    // one would go to the drives in the first Running frame.
                    for i in 0..M {
                        let bad = !r.commanded_speed[i].is_finite();
                        if edge(&mut self.checks.command_nan[i], bad) {
                            self.raise(now, Cause::CommandNotFinite { cable: idx(i) });
                        }
                    }
                }
            }
        }

        match self.state {
            State::Starting => {}
            State::Running => {
                out.controller_in_use = true;
                if let Some(r) = report {
                    out.cable_speed = r.commanded_speed;
                    for i in 0..M {
                        out.controlwords[i] = self.sequencers[i]
                            .step(r.statuswords[i], Goal::Enabled)
                            .controlword;
                    }
                }
            }
            State::SafeHold { .. } => {
                out.controller_in_use = false;
                let hold = self.config.hold;
                let catching = self.catching();
                for (i, &trust) in trusted.iter().enumerate() {
                    let enabled = match report {
                        Some(r) if !self.bus_lost => {
                            DriveState::decode(r.statuswords[i])
                                == Some(DriveState::OperationEnabled)
                        }
                        _ => last.controlwords[i] == CW_ENABLE_OPERATION,
                    };
                    out.controlwords[i] = if enabled {
                        CW_ENABLE_OPERATION
                    } else {
                        CW_DISABLE_VOLTAGE
                    };
                    let target = match report {
                        Some(r) if trust && enabled && !self.suspect[i] => {
                            let force = r.load_cells[i].force;
                            if catching {
                                catch_target(force, i, &hold)
                            } else {
                                hold_target(force, &hold)
                            }
                        }
                        _ => 0.0,
                    };
                    // From where the drive is, not from the last command: a drive still
                    // accelerating towards a large command is stopped from its own speed.
                    let from = match report {
                        Some(r) if !self.bus_lost && r.measured_speed[i].is_finite() => {
                            r.measured_speed[i]
                        }
                        _ => last.cable_speed[i],
                    };
                    out.cable_speed[i] = ramp(from, target, dv);
                }
            }
            State::Disabling { .. } => {
                out.controller_in_use = false;
                out.cable_speed = ramp_all(&last.cable_speed, &[0.0; M], dv);
                for i in 0..M {
                    out.controlwords[i] = match report {
                        Some(r) if !self.bus_lost => {
                            self.sequencers[i]
                                .step(r.statuswords[i], Goal::Disabled)
                                .controlword
                        }
                        _ => CW_QUICK_STOP,
                    };
                }
            }
            State::Disabled => {
                out.controller_in_use = false;
                out.cable_speed = [0.0; M];
                out.controlwords = [CW_DISABLE_VOLTAGE; M];
            }
        }
        if let Some(r) = report.filter(|_| !self.bus_lost) {
            let forces: [f64; M] = core::array::from_fn(|i| r.load_cells[i].force);
            let lengths = r.model.map_or([f64::NAN; M], |m| m.encoder_lengths);
            // A suspect cable's reading steers nothing, the governor included (its winch
            // is kept still anyway).
            let counted: [bool; M] = core::array::from_fn(|i| trusted[i] && !self.suspect[i]);
            // While the controller drives, the cables may follow the motion the plan and
            // the measurements agree on; every other state keeps the body where it is
            // (rates 0: the plain governor), but for an overloaded cable in the hold.
            let measured = self.measured_span_rates(r, &lengths, &counted);
            let planned = match (self.state, r.model) {
                (State::Running, Some(m)) => m.planned_span_rates,
                _ => [0.0; M],
            };
            let mut rates = agreed_rates(&planned, &measured);
            if matches!(self.state, State::SafeHold { .. }) {
                // In the hold an overloaded cable (above the release) pays out with its
                // span as the body pulls it out: following it only lowers the tension (a
                // cable break's swing: 217 → 165 N on the paper robot, 121 N with the
                // catch's releases).
                let catching = self.catching();
                let hold = self.config.hold;
                for i in 0..M {
                    let release = if catching {
                        hold.catch.release(i)
                    } else {
                        hold.u_release
                    };
                    if forces[i] > release && measured[i] > 0.0 {
                        rates[i] = measured[i];
                    }
                }
            }
            govern_moving(
                &mut out.cable_speed,
                &forces,
                &counted,
                &lengths,
                &rates,
                &self.config.governor,
            );
        }
        out.state = self.state;
        self.outputs = out;
    }

    /// Whether this is a hold begun because a cable lost its tension (Slack, or a
    /// ForceStep to below the slack threshold): a catch, which pays out by
    /// [`super::CatchConfig`].
    fn catching(&self) -> bool {
        match self.state {
            State::SafeHold {
                cause: Cause::Slack { .. },
                ..
            } => true,
            State::SafeHold {
                cause: Cause::ForceStep { to, .. },
                ..
            } => to < self.config.slack_force,
            _ => false,
        }
    }
}

/// The cause of a plausibility finding.
fn cause_of(f: Finding) -> Cause {
    match f {
        Finding::Length { cable, residual } => Cause::LengthInconsistent {
            cable: idx(cable),
            residual,
        },
        Finding::LengthDrift { cable, drift } => Cause::LengthDrift {
            cable: idx(cable),
            drift,
        },
        Finding::Encoder { cable, error } => Cause::EncoderMismatch {
            cable: idx(cable),
            error,
        },
        Finding::Wrench {
            residual,
            jump,
            moment,
            at_enable,
        } => Cause::LoadCellImplausible {
            residual,
            jump,
            moment,
            at_enable,
        },
        Finding::ForceStep { cable, from, to } => Cause::ForceStep {
            cable: idx(cable),
            from,
            to,
        },
        Finding::Stuck { cable, force } => Cause::LoadCellStuck {
            cable: idx(cable),
            force,
        },
        Finding::Drive {
            cable,
            expected,
            measured,
        } => Cause::DriveResponse {
            drive: idx(cable),
            expected,
            measured,
        },
        Finding::Tracking { position, angle } => Cause::TrackingError { position, angle },
        Finding::Workspace {
            excess,
            angle,
            infeasible,
        } => Cause::OutsideWorkspace {
            excess,
            angle,
            infeasible,
        },
        Finding::Controller { status } => Cause::ControllerFault { status },
        Finding::Command {
            cable,
            commanded,
            planned,
        } => Cause::CommandImplausible {
            cable: idx(cable),
            commanded,
            planned,
        },
    }
}

/// The hold law after a cable lost its tension (see [`super::CatchConfig`]): the catch's
/// pay-out above its release, [`hold_target`] below it.
pub fn catch_target(force: f64, cable: usize, hold: &super::HoldConfig) -> f64 {
    let c = hold.catch;
    let release = c.release(cable);
    if force > release {
        let t = c.gain * (force - release);
        if t.is_finite() {
            t.min(c.speed_limit)
        } else {
            0.0
        }
    } else {
        hold_target(force, hold)
    }
}

/// The hold law for one cable (see [`super::HoldConfig`]), clamped to the speed limit.
pub fn hold_target(force: f64, hold: &super::HoldConfig) -> f64 {
    let t = if force > hold.u_release {
        hold.gain * (force - hold.u_release)
    } else if force < hold.u_hold {
        hold.gain * (force - hold.u_hold)
    } else {
        0.0
    };
    if t.is_finite() {
        t.max(-hold.speed_limit).min(hold.speed_limit)
    } else {
        0.0
    }
}

/// One ramp step from `from` towards `to`, changing by at most `dv` (a non-finite `from`
/// counts as 0).
pub fn ramp(from: f64, to: f64, dv: f64) -> f64 {
    let from = if from.is_finite() { from } else { 0.0 };
    from + (to - from).max(-dv).min(dv)
}

fn ramp_all<const M: usize>(from: &[f64; M], to: &[f64; M], dv: f64) -> [f64; M] {
    let mut out = [0.0; M];
    for i in 0..M {
        out[i] = ramp(from[i], to[i], dv);
    }
    out
}
