//! The dynamics `M q̈ + C q̇ + G + T_d = −Jᵀ u` (eq. 5) derived from the kinetic energy
//! (controller-math.md): M against the kinetic energy computed directly, ∂M/∂q against
//! finite differences, `Ṁ − 2C` skew-symmetric, C against Lagrange's equations, the
//! planar special case, and energy conservation of free motion.

mod common;

use common::{paper_config1, paper_config2, random_pose, random_vector, rng, spatial_cube8};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use taut_model::Robot;
use taut_model::dynamics::{
    coriolis, forward_dynamics, gravity, kinetic_energy, mass_matrix, mass_matrix_partial,
    mass_matrix_rate, static_wrench,
};
use taut_model::kinematics::jacobian;
use taut_model::pose::{angles, position, rotation};

const SAMPLES: usize = 300;

/// A random pose of the spatial robot away from the Euler singularity (|β| ≤ 1 rad).
fn spatial_sample(robot: &Robot, rng: &mut rand::rngs::SmallRng) -> (Vec<f64>, Vec<f64>) {
    (
        random_pose(robot, rng, 0.3, 1.0),
        random_vector(6, rng, 2.0),
    )
}

/// `T = ½ m|ṗ|² + ½ ω_bᵀ I_b ω_b` from scratch: ω from `Ṙ Rᵀ = [ω]×`, Ṙ by central
/// differences of R along θ̇, `ω_b = Rᵀ ω`.
fn kinetic_energy_from_rotation(robot: &Robot, q: &[f64], qdot: &[f64]) -> f64 {
    let pose = robot.pose(q);
    let rate = robot.pose(qdot);
    let h = 1e-6;
    let theta = angles(&pose);
    let step = |s: f64| rotation([0, 1, 2].map(|k| theta[k] + s * h * rate[3 + k]));
    let r_dot: Matrix3<f64> = (step(1.0) - step(-1.0)) / (2.0 * h);
    let w = r_dot * rotation(theta).transpose();
    let omega = Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
    let omega_body = rotation(theta).transpose() * omega;
    let p_dot = position(&rate);
    0.5 * robot.mass * p_dot.norm_squared()
        + 0.5 * (omega_body.transpose() * robot.inertia * omega_body)[(0, 0)]
}

#[test]
fn mass_matrix_gives_the_kinetic_energy_of_the_rigid_body() {
    let robot = spatial_cube8();
    let mut rng = rng(11);
    for _ in 0..SAMPLES {
        let (q, qdot) = spatial_sample(&robot, &mut rng);
        let direct = kinetic_energy_from_rotation(&robot, &q, &qdot);
        let from_m = kinetic_energy(&robot, &q, &qdot);
        assert!(
            (direct - from_m).abs() <= 1e-8 * direct.max(1.0),
            "{direct} vs {from_m}"
        );
        let m = mass_matrix(&robot, &q);
        assert!((&m - m.transpose()).amax() == 0.0, "M symmetric");
        assert!(m.clone().cholesky().is_some(), "M positive definite");
    }
}

#[test]
fn mass_matrix_partials_match_central_differences() {
    let robot = spatial_cube8();
    let mut rng = rng(12);
    let h = 1e-6;
    for _ in 0..SAMPLES {
        let (q, _) = spatial_sample(&robot, &mut rng);
        for k in 0..6 {
            let mut plus = q.clone();
            let mut minus = q.clone();
            plus[k] += h;
            minus[k] -= h;
            let differences =
                (mass_matrix(&robot, &plus) - mass_matrix(&robot, &minus)) / (2.0 * h);
            let exact = mass_matrix_partial(&robot, &q, k);
            let scale = mass_matrix(&robot, &q).amax();
            assert!((&differences - &exact).amax() <= 1e-8 * scale, "∂M/∂q{k}");
        }
    }
}

#[test]
fn mass_matrix_rate_minus_twice_coriolis_is_skew_symmetric() {
    let robot = spatial_cube8();
    let mut rng = rng(13);
    for _ in 0..SAMPLES {
        let (q, qdot) = spatial_sample(&robot, &mut rng);
        let s = mass_matrix_rate(&robot, &q, &qdot) - coriolis(&robot, &q, &qdot) * 2.0;
        let scale = mass_matrix_rate(&robot, &q, &qdot).amax().max(1e-3);
        assert!((&s + s.transpose()).amax() <= 1e-12 * scale, "Ṁ − 2C = {s}");
    }
}

#[test]
fn coriolis_term_matches_lagrange_equations() {
    // d/dt ∂T/∂q̇ − ∂T/∂q = M q̈ + Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q, so C q̇ = Ṁ q̇ − ½ ∇_q (q̇ᵀ M q̇),
    // both terms by central differences of M here.
    // (h = 1e-5 balances truncation against the round-off of T ≈ 10 J.)
    let robot = spatial_cube8();
    let mut rng = rng(14);
    let h = 1e-5;
    for _ in 0..SAMPLES {
        let (q, qdot) = spatial_sample(&robot, &mut rng);
        let v = DVector::from_column_slice(&qdot);
        let shifted =
            |s: f64| -> Vec<f64> { q.iter().zip(&qdot).map(|(a, b)| a + s * h * b).collect() };
        let m_dot =
            (mass_matrix(&robot, &shifted(1.0)) - mass_matrix(&robot, &shifted(-1.0))) / (2.0 * h);
        let gradient = DVector::from_fn(6, |k, _| {
            let mut plus = q.clone();
            let mut minus = q.clone();
            plus[k] += h;
            minus[k] -= h;
            (kinetic_energy(&robot, &plus, &qdot) - kinetic_energy(&robot, &minus, &qdot))
                / (2.0 * h)
        });
        let lagrange = m_dot * &v - gradient;
        let c_qdot = coriolis(&robot, &q, &qdot) * &v;
        assert!(
            (&lagrange - &c_qdot).amax() <= 1e-7 * c_qdot.amax().max(1e-2),
            "{lagrange} vs {c_qdot}"
        );
    }
}

#[test]
fn planar_robot_has_constant_diagonal_mass_matrix_and_no_coriolis() {
    for robot in [paper_config1(), paper_config2()] {
        let mut rng = rng(15);
        let expected = DMatrix::from_diagonal(&DVector::from_vec(vec![
            robot.mass,
            robot.mass,
            robot.inertia[(1, 1)],
        ]));
        for _ in 0..SAMPLES {
            let q = random_pose(&robot, &mut rng, 0.2, 1.0);
            let qdot = random_vector(3, &mut rng, 2.0);
            assert!((mass_matrix(&robot, &q) - &expected).amax() <= 1e-15);
            assert!(coriolis(&robot, &q, &qdot).amax() <= 1e-15);
        }
    }
}

#[test]
fn gravity_load_is_positive_weight_on_the_vertical_coordinate() {
    let planar = paper_config1();
    let q = planar.home_coordinates();
    let g = gravity(&planar, &q);
    assert_eq!(g.as_slice(), &[0.0, 7.8 * 9.81, 0.0]);
    assert_eq!(static_wrench(&planar, &q), g);
    let spatial = spatial_cube8();
    let g = gravity(&spatial, &spatial.home_coordinates());
    assert_eq!(g.as_slice(), &[0.0, 0.0, 5.0 * 9.81, 0.0, 0.0, 0.0]);
}

#[test]
fn forward_dynamics_satisfies_the_equation_of_motion() {
    // M q̈ + C q̇ + G + T_d = −Jᵀ u (eq. 5).
    let robot = spatial_cube8();
    let mut rng = rng(16);
    for _ in 0..SAMPLES {
        let (q, qdot) = spatial_sample(&robot, &mut rng);
        let u: Vec<f64> = random_vector(8, &mut rng, 50.0)
            .iter()
            .map(|v| v + 60.0)
            .collect();
        let td = random_vector(6, &mut rng, 5.0);
        let qddot = forward_dynamics(&robot, &q, &qdot, &u, &td);
        let lhs = mass_matrix(&robot, &q) * &qddot
            + coriolis(&robot, &q, &qdot) * DVector::from_column_slice(&qdot)
            + gravity(&robot, &q)
            + DVector::from_column_slice(&td);
        let rhs = -jacobian(&robot, &q).transpose() * DVector::from_column_slice(&u);
        assert!(
            (&lhs - &rhs).amax() <= 1e-10 * rhs.amax().max(1.0),
            "{lhs} vs {rhs}"
        );
    }
}

#[test]
fn free_motion_conserves_kinetic_energy() {
    // No cables, no gravity: M q̈ + C q̇ = 0 conserves T exactly; RK4 with 1 ms steps over
    // 1 s of tumbling (|θ̇| ~ 2 rad/s) must keep it to 1e-9 relative.
    let mut robot = spatial_cube8();
    robot.gravity = 0.0;
    let zero_u = vec![0.0; 8];
    let zero_td = vec![0.0; 6];
    let rhs = |x: &DVector<f64>| -> DVector<f64> {
        let (q, v) = (x.rows(0, 6).clone_owned(), x.rows(6, 6).clone_owned());
        let a = forward_dynamics(&robot, q.as_slice(), v.as_slice(), &zero_u, &zero_td);
        let mut out = DVector::zeros(12);
        out.rows_mut(0, 6).copy_from(&v);
        out.rows_mut(6, 6).copy_from(&a);
        out
    };
    let mut x = DVector::from_vec(vec![
        0.05, -0.02, 1.0, 0.1, -0.2, 0.3, 0.1, 0.05, -0.1, 1.5, -0.8, 2.0,
    ]);
    let energy = |x: &DVector<f64>| kinetic_energy(&robot, &x.as_slice()[..6], &x.as_slice()[6..]);
    let initial = energy(&x);
    let dt = 1e-3;
    for _ in 0..1000 {
        let k1 = rhs(&x);
        let k2 = rhs(&(&x + &k1 * (dt / 2.0)));
        let k3 = rhs(&(&x + &k2 * (dt / 2.0)));
        let k4 = rhs(&(&x + &k3 * dt));
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
        assert!(
            x[4].cos().abs() > 0.1,
            "stay away from the Euler singularity"
        );
    }
    let drift = (energy(&x) - initial).abs() / initial;
    assert!(drift <= 1e-9, "relative energy drift {drift:e}");
    // The body really tumbled: the angles moved by much more than the tolerance.
    assert!((x[3] - 0.1).abs() + (x[5] - 0.3).abs() > 0.5);
}
