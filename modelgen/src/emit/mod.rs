//! From descriptions to the files of `generated/`: load, derive ([`crate::derive`]), print
//! ([`rust`]), and lay the results out as the generated crate's sources.
//!
//! [`generate_all`] produces, in memory, every file that `taut-gen --all` writes for a
//! workspace: one crate per `robots/*.toml` (`generated/robots/<module>/`), the registry
//! crate over them (`generated/Cargo.toml`, `generated/src/lib.rs`) and the workspace
//! manifest's robot profiles. The `taut-gen` binary writes them; the staleness test compares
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
    /// The workspace manifest cannot be read as TOML.
    Manifest {
        /// The manifest.
        path: PathBuf,
        /// The parse error.
        error: String,
    },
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
            Error::Manifest { path, error } => write!(f, "{}: {error}", path.display()),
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
            Error::DuplicateModule(_) | Error::Manifest { .. } => None,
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

/// The folder `generated` of a workspace: the registry crate (`Cargo.toml`, `src/lib.rs`),
/// one crate per robot under `robots/<module>/` and the Structured Text under `st/`.
pub fn generated_dir(root: &Path) -> PathBuf {
    root.join("generated")
}

/// The folder `generated/st` of a workspace (one subfolder per robot module).
pub fn generated_st(root: &Path) -> PathBuf {
    generated_dir(root).join("st")
}

/// The folder of one robot's crate in the generated folder `out`: `out/robots/<module>`.
pub fn robot_crate_dir(out: &Path, module: &str) -> PathBuf {
    out.join("robots").join(module)
}

/// Every robot of the workspace generated, with the files they make up.
#[derive(Clone, Debug)]
pub struct Generation {
    /// The robots, in description order.
    pub robots: Vec<GeneratedRobot>,
    /// Path → content of the Rust crates: each robot's `robots/<module>/Cargo.toml` and
    /// `src/lib.rs` under the generated folder; for a whole workspace also the registry's
    /// `Cargo.toml` and `src/lib.rs`, and the workspace `Cargo.toml` with its robot
    /// profiles in sync ([`workspace_manifest`]).
    pub files: BTreeMap<PathBuf, String>,
    /// Path (under `generated/st/<module>/`) → content: the Structured Text.
    pub st_files: BTreeMap<PathBuf, String>,
}

/// Generates `descriptions` into robot crates under the generated folder `out` (in
/// memory): `out/robots/<module>/{Cargo.toml,src/lib.rs}`, and their Structured Text into
/// `out/st/<module>/`.
pub fn generate_into(
    descriptions: &[PathBuf],
    root: &Path,
    out: &Path,
) -> Result<Generation, Error> {
    let mut robots = Vec::new();
    let mut files = BTreeMap::new();
    let mut st_files = BTreeMap::new();
    let st_dir = out.join("st");
    for path in descriptions {
        let generated = generate_robot(path, root)?;
        let dir = robot_crate_dir(out, &generated.code.module);
        if files
            .insert(dir.join("src").join("lib.rs"), generated.text.clone())
            .is_some()
        {
            return Err(Error::DuplicateModule(generated.code.module));
        }
        files.insert(
            dir.join("Cargo.toml"),
            rust::robot_manifest(&generated.code, VERSION),
        );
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

/// The registry crate of the generated folder `out` over `modules`: path → content of
/// `out/Cargo.toml` and `out/src/lib.rs`.
pub fn registry_files(out: &Path, modules: &[String]) -> BTreeMap<PathBuf, String> {
    BTreeMap::from([
        (
            out.join("Cargo.toml"),
            rust::registry_manifest(modules, VERSION),
        ),
        (
            out.join("src").join("lib.rs"),
            rust::registry(modules, VERSION),
        ),
    ])
}

/// Everything `taut-gen --all` writes for the workspace at `root`, in memory: each
/// `robots/*.toml`'s crate, the registry of exactly those crates, and the workspace
/// `Cargo.toml` with one optimisation profile per robot crate ([`workspace_manifest`]).
pub fn generate_workspace(root: &Path) -> Result<Generation, Error> {
    let out = generated_dir(root);
    let mut generation = generate_into(&descriptions(root)?, root, &out)?;
    let modules: Vec<String> = generation
        .robots
        .iter()
        .map(|r| r.code.module.clone())
        .collect();
    generation.files.extend(registry_files(&out, &modules));
    let manifest = root.join("Cargo.toml");
    let text = std::fs::read_to_string(&manifest).map_err(io(&manifest))?;
    let synced = workspace_manifest(&text, &modules).map_err(|error| Error::Manifest {
        path: manifest.clone(),
        error,
    })?;
    generation.files.insert(manifest, synced);
    Ok(generation)
}

/// [`generate_workspace`]'s files alone.
pub fn generate_all(workspace_root: &Path) -> Result<BTreeMap<PathBuf, String>, Error> {
    generate_workspace(workspace_root).map(|g| g.files)
}

/// The profiles that [`workspace_manifest`] gives each robot crate.
pub const ROBOT_PROFILES: [&str; 2] = ["dev", "test"];

/// The workspace manifest `text` with `[profile.<dev|test>.package.<robot crate>]
/// opt-level = 3` for exactly the robot crates of `modules` (entries of crates no longer
/// generated removed; everything else, comments included, untouched).
///
/// The generated controllers run inside every closed-loop test and `taut sim` run:
/// optimised like the rest of the hot path even in dev and test builds. Cargo sets
/// profiles only in the workspace root, per package name, so the generator keeps these
/// entries in step with the robots. Unchanged when already in step.
pub fn workspace_manifest(text: &str, modules: &[String]) -> Result<String, String> {
    let mut doc: toml_edit::DocumentMut = text.parse().map_err(|e| format!("{e}"))?;
    let mut wanted: Vec<String> = modules.iter().map(|m| rust::robot_crate_name(m)).collect();
    wanted.sort();
    wanted.dedup();
    let is_robot = |k: &str| k.starts_with("taut-robot-");
    let in_step = |doc: &toml_edit::DocumentMut, profile: &str| {
        let Some(packages) = doc
            .get("profile")
            .and_then(|p| p.get(profile))
            .and_then(|p| p.get("package"))
            .and_then(|p| p.as_table_like())
        else {
            return wanted.is_empty();
        };
        let have: Vec<&str> = packages
            .iter()
            .map(|(k, _)| k)
            .filter(|k| is_robot(k))
            .collect();
        let mut sorted = have.clone();
        sorted.sort_unstable();
        sorted == wanted.iter().map(String::as_str).collect::<Vec<_>>()
            && have.iter().all(|k| {
                packages
                    .get(k)
                    .and_then(|t| t.get("opt-level"))
                    .and_then(|v| v.as_integer())
                    == Some(3)
            })
    };
    if ROBOT_PROFILES.iter().all(|p| in_step(&doc, p)) {
        return Ok(text.to_string());
    }
    // The entries go after everything else, one block per profile, in name order.
    let mut position = max_position(doc.as_table());
    for profile in ROBOT_PROFILES {
        let table = doc
            .entry("profile")
            .or_insert_with(implicit_table)
            .as_table_mut()
            .ok_or("`profile` is not a table")?
            .entry(profile)
            .or_insert_with(implicit_table)
            .as_table_mut()
            .ok_or_else(|| format!("`profile.{profile}` is not a table"))?
            .entry("package")
            .or_insert_with(implicit_table)
            .as_table_mut()
            .ok_or_else(|| format!("`profile.{profile}.package` is not a table"))?;
        let stale: Vec<String> = table
            .iter()
            .map(|(k, _)| k.to_string())
            .filter(|k| is_robot(k))
            .collect();
        for key in stale {
            table.remove(&key);
        }
        for (i, name) in wanted.iter().enumerate() {
            let mut entry = toml_edit::Table::new();
            entry.insert("opt-level", toml_edit::value(3));
            position += 1;
            entry.set_position(Some(position));
            entry.decor_mut().set_prefix(if i == 0 {
                format!(
                    "\n# The generated robot crates ({profile}), optimised like taut-generated \
                     (kept in step\n# with robots/ by taut-gen).\n"
                )
            } else {
                String::new()
            });
            table.insert(name, toml_edit::Item::Table(entry));
        }
    }
    Ok(doc.to_string())
}

/// The largest document position of any table in `table` (recursively), 0 if none.
fn max_position(table: &toml_edit::Table) -> isize {
    table
        .iter()
        .filter_map(|(_, item)| match item {
            toml_edit::Item::Table(t) => Some(t.position().unwrap_or(0).max(max_position(t))),
            toml_edit::Item::ArrayOfTables(a) => a
                .iter()
                .map(|t| t.position().unwrap_or(0).max(max_position(t)))
                .max(),
            _ => None,
        })
        .max()
        .unwrap_or(0)
}

fn implicit_table() -> toml_edit::Item {
    let mut table = toml_edit::Table::new();
    table.set_implicit(true);
    toml_edit::Item::Table(table)
}

/// The module names of the robot crates in the generated folder `out` (the folders of
/// `out/robots` with a `Cargo.toml`), sorted.
pub fn modules_in(out: &Path) -> Result<Vec<String>, Error> {
    let dir = out.join("robots");
    let mut modules = Vec::new();
    if !dir.exists() {
        return Ok(modules);
    }
    for entry in std::fs::read_dir(&dir).map_err(io(&dir))? {
        let path = entry.map_err(io(&dir))?.path();
        if path.join("Cargo.toml").is_file()
            && let Some(name) = path.file_name().and_then(|s| s.to_str())
        {
            modules.push(name.to_string());
        }
    }
    modules.sort();
    Ok(modules)
}

/// Files of the Rust crates in the generated folder `out` (under `out/src` and
/// `out/robots`, recursively) that `files` does not contain: the crates of robots that no
/// longer exist (and anything else left there by hand). Sorted.
pub fn stale_files(out: &Path, files: &BTreeMap<PathBuf, String>) -> Result<Vec<PathBuf>, Error> {
    let mut all = Vec::new();
    for dir in [out.join("src"), out.join("robots")] {
        if dir.exists() {
            walk(&dir, &mut all)?;
        }
    }
    let mut stale: Vec<PathBuf> = all.into_iter().filter(|p| !files.contains_key(p)).collect();
    stale.sort();
    Ok(stale)
}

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

/// Removes `path` and then its parent folders up to (not including) `stop` while they are
/// empty.
pub fn remove_file_and_empty_parents(path: &Path, stop: &Path) -> Result<(), Error> {
    std::fs::remove_file(path).map_err(io(path))?;
    let mut dir = path.parent();
    while let Some(d) = dir {
        if d == stop || !d.starts_with(stop) || std::fs::remove_dir(d).is_err() {
            break;
        }
        dir = d.parent();
    }
    Ok(())
}

/// Files under `st_dir` (recursively) that `st_files` does not contain: the Structured
/// Text of robots that no longer exist, or of POUs no longer generated. Sorted.
pub fn stale_st_files(
    st_dir: &Path,
    st_files: &BTreeMap<PathBuf, String>,
) -> Result<Vec<PathBuf>, Error> {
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
