//! `taut run`: the real-time loop on the robot over EtherCAT, or `--dry-run` over the
//! simulated plant — the same runner, controller and safety supervisor either way.
//!
//! ```text
//! taut run <robot-or-scenario> [--trajectory <scenario.toml|waypoints.csv>]
//!          [--iface <name>] [--hardware <file>] [--dry-run] [--out DIR] [--duration S]
//! ```
//!
//! The first argument is a robot name (`paper-config1` → `robots/paper-config1.toml`), a
//! robot description file, or a scenario file (which names its robot and trajectory).
//! `--trajectory` gives the trajectory: a scenario file (its robot must be the same) or a
//! waypoint CSV (`t` and some of `x, y, z, alpha, beta, gamma`; `--length-unit`,
//! `--angle-unit`), which then runs with the description's limits, the default plant
//! and sensing, for the waypoints' duration plus 1 s unless `--duration` says otherwise.
//!
//! Hardware: `robots/hardware/<robot>.hardware.toml` (or `--hardware`), the interface from
//! `--iface` or the hardware file; the raw socket needs `CAP_NET_RAW`. Written to `--out`
//! (default `out/`): `<name>-run.csv` (or `-dry-run.csv`; `taut sim`'s columns),
//! `…-supervisor.csv` (phase, working counter, cycle time, status/controlwords per cycle),
//! `…-faults.csv`, `…-summary.json` and the plots of `taut sim`.

use crate::sim::{RunSummary, render_tables};
use std::path::{Path, PathBuf};
use taut_runtime::ethercat::Hardware;
use taut_runtime::runner::{self, Ending, Phase, RunOptions, RunResult};
use taut_runtime::supervisor::JITTER_BIN_EDGES_NS;
use taut_sim::{Scenario, SimError};

/// Arguments of `taut run`.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// A robot name (robots/<name>.toml), a robot description file, or a scenario file.
    pub target: String,
    /// The trajectory: a scenario file (.toml) or a waypoint CSV (.csv). Optional when the
    /// first argument is a scenario.
    #[arg(long)]
    pub trajectory: Option<PathBuf>,
    /// Network interface of the EtherCAT segment (default: the hardware file's).
    #[arg(long)]
    pub iface: Option<String>,
    /// The hardware file (default: robots/hardware/<robot>.hardware.toml).
    #[arg(long)]
    pub hardware: Option<PathBuf>,
    /// Run against the simulated plant instead of the robot (no network, simulated clock).
    #[arg(long)]
    pub dry_run: bool,
    /// Folder for the CSV logs, plots and the JSON summary.
    #[arg(long, default_value_os_t = crate::default_out_dir())]
    pub out: PathBuf,
    /// Trajectory time to run (s; default: the scenario's duration).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Length unit of a waypoint CSV: m or mm.
    #[arg(long, default_value = "m")]
    pub length_unit: String,
    /// Angle unit of a waypoint CSV: rad or deg.
    #[arg(long, default_value = "rad")]
    pub angle_unit: String,
    /// Skip the plots.
    #[arg(long)]
    pub no_plots: bool,
}

/// What can go wrong in `taut run`.
#[derive(Debug, thiserror::Error)]
pub enum RunCliError {
    /// The arguments do not make a run.
    #[error("{0}")]
    Usage(String),
    /// A file failed to load (the message names it).
    #[error("{0}")]
    Load(String),
    /// The run could not start (scenario, controller, bus).
    #[error("{0}")]
    Run(String),
    /// An output could not be written.
    #[error("cannot write {0}")]
    Write(String),
    /// The run ended on a fault or a backend failure (the summary was printed).
    #[error("{0}")]
    Stopped(String),
}

/// The robot description a target names, and whether the target is a scenario instead.
enum Target {
    Robot(PathBuf),
    Scenario(PathBuf),
}

fn is_scenario_file(path: &Path) -> Result<bool, RunCliError> {
    let text = taut_model::description::read_limited(
        path,
        taut_sim::scenario::MAX_SCENARIO_BYTES,
        "robot or scenario file",
    )
    .map_err(|e| RunCliError::Load(format!("{}:1:1: {e}", path.display())))?;
    let table: toml::Table = text
        .parse()
        .map_err(|e| RunCliError::Load(format!("{}: invalid TOML: {e}", path.display())))?;
    Ok(table.get("robot").is_some_and(|v| v.is_str()) && table.contains_key("trajectory"))
}

fn target(arg: &str) -> Result<Target, RunCliError> {
    let as_path = PathBuf::from(arg);
    let path = if as_path.extension().is_some_and(|e| e == "toml") || arg.contains('/') {
        as_path
    } else {
        PathBuf::from("robots").join(format!("{arg}.toml"))
    };
    if !path.is_file() {
        return Err(RunCliError::Usage(format!(
            "no robot or scenario `{arg}`: {} does not exist (give a robot name of robots/, \
             a description or a scenario file)",
            path.display()
        )));
    }
    if is_scenario_file(&path)? {
        Ok(Target::Scenario(path))
    } else {
        Ok(Target::Robot(path))
    }
}

/// The robot description a scenario file names (relative to the scenario).
fn scenario_robot_path(scenario: &Path) -> Option<PathBuf> {
    let text = taut_model::description::read_limited(
        scenario,
        taut_sim::scenario::MAX_SCENARIO_BYTES,
        "scenario",
    )
    .ok()?;
    let table: toml::Table = text.parse().ok()?;
    let robot = table.get("robot")?.as_str()?;
    Some(scenario.parent().unwrap_or(Path::new(".")).join(robot))
}

fn absolute(path: &Path) -> PathBuf {
    std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf())
}

/// `s` as a TOML basic string.
fn toml_string(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if c.is_control() => out.push_str(&format!("\\u{:04X}", u32::from(c))),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// A scenario around a waypoint CSV for the robot at `robot_path`.
fn csv_scenario(args: &RunArgs, robot_path: &Path, csv: &Path) -> Result<Scenario, RunCliError> {
    let quote = |p: &Path| toml_string(&absolute(p).display().to_string());
    let text = format!(
        "description = \"waypoints of {name}\"\nrobot = {robot}\nduration = 1.0\n\n\
         [trajectory]\nshape = \"waypoints\"\nfile = {file}\nlength_unit = {lu}\nangle_unit = {au}\n",
        name = csv.display().to_string().replace(['"', '\\'], "_"),
        robot = quote(robot_path),
        file = quote(csv),
        lu = toml_string(&args.length_unit),
        au = toml_string(&args.angle_unit),
    );
    let mut scenario = Scenario::from_str(&text, csv)
        .map_err(|e| RunCliError::Load(format!("--trajectory: {e}")))?;
    scenario.duration = scenario.trajectory.end_time() + 1.0;
    scenario
        .check_budget()
        .map_err(|e| RunCliError::Load(format!("--trajectory: {e}")))?;
    Ok(scenario)
}

/// The scenario to run and the robot description it is for.
fn resolve(args: &RunArgs) -> Result<(Scenario, PathBuf), RunCliError> {
    let load = |p: &Path| Scenario::load(p).map_err(|e| RunCliError::Load(e.to_string()));
    let (robot_path, from_target) = match target(&args.target)? {
        Target::Robot(p) => (p, None),
        Target::Scenario(s) => {
            let robot = scenario_robot_path(&s)
                .ok_or_else(|| RunCliError::Load(format!("{}: robot: not a path", s.display())))?;
            (robot, Some(s))
        }
    };
    let scenario = match (&args.trajectory, from_target) {
        (None, Some(s)) => load(&s)?,
        (None, None) => {
            return Err(RunCliError::Usage(format!(
                "`{}` is a robot: give the trajectory with --trajectory <scenario.toml|waypoints.csv>",
                args.target
            )));
        }
        (Some(t), _) => {
            if t.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv")) {
                csv_scenario(args, &robot_path, t)?
            } else {
                load(t)?
            }
        }
    };
    let robot = taut_model::load(&robot_path).map_err(|e| RunCliError::Load(e.to_string()))?;
    if robot.name != scenario.robot.name {
        return Err(RunCliError::Usage(format!(
            "the trajectory {} is for robot `{}`, not `{}` ({})",
            scenario.file.display(),
            scenario.robot.name,
            robot.name,
            robot_path.display()
        )));
    }
    Ok((scenario, robot_path))
}

/// Runs `taut run`.
pub fn run(args: &RunArgs) -> Result<(), RunCliError> {
    if let Some(d) = args.duration {
        if !(d.is_finite() && d > 0.0) {
            return Err(RunCliError::Usage(format!(
                "--duration {d}: must be a positive number of seconds"
            )));
        }
    }
    let (scenario, robot_path) = resolve(args)?;
    let options = RunOptions {
        duration: args.duration,
        ..RunOptions::default()
    };
    if args.dry_run && (args.iface.is_some() || args.hardware.is_some()) {
        eprintln!("note: --iface and --hardware are not used by a dry run (no network)");
    }
    if args.dry_run {
        crate::controller_notice(&scenario.robot);
    } else if let Some(refusal) = taut_runtime::controllers::hardware_refusal(&scenario.robot) {
        // Before the hardware file and the network: a stale controller never reaches a drive.
        return Err(RunCliError::Run(refusal.to_string()));
    }
    // A summary of an earlier run of the same name must not outlive this one's start.
    let stem = |suffix: &str| format!("{}-{suffix}", scenario.name);
    let stale = args.out.join(format!(
        "{}-summary.json",
        stem(if args.dry_run { "dry-run" } else { "run" })
    ));
    let _ = std::fs::remove_file(&stale);
    let (result, mode, suffix) = if args.dry_run {
        let r = taut_sim::dry_run::dry_run(&scenario, &options).map_err(run_error)?;
        (
            r,
            "dry run: simulated plant and clock, no network".to_string(),
            "dry-run",
        )
    } else {
        let hw_path = args
            .hardware
            .clone()
            .unwrap_or_else(|| Hardware::default_path(&robot_path));
        let hardware = Hardware::load(&hw_path, &scenario.robot)
            .map_err(|e| RunCliError::Load(e.to_string()))?;
        let iface = args
            .iface
            .clone()
            .or_else(|| hardware.interface.clone())
            .ok_or_else(|| {
                RunCliError::Usage(format!(
                    "no network interface: give --iface <name> or `interface` in {} (or \
                     --dry-run for the simulated plant)",
                    hw_path.display()
                ))
            })?;
        eprintln!(
            "taut run: {} on {iface} ({}); the body must be at home: the encoders are zeroed there",
            scenario.robot.name,
            hw_path.display()
        );
        // The trajectory checked against the wrench-feasible workspace before the motion
        // (the runtime's loop follows the plan it is given), then the run on the bus.
        let r = taut_sim::dry_run::check_trajectory(&scenario)
            .and_then(|()| {
                let overrides = scenario.controller_overrides();
                runner::run_on_interface(&iface, &hardware, scenario.plan(), &overrides, &options)
                    .map_err(SimError::from)
            })
            .map_err(|e| match run_error_kind(&e) {
                true => RunCliError::Load(e.to_string()),
                false => RunCliError::Run(bus_hint(&e, &iface)),
            })?;
        (r, format!("EtherCAT on {iface}, wall clock"), "run")
    };
    // The summary and the fault log reach the terminal whatever happens to the files:
    // on hardware they are the record of the run.
    let (written, write_error) = write_outputs(args, &result, suffix);
    print!("{}", summary(&result, &mode, &written));
    if let Some(e) = write_error {
        eprintln!(
            "error: cannot write {e}; the summary and the fault log above are the only record \
             of this run"
        );
        return Err(RunCliError::Write(e));
    }
    match &result.ending {
        Ending::Completed => Ok(()),
        Ending::Disabled => Err(RunCliError::Stopped(format!(
            "the supervisor stopped the run: {}",
            result
                .stop_cause
                .map_or_else(|| "no cause logged".to_string(), |r| describe(&result, &r))
        ))),
        Ending::NotEnabled => Err(RunCliError::Stopped(
            "the drives were not enabled in time (see the supervisor log)".to_string(),
        )),
        Ending::Io(e) => Err(RunCliError::Stopped(format!("the backend failed: {e}"))),
    }
}

/// A run that could not start: bad input (the scenario cannot run on this robot: exit 2)
/// or anything else.
fn run_error(e: SimError) -> RunCliError {
    if run_error_kind(&e) {
        RunCliError::Load(e.to_string())
    } else {
        RunCliError::Run(e.to_string())
    }
}

/// Whether a run error is about the input (scenario, trajectory, parameters, duration).
fn run_error_kind(e: &SimError) -> bool {
    use runner::RunError;
    matches!(
        e,
        SimError::Scenario(_)
            | SimError::Trajectory { .. }
            | SimError::Run(
                RunError::Params { .. }
                    | RunError::Duration(_)
                    | RunError::TooLong { .. }
                    | RunError::Limits { .. }
            )
    )
}

/// The error, with a hint where the bring-up timed out before any SubDevice answered.
fn bus_hint(e: &SimError, iface: &str) -> String {
    use taut_runtime::ethercat::BusError;
    match e {
        SimError::Run(runner::RunError::Bus(BusError::Ethercrab {
            stage: "INIT → PRE-OP",
            source: ethercrab_timeout,
        })) if ethercrab_timeout.to_string().contains("timeout") => format!(
            "{e} (no EtherCAT SubDevice answered on `{iface}`: is it the port the segment is \
             cabled to, is the segment powered, is the link up?)"
        ),
        _ => e.to_string(),
    }
}

/// Writes the run's files, each atomically (complete or absent), the JSON summary last
/// (it names exactly these files). Returns the files written and, if one could not be,
/// why (the files after it are not attempted).
fn write_outputs(args: &RunArgs, r: &RunResult, suffix: &str) -> (Vec<String>, Option<String>) {
    let mut written = Vec::new();
    let error = write_all(args, r, suffix, &mut written).err();
    (written, error)
}

fn write_all(
    args: &RunArgs,
    r: &RunResult,
    suffix: &str,
    written: &mut Vec<String>,
) -> Result<(), String> {
    let out = &args.out;
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let stem = format!("{}-{suffix}", r.sim.scenario);
    let csv = out.join(format!("{stem}.csv"));
    crate::atomic::write_with(&csv, |p| runner::write_csv(r, p))?;
    written.push(csv.display().to_string());
    let trace = out.join(format!("{stem}-supervisor.csv"));
    crate::atomic::write_with(&trace, |p| runner::write_trace_csv(r, p))?;
    written.push(trace.display().to_string());
    let faults = out.join(format!("{stem}-faults.csv"));
    crate::atomic::write_with(&faults, |p| runner::write_faults_csv(r, p))?;
    written.push(faults.display().to_string());
    if !args.no_plots {
        let mut renamed = r.sim.clone();
        renamed.scenario = stem.clone();
        if !r.has_truth {
            // No ground truth (hardware): plot the estimated pose and the load cells, and
            // say so in the files' names (the plots' legends say "true pose").
            renamed.scenario = format!("{stem}-estimated-pose");
            renamed.log.pose.clone_from(&renamed.log.estimated);
            renamed.log.tension.clone_from(&renamed.log.measured_force);
        }
        written.extend(crate::atomic::write_plots(&renamed, out)?);
    }
    let json = out.join(format!("{stem}-summary.json"));
    let mut files = written.clone();
    files.push(json.display().to_string());
    let text = serde_json::to_string_pretty(&summary_json(r, &files))
        .unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"));
    crate::atomic::write(&json, format!("{text}\n").as_bytes())
        .map_err(|e| format!("{}: {e}", json.display()))?;
    written.push(json.display().to_string());
    Ok(())
}

/// A fault record in words, with the run's cable names.
fn describe(r: &RunResult, record: &taut_runtime::supervisor::FaultRecord) -> String {
    runner::describe_fault(record, &r.sim.log.cables)
}

fn summary_json(r: &RunResult, written: &[String]) -> serde_json::Value {
    let s = &r.stats;
    serde_json::json!({
        "scenario": r.sim.scenario,
        "robot": r.sim.robot,
        "trajectory": r.sim.trajectory,
        "limits": r.sim.limits,
        "metrics": r.sim.metrics,
        "events": r.sim.events,
        "has_truth": r.has_truth,
        "trajectory_start_s": r.trajectory_start,
        "ending": runner::ending_text(&r.ending),
        "final_phase": r.final_phase.name(),
        "final_state": format!("{:?}", r.final_state),
        "stop_cause": r.stop_cause.map(|c| describe(r, &c)),
        "faults": r.faults.iter().map(|c| describe(r, c)).collect::<Vec<_>>(),
        "faults_dropped": r.faults_dropped,
        "cycles": r.sim.log.len(),
        "rows_dropped": r.rows_dropped,
        "supervisor_stats": {
            "reports": s.cycles,
            "missed": s.missed,
            "duration_min_ns": if s.cycles > 0 { s.min_duration_ns } else { 0 },
            "duration_max_ns": s.max_duration_ns,
            "duration_mean_ns": s.mean_duration_ns(),
            "overruns": s.overruns,
            "max_jitter_ns": s.max_jitter_ns,
            "jitter_bin_edges_ns": JITTER_BIN_EDGES_NS,
            "jitter_histogram": s.jitter_histogram,
        },
        "plausibility": r.plausibility,
        "compute_mean_ns": r.compute.mean_ns(),
        "compute_max_ns": r.compute.max_ns,
        "files": written,
    })
}

fn summary(r: &RunResult, mode: &str, written: &[String]) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "taut run {} — {} ({mode})",
        r.sim.robot, r.sim.scenario
    );
    let _ = writeln!(out, "trajectory: {}", r.sim.trajectory);
    match r.trajectory_start {
        Some(t) if r.final_phase == Phase::Ending => {
            let _ = writeln!(
                out,
                "supervisor: drives enabled (Running) at t = {t:.3} s; run {} (quick stop, \
                 disable voltage; speeds ramped to 0)",
                runner::ending_text(&r.ending),
            );
        }
        Some(t) => {
            let _ = writeln!(
                out,
                "supervisor: drives enabled (Running) at t = {t:.3} s; run {}; final state {:?}",
                runner::ending_text(&r.ending),
                r.final_state
            );
        }
        None => {
            let _ = writeln!(
                out,
                "supervisor: never Running; run {}; final phase {}, state {:?}",
                runner::ending_text(&r.ending),
                r.final_phase.name(),
                r.final_state
            );
        }
    }
    if let Some(t) = r.first_time_in(Phase::SafeHold) {
        let _ = writeln!(out, "safe hold from t = {t:.4} s");
    }
    let _ = writeln!(out);
    let summary = RunSummary {
        scenario: r.sim.scenario.clone(),
        mode: if r.sim.law == "compliant" {
            "robust"
        } else {
            "paper"
        }
        .to_string(),
        robot: r.sim.robot.clone(),
        trajectory: r.sim.trajectory.clone(),
        limits: r.sim.limits,
        metrics: r.sim.metrics.clone(),
        events: r.sim.events.clone(),
        paper: None,
        wall_time_s: 0.0,
        csv: String::new(),
        plots: Vec::new(),
        diverged: None,
        supervision: None,
    };
    let table = render_tables(std::slice::from_ref(&summary));
    // The table's footnote is about the paper's numbers, which a run does not show.
    for line in table.lines().filter(|l| l.starts_with('|')) {
        let _ = writeln!(out, "{line}");
    }
    if r.has_truth {
        let _ = writeln!(
            out,
            "\nErrors: true pose (simulated) − desired, from t = {:.3} s; forces: true tensions.",
            r.sim.metrics.from
        );
    } else {
        let _ = writeln!(
            out,
            "\nErrors: ESTIMATED pose (forward kinematics) − desired (no ground truth on \
             hardware), from t = {:.3} s; forces: load cells.",
            r.sim.metrics.from
        );
    }
    let _ = writeln!(out, "\nfaults ({}):", r.faults.len());
    if r.faults.is_empty() {
        let _ = writeln!(out, "  none");
    }
    for f in &r.faults {
        let _ = writeln!(out, "  {}", describe(r, f));
    }
    if r.faults_dropped > 0 {
        let _ = writeln!(out, "  ({} more not kept)", r.faults_dropped);
    }
    let s = &r.stats;
    let _ = writeln!(
        out,
        "\ncycles: {} logged ({} dropped), period {:.3} ms",
        r.sim.log.len(),
        r.rows_dropped,
        r.period * 1e3
    );
    let _ = writeln!(
        out,
        "supervisor stats: {} reports, {} missed, duration min/mean/max {:.1}/{:.1}/{:.1} µs, {} overruns, max jitter {:.1} µs",
        s.cycles,
        s.missed,
        if s.cycles > 0 {
            s.min_duration_ns as f64 * 1e-3
        } else {
            0.0
        },
        s.mean_duration_ns() * 1e-3,
        s.max_duration_ns as f64 * 1e-3,
        s.overruns,
        s.max_jitter_ns as f64 * 1e-3
    );
    // The plausibility signals' largest values while Running: the margins of this run
    // against the checks' bounds (docs/hardware-checklist.md, § 9), e.g. to confirm a
    // calibrated description's `[supervision] length_drift`.
    let p = &r.plausibility;
    let _ = writeln!(
        out,
        "plausibility (largest while Running): length residual {:.3} mm, length drift {:.3} mm, \
         encoder {:.3} mm, load-cell wrench {:.1} N (vs observer {:.1} N), force step {:.1} N, \
         drive {:.4} m/s, command {:.3} m/s",
        p.length_residual * 1e3,
        p.length_drift * 1e3,
        p.encoder_error * 1e3,
        p.wrench_force,
        p.wrench_jump,
        p.force_step,
        p.drive_error,
        p.command_departure
    );
    let _ = writeln!(
        out,
        "compute per cycle (wall clock): mean {:.1} µs, max {:.1} µs",
        r.compute.mean_ns() * 1e-3,
        r.compute.max_ns as f64 * 1e-3
    );
    if written.is_empty() {
        let _ = writeln!(out, "\nwritten: nothing");
    } else {
        let _ = writeln!(out, "\nwritten: {}", written.join(", "));
    }
    out
}
