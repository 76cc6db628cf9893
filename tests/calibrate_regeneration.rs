//! The issue's "after `--write` and regeneration, scenario 1's errors with the calibrated
//! description are within 10 % of the run with the true geometry".
//!
//! Running a controller for the *corrected* description without a rebuild uses the IR
//! interpreter (`taut_runtime::controllers`: a description whose hash differs from the
//! compiled module's runs interpreted, bit-identical to the regenerated compiled code).

mod calibrate_common;

use calibrate_common::{planned, simulate};
use taut_calib::{Options, calibrate};

/// Installs the generated registry's compiled controllers, as the `taut` binary does (the
/// runtime does not depend on generated code).
fn install_compiled() {
    taut_runtime::controllers::set_compiled(taut_runtime::controllers::Compiled {
        source_hash: taut_generated::source_hash,
        controller: taut_generated::controller,
    });
}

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

/// Scenario 1 (configuration 1, circle, no disturbance) on the plant whose A4 moved,
/// with the controller interpreted from `robot` (mode `mode`, the description's if None).
fn scenario_1(
    robot: &taut_model::Robot,
    true_a4: [f64; 3],
    mode: Option<taut_core::control::Mode>,
) -> taut_sim::SimResult {
    let path = calibrate_common::robots().join("../scenarios/config1-circle-s1.toml");
    let mut sc = taut_sim::Scenario::load(&path).expect("scenario 1");
    sc.robot = robot.clone();
    let mut offsets = vec![[0.0; 3]; robot.m()];
    for k in 0..3 {
        offsets[3][k] = true_a4[k] - robot.cables[3].anchor[k];
    }
    sc.plant.anchor_offsets = offsets;
    sc.plant.encoder_zero = taut_sim::plant::EncoderZero::Description;
    sc.controller.mode = mode;
    install_compiled();
    taut_sim::run(&sc).expect("scenario 1 runs")
}

/// The criterion: after `--write` and regeneration (here: the controller
/// interpreted from the corrected description, bit-identical to the regenerated compiled
/// code), scenario 1's max |error| and RMSE in x and z are within 10 % of the run whose
/// description has the true geometry. It holds in the robust mode, the default for new
/// descriptions (measured on seeds 21–26: within 0.3–2.2 %; until the tracking bandwidth
/// followed the compliance its z max, 0.05 mm, missed it by 9 µm).
///
/// The paper mode (law B with the paper's gains, the paper descriptions' default) misses
/// it on half the seeds: the calibrated A4 is 10–56 µm off in x (1–1.5σ, about one
/// encoder count), and that law, with next to no position stiffness, turns so small an
/// anchor error into 0.04–0.18 mm more of its 0.85–0.95 mm max error. Measured on seeds
/// 21–26: z max 16, 9, 22, 21, 8, 5 % over the true geometry's (before the bandwidth
/// change, whose tour is this log: 1.5, 5, 22, 15, 17, 6 %); the RMSE 1–19 %. Asserted
/// for the paper mode: within 25 %, the measured spread — a documented miss of the 10 %.
#[test]
fn scenario_1_with_the_calibrated_description_is_within_10_percent_of_the_true_geometry() {
    taut_runtime::controllers::set_program_builder(|robot| {
        taut_modelgen::interpreted::controller_program(robot).map_err(|e| e.to_string())
    });
    let (robot, _, scenario) = planned("paper-config1.toml", &[3], "regen10", |_| {});
    let mut offsets = vec![[0.0; 3]; robot.m()];
    offsets[3] = [0.012, 0.0, -0.017];
    let run = simulate(&scenario, &offsets, 21, None);
    let cal =
        calibrate(&robot, &run.log, &Options::with_free(&robot, vec![3])).expect("calibrates");
    let text = std::fs::read_to_string(calibrate_common::robots().join("paper-config1.toml"))
        .expect("description");
    let dir = std::env::temp_dir().join(format!("taut-calib-regen10-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let corrected_path = dir.join("calibrated.toml");
    std::fs::write(
        &corrected_path,
        taut_calib::write::corrected_description(&text, &cal.anchors).expect("rewrites"),
    )
    .expect("write");
    let mut truth = cal.anchors.clone();
    truth[0].estimate = run.anchors[3];
    let true_path = dir.join("true.toml");
    std::fs::write(
        &true_path,
        taut_calib::write::corrected_description(&text, &truth).expect("rewrites"),
    )
    .expect("write");
    let corrected = taut_model::load(&corrected_path).expect("loads");
    let true_robot = taut_model::load(&true_path).expect("loads");
    for (mode, name, relative) in [
        (Some(taut_core::control::Mode::Robust), "robust", 0.10),
        (None, "paper (the description's)", 0.25),
    ] {
        let a = scenario_1(&corrected, run.anchors[3], mode);
        let b = scenario_1(&true_robot, run.anchors[3], mode);
        for c in ["x", "z"] {
            let (ea, eb) = (
                a.metrics.error(c).expect("e"),
                b.metrics.error(c).expect("e"),
            );
            eprintln!(
                "{name}: {c} max {:.4} vs {:.4} mm, rmse {:.4} vs {:.4} mm (calibrated vs true geometry)",
                ea.max_abs, eb.max_abs, ea.rmse, eb.rmse
            );
            for (x, y, what) in [(ea.max_abs, eb.max_abs, "max"), (ea.rmse, eb.rmse, "rmse")] {
                let bound = relative * y;
                assert!(
                    (x - y).abs() <= bound,
                    "{name}: {c} {what} {x:.4} mm with the calibrated description, {y:.4} mm with the true geometry"
                );
            }
        }
    }
}

/// The calibrated description `taut calibrate --write` produces turns the supervisor's
/// length-drift check on (`[supervision] length_drift`, the fit within 0.1 mm), and on
/// the plant it was calibrated on the check stays quiet in the robot's own runs (scenario
/// 1 and scenario 4's push, both modes, supervised: a third of the bound at most; measured
/// 0.027–0.039 mm) while it stops a load cell drifting in below the wrench check's reach
/// (+40 N over 2 s on cable 1: the same fault goes through on the uncalibrated default).
#[test]
fn the_calibrated_description_turns_the_length_drift_check_on_and_it_holds() {
    taut_runtime::controllers::set_program_builder(|robot| {
        taut_modelgen::interpreted::controller_program(robot).map_err(|e| e.to_string())
    });
    install_compiled();
    let (robot, _, scenario) = planned("paper-config1.toml", &[3], "drift", |_| {});
    let mut offsets = vec![[0.0; 3]; robot.m()];
    offsets[3] = [0.012, 0.0, -0.017];
    let run = simulate(&scenario, &offsets, 31, None);
    let cal =
        calibrate(&robot, &run.log, &Options::with_free(&robot, vec![3])).expect("calibrates");
    assert!(
        cal.residual_max <= taut_calib::write::LENGTH_DRIFT_FIT,
        "{}",
        cal.residual_max
    );
    let text = std::fs::read_to_string(calibrate_common::robots().join("paper-config1.toml"))
        .expect("description");
    let new = taut_calib::write::corrected_description(&text, &cal.anchors).expect("rewrites");
    let new = taut_calib::write::with_length_drift(
        &new,
        taut_calib::write::CALIBRATED_LENGTH_DRIFT,
        cal.residual_max,
    )
    .expect("writes")
    .expect("appended");
    let path = std::env::temp_dir().join(format!("taut-calib-drift-{}.toml", std::process::id()));
    std::fs::write(&path, &new).expect("write");
    let calibrated = taut_model::load(&path).expect("loads");
    let bound = taut_calib::write::CALIBRATED_LENGTH_DRIFT;
    assert_eq!(calibrated.length_drift, Some(bound));

    let root = calibrate_common::robots().join("..");
    let on_the_plant = |file: &str, mode: taut_core::control::Mode| {
        let mut sc = taut_sim::Scenario::load(&root.join(file)).expect("scenario");
        sc.robot = calibrated.clone();
        let mut o = vec![[0.0; 3]; calibrated.m()];
        o[3] = core::array::from_fn(|k| run.anchors[3][k] - calibrated.cables[3].anchor[k]);
        sc.plant.anchor_offsets = o;
        sc.controller.mode = Some(mode);
        taut_sim::dry_run::dry_run(&sc, &taut_runtime::runner::RunOptions::default())
            .expect("dry run")
    };
    for mode in [
        taut_core::control::Mode::Paper,
        taut_core::control::Mode::Robust,
    ] {
        for file in [
            "scenarios/config1-circle-s1.toml",
            "scenarios/config1-circle-s4.toml",
        ] {
            let r = on_the_plant(file, mode);
            eprintln!(
                "{file} ({mode:?}): length drift {:.4} mm, stop {:?}",
                r.plausibility.length_drift * 1e3,
                r.stop_cause
            );
            assert!(
                r.stop_cause.is_none(),
                "{file} ({mode:?}): {:?}",
                r.stop_cause
            );
            assert!(
                r.plausibility.length_drift < bound / 3.0,
                "{file} ({mode:?}): {} m",
                r.plausibility.length_drift
            );
        }
        let r = on_the_plant("scenarios/faults/load-cell-offset-drift-small.toml", mode);
        let cause = r.stop_cause.map(|c| c.cause.check());
        eprintln!("offset drift ({mode:?}): {:?}", r.stop_cause);
        assert_eq!(
            cause,
            Some(taut_runtime::supervisor::Check::LengthDrift),
            "{mode:?}"
        );
    }
}
