//! Two cables cannot leave the frame from the same point.
mod common;
use common::*;

fn a4_on_a3() -> String {
    paper_with("anchor = [549.5, 0, 0] ", "anchor = [-549.5, 0, 0] ")
}

#[test]
fn description_with_coincident_anchors_names_the_field_and_line() {
    let text = a4_on_a3();
    let e = load_error(&text);
    assert_error_at(&e, "cable[3].anchor", line_of(&text, "# A4"));
    assert!(
        e.message.contains("coincides with the anchor of cable[2]"),
        "{e}"
    );
}

#[test]
fn description_with_anchors_a_picometre_apart_counts_them_as_coincident() {
    // 1e-9 mm = 1e-12 m apart, below the 1e-9 m tolerance.
    let text = paper_with(
        "anchor = [549.5, 0, 0] ",
        "anchor = [549.5, 0, 1220.000000001] ",
    );
    let e = load_error(&text);
    assert_error_at(&e, "cable[3].anchor", line_of(&text, "# A4"));
}

#[test]
fn taut_check_rejects_description_with_coincident_anchors() {
    let text = a4_on_a3();
    assert_check_rejects(
        "coincident-anchors",
        &text,
        "cable[3].anchor",
        line_of(&text, "# A4"),
    );
}
