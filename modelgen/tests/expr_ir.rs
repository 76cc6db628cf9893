//! The straight-line IR: CSE, peephole rules, op counts, determinism, errors, dead code.

use taut_modelgen::expr::linalg::{norm, vconst, vdiv, vsub};
use taut_modelgen::expr::{Expr, Graph};
use taut_modelgen::ir::{Instr, IrError, OpCount, Program, ScheduleOptions, Slot};

fn xy() -> (Graph, Expr, Expr) {
    let mut g = Graph::new();
    let x = g.var("x");
    let y = g.var("y");
    (g, x, y)
}

#[test]
fn an_expression_used_twice_is_computed_once() {
    let (mut g, x, y) = xy();
    let s = g.add(x, y);
    let sin = g.sin(s);
    let a = g.mul(sin, x);
    let b = g.add(sin, y);
    let p = Program::schedule(&g, &[x, y], &[("a", a), ("b", b), ("again", a)]).unwrap();
    let c = p.op_count();
    assert_eq!((c.sin, c.add, c.mul, c.total()), (1, 2, 1, 4));
    assert_eq!(
        p.outputs[0].1, p.outputs[2].1,
        "the same expression shares one slot"
    );
    assert_eq!(
        p.eval(&[0.5, 1.5]),
        vec![2f64.sin() * 0.5, 2f64.sin() + 1.5, 2f64.sin() * 0.5]
    );
}

#[test]
fn op_count_of_a_unit_vector_shares_one_reciprocal() {
    // l = a − p, r = l / |l| for a 3-vector: 3 sub, 3 mul (squares), 2 add, 1 sqrt,
    // 1 div (1/|l|) and 3 mul.
    let mut g = Graph::new();
    let p = [g.var("x"), g.var("y"), g.var("z")];
    let a = vconst(&mut g, [1.0, 2.0, 3.0]);
    let l = vsub(&mut g, a, p);
    let n = norm(&mut g, l);
    let r = vdiv(&mut g, l, n);
    let outs = [("r0", r[0]), ("r1", r[1]), ("r2", r[2]), ("len", n)];
    let prog = Program::schedule(&g, &p, &outs).unwrap();
    let c = prog.op_count();
    assert_eq!(
        c,
        OpCount {
            sub: 3,
            mul: 6,
            add: 2,
            sqrt: 1,
            div: 1,
            ..OpCount::default()
        },
        "{prog}"
    );
    assert_eq!(c.total(), 13);
    let twice = c + c;
    assert_eq!((twice.total(), twice.mul), (26, 12));
    assert_eq!(c.to_string(), "13 ops (add 2, sub 3, mul 6, div 1, sqrt 1)");
    let exact = Program::schedule_with(&g, &p, &outs, ScheduleOptions::EXACT).unwrap();
    assert_eq!(
        exact.op_count().div,
        3,
        "without sharing: one division per component"
    );
    let v = prog.eval(&[0.0, 0.0, 0.0]);
    let len = 14f64.sqrt();
    for (k, want) in [1.0 / len, 2.0 / len, 3.0 / len, len].iter().enumerate() {
        assert!((v[k] - want).abs() < 1e-15);
    }
}

#[test]
fn integer_powers_are_lowered_by_repeated_squaring() {
    let (mut g, x, _) = xy();
    let x2 = g.powi(x, 2);
    let x5 = g.powi(x, 5);
    let x8 = g.powi(x, 8);
    let p = Program::schedule(&g, &[x], &[("x2", x2), ("x5", x5), ("x8", x8)]).unwrap();
    // x², x⁴, x⁴·x, x⁸: the squares are shared.
    assert_eq!(p.op_count().mul, 4, "{p}");
    assert_eq!(p.op_count().total(), 4);
    assert_eq!(p.eval(&[2.0]), vec![4.0, 32.0, 256.0]);
    assert!(matches!(p.instrs[1], Instr::Mul(a, b) if a == b), "x·x");
}

#[test]
fn subtraction_is_one_instruction_and_times_minus_one_is_a_negation() {
    let (mut g, x, y) = xy();
    let d = g.sub(x, y);
    let m1 = g.constant(-1.0);
    let n = g.mul(y, m1);
    let p = Program::schedule(&g, &[x, y], &[("d", d), ("n", n)]).unwrap();
    let c = p.op_count();
    assert_eq!(
        (c.sub, c.neg, c.add, c.mul, c.total()),
        (1, 1, 0, 0, 2),
        "{p}"
    );
    assert_eq!(p.eval(&[5.0, 2.0]), vec![3.0, -2.0]);
}

#[test]
fn a_times_a_reciprocal_becomes_a_division() {
    let (mut g, x, y) = xy();
    let one = g.one();
    let r = g.div(one, y);
    let q = g.mul(x, r);
    let p = Program::schedule(&g, &[x, y], &[("q", q)]).unwrap();
    assert_eq!(p.instrs.len(), 3, "{p}");
    assert!(matches!(p.instrs[2], Instr::Div(Slot(0), Slot(1))));
    assert_eq!(p.op_count().total(), 1);
    let exact = Program::schedule_with(&g, &[x, y], &[("q", q)], ScheduleOptions::EXACT).unwrap();
    assert_eq!((exact.op_count().div, exact.op_count().mul), (1, 1));
}

#[test]
fn min_max_select_sign_and_abs_are_carried_by_the_ir() {
    let (mut g, x, y) = xy();
    let lo = g.constant(-1.0);
    let hi = g.constant(2.0);
    let m = g.max(x, lo);
    let clamp = g.min(m, hi);
    let s = g.sign(y);
    let a = g.abs(y);
    let sel = g.select(y, x, a);
    let outs = [("clamp", clamp), ("sign", s), ("sel", sel)];
    let p = Program::schedule(&g, &[x, y], &outs).unwrap();
    let c = p.op_count();
    assert_eq!((c.min, c.max, c.sign, c.abs, c.select), (1, 1, 1, 1, 1));
    assert_eq!(p.eval(&[5.0, -3.0]), vec![2.0, -1.0, 3.0]);
    assert_eq!(p.eval(&[-5.0, 0.5]), vec![-1.0, 1.0, -5.0]);
    assert!(
        p.eval(&[0.5, f64::NAN])[2].is_nan(),
        "select(NaN) takes |NaN|"
    );
}

#[test]
fn instructions_are_in_depth_first_post_order_from_the_outputs() {
    let (mut g, x, y) = xy();
    let sy = g.sin(y);
    let cx = g.cos(x);
    let s = g.add(cx, sy);
    let p = Program::schedule(&g, &[x, y], &[("first", sy), ("second", s)]).unwrap();
    let want = vec![
        Instr::Input(1),
        Instr::Sin(Slot(0)),
        Instr::Input(0),
        Instr::Cos(Slot(2)),
        Instr::Add(Slot(1), Slot(3)),
    ];
    assert_eq!(p.instrs, want, "{p}");
    assert_eq!(
        p.outputs,
        vec![
            ("first".to_owned(), Slot(1)),
            ("second".to_owned(), Slot(4))
        ]
    );
}

fn workload(g: &mut Graph) -> Program {
    let p = [g.var("x"), g.var("y"), g.var("z")];
    let mut outs = Vec::new();
    for i in 0..4 {
        let a = vconst(g, [f64::from(i), 1.0 - f64::from(i), 2.0]);
        let l = vsub(g, a, p);
        let n = norm(g, l);
        let r = vdiv(g, l, n);
        for (k, &e) in r.iter().enumerate() {
            let d = g.diff(e, p[k]);
            outs.push((format!("r{i}{k}"), e));
            outs.push((format!("dr{i}{k}"), d));
        }
    }
    Program::schedule(g, &p, &outs).unwrap()
}

#[test]
fn scheduling_the_same_construction_twice_gives_identical_programs() {
    let a = workload(&mut Graph::new());
    let b = workload(&mut Graph::new());
    assert_eq!(a, b);
    assert_eq!(a.to_string(), b.to_string());
    // And rescheduling from the same graph too.
    let mut g = Graph::new();
    let c = workload(&mut g);
    assert_eq!(c, workload(&mut g));
}

#[test]
fn scheduled_programs_are_free_of_dead_code() {
    let p = workload(&mut Graph::new());
    assert_eq!(p.validate(), Ok(()));
    assert_eq!(p.dead_code_eliminated(), p);
}

#[test]
fn dead_code_elimination_removes_unused_slots_of_a_hand_built_program() {
    let p = Program {
        inputs: vec!["x".into()],
        instrs: vec![
            Instr::Input(0),
            Instr::Const(2.0),
            Instr::Sin(Slot(0)),
            Instr::Mul(Slot(0), Slot(1)),
        ],
        outputs: vec![("y".into(), Slot(3))],
    };
    assert_eq!(p.validate(), Err(IrError::UnusedSlot { slot: 2 }));
    let q = p.dead_code_eliminated();
    assert_eq!(
        q.instrs,
        vec![
            Instr::Input(0),
            Instr::Const(2.0),
            Instr::Mul(Slot(0), Slot(1))
        ]
    );
    assert_eq!(q.outputs, vec![("y".to_owned(), Slot(2))]);
    assert_eq!(q.validate(), Ok(()));
    assert_eq!(q.eval(&[3.0]), p.eval(&[3.0]));
}

#[test]
fn invalid_programs_are_rejected_by_validate_and_evaluate_without_panicking() {
    let p = Program {
        inputs: vec![],
        instrs: vec![Instr::Input(0), Instr::Neg(Slot(5))],
        outputs: vec![("y".into(), Slot(1)), ("z".into(), Slot(9))],
    };
    assert_eq!(p.validate(), Err(IrError::InputOutOfRange { instr: 0 }));
    let v = p.eval(&[]);
    assert!(v.iter().all(|x| x.is_nan()));
}

#[test]
fn scheduling_errors_name_the_problem() {
    let (mut g, x, y) = xy();
    let s = g.add(x, y);
    assert_eq!(
        Program::schedule(&g, &[x], &[("s", s)]),
        Err(IrError::UnboundVariable("y".into()))
    );
    assert_eq!(
        Program::schedule(&g, &[x, s], &[("s", s)]),
        Err(IrError::NotAVariable { index: 1 })
    );
    assert_eq!(
        Program::schedule(&g, &[x, x], &[("s", x)]),
        Err(IrError::DuplicateInput("x".into()))
    );
    assert_eq!(
        Program::schedule(&g, &[x, y], &[("s", s), ("s", x)]),
        Err(IrError::DuplicateOutput("s".into()))
    );
}

#[test]
fn unused_inputs_stay_in_the_signature_and_constant_outputs_work() {
    let (mut g, x, y) = xy();
    let c = g.constant(4.5);
    let p = Program::schedule(&g, &[x, y], &[("c", c), ("y", y)]).unwrap();
    assert_eq!(p.inputs, vec!["x".to_owned(), "y".to_owned()]);
    assert_eq!(p.instrs, vec![Instr::Const(4.5), Instr::Input(1)]);
    assert_eq!(p.op_count().total(), 0);
    assert_eq!(p.eval(&[1.0, 2.0]), vec![4.5, 2.0]);
}
