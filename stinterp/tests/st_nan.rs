//! No comparison ever sees a NaN: on NaN and infinite inputs the emitted ST makes zero
//! ordered comparisons (`<`, `<=`, `>`, `>=`) of LREALs with a NaN operand — the
//! comparisons that raise IEEE invalid-operation on a PLC with that exception enabled —
//! and zero equality tests with one either (counted by the interpreter). The finiteness
//! checks, `F_Max`, `F_Min`, `F_Sign` and the inline selects test the bits
//! (`U_LrealBits`), and `F_Max`/`F_Min` compare only two non-NaN values.
//!
//! - `FB_Controller` (every robot): NaN, +∞ and −∞ in each element of every
//!   measurement and reference input, one at a time, between normal cycles: the call
//!   completes (no exception), the status is `InputFault`, and no NaN is compared; NaN or
//!   infinite runtime parameters (gains, limits, period) give `ParamsFault`, no exception
//!   either.
//! - every other block of every robot: NaN in each input element in turn (and all at
//!   once) completes without an exception and compares no NaN; ±∞ may raise the
//!   invalid-operation exception inside the arithmetic (∞ − ∞, 0 · ∞: the blocks take
//!   finite inputs, which `FB_Controller` checks for them), but never in a comparison.

mod support;

use support::{CASES, Caller, Inputs};

/// Poisoned vectors per block.
const TRIALS: usize = 120;

fn check_blocks(module: &str, rust: Vec<(&'static str, Caller)>) {
    let program = support::load(module);
    let mut inputs = Inputs::new(&program, &rust, 0xbad ^ module.len() as u64);
    let mut fbs = program.function_blocks();
    fbs.retain(|f| f != "FB_Controller" && f != "FB_TautTests");
    fbs.sort();
    let mut runs = 0;
    let mut invalid = 0;
    for fb in &fbs {
        let mut instance = program.instance(fb).unwrap();
        for k in 0..=TRIALS {
            let mut x = inputs.draw(fb, CASES[k % CASES.len()]);
            let poison = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][k % 3];
            if k == TRIALS {
                x.iter_mut().for_each(|v| *v = f64::NAN);
            } else {
                let at = (k / 3) % x.len();
                x[at] = poison;
            }
            match instance.call(&program, &x) {
                Ok(_) => {}
                Err(e) if e.rule == stinterp::Rule::InvalidOperation && poison.is_infinite() => {
                    invalid += 1;
                }
                Err(e) => panic!("{module} {fb} on {x:?}: {e}"),
            }
            runs += 1;
            let (ordered, equality, first) = program.nan_comparisons();
            assert_eq!(
                (ordered, equality),
                (0, 0),
                "{module} {fb}: NaN compared ({first:?}) on {x:?}"
            );
        }
    }
    eprintln!(
        "{module}: {runs} poisoned calls of {} blocks, no NaN compared; {invalid} calls with \
         an infinite input stopped at an invalid operation in the arithmetic",
        fbs.len()
    );
    assert!(runs >= fbs.len() * TRIALS);
}

macro_rules! blocks_test {
    ($test:ident, $m:ident) => {
        #[test]
        fn $test() {
            check_blocks(stringify!($m), common_functions!($m));
        }
    };
    ($test:ident, $m:ident, redundancy_one) => {
        #[test]
        fn $test() {
            let mut rust = common_functions!($m);
            rust.extend(redundancy_one_functions!($m));
            check_blocks(stringify!($m), rust);
        }
    };
}

blocks_test!(
    paper_config1_blocks_compare_no_nan,
    paper_config1,
    redundancy_one
);
blocks_test!(
    paper_config2_blocks_compare_no_nan,
    paper_config2,
    redundancy_one
);
blocks_test!(planar_6_blocks_compare_no_nan, planar_6);
blocks_test!(planar_8_blocks_compare_no_nan, planar_8);
blocks_test!(spatial_7_blocks_compare_no_nan, spatial_7, redundancy_one);
blocks_test!(spatial_12_blocks_compare_no_nan, spatial_12);
blocks_test!(spatial_cube8_blocks_compare_no_nan, spatial_cube8);
blocks_test!(suspended_8_blocks_compare_no_nan, suspended_8);

/// `FB_Controller` of `module` (home pose `home`, lengths there `lengths`): every
/// measurement and reference element poisoned in turn.
fn check_controller(module: &str, home: &[f64], lengths: &[f64]) {
    let program = support::load(module);
    let mut fb = program.instance("FB_Controller").unwrap();
    let (n, m) = (home.len(), lengths.len());
    let nominal: Vec<(&str, Vec<f64>)> = vec![
        ("aLengths", lengths.to_vec()),
        ("aCableRates", vec![0.0; m]),
        ("aForcesMeas", vec![40.0; m]),
        ("aPoseRef", home.to_vec()),
        ("aVelRef", vec![0.0; n]),
        ("aAccRef", vec![0.0; n]),
        ("aJerkRef", vec![0.0; n]),
    ];
    let set_all = |fb: &mut stinterp::Instance, values: &[(&str, Vec<f64>)]| {
        for (name, v) in values {
            fb.set(&program, name, v).unwrap();
        }
    };
    let status = |fb: &stinterp::Instance| fb.get(&program, "eStatus").unwrap()[0];
    let mut poisoned = 0;
    for law in [0.0, 1.0, 2.0] {
        fb.set(&program, "nLaw", &[law]).unwrap();
        for (input, values) in &nominal {
            for k in 0..values.len() {
                for poison in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    // A normal cycle, then the poisoned one.
                    set_all(&mut fb, &nominal);
                    fb.run(&program).unwrap_or_else(|e| panic!("{module}: {e}"));
                    assert!(status(&fb) < 3.0, "{module}: a normal cycle faulted");
                    let mut bad = values.clone();
                    bad[k] = poison;
                    fb.set(&program, input, &bad).unwrap();
                    fb.run(&program)
                        .unwrap_or_else(|e| panic!("{module} {input}[{k}] = {poison}: {e}"));
                    assert_eq!(status(&fb), 3.0, "{module} {input}[{k}] = {poison}");
                    let (ordered, equality, first) = program.nan_comparisons();
                    assert_eq!(
                        (ordered, equality),
                        (0, 0),
                        "{module} {input}[{k}] = {poison}: NaN compared ({first:?})"
                    );
                    poisoned += 1;
                }
            }
        }
    }
    // NaN and infinite parameters (gains, limits, period): a ParamsFault and a hold (as the
    // Rust `Params::validate` in the step), tested before any arithmetic: never an
    // exception or a NaN comparison, on the first call (before the reset at home) and
    // after normal cycles. `fObserverMeasured` is a flag (any value: the Rust has an
    // enum), not a range.
    for (name, len) in program.interface("FB_Controller", false).unwrap() {
        if nominal.iter().any(|(n, _)| *n == name) || name == "nLaw" {
            continue;
        }
        for poison in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for warm in [false, true] {
                let mut fresh = program.instance("FB_Controller").unwrap();
                set_all(&mut fresh, &nominal);
                if warm {
                    fresh.run(&program).unwrap();
                    assert!(status(&fresh) < 3.0, "{module}: a normal cycle faulted");
                }
                fresh.set(&program, &name, &vec![poison; len]).unwrap();
                fresh
                    .run(&program)
                    .unwrap_or_else(|e| panic!("{module} {name} = {poison}: {e}"));
                let (ordered, equality, first) = program.nan_comparisons();
                assert_eq!(
                    (ordered, equality),
                    (0, 0),
                    "{module} {name} = {poison}: NaN compared ({first:?})"
                );
                if name != "fObserverMeasured" {
                    assert_eq!(
                        status(&fresh),
                        5.0,
                        "{module} {name} = {poison}: ParamsFault"
                    );
                }
                poisoned += 1;
            }
        }
    }
    eprintln!("{module}: {poisoned} poisoned FB_Controller calls, no NaN compared");
}

/// Every robot of the compiled registry (the closed-form and the active-set
/// redistribution alike), on the cores available.
#[test]
fn every_controller_compares_no_nan_on_nan_or_infinite_inputs() {
    let robots = taut_generated::ROBOTS;
    assert!(robots.len() >= 8, "{robots:?}");
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let next = std::sync::atomic::AtomicUsize::new(0);
    std::thread::scope(|scope| {
        for _ in 0..threads.min(robots.len()) {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(&name) = robots.get(k) else { break };
                    let model = taut_generated::by_name(name).expect("in the registry");
                    let module = name.replace('-', "_");
                    let home = support::load(&module)
                        .global("GVL_Robot", "aHome")
                        .expect("GVL_Robot.aHome");
                    let mut lengths = vec![0.0; model.m()];
                    model
                        .cable_lengths(&home, &mut lengths)
                        .expect("dimensions");
                    check_controller(&module, &home, &lengths);
                }
            });
        }
    });
}

/// The counter itself counts: a hand-made block comparing a NaN is caught.
#[test]
fn the_interpreter_counts_ordered_comparisons_of_a_nan() {
    let mut s = stinterp::Sources::strict();
    s.add_pou(
        "FB_Test",
        "FUNCTION_BLOCK FB_Test
VAR_INPUT
    fX : LREAL;
END_VAR
VAR_OUTPUT
    bBig : BOOL;
    bSame : BOOL;
END_VAR",
        "bBig := ABS(fX) <= 1.0E308;\nbSame := fX = fX;",
    )
    .unwrap();
    let p = s.check().unwrap();
    let mut fb = p.instance("FB_Test").unwrap();
    fb.call(&p, &[1.0]).unwrap();
    assert_eq!(p.nan_comparisons().0, 0);
    fb.call(&p, &[f64::NAN]).unwrap();
    let (ordered, equality, first) = p.nan_comparisons();
    assert_eq!((ordered, equality), (1, 1), "{first:?}");
}
