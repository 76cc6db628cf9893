//! CoE: an object dictionary and the SDO server that answers mailbox requests.
//!
//! Supported services: SDO download (expedited and normal), SDO upload (expedited for up to
//! 4 bytes, normal when the value fits the mailbox, segmented beyond), complete access
//! upload/download of a whole object (sub-index 0 as u8 then the entries, u8 padding to 16
//! bits as CiA 301 does for complete access), and aborts with CiA 301 codes. Emergency
//! messages are never sent (ethercrab 0.7 asserts on them).

use std::collections::BTreeMap;

/// CiA 301 SDO abort codes used by the server.
pub mod abort {
    /// Toggle bit not alternated.
    pub const TOGGLE: u32 = 0x0503_0000;
    /// Client/server command specifier not valid or unknown.
    pub const COMMAND: u32 = 0x0504_0001;
    /// Attempt to write a read-only object.
    pub const READ_ONLY: u32 = 0x0601_0002;
    /// Object does not exist in the object dictionary.
    pub const NO_OBJECT: u32 = 0x0602_0000;
    /// Object cannot be mapped to the PDO.
    pub const NOT_MAPPABLE: u32 = 0x0604_0041;
    /// The number and length of the objects to be mapped would exceed the PDO length.
    pub const PDO_TOO_LONG: u32 = 0x0604_0042;
    /// Data type does not match, length of service parameter does not match.
    pub const LENGTH: u32 = 0x0607_0010;
    /// Sub-index does not exist.
    pub const NO_SUBINDEX: u32 = 0x0609_0011;
    /// Value range of parameter exceeded.
    pub const RANGE: u32 = 0x0609_0030;
    /// Data cannot be transferred or stored because of the present device state.
    pub const STATE: u32 = 0x0800_0022;
    /// General error.
    pub const GENERAL: u32 = 0x0800_0000;
}

/// Who may access an entry over SDO.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Access {
    /// Read only.
    Ro,
    /// Read and write in any state.
    Rw,
    /// Read always, write only in PRE-OP (PDO mapping and assignment objects).
    RwPreOp,
}

/// Whether an entry may be mapped into process data and in which direction.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mappable {
    /// Not mappable.
    No,
    /// Into RxPDOs (MainDevice → device).
    Rx,
    /// Into TxPDOs (device → MainDevice).
    Tx,
}

/// One sub-index of the dictionary.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Entry {
    /// Value, little-endian bytes (its length is the entry's size, except for strings).
    pub value: Vec<u8>,
    /// SDO access.
    pub access: Access,
    /// PDO mappability.
    pub mappable: Mappable,
    /// Visible string (variable length on write).
    pub string: bool,
    /// Allowed values for writes (empty: any).
    pub allowed: Vec<i64>,
}

impl Entry {
    /// A value entry.
    pub fn new(value: Vec<u8>, access: Access, mappable: Mappable) -> Self {
        Entry {
            value,
            access,
            mappable,
            string: false,
            allowed: Vec::new(),
        }
    }
}

/// An object dictionary: `(index, sub-index) → entry`.
#[derive(Clone, Debug, Default)]
pub struct Dictionary {
    entries: BTreeMap<(u16, u8), Entry>,
}

impl Dictionary {
    /// An empty dictionary.
    pub fn new() -> Self {
        Self::default()
    }

    /// Insert or replace an entry.
    pub fn insert(&mut self, index: u16, sub: u8, entry: Entry) {
        self.entries.insert((index, sub), entry);
    }

    /// A read-only u8/u16/u32 etc. given as bytes.
    pub fn ro(&mut self, index: u16, sub: u8, value: &[u8]) {
        self.insert(
            index,
            sub,
            Entry::new(value.to_vec(), Access::Ro, Mappable::No),
        );
    }

    /// A read-write entry.
    pub fn rw(&mut self, index: u16, sub: u8, value: &[u8]) {
        self.insert(
            index,
            sub,
            Entry::new(value.to_vec(), Access::Rw, Mappable::No),
        );
    }

    /// A visible string (read only).
    pub fn string(&mut self, index: u16, text: &str) {
        let mut e = Entry::new(text.as_bytes().to_vec(), Access::Ro, Mappable::No);
        e.string = true;
        self.insert(index, 0, e);
    }

    /// A mappable process-data object.
    pub fn pdo_object(&mut self, index: u16, sub: u8, value: &[u8], dir: Mappable) {
        let access = if dir == Mappable::Tx {
            Access::Ro
        } else {
            Access::Rw
        };
        self.insert(index, sub, Entry::new(value.to_vec(), access, dir));
    }

    /// A PDO mapping (0x16xx/0x1Axx) or assignment (0x1C1x) object: sub 0 count (u8) and
    /// `capacity` entries of `entry_bytes` bytes, writable in PRE-OP, initialised to `values`.
    pub fn list(&mut self, index: u16, capacity: u8, entry_bytes: usize, values: &[u32]) {
        let mut count = Entry::new(vec![values.len() as u8], Access::RwPreOp, Mappable::No);
        count.allowed = (0..=i64::from(capacity)).collect();
        self.insert(index, 0, count);
        for s in 1..=capacity {
            let v = values.get(usize::from(s) - 1).copied().unwrap_or(0);
            let bytes = v.to_le_bytes()[..entry_bytes].to_vec();
            self.insert(index, s, Entry::new(bytes, Access::RwPreOp, Mappable::No));
        }
    }

    /// The entry at `index:sub`.
    pub fn get(&self, index: u16, sub: u8) -> Option<&Entry> {
        self.entries.get(&(index, sub))
    }

    /// Whether the object `index` exists (any sub-index).
    pub fn has_object(&self, index: u16) -> bool {
        self.entries
            .range((index, 0)..=(index, 255))
            .next()
            .is_some()
    }

    /// The value of `index:sub` widened to u64 (little-endian, up to 8 bytes).
    pub fn value(&self, index: u16, sub: u8) -> Option<u64> {
        self.get(index, sub).map(|e| {
            let mut b = [0u8; 8];
            let n = e.value.len().min(8);
            b[..n].copy_from_slice(&e.value[..n]);
            u64::from_le_bytes(b)
        })
    }

    /// Set the value of an existing entry from the device side (no access check; the size
    /// of the entry is kept). Returns false if it does not exist.
    pub fn set(&mut self, index: u16, sub: u8, value: u64) -> bool {
        match self.entries.get_mut(&(index, sub)) {
            Some(e) => {
                let n = e.value.len().min(8);
                e.value[..n].copy_from_slice(&value.to_le_bytes()[..n]);
                true
            }
            None => false,
        }
    }

    /// Raw bytes of an entry (device side).
    pub fn bytes(&self, index: u16, sub: u8) -> Option<&[u8]> {
        self.get(index, sub).map(|e| e.value.as_slice())
    }

    /// Overwrite the raw bytes of an entry from process data (no access check). Bits beyond
    /// the entry's size are ignored.
    pub fn set_bytes(&mut self, index: u16, sub: u8, bytes: &[u8]) {
        if let Some(e) = self.entries.get_mut(&(index, sub)) {
            let n = e.value.len().min(bytes.len());
            e.value[..n].copy_from_slice(&bytes[..n]);
        }
    }

    /// SDO write check and store. `preop`: whether the device is in PRE-OP (or INIT).
    fn write(&mut self, index: u16, sub: u8, data: &[u8], preop: bool) -> Result<(), u32> {
        if !self.has_object(index) {
            return Err(abort::NO_OBJECT);
        }
        let pdo_rules = self.pdo_write_check(index, sub, data);
        let e = self
            .entries
            .get_mut(&(index, sub))
            .ok_or(abort::NO_SUBINDEX)?;
        match e.access {
            Access::Ro => return Err(abort::READ_ONLY),
            Access::RwPreOp if !preop => return Err(abort::STATE),
            _ => {}
        }
        if e.string {
            e.value = data.to_vec();
            return Ok(());
        }
        if data.len() != e.value.len() {
            return Err(abort::LENGTH);
        }
        if !e.allowed.is_empty() && data.len() <= 8 {
            let mut b = [0u8; 8];
            b[..data.len()].copy_from_slice(data);
            let raw = u64::from_le_bytes(b);
            // Signed interpretation for 1-byte entries (modes of operation), else unsigned.
            let v = if data.len() == 1 {
                i64::from(data[0] as i8)
            } else {
                raw as i64
            };
            let unsigned = raw as i64;
            if !e.allowed.contains(&v) && !e.allowed.contains(&unsigned) {
                return Err(abort::RANGE);
            }
        }
        pdo_rules?;
        let e = self
            .entries
            .get_mut(&(index, sub))
            .ok_or(abort::NO_SUBINDEX)?;
        e.value.copy_from_slice(data);
        Ok(())
    }

    /// Extra rules for mapping (0x1600–0x1BFF) and assignment (0x1C12/0x1C13) writes.
    fn pdo_write_check(&self, index: u16, sub: u8, data: &[u8]) -> Result<(), u32> {
        let is_rx_map = (0x1600..0x1800).contains(&index);
        let is_tx_map = (0x1A00..0x1C00).contains(&index);
        if (is_rx_map || is_tx_map) && sub > 0 && data.len() == 4 {
            let m = u32::from_le_bytes([data[0], data[1], data[2], data[3]]);
            let (oi, os, bits) = (
                (m >> 16) as u16,
                ((m >> 8) & 0xFF) as u8,
                (m & 0xFF) as usize,
            );
            if oi == 0 {
                return Ok(()); // a gap
            }
            let want = if is_rx_map {
                Mappable::Rx
            } else {
                Mappable::Tx
            };
            match self.get(oi, os) {
                Some(e) if e.mappable == want && e.value.len() * 8 == bits => Ok(()),
                _ => Err(abort::NOT_MAPPABLE),
            }
        } else if (is_rx_map || is_tx_map) && sub == 0 && data.len() == 1 {
            // Total length of the mapped entries must fit a PDO (at most 32 bytes here).
            let n = data[0];
            let mut bits = 0usize;
            for s in 1..=n {
                let m = self.value(index, s).unwrap_or(0) as u32;
                bits += (m & 0xFF) as usize;
            }
            if bits > 256 {
                Err(abort::PDO_TOO_LONG)
            } else {
                Ok(())
            }
        } else if (index == 0x1C12 || index == 0x1C13) && sub > 0 && data.len() == 2 {
            let pdo = u16::from_le_bytes([data[0], data[1]]);
            let ok = if index == 0x1C12 {
                (0x1600..0x1800).contains(&pdo)
            } else {
                (0x1A00..0x1C00).contains(&pdo)
            };
            if ok && self.has_object(pdo) {
                Ok(())
            } else {
                Err(abort::RANGE)
            }
        } else {
            Ok(())
        }
    }

    /// The bytes of a complete-access upload of object `index` starting at `first_sub`
    /// (0 or 1): sub-index 0 padded to 16 bits, then every entry.
    fn complete_bytes(&self, index: u16, first_sub: u8) -> Option<Vec<u8>> {
        let count = self.get(index, 0)?.value.first().copied()?;
        let mut out = Vec::new();
        if first_sub == 0 {
            out.push(count);
            out.push(0);
        }
        for s in 1..=count {
            out.extend_from_slice(&self.get(index, s)?.value);
        }
        Some(out)
    }

    /// A complete-access download into object `index`.
    fn complete_write(
        &mut self,
        index: u16,
        first_sub: u8,
        data: &[u8],
        preop: bool,
    ) -> Result<(), u32> {
        if !self.has_object(index) {
            return Err(abort::NO_OBJECT);
        }
        let mut pos = 0;
        let count = if first_sub == 0 {
            let c = *data.first().ok_or(abort::LENGTH)?;
            pos = 2;
            c
        } else {
            self.get(index, 0)
                .and_then(|e| e.value.first().copied())
                .ok_or(abort::NO_SUBINDEX)?
        };
        if first_sub == 0 {
            // Clear the count first so mapping rules see the new entries.
            self.write(index, 0, &[0], preop)?;
        }
        for s in 1..=count {
            let len = self.get(index, s).ok_or(abort::NO_SUBINDEX)?.value.len();
            let chunk = data.get(pos..pos + len).ok_or(abort::LENGTH)?;
            self.write(index, s, chunk, preop)?;
            pos += len;
        }
        if first_sub == 0 {
            self.write(index, 0, &[count], preop)?;
        }
        Ok(())
    }
}

/// State of an SDO transfer spanning several mailbox exchanges.
#[derive(Clone, Debug, Default)]
enum Transfer {
    #[default]
    Idle,
    /// Segmented upload: remaining data and the next expected toggle.
    Upload {
        data: Vec<u8>,
        pos: usize,
        toggle: bool,
    },
}

/// The SDO server of one device: turns a mailbox request into a mailbox response.
#[derive(Clone, Debug, Default)]
pub struct SdoServer {
    transfer: Transfer,
    counter: u8,
}

const MBX_HEADER: usize = 6;
const MBX_TYPE_COE: u8 = 0x03;
const COE_SDO_REQUEST: u16 = 0x02;
const COE_SDO_RESPONSE: u16 = 0x03;

impl SdoServer {
    /// Handles one mailbox message `request` (the whole receive mailbox) and returns the
    /// response message (without padding), or `None` for messages that get no answer.
    /// `mbx_len` is the size of the send mailbox. `preop` is true in INIT/PRE-OP.
    pub fn handle(
        &mut self,
        dict: &mut Dictionary,
        request: &[u8],
        mbx_len: usize,
        preop: bool,
    ) -> Option<Vec<u8>> {
        if request.len() < MBX_HEADER + 2 {
            return None;
        }
        let length = usize::from(u16::from_le_bytes([request[0], request[1]]));
        let mtype = request[5] & 0x0F;
        if mtype != MBX_TYPE_COE || length < 2 || MBX_HEADER + length > request.len() {
            return Some(self.mailbox_error(0x02)); // unsupported protocol / invalid header
        }
        let body = &request[MBX_HEADER..MBX_HEADER + length];
        let service = u16::from_le_bytes([body[0], body[1]]) >> 12;
        if service != COE_SDO_REQUEST {
            return Some(self.abort(0, 0, abort::COMMAND));
        }
        let sdo = body.get(2..).unwrap_or(&[]);
        let Some(&cmd) = sdo.first() else {
            return Some(self.abort(0, 0, abort::COMMAND));
        };
        let ccs = cmd >> 5;
        if ccs == 3 {
            return Some(self.upload_segment(cmd, mbx_len));
        }
        if sdo.len() < 4 {
            return Some(self.abort(0, 0, abort::COMMAND));
        }
        let index = u16::from_le_bytes([sdo[1], sdo[2]]);
        let sub = sdo[3];
        let complete = cmd & 0x10 != 0;
        self.transfer = Transfer::Idle;
        match ccs {
            // Download (initiate).
            1 => {
                let data: Vec<u8> = if cmd & 0x02 != 0 {
                    // Expedited: size = 4 - n when the size indicator is set.
                    let n = if cmd & 0x01 != 0 {
                        4 - usize::from((cmd >> 2) & 0x03)
                    } else {
                        4
                    };
                    sdo.get(4..4 + n).unwrap_or(&[]).to_vec()
                } else {
                    let Some(size) = sdo.get(4..8) else {
                        return Some(self.abort(index, sub, abort::LENGTH));
                    };
                    let size = u32::from_le_bytes([size[0], size[1], size[2], size[3]]) as usize;
                    match sdo.get(8..8 + size) {
                        Some(d) => d.to_vec(),
                        // Segmented download is not supported by this server.
                        None => return Some(self.abort(index, sub, abort::LENGTH)),
                    }
                };
                let result = if complete {
                    dict.complete_write(index, sub, &data, preop)
                } else {
                    dict.write(index, sub, &data, preop)
                };
                Some(match result {
                    Ok(()) => self.response(0x60, index, sub, &[0; 4]),
                    Err(code) => self.abort(index, sub, code),
                })
            }
            // Upload (initiate).
            2 => {
                let data = if complete {
                    match dict.complete_bytes(index, sub) {
                        Some(d) => d,
                        None => {
                            let code = if dict.has_object(index) {
                                abort::NO_SUBINDEX
                            } else {
                                abort::NO_OBJECT
                            };
                            return Some(self.abort(index, sub, code));
                        }
                    }
                } else {
                    match dict.get(index, sub) {
                        Some(e) => e.value.clone(),
                        None => {
                            let code = if dict.has_object(index) {
                                abort::NO_SUBINDEX
                            } else {
                                abort::NO_OBJECT
                            };
                            return Some(self.abort(index, sub, code));
                        }
                    }
                };
                let ca = if complete { 0x10 } else { 0 };
                if data.len() <= 4 && !data.is_empty() {
                    let mut d = [0u8; 4];
                    d[..data.len()].copy_from_slice(&data);
                    let n = (4 - data.len()) as u8;
                    Some(self.response(0x43 | (n << 2) | ca, index, sub, &d))
                } else {
                    // Normal upload: mailbox header + CoE (2) + SDO (4) + size (4) + data.
                    let room = mbx_len.saturating_sub(MBX_HEADER + 10);
                    let size = (data.len() as u32).to_le_bytes();
                    if data.len() <= room {
                        let mut payload = size.to_vec();
                        payload.extend_from_slice(&data);
                        Some(self.response(0x41 | ca, index, sub, &payload))
                    } else {
                        let mut payload = size.to_vec();
                        payload.extend_from_slice(&data[..room]);
                        self.transfer = Transfer::Upload {
                            data,
                            pos: room,
                            toggle: false,
                        };
                        Some(self.response(0x41 | ca, index, sub, &payload))
                    }
                }
            }
            _ => Some(self.abort(index, sub, abort::COMMAND)),
        }
    }

    fn upload_segment(&mut self, cmd: u8, mbx_len: usize) -> Vec<u8> {
        let toggle = cmd & 0x10 != 0;
        let Transfer::Upload {
            data,
            pos,
            toggle: expected,
        } = std::mem::take(&mut self.transfer)
        else {
            return self.abort(0, 0, abort::COMMAND);
        };
        if toggle != expected {
            return self.abort(0, 0, abort::TOGGLE);
        }
        let room = mbx_len.saturating_sub(MBX_HEADER + 3).max(7);
        let end = (pos + room).min(data.len());
        let chunk = &data[pos..end];
        let last = end == data.len();
        let mut seg = Vec::with_capacity(chunk.len().max(7) + 1);
        // Segment data is at least 7 bytes; `n` tells how many of those are unused.
        let unused = 7usize.saturating_sub(chunk.len()) as u8;
        seg.push((u8::from(toggle) << 4) | (unused << 1) | u8::from(last));
        seg.extend_from_slice(chunk);
        seg.resize(seg.len().max(8), 0);
        if !last {
            self.transfer = Transfer::Upload {
                data,
                pos: end,
                toggle: !toggle,
            };
        }
        self.message(&seg)
    }

    fn next_counter(&mut self) -> u8 {
        self.counter = if self.counter >= 7 {
            1
        } else {
            self.counter + 1
        };
        self.counter
    }

    /// A CoE SDO response message with an SDO header and payload.
    fn response(&mut self, cmd: u8, index: u16, sub: u8, payload: &[u8]) -> Vec<u8> {
        let mut sdo = vec![cmd];
        sdo.extend_from_slice(&index.to_le_bytes());
        sdo.push(sub);
        sdo.extend_from_slice(payload);
        self.message(&sdo)
    }

    fn abort(&mut self, index: u16, sub: u8, code: u32) -> Vec<u8> {
        self.transfer = Transfer::Idle;
        self.response(0x80, index, sub, &code.to_le_bytes())
    }

    /// Wraps SDO bytes in a CoE header and a mailbox header.
    fn message(&mut self, sdo: &[u8]) -> Vec<u8> {
        let len = (2 + sdo.len()) as u16;
        let mut m = Vec::with_capacity(MBX_HEADER + len as usize);
        m.extend_from_slice(&len.to_le_bytes());
        m.extend_from_slice(&0u16.to_le_bytes()); // address
        m.push(0); // channel, priority
        m.push(MBX_TYPE_COE | (self.next_counter() << 4));
        m.extend_from_slice(&(COE_SDO_RESPONSE << 12).to_le_bytes());
        m.extend_from_slice(sdo);
        m
    }

    /// A mailbox error reply (type 0) with the given error code.
    fn mailbox_error(&mut self, code: u16) -> Vec<u8> {
        let mut m = Vec::new();
        m.extend_from_slice(&4u16.to_le_bytes());
        m.extend_from_slice(&0u16.to_le_bytes());
        m.push(0);
        m.push(self.next_counter() << 4);
        m.extend_from_slice(&1u16.to_le_bytes()); // command: mailbox error
        m.extend_from_slice(&code.to_le_bytes());
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request(cmd: u8, index: u16, sub: u8, data: &[u8]) -> Vec<u8> {
        let mut sdo = vec![cmd];
        sdo.extend_from_slice(&index.to_le_bytes());
        sdo.push(sub);
        sdo.extend_from_slice(data);
        let mut m = Vec::new();
        m.extend_from_slice(&((2 + sdo.len()) as u16).to_le_bytes());
        m.extend_from_slice(&[0, 0, 0, 0x13]);
        m.extend_from_slice(&(2u16 << 12).to_le_bytes());
        m.extend_from_slice(&sdo);
        m.resize(128, 0);
        m
    }

    fn dict() -> Dictionary {
        let mut d = Dictionary::new();
        d.ro(0x1000, 0, &0x0002_0192u32.to_le_bytes());
        d.string(
            0x1008,
            "EPOS4 emulated drive with a long name that needs segments",
        );
        d.pdo_object(0x6040, 0, &[0, 0], Mappable::Rx);
        d.pdo_object(0x60FF, 0, &[0; 4], Mappable::Rx);
        d.pdo_object(0x6041, 0, &[0, 0], Mappable::Tx);
        d.list(0x1600, 8, 4, &[0x6040_0010]);
        d
    }

    #[test]
    fn expedited_round_trip_and_aborts() {
        let mut d = dict();
        let mut s = SdoServer::default();
        let r = s
            .handle(&mut d, &request(0x40, 0x1000, 0, &[]), 128, true)
            .unwrap();
        assert_eq!(r[8], 0x43);
        assert_eq!(&r[12..16], &0x0002_0192u32.to_le_bytes());
        // Write 0x60FF (4 bytes expedited).
        let r = s
            .handle(&mut d, &request(0x23, 0x60FF, 0, &[1, 2, 3, 4]), 128, true)
            .unwrap();
        assert_eq!(r[8], 0x60);
        assert_eq!(d.value(0x60FF, 0), Some(0x0403_0201));
        // Read-only.
        let r = s
            .handle(&mut d, &request(0x23, 0x1000, 0, &[1, 2, 3, 4]), 128, true)
            .unwrap();
        assert_eq!(r[8], 0x80);
        assert_eq!(&r[12..16], &abort::READ_ONLY.to_le_bytes());
        // Mapping a Tx object into an RxPDO is refused; PRE-OP only.
        let r = s
            .handle(
                &mut d,
                &request(0x23, 0x1600, 1, &0x6041_0010u32.to_le_bytes()),
                128,
                true,
            )
            .unwrap();
        assert_eq!(&r[12..16], &abort::NOT_MAPPABLE.to_le_bytes());
        let r = s
            .handle(
                &mut d,
                &request(0x23, 0x1600, 2, &0x60FF_0020u32.to_le_bytes()),
                128,
                false,
            )
            .unwrap();
        assert_eq!(&r[12..16], &abort::STATE.to_le_bytes());
        // Missing object / sub-index.
        let r = s
            .handle(&mut d, &request(0x40, 0x2000, 0, &[]), 128, true)
            .unwrap();
        assert_eq!(&r[12..16], &abort::NO_OBJECT.to_le_bytes());
        let r = s
            .handle(&mut d, &request(0x40, 0x1000, 5, &[]), 128, true)
            .unwrap();
        assert_eq!(&r[12..16], &abort::NO_SUBINDEX.to_le_bytes());
    }

    #[test]
    fn normal_and_segmented_upload() {
        let mut d = dict();
        let mut s = SdoServer::default();
        let text = d.bytes(0x1008, 0).unwrap().to_vec();
        // Normal in a big mailbox.
        let r = s
            .handle(&mut d, &request(0x40, 0x1008, 0, &[]), 128, true)
            .unwrap();
        assert_eq!(r[8], 0x41);
        let size = u32::from_le_bytes([r[12], r[13], r[14], r[15]]) as usize;
        assert_eq!(&r[16..16 + size], &text[..]);
        // Segmented in a small one.
        let r = s
            .handle(&mut d, &request(0x40, 0x1008, 0, &[]), 32, true)
            .unwrap();
        let mut got = r[16..].to_vec();
        let mut toggle = false;
        loop {
            let req = request(0x60 | (u8::from(toggle) << 4), 0, 0, &[0; 3]);
            let r = s.handle(&mut d, &req, 32, true).unwrap();
            let h = r[8];
            assert_eq!(h >> 5, 0);
            let len = usize::from(u16::from_le_bytes([r[0], r[1]])) - 3;
            let unused = usize::from((h >> 1) & 7);
            let n = if len == 7 { 7 - unused } else { len };
            got.extend_from_slice(&r[9..9 + n]);
            if h & 1 != 0 {
                break;
            }
            toggle = !toggle;
        }
        assert_eq!(got, text);
    }

    #[test]
    fn complete_access() {
        let mut d = dict();
        let mut s = SdoServer::default();
        let mut data = vec![2u8, 0];
        data.extend_from_slice(&0x6040_0010u32.to_le_bytes());
        data.extend_from_slice(&0x60FF_0020u32.to_le_bytes());
        let mut size = (data.len() as u32).to_le_bytes().to_vec();
        size.extend_from_slice(&data);
        let r = s
            .handle(&mut d, &request(0x31, 0x1600, 0, &size), 128, true)
            .unwrap();
        assert_eq!(r[8], 0x60, "{r:x?}");
        assert_eq!(d.value(0x1600, 2), Some(0x60FF_0020));
        let r = s
            .handle(&mut d, &request(0x50, 0x1600, 0, &[]), 128, true)
            .unwrap();
        assert_eq!(r[8], 0x51);
        assert_eq!(&r[16..18], &[2, 0]);
    }
}
