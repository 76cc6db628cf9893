//! Law C's default tracking bandwidth follows the compliance: for a length
//! `max(10, √(K/m))` rad/s, at most 40, for an angle 3 rad/s
//! (`taut_model::description::tracking_bandwidth`; why: scenarios/README.md, "The tracking
//! bandwidth follows the compliance"). A description's own `bandwidth` wins; a scenario's
//! `[controller] stiffness` without a `bandwidth` gets the one that follows it, unless the
//! description gave one.

use std::path::{Path, PathBuf};
use taut_model::description::{self, MAX_FOLLOWING_BANDWIDTH};
use taut_sim::Scenario;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The paper's configuration 1 with `compliance` appended as its `[compliance]` table
/// (none when empty), written to a fresh folder; the description's path.
fn description(tag: &str, compliance: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("taut-bandwidth-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let base = std::fs::read_to_string(root().join("robots/paper-config1.toml")).unwrap();
    let text = if compliance.is_empty() {
        base
    } else {
        format!("{base}\n[compliance]\n{compliance}\n")
    };
    let path = dir.join("robot.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn close(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9)
}

#[test]
fn the_default_bandwidth_follows_the_stiffness_and_a_given_one_wins() {
    let m: f64 = 7.8; // kg, the paper's body
    let robot = description::load(&description("default", "")).unwrap();
    // The default stiffness m·16² gives 16 rad/s for the lengths.
    assert!(!robot.compliance.bandwidth_given);
    assert!(
        close(&robot.compliance.bandwidth, &[16.0, 16.0, 3.0]),
        "{:?}",
        robot.compliance.bandwidth
    );
    let bandwidth = |tag: &str, compliance: &str| {
        description::load(&description(tag, compliance))
            .unwrap()
            .compliance
            .bandwidth
    };
    let stiff = bandwidth("stiff", "stiffness = [10, 0.5, 25]");
    assert!(
        close(&stiff, &[(10_000.0 / m).sqrt(), 10.0, 3.0]),
        "{stiff:?}"
    );
    let capped = bandwidth("capped", "stiffness = [100, 2, 2500]");
    let expected = [MAX_FOLLOWING_BANDWIDTH, (2000.0 / m).sqrt(), 3.0];
    assert!(close(&capped, &expected), "{capped:?}");
    let robot = description::load(&description(
        "given",
        "stiffness = [10, 2, 25]\nbandwidth = [5, 6, 2]",
    ))
    .unwrap();
    assert!(robot.compliance.bandwidth_given);
    assert_eq!(robot.compliance.bandwidth, vec![5.0, 6.0, 2.0]);
    // The rule itself at its edges.
    assert_eq!(description::tracking_bandwidth(false, 0.0, m), 10.0);
    assert_eq!(description::tracking_bandwidth(false, 1e9, m), 40.0);
    assert_eq!(description::tracking_bandwidth(true, 1e9, 0.1), 3.0);
    assert_eq!(description::tracking_bandwidth(false, 1e4, 0.0), 10.0);
}

#[test]
fn a_scenario_stiffness_brings_its_bandwidth_unless_one_was_given() {
    let scenario = |robot: &Path, controller: &str| {
        let text = format!(
            "robot = \"{}\"\nduration = 1.0\n[trajectory]\nshape = \"hold\"\n\
             [controller]\nmode = \"robust\"\n{controller}\n",
            robot.display()
        );
        Scenario::from_str(&text, &robot.with_file_name("s.toml"))
            .unwrap()
            .controller
            .bandwidth
    };
    let default = description("scenario-default", "");
    let k10 = (10_000.0f64 / 7.8).sqrt();
    let follows = scenario(&default, "stiffness = [10, 2, 25]").expect("set");
    let k2 = (2000.0f64 / 7.8).sqrt(); // 2 N/mm, just above the default m·16²
    assert!(close(&follows, &[k10, k2, 3.0]), "{follows:?}");
    // No stiffness: nothing to follow, the description's stands.
    assert_eq!(scenario(&default, ""), None);
    // The scenario's own bandwidth wins.
    assert_eq!(
        scenario(&default, "stiffness = [10, 2, 25]\nbandwidth = [8, 8, 2]"),
        Some(vec![8.0, 8.0, 2.0])
    );
    // A description that gave its bandwidth keeps it.
    let given = description("scenario-given", "bandwidth = [12, 12, 3]");
    assert_eq!(scenario(&given, "stiffness = [10, 2, 25]"), None);
}
