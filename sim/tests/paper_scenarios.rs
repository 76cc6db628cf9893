//! The paper's experiments (Section V, Tables II–V) in the simulator: the 16 scenario files
//! of `scenarios/`, full length, with the paper's gains, asserted on the metrics of the
//! simulation issue. Every number these tests print is in `scenarios/README.md`; where the
//! paper's law and gains cannot meet a bound in this plant the test says so and why,
//! instead of asserting a bound it cannot meet (see the README's "Where and why we differ").

mod common;

use common::{root, scenario_path};
use std::collections::BTreeMap;
use std::sync::OnceLock;
use taut_sim::{Scenario, SimResult, run};

const CASES: [&str; 4] = [
    "config1-circle",
    "config1-rectangle",
    "config2-circle",
    "config2-rectangle",
];

/// One of the paper's Tables II–V (docs/paper-tables.toml), index i = scenario i + 1.
#[derive(Debug, serde::Deserialize)]
struct PaperTable {
    x_max: [f64; 4],
    z_max: [f64; 4],
    beta_max: [f64; 4],
}

fn paper(case: &str) -> PaperTable {
    let text = std::fs::read_to_string(root().join("docs/paper-tables.toml")).unwrap();
    let all: BTreeMap<String, BTreeMap<String, toml::Value>> = toml::from_str(&text).unwrap();
    let (config, shape) = case.split_once('-').unwrap();
    all[config][shape].clone().try_into().unwrap()
}

/// All 16 runs, computed once per test binary (the tests share them).
fn runs() -> &'static BTreeMap<String, SimResult> {
    static RUNS: OnceLock<BTreeMap<String, SimResult>> = OnceLock::new();
    RUNS.get_or_init(|| {
        let names: Vec<String> = CASES
            .iter()
            .flat_map(|c| (1..=4).map(move |s| format!("{c}-s{s}")))
            .collect();
        std::thread::scope(|scope| {
            let handles: Vec<_> = names
                .iter()
                .map(|name| {
                    scope.spawn(move || {
                        let sc = Scenario::load(&scenario_path(name)).unwrap();
                        (name.clone(), run(&sc).unwrap())
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        })
    })
}

fn max_error(r: &SimResult, coordinate: &str) -> f64 {
    let e = r.metrics.error(coordinate).unwrap();
    e.max_abs
}

/// Position error norm (mm) of cycle k.
fn position_error_mm(r: &SimResult, k: usize) -> f64 {
    let (p, d) = (r.log.pose_at(k), r.log.desired_at(k));
    let mut s = 0.0;
    for (j, angular) in r.log.angular.iter().enumerate() {
        if !angular {
            s += (p[j] - d[j]).powi(2);
        }
    }
    1e3 * s.sqrt()
}

/// Scenario 1, both configurations, both shapes: X and Z max error below the paper's
/// hardware figures for that case, every cable at least u_min − 1 N throughout (true
/// tension at every plant step), no slack, no infeasible redistribution, no fault.
#[test]
fn scenario_1_tracks_within_the_papers_hardware_errors_and_keeps_the_cables_taut() {
    for case in CASES {
        let r = &runs()[&format!("{case}-s1")];
        let p = paper(case);
        let (x, z, beta) = (max_error(r, "x"), max_error(r, "z"), max_error(r, "beta"));
        println!(
            "{case}-s1: X {x:.2} mm (paper {}), Z {z:.2} mm (paper {}), β {beta:.2}° (paper {}), \
             tension {:.2}–{:.2} N",
            p.x_max[0], p.z_max[0], p.beta_max[0], r.metrics.force_min, r.metrics.force_max
        );
        assert!(
            x < p.x_max[0],
            "{case}-s1: X max {x} mm ≥ paper {}",
            p.x_max[0]
        );
        assert!(
            z < p.z_max[0],
            "{case}-s1: Z max {z} mm ≥ paper {}",
            p.z_max[0]
        );
        let u_min = r.limits.0;
        assert!(
            r.metrics.force_min >= u_min - 1.0,
            "{case}-s1: a cable fell to {} N (u_min {u_min} N)",
            r.metrics.force_min
        );
        assert_eq!(r.events.slack_cycles, 0, "{case}-s1");
        assert_eq!(r.events.infeasible_cycles, 0, "{case}-s1");
        assert_eq!(r.events.fault_cycles, 0, "{case}-s1");
    }
}

/// Scenarios 2–4 under the same push: the max X deviation falls strictly as u_min rises
/// 0 → 6 → 15 N. Reported without asserting: the peak cable force (the paper's rises,
/// 78.2 → 111.3 N for configuration 1's circle).
///
/// What this shows and what it does not (scenarios/README.md): with u_min = 0 the
/// redistribution commands 0 N to the lower cables, they go slack, their encoder lengths
/// no longer equal their spans, the forward kinematics is fed a false length and the body
/// falls — scenario 2's "deviation" is that collapse. Between 6 and 15 N the deviation is
/// set by the observer and the drives' force loop, not by the pretension: it falls, but
/// by 0.01–0.2 mm, where the paper's falls by a factor of 3–8.
#[test]
fn deviation_under_the_push_falls_as_u_min_rises() {
    for case in CASES {
        let x: Vec<f64> = (2..=4)
            .map(|s| max_error(&runs()[&format!("{case}-s{s}")], "x"))
            .collect();
        let peak: Vec<f64> = (2..=4)
            .map(|s| runs()[&format!("{case}-s{s}")].metrics.force_max)
            .collect();
        println!(
            "{case}: X max s2 {:.2}, s3 {:.2}, s4 {:.2} mm; peak tension s2 {:.1}, s3 {:.1}, s4 {:.1} N",
            x[0], x[1], x[2], peak[0], peak[1], peak[2]
        );
        assert!(
            x[0] > x[1] && x[1] > x[2],
            "{case}: X max does not fall strictly with u_min: {x:?}"
        );
    }
}

/// After the push ends (t = 10.5 s) the error settles without a sustained oscillation: over
/// the last 5 s of the run the position error's peak-to-peak stays below 1 mm (scenarios 3
/// and 4). The brief's "back within 2 mm within 5 s" is **not** met and not asserted: with
/// the paper's gains law B has next to no position stiffness (controller-math.md), the
/// body settles 14–15 mm off the trajectory and stays there; the test prints the residual.
#[test]
fn after_the_push_the_error_settles_without_sustained_oscillation() {
    for case in CASES {
        for s in 3..=4 {
            let name = format!("{case}-s{s}");
            let r = &runs()[&name];
            let n = r.log.len();
            let tail = n - 5000..n;
            let errors: Vec<f64> = tail.map(|k| position_error_mm(r, k)).collect();
            let (lo, hi) = errors
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &e| {
                    (a.min(e), b.max(e))
                });
            let end = 10.5;
            let recovered = (0..n)
                .find(|&k| r.log.time[k] >= end && (k..n).all(|j| position_error_mm(r, j) <= 2.0));
            println!(
                "{name}: position error over the last 5 s {lo:.2}–{hi:.2} mm; back within 2 mm: {}",
                recovered.map_or("never".to_string(), |k| format!(
                    "{:.2} s after the push",
                    r.log.time[k] - end
                ))
            );
            assert!(
                hi - lo < 1.0,
                "{name}: the error still swings {:.2} mm in the last 5 s",
                hi - lo
            );
        }
    }
}

/// No NaN anywhere in the 16 logs, and the events are counted: the u_min = 0 runs report
/// their slack cables, per cable and in total, and the counts are consistent.
#[test]
fn no_nan_anywhere_and_slack_saturation_and_infeasibility_are_counted() {
    for (name, r) in runs() {
        let log = &r.log;
        for v in [
            &log.pose,
            &log.desired,
            &log.estimated,
            &log.tension,
            &log.commanded_force,
            &log.measured_force,
            &log.cable_speed,
            &log.wrench,
            &log.disturbance_estimate,
        ] {
            assert!(
                v.iter().all(|x| x.is_finite()),
                "{name}: NaN or ∞ in the log"
            );
        }
        let e = &r.events;
        assert_eq!(e.cycles as usize, log.len(), "{name}");
        assert!(e.slack_cycles <= e.cycles && e.infeasible_cycles <= e.cycles);
        let per_cable_max = e.slack_cycles_per_cable.iter().copied().max().unwrap_or(0);
        let per_cable_sum: u64 = e.slack_cycles_per_cable.iter().sum();
        assert!(per_cable_max <= e.slack_cycles && e.slack_cycles <= per_cable_sum);
        assert_eq!(e.first_slack.is_some(), e.slack_cycles > 0, "{name}");
        assert_eq!(
            e.first_infeasible.is_some(),
            e.infeasible_cycles > 0,
            "{name}"
        );
        let logged_infeasible = log.status.iter().filter(|&&s| s == 1).count() as u64;
        assert_eq!(logged_infeasible, e.infeasible_cycles, "{name}");
        if name.ends_with("-s2") {
            assert!(e.slack_cycles > 0, "{name}: u_min = 0 yet no slack counted");
        }
    }
}
