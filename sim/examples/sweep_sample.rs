//! One sample of the robustness sweep, alone: its perturbation, its metrics and verdict,
//! and its log as CSV (to look at a sample `taut sim --sweep` lost).
//!
//! ```sh
//! cargo run --release -p taut-sim --example sweep_sample -- SCENARIO.toml --sample K \
//!     [--seed S] [--offset D_MM] [--mode paper|robust] [--csv OUT.csv]
//! ```
//!
//! The sample is the same as the sweep's (`taut_sim::sweep::sample_scenario` with the same
//! seed, spread and index); `--mode` overrides the scenario's controller mode as the sweep's
//! robust-mode rows do.

use std::path::PathBuf;
use taut_core::control::Mode;
use taut_sim::scenario::Scenario;
use taut_sim::sweep::{SampleMetrics, SweepConfig, fall_or_fault, sample_scenario};

fn main() {
    // The compiled controllers, as the `taut` binary installs them.
    taut_runtime::controllers::set_compiled(taut_runtime::controllers::Compiled {
        source_hash: taut_generated::source_hash,
        controller: taut_generated::controller,
    });
    let mut file: Option<PathBuf> = None;
    let mut sample = 0usize;
    let mut seed = 1u64;
    let mut offset_mm = 2.0;
    let mut mode: Option<Mode> = None;
    let mut csv: Option<PathBuf> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().unwrap_or_default();
        match a.as_str() {
            "--sample" => sample = value().parse().unwrap_or(0),
            "--seed" => seed = value().parse().unwrap_or(1),
            "--offset" => offset_mm = value().parse().unwrap_or(2.0),
            "--mode" => {
                mode = match value().as_str() {
                    "paper" => Some(Mode::Paper),
                    "robust" => Some(Mode::Robust),
                    other => {
                        eprintln!("--mode: paper or robust, got {other:?}");
                        std::process::exit(2);
                    }
                }
            }
            "--csv" => csv = Some(PathBuf::from(value())),
            _ => file = Some(PathBuf::from(a)),
        }
    }
    let Some(file) = file else {
        eprintln!(
            "usage: sweep_sample SCENARIO.toml --sample K [--seed S] [--offset D_MM] [--mode paper|robust] [--csv OUT.csv]"
        );
        std::process::exit(2);
    };
    let mut scenario = match Scenario::load(&file) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    if mode.is_some() {
        scenario.controller.mode = mode;
    }
    let config = match SweepConfig::new((sample + 1) as i64, seed, offset_mm) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let (run, perturbation) = sample_scenario(&scenario, &config, sample);
    println!("{perturbation:#?}");
    match taut_sim::sim::run(&run) {
        Err(e) => {
            println!("error: {e}");
            std::process::exit(1);
        }
        Ok(result) => {
            let metrics = SampleMetrics::of(&result);
            for e in &metrics.errors {
                println!(
                    "{:>5}: max {:.3} {}, rmse {:.3}",
                    e.coordinate, e.max_abs, e.unit, e.rmse
                );
            }
            println!(
                "force max {:.1} N, slack cycles {}, infeasible cycles {}, fault cycles {}",
                metrics.force_max,
                metrics.slack_cycles,
                metrics.infeasible_cycles,
                metrics.fault_cycles
            );
            println!(
                "verdict: {}",
                fall_or_fault(&metrics).unwrap_or_else(|| "survived".into())
            );
            if let Some(path) = csv {
                if let Err(e) = taut_runtime::log::write_csv(&result.log, &path) {
                    eprintln!("{e}");
                    std::process::exit(1);
                }
                println!("log: {}", path.display());
            }
        }
    }
}
