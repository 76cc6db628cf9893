//! Fixed-dimension cable-force redistribution (eqs. 34–36; controller-math.md "Force
//! redistribution"; `docs/redistribution.md`).
//!
//! ```text
//! u_s = argmin ½‖u‖²   s.t.   −Jᵀu = w,   u_min ≤ u_i ≤ u_max
//! ```
//!
//! with `J` the m × n Jacobian of `l̇ = J q̇` and `w` the n-vector wrench. [`redistribute`]
//! solves it exactly for any redundancy `r = m − n ≥ 0`, with the dimensions in the types,
//! no allocation and no panic. (For `r = 1` the generator also prints a branch-free closed
//! form, `taut_modelgen::solver`; both share the status codes and the fallback below.)
//!
//! # Method
//!
//! 1. **Eliminate the wrench equation.** A Householder QR factorisation `J = Q R` gives the
//!    least-norm solution `u_p = −Q₁ R⁻ᵀ w` of `−Jᵀu = w` and an orthonormal basis
//!    `N = Q₂` (m × r) of null(Jᵀ). Every solution is `u = u_p + N z`, and since
//!    `u_p ⊥ N`, `‖u‖² = ‖u_p‖² + ‖z‖²`: the problem becomes the projection of the origin
//!    of `ℝʳ` onto the polytope
//!
//!    ```text
//!    P(t) = { z : u_min − t ≤ u_p,i + n_iᵀ z ≤ u_max + t  for every cable i }
//!    ```
//!
//!    (`n_i` the i-th row of N) at widening `t = 0`.
//! 2. **Dual active set (Goldfarb–Idnani) in `ℝʳ`.** Start from the unconstrained optimum
//!    `z = 0` (or from the previous call's active set, see [`ActiveSet`]), repeatedly add the
//!    most violated bound, moving `z` and the multipliers `μ ≥ 0` along the G–I step; a
//!    multiplier that reaches zero drops its bound (partial step). The Hessian is the
//!    identity, so each step needs only a Gram–Schmidt factorisation of at most `r`
//!    active normals in `ℝʳ`.
//! 3. **Infeasibility.** When a violated bound is a non-positive
//!    combination of the active ones, G–I has a certificate `y ≥ 0`, `Σ y_k a_k = 0`,
//!    `Σ y_k = 1`: every `z` violates some bound by at least `−Σ y_k b_k`. That `y` is a
//!    dual-feasible point of the Chebyshev LP
//!
//!    ```text
//!    t* = min_{z, t} t   s.t.   a_kᵀ z − t ≤ b_k   (every bound k)
//!    ```
//!
//!    in `ℝʳ⁺¹`, the smallest widening of the box that makes the wrench realisable. A dual
//!    simplex started from it (completed to r + 1 independent rows) enters the most
//!    violated bound and leaves by the ratio test until the vertex is primal feasible; its
//!    value is t*. G–I then restarts at that vertex on `P(t*)` (with the r basis bounds
//!    whose multipliers there are non-negative, so usually with nothing left to do): the
//!    projection of 0 onto `P(t*)`, clamped — the *compromise*, the start of step 4 and
//!    the answer when step 4 fails.
//! 4. **The weighted fallback** (`t* > 0`; `docs/redistribution.md`, "The fallback"):
//!
//!    ```text
//!    (F1)  u₁ ∈ argmin ‖W (Jᵀu + w)‖²  over the box,   W = diag(weights)
//!    (F2)  u  = argmin ‖u‖²  s.t.  −Jᵀu = s* = −Jᵀu₁,  u in the box
//!    ```
//!
//!    F1 by bounded-variable least squares from the box vertex nearest the compromise
//!    (`weighted_least_squares`); its achieved wrench s* is unique and lies in the
//!    wrench-feasible set, so F2 is steps 1–3 at s* (on the boundary, `t* = 0` up to
//!    rounding): the least-norm minimiser, an exact lexicographic tie-break without any
//!    ε. At the boundary of the wrench-feasible set s* = w, so the fallback *is* the
//!    solved optimum there: it is continuous across the boundary. Rounding in the
//!    degenerate F2 can move it by ~3e-8 F; u₂ is kept unless its weighted error exceeds
//!    u₁'s by more than `TIE_TOLERANCE` (1e-12 of its scale), else u₁ is returned. The weights
//!    (1 for forces, the characteristic length L for moments: [`wrench_weights`]) give up
//!    the cheap pitch moment before lift, which keeps the body up near the workspace
//!    boundary (the clamped compromise of step 3 gave up lift).
//!
//! # Status
//!
//! [`RedistributionStatus::Solved`] when `t* ≤` [`FEASIBILITY_TOLERANCE`]` · F`
//! (`F = max(|u_min|, |u_max|)`) and the returned forces pass the wrench check
//! `‖Jᵀu + w‖∞ ≤` [`WRENCH_TOLERANCE`]` · (‖w‖∞ + F ‖J‖₁)`; `Infeasible` when `t*` is larger
//! (the weighted fallback of step 4 is returned); `Degenerate` when J is rank-deficient
//! (`√det(JᵀJ) / Π_k ‖J_{:,k}‖ ≤` [`DEGENERACY_RATIO`], Hadamard's ratio, 1 for orthogonal
//! columns and 0 for dependent ones), an input is not finite, `m < n`, the wrench check
//! fails, or the [`iteration_limit`] is reached; then every cable is at `u_min`.
//!
//! The forces are always finite and (for `u_min ≤ u_max`) inside `[u_min, u_max]`.
//!
//! # Iteration bound
//!
//! One iteration is one G–I step (a bound added or dropped, including the drops of a warm
//! start) or one dual-simplex pivot; each costs `O(m r + r³)` flops. In exact arithmetic
//! every phase terminates: G–I never repeats an active set (each full step ends at the
//! optimum of the subproblem with the current active set, whose objective strictly
//! increases), and the dual simplex never repeats a basis while its value strictly
//! increases. Those combinatorial bounds (for G–I `(r + 1) Σ_{k≤r} C(m, k) 2^k`, 387 for
//! the 8-cable robot) are far too loose for a real-time budget, and no polynomial bound
//! is known for any active-set or simplex method. What makes the counts small here is the
//! structure: generically at most `r` bounds are active at the optimum, a feasible problem
//! needs about one G–I step per active bound (plus a drop when a multiplier changes sign),
//! and an infeasible one adds one certificate, about one dual-simplex pivot, and nothing
//! at the vertex. Measured on the robots of `robots/` (`docs/redistribution.md`; random
//! poses, feasible and infeasible wrenches, cold starts and warm starts from unrelated
//! problems): at most 7 iterations for 4 cables (r = 1), 14 for the 8-cable cube (r = 2),
//! 13 for 6 planar cables (r = 3), 18 for 8 planar cables (r = 5) and 23 for 12 spatial
//! cables (r = 6); warm starts along a trajectory almost always need 0. The hard limit
//! [`iteration_limit`]`(m, n) = 4 m` (16, 32, 24, 32, 48) bounds the worst-case time with
//! a margin over all of those; only wild input (J entries over sixteen orders of
//! magnitude, point boxes) has reached it, a few times in 10⁵, which then gives
//! [`RedistributionStatus::Degenerate`].
//!
//! The weighted fallback adds stage 1 (one iteration per solve on a free set, i.e. per
//! freed or fixed cable) with its own limit [`fallback_iteration_limit`]`(m, n) = 4 m`,
//! and stage 2, a second least-norm solve under [`iteration_limit`]. Lawson–Hanson's
//! argument (the objective strictly decreases between outer steps, so no free set
//! repeats) gives termination, not a useful bound; the counts on the robots are in
//! `docs/redistribution.md` ("Iteration bound of the fallback"). Reaching the stage-1
//! limit returns the clamped compromise of step 3, still `Infeasible`.

// Matrix algebra reads best with explicit indices.
#![allow(clippy::needless_range_loop)]

use crate::math::sqrt;
use crate::scalar::{abs, clamp};

/// Relative feasibility tolerance: a problem is reported
/// [`RedistributionStatus::Infeasible`] when the smallest widening `t*` of the box that
/// makes the wrench realisable exceeds this times `F = max(|u_min|, |u_max|)`.
pub const FEASIBILITY_TOLERANCE: f64 = 1e-10;

/// Relative tolerance of the final wrench check `‖Jᵀu + w‖∞ ≤ tol · (‖w‖∞ + F ‖J‖₁)`
/// (`‖J‖₁` the largest column sum of `|J_ik|`, so `F ‖J‖₁` bounds `‖Jᵀu‖∞` in the box).
pub const WRENCH_TOLERANCE: f64 = 1e-9;

/// J is rank-deficient (status [`RedistributionStatus::Degenerate`]) when
/// `√det(JᵀJ) / Π_k ‖J_{:,k}‖₂` is at most this (the ratio lies in `[0, 1]` by Hadamard's
/// inequality and does not depend on the scaling of the columns).
pub const DEGENERACY_RATIO: f64 = 1e-9;

/// A new bound is linearly dependent on the active ones when the part of its normal
/// outside their span has a norm at most this (normals are rows of an orthonormal basis,
/// so their norms are at most 1).
pub const DEPENDENCE_TOLERANCE: f64 = 1e-10;

/// A bound counts as violated when it is exceeded by more than this times
/// `max(F, ‖u_p‖∞) + t` (rounding in `u_p + N z` is a few ulps of that).
pub const VIOLATION_TOLERANCE: f64 = 1e-12;

/// A dual step component `r̃_k` counts as positive above this (`r̃` expresses a normal of
/// norm ≤ 1 in the active normals).
pub const STEP_TOLERANCE: f64 = 1e-13;

/// Outcome of a redistribution. The discriminants are the status codes of the generated
/// closed form (`status` output of `redistribute`): 0, 1, 2.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum RedistributionStatus {
    /// The forces realise the wrench (to [`WRENCH_TOLERANCE`]), lie in the box and are the
    /// least-norm such forces.
    Solved = 0,
    /// No forces in the box realise the wrench (the box would have to be widened by more
    /// than [`FEASIBILITY_TOLERANCE`]` · F`). The forces are the weighted fallback: the box
    /// point minimising `‖W (Jᵀu + w)‖`, least norm among the minimisers (module docs).
    Infeasible = 1,
    /// J is rank-deficient, an input is not finite, `m < n`, or the solution failed its
    /// checks. Every cable is at `u_min`.
    Degenerate = 2,
}

impl RedistributionStatus {
    /// The numeric code (0 solved, 1 infeasible, 2 degenerate), as the generated code
    /// returns it.
    pub const fn code(self) -> u8 {
        self as u8
    }

    /// The status of a numeric code as returned by generated code (`0.0`, `1.0`, `2.0`);
    /// `None` for anything else.
    pub fn from_code(code: f64) -> Option<RedistributionStatus> {
        if code == 0.0 {
            Some(RedistributionStatus::Solved)
        } else if code == 1.0 {
            Some(RedistributionStatus::Infeasible)
        } else if code == 2.0 {
            Some(RedistributionStatus::Degenerate)
        } else {
            None
        }
    }
}

/// Cable forces from [`redistribute`] and how they were obtained.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Redistribution<const M: usize> {
    /// Cable forces, N: always finite, inside `[u_min, u_max]` when `u_min ≤ u_max`.
    pub u: [f64; M],
    /// Whether `u` is the optimum or a fallback. Read it.
    pub status: RedistributionStatus,
    /// Iterations: G–I steps (added and dropped bounds) and dual-simplex pivots.
    pub iterations: u32,
}

/// Which bound of a cable is active.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Bound {
    /// Strictly inside the box (not in the active set).
    #[default]
    Free,
    /// At `u_min`.
    Lower,
    /// At `u_max`.
    Upper,
}

/// The active bounds of the last solution, to warm-start the next call.
///
/// Start with [`ActiveSet::new`] (cold) and pass the same value to every call: the
/// active set changes rarely along a trajectory, so a warm start usually needs no
/// iteration at all. Any content is safe: dependent or wrong bounds are dropped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ActiveSet<const M: usize> {
    bounds: [Bound; M],
}

impl<const M: usize> Default for ActiveSet<M> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const M: usize> ActiveSet<M> {
    /// No active bound (a cold start).
    pub const fn new() -> Self {
        ActiveSet {
            bounds: [Bound::Free; M],
        }
    }

    /// The active bound of cable `i` ([`Bound::Free`] for `i ≥ M`).
    pub fn bound(&self, i: usize) -> Bound {
        self.bounds.get(i).copied().unwrap_or(Bound::Free)
    }

    /// Sets the active bound of cable `i` (ignored for `i ≥ M`).
    pub fn set(&mut self, i: usize, bound: Bound) {
        if let Some(b) = self.bounds.get_mut(i) {
            *b = bound;
        }
    }

    /// Number of active bounds.
    pub fn len(&self) -> usize {
        self.bounds.iter().filter(|b| **b != Bound::Free).count()
    }

    /// Whether no bound is active.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Forgets every active bound (the next call starts cold).
    pub fn clear(&mut self) {
        self.bounds = [Bound::Free; M];
    }
}

/// The hard limit on iterations (G–I steps and dual-simplex pivots) of one call with `m`
/// cables: `4 m` (module docs, "Iteration bound"). Reaching it gives
/// [`RedistributionStatus::Degenerate`].
pub const fn iteration_limit(m: usize, _n: usize) -> u32 {
    let limit = 4 * m;
    if limit > u32::MAX as usize {
        u32::MAX
    } else {
        limit as u32
    }
}

/// Solves eq. (34–36) for fixed dimensions: `u = argmin ½‖u‖²` s.t. `−Jᵀu = w`,
/// `u_min ≤ u ≤ u_max`; when no such u exists, the weighted fallback F1–F2 (module docs,
/// step 4).
///
/// `j` is J (row i = cable i), `w` the wrench, `weights` the diagonal of W of the
/// fallback's wrench error `‖W (Jᵀu + w)‖` (positive and finite; [`wrench_weights`]; used
/// only on infeasible problems), `warm` the active set of the previous call (updated in
/// place). See the [module docs](self) for the method, the status and the
/// fallback. Never panics, never allocates, never returns a non-finite force.
pub fn redistribute<const M: usize, const N: usize>(
    j: &[[f64; N]; M],
    w: &[f64; N],
    u_min: f64,
    u_max: f64,
    weights: &[f64; N],
    warm: &mut ActiveSet<M>,
) -> Redistribution<M> {
    let weights_ok = weights.iter().all(|x| x.is_finite() && *x > 0.0);
    let first = least_norm(j, w, u_min, u_max, warm);
    if first.status != RedistributionStatus::Infeasible {
        return first;
    }
    if !weights_ok {
        warm.clear();
        return Redistribution {
            u: [u_min; M],
            status: RedistributionStatus::Degenerate,
            iterations: first.iterations,
        };
    }
    let mut iterations = first.iterations;
    // Stage 1: a minimiser of ‖W (Jᵀu + w)‖² over the box (eq. F1), from the vertex
    // nearest the wrench-exact compromise of `least_norm`.
    let Some(u1) = weighted_least_squares(j, w, u_min, u_max, weights, &first.u, &mut iterations)
    else {
        // The iteration limit or a singular free set (rounding): the least-norm compromise.
        return Redistribution {
            iterations,
            ..first
        };
    };
    // Stage 2: the least-norm forces realising the achieved wrench s* = −Jᵀu₁ (eq. F2),
    // which lies in the wrench-feasible set (on its boundary).
    let mut achieved = [0.0; N];
    for k in 0..N {
        let mut s = 0.0;
        for i in 0..M {
            s -= j[i][k] * u1[i];
        }
        achieved[k] = s;
    }
    let second = least_norm(j, &achieved, u_min, u_max, warm);
    iterations = iterations.saturating_add(second.iterations);
    // Lexicographic choice: u₂ (least norm) unless rounding in the degenerate polytope at
    // s* (a single point, generically) made its weighted error measurably larger than u₁'s.
    let u = if second.status == RedistributionStatus::Degenerate {
        warm.clear();
        u1
    } else {
        let (e1, scale) = weighted_error(j, w, &u1, weights, u_min, u_max);
        let (e2, _) = weighted_error(j, w, &second.u, weights, u_min, u_max);
        if e2 <= e1 + TIE_TOLERANCE * scale {
            second.u
        } else {
            u1
        }
    };
    Redistribution {
        u,
        status: RedistributionStatus::Infeasible,
        iterations,
    }
}

/// The least-norm problem (eq. 34–36) with the widening fallback of steps 1–3: solved, or
/// `Infeasible` with the projection of 0 onto `P(t*)`, clamped (stage 2 of the weighted
/// fallback uses it at a wrench on the boundary, where `t* = 0` up to rounding).
fn least_norm<const M: usize, const N: usize>(
    j: &[[f64; N]; M],
    w: &[f64; N],
    u_min: f64,
    u_max: f64,
    warm: &mut ActiveSet<M>,
) -> Redistribution<M> {
    let degenerate = |iterations: u32| Redistribution {
        u: [u_min; M],
        status: RedistributionStatus::Degenerate,
        iterations,
    };
    let finite = u_min.is_finite()
        && u_max.is_finite()
        && w.iter().all(|x| x.is_finite())
        && j.iter().flatten().all(|x| x.is_finite());
    if !finite || M < N {
        warm.clear();
        return Redistribution {
            // u_min may be the non-finite input.
            u: [if u_min.is_finite() { u_min } else { 0.0 }; M],
            ..degenerate(0)
        };
    }
    let Some(space) = Space::<M, N>::new(j, w) else {
        warm.clear();
        return degenerate(0);
    };

    let f = abs(u_min).max(abs(u_max));
    let mut problem = Problem {
        space: &space,
        u_min,
        u_max,
        widening: 0.0,
        scale: f.max(space.up.iter().fold(0.0, |s, x| s.max(abs(*x)))),
    };
    let limit = iteration_limit(M, N);
    let mut iterations = 0;
    let mut active = Active::<M>::new();
    let mut z = [0.0; M];
    let mut start = *warm;
    let mut vertex: Option<Certificate<M>> = None;
    loop {
        let at_vertex = vertex
            .take()
            .is_some_and(|basis| problem.start_at_vertex(&basis, &mut z, &mut active));
        if !at_vertex && !problem.warm_start(&start, &mut z, &mut active, &mut iterations, limit) {
            warm.clear();
            return degenerate(iterations);
        }
        match problem.dual_active_set(&mut z, &mut active, &mut iterations, limit) {
            Outcome::Optimal => break,
            Outcome::Infeasible {
                increment,
                certificate,
            } => {
                // The certificate proves t* ≥ widening + increment. From it, the dual
                // simplex finds t* itself (method step 3); G–I then projects onto P(t*).
                let floor = problem.widening + increment.max(problem.violation_tolerance());
                match problem.chebyshev(&certificate, &mut iterations, limit) {
                    Chebyshev::Optimal { t, basis } => {
                        problem.widening = t.max(floor);
                        vertex = Some(basis);
                    }
                    Chebyshev::Failed => {
                        problem.widening = floor;
                    }
                    Chebyshev::Limit => {
                        warm.clear();
                        return degenerate(iterations);
                    }
                }
                start = active.to_set();
            }
            Outcome::Limit => {
                warm.clear();
                return degenerate(iterations);
            }
        }
    }
    *warm = active.to_set();

    // u = u_p + N z, clamped (it is inside the box up to rounding, or up to t* for the
    // fallback).
    let mut u = [0.0; M];
    for (i, ui) in u.iter_mut().enumerate() {
        *ui = clamp(
            space.up[i] + dot(&space.basis[i], &z, space.r),
            u_min,
            u_max,
        );
    }
    let status = if problem.widening > FEASIBILITY_TOLERANCE * f {
        RedistributionStatus::Infeasible
    } else {
        RedistributionStatus::Solved
    };
    if status == RedistributionStatus::Solved && !wrench_check(j, w, &u, f) {
        return degenerate(iterations);
    }
    Redistribution {
        u,
        status,
        iterations,
    }
}

/// The hard limit on the iterations of stage 1 of the weighted fallback (one
/// bounded-variable least-squares solve on the current free set each) with `m` cables:
/// `4 m` (module docs, "Iteration bound").
pub const fn fallback_iteration_limit(m: usize, _n: usize) -> u32 {
    iteration_limit(m, _n)
}

/// Relative tolerance of the optimality test of stage 1: a cable at a bound may leave it
/// when its gradient `g_i = j_iᵀ W² e` has the wrong sign by more than this times
/// `‖W j_i‖ ‖W e‖` (the Cauchy–Schwarz bound of `|g_i|`).
pub const GRADIENT_TOLERANCE: f64 = 1e-12;

/// The weights of the fallback's wrench error for a robot's coordinates: 1 for a
/// translational coordinate (N), `length` for a rotational one (N·m, scaled by the
/// characteristic length `length` in m). `length` should be positive and finite (the
/// solver rejects other weights with [`RedistributionStatus::Degenerate`] on infeasible
/// problems).
pub fn wrench_weights<const N: usize>(dof: crate::Dof, length: f64) -> [f64; N] {
    core::array::from_fn(|k| {
        if k < dof.n() && dof.is_angle(k) {
            length
        } else {
            1.0
        }
    })
}

/// Relative tolerance of the lexicographic choice between the two stages (u₂, the least
/// norm, wins every tie up to rounding of the error; it can sit ~3e-8 F off a bound that
/// u₁ has exactly, from rounding in the degenerate stage 2): u₂ is taken
/// when `‖W e(u₂)‖ ≤ ‖W e(u₁)‖ + tol · (‖W w‖ + F Σ_i ‖W j_i‖)`.
pub const TIE_TOLERANCE: f64 = 1e-12;

/// `‖W (Jᵀu + w)‖₂` and the scale `‖W w‖₂ + F Σ_i ‖W j_i‖₂` of its rounding.
fn weighted_error<const M: usize, const N: usize>(
    j: &[[f64; N]; M],
    w: &[f64; N],
    u: &[f64; M],
    weights: &[f64; N],
    u_min: f64,
    u_max: f64,
) -> (f64, f64) {
    let f = abs(u_min).max(abs(u_max));
    let (mut error, mut ww) = (0.0, 0.0);
    for k in 0..N {
        let mut e = w[k];
        for i in 0..M {
            e += j[i][k] * u[i];
        }
        error += weights[k] * weights[k] * e * e;
        ww += weights[k] * weights[k] * w[k] * w[k];
    }
    let mut rows = 0.0;
    for i in 0..M {
        rows += sqrt(
            (0..N)
                .map(|k| weights[k] * weights[k] * j[i][k] * j[i][k])
                .sum::<f64>(),
        );
    }
    (sqrt(error), sqrt(ww) + f * rows)
}

/// Stage 1 of the weighted fallback (eq. F1): a minimiser of `½‖W (Jᵀu + w)‖²` over
/// `u_min ≤ u ≤ u_max` by bounded-variable least squares (Stark–Parker, the box form of
/// Lawson–Hanson's NNLS), from the vertex of the box nearest `start`.
///
/// Each outer step frees the fixed cable whose gradient `g = J W² e`
/// (`e = Jᵀu + w`) violates its sign condition most (`g_i < 0` at `u_min`, `g_i > 0` at
/// `u_max`); each inner step solves the free cables' normal equations
/// `(J_F W² J_Fᵀ) d_F = −g_F` (Cholesky) and moves `u_F ← u_F + α d_F` with the largest
/// `α ≤ 1` that stays in the box, fixing the cables that reach a bound. The problem is
/// infeasible, so a full step on `n` free cables with J_F of rank n (zero residual) can
/// never stay in the box: at most n cables are free, and the Cholesky factor is at most
/// n × n. `None` when the [`fallback_iteration_limit`] is reached or a free set is
/// singular.
fn weighted_least_squares<const M: usize, const N: usize>(
    j: &[[f64; N]; M],
    w: &[f64; N],
    u_min: f64,
    u_max: f64,
    weights: &[f64; N],
    start: &[f64; M],
    iterations: &mut u32,
) -> Option<[f64; M]> {
    let limit = iterations.saturating_add(fallback_iteration_limit(M, N));
    let mid = 0.5 * (u_min + u_max);
    let mut u = [0.0; M];
    let mut free = [false; M];
    for i in 0..M {
        u[i] = if start[i] < mid { u_min } else { u_max };
    }
    let w2: [f64; N] = core::array::from_fn(|k| weights[k] * weights[k]);
    // ‖W j_i‖ for the gradient tolerance.
    let row_norm: [f64; M] =
        core::array::from_fn(|i| sqrt((0..N).map(|k| w2[k] * j[i][k] * j[i][k]).sum::<f64>()));
    // Whether the last inner step used the ridge (its free cables may be off optimum).
    let mut regularised = false;
    let gradient = |u: &[f64; M]| -> ([f64; M], f64) {
        let mut e = [0.0; N];
        for k in 0..N {
            let mut s = w[k];
            for i in 0..M {
                s += j[i][k] * u[i];
            }
            e[k] = s;
        }
        let we = sqrt((0..N).map(|k| w2[k] * e[k] * e[k]).sum::<f64>());
        let g = core::array::from_fn(|i| (0..N).map(|k| j[i][k] * w2[k] * e[k]).sum::<f64>());
        (g, we)
    };
    loop {
        // Outer step: the most violated sign condition among the fixed cables.
        let (g, we) = gradient(&u);
        let mut entering: Option<(usize, f64)> = None;
        let mut free_count = 0;
        for i in 0..M {
            if free[i] {
                free_count += 1;
                continue;
            }
            let tolerance = GRADIENT_TOLERANCE * row_norm[i] * we;
            let violation = if u[i] <= u_min { -g[i] } else { g[i] };
            if violation > tolerance && entering.is_none_or(|(_, worst)| violation > worst) {
                entering = Some((i, violation));
            }
        }
        // A free cable off its subproblem optimum (after a regularised step, below) is
        // improved before anything else enters.
        let unsettled = regularised
            && (0..M).any(|i| free[i] && abs(g[i]) > GRADIENT_TOLERANCE * row_norm[i] * we);
        regularised = false;
        if !unsettled {
            let Some((t, _)) = entering else {
                return Some(u);
            };
            if free_count >= N {
                // Cannot happen in exact arithmetic (see above): the current point is
                // optimal up to rounding.
                return Some(u);
            }
            free[t] = true;
        }
        // Inner steps.
        loop {
            if *iterations >= limit {
                return None;
            }
            *iterations += 1;
            let (g, _) = gradient(&u);
            let mut index = [0usize; N];
            let mut len = 0;
            for i in 0..M {
                if free[i] && len < N {
                    index[len] = i;
                    len += 1;
                }
            }
            // H_FF = J_F W² J_Fᵀ, lower Cholesky factor in place.
            let mut h = [[0.0; N]; N];
            for a in 0..len {
                for b in 0..=a {
                    h[a][b] = (0..N)
                        .map(|k| j[index[a]][k] * w2[k] * j[index[b]][k])
                        .sum::<f64>();
                }
            }
            for c in 0..len {
                let mut pivot = h[c][c];
                for k in 0..c {
                    pivot -= h[c][k] * h[c][k];
                }
                // A free row (nearly) dependent on the others: a small ridge keeps the step
                // a descent direction (the next outer step settles the free cables).
                let scale = row_norm[index[c]] * row_norm[index[c]];
                let floor = DEPENDENCE_TOLERANCE * DEPENDENCE_TOLERANCE * scale;
                if !above(scale, 0.0) {
                    return None;
                }
                if !above(pivot, floor) {
                    regularised = true;
                    pivot = floor;
                }
                h[c][c] = sqrt(pivot);
                for r in c + 1..len {
                    let mut s = h[r][c];
                    for k in 0..c {
                        s -= h[r][k] * h[c][k];
                    }
                    h[r][c] = s / h[c][c];
                }
            }
            // L Lᵀ d = −g_F.
            let mut d = [0.0; N];
            for r in 0..len {
                let mut s = -g[index[r]];
                for k in 0..r {
                    s -= h[r][k] * d[k];
                }
                d[r] = s / h[r][r];
            }
            for r in (0..len).rev() {
                let mut s = d[r];
                for k in r + 1..len {
                    s -= h[k][r] * d[k];
                }
                d[r] = s / h[r][r];
            }
            // The largest step α ≤ 1 in the box.
            let mut alpha: f64 = 1.0;
            let mut blocking: Option<usize> = None;
            for a in 0..len {
                let i = index[a];
                let room = if d[a] > 0.0 {
                    (u_max - u[i]) / d[a]
                } else if d[a] < 0.0 {
                    (u_min - u[i]) / d[a]
                } else {
                    f64::INFINITY
                };
                if room < alpha {
                    alpha = room.max(0.0);
                    blocking = Some(a);
                }
            }
            for a in 0..len {
                let i = index[a];
                u[i] = clamp(u[i] + alpha * d[a], u_min, u_max);
            }
            if !u.iter().all(|x| x.is_finite()) {
                return None;
            }
            let Some(b) = blocking else {
                break;
            };
            // Fix the blocking cable and any other free cable that reached a bound.
            for a in 0..len {
                let i = index[a];
                if a == b || u[i] <= u_min || u[i] >= u_max {
                    u[i] = if d[a] > 0.0 { u_max } else { u_min };
                    free[i] = false;
                }
            }
        }
    }
}

/// `‖Jᵀu + w‖∞ ≤ WRENCH_TOLERANCE · (‖w‖∞ + F ‖J‖₁)`.
fn wrench_check<const M: usize, const N: usize>(
    j: &[[f64; N]; M],
    w: &[f64; N],
    u: &[f64; M],
    f: f64,
) -> bool {
    let mut residual: f64 = 0.0;
    let mut w_max: f64 = 0.0;
    let mut j_norm: f64 = 0.0;
    for k in 0..N {
        let (mut s, mut column) = (w[k], 0.0);
        for i in 0..M {
            s += j[i][k] * u[i];
            column += abs(j[i][k]);
        }
        residual = residual.max(abs(s));
        w_max = w_max.max(abs(w[k]));
        j_norm = j_norm.max(column);
    }
    residual <= WRENCH_TOLERANCE * (w_max + f * j_norm)
}

/// `x > floor`; false when either is NaN (so a NaN never passes a check).
fn above(x: f64, floor: f64) -> bool {
    x > floor
}

/// `Σ_{k<len} a_k b_k`.
fn dot<const M: usize>(a: &[f64; M], b: &[f64; M], len: usize) -> f64 {
    let mut s = 0.0;
    for k in 0..len.min(M) {
        s += a[k] * b[k];
    }
    s
}

/// The wrench equation eliminated: `u = u_p + N z` (method step 1).
struct Space<const M: usize, const N: usize> {
    /// Least-norm solution of `−Jᵀu = w`.
    up: [f64; M],
    /// Row i is `n_i`, the i-th row of the orthonormal null-space basis N (first `r`
    /// entries used).
    basis: [[f64; M]; M],
    /// Redundancy `r = M − N`.
    r: usize,
}

impl<const M: usize, const N: usize> Space<M, N> {
    /// Householder QR of J; `None` when J is rank-deficient (Hadamard ratio at most
    /// [`DEGENERACY_RATIO`]) or the factorisation overflowed.
    fn new(j: &[[f64; N]; M], w: &[f64; N]) -> Option<Self> {
        let mut a = *j;
        // Reflector k is H_k = I − β_k v_k v_kᵀ with v_k zero above row k.
        let mut reflectors = [[0.0; M]; N];
        let mut beta = [0.0; N];
        let mut ratio = 1.0;
        for k in 0..N {
            let column: f64 = (0..M).map(|i| j[i][k] * j[i][k]).sum();
            let tail: f64 = (k..M).map(|i| a[i][k] * a[i][k]).sum();
            let norm = sqrt(tail);
            let alpha = if a[k][k] > 0.0 { -norm } else { norm };
            let v = &mut reflectors[k];
            for i in k..M {
                v[i] = a[i][k];
            }
            v[k] -= alpha;
            let vtv: f64 = (k..M).map(|i| v[i] * v[i]).sum();
            if !above(vtv, 0.0) || !above(column, 0.0) {
                return None;
            }
            beta[k] = 2.0 / vtv;
            for c in k..N {
                let s: f64 = (k..M).map(|i| v[i] * a[i][c]).sum();
                for i in k..M {
                    a[i][c] -= beta[k] * s * v[i];
                }
            }
            // |R_kk| / ‖J_{:,k}‖ ≤ 1: the product is √det(JᵀJ) / Π ‖J_{:,k}‖.
            ratio *= (alpha * alpha) / column;
        }
        if !above(ratio, DEGENERACY_RATIO * DEGENERACY_RATIO) {
            return None;
        }
        // Q x = H_0 H_1 ⋯ H_{N−1} x.
        let apply_q = |x: &mut [f64; M]| {
            for k in (0..N).rev() {
                let v = &reflectors[k];
                let s: f64 = (k..M).map(|i| v[i] * x[i]).sum();
                for i in k..M {
                    x[i] -= beta[k] * s * v[i];
                }
            }
        };
        // Rᵀ y = w (forward substitution), u_p = −Q [y; 0].
        let mut y = [0.0; M];
        for k in 0..N {
            let s: f64 = (0..k).map(|i| a[i][k] * y[i]).sum();
            y[k] = (w[k] - s) / a[k][k];
        }
        apply_q(&mut y);
        let mut up = [0.0; M];
        for i in 0..M {
            up[i] = -y[i];
        }
        // N = Q₂: columns N..M of Q.
        let r = M - N;
        let mut basis = [[0.0; M]; M];
        for c in 0..r {
            let mut e = [0.0; M];
            e[N + c] = 1.0;
            apply_q(&mut e);
            for i in 0..M {
                basis[i][c] = e[i];
            }
        }
        let finite = up
            .iter()
            .chain(basis.iter().flatten())
            .all(|x| x.is_finite());
        finite.then_some(Space { up, basis, r })
    }
}

/// A bound: cable `cable` at `u_max` (`upper`) or at `u_min`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Constraint {
    cable: usize,
    upper: bool,
}

/// The current active set of the dual method: constraints, their multipliers `μ ≥ 0`.
struct Active<const M: usize> {
    constraints: [Constraint; M],
    mu: [f64; M],
    len: usize,
}

impl<const M: usize> Active<M> {
    fn new() -> Self {
        Active {
            constraints: [Constraint {
                cable: 0,
                upper: false,
            }; M],
            mu: [0.0; M],
            len: 0,
        }
    }

    fn contains(&self, c: Constraint) -> bool {
        self.constraints[..self.len].contains(&c)
    }

    fn push(&mut self, c: Constraint, mu: f64) {
        if self.len < M {
            self.constraints[self.len] = c;
            self.mu[self.len] = mu;
            self.len += 1;
        }
    }

    fn remove(&mut self, k: usize) {
        if k < self.len {
            for i in k..self.len - 1 {
                self.constraints[i] = self.constraints[i + 1];
                self.mu[i] = self.mu[i + 1];
            }
            self.len -= 1;
        }
    }

    fn to_set(&self) -> ActiveSet<M> {
        let mut set = ActiveSet::new();
        for c in &self.constraints[..self.len] {
            set.set(c.cable, if c.upper { Bound::Upper } else { Bound::Lower });
        }
        set
    }
}

/// A Gram–Schmidt factorisation `A = Q R` of the active normals (columns of A, in `ℝʳ`).
struct Factor<const M: usize> {
    /// `q[k]` is the k-th orthonormal vector.
    q: [[f64; M]; M],
    /// Upper triangular, `r[i][k]` for `i ≤ k`.
    r: [[f64; M]; M],
    len: usize,
}

impl<const M: usize> Factor<M> {
    /// The coefficients `c = Qᵀ a` and the remainder `d = a − Q c`, with one
    /// re-orthogonalisation pass (classical Gram–Schmidt twice is enough).
    fn project(&self, a: &[f64; M], dim: usize) -> ([f64; M], [f64; M]) {
        let mut c = [0.0; M];
        let mut d = *a;
        for _ in 0..2 {
            for k in 0..self.len {
                let s = dot(&self.q[k], &d, dim);
                c[k] += s;
                for i in 0..dim {
                    d[i] -= s * self.q[k][i];
                }
            }
        }
        (c, d)
    }

    /// `R⁻¹ c` (back substitution).
    fn solve_r(&self, c: &[f64; M]) -> [f64; M] {
        let mut x = [0.0; M];
        for k in (0..self.len).rev() {
            let mut s = c[k];
            for i in k + 1..self.len {
                s -= self.r[k][i] * x[i];
            }
            x[k] = s / self.r[k][k];
        }
        x
    }

    /// `R⁻ᵀ b` (forward substitution).
    fn solve_rt(&self, b: &[f64; M]) -> [f64; M] {
        let mut x = [0.0; M];
        for k in 0..self.len {
            let mut s = b[k];
            for i in 0..k {
                s -= self.r[i][k] * x[i];
            }
            x[k] = s / self.r[k][k];
        }
        x
    }
}

enum Outcome<const M: usize> {
    /// No bound is violated: `z` is optimal for `P(t)`.
    Optimal,
    /// `P(t)` is empty: the certificate proves `t* ≥ t + increment`.
    Infeasible {
        increment: f64,
        certificate: Certificate<M>,
    },
    /// The iteration limit was reached.
    Limit,
}

/// `y ≥ 0` on at most r + 1 bounds with `Σ y_k a_k = 0`, `Σ y_k = 1`: a dual-feasible point
/// of the Chebyshev LP `min t s.t. a_kᵀz − t ≤ b_k`, proving `t* ≥ −Σ y_k b_k`.
struct Certificate<const M: usize> {
    constraints: [Constraint; M],
    y: [f64; M],
    len: usize,
}

enum Chebyshev<const M: usize> {
    /// The LP optimum `t*` and an optimal basis (its r + 1 bounds and weights), to start
    /// G–I on P(t*) at the optimal vertex.
    Optimal { t: f64, basis: Certificate<M> },
    /// A singular basis (rounding); fall back to the certified lower bound.
    Failed,
    /// The iteration limit was reached.
    Limit,
}

/// A pivot of the dual simplex's Gaussian elimination counts as zero at or below this
/// times the largest entry of its column.
pub const PIVOT_TOLERANCE: f64 = 1e-12;

/// Solves the `d × d` system `a x = b` by Gaussian elimination with partial pivoting;
/// `None` if a pivot is not above [`PIVOT_TOLERANCE`] times the largest entry of its
/// column.
fn gauss_solve<const M: usize>(
    mut a: [[f64; M]; M],
    mut b: [f64; M],
    d: usize,
) -> Option<[f64; M]> {
    for c in 0..d {
        let mut p = c;
        for r in c + 1..d {
            if abs(a[r][c]) > abs(a[p][c]) {
                p = r;
            }
        }
        let mut column_max: f64 = 0.0;
        for r in 0..d {
            column_max = column_max.max(abs(a[r][c]));
        }
        if !above(abs(a[p][c]), PIVOT_TOLERANCE * column_max) {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..d {
            let factor = a[r][c] / a[c][c];
            for k in c..d {
                a[r][k] -= factor * a[c][k];
            }
            b[r] -= factor * b[c];
        }
    }
    let mut x = [0.0; M];
    for r in (0..d).rev() {
        let mut s = b[r];
        for k in r + 1..d {
            s -= a[r][k] * x[k];
        }
        x[r] = s / a[r][r];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// The projection problem in `ℝʳ` at the current widening `t` (method step 2).
struct Problem<'a, const M: usize, const N: usize> {
    space: &'a Space<M, N>,
    u_min: f64,
    u_max: f64,
    /// The widening `t` of the box.
    widening: f64,
    /// `max(F, ‖u_p‖∞)`, the magnitude of the forces in the bound tests.
    scale: f64,
}

impl<const M: usize, const N: usize> Problem<'_, M, N> {
    fn violation_tolerance(&self) -> f64 {
        VIOLATION_TOLERANCE * (self.scale + self.widening)
    }

    /// The bound's normal `a` in `ℝʳ` (`a z ≤ b`).
    fn normal(&self, c: Constraint) -> [f64; M] {
        let mut a = [0.0; M];
        for k in 0..self.space.r {
            let n = self.space.basis[c.cable][k];
            a[k] = if c.upper { n } else { -n };
        }
        a
    }

    /// The bound's right-hand side `b`: `u_max + t − u_p,i` or `u_p,i − u_min + t`.
    fn rhs(&self, c: Constraint) -> f64 {
        let up = self.space.up[c.cable];
        if c.upper {
            self.u_max + self.widening - up
        } else {
            up - self.u_min + self.widening
        }
    }

    /// The right-hand side at widening `t` instead of the current one.
    fn rhs_at(&self, c: Constraint, t: f64) -> f64 {
        self.rhs(c) - self.widening + t
    }

    /// Row `g_k = (a_k, −1)` of the Chebyshev LP in `(z, t)` (`d = r + 1` entries).
    fn lp_row(&self, c: Constraint) -> [f64; M] {
        let mut g = self.normal(c);
        g[self.space.r] = -1.0;
        g
    }

    /// The Chebyshev LP `min t s.t. a_kᵀz − t ≤ b⁰_k` (b⁰ at widening 0) by the dual
    /// simplex, starting from the dual-feasible `certificate`, completed to a basis of
    /// `d = r + 1` independent rows with zero weights. Each pivot enters the most violated
    /// bound and leaves by the ratio test, keeping `y ≥ 0`, so the dual value `−b⁰ᵀy`, a
    /// lower bound on t*, never decreases; at primal feasibility it is t*.
    fn chebyshev(
        &self,
        certificate: &Certificate<M>,
        iterations: &mut u32,
        limit: u32,
    ) -> Chebyshev<M> {
        let d = self.space.r + 1;
        if d > M {
            return Chebyshev::Failed;
        }
        let mut basis = [Constraint {
            cable: 0,
            upper: false,
        }; M];
        let mut y = [0.0; M];
        // Orthonormalised basis rows, to complete the certificate with independent rows.
        let mut ortho = [[0.0; M]; M];
        let mut len = 0;
        let mut add = |c: Constraint, weight: f64, len: &mut usize| -> bool {
            if *len >= d || basis[..*len].contains(&c) {
                return false;
            }
            let mut g = self.lp_row(c);
            for _ in 0..2 {
                for k in 0..*len {
                    let s = dot(&ortho[k], &g, d);
                    for i in 0..d {
                        g[i] -= s * ortho[k][i];
                    }
                }
            }
            let norm = sqrt(dot(&g, &g, d));
            if !above(norm, DEPENDENCE_TOLERANCE) {
                return false;
            }
            for i in 0..d {
                ortho[*len][i] = g[i] / norm;
            }
            basis[*len] = c;
            y[*len] = weight;
            *len += 1;
            true
        };
        for k in 0..certificate.len {
            add(certificate.constraints[k], certificate.y[k], &mut len);
        }
        'complete: for cable in 0..M {
            for upper in [true, false] {
                if len >= d {
                    break 'complete;
                }
                add(Constraint { cable, upper }, 0.0, &mut len);
            }
        }
        if len < d {
            return Chebyshev::Failed;
        }
        loop {
            // The primal vertex: g_kᵀ x = b⁰_k on the basis.
            let mut g = [[0.0; M]; M];
            let mut b = [0.0; M];
            for k in 0..d {
                g[k] = self.lp_row(basis[k]);
                b[k] = self.rhs_at(basis[k], 0.0);
            }
            let Some(x) = gauss_solve(g, b, d) else {
                return Chebyshev::Failed;
            };
            let t = x[d - 1];
            let tolerance = VIOLATION_TOLERANCE * (self.scale + abs(t));
            let mut entering: Option<(Constraint, f64)> = None;
            for cable in 0..M {
                for upper in [true, false] {
                    let c = Constraint { cable, upper };
                    let v = dot(&self.normal(c), &x, d - 1) - t - self.rhs_at(c, 0.0);
                    if v > tolerance
                        && !basis[..d].contains(&c)
                        && entering.is_none_or(|(_, worst)| v > worst)
                    {
                        entering = Some((c, v));
                    }
                }
            }
            let Some((e, _)) = entering else {
                return Chebyshev::Optimal {
                    t,
                    basis: Certificate {
                        constraints: basis,
                        y,
                        len: d,
                    },
                };
            };
            if *iterations >= limit {
                return Chebyshev::Limit;
            }
            *iterations += 1;
            // g_e = Σ_B α_l g_l: Gᵀ α = g_e.
            let mut gt = [[0.0; M]; M];
            for r in 0..d {
                for c in 0..d {
                    gt[r][c] = g[c][r];
                }
            }
            let Some(alpha) = gauss_solve(gt, self.lp_row(e), d) else {
                return Chebyshev::Failed;
            };
            let mut leaving: Option<(usize, f64)> = None;
            for l in 0..d {
                if alpha[l] > STEP_TOLERANCE {
                    let ratio = y[l].max(0.0) / alpha[l];
                    if leaving.is_none_or(|(_, best)| ratio < best) {
                        leaving = Some((l, ratio));
                    }
                }
            }
            let Some((l, theta)) = leaving else {
                return Chebyshev::Failed;
            };
            for k in 0..d {
                y[k] = (y[k] - theta * alpha[k]).max(0.0);
            }
            basis[l] = e;
            y[l] = theta;
        }
    }

    fn violation(&self, c: Constraint, z: &[f64; M]) -> f64 {
        dot(&self.normal(c), z, self.space.r) - self.rhs(c)
    }

    /// The most violated bound outside the active set (lowest cable first on ties).
    fn most_violated(&self, z: &[f64; M], active: &Active<M>) -> Option<Constraint> {
        let tolerance = self.violation_tolerance();
        let mut best: Option<(Constraint, f64)> = None;
        for cable in 0..M {
            for upper in [true, false] {
                let c = Constraint { cable, upper };
                let v = self.violation(c, z);
                if v > tolerance && !active.contains(c) && best.is_none_or(|(_, worst)| v > worst) {
                    best = Some((c, v));
                }
            }
        }
        best.map(|(c, _)| c)
    }

    /// Gram–Schmidt factorisation of the active normals; `None` if one is dependent.
    fn factor(&self, active: &Active<M>) -> Option<Factor<M>> {
        let mut f = Factor {
            q: [[0.0; M]; M],
            r: [[0.0; M]; M],
            len: 0,
        };
        let dim = self.space.r;
        for k in 0..active.len {
            let (c, d) = f.project(&self.normal(active.constraints[k]), dim);
            let norm = sqrt(dot(&d, &d, dim));
            if !above(norm, DEPENDENCE_TOLERANCE) {
                return None;
            }
            for i in 0..k {
                f.r[i][k] = c[i];
            }
            f.r[k][k] = norm;
            for i in 0..dim {
                f.q[k][i] = d[i] / norm;
            }
            f.len = k + 1;
        }
        Some(f)
    }

    /// Builds a dual-feasible start from `start`: its independent bounds (at most r, in
    /// cable order), `z` the least-norm point on their hyperplanes, `μ = −(AᵀA)⁻¹ b_A`;
    /// bounds with a negative multiplier are dropped one at a time (each an iteration).
    /// `false` only if the iteration limit is reached.
    fn warm_start(
        &self,
        start: &ActiveSet<M>,
        z: &mut [f64; M],
        active: &mut Active<M>,
        iterations: &mut u32,
        limit: u32,
    ) -> bool {
        let dim = self.space.r;
        *active = Active::new();
        for cable in 0..M {
            let upper = match start.bound(cable) {
                Bound::Free => continue,
                Bound::Lower => false,
                Bound::Upper => true,
            };
            if active.len >= dim {
                break;
            }
            active.push(Constraint { cable, upper }, 0.0);
            if self.factor(active).is_none() {
                active.len -= 1;
            }
        }
        loop {
            if !self.settle(z, active) {
                // Cannot happen (only independent bounds were kept); start cold.
                *active = Active::new();
                *z = [0.0; M];
                return true;
            }
            let mut worst: Option<usize> = None;
            for k in 0..active.len {
                if active.mu[k] < 0.0 && worst.is_none_or(|w| active.mu[k] < active.mu[w]) {
                    worst = Some(k);
                }
            }
            match worst {
                None => return true,
                Some(k) => {
                    if *iterations >= limit {
                        return false;
                    }
                    *iterations += 1;
                    active.remove(k);
                }
            }
        }
    }

    /// `z` the least-norm point on the hyperplanes of the active bounds,
    /// `z = A (AᵀA)⁻¹ b_A = Q R⁻ᵀ b_A`, and their multipliers `μ = −R⁻¹ R⁻ᵀ b_A` (so that
    /// `z + A μ = 0`); `false` if the active normals are dependent.
    fn settle(&self, z: &mut [f64; M], active: &mut Active<M>) -> bool {
        let dim = self.space.r;
        let Some(f) = self.factor(active) else {
            return false;
        };
        let mut b = [0.0; M];
        for k in 0..active.len {
            b[k] = self.rhs(active.constraints[k]);
        }
        let s = f.solve_rt(&b);
        *z = [0.0; M];
        for k in 0..f.len {
            for i in 0..dim {
                z[i] += s[k] * f.q[k][i];
            }
        }
        let mu = f.solve_r(&s);
        for k in 0..active.len {
            active.mu[k] = -mu[k];
        }
        true
    }

    /// Starts G–I at the optimal vertex of the Chebyshev LP: the r of its r + 1 basis
    /// bounds whose multipliers at the vertex are non-negative (leaving out the first one
    /// for which that holds; `z` is then the vertex itself). `false` if there is none.
    fn start_at_vertex(
        &self,
        basis: &Certificate<M>,
        z: &mut [f64; M],
        active: &mut Active<M>,
    ) -> bool {
        for skip in 0..basis.len {
            *active = Active::new();
            for k in 0..basis.len {
                if k != skip {
                    active.push(basis.constraints[k], 0.0);
                }
            }
            if self.settle(z, active) && active.mu[..active.len].iter().all(|&mu| mu >= 0.0) {
                return true;
            }
        }
        *active = Active::new();
        *z = [0.0; M];
        false
    }

    /// Goldfarb–Idnani from a dual-feasible `(z, active)`.
    fn dual_active_set(
        &self,
        z: &mut [f64; M],
        active: &mut Active<M>,
        iterations: &mut u32,
        limit: u32,
    ) -> Outcome<M> {
        let dim = self.space.r;
        while let Some(j) = self.most_violated(z, active) {
            let a = self.normal(j);
            let mut mu_j = 0.0;
            loop {
                if *iterations >= limit {
                    return Outcome::Limit;
                }
                *iterations += 1;
                let Some(f) = self.factor(active) else {
                    return Outcome::Limit;
                };
                // Primal direction d = (I − Q Qᵀ) a_j, dual direction r̃ = R⁻¹ Qᵀ a_j:
                // along z − s d, μ_A − s r̃, μ_j + s the stationarity z + A μ + μ_j a_j = 0
                // and the active equalities hold.
                let (c, d) = f.project(&a, dim);
                let step = f.solve_r(&c);
                let violation = self.violation(j, z).max(0.0);
                let d2 = dot(&d, &d, dim);
                let full = d2 > DEPENDENCE_TOLERANCE * DEPENDENCE_TOLERANCE;
                // Partial step: the first multiplier to reach zero.
                let mut partial: Option<(usize, f64)> = None;
                for k in 0..active.len {
                    if step[k] > STEP_TOLERANCE {
                        let s = active.mu[k].max(0.0) / step[k];
                        if partial.is_none_or(|(_, best)| s < best) {
                            partial = Some((k, s));
                        }
                    }
                }
                let full_step = if full { violation / d2 } else { f64::INFINITY };
                let (s, drop) = match partial {
                    Some((k, s)) if s < full_step => (s, Some(k)),
                    _ if full => (full_step, None),
                    _ => {
                        // a_j = A r̃ with r̃ ≤ 0: y = (1, −r̃) ≥ 0, Σ y_k a_k = 0, and
                        // Σ y_k b_k = b_j − a_jᵀz = −violation.
                        let mut certificate = Certificate {
                            constraints: [j; M],
                            y: [0.0; M],
                            len: 1,
                        };
                        let mut weight = 1.0;
                        for k in 0..active.len {
                            let yk = (-step[k]).max(0.0);
                            weight += yk;
                            if certificate.len < M {
                                certificate.constraints[certificate.len] = active.constraints[k];
                                certificate.y[certificate.len] = yk;
                                certificate.len += 1;
                            }
                        }
                        certificate.y[0] = 1.0;
                        for k in 0..certificate.len {
                            certificate.y[k] /= weight;
                        }
                        return Outcome::Infeasible {
                            increment: violation / weight,
                            certificate,
                        };
                    }
                };
                for i in 0..dim {
                    z[i] -= s * d[i];
                }
                for k in 0..active.len {
                    active.mu[k] = (active.mu[k] - s * step[k]).max(0.0);
                }
                mu_j += s;
                match drop {
                    None => {
                        active.push(j, mu_j);
                        break;
                    }
                    Some(k) => active.remove(k),
                }
            }
        }
        Outcome::Optimal
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A planar 4-cable J (rows: unit vectors and moment arms), full rank.
    const J4: [[f64; 3]; 4] = [
        [0.6, -0.8, 0.05],
        [-0.6, -0.8, -0.05],
        [0.6, 0.8, -0.04],
        [-0.6, 0.8, 0.04],
    ];

    /// Unit force weights, 0.1 m for the moment.
    const W3: [f64; 3] = [1.0, 1.0, 0.1];

    fn residual<const M: usize, const N: usize>(
        j: &[[f64; N]; M],
        w: &[f64; N],
        u: &[f64; M],
    ) -> f64 {
        (0..N)
            .map(|k| abs((0..M).map(|i| j[i][k] * u[i]).sum::<f64>() + w[k]))
            .fold(0.0, f64::max)
    }

    #[test]
    fn interior_optimum_is_the_least_norm_solution() {
        let u_star = [50.0, 50.0, 50.0, 50.0];
        let w: [f64; 3] =
            core::array::from_fn(|k| -(0..4).map(|i| J4[i][k] * u_star[i]).sum::<f64>());
        let r = redistribute(&J4, &w, 10.0, 100.0, &W3, &mut ActiveSet::new());
        assert_eq!(r.status, RedistributionStatus::Solved);
        assert!(residual(&J4, &w, &r.u) < 1e-12);
        assert!(r.u.iter().all(|&u| (10.0..=100.0).contains(&u)));
    }

    #[test]
    fn ten_times_the_load_is_infeasible_and_stays_in_the_box() {
        let w = [0.0, 2000.0, 0.0];
        let r = redistribute(&J4, &w, 10.0, 100.0, &W3, &mut ActiveSet::new());
        assert_eq!(r.status, RedistributionStatus::Infeasible);
        assert!(r.u.iter().all(|&u| (10.0..=100.0).contains(&u)));
    }

    #[test]
    fn rank_deficient_or_non_finite_input_is_degenerate() {
        let j = [[1.0, 2.0], [2.0, 4.0], [3.0, 6.0]];
        let r = redistribute(&j, &[1.0, 1.0], 0.0, 10.0, &[1.0; 2], &mut ActiveSet::new());
        assert_eq!(r.status, RedistributionStatus::Degenerate);
        assert_eq!(r.u, [0.0; 3]);
        let r = redistribute(
            &J4,
            &[f64::NAN, 0.0, 0.0],
            1.0,
            10.0,
            &W3,
            &mut ActiveSet::new(),
        );
        assert_eq!(r.status, RedistributionStatus::Degenerate);
        assert_eq!(r.u, [1.0; 4]);
    }

    #[test]
    fn status_codes_round_trip() {
        for s in [
            RedistributionStatus::Solved,
            RedistributionStatus::Infeasible,
            RedistributionStatus::Degenerate,
        ] {
            assert_eq!(
                RedistributionStatus::from_code(f64::from(s.code())),
                Some(s)
            );
        }
        assert_eq!(RedistributionStatus::from_code(0.5), None);
    }
}
