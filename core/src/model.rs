//! A generated robot model behind an object-safe trait, for code that picks the robot at
//! run time (`taut check`, the simulator, tests).
//!
//! Each generated module (`taut_generated::paper_config1`, …) has fixed-size functions
//! (`cable_lengths(q: &[f64; N]) -> [f64; M]`) and a unit struct `Model` implementing
//! [`RobotModel`] with slice-based adapters around them. The adapters check every slice
//! length and return a [`DimensionError`] instead of panicking; matrices are written
//! row-major. `taut_generated::by_name` returns a `&'static dyn RobotModel`.

use core::fmt;

/// A slice passed to a [`RobotModel`] method has the wrong length.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DimensionError {
    /// The argument's name (`q`, `qd`, `lengths`, `out`, …).
    pub argument: &'static str,
    /// The length it must have.
    pub expected: usize,
    /// The length it had.
    pub actual: usize,
}

impl fmt::Display for DimensionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "`{}` has {} entries, expected {}",
            self.argument, self.actual, self.expected
        )
    }
}

impl core::error::Error for DimensionError {}

/// One robot's generated kinematics and dynamics, with run-time dimensions.
///
/// `q`, `qd` have [`n`](Self::n) entries; `lengths`, `ld` have [`m`](Self::m). Every method
/// checks all lengths before writing `out`, leaves `out` untouched on error and never
/// panics. Matrices are written row-major: `out[i * cols + j]`.
pub trait RobotModel: Sync {
    /// The robot's name in its description (`paper-config1`).
    fn name(&self) -> &'static str;

    /// Number of generalized coordinates n.
    fn n(&self) -> usize;

    /// Number of cables m.
    fn m(&self) -> usize;

    /// Redundancy m − n.
    fn redundancy(&self) -> usize {
        self.m().saturating_sub(self.n())
    }

    /// Cable lengths `l(q)` into `out` (m entries).
    fn cable_lengths(&self, q: &[f64], out: &mut [f64]) -> Result<(), DimensionError>;

    /// The Jacobian J (`l̇ = J q̇`) into `out` (m × n, row-major).
    fn jacobian(&self, q: &[f64], out: &mut [f64]) -> Result<(), DimensionError>;

    /// Its time derivative J̇ along `qd` into `out` (m × n, row-major).
    fn jacobian_rate(&self, q: &[f64], qd: &[f64], out: &mut [f64]) -> Result<(), DimensionError>;

    /// The inertia matrix M into `out` (n × n, row-major).
    fn mass_matrix(&self, q: &[f64], out: &mut [f64]) -> Result<(), DimensionError>;

    /// The Coriolis/centrifugal matrix C into `out` (n × n, row-major).
    fn coriolis(&self, q: &[f64], qd: &[f64], out: &mut [f64]) -> Result<(), DimensionError>;

    /// The gravity load G into `out` (n entries).
    fn gravity(&self, q: &[f64], out: &mut [f64]) -> Result<(), DimensionError>;

    /// A vector spanning the null space of Jᵀ into `out` (m entries) and `true`, when the
    /// redundancy is 1; otherwise `false` and `out` untouched.
    fn null_space(&self, q: &[f64], out: &mut [f64]) -> Result<bool, DimensionError>;

    /// The pose that has cable lengths `lengths`, by a fixed number of Gauss–Newton steps
    /// warm-started from `initial`, into `out` (n entries).
    fn forward_kinematics(
        &self,
        lengths: &[f64],
        initial: &[f64],
        out: &mut [f64],
    ) -> Result<(), DimensionError>;

    /// The coordinate rates that best explain the cable rates `ld` at `q` (least squares),
    /// into `out` (n entries).
    fn velocity(&self, q: &[f64], ld: &[f64], out: &mut [f64]) -> Result<(), DimensionError>;
}

/// `s` as a fixed-size array, or the error naming `argument`.
#[inline]
pub fn vector<'a, const K: usize>(
    s: &'a [f64],
    argument: &'static str,
) -> Result<&'a [f64; K], DimensionError> {
    s.try_into().map_err(|_| DimensionError {
        argument,
        expected: K,
        actual: s.len(),
    })
}

/// Checks that `s` has `expected` entries.
#[inline]
pub fn check(s: &[f64], argument: &'static str, expected: usize) -> Result<(), DimensionError> {
    if s.len() == expected {
        Ok(())
    } else {
        Err(DimensionError {
            argument,
            expected,
            actual: s.len(),
        })
    }
}

/// Copies `v` into `out` (argument name `out`) if the lengths agree.
#[inline]
pub fn write_vector<const K: usize>(out: &mut [f64], v: &[f64; K]) -> Result<(), DimensionError> {
    check(out, "out", K)?;
    out.copy_from_slice(v);
    Ok(())
}

/// Copies the `R × C` matrix `v` into `out`, row-major, if `out` has `R · C` entries.
#[inline]
pub fn write_matrix<const R: usize, const C: usize>(
    out: &mut [f64],
    v: &[[f64; C]; R],
) -> Result<(), DimensionError> {
    check(out, "out", R * C)?;
    for (o, x) in out.iter_mut().zip(v.iter().flatten()) {
        *o = *x;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_wrong_length_names_the_argument_and_leaves_out_untouched() {
        let q = [1.0, 2.0];
        assert_eq!(
            vector::<3>(&q, "q"),
            Err(DimensionError {
                argument: "q",
                expected: 3,
                actual: 2
            })
        );
        let mut out = [7.0; 3];
        let err = write_matrix(&mut out, &[[1.0, 2.0], [3.0, 4.0]]).unwrap_err();
        assert_eq!((err.argument, err.expected, err.actual), ("out", 4, 3));
        assert_eq!(out, [7.0; 3]);
    }

    #[test]
    fn matrices_are_written_row_major() {
        let mut out = [0.0; 6];
        write_matrix(&mut out, &[[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]).unwrap();
        assert_eq!(out, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let mut out = [0.0; 2];
        write_vector(&mut out, &[8.0, 9.0]).unwrap();
        assert_eq!(out, [8.0, 9.0]);
        assert!(check(&out, "out", 2).is_ok());
    }
}
