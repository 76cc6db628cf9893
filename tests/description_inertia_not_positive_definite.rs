//! The inertia matrix from xx, yy, zz, xy, xz, yz must be symmetric positive definite.
mod common;
use common::*;

fn with_large_product_of_inertia() -> String {
    // xx·zz − xz² = 0.0450 · 0.0885 − 0.08² < 0: indefinite although every diagonal entry
    // is positive.
    paper_with("zz = 0.0885105 }", "zz = 0.0885105, xz = 0.08 }")
}

#[test]
fn description_with_indefinite_inertia_names_the_field_and_line() {
    let text = with_large_product_of_inertia();
    let e = load_error(&text);
    assert_error_at(&e, "body.inertia", line_of(&text, "inertia = {"));
    assert_eq!(e.column, "inertia = ".len() + 1);
    assert!(e.message.contains("not positive definite"), "{e}");
}

#[test]
fn description_with_negative_moment_of_inertia_names_the_entry() {
    let text = paper_with("yy = 0.0955039", "yy = -0.0955039");
    let e = load_error(&text);
    assert_error_at(&e, "body.inertia.yy", line_of(&text, "inertia = {"));
    assert_eq!(
        e.column,
        text.lines()
            .nth(e.line - 1)
            .unwrap()
            .find("-0.0955039")
            .unwrap()
            + 1
    );
}

#[test]
fn taut_check_rejects_description_with_indefinite_inertia() {
    let text = with_large_product_of_inertia();
    assert_check_rejects(
        "inertia-not-pd",
        &text,
        "body.inertia",
        line_of(&text, "inertia = {"),
    );
}
