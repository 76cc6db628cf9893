//! Elementary functions for `no_std` generated code.
//!
//! `core` has no `sqrt`/`sin`/`cos` without `std`; these come from `libm` (the Rust port of
//! musl's libm), the same on every platform, which keeps generated code deterministic
//! across machines (and lets an ST interpreter reproduce it bit for bit).

/// Square root (correctly rounded, IEEE 754).
#[inline]
pub fn sqrt(x: f64) -> f64 {
    libm::sqrt(x)
}

/// Sine.
#[inline]
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}

/// Cosine.
#[inline]
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}

#[cfg(test)]
mod tests {
    #[test]
    fn elementary_functions_agree_with_known_values() {
        assert_eq!(super::sqrt(2.25), 1.5);
        assert!((super::sin(core::f64::consts::FRAC_PI_6) - 0.5).abs() < 1e-16);
        assert!((super::cos(core::f64::consts::FRAC_PI_3) - 0.5).abs() < 1e-15);
        assert!(super::sqrt(-1.0).is_nan());
    }
}
