//! The body's mass must be positive.
mod common;
use common::*;

fn massless() -> String {
    paper_with("mass = 7.8 ", "mass = 0.0 ")
}

#[test]
fn description_with_zero_mass_names_the_field_and_line() {
    let text = massless();
    let e = load_error(&text);
    assert_error_at(&e, "body.mass", line_of(&text, "mass = 0.0"));
    assert_eq!(e.column, "mass = ".len() + 1);
    assert!(e.message.contains("must be positive"), "{e}");
}

#[test]
fn description_with_negative_mass_names_the_field_and_line() {
    let text = paper_with("mass = 7.8 ", "mass = -7.8 ");
    let e = load_error(&text);
    assert_error_at(&e, "body.mass", line_of(&text, "mass = -7.8"));
}

#[test]
fn taut_check_rejects_description_with_zero_mass() {
    let text = massless();
    assert_check_rejects(
        "nonpositive-mass",
        &text,
        "body.mass",
        line_of(&text, "mass = 0.0"),
    );
}
