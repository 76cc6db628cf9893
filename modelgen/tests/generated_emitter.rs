//! The Rust printer on a hand-built toy robot (one coordinate, two cables): what it prints
//! for each kind of instruction, that the layout is rustfmt's, and that a `RobotCode` it
//! cannot print is an error rather than bad code.

use std::io::Write as _;
use std::process::{Command, Stdio};

use taut_modelgen::codegen::{Function, Param, RobotCode, Shape};
use taut_modelgen::emit::rust::{self, EmitError};
use taut_modelgen::expr::{Expr, Graph};
use taut_modelgen::ir::Program;

fn function(
    g: &Graph,
    name: &str,
    args: Vec<(Param, Vec<Expr>)>,
    results: Vec<(Param, Vec<Expr>)>,
) -> Function {
    let inputs: Vec<Expr> = args.iter().flat_map(|(_, e)| e.clone()).collect();
    let outputs: Vec<(String, Expr)> = results
        .iter()
        .flat_map(|(p, es)| p.element_names().into_iter().zip(es.iter().copied()))
        .collect();
    Function {
        name: name.into(),
        doc: vec![format!("The toy's `{name}`.")],
        program: Program::schedule(g, &inputs, &outputs).expect("schedules"),
        args: args.into_iter().map(|(p, _)| p).collect(),
        results: results.into_iter().map(|(p, _)| p).collect(),
    }
}

/// A slider on a rail between two anchors at x = ±1, 0.5 below them: `l_i =
/// sqrt((a_i − x)² + 0.25)`, every standard function, plus one using every other kind of
/// instruction on a scalar.
fn toy() -> RobotCode {
    let mut g = Graph::new();
    let x = g.var("q[0]");
    let xd = g.var("qd[0]");
    let lm = [g.var("lengths[0]"), g.var("lengths[1]")];
    let ld = [g.var("ld[0]"), g.var("ld[1]")];
    let h = g.var("h");
    let quarter = g.constant(0.25);
    let mut lengths = Vec::new();
    for a in [-1.0, 1.0] {
        let a = g.constant(a);
        let d = g.sub(a, x);
        let d2 = g.mul(d, d);
        let s = g.add(d2, quarter);
        lengths.push(g.sqrt(s));
    }
    let j: Vec<Expr> = lengths.iter().map(|&l| g.diff(l, x)).collect();
    let jd: Vec<Expr> = j
        .iter()
        .map(|&ji| {
            let dj = g.diff(ji, x);
            g.mul(dj, xd)
        })
        .collect();
    let jj = {
        let a = g.mul(j[0], j[0]);
        let b = g.mul(j[1], j[1]);
        g.add(a, b)
    };
    let minus_j0 = g.neg(j[0]);
    let null = vec![j[1], minus_j0];
    let r: Vec<Expr> = (0..2).map(|k| g.sub(lengths[k], lm[k])).collect();
    let jr = {
        let a = g.mul(j[0], r[0]);
        let b = g.mul(j[1], r[1]);
        g.add(a, b)
    };
    let mu = g.constant(1e-9);
    let den = g.add(jj, mu);
    let dx = g.div(jr, den);
    let q_next = g.sub(x, dx);
    let jld = {
        let a = g.mul(j[0], ld[0]);
        let b = g.mul(j[1], ld[1]);
        g.add(a, b)
    };
    let vel = g.div(jld, jj);
    let mass = g.constant(2.0);
    let zero = g.zero();
    let weight = g.constant(19.62);
    let odd = {
        let a = g.abs(h);
        let s = g.sign(h);
        let lo = g.constant(-0.5);
        let mn = g.min(a, lo);
        let mx = g.max(mn, s);
        let sin = g.sin(h);
        let cos = g.cos(h);
        let sel = g.select(h, sin, cos);
        let p = g.mul(mx, sel);
        let c = g.constant(-3.0);
        g.mul(p, c)
    };

    let q = || (Param::new("q", Shape::Vector(1), "position (m)"), vec![x]);
    let qd = || {
        (
            Param::new("qd", Shape::Vector(1), "velocity (m/s)"),
            vec![xd],
        )
    };
    let vec2 = |name: &str, e: &[Expr]| (Param::new(name, Shape::Vector(2), name), e.to_vec());
    let mat = |name: &str, r: usize, c: usize, e: Vec<Expr>| {
        (Param::new(name, Shape::Matrix(r, c), name), e)
    };
    let functions = vec![
        function(
            &g,
            "cable_lengths",
            vec![q()],
            vec![vec2("lengths", &lengths)],
        ),
        function(&g, "jacobian", vec![q()], vec![mat("j", 2, 1, j.clone())]),
        function(
            &g,
            "kinematics",
            vec![q(), qd()],
            vec![
                vec2("lengths", &lengths),
                mat("j", 2, 1, j.clone()),
                mat("jd", 2, 1, jd),
            ],
        ),
        function(
            &g,
            "mass_matrix",
            vec![q()],
            vec![mat("mass", 1, 1, vec![mass])],
        ),
        function(
            &g,
            "coriolis",
            vec![q(), qd()],
            vec![mat("c", 1, 1, vec![zero])],
        ),
        function(
            &g,
            "gravity",
            vec![q()],
            vec![(Param::new("g", Shape::Vector(1), "G"), vec![weight])],
        ),
        function(&g, "null_space", vec![q()], vec![vec2("v", &null)]),
        function(
            &g,
            "fk_step",
            vec![q(), vec2("lengths", &lm)],
            vec![(Param::new("q_next", Shape::Vector(1), "next"), vec![q_next])],
        ),
        function(
            &g,
            "velocity",
            vec![q(), vec2("ld", &ld)],
            vec![(Param::new("qd", Shape::Vector(1), "rates"), vec![vel])],
        ),
        function(
            &g,
            "odd",
            vec![(Param::new("h", Shape::Scalar, "anything"), vec![h])],
            vec![(Param::new("y", Shape::Scalar, "something"), vec![odd])],
        ),
    ];
    RobotCode {
        robot: "toy-rail".into(),
        module: "toy_rail".into(),
        source: "robots/toy-rail.toml".into(),
        source_hash: 0x0123_4567_89ab_cdef,
        n: 1,
        m: 2,
        coordinates: vec!["x".into()],
        constants: vec![("mass".into(), 2.0, "Mass (kg).".into())],
        vector_constants: Vec::new(),
        functions,
        controller: None,
    }
}

fn emit(code: &RobotCode) -> Result<String, EmitError> {
    rust::robot_module(code, "9.9.9")
}

fn body<'a>(text: &'a str, name: &str) -> &'a str {
    let start = text
        .find(&format!("pub fn {name}("))
        .unwrap_or_else(|| panic!("no fn {name}"));
    let end = start + text[start..].find("\n}\n").expect("closing brace");
    &text[start..end]
}

#[test]
fn the_header_names_version_source_hash_and_op_counts() {
    let text = emit(&toy()).unwrap();
    assert!(
        text.starts_with(
            "//! Generated code for the robot `toy-rail`: 1 coordinate (x), 2 cables.\n"
        )
    );
    assert!(text.contains(
        "//! Generated by taut-gen 9.9.9 from `robots/toy-rail.toml` (fnv1a64 0123456789abcdef).\n"
    ));
    assert!(text.contains("//! Do not edit: regenerate with `taut-gen --all`.\n"));
    assert!(text.contains("//! - `mass_matrix`: 0 ops\n"));
    assert!(text.contains("//! - `cable_lengths`: 8 ops (add 2, sub 2, mul 2, sqrt 2)\n"));
    assert!(text.contains("pub const MASS: f64 = 2.0;\n"));
    assert!(
        text.contains("pub const N: usize = 1;\n") && text.contains("pub const M: usize = 2;\n")
    );
    assert_eq!(text, emit(&toy()).unwrap(), "deterministic");
}

#[test]
fn each_operation_is_one_let_with_inputs_and_constants_inlined() {
    let text = emit(&toy()).unwrap();
    let lengths = body(&text, "cable_lengths");
    assert!(lengths.starts_with("pub fn cable_lengths(q: &[f64; N]) -> [f64; M] {\n"));
    assert!(lengths.contains(" = (-1.0) - q[0];\n"), "{lengths}");
    assert!(lengths.contains(" = 1.0 - q[0];\n"), "{lengths}");
    assert!(lengths.contains(" = 0.25 + t"), "{lengths}");
    assert!(lengths.contains(" = taut_core::math::sqrt(t"), "{lengths}");
    let odd = body(&text, "odd");
    assert!(odd.starts_with("pub fn odd(h: f64) -> f64 {\n"), "{odd}");
    // The sine and cosine of one argument are one fused call.
    for call in ["scalar::abs(h)", "scalar::sign(h)", "math::sin_cos(h)"] {
        assert!(odd.contains(&format!("taut_core::{call}")), "{call}: {odd}");
    }
    assert!(
        odd.contains(", -0.5);\n"),
        "negative literals are bare arguments: {odd}"
    );
    assert!(odd.contains("taut_core::scalar::select(h, t"), "{odd}");
    assert!(
        odd.ends_with("    -t11"),
        "a scalar result is the last expression, not `let t = …; t`: {odd}"
    );
    let kinematics = body(&text, "kinematics");
    assert!(kinematics.contains("    (lengths, j, jd)"), "{kinematics}");
    let gravity = body(&text, "gravity");
    assert!(gravity.contains("    let _ = q;\n    [19.62]"), "{gravity}");
    for forbidden in [
        "powf", "unwrap", "vec!", "Vec<", ".sqrt()", "unsafe", "panic!(",
    ] {
        assert!(!text.contains(forbidden), "{forbidden}");
    }
}

#[test]
fn forward_kinematics_and_the_model_adapters_are_emitted() {
    let text = emit(&toy()).unwrap();
    assert!(text.contains("pub const FK_ITERATIONS: usize = 4;\n"));
    assert!(text.contains(
        "pub fn forward_kinematics(lengths: &[f64; M], initial: &[f64; N]) -> [f64; N] {\n"
    ));
    assert!(text.contains("impl model::RobotModel for Model {\n"));
    assert!(text.contains("        let (_, _, jd) = kinematics(q, qd);\n"));
    assert!(
        text.contains("        model::write_vector(out, &null_space(q))?;\n        Ok(true)\n")
    );

    let mut without = toy();
    without.functions.retain(|f| f.name != "null_space");
    let text = emit(&without).unwrap();
    assert!(text.contains("        model::check(out, \"out\", M)?;\n        Ok(false)\n"));
}

/// `rustfmt --check` on `text` (from stdin): `Err` with rustfmt's diff when it would
/// change the text. rustfmt is part of the toolchain this project needs (CI's `cargo fmt`
/// step); without it the test fails and says so rather than skipping the check.
fn rustfmt_accepts(text: &str) -> Result<(), String> {
    let mut child = Command::new("rustfmt")
        .args(["--edition", "2024", "--check"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| {
            panic!(
                "rustfmt is needed to check the emitted layout (rustup component add rustfmt): {e}"
            )
        });
    child
        .stdin
        .take()
        .expect("piped stdin")
        .write_all(text.as_bytes())
        .expect("rustfmt reads the text");
    let out = child.wait_with_output().expect("rustfmt runs");
    if out.status.success() {
        Ok(())
    } else {
        Err(String::from_utf8_lossy(&out.stdout).into_owned())
    }
}

#[test]
fn emitted_code_is_already_rustfmt_formatted() {
    let mut code = toy();
    // Long results: packed short items, stacked long ones, a tall signature.
    let mut g = Graph::new();
    let xs: Vec<Expr> = (0..40).map(|k| g.var(&format!("x[{k}]"))).collect();
    let sums: Vec<Expr> = xs.windows(2).map(|w| g.add(w[0], w[1])).collect();
    let scaled: Vec<Expr> = xs
        .iter()
        .enumerate()
        .map(|(k, &x)| {
            let c = g.constant(0.1 + k as f64 * 1.234_567_890_123);
            g.mul(x, c)
        })
        .collect();
    let long_name = "a_function_with_a_rather_long_name_to_push_its_signature_past_the_limit";
    code.functions.push(function(
        &g,
        long_name,
        vec![(Param::new("x", Shape::Vector(40), "inputs"), xs.clone())],
        vec![
            (Param::new("sums", Shape::Vector(39), "pairwise sums"), sums),
            (Param::new("big", Shape::Matrix(8, 5), "scaled"), scaled),
        ],
    ));
    let text = emit(&code).unwrap();
    assert!(
        !text.contains("rustfmt::skip"),
        "every layout here is a known one"
    );
    if let Err(diff) = rustfmt_accepts(&text) {
        panic!("rustfmt would change the emitted code:\n{diff}");
    }
    let registry = rust::registry(
        &[
            "paper_config1".into(),
            "a_robot_with_a_long_module_name".into(),
            "b".into(),
        ],
        "9.9.9",
    );
    assert!(
        registry.find("pub use taut_robot_a_robot").unwrap()
            < registry.find("pub use taut_robot_b as b;").unwrap()
    );
    rustfmt_accepts(&registry)
        .unwrap_or_else(|diff| panic!("rustfmt would change lib.rs:\n{diff}"));
    rustfmt_accepts(&rust::registry(&[], "9.9.9"))
        .unwrap_or_else(|diff| panic!("rustfmt would change an empty lib.rs:\n{diff}"));
}

#[test]
fn a_one_row_matrix_too_long_for_a_line_is_left_to_rustfmt_skip() {
    let mut code = toy();
    let mut g = Graph::new();
    let xs: Vec<Expr> = (0..30).map(|k| g.var(&format!("x[{k}]"))).collect();
    let squares: Vec<Expr> = xs.iter().map(|&x| g.mul(x, x)).collect();
    code.functions.push(function(
        &g,
        "row",
        vec![(Param::new("x", Shape::Vector(30), "inputs"), xs)],
        vec![(Param::new("r", Shape::Matrix(1, 30), "squares"), squares)],
    ));
    let text = emit(&code).unwrap();
    assert!(
        text.contains("#[rustfmt::skip]\n#[inline]\npub fn row("),
        "{text}"
    );
}

#[test]
fn a_program_that_disagrees_with_its_signature_is_an_error() {
    let mut code = toy();
    code.functions[0].args[0].shape = Shape::Vector(2);
    let e = emit(&code).unwrap_err();
    assert_eq!(e.item, "cable_lengths");
    assert!(e.message.contains("inputs"), "{e}");

    let mut code = toy();
    code.functions[1].results[0].name = "t7".into();
    assert!(emit(&code).unwrap_err().message.contains("usable name"));

    let mut code = toy();
    code.functions[2].results[0].name = "q".into();
    assert!(emit(&code).unwrap_err().message.contains("used twice"));
}

#[test]
fn a_missing_standard_function_is_an_error() {
    for name in ["gravity", "kinematics", "fk_step"] {
        let mut code = toy();
        code.functions.retain(|f| f.name != name);
        let e = emit(&code).unwrap_err();
        assert_eq!(e.item, name, "{e}");
    }
    let mut code = toy();
    code.constants
        .push(("n".into(), 1.0, "clashes with N".into()));
    assert_eq!(emit(&code).unwrap_err().item, "n");
}

#[test]
fn the_workspace_manifest_gets_exactly_the_robot_profiles_and_keeps_the_rest() {
    use taut_modelgen::emit::workspace_manifest;
    let text = "[workspace]\nmembers = [\"a\"] # the crates\n\n# hand-written\n\
                [profile.dev.package.taut-core]\nopt-level = 3\n\
                [profile.dev.package.taut-robot-gone]\nopt-level = 3\n";
    let modules = ["b_robot".to_string(), "a_robot".to_string()];
    let synced = workspace_manifest(text, &modules).expect("parses");
    assert!(
        synced.starts_with(
            "[workspace]\nmembers = [\"a\"] # the crates\n\n# hand-written\n\
             [profile.dev.package.taut-core]\nopt-level = 3\n"
        ),
        "{synced}"
    );
    assert!(!synced.contains("taut-robot-gone"), "{synced}");
    for profile in ["dev", "test"] {
        let a = synced
            .find(&format!(
                "[profile.{profile}.package.taut-robot-a-robot]\nopt-level = 3"
            ))
            .unwrap_or_else(|| panic!("{synced}"));
        let b = synced
            .find(&format!(
                "[profile.{profile}.package.taut-robot-b-robot]\nopt-level = 3"
            ))
            .unwrap_or_else(|| panic!("{synced}"));
        assert!(a < b, "in name order");
    }
    // In step: unchanged, byte for byte.
    assert_eq!(
        workspace_manifest(&synced, &modules).expect("parses"),
        synced
    );
    // No robots: no robot entries.
    let none = workspace_manifest(&synced, &[]).expect("parses");
    assert!(!none.contains("taut-robot-"), "{none}");
    assert!(workspace_manifest("[workspace", &modules).is_err());
}
