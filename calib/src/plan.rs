//! The excitation plan: a slow tour of dwell poses over the wrench-feasible workspace,
//! chosen for the observability of the free anchors and feasible under the expected
//! anchor error.
//!
//! 1. Candidates: a grid of positions around home at the home orientation, inside the
//!    anchors' bounding box.
//! 2. Robust feasibility: a candidate is kept when the static load is wrench-feasible
//!    (forces in the plan's limits) at the candidate and at the candidate moved by
//!    ±`expected_error` along every translational coordinate, for the described robot
//!    and for every robot with one free anchor coordinate moved by ±`expected_error` —
//!    the body stands near, not at, the commanded pose when the anchors are wrong.
//! 3. Selection: greedy D-optimal design. Starting from home, the candidate whose dwell
//!    adds the most to `log det` of the information about the free anchors and the
//!    encoder constants (the estimator's projected Jacobian, statics included) is added,
//!    until `poses` are chosen.
//! 4. Tour: nearest neighbour from home and back; a leg that leaves the robust set at
//!    any check (every 5 mm, at most 20 per leg) goes through home instead. Legs are septic (C³, at rest at both ends)
//!    at a peak speed of at most `speed`, each pose held for `dwell` seconds.

use crate::estimate::{Options, pose_information};
use nalgebra::DMatrix;
use taut_model::Robot;
use taut_model::robot::Limits;
use taut_model::workspace::pose_is_feasible;

/// Options of [`plan`].
#[derive(Clone, Debug)]
pub struct PlanOptions {
    /// Cables whose anchors moved.
    pub free: Vec<usize>,
    /// Anchor error the plan must stay feasible under (m). Default 0.02.
    pub expected_error: f64,
    /// Force limits of the calibration run. Default the description's.
    pub limits: Limits,
    /// Dwell poses, home included. Default 8 (planar), 12 (spatial).
    pub poses: usize,
    /// Seconds at rest at each pose. Default 2.
    pub dwell: f64,
    /// Peak speed of a leg (m/s). Default 0.05.
    pub speed: f64,
    /// Grid points per axis. Default 31 (planar), 5 (spatial).
    pub grid: usize,
}

impl PlanOptions {
    /// Defaults for `robot` with the anchors of `free` moved.
    pub fn new(robot: &Robot, free: Vec<usize>) -> Self {
        let spatial = robot.dof.active().contains(&1);
        PlanOptions {
            free,
            expected_error: 0.02,
            limits: robot.limits,
            poses: if spatial { 12 } else { 8 },
            dwell: 2.0,
            speed: 0.05,
            grid: if spatial { 5 } else { 31 },
        }
    }
}

/// A calibration plan.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The dwell poses in tour order (full poses, m and rad), home first.
    pub poses: Vec<[f64; 6]>,
    /// Waypoints `(t, pose)`: the trajectory, home at rest at t = 0.
    pub waypoints: Vec<(f64, [f64; 6])>,
    /// Duration of the run (s).
    pub duration: f64,
    /// Candidates tried and kept (robustly feasible).
    pub candidates: (usize, usize),
    /// Singular values (parameters in mm) of the plan's dwell information.
    pub singular_values: Vec<f64>,
}

/// Why no plan.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// Too few poses survive the robust feasibility check.
    #[error(
        "only {kept} of {tried} candidate poses stay wrench-feasible with forces in \
         [{u_min}, {u_max}] N under an anchor error of {error_mm} mm: too few for a \
         calibration (try a smaller --expected-error or wider limits)"
    )]
    TooFewPoses {
        /// Kept.
        kept: usize,
        /// Tried.
        tried: usize,
        /// Limits.
        u_min: f64,
        /// Limits.
        u_max: f64,
        /// Error (mm).
        error_mm: f64,
    },
    /// A bad option.
    #[error("{0}")]
    Option(String),
}

fn with_limits(robot: &Robot, limits: Limits) -> Robot {
    let mut r = robot.clone();
    r.limits = limits;
    r
}

/// The robots the plan must hold the body with: the described one and each free anchor
/// coordinate moved by ±error.
fn variants(robot: &Robot, free: &[usize], error: f64, limits: Limits) -> Vec<Robot> {
    let base = with_limits(robot, limits);
    let planar = !robot.dof.active().contains(&1);
    let axes: &[usize] = if planar { &[0, 2] } else { &[0, 1, 2] };
    let mut out = vec![base.clone()];
    if error > 0.0 {
        for &i in free {
            for &k in axes {
                for s in [-1.0, 1.0] {
                    let mut r = base.clone();
                    r.cables[i].anchor[k] += s * error;
                    out.push(r);
                }
            }
        }
    }
    out
}

fn robust(variants: &[Robot], pose: &[f64; 6], error: f64, axes: &[usize]) -> bool {
    let mut shifted = vec![*pose];
    for &k in axes {
        for s in [-1.0, 1.0] {
            let mut p = *pose;
            p[k] += s * error;
            shifted.push(p);
        }
    }
    // The described robot first: most candidates fail there.
    variants
        .iter()
        .all(|r| shifted.iter().all(|p| pose_is_feasible(r, p)))
}

/// The static cable forces at `pose` (least-norm in the limits), if feasible.
fn static_forces(robot: &Robot, pose: &[f64; 6], limits: Limits) -> Option<Vec<f64>> {
    let q = robot.coordinates(pose);
    let j = taut_model::kinematics::jacobian(robot, &q);
    let w = taut_model::dynamics::static_wrench(robot, &q);
    let r = taut_model::redistribution::redistribute(
        &j,
        &w,
        limits,
        &taut_model::redistribution::QpSettings::default(),
    );
    (r.status == taut_model::redistribution::RedistributionStatus::Solved)
        .then(|| r.forces.iter().copied().collect())
}

fn log_det(info: &DMatrix<f64>) -> f64 {
    let p = info.nrows();
    let trace: f64 = (0..p).map(|k| info[(k, k)]).sum::<f64>().max(1e-30);
    let reg = info + DMatrix::<f64>::identity(p, p) * (1e-9 * trace / p as f64);
    match reg.cholesky() {
        Some(c) => 2.0 * (0..p).map(|k| c.l()[(k, k)].ln()).sum::<f64>(),
        None => f64::NEG_INFINITY,
    }
}

/// Plans a calibration run for `robot` (module docs).
pub fn plan(robot: &Robot, options: &PlanOptions) -> Result<Plan, PlanError> {
    if !(options.expected_error.is_finite() && options.expected_error >= 0.0) {
        return Err(PlanError::Option("--expected-error must be ≥ 0".into()));
    }
    if options.poses < 2 || options.dwell <= 0.0 || options.speed <= 0.0 || options.grid < 2 {
        return Err(PlanError::Option(
            "poses ≥ 2, dwell > 0, speed > 0 and grid ≥ 2 are needed".into(),
        ));
    }
    let planar = !robot.dof.active().contains(&1);
    let axes: Vec<usize> = if planar { vec![0, 2] } else { vec![0, 1, 2] };
    let error = options.expected_error;
    let vars = variants(robot, &options.free, error, options.limits);
    let home = robot.home;
    // The grid spans the anchors' bounding box (attachments must stay inside it).
    let (mut lo, mut hi) = ([f64::MAX; 3], [f64::MIN; 3]);
    for c in &robot.cables {
        for k in 0..3 {
            lo[k] = lo[k].min(c.anchor[k]);
            hi[k] = hi[k].max(c.anchor[k]);
        }
    }
    let g = options.grid;
    let mut candidates = Vec::new();
    let steps = |k: usize| -> Vec<f64> {
        (0..g)
            .map(|s| lo[k] + (hi[k] - lo[k]) * (0.1 + 0.8 * s as f64 / (g - 1) as f64))
            .collect()
    };
    let (xs, ys, zs) = (
        steps(0),
        if planar { vec![0.0] } else { steps(1) },
        steps(2),
    );
    for &x in &xs {
        for &y in &ys {
            for &z in &zs {
                let mut p = home;
                p[0] = x;
                p[1] = y;
                p[2] = z;
                candidates.push(p);
            }
        }
    }
    let tried = candidates.len();
    let kept: Vec<([f64; 6], DMatrix<f64>)> = candidates
        .into_iter()
        .filter(|p| robust(&vars, p, error, &axes))
        .filter_map(|p| {
            let f = static_forces(robot, &p, options.limits)?;
            let info = pose_information(
                robot,
                &options.free,
                &robot.coordinates(&p),
                &f,
                &Options::with_free(robot, options.free.clone()),
            );
            Some((p, info))
        })
        .collect();
    if kept.len() + 1 < options.poses.min(3) + 1 || kept.len() < 2 {
        return Err(PlanError::TooFewPoses {
            kept: kept.len(),
            tried,
            u_min: options.limits.u_min,
            u_max: options.limits.u_max,
            error_mm: error * 1e3,
        });
    }
    // Greedy D-optimal selection from home.
    let opts = Options::with_free(robot, options.free.clone());
    let home_info = static_forces(robot, &home, options.limits)
        .map(|f| pose_information(robot, &options.free, &robot.coordinates(&home), &f, &opts))
        .ok_or_else(|| {
            PlanError::Option("home is not wrench-feasible in the plan's limits".into())
        })?;
    let mut info = home_info;
    let mut chosen = vec![home];
    let mut used = vec![false; kept.len()];
    while chosen.len() < options.poses && used.iter().any(|u| !u) {
        let mut best: Option<(usize, f64)> = None;
        for (k, (p, f)) in kept.iter().enumerate() {
            if used[k] {
                continue;
            }
            // Never the same pose twice, nor one within 1 cm of a chosen one.
            if chosen
                .iter()
                .any(|c| (0..3).map(|j| (c[j] - p[j]).powi(2)).sum::<f64>() < 1e-4)
            {
                used[k] = true;
                continue;
            }
            let v = log_det(&(&info + f));
            if best.is_none_or(|(_, b)| v > b) {
                best = Some((k, v));
            }
        }
        let Some((k, _)) = best else { break };
        used[k] = true;
        info += &kept[k].1;
        chosen.push(kept[k].0);
    }
    // Tour: nearest neighbour from home.
    let mut tour = vec![home];
    let mut rest: Vec<[f64; 6]> = chosen[1..].to_vec();
    while !rest.is_empty() {
        let last = *tour.last().unwrap_or(&home);
        let (k, _) = rest
            .iter()
            .enumerate()
            .map(|(k, p)| (k, (0..3).map(|j| (p[j] - last[j]).powi(2)).sum::<f64>()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0, 0.0));
        tour.push(rest.remove(k));
    }
    tour.push(home);
    // Legs that leave the robust set go through home.
    let leg_ok = |a: &[f64; 6], b: &[f64; 6]| {
        let d = (0..3).map(|j| (a[j] - b[j]).powi(2)).sum::<f64>().sqrt();
        // Every 5 mm, at most 20 checks a leg (a spatial check is a QP per variant).
        let steps = (d / 0.005).ceil().clamp(1.0, 20.0) as usize;
        (0..=steps).all(|s| {
            let t = s as f64 / steps as f64;
            let mut p = *a;
            for j in 0..6 {
                p[j] = a[j] + t * (b[j] - a[j]);
            }
            robust(&vars, &p, error, &axes)
        })
    };
    let mut path = vec![home];
    for w in tour.windows(2) {
        if !leg_ok(&w[0], &w[1]) && w[0] != home && w[1] != home {
            path.push(home);
        }
        path.push(w[1]);
    }
    // Timing: a septic leg at rest at both ends peaks at 35/16 of its mean speed.
    let mut t = options.dwell;
    let mut waypoints = vec![(t, home)];
    for w in path.windows(2) {
        let d = (0..3)
            .map(|j| (w[0][j] - w[1][j]).powi(2))
            .sum::<f64>()
            .sqrt();
        if d < 1e-9 {
            continue;
        }
        let leg = (35.0 / 16.0 * d / options.speed).max(1.0);
        t += leg;
        waypoints.push((t, w[1]));
        t += options.dwell;
        waypoints.push((t, w[1]));
    }
    let duration = t + 0.5;
    let (sv, _) = singular_values(&info);
    Ok(Plan {
        poses: chosen,
        waypoints,
        duration,
        candidates: (tried, kept.len()),
        singular_values: sv,
    })
}

fn singular_values(info: &DMatrix<f64>) -> (Vec<f64>, ()) {
    let eig = nalgebra::SymmetricEigen::new(info.clone() * 1e-6);
    let mut sv: Vec<f64> = eig.eigenvalues.iter().map(|v| v.max(0.0).sqrt()).collect();
    sv.sort_by(|a, b| b.total_cmp(a));
    (sv, ())
}

/// The plan's waypoints as a CSV for a `shape = "waypoints"` trajectory (SI: m, rad):
/// `t` and the robot's coordinates.
pub fn waypoints_csv(robot: &Robot, plan: &Plan) -> String {
    let names = robot.dof.coordinate_names();
    let mut out = format!(
        "# calibration tour of {}: {} dwell poses, written by `taut calibrate plan`\nt,{}\n",
        robot.name,
        plan.poses.len(),
        names.join(",")
    );
    for (t, p) in &plan.waypoints {
        let q = robot.coordinates(p);
        let row: Vec<String> = q.iter().map(|v| format!("{v:.6}")).collect();
        out.push_str(&format!("{t:.3},{}\n", row.join(",")));
    }
    out
}

/// The calibration scenario: `robot_path` (relative to the scenario), the waypoint file
/// `waypoints_file` (relative), the robust mode, and the simulated plant's keys commented;
/// `robot_arg` is the description's path as the user gave it (for the comment's command).
pub fn scenario_toml(
    robot: &Robot,
    robot_arg: &str,
    robot_path: &str,
    waypoints_file: &str,
    plan: &Plan,
    options: &PlanOptions,
) -> String {
    let free: Vec<&str> = options
        .free
        .iter()
        .map(|&i| robot.cables[i].name.as_str())
        .collect();
    let zeros: Vec<&str> = robot.cables.iter().map(|_| "[0, 0, 0]").collect();
    let limits = if options.limits != robot.limits {
        format!(
            "\n[limits]\nu_min = {}\nu_max = {}\n",
            options.limits.u_min, options.limits.u_max
        )
    } else {
        String::new()
    };
    format!(
        r#"# Calibration run of {name}, written by `taut calibrate plan` (docs/calibration.md).
# Free anchors: cables {free}. A slow tour of {poses} dwell poses ({dwell} s at rest each)
# over the wrench-feasible workspace, every pose and leg feasible with the anchors off by up
# to {err} mm. Run it with the *old* description (`taut sim` or `taut run`), then
# `taut calibrate {robot_arg} --log <the run's CSV> --free {free_list}`.
description = "calibration tour of {name} ({poses} poses, anchors {free} free, ±{err} mm)"
robot = "{robot_path}"
duration = {duration:.3}
{limits}
[trajectory]
shape = "waypoints"
file = "{waypoints_file}"
length_unit = "m"
angle_unit = "rad"

# The robust mode (law C): safe with the anchors wrong (docs/calibration.md, "Safe motion").
[controller]
mode = "robust"

# The length-drift check off: with an anchor moved the residuals move by millimetres along
# the tour (a calibrated description's `[supervision] length_drift` would stop it).
[supervision]
length_drift = 0

# Simulation only: where the anchors really are (m, world frame, one per cable), and the
# encoders zeroed to the old description's spans as on the robot. Uncomment to simulate.
# [plant]
# anchor_offsets = [{zeros}]
# encoder_zero = "description"
"#,
        name = robot.name,
        free = free.join(", "),
        free_list = free.join(","),
        poses = plan.poses.len(),
        dwell = options.dwell,
        err = options.expected_error * 1e3,
        duration = plan.duration,
        zeros = zeros.join(", "),
    )
}
