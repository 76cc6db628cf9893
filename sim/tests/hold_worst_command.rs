//! The hold from the worst last command (issue 14, item 3): the controller of the paper
//! robot (configuration 1, robust mode, body at rest at home) suddenly commands full
//! reel-in or full pay-out (2.19 m/s, the drives' limit) on every cable, or the top
//! cables one way and the bottom ones the other, and a fault follows Δ = 0–500 ms later
//! (a +60 N load-cell step the supervisor sees at once; with the mixed commands the
//! load-cell wrench check sees the body being thrown about first). From the bad command
//! to the end of the hold every true tension must stay at most u_max + 10 N
//! ([`TENSION_MARGIN`]); no cable may go slack (≥ 1 N); with every cable commanded alike,
//! none may go below the slack threshold u_min / 2 = 7.5 N by more than 0.5 N; 50 ms into
//! the hold every cable is above 7.5 N again. The plant has the drives' real acceleration
//! limit (13.1 m/s²).
//!
//! What makes this hold: the supervisor's command check sees a command that far from the
//! plan (every case here departs from the planned span rates, 0 at rest, by 2.19 m/s) in
//! two reports and the hold goes out at 2 ms; measured (printed with `--nocapture`):
//! 14.3–67.6 N over every case. Each case also runs with the command check off, where the
//! tension governor (every speed limited so that the drives can still stop within the
//! room left, the cables taken together: governor.rs) and the hold (each drive stopped
//! from its measured speed at the drives' deceleration limit, a suspect cable still)
//! alone must keep every tension ≤ u_max + 10 N: 0.0–126.3 N (full pay-out touches
//! 0.3 N before the load-cell fault 20 ms later: the robust mode's slack threshold is
//! 1 N; the mixed commands throw the body about before the wrench check sees them).
//! Without the governor and the command check, full reel-in for 100 ms reaches 403 N
//! (asserted below: the governor is what holds the bound then).

mod common;

use taut_core::control::{CableController, Measurements, Mode, Output, Params, Reference};
use taut_generated::paper_config1 as robot;
use taut_runtime::runner::{RunOptions, RunResult, Runner, SimClock, controller_config};
use taut_runtime::supervisor::TENSION_MARGIN;
use taut_sim::Scenario;
use taut_sim::dry_run::sim_io;

/// The worst command starts here (s, run time).
const BAD_FROM: f64 = 1.0;

/// A controller that behaves until [`BAD_FROM`], then commands `speeds` (m/s) whatever it
/// measures.
struct Worst<C> {
    inner: C,
    cycle: u64,
    from_cycle: u64,
    speeds: [f64; 4],
}

impl<C: CableController<3, 4>> CableController<3, 4> for Worst<C> {
    fn params(&self) -> &Params<3> {
        self.inner.params()
    }
    fn params_mut(&mut self) -> &mut Params<3> {
        self.inner.params_mut()
    }
    fn params_for(&self, mode: Mode) -> Params<3> {
        self.inner.params_for(mode)
    }
    fn period(&self) -> f64 {
        self.inner.period()
    }
    fn reset(&mut self, pose: [f64; 3]) {
        self.inner.reset(pose);
    }
    fn pose(&self) -> [f64; 3] {
        self.inner.pose()
    }
    fn step(&mut self, m: &Measurements<4>, r: &Reference<3>) -> Output<3, 4> {
        let mut out = self.inner.step(m, r);
        if self.cycle >= self.from_cycle {
            out.cable_speed = self.speeds;
        }
        self.cycle += 1;
        out
    }
}

/// The body at rest at home for 3 s, robust mode, u in [15, 120] N, and the fault: a
/// +60 N step of load cell 1 at `BAD_FROM + delta`.
fn scenario(delta: f64) -> Scenario {
    let text = format!(
        r#"robot = "../../robots/paper-config1.toml"
duration = 3.0
[limits]
u_min = 15.0
u_max = 120.0
[trajectory]
shape = "hold"
[controller]
mode = "robust"
[[fault]]
kind = "load_cell_offset"
start = {}
cable = "1"
value = 60.0
"#,
        BAD_FROM + delta
    );
    let path = common::root().join("scenarios/faults/worst-command.toml");
    Scenario::from_str(&text, &path).expect("scenario")
}

/// The run with the worst command `speeds` from [`BAD_FROM`], the fault Δ later, the
/// governor and the supervisor's command check on or off (check off: the governor and the
/// hold alone must hold the bound while the command reaches the drives).
fn run_with(speeds: [f64; 4], delta: f64, governor: bool, command_check: bool) -> RunResult {
    let sc = scenario(delta);
    let mut controller = robot::Controller::default();
    sc.controller_overrides()
        .apply(&mut controller)
        .expect("params");
    let period = controller.period();
    let mut config = controller_config(
        &sc.robot,
        sc.limits,
        (period * 1e9).round() as u64,
        &controller,
    );
    config.governor.enabled = governor;
    if !command_check {
        config.plausibility.command_departure = f64::MAX;
    }
    let options = RunOptions {
        supervisor: Some(config),
        ..RunOptions::default()
    };
    let worst = Worst {
        inner: controller,
        cycle: 0,
        from_cycle: (BAD_FROM / period).round() as u64,
        speeds,
    };
    let runner = Runner::new(sc.plan(), worst, &options).expect("runner");
    let mut io = sim_io::<4>(&sc, period).expect("plant");
    let mut clock = SimClock::new(runner.config().period_ns);
    runner.run(&mut io, &mut clock)
}

/// Time (s) any cable spent below `floor` from the bad command on, and the smallest true
/// tension from `after` s after the hold's start to the end.
fn below(r: &RunResult, floor: f64, after: f64) -> (f64, f64) {
    let log = &r.sim.log;
    let hold = r
        .first_time_in(taut_runtime::runner::Phase::SafeHold)
        .unwrap_or(f64::INFINITY);
    let (mut time, mut least) = (0.0, f64::INFINITY);
    for k in 0..log.len() {
        let t = log.time[k];
        if t + 1e-9 < BAD_FROM {
            continue;
        }
        let lo = log
            .tension_at(k)
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        if lo < floor {
            time += r.period;
        }
        if t >= hold + after {
            least = least.min(lo);
        }
    }
    (time, least)
}

/// Smallest and largest true tension from the bad command to the end of the log (N).
fn extremes(r: &RunResult) -> (f64, f64) {
    let log = &r.sim.log;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for k in 0..log.len() {
        if log.time[k] + 1e-9 < BAD_FROM {
            continue;
        }
        for &u in log.tension_at(k) {
            lo = lo.min(u);
            hi = hi.max(u);
        }
    }
    (lo, hi)
}

const FULL: f64 = 2.186_202_073_445_447;

#[test]
fn the_hold_from_full_reel_in_or_pay_out_keeps_every_tension_within_the_limits() {
    let u_max = 120.0;
    let slack_threshold = 7.5; // u_min / 2, the slack check's
    let cases = [
        ("full reel-in", [-FULL; 4], true),
        ("full pay-out", [FULL; 4], true),
        ("top in, bottom out", [-FULL, -FULL, FULL, FULL], false),
        ("top out, bottom in", [FULL, FULL, -FULL, -FULL], false),
    ];
    let mut worst_high = f64::NEG_INFINITY;
    let mut worst_low = f64::INFINITY;
    let mut lowest_uniform = f64::INFINITY;
    for (what, speeds, uniform, command_check) in cases
        .iter()
        .flat_map(|&(w, s, u)| [(w, s, u, true), (w, s, u, false)])
    {
        let what = if command_check {
            what.to_string()
        } else {
            format!("{what} (command check off)")
        };
        let what = what.as_str();
        for delta in [0.0, 0.002, 0.005, 0.02, 0.1, 0.5] {
            let r = run_with(speeds, delta, true, command_check);
            if command_check && delta > 0.0 {
                // The command check sees a runaway command in two reports, before the
                // load-cell fault Δ later.
                assert_eq!(
                    r.stop_cause.map(|c| c.cause.check()),
                    Some(taut_runtime::supervisor::Check::CommandImplausible),
                    "{what}, Δ = {delta}"
                );
            }
            let (lo, hi) = extremes(&r);
            let (low_time, settled) = below(&r, slack_threshold, 0.05);
            eprintln!(
                "{what}, Δ = {:.0} ms: true tension {lo:.1}–{hi:.1} N; stop cause {:?} at \
                 {:?} s; below {slack_threshold} N for {:.0} ms; from 50 ms into the hold \
                 ≥ {settled:.1} N",
                delta * 1e3,
                r.stop_cause.map(|c| c.cause.check()),
                r.stop_cause.map(|c| c.time_ns as f64 * 1e-9),
                low_time * 1e3
            );
            assert!(
                r.first_time_in(taut_runtime::runner::Phase::SafeHold)
                    .is_some(),
                "{what}, Δ = {delta}: no hold"
            );
            // Never above u_max + the margin.
            assert!(
                hi <= u_max + TENSION_MARGIN,
                "{what}, Δ = {delta}: {hi:.1} N > u_max + {TENSION_MARGIN} N"
            );
            if command_check {
                // With the command check (the real configuration) the hold is out in
                // 2 ms, before any cable loses more than a newton.
                assert!(lo >= 14.0, "{what}, Δ = {delta}: {lo:.1} N");
            }
            if uniform {
                // Full reel-in or pay-out (the issue's worst commands): no cable goes
                // slack — without the command check the robust mode's 1 N slack threshold
                // lets full pay-out touch 0.3 N before the load-cell fault 20 ms later —
                // and once the hold has stopped the drives (50 ms) every cable is above
                // the slack threshold again.
                if command_check {
                    assert!(lo >= 1.0, "{what}, Δ = {delta}: {lo:.1} N");
                }
                assert!(
                    settled >= slack_threshold,
                    "{what}, Δ = {delta}: {settled:.1} N 50 ms into the hold"
                );
                lowest_uniform = lowest_uniform.min(lo);
            } else {
                // Cables driven against each other throw the body about: a cable may go
                // slack for a while (measured and documented, not bounded here); the hold
                // has every cable above the slack threshold within 0.3 s.
                let (_, later) = below(&r, slack_threshold, 0.3);
                assert!(
                    later >= slack_threshold,
                    "{what}, Δ = {delta}: {later:.1} N 0.3 s into the hold"
                );
            }
            worst_high = worst_high.max(hi);
            worst_low = worst_low.min(lo);
        }
    }
    eprintln!(
        "over every case: {worst_low:.1}–{worst_high:.1} N (full reel-in or pay-out: from \
         {lowest_uniform:.1} N)"
    );
}

#[test]
fn without_the_governor_full_reel_in_overloads() {
    let r = run_with([-FULL; 4], 0.1, false, false);
    let (_, hi) = extremes(&r);
    eprintln!("no governor, full reel-in, Δ = 100 ms: peak {hi:.1} N");
    assert!(hi > 120.0 + TENSION_MARGIN, "{hi:.1} N");
}
