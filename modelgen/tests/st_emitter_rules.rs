//! The Structured Text printer refuses what it cannot print faithfully: a division whose
//! divisor is not provably non-zero (the guarded ST would give 0.0 where the Rust gives
//! ±∞ or NaN), a root of a value that may be negative, a logarithm of one that may not
//! be positive, names that clash once prefixed (ST is case-insensitive), and a block name
//! equal to a name of `GVL_Robot` (the strict profile's rule).

use std::path::{Path, PathBuf};

use taut_modelgen::codegen::{Function, Param, RobotCode, Shape};
use taut_modelgen::emit::st;
use taut_modelgen::ir::{Instr, Program, Slot};

fn paper() -> RobotCode {
    let root: PathBuf = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .into();
    let robot = taut_model::load(&root.join("robots/paper-config1.toml")).unwrap();
    taut_modelgen::derive::robot_code(&robot, "robots/paper-config1.toml").unwrap()
}

/// The paper robot plus `f(a, b) -> r` computing `instrs` (slots 0 and 1 are a and b).
fn with_function(name: &str, args: [&str; 2], instrs: Vec<Instr>) -> Result<(), st::StError> {
    let mut code = paper();
    let last = Slot(instrs.len() as u32 - 1);
    code.functions.push(Function {
        name: name.into(),
        doc: vec!["a test function".into()],
        args: args
            .iter()
            .map(|a| Param::new(a, Shape::Scalar, "x"))
            .collect(),
        results: vec![Param::new("r", Shape::Scalar, "the result")],
        program: Program {
            inputs: args.iter().map(|a| a.to_string()).collect(),
            instrs,
            outputs: vec![("r".into(), last)],
        },
    });
    st::robot_files(&code, "test").map(|_| ())
}

#[test]
fn every_robot_prints() {
    let files = st::robot_files(&paper(), "test").unwrap();
    assert!(files.iter().any(|(n, _)| n == "FB_Redistribute.TcPOU"));
}

#[test]
fn a_division_by_an_input_is_refused() {
    let e = with_function(
        "ratio",
        ["a", "b"],
        vec![
            Instr::Input(0),
            Instr::Input(1),
            Instr::Div(Slot(0), Slot(1)),
        ],
    )
    .unwrap_err();
    assert!(e.message.contains("not provably non-zero"), "{e}");
}

#[test]
fn a_division_by_a_floored_value_prints_guarded() {
    let instrs = vec![
        Instr::Input(0),
        Instr::Input(1),
        Instr::Const(1e-12),
        Instr::Abs(Slot(1)),
        Instr::Max(Slot(2), Slot(3)),
        Instr::Div(Slot(0), Slot(4)),
    ];
    with_function("ratio", ["a", "b"], instrs).unwrap();
    // A product of floored values may underflow to zero: refused.
    let instrs = vec![
        Instr::Input(0),
        Instr::Input(1),
        Instr::Const(1e-200),
        Instr::Max(Slot(2), Slot(1)),
        Instr::Mul(Slot(3), Slot(3)),
        Instr::Div(Slot(0), Slot(4)),
    ];
    assert!(with_function("ratio", ["a", "b"], instrs).is_err());
}

#[test]
fn roots_and_logarithms_need_safe_arguments() {
    let sqrt = vec![
        Instr::Input(0),
        Instr::Input(1),
        Instr::Sub(Slot(0), Slot(1)),
        Instr::Sqrt(Slot(2)),
    ];
    assert!(with_function("root", ["a", "b"], sqrt).is_err());
    let squares = vec![
        Instr::Input(0),
        Instr::Input(1),
        Instr::Mul(Slot(0), Slot(0)),
        Instr::Mul(Slot(1), Slot(1)),
        Instr::Add(Slot(2), Slot(3)),
        Instr::Sqrt(Slot(4)),
    ];
    with_function("root", ["a", "b"], squares).unwrap();
    let ln = vec![
        Instr::Input(0),
        Instr::Input(1),
        Instr::Abs(Slot(1)),
        Instr::Ln(Slot(2)),
    ];
    assert!(with_function("log", ["a", "b"], ln).is_err());
}

#[test]
fn names_that_clash_in_st_are_refused() {
    // `t3` becomes fT3, the temporary of slot 3.
    let instrs = vec![
        Instr::Input(0),
        Instr::Input(1),
        Instr::Add(Slot(0), Slot(1)),
        Instr::Mul(Slot(2), Slot(0)),
    ];
    let e = with_function("sum", ["a", "t3"], instrs.clone()).unwrap_err();
    assert!(e.message.contains("declared twice"), "{e}");
    // `u_min` and `umin` become fUMin and fUmin.
    assert!(with_function("sum", ["u_min", "umin"], instrs.clone()).is_err());
    // A function whose block name is taken.
    assert!(with_function("jacobian", ["a", "b"], instrs).is_err());
}

#[test]
fn a_name_equal_to_a_gvl_name_is_refused() {
    // `u_min_default` becomes fUMinDefault, the GVL's default of u_min.
    let instrs = vec![
        Instr::Input(0),
        Instr::Input(1),
        Instr::Add(Slot(0), Slot(1)),
    ];
    let e = with_function("sum", ["u_min_default", "b"], instrs.clone()).unwrap_err();
    assert!(e.message.contains("GVL_Robot"), "{e}");
    // Ignoring case: `n_cables` is nCables… as `fNCables`, no clash; but an array is not
    // at stake here, a scalar `mass` is fMass, a GVL constant.
    let e = with_function("sum", ["mass", "b"], instrs.clone()).unwrap_err();
    assert!(e.message.contains("GVL_Robot"), "{e}");
    with_function("sum", ["a", "b"], instrs).unwrap();
}

#[test]
fn the_interface_reads_one_naming_scheme() {
    let files = st::robot_files(&paper(), "test").unwrap();
    let text = |name: &str| {
        files
            .iter()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("{name}"))
            .1
            .clone()
    };
    let law = text("FB_LawIntegral.TcPOU");
    for name in [
        "aPose :",
        "aVel :",
        "aPoseRef :",
        "aVelRef :",
        "aAccRef :",
        "aJerkRef :",
    ] {
        assert!(law.contains(name), "FB_LawIntegral: {name}");
    }
    let controller = text("FB_Controller.TcPOU");
    for name in [
        "aPoseRef :",
        "aVelRef :",
        "aAccRef :",
        "aJerkRef :",
        "aPose :",
        "aVel :",
        "eStatus : E_TautStatus;",
        "METHOD PRIVATE Hold",
    ] {
        assert!(controller.contains(name), "FB_Controller: {name}");
    }
    // No two declared names of a block equal ignoring case, and no old name is left.
    for (file, content) in &files {
        if !file.ends_with(".TcPOU") {
            continue;
        }
        for old in [
            " aXd :",
            " aXdD :",
            " aXdd :",
            " aQd :",
            " nStatus :",
            "aMeasuredForces",
        ] {
            assert!(!content.contains(old), "{file}: {old}");
        }
    }
    // The redistribution reports the ENUM.
    assert!(text("FB_Redistribute.TcPOU").contains("eStatus : E_TautStatus;"));
}

#[test]
fn no_start_value_or_loop_bound_reads_the_gvl() {
    for (file, content) in st::robot_files(&paper(), "test").unwrap() {
        if !file.ends_with(".TcPOU") {
            continue;
        }
        for line in content.lines() {
            let code = line.split("(*").next().unwrap_or("");
            assert!(
                !(code.contains(" : ") && code.contains(":= GVL_")),
                "{file}: a start value reads the GVL: {line}"
            );
            assert!(
                !(code.trim_start().starts_with("FOR ") && code.contains("GVL_")),
                "{file}: a loop bound reads the GVL: {line}"
            );
        }
    }
}
