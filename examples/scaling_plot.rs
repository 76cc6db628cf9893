//! Draws docs/img/scaling.svg from the `scaling` group of `cargo bench --bench controller`:
//! median time of the redistribution solver and of `Controller::step` against the number
//! of cables, planar and spatial robots. Also prints the results as a Markdown table.
//!
//! ```text
//! cargo bench --bench controller -- scaling
//! cargo run --release --example scaling_plot
//! ```
//!
//! Reads criterion's `target/criterion/scaling/<solver|solver-cold|step>/<robot>/new/
//! estimates.json` (median point estimate, ns) and the robot's description in `robots/`
//! for m, n and the degrees of freedom.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// One robot's results.
struct Row {
    name: String,
    planar: bool,
    m: usize,
    r: usize,
    /// Median times (ns): solver as the controller runs it, solver cold (r ≥ 2), step.
    solver: f64,
    solver_cold: Option<f64>,
    step: f64,
}

/// The median point estimate (ns) of one benchmark, if it was run.
fn median(root: &Path, function: &str, robot: &str) -> Result<Option<f64>, String> {
    let path = root
        .join("target/criterion/scaling")
        .join(function)
        .join(robot)
        .join("new/estimates.json");
    if !path.exists() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let json: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    json["median"]["point_estimate"]
        .as_f64()
        .map(Some)
        .ok_or_else(|| format!("{}: no median.point_estimate", path.display()))
}

fn rows(root: &Path) -> Result<Vec<Row>, String> {
    let dir = root.join("target/criterion/scaling/step");
    let entries = std::fs::read_dir(&dir).map_err(|e| {
        format!(
            "{}: {e} (run `cargo bench --bench controller -- scaling` first)",
            dir.display()
        )
    })?;
    let mut names: Vec<String> = entries
        .filter_map(|e| e.ok())
        .filter(|e| e.path().join("new/estimates.json").exists())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let mut rows = Vec::new();
    for name in names {
        let description: PathBuf = root.join(format!("robots/{name}.toml"));
        let Ok(robot) = taut_model::load(&description) else {
            eprintln!("skipping {name}: no description {}", description.display());
            continue;
        };
        let (Some(solver), Some(step)) =
            (median(root, "solver", &name)?, median(root, "step", &name)?)
        else {
            continue;
        };
        rows.push(Row {
            planar: robot.n() == 3,
            m: robot.m(),
            r: robot.redundancy(),
            solver,
            solver_cold: median(root, "solver-cold", &name)?,
            step,
            name,
        });
    }
    rows.sort_by_key(|r| (!r.planar, r.m, r.name.clone()));
    Ok(rows)
}

fn time(ns: f64) -> String {
    if ns >= 1000.0 {
        format!("{:.2} µs", ns / 1000.0)
    } else {
        format!("{ns:.0} ns")
    }
}

fn table(rows: &[Row]) {
    println!("| robot | dof | m | r | solver | solver, cold start | Controller::step |");
    println!("|---|---|---|---|---|---|---|");
    for r in rows {
        let (kind, cold) = if r.r == 1 {
            ("closed form", "(no warm start)".to_string())
        } else {
            ("active set, warm", r.solver_cold.map_or("–".into(), time))
        };
        println!(
            "| {} | {} | {} | {} | {} ({kind}) | {cold} | {} |",
            r.name,
            if r.planar { "planar-xz" } else { "spatial" },
            r.m,
            r.r,
            time(r.solver),
            time(r.step)
        );
    }
}

fn plot(rows: &[Row], path: &Path) -> Result<(), Box<dyn std::error::Error>> {
    let lo = rows
        .iter()
        .flat_map(|r| [r.solver, r.step])
        .fold(f64::MAX, f64::min);
    let hi = rows
        .iter()
        .flat_map(|r| [r.solver, r.step, r.solver_cold.unwrap_or(0.0)])
        .fold(0.0, f64::max);
    let root = SVGBackend::new(path, (820, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Redistribution solver and Controller::step, median per call",
            ("sans-serif", 18),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(3.5f64..13.5f64, (lo / 1.6..hi * 1.6).log_scale())?;
    chart
        .configure_mesh()
        .x_desc("cables m")
        .y_desc("time [ns]")
        .x_labels(10)
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&|y| format!("{y:.0}"))
        .draw()?;

    let planar_colour = RGBColor(40, 80, 160);
    let spatial_colour = RGBColor(200, 80, 30);
    for (planar, colour) in [(true, planar_colour), (false, spatial_colour)] {
        let kind = if planar { "planar" } else { "spatial" };
        let selected: Vec<&Row> = rows.iter().filter(|r| r.planar == planar).collect();
        // Several robots with the same m (the two paper configurations): one point each,
        // the line through the mean.
        let mut line: Vec<(f64, f64, f64)> = Vec::new();
        for r in &selected {
            match line.last_mut() {
                Some(last) if last.0 == r.m as f64 => {
                    last.1 = 0.5 * (last.1 + r.step);
                    last.2 = 0.5 * (last.2 + r.solver);
                }
                _ => line.push((r.m as f64, r.step, r.solver)),
            }
        }
        chart
            .draw_series(LineSeries::new(
                line.iter().map(|p| (p.0, p.1)),
                colour.stroke_width(2),
            ))?
            .label(format!("{kind}: Controller::step"))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
        chart.draw_series(
            selected
                .iter()
                .map(|r| Circle::new((r.m as f64, r.step), 4, colour.filled())),
        )?;
        chart
            .draw_series(LineSeries::new(
                line.iter().map(|p| (p.0, p.2)),
                colour.mix(0.6).stroke_width(1),
            ))?
            .label(format!(
                "{kind}: solver (closed form r = 1, warm active set r ≥ 2)"
            ))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.mix(0.6)));
        chart.draw_series(
            selected
                .iter()
                .map(|r| TriangleMarker::new((r.m as f64, r.solver), 5, colour.mix(0.6).filled())),
        )?;
        chart
            .draw_series(selected.iter().filter_map(|r| {
                r.solver_cold
                    .map(|t| Cross::new((r.m as f64, t), 5, colour.stroke_width(1)))
            }))?
            .label(format!("{kind}: solver, cold start (r ≥ 2)"))
            .legend(move |(x, y)| Cross::new((x + 10, y), 5, colour.stroke_width(1)));
        // Robot names at the step points: planar below and right, spatial above and left
        // (the lines rise to the right). The second paper configuration sits on the first.
        let labelled = selected.iter().filter(|r| r.name != "paper-config2");
        chart.draw_series(labelled.map(|r| {
            let (x, y, anchor) = if planar {
                (
                    r.m as f64 + 0.08,
                    r.step / 1.08,
                    Pos::new(HPos::Left, VPos::Top),
                )
            } else {
                (
                    r.m as f64 - 0.08,
                    r.step * 1.08,
                    Pos::new(HPos::Right, VPos::Bottom),
                )
            };
            let font = ("sans-serif", 12).into_font().color(&colour).pos(anchor);
            Text::new(format!("{} (r = {})", r.name, r.r), (x, y), font)
        }))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

fn main() -> ExitCode {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let rows = match rows(root) {
        Ok(rows) if !rows.is_empty() => rows,
        Ok(_) => {
            eprintln!("no scaling results under target/criterion/scaling");
            return ExitCode::FAILURE;
        }
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::FAILURE;
        }
    };
    table(&rows);
    let out = root.join("docs/img/scaling.svg");
    if let Err(e) = plot(&rows, &out) {
        eprintln!("{}: {e}", out.display());
        return ExitCode::FAILURE;
    }
    eprintln!("wrote {}", out.display());
    ExitCode::SUCCESS
}
