//! The controller's straight-line parts (controller-math.md): the extended-state observer
//! (eqs. 13–14), tracking law B (integral, chattering-free, eqs. 23–33), tracking law A
//! (nonsingular fast terminal sliding mode, eqs. 17–18), the drive layer (speed command
//! plus force PI) and the desired cable rates.
//!
//! Each is a [`Function`] over the robot's symbolic model, so the Rust and the Structured
//! Text emitters print the same operations. Gains, limits and the period are arguments
//! (runtime parameters); geometry, mass and inertia are baked in.
//!
//! Choices this module makes, where the paper is silent or its equations are garbled:
//! - **Discretisation of law B.** `ū̇ = c − a·ū` with `a = ᾱ + Λ₂` is stiff
//!   (ᾱ = 15000 s⁻¹: explicit Euler at 1 ms has the factor 1 − 15 and diverges). The
//!   update is backward Euler on the linear part, `ū⁺ = (ū + T c) / (1 + T a)`: its pole
//!   `1/(1 + T a)` lies in (0, 1) for every `a ≥ 0` and `T > 0`, so the discrete law is
//!   stable for any gains, and it tends to the algebraic solution `c/a` as `T a → ∞`.
//!   `c` (the sign term, the Λ₁ damping, the jerk and `f`) is held over the step.
//! - **Observer.** Explicit Euler: the error dynamics per axis have the characteristic
//!   polynomial `λ² + β₁ λ + β₂`; with the paper's β₁ = 10, β₂ = 150 and T = 1 ms,
//!   `|1 + T λ| = 0.995 < 1`. The observer sees the forces commanded in the previous cycle
//!   (`u_prev`), as the paper's Fig. 5 wires it.
//! - **Units of the sliding surfaces.** `e`, `ė`, `ë`, `ū` enter the laws scaled by
//!   `1/unit` for lengths (`unit` = metres per sliding unit, 1e-3 for the paper's mm) and
//!   unscaled for angles; the wrench is converted back to SI.
//! - **Fractional powers.** `|v|^γ = exp(γ ln |v|)` for `|v| > 10⁻³⁰⁰`, else 0, so γ stays
//!   a runtime parameter and no `powf` appears; `sig^γ(v) = sign(v)·|v|^γ`.
//! - **Law A's K₁, K₂, ρ** are arguments; the descriptions give documented defaults.
//! - **Start-up.** With `init > 0` (the first cycle after a reset) law B starts from the
//!   acceleration that keeps the body on the trajectory, `ū = ẍ_d − f`, instead of 0.
//! - **Every division is guarded**: denominators are clamped away from zero, so no finite
//!   input gives NaN or ∞.
//! - **Observer input** (`observer_measured`): the paper's Fig. 5 feeds the observer the
//!   forces commanded in the last cycle; the drives realise them with the force loop's lag
//!   (≈ 20 ms), so the observer then reads the force-tracking error as a disturbance. The
//!   load cells of this cycle are the forces that acted over the last period. Measured in
//!   closed loop (law C, the 16 scenarios): the load cells give smaller push deviations
//!   (config1-circle-s4 13.3 vs 15.0 mm) and keep configuration 2 up with u_min = 0
//!   (config2-circle-s2 Z max 9 vs 126 mm with a 5 N floor), so the robust mode uses them;
//!   the paper mode keeps the commanded forces, as printed.
//! - **Slack floor in the redistribution** (the generated `Controller::force_limits`, and
//!   `FB_Controller`): the drive layer raises any set-point below the slack floor to the
//!   floor, so the redistribution plans with `[max(u_min, floor), u_max]` and the other
//!   cables carry the difference; otherwise the floor's extra tension is an unplanned
//!   wrench error. Measured: with u_min = 0 (scenario 2, robust mode) the error 3 s after
//!   the push fell from 2.7–3.0 mm to 0.27–0.55 mm and Z max from 3.7–4.4 mm to ≈ 0.5 mm.
//!   The paper mode's floor is 0, so its limits are the paper's.
//!
//! # Law C (the robust mode)
//!
//! Law B with the paper's gains regulates ė, not e (controller-math.md): nothing brings the
//! body back after a push, and its compliance is not a parameter. Law C makes compliance a
//! designed quantity. The observer's estimate F̂ = M z₂ = −T̂_d of the external generalized
//! force drives, per coordinate k, the compliance
//!
//! ```text
//! m_k δ̈ + d_k δ̇ + K_k δ = F̂_k,     m_k = M_kk(q),  d_k = 2 ζ_k √(K_k m_k)
//! ```
//!
//! and the body tracks the compliant reference `x_c = x_d + δ` with the observed
//! disturbance cancelled: `ẍ_cmd = ẍ_d + δ̈ − 2ω(ẋ − ẋ_c) − ω²(x − x_c)`,
//! `w = M(ẍ_cmd − z₂) + C ẋ + G`. Under a constant push F the observer converges to
//! F̂ = F, δ to F/K and x to x_c: the static deviation is F/K, whatever ω; when the push
//! ends F̂ → 0, δ → 0 and the body returns. No sign function: chattering-free.
//!
//! **Tare.** The observer cannot tell a push from a wrong model: a mass, inertia or EA
//! error shows in F̂ as an external force, and the compliance would yield to it by F/K (a
//! 10 % mass error on the paper's robot is a 7.7 N "push": 3.8 mm of sag at the default
//! 2 N/mm). So law C takes the tare F̂₀: during the first `taut_core::control::TARE_TIME`
//! (0.5 s) after a reset — the body at rest — F̂₀ follows F̂ (`taring > 0`), then it stays,
//! and the compliance moves with `F̂ − F̂₀`; the wrench still cancels all of F̂, so the
//! tracking keeps the model error out. A push already on the body at a reset is tared away
//! with it (reset with the body at rest and free). Measured (config1-circle-s1,
//! `mass_scale = 1.1`): Z RMSE 3.84 mm without, 0.24 mm with the tare; the robustness sweep's
//! scenario-1 Z p95 fell from 5.3 / 6.1 to 2.7 / 3.9 mm (scenarios/README.md).
//!
//! **Discretisation.** The compliance is stepped by backward Euler,
//! `δ̇⁺ = (m δ̇ + T(F̂ − K δ)) / (m + T d + T² K)`, `δ⁺ = δ + T δ̇⁺` — that is
//! `m(δ̇⁺ − δ̇)/T = F̂ − d δ̇⁺ − K δ⁺`, backward Euler on `(δ, δ̇)`. Its transition matrix
//! `(I − T A_c)⁻¹` has the eigenvalues `1/(1 − T λ)` for the continuous poles λ of
//! `m λ² + d λ + K = 0`, and Re λ < 0 for K > 0, d ≥ 0 gives `|1 − T λ| > 1`: the discrete
//! compliance is stable for every T > 0, K > 0, ζ ≥ 0 and m > 0, not only in the documented
//! range (K = 0.5–10 N/mm), and it never amplifies (no overshoot beyond the continuous
//! system's for ζ ≥ 1). The tracking loop acts through the force loop of
//! the drives, a lag of ≈ 20 ms the controller cannot see; its bandwidth ω is kept below
//! that (defaults, `taut_model::description::tracking_bandwidth`: for lengths
//! `max(10, √(K/m))` rad/s, at most 40, so that the tracking loop is at least as stiff as
//! the compliance, `m ω² ≥ K` — 16 rad/s for the default K; 3 rad/s for angles, whose
//! moment authority is small on robots whose cables pass near the centre of mass). Measured: K from 0.5 to
//! 10 N/mm gives the static deviation F/K within 0.5 % (sim/tests/robust_mode.rs).

// Per-coordinate algebra reads best with explicit indices.
#![allow(clippy::needless_range_loop)]

use crate::codegen::{Function, Param, Shape};
use crate::expr::{Expr, Graph};
use crate::ir::{IrError, Program};
use crate::symbolic::{SymbolicModel, cholesky_solve};
use taut_model::Robot;

/// Magnitudes below this count as zero in `|v|^γ` (and keep `ln` finite).
const POW_FLOOR: f64 = 1e-300;
/// Smallest denominator any division of the controller uses.
const MIN_DENOMINATOR: f64 = 1e-12;

/// Symbolic arguments of one function, with their [`Param`]s, in order.
struct Args<'g> {
    graph: &'g mut Graph,
    params: Vec<Param>,
    vars: Vec<Expr>,
}

impl<'g> Args<'g> {
    fn new(graph: &'g mut Graph) -> Self {
        Args {
            graph,
            params: Vec::new(),
            vars: Vec::new(),
        }
    }

    /// Declares an argument; its scalars are graph variables named by element name.
    fn arg(&mut self, name: &str, shape: Shape, doc: &str) -> Vec<Expr> {
        let p = Param::new(name, shape, doc);
        let vars: Vec<Expr> = p
            .element_names()
            .iter()
            .map(|e| self.graph.var(e))
            .collect();
        self.vars.extend(&vars);
        self.params.push(p);
        vars
    }

    /// Re-uses the model's variables for an argument named like them (`q`, `qd`).
    fn existing(&mut self, name: &str, vars: &[Expr], doc: &str) {
        self.params
            .push(Param::new(name, Shape::Vector(vars.len()), doc));
        self.vars.extend(vars);
    }
}

fn function(
    graph: &Graph,
    name: &str,
    doc: &[&str],
    args: (Vec<Param>, Vec<Expr>),
    results: Vec<(Param, Vec<Expr>)>,
) -> Result<Function, IrError> {
    let outputs: Vec<(String, Expr)> = results
        .iter()
        .flat_map(|(p, es)| p.element_names().into_iter().zip(es.iter().copied()))
        .collect();
    let program = Program::schedule(graph, &args.1, &outputs)?;
    Ok(Function {
        name: name.into(),
        doc: doc.iter().map(|s| s.to_string()).collect(),
        args: args.0,
        results: results.into_iter().map(|(p, _)| p).collect(),
        program,
    })
}

/// `|v|^γ` for a symbolic exponent (0 at v = 0).
fn abs_pow(g: &mut Graph, v: Expr, gamma: Expr) -> Expr {
    let a = g.abs(v);
    let floor = g.constant(POW_FLOOR);
    let safe = g.max(a, floor);
    let l = g.ln(safe);
    let gl = g.mul(gamma, l);
    let p = g.exp(gl);
    let above = g.sub(a, floor);
    let zero = g.zero();
    g.select(above, p, zero)
}

/// `sig^γ(v) = sign(v)·|v|^γ`.
fn sig(g: &mut Graph, v: Expr, gamma: Expr) -> Expr {
    let s = g.sign(v);
    let p = abs_pow(g, v, gamma);
    g.mul(s, p)
}

/// `x / max(d, MIN_DENOMINATOR)` for a denominator known to be meant positive.
fn guarded_div(g: &mut Graph, x: Expr, d: Expr) -> Expr {
    let floor = g.constant(MIN_DENOMINATOR);
    let safe = g.max(d, floor);
    g.div(x, safe)
}

fn mat_vec(g: &mut Graph, m: &[Vec<Expr>], v: &[Expr]) -> Vec<Expr> {
    m.iter()
        .map(|row| {
            let terms: Vec<Expr> = row.iter().zip(v).map(|(&a, &b)| g.mul(a, b)).collect();
            g.sum(&terms)
        })
        .collect()
}

/// `M⁻¹ v` by the unrolled Cholesky factorisation of M.
fn solve_mass(g: &mut Graph, mass: &[Vec<Expr>], v: &[Expr]) -> Vec<Expr> {
    let floor = g.constant(crate::symbolic::MIN_PIVOT);
    cholesky_solve(g, mass, v, floor)
}

/// The observer's inputs (symbolic arguments of a law function).
struct ObserverIn<'a> {
    xd_d: &'a [Expr],
    xd_dd: &'a [Expr],
    z1: &'a [Expr],
    z2: &'a [Expr],
    u_prev: &'a [Expr],
    u_meas: &'a [Expr],
    observer_measured: Expr,
    beta1: &'a [Expr],
    beta2: &'a [Expr],
    period: Expr,
}

/// The observer's state after the step, and `C ẋ` (which the laws reuse).
struct Observed {
    z1: Vec<Expr>,
    z2: Vec<Expr>,
    c_qd: Vec<Expr>,
}

/// One explicit-Euler step of the extended-state observer (eq. 14).
fn observer(model: &mut SymbolicModel, o: &ObserverIn<'_>) -> Observed {
    let n = model.q.len();
    let g = &mut model.graph;
    // a = M⁻¹(−Jᵀu − C ẋ − G) with the forces of the last cycle: the commanded ones (the
    // paper's Fig. 5) or the load cells' (`observer_measured > 0`).
    let u_obs: Vec<Expr> = o
        .u_meas
        .iter()
        .zip(o.u_prev)
        .map(|(&measured, &commanded)| g.select(o.observer_measured, measured, commanded))
        .collect();
    let jt_u: Vec<Expr> = (0..n)
        .map(|k| {
            let terms: Vec<Expr> = model
                .jacobian
                .iter()
                .zip(&u_obs)
                .map(|(row, &u)| g.mul(row[k], u))
                .collect();
            g.sum(&terms)
        })
        .collect();
    let c_qd = mat_vec(g, &model.coriolis, &model.qd);
    let rigid: Vec<Expr> = (0..n)
        .map(|k| {
            let s = g.add(jt_u[k], c_qd[k]);
            let s = g.add(s, model.gravity[k]);
            g.neg(s)
        })
        .collect();
    let accel = solve_mass(g, &model.mass, &rigid);
    let mut z1 = Vec::with_capacity(n);
    let mut z2 = Vec::with_capacity(n);
    for k in 0..n {
        let edk = g.sub(model.qd[k], o.xd_d[k]);
        let innovation = g.sub(o.z1[k], edk);
        // ż₁ = z₂ + a − ẍ_d − β₁ (z₁ − ė), ż₂ = −β₂ (z₁ − ė); explicit Euler.
        let b1 = g.mul(o.beta1[k], innovation);
        let dz1 = g.add(o.z2[k], accel[k]);
        let dz1 = g.sub(dz1, o.xd_dd[k]);
        let dz1 = g.sub(dz1, b1);
        let b2 = g.mul(o.beta2[k], innovation);
        let dz2 = g.neg(b2);
        let step1 = g.mul(o.period, dz1);
        let step2 = g.mul(o.period, dz2);
        z1.push(g.add(o.z1[k], step1));
        z2.push(g.add(o.z2[k], step2));
    }
    Observed { z1, z2, c_qd }
}

/// The quantities both laws share: errors, the observer update, f.
struct Common {
    /// Scaled position error σ∘e.
    e: Vec<Expr>,
    /// Scaled velocity error σ∘ė.
    ed: Vec<Expr>,
    /// Scaled ẍ_d and x⃛_d.
    xdd: Vec<Expr>,
    xddd: Vec<Expr>,
    /// Scaled f = M⁻¹(−Cẋ − G − T̂_d).
    f: Vec<Expr>,
    /// Observer state after the update.
    z1: Vec<Expr>,
    z2: Vec<Expr>,
    /// T̂_d = −M z₂ (SI).
    disturbance: Vec<Expr>,
    /// σ per coordinate (1/unit for lengths, 1 for angles) and its inverse.
    sigma: Vec<Expr>,
    inv_sigma: Vec<Expr>,
}

fn common(model: &mut SymbolicModel, robot: &Robot, a: &ArgsBuf) -> Common {
    let n = robot.n();
    let g = &mut model.graph;
    let one = g.one();
    let floor = g.constant(MIN_DENOMINATOR);
    let unit = g.max(a.unit, floor);
    let inv_unit = g.div(one, unit);
    let sigma: Vec<Expr> = (0..n)
        .map(|k| if robot.dof.is_angle(k) { one } else { inv_unit })
        .collect();
    let inv_sigma: Vec<Expr> = (0..n)
        .map(|k| if robot.dof.is_angle(k) { one } else { unit })
        .collect();

    let observed = observer(
        model,
        &ObserverIn {
            xd_d: &a.xd_d,
            xd_dd: &a.xd_dd,
            z1: &a.z1,
            z2: &a.z2,
            u_prev: &a.u_prev,
            u_meas: &a.u_meas,
            observer_measured: a.observer_measured,
            beta1: &a.beta1,
            beta2: &a.beta2,
            period: a.period,
        },
    );
    let (z1, z2, c_qd) = (observed.z1, observed.z2, observed.c_qd);
    let g = &mut model.graph;
    let mut e = Vec::with_capacity(n);
    let mut ed = Vec::with_capacity(n);
    for k in 0..n {
        let ek = g.sub(model.q[k], a.xd[k]);
        let edk = g.sub(model.qd[k], a.xd_d[k]);
        let es = g.mul(sigma[k], ek);
        let eds = g.mul(sigma[k], edk);
        e.push(es);
        ed.push(eds);
    }
    // T̂_d = −M z₂; f = M⁻¹(−C ẋ − G − T̂_d) = M⁻¹(−C ẋ − G) + z₂.
    let mz2 = mat_vec(g, &model.mass, &z2);
    let disturbance: Vec<Expr> = mz2.iter().map(|&v| g.neg(v)).collect();
    let passive: Vec<Expr> = (0..n)
        .map(|k| {
            let s = g.add(c_qd[k], model.gravity[k]);
            g.neg(s)
        })
        .collect();
    let free = solve_mass(g, &model.mass, &passive);
    let mut f = Vec::with_capacity(n);
    let mut xdd = Vec::with_capacity(n);
    let mut xddd = Vec::with_capacity(n);
    for k in 0..n {
        let fk = g.add(free[k], z2[k]);
        f.push(g.mul(sigma[k], fk));
        xdd.push(g.mul(sigma[k], a.xd_dd[k]));
        xddd.push(g.mul(sigma[k], a.xd_ddd[k]));
    }
    Common {
        e,
        ed,
        xdd,
        xddd,
        f,
        z1,
        z2,
        disturbance,
        sigma,
        inv_sigma,
    }
}

/// The symbolic arguments the laws share.
struct ArgsBuf {
    xd: Vec<Expr>,
    xd_d: Vec<Expr>,
    xd_dd: Vec<Expr>,
    xd_ddd: Vec<Expr>,
    z1: Vec<Expr>,
    z2: Vec<Expr>,
    u_prev: Vec<Expr>,
    u_meas: Vec<Expr>,
    observer_measured: Expr,
    beta1: Vec<Expr>,
    beta2: Vec<Expr>,
    alpha: Vec<Expr>,
    beta: Vec<Expr>,
    gamma1: Expr,
    gamma2: Expr,
    unit: Expr,
    period: Expr,
}

fn declare_common(
    args: &mut Args<'_>,
    model_q: &[Expr],
    model_qd: &[Expr],
    n: usize,
    m: usize,
) -> ArgsBuf {
    let v = Shape::Vector(n);
    args.existing("q", model_q, "estimated generalized coordinates (m, rad)");
    args.existing("qd", model_qd, "their estimated rates (m/s, rad/s)");
    let xd = args.arg("xd", v, "desired pose x_d");
    let xd_d = args.arg("xd_d", v, "desired velocity ẋ_d");
    let xd_dd = args.arg("xd_dd", v, "desired acceleration ẍ_d");
    let xd_ddd = args.arg("xd_ddd", v, "desired jerk x⃛_d");
    let z1 = args.arg("z1", v, "observer state z₁ ≈ ė (SI)");
    let z2 = args.arg("z2", v, "observer state z₂ ≈ −M⁻¹T_d (SI)");
    let u_prev = args.arg(
        "u_prev",
        Shape::Vector(m),
        "cable forces commanded in the last cycle (N)",
    );
    let u_meas = args.arg(
        "u_meas",
        Shape::Vector(m),
        "cable forces measured this cycle by the load cells (N)",
    );
    let observer_measured = args.arg(
        "observer_measured",
        Shape::Scalar,
        "> 0: the observer sees u_meas, else u_prev",
    )[0];
    let beta1 = args.arg("beta1", v, "observer gain β₁ (1/s)");
    let beta2 = args.arg("beta2", v, "observer gain β₂ (1/s²)");
    let alpha = args.arg("alpha", v, "α of S (eq. 18)");
    let beta = args.arg("beta", v, "β of S (eq. 18)");
    let gamma1 = args.arg("gamma1", Shape::Scalar, "terminal exponent γ₁ > γ₂")[0];
    let gamma2 = args.arg("gamma2", Shape::Scalar, "terminal exponent 1 < γ₂ < 2")[0];
    let unit = args.arg(
        "unit",
        Shape::Scalar,
        "metres per length unit of the sliding surfaces",
    )[0];
    let period = args.arg("period", Shape::Scalar, "control period T (s)")[0];
    ArgsBuf {
        xd,
        xd_d,
        xd_dd,
        xd_ddd,
        z1,
        z2,
        u_prev,
        u_meas,
        observer_measured,
        beta1,
        beta2,
        alpha,
        beta,
        gamma1,
        gamma2,
        unit,
        period,
    }
}

/// `S = e + α sig^γ₁(e) + β sig^γ₂(ė)` (eq. 18), scaled units.
fn sliding_surface(g: &mut Graph, c: &Common, a: &ArgsBuf, k: usize) -> Expr {
    let s1 = sig(g, c.e[k], a.gamma1);
    let s2 = sig(g, c.ed[k], a.gamma2);
    let t1 = g.mul(a.alpha[k], s1);
    let t2 = g.mul(a.beta[k], s2);
    g.sum(&[c.e[k], t1, t2])
}

/// Law B (eqs. 23–33) with the observer, and law A (eqs. 17–18) with the observer.
pub fn law_functions(model: &mut SymbolicModel, robot: &Robot) -> Result<Vec<Function>, IrError> {
    let (n, m) = (robot.n(), robot.m());
    let v = Shape::Vector(n);
    let (q, qd) = (model.q.clone(), model.qd.clone());
    let state_results = |c: &Common| {
        vec![
            (
                Param::new("z1_next", v, "observer state z₁ after the step"),
                c.z1.clone(),
            ),
            (
                Param::new("z2_next", v, "observer state z₂ after the step"),
                c.z2.clone(),
            ),
            (
                Param::new(
                    "disturbance",
                    v,
                    "disturbance estimate T̂_d = −M z₂ (N, N·m)",
                ),
                c.disturbance.clone(),
            ),
        ]
    };
    let jf: Vec<Expr> = model.jacobian.iter().flatten().copied().collect();
    let j_result = Param::new("j", Shape::Matrix(m, n), "J at q, for the redistribution");

    // ---- Law B.
    let mut functions = Vec::new();
    {
        let mut graph = std::mem::take(&mut model.graph);
        let mut args = Args::new(&mut graph);
        let a = declare_common(&mut args, &q, &qd, n, m);
        let alpha_bar = args.arg("alpha_bar", v, "ᾱ of S̄ (eq. 24, 1/s)");
        let beta_bar = args.arg("beta_bar", v, "β̄ of S̄ (eq. 24)");
        let rho_bar = args.arg("rho_bar", v, "ρ̄ = ε̄ + γ̄ (eq. 31)");
        let ubar = args.arg("ubar", v, "law state ū (scaled units)");
        let init = args.arg(
            "init",
            Shape::Scalar,
            "> 0 on the first cycle after a reset",
        )[0];
        let (params, vars) = (args.params, args.vars);
        model.graph = graph;
        let c = common(model, robot, &a);
        let g = &mut model.graph;
        let one = g.one();
        let mut ubar_next = Vec::with_capacity(n);
        let mut sbar = Vec::with_capacity(n);
        for k in 0..n {
            // Start-up: the acceleration that holds the body on the trajectory.
            let hold = g.sub(c.xdd[k], c.f[k]);
            let u0 = g.select(init, hold, ubar[k]);
            let s = sliding_surface(g, &c, &a, k);
            // Λ₁ = β̄ γ₁ α |e|^(γ₁−1), Λ₂ = β̄ γ₂ β |ė|^(γ₂−1).
            let g1m = g.sub(a.gamma1, one);
            let g2m = g.sub(a.gamma2, one);
            let p1 = abs_pow(g, c.e[k], g1m);
            let p2 = abs_pow(g, c.ed[k], g2m);
            let lambda1 = g.product(&[beta_bar[k], a.gamma1, a.alpha[k], p1]);
            let lambda2 = g.product(&[beta_bar[k], a.gamma2, a.beta[k], p2]);
            // S̄ = ᾱ ė + ë + β̄ S with ë = ū + f − ẍ_d (eqs. 24, 26).
            let f_minus_xdd = g.sub(c.f[k], c.xdd[k]);
            let edd = g.add(u0, f_minus_xdd);
            let t1 = g.mul(alpha_bar[k], c.ed[k]);
            let t3 = g.mul(beta_bar[k], s);
            let sb = g.sum(&[t1, edd, t3]);
            // u_v = c − a ū with a = ᾱ + Λ₂ (eq. 33):
            // c = −ρ̄ sign(S̄) − (β̄ + Λ₁) ė − (ᾱ + Λ₂)(f − ẍ_d) + x⃛_d.
            let sg = g.sign(sb);
            let switching = g.mul(rho_bar[k], sg);
            let damping_gain = g.add(beta_bar[k], lambda1);
            let damping = g.mul(damping_gain, c.ed[k]);
            let a_coef = g.add(alpha_bar[k], lambda2);
            let drift = g.mul(a_coef, f_minus_xdd);
            let rest = g.sum(&[switching, damping, drift]);
            let cc = g.sub(c.xddd[k], rest);
            // Backward Euler on the linear part: ū⁺ = (ū + T c) / (1 + T a).
            let tc = g.mul(a.period, cc);
            let num = g.add(u0, tc);
            let ta = g.mul(a.period, a_coef);
            let den = g.add(one, ta);
            ubar_next.push(guarded_div(g, num, den));
            sbar.push(sb);
        }
        // w = M ū (SI): the wrench −Jᵀu the redistribution must realise.
        let u_si: Vec<Expr> = (0..n)
            .map(|k| g.mul(c.inv_sigma[k], ubar_next[k]))
            .collect();
        let w = mat_vec(g, &model.mass, &u_si);
        let mut results = vec![
            (Param::new("w", v, "wrench −Jᵀu to realise (N, N·m)"), w),
            (
                Param::new("ubar_next", v, "law state ū after the step"),
                ubar_next,
            ),
            (
                Param::new("sbar", v, "sliding variable S̄ (scaled units)"),
                sbar,
            ),
            (j_result.clone(), jf.clone()),
        ];
        results.extend(state_results(&c));
        let _ = &c.sigma;
        functions.push(function(
            &model.graph,
            "law_integral",
            &[
                "One cycle of the extended-state observer (eq. 14) and tracking law B (eqs. 23–33).",
                "ū is updated by backward Euler on its stiff linear part, stable for any gains.",
            ],
            (params, vars),
            results,
        )?);
    }

    // ---- Law A.
    {
        let mut graph = std::mem::take(&mut model.graph);
        let mut args = Args::new(&mut graph);
        let a = declare_common(&mut args, &q, &qd, n, m);
        let k1 = args.arg("k1", v, "K₁ of law A");
        let k2 = args.arg("k2", v, "K₂ of law A");
        let rho = args.arg("rho", Shape::Scalar, "exponent ρ of K₂ sig^ρ(S)")[0];
        let (params, vars) = (args.params, args.vars);
        model.graph = graph;
        let c = common(model, robot, &a);
        let g = &mut model.graph;
        let one = g.one();
        let two = g.constant(2.0);
        let mut acc = Vec::with_capacity(n);
        let mut surface = Vec::with_capacity(n);
        for k in 0..n {
            let s = sliding_surface(g, &c, &a, k);
            // ẍ_cmd = ẍ_d − (β γ₂)⁻¹ sig^(2−γ₂)(ė)(1 + α γ₁ |e|^(γ₁−1)) − K₁ sign S − K₂ sig^ρ S.
            let g2c = g.sub(two, a.gamma2);
            let sg = sig(g, c.ed[k], g2c);
            let g1m = g.sub(a.gamma1, one);
            let p1 = abs_pow(g, c.e[k], g1m);
            let t = g.product(&[a.alpha[k], a.gamma1, p1]);
            let factor = g.add(one, t);
            let num = g.mul(sg, factor);
            let bg = g.mul(a.beta[k], a.gamma2);
            let term = guarded_div(g, num, bg);
            let sign_s = g.sign(s);
            let sw = g.mul(k1[k], sign_s);
            let sr = sig(g, s, rho);
            let pw = g.mul(k2[k], sr);
            let rest = g.sum(&[term, sw, pw]);
            let cmd = g.sub(c.xdd[k], rest);
            acc.push(g.mul(c.inv_sigma[k], cmd));
            surface.push(s);
        }
        // w = M ẍ_cmd + C ẋ + G + T̂_d.
        let m_acc = mat_vec(g, &model.mass, &acc);
        let c_qd = mat_vec(g, &model.coriolis, &model.qd);
        let w: Vec<Expr> = (0..n)
            .map(|k| g.sum(&[m_acc[k], c_qd[k], model.gravity[k], c.disturbance[k]]))
            .collect();
        let mut results = vec![
            (Param::new("w", v, "wrench −Jᵀu to realise (N, N·m)"), w),
            (
                Param::new("s", v, "sliding variable S (scaled units)"),
                surface,
            ),
            (j_result, jf),
        ];
        results.extend(state_results(&c));
        functions.push(function(
            &model.graph,
            "law_terminal",
            &["One cycle of the extended-state observer (eq. 14) and tracking law A (eqs. 17–18)."],
            (params, vars),
            results,
        )?);
    }
    functions.push(compliant_law(model, robot)?);
    Ok(functions)
}

/// Law C, the robust mode: an admittance layer driven by the observer's disturbance
/// estimate on an observer-compensated linear tracking law (module docs, "Law C").
fn compliant_law(model: &mut SymbolicModel, robot: &Robot) -> Result<Function, IrError> {
    let (n, m) = (robot.n(), robot.m());
    let v = Shape::Vector(n);
    let (q, qd) = (model.q.clone(), model.qd.clone());
    let mut graph = std::mem::take(&mut model.graph);
    let mut args = Args::new(&mut graph);
    args.existing("q", &q, "estimated generalized coordinates (m, rad)");
    args.existing("qd", &qd, "their estimated rates (m/s, rad/s)");
    let xd = args.arg("xd", v, "desired pose x_d");
    let xd_d = args.arg("xd_d", v, "desired velocity ẋ_d");
    let xd_dd = args.arg("xd_dd", v, "desired acceleration ẍ_d");
    let z1 = args.arg("z1", v, "observer state z₁ ≈ ė (SI)");
    let z2 = args.arg("z2", v, "observer state z₂ ≈ −M⁻¹T_d (SI)");
    let u_prev = args.arg(
        "u_prev",
        Shape::Vector(m),
        "cable forces commanded in the last cycle (N)",
    );
    let u_meas = args.arg(
        "u_meas",
        Shape::Vector(m),
        "cable forces measured this cycle by the load cells (N)",
    );
    let observer_measured = args.arg(
        "observer_measured",
        Shape::Scalar,
        "> 0: the observer sees u_meas, else u_prev",
    )[0];
    let beta1 = args.arg("beta1", v, "observer gain β₁ (1/s)");
    let beta2 = args.arg("beta2", v, "observer gain β₂ (1/s²)");
    let period = args.arg("period", Shape::Scalar, "control period T (s)")[0];
    let stiffness = args.arg(
        "stiffness",
        v,
        "compliance stiffness K (N/m, N·m/rad); negative counts as 0",
    );
    let damping_ratio = args.arg(
        "damping_ratio",
        v,
        "compliance damping ratio ζ; negative counts as 0",
    );
    let bandwidth = args.arg(
        "bandwidth",
        v,
        "tracking bandwidth ω (rad/s); negative counts as 0",
    );
    let delta = args.arg(
        "delta",
        v,
        "compliance state δ: the compliant reference's offset",
    );
    let delta_d = args.arg("delta_d", v, "compliance state δ̇");
    let tare = args.arg(
        "tare",
        v,
        "tare F̂₀: the observed force at rest after a reset, which the compliance ignores (N, N·m)",
    );
    let taring = args.arg(
        "taring",
        Shape::Scalar,
        "> 0 during the tare window after a reset: F̂₀ follows F̂",
    )[0];
    let (params, vars) = (args.params, args.vars);
    model.graph = graph;
    let observed = observer(
        model,
        &ObserverIn {
            xd_d: &xd_d,
            xd_dd: &xd_dd,
            z1: &z1,
            z2: &z2,
            u_prev: &u_prev,
            u_meas: &u_meas,
            observer_measured,
            beta1: &beta1,
            beta2: &beta2,
            period,
        },
    );
    let g = &mut model.graph;
    let zero = g.zero();
    let two = g.constant(2.0);
    let floor = g.constant(MIN_DENOMINATOR);
    // F̂ = M z₂ = −T̂_d: the external generalized force the observer sees (SI).
    let f_hat = mat_vec(g, &model.mass, &observed.z2);
    // The tare: during the window after a reset F̂₀ follows F̂ (the body at rest: what the
    // observer sees then is model error — weight, inertia, stretch — not a push), after it
    // F̂₀ stays. The compliance moves with F̂ − F̂₀; the wrench still cancels all of F̂.
    let tare_next: Vec<Expr> = (0..n)
        .map(|k| g.select(taring, f_hat[k], tare[k]))
        .collect();
    let push_hat: Vec<Expr> = (0..n).map(|k| g.sub(f_hat[k], tare_next[k])).collect();
    let mut acc = Vec::with_capacity(n);
    let mut delta_next = Vec::with_capacity(n);
    let mut delta_d_next = Vec::with_capacity(n);
    for k in 0..n {
        // The compliance, m_k δ̈ + d_k δ̇ + K_k δ = F̂_k with the body's own inertia
        // m_k = M_kk and d_k = 2 ζ_k √(K_k m_k), by backward Euler:
        // δ̇⁺ = (m δ̇ + T (F̂ − K δ)) / (m + T d + T² K), δ⁺ = δ + T δ̇⁺.
        let mk = g.max(model.mass[k][k], floor);
        let kk = g.max(stiffness[k], zero);
        let zeta = g.max(damping_ratio[k], zero);
        let km = g.mul(kk, mk);
        let km = g.max(km, zero);
        let root = g.sqrt(km);
        let dk = g.product(&[two, zeta, root]);
        let k_delta = g.mul(kk, delta[k]);
        let push = g.sub(push_hat[k], k_delta);
        let t_push = g.mul(period, push);
        let momentum = g.mul(mk, delta_d[k]);
        let num = g.add(momentum, t_push);
        let td = g.mul(period, dk);
        let tt = g.mul(period, period);
        let ttk = g.mul(tt, kk);
        let den = g.sum(&[mk, td, ttk]);
        let vel = guarded_div(g, num, den);
        let step = g.mul(period, vel);
        let pos = g.add(delta[k], step);
        // δ̈⁺ = (F̂ − d δ̇⁺ − K δ⁺) / m: the compliant reference's acceleration.
        let damp = g.mul(dk, vel);
        let spring = g.mul(kk, pos);
        let rest = g.sum(&[damp, spring]);
        let net = g.sub(push_hat[k], rest);
        let acc_c = guarded_div(g, net, mk);
        // Track x_c = x_d + δ⁺: ẍ_cmd = ẍ_d + δ̈⁺ − 2ω (ẋ − ẋ_c) − ω² (x − x_c).
        let w_k = g.max(bandwidth[k], zero);
        let xc = g.add(xd[k], pos);
        let xcd = g.add(xd_d[k], vel);
        let e = g.sub(q[k], xc);
        let ed = g.sub(qd[k], xcd);
        let kp = g.mul(w_k, w_k);
        let kd = g.mul(two, w_k);
        let pe = g.mul(kp, e);
        let de = g.mul(kd, ed);
        let feedback = g.add(pe, de);
        let ff = g.add(xd_dd[k], acc_c);
        acc.push(g.sub(ff, feedback));
        delta_next.push(pos);
        delta_d_next.push(vel);
    }
    // w = M (ẍ_cmd − z₂) + C ẋ + G: the model's wrench for ẍ_cmd with the observed
    // disturbance cancelled (T̂_d = −M z₂).
    let net: Vec<Expr> = (0..n).map(|k| g.sub(acc[k], observed.z2[k])).collect();
    let m_net = mat_vec(g, &model.mass, &net);
    let w: Vec<Expr> = (0..n)
        .map(|k| g.sum(&[m_net[k], observed.c_qd[k], model.gravity[k]]))
        .collect();
    let disturbance: Vec<Expr> = f_hat.iter().map(|&f| g.neg(f)).collect();
    let jf: Vec<Expr> = model.jacobian.iter().flatten().copied().collect();
    let results = vec![
        (Param::new("w", v, "wrench −Jᵀu to realise (N, N·m)"), w),
        (
            Param::new("delta_next", v, "compliance state δ after the step"),
            delta_next,
        ),
        (
            Param::new("delta_d_next", v, "compliance state δ̇ after the step"),
            delta_d_next,
        ),
        (
            Param::new("j", Shape::Matrix(m, n), "J at q, for the redistribution"),
            jf,
        ),
        (
            Param::new("z1_next", v, "observer state z₁ after the step"),
            observed.z1,
        ),
        (
            Param::new("z2_next", v, "observer state z₂ after the step"),
            observed.z2,
        ),
        (
            Param::new(
                "disturbance",
                v,
                "disturbance estimate T̂_d = −M z₂ (N, N·m)",
            ),
            disturbance,
        ),
        (
            Param::new("tare_next", v, "the tare F̂₀ after the step"),
            tare_next,
        ),
    ];
    function(
        &model.graph,
        "law_compliant",
        &[
            "One cycle of the extended-state observer (eq. 14) and law C (the robust mode): the",
            "compliance m δ̈ + d δ̇ + K δ = F̂ (F̂ = −T̂_d, backward Euler) moves the reference to",
            "x_d + δ, tracked at bandwidth ω with the observed disturbance cancelled; the",
            "compliance sees F̂ − F̂₀, F̂₀ the tare taken at rest after a reset.",
        ],
        (params, vars),
        results,
    )
}

/// `cable_rates(q, qd) = J(q) q̇` (for the desired cable rates `l̇_d = J(x_d) ẋ_d`) and the
/// drive layer: `l̇_cmd = l̇_d − (k_p e + PI state)` with `e = u_s − u_meas`, the PI state
/// integrating `k_i e` and both it and the command clamped to `±v_max`; the integral does
/// not wind further into a saturated command (conditional integration).
pub fn drive_functions(model: &mut SymbolicModel, robot: &Robot) -> Result<Vec<Function>, IrError> {
    let (n, m) = (robot.n(), robot.m());
    let mut functions = Vec::new();
    {
        let mut graph = std::mem::take(&mut model.graph);
        let mut args = Args::new(&mut graph);
        args.existing("q", &model.q, "generalized coordinates (m, rad)");
        args.existing("qd", &model.qd, "their rates (m/s, rad/s)");
        let (params, vars) = (args.params, args.vars);
        model.graph = graph;
        let rates = mat_vec(&mut model.graph, &model.jacobian, &model.qd);
        functions.push(function(
            &model.graph,
            "cable_rates",
            &["Cable rates `l̇ = J(q) q̇` (with the desired pose and velocity: `l̇_d`)."],
            (params, vars),
            vec![(
                Param::new("ld", Shape::Vector(m), "cable rates (m/s)"),
                rates,
            )],
        )?);
    }
    let mut graph = std::mem::take(&mut model.graph);
    let mut args = Args::new(&mut graph);
    let u_s = args.arg(
        "u_s",
        Shape::Vector(m),
        "cable forces from the redistribution (N)",
    );
    let u_meas = args.arg("u_meas", Shape::Vector(m), "measured cable forces (N)");
    let ld_d = args.arg("ld_d", Shape::Vector(m), "desired cable rates l̇_d (m/s)");
    let pi = args.arg("pi", Shape::Vector(m), "force PI integral state (m/s)");
    let kp = args.arg("force_kp", Shape::Scalar, "PI proportional gain ((m/s)/N)")[0];
    let ki = args.arg("force_ki", Shape::Scalar, "PI integral gain ((m/s)/(N·s))")[0];
    let vmax = args.arg("max_cable_speed", Shape::Scalar, "cable speed limit (m/s)")[0];
    let period = args.arg("period", Shape::Scalar, "control period T (s)")[0];
    let slack_floor = args.arg(
        "slack_floor",
        Shape::Scalar,
        "slack floor (N); 0 turns it off",
    )[0];
    let (params, vars) = (args.params, args.vars);
    let g = &mut graph;
    let zero = g.zero();
    let vmax = g.max(vmax, zero);
    let neg_vmax = g.neg(vmax);
    let floor = g.max(slack_floor, zero);
    let mut cmd = Vec::with_capacity(m);
    let mut pi_next = Vec::with_capacity(m);
    for i in 0..m {
        // With a slack floor, the set-point is at least the floor.
        let raised = g.max(u_s[i], floor);
        let target = g.select(floor, raised, u_s[i]);
        let e = g.sub(target, u_meas[i]);
        let ke = g.mul(ki, e);
        let step = g.mul(period, ke);
        let tried = g.add(pi[i], step);
        let tried = g.min(tried, vmax);
        let tried = g.max(tried, neg_vmax);
        let pe = g.mul(kp, e);
        // Anti-windup (conditional integration): while the command with the updated
        // integral saturates at ±v_max, the integral does not move further into that
        // saturation (it may move out of it). Without this a force error that saturates
        // the speed (a load cell reading kilonewtons for tens of cycles) wound the integral
        // up to v_max, and the cable paid out at full speed for seconds after the error
        // was gone.
        let sum = g.add(pe, tried);
        let unclamped = g.sub(ld_d[i], sum);
        let above = g.sub(unclamped, vmax);
        let below = g.sub(neg_vmax, unclamped);
        let change = g.sub(tried, pi[i]);
        let neg_change = g.neg(change);
        // Paying out at the limit and the integral falling (more pay-out), or reeling in
        // at the limit and the integral rising (more reel-in): keep the integral.
        let deeper_out = g.min(above, neg_change);
        let deeper_in = g.min(below, change);
        let held = g.select(deeper_in, pi[i], tried);
        let integ = g.select(deeper_out, pi[i], held);
        let correction = g.add(pe, integ);
        // More tension wanted (e > 0) → reel in: a negative cable speed.
        let c = g.sub(ld_d[i], correction);
        // A cable that reads below the floor is never paid out (a slack cable's encoder
        // length is not its span).
        let below = g.sub(floor, u_meas[i]);
        let no_payout = g.min(c, zero);
        let guarded = g.select(below, no_payout, c);
        let c = g.select(floor, guarded, c);
        let c = g.min(c, vmax);
        let c = g.max(c, neg_vmax);
        cmd.push(c);
        pi_next.push(integ);
    }
    functions.push(function(
        g,
        "drive",
        &[
            "Drive layer (paper Section V): cable speed command `l̇_d − PI(u_s − u_meas)`;",
            "the drives run in speed mode, the runtime converts cable speed to motor speed.",
        ],
        (params, vars),
        vec![
            (
                Param::new(
                    "cable_speed",
                    Shape::Vector(m),
                    "cable speed commands (m/s)",
                ),
                cmd,
            ),
            (
                Param::new("pi_next", Shape::Vector(m), "PI state after the step"),
                pi_next,
            ),
        ],
    )?);
    model.graph = graph;
    let _ = n;
    Ok(functions)
}

/// The plausibility of one cycle's measurements (issue 14; the bounds and the measured
/// maxima behind them: `taut_core::control`, "Plausibility"). After the forward
/// kinematics gave `q` from `lengths`, per check a margin that is positive when the check
/// fails, then `check` = the first failed check in this order (0 none):
///
/// 1. **force spike**: a reading outside `[FORCE_READING_MIN, FORCE_READING_MAX]·u_max`,
///    or `max_i |u_i − u_last,i| − FORCE_JUMP·u_max` (first: a load-cell spike also moves
///    the stretch-compensated length of its cable, and it is the cause);
/// 2. **length spike**: `max_i |l_i − l_last,i| − (v_max T + LENGTH_SPIKE_TOLERANCE)·c`;
/// 3. **length residual**: `max_i |l_i(q) − l_i| − FK_RESIDUAL_MAX`;
/// 4. **pose jump**: `max_k |q_k − q_last,k| − (|q̇_last,k| T + POSE_JUMP_{LENGTH,ANGLE})·c`,
///
/// with `c` the control periods elapsed since the last accepted sample (`cycles`). The
/// comparisons with the last accepted sample (the jump of 1, 2, 4) are skipped when
/// `first > 0` (no sample accepted since the reset). `q_branch` is `q` with every angle
/// brought back to its branch: `q_k ∓ 2π` when it lies more than π above (below) the
/// reference angle — the same physical pose (l(x) is 2π-periodic in each angle), so one
/// glitch can no longer leave the estimate at 4π for ever. One correction per cycle: with
/// the pose-jump bound below 2π the estimate cannot get further.
pub fn plausibility_function(
    model: &mut SymbolicModel,
    robot: &Robot,
) -> Result<Function, IrError> {
    use taut_core::control as c;
    let (n, m) = (robot.n(), robot.m());
    let (vn, vm) = (Shape::Vector(n), Shape::Vector(m));
    let q = model.q.clone();
    let mut graph = std::mem::take(&mut model.graph);
    let mut args = Args::new(&mut graph);
    args.existing(
        "q",
        &q,
        "the pose estimate of the forward kinematics (m, rad)",
    );
    let lengths = args.arg("lengths", vm, "measured cable lengths (m)");
    let u_meas = args.arg("u_meas", vm, "load-cell readings (N)");
    let lengths_last = args.arg(
        "lengths_last",
        vm,
        "the cable lengths of the last accepted sample (m)",
    );
    let forces_last = args.arg(
        "forces_last",
        vm,
        "the load-cell readings of the last accepted sample (N)",
    );
    let q_last = args.arg(
        "q_last",
        vn,
        "the pose estimate of the last accepted sample (m, rad)",
    );
    let qd_last = args.arg(
        "qd_last",
        vn,
        "the rate estimate of the last accepted sample (m/s, rad/s)",
    );
    let xd = args.arg("xd", vn, "desired pose x_d (the angles' branch)");
    let first = args.arg(
        "first",
        Shape::Scalar,
        "> 0: no sample accepted since the reset (the jump checks are skipped)",
    )[0];
    let cycles = args.arg(
        "cycles",
        Shape::Scalar,
        "control periods since the last accepted sample (1 in normal running)",
    )[0];
    let period = args.arg("period", Shape::Scalar, "control period T (s)")[0];
    let u_max = args.arg("u_max", Shape::Scalar, "upper cable-force limit (N)")[0];
    let vmax = args.arg("max_cable_speed", Shape::Scalar, "cable speed limit (m/s)")[0];
    let (params, vars) = (args.params, args.vars);
    model.graph = graph;
    let g = &mut model.graph;
    let zero = g.zero();
    let minus_one = g.constant(-1.0);
    // The largest of `margins` (f64::max: a NaN margin counts as no margin).
    let largest = |g: &mut Graph, margins: &[Expr]| -> Expr {
        let mut acc = minus_one;
        for &x in margins {
            acc = g.max(acc, x);
        }
        acc
    };
    // 1. Length spike: what the drive can wind in the elapsed periods.
    let v = g.max(vmax, zero);
    let wound = g.mul(v, period);
    let tol = g.constant(c::LENGTH_SPIKE_TOLERANCE);
    let per_period = g.add(wound, tol);
    let allowed = g.mul(per_period, cycles);
    let spikes: Vec<Expr> = (0..m)
        .map(|i| {
            let d = g.sub(lengths[i], lengths_last[i]);
            let a = g.abs(d);
            g.sub(a, allowed)
        })
        .collect();
    let length_spike = largest(g, &spikes);
    let length_spike = g.select(first, minus_one, length_spike);
    // 2. Force spike: out of the plausible range, or a jump since the last sample.
    let hi = g.constant(c::FORCE_READING_MAX);
    let lo = g.constant(c::FORCE_READING_MIN);
    let jump = g.constant(c::FORCE_JUMP);
    let top = g.mul(hi, u_max);
    let bottom = g.mul(lo, u_max);
    let step = g.mul(jump, u_max);
    let mut range = Vec::with_capacity(2 * m);
    let mut jumps = Vec::with_capacity(m);
    for i in 0..m {
        range.push(g.sub(u_meas[i], top));
        range.push(g.sub(bottom, u_meas[i]));
        let d = g.sub(u_meas[i], forces_last[i]);
        let a = g.abs(d);
        jumps.push(g.sub(a, step));
    }
    let out_of_range = largest(g, &range);
    let force_jump = largest(g, &jumps);
    let force_jump = g.select(first, minus_one, force_jump);
    let force_spike = g.max(out_of_range, force_jump);
    // 3. Length residual: the lengths at the estimate against the measured ones.
    let residual_max = g.constant(c::FK_RESIDUAL_MAX);
    let residuals: Vec<Expr> = (0..m)
        .map(|i| {
            let d = g.sub(model.lengths[i], lengths[i]);
            let a = g.abs(d);
            g.sub(a, residual_max)
        })
        .collect();
    let residual = largest(g, &residuals);
    // Only with every cable taut: a slack cable's encoder length is longer than its span,
    // no pose need fit the lengths then, and the fit (the estimate) may jump.
    let taut_reading = g.constant(c::TAUT_READING);
    let mut lowest = u_meas[0];
    for &u in &u_meas[1..] {
        lowest = g.min(lowest, u);
    }
    let slack = g.sub(taut_reading, lowest);
    let residual = g.select(slack, minus_one, residual);
    // 4. Pose jump: what the body can move in the elapsed periods.
    let jump_length = g.constant(c::POSE_JUMP_LENGTH);
    let jump_angle = g.constant(c::POSE_JUMP_ANGLE);
    let moves: Vec<Expr> = (0..n)
        .map(|k| {
            let slack = if robot.dof.is_angle(k) {
                jump_angle
            } else {
                jump_length
            };
            let r = g.abs(qd_last[k]);
            let travelled = g.mul(r, period);
            let per = g.add(travelled, slack);
            let allowed = g.mul(per, cycles);
            let d = g.sub(q[k], q_last[k]);
            let a = g.abs(d);
            g.sub(a, allowed)
        })
        .collect();
    let pose_jump = largest(g, &moves);
    let pose_jump = g.select(first, minus_one, pose_jump);
    let pose_jump = g.select(slack, minus_one, pose_jump);
    // The first failed check (0 none).
    let (one, two, three, four) = (g.one(), g.constant(2.0), g.constant(3.0), g.constant(4.0));
    let check = g.select(pose_jump, four, zero);
    let check = g.select(residual, three, check);
    let check = g.select(length_spike, two, check);
    let check = g.select(force_spike, one, check);
    // The angles' branch: within π of the reference.
    let pi = g.constant(core::f64::consts::PI);
    let tau = g.constant(core::f64::consts::TAU);
    let q_branch: Vec<Expr> = (0..n)
        .map(|k| {
            if !robot.dof.is_angle(k) {
                return q[k];
            }
            let d = g.sub(q[k], xd[k]);
            let above = g.sub(d, pi);
            let neg_pi = g.neg(pi);
            let below = g.sub(neg_pi, d);
            let down = g.sub(q[k], tau);
            let up = g.add(q[k], tau);
            let kept = g.select(below, up, q[k]);
            g.select(above, down, kept)
        })
        .collect();
    function(
        &model.graph,
        "plausibility",
        &[
            "Plausibility of one cycle's measurements: force spike, length spike, forward-kinematics",
            "residual and pose jump (`check`: the first that failed, 1–4, or 0), and the pose with",
            "every angle on the branch of the reference (taut_core::control, \"Plausibility\").",
        ],
        (params, vars),
        vec![
            (
                Param::new(
                    "q_branch",
                    vn,
                    "q with every angle within π of the reference (m, rad)",
                ),
                q_branch,
            ),
            (
                Param::new(
                    "check",
                    Shape::Scalar,
                    "0 plausible; 1 force spike, 2 length spike, 3 length residual, 4 pose jump",
                ),
                vec![check],
            ),
        ],
    )
}
