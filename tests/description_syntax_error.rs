//! A TOML syntax error is located, and named by the field of its line.
mod common;
use common::*;

fn with_bad_number() -> String {
    paper_with("u_min = 15.0 ", "u_min = 15.0.0 ")
}

#[test]
fn description_with_syntax_error_names_the_field_and_line() {
    let text = with_bad_number();
    let e = load_error(&text);
    assert_error_at(&e, "limits.u_min", line_of(&text, "u_min = 15.0.0"));
    assert!(e.message.starts_with("TOML syntax error"), "{e}");
}

#[test]
fn description_with_unclosed_array_points_inside_the_cable() {
    let text = paper_with(
        "anchor = [549.5, 0, 0]      # A4",
        "anchor = [549.5, 0, 0     # A4",
    );
    let e = load_error(&text);
    assert!(e.message.starts_with("TOML syntax error"), "{e}");
    assert_eq!(e.field, "cable[3].anchor", "{e}");
    // The parser notices the missing `]` at the next token, one line further down.
    let line = line_of(&text, "anchor = [549.5, 0, 0     # A4");
    assert_eq!(e.line, line + 1, "{e}");
}

#[test]
fn description_with_duplicate_key_is_a_syntax_error_at_the_second_key() {
    let text = paper_with("gear_ratio = 1.0 ", "gear_ratio = 1.0\ngear_ratio = 2.0 ");
    let e = load_error(&text);
    assert_error_at(&e, "drive.gear_ratio", line_of(&text, "gear_ratio = 2.0"));
}

#[test]
fn taut_check_rejects_description_with_syntax_error() {
    let text = with_bad_number();
    assert_check_rejects(
        "syntax-error",
        &text,
        "limits.u_min",
        line_of(&text, "u_min = 15.0.0"),
    );
}
