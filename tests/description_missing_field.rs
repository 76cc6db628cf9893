//! A description without a required field names the field and points at its table.
mod common;
use common::*;

fn without_mass() -> String {
    paper_with("mass = 7.8                  # kg (paper Section II)\n", "")
}

#[test]
fn description_without_mass_names_the_field_and_line() {
    let text = without_mass();
    let e = load_error(&text);
    assert_error_at(&e, "body.mass", line_of(&text, "[body]"));
    assert!(e.message.contains("missing"), "{e}");
}

#[test]
fn description_without_an_inertia_entry_points_at_the_inline_table() {
    let text = paper_with("yy = 0.0955039, ", "");
    let e = load_error(&text);
    assert_error_at(&e, "body.inertia.yy", line_of(&text, "inertia = {"));
}

#[test]
fn description_without_a_cable_anchor_names_the_cable_entry() {
    let text = paper_with("anchor = [549.5, 0, 1220]   # A2\n", "");
    let e = load_error(&text);
    // The second [[cable]] header is the table that lacks the anchor.
    assert_error_at(&e, "cable[1].anchor", line_of_nth(&text, "[[cable]]", 1));
}

#[test]
fn description_without_a_limits_table_points_at_the_top_level() {
    let text = paper_with("[limits]\n", "")
        .replace("u_min = 15.0", "# u_min")
        .replace("u_max = 120.0", "# u_max");
    let e = load_error(&text);
    assert_error_at(&e, "limits", 1);
}

#[test]
fn taut_check_rejects_description_without_mass() {
    let text = without_mass();
    assert_check_rejects(
        "missing-field",
        &text,
        "body.mass",
        line_of(&text, "[body]"),
    );
}
