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

/// File name → content of every file in `dir`.
fn read_dir(dir: &Path) -> BTreeMap<String, String> {
    std::fs::read_dir(dir)
        .expect("folder exists")
        .map(|e| {
            let path = e.expect("entry").path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read_to_string(&path).expect("text file"))
        })
        .collect()
}

fn by_file_name(files: &BTreeMap<PathBuf, String>) -> BTreeMap<String, String> {
    files
        .iter()
        .map(|(p, c)| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, c.clone())
        })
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
        outputs.push(read_dir(&out.join("src")));
    }
    assert_eq!(outputs[0], outputs[1], "two runs differ");
    let in_memory = by_file_name(&emit::generate_all(&root).unwrap_or_else(|e| panic!("{e}")));
    assert_eq!(
        outputs[0], in_memory,
        "the binary differs from generate_all"
    );
}

#[test]
fn all_regenerates_a_workspace_and_removes_modules_of_deleted_robots() {
    let root = workspace_root();
    let ws = scratch("taut-gen-all");
    std::fs::write(ws.join("Cargo.toml"), "[workspace]\nmembers = []\n").unwrap();
    std::fs::create_dir_all(ws.join("robots")).unwrap();
    std::fs::copy(
        root.join("robots/paper-config1.toml"),
        ws.join("robots/paper-config1.toml"),
    )
    .unwrap();
    let src = ws.join("generated/src");
    std::fs::create_dir_all(&src).unwrap();
    std::fs::write(src.join("old_robot.rs"), "// a robot that was removed\n").unwrap();

    let result = taut_gen(&ws, &["--all"]);
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    assert!(
        !src.join("old_robot.rs").exists(),
        "the stale module is removed"
    );
    let expected = by_file_name(&emit::generate_all(&ws).unwrap_or_else(|e| panic!("{e}")));
    assert_eq!(read_dir(&src), expected);
    assert_eq!(
        expected.keys().collect::<Vec<_>>(),
        ["lib.rs", "paper_config1.rs"]
    );
    let lib = &expected["lib.rs"];
    assert!(lib.contains("pub mod paper_config1;") && !lib.contains("old_robot"));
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
    assert!(!out.join("src").exists(), "nothing is written");
}
