//! The safety supervisor of the EtherCAT runtime.
//!
//! Fed once per cycle with a [`CycleReport`] (working counters, AL states, statuswords,
//! load cells, the controller's and the measured cable speeds, cycle timing), the
//! [`Supervisor`] runs every check, sequences the drives' CiA 402 state machines
//! ([`cia402`]) and, on any fault, overrides the controller with a **safe hold** that keeps
//! a minimum tension, then disables the drives. It returns the [`Outputs`] to send:
//! controlwords, cable speeds, its [`State`] and whether the controller's output is used.
//!
//! Pure: no I/O, no clock reads (all time comes in through the reports), no allocation,
//! no panics. Fixed capacity: `M` drives / cables (const generic), a [`FaultLog`] of
//! [`FAULT_LOG_CAPACITY`] records; exchanges and devices are slices of the report
//! (per-index latches for up to 63, beyond that they share one).
//!
//! # State machine
//!
//! `Starting` (enable sequence; speeds 0) → `Running` (every drive in Operation enabled;
//! the controller's commands pass) → on any fault `SafeHold { cause, since_ns }` (the
//! hold, [`HoldConfig`]) → after [`HoldConfig::hold_time_ns`], or once the bus has been
//! lost for [`Config::bus_lost_cycles`] (10) reports in a row, `Disabling` (quick stop,
//! then disable voltage; speeds ramped to 0) → `Disabled` once every drive reports the
//! power stage off or after [`Config::disable_timeout_ns`]. [`Supervisor::restart`] goes
//! back to `Starting`.
//!
//! A lost bus (every exchange of a report returned nothing) starts the hold like any other
//! fault: the hold's frames go out and reach the drives as soon as the bus answers again,
//! and with no force trusted it ramps every cable speed to 0. A bus that comes back
//! within `bus_lost_cycles` reports keeps the hold running on fresh forces; one that stays
//! lost ends it in Disabling, with the drives' own sync-manager watchdog as the backstop
//! (the supervisor's frames no longer reach them).
//!
//! # Checks and their worst-case latency
//!
//! Latency counts from the fault's occurrence to the first output frame with the hold,
//! for a report every period `T` (default 1 ms) and the override sent in the frame after
//! the report ([`Config::latencies_ns`]; [`Config::validate`] refuses more than 10 ms).
//! With the defaults:
//!
//! | check | trips when | latency |
//! |---|---|---|
//! | working counter | actual ≠ expected on an exchange | 1 report + 1 frame = 2 ms |
//! | bus lost | every exchange returns 0 (→ Disabling after `bus_lost_cycles` (10) lost reports in a row) | 2 ms |
//! | AL state | a device not in OP | 2 ms |
//! | drive fault / left operation | Running or SafeHold and a statusword not Operation enabled | 2 ms |
//! | enable timeout / resets exhausted | the [`Sequencer`] gives up (Starting; speeds are 0 anyway) | its timeout: (`transition_timeout_cycles` + 1) reports in one state + 1 = 202 ms, or `max_fault_resets` × (`fault_reset_hold_cycles` + 1) reports + 1 = 64 ms |
//! | load-cell error / NaN | status & error mask ≠ 0, or a non-finite force | 2 ms |
//! | load-cell stale | toggle unchanged for more than `stale_cycles` (5) reports | 6 + 1 = 7 ms |
//! | slack | force < `slack_force` (u_min/2; at most half the controller's slack floor under `taut run`: 1 N in the robust mode) for `slack_cycles` (3) reports | 3 + 1 = 4 ms |
//! | over-force | force > `over_force` (1.25 u_max) for `over_force_cycles` (2) reports | 3 ms |
//! | over-speed | \|measured speed\| > `max_cable_speed` (off by default; a non-finite measured speed counts also when off) for 3 reports | 4 ms |
//! | command NaN | the controller's command is not finite (Running, and the report that enters Running) | 2 ms |
//! | overrun | more than `overrun_tolerance` (2) overruns in a row | 3 + 1 = 4 ms |
//! | watchdog | no report for more than `watchdog_ns` (4 ms), seen by the next `step` or `check_watchdog` | 4 + 1 + 1 = 6 ms |
//!
//! ## Plausibility checks
//!
//! With a [`ModelReport`] in the report (the runner always sends one: what it derives from
//! the description's model and the controller's estimate), the supervisor also compares
//! the sensors with each other, with the drives and with the model while Running
//! ([`plausibility`], thresholds in [`PlausibilityConfig`], chosen from the paper robot's
//! nominal runs and its ±2 mm robustness sweep: docs/hardware-checklist.md). Their
//! latency, for a fault that puts the compared signal past its threshold at once
//! ([`Config::plausibility_latencies_ns`]; [`Config::validate`] refuses more than
//! 100 ms):
//!
//! | plausibility check | trips when | latency |
//! |---|---|---|
//! | length consistency | a stretch-compensated encoder length is more than 10 mm off the span at the pose estimate for 3 reports | 3 + 1 = 4 ms |
//! | length drift | only with `length_drift` set (a calibrated description's `[supervision] length_drift`; 0.3 mm for the paper robots): a cable's length residual moves more than that from its value at the end of the enable window (the first 0.5 s of Running) for 3 reports | 3 + 1 = 4 ms |
//! | encoder / drive speed | an encoder's change differs from its drive's integrated speed by more than 0.5 mm (leaky window of 100 cycles) | 1 + 1 = 2 ms |
//! | load-cell wrench | the disturbance the load cells imply, `r = −Jᵀu − Cẋ − G − Mẍ_d`, exceeds 50 N, or differs from the observer's T̂_d by more than 40 N, for 2 reports (the runner's default: both × u_max / 120 N; moments: both above 10 N·m, the runner's default: u_max times the body's characteristic length) | 2 + 1 = 3 ms |
//! | load-cell wrench at enable | in the first 0.5 s of Running (law C's tare window: the body at rest, untouched) the force part of `r` exceeds 0.2 m g + 6 % of the load cells' sum Σ\|u\| (without the runner's default: 10 N + 6 %), for 2 reports | 2 + 1 = 3 ms |
//! | force step | a load-cell reading changes by more than 20 N between two reports (the runner's default: × u_max / 120 N) | 1 + 1 = 2 ms |
//! | stuck load cell | a reading stays within 1 mN for 50 reports while the controller's set-point differs from it by 1 N or more | 50 + 1 = 51 ms |
//! | drive response | a drive's measured speed is off the speed its speed loop should reach with the speeds sent by more than 0.02 m/s + 30 % for 10 reports | 10 + 1 = 11 ms |
//! | tracking error | the estimate is more than 40 mm (or 20°) off the desired pose for 10 reports (law C under `taut run`: at least 1.5 × the load-cell wrench bound over the softest length stiffness, its designed yield to the largest accepted push; 37.5 → 40 mm at the default 2 N/mm, 150 mm at 0.5 N/mm) | 10 + 1 = 11 ms |
//! | workspace | the estimate leaves the workspace box (the anchors' bounding box) or an angle exceeds 30° | 1 + 1 = 2 ms |
//! | controller fault | the controller reports a fault status (it refused an input or a computed value and held) | 1 + 1 = 2 ms |
//! | command | a speed the controller commands differs from the rate the plan moves its cable's span at by more than 0.5 m/s for 2 reports (a runaway command: the paper scenarios stay below 0.17 m/s) | 2 + 1 = 3 ms |
//!
//! A signal that grows into its threshold is seen when it crosses it: a load cell that
//! drifts, an encoder frozen on a slowly moving cable. What each injected fault of the
//! simulated plant takes to be seen, and what the true tensions do meanwhile, is the
//! fault-injection table of docs/hardware-checklist.md.
//!
//! ## The hold and the tension governor
//!
//! Every speed the supervisor sends — the controller's while Running, the hold's after a
//! fault — passes the tension governor when it is on ([`governor`], [`Config::with_drive`]):
//! reel-in and pay-out are limited so that the drive, stopping at its deceleration limit,
//! keeps the cable within `[u_floor, u_max + TENSION_MARGIN]`. The hold starts from the
//! drive's *measured* speed (not from the last command: a drive still accelerating
//! towards a large command is stopped from where it is) and ramps at the drives' real
//! deceleration limit; a cable whose own sensors or drive a fault named
//! ([`Cause::suspects_cable`]) is kept still instead of being steered by its load cell.
//! A hold begun because a cable lost its tension (Slack, or a ForceStep to below the
//! slack threshold: perhaps a snapped cable) is a catch ([`CatchConfig`]): the other
//! cables are paid out from two margins below u_max (those anchored below from 0.45
//! u_max), fast, so that a falling body is lowered to where the cables left can hold it
//! with its overshoot within the margin.
//!
//! The watchdog needs the runner to keep calling; if the runner itself stops, the drives'
//! own EtherCAT sync-manager watchdog is the backstop. Force checks (slack, over-force,
//! over-speed) are armed in Running and SafeHold only, so pre-tensioning during the
//! enable sequence is not a fault. Every check logs on the rising edge of its condition
//! only; the first fault is kept as [`Supervisor::stop_cause`].
//!
//! # Each cycle
//!
//! ```ignore
//! let out = supervisor.step(&CycleReport { time_ns, cycle_duration_ns, overran,
//!     exchanges: &wkcs, al_states: &al, statuswords, load_cells,
//!     commanded_speed: controller_out.cable_speed, measured_speed,
//!     model: Some(&model_report) });
//! // or, in a cycle whose inputs did not arrive: supervisor.check_watchdog(now_ns)
//! send(out.controlwords, out.cable_speed);
//! for record in supervisor.drain_faults() { /* log it */ }
//! ```

pub mod cia402;
mod config;
mod fault;
pub mod governor;
mod machine;
pub mod plausibility;
mod report;
mod stats;

pub use cia402::{DriveState, Goal, Sequencer, SequencerConfig, SequencerStatus, SequencerStep};
pub use config::{
    CatchConfig, Config, ConfigError, HoldConfig, MAX_HOLD_LATENCY_NS, MAX_PLAUSIBILITY_LATENCY_NS,
    TENSION_MARGIN,
};
pub use fault::{Cause, Check, Drain, FAULT_LOG_CAPACITY, FaultLog, FaultRecord};
pub use governor::{GovernorConfig, SPREAD, agreed_rates, govern, govern_moving, governed};
pub use machine::{Outputs, State, Supervisor, catch_target, hold_target, ramp};
pub use plausibility::{ModelReport, PlausibilityConfig, PlausibilityStats};
pub use report::{AlState, CycleReport, LoadCell, Wkc, load_cell_bits};
pub use stats::{CycleStats, JITTER_BIN_EDGES_NS, JITTER_BINS};
