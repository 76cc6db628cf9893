//! The generated crate's registry and its `RobotModel` adapters: every description is
//! registered, the adapters check slice lengths instead of panicking, and they return what
//! the fixed-size functions and the derived programs compute.

use std::path::{Path, PathBuf};

use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use taut_core::model::{DimensionError, RobotModel};
use taut_modelgen::codegen::{Function, RobotCode};
use taut_modelgen::emit;

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("modelgen lies inside the workspace")
        .to_path_buf()
}

/// Each registered model with its description and derived code.
fn models() -> Vec<(&'static dyn RobotModel, taut_model::Robot, RobotCode)> {
    let root = workspace_root();
    emit::descriptions(&root)
        .unwrap_or_else(|e| panic!("{e}"))
        .iter()
        .map(|path| {
            let robot = taut_model::load(path).unwrap_or_else(|e| panic!("{e}"));
            let code = taut_modelgen::derive::robot_code(&robot, "x").expect("derives");
            let model = taut_generated::by_name(&robot.name)
                .unwrap_or_else(|| panic!("{} is not registered", robot.name));
            (model, robot, code)
        })
        .collect()
}

fn function<'a>(code: &'a RobotCode, name: &str) -> &'a Function {
    code.functions
        .iter()
        .find(|f| f.name == name)
        .unwrap_or_else(|| panic!("{} has no {name}", code.robot))
}

fn random_q(robot: &taut_model::Robot, rng: &mut SmallRng) -> Vec<f64> {
    let home = robot.home_coordinates();
    (0..robot.n())
        .map(|k| {
            let spread = if robot.dof.is_angle(k) { 0.2 } else { 0.08 };
            home[k] + rng.random_range(-spread..spread)
        })
        .collect()
}

fn random(len: usize, rng: &mut SmallRng) -> Vec<f64> {
    (0..len).map(|_| rng.random_range(-1.0..1.0)).collect()
}

fn assert_close(what: &str, got: &[f64], want: &[f64]) {
    assert_eq!(got.len(), want.len(), "{what}: lengths");
    let scale = want.iter().fold(1.0f64, |s, w| s.max(w.abs()));
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(
            (g - w).abs() <= 1e-12 * scale,
            "{what}[{k}]: generated {g}, program {w}"
        );
    }
}

#[test]
fn every_description_is_registered_once_in_module_order() {
    let root = workspace_root();
    let mut names: Vec<(String, String)> = emit::descriptions(&root)
        .unwrap_or_else(|e| panic!("{e}"))
        .iter()
        .map(|p| {
            let robot = taut_model::load(p).unwrap_or_else(|e| panic!("{e}"));
            (robot.name.replace('-', "_"), robot.name)
        })
        .collect();
    names.sort();
    let expected: Vec<&str> = names.iter().map(|(_, n)| n.as_str()).collect();
    assert_eq!(taut_generated::ROBOTS, expected.as_slice());
    assert_eq!(taut_generated::MODELS.len(), expected.len());
    for (model, name) in taut_generated::MODELS.iter().zip(&expected) {
        assert_eq!(model.name(), *name);
    }
    assert!(taut_generated::by_name("no-such-robot").is_none());
}

/// What a controller's visit reports: its dimensions and default parameters' period.
struct Dims;

impl taut_core::control::ControllerVisitor for Dims {
    type Output = (usize, usize, f64);
    fn visit<const N: usize, const M: usize, C: taut_core::control::CableController<N, M>>(
        self,
        controller: C,
    ) -> Self::Output {
        (N, M, controller.period())
    }
}

#[test]
fn every_robot_has_its_compiled_controller_behind_the_dimension_dispatch() {
    // The runtime sees compiled controllers only through `controller` (type-erased by
    // dimensions): every robot must be there, with its own dimensions and defaults, and
    // the hash it was generated from.
    for (_, robot, _) in models() {
        let erased = taut_generated::controller(&robot.name)
            .unwrap_or_else(|| panic!("{}: no erased controller", robot.name));
        assert_eq!(
            (erased.n(), erased.m()),
            (robot.n(), robot.m()),
            "{}",
            robot.name
        );
        let by_type = taut_generated::visit_controller(&robot.name, Dims).expect("registered");
        assert_eq!(erased.visit(Dims), by_type, "{}", robot.name);
        assert_eq!(
            taut_generated::source_hash(&robot.name),
            Some(robot.source_hash),
            "{}: generated from this description",
            robot.name
        );
    }
    assert!(taut_generated::controller("no-such-robot").is_none());
    assert!(taut_generated::source_hash("no-such-robot").is_none());
}

#[test]
fn adapters_reject_wrong_lengths_and_leave_out_untouched() {
    for (model, _, _) in models() {
        let (n, m) = (model.n(), model.m());
        let q = vec![0.0; n];
        let mut out = vec![7.0; m * n];
        let short = vec![0.0; n - 1];
        assert_eq!(
            model.jacobian(&short, &mut out),
            Err(DimensionError {
                argument: "q",
                expected: n,
                actual: n - 1
            })
        );
        assert_eq!(
            model
                .cable_lengths(&q, &mut out[..m + 1])
                .unwrap_err()
                .argument,
            "out"
        );
        assert_eq!(
            model
                .jacobian_rate(&q, &short, &mut out)
                .unwrap_err()
                .argument,
            "qd"
        );
        assert_eq!(
            model.velocity(&q, &q, &mut out[..n]).unwrap_err().argument,
            "ld"
        );
        assert_eq!(
            model
                .forward_kinematics(&q, &q, &mut out[..n])
                .unwrap_err()
                .argument,
            "lengths"
        );
        assert_eq!(
            model.mass_matrix(&q, &mut out[..n]).unwrap_err(),
            DimensionError {
                argument: "out",
                expected: n * n,
                actual: n
            }
        );
        assert!(
            out.iter().all(|&x| x == 7.0),
            "{}: out was written",
            model.name()
        );
    }
}

#[test]
fn adapters_return_what_the_derived_programs_compute() {
    let mut rng = SmallRng::seed_from_u64(0x7a07);
    for (model, robot, code) in models() {
        let (n, m) = (robot.n(), robot.m());
        for _ in 0..50 {
            let q = random_q(&robot, &mut rng);
            let qd = random(n, &mut rng);
            let ld = random(m, &mut rng);
            let both: Vec<f64> = q.iter().chain(&qd).copied().collect();
            let eval = |name: &str, inputs: &[f64]| function(&code, name).program.eval(inputs);
            let name = model.name();

            let mut out = vec![0.0; m];
            model.cable_lengths(&q, &mut out).unwrap();
            assert_close(&format!("{name} lengths"), &out, &eval("cable_lengths", &q));
            let mut out = vec![0.0; m * n];
            model.jacobian(&q, &mut out).unwrap();
            assert_close(&format!("{name} J"), &out, &eval("jacobian", &q));
            model.jacobian_rate(&q, &qd, &mut out).unwrap();
            let kinematics = eval("kinematics", &both);
            assert_close(&format!("{name} J̇"), &out, &kinematics[m + m * n..]);
            let mut out = vec![0.0; n * n];
            model.mass_matrix(&q, &mut out).unwrap();
            assert_close(&format!("{name} M"), &out, &eval("mass_matrix", &q));
            model.coriolis(&q, &qd, &mut out).unwrap();
            assert_close(&format!("{name} C"), &out, &eval("coriolis", &both));
            let mut out = vec![0.0; n];
            model.gravity(&q, &mut out).unwrap();
            assert_close(&format!("{name} G"), &out, &eval("gravity", &q));
            let q_ld: Vec<f64> = q.iter().chain(&ld).copied().collect();
            model.velocity(&q, &ld, &mut out).unwrap();
            assert_close(&format!("{name} q̇"), &out, &eval("velocity", &q_ld));

            let mut v = vec![0.0; m];
            let has = model.null_space(&q, &mut v).unwrap();
            assert_eq!(has, robot.redundancy() == 1, "{name}");
            if has {
                assert_close(&format!("{name} v"), &v, &eval("null_space", &q));
            }
        }
    }
}

#[test]
fn forward_kinematics_iterates_the_derived_step_from_the_warm_start() {
    let mut rng = SmallRng::seed_from_u64(0xf00d);
    for (model, robot, code) in models() {
        let (n, m) = (robot.n(), robot.m());
        let step = &function(&code, "fk_step").program;
        for _ in 0..20 {
            let truth = random_q(&robot, &mut rng);
            let mut lengths = vec![0.0; m];
            model.cable_lengths(&truth, &mut lengths).unwrap();
            let initial: Vec<f64> = truth.iter().map(|x| x + 0.01).collect();
            let mut q = initial.clone();
            for _ in 0..emit::rust::FK_ITERATIONS {
                let inputs: Vec<f64> = q.iter().chain(&lengths).copied().collect();
                q = step.eval(&inputs);
            }
            let mut out = vec![0.0; n];
            model
                .forward_kinematics(&lengths, &initial, &mut out)
                .unwrap();
            assert_close(&format!("{} fk", model.name()), &out, &q);
            for (got, want) in out.iter().zip(&truth) {
                assert!(
                    (got - want).abs() < 1e-9,
                    "{}: {out:?} vs {truth:?}",
                    model.name()
                );
            }
        }
    }
}
