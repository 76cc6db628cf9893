//! `taut sim --sweep N`: Monte-Carlo robustness sweep of plant model error (the sampling,
//! runs and statistics are `taut_sim::sweep`; this is the command line: parallel runs,
//! progress bar, table, JSON and plot).

use crate::sim::{SimArgs, SimCliError, bar, job_count, parallel_map};
use plotters::prelude::*;
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;
use taut_sim::Scenario;
use taut_sim::sweep::{
    FALL_LIMIT_MM, Quantiles, SampleOutcome, SweepConfig, SweepSummary, run_sample, summarize,
};

/// One scenario in the JSON report.
#[derive(Debug, Serialize)]
pub struct ScenarioSweep {
    /// Robot name.
    pub robot: String,
    /// (u_min, u_max), N.
    pub limits: (f64, f64),
    /// Survival and statistics.
    #[serde(flatten)]
    pub summary: SweepSummary,
    /// Every sample: perturbation, metrics or error, verdict.
    pub sample_outcomes: Vec<SampleOutcome>,
}

/// The JSON report of a sweep (`sweep-summary.json`).
#[derive(Debug, Serialize)]
pub struct SweepReport {
    /// Samples per scenario, seed and spreads.
    pub config: SweepConfig,
    /// The fall threshold (mm).
    pub fall_limit_mm: f64,
    /// Wall time of the whole sweep (s).
    pub wall_time_s: f64,
    /// Parallel runs.
    pub jobs: usize,
    /// Per scenario.
    pub scenarios: Vec<ScenarioSweep>,
}

/// Runs the sweep over `files`.
pub fn run(args: &SimArgs, files: &[PathBuf], config: &SweepConfig) -> Result<(), SimCliError> {
    let scenarios = files
        .iter()
        .map(|f| {
            Scenario::load(f).map_err(|e| SimCliError::Run {
                scenario: f.display().to_string(),
                message: e.to_string(),
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    for scenario in &scenarios {
        crate::controller_notice(&scenario.robot);
    }
    std::fs::create_dir_all(&args.out)
        .map_err(|e| SimCliError::Write(format!("{}: {e}", args.out.display())))?;
    let n = config.samples;
    let total = scenarios.len() * n;
    let jobs = job_count(args.jobs, total);
    let started = Instant::now();
    // Roughly 20 progress lines per sweep, plus one per sample that does not survive.
    let every = (total / 20).max(1);
    let outcomes = parallel_map(
        total,
        jobs,
        |i| run_sample(&scenarios[i / n], config, i % n),
        |k, i, outcome: &SampleOutcome, seconds| {
            let mut err = std::io::stderr().lock();
            if !outcome.survived {
                let _ = writeln!(
                    err,
                    "[{}] {k}/{total} {} sample {}: {} ({seconds:.1} s)",
                    bar(k, total),
                    scenarios[i / n].name,
                    outcome.index,
                    outcome.verdict.as_deref().unwrap_or("")
                );
            } else if k % every == 0 || k == total {
                let _ = writeln!(
                    err,
                    "[{}] {k}/{total} samples, {:.1} s",
                    bar(k, total),
                    started.elapsed().as_secs_f64()
                );
            }
        },
    );
    let wall = started.elapsed().as_secs_f64();
    let mut report = SweepReport {
        config: *config,
        fall_limit_mm: FALL_LIMIT_MM,
        wall_time_s: wall,
        jobs,
        scenarios: Vec::new(),
    };
    let mut outcomes = outcomes.into_iter();
    for scenario in &scenarios {
        let mine: Vec<SampleOutcome> = outcomes.by_ref().take(n).collect();
        report.scenarios.push(ScenarioSweep {
            robot: scenario.robot.name.clone(),
            limits: (scenario.limits.u_min, scenario.limits.u_max),
            summary: summarize(&scenario.name, &mine),
            sample_outcomes: mine,
        });
    }
    let json =
        serde_json::to_string_pretty(&report).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"));
    // The plot, then the summary last (each complete or absent: crate::atomic).
    let plot_path = args.out.join("sweep-max-errors.svg");
    if !args.no_plots {
        crate::atomic::write_with(&plot_path, |staged| plot(&report, staged))
            .map_err(|e| SimCliError::Write(format!("{}: {e}", plot_path.display())))?;
    }
    let json_path = args.out.join("sweep-summary.json");
    crate::atomic::write(&json_path, format!("{json}\n").as_bytes())
        .map_err(|e| SimCliError::Write(format!("{}: {e}", json_path.display())))?;
    if args.json {
        println!("{json}");
    } else {
        print!("{}", render_table(&report));
        println!(
            "{total} samples ({n} per scenario, seed {}, d = {} mm) in {wall:.1} s wall time on {jobs} threads; sweep-summary.json{} in {}",
            config.seed,
            config.spread.offset * 1e3,
            if args.no_plots {
                ""
            } else {
                ", sweep-max-errors.svg"
            },
            args.out.display()
        );
    }
    Ok(())
}

fn quantiles(q: &Quantiles) -> String {
    format!("{:.2} / {:.2} / {:.2}", q.p50, q.p95, q.max)
}

/// The sweep's markdown table: per scenario the survival, then p50 / p95 / max over the
/// samples of each coordinate's max |error| and RMSE and of the peak cable tension; then
/// the samples that did not survive (at most 10 per scenario; all are in the JSON).
pub fn render_table(report: &SweepReport) -> String {
    use std::fmt::Write as _;
    let mut columns: Vec<(String, String)> = Vec::new();
    for s in &report.scenarios {
        for e in &s.summary.errors {
            if !columns.iter().any(|(c, _)| *c == e.coordinate) {
                columns.push((e.coordinate.clone(), e.unit.clone()));
            }
        }
    }
    let label = |c: &str| match c {
        "beta" => "β".to_string(),
        "alpha" => "α".to_string(),
        "gamma" => "γ".to_string(),
        other => other.to_uppercase(),
    };
    let mut out = String::new();
    let mut header = "| scenario | u [N] | survived |".to_string();
    let mut rule = "|---|---|---|".to_string();
    for (c, unit) in &columns {
        let _ = write!(header, " {} max [{unit}] | {} RMSE |", label(c), label(c));
        rule.push_str("---|---|");
    }
    header.push_str(" peak force [N] |");
    rule.push_str("---|");
    let _ = writeln!(out, "{header}\n{rule}");
    for s in &report.scenarios {
        let m = &s.summary;
        let _ = write!(
            out,
            "| {} | [{}, {}] | {}/{} ({:.0} %) |",
            m.scenario,
            s.limits.0,
            s.limits.1,
            m.survived,
            m.samples,
            m.survival * 100.0
        );
        for (c, _) in &columns {
            match m.errors.iter().find(|e| e.coordinate == *c) {
                Some(e) => {
                    let _ = write!(out, " {} | {} |", quantiles(&e.max_abs), quantiles(&e.rmse));
                }
                None => out.push_str(" – | – |"),
            }
        }
        let _ = writeln!(out, " {} |", quantiles(&m.force_max));
    }
    let _ = writeln!(
        out,
        "\np50 / p95 / max over the samples that ran to the end; a sample survives without a \
         fall (|z error| < {FALL_LIMIT_MM} mm), fault cycles or a simulator error."
    );
    for s in &report.scenarios {
        let lost = &s.summary.casualties;
        if lost.is_empty() {
            continue;
        }
        let _ = writeln!(
            out,
            "\n{}: {} not surviving:",
            s.summary.scenario,
            lost.len()
        );
        for c in lost.iter().take(10) {
            let _ = writeln!(out, "- sample {} (seed {}): {}", c.index, c.seed, c.reason);
        }
        if lost.len() > 10 {
            let _ = writeln!(out, "- … {} more in sweep-summary.json", lost.len() - 10);
        }
    }
    out
}

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
];

/// The distribution of each coordinate's max |error| per scenario: one dot per sample
/// (log scale; red crosses for samples that did not survive), the fall limit as a line.
fn plot(report: &SweepReport, file: &Path) -> Result<(), Box<dyn std::error::Error>> {
    let mut coordinates: Vec<(String, String)> = Vec::new();
    for s in &report.scenarios {
        for e in &s.summary.errors {
            if !coordinates.iter().any(|(c, _)| *c == e.coordinate) {
                coordinates.push((e.coordinate.clone(), e.unit.clone()));
            }
        }
    }
    let floor = 1e-3;
    let mut points: Vec<(usize, f64, f64, bool)> = Vec::new(); // coordinate, x, value, survived
    let nc = coordinates.len().max(1) as f64;
    for (si, s) in report.scenarios.iter().enumerate() {
        for o in &s.sample_outcomes {
            let Ok(m) = &o.result else { continue };
            for e in &m.errors {
                let Some(c) = coordinates.iter().position(|(n, _)| *n == e.coordinate) else {
                    continue;
                };
                // Coordinates side by side within a scenario's slot, samples jittered.
                let jitter = ((o.index * 37 % 101) as f64 / 101.0 - 0.5) * 0.6 / nc;
                let x = si as f64 + (c as f64 + 0.5) / nc - 0.5 + jitter;
                points.push((c, x, e.max_abs.max(floor), o.survived));
            }
        }
    }
    let top = points
        .iter()
        .map(|p| p.2)
        .fold(FALL_LIMIT_MM * 2.0, f64::max)
        * 1.5;
    let bottom = points
        .iter()
        .map(|p| p.2)
        .fold(f64::INFINITY, f64::min)
        .min(0.1)
        * 0.7;
    let count = report.scenarios.len().max(1);
    let width = (220 * count as u32).clamp(700, 2400);
    let root = SVGBackend::new(file, (width, 520)).into_drawing_area();
    root.fill(&WHITE)?;
    let names: Vec<String> = report
        .scenarios
        .iter()
        .map(|s| s.summary.scenario.clone())
        .collect();
    let samples = report.config.samples;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "Robustness sweep: max |error| per sample ({samples} samples, d = {} mm, seed {})",
                report.config.spread.offset * 1e3,
                report.config.seed
            ),
            ("sans-serif", 16),
        )
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(-0.5..count as f64 - 0.5, (bottom..top).log_scale())?;
    chart
        .configure_mesh()
        .x_labels(count)
        .x_label_formatter(&|x| {
            let i = x.round();
            if (x - i).abs() < 0.05 && i >= 0.0 {
                names.get(i as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .y_desc("max |error| [mm or deg]")
        .draw()?;
    for (c, (name, unit)) in coordinates.iter().enumerate() {
        let color = COLORS[c % COLORS.len()];
        chart
            .draw_series(
                points
                    .iter()
                    .filter(|p| p.0 == c && p.3)
                    .map(|p| Circle::new((p.1, p.2), 2, color.filled())),
            )?
            .label(format!("{name} [{unit}]"))
            .legend(move |(x, y)| Circle::new((x + 7, y), 3, color.filled()));
    }
    let lost: Vec<&(usize, f64, f64, bool)> = points.iter().filter(|p| !p.3).collect();
    if !lost.is_empty() {
        chart
            .draw_series(lost.iter().map(|p| Cross::new((p.1, p.2), 3, RED)))?
            .label("not surviving")
            .legend(|(x, y)| Cross::new((x + 7, y), 3, RED));
    }
    chart
        .draw_series(LineSeries::new(
            [(-0.5, FALL_LIMIT_MM), (count as f64 - 0.5, FALL_LIMIT_MM)],
            RED.mix(0.5),
        ))?
        .label(format!("fall limit {FALL_LIMIT_MM} mm"))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], RED.mix(0.5)));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}
