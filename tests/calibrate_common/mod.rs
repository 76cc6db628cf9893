//! Shared by the calibration tests: plan a calibration tour, simulate it with the anchors
//! moved in the plant (the old description in the controller), and the true parameters.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use taut_calib::SensorLog;
use taut_calib::plan::{Plan, PlanOptions};
use taut_model::Robot;
use taut_sim::SimResult;
use taut_sim::plant::EncoderZero;
use taut_sim::scenario::Scenario;

/// Installs the generated registry's compiled controllers, as the `taut` binary does (the
/// runtime does not depend on generated code).
fn install_compiled() {
    taut_runtime::controllers::set_compiled(taut_runtime::controllers::Compiled {
        source_hash: taut_generated::source_hash,
        controller: taut_generated::controller,
    });
}

/// The repository's robots folder.
pub fn robots() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("robots")
}

/// Loads `robots/<file>`.
pub fn robot(file: &str) -> Robot {
    taut_model::load(&robots().join(file)).expect("robot loads")
}

/// A small deterministic generator (splitmix64) for the seeded cases.
pub struct Rng(pub u64);

impl Rng {
    /// Uniform in [−1, 1].
    pub fn symmetric(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

/// The plan and scenario files of `robot` with the anchors of `free` free, in a fresh
/// temporary folder named after `tag`.
pub fn planned(
    file: &str,
    free: &[usize],
    tag: &str,
    tune: impl Fn(&mut PlanOptions),
) -> (Robot, Plan, PathBuf) {
    let robot = robot(file);
    let mut options = PlanOptions::new(&robot, free.to_vec());
    tune(&mut options);
    let plan = taut_calib::plan(&robot, &options).expect("a plan");
    let dir = std::env::temp_dir().join(format!("taut-calib-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    std::fs::write(
        dir.join("tour-waypoints.csv"),
        taut_calib::plan::waypoints_csv(&robot, &plan),
    )
    .expect("waypoints");
    let robot_path = robots().join(file);
    let text = taut_calib::plan::scenario_toml(
        &robot,
        &robot_path.display().to_string(),
        &robot_path.display().to_string(),
        "tour-waypoints.csv",
        &plan,
        &options,
    );
    let scenario = dir.join("tour.toml");
    std::fs::write(&scenario, text).expect("scenario");
    (robot, plan, scenario)
}

/// One simulated calibration run and its truth.
pub struct Run {
    /// The run.
    pub result: SimResult,
    /// Its raw sensors.
    pub log: SensorLog,
    /// The plant's true anchors (m).
    pub anchors: Vec<[f64; 3]>,
    /// The true encoder zero offsets `zero − true span at zeroing` (m).
    pub offsets: Vec<f64>,
}

/// Runs the scenario at `path` with the plant's anchors moved by `offsets`, the encoders
/// zeroed to the description's spans (as on the robot), load-cell noise seed `seed`.
pub fn simulate(path: &Path, offsets: &[[f64; 3]], seed: u64, duration: Option<f64>) -> Run {
    simulate_with(path, offsets, seed, duration, |_| {})
}

/// [`simulate`] with the scenario changed by `tune` first (e.g. the plant's EA).
pub fn simulate_with(
    path: &Path,
    offsets: &[[f64; 3]],
    seed: u64,
    duration: Option<f64>,
    tune: impl FnOnce(&mut Scenario),
) -> Run {
    let mut scenario = Scenario::load(path).expect("scenario loads");
    tune(&mut scenario);
    scenario.plant.anchor_offsets = offsets.to_vec();
    scenario.plant.encoder_zero = EncoderZero::Description;
    scenario.plant.seed = seed;
    if let Some(d) = duration {
        scenario.duration = d;
    }
    install_compiled();
    let result = taut_sim::run(&scenario).expect("the calibration run completes");
    let plant = scenario
        .plant
        .plant_robot(&scenario.robot)
        .expect("plant robot");
    let anchors: Vec<[f64; 3]> = plant.cables.iter().map(|c| c.anchor).collect();
    let spans = taut_model::kinematics::lengths(&plant, &plant.home_coordinates());
    let l = &result.log;
    let offsets = l
        .encoder_zero
        .iter()
        .zip(spans.iter())
        .map(|(z, s)| z - s)
        .collect();
    let log = SensorLog {
        cables: l.cables.clone(),
        time: l.time.clone(),
        encoder: l.encoder_length.clone(),
        force: l.measured_force.clone(),
        zero: l.encoder_zero.clone(),
    };
    Run {
        result,
        log,
        anchors,
        offsets,
    }
}

/// Largest |error| of the free anchors' coordinates and of the encoder offsets (m).
pub fn errors(cal: &taut_calib::Calibration, run: &Run) -> (f64, f64) {
    let anchor = cal
        .anchors
        .iter()
        .flat_map(|a| (0..3).map(move |k| (a.estimate[k] - run.anchors[a.index][k]).abs()))
        .fold(0.0, f64::max);
    let offset = cal
        .encoder_offsets
        .iter()
        .zip(&run.offsets)
        .map(|(o, t)| (o.estimate - t).abs())
        .fold(0.0, f64::max);
    (anchor, offset)
}
