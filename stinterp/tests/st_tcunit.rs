//! The generated TcUnit suite (`FB_TautTests` + `GVL_TautVectors`) of every robot runs in
//! the interpreter (TcUnit's `TEST`, `TEST_FINISHED` and `AssertEquals_LREAL` as built-ins)
//! and passes — even with its tolerance set to zero, since the recorded outputs are the
//! Rust's bit for bit; a wrong recorded value fails it.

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

/// Loads a robot's files, with `edit` applied to the text of `file`.
fn load_edited(
    module: &str,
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
    let mut sources = Sources::strict();
    for path in paths {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let mut text = std::fs::read_to_string(&path).unwrap();
        if name == file {
            text = edit(text);
        }
        sources.add_file(&name, &text)?;
    }
    sources.check()
}

#[test]
fn every_robots_suite_passes_with_zero_tolerance() {
    for module in ROBOTS {
        // Every Delta := <literal> becomes 0.0: bit-for-bit (up to the sign of zero).
        let exact = |t: String| {
            let mut out = String::new();
            let mut rest = t.as_str();
            // The assertion's argument, not an input named …Delta (law C's aDelta).
            while let Some(i) = rest.find(", Delta := ") {
                let after = &rest[i + 11..];
                let end = after.find(',').unwrap_or(0);
                out.push_str(&rest[..i + 11]);
                out.push_str("0.0");
                rest = &after[end..];
            }
            out.push_str(rest);
            out
        };
        let program = load_edited(module, "FB_TautTests.TcPOU", &exact)
            .unwrap_or_else(|e| panic!("{module}: {e}"));
        let mut suite = program.instance("FB_TautTests").unwrap();
        suite
            .run(&program)
            .unwrap_or_else(|e| panic!("{module}: {e}"));
        let blocks = program.function_blocks().len() - 2; // not the suite, not the controller
        assert!(
            program.assertions() > 10 * blocks,
            "{module}: only {} assertions",
            program.assertions()
        );
    }
}

#[test]
fn a_wrong_recorded_value_fails_the_suite() {
    let wrong = |t: String| {
        t.replacen(
            "fCableLengthsOut1_1 : LREAL := 0.",
            "fCableLengthsOut1_1 : LREAL := 1.",
            1,
        )
    };
    let program = load_edited("paper_config1", "GVL_TautVectors.TcGVL", &wrong).unwrap();
    let mut suite = program.instance("FB_TautTests").unwrap();
    let e = suite.run(&program).unwrap_err();
    assert_eq!(e.rule, Rule::Assertion, "{e}");
    assert!(e.message.contains("aLengths[1] #1"), "{e}");
}

#[test]
fn the_suite_tests_the_bit_helpers_and_the_controllers_input_fault() {
    let suite =
        std::fs::read_to_string(support::st_dir("paper_config1").join("FB_TautTests.TcPOU"))
            .unwrap();
    assert!(suite.contains("METHOD TestBitHelpers"));
    assert!(suite.contains("METHOD TestControllerInputFault"));
    // A NaN test that ignores the mantissa calls infinity NaN: the suite fails.
    let broken = |t: String| {
        t.replacen(
            " AND (uBits.nBits AND 16#000FFFFFFFFFFFFF) <> 16#0000000000000000",
            "",
            1,
        )
    };
    let program = load_edited("paper_config1", "F_IsNaN.TcPOU", &broken).unwrap();
    let mut fb = program.instance("FB_TautTests").unwrap();
    let e = fb.run(&program).unwrap_err();
    assert_eq!(e.rule, Rule::Assertion, "{e}");
    assert!(e.message.contains("F_IsNaN inf"), "{e}");
}
