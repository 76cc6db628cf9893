//! Shared helpers of the root tests: the paper robots' text, edits of it that
//! must apply exactly once, the line a piece of text sits on, a run of `taut check`, and the
//! `taut` binary run with its output as text.
#![allow(dead_code)] // each test file uses a different part

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};
use taut_model::{DescriptionError, Robot};

/// The paper robot in Configuration 1, as checked in.
pub const CONFIG1: &str = include_str!("../../robots/paper-config1.toml");

/// The paper robot in Configuration 2, as checked in.
pub const CONFIG2: &str = include_str!("../../robots/paper-config2.toml");

/// `text` with `from` replaced by `to`; `from` must occur exactly once, so an edit never
/// silently misses (or hits twice) when the robot file changes.
pub fn edit(text: &str, from: &str, to: &str) -> String {
    let count = text.matches(from).count();
    assert_eq!(count, 1, "`{from}` occurs {count} times, expected once");
    text.replacen(from, to, 1)
}

/// The paper robot (Configuration 1) with one edit.
pub fn paper_with(from: &str, to: &str) -> String {
    edit(CONFIG1, from, to)
}

/// 1-based line of the unique occurrence of `needle` in `text`.
pub fn line_of(text: &str, needle: &str) -> usize {
    let count = text.matches(needle).count();
    assert_eq!(count, 1, "`{needle}` occurs {count} times, expected once");
    let at = text.find(needle).unwrap();
    text[..at].matches('\n').count() + 1
}

/// 1-based line of the `k`-th (from 0) occurrence of `needle` in `text`.
pub fn line_of_nth(text: &str, needle: &str, k: usize) -> usize {
    let (at, _) = text
        .match_indices(needle)
        .nth(k)
        .unwrap_or_else(|| panic!("`{needle}` occurs fewer than {} times", k + 1));
    text[..at].matches('\n').count() + 1
}

/// Loads `text` as if it were the file `bad.toml`.
pub fn load(text: &str) -> Result<Robot, DescriptionError> {
    taut_model::from_str(text, Path::new("bad.toml"))
}

/// The error `text` must produce.
pub fn load_error(text: &str) -> DescriptionError {
    match load(text) {
        Ok(robot) => panic!("description `{}` was accepted", robot.name),
        Err(e) => e,
    }
}

/// Asserts the error names `field` on `line` (and that Display says the same).
pub fn assert_error_at(e: &DescriptionError, field: &str, line: usize) {
    assert_eq!(e.field, field, "wrong field in: {e}");
    assert_eq!(e.line, line, "wrong line in: {e}");
    assert!(e.column >= 1, "column must be 1-based: {e}");
    let shown = e.to_string();
    assert!(
        shown.starts_with(&format!("bad.toml:{line}:{}: {field}: ", e.column)),
        "Display is not `file:line:column: field: message`: {shown}"
    );
}

/// Writes `text` to a fresh file under the temp dir; the name is unique per process,
/// test and call.
pub fn write_temp(name: &str, text: &str) -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let k = COUNTER.fetch_add(1, Ordering::Relaxed);
    let path = std::env::temp_dir().join(format!("taut-{name}-{}-{k}.toml", std::process::id()));
    std::fs::write(&path, text).expect("write the temp description");
    path
}

/// Runs `taut check <file>` on `text` and asserts the contract for a bad description:
/// exit code 2, `<file>:<line>:` and the field on stderr, and no panic.
pub fn assert_check_rejects(name: &str, text: &str, field: &str, line: usize) {
    let path = write_temp(name, text);
    let output = Command::new(env!("CARGO_BIN_EXE_taut"))
        .arg("check")
        .arg(&path)
        .output()
        .expect("run the taut binary");
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    let _ = std::fs::remove_file(&path);
    assert_eq!(
        output.status.code(),
        Some(2),
        "`taut check` must exit with 2 on a bad description; stderr:\n{stderr}"
    );
    let location = format!("{}:{line}:", path.display());
    assert!(
        stderr.contains(&location),
        "stderr does not contain `{location}`:\n{stderr}"
    );
    assert!(
        stderr.contains(field),
        "stderr does not name the field `{field}`:\n{stderr}"
    );
    assert!(!stderr.contains("panicked"), "taut panicked:\n{stderr}");
}

/// Runs the `taut` binary with `args` from the project root.
pub fn taut(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_taut"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .output()
        .expect("taut runs")
}

/// A command's stdout and stderr as text.
pub fn stdout_stderr(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}
