//! The derived programs (evaluated by the IR interpreter) equal the numeric reference model
//! of taut-model on random poses: the derivation is right before any emitter prints it.

use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use std::path::Path;
use taut_model::{Robot, dynamics, fk, kinematics};
use taut_modelgen::codegen::{Function, RobotCode};
use taut_modelgen::derive::robot_code;

fn robots() -> Vec<Robot> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    ["paper-config1", "paper-config2", "spatial-cube8"]
        .iter()
        .map(|name| taut_model::load(&root.join(format!("robots/{name}.toml"))).expect("loads"))
        .collect()
}

fn function<'a>(code: &'a RobotCode, name: &str) -> &'a Function {
    code.functions
        .iter()
        .find(|f| f.name == name)
        .unwrap_or_else(|| panic!("{} has no function {name}", code.robot))
}

/// A random pose near home: positions within ±0.12 m (±0.05 m along x for the narrow
/// configuration 1 is not needed: kinematics hold everywhere), angles within ±0.3 rad.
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
        "{what}: error {err:e} > {tol:e} · {scale}\n ours {a:?}\n ref  {b:?}"
    );
}

fn row_major(m: &nalgebra::DMatrix<f64>) -> Vec<f64> {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
        .collect()
}

const POSES: usize = 10_000;

#[test]
fn derived_kinematics_and_dynamics_equal_the_reference_model_on_random_poses() {
    for robot in robots() {
        let code = robot_code(&robot, "robots/x.toml").expect("generates");
        let mut rng = SmallRng::seed_from_u64(7);
        let kin = function(&code, "kinematics");
        let mass = function(&code, "mass_matrix");
        let cor = function(&code, "coriolis");
        let grav = function(&code, "gravity");
        let (n, m) = (robot.n(), robot.m());
        for _ in 0..POSES {
            let q = random_q(&robot, &mut rng);
            let qd = random_rate(n, &mut rng);
            let input: Vec<f64> = q.iter().chain(&qd).copied().collect();
            let out = kin.program.eval(&input);
            let name = &robot.name;
            assert_close(
                &format!("{name} l"),
                &out[..m],
                kinematics::lengths(&robot, &q).as_slice(),
                1e-12,
            );
            assert_close(
                &format!("{name} J"),
                &out[m..m + m * n],
                &row_major(&kinematics::jacobian(&robot, &q)),
                1e-12,
            );
            assert_close(
                &format!("{name} J̇"),
                &out[m + m * n..],
                &row_major(&kinematics::jacobian_rate(&robot, &q, &qd)),
                1e-12,
            );
            assert_close(
                &format!("{name} M"),
                &mass.program.eval(&q),
                &row_major(&dynamics::mass_matrix(&robot, &q)),
                1e-12,
            );
            assert_close(
                &format!("{name} C"),
                &cor.program.eval(&input),
                &row_major(&dynamics::coriolis(&robot, &q, &qd)),
                1e-12,
            );
            assert_close(
                &format!("{name} G"),
                &grav.program.eval(&q),
                dynamics::gravity(&robot, &q).as_slice(),
                1e-12,
            );
        }
    }
}

#[test]
fn planar_robot_has_zero_coriolis_and_constant_mass_matrix_symbolically() {
    let robot = &robots()[0];
    let code = robot_code(robot, "robots/paper-config1.toml").expect("generates");
    // Constant outputs cost no operation at all.
    assert_eq!(function(&code, "coriolis").program.op_count().total(), 0);
    assert_eq!(function(&code, "mass_matrix").program.op_count().total(), 0);
    let c = function(&code, "coriolis")
        .program
        .eval(&[0.3, 0.5, 0.1, 1.0, -2.0, 3.0]);
    assert!(c.iter().all(|&v| v == 0.0));
}

#[test]
fn null_space_vector_annihilates_jacobian_transpose() {
    for robot in robots().into_iter().filter(|r| r.redundancy() == 1) {
        let code = robot_code(&robot, "robots/x.toml").expect("generates");
        let ns = function(&code, "null_space");
        let mut rng = SmallRng::seed_from_u64(11);
        for _ in 0..POSES {
            let q = random_q(&robot, &mut rng);
            let v = ns.program.eval(&q);
            let j = kinematics::jacobian(&robot, &q);
            let jtv = j.transpose() * nalgebra::DVector::from_column_slice(&v);
            let scale = v.iter().fold(0.0_f64, |s, x| s.max(x.abs()));
            assert!(
                scale > 1e-6,
                "{}: v is not zero at a regular pose",
                robot.name
            );
            assert!(jtv.amax() <= 1e-12 * scale, "{}: Jᵀv = {jtv}", robot.name);
        }
    }
}

#[test]
fn generated_forward_kinematics_recovers_random_poses_like_the_reference() {
    for robot in robots() {
        let code = robot_code(&robot, "robots/x.toml").expect("generates");
        let step = function(&code, "fk_step");
        let mut rng = SmallRng::seed_from_u64(5);
        for _ in 0..2_000 {
            let truth = random_q(&robot, &mut rng);
            let lengths = kinematics::lengths(&robot, &truth);
            // Warm start: the pose of a cycle earlier, a few millimetres / milliradians off.
            let mut q: Vec<f64> = truth
                .iter()
                .enumerate()
                .map(|(k, v)| {
                    v + if robot.dof.is_angle(k) { 0.01 } else { 0.005 }
                        * rng.random_range(-1.0..1.0)
                })
                .collect();
            for _ in 0..6 {
                let input: Vec<f64> = q.iter().chain(lengths.iter()).copied().collect();
                q = step.program.eval(&input);
            }
            let reference = fk::forward_kinematics(
                &robot,
                lengths.as_slice(),
                &q,
                &fk::FkSettings {
                    tolerance: 1e-16,
                    ..fk::FkSettings::default()
                },
            );
            assert_close(&format!("{} FK vs truth", robot.name), &q, &truth, 1e-12);
            assert_close(
                &format!("{} FK vs reference", robot.name),
                &q,
                reference.q.as_slice(),
                1e-12,
            );
        }
    }
}

#[test]
fn generated_velocity_estimate_inverts_the_jacobian() {
    for robot in robots() {
        let code = robot_code(&robot, "robots/x.toml").expect("generates");
        let vel = function(&code, "velocity");
        let mut rng = SmallRng::seed_from_u64(9);
        for _ in 0..POSES {
            let q = random_q(&robot, &mut rng);
            let qd = random_rate(robot.n(), &mut rng);
            let ld = kinematics::jacobian(&robot, &q) * nalgebra::DVector::from_column_slice(&qd);
            let input: Vec<f64> = q.iter().chain(ld.iter()).copied().collect();
            let ours = vel.program.eval(&input);
            let reference = fk::velocity_from_cable_rates(&robot, &q, ld.as_slice());
            assert_close(&format!("{} q̇ vs truth", robot.name), &ours, &qd, 1e-10);
            assert_close(
                &format!("{} q̇ vs reference", robot.name),
                &ours,
                reference.as_slice(),
                1e-10,
            );
        }
    }
}

#[test]
fn op_counts_of_the_paper_robot() {
    let robot = &robots()[0];
    let code = robot_code(robot, "robots/paper-config1.toml").expect("generates");
    for f in &code.functions {
        println!("{:14} {}", f.name, f.program.op_count());
    }
    // The l, J, J̇ set: SymForce needs 294 operations for the same outputs.
    let kin = function(&code, "kinematics").program.op_count().total();
    assert!(kin < 294, "kinematics takes {kin} ops");
}
