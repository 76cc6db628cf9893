//! The generated redistribution (redundancy 1: `redistribute` and
//! `redistribute_closed_form`) says Degenerate for a non-finite wrench, limit or Jacobian,
//! as the core solver does, and puts every cable at `u_min` (issue 14: a NaN wrench was
//! reported Solved).

use taut_core::redistribution::{ActiveSet, RedistributionStatus};

macro_rules! robot_case {
    ($test:ident, $m:ident) => {
        #[test]
        fn $test() {
            use taut_generated::$m as g;
            let home = g::defaults::HOME;
            let j = g::jacobian(&home);
            let w = g::gravity(&home);
            let (u_min, u_max) = (g::U_MIN, g::U_MAX);
            // A problem that solves, first.
            let (_, status) = g::redistribute(&j, &w, u_min, u_max);
            assert_eq!(status, 0.0, "home solves");
            let (_, status) = g::redistribute_closed_form(&j, &w, u_min, u_max);
            assert_eq!(status, 0.0, "home solves (closed form)");
            let degenerate = f64::from(RedistributionStatus::Degenerate.code());
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut cases: Vec<(String, [[f64; g::N]; g::M], [f64; g::N], f64, f64)> =
                    Vec::new();
                for k in 0..g::N {
                    let mut wb = w;
                    wb[k] = bad;
                    cases.push((format!("w[{k}] = {bad}"), j, wb, u_min, u_max));
                }
                cases.push((format!("u_min = {bad}"), j, w, bad, u_max));
                cases.push((format!("u_max = {bad}"), j, w, u_min, bad));
                let mut jb = j;
                jb[1][0] = bad;
                cases.push((format!("j[1][0] = {bad}"), jb, w, u_min, u_max));
                for (what, j, w, lo, hi) in cases {
                    for (name, (u, status)) in [
                        ("redistribute", g::redistribute(&j, &w, lo, hi)),
                        (
                            "redistribute_closed_form",
                            g::redistribute_closed_form(&j, &w, lo, hi),
                        ),
                    ] {
                        assert_eq!(status, degenerate, "{name}: {what}: status {status}");
                        for (i, ui) in u.iter().enumerate() {
                            assert_eq!(ui.to_bits(), lo.to_bits(), "{name}: {what}: u[{i}] = {ui}");
                        }
                    }
                    let core = taut_core::redistribution::redistribute(
                        &j,
                        &w,
                        lo,
                        hi,
                        &g::REDISTRIBUTION_WEIGHTS,
                        &mut ActiveSet::new(),
                    );
                    assert_eq!(
                        core.status,
                        RedistributionStatus::Degenerate,
                        "core: {what}"
                    );
                }
            }
        }
    };
}

robot_case!(paper_config1_non_finite_input_is_degenerate, paper_config1);
robot_case!(paper_config2_non_finite_input_is_degenerate, paper_config2);
robot_case!(spatial_7_non_finite_input_is_degenerate, spatial_7);
