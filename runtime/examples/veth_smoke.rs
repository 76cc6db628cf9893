//! Smoke test of the EtherCAT backend over a real network path: ethercrab's raw-socket
//! transport on one end of a veth pair, the emulated paper segment (`taut-ecemu`) answering
//! on the other end through a raw `AF_PACKET` socket of its own.
//!
//! ```sh
//! ip link add taut-md type veth peer name taut-seg
//! ip link set taut-md up && ip link set taut-seg up
//! cargo run -p taut-runtime --example veth_smoke -- taut-md taut-seg 2000
//! ip link del taut-md
//! ```
//!
//! With `--features io-uring … -- taut-md taut-seg 2000 --io-uring` the MainDevice side
//! uses ethercrab's io_uring transport instead (exit code 77 where io_uring is blocked).
//!
//! `.ci/run` does exactly this (and prints `skipped: …` where the machine cannot create a
//! veth pair or open raw sockets). It brings the segment up with the runtime's real
//! [`bring_up`] (identities, SDO mapping and read-back, DC, OP) from
//! `robots/hardware/paper-config1.hardware.toml`, then runs the given number of cycles of
//! [`EthercatIo`] with the drives disabled, and fails unless every cycle comes back with
//! the expected working counter and every SubDevice in OP. Needs `CAP_NET_RAW` (and
//! `CAP_NET_ADMIN` for the veth pair); without raw sockets it exits with code 77. Linux
//! only.
//!
//! The cycles are not paced (no sleep between them) and nothing is asserted about timing:
//! it checks the frames' path and contents, not the machine's real-time behaviour.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use taut_core::control::Measurements;
use taut_ecemu::{Segment, SimClock, install_thread_clock, thread_clock_now};
use taut_runtime::ethercat::{
    BringUpOptions, Hardware, bring_up, generous_timeouts, leak_storage, spawn_raw_socket,
};
use taut_runtime::io::{Command, Health, Io};

const M: usize = 4;

/// Exit code when the machine lacks a capability (raw sockets): `.ci/run` prints
/// `skipped: …` for it instead of failing.
const EXIT_MISSING_CAPABILITY: i32 = 77;

fn main() {
    if let Err(message) = run() {
        if message.contains("CAP_NET_RAW") || message.contains("io_uring is unavailable") {
            eprintln!("veth smoke: cannot run here: {message}");
            std::process::exit(EXIT_MISSING_CAPABILITY);
        }
        eprintln!("veth smoke: FAILED: {message}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let use_io_uring = args.iter().any(|a| a == "--io-uring");
    let positional: Vec<&String> = args.iter().filter(|a| *a != "--io-uring").collect();
    let [main_iface, segment_iface, rest @ ..] = positional.as_slice() else {
        return Err(
            "usage: veth_smoke <maindevice-iface> <segment-iface> [cycles] [--io-uring]".into(),
        );
    };
    let cycles: u64 = match rest.first() {
        Some(c) => c.parse().map_err(|e| format!("cycles `{c}`: {e}"))?,
        None => 2000,
    };

    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let robot_path = root.join("robots/paper-config1.toml");
    let robot = taut_model::load(&robot_path).map_err(|e| e.to_string())?;
    let hardware = Hardware::load(
        &root.join("robots/hardware/paper-config1.hardware.toml"),
        &robot,
    )
    .map_err(|e| e.to_string())?;

    // The segment's side: a raw socket on `segment_iface` served from its own thread.
    let clock = SimClock::new(1_000_000_000);
    let mut segment = Segment::paper(clock.clone());
    segment.set_timing(taut_ecemu::Timing {
        frame_ns: 5_000,
        cycle_ns: 1_000_000,
    });
    let segment = Arc::new(Mutex::new(segment));
    let socket = raw::Socket::open(segment_iface)?;
    let stop = Arc::new(AtomicBool::new(false));
    let server = {
        let (segment, stop) = (segment.clone(), stop.clone());
        std::thread::Builder::new()
            .name("ecemu-veth".into())
            .spawn(move || serve(socket, &segment, &stop))
            .map_err(|e| e.to_string())?
    };

    // The MainDevice's side: ethercrab's raw-socket transport on `main_iface`.
    install_thread_clock(&clock);
    let storage = leak_storage();
    let (tx, rx, pdu_loop) = storage.try_split().map_err(|_| "PDU storage split twice")?;
    let transport = if use_io_uring {
        "io_uring"
    } else {
        "raw socket"
    };
    if use_io_uring {
        io_uring::spawn(main_iface, tx, rx)?;
    } else {
        spawn_raw_socket(main_iface, tx, rx).map_err(|e| e.to_string())?;
    }
    let md = Box::leak(Box::new(ethercrab::MainDevice::new(
        pdu_loop,
        generous_timeouts(),
        ethercrab::MainDeviceConfig::default(),
    )));
    let home: [f64; M] = taut_model::kinematics::lengths(&robot, &robot.home_coordinates())
        .as_slice()
        .try_into()
        .map_err(|_| "the paper robot has four cables")?;
    let options = BringUpOptions {
        now: thread_clock_now,
        pace: false,
        dc_align_cycles: 200,
        op_cycles: 5_000,
        sync0_start_delay: Duration::from_millis(10),
        ..BringUpOptions::default()
    };
    let mut io =
        futures_lite::future::block_on(bring_up::<M>(md, &hardware, &robot, home, &options))
            .map_err(|e| format!("bring-up: {e}"))?;
    let report = io.report().clone();
    println!(
        "veth smoke: {} SubDevices in OP after {} cycles, {} objects read back, DC {}, expected working counter {}",
        report.identities.len(),
        report.op_after_cycles,
        report.readback.len(),
        if report.dc { "on" } else { "off" },
        report.wkc_expected
    );

    let mut measured = Measurements::<M> {
        lengths: home,
        cable_rates: [0.0; M],
        forces: [0.0; M],
    };
    let mut health = Health::<M>::default();
    let idle = Command::<M>::idle();
    let mut bad = 0u64;
    let mut first_bad = None;
    for cycle in 0..cycles {
        io.read(&mut measured, &mut health)
            .map_err(|e| format!("cycle {cycle}: {e}"))?;
        if !health.wkc_ok() || !health.all_op() {
            bad += 1;
            first_bad.get_or_insert((cycle, health.exchange, health.wkc, health.wkc_expected));
        }
        io.write(&idle).map_err(|e| format!("cycle {cycle}: {e}"))?;
    }
    stop.store(true, Ordering::Release);
    let served = server.join().map_err(|_| "the segment thread panicked")?;
    println!(
        "veth smoke ({transport}): {cycles} cycles over {main_iface} ↔ {segment_iface}: {} with a bad working counter or a device out of OP; {served} frames answered by the segment",
        bad
    );
    match first_bad {
        None => Ok(()),
        Some((cycle, exchange, wkc, expected)) => Err(format!(
            "first bad cycle {cycle}: exchange {exchange:?}, working counter {wkc} of {expected}"
        )),
    }
}

/// ethercrab's io_uring transport (feature `io-uring` of taut-runtime).
mod io_uring {
    use ethercrab::{PduRx, PduTx};

    /// Runs `tx_rx_task_io_uring` on a thread; fails if it ends within 500 ms (it blocks
    /// for as long as it runs).
    #[cfg(feature = "io-uring")]
    pub fn spawn(iface: &str, tx: PduTx<'static>, rx: PduRx<'static>) -> Result<(), String> {
        let (done, result) = std::sync::mpsc::channel();
        let name = iface.to_string();
        std::thread::Builder::new()
            .name("ethercat-io-uring".into())
            .spawn(move || {
                let r = ethercrab::std::tx_rx_task_io_uring(&name, tx, rx).map(|_| ());
                let _ = done.send(r);
            })
            .map_err(|e| e.to_string())?;
        match result.recv_timeout(std::time::Duration::from_millis(500)) {
            Err(_) => Ok(()),
            Ok(Ok(())) => Err("the io_uring transport ended at once".into()),
            Ok(Err(e)) => match e.raw_os_error() {
                Some(libc::EPERM | libc::EACCES | libc::ENOSYS | libc::EOPNOTSUPP) => Err(format!(
                    "io_uring is unavailable on this machine (blocked or not built into the kernel): {e}"
                )),
                _ if e.kind() == std::io::ErrorKind::PermissionDenied => Err(format!(
                    "cannot open a raw socket on `{iface}` (needs CAP_NET_RAW): {e}"
                )),
                _ => Err(format!("io_uring transport on `{iface}`: {e}")),
            },
        }
    }

    /// Without the feature: a clear error.
    #[cfg(not(feature = "io-uring"))]
    pub fn spawn(_iface: &str, _tx: PduTx<'static>, _rx: PduRx<'static>) -> Result<(), String> {
        Err("built without io_uring: run with `--features io-uring`".into())
    }
}

/// Answers every EtherCAT frame arriving on `socket` until `stop`; returns how many.
fn serve(socket: raw::Socket, segment: &Mutex<Segment>, stop: &AtomicBool) -> u64 {
    let mut buf = vec![0u8; 2048];
    let mut served = 0;
    while !stop.load(Ordering::Acquire) {
        let Some(len) = socket.receive(&mut buf) else {
            continue;
        };
        let frame = &mut buf[..len];
        let answered = segment
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .process_frame(frame);
        if answered && socket.send(frame) {
            served += 1;
        }
    }
    served
}

/// A minimal `AF_PACKET` raw socket bound to one interface and the EtherCAT ethertype.
mod raw {
    use std::ffi::CString;

    const ETH_P_ETHERCAT: u16 = 0x88A4;

    /// An open raw socket (closed on drop).
    pub struct Socket {
        fd: libc::c_int,
        ifindex: libc::c_int,
    }

    impl Socket {
        /// Opens and binds; a 100 ms receive timeout lets the server see its stop flag.
        pub fn open(iface: &str) -> Result<Socket, String> {
            let name = CString::new(iface).map_err(|_| format!("interface name `{iface}`"))?;
            // SAFETY: plain libc calls on a string we own; results are checked.
            unsafe {
                let ifindex = libc::if_nametoindex(name.as_ptr()) as libc::c_int;
                if ifindex == 0 {
                    return Err(format!("no network interface `{iface}`"));
                }
                let proto = ETH_P_ETHERCAT.to_be() as libc::c_int;
                let fd = libc::socket(libc::AF_PACKET, libc::SOCK_RAW, proto);
                if fd < 0 {
                    return Err(format!(
                        "cannot open a raw socket on `{iface}` (needs CAP_NET_RAW): {}",
                        std::io::Error::last_os_error()
                    ));
                }
                let socket = Socket { fd, ifindex };
                let mut addr: libc::sockaddr_ll = std::mem::zeroed();
                addr.sll_family = libc::AF_PACKET as u16;
                addr.sll_protocol = ETH_P_ETHERCAT.to_be();
                addr.sll_ifindex = ifindex;
                let r = libc::bind(
                    fd,
                    &addr as *const libc::sockaddr_ll as *const libc::sockaddr,
                    std::mem::size_of::<libc::sockaddr_ll>() as u32,
                );
                if r < 0 {
                    return Err(format!(
                        "cannot bind a raw socket to `{iface}`: {}",
                        std::io::Error::last_os_error()
                    ));
                }
                let timeout = libc::timeval {
                    tv_sec: 0,
                    tv_usec: 100_000,
                };
                libc::setsockopt(
                    fd,
                    libc::SOL_SOCKET,
                    libc::SO_RCVTIMEO,
                    &timeout as *const libc::timeval as *const libc::c_void,
                    std::mem::size_of::<libc::timeval>() as u32,
                );
                Ok(socket)
            }
        }

        /// The next incoming EtherCAT frame (not our own outgoing ones), or `None` on the
        /// timeout.
        pub fn receive(&self, buf: &mut [u8]) -> Option<usize> {
            // SAFETY: `buf` and `addr` outlive the call; lengths are theirs.
            unsafe {
                let mut addr: libc::sockaddr_ll = std::mem::zeroed();
                let mut len = std::mem::size_of::<libc::sockaddr_ll>() as libc::socklen_t;
                let n = libc::recvfrom(
                    self.fd,
                    buf.as_mut_ptr() as *mut libc::c_void,
                    buf.len(),
                    0,
                    &mut addr as *mut libc::sockaddr_ll as *mut libc::sockaddr,
                    &mut len,
                );
                if n <= 0 || addr.sll_pkttype == libc::PACKET_OUTGOING {
                    return None;
                }
                Some(n as usize)
            }
        }

        /// Sends one frame out of the interface; whether it went out whole.
        pub fn send(&self, frame: &[u8]) -> bool {
            // SAFETY: `frame` and `addr` outlive the call.
            unsafe {
                let mut addr: libc::sockaddr_ll = std::mem::zeroed();
                addr.sll_family = libc::AF_PACKET as u16;
                addr.sll_protocol = ETH_P_ETHERCAT.to_be();
                addr.sll_ifindex = self.ifindex;
                if frame.len() < 14 {
                    return false;
                }
                addr.sll_halen = 6;
                addr.sll_addr[..6].copy_from_slice(&frame[..6]);
                let n = libc::sendto(
                    self.fd,
                    frame.as_ptr() as *const libc::c_void,
                    frame.len(),
                    0,
                    &addr as *const libc::sockaddr_ll as *const libc::sockaddr,
                    std::mem::size_of::<libc::sockaddr_ll>() as u32,
                );
                n == frame.len() as isize
            }
        }
    }

    impl Drop for Socket {
        fn drop(&mut self) {
            // SAFETY: `fd` is ours and closed once.
            unsafe {
                libc::close(self.fd);
            }
        }
    }
}
