//! The robust mode (law C: designed compliance on the observer's disturbance estimate,
//! observer on the load cells, the drive layer's slack floor) in closed loop: the paper's 16
//! scenarios and the compliance as a designed quantity (static deviation F/K under a
//! constant push, return when the push ends). Numbers are in scenarios/README.md.

mod common;

use common::scenario_path;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::OnceLock;
use taut_core::control::Mode;
use taut_sim::{Scenario, SimResult, run};

const CASES: [&str; 4] = [
    "config1-circle",
    "config1-rectangle",
    "config2-circle",
    "config2-rectangle",
];

/// All 16 scenarios in the robust mode (and in the paper mode, for comparison), once.
fn runs() -> &'static BTreeMap<(String, bool), SimResult> {
    static RUNS: OnceLock<BTreeMap<(String, bool), SimResult>> = OnceLock::new();
    RUNS.get_or_init(|| {
        let jobs: Vec<(String, bool)> = CASES
            .iter()
            .flat_map(|c| (1..=4).map(move |s| format!("{c}-s{s}")))
            .flat_map(|n| [(n.clone(), true), (n, false)])
            .collect();
        std::thread::scope(|scope| {
            let handles: Vec<_> = jobs
                .iter()
                .map(|(name, robust)| {
                    scope.spawn(move || {
                        let mut sc = Scenario::load(&scenario_path(name)).unwrap();
                        sc.controller.mode = Some(if *robust { Mode::Robust } else { Mode::Paper });
                        ((name.clone(), *robust), run(&sc).unwrap())
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        })
    })
}

fn max_error(r: &SimResult, coordinate: &str) -> f64 {
    r.metrics.error(coordinate).unwrap().max_abs
}

/// Largest |true − desired| of the lengths (mm) over the cycles at or after `from` (s).
fn position_error_after(r: &SimResult, from: f64) -> f64 {
    let log = &r.log;
    (0..log.len())
        .filter(|&k| log.time[k] >= from)
        .map(|k| {
            let (p, d) = (log.pose_at(k), log.desired_at(k));
            (0..p.len())
                .filter(|&c| !log.angular[c])
                .map(|c| (p[c] - d[c]).abs() * 1e3)
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

#[test]
fn robust_mode_runs_law_c() {
    for ((name, robust), r) in runs() {
        let expected = if *robust { "compliant" } else { "integral" };
        assert_eq!(r.law, expected, "{name}");
    }
}

#[test]
fn robust_mode_keeps_every_paper_scenario_up_within_the_issue_bounds() {
    for case in CASES {
        for s in 1..=4 {
            let name = format!("{case}-s{s}");
            let r = &runs()[&(name.clone(), true)];
            let (x, z, b) = (max_error(r, "x"), max_error(r, "z"), max_error(r, "beta"));
            eprintln!(
                "{name} robust: X {x:.2} mm, Z {z:.2} mm, β {b:.2}°, tension {:.1}–{:.1} N",
                r.metrics.force_min, r.metrics.force_max
            );
            assert!(z <= 25.0, "{name}: Z max {z} mm");
            assert!(b <= 8.0, "{name}: β max {b}°");
            assert!(
                r.metrics.force_max <= r.limits.1 + 10.0,
                "{name}: peak tension {} N",
                r.metrics.force_max
            );
            assert_eq!(r.events.fault_cycles, 0, "{name}");
            if s == 1 {
                assert!(x <= 1.0 && z <= 1.0, "{name}: X {x}, Z {z} mm");
            }
        }
    }
}

#[test]
fn after_the_push_the_body_returns_within_2_mm_in_3_s_and_stays() {
    // The push is a 1.5 s pulse from 9 s; it is over at 10.5 s.
    for case in CASES {
        for s in [2, 3, 4] {
            let name = format!("{case}-s{s}");
            let robust = position_error_after(&runs()[&(name.clone(), true)], 13.5);
            let paper = position_error_after(&runs()[&(name.clone(), false)], 13.5);
            eprintln!("{name}: error after 13.5 s: robust {robust:.3} mm, paper {paper:.2} mm");
            // Scenario 2 (u_min = 0) too: the redistribution plans with the slack floor
            // (limits [max(u_min, floor), u_max]), so the lower cables stay taut.
            assert!(robust <= 2.0, "{name}: {robust} mm after the push");
            assert!(
                paper > 10.0,
                "{name}: the paper mode stays off ({paper} mm)"
            );
        }
    }
}

/// A constant 20 N push along x on the paper's robot at rest at home with stiffness K.
fn push_at_rest(k_n_per_mm: f64) -> SimResult {
    run(&push_scenario(k_n_per_mm)).unwrap()
}

/// The scenario of [`push_at_rest`].
fn push_scenario(k_n_per_mm: f64) -> Scenario {
    let text = format!(
        r#"
robot = "../robots/paper-config1.toml"
duration = 10.0
[trajectory]
shape = "hold"
[[disturbance]]
kind = "ramp"
start = 1.0
duration = 1.0
force = {{ x = 20.0 }}
end = 7.0
[controller]
mode = "robust"
stiffness = [{k_n_per_mm}, 2.0, 25.0]
"#
    );
    let path = scenario_path("config1-circle-s1");
    let dir = path.parent().unwrap();
    Scenario::from_str(&text, &dir.join("push.toml")).unwrap()
}

/// The same pushes supervised (`taut run --dry-run`): the designed yield is not a
/// tracking fault. Law C's tracking bound is at least 1.5 × the largest push the load-cell
/// check lets through (50 N) over the softest length stiffness
/// (`runner::controller_config`): at K = 0.5 N/mm the 20 N push moves the body 48 mm, past
/// the default 40 mm, which stopped it before.
#[test]
fn supervised_the_documented_compliance_range_takes_the_push_without_a_tracking_fault() {
    let results: Vec<_> = std::thread::scope(|s| {
        let handles: Vec<_> = [0.5, 1.0, 2.0, 5.0, 10.0]
            .iter()
            .map(|&k| {
                s.spawn(move || {
                    let sc = push_scenario(k);
                    let r = taut_sim::dry_run::dry_run(
                        &sc,
                        &taut_runtime::runner::RunOptions::default(),
                    )
                    .expect("dry run");
                    (k, r.stop_cause, r.plausibility.position_error)
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (k, stop, error) in results {
        eprintln!(
            "K = {k} N/mm supervised: largest tracking error {:.1} mm, stop {stop:?}",
            error * 1e3
        );
        assert!(stop.is_none(), "K = {k}: {stop:?}");
    }
}

/// The largest true cable tension of a run's log (N), the hold included.
fn peak_true_tension(r: &SimResult) -> f64 {
    r.log
        .tension
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max)
}

fn x_error(r: &SimResult, k: usize) -> f64 {
    r.log.pose_at(k)[0] - r.log.desired_at(k)[0]
}

#[test]
fn under_a_constant_push_the_static_deviation_is_f_over_k_and_the_body_returns() {
    let stiffness = [0.5, 1.0, 2.0, 5.0, 10.0]; // N/mm: the documented range
    let results: Vec<SimResult> = std::thread::scope(|s| {
        let handles: Vec<_> = stiffness
            .iter()
            .map(|&k| s.spawn(move || push_at_rest(k)))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let mut peaks = Vec::new();
    for (&k, r) in stiffness.iter().zip(&results) {
        let log = &r.log;
        let held: Vec<f64> = (0..log.len())
            .filter(|&i| (6.0..7.0).contains(&log.time[i]))
            .map(|i| x_error(r, i))
            .collect();
        let static_mm = held.iter().sum::<f64>() / held.len() as f64 * 1e3;
        let expected = 20.0 / k;
        let peak = (0..log.len())
            .map(|i| x_error(r, i).abs() * 1e3)
            .fold(0.0, f64::max);
        let after = position_error_after(r, 9.0);
        eprintln!(
            "K = {k} N/mm: static {static_mm:.2} mm (F/K = {expected:.2}), peak {peak:.2} mm, \
             {after:.3} mm after 9 s, peak tension {:.1} N",
            r.metrics.force_max
        );
        assert!(
            (static_mm - expected).abs() <= 0.1 * expected,
            "K = {k}: {static_mm} mm vs F/K = {expected} mm"
        );
        assert!(
            after <= 2.0,
            "K = {k}: {after} mm two seconds after the push"
        );
        peaks.push(peak);
    }
    assert!(
        peaks.windows(2).all(|w| w[0] > w[1]),
        "the deviation falls as K rises: {peaks:?}"
    );
    assert!(
        peaks[0] >= 4.0 * peaks[peaks.len() - 1],
        "at least 4x across the range: {peaks:?}"
    );
}

#[test]
fn a_scenario_can_switch_modes_for_any_robot() {
    let path = scenario_path("config1-circle-s1");
    let text = std::fs::read_to_string(&path).unwrap() + "\n[controller]\nmode = \"robust\"\n";
    let sc = Scenario::from_str(&text, Path::new(&path)).unwrap();
    assert_eq!(sc.controller.mode, Some(Mode::Robust));
    let bad = std::fs::read_to_string(&path).unwrap() + "\n[controller]\nmode = \"stiff\"\n";
    let e = Scenario::from_str(&bad, Path::new(&path)).unwrap_err();
    assert!(e.to_string().contains("controller.mode"), "{e}");
    let bad = std::fs::read_to_string(&path).unwrap() + "\n[controller]\nstiffness = [1.0, 2.0]\n";
    let e = Scenario::from_str(&bad, Path::new(&path)).unwrap_err();
    assert!(e.to_string().contains("controller.stiffness"), "{e}");
}

#[test]
fn the_redundancy_3_planar_robot_keeps_a_20_n_push_on_a_100_mm_circle() {
    let path = common::root().join("scenarios/robots/planar6-circle-push.toml");
    let sc = Scenario::load(&path).unwrap();
    let r = run(&sc).unwrap();
    assert_eq!(
        r.law, "compliant",
        "planar-6's default mode is the robust one"
    );
    let (x, z, b) = (
        max_error(&r, "x"),
        max_error(&r, "z"),
        max_error(&r, "beta"),
    );
    eprintln!("planar-6, 100 mm circle, 20 N push: X {x:.2} mm, Z {z:.2} mm, β {b:.2}°");
    assert!(z <= 25.0 && b <= 8.0, "Z {z} mm, β {b}°");
    assert!(x <= 25.0, "X {x} mm");
    assert_eq!(r.events.fault_cycles, 0);
    assert!(position_error_after(&r, 13.5) <= 2.0);
}

/// The same scenario under the supervisor (`taut run --dry-run`), both modes: it
/// completes, with the peak true tension of the unsupervised loop. Until 2026-12-18 the
/// tension governor stopped it at 8.9 s, before the push: taking the body as still, its
/// coupled reel-in rule (every cable limited by the tightest cable's room) clamped the
/// other cables while cable 1 runs at 108–120 N on this circle. It now limits each speed
/// relative to the motion the plan and the measurements agree on
/// (`taut_runtime::supervisor::governor::agreed_rates`; docs/hardware-checklist.md § 9).
#[test]
fn supervised_the_planar_6_circle_completes_with_the_governor_on() {
    use taut_runtime::runner::{Ending, RunOptions};
    common::install_compiled();
    let path = common::root().join("scenarios/robots/planar6-circle-push.toml");
    for mode in [Mode::Robust, Mode::Paper] {
        let mut sc = Scenario::load(&path).unwrap();
        sc.controller.mode = Some(mode);
        let r = taut_sim::dry_run::dry_run(&sc, &RunOptions::default()).unwrap();
        assert_eq!(r.ending, Ending::Completed, "{mode:?}: {:?}", r.stop_cause);
        let peak = peak_true_tension(&r.sim);
        eprintln!("planar-6 supervised, {mode:?}: completed, peak true tension {peak:.1} N");
        assert!(peak <= sc.limits.u_max, "{mode:?}: {peak:.1} N");
    }
}

/// A u_min = 0 scenario (the paper's scenario 2) runs supervised in the robust mode: the
/// supervisor's least tension is the controller's slack floor (2 N) and the dry run's
/// plant starts pretensioned to it (`runner::controller_config`,
/// `dry_run::sim_io_pretensioned`). The nominal run tracks until the push unloads a lower
/// cable to true slack, which the slack check stops; the paper mode, without a floor, is
/// refused as input (tests/run_command.rs).
#[test]
fn supervised_u_min_0_runs_in_the_robust_mode_until_a_cable_truly_goes_slack() {
    use taut_runtime::runner::{Ending, RunOptions};
    use taut_runtime::supervisor::Check;
    common::install_compiled();
    let mut sc = Scenario::load(&scenario_path("config1-circle-s2")).unwrap();
    assert_eq!(sc.limits.u_min, 0.0);
    sc.controller.mode = Some(Mode::Robust);
    let r = taut_sim::dry_run::dry_run(&sc, &RunOptions::default()).unwrap();
    let stop = r.stop_cause.expect("stopped at the push");
    let at = stop.time_ns as f64 * 1e-9;
    eprintln!(
        "config1-circle-s2 robust supervised: {:?} at {at:.3} s",
        stop.cause.check()
    );
    assert_eq!(r.ending, Ending::Disabled);
    assert_eq!(stop.cause.check(), Check::Slack);
    // The push starts at 9 s; before it the run tracks (enabled at once, no stop).
    assert!(at > 9.0, "stopped at {at} s");
    // Metrics in mm, over the rows before the hold.
    let x = r.sim.metrics.error("x").expect("x").max_abs;
    assert!(x < 1.0, "x max {x} mm before the push");
}

/// `robot` (a file in `robots/`) at rest at home in the robust mode with the `[controller]`
/// lines `controller`, pressed by a hand of stiffness `hand` (N/mm) whose end travels
/// `travel` (a TOML inline table's body, m) in over 1 s from t = 1 s, holds until 6 s and
/// withdraws by 7 s (`kind = "hand"`: a spring that only pushes).
fn hand_press(robot: &str, travel: &str, hand: f64, controller: &str) -> SimResult {
    let text = format!(
        r#"
robot = "../robots/{robot}.toml"
duration = 9.0
[trajectory]
shape = "hold"
[[disturbance]]
kind = "hand"
start = 1.0
duration = 6.0
rise = 1.0
stiffness = {}
travel = {{ {travel} }}
[controller]
mode = "robust"
{controller}
"#,
        hand * 1e3
    );
    let path = scenario_path("config1-circle-s1");
    let sc = Scenario::from_str(&text, &path.parent().unwrap().join("hand.toml")).unwrap();
    run(&sc).unwrap()
}

/// [`hand_press`] on configuration 1 along x, 10 mm, with compliance `k` (N/mm) and
/// damping ratio `zeta` along x.
fn hand_at_rest(k: f64, hand: f64, zeta: f64) -> SimResult {
    hand_press(
        "paper-config1",
        "x = 0.010",
        hand,
        &format!("stiffness = [{k}, 2.0, 25.0]\ndamping_ratio = [{zeta}, 1.0, 1.0]"),
    )
}

/// [`hand_press`] with a 2 N/mm hand along coordinate `axis` (0 = x, 1 = z) travelling
/// `travel` (m, signed), compliance `k` (N/mm) in that coordinate (the other length
/// 2 N/mm, the pitch 25 N·m/rad), the contact damping of the rule (`[controller]
/// contact_stiffness`) and the default bandwidth, which follows the stiffness.
fn hand_trade_off(robot: &str, axis: usize, travel: f64, k: f64) -> SimResult {
    let name = ["x", "z"][axis];
    let mut stiffness = [2.0, 2.0, 25.0];
    stiffness[axis] = k;
    let mut contact = [0.0; 3];
    contact[axis] = 2.0;
    hand_press(
        robot,
        &format!("{name} = {travel}"),
        2.0,
        &format!("stiffness = {stiffness:?}\ncontact_stiffness = {contact:?}"),
    )
}

/// Issue 11's trade-off with one push: across the documented range K = 0.5 … 10 N/mm the
/// deviation falls by ≥ 4× and the peak cable force rises — the paper's 78.2 → 111.3 N,
/// made by the compliance parameter instead of the pretension. The push is a hand (2 N/mm,
/// 20 mm of travel): a push that is a force is carried by the same cable forces whatever
/// K (the test above), one that is a position meets K K_e δ / (K + K_e). Measured
/// (scenarios/README.md, "compliance"): configuration 2 along x 16.7 → 3.4 mm and
/// 87.5 → 100.7 N; configuration 1 pressed down 16.6 → 3.4 mm and 75.5 → 90.3 N. Along
/// x on configuration 1 the deviation falls 4.9× but the peak force is not monotone at the
/// soft end (77.8 N at 0.5 N/mm against 76.7 N at 1 N/mm: the 16 mm of yield tilts the
/// body 0.4°, and that geometry's cables pass so near the centre of mass that the
/// pretension shifts by several newtons); asserted only for the deviation.
#[test]
fn one_hand_push_trades_deviation_for_cable_force_across_the_compliance_range() {
    let stiffness = [0.5, 1.0, 2.0, 5.0, 10.0];
    let cases = [
        ("paper-config2", 0, 0.020, true),
        ("paper-config1", 1, -0.020, true),
        ("paper-config1", 0, 0.020, false),
    ];
    for (robot, axis, travel, force_rises) in cases {
        let results: Vec<SimResult> = std::thread::scope(|s| {
            let handles: Vec<_> = stiffness
                .iter()
                .map(|&k| s.spawn(move || hand_trade_off(robot, axis, travel, k)))
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        });
        let name = ["x", "z"][axis];
        let deviation: Vec<f64> = results.iter().map(|r| max_error(r, name)).collect();
        let force: Vec<f64> = results.iter().map(|r| r.metrics.force_max).collect();
        eprintln!(
            "{robot}, hand along {name} ({travel} m): {name} max {deviation:.2?} mm, peak \
             tension {force:.1?} N for K = {stiffness:?} N/mm"
        );
        for r in &results {
            assert_eq!(r.events.fault_cycles, 0, "{robot}");
            assert_eq!(r.events.slack_cycles, 0, "{robot}");
            assert!(position_error_after(r, 8.5) <= 2.0, "{robot}: returns");
        }
        assert!(
            deviation.windows(2).all(|w| w[0] > w[1]),
            "{robot} {name}: the deviation falls as K rises: {deviation:?}"
        );
        assert!(
            deviation[0] >= 4.0 * deviation[4],
            "{robot} {name}: at least 4x across the range: {deviation:?}"
        );
        if force_rises {
            assert!(
                force.windows(2).all(|w| w[0] < w[1]),
                "{robot} {name}: the peak cable force rises as K rises: {force:?}"
            );
        }
    }
}

/// The hand's force while it holds still (3–6 s): least and largest (N).
fn contact_range(r: &SimResult) -> (f64, f64) {
    let n = r.log.len();
    let held: Vec<f64> = (0..n)
        .filter(|&i| (3.0..6.0).contains(&r.log.time[i]))
        .map(|i| r.log.disturbance[i * 3])
        .collect();
    (
        held.iter().copied().fold(f64::INFINITY, f64::min),
        held.iter().copied().fold(0.0, f64::max),
    )
}

/// The damping ratio that keeps law C in contact with an environment of stiffness
/// `environment` (N/mm) at compliance `k` (N/mm): what `[compliance] contact_stiffness`
/// sets (`taut_model::description::contact_damping_ratio`; docs/description-format.md).
fn contact_damping(k: f64, environment: f64) -> f64 {
    taut_model::description::contact_damping_ratio(k * 1e3, environment * 1e3)
}

/// Interaction (a hand or an obstacle, stiffness K_e, pressing 10 mm): the body yields
/// K_e δ / (K + K_e) and the contact force is K K_e δ / (K + K_e), rising as the
/// compliance falls — the trade-off compliance is for. With the damping ratio of
/// [`contact_damping`] the contact holds (never lost, within 20 % of the static force)
/// across the documented range of K against hands of 1 and 10 N/mm, and the body returns
/// after the hand lets go. With the default ζ = 1 the contact is lost — the body bounces
/// off the hand — once K_e ≳ 4 K (the documented limit; measured 0.5 N/mm against 5 N/mm).
#[test]
fn a_hand_pressing_the_body_is_held_with_contact_damping_and_its_force_rises_with_k() {
    let stiffness = [0.5, 1.0, 2.0, 5.0, 10.0];
    for hand in [1.0, 10.0] {
        let results: Vec<SimResult> = std::thread::scope(|s| {
            let handles: Vec<_> = stiffness
                .iter()
                .map(|&k| s.spawn(move || hand_at_rest(k, hand, contact_damping(k, hand))))
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        });
        let mut forces = Vec::new();
        for (&k, r) in stiffness.iter().zip(&results) {
            let (lo, hi) = contact_range(r);
            let expected = k * hand * 10.0 / (k + hand);
            let after = position_error_after(r, 8.5);
            eprintln!(
                "hand {hand} N/mm, K = {k} N/mm (ζ {:.2}): contact {lo:.2}–{hi:.2} N (static \
                 {expected:.2} N), peak tension {:.1} N, {after:.3} mm after 8.5 s",
                contact_damping(k, hand),
                r.metrics.force_max
            );
            // Held: never lost, within 20 % of the static force (measured: within 3 %, but
            // ±13 % at K_e = 20 K), its middle within 5 %.
            assert!(
                lo >= 0.8 * expected
                    && hi <= 1.2 * expected
                    && (0.5 * (lo + hi) - expected).abs() <= 0.05 * expected,
                "hand {hand}, K = {k}: contact {lo}–{hi} N, static {expected} N"
            );
            assert!(
                after <= 2.0,
                "hand {hand}, K = {k}: {after} mm after the hand"
            );
            forces.push(0.5 * (lo + hi));
        }
        assert!(
            forces.windows(2).all(|w| w[0] < w[1]),
            "the contact force rises as K rises: {forces:?}"
        );
        if hand == 10.0 {
            // Against the firm hand the cables carry it: the peak true tension rises as
            // the compliance falls (measured 73.4 → 103.3 N; against the 1 N/mm hand the
            // 3–9 N of contact is lost in the pretension's 70 N).
            let peaks: Vec<f64> = results.iter().map(|r| r.metrics.force_max).collect();
            assert!(
                peaks.windows(2).all(|w| w[0] < w[1]),
                "peak tension rises with K: {peaks:?}"
            );
        }
    }
    // The scenario's `[controller] contact_stiffness` sets the same damping ratio.
    let text = "robot = \"../robots/paper-config1.toml\"\nduration = 1.0\n[trajectory]\n\
                shape = \"hold\"\n[controller]\nmode = \"robust\"\nstiffness = [0.5, 2.0, 25.0]\n\
                contact_stiffness = [10.0, 0.0, 0.0]\n";
    let dir = scenario_path("config1-circle-s1");
    let sc = Scenario::from_str(text, &dir.parent().unwrap().join("c.toml")).unwrap();
    let zeta = sc.controller.damping_ratio.clone().expect("set");
    assert!(
        (zeta[0] - contact_damping(0.5, 10.0)).abs() < 1e-12,
        "{zeta:?}"
    );
    assert_eq!(&zeta[1..], &[1.0, 1.0]);
    let both = text.replace(
        "[controller]\n",
        "[controller]\ndamping_ratio = [1.0, 1.0, 1.0]\n",
    );
    let e = Scenario::from_str(&both, &dir.parent().unwrap().join("c.toml")).unwrap_err();
    assert_eq!(e.field, "controller.contact_stiffness", "{e}");
    // The default ζ = 1 at the soft end against a firm hand: the contact is lost.
    let r = hand_at_rest(0.5, 5.0, 1.0);
    let (lo, hi) = contact_range(&r);
    eprintln!("ζ = 1, K = 0.5 N/mm, hand 5 N/mm: contact {lo:.2}–{hi:.2} N");
    assert!(
        lo == 0.0 && hi > 4.0 * 4.55,
        "{lo}–{hi} N: the documented bouncing"
    );
}

/// The two example files of `scenarios/contact/` do what their comments say: with the
/// default damping the soft compliance bounces off the 10 N/mm hand, with
/// `contact_stiffness` it holds the contact near its static force.
#[test]
fn the_contact_examples_bounce_and_hold_as_they_say() {
    let dir = common::root().join("scenarios/contact");
    let static_force = 0.5 * 10.0 * 10.0 / 10.5;
    let run_file = |name: &str| {
        let sc = Scenario::load(&dir.join(name)).unwrap();
        contact_range(&run(&sc).unwrap())
    };
    let (lo, hi) = run_file("hand-soft-default-damping.toml");
    eprintln!("default damping: contact {lo:.2}–{hi:.2} N");
    assert!(lo == 0.0 && hi > 5.0 * static_force, "{lo}–{hi} N");
    let (lo, hi) = run_file("hand-soft-contact-damping.toml");
    eprintln!("contact damping: contact {lo:.2}–{hi:.2} N");
    assert!(
        lo >= 0.8 * static_force && hi <= 1.2 * static_force,
        "{lo}–{hi} N"
    );
}

/// Supervised (`taut run --dry-run`), the held contact completes without a fault and the
/// bouncing one is stopped within 2 s of the hand's touch (by the load-cell wrench check's
/// jump bound, measured: the observer lags the contact's on and off by more than 40 N).
#[test]
fn supervised_the_held_contact_completes_and_the_bouncing_one_is_stopped() {
    let dir = common::root().join("scenarios/contact");
    let dry = |name: &str| {
        let sc = Scenario::load(&dir.join(name)).unwrap();
        taut_sim::dry_run::dry_run(&sc, &taut_runtime::runner::RunOptions::default())
            .expect("dry run")
    };
    let held = dry("hand-soft-contact-damping.toml");
    assert!(held.stop_cause.is_none(), "{:?}", held.stop_cause);
    let bouncing = dry("hand-soft-default-damping.toml");
    let stop = bouncing.stop_cause.expect("stopped");
    eprintln!("bouncing contact: {stop:?}");
    assert!(stop.time_ns as f64 * 1e-9 < 3.0, "{stop:?}");
}

/// Off-centre pushes (scenarios/README.md, "Off-centre pushes"): the paper's 20 N push at
/// the top edge of configuration 1's body carries 2 N·m of pitch, twice what its cables
/// hold at home (`taut_model::capacity`). The body yields in pitch until a pose holds the
/// moment — the redistribution reports the cycles it cannot realise as infeasible — stays
/// up within the issue's bounds and returns. Supervised, both the push rising in 1 s and
/// the paper's 0.3 s complete, every true tension within u_max + 10 N (measured 124.7 /
/// 124.3 N). Until the tracking bandwidth followed the compliance (10 rad/s) the fast
/// release threw the body back past the pitch its cables hold at rest and the slack check
/// stopped it 78 ms after the push.
#[test]
fn a_push_at_the_top_edge_yields_in_pitch_and_returns_and_completes_supervised() {
    let dir = common::root().join("scenarios/contact");
    let fast = Scenario::load(&dir.join("push-top-edge.toml")).unwrap();
    let slow = Scenario::load(&dir.join("push-top-edge-slow.toml")).unwrap();
    let q = fast.robot.home_coordinates();
    let pitch = taut_model::capacity::push_capacity(&fast.robot, &q).expect("holds")[2];
    eprintln!("pitch held at home: {pitch:?} N·m");
    assert!(pitch.positive < 0.5 * 2.0, "{pitch:?}");
    for (sc, end) in [(&fast, 3.5), (&slow, 5.0)] {
        let r = run(sc).unwrap();
        let (beta, z) = (max_error(&r, "beta"), max_error(&r, "z"));
        let after = position_error_after(&r, end + 3.0);
        eprintln!(
            "{}: β max {beta:.2}°, Z max {z:.2} mm, {} infeasible cycles, tensions \
             {:.1}–{:.1} N, {after:.3} mm 3 s after the push",
            sc.name, r.events.infeasible_cycles, r.metrics.force_min, r.metrics.force_max
        );
        assert!(r.events.infeasible_cycles > 100, "{}", sc.name);
        assert!(beta > 4.0 && beta <= 8.0, "{}: β {beta}°", sc.name);
        assert!(z <= 25.0, "{}: Z {z} mm", sc.name);
        assert!(r.metrics.force_max <= 130.0, "{}", sc.name);
        assert!(after <= 2.0, "{}: {after} mm", sc.name);
    }
    let dry = |sc: &Scenario| {
        taut_sim::dry_run::dry_run(sc, &taut_runtime::runner::RunOptions::default())
            .expect("dry run")
    };
    for sc in [&slow, &fast] {
        let supervised = dry(sc);
        let peak = peak_true_tension(&supervised.sim);
        eprintln!(
            "{} supervised: {:?}, peak true tension {peak:.1} N",
            sc.name, supervised.stop_cause
        );
        assert!(
            supervised.stop_cause.is_none(),
            "{}: {:?}",
            sc.name,
            supervised.stop_cause
        );
        assert!(peak <= 130.0, "{}: {peak} N", sc.name);
    }
}
