//! How hard the body can be pushed at a pose: the largest external force (or moment) per
//! coordinate the cables hold at rest within `[u_min, u_max]`.
//!
//! At rest eq. (5) is `−Jᵀu = G + T_d`, and an external push `F` along coordinate k is
//! `T_d = −F e_k`, so the pose holds the push when `G − F e_k` is wrench-feasible. The
//! wrench-feasible set is a convex polytope (the image of the force box), so along the line
//! `G − F e_k` it is one interval: its ends, found by bisection, are the push capacity in
//! the two directions. A larger push cannot be held where the body is: the body yields
//! (the robust mode's compliance, or the redistribution's fallback when the compliance asks
//! for a pose the cables cannot hold) until a pose holds it. A push `F` at a distance `r`
//! from the centre of mass adds a moment `F r`: on a robot whose cables pass close to the
//! centre of mass that moment, not the force, is what runs out first (the paper's
//! configuration 1 holds 0.96 N·m of pitch at home, a 20 N push 48 mm off centre;
//! scenarios/README.md, "Off-centre pushes").

use crate::Robot;
use crate::dynamics::static_wrench;
use crate::kinematics::jacobian;
use crate::redistribution::is_wrench_feasible;
use crate::workspace::feasible_with_one_redundant_cable;
use nalgebra::{DMatrix, DVector};

/// Relative resolution of the capacities (bisection stops below it).
const RESOLUTION: f64 = 1e-6;

/// The push one coordinate holds at a pose, in SI units (N for a length, N·m for an angle).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PushCapacity {
    /// The largest push along +k the cables hold (≥ 0; 0 when the pose holds none).
    pub positive: f64,
    /// The largest push along −k, as a magnitude (≥ 0).
    pub negative: f64,
}

/// The push capacity of every generalized coordinate at the coordinates `q` (the body at
/// rest), or `None` when the pose cannot hold even the body's weight.
///
/// Exact for redundancy 1 (the closed-form feasibility of
/// [`feasible_with_one_redundant_cable`]), through the QP otherwise; each end to
/// [`RESOLUTION`] relative to the bound it is searched in, `m u_max` for forces and
/// `m u_max` times the farthest attachment for moments (no push beyond it can be held).
pub fn push_capacity(robot: &Robot, q: &[f64]) -> Option<Vec<PushCapacity>> {
    let j = jacobian(robot, q);
    let g = static_wrench(robot, q);
    let holds = |k: usize, push: f64| -> bool {
        let mut w = g.clone();
        w[k] -= push;
        feasible(robot, &j, &w)
    };
    if !holds(0, 0.0) {
        return None;
    }
    let m = robot.m() as f64;
    let reach = robot
        .cables
        .iter()
        .map(|c| c.attachment.iter().map(|v| v * v).sum::<f64>().sqrt())
        .fold(0.0, f64::max);
    Some(
        (0..robot.n())
            .map(|k| {
                let bound = if robot.dof.is_angle(k) {
                    m * robot.limits.u_max * reach
                } else {
                    m * robot.limits.u_max
                };
                PushCapacity {
                    positive: largest_held(|f| holds(k, f), bound),
                    negative: largest_held(|f| holds(k, -f), bound),
                }
            })
            .collect(),
    )
}

/// Step of the tilt scan (rad): 0.05°.
const TILT_STEP: f64 = 0.05 * std::f64::consts::PI / 180.0;
/// How far the tilt scan looks on each side (rad): 45°.
const TILT_REACH: f64 = std::f64::consts::FRAC_PI_4;

/// For every angle coordinate, the range of that angle around `q` (the others held) in
/// which the cables hold the body's weight at rest within the limits: `(k, below, above)`,
/// the angle's least and largest value (rad), scanned in steps of 0.05° up to 45° each
/// way (the contiguous range around `q`; 45° means "at least"). Empty for a robot
/// without angle coordinates, and `below = above = q[k]` when even `q` cannot hold it.
/// A moment pushes the body to where the cables can hold it, so this is also how far a
/// released body may swing before it reaches a pose they cannot (configuration 1 of the
/// paper's robot: ±1.1° of pitch; scenarios/README.md, "Off-centre pushes").
pub fn tilt_range(robot: &Robot, q: &[f64]) -> Vec<(usize, f64, f64)> {
    let holds = |k: usize, angle: f64| -> bool {
        let mut p = q.to_vec();
        p[k] = angle;
        let w = static_wrench(robot, &p);
        feasible(robot, &jacobian(robot, &p), &w)
    };
    (0..robot.n())
        .filter(|&k| robot.dof.is_angle(k))
        .map(|k| {
            if !holds(k, q[k]) {
                return (k, q[k], q[k]);
            }
            let steps = (TILT_REACH / TILT_STEP).round() as usize;
            // The last angle held, scanning away from q[k] in the direction `sign`.
            let reach = |sign: f64| -> f64 {
                (1..=steps)
                    .map(|i| q[k] + sign * i as f64 * TILT_STEP)
                    .take_while(|&a| holds(k, a))
                    .last()
                    .unwrap_or(q[k])
            };
            (k, reach(-1.0), reach(1.0))
        })
        .collect()
}

fn feasible(robot: &Robot, j: &DMatrix<f64>, w: &DVector<f64>) -> bool {
    if robot.redundancy() == 1 {
        feasible_with_one_redundant_cable(j, w, robot.limits)
    } else {
        is_wrench_feasible(j, w, robot.limits)
    }
}

/// The largest `f` in `[0, bound]` with `held(f)`, for a `held` that is true on an interval
/// starting at 0 (checked by the caller).
fn largest_held(held: impl Fn(f64) -> bool, bound: f64) -> f64 {
    if bound.is_nan() || bound <= 0.0 || held(bound) {
        return bound.max(0.0);
    }
    let (mut lo, mut hi) = (0.0, bound);
    while hi - lo > RESOLUTION * bound {
        let mid = 0.5 * (lo + hi);
        if held(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn robot(name: &str) -> Robot {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../robots")
            .join(format!("{name}.toml"));
        crate::load(&path).unwrap()
    }

    /// Just inside each end the push is held, just outside it is not; on the paper's
    /// configuration 1 the pitch runs out first: < 1 N·m either way (a 20 N push 50 mm
    /// off the centre of mass), while a 20 N push through it is held.
    #[test]
    fn each_end_is_the_edge_of_what_the_cables_hold() {
        for name in [
            "paper-config1",
            "paper-config2",
            "planar-6",
            "spatial-cube8",
        ] {
            let r = robot(name);
            let q = r.home_coordinates();
            let caps = push_capacity(&r, &q).expect("home holds the weight");
            let j = jacobian(&r, &q);
            let g = static_wrench(&r, &q);
            for (k, c) in caps.iter().enumerate() {
                for (sign, end) in [(1.0, c.positive), (-1.0, c.negative)] {
                    assert!(end > 0.0, "{name} coordinate {k}: {c:?}");
                    let at = |f: f64| {
                        let mut w = g.clone();
                        w[k] -= sign * f;
                        feasible(&r, &j, &w)
                    };
                    assert!(at(end * (1.0 - 1e-4)), "{name} {k} {sign}: {end}");
                    assert!(!at(end * (1.0 + 1e-3)), "{name} {k} {sign}: {end}");
                }
            }
            eprintln!("{name}: {caps:?}");
        }
        let r = robot("paper-config1");
        let caps = push_capacity(&r, &r.home_coordinates()).unwrap();
        assert!(
            caps[0].positive > 20.0 && caps[0].negative > 20.0,
            "{caps:?}"
        );
        assert!(caps[2].positive < 1.0 && caps[2].negative < 1.0, "{caps:?}");
    }

    /// Configuration 1 holds its body at home only within about ±1.1° of pitch (the band
    /// at zero moment of scenarios/README.md); configuration 2, with its wider frame,
    /// more; spatial-cube8 every angle by more than 10°.
    #[test]
    fn the_tilt_range_is_where_the_weight_is_held() {
        let deg = 180.0 / std::f64::consts::PI;
        let r = robot("paper-config1");
        let q = r.home_coordinates();
        let t = tilt_range(&r, &q);
        assert_eq!(t.len(), 1);
        let (k, lo, hi) = t[0];
        eprintln!("config1 pitch {:.2}…{:.2}°", lo * deg, hi * deg);
        assert_eq!(k, 2);
        assert!(
            (hi * deg - 1.1).abs() < 0.1 && (lo * deg + 1.1).abs() < 0.1,
            "{t:?}"
        );
        // Just beyond each end the weight is not held.
        for end in [lo - 2.0 * TILT_STEP, hi + 2.0 * TILT_STEP] {
            let mut p = q.clone();
            p[k] = end;
            assert!(!feasible(&r, &jacobian(&r, &p), &static_wrench(&r, &p)));
        }
        let c2 = robot("paper-config2");
        let (_, lo2, hi2) = tilt_range(&c2, &c2.home_coordinates())[0];
        assert!(hi2 > hi && lo2 < lo, "{lo2} {hi2}");
        let cube = robot("spatial-cube8");
        let t = tilt_range(&cube, &cube.home_coordinates());
        assert_eq!(t.len(), 3);
        for (_, lo, hi) in t {
            assert!(hi * deg > 10.0 && lo * deg < -10.0, "{lo} {hi}");
        }
    }

    /// A pose that cannot hold the weight has no capacity.
    #[test]
    fn a_pose_that_cannot_hold_the_weight_has_none() {
        let r = robot("paper-config1");
        let mut q = r.home_coordinates();
        q[0] += 0.3; // far outside the 12 cm wide feasible band at the home height
        assert!(push_capacity(&r, &q).is_none());
    }
}
