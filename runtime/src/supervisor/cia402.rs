//! CiA 402 (IEC 61800-7-201) drive state machine: statusword decoding, controlword
//! commands and a per-drive enable sequencer.
//!
//! The drives are maxon EPOS4 in cyclic synchronous velocity mode (modes of operation
//! 0x6060 = 9; setting the mode is the runner's job, not this module's). Everything here is
//! pure: no I/O, no clock, no allocation, no panics.
//!
//! # Statusword (0x6041)
//!
//! | state | bits 6 5 3 2 1 0 | mask | value |
//! |---|---|---|---|
//! | Not ready to switch on | 0 x 0 0 0 0 | 0x4F | 0x00 |
//! | Switch on disabled | 1 x 0 0 0 0 | 0x4F | 0x40 |
//! | Ready to switch on | 0 1 0 0 0 1 | 0x6F | 0x21 |
//! | Switched on | 0 1 0 0 1 1 | 0x6F | 0x23 |
//! | Operation enabled | 0 1 0 1 1 1 | 0x6F | 0x27 |
//! | Quick stop active | 0 0 0 1 1 1 | 0x6F | 0x07 |
//! | Fault reaction active | 0 x 1 1 1 1 | 0x4F | 0x0F |
//! | Fault | 0 x 1 0 0 0 | 0x4F | 0x08 |
//!
//! Bit 4 (voltage enabled), bit 7 (warning) and bits 8–15 (remote, target reached, internal
//! limit, mode-specific and manufacturer bits) do not take part in the decoding. Any other
//! pattern is not a state of the table and decodes to `None`.
//!
//! # Controlword (0x6040)
//!
//! | command | value | transitions |
//! |---|---|---|
//! | Shutdown | 0x0006 | 2, 6, 8 |
//! | Switch on | 0x0007 | 3 |
//! | Enable operation | 0x000F | 4, 16 |
//! | Disable voltage | 0x0000 | 7, 9, 10, 12 |
//! | Quick stop | 0x0002 | 7, 10, 11 |
//! | Disable operation | 0x0007 | 5 |
//! | Fault reset | rising edge of bit 7 (0x0080) | 15 |

/// Mask selecting the bits that identify the states with an "x" in bit 5.
pub const STATE_MASK_SHORT: u16 = 0x004F;
/// Mask selecting the bits that identify the states that depend on bit 5 (quick stop).
pub const STATE_MASK_LONG: u16 = 0x006F;

/// Statusword bit 3: fault.
pub const SW_FAULT: u16 = 1 << 3;
/// Statusword bit 4: voltage enabled.
pub const SW_VOLTAGE_ENABLED: u16 = 1 << 4;
/// Statusword bit 5: quick stop (active low: 0 = quick stop active).
pub const SW_QUICK_STOP: u16 = 1 << 5;
/// Statusword bit 7: warning.
pub const SW_WARNING: u16 = 1 << 7;
/// Statusword bit 9: remote (the drive accepts the controlword).
pub const SW_REMOTE: u16 = 1 << 9;
/// Statusword bit 10: target reached.
pub const SW_TARGET_REACHED: u16 = 1 << 10;
/// Statusword bit 11: internal limit active.
pub const SW_INTERNAL_LIMIT: u16 = 1 << 11;

/// Controlword: shutdown (→ Ready to switch on).
pub const CW_SHUTDOWN: u16 = 0x0006;
/// Controlword: switch on (→ Switched on).
pub const CW_SWITCH_ON: u16 = 0x0007;
/// Controlword: disable operation (Operation enabled → Switched on); same bits as switch on.
pub const CW_DISABLE_OPERATION: u16 = 0x0007;
/// Controlword: switch on and enable operation (→ Operation enabled).
pub const CW_ENABLE_OPERATION: u16 = 0x000F;
/// Controlword: disable voltage (→ Switch on disabled; power stage off).
pub const CW_DISABLE_VOLTAGE: u16 = 0x0000;
/// Controlword: quick stop (Operation enabled → Quick stop active).
pub const CW_QUICK_STOP: u16 = 0x0002;
/// Controlword bit 7: fault reset, acting on its rising edge.
pub const CW_FAULT_RESET: u16 = 0x0080;

/// A state of the CiA 402 drive state machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DriveState {
    /// Initialising; the drive moves on to Switch on disabled by itself.
    NotReadyToSwitchOn,
    /// Initialised, power stage off.
    SwitchOnDisabled,
    /// Ready for switching on, power stage off.
    ReadyToSwitchOn,
    /// Power stage on, drive function disabled.
    SwitchedOn,
    /// Power stage on, following the set-point.
    OperationEnabled,
    /// Executing (or having executed) the quick stop.
    QuickStopActive,
    /// A fault happened; the drive executes its fault reaction.
    FaultReactionActive,
    /// Fault; power stage off.
    Fault,
}

impl DriveState {
    /// Every state, in the order of the CiA 402 table.
    pub const ALL: [DriveState; 8] = [
        DriveState::NotReadyToSwitchOn,
        DriveState::SwitchOnDisabled,
        DriveState::ReadyToSwitchOn,
        DriveState::SwitchedOn,
        DriveState::OperationEnabled,
        DriveState::QuickStopActive,
        DriveState::FaultReactionActive,
        DriveState::Fault,
    ];

    /// Decodes a statusword (0x6041) with the masks 0x4F / 0x6F; `None` for a pattern that
    /// is no state of the table.
    pub const fn decode(statusword: u16) -> Option<DriveState> {
        match statusword & STATE_MASK_SHORT {
            0x00 => return Some(DriveState::NotReadyToSwitchOn),
            0x40 => return Some(DriveState::SwitchOnDisabled),
            0x0F => return Some(DriveState::FaultReactionActive),
            0x08 => return Some(DriveState::Fault),
            _ => {}
        }
        match statusword & STATE_MASK_LONG {
            0x21 => Some(DriveState::ReadyToSwitchOn),
            0x23 => Some(DriveState::SwitchedOn),
            0x27 => Some(DriveState::OperationEnabled),
            0x07 => Some(DriveState::QuickStopActive),
            _ => None,
        }
    }

    /// The canonical statusword of the state (the table's value, all other bits clear).
    pub const fn statusword(self) -> u16 {
        match self {
            DriveState::NotReadyToSwitchOn => 0x00,
            DriveState::SwitchOnDisabled => 0x40,
            DriveState::ReadyToSwitchOn => 0x21,
            DriveState::SwitchedOn => 0x23,
            DriveState::OperationEnabled => 0x27,
            DriveState::QuickStopActive => 0x07,
            DriveState::FaultReactionActive => 0x0F,
            DriveState::Fault => 0x08,
        }
    }

    /// Whether the power stage is off (no torque): Not ready to switch on, Switch on
    /// disabled, Ready to switch on or Fault.
    pub const fn is_power_disabled(self) -> bool {
        matches!(
            self,
            DriveState::NotReadyToSwitchOn
                | DriveState::SwitchOnDisabled
                | DriveState::ReadyToSwitchOn
                | DriveState::Fault
        )
    }

    /// Whether the state is Fault or Fault reaction active.
    pub const fn is_fault(self) -> bool {
        matches!(self, DriveState::Fault | DriveState::FaultReactionActive)
    }
}

/// What the sequencer should bring a drive to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Goal {
    /// Operation enabled.
    Enabled,
    /// Power stage off ([`DriveState::is_power_disabled`]); from Operation enabled through a
    /// quick stop.
    Disabled,
}

/// The next controlword for a drive in `state` that should reach `goal`: one step of the
/// CiA 402 state machine.
///
/// | state | goal Enabled | goal Disabled |
/// |---|---|---|
/// | Not ready to switch on | 0x0000 (wait) | 0x0000 |
/// | Switch on disabled | 0x0006 shutdown | 0x0000 |
/// | Ready to switch on | 0x0007 switch on | 0x0000 |
/// | Switched on | 0x000F enable operation | 0x0000 |
/// | Operation enabled | 0x000F (stay) | 0x0002 quick stop |
/// | Quick stop active | 0x0000 (→ Switch on disabled, restart) | 0x0002 (let it finish) |
/// | Fault reaction active | 0x0000 (wait) | 0x0000 |
/// | Fault | 0x0080 fault reset | 0x0000 |
///
/// The fault reset acts on the rising edge of bit 7: [`Sequencer`] inserts the low phase
/// and bounds the attempts; this table alone does not.
pub const fn next_controlword(state: DriveState, goal: Goal) -> u16 {
    match goal {
        Goal::Enabled => match state {
            DriveState::NotReadyToSwitchOn => CW_DISABLE_VOLTAGE,
            DriveState::SwitchOnDisabled => CW_SHUTDOWN,
            DriveState::ReadyToSwitchOn => CW_SWITCH_ON,
            DriveState::SwitchedOn => CW_ENABLE_OPERATION,
            DriveState::OperationEnabled => CW_ENABLE_OPERATION,
            DriveState::QuickStopActive => CW_DISABLE_VOLTAGE,
            DriveState::FaultReactionActive => CW_DISABLE_VOLTAGE,
            DriveState::Fault => CW_FAULT_RESET,
        },
        Goal::Disabled => match state {
            DriveState::OperationEnabled | DriveState::QuickStopActive => CW_QUICK_STOP,
            _ => CW_DISABLE_VOLTAGE,
        },
    }
}

/// Limits of the [`Sequencer`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SequencerConfig {
    /// Cycles a drive may stay in one state (other than the goal and other than Fault,
    /// which is bounded by the reset attempts) before the sequencer reports
    /// [`SequencerStatus::Timeout`]. Default 200 (200 ms at 1 ms).
    pub transition_timeout_cycles: u32,
    /// Fault reset attempts (rising edges of bit 7) before
    /// [`SequencerStatus::ResetsExhausted`]. Default 3.
    pub max_fault_resets: u8,
    /// Cycles bit 7 is held high after each rising edge, waiting for the drive to leave
    /// Fault, before the next attempt. Default 20.
    pub fault_reset_hold_cycles: u32,
    /// Cycles the quick stop command is kept while the drive is in Quick stop active
    /// (goal Disabled) before the sequencer sends disable voltage instead, for a drive
    /// whose quick stop option code keeps it in Quick stop active. Default 100.
    pub quick_stop_cycles: u32,
}

impl Default for SequencerConfig {
    fn default() -> Self {
        SequencerConfig {
            transition_timeout_cycles: 200,
            max_fault_resets: 3,
            fault_reset_hold_cycles: 20,
            quick_stop_cycles: 100,
        }
    }
}

/// How a [`Sequencer`] is doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SequencerStatus {
    /// On the way to the goal.
    Busy,
    /// The drive is at the goal.
    Reached,
    /// The drive stayed in `state` (`None`: an undecodable statusword) for more than
    /// [`SequencerConfig::transition_timeout_cycles`].
    Timeout {
        /// Where it got stuck.
        state: Option<DriveState>,
    },
    /// The drive is still in Fault after [`SequencerConfig::max_fault_resets`] resets.
    ResetsExhausted,
}

/// One step of a [`Sequencer`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SequencerStep {
    /// The controlword to send this cycle.
    pub controlword: u16,
    /// The decoded state the step was computed from.
    pub state: Option<DriveState>,
    /// Progress.
    pub status: SequencerStatus,
}

/// Brings one drive to a [`Goal`], one controlword per cycle, with a timeout per
/// transition and a bounded number of fault resets.
///
/// With a drive that answers each controlword in the next cycle, the enable sequence from
/// Switch on disabled takes three controlwords (0x0006, 0x0007, 0x000F) and the fourth
/// call sees Operation enabled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sequencer {
    config: SequencerConfig,
    last_state: Option<Option<DriveState>>,
    cycles_in_state: u32,
    resets: u8,
    cycles_since_edge: u32,
    last_controlword: u16,
}

impl Sequencer {
    /// A sequencer that has sent nothing yet (its last controlword counts as 0x0000).
    pub const fn new(config: SequencerConfig) -> Self {
        Sequencer {
            config,
            last_state: None,
            cycles_in_state: 0,
            resets: 0,
            cycles_since_edge: 0,
            last_controlword: CW_DISABLE_VOLTAGE,
        }
    }

    /// Forgets the history: state timer, fault reset attempts and last controlword.
    pub fn reset(&mut self) {
        *self = Sequencer::new(self.config);
    }

    /// Fault reset attempts (rising edges of bit 7) so far.
    pub const fn fault_resets(&self) -> u8 {
        self.resets
    }

    /// The controlword of the last step.
    pub const fn last_controlword(&self) -> u16 {
        self.last_controlword
    }

    /// Consecutive steps (including this one) with the current decoded state.
    pub const fn cycles_in_state(&self) -> u32 {
        self.cycles_in_state
    }

    /// One cycle: the drive reported `statusword`; returns the controlword to send.
    pub fn step(&mut self, statusword: u16, goal: Goal) -> SequencerStep {
        let state = DriveState::decode(statusword);
        if self.last_state == Some(state) {
            self.cycles_in_state = self.cycles_in_state.saturating_add(1);
        } else {
            self.last_state = Some(state);
            self.cycles_in_state = 1;
        }
        let timed_out = self.cycles_in_state > self.config.transition_timeout_cycles;
        let (controlword, status) = match (state, goal) {
            // An undecodable statusword: keep the last command, time out eventually.
            (None, _) => (
                self.last_controlword,
                if timed_out {
                    SequencerStatus::Timeout { state }
                } else {
                    SequencerStatus::Busy
                },
            ),
            (Some(DriveState::OperationEnabled), Goal::Enabled) => {
                (CW_ENABLE_OPERATION, SequencerStatus::Reached)
            }
            (Some(DriveState::Fault), Goal::Enabled) => self.fault_reset(),
            (Some(s), Goal::Disabled) if s.is_power_disabled() => {
                (CW_DISABLE_VOLTAGE, SequencerStatus::Reached)
            }
            (Some(DriveState::QuickStopActive), Goal::Disabled)
                if self.cycles_in_state > self.config.quick_stop_cycles =>
            {
                (CW_DISABLE_VOLTAGE, self.busy_or_timeout(state, timed_out))
            }
            (Some(s), g) => (
                next_controlword(s, g),
                self.busy_or_timeout(state, timed_out),
            ),
        };
        if state != Some(DriveState::Fault) {
            self.cycles_since_edge = 0;
        }
        self.last_controlword = controlword;
        SequencerStep {
            controlword,
            state,
            status,
        }
    }

    fn busy_or_timeout(&self, state: Option<DriveState>, timed_out: bool) -> SequencerStatus {
        if timed_out {
            SequencerStatus::Timeout { state }
        } else {
            SequencerStatus::Busy
        }
    }

    /// Fault with goal Enabled: a rising edge of bit 7, held for
    /// `fault_reset_hold_cycles`, then one low cycle, then the next edge; bounded.
    fn fault_reset(&mut self) -> (u16, SequencerStatus) {
        let high = self.last_controlword & CW_FAULT_RESET != 0;
        if high {
            self.cycles_since_edge = self.cycles_since_edge.saturating_add(1);
            if self.cycles_since_edge < self.config.fault_reset_hold_cycles {
                return (CW_FAULT_RESET, SequencerStatus::Busy);
            }
            if self.resets >= self.config.max_fault_resets {
                return (CW_DISABLE_VOLTAGE, SequencerStatus::ResetsExhausted);
            }
            // Drop bit 7 for one cycle to prepare the next edge.
            return (CW_DISABLE_VOLTAGE, SequencerStatus::Busy);
        }
        if self.resets >= self.config.max_fault_resets {
            return (CW_DISABLE_VOLTAGE, SequencerStatus::ResetsExhausted);
        }
        self.resets = self.resets.saturating_add(1);
        self.cycles_since_edge = 0;
        (CW_FAULT_RESET, SequencerStatus::Busy)
    }
}

impl Default for Sequencer {
    fn default() -> Self {
        Sequencer::new(SequencerConfig::default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn canonical_statuswords_round_trip() {
        for s in DriveState::ALL {
            assert_eq!(DriveState::decode(s.statusword()), Some(s));
        }
    }

    #[test]
    fn undefined_patterns_decode_to_none() {
        // Bits 0..3 = 0001 with bit 5 clear: not in the table.
        assert_eq!(DriveState::decode(0x0001), None);
        assert_eq!(DriveState::decode(0x0003), None);
        assert_eq!(DriveState::decode(0x0041), None);
    }
}
