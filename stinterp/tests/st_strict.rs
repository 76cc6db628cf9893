//! The strict IEC 61131-3 profile: every emitted file of every robot passes it, and each
//! of its rules rejects a hand-made counter-example (an emitted block edited to break
//! exactly that rule), which TwinCAT's tolerant dialect (`Sources::new`) still accepts:
//!
//! - a `;` after every `END_IF` and `END_FOR` ([`Rule::Terminator`]);
//! - named types only in a block's interface ([`Rule::AnonymousType`]);
//! - no name of a block equal to a GVL's, ignoring case ([`Rule::GlobalClash`]).
//!
//! And `Hold`, a `METHOD PRIVATE` of `FB_Controller`, cannot be called from outside.

mod support;

use stinterp::{Rule, Sources};

const ROBOTS: &[&str] = &[
    "paper_config1",
    "paper_config2",
    "planar_6",
    "planar_8",
    "spatial_7",
    "spatial_12",
    "spatial_cube8",
];

/// Every `.TcPOU`/`.TcGVL`/`.TcDUT` of `module`, with `edit` applied to `file`, checked
/// strictly or not.
fn load(
    module: &str,
    strict: bool,
    file: &str,
    edit: &dyn Fn(String) -> String,
) -> Result<stinterp::Program, stinterp::Error> {
    let dir = support::st_dir(module);
    let mut paths: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.extension()
                .is_some_and(|e| e == "TcPOU" || e == "TcGVL" || e == "TcDUT")
        })
        .collect();
    paths.sort();
    let mut sources = if strict {
        Sources::strict()
    } else {
        Sources::new()
    };
    let mut edited = false;
    for path in paths {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let mut text = std::fs::read_to_string(&path).unwrap();
        if name == file {
            let before = text.clone();
            text = edit(text);
            assert_ne!(before, text, "the edit of {file} changed nothing");
            edited = true;
        }
        sources.add_file(&name, &text)?;
    }
    assert!(edited || file.is_empty(), "{file} not found");
    sources.check()
}

/// The rule the strict profile rejects the edit with, after checking that the tolerant
/// dialect accepts it (so the rule, not something else, is what fails).
fn strict_rule(file: &str, edit: &dyn Fn(String) -> String) -> Rule {
    if let Err(e) = load("paper_config1", false, file, edit) {
        panic!("the tolerant dialect rejects the edit too: {e}");
    }
    match load("paper_config1", true, file, edit) {
        Ok(_) => panic!("the strict profile accepted the edit of {file}"),
        Err(e) => {
            eprintln!("rejected as expected: {e}");
            e.rule
        }
    }
}

#[test]
fn every_emitted_file_of_every_robot_passes_the_strict_profile() {
    for module in ROBOTS {
        let program = load(module, true, "", &|t| t).unwrap_or_else(|e| panic!("{module}: {e}"));
        let blocks = program.function_blocks();
        assert!(blocks.len() >= 15, "{module}: {blocks:?}");
        // The DUTs are there and used: the interface of FB_Jacobian is named types.
        let dir = support::st_dir(module);
        for dut in [
            "E_TautStatus",
            "U_LrealBits",
            "T_CoordVector",
            "T_CableVector",
        ] {
            assert!(dir.join(format!("{dut}.TcDUT")).exists(), "{module}: {dut}");
        }
        let jacobian = std::fs::read_to_string(dir.join("FB_Jacobian.TcPOU")).unwrap();
        assert!(jacobian.contains("aPose : T_CoordVector;"), "{module}");
        assert!(jacobian.contains("aJ : T_CableCoordMatrix;"), "{module}");
        assert!(!jacobian.contains("ARRAY["), "{module}: an anonymous array");
    }
}

#[test]
fn a_missing_semicolon_after_end_if_is_rejected() {
    let rule = strict_rule("FB_Jacobian.TcPOU", &|t| t.replacen("END_IF;", "END_IF", 1));
    assert_eq!(rule, Rule::Terminator);
    let rule = strict_rule("F_Max.TcPOU", &|t| t.replacen("END_IF;", "END_IF", 1));
    assert_eq!(rule, Rule::Terminator);
}

#[test]
fn a_missing_semicolon_after_end_for_is_rejected() {
    let rule = strict_rule("FB_ForwardKinematics.TcPOU", &|t| {
        t.replacen("END_FOR;", "END_FOR", 1)
    });
    assert_eq!(rule, Rule::Terminator);
    // Inside a method, and nested in an IF of the controller.
    let rule = strict_rule("FB_Controller.TcPOU", &|t| {
        t.replacen("    END_IF;\nEND_FOR;", "    END_IF\nEND_FOR;", 1)
    });
    assert_eq!(rule, Rule::Terminator);
    let rule = strict_rule("FB_Controller.TcPOU", &|t| {
        let at = t.find("METHOD Reset").expect("Reset");
        let (head, tail) = t.split_at(at);
        format!("{head}{}", tail.replacen("END_FOR;", "END_FOR", 1))
    });
    assert_eq!(rule, Rule::Terminator);
}

#[test]
fn an_anonymous_array_in_an_interface_is_rejected() {
    // An input.
    let rule = strict_rule("FB_Jacobian.TcPOU", &|t| {
        t.replacen("aPose : T_CoordVector;", "aPose : ARRAY[1..3] OF LREAL;", 1)
    });
    assert_eq!(rule, Rule::AnonymousType);
    // An output.
    let rule = strict_rule("FB_Jacobian.TcPOU", &|t| {
        t.replacen(
            "aJ : T_CableCoordMatrix;",
            "aJ : ARRAY[1..4, 1..3] OF LREAL;",
            1,
        )
    });
    assert_eq!(rule, Rule::AnonymousType);
    // A method's input.
    let rule = strict_rule("FB_Controller.TcPOU", &|t| {
        t.replacen(
            "aStart : T_CoordVector;",
            "aStart : ARRAY[1..GVL_Robot.nCoordinates] OF LREAL;",
            1,
        )
    });
    assert_eq!(rule, Rule::AnonymousType);
    // A temporary is no interface: accepted.
    let temp = |t: String| {
        t.replacen(
            "VAR_TEMP\n",
            "VAR_TEMP\n    aX : ARRAY[1..3] OF LREAL;\n",
            1,
        )
    };
    load("paper_config1", true, "FB_Jacobian.TcPOU", &temp).unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn a_name_equal_to_a_gvl_name_ignoring_case_is_rejected() {
    // A temporary named as a GVL constant, in another case.
    let rule = strict_rule("FB_Jacobian.TcPOU", &|t| {
        t.replacen("VAR_TEMP\n", "VAR_TEMP\n    FUMINDEFAULT : LREAL;\n", 1)
    });
    assert_eq!(rule, Rule::GlobalClash);
    // An input of the controller named as the GVL's default (as the emitter once did).
    let rule = strict_rule("FB_Controller.TcPOU", &|t| {
        // Every use (the parameter checks, the limits), the declaration and the comments,
        // but not the formal inputs of the redistribution calls (`fUMin := …`).
        t.replace("fUMin := ", "\u{1}")
            .replace("fUMin", "fumindefault")
            .replace('\u{1}', "fUMin := ")
    });
    assert_eq!(rule, Rule::GlobalClash);
    // A method's variable.
    let rule = strict_rule("FB_Controller.TcPOU", &|t| {
        // Every `nK` of both methods (no other name contains it).
        t.replace("nK", "nCables")
    });
    assert_eq!(rule, Rule::GlobalClash);
}

#[test]
fn hold_is_private_to_the_controller() {
    let program = support::load("paper_config1");
    let mut fb = program.instance("FB_Controller").unwrap();
    let e = fb
        .call_method(&program, "Hold", &[3.0])
        .expect_err("Hold called from outside");
    assert_eq!(e.rule, Rule::Name, "{e}");
    assert!(e.message.contains("PRIVATE"), "{e}");
    // Reset stays public.
    fb.call_method(&program, "Reset", &[0.0, 0.61, 0.0])
        .unwrap_or_else(|e| panic!("{e}"));
    // Another block calling it is rejected when checked.
    let caller = "FUNCTION_BLOCK FB_Caller
VAR
    fbController : FB_Controller;
END_VAR";
    let body = "fbController.Hold(eFault := E_TautStatus.InputFault);";
    let dir = support::st_dir("paper_config1");
    let mut sources = Sources::strict();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if path
            .extension()
            .is_some_and(|e| e == "TcPOU" || e == "TcGVL" || e == "TcDUT")
        {
            sources
                .add_file(&name, &std::fs::read_to_string(&path).unwrap())
                .unwrap();
        }
    }
    sources.add_pou("FB_Caller", caller, body).unwrap();
    let e = sources.check().expect_err("a call of a PRIVATE method");
    assert_eq!(e.rule, Rule::Name, "{e}");
}

#[test]
fn the_status_is_an_enum_an_int_does_not_fit() {
    // Strict ENUM: assigning an INT to the status is a type error.
    let rule = |t: String| t.replacen("eStatus := eCode;", "eStatus := 3;", 1);
    let e = load("paper_config1", true, "FB_Controller.TcPOU", &rule).unwrap_err();
    assert_eq!(e.rule, Rule::Type, "{e}");
}
