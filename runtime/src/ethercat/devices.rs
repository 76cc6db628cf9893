//! The mapping as data: one [`DeviceSpec`] per device identity (vendor id, product code)
//! with the SDO writes that configure it in PRE-OP, its process-data layout (entries with
//! byte offsets and sizes) and whether it runs on distributed clocks.
//!
//! The loop never names an object index: [`super::pdo`] encodes and decodes through the
//! offsets here, and [`DeviceSpec::config_writes`] turns the table into the SDO sequence
//! of the bring-up (CiA 301 order: clear the assignment, clear the mapping, write the
//! entries, write the entry count, assign, write the assignment count).

/// What a device does on the robot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// A winch drive (one per cable).
    Drive,
    /// A load-cell terminal (one per cable).
    LoadCell,
    /// A coupler or other device without process data the runtime uses.
    Coupler,
}

/// The type of a process-data entry or an SDO value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Unsigned 8 bits.
    U8,
    /// Signed 8 bits.
    I8,
    /// Unsigned 16 bits.
    U16,
    /// Signed 16 bits.
    I16,
    /// Unsigned 32 bits.
    U32,
    /// Signed 32 bits.
    I32,
}

impl Kind {
    /// Size in bytes.
    pub const fn bytes(self) -> usize {
        match self {
            Kind::U8 | Kind::I8 => 1,
            Kind::U16 | Kind::I16 => 2,
            Kind::U32 | Kind::I32 => 4,
        }
    }

    /// Size in bits (the low byte of a PDO mapping entry).
    pub const fn bits(self) -> u8 {
        (self.bytes() * 8) as u8
    }
}

/// One object mapped into process data.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PdoEntry {
    /// What it is, for errors and docs.
    pub name: &'static str,
    /// Object index.
    pub index: u16,
    /// Object sub-index.
    pub sub: u8,
    /// Type.
    pub kind: Kind,
    /// Byte offset in the device's inputs or outputs.
    pub offset: usize,
}

impl PdoEntry {
    /// The 32-bit mapping value written into a 0x16xx/0x1Axx sub-index:
    /// `index << 16 | sub << 8 | bits`.
    pub const fn mapping(&self) -> u32 {
        ((self.index as u32) << 16) | ((self.sub as u32) << 8) | self.kind.bits() as u32
    }

    /// End of the entry (offset + size).
    pub const fn end(&self) -> usize {
        self.offset + self.kind.bytes()
    }
}

/// A PDO (0x16xx receive, 0x1Axx transmit) and its entries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pdo {
    /// Mapping object index.
    pub index: u16,
    /// Entries in order.
    pub entries: &'static [PdoEntry],
}

/// One direction of a device's process data.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    /// Sync-manager assignment object (0x1C12 outputs, 0x1C13 inputs).
    pub assign: u16,
    /// Assigned PDOs in order.
    pub pdos: &'static [Pdo],
    /// Whether the runtime writes the mapping and the assignment by SDO (false: the
    /// device's fixed default, only checked by size).
    pub remap: bool,
    /// Total bytes.
    pub bytes: usize,
}

impl Layout {
    /// Every entry, PDO after PDO.
    pub fn entries(&self) -> impl Iterator<Item = &'static PdoEntry> + '_ {
        self.pdos.iter().flat_map(|p| p.entries.iter())
    }

    /// The entry for object `index:sub`.
    pub fn entry(&self, index: u16, sub: u8) -> Option<&'static PdoEntry> {
        self.entries().find(|e| e.index == index && e.sub == sub)
    }
}

/// A value written by SDO.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SdoValue {
    /// u8.
    U8(u8),
    /// i8.
    I8(i8),
    /// u16.
    U16(u16),
    /// u32.
    U32(u32),
}

/// One SDO write of the bring-up.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SdoWrite {
    /// Object index.
    pub index: u16,
    /// Sub-index.
    pub sub: u8,
    /// Value.
    pub value: SdoValue,
    /// Why, for errors.
    pub what: &'static str,
}

/// Everything the runtime knows about one device identity.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DeviceSpec {
    /// Short name used in the hardware file (`epos4`, `el3356`, `ek1100`).
    pub key: &'static str,
    /// Product name.
    pub name: &'static str,
    /// EtherCAT vendor id.
    pub vendor_id: u32,
    /// EtherCAT product code.
    pub product_code: u32,
    /// What it does.
    pub role: Role,
    /// SDO writes before the PDO mapping (e.g. the mode of operation).
    pub setup: &'static [SdoWrite],
    /// MainDevice → device (RxPDOs).
    pub outputs: Layout,
    /// Device → MainDevice (TxPDOs).
    pub inputs: Layout,
    /// Whether SYNC0 of distributed clocks is activated for it.
    pub dc_sync: bool,
}

impl DeviceSpec {
    /// The whole SDO sequence of the bring-up: [`Self::setup`], then for each remapped
    /// direction: assignment count 0, per PDO (mapping count 0, entries, count), the
    /// assigned PDO indices, the assignment count.
    pub fn config_writes(&self) -> Vec<SdoWrite> {
        let mut w: Vec<SdoWrite> = self.setup.to_vec();
        for layout in [&self.outputs, &self.inputs] {
            if !layout.remap {
                continue;
            }
            w.push(SdoWrite {
                index: layout.assign,
                sub: 0,
                value: SdoValue::U8(0),
                what: "clear the PDO assignment",
            });
            for pdo in layout.pdos {
                w.push(SdoWrite {
                    index: pdo.index,
                    sub: 0,
                    value: SdoValue::U8(0),
                    what: "clear the PDO mapping",
                });
                for (k, e) in pdo.entries.iter().enumerate() {
                    w.push(SdoWrite {
                        index: pdo.index,
                        sub: (k + 1) as u8,
                        value: SdoValue::U32(e.mapping()),
                        what: e.name,
                    });
                }
                w.push(SdoWrite {
                    index: pdo.index,
                    sub: 0,
                    value: SdoValue::U8(pdo.entries.len() as u8),
                    what: "PDO mapping entry count",
                });
            }
            for (k, pdo) in layout.pdos.iter().enumerate() {
                w.push(SdoWrite {
                    index: layout.assign,
                    sub: (k + 1) as u8,
                    value: SdoValue::U16(pdo.index),
                    what: "assign the PDO",
                });
            }
            w.push(SdoWrite {
                index: layout.assign,
                sub: 0,
                value: SdoValue::U8(layout.pdos.len() as u8),
                what: "PDO assignment count",
            });
        }
        w
    }

    /// The working-counter contribution of this device to an LRW of the process data:
    /// +1 if it has inputs, +2 if it has outputs.
    pub const fn wkc(&self) -> u16 {
        (if self.inputs.bytes > 0 { 1 } else { 0 }) + (if self.outputs.bytes > 0 { 2 } else { 0 })
    }
}

/// maxon's EtherCAT vendor id.
pub const VENDOR_MAXON: u32 = 0x0000_00FB;
/// Beckhoff's EtherCAT vendor id.
pub const VENDOR_BECKHOFF: u32 = 0x0000_0002;

/// EPOS4 RxPDO 1 (0x1600): controlword, target velocity.
pub const EPOS4_RX: [PdoEntry; 2] = [
    PdoEntry {
        name: "controlword",
        index: 0x6040,
        sub: 0,
        kind: Kind::U16,
        offset: 0,
    },
    PdoEntry {
        name: "target velocity",
        index: 0x60FF,
        sub: 0,
        kind: Kind::I32,
        offset: 2,
    },
];

/// EPOS4 TxPDO 1 (0x1A00): statusword, position actual, velocity actual.
pub const EPOS4_TX: [PdoEntry; 3] = [
    PdoEntry {
        name: "statusword",
        index: 0x6041,
        sub: 0,
        kind: Kind::U16,
        offset: 0,
    },
    PdoEntry {
        name: "position actual value",
        index: 0x6064,
        sub: 0,
        kind: Kind::I32,
        offset: 2,
    },
    PdoEntry {
        name: "velocity actual value",
        index: 0x606C,
        sub: 0,
        kind: Kind::I32,
        offset: 6,
    },
];

/// Modes of operation (0x6060) value of cyclic synchronous velocity.
pub const MODE_CSV: i8 = 9;

/// maxon EPOS4 (Compact 50/15 EtherCAT) in cyclic synchronous velocity mode.
pub const EPOS4: DeviceSpec = DeviceSpec {
    key: "epos4",
    name: "maxon EPOS4",
    vendor_id: VENDOR_MAXON,
    product_code: 0x6350_0000,
    role: Role::Drive,
    setup: &[SdoWrite {
        index: 0x6060,
        sub: 0,
        value: SdoValue::I8(MODE_CSV),
        what: "modes of operation = cyclic synchronous velocity",
    }],
    outputs: Layout {
        assign: 0x1C12,
        pdos: &[Pdo {
            index: 0x1600,
            entries: &EPOS4_RX,
        }],
        remap: true,
        bytes: 6,
    },
    inputs: Layout {
        assign: 0x1C13,
        pdos: &[Pdo {
            index: 0x1A00,
            entries: &EPOS4_TX,
        }],
        remap: true,
        bytes: 10,
    },
    dc_sync: true,
};

/// EL3356 status word (0x6000:01..10 as bits 0..15).
pub const EL3356_TX: [PdoEntry; 2] = [
    PdoEntry {
        name: "RMB status",
        index: 0x6000,
        sub: 0x01,
        kind: Kind::U16,
        offset: 0,
    },
    PdoEntry {
        name: "RMB value",
        index: 0x6000,
        sub: 0x11,
        kind: Kind::I32,
        offset: 2,
    },
];

/// EL3356 control word (0x7000).
pub const EL3356_RX: [PdoEntry; 1] = [PdoEntry {
    name: "RMB control",
    index: 0x7000,
    sub: 0x01,
    kind: Kind::U16,
    offset: 0,
}];

/// EL3356 status bits (0x6000:01..10 → bits 0..15): the supervisor's definitions, one
/// place for both.
pub use crate::supervisor::load_cell_bits as el3356_status;

/// Beckhoff EL3356 (1-channel precise load-cell analysis): its fixed default PDOs, RMB
/// status (u16, bit 15 the TxPDO toggle) and RMB value (i32), and the RMB control word.
pub const EL3356: DeviceSpec = DeviceSpec {
    key: "el3356",
    name: "Beckhoff EL3356",
    vendor_id: VENDOR_BECKHOFF,
    product_code: 0x0D1C_3052,
    role: Role::LoadCell,
    setup: &[],
    outputs: Layout {
        assign: 0x1C12,
        pdos: &[Pdo {
            index: 0x1600,
            entries: &EL3356_RX,
        }],
        remap: false,
        bytes: 2,
    },
    inputs: Layout {
        assign: 0x1C13,
        pdos: &[
            Pdo {
                index: 0x1A00,
                entries: &[EL3356_TX[0]],
            },
            Pdo {
                index: 0x1A01,
                entries: &[EL3356_TX[1]],
            },
        ],
        remap: false,
        bytes: 6,
    },
    dc_sync: true,
};

/// Beckhoff EK1100 EtherCAT coupler: no process data.
pub const EK1100: DeviceSpec = DeviceSpec {
    key: "ek1100",
    name: "Beckhoff EK1100",
    vendor_id: VENDOR_BECKHOFF,
    product_code: 0x044C_2C52,
    role: Role::Coupler,
    setup: &[],
    outputs: Layout {
        assign: 0x1C12,
        pdos: &[],
        remap: false,
        bytes: 0,
    },
    inputs: Layout {
        assign: 0x1C13,
        pdos: &[],
        remap: false,
        bytes: 0,
    },
    dc_sync: false,
};

/// Every device the runtime knows.
pub const DEVICES: [&DeviceSpec; 3] = [&EPOS4, &EL3356, &EK1100];

/// The spec of a device identity.
pub fn by_identity(vendor_id: u32, product_code: u32) -> Option<&'static DeviceSpec> {
    DEVICES
        .into_iter()
        .find(|d| d.vendor_id == vendor_id && d.product_code == product_code)
}

/// The spec of a hardware-file key (`epos4`, `el3356`, `ek1100`).
pub fn by_key(key: &str) -> Option<&'static DeviceSpec> {
    DEVICES.into_iter().find(|d| d.key == key)
}
