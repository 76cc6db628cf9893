//! Generated l + J + M + G evaluation against the nalgebra reference model, per robot
//! (`lengths_and_jacobian` computes l and J together, as a controller uses them).
//!
//! Goal (modelgen issue): the generated code ≥ 20× faster. Both are timed in the same run
//! on the same poses; BENCHMARKS.md records the ratio.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::Path;
use taut_generated::{paper_config1, spatial_cube8};
use taut_model::{Robot, dynamics, kinematics};

fn robot(name: &str) -> Robot {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("robots/{name}.toml"));
    taut_model::load(&path).expect("loads")
}

/// Poses spread around home, so branch predictors see varied data.
fn poses(robot: &Robot, count: usize) -> Vec<Vec<f64>> {
    let home = robot.home_coordinates();
    (0..count)
        .map(|i| {
            let t = i as f64 / count as f64 * std::f64::consts::TAU;
            home.iter()
                .enumerate()
                .map(|(k, h)| h + 0.05 * (t * (k + 1) as f64).sin())
                .collect()
        })
        .collect()
}

fn reference(robot: &Robot, q: &[f64]) -> f64 {
    let l = kinematics::lengths(robot, q);
    let j = kinematics::jacobian(robot, q);
    let m = dynamics::mass_matrix(robot, q);
    let g = dynamics::gravity(robot, q);
    l[0] + j[(0, 0)] + m[(0, 0)] + g[0]
}

fn l_j_m_g(c: &mut Criterion) {
    let mut group = c.benchmark_group("l_j_m_g");
    let planar = robot("paper-config1");
    let planar_poses: Vec<[f64; paper_config1::N]> = poses(&planar, 64)
        .into_iter()
        .map(|q| q.try_into().expect("n = 3"))
        .collect();
    group.bench_function("paper-config1/generated", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for q in &planar_poses {
                let q = black_box(q);
                let (l, j) = paper_config1::lengths_and_jacobian(q);
                let m = paper_config1::mass_matrix(q);
                let g = paper_config1::gravity(q);
                acc += l[0] + j[0][0] + m[0][0] + g[0];
            }
            acc
        })
    });
    group.bench_function("paper-config1/reference", |b| {
        b.iter(|| {
            planar_poses
                .iter()
                .map(|q| reference(&planar, black_box(q)))
                .sum::<f64>()
        })
    });
    let spatial = robot("spatial-cube8");
    let spatial_poses: Vec<[f64; spatial_cube8::N]> = poses(&spatial, 64)
        .into_iter()
        .map(|q| q.try_into().expect("n = 6"))
        .collect();
    group.bench_function("spatial-cube8/generated", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for q in &spatial_poses {
                let q = black_box(q);
                let (l, j) = spatial_cube8::lengths_and_jacobian(q);
                let m = spatial_cube8::mass_matrix(q);
                let g = spatial_cube8::gravity(q);
                acc += l[0] + j[0][0] + m[0][0] + g[0];
            }
            acc
        })
    });
    group.bench_function("spatial-cube8/reference", |b| {
        b.iter(|| {
            spatial_poses
                .iter()
                .map(|q| reference(&spatial, black_box(q)))
                .sum::<f64>()
        })
    });
    group.finish();
}

criterion_group!(benches, l_j_m_g);
criterion_main!(benches);
