//! The emulated devices of the paper's segment: maxon EPOS4 (CiA 402 drive, CSV mode),
//! Beckhoff EK1100 (coupler, no process data) and Beckhoff EL3356 (load-cell terminal):
//! their SII images, object dictionaries and device-side models.

use crate::coe::{Access, Dictionary, Entry, Mappable};
use crate::dc::DcUnit;
use crate::esc::SubDevice;
use crate::sii::{MAILBOX_COE, SiiDescription, SiiPdo, SiiPdoEntry, SiiSyncManager};

/// maxon's vendor id.
pub const VENDOR_MAXON: u32 = 0x0000_00FB;
/// Beckhoff's vendor id.
pub const VENDOR_BECKHOFF: u32 = 0x0000_0002;
/// EPOS4 product code.
pub const EPOS4_PRODUCT: u32 = 0x6350_0000;
/// EK1100 product code.
pub const EK1100_PRODUCT: u32 = 0x044C_2C52;
/// EL3356 product code.
pub const EL3356_PRODUCT: u32 = 0x0D1C_3052;

/// 0x60A9 value for rpm (the EPOS4 default).
pub const VELOCITY_UNIT_RPM: u32 = 0x00B4_4700;
/// 0x60A9 value for 0.001 rpm.
pub const VELOCITY_UNIT_MILLI_RPM: u32 = 0xFDB4_4700;

/// rpm per unit of a 0x60A9 velocity unit (`prefix · rev/min`); `None` if the unit is not
/// rpm-based.
pub fn rpm_per_unit(code: u32) -> Option<f64> {
    if code & 0x00FF_FFFF != 0x00B4_4700 {
        return None;
    }
    let prefix = (code >> 24) as u8 as i8;
    Some(10f64.powi(i32::from(prefix)))
}

/// States of the CiA 402 drive state machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cia402 {
    /// Not ready to switch on (boot).
    NotReadyToSwitchOn,
    /// Switch on disabled.
    SwitchOnDisabled,
    /// Ready to switch on.
    ReadyToSwitchOn,
    /// Switched on.
    SwitchedOn,
    /// Operation enabled.
    OperationEnabled,
    /// Quick stop active.
    QuickStopActive,
    /// Fault reaction active.
    FaultReactionActive,
    /// Fault.
    Fault,
}

impl Cia402 {
    /// The state bits of the statusword (0x6041), without informational bits.
    pub fn state_bits(self) -> u16 {
        match self {
            Cia402::NotReadyToSwitchOn => 0x0000,
            Cia402::SwitchOnDisabled => 0x0040,
            Cia402::ReadyToSwitchOn => 0x0021,
            Cia402::SwitchedOn => 0x0023,
            Cia402::OperationEnabled => 0x0027,
            Cia402::QuickStopActive => 0x0007,
            Cia402::FaultReactionActive => 0x000F,
            Cia402::Fault => 0x0008,
        }
    }
}

/// Device-side model of an EPOS4: the CiA 402 state machine and fault injection.
#[derive(Clone, Debug)]
pub struct DriveModel {
    /// Current state.
    pub state: Cia402,
    last_cw: u16,
    /// A fault to enter at the next cycle (error code for 0x603F).
    pub pending_fault: Option<u16>,
    /// Whether fault resets fail (the fault stays).
    pub sticky_fault: bool,
    /// Cycles a quick stop takes before the drive is in Switch on disabled.
    pub quick_stop_cycles: u32,
    qs_count: u32,
}

impl Default for DriveModel {
    fn default() -> Self {
        DriveModel {
            state: Cia402::NotReadyToSwitchOn,
            last_cw: 0,
            pending_fault: None,
            sticky_fault: false,
            quick_stop_cycles: 3,
            qs_count: 0,
        }
    }
}

impl DriveModel {
    /// Applies controlword `cw` (one cycle). Returns the error code to store in 0x603F
    /// when a fault is entered.
    pub fn step(&mut self, cw: u16) -> Option<u16> {
        use Cia402::*;
        let rising_reset = cw & 0x0080 != 0 && self.last_cw & 0x0080 == 0;
        self.last_cw = cw;
        let mut entered_fault = None;
        if let Some(code) = self.pending_fault.take() {
            if !matches!(self.state, Fault | FaultReactionActive) {
                self.state = FaultReactionActive;
                return Some(code);
            }
            entered_fault = Some(code);
        }
        let disable_voltage = cw & 0x0002 == 0;
        let quick_stop = !disable_voltage && cw & 0x0004 == 0;
        let shutdown = cw & 0x0087 == 0x0006;
        let switch_on = cw & 0x008F == 0x0007;
        let enable = cw & 0x008F == 0x000F;
        self.state = match self.state {
            NotReadyToSwitchOn => SwitchOnDisabled,
            FaultReactionActive => Fault,
            Fault if rising_reset && !self.sticky_fault => SwitchOnDisabled,
            Fault => Fault,
            SwitchOnDisabled if shutdown => ReadyToSwitchOn,
            SwitchOnDisabled => SwitchOnDisabled,
            ReadyToSwitchOn | SwitchedOn if disable_voltage || quick_stop => SwitchOnDisabled,
            ReadyToSwitchOn if switch_on || enable => SwitchedOn,
            ReadyToSwitchOn => ReadyToSwitchOn,
            SwitchedOn if shutdown => ReadyToSwitchOn,
            SwitchedOn if enable => OperationEnabled,
            SwitchedOn => SwitchedOn,
            OperationEnabled if disable_voltage => SwitchOnDisabled,
            OperationEnabled if quick_stop => {
                self.qs_count = 0;
                QuickStopActive
            }
            OperationEnabled if shutdown => ReadyToSwitchOn,
            OperationEnabled if switch_on => SwitchedOn,
            OperationEnabled => OperationEnabled,
            QuickStopActive if disable_voltage => SwitchOnDisabled,
            QuickStopActive => {
                self.qs_count += 1;
                if self.qs_count >= self.quick_stop_cycles {
                    SwitchOnDisabled
                } else {
                    QuickStopActive
                }
            }
        };
        entered_fault
    }

    /// Full statusword: state bits, voltage enabled (bit 4), remote (bit 9), and in
    /// Operation enabled "drive follows the command value" (bit 12).
    pub fn statusword(&self) -> u16 {
        let mut sw = self.state.state_bits() | 0x0010 | 0x0200;
        if self.state == Cia402::OperationEnabled {
            sw |= 0x1000;
        }
        sw
    }
}

/// Device-side model of an EL3356: toggle bit and status bits.
#[derive(Clone, Debug, Default)]
pub struct LoadCellModel {
    /// Current TxPDO toggle (bit 15).
    pub toggle: bool,
    /// Whether the toggle stops flipping (stale samples).
    pub frozen: bool,
    /// Extra status bits (error, overrange, …) set by fault injection.
    pub status_bits: u16,
}

impl LoadCellModel {
    /// The status word with the toggle.
    pub fn status(&self) -> u16 {
        self.status_bits | if self.toggle { 0x8000 } else { 0 }
    }
}

/// The device-side model of a SubDevice.
#[derive(Clone, Debug)]
pub enum Model {
    /// A CiA 402 drive.
    Drive(DriveModel),
    /// A load-cell terminal.
    LoadCell(LoadCellModel),
    /// No application (coupler).
    Coupler,
}

fn mailbox_sms() -> Vec<SiiSyncManager> {
    vec![
        SiiSyncManager {
            start: 0x1000,
            len: 128,
            control: 0x26,
            enable: 0x01,
            usage: 1,
        },
        SiiSyncManager {
            start: 0x1080,
            len: 128,
            control: 0x22,
            enable: 0x01,
            usage: 2,
        },
        SiiSyncManager {
            start: 0x1100,
            len: 0,
            control: 0x64,
            enable: 0x01,
            usage: 3,
        },
        SiiSyncManager {
            start: 0x1180,
            len: 0,
            control: 0x20,
            enable: 0x01,
            usage: 4,
        },
    ]
}

fn identity(d: &mut Dictionary, vendor: u32, product: u32, revision: u32, serial: u32) {
    d.ro(0x1018, 0, &[4]);
    d.ro(0x1018, 1, &vendor.to_le_bytes());
    d.ro(0x1018, 2, &product.to_le_bytes());
    d.ro(0x1018, 3, &revision.to_le_bytes());
    d.ro(0x1018, 4, &serial.to_le_bytes());
}

fn pdo_entries(list: &[u32]) -> Vec<SiiPdoEntry> {
    list.iter()
        .map(|m| SiiPdoEntry {
            index: (m >> 16) as u16,
            sub: ((m >> 8) & 0xFF) as u8,
            data_type: 0,
            bits: (m & 0xFF) as u8,
        })
        .collect()
}

/// EPOS4 default RxPDO 1 (0x1600): controlword, target position, velocity offset, torque
/// offset, modes of operation — not the runtime's layout, so that remapping shows.
pub const EPOS4_DEFAULT_RX: [u32; 5] = [
    0x6040_0010,
    0x607A_0020,
    0x60B1_0020,
    0x60B2_0010,
    0x6060_0008,
];
/// EPOS4 default TxPDO 1 (0x1A00): statusword, position actual, velocity actual, torque
/// actual, modes display.
pub const EPOS4_DEFAULT_TX: [u32; 5] = [
    0x6041_0010,
    0x6064_0020,
    0x606C_0020,
    0x6077_0010,
    0x6061_0008,
];

fn epos4_dictionary(serial: u32) -> Dictionary {
    let mut d = Dictionary::new();
    d.ro(0x1000, 0, &0x0002_0192u32.to_le_bytes());
    d.string(0x1008, "EPOS4");
    d.string(0x1009, "1.0 (emulated)");
    d.string(0x100A, "0x0170 (emulated)");
    identity(&mut d, VENDOR_MAXON, EPOS4_PRODUCT, 0x0160_0000, serial);
    d.list(0x1600, 8, 4, &EPOS4_DEFAULT_RX);
    d.list(0x1601, 8, 4, &[]);
    d.list(0x1A00, 8, 4, &EPOS4_DEFAULT_TX);
    d.list(0x1A01, 8, 4, &[]);
    d.ro(0x1C00, 0, &[4]);
    for (s, t) in [1u8, 2, 3, 4].into_iter().enumerate() {
        d.ro(0x1C00, s as u8 + 1, &[t]);
    }
    d.list(0x1C12, 2, 2, &[0x1600]);
    d.list(0x1C13, 2, 2, &[0x1A00]);
    d.ro(0x603F, 0, &0u16.to_le_bytes());
    d.pdo_object(0x6040, 0, &0u16.to_le_bytes(), Mappable::Rx);
    d.pdo_object(0x6041, 0, &0u16.to_le_bytes(), Mappable::Tx);
    let mut mode = Entry::new(vec![0], Access::Rw, Mappable::Rx);
    mode.allowed = vec![-1, -2, 0, 1, 3, 6, 8, 9, 10];
    d.insert(0x6060, 0, mode);
    d.pdo_object(0x6061, 0, &[0], Mappable::Tx);
    d.pdo_object(0x6064, 0, &0i32.to_le_bytes(), Mappable::Tx);
    d.pdo_object(0x606C, 0, &0i32.to_le_bytes(), Mappable::Tx);
    d.pdo_object(0x6077, 0, &0i16.to_le_bytes(), Mappable::Tx);
    d.pdo_object(0x607A, 0, &0i32.to_le_bytes(), Mappable::Rx);
    d.pdo_object(0x60B1, 0, &0i32.to_le_bytes(), Mappable::Rx);
    d.pdo_object(0x60B2, 0, &0i16.to_le_bytes(), Mappable::Rx);
    d.pdo_object(0x60FF, 0, &0i32.to_le_bytes(), Mappable::Rx);
    let mut unit = Entry::new(
        VELOCITY_UNIT_RPM.to_le_bytes().to_vec(),
        Access::Rw,
        Mappable::No,
    );
    unit.allowed = vec![
        i64::from(VELOCITY_UNIT_RPM),
        i64::from(VELOCITY_UNIT_MILLI_RPM),
        0xFEB4_4700,
        0xFFB4_4700,
    ];
    d.insert(0x60A9, 0, unit);
    d.ro(0x6502, 0, &0x0000_03EDu32.to_le_bytes());
    d
}

fn el3356_dictionary(serial: u32) -> Dictionary {
    let mut d = Dictionary::new();
    d.ro(0x1000, 0, &0x0000_1389u32.to_le_bytes());
    d.string(0x1008, "EL3356");
    d.string(0x1009, "00 (emulated)");
    d.string(0x100A, "01 (emulated)");
    identity(&mut d, VENDOR_BECKHOFF, EL3356_PRODUCT, 0x0012_0000, serial);
    d.list(0x1600, 1, 4, &[0x7000_0110]);
    d.list(0x1A00, 1, 4, &[0x6000_0110]);
    d.list(0x1A01, 1, 4, &[0x6000_1120]);
    d.ro(0x1C00, 0, &[4]);
    for (s, t) in [1u8, 2, 3, 4].into_iter().enumerate() {
        d.ro(0x1C00, s as u8 + 1, &[t]);
    }
    d.list(0x1C12, 1, 2, &[0x1600]);
    d.list(0x1C13, 2, 2, &[0x1A00, 0x1A01]);
    d.ro(0x6000, 0, &[0x11]);
    d.pdo_object(0x6000, 0x01, &0u16.to_le_bytes(), Mappable::Tx);
    d.pdo_object(0x6000, 0x11, &0i32.to_le_bytes(), Mappable::Tx);
    d.ro(0x7000, 0, &[0x01]);
    d.pdo_object(0x7000, 0x01, &0u16.to_le_bytes(), Mappable::Rx);
    d
}

/// Deterministic per-device clock skew and drift.
fn dc_for(serial: u32) -> DcUnit {
    let s = u64::from(serial);
    let boot = 1_000_000 + s * 7_919_003 % 50_000_000;
    let drift = (s as i64 * 7 % 41) - 20; // ppm
    DcUnit::new(boot, drift * 1_000)
}

impl SubDevice {
    /// An emulated maxon EPOS4 Compact 50/15 EtherCAT with serial number `serial`.
    pub fn epos4(serial: u32) -> SubDevice {
        let sii = SiiDescription {
            vendor_id: VENDOR_MAXON,
            product_code: EPOS4_PRODUCT,
            revision: 0x0160_0000,
            serial,
            alias: 0,
            mailbox: Some((0x1000, 128, 0x1080, 128)),
            mailbox_protocols: MAILBOX_COE,
            order: "EPOS4".into(),
            name: "EPOS4 Compact 50/15 EtherCAT (emulated)".into(),
            group: "maxon Drives".into(),
            coe_details: 0x2F,
            ebus_current_ma: 0,
            fmmus: vec![1, 2, 3],
            sync_managers: mailbox_sms(),
            tx_pdos: vec![SiiPdo {
                index: 0x1A00,
                sync_manager: 3,
                entries: pdo_entries(&EPOS4_DEFAULT_TX),
            }],
            rx_pdos: vec![SiiPdo {
                index: 0x1600,
                sync_manager: 2,
                entries: pdo_entries(&EPOS4_DEFAULT_RX),
            }],
        };
        let mut dev = SubDevice::from_parts(
            sii,
            epos4_dictionary(serial),
            Model::Drive(DriveModel::default()),
            dc_for(serial),
            0x11,
        );
        dev.watchdog_ns = 100_000_000;
        dev
    }

    /// An emulated Beckhoff EK1100 coupler (no mailbox, no process data).
    pub fn ek1100(serial: u32) -> SubDevice {
        let sii = SiiDescription {
            vendor_id: VENDOR_BECKHOFF,
            product_code: EK1100_PRODUCT,
            revision: 0x0011_0000,
            serial,
            alias: 0,
            mailbox: None,
            mailbox_protocols: 0,
            order: "EK1100".into(),
            name: "EK1100 EtherCAT Coupler (2A E-Bus) (emulated)".into(),
            group: "SystemBk".into(),
            coe_details: 0,
            ebus_current_ma: -2000,
            fmmus: Vec::new(),
            sync_managers: Vec::new(),
            tx_pdos: Vec::new(),
            rx_pdos: Vec::new(),
        };
        SubDevice::from_parts(sii, Dictionary::new(), Model::Coupler, dc_for(serial), 0x11)
    }

    /// An emulated Beckhoff EL3356 load-cell terminal.
    pub fn el3356(serial: u32) -> SubDevice {
        let sii = SiiDescription {
            vendor_id: VENDOR_BECKHOFF,
            product_code: EL3356_PRODUCT,
            revision: 0x0012_0000,
            serial,
            alias: 0,
            mailbox: Some((0x1000, 128, 0x1080, 128)),
            mailbox_protocols: MAILBOX_COE,
            order: "EL3356".into(),
            name: "EL3356 1Ch. Ana. Input, Resistor Bridge (emulated)".into(),
            group: "AnaIn".into(),
            coe_details: 0x2F,
            ebus_current_ma: 150,
            fmmus: vec![1, 2, 3],
            sync_managers: mailbox_sms(),
            tx_pdos: vec![
                SiiPdo {
                    index: 0x1A00,
                    sync_manager: 3,
                    entries: pdo_entries(&[0x6000_0110]),
                },
                SiiPdo {
                    index: 0x1A01,
                    sync_manager: 3,
                    entries: pdo_entries(&[0x6000_1120]),
                },
            ],
            rx_pdos: vec![SiiPdo {
                index: 0x1600,
                sync_manager: 2,
                entries: pdo_entries(&[0x7000_0110]),
            }],
        };
        let mut dev = SubDevice::from_parts(
            sii,
            el3356_dictionary(serial),
            Model::LoadCell(LoadCellModel::default()),
            dc_for(serial),
            0x12,
        );
        dev.watchdog_ns = 100_000_000;
        dev
    }

    /// The drive model if this is a drive.
    pub fn drive(&self) -> Option<&DriveModel> {
        match &self.model {
            Model::Drive(d) => Some(d),
            _ => None,
        }
    }

    /// The load-cell model if this is a load-cell terminal.
    pub fn load_cell(&self) -> Option<&LoadCellModel> {
        match &self.model {
            Model::LoadCell(c) => Some(c),
            _ => None,
        }
    }

    /// Mutable drive model.
    pub fn drive_mut(&mut self) -> Option<&mut DriveModel> {
        match &mut self.model {
            Model::Drive(d) => Some(d),
            _ => None,
        }
    }

    /// Mutable load-cell model.
    pub fn load_cell_mut(&mut self) -> Option<&mut LoadCellModel> {
        match &mut self.model {
            Model::LoadCell(c) => Some(c),
            _ => None,
        }
    }

    /// Sets the SM watchdog (0 = off): in OP, no output write for longer than this drops
    /// the device to SAFE-OP with AL status code 0x001B.
    pub fn set_watchdog_ns(&mut self, ns: u64) {
        self.watchdog_ns = ns;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cia402_enable_and_fault_reset() {
        let mut d = DriveModel::default();
        d.step(0);
        assert_eq!(d.state, Cia402::SwitchOnDisabled);
        d.step(0x06);
        assert_eq!(d.state, Cia402::ReadyToSwitchOn);
        d.step(0x07);
        assert_eq!(d.state, Cia402::SwitchedOn);
        d.step(0x0F);
        assert_eq!(d.state, Cia402::OperationEnabled);
        assert_eq!(d.statusword() & 0x6F, 0x27);
        d.pending_fault = Some(0x8611);
        assert_eq!(d.step(0x0F), Some(0x8611));
        d.step(0x0F);
        assert_eq!(d.state, Cia402::Fault);
        d.step(0x8F);
        assert_eq!(d.state, Cia402::SwitchOnDisabled);
        // Quick stop.
        for cw in [0x06, 0x07, 0x0F, 0x02] {
            d.step(cw);
        }
        assert_eq!(d.state, Cia402::QuickStopActive);
        for _ in 0..3 {
            d.step(0x02);
        }
        assert_eq!(d.state, Cia402::SwitchOnDisabled);
    }

    #[test]
    fn units() {
        assert_eq!(rpm_per_unit(VELOCITY_UNIT_RPM), Some(1.0));
        assert!((rpm_per_unit(VELOCITY_UNIT_MILLI_RPM).unwrap() - 1e-3).abs() < 1e-15);
        assert_eq!(rpm_per_unit(0x1234), None);
    }
}
