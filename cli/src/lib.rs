//! # taut-cli
//!
//! The `taut` command line: `taut check` validates a robot description, summarises it and
//! maps its wrench-feasible workspace; `taut sim` runs closed-loop simulations; `taut run`
//! runs the real-time loop on the robot (EtherCAT) or, with `--dry-run`, on the simulated
//! plant; `taut calibrate` estimates moved anchors from a run's log.
//!
//! Everything but the compiled controllers: the `taut` binary (the workspace's root
//! package) is [`main`] with the generated registry installed
//! (`taut_runtime::controllers::set_compiled`), so an edit of one robot rebuilds that
//! robot's crate, the registry and a one-function binary, not this crate.

mod atomic;
mod calibrate;
mod check;
mod plot;
mod run;
mod sim;
mod sim_plot;
mod sweep;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// taut: from a cable-driven parallel robot description to a verified real-time controller.
#[derive(Parser, Debug)]
#[command(name = "taut", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Validate a robot description, print a summary and map its wrench-feasible workspace.
    Check(check::CheckArgs),
    /// Simulate scenarios in closed loop (default: Configuration 1's circle, the paper's
    /// four scenarios) and print the paper's tables, with CSV logs and plots.
    Sim(sim::SimArgs),
    /// Run the real-time loop with the safety supervisor on the robot over EtherCAT, or
    /// with --dry-run on the simulated plant; CSV telemetry with taut sim's columns.
    Run(run::RunArgs),
    /// Self-calibration after a reconfiguration: `plan` an excitation run, then estimate
    /// the moved anchors and encoder zero offsets from its log (docs/calibration.md).
    Calibrate(calibrate::CalibrateArgs),
}

/// Exit code for a description or scenario that is not valid, and for options out of
/// range (distinct from other failures, 1; clap's own usage errors are 2 as well).
const EXIT_DESCRIPTION: u8 = 2;

/// Prints `e` and returns the exit code: 2 for bad input, 1 for anything else.
fn fail(e: &dyn std::fmt::Display, input: bool) -> ExitCode {
    eprintln!("error: {e}");
    if input {
        ExitCode::from(EXIT_DESCRIPTION)
    } else {
        ExitCode::FAILURE
    }
}

/// The `taut` command: parses the arguments, runs the subcommand and returns its exit code
/// (0 success, 2 bad input, 1 anything else). Robots without a current compiled
/// controller (none installed, or stale) run interpreted from their description.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    // Robots without a current compiled controller run interpreted from their description.
    taut_runtime::controllers::set_program_builder(|robot| {
        taut_modelgen::interpreted::controller_program(robot).map_err(|e| e.to_string())
    });
    match cli.command {
        Command::Check(args) => match check::run(&args) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                let input = matches!(
                    e,
                    check::CheckError::Description(_) | check::CheckError::Usage(_)
                );
                fail(&e, input)
            }
        },
        Command::Sim(args) => match sim::run(&args) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                let input = matches!(e, sim::SimCliError::Input(_) | sim::SimCliError::Usage(_));
                fail(&e, input)
            }
        },
        Command::Calibrate(args) => match calibrate::run(&args) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(e.exit_code())
            }
        },
        Command::Run(args) => match run::run(&args) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                let input = matches!(e, run::RunCliError::Usage(_) | run::RunCliError::Load(_));
                fail(&e, input)
            }
        },
    }
}

/// Prints, once per robot and process, the notice that `robot` runs an interpreted
/// controller (nothing when its compiled controller is current).
pub(crate) fn controller_notice(robot: &taut_model::Robot) {
    static SEEN: std::sync::Mutex<Vec<(String, u64)>> = std::sync::Mutex::new(Vec::new());
    let Some(notice) = taut_runtime::controllers::notice(robot) else {
        return;
    };
    let key = (robot.name.clone(), robot.source_hash);
    let mut seen = SEEN.lock().unwrap_or_else(|e| e.into_inner());
    if !seen.contains(&key) {
        seen.push(key);
        eprintln!("{notice}");
    }
}

/// Default output folder for pictures, tables and logs.
pub(crate) fn default_out_dir() -> PathBuf {
    PathBuf::from("out")
}
