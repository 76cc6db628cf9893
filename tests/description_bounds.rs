//! Issue #14, "Bad input accepted or mishandled": every description example of the issue
//! is refused by the one validation `taut check`, `taut-gen`, `taut sim` and `taut run`
//! share (`taut_model::load`), with `file:line:column: field:` and exit code 2, before any
//! heavy work.
mod common;
use common::*;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

#[test]
fn a_subnormal_mass_is_rejected_at_its_value() {
    let text = paper_with("mass = 7.8 ", "mass = 4.9e-324 ");
    let e = load_error(&text);
    assert_error_at(&e, "body.mass", line_of(&text, "mass = 4.9e-324"));
    assert_eq!(e.column, "mass = ".len() + 1);
    assert!(e.message.contains("subnormal"), "{e}");
    assert_check_rejects(
        "subnormal-mass",
        &text,
        "body.mass",
        line_of(&text, "mass = 4.9e-324"),
    );
}

#[test]
fn an_absurd_mass_is_outside_its_physical_range() {
    for mass in ["1e-9", "2e5"] {
        let text = paper_with("mass = 7.8 ", &format!("mass = {mass} "));
        let e = load_error(&text);
        assert_error_at(&e, "body.mass", line_of(&text, &format!("mass = {mass}")));
        assert!(
            e.message.contains("physical range [0.001, 10000] kg"),
            "{e}"
        );
    }
}

#[test]
fn a_period_of_1e308_is_rejected() {
    let text = paper_with("period = 0.001 ", "period = 1e308 ");
    let e = load_error(&text);
    assert_error_at(&e, "control.period", line_of(&text, "period = 1e308"));
    assert!(e.message.contains("[1e-5, 1] s"), "{e}");
    assert_check_rejects(
        "period",
        &text,
        "control.period",
        line_of(&text, "period = 1e308"),
    );
}

#[test]
fn a_gain_of_1e308_is_rejected_at_its_entry() {
    let text = paper_with("alpha = [5, 5, 5]", "alpha = [5, 5, 1e308]");
    let e = load_error(&text);
    assert_error_at(&e, "gains.alpha", line_of(&text, "alpha = [5, 5, 1e308]"));
    assert_eq!(e.column, "alpha = [5, 5, ".len() + 1, "at the element: {e}");
    assert!(e.message.contains("alpha[2] = 1e308"), "{e}");
    assert_check_rejects("alpha", &text, "gains.alpha", line_of(&text, "1e308"));
}

#[test]
fn a_home_pose_no_cable_set_can_hold_is_rejected() {
    // Far above the anchors (z = 5 m, anchors at 1.22 m): every cable pulls down.
    let text = paper_with("position = [0, 0, 610]", "position = [0, 0, 5000]");
    let e = load_error(&text);
    assert_error_at(
        &e,
        "home.position",
        line_of(&text, "position = [0, 0, 5000]"),
    );
    assert!(e.message.contains("not wrench-feasible"), "{e}");
    assert_check_rejects(
        "home",
        &text,
        "home.position",
        line_of(&text, "[0, 0, 5000]"),
    );
}

#[test]
fn a_drum_of_1e306_is_rejected_by_check_and_by_taut_gen_alike() {
    let text = paper_with("drum_diameter = 25 ", "drum_diameter = 1e306 ");
    let line = line_of(&text, "drum_diameter = 1e306");
    let e = load_error(&text);
    assert_error_at(&e, "drive.drum_diameter", line);
    assert_check_rejects("drum", &text, "drive.drum_diameter", line);
    // taut-gen reads descriptions through the same validation: the same located error
    // (its binary prints it and exits with 2 for `Error::Description`).
    let path = write_temp("drum-gen", &text);
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    match taut_modelgen::emit::generate_robot(&path, root) {
        Err(taut_modelgen::emit::Error::Description(g)) => {
            let direct = taut_model::load(&path).unwrap_err();
            assert_eq!(g, direct, "taut-gen and taut check agree");
            assert_eq!((g.field.as_str(), g.line), ("drive.drum_diameter", line));
        }
        Err(other) => panic!("taut-gen failed without a location: {other}"),
        Ok(_) => panic!("taut-gen accepted a 1e306 mm drum"),
    }
    let _ = std::fs::remove_file(&path);
}

#[test]
fn drive_values_that_overflow_the_generator_are_out_of_range() {
    for (from, to, field) in [
        (
            "gear_ratio = 1.0 ",
            "gear_ratio = 1e300 ",
            "drive.gear_ratio",
        ),
        (
            "axial_stiffness = 20000.0",
            "axial_stiffness = 1e300",
            "cable_properties.axial_stiffness",
        ),
        ("u_max = 120.0 ", "u_max = 1e300 ", "limits.u_max"),
        ("force_ki = 0.02 ", "force_ki = 1e9 ", "drive.force_ki"),
        ("[-549.5, 0, 1220]", "[-1e9, 0, 1220]", "cable[0].anchor"),
    ] {
        let text = paper_with(from, to);
        let e = load_error(&text);
        assert_eq!(e.field, field, "{from} → {to}: {e}");
        assert!(e.message.contains("physical range"), "{e}");
    }
    // Fast motors on a slow gear: each value in range, the cable speed they imply not.
    let text = paper_with("gear_ratio = 1.0 ", "gear_ratio = 0.01 ");
    let text = edit(
        &text,
        "max_motor_speed_rpm = 1670",
        "max_motor_speed_rpm = 90000",
    );
    let e = load_error(&text);
    assert_eq!(e.field, "drive.max_motor_speed_rpm", "{e}");
    assert!(e.message.contains("cable speed"), "{e}");
}

/// The paper robot with `count` cables: the four of it, then copies with shifted anchors.
fn with_cables(count: usize) -> String {
    let start = CONFIG1.find("[[cable]]").unwrap();
    let end = CONFIG1.find("[cable_properties]").unwrap();
    let mut cables = String::new();
    for k in 0..count {
        cables += &format!(
            "[[cable]]\nname = \"c{k}\"\nanchor = [{}, 0, 1220]\nattachment = [0, 0, 100]\n\n",
            -549.5 + k as f64
        );
    }
    format!("{}{cables}{}", &CONFIG1[..start], &CONFIG1[end..])
}

#[test]
fn a_104_cable_description_is_refused_before_any_work() {
    let text = with_cables(104);
    let started = Instant::now();
    let e = load_error(&text);
    assert_eq!(e.field, "cable", "{e}");
    assert_eq!(e.line, line_of_nth(&text, "[[cable]]", 0), "{e}");
    assert!(e.message.contains("more than the limit of 32"), "{e}");
    assert!(
        started.elapsed() < Duration::from_secs(2),
        "refused at once"
    );
    assert_check_rejects("cables", &text, "cable", line_of_nth(&text, "[[cable]]", 0));
}

#[test]
fn taut_check_on_dev_zero_stops_at_the_size_limit() {
    let started = Instant::now();
    let output = Command::new(env!("CARGO_BIN_EXE_taut"))
        .args(["check", "/dev/zero", "--out"])
        .arg(std::env::temp_dir().join("taut-devzero"))
        .output()
        .expect("taut runs");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("/dev/zero:1:1:") && stderr.contains("size limit"),
        "{stderr}"
    );
    assert!(started.elapsed() < Duration::from_secs(10));
    // The library entry point refuses text past the limit too.
    let big = format!(
        "{CONFIG1}\n#{}\n",
        "x".repeat(taut_model::validate::MAX_FILE_BYTES)
    );
    assert!(load_error(&big).message.contains("more than the limit"));
}

#[test]
fn a_5000_character_name_is_refused_at_the_name() {
    let long = "a".repeat(5000);
    let text = paper_with("name = \"paper-config1\"", &format!("name = \"{long}\""));
    let e = load_error(&text);
    assert_error_at(&e, "name", line_of(&text, &long));
    assert!(e.message.contains("more than the limit of 64"), "{e}");
    assert_check_rejects("long-name", &text, "name", line_of(&text, &long));
    let text = paper_with("name = \"4\"", &format!("name = \"{}\"", "b".repeat(33)));
    assert_eq!(load_error(&text).field, "cable[3].name");
}

#[test]
fn every_robot_in_robots_is_inside_the_ranges() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots");
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            if let Err(e) = taut_model::load(&path) {
                panic!("{e}");
            }
        }
    }
}
