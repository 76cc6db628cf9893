//! Generation gives the same bytes every time, in process and through the `taut-gen`
//! binary, and the binary reports description errors with their place and exit status 2.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use taut_modelgen::emit;

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("modelgen lies inside the workspace")
        .to_path_buf()
}

/// A fresh folder under the test target's temporary directory.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch folder");
    dir
}

/// Path relative to `dir` (`/`-separated) → content of every file under `dir`, except the
/// Structured Text (`st/`).
fn read_tree(dir: &Path) -> BTreeMap<String, String> {
    fn walk(base: &Path, dir: &Path, out: &mut BTreeMap<String, String>) {
        for entry in std::fs::read_dir(dir).expect("folder exists") {
            let path = entry.expect("entry").path();
            let rel = relative(base, &path);
            if path.is_dir() {
                if rel != "st" {
                    walk(base, &path, out);
                }
            } else {
                out.insert(rel, std::fs::read_to_string(&path).expect("text file"));
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

fn relative(base: &Path, path: &Path) -> String {
    let rel = path.strip_prefix(base).expect("under base");
    rel.components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join("/")
}

/// `files` under `dir`, by path relative to it.
fn under(files: &BTreeMap<PathBuf, String>, dir: &Path) -> BTreeMap<String, String> {
    files
        .iter()
        .filter(|(p, _)| p.starts_with(dir))
        .map(|(p, c)| (relative(dir, p), c.clone()))
        .collect()
}

fn taut_gen(root: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_taut-gen"))
        .current_dir(root)
        .args(args)
        .output()
        .expect("taut-gen runs")
}

#[test]
fn generating_twice_in_process_gives_identical_bytes() {
    let root = workspace_root();
    let first = emit::generate_all(&root).unwrap_or_else(|e| panic!("{e}"));
    let second = emit::generate_all(&root).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(first, second);
    for (path, text) in &first {
        assert!(
            !text.contains(root.to_string_lossy().as_ref()),
            "{} names an absolute path",
            path.display()
        );
    }
}

#[test]
fn the_binary_writes_the_same_bytes_twice_and_the_same_as_in_memory() {
    let root = workspace_root();
    let robots: Vec<String> = emit::descriptions(&root)
        .unwrap_or_else(|e| panic!("{e}"))
        .iter()
        .map(|p| emit::source_name(p, &root))
        .collect();
    let tmp = scratch("taut-gen-twice");
    let mut outputs = Vec::new();
    for run in ["a", "b"] {
        let out = tmp.join(run);
        let mut args: Vec<&str> = robots.iter().map(String::as_str).collect();
        let out_arg = out.to_string_lossy().into_owned();
        args.extend(["--out", &out_arg]);
        let result = taut_gen(&root, &args);
        assert!(
            result.status.success(),
            "{}",
            String::from_utf8_lossy(&result.stderr)
        );
        let stdout = String::from_utf8_lossy(&result.stdout);
        assert_eq!(
            stdout.lines().count(),
            robots.len(),
            "a line per robot:\n{stdout}"
        );
        outputs.push(read_tree(&out));
    }
    assert_eq!(outputs[0], outputs[1], "two runs differ");
    let in_memory = under(
        &emit::generate_all(&root).unwrap_or_else(|e| panic!("{e}")),
        &emit::generated_dir(&root),
    );
    assert_eq!(
        outputs[0], in_memory,
        "the binary differs from generate_all"
    );
}

#[test]
fn all_regenerates_a_workspace_and_removes_crates_of_deleted_robots() {
    let root = workspace_root();
    let ws = scratch("taut-gen-all");
    std::fs::write(ws.join("Cargo.toml"), "[workspace]\nmembers = []\n").unwrap();
    std::fs::create_dir_all(ws.join("robots")).unwrap();
    std::fs::copy(
        root.join("robots/paper-config1.toml"),
        ws.join("robots/paper-config1.toml"),
    )
    .unwrap();
    let old = ws.join("generated/robots/old_robot");
    std::fs::create_dir_all(old.join("src")).unwrap();
    std::fs::write(old.join("Cargo.toml"), "# a robot that was removed\n").unwrap();
    std::fs::write(old.join("src/lib.rs"), "// a robot that was removed\n").unwrap();

    let result = taut_gen(&ws, &["--all"]);
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    assert!(!old.exists(), "the stale crate is removed, folder and all");
    let files = emit::generate_all(&ws).unwrap_or_else(|e| panic!("{e}"));
    let generated = ws.join("generated");
    let expected = under(&files, &generated);
    assert_eq!(read_tree(&generated), expected);
    assert_eq!(
        expected.keys().collect::<Vec<_>>(),
        [
            "Cargo.toml",
            "robots/paper_config1/Cargo.toml",
            "robots/paper_config1/src/lib.rs",
            "src/lib.rs"
        ]
    );
    let lib = &expected["src/lib.rs"];
    assert!(
        lib.contains("pub use taut_robot_paper_config1 as paper_config1;")
            && !lib.contains("old_robot")
    );
    // The workspace manifest gained the robot crate's profiles, and is what the generator
    // makes of it (a second run changes nothing).
    let manifest = std::fs::read_to_string(ws.join("Cargo.toml")).unwrap();
    assert_eq!(manifest, files[&ws.join("Cargo.toml")]);
    assert!(
        manifest.starts_with("[workspace]\nmembers = []\n")
            && manifest.contains("[profile.dev.package.taut-robot-paper-config1]\nopt-level = 3")
            && manifest.contains("[profile.test.package.taut-robot-paper-config1]\nopt-level = 3"),
        "{manifest}"
    );
    assert!(taut_gen(&ws, &["--all"]).status.success());
    assert_eq!(
        std::fs::read_to_string(ws.join("Cargo.toml")).unwrap(),
        manifest
    );
}

#[test]
fn a_description_error_names_file_line_and_field_and_exits_with_2() {
    let root = workspace_root();
    let tmp = scratch("taut-gen-error");
    let good = std::fs::read_to_string(root.join("robots/paper-config1.toml")).unwrap();
    let bad = good.replace("mass = 7.8 ", "mass = -7.8");
    assert_ne!(good, bad, "the fixture edit applies");
    let path = tmp.join("bad.toml");
    std::fs::write(&path, bad).unwrap();
    let out = tmp.join("out");
    let result = taut_gen(
        &root,
        &[&path.to_string_lossy(), "--out", &out.to_string_lossy()],
    );
    assert_eq!(result.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(
        stderr.contains("bad.toml:") && stderr.contains("body.mass"),
        "{stderr}"
    );
    assert!(!out.exists(), "nothing is written");
}
