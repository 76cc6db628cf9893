//! The EtherCAT SubDevice controller (ESC) of one emulated device: register space and
//! process RAM, datagram handling with working counters, FMMU logical mapping, sync
//! managers (mailbox and buffered), the SII EEPROM interface, the DC unit and the AL
//! state machine.

use crate::coe::{Dictionary, SdoServer};
use crate::dc::DcUnit;
use crate::devices::Model;
use crate::sii::SiiDescription;

/// Size of the emulated ESC memory: registers 0x0000–0x0FFF, process RAM 0x1000–0x1FFF.
pub const MEM_SIZE: usize = 0x2000;

/// AL states (register 0x0130 low nibble).
pub mod al {
    /// INIT.
    pub const INIT: u8 = 0x01;
    /// PRE-OP.
    pub const PRE_OP: u8 = 0x02;
    /// BOOT.
    pub const BOOT: u8 = 0x03;
    /// SAFE-OP.
    pub const SAFE_OP: u8 = 0x04;
    /// OP.
    pub const OP: u8 = 0x08;
}

/// AL status codes (register 0x0134) the emulator sets.
pub mod al_code {
    /// No error.
    pub const NONE: u16 = 0x0000;
    /// Invalid requested state change.
    pub const INVALID_STATE_CHANGE: u16 = 0x0011;
    /// Unknown requested state.
    pub const UNKNOWN_STATE: u16 = 0x0012;
    /// Bootstrap not supported.
    pub const BOOT_NOT_SUPPORTED: u16 = 0x0013;
    /// Invalid mailbox configuration (PRE-OP).
    pub const INVALID_MAILBOX: u16 = 0x0016;
    /// Invalid sync manager configuration.
    pub const INVALID_SM: u16 = 0x0017;
    /// Invalid output configuration.
    pub const INVALID_OUTPUTS: u16 = 0x001D;
    /// Invalid input configuration.
    pub const INVALID_INPUTS: u16 = 0x001E;
    /// Sync manager watchdog.
    pub const SM_WATCHDOG: u16 = 0x001B;
}

/// Where a frame is when it meets this device (for DC timestamps).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Ctx {
    /// Simulated time at which the frame arrives at port 0.
    pub arrival_ns: u64,
    /// Simulated time at which the frame comes back through port 1 (if open).
    pub return_ns: u64,
    /// Whether port 1 has a link (not the last device).
    pub port1_open: bool,
}

/// A process-data entry of the active mapping: object, sub-index, size in bytes.
pub(crate) type MapEntry = (u16, u8, usize);

/// One emulated SubDevice: its ESC, its object dictionary and its application model.
#[derive(Debug)]
pub struct SubDevice {
    pub(crate) mem: Vec<u8>,
    pub(crate) eeprom: Vec<u16>,
    pub(crate) sii: SiiDescription,
    pub(crate) dc: DcUnit,
    pub(crate) dc_capable: bool,
    pub(crate) al_state: u8,
    pub(crate) al_error: bool,
    pub(crate) al_code: u16,
    pub(crate) mbx_rx_full: bool,
    pub(crate) mbx_tx_full: bool,
    pub(crate) mbx_pending: bool,
    pub(crate) al_request: Option<u16>,
    pub(crate) outputs_written: bool,
    pub(crate) silent: bool,
    pub(crate) dict: Dictionary,
    pub(crate) sdo: SdoServer,
    pub(crate) rx_map: Vec<MapEntry>,
    pub(crate) tx_map: Vec<MapEntry>,
    pub(crate) model: Model,
    pub(crate) port1_open: bool,
    pub(crate) last_output_ns: u64,
    /// Largest time without an output write in OP before the SM watchdog trips (0: off).
    pub(crate) watchdog_ns: u64,
}

fn overlaps(a: usize, alen: usize, b: usize, blen: usize) -> bool {
    a < b + blen && b < a + alen
}

fn le16(m: &[u8], at: usize) -> u16 {
    u16::from_le_bytes([m[at], m[at + 1]])
}

fn le32(m: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([m[at], m[at + 1], m[at + 2], m[at + 3]])
}

fn le64(m: &[u8], at: usize) -> u64 {
    let mut b = [0u8; 8];
    b.copy_from_slice(&m[at..at + 8]);
    u64::from_le_bytes(b)
}

/// A sync manager channel as configured in 0x0800 + 8n.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Sm {
    pub start: usize,
    pub len: usize,
    pub control: u8,
    pub enabled: bool,
}

impl Sm {
    fn is_mailbox(&self) -> bool {
        self.control & 0x03 == 0x02
    }
    fn master_writes(&self) -> bool {
        self.control & 0x0C == 0x04
    }
}

#[derive(Clone, Copy, Debug)]
struct Fmmu {
    logical: u32,
    len: usize,
    physical: usize,
    read: bool,
    write: bool,
    enabled: bool,
}

impl SubDevice {
    /// A device from its SII description, dictionary and model, in INIT.
    pub(crate) fn from_parts(
        sii: SiiDescription,
        dict: Dictionary,
        model: Model,
        dc: DcUnit,
        esc_type: u8,
    ) -> Self {
        let eeprom = sii.to_words();
        let mut mem = vec![0u8; MEM_SIZE];
        mem[0x0000] = esc_type;
        mem[0x0001] = 0x02; // revision
        mem[0x0002..0x0004].copy_from_slice(&0x0005u16.to_le_bytes()); // build
        mem[0x0004] = 8; // FMMUs
        mem[0x0005] = 8; // SMs
        mem[0x0006] = 8; // RAM size in KiB (we model 4)
        mem[0x0007] = 0x0F; // ports 0 and 1: MII
        // Features: DC supported, 64-bit DC, enhanced DC sync.
        let features: u16 = 0x0004 | 0x0008 | 0x0100;
        mem[0x0008..0x000A].copy_from_slice(&features.to_le_bytes());
        mem[0x0012..0x0014].copy_from_slice(&sii.alias.to_le_bytes());
        mem[0x0502..0x0504].copy_from_slice(&0x0040u16.to_le_bytes());
        SubDevice {
            mem,
            eeprom,
            sii,
            dc,
            dc_capable: true,
            al_state: al::INIT,
            al_error: false,
            al_code: 0,
            mbx_rx_full: false,
            mbx_tx_full: false,
            mbx_pending: false,
            al_request: None,
            outputs_written: false,
            silent: false,
            dict,
            sdo: SdoServer::default(),
            rx_map: Vec::new(),
            tx_map: Vec::new(),
            model,
            port1_open: true,
            last_output_ns: 0,
            watchdog_ns: 0,
        }
    }

    /// Vendor id from the SII.
    pub fn vendor_id(&self) -> u32 {
        self.sii.vendor_id
    }

    /// Product code from the SII.
    pub fn product_code(&self) -> u32 {
        self.sii.product_code
    }

    /// The order name (ethercrab's `SubDevice::name`).
    pub fn order_name(&self) -> &str {
        &self.sii.order
    }

    /// The name ethercrab reports for this device: the SII order name (kept from the
    /// first published API; same as [`Self::order_name`]).
    #[allow(clippy::misnamed_getters)]
    pub fn name(&self) -> &str {
        &self.sii.order
    }

    /// Configured station address (0x0010).
    pub fn station_address(&self) -> u16 {
        le16(&self.mem, 0x0010)
    }

    /// Current AL state (1 INIT, 2 PRE-OP, 4 SAFE-OP, 8 OP).
    pub fn al_state(&self) -> u8 {
        self.al_state
    }

    /// Whether the AL status error indicator is set, and the AL status code.
    pub fn al_error(&self) -> Option<u16> {
        self.al_error.then_some(self.al_code)
    }

    /// The object dictionary (for inspection in tests).
    pub fn dictionary(&self) -> &Dictionary {
        &self.dict
    }

    /// The DC unit.
    pub fn dc(&self) -> &DcUnit {
        &self.dc
    }

    /// Input and output sizes in bytes of the active process-data mapping (set at the
    /// PRE-OP → SAFE-OP transition).
    pub fn pdi_sizes(&self) -> (usize, usize) {
        let sum = |m: &[MapEntry]| m.iter().map(|e| e.2).sum();
        (sum(&self.tx_map), sum(&self.rx_map))
    }

    /// Raw ESC memory `addr..addr + len` as stored (computed registers such as AL status
    /// or DC times are refreshed only when the MainDevice reads them). Empty if out of
    /// range.
    pub fn register(&self, addr: usize, len: usize) -> &[u8] {
        self.mem.get(addr..addr.saturating_add(len)).unwrap_or(&[])
    }

    /// The EEPROM image (words).
    pub fn eeprom(&self) -> &[u16] {
        &self.eeprom
    }

    pub(crate) fn sm(&self, n: usize) -> Sm {
        let b = 0x0800 + 8 * n;
        Sm {
            start: usize::from(le16(&self.mem, b)),
            len: usize::from(le16(&self.mem, b + 2)),
            control: self.mem[b + 4],
            enabled: self.mem[b + 6] & 0x01 != 0,
        }
    }

    fn fmmu(&self, n: usize) -> Fmmu {
        let b = 0x0600 + 16 * n;
        Fmmu {
            logical: le32(&self.mem, b),
            len: usize::from(le16(&self.mem, b + 4)),
            physical: usize::from(le16(&self.mem, b + 8)),
            read: self.mem[b + 11] & 0x01 != 0,
            write: self.mem[b + 11] & 0x02 != 0,
            enabled: self.mem[b + 12] & 0x01 != 0,
        }
    }

    /// Refreshes the computed registers before an ECAT read.
    fn refresh(&mut self, ctx: &Ctx) {
        // DL status: PDI operational, watchdog ok, link and communication on open ports,
        // loop closed on the others.
        let mut dl: u16 = 0x0001 | 0x0002 | (1 << 4) | (1 << 9);
        if self.port1_open {
            dl |= (1 << 5) | (1 << 11);
        } else {
            dl |= 1 << 10;
        }
        dl |= (1 << 12) | (1 << 14); // ports 2 and 3 closed
        self.mem[0x0110..0x0112].copy_from_slice(&dl.to_le_bytes());
        let status = u16::from(self.al_state) | if self.al_error { 0x10 } else { 0 };
        self.mem[0x0130..0x0132].copy_from_slice(&status.to_le_bytes());
        self.mem[0x0134..0x0136].copy_from_slice(&self.al_code.to_le_bytes());
        for n in 0..8 {
            let sm = self.sm(n);
            let mut st = 0u8;
            if sm.is_mailbox() {
                let full = if sm.master_writes() {
                    self.mbx_rx_full
                } else {
                    self.mbx_tx_full
                };
                if full {
                    st |= 0x08;
                }
            }
            self.mem[0x0800 + 8 * n + 5] = st;
        }
        if self.dc_capable {
            let sys = self.dc.system(ctx.arrival_ns);
            self.mem[0x0910..0x0918].copy_from_slice(&sys.to_le_bytes());
            self.mem[0x0920..0x0928].copy_from_slice(&self.dc.offset.to_le_bytes());
            self.mem[0x0928..0x092C].copy_from_slice(&self.dc.delay.to_le_bytes());
            self.mem[0x092C..0x0930].copy_from_slice(&self.dc.diff_reg.to_le_bytes());
        }
    }

    fn reg_writable(addr: usize) -> bool {
        match addr {
            0x0010..=0x0013 => true,
            0x0100..=0x0103 | 0x0108..=0x0109 => true,
            0x0120..=0x0121 => true,
            0x0200..=0x0203 | 0x0300..=0x0313 => true,
            0x0400..=0x0443 => true,
            0x0500..=0x050F => true,
            0x0600..=0x06FF => true,
            0x0800..=0x087F => !matches!(addr % 8, 5 | 7),
            0x0920..=0x092B | 0x0930..=0x0935 => true,
            0x0980..=0x098D | 0x0990..=0x09AF => true,
            0x1000.. => addr < MEM_SIZE,
            _ => false,
        }
    }

    /// Checks a physical access against the sync managers. `write`: ECAT writes.
    fn sm_allows(&self, addr: usize, len: usize, write: bool) -> bool {
        if addr + len <= 0x1000 {
            return true;
        }
        for n in 0..8 {
            let sm = self.sm(n);
            if !sm.enabled || sm.len == 0 || !overlaps(addr, len, sm.start, sm.len) {
                continue;
            }
            if sm.is_mailbox() {
                if self.al_state < al::PRE_OP || self.al_state == al::BOOT {
                    return false;
                }
                if sm.master_writes() {
                    if !write || self.mbx_rx_full {
                        return false;
                    }
                } else if write || !self.mbx_tx_full {
                    return false;
                }
            } else {
                if self.al_state < al::SAFE_OP {
                    return false;
                }
                if write != sm.master_writes() {
                    return false;
                }
            }
        }
        true
    }

    /// Side effects of a completed physical access on the sync managers.
    fn sm_after(&mut self, addr: usize, len: usize, write: bool, now_ns: u64) {
        if addr + len <= 0x1000 {
            return;
        }
        for n in 0..8 {
            let sm = self.sm(n);
            if !sm.enabled || sm.len == 0 || !overlaps(addr, len, sm.start, sm.len) {
                continue;
            }
            let last = sm.start + sm.len - 1;
            let covers_last = addr <= last && last < addr + len;
            if sm.is_mailbox() {
                if covers_last && write && sm.master_writes() {
                    self.mbx_rx_full = true;
                    self.mbx_pending = true;
                } else if covers_last && !write && !sm.master_writes() {
                    self.mbx_tx_full = false;
                }
            } else if write && sm.master_writes() {
                self.outputs_written = true;
                self.last_output_ns = now_ns;
            }
        }
    }

    fn phys_read(&mut self, addr: usize, out: &mut [u8], or: bool, ctx: &Ctx) -> bool {
        let len = out.len();
        if addr + len > MEM_SIZE || !self.sm_allows(addr, len, false) {
            return addr >= MEM_SIZE; // beyond memory: counted, nothing read
        }
        if addr < 0x1000 {
            self.refresh(ctx);
        }
        for (o, m) in out.iter_mut().zip(&self.mem[addr..addr + len]) {
            if or {
                *o |= *m;
            } else {
                *o = *m;
            }
        }
        self.sm_after(addr, len, false, ctx.arrival_ns);
        true
    }

    fn phys_write(&mut self, addr: usize, data: &[u8], ctx: &Ctx) -> bool {
        let len = data.len();
        if addr >= MEM_SIZE {
            return true;
        }
        let len = len.min(MEM_SIZE - addr);
        if !self.sm_allows(addr, len, true) {
            return false;
        }
        for (k, &b) in data[..len].iter().enumerate() {
            let a = addr + k;
            if Self::reg_writable(a) {
                self.mem[a] = b;
            }
        }
        if addr < 0x1000 {
            self.register_written(addr, &data[..len], ctx);
        }
        self.sm_after(addr, len, true, ctx.arrival_ns);
        true
    }

    /// Side effects of register writes.
    fn register_written(&mut self, addr: usize, data: &[u8], ctx: &Ctx) {
        let len = data.len();
        let hit = |a: usize, l: usize| overlaps(addr, len, a, l);
        if hit(0x0120, 2) {
            self.al_request = Some(le16(&self.mem, 0x0120));
        }
        if hit(0x0502, 2) {
            self.sii_command();
        }
        if self.dc_capable {
            if hit(0x0900, 4) {
                // Latch the port receive times.
                let p0 = self.dc.local(ctx.arrival_ns);
                let p1 = if ctx.port1_open {
                    self.dc.local(ctx.return_ns) as u32
                } else {
                    0
                };
                self.mem[0x0900..0x0904].copy_from_slice(&(p0 as u32).to_le_bytes());
                self.mem[0x0904..0x0908].copy_from_slice(&p1.to_le_bytes());
                self.mem[0x0908..0x0910].fill(0);
                self.mem[0x0918..0x0920].copy_from_slice(&p0.to_le_bytes());
            }
            if hit(0x0910, 8) {
                let mut b = [0u8; 8];
                for (k, byte) in b.iter_mut().enumerate() {
                    let a = 0x0910 + k;
                    if a >= addr && a < addr + len {
                        *byte = data[a - addr];
                    }
                }
                let v = u64::from_le_bytes(b);
                let v = if len <= 4 && addr == 0x0910 {
                    // 32-bit write: compare the low half only.
                    let own = self.dc.system(ctx.arrival_ns);
                    (own & !0xFFFF_FFFF) | (v & 0xFFFF_FFFF)
                } else {
                    v
                };
                self.dc.compensate(v, ctx.arrival_ns);
            }
            if hit(0x0920, 8) {
                self.dc.offset = le64(&self.mem, 0x0920);
            }
            if hit(0x0928, 4) {
                self.dc.delay = le32(&self.mem, 0x0928);
            }
        }
    }

    /// Executes the SII command written to 0x0502.
    fn sii_command(&mut self) {
        let ctl = le16(&self.mem, 0x0502);
        let addr = usize::from(le16(&self.mem, 0x0504));
        if ctl & 0x0100 != 0 {
            for k in 0..4 {
                let w = self.eeprom.get(addr + k).copied().unwrap_or(0xFFFF);
                self.mem[0x0508 + 2 * k..0x0508 + 2 * k + 2].copy_from_slice(&w.to_le_bytes());
            }
        } else if ctl & 0x0200 != 0 && ctl & 0x0001 != 0 {
            let w = le16(&self.mem, 0x0508);
            if let Some(slot) = self.eeprom.get_mut(addr) {
                *slot = w;
            }
            if addr == 4 {
                self.mem[0x0012..0x0014].copy_from_slice(&w.to_le_bytes());
            }
        }
        // Done at once: not busy, 8-byte reads, no errors.
        self.mem[0x0502..0x0504].copy_from_slice(&0x0040u16.to_le_bytes());
    }

    /// Handles one datagram as it passes this device. `adp`/`ado` are the header's address
    /// fields (`adp` is modified for auto-increment commands). Returns the working-counter
    /// increment.
    pub(crate) fn datagram(
        &mut self,
        cmd: u8,
        adp: &mut u16,
        ado: u16,
        data: &mut [u8],
        ctx: &Ctx,
    ) -> u16 {
        let station = self.station_address();
        let ado = usize::from(ado);
        match cmd {
            // APRD, APWR, APRW, ARMW: position addressing.
            0x01..=0x03 | 0x0D => {
                let me = *adp == 0;
                *adp = adp.wrapping_add(1);
                self.physical(cmd, me, ado, data, ctx)
            }
            // FPRD, FPWR, FPRW, FRMW: station addressing.
            0x04..=0x06 | 0x0E => {
                let me = *adp == station;
                self.physical(cmd, me, ado, data, ctx)
            }
            // BRD, BWR, BRW.
            0x07..=0x09 => {
                *adp = adp.wrapping_add(1);
                match cmd {
                    0x07 => u16::from(self.phys_read(ado, data, true, ctx)),
                    0x08 => u16::from(self.phys_write(ado, data, ctx)),
                    _ => self.read_write(ado, data, ctx),
                }
            }
            // LRD, LWR, LRW.
            0x0A..=0x0C => {
                let logical = u32::from(*adp) | ((ado as u32) << 16);
                self.logical(cmd, logical, data, ctx)
            }
            _ => 0,
        }
    }

    fn read_write(&mut self, ado: usize, data: &mut [u8], ctx: &Ctx) -> u16 {
        let mut old = vec![0u8; data.len()];
        let r = self.phys_read(ado, &mut old, false, ctx);
        let w = self.phys_write(ado, data, ctx);
        if r {
            data.copy_from_slice(&old);
        }
        u16::from(r) + 2 * u16::from(w)
    }

    fn physical(&mut self, cmd: u8, me: bool, ado: usize, data: &mut [u8], ctx: &Ctx) -> u16 {
        match cmd {
            0x01 | 0x04 if me => u16::from(self.phys_read(ado, data, false, ctx)),
            0x02 | 0x05 if me => u16::from(self.phys_write(ado, data, ctx)),
            0x03 | 0x06 if me => self.read_write(ado, data, ctx),
            0x0D | 0x0E => {
                if me {
                    u16::from(self.phys_read(ado, data, false, ctx))
                } else {
                    u16::from(self.phys_write(ado, data, ctx))
                }
            }
            _ => 0,
        }
    }

    fn logical(&mut self, cmd: u8, logical: u32, data: &mut [u8], ctx: &Ctx) -> u16 {
        let (do_read, do_write) = match cmd {
            0x0A => (true, false),
            0x0B => (false, true),
            _ => (true, true),
        };
        let la = u64::from(logical);
        let dlen = data.len() as u64;
        let mut read_ok = false;
        let mut write_ok = false;
        for n in 0..8 {
            let f = self.fmmu(n);
            if !f.enabled || f.len == 0 {
                continue;
            }
            let ls = u64::from(f.logical);
            let start = ls.max(la);
            let end = (ls + f.len as u64).min(la + dlen);
            if start >= end {
                continue;
            }
            let phys = f.physical + (start - ls) as usize;
            let range = (start - la) as usize..(end - la) as usize;
            if f.write && do_write {
                let chunk = data[range.clone()].to_vec();
                write_ok |= self.phys_write(phys, &chunk, ctx);
            }
            if f.read && do_read {
                read_ok |= self.phys_read(phys, &mut data[range], false, ctx);
            }
        }
        let wkc_write = if cmd == 0x0C { 2 } else { 1 };
        u16::from(read_ok) + if write_ok { wkc_write } else { 0 }
    }

    /// After the frame has passed: the mailbox and AL requests.
    pub(crate) fn after_frame(&mut self, now_ns: u64) {
        if self.mbx_pending {
            self.mbx_pending = false;
            self.serve_mailbox();
        }
        if let Some(req) = self.al_request.take() {
            let before = self.al_state;
            self.al_transition(req);
            if self.al_state != before {
                // The SM watchdog starts counting at the state change.
                self.last_output_ns = now_ns;
                if before < al::SAFE_OP && self.al_state >= al::SAFE_OP {
                    // SAFE-OP means valid inputs: latch them at once, not only at the
                    // next process-data cycle.
                    self.encode_inputs();
                }
            }
        }
    }

    /// Before a frame reaches the device at `now_ns`: the SM watchdog, which expires in
    /// (simulated) time, not with frames.
    pub(crate) fn before_frame(&mut self, now_ns: u64) {
        if self.watchdog_ns > 0
            && self.al_state == al::OP
            && self.rx_map.iter().any(|e| e.2 > 0)
            && now_ns.saturating_sub(self.last_output_ns) > self.watchdog_ns
        {
            self.al_state = al::SAFE_OP;
            self.al_error = true;
            self.al_code = al_code::SM_WATCHDOG;
        }
    }

    fn mailbox_sms(&self) -> Option<(Sm, Sm)> {
        let mut rx = None;
        let mut tx = None;
        for n in 0..8 {
            let sm = self.sm(n);
            if sm.enabled && sm.is_mailbox() && sm.len > 0 {
                if sm.master_writes() {
                    rx.get_or_insert(sm);
                } else {
                    tx.get_or_insert(sm);
                }
            }
        }
        Some((rx?, tx?))
    }

    fn serve_mailbox(&mut self) {
        let Some((rx, tx)) = self.mailbox_sms() else {
            self.mbx_rx_full = false;
            return;
        };
        self.mbx_rx_full = false;
        // SM addresses come from the MainDevice: never index out of the memory.
        let Some(request) = self
            .mem
            .get(rx.start..rx.start + rx.len)
            .map(<[u8]>::to_vec)
        else {
            return;
        };
        if self.mem.get(tx.start..tx.start + tx.len).is_none() {
            return;
        }
        let preop = self.al_state <= al::PRE_OP;
        if let Some(resp) = self.sdo.handle(&mut self.dict, &request, tx.len, preop) {
            let Some(area) = self.mem.get_mut(tx.start..tx.start + tx.len) else {
                return;
            };
            area.fill(0);
            let n = resp.len().min(area.len());
            area[..n].copy_from_slice(&resp[..n]);
            self.mbx_tx_full = true;
        }
    }

    fn set_error(&mut self, code: u16) {
        self.al_error = true;
        self.al_code = code;
    }

    /// The AL state machine: a write of `req` to AL control.
    fn al_transition(&mut self, req: u16) {
        let target = (req & 0x0F) as u8;
        let ack = req & 0x10 != 0;
        if self.al_error {
            if !ack {
                return;
            }
            self.al_error = false;
            self.al_code = al_code::NONE;
        }
        let cur = self.al_state;
        match target {
            al::INIT => {
                self.al_state = al::INIT;
                self.mbx_rx_full = false;
                self.mbx_tx_full = false;
            }
            al::PRE_OP => match cur {
                al::INIT => {
                    if self.mailbox_config_ok() {
                        self.al_state = al::PRE_OP;
                    } else {
                        self.set_error(al_code::INVALID_MAILBOX);
                    }
                }
                al::PRE_OP | al::SAFE_OP | al::OP => self.al_state = al::PRE_OP,
                _ => self.set_error(al_code::INVALID_STATE_CHANGE),
            },
            al::SAFE_OP => match cur {
                al::PRE_OP => match self.process_data_config() {
                    Ok(()) => self.al_state = al::SAFE_OP,
                    Err(code) => self.set_error(code),
                },
                al::SAFE_OP | al::OP => self.al_state = al::SAFE_OP,
                _ => self.set_error(al_code::INVALID_STATE_CHANGE),
            },
            al::OP => match cur {
                al::SAFE_OP | al::OP => self.al_state = al::OP,
                _ => self.set_error(al_code::INVALID_STATE_CHANGE),
            },
            al::BOOT => self.set_error(al_code::BOOT_NOT_SUPPORTED),
            _ => self.set_error(al_code::UNKNOWN_STATE),
        }
    }

    fn mailbox_config_ok(&self) -> bool {
        let Some((ro, rs, so, ss)) = self.sii.mailbox else {
            return true;
        };
        match self.mailbox_sms() {
            Some((rx, tx)) => {
                rx.start == usize::from(ro)
                    && rx.len == usize::from(rs)
                    && tx.start == usize::from(so)
                    && tx.len == usize::from(ss)
            }
            None => false,
        }
    }

    /// The mapping of the PDOs assigned in `assign` (0x1C12/0x1C13) from the dictionary.
    fn mapping(&self, assign: u16) -> Vec<MapEntry> {
        let mut out = Vec::new();
        let n = self.dict.value(assign, 0).unwrap_or(0) as u8;
        for s in 1..=n {
            let pdo = self.dict.value(assign, s).unwrap_or(0) as u16;
            let k = self.dict.value(pdo, 0).unwrap_or(0) as u8;
            for e in 1..=k {
                let m = self.dict.value(pdo, e).unwrap_or(0) as u32;
                let bits = (m & 0xFF) as usize;
                out.push(((m >> 16) as u16, ((m >> 8) & 0xFF) as u8, bits.div_ceil(8)));
            }
        }
        out
    }

    /// PRE-OP → SAFE-OP check: the process-data SMs must have the sizes of the mapping
    /// and an FMMU must map each of them.
    fn process_data_config(&mut self) -> Result<(), u16> {
        let has_coe = self.sii.mailbox.is_some();
        let (rx_map, tx_map) = if has_coe {
            (self.mapping(0x1C12), self.mapping(0x1C13))
        } else {
            (Vec::new(), Vec::new())
        };
        let out_bytes: usize = rx_map.iter().map(|e| e.2).sum();
        let in_bytes: usize = tx_map.iter().map(|e| e.2).sum();
        for (want, code, master_writes) in [
            (out_bytes, al_code::INVALID_OUTPUTS, true),
            (in_bytes, al_code::INVALID_INPUTS, false),
        ] {
            let sm = (0..8)
                .map(|n| self.sm(n))
                .find(|sm| !sm.is_mailbox() && sm.master_writes() == master_writes && sm.len > 0);
            let sii_sm = self
                .sii
                .sync_managers
                .iter()
                .any(|s| s.usage == if master_writes { 3 } else { 4 });
            match sm {
                None if want == 0 => {}
                None => return Err(code),
                Some(sm) => {
                    if !sm.enabled || sm.len != want || !sii_sm {
                        return Err(code);
                    }
                    let mapped = (0..8).map(|n| self.fmmu(n)).any(|f| {
                        f.enabled
                            && f.physical == sm.start
                            && f.len >= sm.len
                            && (if master_writes { f.write } else { f.read })
                    });
                    if !mapped {
                        return Err(code);
                    }
                }
            }
        }
        self.rx_map = rx_map;
        self.tx_map = tx_map;
        Ok(())
    }

    /// Copies the outputs in the output SM into the dictionary (OP only).
    pub(crate) fn decode_outputs(&mut self) {
        let Some(sm) = (0..8)
            .map(|n| self.sm(n))
            .find(|sm| !sm.is_mailbox() && sm.master_writes() && sm.len > 0)
        else {
            return;
        };
        let mut pos = sm.start;
        for &(index, sub, bytes) in &self.rx_map {
            if pos + bytes > MEM_SIZE {
                break;
            }
            let chunk = self.mem[pos..pos + bytes].to_vec();
            self.dict.set_bytes(index, sub, &chunk);
            pos += bytes;
        }
    }

    /// Writes the dictionary values of the input mapping into the input SM.
    pub(crate) fn encode_inputs(&mut self) {
        let Some(sm) = (0..8)
            .map(|n| self.sm(n))
            .find(|sm| !sm.is_mailbox() && !sm.master_writes() && sm.len > 0)
        else {
            return;
        };
        let mut pos = sm.start;
        for &(index, sub, bytes) in &self.tx_map {
            if pos + bytes > MEM_SIZE {
                break;
            }
            let mut chunk = vec![0u8; bytes];
            if let Some(v) = self.dict.bytes(index, sub) {
                let n = v.len().min(bytes);
                chunk[..n].copy_from_slice(&v[..n]);
            }
            self.mem[pos..pos + bytes].copy_from_slice(&chunk);
            pos += bytes;
        }
    }
}
