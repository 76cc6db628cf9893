//! SII EEPROM images (ETG.1000.6 / ETG.2010 layout) generated from a device description.
//!
//! Word layout of the fixed area: 0x00 PDI control, 0x01 PDI configuration, 0x02 SYNC impulse
//! length, 0x03 PDI configuration 2, 0x04 configured station alias, 0x07 checksum (CRC-8, poly
//! 0x07, init 0xFF over words 0..=6, low byte), 0x08 vendor id, 0x0A product code, 0x0C revision,
//! 0x0E serial number (all u32, little-endian word order), 0x14..0x17 bootstrap mailbox
//! offsets/sizes, 0x18 standard receive (MainDevice→SubDevice) mailbox offset, 0x19 its size,
//! 0x1A standard send mailbox offset, 0x1B its size, 0x1C supported mailbox protocols, 0x3E EEPROM
//! size in kbit − 1, 0x3F version (1). Categories start at word 0x40, each `type: u16, length in
//! words: u16, data`, terminated by type 0xFFFF.

/// Mailbox protocol bit for CoE in SII word 0x1C.
pub const MAILBOX_COE: u16 = 0x0004;

/// Sync manager entry of the SyncM category (category 41).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SiiSyncManager {
    /// Physical start address.
    pub start: u16,
    /// Default length in bytes (0 for process data SMs sized at run time).
    pub len: u16,
    /// Control register byte (0x0804): mode, direction, interrupts, watchdog.
    pub control: u8,
    /// Enable byte: bit 0 enable.
    pub enable: u8,
    /// Usage type: 1 mailbox out (MainDevice→SubDevice), 2 mailbox in, 3 outputs, 4 inputs.
    pub usage: u8,
}

/// One entry of a PDO in the TxPDO/RxPDO categories.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SiiPdoEntry {
    /// Object index (0 for a gap).
    pub index: u16,
    /// Object subindex.
    pub sub: u8,
    /// CoE data type code (e.g. 0x0001 BOOL, 0x0004 INT32, 0x0006 UINT16).
    pub data_type: u8,
    /// Length in bits.
    pub bits: u8,
}

/// A PDO of the TxPDO (category 50) or RxPDO (category 51) category.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SiiPdo {
    /// PDO index, e.g. 0x1A00.
    pub index: u16,
    /// Sync manager the PDO is assigned to by default.
    pub sync_manager: u8,
    /// Entries in order.
    pub entries: Vec<SiiPdoEntry>,
}

/// Everything an SII image is generated from.
#[derive(Clone, Debug, Default)]
pub struct SiiDescription {
    /// Vendor id (SII word 0x08).
    pub vendor_id: u32,
    /// Product code (word 0x0A).
    pub product_code: u32,
    /// Revision number (word 0x0C).
    pub revision: u32,
    /// Serial number (word 0x0E).
    pub serial: u32,
    /// Configured station alias (word 0x04).
    pub alias: u16,
    /// Standard mailbox: (receive offset, receive size, send offset, send size); `None` = no mailbox.
    pub mailbox: Option<(u16, u16, u16, u16)>,
    /// Supported mailbox protocols (word 0x1C), e.g. [`MAILBOX_COE`].
    pub mailbox_protocols: u16,
    /// Order number / short name (ethercrab's `SubDevice::name`).
    pub order: String,
    /// Long device name (ethercrab's `SubDevice::description`).
    pub name: String,
    /// Group name.
    pub group: String,
    /// CoE details byte of the General category (bit 0 SDO, 1 SDO info, 2 PDO assign, 3 PDO config).
    pub coe_details: u8,
    /// E-bus current in mA (General category).
    pub ebus_current_ma: i16,
    /// FMMU usage bytes (category 40): 1 outputs, 2 inputs, 3 SM status.
    pub fmmus: Vec<u8>,
    /// Sync managers (category 41).
    pub sync_managers: Vec<SiiSyncManager>,
    /// TxPDOs (category 50), SubDevice→MainDevice.
    pub tx_pdos: Vec<SiiPdo>,
    /// RxPDOs (category 51), MainDevice→SubDevice.
    pub rx_pdos: Vec<SiiPdo>,
}

fn crc8(bytes: &[u8]) -> u8 {
    let mut crc = 0xFFu8;
    for &b in bytes {
        crc ^= b;
        for _ in 0..8 {
            crc = if crc & 0x80 != 0 {
                (crc << 1) ^ 0x07
            } else {
                crc << 1
            };
        }
    }
    crc
}

fn push_category(words: &mut Vec<u16>, kind: u16, mut data: Vec<u8>) {
    if data.len() % 2 == 1 {
        data.push(0);
    }
    words.push(kind);
    words.push((data.len() / 2) as u16);
    words.extend(data.chunks(2).map(|c| u16::from_le_bytes([c[0], c[1]])));
}

fn pdo_category(pdos: &[SiiPdo]) -> Vec<u8> {
    let mut d = Vec::new();
    for pdo in pdos {
        d.extend_from_slice(&pdo.index.to_le_bytes());
        d.push(pdo.entries.len() as u8);
        d.push(pdo.sync_manager);
        d.push(0); // DC sync
        d.push(0); // name string index
        d.extend_from_slice(&0u16.to_le_bytes()); // flags
        for e in &pdo.entries {
            d.extend_from_slice(&e.index.to_le_bytes());
            d.push(e.sub);
            d.push(0);
            d.push(e.data_type);
            d.push(e.bits);
            d.extend_from_slice(&0u16.to_le_bytes());
        }
    }
    d
}

impl SiiDescription {
    /// Generate the EEPROM image as 16-bit words (2 KiB = 16 kbit, padded with 0xFFFF).
    pub fn to_words(&self) -> Vec<u16> {
        let mut w = vec![0u16; 0x40];
        w[0x00] = 0x0C08; // PDI control: SPI/µC-like PDI, as typical ESC configurations
        w[0x01] = 0x6E00;
        w[0x02] = 0x0000;
        w[0x04] = self.alias;
        let split = |v: u32| [(v & 0xFFFF) as u16, (v >> 16) as u16];
        w[0x08..0x0A].copy_from_slice(&split(self.vendor_id));
        w[0x0A..0x0C].copy_from_slice(&split(self.product_code));
        w[0x0C..0x0E].copy_from_slice(&split(self.revision));
        w[0x0E..0x10].copy_from_slice(&split(self.serial));
        if let Some((ro, rs, so, ss)) = self.mailbox {
            w[0x14] = ro;
            w[0x15] = rs;
            w[0x16] = so;
            w[0x17] = ss;
            w[0x18] = ro;
            w[0x19] = rs;
            w[0x1A] = so;
            w[0x1B] = ss;
            w[0x1C] = self.mailbox_protocols;
        }
        w[0x3E] = 15; // 16 kbit
        w[0x3F] = 1;
        let head: Vec<u8> = w[..7].iter().flat_map(|x| x.to_le_bytes()).collect();
        w[0x07] = u16::from(crc8(&head));

        // Strings: 1 group, 2 order, 3 name.
        let strings = [&self.group, &self.order, &self.name];
        let mut s = vec![strings.len() as u8];
        for st in strings {
            let bytes = st.as_bytes();
            let n = bytes.len().min(255);
            s.push(n as u8);
            s.extend_from_slice(&bytes[..n]);
        }
        push_category(&mut w, 10, s);

        // General (32 bytes).
        let mut g = vec![0u8; 32];
        g[0] = 1; // group string
        g[1] = 0; // image
        g[2] = 2; // order
        g[3] = 3; // name
        g[5] = self.coe_details;
        g[0x0B] = 0; // flags
        g[0x0C..0x0E].copy_from_slice(&self.ebus_current_ma.to_le_bytes());
        g[0x0E..0x10].copy_from_slice(&0x0011u16.to_le_bytes()); // physical ports 0, 1: MII
        push_category(&mut w, 30, g);

        if !self.fmmus.is_empty() {
            let mut f = self.fmmus.clone();
            if f.len() % 2 == 1 {
                f.push(0xFF);
            }
            push_category(&mut w, 40, f);
        }
        if !self.sync_managers.is_empty() {
            let mut d = Vec::new();
            for sm in &self.sync_managers {
                d.extend_from_slice(&sm.start.to_le_bytes());
                d.extend_from_slice(&sm.len.to_le_bytes());
                d.push(sm.control);
                d.push(0);
                d.push(sm.enable);
                d.push(sm.usage);
            }
            push_category(&mut w, 41, d);
        }
        if !self.tx_pdos.is_empty() {
            push_category(&mut w, 50, pdo_category(&self.tx_pdos));
        }
        if !self.rx_pdos.is_empty() {
            push_category(&mut w, 51, pdo_category(&self.rx_pdos));
        }
        w.push(0xFFFF);
        w.push(0x0000);
        if w.len() < 1024 {
            w.resize(1024, 0xFFFF);
        }
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_area_and_categories() {
        let d = SiiDescription {
            vendor_id: 0x0000_0002,
            product_code: 0x044C_2C52,
            revision: 0x0011_0000,
            serial: 7,
            order: "EK1100".into(),
            name: "EK1100 EtherCAT Coupler".into(),
            group: "SystemBk".into(),
            ..Default::default()
        };
        let w = d.to_words();
        assert_eq!(w[0x08], 0x0002);
        assert_eq!(w[0x0A], 0x2C52);
        assert_eq!(w[0x0B], 0x044C);
        assert_eq!(w[0x0D], 0x0011);
        assert_eq!(w[0x40], 10); // strings first
        // MSB-first CRC-8, polynomial 0x07, initial value 0xFF (ETG.1000.6) on "123456789"
        // (ethercrab's `check: 0x80` annotation is not what this algorithm gives).
        assert_eq!(crc8(b"123456789"), 0xFB);
    }
}
