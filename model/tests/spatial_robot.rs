//! The spatial 8-cable test robot `robots/spatial-cube8.toml`: the properties its comments
//! claim, checked with the reference model.

mod common;

use common::{cables_mm, random_pose, rng, spatial_cube8, spatial_with_cables};
use taut_model::Robot;
use taut_model::dynamics::static_wrench;
use taut_model::kinematics::jacobian;
use taut_model::redistribution::{
    QpSettings, RedistributionStatus, is_wrench_feasible, redistribute,
};

fn singular_values(robot: &Robot, q: &[f64]) -> Vec<f64> {
    let mut s: Vec<f64> = jacobian(robot, q)
        .singular_values()
        .iter()
        .copied()
        .collect();
    s.sort_by(|a, b| b.total_cmp(a));
    s
}

fn feasible_at(robot: &Robot, q: &[f64]) -> bool {
    is_wrench_feasible(&jacobian(robot, q), &static_wrench(robot, q), robot.limits)
}

#[test]
fn jacobian_has_full_rank_six_at_home() {
    let robot = spatial_cube8();
    let s = singular_values(&robot, &robot.home_coordinates());
    let expected = [1.819, 1.665, 1.407, 0.411, 0.333, 0.200];
    for (a, b) in s.iter().zip(expected) {
        assert!((a - b).abs() < 5e-4, "singular values {s:?}");
    }
}

#[test]
fn home_load_is_held_by_the_top_cables_with_the_floor_cables_at_u_min() {
    let robot = spatial_cube8();
    let q = robot.home_coordinates();
    let j = jacobian(&robot, &q);
    let r = redistribute(
        &j,
        &static_wrench(&robot, &q),
        robot.limits,
        &QpSettings::default(),
    );
    assert_eq!(r.status, RedistributionStatus::Solved);
    for i in 0..4 {
        assert!(
            (r.forces[i] - 36.721).abs() < 1e-3,
            "top cable {i}: {}",
            r.forces
        );
        assert!(
            (r.forces[4 + i] - 15.0).abs() < 1e-9,
            "floor cable {i}: {}",
            r.forces
        );
    }
}

#[test]
fn every_vertex_of_the_box_150_mm_by_10_degrees_is_wrench_feasible() {
    let robot = spatial_cube8();
    let home = robot.home_coordinates();
    let half = [
        0.15,
        0.15,
        0.15,
        10f64.to_radians(),
        10f64.to_radians(),
        10f64.to_radians(),
    ];
    for vertex in 0..64 {
        let q: Vec<f64> = (0..6)
            .map(|k| {
                home[k]
                    + if (vertex >> k) & 1 == 1 {
                        half[k]
                    } else {
                        -half[k]
                    }
            })
            .collect();
        assert!(feasible_at(&robot, &q), "vertex {q:?}");
    }
}

#[test]
fn random_poses_within_150_mm_and_10_degrees_are_wrench_feasible_with_full_rank() {
    let robot = spatial_cube8();
    let mut rng = rng(21);
    for _ in 0..2000 {
        let q = random_pose(&robot, &mut rng, 0.15, 10f64.to_radians());
        assert!(feasible_at(&robot, &q), "pose {q:?}");
        assert!(singular_values(&robot, &q)[5] > 0.1, "pose {q:?}");
    }
}

#[test]
fn almost_all_poses_within_200_mm_and_10_degrees_are_wrench_feasible() {
    // The box ±200 mm × ±10° is not entirely feasible: where every coordinate is near its
    // extreme at once (8 of its 64 vertices) the static load needs more than u_max.
    let robot = spatial_cube8();
    let mut rng = rng(22);
    let samples = 4000;
    let mut infeasible = 0;
    for _ in 0..samples {
        let q = random_pose(&robot, &mut rng, 0.2, 10f64.to_radians());
        if !feasible_at(&robot, &q) {
            infeasible += 1;
        }
        assert!(singular_values(&robot, &q)[5] > 0.1, "pose {q:?}");
    }
    println!("{infeasible} of {samples} random poses infeasible");
    assert!(
        infeasible * 100 <= samples,
        "{infeasible} of {samples} infeasible"
    );
    let home = robot.home_coordinates();
    let half = [
        0.2,
        0.2,
        0.2,
        10f64.to_radians(),
        10f64.to_radians(),
        10f64.to_radians(),
    ];
    let infeasible_vertices = (0..64)
        .filter(|vertex| {
            let q: Vec<f64> = (0..6)
                .map(|k| {
                    home[k]
                        + if (vertex >> k) & 1 == 1 {
                            half[k]
                        } else {
                            -half[k]
                        }
                })
                .collect();
            !feasible_at(&robot, &q)
        })
        .count();
    assert_eq!(infeasible_vertices, 8);
}

#[test]
fn straight_corner_to_corner_cables_cannot_control_yaw() {
    // Why the pattern is crossed: frame corner i straight to body corner i puts every cable
    // line through the body's vertical axis, so J loses rank (no yaw moment).
    let mut cables = Vec::new();
    for (sx, sy) in [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)] {
        cables.push((
            [1000.0 * sx, 1000.0 * sy, 2000.0],
            [150.0 * sx, 150.0 * sy, 100.0],
        ));
        cables.push((
            [1000.0 * sx, 1000.0 * sy, 0.0],
            [150.0 * sx, 150.0 * sy, -100.0],
        ));
    }
    let straight = spatial_with_cables(cables_mm(&cables));
    let s = singular_values(&straight, &straight.home_coordinates());
    assert!(s[5] < 1e-12, "singular values {s:?}");
}
