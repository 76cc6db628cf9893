//! The catch (issue 14, item 4: a cable break on a 4-cable robot ends in a controlled
//! lowering): a top cable of the paper robot snaps at any of six times on the scenario-1
//! circle, in both configurations, both modes, run supervised (`taut run --dry-run`'s
//! loop). The break is seen within the hold latency, the hold that follows is a catch
//! (`taut_runtime::supervisor::CatchConfig`) and keeps every true tension within u_max +
//! 10 N; in configuration 1 the body stays between the frame's posts and above its
//! bottom anchors; configuration 2's body is lowered onto the frame's bottom (the
//! description's floor, at the bottom anchors: `[plant] floor = true`), landing at no
//! more than the measured speed. docs/hardware-checklist.md § 9, "The top-cable break"; the whole sweep (every
//! paper scenario): `sim/examples/break_sweep.rs`.

mod common;

use taut_core::control::Mode;
use taut_runtime::runner::RunOptions;
use taut_runtime::supervisor::{Check, MAX_HOLD_LATENCY_NS, TENSION_MARGIN};
use taut_sim::Scenario;
use taut_sim::dry_run::dry_run;
use taut_sim::plant::faults::{Fault, FaultKind};
use taut_sim::reaction;

/// The worst of one configuration's breaks.
#[derive(Debug, Default)]
struct Worst {
    peak: f64,
    /// How far the body's outline went past the posts (the anchors' x; m, < 0 inside).
    past_posts: f64,
    /// How far it went below the bottom anchors (m, < 0 above).
    below_anchors: f64,
    /// How fast its outline's lowest point reached the bottom anchors' level (m/s).
    landing: f64,
}

fn breaks(scenario: &str, floor: bool) -> (Worst, Vec<String>) {
    let path = common::scenario_path(scenario);
    let mut worst = Worst {
        peak: 0.0,
        past_posts: f64::NEG_INFINITY,
        below_anchors: f64::NEG_INFINITY,
        landing: 0.0,
    };
    let mut failures = Vec::new();
    let jobs: Vec<(Mode, usize, f64)> = [Mode::Robust, Mode::Paper]
        .into_iter()
        .flat_map(|m| {
            [0usize, 1]
                .into_iter()
                .flat_map(move |c| [3.0, 5.0, 7.0, 9.0, 11.0, 13.0].map(|t| (m, c, t)))
        })
        .collect();
    let results: Vec<_> = std::thread::scope(|s| {
        let (a, b) = jobs.split_at(jobs.len() / 2);
        let run = |&(mode, cable, t): &(Mode, usize, f64)| {
            let mut sc = Scenario::load(&path).expect("scenario loads");
            sc.controller.mode = Some(mode);
            if floor {
                sc.plant.floor = true;
            }
            let fault = Fault {
                kind: FaultKind::CableBreak,
                start: t,
                cable: Some(cable),
                value: 0.0,
                duration: None,
                ramp: None,
            };
            sc.faults = vec![fault];
            sc.duration = sc.duration.max(t + 3.0);
            let r = dry_run(&sc, &RunOptions::default()).expect("dry run");
            let re = reaction::of(&r, &fault).expect("a reaction");
            ((mode, cable, t), sc, r, re)
        };
        let h = s.spawn(move || a.iter().map(run).collect::<Vec<_>>());
        let mut second: Vec<_> = b.iter().map(run).collect();
        let mut first = h.join().expect("thread");
        first.append(&mut second);
        first
    });
    for ((mode, cable, t), sc, r, re) in results {
        let what = format!("{scenario} {mode:?}, cable {} at t = {t} s", cable + 1);
        match re.detected {
            Some((Check::ForceStep | Check::Slack, _)) => {}
            other => failures.push(format!("{what}: detected by {other:?}")),
        }
        let latency_ms = re.latency.unwrap_or(f64::INFINITY) * 1e3;
        if latency_ms > MAX_HOLD_LATENCY_NS as f64 * 1e-6 {
            failures.push(format!("{what}: latency {latency_ms} ms"));
        }
        if re.peak_tension.0 > sc.limits.u_max + TENSION_MARGIN {
            failures.push(format!(
                "{what}: true tension {:.1} N on cable {}",
                re.peak_tension.0,
                re.peak_tension.1 + 1
            ));
        }
        worst.peak = worst.peak.max(re.peak_tension.0);
        let extent = reaction::box_extent(&sc.robot, &r.sim.log);
        worst.past_posts = worst.past_posts.max(extent.past_sides);
        worst.below_anchors = worst.below_anchors.max(extent.below_bottom);
        worst.landing = worst.landing.max(extent.landing_speed);
    }
    (worst, failures)
}

#[test]
fn a_top_cable_break_on_the_paper_robot_is_caught_within_the_margin() {
    let (one, mut failures) = breaks("config1-circle-s1", false);
    let (two, more) = breaks("config2-circle-s1", true);
    failures.extend(more);
    eprintln!("configuration 1: {one:?}\nconfiguration 2: {two:?}");
    // Configuration 1: between the posts (measured 67 mm inside) and above the bottom
    // anchors (52 mm).
    if one.past_posts > 0.0 {
        failures.push(format!(
            "configuration 1: the body went {:.0} mm past a post",
            one.past_posts * 1e3
        ));
    }
    if one.below_anchors > 0.0 {
        failures.push(format!(
            "configuration 1: the body went {:.0} mm below the bottom anchors",
            one.below_anchors * 1e3
        ));
    }
    // Configuration 2: between the posts (424 mm inside); lowered onto the floor at the
    // bottom anchors' level, landing at up to 0.74 m/s (measured), sinking into the
    // penalty floor a millimetre or two.
    if two.past_posts > 0.0 {
        failures.push(format!(
            "configuration 2: the body went {:.0} mm past a post",
            two.past_posts * 1e3
        ));
    }
    if !(two.below_anchors > -0.01 && two.below_anchors < 0.005) {
        failures.push(format!(
            "configuration 2: the body's lowest point ended {:.1} mm below the floor (documented: lands on it)",
            two.below_anchors * 1e3
        ));
    }
    if two.landing > 0.8 {
        failures.push(format!(
            "configuration 2: landed at {:.2} m/s (documented: 0.74)",
            two.landing
        ));
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_catch_lets_the_cables_anchored_below_go_first_and_a_suspended_robot_has_none() {
    use taut_runtime::runner::anchored_below;
    // The paper robot: cables 3 and 4 run to the bottom anchors.
    assert_eq!(anchored_below(&common::robot("paper-config1")), 0b1100);
    assert_eq!(anchored_below(&common::robot("paper-config2")), 0b1100);
    // A suspended robot: every anchor above the body.
    assert_eq!(anchored_below(&common::robot("suspended-8")), 0);
    // The runner's configuration carries it.
    let robot = common::robot("paper-config1");
    let limits = taut_model::robot::Limits {
        u_min: 15.0,
        u_max: 120.0,
    };
    let config = taut_runtime::runner::default_config(&robot, limits, 1_000_000);
    assert_eq!(config.hold.catch.below, 0b1100);
    assert_eq!(config.hold.catch.release(2), 54.0);
    assert_eq!(config.hold.catch.release(0), 100.0);
}
