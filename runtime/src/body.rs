//! The rigid body on its cables, evaluated on fixed-size vectors without allocation: the
//! hot path of taut-sim's plant (five evaluations per 0.1 ms plant step) and the model of
//! the supervisor's plausibility checks in the real-time loop ([`crate::runner`]).
//!
//! It implements the same equations as the reference model (`taut_model::kinematics`,
//! `taut_model::dynamics`, controller-math.md) in their Newton–Euler form, which is
//! cheaper than the reference's Christoffel-symbol construction; the tests below check it
//! against the reference to round-off at random states of every robot in `robots/`.
//!
//! ```text
//! cable i:   ρ_i = R b_i,   l_i = a_i − p − ρ_i,   l_i = |l_i|,   r_i = l_i / l_i
//!            l̇_i = J_i q̇ = −r_i · (ṗ + ω × ρ_i),   ω = E(θ) θ̇
//! wrench:    F = Σ u_i r_i,   τ = Σ ρ_i × u_i r_i        (−Jᵀu = [F; Eᵀ τ])
//! body:      m p̈ = F − m g e_z − T_d,pos
//!            Eᵀ I_w E θ̈ = Eᵀ (τ − I_w Ė θ̇ − ω × I_w ω) − T_d,rot,   I_w = R I_b Rᵀ
//! ```
//!
//! The rotational line is eq. (5)'s `M θ̈ + C θ̇` with `M = Eᵀ I_w E` and
//! `C θ̇ = Eᵀ (I_w Ė θ̇ + ω × I_w ω)` (Euler's equations projected by Eᵀ, the same
//! Lagrangian equations the reference derives from the Christoffel symbols). Inactive
//! coordinates are held at zero: their rows and columns drop out, as in the reference.

use nalgebra::{Matrix3, Vector3};
use taut_model::robot::Robot;

/// The body's constant data, taken from a robot description once.
#[derive(Clone, Debug)]
pub struct Body {
    /// Full-pose index of each generalized coordinate.
    active: &'static [usize],
    /// The active angles (0: α, 1: β, 2: γ), the first `angle_count` entries.
    angles: [usize; 3],
    angle_count: usize,
    mass: f64,
    inertia: Matrix3<f64>,
    gravity: f64,
    anchors: Vec<Vector3<f64>>,
    attachments: Vec<Vector3<f64>>,
}

/// The cables' resultant on the body and the pose's frame at one state, from
/// [`Body::cables`]; what [`Body::acceleration`] needs.
#[derive(Clone, Copy, Debug, Default)]
pub struct CableWrench {
    /// `F = Σ u_i r_i` (N).
    force: Vector3<f64>,
    /// `τ = Σ ρ_i × u_i r_i` about the body origin, world frame (N·m).
    torque: Vector3<f64>,
    frame: Frame,
}

/// Rotation, Euler-rate matrix and angular velocity at one state.
#[derive(Clone, Copy, Debug, Default)]
struct Frame {
    rotation: Matrix3<f64>,
    euler_rate: Matrix3<f64>,
    /// The vector `Ė θ̇` (the time derivative of E applied to the angle rates).
    euler_rate_dot_times_rate: Vector3<f64>,
    /// World angular velocity `ω = E θ̇`.
    omega: Vector3<f64>,
}

/// Sines and cosines of the three Euler angles at one pose (inactive angles: 0 and 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trig {
    angles: [f64; 3],
    sin: [f64; 3],
    cos: [f64; 3],
}

impl Default for Trig {
    fn default() -> Self {
        Trig {
            angles: [0.0; 3],
            sin: [0.0; 3],
            cos: [1.0; 3],
        }
    }
}

/// Largest angle offset (rad) for which [`Body::trig_near`] uses the series.
const SERIES_OFFSET: f64 = 1e-3;

/// `(sin δ, cos δ)` by their Taylor series, for `|δ| ≤ SERIES_OFFSET`: the first omitted
/// terms, δ⁷/5040 and δ⁸/40320, are below 2·10⁻²⁵, far below an ulp of the result.
fn sin_cos_small(d: f64) -> (f64, f64) {
    let d2 = d * d;
    let sin = d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0));
    let cos = 1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0));
    (sin, cos)
}

impl Body {
    /// The body of `robot` (its mass, inertia, gravity, anchors and attachments).
    pub fn new(robot: &Robot) -> Self {
        let active = robot.dof.active();
        let mut angles = [0; 3];
        let mut angle_count = 0;
        for &c in active.iter().filter(|&&c| c >= 3) {
            angles[angle_count] = c - 3;
            angle_count += 1;
        }
        Body {
            active,
            angles,
            angle_count,
            mass: robot.mass,
            inertia: robot.inertia,
            gravity: robot.gravity,
            anchors: robot
                .cables
                .iter()
                .map(|c| Vector3::from(c.anchor))
                .collect(),
            attachments: robot
                .cables
                .iter()
                .map(|c| Vector3::from(c.attachment))
                .collect(),
        }
    }

    /// Full pose and pose rate from generalized coordinates and rates (inactive ones 0).
    fn full(&self, q: &[f64], qd: &[f64]) -> ([f64; 6], [f64; 6]) {
        let (mut x, mut xd) = ([0.0; 6], [0.0; 6]);
        for (k, &c) in self.active.iter().enumerate() {
            x[c] = q[k];
            xd[c] = qd[k];
        }
        (x, xd)
    }

    /// The angles' sines and cosines at `q` (one `sin_cos` per active angle).
    pub fn trig(&self, q: &[f64]) -> Trig {
        let mut t = Trig::default();
        for (k, &c) in self.active.iter().enumerate() {
            if c >= 3 {
                let a = c - 3;
                t.angles[a] = q[k];
                (t.sin[a], t.cos[a]) = q[k].sin_cos();
            }
        }
        t
    }

    /// [`Self::trig`] at `q` from `near`, computed at nearby angles (an RK4 stage near its
    /// step's start): `sin(θ₀ + δ) = sin θ₀ cos δ + cos θ₀ sin δ` with the series of δ, or
    /// `sin_cos` where an offset exceeds 10⁻³ rad. Equal to [`Self::trig`] within an ulp
    /// or two.
    pub fn trig_near(&self, q: &[f64], near: &Trig) -> Trig {
        let mut t = *near;
        for (k, &c) in self.active.iter().enumerate() {
            if c >= 3 {
                let a = c - 3;
                let d = q[k] - near.angles[a];
                t.angles[a] = q[k];
                (t.sin[a], t.cos[a]) = if d.abs() <= SERIES_OFFSET {
                    let (sd, cd) = sin_cos_small(d);
                    (
                        near.sin[a] * cd + near.cos[a] * sd,
                        near.cos[a] * cd - near.sin[a] * sd,
                    )
                } else {
                    q[k].sin_cos()
                };
            }
        }
        t
    }

    /// The cables at `(q, q̇)`, with `trig` the angles' trigonometry at `q`
    /// ([`Self::trig`], [`Self::trig_near`]): for each cable i, `tension(i, l_i, l̇_i)` gives its tension
    /// u_i (N) from its length and rate; returns their resultant on the body.
    pub fn cables(
        &self,
        q: &[f64],
        qd: &[f64],
        trig: &Trig,
        mut tension: impl FnMut(usize, f64, f64) -> f64,
    ) -> CableWrench {
        let (x, xd) = self.full(q, qd);
        let [sa, sb, sg] = trig.sin;
        let [ca, cb, cg] = trig.cos;
        // R = Rz(γ) Ry(β) Rx(α) (taut_model::pose::rotation), expanded.
        let rotation = Matrix3::new(
            cg * cb,
            cg * sb * sa - sg * ca,
            cg * sb * ca + sg * sa,
            sg * cb,
            sg * sb * sa + cg * ca,
            sg * sb * ca - cg * sa,
            -sb,
            cb * sa,
            cb * ca,
        );
        // E(θ) of eq. (9) and Ė θ̇ = (∂E/∂β β̇ + ∂E/∂γ γ̇) θ̇ (pose::euler_rate_matrix*).
        let euler_rate = Matrix3::new(cb * cg, -sg, 0.0, cb * sg, cg, 0.0, -sb, 0.0, 1.0);
        let rate = Vector3::new(xd[3], xd[4], xd[5]);
        let (bd, gd) = (xd[4], xd[5]);
        let e_dot = Matrix3::new(
            -sb * cg * bd - cb * sg * gd,
            -cg * gd,
            0.0,
            -sb * sg * bd + cb * cg * gd,
            -sg * gd,
            0.0,
            -cb * bd,
            0.0,
            0.0,
        );
        let omega = euler_rate * rate;
        let position = Vector3::new(x[0], x[1], x[2]);
        let p_dot = Vector3::new(xd[0], xd[1], xd[2]);
        let mut force = Vector3::zeros();
        let mut torque = Vector3::zeros();
        for (i, (anchor, attachment)) in self.anchors.iter().zip(&self.attachments).enumerate() {
            let lever = rotation * attachment;
            let vector = anchor - position - lever;
            let length = vector.norm();
            // One division for the three components.
            let unit = if length > 0.0 {
                vector * (1.0 / length)
            } else {
                Vector3::zeros()
            };
            let length_rate = -unit.dot(&(p_dot + omega.cross(&lever)));
            let pull = unit * tension(i, length, length_rate);
            force += pull;
            torque += lever.cross(&pull);
        }
        CableWrench {
            force,
            torque,
            frame: Frame {
                rotation,
                euler_rate,
                euler_rate_dot_times_rate: e_dot * rate,
                omega,
            },
        }
    }

    /// Adds to `wrench` (the cables' resultant at the state `q`, `qd`, from
    /// [`Self::cables`]) the forces `force(point, velocity)` (world frame, N) acting at the
    /// body-frame points `points` (m), each from the point's world position and velocity:
    /// a contact, say. The torque is taken about the body origin, as the cables'.
    pub fn add_point_forces(
        &self,
        q: &[f64],
        qd: &[f64],
        wrench: &mut CableWrench,
        points: &[Vector3<f64>],
        mut force: impl FnMut(Vector3<f64>, Vector3<f64>) -> Vector3<f64>,
    ) {
        let (x, xd) = self.full(q, qd);
        let position = Vector3::new(x[0], x[1], x[2]);
        let p_dot = Vector3::new(xd[0], xd[1], xd[2]);
        for b in points {
            let lever = wrench.frame.rotation * b;
            let velocity = p_dot + wrench.frame.omega.cross(&lever);
            let f = force(position + lever, velocity);
            wrench.force += f;
            wrench.torque += lever.cross(&f);
        }
    }

    /// Generalized acceleration `q̈` (n entries into `qdd`) from eq. (5) with the cables'
    /// resultant `wrench` (from [`Self::cables`] at the state) and the disturbance `T_d`
    /// (n entries). NaN only where the reference is singular too (`cos β = 0` with
    /// rotational coordinates).
    pub fn acceleration(&self, wrench: &CableWrench, disturbance: &[f64], qdd: &mut [f64]) {
        let f = &wrench.frame;
        let (force, torque) = (wrench.force, wrench.torque);
        // In the body frame: with A = Rᵀ E (so ω_b = Rᵀ ω = A θ̇), M_θθ = Eᵀ I_w E = Aᵀ I_b A
        // and Eᵀ (τ − I_w Ė θ̇ − ω × I_w ω) = Aᵀ (Rᵀ τ − I_b Rᵀ Ė θ̇ − ω_b × I_b ω_b).
        // Only the active angles' columns of A are needed.
        let rt = f.rotation.transpose();
        let omega_b = rt * f.omega;
        let bias_b = self.inertia * (rt * f.euler_rate_dot_times_rate)
            + omega_b.cross(&(self.inertia * omega_b));
        let rhs_b = rt * torque - bias_b;
        let mut full_rhs = [
            force.x,
            force.y,
            force.z - self.mass * self.gravity,
            0.0,
            0.0,
            0.0,
        ];
        let angles = &self.angles[..self.angle_count];
        let mut columns = [Vector3::zeros(); 3];
        let mut inertia_columns = [Vector3::zeros(); 3];
        for (slot, &a) in angles.iter().enumerate() {
            columns[slot] = rt * f.euler_rate.column(a);
            inertia_columns[slot] = self.inertia * columns[slot];
            full_rhs[3 + a] = columns[slot].dot(&rhs_b);
        }
        for (k, &c) in self.active.iter().enumerate() {
            full_rhs[c] -= disturbance[k];
        }
        let mut angular = [0.0; 3];
        match *angles {
            [] => {}
            [a] => angular[a] = full_rhs[3 + a] / columns[0].dot(&inertia_columns[0]),
            _ => {
                // The active block of Aᵀ I_b A (symmetric: I_b is), solved by Cholesky;
                // unused slots get an identity row and a zero right-hand side.
                let mut h = Matrix3::identity();
                let mut rhs = Vector3::zeros();
                for (s, &a) in angles.iter().enumerate() {
                    rhs[s] = full_rhs[3 + a];
                    for t in 0..angles.len() {
                        h[(s, t)] = columns[s].dot(&inertia_columns[t]);
                    }
                }
                let h = (h + h.transpose()) * 0.5;
                let x = match h.cholesky() {
                    Some(chol) => chol.solve(&rhs),
                    None => h.lu().solve(&rhs).unwrap_or(Vector3::repeat(f64::NAN)),
                };
                for (s, &a) in angles.iter().enumerate() {
                    angular[a] = x[s];
                }
            }
        }
        let full_qdd = [
            full_rhs[0] / self.mass,
            full_rhs[1] / self.mass,
            full_rhs[2] / self.mass,
            angular[0],
            angular[1],
            angular[2],
        ];
        for (k, &c) in self.active.iter().enumerate() {
            qdd[k] = full_qdd[c];
        }
    }

    /// What eq. (5) leaves unexplained with the cables' resultant `wrench` (from
    /// [`Self::cables`] at the state) and the generalized acceleration `qdd`: the
    /// disturbance `T_d = −Jᵀu − C q̇ − G − M q̈`, per active coordinate into `out` (N,
    /// N·m). The supervisor's load-cell plausibility check evaluates it with the measured
    /// tensions at the controller's estimate and the desired acceleration.
    pub fn residual(&self, wrench: &CableWrench, qdd: &[f64], out: &mut [f64]) {
        let f = &wrench.frame;
        let (force, torque) = (wrench.force, wrench.torque);
        // As in `acceleration`: the right-hand side Aᵀ (Rᵀ τ − bias) and M_θθ = Aᵀ I_b A.
        let rt = f.rotation.transpose();
        let omega_b = rt * f.omega;
        let bias_b = self.inertia * (rt * f.euler_rate_dot_times_rate)
            + omega_b.cross(&(self.inertia * omega_b));
        let rhs_b = rt * torque - bias_b;
        let mut full = [
            force.x,
            force.y,
            force.z - self.mass * self.gravity,
            0.0,
            0.0,
            0.0,
        ];
        let mut full_qdd = [0.0; 6];
        for (k, &c) in self.active.iter().enumerate() {
            full_qdd[c] = qdd.get(k).copied().unwrap_or(0.0);
        }
        for k in 0..3 {
            full[k] -= self.mass * full_qdd[k];
        }
        let angles = &self.angles[..self.angle_count];
        let mut columns = [Vector3::zeros(); 3];
        for (slot, &a) in angles.iter().enumerate() {
            columns[slot] = rt * f.euler_rate.column(a);
        }
        // A θ̈ over the active angles, then Aᵀ I_b (A θ̈) per angle.
        let mut a_qdd = Vector3::zeros();
        for (slot, &a) in angles.iter().enumerate() {
            a_qdd += columns[slot] * full_qdd[3 + a];
        }
        let inertia_a_qdd = self.inertia * a_qdd;
        for (slot, &a) in angles.iter().enumerate() {
            full[3 + a] = columns[slot].dot(&rhs_b) - columns[slot].dot(&inertia_a_qdd);
        }
        for (k, &c) in self.active.iter().enumerate() {
            if let Some(o) = out.get_mut(k) {
                *o = full[c];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DVector;
    use std::path::Path;
    use taut_model::dynamics::forward_dynamics;
    use taut_model::kinematics::{jacobian, lengths};

    fn robots() -> Vec<Robot> {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../robots");
        let mut paths: Vec<_> = std::fs::read_dir(&dir)
            .expect("robots/")
            .map(|e| e.expect("entry").path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect();
        paths.sort();
        let robots: Vec<Robot> = paths
            .iter()
            .map(|p| taut_model::load(p).expect("robot loads"))
            .collect();
        assert!(
            robots.len() >= 2,
            "robots/ holds the paper's two configurations"
        );
        robots
    }

    /// Deterministic pseudo-random numbers in [−1, 1).
    fn sequence(seed: u64) -> impl FnMut() -> f64 {
        let mut s = seed;
        move || {
            s = s
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (s >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
    }

    #[test]
    fn matches_the_reference_model_at_random_states() {
        for robot in robots() {
            let (n, m) = (robot.n(), robot.m());
            let body = Body::new(&robot);
            let (mut l, mut ld) = (vec![0.0; m], vec![0.0; m]);
            let mut rnd = sequence(7);
            let home = robot.home_coordinates();
            let mut worst = [0.0f64; 4];
            for _ in 0..200 {
                let q: Vec<f64> = home.iter().map(|h| h + 0.05 * rnd()).collect();
                let qd: Vec<f64> = (0..n).map(|_| 0.8 * rnd()).collect();
                let u: Vec<f64> = (0..m).map(|_| 60.0 + 50.0 * rnd()).collect();
                let td: Vec<f64> = (0..n).map(|_| 3.0 * rnd()).collect();
                let wrench = body.cables(&q, &qd, &body.trig(&q), |i, length, rate| {
                    l[i] = length;
                    ld[i] = rate;
                    u[i]
                });
                let mut qdd = vec![0.0; n];
                body.acceleration(&wrench, &td, &mut qdd);
                // The residual at that acceleration is the disturbance that caused it.
                let mut r = vec![0.0; n];
                body.residual(&wrench, &qdd, &mut r);
                for k in 0..n {
                    worst[3] = worst[3].max((r[k] - td[k]).abs() / (1.0 + u[0]));
                }

                let l_ref = lengths(&robot, &q);
                let ld_ref = jacobian(&robot, &q) * DVector::from_column_slice(&qd);
                let qdd_ref = forward_dynamics(&robot, &q, &qd, &u, &td);
                for i in 0..m {
                    worst[0] = worst[0].max((l[i] - l_ref[i]).abs());
                    worst[1] = worst[1].max((ld[i] - ld_ref[i]).abs());
                }
                for k in 0..n {
                    let scale = 1.0 + qdd_ref[k].abs();
                    worst[2] = worst[2].max((qdd[k] - qdd_ref[k]).abs() / scale);
                }
            }
            assert!(
                worst[0] < 1e-12,
                "{}: lengths differ by {}",
                robot.name,
                worst[0]
            );
            assert!(
                worst[1] < 1e-12,
                "{}: rates differ by {}",
                robot.name,
                worst[1]
            );
            assert!(
                worst[2] < 1e-9,
                "{}: q̈ differs by {} (relative)",
                robot.name,
                worst[2]
            );
            assert!(
                worst[3] < 1e-9,
                "{}: the residual at the model's q̈ differs from T_d by {} (relative)",
                robot.name,
                worst[3]
            );
        }
    }

    #[test]
    fn trigonometry_near_a_pose_equals_the_direct_one() {
        let robots = robots();
        let robot = robots.iter().find(|r| r.n() == 6).expect("a spatial robot");
        let body = Body::new(robot);
        let mut rnd = sequence(3);
        let mut worst = 0.0f64;
        for _ in 0..2000 {
            let q0: Vec<f64> = (0..6).map(|_| 1.5 * rnd()).collect();
            // Offsets from 10⁻⁹ to 10⁻² rad: the series below 10⁻³, sin_cos above.
            let scale = 10f64.powf(-9.0 + 7.0 * (0.5 + 0.5 * rnd()));
            let q: Vec<f64> = q0.iter().map(|a| a + scale * rnd()).collect();
            let near = body.trig_near(&q, &body.trig(&q0));
            let direct = body.trig(&q);
            assert_eq!(near.angles, direct.angles);
            for a in 0..3 {
                worst = worst
                    .max((near.sin[a] - direct.sin[a]).abs())
                    .max((near.cos[a] - direct.cos[a]).abs());
            }
        }
        assert!(worst < 1e-15, "sin/cos differ by {worst}");
    }
}
