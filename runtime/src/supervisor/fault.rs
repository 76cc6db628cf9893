//! Fault causes and the fixed-capacity fault log.

use super::report::AlState;

/// Which check found a fault (the data-free part of [`Cause`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub enum Check {
    /// A working counter differed from the expected one.
    WorkingCounter,
    /// Every exchange came back empty (or none came back): the bus is lost.
    BusLost,
    /// A device was not in OP.
    AlState,
    /// A drive reported Fault or Fault reaction active.
    DriveFault,
    /// A drive left Operation enabled without being told to.
    DriveLeftOperation,
    /// The enable sequence of a drive timed out.
    EnableTimeout,
    /// A drive stayed in Fault after the bounded fault resets.
    FaultResetExhausted,
    /// A load cell's toggle bit stopped changing.
    LoadCellStale,
    /// A load cell reported an error bit.
    LoadCellError,
    /// A force reading was NaN or infinite.
    ForceNotFinite,
    /// A cable was slack (force below the slack threshold for k cycles).
    Slack,
    /// A cable force was above u_max + margin.
    OverForce,
    /// A measured cable speed was above the configured limit.
    OverSpeed,
    /// The controller's command was NaN or infinite.
    CommandNotFinite,
    /// No report within the watchdog time.
    Watchdog,
    /// Too many consecutive cycle overruns.
    Overrun,
    /// Drives did not confirm the power stage off within the disable timeout.
    DisableTimeout,
    /// A stretch-compensated encoder length disagrees with the span at the pose estimate.
    LengthInconsistent,
    /// A length residual moved away from its value at enable (a calibrated description's
    /// check: a load cell drifting, seen through its cable's stretch).
    LengthDrift,
    /// An encoder's change disagrees with its drive's integrated speed.
    EncoderMismatch,
    /// The load cells' wrench disagrees with the model (and the observer).
    LoadCellImplausible,
    /// A load-cell reading jumped between two reports.
    ForceStep,
    /// A load cell repeated its reading while its cable moved.
    LoadCellStuck,
    /// A drive's measured speed did not follow the speeds sent.
    DriveResponse,
    /// The pose estimate left the desired pose by more than the tracking bound.
    TrackingError,
    /// The pose estimate left the workspace (box, angle bound, feasibility).
    OutsideWorkspace,
    /// The controller reported a fault status (it held).
    ControllerFault,
    /// The controller commanded a cable speed far from its span's planned rate.
    CommandImplausible,
}

/// A fault with the value that triggered it. Indices are cable / drive order for drives
/// and load cells, bus order for devices, report order for exchanges.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cause {
    /// A working counter mismatch.
    WorkingCounter {
        /// Exchange index.
        exchange: u8,
        /// Expected working counter.
        expected: u16,
        /// Actual working counter.
        actual: u16,
    },
    /// No exchange returned anything (every working counter 0).
    BusLost {
        /// Number of exchanges in the report.
        exchanges: u8,
    },
    /// A device not in OP.
    AlState {
        /// Device index (bus order).
        device: u8,
        /// The state it reported.
        state: AlState,
    },
    /// A drive in Fault / Fault reaction active.
    DriveFault {
        /// Drive (cable) index.
        drive: u8,
        /// Its statusword.
        statusword: u16,
    },
    /// A drive left Operation enabled (to a non-fault state, or an undecodable one).
    DriveLeftOperation {
        /// Drive (cable) index.
        drive: u8,
        /// Its statusword.
        statusword: u16,
    },
    /// The enable sequence of a drive timed out.
    EnableTimeout {
        /// Drive (cable) index.
        drive: u8,
        /// Its statusword.
        statusword: u16,
    },
    /// The fault resets of a drive are used up.
    FaultResetExhausted {
        /// Drive (cable) index.
        drive: u8,
        /// Its statusword.
        statusword: u16,
    },
    /// A load cell's toggle bit did not change for more than the allowed cycles.
    LoadCellStale {
        /// Cable index.
        cable: u8,
        /// Reports in a row without a change of the toggle bit.
        cycles: u32,
    },
    /// A load cell's status had an error bit.
    LoadCellError {
        /// Cable index.
        cable: u8,
        /// The status word.
        status: u16,
    },
    /// A force reading was NaN or infinite.
    ForceNotFinite {
        /// Cable index.
        cable: u8,
    },
    /// A slack cable.
    Slack {
        /// Cable index.
        cable: u8,
        /// The force (N) on the cycle that tripped the check.
        force: f64,
    },
    /// A cable above u_max + margin.
    OverForce {
        /// Cable index.
        cable: u8,
        /// The force (N) on the cycle that tripped the check.
        force: f64,
    },
    /// A measured cable speed above the limit.
    OverSpeed {
        /// Cable index.
        cable: u8,
        /// The measured speed (m/s).
        speed: f64,
    },
    /// The controller's command was NaN or infinite.
    CommandNotFinite {
        /// Cable index.
        cable: u8,
    },
    /// No report for `silent_ns`.
    Watchdog {
        /// Time since the last report (ns).
        silent_ns: u64,
    },
    /// Consecutive overruns.
    Overrun {
        /// Overruns in a row.
        consecutive: u32,
        /// The last cycle's duration (ns).
        duration_ns: u64,
    },
    /// A drive did not confirm the power stage off in time.
    DisableTimeout {
        /// Drive (cable) index (the first one not confirmed).
        drive: u8,
        /// Its last statusword.
        statusword: u16,
    },
    /// A stretch-compensated encoder length off the span at the pose estimate. The robot
    /// has as many redundant lengths as cables beyond its coordinates: the residual shows
    /// an inconsistency, the cable named is where it is largest, not necessarily the
    /// faulty sensor.
    LengthInconsistent {
        /// Cable index.
        cable: u8,
        /// The residual (m).
        residual: f64,
    },
    /// A length residual changed since the enable window by more than a calibrated
    /// description allows: a stretch compensation gone wrong (a load cell's offset or gain
    /// drifting in), or an encoder. As with [`Cause::LengthInconsistent`] the cable named is
    /// where the change is largest, not necessarily the faulty sensor.
    LengthDrift {
        /// Cable index.
        cable: u8,
        /// The residual's change (m).
        drift: f64,
    },
    /// An encoder's change off its drive's integrated speed.
    EncoderMismatch {
        /// Cable index.
        cable: u8,
        /// Encoder change minus integrated speed, leaky window (m).
        error: f64,
    },
    /// The disturbance the load cells imply (`−Jᵀu − Cẋ − G − Mẍ_d`) is larger than any
    /// expected push, or jumped away from the observer's estimate.
    LoadCellImplausible {
        /// |r|, force part (N).
        residual: f64,
        /// |r − T̂_d|, force part (N).
        jump: f64,
        /// |r|, moment part (N·m).
        moment: f64,
        /// In the enable window (the first `enable_time` of Running), where the bound is
        /// `wrench_at_enable` + `wrench_at_enable_relative` · Σ|u|.
        at_enable: bool,
    },
    /// A load-cell reading jumped between two reports (a spike, a step of the sensor, or
    /// a cable that snapped).
    ForceStep {
        /// Cable index.
        cable: u8,
        /// The previous reading (N).
        from: f64,
        /// This reading (N).
        to: f64,
    },
    /// A load cell repeated its reading while its encoder moved.
    LoadCellStuck {
        /// Cable index.
        cable: u8,
        /// The repeated reading (N).
        force: f64,
    },
    /// A drive's measured speed off what its speed loop should do with the speeds sent.
    DriveResponse {
        /// Drive (cable) index.
        drive: u8,
        /// The expected speed (m/s).
        expected: f64,
        /// The measured speed (m/s).
        measured: f64,
    },
    /// A commanded cable speed far from the rate the plan moves its span at.
    CommandImplausible {
        /// Cable index.
        cable: u8,
        /// The controller's command (m/s, positive pays out).
        commanded: f64,
        /// The span's planned rate (m/s).
        planned: f64,
    },
    /// The pose estimate off the desired pose.
    TrackingError {
        /// Largest length-coordinate error (m).
        position: f64,
        /// Largest angle error (rad).
        angle: f64,
    },
    /// The pose estimate outside the workspace.
    OutsideWorkspace {
        /// Distance outside the workspace box (m; ≤ 0 inside).
        excess: f64,
        /// Largest |angle| (rad).
        angle: f64,
        /// Infeasible redistributions in a row.
        infeasible: u32,
    },
    /// The controller reported a fault status: it refused an input or a computed value
    /// and held.
    ControllerFault {
        /// Its status code (`taut_core::control::Status as u8`).
        status: u8,
    },
}

impl Cause {
    /// The check that found it.
    pub const fn check(&self) -> Check {
        match self {
            Cause::WorkingCounter { .. } => Check::WorkingCounter,
            Cause::BusLost { .. } => Check::BusLost,
            Cause::AlState { .. } => Check::AlState,
            Cause::DriveFault { .. } => Check::DriveFault,
            Cause::DriveLeftOperation { .. } => Check::DriveLeftOperation,
            Cause::EnableTimeout { .. } => Check::EnableTimeout,
            Cause::FaultResetExhausted { .. } => Check::FaultResetExhausted,
            Cause::LoadCellStale { .. } => Check::LoadCellStale,
            Cause::LoadCellError { .. } => Check::LoadCellError,
            Cause::ForceNotFinite { .. } => Check::ForceNotFinite,
            Cause::Slack { .. } => Check::Slack,
            Cause::OverForce { .. } => Check::OverForce,
            Cause::OverSpeed { .. } => Check::OverSpeed,
            Cause::CommandNotFinite { .. } => Check::CommandNotFinite,
            Cause::Watchdog { .. } => Check::Watchdog,
            Cause::Overrun { .. } => Check::Overrun,
            Cause::DisableTimeout { .. } => Check::DisableTimeout,
            Cause::LengthInconsistent { .. } => Check::LengthInconsistent,
            Cause::LengthDrift { .. } => Check::LengthDrift,
            Cause::EncoderMismatch { .. } => Check::EncoderMismatch,
            Cause::LoadCellImplausible { .. } => Check::LoadCellImplausible,
            Cause::ForceStep { .. } => Check::ForceStep,
            Cause::LoadCellStuck { .. } => Check::LoadCellStuck,
            Cause::DriveResponse { .. } => Check::DriveResponse,
            Cause::TrackingError { .. } => Check::TrackingError,
            Cause::OutsideWorkspace { .. } => Check::OutsideWorkspace,
            Cause::ControllerFault { .. } => Check::ControllerFault,
            Cause::CommandImplausible { .. } => Check::CommandImplausible,
        }
    }

    /// What to look at on the robot, where the cause alone does not say.
    pub const fn hint(&self) -> Option<&'static str> {
        match *self {
            Cause::LoadCellImplausible {
                at_enable: true, ..
            } => Some(
                "at enable the load cells' resultant disagrees with the description's weight: \
                 check their calibration (scale, offset, sign), the description's mass, and \
                 that nothing touches the body right after enable",
            ),
            _ => None,
        }
    }

    /// The cable / drive index the cause names, if any.
    pub const fn cable(&self) -> Option<u8> {
        match *self {
            Cause::DriveFault { drive, .. }
            | Cause::DriveLeftOperation { drive, .. }
            | Cause::EnableTimeout { drive, .. }
            | Cause::FaultResetExhausted { drive, .. }
            | Cause::DisableTimeout { drive, .. }
            | Cause::DriveResponse { drive, .. } => Some(drive),
            Cause::LoadCellStale { cable, .. }
            | Cause::LoadCellError { cable, .. }
            | Cause::ForceNotFinite { cable }
            | Cause::Slack { cable, .. }
            | Cause::OverForce { cable, .. }
            | Cause::OverSpeed { cable, .. }
            | Cause::CommandNotFinite { cable }
            | Cause::CommandImplausible { cable, .. }
            | Cause::LengthInconsistent { cable, .. }
            | Cause::LengthDrift { cable, .. }
            | Cause::EncoderMismatch { cable, .. }
            | Cause::ForceStep { cable, .. }
            | Cause::LoadCellStuck { cable, .. } => Some(cable),
            _ => None,
        }
    }

    /// Whether the cause makes the named cable's own sensors or drive suspect: the hold
    /// then keeps that cable's winch still instead of steering it by its load cell (a
    /// stuck or jumping load cell, an encoder that disagrees, a drive that does not
    /// follow). Slack and over-force are states of the cable, not of its sensors: the hold
    /// acts on them.
    pub const fn suspects_cable(&self) -> bool {
        matches!(
            self,
            Cause::LengthInconsistent { .. }
                | Cause::EncoderMismatch { .. }
                | Cause::ForceStep { .. }
                | Cause::LoadCellStuck { .. }
                | Cause::DriveResponse { .. }
        )
    }

    /// Whether the cause means the bus itself is gone. It starts the safe hold like any
    /// other fault; after [`super::Config::bus_lost_cycles`] lost reports in a row the
    /// supervisor gives the hold up and goes to Disabling.
    pub const fn is_bus_lost(&self) -> bool {
        matches!(self, Cause::BusLost { .. })
    }
}

/// One logged fault.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaultRecord {
    /// When it was detected (ns, the report's time or the watchdog call's time).
    pub time_ns: u64,
    /// What and where.
    pub cause: Cause,
}

/// Capacity of the [`FaultLog`].
pub const FAULT_LOG_CAPACITY: usize = 32;

/// A fixed-capacity FIFO of fault records. When full, new records are dropped and
/// counted ([`FaultLog::dropped`]); the first fault of a run is kept separately by the
/// supervisor as the stop cause, so it is never lost.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaultLog {
    records: [FaultRecord; FAULT_LOG_CAPACITY],
    head: usize,
    len: usize,
    dropped: u32,
}

impl FaultLog {
    /// An empty log.
    pub const fn new() -> Self {
        FaultLog {
            records: [FaultRecord {
                time_ns: 0,
                cause: Cause::BusLost { exchanges: 0 },
            }; FAULT_LOG_CAPACITY],
            head: 0,
            len: 0,
            dropped: 0,
        }
    }

    /// Appends a record; returns false (and counts it) when the log is full.
    pub fn push(&mut self, record: FaultRecord) -> bool {
        if self.len >= FAULT_LOG_CAPACITY {
            self.dropped = self.dropped.saturating_add(1);
            return false;
        }
        let slot = (self.head + self.len) % FAULT_LOG_CAPACITY;
        if let Some(r) = self.records.get_mut(slot) {
            *r = record;
        }
        self.len += 1;
        true
    }

    /// Removes and returns the oldest record.
    pub fn pop(&mut self) -> Option<FaultRecord> {
        if self.len == 0 {
            return None;
        }
        let record = self.records.get(self.head).copied();
        self.head = (self.head + 1) % FAULT_LOG_CAPACITY;
        self.len -= 1;
        record
    }

    /// Records waiting to be drained.
    pub const fn len(&self) -> usize {
        self.len
    }

    /// Whether no record is waiting.
    pub const fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Records dropped because the log was full.
    pub const fn dropped(&self) -> u32 {
        self.dropped
    }

    /// The waiting records, oldest first, without removing them.
    pub fn iter(&self) -> impl Iterator<Item = &FaultRecord> + '_ {
        (0..self.len).filter_map(move |k| self.records.get((self.head + k) % FAULT_LOG_CAPACITY))
    }

    /// Removes the waiting records, oldest first.
    pub fn drain(&mut self) -> Drain<'_> {
        Drain { log: self }
    }
}

impl Default for FaultLog {
    fn default() -> Self {
        FaultLog::new()
    }
}

/// Iterator of [`FaultLog::drain`].
#[derive(Debug)]
pub struct Drain<'a> {
    log: &'a mut FaultLog,
}

impl Iterator for Drain<'_> {
    type Item = FaultRecord;

    fn next(&mut self) -> Option<FaultRecord> {
        self.log.pop()
    }
}
