//! The real-time runner over the simulated plant (dry run): the enable sequence, tracking
//! like `taut sim` on the same scenario, and injected faults ending in the safe hold.
//! Simulated time only: nothing here depends on the machine's speed.

mod common;

use common::scenario_path;
use taut_core::control::CableController;
use taut_core::control::Measurements;
use taut_generated::paper_config1 as robot;
use taut_runtime::io::{Command, Health, Io, IoError, Truth};
use taut_runtime::runner::{
    CycleClock, CycleStart, Ending, Phase, RunOptions, RunResult, Runner, SimClock, write_csv,
};
use taut_runtime::supervisor::{Cause, Check, State};
use taut_sim::dry_run::{dry_run, sim_io};
use taut_sim::{Scenario, SimIo, run};

fn scenario() -> Scenario {
    Scenario::load(&scenario_path("config1-circle-s1")).expect("scenario loads")
}

fn error(r: &taut_sim::Metrics, c: &str) -> (f64, f64) {
    let e = r.error(c).expect("coordinate");
    (e.max_abs, e.rmse)
}

/// The dry run of configuration 1's circle, scenario 1 (25 s), against `taut sim` on the
/// same scenario. The runner's plant sits still for the few cycles of the enable sequence
/// (the drives are held until Operation enabled) and its load-cell noise is drawn a few
/// samples later, so the runs are not bit-identical; the tolerance on the max and RMS
/// errors is 0.1 mm / 0.05° (the errors themselves are about 1 mm / 0.7°), 1 N on the
/// force extremes.
#[test]
fn dry_run_enables_the_drives_then_tracks_like_the_simulator() {
    let sc = scenario();
    let sim = run(&sc).expect("simulator runs");
    let r = dry_run(&sc, &RunOptions::default()).expect("dry run runs");

    // The enable sequence: Starting first, then Running within a few cycles.
    assert_eq!(r.phase_at(0), Phase::Starting);
    let t_run = r.trajectory_start.expect("the drives were enabled");
    assert!(
        t_run > 0.0 && t_run <= 0.010,
        "Running at {t_run} s: the CiA 402 sequence takes a few cycles"
    );
    assert_eq!(r.first_time_in(Phase::Running), Some(t_run));
    // Never a fault, and it ran to the end and brought the drives down.
    assert!(r.faults.is_empty(), "faults: {:?}", r.faults);
    assert_eq!(r.stop_cause, None);
    assert_eq!(r.ending, Ending::Completed);
    assert_eq!(r.final_phase, Phase::Ending);
    assert!(r.first_time_in(Phase::SafeHold).is_none());
    assert_eq!(r.rows_dropped, 0);
    assert!(r.has_truth);
    // Every trajectory cycle of the simulator has its counterpart.
    let running = r
        .trace
        .phase
        .iter()
        .filter(|&&p| p == Phase::Running.code())
        .count();
    assert_eq!(
        running,
        sim.log.len(),
        "as many running cycles as the simulator's"
    );

    let (rm, sm) = (&r.sim.metrics, &sim.metrics);
    for c in ["x", "z"] {
        let (a, b) = (error(rm, c), error(sm, c));
        assert!(
            (a.0 - b.0).abs() < 0.1 && (a.1 - b.1).abs() < 0.1,
            "{c}: dry run max {:.3} rmse {:.3} mm, simulator max {:.3} rmse {:.3} mm",
            a.0,
            a.1,
            b.0,
            b.1
        );
    }
    let (a, b) = (error(rm, "beta"), error(sm, "beta"));
    assert!(
        (a.0 - b.0).abs() < 0.05 && (a.1 - b.1).abs() < 0.05,
        "beta: dry run {a:?}, simulator {b:?} deg"
    );
    assert!(
        (rm.force_min - sm.force_min).abs() < 1.0,
        "{rm:?} vs {sm:?}"
    );
    assert!(
        (rm.force_max - sm.force_max).abs() < 1.0,
        "{rm:?} vs {sm:?}"
    );
    assert_eq!(r.sim.events.fault_cycles, 0);
    assert_eq!(r.sim.events.infeasible_cycles, 0);
    assert_eq!(r.sim.events.slack_cycles, 0);

    // The end: the drives went to switch-on disabled, the speeds ramped to 0.
    let m = r.trace.drives;
    let last = r.trace.time.len() - 1;
    let cw = &r.trace.controlword[last * m..(last + 1) * m];
    assert!(
        cw.iter().all(|&c| c == 0),
        "disable voltage at the end: {cw:x?}"
    );
    let speeds = r.sim.log.cable_speed_at(r.sim.log.len() - 1);
    assert!(speeds.iter().all(|v| v.abs() < 1e-3), "{speeds:?}");

    // The CSV has taut sim's columns and no NaN.
    let dir = std::env::temp_dir().join(format!("taut-runner-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("dry.csv");
    write_csv(&r, &path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let sim_path = dir.join("sim.csv");
    taut_sim::write_csv(&sim.log, &sim_path).unwrap();
    let sim_text = std::fs::read_to_string(&sim_path).unwrap();
    assert_eq!(text.lines().next(), sim_text.lines().next(), "same header");
    assert!(!text.contains("NaN"));
    assert_eq!(text.lines().count(), r.sim.log.len() + 1);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A fault injected above the simulated plant from `at` seconds on.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Inject {
    /// The working counter comes back one short (a SubDevice stopped answering).
    WorkingCounter,
    /// Drive 2 reports Fault (statusword 0x0018).
    DriveFault,
    /// Load cell 3's toggle bit freezes.
    StaleLoadCell,
    /// No frame comes back any more (the bus is gone).
    BusLost,
}

/// [`SimIo`] behind a pretend bus: 9 SubDevices in OP and a working counter of 12 every
/// cycle, until the injected fault.
struct Faulty {
    inner: SimIo<4>,
    inject: Inject,
    at: f64,
    frozen_status: Option<u16>,
}

impl Io<4> for Faulty {
    fn read(&mut self, m: &mut Measurements<4>, h: &mut Health<4>) -> Result<(), IoError> {
        self.inner.read(m, h)?;
        h.wkc_expected = 12;
        h.wkc = 12;
        h.devices = 9;
        for s in h.al_states.iter_mut().take(9) {
            *s = taut_runtime::io::AlState::Op;
        }
        if h.time >= self.at - 1e-9 {
            match self.inject {
                Inject::WorkingCounter => h.wkc = 11,
                Inject::DriveFault => h.statusword[1] = 0x0018,
                Inject::BusLost => {
                    h.exchange = taut_runtime::io::Exchange::Lost;
                    h.wkc = 0;
                }
                Inject::StaleLoadCell => {
                    let s = *self.frozen_status.get_or_insert(h.load_cell_status[2]);
                    h.load_cell_status[2] = s;
                    h.load_cell_toggle[2] = s & 0x8000 != 0;
                }
            }
        }
        Ok(())
    }

    fn write(&mut self, c: &Command<4>) -> Result<(), IoError> {
        self.inner.write(c)
    }

    fn truth(&self) -> Option<Truth<'_>> {
        self.inner.truth()
    }
}

fn run_with(inject: Inject) -> RunResult {
    let sc = scenario();
    assert!(
        sc.controller_overrides().is_empty(),
        "scenario 1 runs the generated defaults"
    );
    let controller = robot::Controller::default();
    let period = controller.period();
    let runner = Runner::new(sc.plan(), controller, &RunOptions::default()).expect("runner");
    let mut io = Faulty {
        inner: sim_io::<4>(&sc, period).expect("plant"),
        inject,
        at: 5.0,
        frozen_status: None,
    };
    let mut clock = SimClock::new(runner.config().period_ns);
    runner.run(&mut io, &mut clock)
}

/// Each injected fault: the safe hold is in the output of a cycle at most 10 ms after the
/// fault appeared, its cause is the first fault logged, the hold keeps the cables taut
/// (true tension ≥ u_min / 2 over the hold) and the run ends with the drives disabled.
#[test]
fn injected_faults_end_in_the_safe_hold_within_10_ms_with_the_cause_logged() {
    for (inject, check, latency_cycles) in [
        (Inject::WorkingCounter, Check::WorkingCounter, 0),
        (Inject::DriveFault, Check::DriveFault, 0),
        (Inject::StaleLoadCell, Check::LoadCellStale, 6),
    ] {
        let r = run_with(inject);
        let cause = r
            .stop_cause
            .unwrap_or_else(|| panic!("{inject:?}: no fault"));
        assert_eq!(cause.cause.check(), check, "{inject:?}: {cause:?}");
        assert_eq!(r.faults.first(), Some(&cause), "{inject:?}: logged first");
        let fault_time = cause.time_ns as f64 * 1e-9;
        assert!(
            (5.0 - 1e-9..5.0 + 0.008).contains(&fault_time),
            "{inject:?}: detected at {fault_time} s"
        );
        let hold = r
            .first_time_in(Phase::SafeHold)
            .unwrap_or_else(|| panic!("{inject:?}: no safe hold"));
        // The hold is the output of the cycle that saw the fault (or of the stale check's
        // sixth cycle); that output is written at this cycle's time.
        assert!(
            hold >= 5.0 - 1e-9 && hold - 5.0 <= 0.010,
            "{inject:?}: safe hold at {hold} s, fault at 5 s"
        );
        let expected_hold = 5.0 + latency_cycles as f64 * r.period;
        assert!(
            (hold - expected_hold).abs() < 1e-6,
            "{inject:?}: hold at {hold} s, expected {expected_hold} s"
        );
        assert!(matches!(cause.cause, c if c.check() == check));
        if inject == Inject::DriveFault {
            assert!(matches!(
                cause.cause,
                Cause::DriveFault {
                    drive: 1,
                    statusword: 0x0018
                }
            ));
        }
        // Running before the fault, never the controller after it.
        let log = &r.sim.log;
        for k in 0..log.len() {
            let p = r.phase_at(k);
            if log.time[k] < 5.0 - 1e-9 && log.time[k] > 0.01 {
                assert_eq!(p, Phase::Running, "{inject:?} at {} s", log.time[k]);
            }
            if log.time[k] >= hold - 1e-9 {
                assert_ne!(p, Phase::Running, "{inject:?} at {} s", log.time[k]);
            }
        }
        // The hold keeps the cables taut (the plant's truth).
        let u_min = r.sim.limits.0;
        for k in 0..log.len() {
            let p = r.phase_at(k);
            if p == Phase::SafeHold {
                let lowest = log
                    .tension_at(k)
                    .iter()
                    .cloned()
                    .fold(f64::INFINITY, f64::min);
                assert!(
                    lowest >= 0.5 * u_min,
                    "{inject:?}: tension {lowest:.2} N at {} s in the hold",
                    log.time[k]
                );
            }
        }
        // Hold (2 s), then disabled.
        assert_eq!(r.ending, Ending::Disabled, "{inject:?}");
        assert_eq!(r.final_state, State::Disabled, "{inject:?}");
        let disabling = r.first_time_in(Phase::Disabling).expect("disabling");
        assert!(
            (disabling - hold - 2.0).abs() < 0.002,
            "{inject:?}: {disabling}"
        );
    }
}

/// Counts the heap allocations of the calling thread (the other tests of this binary run
/// on their own threads and do not disturb the count).
mod counting {
    use std::alloc::{GlobalAlloc, Layout, System};
    use std::cell::Cell;

    thread_local! {
        static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
    }

    pub struct Counting;

    unsafe impl GlobalAlloc for Counting {
        unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
            let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
            unsafe { System.alloc(layout) }
        }

        unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
            unsafe { System.dealloc(ptr, layout) }
        }

        unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
            let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
            unsafe { System.realloc(ptr, layout, new_size) }
        }
    }

    pub fn allocations() -> u64 {
        ALLOCATIONS.with(Cell::get)
    }
}

#[global_allocator]
static ALLOCATOR: counting::Counting = counting::Counting;

/// No allocation per cycle: a run of 3 s allocates exactly as often as a run of 1 s
/// (everything is reserved up front; the count covers the runner, the controller, the
/// supervisor — every plausibility check on, a calibrated description's length drift
/// included — and the simulated plant behind `SimIo`).
#[test]
fn the_loop_does_not_allocate_per_cycle() {
    let mut sc = scenario();
    sc.robot.length_drift = Some(0.3e-3);
    let count = |duration: f64| {
        let controller = robot::Controller::default();
        let period = controller.period();
        let options = RunOptions {
            duration: Some(duration),
            ..RunOptions::default()
        };
        let runner = Runner::new(sc.plan(), controller, &options).expect("runner");
        let mut io = sim_io::<4>(&sc, period).expect("plant");
        let mut clock = SimClock::new(runner.config().period_ns);
        let before = counting::allocations();
        let r = runner.run(&mut io, &mut clock);
        let after = counting::allocations();
        assert_eq!(r.ending, Ending::Completed);
        (after - before, r.sim.log.len())
    };
    let (short, short_rows) = count(1.0);
    let (long, long_rows) = count(3.0);
    assert!(long_rows > short_rows + 1900);
    assert!(
        short > 0,
        "the counter counts (the log is reserved up front)"
    );
    assert_eq!(
        short, long,
        "allocations: {short} for {short_rows} cycles, {long} for {long_rows} cycles"
    );
}

/// The bus gone (no frame comes back from 5 s on): the fault reaction starts within
/// 10 ms with `BusLost` logged (a hold that ramps every speed to 0 — no force is trusted —
/// or Disabling at once, as the supervisor decides), it reaches Disabling within 20 ms
/// (the hold gives up on a bus that stays lost) and ends Disabled (after the disable
/// timeout: the drives cannot confirm).
#[test]
fn a_lost_bus_ends_in_the_fault_reaction_with_the_cause_logged() {
    let r = run_with(Inject::BusLost);
    let cause = r.stop_cause.expect("a fault");
    assert_eq!(cause.cause.check(), Check::BusLost, "{cause:?}");
    let at = cause.time_ns as f64 * 1e-9;
    assert!(
        (5.0 - 1e-9..5.0 + 0.010).contains(&at),
        "detected at {at} s"
    );
    let log = &r.sim.log;
    let reaction = (0..log.len())
        .find(|&k| log.time[k] > 1.0 && r.phase_at(k) != Phase::Running)
        .map(|k| (log.time[k], r.phase_at(k)))
        .expect("a fault reaction");
    assert!(
        matches!(reaction.1, Phase::SafeHold | Phase::Disabling) && reaction.0 - 5.0 <= 0.010,
        "{reaction:?}"
    );
    let disabling = r.first_time_in(Phase::Disabling).expect("disabling");
    assert!(disabling - 5.0 <= 0.020, "disabling at {disabling} s");
    assert_eq!(r.ending, Ending::Disabled);
    assert_eq!(r.final_state, State::Disabled);
}

/// A simulated clock whose cycles take 1.5 periods of work from `at_ns` on.
struct SlowFrom {
    inner: SimClock,
    at_ns: u64,
}

impl CycleClock for SlowFrom {
    fn start_cycle(&mut self, k: u64) -> CycleStart {
        let start = self.inner.start_cycle(k);
        if start.time_ns >= self.at_ns {
            self.inner.work_ns = self.inner.period_ns() * 3 / 2;
        }
        start
    }

    fn now_ns(&mut self) -> u64 {
        self.inner.now_ns()
    }

    fn period_ns(&self) -> u64 {
        self.inner.period_ns()
    }

    fn is_simulated(&self) -> bool {
        true
    }
}

/// Cycle overruns from 5 s on (every cycle's work takes 1.5 periods, on the simulated
/// clock): more than 2 in a row is a fault, so the hold starts on the third, within 10 ms,
/// with `Overrun` logged.
#[test]
fn overruns_end_in_the_safe_hold_within_10_ms() {
    let sc = scenario();
    let controller = robot::Controller::default();
    let period = controller.period();
    let runner = Runner::new(sc.plan(), controller, &RunOptions::default()).expect("runner");
    let mut io = sim_io::<4>(&sc, period).expect("plant");
    let mut clock = SlowFrom {
        inner: SimClock::new(runner.config().period_ns),
        at_ns: 5_000_000_000,
    };
    let r = runner.run(&mut io, &mut clock);
    let cause = r.stop_cause.expect("a fault");
    assert!(
        matches!(cause.cause, Cause::Overrun { consecutive: 3, .. }),
        "{cause:?}"
    );
    let hold = r.first_time_in(Phase::SafeHold).expect("hold");
    assert!(
        (hold - 5.002).abs() < 1e-6 && hold - 5.0 <= 0.010,
        "hold at {hold} s"
    );
    assert!(r.stats.overruns > 3);
    assert_eq!(r.ending, Ending::Disabled);
}
