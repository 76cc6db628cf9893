//! A description's `[compliance] contact_stiffness` sets the damping ratio that holds
//! contact with that environment (`taut_model::description::contact_damping_ratio`; the
//! measurement behind it: scenarios/README.md, "Contact"). The edited description runs
//! interpreted (its hash differs from the compiled module's), as a user's would.

use taut_sim::{Scenario, run};

#[test]
fn a_description_with_contact_stiffness_holds_a_firm_hand_at_the_soft_end() {
    taut_runtime::controllers::set_program_builder(|robot| {
        taut_modelgen::interpreted::controller_program(robot).map_err(|e| e.to_string())
    });
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::temp_dir().join(format!("taut-contact-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let base = std::fs::read_to_string(root.join("robots/paper-config1.toml")).unwrap();
    // The example of scenarios/contact/ (K = 0.5 N/mm, a 10 N/mm hand), on the edited
    // description.
    let hand =
        std::fs::read_to_string(root.join("scenarios/contact/hand-soft-default-damping.toml"))
            .unwrap()
            .replace(
                "robot = \"../../robots/paper-config1.toml\"",
                "robot = \"robot.toml\"",
            );
    assert!(hand.contains("robot = \"robot.toml\""));
    // The hand's force while it holds still (3–6 s): least and largest (N).
    let contact = |compliance: &str| {
        std::fs::write(
            dir.join("robot.toml"),
            format!("{base}\n[compliance]\n{compliance}\n"),
        )
        .unwrap();
        let sc = Scenario::from_str(&hand, &dir.join("hand.toml")).unwrap();
        let zeta = sc.robot.compliance.damping_ratio[0];
        let r = run(&sc).unwrap();
        let held: Vec<f64> = (0..r.log.len())
            .filter(|&i| (3.0..6.0).contains(&r.log.time[i]))
            .map(|i| r.log.disturbance[i * 3])
            .collect();
        (
            zeta,
            held.iter().copied().fold(f64::INFINITY, f64::min),
            held.iter().copied().fold(0.0, f64::max),
        )
    };
    let expected = 0.5 * 10.0 * 10.0 / 10.5; // K K_e δ / (K + K_e), N
    let (zeta, lo, hi) = contact("stiffness = [0.5, 2, 25]\ncontact_stiffness = [10, 10, 0]");
    eprintln!("contact_stiffness 10 N/mm, K 0.5 N/mm (ζ {zeta:.2}): contact {lo:.2}–{hi:.2} N");
    assert!((zeta - taut_model::description::contact_damping_ratio(500.0, 10_000.0)).abs() < 1e-12);
    assert!(lo >= 0.8 * expected && hi <= 1.2 * expected, "{lo}–{hi} N");
    // Without it (ζ = 1) the same robot bounces off the hand.
    let (zeta, lo, hi) = contact("stiffness = [0.5, 2, 25]");
    eprintln!("without (ζ {zeta:.2}): contact {lo:.2}–{hi:.2} N");
    assert_eq!(zeta, 1.0);
    assert!(lo == 0.0 && hi > 2.0 * expected, "{lo}–{hi} N");
}
