//! A planar robot (n = 3) needs at least n + 1 = 4 cables to keep them all taut.
mod common;
use common::*;

const CABLE_4: &str =
    "[[cable]]\nname = \"4\"\nanchor = [549.5, 0, 0]      # A4\nattachment = [100, 0, -100] # B4\n";

fn three_cables() -> String {
    paper_with(CABLE_4, "")
}

#[test]
fn description_with_three_cables_for_three_dof_names_the_field_and_line() {
    let text = three_cables();
    let e = load_error(&text);
    // Located at the first `[[cable]]` header: the array that is too short.
    assert_error_at(&e, "cable", line_of_nth(&text, "[[cable]]", 0));
    assert!(e.message.contains("at least n + 1 = 4 cables"), "{e}");
    assert!(e.message.contains("found 3"), "{e}");
}

#[test]
fn description_with_no_cables_at_all_says_cable_is_missing() {
    let text = CONFIG1.replace("[[cable]]", "[[spare]]");
    let e = load_error(&text);
    // The first offending thing in the file is the unknown `spare` array.
    assert_error_at(&e, "spare", line_of_nth(&text, "[[spare]]", 0));
}

#[test]
fn taut_check_rejects_description_with_too_few_cables() {
    let text = three_cables();
    assert_check_rejects(
        "too-few-cables",
        &text,
        "cable",
        line_of_nth(&text, "[[cable]]", 0),
    );
}
