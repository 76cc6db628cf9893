//! Output files that are either complete or absent: written to a temporary file beside
//! the target (same folder, so the same file system), then renamed over it. A reader, or a
//! run interrupted half way (SIGINT, a crash, a full disk), never sees a file cut
//! mid-row; at worst a hidden `.<name>.tmp-<pid>` is left behind.

use std::io::Write;
use std::path::{Path, PathBuf};

/// The temporary file `path` is staged in: `.<file name>.tmp-<pid>` in the same folder.
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Makes the staged file `staged` the file `path` (flushed to disk, then renamed); the
/// staged file is removed if that fails.
pub fn commit(staged: &Path, path: &Path) -> std::io::Result<()> {
    let result = std::fs::File::open(staged)
        .and_then(|f| f.sync_all())
        .and_then(|()| std::fs::rename(staged, path));
    if result.is_err() {
        let _ = std::fs::remove_file(staged);
    }
    result
}

/// Writes `bytes` to `path` atomically (temporary file, then rename).
pub fn write(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let staged = temp_path(path);
    let written = std::fs::File::create(&staged).and_then(|mut f| {
        f.write_all(bytes)?;
        f.sync_all()
    });
    if let Err(e) = written {
        let _ = std::fs::remove_file(&staged);
        return Err(e);
    }
    commit(&staged, path)
}

/// Writes a file through `write_to(staged_path)` atomically: `write_to` creates and
/// fills the staged path, which is then renamed to `path`. `Err` carries `write_to`'s
/// error as text (or the rename's).
pub fn write_with<E: std::fmt::Display>(
    path: &Path,
    write_to: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), String> {
    let staged = temp_path(path);
    if let Err(e) = write_to(&staged) {
        let _ = std::fs::remove_file(&staged);
        return Err(e.to_string());
    }
    commit(&staged, path).map_err(|e| format!("{}: {e}", path.display()))
}

/// `taut sim`'s plots of `result` into `dir`, each file complete or absent: drawn into a
/// hidden staging folder of `dir`, then renamed into `dir`. Returns the final paths.
pub fn write_plots(result: &taut_sim::SimResult, dir: &Path) -> Result<Vec<String>, String> {
    let staging = dir.join(format!(
        ".staging-{}-{}",
        result.scenario,
        std::process::id()
    ));
    std::fs::create_dir_all(&staging).map_err(|e| format!("{}: {e}", staging.display()))?;
    let drawn = crate::sim_plot::write_plots(result, &staging);
    let mut written = Vec::new();
    let outcome = drawn.and_then(|files| {
        for f in files {
            let from = PathBuf::from(&f);
            let Some(name) = from.file_name() else {
                continue;
            };
            let to = dir.join(name);
            std::fs::rename(&from, &to).map_err(|e| format!("{}: {e}", to.display()))?;
            written.push(to.display().to_string());
        }
        Ok(())
    });
    let _ = std::fs::remove_dir_all(&staging);
    outcome.map(|()| written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_write_leaves_the_file_and_no_temporary() {
        let dir = std::env::temp_dir().join(format!("taut-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("a.json");
        write(&path, b"one").unwrap();
        write(&path, b"two").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"two");
        assert!(!temp_path(&path).exists());
        let failed = write_with(&dir.join("b.csv"), |_| Err::<(), _>("no"));
        assert_eq!(failed, Err("no".to_string()));
        assert!(!dir.join("b.csv").exists() && !temp_path(&dir.join("b.csv")).exists());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
