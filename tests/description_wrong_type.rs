//! A value of the wrong type is located at the value and says what was expected.
mod common;
use common::*;

fn with_string_limit() -> String {
    paper_with("u_max = 120.0", "u_max = \"120\"")
}

#[test]
fn description_with_wrong_type_names_the_field_and_line() {
    let text = with_string_limit();
    let e = load_error(&text);
    assert_error_at(&e, "limits.u_max", line_of(&text, "u_max = \"120\""));
    assert_eq!(e.column, "u_max = ".len() + 1);
    assert!(
        e.message.contains("expected a number, found a string"),
        "{e}"
    );
}

#[test]
fn description_with_fractional_encoder_counts_wants_an_integer() {
    let text = paper_with("encoder_counts = 2048", "encoder_counts = 2048.5");
    let e = load_error(&text);
    assert_error_at(&e, "drive.encoder_counts", line_of(&text, "2048.5"));
    assert!(e.message.contains("expected an integer"), "{e}");
}

#[test]
fn description_with_a_two_element_point_says_three_are_needed() {
    let text = paper_with("attachment = [-100, 0, -100]", "attachment = [-100, -100]");
    let e = load_error(&text);
    assert_error_at(&e, "cable[2].attachment", line_of(&text, "[-100, -100]"));
    assert!(e.message.contains("expected 3 numbers"), "{e}");
}

#[test]
fn description_with_unknown_law_lists_the_laws() {
    let text = paper_with("law = \"integral\"", "law = \"pid\"");
    let e = load_error(&text);
    assert_error_at(&e, "control.law", line_of(&text, "law = \"pid\""));
    assert!(e.message.contains("\"integral\" or \"terminal\""), "{e}");
}

#[test]
fn description_with_a_string_in_a_gain_vector_points_at_the_entry() {
    let text = paper_with("alpha = [5, 5, 5]", "alpha = [5, \"5\", 5]");
    let e = load_error(&text);
    assert_error_at(
        &e,
        "gains.alpha[1]",
        line_of(&text, "alpha = [5, \"5\", 5]"),
    );
    assert_eq!(e.column, "alpha = [5, ".len() + 1);
}

#[test]
fn taut_check_rejects_description_with_wrong_type() {
    let text = with_string_limit();
    assert_check_rejects(
        "wrong-type",
        &text,
        "limits.u_max",
        line_of(&text, "u_max = \"120\""),
    );
}
