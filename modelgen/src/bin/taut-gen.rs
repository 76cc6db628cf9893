//! `taut-gen`: generates the Rust code of robot descriptions into the `taut-generated`
//! crate.
//!
//! ```text
//! taut-gen --all                        every robots/*.toml → generated/ (removes stale modules)
//! taut-gen robots/a.toml … [--out DIR]  those robots → DIR/src/<module>.rs, then DIR/src/lib.rs
//! ```
//!
//! Both also write each robot's Structured Text for TwinCAT into `st/<module>/` beside `src/`.
//!
//! A description error prints `file:line:col: field: message` and exits with status 2;
//! any other failure exits with 1.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Parser;
use taut_modelgen::emit::{self, Error, GeneratedRobot};

/// Generate specialised Rust code for cable robot descriptions.
#[derive(Parser, Debug)]
#[command(name = "taut-gen", version)]
struct Args {
    /// Robot descriptions (TOML) to generate.
    #[arg(required_unless_present = "all", conflicts_with = "all")]
    robots: Vec<PathBuf>,

    /// Regenerate every robots/*.toml of the workspace into generated/, removing modules
    /// of robots that no longer exist.
    #[arg(long)]
    all: bool,

    /// The generated crate to write into [default: <workspace>/generated].
    #[arg(long, value_name = "DIR", conflicts_with = "all")]
    out: Option<PathBuf>,

    /// The workspace root that header paths are relative to [default: the nearest folder
    /// above the current one whose Cargo.toml has a [workspace]].
    #[arg(long, value_name = "DIR")]
    root: Option<PathBuf>,
}

fn report(robot: &GeneratedRobot, file: &Path, root: &Path) {
    println!(
        "{} ({} ms) -> {}",
        emit::op_summary(&robot.code),
        robot.elapsed.as_millis(),
        emit::source_name(file, root)
    );
}

fn run(args: &Args) -> Result<(), Error> {
    let cwd = std::env::current_dir().map_err(|error| Error::Io {
        path: PathBuf::from("."),
        error,
    })?;
    let root = args
        .root
        .clone()
        .or_else(|| emit::find_workspace_root(&cwd))
        .unwrap_or_else(|| cwd.clone());
    if args.all {
        let src = emit::generated_src(&root);
        let generation = emit::generate_workspace(&root)?;
        for path in emit::stale_files(&src, &generation.files)? {
            let name = emit::source_name(&path, &root);
            std::fs::remove_file(&path).map_err(|error| Error::Io {
                path: path.clone(),
                error,
            })?;
            println!("removed {name}");
        }
        let st = emit::generated_st(&root);
        for path in emit::stale_st_files(&st, &generation.st_files)? {
            let name = emit::source_name(&path, &root);
            std::fs::remove_file(&path).map_err(|error| Error::Io {
                path: path.clone(),
                error,
            })?;
            println!("removed {name}");
            if let Some(dir) = path.parent() {
                // Only succeeds when the folder is now empty (a robot that was removed).
                let _ = std::fs::remove_dir(dir);
            }
        }
        for (path, content) in generation.files.iter().chain(&generation.st_files) {
            emit::write_if_changed(path, content)?;
        }
        for robot in &generation.robots {
            report(robot, &src.join(format!("{}.rs", robot.code.module)), &root);
        }
        return Ok(());
    }
    let out = args.out.clone().unwrap_or_else(|| root.join("generated"));
    let src = out.join("src");
    let generation = emit::generate_into(&args.robots, &root, &src)?;
    for (path, content) in generation.files.iter().chain(&generation.st_files) {
        emit::write_if_changed(path, content)?;
    }
    for robot in &generation.robots {
        report(robot, &src.join(format!("{}.rs", robot.code.module)), &root);
    }
    let registry = emit::rust::registry(&emit::modules_in(&src)?, emit::VERSION);
    emit::write_if_changed(&src.join("lib.rs"), &registry)?;
    Ok(())
}

fn main() -> ExitCode {
    let args = Args::parse();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e @ Error::Description(_)) => {
            eprintln!("{e}");
            ExitCode::from(2)
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
