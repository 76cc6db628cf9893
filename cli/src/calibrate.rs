//! `taut calibrate`: self-calibration after a reconfiguration (docs/calibration.md).
//!
//! - `taut calibrate plan ROBOT.toml [--free CABLES] [--expected-error MM] --out CALIB.toml`
//!   writes an excitation scenario (and its waypoint CSV beside it);
//! - `taut calibrate ROBOT.toml --log RUN.csv [--free CABLES] [--estimate-ea]
//!   [--write NEW.toml] [--json]` estimates the free anchors and the encoder zero offsets
//!   (and, with `--estimate-ea`, the cables' axial stiffness EA) from the run's raw sensors.

use clap::{Args, Subcommand};
use std::path::{Path, PathBuf};
use std::time::Instant;
use taut_calib::estimate::{Calibration, Frame, Options};
use taut_calib::plan::PlanOptions;
use taut_model::Robot;

/// Arguments of `taut calibrate`.
#[derive(Args, Debug)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct CalibrateArgs {
    #[command(subcommand)]
    pub command: Option<CalibrateCommand>,
    /// The robot description the run was made with (the old one).
    #[arg(required = true)]
    pub robot: Option<PathBuf>,
    /// The run's CSV log (`taut sim` or `taut run`), with the raw sensor columns.
    #[arg(long, required = true)]
    pub log: Option<PathBuf>,
    /// Cables whose anchors moved, by name, comma separated (default: every cable, the
    /// frame fixed by the convention of --frame).
    #[arg(long, value_delimiter = ',')]
    pub free: Vec<String>,
    /// How the frame is fixed when every anchor is free: `auto` (the anchors' centroid
    /// and, spatial robots, their mean bearing keep their described values) or `none`
    /// (refused: not identifiable).
    #[arg(long, default_value = "auto")]
    pub frame: String,
    /// Refuse when a parameter's 1σ exceeds this (mm; for EA: mm of stretch of the longest
    /// described home span at u_max).
    #[arg(long, default_value_t = 1.0)]
    pub max_sigma: f64,
    /// Also estimate the cables' axial stiffness EA (one for all cables); `--write` then
    /// writes `[cable_properties] axial_stiffness` too.
    #[arg(long)]
    pub estimate_ea: bool,
    /// Write the corrected description here (comments and layout kept) and print a diff.
    #[arg(long)]
    pub write: Option<PathBuf>,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
}

/// `taut calibrate plan`.
#[derive(Subcommand, Debug)]
pub enum CalibrateCommand {
    /// Write a calibration scenario: a slow tour of dwell poses observable for the free
    /// anchors and feasible under the expected anchor error.
    Plan(PlanArgs),
}

/// Arguments of `taut calibrate plan`.
#[derive(Args, Debug)]
pub struct PlanArgs {
    /// The robot description (the old one: where the anchors were).
    pub robot: PathBuf,
    /// Cables whose anchors moved, by name, comma separated (default: every cable).
    #[arg(long, value_delimiter = ',')]
    pub free: Vec<String>,
    /// Anchor error the tour must stay feasible under (mm).
    #[arg(long, default_value_t = 20.0)]
    pub expected_error: f64,
    /// Number of dwell poses, home included (default: 8 planar, 12 spatial).
    #[arg(long)]
    pub poses: Option<usize>,
    /// Seconds at rest at each pose.
    #[arg(long, default_value_t = 2.0)]
    pub dwell: f64,
    /// Lowest cable force of the run (N; default the description's u_min).
    #[arg(long)]
    pub u_min: Option<f64>,
    /// The scenario to write; the waypoints go beside it as `<stem>-waypoints.csv`.
    #[arg(long)]
    pub out: PathBuf,
}

/// What can go wrong.
#[derive(Debug, thiserror::Error)]
pub enum CalibrateError {
    /// The description does not load.
    #[error(transparent)]
    Description(#[from] taut_model::DescriptionError),
    /// The log cannot be used.
    #[error(transparent)]
    Log(#[from] taut_calib::LogError),
    /// The estimate is refused or failed.
    #[error(transparent)]
    Calib(#[from] taut_calib::CalibError),
    /// No plan.
    #[error(transparent)]
    Plan(#[from] taut_calib::PlanError),
    /// The corrected description cannot be written.
    #[error(transparent)]
    Write(#[from] taut_calib::write::WriteError),
    /// A bad argument.
    #[error("{0}")]
    Usage(String),
    /// A file.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
}

impl CalibrateError {
    /// Exit code: 2 a bad description or argument (as `taut sim`), 3 not identifiable,
    /// 1 otherwise (a bad log included).
    pub fn exit_code(&self) -> u8 {
        match self {
            CalibrateError::Description(_) | CalibrateError::Usage(_) => 2,
            CalibrateError::Calib(taut_calib::CalibError::NotIdentifiable { .. }) => 3,
            _ => 1,
        }
    }
}

fn free_cables(robot: &Robot, names: &[String]) -> Result<Vec<usize>, CalibrateError> {
    if names.is_empty() || names.iter().any(|n| n == "all") {
        return Ok((0..robot.m()).collect());
    }
    names
        .iter()
        .map(|name| {
            let name = name.trim();
            let name = name
                .strip_prefix('A')
                .filter(|_| !robot.cables.iter().any(|c| c.name == name))
                .unwrap_or(name);
            robot
                .cables
                .iter()
                .position(|c| c.name == name)
                .ok_or_else(|| {
                    CalibrateError::Usage(format!(
                        "--free: {} has no cable `{name}` (cables: {})",
                        robot.name,
                        robot
                            .cables
                            .iter()
                            .map(|c| c.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ))
                })
        })
        .collect()
}

/// Runs `taut calibrate`.
pub fn run(args: &CalibrateArgs) -> Result<(), CalibrateError> {
    if let Some(CalibrateCommand::Plan(plan)) = &args.command {
        return run_plan(plan);
    }
    let (Some(robot_path), Some(log_path)) = (&args.robot, &args.log) else {
        return Err(CalibrateError::Usage(
            "usage: taut calibrate ROBOT.toml --log RUN.csv (or taut calibrate plan …)".into(),
        ));
    };
    let started = Instant::now();
    let robot = taut_model::load(robot_path)?;
    let log = taut_calib::SensorLog::read(log_path, &robot)?;
    let frame = match args.frame.as_str() {
        "auto" => Frame::Auto,
        "none" => Frame::None,
        other => {
            return Err(CalibrateError::Usage(format!(
                "--frame: unknown convention `{other}` (expected auto or none)"
            )));
        }
    };
    if !(args.max_sigma.is_finite() && args.max_sigma > 0.0) {
        return Err(CalibrateError::Usage("--max-sigma must be positive".into()));
    }
    let options = Options {
        frame,
        max_sigma: args.max_sigma * 1e-3,
        estimate_ea: args.estimate_ea,
        ..Options::with_free(&robot, free_cables(&robot, &args.free)?)
    };
    let result = taut_calib::calibrate(&robot, &log, &options)?;
    let elapsed = started.elapsed().as_secs_f64();
    let written = match &args.write {
        Some(path) => {
            let text =
                std::fs::read_to_string(robot_path).map_err(|source| CalibrateError::Io {
                    path: robot_path.clone(),
                    source,
                })?;
            let mut new = taut_calib::write::corrected_description(&text, &result.anchors)?;
            if let Some(ea) = &result.ea {
                new = taut_calib::write::corrected_axial_stiffness(&new, ea.estimate)?;
            }
            // A description whose lengths the fit explains to 0.1 mm is a calibrated one:
            // the supervisor's length-drift check goes on (docs/hardware-checklist.md,
            // "Length drift"); a larger misfit is something the model lacks.
            if result.residual_max <= taut_calib::write::LENGTH_DRIFT_FIT {
                if let Some(with) = taut_calib::write::with_length_drift(
                    &new,
                    taut_calib::write::CALIBRATED_LENGTH_DRIFT,
                    result.residual_max,
                )? {
                    new = with;
                }
            } else {
                eprintln!(
                    "note: the length-drift check is not turned on: the encoder spans fitted \
                     only within {:.3} mm (more than {:.1} mm: an anchor, EA or load cell the \
                     estimate does not explain); docs/hardware-checklist.md, \"Length drift\"",
                    result.residual_max * 1e3,
                    taut_calib::write::LENGTH_DRIFT_FIT * 1e3
                );
            }
            crate::atomic::write(path, new.as_bytes()).map_err(|source| CalibrateError::Io {
                path: path.clone(),
                source,
            })?;
            Some(taut_calib::write::line_diff(
                &robot_path.display().to_string(),
                &path.display().to_string(),
                &text,
                &new,
            ))
        }
        None => None,
    };
    if args.json {
        println!("{}", json(&robot, &result, elapsed));
    } else {
        print_text(&robot, log_path, &result, elapsed);
        if let (Some(diff), Some(path)) = (&written, &args.write) {
            println!(
                "\nwrote {} (comments and layout kept):\n{diff}",
                path.display()
            );
        }
    }
    Ok(())
}

fn json(robot: &Robot, r: &Calibration, elapsed: f64) -> String {
    let anchors: Vec<serde_json::Value> = r
        .anchors
        .iter()
        .map(|a| {
            serde_json::json!({
                "cable": a.cable,
                "estimate": a.estimate,
                "sigma": a.sigma,
                "described": a.described,
                "unit": "m",
            })
        })
        .collect();
    let offsets: Vec<serde_json::Value> = r
        .encoder_offsets
        .iter()
        .map(|o| {
            serde_json::json!({
                "cable": o.cable,
                "estimate": o.estimate,
                "sigma": o.sigma,
                "unit": "m",
            })
        })
        .collect();
    let mut value = serde_json::json!({
        "robot": robot.name,
        "anchors": anchors,
        "encoder_offsets": offsets,
        "residual_rms": r.residual_rms,
        "residual_max": r.residual_max,
        "static_residual_rms": r.static_residual_rms,
        "singular_values": r.singular_values,
        "singular_value_unit": "parameters in mm",
        "parameters": r.parameters,
        "samples": r.samples,
        "dwells": r.dwells,
        "skipped": r.skipped,
        "correlation_factor": r.correlation_factor,
        "frame": r.frame,
        "evaluations": r.evaluations,
        "seconds": elapsed,
    });
    if let Some(ea) = &r.ea {
        value["ea"] = serde_json::json!({
            "estimate": ea.estimate,
            "sigma": ea.sigma,
            "described": ea.described,
            "unit": "N",
        });
    }
    serde_json::to_string_pretty(&value).unwrap_or_default()
}

fn mm3(v: [f64; 3]) -> String {
    format!(
        "({:9.3}, {:9.3}, {:9.3})",
        v[0] * 1e3,
        v[1] * 1e3,
        v[2] * 1e3
    )
}

fn print_text(robot: &Robot, log: &Path, r: &Calibration, elapsed: f64) {
    println!(
        "calibration of {} from {}: {} moving samples, {} dwells, {} skipped (slack), {:.2} s",
        robot.name,
        log.display(),
        r.samples,
        r.dwells,
        r.skipped,
        elapsed
    );
    println!("frame: {}", r.frame);
    println!(
        "\n{:<7} {:<33} {:<33} {:<27} moved (mm)",
        "anchor", "described (mm)", "estimate (mm)", "1σ (mm)"
    );
    for a in &r.anchors {
        let moved = [
            a.estimate[0] - a.described[0],
            a.estimate[1] - a.described[1],
            a.estimate[2] - a.described[2],
        ];
        println!(
            "A{:<6} {:<33} {:<33} ({:.3}, {:.3}, {:.3})   {}",
            a.cable,
            mm3(a.described),
            mm3(a.estimate),
            a.sigma[0] * 1e3,
            a.sigma[1] * 1e3,
            a.sigma[2] * 1e3,
            mm3(moved)
        );
    }
    println!("\nencoder zero offsets (zero − true span at zeroing), mm:");
    for o in &r.encoder_offsets {
        println!(
            "  cable {:<4} {:+9.3} ± {:.3}",
            o.cable,
            o.estimate * 1e3,
            o.sigma * 1e3
        );
    }
    if let Some(ea) = &r.ea {
        println!(
            "\naxial stiffness EA: {:.0} ± {:.0} N (described {:.0} N, {:+.2} %); 1σ of the \
             stretch of a {:.0} mm span at {:.0} N: {:.3} mm",
            ea.estimate,
            ea.sigma,
            ea.described,
            100.0 * (ea.estimate / ea.described - 1.0),
            ea.reference_length * 1e3,
            ea.reference_force,
            ea.stretch_sigma * 1e3
        );
    }
    println!(
        "\nresiduals: encoder spans rms {:.4} mm, max {:.4} mm; dwell statics rms {:.3} N",
        r.residual_rms * 1e3,
        r.residual_max * 1e3,
        r.static_residual_rms
    );
    println!(
        "observability: singular values (parameters in mm) {}",
        r.singular_values
            .iter()
            .map(|s| format!("{s:.3e}"))
            .collect::<Vec<_>>()
            .join(" ")
    );
    println!(
        "1σ is up to ×{:.2} the white-noise value: the residuals' correlation in time \
         (Newey–West over 2 s, ×{}; docs/calibration.md, \"Uncertainty\")",
        r.correlation_factor.sqrt(),
        taut_calib::estimate::SIGMA_FACTOR
    );
}

fn run_plan(args: &PlanArgs) -> Result<(), CalibrateError> {
    let started = Instant::now();
    let robot = taut_model::load(&args.robot)?;
    let free = free_cables(&robot, &args.free)?;
    let mut options = PlanOptions::new(&robot, free);
    if !(args.expected_error.is_finite() && args.expected_error >= 0.0) {
        return Err(CalibrateError::Usage(
            "--expected-error must be ≥ 0 mm".into(),
        ));
    }
    options.expected_error = args.expected_error * 1e-3;
    options.dwell = args.dwell;
    if let Some(p) = args.poses {
        options.poses = p;
    }
    if let Some(u) = args.u_min {
        if !(u.is_finite() && u >= 0.0 && u < robot.limits.u_max) {
            return Err(CalibrateError::Usage(format!(
                "--u-min must be in [0, u_max = {}) N",
                robot.limits.u_max
            )));
        }
        options.limits.u_min = u;
    }
    let plan = taut_calib::plan(&robot, &options)?;
    let stem = args.out.file_stem().map_or_else(
        || "calibration".to_string(),
        |s| s.to_string_lossy().into_owned(),
    );
    let dir = args
        .out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|source| CalibrateError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let waypoints_name = format!("{stem}-waypoints.csv");
    let waypoints_path = dir.join(&waypoints_name);
    let robot_rel = relative(&args.robot, dir);
    let csv = taut_calib::plan::waypoints_csv(&robot, &plan);
    crate::atomic::write(&waypoints_path, csv.as_bytes()).map_err(|source| CalibrateError::Io {
        path: waypoints_path.clone(),
        source,
    })?;
    let text = taut_calib::plan::scenario_toml(
        &robot,
        &args.robot.display().to_string(),
        &robot_rel,
        &waypoints_name,
        &plan,
        &options,
    );
    crate::atomic::write(&args.out, text.as_bytes()).map_err(|source| CalibrateError::Io {
        path: args.out.clone(),
        source,
    })?;
    println!(
        "planned {}: {} dwell poses of {} robustly feasible candidates ({} tried) under ±{} mm, \
         {:.1} s run; wrote {} and {} ({:.2} s)",
        robot.name,
        plan.poses.len(),
        plan.candidates.1,
        plan.candidates.0,
        args.expected_error,
        plan.duration,
        args.out.display(),
        waypoints_path.display(),
        started.elapsed().as_secs_f64()
    );
    for p in &plan.poses {
        let q = robot.coordinates(p);
        println!(
            "  pose {}",
            robot
                .dof
                .coordinate_names()
                .iter()
                .zip(&q)
                .enumerate()
                .map(|(k, (n, v))| if robot.dof.is_angle(k) {
                    format!("{n} = {:.2}°", v.to_degrees())
                } else {
                    format!("{n} = {:.1} mm", v * 1e3)
                })
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    println!(
        "singular values of the dwells' information (parameters in mm): {}",
        plan.singular_values
            .iter()
            .map(|s| format!("{s:.3e}"))
            .collect::<Vec<_>>()
            .join(" ")
    );
    Ok(())
}

/// `target` relative to `dir` (both as given, made absolute against the current folder).
fn relative(target: &Path, dir: &Path) -> String {
    let abs = |p: &Path| {
        let p = if p.is_absolute() {
            p.to_path_buf()
        } else {
            std::env::current_dir().unwrap_or_default().join(p)
        };
        let mut out = PathBuf::new();
        for c in p.components() {
            match c {
                std::path::Component::ParentDir => {
                    out.pop();
                }
                std::path::Component::CurDir => {}
                other => out.push(other),
            }
        }
        out
    };
    let (t, d) = (abs(target), abs(dir));
    let tc: Vec<_> = t.components().collect();
    let dc: Vec<_> = d.components().collect();
    let common = tc.iter().zip(&dc).take_while(|(a, b)| a == b).count();
    let mut out = PathBuf::new();
    for _ in common..dc.len() {
        out.push("..");
    }
    for c in &tc[common..] {
        out.push(c);
    }
    out.display().to_string()
}
