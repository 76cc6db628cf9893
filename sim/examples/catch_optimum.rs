//! How low can the peak tension of a top-cable break on the paper robot be, whatever the
//! winches do? A search over open-loop cable-speed profiles of the three cables left
//! (cross-entropy method, piecewise-linear speeds), on the simulated plant, from rest at
//! home: the best profile found bounds what any hold could reach from above.
//!
//! `cargo run --release -p taut-sim --example catch_optimum -- [--iterations N]
//! [--population N] [--seed S] [--frame-margin MM] [--knots K] [--catch S] [--init "V …"] [--sigma S]`
//!
//! Cost: the largest true tension over the 3 s after the break, plus 2 N per mm the body's
//! outline leaves the frame (the anchors' box, less `--frame-margin`), plus 20 N per m/s
//! of body speed left at the end.

use std::path::Path;
use taut_model::robot::Limits;
use taut_sim::plant::{Noise, Plant, PlantOptions};

/// Knot times of the speed profiles after the break (s); the speed is 0 at the break
/// (the 2 ms until the hold) and ramps to 0 over `RAMP_OUT` after the last knot.
const DETECTION: f64 = 0.002;
const RAMP_OUT: f64 = 0.3;
const HORIZON: f64 = 3.0;
/// The cables left after cable 1 breaks.
const LEFT: [usize; 3] = [1, 2, 3];

struct Outcome {
    cost: f64,
    peak: f64,
    outside_mm: f64,
    final_speed: f64,
    fall_mm: f64,
    sideways_mm: f64,
}

fn speed_at(knots: &[f64], profile: &[f64], c: usize, t: f64) -> f64 {
    let k = knots.len();
    let v = |j: usize| profile[c * k + j];
    if t <= DETECTION {
        return 0.0;
    }
    let mut t0 = DETECTION;
    let mut v0 = 0.0;
    for (j, &tk) in knots.iter().enumerate() {
        if t <= tk {
            return v0 + (v(j) - v0) * (t - t0) / (tk - t0);
        }
        t0 = tk;
        v0 = v(j);
    }
    let end = knots[k - 1] + RAMP_OUT;
    if t <= end {
        v0 * (end - t) / RAMP_OUT
    } else {
        0.0
    }
}

fn simulate(
    show: bool,
    base: &Plant,
    knots: &[f64],
    profile: &[f64],
    margin: f64,
    frame: ([f64; 3], [f64; 3]),
) -> Outcome {
    let mut plant = base.clone();
    let robot = plant.robot().clone();
    let per_motor_radian = robot.drive.effective_radius() / robot.drive.gear_ratio;
    let corners = robot.body_corners();
    let q_start = plant.q().to_vec();
    plant.break_cable(0);
    let h = plant.options().step;
    let steps = (HORIZON / h).round() as usize;
    let mut speeds = vec![0.0; 4];
    let disturbance = vec![0.0; 3];
    let (mut peak, mut outside) = (0.0_f64, 0.0_f64);
    for s in 0..steps {
        let t = s as f64 * h;
        for (c, &i) in LEFT.iter().enumerate() {
            speeds[i] = speed_at(knots, profile, c, t) / per_motor_radian;
        }
        plant.step(&speeds, &disturbance);
        if show && s % 200 == 0 {
            let (q, u) = (plant.q(), plant.tensions());
            println!(
                "t {:.2} s  x {:+6.0} z {:+6.0} mm  β {:+5.1}°  u2 {:6.1} u3 {:6.1} u4 {:6.1} N  v2 {:+.2} v3 {:+.2} v4 {:+.2} m/s",
                t,
                (q[0] - q_start[0]) * 1e3,
                (q[1] - q_start[1]) * 1e3,
                q[2].to_degrees(),
                u[1],
                u[2],
                u[3],
                speed_at(knots, profile, 0, t),
                speed_at(knots, profile, 1, t),
                speed_at(knots, profile, 2, t)
            );
        }
        peak = plant.tensions().iter().fold(peak, |a, &u| a.max(u));
        let pose = plant.pose();
        let rotation = taut_model::pose::rotation([pose[3], pose[4], pose[5]]);
        for corner in &corners {
            let c = rotation * corner;
            let (px, pz) = (pose[0] + c.x, pose[2] + c.z);
            let over = (frame.0[0] + margin - px).max(0.0)
                + (px - frame.1[0] + margin).max(0.0)
                + (frame.0[2] - pz).max(0.0)
                + (pz - frame.1[2]).max(0.0);
            outside = outside.max(over);
        }
        if !plant.is_finite() {
            return Outcome {
                cost: f64::INFINITY,
                peak: f64::INFINITY,
                outside_mm: f64::NAN,
                final_speed: f64::NAN,
                fall_mm: f64::NAN,
                sideways_mm: f64::NAN,
            };
        }
    }
    let qd = plant.qd();
    let final_speed = (qd[0] * qd[0] + qd[1] * qd[1]).sqrt();
    let q = plant.q();
    Outcome {
        cost: peak + 2.0 * outside * 1e3 + 20.0 * final_speed,
        peak,
        outside_mm: outside * 1e3,
        final_speed,
        fall_mm: (q_start[1] - q[1]) * 1e3,
        sideways_mm: (q[0] - q_start[0]) * 1e3,
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let value = |name: &str, default: f64| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(default)
    };
    let iterations = value("--iterations", 60.0) as usize;
    let population = value("--population", 32.0) as usize;
    let seed = value("--seed", 1.0) as u64;
    let margin = value("--frame-margin", 0.0) * 1e-3;
    let elite = (population / 4).max(2);
    let count = value("--knots", 8.0) as usize;
    let catch = value("--catch", 1.0);
    // Denser early, where the catch happens: t_j = catch · (j / count)^1.5.
    let knots: Vec<f64> = (1..=count)
        .map(|j| DETECTION + catch * (j as f64 / count as f64).powf(1.5))
        .collect();

    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let robot = taut_model::description::load(&root.join("robots/paper-config1.toml"))
        .expect("the paper robot loads");
    let limits = Limits {
        u_min: 15.0,
        u_max: 120.0,
    };
    let home = robot.home_coordinates();
    let base = Plant::new(&robot, &home, limits, &PlantOptions::default()).expect("plant");
    let frame = robot.workspace_box();
    let vmax =
        robot.drive.max_motor_speed * robot.drive.effective_radius() / robot.drive.gear_ratio;

    let dim = LEFT.len() * knots.len();
    let hold = simulate(false, &base, &knots, &vec![0.0; dim], margin, frame);
    println!(
        "hold lengths (no winch motion): peak {:.1} N, outside {:.1} mm, fall {:.0} mm, sideways {:.0} mm, final speed {:.3} m/s",
        hold.peak, hold.outside_mm, hold.fall_mm, hold.sideways_mm, hold.final_speed
    );

    // `--init "v v v …"`: a starting profile (cable 2's knots, then 3's, then 4's).
    let mut mean: Vec<f64> = args
        .iter()
        .position(|a| a == "--init")
        .and_then(|i| args.get(i + 1))
        .map(|v| {
            v.split_whitespace()
                .filter_map(|x| x.parse().ok())
                .collect()
        })
        .unwrap_or_default();
    if mean.len() != dim {
        mean = vec![0.0; dim];
    }
    let mut sigma = vec![value("--sigma", 0.5); dim];
    if args.iter().any(|a| a == "--show") {
        let o = simulate(true, &base, &knots, &mean, margin, frame);
        println!(
            "peak {:.1} N, outside {:.1} mm, fall {:.0} mm, sideways {:.0} mm, final speed {:.3} m/s",
            o.peak, o.outside_mm, o.fall_mm, o.sideways_mm, o.final_speed
        );
        return;
    }
    let mut noise = Noise::new(seed);
    let mut best: Option<(Vec<f64>, Outcome)> = None;
    for it in 0..iterations {
        let samples: Vec<Vec<f64>> = (0..population)
            .map(|_| {
                (0..dim)
                    .map(|j| (mean[j] + sigma[j] * noise.gaussian()).clamp(-vmax, vmax))
                    .collect()
            })
            .collect();
        let mut scored: Vec<(Vec<f64>, Outcome)> = std::thread::scope(|s| {
            let half = samples.len() / 2;
            let (a, b) = samples.split_at(half);
            let (base, knots) = (&base, &knots);
            let ha = s.spawn(move || {
                a.iter()
                    .map(|p| (p.clone(), simulate(false, base, knots, p, margin, frame)))
                    .collect::<Vec<_>>()
            });
            let mut out: Vec<_> = b
                .iter()
                .map(|p| (p.clone(), simulate(false, base, knots, p, margin, frame)))
                .collect();
            let mut first = ha.join().expect("thread");
            first.append(&mut out);
            first
        });
        scored.sort_by(|a, b| a.1.cost.total_cmp(&b.1.cost));
        for j in 0..dim {
            let m: f64 = scored[..elite].iter().map(|s| s.0[j]).sum::<f64>() / elite as f64;
            let v: f64 = scored[..elite]
                .iter()
                .map(|s| (s.0[j] - m).powi(2))
                .sum::<f64>()
                / elite as f64;
            mean[j] = 0.3 * mean[j] + 0.7 * m;
            sigma[j] = (0.3 * sigma[j] + 0.7 * v.sqrt()).max(0.005);
        }
        let top = scored.swap_remove(0);
        if best.as_ref().is_none_or(|b| top.1.cost < b.1.cost) {
            best = Some(top);
        }
        let b = &best.as_ref().expect("best").1;
        println!(
            "iteration {it:3}: best cost {:.1} (peak {:.1} N, outside {:.1} mm, final speed {:.3} m/s, fall {:.0} mm, sideways {:.0} mm)",
            b.cost, b.peak, b.outside_mm, b.final_speed, b.fall_mm, b.sideways_mm
        );
    }
    let (p, _) = best.expect("best");
    for (c, &i) in LEFT.iter().enumerate() {
        let row: Vec<String> = (0..knots.len())
            .map(|j| format!("{:.3}:{:+.3}", knots[j], p[c * knots.len() + j]))
            .collect();
        println!(
            "cable {} speeds (s:m/s, + pays out): {}",
            i + 1,
            row.join(" ")
        );
    }
    let all: Vec<String> = p.iter().map(|v| format!("{v:.4}")).collect();
    println!("--init \"{}\"", all.join(" "));
}
