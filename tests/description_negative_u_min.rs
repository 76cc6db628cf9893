//! Cables can only pull: u_min ≥ 0.
mod common;
use common::*;

fn pushing_cables() -> String {
    paper_with("u_min = 15.0", "u_min = -5.0")
}

#[test]
fn description_with_negative_u_min_names_the_field_and_line() {
    let text = pushing_cables();
    let e = load_error(&text);
    assert_error_at(&e, "limits.u_min", line_of(&text, "u_min = -5.0"));
    assert!(e.message.contains("at least 0"), "{e}");
}

#[test]
fn description_with_zero_u_min_is_accepted() {
    let robot = load(&paper_with("u_min = 15.0", "u_min = 0.0")).unwrap();
    assert_eq!(robot.limits.u_min, 0.0);
}

#[test]
fn taut_check_rejects_description_with_negative_u_min() {
    let text = pushing_cables();
    assert_check_rejects(
        "negative-u-min",
        &text,
        "limits.u_min",
        line_of(&text, "u_min = -5.0"),
    );
}
