//! The force box must not be empty: u_min < u_max.
mod common;
use common::*;

fn equal_limits() -> String {
    paper_with("u_min = 15.0", "u_min = 120.0")
}

#[test]
fn description_with_u_min_equal_to_u_max_names_the_field_and_line() {
    let text = equal_limits();
    let e = load_error(&text);
    assert_error_at(&e, "limits.u_min", line_of(&text, "u_min = 120.0"));
    assert!(e.message.contains("must be below u_max = 120 N"), "{e}");
}

#[test]
fn description_with_u_min_above_u_max_names_the_field_and_line() {
    let text = paper_with("u_min = 15.0", "u_min = 130.0");
    let e = load_error(&text);
    assert_error_at(&e, "limits.u_min", line_of(&text, "u_min = 130.0"));
}

#[test]
fn taut_check_rejects_description_with_u_min_not_below_u_max() {
    let text = equal_limits();
    assert_check_rejects(
        "u-min-not-below-u-max",
        &text,
        "limits.u_min",
        line_of(&text, "u_min = 120.0"),
    );
}
