//! The TcUnit suite `FB_TautTests` and its recorded vectors `GVL_TautVectors`.

use super::*;

/// Recorded vectors per block in the TcUnit suite.
pub(super) const SUITE_VECTORS: usize = 2;

/// The suite's relative tolerance: `|expected − actual| ≤ tol · (1 + |expected|)`. The
/// project's interpreter reproduces the Rust bit for bit; a PLC's own SIN, COS, EXP and LN
/// may differ from libm by an ulp, which the blocks amplify by at most their conditioning.
pub(super) const SUITE_TOLERANCE: f64 = 1e-9;

/// `SUITE_TOLERANCE · (1 + |expected|)` rounded up to two significant digits, as a literal.
pub(super) fn suite_delta(expected: f64) -> String {
    let delta = SUITE_TOLERANCE * (1.0 + expected.abs());
    let scale = 10f64.powi(delta.log10().floor() as i32 - 1);
    let rounded = (delta / scale).ceil() * scale;
    literal(format!("{rounded:.1e}").parse().unwrap_or(rounded)).unwrap_or_default()
}

/// The TcUnit suite's vector list.
pub const VECTORS_GVL: &str = "GVL_TautVectors";

/// Evaluates `program` as the generated Rust does (libm's functions, taut-core's
/// scalar helpers), so the recorded outputs are the Rust's bit for bit.
pub fn eval_as_rust(program: &Program, inputs: &[f64]) -> Vec<f64> {
    use taut_core::{math, scalar};
    let mut v: Vec<f64> = Vec::with_capacity(program.instrs.len());
    for instr in &program.instrs {
        let s = |x: Slot| v[x.index()];
        let r = match *instr {
            Instr::Const(c) => c,
            Instr::Input(i) => inputs.get(i).copied().unwrap_or(f64::NAN),
            Instr::Add(a, b) => s(a) + s(b),
            Instr::Sub(a, b) => s(a) - s(b),
            Instr::Mul(a, b) => s(a) * s(b),
            Instr::Div(a, b) => s(a) / s(b),
            Instr::Neg(a) => -s(a),
            Instr::Sqrt(a) => math::sqrt(s(a)),
            Instr::Sin(a) => math::sin(s(a)),
            Instr::Cos(a) => math::cos(s(a)),
            Instr::Exp(a) => math::exp(s(a)),
            Instr::Ln(a) => math::ln(s(a)),
            Instr::Abs(a) => scalar::abs(s(a)),
            Instr::Sign(a) => scalar::sign(s(a)),
            Instr::Min(a, b) => scalar::min(s(a), s(b)),
            Instr::Max(a, b) => scalar::max(s(a), s(b)),
            Instr::Select {
                cond,
                then,
                otherwise,
            } => scalar::select(s(cond), s(then), s(otherwise)),
        };
        v.push(r);
    }
    program.outputs.iter().map(|(_, s)| v[s.index()]).collect()
}

/// Recorded input `v` (0-based) of `f`: poses near home, small rates, forces inside the
/// box, the description's gains; consistent where it matters (lengths and J of a pose).
pub(super) fn suite_inputs(code: &RobotCode, args: &[Param], v: usize) -> Vec<f64> {
    let find = |name: &str| code.functions.iter().find(|f| f.name == name);
    let constant = |name: &str| {
        code.constants
            .iter()
            .find(|(n, _, _)| n == name)
            .map(|c| c.1)
    };
    let d = code.controller.as_ref();
    let home = d
        .map(|d| d.home.clone())
        .unwrap_or_else(|| vec![0.0; code.n]);
    let wobble = |k: usize, scale: f64| scale * [0.0, 1.0, -1.5][v % 3] * (1.0 + 0.3 * k as f64);
    let translations = if code.n == 3 { 2 } else { 3 };
    let q: Vec<f64> = home
        .iter()
        .enumerate()
        .map(|(k, h)| h + wobble(k, if k < translations { 0.004 } else { 0.01 }))
        .collect();
    let qd: Vec<f64> = (0..code.n).map(|k| wobble(k, 0.05)).collect();
    let run = |name: &str, inputs: &[f64]| {
        find(name)
            .map(|f| eval_as_rust(&f.program, inputs))
            .unwrap_or_default()
    };
    let (u_min, u_max) = (
        constant("u_min").unwrap_or(0.0),
        constant("u_max").unwrap_or(1.0),
    );
    let mid: Vec<f64> = (0..code.m)
        .map(|i| u_min + (u_max - u_min) * (0.3 + 0.1 * ((i + v) % 4) as f64))
        .collect();
    let mut out = Vec::new();
    for p in args {
        let len = p.shape.len();
        let gain = |name: &str| -> Option<Vec<f64>> {
            let d = d?;
            if let Some((_, values, _)) = d.vectors.iter().find(|(n, _, _)| n == name) {
                return Some(values.clone());
            }
            d.scalars
                .iter()
                .find(|(n, _, _)| n == name)
                .map(|(_, x, _)| vec![*x])
        };
        let value: Vec<f64> = match p.name.as_str() {
            "q" | "initial" => q.clone(),
            "qd" => qd.clone(),
            "lengths" => {
                let truth: Vec<f64> = q
                    .iter()
                    .enumerate()
                    .map(|(k, x)| x + wobble(k, 0.002))
                    .collect();
                run("cable_lengths", &truth)
            }
            "ld" => [q.clone(), qd.clone()].concat(),
            "j" => run("jacobian", &q),
            "w" => match v {
                0 => run("gravity", &q),
                1 => {
                    let j = run("jacobian", &q);
                    (0..code.n)
                        .map(|k| -(0..code.m).map(|i| j[i * code.n + k] * mid[i]).sum::<f64>())
                        .collect()
                }
                _ => (0..code.n).map(|k| 400.0 * (1.0 + k as f64)).collect(),
            },
            "u_min" => vec![u_min],
            "u_max" => vec![u_max],
            "xd" => q
                .iter()
                .enumerate()
                .map(|(k, x)| x + wobble(k, 0.001))
                .collect(),
            "xd_d" => (0..len).map(|k| wobble(k, 0.02)).collect(),
            "xd_dd" => (0..len).map(|k| wobble(k, 0.2)).collect(),
            "xd_ddd" => (0..len).map(|k| wobble(k, 2.0)).collect(),
            "z1" => (0..len).map(|k| wobble(k, 0.01)).collect(),
            "z2" => (0..len).map(|k| wobble(k, 1.0)).collect(),
            "u_prev" | "u_s" => mid.clone(),
            "u_meas" => mid.iter().map(|u| u + 0.5).collect(),
            "ubar" => (0..len).map(|k| wobble(k, 0.5)).collect(),
            "init" => vec![if v == 0 { 1.0 } else { 0.0 }],
            "ld_d" => (0..len).map(|k| wobble(k, 0.01)).collect(),
            "pi" => (0..len).map(|k| wobble(k, 0.001)).collect(),
            "period" => vec![constant("period").unwrap_or(1e-3)],
            other => {
                gain(other).unwrap_or_else(|| (0..len).map(|k| 0.01 * (k + 1) as f64).collect())
            }
        };
        // The velocity estimate wants cable rates: those of (q, qd).
        let value = if p.name == "ld" {
            run("cable_rates", &value)
        } else {
            value
        };
        let mut value = value;
        value.resize(len, 0.0);
        out.extend(value);
    }
    out
}

/// One block of the TcUnit suite: name, arguments, results, and how the Rust computes it.
pub(super) type SuiteCase<'a> = (
    String,
    Vec<Param>,
    Vec<Param>,
    Box<dyn Fn(&[f64]) -> Vec<f64> + 'a>,
);

/// The generated TcUnit suite `FB_TautTests` (one test METHOD per block, recorded vectors
/// from `GVL_TautVectors`) and the vectors, so that a user with TwinCAT and TcUnit can
/// repeat the equivalence check on the PLC.
/// NaN and ±∞ as ST statements: the bits through [`BITS_UNION`] (ST has no literal for
/// them, and `0.0 / 0.0` would raise the exception the helpers exist to avoid).
fn special_values() -> Vec<String> {
    vec![
        "uBits.nBits := 16#7FF8000000000000;".into(),
        "fNaN := uBits.fValue;".into(),
        "uBits.nBits := 16#7FF0000000000000;".into(),
        "fInf := uBits.fValue;".into(),
        "fNegInf := -fInf;".into(),
    ]
}

fn special_locals() -> Vec<Var> {
    vec![
        Var::new("uBits", Ty::Derived(BITS_UNION.into()), ""),
        Var::new("fNaN", Ty::LReal, ""),
        Var::new("fInf", Ty::LReal, ""),
        Var::new("fNegInf", Ty::LReal, ""),
    ]
}

/// `TestBitHelpers`: the trap-free tests and `F_Max`/`F_Min`/`F_Sign` on NaN, ±∞, ±0.
fn bit_helper_test() -> Method {
    let mut body = vec!["TEST('BitHelpers');".to_string()];
    body.extend(special_values());
    let cases: &[(&str, &str)] = &[
        ("F_IsNaN(fNaN)", "F_IsNaN NaN"),
        ("NOT F_IsNaN(fInf)", "F_IsNaN inf"),
        ("NOT F_IsNaN(1.0)", "F_IsNaN 1"),
        ("NOT F_IsFinite(fNaN)", "F_IsFinite NaN"),
        ("NOT F_IsFinite(fInf)", "F_IsFinite inf"),
        ("NOT F_IsFinite(fNegInf)", "F_IsFinite -inf"),
        ("F_IsFinite(1.7976931348623157E308)", "F_IsFinite max"),
        ("F_IsFinite(-0.0)", "F_IsFinite -0"),
        ("F_IsPositive(5.0E-324)", "F_IsPositive tiny"),
        ("NOT F_IsPositive(0.0)", "F_IsPositive 0"),
        ("NOT F_IsPositive(-0.0)", "F_IsPositive -0"),
        ("NOT F_IsPositive(fNaN)", "F_IsPositive NaN"),
        ("F_IsPositive(fInf)", "F_IsPositive inf"),
        ("F_IsNegative(fNegInf)", "F_IsNegative -inf"),
        ("NOT F_IsNegative(-0.0)", "F_IsNegative -0"),
        ("NOT F_IsNegative(fNaN)", "F_IsNegative NaN"),
        ("F_Max(fNaN, 2.0) = 2.0", "F_Max NaN first"),
        ("F_Max(2.0, fNaN) = 2.0", "F_Max NaN second"),
        ("F_Max(1.0, 2.0) = 2.0", "F_Max"),
        ("F_Min(fNaN, 2.0) = 2.0", "F_Min NaN first"),
        ("F_Min(fNegInf, 2.0) = fNegInf", "F_Min -inf"),
        ("F_Sign(fNaN) = 0.0", "F_Sign NaN"),
        ("F_Sign(-3.0) = -1.0", "F_Sign -3"),
        ("F_Sign(fInf) = 1.0", "F_Sign inf"),
    ];
    for (condition, message) in cases {
        body.push(format!(
            "AssertTrue(Condition := {condition}, Message := '{message}');"
        ));
    }
    body.push("TEST_FINISHED();".into());
    Method {
        name: "TestBitHelpers".into(),
        private: false,
        comment: vec![
            "TestBitHelpers: F_IsNaN, F_IsFinite, F_IsPositive, F_IsNegative, F_Max, F_Min and \
             F_Sign on NaN, infinities and signed zeros (made from their bits)."
                .into(),
        ],
        inputs: Vec::new(),
        locals: special_locals(),
        temps: Vec::new(),
        body,
    }
}

/// `TestControllerInputFault`: `FB_Controller` given a NaN or an infinite measurement
/// holds with `InputFault`, no exception (robots with a controller).
fn controller_fault_test(code: &RobotCode) -> Option<Method> {
    let d = code.controller.as_ref()?;
    redistribute_call(code).ok()??;
    let lengths = code.functions.iter().find(|f| f.name == "cable_lengths")?;
    let home_lengths = eval_as_rust(&lengths.program, &d.home);
    let mut body = vec!["TEST('ControllerInputFault');".to_string()];
    body.extend(special_values());
    for (k, l) in home_lengths.iter().enumerate() {
        body.push(format!("aLengths[{}] := {};", k + 1, literal(*l)?));
    }
    for (k, h) in d.home.iter().enumerate() {
        body.push(format!("aPoseRef[{}] := {};", k + 1, literal(*h)?));
    }
    let call = "fbController(aLengths := aLengths, aPoseRef := aPoseRef);";
    body.push(call.into());
    body.push(format!(
        "AssertTrue(Condition := fbController.eStatus <> {}, Message := 'a nominal step');",
        status_member(3)
    ));
    for (value, what) in [("fNaN", "NaN"), ("fInf", "inf"), ("fNegInf", "-inf")] {
        body.push(format!("aLengths[1] := {value};"));
        body.push(call.into());
        body.push(format!(
            "AssertTrue(Condition := fbController.eStatus = {}, Message := 'a length {what}');",
            status_member(3)
        ));
        body.push(format!(
            "AssertEquals_LREAL(Expected := 0.0, Actual := fbController.aCableSpeed[1], \
             Delta := 0.0, Message := 'held at {what}');"
        ));
    }
    body.push("TEST_FINISHED();".into());
    let mut locals = special_locals();
    locals.push(Var::new(
        "fbController",
        Ty::Derived("FB_Controller".into()),
        "",
    ));
    locals.push(Var::new("aLengths", Ty::array(code, &[code.m]), ""));
    locals.push(Var::new("aPoseRef", Ty::array(code, &[code.n]), ""));
    Some(Method {
        name: "TestControllerInputFault".into(),
        private: false,
        comment: vec![
            "TestControllerInputFault: FB_Controller on a NaN or infinite cable length: \
             InputFault and zero cable speed, no floating-point exception."
                .into(),
        ],
        inputs: Vec::new(),
        locals,
        temps: Vec::new(),
        body,
    })
}

pub(super) fn test_suite(code: &RobotCode, version: &str) -> Result<(Pou, Vec<Var>), StError> {
    let mut methods = Vec::new();
    let mut vectors = vec![Var {
        name: "fTolerance".into(),
        ty: Ty::LReal,
        init: Some(vec![literal(SUITE_TOLERANCE).unwrap_or_default()]),
        doc: "the relative tolerance of the Delta of every assertion: fTolerance * (1 + |expected|), rounded up"
            .into(),
    }];
    let mut cases: Vec<SuiteCase<'_>> = Vec::new();
    for f in &code.functions {
        cases.push((
            f.name.clone(),
            f.args.clone(),
            f.results.clone(),
            Box::new(move |x: &[f64]| eval_as_rust(&f.program, x)),
        ));
    }
    if let Some(step) = code.functions.iter().find(|f| f.name == "fk_step") {
        let (n, m) = (code.n, code.m);
        cases.push((
            "forward_kinematics".into(),
            vec![
                Param::new("lengths", Shape::Vector(m), "measured cable lengths (m)"),
                Param::new("initial", Shape::Vector(n), "the pose to start from"),
            ],
            vec![Param::new("q", Shape::Vector(n), "the pose")],
            Box::new(move |x: &[f64]| {
                let (lengths, mut q) = (x[..m].to_vec(), x[m..].to_vec());
                for _ in 0..crate::emit::rust::FK_ITERATIONS {
                    q = eval_as_rust(&step.program, &[q.clone(), lengths.clone()].concat());
                }
                q
            }),
        ));
    }
    // The active-set FB_Redistribute of r >= 2 keeps a warm start: its recorded outputs are
    // taut-core's solver on the suite's vectors in order (one instance, as in the test).
    let mut without_redistribution = None;
    if has_active_set(code) {
        let (m, n) = (code.m, code.n);
        let args = vec![
            Param::new("j", Shape::Matrix(m, n), "J"),
            Param::new("w", Shape::Vector(n), "the wrench"),
            Param::new("u_min", Shape::Scalar, "lower force limit"),
            Param::new("u_max", Shape::Scalar, "upper force limit"),
        ];
        let problems: Vec<Vec<f64>> = (0..SUITE_VECTORS)
            .map(|v| suite_inputs(code, &args, v))
            .collect();
        let weights = code
            .vector_constants
            .iter()
            .find(|(name, _, _)| name == "redistribution_weights")
            .map(|(_, w, _)| w.clone())
            .unwrap_or_default();
        match core_sequence(m, n, &weights, &problems) {
            Some(outputs) => {
                let table: Vec<(Vec<f64>, Vec<f64>)> = problems.into_iter().zip(outputs).collect();
                cases.push((
                    "redistribute".into(),
                    args,
                    vec![
                        Param::new("u", Shape::Vector(m), "cable forces"),
                        Param::new("status", Shape::Scalar, "the status"),
                    ],
                    Box::new(move |x: &[f64]| {
                        table
                            .iter()
                            .find(|(input, _)| input.as_slice() == x)
                            .map(|(_, output)| output.clone())
                            .unwrap_or_default()
                    }),
                ));
            }
            None => {
                without_redistribution = Some(format!(
                    "FB_Redistribute has no test here: the generator records its vectors only \
                     for n = 3 with m = 5..8 and n = 6 with m = 8..12 (this robot: n = {n}, \
                     m = {m})."
                ));
            }
        }
    }
    for (name, args, results, run) in &cases {
        let block = fb_name(name);
        let base = camel(name);
        let (nin, nout): (usize, usize) = (
            args.iter().map(|p| p.shape.len()).sum(),
            results.iter().map(|p| p.shape.len()).sum(),
        );
        // One scalar constant per recorded value: long array initializers are slow for
        // some IEC parsers (blark's time grows with the cube of a list's length).
        let mut locals = vec![Var::new("fbUnderTest", Ty::Derived(block.clone()), "")];
        locals.extend(
            args.iter()
                .map(|p| Var::new(param_name(p), Ty::of(code, p.shape), "")),
        );
        let mut body = vec![format!("TEST('{block}');")];
        for v in 1..=SUITE_VECTORS {
            let x = suite_inputs(code, args, v - 1);
            let y = run(&x);
            if x.len() != nin || y.len() != nout || x.iter().chain(&y).any(|t| !t.is_finite()) {
                return Err(error(&block, "a recorded vector is not finite"));
            }
            let mut column = 0;
            for p in args {
                for k in 0..p.shape.len() {
                    let name = format!("f{base}In{v}_{}", column + 1);
                    vectors.push(Var {
                        name: name.clone(),
                        ty: Ty::LReal,
                        init: Some(vec![literal(x[column]).unwrap_or_default()]),
                        doc: String::new(),
                    });
                    body.push(format!("{} := {VECTORS_GVL}.{name};", element(p, k)));
                    column += 1;
                }
            }
            let call: Vec<String> = args
                .iter()
                .map(|p| format!("{0} := {0}", param_name(p)))
                .collect();
            body.push(format!("fbUnderTest({});", call.join(", ")));
            let mut column = 0;
            for p in results {
                if is_status(p) {
                    // The ENUM: compared by equality with the recorded member.
                    body.push(format!(
                        "AssertTrue(Condition := fbUnderTest.{} = {}, Message := '{} #{v}');",
                        param_name(p),
                        status_member(y[column] as i32),
                        param_name(p)
                    ));
                    column += 1;
                    continue;
                }
                for k in 0..p.shape.len() {
                    let name = format!("f{base}Out{v}_{}", column + 1);
                    vectors.push(Var {
                        name: name.clone(),
                        ty: Ty::LReal,
                        init: Some(vec![literal(y[column]).unwrap_or_default()]),
                        doc: String::new(),
                    });
                    body.push(format!(
                        "AssertEquals_LREAL(Expected := {VECTORS_GVL}.{name}, Actual := \
                         fbUnderTest.{}, Delta := {}, Message := '{} #{v}');",
                        element(p, k),
                        suite_delta(y[column]),
                        element(p, k)
                    ));
                    column += 1;
                }
            }
        }
        body.push("TEST_FINISHED();".into());
        methods.push(Method {
            name: format!("Test{base}"),
            private: false,
            comment: vec![format!(
                "Test{base}: {block} on the {SUITE_VECTORS} recorded vectors of {VECTORS_GVL}."
            )],
            inputs: Vec::new(),
            locals,
            temps: Vec::new(),
            body,
        });
    }
    methods.push(bit_helper_test());
    if let Some(m) = controller_fault_test(code) {
        methods.push(m);
    }
    let mut comment =
        vec!["FB_TautTests: a TcUnit test suite of the generated blocks.".to_string()];
    comment.extend(provenance(code, version));
    comment.push(String::new());
    comment.push(format!(
        "Each test method runs one block on {SUITE_VECTORS} recorded input vectors and \
         compares every output with the Rust's result (GVL_TautVectors, computed by the \
         generator with the Rust's arithmetic and libm), within GVL_TautVectors.fTolerance \
         relative (each Delta): the \
         project's own ST interpreter reproduces them bit for bit, a PLC's SIN, COS, EXP and \
         LN may differ from libm by an ulp. Needs the TcUnit library; run it from a test \
         program: VAR fbTests : FB_TautTests; END_VAR and TcUnit.RUN();"
    ));
    if let Some(note) = without_redistribution {
        comment.push(note);
    }
    let pou = Pou {
        name: "FB_TautTests".into(),
        kind: Kind::FunctionBlock,
        extends: Some("TcUnit.FB_TestSuite".into()),
        comment,
        inputs: Vec::new(),
        outputs: Vec::new(),
        locals: Vec::new(),
        temps: Vec::new(),
        body: methods.iter().map(|m| format!("{}();", m.name)).collect(),
        methods,
    };
    pou.check()?;
    let mut seen = Vec::new();
    for v in &vectors {
        check_identifier(&v.name).map_err(|m| error(VECTORS_GVL, m))?;
        let upper = v.name.to_ascii_uppercase();
        if seen.contains(&upper) {
            return Err(error(
                VECTORS_GVL,
                format!("`{}` is declared twice", v.name),
            ));
        }
        seen.push(upper);
    }
    Ok((pou, vectors))
}
