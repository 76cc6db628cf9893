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

/// Loads a robot's files, with `edit` applied to the vector list's text.
fn load_edited(
    module: &str,
    edit: &dyn Fn(String) -> String,
) -> Result<stinterp::Program, stinterp::Error> {
    let dir = support::st_dir(module);
    let mut paths: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "TcPOU" || e == "TcGVL"))
        .collect();
    paths.sort();
    let mut sources = Sources::new();
    for path in paths {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let mut text = std::fs::read_to_string(&path).unwrap();
        if name == "GVL_TautVectors.TcGVL" {
            text = edit(text);
        }
        sources.add_file(&name, &text)?;
    }
    sources.check()
}

#[test]
fn every_robots_suite_passes_with_zero_tolerance() {
    for module in ROBOTS {
        let exact = |t: String| {
            t.replace(
                "fTolerance : LREAL := 1.0E-9;",
                "fTolerance : LREAL := 0.0;",
            )
        };
        let program = load_edited(module, &exact).unwrap_or_else(|e| panic!("{module}: {e}"));
        assert_eq!(
            program.global("GVL_TautVectors", "fTolerance"),
            Some(vec![0.0])
        );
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
            "aCableLengthsOut : ARRAY[1..3, 1..4] OF LREAL := [0.",
            "aCableLengthsOut : ARRAY[1..3, 1..4] OF LREAL := [1.",
            1,
        )
    };
    let program = load_edited("paper_config1", &wrong).unwrap();
    let mut suite = program.instance("FB_TautTests").unwrap();
    let e = suite.run(&program).unwrap_err();
    assert_eq!(e.rule, Rule::Assertion, "{e}");
    assert!(e.message.contains("FB_CableLengths aLengths[1]"), "{e}");
}
