//! `FB_Redistribute` for redundancy r = m − n ≥ 2: taut-core's fixed-dimension active-set
//! solver ([`taut_core::redistribution::redistribute`]) printed as Structured Text, function
//! for function and operation for operation, so that the PLC computes the Rust's forces,
//! status and iteration count bit for bit (`stinterp/tests/st_redistribute.rs` holds the
//! two together on ≥ 10⁴ problems per robot; `st_controller.rs` in closed loop).
//!
//! The Rust is the source of truth: every METHOD below names the Rust function it prints,
//! and its statements follow the Rust's in order. The translation rules:
//!
//! - sizes are literals (m cables, n coordinates, r = m − n, d = r + 1); 1-based arrays;
//! - a `Constraint { cable, upper }` is one INT: `+cable` for its upper bound `u_max`,
//!   `−cable` for its lower bound `u_min`; the `ActiveSet` warm start is `aBound`
//!   (0 free, −1 at `u_min`, +1 at `u_max`), the block's only state between calls;
//! - a Rust `loop`/`while` becomes a `FOR` with the bound the Rust's iteration counter
//!   implies (every pass but the last takes an iteration, or removes an active bound)
//!   and `EXIT`/`RETURN`; the loop's end without an exit cannot happen and is treated as
//!   the iteration limit;
//! - sums start where the Rust's do: `Iterator::sum` at −0.0 (`fS := -0.0`), an
//!   accumulator at 0.0 (the two differ only in the sign of a zero, which the bit-exact
//!   comparison sees);
//! - `x.max(0.0)` with the constant second compiles on x86-64 to `x > 0.0 ? x : 0.0`
//!   (+0.0 for −0.0), which `F_PositivePart` prints; every other `max` is `F_Max`
//!   (ties give the first operand); `clamp` is `F_Clamp`;
//! - Rust's `f64::INFINITY` (an empty step bound) becomes a flag; Rust's `Option` and
//!   `enum` results become a BOOL or INT outcome in the block's `VAR`, written by the
//!   METHOD that computes them (methods here return nothing);
//! - every division is guarded by `IF <divisor> <> 0.0` (the gate's rule); each divisor is
//!   a norm or pivot above a positive tolerance, or a sum ≥ 1, so the guard never fails
//!   (where the Rust would divide by zero — an overflow of absurd inputs — its non-finite
//!   result leads to the same outcome as the `ELSE`).
//!
//! After the finiteness check of the inputs no value is NaN (an operation making one
//! would be an IEEE invalid operation, which `stinterp` reports as an error), so the
//! ordered comparisons never see a NaN.

use taut_core::redistribution::{
    DEGENERACY_RATIO, DEPENDENCE_TOLERANCE, FEASIBILITY_TOLERANCE, GRADIENT_TOLERANCE,
    PIVOT_TOLERANCE, STEP_TOLERANCE, TIE_TOLERANCE, VIOLATION_TOLERANCE, WRENCH_TOLERANCE,
    fallback_iteration_limit, iteration_limit,
};

use super::*;

/// The name of the GVL constant holding the fallback's weights W (robots of r ≥ 2).
pub(super) const WEIGHTS: &str = "aRedistributionWeights";

/// Whether `code`'s robot gets the active-set `FB_Redistribute` (redundancy ≥ 2; the
/// robots of redundancy 1 get the closed form from the IR).
pub(super) fn has_active_set(code: &RobotCode) -> bool {
    code.m >= code.n + 2
}

/// The helper functions of the active-set block: `F_PositivePart` (Rust's `x.max(0.0)`)
/// and `F_Clamp` (`taut_core::scalar::clamp`).
pub(super) fn active_set_helpers(code: &RobotCode, version: &str) -> Vec<Pou> {
    let input = |name: &str| Var::new(name, Ty::LReal, "");
    let helper = |name: &str, what: &str, inputs: Vec<Var>, body: &str| {
        let mut comment = vec![format!("{name}: {what}")];
        comment.extend(provenance(code, version));
        Pou {
            name: name.into(),
            kind: Kind::Function,
            extends: None,
            comment,
            inputs,
            outputs: Vec::new(),
            locals: Vec::new(),
            temps: Vec::new(),
            body: body
                .trim_matches('\n')
                .lines()
                .map(str::to_string)
                .collect(),
            methods: Vec::new(),
        }
    };
    vec![
        helper(
            "F_PositivePart",
            "MAX(fX, 0.0) as Rust's fX.max(0.0) with the constant second operand compiles on \
             x86-64: fX if fX > 0.0, else 0.0 (so +0.0 for -0.0 and for NaN), tested on the \
             bits (no floating-point comparison).",
            vec![input("fX")],
            r"
IF F_IsPositive(fX) THEN
    F_PositivePart := fX;
ELSE
    F_PositivePart := 0.0;
END_IF;
",
        ),
        helper(
            "F_Clamp",
            "fX clamped into [fLo, fHi] as taut_core::scalar::clamp: fHi if fX > fHi, fX if \
             fX >= fLo, else fLo (also for a NaN fX, tested on the bits first); fLo and fHi \
             are not NaN.",
            vec![input("fX"), input("fLo"), input("fHi")],
            r"
IF F_IsNaN(fX) THEN
    F_Clamp := fLo;
ELSIF fX > fHi THEN
    F_Clamp := fHi;
ELSIF fX >= fLo THEN
    F_Clamp := fX;
ELSE
    F_Clamp := fLo;
END_IF;
",
        ),
    ]
}

/// How `FB_Controller` calls its robot's `FB_Redistribute`: the input names (J, wrench,
/// u_min, u_max), the outputs (forces, status), the warm start to clear on a reset, and
/// the words for the block's header.
pub(super) struct RedistributeCall {
    pub(super) inputs: [String; 4],
    pub(super) forces: String,
    pub(super) status: String,
    /// A METHOD of the block that clears its state (`Reset` of the active set).
    pub(super) cold_start: Option<&'static str>,
    /// What the redistribution is, for comments.
    pub(super) what: &'static str,
}

/// The redistribution block of `code`'s robot as `FB_Controller` calls it: the closed form
/// of redundancy 1 (the IR function `redistribute`), or the active-set block of r ≥ 2;
/// `None` if there is neither.
pub(super) fn redistribute_call(code: &RobotCode) -> Result<Option<RedistributeCall>, StError> {
    if has_active_set(code) {
        return Ok(Some(RedistributeCall {
            inputs: ["aJ", "aWrench", "fUMin", "fUMax"].map(String::from),
            forces: "aForces".into(),
            status: "eStatus".into(),
            cold_start: Some("Reset"),
            what: "the active-set method for redundancy >= 2 (warm-started)",
        }));
    }
    let Some(f) = code.functions.iter().find(|f| f.name == "redistribute") else {
        return Ok(None);
    };
    let shapes: Vec<Shape> = f.args.iter().map(|p| p.shape).collect();
    let results: Vec<Shape> = f.results.iter().map(|p| p.shape).collect();
    if code.m != code.n + 1
        || shapes
            != [
                Shape::Matrix(code.m, code.n),
                Shape::Vector(code.n),
                Shape::Scalar,
                Shape::Scalar,
            ]
        || results != [Shape::Vector(code.m), Shape::Scalar]
    {
        return Err(error(
            &f.name,
            "must map (j: [m][n], w: [n], u_min, u_max) to (u: [m], status)",
        ));
    }
    Ok(Some(RedistributeCall {
        inputs: [0, 1, 2, 3].map(|k| param_name(&f.args[k])),
        forces: param_name(&f.results[0]),
        status: param_name(&f.results[1]),
        cold_start: None,
        what: "the closed form for redundancy 1",
    }))
}

/// taut-core's solver (the function the compiled controller calls) on `problems` in
/// order, with one warm start: each problem is J (row-major, m × n), w, u_min, u_max
/// flattened; each result the forces and the status code. For the TcUnit suite's
/// recorded vectors. `None` for dimensions without an instance here (the solver is
/// generic over m and n): n = 3 with m = 5..=8, n = 6 with m = 8..=12.
pub(super) fn core_sequence(
    m: usize,
    n: usize,
    weights: &[f64],
    problems: &[Vec<f64>],
) -> Option<Vec<Vec<f64>>> {
    fn run<const M: usize, const N: usize>(
        weights: &[f64],
        problems: &[Vec<f64>],
    ) -> Option<Vec<Vec<f64>>> {
        let weights: [f64; N] = weights.try_into().ok()?;
        let mut warm = taut_core::redistribution::ActiveSet::<M>::new();
        problems
            .iter()
            .map(|x| {
                if x.len() != M * N + N + 2 {
                    return None;
                }
                let j: [[f64; N]; M] =
                    std::array::from_fn(|i| std::array::from_fn(|k| x[i * N + k]));
                let w: [f64; N] = std::array::from_fn(|k| x[M * N + k]);
                let (u_min, u_max) = (x[M * N + N], x[M * N + N + 1]);
                let r = taut_core::redistribution::redistribute(
                    &j, &w, u_min, u_max, &weights, &mut warm,
                );
                let mut out = r.u.to_vec();
                out.push(f64::from(r.status.code()));
                Some(out)
            })
            .collect()
    }
    macro_rules! dispatch {
        ($($n:literal => [$($m:literal),*]);*) => {
            match (m, n) {
                $($(($m, $n) => run::<$m, $n>(weights, problems),)*)*
                _ => None,
            }
        };
    }
    dispatch!(3 => [5, 6, 7, 8]; 6 => [8, 9, 10, 11, 12])
}

/// The sizes and constants the ST text of the solver is written in.
struct Sizes {
    m: usize,
    n: usize,
    r: usize,
    limit: u32,
}

impl Sizes {
    fn of(code: &RobotCode) -> Sizes {
        Sizes {
            m: code.m,
            n: code.n,
            r: code.m - code.n,
            limit: iteration_limit(code.m, code.n),
        }
    }

    /// `text` with `{M}`, `{N}`, `{R}`, `{D}` (r + 1), `{N1}` (n + 1), `{LIMIT}`,
    /// `{PASSES}` (limit + 1), `{R1}` (r + 1 passes of the warm start), the fallback's limit
    /// `{WLS_LIMIT}` and the tolerances (`{FEASIBILITY}`, …) replaced by literals.
    fn fill(&self, text: &str) -> String {
        let lit = |x: f64| literal(x).expect("the solver's tolerances are finite");
        let wls = fallback_iteration_limit(self.m, self.n);
        let pairs: [(&str, String); 18] = [
            ("{M}", self.m.to_string()),
            ("{N}", self.n.to_string()),
            ("{R}", self.r.to_string()),
            ("{D}", (self.r + 1).to_string()),
            ("{R1}", (self.r + 1).to_string()),
            ("{N1}", (self.n + 1).to_string()),
            ("{LIMIT}", self.limit.to_string()),
            ("{PASSES}", (self.limit + 1).to_string()),
            ("{WLS_LIMIT}", wls.to_string()),
            ("{WLS_PASSES}", (wls + 1).to_string()),
            ("{FEASIBILITY}", lit(FEASIBILITY_TOLERANCE)),
            ("{WRENCH}", lit(WRENCH_TOLERANCE)),
            ("{DEGENERACY2}", lit(DEGENERACY_RATIO * DEGENERACY_RATIO)),
            (
                "{DEPENDENCE2}",
                lit(DEPENDENCE_TOLERANCE * DEPENDENCE_TOLERANCE),
            ),
            ("{DEPENDENCE}", lit(DEPENDENCE_TOLERANCE)),
            ("{VIOLATION}", lit(VIOLATION_TOLERANCE)),
            ("{STEP}", lit(STEP_TOLERANCE)),
            ("{GRADIENT}", lit(GRADIENT_TOLERANCE)),
        ];
        let mut out = text.to_string();
        for (token, value) in pairs {
            out = out.replace(token, &value);
        }
        out.replace("{TIE}", &lit(TIE_TOLERANCE))
            .replace("{PIVOT}", &lit(PIVOT_TOLERANCE))
            .replace("{WEIGHTS}", &format!("{GVL}.{WEIGHTS}"))
    }

    fn lines(&self, text: &str) -> Vec<String> {
        self.fill(text.trim_matches('\n'))
            .lines()
            .map(str::to_string)
            .collect()
    }
}

/// An anonymous working array `ARRAY[1..d1, …] OF elem` (the block's own `VAR`).
fn work(dims: &[usize], elem: Ty) -> Ty {
    Ty::Work(dims.to_vec(), Box::new(elem))
}

/// The methods of the block: name, whether PRIVATE, comment, inputs, temporaries, body.
type MethodText = (
    &'static str,
    bool,
    &'static str,
    Vec<Var>,
    Vec<Var>,
    &'static str,
);

/// `FB_Redistribute` of a robot of redundancy ≥ 2 (see the [module docs](self)).
pub(super) fn active_set_block(code: &RobotCode, version: &str) -> Result<Pou, StError> {
    let s = Sizes::of(code);
    let (m, n, r) = (s.m, s.n, s.r);
    let d = r + 1;
    let weights = code
        .vector_constants
        .iter()
        .find(|(name, _, _)| name == "redistribution_weights")
        .map(|(_, w, _)| w.clone())
        .ok_or_else(|| error("FB_Redistribute", "the robot has no redistribution weights"))?;
    if weights.len() != n || weights.iter().any(|w| !(w.is_finite() && *w > 0.0)) {
        // taut-core checks the weights on every infeasible call; the ST takes them as
        // positive finite constants, so the emitter checks them once.
        return Err(error(
            "FB_Redistribute",
            "the weights of the fallback must be n positive finite numbers",
        ));
    }
    let vec_m = || Ty::array(code, &[m]);
    let vec_n = || Ty::array(code, &[n]);
    let real = |name: &str, doc: &str| Var::new(name, Ty::LReal, doc);
    let int = |name: &str, doc: &str| Var::new(name, Ty::Int, doc);
    let flag = |name: &str, doc: &str| Var::new(name, Ty::Bool, doc);
    let arr =
        |name: &str, dims: &[usize], elem: Ty, doc: &str| Var::new(name, work(dims, elem), doc);

    let inputs = vec![
        Var::new(
            "aJ",
            Ty::array(code, &[m, n]),
            "j: J, with l̇ = J q̇ (row i = cable i)",
        ),
        Var::new("aWrench", vec_n(), "w: the wrench −Jᵀu to realise (N, N·m)"),
        real("fUMin", "u_min: lower cable-force limit (N)"),
        real("fUMax", "u_max: upper cable-force limit (N)"),
    ];
    let outputs = vec![
        Var::new(
            "aForces",
            vec_m(),
            "u: cable forces (N), always finite and in [u_min, u_max] (u_min ≤ u_max)",
        ),
        Var::new(
            "eStatus",
            Ty::Status,
            "Ok (solved), Infeasible (the weighted fallback) or Degenerate (all u_min), as \
             taut_core's RedistributionStatus",
        ),
        int(
            "nIterations",
            "active-set steps and dual-simplex pivots of this call, as the Rust's `iterations`",
        ),
    ];
    let locals = vec![
        arr(
            "aBound",
            &[m],
            Ty::Int,
            "the warm start (taut_core ActiveSet): per cable 0 free, -1 at u_min, +1 at u_max",
        ),
        // least_norm's result and problem
        Var::new("aLnForces", vec_m(), "LeastNorm: the forces"),
        Var::new("eLnStatus", Ty::Status, "LeastNorm: the status"),
        int("nLnIterations", "LeastNorm: its iterations"),
        Var::new("aTarget", vec_n(), "LeastNorm: the wrench it realises"),
        Var::new(
            "aFirst",
            vec_m(),
            "the first LeastNorm's forces (the compromise)",
        ),
        Var::new("aAchieved", vec_n(), "the wrench s* = -J^T u1 of stage 1"),
        real("fForceScale", "F = MAX(|u_min|, |u_max|)"),
        real(
            "fScale",
            "MAX(F, |u_p|): the magnitude of the forces in the bound tests",
        ),
        real("fWidening", "the widening t of the box"),
        int("nIter", "LeastNorm's iteration counter"),
        // Space
        Var::new("aUp", vec_m(), "u_p: the least-norm solution of -J^T u = w"),
        arr(
            "aBasis",
            &[m, r],
            Ty::LReal,
            "N: an orthonormal basis of null(J^T), row i = n_i",
        ),
        flag(
            "bSpaceOk",
            "Space: J has full rank and the factorisation is finite",
        ),
        Var::new(
            "aQr",
            Ty::array(code, &[m, n]),
            "Space: J, reduced to R in place",
        ),
        arr(
            "aRefl",
            &[n, m],
            Ty::LReal,
            "Space: the Householder vectors v_k (rows)",
        ),
        Var::new(
            "aReflBeta",
            vec_n(),
            "Space: the Householder factors beta_k",
        ),
        Var::new(
            "aX",
            vec_m(),
            "ApplyQ: the vector it multiplies by Q in place",
        ),
        // the active set
        arr(
            "aActCon",
            &[m],
            Ty::Int,
            "the active bounds (+cable upper, -cable lower)",
        ),
        arr("aActMu", &[m], Ty::LReal, "their multipliers mu >= 0"),
        int("nActLen", "the number of active bounds"),
        arr("aZ", &[r], Ty::LReal, "z: the point in R^r (u = u_p + N z)"),
        arr(
            "aStartBound",
            &[m],
            Ty::Int,
            "the active set to start the next pass from",
        ),
        arr(
            "aSet",
            &[m],
            Ty::Int,
            "ActiveToSet: the active set as per-cable bounds",
        ),
        // Factor and the triangular solves
        arr(
            "aQ",
            &[m, r],
            Ty::LReal,
            "Factor: the orthonormal q_k (rows)",
        ),
        arr("aRf", &[m, m], Ty::LReal, "Factor: R, upper triangular"),
        int("nFacLen", "Factor: the factored bounds"),
        flag(
            "bFacOk",
            "Factor: every active normal is independent of the ones before",
        ),
        arr("aPa", &[r], Ty::LReal, "Project: the vector a"),
        arr("aPc", &[m], Ty::LReal, "Project: c = Q^T a"),
        arr("aPd", &[r], Ty::LReal, "Project: d = a - Q c"),
        arr(
            "aSolveIn",
            &[m],
            Ty::LReal,
            "SolveR, SolveRt: the right-hand side",
        ),
        arr(
            "aSolveOut",
            &[m],
            Ty::LReal,
            "SolveR, SolveRt: the solution",
        ),
        arr(
            "aNormal",
            &[r],
            Ty::LReal,
            "Normal: the bound's normal a in R^r",
        ),
        real("fRhs", "Rhs: the bound's right-hand side b"),
        real("fViolation", "Violation: a^T z - b"),
        flag("bSettled", "Settle: the active normals are independent"),
        flag(
            "bStarted",
            "WarmStart, StartAtVertex: the start is dual feasible",
        ),
        int("nViolated", "MostViolated: the bound, 0 for none"),
        // the dual active-set method
        int(
            "nOutcome",
            "DualActiveSet: 0 optimal, 1 infeasible (certificate), 2 limit",
        ),
        real("fIncrement", "DualActiveSet: the certified increase of t*"),
        arr(
            "aCertCon",
            &[m],
            Ty::Int,
            "the infeasibility certificate: bounds",
        ),
        arr(
            "aCertY",
            &[m],
            Ty::LReal,
            "the certificate's weights y >= 0",
        ),
        int("nCertLen", "the certificate's length"),
        arr(
            "aAj",
            &[r],
            Ty::LReal,
            "DualActiveSet: the normal of the entering bound",
        ),
        arr(
            "aStep",
            &[m],
            Ty::LReal,
            "DualActiveSet: the dual step r~ = R^-1 Q^T a_j",
        ),
        // the Chebyshev LP
        int(
            "nChebyshev",
            "Chebyshev: 0 optimal, 1 failed (singular), 2 limit",
        ),
        real("fT", "Chebyshev: the LP optimum t*"),
        arr("aBasisCon", &[m], Ty::Int, "Chebyshev: the basis bounds"),
        arr("aBasisY", &[m], Ty::LReal, "Chebyshev: the basis weights y"),
        int("nBasisLen", "Chebyshev: the basis length"),
        arr(
            "aOrtho",
            &[d, d],
            Ty::LReal,
            "AddToBasis: the orthonormalised basis rows",
        ),
        arr("aLpRow", &[d], Ty::LReal, "LpRow: (a, -1)"),
        arr("aLpG", &[d, d], Ty::LReal, "Chebyshev: the basis rows G"),
        arr(
            "aGa",
            &[d, d],
            Ty::LReal,
            "GaussSolve: the matrix (overwritten)",
        ),
        arr(
            "aGb",
            &[d],
            Ty::LReal,
            "GaussSolve: the right-hand side (overwritten)",
        ),
        arr("aGx", &[d], Ty::LReal, "GaussSolve: the solution"),
        flag(
            "bGaussOk",
            "GaussSolve: every pivot was large enough, x finite",
        ),
        // the weighted fallback
        Var::new("aU1", vec_m(), "WeightedLeastSquares: u1"),
        flag("bWlsOk", "WeightedLeastSquares: u1 was found"),
        arr(
            "aFree",
            &[m],
            Ty::Bool,
            "WeightedLeastSquares: the free cables",
        ),
        Var::new("aRowNorm", vec_m(), "|W j_i|"),
        Var::new("aW2", vec_n(), "W^2"),
        Var::new("aGrad", vec_m(), "Gradient: g = J W^2 e"),
        Var::new("aE", vec_n(), "Gradient: e = J^T u + w"),
        real("fWe", "Gradient: |W e|"),
        arr("aIndex", &[n], Ty::Int, "the free cables in order"),
        Var::new(
            "aH",
            Ty::array(code, &[n, n]),
            "J_F W^2 J_F^T and its Cholesky factor",
        ),
        Var::new("aDir", vec_n(), "the step d_F"),
        real("fErr", "WeightedError: |W (J^T u + w)|"),
        real("fErrScale", "WeightedError: the scale of its rounding"),
        flag("bWrenchOk", "WrenchCheck: the wrench is met"),
    ];
    let temps = vec![real("fE1", ""), real("fE2", ""), real("fTieScale", "")];

    let methods: Vec<MethodText> = vec![
        (
            "Reset",
            false,
            "Reset: forgets the active set, so the next call starts cold (taut_core \
             ActiveSet::clear). FB_Controller calls it when it resets.",
            vec![],
            vec![int("nI", "")],
            RESET,
        ),
        (
            "LeastNorm",
            true,
            "LeastNorm: least_norm, steps 1-3 of the method: the least-norm forces realising \
             aW in the box, or the projection of 0 onto the polytope widened by t* (clamped) when none does; \
             eLnStatus, aLnForces, nLnIterations.",
            vec![Var::new("aW", vec_n(), "the wrench")],
            vec![
                int("nI", ""),
                int("nK", ""),
                int("nPass", ""),
                flag("bFinite", ""),
                flag("bVertex", ""),
                flag("bAtVertex", ""),
                flag("bOptimal", ""),
                real("fFill", ""),
                real("fUpMax", ""),
                real("fFloor", ""),
                real("fS", ""),
            ],
            LEAST_NORM,
        ),
        (
            "Degenerate",
            true,
            "Degenerate: LeastNorm's degenerate result (every cable at u_min) after nIter \
             iterations.",
            vec![],
            vec![int("nI", "")],
            DEGENERATE,
        ),
        (
            "Space",
            true,
            "Space: Space::new: the Householder QR of J, u_p = -Q [R^-T w; 0] and N = Q_2; \
             bSpaceOk FALSE when J is rank-deficient (Hadamard ratio) or a result is not finite.",
            vec![],
            vec![
                int("nI", ""),
                int("nK", ""),
                int("nC", ""),
                real("fColumn", ""),
                real("fTail", ""),
                real("fNorm", ""),
                real("fAlpha", ""),
                real("fVtv", ""),
                real("fS", ""),
                real("fRatio", ""),
                real("fPivot", ""),
            ],
            SPACE,
        ),
        (
            "ApplyQ",
            true,
            "ApplyQ: aX := Q aX = H_1 H_2 ... H_n aX.",
            vec![],
            vec![int("nI", ""), int("nK", ""), real("fS", "")],
            APPLY_Q,
        ),
        (
            "Normal",
            true,
            "Normal: the bound's normal in R^r: n_i for an upper bound, -n_i for a lower.",
            vec![int("nCon", "the bound")],
            vec![int("nK", "")],
            NORMAL,
        ),
        (
            "Rhs",
            true,
            "Rhs: the bound's right-hand side b at the widening t: u_max + t - u_p,i or \
             u_p,i - u_min + t.",
            vec![int("nCon", "the bound")],
            vec![],
            RHS,
        ),
        (
            "Violation",
            true,
            "Violation: a^T z - b of the bound (dot, then the right-hand side).",
            vec![int("nCon", "the bound")],
            vec![int("nK", ""), real("fS", "")],
            VIOLATION,
        ),
        (
            "PushActive",
            true,
            "PushActive: Active::push (ignored when m bounds are active).",
            vec![int("nCon", "the bound"), real("fMu", "its multiplier")],
            vec![],
            PUSH_ACTIVE,
        ),
        (
            "RemoveActive",
            true,
            "RemoveActive: Active::remove of the nAt-th active bound.",
            vec![int("nAt", "its position")],
            vec![int("nK", "")],
            REMOVE_ACTIVE,
        ),
        (
            "ActiveToSet",
            true,
            "ActiveToSet: Active::to_set into aSet (a later bound of a cable wins).",
            vec![],
            vec![int("nI", ""), int("nK", ""), int("nCon", "")],
            ACTIVE_TO_SET,
        ),
        (
            "Factor",
            true,
            "Factor: the Gram-Schmidt factorisation A = Q R of the active normals; bFacOk \
             FALSE when one is dependent on the ones before.",
            vec![],
            vec![
                int("nI", ""),
                int("nK", ""),
                real("fS", ""),
                real("fNorm", ""),
            ],
            FACTOR,
        ),
        (
            "Project",
            true,
            "Project: Factor::project: c = Q^T a and d = a - Q c, with one \
             re-orthogonalisation pass.",
            vec![],
            vec![
                int("nI", ""),
                int("nK", ""),
                int("nPass", ""),
                real("fS", ""),
            ],
            PROJECT,
        ),
        (
            "SolveR",
            true,
            "SolveR: aSolveOut := R^-1 aSolveIn (back substitution).",
            vec![],
            vec![
                int("nI", ""),
                int("nK", ""),
                real("fS", ""),
                real("fPivot", ""),
            ],
            SOLVE_R,
        ),
        (
            "SolveRt",
            true,
            "SolveRt: aSolveOut := R^-T aSolveIn (forward substitution).",
            vec![],
            vec![
                int("nI", ""),
                int("nK", ""),
                real("fS", ""),
                real("fPivot", ""),
            ],
            SOLVE_RT,
        ),
        (
            "Settle",
            true,
            "Settle: z the least-norm point on the active hyperplanes, z = Q R^-T b_A, and the \
             multipliers mu = -R^-1 R^-T b_A; bSettled FALSE if the normals are dependent.",
            vec![],
            vec![int("nI", ""), int("nK", ""), arr("aS", &[m], Ty::LReal, "")],
            SETTLE,
        ),
        (
            "WarmStart",
            true,
            "WarmStart: a dual-feasible start from aStartBound: its independent bounds (at most \
             r, in cable order), then bounds with a negative multiplier dropped one at a time \
             (each an iteration); bStarted FALSE only at the iteration limit.",
            vec![],
            vec![
                int("nI", ""),
                int("nK", ""),
                int("nPass", ""),
                int("nWorst", ""),
            ],
            WARM_START,
        ),
        (
            "StartAtVertex",
            true,
            "StartAtVertex: G-I started at the Chebyshev LP's optimal vertex: the r of its r + 1 \
             basis bounds whose multipliers are non-negative (leaving out the first one for \
             which that holds); bStarted FALSE if there is none.",
            vec![],
            vec![
                int("nK", ""),
                int("nSkip", ""),
                int("nI", ""),
                flag("bAll", ""),
            ],
            START_AT_VERTEX,
        ),
        (
            "MostViolated",
            true,
            "MostViolated: the most violated bound outside the active set (lowest cable, upper \
             bound first on ties), 0 for none.",
            vec![],
            vec![
                int("nI", ""),
                int("nK", ""),
                int("nSide", ""),
                int("nCon", ""),
                flag("bIn", ""),
                real("fTol", ""),
                real("fWorst", ""),
            ],
            MOST_VIOLATED,
        ),
        (
            "DualActiveSet",
            true,
            "DualActiveSet: Goldfarb-Idnani from a dual-feasible (z, active set): add the most \
             violated bound by full or partial steps (a partial step drops the bound whose \
             multiplier reaches zero) until none is violated (nOutcome 0), a violated bound \
             is a non-positive combination of the active ones (1, with the certificate), or \
             the iteration limit (2).",
            vec![],
            vec![
                int("nOuter", ""),
                int("nInner", ""),
                int("nK", ""),
                int("nJ", ""),
                int("nPartial", ""),
                int("nDrop", ""),
                flag("bFull", ""),
                flag("bTakePartial", ""),
                real("fMuJ", ""),
                real("fViol", ""),
                real("fD2", ""),
                real("fPartial", ""),
                real("fFullStep", ""),
                real("fStepLen", ""),
                real("fStepK", ""),
                real("fS", ""),
                real("fYk", ""),
                real("fWeight", ""),
            ],
            DUAL_ACTIVE_SET,
        ),
        (
            "LpRow",
            true,
            "LpRow: the Chebyshev LP's row g = (a, -1) of the bound.",
            vec![int("nCon", "the bound")],
            vec![int("nK", "")],
            LP_ROW,
        ),
        (
            "AddToBasis",
            true,
            "AddToBasis: Chebyshev's `add`: the bound joins the basis (with its weight) unless \
             the basis is full, holds it, or its row depends on the basis rows.",
            vec![int("nCon", "the bound"), real("fWeight", "its weight")],
            vec![
                int("nK", ""),
                int("nC", ""),
                int("nPass", ""),
                real("fS", ""),
                real("fNorm", ""),
                arr("aG", &[d], Ty::LReal, ""),
            ],
            ADD_TO_BASIS,
        ),
        (
            "Chebyshev",
            true,
            "Chebyshev: the LP min t s.t. a_k^T z - t <= b_k (at widening 0) by the dual \
             simplex from the certificate (completed to r + 1 independent rows): enter the \
             most violated bound, leave by the ratio test, until the vertex is feasible \
             (nChebyshev 0, fT = t*, the basis in aBasisCon), a singular basis (1) or the \
             iteration limit (2).",
            vec![],
            vec![
                int("nI", ""),
                int("nK", ""),
                int("nC", ""),
                int("nL", ""),
                int("nSide", ""),
                int("nCon", ""),
                int("nPass", ""),
                int("nEntering", ""),
                int("nLeave", ""),
                flag("bIn", ""),
                real("fTol", ""),
                real("fWorst", ""),
                real("fV", ""),
                real("fS", ""),
                real("fTheta", ""),
                real("fRatio", ""),
                real("fAlphaL", ""),
                arr("aAlpha", &[d], Ty::LReal, ""),
            ],
            CHEBYSHEV,
        ),
        (
            "GaussSolve",
            true,
            "GaussSolve: gauss_solve: aGa aGx = aGb (d x d) by Gaussian elimination with \
             partial pivoting; bGaussOk FALSE if a pivot is not above PIVOT_TOLERANCE times \
             its column's largest entry, or x is not finite.",
            vec![],
            vec![
                int("nC", ""),
                int("nR", ""),
                int("nK", ""),
                int("nP", ""),
                real("fColMax", ""),
                real("fSwap", ""),
                real("fPivot", ""),
                real("fFactor", ""),
                real("fS", ""),
            ],
            GAUSS_SOLVE,
        ),
        (
            "WeightedLeastSquares",
            true,
            "WeightedLeastSquares: stage 1 of the fallback (eq. F1): a minimiser u1 of \
             |W (J^T u + w)|^2 over the box by bounded-variable least squares from the box \
             vertex nearest aFirst; bWlsOk FALSE at its iteration limit or on a singular \
             free set.",
            vec![],
            vec![
                int("nI", ""),
                int("nK", ""),
                int("nA", ""),
                int("nB", ""),
                int("nC", ""),
                int("nR", ""),
                int("nOuter", ""),
                int("nInner", ""),
                int("nEnter", ""),
                int("nFreeCount", ""),
                int("nLen", ""),
                int("nBlock", ""),
                int("nWlsLimit", ""),
                flag("bRegularised", ""),
                flag("bUnsettled", ""),
                flag("bFinite", ""),
                real("fMid", ""),
                real("fS", ""),
                real("fTol", ""),
                real("fViol", ""),
                real("fWorst", ""),
                real("fPivot", ""),
                real("fRowScale", ""),
                real("fFloor", ""),
                real("fDiag", ""),
                real("fStepMax", ""),
                real("fRoom", ""),
                real("fDa", ""),
            ],
            WEIGHTED_LEAST_SQUARES,
        ),
        (
            "Gradient",
            true,
            "Gradient: e = J^T u1 + w, |W e| and g = J W^2 e (the closure `gradient`).",
            vec![],
            vec![int("nI", ""), int("nK", ""), real("fS", "")],
            GRADIENT,
        ),
        (
            "WeightedError",
            true,
            "WeightedError: weighted_error: fErr = |W (J^T u + w)| and fErrScale = |W w| + F \
             sum_i |W j_i|.",
            vec![Var::new("aU", vec_m(), "the forces")],
            vec![
                int("nI", ""),
                int("nK", ""),
                real("fF", ""),
                real("fError", ""),
                real("fWw", ""),
                real("fE", ""),
                real("fW2", ""),
                real("fRows", ""),
                real("fS", ""),
            ],
            WEIGHTED_ERROR,
        ),
        (
            "AchievedWrench",
            true,
            "AchievedWrench: s* = -J^T u1, the wrench stage 1 achieves.",
            vec![],
            vec![int("nI", ""), int("nK", ""), real("fS", "")],
            ACHIEVED_WRENCH,
        ),
        (
            "WrenchCheck",
            true,
            "WrenchCheck: wrench_check: |J^T u + w|_inf <= WRENCH_TOLERANCE (|w|_inf + F |J|_1) \
             for LeastNorm's forces and wrench.",
            vec![],
            vec![
                int("nI", ""),
                int("nK", ""),
                real("fS", ""),
                real("fColumn", ""),
                real("fResidual", ""),
                real("fWMax", ""),
                real("fJNorm", ""),
            ],
            WRENCH_CHECK,
        ),
    ];
    let methods = methods
        .into_iter()
        .map(|(name, private, comment, inputs, temps, body)| Method {
            name: name.into(),
            private,
            comment: vec![comment.into()],
            inputs,
            locals: Vec::new(),
            temps,
            body: s.lines(body),
        })
        .collect::<Vec<_>>();

    let mut comment = vec![
        "FB_Redistribute: cable-force redistribution (eqs. 34-36) for redundancy r >= 2."
            .to_string(),
    ];
    comment.extend(provenance(code, version));
    comment.push(String::new());
    comment.push(format!(
        "u = argmin 1/2 |u|^2 s.t. -J^T u = w, u_min <= u <= u_max, by taut-core's \
         fixed-dimension active-set method (taut_core::redistribution::redistribute, \
         docs/redistribution.md), printed METHOD for function and operation for operation: \
         m = {m} cables, n = {n} coordinates, r = {r}. (1) Householder QR of J: u = u_p + N z. \
         (2) Goldfarb-Idnani dual active set in R^r, warm-started from the last call's \
         active set (aBound, the block's state: call Reset to start cold). (3) Infeasible: \
         a certificate, the Chebyshev LP t* = min widening of the box by the dual simplex, \
         the projection onto the polytope widened by t*. (4) The weighted fallback (eq. F1-F2): u1 minimising \
         |W (J^T u + w)| over the box (W = {GVL}.{WEIGHTS}), then the least-norm forces \
         realising its wrench."
    ));
    comment.push(format!(
        "Status: Ok when t* <= {} F and the wrench check passes; Infeasible (the weighted \
         fallback) when t* is larger; Degenerate (every cable at u_min; 0 for a non-finite \
         u_min) when J is rank-deficient (Hadamard ratio <= {}), an input is not finite, \
         the wrench check fails or the iteration limit {} (4 m) is reached. NaN or infinite \
         inputs are tested on the bits first: no comparison of a NaN, no floating-point \
         exception.",
        literal(FEASIBILITY_TOLERANCE).unwrap_or_default(),
        literal(DEGENERACY_RATIO).unwrap_or_default(),
        s.limit
    ));
    comment.push(worst_case_comment(&s));
    let pou = Pou {
        name: "FB_Redistribute".into(),
        kind: Kind::FunctionBlock,
        extends: None,
        comment,
        inputs,
        outputs,
        locals,
        temps,
        body: s.lines(BODY),
        methods,
    };
    pou.check()?;
    Ok(pou)
}

/// The header's cycle-cost paragraph (see [`active_set_operations`]).
fn worst_case_comment(s: &Sizes) -> String {
    let (bound, per_iteration) = active_set_operations(s.m, s.n);
    format!(
        "Cycle cost: at most {} active-set steps and dual-simplex pivots per LeastNorm \
         (two LeastNorms on an infeasible problem) and {} bounded least-squares steps in \
         the fallback. LREAL operations (+ - * /, negations, comparisons, SQRT, ABS): at \
         most {bound} per call, from every loop at its bound and every iteration at the \
         dearest kind ({per_iteration} operations); measured on 10^4 problems far less, \
         and along a trajectory the warm start makes most calls take no step at all \
         (docs/plc.md).",
        s.limit,
        fallback_iteration_limit(s.m, s.n)
    )
}

/// A bound on the LREAL operations one call of the active-set `FB_Redistribute` of a robot
/// with `m` cables and `n` coordinates executes, and on those of its dearest iteration
/// (a G–I step, a warm-start drop, a dual-simplex pivot or a least-squares step).
///
/// Counted as `stinterp` counts (`Program::operations`): every LREAL `+ − * /`,
/// negation (also of a literal: `-0.0`), comparison, `SQRT` and `ABS`, and the one
/// comparison of `F_Max`/`F_Clamp`'s two; the bit tests are integer work. Each term
/// below is one METHOD with every loop at its bound; the active set holds at most r
/// bounds (an (r+1)-th normal in ℝʳ is dependent: two Gram–Schmidt passes leave a residual
/// at rounding level, 10⁶ below the dependence tolerance), the Chebyshev basis d = r + 1,
/// a free set n cables. The iteration limits bound the steps, and every pass of a loop but
/// the last takes a step. Loose by design; `stinterp/tests/st_redistribute.rs` checks that
/// no call of its 10⁴ problems per robot exceeds it.
pub fn active_set_operations(m: usize, n: usize) -> (u64, u64) {
    let limit = u64::from(iteration_limit(m, n));
    let wls_limit = u64::from(fallback_iteration_limit(m, n));
    let (m, n) = (m as u64, n as u64);
    let r = m - n;
    let d = r + 1;
    let l = r; // active bounds, factored bounds
    // The leaf METHODs.
    let normal = r;
    let rhs = 2;
    let violation = normal + 2 * r + rhs + 1;
    let project = 2 * l * (4 * r + 1);
    let factor = l * (normal + project + 2 * r + 3 + r);
    let solve = l * (2 * l + 2);
    let settle = factor + l * rhs + 2 * solve + 2 * l * r + l;
    let most_violated = 2 + 2 * m * (violation + 2);
    let lp_row = normal + 1;
    let add_to_basis = lp_row + 2 * d * 4 * d + 2 * d + 3 + d;
    let gauss = d * (2 * d * d + 10 * d + 6);
    // One G–I step (the dearer of the update and the certificate).
    let gi_step = factor
        + project
        + solve
        + violation
        + 2 * r
        + 1
        + 4 * l
        + 3
        + (2 * r + 2 * l + 1).max(3 * l + 3);
    // One pass of the dual simplex (the check of the vertex, and a pivot).
    let check = d * (lp_row + rhs + 2) + gauss + 3 + 2 * m * (normal + 2 * r + rhs + 6);
    let pivot = lp_row + gauss + 4 * d + 2 * d;
    // One drop of the warm start: a settle and the scan of the multipliers.
    let drop = settle + 2 * l;
    // One step of bounded least squares.
    let gradient = 2 * n * m + 3 * n + 2 + m * (3 * n + 1);
    let wls_step = gradient
        + n * (n + 1) / 2 * (1 + 3 * n)
        + n * (2 * n + 5 + n * (2 * n + 2))
        + n * (2 * n + 3)
        + n * (2 * n + 2)
        + n * 5
        + n * 4
        + n * 3;
    let per_iteration = (gi_step + check + pivot).max(drop).max(wls_step);
    // One LeastNorm: the QR and the start of the passes, then every step at its dearest;
    // each pass (at most limit + 1) starts warm or at the vertex, scans for the most
    // violated bound, and may complete a Chebyshev basis.
    let apply_q = n * (5 * m + 1);
    let space = n * (6 * m + 14 + n * (5 * m + 1)) + 1 + n * (2 * n + 4) + (r + 1) * apply_q + m;
    let warm_start = m * factor + (r + 1) * drop;
    let start_at_vertex = d * (settle + l);
    let chebyshev_start = (l + 1 + 2 * m) * add_to_basis + check;
    let pass = warm_start.max(start_at_vertex) + most_violated + normal + chebyshev_start + 5;
    let finish = m * (2 * r + 3) + 2 + n * (4 * m + 5) + 4;
    let least_norm = 3 + 2 * m + 1 + space + (limit + 1) * pass + limit * per_iteration + finish;
    // Stage 1 of the fallback, the achieved wrench, the two weighted errors, the choice.
    let wls = 2
        + m
        + n
        + m * (3 * n + 2)
        + (wls_limit + 1) * (gradient + m * 6 + m * 4)
        + wls_limit * wls_step;
    let weighted_error = 3 + n * (2 * m + 7) + m * (5 * n + 3) + 4;
    let bound = 2 * least_norm + wls + 2 * n * m + 2 * weighted_error + 3;
    (bound, per_iteration)
}

const BODY: &str = r"
(* taut_core::redistribution::redistribute: the least-norm problem (steps 1-3); when it is
   infeasible, the weighted fallback (step 4, eqs. F1-F2). *)
LeastNorm(aW := aWrench);
aFirst := aLnForces;
nIterations := nLnIterations;
IF eLnStatus <> E_TautStatus.Infeasible THEN
    aForces := aLnForces;
    eStatus := eLnStatus;
    RETURN;
END_IF;
(* Stage 1 (eq. F1): a minimiser u1 of |W (J^T u + w)|^2 over the box, from the box vertex
   nearest the wrench-exact compromise aFirst. *)
WeightedLeastSquares();
IF NOT bWlsOk THEN
    (* The iteration limit or a singular free set: the least-norm compromise. *)
    aForces := aFirst;
    eStatus := E_TautStatus.Infeasible;
    RETURN;
END_IF;
(* Stage 2 (eq. F2): the least-norm forces realising the achieved wrench s* = -J^T u1. *)
AchievedWrench();
LeastNorm(aW := aAchieved);
nIterations := nIterations + nLnIterations;
(* Lexicographic choice: u2 (least norm) unless rounding made its weighted error
   measurably larger than u1's. *)
IF eLnStatus = E_TautStatus.Degenerate THEN
    Reset();
    aForces := aU1;
ELSE
    WeightedError(aU := aU1);
    fE1 := fErr;
    fTieScale := fErrScale;
    WeightedError(aU := aLnForces);
    fE2 := fErr;
    IF fE2 <= fE1 + {TIE} * fTieScale THEN
        aForces := aLnForces;
    ELSE
        aForces := aU1;
    END_IF;
END_IF;
eStatus := E_TautStatus.Infeasible;
";

const RESET: &str = r"
FOR nI := 1 TO {M} DO
    aBound[nI] := 0;
END_FOR;
";

const DEGENERATE: &str = r"
FOR nI := 1 TO {M} DO
    aLnForces[nI] := fUMin;
END_FOR;
eLnStatus := E_TautStatus.Degenerate;
nLnIterations := nIter;
";

const LEAST_NORM: &str = r"
aTarget := aW;
(* A NaN or infinite input: degenerate, the warm start forgotten (tested on the bits). *)
bFinite := F_IsFinite(fUMin) AND F_IsFinite(fUMax);
FOR nK := 1 TO {N} DO
    bFinite := bFinite AND F_IsFinite(aTarget[nK]);
END_FOR;
FOR nI := 1 TO {M} DO
    FOR nK := 1 TO {N} DO
        bFinite := bFinite AND F_IsFinite(aJ[nI, nK]);
    END_FOR;
END_FOR;
IF NOT bFinite THEN
    Reset();
    IF F_IsFinite(fUMin) THEN
        fFill := fUMin;
    ELSE
        fFill := 0.0;
    END_IF;
    FOR nI := 1 TO {M} DO
        aLnForces[nI] := fFill;
    END_FOR;
    eLnStatus := E_TautStatus.Degenerate;
    nLnIterations := 0;
    RETURN;
END_IF;
(* Step 1: u = u_p + N z. *)
Space();
IF NOT bSpaceOk THEN
    Reset();
    nIter := 0;
    Degenerate();
    RETURN;
END_IF;
fForceScale := F_Max(ABS(fUMin), ABS(fUMax));
fUpMax := 0.0;
FOR nI := 1 TO {M} DO
    fUpMax := F_Max(fUpMax, ABS(aUp[nI]));
END_FOR;
fScale := F_Max(fForceScale, fUpMax);
fWidening := 0.0;
nIter := 0;
nActLen := 0;
FOR nK := 1 TO {R} DO
    aZ[nK] := 0.0;
END_FOR;
FOR nI := 1 TO {M} DO
    aStartBound[nI] := aBound[nI];
END_FOR;
(* Step 2, and step 3 when P(t) is empty. Every pass but the last takes an iteration, so
   {PASSES} passes are enough. *)
bVertex := FALSE;
bOptimal := FALSE;
FOR nPass := 1 TO {PASSES} DO
    bAtVertex := FALSE;
    IF bVertex THEN
        bVertex := FALSE;
        StartAtVertex();
        bAtVertex := bStarted;
    END_IF;
    IF NOT bAtVertex THEN
        WarmStart();
        IF NOT bStarted THEN
            Reset();
            Degenerate();
            RETURN;
        END_IF;
    END_IF;
    DualActiveSet();
    IF nOutcome = 0 THEN
        bOptimal := TRUE;
        EXIT;
    END_IF;
    IF nOutcome = 2 THEN
        Reset();
        Degenerate();
        RETURN;
    END_IF;
    (* The certificate proves t* >= t + increment; the dual simplex finds t* itself, G-I
       then projects onto the polytope widened by t*. *)
    fFloor := fWidening + F_Max(fIncrement, {VIOLATION} * (fScale + fWidening));
    Chebyshev();
    IF nChebyshev = 0 THEN
        fWidening := F_Max(fT, fFloor);
        bVertex := TRUE;
    ELSIF nChebyshev = 1 THEN
        fWidening := fFloor;
    ELSE
        Reset();
        Degenerate();
        RETURN;
    END_IF;
    ActiveToSet();
    FOR nI := 1 TO {M} DO
        aStartBound[nI] := aSet[nI];
    END_FOR;
END_FOR;
IF NOT bOptimal THEN
    (* Cannot happen (see above); as the iteration limit. *)
    Reset();
    Degenerate();
    RETURN;
END_IF;
ActiveToSet();
FOR nI := 1 TO {M} DO
    aBound[nI] := aSet[nI];
END_FOR;
(* u = u_p + N z, clamped (inside the box up to rounding, or up to t* for the
   compromise). *)
FOR nI := 1 TO {M} DO
    fS := 0.0;
    FOR nK := 1 TO {R} DO
        fS := fS + aBasis[nI, nK] * aZ[nK];
    END_FOR;
    aLnForces[nI] := F_Clamp(aUp[nI] + fS, fUMin, fUMax);
END_FOR;
IF fWidening > {FEASIBILITY} * fForceScale THEN
    eLnStatus := E_TautStatus.Infeasible;
ELSE
    eLnStatus := E_TautStatus.Ok;
    WrenchCheck();
    IF NOT bWrenchOk THEN
        Degenerate();
        RETURN;
    END_IF;
END_IF;
nLnIterations := nIter;
";

const SPACE: &str = r"
aQr := aJ;
fRatio := 1.0;
FOR nK := 1 TO {N} DO
    (* Reflector k: H_k = I - beta_k v_k v_k^T, v_k zero above row k. *)
    fColumn := -0.0;
    FOR nI := 1 TO {M} DO
        fColumn := fColumn + aJ[nI, nK] * aJ[nI, nK];
    END_FOR;
    fTail := -0.0;
    FOR nI := nK TO {M} DO
        fTail := fTail + aQr[nI, nK] * aQr[nI, nK];
    END_FOR;
    fNorm := SQRT(fTail);
    IF aQr[nK, nK] > 0.0 THEN
        fAlpha := -fNorm;
    ELSE
        fAlpha := fNorm;
    END_IF;
    FOR nI := nK TO {M} DO
        aRefl[nK, nI] := aQr[nI, nK];
    END_FOR;
    aRefl[nK, nK] := aRefl[nK, nK] - fAlpha;
    fVtv := -0.0;
    FOR nI := nK TO {M} DO
        fVtv := fVtv + aRefl[nK, nI] * aRefl[nK, nI];
    END_FOR;
    IF NOT (fVtv > 0.0) OR NOT (fColumn > 0.0) THEN
        bSpaceOk := FALSE;
        RETURN;
    END_IF;
    IF fVtv <> 0.0 THEN
        aReflBeta[nK] := 2.0 / fVtv;
    END_IF;
    FOR nC := nK TO {N} DO
        fS := -0.0;
        FOR nI := nK TO {M} DO
            fS := fS + aRefl[nK, nI] * aQr[nI, nC];
        END_FOR;
        FOR nI := nK TO {M} DO
            aQr[nI, nC] := aQr[nI, nC] - aReflBeta[nK] * fS * aRefl[nK, nI];
        END_FOR;
    END_FOR;
    (* |R_kk| / |J_:,k| <= 1: the product is sqrt(det(J^T J)) / prod |J_:,k|. *)
    IF fColumn <> 0.0 THEN
        fRatio := fRatio * (fAlpha * fAlpha / fColumn);
    END_IF;
END_FOR;
IF NOT (fRatio > {DEGENERACY2}) THEN
    bSpaceOk := FALSE;
    RETURN;
END_IF;
(* R^T y = w (forward substitution), u_p = -Q [y; 0]. *)
FOR nI := 1 TO {M} DO
    aX[nI] := 0.0;
END_FOR;
FOR nK := 1 TO {N} DO
    fS := -0.0;
    FOR nI := 1 TO nK - 1 DO
        fS := fS + aQr[nI, nK] * aX[nI];
    END_FOR;
    fPivot := aQr[nK, nK];
    IF fPivot <> 0.0 THEN
        aX[nK] := (aTarget[nK] - fS) / fPivot;
    ELSE
        (* Rust: a non-finite y, so no space. *)
        bSpaceOk := FALSE;
        RETURN;
    END_IF;
END_FOR;
ApplyQ();
FOR nI := 1 TO {M} DO
    aUp[nI] := -aX[nI];
END_FOR;
(* N = Q_2: columns n + 1 .. m of Q. *)
FOR nC := 1 TO {R} DO
    FOR nI := 1 TO {M} DO
        aX[nI] := 0.0;
    END_FOR;
    aX[{N} + nC] := 1.0;
    ApplyQ();
    FOR nI := 1 TO {M} DO
        aBasis[nI, nC] := aX[nI];
    END_FOR;
END_FOR;
bSpaceOk := TRUE;
FOR nI := 1 TO {M} DO
    bSpaceOk := bSpaceOk AND F_IsFinite(aUp[nI]);
    FOR nC := 1 TO {R} DO
        bSpaceOk := bSpaceOk AND F_IsFinite(aBasis[nI, nC]);
    END_FOR;
END_FOR;
";

const APPLY_Q: &str = r"
FOR nK := {N} TO 1 BY -1 DO
    fS := -0.0;
    FOR nI := nK TO {M} DO
        fS := fS + aRefl[nK, nI] * aX[nI];
    END_FOR;
    FOR nI := nK TO {M} DO
        aX[nI] := aX[nI] - aReflBeta[nK] * fS * aRefl[nK, nI];
    END_FOR;
END_FOR;
";

const NORMAL: &str = r"
FOR nK := 1 TO {R} DO
    IF nCon > 0 THEN
        aNormal[nK] := aBasis[nCon, nK];
    ELSE
        aNormal[nK] := -aBasis[-nCon, nK];
    END_IF;
END_FOR;
";

const RHS: &str = r"
IF nCon > 0 THEN
    fRhs := fUMax + fWidening - aUp[nCon];
ELSE
    fRhs := aUp[-nCon] - fUMin + fWidening;
END_IF;
";

const VIOLATION: &str = r"
Normal(nCon := nCon);
fS := 0.0;
FOR nK := 1 TO {R} DO
    fS := fS + aNormal[nK] * aZ[nK];
END_FOR;
Rhs(nCon := nCon);
fViolation := fS - fRhs;
";

const PUSH_ACTIVE: &str = r"
IF nActLen < {M} THEN
    nActLen := nActLen + 1;
    aActCon[nActLen] := nCon;
    aActMu[nActLen] := fMu;
END_IF;
";

const REMOVE_ACTIVE: &str = r"
IF nAt >= 1 AND nAt <= nActLen THEN
    FOR nK := nAt TO nActLen - 1 DO
        aActCon[nK] := aActCon[nK + 1];
        aActMu[nK] := aActMu[nK + 1];
    END_FOR;
    nActLen := nActLen - 1;
END_IF;
";

const ACTIVE_TO_SET: &str = r"
FOR nI := 1 TO {M} DO
    aSet[nI] := 0;
END_FOR;
FOR nK := 1 TO nActLen DO
    nCon := aActCon[nK];
    IF nCon > 0 THEN
        aSet[nCon] := 1;
    ELSE
        aSet[-nCon] := -1;
    END_IF;
END_FOR;
";

const FACTOR: &str = r"
nFacLen := 0;
bFacOk := TRUE;
FOR nK := 1 TO nActLen DO
    Normal(nCon := aActCon[nK]);
    FOR nI := 1 TO {R} DO
        aPa[nI] := aNormal[nI];
    END_FOR;
    Project();
    fS := 0.0;
    FOR nI := 1 TO {R} DO
        fS := fS + aPd[nI] * aPd[nI];
    END_FOR;
    fNorm := SQRT(fS);
    IF NOT (fNorm > {DEPENDENCE}) THEN
        bFacOk := FALSE;
        RETURN;
    END_IF;
    FOR nI := 1 TO nK - 1 DO
        aRf[nI, nK] := aPc[nI];
    END_FOR;
    aRf[nK, nK] := fNorm;
    IF fNorm <> 0.0 THEN
        FOR nI := 1 TO {R} DO
            aQ[nK, nI] := aPd[nI] / fNorm;
        END_FOR;
    END_IF;
    nFacLen := nK;
END_FOR;
";

const PROJECT: &str = r"
FOR nK := 1 TO {M} DO
    aPc[nK] := 0.0;
END_FOR;
FOR nI := 1 TO {R} DO
    aPd[nI] := aPa[nI];
END_FOR;
FOR nPass := 1 TO 2 DO
    FOR nK := 1 TO nFacLen DO
        fS := 0.0;
        FOR nI := 1 TO {R} DO
            fS := fS + aQ[nK, nI] * aPd[nI];
        END_FOR;
        aPc[nK] := aPc[nK] + fS;
        FOR nI := 1 TO {R} DO
            aPd[nI] := aPd[nI] - fS * aQ[nK, nI];
        END_FOR;
    END_FOR;
END_FOR;
";

const SOLVE_R: &str = r"
(* The pivots are norms above DEPENDENCE_TOLERANCE: never zero. *)
FOR nK := 1 TO {M} DO
    aSolveOut[nK] := 0.0;
END_FOR;
FOR nK := nFacLen TO 1 BY -1 DO
    fS := aSolveIn[nK];
    FOR nI := nK + 1 TO nFacLen DO
        fS := fS - aRf[nK, nI] * aSolveOut[nI];
    END_FOR;
    fPivot := aRf[nK, nK];
    IF fPivot <> 0.0 THEN
        aSolveOut[nK] := fS / fPivot;
    END_IF;
END_FOR;
";

const SOLVE_RT: &str = r"
(* The pivots are norms above DEPENDENCE_TOLERANCE: never zero. *)
FOR nK := 1 TO {M} DO
    aSolveOut[nK] := 0.0;
END_FOR;
FOR nK := 1 TO nFacLen DO
    fS := aSolveIn[nK];
    FOR nI := 1 TO nK - 1 DO
        fS := fS - aRf[nI, nK] * aSolveOut[nI];
    END_FOR;
    fPivot := aRf[nK, nK];
    IF fPivot <> 0.0 THEN
        aSolveOut[nK] := fS / fPivot;
    END_IF;
END_FOR;
";

const SETTLE: &str = r"
Factor();
IF NOT bFacOk THEN
    bSettled := FALSE;
    RETURN;
END_IF;
FOR nK := 1 TO {M} DO
    aSolveIn[nK] := 0.0;
END_FOR;
FOR nK := 1 TO nActLen DO
    Rhs(nCon := aActCon[nK]);
    aSolveIn[nK] := fRhs;
END_FOR;
SolveRt();
FOR nK := 1 TO {M} DO
    aS[nK] := aSolveOut[nK];
END_FOR;
FOR nI := 1 TO {R} DO
    aZ[nI] := 0.0;
END_FOR;
FOR nK := 1 TO nFacLen DO
    FOR nI := 1 TO {R} DO
        aZ[nI] := aZ[nI] + aS[nK] * aQ[nK, nI];
    END_FOR;
END_FOR;
FOR nK := 1 TO {M} DO
    aSolveIn[nK] := aS[nK];
END_FOR;
SolveR();
FOR nK := 1 TO nActLen DO
    aActMu[nK] := -aSolveOut[nK];
END_FOR;
bSettled := TRUE;
";

const WARM_START: &str = r"
nActLen := 0;
FOR nI := 1 TO {M} DO
    IF aStartBound[nI] <> 0 THEN
        IF nActLen >= {R} THEN
            EXIT;
        END_IF;
        PushActive(nCon := nI * aStartBound[nI], fMu := 0.0);
        Factor();
        IF NOT bFacOk THEN
            nActLen := nActLen - 1;
        END_IF;
    END_IF;
END_FOR;
(* At most r bounds, each pass but the last drops one: {R1} passes are enough. *)
FOR nPass := 1 TO {R1} DO
    Settle();
    IF NOT bSettled THEN
        (* Cannot happen (only independent bounds were kept); start cold. *)
        nActLen := 0;
        FOR nK := 1 TO {R} DO
            aZ[nK] := 0.0;
        END_FOR;
        bStarted := TRUE;
        RETURN;
    END_IF;
    nWorst := 0;
    FOR nK := 1 TO nActLen DO
        IF aActMu[nK] < 0.0 THEN
            IF nWorst = 0 THEN
                nWorst := nK;
            ELSIF aActMu[nK] < aActMu[nWorst] THEN
                nWorst := nK;
            END_IF;
        END_IF;
    END_FOR;
    IF nWorst = 0 THEN
        bStarted := TRUE;
        RETURN;
    END_IF;
    IF nIter >= {LIMIT} THEN
        bStarted := FALSE;
        RETURN;
    END_IF;
    nIter := nIter + 1;
    RemoveActive(nAt := nWorst);
END_FOR;
(* Cannot happen (see above); as the iteration limit. *)
bStarted := FALSE;
";

const START_AT_VERTEX: &str = r"
FOR nSkip := 1 TO nBasisLen DO
    nActLen := 0;
    FOR nK := 1 TO nBasisLen DO
        IF nK <> nSkip THEN
            PushActive(nCon := aBasisCon[nK], fMu := 0.0);
        END_IF;
    END_FOR;
    Settle();
    IF bSettled THEN
        bAll := TRUE;
        FOR nI := 1 TO nActLen DO
            bAll := bAll AND aActMu[nI] >= 0.0;
        END_FOR;
        IF bAll THEN
            bStarted := TRUE;
            RETURN;
        END_IF;
    END_IF;
END_FOR;
nActLen := 0;
FOR nK := 1 TO {R} DO
    aZ[nK] := 0.0;
END_FOR;
bStarted := FALSE;
";

const MOST_VIOLATED: &str = r"
fTol := {VIOLATION} * (fScale + fWidening);
nViolated := 0;
fWorst := 0.0;
FOR nI := 1 TO {M} DO
    FOR nSide := 1 TO 2 DO
        IF nSide = 1 THEN
            nCon := nI;
        ELSE
            nCon := -nI;
        END_IF;
        Violation(nCon := nCon);
        IF fViolation > fTol THEN
            bIn := FALSE;
            FOR nK := 1 TO nActLen DO
                bIn := bIn OR aActCon[nK] = nCon;
            END_FOR;
            IF NOT bIn AND (nViolated = 0 OR fViolation > fWorst) THEN
                nViolated := nCon;
                fWorst := fViolation;
            END_IF;
        END_IF;
    END_FOR;
END_FOR;
";

const DUAL_ACTIVE_SET: &str = r"
(* Every inner pass takes an iteration, every outer pass at least one inner pass but the
   last: {PASSES} passes of each are enough. *)
FOR nOuter := 1 TO {PASSES} DO
    MostViolated();
    IF nViolated = 0 THEN
        nOutcome := 0;
        RETURN;
    END_IF;
    nJ := nViolated;
    Normal(nCon := nJ);
    FOR nK := 1 TO {R} DO
        aAj[nK] := aNormal[nK];
    END_FOR;
    fMuJ := 0.0;
    FOR nInner := 1 TO {PASSES} DO
        IF nIter >= {LIMIT} THEN
            nOutcome := 2;
            RETURN;
        END_IF;
        nIter := nIter + 1;
        Factor();
        IF NOT bFacOk THEN
            nOutcome := 2;
            RETURN;
        END_IF;
        (* Primal direction d = (I - Q Q^T) a_j, dual direction r~ = R^-1 Q^T a_j. *)
        FOR nK := 1 TO {R} DO
            aPa[nK] := aAj[nK];
        END_FOR;
        Project();
        FOR nK := 1 TO {M} DO
            aSolveIn[nK] := aPc[nK];
        END_FOR;
        SolveR();
        FOR nK := 1 TO {M} DO
            aStep[nK] := aSolveOut[nK];
        END_FOR;
        Violation(nCon := nJ);
        fViol := F_PositivePart(fViolation);
        fD2 := 0.0;
        FOR nK := 1 TO {R} DO
            fD2 := fD2 + aPd[nK] * aPd[nK];
        END_FOR;
        bFull := fD2 > {DEPENDENCE2};
        (* Partial step: the first multiplier to reach zero. *)
        nPartial := 0;
        fPartial := 0.0;
        FOR nK := 1 TO nActLen DO
            fStepK := aStep[nK];
            IF fStepK > {STEP} THEN
                IF fStepK <> 0.0 THEN
                    fS := F_PositivePart(aActMu[nK]) / fStepK;
                END_IF;
                IF nPartial = 0 OR fS < fPartial THEN
                    nPartial := nK;
                    fPartial := fS;
                END_IF;
            END_IF;
        END_FOR;
        IF bFull THEN
            IF fD2 <> 0.0 THEN
                fFullStep := fViol / fD2;
            END_IF;
        END_IF;
        (* The Rust's full step is +inf when d = 0: a partial step is then taken if finite. *)
        bTakePartial := FALSE;
        IF nPartial > 0 THEN
            IF bFull THEN
                bTakePartial := fPartial < fFullStep;
            ELSE
                bTakePartial := F_IsFinite(fPartial);
            END_IF;
        END_IF;
        IF bTakePartial THEN
            fStepLen := fPartial;
            nDrop := nPartial;
        ELSIF bFull THEN
            fStepLen := fFullStep;
            nDrop := 0;
        ELSE
            (* a_j = A r~ with r~ <= 0: y = (1, -r~) >= 0, sum y_k a_k = 0, and
               sum y_k b_k = b_j - a_j^T z = -violation. *)
            FOR nK := 1 TO {M} DO
                aCertCon[nK] := nJ;
                aCertY[nK] := 0.0;
            END_FOR;
            nCertLen := 1;
            fWeight := 1.0;
            FOR nK := 1 TO nActLen DO
                fYk := F_PositivePart(-aStep[nK]);
                fWeight := fWeight + fYk;
                IF nCertLen < {M} THEN
                    nCertLen := nCertLen + 1;
                    aCertCon[nCertLen] := aActCon[nK];
                    aCertY[nCertLen] := fYk;
                END_IF;
            END_FOR;
            aCertY[1] := 1.0;
            (* The weight is at least 1. *)
            IF fWeight <> 0.0 THEN
                FOR nK := 1 TO nCertLen DO
                    aCertY[nK] := aCertY[nK] / fWeight;
                END_FOR;
                fIncrement := fViol / fWeight;
            END_IF;
            nOutcome := 1;
            RETURN;
        END_IF;
        FOR nK := 1 TO {R} DO
            aZ[nK] := aZ[nK] - fStepLen * aPd[nK];
        END_FOR;
        FOR nK := 1 TO nActLen DO
            aActMu[nK] := F_PositivePart(aActMu[nK] - fStepLen * aStep[nK]);
        END_FOR;
        fMuJ := fMuJ + fStepLen;
        IF nDrop = 0 THEN
            PushActive(nCon := nJ, fMu := fMuJ);
            EXIT;
        END_IF;
        RemoveActive(nAt := nDrop);
    END_FOR;
END_FOR;
(* Cannot happen (see above); as the iteration limit. *)
nOutcome := 2;
";

const LP_ROW: &str = r"
Normal(nCon := nCon);
FOR nK := 1 TO {R} DO
    aLpRow[nK] := aNormal[nK];
END_FOR;
aLpRow[{D}] := -1.0;
";

const ADD_TO_BASIS: &str = r"
IF nBasisLen >= {D} THEN
    RETURN;
END_IF;
FOR nK := 1 TO nBasisLen DO
    IF aBasisCon[nK] = nCon THEN
        RETURN;
    END_IF;
END_FOR;
LpRow(nCon := nCon);
FOR nC := 1 TO {D} DO
    aG[nC] := aLpRow[nC];
END_FOR;
FOR nPass := 1 TO 2 DO
    FOR nK := 1 TO nBasisLen DO
        fS := 0.0;
        FOR nC := 1 TO {D} DO
            fS := fS + aOrtho[nK, nC] * aG[nC];
        END_FOR;
        FOR nC := 1 TO {D} DO
            aG[nC] := aG[nC] - fS * aOrtho[nK, nC];
        END_FOR;
    END_FOR;
END_FOR;
fS := 0.0;
FOR nC := 1 TO {D} DO
    fS := fS + aG[nC] * aG[nC];
END_FOR;
fNorm := SQRT(fS);
IF NOT (fNorm > {DEPENDENCE}) THEN
    RETURN;
END_IF;
IF fNorm <> 0.0 THEN
    FOR nC := 1 TO {D} DO
        aOrtho[nBasisLen + 1, nC] := aG[nC] / fNorm;
    END_FOR;
END_IF;
nBasisLen := nBasisLen + 1;
aBasisCon[nBasisLen] := nCon;
aBasisY[nBasisLen] := fWeight;
";

const CHEBYSHEV: &str = r"
FOR nK := 1 TO {M} DO
    aBasisCon[nK] := -1;
    aBasisY[nK] := 0.0;
END_FOR;
nBasisLen := 0;
FOR nK := 1 TO nCertLen DO
    AddToBasis(nCon := aCertCon[nK], fWeight := aCertY[nK]);
END_FOR;
(* Completed to d = r + 1 independent rows with zero weights. *)
FOR nI := 1 TO {M} DO
    IF nBasisLen >= {D} THEN
        EXIT;
    END_IF;
    AddToBasis(nCon := nI, fWeight := 0.0);
    IF nBasisLen >= {D} THEN
        EXIT;
    END_IF;
    AddToBasis(nCon := -nI, fWeight := 0.0);
END_FOR;
IF nBasisLen < {D} THEN
    nChebyshev := 1;
    RETURN;
END_IF;
(* Every pass but the last takes an iteration: {PASSES} passes are enough. *)
FOR nPass := 1 TO {PASSES} DO
    (* The primal vertex: g_k^T x = b0_k on the basis (b0 at widening 0). *)
    FOR nK := 1 TO {D} DO
        LpRow(nCon := aBasisCon[nK]);
        Rhs(nCon := aBasisCon[nK]);
        FOR nC := 1 TO {D} DO
            aLpG[nK, nC] := aLpRow[nC];
            aGa[nK, nC] := aLpRow[nC];
        END_FOR;
        aGb[nK] := fRhs - fWidening + 0.0;
    END_FOR;
    GaussSolve();
    IF NOT bGaussOk THEN
        nChebyshev := 1;
        RETURN;
    END_IF;
    fT := aGx[{D}];
    fTol := {VIOLATION} * (fScale + ABS(fT));
    nEntering := 0;
    fWorst := 0.0;
    FOR nI := 1 TO {M} DO
        FOR nSide := 1 TO 2 DO
            IF nSide = 1 THEN
                nCon := nI;
            ELSE
                nCon := -nI;
            END_IF;
            Normal(nCon := nCon);
            fS := 0.0;
            FOR nC := 1 TO {R} DO
                fS := fS + aNormal[nC] * aGx[nC];
            END_FOR;
            Rhs(nCon := nCon);
            fV := fS - fT - (fRhs - fWidening + 0.0);
            IF fV > fTol THEN
                bIn := FALSE;
                FOR nK := 1 TO {D} DO
                    bIn := bIn OR aBasisCon[nK] = nCon;
                END_FOR;
                IF NOT bIn AND (nEntering = 0 OR fV > fWorst) THEN
                    nEntering := nCon;
                    fWorst := fV;
                END_IF;
            END_IF;
        END_FOR;
    END_FOR;
    IF nEntering = 0 THEN
        nBasisLen := {D};
        nChebyshev := 0;
        RETURN;
    END_IF;
    IF nIter >= {LIMIT} THEN
        nChebyshev := 2;
        RETURN;
    END_IF;
    nIter := nIter + 1;
    (* g_e = sum_l alpha_l g_l: G^T alpha = g_e. *)
    FOR nK := 1 TO {D} DO
        FOR nC := 1 TO {D} DO
            aGa[nK, nC] := aLpG[nC, nK];
        END_FOR;
    END_FOR;
    LpRow(nCon := nEntering);
    FOR nK := 1 TO {D} DO
        aGb[nK] := aLpRow[nK];
    END_FOR;
    GaussSolve();
    IF NOT bGaussOk THEN
        nChebyshev := 1;
        RETURN;
    END_IF;
    FOR nK := 1 TO {D} DO
        aAlpha[nK] := aGx[nK];
    END_FOR;
    (* The ratio test keeps y >= 0. *)
    nLeave := 0;
    fTheta := 0.0;
    FOR nL := 1 TO {D} DO
        fAlphaL := aAlpha[nL];
        IF fAlphaL > {STEP} THEN
            IF fAlphaL <> 0.0 THEN
                fRatio := F_PositivePart(aBasisY[nL]) / fAlphaL;
            END_IF;
            IF nLeave = 0 OR fRatio < fTheta THEN
                nLeave := nL;
                fTheta := fRatio;
            END_IF;
        END_IF;
    END_FOR;
    IF nLeave = 0 THEN
        nChebyshev := 1;
        RETURN;
    END_IF;
    FOR nK := 1 TO {D} DO
        aBasisY[nK] := F_PositivePart(aBasisY[nK] - fTheta * aAlpha[nK]);
    END_FOR;
    aBasisCon[nLeave] := nEntering;
    aBasisY[nLeave] := fTheta;
END_FOR;
(* Cannot happen (see above); as the iteration limit. *)
nChebyshev := 2;
";

const GAUSS_SOLVE: &str = r"
FOR nC := 1 TO {D} DO
    nP := nC;
    FOR nR := nC + 1 TO {D} DO
        IF ABS(aGa[nR, nC]) > ABS(aGa[nP, nC]) THEN
            nP := nR;
        END_IF;
    END_FOR;
    fColMax := 0.0;
    FOR nR := 1 TO {D} DO
        fColMax := F_Max(fColMax, ABS(aGa[nR, nC]));
    END_FOR;
    IF NOT (ABS(aGa[nP, nC]) > {PIVOT} * fColMax) THEN
        bGaussOk := FALSE;
        RETURN;
    END_IF;
    IF nP <> nC THEN
        FOR nK := 1 TO {D} DO
            fSwap := aGa[nC, nK];
            aGa[nC, nK] := aGa[nP, nK];
            aGa[nP, nK] := fSwap;
        END_FOR;
        fSwap := aGb[nC];
        aGb[nC] := aGb[nP];
        aGb[nP] := fSwap;
    END_IF;
    fPivot := aGa[nC, nC];
    IF fPivot <> 0.0 THEN
        FOR nR := nC + 1 TO {D} DO
            fFactor := aGa[nR, nC] / fPivot;
            FOR nK := nC TO {D} DO
                aGa[nR, nK] := aGa[nR, nK] - fFactor * aGa[nC, nK];
            END_FOR;
            aGb[nR] := aGb[nR] - fFactor * aGb[nC];
        END_FOR;
    END_IF;
END_FOR;
FOR nK := 1 TO {D} DO
    aGx[nK] := 0.0;
END_FOR;
FOR nR := {D} TO 1 BY -1 DO
    fS := aGb[nR];
    FOR nK := nR + 1 TO {D} DO
        fS := fS - aGa[nR, nK] * aGx[nK];
    END_FOR;
    fPivot := aGa[nR, nR];
    IF fPivot <> 0.0 THEN
        aGx[nR] := fS / fPivot;
    END_IF;
END_FOR;
bGaussOk := TRUE;
FOR nK := 1 TO {D} DO
    bGaussOk := bGaussOk AND F_IsFinite(aGx[nK]);
END_FOR;
";

const WEIGHTED_LEAST_SQUARES: &str = r"
nWlsLimit := nIterations + {WLS_LIMIT};
fMid := 0.5 * (fUMin + fUMax);
FOR nI := 1 TO {M} DO
    IF aFirst[nI] < fMid THEN
        aU1[nI] := fUMin;
    ELSE
        aU1[nI] := fUMax;
    END_IF;
    aFree[nI] := FALSE;
END_FOR;
FOR nK := 1 TO {N} DO
    aW2[nK] := {WEIGHTS}[nK] * {WEIGHTS}[nK];
END_FOR;
(* |W j_i| for the gradient tolerance. *)
FOR nI := 1 TO {M} DO
    fS := -0.0;
    FOR nK := 1 TO {N} DO
        fS := fS + aW2[nK] * aJ[nI, nK] * aJ[nI, nK];
    END_FOR;
    aRowNorm[nI] := SQRT(fS);
END_FOR;
bRegularised := FALSE;
(* Each outer pass but the last takes an inner step, each inner pass an iteration:
   {WLS_PASSES} passes of each are enough. *)
FOR nOuter := 1 TO {WLS_PASSES} DO
    (* Outer step: the most violated sign condition among the fixed cables. *)
    Gradient();
    nEnter := 0;
    fWorst := 0.0;
    nFreeCount := 0;
    FOR nI := 1 TO {M} DO
        IF aFree[nI] THEN
            nFreeCount := nFreeCount + 1;
        ELSE
            fTol := {GRADIENT} * aRowNorm[nI] * fWe;
            IF aU1[nI] <= fUMin THEN
                fViol := -aGrad[nI];
            ELSE
                fViol := aGrad[nI];
            END_IF;
            IF fViol > fTol AND (nEnter = 0 OR fViol > fWorst) THEN
                nEnter := nI;
                fWorst := fViol;
            END_IF;
        END_IF;
    END_FOR;
    (* A free cable off its subproblem optimum (after a regularised step) is improved
       before anything else enters. *)
    bUnsettled := FALSE;
    IF bRegularised THEN
        FOR nI := 1 TO {M} DO
            IF aFree[nI] THEN
                IF ABS(aGrad[nI]) > {GRADIENT} * aRowNorm[nI] * fWe THEN
                    bUnsettled := TRUE;
                END_IF;
            END_IF;
        END_FOR;
    END_IF;
    bRegularised := FALSE;
    IF NOT bUnsettled THEN
        IF nEnter = 0 THEN
            bWlsOk := TRUE;
            RETURN;
        END_IF;
        IF nFreeCount >= {N} THEN
            (* Cannot happen in exact arithmetic: optimal up to rounding. *)
            bWlsOk := TRUE;
            RETURN;
        END_IF;
        aFree[nEnter] := TRUE;
    END_IF;
    (* Inner steps. *)
    FOR nInner := 1 TO {WLS_PASSES} DO
        IF nIterations >= nWlsLimit THEN
            bWlsOk := FALSE;
            RETURN;
        END_IF;
        nIterations := nIterations + 1;
        Gradient();
        nLen := 0;
        FOR nI := 1 TO {M} DO
            IF aFree[nI] AND nLen < {N} THEN
                nLen := nLen + 1;
                aIndex[nLen] := nI;
            END_IF;
        END_FOR;
        (* H_FF = J_F W^2 J_F^T, lower Cholesky factor in place. *)
        FOR nA := 1 TO nLen DO
            FOR nB := 1 TO nA DO
                fS := -0.0;
                FOR nK := 1 TO {N} DO
                    fS := fS + aJ[aIndex[nA], nK] * aW2[nK] * aJ[aIndex[nB], nK];
                END_FOR;
                aH[nA, nB] := fS;
            END_FOR;
        END_FOR;
        FOR nC := 1 TO nLen DO
            fPivot := aH[nC, nC];
            FOR nK := 1 TO nC - 1 DO
                fPivot := fPivot - aH[nC, nK] * aH[nC, nK];
            END_FOR;
            (* A free row (nearly) dependent on the others: a small ridge keeps the step a
               descent direction (the next outer step settles the free cables). *)
            fRowScale := aRowNorm[aIndex[nC]] * aRowNorm[aIndex[nC]];
            fFloor := {DEPENDENCE2} * fRowScale;
            IF NOT (fRowScale > 0.0) THEN
                bWlsOk := FALSE;
                RETURN;
            END_IF;
            IF NOT (fPivot > fFloor) THEN
                bRegularised := TRUE;
                fPivot := fFloor;
            END_IF;
            aH[nC, nC] := SQRT(fPivot);
            fDiag := aH[nC, nC];
            FOR nR := nC + 1 TO nLen DO
                fS := aH[nR, nC];
                FOR nK := 1 TO nC - 1 DO
                    fS := fS - aH[nR, nK] * aH[nC, nK];
                END_FOR;
                IF fDiag <> 0.0 THEN
                    aH[nR, nC] := fS / fDiag;
                ELSE
                    (* Rust: a non-finite step (rows of norm below 1E-144). *)
                    bWlsOk := FALSE;
                    RETURN;
                END_IF;
            END_FOR;
        END_FOR;
        (* L L^T d = -g_F. *)
        FOR nR := 1 TO nLen DO
            fS := -aGrad[aIndex[nR]];
            FOR nK := 1 TO nR - 1 DO
                fS := fS - aH[nR, nK] * aDir[nK];
            END_FOR;
            fDiag := aH[nR, nR];
            IF fDiag <> 0.0 THEN
                aDir[nR] := fS / fDiag;
            ELSE
                bWlsOk := FALSE;
                RETURN;
            END_IF;
        END_FOR;
        FOR nR := nLen TO 1 BY -1 DO
            fS := aDir[nR];
            FOR nK := nR + 1 TO nLen DO
                fS := fS - aH[nK, nR] * aDir[nK];
            END_FOR;
            fDiag := aH[nR, nR];
            IF fDiag <> 0.0 THEN
                aDir[nR] := fS / fDiag;
            END_IF;
        END_FOR;
        (* The largest step alpha <= 1 in the box (a zero component: no bound). *)
        fStepMax := 1.0;
        nBlock := 0;
        FOR nA := 1 TO nLen DO
            nI := aIndex[nA];
            fDa := aDir[nA];
            IF fDa <> 0.0 THEN
                IF fDa > 0.0 THEN
                    fRoom := (fUMax - aU1[nI]) / fDa;
                ELSE
                    fRoom := (fUMin - aU1[nI]) / fDa;
                END_IF;
                IF fRoom < fStepMax THEN
                    fStepMax := F_PositivePart(fRoom);
                    nBlock := nA;
                END_IF;
            END_IF;
        END_FOR;
        FOR nA := 1 TO nLen DO
            nI := aIndex[nA];
            aU1[nI] := F_Clamp(aU1[nI] + fStepMax * aDir[nA], fUMin, fUMax);
        END_FOR;
        bFinite := TRUE;
        FOR nI := 1 TO {M} DO
            bFinite := bFinite AND F_IsFinite(aU1[nI]);
        END_FOR;
        IF NOT bFinite THEN
            bWlsOk := FALSE;
            RETURN;
        END_IF;
        IF nBlock = 0 THEN
            EXIT;
        END_IF;
        (* Fix the blocking cable and any other free cable that reached a bound. *)
        FOR nA := 1 TO nLen DO
            nI := aIndex[nA];
            IF nA = nBlock OR aU1[nI] <= fUMin OR aU1[nI] >= fUMax THEN
                IF aDir[nA] > 0.0 THEN
                    aU1[nI] := fUMax;
                ELSE
                    aU1[nI] := fUMin;
                END_IF;
                aFree[nI] := FALSE;
            END_IF;
        END_FOR;
    END_FOR;
END_FOR;
(* Cannot happen (see above); as the iteration limit. *)
bWlsOk := FALSE;
";

const GRADIENT: &str = r"
FOR nK := 1 TO {N} DO
    fS := aWrench[nK];
    FOR nI := 1 TO {M} DO
        fS := fS + aJ[nI, nK] * aU1[nI];
    END_FOR;
    aE[nK] := fS;
END_FOR;
fS := -0.0;
FOR nK := 1 TO {N} DO
    fS := fS + aW2[nK] * aE[nK] * aE[nK];
END_FOR;
fWe := SQRT(fS);
FOR nI := 1 TO {M} DO
    fS := -0.0;
    FOR nK := 1 TO {N} DO
        fS := fS + aJ[nI, nK] * aW2[nK] * aE[nK];
    END_FOR;
    aGrad[nI] := fS;
END_FOR;
";

const WEIGHTED_ERROR: &str = r"
fF := F_Max(ABS(fUMin), ABS(fUMax));
fError := 0.0;
fWw := 0.0;
FOR nK := 1 TO {N} DO
    fE := aWrench[nK];
    FOR nI := 1 TO {M} DO
        fE := fE + aJ[nI, nK] * aU[nI];
    END_FOR;
    fW2 := {WEIGHTS}[nK] * {WEIGHTS}[nK];
    fError := fError + fW2 * fE * fE;
    fWw := fWw + fW2 * aWrench[nK] * aWrench[nK];
END_FOR;
fRows := 0.0;
FOR nI := 1 TO {M} DO
    fS := -0.0;
    FOR nK := 1 TO {N} DO
        fS := fS + {WEIGHTS}[nK] * {WEIGHTS}[nK] * aJ[nI, nK] * aJ[nI, nK];
    END_FOR;
    fRows := fRows + SQRT(fS);
END_FOR;
fErr := SQRT(fError);
fErrScale := SQRT(fWw) + fF * fRows;
";

const ACHIEVED_WRENCH: &str = r"
FOR nK := 1 TO {N} DO
    fS := 0.0;
    FOR nI := 1 TO {M} DO
        fS := fS - aJ[nI, nK] * aU1[nI];
    END_FOR;
    aAchieved[nK] := fS;
END_FOR;
";

const WRENCH_CHECK: &str = r"
fResidual := 0.0;
fWMax := 0.0;
fJNorm := 0.0;
FOR nK := 1 TO {N} DO
    fS := aTarget[nK];
    fColumn := 0.0;
    FOR nI := 1 TO {M} DO
        fS := fS + aJ[nI, nK] * aLnForces[nI];
        fColumn := fColumn + ABS(aJ[nI, nK]);
    END_FOR;
    fResidual := F_Max(fResidual, ABS(fS));
    fWMax := F_Max(fWMax, ABS(aTarget[nK]));
    fJNorm := F_Max(fJNorm, fColumn);
END_FOR;
bWrenchOk := fResidual <= {WRENCH} * (fWMax + fForceScale * fJNorm);
";
