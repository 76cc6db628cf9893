//! The issue's "after `--write` and regeneration, scenario 1's errors with the calibrated
//! description are within 10 % of the run with the true geometry".
//!
//! PENDING INTEGRATION. Running a controller for the *corrected* description needs either
//! a rebuild of `generated/` (not possible inside a test) or the IR interpreter that runs
//! a controller for any description at once (architecture.md: "One IR, three executors"),
//! which is being merged in main and is not in this branch. What this branch can check is
//! below and runs; the closed-loop comparison is `#[ignore]`d with the reason, and does
//! not pretend to pass.

mod calibrate_common;

use calibrate_common::{planned, simulate};
use taut_calib::{Options, calibrate};

/// The corrected description is as close to the plant as the estimate: the geometry the
/// regenerated controller would bake in (A4 within 0.5 mm), and it is a valid
/// description that `taut check` and the generator accept (it loads).
#[test]
fn the_corrected_description_has_the_plants_geometry_and_loads() {
    let (robot, _, scenario) = planned("paper-config1.toml", &[3], "regen", |_| {});
    let mut offsets = vec![[0.0; 3]; robot.m()];
    offsets[3] = [-0.008, 0.0, 0.015];
    let run = simulate(&scenario, &offsets, 11, None);
    let cal =
        calibrate(&robot, &run.log, &Options::with_free(&robot, vec![3])).expect("calibrates");
    let text = std::fs::read_to_string(calibrate_common::robots().join("paper-config1.toml"))
        .expect("description");
    let new = taut_calib::write::corrected_description(&text, &cal.anchors).expect("rewrites");
    let path = std::env::temp_dir().join(format!("taut-calib-regen-{}.toml", std::process::id()));
    std::fs::write(&path, &new).expect("write");
    let corrected = taut_model::load(&path).expect("the corrected description loads");
    for k in 0..3 {
        let d = (corrected.cables[3].anchor[k] - run.anchors[3][k]).abs();
        assert!(d < 0.5e-3, "A4[{k}] off by {d} m");
    }
    // The other anchors are untouched.
    for i in 0..3 {
        assert_eq!(corrected.cables[i].anchor, robot.cables[i].anchor);
    }
}

#[test]
#[ignore = "pending integration: needs the IR interpreter (a controller for the corrected \
            description without a rebuild), being merged in main"]
fn scenario_1_with_the_calibrated_description_is_within_10_percent_of_the_true_geometry() {
    // To be written against the interpreter's entry point once it is in this branch:
    // 1. calibrate as above and `corrected_description`;
    // 2. run scenarios/config1-circle-s1.toml in the robust mode with the plant's A4 moved
    //    and the controller interpreted from the corrected description;
    // 3. run it again with the controller interpreted from the true geometry (the
    //    description with A4 at the plant's position);
    // 4. assert max |e_x|, max |e_z| and the RMSEs of 2 within 10 % of 3.
    panic!("pending integration with the IR interpreter (see the module docs)");
}
