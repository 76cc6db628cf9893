//! Cable kinematics and statics with the anchors as variables, and their derivatives.
//!
//! The same model as `taut_model::kinematics` (cable i from the body to its anchor,
//! `l_i = a_i − p − R b_i`, `R = Rz(γ)·Ry(β)·Rx(α)`), but with the anchor positions passed
//! in, so that the estimator can differentiate with respect to them too.

use taut_model::Robot;

/// The rotation `R = Rz(γ)·Ry(β)·Rx(α)` and its partial derivatives with respect to α,
/// β and γ, row-major, in closed form (the hot path of the estimator).
fn rotation_and_partials(alpha: f64, beta: f64, gamma: f64) -> ([[f64; 3]; 3], [[[f64; 3]; 3]; 3]) {
    let (sa, ca) = alpha.sin_cos();
    let (sb, cb) = beta.sin_cos();
    let (sg, cg) = gamma.sin_cos();
    let r = [
        [cg * cb, cg * sb * sa - sg * ca, cg * sb * ca + sg * sa],
        [sg * cb, sg * sb * sa + cg * ca, sg * sb * ca - cg * sa],
        [-sb, cb * sa, cb * ca],
    ];
    let da = [
        [0.0, cg * sb * ca + sg * sa, -cg * sb * sa + sg * ca],
        [0.0, sg * sb * ca - cg * sa, -sg * sb * sa - cg * ca],
        [0.0, cb * ca, -cb * sa],
    ];
    let db = [
        [-cg * sb, cg * cb * sa, cg * cb * ca],
        [-sg * sb, sg * cb * sa, sg * cb * ca],
        [-cb, -sb * sa, -sb * ca],
    ];
    let dg = [
        [-sg * cb, -sg * sb * sa - cg * ca, -sg * sb * ca + cg * sa],
        [cg * cb, cg * sb * sa - sg * ca, cg * sb * ca + sg * sa],
        [0.0, 0.0, 0.0],
    ];
    (r, [da, db, dg])
}

fn apply(m: &[[f64; 3]; 3], v: &[f64; 3]) -> [f64; 3] {
    [
        m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
        m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
        m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
    ]
}

/// The robot's geometry as the estimator sees it: attachments, mass and coordinates from
/// the description, anchors as variables.
#[derive(Clone, Debug)]
pub struct Geometry {
    /// Active pose coordinates (indices into `(x, y, z, α, β, γ)`).
    pub active: Vec<usize>,
    /// Attachment points, body frame (m).
    pub attachments: Vec<[f64; 3]>,
    /// Body weight `m g` (N).
    pub weight: f64,
}

/// Lengths of every cable and their gradients at one pose.
#[derive(Clone, Debug, Default)]
pub struct CableKinematics {
    /// Span `l_i` (m).
    pub length: Vec<f64>,
    /// Unit vector from the body towards the anchor, world frame: `∂l_i/∂a_i`.
    pub unit: Vec<[f64; 3]>,
    /// `∂l_i/∂q`, n per cable (row-major, m × n): row i of J.
    pub jacobian: Vec<f64>,
}

impl Geometry {
    /// The geometry of `robot`.
    pub fn of(robot: &Robot) -> Self {
        Geometry {
            active: robot.dof.active().to_vec(),
            attachments: robot.cables.iter().map(|c| c.attachment).collect(),
            weight: robot.mass * robot.gravity,
        }
    }

    /// Number of generalized coordinates n.
    pub fn n(&self) -> usize {
        self.active.len()
    }

    /// Number of cables m.
    pub fn m(&self) -> usize {
        self.attachments.len()
    }

    /// The full pose of generalized coordinates `q`.
    pub fn pose(&self, q: &[f64]) -> [f64; 6] {
        let mut p = [0.0; 6];
        for (&k, &v) in self.active.iter().zip(q) {
            p[k] = v;
        }
        p
    }

    /// Lengths, unit vectors and J at coordinates `q` with anchors `anchors`, into `out`.
    pub fn kinematics(&self, q: &[f64], anchors: &[[f64; 3]], out: &mut CableKinematics) {
        let (n, m) = (self.n(), self.m());
        let p = self.pose(q);
        let (r, dr) = rotation_and_partials(p[3], p[4], p[5]);
        out.length.resize(m, 0.0);
        out.unit.resize(m, [0.0; 3]);
        out.jacobian.resize(m * n, 0.0);
        for i in 0..m {
            let rb = apply(&r, &self.attachments[i]);
            let v = [
                anchors[i][0] - p[0] - rb[0],
                anchors[i][1] - p[1] - rb[1],
                anchors[i][2] - p[2] - rb[2],
            ];
            let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt().max(1e-12);
            let u = [v[0] / l, v[1] / l, v[2] / l];
            out.length[i] = l;
            out.unit[i] = u;
            for (c, &k) in self.active.iter().enumerate() {
                out.jacobian[i * n + c] = if k < 3 {
                    -u[k]
                } else {
                    let d = apply(&dr[k - 3], &self.attachments[i]);
                    -(u[0] * d[0] + u[1] * d[1] + u[2] * d[2])
                };
            }
        }
    }

    /// The static residual `Jᵀu + G` at `q` (n entries; zero in equilibrium: eq. 5 at
    /// rest, `G = m g` on z), with cable forces `forces`.
    pub fn statics(&self, q: &[f64], anchors: &[[f64; 3]], forces: &[f64], out: &mut [f64]) {
        let mut k = CableKinematics::default();
        self.kinematics(q, anchors, &mut k);
        let n = self.n();
        for (c, o) in out.iter_mut().enumerate().take(n) {
            let mut s = if self.active[c] == 2 {
                self.weight
            } else {
                0.0
            };
            for (i, &u) in forces.iter().enumerate() {
                s += u * k.jacobian[i * n + c];
            }
            *o = s;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot() -> Robot {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../robots/spatial-cube8.toml");
        taut_model::load(&path).expect("robot")
    }

    #[test]
    fn lengths_and_jacobian_match_the_reference_model() {
        let r = robot();
        let g = Geometry::of(&r);
        let anchors: Vec<[f64; 3]> = r.cables.iter().map(|c| c.anchor).collect();
        let q = [0.05, -0.03, 1.02, 0.05, -0.04, 0.08];
        let mut k = CableKinematics::default();
        g.kinematics(&q, &anchors, &mut k);
        let l = taut_model::kinematics::lengths(&r, &q);
        let j = taut_model::kinematics::jacobian(&r, &q);
        for i in 0..r.m() {
            assert!((k.length[i] - l[i]).abs() < 1e-12);
            for c in 0..6 {
                assert!(
                    (k.jacobian[i * 6 + c] - j[(i, c)]).abs() < 1e-9,
                    "J[{i},{c}]"
                );
            }
        }
    }

    #[test]
    fn statics_vanish_at_the_reference_static_solution() {
        let r = robot();
        let g = Geometry::of(&r);
        let anchors: Vec<[f64; 3]> = r.cables.iter().map(|c| c.anchor).collect();
        let q = r.home_coordinates();
        let j = taut_model::kinematics::jacobian(&r, &q);
        let w = taut_model::dynamics::static_wrench(&r, &q);
        let sol = taut_model::redistribution::redistribute(
            &j,
            &w,
            r.limits,
            &taut_model::redistribution::QpSettings::default(),
        );
        let mut s = vec![0.0; 6];
        g.statics(&q, &anchors, sol.forces.as_slice(), &mut s);
        assert!(s.iter().all(|v| v.abs() < 1e-6), "{s:?}");
    }
}
