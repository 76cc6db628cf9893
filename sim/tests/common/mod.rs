//! Shared helpers of the runtime tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use taut_model::Robot;

/// Installs the generated registry's compiled controllers, as the `taut` binary does (the
/// runtime itself does not depend on generated code). Every helper here calls it first, so
/// a test that finds its files through them runs what the binary runs.
pub fn install_compiled() {
    taut_runtime::controllers::set_compiled(taut_runtime::controllers::Compiled {
        source_hash: taut_generated::source_hash,
        controller: taut_generated::controller,
    });
}

/// The workspace root.
pub fn root() -> PathBuf {
    install_compiled();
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
