//! Pictures of a simulated run, like the paper's Figs. 8–15: the desired and the actual
//! path, the errors and the pitch over time, and the cable forces over time (SVG).

use plotters::prelude::*;
use std::path::Path;
use taut_sim::SimResult;

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

fn index(result: &SimResult, name: &str) -> Option<usize> {
    result.log.coordinates.iter().position(|c| c == name)
}

fn column(values: &[f64], width: usize, k: usize) -> Vec<f64> {
    values.chunks(width).map(|row| row[k]).collect()
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        if v.is_finite() {
            (lo.min(v), hi.max(v))
        } else {
            (lo, hi)
        }
    });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(1e-9);
    (lo - pad, hi + pad)
}

/// Writes `<stem>-path.svg` (the x–z plane), for a robot that moves in y also
/// `<stem>-path-xy.svg`, then `<stem>-errors.svg` and `<stem>-forces.svg` into `dir`.
pub fn write_plots(result: &SimResult, dir: &Path) -> Result<Vec<String>, String> {
    let stem = &result.scenario;
    let mut written = Vec::new();
    let mut planes = vec![(("x", "z"), format!("{stem}-path.svg"))];
    if index(result, "y").is_some() {
        planes.push((("x", "y"), format!("{stem}-path-xy.svg")));
    }
    for (axes, name) in planes {
        let path = dir.join(name);
        path_plot(result, &path, axes).map_err(|e| format!("{}: {e}", path.display()))?;
        written.push(path.display().to_string());
    }
    let errors = dir.join(format!("{stem}-errors.svg"));
    error_plot(result, &errors).map_err(|e| format!("{}: {e}", errors.display()))?;
    written.push(errors.display().to_string());
    let forces = dir.join(format!("{stem}-forces.svg"));
    force_plot(result, &forces).map_err(|e| format!("{}: {e}", forces.display()))?;
    written.push(forces.display().to_string());
    Ok(written)
}

type PlotResult = Result<(), Box<dyn std::error::Error>>;

/// Desired and actual path in the plane of coordinates `axes` (horizontal, vertical), mm.
fn path_plot(result: &SimResult, file: &Path, axes: (&str, &str)) -> PlotResult {
    let log = &result.log;
    let n = log.coordinates.len();
    let (ix, iz) = (
        index(result, axes.0).unwrap_or(0),
        index(result, axes.1).unwrap_or(1),
    );
    let mm = |v: Vec<f64>| v.into_iter().map(|x| x * 1e3).collect::<Vec<_>>();
    let (dx, dz) = (
        mm(column(&log.desired, n, ix)),
        mm(column(&log.desired, n, iz)),
    );
    let (ax, az) = (mm(column(&log.pose, n, ix)), mm(column(&log.pose, n, iz)));
    let xr = range(dx.iter().chain(&ax).copied());
    let zr = range(dz.iter().chain(&az).copied());
    // Equal scales on both axes.
    let half = ((xr.1 - xr.0).max(zr.1 - zr.0)) / 2.0;
    let (cx, cz) = ((xr.0 + xr.1) / 2.0, (zr.0 + zr.1) / 2.0);
    let root = SVGBackend::new(file, (640, 640)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "{}: path in the {}–{} plane",
                result.scenario, axes.0, axes.1
            ),
            ("sans-serif", 16),
        )
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(cx - half..cx + half, cz - half..cz + half)?;
    chart
        .configure_mesh()
        .x_desc(format!("{} [mm]", axes.0))
        .y_desc(format!("{} [mm]", axes.1))
        .draw()?;
    chart
        .draw_series(LineSeries::new(
            dx.iter().copied().zip(dz.iter().copied()),
            BLACK.stroke_width(1),
        ))?
        .label("desired")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], BLACK));
    chart
        .draw_series(LineSeries::new(
            ax.iter().copied().zip(az.iter().copied()),
            COLORS[1].stroke_width(1),
        ))?
        .label("actual (true pose)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], COLORS[1]));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

/// Tracking errors (mm) and pitch (deg) over time.
fn error_plot(result: &SimResult, file: &Path) -> PlotResult {
    let log = &result.log;
    let n = log.coordinates.len();
    let t = &log.time;
    let root = SVGBackend::new(file, (900, 620)).into_drawing_area();
    root.fill(&WHITE)?;
    let (top, bottom) = root.split_vertically(310);
    let lengths: Vec<usize> = (0..n).filter(|&k| !log.angular[k]).collect();
    let errors: Vec<(String, Vec<f64>)> = lengths
        .iter()
        .map(|&k| {
            let e: Vec<f64> = log
                .pose
                .chunks(n)
                .zip(log.desired.chunks(n))
                .map(|(p, d)| (p[k] - d[k]) * 1e3)
                .collect();
            (format!("{} error", log.coordinates[k]), e)
        })
        .collect();
    let (t0, t1) = (
        t.first().copied().unwrap_or(0.0),
        t.last().copied().unwrap_or(1.0),
    );
    let er = range(errors.iter().flat_map(|(_, e)| e.iter().copied()));
    let mut chart = ChartBuilder::on(&top)
        .caption(
            format!("{}: tracking errors", result.scenario),
            ("sans-serif", 16),
        )
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .build_cartesian_2d(t0..t1, er.0..er.1)?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc("error [mm]")
        .draw()?;
    for (i, (name, e)) in errors.iter().enumerate() {
        let color = COLORS[i % COLORS.len()];
        chart
            .draw_series(LineSeries::new(
                t.iter().copied().zip(e.iter().copied()),
                color,
            ))?
            .label(name.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], color));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;

    let angles: Vec<usize> = (0..n).filter(|&k| log.angular[k]).collect();
    let deg = |v: &[f64], k: usize| {
        column(v, n, k)
            .into_iter()
            .map(f64::to_degrees)
            .collect::<Vec<_>>()
    };
    let series: Vec<(String, Vec<f64>)> = angles
        .iter()
        .flat_map(|&k| {
            [
                (format!("{} actual", log.coordinates[k]), deg(&log.pose, k)),
                (
                    format!("{} desired", log.coordinates[k]),
                    deg(&log.desired, k),
                ),
            ]
        })
        .collect();
    let ar = range(series.iter().flat_map(|(_, v)| v.iter().copied()));
    let mut chart = ChartBuilder::on(&bottom)
        .caption("Euler angles", ("sans-serif", 14))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .build_cartesian_2d(t0..t1, ar.0..ar.1)?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc("angle [deg]")
        .draw()?;
    for (i, (name, v)) in series.iter().enumerate() {
        let color = COLORS[(i + 2) % COLORS.len()];
        chart
            .draw_series(LineSeries::new(
                t.iter().copied().zip(v.iter().copied()),
                color,
            ))?
            .label(name.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], color));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

/// The true cable tensions over time with the limits.
fn force_plot(result: &SimResult, file: &Path) -> PlotResult {
    let log = &result.log;
    let m = log.cables.len();
    let t = &log.time;
    let (u_min, u_max) = result.limits;
    let (t0, t1) = (
        t.first().copied().unwrap_or(0.0),
        t.last().copied().unwrap_or(1.0),
    );
    let fr = range(log.tension.iter().copied().chain([u_min, u_max]));
    let root = SVGBackend::new(file, (900, 420)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("{}: cable forces", result.scenario),
            ("sans-serif", 16),
        )
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .build_cartesian_2d(t0..t1, fr.0..fr.1)?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc("tension [N]")
        .draw()?;
    for i in 0..m {
        let color = COLORS[i % COLORS.len()];
        let f = column(&log.tension, m, i);
        chart
            .draw_series(LineSeries::new(t.iter().copied().zip(f), color))?
            .label(format!("cable {}", log.cables[i]))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], color));
    }
    for limit in [u_min, u_max] {
        chart.draw_series(LineSeries::new([(t0, limit), (t1, limit)], BLACK.mix(0.5)))?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}
