//! `FB_Redistribute` for redundancy r = m − n ≥ 2: taut-core's fixed-dimension active-set
//! solver ([`taut_core::redistribution::redistribute`]) printed as Structured Text, function
//! for function and operation for operation, so that the PLC computes the Rust's forces,
//! status and iteration count bit for bit (`stinterp/tests/st_redistribute.rs` holds the
//! two together on ≥ 10⁴ problems per robot; `st_controller.rs` in closed loop).
//!
//! The Rust is the source of truth: every METHOD names the Rust function it prints, and
//! its statements (`templates/st/active_set.st`, one section per METHOD) follow the Rust's
//! in order; this file declares the block and its METHODs around them. The translation
//! rules:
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

/// The methods of the block: name (and section of [`TEXT`]), whether PRIVATE, comment,
/// inputs, temporaries.
type MethodText = (&'static str, bool, &'static str, Vec<Var>, Vec<Var>);

/// The ST statements of the block and of each METHOD (`templates/st/active_set.st`).
const TEXT: &str = include_str!("../../../../templates/st/active_set.st");

/// The statements of section `name` of [`TEXT`] (from its `==== name` line to the next).
fn section(name: &str) -> &'static str {
    let marker = format!("\n==== {name}\n");
    let start = TEXT
        .find(&marker)
        .map(|at| at + marker.len())
        .unwrap_or_else(|| panic!("templates/st/active_set.st has no section {name}"));
    let end = TEXT[start..]
        .find("\n==== ")
        .map_or(TEXT.len(), |at| start + at);
    &TEXT[start..end]
}

/// Temporaries from a compact list: `"INT nI nK; BOOL bOk; LREAL fS"`.
fn temps(spec: &str) -> Vec<Var> {
    let mut vars = Vec::new();
    for group in spec.split(';') {
        let mut words = group.split_whitespace();
        let ty = match words.next() {
            Some("INT") => Ty::Int,
            Some("BOOL") => Ty::Bool,
            Some("LREAL") => Ty::LReal,
            other => panic!("a temporary of type {other:?}"),
        };
        vars.extend(words.map(|name| Var::new(name, ty.clone(), "")));
    }
    vars
}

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
    let body_temps = temps("LREAL fE1 fE2 fTieScale");

    let methods: Vec<MethodText> = vec![
        (
            "Reset",
            false,
            "Reset: forgets the active set, so the next call starts cold (taut_core \
             ActiveSet::clear). FB_Controller calls it when it resets.",
            Vec::new(),
            temps("INT nI"),
        ),
        (
            "LeastNorm",
            true,
            "LeastNorm: least_norm, steps 1-3 of the method: the least-norm forces realising \
             aW in the box, or the projection of 0 onto the polytope widened by t* (clamped) when none does; \
             eLnStatus, aLnForces, nLnIterations.",
            vec![Var::new("aW", vec_n(), "the wrench")],
            temps("INT nI nK nPass; BOOL bFinite bVertex bAtVertex bOptimal; LREAL fFill fUpMax fFloor fS"),
        ),
        (
            "Degenerate",
            true,
            "Degenerate: LeastNorm's degenerate result (every cable at u_min) after nIter \
             iterations.",
            Vec::new(),
            temps("INT nI"),
        ),
        (
            "Space",
            true,
            "Space: Space::new: the Householder QR of J, u_p = -Q [R^-T w; 0] and N = Q_2; \
             bSpaceOk FALSE when J is rank-deficient (Hadamard ratio) or a result is not finite.",
            Vec::new(),
            temps("INT nI nK nC; LREAL fColumn fTail fNorm fAlpha fVtv fS fRatio fPivot"),
        ),
        (
            "ApplyQ",
            true,
            "ApplyQ: aX := Q aX = H_1 H_2 ... H_n aX.",
            Vec::new(),
            temps("INT nI nK; LREAL fS"),
        ),
        (
            "Normal",
            true,
            "Normal: the bound's normal in R^r: n_i for an upper bound, -n_i for a lower.",
            vec![int("nCon", "the bound")],
            temps("INT nK"),
        ),
        (
            "Rhs",
            true,
            "Rhs: the bound's right-hand side b at the widening t: u_max + t - u_p,i or \
             u_p,i - u_min + t.",
            vec![int("nCon", "the bound")],
            Vec::new(),
        ),
        (
            "Violation",
            true,
            "Violation: a^T z - b of the bound (dot, then the right-hand side).",
            vec![int("nCon", "the bound")],
            temps("INT nK; LREAL fS"),
        ),
        (
            "PushActive",
            true,
            "PushActive: Active::push (ignored when m bounds are active).",
            vec![int("nCon", "the bound"), real("fMu", "its multiplier")],
            Vec::new(),
        ),
        (
            "RemoveActive",
            true,
            "RemoveActive: Active::remove of the nAt-th active bound.",
            vec![int("nAt", "its position")],
            temps("INT nK"),
        ),
        (
            "ActiveToSet",
            true,
            "ActiveToSet: Active::to_set into aSet (a later bound of a cable wins).",
            Vec::new(),
            temps("INT nI nK nCon"),
        ),
        (
            "Factor",
            true,
            "Factor: the Gram-Schmidt factorisation A = Q R of the active normals; bFacOk \
             FALSE when one is dependent on the ones before.",
            Vec::new(),
            temps("INT nI nK; LREAL fS fNorm"),
        ),
        (
            "Project",
            true,
            "Project: Factor::project: c = Q^T a and d = a - Q c, with one \
             re-orthogonalisation pass.",
            Vec::new(),
            temps("INT nI nK nPass; LREAL fS"),
        ),
        (
            "SolveR",
            true,
            "SolveR: aSolveOut := R^-1 aSolveIn (back substitution).",
            Vec::new(),
            temps("INT nI nK; LREAL fS fPivot"),
        ),
        (
            "SolveRt",
            true,
            "SolveRt: aSolveOut := R^-T aSolveIn (forward substitution).",
            Vec::new(),
            temps("INT nI nK; LREAL fS fPivot"),
        ),
        (
            "Settle",
            true,
            "Settle: z the least-norm point on the active hyperplanes, z = Q R^-T b_A, and the \
             multipliers mu = -R^-1 R^-T b_A; bSettled FALSE if the normals are dependent.",
            Vec::new(),
            [temps("INT nI nK"), vec![arr("aS", &[m], Ty::LReal, "")]].concat(),
        ),
        (
            "WarmStart",
            true,
            "WarmStart: a dual-feasible start from aStartBound: its independent bounds (at most \
             r, in cable order), then bounds with a negative multiplier dropped one at a time \
             (each an iteration); bStarted FALSE only at the iteration limit.",
            Vec::new(),
            temps("INT nI nK nPass nWorst"),
        ),
        (
            "StartAtVertex",
            true,
            "StartAtVertex: G-I started at the Chebyshev LP's optimal vertex: the r of its r + 1 \
             basis bounds whose multipliers are non-negative (leaving out the first one for \
             which that holds); bStarted FALSE if there is none.",
            Vec::new(),
            temps("INT nK nSkip nI; BOOL bAll"),
        ),
        (
            "MostViolated",
            true,
            "MostViolated: the most violated bound outside the active set (lowest cable, upper \
             bound first on ties), 0 for none.",
            Vec::new(),
            temps("INT nI nK nSide nCon; BOOL bIn; LREAL fTol fWorst"),
        ),
        (
            "DualActiveSet",
            true,
            "DualActiveSet: Goldfarb-Idnani from a dual-feasible (z, active set): add the most \
             violated bound by full or partial steps (a partial step drops the bound whose \
             multiplier reaches zero) until none is violated (nOutcome 0), a violated bound \
             is a non-positive combination of the active ones (1, with the certificate), or \
             the iteration limit (2).",
            Vec::new(),
            temps("INT nOuter nInner nK nJ nPartial nDrop; BOOL bFull bTakePartial; LREAL fMuJ fViol fD2 fPartial fFullStep fStepLen fStepK fS fYk fWeight"),
        ),
        (
            "LpRow",
            true,
            "LpRow: the Chebyshev LP's row g = (a, -1) of the bound.",
            vec![int("nCon", "the bound")],
            temps("INT nK"),
        ),
        (
            "AddToBasis",
            true,
            "AddToBasis: Chebyshev's `add`: the bound joins the basis (with its weight) unless \
             the basis is full, holds it, or its row depends on the basis rows.",
            vec![int("nCon", "the bound"), real("fWeight", "its weight")],
            [temps("INT nK nC nPass; LREAL fS fNorm"), vec![arr("aG", &[d], Ty::LReal, "")]].concat(),
        ),
        (
            "Chebyshev",
            true,
            "Chebyshev: the LP min t s.t. a_k^T z - t <= b_k (at widening 0) by the dual \
             simplex from the certificate (completed to r + 1 independent rows): enter the \
             most violated bound, leave by the ratio test, until the vertex is feasible \
             (nChebyshev 0, fT = t*, the basis in aBasisCon), a singular basis (1) or the \
             iteration limit (2).",
            Vec::new(),
            [temps("INT nI nK nC nL nSide nCon nPass nEntering nLeave; BOOL bIn; LREAL fTol fWorst fV fS fTheta fRatio fAlphaL"), vec![arr("aAlpha", &[d], Ty::LReal, "")]].concat(),
        ),
        (
            "GaussSolve",
            true,
            "GaussSolve: gauss_solve: aGa aGx = aGb (d x d) by Gaussian elimination with \
             partial pivoting; bGaussOk FALSE if a pivot is not above PIVOT_TOLERANCE times \
             its column's largest entry, or x is not finite.",
            Vec::new(),
            temps("INT nC nR nK nP; LREAL fColMax fSwap fPivot fFactor fS"),
        ),
        (
            "WeightedLeastSquares",
            true,
            "WeightedLeastSquares: stage 1 of the fallback (eq. F1): a minimiser u1 of \
             |W (J^T u + w)|^2 over the box by bounded-variable least squares from the box \
             vertex nearest aFirst; bWlsOk FALSE at its iteration limit or on a singular \
             free set.",
            Vec::new(),
            temps("INT nI nK nA nB nC nR nOuter nInner nEnter nFreeCount nLen nBlock nWlsLimit; BOOL bRegularised bUnsettled bFinite; LREAL fMid fS fTol fViol fWorst fPivot fRowScale fFloor fDiag fStepMax fRoom fDa"),
        ),
        (
            "Gradient",
            true,
            "Gradient: e = J^T u1 + w, |W e| and g = J W^2 e (the closure `gradient`).",
            Vec::new(),
            temps("INT nI nK; LREAL fS"),
        ),
        (
            "WeightedError",
            true,
            "WeightedError: weighted_error: fErr = |W (J^T u + w)| and fErrScale = |W w| + F \
             sum_i |W j_i|.",
            vec![Var::new("aU", vec_m(), "the forces")],
            temps("INT nI nK; LREAL fF fError fWw fE fW2 fRows fS"),
        ),
        (
            "AchievedWrench",
            true,
            "AchievedWrench: s* = -J^T u1, the wrench stage 1 achieves.",
            Vec::new(),
            temps("INT nI nK; LREAL fS"),
        ),
        (
            "WrenchCheck",
            true,
            "WrenchCheck: wrench_check: |J^T u + w|_inf <= WRENCH_TOLERANCE (|w|_inf + F |J|_1) \
             for LeastNorm's forces and wrench.",
            Vec::new(),
            temps("INT nI nK; LREAL fS fColumn fResidual fWMax fJNorm"),
        ),
    ];
    let methods = methods
        .into_iter()
        .map(|(name, private, comment, inputs, temps)| Method {
            name: name.into(),
            private,
            comment: vec![comment.into()],
            inputs,
            locals: Vec::new(),
            temps,
            body: s.lines(section(name)),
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
        temps: body_temps,
        body: s.lines(section("BODY")),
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
