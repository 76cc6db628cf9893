//! The generated `Controller` of the paper robot: no heap allocation per step, a fault
//! status and a hold on NaN/∞ input, and the whole chain (FK → velocity → observer → law B
//! → redistribution → drive) holding and moving the body on the rigid reference plant.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::Path;
use taut_core::control::Status;
use taut_generated::paper_config1::{self as robot1, Controller, Measurements, Reference};
use taut_model::{dynamics, kinematics};

/// Counts the allocations of the thread that asked for it.
struct CountingAllocator;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            ALLOCATIONS.with(|a| a.set(a.get() + 1));
        }
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

fn measure(q: &[f64], qd: &[f64], forces: [f64; 4]) -> Measurements {
    let robot = description();
    let l = kinematics::lengths(&robot, q);
    let ld = kinematics::jacobian(&robot, q) * nalgebra::DVector::from_column_slice(qd);
    Measurements {
        lengths: std::array::from_fn(|i| l[i]),
        cable_rates: std::array::from_fn(|i| ld[i]),
        forces,
    }
}

fn description() -> taut_model::Robot {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/paper-config1.toml");
    taut_model::load(&path).expect("loads")
}

#[test]
fn control_step_allocates_nothing() {
    let mut controller = Controller::default();
    let home = robot1::defaults::HOME;
    let reference = Reference::at_rest(home);
    let measured = measure(&home, &[0.0; 3], [66.0, 66.0, 15.0, 15.0]);
    controller.step(&measured, &reference); // warm-up
    COUNTING.with(|c| c.set(true));
    let mut status = Status::Ok;
    for _ in 0..1000 {
        status = controller.step(&measured, &reference).status;
    }
    COUNTING.with(|c| c.set(false));
    assert_eq!(status, Status::Ok);
    assert_eq!(
        ALLOCATIONS.with(Cell::get),
        0,
        "heap allocations in 1000 steps"
    );
}

#[test]
fn non_finite_input_is_a_fault_with_a_finite_hold_and_the_state_kept() {
    let home = robot1::defaults::HOME;
    let good = measure(&home, &[0.0; 3], [66.0, 66.0, 15.0, 15.0]);
    let reference = Reference::at_rest(home);
    for (k, bad) in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY]
        .into_iter()
        .enumerate()
    {
        let mut controller = Controller::default();
        controller.step(&good, &reference);
        let before = controller.pose();
        let mut m = good;
        match k {
            0 => m.lengths[2] = bad,
            1 => m.cable_rates[0] = bad,
            _ => m.forces[3] = bad,
        }
        let out = controller.step(&m, &reference);
        assert_eq!(out.status, Status::InputFault);
        assert!(
            out.cable_speed.iter().all(|&v| v == 0.0),
            "hold: zero cable speed"
        );
        assert!(
            out.pose
                .iter()
                .chain(&out.wrench)
                .chain(&out.rate)
                .all(|v| v.is_finite()),
            "finite outputs"
        );
        assert_eq!(controller.pose(), before, "state kept");
        // A bad reference is a fault too.
        let mut r = reference;
        r.xddd[1] = bad;
        assert_eq!(controller.step(&good, &r).status, Status::InputFault);
        // And the next good cycle works again.
        assert_eq!(controller.step(&good, &reference).status, Status::Ok);
    }
}

#[test]
fn absurd_but_finite_input_never_gives_nan() {
    let mut controller = Controller::default();
    let reference = Reference::at_rest(robot1::defaults::HOME);
    for scale in [1e-300, 1e-12, 1e6, 1e150, 1e300] {
        let m = Measurements {
            lengths: [scale; 4],
            cable_rates: [-scale; 4],
            forces: [scale; 4],
        };
        let out = controller.step(&m, &reference);
        let values = out
            .cable_speed
            .iter()
            .chain(&out.forces)
            .chain(&out.pose)
            .chain(&out.wrench)
            .chain(&out.rate)
            .chain(&out.disturbance);
        assert!(
            values.into_iter().all(|v| v.is_finite()),
            "scale {scale}: {out:?}"
        );
    }
}

/// The rigid plant: forward dynamics by RK4, 10 substeps per cycle, forces held.
fn plant_step(robot: &taut_model::Robot, q: &mut [f64], qd: &mut [f64], forces: &[f64], dt: f64) {
    let accel = |q: &[f64], v: &[f64]| -> Vec<f64> {
        dynamics::forward_dynamics(robot, q, v, forces, &[0.0; 3])
            .iter()
            .copied()
            .collect()
    };
    let n = q.len();
    for _ in 0..10 {
        let h = dt / 10.0;
        let add = |a: &[f64], b: &[f64], s: f64| -> Vec<f64> {
            a.iter().zip(b).map(|(x, y)| x + s * y).collect()
        };
        let a1 = accel(q, qd);
        let (q2, v2) = (add(q, qd, h / 2.0), add(qd, &a1, h / 2.0));
        let a2 = accel(&q2, &v2);
        let (q3, v3) = (add(q, &v2, h / 2.0), add(qd, &a2, h / 2.0));
        let a3 = accel(&q3, &v3);
        let (q4, v4) = (add(q, &v3, h), add(qd, &a3, h));
        let a4 = accel(&q4, &v4);
        for i in 0..n {
            q[i] += h / 6.0 * (qd[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
            qd[i] += h / 6.0 * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i]);
        }
    }
}

#[test]
fn generated_controller_moves_the_rigid_plant_along_a_line_within_a_millimetre() {
    let robot = description();
    let params = robot1::default_params();
    let mut controller = Controller::new(params).expect("valid parameters");
    let home = robot1::defaults::HOME;
    let (mut q, mut qd) = (home.to_vec(), vec![0.0; 3]);
    let mut applied = [66.0, 66.0, 15.0, 15.0];
    let mut worst: f64 = 0.0;
    let seconds = 6.0;
    let steps = (seconds / params.period) as usize;
    for k in 0..steps {
        let t = k as f64 * params.period;
        // z rises 40 mm along a C³ (7th-order smoothstep) profile over 4 s, then holds.
        let (s, sd, sdd, sddd) = smoothstep7((t / 4.0).min(1.0));
        let (lift, scale) = (0.04, 1.0 / 4.0);
        let reference = Reference {
            x: [home[0], home[1] + lift * s, home[2]],
            xd: [0.0, lift * sd * scale, 0.0],
            xdd: [0.0, lift * sdd * scale * scale, 0.0],
            xddd: [0.0, lift * sddd * scale * scale * scale, 0.0],
        };
        let out = controller.step(&measure(&q, &qd, applied), &reference);
        assert_eq!(out.status, Status::Ok, "cycle {k}");
        for &u in &out.forces {
            assert!(
                (params.u_min - 1e-9..=params.u_max + 1e-9).contains(&u),
                "force {u}"
            );
        }
        applied = out.forces;
        plant_step(&robot, &mut q, &mut qd, &applied, params.period);
        let next = t + params.period;
        let target = home[1] + lift * smoothstep7((next / 4.0).min(1.0)).0;
        worst = worst.max((q[1] - target).abs()).max((q[0] - home[0]).abs());
    }
    println!("worst position error {:.4} mm", worst * 1e3);
    assert!(worst < 1e-3, "worst position error {worst} m");
}

/// s(u) = 35u⁴ − 84u⁵ + 70u⁶ − 20u⁷ and its first three derivatives in u.
fn smoothstep7(u: f64) -> (f64, f64, f64, f64) {
    let (u2, u3) = (u * u, u * u * u);
    let s = u2 * u2 * (35.0 - 84.0 * u + 70.0 * u2 - 20.0 * u3);
    let sd = u3 * (140.0 - 420.0 * u + 420.0 * u2 - 140.0 * u3);
    let sdd = u2 * (420.0 - 1680.0 * u + 2100.0 * u2 - 840.0 * u3);
    let sddd = u * (840.0 - 5040.0 * u + 8400.0 * u2 - 4200.0 * u3);
    if u >= 1.0 {
        (1.0, 0.0, 0.0, 0.0)
    } else {
        (s, sd, sdd, sddd)
    }
}
