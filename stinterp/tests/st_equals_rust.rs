//! For every robot, every function block of the emitted ST (executed by stinterp from
//! the checked-in `generated/st/<module>/` text) gives bit-identical results
//! (`f64::to_bits`) to the generated Rust function on the same input vectors: ≥ 10⁴ per
//! robot — random poses near home at rest and moving, wide and near-singular poses,
//! exactly home, tensions at the limits, infeasible and huge wrenches for
//! `FB_Redistribute`. No tolerance is needed anywhere: SIN, COS, EXP, LN and SQRT are
//! libm's on both sides (the Rust's fused `sin_cos` is bit-identical to SIN and COS).
//! The active-set `FB_Redistribute` of robots of redundancy ≥ 2 keeps a warm start
//! between calls, so it is compared with taut-core's solver in sequences of problems
//! (st_redistribute.rs), and in closed loop with `FB_Controller` (st_controller.rs).

mod support;

use support::{CASES, Caller, Inputs, same, ulps};

/// Input vectors per function block and robot.
const VECTORS: usize = 3_000;

/// `stateful`: the blocks compared elsewhere because they keep state between calls (the
/// active-set `FB_Redistribute` of r ≥ 2 and its warm start: st_redistribute.rs).
fn check_robot(module: &str, rust: Vec<(&'static str, Caller)>, stateful: &[&str]) {
    let program = support::load(module);
    let mut inputs = Inputs::new(&program, &rust, 0x5eed ^ module.len() as u64);
    // Every block but the controller (tested in lockstep in st_controller.rs), the TcUnit
    // suite and the stateful blocks.
    let mut fbs = program.function_blocks();
    for f in stateful {
        assert!(fbs.iter().any(|b| b == f), "{module}: no {f}");
    }
    fbs.retain(|f| f != "FB_Controller" && f != "FB_TautTests" && !stateful.contains(&f.as_str()));
    fbs.sort();
    assert_eq!(
        fbs.len(),
        rust.len(),
        "{module}: the ST has {fbs:?}, the test calls {:?}",
        rust.iter().map(|r| r.0).collect::<Vec<_>>()
    );
    let mut total = 0;
    let mut report = Vec::new();
    // Redistribution statuses seen (0 solved, 1 infeasible, 2 degenerate): the
    // infeasible fallback must be among the vectors compared.
    let mut statuses = [0usize; 3];
    for fb in &fbs {
        let call = inputs.rust(fb);
        let mut instance = program.instance(fb).unwrap_or_else(|e| panic!("{e}"));
        let mut mismatches = 0;
        let mut worst = 0u64;
        let mut first = None;
        for k in 0..VECTORS {
            let case = CASES[k % CASES.len()];
            let x = inputs.draw(fb, case);
            let want = call(&x);
            let have = instance
                .call(&program, &x)
                .unwrap_or_else(|e| panic!("{module} {fb} {case:?} input {x:?}: {e}"));
            assert_eq!(have.len(), want.len(), "{module} {fb}: output sizes");
            if fb == "FB_Redistribute" {
                statuses[(want[want.len() - 1] as usize).min(2)] += 1;
            }
            for (i, (h, w)) in have.iter().zip(&want).enumerate() {
                if !same(*h, *w) {
                    mismatches += 1;
                    worst = worst.max(ulps(*h, *w));
                    first.get_or_insert((case, i, *h, *w));
                }
            }
            total += 1;
        }
        if mismatches > 0 {
            report.push(format!(
                "{module} {fb}: {mismatches} outputs differ (worst {worst} ulp), first {first:?}"
            ));
        }
    }
    assert!(total >= 10_000, "{module}: only {total} vectors");
    if fbs.iter().any(|f| f == "FB_Redistribute") {
        assert!(
            statuses[0] > 0 && statuses[1] > 0,
            "{module}: redistribution statuses {statuses:?} (solved, infeasible, degenerate)"
        );
        eprintln!(
            "{module}: FB_Redistribute statuses (solved, infeasible, degenerate) {statuses:?}"
        );
    }
    assert!(report.is_empty(), "{}", report.join("\n"));
}

macro_rules! robot_test {
    ($test:ident, $m:ident) => {
        #[test]
        fn $test() {
            check_robot(stringify!($m), common_functions!($m), &["FB_Redistribute"]);
        }
    };
    ($test:ident, $m:ident, redundancy_one) => {
        #[test]
        fn $test() {
            let mut rust = common_functions!($m);
            rust.extend(redundancy_one_functions!($m));
            check_robot(stringify!($m), rust, &[]);
        }
    };
}

robot_test!(
    paper_config1_st_equals_rust_bit_for_bit,
    paper_config1,
    redundancy_one
);
robot_test!(
    paper_config2_st_equals_rust_bit_for_bit,
    paper_config2,
    redundancy_one
);
robot_test!(planar_6_st_equals_rust_bit_for_bit, planar_6);
robot_test!(planar_8_st_equals_rust_bit_for_bit, planar_8);
robot_test!(
    spatial_7_st_equals_rust_bit_for_bit,
    spatial_7,
    redundancy_one
);
robot_test!(spatial_12_st_equals_rust_bit_for_bit, spatial_12);
robot_test!(spatial_cube8_st_equals_rust_bit_for_bit, spatial_cube8);
robot_test!(suspended_8_st_equals_rust_bit_for_bit, suspended_8);
