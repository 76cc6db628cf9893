//! Test rig shared by the supervisor tests (`#[path = "supervisor_rig.rs"] mod rig;`):
//! four CiA 402 drives that answer each controlword in the next cycle, EL3356-like load
//! cells with a toggle bit, working counters, AL states and a first-order cable model
//! `du/dt = −k·v` (paying out relaxes the cable). Built as its own (empty) test too.

#![allow(dead_code)]

use taut_runtime::supervisor::cia402::CW_FAULT_RESET;
use taut_runtime::supervisor::{
    AlState, Config, CycleReport, DriveState, LoadCell, ModelReport, Outputs, State, Supervisor,
    Wkc, load_cell_bits,
};

/// Cables / drives.
pub const M: usize = 4;
/// Devices on the bus: coupler, 4 drives, 4 load-cell terminals.
pub const DEVICES: usize = 9;
/// Period (ns).
pub const PERIOD: u64 = 1_000_000;
/// Manufacturer / informational bits the drives set on top of the state (voltage enabled,
/// remote, target reached): must not change the decoding.
pub const EXTRA_SW_BITS: u16 = 0x0010 | 0x0200 | 0x0400;
/// Cable stiffness of the first-order model (N/m): EA = 20 kN over 0.7 m.
pub const K_CABLE: f64 = 20_000.0 / 0.7;

/// A CiA 402 drive: applies the controlword it receives; its statusword shows the new
/// state in the next cycle.
#[derive(Clone, Copy, Debug)]
pub struct Drive {
    pub state: DriveState,
    last_cw: u16,
    /// Fault resets that fail before one succeeds (u32::MAX: the fault never clears).
    pub failing_resets: u32,
    /// Quick stop completes after this many cycles in Quick stop active.
    pub quick_stop_cycles: u32,
    in_quick_stop: u32,
}

impl Drive {
    pub fn new(state: DriveState) -> Self {
        Drive {
            state,
            last_cw: 0,
            failing_resets: 0,
            quick_stop_cycles: 3,
            in_quick_stop: 0,
        }
    }

    pub fn statusword(&self) -> u16 {
        self.state.statusword() | EXTRA_SW_BITS
    }

    /// The drive's reaction to a controlword (CiA 402 transitions).
    pub fn apply(&mut self, cw: u16) {
        use DriveState::*;
        let rising_reset = cw & CW_FAULT_RESET != 0 && self.last_cw & CW_FAULT_RESET == 0;
        self.last_cw = cw;
        let low = cw & 0x0F;
        let disable_voltage = low & 0b0010 == 0;
        let quick_stop = !disable_voltage && low & 0b0100 == 0;
        let shutdown = !disable_voltage && !quick_stop && low & 0b0111 == 0b0110;
        let switch_on = low & 0b1111 == 0b0111;
        let enable = low & 0b1111 == 0b1111;
        self.state = match self.state {
            NotReadyToSwitchOn => SwitchOnDisabled,
            SwitchOnDisabled if shutdown => ReadyToSwitchOn,
            ReadyToSwitchOn | SwitchedOn | OperationEnabled if disable_voltage => SwitchOnDisabled,
            ReadyToSwitchOn | SwitchedOn if quick_stop => SwitchOnDisabled,
            OperationEnabled if quick_stop => {
                self.in_quick_stop = 0;
                QuickStopActive
            }
            QuickStopActive => {
                self.in_quick_stop += 1;
                if disable_voltage || self.in_quick_stop >= self.quick_stop_cycles {
                    SwitchOnDisabled
                } else {
                    QuickStopActive
                }
            }
            SwitchedOn | OperationEnabled if shutdown => ReadyToSwitchOn,
            ReadyToSwitchOn if switch_on => SwitchedOn,
            OperationEnabled if switch_on => SwitchedOn,
            SwitchedOn if enable => OperationEnabled,
            FaultReactionActive => Fault,
            Fault if rising_reset => {
                if self.failing_resets == 0 {
                    SwitchOnDisabled
                } else {
                    self.failing_resets = self.failing_resets.saturating_sub(1);
                    Fault
                }
            }
            s => s,
        };
    }
}

/// The whole robot around one supervisor.
pub struct Rig {
    pub sup: Supervisor<M>,
    pub config: Config,
    pub time_ns: u64,
    pub drives: [Drive; M],
    /// Statusword overrides (sent instead of the drive's own).
    pub statusword_override: [Option<u16>; M],
    pub toggles: [bool; M],
    /// Cables whose toggle does not flip.
    pub frozen: [bool; M],
    /// Extra load-cell status bits.
    pub lc_bits: [u16; M],
    /// Cable tensions (N); evolve with the cable model when `cable_model` is set.
    pub forces: [f64; M],
    pub cable_model: bool,
    pub wkc: [Wkc; 2],
    pub al: [AlState; DEVICES],
    pub commanded: [f64; M],
    pub measured: [f64; M],
    pub duration_ns: u64,
    pub overran: bool,
    /// Added to the next report's time (jitter or a gap).
    pub time_offset_ns: i64,
    pub out: Outputs<M>,
    /// The cycle's outputs do not reach the drives (a lost frame): they keep their last
    /// controlword and speed.
    pub outputs_lost: bool,
    /// The cable speed each drive follows (the last one that reached it).
    pub applied: [f64; M],
    /// The model side of the report (the plausibility checks run only with one).
    pub model: Option<ModelReport<M>>,
}

impl Rig {
    pub fn new(config: Config) -> Self {
        let sup = Supervisor::<M>::new(config, 0).expect("valid config");
        let out = *sup.outputs();
        Rig {
            sup,
            config,
            time_ns: 0,
            drives: [Drive::new(DriveState::SwitchOnDisabled); M],
            statusword_override: [None; M],
            toggles: [false; M],
            frozen: [false; M],
            lc_bits: [0; M],
            forces: [60.0; M],
            cable_model: false,
            wkc: [Wkc::ok(12), Wkc::ok(6)],
            al: [AlState::Op; DEVICES],
            commanded: [0.0; M],
            measured: [0.0; M],
            duration_ns: 300_000,
            overran: false,
            time_offset_ns: 0,
            out,
            outputs_lost: false,
            applied: [0.0; M],
            model: None,
        }
    }

    pub fn statuswords(&self) -> [u16; M] {
        std::array::from_fn(|i| {
            self.statusword_override[i].unwrap_or_else(|| self.drives[i].statusword())
        })
    }

    pub fn load_cells(&self) -> [LoadCell; M] {
        std::array::from_fn(|i| LoadCell {
            status: self.lc_bits[i]
                | if self.toggles[i] {
                    load_cell_bits::TXPDO_TOGGLE
                } else {
                    0
                },
            force: self.forces[i],
        })
    }

    /// The report time of the next cycle.
    pub fn report_time(&self) -> u64 {
        (self.time_ns as i64 + self.time_offset_ns).max(0) as u64
    }

    /// One cycle: report → supervisor → drives, cable model, time, toggles.
    pub fn cycle(&mut self) -> Outputs<M> {
        let exchanges = self.wkc;
        let al = self.al;
        let report = CycleReport {
            time_ns: self.report_time(),
            cycle_duration_ns: self.duration_ns,
            overran: self.overran,
            exchanges: &exchanges,
            al_states: &al,
            statuswords: self.statuswords(),
            load_cells: self.load_cells(),
            commanded_speed: self.commanded,
            measured_speed: self.measured,
            model: self.model.as_ref(),
        };
        self.out = *self.sup.step(&report);
        self.after(true);
        self.out
    }

    /// One cycle whose inputs did not arrive: only the watchdog check.
    pub fn missed_cycle(&mut self) -> Outputs<M> {
        self.out = *self.sup.check_watchdog(self.report_time());
        self.after(false);
        self.out
    }

    /// Makes every exchange of the next reports come back empty (`lost`) and their
    /// outputs not reach the drives, or restores the full working counters.
    pub fn set_bus_lost(&mut self, lost: bool) {
        for w in &mut self.wkc {
            w.actual = if lost { 0 } else { w.expected };
        }
        self.outputs_lost = lost;
    }

    fn after(&mut self, delivered: bool) {
        if delivered && !self.outputs_lost {
            for i in 0..M {
                self.drives[i].apply(self.out.controlwords[i]);
            }
        }
        if !self.outputs_lost {
            self.applied = self.out.cable_speed;
        }
        if self.cable_model {
            let dt = PERIOD as f64 * 1e-9;
            for i in 0..M {
                let v = if self.drives[i].state == DriveState::OperationEnabled {
                    self.applied[i]
                } else {
                    0.0
                };
                self.measured[i] = v;
                self.forces[i] = (self.forces[i] - K_CABLE * v * dt).max(0.0);
            }
        }
        self.time_ns += PERIOD;
        for i in 0..M {
            if !self.frozen[i] {
                self.toggles[i] = !self.toggles[i];
            }
        }
    }

    /// Cycles until Running (panics after 100).
    pub fn start(&mut self) -> usize {
        for n in 1..=100 {
            if self.cycle().state == State::Running {
                return n;
            }
        }
        panic!("not running after 100 cycles: {:?}", self.sup.state());
    }

    /// A rig already running, its log drained.
    pub fn running(config: Config) -> Self {
        let mut rig = Rig::new(config);
        rig.start();
        assert_eq!(rig.sup.drain_faults().count(), 0);
        rig
    }
}

#[test]
fn rig_starts() {
    let mut rig = Rig::new(Config::default());
    assert_eq!(rig.start(), 4);
}
