//! Symbolic derivation of a robot's model, and the functions generated from it.
//!
//! From a [`Robot`] (numbers baked in: anchors, attachments, mass, inertia) and symbolic
//! generalized coordinates `q` and rates `q̇`, following controller-math.md:
//!
//! - cable vectors `l_i = a_i − p − R(θ) b_i`, lengths `l_i = |l_i|`, unit vectors
//!   `r_i = l_i / l_i` (eqs. 1, 4);
//! - the Jacobian, row i = `−[r_iᵀ, (R b_i × r_i)ᵀ E(θ)]` on the active coordinates, with
//!   `l̇ = J q̇` (eqs. 3, 6);
//! - its time derivative `J̇` by the chain rule on the vectors: `d(R b)/dt = ω × R b`,
//!   `ṙ = (l̇ − r (r·l̇)) / l`, `Ė = Σ ∂E/∂θ_k θ̇_k` — so J̇ reuses the nodes of J;
//! - `M` from the kinetic energy `½ m|ṗ|² + ½ ω_bᵀ I_b ω_b`, `ω_b = Rᵀ E θ̇`:
//!   `M = blockdiag(m I₃, Eᵀ R I_b Rᵀ E)` restricted to the active coordinates (eq. 7);
//! - `C` from the Christoffel symbols of M,
//!   `C_kj = Σ_i ½ (∂M_kj/∂q_i + ∂M_ki/∂q_j − ∂M_ij/∂q_k) q̇_i` (eq. 8; ≡ 0 for the planar
//!   robot, whose M is constant);
//! - `G = (0, 0, m g, 0, 0, 0)` restricted (positive: it sits on the left of eq. 5);
//! - for redundancy 1, the null-space vector of Jᵀ (generalized cross product of J's
//!   columns: `v_i = (−1)^i det J_{−i}`);
//! - one Gauss–Newton step of forward kinematics, `q ← q − (JᵀJ + μI)⁻¹ Jᵀ (l(q) − l_meas)`,
//!   with an unrolled Cholesky factorisation, and the velocity estimate `q̇ = (JᵀJ)⁻¹ Jᵀ l̇`.
//!
//! Lengths are computed as `√max(|l_i|², L_MIN²)` so that no pose, however wild, divides
//! by zero: below [`MIN_CABLE_LENGTH`] (a nanometre) the geometry is meaningless anyway.

// Matrix algebra reads best with explicit indices.
#![allow(clippy::needless_range_loop)]

use crate::codegen::{Function, Param, RobotCode, Shape};
use crate::expr::linalg::{self, Mat3, Vec3};
use crate::expr::{Expr, Graph};
use crate::ir::{IrError, Program};
use std::collections::HashMap;
use taut_model::Robot;

/// Lengths below this (m) are treated as this, so unit vectors never divide by zero.
pub const MIN_CABLE_LENGTH: f64 = 1e-9;

/// Levenberg damping μ of the generated forward-kinematics step (in units of JᵀJ, which is
/// O(1) for unit vectors and O(0.01–1) for moment arms in metres). Small enough not to slow
/// the quadratic convergence near the solution, large enough to keep the normal equations
/// positive definite at singular poses. The fixed point (`l(q) = l_meas`) is unchanged.
pub const FK_DAMPING: f64 = 1e-9;

/// Pivots of the unrolled Cholesky factorisations are clamped to at least this, so a
/// singular J gives large but finite numbers instead of NaN.
pub const MIN_PIVOT: f64 = 1e-30;

/// The symbolic model of one robot: every quantity as a node of one [`Graph`].
pub struct SymbolicModel {
    /// The expression graph holding everything below.
    pub graph: Graph,
    /// Generalized coordinates `q[k]` (variables).
    pub q: Vec<Expr>,
    /// Their rates `qd[k]` (variables).
    pub qd: Vec<Expr>,
    /// Cable lengths `l_i`.
    pub lengths: Vec<Expr>,
    /// J, m × n, row-major.
    pub jacobian: Vec<Vec<Expr>>,
    /// J̇, m × n.
    pub jacobian_rate: Vec<Vec<Expr>>,
    /// M, n × n.
    pub mass: Vec<Vec<Expr>>,
    /// C, n × n.
    pub coriolis: Vec<Vec<Expr>>,
    /// G, n.
    pub gravity: Vec<Expr>,
    /// Null-space vector of Jᵀ (redundancy 1 only).
    pub null_space: Option<Vec<Expr>>,
}

fn var_vector(g: &mut Graph, name: &str, len: usize) -> Vec<Expr> {
    (0..len).map(|k| g.var(&format!("{name}[{k}]"))).collect()
}

/// Derives the symbolic model of `robot`.
pub fn derive(robot: &Robot) -> SymbolicModel {
    let (n, m) = (robot.n(), robot.m());
    let mut g = Graph::new();
    let q = var_vector(&mut g, "q", n);
    let qd = var_vector(&mut g, "qd", n);
    let zero = g.zero();

    // The full pose and its rate: active coordinates are variables, the others zero.
    let mut pose = [zero; 6];
    let mut rate = [zero; 6];
    for (k, &c) in robot.dof.active().iter().enumerate() {
        pose[c] = q[k];
        rate[c] = qd[k];
    }
    let p: Vec3 = [pose[0], pose[1], pose[2]];
    let pdot: Vec3 = [rate[0], rate[1], rate[2]];
    let theta_rate: Vec3 = [rate[3], rate[4], rate[5]];
    let r = linalg::rotation_zyx(&mut g, pose[3], pose[4], pose[5]);
    let e = linalg::euler_rate(&mut g, pose[4], pose[5]);
    let et = linalg::transpose(e);
    let omega = linalg::mat_vec(&mut g, e, theta_rate);
    // Ė = Σ_k ∂E/∂θ_k θ̇_k.
    let pairs: Vec<(Expr, Expr)> = (3..6).map(|c| (pose[c], rate[c])).collect();
    let edot: Mat3 = e.map(|row| row.map(|x| g.time_derivative(x, &pairs)));
    let edott = linalg::transpose(edot);
    let min_len_sq = g.constant(MIN_CABLE_LENGTH * MIN_CABLE_LENGTH);

    let active = robot.dof.active();
    let mut lengths = Vec::with_capacity(m);
    let mut jacobian = Vec::with_capacity(m);
    let mut jacobian_rate = Vec::with_capacity(m);
    for cable in &robot.cables {
        let a = linalg::vconst(&mut g, cable.anchor);
        let b = linalg::vconst(&mut g, cable.attachment);
        let lever = linalg::mat_vec(&mut g, r, b);
        let ap = linalg::vsub(&mut g, a, p);
        let lvec = linalg::vsub(&mut g, ap, lever);
        let d2 = linalg::norm_squared(&mut g, lvec);
        let guarded = g.max(d2, min_len_sq);
        let len = g.sqrt(guarded);
        let unit = linalg::vdiv(&mut g, lvec, len);
        let moment = linalg::cross(&mut g, lever, unit);
        let angular = linalg::mat_vec(&mut g, et, moment);
        // Chain rule: d(R b)/dt = ω × R b, l̇_vec = −ṗ − ω × R b, ṙ = (l̇ − r (r·l̇)) / l.
        let lever_dot = linalg::cross(&mut g, omega, lever);
        let neg_pdot = linalg::vneg(&mut g, pdot);
        let lvec_dot = linalg::vsub(&mut g, neg_pdot, lever_dot);
        let along = linalg::dot(&mut g, unit, lvec_dot);
        let radial = linalg::vscale(&mut g, along, unit);
        let across = linalg::vsub(&mut g, lvec_dot, radial);
        let unit_dot = linalg::vdiv(&mut g, across, len);
        let m1 = linalg::cross(&mut g, lever_dot, unit);
        let m2 = linalg::cross(&mut g, lever, unit_dot);
        let moment_dot = linalg::vadd(&mut g, m1, m2);
        let a1 = linalg::mat_vec(&mut g, edott, moment);
        let a2 = linalg::mat_vec(&mut g, et, moment_dot);
        let angular_dot = linalg::vadd(&mut g, a1, a2);

        let full_row = [
            unit[0], unit[1], unit[2], angular[0], angular[1], angular[2],
        ];
        let full_rate = [
            unit_dot[0],
            unit_dot[1],
            unit_dot[2],
            angular_dot[0],
            angular_dot[1],
            angular_dot[2],
        ];
        jacobian.push(active.iter().map(|&c| g.neg(full_row[c])).collect());
        jacobian_rate.push(active.iter().map(|&c| g.neg(full_rate[c])).collect());
        lengths.push(len);
    }

    let mass = mass_matrix(&mut g, robot, &pose);
    let coriolis = christoffel(&mut g, &mass, &q, &qd);
    let weight = g.constant(robot.mass * robot.gravity);
    let gravity = active
        .iter()
        .map(|&c| if c == 2 { weight } else { zero })
        .collect();
    let null_space = (m == n + 1).then(|| null_space_vector(&mut g, &jacobian));
    SymbolicModel {
        graph: g,
        q,
        qd,
        lengths,
        jacobian,
        jacobian_rate,
        mass,
        coriolis,
        gravity,
        null_space,
    }
}

/// `M = blockdiag(m I₃, Eᵀ R I_b Rᵀ E)` on the active coordinates.
fn mass_matrix(g: &mut Graph, robot: &Robot, pose: &[Expr; 6]) -> Vec<Vec<Expr>> {
    let r = linalg::rotation_zyx(g, pose[3], pose[4], pose[5]);
    let e = linalg::euler_rate(g, pose[4], pose[5]);
    let inertia: [[f64; 3]; 3] =
        std::array::from_fn(|i| std::array::from_fn(|j| robot.inertia[(i, j)]));
    let ib = linalg::mconst(g, inertia);
    // Rᵀ E maps θ̇ to the body-frame angular velocity ω_b.
    let rte = linalg::mat_mul(g, linalg::transpose(r), e);
    let irte = linalg::mat_mul(g, ib, rte);
    let rot = linalg::mat_mul(g, linalg::transpose(rte), irte);
    let mass = g.constant(robot.mass);
    let zero = g.zero();
    let active = robot.dof.active();
    active
        .iter()
        .map(|&a| {
            active
                .iter()
                .map(|&b| match (a < 3, b < 3) {
                    (true, true) if a == b => mass,
                    (false, false) => rot[a - 3][b - 3],
                    _ => zero,
                })
                .collect()
        })
        .collect()
}

/// `C_kj = Σ_i ½ (∂M_kj/∂q_i + ∂M_ki/∂q_j − ∂M_ij/∂q_k) q̇_i`.
fn christoffel(g: &mut Graph, mass: &[Vec<Expr>], q: &[Expr], qd: &[Expr]) -> Vec<Vec<Expr>> {
    let n = q.len();
    let mut partial: HashMap<(usize, usize, usize), Expr> = HashMap::new();
    let mut dm = |g: &mut Graph, i: usize, j: usize, k: usize| {
        *partial
            .entry((i.min(j), i.max(j), k))
            .or_insert_with(|| g.diff(mass[i][j], q[k]))
    };
    let half = g.constant(0.5);
    let mut c = vec![vec![g.zero(); n]; n];
    for k in 0..n {
        for j in 0..n {
            let mut terms = Vec::new();
            for i in 0..n {
                let a = dm(g, k, j, i);
                let b = dm(g, k, i, j);
                let d = dm(g, i, j, k);
                let ab = g.add(a, b);
                let symbol = g.sub(ab, d);
                let term = g.mul(symbol, qd[i]);
                terms.push(term);
            }
            let sum = g.sum(&terms);
            c[k][j] = g.mul(half, sum);
        }
    }
    c
}

/// Determinant of the rows `rows` of `j` (columns 0..rows.len()), Laplace expansion along
/// the first column with memoised minors.
fn determinant(
    g: &mut Graph,
    j: &[Vec<Expr>],
    rows: &[usize],
    memo: &mut HashMap<Vec<usize>, Expr>,
) -> Expr {
    if let Some(&d) = memo.get(rows) {
        return d;
    }
    let col = j[0].len() - rows.len();
    let d = if rows.len() == 1 {
        j[rows[0]][col]
    } else {
        let mut terms = Vec::with_capacity(rows.len());
        for (pos, &row) in rows.iter().enumerate() {
            let rest: Vec<usize> = rows.iter().copied().filter(|&r| r != row).collect();
            let minor = determinant(g, j, &rest, memo);
            let t = g.mul(j[row][col], minor);
            terms.push(if pos % 2 == 0 { t } else { g.neg(t) });
        }
        g.sum(&terms)
    };
    memo.insert(rows.to_vec(), d);
    d
}

/// `v_i = (−1)^i det J_{−i}` (J without row i): `Jᵀ v = 0` for m = n + 1.
pub(crate) fn null_space_vector(g: &mut Graph, j: &[Vec<Expr>]) -> Vec<Expr> {
    let m = j.len();
    let mut memo = HashMap::new();
    (0..m)
        .map(|i| {
            let rows: Vec<usize> = (0..m).filter(|&r| r != i).collect();
            let d = determinant(g, j, &rows, &mut memo);
            if i % 2 == 0 { d } else { g.neg(d) }
        })
        .collect()
}

/// Solves `(JᵀJ + μ I) x = Jᵀ y` with an unrolled Cholesky factorisation.
fn normal_equations_solve(g: &mut Graph, j: &[Vec<Expr>], y: &[Expr], mu: f64) -> Vec<Expr> {
    let n = j[0].len();
    let (a, min_pivot) = gram_matrix(g, j, mu);
    let rhs: Vec<Expr> = (0..n)
        .map(|k| {
            let products: Vec<Expr> = j.iter().zip(y).map(|(row, &z)| g.mul(row[k], z)).collect();
            g.sum(&products)
        })
        .collect();
    cholesky_solve(g, &a, &rhs, min_pivot)
}

/// The lower triangle of `JᵀJ + μ I` (`a[r][c]` for `c ≤ r`), and the pivot floor
/// [`MIN_PIVOT`] as a node (created first, as the node order of the original helper).
pub(crate) fn gram_matrix(g: &mut Graph, j: &[Vec<Expr>], mu: f64) -> (Vec<Vec<Expr>>, Expr) {
    let n = j[0].len();
    let mu = g.constant(mu);
    let min_pivot = g.constant(MIN_PIVOT);
    let column = |k: usize| -> Vec<Expr> { j.iter().map(|row| row[k]).collect() };
    let mut a = vec![vec![g.zero(); n]; n];
    for r in 0..n {
        for c in 0..=r {
            let (cr, cc) = (column(r), column(c));
            let products: Vec<Expr> = cr.iter().zip(&cc).map(|(&x, &z)| g.mul(x, z)).collect();
            let s = g.sum(&products);
            a[r][c] = if r == c { g.add(s, mu) } else { s };
        }
    }
    (a, min_pivot)
}

/// Solves `A x = rhs` for the symmetric positive (semi)definite `A` given by its lower
/// triangle, with an unrolled Cholesky factorisation `A = L Lᵀ` whose pivots are clamped to
/// at least `min_pivot` (a singular `A` gives large but finite numbers, not NaN).
pub(crate) fn cholesky_solve(
    g: &mut Graph,
    a: &[Vec<Expr>],
    rhs: &[Expr],
    min_pivot: Expr,
) -> Vec<Expr> {
    let n = a.len();
    // A = L Lᵀ.
    let mut l = vec![vec![g.zero(); n]; n];
    for c in 0..n {
        let squares: Vec<Expr> = (0..c).map(|k| g.mul(l[c][k], l[c][k])).collect();
        let s = g.sum(&squares);
        let pivot = g.sub(a[c][c], s);
        let pivot = g.max(pivot, min_pivot);
        l[c][c] = g.sqrt(pivot);
        for r in c + 1..n {
            let products: Vec<Expr> = (0..c).map(|k| g.mul(l[r][k], l[c][k])).collect();
            let s = g.sum(&products);
            let num = g.sub(a[r][c], s);
            l[r][c] = g.div(num, l[c][c]);
        }
    }
    // L z = rhs, then Lᵀ x = z.
    let mut z = vec![g.zero(); n];
    for r in 0..n {
        let products: Vec<Expr> = (0..r).map(|k| g.mul(l[r][k], z[k])).collect();
        let s = g.sum(&products);
        let num = g.sub(rhs[r], s);
        z[r] = g.div(num, l[r][r]);
    }
    let mut x = vec![g.zero(); n];
    for r in (0..n).rev() {
        let products: Vec<Expr> = (r + 1..n).map(|k| g.mul(l[k][r], x[k])).collect();
        let s = g.sum(&products);
        let num = g.sub(z[r], s);
        x[r] = g.div(num, l[r][r]);
    }
    x
}

fn flat(rows: &[Vec<Expr>]) -> Vec<Expr> {
    rows.iter().flatten().copied().collect()
}

fn outputs(params: &[&Param], exprs: &[&[Expr]]) -> Vec<(String, Expr)> {
    params
        .iter()
        .zip(exprs)
        .flat_map(|(p, es)| p.element_names().into_iter().zip(es.iter().copied()))
        .collect()
}

/// Everything generated for `robot`; `source` is the description path as it should appear
/// in file headers (relative, `/`-separated).
pub fn robot_code(robot: &Robot, source: &str) -> Result<RobotCode, IrError> {
    let mut model = derive(robot);
    let (n, m) = (robot.n(), robot.m());
    let q_arg = Param::new("q", Shape::Vector(n), "generalized coordinates (m, rad)");
    let qd_arg = Param::new("qd", Shape::Vector(n), "their rates (m/s, rad/s)");
    let lengths = Param::new("lengths", Shape::Vector(m), "cable lengths l_i (m)");
    let j = Param::new("j", Shape::Matrix(m, n), "J, with l̇ = J q̇");
    let jd = Param::new("jd", Shape::Matrix(m, n), "J̇ = dJ/dt along q̇");

    // Extra symbols for FK and the velocity estimate.
    let measured = var_vector(&mut model.graph, "lengths", m);
    let ld = var_vector(&mut model.graph, "ld", m);
    let residual: Vec<Expr> = model
        .lengths
        .iter()
        .zip(&measured)
        .map(|(&l, &lm)| model.graph.sub(l, lm))
        .collect();
    let step = normal_equations_solve(&mut model.graph, &model.jacobian, &residual, FK_DAMPING);
    let q_next: Vec<Expr> = model
        .q
        .iter()
        .zip(&step)
        .map(|(&qk, &dk)| model.graph.sub(qk, dk))
        .collect();
    let velocity = normal_equations_solve(&mut model.graph, &model.jacobian, &ld, 0.0);

    let g = &model.graph;
    let mut functions = Vec::new();
    let mut function = |name: &str,
                        doc: &[&str],
                        args: Vec<Param>,
                        results: Vec<Param>,
                        exprs: Vec<&[Expr]>,
                        inputs: Vec<Expr>|
     -> Result<(), IrError> {
        let refs: Vec<&Param> = results.iter().collect();
        let program = Program::schedule(g, &inputs, &outputs(&refs, &exprs))?;
        functions.push(Function {
            name: name.into(),
            doc: doc.iter().map(|s| s.to_string()).collect(),
            args,
            results,
            program,
        });
        Ok(())
    };
    let jf = flat(&model.jacobian);
    let jdf = flat(&model.jacobian_rate);
    function(
        "cable_lengths",
        &["Cable lengths `l_i = |a_i − p − R(θ) b_i|` (eqs. 1, 4)."],
        vec![q_arg.clone()],
        vec![lengths.clone()],
        vec![&model.lengths],
        model.q.clone(),
    )?;
    function(
        "jacobian",
        &["The Jacobian J with `l̇ = J q̇`: row i is `−[r_iᵀ, (R b_i × r_i)ᵀ E(θ)]` (eqs. 3, 6)."],
        vec![q_arg.clone()],
        vec![j.clone()],
        vec![&jf],
        model.q.clone(),
    )?;
    function(
        "lengths_and_jacobian",
        &["Lengths and J together, sharing the square roots and the trigonometry."],
        vec![q_arg.clone()],
        vec![lengths.clone(), j.clone()],
        vec![&model.lengths, &jf],
        model.q.clone(),
    )?;
    let both: Vec<Expr> = model.q.iter().chain(&model.qd).copied().collect();
    function(
        "kinematics",
        &[
            "Lengths, J and J̇ together, sharing their subexpressions.",
            "J̇ by the chain rule: `d(R b)/dt = ω × R b`, `ṙ = (l̇ − r (r·l̇)) / l`, `Ė = Σ ∂E/∂θ_k θ̇_k`.",
        ],
        vec![q_arg.clone(), qd_arg.clone()],
        vec![lengths.clone(), j.clone(), jd],
        vec![&model.lengths, &jf, &jdf],
        both.clone(),
    )?;
    let mf = flat(&model.mass);
    function(
        "mass_matrix",
        &["Inertia matrix `M = blockdiag(m I₃, Eᵀ R I_b Rᵀ E)` from the kinetic energy (eq. 7)."],
        vec![q_arg.clone()],
        vec![Param::new("mass", Shape::Matrix(n, n), "M (kg, kg·m)")],
        vec![&mf],
        model.q.clone(),
    )?;
    let cf = flat(&model.coriolis);
    function(
        "coriolis",
        &[
            "Coriolis/centrifugal matrix from the Christoffel symbols of M (eq. 8); `Ṁ − 2C` is skew.",
        ],
        vec![q_arg.clone(), qd_arg.clone()],
        vec![Param::new(
            "c",
            Shape::Matrix(n, n),
            "C, with the force C q̇",
        )],
        vec![&cf],
        both,
    )?;
    function(
        "gravity",
        &[
            "Gravity load `G = (0, 0, m g, 0, 0, 0)` on the active coordinates (eq. 5, left-hand side).",
        ],
        vec![q_arg.clone()],
        vec![Param::new("g", Shape::Vector(n), "G (N, N·m)")],
        vec![&model.gravity],
        model.q.clone(),
    )?;
    if let Some(v) = &model.null_space {
        function(
            "null_space",
            &[
                "A vector spanning null(Jᵀ) for redundancy 1: `v_i = (−1)^i det J_{−i}`, so `Jᵀ v = 0`.",
                "Not normalised; zero only where J loses rank.",
            ],
            vec![q_arg.clone()],
            vec![Param::new("v", Shape::Vector(m), "the null-space vector")],
            vec![v],
            model.q.clone(),
        )?;
    }
    let fk_inputs: Vec<Expr> = model.q.iter().chain(&measured).copied().collect();
    function(
        "fk_step",
        &[
            "One Gauss–Newton step of forward kinematics with Levenberg damping μ:",
            "`q ← q − (JᵀJ + μI)⁻¹ Jᵀ (l(q) − l_meas)`, unrolled Cholesky.",
        ],
        vec![
            q_arg.clone(),
            Param::new("lengths", Shape::Vector(m), "measured cable lengths (m)"),
        ],
        vec![Param::new("q_next", Shape::Vector(n), "the improved pose")],
        vec![&q_next],
        fk_inputs,
    )?;
    let vel_inputs: Vec<Expr> = model.q.iter().chain(&ld).copied().collect();
    function(
        "velocity",
        &["Velocity estimate `q̇ = J⁺ l̇ = (JᵀJ)⁻¹ Jᵀ l̇` from measured cable rates."],
        vec![
            q_arg,
            Param::new("ld", Shape::Vector(m), "measured cable rates l̇ (m/s)"),
        ],
        vec![Param::new("qd", Shape::Vector(n), "estimated rates")],
        vec![&velocity],
        vel_inputs,
    )?;

    // Force redistribution, redundancy 1: the closed form of `crate::solver` (its own graph).
    if m == n + 1 {
        functions.push(crate::solver::redistribution_function(
            n,
            m,
            &robot.redistribution_weights(),
        )?);
        functions.push(crate::solver::closed_form_function(n, m)?);
    }

    // The controller's parts (crate::control): observer and laws, drive layer, cable rates.
    functions.extend(crate::control::law_functions(&mut model, robot)?);
    functions.extend(crate::control::drive_functions(&mut model, robot)?);
    functions.push(crate::control::plausibility_function(&mut model, robot)?);
    let controller = Some(controller_defaults(robot));

    Ok(RobotCode {
        robot: robot.name.clone(),
        module: robot.name.replace('-', "_"),
        source: source.to_string(),
        source_hash: robot.source_hash,
        n,
        m,
        coordinates: robot
            .dof
            .coordinate_names()
            .iter()
            .map(|s| s.to_string())
            .collect(),
        constants: vec![
            ("mass".into(), robot.mass, "Body mass (kg).".into()),
            (
                "gravity".into(),
                robot.gravity,
                "Gravitational acceleration (m/s²), along −z.".into(),
            ),
            (
                "u_min".into(),
                robot.limits.u_min,
                "Default lower cable-force limit (N).".into(),
            ),
            (
                "u_max".into(),
                robot.limits.u_max,
                "Default upper cable-force limit (N).".into(),
            ),
            (
                "period".into(),
                robot.control.period,
                "Default control period (s).".into(),
            ),
            (
                "fk_damping".into(),
                FK_DAMPING,
                "Levenberg damping μ of `fk_step`.".into(),
            ),
        ],
        vector_constants: vec![(
            "redistribution_weights".into(),
            robot.redistribution_weights(),
            format!(
                "Weights W of the redistribution fallback's wrench error `‖W (Jᵀu + w)‖`: 1 for \
                 forces, the characteristic length L = {} m for moments \
                 (docs/redistribution.md, \"Weighting\").",
                robot.characteristic_length()
            ),
        )],
        functions,
        controller,
    })
}

/// The generated controller's defaults, from the description.
fn controller_defaults(robot: &Robot) -> crate::codegen::ControllerDefaults {
    let g = &robot.gains;
    let rho_bar: Vec<f64> = g
        .epsilon_bar
        .iter()
        .zip(&g.gamma_bar)
        .map(|(e, c)| e + c)
        .collect();
    let d = &robot.drive;
    let max_cable_speed = d.max_motor_speed / d.gear_ratio * d.effective_radius();
    let v = |name: &str, values: &[f64], doc: &str| {
        (name.to_string(), values.to_vec(), doc.to_string())
    };
    let s = |name: &str, value: f64, doc: &str| (name.to_string(), value, doc.to_string());
    let c = &robot.compliance;
    let robust = robot.control.mode == taut_model::Mode::Robust;
    crate::codegen::ControllerDefaults {
        integral_law: robot.control.law == taut_model::Law::Integral,
        robust,
        robust_slack_floor: c.slack_floor,
        robust_observer_measured: c.observer_measured,
        home: robot.home_coordinates(),
        vectors: vec![
            v("alpha", &g.alpha, "α of S (eq. 18)."),
            v("beta", &g.beta, "β of S (eq. 18)."),
            v("alpha_bar", &g.alpha_bar, "ᾱ of S̄ (eq. 24)."),
            v("beta_bar", &g.beta_bar, "β̄ of S̄ (eq. 24)."),
            v("beta1", &g.beta1, "Observer gain β₁ (eq. 14)."),
            v("beta2", &g.beta2, "Observer gain β₂ (eq. 14)."),
            v("rho_bar", &rho_bar, "ρ̄ = ε̄ + γ̄ (eq. 31)."),
            v(
                "k1",
                &g.k1,
                "K₁ of law A (not in the paper: the description's choice).",
            ),
            v(
                "k2",
                &g.k2,
                "K₂ of law A (not in the paper: the description's choice).",
            ),
            v(
                "stiffness",
                &c.stiffness,
                "Law C: compliance stiffness K (N/m, N·m/rad).",
            ),
            v(
                "damping_ratio",
                &c.damping_ratio,
                "Law C: compliance damping ratio ζ.",
            ),
            v(
                "bandwidth",
                &c.bandwidth,
                "Law C: tracking bandwidth ω (rad/s).",
            ),
        ],
        scalars: vec![
            s("gamma1", g.gamma1, "Terminal exponent γ₁."),
            s("gamma2", g.gamma2, "Terminal exponent γ₂."),
            s("rho", g.rho, "Exponent ρ of law A."),
            s(
                "unit",
                robot.control.sliding_length_unit.metres(),
                "Metres per length unit of the sliding surfaces.",
            ),
            s(
                "force_kp",
                d.force_kp,
                "Force PI proportional gain ((m/s)/N).",
            ),
            s(
                "force_ki",
                d.force_ki,
                "Force PI integral gain ((m/s)/(N·s)).",
            ),
            s(
                "max_cable_speed",
                max_cable_speed,
                "Cable speed limit (m/s): the motor speed limit through the drum.",
            ),
            s(
                "slack_floor",
                if robust { c.slack_floor } else { 0.0 },
                "Slack floor of the drive layer (N), 0: off (the paper mode).",
            ),
            s(
                "observer_measured",
                if robust && c.observer_measured {
                    1.0
                } else {
                    0.0
                },
                "1: the observer sees the load cells, 0: the commanded forces (the paper mode).",
            ),
        ],
    }
}
