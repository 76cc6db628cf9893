//! The supervised loop (`taut run --dry-run`) over many runs: every given scenario in both
//! modes, nominal and with N robustness-sweep samples of plant model error
//! (`taut_sim::sweep::sample_scenario`), counting what the supervisor stopped. Used to
//! judge a change of the supervisor by the closed loop: a check that trips in a nominal
//! run or in a d = 2 mm sample of a run that stays up is a false detection.
//!
//! ```sh
//! cargo run --release -p taut-sim --example supervised_runs -- [--samples N] \
//!     [--seed S] [--offset D_MM] [--ea-spread F] [--jobs J] [--monitor] \
//!     [--length-drift MM] [--no-governor] [--hold GAIN SPEED] [--spread NAME F] \
//!     [--only-sample K] [--only-mode paper|robust] [scenario.toml …]
//! ```
//!
//! `--spread NAME F` sets one of the sweep's spreads (`cable_stiffness`, `mass`, `inertia`,
//! `load_cell_gain`, `drive_time_constant`; the draws stay the same, only their scale
//! changes; `--ea-spread F` is `--spread cable_stiffness F`);
//! `--only-sample K` runs sample K alone (no nominal run), `--only-mode` one mode.
//! `SUPERVISED_RUNS_CSV=DIR` writes each run's log and supervisor trace there.
//!
//! Default: the 16 scenarios of `scenarios/`, 0 samples. One line per run: scenario, mode,
//! sample, ending, stop cause, X / Z max error (mm), largest true tension (N); then the
//! count of runs per stop cause.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Mutex;
use taut_core::control::Mode;
use taut_runtime::runner::RunOptions;
use taut_runtime::supervisor::Config;
use taut_sim::dry_run::dry_run;
use taut_sim::reaction;
use taut_sim::scenario::Scenario;
use taut_sim::sweep::{SweepConfig, sample_scenario};

struct Job {
    scenario: Scenario,
    mode: Mode,
    sample: Option<usize>,
}

/// The command line's changes to the supervisor's configuration, the same for every run:
/// applied to the configuration a real run would use (`RunOptions::adjust_supervisor` on
/// `runner::controller_config`), so everything not named stays as `taut run` has it.
#[derive(Clone, Copy, Default)]
struct Changes {
    /// The plausibility thresholds out of reach (their signals over whole runs).
    monitor: bool,
    /// The hold's gain ((m/s)/N) and speed limit (m/s).
    hold: Option<(f64, f64)>,
    /// The tension governor off.
    no_governor: bool,
    /// The length-drift check's bound (m).
    length_drift: Option<f64>,
}

static CHANGES: std::sync::OnceLock<Changes> = std::sync::OnceLock::new();

/// [`CHANGES`] applied to `c`.
fn adjust(c: &mut Config) {
    let changes = CHANGES.get().copied().unwrap_or_default();
    if let Some((gain, speed)) = changes.hold {
        c.hold.gain = gain;
        c.hold.speed_limit = speed;
    }
    if changes.monitor {
        let p = &mut c.plausibility;
        let far = 1e9;
        p.length_tolerance = far;
        p.encoder_tolerance = far;
        p.wrench_jump = far;
        p.wrench_force = far;
        p.wrench_moment = far;
        p.wrench_at_enable = far;
        p.force_step = far;
        p.stuck_error = far;
        p.drive_tolerance = far;
        p.tracking_position = far;
        p.tracking_angle = far;
        p.workspace_margin = far;
        p.max_angle = far;
        p.command_departure = far;
    }
    if changes.length_drift.is_some() {
        c.plausibility.length_drift = changes.length_drift;
    }
    if changes.no_governor {
        c.governor.enabled = false;
    }
}

fn main() {
    // The compiled controllers, as the `taut` binary installs them.
    taut_runtime::controllers::set_compiled(taut_runtime::controllers::Compiled {
        source_hash: taut_generated::source_hash,
        controller: taut_generated::controller,
    });
    let mut samples = 0i64;
    let mut seed = 1u64;
    let mut offset_mm = 2.0;
    let mut jobs = 2usize;
    let mut monitor = false;
    let mut no_governor = false;
    let mut hold: Option<(f64, f64)> = None;
    let mut length_drift: Option<f64> = None;
    let mut spreads: Vec<(String, f64)> = Vec::new();
    let mut only_sample: Option<usize> = None;
    let mut only_mode: Option<Mode> = None;
    let mut files: Vec<PathBuf> = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--samples" => samples = args.next().and_then(|v| v.parse().ok()).unwrap_or(0),
            "--seed" => seed = args.next().and_then(|v| v.parse().ok()).unwrap_or(1),
            // The sweep's anchor / attachment spread d (mm).
            "--offset" => offset_mm = args.next().and_then(|v| v.parse().ok()).unwrap_or(2.0),
            "--jobs" => jobs = args.next().and_then(|v| v.parse().ok()).unwrap_or(2),
            // The plausibility checks' thresholds out of reach: their signals over whole
            // runs.
            "--monitor" => monitor = true,
            "--no-governor" => no_governor = true,
            // The hold's gain ((m/s)/N) and speed limit (m/s).
            "--hold" => {
                let g = args.next().and_then(|v| v.parse().ok()).unwrap_or(0.001);
                let v = args.next().and_then(|v| v.parse().ok()).unwrap_or(0.05);
                hold = Some((g, v));
            }
            // The sweep's EA spread (a factor in 1 ± F; default 0.30): 0.01 with
            // `--offset 0.1` is a calibrated robot.
            "--ea-spread" => spreads.push((
                "cable_stiffness".into(),
                args.next().and_then(|v| v.parse().ok()).unwrap_or(0.30),
            )),
            // The length-drift check's bound (mm; a calibrated description's).
            "--length-drift" => {
                length_drift = args
                    .next()
                    .and_then(|v| v.parse::<f64>().ok())
                    .map(|v| v * 1e-3)
            }
            "--spread" => {
                let name = args.next().unwrap_or_default();
                let f = args.next().and_then(|v| v.parse().ok()).unwrap_or(0.0);
                spreads.push((name, f));
            }
            "--only-sample" => only_sample = args.next().and_then(|v| v.parse().ok()),
            "--only-mode" => {
                only_mode = match args.next().as_deref() {
                    Some("paper") => Some(Mode::Paper),
                    Some("robust") => Some(Mode::Robust),
                    other => {
                        eprintln!("--only-mode paper|robust, not {other:?}");
                        std::process::exit(2);
                    }
                }
            }
            _ => files.push(PathBuf::from(a)),
        }
    }
    if files.is_empty() {
        let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
        let mut found: Vec<PathBuf> = std::fs::read_dir(&dir)
            .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).collect())
            .unwrap_or_default();
        found.retain(|p| p.extension().is_some_and(|e| e == "toml"));
        found.sort();
        files = found;
    }
    let _ = CHANGES.set(Changes {
        monitor,
        hold,
        no_governor,
        length_drift,
    });
    let sweep = (samples > 0).then(|| {
        let mut c = SweepConfig::new(samples, seed, offset_mm).expect("sweep");
        for (name, f) in &spreads {
            match name.as_str() {
                "cable_stiffness" => c.spread.cable_stiffness = *f,
                "mass" => c.spread.mass = *f,
                "inertia" => c.spread.inertia = *f,
                "load_cell_gain" => c.spread.load_cell_gain = *f,
                "drive_time_constant" => c.spread.drive_time_constant = *f,
                other => {
                    eprintln!("--spread: unknown {other}");
                    std::process::exit(2);
                }
            }
        }
        c
    });
    let mut queue = Vec::new();
    for file in &files {
        let scenario = match Scenario::load(file) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(2);
            }
        };
        for mode in [Mode::Paper, Mode::Robust] {
            if only_mode.is_some_and(|m| m != mode) {
                continue;
            }
            let mut base = scenario.clone();
            base.controller.mode = Some(mode);
            if only_sample.is_none() {
                queue.push(Job {
                    scenario: base.clone(),
                    mode,
                    sample: None,
                });
            }
            if let Some(cfg) = &sweep {
                for k in 0..cfg.samples {
                    if only_sample.is_some_and(|o| o != k) {
                        continue;
                    }
                    let (s, _) = sample_scenario(&base, cfg, k);
                    queue.push(Job {
                        scenario: s,
                        mode,
                        sample: Some(k),
                    });
                }
            }
        }
    }
    let queue = Mutex::new(queue.into_iter().enumerate().collect::<Vec<_>>());
    let lines = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..jobs.max(1) {
            s.spawn(|| {
                loop {
                    let Some((i, job)) = queue.lock().expect("queue").pop() else {
                        break;
                    };
                    let line = run(&job);
                    println!("{line}");
                    lines.lock().expect("lines").push((i, line));
                }
            });
        }
    });
    let mut lines = lines.into_inner().expect("lines");
    lines.sort();
    let mut causes: BTreeMap<String, usize> = BTreeMap::new();
    println!("\n# sorted");
    for (_, line) in &lines {
        println!("{line}");
        let cause = line.split(" | ").nth(4).unwrap_or("").to_string();
        *causes.entry(cause).or_default() += 1;
    }
    println!("\n# stop causes");
    for (cause, n) in causes {
        println!("{n:5}  {cause}");
    }
}

fn run(job: &Job) -> String {
    let mode = match job.mode {
        Mode::Paper => "paper",
        Mode::Robust => "robust",
    };
    let sample = job
        .sample
        .map_or("nominal".to_string(), |k| format!("s{k}"));
    let head = format!("{} | {mode} | {sample}", job.scenario.name);
    let options = RunOptions {
        adjust_supervisor: Some(adjust),
        ..RunOptions::default()
    };
    match dry_run(&job.scenario, &options) {
        Err(e) => format!("{head} | error | {e}"),
        Ok(r) => {
            if let Ok(dir) = std::env::var("SUPERVISED_RUNS_CSV") {
                let path =
                    PathBuf::from(dir).join(format!("{}-{mode}-{sample}.csv", job.scenario.name));
                let _ = taut_runtime::runner::write_csv(&r, &path);
                let _ =
                    taut_runtime::runner::write_trace_csv(&r, &path.with_extension("trace.csv"));
            }
            let cause = r
                .stop_cause
                .map_or("-".to_string(), |c| format!("{:?}", c.cause.check()));
            let err = |name: &str| r.sim.metrics.error(name).map_or(f64::NAN, |e| e.max_abs);
            // The largest true tension over the whole log (the hold included).
            let peak = r
                .sim
                .log
                .tension
                .iter()
                .copied()
                .filter(|u| u.is_finite())
                .fold(0.0, f64::max);
            let when = r.stop_cause.map_or(String::new(), |c| {
                format!(" at {:.3} s", c.time_ns as f64 * 1e-9)
            });
            let reaction = job
                .scenario
                .faults
                .first()
                .and_then(|f| reaction::of(&r, f))
                .map_or(String::new(), |x| {
                    format!(
                        " | REACTION latency {} ms, logged {:?}, peak {:.1} N (cable {}), least {:.1} N, \
                         least in hold {:.1} N, drop {:.1} mm, excursion {:.1} mm, before {:.1} N",
                        x.latency.map_or("-".into(), |l| format!("{:.0}", l * 1e3)),
                        x.logged
                            .iter()
                            .map(|(c, t)| format!("{c:?}@{:.0}", (t - x.start) * 1e3))
                            .collect::<Vec<_>>(),
                        x.peak_tension.0,
                        x.peak_tension.1 + 1,
                        x.least_tension.0,
                        x.least_tension_in_hold,
                        x.drop * 1e3,
                        x.excursion * 1e3,
                        x.peak_before
                    )
                });
            let p = &r.plausibility;
            format!(
                "{head} | {:?} | {cause}{when} | X {:.2} Z {:.2} | metrics max {:.1} N, log max {peak:.1} N \
                 | len {:.3} mm, drift {:.3} mm, enc {:.3} mm, wrench {:.1} / jump {:.1} N / moment {:.2} N m / at enable {:.1} N, step {:.1} N, stuck {}, drive {:.4} m/s, \
                 track {:.1} mm {:.2} deg, box {:.0} mm, angle {:.2} deg, infeasible {}, command {:.3} m/s",
                r.ending,
                err("x"),
                err("z"),
                r.sim.metrics.force_max,
                p.length_residual * 1e3,
                p.length_drift * 1e3,
                p.encoder_error * 1e3,
                p.wrench_force,
                p.wrench_jump,
                p.wrench_moment,
                p.wrench_at_enable,
                p.force_step,
                p.stuck_run,
                p.drive_error,
                p.position_error * 1e3,
                p.angle_error.to_degrees(),
                p.workspace_excess * 1e3,
                p.angle.to_degrees(),
                p.infeasible_run,
                p.command_departure,
            ) + &reaction
        }
    }
}
