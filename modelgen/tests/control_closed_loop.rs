//! The controller's IR functions in closed loop with the rigid reference plant
//! (taut-model's forward dynamics, RK4 at 0.1 ms, forces held over each 1 ms cycle).

use std::collections::HashMap;
use std::path::Path;
use taut_model::redistribution::{QpSettings, redistribute};
use taut_model::{Robot, dynamics, kinematics};
use taut_modelgen::codegen::Function;
use taut_modelgen::control::law_functions;
use taut_modelgen::derive::derive;

fn robot(name: &str) -> Robot {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../robots/{name}.toml"));
    taut_model::load(&path).expect("loads")
}

/// Calls a function by argument names.
fn call(f: &Function, values: &HashMap<String, f64>) -> HashMap<String, f64> {
    let inputs: Vec<f64> = f
        .program
        .inputs
        .iter()
        .map(|name| {
            *values
                .get(name)
                .unwrap_or_else(|| panic!("no value for {name}"))
        })
        .collect();
    let out = f.program.eval(&inputs);
    f.program
        .outputs
        .iter()
        .zip(out)
        .map(|((name, _), v)| (name.clone(), v))
        .collect()
}

fn set(values: &mut HashMap<String, f64>, name: &str, v: &[f64]) {
    for (k, x) in v.iter().enumerate() {
        values.insert(format!("{name}[{k}]"), *x);
    }
}

fn get(values: &HashMap<String, f64>, name: &str, len: usize) -> Vec<f64> {
    (0..len).map(|k| values[&format!("{name}[{k}]")]).collect()
}

/// Smooth (C³) start of a circle of radius `r` through the home pose in the x–z plane:
/// the phase accelerates with a 7th-order smoothstep over `ramp` seconds, then turns at ω.
fn circle(t: f64, home: &[f64], r: f64, omega: f64, ramp: f64) -> [Vec<f64>; 4] {
    // φ(t) = ω ∫ s(t/ramp) for the smoothstep s; derivatives analytically by finite parts
    // would be long: use a high-accuracy central difference of the closed-form phase.
    let phase = |t: f64| -> f64 {
        if t <= 0.0 {
            0.0
        } else if t < ramp {
            // ∫₀ᵗ s(τ/ramp) dτ with s(u) = 35u⁴ − 84u⁵ + 70u⁶ − 20u⁷.
            let u = t / ramp;
            omega * ramp * (7.0 * u.powi(5) - 14.0 * u.powi(6) + 10.0 * u.powi(7) - 2.5 * u.powi(8))
        } else {
            omega * ramp * 0.5 + omega * (t - ramp)
        }
    };
    let pos = |t: f64| -> [f64; 2] {
        let p = phase(t);
        [home[0] + r * p.sin(), home[1] + r * (1.0 - p.cos())]
    };
    let h = 1e-3;
    let d = |k: usize| -> [f64; 2] {
        // Derivatives of order k by central differences with step h (smooth trajectory).
        let c: &[(f64, f64)] = match k {
            0 => &[(0.0, 1.0)],
            1 => &[(-1.0, -0.5), (1.0, 0.5)],
            2 => &[(-1.0, 1.0), (0.0, -2.0), (1.0, 1.0)],
            _ => &[(-2.0, -0.5), (-1.0, 1.0), (1.0, -1.0), (2.0, 0.5)],
        };
        let mut out = [0.0; 2];
        for &(o, w) in c {
            let p = pos(t + o * h);
            out[0] += w * p[0];
            out[1] += w * p[1];
        }
        let scale = h.powi(k as i32);
        [out[0] / scale, out[1] / scale]
    };
    let as_q =
        |v: [f64; 2], with_home: bool| vec![v[0], v[1], if with_home { home[2] } else { 0.0 }];
    [
        as_q(d(0), true),
        as_q(d(1), false),
        as_q(d(2), false),
        as_q(d(3), false),
    ]
}

struct Run {
    max_error: [f64; 3],
    final_error: [f64; 3],
    /// Largest position error (x, z) over the second half of the run.
    late_max_error: [f64; 2],
    /// The observer's disturbance estimate at the end.
    estimate: Vec<f64>,
    finite: bool,
}

fn run_law_b(robot: &Robot, seconds: f64, radius: f64, disturbance: &[f64]) -> Run {
    run_law(robot, "law_integral", seconds, radius, disturbance)
}

fn run_law(robot: &Robot, law_name: &str, seconds: f64, radius: f64, disturbance: &[f64]) -> Run {
    let mut model = derive(robot);
    let laws = law_functions(&mut model, robot).expect("derives");
    let law = laws
        .iter()
        .find(|f| f.name == law_name)
        .expect("law generated");
    let n = robot.n();
    let gains = &robot.gains;
    let mut values = HashMap::new();
    set(&mut values, "beta1", &gains.beta1);
    set(&mut values, "beta2", &gains.beta2);
    set(&mut values, "alpha", &gains.alpha);
    set(&mut values, "beta", &gains.beta);
    set(&mut values, "alpha_bar", &gains.alpha_bar);
    set(&mut values, "beta_bar", &gains.beta_bar);
    let rho_bar: Vec<f64> = gains
        .epsilon_bar
        .iter()
        .zip(&gains.gamma_bar)
        .map(|(a, b)| a + b)
        .collect();
    set(&mut values, "rho_bar", &rho_bar);
    set(&mut values, "k1", &gains.k1);
    set(&mut values, "k2", &gains.k2);
    values.insert("rho".into(), gains.rho);
    values.insert("gamma1".into(), gains.gamma1);
    values.insert("gamma2".into(), gains.gamma2);
    values.insert("unit".into(), robot.control.sliding_length_unit.metres());
    values.insert("period".into(), robot.control.period);
    let home = robot.home_coordinates();
    let mut q = home.clone();
    let mut qd = vec![0.0; n];
    let mut z1 = vec![0.0; n];
    let mut z2 = vec![0.0; n];
    let mut ubar = vec![0.0; n];
    let m = robot.m();
    // The forces that hold the body at home: what the cables carry before the first cycle.
    let hold = redistribute(
        &kinematics::jacobian(robot, &home),
        &dynamics::static_wrench(robot, &home),
        robot.limits,
        &QpSettings::default(),
    );
    let mut u_prev: Vec<f64> = hold.forces.iter().copied().collect();
    assert_eq!(u_prev.len(), m);
    let steps = (seconds / robot.control.period).round() as usize;
    let sub = 10;
    let dt = robot.control.period / sub as f64;
    let mut run = Run {
        max_error: [0.0; 3],
        final_error: [0.0; 3],
        late_max_error: [0.0; 2],
        estimate: vec![0.0; n],
        finite: true,
    };
    for k in 0..steps {
        let t = k as f64 * robot.control.period;
        let [xd, xdv, xda, xdj] = circle(t, &home, radius, 2.0 * std::f64::consts::PI / 8.0, 2.0);
        set(&mut values, "q", &q);
        set(&mut values, "qd", &qd);
        set(&mut values, "xd", &xd);
        set(&mut values, "xd_d", &xdv);
        set(&mut values, "xd_dd", &xda);
        set(&mut values, "xd_ddd", &xdj);
        set(&mut values, "z1", &z1);
        set(&mut values, "z2", &z2);
        set(&mut values, "ubar", &ubar);
        set(&mut values, "u_prev", &u_prev);
        // The paper's observer input: the commanded forces (u_meas unused).
        set(&mut values, "u_meas", &u_prev);
        values.insert("observer_measured".into(), 0.0);
        values.insert("init".into(), if k == 0 { 1.0 } else { 0.0 });
        let out = call(law, &values);
        z1 = get(&out, "z1_next", n);
        z2 = get(&out, "z2_next", n);
        if law_name == "law_integral" {
            ubar = get(&out, "ubar_next", n);
        }
        run.estimate = get(&out, "disturbance", n);
        let w = nalgebra::DVector::from_vec(get(&out, "w", n));
        let j = kinematics::jacobian(robot, &q);
        let forces = redistribute(&j, &w, robot.limits, &QpSettings::default()).forces;
        u_prev = forces.iter().copied().collect();
        // Plant: RK4 with the forces held.
        let external = disturbance.to_vec();
        let accel = |q: &[f64], qd: &[f64]| -> Vec<f64> {
            dynamics::forward_dynamics(robot, q, qd, forces.as_slice(), &external)
                .iter()
                .copied()
                .collect()
        };
        for _ in 0..sub {
            let add = |a: &[f64], b: &[f64], h: f64| -> Vec<f64> {
                a.iter().zip(b).map(|(x, y)| x + h * y).collect()
            };
            let k1v = accel(&q, &qd);
            let k1x = qd.clone();
            let q2 = add(&q, &k1x, dt / 2.0);
            let v2 = add(&qd, &k1v, dt / 2.0);
            let k2v = accel(&q2, &v2);
            let q3 = add(&q, &v2, dt / 2.0);
            let v3 = add(&qd, &k2v, dt / 2.0);
            let k3v = accel(&q3, &v3);
            let q4 = add(&q, &v3, dt);
            let v4 = add(&qd, &k3v, dt);
            let k4v = accel(&q4, &v4);
            for i in 0..n {
                q[i] += dt / 6.0 * (k1x[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
                qd[i] += dt / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
            }
        }
        let [xd, ..] = circle(
            t + robot.control.period,
            &home,
            0.03,
            2.0 * std::f64::consts::PI / 8.0,
            2.0,
        );
        for i in 0..3 {
            let e = (q[i] - xd[i]).abs();
            run.max_error[i] = run.max_error[i].max(e);
            run.final_error[i] = e;
            if i < 2 && k >= steps / 2 {
                run.late_max_error[i] = run.late_max_error[i].max(e);
            }
        }
        if std::env::var("TAUT_TRACE").is_ok() && k % 1000 == 0 {
            println!(
                "t {t:5.1}  e = ({:+.4} mm, {:+.4} mm, {:+.5} deg)  z2 = {:?}",
                (q[0] - xd[0]) * 1e3,
                (q[1] - xd[1]) * 1e3,
                (q[2] - xd[2]).to_degrees(),
                z2
            );
        }
        run.finite &= q.iter().chain(&qd).all(|v| v.is_finite());
        if !run.finite {
            break;
        }
    }
    run
}

#[test]
fn integral_law_tracks_a_circle_with_paper_gains_at_1ms_on_the_rigid_plant() {
    let robot = robot("paper-config1");
    let run = run_law_b(&robot, 16.0, 0.03, &[0.0; 3]);
    println!(
        "max error x {:.3} mm, z {:.3} mm, beta {:.4} deg; final {:?}",
        run.max_error[0] * 1e3,
        run.max_error[1] * 1e3,
        run.max_error[2].to_degrees(),
        run.final_error
    );
    assert!(run.finite);
    // Bounded: well under a millimetre on a 30 mm circle.
    assert!(
        run.max_error[0] < 1e-3 && run.max_error[1] < 1e-3,
        "{:?}",
        run.max_error
    );
    // Not growing: the second half (laps 2 and 3 of the 8 s circle) is no worse than the whole.
    assert!(run.late_max_error[0] <= run.max_error[0] && run.late_max_error[1] <= run.max_error[1]);
    assert!(run.max_error[2] < 0.5_f64.to_radians());
}

#[test]
fn observer_converges_to_a_constant_disturbance_wrench() {
    let robot = robot("paper-config1");
    // 5 N pushing along +x and 2 N along −z (T_d sits on the left-hand side of eq. 5), at rest.
    let td = [5.0, -2.0, 0.0];
    let run = run_law_b(&robot, 6.0, 0.0, &td);
    println!("estimate {:?}", run.estimate);
    assert!(run.finite);
    for (estimate, truth) in run.estimate.iter().zip(&td).take(2) {
        assert!((estimate - truth).abs() < 0.1, "T̂_d = {:?}", run.estimate);
    }
    assert!(run.estimate[2].abs() < 0.05);
}

#[test]
fn explicit_euler_of_the_integral_law_diverges_and_the_generated_update_does_not() {
    let robot = robot("paper-config1");
    let mut model = derive(&robot);
    let laws = law_functions(&mut model, &robot).expect("derives");
    let law = &laws[0];
    let gains = &robot.gains;
    let n = robot.n();
    let mut values = HashMap::new();
    for (name, v) in [
        ("beta1", &gains.beta1),
        ("beta2", &gains.beta2),
        ("alpha", &gains.alpha),
        ("beta", &gains.beta),
        ("alpha_bar", &gains.alpha_bar),
        ("beta_bar", &gains.beta_bar),
    ] {
        set(&mut values, name, v);
    }
    set(&mut values, "rho_bar", &[0.2, 0.002, 0.011]);
    values.insert("gamma1".into(), gains.gamma1);
    values.insert("gamma2".into(), gains.gamma2);
    values.insert("unit".into(), 1e-3);
    values.insert("period".into(), 1e-3);
    values.insert("init".into(), 0.0);
    let home = robot.home_coordinates();
    set(&mut values, "q", &home);
    set(&mut values, "xd", &home);
    for name in ["qd", "xd_d", "xd_dd", "xd_ddd", "z1", "z2"] {
        set(&mut values, name, &vec![0.0; n]);
    }
    set(&mut values, "u_prev", &[66.0, 66.0, 15.0, 15.0]);
    set(&mut values, "u_meas", &[66.0, 66.0, 15.0, 15.0]);
    values.insert("observer_measured".into(), 0.0);
    // Iterate the update of ū alone (the rest frozen): the generated update contracts to
    // its fixed point; explicit Euler of u̇ = c − a ū with the same a = ᾱ multiplies
    // deviations by 1 − T a = 1 − 17 for z and explodes.
    let mut ubar = vec![1.0, 50.0, 0.1];
    for _ in 0..20 {
        set(&mut values, "ubar", &ubar);
        ubar = get(&call(law, &values), "ubar_next", n);
    }
    set(&mut values, "ubar", &ubar);
    let next = get(&call(law, &values), "ubar_next", n);
    assert!(
        (next[1] - ubar[1]).abs() < 1e-9 * ubar[1].abs().max(1.0),
        "backward Euler settles"
    );
    let (t, a) = (1e-3, gains.alpha_bar[1]);
    let fixed = ubar[1];
    let mut explicit = 50.0;
    for _ in 0..20 {
        // u⁺ = u + T (c − a u) with c = a · fixed (the same fixed point).
        explicit += t * (a * fixed - a * explicit);
    }
    assert!(
        (explicit - fixed).abs() > 1e20,
        "explicit Euler diverges: {explicit}"
    );
    assert!((1.0 - t * a).abs() > 1.0 && 1.0 / (1.0 + t * a) < 1.0);
}

#[test]
fn terminal_law_with_the_chosen_gains_tracks_the_same_circle() {
    // Law A (eqs. 17–18) with the descriptions' K₁, K₂, ρ (not in the paper; chosen). On
    // the exact rigid model it is a computed-torque law with sliding-mode feedback: it tracks
    // to micrometres (seen: ~5e-6 mm), far tighter than law B, whose ū lags by design.
    let robot = robot("paper-config1");
    let run = run_law(&robot, "law_terminal", 16.0, 0.03, &[0.0; 3]);
    println!(
        "law A: max error x {:.3e} mm, z {:.3e} mm, beta {:.3e} deg",
        run.max_error[0] * 1e3,
        run.max_error[1] * 1e3,
        run.max_error[2].to_degrees()
    );
    assert!(run.finite);
    assert!(
        run.max_error[0] < 2e-3 && run.max_error[1] < 2e-3,
        "{:?}",
        run.max_error
    );
    assert!(run.late_max_error[0] <= run.max_error[0] && run.late_max_error[1] <= run.max_error[1]);
}
