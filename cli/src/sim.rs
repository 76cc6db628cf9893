//! `taut sim`: closed-loop simulations of scenario files, with the paper's tables and plots.

use serde::Serialize;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;
use taut_core::control::Mode;
use taut_sim::scenario::Scenario;
use taut_sim::{Events, Metrics, SimResult, write_csv};

/// Arguments of `taut sim`.
#[derive(clap::Args, Debug)]
pub struct SimArgs {
    /// Scenario files; default: Configuration 1's circle through the paper's four scenarios.
    pub scenarios: Vec<PathBuf>,
    /// Run every scenario in `scenarios/` (the 16 runs of both configurations and shapes).
    #[arg(long)]
    pub all: bool,
    /// Folder for CSV logs, plots and the JSON summary.
    #[arg(long, default_value_os_t = crate::default_out_dir())]
    pub out: PathBuf,
    /// Print the JSON summary on stdout instead of the tables.
    #[arg(long)]
    pub json: bool,
    /// Parallel runs (default: the number of cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Skip the plots (CSV and tables only).
    #[arg(long)]
    pub no_plots: bool,
    /// Robustness sweep: N Monte-Carlo samples of plant model error per scenario
    /// (anchors, attachments, mass, inertia, EA, load-cell gains, drive time constant,
    /// noise seed); prints survival and error percentiles, writes sweep-summary.json and
    /// sweep-max-errors.svg, no per-run logs.
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    pub sweep: Option<i64>,
    /// Sweep: half-width of the uniform anchor and attachment offsets, mm (default 2).
    #[arg(long, value_name = "MM", allow_negative_numbers = true)]
    pub sweep_d: Option<f64>,
    /// Sweep: the seed of the samples' perturbations (default 1).
    #[arg(long, value_name = "S")]
    pub seed: Option<u64>,
}

/// What can go wrong in `taut sim`.
#[derive(Debug, thiserror::Error)]
pub enum SimCliError {
    /// A scenario or the description it names is wrong (exit code 2): the message names
    /// file, line, column and field.
    #[error("{0}")]
    Input(String),
    /// Runs diverged (the body left the frame or a tension exploded): their rows say
    /// so; the exit code is 1.
    #[error("{0}")]
    Diverged(String),
    /// A scenario failed to load or run.
    #[error("{scenario}: {message}")]
    Run {
        /// The scenario file.
        scenario: String,
        /// Why.
        message: String,
    },
    /// An output could not be written.
    #[error("cannot write {0}")]
    Write(String),
    /// Runs failed (each was reported).
    #[error("{0} scenario(s) failed (above)")]
    Failed(usize),
    /// No scenario to run.
    #[error("no scenario files found ({0})")]
    Empty(String),
    /// Options that do not fit together or are out of range.
    #[error("{0}")]
    Usage(String),
}

/// One run in the summary (the log stays in the CSV file).
#[derive(Debug, Serialize)]
pub struct RunSummary {
    /// Scenario name.
    pub scenario: String,
    /// The controller's mode: `paper` or `robust`.
    pub mode: String,
    /// Robot name.
    pub robot: String,
    /// Trajectory, in words.
    pub trajectory: String,
    /// (u_min, u_max), N.
    pub limits: (f64, f64),
    /// Errors and forces.
    pub metrics: Metrics,
    /// Slack, saturation, infeasibility, fault counts.
    pub events: Events,
    /// The paper's numbers for the same case, if it has them.
    pub paper: Option<PaperRow>,
    /// Wall time of the run, s.
    pub wall_time_s: f64,
    /// The CSV log.
    pub csv: String,
    /// The plots of this run (none with `--no-plots`).
    #[serde(default)]
    pub plots: Vec<String>,
    /// `None` for a run whose numbers are results; `Some(why)` for one that diverged
    /// ([`divergence`]): the table prints the verdict instead of its numbers.
    pub diverged: Option<String>,
    /// What the safety supervisor did: a scenario with injected faults runs supervised.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub supervision: Option<taut_sim::Supervision>,
}

/// The paper's measured numbers for one scenario (Tables II–V), mm and degrees.
#[derive(Clone, Debug, Serialize)]
pub struct PaperRow {
    /// Max |x error|, mm.
    pub x_max: f64,
    /// x RMSE, mm.
    pub x_rmse: f64,
    /// Max |z error|, mm.
    pub z_max: f64,
    /// z RMSE, mm.
    pub z_rmse: f64,
    /// Max |β error|, degrees.
    pub beta_max: f64,
    /// β RMSE, degrees.
    pub beta_rmse: f64,
    /// Peak cable force, N (NaN where the paper does not say).
    pub force_max_n: f64,
}

const DEFAULT_SCENARIOS: [&str; 4] = [
    "config1-circle-s1.toml",
    "config1-circle-s2.toml",
    "config1-circle-s3.toml",
    "config1-circle-s4.toml",
];

/// The scenario folder: `scenarios/` of the working directory, or else the one of the
/// repository taut was built from (so `taut sim` works from any directory of a checkout).
fn scenario_dir() -> PathBuf {
    let local = PathBuf::from("scenarios");
    if local.is_dir() {
        return local;
    }
    // CARGO_MANIFEST_DIR is cli/; the repository is its parent.
    let repository = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    if repository.is_dir() {
        repository
    } else {
        local
    }
}

pub(crate) fn scenario_files(args: &SimArgs) -> Result<Vec<PathBuf>, SimCliError> {
    if args.all {
        let dir = &scenario_dir();
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(|e| SimCliError::Empty(format!("{}: {e}", dir.display())))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect();
        files.sort();
        if files.is_empty() {
            return Err(SimCliError::Empty(dir.display().to_string()));
        }
        Ok(files)
    } else if args.scenarios.is_empty() {
        let dir = scenario_dir();
        Ok(DEFAULT_SCENARIOS.iter().map(|f| dir.join(f)).collect())
    } else {
        Ok(args.scenarios.clone())
    }
}

/// The paper's tables, keyed by `configN-shape` → scenario index 0..4.
fn paper_tables() -> BTreeMap<String, Vec<PaperRow>> {
    let text = include_str!("../../docs/paper-tables.toml");
    let Ok(value) = text.parse::<toml::Table>() else {
        return BTreeMap::new();
    };
    let mut out = BTreeMap::new();
    for (config, shapes) in &value {
        let Some(shapes) = shapes.as_table() else {
            continue;
        };
        for (shape, table) in shapes {
            let get = |key: &str, i: usize| -> f64 {
                table
                    .get(key)
                    .and_then(|v| v.as_array())
                    .and_then(|a| a.get(i))
                    .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
                    .unwrap_or(f64::NAN)
            };
            let rows = (0..4)
                .map(|i| PaperRow {
                    x_max: get("x_max", i),
                    x_rmse: get("x_rmse", i),
                    z_max: get("z_max", i),
                    z_rmse: get("z_rmse", i),
                    beta_max: get("beta_max", i),
                    beta_rmse: get("beta_rmse", i),
                    force_max_n: get("force_max_n", i),
                })
                .collect();
            out.insert(format!("{config}-{shape}"), rows);
        }
    }
    out
}

/// `config1-circle-s2` → (`config1-circle`, 1).
fn paper_case(scenario: &str) -> Option<(String, usize)> {
    let (case, s) = scenario.rsplit_once("-s")?;
    let index: usize = s.parse().ok()?;
    (1..=4)
        .contains(&index)
        .then(|| (case.to_string(), index - 1))
}

/// A finished run with its mode, wall time (s) and divergence verdict, or why it failed;
/// `None` for a robust companion run that is not needed (the scenario already runs in the
/// robust mode).
type RunOutcome = Option<Result<(SimResult, Mode, f64, Option<String>), SimCliError>>;

/// How far (m) the true body may leave the workspace box before the run counts as
/// diverged: no cable robot's body gets there while it is controlled.
pub const DIVERGENCE_MARGIN_M: f64 = 0.5;

/// A true cable tension above this many times u_max counts as diverged: the cable (or
/// the winch) would have failed long before.
pub const DIVERGENCE_TENSION_FACTOR: f64 = 10.0;

/// Whether the run diverged, and where: the true pose left the workspace box (the
/// anchors' bounding box down to the floor, `Robot::workspace_box`) by more than
/// [`DIVERGENCE_MARGIN_M`], or a true tension passed [`DIVERGENCE_TENSION_FACTOR`] ×
/// u_max, or a value stopped being finite. `None` when its numbers are results.
pub fn divergence(robot: &taut_model::Robot, result: &SimResult) -> Option<String> {
    let log = &result.log;
    let (mut lo, mut hi) = robot.workspace_box();
    for k in 0..3 {
        lo[k] -= DIVERGENCE_MARGIN_M;
        hi[k] += DIVERGENCE_MARGIN_M;
    }
    let active = robot.dof.active();
    let limit = DIVERGENCE_TENSION_FACTOR * result.limits.1;
    for k in 0..log.len() {
        let t = log.time[k];
        for (c, (&axis, &v)) in active.iter().zip(log.pose_at(k)).enumerate() {
            let outside = if axis < 3 {
                !(v >= lo[axis] && v <= hi[axis])
            } else {
                !v.is_finite()
            };
            if outside {
                return Some(format!(
                    "diverged at t = {t:.3} s: the body left the frame ({} = {v:.3e})",
                    log.coordinates.get(c).map_or("?", String::as_str)
                ));
            }
        }
        if let Some((i, u)) = log
            .tension_at(k)
            .iter()
            .enumerate()
            .find(|(_, u)| u.abs().is_nan() || u.abs() > limit)
        {
            return Some(format!(
                "diverged at t = {t:.3} s: cable {} tension {u:.3e} N > {DIVERGENCE_TENSION_FACTOR} × u_max",
                log.cables.get(i).map_or("?", String::as_str)
            ));
        }
    }
    None
}

/// Output names, one per scenario file: the file stem, or, where two files share a stem
/// (`a/x.toml`, `b/x.toml`), the stem with as many parent folders as make it unique
/// (`a-x`, `b-x`); a `-<k>` suffix as a last resort. No two runs write the same file.
pub fn output_names(files: &[PathBuf]) -> Vec<String> {
    let parts: Vec<Vec<String>> = files
        .iter()
        .map(|f| {
            let mut p: Vec<String> = f
                .with_extension("")
                .components()
                .filter_map(|c| match c {
                    std::path::Component::Normal(s) => Some(s.to_string_lossy().into_owned()),
                    _ => None,
                })
                .collect();
            p.reverse(); // stem first, then its folders outwards
            p
        })
        .collect();
    let name = |i: usize, depth: usize| -> String {
        let p = &parts[i];
        let take = depth.min(p.len().saturating_sub(1)) + 1;
        let mut v: Vec<&str> = p[..take.min(p.len())].iter().map(String::as_str).collect();
        v.reverse();
        v.join("-")
    };
    let mut depth = vec![0usize; files.len()];
    for _ in 0..8 {
        let names: Vec<String> = (0..files.len()).map(|i| name(i, depth[i])).collect();
        let mut changed = false;
        for i in 0..files.len() {
            if names.iter().filter(|n| **n == names[i]).count() > 1 && depth[i] + 1 < parts[i].len()
            {
                depth[i] += 1;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    let mut names: Vec<String> = (0..files.len()).map(|i| name(i, depth[i])).collect();
    for i in 0..names.len() {
        let taken = |n: &String, names: &[String]| names[..i].contains(n);
        let mut k = 2;
        let base = names[i].clone();
        while taken(&names[i], &names) {
            names[i] = format!("{base}-{k}");
            k += 1;
        }
    }
    names
}

/// Runs scenario `file` as given (`robust_companion == false`), or, for a scenario whose
/// controller runs the paper mode, a second time in the robust mode.
fn run_one(file: &Path, robust_companion: bool) -> RunOutcome {
    let started = Instant::now();
    let failed = |message: String| SimCliError::Run {
        scenario: file.display().to_string(),
        message,
    };
    let mut scenario = match Scenario::load(file) {
        Ok(s) => s,
        // The error is reported once, by the run as given.
        Err(_) if robust_companion => return None,
        Err(e) => return Some(Err(SimCliError::Input(e.to_string()))),
    };
    crate::controller_notice(&scenario.robot);
    let mode = scenario
        .controller
        .mode
        .unwrap_or(match scenario.robot.control.mode {
            taut_model::Mode::Robust => Mode::Robust,
            taut_model::Mode::Paper => Mode::Paper,
        });
    let mode = if robust_companion {
        if mode == Mode::Robust {
            return None;
        }
        scenario.controller.mode = Some(Mode::Robust);
        Mode::Robust
    } else {
        mode
    };
    Some(
        taut_sim::run(&scenario)
            .map(|mut r| {
                if robust_companion {
                    r.scenario.push_str("-robust");
                }
                let diverged = divergence(&scenario.robot, &r);
                (r, mode, started.elapsed().as_secs_f64(), diverged)
            })
            .map_err(|e| {
                use taut_runtime::RunError;
                use taut_sim::SimError;
                match e {
                    // The scenario cannot run on this robot: an input error (exit 2).
                    SimError::Scenario(_)
                    | SimError::Trajectory { .. }
                    | SimError::Run(RunError::Params { .. } | RunError::Limits { .. }) => {
                        SimCliError::Input(format!("{}: {e}", file.display()))
                    }
                    e => failed(e.to_string()),
                }
            }),
    )
}

/// Runs `taut sim`.
pub fn run(args: &SimArgs) -> Result<(), SimCliError> {
    if let Some(samples) = args.sweep {
        let config = taut_sim::sweep::SweepConfig::new(
            samples,
            args.seed.unwrap_or(1),
            args.sweep_d.unwrap_or(2.0),
        )
        .map_err(|e| SimCliError::Usage(e.to_string()))?;
        return crate::sweep::run(args, &scenario_files(args)?, &config);
    }
    if args.sweep_d.is_some() || args.seed.is_some() {
        return Err(SimCliError::Usage(
            "--sweep-d and --seed need --sweep N".to_string(),
        ));
    }
    let files = scenario_files(args)?;
    let names = output_names(&files);
    std::fs::create_dir_all(&args.out)
        .map_err(|e| SimCliError::Write(format!("{}: {e}", args.out.display())))?;
    // A summary of an earlier run must not outlive this one's start: if this run is
    // interrupted, no summary lists files as complete. It is written again last.
    let json_path = args.out.join("sim-summary.json");
    match std::fs::remove_file(&json_path) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => return Err(SimCliError::Write(format!("{}: {e}", json_path.display()))),
    }
    let jobs = job_count(args.jobs, 2 * files.len());
    let started = Instant::now();
    // Every file as given, and in the robust mode where it runs the paper mode.
    let runs: Vec<(&PathBuf, bool)> = files.iter().flat_map(|f| [(f, false), (f, true)]).collect();
    let results = parallel_map(
        runs.len(),
        jobs,
        |i| {
            let (file, companion) = runs[i];
            run_one(file, companion)
        },
        |k, i, outcome, seconds| {
            let (file, companion) = runs[i];
            // No robust companion (the scenario runs the robust mode already, or it does
            // not load, which the run as given reports): nothing to show.
            let verdict = match outcome {
                Some(Ok(_)) => "done",
                Some(Err(_)) => "FAILED",
                None => return,
            };
            progress(k, runs.len(), file, companion, seconds, verdict);
        },
    );
    let wall = started.elapsed().as_secs_f64();
    let tables = paper_tables();
    let mut summaries = Vec::new();
    // A failed run does not hide the others: the table shows the runs that worked, then
    // each failure with its error, and the command exits non-zero.
    let mut failures = Vec::new();
    for (i, outcome) in results.into_iter().enumerate() {
        let Some(outcome) = outcome else { continue };
        let (mut result, mode, seconds, diverged) = match outcome {
            Ok(run) => run,
            Err(e) => {
                // A scenario that cannot run fails in both modes with the same error.
                if !failures
                    .iter()
                    .any(|f: &SimCliError| f.to_string() == e.to_string())
                {
                    failures.push(e);
                }
                continue;
            }
        };
        // The output name: unique among this run's files (scenarios of the same file
        // name in different folders write different files).
        let (file_index, companion) = (i / 2, i % 2 == 1);
        let paper_name = result.scenario.trim_end_matches("-robust").to_string();
        result.scenario = names[file_index].clone() + if companion { "-robust" } else { "" };
        let csv = args.out.join(format!("{}.csv", result.scenario));
        crate::atomic::write_with(&csv, |staged| write_csv(&result.log, staged))
            .map_err(SimCliError::Write)?;
        let plots = if args.no_plots {
            Vec::new()
        } else {
            crate::atomic::write_plots(&result, &args.out).map_err(SimCliError::Write)?
        };
        let paper = paper_case(&paper_name)
            .and_then(|(case, i)| tables.get(&case).and_then(|rows| rows.get(i).cloned()));
        summaries.push(RunSummary {
            scenario: result.scenario,
            mode: match mode {
                Mode::Robust => "robust",
                Mode::Paper => "paper",
            }
            .to_string(),
            robot: result.robot,
            trajectory: result.trajectory,
            limits: result.limits,
            metrics: result.metrics,
            events: result.events,
            paper,
            wall_time_s: seconds,
            csv: csv.display().to_string(),
            plots,
            diverged,
            supervision: result.supervision,
        });
    }
    let json = serde_json::to_string_pretty(&summaries)
        .unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"));
    // Last: it names exactly the files this run wrote, all complete.
    crate::atomic::write(&json_path, format!("{json}\n").as_bytes())
        .map_err(|e| SimCliError::Write(format!("{}: {e}", json_path.display())))?;
    if args.json {
        println!("{json}");
    } else if !summaries.is_empty() {
        print!("{}", render_tables(&summaries));
        print!("{}", render_supervision(&summaries));
        println!(
            "{} runs in {wall:.1} s wall time on {jobs} threads; logs, {}sim-summary.json in {}",
            summaries.len(),
            if args.no_plots { "" } else { "plots and " },
            args.out.display()
        );
    }
    for failure in &failures {
        eprintln!("error: {failure}");
    }
    let diverged: Vec<String> = summaries
        .iter()
        .filter_map(|r| {
            r.diverged
                .as_ref()
                .map(|d| format!("{} ({}): {d}", r.scenario, r.mode))
        })
        .collect();
    if failures.iter().any(|f| !matches!(f, SimCliError::Input(_))) {
        return Err(SimCliError::Failed(failures.len()));
    }
    if !failures.is_empty() {
        // Every failure is a scenario or description error: exit code 2.
        return Err(SimCliError::Input(format!(
            "{} scenario(s) could not run (above)",
            failures.len()
        )));
    }
    if !diverged.is_empty() {
        return Err(SimCliError::Diverged(format!(
            "{} of {} runs diverged (their numbers are not results):\n  {}",
            diverged.len(),
            summaries.len(),
            diverged.join("\n  ")
        )));
    }
    Ok(())
}

/// The supervisor's account of each supervised run (scenarios with injected faults):
/// the faults, the stop cause, the hold and the reaction's numbers. Empty without one.
pub fn render_supervision(runs: &[RunSummary]) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    for r in runs {
        let Some(s) = &r.supervision else { continue };
        let _ = writeln!(
            out,
            "\n{} ({}), supervised: {}",
            r.scenario, r.mode, s.ending
        );
        for f in &s.injected {
            let _ = writeln!(out, "  injected: {f}");
        }
        match &s.stop_cause {
            Some(c) => {
                let _ = writeln!(out, "  stop cause: {c}");
            }
            None => {
                let _ = writeln!(out, "  stop cause: none (no fault detected)");
            }
        }
        if let Some(x) = &s.reaction {
            let _ = writeln!(
                out,
                "  reaction: hold {} after the fault; true tension {:.1}–{:.1} N from the fault \
                 on (peak {:.1} N before it), the body fell {:.1} mm and moved {:.1} mm",
                x.latency
                    .map_or("never".to_string(), |l| format!("{:.0} ms", l * 1e3)),
                x.least_tension.0,
                x.peak_tension.0,
                x.peak_before,
                x.drop * 1e3,
                x.excursion * 1e3
            );
        }
        for f in s.faults.iter().skip(1) {
            let _ = writeln!(out, "  then: {f}");
        }
    }
    out
}

/// Runs `work(i)` for every i in `0..count` on `jobs` threads (work stealing: each thread
/// takes the next index), calls `report(k, i, &outcome, seconds)` as the k-th (1-based)
/// finishes, and returns the outcomes in index order. Shared by `taut sim` and
/// `taut sim --sweep`.
pub(crate) fn parallel_map<R: Send>(
    count: usize,
    jobs: usize,
    work: impl Fn(usize) -> R + Sync,
    report: impl Fn(usize, usize, &R, f64) + Sync,
) -> Vec<R> {
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<R>>> = Mutex::new((0..count).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..jobs.clamp(1, count.max(1)) {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= count {
                        break;
                    }
                    let t = Instant::now();
                    let outcome = work(i);
                    let k = done.fetch_add(1, Ordering::Relaxed) + 1;
                    report(k, i, &outcome, t.elapsed().as_secs_f64());
                    if let Ok(mut slots) = results.lock() {
                        slots[i] = Some(outcome);
                    }
                }
            });
        }
    });
    results
        .into_inner()
        .unwrap_or_default()
        .into_iter()
        .flatten()
        .collect()
}

/// The number of parallel runs: `--jobs`, else the number of cores, at most `runs`.
pub(crate) fn job_count(jobs: Option<usize>, runs: usize) -> usize {
    jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, runs.max(1))
}

/// The progress bar: `[####----] k/total`.
pub(crate) fn bar(k: usize, total: usize) -> String {
    let width = 24;
    let filled = (width * k / total.max(1)).min(width);
    "#".repeat(filled) + &"-".repeat(width - filled)
}

fn progress(k: usize, total: usize, file: &Path, robust: bool, seconds: f64, verdict: &str) {
    let bar = bar(k, total);
    let name = file
        .file_stem()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned())
        + if robust { " (robust)" } else { "" };
    let mut err = std::io::stderr().lock();
    let _ = writeln!(
        err,
        "[{bar}] {k}/{total} {name} {verdict} in {seconds:.1} s"
    );
}

fn cell(ours: f64, paper: Option<f64>) -> String {
    match paper {
        Some(p) if p.is_finite() => format!("{ours:.2} ({p:.2})"),
        _ => format!("{ours:.2}"),
    }
}

/// The table heading of coordinate `name` (`x` → `X`, `beta` → `β`).
fn coordinate_heading(name: &str) -> String {
    match name {
        "alpha" => "α".to_string(),
        "beta" => "β".to_string(),
        "gamma" => "γ".to_string(),
        other => other.to_uppercase(),
    }
}

/// The paper's (max, RMSE) of coordinate `name`, if it measured it.
fn paper_error(paper: Option<&PaperRow>, name: &str) -> (Option<f64>, Option<f64>) {
    match (paper, name) {
        (Some(p), "x") => (Some(p.x_max), Some(p.x_rmse)),
        (Some(p), "z") => (Some(p.z_max), Some(p.z_rmse)),
        (Some(p), "beta") => (Some(p.beta_max), Some(p.beta_rmse)),
        _ => (None, None),
    }
}

/// Markdown tables in the form of the paper's Tables II–V, ours with the paper's in
/// parentheses (where it has them), plus the force extremes and the event counts: one
/// table per set of coordinates (every coordinate of the robot's DoF: x, z, β for the
/// planar robots; x, y, z, α, β, γ for the spatial ones), in order of first appearance.
pub fn render_tables(runs: &[RunSummary]) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    let coordinates = |r: &RunSummary| -> Vec<(String, String)> {
        r.metrics
            .errors
            .iter()
            .map(|e| (e.coordinate.clone(), e.unit.clone()))
            .collect()
    };
    let mut groups: Vec<Vec<(String, String)>> = Vec::new();
    for r in runs {
        let c = coordinates(r);
        if !groups.contains(&c) {
            groups.push(c);
        }
    }
    for (g, group) in groups.iter().enumerate() {
        if g > 0 {
            out.push('\n');
        }
        let mut heading = String::from("| scenario | mode | u [N] |");
        let mut rule = String::from("|---|---|---|");
        for (name, unit) in group {
            let h = coordinate_heading(name);
            let unit = if unit == "deg" { "°" } else { unit.as_str() };
            let _ = write!(heading, " {h} max [{unit}] | {h} RMSE |");
            rule.push_str("---|---|");
        }
        let with_paper = runs
            .iter()
            .any(|r| coordinates(r) == *group && r.paper.is_some());
        heading.push_str(if with_paper {
            " force min–max [N] (paper max) | slack / infeasible / fault cycles |"
        } else {
            " force min–max [N] | slack / infeasible / fault cycles |"
        });
        rule.push_str("---|---|");
        let _ = writeln!(out, "{heading}");
        let _ = writeln!(out, "{rule}");
        for r in runs.iter().filter(|r| coordinates(r) == *group) {
            let p = r.paper.as_ref();
            let paper_force = p.map(|p| p.force_max_n).filter(|f| f.is_finite());
            let force = match paper_force {
                Some(f) => format!(
                    "{:.1}–{:.1} ({f:.1})",
                    r.metrics.force_min, r.metrics.force_max
                ),
                None => format!("{:.1}–{:.1}", r.metrics.force_min, r.metrics.force_max),
            };
            let mut row = format!(
                "| {} | {} | [{}, {}] |",
                r.scenario.trim_end_matches("-robust"),
                r.mode,
                r.limits.0,
                r.limits.1
            );
            if let Some(why) = &r.diverged {
                // A verdict, not numbers: a diverged run's errors and forces are not results.
                let _ = write!(row, " DIVERGED |");
                for _ in 1..2 * r.metrics.errors.len() {
                    row.push_str(" – |");
                }
                let _ = writeln!(
                    out,
                    "{row} {why} | {} / {} / {} |",
                    r.events.slack_cycles, r.events.infeasible_cycles, r.events.fault_cycles,
                );
                continue;
            }
            for e in &r.metrics.errors {
                let (max, rmse) = paper_error(p, &e.coordinate);
                let _ = write!(row, " {} | {} |", cell(e.max_abs, max), cell(e.rmse, rmse));
            }
            let _ = writeln!(
                out,
                "{row} {force} | {} / {} / {} |",
                r.events.slack_cycles, r.events.infeasible_cycles, r.events.fault_cycles,
            );
        }
    }
    let paper = runs.iter().any(|r| r.paper.is_some());
    let _ = writeln!(
        out,
        "\n{}Mode `paper`: the paper's law and gains as printed; `robust`: law C (designed \
         compliance, observer on the load cells, slack floor; scenarios/README.md).",
        if paper {
            "Ours, with the paper's hardware measurement in parentheses (Tables II–V). "
        } else {
            ""
        }
    );
    out
}
