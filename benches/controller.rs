//! Controller benchmarks (controller issue; results in BENCHMARKS.md).
//!
//! - `redistribution_r1`: force redistribution with redundancy 1 on the paper robot
//!   (paper-config1): the generated closed form against the clarabel reference QP
//!   (`taut_model::redistribution`, default `QpSettings`, every tolerance 1e-12), clarabel
//!   with its own default tolerances (1e-8) and the core active-set solver, all on the
//!   same 64 random feasible problems (J at random poses near home, `w = −Jᵀu*` with u*
//!   uniform in the box). One iteration is one call; the problems are cycled through.
//!   Goal: ≤ 60 ns median, ≥ 500× faster than clarabel.
//! - `controller_step`: one `Controller::step` of paper-config1 in steady operation along
//!   a circle against the nalgebra reference controller of
//!   `tests/reference_controller/mod.rs` (taut-model FK to convergence, SVD velocity,
//!   M/C/G, the law, clarabel redistribution, drive layer) on the same trajectory.
//!   Goal: ≤ 1 µs median, ≥ 10× faster than the reference.
//! - `step_parts`: the parts of the paper robot's step (forward kinematics, the
//!   plausibility checks, the parameters' validation (`validate`, and the step's
//!   `is_valid`), velocity, law B, redistribution,
//!   cable rates and drive) timed alone on the states of a steady lap, to see where the
//!   step's time goes.
//! - `scaling`: for every generated robot (m = 4, 6, 7, 8, 12 cables, planar and spatial),
//!   the redistribution solver the controller uses (closed form for r = 1, the core
//!   active set otherwise, warm-started along the trajectory as in the controller; for
//!   r ≥ 2 also cold) on the problems the controller itself solves along the circle, and
//!   `Controller::step`. Goal for spatial-cube8 (r = 2): solver ≤ 2 µs median.
//!   `cargo run --release --example scaling_plot` draws docs/img/scaling.svg from the
//!   results.
//!
//! The circle: x–z plane, radius 30 mm through the home pose, one lap in 4 s at the
//! robot's control period (1 ms: 4000 cycles, cycled through; the lap closes smoothly).
//! The measurements are the exact cable lengths and rates of the trajectory (perfect
//! tracking) and the forces the controller commanded in the previous cycle (perfect force
//! tracking); each controller runs one lap before it is timed, and the share of cycles
//! with status `Ok` on the next lap is printed to stderr.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use nalgebra::{DMatrix, DVector};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;
use taut_core::control::{CableController, Measurements, Reference, Status};
use taut_core::redistribution::{ActiveSet, RedistributionStatus};
use taut_generated::{
    paper_config1, paper_config2, planar_6, planar_8, spatial_7, spatial_12, spatial_cube8,
};
use taut_model::redistribution::QpSettings;
use taut_model::{Limits, Robot, kinematics};

#[allow(dead_code)] // the bench uses the controller, not every accessor
#[path = "../tests/reference_controller/mod.rs"]
mod reference_controller;

/// Radius of the benchmark circle (m).
const RADIUS: f64 = 0.03;
/// Duration of one lap (s).
const LAP: f64 = 4.0;
/// Random redistribution problems of `redistribution_r1`.
const PROBLEMS: usize = 64;

fn robot(name: &str) -> Robot {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("robots/{name}.toml"));
    taut_model::load(&path).expect("loads")
}

fn configure(group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>) {
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(3));
}

/// The desired trajectory at time `t`: a circle of radius [`RADIUS`] in the x–z plane
/// through `home` (x = x₀ + r sin φ, z = z₀ + r (1 − cos φ), φ = ωt), to the jerk.
fn circle<const N: usize>(home: [f64; N], t: f64) -> Reference<N> {
    let (x, z) = (0, if N == 3 { 1 } else { 2 });
    let omega = std::f64::consts::TAU / LAP;
    let (s, c) = (omega * t).sin_cos();
    let r = RADIUS;
    let mut reference = Reference::at_rest(home);
    reference.x[x] += r * s;
    reference.x[z] += r * (1.0 - c);
    reference.xd[x] = r * omega * c;
    reference.xd[z] = r * omega * s;
    reference.xdd[x] = -r * omega * omega * s;
    reference.xdd[z] = r * omega * omega * c;
    reference.xddd[x] = -r * omega.powi(3) * c;
    reference.xddd[z] = r * omega.powi(3) * s;
    reference
}

/// One lap of the circle: per cycle the reference and the measurements of perfect
/// tracking (forces zero here, filled in from the previous output while running).
struct Lap<const N: usize, const M: usize> {
    references: Vec<Reference<N>>,
    measurements: Vec<Measurements<M>>,
}

impl<const N: usize, const M: usize> Lap<N, M> {
    fn new(
        home: [f64; N],
        period: f64,
        lengths: fn(&[f64; N]) -> [f64; M],
        rates: fn(&[f64; N], &[f64; N]) -> [f64; M],
    ) -> Self {
        let cycles = (LAP / period).round() as usize;
        let references: Vec<Reference<N>> = (0..cycles)
            .map(|k| circle(home, k as f64 * period))
            .collect();
        let measurements = references
            .iter()
            .map(|r| Measurements {
                lengths: lengths(&r.x),
                cable_rates: rates(&r.x, &r.xd),
                forces: [0.0; M],
            })
            .collect();
        Lap {
            references,
            measurements,
        }
    }

    fn len(&self) -> usize {
        self.references.len()
    }
}

/// Runs `controller` once around `lap` (feeding back its forces), returning the share of
/// `Ok` cycles and every cycle's redistribution problem (J at the estimated pose, the
/// law's wrench).
#[allow(clippy::type_complexity)]
fn run_lap<const N: usize, const M: usize, C: CableController<N, M>>(
    controller: &mut C,
    lap: &Lap<N, M>,
    forces: &mut [f64; M],
    jacobian: fn(&[f64; N]) -> [[f64; N]; M],
) -> (f64, Vec<([[f64; N]; M], [f64; N])>) {
    let mut ok = 0;
    let mut problems = Vec::with_capacity(lap.len());
    for (reference, measured) in lap.references.iter().zip(&lap.measurements) {
        let measured = Measurements {
            forces: *forces,
            ..*measured
        };
        let out = controller.step(&measured, reference);
        if out.status == Status::Ok {
            ok += 1;
        }
        *forces = out.forces;
        problems.push((jacobian(&out.pose), out.wrench));
    }
    (ok as f64 / lap.len() as f64, problems)
}

/// Times `controller.step` cycling around `lap` in steady operation.
fn bench_step<const N: usize, const M: usize, C: CableController<N, M>>(
    b: &mut criterion::Bencher<'_>,
    mut controller: C,
    lap: &Lap<N, M>,
    mut forces: [f64; M],
) {
    let mut k = 0;
    b.iter(|| {
        let measured = Measurements {
            forces,
            ..lap.measurements[k]
        };
        let out = controller.step(black_box(&measured), black_box(&lap.references[k]));
        forces = out.forces;
        k += 1;
        if k == lap.len() {
            k = 0;
        }
        out
    });
}

/// The paper robot's random feasible r = 1 problems: J at poses within ±40 mm and
/// ±0.1 rad of home, `w = −Jᵀu*` with u* uniform in `[u_min, u_max]`.
fn random_problems(robot: &Robot, count: usize) -> Vec<(DMatrix<f64>, DVector<f64>)> {
    let mut rng = SmallRng::seed_from_u64(0x7a07);
    let home = robot.home_coordinates();
    (0..count)
        .map(|_| {
            let q: Vec<f64> = home
                .iter()
                .enumerate()
                .map(|(k, h)| {
                    let spread = if robot.dof.is_angle(k) { 0.1 } else { 0.04 };
                    h + rng.random_range(-spread..spread)
                })
                .collect();
            let j = kinematics::jacobian(robot, &q);
            let u = DVector::from_fn(robot.m(), |_, _| {
                rng.random_range(robot.limits.u_min..robot.limits.u_max)
            });
            let w = -(j.transpose() * u);
            (j, w)
        })
        .collect()
}

fn fixed<const N: usize, const M: usize>(
    j: &DMatrix<f64>,
    w: &DVector<f64>,
) -> ([[f64; N]; M], [f64; N]) {
    (
        std::array::from_fn(|i| std::array::from_fn(|k| j[(i, k)])),
        std::array::from_fn(|k| w[k]),
    )
}

fn redistribution_r1(c: &mut Criterion) {
    use paper_config1::{M, N, U_MAX, U_MIN};
    let robot = robot(paper_config1::NAME);
    let limits = Limits {
        u_min: U_MIN,
        u_max: U_MAX,
    };
    let problems = random_problems(&robot, PROBLEMS);
    let fixed_problems: Vec<([[f64; N]; M], [f64; N])> =
        problems.iter().map(|(j, w)| fixed(j, w)).collect();
    let reference = QpSettings::default();
    let clarabel_defaults = QpSettings {
        tol_gap_abs: 1e-8,
        tol_gap_rel: 1e-8,
        tol_feas: 1e-8,
        tol_infeas_abs: 1e-8,
        tol_infeas_rel: 1e-8,
        tol_ktratio: 1e-6,
        wrench_tolerance: 1e-6,
        ..QpSettings::default()
    };
    // The solvers agree on every problem before anything is timed.
    let mut worst = [0.0_f64; 2];
    for ((j, w), (jf, wf)) in problems.iter().zip(&fixed_problems) {
        let (u, status) = paper_config1::redistribute(jf, wf, U_MIN, U_MAX);
        assert_eq!(status, 0.0, "closed form solves every problem");
        let core = taut_core::redistribution::redistribute(
            jf,
            wf,
            U_MIN,
            U_MAX,
            &paper_config1::REDISTRIBUTION_WEIGHTS,
            &mut ActiveSet::new(),
        );
        assert_eq!(core.status, RedistributionStatus::Solved);
        for (k, settings) in [&reference, &clarabel_defaults].into_iter().enumerate() {
            let qp = taut_model::redistribution::redistribute(j, w, limits, settings);
            assert_eq!(
                qp.status,
                taut_model::redistribution::RedistributionStatus::Solved
            );
            for ((qp_u, core_u), u) in qp.forces.iter().zip(&core.u).zip(&u) {
                worst[k] = worst[k].max((qp_u - u).abs());
                assert!(
                    (core_u - u).abs() < 1e-9,
                    "core agrees with the closed form"
                );
            }
        }
    }
    eprintln!(
        "redistribution_r1: {PROBLEMS} problems, closed form vs clarabel max |Δu| = {:.1e} N (tol 1e-12), {:.1e} N (tol 1e-8)",
        worst[0], worst[1]
    );

    let mut group = c.benchmark_group("redistribution_r1");
    configure(&mut group);
    group.bench_function("generated", |b| {
        let mut k = 0;
        b.iter(|| {
            let (j, w) = &fixed_problems[k];
            k = (k + 1) % PROBLEMS;
            paper_config1::redistribute(black_box(j), black_box(w), U_MIN, U_MAX)
        })
    });
    group.bench_function("core-active-set", |b| {
        let mut k = 0;
        b.iter(|| {
            let (j, w) = &fixed_problems[k];
            k = (k + 1) % PROBLEMS;
            let mut cold = ActiveSet::new();
            taut_core::redistribution::redistribute(
                black_box(j),
                black_box(w),
                U_MIN,
                U_MAX,
                &paper_config1::REDISTRIBUTION_WEIGHTS,
                &mut cold,
            )
        })
    });
    for (id, settings) in [
        ("clarabel", &reference),
        ("clarabel-tol-1e-8", &clarabel_defaults),
    ] {
        group.bench_function(id, |b| {
            let mut k = 0;
            b.iter(|| {
                let (j, w) = &problems[k];
                k = (k + 1) % PROBLEMS;
                taut_model::redistribution::redistribute(
                    black_box(j),
                    black_box(w),
                    limits,
                    settings,
                )
            })
        });
    }
    group.finish();
}

fn controller_step(c: &mut Criterion) {
    use paper_config1::{M, N};
    let robot = robot(paper_config1::NAME);
    let mut generated = paper_config1::Controller::default();
    let lap = Lap::<N, M>::new(
        paper_config1::defaults::HOME,
        generated.params().period,
        paper_config1::cable_lengths,
        paper_config1::cable_rates,
    );
    let mut forces = [0.0; M];
    run_lap(&mut generated, &lap, &mut forces, paper_config1::jacobian);
    let (ok, _) = run_lap(&mut generated, &lap, &mut forces, paper_config1::jacobian);
    eprintln!(
        "controller_step: generated paper-config1, {:.1} % of cycles Ok",
        100.0 * ok
    );

    let mut reference = reference_controller::ReferenceController::new(
        &robot,
        reference_controller::Params::from_robot(&robot),
    );
    let reference_lap: Vec<(
        reference_controller::Measurements,
        reference_controller::Reference,
    )> = lap
        .references
        .iter()
        .zip(&lap.measurements)
        .map(|(r, m)| {
            (
                reference_controller::Measurements {
                    lengths: m.lengths.to_vec(),
                    cable_rates: m.cable_rates.to_vec(),
                    forces: vec![0.0; M],
                },
                reference_controller::Reference {
                    x: r.x.to_vec(),
                    xd: r.xd.to_vec(),
                    xdd: r.xdd.to_vec(),
                    xddd: r.xddd.to_vec(),
                },
            )
        })
        .collect();
    let mut reference_forces = vec![0.0; M];
    let step_reference = |controller: &mut reference_controller::ReferenceController,
                          forces: &mut Vec<f64>,
                          k: usize| {
        let (measured, desired) = &reference_lap[k];
        let measured = reference_controller::Measurements {
            forces: std::mem::take(forces),
            ..measured.clone()
        };
        let out = controller.step(black_box(&measured), black_box(desired));
        *forces = out.forces.clone();
        out
    };
    let mut ok = 0;
    for pass in 0..2 {
        for k in 0..reference_lap.len() {
            let out = step_reference(&mut reference, &mut reference_forces, k);
            if pass == 1 && out.status == Status::Ok {
                ok += 1;
            }
        }
    }
    eprintln!(
        "controller_step: reference paper-config1, {:.1} % of cycles Ok, {} FK failures",
        100.0 * ok as f64 / reference_lap.len() as f64,
        reference.fk_failures
    );

    // The robust mode (law C, observer on the load cells, slack floor) on the same lap.
    let mut robust =
        paper_config1::Controller::new(paper_config1::params(taut_core::control::Mode::Robust))
            .expect("valid parameters");
    let mut robust_forces = [0.0; M];
    run_lap(
        &mut robust,
        &lap,
        &mut robust_forces,
        paper_config1::jacobian,
    );
    let (ok, _) = run_lap(
        &mut robust,
        &lap,
        &mut robust_forces,
        paper_config1::jacobian,
    );
    eprintln!(
        "controller_step: generated paper-config1 robust mode, {:.1} % of cycles Ok",
        100.0 * ok
    );

    let mut group = c.benchmark_group("controller_step");
    configure(&mut group);
    group.bench_function("generated", |b| {
        bench_step(b, generated.clone(), &lap, forces)
    });
    group.bench_function("generated-robust", |b| {
        bench_step(b, robust.clone(), &lap, robust_forces)
    });
    group.bench_function("reference", |b| {
        let mut controller = reference.clone();
        let mut forces = reference_forces.clone();
        let mut k = 0;
        b.iter(|| {
            let out = step_reference(&mut controller, &mut forces, k);
            k = (k + 1) % reference_lap.len();
            out
        })
    });
    group.finish();
}

/// Where the paper robot's step spends its time: the parts of `Controller::step` timed
/// alone on the states of a steady lap (recorded from the outputs). The law's observer
/// and ū states are not public; they are approximated from the outputs (z₁ = 0,
/// z₂ = −M⁻¹ T̂_d, ū = M⁻¹ w of the last cycle), which exercises the same code.
fn step_parts(c: &mut Criterion) {
    use paper_config1::{M, N};
    let mut controller = paper_config1::Controller::default();
    let p = *controller.params();
    let lap = Lap::<N, M>::new(
        paper_config1::defaults::HOME,
        p.period,
        paper_config1::cable_lengths,
        paper_config1::cable_rates,
    );
    let mut forces = [0.0; M];
    run_lap(&mut controller, &lap, &mut forces, paper_config1::jacobian);
    let outputs: Vec<_> = lap
        .references
        .iter()
        .zip(&lap.measurements)
        .map(|(reference, measured)| {
            let measured = Measurements {
                forces,
                ..*measured
            };
            let out = controller.step(&measured, reference);
            forces = out.forces;
            out
        })
        .collect();
    let cycles = outputs.len();
    let previous = |k: usize| &outputs[(k + cycles - 1) % cycles];

    let mut group = c.benchmark_group("step_parts");
    configure(&mut group);
    group.bench_function("forward_kinematics", |b| {
        let mut k = 0;
        b.iter(|| {
            let q = paper_config1::forward_kinematics(
                black_box(&lap.measurements[k].lengths),
                black_box(&previous(k).pose),
            );
            k = (k + 1) % cycles;
            q
        })
    });
    group.bench_function("plausibility", |b| {
        let mut k = 0;
        b.iter(|| {
            let last = previous(k);
            let check = paper_config1::plausibility(
                black_box(&outputs[k].pose),
                black_box(&lap.measurements[k].lengths),
                black_box(&previous(k).forces),
                &lap.measurements[(k + cycles - 1) % cycles].lengths,
                &previous((k + cycles - 1) % cycles).forces,
                &last.pose,
                &last.rate,
                &lap.references[k].x,
                0.0,
                1.0,
                p.period,
                p.u_max,
                p.max_cable_speed,
            );
            k = (k + 1) % cycles;
            check
        })
    });
    group.bench_function("params_validate", |b| b.iter(|| black_box(&p).validate()));
    // What the step checks every cycle.
    group.bench_function("params_is_valid", |b| b.iter(|| black_box(&p).is_valid()));
    group.bench_function("velocity", |b| {
        let mut k = 0;
        b.iter(|| {
            let qd = paper_config1::velocity(
                black_box(&outputs[k].pose),
                black_box(&lap.measurements[k].cable_rates),
            );
            k = (k + 1) % cycles;
            qd
        })
    });
    group.bench_function("law_integral", |b| {
        let states: Vec<([f64; N], [f64; N])> = (0..cycles)
            .map(|k| {
                let last = previous(k);
                let mass = paper_config1::mass_matrix(&last.pose);
                (
                    std::array::from_fn(|i| -last.disturbance[i] / mass[i][i]),
                    std::array::from_fn(|i| last.wrench[i] / mass[i][i]),
                )
            })
            .collect();
        let mut k = 0;
        b.iter(|| {
            let (out, r, (z2, ubar)) = (&outputs[k], &lap.references[k], &states[k]);
            let law = paper_config1::law_integral(
                black_box(&out.pose),
                black_box(&out.rate),
                &r.x,
                &r.xd,
                &r.xdd,
                &r.xddd,
                &[0.0; N],
                z2,
                &previous(k).forces,
                &previous(k).forces,
                p.observer.flag(),
                &p.beta1,
                &p.beta2,
                &p.alpha,
                &p.beta,
                p.gamma1,
                p.gamma2,
                p.unit,
                p.period,
                &p.alpha_bar,
                &p.beta_bar,
                &p.rho_bar,
                ubar,
                0.0,
            );
            k = (k + 1) % cycles;
            law
        })
    });
    group.bench_function("redistribute", |b| {
        let problems: Vec<_> = outputs
            .iter()
            .map(|o| (paper_config1::jacobian(&o.pose), o.wrench))
            .collect();
        let mut k = 0;
        b.iter(|| {
            let (j, w) = &problems[k];
            k = (k + 1) % cycles;
            paper_config1::redistribute_closed_form(black_box(j), black_box(w), p.u_min, p.u_max)
        })
    });
    group.bench_function("cable_rates_and_drive", |b| {
        let mut k = 0;
        b.iter(|| {
            let r = &lap.references[k];
            let ld_d = paper_config1::cable_rates(black_box(&r.x), black_box(&r.xd));
            let drive = paper_config1::drive(
                black_box(&outputs[k].forces),
                black_box(&previous(k).forces),
                &ld_d,
                &[0.0; M],
                p.force_kp,
                p.force_ki,
                p.max_cable_speed,
                p.period,
                p.slack_floor,
            );
            k = (k + 1) % cycles;
            drive
        })
    });
    group.finish();
}

/// Solver and step of one generated robot in the `scaling` group. `solve` is the
/// redistribution the robot's controller uses; `warm` whether it keeps an active set.
#[allow(clippy::too_many_arguments)]
fn scale_robot<const N: usize, const M: usize, C, F>(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    mut controller: C,
    home: [f64; N],
    lengths: fn(&[f64; N]) -> [f64; M],
    rates: fn(&[f64; N], &[f64; N]) -> [f64; M],
    jacobian: fn(&[f64; N]) -> [[f64; N]; M],
    warm: bool,
    mut solve: F,
) where
    C: CableController<N, M> + Clone,
    F: FnMut(&[[f64; N]; M], &[f64; N], &mut ActiveSet<M>) -> [f64; M],
{
    let lap = Lap::new(home, controller.period(), lengths, rates);
    let mut forces = [0.0; M];
    run_lap(&mut controller, &lap, &mut forces, jacobian);
    let (ok, problems) = run_lap(&mut controller, &lap, &mut forces, jacobian);
    eprintln!(
        "scaling: {name} (m = {M}, r = {}), {:.1} % of cycles Ok",
        M - N,
        100.0 * ok
    );
    group.bench_function(BenchmarkId::new("solver", name), |b| {
        let mut active = ActiveSet::new();
        let mut k = 0;
        b.iter(|| {
            let (j, w) = &problems[k];
            k = (k + 1) % problems.len();
            solve(black_box(j), black_box(w), &mut active)
        })
    });
    if warm {
        group.bench_function(BenchmarkId::new("solver-cold", name), |b| {
            let mut k = 0;
            b.iter(|| {
                let (j, w) = &problems[k];
                k = (k + 1) % problems.len();
                solve(black_box(j), black_box(w), &mut ActiveSet::new())
            })
        });
    }
    group.bench_function(BenchmarkId::new("step", name), |b| {
        bench_step(b, controller.clone(), &lap, forces)
    });
}

macro_rules! scale {
    ($group:expr, $module:ident, closed_form) => {
        scale!(@ $group, $module, false, |j, w, _| {
            $module::redistribute(j, w, $module::U_MIN, $module::U_MAX).0
        })
    };
    ($group:expr, $module:ident, active_set) => {
        scale!(@ $group, $module, true, |j, w, active| {
            taut_core::redistribution::redistribute(
                j,
                w,
                $module::U_MIN,
                $module::U_MAX,
                &$module::REDISTRIBUTION_WEIGHTS,
                active,
            )
            .u
        })
    };
    (@ $group:expr, $module:ident, $warm:expr, $solve:expr) => {
        scale_robot(
            $group,
            $module::NAME,
            $module::Controller::default(),
            $module::defaults::HOME,
            $module::cable_lengths,
            $module::cable_rates,
            $module::jacobian,
            $warm,
            $solve,
        )
    };
}

fn scaling(c: &mut Criterion) {
    let mut group = c.benchmark_group("scaling");
    configure(&mut group);
    scale!(&mut group, paper_config1, closed_form);
    scale!(&mut group, paper_config2, closed_form);
    scale!(&mut group, planar_6, active_set);
    scale!(&mut group, planar_8, active_set);
    scale!(&mut group, spatial_7, closed_form);
    scale!(&mut group, spatial_cube8, active_set);
    scale!(&mut group, spatial_12, active_set);
    group.finish();
}

/// A redistribution problem: J and the wrench w.
type Problem<const N: usize, const M: usize> = ([[f64; N]; M], [f64; N]);

/// Feasible (`w = −Jᵀu*`, u* in the box) and infeasible (3–5 × the static load, a wrench
/// the box cannot realise) problems at random poses near home, `count` of each.
fn fallback_problems<const N: usize, const M: usize>(
    robot: &Robot,
    count: usize,
) -> (Vec<Problem<N, M>>, Vec<Problem<N, M>>) {
    let feasible = random_problems(robot, count)
        .iter()
        .map(|(j, w)| fixed(j, w))
        .collect();
    let mut rng = SmallRng::seed_from_u64(77);
    let home = robot.home_coordinates();
    let mut infeasible = Vec::with_capacity(count);
    while infeasible.len() < count {
        let q: Vec<f64> = home
            .iter()
            .enumerate()
            .map(|(k, h)| {
                let spread = if robot.dof.is_angle(k) { 0.1 } else { 0.04 };
                h + rng.random_range(-spread..spread)
            })
            .collect();
        let j = kinematics::jacobian(robot, &q);
        let w = taut_model::dynamics::static_wrench(robot, &q) * rng.random_range(3.0..5.0);
        if !taut_model::redistribution::is_wrench_feasible(&j, &w, robot.limits) {
            infeasible.push(fixed(&j, &w));
        }
    }
    (feasible, infeasible)
}

/// `redistribution_fallback`: the weighted fallback (infeasible problems) against the
/// feasible path (baseline) in the same run, for the generated r = 1 closed form
/// (paper-config1) and the core solver (paper-config1, spatial-cube8, planar-8,
/// spatial-12), cold starts.
fn redistribution_fallback(c: &mut Criterion) {
    let mut group = c.benchmark_group("redistribution_fallback");
    configure(&mut group);
    macro_rules! core_pair {
        ($module:ident) => {{
            use $module::{M, N};
            let robot = robot($module::NAME);
            let (feasible, infeasible) = fallback_problems::<N, M>(&robot, PROBLEMS);
            for (kind, problems) in [("feasible", &feasible), ("infeasible", &infeasible)] {
                let expected = if kind == "feasible" {
                    RedistributionStatus::Solved
                } else {
                    RedistributionStatus::Infeasible
                };
                let mut worst = 0;
                for (j, w) in problems.iter() {
                    let r = taut_core::redistribution::redistribute(
                        j,
                        w,
                        $module::U_MIN,
                        $module::U_MAX,
                        &$module::REDISTRIBUTION_WEIGHTS,
                        &mut ActiveSet::new(),
                    );
                    assert_eq!(r.status, expected, "{} {kind}", $module::NAME);
                    worst = worst.max(r.iterations);
                }
                eprintln!(
                    "redistribution_fallback: core {} {kind}: max {worst} iterations",
                    $module::NAME
                );
                group.bench_function(
                    BenchmarkId::new(format!("core-{kind}"), $module::NAME),
                    |b| {
                        let mut k = 0;
                        b.iter(|| {
                            let (j, w) = &problems[k];
                            k = (k + 1) % problems.len();
                            taut_core::redistribution::redistribute(
                                black_box(j),
                                black_box(w),
                                $module::U_MIN,
                                $module::U_MAX,
                                &$module::REDISTRIBUTION_WEIGHTS,
                                &mut ActiveSet::new(),
                            )
                        })
                    },
                );
            }
            (feasible, infeasible)
        }};
    }
    let (feasible, infeasible) = core_pair!(paper_config1);
    for (kind, problems) in [("feasible", &feasible), ("infeasible", &infeasible)] {
        let code = if kind == "feasible" { 0.0 } else { 1.0 };
        for (j, w) in problems.iter() {
            let (_, status) =
                paper_config1::redistribute(j, w, paper_config1::U_MIN, paper_config1::U_MAX);
            assert_eq!(status, code, "generated {kind}");
        }
        group.bench_function(
            BenchmarkId::new(format!("generated-{kind}"), paper_config1::NAME),
            |b| {
                let mut k = 0;
                b.iter(|| {
                    let (j, w) = &problems[k];
                    k = (k + 1) % problems.len();
                    paper_config1::redistribute(
                        black_box(j),
                        black_box(w),
                        paper_config1::U_MIN,
                        paper_config1::U_MAX,
                    )
                })
            },
        );
    }
    core_pair!(spatial_cube8);
    core_pair!(planar_8);
    core_pair!(spatial_12);
    group.finish();
}

criterion_group!(
    benches,
    redistribution_fallback,
    redistribution_r1,
    controller_step,
    step_parts,
    scaling
);
criterion_main!(benches);
