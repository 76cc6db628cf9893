//! The cables must be able to hold the body still at home within u_min ≤ u ≤ u_max.
mod common;
use common::*;

fn weak_cables() -> String {
    // Four cables of at most 20 N cannot carry m·g = 7.8 · 9.81 = 76.5 N at these angles.
    paper_with("u_max = 120.0", "u_max = 20.0")
}

#[test]
fn description_with_too_weak_cables_names_the_field_and_line() {
    let text = weak_cables();
    let e = load_error(&text);
    assert_error_at(
        &e,
        "home.position",
        line_of(&text, "position = [0, 0, 610]"),
    );
    assert!(e.message.contains("not wrench-feasible"), "{e}");
    assert!(e.message.contains("76.5180 N"), "{e}");
}

#[test]
fn description_with_home_above_the_frame_names_the_field_and_line() {
    // 1500 mm is above the top anchors (1220 mm): no cable can pull the body up.
    let text = paper_with("position = [0, 0, 610]", "position = [0, 0, 1500]");
    let e = load_error(&text);
    assert_error_at(
        &e,
        "home.position",
        line_of(&text, "position = [0, 0, 1500]"),
    );
}

#[test]
fn description_with_home_in_the_middle_is_feasible() {
    // The paper robot as checked in: the same rule holds it.
    let robot = load(CONFIG1).unwrap();
    assert_eq!(robot.home, [0.0, 0.0, 0.61, 0.0, 0.0, 0.0]);
}

#[test]
fn taut_check_rejects_description_with_home_not_wrench_feasible() {
    let text = weak_cables();
    assert_check_rejects(
        "home-not-feasible",
        &text,
        "home.position",
        line_of(&text, "position = [0, 0, 610]"),
    );
}
