//! Scalar helpers shared by generated code and the reference implementations.
//!
//! They never panic and never return NaN for finite input.

/// `sign(v)`: −1, 0 or +1 (0 for 0 and for NaN, so a bad input cannot propagate as NaN).
#[inline]
pub fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Clamps `v` into `[lo, hi]` (assumes `lo <= hi`); NaN maps to `lo`.
#[inline]
pub fn clamp(v: f64, lo: f64, hi: f64) -> f64 {
    if v > hi {
        hi
    } else if v >= lo {
        v
    } else {
        lo
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sign_of_nan_is_zero() {
        assert_eq!(sign(f64::NAN), 0.0);
        assert_eq!(sign(-3.0), -1.0);
        assert_eq!(sign(2.0), 1.0);
        assert_eq!(sign(0.0), 0.0);
    }

    #[test]
    fn clamp_keeps_inside_and_maps_nan_to_lower_bound() {
        assert_eq!(clamp(5.0, 0.0, 1.0), 1.0);
        assert_eq!(clamp(-5.0, 0.0, 1.0), 0.0);
        assert_eq!(clamp(0.5, 0.0, 1.0), 0.5);
        assert_eq!(clamp(f64::NAN, 0.0, 1.0), 0.0);
    }
}
