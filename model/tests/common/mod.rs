//! Robots built directly in Rust (independent of the TOML parser) and test helpers.
//!
//! The paper robots copy `robots/paper-config1.toml` and `robots/paper-config2.toml`
//! (anchors, attachments and home converted from mm to m); the spatial robot copies
//! `robots/spatial-cube8.toml`.

#![allow(dead_code)] // each test file uses a different subset

use nalgebra::Matrix3;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use std::path::PathBuf;
use taut_core::Dof;
use taut_model::{Cable, Compliance, Control, Drive, Gains, Law, LengthUnit, Limits, Mode, Robot};

/// Gravitational acceleration of every description, m/s².
pub const GRAVITY: f64 = 9.81;

/// Cables from `(anchor, attachment)` pairs in mm.
pub fn cables_mm(pairs: &[([f64; 3], [f64; 3])]) -> Vec<Cable> {
    pairs
        .iter()
        .enumerate()
        .map(|(i, (a, b))| Cable {
            name: (i + 1).to_string(),
            anchor: a.map(|v| v * 1e-3),
            attachment: b.map(|v| v * 1e-3),
        })
        .collect()
}

/// The paper's drive (Section II, V), as in the paper descriptions.
fn paper_drive() -> Drive {
    let rpm = 2.0 * std::f64::consts::PI / 60.0;
    Drive {
        drum_diameter: 0.025,
        helix_pitch: 0.001,
        encoder_counts: 2048,
        gear_ratio: 1.0,
        max_motor_speed: 1670.0 * rpm,
        max_motor_acceleration: 10000.0 * rpm,
        speed_loop_time_constant: 0.002,
        force_kp: 0.0018,
        force_ki: 0.02,
    }
}

/// The paper's gains (Section V) for (x, z, β).
fn paper_gains() -> Gains {
    Gains {
        alpha: vec![5.0, 5.0, 5.0],
        beta: vec![1.5, 1.5, 1.5],
        alpha_bar: vec![15000.0, 17000.0, 12.0],
        beta_bar: vec![12000.0, 15000.0, 10.0],
        beta1: vec![10.0, 10.0, 10.0],
        beta2: vec![150.0, 150.0, 150.0],
        epsilon_bar: vec![0.1, 0.001, 0.001],
        gamma_bar: vec![0.1, 0.001, 0.01],
        gamma1: 7.0 / 3.0,
        gamma2: 5.0 / 3.0,
        k1: vec![0.5, 0.5, 0.05],
        k2: vec![5.0, 5.0, 0.5],
        rho: 0.5,
    }
}

fn paper_compliance() -> Compliance {
    Compliance {
        stiffness: vec![2000.0, 2000.0, 25.0],
        damping_ratio: vec![1.0; 3],
        bandwidth: vec![10.0; 3],
        bandwidth_given: true,
        slack_floor: 2.0,
        observer_measured: true,
    }
}

fn control() -> Control {
    Control {
        period: 0.001,
        mode: Mode::Paper,
        law: Law::Integral,
        sliding_length_unit: LengthUnit::Millimetre,
    }
}

/// The paper's planar robot with half-width `half_width` and height `height` (mm) of the
/// anchor rectangle.
fn paper(name: &str, half_width: f64, height: f64) -> Robot {
    let w = half_width;
    let h = height;
    Robot {
        name: name.to_string(),
        source: PathBuf::from(format!("robots/{name}.toml")),
        source_hash: 0,
        floor: 0.0,
        length_drift: None,
        dof: Dof::PlanarXz,
        cables: cables_mm(&[
            ([-w, 0.0, h], [-100.0, 0.0, 100.0]),
            ([w, 0.0, h], [100.0, 0.0, 100.0]),
            ([-w, 0.0, 0.0], [-100.0, 0.0, -100.0]),
            ([w, 0.0, 0.0], [100.0, 0.0, -100.0]),
        ]),
        mass: 7.8,
        inertia: Matrix3::from_diagonal(&nalgebra::Vector3::new(0.04500665, 0.0955039, 0.0885105)),
        body_size: [0.327, 0.171, 0.200],
        home: [0.0, 0.0, h * 0.5e-3, 0.0, 0.0, 0.0],
        limits: Limits {
            u_min: 15.0,
            u_max: 120.0,
        },
        cable_stiffness: 20000.0,
        drive: paper_drive(),
        control: control(),
        gains: paper_gains(),
        compliance: paper_compliance(),
        gravity: GRAVITY,
    }
}

/// `robots/paper-config1.toml`: anchors at x = ±549.5 mm, z = 0 and 1220 mm.
pub fn paper_config1() -> Robot {
    paper("paper-config1", 549.5, 1220.0)
}

/// `robots/paper-config2.toml`: anchors at x = ±1159.5 mm, z = 0 and 1747 mm.
pub fn paper_config2() -> Robot {
    paper("paper-config2", 1159.5, 1747.0)
}

/// A spatial robot with the given cables (m) and the cube frame's body and limits.
pub fn spatial_with_cables(cables: Vec<Cable>) -> Robot {
    // Box body 0.3 × 0.3 × 0.2 m, 5 kg: I = m (a² + b²) / 12.
    let mass = 5.0;
    let (a, b, c) = (0.3_f64, 0.3_f64, 0.2_f64);
    let inertia = Matrix3::from_diagonal(&nalgebra::Vector3::new(
        mass * (b * b + c * c) / 12.0,
        mass * (a * a + c * c) / 12.0,
        mass * (a * a + b * b) / 12.0,
    ));
    Robot {
        name: "spatial-cube8".to_string(),
        source: PathBuf::from("robots/spatial-cube8.toml"),
        source_hash: 0,
        floor: 0.0,
        length_drift: None,
        dof: Dof::Spatial,
        cables,
        mass,
        inertia,
        body_size: [a, b, c],
        home: [0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
        limits: Limits {
            u_min: 15.0,
            u_max: 120.0,
        },
        cable_stiffness: 20000.0,
        drive: paper_drive(),
        control: control(),
        gains: Gains {
            alpha: vec![5.0; 6],
            beta: vec![1.5; 6],
            alpha_bar: vec![15000.0, 15000.0, 17000.0, 12.0, 12.0, 12.0],
            beta_bar: vec![12000.0, 12000.0, 15000.0, 10.0, 10.0, 10.0],
            beta1: vec![10.0; 6],
            beta2: vec![150.0; 6],
            epsilon_bar: vec![0.1, 0.1, 0.001, 0.001, 0.001, 0.001],
            gamma_bar: vec![0.1, 0.1, 0.001, 0.01, 0.01, 0.01],
            gamma1: 7.0 / 3.0,
            gamma2: 5.0 / 3.0,
            k1: vec![0.5, 0.5, 0.5, 0.05, 0.05, 0.05],
            k2: vec![5.0, 5.0, 5.0, 0.5, 0.5, 0.5],
            rho: 0.5,
        },
        compliance: Compliance {
            stiffness: vec![2000.0, 2000.0, 2000.0, 25.0, 25.0, 25.0],
            damping_ratio: vec![1.0; 6],
            bandwidth: vec![10.0; 6],
            bandwidth_given: true,
            slack_floor: 2.0,
            observer_measured: true,
        },
        gravity: GRAVITY,
    }
}

/// A fixed-seed generator for reproducible random tests.
pub fn rng(seed: u64) -> SmallRng {
    SmallRng::seed_from_u64(seed)
}

/// A random pose (generalized coordinates) around home: each length within ±`dp` m, each
/// angle within ±`da` rad.
pub fn random_pose(robot: &Robot, rng: &mut SmallRng, dp: f64, da: f64) -> Vec<f64> {
    let home = robot.home_coordinates();
    home.iter()
        .enumerate()
        .map(|(k, &h)| {
            let d = if robot.dof.is_angle(k) { da } else { dp };
            h + rng.random_range(-d..=d)
        })
        .collect()
}

/// A random vector with entries in ±`scale`.
pub fn random_vector(n: usize, rng: &mut SmallRng, scale: f64) -> Vec<f64> {
    (0..n).map(|_| rng.random_range(-scale..=scale)).collect()
}

/// `robots/spatial-cube8.toml`: a 5 kg box (0.3 × 0.3 × 0.2 m) in a 2 m cube frame; top
/// cables to the bottom body corners on the opposite y side, floor cables to the top body
/// corners on the same side.
pub fn spatial_cube8() -> Robot {
    let mut cables = Vec::new();
    let corners = [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)];
    for (sx, sy) in corners {
        cables.push((
            [1000.0 * sx, 1000.0 * sy, 2000.0],
            [150.0 * sx, -150.0 * sy, -100.0],
        ));
    }
    for (sx, sy) in corners {
        cables.push((
            [1000.0 * sx, 1000.0 * sy, 0.0],
            [150.0 * sx, 150.0 * sy, 100.0],
        ));
    }
    spatial_with_cables(cables_mm(&cables))
}

/// The three test robots.
pub fn all_robots() -> Vec<Robot> {
    vec![paper_config1(), paper_config2(), spatial_cube8()]
}
