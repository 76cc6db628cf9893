//! Supervisor benchmark (issue 14; results in BENCHMARKS.md, "Supervisor cycle").
//!
//! - `supervisor_cycle/running`: one `Supervisor::step` of a four-cable robot in Running
//!   with a model report, so every check runs: the bus and threshold checks, the
//!   plausibility checks (length consistency, encoder against drive speed, load-cell
//!   wrench, force step, stuck load cell, drive response, tracking, workspace, command) and
//!   the tension governor on the speeds sent. The robot around it is the supervisor tests'
//!   rig (`runtime/tests/supervisor_rig.rs`: emulated CiA 402 drives, toggling load cells,
//!   a cable model), whose own bookkeeping is part of the time.
//! - `supervisor_cycle/running-length-drift`: the same with a calibrated description's
//!   length-drift check on (0.3 mm).
//! - `supervisor_cycle/controller-step`: the baseline in the same run, the paper robot's
//!   generated `Controller::step` at rest at home (the loop's other per-cycle work), so the
//!   supervisor's cost is reported as a ratio to it.
//!
//! The load cells alternate by ±5 mN around 60 N and the encoders creep by 1 µm a cycle
//! (a live robot at rest): no check trips, and the supervisor stays in Running throughout
//! (asserted before timing).

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Duration;
use taut_core::control::{Measurements, Reference};
use taut_generated::paper_config1;
use taut_runtime::supervisor::{Config, ModelReport, State};

// The rig allows its own unused accessors (`#![allow(dead_code)]` in the file).
#[path = "../runtime/tests/supervisor_rig.rs"]
mod rig;

use rig::{M, Rig};

/// A rig in Running with a consistent model report, past the enable window.
fn running(length_drift: Option<f64>) -> Rig {
    let mut config = Config::default();
    config.plausibility.length_drift = length_drift;
    let mut rig = Rig::new(config);
    rig.forces = [60.0; M];
    rig.model = Some(ModelReport {
        commanded_forces: [60.0; M],
        ..ModelReport::nominal([0.7; M])
    });
    rig.start();
    for k in 0..1000 {
        live(&mut rig, k);
        assert_eq!(rig.cycle().state, State::Running);
    }
    assert_eq!(rig.sup.drain_faults().count(), 0);
    rig
}

/// A live robot at rest: load cells ±5 mN around 60 N, encoders 1 µm up and down.
fn live(rig: &mut Rig, k: u32) {
    let d = if k % 2 == 0 { 0.005 } else { -0.005 };
    rig.forces = [60.0 + d; M];
    let l = if k % 2 == 0 { 0.7 } else { 0.700_001 };
    if let Some(m) = rig.model.as_mut() {
        m.encoder_lengths = [l; M];
    }
}

fn supervisor_cycle(c: &mut Criterion) {
    let mut group = c.benchmark_group("supervisor_cycle");
    for (name, drift) in [("running", None), ("running-length-drift", Some(0.3e-3))] {
        let mut rig = running(drift);
        let mut k = 0u32;
        group.bench_function(name, |b| {
            b.iter(|| {
                live(&mut rig, k);
                k = k.wrapping_add(1);
                black_box(rig.cycle())
            })
        });
        assert_eq!(rig.sup.state(), State::Running, "{name}: stayed in Running");
        assert_eq!(rig.sup.drain_faults().count(), 0, "{name}: no fault");
    }

    let mut controller = paper_config1::Controller::default();
    let home = paper_config1::defaults::HOME;
    let reference = Reference::at_rest(home);
    let mut measured = Measurements {
        lengths: paper_config1::cable_lengths(&home),
        cable_rates: [0.0; paper_config1::M],
        forces: [0.0; paper_config1::M],
    };
    for _ in 0..1000 {
        measured.forces = controller.step(&measured, &reference).forces;
    }
    group.bench_function("controller-step", |b| {
        b.iter(|| {
            let out = controller.step(black_box(&measured), black_box(&reference));
            measured.forces = out.forces;
            out
        })
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    targets = supervisor_cycle
}
criterion_main!(benches);
