//! The runner on the real robot: the paper's EtherCAT segment (4 × EPOS4 in cyclic
//! synchronous velocity mode, EK1100 + 4 × EL3356) over ethercrab's raw-socket
//! transport, with the safety supervisor, on the wall clock at the controller's period.
//!
//! ```sh
//! cargo build --release -p taut-sim --example hardware
//! sudo setcap cap_net_raw,cap_net_admin=eip target/release/examples/hardware   # or run as root
//! target/release/examples/hardware <iface> [scenarios/<name>.toml] [duration_s]
//! ```
//!
//! **Needs the robot.** It opens `<iface>` with a raw socket (`CAP_NET_RAW`), brings the
//! segment described by `robots/hardware/<robot>.hardware.toml` to OP (identities, SDO
//! mapping and read-back, DC), zeroes the encoders **with the body at home**, enables the
//! drives and runs the scenario's trajectory, then brings the drives down and the segment
//! back to INIT. Go through `docs/hardware-checklist.md` first. Without a segment it stops
//! with a clear error (no permission, no such interface, no SubDevice answering, identity
//! mismatch). `taut run <robot> --iface <name> --trajectory …` does the same with tables,
//! plots and logs.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use taut_runtime::ethercat::Hardware;
use taut_runtime::runner::{self, RunOptions};
use taut_sim::Scenario;

fn main() -> ExitCode {
    // The compiled controllers, as the `taut` binary installs them.
    taut_runtime::controllers::set_compiled(taut_runtime::controllers::Compiled {
        source_hash: taut_generated::source_hash,
        controller: taut_generated::controller,
    });
    let mut args = std::env::args().skip(1);
    let Some(iface) = args.next() else {
        eprintln!("usage: hardware <iface> [scenario.toml] [duration_s]");
        return ExitCode::FAILURE;
    };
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
    let hw_path =
        Path::new("robots/hardware").join(format!("{}.hardware.toml", scenario.robot.name));
    let hardware = match Hardware::load(&hw_path, &scenario.robot) {
        Ok(h) => h,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let options = RunOptions {
        duration,
        ..RunOptions::default()
    };
    // The trajectory checked against the wrench-feasible workspace before any motion.
    if let Err(e) = taut_sim::dry_run::check_trajectory(&scenario) {
        eprintln!("error: {e}");
        return ExitCode::FAILURE;
    }
    let overrides = scenario.controller_overrides();
    let result =
        match runner::run_on_interface(&iface, &hardware, scenario.plan(), &overrides, &options) {
            Ok(r) => r,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        };
    println!(
        "{}: {} cycles, drives enabled at t = {:?} s, ended: {:?}",
        result.sim.scenario,
        result.sim.log.len(),
        result.trajectory_start,
        result.ending
    );
    // No ground truth on hardware: the errors are the estimate's (forward kinematics).
    for e in &result.sim.metrics.errors {
        println!(
            "  {:>5}: estimated max {:.3} {}, RMSE {:.3} {}",
            e.coordinate, e.max_abs, e.unit, e.rmse, e.unit
        );
    }
    for f in &result.faults {
        println!("  fault at {:.4} s: {:?}", f.time_ns as f64 * 1e-9, f.cause);
    }
    let s = &result.stats;
    println!(
        "  cycle: mean {:.1} µs, max {:.1} µs, {} overruns, max jitter {:.1} µs",
        s.mean_duration_ns() * 1e-3,
        s.max_duration_ns as f64 * 1e-3,
        s.overruns,
        s.max_jitter_ns as f64 * 1e-3
    );
    let out = PathBuf::from("out");
    if std::fs::create_dir_all(&out).is_ok() {
        let csv = out.join(format!("{}-run.csv", result.sim.scenario));
        match runner::write_csv(&result, &csv) {
            Ok(()) => println!("  log: {}", csv.display()),
            Err(e) => eprintln!("error: {e}"),
        }
    }
    ExitCode::SUCCESS
}
