//! # taut-ecemu
//!
//! A test-only emulated EtherCAT segment: software SubDevices that answer the frames an
//! ethercrab MainDevice sends, so that the runtime's real bring-up and cyclic code can be
//! tested without hardware.
//!
//! - [`Segment`]: the devices in bus order; [`Segment::process_frame`] runs one Ethernet
//!   frame through them (returns `false` when the frame is dropped). [`Segment::paper`]
//!   builds the paper robot's segment: 4 × EPOS4, EK1100, 4 × EL3356.
//! - [`SubDevice`]: one ESC (registers, SII EEPROM, sync managers, FMMUs, DC, AL state
//!   machine), its CoE object dictionary ([`coe`]) and device model ([`devices`]): CiA 402
//!   for the EPOS4 (CSV), toggle and status for the EL3356.
//! - [`Application`]: the physics behind the devices, called once per process-data cycle
//!   with every drive's command and every load cell's value ([`CycleIo`]). The default,
//!   [`Integrator`], integrates velocity to position and holds the load cells constant;
//!   tests plug in a simulated plant.
//! - Faults: [`Segment::set_silent`] (a device stops answering: no working-counter
//!   increment), [`Segment::fault_drive`], [`Segment::freeze_load_cell`],
//!   [`Segment::set_load_cell_status`], [`Segment::set_al_error`] (a device leaves OP),
//!   [`Segment::drop_frames`] / [`Segment::drop_cyclic_frames`], [`Segment::inject_delay`]
//!   (a cycle overrun on the simulated clock). The EPOS4 and EL3356 also have an SM
//!   watchdog (100 ms of simulated time without outputs in OP → SAFE-OP, code 0x001B).
//! - Time: every DC time derives from a [`SimClock`] the test controls; nothing here reads
//!   the wall clock. [`Timing`] says how far a frame moves the clock.
//! - Transport: [`spawn_in_process`] serves ethercrab's `PduTx`/`PduRx` from a thread.
//!   Another transport (e.g. a raw socket on one end of a veth pair) only needs
//!   [`Segment::process_frame`] on each received frame and to send it back; it should skip
//!   frames whose source MAC already has the locally-administered bit (`frame[6] & 0x02`),
//!   which are the segment's own answers.
//!
//! ```no_run
//! use std::sync::{Arc, Mutex};
//! use ethercrab::{MainDevice, MainDeviceConfig, PduStorage, Timeouts};
//! use taut_ecemu::{Segment, SimClock, spawn_in_process, install_thread_clock, thread_clock_now};
//!
//! static STORAGE: PduStorage<16, { PduStorage::element_size(1100) }> = PduStorage::new();
//! let (tx, rx, pdu_loop) = STORAGE.try_split().unwrap();
//! let clock = SimClock::new(1_000_000_000);
//! let transport = spawn_in_process(Arc::new(Mutex::new(Segment::paper(clock.clone()))), tx, rx);
//! let md = MainDevice::new(pdu_loop, Timeouts::default(), MainDeviceConfig::default());
//! install_thread_clock(&clock); // ethercrab's `now` must be a plain fn
//! let group = futures_lite::future::block_on(
//!     md.init_single_group::<16, 256>(thread_clock_now),
//! ).unwrap();
//! assert_eq!(group.len(), 9);
//! transport.lock().fault_drive(0, 0x8611, false); // inject faults while it runs
//! ```

pub mod clock;
pub mod coe;
pub mod dc;
pub mod devices;
pub mod esc;
pub mod sii;
pub mod transport;

pub use clock::{SimClock, install_thread_clock, thread_clock_now};
pub use devices::{Cia402, DriveModel, LoadCellModel};
pub use esc::SubDevice;
pub use transport::{Transport, spawn_in_process};

use esc::Ctx;

/// EtherCAT ethertype.
pub const ETHERCAT_ETHERTYPE: u16 = 0x88A4;
/// Propagation and processing delay per device and direction (ns).
pub const HOP_NS: u64 = 500;

/// One drive's cycle, as seen by the [`Application`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DriveIo {
    /// Position of the device on the bus (0-based).
    pub position: usize,
    /// Whether the power stage is on and following the command (Operation enabled or
    /// Quick stop active — in quick stop the target is 0).
    pub enabled: bool,
    /// Target velocity (0x60FF) in the units of `velocity_unit`; 0 unless the drive is in
    /// Operation enabled with a velocity mode (0x6060 = 9 or 3).
    pub target_velocity: i32,
    /// The SI unit of velocity (0x60A9).
    pub velocity_unit: u32,
    /// Output: position actual value (0x6064), encoder counts.
    pub position_actual: i32,
    /// Output: velocity actual value (0x606C), in `velocity_unit`.
    pub velocity_actual: i32,
}

/// One load cell's cycle, as seen by the [`Application`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LoadCellIo {
    /// Position of the device on the bus.
    pub position: usize,
    /// Output: the raw value (0x6000:11).
    pub value: i32,
}

/// Everything the application sees in one process-data cycle. Drives and load cells are in
/// bus order; the outputs (`position_actual`, `velocity_actual`, `value`) keep their last
/// values between cycles.
#[derive(Debug)]
pub struct CycleIo<'a> {
    /// Simulated time (ns).
    pub time_ns: u64,
    /// Simulated time since the previous cycle (ns).
    pub dt_ns: u64,
    /// The drives.
    pub drives: &'a mut [DriveIo],
    /// The load cells.
    pub load_cells: &'a mut [LoadCellIo],
}

/// The physics behind the devices, called once per process-data cycle (a frame with a
/// logical datagram) after the outputs were applied and before the inputs are latched.
pub trait Application: Send {
    /// One cycle.
    fn cycle(&mut self, io: &mut CycleIo<'_>);
}

impl<F: FnMut(&mut CycleIo<'_>) + Send> Application for F {
    fn cycle(&mut self, io: &mut CycleIo<'_>) {
        self(io)
    }
}

/// The default application: each enabled drive's velocity is integrated into its
/// position (`counts_per_turn` counts per motor revolution), disabled drives stand still;
/// the load cells report `load_cell_value`.
#[derive(Clone, Debug)]
pub struct Integrator {
    /// Encoder counts per motor revolution.
    pub counts_per_turn: f64,
    /// Raw value of every load cell.
    pub load_cell_value: i32,
    frac: Vec<f64>,
}

impl Integrator {
    /// An integrator with the given encoder resolution and load-cell value.
    pub fn new(counts_per_turn: f64, load_cell_value: i32) -> Self {
        Integrator {
            counts_per_turn,
            load_cell_value,
            frac: Vec::new(),
        }
    }
}

impl Default for Integrator {
    fn default() -> Self {
        Integrator::new(2048.0, 60_000)
    }
}

impl Application for Integrator {
    fn cycle(&mut self, io: &mut CycleIo<'_>) {
        self.frac.resize(io.drives.len(), 0.0);
        let dt = io.dt_ns as f64 * 1e-9;
        for (d, frac) in io.drives.iter_mut().zip(&mut self.frac) {
            let v = if d.enabled { d.target_velocity } else { 0 };
            let rpm = f64::from(v) * devices::rpm_per_unit(d.velocity_unit).unwrap_or(1.0);
            let counts = rpm / 60.0 * self.counts_per_turn * dt + *frac;
            let whole = counts.trunc();
            *frac = counts - whole;
            d.position_actual = d.position_actual.wrapping_add(whole as i32);
            d.velocity_actual = v;
        }
        for c in io.load_cells.iter_mut() {
            c.value = self.load_cell_value;
        }
    }
}

/// How far frames move the simulated clock.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Timing {
    /// Added before every frame without process data (ns).
    pub frame_ns: u64,
    /// Added before every frame with process data (a logical datagram), e.g. the period
    /// when the test does not advance the clock itself (ns).
    pub cycle_ns: u64,
}

impl Default for Timing {
    /// 5 µs per frame, nothing extra per cycle (the test advances the clock).
    fn default() -> Self {
        Timing {
            frame_ns: 5_000,
            cycle_ns: 0,
        }
    }
}

/// Counters of what the segment saw.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Frames processed (answered).
    pub frames: u64,
    /// Frames dropped (lost on purpose or malformed).
    pub dropped: u64,
    /// Process-data cycles (frames with a logical datagram).
    pub cycles: u64,
}

/// An emulated EtherCAT segment: devices in bus order and the simulated clock.
pub struct Segment {
    devices: Vec<SubDevice>,
    clock: SimClock,
    timing: Timing,
    app: Box<dyn Application>,
    drives: Vec<DriveIo>,
    cells: Vec<LoadCellIo>,
    last_cycle_ns: Option<u64>,
    drop_frames: u32,
    drop_cyclic: u32,
    pending_delay_ns: u64,
    stats: Stats,
}

impl std::fmt::Debug for Segment {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Segment")
            .field("devices", &self.devices.len())
            .field("time_ns", &self.clock.now_ns())
            .field("stats", &self.stats)
            .finish()
    }
}

/// A parsed datagram: offset of its header in the EtherCAT payload and its data length.
#[derive(Clone, Copy, Debug)]
struct Pdu {
    at: usize,
    len: usize,
}

impl Segment {
    /// An empty segment on `clock` with the default [`Integrator`] application.
    pub fn new(clock: SimClock) -> Self {
        Segment {
            devices: Vec::new(),
            clock,
            timing: Timing::default(),
            app: Box::new(Integrator::default()),
            drives: Vec::new(),
            cells: Vec::new(),
            last_cycle_ns: None,
            drop_frames: 0,
            drop_cyclic: 0,
            pending_delay_ns: 0,
            stats: Stats::default(),
        }
    }

    /// The paper robot's segment in bus order: 4 × EPOS4 (positions 0–3), EK1100 (4),
    /// 4 × EL3356 (5–8).
    pub fn paper(clock: SimClock) -> Self {
        let mut s = Segment::new(clock);
        for k in 0..4 {
            s.push(SubDevice::epos4(0x4000 + k));
        }
        s.push(SubDevice::ek1100(0x1100));
        for k in 0..4 {
            s.push(SubDevice::el3356(0x3356 + k));
        }
        s
    }

    /// Appends a device at the end of the line.
    pub fn push(&mut self, device: SubDevice) {
        self.devices.push(device);
        let n = self.devices.len();
        for (i, d) in self.devices.iter_mut().enumerate() {
            d.port1_open = i + 1 < n;
        }
        self.rebuild_io();
    }

    fn rebuild_io(&mut self) {
        self.drives.clear();
        self.cells.clear();
        for (i, d) in self.devices.iter().enumerate() {
            match d.model {
                devices::Model::Drive(_) => self.drives.push(DriveIo {
                    position: i,
                    velocity_unit: devices::VELOCITY_UNIT_RPM,
                    ..DriveIo::default()
                }),
                devices::Model::LoadCell(_) => self.cells.push(LoadCellIo {
                    position: i,
                    value: 0,
                }),
                devices::Model::Coupler => {}
            }
        }
    }

    /// Replaces the application.
    pub fn set_application(&mut self, app: Box<dyn Application>) {
        self.app = app;
    }

    /// Sets how frames move the clock.
    pub fn set_timing(&mut self, timing: Timing) {
        self.timing = timing;
    }

    /// The simulated clock.
    pub fn clock(&self) -> &SimClock {
        &self.clock
    }

    /// Number of devices.
    pub fn len(&self) -> usize {
        self.devices.len()
    }

    /// Whether there is no device.
    pub fn is_empty(&self) -> bool {
        self.devices.is_empty()
    }

    /// Device at bus position `i`.
    pub fn device(&self, i: usize) -> Option<&SubDevice> {
        self.devices.get(i)
    }

    /// Mutable device at bus position `i`.
    pub fn device_mut(&mut self, i: usize) -> Option<&mut SubDevice> {
        self.devices.get_mut(i)
    }

    /// The last cycle's drive values (bus order of the drives).
    pub fn drives(&self) -> &[DriveIo] {
        &self.drives
    }

    /// The last cycle's load-cell values.
    pub fn load_cells(&self) -> &[LoadCellIo] {
        &self.cells
    }

    /// What the segment saw.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// Fault: device `i` stops answering (`true`) — frames pass it unchanged, so its
    /// working-counter contributions and data are missing — or answers again (`false`).
    pub fn set_silent(&mut self, i: usize, silent: bool) {
        if let Some(d) = self.devices.get_mut(i) {
            d.silent = silent;
        }
    }

    /// Fault: the drive at bus position `i` enters Fault (error code `code` in 0x603F) at
    /// the next cycle. `sticky`: fault resets do not clear it. Returns false if `i` is not
    /// a drive.
    pub fn fault_drive(&mut self, i: usize, code: u16, sticky: bool) -> bool {
        match self.devices.get_mut(i).and_then(|d| d.drive_mut()) {
            Some(m) => {
                m.pending_fault = Some(code);
                m.sticky_fault = sticky;
                true
            }
            None => false,
        }
    }

    /// Fault: the load cell at bus position `i` stops toggling (stale samples) or resumes.
    pub fn freeze_load_cell(&mut self, i: usize, frozen: bool) -> bool {
        match self.devices.get_mut(i).and_then(|d| d.load_cell_mut()) {
            Some(c) => {
                c.frozen = frozen;
                true
            }
            None => false,
        }
    }

    /// Fault: extra status bits of the load cell at bus position `i` (e.g. error bit 6).
    pub fn set_load_cell_status(&mut self, i: usize, bits: u16) -> bool {
        match self.devices.get_mut(i).and_then(|d| d.load_cell_mut()) {
            Some(c) => {
                c.status_bits = bits & 0x7FFF;
                true
            }
            None => false,
        }
    }

    /// Fault: device `i` drops out of OP to `state` (e.g. 4, SAFE-OP) with the AL status
    /// error indicator and AL status code `code` (e.g. 0x001A synchronization error), as a
    /// device does on a local error. The MainDevice must acknowledge it (AL control with
    /// bit 4) before the device follows state requests again.
    pub fn set_al_error(&mut self, i: usize, state: u8, code: u16) -> bool {
        match self.devices.get_mut(i) {
            Some(d) if matches!(state, 1 | 2 | 4 | 8) => {
                d.al_state = d.al_state.min(state);
                d.al_error = true;
                d.al_code = code;
                true
            }
            _ => false,
        }
    }

    /// Fault: the next `n` frames (of any kind) are lost.
    pub fn drop_frames(&mut self, n: u32) {
        self.drop_frames = n;
    }

    /// Fault: the next `n` process-data frames are lost.
    pub fn drop_cyclic_frames(&mut self, n: u32) {
        self.drop_cyclic = n;
    }

    /// Fault: the next process-data frame takes `ns` longer (the simulated clock jumps by
    /// `ns` before it is processed): a cycle overrun.
    pub fn inject_delay(&mut self, ns: u64) {
        self.pending_delay_ns = self.pending_delay_ns.saturating_add(ns);
    }

    fn parse(payload: &[u8]) -> Option<Vec<Pdu>> {
        let mut pdus = Vec::new();
        let mut pos = 0;
        loop {
            let h = payload.get(pos..pos + 10)?;
            let flags = u16::from_le_bytes([h[6], h[7]]);
            let len = usize::from(flags & 0x07FF);
            if pos + 10 + len + 2 > payload.len() {
                return None;
            }
            pdus.push(Pdu { at: pos, len });
            pos += 10 + len + 2;
            if flags & 0x8000 == 0 {
                return Some(pdus);
            }
        }
    }

    /// Runs one Ethernet frame (as ethercrab sends it) through the segment in place: every
    /// datagram is answered with data and working counter, and the source MAC is marked as
    /// a SubDevice does (`frame[6] |= 0x02`, which ethercrab's receive filter needs). Returns `false` (frame unchanged) when the frame is dropped: by
    /// fault injection, or because it is not a well-formed EtherCAT frame.
    pub fn process_frame(&mut self, frame: &mut [u8]) -> bool {
        if frame.len() < 16 || u16::from_be_bytes([frame[12], frame[13]]) != ETHERCAT_ETHERTYPE {
            self.stats.dropped += 1;
            return false;
        }
        let hdr = u16::from_le_bytes([frame[14], frame[15]]);
        let len = usize::from(hdr & 0x07FF);
        if hdr >> 12 != 1 || 16 + len > frame.len() {
            self.stats.dropped += 1;
            return false;
        }
        let payload = &mut frame[16..16 + len];
        let Some(pdus) = Self::parse(payload) else {
            self.stats.dropped += 1;
            return false;
        };
        let cyclic = pdus.iter().any(|p| matches!(payload[p.at], 0x0A..=0x0C));
        if self.drop_frames > 0 {
            self.drop_frames -= 1;
            self.stats.dropped += 1;
            return false;
        }
        if cyclic && self.drop_cyclic > 0 {
            self.drop_cyclic -= 1;
            self.stats.dropped += 1;
            return false;
        }
        let advance = if cyclic {
            self.timing.cycle_ns + std::mem::take(&mut self.pending_delay_ns)
        } else {
            self.timing.frame_ns
        };
        let now = self.clock.advance(advance);
        let n = self.devices.len() as u64;
        for (i, dev) in self.devices.iter_mut().enumerate() {
            dev.before_frame(now);
            if dev.silent {
                continue;
            }
            let i = i as u64;
            let ctx = Ctx {
                arrival_ns: now + i * HOP_NS,
                return_ns: now + (2 * n - 2 - i) * HOP_NS,
                port1_open: dev.port1_open,
            };
            for p in &pdus {
                let (head, rest) = payload[p.at..].split_at_mut(10);
                let cmd = head[0];
                let mut adp = u16::from_le_bytes([head[2], head[3]]);
                let ado = u16::from_le_bytes([head[4], head[5]]);
                let (data, tail) = rest.split_at_mut(p.len);
                let inc = dev.datagram(cmd, &mut adp, ado, data, &ctx);
                head[2..4].copy_from_slice(&adp.to_le_bytes());
                let wkc = u16::from_le_bytes([tail[0], tail[1]]).wrapping_add(inc);
                tail[0..2].copy_from_slice(&wkc.to_le_bytes());
            }
        }
        for dev in &mut self.devices {
            dev.after_frame(now);
        }
        if cyclic {
            self.cycle(now);
        }
        frame[6] |= 0x02;
        self.stats.frames += 1;
        true
    }

    /// One process-data cycle: outputs into the dictionaries, device models, the
    /// application, inputs out of the dictionaries.
    fn cycle(&mut self, now: u64) {
        self.stats.cycles += 1;
        let dt = self.last_cycle_ns.map_or(0, |t| now.saturating_sub(t));
        self.last_cycle_ns = Some(now);
        let (mut di, mut ci) = (0, 0);
        for dev in self.devices.iter_mut() {
            let op = dev.al_state == esc::al::OP;
            if op && dev.outputs_written && !dev.silent {
                dev.decode_outputs();
            }
            dev.outputs_written = false;
            match &mut dev.model {
                devices::Model::Drive(m) => {
                    // Outside OP the drive sees no controlword (it ignores the outputs).
                    let cw = if op {
                        dev.dict.value(0x6040, 0).unwrap_or(0) as u16
                    } else {
                        0
                    };
                    if dev.al_state >= esc::al::SAFE_OP {
                        if let Some(code) = m.step(cw) {
                            dev.dict.set(0x603F, 0, u64::from(code));
                        }
                        if m.state == Cia402::SwitchOnDisabled {
                            dev.dict.set(0x603F, 0, 0);
                        }
                    }
                    let io = &mut self.drives[di];
                    io.enabled =
                        matches!(m.state, Cia402::OperationEnabled | Cia402::QuickStopActive);
                    // The drive follows 0x60FF in operation enabled and a velocity mode
                    // (9 cyclic synchronous velocity, 3 profile velocity) only.
                    let mode = dev.dict.value(0x6060, 0).unwrap_or(0) as u8 as i8;
                    io.target_velocity =
                        if m.state == Cia402::OperationEnabled && matches!(mode, 3 | 9) {
                            dev.dict.value(0x60FF, 0).unwrap_or(0) as u32 as i32
                        } else {
                            0
                        };
                    io.velocity_unit = dev
                        .dict
                        .value(0x60A9, 0)
                        .map_or(devices::VELOCITY_UNIT_RPM, |v| v as u32);
                    di += 1;
                }
                devices::Model::LoadCell(_) => ci += 1,
                devices::Model::Coupler => {}
            }
        }
        debug_assert_eq!((di, ci), (self.drives.len(), self.cells.len()));
        let mut io = CycleIo {
            time_ns: now,
            dt_ns: dt,
            drives: &mut self.drives,
            load_cells: &mut self.cells,
        };
        self.app.cycle(&mut io);
        let (mut di, mut ci) = (0, 0);
        for dev in self.devices.iter_mut() {
            match &mut dev.model {
                devices::Model::Drive(m) => {
                    let io = &self.drives[di];
                    let sw = m.statusword();
                    let mode = dev.dict.value(0x6060, 0).unwrap_or(0);
                    dev.dict.set(0x6041, 0, u64::from(sw));
                    dev.dict.set(0x6061, 0, mode);
                    dev.dict
                        .set(0x6064, 0, u64::from(io.position_actual as u32));
                    dev.dict
                        .set(0x606C, 0, u64::from(io.velocity_actual as u32));
                    di += 1;
                }
                devices::Model::LoadCell(c) => {
                    if dev.al_state >= esc::al::SAFE_OP && !c.frozen {
                        c.toggle = !c.toggle;
                        dev.dict
                            .set(0x6000, 0x11, u64::from(self.cells[ci].value as u32));
                    }
                    dev.dict.set(0x6000, 0x01, u64::from(c.status()));
                    ci += 1;
                }
                devices::Model::Coupler => {}
            }
            if dev.al_state >= esc::al::SAFE_OP && !dev.silent {
                dev.encode_inputs();
            }
        }
    }
}
