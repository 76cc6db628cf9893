//! Calibration benchmark (issue 13; results in BENCHMARKS.md).
//!
//! `calibrate_60s_log`: `taut_calib::calibrate` on the raw sensors of a 60 s run — the
//! planned calibration tour of configuration 1 (`taut calibrate plan … --free 4`) cut to
//! 60 s, simulated with A4 moved by (+12, −17) mm and the encoders zeroed to the old
//! description: 60 000 samples at 1 ms, A4 (x, z) and four encoder offsets, poses
//! eliminated per sample. Goal: ≤ 2 s.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;
use taut_calib::plan::PlanOptions;
use taut_calib::{Options, SensorLog, calibrate};
use taut_sim::Scenario;
use taut_sim::plant::EncoderZero;

/// Installs the generated registry's compiled controllers, as the `taut` binary does (the
/// runtime does not depend on generated code).
fn install_compiled() {
    taut_runtime::controllers::set_compiled(taut_runtime::controllers::Compiled {
        source_hash: taut_generated::source_hash,
        controller: taut_generated::controller,
    });
}

fn sixty_second_log() -> (taut_model::Robot, SensorLog) {
    install_compiled();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let robot_path = root.join("robots/paper-config1.toml");
    let robot = taut_model::load(&robot_path).expect("robot");
    let options = PlanOptions::new(&robot, vec![3]);
    let plan = taut_calib::plan(&robot, &options).expect("plan");
    let dir = std::env::temp_dir().join(format!("taut-calib-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    std::fs::write(
        dir.join("w.csv"),
        taut_calib::plan::waypoints_csv(&robot, &plan),
    )
    .expect("w");
    let text = taut_calib::plan::scenario_toml(
        &robot,
        &robot_path.display().to_string(),
        &robot_path.display().to_string(),
        "w.csv",
        &plan,
        &options,
    );
    let path = dir.join("tour.toml");
    std::fs::write(&path, text).expect("scenario");
    let mut sc = Scenario::load(&path).expect("scenario loads");
    sc.duration = 60.0;
    sc.plant.anchor_offsets = vec![[0.0; 3], [0.0; 3], [0.0; 3], [0.012, 0.0, -0.017]];
    sc.plant.encoder_zero = EncoderZero::Description;
    let r = taut_sim::run(&sc).expect("runs");
    let l = r.log;
    let log = SensorLog {
        cables: l.cables.clone(),
        time: l.time.clone(),
        encoder: l.encoder_length.clone(),
        force: l.measured_force.clone(),
        zero: l.encoder_zero.clone(),
    };
    (robot, log)
}

fn calibration(c: &mut Criterion) {
    let (robot, log) = sixty_second_log();
    let options = Options::with_free(&robot, vec![3]);
    let mut group = c.benchmark_group("calibrate");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(20));
    group.bench_function("calibrate_60s_log", |b| {
        b.iter(|| {
            let cal = calibrate(black_box(&robot), black_box(&log), &options).expect("calibrates");
            black_box(cal.anchors[0].estimate)
        })
    });
    group.finish();
}

criterion_group!(benches, calibration);
criterion_main!(benches);
