//! The `taut` binary: the command line (`taut-cli`) with this build's compiled controllers
//! (`taut-generated`, one crate per robot in `robots/`).
//!
//! Kept to one function on purpose: an edit of one robot rebuilds that robot's crate, the
//! registry and this file, then links (BENCHMARKS.md, "edit → compiled controller").

use std::process::ExitCode;

fn main() -> ExitCode {
    taut_runtime::controllers::set_compiled(taut_runtime::controllers::Compiled {
        source_hash: taut_generated::source_hash,
        controller: taut_generated::controller,
    });
    taut_cli::main()
}
