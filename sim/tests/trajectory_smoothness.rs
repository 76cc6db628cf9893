//! Trajectories are C³ (finite differences agree with the analytic derivatives, no jumps
//! at segment joints) and the feasibility check refuses what the robot cannot follow.

mod common;

use common::robot;
use taut_model::robot::Limits;
use taut_sim::TrajectoryError;
use taut_sim::trajectory::{
    CircleSpec, Plane, RectangleSpec, Trajectory, TrajectoryPoint, WaypointUnits, check_feasible,
    circle, read_waypoints, rectangle, smoothstep7, waypoints,
};

const HOME: [f64; 6] = [0.0, 0.0, 0.61, 0.0, 0.0, 0.0];
const PAPER: Limits = Limits {
    u_min: 15.0,
    u_max: 120.0,
};

fn circle_spec(radius: f64) -> CircleSpec {
    CircleSpec {
        start_pose: HOME,
        centre: HOME,
        radius,
        period: 10.0,
        turns: 2.0,
        ramp: 1.0,
        start_angle: 0.0,
        plane: Plane::Xz,
        wait: 0.5,
        approach: 2.0,
    }
}

fn rectangle_spec() -> RectangleSpec {
    RectangleSpec {
        start_pose: HOME,
        centre: HOME,
        width: 0.05,
        height: 0.03,
        speed: 0.02,
        laps: 2,
        plane: Plane::Xz,
        wait: 0.5,
        approach: 2.0,
        dwell: 0.0,
    }
}

/// Checks each derivative against the central difference of the one below, and that
/// nothing jumps, at `samples` times over the trajectory. Tolerances scale with the size
/// of the derivative checked.
fn assert_c3(t: &Trajectory, what: &str) {
    let end = t.end_time() + 0.5;
    let h = 1e-5;
    let samples = 4000;
    let mut scale = [0.0_f64; 4];
    for i in 0..=samples {
        let p = t.sample(end * i as f64 / samples as f64);
        for k in 0..6 {
            scale[0] = scale[0].max(p.pose[k].abs());
            scale[1] = scale[1].max(p.velocity[k].abs());
            scale[2] = scale[2].max(p.acceleration[k].abs());
            scale[3] = scale[3].max(p.jerk[k].abs());
        }
    }
    let rows = |p: &TrajectoryPoint| [p.pose, p.velocity, p.acceleration, p.jerk];
    for i in 0..=samples {
        let time = end * i as f64 / samples as f64;
        let (a, b, c) = (t.sample(time - h), t.sample(time), t.sample(time + h));
        let (ra, rb, rc) = (rows(&a), rows(&b), rows(&c));
        for order in 1..4 {
            for k in 0..6 {
                let fd = (rc[order - 1][k] - ra[order - 1][k]) / (2.0 * h);
                let tol = 1e-4 * scale[order].max(1e-9) + 1e-7;
                assert!(
                    (fd - rb[order][k]).abs() <= tol,
                    "{what}: order {order}, coordinate {k}, t = {time}: finite difference {fd}, \
                     analytic {}",
                    rb[order][k]
                );
            }
        }
        // No jumps: neighbouring samples agree to first order in every derivative.
        for order in 0..4 {
            for k in 0..6 {
                let jump = (rc[order][k] - ra[order][k]).abs();
                let tol = 2.0 * h * scale[order.min(2) + 1] * 10.0 + 1e-9;
                let tol = if order == 3 {
                    1e-3 * scale[3] + 1e-9
                } else {
                    tol
                };
                assert!(
                    jump <= tol,
                    "{what}: derivative {order} of coordinate {k} jumps by {jump} at t = {time}"
                );
            }
        }
    }
}

#[test]
fn smoothstep7_has_three_vanishing_derivatives_at_both_ends() {
    for s in [0.0, 1.0] {
        let d = smoothstep7(s);
        assert_eq!(d[0], s);
        assert_eq!(&d[1..], &[0.0, 0.0, 0.0]);
    }
    let h = 1e-6;
    for i in 1..100 {
        let s = i as f64 / 100.0;
        let (a, b, c) = (smoothstep7(s - h), smoothstep7(s), smoothstep7(s + h));
        for order in 1..4 {
            let fd = (c[order - 1] - a[order - 1]) / (2.0 * h);
            assert!(
                (fd - b[order]).abs() < 1e-5 * (1.0 + b[order].abs()),
                "{s} {order}"
            );
        }
    }
}

#[test]
fn circle_derivatives_are_consistent_and_continuous() {
    let t = circle(&circle_spec(0.03)).unwrap();
    assert_c3(&t, "circle");
    // At rest at home first, on the circle after the approach, at rest at the end.
    assert_eq!(t.sample(0.0), TrajectoryPoint::at_rest(HOME));
    let start = t.sample(2.5);
    assert!((start.pose[0] - 0.03).abs() < 1e-12 && (start.pose[2] - 0.61).abs() < 1e-12);
    let end = t.sample(t.end_time());
    assert!(
        end.velocity
            .iter()
            .chain(&end.acceleration)
            .chain(&end.jerk)
            .all(|v| v.abs() < 1e-12)
    );
    assert!(
        (end.pose[0] - 0.03).abs() < 1e-9,
        "two whole turns end where they began"
    );
    // Cruise: on the circle at the cruise speed 2πR/period.
    let mid = t.sample(10.0);
    let r = ((mid.pose[0]).powi(2) + (mid.pose[2] - 0.61).powi(2)).sqrt();
    let v = (mid.velocity[0].powi(2) + mid.velocity[2].powi(2)).sqrt();
    assert!((r - 0.03).abs() < 1e-12);
    assert!((v - std::f64::consts::TAU * 0.03 / 10.0).abs() < 1e-12);
}

#[test]
fn rectangle_derivatives_are_consistent_and_continuous_and_it_stops_at_corners() {
    let t = rectangle(&rectangle_spec()).unwrap();
    assert_c3(&t, "rectangle");
    // First corner after wait + approach, at rest there.
    let corner = t.sample(2.5);
    assert!((corner.pose[0] - 0.025).abs() < 1e-12 && (corner.pose[2] - 0.595).abs() < 1e-12);
    assert!(corner.velocity.iter().all(|v| v.abs() < 1e-12));
    // Second corner: (+25, +15) mm after the 30 mm side at 20 mm/s (1.5 s).
    let c2 = t.sample(4.0);
    assert!((c2.pose[2] - 0.625).abs() < 1e-12, "{:?}", c2.pose);
    assert!((t.end_time() - (2.5 + 2.0 * 8.0)).abs() < 1e-12);
}

#[test]
fn waypoints_are_interpolated_c3_and_pass_through_every_point() {
    let mut p1 = HOME;
    p1[0] = 0.02;
    let mut p2 = HOME;
    p2[0] = 0.02;
    p2[2] = 0.63;
    let mut p3 = HOME;
    p3[0] = -0.01;
    p3[2] = 0.62;
    p3[4] = 0.02;
    let points = [(1.0, p1), (2.5, p2), (4.0, p3), (5.0, HOME)];
    let t = waypoints(HOME, &points).unwrap();
    assert_c3(&t, "waypoints");
    for (time, pose) in points {
        let s = t.sample(time);
        for (a, b) in s.pose.iter().zip(&pose) {
            assert!((a - b).abs() < 1e-12, "t = {time}");
        }
    }
    // A coordinate never overshoots a local extreme (zero velocity there).
    assert_eq!(t.sample(2.5).velocity[2], 0.0);
}

#[test]
fn waypoint_files_are_read_with_units_and_errors_name_the_line() {
    let dir = std::env::temp_dir().join(format!("taut-waypoints-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = dir.join("good.csv");
    std::fs::write(
        &good,
        "# a square-ish path, mm and degrees\nt, x, z, beta\n1.0, 20, 610, 0\n2.0, 20, 630, 1\n3.0, 0, 610, 0\n",
    )
    .unwrap();
    let units = WaypointUnits {
        length: 1e-3,
        angle: std::f64::consts::PI / 180.0,
    };
    let t = read_waypoints(&good, HOME, units).unwrap();
    let s = t.sample(2.0);
    assert!((s.pose[2] - 0.63).abs() < 1e-12 && (s.pose[4] - 1f64.to_radians()).abs() < 1e-12);
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "t,x,z\n1.0,20,610\n2.0,abc,620\n").unwrap();
    let err = read_waypoints(&bad, HOME, units).unwrap_err().to_string();
    assert!(
        err.contains("bad.csv") && err.contains("line 3") && err.contains("abc"),
        "{err}"
    );
    let backwards = dir.join("backwards.csv");
    std::fs::write(&backwards, "t,x\n2.0,1\n1.0,2\n").unwrap();
    let err = read_waypoints(&backwards, HOME, units)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("waypoint 2") && err.contains("not after"),
        "{err}"
    );
    let column = dir.join("column.csv");
    std::fs::write(&column, "t,x,w\n1.0,1,2\n").unwrap();
    let err = read_waypoints(&column, HOME, units)
        .unwrap_err()
        .to_string();
    assert!(err.contains("unknown column `w`"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_chosen_circle_and_rectangle_fit_both_configurations() {
    for name in ["paper-config1", "paper-config2"] {
        let r = robot(name);
        let mut c = circle_spec(0.03);
        c.start_pose = r.home;
        c.centre = r.home;
        check_feasible(&circle(&c).unwrap(), &r, PAPER, 0.01).unwrap();
        let mut s = rectangle_spec();
        s.start_pose = r.home;
        s.centre = r.home;
        check_feasible(&rectangle(&s).unwrap(), &r, PAPER, 0.01).unwrap();
    }
}

#[test]
fn a_circle_leaving_configuration_1s_band_is_refused_with_the_time_and_pose() {
    let r = robot("paper-config1");
    // At the home height only |x| ≲ 57 mm holds the body with u in [15, 120] N.
    let t = circle(&circle_spec(0.08)).unwrap();
    let err = check_feasible(&t, &r, PAPER, 0.01).unwrap_err();
    let TrajectoryError::Infeasible {
        time, pose, limits, ..
    } = &err
    else {
        panic!("expected Infeasible, got {err}");
    };
    assert_eq!(*limits, (15.0, 120.0));
    // It fails on the approach, between x = 55 and 60 mm (the band's edge).
    assert!((0.5..2.5).contains(time), "t = {time}");
    assert!((0.055..0.06).contains(&pose[0]), "x = {}", pose[0]);
    let message = err.to_string();
    assert!(message.contains(&format!("t = {time:.3} s")), "{message}");
    assert!(
        message.contains("x = 5") && message.contains("[15, 120] N"),
        "{message}"
    );
    // The same circle with the bounds of scenario 2 is not refused for the forces at the
    // band's edge but further out; a 30 mm circle passes.
    assert!(check_feasible(&circle(&circle_spec(0.03)).unwrap(), &r, PAPER, 0.01).is_ok());
}
