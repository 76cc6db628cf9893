//! The boundary between the pure control loop and the world.
//!
//! The generated controller never does I/O: each cycle the runner ([`crate::runner`])
//! calls [`Io::read`] for the [`Measurements`] (SI: cable lengths in m, cable rates in m/s,
//! forces in N) and the bus [`Health`], and [`Io::write`] with a [`Command`] (cable
//! speeds in m/s, positive pays out, and one CiA 402 controlword per drive). Two backends:
//!
//! - `taut_sim::SimIo` (crate taut-sim): the simulated plant, zero-order hold over the
//!   control period in the plant's substeps, exactly as taut-sim's closed loop, with a tiny
//!   CiA 402 emulation ([`cia402`]) so a supervisor can run its enable sequence against it;
//! - [`crate::ethercat::EthercatIo`]: the ethercrab backend (EPOS4 drives in cyclic
//!   synchronous velocity mode, EL3356 load-cell terminals).
//!
//! The unit conversions between the drives' and terminals' raw values and SI live in
//! [`units`], in one place.
//!
//! The cycle is `read → decide → write`: `read` gives the state at the cycle's start, the
//! command of `write` acts from then on. On EtherCAT the outputs written at cycle k travel
//! with the exchange that starts cycle k + 1 (one frame per cycle carries both).

use taut_core::control::Measurements;

/// Conversions between raw drive / terminal values and SI, one place for all of them.
///
/// Motor side: `ω_motor = v_cable / effective_radius · gear_ratio` (rad/s), the drive's
/// velocity in its own unit (`velocity_unit_rpm` rpm per digit, 0x60A9 on an EPOS4), the
/// encoder `cable_per_count` m per count; `sign` is +1 when positive motor rotation pays
/// cable out. Load cells: `F = sign · (scale · raw + offset)` N.
pub mod units {
    use std::f64::consts::PI;
    use taut_model::robot::Drive;

    /// rpm per rad/s (`60 / 2π`).
    pub const RPM_PER_RAD_S: f64 = 60.0 / (2.0 * PI);

    /// rpm → rad/s.
    pub fn rpm_to_rad_s(rpm: f64) -> f64 {
        rpm / RPM_PER_RAD_S
    }

    /// rad/s → rpm.
    pub fn rad_s_to_rpm(rad_s: f64) -> f64 {
        rad_s * RPM_PER_RAD_S
    }

    /// Rounds to the nearest i32, saturating at its range; NaN gives 0 (the safe command).
    pub fn saturating_i32(v: f64) -> i32 {
        if v.is_nan() {
            0
        } else {
            // `as` saturates for floats; round first.
            v.round() as i32
        }
    }

    /// The conversions of one winch axis (drive, motor, drum, helix, encoder).
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct AxisUnits {
        /// Motor rad/s per cable m/s: `gear_ratio / effective_radius`.
        pub motor_per_cable: f64,
        /// Cable m per encoder count.
        pub cable_per_count: f64,
        /// Motor rpm per digit of the drive's velocity unit (1, 0.1, 0.01, 0.001).
        pub velocity_unit_rpm: f64,
        /// +1 when a positive motor velocity pays cable out, −1 when it reels in.
        pub sign: f64,
    }

    impl AxisUnits {
        /// From the description's drive: drum and helix (`effective_radius`), gear ratio,
        /// and `counts_per_turn` counts per motor turn (the description's `encoder_counts`
        /// unless the hardware differs, e.g. quadrature counts), velocity unit and sign.
        pub fn new(drive: &Drive, counts_per_turn: u32, velocity_unit_rpm: f64, sign: f64) -> Self {
            AxisUnits {
                motor_per_cable: drive.gear_ratio / drive.effective_radius(),
                cable_per_count: drive.cable_per_drum_turn()
                    / (drive.gear_ratio * f64::from(counts_per_turn.max(1))),
                velocity_unit_rpm,
                sign: if sign < 0.0 { -1.0 } else { 1.0 },
            }
        }

        /// The description's drive as the simulator models it: its encoder counts, rpm,
        /// sign +1.
        pub fn from_drive(drive: &Drive) -> Self {
            AxisUnits::new(drive, drive.encoder_counts, 1.0, 1.0)
        }

        /// Motor speed (rad/s, the drive's sense) for a cable speed (m/s, + pays out).
        pub fn motor_rad_s(&self, cable_m_s: f64) -> f64 {
            self.sign * (cable_m_s * self.motor_per_cable)
        }

        /// Cable speed (m/s) for a motor speed (rad/s).
        pub fn cable_m_s(&self, motor_rad_s: f64) -> f64 {
            self.sign * motor_rad_s / self.motor_per_cable
        }

        /// Target velocity in drive units (0x60FF) for a cable speed (m/s), rounded and
        /// saturated; NaN gives 0.
        pub fn velocity_command(&self, cable_m_s: f64) -> i32 {
            saturating_i32(rad_s_to_rpm(self.motor_rad_s(cable_m_s)) / self.velocity_unit_rpm)
        }

        /// Cable rate (m/s) from a drive velocity (0x606C, drive units).
        pub fn cable_rate(&self, velocity: i32) -> f64 {
            self.cable_m_s(rpm_to_rad_s(f64::from(velocity) * self.velocity_unit_rpm))
        }

        /// Cable length change (m) for an encoder change of `counts` (0x6064 difference).
        pub fn counts_to_m(&self, counts: i64) -> f64 {
            self.sign * counts as f64 * self.cable_per_count
        }

        /// Encoder change (counts, rounded) for a cable length change (m).
        pub fn m_to_counts(&self, metres: f64) -> i64 {
            (self.sign * metres / self.cable_per_count).round() as i64
        }
    }

    /// Difference `now − zero` of two 32-bit encoder positions, across a wrap-around.
    pub fn count_delta(now: i32, zero: i32) -> i64 {
        i64::from(now.wrapping_sub(zero))
    }

    /// The calibration of one load cell behind an EL3356: `F = sign · (scale · raw + offset)`.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct LoadCellCalibration {
        /// N per digit of the EL3356 value.
        pub scale: f64,
        /// N added after scaling (tare).
        pub offset: f64,
        /// +1 when tension reads positive, −1 when the cell is mounted in compression.
        pub sign: f64,
    }

    impl LoadCellCalibration {
        /// Force (N) of a raw EL3356 value.
        pub fn force(&self, raw: i32) -> f64 {
            self.sign * (self.scale * f64::from(raw) + self.offset)
        }

        /// Raw value that reads as `force` (N), rounded and saturated: what an emulated
        /// terminal reports.
        pub fn raw(&self, force: f64) -> i32 {
            saturating_i32((self.sign * force - self.offset) / self.scale)
        }
    }
}

/// Most SubDevices a segment may have (the paper's robot has 9).
pub const MAX_DEVICES: usize = 16;

/// EtherCAT application-layer state of a SubDevice (register 0x0130): the supervisor's
/// type; `Unknown(0)` when not read (no response, or no bus).
pub use crate::supervisor::AlState;

/// How the cycle's process-data exchange went.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Exchange {
    /// The frame came back (check the working counter too).
    #[default]
    Ok,
    /// No answer in time: the frame was lost; the measurements are the previous cycle's.
    Lost,
    /// The exchange failed otherwise (send error, malformed answer); measurements stale.
    Failed,
}

/// What the supervisor needs to judge the bus each cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Health<const M: usize> {
    /// Cycle counter of the backend (exchanges attempted).
    pub cycle: u64,
    /// The backend's clock at the exchange (s since start).
    pub time: f64,
    /// Outcome of the exchange.
    pub exchange: Exchange,
    /// Working counter the process data should return (computed at bring-up from the PDI:
    /// per SubDevice +1 with inputs, +2 with outputs). 0 without a bus.
    pub wkc_expected: u16,
    /// Working counter returned (0 when the frame was lost).
    pub wkc: u16,
    /// Number of SubDevices whose AL state is reported in `al_states`.
    pub devices: usize,
    /// AL state of each SubDevice in bus order (the first `devices` entries).
    pub al_states: [AlState; MAX_DEVICES],
    /// CiA 402 statusword (0x6041) of each drive, in cable order.
    pub statusword: [u16; M],
    /// Whether each drive's inputs were decoded this cycle.
    pub drive_fresh: [bool; M],
    /// EL3356 status word of each load cell, in cable order (bit 15: TxPDO toggle).
    pub load_cell_status: [u16; M],
    /// The TxPDO toggle bit of each load cell (flips with every new sample).
    pub load_cell_toggle: [bool; M],
    /// DC system time of the exchange (ns), when distributed clocks run.
    pub dc_time: Option<u64>,
}

impl<const M: usize> Default for Health<M> {
    fn default() -> Self {
        Health {
            cycle: 0,
            time: 0.0,
            exchange: Exchange::Ok,
            wkc_expected: 0,
            wkc: 0,
            devices: 0,
            al_states: [AlState::Unknown(0); MAX_DEVICES],
            statusword: [0; M],
            drive_fresh: [false; M],
            load_cell_status: [0; M],
            load_cell_toggle: [false; M],
            dc_time: None,
        }
    }
}

impl<const M: usize> Health<M> {
    /// Whether the working counter is as expected and the frame came back.
    pub fn wkc_ok(&self) -> bool {
        self.exchange == Exchange::Ok && self.wkc == self.wkc_expected
    }

    /// AL states of the SubDevices present.
    pub fn al_states(&self) -> &[AlState] {
        &self.al_states[..self.devices.min(MAX_DEVICES)]
    }

    /// Whether every SubDevice is in OP (true without a bus).
    pub fn all_op(&self) -> bool {
        self.al_states().iter().all(|s| s.is_op())
    }
}

/// What the runner sends each cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command<const M: usize> {
    /// Cable speed per drive (m/s, positive pays out).
    pub cable_speed: [f64; M],
    /// CiA 402 controlword (0x6040) per drive.
    pub controlword: [u16; M],
}

impl<const M: usize> Command<M> {
    /// Zero speed, controlword 0 (disable voltage).
    pub fn idle() -> Self {
        Command {
            cable_speed: [0.0; M],
            controlword: [0; M],
        }
    }
}

/// The simulated world's truth, for the log (not available on hardware).
#[derive(Clone, Copy, Debug)]
pub struct Truth<'a> {
    /// True generalized coordinates (m, rad).
    pub q: &'a [f64],
    /// True cable tensions (N).
    pub tensions: &'a [f64],
    /// External push on the body at the cycle's start, active coordinates (N, N·m).
    pub push: &'a [f64],
}

/// An I/O failure the loop cannot continue through.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    /// The simulated plant's state stopped being finite.
    #[error("the plant diverged (non-finite state) at t = {time:.4} s")]
    Diverged {
        /// Time (s).
        time: f64,
    },
    /// The EtherCAT backend failed in a way a cycle cannot report as health.
    #[error("EtherCAT: {0}")]
    Bus(String),
}

/// The world as the control loop sees it.
pub trait Io<const M: usize> {
    /// Exchanges with the world and fills the measurements and the bus health of the
    /// cycle's start. A lost frame or a silent device is health, not an error: the
    /// measurements keep their previous values and `health` says why. Never allocates.
    fn read(
        &mut self,
        measured: &mut Measurements<M>,
        health: &mut Health<M>,
    ) -> Result<(), IoError>;

    /// Sets the command that acts from this cycle's start until the next `write`. Never
    /// allocates.
    fn write(&mut self, command: &Command<M>) -> Result<(), IoError>;

    /// The simulated truth at the last `read`, if this backend has one.
    fn truth(&self) -> Option<Truth<'_>> {
        None
    }

    /// How long (ns) the simulated host froze before this cycle (a
    /// `cycle_stall` fault of taut-sim's fault injection): the runner skips its simulated clock
    /// ahead by as much. Real backends never stall on purpose: 0.
    fn stall_ns(&mut self) -> u64 {
        0
    }
}

/// The device side of the CiA 402 state machine, as the simulated drives of taut-sim's `SimIo`
/// implement it (the states and statusword patterns are the supervisor's,
/// [`crate::supervisor::cia402`]).
pub mod cia402 {
    pub use crate::supervisor::cia402::DriveState as State;
    use crate::supervisor::cia402::SW_VOLTAGE_ENABLED;

    /// The statusword a simulated drive in `state` reports: the state's pattern, with
    /// *voltage enabled* where the power stage has voltage.
    pub fn statusword(state: State) -> u16 {
        let voltage = matches!(
            state,
            State::ReadyToSwitchOn
                | State::SwitchedOn
                | State::OperationEnabled
                | State::QuickStopActive
                | State::FaultReactionActive
                | State::Fault
        );
        state.statusword() | if voltage { SW_VOLTAGE_ENABLED } else { 0 }
    }

    /// The next state of a drive in `state` given `controlword` (the device side of the
    /// state machine, as a drive or an emulator implements it); `previous` is the
    /// controlword of the cycle before (fault reset acts on the rising edge of bit 7).
    pub fn next(state: State, controlword: u16, previous: u16) -> State {
        let cw = controlword;
        let reset_edge = cw & 0x80 != 0 && previous & 0x80 == 0;
        let disable_voltage = cw & 0x02 == 0;
        let quick_stop = cw & 0x06 == 0x02;
        match state {
            State::NotReadyToSwitchOn => State::SwitchOnDisabled,
            State::Fault | State::FaultReactionActive => {
                if reset_edge {
                    State::SwitchOnDisabled
                } else {
                    State::Fault
                }
            }
            _ if disable_voltage => State::SwitchOnDisabled,
            State::QuickStopActive => State::QuickStopActive,
            _ if quick_stop => match state {
                State::OperationEnabled => State::QuickStopActive,
                _ => State::SwitchOnDisabled,
            },
            State::SwitchOnDisabled => {
                if cw & 0x87 == 0x06 {
                    State::ReadyToSwitchOn
                } else {
                    State::SwitchOnDisabled
                }
            }
            State::ReadyToSwitchOn => match cw & 0x8F {
                0x07 => State::SwitchedOn,
                0x0F => State::OperationEnabled,
                _ => State::ReadyToSwitchOn,
            },
            State::SwitchedOn => match cw & 0x8F {
                0x0F => State::OperationEnabled,
                0x06 => State::ReadyToSwitchOn,
                _ => State::SwitchedOn,
            },
            State::OperationEnabled => match cw & 0x8F {
                0x0F => State::OperationEnabled,
                0x07 => State::SwitchedOn,
                0x06 => State::ReadyToSwitchOn,
                _ => State::OperationEnabled,
            },
        }
    }
}
