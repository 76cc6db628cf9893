//! Process-data encode and decode over byte slices, through the offsets of
//! [`super::devices`]. Little-endian, as EtherCAT; never panics (a slice too short is a
//! [`PdoError`]); no allocation.

use super::devices::{EL3356_RX, EL3356_TX, EPOS4_RX, EPOS4_TX, Kind, PdoEntry, el3356_status};

/// A process-data slice that does not hold the entry.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("process data too short for {entry}: needs {needed} bytes, has {len}")]
pub struct PdoError {
    /// The entry's name.
    pub entry: &'static str,
    /// Bytes needed (offset + size).
    pub needed: usize,
    /// Bytes there.
    pub len: usize,
}

fn field<'a>(bytes: &'a [u8], e: &PdoEntry) -> Result<&'a [u8], PdoError> {
    bytes.get(e.offset..e.end()).ok_or(PdoError {
        entry: e.name,
        needed: e.end(),
        len: bytes.len(),
    })
}

fn field_mut<'a>(bytes: &'a mut [u8], e: &PdoEntry) -> Result<&'a mut [u8], PdoError> {
    let len = bytes.len();
    bytes.get_mut(e.offset..e.end()).ok_or(PdoError {
        entry: e.name,
        needed: e.end(),
        len,
    })
}

/// Reads entry `e` as a signed or unsigned integer widened to i64.
pub fn read_entry(bytes: &[u8], e: &PdoEntry) -> Result<i64, PdoError> {
    let f = field(bytes, e)?;
    let mut b = [0u8; 4];
    b[..f.len()].copy_from_slice(f);
    Ok(match e.kind {
        Kind::U8 => i64::from(b[0]),
        Kind::I8 => i64::from(b[0] as i8),
        Kind::U16 => i64::from(u16::from_le_bytes([b[0], b[1]])),
        Kind::I16 => i64::from(i16::from_le_bytes([b[0], b[1]])),
        Kind::U32 => i64::from(u32::from_le_bytes(b)),
        Kind::I32 => i64::from(i32::from_le_bytes(b)),
    })
}

/// Writes `value` into entry `e` (truncated to the entry's width, two's complement).
pub fn write_entry(bytes: &mut [u8], e: &PdoEntry, value: i64) -> Result<(), PdoError> {
    let f = field_mut(bytes, e)?;
    let le = value.to_le_bytes();
    f.copy_from_slice(&le[..f.len()]);
    Ok(())
}

fn u16_at(bytes: &[u8], e: &PdoEntry) -> Result<u16, PdoError> {
    let f = field(bytes, e)?;
    Ok(u16::from_le_bytes([f[0], f[1]]))
}

fn i32_at(bytes: &[u8], e: &PdoEntry) -> Result<i32, PdoError> {
    let f = field(bytes, e)?;
    Ok(i32::from_le_bytes([f[0], f[1], f[2], f[3]]))
}

fn put_u16(bytes: &mut [u8], e: &PdoEntry, v: u16) -> Result<(), PdoError> {
    field_mut(bytes, e)?.copy_from_slice(&v.to_le_bytes());
    Ok(())
}

fn put_i32(bytes: &mut [u8], e: &PdoEntry, v: i32) -> Result<(), PdoError> {
    field_mut(bytes, e)?.copy_from_slice(&v.to_le_bytes());
    Ok(())
}

/// EPOS4 outputs (RxPDO 0x1600).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Epos4Outputs {
    /// 0x6040 controlword.
    pub controlword: u16,
    /// 0x60FF target velocity (drive velocity units).
    pub target_velocity: i32,
}

impl Epos4Outputs {
    /// Writes into the drive's output bytes.
    pub fn encode(&self, bytes: &mut [u8]) -> Result<(), PdoError> {
        put_u16(bytes, &EPOS4_RX[0], self.controlword)?;
        put_i32(bytes, &EPOS4_RX[1], self.target_velocity)
    }

    /// Reads from output bytes (the device side, for emulators and tests).
    pub fn decode(bytes: &[u8]) -> Result<Self, PdoError> {
        Ok(Epos4Outputs {
            controlword: u16_at(bytes, &EPOS4_RX[0])?,
            target_velocity: i32_at(bytes, &EPOS4_RX[1])?,
        })
    }
}

/// EPOS4 inputs (TxPDO 0x1A00).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Epos4Inputs {
    /// 0x6041 statusword.
    pub statusword: u16,
    /// 0x6064 position actual value (encoder counts).
    pub position: i32,
    /// 0x606C velocity actual value (drive velocity units).
    pub velocity: i32,
}

impl Epos4Inputs {
    /// Reads from the drive's input bytes.
    pub fn decode(bytes: &[u8]) -> Result<Self, PdoError> {
        Ok(Epos4Inputs {
            statusword: u16_at(bytes, &EPOS4_TX[0])?,
            position: i32_at(bytes, &EPOS4_TX[1])?,
            velocity: i32_at(bytes, &EPOS4_TX[2])?,
        })
    }

    /// Writes into input bytes (the device side, for emulators and tests).
    pub fn encode(&self, bytes: &mut [u8]) -> Result<(), PdoError> {
        put_u16(bytes, &EPOS4_TX[0], self.statusword)?;
        put_i32(bytes, &EPOS4_TX[1], self.position)?;
        put_i32(bytes, &EPOS4_TX[2], self.velocity)
    }
}

/// EL3356 inputs (RMB status and value).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct El3356Inputs {
    /// Status word ([`el3356_status`] bits; bit 15 the TxPDO toggle).
    pub status: u16,
    /// Value (digits; N through the calibration).
    pub value: i32,
}

impl El3356Inputs {
    /// Reads from the terminal's input bytes.
    pub fn decode(bytes: &[u8]) -> Result<Self, PdoError> {
        Ok(El3356Inputs {
            status: u16_at(bytes, &EL3356_TX[0])?,
            value: i32_at(bytes, &EL3356_TX[1])?,
        })
    }

    /// Writes into input bytes (the device side, for emulators and tests).
    pub fn encode(&self, bytes: &mut [u8]) -> Result<(), PdoError> {
        put_u16(bytes, &EL3356_TX[0], self.status)?;
        put_i32(bytes, &EL3356_TX[1], self.value)
    }

    /// The TxPDO toggle bit.
    pub fn toggle(&self) -> bool {
        self.status & el3356_status::TXPDO_TOGGLE != 0
    }

    /// Whether a status bit makes the value unusable (the supervisor's default error mask:
    /// over/underrange, invalid, error, calibration, sync error, TxPDO state).
    pub fn is_bad(&self) -> bool {
        self.status & el3356_status::DEFAULT_ERROR_MASK != 0
    }
}

/// EL3356 outputs (RMB control word).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct El3356Outputs {
    /// Control word (0: no calibration, no tare).
    pub control: u16,
}

impl El3356Outputs {
    /// Writes into the terminal's output bytes.
    pub fn encode(&self, bytes: &mut [u8]) -> Result<(), PdoError> {
        put_u16(bytes, &EL3356_RX[0], self.control)
    }
}
