//! Sensor conversion shared by every backend: cable length from the motor encoder,
//! corrected for the cable's elastic stretch with the load cell.
//!
//! A motor encoder counts the cable the winch has paid out, the *unstretched* length
//! `l0`; the span between anchor and body is longer by the stretch. With the linear
//! elastic cable of the plant and of the description (`u = EA/l0 · (l − l0)`) the span is
//!
//! ```text
//! l = l0 · (1 + u/EA)
//! ```
//!
//! The encoders are zeroed at the home pose, where they are set to read the home span
//! `l_h` under the home tension `u_h`, so `l_enc = l0 + (l_h − l0_h)` with
//! `l0_h = l_h · EA/(EA + u_h)`, and the span follows exactly as
//!
//! ```text
//! l = (l_enc − l_h · u_h/(EA + u_h)) · (1 + u/EA)
//! ```
//!
//! with `u` the load-cell reading. Without this correction forward kinematics sees every
//! change of tension as motion: on the paper's robot (EA = 20 kN, moment arms of 9 and
//! 22 mm) a few newtons read as degrees of pitch (see `docs/decisions/0002-stretch-compensation.md`).

/// The stretch correction of one robot, fixed when the encoders are zeroed at home.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StretchCompensation<const M: usize> {
    /// `l_h · u_h/(EA + u_h)` per cable: the stretch at home, m.
    home_stretch: [f64; M],
    /// Axial stiffness EA, N.
    axial_stiffness: f64,
}

impl<const M: usize> StretchCompensation<M> {
    /// The correction for encoders zeroed to read `home_lengths` (m) under the load-cell
    /// readings `home_forces` (N), with cables of axial stiffness `axial_stiffness` (N).
    /// A non-positive or non-finite stiffness disables the correction (rigid cables).
    pub fn zeroed_at(home_lengths: [f64; M], home_forces: [f64; M], axial_stiffness: f64) -> Self {
        let ea = if axial_stiffness.is_finite() && axial_stiffness > 0.0 {
            axial_stiffness
        } else {
            f64::INFINITY
        };
        let home_stretch = core::array::from_fn(|i| {
            let u = home_forces[i].max(0.0);
            if ea.is_finite() {
                home_lengths[i] * u / (ea + u)
            } else {
                0.0
            }
        });
        StretchCompensation {
            home_stretch,
            axial_stiffness: ea,
        }
    }

    /// Replaces the encoder lengths `lengths` (m) by the stretched spans, using the
    /// load-cell readings `forces` (N; negative readings, noise on a slack cable, count
    /// as 0).
    pub fn apply(&self, lengths: &mut [f64; M], forces: &[f64; M]) {
        if !self.axial_stiffness.is_finite() {
            return;
        }
        for i in 0..M {
            let u = forces[i].max(0.0);
            lengths[i] = (lengths[i] - self.home_stretch[i]) * (1.0 + u / self.axial_stiffness);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_the_span_of_an_elastic_cable() {
        let ea = 20_000.0;
        // Home: span 0.7 m under 66 N; unstretched 0.7·EA/(EA + 66).
        let (l_h, u_h) = (0.7, 66.0);
        let l0_h = l_h * ea / (ea + u_h);
        let comp = StretchCompensation::<1>::zeroed_at([l_h], [u_h], ea);
        // Later: the winch paid out 12 mm more, the tension is 100 N.
        let l0 = l0_h + 0.012;
        let u = 100.0;
        let span = l0 * (1.0 + u / ea);
        let mut l = [l0 + (l_h - l0_h)]; // what the encoder reads
        comp.apply(&mut l, &[u]);
        assert!((l[0] - span).abs() < 1e-15, "{} vs {span}", l[0]);
        // At home it changes nothing.
        let mut l = [l_h];
        comp.apply(&mut l, &[u_h]);
        assert!((l[0] - l_h).abs() < 1e-15);
    }

    #[test]
    fn rigid_cables_leave_the_encoder_length() {
        let comp = StretchCompensation::<2>::zeroed_at([1.0, 2.0], [10.0, 20.0], f64::INFINITY);
        let mut l = [1.5, 2.5];
        comp.apply(&mut l, &[50.0, 60.0]);
        assert_eq!(l, [1.5, 2.5]);
    }
}
