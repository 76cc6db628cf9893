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

/// Exponential `eˣ`.
#[inline]
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// Natural logarithm (NaN for negative x, −∞ for 0).
#[inline]
pub fn ln(x: f64) -> f64 {
    libm::log(x)
}

/// Sine and cosine of the same angle at once: `(sin x, cos x)`, sharing the argument
/// reduction. Bit-identical to [`sin`] and [`cos`] (tested), about 40 % cheaper than both.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

#[cfg(test)]
mod tests {
    #[test]
    fn sin_cos_is_bit_identical_to_sin_and_cos() {
        // A deterministic sweep over the angles a robot sees and far beyond.
        let mut x = -1.0e4_f64;
        while x < 1.0e4 {
            let (s, c) = super::sin_cos(x);
            assert_eq!(s.to_bits(), super::sin(x).to_bits(), "sin({x})");
            assert_eq!(c.to_bits(), super::cos(x).to_bits(), "cos({x})");
            x += 0.012_345_678_9;
        }
        for x in [
            0.0,
            -0.0,
            1e-300,
            core::f64::consts::PI,
            1e22,
            f64::NAN,
            f64::INFINITY,
        ] {
            let (s, c) = super::sin_cos(x);
            assert_eq!(s.to_bits(), super::sin(x).to_bits(), "sin({x})");
            assert_eq!(c.to_bits(), super::cos(x).to_bits(), "cos({x})");
        }
    }

    #[test]
    fn elementary_functions_agree_with_known_values() {
        assert_eq!(super::sqrt(2.25), 1.5);
        assert!((super::sin(core::f64::consts::FRAC_PI_6) - 0.5).abs() < 1e-16);
        assert!((super::cos(core::f64::consts::FRAC_PI_3) - 0.5).abs() < 1e-15);
        assert!(super::sqrt(-1.0).is_nan());
    }
}
