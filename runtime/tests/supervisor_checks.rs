//! The supervisor's checks, safe hold and Disabling, table-tested on the shared rig
//! (`supervisor_rig.rs`): one row per check of the module docs' table, each asserting the
//! logged cause, the state after the reaction and the latency in simulated time from the
//! fault to the first output frame with the hold, against the documented latency and
//! 10 ms. Then what the checks must not do (force checks before Running, rising-edge
//! logging), the stop cause, the hold itself in the rig's cable model, the end of the hold
//! (Disabling, Disabled, the disable timeout, restart), the lost bus and the cycle
//! statistics.
//!
//! Latency convention (the docs'): a fault occurs right after the last clean report at
//! `t0`; the first report that can show it is at `t0 + T`; the supervisor decides the hold
//! in the report at `t`, and the hold goes out in the next frame at `t + T`. Latency =
//! `t + T − t0`. The rig's faults are injected that way, i.e. in the worst case, so the
//! measured latency equals the documented one.
//!
//! Simulated time only: every time is a report time the test chose.

#[path = "supervisor_rig.rs"]
mod rig;

use rig::{K_CABLE, M, PERIOD, Rig};
use taut_runtime::supervisor::cia402::{CW_DISABLE_VOLTAGE, CW_ENABLE_OPERATION, CW_QUICK_STOP};
use taut_runtime::supervisor::{
    AlState, Cause, Check, Config, ConfigError, DriveState, FaultRecord, JITTER_BINS,
    MAX_HOLD_LATENCY_NS, Outputs, SequencerConfig, State, Supervisor, catch_target, hold_target,
    load_cell_bits, ramp,
};

const MS: u64 = 1_000_000;

/// The numbers (ms) of the latency column of the module docs' table in the row whose first
/// column is `check`.
fn documented_ms(check: &str) -> Vec<u64> {
    let docs = include_str!("../src/supervisor/mod.rs");
    let prefix = format!("//! | {check} |");
    let row = docs
        .lines()
        .find(|l| l.starts_with(&prefix))
        .unwrap_or_else(|| panic!("no row {check:?} in the docs table"));
    let latency = row
        .trim_end()
        .trim_end_matches('|')
        .rsplit('|')
        .next()
        .unwrap_or("");
    let words: Vec<&str> = latency.split_whitespace().collect();
    let ms: Vec<u64> = words
        .windows(2)
        .filter(|w| w[1].starts_with("ms"))
        .filter_map(|w| w[0].parse().ok())
        .collect();
    assert!(!ms.is_empty(), "no latency in {row:?}");
    ms
}

/// The latency [`Config::latencies_ns`] lists for `key`.
fn listed(config: &Config, key: &str) -> u64 {
    config
        .latencies_ns()
        .iter()
        .find(|&&(name, _)| name == key)
        .unwrap_or_else(|| panic!("{key:?} not in latencies_ns"))
        .1
}

/// The sequencer's give-up while starting (not in `latencies_ns`: speeds are 0 then):
/// (timeout + 1) reports in one state, plus the frame.
fn enable_timeout_ns(c: &Config) -> u64 {
    (u64::from(c.sequencer.transition_timeout_cycles) + 2) * c.period_ns
}

/// resets × (hold + 1) reports, plus the frame.
fn resets_exhausted_ns(c: &Config) -> u64 {
    (u64::from(c.sequencer.max_fault_resets) * (u64::from(c.sequencer.fault_reset_hold_cycles) + 1)
        + 1)
        * c.period_ns
}

/// A fault reaction as the tests see it.
#[derive(Debug)]
struct Reaction {
    /// Report time of the cycle that decided the hold.
    decided_ns: u64,
    /// Frame with the hold minus the last clean report.
    latency_ns: u64,
    out: Outputs<M>,
    /// Records logged up to and including the deciding cycle.
    faults: Vec<FaultRecord>,
    /// Cycles from the first faulty one to the deciding one (1 = the first).
    cycles: u32,
}

/// Calls `inject(rig, k)` before each cycle `k` (0 first; `missed`: cycles without a
/// report) until the supervisor is in the fault reaction. `t0` is the last clean report.
/// Asserts nothing is logged and the controller stays in use before the reaction.
fn react(rig: &mut Rig, t0: u64, missed: bool, mut inject: impl FnMut(&mut Rig, u32)) -> Reaction {
    let mut faults = Vec::new();
    for k in 0..300 {
        inject(rig, k);
        let t = rig.report_time();
        let before = rig.sup.state();
        let out = if missed {
            rig.missed_cycle()
        } else {
            rig.cycle()
        };
        faults.extend(rig.sup.drain_faults());
        if out.state.is_fault_reaction() {
            return Reaction {
                decided_ns: t,
                latency_ns: t + PERIOD - t0,
                out,
                faults,
                cycles: k + 1,
            };
        }
        assert!(faults.is_empty(), "logged before the reaction: {faults:?}");
        assert_eq!(out.state, before, "cycle {k}");
    }
    panic!("no fault reaction; state {:?}", rig.sup.state());
}

/// One row of the checks table.
struct Row {
    /// The first column of the docs table (`None`: the row's config differs from the
    /// defaults the docs' numbers are for).
    doc: Option<&'static str>,
    check: Check,
    /// The cause carries the right data.
    cause: fn(&Cause) -> bool,
    /// The latency the docs promise for the row's config.
    documented: fn(&Config) -> u64,
    config: fn(&mut Config),
    /// `Some`: the fault happens while starting (set up before the first report).
    starting: Option<fn(&mut Rig)>,
    inject: fn(&mut Rig, u32),
    missed: bool,
}

fn sw(state: DriveState) -> u16 {
    state.statusword()
}

fn rows() -> Vec<Row> {
    vec![
        Row {
            doc: Some("working counter"),
            check: Check::WorkingCounter,
            cause: |c| {
                *c == Cause::WorkingCounter {
                    exchange: 1,
                    expected: 6,
                    actual: 5,
                }
            },
            documented: |c| listed(c, "working counter / bus lost"),
            config: |_| {},
            starting: None,
            inject: |r, _| r.wkc[1].actual = 5,
            missed: false,
        },
        Row {
            // One of the two exchanges came back empty: a working counter, not the bus.
            doc: Some("working counter"),
            check: Check::WorkingCounter,
            cause: |c| {
                *c == Cause::WorkingCounter {
                    exchange: 0,
                    expected: 12,
                    actual: 0,
                }
            },
            documented: |c| listed(c, "working counter / bus lost"),
            config: |_| {},
            starting: None,
            inject: |r, _| r.wkc[0].actual = 0,
            missed: false,
        },
        Row {
            // A single lost report (the bus answers again in the next cycle).
            doc: Some("bus lost"),
            check: Check::BusLost,
            cause: |c| *c == Cause::BusLost { exchanges: 2 },
            documented: |c| listed(c, "working counter / bus lost"),
            config: |_| {},
            starting: None,
            inject: |r, k| {
                for w in &mut r.wkc {
                    w.actual = if k == 0 { 0 } else { w.expected };
                }
            },
            missed: false,
        },
        Row {
            doc: Some("AL state"),
            check: Check::AlState,
            cause: |c| {
                *c == Cause::AlState {
                    device: 6,
                    state: AlState::SafeOp,
                }
            },
            documented: |c| listed(c, "AL state"),
            config: |_| {},
            starting: None,
            inject: |r, _| r.al[6] = AlState::SafeOp,
            missed: false,
        },
        Row {
            doc: Some("AL state"),
            check: Check::AlState,
            cause: |c| {
                *c == Cause::AlState {
                    device: 8,
                    state: AlState::Error(8),
                }
            },
            documented: |c| listed(c, "AL state"),
            config: |_| {},
            starting: None,
            inject: |r, _| r.al[8] = AlState::from_register(0x18),
            missed: false,
        },
        Row {
            doc: Some("drive fault / left operation"),
            check: Check::DriveFault,
            cause: |c| {
                matches!(*c, Cause::DriveFault { drive: 2, statusword }
                    if DriveState::decode(statusword) == Some(DriveState::Fault))
            },
            documented: |c| listed(c, "drive fault / left operation"),
            config: |_| {},
            starting: None,
            inject: |r, k| {
                if k == 0 {
                    r.drives[2].state = DriveState::Fault;
                }
            },
            missed: false,
        },
        Row {
            doc: Some("drive fault / left operation"),
            check: Check::DriveLeftOperation,
            cause: |c| {
                matches!(*c, Cause::DriveLeftOperation { drive: 1, statusword }
                    if DriveState::decode(statusword) == Some(DriveState::SwitchOnDisabled))
            },
            documented: |c| listed(c, "drive fault / left operation"),
            config: |_| {},
            starting: None,
            inject: |r, k| {
                if k == 0 {
                    r.drives[1].state = DriveState::SwitchOnDisabled;
                }
            },
            missed: false,
        },
        Row {
            // An undecodable statusword is no longer Operation enabled either.
            doc: Some("drive fault / left operation"),
            check: Check::DriveLeftOperation,
            cause: |c| {
                *c == Cause::DriveLeftOperation {
                    drive: 3,
                    statusword: 0x0001,
                }
            },
            documented: |c| listed(c, "drive fault / left operation"),
            config: |_| {},
            starting: None,
            inject: |r, _| r.statusword_override[3] = Some(0x0001),
            missed: false,
        },
        Row {
            // A drive that ignores shutdown; a short timeout so the row fits 10 ms.
            doc: None,
            check: Check::EnableTimeout,
            cause: |c| {
                *c == Cause::EnableTimeout {
                    drive: 1,
                    statusword: sw(DriveState::SwitchOnDisabled),
                }
            },
            documented: enable_timeout_ns,
            config: |c| c.sequencer.transition_timeout_cycles = 5,
            starting: Some(|r| r.statusword_override[1] = Some(sw(DriveState::SwitchOnDisabled))),
            inject: |_, _| {},
            missed: false,
        },
        Row {
            // A fault that never clears; two resets held two cycles each.
            doc: None,
            check: Check::FaultResetExhausted,
            cause: |c| matches!(*c, Cause::FaultResetExhausted { drive: 2, .. }),
            documented: resets_exhausted_ns,
            config: |c| {
                c.sequencer.max_fault_resets = 2;
                c.sequencer.fault_reset_hold_cycles = 2;
            },
            starting: Some(|r| {
                r.drives[2].state = DriveState::Fault;
                r.drives[2].failing_resets = u32::MAX;
            }),
            inject: |_, _| {},
            missed: false,
        },
        Row {
            doc: Some("load-cell error / NaN"),
            check: Check::LoadCellError,
            cause: |c| matches!(*c, Cause::LoadCellError { cable: 2, status } if status & load_cell_bits::OVERRANGE != 0),
            documented: |c| listed(c, "load-cell error bits / NaN"),
            config: |_| {},
            starting: None,
            inject: |r, _| r.lc_bits[2] = load_cell_bits::OVERRANGE,
            missed: false,
        },
        Row {
            doc: Some("load-cell error / NaN"),
            check: Check::LoadCellError,
            cause: |c| matches!(*c, Cause::LoadCellError { cable: 0, status } if status & load_cell_bits::TXPDO_STATE != 0),
            documented: |c| listed(c, "load-cell error bits / NaN"),
            config: |_| {},
            starting: None,
            inject: |r, _| r.lc_bits[0] = load_cell_bits::TXPDO_STATE,
            missed: false,
        },
        Row {
            doc: Some("load-cell error / NaN"),
            check: Check::ForceNotFinite,
            cause: |c| *c == Cause::ForceNotFinite { cable: 3 },
            documented: |c| listed(c, "load-cell error bits / NaN"),
            config: |_| {},
            starting: None,
            inject: |r, _| r.forces[3] = f64::NAN,
            missed: false,
        },
        Row {
            doc: Some("load-cell error / NaN"),
            check: Check::ForceNotFinite,
            cause: |c| *c == Cause::ForceNotFinite { cable: 1 },
            documented: |c| listed(c, "load-cell error bits / NaN"),
            config: |_| {},
            starting: None,
            inject: |r, _| r.forces[1] = f64::INFINITY,
            missed: false,
        },
        Row {
            // The toggle stops right after the last clean report: the next report carries
            // no fresh sample.
            doc: Some("load-cell stale"),
            check: Check::LoadCellStale,
            cause: |c| {
                *c == Cause::LoadCellStale {
                    cable: 0,
                    cycles: 6,
                }
            },
            documented: |c| listed(c, "load-cell stale"),
            config: |_| {},
            starting: None,
            inject: |r, k| {
                if k == 0 {
                    r.frozen[0] = true;
                    r.toggles[0] = !r.toggles[0];
                }
            },
            missed: false,
        },
        Row {
            doc: Some("slack"),
            check: Check::Slack,
            cause: |c| {
                *c == Cause::Slack {
                    cable: 2,
                    force: 5.0,
                }
            },
            documented: |c| listed(c, "slack"),
            config: |_| {},
            starting: None,
            inject: |r, _| r.forces[2] = 5.0,
            missed: false,
        },
        Row {
            doc: Some("over-force"),
            check: Check::OverForce,
            cause: |c| {
                *c == Cause::OverForce {
                    cable: 1,
                    force: 160.0,
                }
            },
            documented: |c| listed(c, "over-force"),
            config: |_| {},
            starting: None,
            inject: |r, _| r.forces[1] = 160.0,
            missed: false,
        },
        Row {
            doc: Some("over-speed"),
            check: Check::OverSpeed,
            cause: |c| {
                *c == Cause::OverSpeed {
                    cable: 3,
                    speed: -0.8,
                }
            },
            documented: |c| listed(c, "over-speed"),
            config: |c| c.max_cable_speed = 0.5,
            starting: None,
            inject: |r, _| r.measured[3] = -0.8,
            missed: false,
        },
        Row {
            doc: Some("command NaN"),
            check: Check::CommandNotFinite,
            cause: |c| *c == Cause::CommandNotFinite { cable: 0 },
            documented: |c| listed(c, "command NaN"),
            config: |_| {},
            starting: None,
            inject: |r, _| r.commanded[0] = f64::NAN,
            missed: false,
        },
        Row {
            doc: Some("command NaN"),
            check: Check::CommandNotFinite,
            cause: |c| *c == Cause::CommandNotFinite { cable: 2 },
            documented: |c| listed(c, "command NaN"),
            config: |_| {},
            starting: None,
            inject: |r, _| r.commanded[2] = f64::NEG_INFINITY,
            missed: false,
        },
        Row {
            // Every cycle takes 1.3 ms (no flag: the duration alone counts).
            doc: Some("overrun"),
            check: Check::Overrun,
            cause: |c| {
                *c == Cause::Overrun {
                    consecutive: 3,
                    duration_ns: 1_300_000,
                }
            },
            documented: |c| listed(c, "overrun"),
            config: |_| {},
            starting: None,
            inject: |r, _| r.duration_ns = 1_300_000,
            missed: false,
        },
        Row {
            // The runner flags the missed deadline.
            doc: Some("overrun"),
            check: Check::Overrun,
            cause: |c| matches!(*c, Cause::Overrun { consecutive: 3, .. }),
            documented: |c| listed(c, "overrun"),
            config: |_| {},
            starting: None,
            inject: |r, _| r.overran = true,
            missed: false,
        },
        Row {
            // No report any more; the runner calls check_watchdog every period.
            doc: Some("watchdog"),
            check: Check::Watchdog,
            cause: |c| *c == Cause::Watchdog { silent_ns: 5 * MS },
            documented: |c| listed(c, "watchdog"),
            config: |_| {},
            starting: None,
            inject: |_, _| {},
            missed: true,
        },
    ]
}

#[test]
fn every_check_reaches_the_hold_within_its_documented_latency() {
    let rows = rows();
    // Every check of the docs table has a row (the sequencer's rows run with a shorter
    // timeout; `sequencer_give_up_with_the_defaults` checks the docs' numbers).
    // The first table of the module docs (the plausibility checks' table after it is
    // tested in supervisor_plausibility.rs).
    let docs = include_str!("../src/supervisor/mod.rs");
    let table = docs
        .lines()
        .skip_while(|l| !l.starts_with("//! | check |"))
        .take_while(|l| l.starts_with("//! |"));
    for line in table.filter(|l| l.starts_with("//! | ")).skip(1) {
        let name = line["//! | ".len()..].split(" |").next().unwrap();
        if name == "enable timeout / resets exhausted" {
            continue;
        }
        assert!(
            rows.iter().any(|r| r.doc == Some(name)),
            "no row for {name:?}"
        );
    }
    for check in [
        Check::EnableTimeout,
        Check::FaultResetExhausted,
        Check::DriveLeftOperation,
        Check::ForceNotFinite,
    ] {
        assert!(rows.iter().any(|r| r.check == check), "{check:?}");
    }

    for row in &rows {
        let mut config = Config::default();
        (row.config)(&mut config);
        config.validate().expect("valid");
        let (mut rig, t0) = match row.starting {
            None => {
                let rig = Rig::running(config);
                let t0 = rig.time_ns - PERIOD;
                (rig, t0)
            }
            Some(setup) => {
                let mut rig = Rig::new(config);
                // The supervisor was made at 0; the first report comes one period later.
                rig.time_ns = PERIOD;
                setup(&mut rig);
                (rig, 0)
            }
        };
        let before = rig.sup.state();
        let r = react(&mut rig, t0, row.missed, row.inject);
        let name = format!("{:?} ({:?})", row.check, row.doc);

        // Logged once, with its cause; the state is the hold with that cause.
        assert_eq!(r.faults.len(), 1, "{name}: {:?}", r.faults);
        let record = r.faults[0];
        assert_eq!(record.cause.check(), row.check, "{name}");
        assert!((row.cause)(&record.cause), "{name}: {:?}", record.cause);
        assert_eq!(record.time_ns, r.decided_ns, "{name}");
        assert_eq!(
            r.out.state,
            State::SafeHold {
                cause: record.cause,
                since_ns: r.decided_ns
            },
            "{name}"
        );
        assert!(!r.out.controller_in_use, "{name}");
        assert_eq!(rig.sup.stop_cause(), Some(record), "{name}");

        // Latency: as documented (the rig injects the worst case) and within 10 ms.
        let documented = (row.documented)(&config);
        eprintln!(
            "{name}: from {before:?}, {} reports, hold on the bus after {} ms (documented {} ms)",
            r.cycles,
            r.latency_ns as f64 / MS as f64,
            documented as f64 / MS as f64
        );
        assert!(r.latency_ns <= documented, "{name}: {}", r.latency_ns);
        assert_eq!(
            r.latency_ns, documented,
            "{name}: the worst case is reached"
        );
        assert!(r.latency_ns <= MAX_HOLD_LATENCY_NS, "{name}");
        if let Some(doc) = row.doc {
            let ms = documented_ms(doc);
            assert_eq!(
                ms.last().copied().map(|m| m * MS),
                Some(documented),
                "{name}: docs table vs Config::latencies_ns"
            );
        }

        // The fault persists (or, for the single lost report, the bus is back): the hold
        // goes on and the check does not log again (rising edge only).
        for k in 0..20 {
            (row.inject)(&mut rig, r.cycles + k);
            let out = if row.missed {
                rig.missed_cycle()
            } else {
                rig.cycle()
            };
            assert_eq!(out.state, r.out.state, "{name}, {k} cycles later");
            assert!(!out.controller_in_use);
        }
        // Nothing else is logged either (a drive that never enabled, in a hold begun
        // while starting, has not "left operation").
        let later: Vec<FaultRecord> = rig.sup.drain_faults().collect();
        assert!(later.is_empty(), "{name}: logged later {later:?}");
        assert_eq!(rig.sup.stop_cause(), Some(record));
    }
}

#[test]
fn latencies_of_the_docs_table_are_the_configs() {
    let c = Config::default();
    let pairs = [
        ("working counter", "working counter / bus lost"),
        ("bus lost", "working counter / bus lost"),
        ("AL state", "AL state"),
        (
            "drive fault / left operation",
            "drive fault / left operation",
        ),
        ("load-cell error / NaN", "load-cell error bits / NaN"),
        ("load-cell stale", "load-cell stale"),
        ("slack", "slack"),
        ("over-force", "over-force"),
        ("over-speed", "over-speed"),
        ("command NaN", "command NaN"),
        ("overrun", "overrun"),
        ("watchdog", "watchdog"),
    ];
    for (doc, key) in pairs {
        assert_eq!(
            documented_ms(doc).last().map(|m| m * MS),
            Some(listed(&c, key)),
            "{doc}"
        );
    }
    assert_eq!(c.latencies_ns().len(), 11);
    assert_eq!(c.worst_case_latency_ns(), 7 * MS);
    assert_eq!(
        documented_ms("enable timeout / resets exhausted"),
        [202, 64],
        "the sequencer's defaults"
    );
    assert_eq!(enable_timeout_ns(&c), 202 * MS);
    assert_eq!(resets_exhausted_ns(&c), 64 * MS);
}

#[test]
fn sequencer_give_up_with_the_defaults() {
    // (setup, check, documented): a drive stuck in Switch on disabled; a fault that never
    // clears. No motion while starting: every speed stays 0 and the controller unused.
    type Setup = fn(&mut Rig);
    let cases: [(Setup, Check, u64); 2] = [
        (
            |r| r.statusword_override[0] = Some(sw(DriveState::SwitchOnDisabled)),
            Check::EnableTimeout,
            202 * MS,
        ),
        (
            |r| {
                r.drives[3].state = DriveState::Fault;
                r.drives[3].failing_resets = u32::MAX;
            },
            Check::FaultResetExhausted,
            64 * MS,
        ),
    ];
    for (setup, check, documented) in cases {
        let mut rig = Rig::new(Config::default());
        rig.time_ns = PERIOD;
        rig.forces = [0.0; M]; // not pretensioned yet: no force check while starting
        setup(&mut rig);
        let mut faults = Vec::new();
        let mut decided = None;
        for _ in 0..300 {
            let t = rig.report_time();
            let out = rig.cycle();
            faults.extend(rig.sup.drain_faults());
            assert!(!out.controller_in_use);
            if out.state.is_fault_reaction() {
                decided = Some(t);
                break;
            }
            assert_eq!(out.state, State::Starting);
            assert_eq!(out.cable_speed, [0.0; M]);
        }
        let t = decided.expect("gave up");
        assert_eq!(t + PERIOD, documented, "{check:?}");
        assert_eq!(
            faults.iter().map(|f| f.cause.check()).collect::<Vec<_>>(),
            [check]
        );
        assert!(matches!(rig.sup.state(), State::SafeHold { cause, .. } if cause.check() == check));
    }
}

#[test]
fn stale_exactly_after_stale_cycles_plus_one_reports_without_a_sample() {
    for stale_cycles in [0, 1, 2, 5, 8] {
        let config = Config {
            stale_cycles,
            ..Config::default()
        };
        config.validate().expect("valid");
        let mut rig = Rig::running(config);
        let t0 = rig.time_ns - PERIOD;
        let r = react(&mut rig, t0, false, |r, k| {
            if k == 0 {
                r.frozen[1] = true;
                r.toggles[1] = !r.toggles[1];
            }
        });
        assert_eq!(r.cycles, stale_cycles + 1, "stale_cycles {stale_cycles}");
        assert_eq!(
            r.faults[0].cause,
            Cause::LoadCellStale {
                cable: 1,
                cycles: stale_cycles + 1
            }
        );
        assert_eq!(r.latency_ns, listed(&config, "load-cell stale"));
        // A stale force is not trusted: that cable's hold speed is 0.
        assert!(!r.out.force_trusted[1]);
        assert!(r.out.force_trusted[0] && r.out.force_trusted[2] && r.out.force_trusted[3]);
    }
    // A toggle that flips only every sixth report (5 unchanged reports in between) is
    // fresh enough with the default 5: each fresh sample resets the count.
    let mut rig = Rig::running(Config::default());
    for k in 0..60 {
        rig.frozen[2] = k % 6 != 5;
        let out = rig.cycle();
        assert_eq!(out.state, State::Running, "report {k}");
    }
    assert_eq!(rig.sup.drain_faults().count(), 0);
    // One more than the tolerance is too slow.
    let config = Config {
        stale_cycles: 9,
        ..Config::default()
    };
    assert!(matches!(
        config.validate(),
        Err(ConfigError::TooSlow {
            check: "load-cell stale",
            latency_ns: 11_000_000
        })
    ));
}

/// Rows of conditions that are no fault: (what, config, condition applied every cycle).
type Quiet = (&'static str, fn(&mut Config), fn(&mut Rig, u32));

#[test]
fn conditions_that_are_not_faults() {
    let quiet: [Quiet; 9] = [
        (
            "steady-state bit",
            |_| {},
            |r, _| r.lc_bits[0] = load_cell_bits::STEADY_STATE,
        ),
        (
            "force exactly at the slack threshold",
            |_| {},
            |r, _| r.forces[1] = 7.5,
        ),
        (
            "slack for one report less than slack_cycles",
            |_| {},
            |r, k| r.forces[1] = if k % 3 == 2 { 60.0 } else { 5.0 },
        ),
        (
            "force exactly at the over-force threshold",
            |_| {},
            |r, _| r.forces[2] = 150.0,
        ),
        (
            "over-force for one report",
            |_| {},
            |r, k| r.forces[2] = if k % 2 == 0 { 200.0 } else { 100.0 },
        ),
        (
            "over-speed with the check off (default)",
            |_| {},
            |r, _| r.measured = [1e3, -1e3, 50.0, 0.0],
        ),
        (
            "over-speed for two reports",
            |c| c.max_cable_speed = 0.5,
            |r, k| r.measured[0] = if k % 3 == 2 { 0.1 } else { 0.9 },
        ),
        (
            "two overruns in a row, then one on time",
            |_| {},
            |r, k| r.overran = k % 3 != 2,
        ),
        (
            "report 4 ms after the previous one (watchdog_ns, not more)",
            |_| {},
            |r, k| r.time_offset_ns = if k >= 10 { 3 * PERIOD as i64 } else { 0 },
        ),
    ];
    for (what, config, condition) in quiet {
        let mut c = Config::default();
        config(&mut c);
        let mut rig = Rig::running(c);
        for k in 0..60 {
            condition(&mut rig, k);
            let out = rig.cycle();
            assert_eq!(out.state, State::Running, "{what}: report {k}");
            assert!(out.controller_in_use);
        }
        let faults: Vec<_> = rig.sup.drain_faults().collect();
        assert!(faults.is_empty(), "{what}: {faults:?}");
    }
}

#[test]
fn a_non_finite_measured_speed_counts_as_over_speed_even_with_the_limit_off() {
    let mut rig = Rig::running(Config::default());
    let t0 = rig.time_ns - PERIOD;
    let r = react(&mut rig, t0, false, |r, _| r.measured[1] = f64::NAN);
    assert_eq!(r.faults.len(), 1);
    assert!(matches!(
        r.faults[0].cause,
        Cause::OverSpeed { cable: 1, speed } if speed.is_nan()
    ));
    assert_eq!(r.latency_ns, 4 * MS);
}

#[test]
fn watchdog_seen_by_a_late_report_and_at_its_exact_bound() {
    // check_watchdog: silent exactly watchdog_ns is no fault, 1 ns more is.
    let mut rig = Rig::running(Config::default());
    let last = rig.time_ns - PERIOD;
    let out = *rig.sup.check_watchdog(last + 4 * MS);
    assert_eq!(out.state, State::Running);
    let out = *rig.sup.check_watchdog(last + 4 * MS + 1);
    assert!(matches!(
        out.state,
        State::SafeHold { cause: Cause::Watchdog { silent_ns }, .. } if silent_ns == 4 * MS + 1
    ));
    // Without check_watchdog calls, the next report sees the gap.
    let mut rig = Rig::running(Config::default());
    rig.time_offset_ns = 4 * PERIOD as i64; // 5 ms after the previous report
    let t = rig.report_time();
    let out = rig.cycle();
    assert_eq!(
        out.state,
        State::SafeHold {
            cause: Cause::Watchdog { silent_ns: 5 * MS },
            since_ns: t
        }
    );
    let faults: Vec<_> = rig.sup.drain_faults().collect();
    assert_eq!(faults.len(), 1, "{faults:?}");
    // Missed cycles while the watchdog has not tripped repeat the last outputs.
    let mut rig = Rig::running(Config::default());
    rig.commanded = [0.01, -0.02, 0.0, 0.03];
    let running = rig.cycle();
    for _ in 0..4 {
        let out = rig.missed_cycle();
        assert_eq!(out.state, State::Running);
        assert_eq!(out.cable_speed, running.cable_speed);
        assert_eq!(out.controlwords, running.controlwords);
    }
    assert_eq!(rig.sup.stats().missed, 4);
}

#[test]
fn force_checks_are_not_armed_before_running() {
    // While starting, the cables are being pretensioned: slack, over-force and
    // over-speed are no faults, and neither is a non-finite controller command (it is
    // not used). A drive that takes 20 cycles to leave Switch on disabled keeps the
    // supervisor in Starting longer than any count.
    let config = Config {
        max_cable_speed: 0.5,
        ..Config::default()
    };
    let mut rig = Rig::new(config);
    rig.forces = [0.0, 5.0, 200.0, 60.0];
    rig.measured = [0.0, 0.0, 0.0, 2.0];
    rig.statusword_override[0] = Some(sw(DriveState::SwitchOnDisabled));
    for k in 0..20 {
        let out = rig.cycle();
        assert_eq!(out.state, State::Starting, "cycle {k}");
        assert_eq!(out.cable_speed, [0.0; M]);
    }
    assert_eq!(rig.sup.drain_faults().count(), 0);
    // Pretensioned (cable 2 still above the over-force threshold): Running, then the
    // checks are armed and count from the first Running report.
    rig.statusword_override[0] = None;
    rig.forces = [60.0, 60.0, 200.0, 60.0];
    rig.measured = [0.0; M];
    let mut running_at = None;
    for k in 0..10 {
        let t = rig.report_time();
        let out = rig.cycle();
        if out.state == State::Running {
            running_at = Some(t);
            break;
        }
        assert_eq!(out.state, State::Starting, "cycle {k}");
    }
    let running_at = running_at.expect("running");
    assert_eq!(rig.sup.drain_faults().count(), 0);
    // over_force_cycles (2) Running reports later.
    let t = rig.report_time();
    assert_eq!(rig.cycle().state, State::Running);
    assert_eq!(t, running_at + PERIOD);
    let t = rig.report_time();
    let out = rig.cycle();
    assert_eq!(
        out.state,
        State::SafeHold {
            cause: Cause::OverForce {
                cable: 2,
                force: 200.0
            },
            since_ns: t
        }
    );
}

#[test]
fn a_non_finite_command_never_reaches_the_drives_also_on_the_first_running_cycle() {
    let mut rig = Rig::new(Config::default());
    rig.commanded = [0.0, f64::NAN, 0.0, 0.0];
    let mut outs = Vec::new();
    for _ in 0..10 {
        let out = rig.cycle();
        outs.push(out);
        if out.state != State::Starting {
            break;
        }
    }
    for out in &outs {
        assert!(
            out.cable_speed.iter().all(|v| v.is_finite()),
            "{:?} sent {:?}",
            out.state,
            out.cable_speed
        );
    }
    let last = outs.last().unwrap();
    assert!(
        matches!(
            last.state,
            State::SafeHold {
                cause: Cause::CommandNotFinite { cable: 1 },
                ..
            }
        ),
        "{:?}",
        last.state
    );
    let faults: Vec<_> = rig.sup.drain_faults().collect();
    assert_eq!(faults.len(), 1, "{faults:?}");
}

#[test]
fn rising_edge_logging_and_the_first_fault_is_the_stop_cause() {
    let mut rig = Rig::running(Config::default());
    // A working counter that stays wrong logs once.
    rig.wkc[0].actual = 11;
    let first_t = rig.report_time();
    for _ in 0..50 {
        rig.cycle();
    }
    // Then over-force on cable 3 (while holding: armed), a drive fault on 0.
    rig.forces[3] = 170.0;
    for _ in 0..50 {
        rig.cycle();
    }
    rig.drives[0].state = DriveState::Fault;
    for _ in 0..50 {
        rig.cycle();
    }
    let faults: Vec<FaultRecord> = rig.sup.log().iter().copied().collect();
    let checks: Vec<Check> = faults.iter().map(|f| f.cause.check()).collect();
    assert_eq!(
        checks,
        [Check::WorkingCounter, Check::OverForce, Check::DriveFault]
    );
    let stop = FaultRecord {
        time_ns: first_t,
        cause: Cause::WorkingCounter {
            exchange: 0,
            expected: 12,
            actual: 11,
        },
    };
    assert_eq!(faults[0], stop);
    assert_eq!(rig.sup.stop_cause(), Some(stop));
    assert_eq!(
        rig.sup.state(),
        State::SafeHold {
            cause: stop.cause,
            since_ns: first_t
        }
    );
    // Draining the log keeps the stop cause.
    assert_eq!(rig.sup.drain_faults().count(), 3);
    assert!(rig.sup.log().is_empty());
    assert_eq!(rig.sup.stop_cause(), Some(stop));

    // The condition clears and comes back: logged again (a new rising edge).
    rig.wkc[0].actual = 12;
    rig.cycle();
    rig.wkc[0].actual = 11;
    for _ in 0..10 {
        rig.cycle();
    }
    rig.forces[3] = 100.0;
    rig.cycle();
    rig.forces[3] = 170.0;
    for _ in 0..10 {
        rig.cycle();
    }
    let again: Vec<Check> = rig.sup.drain_faults().map(|f| f.cause.check()).collect();
    assert_eq!(again, [Check::WorkingCounter, Check::OverForce]);
    assert_eq!(rig.sup.stop_cause(), Some(stop));

    // Per index: a second exchange going wrong while the first still is, logs.
    rig.wkc[1].actual = 1;
    rig.cycle();
    let third: Vec<Cause> = rig.sup.drain_faults().map(|f| f.cause).collect();
    assert_eq!(
        third,
        [Cause::WorkingCounter {
            exchange: 1,
            expected: 6,
            actual: 1
        }]
    );
}

/// One hold cycle checked against the law: speeds ramp from the drive's measured speed
/// (the last output when the bus is lost) towards `hold_target` of the reported force (0
/// where the force is not trusted), changing by at most `decel_limit · T`, never above
/// `speed_limit`.
fn hold_cycle(rig: &mut Rig) -> Outputs<M> {
    let hold = rig.config.hold;
    let dv = hold.decel_limit * rig.config.period_s();
    let reported = rig.forces;
    let enabled = rig
        .statuswords()
        .map(|s| DriveState::decode(s) == Some(DriveState::OperationEnabled));
    let prev = rig.out.cable_speed;
    // The hold ramps from the drive's measured speed when the bus brings it, else from
    // the last command.
    let lost = rig.wkc.iter().all(|w| w.is_lost());
    let from: [f64; M] = std::array::from_fn(|i| {
        if !lost && rig.measured[i].is_finite() {
            rig.measured[i]
        } else {
            prev[i]
        }
    });
    let out = rig.cycle();
    assert!(
        matches!(out.state, State::SafeHold { .. }),
        "{:?}",
        out.state
    );
    assert!(!out.controller_in_use);
    for i in 0..M {
        let target = if out.force_trusted[i] && enabled[i] {
            hold_target(reported[i], &hold)
        } else {
            0.0
        };
        assert_eq!(out.cable_speed[i], ramp(from[i], target, dv), "cable {i}");
        assert!(
            (out.cable_speed[i] - from[i]).abs() <= dv + 1e-12,
            "cable {i}"
        );
        assert!(out.cable_speed[i].abs() <= hold.speed_limit + 1e-12);
        assert_eq!(
            out.controlwords[i],
            if enabled[i] {
                CW_ENABLE_OPERATION
            } else {
                CW_DISABLE_VOLTAGE
            }
        );
    }
    out
}

#[test]
fn hold_law_and_ramp() {
    let h = Config::default().hold;
    // (force, target): reel in below u_hold, nothing in the band, pay out above
    // u_release, clamped to the speed limit, 0 for a non-finite force.
    let table = [
        (15.0, 0.0),
        (60.0, 0.0),
        (120.0, 0.0),
        (10.0, -0.005),
        (0.0, -0.015),
        (140.0, 0.02),
        (1000.0, 0.05),
        (-1000.0, -0.05),
        (f64::NAN, 0.0),
        (f64::INFINITY, 0.0),
    ];
    for (u, v) in table {
        assert!(
            (hold_target(u, &h) - v).abs() < 1e-12,
            "{u}: {}",
            hold_target(u, &h)
        );
    }
    assert_eq!(ramp(0.0, 1.0, 0.002), 0.002);
    assert!((ramp(0.01, -1.0, 0.002) - 0.008).abs() < 1e-15);
    assert_eq!(ramp(0.001, 0.0, 0.002), 0.0);
    assert_eq!(ramp(f64::NAN, 0.0, 0.002), 0.0);
}

#[test]
fn the_catch_pays_out_from_two_margins_below_u_max_and_reels_in_as_the_hold() {
    // The paper robot's drives (with_drive): the catch releases at 120 − 2 · 10 = 100 N
    // (the cables anchored below at 0.45 u_max), 0.03 (m/s)/N up to 1.5 m/s; below its
    // release the hold's own law.
    let h = Config::new(15.0, 120.0, PERIOD)
        .with_drive(20_000.0, 0.35, 13.09, 0.002)
        .hold;
    assert_eq!(h.catch.u_release, 100.0);
    let table = [
        (60.0, 0.0),
        (100.0, 0.0),
        (110.0, 0.3),
        (130.0, 0.9),
        (1000.0, 1.5),
        (10.0, hold_target(10.0, &h)),
        (0.0, -0.045),
        (f64::NAN, 0.0),
        (f64::INFINITY, 0.0),
    ];
    for (u, v) in table {
        assert!(
            (catch_target(u, 0, &h) - v).abs() < 1e-12,
            "{u}: {}",
            catch_target(u, 0, &h)
        );
    }
    // A cable anchored below (the runner marks them) releases from 0.45 u_max = 54 N.
    let mut below = h;
    below.catch.below = 0b1100;
    assert_eq!(below.catch.u_release_below, 54.0);
    assert!((catch_target(60.0, 2, &below) - 0.18).abs() < 1e-12);
    assert!((catch_target(60.0, 3, &below) - 0.18).abs() < 1e-12);
    assert_eq!(catch_target(60.0, 1, &below), 0.0);
    assert!((catch_target(110.0, 0, &below) - 0.3).abs() < 1e-12);
    // The hold's own law still releases at u_max, at its own gain.
    assert_eq!(hold_target(110.0, &h), 0.0);
    assert!((hold_target(130.0, &h) - 0.03).abs() < 1e-12);
    // Narrow limits: never below the band's middle.
    let narrow = Config::new(100.0, 110.0, PERIOD)
        .with_drive(20_000.0, 0.35, 13.09, 0.002)
        .hold;
    assert_eq!(narrow.catch.u_release, 105.0);
    // Without drives the catch is the hold's own law.
    let plain = Config::default().hold;
    for u in [0.0, 10.0, 60.0, 125.0, 1000.0] {
        assert_eq!(catch_target(u, 0, &plain), hold_target(u, &plain), "{u}");
    }
}

#[test]
fn the_hold_keeps_a_minimum_tension_in_the_cable_model_then_disables() {
    let config = Config::default();
    let hold = config.hold;
    let mut rig = Rig::running(config);
    rig.cable_model = true;
    // The controller is moving the cables when the fault comes (paying out lowers the
    // tension); cable 3 is above u_release.
    rig.forces = [20.0, 60.0, 100.0, 140.0];
    rig.commanded = [0.01, 0.03, -0.01, 0.02];
    for _ in 0..3 {
        assert_eq!(rig.cycle().state, State::Running);
    }
    rig.wkc[1].actual = 0;
    let since = rig.report_time();
    let first = hold_cycle(&mut rig);
    assert_eq!(
        first.state,
        State::SafeHold {
            cause: Cause::WorkingCounter {
                exchange: 1,
                expected: 6,
                actual: 0
            },
            since_ns: since
        }
    );
    let mut min_force = f64::INFINITY;
    let mut disturbed_at = None;
    loop {
        let t = rig.report_time();
        if t - since >= hold.hold_time_ns {
            break;
        }
        if t - since == 1_000 * MS {
            // Something loosens cable 0 below u_hold (above slack): the hold reels in.
            rig.forces[0] = 10.0;
            disturbed_at = Some(t);
        }
        let out = hold_cycle(&mut rig);
        if disturbed_at.is_none() {
            for &u in &rig.forces {
                min_force = min_force.min(u);
                assert!(u >= hold.u_hold, "tension {u} below the hold's minimum");
            }
        } else if disturbed_at == Some(t) {
            assert!(out.cable_speed[0] < 0.0, "reels in: {}", out.cable_speed[0]);
        }
        if t - since == 900 * MS || t - since == hold.hold_time_ns - PERIOD {
            // Settled: every cable between u_hold and u_release, speeds ~0.
            for (i, &u) in rig.forces.iter().enumerate() {
                assert!(
                    (hold.u_hold - 0.01..=hold.u_release + 0.01).contains(&u),
                    "cable {i}: {u}"
                );
                assert!(out.cable_speed[i].abs() < 1e-4, "cable {i}");
            }
        }
    }
    eprintln!("lowest tension in the hold {min_force:.2} N");
    assert!((hold.u_release - 0.01..=hold.u_release + 0.01).contains(&rig.forces[3]));
    assert!(rig.forces[0] >= hold.u_hold - 0.01);
    // Nothing but the stop cause was logged (no slack, no over-force).
    let faults: Vec<_> = rig.sup.drain_faults().collect();
    assert_eq!(faults.len(), 1, "{faults:?}");

    // hold_time after the fault: Disabling, quick stop first; Disabled in the first
    // report where every drive shows the power stage off.
    let t = rig.report_time();
    let prev = rig.out.cable_speed;
    let out = rig.cycle();
    assert_eq!(out.state, State::Disabling { since_ns: t });
    assert_eq!(out.controlwords, [CW_QUICK_STOP; M]);
    let dv = hold.decel_limit * config.period_s();
    assert_eq!(out.cable_speed, prev.map(|v| ramp(v, 0.0, dv)));
    let mut cycles = 0;
    loop {
        cycles += 1;
        assert!(cycles < 20, "not disabled");
        let all_off = rig
            .statuswords()
            .iter()
            .all(|&s| DriveState::decode(s).is_some_and(DriveState::is_power_disabled));
        let out = rig.cycle();
        if all_off {
            assert_eq!(out.state, State::Disabled);
            break;
        }
        assert!(matches!(out.state, State::Disabling { .. }));
    }
    assert_eq!(cycles, 4, "quick stop takes the rig's drives 3 cycles");
    for _ in 0..10 {
        let out = rig.cycle();
        assert_eq!(out.state, State::Disabled);
        assert_eq!(out.controlwords, [CW_DISABLE_VOLTAGE; M]);
        assert_eq!(out.cable_speed, [0.0; M]);
    }
    assert!(
        rig.drives
            .iter()
            .all(|d| d.state == DriveState::SwitchOnDisabled)
    );
    assert_eq!(rig.sup.drain_faults().count(), 0);
}

#[test]
fn the_hold_reels_in_a_cable_below_the_minimum_and_holds_it_there() {
    let config = Config::default();
    let hold = config.hold;
    let mut rig = Rig::running(config);
    rig.cable_model = true;
    rig.forces = [12.0, 60.0, 60.0, 60.0];
    rig.al[0] = AlState::PreOp;
    let out = hold_cycle(&mut rig);
    assert!(matches!(out.state, State::SafeHold { .. }));
    let mut last = 0.0;
    for k in 0..400 {
        hold_cycle(&mut rig);
        let u = rig.forces[0];
        assert!(u >= last - 1e-9, "cycle {k}: {u} < {last}");
        assert!(u <= hold.u_hold + 1e-6, "no overshoot: {u}");
        last = u;
    }
    assert!(hold.u_hold - last < 0.01, "{last}");
    // The gain condition of HoldConfig holds for the rig's cable.
    assert!(hold.gain * K_CABLE * hold.speed_limit < hold.decel_limit);
}

#[test]
fn disable_timeout_when_a_drive_never_confirms() {
    let mut config = Config::default();
    config.hold.hold_time_ns = 50 * MS;
    let mut rig = Rig::running(config);
    rig.al[3] = AlState::SafeOp;
    let out = rig.cycle();
    let State::SafeHold { since_ns, .. } = out.state else {
        panic!("{:?}", out.state)
    };
    // Drive 2 keeps reporting Operation enabled, whatever it is told.
    rig.statusword_override[2] = Some(sw(DriveState::OperationEnabled) | 0x0600);
    let mut disabling_since = None;
    for _ in 0..700 {
        let t = rig.report_time();
        let out = rig.cycle();
        match out.state {
            State::SafeHold { .. } => assert!(t - since_ns < 50 * MS),
            State::Disabling { since_ns: s } => {
                assert_eq!(s, since_ns + 50 * MS);
                disabling_since = Some(s);
                assert_eq!(out.controlwords[2], CW_QUICK_STOP);
            }
            State::Disabled => {
                let s = disabling_since.expect("through Disabling");
                assert_eq!(t, s + config.disable_timeout_ns);
                break;
            }
            other => panic!("{other:?}"),
        }
    }
    assert_eq!(rig.sup.state(), State::Disabled);
    let faults: Vec<_> = rig.sup.drain_faults().collect();
    assert_eq!(faults.len(), 2, "{faults:?}");
    assert_eq!(faults[0].cause.check(), Check::AlState);
    assert_eq!(
        faults[1].cause,
        Cause::DisableTimeout {
            drive: 2,
            statusword: 0x0627
        }
    );
    // The stop cause is the first fault.
    assert_eq!(rig.sup.stop_cause().unwrap().cause.check(), Check::AlState);
}

#[test]
fn restart_goes_back_to_starting_and_runs_again() {
    let mut config = Config::default();
    config.hold.hold_time_ns = 10 * MS;
    let mut rig = Rig::running(config);
    rig.drives[1].state = DriveState::Fault;
    rig.cycle();
    assert!(matches!(rig.sup.state(), State::SafeHold { .. }));
    assert!(!rig.sup.restart(rig.report_time()), "not from SafeHold");
    for _ in 0..30 {
        rig.cycle();
    }
    assert_eq!(rig.sup.state(), State::Disabled);
    assert!(rig.sup.stop_cause().is_some());
    let logged = rig.sup.log().len();
    // Fix the fault and restart.
    rig.drives[1].state = DriveState::SwitchOnDisabled;
    assert!(rig.sup.restart(rig.report_time()));
    assert_eq!(rig.sup.state(), State::Starting);
    assert_eq!(rig.sup.stop_cause(), None);
    assert_eq!(rig.sup.log().len(), logged, "the log is kept");
    let n = rig.start();
    assert!(n <= 5, "{n}");
    assert!(
        rig.drives
            .iter()
            .all(|d| d.state == DriveState::OperationEnabled)
    );
    rig.commanded = [0.01; M];
    let out = rig.cycle();
    assert_eq!(out.state, State::Running);
    assert_eq!(out.cable_speed, [0.01; M]);
    assert!(!rig.sup.restart(rig.report_time()), "not from Running");
    // Checks start fresh: the next fault is the new stop cause.
    rig.forces[0] = 160.0;
    rig.cycle();
    rig.cycle();
    assert!(matches!(
        rig.sup.stop_cause().map(|f| f.cause),
        Some(Cause::OverForce { cable: 0, .. })
    ));
}

#[test]
fn restart_with_the_fault_still_there_logs_it_again_as_the_new_stop_cause() {
    let mut config = Config::default();
    config.hold.hold_time_ns = 10 * MS;
    let mut rig = Rig::running(config);
    rig.wkc[1].actual = 3;
    for _ in 0..30 {
        rig.cycle();
    }
    assert_eq!(rig.sup.state(), State::Disabled);
    assert_eq!(rig.sup.drain_faults().count(), 1);
    // Restarted with the working counter still wrong: a fault of the new run at once.
    let t = rig.report_time();
    assert!(rig.sup.restart(t));
    let out = rig.cycle();
    let cause = Cause::WorkingCounter {
        exchange: 1,
        expected: 6,
        actual: 3,
    };
    assert_eq!(out.state, State::SafeHold { cause, since_ns: t });
    assert_eq!(
        rig.sup.stop_cause(),
        Some(FaultRecord { time_ns: t, cause })
    );
    assert_eq!(rig.sup.drain_faults().count(), 1);
}

#[test]
fn bus_lost_starts_the_hold_then_disables_after_bus_lost_cycles() {
    let config = Config::default();
    assert_eq!(config.bus_lost_cycles, 10);
    let mut rig = Rig::running(config);
    rig.cable_model = true;
    rig.commanded = [0.01, -0.01, 0.02, 0.0];
    rig.cycle();
    rig.set_bus_lost(true);
    let since = rig.report_time();
    let dv = config.hold.decel_limit * config.period_s();
    for k in 1..=10u32 {
        let t = rig.report_time();
        let prev = rig.out.cable_speed;
        let out = rig.cycle();
        assert_eq!(rig.sup.lost_reports_in_row(), k);
        assert!(rig.sup.is_bus_lost());
        assert_eq!(out.force_trusted, [false; M]);
        if k < 10 {
            // The hold: no force trusted, every speed ramps to 0; drives stay enabled.
            assert_eq!(
                out.state,
                State::SafeHold {
                    cause: Cause::BusLost { exchanges: 2 },
                    since_ns: since
                },
                "lost report {k}"
            );
            assert_eq!(out.controlwords, [CW_ENABLE_OPERATION; M]);
            assert_eq!(out.cable_speed, prev.map(|v| ramp(v, 0.0, dv)));
        } else {
            assert_eq!(
                out.state,
                State::Disabling { since_ns: t },
                "lost report {k}"
            );
            assert_eq!(out.controlwords, [CW_QUICK_STOP; M]);
        }
    }
    // Still lost: nothing confirms the power stage off, the disable timeout ends it.
    let disabling = since + 9 * PERIOD;
    loop {
        let t = rig.report_time();
        let out = rig.cycle();
        if out.state == State::Disabled {
            assert_eq!(t, disabling + config.disable_timeout_ns);
            break;
        }
        assert_eq!(out.controlwords, [CW_QUICK_STOP; M]);
        assert!(t < disabling + config.disable_timeout_ns);
    }
    let checks: Vec<Check> = rig.sup.drain_faults().map(|f| f.cause.check()).collect();
    assert_eq!(checks, [Check::BusLost, Check::DisableTimeout]);
    assert_eq!(
        rig.sup.stop_cause().map(|f| f.cause),
        Some(Cause::BusLost { exchanges: 2 })
    );
}

#[test]
fn bus_lost_cycles_counts_from_any_hold_and_one_means_at_once() {
    // A hold for another reason, then the bus goes: Disabling after bus_lost_cycles (3)
    // lost reports; the stop cause stays the first fault.
    let mut config = Config {
        bus_lost_cycles: 3,
        ..Config::default()
    };
    let mut rig = Rig::running(config);
    rig.lc_bits[1] = load_cell_bits::ERROR;
    rig.cycle();
    assert!(matches!(
        rig.sup.state(),
        State::SafeHold {
            cause: Cause::LoadCellError { cable: 1, .. },
            ..
        }
    ));
    rig.set_bus_lost(true);
    assert!(matches!(rig.cycle().state, State::SafeHold { .. }));
    assert!(matches!(rig.cycle().state, State::SafeHold { .. }));
    let t = rig.report_time();
    assert_eq!(rig.cycle().state, State::Disabling { since_ns: t });
    let checks: Vec<Check> = rig.sup.drain_faults().map(|f| f.cause.check()).collect();
    assert_eq!(checks, [Check::LoadCellError, Check::BusLost]);
    assert_eq!(
        rig.sup.stop_cause().unwrap().cause.check(),
        Check::LoadCellError
    );

    // bus_lost_cycles = 1: the first lost report ends in Disabling (the hold is decided
    // and given up in the same report); a missed cycle does not count as a lost report.
    config.bus_lost_cycles = 1;
    let mut rig = Rig::running(config);
    rig.missed_cycle();
    assert_eq!(rig.sup.state(), State::Running);
    rig.set_bus_lost(true);
    let t = rig.report_time();
    assert_eq!(rig.cycle().state, State::Disabling { since_ns: t });
    assert_eq!(rig.sup.stop_cause().unwrap().cause.check(), Check::BusLost);

    // Validation: at least 1.
    config.bus_lost_cycles = 0;
    assert_eq!(
        config.validate(),
        Err(ConfigError::Zero {
            field: "bus_lost_cycles"
        })
    );
    assert!(Supervisor::<M>::new(config, 0).is_err());
}

#[test]
fn a_bus_that_comes_back_keeps_the_hold_running() {
    let config = Config::default();
    let mut rig = Rig::running(config);
    rig.cable_model = true;
    rig.forces = [30.0, 60.0, 140.0, 60.0];
    rig.commanded = [0.02, 0.0, 0.0, -0.02];
    rig.cycle();
    // Lost for bus_lost_cycles − 1 reports: the hold ramps to 0, nothing reaches the
    // drives.
    rig.set_bus_lost(true);
    let since = rig.report_time();
    let applied = rig.applied;
    for _ in 0..9 {
        let out = rig.cycle();
        assert!(matches!(
            out.state,
            State::SafeHold {
                cause: Cause::BusLost { .. },
                ..
            }
        ));
        assert_eq!(rig.applied, applied, "lost frames do not reach the drives");
    }
    assert_eq!(rig.sup.lost_reports_in_row(), 9);
    // Back: fresh forces are trusted, the hold law runs on them and reaches the drives.
    rig.set_bus_lost(false);
    for k in 0..200 {
        let out = hold_cycle(&mut rig);
        assert_eq!(
            out.state,
            State::SafeHold {
                cause: Cause::BusLost { exchanges: 2 },
                since_ns: since
            },
            "cycle {k} after the bus came back"
        );
        assert_eq!(out.force_trusted, [true; M]);
        assert_eq!(rig.applied, out.cable_speed);
        assert_eq!(rig.sup.lost_reports_in_row(), 0);
    }
    // Cable 2 was paid out to u_release by the hold.
    assert!(
        (rig.forces[2] - config.hold.u_release).abs() < 0.5,
        "{}",
        rig.forces[2]
    );
    // Lost again for 9: the count starts over, still the hold; logged again (new edge).
    rig.set_bus_lost(true);
    for _ in 0..9 {
        assert!(matches!(rig.cycle().state, State::SafeHold { .. }));
    }
    rig.set_bus_lost(false);
    assert!(matches!(hold_cycle(&mut rig).state, State::SafeHold { .. }));
    let checks: Vec<Check> = rig.sup.drain_faults().map(|f| f.cause.check()).collect();
    assert_eq!(checks, [Check::BusLost, Check::BusLost]);
}

#[test]
fn cycle_stats_count_what_the_rig_feeds() {
    let mut rig = Rig::new(Config::default());
    // (duration ns, overran flag, report time offset ns, missed before this report)
    let feed: [(u64, bool, i64, bool); 9] = [
        (100_000, false, 0, false),      // t 0: first report, no interval
        (300_000, false, 0, false),      // 1 ms: jitter 0 → bin 0
        (950_000, false, 3_000, false),  // 2.003 ms: 3 µs → bin 1
        (1_200_000, false, 0, false),    // 3 ms: 3 µs → bin 1; overrun (duration)
        (200_000, true, -40_000, false), // 3.96 ms: 40 µs → bin 3; overrun (flag)
        (400_000, false, 0, false),      // 5 ms: 40 µs → bin 3
        (250_000, false, 0, true),       // 7 ms after a missed 6 ms: 1 ms → bin 7
        (250_000, false, 500_000, true), // 9.5 ms after a missed 8 ms: 1.5 ms → bin 8
        (250_000, false, 0, false),      // 10 ms: 0.5 ms → bin 6
    ];
    for (duration, overran, offset, missed) in feed {
        if missed {
            rig.time_offset_ns = 0;
            rig.missed_cycle();
        }
        rig.duration_ns = duration;
        rig.overran = overran;
        rig.time_offset_ns = offset;
        rig.cycle();
    }
    let s = *rig.sup.stats();
    assert_eq!(s.cycles, 9);
    assert_eq!(s.missed, 2);
    assert_eq!(s.min_duration_ns, 100_000);
    assert_eq!(s.max_duration_ns, 1_200_000);
    assert_eq!(s.total_duration_ns, 3_900_000);
    assert!((s.mean_duration_ns() - 3_900_000.0 / 9.0).abs() < 1e-6);
    assert_eq!(s.overruns, 2);
    let mut expected = [0u64; JITTER_BINS];
    for bin in [0, 1, 1, 3, 3, 7, 8, 6] {
        expected[bin] += 1;
    }
    assert_eq!(s.jitter_histogram, expected);
    assert_eq!(s.max_jitter_ns, 1_500_000);
    // Two overruns in a row are tolerated: nothing logged, the rig got to Running.
    assert_eq!(rig.sup.drain_faults().count(), 0);
    assert_eq!(rig.sup.state(), State::Running);
}

#[test]
fn a_hold_begun_while_starting_watches_only_the_drives_that_got_enabled() {
    let config = Config {
        sequencer: SequencerConfig {
            transition_timeout_cycles: 5,
            ..SequencerConfig::default()
        },
        ..Config::default()
    };
    let mut rig = Rig::new(config);
    rig.statusword_override[1] = Some(sw(DriveState::SwitchOnDisabled));
    let t0 = rig.time_ns;
    rig.time_ns = PERIOD;
    let r = react(&mut rig, t0, false, |_, _| {});
    assert_eq!(r.faults[0].cause.check(), Check::EnableTimeout);
    // Drives 0, 2, 3 got to Operation enabled and are held; drive 1 is off.
    for _ in 0..5 {
        let out = rig.cycle();
        assert_eq!(out.controlwords[0], CW_ENABLE_OPERATION);
        assert_eq!(out.controlwords[1], CW_DISABLE_VOLTAGE);
    }
    assert_eq!(rig.sup.drain_faults().count(), 0);
    // One of the enabled drives faults: logged.
    rig.drives[3].state = DriveState::Fault;
    rig.cycle();
    let causes: Vec<Cause> = rig.sup.drain_faults().map(|f| f.cause).collect();
    assert!(
        matches!(causes[..], [Cause::DriveFault { drive: 3, .. }]),
        "{causes:?}"
    );
}
