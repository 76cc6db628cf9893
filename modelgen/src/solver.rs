//! The closed-form force redistribution for redundancy 1, as a straight-line program.
//!
//! Eq. (34–36) `u = argmin ½‖u‖²` s.t. `−Jᵀu = w`, `u_min ≤ u ≤ u_max` for m = n + 1
//! cables, with zero iterations and only `min`/`max`/`select` for branches, so that every
//! emitter prints it (controller-math.md "Force redistribution"; `docs/redistribution.md`):
//!
//! 1. `u_p = −J (JᵀJ)⁻¹ w`, the least-norm solution of `−Jᵀu = w` (unrolled Cholesky,
//!    clamped pivots: `symbolic::cholesky_solve`).
//! 2. `v_i = (−1)^i det J_{−i}` spans null(Jᵀ) (`symbolic::null_space_vector`);
//!    `v̂ = v / ‖v‖`. Every solution is `u = u_p + λ v̂`, and `u_p ⊥ v̂`, so
//!    `‖u‖² = ‖u_p‖² + λ²`: the optimum is the λ of least magnitude that keeps every cable
//!    in the box.
//! 3. With the box widened by `t`, cable i allows `ℓ⁺_i(λ) = |v̂_i| λ + a_i ≤ t` and
//!    `ℓ⁻_i(λ) = −|v̂_i| λ + b_i ≤ t`, where (with `mid`, `H` the centre and half-width of
//!    the box and `e_i = ±(u_p,i − mid)`, `+` when `v̂_i > 0`) `a_i = e_i − H`,
//!    `b_i = −e_i − H`: the two bound violations of cable i as functions of λ, one
//!    increasing, one decreasing.
//! 4. The smallest widening that admits some λ is
//!    `h* = min_λ max_k ℓ_k(λ) = max_{p,q} (|v̂_p| b_q + |v̂_q| a_p) / (|v̂_p| + |v̂_q|)`, the
//!    highest crossing of an increasing and a decreasing line (1-D LP duality; the pairs
//!    `p = q` all give `−H`). `h* ≤ 0` is feasibility, `h* = t*` of the core solver.
//! 5. `t = max(h*, 0)`, `λ_lo = max_q (b_q − t) / |v̂_q|`, `λ_hi = min_p (t − a_p) / |v̂_p|`,
//!    `λ* = min(max(0, λ_lo), λ_hi)` (the projection of 0 onto the interval), and
//!    `u = clamp(u_p + λ* v̂, u_min, u_max)`. For a feasible w this is the optimum; for an
//!    infeasible one (`t = h* > 0`) it is the clamped wrench-exact compromise with the
//!    smallest largest bound violation.
//! 6. **Weighted fallback** (infeasible w, `docs/redistribution.md` "The fallback"): the
//!    box point minimising `‖W (Jᵀu + w)‖²` (W baked in from the robot: 1 for forces, the
//!    characteristic length L for moments), least norm among the minimisers, as in
//!    `taut_core::redistribution`: (a) the achieved wrench `s*` of a minimiser by
//!    enumeration of the free sets with at most n − 1 cables and the bound patterns of
//!    the others (`weighted_least_squares`: every candidate is a box point evaluated where
//!    it is, so the smallest objective is exact), (b) steps 1–5 at `s*`. Selected by the
//!    feasibility test, so feasible results are unchanged. Only printed when the candidate
//!    count is at most [`MAX_FALLBACK_CANDIDATES`] (72 for m = 4; spatial-7's 2172 keep the
//!    compromise of step 5).
//!
//! The status (0 solved, 1 infeasible, 2 degenerate, the codes of
//! [`taut_core::redistribution::RedistributionStatus`]) uses the tolerances of the core
//! solver: degenerate when `‖v‖² ≤ ρ² Π_k ‖J_{:,k}‖²` (`‖v‖² = det JᵀJ` by Cauchy–Binet, so
//! this is the core's Hadamard-ratio test with ρ = [`DEGENERACY_RATIO`]), infeasible when
//! `h* > FEASIBILITY_TOLERANCE · max(|u_min|, |u_max|)`, and degenerate again when the
//! returned forces fail the wrench check `‖Jᵀu + w‖∞ ≤ WRENCH_TOLERANCE · (‖w‖∞ + F ‖J‖₁)`.
//! Degenerate returns every cable at `u_min`; so does a non-finite wrench or limit (as
//! in the core solver: NaN or ±∞ anywhere in `w`, `u_min`, `u_max`, or a magnitude sum past
//! [`FINITE_BOUND`]).
//!
//! Every division is guarded (`|v̂_i|` and `|v̂_p| + |v̂_q|` by [`SLOPE_FLOOR`], `‖v‖` by the
//! smallest positive normal), and the final `min`/`max` map anything non-finite into the
//! box, so no finite input gives NaN or ±∞.

// Matrix algebra reads best with explicit indices.
#![allow(clippy::needless_range_loop)]

use crate::codegen::{Function, Param, Shape};
use crate::expr::{Expr, Graph};
use crate::ir::{IrError, Program};
use crate::symbolic::{cholesky_solve, gram_matrix, null_space_vector};
use taut_core::redistribution::{
    DEGENERACY_RATIO, FEASIBILITY_TOLERANCE, RedistributionStatus, WRENCH_TOLERANCE,
};

/// Floor of the slopes `|v̂_i|` (and their pairwise sums) in the divisions of steps 4–5.
/// `v̂` is a unit vector, so at least one slope is `≥ 1/√m` and the floor never changes the
/// crossing that defines `h*`; a cable whose slope is below it acts as a constant bound.
pub const SLOPE_FLOOR: f64 = 1e-12;

/// The largest number of candidate active sets the generated weighted fallback enumerates
/// (step 6); 72 for the 4-cable robots. Larger robots (spatial-7: 2172) keep the clamped
/// wrench-exact fallback of step 5 in the generated code.
pub const MAX_FALLBACK_CANDIDATES: usize = 200;

/// Inputs whose magnitudes sum past this are treated as non-finite (status degenerate).
pub const FINITE_BOUND: f64 = 1e307;

/// Candidates of the enumeration of step 6 for m = n + 1 cables:
/// `Σ_{k<n} C(m, k) 2^(m−k)` (free sets of at most n − 1 cables, the others at a bound).
pub fn fallback_candidates(m: usize, n: usize) -> usize {
    let mut total = 0usize;
    let mut binomial = 1usize; // C(m, k)
    for k in 0..n.min(m + 1) {
        total = total.saturating_add(binomial.saturating_mul(1usize << (m - k).min(63)));
        binomial = binomial * (m - k) / (k + 1);
    }
    total
}

/// The function `redistribute(j, w, u_min, u_max) -> (u, status)` for m = n + 1 cables,
/// built in a fresh graph (see the [module docs](self) for the equations).
///
/// `weights` are the n weights W of the fallback's wrench error (baked in as constants;
/// `taut_model::Robot::redistribution_weights`).
///
/// # Panics
/// If `m != n + 1`, `n == 0` or `weights` does not have n entries.
pub fn redistribution_function(n: usize, m: usize, weights: &[f64]) -> Result<Function, IrError> {
    redistribution(n, m, weights, true)
}

/// `redistribute_closed_form(j, w, u_min, u_max) -> (u, status)`: [`redistribution_function`]
/// without the weighted fallback — the same status, and for infeasible problems the clamped
/// wrench-exact compromise of step 5. A tenth of the operations: the generated Rust
/// controller calls it every cycle and the full `redistribute` only when it says
/// infeasible (same results, bit for bit).
///
/// # Panics
/// As [`redistribution_function`].
pub fn closed_form_function(n: usize, m: usize) -> Result<Function, IrError> {
    redistribution(n, m, &vec![1.0; n], false)
}

fn redistribution(
    n: usize,
    m: usize,
    weights: &[f64],
    with_fallback: bool,
) -> Result<Function, IrError> {
    assert!(
        n >= 1 && m == n + 1,
        "the closed form needs redundancy 1 (n = {n}, m = {m})"
    );
    assert_eq!(weights.len(), n, "one weight per coordinate");
    let j_param = Param::new("j", Shape::Matrix(m, n), "J, with l̇ = J q̇");
    let w_param = Param::new("w", Shape::Vector(n), "the wrench −Jᵀu to realise (N, N·m)");
    let u_min_param = Param::new("u_min", Shape::Scalar, "lower cable-force limit (N)");
    let u_max_param = Param::new("u_max", Shape::Scalar, "upper cable-force limit (N)");
    let u_param = Param::new(
        "u",
        Shape::Vector(m),
        "cable forces (N), always finite and in [u_min, u_max]",
    );
    let status_param = Param::new(
        "status",
        Shape::Scalar,
        "0 solved, 1 infeasible (fallback), 2 degenerate (all u_min)",
    );

    let mut g = Graph::new();
    let j: Vec<Vec<Expr>> = (0..m)
        .map(|i| (0..n).map(|k| g.var(&format!("j[{i}][{k}]"))).collect())
        .collect();
    let w: Vec<Expr> = (0..n).map(|k| g.var(&format!("w[{k}]"))).collect();
    let u_min = g.var("u_min");
    let u_max = g.var("u_max");
    let (u, status) = closed_form(&mut g, &j, &w, u_min, u_max, weights, with_fallback);

    let mut inputs: Vec<Expr> = j.iter().flatten().copied().collect();
    inputs.extend(&w);
    inputs.extend([u_min, u_max]);
    let mut outputs: Vec<(String, Expr)> = u_param.element_names().into_iter().zip(u).collect();
    outputs.push(("status".into(), status));
    let program = Program::schedule(&g, &inputs, &outputs)?;
    let fallback_doc = if !with_fallback {
        [
            "Infeasible: the wrench-exact forces with the smallest largest bound violation,",
            "clamped (the controller then calls `redistribute` for the weighted fallback).",
            "Degenerate (J rank-deficient): all `u_min`.",
        ]
    } else if fallback_candidates(m, n) <= MAX_FALLBACK_CANDIDATES {
        [
            "Infeasible: the box point minimising the weighted wrench error `‖W (Jᵀu + w)‖`",
            "(W = REDISTRIBUTION_WEIGHTS, baked in), least norm among the minimisers.",
            "Degenerate (J rank-deficient): all `u_min`.",
        ]
    } else {
        [
            "Infeasible: the wrench-exact forces with the smallest largest bound violation,",
            "clamped (too many cables for the enumerated weighted fallback).",
            "Degenerate (J rank-deficient): all `u_min`.",
        ]
    };
    Ok(Function {
        name: if with_fallback {
            "redistribute"
        } else {
            "redistribute_closed_form"
        }
        .into(),
        doc: vec![
            "Force redistribution for redundancy 1 (eqs. 34–36), closed form, no iteration:".into(),
            "`u = argmin ½‖u‖²` s.t. `−Jᵀu = w`, `u_min ≤ u ≤ u_max`, as `u = u_p + λ* v̂` with".into(),
            "`u_p = −J (JᵀJ)⁻¹ w`, `v̂` the unit null vector of Jᵀ and `λ*` the projection of 0 onto".into(),
            "the interval of λ that the box allows.".into(),
            fallback_doc[0].into(),
            fallback_doc[1].into(),
            fallback_doc[2].into(),
            "See docs/redistribution.md.".into(),
        ],
        args: vec![j_param, w_param, u_min_param, u_max_param],
        results: vec![u_param, status_param],
        program,
    })
}

/// The forces and the status code of the closed form (module docs, steps 1–6).
fn closed_form(
    g: &mut Graph,
    j: &[Vec<Expr>],
    w: &[Expr],
    u_min: Expr,
    u_max: Expr,
    weights: &[f64],
    with_fallback: bool,
) -> (Vec<Expr>, Expr) {
    let (m, n) = (j.len(), w.len());
    let zero = g.zero();
    let one = g.one();
    let LeastNorm {
        clamped,
        h,
        gram,
        v_norm2,
    } = least_norm(g, j, w, u_min, u_max);
    // Step 6: the weighted fallback, used when the status is not "solved or degenerate
    // because of the wrench check" (i.e. h* above the feasibility tolerance).
    // Above MAX_FALLBACK_CANDIDATES (spatial-7: 2172 candidates, 1.7·10⁵ operations) the
    // enumeration is not printed and the fallback stays the clamped wrench-exact compromise
    // of step 5 (docs/redistribution.md, "What is left").
    let fallback = if with_fallback && fallback_candidates(m, n) <= MAX_FALLBACK_CANDIDATES {
        let achieved = weighted_least_squares(g, j, w, u_min, u_max, weights);
        least_norm(g, j, &achieved, u_min, u_max).clamped
    } else {
        clamped.clone()
    };

    // Status. Rank: ‖v‖² − ρ² Π_k ‖J_{:,k}‖² > 0.
    let mut columns = one;
    for k in 0..n {
        columns = g.mul(columns, gram[k][k]);
    }
    let rho2 = g.constant(DEGENERACY_RATIO * DEGENERACY_RATIO);
    let bound = g.mul(rho2, columns);
    let rank_ok = g.sub(v_norm2, bound);
    // Feasibility: FEASIBILITY_TOLERANCE · F − h* > 0, F = max(|u_min|, |u_max|).
    let abs_min = g.abs(u_min);
    let abs_max = g.abs(u_max);
    let f = g.max(abs_min, abs_max);
    let feas_tol = g.constant(FEASIBILITY_TOLERANCE);
    let tol = g.mul(feas_tol, f);
    let feasible = g.sub(tol, h);
    // Wrench check: WRENCH_TOLERANCE · (‖w‖∞ + F ‖J‖₁) − ‖Jᵀu + w‖∞ > 0.
    let mut residual = zero;
    let mut w_max = zero;
    let mut j_norm = zero;
    for k in 0..n {
        let products: Vec<Expr> = (0..m).map(|i| g.mul(j[i][k], clamped[i])).collect();
        let s = g.sum(&products);
        let r = g.add(s, w[k]);
        let r = g.abs(r);
        residual = g.max(residual, r);
        let wk = g.abs(w[k]);
        w_max = g.max(w_max, wk);
        let magnitudes: Vec<Expr> = (0..m).map(|i| g.abs(j[i][k])).collect();
        let column = g.sum(&magnitudes);
        j_norm = g.max(j_norm, column);
    }
    let fj = g.mul(f, j_norm);
    let scale = g.add(w_max, fj);
    let wrench_tol = g.constant(WRENCH_TOLERANCE);
    let wrench_bound = g.mul(wrench_tol, scale);
    let wrench_ok = g.sub(wrench_bound, residual);

    let code = |g: &mut Graph, s: RedistributionStatus| g.constant(f64::from(s.code()));
    let solved = code(g, RedistributionStatus::Solved);
    let infeasible = code(g, RedistributionStatus::Infeasible);
    let degenerate = code(g, RedistributionStatus::Degenerate);
    let checked = g.select(wrench_ok, solved, degenerate);
    let feasible_status = g.select(feasible, checked, infeasible);
    let ranked_status = g.select(rank_ok, feasible_status, degenerate);
    // Non-finite input (NaN or ±∞ in the wrench or the limits, as the core solver):
    // degenerate. `Σ |x|` is NaN or ∞ then, and `FINITE_BOUND − Σ |x| > 0` fails (also
    // for a sum past 10³⁰⁷, far outside any physical wrench); J's own non-finite entries
    // already fail the rank test.
    let magnitudes: Vec<Expr> = w
        .iter()
        .chain([&u_min, &u_max])
        .map(|&x| g.abs(x))
        .collect();
    let total = g.sum(&magnitudes);
    let finite_bound = g.constant(FINITE_BOUND);
    let inputs_finite = g.sub(finite_bound, total);
    let status = g.select(inputs_finite, ranked_status, degenerate);

    // Degenerate (status 2 > 1.5): every cable at u_min.
    let threshold = g.constant(1.5);
    let is_degenerate = g.sub(status, threshold);
    let u = clamped
        .iter()
        .zip(&fallback)
        .map(|(&ui, &fi)| {
            // Infeasible (h* above the tolerance): the weighted fallback.
            let ui = g.select(feasible, ui, fi);
            g.select(is_degenerate, u_min, ui)
        })
        .collect();
    (u, status)
}

/// Steps 1–5 for the wrench `w`: the clamped least-norm forces and the margin h*, with the
/// Gram matrix JᵀJ (lower triangle) and ‖v‖² for the status.
struct LeastNorm {
    clamped: Vec<Expr>,
    h: Expr,
    gram: Vec<Vec<Expr>>,
    v_norm2: Expr,
}

/// Steps 1–5 of the module docs (the J-only parts are shared between calls by the graph's
/// hash-consing).
fn least_norm(g: &mut Graph, j: &[Vec<Expr>], w: &[Expr], u_min: Expr, u_max: Expr) -> LeastNorm {
    let m = j.len();
    let zero = g.zero();
    let half = g.constant(0.5);
    // Step 1: (JᵀJ) x = w, u_p = −J x.
    let (gram, min_pivot) = gram_matrix(g, j, 0.0);
    let x = cholesky_solve(g, &gram, w, min_pivot);
    let u_p: Vec<Expr> = j
        .iter()
        .map(|row| {
            let products: Vec<Expr> = row.iter().zip(&x).map(|(&a, &b)| g.mul(a, b)).collect();
            let s = g.sum(&products);
            g.neg(s)
        })
        .collect();

    // Step 2: v, ‖v‖², v̂ = v / ‖v‖.
    let v = null_space_vector(g, j);
    let squares: Vec<Expr> = v.iter().map(|&vi| g.mul(vi, vi)).collect();
    let v_norm2 = g.sum(&squares);
    let v_norm = g.sqrt(v_norm2);
    let norm_floor = g.constant(f64::MIN_POSITIVE);
    let v_norm = g.max(v_norm, norm_floor);
    let v_hat: Vec<Expr> = v.iter().map(|&vi| g.div(vi, v_norm)).collect();

    // Step 3: the lines of every cable.
    let sum_bounds = g.add(u_min, u_max);
    let mid = g.mul(half, sum_bounds);
    let width = g.sub(u_max, u_min);
    let half_width = g.mul(half, width);
    let slope_floor = g.constant(SLOPE_FLOOR);
    let mut slope = Vec::with_capacity(m);
    let mut rising = Vec::with_capacity(m); // a_i
    let mut falling = Vec::with_capacity(m); // b_i
    for i in 0..m {
        let d = g.sub(u_p[i], mid);
        let nd = g.neg(d);
        let e = g.select(v_hat[i], d, nd);
        let ne = g.neg(e);
        rising.push(g.sub(e, half_width));
        falling.push(g.sub(ne, half_width));
        slope.push(g.abs(v_hat[i]));
    }

    // Step 4: h* = max over crossings of a rising and a falling line; p = q gives −H.
    let mut h = g.neg(half_width);
    for p in 0..m {
        for q in 0..m {
            if p == q {
                continue;
            }
            let pb = g.mul(slope[p], falling[q]);
            let qa = g.mul(slope[q], rising[p]);
            let num = g.add(pb, qa);
            let den = g.add(slope[p], slope[q]);
            let den = g.max(den, slope_floor);
            let crossing = g.div(num, den);
            h = g.max(h, crossing);
        }
    }

    // Step 5: the λ interval of the box widened by t = max(h*, 0), λ* and u.
    let t = g.max(h, zero);
    let mut lambda_lo = None;
    let mut lambda_hi = None;
    for i in 0..m {
        let s = g.max(slope[i], slope_floor);
        let lo_num = g.sub(falling[i], t);
        let lo = g.div(lo_num, s);
        let hi_num = g.sub(t, rising[i]);
        let hi = g.div(hi_num, s);
        lambda_lo = Some(match lambda_lo {
            None => lo,
            Some(acc) => g.max(acc, lo),
        });
        lambda_hi = Some(match lambda_hi {
            None => hi,
            Some(acc) => g.min(acc, hi),
        });
    }
    let (lambda_lo, lambda_hi) = (lambda_lo.unwrap_or(zero), lambda_hi.unwrap_or(zero));
    let above = g.max(zero, lambda_lo);
    let lambda = g.min(above, lambda_hi);
    let clamped: Vec<Expr> = (0..m)
        .map(|i| {
            let step = g.mul(lambda, v_hat[i]);
            let ui = g.add(u_p[i], step);
            let ui = g.max(ui, u_min);
            g.min(ui, u_max)
        })
        .collect();

    LeastNorm {
        clamped,
        h,
        gram,
        v_norm2,
    }
}

/// Step 6a: the achieved wrench `s* = −Jᵀu₁` of a minimiser `u₁` of `‖W (Jᵀu + w)‖²` over
/// the box (eq. F1), by enumeration of the candidate active sets.
///
/// For a free set F (the other cables A at `u_min` or `u_max`, pattern p) the candidate is
/// the minimiser over `u_F` with `u_A` fixed, `(J_F W² J_Fᵀ) u_F = −J_F W² (w + J_Aᵀ u_A)`
/// (Cholesky, pivots clamped to [`crate::symbolic::MIN_PIVOT`]), clamped into the box. Every
/// candidate is a point of the box and its objective is evaluated at that point, so the
/// smallest objective over the candidates is at least the optimum; the optimum is a
/// candidate, because (module docs, step 6) some minimiser has a free set with at most
/// n − 1 cables and independent rows J_F, whose candidate is that minimiser (unclamped). So
/// the smallest candidate objective *is* the optimum, and its achieved wrench is `s*`
/// (unique: the objective is strictly convex in `Jᵀu`). Free sets with at most n − 1
/// cables: `Σ_{k<n} C(m, k) 2^(m−k)` candidates (72 for m = 4).
fn weighted_least_squares(
    g: &mut Graph,
    j: &[Vec<Expr>],
    w: &[Expr],
    u_min: Expr,
    u_max: Expr,
    weights: &[f64],
) -> Vec<Expr> {
    let (m, n) = (j.len(), w.len());
    let c: Vec<Expr> = weights.iter().map(|&x| g.constant(x * x)).collect();
    // J W² rows, the Gram G = J W² Jᵀ (m × m) and J W² w.
    let jw: Vec<Vec<Expr>> = j
        .iter()
        .map(|row| (0..n).map(|k| g.mul(row[k], c[k])).collect())
        .collect();
    let mut gram = vec![vec![g.zero(); m]; m];
    for i in 0..m {
        for l in 0..=i {
            let products: Vec<Expr> = (0..n).map(|k| g.mul(j[i][k], jw[l][k])).collect();
            let s = g.sum(&products);
            gram[i][l] = s;
            gram[l][i] = s;
        }
    }
    let b0: Vec<Expr> = (0..m)
        .map(|i| {
            let products: Vec<Expr> = (0..n).map(|k| g.mul(jw[i][k], w[k])).collect();
            g.sum(&products)
        })
        .collect();
    let bound = [u_min, u_max];
    let min_pivot = g.constant(crate::symbolic::MIN_PIVOT);

    let mut best: Option<(Expr, Vec<Expr>)> = None;
    for mask in 0u32..(1 << m) {
        let free: Vec<usize> = (0..m).filter(|&i| mask & (1 << i) != 0).collect();
        if free.len() >= n {
            continue;
        }
        let fixed: Vec<usize> = (0..m).filter(|&i| mask & (1 << i) == 0).collect();
        let h_ff: Vec<Vec<Expr>> = free
            .iter()
            .map(|&a| free.iter().map(|&b| gram[a][b]).collect())
            .collect();
        for pattern in 0u32..(1 << fixed.len()) {
            // u_A and the right-hand side −(J_F W² w + G_FA u_A).
            let u_a: Vec<Expr> = (0..fixed.len())
                .map(|t| bound[((pattern >> t) & 1) as usize])
                .collect();
            let rhs: Vec<Expr> = free
                .iter()
                .map(|&x| {
                    let mut terms = vec![b0[x]];
                    for (t, &a) in fixed.iter().enumerate() {
                        terms.push(g.mul(gram[x][a], u_a[t]));
                    }
                    let s = g.sum(&terms);
                    g.neg(s)
                })
                .collect();
            let u_f: Vec<Expr> = if free.is_empty() {
                Vec::new()
            } else {
                crate::symbolic::cholesky_solve(g, &h_ff, &rhs, min_pivot)
                    .into_iter()
                    .map(|x| {
                        let x = g.max(x, u_min);
                        g.min(x, u_max)
                    })
                    .collect()
            };
            // e = Jᵀu + w and the objective Σ_k W_k² e_k².
            let e: Vec<Expr> = (0..n)
                .map(|k| {
                    let mut terms = vec![w[k]];
                    for (t, &a) in fixed.iter().enumerate() {
                        terms.push(g.mul(j[a][k], u_a[t]));
                    }
                    for (t, &x) in free.iter().enumerate() {
                        terms.push(g.mul(j[x][k], u_f[t]));
                    }
                    g.sum(&terms)
                })
                .collect();
            let squares: Vec<Expr> = (0..n)
                .map(|k| {
                    let e2 = g.mul(e[k], e[k]);
                    g.mul(c[k], e2)
                })
                .collect();
            let objective = g.sum(&squares);
            best = Some(match best {
                None => (objective, e),
                Some((best_objective, best_e)) => {
                    // Strictly smaller objective: take the candidate (first one on ties).
                    let better = g.sub(best_objective, objective);
                    let o = g.select(better, objective, best_objective);
                    let e = best_e
                        .iter()
                        .zip(&e)
                        .map(|(&b, &x)| g.select(better, x, b))
                        .collect();
                    (o, e)
                }
            });
        }
    }
    let e = best.map(|(_, e)| e).unwrap_or_else(|| w.to_vec());
    // s* = −Jᵀu₁ = w − e.
    w.iter().zip(&e).map(|(&wk, &ek)| g.sub(wk, ek)).collect()
}
