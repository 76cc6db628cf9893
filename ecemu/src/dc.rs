//! Distributed clock unit of one emulated ESC.
//!
//! Local time of the ESC at simulated time `t` is
//! `boot + t + t·drift_ppb/10⁹ + correction`; the system time is local time plus the offset
//! register 0x0920. A write to 0x0910 (BWR/FPWR/ARMW/FRMW) feeds the time control loop: the
//! difference `written + delay(0x0928) − own system time` is stored in 0x092C (bit 31 set when the
//! local copy is smaller) and half of it (clamped to ±[`MAX_STEP_NS`]) is added to the local time,
//! so repeated FRMW/ARMW (ethercrab's static drift compensation and `tx_rx_dc`) converge the
//! clocks like the ESC's control loop does (which adjusts the clock speed instead).

/// Largest correction applied by one write to 0x0910.
pub const MAX_STEP_NS: i64 = 10_000;

/// DC state of one ESC.
#[derive(Clone, Debug)]
pub struct DcUnit {
    /// Local time at simulated time 0 (power-on skew between devices).
    pub boot_ns: u64,
    /// Drift of the local oscillator in parts per billion.
    pub drift_ppb: i64,
    /// Accumulated correction from the control loop.
    pub correction_ns: i64,
    /// Offset register 0x0920.
    pub offset: u64,
    /// Transmission delay register 0x0928.
    pub delay: u32,
    /// Last system time difference 0x092C (ESC encoding).
    pub diff_reg: u32,
    /// Next SYNC0 event in system time when cyclic operation is active.
    pub next_sync0: Option<u64>,
}

impl DcUnit {
    /// A DC unit with the given boot skew and drift.
    pub fn new(boot_ns: u64, drift_ppb: i64) -> Self {
        Self {
            boot_ns,
            drift_ppb,
            correction_ns: 0,
            offset: 0,
            delay: 0,
            diff_reg: 0,
            next_sync0: None,
        }
    }

    /// Local time at simulated time `t`.
    pub fn local(&self, t: u64) -> u64 {
        let drift = (i128::from(t) * i128::from(self.drift_ppb) / 1_000_000_000) as i64;
        self.boot_ns
            .wrapping_add(t)
            .wrapping_add(drift as u64)
            .wrapping_add(self.correction_ns as u64)
    }

    /// System time at simulated time `t`.
    pub fn system(&self, t: u64) -> u64 {
        self.local(t).wrapping_add(self.offset)
    }

    /// Time control loop input: `value` was written to 0x0910 at simulated time `t`.
    pub fn compensate(&mut self, value: u64, t: u64) {
        let received = value.wrapping_add(u64::from(self.delay));
        let diff = received.wrapping_sub(self.system(t)) as i64;
        let mag = diff.unsigned_abs().min(0x7FFF_FFFF) as u32;
        self.diff_reg = if diff > 0 { mag | 0x8000_0000 } else { mag };
        let step = (diff.saturating_add(diff.signum()) / 2).clamp(-MAX_STEP_NS, MAX_STEP_NS);
        self.correction_ns = self.correction_ns.wrapping_add(step);
    }

    /// Signed system time difference decoded from 0x092C (positive: this clock is behind).
    pub fn difference_ns(&self) -> i64 {
        let mag = i64::from(self.diff_reg & 0x7FFF_FFFF);
        if self.diff_reg & 0x8000_0000 != 0 {
            mag
        } else {
            -mag
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compensation_converges() {
        let reference = DcUnit::new(1_000, 0);
        let mut other = DcUnit::new(50_000, 20_000);
        other.offset = 0u64.wrapping_sub(49_000);
        let mut t = 0u64;
        for _ in 0..200 {
            t += 1_000_000;
            let v = reference.system(t);
            other.compensate(v, t);
        }
        assert!((other.system(t) as i64 - reference.system(t) as i64).abs() <= 40);
    }
}
