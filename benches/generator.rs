//! Generator wall time per robot: description → symbolic model → scheduled programs →
//! emitted Rust source (everything `taut-gen` does but writing the file).
//!
//! Goals (modelgen issue): ≤ 100 ms warm for the paper robot, ≤ 1 s for the spatial
//! 8-cable robot. Results are recorded in BENCHMARKS.md.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::Path;

fn generator(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut group = c.benchmark_group("generator");
    group.sample_size(20);
    for name in ["paper-config1", "spatial-cube8"] {
        let path = root.join(format!("robots/{name}.toml"));
        group.bench_function(name, |b| {
            b.iter(|| {
                let generated =
                    taut_modelgen::emit::generate_robot(black_box(&path), root).expect("generates");
                black_box(generated)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, generator);
criterion_main!(benches);
