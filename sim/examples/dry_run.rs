//! The runner over the simulated plant: the same loop, supervisor and enable sequence as
//! on the robot, on a simulated clock, no network.
//!
//! ```sh
//! cargo run --release -p taut-sim --example dry_run [scenarios/<name>.toml] [duration_s]
//! ```
//!
//! Prints the supervisor's phases, the metrics (as `taut sim`) and the fault log, and
//! writes `out/<scenario>-dry-run.csv` (taut sim's columns). `taut run --dry-run` is the
//! same with tables, plots and the supervisor telemetry.

use std::path::PathBuf;
use std::process::ExitCode;
use taut_runtime::runner::{self, RunOptions};
use taut_sim::Scenario;

fn main() -> ExitCode {
    // The compiled controllers, as the `taut` binary installs them.
    taut_runtime::controllers::set_compiled(taut_runtime::controllers::Compiled {
        source_hash: taut_generated::source_hash,
        controller: taut_generated::controller,
    });
    let mut args = std::env::args().skip(1);
    let path = args.next().map_or_else(
        || PathBuf::from("scenarios/config1-circle-s1.toml"),
        PathBuf::from,
    );
    let duration = args.next().and_then(|d| d.parse::<f64>().ok());
    let scenario = match Scenario::load(&path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let options = RunOptions {
        duration,
        ..RunOptions::default()
    };
    let result = match taut_sim::dry_run::dry_run(&scenario, &options) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    println!(
        "{}: {} cycles, drives enabled at t = {:?} s, ended: {:?}, supervisor {:?}",
        result.sim.scenario,
        result.sim.log.len(),
        result.trajectory_start,
        result.ending,
        result.final_state
    );
    for e in &result.sim.metrics.errors {
        println!(
            "  {:>5}: max {:.3} {}, RMSE {:.3} {}",
            e.coordinate, e.max_abs, e.unit, e.rmse, e.unit
        );
    }
    println!(
        "  true tension {:.2}–{:.2} N",
        result.sim.metrics.force_min, result.sim.metrics.force_max
    );
    for f in &result.faults {
        println!("  fault at {:.4} s: {:?}", f.time_ns as f64 * 1e-9, f.cause);
    }
    println!(
        "  compute per cycle: mean {:.1} µs, max {:.1} µs (wall clock; the supervisor saw simulated time)",
        result.compute.mean_ns() * 1e-3,
        result.compute.max_ns as f64 * 1e-3
    );
    let out = PathBuf::from("out");
    if std::fs::create_dir_all(&out).is_ok() {
        let csv = out.join(format!("{}-dry-run.csv", result.sim.scenario));
        match runner::write_csv(&result, &csv) {
            Ok(()) => println!("  log: {}", csv.display()),
            Err(e) => eprintln!("error: {e}"),
        }
    }
    ExitCode::SUCCESS
}
