//! The wrench-feasible workspace, sampled on a grid (the paper's Fig. 4).
//!
//! A pose is wrench-feasible for the static load when some cable forces inside
//! `[u_min, u_max]` hold the body there: `−Jᵀu = G` has a solution in the box.
//! The grid is a plane through the home pose at a fixed orientation: the x–z plane (at the
//! home y) for every robot, which is the whole workspace of a planar-xz robot and the
//! front slice of a spatial one.

use crate::dynamics::static_wrench;
use crate::kinematics::{cable_states, jacobian};
use crate::redistribution::is_wrench_feasible;
use crate::robot::{Limits, Robot};
use nalgebra::{DMatrix, DVector};

/// Work one workspace map may do, in cable-samples: the sum over samples of
/// [`sample_cost`]. About 10 s for the 12-cable robot at 160 × 160 (its QP is the costly
/// case); `taut check` coarsens its grid to stay inside it ([`max_samples`]).
pub const WORKSPACE_BUDGET: f64 = 4e6;

/// The relative cost of one workspace sample of `robot`: m for redundancy 1 (closed
/// form, [`feasible_with_one_redundant_cable`]), m² otherwise (a quadratic program whose
/// time grows about with the square of the cable count, measured on 8 and 12 cables).
pub fn sample_cost(robot: &Robot) -> f64 {
    let m = robot.m() as f64;
    if robot.redundancy() == 1 { m } else { m * m }
}

/// The most grid samples a map of `robot` may have within [`WORKSPACE_BUDGET`] (at least
/// 4, the smallest grid).
pub fn max_samples(robot: &Robot) -> usize {
    ((WORKSPACE_BUDGET / sample_cost(robot).max(1.0)).floor() as usize).max(4)
}

/// Where and how finely to sample.
#[derive(Clone, Debug, PartialEq)]
pub struct WorkspaceGrid {
    /// Orientation `(α, β, γ)` held on the whole grid, rad (inactive angles are ignored).
    pub orientation: [f64; 3],
    /// Range of x sampled, m.
    pub x_range: (f64, f64),
    /// Range of z sampled, m.
    pub z_range: (f64, f64),
    /// Number of samples along x.
    pub nx: usize,
    /// Number of samples along z.
    pub nz: usize,
}

impl WorkspaceGrid {
    /// The robot's workspace box ([`Robot::workspace_box`]: the anchors' bounding box down
    /// to the floor) in x and z, sampled at `nx × nz` points.
    pub fn over_frame(robot: &Robot, orientation: [f64; 3], nx: usize, nz: usize) -> Self {
        let (lo, hi) = robot.workspace_box();
        let (x0, x1, z0, z1) = (lo[0], hi[0], lo[2], hi[2]);
        WorkspaceGrid {
            orientation,
            x_range: (x0, x1),
            z_range: (z0, z1),
            nx: nx.max(2),
            nz: nz.max(2),
        }
    }

    /// Sample `i` of `n` evenly spaced over `range`, cell centres (never on the frame).
    fn sample(range: (f64, f64), i: usize, n: usize) -> f64 {
        range.0 + (range.1 - range.0) * (i as f64 + 0.5) / n as f64
    }

    /// The x coordinate of column `i`.
    pub fn x(&self, i: usize) -> f64 {
        Self::sample(self.x_range, i, self.nx)
    }

    /// The z coordinate of row `k`.
    pub fn z(&self, k: usize) -> f64 {
        Self::sample(self.z_range, k, self.nz)
    }

    /// Width of one cell along x, m.
    pub fn dx(&self) -> f64 {
        (self.x_range.1 - self.x_range.0) / self.nx as f64
    }

    /// Height of one cell along z, m.
    pub fn dz(&self) -> f64 {
        (self.z_range.1 - self.z_range.0) / self.nz as f64
    }
}

/// The sampled workspace: `feasible[k * nx + i]` for column i (x) and row k (z).
#[derive(Clone, Debug, PartialEq)]
pub struct WorkspaceMap {
    /// The grid that was sampled.
    pub grid: WorkspaceGrid,
    /// Row-major (z rows, x columns) feasibility flags.
    pub feasible: Vec<bool>,
}

impl WorkspaceMap {
    /// Whether sample (i, k) is feasible.
    pub fn is_feasible(&self, i: usize, k: usize) -> bool {
        self.feasible[k * self.grid.nx + i]
    }

    /// Number of feasible samples.
    pub fn feasible_count(&self) -> usize {
        self.feasible.iter().filter(|&&f| f).count()
    }

    /// Fraction of the sampled plane that is feasible.
    pub fn feasible_fraction(&self) -> f64 {
        self.feasible_count() as f64 / self.feasible.len() as f64
    }

    /// Bounding box `(x_min, x_max, z_min, z_max)` of the feasible cells (cell edges), if any.
    pub fn feasible_bounds(&self) -> Option<(f64, f64, f64, f64)> {
        let g = &self.grid;
        let mut bounds: Option<(f64, f64, f64, f64)> = None;
        for k in 0..g.nz {
            for i in 0..g.nx {
                if self.is_feasible(i, k) {
                    let (x, z) = (g.x(i), g.z(k));
                    let (hx, hz) = (g.dx() / 2.0, g.dz() / 2.0);
                    let b = bounds.get_or_insert((x - hx, x + hx, z - hz, z + hz));
                    b.0 = b.0.min(x - hx);
                    b.1 = b.1.max(x + hx);
                    b.2 = b.2.min(z - hz);
                    b.3 = b.3.max(z + hz);
                }
            }
        }
        bounds
    }

    /// The feasible x interval (cell edges) of the row nearest height `z`, if that row has
    /// feasible cells: the width of the workspace at that height.
    pub fn feasible_x_interval_at(&self, z: f64) -> Option<(f64, f64)> {
        let g = &self.grid;
        let k = (0..g.nz).min_by(|&a, &b| (g.z(a) - z).abs().total_cmp(&(g.z(b) - z).abs()))?;
        let cols: Vec<usize> = (0..g.nx).filter(|&i| self.is_feasible(i, k)).collect();
        let (first, last) = (*cols.first()?, *cols.last()?);
        Some((g.x(first) - g.dx() / 2.0, g.x(last) + g.dx() / 2.0))
    }
}

/// The full pose at grid point `(x, z)`: home y, the grid's orientation, inactive
/// coordinates zero.
pub fn grid_pose(robot: &Robot, grid: &WorkspaceGrid, x: f64, z: f64) -> [f64; 6] {
    let mut pose = [
        x,
        robot.home[1],
        z,
        grid.orientation[0],
        grid.orientation[1],
        grid.orientation[2],
    ];
    // Keep only what the robot can move.
    let active = robot.dof.active();
    for (k, v) in pose.iter_mut().enumerate() {
        if !active.contains(&k) {
            *v = 0.0;
        }
    }
    pose
}

/// Whether the robot can hold the static load at `pose` with forces in its limits.
///
/// Also false where a cable has (nearly) zero length, where an attachment point would lie
/// outside the workspace box ([`Robot::workspace_box`]), or where J loses rank.
pub fn pose_is_feasible(robot: &Robot, pose: &[f64; 6]) -> bool {
    let states = cable_states(robot, pose);
    if states.iter().any(|s| s.length < 1e-6) {
        return false;
    }
    let (lo, hi) = robot.workspace_box();
    let inside = states.iter().all(|s| {
        (0..3).all(|k| {
            s.attachment_world[k] >= lo[k] - 1e-12 && s.attachment_world[k] <= hi[k] + 1e-12
        })
    });
    if !inside {
        return false;
    }
    let q = robot.coordinates(pose);
    let j = jacobian(robot, &q);
    let w = static_wrench(robot, &q);
    if robot.redundancy() == 1 {
        feasible_with_one_redundant_cable(&j, &w, robot.limits)
    } else {
        is_wrench_feasible(&j, &w, robot.limits)
    }
}

/// Exact wrench feasibility for redundancy 1 (m = n + 1), without a QP.
///
/// Every solution of `−Jᵀu = w` is `u = u_p + λ·v` with `u_p` the least-norm solution and
/// `v` spanning null(Jᵀ) (the generalized cross product of the columns of J: `v_i` is
/// `(−1)^i` times the determinant of J without row i). Each box constraint
/// `u_min ≤ u_p,i + λ v_i ≤ u_max` bounds λ; the pose is feasible when the bounds meet.
/// Agrees with [`is_wrench_feasible`] (tested); a thousand times cheaper, which is what a
/// fine grid needs.
pub fn feasible_with_one_redundant_cable(
    j: &DMatrix<f64>,
    w: &DVector<f64>,
    limits: Limits,
) -> bool {
    let (m, n) = j.shape();
    if m != n + 1 {
        return is_wrench_feasible(j, w, limits);
    }
    let jt = j.transpose();
    let Some(u_p) = (&jt * j).clone().cholesky().map(|c| -(j * c.solve(w))) else {
        return false; // J rank-deficient: no unique wrench map, not a usable pose.
    };
    let v = DVector::from_fn(m, |i, _| {
        let minor = j.clone().remove_row(i);
        let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
        sign * minor.determinant()
    });
    let scale = v.amax();
    if scale.is_nan() || scale <= 0.0 || !u_p.iter().all(|x| x.is_finite()) {
        return false;
    }
    let v = v / scale;
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    // Same tolerance as the QP's wrench check, on the forces.
    let tol = 1e-9 * limits.u_max.max(1.0);
    for i in 0..m {
        let (a, b) = (limits.u_min - u_p[i], limits.u_max - u_p[i]);
        if v[i].abs() < 1e-12 {
            if a > tol || b < -tol {
                return false;
            }
        } else if v[i] > 0.0 {
            lo = lo.max(a / v[i]);
            hi = hi.min(b / v[i]);
        } else {
            lo = lo.max(b / v[i]);
            hi = hi.min(a / v[i]);
        }
    }
    lo <= hi + tol
}

/// Samples the wrench-feasible workspace on `grid`.
pub fn sample(robot: &Robot, grid: &WorkspaceGrid) -> WorkspaceMap {
    let mut feasible = Vec::with_capacity(grid.nx * grid.nz);
    for k in 0..grid.nz {
        for i in 0..grid.nx {
            feasible.push(pose_is_feasible(
                robot,
                &grid_pose(robot, grid, grid.x(i), grid.z(k)),
            ));
        }
    }
    WorkspaceMap {
        grid: grid.clone(),
        feasible,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn paper_robot(name: &str) -> Robot {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../robots/{name}.toml"));
        crate::load(&path).expect("paper robot loads")
    }

    #[test]
    fn one_redundant_cable_check_agrees_with_the_qp_on_a_grid() {
        for name in ["paper-config1", "paper-config2"] {
            let robot = paper_robot(name);
            for pitch in [0.0_f64, 5.0, -12.0] {
                let grid =
                    WorkspaceGrid::over_frame(&robot, [0.0, pitch.to_radians(), 0.0], 23, 19);
                let (mut agree, mut feasible) = (0, 0);
                for k in 0..grid.nz {
                    for i in 0..grid.nx {
                        let q = robot.coordinates(&grid_pose(&robot, &grid, grid.x(i), grid.z(k)));
                        let j = jacobian(&robot, &q);
                        let w = static_wrench(&robot, &q);
                        let fast = feasible_with_one_redundant_cable(&j, &w, robot.limits);
                        let qp = is_wrench_feasible(&j, &w, robot.limits);
                        assert_eq!(fast, qp, "{name} pitch {pitch} at q = {q:?}");
                        agree += 1;
                        feasible += usize::from(qp);
                    }
                }
                assert_eq!(agree, grid.nx * grid.nz);
                if pitch == 0.0 {
                    assert!(
                        feasible > 0,
                        "{name}: some of the grid is feasible at pitch 0"
                    );
                }
            }
        }
    }

    #[test]
    fn configuration_1_is_a_narrow_band_at_pitch_zero() {
        let robot = paper_robot("paper-config1");
        let grid = WorkspaceGrid::over_frame(&robot, [0.0; 3], 220, 240);
        let map = sample(&robot, &grid);
        let (a, b) = map
            .feasible_x_interval_at(robot.home[2])
            .expect("home height feasible");
        // Symmetric about x = 0, a few centimetres to either side, far narrower than the
        // 1.099 m between the anchors.
        assert!(a < 0.0 && b > 0.0, "band [{a}, {b}] contains x = 0");
        assert!(
            (a + b).abs() <= 2.0 * grid.dx(),
            "band [{a}, {b}] is symmetric"
        );
        assert!(b - a < 0.2, "band [{a}, {b}] is narrow");
        assert!(map.feasible_fraction() < 0.15);
    }

    #[test]
    fn configuration_2_is_wider_than_configuration_1() {
        let width = |name: &str| {
            let robot = paper_robot(name);
            let map = sample(
                &robot,
                &WorkspaceGrid::over_frame(&robot, [0.0; 3], 120, 120),
            );
            let (a, b) = map
                .feasible_x_interval_at(robot.home[2])
                .expect("home height feasible");
            b - a
        };
        assert!(width("paper-config2") > 2.0 * width("paper-config1"));
    }
}
