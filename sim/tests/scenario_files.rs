//! The 16 scenario files load, follow the paper's four scenarios, and fit; malformed
//! scenarios are rejected naming the file and the field.

mod common;

use common::{root, scenario_path};
use std::path::Path;
use taut_sim::Scenario;
use taut_sim::trajectory::check_feasible;

#[test]
fn the_sixteen_scenarios_load_follow_the_paper_and_fit_the_workspace() {
    let mut count = 0;
    for config in ["config1", "config2"] {
        for shape in ["circle", "rectangle"] {
            let mut pushes = Vec::new();
            for s in 1..=4 {
                let name = format!("{config}-{shape}-s{s}");
                let sc = Scenario::load(&scenario_path(&name)).unwrap_or_else(|e| panic!("{e}"));
                assert_eq!(sc.name, name);
                assert_eq!(sc.robot.name, format!("paper-{config}"));
                let u_min = [15.0, 0.0, 6.0, 15.0][s - 1];
                assert_eq!((sc.limits.u_min, sc.limits.u_max), (u_min, 120.0), "{name}");
                // Scenario 1 has no disturbance, 2–4 the same one.
                if s == 1 {
                    assert!(sc.disturbances.is_empty(), "{name}");
                } else {
                    pushes.push(sc.disturbances.clone());
                }
                assert!(
                    sc.trajectory.end_time() < sc.duration,
                    "{name} rests at the end"
                );
                check_feasible(&sc.trajectory, &sc.robot, sc.limits, sc.check_step)
                    .unwrap_or_else(|e| panic!("{name}: {e}"));
                count += 1;
            }
            assert!(pushes.windows(2).all(|w| w[0] == w[1]), "{config} {shape}");
            assert_eq!(pushes[0].len(), 1);
        }
    }
    assert_eq!(count, 16);
}

fn write(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("taut-scenarios-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    let robot = root().join("robots/paper-config1.toml");
    std::fs::write(&path, text.replace("ROBOT", &robot.display().to_string())).unwrap();
    path
}

const GOOD: &str = r#"
robot = "ROBOT"
duration = 1.0
[trajectory]
shape = "circle"
radius = 0.03
period = 10.0
turns = 1.0
ramp = 1.0
approach = 2.0
"#;

#[test]
fn a_good_scenario_loads_with_the_descriptions_defaults() {
    let sc = Scenario::load(&write("good.toml", GOOD)).unwrap();
    assert_eq!((sc.limits.u_min, sc.limits.u_max), (15.0, 120.0));
    assert!(sc.controller_overrides().is_empty());
    assert_eq!(sc.plant, taut_sim::plant::PlantOptions::default());
}

#[test]
fn an_unknown_key_is_rejected_naming_the_file_and_the_key() {
    let path = write("unknown.toml", &GOOD.replace("radius", "radus"));
    let err = Scenario::load(&path).unwrap_err().to_string();
    assert!(
        err.contains("unknown.toml") && err.contains("radus"),
        "{err}"
    );
    let path = write(
        "unknown-top.toml",
        &format!("{GOOD}\n[plant]\nstep = 1e-4\ndampin = 1\n"),
    );
    let err = Scenario::load(&path).unwrap_err().to_string();
    assert!(
        err.contains("unknown-top.toml") && err.contains("dampin"),
        "{err}"
    );
    // Located as `file:line:column: field:` (the [plant] table's `dampin` is on the
    // scenario's last line).
    let line = GOOD.lines().count() + 4;
    assert!(
        err.contains(&format!("unknown-top.toml:{line}:1: plant.dampin: ")),
        "located at the key: {err}"
    );
}

#[test]
fn a_bad_value_names_the_field() {
    let cases = [
        ("radius = 0.03", "radius = -0.03", "trajectory.radius"),
        ("duration = 1.0", "duration = 0.0", "duration"),
        (
            "[trajectory]",
            "[limits]\nu_min = 130.0\n[trajectory]",
            "limits.u_min",
        ),
        (
            "[trajectory]",
            "[plant]\nstep = 1e-3\n[trajectory]",
            "plant.step",
        ),
        (
            "[trajectory]",
            "[controller]\nlaw = \"pid\"\n[trajectory]",
            "controller.law",
        ),
    ];
    for (from, to, field) in cases {
        let path = write("bad.toml", &GOOD.replace(from, to));
        let err = Scenario::load(&path).unwrap_err();
        assert_eq!(err.field, field, "{err}");
        assert!(
            err.to_string().starts_with(&path.display().to_string()),
            "{err}"
        );
    }
}

#[test]
fn a_push_along_a_coordinate_the_robot_does_not_move_is_rejected() {
    let text = format!(
        "{GOOD}\n[[disturbance]]\nkind = \"pulse\"\nstart = 0.1\nduration = 0.5\nrise = 0.1\nforce = {{ y = 5.0 }}\n"
    );
    let err = Scenario::load(&write("y.toml", &text)).unwrap_err();
    assert_eq!(err.field, "disturbance[0].force.y", "{err}");
    let text =
        format!("{GOOD}\n[[disturbance]]\nkind = \"kick\"\nstart = 0.1\nforce = {{ x = 5.0 }}\n");
    let err = Scenario::load(&write("kick.toml", &text))
        .unwrap_err()
        .to_string();
    assert!(err.contains("kick"), "{err}");
}

#[test]
fn a_missing_robot_file_names_the_robot_field() {
    let path = write(
        "norobot.toml",
        &GOOD.replace("ROBOT", "/nonexistent/robot.toml"),
    );
    let err = Scenario::load(&path).unwrap_err();
    assert_eq!(err.field, "robot");
    let _ = Path::new("/nonexistent");
}

#[test]
fn disturbance_profiles_have_the_documented_shapes() {
    use taut_sim::scenario::Profile;
    let pulse = Profile::Pulse {
        start: 1.0,
        duration: 1.5,
        rise: 0.3,
    };
    assert_eq!(pulse.at(0.99), 0.0);
    assert!(
        (pulse.at(1.15) - 0.5).abs() < 1e-12,
        "half-way up the smoothstep"
    );
    assert_eq!(pulse.at(1.75), 1.0);
    assert_eq!(pulse.at(2.5), 0.0);
    let ramp = Profile::Ramp {
        start: 1.0,
        duration: 2.0,
        end: Some(5.0),
    };
    assert_eq!(ramp.at(2.0), 0.5);
    assert_eq!(ramp.at(4.0), 1.0);
    assert_eq!(ramp.at(5.0), 0.0);
    let sine = Profile::Sinusoid {
        start: 0.0,
        duration: 1.0,
        frequency: 2.0,
        phase: 0.0,
    };
    assert!((sine.at(0.125) - 1.0).abs() < 1e-12);
    assert_eq!(sine.at(1.5), 0.0);
}

#[test]
fn the_new_plant_mismatch_keys_load_and_bad_values_name_the_field() {
    let text = GOOD.replace(
        "[trajectory]",
        "[plant]\ninertia_scale = 1.1\nload_cell_gain = 1.03\ndrive_time_constant_scale = 1.5\nattachment_offsets = [[0.001, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0.002]]\n[trajectory]",
    );
    let sc = Scenario::load(&write("mismatch.toml", &text)).unwrap();
    assert_eq!(sc.plant.inertia_scale, 1.1);
    assert_eq!(sc.plant.load_cell_gain, vec![1.03; 4]);
    assert_eq!(sc.plant.drive_time_constant_scale, 1.5);
    assert_eq!(sc.plant.attachment_offsets[3], [0.0, 0.0, 0.002]);
    let per_cable = GOOD.replace(
        "[trajectory]",
        "[plant]\nload_cell_gain = [1.0, 1.01, 0.99, 1.0]\n[trajectory]",
    );
    let sc = Scenario::load(&write("gains.toml", &per_cable)).unwrap();
    assert_eq!(sc.plant.load_cell_gain, vec![1.0, 1.01, 0.99, 1.0]);

    for (plant, field) in [
        ("inertia_scale = 0.0", "plant.inertia_scale"),
        (
            "drive_time_constant_scale = -1.0",
            "plant.drive_time_constant_scale",
        ),
        ("load_cell_gain = [1.0, 1.0, 1.0]", "plant.load_cell_gain"),
        ("load_cell_gain = -0.5", "plant.load_cell_gain"),
        (
            "attachment_offsets = [[0, 0, 0]]",
            "plant.attachment_offsets",
        ),
        ("cable_stiffness = 0.0", "plant.cable_stiffness"),
    ] {
        let text = GOOD.replace("[trajectory]", &format!("[plant]\n{plant}\n[trajectory]"));
        let path = write("bad-plant.toml", &text);
        let err = Scenario::load(&path).unwrap_err();
        assert_eq!(err.field, field, "{plant}: {err}");
        assert!(
            err.to_string().starts_with(&path.display().to_string()),
            "{err}"
        );
    }
    // A wrong type is a toml error that names the key.
    let text = GOOD.replace(
        "[trajectory]",
        "[plant]\nload_cell_gain = \"high\"\n[trajectory]",
    );
    let err = Scenario::load(&write("bad-gain-type.toml", &text))
        .unwrap_err()
        .to_string();
    assert!(err.contains("load_cell_gain"), "{err}");
}

#[test]
fn the_supervision_table_sets_the_length_drift_bound_and_bad_values_name_the_field() {
    let sc = Scenario::load(&write("no-supervision.toml", GOOD)).unwrap();
    assert_eq!(sc.robot.length_drift, None);
    let text = GOOD.replace(
        "[trajectory]",
        "[supervision]\nlength_drift = 0.0003\n[trajectory]",
    );
    let sc = Scenario::load(&write("supervision.toml", &text)).unwrap();
    assert_eq!(sc.robot.length_drift, Some(0.0003));
    // The supervisor of the run takes it.
    let period_ns = (sc.control_period() * 1e9).round() as u64;
    let config = taut_runtime::runner::default_config(&sc.robot, sc.limits, period_ns);
    assert_eq!(config.plausibility.length_drift, Some(0.0003));
    // 0 turns off what the description sets.
    let dir = std::env::temp_dir().join(format!("taut-supervision-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let robot = std::fs::read_to_string(sc.robot.source.as_path()).unwrap()
        + "\n[supervision]\nlength_drift = 0.3\n";
    std::fs::write(dir.join("robot.toml"), robot).unwrap();
    let own = GOOD.replace("ROBOT", "robot.toml");
    std::fs::write(dir.join("own.toml"), &own).unwrap();
    let sc = Scenario::load(&dir.join("own.toml")).unwrap();
    assert_eq!(sc.robot.length_drift, Some(0.3e-3));
    let off = own.replace(
        "[trajectory]",
        "[supervision]\nlength_drift = 0\n[trajectory]",
    );
    std::fs::write(dir.join("off.toml"), &off).unwrap();
    let sc = Scenario::load(&dir.join("off.toml")).unwrap();
    assert_eq!(sc.robot.length_drift, None);
    for bad in ["-0.001", "1e-9", "0.05", "nan"] {
        let text = GOOD.replace(
            "[trajectory]",
            &format!("[supervision]\nlength_drift = {bad}\n[trajectory]"),
        );
        let path = write("bad-supervision.toml", &text);
        let err = Scenario::load(&path).unwrap_err();
        assert_eq!(err.field, "supervision.length_drift", "{bad}: {err}");
        assert!(err.line > 0, "{err}");
    }
}

/// The supervisor's load-cell force bounds are the paper robot's at u_max = 120 N and
/// scale with u_max for another robot (a robot built for ten times the tension takes ten
/// times the push); the moment bound follows u_max as before.
#[test]
fn the_plausibility_force_bounds_scale_with_u_max() {
    let sc = Scenario::load(&write("bounds.toml", GOOD)).unwrap();
    let period_ns = (sc.control_period() * 1e9).round() as u64;
    let paper = taut_runtime::runner::default_config(&sc.robot, sc.limits, period_ns);
    let p = &paper.plausibility;
    assert_eq!(sc.limits.u_max, 120.0);
    assert_eq!(
        (p.wrench_force, p.wrench_jump, p.force_step),
        (50.0, 40.0, 20.0)
    );
    let mut limits = sc.limits;
    limits.u_max = 1200.0;
    let big = taut_runtime::runner::default_config(&sc.robot, limits, period_ns);
    let q = &big.plausibility;
    assert!((q.wrench_force - 500.0).abs() < 1e-9, "{q:?}");
    assert!((q.wrench_jump - 400.0).abs() < 1e-9, "{q:?}");
    assert!((q.force_step - 200.0).abs() < 1e-9, "{q:?}");
    assert!(
        (q.wrench_moment - 10.0 * p.wrench_moment).abs() < 1e-9,
        "{q:?}"
    );
    big.validate().expect("valid");
}

/// `kind = "hand"`: a spring that only pushes, touching the body where its desired
/// position is at the start; bad values name the field.
#[test]
fn a_hand_disturbance_loads_touching_the_desired_pose_and_bad_values_name_the_field() {
    let hand = |keys: &str| {
        GOOD.replace(
            "[trajectory]",
            &format!("[[disturbance]]\nkind = \"hand\"\nstart = 0.5\nduration = 0.4\nrise = 0.1\n{keys}\n[trajectory]"),
        )
    };
    let sc = Scenario::load(&write(
        "hand.toml",
        &hand("stiffness = 2000.0\ntravel = { x = 0.006, z = -0.008 }"),
    ))
    .unwrap();
    let c = sc.disturbances[0].contact.expect("a contact");
    assert!((c.travel - 0.010).abs() < 1e-12);
    assert!((c.direction[0] - 0.6).abs() < 1e-12 && (c.direction[2] + 0.8).abs() < 1e-12);
    let p = sc.trajectory.sample(0.5).pose;
    assert_eq!(c.origin, [p[0], p[1], p[2]]);
    // Not pressed in before the start; pressed in by the travel at full profile, the body
    // at the origin: stiffness · travel along the direction.
    let at_origin = [p[0], p[1], p[2], 0.0, 0.0, 0.0];
    assert_eq!(sc.disturbance_at(0.2, &at_origin), [0.0; 6]);
    let f = sc.disturbance_at(0.7, &at_origin);
    assert!(
        (f[0] - 12.0).abs() < 1e-9 && (f[2] + 16.0).abs() < 1e-9,
        "{f:?}"
    );
    // A body that yielded past the hand is not pulled back.
    let away = [p[0] + 0.02, p[1], p[2] - 0.02, 0.0, 0.0, 0.0];
    assert_eq!(sc.disturbance_at(0.7, &away), [0.0; 6]);
    for (keys, field) in [
        (
            "stiffness = 0.0\ntravel = { x = 0.01 }",
            "disturbance[0].stiffness",
        ),
        (
            "stiffness = 1e9\ntravel = { x = 0.01 }",
            "disturbance[0].stiffness",
        ),
        (
            "stiffness = 1000.0\ntravel = { beta = 0.1 }",
            "disturbance[0].travel.beta",
        ),
        (
            "stiffness = 1000.0\ntravel = { y = 0.01 }",
            "disturbance[0].travel.y",
        ),
        (
            "stiffness = 1000.0\ntravel = { x = 2.0 }",
            "disturbance[0].travel.x",
        ),
        (
            "stiffness = 1000.0\ntravel = { x = 0.0 }",
            "disturbance[0].travel",
        ),
    ] {
        let err = Scenario::load(&write("bad-hand.toml", &hand(keys))).unwrap_err();
        assert_eq!(err.field, field, "{keys}: {err}");
    }
}
