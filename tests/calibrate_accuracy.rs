//! The "Must show" for `taut calibrate`, in simulation with the default plant
//! noise (2048-count encoders, load cells σ = 0.05 N, 0.01 N resolution): the planned
//! calibration tour is run with the *old* description in the robust mode while the
//! plant's anchors are moved (`[plant] anchor_offsets`) and the encoders are zeroed to
//! the old description's spans (as `taut run` zeroes them); the estimate from the run's
//! raw sensors is compared with the plant's truth.
//!
//! - configuration 1 and 2: A4 moved by up to ±20 mm in x and z, 5 seeded cases each →
//!   A4 within 0.5 mm, every encoder offset within 0.1 mm;
//! - spatial-cube8: two anchors moved by up to ±20 mm in x, y, z → within 1 mm.
//!
//! Every run must also be safe: no fault, no slack cable, true tensions within
//! [0, u_max + 10 N], the body never more than 50 mm off its path.
//!
//! And the reported 1σ must be honest: every estimated coordinate (anchor coordinates and
//! encoder offsets) within 3σ of the truth, every σ within the default `--max-sigma`
//! (1 mm), and σ still useful: per robot, the largest σ at most 5× the largest actual
//! error.

mod calibrate_common;

use calibrate_common::{Rng, Run, errors, planned, simulate};
use taut_calib::{Options, calibrate};

/// The uncertainty over a robot's cases: the worst |error|/σ (and where), the largest σ,
/// the largest |error| (m).
#[derive(Default)]
struct Honesty {
    ratio: f64,
    at: String,
    sigma: f64,
    error: f64,
}

impl Honesty {
    /// Checks every estimated coordinate of `cal` against the truth of `run`: |error| ≤ 3σ
    /// and σ ≤ 1 mm; a coordinate that is not estimated (σ = 0) must be the truth.
    fn check(&mut self, cal: &taut_calib::Calibration, run: &Run, case: &str) {
        let axis = ["x", "y", "z"];
        let mut items = Vec::new();
        for a in &cal.anchors {
            for (k, name) in axis.iter().enumerate() {
                let error = a.estimate[k] - run.anchors[a.index][k];
                if a.sigma[k] == 0.0 {
                    assert!(
                        error.abs() < 1e-12,
                        "{case}: A{}.{} not estimated but off by {error:e} m",
                        a.cable,
                        name
                    );
                } else {
                    items.push((format!("A{}.{}", a.cable, name), error, a.sigma[k]));
                }
            }
        }
        for (o, truth) in cal.encoder_offsets.iter().zip(&run.offsets) {
            items.push((format!("offset {}", o.cable), o.estimate - truth, o.sigma));
        }
        let (mut worst, mut at) = (0.0_f64, String::new());
        for (name, error, sigma) in &items {
            assert!(
                *sigma > 0.0 && *sigma <= 1e-3,
                "{case}: 1σ of {name} is {:.4} mm (refusal threshold 1 mm)",
                sigma * 1e3
            );
            let ratio = error.abs() / sigma;
            assert!(
                ratio <= 3.0,
                "{case}: {name} off by {:.4} mm, {ratio:.2}σ (1σ = {:.4} mm)",
                error * 1e3,
                sigma * 1e3
            );
            if ratio > worst {
                (worst, at) = (ratio, name.clone());
            }
            self.sigma = self.sigma.max(*sigma);
            self.error = self.error.max(error.abs());
        }
        eprintln!(
            "{case}: |error|/σ (1σ in mm) per coordinate {}; worst {worst:.2} ({at})",
            items
                .iter()
                .map(|(n, e, s)| format!("{n} {:.2} (σ {:.4})", e.abs() / s, s * 1e3))
                .collect::<Vec<_>>()
                .join(", ")
        );
        if worst > self.ratio {
            (self.ratio, self.at) = (worst, format!("{case}, {at}"));
        }
    }

    /// σ still useful: the largest σ at most 5× the largest actual error.
    fn finish(&self, tag: &str) {
        eprintln!(
            "{tag}: worst |error|/σ {:.2} ({}); largest σ {:.4} mm, largest error {:.4} mm \
             (σ/error {:.2})",
            self.ratio,
            self.at,
            self.sigma * 1e3,
            self.error * 1e3,
            self.sigma / self.error
        );
        assert!(
            self.sigma <= 5.0 * self.error,
            "{tag}: σ inflated: largest 1σ {:.4} mm against a largest error of {:.4} mm",
            self.sigma * 1e3,
            self.error * 1e3
        );
    }
}

fn assert_safe(run: &Run, case: &str, u_max: f64) {
    let r = &run.result;
    assert_eq!(r.events.fault_cycles, 0, "{case}: controller faults");
    assert_eq!(r.events.slack_cycles, 0, "{case}: a cable went slack");
    assert!(
        r.metrics.force_min > 0.0 && r.metrics.force_max <= u_max + 10.0,
        "{case}: true tensions {:.1}–{:.1} N",
        r.metrics.force_min,
        r.metrics.force_max
    );
    for e in &r.metrics.errors {
        if e.unit == "mm" {
            assert!(
                e.max_abs < 50.0,
                "{case}: {} off by {:.1} mm",
                e.coordinate,
                e.max_abs
            );
        }
    }
}

/// Five seeded cases of `file` with A4 (cable index 3) moved in x and z, every
/// `stride`-th moving sample (CI time; dwells always use all their rows).
fn a4_cases(file: &str, tag: &str, stride: usize) {
    let (robot, plan, scenario) = planned(file, &[3], tag, |_| {});
    let mut rng = Rng(0x5EED_0000 + file.len() as u64);
    let mut worst = (0.0_f64, 0.0_f64);
    let mut honesty = Honesty::default();
    for case in 0..5 {
        // The first case at a corner of the ±20 mm square, then uniform draws.
        let (dx, dz) = if case == 0 {
            (0.02, -0.02)
        } else {
            (0.02 * rng.symmetric(), 0.02 * rng.symmetric())
        };
        let mut offsets = vec![[0.0; 3]; robot.m()];
        offsets[3] = [dx, 0.0, dz];
        let name = format!(
            "{tag} case {case} (A4 {:+.1}, {:+.1} mm)",
            dx * 1e3,
            dz * 1e3
        );
        let run = simulate(&scenario, &offsets, 100 + case, None);
        assert_safe(&run, &name, robot.limits.u_max);
        let options = Options {
            stride,
            ..Options::with_free(&robot, vec![3])
        };
        let cal = calibrate(&robot, &run.log, &options).unwrap_or_else(|e| panic!("{name}: {e}"));
        let (anchor, offset) = errors(&cal, &run);
        eprintln!(
            "{name}: A4 error {:.4} mm (1σ {:.4}, {:.4}), worst offset error {:.4} mm, {} samples, {} dwells",
            anchor * 1e3,
            cal.anchors[0].sigma[0] * 1e3,
            cal.anchors[0].sigma[2] * 1e3,
            offset * 1e3,
            cal.samples,
            cal.dwells
        );
        assert!(anchor <= 0.5e-3, "{name}: A4 off by {:.3} mm", anchor * 1e3);
        assert!(
            offset <= 0.1e-3,
            "{name}: an encoder offset off by {:.3} mm",
            offset * 1e3
        );
        worst = (worst.0.max(anchor), worst.1.max(offset));
        honesty.check(&cal, &run, &name);
    }
    honesty.finish(tag);
    eprintln!(
        "{tag}: {} dwell poses, {:.1} s tour; worst A4 error {:.4} mm, worst offset error {:.4} mm",
        plan.poses.len(),
        plan.duration,
        worst.0 * 1e3,
        worst.1 * 1e3
    );
}

#[test]
fn configuration_1_finds_a4_moved_by_up_to_20_mm_within_half_a_millimetre() {
    a4_cases("paper-config1.toml", "config1", 1);
}

#[test]
fn configuration_2_finds_a4_moved_by_up_to_20_mm_within_half_a_millimetre() {
    a4_cases("paper-config2.toml", "config2", 2);
}

#[test]
fn spatial_cube8_finds_two_anchors_moved_by_up_to_20_mm_in_xyz_within_a_millimetre() {
    let free = [0usize, 6];
    let (robot, plan, scenario) = planned("spatial-cube8.toml", &free, "cube8", |_| {});
    let mut rng = Rng(0xC0BE_0008);
    let mut honesty = Honesty::default();
    for case in 0..2 {
        let mut offsets = vec![[0.0; 3]; robot.m()];
        for &i in &free {
            offsets[i] = [
                0.02 * rng.symmetric(),
                0.02 * rng.symmetric(),
                0.02 * rng.symmetric(),
            ];
        }
        let name = format!("cube8 case {case}");
        let run = simulate(&scenario, &offsets, 200 + case, None);
        assert_safe(&run, &name, robot.limits.u_max);
        // Every 4th moving sample: 250 s × 8 cables is 2 million rows otherwise.
        let options = Options {
            stride: 4,
            ..Options::with_free(&robot, free.to_vec())
        };
        let cal = calibrate(&robot, &run.log, &options).unwrap_or_else(|e| panic!("{name}: {e}"));
        let (anchor, offset) = errors(&cal, &run);
        eprintln!(
            "{name}: {} poses, {:.1} s; worst anchor error {:.4} mm, worst offset error {:.4} mm",
            plan.poses.len(),
            plan.duration,
            anchor * 1e3,
            offset * 1e3
        );
        assert!(
            anchor <= 1e-3,
            "{name}: an anchor off by {:.3} mm",
            anchor * 1e3
        );
        honesty.check(&cal, &run, &name);
    }
    honesty.finish("cube8");
}
