//! The checked-in `generated/` (the robot crates, the registry and the workspace
//! manifest's robot profiles) is exactly what the generator makes of `robots/` today
//! (rust-analyzer's `ensure_file_contents`): a stale file fails with a diff and the command
//! that fixes it. `TAUT_UPDATE_GENERATED=1` writes the files instead of failing.

use std::path::{Path, PathBuf};

use taut_modelgen::emit;

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("modelgen lies inside the workspace")
        .to_path_buf()
}

/// The first hunk where two texts differ, as ` context`/`-old`/`+new` lines: from the first
/// differing line to where three lines agree again (searched within a window), then a
/// note when more differences follow.
fn diff(old: &str, new: &str) -> String {
    const CONTEXT: usize = 3;
    const WINDOW: usize = 200;
    const RESYNC: usize = 3;
    let old: Vec<&str> = old.lines().collect();
    let new: Vec<&str> = new.lines().collect();
    let start = old.iter().zip(&new).take_while(|(a, b)| a == b).count();
    let (a, b) = (&old[start..], &new[start..]);
    let agree = |i: usize, j: usize| {
        (0..RESYNC).all(|k| match (a.get(i + k), b.get(j + k)) {
            (Some(x), Some(y)) => x == y,
            (None, None) => true,
            _ => false,
        })
    };
    // The resynchronisation point closest to the start (smallest i + j).
    let (skip_old, skip_new) = (0..=2 * WINDOW)
        .flat_map(|d| (0..=d).map(move |i| (i, d - i)))
        .find(|&(i, j)| i <= a.len() && j <= b.len() && agree(i, j))
        .unwrap_or((a.len().min(WINDOW), b.len().min(WINDOW)));
    let mut out = format!("@@ line {} @@\n", start + 1);
    for line in &old[start.saturating_sub(CONTEXT)..start] {
        out.push_str(&format!(" {line}\n"));
    }
    for line in &a[..skip_old] {
        out.push_str(&format!("-{line}\n"));
    }
    for line in &b[..skip_new] {
        out.push_str(&format!("+{line}\n"));
    }
    if a[skip_old..] != b[skip_new..] {
        out.push_str("… (more differences follow)\n");
    }
    out
}

#[test]
fn generated_code_is_what_taut_gen_makes_of_robots() {
    let root = workspace_root();
    let files = emit::generate_all(&root).unwrap_or_else(|e| panic!("{e}"));
    let update = std::env::var("TAUT_UPDATE_GENERATED").is_ok_and(|v| v == "1");
    let shown = |p: &Path| emit::source_name(p, &root);
    let mut problems = Vec::new();
    for (path, want) in &files {
        let have = std::fs::read_to_string(path).unwrap_or_default();
        if have == *want {
            continue;
        }
        if update {
            emit::write_if_changed(path, want).unwrap_or_else(|e| panic!("{e}"));
            eprintln!("updated {}", shown(path));
        } else if have.is_empty() {
            problems.push(format!("{} is missing (or empty)", shown(path)));
        } else {
            problems.push(format!("{} is stale:\n{}", shown(path), diff(&have, want)));
        }
    }
    let out = emit::generated_dir(&root);
    for path in emit::stale_files(&out, &files).unwrap_or_else(|e| panic!("{e}")) {
        if update {
            let name = shown(&path);
            emit::remove_file_and_empty_parents(&path, &out).unwrap_or_else(|e| panic!("{e}"));
            eprintln!("removed {name}");
        } else {
            problems.push(format!(
                "{} is not generated from any description in robots/",
                shown(&path)
            ));
        }
    }
    assert!(
        problems.is_empty(),
        "generated/ is out of date:\n\n{}\n\nrun `cargo run -p taut-modelgen --bin taut-gen -- --all` \
         or set TAUT_UPDATE_GENERATED=1",
        problems.join("\n\n")
    );
}

#[test]
fn the_diff_shows_the_first_differing_lines_with_context() {
    let d = diff("a\nb\nc\nd\ne\n", "a\nb\nc\nX\ne\n");
    assert_eq!(d, "@@ line 4 @@\n a\n b\n c\n-d\n+X\n");
    let d = diff("a\nb\nc\nd\ne\nf\ng\nh\n", "a\nB\nc\nd\ne\nf\nG\nh\n");
    assert_eq!(d, "@@ line 2 @@\n a\n-b\n+B\n… (more differences follow)\n");
    let d = diff("a\nb\n", "a\nb\nc\n");
    assert_eq!(d, "@@ line 3 @@\n a\n b\n+c\n");
}
