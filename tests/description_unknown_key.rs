//! Unknown keys are rejected everywhere, located at the key itself.
mod common;
use common::*;

fn with_unknown_limit() -> String {
    paper_with("u_max = 120.0 ", "u_max = 120.0\nu_mid = 60.0 ")
}

#[test]
fn description_with_unknown_key_names_the_key_and_line() {
    let text = with_unknown_limit();
    let e = load_error(&text);
    assert_error_at(&e, "limits.u_mid", line_of(&text, "u_mid"));
    assert_eq!(e.column, 1);
    assert!(e.message.contains("unknown key `u_mid`"), "{e}");
}

#[test]
fn description_with_misspelled_table_names_the_table() {
    let text = paper_with("[cable_properties]", "[cable_property]");
    let e = load_error(&text);
    assert_error_at(&e, "cable_property", line_of(&text, "[cable_property]"));
}

#[test]
fn description_with_unknown_key_in_a_cable_names_the_cable() {
    let text = paper_with("name = \"3\"", "name = \"3\"\nlength = 1.0");
    let e = load_error(&text);
    assert_error_at(&e, "cable[2].length", line_of(&text, "length = 1.0"));
}

#[test]
fn description_with_unknown_inertia_entry_names_it() {
    let text = paper_with("zz = 0.0885105 }", "zz = 0.0885105, yx = 0.0 }");
    let e = load_error(&text);
    assert_error_at(&e, "body.inertia.yx", line_of(&text, "inertia = {"));
    assert_eq!(
        e.column,
        text.lines().nth(e.line - 1).unwrap().find("yx").unwrap() + 1
    );
}

#[test]
fn taut_check_rejects_description_with_unknown_key() {
    let text = with_unknown_limit();
    assert_check_rejects(
        "unknown-key",
        &text,
        "limits.u_mid",
        line_of(&text, "u_mid"),
    );
}
