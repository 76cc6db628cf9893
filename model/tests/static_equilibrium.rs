//! The sign test of controller-math.md: at the workspace centre of the paper robots the
//! static solution `−Jᵀu = G` has all tensions in [u_min, u_max] = [15, 120] N and the
//! vertical components of the tensions sum to m·g.

mod common;

use common::{paper_config1, paper_config2};
use nalgebra::DVector;
use taut_model::Robot;
use taut_model::dynamics::static_wrench;
use taut_model::kinematics::{cable_states, jacobian};
use taut_model::redistribution::{QpSettings, RedistributionStatus, redistribute, wrench_residual};

fn check_centre(robot: &Robot, centre_z: f64) {
    let q = vec![0.0, centre_z, 0.0];
    assert_eq!(q, robot.home_coordinates(), "home is the workspace centre");
    assert_eq!((robot.limits.u_min, robot.limits.u_max), (15.0, 120.0));
    let j = jacobian(robot, &q);
    let g = static_wrench(robot, &q);
    let r = redistribute(&j, &g, robot.limits, &QpSettings::default());
    assert_eq!(r.status, RedistributionStatus::Solved, "{}", robot.name);
    let u = &r.forces;
    assert!(
        u.iter().all(|&x| (15.0 - 1e-9..=120.0 + 1e-9).contains(&x)),
        "{u}"
    );
    assert!(wrench_residual(&j, &g, u) <= 1e-8, "−Jᵀu = G");
    // Each cable pulls the body towards its anchor along r_i: Σ u_i r_i,z holds the weight.
    let states = cable_states(robot, &robot.pose(&q));
    let vertical: f64 = states
        .iter()
        .zip(u.iter())
        .map(|(s, &ui)| ui * s.unit.z)
        .sum();
    let weight = robot.mass * robot.gravity;
    assert!(
        (vertical - weight).abs() <= 1e-6,
        "{vertical} N vs m·g = {weight} N"
    );
    // And the horizontal components cancel, as does the moment about y.
    let horizontal: f64 = states
        .iter()
        .zip(u.iter())
        .map(|(s, &ui)| ui * s.unit.x)
        .sum();
    assert!(horizontal.abs() <= 1e-6);
    let _ = DVector::<f64>::zeros(0);
}

#[test]
fn config1_centre_holds_its_weight_with_positive_tensions() {
    check_centre(&paper_config1(), 0.61);
}

#[test]
fn config2_centre_holds_its_weight_with_positive_tensions() {
    check_centre(&paper_config2(), 0.8735);
}
