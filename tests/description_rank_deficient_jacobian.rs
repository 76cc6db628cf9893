//! J must have full rank n at the home pose: every coordinate must be held by the cables.
mod common;
use common::*;

/// All four attachments at the body origin: a point mass, which cannot resist pitch, so
/// the β column of J is zero.
fn point_mass() -> String {
    let mut text = CONFIG1.to_string();
    for b in [
        "[-100, 0, 100]",
        "[100, 0, 100]",
        "[-100, 0, -100]",
        "[100, 0, -100]",
    ] {
        text = edit(
            &text,
            &format!("attachment = {b}"),
            "attachment = [0, 0, 0]",
        );
    }
    text
}

#[test]
fn description_with_rank_deficient_jacobian_names_the_field_and_line() {
    let text = point_mass();
    let e = load_error(&text);
    assert_error_at(&e, "cable", line_of_nth(&text, "[[cable]]", 0));
    assert!(e.message.contains("rank 2 < n = 3"), "{e}");
    // The direction the cables cannot resist is the pitch.
    assert!(e.message.contains("(beta: "), "{e}");
}

#[test]
fn point_mass_jacobian_has_a_zero_pitch_column() {
    // The premise of the test above, checked on the reference kinematics: the same
    // geometry with attachments spread, then collapsed onto the origin.
    let mut robot = load(CONFIG1).unwrap();
    for c in &mut robot.cables {
        c.attachment = [0.0; 3];
    }
    let j = taut_model::kinematics::jacobian(&robot, &robot.home_coordinates());
    assert_eq!(j.ncols(), 3);
    assert!(j.column(2).iter().all(|&x| x == 0.0), "{j}");
}

#[test]
fn taut_check_rejects_description_with_rank_deficient_jacobian() {
    let text = point_mass();
    assert_check_rejects(
        "rank-deficient",
        &text,
        "cable",
        line_of_nth(&text, "[[cable]]", 0),
    );
}
