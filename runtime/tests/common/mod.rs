//! Shared helpers of the runtime tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use taut_model::Robot;

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A robot of `robots/`.
pub fn robot(name: &str) -> Robot {
    taut_model::load(&root().join(format!("robots/{name}.toml"))).expect("robot loads")
}

/// A scenario file of `scenarios/`.
pub fn scenario_path(name: &str) -> PathBuf {
    root().join(format!("scenarios/{name}.toml"))
}
