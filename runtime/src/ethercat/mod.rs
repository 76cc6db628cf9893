//! The EtherCAT backend (ethercrab 0.7): four maxon EPOS4 drives in cyclic synchronous
//! velocity mode and four Beckhoff EL3356 load-cell terminals behind an EK1100, as on the
//! paper's robot, at a 1 ms cycle.
//!
//! - [`devices`]: the mapping as data, one [`devices::DeviceSpec`] per identity (SDO
//!   configuration, PDO layout with offsets and sizes, DC);
//! - [`pdo`]: encode/decode of the process data over byte slices;
//! - [`hardware`]: the hardware file (`robots/hardware/<robot>.hardware.toml`: interface, device
//!   order, velocity units, encoder counts, senses, load-cell calibration);
//! - [`bus`]: bring-up (INIT → PRE-OP, identity check, SDO mapping and read-back, DC,
//!   SAFE-OP, `request_into_op`) and [`EthercatIo`], the cyclic [`crate::io::Io`] over
//!   `tx_rx_dc` (or `tx_rx` without DC) with the working counter checked every cycle.
//!
//! The transport is the caller's: [`bus::spawn_raw_socket`] for a network interface
//! (raw sockets need `CAP_NET_RAW`), or any code driving ethercrab's `PduTx`/`PduRx` (the
//! emulated segment of the tests).

pub mod bus;
pub mod devices;
pub mod hardware;
pub mod pdo;

pub use bus::{
    BringUpOptions, BringUpReport, BusError, EthercatIo, MAX_PDI, MAX_SUBDEVICES, Storage,
    bring_up, generous_timeouts, leak_storage, spawn_raw_socket,
};
pub use hardware::{Hardware, HardwareError};
