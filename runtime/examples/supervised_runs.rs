//! The supervised loop (`taut run --dry-run`) over many runs: every given scenario in both
//! modes, nominal and with N robustness-sweep samples of plant model error
//! (`taut_runtime::sweep::sample_scenario`), counting what the supervisor stopped. Used to
//! judge a change of the supervisor by the closed loop: a check that trips in a nominal
//! run or in a d = 2 mm sample of a run that stays up is a false detection.
//!
//! ```sh
//! cargo run --release -p taut-runtime --example supervised_runs -- [--samples N] \
//!     [--seed S] [--jobs J] [scenario.toml …]
//! ```
//!
//! Default: the 16 scenarios of `scenarios/`, 0 samples. One line per run: scenario, mode,
//! sample, ending, stop cause, X / Z max error (mm), largest true tension (N); then the
//! count of runs per stop cause.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Mutex;
use taut_core::control::Mode;
use taut_runtime::runner::{RunOptions, dry_run};
use taut_runtime::scenario::Scenario;
use taut_runtime::sweep::{SweepConfig, sample_scenario};

struct Job {
    scenario: Scenario,
    mode: Mode,
    sample: Option<usize>,
}

fn main() {
    let mut samples = 0i64;
    let mut seed = 1u64;
    let mut jobs = 2usize;
    let mut files: Vec<PathBuf> = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--samples" => samples = args.next().and_then(|v| v.parse().ok()).unwrap_or(0),
            "--seed" => seed = args.next().and_then(|v| v.parse().ok()).unwrap_or(1),
            "--jobs" => jobs = args.next().and_then(|v| v.parse().ok()).unwrap_or(2),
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
    let sweep = (samples > 0).then(|| SweepConfig::new(samples, seed, 2.0).expect("sweep"));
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
            let mut base = scenario.clone();
            base.controller.mode = Some(mode);
            queue.push(Job {
                scenario: base.clone(),
                mode,
                sample: None,
            });
            if let Some(cfg) = &sweep {
                for k in 0..cfg.samples {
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
    match dry_run(&job.scenario, &RunOptions::default()) {
        Err(e) => format!("{head} | error | {e}"),
        Ok(r) => {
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
            format!(
                "{head} | {:?} | {cause}{when} | X {:.2} Z {:.2} | metrics max {:.1} N, log max {peak:.1} N",
                r.ending,
                err("x"),
                err("z"),
                r.sim.metrics.force_max,
            )
        }
    }
}
