//! `Options::estimate_ea` (`taut calibrate --estimate-ea`): the cables' axial stiffness EA
//! as one more unknown. Two simulated calibration tours of configuration 1 (the planned
//! `--free 4` tour of `tests/calibrate_accuracy.rs`, 82 s), the encoders zeroed to the old
//! description's spans, and the plant's EA off the description's 20 000 N:
//!
//! - A4 moved by (+20, −20) mm (the accuracy tests' case 0), plant EA 16 000 N (−20 %);
//! - A4 moved by (−1.1, +13.3) mm, plant EA 23 000 N (+15 %).
//!
//! With `estimate_ea` the EA estimate is within 0.2 % of the plant's (measured: 0.001 %
//! and below, 1σ 0.02 %; 0.2 % of EA is 0.016 mm of stretch of the longest home span at
//! u_max, about one encoder count's 1σ) and within 3σ, A4 within 0.5 mm and every encoder
//! offset within 0.1 mm (the bounds). Without it, on the same logs, the
//! description's wrong EA biases everything by millimetres and the default `max_sigma`
//! refuses the estimate (the misfit inflates the long-run covariance). A log whose
//! tensions hardly vary (its first 3 s) is refused naming EA.

mod calibrate_common;

use calibrate_common::{Run, errors, planned, simulate_with};
use std::sync::OnceLock;
use taut_calib::{Options, calibrate};
use taut_model::Robot;

/// One case: the plant's EA (N), A4's displacement (m), the noise seed.
struct Case {
    ea: f64,
    a4: [f64; 3],
    seed: u64,
}

const CASES: [Case; 2] = [
    Case {
        ea: 16_000.0,
        a4: [0.02, 0.0, -0.02],
        seed: 100,
    },
    Case {
        ea: 23_000.0,
        a4: [-0.0011, 0.0, 0.0133],
        seed: 101,
    },
];

/// The runs of [`CASES`], made once (one planned tour) and shared by the tests.
fn runs() -> &'static (Robot, Vec<Run>) {
    static RUNS: OnceLock<(Robot, Vec<Run>)> = OnceLock::new();
    RUNS.get_or_init(|| {
        let (robot, _, scenario) = planned("paper-config1.toml", &[3], "ea", |_| {});
        let runs = CASES
            .iter()
            .map(|case| {
                let mut offsets = vec![[0.0; 3]; robot.m()];
                offsets[3] = case.a4;
                let run = simulate_with(&scenario, &offsets, case.seed, None, |s| {
                    s.plant.cable_stiffness = Some(case.ea);
                });
                assert_eq!(run.result.events.fault_cycles, 0, "controller faults");
                assert_eq!(run.result.events.slack_cycles, 0, "a cable went slack");
                run
            })
            .collect();
        (robot, runs)
    })
}

fn name(case: &Case) -> String {
    format!(
        "plant EA {} N, A4 ({:+.1}, {:+.1}) mm",
        case.ea,
        case.a4[0] * 1e3,
        case.a4[2] * 1e3
    )
}

#[test]
fn ea_off_by_20_percent_is_estimated_and_the_anchor_and_offsets_stay_within_the_bounds() {
    let (robot, runs) = runs();
    for (case, run) in CASES.iter().zip(runs) {
        let name = name(case);
        let options = Options {
            estimate_ea: true,
            ..Options::with_free(robot, vec![3])
        };
        let cal = calibrate(robot, &run.log, &options).unwrap_or_else(|e| panic!("{name}: {e}"));
        let ea = cal.ea.as_ref().expect("an EA estimate");
        let (anchor, offset) = errors(&cal, run);
        let rel = ea.estimate / case.ea - 1.0;
        let worst_offset_ratio = cal
            .encoder_offsets
            .iter()
            .zip(&run.offsets)
            .map(|(o, t)| (o.estimate - t).abs() / o.sigma)
            .fold(0.0, f64::max);
        eprintln!(
            "{name}, estimate_ea: EA {:.1} ± {:.1} N (described {}; error {:+.4} %, {:.2}σ; \
             stretch 1σ {:.4} mm of a {:.1} mm span at {} N), A4 error {:.4} mm (1σ {:.4}, \
             {:.4}), worst offset error {:.4} mm ({:.2}σ)",
            ea.estimate,
            ea.sigma,
            ea.described,
            100.0 * rel,
            (ea.estimate - case.ea).abs() / ea.sigma,
            ea.stretch_sigma * 1e3,
            ea.reference_length * 1e3,
            ea.reference_force,
            anchor * 1e3,
            cal.anchors[0].sigma[0] * 1e3,
            cal.anchors[0].sigma[2] * 1e3,
            offset * 1e3,
            worst_offset_ratio
        );
        assert_eq!(ea.described, 20_000.0);
        assert_eq!(cal.parameters.last().map(String::as_str), Some("EA"));
        assert!(
            rel.abs() <= 0.002,
            "{name}: EA off by {:+.3} %",
            100.0 * rel
        );
        assert!(
            (ea.estimate - case.ea).abs() <= 3.0 * ea.sigma,
            "{name}: EA off by {:.1} N, 1σ {:.1} N",
            ea.estimate - case.ea,
            ea.sigma
        );
        assert!(anchor <= 0.5e-3, "{name}: A4 off by {:.4} mm", anchor * 1e3);
        assert!(
            offset <= 0.1e-3,
            "{name}: an offset off by {:.4} mm",
            offset * 1e3
        );
        for a in &cal.anchors {
            for k in [0, 2] {
                let e = (a.estimate[k] - run.anchors[a.index][k]).abs();
                assert!(
                    e <= 3.0 * a.sigma[k],
                    "{name}: A4[{k}] off by {e:e} m, > 3σ"
                );
            }
        }
        assert!(worst_offset_ratio <= 3.0, "{name}: an offset beyond 3σ");
    }
}

#[test]
fn without_estimate_ea_the_wrong_ea_biases_the_estimate_by_millimetres_and_it_is_refused() {
    let (robot, runs) = runs();
    for (case, run) in CASES.iter().zip(runs) {
        let name = name(case);
        let options = Options::with_free(robot, vec![3]);
        let refused = calibrate(robot, &run.log, &options)
            .map(|_| ())
            .expect_err("the default max_sigma refuses the biased estimate")
            .to_string();
        eprintln!("{name}, no estimate_ea, default max_sigma: {refused}");
        assert!(refused.starts_with("not identifiable: A4."), "{refused}");
        let cal = calibrate(
            robot,
            &run.log,
            &Options {
                max_sigma: f64::INFINITY,
                ..options
            },
        )
        .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(cal.ea.is_none());
        let (anchor, offset) = errors(&cal, run);
        eprintln!(
            "{name}, no estimate_ea: A4 error {:.4} mm (estimate {:?} mm, truth {:?} mm, 1σ \
             {:.4}, {:.4}), worst offset error {:.4} mm, residual rms {:.4} mm",
            anchor * 1e3,
            cal.anchors[0].estimate.map(|v| (v * 1e6).round() / 1e3),
            run.anchors[3].map(|v| (v * 1e6).round() / 1e3),
            cal.anchors[0].sigma[0] * 1e3,
            cal.anchors[0].sigma[2] * 1e3,
            offset * 1e3,
            cal.residual_rms * 1e3
        );
        assert!(
            anchor > 1e-3,
            "{name}: A4 error only {:.4} mm",
            anchor * 1e3
        );
        assert!(offset > 0.1e-3, "{name}: offsets within the bound");
    }
}

#[test]
fn a_log_whose_tensions_hardly_vary_is_refused_naming_ea() {
    let (robot, runs) = runs();
    let run = &runs[0];
    let m = robot.m();
    // The first second: the home dwell, every tension within 1 N. (With the first 3 s —
    // the start of the first leg too — tensions vary by 1–2.7 N since the tracking
    // bandwidth follows the compliance, and EA is determined to ±11 %.) Accepted before
    // `EA_MAX_RELATIVE_SIGMA`: EA 13.6 MN ± 31 % from a stretch of 0.006 mm.
    let rows = run.log.time.iter().take_while(|t| **t < 1.0).count();
    let mut log = run.log.clone();
    log.time.truncate(rows);
    log.encoder.truncate(rows * m);
    log.force.truncate(rows * m);
    for i in 0..m {
        let f = (0..rows).map(|k| log.force[k * m + i]);
        let range = f.clone().fold(f64::NEG_INFINITY, f64::max) - f.fold(f64::INFINITY, f64::min);
        assert!(range < 1.0, "cable {i}: tensions vary by {range:.1} N");
    }
    // The anchors known (no cable free): only the encoder offsets and EA.
    let options = Options {
        estimate_ea: true,
        ..Options::with_free(robot, vec![])
    };
    let e = calibrate(robot, &log, &options)
        .map(|_| ())
        .expect_err("EA is not determined")
        .to_string();
    eprintln!("{e}");
    assert!(e.contains("EA is determined only to 1σ"), "{e}");
    assert!(e.contains("tensions vary too little"), "{e}");
    // Without EA the same data determine the offsets: the refusal is EA's.
    let cal = calibrate(robot, &log, &Options::with_free(robot, vec![]))
        .unwrap_or_else(|e| panic!("without EA: {e}"));
    assert_eq!(cal.encoder_offsets.len(), m);
}
