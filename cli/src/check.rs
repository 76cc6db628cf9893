//! `taut check`: validation, a summary of the robot, and its wrench-feasible workspace.

use crate::plot;
use nalgebra::DMatrix;
use serde::Serialize;
use std::path::{Path, PathBuf};
use taut_model::capacity::{push_capacity, tilt_range};
use taut_model::redistribution::{QpSettings, RedistributionStatus, redistribute};
use taut_model::workspace::{WorkspaceGrid, WorkspaceMap, sample};
use taut_model::{DescriptionError, Robot, dynamics, kinematics};

/// Arguments of `taut check`.
#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// The robot description (TOML).
    pub robot: PathBuf,
    /// Orientation held on the workspace grid: roll, pitch, yaw in degrees.
    #[arg(long, num_args = 3, value_names = ["ROLL", "PITCH", "YAW"], allow_negative_numbers = true, default_values_t = [0.0, 0.0, 0.0])]
    pub orientation: Vec<f64>,
    /// Grid samples along the longer side of the frame.
    #[arg(long, default_value_t = 160)]
    pub resolution: usize,
    /// Folder for the picture and the JSON file.
    #[arg(long, default_value_os_t = crate::default_out_dir())]
    pub out: PathBuf,
    /// Print the JSON summary on stdout instead of the text summary.
    #[arg(long)]
    pub json: bool,
}

/// What can go wrong in `taut check`.
#[derive(Debug, thiserror::Error)]
pub enum CheckError {
    /// The description is not valid.
    #[error("{0}")]
    Description(#[from] DescriptionError),
    /// Writing an output file failed.
    #[error("cannot write {path}: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// An option is out of range.
    #[error("{0}")]
    Usage(String),
    /// Drawing the picture failed.
    #[error("cannot draw {path}: {message}")]
    Plot {
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
}

/// The numbers `taut check` reports, as printed and as written to JSON.
#[derive(Debug, Serialize)]
pub struct CheckSummary {
    /// Robot name.
    pub name: String,
    /// Description file.
    pub source: String,
    /// Degrees-of-freedom selection (`planar-xz`, `spatial`).
    pub dof: String,
    /// Generalized coordinates.
    pub coordinates: Vec<String>,
    /// n.
    pub n: usize,
    /// m.
    pub m: usize,
    /// r = m − n.
    pub redundancy: usize,
    /// kg.
    pub mass_kg: f64,
    /// Cable-force limits, N.
    pub u_min_n: f64,
    /// N.
    pub u_max_n: f64,
    /// Home pose, SI (m, rad), active coordinates.
    pub home: Vec<f64>,
    /// Static cable tensions at home (least-norm in the limits), N.
    pub home_tensions_n: Vec<f64>,
    /// Status of the home redistribution.
    pub home_status: String,
    /// Condition number of J at home (largest / smallest singular value).
    pub jacobian_condition_home: f64,
    /// The robust mode's compliance per coordinate.
    pub compliance: Vec<CoordinateCompliance>,
    /// The largest push per coordinate the cables hold at home, at rest
    /// (`taut_model::capacity`); null when home cannot hold the weight.
    pub push_capacity: Option<Vec<CoordinatePush>>,
    /// Per angle coordinate, the range around home (the others held) in which the cables
    /// hold the weight at rest (`taut_model::capacity::tilt_range`), degrees.
    pub tilt_range: Vec<CoordinateTilt>,
    /// The workspace map.
    pub workspace: WorkspaceSummary,
}

/// One coordinate's compliance (law C, the robust mode), in the description's units.
#[derive(Debug, Serialize)]
pub struct CoordinateCompliance {
    /// Coordinate name.
    pub coordinate: String,
    /// The unit of `stiffness` and `contact_held`: `N/mm` or `N·m/rad`.
    pub unit: String,
    /// Stiffness K: N/mm for lengths, N·m/rad for angles.
    pub stiffness: f64,
    /// Damping ratio ζ.
    pub damping_ratio: f64,
    /// The stiffest environment (same unit as K) the damping holds contact with by the
    /// rule ζ ≥ 0.7·√((K + K_e)/K) (`taut_model::description::contact_held`; a lower
    /// bound, scenarios/README.md, "Contact").
    pub contact_held: f64,
    /// The tracking loop's bandwidth ω (rad/s): by default it follows the stiffness
    /// (`taut_model::description::tracking_bandwidth`).
    pub bandwidth: f64,
    /// The compliance's own frequency √(K/m) with the coordinate's own inertia (rad/s):
    /// a loop tracked below it yields more than F/K while a push rises.
    pub own_frequency: f64,
}

/// The largest push one coordinate holds at home (`taut_model::capacity::push_capacity`).
#[derive(Debug, Serialize)]
pub struct CoordinatePush {
    /// Coordinate name.
    pub coordinate: String,
    /// `N` for a length, `N·m` for an angle.
    pub unit: String,
    /// Along +coordinate.
    pub positive: f64,
    /// Along −coordinate (a magnitude).
    pub negative: f64,
}

/// How far one angle may turn at home with the weight still held.
#[derive(Debug, Serialize)]
pub struct CoordinateTilt {
    /// Coordinate name.
    pub coordinate: String,
    /// The least angle, degrees.
    pub below_deg: f64,
    /// The largest angle, degrees.
    pub above_deg: f64,
}

/// The sampled workspace, in numbers.
#[derive(Debug, Serialize)]
pub struct WorkspaceSummary {
    /// Orientation held, degrees (roll, pitch, yaw).
    pub orientation_deg: [f64; 3],
    /// Plane sampled: `x-z` at the home y.
    pub plane: String,
    /// Grid size (nx, nz).
    pub samples: [usize; 2],
    /// The grid `--resolution` asked for, when the workspace budget coarsened it to
    /// `samples` (null otherwise).
    pub requested_samples: Option<[usize; 2]>,
    /// Cell size (dx, dz), m.
    pub cell_m: [f64; 2],
    /// Feasible fraction of the frame's x–z bounding box.
    pub feasible_fraction: f64,
    /// Bounding box of the feasible cells (x_min, x_max, z_min, z_max), m, or null.
    pub feasible_bounds_m: Option<[f64; 4]>,
    /// Feasible x interval at the home height, m, or null.
    pub feasible_x_at_home_z_m: Option<[f64; 2]>,
    /// Width of that interval, m.
    pub width_at_home_z_m: f64,
    /// The picture.
    pub picture: String,
}

/// Runs `taut check`.
pub fn run(args: &CheckArgs) -> Result<(), CheckError> {
    let robot = taut_model::load(&args.robot)?;
    let orientation_deg = [
        args.orientation[0],
        args.orientation[1],
        args.orientation[2],
    ];
    if let Some(bad) = orientation_deg
        .iter()
        .find(|a| a.abs().is_nan() || a.abs() > 180.0)
    {
        return Err(CheckError::Usage(format!(
            "--orientation: {bad} degrees is outside [-180, 180]"
        )));
    }
    if !(2..=MAX_RESOLUTION).contains(&args.resolution) {
        return Err(CheckError::Usage(format!(
            "--resolution {}: must be in [2, {MAX_RESOLUTION}]",
            args.resolution
        )));
    }
    let (map, requested) = workspace_bounded(&robot, orientation_deg, args.resolution);
    std::fs::create_dir_all(&args.out).map_err(|source| CheckError::Write {
        path: args.out.clone(),
        source,
    })?;
    let picture = args.out.join(format!("{}-workspace.svg", robot.name));
    let staged = crate::atomic::temp_path(&picture);
    plot::workspace_svg(&robot, &map, &staged).map_err(|message| {
        let _ = std::fs::remove_file(&staged);
        CheckError::Plot {
            path: picture.clone(),
            message,
        }
    })?;
    crate::atomic::commit(&staged, &picture).map_err(|source| CheckError::Write {
        path: picture.clone(),
        source,
    })?;
    let mut summary = summarise(&robot, &map, orientation_deg, &picture);
    summary.workspace.requested_samples = requested;
    let json = serde_json::to_string_pretty(&summary)
        .unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"));
    let json_path = args.out.join(format!("{}-check.json", robot.name));
    crate::atomic::write(&json_path, format!("{json}\n").as_bytes()).map_err(|source| {
        CheckError::Write {
            path: json_path.clone(),
            source,
        }
    })?;
    if args.json {
        println!("{json}");
    } else {
        print!("{}", render_text(&summary));
        println!("wrote {} and {}", picture.display(), json_path.display());
    }
    Ok(())
}

/// Largest `--resolution` (samples along the longer side of the frame); the workspace
/// budget ([`taut_model::workspace::WORKSPACE_BUDGET`]) may coarsen it further.
pub const MAX_RESOLUTION: usize = 2000;

/// Samples the x–z workspace of `robot` at `orientation_deg` with about `resolution`
/// samples along the longer side of the frame, the grid coarsened (same aspect) so that the map stays within
/// [`taut_model::workspace::WORKSPACE_BUDGET`]: bounded in time whatever the cable count
/// and the resolution. Also returns the grid that was asked for, `Some` only when it was
/// coarsened.
pub fn workspace_bounded(
    robot: &Robot,
    orientation_deg: [f64; 3],
    resolution: usize,
) -> (WorkspaceMap, Option<[usize; 2]>) {
    let orientation = orientation_deg.map(f64::to_radians);
    let ((nx, nz), requested) = grid_size(robot, orientation, resolution);
    let map = sample(
        robot,
        &WorkspaceGrid::over_frame(robot, orientation, nx, nz),
    );
    (map, requested)
}

/// The grid of [`workspace_bounded`]: about `resolution` samples along the longer side
/// of the frame, both sides shrunk by the same factor until the grid holds at most
/// [`taut_model::workspace::max_samples`]; the size asked for when it was shrunk.
fn grid_size(
    robot: &Robot,
    orientation: [f64; 3],
    resolution: usize,
) -> ((usize, usize), Option<[usize; 2]>) {
    let probe = WorkspaceGrid::over_frame(robot, orientation, 2, 2);
    let wx = probe.x_range.1 - probe.x_range.0;
    let wz = probe.z_range.1 - probe.z_range.0;
    let longest = wx.max(wz).max(f64::MIN_POSITIVE);
    let resolution = resolution.clamp(2, MAX_RESOLUTION) as f64;
    let size = |r: f64| {
        (
            (r * wx / longest).round().max(2.0) as usize,
            (r * wz / longest).round().max(2.0) as usize,
        )
    };
    let (nx, nz) = size(resolution);
    let budget = taut_model::workspace::max_samples(robot);
    if nx * nz <= budget {
        return ((nx, nz), None);
    }
    let mut r = resolution * (budget as f64 / (nx * nz) as f64).sqrt();
    let mut g = size(r);
    while g.0 * g.1 > budget && r > 2.0 {
        r *= 0.95;
        g = size(r);
    }
    (g, Some([nx, nz]))
}

/// Condition number of a matrix: largest over smallest singular value (∞ if singular).
fn condition_number(j: &DMatrix<f64>) -> f64 {
    let sv = j.clone().svd(false, false).singular_values;
    let max = sv.max();
    let min = sv.min();
    if min > 0.0 { max / min } else { f64::INFINITY }
}

/// The summary numbers for `robot` and its sampled workspace.
pub fn summarise(
    robot: &Robot,
    map: &WorkspaceMap,
    orientation_deg: [f64; 3],
    picture: &Path,
) -> CheckSummary {
    let q = robot.home_coordinates();
    let j = kinematics::jacobian(robot, &q);
    let home = redistribute(
        &j,
        &dynamics::static_wrench(robot, &q),
        robot.limits,
        &QpSettings::default(),
    );
    let status = match home.status {
        RedistributionStatus::Solved => "solved",
        RedistributionStatus::Infeasible => "infeasible",
        RedistributionStatus::SolverFailure => "solver failure",
    };
    let interval = map.feasible_x_interval_at(robot.home[2]);
    let capacity = push_capacity(robot, &q);
    let tilts = tilt_range(robot, &q);
    CheckSummary {
        name: robot.name.clone(),
        source: robot.source.display().to_string(),
        dof: robot.dof.name().to_string(),
        coordinates: robot
            .dof
            .coordinate_names()
            .iter()
            .map(|s| s.to_string())
            .collect(),
        n: robot.n(),
        m: robot.m(),
        redundancy: robot.redundancy(),
        mass_kg: robot.mass,
        u_min_n: robot.limits.u_min,
        u_max_n: robot.limits.u_max,
        home: q,
        home_tensions_n: home.forces.iter().copied().collect(),
        home_status: status.to_string(),
        jacobian_condition_home: condition_number(&j),
        compliance: robot
            .dof
            .coordinate_names()
            .iter()
            .enumerate()
            .map(|(k, name)| {
                let (scale, unit) = if robot.dof.is_angle(k) {
                    (1.0, "N·m/rad")
                } else {
                    (1e-3, "N/mm")
                };
                let stiffness = robot.compliance.stiffness.get(k).copied().unwrap_or(0.0);
                let zeta = robot
                    .compliance
                    .damping_ratio
                    .get(k)
                    .copied()
                    .unwrap_or(0.0);
                let inertia = taut_model::description::coordinate_inertia(
                    &robot.dof,
                    robot.mass,
                    &robot.inertia,
                    k,
                );
                CoordinateCompliance {
                    coordinate: name.to_string(),
                    unit: unit.to_string(),
                    stiffness: stiffness * scale,
                    damping_ratio: zeta,
                    contact_held: taut_model::description::contact_held(stiffness, zeta) * scale,
                    bandwidth: robot.compliance.bandwidth.get(k).copied().unwrap_or(0.0),
                    own_frequency: taut_model::description::compliance_frequency(
                        stiffness, inertia,
                    ),
                }
            })
            .collect(),
        push_capacity: capacity.map(|caps| {
            caps.iter()
                .enumerate()
                .map(|(k, c)| CoordinatePush {
                    coordinate: robot.dof.coordinate_names()[k].to_string(),
                    unit: if robot.dof.is_angle(k) { "N·m" } else { "N" }.to_string(),
                    positive: c.positive,
                    negative: c.negative,
                })
                .collect()
        }),
        tilt_range: tilts
            .into_iter()
            .map(|(k, below, above)| CoordinateTilt {
                coordinate: robot.dof.coordinate_names()[k].to_string(),
                below_deg: below.to_degrees(),
                above_deg: above.to_degrees(),
            })
            .collect(),
        workspace: WorkspaceSummary {
            orientation_deg,
            plane: "x-z at home y".into(),
            samples: [map.grid.nx, map.grid.nz],
            requested_samples: None,
            cell_m: [map.grid.dx(), map.grid.dz()],
            feasible_fraction: map.feasible_fraction(),
            feasible_bounds_m: map.feasible_bounds().map(|(a, b, c, d)| [a, b, c, d]),
            feasible_x_at_home_z_m: interval.map(|(a, b)| [a, b]),
            width_at_home_z_m: interval.map_or(0.0, |(a, b)| b - a),
            picture: picture.display().to_string(),
        },
    }
}

/// The human-readable summary.
pub fn render_text(s: &CheckSummary) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let _ = writeln!(out, "{} ({}): valid", s.name, s.source);
    let _ = writeln!(
        out,
        "  dof        {} ({}), n = {}, m = {} cables, redundancy {}",
        s.dof,
        s.coordinates.join(", "),
        s.n,
        s.m,
        s.redundancy
    );
    let _ = writeln!(out, "  mass       {} kg", s.mass_kg);
    let _ = writeln!(
        out,
        "  limits     u_min = {} N, u_max = {} N",
        s.u_min_n, s.u_max_n
    );
    let home: Vec<String> = s.home.iter().map(|v| format!("{v:.4}")).collect();
    let _ = writeln!(out, "  home       ({})  [m, rad]", home.join(", "));
    let tensions: Vec<String> = s
        .home_tensions_n
        .iter()
        .map(|v| format!("{v:.2}"))
        .collect();
    let _ = writeln!(
        out,
        "  tensions   [{}] N at home ({})",
        tensions.join(", "),
        s.home_status
    );
    let _ = writeln!(out, "  cond(J)    {:.3} at home", s.jacobian_condition_home);
    // The robust mode's compliance, and the stiffest contact its damping holds.
    let per: Vec<String> = s
        .compliance
        .iter()
        .map(|c| {
            // Below the compliance's own frequency (1 % of slack for rounding).
            let slow = if c.bandwidth < 0.99 * c.own_frequency {
                "*"
            } else {
                ""
            };
            format!(
                "{} {:.3} {u} ζ {:.2} ω {:.1}{slow} rad/s (contact ≤ {:.3} {u})",
                c.coordinate,
                c.stiffness,
                c.damping_ratio,
                c.bandwidth,
                c.contact_held,
                u = c.unit
            )
        })
        .collect();
    let _ = writeln!(
        out,
        "  compliance {}\n             (the robust mode's; ω: the tracking bandwidth, *: below the \
         compliance's own √(K/m), where a rising push\n             yields more than F/K — by \
         design for angles, whose moment authority is small; contact ≤: the stiffest\n             \
         environment its damping holds, which [compliance] contact_stiffness raises)",
        per.join(", ")
    );
    match &s.push_capacity {
        Some(caps) => {
            let per: Vec<String> = caps
                .iter()
                .map(|c| {
                    format!(
                        "{} −{:.2}…+{:.2} {}",
                        c.coordinate, c.negative, c.positive, c.unit
                    )
                })
                .collect();
            let _ = writeln!(
                out,
                "  push       {}\n             (the largest push the cables hold at home, at rest, \
                 within the limits; a push F at r from the centre\n             of mass adds \
                 F·r of moment; beyond it the body yields until a pose holds it)",
                per.join(", ")
            );
        }
        None => {
            let _ = writeln!(out, "  push       none: home cannot hold the weight");
        }
    }
    if !s.tilt_range.is_empty() {
        let per: Vec<String> = s
            .tilt_range
            .iter()
            .map(|t| format!("{} {:+.2}…{:+.2}°", t.coordinate, t.below_deg, t.above_deg))
            .collect();
        let _ = writeln!(
            out,
            "  tilt       {}\n             (each angle alone at home: where the cables hold the \
             weight at rest within the limits; scanned to ±45°)",
            per.join(", ")
        );
    }
    let w = &s.workspace;
    let _ = writeln!(
        out,
        "  workspace  {:.1} % of the frame's x–z box feasible at orientation ({}, {}, {}) deg, {} × {} samples",
        100.0 * w.feasible_fraction,
        w.orientation_deg[0],
        w.orientation_deg[1],
        w.orientation_deg[2],
        w.samples[0],
        w.samples[1]
    );
    if let Some([nx, nz]) = w.requested_samples {
        let _ = writeln!(
            out,
            "             (coarsened from {nx} × {nz} samples: the map's time budget for {} cables)",
            s.m
        );
    }
    match w.feasible_x_at_home_z_m {
        Some([a, b]) => {
            let _ = writeln!(
                out,
                "             at the home height: x from {:.3} to {:.3} m ({:.1} cm wide)",
                a,
                b,
                100.0 * (b - a)
            );
        }
        None => {
            let _ = writeln!(out, "             at the home height: nothing is feasible");
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use taut_model::workspace::{WORKSPACE_BUDGET, max_samples, sample_cost};

    fn robot(name: &str) -> Robot {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../robots/{name}.toml"));
        taut_model::load(&path).expect("robot loads")
    }

    #[test]
    fn the_workspace_grid_is_coarsened_to_stay_within_the_budget() {
        for name in ["paper-config1", "spatial-12"] {
            let r = robot(name);
            let ((nx, nz), requested) = grid_size(&r, [0.0; 3], MAX_RESOLUTION);
            let [ax, az] = requested.expect("the finest grid is over budget");
            assert!(ax * az > max_samples(&r), "{name}: {ax} × {az}");
            assert!(nx * nz <= max_samples(&r), "{name}: {nx} × {nz}");
            assert!((nx * nz) as f64 * sample_cost(&r) <= WORKSPACE_BUDGET);
            // Coarsened by about the budget, not down to nothing.
            assert!(nx * nz > max_samples(&r) / 2, "{name}: {nx} × {nz}");
            // The aspect is kept within a sample.
            let aspect = |a: usize, b: usize| a as f64 / b as f64;
            assert!((aspect(nx, nz) - aspect(ax, az)).abs() < 0.1, "{name}");
        }
        // The default resolution of the paper's robot is left alone.
        let r = robot("paper-config1");
        assert_eq!(grid_size(&r, [0.0; 3], 160).1, None);
    }
}
