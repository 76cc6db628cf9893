//! Bring-up and the cyclic exchange over ethercrab.
//!
//! [`bring_up`]: INIT → PRE-OP (`init_single_group`), the identities against the hardware
//! file in bus order, the SDO configuration of every device from its
//! [`DeviceSpec`](super::devices::DeviceSpec) (EPOS4: mode 9, RxPDO 0x1600 / TxPDO 0x1A00
//! mapped and assigned through 0x1C12 / 0x1C13, 0x60A9 written or checked) and its
//! read-back, SYNC0 on the devices that want it, the PDI (each device's input and output
//! sizes checked against its layout), clock alignment, `configure_dc_sync`, SAFE-OP and
//! `request_into_op`, then process-data cycles until every SubDevice reports OP. The
//! encoders are zeroed at the end: the body is assumed at the pose whose cable lengths
//! the caller gives (home).
//!
//! [`EthercatIo`] then does one `tx_rx_dc` (or `tx_rx`) per [`Io::read`], checks the
//! working counter against the one expected from the layouts (ethercrab does not), and
//! decodes / encodes the process data with [`super::pdo`].

use super::devices::Role;
use super::hardware::{Hardware, VelocityUnit};
use super::pdo::{El3356Inputs, Epos4Inputs, Epos4Outputs};
use crate::io::units::{AxisUnits, LoadCellCalibration, count_delta};
use crate::io::{AlState, Command, Exchange, Health, Io, IoError, MAX_DEVICES};
use ethercrab::error::Error as EcError;
use ethercrab::subdevice_group::{DcConfiguration, HasDc, NoDc, Op};
use ethercrab::{
    DcSync, DefaultLock, MainDevice, PduRx, PduStorage, PduTx, SubDeviceGroup, SubDeviceState,
    Timeouts,
};
use futures_lite::future::block_on;
use std::time::{Duration, Instant};
use taut_core::control::Measurements;
use taut_model::robot::Robot;

/// Most SubDevices in the group.
pub const MAX_SUBDEVICES: usize = 16;
/// Largest process data image (bytes); the paper's segment uses 4 × 16 + 4 × 8 = 96.
pub const MAX_PDI: usize = 256;
/// Frames in flight.
pub const MAX_FRAMES: usize = 16;
/// Payload of one frame.
pub const MAX_PDU_DATA: usize = PduStorage::element_size(1100);

/// ethercrab's frame storage with the runtime's sizes.
pub type Storage = PduStorage<MAX_FRAMES, MAX_PDU_DATA>;

/// A frame storage that lives for the rest of the process (ethercrab splits a storage
/// once; a process that brings up several buses — tests — leaks one per bus).
pub fn leak_storage() -> &'static Storage {
    Box::leak(Box::new(Storage::new()))
}

/// Timeouts for machines that stall for tens of milliseconds under load (tests, CI):
/// 30 s state transitions, 200 ms per PDU, 5 s mailbox.
pub fn generous_timeouts() -> Timeouts {
    Timeouts {
        state_transition: Duration::from_secs(30),
        pdu: Duration::from_millis(200),
        eeprom: Duration::from_secs(1),
        wait_loop_delay: Duration::from_millis(1),
        mailbox_echo: Duration::from_secs(1),
        mailbox_response: Duration::from_secs(5),
    }
}

type OpGroup<DC> = SubDeviceGroup<MAX_SUBDEVICES, MAX_PDI, DefaultLock, Op, DC>;

enum Group {
    Dc(OpGroup<HasDc>),
    NoDc(OpGroup<NoDc>),
}

/// Why the bus could not be brought up or run.
#[derive(Debug, thiserror::Error)]
pub enum BusError {
    /// The network interface cannot be opened.
    #[error(
        "cannot open network interface `{iface}`: {source}{}",
        interface_hint(source)
    )]
    Interface {
        /// Interface name.
        iface: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// An ethercrab call failed.
    #[error("{stage}: {source}")]
    Ethercrab {
        /// What the bring-up was doing.
        stage: &'static str,
        /// ethercrab's error.
        source: EcError,
    },
    /// Not the number of SubDevices the hardware file lists.
    #[error("found {found} SubDevices on the bus, the hardware file {file} lists {expected}")]
    DeviceCount {
        /// Found on the bus.
        found: usize,
        /// In the hardware file.
        expected: usize,
        /// The hardware file.
        file: String,
    },
    /// A SubDevice is not the one the hardware file expects at its position.
    #[error(
        "SubDevice {position} ({name}) is vendor {vendor:#010x} product {product:#010x}; the \
         hardware file expects a {expected} (vendor {expected_vendor:#010x} product \
         {expected_product:#010x})"
    )]
    Identity {
        /// Bus position (0-based).
        position: usize,
        /// The name it reports.
        name: String,
        /// Its vendor id.
        vendor: u32,
        /// Its product code.
        product: u32,
        /// The expected device's name.
        expected: &'static str,
        /// Expected vendor id.
        expected_vendor: u32,
        /// Expected product code.
        expected_product: u32,
    },
    /// An SDO transfer failed.
    #[error("SubDevice {position} ({device}): SDO {index:#06x}:{sub:02x} ({what}): {source}")]
    Sdo {
        /// Bus position.
        position: usize,
        /// Device name.
        device: &'static str,
        /// Object index.
        index: u16,
        /// Sub-index.
        sub: u8,
        /// What it was for.
        what: &'static str,
        /// ethercrab's error.
        source: EcError,
    },
    /// A read-back differs from what was written (or from the hardware file's assumption).
    #[error(
        "SubDevice {position} ({device}): {index:#06x}:{sub:02x} ({what}) reads {found:#x}, \
         expected {expected:#x}"
    )]
    Readback {
        /// Bus position.
        position: usize,
        /// Device name.
        device: &'static str,
        /// Object index.
        index: u16,
        /// Sub-index.
        sub: u8,
        /// What it is.
        what: &'static str,
        /// Value read.
        found: u64,
        /// Value expected.
        expected: u64,
    },
    /// A device's process data has not the size of its layout.
    #[error(
        "SubDevice {position} ({device}): {direction} are {found} bytes, the mapping table \
         says {expected}"
    )]
    PdiSize {
        /// Bus position.
        position: usize,
        /// Device name.
        device: &'static str,
        /// `inputs` or `outputs`.
        direction: &'static str,
        /// Bytes configured by ethercrab.
        found: usize,
        /// Bytes in the table.
        expected: usize,
    },
    /// Not every SubDevice reached OP.
    #[error("not every SubDevice reached OP after {cycles} cycles: states {states}")]
    NotOp {
        /// Cycles tried.
        cycles: u32,
        /// The states seen last, in bus order.
        states: String,
    },
    /// The hardware file and the controller disagree on the number of cables.
    #[error("the hardware file has {found} cables, the controller {expected}")]
    Cables {
        /// In the hardware file.
        found: usize,
        /// In the controller.
        expected: usize,
    },
}

fn interface_hint(e: &std::io::Error) -> &'static str {
    match e.kind() {
        std::io::ErrorKind::PermissionDenied => {
            " (raw sockets need CAP_NET_RAW: run as root, or `sudo setcap \
             cap_net_raw,cap_net_admin=eip` on the binary)"
        }
        std::io::ErrorKind::NotFound => " (no such interface: see `ip link`)",
        _ => {
            if e.raw_os_error() == Some(19) {
                " (no such interface: see `ip link`)"
            } else if e.raw_os_error() == Some(1) {
                " (raw sockets need CAP_NET_RAW: run as root, or `sudo setcap \
                 cap_net_raw,cap_net_admin=eip` on the binary)"
            } else {
                ""
            }
        }
    }
}

fn ec(stage: &'static str) -> impl Fn(EcError) -> BusError {
    move |source| BusError::Ethercrab { stage, source }
}

/// Opens `iface` with ethercrab's raw-socket transport and runs its TX/RX task on a thread
/// of its own. Fails with [`BusError::Interface`] (naming `CAP_NET_RAW` when that is the
/// reason) if the interface cannot be opened.
pub fn spawn_raw_socket(
    iface: &str,
    tx: PduTx<'static>,
    rx: PduRx<'static>,
) -> Result<std::thread::JoinHandle<()>, BusError> {
    let (opened, result) = std::sync::mpsc::sync_channel(1);
    let name = iface.to_string();
    let handle = std::thread::Builder::new()
        .name("ethercat-txrx".into())
        .spawn(move || match ethercrab::std::tx_rx_task(&name, tx, rx) {
            Ok(task) => {
                let _ = opened.send(Ok(()));
                let _ = block_on(task);
            }
            Err(e) => {
                let _ = opened.send(Err(e));
            }
        })
        .map_err(|source| BusError::Interface {
            iface: iface.to_string(),
            source,
        })?;
    match result.recv() {
        Ok(Ok(())) => Ok(handle),
        Ok(Err(source)) => Err(BusError::Interface {
            iface: iface.to_string(),
            source,
        }),
        Err(_) => Err(BusError::Interface {
            iface: iface.to_string(),
            source: std::io::Error::other("the TX/RX thread ended before opening the socket"),
        }),
    }
}

/// How to bring the bus up.
#[derive(Clone, Copy, Debug)]
pub struct BringUpOptions {
    /// The control period (SYNC0 period), normally the controller's.
    pub period: Duration,
    /// EtherCAT time in ns since 2000-01-01 (`ethercrab::std::ethercat_now` on hardware).
    pub now: fn() -> u64,
    /// Sleep between bring-up cycles to keep the period (hardware); off in tests with a
    /// simulated clock.
    pub pace: bool,
    /// `tx_rx_sync_system_time` cycles to let the DC clocks settle before SYNC0 starts.
    pub dc_align_cycles: u32,
    /// Process-data cycles to wait for every SubDevice to reach OP.
    pub op_cycles: u32,
    /// Delay before the first SYNC0 pulse.
    pub sync0_start_delay: Duration,
}

impl Default for BringUpOptions {
    fn default() -> Self {
        BringUpOptions {
            period: Duration::from_millis(1),
            now: ethercrab::std::ethercat_now,
            pace: true,
            dc_align_cycles: 1000,
            op_cycles: 10_000,
            sync0_start_delay: Duration::from_millis(100),
        }
    }
}

/// One value read back after the configuration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Readback {
    /// Bus position.
    pub position: usize,
    /// Object index.
    pub index: u16,
    /// Sub-index.
    pub sub: u8,
    /// Value read (widened).
    pub value: u64,
}

/// What the bring-up found and did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BringUpReport {
    /// Per SubDevice in bus order: name, vendor id, product code.
    pub identities: Vec<(String, u32, u32)>,
    /// Every configured object read back, in write order (final values only).
    pub readback: Vec<Readback>,
    /// Per SubDevice: (input bytes, output bytes) of its process data.
    pub pdi: Vec<(usize, usize)>,
    /// Whether distributed clocks run.
    pub dc: bool,
    /// Process-data cycles until every SubDevice was in OP.
    pub op_after_cycles: u32,
    /// Working counter expected every cycle.
    pub wkc_expected: u16,
    /// Encoder positions taken as the zero (the body at the given pose), per cable.
    pub count_zero: Vec<i32>,
}

/// The EtherCAT segment as an [`Io`]; made by [`bring_up`].
pub struct EthercatIo<'a, const M: usize> {
    md: &'a MainDevice<'a>,
    group: Group,
    drives: [usize; M],
    cells: [usize; M],
    axes: [AxisUnits; M],
    calibration: [LoadCellCalibration; M],
    count_zero: [i32; M],
    length_zero: [f64; M],
    wkc_expected: u16,
    devices: usize,
    cycle: u64,
    period: f64,
    next_wait: Option<Duration>,
    report: BringUpReport,
}

async fn sdo_write_value(
    sd: &ethercrab::SubDeviceRef<'_, &ethercrab::SubDevice>,
    w: &super::devices::SdoWrite,
) -> Result<(), EcError> {
    use super::devices::SdoValue;
    match w.value {
        SdoValue::U8(v) => sd.sdo_write(w.index, w.sub, v).await,
        SdoValue::I8(v) => sd.sdo_write(w.index, w.sub, v).await,
        SdoValue::U16(v) => sd.sdo_write(w.index, w.sub, v).await,
        SdoValue::U32(v) => sd.sdo_write(w.index, w.sub, v).await,
    }
}

async fn sdo_read_value(
    sd: &ethercrab::SubDeviceRef<'_, &ethercrab::SubDevice>,
    w: &super::devices::SdoWrite,
) -> Result<(u64, u64), EcError> {
    use super::devices::SdoValue;
    Ok(match w.value {
        SdoValue::U8(v) => (
            u64::from(sd.sdo_read::<u8>(w.index, w.sub).await?),
            u64::from(v),
        ),
        SdoValue::I8(v) => (
            u64::from(sd.sdo_read::<i8>(w.index, w.sub).await? as u8),
            u64::from(v as u8),
        ),
        SdoValue::U16(v) => (
            u64::from(sd.sdo_read::<u16>(w.index, w.sub).await?),
            u64::from(v),
        ),
        SdoValue::U32(v) => (
            u64::from(sd.sdo_read::<u32>(w.index, w.sub).await?),
            u64::from(v),
        ),
    })
}

fn states_text<'s>(states: impl Iterator<Item = &'s SubDeviceState>) -> String {
    states.map(|s| s.to_string()).collect::<Vec<_>>().join(", ")
}

fn sleep_until(t: Instant) {
    let now = Instant::now();
    if t > now {
        std::thread::sleep(t - now);
    }
}

/// Brings the segment described by `hardware` up to OP on `md` (whose transport must be
/// running) and returns the cyclic [`EthercatIo`]. `home_lengths` are the cable lengths
/// (m) of the pose the body is at now: the encoders are zeroed there.
pub async fn bring_up<'a, const M: usize>(
    md: &'a MainDevice<'a>,
    hardware: &Hardware,
    robot: &Robot,
    home_lengths: [f64; M],
    options: &BringUpOptions,
) -> Result<EthercatIo<'a, M>, BusError> {
    if hardware.drive_of.len() != M {
        return Err(BusError::Cables {
            found: hardware.drive_of.len(),
            expected: M,
        });
    }
    let mut report = BringUpReport {
        dc: hardware.distributed_clocks,
        wkc_expected: hardware.expected_wkc(),
        ..BringUpReport::default()
    };
    let mut group = md
        .init_single_group::<MAX_SUBDEVICES, MAX_PDI>(options.now)
        .await
        .map_err(ec("INIT → PRE-OP"))?;
    if group.len() != hardware.devices.len() {
        return Err(BusError::DeviceCount {
            found: group.len(),
            expected: hardware.devices.len(),
            file: hardware.file.display().to_string(),
        });
    }
    for (position, (sd, entry)) in group.iter(md).zip(&hardware.devices).enumerate() {
        let id = sd.identity();
        report
            .identities
            .push((sd.name().to_string(), id.vendor_id, id.product_id));
        if id.vendor_id != entry.spec.vendor_id || id.product_id != entry.spec.product_code {
            return Err(BusError::Identity {
                position,
                name: sd.name().to_string(),
                vendor: id.vendor_id,
                product: id.product_id,
                expected: entry.spec.name,
                expected_vendor: entry.spec.vendor_id,
                expected_product: entry.spec.product_code,
            });
        }
    }

    // PRE-OP: the SDO configuration from the table, then its read-back.
    for (position, (sd, entry)) in group.iter(md).zip(&hardware.devices).enumerate() {
        let device = entry.spec.name;
        // An SDO failure on object `w` of this device.
        let sdo_error = |w: &super::devices::SdoWrite| {
            let (index, sub, what) = (w.index, w.sub, w.what);
            move |source| BusError::Sdo {
                position,
                device,
                index,
                sub,
                what,
                source,
            }
        };
        let mut writes = entry.spec.config_writes();
        if let Some(drive) = entry.drive {
            let unit = super::devices::SdoWrite {
                index: 0x60A9,
                sub: 0,
                value: super::devices::SdoValue::U32(drive.velocity_unit.code()),
                what: "SI unit velocity (the hardware file's velocity_unit)",
            };
            if drive.write_velocity_unit {
                writes.push(unit);
            } else {
                // Only check it: the read-back below compares with the assumption.
                let (found, expected) =
                    sdo_read_value(&sd, &unit).await.map_err(sdo_error(&unit))?;
                if found != expected {
                    return Err(BusError::Readback {
                        position,
                        device,
                        index: unit.index,
                        sub: unit.sub,
                        what: match VelocityUnit::from_code(found as u32) {
                            Some(_) => "SI unit velocity differs from the hardware file's",
                            None => "SI unit velocity is not rpm-based",
                        },
                        found,
                        expected,
                    });
                }
            }
        }
        for w in &writes {
            sdo_write_value(&sd, w).await.map_err(sdo_error(w))?;
        }
        // Final value of each object written, in order of its last write.
        let mut last: Vec<&super::devices::SdoWrite> = Vec::new();
        for w in &writes {
            last.retain(|x| (x.index, x.sub) != (w.index, w.sub));
            last.push(w);
        }
        for w in last {
            let (found, expected) = sdo_read_value(&sd, w).await.map_err(sdo_error(w))?;
            report.readback.push(Readback {
                position,
                index: w.index,
                sub: w.sub,
                value: found,
            });
            if found != expected {
                return Err(BusError::Readback {
                    position,
                    device,
                    index: w.index,
                    sub: w.sub,
                    what: w.what,
                    found,
                    expected,
                });
            }
        }
    }

    if hardware.distributed_clocks {
        for (mut sd, entry) in group.iter_mut(md).zip(&hardware.devices) {
            if entry.spec.dc_sync {
                sd.set_dc_sync(DcSync::Sync0);
            }
        }
    }
    let group = group
        .into_pre_op_pdi(md)
        .await
        .map_err(ec("PRE-OP: process data image"))?;
    for (position, (sd, entry)) in group.iter(md).zip(&hardware.devices).enumerate() {
        let io = sd.io_raw();
        let (i, o) = (io.inputs().len(), io.outputs().len());
        report.pdi.push((i, o));
        for (direction, found, expected) in [
            ("inputs", i, entry.spec.inputs.bytes),
            ("outputs", o, entry.spec.outputs.bytes),
        ] {
            if found != expected {
                return Err(BusError::PdiSize {
                    position,
                    device: entry.spec.name,
                    direction,
                    found,
                    expected,
                });
            }
        }
    }

    let period = options.period;
    let mut op_states = String::new();
    let group = if hardware.distributed_clocks {
        let mut tick = Instant::now();
        for _ in 0..options.dc_align_cycles {
            group
                .tx_rx_sync_system_time(md)
                .await
                .map_err(ec("PRE-OP: DC alignment"))?;
            if options.pace {
                tick += period;
                sleep_until(tick);
            }
        }
        let group = group
            .configure_dc_sync(
                md,
                DcConfiguration {
                    start_delay: options.sync0_start_delay,
                    sync0_period: period,
                    sync0_shift: period / 2,
                },
            )
            .await
            .map_err(ec("PRE-OP: DC SYNC0 configuration"))?;
        let group = group
            .into_safe_op(md)
            .await
            .map_err(ec("PRE-OP → SAFE-OP"))?;
        let group = group
            .request_into_op(md)
            .await
            .map_err(ec("SAFE-OP → OP request"))?;
        let mut cycles = 0;
        loop {
            let start = Instant::now();
            cycles += 1;
            match group.tx_rx_dc(md).await {
                Ok(r) => {
                    if r.all_op() {
                        break;
                    }
                    op_states = states_text(r.subdevice_states.iter());
                    if options.pace {
                        sleep_until(start + r.extra.next_cycle_wait);
                    }
                }
                Err(EcError::Timeout(_)) => {}
                Err(e) => return Err(ec("SAFE-OP → OP")(e)),
            }
            if cycles >= options.op_cycles {
                return Err(BusError::NotOp {
                    cycles,
                    states: op_states,
                });
            }
        }
        report.op_after_cycles = cycles;
        Group::Dc(group)
    } else {
        let group = group
            .into_safe_op(md)
            .await
            .map_err(ec("PRE-OP → SAFE-OP"))?;
        let group = group
            .request_into_op(md)
            .await
            .map_err(ec("SAFE-OP → OP request"))?;
        let mut cycles = 0;
        let mut tick = Instant::now();
        loop {
            cycles += 1;
            match group.tx_rx(md).await {
                Ok(r) => {
                    if r.all_op() {
                        break;
                    }
                    op_states = states_text(r.subdevice_states.iter());
                }
                Err(EcError::Timeout(_)) => {}
                Err(e) => return Err(ec("SAFE-OP → OP")(e)),
            }
            if cycles >= options.op_cycles {
                return Err(BusError::NotOp {
                    cycles,
                    states: op_states,
                });
            }
            if options.pace {
                tick += period;
                sleep_until(tick);
            }
        }
        report.op_after_cycles = cycles;
        Group::NoDc(group)
    };

    let drives: [usize; M] = std::array::from_fn(|i| hardware.drive_of[i]);
    let cells: [usize; M] = std::array::from_fn(|i| hardware.load_cell_of[i]);
    let axes: [AxisUnits; M] = std::array::from_fn(|i| {
        hardware
            .axis_units(i, &robot.drive)
            .unwrap_or_else(|| AxisUnits::from_drive(&robot.drive))
    });
    let calibration: [LoadCellCalibration; M] = std::array::from_fn(|i| {
        hardware.calibration(i).unwrap_or(LoadCellCalibration {
            scale: 1.0,
            offset: 0.0,
            sign: 1.0,
        })
    });
    let mut io = EthercatIo {
        md,
        group,
        drives,
        cells,
        axes,
        calibration,
        count_zero: [0; M],
        length_zero: home_lengths,
        wkc_expected: report.wkc_expected,
        devices: hardware.devices.len().min(MAX_DEVICES),
        cycle: 0,
        period: period.as_secs_f64(),
        next_wait: None,
        report,
    };
    // Zero the encoders on the inputs of the last bring-up cycle.
    for i in 0..M {
        let position = io
            .with_inputs(io.drives[i], |b| Epos4Inputs::decode(b).ok())
            .flatten()
            .map_or(0, |d| d.position);
        io.count_zero[i] = position;
    }
    io.report.count_zero = io.count_zero.to_vec();
    debug_assert!(
        io.drives
            .iter()
            .all(|&d| hardware.devices[d].spec.role == Role::Drive)
    );
    Ok(io)
}

impl<const M: usize> EthercatIo<'_, M> {
    /// What the bring-up found and did.
    pub fn report(&self) -> &BringUpReport {
        &self.report
    }

    /// The time ethercrab suggests waiting before the next cycle (DC only: keeps the
    /// exchange at the SYNC0 shift).
    pub fn next_cycle_wait(&self) -> Option<Duration> {
        self.next_wait
    }

    /// Sets the encoder zero: the current positions stand for `lengths` (m).
    pub fn rezero(&mut self, lengths: [f64; M]) {
        for i in 0..M {
            if let Some(Some(d)) = self.with_inputs(self.drives[i], |b| Epos4Inputs::decode(b).ok())
            {
                self.count_zero[i] = d.position;
            }
        }
        self.length_zero = lengths;
    }

    fn with_inputs<R>(&self, index: usize, f: impl FnOnce(&[u8]) -> R) -> Option<R> {
        match &self.group {
            Group::Dc(g) => g
                .subdevice(self.md, index)
                .ok()
                .map(|sd| f(&sd.inputs_raw())),
            Group::NoDc(g) => g
                .subdevice(self.md, index)
                .ok()
                .map(|sd| f(&sd.inputs_raw())),
        }
    }

    fn with_outputs<R>(&self, index: usize, f: impl FnOnce(&mut [u8]) -> R) -> Option<R> {
        match &self.group {
            Group::Dc(g) => g
                .subdevice(self.md, index)
                .ok()
                .map(|sd| f(&mut sd.outputs_raw_mut())),
            Group::NoDc(g) => g
                .subdevice(self.md, index)
                .ok()
                .map(|sd| f(&mut sd.outputs_raw_mut())),
        }
    }

    /// Takes the segment back to INIT (OP → SAFE-OP → PRE-OP → INIT).
    pub async fn shutdown(self) -> Result<(), BusError> {
        let md = self.md;
        match self.group {
            Group::Dc(g) => {
                let g = g.into_safe_op(md).await.map_err(ec("OP → SAFE-OP"))?;
                let g = g.into_pre_op(md).await.map_err(ec("SAFE-OP → PRE-OP"))?;
                g.into_init(md).await.map_err(ec("PRE-OP → INIT"))?;
            }
            Group::NoDc(g) => {
                let g = g.into_safe_op(md).await.map_err(ec("OP → SAFE-OP"))?;
                let g = g.into_pre_op(md).await.map_err(ec("SAFE-OP → PRE-OP"))?;
                g.into_init(md).await.map_err(ec("PRE-OP → INIT"))?;
            }
        }
        Ok(())
    }
}

fn fill_states<const M: usize>(health: &mut Health<M>, states: &[SubDeviceState]) {
    for (slot, s) in health.al_states.iter_mut().zip(states) {
        *slot = AlState::from_register(u8::from(*s));
    }
    for slot in health.al_states.iter_mut().skip(states.len()) {
        *slot = AlState::Unknown(0);
    }
}

impl<const M: usize> Io<M> for EthercatIo<'_, M> {
    fn read(
        &mut self,
        measured: &mut Measurements<M>,
        health: &mut Health<M>,
    ) -> Result<(), IoError> {
        health.cycle = self.cycle;
        health.time = self.cycle as f64 * self.period;
        self.cycle += 1;
        health.wkc_expected = self.wkc_expected;
        health.devices = self.devices;
        let outcome = match &self.group {
            Group::Dc(g) => block_on(g.tx_rx_dc(self.md)).map(|r| {
                fill_states(health, &r.subdevice_states);
                self.next_wait = Some(r.extra.next_cycle_wait);
                (r.working_counter, Some(r.extra.dc_system_time))
            }),
            Group::NoDc(g) => block_on(g.tx_rx(self.md)).map(|r| {
                fill_states(health, &r.subdevice_states);
                (r.working_counter, None)
            }),
        };
        match outcome {
            Ok((wkc, dc_time)) => {
                health.exchange = Exchange::Ok;
                health.wkc = wkc;
                health.dc_time = dc_time;
            }
            Err(e) => {
                health.exchange = match e {
                    EcError::Timeout(_) => Exchange::Lost,
                    _ => Exchange::Failed,
                };
                health.wkc = 0;
                health.dc_time = None;
                fill_states(health, &[]);
                health.drive_fresh = [false; M];
                return Ok(());
            }
        }
        let fresh = health.wkc == health.wkc_expected;
        for i in 0..M {
            match self
                .with_inputs(self.drives[i], |b| Epos4Inputs::decode(b).ok())
                .flatten()
            {
                Some(d) => {
                    let axis = &self.axes[i];
                    health.statusword[i] = d.statusword;
                    health.drive_fresh[i] = fresh;
                    measured.lengths[i] = self.length_zero[i]
                        + axis.counts_to_m(count_delta(d.position, self.count_zero[i]));
                    measured.cable_rates[i] = axis.cable_rate(d.velocity);
                }
                None => health.drive_fresh[i] = false,
            }
            if let Some(c) = self
                .with_inputs(self.cells[i], |b| El3356Inputs::decode(b).ok())
                .flatten()
            {
                health.load_cell_status[i] = c.status;
                health.load_cell_toggle[i] = c.toggle();
                measured.forces[i] = self.calibration[i].force(c.value);
            }
        }
        Ok(())
    }

    fn write(&mut self, command: &Command<M>) -> Result<(), IoError> {
        for i in 0..M {
            let out = Epos4Outputs {
                controlword: command.controlword[i],
                target_velocity: self.axes[i].velocity_command(command.cable_speed[i]),
            };
            match self.with_outputs(self.drives[i], |b| out.encode(b)) {
                Some(Ok(())) => {}
                Some(Err(e)) => return Err(IoError::Bus(e.to_string())),
                None => {
                    return Err(IoError::Bus(format!(
                        "drive of cable {i} (SubDevice {}) is not in the group",
                        self.drives[i]
                    )));
                }
            }
        }
        Ok(())
    }
}
