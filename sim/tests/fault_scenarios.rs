//! `[[fault]]` in a scenario file: every file of `scenarios/faults/` loads, and every wrong
//! entry is refused with the file, line, column and field, like the rest of the scenario.

mod common;

use taut_sim::Scenario;
use taut_sim::error::ScenarioError;
use taut_sim::plant::faults::FaultKind;

const BASE: &str = r#"robot = "../robots/paper-config1.toml"
duration = 8.0
[trajectory]
shape = "hold"
"#;

/// `BASE` with `fault` appended (starting on line 5).
fn load(fault: &str) -> Result<Scenario, ScenarioError> {
    let text = format!("{BASE}{fault}");
    Scenario::from_str(&text, &common::root().join("scenarios/faults-test.toml"))
}

#[track_caller]
fn refused(fault: &str, field: &str, line: usize, message: &str) {
    let e = load(fault).expect_err("refused");
    assert_eq!(e.field, field, "{e}");
    assert_eq!(e.line, line, "{e}");
    assert!(e.column >= 1, "{e}");
    assert!(e.message.contains(message), "{e}");
    let shown = e.to_string();
    assert!(
        shown.contains(&format!("faults-test.toml:{line}:")),
        "{shown}"
    );
}

#[test]
fn every_fault_scenario_loads_with_its_fault() {
    let dir = common::root().join("scenarios/faults");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).expect("scenarios/faults") {
        let path = entry.expect("entry").path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let sc = Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(sc.faults.len(), 1, "{}", path.display());
        let f = sc.faults[0];
        assert_eq!(f.start, 5.0);
        assert_eq!(f.cable.is_some(), f.kind.needs_cable());
        n += 1;
    }
    assert!(n >= FaultKind::ALL.len(), "{n} files");
}

#[test]
fn a_fault_is_read_with_its_cable_value_duration_and_ramp() {
    let sc = load(
        "[[fault]]\nkind = \"load_cell_gain\"\nstart = 2.5\ncable = \"3\"\nvalue = 0.5\nramp = 1.0\nduration = 3.0\n\n[[fault]]\nkind = \"cycle_stall\"\nstart = 4.0\nvalue = 0.02\n",
    )
    .expect("loads");
    assert_eq!(sc.faults.len(), 2);
    let f = sc.faults[0];
    assert_eq!(f.kind, FaultKind::LoadCellGain);
    assert_eq!(f.cable, Some(2), "cable \"3\" is the third");
    assert_eq!(
        (f.start, f.value, f.ramp, f.duration),
        (2.5, 0.5, Some(1.0), Some(3.0))
    );
    let g = sc.faults[1];
    assert_eq!(
        (g.kind, g.cable, g.value),
        (FaultKind::CycleStall, None, 0.02)
    );
}

#[test]
fn a_wrong_fault_names_the_file_line_and_field() {
    // An unknown kind, at its value.
    refused(
        "[[fault]]\nkind = \"cable_snap\"\nstart = 1.0\ncable = \"1\"\n",
        "fault[0].kind",
        6,
        "unknown variant",
    );
    // An unknown key.
    refused(
        "[[fault]]\nkind = \"cable_break\"\nstart = 1.0\ncable = \"1\"\nstrength = 3\n",
        "fault[0].strength",
        9,
        "unknown field",
    );
    // A cable the robot does not have.
    refused(
        "[[fault]]\nkind = \"cable_break\"\nstart = 1.0\ncable = \"7\"\n",
        "fault[0].cable",
        8,
        "no cable named `7` (the robot's cables: 1, 2, 3, 4)",
    );
    // No cable where one is needed: at the entry.
    refused(
        "[[fault]]\nkind = \"drive_sign\"\nstart = 1.0\n",
        "fault[0]",
        5,
        "drive_sign needs `cable`",
    );
    // A cable where none is meant.
    refused(
        "[[fault]]\nkind = \"cycle_stall\"\nstart = 1.0\ncable = \"1\"\nvalue = 0.05\n",
        "fault[0].cable",
        8,
        "leave `cable` out",
    );
    // Value missing, out of range, or not taken.
    refused(
        "[[fault]]\nkind = \"load_cell_offset\"\nstart = 1.0\ncable = \"2\"\n",
        "fault[0]",
        5,
        "load_cell_offset needs `value` (N)",
    );
    refused(
        "[[fault]]\nkind = \"cycle_stall\"\nstart = 1.0\nvalue = 60.0\n",
        "fault[0].value",
        8,
        "must be in [0.0001, 10] s",
    );
    refused(
        "[[fault]]\nkind = \"encoder_glitch\"\nstart = 1.0\ncable = \"2\"\nvalue = nan\n",
        "fault[0].value",
        9,
        "must be in",
    );
    refused(
        "[[fault]]\nkind = \"cable_break\"\nstart = 1.0\ncable = \"2\"\nvalue = 1.0\n",
        "fault[0].value",
        9,
        "cable_break takes no value",
    );
    // The start within the run.
    refused(
        "[[fault]]\nkind = \"cable_break\"\nstart = 8.0\ncable = \"2\"\n",
        "fault[0].start",
        7,
        "must be in [0, duration = 8) s",
    );
    // A duration or a ramp where the kind takes none, or out of range; the second entry
    // is named by its index.
    refused(
        "[[fault]]\nkind = \"cable_break\"\nstart = 1.0\ncable = \"2\"\n\n[[fault]]\nkind = \"cable_break\"\nstart = 1.0\ncable = \"3\"\nduration = 1.0\n",
        "fault[1].duration",
        14,
        "cable_break takes no duration",
    );
    refused(
        "[[fault]]\nkind = \"load_cell_stuck\"\nstart = 1.0\ncable = \"2\"\nramp = 1.0\n",
        "fault[0].ramp",
        9,
        "takes no ramp",
    );
    refused(
        "[[fault]]\nkind = \"load_cell_gain\"\nstart = 1.0\ncable = \"2\"\nvalue = 0.5\nramp = -1.0\n",
        "fault[0].ramp",
        10,
        "must be positive",
    );
    refused(
        "[[fault]]\nkind = \"encoder_frozen\"\nstart = 1.0\ncable = \"2\"\nduration = 0.0\n",
        "fault[0].duration",
        9,
        "must be positive",
    );
}
