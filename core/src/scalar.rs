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

/// `|v|` (clears the sign bit, so `abs(-0.0)` is `0.0` and NaN stays NaN).
#[inline]
pub fn abs(v: f64) -> f64 {
    f64::from_bits(v.to_bits() & !(1u64 << 63))
}

/// The smaller of `a` and `b`; if one is NaN, the other (as `f64::min`).
#[inline]
pub fn min(a: f64, b: f64) -> f64 {
    a.min(b)
}

/// The larger of `a` and `b`; if one is NaN, the other (as `f64::max`).
#[inline]
pub fn max(a: f64, b: f64) -> f64 {
    a.max(b)
}

/// `then` if `cond > 0`, else `otherwise` (NaN selects `otherwise`): the branch-free
/// `Select` of generated code.
#[inline]
pub fn select(cond: f64, then: f64, otherwise: f64) -> f64 {
    if cond > 0.0 { then } else { otherwise }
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

    #[test]
    fn abs_min_max_select_follow_the_ir_semantics() {
        assert_eq!(abs(-2.5), 2.5);
        assert_eq!(abs(-0.0).to_bits(), 0.0f64.to_bits());
        assert!(abs(f64::NAN).is_nan());
        assert_eq!(min(1.0, f64::NAN), 1.0);
        assert_eq!(max(f64::NAN, 2.0), 2.0);
        assert_eq!((min(1.0, 2.0), max(1.0, 2.0)), (1.0, 2.0));
        assert_eq!(select(1.0, 3.0, 4.0), 3.0);
        assert_eq!(select(0.0, 3.0, 4.0), 4.0);
        assert_eq!(select(f64::NAN, 3.0, 4.0), 4.0);
    }
}
