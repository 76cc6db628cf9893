//! The rules a description must obey to describe a working robot.
//!
//! [`check`] runs on a [`Robot`] in SI units (so it also guards robots built in code) and
//! returns the first broken rule as a [`Problem`] naming the field, in the order of the
//! description's tables: name, body, home, cables, cable properties, limits, drive,
//! control, gains, and last the rules about the home pose as a whole (every cable of
//! non-zero length, full-rank J, the weight carried within the force limits).
//! [`crate::from_str`] turns the field into `file:line:column` with the spans it kept.

use crate::kinematics::{cable_states, jacobian};
use crate::redistribution::is_wrench_feasible;
use crate::robot::{Limits, Robot};
use nalgebra::{DMatrix, DVector, Matrix3};
use taut_core::Dof;
use taut_core::dof::coord;

/// Two anchors closer than this are the same point, m.
pub const COINCIDENT_ANCHORS: f64 = 1e-9;

/// A cable shorter than this at the home pose has zero length, m.
pub const ZERO_CABLE_LENGTH: f64 = 1e-9;

/// Singular values of J below this fraction of the largest count as zero.
pub const RANK_TOLERANCE: f64 = 1e-9;

/// Largest description file, bytes (1 MiB): read and parsed only below this. A robot of
/// [`MAX_CABLES`] cables takes about 10 kB.
pub const MAX_FILE_BYTES: usize = 1 << 20;

/// Most cables a description may have. The generated controller is unrolled (its size
/// grows with m²) and the workspace map's quadratic programs with m; 32 is more than
/// twice the largest robot in `robots/` (12 cables).
pub const MAX_CABLES: usize = 32;

/// Longest robot name, characters: it names a Rust module, a Structured Text folder and
/// output files (`<name>-workspace.svg`), whose names file systems limit to 255 bytes.
pub const MAX_NAME_CHARS: usize = 64;

/// Longest cable name, characters (it labels table columns and CSV headers).
pub const MAX_CABLE_NAME_CHARS: usize = 32;

/// Largest cable speed the drive limits may imply, m/s
/// (`max_motor_speed / gear_ratio × effective drum radius`).
pub const MAX_CABLE_SPEED: f64 = 100.0;

/// Range of `[supervision] length_drift` (m): a micrometre to the length check's 10 mm.
pub const LENGTH_DRIFT_RANGE: (f64, f64) = (1e-6, 0.01);

/// The physical range of every bounded number of a description: field, lowest, highest,
/// unit (SI, as stored in [`Robot`]). Documented in `docs/description-format.md`,
/// "Ranges"; [`check`] reports the first value outside its range.
pub const RANGES: &[(&str, f64, f64, &str)] = &[
    ("body.mass", 1e-3, 1e4, "kg"),
    ("body.size", 1e-4, 100.0, "m"),
    ("body.inertia (diagonal)", 1e-9, 1e4, "kg·m²"),
    ("body.inertia (products)", -1e4, 1e4, "kg·m²"),
    ("home.position", -100.0, 100.0, "m"),
    (
        "home.orientation",
        -std::f64::consts::PI,
        std::f64::consts::PI,
        "rad",
    ),
    ("workspace.floor", -100.0, 100.0, "m"),
    (
        "supervision.length_drift",
        LENGTH_DRIFT_RANGE.0,
        LENGTH_DRIFT_RANGE.1,
        "m",
    ),
    ("cable[i].anchor", -100.0, 100.0, "m"),
    ("cable[i].attachment", -100.0, 100.0, "m"),
    ("cable_properties.axial_stiffness", 1.0, 1e10, "N"),
    ("limits.u_max", 0.0, taut_core::control::FORCE_MAX, "N"),
    ("drive.drum_diameter", 1e-3, 2.0, "m"),
    ("drive.helix_pitch", 0.0, 0.1, "m"),
    ("drive.gear_ratio", 1e-2, 1e4, ""),
    ("drive.max_motor_speed_rpm", 1e-3, 1e5, "rpm"),
    ("drive.max_motor_acceleration_rpm_per_s", 1e-3, 1e8, "rpm/s"),
    ("drive.speed_loop_time_constant", 1e-6, 10.0, "s"),
    ("drive.force_kp", 0.0, 10.0, "(m/s)/N"),
    ("drive.force_ki", 0.0, 1e3, "(m/s)/(N·s)"),
    (
        "control.period",
        taut_core::control::PERIOD_MIN,
        taut_core::control::PERIOD_MAX,
        "s",
    ),
    (
        "gains (every vector entry)",
        0.0,
        taut_core::control::GAIN_MAX,
        "",
    ),
    ("gains.gamma1", 0.0, taut_core::control::EXPONENT_MAX, ""),
    ("gains.rho", 0.0, taut_core::control::EXPONENT_MAX, ""),
    (
        "compliance.stiffness",
        0.0,
        taut_core::control::GAIN_MAX,
        "N/m, N·m/rad",
    ),
    ("compliance.damping_ratio", 0.0, 1e3, ""),
    ("compliance.bandwidth", 0.0, 1e6, "rad/s"),
];

/// A broken rule: the field it is about and why.
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    /// Field path, as in the description: `body.mass`, `cable[2].anchor`, `limits.u_min`.
    pub field: String,
    /// The element of an array field the problem is about (e.g. 1 for the y of a point).
    pub element: Option<usize>,
    /// What is wrong, in words a user can act on.
    pub message: String,
}

fn problem(field: impl Into<String>, message: impl Into<String>) -> Problem {
    Problem {
        field: field.into(),
        element: None,
        message: message.into(),
    }
}

fn element_problem(
    field: impl Into<String>,
    element: usize,
    message: impl Into<String>,
) -> Problem {
    Problem {
        field: field.into(),
        element: Some(element),
        message: message.into(),
    }
}

/// Checks every rule; the first one broken, or `Ok`.
pub fn check(robot: &Robot) -> Result<(), Problem> {
    check_name(robot)?;
    check_finite(robot)?;
    check_body(robot)?;
    check_planar(robot)?;
    check_cables(robot)?;
    positive(
        "cable_properties.axial_stiffness",
        robot.cable_stiffness,
        "N",
    )?;
    check_limits(robot)?;
    check_drive(robot)?;
    positive("control.period", robot.control.period, "s")?;
    check_gains(robot)?;
    check_compliance(robot)?;
    check_ranges(robot)?;
    check_home(robot)
}

/// A number as a user reads it: scientific notation when very large or small.
fn short(x: f64) -> String {
    if x != 0.0 && !(1e-3..1e6).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// The range of `key` in [`RANGES`].
fn range(key: &str) -> (f64, f64, &'static str) {
    RANGES
        .iter()
        .find(|r| r.0 == key)
        .map_or((f64::NEG_INFINITY, f64::INFINITY, ""), |r| (r.1, r.2, r.3))
}

/// Every number inside its physical range ([`RANGES`]), in table order; the cable speed
/// the drive limits imply at most [`MAX_CABLE_SPEED`].
fn check_ranges(robot: &Robot) -> Result<(), Problem> {
    // `field` names the error, `key` its range in RANGES.
    let out_of = |field: &str, element: Option<usize>, x: f64, key: &str| {
        let (lo, hi, unit) = range(key);
        if x >= lo && x <= hi {
            return Ok(());
        }
        let name = field.rsplit('.').next().unwrap_or(field);
        let entry = element.map_or_else(String::new, |i| format!("[{i}]"));
        let unit = if unit.is_empty() {
            String::new()
        } else {
            format!(" {unit}")
        };
        Err(Problem {
            field: field.to_string(),
            element,
            message: format!(
                "{name}{entry} = {}{unit} is outside its physical range [{}, {}]{unit} \
                 (docs/description-format.md, \"Ranges\")",
                short(x),
                short(lo),
                short(hi)
            ),
        })
    };
    let scalar = |field: &str, x: f64| out_of(field, None, x, field);
    let vector = |field: &str, xs: &[f64], key: &str| {
        xs.iter()
            .enumerate()
            .try_for_each(|(i, &x)| out_of(field, Some(i), x, key))
    };
    scalar("body.mass", robot.mass)?;
    vector("body.size", &robot.body_size, "body.size")?;
    for (key, (r, c)) in [
        ("xx", (0, 0)),
        ("yy", (1, 1)),
        ("zz", (2, 2)),
        ("xy", (0, 1)),
        ("xz", (0, 2)),
        ("yz", (1, 2)),
    ] {
        let range = if r == c {
            "body.inertia (diagonal)"
        } else {
            "body.inertia (products)"
        };
        out_of(
            &format!("body.inertia.{key}"),
            None,
            robot.inertia[(r, c)],
            range,
        )?;
    }
    vector("home.position", &robot.home[..3], "home.position")?;
    vector("home.orientation", &robot.home[3..], "home.orientation")?;
    scalar("workspace.floor", robot.floor)?;
    if let Some(d) = robot.length_drift {
        scalar("supervision.length_drift", d)?;
    }
    for (i, c) in robot.cables.iter().enumerate() {
        vector(&format!("cable[{i}].anchor"), &c.anchor, "cable[i].anchor")?;
        vector(
            &format!("cable[{i}].attachment"),
            &c.attachment,
            "cable[i].attachment",
        )?;
    }
    scalar("cable_properties.axial_stiffness", robot.cable_stiffness)?;
    scalar("limits.u_max", robot.limits.u_max)?;
    let d = &robot.drive;
    let rpm = 60.0 / (2.0 * std::f64::consts::PI);
    scalar("drive.drum_diameter", d.drum_diameter)?;
    scalar("drive.helix_pitch", d.helix_pitch)?;
    scalar("drive.gear_ratio", d.gear_ratio)?;
    for (field, x) in [
        ("drive.max_motor_speed_rpm", d.max_motor_speed),
        (
            "drive.max_motor_acceleration_rpm_per_s",
            d.max_motor_acceleration,
        ),
    ] {
        // Ranges in rpm (the description's unit), the robot in rad/s.
        out_of(field, None, x * rpm, field)?;
    }
    scalar("drive.speed_loop_time_constant", d.speed_loop_time_constant)?;
    scalar("drive.force_kp", d.force_kp)?;
    scalar("drive.force_ki", d.force_ki)?;
    let cable_speed = d.max_motor_speed / d.gear_ratio * d.effective_radius();
    if cable_speed.is_nan() || cable_speed > MAX_CABLE_SPEED {
        return Err(problem(
            "drive.max_motor_speed_rpm",
            format!(
                "the drive limits give a cable speed of {cable_speed:.4e} m/s \
                 (max_motor_speed / gear_ratio × drum radius), more than {MAX_CABLE_SPEED} m/s"
            ),
        ));
    }
    scalar("control.period", robot.control.period)?;
    for (key, xs) in gain_vectors(robot) {
        vector(&format!("gains.{key}"), xs, "gains (every vector entry)")?;
    }
    scalar("gains.gamma1", robot.gains.gamma1)?;
    scalar("gains.rho", robot.gains.rho)?;
    let c = &robot.compliance;
    vector("compliance.stiffness", &c.stiffness, "compliance.stiffness")?;
    vector(
        "compliance.damping_ratio",
        &c.damping_ratio,
        "compliance.damping_ratio",
    )?;
    vector("compliance.bandwidth", &c.bandwidth, "compliance.bandwidth")?;
    Ok(())
}

/// `[compliance]`: one entry per coordinate, stiffness and bandwidth positive, damping
/// ratio at least 0, the slack floor in [0, u_max).
fn check_compliance(robot: &Robot) -> Result<(), Problem> {
    let n = robot.n();
    let c = &robot.compliance;
    for (key, xs, allow_zero) in [
        ("stiffness", &c.stiffness, false),
        ("damping_ratio", &c.damping_ratio, true),
        ("bandwidth", &c.bandwidth, false),
    ] {
        let field = format!("compliance.{key}");
        if xs.len() != n {
            return Err(problem(
                field,
                format!(
                    "expected one entry per coordinate ({}: {n} entries), found {}",
                    robot.dof.coordinate_names().join(", "),
                    xs.len()
                ),
            ));
        }
        if let Some(i) = xs
            .iter()
            .position(|&x| !x.is_finite() || x < 0.0 || (!allow_zero && x == 0.0))
        {
            let rule = if allow_zero {
                "finite and at least 0"
            } else {
                "finite and positive"
            };
            return Err(element_problem(
                field,
                i,
                format!(
                    "every entry of {key} must be {rule}; the {} entry is {}",
                    robot.dof.coordinate_names()[i],
                    xs[i]
                ),
            ));
        }
    }
    if !(c.slack_floor >= 0.0 && c.slack_floor < robot.limits.u_max) {
        return Err(problem(
            "compliance.slack_floor",
            format!(
                "slack_floor = {} N must be at least 0 and below u_max = {} N",
                c.slack_floor, robot.limits.u_max
            ),
        ));
    }
    Ok(())
}

fn check_name(robot: &Robot) -> Result<(), Problem> {
    let chars = robot.name.chars().count();
    if chars > MAX_NAME_CHARS {
        return Err(problem(
            "name",
            format!(
                "the name has {chars} characters, more than the limit of {MAX_NAME_CHARS} (it \
                 names the generated module and output files)"
            ),
        ));
    }
    let ok = robot.name.starts_with(|c: char| c.is_ascii_alphabetic())
        && robot
            .name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    if ok {
        Ok(())
    } else {
        Err(problem(
            "name",
            format!(
                "\"{}\" cannot name generated code: use a letter followed by letters, digits, \
                 `-` or `_`",
                robot.name.escape_debug()
            ),
        ))
    }
}

/// Every number finite (the loader rejects NaN and infinities already; this guards robots
/// built in code).
fn check_finite(robot: &Robot) -> Result<(), Problem> {
    let scalar = |field: &str, x: f64| {
        if x.is_finite() {
            Ok(())
        } else {
            Err(problem(field, format!("{x} is not a finite number")))
        }
    };
    let vector = |field: &str, xs: &[f64]| match xs.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => Err(element_problem(
            field,
            i,
            format!("{} is not a finite number", xs[i]),
        )),
    };
    scalar("body.mass", robot.mass)?;
    vector("body.size", &robot.body_size)?;
    for (key, (r, c)) in [
        ("xx", (0, 0)),
        ("yy", (1, 1)),
        ("zz", (2, 2)),
        ("xy", (0, 1)),
        ("xz", (0, 2)),
        ("yz", (1, 2)),
    ] {
        scalar(&format!("body.inertia.{key}"), robot.inertia[(r, c)])?;
    }
    vector("home.position", &robot.home[..3])?;
    vector("home.orientation", &robot.home[3..])?;
    for (i, c) in robot.cables.iter().enumerate() {
        vector(&format!("cable[{i}].anchor"), &c.anchor)?;
        vector(&format!("cable[{i}].attachment"), &c.attachment)?;
    }
    scalar("cable_properties.axial_stiffness", robot.cable_stiffness)?;
    scalar("limits.u_min", robot.limits.u_min)?;
    scalar("limits.u_max", robot.limits.u_max)?;
    let d = &robot.drive;
    scalar("drive.drum_diameter", d.drum_diameter)?;
    scalar("drive.helix_pitch", d.helix_pitch)?;
    scalar("drive.gear_ratio", d.gear_ratio)?;
    scalar("drive.max_motor_speed_rpm", d.max_motor_speed)?;
    scalar(
        "drive.max_motor_acceleration_rpm_per_s",
        d.max_motor_acceleration,
    )?;
    scalar("drive.speed_loop_time_constant", d.speed_loop_time_constant)?;
    scalar("drive.force_kp", d.force_kp)?;
    scalar("drive.force_ki", d.force_ki)?;
    scalar("control.period", robot.control.period)?;
    let g = &robot.gains;
    for (key, xs) in gain_vectors(robot) {
        vector(&format!("gains.{key}"), xs)?;
    }
    scalar("gains.gamma1", g.gamma1)?;
    scalar("gains.gamma2", g.gamma2)?;
    scalar("gains.rho", g.rho)
}

fn positive(field: &str, x: f64, unit: &str) -> Result<(), Problem> {
    if x > 0.0 {
        Ok(())
    } else {
        let key = field.rsplit('.').next().unwrap_or(field);
        Err(problem(
            field,
            format!("{key} = {x} {unit} must be positive"),
        ))
    }
}

fn check_body(robot: &Robot) -> Result<(), Problem> {
    if robot.mass.is_nan() || robot.mass <= 0.0 {
        return Err(problem(
            "body.mass",
            format!("mass = {} kg must be positive", robot.mass),
        ));
    }
    if let Some(i) = robot.body_size.iter().position(|&s| s.is_nan() || s <= 0.0) {
        return Err(element_problem(
            "body.size",
            i,
            format!(
                "every extent of the body must be positive; {} is {} m",
                ["x", "y", "z"][i],
                robot.body_size[i]
            ),
        ));
    }
    check_inertia(&robot.inertia)
}

/// Symmetric positive definite: Cholesky succeeds (Sylvester: all leading minors > 0).
fn check_inertia(inertia: &Matrix3<f64>) -> Result<(), Problem> {
    let symmetric = Matrix3::from_fn(|r, c| 0.5 * (inertia[(r, c)] + inertia[(c, r)]));
    if symmetric.cholesky().is_some() {
        return Ok(());
    }
    // For the message only; bounded iterations, so absurd magnitudes cannot hang it.
    let smallest = nalgebra::SymmetricEigen::try_new(symmetric, f64::EPSILON, 1000)
        .map(|e| e.eigenvalues.iter().copied().fold(f64::INFINITY, f64::min));
    let smallest = match smallest {
        Some(x) if x.is_finite() => format!(" (smallest eigenvalue {x:.6e} kg·m²)"),
        _ => String::new(),
    };
    // Name the entry to look at: a non-positive diagonal entry if there is one.
    let diagonal = ["xx", "yy", "zz"]
        .iter()
        .zip(0..)
        .find(|&(_, k)| symmetric[(k, k)].is_nan() || symmetric[(k, k)] <= 0.0);
    let field = match diagonal {
        Some((key, _)) => format!("body.inertia.{key}"),
        None => "body.inertia".to_string(),
    };
    Err(problem(
        field,
        format!(
            "the inertia matrix [[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]] is not positive \
             definite{smallest}"
        ),
    ))
}

/// A planar robot is the spatial one held in its plane: the inactive pose coordinates and
/// the out-of-plane coordinates of every point are zero.
fn check_planar(robot: &Robot) -> Result<(), Problem> {
    if robot.dof != Dof::PlanarXz {
        return Ok(());
    }
    let names = ["x", "y", "z", "roll", "pitch", "yaw"];
    for k in [coord::Y, coord::ALPHA, coord::GAMMA] {
        if robot.home[k] != 0.0 {
            let (field, element) = if k < 3 {
                ("home.position", k)
            } else {
                ("home.orientation", k - 3)
            };
            return Err(element_problem(
                field,
                element,
                format!(
                    "a planar-xz robot moves in x, z and pitch only: the home {} must be 0, \
                     not {}",
                    names[k], robot.home[k]
                ),
            ));
        }
    }
    for (i, c) in robot.cables.iter().enumerate() {
        for (key, point) in [("anchor", c.anchor), ("attachment", c.attachment)] {
            if point[1] != 0.0 {
                return Err(element_problem(
                    format!("cable[{i}].{key}"),
                    1,
                    format!(
                        "a planar-xz robot lies in the x–z plane: the {key}'s y must be 0, not \
                         {} m",
                        point[1]
                    ),
                ));
            }
        }
    }
    Ok(())
}

fn check_cables(robot: &Robot) -> Result<(), Problem> {
    let (m, n) = (robot.m(), robot.n());
    if m > MAX_CABLES {
        return Err(problem(
            "cable",
            format!("{m} cables, more than the limit of {MAX_CABLES}"),
        ));
    }
    if m < n + 1 {
        return Err(problem(
            "cable",
            format!(
                "a {} robot (n = {n}) needs at least n + 1 = {} cables to keep them all taut; \
                 found {m}",
                robot.dof.name(),
                n + 1
            ),
        ));
    }
    for (i, c) in robot.cables.iter().enumerate() {
        if c.name.trim().is_empty() {
            return Err(problem(format!("cable[{i}].name"), "cable name is empty"));
        }
        let chars = c.name.chars().count();
        if chars > MAX_CABLE_NAME_CHARS {
            return Err(problem(
                format!("cable[{i}].name"),
                format!(
                    "the cable name has {chars} characters, more than the limit of \
                     {MAX_CABLE_NAME_CHARS}"
                ),
            ));
        }
        if let Some(j) = robot.cables[..i].iter().position(|d| d.name == c.name) {
            return Err(problem(
                format!("cable[{i}].name"),
                format!("cable name \"{}\" is already used by cable[{j}]", c.name),
            ));
        }
    }
    for (i, c) in robot.cables.iter().enumerate() {
        for (j, d) in robot.cables[..i].iter().enumerate() {
            let distance = distance(&c.anchor, &d.anchor);
            if distance.is_nan() || distance < COINCIDENT_ANCHORS {
                return Err(problem(
                    format!("cable[{i}].anchor"),
                    format!(
                        "anchor of cable \"{}\" coincides with the anchor of cable[{j}] \
                         (\"{}\"): {distance:e} m apart, less than {COINCIDENT_ANCHORS:e} m",
                        c.name, d.name
                    ),
                ));
            }
        }
    }
    Ok(())
}

fn distance(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    // hypot-style scaling would be overkill: the coordinates are finite and physical.
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

fn check_limits(robot: &Robot) -> Result<(), Problem> {
    let Limits { u_min, u_max } = robot.limits;
    if u_min.is_nan() || u_min < 0.0 {
        return Err(problem(
            "limits.u_min",
            format!("u_min = {u_min} N must be at least 0 (cables can only pull)"),
        ));
    }
    if u_max.is_nan() || u_min >= u_max {
        return Err(problem(
            "limits.u_min",
            format!("u_min = {u_min} N must be below u_max = {u_max} N"),
        ));
    }
    Ok(())
}

fn check_drive(robot: &Robot) -> Result<(), Problem> {
    let d = &robot.drive;
    positive("drive.drum_diameter", d.drum_diameter, "m")?;
    if d.helix_pitch.is_nan() || d.helix_pitch < 0.0 {
        return Err(problem(
            "drive.helix_pitch",
            format!("helix_pitch = {} m must be at least 0", d.helix_pitch),
        ));
    }
    if d.encoder_counts == 0 {
        return Err(problem(
            "drive.encoder_counts",
            "encoder_counts must be a positive integer",
        ));
    }
    positive("drive.gear_ratio", d.gear_ratio, "")?;
    // Reported in the description's own unit, rpm.
    let rpm = 60.0 / (2.0 * std::f64::consts::PI);
    positive("drive.max_motor_speed_rpm", d.max_motor_speed * rpm, "rpm")?;
    positive(
        "drive.max_motor_acceleration_rpm_per_s",
        d.max_motor_acceleration * rpm,
        "rpm/s",
    )?;
    positive(
        "drive.speed_loop_time_constant",
        d.speed_loop_time_constant,
        "s",
    )?;
    for (field, x) in [
        ("drive.force_kp", d.force_kp),
        ("drive.force_ki", d.force_ki),
    ] {
        if x.is_nan() || x < 0.0 {
            let key = &field[6..];
            return Err(problem(field, format!("{key} = {x} must be at least 0")));
        }
    }
    Ok(())
}

/// The gain vectors with their keys, in description order.
fn gain_vectors(robot: &Robot) -> [(&'static str, &[f64]); 10] {
    let g = &robot.gains;
    [
        ("alpha", &g.alpha),
        ("beta", &g.beta),
        ("alpha_bar", &g.alpha_bar),
        ("beta_bar", &g.beta_bar),
        ("beta1", &g.beta1),
        ("beta2", &g.beta2),
        ("epsilon_bar", &g.epsilon_bar),
        ("gamma_bar", &g.gamma_bar),
        ("k1", &g.k1),
        ("k2", &g.k2),
    ]
}

fn check_gains(robot: &Robot) -> Result<(), Problem> {
    let n = robot.n();
    let g = &robot.gains;
    for (key, xs) in gain_vectors(robot) {
        let field = format!("gains.{key}");
        if xs.len() != n {
            return Err(problem(
                field,
                format!(
                    "expected one entry per coordinate ({}: {n} entries), found {}",
                    robot.dof.coordinate_names().join(", "),
                    xs.len()
                ),
            ));
        }
        // ε̄ bounds |ḟ| and may be 0; every other gain must be positive (paper Section III).
        let allow_zero = key == "epsilon_bar";
        if let Some(i) = xs
            .iter()
            .position(|&x| x.is_nan() || x < 0.0 || (!allow_zero && x == 0.0))
        {
            let rule = if allow_zero { "at least 0" } else { "positive" };
            return Err(element_problem(
                field,
                i,
                format!(
                    "every entry of {key} must be {rule}; the {} entry is {}",
                    robot.dof.coordinate_names()[i],
                    xs[i]
                ),
            ));
        }
    }
    if !(g.gamma2 > 1.0 && g.gamma2 < 2.0) {
        return Err(problem(
            "gains.gamma2",
            format!("gamma2 = {} must lie strictly between 1 and 2", g.gamma2),
        ));
    }
    if g.gamma1.is_nan() || g.gamma1 <= g.gamma2 {
        return Err(problem(
            "gains.gamma1",
            format!(
                "gamma1 = {} must be greater than gamma2 = {}",
                g.gamma1, g.gamma2
            ),
        ));
    }
    positive("gains.rho", g.rho, "")
}

/// Static load of gravity on the active coordinates: `G = (0, 0, m g, 0, 0, 0)` restricted.
fn gravity_wrench(robot: &Robot) -> DVector<f64> {
    let mut full = [0.0; 6];
    full[coord::Z] = robot.mass * robot.gravity;
    DVector::from_iterator(robot.n(), robot.dof.active().iter().map(|&k| full[k]))
}

fn check_home(robot: &Robot) -> Result<(), Problem> {
    for (i, s) in cable_states(robot, &robot.home).iter().enumerate() {
        if s.length.is_nan() || s.length < ZERO_CABLE_LENGTH {
            return Err(problem(
                format!("cable[{i}].anchor"),
                format!(
                    "cable \"{}\" has zero length at the home pose ({:e} m): its anchor \
                     coincides with its attachment point",
                    robot.cables[i].name, s.length
                ),
            ));
        }
    }
    let q = robot.home_coordinates();
    let j = jacobian(robot, &q);
    check_rank(robot, &j)?;
    let g = gravity_wrench(robot);
    if !is_wrench_feasible(&j, &g, robot.limits) {
        return Err(problem(
            "home.position",
            format!(
                "the home pose is not wrench-feasible: no cable forces in [u_min, u_max] = \
                 [{}, {}] N hold the body's weight m·g = {:.4} N there (−Jᵀu = G has no \
                 solution in the box)",
                robot.limits.u_min,
                robot.limits.u_max,
                robot.mass * robot.gravity
            ),
        ));
    }
    Ok(())
}

fn check_rank(robot: &Robot, j: &DMatrix<f64>) -> Result<(), Problem> {
    let n = robot.n();
    if j.iter().any(|x| !x.is_finite()) {
        return Err(problem(
            "cable",
            "the Jacobian at the home pose is not finite: the geometry is degenerate",
        ));
    }
    // A bounded iteration count: no input can make the decomposition hang.
    let svd = nalgebra::SVD::try_new(j.clone(), false, true, f64::EPSILON, 1000);
    let Some(svd) = svd else {
        return Err(problem(
            "cable",
            "the Jacobian at the home pose could not be decomposed: the geometry is degenerate",
        ));
    };
    let largest = svd.singular_values.iter().copied().fold(0.0, f64::max);
    let rank = svd
        .singular_values
        .iter()
        .filter(|&&s| s > RANK_TOLERANCE * largest)
        .count();
    if rank == n && largest > 0.0 {
        return Ok(());
    }
    // The direction the cables cannot resist: the right singular vector of the smallest σ.
    let (k_min, _) =
        svd.singular_values
            .iter()
            .enumerate()
            .fold(
                (0, f64::INFINITY),
                |best, (k, &s)| {
                    if s < best.1 { (k, s) } else { best }
                },
            );
    let direction = svd
        .v_t
        .as_ref()
        .map(|vt| {
            let names = robot.dof.coordinate_names();
            let row = vt.row(k_min);
            names
                .iter()
                .zip(row.iter())
                .filter(|(_, x)| x.abs() > 1e-6)
                .map(|(name, x)| format!("{name}: {x:.3}"))
                .collect::<Vec<_>>()
                .join(", ")
        })
        .unwrap_or_default();
    Err(problem(
        "cable",
        format!(
            "the Jacobian at the home pose has rank {rank} < n = {n}: the cables cannot \
             resist motion along ({direction}); spread the anchors or attachments"
        ),
    ))
}
