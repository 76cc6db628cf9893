//! Robustness sweep: Monte-Carlo samples of **model error** in the plant, run through the
//! closed loop ([`crate::sim::run`]), and their statistics (`taut sim --sweep N`).
//!
//! Each sample perturbs the *plant* only — never the controller nor the description the
//! controller was generated from — by drawing, independently and uniformly:
//!
//! | what | range | plant option |
//! |---|---|---|
//! | every anchor and attachment coordinate along the robot's translational axes | ±d (default 2 mm) | [`PlantOptions::anchor_offsets`], [`PlantOptions::attachment_offsets`] |
//! | mass | ±10 % | [`PlantOptions::mass_scale`] |
//! | inertia | ±10 %, independent of the mass | [`PlantOptions::inertia_scale`] (= inertia factor / mass factor, since `mass_scale` scales the inertia too) |
//! | EA | ±30 % | [`PlantOptions::cable_stiffness`] |
//! | each load cell's gain | ±3 % | [`PlantOptions::load_cell_gain`] |
//! | the drives' speed-loop time constant | ±50 % | [`PlantOptions::drive_time_constant_scale`] |
//! | the load-cell noise seed | a new seed per sample | [`PlantOptions::seed`] |
//!
//! The factors multiply whatever the scenario's own `[plant]` table already sets, and the
//! offsets add to its offsets. The translational axes are those among the robot's active
//! coordinates: x and z for the planar robots (`planar-xz`: the y coordinates of anchors
//! and attachments do not change the motion in the plane), x, y and z for a spatial one.
//!
//! Reproducible: sample k of scenario s draws from [`sample_seed`]`(seed, s, k)`, a
//! mix of the sweep's seed, the scenario's name and k, so a sample's perturbation does not
//! depend on which other scenarios or how many samples run with it.
//!
//! A sample **survives** when it ran to the end (the simulator did not fail or diverge),
//! had no controller fault cycle, and did not fall: the z error's max |·| stays below
//! [`FALL_LIMIT_MM`] (robots with a z coordinate), else the largest length error's.

use crate::plant::{Noise, PlantOptions};
use crate::scenario::Scenario;
use serde::Serialize;
use taut_model::Robot;
use taut_runtime::log::{CoordinateError, SimResult};

/// A sample falls when its z error (or largest length error) reaches this (mm).
pub const FALL_LIMIT_MM: f64 = 50.0;

/// Largest accepted geometric spread d (mm): beyond it the perturbation is no longer a
/// model error but another robot.
pub const MAX_OFFSET_MM: f64 = 20.0;

/// Largest accepted number of samples per scenario.
pub const MAX_SAMPLES: i64 = 100_000;

/// Half-widths of the uniform perturbations (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Spread {
    /// Anchor and attachment coordinates: ±`offset` (m). Default 2 mm.
    pub offset: f64,
    /// Mass: factor in 1 ± `mass`. Default 0.10.
    pub mass: f64,
    /// Inertia: factor in 1 ± `inertia`. Default 0.10.
    pub inertia: f64,
    /// EA: factor in 1 ± `cable_stiffness`. Default 0.30.
    pub cable_stiffness: f64,
    /// Each load cell's gain in 1 ± `load_cell_gain`. Default 0.03.
    pub load_cell_gain: f64,
    /// Drive speed-loop time constant: factor in 1 ± `drive_time_constant`. Default 0.50.
    pub drive_time_constant: f64,
}

impl Default for Spread {
    fn default() -> Self {
        Spread {
            offset: 2e-3,
            mass: 0.10,
            inertia: 0.10,
            cable_stiffness: 0.30,
            load_cell_gain: 0.03,
            drive_time_constant: 0.50,
        }
    }
}

/// A sweep's settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SweepConfig {
    /// Samples per scenario.
    pub samples: usize,
    /// The sweep's seed (default 1).
    pub seed: u64,
    /// The perturbations' half-widths.
    pub spread: Spread,
}

/// A sweep setting out of range, named as on the command line.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SweepError {
    /// The sample count is not in 1..=[`MAX_SAMPLES`].
    #[error("--sweep: the number of samples must be in 1..={MAX_SAMPLES}, got {0}")]
    Samples(i64),
    /// The geometric spread is not in [0, [`MAX_OFFSET_MM`]] mm.
    #[error(
        "--sweep-d: the anchor/attachment spread must be in [0, {MAX_OFFSET_MM}] mm, got {0} mm"
    )]
    Offset(f64),
}

impl SweepConfig {
    /// The brief's sweep: `samples` per scenario, seed `seed`, anchors and attachments
    /// ±`offset_mm` (mm), the other spreads at their [`Spread::default`]. Errors for a
    /// sample count outside 1..=[`MAX_SAMPLES`] or an offset outside
    /// [0, [`MAX_OFFSET_MM`]] mm (or not finite).
    pub fn new(samples: i64, seed: u64, offset_mm: f64) -> Result<SweepConfig, SweepError> {
        if !(1..=MAX_SAMPLES).contains(&samples) {
            return Err(SweepError::Samples(samples));
        }
        if !(offset_mm.is_finite() && (0.0..=MAX_OFFSET_MM).contains(&offset_mm)) {
            return Err(SweepError::Offset(offset_mm));
        }
        Ok(SweepConfig {
            samples: samples as usize,
            seed,
            spread: Spread {
                offset: offset_mm * 1e-3,
                ..Spread::default()
            },
        })
    }
}

/// One sample's model error: what [`Perturbation::apply`] puts into the plant.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Perturbation {
    /// The sample's seed ([`sample_seed`]).
    pub seed: u64,
    /// Added to each anchor (m, world frame).
    pub anchor_offsets: Vec<[f64; 3]>,
    /// Added to each attachment (m, body frame).
    pub attachment_offsets: Vec<[f64; 3]>,
    /// Factor on the mass.
    pub mass_factor: f64,
    /// Factor on the inertia (in all: the plant's `mass_scale · inertia_scale`).
    pub inertia_factor: f64,
    /// Factor on EA.
    pub cable_stiffness_factor: f64,
    /// Factor on each load cell's gain.
    pub load_cell_gain: Vec<f64>,
    /// Factor on the drives' speed-loop time constant.
    pub drive_time_constant_factor: f64,
    /// The plant's load-cell noise seed.
    pub plant_seed: u64,
}

/// SplitMix64's finaliser: a bijective mix of 64 bits.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// 64-bit FNV-1a of a string.
fn fnv1a(text: &str) -> u64 {
    text.bytes().fold(0xCBF2_9CE4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01B3)
    })
}

/// The seed of sample `k` of scenario `scenario` (its name) in a sweep seeded `seed`.
pub fn sample_seed(seed: u64, scenario: &str, k: usize) -> u64 {
    mix(mix(mix(seed) ^ fnv1a(scenario)) ^ k as u64)
}

impl Perturbation {
    /// Draws the perturbation of `robot` with half-widths `spread` from `seed`
    /// (deterministic: the same seed gives the same perturbation).
    pub fn draw(robot: &Robot, spread: &Spread, seed: u64) -> Perturbation {
        let mut rng = Noise::new(seed);
        // Uniform in (−1, 1).
        let mut symmetric = move || 2.0 * rng.uniform() - 1.0;
        let translational: Vec<usize> = robot
            .dof
            .active()
            .iter()
            .copied()
            .filter(|&c| c < 3)
            .collect();
        let offsets = |symmetric: &mut dyn FnMut() -> f64| {
            (0..robot.m())
                .map(|_| {
                    let mut o = [0.0; 3];
                    for &axis in &translational {
                        o[axis] = spread.offset * symmetric();
                    }
                    o
                })
                .collect::<Vec<_>>()
        };
        let anchor_offsets = offsets(&mut symmetric);
        let attachment_offsets = offsets(&mut symmetric);
        let mass_factor = 1.0 + spread.mass * symmetric();
        let inertia_factor = 1.0 + spread.inertia * symmetric();
        let cable_stiffness_factor = 1.0 + spread.cable_stiffness * symmetric();
        let load_cell_gain = (0..robot.m())
            .map(|_| 1.0 + spread.load_cell_gain * symmetric())
            .collect();
        let drive_time_constant_factor = 1.0 + spread.drive_time_constant * symmetric();
        Perturbation {
            seed,
            anchor_offsets,
            attachment_offsets,
            mass_factor,
            inertia_factor,
            cable_stiffness_factor,
            load_cell_gain,
            drive_time_constant_factor,
            plant_seed: mix(seed ^ 0x5EED_0FC0_FFEE),
        }
    }

    /// The plant options of the sample: `base` (the scenario's) with this perturbation on
    /// top; `robot` is the description (for its EA when `base` does not set one).
    pub fn apply(&self, base: &PlantOptions, robot: &Robot) -> PlantOptions {
        let add = |base: &[[f64; 3]], delta: &[[f64; 3]]| -> Vec<[f64; 3]> {
            delta
                .iter()
                .enumerate()
                .map(|(i, d)| {
                    let b = base.get(i).copied().unwrap_or([0.0; 3]);
                    [b[0] + d[0], b[1] + d[1], b[2] + d[2]]
                })
                .collect()
        };
        PlantOptions {
            anchor_offsets: add(&base.anchor_offsets, &self.anchor_offsets),
            attachment_offsets: add(&base.attachment_offsets, &self.attachment_offsets),
            mass_scale: base.mass_scale * self.mass_factor,
            // mass_scale scales the inertia too: divide it out.
            inertia_scale: base.inertia_scale * self.inertia_factor / self.mass_factor,
            cable_stiffness: Some(
                base.cable_stiffness.unwrap_or(robot.cable_stiffness) * self.cable_stiffness_factor,
            ),
            load_cell_gain: self
                .load_cell_gain
                .iter()
                .enumerate()
                .map(|(i, g)| base.load_cell_gain.get(i).copied().unwrap_or(1.0) * g)
                .collect(),
            drive_time_constant_scale: base.drive_time_constant_scale
                * self.drive_time_constant_factor,
            seed: self.plant_seed,
            ..base.clone()
        }
    }
}

/// Sample `k` of `scenario`: the scenario with its plant perturbed (everything else —
/// robot description, limits, `[controller]` overrides, trajectory — unchanged), and the
/// perturbation.
pub fn sample_scenario(
    scenario: &Scenario,
    config: &SweepConfig,
    k: usize,
) -> (Scenario, Perturbation) {
    let seed = sample_seed(config.seed, &scenario.name, k);
    let perturbation = Perturbation::draw(&scenario.robot, &config.spread, seed);
    let mut sample = scenario.clone();
    sample.plant = perturbation.apply(&scenario.plant, &scenario.robot);
    (sample, perturbation)
}

/// What one sample gave (the per-cycle log is dropped).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SampleMetrics {
    /// Per active coordinate: max |error| and RMSE (mm or degrees).
    pub errors: Vec<CoordinateError>,
    /// Peak true cable tension (N).
    pub force_max: f64,
    /// Cycles with a slack cable.
    pub slack_cycles: u64,
    /// Cycles with an infeasible redistribution.
    pub infeasible_cycles: u64,
    /// Cycles with a controller fault.
    pub fault_cycles: u64,
}

/// One sample of a sweep.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SampleOutcome {
    /// Sample index k (0-based).
    pub index: usize,
    /// The model error it ran with.
    pub perturbation: Perturbation,
    /// Its metrics, or why the run failed (diverged, infeasible start, …).
    pub result: Result<SampleMetrics, String>,
    /// Whether it survived (module docs).
    pub survived: bool,
    /// Why it did not survive (`None` if it did).
    pub verdict: Option<String>,
}

/// Why a finished run does not survive (`None` if it does): a fall or fault cycles.
pub fn fall_or_fault(metrics: &SampleMetrics) -> Option<String> {
    let fall = metrics
        .errors
        .iter()
        .find(|e| e.coordinate == "z")
        .map(|e| ("z".to_string(), e.max_abs))
        .or_else(|| {
            metrics
                .errors
                .iter()
                .filter(|e| e.unit == "mm")
                .map(|e| (e.coordinate.clone(), e.max_abs))
                .max_by(|a, b| a.1.total_cmp(&b.1))
        });
    if let Some((name, v)) = fall {
        if v.is_nan() || v >= FALL_LIMIT_MM {
            return Some(format!("fell: {name} max |error| {v:.1} mm"));
        }
    }
    if metrics.fault_cycles > 0 {
        return Some(format!("{} fault cycles", metrics.fault_cycles));
    }
    None
}

impl SampleMetrics {
    /// The sweep's extract of a run.
    pub fn of(result: &SimResult) -> SampleMetrics {
        SampleMetrics {
            errors: result.metrics.errors.clone(),
            force_max: result.metrics.force_max,
            slack_cycles: result.events.slack_cycles,
            infeasible_cycles: result.events.infeasible_cycles,
            fault_cycles: result.events.fault_cycles,
        }
    }
}

/// Runs sample `k` of `scenario` through [`crate::sim::run`] and judges it.
pub fn run_sample(scenario: &Scenario, config: &SweepConfig, k: usize) -> SampleOutcome {
    let (sample, perturbation) = sample_scenario(scenario, config, k);
    let result = crate::sim::run(&sample)
        .map(|r| SampleMetrics::of(&r))
        .map_err(|e| e.to_string());
    let verdict = match &result {
        Ok(m) => fall_or_fault(m),
        Err(e) => Some(format!("error: {e}")),
    };
    SampleOutcome {
        index: k,
        perturbation,
        survived: verdict.is_none(),
        verdict,
        result,
    }
}

/// The `p`-th percentile (0 < p ≤ 100) of `values` by the nearest-rank method: the
/// smallest value with at least p % of the values at or below it. NaN for no values
/// (NaN values sort last).
pub fn percentile(values: &[f64], p: f64) -> f64 {
    if values.is_empty() || !(p > 0.0 && p <= 100.0) {
        return f64::NAN;
    }
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let rank = ((p / 100.0) * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

/// p50, p95 and max of a set of values (NaN if empty).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Quantiles {
    /// Median (nearest rank).
    pub p50: f64,
    /// 95th percentile (nearest rank).
    pub p95: f64,
    /// Largest.
    pub max: f64,
}

impl Quantiles {
    /// The quantiles of `values`.
    pub fn of(values: &[f64]) -> Quantiles {
        Quantiles {
            p50: percentile(values, 50.0),
            p95: percentile(values, 95.0),
            max: percentile(values, 100.0),
        }
    }
}

/// Statistics of one coordinate's error over the samples that ran to the end.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CoordinateStats {
    /// Coordinate name.
    pub coordinate: String,
    /// `mm` or `deg`.
    pub unit: String,
    /// Over samples: each sample's max |error|.
    pub max_abs: Quantiles,
    /// Over samples: each sample's RMSE.
    pub rmse: Quantiles,
}

/// A sample that did not survive.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Casualty {
    /// Sample index k.
    pub index: usize,
    /// Its seed ([`sample_seed`]).
    pub seed: u64,
    /// Why (fell, fault cycles, the simulator's error).
    pub reason: String,
}

/// The summary of one scenario's sweep.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepSummary {
    /// Scenario name.
    pub scenario: String,
    /// Samples run.
    pub samples: usize,
    /// Samples that survived.
    pub survived: usize,
    /// `survived / samples`.
    pub survival: f64,
    /// Samples that ran to the end (the statistics are over these, fallen ones included).
    pub completed: usize,
    /// Per active coordinate: quantiles of max |error| and RMSE.
    pub errors: Vec<CoordinateStats>,
    /// Quantiles of the peak true cable tension (N).
    pub force_max: Quantiles,
    /// The samples that did not survive, by index.
    pub casualties: Vec<Casualty>,
}

/// Summarises the outcomes of one scenario's samples.
pub fn summarize(scenario: &str, outcomes: &[SampleOutcome]) -> SweepSummary {
    let completed: Vec<&SampleMetrics> = outcomes
        .iter()
        .filter_map(|o| o.result.as_ref().ok())
        .collect();
    let names: Vec<(String, String)> = completed.first().map_or_else(Vec::new, |m| {
        m.errors
            .iter()
            .map(|e| (e.coordinate.clone(), e.unit.clone()))
            .collect()
    });
    let errors = names
        .into_iter()
        .enumerate()
        .map(|(c, (coordinate, unit))| {
            let column = |f: fn(&CoordinateError) -> f64| -> Vec<f64> {
                completed
                    .iter()
                    .filter_map(|m| m.errors.get(c).map(f))
                    .collect()
            };
            CoordinateStats {
                coordinate,
                unit,
                max_abs: Quantiles::of(&column(|e| e.max_abs)),
                rmse: Quantiles::of(&column(|e| e.rmse)),
            }
        })
        .collect();
    let forces: Vec<f64> = completed.iter().map(|m| m.force_max).collect();
    let mut casualties: Vec<Casualty> = outcomes
        .iter()
        .filter(|o| !o.survived)
        .map(|o| Casualty {
            index: o.index,
            seed: o.perturbation.seed,
            reason: o.verdict.clone().unwrap_or_default(),
        })
        .collect();
    casualties.sort_by_key(|c| c.index);
    let survived = outcomes.iter().filter(|o| o.survived).count();
    SweepSummary {
        scenario: scenario.to_string(),
        samples: outcomes.len(),
        survived,
        survival: if outcomes.is_empty() {
            f64::NAN
        } else {
            survived as f64 / outcomes.len() as f64
        },
        completed: completed.len(),
        errors,
        force_max: Quantiles::of(&forces),
        casualties,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot() -> Robot {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../robots/paper-config1.toml");
        taut_model::load(&path).expect("robot loads")
    }

    #[test]
    fn the_same_seed_draws_the_same_perturbation_and_another_seed_another() {
        let r = robot();
        let spread = Spread::default();
        let a = Perturbation::draw(&r, &spread, sample_seed(1, "config1-circle-s1", 0));
        let b = Perturbation::draw(&r, &spread, sample_seed(1, "config1-circle-s1", 0));
        assert_eq!(a, b);
        for other in [
            sample_seed(2, "config1-circle-s1", 0),
            sample_seed(1, "config1-circle-s2", 0),
            sample_seed(1, "config1-circle-s1", 1),
        ] {
            let c = Perturbation::draw(&r, &spread, other);
            assert_ne!(a.seed, c.seed);
            assert_ne!(a.anchor_offsets, c.anchor_offsets);
            assert_ne!(a.mass_factor, c.mass_factor);
            assert_ne!(a.plant_seed, c.plant_seed);
        }
    }

    #[test]
    fn draws_stay_within_their_bounds_and_fill_them() {
        let r = robot();
        let spread = Spread {
            offset: 5e-3,
            ..Spread::default()
        };
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut gain_range = (f64::INFINITY, f64::NEG_INFINITY);
        for k in 0..500 {
            let p = Perturbation::draw(&r, &spread, sample_seed(7, "s", k));
            for o in p.anchor_offsets.iter().chain(&p.attachment_offsets) {
                // planar-xz: x and z perturbed, y never.
                assert_eq!(o[1], 0.0);
                for v in [o[0], o[2]] {
                    assert!(v.abs() <= 5e-3, "{v}");
                    lo = lo.min(v);
                    hi = hi.max(v);
                }
            }
            assert!((p.mass_factor - 1.0).abs() <= 0.10);
            assert!((p.inertia_factor - 1.0).abs() <= 0.10);
            assert!((p.cable_stiffness_factor - 1.0).abs() <= 0.30);
            assert!((p.drive_time_constant_factor - 1.0).abs() <= 0.50);
            assert_eq!(p.load_cell_gain.len(), 4);
            for &g in &p.load_cell_gain {
                assert!((g - 1.0).abs() <= 0.03, "{g}");
                gain_range = (gain_range.0.min(g), gain_range.1.max(g));
            }
        }
        // The draws use the whole range, not a sliver of it.
        assert!(lo < -4.5e-3 && hi > 4.5e-3, "[{lo}, {hi}]");
        assert!(
            gain_range.0 < 0.975 && gain_range.1 > 1.025,
            "{gain_range:?}"
        );
    }

    #[test]
    fn applied_perturbation_composes_with_the_scenarios_plant_options() {
        let r = robot();
        let p = Perturbation::draw(&r, &Spread::default(), 42);
        let base = PlantOptions {
            mass_scale: 1.2,
            anchor_offsets: vec![[0.001, 0.0, 0.0]; 4],
            ..PlantOptions::default()
        };
        let o = p.apply(&base, &r);
        assert_eq!(o.mass_scale, 1.2 * p.mass_factor);
        let inertia = o.mass_scale * o.inertia_scale;
        assert!((inertia - 1.2 * p.inertia_factor).abs() < 1e-12);
        assert_eq!(o.anchor_offsets[2][0], 0.001 + p.anchor_offsets[2][0]);
        assert_eq!(o.attachment_offsets, p.attachment_offsets);
        assert_eq!(
            o.cable_stiffness,
            Some(r.cable_stiffness * p.cable_stiffness_factor)
        );
        assert_eq!(o.load_cell_gain, p.load_cell_gain);
        assert_eq!(o.seed, p.plant_seed);
        assert_eq!(o.step, base.step);
        let plant = p.apply(&base, &r).plant_robot(&r).expect("valid");
        assert!((plant.inertia[(1, 1)] - r.inertia[(1, 1)] * 1.2 * p.inertia_factor).abs() < 1e-12);
        assert!((plant.mass - r.mass * 1.2 * p.mass_factor).abs() < 1e-12);
    }

    #[test]
    fn percentiles_of_a_known_set() {
        let values: Vec<f64> = (1..=100).rev().map(f64::from).collect();
        assert_eq!(percentile(&values, 50.0), 50.0);
        assert_eq!(percentile(&values, 95.0), 95.0);
        assert_eq!(percentile(&values, 100.0), 100.0);
        assert_eq!(percentile(&values, 0.5), 1.0);
        let q = Quantiles::of(&[3.0, 1.0, 2.0]);
        assert_eq!((q.p50, q.p95, q.max), (2.0, 3.0, 3.0));
        assert_eq!(Quantiles::of(&[7.5]).p95, 7.5);
        assert!(percentile(&[], 50.0).is_nan());
        assert!(percentile(&[1.0], 0.0).is_nan());
    }

    #[test]
    fn bad_settings_are_clear_errors() {
        for (samples, d, text) in [
            (0, 2.0, "--sweep"),
            (-3, 2.0, "--sweep"),
            (MAX_SAMPLES + 1, 2.0, "--sweep"),
            (10, -1.0, "--sweep-d"),
            (10, 1000.0, "--sweep-d"),
            (10, f64::NAN, "--sweep-d"),
        ] {
            let err = SweepConfig::new(samples, 1, d).unwrap_err().to_string();
            assert!(err.starts_with(text), "{err}");
        }
        let ok = SweepConfig::new(3, 9, 5.0).unwrap();
        assert_eq!((ok.samples, ok.seed, ok.spread.offset), (3, 9, 5e-3));
    }

    fn outcome(index: usize, z_max: f64, faults: u64) -> SampleOutcome {
        let metrics = SampleMetrics {
            errors: vec![
                CoordinateError {
                    coordinate: "x".into(),
                    unit: "mm".into(),
                    max_abs: index as f64,
                    rmse: 0.5,
                },
                CoordinateError {
                    coordinate: "z".into(),
                    unit: "mm".into(),
                    max_abs: z_max,
                    rmse: 0.1,
                },
            ],
            force_max: 80.0 + index as f64,
            slack_cycles: 0,
            infeasible_cycles: 0,
            fault_cycles: faults,
        };
        let verdict = fall_or_fault(&metrics);
        SampleOutcome {
            index,
            perturbation: Perturbation::draw(&robot(), &Spread::default(), index as u64),
            survived: verdict.is_none(),
            verdict,
            result: Ok(metrics),
        }
    }

    #[test]
    fn survival_counts_falls_faults_and_errors_as_losses() {
        let mut outcomes = vec![
            outcome(0, 1.0, 0),
            outcome(1, 49.9, 0),
            outcome(2, 50.0, 0),
            outcome(3, 1.0, 2),
        ];
        let mut failed = outcome(4, 1.0, 0);
        failed.result = Err("the plant diverged".into());
        failed.survived = false;
        failed.verdict = Some("error: the plant diverged".into());
        outcomes.push(failed);
        let s = summarize("test", &outcomes);
        assert_eq!((s.samples, s.survived, s.completed), (5, 2, 4));
        assert_eq!(s.survival, 0.4);
        let lost: Vec<usize> = s.casualties.iter().map(|c| c.index).collect();
        assert_eq!(lost, [2, 3, 4]);
        assert!(
            s.casualties[0].reason.contains("fell"),
            "{:?}",
            s.casualties
        );
        assert!(s.casualties[2].reason.contains("diverged"));
        assert_eq!(s.errors[0].max_abs.max, 3.0);
        assert_eq!(s.force_max.p50, 81.0);
    }
}
