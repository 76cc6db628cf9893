//! Snapshots (insta) of the emitted Rust for `paper-config1` and of every robot's
//! operation counts per function, so that any change, and any growth, shows in review.
//! Update with `cargo insta review` (or `INSTA_UPDATE=always`); CI never writes them.

use std::path::{Path, PathBuf};

use taut_modelgen::emit;

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("modelgen lies inside the workspace")
        .to_path_buf()
}

#[test]
fn paper_config1_rust() {
    let root = workspace_root();
    let robot = emit::generate_robot(&root.join("robots/paper-config1.toml"), &root)
        .unwrap_or_else(|e| panic!("{e}"));
    insta::assert_snapshot!("paper_config1_rs", robot.text);
}

#[test]
fn operation_counts_per_function() {
    let root = workspace_root();
    let generation = emit::generate_workspace(&root).unwrap_or_else(|e| panic!("{e}"));
    let mut table = String::new();
    for robot in &generation.robots {
        for f in &robot.code.functions {
            table.push_str(&format!(
                "{:<14} {:<14} {}\n",
                robot.code.robot,
                f.name,
                emit::rust::ops(f)
            ));
        }
    }
    insta::assert_snapshot!("op_counts", table);
}
