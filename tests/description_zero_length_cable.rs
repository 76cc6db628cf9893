//! A cable whose anchor coincides with its attachment point at home has zero length.
mod common;
use common::*;

fn a1_on_b1_at_home() -> String {
    // Home is (0, 0, 610) mm with no rotation, B1 = (-100, 0, 100): B1 sits at (-100, 0, 710).
    paper_with("anchor = [-549.5, 0, 1220]", "anchor = [-100, 0, 710]")
}

#[test]
fn description_with_zero_length_cable_at_home_names_the_field_and_line() {
    let text = a1_on_b1_at_home();
    let e = load_error(&text);
    assert_error_at(&e, "cable[0].anchor", line_of(&text, "# A1"));
    assert!(e.message.contains("zero length at the home pose"), "{e}");
}

#[test]
fn taut_check_rejects_description_with_zero_length_cable() {
    let text = a1_on_b1_at_home();
    assert_check_rejects(
        "zero-length-cable",
        &text,
        "cable[0].anchor",
        line_of(&text, "# A1"),
    );
}
