//! The gate itself is tested: each TwinCAT rule that stinterp enforces rejects a program
//! that breaks it — made by editing the emitted text of a real function block where one
//! exists — and the run-time rules fail the execution. Function-block state survives
//! calls, VAR_TEMP does not, and METHODs run on the instance.

mod support;

use stinterp::{Rule, Sources};

/// The emitted `FB_Jacobian` of the paper robot, as (file name, text).
fn jacobian() -> String {
    std::fs::read_to_string(support::st_dir("paper_config1").join("FB_Jacobian.TcPOU"))
        .expect("the emitted FB_Jacobian")
}

/// Loads the helpers and `text` as FB_Jacobian.TcPOU, and checks them.
fn check_edited(text: &str) -> Result<stinterp::Program, stinterp::Error> {
    let dir = support::st_dir("paper_config1");
    let mut sources = Sources::new();
    for helper in [
        "T_CableCoordMatrix.TcDUT",
        "T_CableVector.TcDUT",
        "T_CoordMatrix.TcDUT",
        "T_CoordVector.TcDUT",
        "U_LrealBits.TcDUT",
        "E_TautStatus.TcDUT",
        "F_IsNaN.TcPOU",
        "F_IsFinite.TcPOU",
        "F_IsPositive.TcPOU",
        "F_IsNegative.TcPOU",
        "F_Max.TcPOU",
        "F_Min.TcPOU",
        "F_Sign.TcPOU",
        "GVL_Robot.TcGVL",
    ] {
        let t = std::fs::read_to_string(dir.join(helper)).unwrap();
        sources.add_file(helper, &t)?;
    }
    sources.add_file("FB_Jacobian.TcPOU", text)?;
    sources.check()
}

fn rule_of(text: &str) -> Rule {
    match check_edited(text) {
        Ok(_) => panic!("the edited program was accepted"),
        Err(e) => {
            eprintln!("rejected as expected: {e}");
            e.rule
        }
    }
}

/// Renames the temporary `fT2` (declared and used) to `name`.
fn rename_temp(text: &str, name: &str) -> String {
    text.replace("fT2,", &format!("{name},"))
        .replace("fT2 ", &format!("{name} "))
        .replace("fT2;", &format!("{name};"))
}

#[test]
fn the_emitted_fb_passes_the_gate_unchanged() {
    let program = check_edited(&jacobian()).unwrap_or_else(|e| panic!("{e}"));
    let mut fb = program.instance("FB_Jacobian").unwrap();
    let out = fb.call(&program, &[0.0, 0.61, 0.0]).unwrap();
    assert_eq!(out.len(), 12);
}

#[test]
fn a_keyword_identifier_is_rejected_case_insensitively() {
    let text = jacobian();
    for keyword in ["dt", "DT", "S", "r", "LN", "min", "Max", "SEL", "tod"] {
        assert_eq!(
            rule_of(&rename_temp(&text, keyword)),
            Rule::Identifier,
            "{keyword}"
        );
    }
    // Not a keyword: accepted.
    if let Err(e) = check_edited(&rename_temp(&text, "fDt")) {
        panic!("{e}");
    }
}

#[test]
fn a_long_identifier_is_rejected() {
    let text = rename_temp(&jacobian(), &format!("f{}", "x".repeat(31)));
    assert_eq!(rule_of(&text), Rule::Identifier);
}

#[test]
fn names_differing_only_in_case_clash() {
    let text = jacobian().replace("fT4, fT6,", "fT4, FT2,");
    assert_eq!(rule_of(&text), Rule::Name);
}

#[test]
fn an_out_of_bounds_index_is_rejected_before_running() {
    let text = jacobian();
    assert!(text.contains("aPose[3]"));
    assert_eq!(
        rule_of(&text.replacen("aPose[3]", "aPose[4]", 1)),
        Rule::OutOfBounds
    );
    assert_eq!(
        rule_of(&text.replacen("aPose[3]", "aPose[0]", 1)),
        Rule::OutOfBounds
    );
    assert_eq!(
        rule_of(&text.replacen("aJ[1, 1]", "aJ[1, 4]", 1)),
        Rule::OutOfBounds
    );
    assert_eq!(
        rule_of(&text.replacen("aJ[1, 1]", "aJ[1]", 1)),
        Rule::OutOfBounds
    );
}

#[test]
fn an_unguarded_division_is_rejected() {
    let text = jacobian();
    let guarded = "IF fT22 <> 0.0 THEN\n    fT23 := 1.0 / fT22;\nELSE\n    fT23 := 0.0;";
    assert!(text.contains(guarded), "the emitted guard");
    // The division alone.
    let bare = text.replacen("IF fT22 <> 0.0 THEN\n", "", 1).replacen(
        "\nELSE\n    fT23 := 0.0; (* never runs: fT22 >= 1.0E-9 > 0 on every input *)\nEND_IF",
        "",
        1,
    );
    assert_eq!(rule_of(&bare), Rule::UnguardedDivision);
    // Guarded by the wrong variable, in the ELSE branch, or by a test that does not
    // exclude zero.
    assert_eq!(
        rule_of(&text.replacen("IF fT22 <> 0.0 THEN", "IF fT21 <> 0.0 THEN", 1)),
        Rule::UnguardedDivision
    );
    assert_eq!(
        rule_of(&text.replacen("IF fT22 <> 0.0 THEN", "IF fT22 > -1.0 THEN", 1)),
        Rule::UnguardedDivision
    );
    let in_else = text.replacen(
        "    fT23 := 1.0 / fT22;\nELSE\n    fT23 := 0.0;",
        "    fT23 := 0.0;\nELSE\n    fT23 := 1.0 / fT22;",
        1,
    );
    assert_eq!(rule_of(&in_else), Rule::UnguardedDivision);
    // The divisor reassigned inside the guard.
    let reassigned = text.replacen(
        "    fT23 := 1.0 / fT22;",
        "    fT22 := 0.0;\n    fT23 := 1.0 / fT22;",
        1,
    );
    assert_eq!(rule_of(&reassigned), Rule::UnguardedDivision);
    // Division by a literal zero.
    assert_eq!(
        rule_of(&text.replacen("1.0 / fT22", "1.0 / 0.0", 1)),
        Rule::UnguardedDivision
    );
    // SEL as a guard evaluates the division anyway.
    let sel = text.replacen(
        "fT23 := 1.0 / fT22;",
        "fT23 := SEL(fT22 <> 0.0, 0.0, 1.0 / fT22);",
        1,
    );
    assert!(matches!(
        rule_of(&sel),
        Rule::Function | Rule::UnguardedDivision
    ));
}

#[test]
fn real_and_other_types_are_rejected() {
    let text = jacobian();
    let real = text.replacen("VAR_TEMP\n", "VAR_TEMP\n    fX : REAL;\n", 1);
    assert_eq!(rule_of(&real), Rule::Type);
    let array = text.replacen("VAR_TEMP\n", "VAR_TEMP\n    aX : ARRAY[1..3] OF REAL;\n", 1);
    assert_eq!(rule_of(&array), Rule::Type);
    let typed = text.replacen("* 0.1;", "* REAL#0.1;", 1);
    assert_eq!(rule_of(&typed), Rule::Type);
    assert!(check_edited(&text.replacen("* 0.1;", "* LREAL#0.1;", 1)).is_ok());
    let dint = text.replacen("VAR_TEMP\n", "VAR_TEMP\n    nX : DINT;\n", 1);
    assert_eq!(rule_of(&dint), Rule::Type);
}

#[test]
fn powers_are_rejected() {
    let text = jacobian();
    assert_eq!(
        rule_of(&text.replacen("fT10 * fT10", "fT10 ** 2.0", 1)),
        Rule::Power
    );
    assert_eq!(
        rule_of(&text.replacen("fT10 * fT10", "EXPT(fT10, 2.0)", 1)),
        Rule::Power
    );
}

#[test]
fn literals_must_be_reals_with_a_point() {
    let text = jacobian();
    assert_eq!(rule_of(&text.replacen("* 0.1;", "* 1;", 1)), Rule::Literal);
    assert_eq!(
        rule_of(&text.replacen("1.0E-18", "1E-18", 1)),
        Rule::Literal
    );
}

/// A program of one FB, declared and implemented by hand.
fn program(declaration: &str, body: &str) -> stinterp::Program {
    let mut s = Sources::new();
    s.add_pou("FB_Test", declaration, body).unwrap();
    s.check().unwrap_or_else(|e| panic!("{e}"))
}

const ONE_IN_ONE_OUT: &str = "FUNCTION_BLOCK FB_Test
VAR_INPUT
    fX : LREAL;
END_VAR
VAR_OUTPUT
    fY : LREAL;
END_VAR
VAR
    aA : ARRAY[1..3] OF LREAL;
    nI : INT;
END_VAR";

#[test]
fn run_time_rules_fail_the_execution() {
    let p = program(ONE_IN_ONE_OUT, "fY := SQRT(fX);");
    let mut fb = p.instance("FB_Test").unwrap();
    assert_eq!(fb.call(&p, &[2.25]).unwrap(), vec![1.5]);
    assert_eq!(
        fb.call(&p, &[-0.0]).unwrap()[0].to_bits(),
        (-0.0f64).to_bits()
    );
    assert_eq!(fb.call(&p, &[-1.0]).unwrap_err().rule, Rule::SqrtOfNegative);

    let p = program(ONE_IN_ONE_OUT, "fY := LN(fX);");
    let mut fb = p.instance("FB_Test").unwrap();
    assert_eq!(fb.call(&p, &[0.0]).unwrap_err().rule, Rule::LnOfNonPositive);
    assert_eq!(
        fb.call(&p, &[-2.0]).unwrap_err().rule,
        Rule::LnOfNonPositive
    );

    let p = program(ONE_IN_ONE_OUT, "fY := fX * 0.0;");
    let mut fb = p.instance("FB_Test").unwrap();
    assert_eq!(
        fb.call(&p, &[f64::INFINITY]).unwrap_err().rule,
        Rule::InvalidOperation
    );
    assert!(
        fb.call(&p, &[f64::NAN]).unwrap()[0].is_nan(),
        "NaN in, NaN out is no exception"
    );

    // An index computed at run time.
    let p = program(
        ONE_IN_ONE_OUT,
        "FOR nI := 1 TO 4 DO\n    aA[nI] := fX;\nEND_FOR\nfY := aA[1];",
    );
    let mut fb = p.instance("FB_Test").unwrap();
    assert_eq!(fb.call(&p, &[1.0]).unwrap_err().rule, Rule::OutOfBounds);

    // The division guard holds at run time too (the check is a backstop: checked code
    // cannot divide by zero).
    let p = program(
        ONE_IN_ONE_OUT,
        "IF fX <> 0.0 THEN\n    fY := 1.0 / fX;\nELSE\n    fY := 0.0;\nEND_IF",
    );
    let mut fb = p.instance("FB_Test").unwrap();
    assert_eq!(fb.call(&p, &[0.0]).unwrap(), vec![0.0]);
    assert_eq!(fb.call(&p, &[-0.0]).unwrap(), vec![0.0]);
    assert_eq!(fb.call(&p, &[4.0]).unwrap(), vec![0.25]);
}

#[test]
fn instance_state_survives_calls_and_temporaries_do_not() {
    let decl = "FUNCTION_BLOCK FB_Test
VAR_INPUT
    fX : LREAL;
END_VAR
VAR_OUTPUT
    fSum : LREAL;
    fTemp : LREAL;
END_VAR
VAR
    fTotal : LREAL := 10.0;
END_VAR
VAR_TEMP
    fT : LREAL;
END_VAR";
    let p = program(
        decl,
        "fT := fT + fX;\nfTotal := fTotal + fX;\nfSum := fTotal;\nfTemp := fT;",
    );
    let mut fb = p.instance("FB_Test").unwrap();
    assert_eq!(fb.call(&p, &[1.0]).unwrap(), vec![11.0, 1.0]);
    assert_eq!(fb.call(&p, &[2.0]).unwrap(), vec![13.0, 2.0]);
    assert_eq!(fb.state(&p), vec![("fTotal".to_string(), vec![13.0])]);
    // A second instance has its own state.
    let mut other = p.instance("FB_Test").unwrap();
    assert_eq!(other.call(&p, &[1.0]).unwrap(), vec![11.0, 1.0]);
}

#[test]
fn methods_run_on_the_instance() {
    let text = "<?xml version=\"1.0\" encoding=\"utf-8\"?>
<TcPlcObject Version=\"1.1.0.1\">
  <POU Name=\"FB_Counter\" Id=\"{00000000-0000-5000-8000-000000000000}\" SpecialFunc=\"None\">
    <Declaration><![CDATA[FUNCTION_BLOCK FB_Counter
VAR_OUTPUT
    fCount : LREAL;
END_VAR
]]></Declaration>
    <Implementation>
      <ST><![CDATA[fCount := fCount + 1.0;]]></ST>
    </Implementation>
    <Method Name=\"Reset\" Id=\"{00000000-0000-5000-8000-000000000001}\">
      <Declaration><![CDATA[METHOD Reset
VAR_INPUT
    fStart : LREAL;
END_VAR
]]></Declaration>
      <Implementation>
        <ST><![CDATA[fCount := fStart;]]></ST>
      </Implementation>
    </Method>
  </POU>
</TcPlcObject>";
    let mut s = Sources::new();
    s.add_file("FB_Counter.TcPOU", text).unwrap();
    let p = s.check().unwrap_or_else(|e| panic!("{e}"));
    let mut fb = p.instance("FB_Counter").unwrap();
    assert_eq!(fb.call(&p, &[]).unwrap(), vec![1.0]);
    assert_eq!(fb.call(&p, &[]).unwrap(), vec![2.0]);
    fb.call_method(&p, "Reset", &[10.0]).unwrap();
    assert_eq!(fb.call(&p, &[]).unwrap(), vec![11.0]);
}

#[test]
fn the_plcopen_file_holds_the_same_bodies_as_the_native_files() {
    for robot in ["paper_config1", "planar_6", "spatial_cube8"] {
        let dir = support::st_dir(robot);
        let xml = std::fs::read_to_string(dir.join(format!("{robot}_plcopen.xml"))).unwrap();
        let bodies = stinterp::xml::plcopen_bodies(&xml);
        let mut native = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "TcPOU") {
                let text = std::fs::read_to_string(&path).unwrap();
                let object = stinterp::xml::tc_object("pou", &text).unwrap();
                if object.name == "FB_TautTests" {
                    continue; // the TcUnit suite is a native file only
                }
                let body = bodies
                    .iter()
                    .find(|(n, _)| *n == object.name)
                    .unwrap_or_else(|| {
                        panic!("{robot}: {} missing from the PLCopen file", object.name)
                    });
                assert_eq!(body.1, object.implementation, "{robot} {}", object.name);
                native += 1;
                for m in &object.methods {
                    let key = format!("{}.{}", object.name, m.name);
                    let body = bodies
                        .iter()
                        .find(|(n, _)| *n == key)
                        .unwrap_or_else(|| panic!("{robot}: {key} missing from the PLCopen file"));
                    assert_eq!(body.1, m.implementation, "{robot} {key}");
                    native += 1;
                }
            }
        }
        assert_eq!(native, bodies.len(), "{robot}: the same POUs and methods");
    }
}

/// `EXIT` leaves the innermost `FOR` only; outside a `FOR` it is rejected.
#[test]
fn exit_leaves_the_innermost_for_and_is_rejected_outside_one() {
    let declaration = "FUNCTION_BLOCK FB_Test
VAR_OUTPUT
    nInner : INT;
    nOuter : INT;
END_VAR
VAR_TEMP
    nI : INT;
    nK : INT;
END_VAR";
    let body = "nInner := 0;
nOuter := 0;
FOR nI := 1 TO 5 DO
    nOuter := nOuter + 1;
    FOR nK := 1 TO 5 DO
        IF nK = 3 THEN
            EXIT;
        END_IF;
        nInner := nInner + 1;
    END_FOR;
END_FOR;";
    let mut s = Sources::strict();
    s.add_pou("FB_Test", declaration, body).unwrap();
    let p = s.check().unwrap();
    let mut fb = p.instance("FB_Test").unwrap();
    assert_eq!(fb.call(&p, &[]).unwrap(), vec![10.0, 5.0]);
    let mut s = Sources::strict();
    s.add_pou("FB_Test", declaration, "nInner := 1;\nEXIT;")
        .unwrap();
    assert_eq!(s.check().unwrap_err().rule, Rule::Syntax);
}

/// Arrays of INT and BOOL (the active set's bounds and flags) hold exact values; an INT
/// does not fit an LREAL element; the LREAL operation counter counts `+ − * /`,
/// negations, comparisons and the standard functions, not INT arithmetic.
#[test]
fn int_and_bool_arrays_hold_their_values_and_lreal_operations_are_counted() {
    let declaration = "FUNCTION_BLOCK FB_Test
VAR_INPUT
    fX : LREAL;
END_VAR
VAR_OUTPUT
    nSum : INT;
    bAll : BOOL;
    fY : LREAL;
END_VAR
VAR
    aCon : ARRAY[1..3] OF INT;
    aFree : ARRAY[1..3] OF BOOL;
    nI : INT;
END_VAR";
    let body = "FOR nI := 1 TO 3 DO
    aCon[nI] := -nI * 1000;
    aFree[nI] := nI <> 2;
END_FOR;
nSum := aCon[1] + aCon[2] + aCon[3];
bAll := aFree[1] AND aFree[2] AND aFree[3];
fY := SQRT(ABS(-fX * 2.0 + 1.0));
IF fY > 1.0 THEN
    fY := fY / 2.0;
END_IF;";
    let mut s = Sources::strict();
    s.add_pou("FB_Test", declaration, body).unwrap();
    let p = s.check().unwrap();
    let mut fb = p.instance("FB_Test").unwrap();
    assert_eq!(p.operations(), 0);
    let out = fb.call(&p, &[4.0]).unwrap();
    assert_eq!(out, vec![-6000.0, 0.0, 7f64.sqrt() / 2.0]);
    // −fX, ·2, +1, ABS, SQRT, the comparison, the division.
    assert_eq!(p.operations(), 7);
    assert_eq!(fb.get(&p, "aCon").unwrap(), vec![-1000.0, -2000.0, -3000.0]);
    let mut s = Sources::strict();
    s.add_pou("FB_Test", declaration, "aCon[1] := fX;").unwrap();
    assert_eq!(s.check().unwrap_err().rule, Rule::Type);
}
