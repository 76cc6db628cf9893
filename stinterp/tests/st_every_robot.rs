//! Every robot in `robots/` (the folder is listed: a new description is checked without
//! editing any test) has its Structured Text in `generated/st/<module>/`, and every
//! function block of it equals, bit for bit, the function the generator derives from the
//! description (run as a `taut_interp` tape: the compiled Rust's bits, tested in
//! tests/interpreted_controller.rs), on random inputs. The hand-written, compiled-Rust
//! comparisons (st_equals_rust.rs, st_controller.rs) go deeper on the robots they list;
//! this is the net under every other one.

use std::path::PathBuf;

use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

/// Input vectors per block and robot.
const VECTORS: usize = 150;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

#[test]
fn every_robot_in_robots_has_st_equal_to_its_derived_functions() {
    let mut files: Vec<PathBuf> = std::fs::read_dir(root().join("robots"))
        .expect("robots/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 8, "{files:?}");
    let mut rng = SmallRng::seed_from_u64(0x57_e7e7);
    for file in files {
        let robot = taut_model::load(&file).unwrap_or_else(|e| panic!("{e}"));
        let code = taut_modelgen::derive::robot_code(&robot, "")
            .unwrap_or_else(|e| panic!("{}: {e}", robot.name));
        let dir = root().join("generated/st").join(&code.module);
        assert!(
            dir.is_dir(),
            "{}: no generated/st/{} (run taut-gen --all)",
            robot.name,
            code.module
        );
        let program = stinterp::load_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", robot.name));
        let home = robot.home_coordinates();
        let mut blocks = 0;
        for f in &code.functions {
            let fb = taut_modelgen::emit::st::fb_name(&f.name);
            let Ok(mut instance) = program.instance(&fb) else {
                panic!("{}: no {fb} in generated/st/{}", robot.name, code.module);
            };
            let tape = taut_modelgen::interpreted::to_tape(f)
                .unwrap_or_else(|e| panic!("{}: {e}", robot.name));
            let (mut values, mut want) = (Vec::new(), vec![0.0; tape.outputs()]);
            for v in 0..VECTORS {
                // Poses near home for `q`, modest values for everything else (every
                // division and root of the emitted code is guarded: any finite input is
                // valid); exact home for the first vector.
                let mut x = Vec::with_capacity(tape.inputs());
                for arg in &f.args {
                    // (`q` has n scalars, one per home coordinate.)
                    for home_k in home.iter().cycle().take(arg.shape.len()) {
                        let value = match arg.name.as_str() {
                            "q" if v == 0 => *home_k,
                            "q" => home_k + rng.random_range(-0.03..0.03),
                            "lengths" => rng.random_range(0.3..1.5),
                            "u_min" => rng.random_range(0.0..20.0),
                            "u_max" => rng.random_range(80.0..150.0),
                            _ => rng.random_range(-2.0..2.0),
                        };
                        x.push(value);
                    }
                }
                tape.eval(&x, &mut values, &mut want);
                let have = instance
                    .call(&program, &x)
                    .unwrap_or_else(|e| panic!("{} {fb}: {e}", robot.name));
                assert_eq!(have.len(), want.len(), "{} {fb}: output sizes", robot.name);
                for (i, (h, w)) in have.iter().zip(&want).enumerate() {
                    assert!(
                        same(*h, *w),
                        "{} {fb}, vector {v}, output {i}: ST {h:e}, derived {w:e}",
                        robot.name
                    );
                }
            }
            blocks += 1;
        }
        eprintln!(
            "{}: {blocks} blocks × {VECTORS} vectors bit-identical",
            robot.name
        );
        assert!(blocks >= 10, "{}: {blocks} blocks", robot.name);
    }
}
