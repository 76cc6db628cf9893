//! The simulated plant: elastic one-sided cables, speed-mode winches, encoders, load cells.

mod common;

use common::robot;
use taut_model::dynamics::gravity;
use taut_model::kinematics::jacobian;
use taut_model::robot::Limits;
use taut_sim::plant::{Noise, Plant, PlantOptions};

const PAPER: Limits = Limits {
    u_min: 15.0,
    u_max: 120.0,
};

fn quiet() -> PlantOptions {
    PlantOptions {
        load_cell_noise: 0.0,
        load_cell_resolution: 0.0,
        ..PlantOptions::default()
    }
}

fn at_home(name: &str, options: &PlantOptions) -> Plant {
    let r = robot(name);
    Plant::new(&r, &r.home_coordinates(), PAPER, options).expect("plant at home")
}

#[test]
fn initial_tensions_hold_the_body_at_rest_at_home() {
    for name in ["paper-config1", "paper-config2"] {
        let plant = at_home(name, &quiet());
        let r = plant.robot();
        let q = r.home_coordinates();
        let u = nalgebra::DVector::from_column_slice(plant.tensions());
        let residual = -jacobian(r, &q).transpose() * &u - gravity(r, &q);
        assert!(residual.amax() < 1e-6, "{name}: −Jᵀu − G = {residual}");
        for &t in plant.tensions() {
            assert!(
                (PAPER.u_min - 1e-6..=PAPER.u_max + 1e-6).contains(&t),
                "{name}: {t}"
            );
        }
    }
}

#[test]
fn a_plant_whose_model_error_puts_its_load_beyond_the_limits_still_starts_at_rest() {
    // 2.5 × the description's mass: the upper cables need more than u_max = 120 N at home,
    // which the description itself holds within [15, 120] N.
    let options = PlantOptions {
        mass_scale: 2.5,
        ..quiet()
    };
    let plant = at_home("paper-config1", &options);
    let r = plant.robot();
    let q = r.home_coordinates();
    let u = nalgebra::DVector::from_column_slice(plant.tensions());
    let residual = -jacobian(r, &q).transpose() * &u - gravity(r, &q);
    assert!(residual.amax() < 1e-6, "−Jᵀu − G = {residual}");
    let limit = taut_sim::plant::PERTURBED_START_FACTOR * PAPER.u_max;
    assert!(plant.tensions().iter().all(|&t| (0.0..=limit).contains(&t)));
    assert!(
        plant.tensions().iter().any(|&t| t > PAPER.u_max),
        "{:?}",
        plant.tensions()
    );
    // Limits the description cannot meet at its own start are still refused.
    let description = robot("paper-config1");
    let tight = Limits {
        u_min: 15.0,
        u_max: 40.0,
    };
    let refused = Plant::new(&description, &q, tight, &quiet());
    assert!(
        matches!(
            refused,
            Err(taut_sim::PlantError::InitialPoseInfeasible { .. })
        ),
        "{:?}",
        refused.err()
    );
}

#[test]
fn body_held_at_home_with_zero_speed_commands_stays_within_a_tenth_of_a_millimetre() {
    for name in ["paper-config1", "paper-config2"] {
        let mut plant = at_home(name, &PlantOptions::default());
        let home = plant.q().to_vec();
        let (mut worst_position, mut worst_angle) = (0.0_f64, 0.0_f64);
        for _ in 0..20_000 {
            plant.step(&[0.0; 4], &[0.0; 3]);
            worst_position = worst_position
                .max((plant.q()[0] - home[0]).abs())
                .max((plant.q()[1] - home[1]).abs());
            worst_angle = worst_angle.max((plant.q()[2] - home[2]).abs());
        }
        assert!(worst_position < 1e-4, "{name}: drifted {worst_position} m");
        assert!(worst_angle < 1e-4, "{name}: rotated {worst_angle} rad");
    }
}

#[test]
fn a_slack_cable_has_exactly_zero_tension() {
    let mut plant = at_home("paper-config1", &quiet());
    let max = plant.robot().drive.max_motor_speed;
    // Pay cable 3 out at full speed for 50 ms: it goes slack at once (a few mm of stretch).
    let mut flags = Default::default();
    for _ in 0..500 {
        flags = plant.step(&[0.0, 0.0, max, 0.0], &[0.0; 3]);
    }
    assert!(plant.unstretched_length(2) > plant.cable_lengths()[2]);
    assert_eq!(plant.tensions()[2], 0.0);
    assert_ne!(flags.slack & 0b100, 0, "the step reports cable 3 slack");
    assert!(plant.tensions()[0] > 0.0 && plant.tensions()[1] > 0.0);
}

#[test]
fn a_winch_saturates_at_its_speed_and_acceleration_limits() {
    let mut plant = at_home("paper-config1", &quiet());
    let drive = plant.robot().drive;
    let command = [10.0 * drive.max_motor_speed, 0.0, 0.0, 0.0];
    // First step: the lag asks for far more than the acceleration limit.
    let flags = plant.step(&command, &[0.0; 3]);
    assert_ne!(flags.speed_saturated & 1, 0);
    assert_ne!(flags.acceleration_saturated & 1, 0);
    let first = plant.motor_speeds()[0];
    let expected = drive.max_motor_acceleration * plant.options().step;
    assert!(
        (first - expected).abs() < 1e-9 * expected,
        "ω after one step {first}, a_max·h = {expected}"
    );
    for _ in 0..10_000 {
        plant.step(&command, &[0.0; 3]);
    }
    let omega = plant.motor_speeds()[0];
    assert!(
        omega <= drive.max_motor_speed * (1.0 + 1e-12),
        "ω = {omega} exceeds the limit {}",
        drive.max_motor_speed
    );
    assert!((omega - drive.max_motor_speed).abs() < 1e-6 * drive.max_motor_speed);
}

#[test]
fn encoder_quantisation_step_equals_cable_per_count() {
    let mut plant = at_home("paper-config1", &quiet());
    let cpc = plant.robot().drive.cable_per_count();
    // At the start the encoder reports the true length.
    for i in 0..4 {
        assert_eq!(plant.encoder_length(i), plant.cable_lengths()[i]);
    }
    // Pay cable 1 out slowly (≈ 5 mm/s: a count every 8 ms) and collect the distinct readings.
    let omega = 5e-3 / plant.robot().drive.effective_radius();
    let mut readings = vec![plant.encoder_length(0)];
    for _ in 0..5_000 {
        plant.step(&[omega, 0.0, 0.0, 0.0], &[0.0; 3]);
        let l = plant.encoder_length(0);
        if l != *readings.last().unwrap() {
            readings.push(l);
        }
    }
    assert!(readings.len() > 50, "{} distinct readings", readings.len());
    for w in readings.windows(2) {
        assert!(
            ((w[1] - w[0]) - cpc).abs() < 1e-12,
            "step {} m, cable_per_count {cpc} m",
            w[1] - w[0]
        );
    }
    // The reading follows the cable paid out, to one count.
    let paid = plant.unstretched_length(0);
    let start = at_home("paper-config1", &quiet());
    let paid_out = paid - start.unstretched_length(0);
    let reported = plant.encoder_length(0) - start.encoder_length(0);
    assert!(
        (paid_out - reported).abs() <= cpc,
        "{paid_out} vs {reported}"
    );
}

#[test]
fn load_cells_are_noisy_with_the_chosen_sigma_and_resolution_and_deterministic() {
    let options = PlantOptions::default();
    let mut a = at_home("paper-config1", &options);
    let mut b = at_home("paper-config1", &options);
    let truth = a.tensions()[0];
    let (mut sum, mut sq, n) = (0.0, 0.0, 20_000);
    for _ in 0..n {
        let sa = a.sensors();
        let sb = b.sensors();
        assert_eq!(sa, sb, "same seed, same readings");
        let f = sa.forces[0];
        let counts = f / options.load_cell_resolution;
        assert!(
            (counts - counts.round()).abs() < 1e-6,
            "{f} is not on the 0.01 N grid"
        );
        sum += f - truth;
        sq += (f - truth) * (f - truth);
    }
    let mean = sum / n as f64;
    let sigma = (sq / n as f64 - mean * mean).sqrt();
    assert!(mean.abs() < 0.005, "mean error {mean} N");
    assert!((sigma - 0.05).abs() < 0.005, "σ = {sigma} N");
}

#[test]
fn the_noise_source_is_standard_normal() {
    let mut noise = Noise::new(7);
    let n = 100_000;
    let draws: Vec<f64> = (0..n).map(|_| noise.gaussian()).collect();
    let mean = draws.iter().sum::<f64>() / n as f64;
    let var = draws.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n as f64;
    let beyond_2 = draws.iter().filter(|x| x.abs() > 2.0).count() as f64 / n as f64;
    assert!(mean.abs() < 0.01, "{mean}");
    assert!((var - 1.0).abs() < 0.02, "{var}");
    assert!((beyond_2 - 0.0455).abs() < 0.005, "{beyond_2}");
}

#[test]
fn a_push_moves_the_body_along_the_push() {
    // T_d of eq. (5) is on the left-hand side: an external push f along +x is T_d = −f.
    let mut plant = at_home("paper-config1", &quiet());
    for _ in 0..1_000 {
        plant.step(&[0.0; 4], &[-20.0, 0.0, 0.0]);
    }
    assert!(plant.q()[0] > 1e-4, "x = {}", plant.q()[0]);
}

#[test]
fn mismatch_changes_the_plant_not_the_description() {
    let r = robot("paper-config1");
    let options = PlantOptions {
        mass_scale: 1.2,
        anchor_offsets: vec![[0.002, 0.0, 0.0]; 4],
        ..quiet()
    };
    let plant = Plant::new(&r, &r.home_coordinates(), PAPER, &options).unwrap();
    assert_eq!(plant.robot().mass, r.mass * 1.2);
    assert_eq!(
        plant.robot().cables[1].anchor[0],
        r.cables[1].anchor[0] + 0.002
    );
    // Heavier: the pretension holds 1.2 times the weight.
    let vertical: f64 = {
        let q = r.home_coordinates();
        let j = jacobian(plant.robot(), &q);
        let u = nalgebra::DVector::from_column_slice(plant.tensions());
        (-j.transpose() * u)[1]
    };
    assert!((vertical - 1.2 * r.mass * r.gravity).abs() < 1e-6);
    let bad = PlantOptions {
        anchor_offsets: vec![[0.0; 3]; 3],
        ..quiet()
    };
    let err = Plant::new(&r, &r.home_coordinates(), PAPER, &bad).unwrap_err();
    assert!(err.to_string().contains("anchor_offsets"), "{err}");
}

#[test]
fn a_load_cell_gain_of_1_03_reads_three_percent_high() {
    let options = PlantOptions {
        load_cell_gain: vec![1.03, 1.0, 1.0, 0.97],
        ..quiet()
    };
    let mut plant = at_home("paper-config1", &options);
    let true_tension = plant.tensions().to_vec();
    let read = plant.sensors().forces;
    assert!((read[0] - 1.03 * true_tension[0]).abs() < 1e-9, "{read:?}");
    assert!((read[1] - true_tension[1]).abs() < 1e-9, "{read:?}");
    assert!((read[3] - 0.97 * true_tension[3]).abs() < 1e-9, "{read:?}");
    // The true tensions are those of the exact plant: the gain is the sensor's only.
    let exact = at_home("paper-config1", &quiet());
    assert_eq!(exact.tensions(), &true_tension[..]);
}

#[test]
fn an_attachment_offset_changes_the_plants_cable_lengths_at_home() {
    let r = robot("paper-config1");
    let options = PlantOptions {
        attachment_offsets: vec![[0.002, 0.0, 0.0], [0.0; 3], [0.0; 3], [0.0; 3]],
        ..quiet()
    };
    let plant = at_home("paper-config1", &options);
    let exact = at_home("paper-config1", &quiet());
    assert_eq!(
        plant.robot().cables[0].attachment[0],
        r.cables[0].attachment[0] + 0.002
    );
    // Cable 1 runs from (−549.5, 1220) mm to the body's (−100, 100) mm: moving the
    // attachment 2 mm along +x lengthens it by 2 mm · cos(angle to x) ≈ 0.77 mm.
    let (dx, dz): (f64, f64) = (0.5495 - 0.100, 1.220 - 0.710);
    let expected = 0.002 * dx / (dx * dx + dz * dz).sqrt();
    let change = plant.cable_lengths()[0] - exact.cable_lengths()[0];
    assert!((change - expected).abs() < 2e-5, "{change} vs {expected}");
    assert_eq!(plant.cable_lengths()[1], exact.cable_lengths()[1]);
    assert_eq!(
        r.cables[0].attachment,
        robot("paper-config1").cables[0].attachment
    );
}

#[test]
fn inertia_scale_scales_the_inertia_only_and_slows_the_pitch() {
    let r = robot("paper-config1");
    let heavy = PlantOptions {
        inertia_scale: 2.0,
        ..quiet()
    };
    let mut plant = at_home("paper-config1", &heavy);
    let mut exact = at_home("paper-config1", &quiet());
    assert_eq!(plant.robot().mass, r.mass);
    assert_eq!(plant.robot().inertia, r.inertia * 2.0);
    let both = PlantOptions {
        mass_scale: 1.1,
        inertia_scale: 2.0,
        ..quiet()
    };
    let p = Plant::new(&r, &r.home_coordinates(), PAPER, &both).unwrap();
    assert!((p.robot().inertia[(1, 1)] - r.inertia[(1, 1)] * 2.2).abs() < 1e-12);
    // A pitch moment turns the body half as far in the first 2 ms (before the cables
    // push back noticeably).
    for _ in 0..20 {
        plant.step(&[0.0; 4], &[0.0, 0.0, -0.5]);
        exact.step(&[0.0; 4], &[0.0, 0.0, -0.5]);
    }
    let home = r.home_coordinates()[2];
    let ratio = (plant.q()[2] - home) / (exact.q()[2] - home);
    assert!((ratio - 0.5).abs() < 0.05, "pitch ratio {ratio}");
}

#[test]
fn drive_time_constant_scale_slows_the_speed_loop() {
    let r = robot("paper-config1");
    let slow = PlantOptions {
        drive_time_constant_scale: 2.0,
        ..quiet()
    };
    let mut plant = at_home("paper-config1", &slow);
    let mut exact = at_home("paper-config1", &quiet());
    let tau = r.drive.speed_loop_time_constant;
    assert_eq!(plant.robot().drive.speed_loop_time_constant, 2.0 * tau);
    // A small speed step (well below the acceleration limit) for a tenth of τ.
    let command = [1.0, 0.0, 0.0, 0.0];
    let steps = ((0.1 * tau / 1e-4).round() as usize).max(1);
    for _ in 0..steps {
        plant.step(&command, &[0.0; 3]);
        exact.step(&command, &[0.0; 3]);
    }
    let ratio = plant.motor_speeds()[0] / exact.motor_speeds()[0];
    assert!((ratio - 0.5).abs() < 0.05, "speed ratio {ratio}");
}

#[test]
fn new_mismatch_options_out_of_range_are_errors_naming_the_option() {
    let r = robot("paper-config1");
    let cases = [
        (
            PlantOptions {
                load_cell_gain: vec![1.0; 3],
                ..quiet()
            },
            "load_cell_gain",
        ),
        (
            PlantOptions {
                load_cell_gain: vec![1.0, -1.0, 1.0, 1.0],
                ..quiet()
            },
            "load_cell_gain",
        ),
        (
            PlantOptions {
                attachment_offsets: vec![[0.0; 3]; 5],
                ..quiet()
            },
            "attachment_offsets",
        ),
        (
            PlantOptions {
                attachment_offsets: vec![[f64::NAN, 0.0, 0.0]; 4],
                ..quiet()
            },
            "attachment_offsets",
        ),
        (
            PlantOptions {
                inertia_scale: 0.0,
                ..quiet()
            },
            "inertia_scale",
        ),
        (
            PlantOptions {
                drive_time_constant_scale: f64::INFINITY,
                ..quiet()
            },
            "drive_time_constant_scale",
        ),
    ];
    for (options, field) in cases {
        let err = Plant::new(&r, &r.home_coordinates(), PAPER, &options).unwrap_err();
        assert!(err.to_string().contains(field), "{field}: {err}");
    }
}

/// The floor (`PlantOptions::floor`: the description's `[workspace] floor`, here moved up
/// under the body): with every cable cut, the paper robot's body falls 200 mm onto it
/// (2 m/s), sinks into the penalty contact less than 10 mm on impact (4.6
/// mm measured: 100 N/mm per corner) and comes to rest flat on it (its centre half the
/// box's height above, within 1 mm), held by the floor alone. Without a floor the same
/// body falls through.
#[test]
fn a_body_dropped_onto_the_floor_comes_to_rest_on_it() {
    let mut r = robot("paper-config1");
    let home = r.home_coordinates();
    let half = 0.5 * r.body_size[2];
    let floor = home[1] - half - 0.2;
    r.floor = floor;
    let options = PlantOptions {
        floor: true,
        ..quiet()
    };
    let mut plant = Plant::new(&r, &home, PAPER, &options).expect("plant");
    for i in 0..r.m() {
        plant.break_cable(i);
    }
    let (speeds, push) = (vec![0.0; r.m()], vec![0.0; r.n()]);
    let corners = r.body_corners();
    let mut deepest = f64::INFINITY;
    for _ in 0..20_000 {
        plant.step(&speeds, &push);
        let pose = plant.pose();
        let rotation = taut_model::pose::rotation([pose[3], pose[4], pose[5]]);
        for corner in &corners {
            deepest = deepest.min(pose[2] + (rotation * corner).z);
        }
    }
    let (q, qd) = (plant.q(), plant.qd());
    assert!(plant.tensions().iter().all(|&u| u == 0.0));
    assert!(deepest > floor - 1e-2, "sank to {deepest} (floor {floor})");
    assert!(
        (q[1] - (floor + half)).abs() < 1e-3,
        "rests at z = {} (floor + half height {})",
        q[1],
        floor + half
    );
    assert!(q[2].abs() < 1e-3, "rests at β = {}", q[2]);
    assert!(qd.iter().all(|v| v.abs() < 1e-3), "still moving {qd:?}");
    // No floor: the same body falls through where the floor was.
    let mut plant = Plant::new(&r, &home, PAPER, &quiet()).expect("plant");
    for i in 0..r.m() {
        plant.break_cable(i);
    }
    let (speeds, push) = (vec![0.0; r.m()], vec![0.0; r.n()]);
    for _ in 0..5_000 {
        plant.step(&speeds, &push);
    }
    assert!(
        plant.q()[1] < floor,
        "without a floor: z = {}",
        plant.q()[1]
    );
}
