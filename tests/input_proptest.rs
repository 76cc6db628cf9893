//! Property tests over descriptions and scenarios (issue #14, item 7): whatever number
//! lands in a field, loading never panics, an error is located (`line ≥ 1`, a field) and
//! an accepted input is inside every documented bound. Bounded for CI: 128 description
//! cases and 64 scenario cases (about 2 s together), no regression files written.

mod common;
use common::CONFIG1;
use proptest::prelude::*;
use proptest::test_runner::Config;
use std::path::Path;
use taut_sim::Scenario;

/// Hostile and ordinary numbers: any finite bit pattern, specials, tiny, huge, the
/// boundaries of the documented ranges and values near the paper robot's.
fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<u64>().prop_map(|b| format!("{:e}", f64::from_bits(b))),
        Just("nan".to_string()),
        Just("-inf".to_string()),
        Just("0".to_string()),
        Just("-0.0".to_string()),
        Just("4.9e-324".to_string()),
        Just("1e308".to_string()),
        Just("-1e308".to_string()),
        Just("1e-5".to_string()),
        Just("1e4".to_string()),
        (-1e4f64..1e4).prop_map(|x| format!("{x:e}")),
        (0.0f64..2.0).prop_map(|x| format!("{x}")),
        (1u32..100_000).prop_map(|x| x.to_string()),
    ]
}

/// Byte ranges of the numbers in `text` (outside comments and strings, roughly: a digit
/// run after `=`, `[`, `,` or a space).
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    for (offset, line) in text.split_inclusive('\n').scan(0, |at, l| {
        let start = *at;
        *at += l.len();
        Some((start, l))
    }) {
        let code = &line[..line.find('#').unwrap_or(line.len())];
        if code.contains('"') || !code.contains('=') {
            continue;
        }
        let bytes = code.as_bytes();
        let mut i = 0;
        while i < bytes.len() {
            let starts = (bytes[i].is_ascii_digit() || bytes[i] == b'-')
                && i > 0
                && matches!(bytes[i - 1], b' ' | b'[' | b',' | b'=');
            if starts {
                let mut j = i + 1;
                while j < bytes.len()
                    && (bytes[j].is_ascii_alphanumeric() || b".-+".contains(&bytes[j]))
                {
                    j += 1;
                }
                spans.push((offset + i, offset + j));
                i = j;
            } else {
                i += 1;
            }
        }
    }
    spans
}

fn config(cases: u32) -> Config {
    Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    }
}

proptest! {
    #![proptest_config(config(128))]

    #[test]
    fn any_number_in_any_field_of_a_description_is_accepted_in_range_or_located(
        picks in proptest::collection::vec((any::<prop::sample::Index>(), number()), 1..4)
    ) {
        let spans = number_spans(CONFIG1);
        prop_assert!(spans.len() > 50, "{} numbers found", spans.len());
        let mut chosen: Vec<(usize, usize, String)> = picks
            .iter()
            .map(|(i, v)| {
                let (a, b) = spans[i.index(spans.len())];
                (a, b, v.clone())
            })
            .collect();
        chosen.sort_by_key(|c| std::cmp::Reverse(c.0));
        chosen.dedup_by_key(|c| c.0);
        let mut text = CONFIG1.to_string();
        for (a, b, v) in &chosen {
            text.replace_range(*a..*b, v);
        }
        match taut_model::from_str(&text, Path::new("p.toml")) {
            Ok(r) => {
                use taut_core::control::{GAIN_MAX, PERIOD_MAX, PERIOD_MIN};
                prop_assert!((1e-3..=1e4).contains(&r.mass), "mass {}", r.mass);
                prop_assert!((PERIOD_MIN..=PERIOD_MAX).contains(&r.control.period));
                prop_assert!(r.limits.u_min >= 0.0 && r.limits.u_min < r.limits.u_max);
                prop_assert!(r.limits.u_max <= 1e6);
                prop_assert!((1e-3..=2.0).contains(&r.drive.drum_diameter));
                for g in [&r.gains.alpha, &r.gains.beta, &r.gains.alpha_bar, &r.gains.beta1, &r.gains.k1] {
                    prop_assert!(g.iter().all(|x| *x > 0.0 && *x <= GAIN_MAX), "{g:?}");
                }
                for c in &r.cables {
                    prop_assert!(c.anchor.iter().chain(&c.attachment).all(|x| x.abs() <= 100.0));
                }
                prop_assert!(taut_model::validate::check(&r).is_ok());
            }
            Err(e) => {
                prop_assert!(e.line >= 1 && e.line <= text.lines().count() + 1, "{e}");
                prop_assert!(e.column >= 1, "{e}");
                prop_assert!(!e.message.is_empty(), "{e}");
                let located = format!("p.toml:{}:{}: ", e.line, e.column);
                prop_assert!(e.to_string().starts_with(&located), "{e}");
            }
        }
    }
}

/// A scenario whose numbers come from `v`.
fn scenario_text(v: &[String; 8]) -> String {
    format!(
        "robot = \"{}\"\nduration = {}\n[limits]\nu_min = {}\n[trajectory]\nshape = \"circle\"\n\
         radius = {}\nperiod = {}\nturns = {}\nramp = 1.0\napproach = 2.0\n\
         [plant]\nstep = {}\n[check]\nstep = {}\n[controller]\nforce_kp = {}\n",
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("robots/paper-config1.toml")
            .display(),
        v[0],
        v[1],
        v[2],
        v[3],
        v[4],
        v[5],
        v[6],
        v[7]
    )
}

/// A plausible value in `range` seven times out of eight, a hostile [`number`] else.
fn field(range: std::ops::Range<f64>) -> impl Strategy<Value = String> {
    prop_oneof![7 => range.prop_map(|x| format!("{x}")), 1 => number()]
}

proptest! {
    #![proptest_config(config(64))]

    #[test]
    fn any_scenario_is_refused_located_or_bounded_in_memory_and_time(
        v in (
            (field(0.1..5.0), field(0.0..30.0), field(0.001..0.05), field(2.0..20.0)),
            (field(0.5..3.0), field(1e-5..1e-4), field(0.005..0.1), field(0.0..0.01)),
        )
    ) {
        let ((a, b, c, d), (e, f, g, h)) = v;
        let text = scenario_text(&[a, b, c, d, e, f, g, h]);
        match Scenario::from_str(&text, Path::new("s.toml")) {
            Ok(s) => {
                use taut_sim::scenario::{MAX_DURATION, MAX_PLANT_STEPS};
                prop_assert!(s.duration > 0.0 && s.duration <= MAX_DURATION);
                prop_assert!(s.duration / s.plant.step <= MAX_PLANT_STEPS * (1.0 + 1e-12));
                prop_assert!(s.trajectory.end_time() <= 3600.0);
                prop_assert!(s.check_step >= 1e-4 && s.check_step <= 1.0);
                let estimate = taut_sim::trajectory::check_sample_estimate(&s.trajectory, s.check_step);
                prop_assert!(estimate <= taut_sim::trajectory::check_sample_limit(&s.robot) as f64);
                prop_assert!(s.check_budget().is_ok());
            }
            Err(e) => {
                prop_assert!(e.line >= 1, "located: {e}");
                prop_assert!(!e.field.is_empty() || e.message.contains("TOML"), "{e}");
                let located = format!("s.toml:{}:", e.line);
                prop_assert!(e.to_string().starts_with(&located), "{e}");
            }
        }
    }
}

proptest! {
    #![proptest_config(config(64))]

    /// The keys added for calibrated supervision and contact (`[supervision]
    /// length_drift`, `[compliance] contact_stiffness`): whatever the numbers, the
    /// description is refused with a location or accepted with the bound in its range and
    /// every damping ratio finite and at least 1 where a contact stiffness set it.
    #[test]
    fn the_supervision_and_contact_keys_are_refused_located_or_in_range(
        v in (field(1e-3..2.0), field(0.1..20.0), field(0.0..20.0), field(0.0..50.0))
    ) {
        let (drift, k, contact_x, contact_beta) = v;
        let text = format!(
            "{CONFIG1}\n[supervision]\nlength_drift = {drift}\n\n[compliance]\nstiffness = [{k}, 2, 25]\n\
             contact_stiffness = [{contact_x}, 0, {contact_beta}]\n"
        );
        match taut_model::from_str(&text, Path::new("p.toml")) {
            Ok(r) => {
                let d = r.length_drift.expect("given");
                prop_assert!((1e-6..=0.01).contains(&d), "length_drift {d}");
                for z in &r.compliance.damping_ratio {
                    prop_assert!(z.is_finite() && *z >= 1.0, "ζ {z}");
                }
                prop_assert!(taut_model::validate::check(&r).is_ok());
            }
            Err(e) => {
                prop_assert!(e.line >= 1 && e.line <= text.lines().count() + 1, "{e}");
                prop_assert!(!e.field.is_empty(), "{e}");
            }
        }
    }

    /// A hand disturbance with any numbers: refused with a location and field, or accepted
    /// with a unit direction, a travel and a stiffness in their ranges.
    #[test]
    fn a_hand_disturbance_is_refused_located_or_in_range(
        v in (field(0.0..5.0), field(0.5..5.0), field(100.0..1e5), field(-0.05..0.05), field(-0.05..0.05))
    ) {
        let (start, duration, stiffness, x, z) = v;
        let text = format!(
            "robot = \"{}\"\nduration = 1.0\n[trajectory]\nshape = \"hold\"\n[[disturbance]]\n\
             kind = \"hand\"\nstart = {start}\nduration = {duration}\nrise = 0.1\n\
             stiffness = {stiffness}\ntravel = {{ x = {x}, z = {z} }}\n",
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("robots/paper-config1.toml")
                .display()
        );
        match Scenario::from_str(&text, Path::new("s.toml")) {
            Ok(s) => {
                let c = s.disturbances[0].contact.expect("a hand");
                let norm: f64 = c.direction.iter().map(|d| d * d).sum::<f64>().sqrt();
                prop_assert!((norm - 1.0).abs() < 1e-9, "direction {:?}", c.direction);
                prop_assert!(c.travel > 0.0 && c.travel <= 1.0 * 3f64.sqrt());
                prop_assert!(c.stiffness > 0.0 && c.stiffness <= taut_sim::scenario::MAX_HAND_STIFFNESS);
                let f = s.disturbance_at(0.5, &[0.0; 6]);
                prop_assert!(f.iter().all(|v| v.is_finite()), "{f:?}");
            }
            Err(e) => {
                prop_assert!(e.line >= 1, "located: {e}");
                prop_assert!(!e.field.is_empty() || e.message.contains("TOML"), "{e}");
            }
        }
    }
}
