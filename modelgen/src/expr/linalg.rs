//! Symbolic 3-vectors and 3×3 matrices over a [`Graph`], and the Euler-angle kinematics
//! of controller-math.md: `R = Rz(γ)·Ry(β)·Rx(α)` and the rate matrix `E(θ)` with
//! `ω = E(θ)·θ̇`.
//!
//! Every function builds through the simplifying constructors, so constant-zero angles
//! fold away: with α = γ = 0 (constants) [`rotation_zyx`] is exactly the planar rotation
//! about y, `[[cβ, 0, sβ], [0, 1, 0], [−sβ, 0, cβ]]`.

use super::{Expr, Graph};

/// A symbolic column 3-vector.
pub type Vec3 = [Expr; 3];
/// A symbolic 3×3 matrix, row-major (`m[row][col]`).
pub type Mat3 = [[Expr; 3]; 3];

/// The constant vector `v`.
pub fn vconst(g: &mut Graph, v: [f64; 3]) -> Vec3 {
    v.map(|x| g.constant(x))
}

/// `a + b`.
pub fn vadd(g: &mut Graph, a: Vec3, b: Vec3) -> Vec3 {
    [g.add(a[0], b[0]), g.add(a[1], b[1]), g.add(a[2], b[2])]
}

/// `a − b`.
pub fn vsub(g: &mut Graph, a: Vec3, b: Vec3) -> Vec3 {
    [g.sub(a[0], b[0]), g.sub(a[1], b[1]), g.sub(a[2], b[2])]
}

/// `−a`.
pub fn vneg(g: &mut Graph, a: Vec3) -> Vec3 {
    a.map(|x| g.neg(x))
}

/// `s·a`.
pub fn vscale(g: &mut Graph, s: Expr, a: Vec3) -> Vec3 {
    a.map(|x| g.mul(s, x))
}

/// `a / s` (each component divided by `s`).
pub fn vdiv(g: &mut Graph, a: Vec3, s: Expr) -> Vec3 {
    a.map(|x| g.div(x, s))
}

/// `a · b = a₀b₀ + a₁b₁ + a₂b₂`.
pub fn dot(g: &mut Graph, a: Vec3, b: Vec3) -> Expr {
    let t = [g.mul(a[0], b[0]), g.mul(a[1], b[1]), g.mul(a[2], b[2])];
    g.sum(&t)
}

/// `|a|² = a · a`.
pub fn norm_squared(g: &mut Graph, a: Vec3) -> Expr {
    dot(g, a, a)
}

/// `|a| = √(a · a)`.
pub fn norm(g: &mut Graph, a: Vec3) -> Expr {
    let s = norm_squared(g, a);
    g.sqrt(s)
}

/// `a × b`.
pub fn cross(g: &mut Graph, a: Vec3, b: Vec3) -> Vec3 {
    let mut c = |i: usize, j: usize| {
        let p = g.mul(a[i], b[j]);
        let q = g.mul(a[j], b[i]);
        g.sub(p, q)
    };
    [c(1, 2), c(2, 0), c(0, 1)]
}

/// The matrix with constant entries `m`.
pub fn mconst(g: &mut Graph, m: [[f64; 3]; 3]) -> Mat3 {
    m.map(|row| row.map(|x| g.constant(x)))
}

/// The 3×3 identity.
pub fn identity(g: &mut Graph) -> Mat3 {
    mconst(g, [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
}

/// `Mᵀ`.
pub fn transpose(m: Mat3) -> Mat3 {
    [
        [m[0][0], m[1][0], m[2][0]],
        [m[0][1], m[1][1], m[2][1]],
        [m[0][2], m[1][2], m[2][2]],
    ]
}

/// `A + B`.
pub fn madd(g: &mut Graph, a: Mat3, b: Mat3) -> Mat3 {
    [0, 1, 2].map(|i| vadd(g, a[i], b[i]))
}

/// `s·M`.
pub fn mscale(g: &mut Graph, s: Expr, m: Mat3) -> Mat3 {
    m.map(|row| vscale(g, s, row))
}

/// `M·v`.
pub fn mat_vec(g: &mut Graph, m: Mat3, v: Vec3) -> Vec3 {
    m.map(|row| dot(g, row, v))
}

/// `vᵀ·M` (the row vector `Mᵀ·v`).
pub fn vec_mat(g: &mut Graph, v: Vec3, m: Mat3) -> Vec3 {
    mat_vec(g, transpose(m), v)
}

/// `A·B`.
pub fn mat_mul(g: &mut Graph, a: Mat3, b: Mat3) -> Mat3 {
    let bt = transpose(b);
    a.map(|row| bt.map(|col| dot(g, row, col)))
}

/// Rotation about x by `alpha`: `[[1, 0, 0], [0, cα, −sα], [0, sα, cα]]`.
pub fn rot_x(g: &mut Graph, alpha: Expr) -> Mat3 {
    let (c, s) = (g.cos(alpha), g.sin(alpha));
    let (zero, one, ns) = (g.zero(), g.one(), g.neg(s));
    [[one, zero, zero], [zero, c, ns], [zero, s, c]]
}

/// Rotation about y by `beta`: `[[cβ, 0, sβ], [0, 1, 0], [−sβ, 0, cβ]]`.
pub fn rot_y(g: &mut Graph, beta: Expr) -> Mat3 {
    let (c, s) = (g.cos(beta), g.sin(beta));
    let (zero, one, ns) = (g.zero(), g.one(), g.neg(s));
    [[c, zero, s], [zero, one, zero], [ns, zero, c]]
}

/// Rotation about z by `gamma`: `[[cγ, −sγ, 0], [sγ, cγ, 0], [0, 0, 1]]`.
pub fn rot_z(g: &mut Graph, gamma: Expr) -> Mat3 {
    let (c, s) = (g.cos(gamma), g.sin(gamma));
    let (zero, one, ns) = (g.zero(), g.one(), g.neg(s));
    [[c, ns, zero], [s, c, zero], [zero, zero, one]]
}

/// `R = Rz(γ)·Ry(β)·Rx(α)` (roll α about x, pitch β about y, yaw γ about z).
pub fn rotation_zyx(g: &mut Graph, alpha: Expr, beta: Expr, gamma: Expr) -> Mat3 {
    let rz = rot_z(g, gamma);
    let ry = rot_y(g, beta);
    let rx = rot_x(g, alpha);
    let zy = mat_mul(g, rz, ry);
    mat_mul(g, zy, rx)
}

/// The Euler-rate matrix `E(θ) = [[cβcγ, −sγ, 0], [cβsγ, cγ, 0], [−sβ, 0, 1]]` with
/// `ω = E·θ̇` for `θ = (α, β, γ)` (it does not depend on α).
pub fn euler_rate(g: &mut Graph, beta: Expr, gamma: Expr) -> Mat3 {
    let (cb, sb) = (g.cos(beta), g.sin(beta));
    let (cg, sg) = (g.cos(gamma), g.sin(gamma));
    let (zero, one) = (g.zero(), g.one());
    let (nsg, nsb) = (g.neg(sg), g.neg(sb));
    let (cbcg, cbsg) = (g.mul(cb, cg), g.mul(cb, sg));
    [[cbcg, nsg, zero], [cbsg, cg, zero], [nsb, zero, one]]
}

/// `∂v/∂var` componentwise.
pub fn vdiff(g: &mut Graph, v: Vec3, var: Expr) -> Vec3 {
    v.map(|x| g.diff(x, var))
}
