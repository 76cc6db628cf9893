//! Degrees of freedom: which of the six pose coordinates `(x, y, z, α, β, γ)` a robot moves.

/// Index of each full-pose coordinate in `x = [p; θ] = (x, y, z, α, β, γ)`.
pub mod coord {
    /// Position along the world x axis.
    pub const X: usize = 0;
    /// Position along the world y axis.
    pub const Y: usize = 1;
    /// Position along the world z axis (up).
    pub const Z: usize = 2;
    /// Roll α about x.
    pub const ALPHA: usize = 3;
    /// Pitch β about y.
    pub const BETA: usize = 4;
    /// Yaw γ about z.
    pub const GAMMA: usize = 5;
}

/// The generalized coordinates a robot uses; the others stay fixed at zero.
///
/// A planar robot is the spatial model with the inactive coordinates held at zero
/// (controller-math.md, "Conventions").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Dof {
    /// Motion in the x–z plane: `(x, z, β)`, n = 3 (the paper's robot).
    PlanarXz,
    /// Full spatial motion: `(x, y, z, α, β, γ)`, n = 6.
    Spatial,
}

impl Dof {
    /// Indices into the full pose `(x, y, z, α, β, γ)` of the active coordinates, in order.
    pub const fn active(self) -> &'static [usize] {
        match self {
            Dof::PlanarXz => &[coord::X, coord::Z, coord::BETA],
            Dof::Spatial => &[
                coord::X,
                coord::Y,
                coord::Z,
                coord::ALPHA,
                coord::BETA,
                coord::GAMMA,
            ],
        }
    }

    /// Number of generalized coordinates n.
    pub const fn n(self) -> usize {
        self.active().len()
    }

    /// The name used in robot descriptions (`dof = "planar-xz"`).
    pub const fn name(self) -> &'static str {
        match self {
            Dof::PlanarXz => "planar-xz",
            Dof::Spatial => "spatial",
        }
    }

    /// Parses a description name; `None` for an unknown one.
    pub fn from_name(name: &str) -> Option<Dof> {
        match name {
            "planar-xz" => Some(Dof::PlanarXz),
            "spatial" => Some(Dof::Spatial),
            _ => None,
        }
    }

    /// Short names of the active coordinates, for tables and plots.
    pub const fn coordinate_names(self) -> &'static [&'static str] {
        match self {
            Dof::PlanarXz => &["x", "z", "beta"],
            Dof::Spatial => &["x", "y", "z", "alpha", "beta", "gamma"],
        }
    }

    /// Whether active coordinate `k` is an angle (radians) rather than a length (metres).
    pub const fn is_angle(self, k: usize) -> bool {
        self.active()[k] >= coord::ALPHA
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn planar_robot_moves_x_z_and_pitch() {
        assert_eq!(Dof::PlanarXz.active(), &[0, 2, 4]);
        assert_eq!(Dof::PlanarXz.n(), 3);
        assert!(Dof::PlanarXz.is_angle(2));
        assert!(!Dof::PlanarXz.is_angle(1));
    }

    #[test]
    fn names_round_trip() {
        for dof in [Dof::PlanarXz, Dof::Spatial] {
            assert_eq!(Dof::from_name(dof.name()), Some(dof));
        }
        assert_eq!(Dof::from_name("planar"), None);
    }
}
