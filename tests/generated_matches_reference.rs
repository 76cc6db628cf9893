//! The checked-in generated code (taut-generated) equals the numeric reference model
//! (taut-model) on random poses, for every robot in `robots/`: lengths, J, J̇, M, C, G to
//! 1e-12 relative; the null-space vector annihilates Jᵀ; forward kinematics recovers the
//! pose; the velocity estimate inverts J.

use nalgebra::{DMatrix, DVector};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use std::path::Path;
use taut_core::model::RobotModel;
use taut_model::{Robot, dynamics, fk, kinematics};

const POSES: usize = 10_000;

fn robot(name: &str) -> Robot {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("robots/{name}.toml"));
    taut_model::load(&path).expect("description loads")
}

fn models() -> Vec<(&'static dyn RobotModel, Robot)> {
    taut_generated::ROBOTS
        .iter()
        .map(|name| {
            let model = taut_generated::by_name(name).expect("registered");
            (model, robot(name))
        })
        .collect()
}

/// A random pose near home: positions within ±0.12 m, angles within ±0.3 rad.
fn random_q(robot: &Robot, rng: &mut SmallRng) -> Vec<f64> {
    let home = robot.home_coordinates();
    (0..robot.n())
        .map(|k| {
            let spread = if robot.dof.is_angle(k) { 0.3 } else { 0.12 };
            home[k] + rng.random_range(-spread..spread)
        })
        .collect()
}

fn random_rate(n: usize, rng: &mut SmallRng) -> Vec<f64> {
    (0..n).map(|_| rng.random_range(-1.0..1.0)).collect()
}

fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
        .collect()
}

/// `max |a − b| ≤ tol · max(1, max |b|)`.
fn assert_close(what: &str, a: &[f64], b: &[f64], tol: f64) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    let scale = b.iter().fold(1.0_f64, |s, v| s.max(v.abs()));
    let err = a
        .iter()
        .zip(b)
        .fold(0.0_f64, |e, (x, y)| e.max((x - y).abs()));
    assert!(
        err <= tol * scale,
        "{what}: error {err:e} > {tol:e} · {scale}\n generated {a:?}\n reference {b:?}"
    );
}

#[test]
fn every_robot_in_robots_is_generated() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots");
    let mut described: Vec<String> = std::fs::read_dir(dir)
        .expect("robots/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| robot(p.file_stem().unwrap().to_str().unwrap()).name)
        .collect();
    described.sort();
    let mut generated: Vec<String> = taut_generated::ROBOTS
        .iter()
        .map(|s| s.to_string())
        .collect();
    generated.sort();
    assert_eq!(described, generated);
}

#[test]
fn generated_kinematics_and_dynamics_equal_the_reference_model() {
    for (model, robot) in models() {
        let (n, m) = (robot.n(), robot.m());
        assert_eq!((model.n(), model.m()), (n, m));
        let mut rng = SmallRng::seed_from_u64(21);
        let (mut l, mut j, mut jd) = (vec![0.0; m], vec![0.0; m * n], vec![0.0; m * n]);
        let (mut mm, mut c, mut g) = (vec![0.0; n * n], vec![0.0; n * n], vec![0.0; n]);
        let name = robot.name.as_str();
        for _ in 0..POSES {
            let q = random_q(&robot, &mut rng);
            let qd = random_rate(n, &mut rng);
            model.cable_lengths(&q, &mut l).unwrap();
            model.jacobian(&q, &mut j).unwrap();
            model.jacobian_rate(&q, &qd, &mut jd).unwrap();
            model.mass_matrix(&q, &mut mm).unwrap();
            model.coriolis(&q, &qd, &mut c).unwrap();
            model.gravity(&q, &mut g).unwrap();
            assert_close(
                &format!("{name} l"),
                &l,
                kinematics::lengths(&robot, &q).as_slice(),
                1e-12,
            );
            assert_close(
                &format!("{name} J"),
                &j,
                &row_major(&kinematics::jacobian(&robot, &q)),
                1e-12,
            );
            assert_close(
                &format!("{name} J̇"),
                &jd,
                &row_major(&kinematics::jacobian_rate(&robot, &q, &qd)),
                1e-12,
            );
            assert_close(
                &format!("{name} M"),
                &mm,
                &row_major(&dynamics::mass_matrix(&robot, &q)),
                1e-12,
            );
            assert_close(
                &format!("{name} C"),
                &c,
                &row_major(&dynamics::coriolis(&robot, &q, &qd)),
                1e-12,
            );
            assert_close(
                &format!("{name} G"),
                &g,
                dynamics::gravity(&robot, &q).as_slice(),
                1e-12,
            );
        }
    }
}

#[test]
fn generated_null_space_vector_annihilates_the_reference_jacobian_transpose() {
    for (model, robot) in models() {
        let m = robot.m();
        let mut v = vec![0.0; m];
        let mut rng = SmallRng::seed_from_u64(22);
        let q = random_q(&robot, &mut rng);
        let has = model.null_space(&q, &mut v).unwrap();
        assert_eq!(has, robot.redundancy() == 1, "{}", robot.name);
        if !has {
            continue;
        }
        for _ in 0..POSES {
            let q = random_q(&robot, &mut rng);
            model.null_space(&q, &mut v).unwrap();
            let jtv = kinematics::jacobian(&robot, &q).transpose() * DVector::from_column_slice(&v);
            let scale = v.iter().fold(0.0_f64, |s, x| s.max(x.abs()));
            assert!(
                scale > 1e-6 && jtv.amax() <= 1e-12 * scale,
                "{}: Jᵀv = {jtv}",
                robot.name
            );
        }
    }
}

#[test]
fn generated_forward_kinematics_recovers_poses_like_the_reference() {
    for (model, robot) in models() {
        let n = robot.n();
        let mut rng = SmallRng::seed_from_u64(23);
        let mut out = vec![0.0; n];
        // The reference's default stops at a 1e-13 m step, which under its Levenberg
        // damping can leave ~1e-12 of error: ask it to converge fully.
        let tight = fk::FkSettings {
            tolerance: 1e-16,
            ..fk::FkSettings::default()
        };
        for _ in 0..POSES {
            let truth = random_q(&robot, &mut rng);
            let lengths = kinematics::lengths(&robot, &truth);
            // Warm start: a pose a few millimetres / centiradians off, as a cycle earlier.
            let start: Vec<f64> = truth
                .iter()
                .enumerate()
                .map(|(k, v)| {
                    v + if robot.dof.is_angle(k) { 0.01 } else { 0.005 }
                        * rng.random_range(-1.0..1.0)
                })
                .collect();
            model
                .forward_kinematics(lengths.as_slice(), &start, &mut out)
                .unwrap();
            let reference = fk::forward_kinematics(&robot, lengths.as_slice(), &start, &tight);
            assert_close(&format!("{} FK vs truth", robot.name), &out, &truth, 1e-12);
            assert_close(
                &format!("{} FK vs reference", robot.name),
                &out,
                reference.q.as_slice(),
                1e-12,
            );
        }
    }
}

#[test]
fn generated_velocity_estimate_equals_the_reference_pseudo_inverse() {
    for (model, robot) in models() {
        let n = robot.n();
        let mut rng = SmallRng::seed_from_u64(24);
        let mut out = vec![0.0; n];
        for _ in 0..POSES {
            let q = random_q(&robot, &mut rng);
            let qd = random_rate(n, &mut rng);
            let ld = kinematics::jacobian(&robot, &q) * DVector::from_column_slice(&qd);
            model.velocity(&q, ld.as_slice(), &mut out).unwrap();
            let reference = fk::velocity_from_cable_rates(&robot, &q, ld.as_slice());
            assert_close(&format!("{} q̇ vs truth", robot.name), &out, &qd, 1e-10);
            assert_close(
                &format!("{} q̇ vs reference", robot.name),
                &out,
                reference.as_slice(),
                1e-10,
            );
        }
    }
}

#[test]
fn wrong_slice_lengths_are_errors_not_panics() {
    for (model, robot) in models() {
        let mut out = vec![0.0; robot.m()];
        let err = model.cable_lengths(&[0.0; 2], &mut out).unwrap_err();
        assert_eq!(
            (err.argument, err.expected, err.actual),
            ("q", robot.n(), 2)
        );
        assert!(out.iter().all(|&v| v == 0.0), "out untouched on error");
        let q = robot.home_coordinates();
        assert!(model.cable_lengths(&q, &mut [0.0; 1]).is_err());
    }
}
