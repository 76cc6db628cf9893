//! CiA 402: statusword decoding for every row of the table (and with manufacturer bits),
//! the state × goal → controlword table, the enable sequence, fault reset and timeouts.

#[path = "supervisor_rig.rs"]
mod rig;

use rig::Drive;
use taut_runtime::supervisor::cia402::{
    CW_DISABLE_VOLTAGE, CW_ENABLE_OPERATION, CW_FAULT_RESET, CW_QUICK_STOP, CW_SHUTDOWN,
    CW_SWITCH_ON, next_controlword,
};
use taut_runtime::supervisor::{DriveState, Goal, Sequencer, SequencerConfig, SequencerStatus};

use DriveState::*;

/// (statusword, state): every row of the CiA 402 table with the "x" bits clear, then set,
/// then with manufacturer / informational bits (4, 7, 8–15) on top.
const STATUSWORDS: &[(u16, Option<DriveState>)] = &[
    // xxxx xxxx x0xx 0000
    (0x0000, Some(NotReadyToSwitchOn)),
    (0x0020, Some(NotReadyToSwitchOn)),
    (0x0010, Some(NotReadyToSwitchOn)),
    // xxxx xxxx x1xx 0000
    (0x0040, Some(SwitchOnDisabled)),
    (0x0060, Some(SwitchOnDisabled)),
    (0x0250, Some(SwitchOnDisabled)), // remote + voltage enabled
    // xxxx xxxx x01x 0001
    (0x0021, Some(ReadyToSwitchOn)),
    (0x0031, Some(ReadyToSwitchOn)),
    (0x0231, Some(ReadyToSwitchOn)),
    // xxxx xxxx x01x 0011
    (0x0023, Some(SwitchedOn)),
    (0x0033, Some(SwitchedOn)),
    (0x02B3, Some(SwitchedOn)), // + warning
    // xxxx xxxx x01x 0111
    (0x0027, Some(OperationEnabled)),
    (0x0037, Some(OperationEnabled)),
    (0x0637, Some(OperationEnabled)), // EPOS4 in CSV: remote, target reached
    (0x1637, Some(OperationEnabled)), // + mode-specific bit 12
    (0xF637, Some(OperationEnabled)), // + bits 13..15
    (0x0EB7, Some(OperationEnabled)), // + internal limit, warning
    // xxxx xxxx x00x 0111
    (0x0007, Some(QuickStopActive)),
    (0x0017, Some(QuickStopActive)),
    (0x0217, Some(QuickStopActive)),
    // xxxx xxxx x0xx 1111
    (0x000F, Some(FaultReactionActive)),
    (0x002F, Some(FaultReactionActive)),
    (0x021F, Some(FaultReactionActive)),
    // xxxx xxxx x0xx 1000
    (0x0008, Some(Fault)),
    (0x0028, Some(Fault)),
    (0x0218, Some(Fault)),
    (0x8298, Some(Fault)),
    // Not in the table.
    (0x0001, None), // x00x 0001
    (0x0003, None),
    (0x0041, None), // bit 6 with bit 0
    (0x0067, None), // "Operation enabled" with switch on disabled set
    (0x0048, None), // fault with switch on disabled
    (0x0004, None),
    (0x0002, None),
];

#[test]
fn statusword_table() {
    for &(sw, state) in STATUSWORDS {
        assert_eq!(DriveState::decode(sw), state, "statusword {sw:#06x}");
    }
}

#[test]
fn every_low_byte_with_every_high_byte_decodes_the_same() {
    for low in 0u16..=0xFF {
        let reference = DriveState::decode(low);
        for high in [0x0100u16, 0x0200, 0x0400, 0x0800, 0x1000, 0x8000, 0xFF00] {
            assert_eq!(
                DriveState::decode(low | high),
                reference,
                "{:#06x}",
                low | high
            );
        }
        // Bits 4 and 7 do not take part either.
        assert_eq!(DriveState::decode(low ^ 0x0090), reference, "{low:#06x}");
    }
}

#[test]
fn canonical_statusword_of_each_state() {
    let expected = [0x00, 0x40, 0x21, 0x23, 0x27, 0x07, 0x0F, 0x08];
    for (s, sw) in DriveState::ALL.into_iter().zip(expected) {
        assert_eq!(s.statusword(), sw, "{s:?}");
        assert_eq!(DriveState::decode(sw), Some(s));
    }
}

#[test]
fn state_times_goal_table() {
    let table: [(DriveState, u16, u16); 8] = [
        (NotReadyToSwitchOn, CW_DISABLE_VOLTAGE, CW_DISABLE_VOLTAGE),
        (SwitchOnDisabled, CW_SHUTDOWN, CW_DISABLE_VOLTAGE),
        (ReadyToSwitchOn, CW_SWITCH_ON, CW_DISABLE_VOLTAGE),
        (SwitchedOn, CW_ENABLE_OPERATION, CW_DISABLE_VOLTAGE),
        (OperationEnabled, CW_ENABLE_OPERATION, CW_QUICK_STOP),
        (QuickStopActive, CW_DISABLE_VOLTAGE, CW_QUICK_STOP),
        (FaultReactionActive, CW_DISABLE_VOLTAGE, CW_DISABLE_VOLTAGE),
        (Fault, CW_FAULT_RESET, CW_DISABLE_VOLTAGE),
    ];
    for (state, enabled, disabled) in table {
        assert_eq!(next_controlword(state, Goal::Enabled), enabled, "{state:?}");
        assert_eq!(
            next_controlword(state, Goal::Disabled),
            disabled,
            "{state:?}"
        );
    }
    assert_eq!(
        (
            CW_SHUTDOWN,
            CW_SWITCH_ON,
            CW_ENABLE_OPERATION,
            CW_DISABLE_VOLTAGE,
            CW_QUICK_STOP
        ),
        (0x0006, 0x0007, 0x000F, 0x0000, 0x0002)
    );
}

/// Runs a sequencer against a drive model; returns the controlwords sent until (and
/// excluding) the step that reports Reached, and that step's status.
fn run(
    drive: &mut Drive,
    goal: Goal,
    config: SequencerConfig,
    max: usize,
) -> (Vec<u16>, SequencerStatus) {
    let mut seq = Sequencer::new(config);
    let mut sent = Vec::new();
    for _ in 0..max {
        let step = seq.step(drive.statusword(), goal);
        if step.status != SequencerStatus::Busy {
            return (sent, step.status);
        }
        sent.push(step.controlword);
        drive.apply(step.controlword);
    }
    (sent, SequencerStatus::Busy)
}

#[test]
fn enable_from_switch_on_disabled_in_three_controlwords() {
    let mut drive = Drive::new(SwitchOnDisabled);
    let (sent, status) = run(&mut drive, Goal::Enabled, SequencerConfig::default(), 20);
    assert_eq!(status, SequencerStatus::Reached);
    assert_eq!(sent, [CW_SHUTDOWN, CW_SWITCH_ON, CW_ENABLE_OPERATION]);
    assert_eq!(drive.state, OperationEnabled);
}

#[test]
fn enable_from_each_state() {
    // (start, controlwords until Operation enabled)
    let cases: [(DriveState, usize); 7] = [
        (NotReadyToSwitchOn, 4), // waits one cycle for the drive's own transition
        (SwitchOnDisabled, 3),
        (ReadyToSwitchOn, 2),
        (SwitchedOn, 1),
        (OperationEnabled, 0),
        (QuickStopActive, 4), // disable voltage, then the full sequence
        (Fault, 4),           // reset edge, then the full sequence
    ];
    for (start, n) in cases {
        let mut drive = Drive::new(start);
        let (sent, status) = run(&mut drive, Goal::Enabled, SequencerConfig::default(), 50);
        assert_eq!(status, SequencerStatus::Reached, "{start:?}");
        assert_eq!(sent.len(), n, "{start:?}: {sent:x?}");
    }
}

#[test]
fn disable_from_operation_enabled_through_quick_stop() {
    let mut drive = Drive::new(OperationEnabled);
    drive.quick_stop_cycles = 3;
    let (sent, status) = run(&mut drive, Goal::Disabled, SequencerConfig::default(), 50);
    assert_eq!(status, SequencerStatus::Reached);
    assert_eq!(sent, [CW_QUICK_STOP; 4]);
    assert_eq!(drive.state, SwitchOnDisabled);
}

#[test]
fn disable_voltage_after_a_quick_stop_that_does_not_end() {
    let mut drive = Drive::new(OperationEnabled);
    drive.quick_stop_cycles = u32::MAX; // stays in Quick stop active (option code 5..8)
    let config = SequencerConfig {
        quick_stop_cycles: 10,
        ..SequencerConfig::default()
    };
    let (sent, status) = run(&mut drive, Goal::Disabled, config, 50);
    assert_eq!(status, SequencerStatus::Reached);
    // One quick stop from Operation enabled, 10 in Quick stop active, then disable voltage.
    assert_eq!(sent.len(), 12, "{sent:x?}");
    assert!(sent[..11].iter().all(|&c| c == CW_QUICK_STOP));
    assert_eq!(sent[11], CW_DISABLE_VOLTAGE);
}

#[test]
fn fault_reset_is_a_rising_edge_and_bounded() {
    let config = SequencerConfig {
        max_fault_resets: 3,
        fault_reset_hold_cycles: 4,
        ..SequencerConfig::default()
    };
    // Two resets fail, the third clears the fault.
    let mut drive = Drive::new(Fault);
    drive.failing_resets = 2;
    let mut seq = Sequencer::new(config);
    let mut sent = Vec::new();
    let mut reached = false;
    for _ in 0..100 {
        let step = seq.step(drive.statusword(), Goal::Enabled);
        if step.status == SequencerStatus::Reached {
            reached = true;
            break;
        }
        assert_eq!(step.status, SequencerStatus::Busy);
        sent.push(step.controlword);
        drive.apply(step.controlword);
    }
    assert!(reached);
    assert_eq!(seq.fault_resets(), 3);
    // Attempt k: 0x0080 held for 4 cycles, then 0x0000 once; the third edge clears it.
    let mut expected = Vec::new();
    for _ in 0..2 {
        expected.extend([CW_FAULT_RESET; 4]);
        expected.push(CW_DISABLE_VOLTAGE);
    }
    expected.push(CW_FAULT_RESET);
    expected.extend([CW_SHUTDOWN, CW_SWITCH_ON, CW_ENABLE_OPERATION]);
    assert_eq!(sent, expected);
    let edges = sent
        .windows(2)
        .filter(|w| w[0] & 0x80 == 0 && w[1] & 0x80 != 0)
        .count()
        + usize::from(sent[0] & 0x80 != 0);
    assert_eq!(edges, 3);

    // A fault that never clears: exactly max_fault_resets edges, then ResetsExhausted.
    let mut drive = Drive::new(Fault);
    drive.failing_resets = u32::MAX;
    let (sent, status) = run(&mut drive, Goal::Enabled, config, 100);
    assert_eq!(status, SequencerStatus::ResetsExhausted);
    assert_eq!(sent.len(), 3 * 4 + 2, "{sent:x?}");
    let mut seq = Sequencer::new(config);
    let mut edges = 0;
    let mut prev = 0;
    for _ in 0..200 {
        let step = seq.step(drive.statusword(), Goal::Enabled);
        if step.controlword & 0x80 != 0 && prev & 0x80 == 0 {
            edges += 1;
        }
        prev = step.controlword;
        drive.apply(step.controlword);
    }
    assert_eq!(edges, 3);
    assert_eq!(seq.last_controlword(), CW_DISABLE_VOLTAGE);
}

#[test]
fn transition_timeout_in_cycles() {
    let config = SequencerConfig {
        transition_timeout_cycles: 5,
        ..SequencerConfig::default()
    };
    // A drive stuck in Switch on disabled (ignores shutdown).
    let mut seq = Sequencer::new(config);
    let sw = SwitchOnDisabled.statusword();
    for k in 1..=5 {
        let step = seq.step(sw, Goal::Enabled);
        assert_eq!(step.status, SequencerStatus::Busy, "cycle {k}");
        assert_eq!(step.controlword, CW_SHUTDOWN);
    }
    assert_eq!(
        seq.step(sw, Goal::Enabled).status,
        SequencerStatus::Timeout {
            state: Some(SwitchOnDisabled)
        }
    );
    // An undecodable statusword keeps the last controlword and times out too.
    let mut seq = Sequencer::new(config);
    seq.step(SwitchOnDisabled.statusword(), Goal::Enabled);
    for _ in 0..5 {
        let step = seq.step(0x0001, Goal::Enabled);
        assert_eq!(step.controlword, CW_SHUTDOWN);
        assert_eq!(step.status, SequencerStatus::Busy);
    }
    assert_eq!(
        seq.step(0x0001, Goal::Enabled).status,
        SequencerStatus::Timeout { state: None }
    );
    // Progress resets the timer: each state may take up to 5 cycles.
    let mut seq = Sequencer::new(config);
    for state in [SwitchOnDisabled, ReadyToSwitchOn, SwitchedOn] {
        for _ in 0..5 {
            assert_eq!(
                seq.step(state.statusword(), Goal::Enabled).status,
                SequencerStatus::Busy
            );
        }
    }
    assert_eq!(
        seq.step(OperationEnabled.statusword(), Goal::Enabled)
            .status,
        SequencerStatus::Reached
    );
}
