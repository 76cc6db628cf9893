//! The runtime's real EtherCAT path — `taut_runtime::ethercat::bring_up` and
//! `EthercatIo` over ethercrab — against the emulated paper segment of `taut-ecemu`
//! (4 × EPOS4, EK1100, 4 × EL3356) served in-process, with the simulated plant behind the
//! drives and load cells: bring-up and mapping read-back, the drives' enable sequence
//! through the supervisor, and fault injection (a device that stops answering, a drive
//! fault, a stale load cell, a lost frame, cycle overruns), each ending in the supervisor's
//! fault reaction within 10 ms of simulated time and logged with its cause. The closed-loop
//! trajectory over this path is `runner_emulated.rs` (the runner itself).
//!
//! Time is the segment's simulated clock: every cycle starts 1 ms after the previous one
//! (later if an injected delay made it overrun); ethercrab's own timeouts are wall-clock
//! and generous (`generous_timeouts`), and nothing here asserts wall-clock timing.

mod common;

#[path = "../examples/emulated.rs"]
#[allow(dead_code)]
mod emulated;

use ethercrab::MainDevice;
use futures_lite::future::block_on;
use taut_core::control::Measurements;
use taut_ecemu::{Segment, SimClock, Timing, Transport};
use taut_runtime::ethercat::{BringUpReport, EthercatIo, Hardware, bring_up};
use taut_runtime::io::{self, Command, Exchange, Health, Io, MAX_DEVICES};
use taut_runtime::supervisor::{
    self, Check, Config, CycleReport, FaultRecord, LoadCell, Outputs, State, Supervisor, Wkc,
};
use taut_sim::Scenario;
use taut_sim::plant::Plant;

const M: usize = 4;
const PERIOD_NS: u64 = 1_000_000;
const START_NS: u64 = 1_000_000_000;

/// A brought-up bus with its supervisor.
struct Rig {
    transport: Transport,
    clock: SimClock,
    io: EthercatIo<'static, M>,
    sup: Supervisor<M>,
    next_start: u64,
    measured: Measurements<M>,
    health: Health<M>,
    faults: Vec<FaultRecord>,
    report: BringUpReport,
}

impl Rig {
    fn new() -> Rig {
        let scenario = Scenario::load(&common::scenario_path("config1-circle-s1")).unwrap();
        let robot = scenario.robot.clone();
        let hw_path = common::root().join("robots/hardware/paper-config1.hardware.toml");
        let hardware = Hardware::load(&hw_path, &robot).expect("hardware file");
        let home = robot.home_coordinates();
        let plant = Plant::new(&robot, &home, scenario.limits, &scenario.plant).unwrap();
        // The encoders are zeroed on the description's lengths at home (what the
        // controller's model believes), as `taut run` does; the plant's own geometry may
        // differ by the scenario's mismatch.
        let lengths = taut_model::kinematics::lengths(&robot, &home);
        let home_lengths: [f64; M] = std::array::from_fn(|i| lengths[i]);

        let clock = SimClock::new(START_NS);
        let mut segment = Segment::paper(clock.clone());
        segment.set_timing(Timing {
            frame_ns: 5_000,
            cycle_ns: 0,
        });
        let (app, _truth) = emulated::PlantApp::new(plant, &robot, &hardware);
        segment.set_application(Box::new(app));
        let (transport, md) = emulated::connect(segment, &clock).expect("in-process bus");
        let md: &'static MainDevice<'static> = Box::leak(Box::new(md));
        let options = emulated::bring_up_options(PERIOD_NS);
        let io = block_on(bring_up::<M>(md, &hardware, &robot, home_lengths, &options))
            .expect("bring-up");
        let report = io.report().clone();
        let mut config = Config::new(scenario.limits.u_min, scenario.limits.u_max, PERIOD_NS);
        config.period_ns = PERIOD_NS;
        config.validate().expect("supervisor config");
        let now = clock.now_ns();
        let sup = Supervisor::<M>::new(config, now).expect("supervisor");
        Rig {
            transport,
            clock,
            io,
            sup,
            next_start: now + PERIOD_NS,
            measured: Measurements {
                lengths: home_lengths,
                cable_rates: [0.0; M],
                forces: [0.0; M],
            },
            health: Health::default(),
            faults: Vec::new(),
            report,
        }
    }

    /// One cycle on the simulated clock: exchange, supervisor, command. Returns the
    /// cycle's start time and the supervisor's outputs.
    fn cycle(&mut self) -> (u64, Outputs<M>) {
        let start = self.next_start.max(self.clock.now_ns());
        self.clock.advance_to(start);
        let late_ns = start - self.next_start;
        self.io
            .read(&mut self.measured, &mut self.health)
            .expect("read");
        let duration = self.clock.now_ns() - start;
        let h = &self.health;
        let exchange = if h.exchange == Exchange::Ok {
            Wkc {
                expected: h.wkc_expected,
                actual: h.wkc,
            }
        } else {
            Wkc {
                expected: h.wkc_expected.max(1),
                actual: 0,
            }
        };
        let mut al = [supervisor::AlState::Unknown(0); MAX_DEVICES];
        let devices = h.devices.min(MAX_DEVICES);
        for (slot, &s) in al.iter_mut().zip(h.al_states.iter()).take(devices) {
            *slot = s;
        }
        let exchanges = [exchange];
        let report = CycleReport {
            time_ns: start,
            cycle_duration_ns: duration,
            overran: late_ns + duration > PERIOD_NS,
            exchanges: &exchanges,
            al_states: &al[..devices],
            statuswords: h.statusword,
            load_cells: std::array::from_fn(|i| LoadCell {
                status: h.load_cell_status[i],
                force: self.measured.forces[i],
            }),
            commanded_speed: [0.0; M],
            measured_speed: self.measured.cable_rates,
            model: None,
        };
        let out = *self.sup.step(&report);
        self.faults.extend(self.sup.drain_faults());
        self.io
            .write(&Command {
                cable_speed: out.cable_speed,
                controlword: out.controlwords,
            })
            .expect("write");
        self.next_start = start + PERIOD_NS;
        (start, out)
    }

    /// Cycles until the supervisor is Running; returns how many.
    fn start(&mut self) -> usize {
        for n in 1..=200 {
            if self.cycle().1.state == State::Running {
                return n;
            }
        }
        panic!(
            "not running after 200 cycles: {:?}, faults {:?}",
            self.sup.state(),
            self.faults
        );
    }

    fn segment(&self) -> std::sync::MutexGuard<'_, Segment> {
        self.transport.lock()
    }
}

#[test]
fn bring_up_reads_back_the_mapping_and_exchanges_in_op() {
    let mut rig = Rig::new();
    let r = &rig.report;
    let names: Vec<&str> = r.identities.iter().map(|(n, _, _)| n.as_str()).collect();
    assert_eq!(
        names,
        [
            "EPOS4", "EPOS4", "EPOS4", "EPOS4", "EK1100", "EL3356", "EL3356", "EL3356", "EL3356"
        ]
    );
    assert!(
        r.identities[..4]
            .iter()
            .all(|&(_, v, p)| (v, p) == (0xFB, 0x6350_0000))
    );
    assert_eq!((r.identities[4].1, r.identities[4].2), (2, 0x044C_2C52));
    assert!(
        r.identities[5..]
            .iter()
            .all(|&(_, v, p)| (v, p) == (2, 0x0D1C_3052))
    );
    assert_eq!(
        r.pdi,
        [
            (10, 6),
            (10, 6),
            (10, 6),
            (10, 6),
            (0, 0),
            (6, 2),
            (6, 2),
            (6, 2),
            (6, 2)
        ]
    );
    assert!(r.dc);
    assert_eq!(r.wkc_expected, 24);
    // The encoders were zeroed on real positions (the drives latch inputs in SAFE-OP).
    assert!(r.count_zero.iter().all(|&c| c > 0), "{:?}", r.count_zero);
    // Every drive's configuration, read back after the writes.
    for drive in 0..4 {
        let value = |index: u16, sub: u8| {
            r.readback
                .iter()
                .find(|x| x.position == drive && x.index == index && x.sub == sub)
                .map(|x| x.value)
        };
        assert_eq!(value(0x6060, 0), Some(9), "drive {drive}: CSV");
        assert_eq!(value(0x1600, 0), Some(2));
        assert_eq!(value(0x1600, 1), Some(0x6040_0010));
        assert_eq!(value(0x1600, 2), Some(0x60FF_0020));
        assert_eq!(value(0x1A00, 0), Some(3));
        assert_eq!(value(0x1A00, 1), Some(0x6041_0010));
        assert_eq!(value(0x1A00, 2), Some(0x6064_0020));
        assert_eq!(value(0x1A00, 3), Some(0x606C_0020));
        assert_eq!(value(0x1C12, 0), Some(1));
        assert_eq!(value(0x1C12, 1), Some(0x1600));
        assert_eq!(value(0x1C13, 1), Some(0x1A00));
        assert_eq!(value(0x60A9, 0), Some(0xFDB4_4700));
    }
    // The emulated devices agree.
    {
        let seg = rig.segment();
        for k in 0..9 {
            let d = seg.device(k).unwrap();
            assert_eq!(d.al_state(), 8, "device {k} in OP");
            assert_eq!(d.al_error(), None);
        }
        assert_eq!(seg.device(0).unwrap().pdi_sizes(), (10, 6));
        assert_eq!(seg.device(5).unwrap().pdi_sizes(), (6, 2));
    }
    // Cyclic exchange: the full working counter, every device in OP, forces from the
    // plant's pretension through the EL3356 scaling.
    for _ in 0..10 {
        rig.cycle();
        assert_eq!(rig.health.exchange, Exchange::Ok);
        assert_eq!(rig.health.wkc, 24);
        assert!(
            rig.health.al_states[..9]
                .iter()
                .all(|s| *s == io::AlState::Op)
        );
        assert!(rig.health.dc_time.is_some());
    }
    for f in rig.measured.forces {
        assert!((10.0..130.0).contains(&f), "pretension {f} N");
    }
    assert!(rig.faults.is_empty(), "{:?}", rig.faults);
}

#[test]
fn enable_sequence_through_the_supervisor_then_clean_cycles() {
    let mut rig = Rig::new();
    let n = rig.start();
    assert!(n <= 20, "Running after {n} cycles");
    for sw in rig.health.statusword {
        assert_eq!(sw & 0x6F, 0x27, "operation enabled: {sw:#06x}");
    }
    {
        let seg = rig.segment();
        for k in 0..4 {
            assert_eq!(
                seg.device(k).unwrap().drive().unwrap().state,
                taut_ecemu::Cia402::OperationEnabled
            );
        }
    }
    for _ in 0..500 {
        let (_, out) = rig.cycle();
        assert_eq!(out.state, State::Running);
        assert_eq!(rig.health.wkc, 24);
    }
    assert!(rig.faults.is_empty(), "{:?}", rig.faults);
}

/// Runs `rig` to Running and 20 clean cycles, then calls `fault` with the segment before
/// each further cycle (its cycle index, 0 first) and returns (time from the first call to
/// the first cycle in the fault reaction, the state then, the logged faults).
fn inject(
    rig: &mut Rig,
    mut fault: impl FnMut(&mut Segment, u32),
) -> (u64, State, Vec<FaultRecord>) {
    rig.start();
    for _ in 0..20 {
        assert_eq!(rig.cycle().1.state, State::Running);
    }
    assert!(rig.faults.is_empty(), "{:?}", rig.faults);
    let t_fault = rig.next_start;
    for k in 0..30 {
        fault(&mut rig.segment(), k);
        let (start, out) = rig.cycle();
        if out.state.is_fault_reaction() {
            let faults = std::mem::take(&mut rig.faults);
            eprintln!(
                "reaction {:?} {} ns after the fault; logged: {:?}",
                out.state,
                start - t_fault,
                faults
            );
            return (start - t_fault, out.state, faults);
        }
    }
    panic!("no fault reaction; state {:?}", rig.sup.state());
}

/// The hold is decided in the cycle `latency` ns after the fault and goes out with the
/// next frame, one period later: both within 10 ms of simulated time.
fn assert_hold_in_time(latency: u64) {
    assert!(
        latency + PERIOD_NS <= supervisor::MAX_HOLD_LATENCY_NS,
        "hold on the bus {} ns after the fault",
        latency + PERIOD_NS
    );
}

fn logged(faults: &[FaultRecord], check: Check) -> bool {
    faults.iter().any(|f| f.cause.check() == check)
}

#[test]
fn silent_device_drops_the_working_counter_and_holds() {
    let mut rig = Rig::new();
    let (latency, state, faults) = inject(&mut rig, |s, _| s.set_silent(6, true));
    assert_hold_in_time(latency);
    assert!(matches!(state, State::SafeHold { .. }), "{state:?}");
    assert!(logged(&faults, Check::WorkingCounter), "{faults:?}");
    assert_eq!(rig.health.wkc, 21, "EL3356 at position 6 no longer counts");
}

#[test]
fn drive_fault_holds() {
    let mut rig = Rig::new();
    let (latency, state, faults) = inject(&mut rig, |s, k| {
        if k == 0 {
            assert!(s.fault_drive(2, 0x8611, true));
        }
    });
    assert_hold_in_time(latency);
    assert!(matches!(state, State::SafeHold { .. }), "{state:?}");
    assert!(logged(&faults, Check::DriveFault), "{faults:?}");
    assert_ne!(rig.health.statusword[2] & 0x0008, 0, "fault bit");
}

#[test]
fn stale_load_cell_holds() {
    let mut rig = Rig::new();
    let (latency, state, faults) = inject(&mut rig, |s, _| {
        assert!(s.freeze_load_cell(7, true));
    });
    assert_hold_in_time(latency);
    assert!(matches!(state, State::SafeHold { .. }), "{state:?}");
    assert!(logged(&faults, Check::LoadCellStale), "{faults:?}");
}

#[test]
fn device_leaving_op_holds() {
    let mut rig = Rig::new();
    let (latency, state, faults) = inject(&mut rig, |s, k| {
        if k == 0 {
            assert!(s.set_al_error(1, 4, 0x001A));
        }
    });
    assert_hold_in_time(latency);
    assert!(matches!(state, State::SafeHold { .. }), "{state:?}");
    assert!(logged(&faults, Check::AlState), "{faults:?}");
}

#[test]
fn lost_frame_is_a_lost_exchange() {
    let mut rig = Rig::new();
    let (latency, state, faults) = inject(&mut rig, |s, k| {
        if k == 0 {
            s.drop_cyclic_frames(1)
        }
    });
    assert_hold_in_time(latency);
    // A lost frame starts the safe hold like any other fault (not Disabling at once).
    assert!(
        matches!(
            state,
            State::SafeHold {
                cause: supervisor::Cause::BusLost { .. },
                ..
            }
        ),
        "{state:?}"
    );
    assert!(logged(&faults, Check::BusLost), "{faults:?}");
    // The bus itself is fine again in the next cycle, and the hold keeps running on it.
    let (_, out) = rig.cycle();
    assert_eq!(rig.health.exchange, Exchange::Ok);
    assert_eq!(rig.health.wkc, 24);
    assert!(
        matches!(out.state, State::SafeHold { .. }),
        "{:?}",
        out.state
    );
    assert!(
        out.force_trusted.iter().all(|&t| t),
        "{:?}",
        out.force_trusted
    );
}

#[test]
fn overruns_hold() {
    let mut rig = Rig::new();
    // Every exchange from now on takes 1.5 ms of simulated time (a 1 ms period): the
    // supervisor tolerates two overruns in a row, the third is a fault.
    let (latency, state, faults) = inject(&mut rig, |s, _| s.inject_delay(1_500_000));
    assert_hold_in_time(latency);
    assert!(matches!(state, State::SafeHold { .. }), "{state:?}");
    assert!(logged(&faults, Check::Overrun), "{faults:?}");
}
