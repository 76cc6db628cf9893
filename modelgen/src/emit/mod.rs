//! From descriptions to the files of `generated/`: load, derive ([`crate::derive`]), print
//! ([`rust`]), and lay the results out as the generated crate's sources.
//!
//! [`generate_all`] produces, in memory, every file that `taut-gen --all` writes for a
//! workspace: `generated/src/<module>.rs` per `robots/*.toml` and the registry
//! `generated/src/lib.rs`. The `taut-gen` binary writes them; the staleness test compares
//! them with the checked-in copies (as rust-analyzer's `ensure_file_contents` does).
//! Nothing in the output depends on the time, the machine or absolute paths, so generating
//! twice gives the same bytes.
//!
//! Each robot is also printed as Structured Text for TwinCAT ([`st`]) into
//! `generated/st/<module>/` ([`Generation::st_files`]); `taut-gen --all` writes those too.

pub mod rust;
pub mod st;

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Component, Path, PathBuf};
use std::time::{Duration, Instant};

use taut_model::DescriptionError;

use crate::codegen::RobotCode;
use crate::ir::IrError;

/// The generator version written into every file header.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// Why generation failed.
#[derive(Debug)]
pub enum Error {
    /// A description is invalid (displays as `file:line:col: field: message`).
    Description(DescriptionError),
    /// Derivation could not schedule a program.
    Derive {
        /// The robot.
        robot: String,
        /// What went wrong.
        error: IrError,
    },
    /// The derived code cannot be printed.
    Emit(rust::EmitError),
    /// The derived code cannot be printed as Structured Text.
    EmitSt(st::StError),
    /// Two descriptions map to the same module name.
    DuplicateModule(String),
    /// A file or folder could not be read or written.
    Io {
        /// The path.
        path: PathBuf,
        /// The error.
        error: std::io::Error,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Description(e) => write!(f, "{e}"),
            Error::Derive { robot, error } => write!(f, "{robot}: derivation failed: {error}"),
            Error::Emit(e) => write!(f, "cannot print Rust: {e}"),
            Error::EmitSt(e) => write!(f, "cannot print Structured Text: {e}"),
            Error::DuplicateModule(m) => {
                write!(f, "two descriptions generate the module `{m}`")
            }
            Error::Io { path, error } => write!(f, "{}: {error}", path.display()),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Description(e) => Some(e),
            Error::Derive { error, .. } => Some(error),
            Error::Emit(e) => Some(e),
            Error::EmitSt(e) => Some(e),
            Error::DuplicateModule(_) => None,
            Error::Io { error, .. } => Some(error),
        }
    }
}

impl From<rust::EmitError> for Error {
    fn from(e: rust::EmitError) -> Self {
        Error::Emit(e)
    }
}

impl From<st::StError> for Error {
    fn from(e: st::StError) -> Self {
        Error::EmitSt(e)
    }
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |error| Error::Io {
        path: path.to_path_buf(),
        error,
    }
}

/// One robot's generated module.
#[derive(Clone, Debug)]
pub struct GeneratedRobot {
    /// What was derived (names, functions, op counts).
    pub code: RobotCode,
    /// The module's Rust source.
    pub text: String,
    /// Its Structured Text files: file name → content ([`st::robot_files`]).
    pub st: Vec<(String, String)>,
    /// Time spent deriving and printing it.
    pub elapsed: Duration,
}

/// `path` as it should appear in generated headers: relative to `root` and `/`-separated
/// when it lies inside `root`; otherwise as given if relative, or its file name alone (never
/// an absolute path).
pub fn source_name(path: &Path, root: &Path) -> String {
    let joined = |p: &Path| {
        p.components()
            .filter_map(|c| match c {
                Component::Normal(s) => Some(s.to_string_lossy().into_owned()),
                Component::ParentDir => Some("..".into()),
                _ => None,
            })
            .collect::<Vec<_>>()
            .join("/")
    };
    if let (Ok(p), Ok(r)) = (path.canonicalize(), root.canonicalize())
        && let Ok(rel) = p.strip_prefix(&r)
    {
        return joined(rel);
    }
    if path.is_relative() {
        joined(path)
    } else {
        path.file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default()
    }
}

/// Loads, derives and prints the description at `path`; `root` is the workspace root that
/// header paths are relative to.
pub fn generate_robot(path: &Path, root: &Path) -> Result<GeneratedRobot, Error> {
    let start = Instant::now();
    let robot = taut_model::load(path).map_err(Error::Description)?;
    let code = crate::derive::robot_code(&robot, &source_name(path, root)).map_err(|error| {
        Error::Derive {
            robot: robot.name.clone(),
            error,
        }
    })?;
    let text = rust::robot_module(&code, VERSION)?;
    let st = st::robot_files(&code, VERSION)?;
    Ok(GeneratedRobot {
        code,
        text,
        st,
        elapsed: start.elapsed(),
    })
}

/// The descriptions of a workspace: `robots/*.toml`, sorted by path.
pub fn descriptions(root: &Path) -> Result<Vec<PathBuf>, Error> {
    let dir = root.join("robots");
    let mut paths = Vec::new();
    for entry in std::fs::read_dir(&dir).map_err(io(&dir))? {
        let path = entry.map_err(io(&dir))?.path();
        if path.extension().is_some_and(|e| e == "toml") && path.is_file() {
            paths.push(path);
        }
    }
    paths.sort();
    Ok(paths)
}

/// The folder `generated/src` of a workspace.
pub fn generated_src(root: &Path) -> PathBuf {
    root.join("generated").join("src")
}

/// The folder `generated/st` of a workspace (one subfolder per robot module).
pub fn generated_st(root: &Path) -> PathBuf {
    root.join("generated").join("st")
}

/// Every robot of the workspace generated, with the files they make up.
#[derive(Clone, Debug)]
pub struct Generation {
    /// The robots, in description order.
    pub robots: Vec<GeneratedRobot>,
    /// Path (under `root/generated/src`) → content, including `lib.rs`.
    pub files: BTreeMap<PathBuf, String>,
    /// Path (under `generated/st/<module>/`, beside `src`) → content: the Structured Text.
    pub st_files: BTreeMap<PathBuf, String>,
}

/// Generates every description in `root/robots` into files of `src_dir` (in memory), and
/// their Structured Text into `src_dir/../st/<module>/`.
pub fn generate_into(
    descriptions: &[PathBuf],
    root: &Path,
    src_dir: &Path,
) -> Result<Generation, Error> {
    let mut robots = Vec::new();
    let mut files = BTreeMap::new();
    let mut st_files = BTreeMap::new();
    let st_dir = src_dir
        .parent()
        .map(|p| p.join("st"))
        .unwrap_or_else(|| PathBuf::from("st"));
    for path in descriptions {
        let generated = generate_robot(path, root)?;
        let file = src_dir.join(format!("{}.rs", generated.code.module));
        if files.insert(file, generated.text.clone()).is_some() {
            return Err(Error::DuplicateModule(generated.code.module));
        }
        let dir = st_dir.join(&generated.code.module);
        for (name, text) in &generated.st {
            st_files.insert(dir.join(name), text.clone());
        }
        robots.push(generated);
    }
    Ok(Generation {
        robots,
        files,
        st_files,
    })
}

/// Everything `taut-gen --all` writes for the workspace at `root`, in memory: path →
/// content for `generated/src/<module>.rs` of each `robots/*.toml`, and
/// `generated/src/lib.rs` registering exactly those modules.
pub fn generate_workspace(root: &Path) -> Result<Generation, Error> {
    let src = generated_src(root);
    let mut generation = generate_into(&descriptions(root)?, root, &src)?;
    let modules: Vec<String> = generation
        .robots
        .iter()
        .map(|r| r.code.module.clone())
        .collect();
    generation
        .files
        .insert(src.join("lib.rs"), rust::registry(&modules, VERSION));
    Ok(generation)
}

/// [`generate_workspace`]'s files alone.
pub fn generate_all(workspace_root: &Path) -> Result<BTreeMap<PathBuf, String>, Error> {
    generate_workspace(workspace_root).map(|g| g.files)
}

/// The module names of the `*.rs` files in `src_dir` other than `lib.rs`, sorted.
pub fn modules_in(src_dir: &Path) -> Result<Vec<String>, Error> {
    let mut modules = Vec::new();
    for entry in std::fs::read_dir(src_dir).map_err(io(src_dir))? {
        let path = entry.map_err(io(src_dir))?.path();
        if path.extension().is_some_and(|e| e == "rs")
            && let Some(stem) = path.file_stem().and_then(|s| s.to_str())
            && stem != "lib"
        {
            modules.push(stem.to_string());
        }
    }
    modules.sort();
    Ok(modules)
}

/// Files in `src_dir` that `files` does not contain: modules of robots that no longer
/// exist (and anything else left there by hand). Sorted.
pub fn stale_files(
    src_dir: &Path,
    files: &BTreeMap<PathBuf, String>,
) -> Result<Vec<PathBuf>, Error> {
    let mut stale = Vec::new();
    if !src_dir.exists() {
        return Ok(stale);
    }
    for entry in std::fs::read_dir(src_dir).map_err(io(src_dir))? {
        let path = entry.map_err(io(src_dir))?.path();
        if !files.contains_key(&path) {
            stale.push(path);
        }
    }
    stale.sort();
    Ok(stale)
}

/// Files under `st_dir` (recursively) that `st_files` does not contain: the Structured
/// Text of robots that no longer exist, or of POUs no longer generated. Sorted.
pub fn stale_st_files(
    st_dir: &Path,
    st_files: &BTreeMap<PathBuf, String>,
) -> Result<Vec<PathBuf>, Error> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) -> Result<(), Error> {
        for entry in std::fs::read_dir(dir).map_err(io(dir))? {
            let path = entry.map_err(io(dir))?.path();
            if path.is_dir() {
                walk(&path, out)?;
            } else {
                out.push(path);
            }
        }
        Ok(())
    }
    let mut all = Vec::new();
    if st_dir.exists() {
        walk(st_dir, &mut all)?;
    }
    let mut stale: Vec<PathBuf> = all
        .into_iter()
        .filter(|p| !st_files.contains_key(p))
        .collect();
    stale.sort();
    Ok(stale)
}

/// Writes `content` to `path` unless it already holds exactly that; returns whether it
/// wrote. Creates missing folders.
pub fn write_if_changed(path: &Path, content: &str) -> Result<bool, Error> {
    if std::fs::read_to_string(path).is_ok_and(|old| old == content) {
        return Ok(false);
    }
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(io(dir))?;
    }
    std::fs::write(path, content).map_err(io(path))?;
    Ok(true)
}

/// The nearest folder at or above `start` with a `Cargo.toml` that declares a
/// `[workspace]`.
pub fn find_workspace_root(start: &Path) -> Option<PathBuf> {
    start.ancestors().find_map(|dir| {
        let manifest = std::fs::read_to_string(dir.join("Cargo.toml")).ok()?;
        manifest
            .lines()
            .any(|l| l.trim() == "[workspace]")
            .then(|| dir.to_path_buf())
    })
}

/// `robot: f1 N, f2 N, … ops` — the op counts of one robot's functions, for logs.
pub fn op_summary(code: &RobotCode) -> String {
    let counts: Vec<String> = code
        .functions
        .iter()
        .map(|f| format!("{} {}", f.name, f.program.op_count().total()))
        .collect();
    format!("{}: {} ops", code.robot, counts.join(", "))
}
