//! `taut-gen`: generates the Rust code of robot descriptions: one crate per robot under
//! `generated/robots/<module>/` and the `taut-generated` registry over them.
//!
//! ```text
//! taut-gen --all                        every robots/*.toml → generated/ (removes stale crates)
//! taut-gen robots/a.toml … [--out DIR]  those robots → DIR/robots/<module>/, then the
//!                                       registry DIR/{Cargo.toml,src/lib.rs} over DIR/robots
//! ```
//!
//! Both keep the workspace manifest's per-robot optimisation profiles in step
//! (`emit::workspace_manifest`) when they write into the workspace's own `generated/`, and
//! write only files whose content changes, so an edit of one description rebuilds one
//! robot's crate.
//!
//! Both also write each robot's Structured Text for TwinCAT into `st/<module>/`.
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

    /// Regenerate every robots/*.toml of the workspace into generated/, removing the
    /// crates of robots that no longer exist.
    #[arg(long)]
    all: bool,

    /// The generated folder to write into [default: <workspace>/generated].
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
        let out = emit::generated_dir(&root);
        let generation = emit::generate_workspace(&root)?;
        let stale = emit::stale_files(&out, &generation.files)?
            .into_iter()
            .map(|p| (p, out.clone()));
        let st = emit::generated_st(&root);
        let stale_st = emit::stale_st_files(&st, &generation.st_files)?
            .into_iter()
            .map(|p| (p, st.clone()));
        for (path, stop) in stale.chain(stale_st) {
            let name = emit::source_name(&path, &root);
            // Folders left empty (a robot that was removed) go too.
            emit::remove_file_and_empty_parents(&path, &stop)?;
            println!("removed {name}");
        }
        for (path, content) in generation.files.iter().chain(&generation.st_files) {
            emit::write_if_changed(path, content)?;
        }
        for robot in &generation.robots {
            report(
                robot,
                &emit::robot_crate_dir(&out, &robot.code.module),
                &root,
            );
        }
        return Ok(());
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| emit::generated_dir(&root));
    let generation = emit::generate_into(&args.robots, &root, &out)?;
    for (path, content) in generation.files.iter().chain(&generation.st_files) {
        emit::write_if_changed(path, content)?;
    }
    for robot in &generation.robots {
        report(
            robot,
            &emit::robot_crate_dir(&out, &robot.code.module),
            &root,
        );
    }
    // The registry over every robot crate now in `out`, and (in the workspace's own
    // generated folder) the workspace manifest's robot profiles.
    let modules = emit::modules_in(&out)?;
    for (path, content) in emit::registry_files(&out, &modules) {
        emit::write_if_changed(&path, &content)?;
    }
    if out == emit::generated_dir(&root) {
        let manifest = root.join("Cargo.toml");
        if let Ok(text) = std::fs::read_to_string(&manifest) {
            let synced =
                emit::workspace_manifest(&text, &modules).map_err(|error| Error::Manifest {
                    path: manifest.clone(),
                    error,
                })?;
            emit::write_if_changed(&manifest, &synced)?;
        }
    }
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
