//! Force redistribution (eqs. 34–36, Table I; controller-math.md "Force redistribution").
//!
//! Given the Jacobian `J` (m × n) and the wrench `w` (n) that the cables must realise,
//!
//! ```text
//! u_s = argmin ½‖u‖²   s.t.   −Jᵀ u = w,   u_min ≤ u_i ≤ u_max          (eq. 34–36)
//! ```
//!
//! This is the reference solver: a general interior-point QP (clarabel) with tolerances
//! tightened far beyond its defaults, no structure exploited. The generated solvers
//! (closed form for redundancy 1, fixed-dimension active set otherwise) are tested
//! against it.
//!
//! Optimality conditions, for the tests and for readers: with multipliers λ (n) of the
//! wrench equation, the Lagrangian stationarity `u − J λ + μ_max − μ_min = 0`, `μ ≥ 0`,
//! complementarity, is equivalent to
//!
//! ```text
//! u_i = clamp((J λ)_i, u_min, u_max)   for every cable i,
//! ```
//!
//! i.e. every cable strictly inside the box has `u_i = (J λ)_i`, a cable at `u_max` has
//! `(J λ)_i ≥ u_max` and a cable at `u_min` has `(J λ)_i ≤ u_min`. The objective is
//! strictly convex, so a feasible `u` with such a λ is the unique optimum.
//!
//! When no `u` in the box realises `w` (outside the wrench-feasible set) the status says so
//! and the forces are the **fallback**: the box-constrained least-squares compromise
//! `argmin ½‖Jᵀu + w‖² + ½ε‖u‖²` over `u_min ≤ u ≤ u_max` (ε = [`QpSettings::fallback_regularisation`]
//! times the largest squared singular value of J; the small ε picks, among the
//! residual minimisers, approximately the least-norm one). Should that QP fail too, the
//! forces are the least-norm solution of `−Jᵀu = w` (SVD pseudo-inverse) clamped into the
//! box, and if even that is not finite (non-finite input), every cable at `u_min`. The
//! forces are therefore always finite and inside `[u_min, u_max]`.

use crate::robot::Limits;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, ZeroConeT,
};
use nalgebra::{DMatrix, DVector};

/// Outcome of a redistribution.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RedistributionStatus {
    /// The QP was solved: the forces lie in `[u_min, u_max]`, realise the wrench
    /// (`‖Jᵀu + w‖∞ ≤` [`QpSettings::wrench_tolerance`]) and are optimal to the solver's
    /// tolerances.
    Solved,
    /// The wrench is outside the wrench-feasible set at this pose: no forces in
    /// `[u_min, u_max]` realise it (the solver found a certificate of primal
    /// infeasibility). The forces are the documented fallback (module docs).
    Infeasible,
    /// The solver stopped without a usable answer (iteration limit, numerical trouble, a
    /// solution that fails the wrench check, or non-finite input). Feasibility is unknown;
    /// the forces are the documented fallback (module docs).
    SolverFailure,
}

/// Cable forces from the redistribution and how they were obtained.
#[derive(Clone, Debug, PartialEq)]
pub struct Redistribution {
    /// Cable forces `u` (m entries), N; always finite and inside `[u_min, u_max]`.
    pub forces: DVector<f64>,
    /// Whether `forces` is the optimum of eq. (34–36) or a fallback.
    pub status: RedistributionStatus,
    /// Interior-point iterations of the main QP (the fallback's are not counted).
    pub iterations: u32,
}

/// Tolerances of the reference QP.
///
/// Clarabel's defaults are 1e-8 on the duality gap and the feasibility residuals; the
/// reference wants the optimum to near machine precision, so the defaults here are 1e-12
/// (still reliably reached on well-scaled cable problems, forces of order 1–1000 N).
/// Clarabel measures the residuals relative to the problem data after equilibration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QpSettings {
    /// Maximum number of interior-point iterations (clarabel `max_iter`, default 200).
    pub max_iterations: u32,
    /// Absolute duality-gap tolerance (clarabel `tol_gap_abs`).
    pub tol_gap_abs: f64,
    /// Relative duality-gap tolerance (clarabel `tol_gap_rel`).
    pub tol_gap_rel: f64,
    /// Primal and dual feasibility tolerance (clarabel `tol_feas`).
    pub tol_feas: f64,
    /// Absolute infeasibility-certificate tolerance (clarabel `tol_infeas_abs`).
    pub tol_infeas_abs: f64,
    /// Relative infeasibility-certificate tolerance (clarabel `tol_infeas_rel`).
    pub tol_infeas_rel: f64,
    /// κ/τ tolerance (clarabel `tol_ktratio`).
    pub tol_ktratio: f64,
    /// Largest accepted wrench residual `‖Jᵀu + w‖∞` of a solution, N (N·m for moments).
    /// A solution that misses the wrench by more is reported as
    /// [`RedistributionStatus::SolverFailure`].
    pub wrench_tolerance: f64,
    /// ε of the fallback objective `½‖Jᵀu + w‖² + ½ε‖u‖²`, relative to the largest squared
    /// singular value of J.
    pub fallback_regularisation: f64,
}

impl Default for QpSettings {
    fn default() -> Self {
        QpSettings {
            max_iterations: 200,
            tol_gap_abs: 1e-12,
            tol_gap_rel: 1e-12,
            tol_feas: 1e-12,
            tol_infeas_abs: 1e-12,
            tol_infeas_rel: 1e-12,
            tol_ktratio: 1e-10,
            wrench_tolerance: 1e-8,
            fallback_regularisation: 1e-9,
        }
    }
}

impl QpSettings {
    /// The clarabel settings these tolerances stand for (quiet).
    fn clarabel(&self) -> DefaultSettings<f64> {
        DefaultSettings {
            max_iter: self.max_iterations,
            verbose: false,
            tol_gap_abs: self.tol_gap_abs,
            tol_gap_rel: self.tol_gap_rel,
            tol_feas: self.tol_feas,
            tol_infeas_abs: self.tol_infeas_abs,
            tol_infeas_rel: self.tol_infeas_rel,
            tol_ktratio: self.tol_ktratio,
            ..DefaultSettings::default()
        }
    }
}

/// Solves eq. (34–36): `u_s = argmin ½‖u‖²` s.t. `−Jᵀu = w`, `u_min ≤ u ≤ u_max`.
///
/// `jacobian` is the m × n J of `l̇ = J q̇`, `wrench` the n-vector `w` (e.g.
/// `M ū` of law B, or [`crate::dynamics::static_wrench`] at rest). Never returns NaN:
/// see [`RedistributionStatus`] and the module docs for the fallback.
///
/// # Panics
/// If the dimensions disagree (`wrench.len() != jacobian.ncols()`).
pub fn redistribute(
    jacobian: &DMatrix<f64>,
    wrench: &DVector<f64>,
    limits: Limits,
    settings: &QpSettings,
) -> Redistribution {
    let (m, n) = jacobian.shape();
    assert_eq!(
        wrench.len(),
        n,
        "redistribute: the wrench has {} entries, J has {n} columns",
        wrench.len()
    );
    let finite = jacobian.iter().chain(wrench.iter()).all(|v| v.is_finite())
        && limits.u_min.is_finite()
        && limits.u_max.is_finite();
    if !finite {
        return Redistribution {
            forces: DVector::from_element(m, limits.u_min.max(0.0)),
            status: RedistributionStatus::SolverFailure,
            iterations: 0,
        };
    }

    // Clarabel form: min ½ uᵀP u + qᵀu  s.t.  A u + s = b,  s ∈ {0}ⁿ × ℝ₊²ᵐ:
    //   −Jᵀ u + s = w,  s = 0          (the wrench equality)
    //     u   + s = u_max, s ≥ 0      (upper bounds)
    //    −u   + s = −u_min, s ≥ 0     (lower bounds)
    let p = CscMatrix::identity(m);
    let q = vec![0.0; m];
    let mut a = DMatrix::zeros(n + 2 * m, m);
    a.rows_mut(0, n).copy_from(&(-jacobian.transpose()));
    a.rows_mut(n, m).fill_diagonal(1.0);
    a.rows_mut(n + m, m).fill_diagonal(-1.0);
    let mut b = Vec::with_capacity(n + 2 * m);
    b.extend(wrench.iter().copied());
    b.extend(std::iter::repeat_n(limits.u_max, m));
    b.extend(std::iter::repeat_n(-limits.u_min, m));
    let cones = [ZeroConeT(n), NonnegativeConeT(2 * m)];

    let solved =
        DefaultSolver::new(&p, &q, &csc(&a), &b, &cones, settings.clarabel()).map(|mut solver| {
            solver.solve();
            let s = &solver.solution;
            (s.status, DVector::from_column_slice(&s.x), s.iterations)
        });
    let (status, x, iterations) = match solved {
        Ok(result) => result,
        Err(_) => (SolverStatus::NumericalError, DVector::zeros(m), 0),
    };

    let status = match status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let forces = clamp(&x, limits);
            // The interior point sits within ~tolerance of the box; clamping moves it by
            // at most that, so check the wrench on the clamped forces.
            if forces.iter().all(|v| v.is_finite())
                && wrench_residual(jacobian, wrench, &forces) <= settings.wrench_tolerance
                && (&forces - &x).amax() <= settings.wrench_tolerance.max(1e-9)
            {
                return Redistribution {
                    forces,
                    status: RedistributionStatus::Solved,
                    iterations,
                };
            }
            RedistributionStatus::SolverFailure
        }
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            RedistributionStatus::Infeasible
        }
        _ => RedistributionStatus::SolverFailure,
    };
    Redistribution {
        forces: fallback(jacobian, wrench, limits, settings),
        status,
        iterations,
    }
}

/// Whether the wrench `w` lies in the wrench-feasible set at this J: some `u` with
/// `u_min ≤ u ≤ u_max` realises `−Jᵀu = w` (to [`QpSettings::wrench_tolerance`]).
///
/// Decided by [`redistribute`] with the default [`QpSettings`]: `true` exactly when it
/// reports [`RedistributionStatus::Solved`].
pub fn is_wrench_feasible(jacobian: &DMatrix<f64>, wrench: &DVector<f64>, limits: Limits) -> bool {
    redistribute(jacobian, wrench, limits, &QpSettings::default()).status
        == RedistributionStatus::Solved
}

/// `‖Jᵀu + w‖∞`: how far the forces `u` miss the wrench `w` (eq. 5 with `−Jᵀu = w`).
pub fn wrench_residual(
    jacobian: &DMatrix<f64>,
    wrench: &DVector<f64>,
    forces: &DVector<f64>,
) -> f64 {
    (jacobian.transpose() * forces + wrench).amax()
}

/// Every entry clamped into `[u_min, u_max]`.
fn clamp(forces: &DVector<f64>, limits: Limits) -> DVector<f64> {
    forces.map(|v| v.clamp(limits.u_min, limits.u_max))
}

/// The fallback forces of the module docs: box-constrained regularised least squares,
/// else the clamped least-norm solution, else `u_min` everywhere.
fn fallback(
    jacobian: &DMatrix<f64>,
    wrench: &DVector<f64>,
    limits: Limits,
    settings: &QpSettings,
) -> DVector<f64> {
    let m = jacobian.nrows();
    let (lower, upper) = (limits.u_min, limits.u_max);

    // min ½‖Jᵀu + w‖² + ½ε‖u‖² = ½uᵀ(J Jᵀ + ε I)u + (J w)ᵀu + const, box constraints.
    let sigma_max = jacobian.singular_values().max();
    let epsilon = settings.fallback_regularisation * (sigma_max * sigma_max).max(f64::MIN_POSITIVE);
    let mut hessian = jacobian * jacobian.transpose();
    for i in 0..m {
        hessian[(i, i)] += epsilon;
    }
    let upper_triangle = DMatrix::from_fn(m, m, |i, j| if i <= j { hessian[(i, j)] } else { 0.0 });
    let linear: Vec<f64> = (jacobian * wrench).iter().copied().collect();
    let mut a = DMatrix::zeros(2 * m, m);
    a.rows_mut(0, m).fill_diagonal(1.0);
    a.rows_mut(m, m).fill_diagonal(-1.0);
    let mut b = vec![upper; m];
    b.extend(std::iter::repeat_n(-lower, m));
    let cones = [NonnegativeConeT(2 * m)];
    let least_squares = DefaultSolver::new(
        &csc(&upper_triangle),
        &linear,
        &csc(&a),
        &b,
        &cones,
        settings.clarabel(),
    )
    .ok()
    .and_then(|mut solver| {
        solver.solve();
        let s = &solver.solution;
        matches!(s.status, SolverStatus::Solved | SolverStatus::AlmostSolved)
            .then(|| DVector::from_column_slice(&s.x))
    });
    if let Some(x) = least_squares.filter(|x| x.iter().all(|v| v.is_finite())) {
        return clamp(&x, limits);
    }

    // Least-norm solution of −Jᵀu = w, clamped.
    let least_norm = (-jacobian.transpose())
        .svd(true, true)
        .solve(wrench, 1e-12 * sigma_max)
        .ok()
        .map(|u| clamp(&u, limits))
        .filter(|u| u.iter().all(|v| v.is_finite()));
    least_norm.unwrap_or_else(|| DVector::from_element(m, lower))
}

/// A dense matrix in clarabel's compressed-sparse-column form (structural zeros dropped).
fn csc(dense: &DMatrix<f64>) -> CscMatrix<f64> {
    let (rows, cols) = dense.shape();
    let mut colptr = Vec::with_capacity(cols + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    colptr.push(0);
    for j in 0..cols {
        for i in 0..rows {
            let v = dense[(i, j)];
            if v != 0.0 {
                rowval.push(i);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(rows, cols, colptr, rowval, nzval)
}

/// The reference of the generated solvers' weighted fallback (`docs/redistribution.md`,
/// "The fallback"): a minimiser of `½‖W (Jᵀu + w)‖²` over `u_min ≤ u ≤ u_max`
/// (`W = diag(weights)`), by clarabel with `settings`' tolerances, then *polished*: the
/// cables within `1e-7 F` of a bound are fixed there and the free cables' least-squares
/// problem is solved exactly (SVD), accepted if it stays in the box and does not increase
/// the objective. `None` if clarabel fails or the dimensions disagree. No tie-breaking: the
/// minimiser is unique when the free rows of J are independent (the generic case).
pub fn weighted_least_squares(
    jacobian: &DMatrix<f64>,
    wrench: &DVector<f64>,
    limits: Limits,
    weights: &[f64],
    settings: &QpSettings,
) -> Option<DVector<f64>> {
    let (m, n) = jacobian.shape();
    if wrench.len() != n || weights.len() != n {
        return None;
    }
    let w2 = DMatrix::from_diagonal(&DVector::from_iterator(n, weights.iter().map(|x| x * x)));
    let hessian = jacobian * &w2 * jacobian.transpose();
    let upper_triangle = DMatrix::from_fn(m, m, |i, j| if i <= j { hessian[(i, j)] } else { 0.0 });
    let linear: Vec<f64> = (jacobian * &w2 * wrench).iter().copied().collect();
    let mut a = DMatrix::zeros(2 * m, m);
    a.rows_mut(0, m).fill_diagonal(1.0);
    a.rows_mut(m, m).fill_diagonal(-1.0);
    let mut b = vec![limits.u_max; m];
    b.extend(std::iter::repeat_n(-limits.u_min, m));
    let cones = [NonnegativeConeT(2 * m)];
    let mut solver = DefaultSolver::new(
        &csc(&upper_triangle),
        &linear,
        &csc(&a),
        &b,
        &cones,
        settings.clarabel(),
    )
    .ok()?;
    solver.solve();
    let s = &solver.solution;
    if !matches!(s.status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
        return None;
    }
    let x = clamp(&DVector::from_column_slice(&s.x), limits);
    let objective = |u: &DVector<f64>| {
        let e = jacobian.transpose() * u + wrench;
        (0..n).map(|k| (weights[k] * e[k]).powi(2)).sum::<f64>()
    };
    // Polish on the active set clarabel identified.
    let f = limits.u_min.abs().max(limits.u_max.abs());
    let mut polished = x.clone();
    let free: Vec<usize> = (0..m)
        .filter(|&i| {
            let (lo, hi) = (x[i] - limits.u_min, limits.u_max - x[i]);
            if lo <= 1e-7 * f {
                polished[i] = limits.u_min;
                false
            } else if hi <= 1e-7 * f {
                polished[i] = limits.u_max;
                false
            } else {
                true
            }
        })
        .collect();
    if !free.is_empty() {
        // min ‖W (J_Fᵀ u_F + J_Aᵀ u_A + w)‖.
        let mut fixed = wrench.clone();
        for i in 0..m {
            if !free.contains(&i) {
                fixed += jacobian.row(i).transpose() * polished[i];
            }
        }
        let a_f = DMatrix::from_fn(n, free.len(), |k, c| weights[k] * jacobian[(free[c], k)]);
        let b_f = DVector::from_fn(n, |k, _| -weights[k] * fixed[k]);
        let svd = a_f.svd(true, true);
        let tolerance = 1e-12 * svd.singular_values.max();
        let u_f = svd.solve(&b_f, tolerance).ok()?;
        for (c, &i) in free.iter().enumerate() {
            polished[i] = u_f[c];
        }
    }
    let in_box = polished
        .iter()
        .all(|&v| v.is_finite() && v >= limits.u_min && v <= limits.u_max);
    if in_box && objective(&polished) <= objective(&x) * (1.0 + 1e-12) {
        Some(polished)
    } else {
        Some(x)
    }
}
