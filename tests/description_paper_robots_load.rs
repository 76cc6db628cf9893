//! Both paper robots load, converted to SI.
mod common;
use common::*;
use std::path::Path;
use std::process::Command;
use taut_core::Dof;
use taut_model::{Law, LengthUnit};

#[test]
fn paper_config1_loads_with_si_values() {
    let robot = taut_model::load(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/robots/paper-config1.toml"
    )))
    .unwrap();
    assert_eq!(robot.name, "paper-config1");
    assert_eq!(robot.dof, Dof::PlanarXz);
    assert_eq!(robot.n(), 3);
    assert_eq!(robot.m(), 4);
    assert_eq!(robot.mass, 7.8);
    assert_eq!(robot.gravity, 9.81);
    assert_eq!(robot.cables[0].name, "1");
    assert_eq!(robot.cables[0].anchor, [-0.5495, 0.0, 1.22]);
    assert_eq!(robot.cables[0].attachment, [-0.1, 0.0, 0.1]);
    assert_eq!(robot.cables[3].anchor, [0.5495, 0.0, 0.0]);
    assert_eq!(robot.home, [0.0, 0.0, 0.61, 0.0, 0.0, 0.0]);
    assert_eq!(robot.body_size, [0.327, 0.171, 0.2]);
    assert_eq!(robot.inertia[(0, 0)], 0.04500665);
    assert_eq!(robot.inertia[(1, 1)], 0.0955039);
    assert_eq!(robot.inertia[(2, 2)], 0.0885105);
    assert_eq!(robot.inertia[(0, 2)], 0.0);
    assert_eq!(robot.cable_stiffness, 20000.0);
    assert_eq!((robot.limits.u_min, robot.limits.u_max), (15.0, 120.0));
    assert_eq!(robot.drive.drum_diameter, 0.025);
    assert_eq!(robot.drive.helix_pitch, 0.001);
    assert_eq!(robot.drive.encoder_counts, 2048);
    assert_eq!(robot.drive.gear_ratio, 1.0);
    // rpm → rad/s: 1670 · 2π / 60 = 174.882 rad/s; 10000 rpm/s = 1047.2 rad/s².
    assert!((robot.drive.max_motor_speed - 174.881_991_05).abs() < 1e-6);
    assert!((robot.drive.max_motor_acceleration - 1_047.197_551_2).abs() < 1e-6);
    assert_eq!(robot.drive.speed_loop_time_constant, 0.002);
    assert_eq!((robot.drive.force_kp, robot.drive.force_ki), (0.0018, 0.02));
    assert_eq!(robot.control.period, 0.001);
    assert_eq!(robot.control.law, Law::Integral);
    assert_eq!(robot.control.sliding_length_unit, LengthUnit::Millimetre);
    assert_eq!(robot.gains.alpha, vec![5.0, 5.0, 5.0]);
    assert_eq!(robot.gains.beta_bar, vec![12000.0, 15000.0, 10.0]);
    assert_eq!(robot.gains.gamma_bar, vec![0.1, 0.001, 0.01]);
    assert_eq!(
        (robot.gains.gamma1, robot.gains.gamma2),
        (7.0 / 3.0, 5.0 / 3.0)
    );
    assert_eq!(robot.gains.rho, 0.5);
    assert_eq!(
        robot.source_hash,
        taut_model::robot::fnv1a64(CONFIG1.as_bytes())
    );
    assert!(robot.source.ends_with("robots/paper-config1.toml"));
}

#[test]
fn paper_config2_loads_with_its_wider_frame() {
    let robot = load(CONFIG2).unwrap();
    assert_eq!(robot.name, "paper-config2");
    assert_eq!((robot.n(), robot.m()), (3, 4));
    assert_eq!(robot.mass, 7.8);
    assert_eq!(robot.cables[0].anchor, [-1.1595, 0.0, 1.747]);
    assert_eq!(robot.cables[3].anchor, [1.1595, 0.0, 0.0]);
    assert_eq!(robot.home, [0.0, 0.0, 0.8735, 0.0, 0.0, 0.0]);
    assert_eq!(robot.drive.drum_diameter, 0.025);
    assert_eq!(
        robot.source_hash,
        taut_model::robot::fnv1a64(CONFIG2.as_bytes())
    );
}

#[test]
fn taut_check_accepts_both_paper_robots() {
    for name in ["paper-config1", "paper-config2"] {
        let path = format!("{}/robots/{name}.toml", env!("CARGO_MANIFEST_DIR"));
        let output = Command::new(env!("CARGO_BIN_EXE_taut"))
            .args(["check", &path])
            .output()
            .expect("run the taut binary");
        assert!(
            output.status.success(),
            "`taut check {path}` failed:\n{}",
            String::from_utf8_lossy(&output.stderr)
        );
    }
}
