//! TOML allows `nan` and `inf`; a robot description does not.
mod common;
use common::*;

fn with_nan_stiffness() -> String {
    paper_with("axial_stiffness = 20000.0", "axial_stiffness = nan")
}

#[test]
fn description_with_nan_names_the_field_and_line() {
    let text = with_nan_stiffness();
    let e = load_error(&text);
    assert_error_at(
        &e,
        "cable_properties.axial_stiffness",
        line_of(&text, "axial_stiffness = nan"),
    );
    assert!(e.message.contains("not a finite number"), "{e}");
}

#[test]
fn description_with_infinite_anchor_coordinate_points_at_the_entry() {
    let text = paper_with("[-549.5, 0, 0]", "[-549.5, 0, -inf]");
    let e = load_error(&text);
    assert_error_at(&e, "cable[2].anchor[2]", line_of(&text, "-inf"));
    assert_eq!(e.column, "anchor = [-549.5, 0, ".len() + 1);
}

#[test]
fn description_with_overflowing_float_is_not_finite() {
    let text = paper_with("period = 0.001", "period = 1e999");
    let e = load_error(&text);
    assert_error_at(&e, "control.period", line_of(&text, "1e999"));
}

#[test]
fn taut_check_rejects_description_with_nan() {
    let text = with_nan_stiffness();
    assert_check_rejects(
        "nan-value",
        &text,
        "cable_properties.axial_stiffness",
        line_of(&text, "axial_stiffness = nan"),
    );
}
