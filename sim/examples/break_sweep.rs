//! A top-cable break anywhere: every paper scenario, each top cable, several break times,
//! both modes, run supervised (`taut run --dry-run`'s loop); prints the catch's peak true
//! tension, the stop cause and the fall.
//!
//! `cargo run --release -p taut-sim --example break_sweep -- [--samples N] [--release R]
//! [--below R] [scenarios/*.toml …]`: `--samples N` runs each break on the robustness
//! sweep's first N model-error samples (d = 2 mm, seed 1) instead of the nominal plant;
//! `--floor` lands the body on the description's floor (`[plant] floor = true`; the
//! paper robots' is at their bottom anchors); `--no-catch`
//! makes the catch the hold's own law (the supervisor before the catch).

use std::path::PathBuf;
use taut_core::control::Mode;
use taut_runtime::runner::RunOptions;
use taut_sim::Scenario;
use taut_sim::plant::faults::{Fault, FaultKind};
use taut_sim::reaction;

use std::sync::atomic::{AtomicU64, Ordering};
/// `--release R`: the catch's release (N) instead of the configuration's; 0 keeps it.
static RELEASE: AtomicU64 = AtomicU64::new(0);
/// `--below R`: the catch's release for the cables anchored below (N); 0 keeps it.
static BELOW: AtomicU64 = AtomicU64::new(0);
/// `--no-catch`: the catch is the hold's own law (as before the catch).
static NO_CATCH: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

fn adjust(c: &mut taut_runtime::supervisor::Config) {
    let r = f64::from_bits(RELEASE.load(Ordering::Relaxed));
    if r > 0.0 {
        c.hold.catch.u_release = r;
        c.hold.catch.u_release_below = r;
    }
    if NO_CATCH.load(Ordering::Relaxed) {
        c.hold.catch.u_release = c.hold.u_release;
        c.hold.catch.u_release_below = c.hold.u_release;
        c.hold.catch.gain = c.hold.gain;
        c.hold.catch.speed_limit = c.hold.speed_limit;
    }
    let b = f64::from_bits(BELOW.load(Ordering::Relaxed));
    if b > 0.0 {
        c.hold.catch.below = 0b1100;
        c.hold.catch.u_release_below = b;
    }
}

fn main() {
    taut_runtime::controllers::set_compiled(taut_runtime::controllers::Compiled {
        source_hash: taut_generated::source_hash,
        controller: taut_generated::controller,
    });
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut files: Vec<PathBuf> = Vec::new();
    let mut samples = 0usize;
    let mut floor = false;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        if a == "--release" {
            let r: f64 = it.next().and_then(|v| v.parse().ok()).expect("--release N");
            RELEASE.store(r.to_bits(), Ordering::Relaxed);
        } else if a == "--no-catch" {
            NO_CATCH.store(true, Ordering::Relaxed);
        } else if a == "--floor" {
            floor = true;
        } else if a == "--samples" {
            samples = it.next().and_then(|v| v.parse().ok()).expect("--samples N");
        } else if a == "--below" {
            let r: f64 = it.next().and_then(|v| v.parse().ok()).expect("--below N");
            BELOW.store(r.to_bits(), Ordering::Relaxed);
        } else {
            files.push(PathBuf::from(a));
        }
    }
    if files.is_empty() {
        files = std::fs::read_dir("scenarios")
            .expect("scenarios/")
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        files.sort();
    }
    let times = [3.0, 5.0, 7.0, 9.0, 11.0, 13.0];
    let mut jobs = Vec::new();
    for f in &files {
        for cable in [0usize, 1] {
            for mode in [Mode::Robust, Mode::Paper] {
                jobs.push((f.clone(), cable, mode));
            }
        }
    }
    let sweep = (samples > 0)
        .then(|| taut_sim::sweep::SweepConfig::new(samples as i64, 1, 2.0).expect("sweep config"));
    let variants: Vec<Option<usize>> = if samples > 0 {
        (0..samples).map(Some).collect()
    } else {
        vec![None]
    };
    let run = |(file, cable, mode): &(PathBuf, usize, Mode)| -> String {
        let mut worst = (0.0_f64, 0.0, String::new(), 0.0_f64);
        let mut u_max = 0.0;
        let (mut breaks, mut skipped) = (0, 0);
        let mut lowest = f64::INFINITY;
        let mut outside = f64::NEG_INFINITY;
        let mut below_floor = f64::NEG_INFINITY;
        let mut landing = 0.0_f64;
        for (&t, &k) in times
            .iter()
            .flat_map(|t| variants.iter().map(move |k| (t, k)))
        {
            let Ok(mut sc) = Scenario::load(file) else {
                return format!("{}: does not load", file.display());
            };
            if let (Some(k), Some(cfg)) = (k, sweep.as_ref()) {
                sc = taut_sim::sweep::sample_scenario(&sc, cfg, k).0;
            }
            sc.controller.mode = Some(*mode);
            u_max = sc.limits.u_max;
            if floor {
                // The paper robots' floor is at their bottom anchors.
                sc.plant.floor = true;
            }
            let fault = Fault {
                kind: FaultKind::CableBreak,
                start: t,
                cable: Some(*cable),
                value: 0.0,
                duration: None,
                ramp: None,
            };
            sc.faults = vec![fault];
            sc.duration = sc.duration.max(t + 3.0);
            let Ok(r) = taut_sim::dry_run::dry_run(
                &sc,
                &RunOptions {
                    adjust_supervisor: Some(adjust),
                    ..RunOptions::default()
                },
            ) else {
                return format!("{} cable {} {mode:?}: refused", file.display(), cable + 1);
            };
            let Some(re) = reaction::of(&r, &fault) else {
                continue; // ended before the break
            };
            if r.stop_cause.is_some_and(|c| (c.time_ns as f64) * 1e-9 < t) {
                skipped += 1; // the supervisor had stopped the run before the break
                continue;
            }
            breaks += 1;
            let cause = re
                .detected
                .map(|(c, _)| format!("{c:?}"))
                .unwrap_or_else(|| "none".into());
            let n = r.sim.log.coordinates.len();
            let z_min = r
                .sim
                .log
                .pose
                .chunks(n)
                .map(|q| q[1])
                .fold(f64::INFINITY, f64::min);
            lowest = lowest.min(z_min);
            let extent = reaction::box_extent(&sc.robot, &r.sim.log);
            outside = outside.max(extent.past_sides);
            below_floor = below_floor.max(extent.below_bottom);
            landing = landing.max(extent.landing_speed);
            if re.peak_tension.0 > worst.0 {
                worst = (re.peak_tension.0, t, cause, re.drop * 1e3);
            }
        }
        format!(
            "{:28} cable {} {:6}: worst peak {:6.1} N (u_max {u_max}) at a break at t = {:4.1} s ({}), fall {:4.0} mm, lowest centre z {:4.0} mm, outline past the posts {:+4.0} mm, below the bottom anchors {:+4.0} mm (reached at up to {:.2} m/s); {breaks} breaks, {skipped} after a stop",
            file.file_stem().unwrap_or_default().to_string_lossy(),
            cable + 1,
            format!("{mode:?}"),
            worst.0,
            worst.1,
            worst.2,
            worst.3,
            lowest * 1e3,
            outside * 1e3,
            below_floor * 1e3,
            landing
        )
    };
    let (a, b) = jobs.split_at(jobs.len() / 2);
    let lines: Vec<String> = std::thread::scope(|s| {
        let h = s.spawn(|| a.iter().map(run).collect::<Vec<_>>());
        let mut second: Vec<String> = b.iter().map(run).collect();
        let mut first = h.join().expect("thread");
        first.append(&mut second);
        first
    });
    for l in lines {
        println!("{l}");
    }
}
