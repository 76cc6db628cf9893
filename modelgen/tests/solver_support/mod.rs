//! Shared helpers of the redistribution solver tests (`solver_*.rs`): robots, random
//! problems, the KKT check, an independent brute-force feasibility margin, and adapters
//! that run the generated closed form (IR interpreter) and the core solver on dynamic data.

#![allow(dead_code)] // each test file uses a different subset

use nalgebra::{DMatrix, DVector};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use std::path::Path;
use taut_core::redistribution::{self as core_solver, ActiveSet, RedistributionStatus};
use taut_model::redistribution::{self as reference, QpSettings};
use taut_model::{Limits, Robot, dynamics, kinematics};
use taut_modelgen::codegen::Function;

/// The robots of `robots/`, loaded from their descriptions.
pub fn robot(name: &str) -> Robot {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    taut_model::load(&root.join(format!("robots/{name}.toml"))).expect("loads")
}

/// The two paper robots (redundancy 1).
pub fn paper_robots() -> Vec<Robot> {
    vec![robot("paper-config1"), robot("paper-config2")]
}

/// Every robot of redundancy 1: the paper robots and the 7-cable spatial robot.
pub fn redundancy_one_robots() -> Vec<Robot> {
    vec![
        robot("paper-config1"),
        robot("paper-config2"),
        robot("spatial-7"),
    ]
}

/// The scaling robots of `robots/` with redundancy above 2: planar 6 and 8 cables (r = 3,
/// 5), spatial 12 cables (r = 6).
pub fn high_redundancy_robots() -> Vec<Robot> {
    vec![robot("planar-6"), robot("planar-8"), robot("spatial-12")]
}

/// A seeded generator.
pub fn rng(seed: u64) -> SmallRng {
    SmallRng::seed_from_u64(seed)
}

/// A number from `$TAUT_<name>` or `default` (to run the long versions of a test).
pub fn count(name: &str, default: usize) -> usize {
    std::env::var(format!("TAUT_{name}"))
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

/// A random pose across the robot's frame: positions uniform within ±60 % of the anchors'
/// half-extent around the frame centre (the paper frame: x ±0.33 m, z 0.24…0.98 m),
/// angles within ±0.4 rad. Kinematics hold everywhere there; J is ill-conditioned near the
/// edges, which the problems should see too.
pub fn random_pose(robot: &Robot, rng: &mut SmallRng) -> Vec<f64> {
    let (mut lo, mut hi) = ([f64::MAX; 3], [f64::MIN; 3]);
    for c in &robot.cables {
        for k in 0..3 {
            lo[k] = lo[k].min(c.anchor[k]);
            hi[k] = hi[k].max(c.anchor[k]);
        }
    }
    let mut pose = [0.0; 6];
    for k in 0..3 {
        let (centre, half) = ((lo[k] + hi[k]) / 2.0, (hi[k] - lo[k]) / 2.0);
        pose[k] = centre + 0.6 * half * rng.random_range(-1.0..1.0);
    }
    for v in pose.iter_mut().skip(3) {
        *v = rng.random_range(-0.4..0.4);
    }
    robot.coordinates(&pose)
}

/// J at a random pose.
pub fn random_jacobian(robot: &Robot, rng: &mut SmallRng) -> DMatrix<f64> {
    kinematics::jacobian(robot, &random_pose(robot, rng))
}

/// `w = −Jᵀ u`.
pub fn wrench_of(j: &DMatrix<f64>, u: &[f64]) -> DVector<f64> {
    -(j.transpose() * DVector::from_column_slice(u))
}

/// How a feasible problem is built: `w = −Jᵀu*` with u* drawn as said.
#[derive(Clone, Copy, Debug)]
pub enum Draw {
    /// u* uniform in `[u_min, u_max]`.
    Interior,
    /// u* uniform in the box, then 1 to r + 1 random cables exactly at a random bound.
    Boundary,
    /// u* uniform in `[u_min − 60, u_max + 60]` N: feasible or not.
    Wide,
}

/// A target `u*` (the wrench is `−Jᵀu*`).
pub fn target(m: usize, r: usize, limits: Limits, draw: Draw, rng: &mut SmallRng) -> Vec<f64> {
    let (lo, hi) = (limits.u_min, limits.u_max);
    let mut u: Vec<f64> = match draw {
        Draw::Interior | Draw::Boundary => (0..m).map(|_| rng.random_range(lo..hi)).collect(),
        Draw::Wide => (0..m)
            .map(|_| rng.random_range(lo - 60.0..hi + 60.0))
            .collect(),
    };
    if let Draw::Boundary = draw {
        let count = rng.random_range(1..=r + 1);
        for _ in 0..count {
            let i = rng.random_range(0..m);
            u[i] = if rng.random_bool(0.5) { lo } else { hi };
        }
    }
    u
}

/// `F = max(|u_min|, |u_max|)`, the force scale of every tolerance.
pub fn force_scale(limits: Limits) -> f64 {
    limits.u_min.abs().max(limits.u_max.abs())
}

/// The KKT residuals of forces `u` for `(J, w, box)`, each scaled to be dimensionless.
#[derive(Clone, Copy, Debug, Default)]
pub struct Kkt {
    /// `‖Jᵀu + w‖∞ / (‖w‖∞ + F ‖J‖₁)` (‖J‖₁: largest column sum of |J_ik|).
    pub equality: f64,
    /// `max_i max(u_min − u_i, u_i − u_max, 0) / F`.
    pub bounds: f64,
    /// `‖u − clamp(J λ, u_min, u_max)‖∞ / F`, λ the least-squares solution of
    /// `J_F λ = u_F` on the free cables (farther than 1e-12·F from both bounds). With fewer
    /// free cables than coordinates λ is not determined by them; then the residual of the
    /// multiplier problem instead ([`multiplier_residual`]).
    pub optimality: f64,
    /// Number of free cables.
    pub free: usize,
}

impl Kkt {
    /// The largest of the three residuals.
    pub fn max(&self) -> f64 {
        self.equality.max(self.bounds).max(self.optimality)
    }
}

/// The KKT residuals (module `taut_model::redistribution`: `u_i = clamp((Jλ)_i)`).
pub fn kkt(j: &DMatrix<f64>, w: &DVector<f64>, u: &[f64], limits: Limits) -> Kkt {
    let (m, n) = j.shape();
    let f = force_scale(limits);
    let uv = DVector::from_column_slice(u);
    let j_norm = (0..n)
        .map(|k| j.column(k).iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let equality = (j.transpose() * &uv + w).amax() / (w.amax() + f * j_norm);
    let bounds = u
        .iter()
        .map(|&x| (limits.u_min - x).max(x - limits.u_max).max(0.0))
        .fold(0.0, f64::max)
        / f;
    // Active bounds are exact (both solvers clamp), so only rounding-level distances count
    // as "at the bound".
    let band = 1e-12 * f;
    let free: Vec<usize> = (0..m)
        .filter(|&i| u[i] > limits.u_min + band && u[i] < limits.u_max - band)
        .collect();
    let optimality = if free.len() >= n {
        clamp_residual(j, u, &free, limits)
    } else {
        multiplier_residual(j, u, &free, limits)
    } / f;
    Kkt {
        equality,
        bounds,
        optimality,
        free: free.len(),
    }
}

/// The least-squares solution of `a x = b` by Householder QR (nalgebra's SVD loses about
/// six digits on these matrices), `None` when the columns are numerically dependent.
pub fn least_squares(a: &DMatrix<f64>, b: &DVector<f64>) -> Option<DVector<f64>> {
    let (rows, cols) = a.shape();
    if rows < cols {
        return None;
    }
    let qr = a.clone().qr();
    let (q, r) = (qr.q(), qr.r());
    let diagonal = r.diagonal().map(f64::abs);
    if diagonal.min() <= 1e-12 * diagonal.max().max(f64::MIN_POSITIVE) {
        return None;
    }
    r.solve_upper_triangular(&(q.transpose() * b))
}

/// `‖u − clamp(J λ)‖∞` with λ the least-squares solution on the free cables.
pub fn clamp_residual(j: &DMatrix<f64>, u: &[f64], free: &[usize], limits: Limits) -> f64 {
    let (m, n) = j.shape();
    let jf = DMatrix::from_fn(free.len(), n, |a, k| j[(free[a], k)]);
    let uf = DVector::from_iterator(free.len(), free.iter().map(|&i| u[i]));
    let Some(lambda) = least_squares(&jf, &uf) else {
        return f64::INFINITY;
    };
    let jl = j * lambda;
    (0..m)
        .map(|i| (u[i] - jl[i].clamp(limits.u_min, limits.u_max)).abs())
        .fold(0.0, f64::max)
}

/// The stationarity residual `min ‖u − J λ + Σ_{a upper} μ_a e_a − Σ_{a lower} μ_a e_a‖∞`
/// over λ and `μ ≥ 0` supported on the cables at a bound (the Lagrangian condition of
/// `taut_model::redistribution`), by brute force over the supports: the non-negative
/// least-squares optimum is the plain least-squares solution on its support.
pub fn multiplier_residual(j: &DMatrix<f64>, u: &[f64], free: &[usize], limits: Limits) -> f64 {
    let (m, n) = j.shape();
    let active: Vec<usize> = (0..m).filter(|i| !free.contains(i)).collect();
    let target = DVector::from_column_slice(u);
    let mut best = f64::INFINITY;
    for mask in 0u32..(1 << active.len()) {
        let support: Vec<usize> = (0..active.len()).filter(|b| mask >> b & 1 == 1).collect();
        let a = DMatrix::from_fn(m, n + support.len(), |i, c| {
            if c < n {
                j[(i, c)]
            } else {
                let cable = active[support[c - n]];
                let upper = (u[cable] - limits.u_max).abs() < (u[cable] - limits.u_min).abs();
                match (i == cable, upper) {
                    (false, _) => 0.0,
                    (true, true) => -1.0,
                    (true, false) => 1.0,
                }
            }
        });
        let Some(x) = least_squares(&a, &target) else {
            continue; // dependent columns: not the support of a basic solution
        };
        if x.iter().skip(n).all(|&mu| mu >= 0.0) {
            best = best.min((&target - &a * &x).amax());
        }
    }
    best
}

/// The feasibility margin `t* = min over u with −Jᵀu = w of max_i (bound violation of u_i)`
/// (negative: the slack of the most feasible solution), by brute force, independent of
/// both solvers: `u = u_p + B z` with `u_p` from a (nalgebra) QR factorisation and `B` an
/// orthonormal null basis from the symmetric eigendecomposition of the projector `I − Q Qᵀ`; the LP
/// `min t s.t. (violation lines of z) ≤ t` in `(z, t)` is bounded (each cable's two lines sum
/// to `u_min − u_max`) and its epigraph is pointed, so the optimum is attained at a vertex
/// where r + 1 lines meet: every (r + 1)-subset of the 2m lines is solved and the smallest
/// maximum violation at the solutions is `t*`.
pub fn margin(j: &DMatrix<f64>, w: &DVector<f64>, limits: Limits) -> f64 {
    Margin::new(j).at(w, limits)
}

/// [`margin`] for many wrenches at one J: the null basis and the inverses of the vertex
/// systems depend on J only.
pub struct Margin {
    q: DMatrix<f64>,
    r_factor: DMatrix<f64>,
    /// Row i: the i-th row of the null basis (r entries).
    basis: Vec<Vec<f64>>,
    /// Every nonsingular (r + 1)-subset of the 2m lines with the row-major inverse of its
    /// system `[s_k, −1] (z, t) = −c_k`.
    vertices: Vec<(Vec<usize>, Vec<f64>)>,
}

impl Margin {
    /// The null basis and the vertex systems at J.
    pub fn new(j: &DMatrix<f64>) -> Margin {
        let (m, n) = j.shape();
        let r = m - n;
        // J = Q R (thin): u_p = −Q R⁻ᵀ w, the projector onto null(Jᵀ) is I − Q Qᵀ.
        let qr = j.clone().qr();
        let (q, r_factor) = (qr.q(), qr.r());
        let projector = DMatrix::identity(m, m) - &q * q.transpose();
        let eigen = projector.symmetric_eigen();
        let mut order: Vec<usize> = (0..m).collect();
        order.sort_by(|&a, &b| eigen.eigenvalues[b].total_cmp(&eigen.eigenvalues[a]));
        let basis: Vec<Vec<f64>> = (0..m)
            .map(|i| (0..r).map(|c| eigen.eigenvectors[(i, order[c])]).collect())
            .collect();
        let slope = |k: usize, c: usize| {
            let s = basis[k / 2][c];
            if k % 2 == 0 { s } else { -s }
        };
        let mut vertices = Vec::new();
        let mut subset: Vec<usize> = (0..=r).collect();
        'subsets: loop {
            let a = DMatrix::from_fn(r + 1, r + 1, |row, col| {
                if col < r {
                    slope(subset[row], col)
                } else {
                    -1.0
                }
            });
            if let Some(inverse) = a.try_inverse()
                && inverse.iter().all(|v| v.is_finite() && v.abs() < 1e12)
            {
                let flat = (0..=r)
                    .flat_map(|row| (0..=r).map(move |col| (row, col)))
                    .map(|(row, col)| inverse[(row, col)])
                    .collect();
                vertices.push((subset.clone(), flat));
            }
            // Next subset in lexicographic order.
            let mut k = r + 1;
            loop {
                if k == 0 {
                    break 'subsets;
                }
                k -= 1;
                if subset[k] < 2 * m - (r + 1) + k {
                    subset[k] += 1;
                    for l in k + 1..=r {
                        subset[l] = subset[l - 1] + 1;
                    }
                    break;
                }
            }
        }
        Margin {
            q,
            r_factor,
            basis,
            vertices,
        }
    }

    /// t* for the wrench `w` and the box `limits`.
    pub fn at(&self, w: &DVector<f64>, limits: Limits) -> f64 {
        let (m, r) = (self.basis.len(), self.basis[0].len());
        let y = self
            .r_factor
            .transpose()
            .solve_lower_triangular(w)
            .expect("J has full column rank");
        let u_p = -(&self.q * y);
        // Line k = 2i (upper bound of cable i) or 2i + 1 (lower): violation s_k·z + c_k.
        let intercept = |k: usize| {
            if k % 2 == 0 {
                u_p[k / 2] - limits.u_max
            } else {
                limits.u_min - u_p[k / 2]
            }
        };
        let intercepts: Vec<f64> = (0..2 * m).map(intercept).collect();
        let worst = |z: &[f64]| -> f64 {
            (0..m)
                .map(|i| {
                    let s: f64 = self.basis[i].iter().zip(z).map(|(a, b)| a * b).sum();
                    (s + intercepts[2 * i]).max(-s + intercepts[2 * i + 1])
                })
                .fold(f64::NEG_INFINITY, f64::max)
        };
        let mut best = worst(&vec![0.0; r]);
        let mut z = vec![0.0; r + 1];
        for (subset, inverse) in &self.vertices {
            for (row, zr) in z.iter_mut().enumerate() {
                *zr = (0..=r)
                    .map(|col| -inverse[row * (r + 1) + col] * intercepts[subset[col]])
                    .sum();
            }
            best = best.min(worst(&z[..r]));
        }
        best
    }
}

/// The generated closed form, interpreted: `(u, status)`.
pub fn closed_form(
    function: &Function,
    j: &DMatrix<f64>,
    w: &DVector<f64>,
    limits: Limits,
) -> (Vec<f64>, RedistributionStatus) {
    let (m, n) = j.shape();
    let mut input = Vec::with_capacity(m * n + n + 2);
    for i in 0..m {
        for k in 0..n {
            input.push(j[(i, k)]);
        }
    }
    input.extend(w.iter());
    input.extend([limits.u_min, limits.u_max]);
    let mut out = function.program.eval(&input);
    let status = RedistributionStatus::from_code(out[m]).expect("status is 0, 1 or 2");
    out.truncate(m);
    (out, status)
}

/// The characteristic length used for the core solver's fallback weights in these tests
/// (the closed-form cross-checks compare feasible results and statuses only).
pub const FALLBACK_LENGTH: f64 = 0.15;

/// The fallback weights of `core_fixed` for `dof` (characteristic length
/// [`FALLBACK_LENGTH`]), for closed forms that must match it.
pub fn test_weights(dof: taut_core::Dof) -> Vec<f64> {
    (0..dof.n())
        .map(|k| {
            if dof.is_angle(k) {
                FALLBACK_LENGTH
            } else {
                1.0
            }
        })
        .collect()
}

/// The core solver's result on dynamic data.
#[derive(Clone, Debug)]
pub struct CoreResult {
    pub u: Vec<f64>,
    pub status: RedistributionStatus,
    pub iterations: u32,
}

/// Runs `taut_core::redistribution::redistribute::<M, N>`; `warm` is the caller's active
/// set (for `M` cables).
pub fn core_fixed<const M: usize, const N: usize>(
    j: &DMatrix<f64>,
    w: &DVector<f64>,
    limits: Limits,
    warm: &mut ActiveSet<M>,
) -> CoreResult {
    assert_eq!(j.shape(), (M, N));
    let ja: [[f64; N]; M] = std::array::from_fn(|i| std::array::from_fn(|k| j[(i, k)]));
    let wa: [f64; N] = std::array::from_fn(|k| w[k]);
    let weights = core_solver::wrench_weights::<N>(
        if N == 3 {
            taut_core::Dof::PlanarXz
        } else {
            taut_core::Dof::Spatial
        },
        FALLBACK_LENGTH,
    );
    let r = core_solver::redistribute(&ja, &wa, limits.u_min, limits.u_max, &weights, warm);
    CoreResult {
        u: r.u.to_vec(),
        status: r.status,
        iterations: r.iterations,
    }
}

/// A cold-start core solve for the dimensions of the robots in `robots/`.
pub fn core_cold(j: &DMatrix<f64>, w: &DVector<f64>, limits: Limits) -> CoreResult {
    Warm::new(j.nrows()).solve(j, w, limits)
}

/// A warm-started core solve: the caller keeps one `Warm` per robot. One variant per cable
/// count of the robots in `robots/` (4, 6, 7, 8, 12).
pub enum Warm {
    M4(ActiveSet<4>),
    M6(ActiveSet<6>),
    M7(ActiveSet<7>),
    M8(ActiveSet<8>),
    M12(ActiveSet<12>),
}

impl Warm {
    /// A cold active set for `m` cables.
    pub fn new(m: usize) -> Warm {
        match m {
            4 => Warm::M4(ActiveSet::new()),
            6 => Warm::M6(ActiveSet::new()),
            7 => Warm::M7(ActiveSet::new()),
            8 => Warm::M8(ActiveSet::new()),
            12 => Warm::M12(ActiveSet::new()),
            m => panic!("no core instance for {m} cables"),
        }
    }

    /// A cold active set for `robot`.
    pub fn for_robot(robot: &Robot) -> Warm {
        Warm::new(robot.m())
    }

    /// Solves, warm-started from and updating this active set.
    pub fn solve(&mut self, j: &DMatrix<f64>, w: &DVector<f64>, limits: Limits) -> CoreResult {
        match (self, j.ncols()) {
            (Warm::M4(a), 3) => core_fixed::<4, 3>(j, w, limits, a),
            (Warm::M6(a), 3) => core_fixed::<6, 3>(j, w, limits, a),
            (Warm::M7(a), 6) => core_fixed::<7, 6>(j, w, limits, a),
            (Warm::M8(a), 3) => core_fixed::<8, 3>(j, w, limits, a),
            (Warm::M8(a), 6) => core_fixed::<8, 6>(j, w, limits, a),
            (Warm::M12(a), 6) => core_fixed::<12, 6>(j, w, limits, a),
            (_, n) => panic!("no core instance for {} × {n}", j.nrows()),
        }
    }
}

/// The reference (clarabel, tightened tolerances): forces and status.
pub fn clarabel(
    j: &DMatrix<f64>,
    w: &DVector<f64>,
    limits: Limits,
) -> (Vec<f64>, reference::RedistributionStatus) {
    let r = reference::redistribute(j, w, limits, &QpSettings::default());
    (r.forces.iter().copied().collect(), r.status)
}

/// `max_i |a_i − b_i|`.
pub fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Whether every force is finite and inside the box.
pub fn in_box(u: &[f64], limits: Limits) -> bool {
    u.iter()
        .all(|&x| x.is_finite() && x >= limits.u_min && x <= limits.u_max)
}

/// Random inputs far outside any robot: J entries `±10^e`, e ∈ [−8, 8], some exact zeros,
/// wrenches up to 1e300, limits anywhere (u_min ≤ u_max, sometimes equal).
pub fn wild_problem(
    m: usize,
    n: usize,
    rng: &mut SmallRng,
) -> (DMatrix<f64>, DVector<f64>, Limits) {
    let magnitude = |rng: &mut SmallRng, lo: f64, hi: f64| {
        let sign = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        sign * 10f64.powf(rng.random_range(lo..hi))
    };
    let j = DMatrix::from_fn(m, n, |_, _| {
        if rng.random_bool(0.05) {
            0.0
        } else {
            magnitude(rng, -8.0, 8.0)
        }
    });
    let w_exp = rng.random_range(-3.0..300.0);
    let w = DVector::from_fn(n, |_, _| magnitude(rng, -3.0, w_exp));
    let a = magnitude(rng, -3.0, 6.0);
    let b = if rng.random_bool(0.1) {
        a
    } else {
        magnitude(rng, -3.0, 6.0)
    };
    (
        j,
        w,
        Limits {
            u_min: a.min(b),
            u_max: a.max(b),
        },
    )
}

/// Problems near and beyond the wrench-feasible boundary: `Wide` targets, 10× the static
/// load, and wrenches on the segment between a feasible and an infeasible one, placed at
/// `t* = ±2·10⁻⁹ F … ±10⁻⁵ F` from the boundary by bisection on the margin.
pub fn boundary_problems(
    robot: &Robot,
    count: usize,
    rng: &mut SmallRng,
) -> Vec<(DMatrix<f64>, DVector<f64>)> {
    let scale = force_scale(robot.limits);
    let r = robot.redundancy();
    let mut out = Vec::with_capacity(count);
    while out.len() < count {
        let q = random_pose(robot, rng);
        let j = kinematics::jacobian(robot, &q);
        match out.len() % 3 {
            0 => out.push((
                j.clone(),
                wrench_of(&j, &target(robot.m(), r, robot.limits, Draw::Wide, rng)),
            )),
            1 => out.push((j.clone(), dynamics::static_wrench(robot, &q) * 10.0)),
            _ => {
                let inside =
                    wrench_of(&j, &target(robot.m(), r, robot.limits, Draw::Interior, rng));
                let outside = wrench_of(&j, &target(robot.m(), r, robot.limits, Draw::Wide, rng));
                let oracle = Margin::new(&j);
                if oracle.at(&outside, robot.limits) <= 0.0 {
                    continue;
                }
                let at = |s: f64| &inside * (1.0 - s) + &outside * s;
                let offset = 10f64.powf(rng.random_range(-8.7..-5.0)) * scale;
                let goal = if rng.random_bool(0.5) {
                    offset
                } else {
                    -offset
                };
                // t*(w(s)) is convex in s, negative at 0 and positive at 1: bisect t* = goal.
                let (mut a, mut b) = (0.0, 1.0);
                for _ in 0..48 {
                    let mid = 0.5 * (a + b);
                    if oracle.at(&at(mid), robot.limits) < goal {
                        a = mid;
                    } else {
                        b = mid;
                    }
                }
                out.push((j.clone(), at(0.5 * (a + b))));
            }
        }
    }
    out
}

/// Samples a small circle around home (in x–z, with y, pitch and yaw wobbles) and solves for the
/// static load at each point: `(J_k, w_k, u_k)`.
pub fn circle(
    robot: &Robot,
    radius: f64,
    samples: usize,
    mut solve: impl FnMut(&DMatrix<f64>, &DVector<f64>) -> (Vec<f64>, RedistributionStatus),
) -> Vec<(DMatrix<f64>, DVector<f64>, Vec<f64>)> {
    let home = robot.home_coordinates();
    let mut out = Vec::with_capacity(samples + 1);
    for k in 0..=samples {
        let phase = 2.0 * std::f64::consts::PI * k as f64 / samples as f64;
        let mut pose = robot.pose(&home);
        pose[0] += radius * phase.cos();
        pose[2] += radius * phase.sin();
        pose[4] += 0.2 * radius * (2.0 * phase).sin();
        // Inactive for the planar robots (dropped by `coordinates`).
        pose[1] += 0.5 * radius * (2.0 * phase).cos();
        pose[5] += 0.1 * radius * phase.sin();
        let q = robot.coordinates(&pose);
        let j = kinematics::jacobian(robot, &q);
        let w = dynamics::static_wrench(robot, &q);
        let (u, status) = solve(&j, &w);
        assert_eq!(
            status,
            RedistributionStatus::Solved,
            "{} at {q:?}",
            robot.name
        );
        out.push((j, w, u));
    }
    out
}

/// The Lipschitz estimate along a sampled path and its justified bound.
///
/// `L_k = ‖Δu‖₂ / (‖Δw‖₂ + √m F ‖ΔJ‖_F)` between successive samples. For a fixed active set
/// the optimum is `u_F = −(J_Fᵀ)⁺ (w + J_Aᵀ u_A)`, `u_A` at the bounds, so to first order
/// `‖Δu‖₂ ≤ (‖Δw‖₂ + (1 + √2 κ) ‖ΔJ‖₂ ‖u‖₂) / σ` (Wedin's bound
/// `‖Δ X⁺‖ ≤ √2 ‖X⁺‖² ‖ΔX‖`), σ and κ the smallest singular value and the condition number of
/// `J_F`. With `‖u‖₂ ≤ √m F` that is `L ≤ (1 + √2 κ) / σ`; the solution is continuous and
/// piecewise of this form, so the largest per-sample value bounds the whole path.
pub fn lipschitz(path: &[(DMatrix<f64>, DVector<f64>, Vec<f64>)], limits: Limits) -> (f64, f64) {
    let f = force_scale(limits);
    let m = path[0].0.nrows() as f64;
    let mut estimate: f64 = 0.0;
    let mut bound: f64 = 0.0;
    for pair in path.windows(2) {
        let ((j0, w0, u0), (j1, w1, u1)) = (&pair[0], &pair[1]);
        let du = DVector::from_column_slice(u1) - DVector::from_column_slice(u0);
        let change = (w1 - w0).norm() + m.sqrt() * f * (j1 - j0).norm();
        estimate = estimate.max(du.norm() / change);
        for (j, u) in [(j0, u0), (j1, u1)] {
            let free: Vec<usize> = (0..u.len())
                .filter(|&i| u[i] > limits.u_min + 1e-9 * f && u[i] < limits.u_max - 1e-9 * f)
                .collect();
            let jf = DMatrix::from_fn(free.len(), j.ncols(), |a, k| j[(free[a], k)]);
            let s = jf.singular_values();
            let (smax, smin) = (s.max(), s.min());
            bound = bound.max((1.0 + 2f64.sqrt() * smax / smin) / smin);
        }
    }
    (estimate, bound)
}
