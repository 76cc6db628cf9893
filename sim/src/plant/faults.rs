//! Hardware faults injected into the simulated plant (`[[fault]]` in a scenario): what a
//! failing sensor, drive, cable or host does to the readings, the drives and the loop.
//!
//! Each [`Fault`] has a kind, a start time (s, the plant's clock: in `taut run --dry-run`
//! and a supervised `taut sim` the drives' enable sequence takes the first few ms), the
//! cable it affects (all kinds but `cycle_stall`), a kind-dependent value and, for the
//! kinds that can end, a duration:
//!
//! | kind | what happens from `start` | `value` | `duration` (default) |
//! |---|---|---|---|
//! | `cable_break` | the cable snaps: its tension is 0 for good (its winch still turns) | — | — (for good) |
//! | `encoder_glitch` | the encoder length reads `value` m off | m | s (one control period) |
//! | `encoder_frozen` | the encoder length stays at its reading at `start` | — | s (for good) |
//! | `encoder_sign` | the encoder counts the wrong way from its reading at `start` | — | s (for good) |
//! | `load_cell_gain` | the load cell reads `value` × its reading (over `ramp` s from 1 if given: a drift) | factor | s (for good) |
//! | `load_cell_offset` | the load cell reads its reading + `value` (over `ramp` s from 0 if given: a drift) | N | s (for good) |
//! | `load_cell_stuck` | the load cell repeats its reading at `start` (its toggle bit still flips) | — | s (for good) |
//! | `load_cell_spike` | the load cell reads `value` | N | s (one control period) |
//! | `drive_sign` | the drive turns opposite to its command (a target-velocity polarity error); its encoder and speed report the true motion | — | s (for good) |
//! | `drive_stall` | the motor stops following its command: it is held at zero speed (its own acceleration limit) and reports it, the drive stays in Operation enabled | — | s (for good) |
//! | `cycle_stall` | the control loop stops for `value` s: no reports, no new commands; the drives keep the last command until their EtherCAT sync-manager watchdog ([`SYNC_MANAGER_WATCHDOG`]) stops them (quick stop, then Fault) | s | — |
//!
//! A fault acts in the control cycles whose start `t` satisfies `start ≤ t + T/2 <
//! start + duration` (T the control period): a one-period glitch or spike is seen by
//! exactly one cycle.
//!
//! [`FaultInjector`] applies them: [`FaultInjector::sensors`] to the readings of a cycle,
//! [`FaultInjector::drives`] to the motor commands, [`FaultInjector::plant`] to the plant
//! (a break), [`FaultInjector::take_stall`] for the loop.

use super::Plant;

/// The EtherCAT sync-manager watchdog of the simulated drives (s): outputs that are not
/// refreshed for this long make a drive stop (its quick-stop ramp, the plant's
/// acceleration limit) and go to Fault. EPOS4 default: 100 ms.
pub const SYNC_MANAGER_WATCHDOG: f64 = 0.1;

/// What breaks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultKind {
    /// The cable snaps.
    CableBreak,
    /// The encoder length is off by `value` m.
    EncoderGlitch,
    /// The encoder length stops changing.
    EncoderFrozen,
    /// The encoder counts the wrong way.
    EncoderSign,
    /// The load cell's gain is `value`.
    LoadCellGain,
    /// The load cell reads `value` N too much.
    LoadCellOffset,
    /// The load cell repeats one reading.
    LoadCellStuck,
    /// The load cell reads `value` N.
    LoadCellSpike,
    /// The drive turns opposite to its command.
    DriveSign,
    /// The motor stops following its command.
    DriveStall,
    /// The control loop stops for `value` s.
    CycleStall,
}

impl FaultKind {
    /// Every kind, in the order of the module docs' table.
    pub const ALL: [FaultKind; 11] = [
        FaultKind::CableBreak,
        FaultKind::EncoderGlitch,
        FaultKind::EncoderFrozen,
        FaultKind::EncoderSign,
        FaultKind::LoadCellGain,
        FaultKind::LoadCellOffset,
        FaultKind::LoadCellStuck,
        FaultKind::LoadCellSpike,
        FaultKind::DriveSign,
        FaultKind::DriveStall,
        FaultKind::CycleStall,
    ];

    /// The name in scenario files (`cable_break`, …).
    pub const fn name(self) -> &'static str {
        match self {
            FaultKind::CableBreak => "cable_break",
            FaultKind::EncoderGlitch => "encoder_glitch",
            FaultKind::EncoderFrozen => "encoder_frozen",
            FaultKind::EncoderSign => "encoder_sign",
            FaultKind::LoadCellGain => "load_cell_gain",
            FaultKind::LoadCellOffset => "load_cell_offset",
            FaultKind::LoadCellStuck => "load_cell_stuck",
            FaultKind::LoadCellSpike => "load_cell_spike",
            FaultKind::DriveSign => "drive_sign",
            FaultKind::DriveStall => "drive_stall",
            FaultKind::CycleStall => "cycle_stall",
        }
    }

    /// Whether the kind names a cable.
    pub const fn needs_cable(self) -> bool {
        !matches!(self, FaultKind::CycleStall)
    }

    /// The unit of `value` for the kinds that take one (`None`: no value).
    pub const fn value_unit(self) -> Option<&'static str> {
        match self {
            FaultKind::EncoderGlitch => Some("m"),
            FaultKind::LoadCellGain => Some("factor"),
            FaultKind::LoadCellOffset | FaultKind::LoadCellSpike => Some("N"),
            FaultKind::CycleStall => Some("s"),
            _ => None,
        }
    }

    /// The range `value` must be in (kinds that take one).
    pub const fn value_range(self) -> (f64, f64) {
        match self {
            FaultKind::EncoderGlitch => (-10.0, 10.0),
            FaultKind::LoadCellGain => (-100.0, 100.0),
            FaultKind::LoadCellOffset => (-1e5, 1e5),
            FaultKind::LoadCellSpike => (-1e7, 1e7),
            FaultKind::CycleStall => (1e-4, 10.0),
            _ => (0.0, 0.0),
        }
    }

    /// Whether the kind takes a `duration` (the others act once: a break, a stall).
    pub const fn takes_duration(self) -> bool {
        !matches!(self, FaultKind::CableBreak | FaultKind::CycleStall)
    }

    /// Whether the kind can drift in over a `ramp` (the load cell's gain and offset).
    pub const fn takes_ramp(self) -> bool {
        matches!(self, FaultKind::LoadCellGain | FaultKind::LoadCellOffset)
    }

    /// Whether the fault lasts one control period unless a duration is given.
    pub const fn one_period_by_default(self) -> bool {
        matches!(self, FaultKind::EncoderGlitch | FaultKind::LoadCellSpike)
    }
}

/// One injected fault (module docs).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Fault {
    /// What breaks.
    pub kind: FaultKind,
    /// When (s, plant time).
    pub start: f64,
    /// Which cable (index), for every kind but `cycle_stall`.
    pub cable: Option<usize>,
    /// The kind's value (module docs; 0 for kinds without one).
    pub value: f64,
    /// How long (s); `None`: the kind's default.
    pub duration: Option<f64>,
    /// For a load cell's gain or offset: the time (s) over which the fault grows from
    /// nothing to `value` (a drift); `None`: at once.
    pub ramp: Option<f64>,
}

impl Fault {
    /// Whether the fault acts in the cycle starting at `t` of a loop of period `period`.
    pub fn active(&self, t: f64, period: f64) -> bool {
        let mid = t + 0.5 * period;
        let end = match self.duration {
            Some(d) => self.start + d,
            None if self.kind.one_period_by_default() => self.start + period,
            None => f64::INFINITY,
        };
        mid >= self.start && mid < end
    }

    /// One line: `load_cell_gain on cable 2 at 5.000 s, value 0.5`.
    pub fn describe(&self, cables: &[String]) -> String {
        let mut s = self.kind.name().to_string();
        if let Some(i) = self.cable {
            let name = cables.get(i).map_or_else(|| i.to_string(), Clone::clone);
            s.push_str(&format!(" on cable {name}"));
        }
        s.push_str(&format!(" at {:.3} s", self.start));
        if let Some(unit) = self.kind.value_unit() {
            s.push_str(&format!(", value {} {unit}", self.value));
        }
        if let Some(r) = self.ramp {
            s.push_str(&format!(", drifting in over {r} s"));
        }
        if let Some(d) = self.duration {
            s.push_str(&format!(", for {d} s"));
        }
        s
    }

    /// How much of the fault is in at `t` (0 to 1): 1 without a ramp.
    fn grown(&self, t: f64) -> f64 {
        match self.ramp {
            Some(r) if r > 0.0 => ((t - self.start) / r).clamp(0.0, 1.0),
            _ => 1.0,
        }
    }
}

/// Applies a scenario's faults to a simulated plant and its readings, cycle by cycle.
/// Allocates once ([`FaultInjector::new`]); the per-cycle calls do not.
#[derive(Clone, Debug, Default)]
pub struct FaultInjector {
    faults: Vec<Fault>,
    /// Per fault: the reading latched at its start (frozen and stuck values, the sign's
    /// pivot), once it has started.
    latched: Vec<Option<f64>>,
    /// Per fault: whether its one-time action (a break, a stall) was done.
    done: Vec<bool>,
}

impl FaultInjector {
    /// The injector of `faults` (none: it changes nothing).
    pub fn new(faults: &[Fault]) -> Self {
        FaultInjector {
            faults: faults.to_vec(),
            latched: vec![None; faults.len()],
            done: vec![false; faults.len()],
        }
    }

    /// Whether there is no fault to inject.
    pub fn is_empty(&self) -> bool {
        self.faults.is_empty()
    }

    /// The faults.
    pub fn faults(&self) -> &[Fault] {
        &self.faults
    }

    /// Plant-level faults of the cycle at `t`: breaks the cables whose break is due.
    pub fn plant(&mut self, t: f64, period: f64, plant: &mut Plant) {
        for (f, done) in self.faults.iter().zip(&mut self.done) {
            if f.kind == FaultKind::CableBreak && !*done && f.active(t, period) {
                if let Some(i) = f.cable {
                    plant.break_cable(i);
                }
                *done = true;
            }
        }
    }

    /// The readings of the cycle at `t` as the faulty sensors give them: `lengths`
    /// (encoders, m) and `forces` (load cells, N), changed in place.
    pub fn sensors(&mut self, t: f64, period: f64, lengths: &mut [f64], forces: &mut [f64]) {
        for (k, f) in self.faults.iter().enumerate() {
            let Some(i) = f.cable else { continue };
            let active = f.active(t, period);
            let reading = match f.kind {
                FaultKind::EncoderGlitch | FaultKind::EncoderFrozen | FaultKind::EncoderSign => {
                    lengths.get_mut(i)
                }
                FaultKind::LoadCellGain
                | FaultKind::LoadCellOffset
                | FaultKind::LoadCellStuck
                | FaultKind::LoadCellSpike => forces.get_mut(i),
                _ => None,
            };
            let Some(reading) = reading else { continue };
            if !active {
                continue;
            }
            let latched = *self.latched[k].get_or_insert(*reading);
            *reading = match f.kind {
                FaultKind::EncoderGlitch => *reading + f.value,
                FaultKind::EncoderFrozen | FaultKind::LoadCellStuck => latched,
                FaultKind::EncoderSign => 2.0 * latched - *reading,
                FaultKind::LoadCellGain => (1.0 + (f.value - 1.0) * f.grown(t)) * *reading,
                FaultKind::LoadCellOffset => *reading + f.value * f.grown(t),
                FaultKind::LoadCellSpike => f.value,
                _ => *reading,
            };
        }
    }

    /// The motor speed commands of the cycle at `t` (rad/s, one per drive) as the faulty
    /// drives execute them, changed in place.
    pub fn drives(&self, t: f64, period: f64, motor: &mut [f64]) {
        for f in &self.faults {
            let Some(command) = f.cable.and_then(|i| motor.get_mut(i)) else {
                continue;
            };
            if !f.active(t, period) {
                continue;
            }
            match f.kind {
                FaultKind::DriveSign => *command = -*command,
                FaultKind::DriveStall => *command = 0.0,
                _ => {}
            }
        }
    }

    /// The loop stall due in the cycle at `t` (s), once: `Some(seconds)` in the first
    /// cycle of a `cycle_stall`, `None` otherwise.
    pub fn take_stall(&mut self, t: f64, period: f64) -> Option<f64> {
        let mut stall = None;
        for (f, done) in self.faults.iter().zip(&mut self.done) {
            if f.kind == FaultKind::CycleStall && !*done && f.active(t, period) {
                *done = true;
                stall = Some(stall.unwrap_or(0.0) + f.value);
            }
        }
        stall
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fault(kind: FaultKind, value: f64) -> Fault {
        Fault {
            kind,
            start: 0.010,
            cable: Some(1),
            value,
            duration: None,
            ramp: None,
        }
    }

    #[test]
    fn a_drift_grows_linearly_over_its_ramp() {
        let f = Fault {
            ramp: Some(0.010),
            ..fault(FaultKind::LoadCellGain, 0.5)
        };
        let mut inj = FaultInjector::new(&[f]);
        let mut readings = Vec::new();
        for k in [10, 15, 20, 30] {
            let mut l = [0.7; 2];
            let mut u = [60.0, 60.0];
            inj.sensors(k as f64 * 1e-3, 1e-3, &mut l, &mut u);
            readings.push(u[1]);
        }
        assert_eq!(readings, [60.0, 45.0, 30.0, 30.0]);
    }

    #[test]
    fn a_glitch_lasts_one_period_by_default() {
        let f = fault(FaultKind::EncoderGlitch, 0.2);
        let active: Vec<bool> = (0..15).map(|k| f.active(k as f64 * 1e-3, 1e-3)).collect();
        assert_eq!(active.iter().filter(|&&a| a).count(), 1);
        assert!(active[10]);
        let g = Fault {
            duration: Some(0.003),
            ..f
        };
        assert_eq!(
            (0..20).filter(|&k| g.active(k as f64 * 1e-3, 1e-3)).count(),
            3
        );
    }

    #[test]
    fn sensor_faults_change_only_their_cable() {
        let period = 1e-3;
        let cases = [
            (
                FaultKind::EncoderGlitch,
                0.25,
                [0.7, 0.95, 0.7],
                [60.0, 50.0, 40.0],
            ),
            (
                FaultKind::LoadCellGain,
                0.5,
                [0.7, 0.7, 0.7],
                [60.0, 25.0, 40.0],
            ),
            (
                FaultKind::LoadCellOffset,
                -20.0,
                [0.7, 0.7, 0.7],
                [60.0, 30.0, 40.0],
            ),
            (
                FaultKind::LoadCellSpike,
                1e6,
                [0.7, 0.7, 0.7],
                [60.0, 1e6, 40.0],
            ),
        ];
        for (kind, value, lengths_after, forces_after) in cases {
            let mut inj = FaultInjector::new(&[fault(kind, value)]);
            let mut l = [0.7; 3];
            let mut u = [60.0, 50.0, 40.0];
            inj.sensors(0.010, period, &mut l, &mut u);
            assert_eq!(l, lengths_after, "{kind:?}");
            assert_eq!(u, forces_after, "{kind:?}");
        }
    }

    #[test]
    fn frozen_stuck_and_sign_latch_the_reading_at_the_start() {
        let period = 1e-3;
        let mut inj = FaultInjector::new(&[
            fault(FaultKind::EncoderFrozen, 0.0),
            Fault {
                cable: Some(0),
                ..fault(FaultKind::EncoderSign, 0.0)
            },
            fault(FaultKind::LoadCellStuck, 0.0),
        ]);
        let mut readings = Vec::new();
        for k in 8..14 {
            let t = k as f64 * period;
            let mut l = [1.0 + 0.001 * k as f64, 0.5 + 0.001 * k as f64];
            let mut u = [10.0, 20.0 + k as f64];
            inj.sensors(t, period, &mut l, &mut u);
            readings.push((l, u));
        }
        // Before the start: untouched.
        assert_eq!(readings[0].0, [1.008, 0.508]);
        assert_eq!(readings[1].1[1], 29.0);
        // From k = 10: cable 1's length frozen at 0.510, cable 0's mirrored about 1.010,
        // cable 1's force stuck at 30.
        for (j, (l, u)) in readings.iter().enumerate().skip(2) {
            let k = (j + 8) as f64;
            assert!((l[1] - 0.510).abs() < 1e-12, "{l:?}");
            assert!(
                (l[0] - (2.0 * 1.010 - (1.0 + 0.001 * k))).abs() < 1e-12,
                "{l:?}"
            );
            assert_eq!(u[1], 30.0);
        }
    }

    #[test]
    fn drive_faults_and_the_stall() {
        let period = 1e-3;
        let mut inj = FaultInjector::new(&[
            fault(FaultKind::DriveSign, 0.0),
            Fault {
                cable: Some(0),
                ..fault(FaultKind::DriveStall, 0.0)
            },
            Fault {
                cable: None,
                ..fault(FaultKind::CycleStall, 0.05)
            },
        ]);
        let mut motor = [3.0, 4.0];
        inj.drives(0.005, period, &mut motor);
        assert_eq!(motor, [3.0, 4.0]);
        inj.drives(0.012, period, &mut motor);
        assert_eq!(motor, [0.0, -4.0]);
        assert_eq!(inj.take_stall(0.005, period), None);
        assert_eq!(inj.take_stall(0.010, period), Some(0.05));
        assert_eq!(inj.take_stall(0.011, period), None);
    }
}
