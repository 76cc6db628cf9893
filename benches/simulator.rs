//! Simulator benchmark (simulation issue; results in BENCHMARKS.md).
//!
//! - `run_20s`: one closed-loop run of 20 s of simulated time — the paper robot
//!   (configuration 1) on scenario 1's circle (`scenarios/config1-circle-s1.toml` cut to
//!   20 s): 20 000 control cycles of the generated controller at 1 ms and 200 000 RK4 steps
//!   of the plant at 0.1 ms, with logging, metrics and the trajectory's feasibility check.
//!   Goal: ≤ 0.2 s (≥ 100× real time).
//! - `run_20s_interpreted`: the same run with the controller interpreted from the
//!   description's IR (`taut-interp`; the description's hash is flipped so the runtime
//!   treats its compiled module as stale, exactly as after an edit). Goal (#12): ≥ 20× real
//!   time, i.e. ≤ 1 s. `interpreted_program_build`: building that program from the
//!   description (what an edit costs before the first cycle).
//! - Baselines in the same run, to see where the time goes: `plant_only_20s` (the same
//!   plant, 200 000 RK4 steps holding its home command, no controller) and
//!   `feasibility_check` (the pre-run check of the planned trajectory alone).

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;
use taut_sim::plant::Plant;
use taut_sim::{Scenario, run};

/// Installs the generated registry's compiled controllers, as the `taut` binary does (the
/// runtime does not depend on generated code).
fn install_compiled() {
    taut_runtime::controllers::set_compiled(taut_runtime::controllers::Compiled {
        source_hash: taut_generated::source_hash,
        controller: taut_generated::controller,
    });
}

fn scenario() -> Scenario {
    install_compiled();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/config1-circle-s1.toml");
    let mut sc = Scenario::load(&path).expect("scenario loads");
    sc.duration = 20.0;
    sc
}

fn simulator(c: &mut Criterion) {
    let sc = scenario();
    let mut group = c.benchmark_group("simulator");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(15));
    group.bench_function("run_20s", |b| {
        b.iter(|| {
            let r = run(black_box(&sc)).expect("runs");
            black_box(r.metrics.force_max)
        })
    });
    taut_runtime::controllers::set_program_builder(|robot| {
        taut_modelgen::interpreted::controller_program(robot).map_err(|e| e.to_string())
    });
    let mut stale = sc.clone();
    stale.robot.source_hash ^= 1;
    assert!(taut_runtime::controllers::notice(&stale.robot).is_some());
    group.bench_function("run_20s_interpreted", |b| {
        b.iter(|| {
            let r = run(black_box(&stale)).expect("runs");
            black_box(r.metrics.force_max)
        })
    });
    group.bench_function("interpreted_program_build", |b| {
        b.iter(|| {
            taut_modelgen::interpreted::controller_program(black_box(&sc.robot)).expect("builds")
        })
    });
    group.bench_function("plant_only_20s", |b| {
        let home = sc.robot.home_coordinates();
        let motor = vec![0.0; sc.robot.m()];
        let td = vec![0.0; sc.robot.n()];
        b.iter(|| {
            let mut plant = Plant::new(&sc.robot, &home, sc.limits, &sc.plant).expect("plant");
            for _ in 0..200_000 {
                plant.step(&motor, &td);
            }
            black_box(plant.q()[0])
        })
    });
    group.bench_function("feasibility_check", |b| {
        b.iter(|| {
            taut_sim::trajectory::check_feasible(
                &sc.trajectory,
                &sc.robot,
                sc.limits,
                sc.check_step,
            )
            .expect("feasible")
        })
    });
    group.finish();
}

criterion_group!(benches, simulator);
criterion_main!(benches);
