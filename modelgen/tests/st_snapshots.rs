//! Insta snapshots of the Structured Text of `paper-config1` (every native TwinCAT file,
//! in file-name order) and of `spatial-cube8`'s active-set blocks, so that any change to
//! the ST shows in review. Update with
//! `cargo insta review` (or `INSTA_UPDATE=always`); CI never writes it.

use std::path::{Path, PathBuf};

use taut_modelgen::emit;

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("modelgen lies inside the workspace")
        .to_path_buf()
}

#[test]
fn paper_config1_structured_text() {
    let root = workspace_root();
    let robot = emit::generate_robot(&root.join("robots/paper-config1.toml"), &root)
        .unwrap_or_else(|e| panic!("{e}"));
    let mut files = robot.st.clone();
    files.retain(|(name, _)| {
        name.ends_with(".TcPOU") || name.ends_with(".TcGVL") || name.ends_with(".TcDUT")
    });
    files.sort();
    let mut text = String::new();
    for (name, content) in &files {
        text.push_str(&format!("==== {name}\n{content}"));
    }
    insta::assert_snapshot!("paper_config1_st", text);
}

/// The redundancy-2 robot's active-set `FB_Redistribute`, its `FB_Controller`, the
/// helpers only the active set uses and its GVL (the straight-line blocks are printed by
/// the same code as `paper-config1`'s above).
#[test]
fn spatial_cube8_active_set_structured_text() {
    let root = workspace_root();
    let robot = emit::generate_robot(&root.join("robots/spatial-cube8.toml"), &root)
        .unwrap_or_else(|e| panic!("{e}"));
    let mut files = robot.st.clone();
    let wanted = [
        "FB_Controller.TcPOU",
        "FB_Redistribute.TcPOU",
        "F_Clamp.TcPOU",
        "F_PositivePart.TcPOU",
        "GVL_Robot.TcGVL",
    ];
    files.retain(|(name, _)| wanted.contains(&name.as_str()));
    files.sort();
    assert_eq!(files.len(), wanted.len(), "spatial-cube8's ST lacks a file");
    let mut text = String::new();
    for (name, content) in &files {
        text.push_str(&format!("==== {name}\n{content}"));
    }
    insta::assert_snapshot!("spatial_cube8_active_set_st", text);
}
