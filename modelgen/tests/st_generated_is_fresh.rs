//! The checked-in Structured Text under `generated/st/` is exactly what the generator
//! makes of `robots/` today, and generating it twice gives the same bytes: a stale,
//! missing or left-over file fails with the first differing line and the command that
//! fixes it. `TAUT_UPDATE_GENERATED=1` writes (and removes) the files instead of failing.

use std::path::{Path, PathBuf};

use taut_modelgen::emit;

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("modelgen lies inside the workspace")
        .to_path_buf()
}

/// The first line where `have` and `want` differ, with its number.
fn first_difference(have: &str, want: &str) -> String {
    let (h, w): (Vec<&str>, Vec<&str>) = (have.lines().collect(), want.lines().collect());
    let i = h.iter().zip(&w).take_while(|(a, b)| a == b).count();
    format!(
        "line {}:\n-{}\n+{}",
        i + 1,
        h.get(i).unwrap_or(&"<end of file>"),
        w.get(i).unwrap_or(&"<end of file>")
    )
}

#[test]
fn structured_text_is_what_taut_gen_makes_of_robots() {
    let root = workspace_root();
    let generation = emit::generate_workspace(&root).unwrap_or_else(|e| panic!("{e}"));
    assert!(!generation.st_files.is_empty());
    let update = std::env::var("TAUT_UPDATE_GENERATED").is_ok_and(|v| v == "1");
    let shown = |p: &Path| emit::source_name(p, &root);
    let mut problems = Vec::new();
    for (path, want) in &generation.st_files {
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
            problems.push(format!(
                "{} is stale at {}",
                shown(path),
                first_difference(&have, want)
            ));
        }
    }
    let st = emit::generated_st(&root);
    for path in emit::stale_st_files(&st, &generation.st_files).unwrap_or_else(|e| panic!("{e}")) {
        if update {
            std::fs::remove_file(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            eprintln!("removed {}", shown(&path));
        } else {
            problems.push(format!("{} is not generated from robots/", shown(&path)));
        }
    }
    assert!(
        problems.is_empty(),
        "generated/st/ is out of date:\n\n{}\n\nrun `cargo run -p taut-modelgen --bin taut-gen -- --all` \
         or set TAUT_UPDATE_GENERATED=1",
        problems.join("\n\n")
    );
}

#[test]
fn structured_text_is_deterministic_and_names_no_absolute_path() {
    let root = workspace_root();
    let first = emit::generate_workspace(&root).unwrap_or_else(|e| panic!("{e}"));
    let second = emit::generate_workspace(&root).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(first.st_files, second.st_files);
    for (path, text) in &first.st_files {
        assert!(
            !text.contains(root.to_string_lossy().as_ref()),
            "{} names an absolute path",
            path.display()
        );
    }
}

#[test]
fn every_robot_gets_its_pous_a_gvl_and_one_plcopen_file() {
    let root = workspace_root();
    let generation = emit::generate_workspace(&root).unwrap_or_else(|e| panic!("{e}"));
    for robot in &generation.robots {
        let dir = emit::generated_st(&root).join(&robot.code.module);
        let names: Vec<String> = generation
            .st_files
            .keys()
            .filter(|p| p.parent() == Some(dir.as_path()))
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        for f in &robot.code.functions {
            let pou = format!("{}.TcPOU", emit::st::fb_name(&f.name));
            assert!(names.contains(&pou), "{}: {pou} missing", robot.code.robot);
        }
        for needed in [
            "F_Max.TcPOU",
            "F_Min.TcPOU",
            "F_Sign.TcPOU",
            "FB_ForwardKinematics.TcPOU",
            "GVL_Robot.TcGVL",
        ] {
            assert!(
                names.iter().any(|n| n == needed),
                "{}: {needed}",
                robot.code.robot
            );
        }
        let xml = emit::st::plcopen_file(&robot.code.module);
        assert!(names.contains(&xml), "{}: {xml}", robot.code.robot);
    }
}
