//! ethercrab's MainDevice against the emulated paper segment, through the in-process
//! transport: discovery, PRE-OP, SDO, PDO mapping, OP, cyclic exchange (with and without
//! distributed clocks) and the CiA 402 drives through process data.

use ethercrab::error::{Error, MailboxError};
use ethercrab::subdevice_group::DcConfiguration;
use ethercrab::{DcSync, MainDevice, MainDeviceConfig, PduStorage, RetryBehaviour, Timeouts};
use futures_lite::future::block_on;
use std::sync::{Arc, Mutex};
use std::time::Duration;
use taut_ecemu::{Segment, SimClock, Transport, spawn_in_process};

const MAX_SUBDEVICES: usize = 16;
const MAX_PDI: usize = 256;
type Storage = PduStorage<16, { PduStorage::element_size(1100) }>;

fn timeouts() -> Timeouts {
    Timeouts {
        state_transition: Duration::from_secs(30),
        pdu: Duration::from_millis(500),
        eeprom: Duration::from_secs(2),
        wait_loop_delay: Duration::from_millis(1),
        mailbox_echo: Duration::from_secs(2),
        mailbox_response: Duration::from_secs(5),
    }
}

struct Bench {
    md: &'static MainDevice<'static>,
    transport: Transport,
    clock: SimClock,
}

fn bench() -> Bench {
    let storage: &'static Storage = Box::leak(Box::new(Storage::new()));
    let (tx, rx, pdu_loop) = storage.try_split().expect("split once");
    let clock = SimClock::new(1_000_000_000);
    let segment = Arc::new(Mutex::new(Segment::paper(clock.clone())));
    let transport = spawn_in_process(segment, tx, rx);
    let md = Box::leak(Box::new(MainDevice::new(
        pdu_loop,
        timeouts(),
        MainDeviceConfig {
            dc_static_sync_iterations: 500,
            retry_behaviour: RetryBehaviour::None,
        },
    )));
    Bench {
        md,
        transport,
        clock,
    }
}

const EPOS4_RX: [u32; 2] = [0x6040_0010, 0x60FF_0020];
const EPOS4_TX: [u32; 3] = [0x6041_0010, 0x6064_0020, 0x606C_0020];

/// The runtime's mapping of an EPOS4 (CiA 301 order).
async fn remap_epos4(sd: &ethercrab::SubDeviceRef<'_, &ethercrab::SubDevice>) -> Result<(), Error> {
    sd.sdo_write(0x6060, 0, 9i8).await?;
    sd.sdo_write(0x1C12, 0, 0u8).await?;
    sd.sdo_write(0x1600, 0, 0u8).await?;
    for (k, m) in EPOS4_RX.iter().enumerate() {
        sd.sdo_write(0x1600, k as u8 + 1, *m).await?;
    }
    sd.sdo_write(0x1600, 0, EPOS4_RX.len() as u8).await?;
    sd.sdo_write(0x1C12, 1, 0x1600u16).await?;
    sd.sdo_write(0x1C12, 0, 1u8).await?;
    sd.sdo_write(0x1C13, 0, 0u8).await?;
    sd.sdo_write(0x1A00, 0, 0u8).await?;
    for (k, m) in EPOS4_TX.iter().enumerate() {
        sd.sdo_write(0x1A00, k as u8 + 1, *m).await?;
    }
    sd.sdo_write(0x1A00, 0, EPOS4_TX.len() as u8).await?;
    sd.sdo_write(0x1C13, 1, 0x1A00u16).await?;
    sd.sdo_write(0x1C13, 0, 1u8).await?;
    sd.sdo_write(0x60A9, 0, 0xFDB4_4700u32).await?;
    Ok(())
}

#[test]
fn discovery_identities_pre_op_and_sdo() {
    let b = bench();
    block_on(async {
        let group =
            b.md.init_single_group::<MAX_SUBDEVICES, MAX_PDI>(|| 0)
                .await
                .expect("init");
        assert_eq!(group.len(), 9);
        let expect = [
            ("EPOS4", 0xFB, 0x6350_0000),
            ("EPOS4", 0xFB, 0x6350_0000),
            ("EPOS4", 0xFB, 0x6350_0000),
            ("EPOS4", 0xFB, 0x6350_0000),
            ("EK1100", 2, 0x044C_2C52),
            ("EL3356", 2, 0x0D1C_3052),
            ("EL3356", 2, 0x0D1C_3052),
            ("EL3356", 2, 0x0D1C_3052),
            ("EL3356", 2, 0x0D1C_3052),
        ];
        for (k, (sd, (name, vendor, product))) in group.iter(b.md).zip(expect).enumerate() {
            assert_eq!(sd.name(), name, "device {k}");
            assert_eq!(sd.identity().vendor_id, vendor);
            assert_eq!(sd.identity().product_id, product);
            assert_eq!(sd.configured_address(), 0x1000 + k as u16);
            let (state, _code) = sd.status().await.expect("status");
            assert_eq!(state, ethercrab::SubDeviceState::PreOp);
        }
        {
            let seg = b.transport.lock();
            for k in 0..9 {
                assert_eq!(seg.device(k).unwrap().al_state(), 2, "device {k} in PRE-OP");
            }
        }
        let epos = group.subdevice(b.md, 0).unwrap();
        let desc = epos.description().await.expect("description");
        assert!(desc.unwrap().starts_with("EPOS4 Compact"));
        // Upload: identity, device type; download and read back.
        assert_eq!(epos.sdo_read::<u32>(0x1018, 1).await.unwrap(), 0xFB);
        assert_eq!(epos.sdo_read::<u32>(0x1018, 2).await.unwrap(), 0x6350_0000);
        assert_eq!(epos.sdo_read::<u32>(0x1018, 4).await.unwrap(), 0x4000);
        assert_eq!(epos.sdo_read::<u32>(0x1000, 0).await.unwrap(), 0x0002_0192);
        epos.sdo_write(0x6060, 0, 9i8).await.unwrap();
        assert_eq!(epos.sdo_read::<i8>(0x6060, 0).await.unwrap(), 9);
        epos.sdo_write(0x60A9, 0, 0xFDB4_4700u32).await.unwrap();
        assert_eq!(epos.sdo_read::<u32>(0x60A9, 0).await.unwrap(), 0xFDB4_4700);
        // Normal (non-expedited) upload of a string longer than 4 bytes.
        let name = epos.sdo_read::<[u8; 5]>(0x1008, 0).await.unwrap();
        assert_eq!(&name, b"EPOS4");
        // Aborts.
        match epos.sdo_write(0x1000, 0, 1u32).await {
            Err(Error::Mailbox(MailboxError::Aborted { code, .. })) => {
                assert_eq!(u32::from(code), 0x0601_0002)
            }
            other => panic!("expected an abort, got {other:?}"),
        }
        assert!(epos.sdo_read::<u32>(0x2345, 0).await.is_err());
        assert!(
            epos.sdo_write(0x6060, 0, 77i8).await.is_err(),
            "mode 77 out of range"
        );
        // Mapping a TxPDO object into an RxPDO is refused.
        assert!(epos.sdo_write(0x1600, 1, 0x6041_0010u32).await.is_err());
        // The EL3356 has CoE too; the EK1100 has no mailbox.
        let cell = group.subdevice(b.md, 5).unwrap();
        assert_eq!(cell.sdo_read::<u32>(0x1018, 2).await.unwrap(), 0x0D1C_3052);
        assert_eq!(cell.sdo_read::<u16>(0x1C13, 2).await.unwrap(), 0x1A01);
        let coupler = group.subdevice(b.md, 4).unwrap();
        assert!(coupler.sdo_read::<u32>(0x1018, 1).await.is_err());
    });
    b.transport.stop();
}

#[test]
fn mapping_by_sdo_sets_pdi_sizes_and_2000_cycles_in_op() {
    let b = bench();
    block_on(async {
        let group =
            b.md.init_single_group::<MAX_SUBDEVICES, MAX_PDI>(|| 0)
                .await
                .expect("init");
        // Drives 0–2 get the runtime's mapping, drive 3 keeps its default (13 out, 13 in).
        for sd in group.iter(b.md).take(3) {
            remap_epos4(&sd).await.expect("remap");
        }
        let readback = group.subdevice(b.md, 1).unwrap();
        assert_eq!(readback.sdo_read::<u8>(0x1600, 0).await.unwrap(), 2);
        assert_eq!(
            readback.sdo_read::<u32>(0x1600, 2).await.unwrap(),
            0x60FF_0020
        );
        assert_eq!(
            readback.sdo_read::<u32>(0x1A00, 3).await.unwrap(),
            0x606C_0020
        );
        assert_eq!(readback.sdo_read::<u16>(0x1C13, 1).await.unwrap(), 0x1A00);
        let group = group.into_pre_op_pdi(b.md).await.expect("PDI");
        let sizes: Vec<(usize, usize)> = group
            .iter(b.md)
            .map(|sd| {
                let io = sd.io_raw();
                (io.inputs().len(), io.outputs().len())
            })
            .collect();
        assert_eq!(
            sizes,
            vec![
                (10, 6),
                (10, 6),
                (10, 6),
                (13, 13),
                (0, 0),
                (6, 2),
                (6, 2),
                (6, 2),
                (6, 2)
            ]
        );
        let group = group.into_safe_op(b.md).await.expect("SAFE-OP");
        let group = group.request_into_op(b.md).await.expect("OP request");
        let mut n = 0;
        loop {
            let r = group.tx_rx(b.md).await.expect("tx_rx");
            n += 1;
            if r.all_op() {
                break;
            }
            assert!(n < 100, "not in OP after 100 cycles");
        }
        let expected_wkc = 8 * 3;
        let mut last_toggle = None;
        let mut toggles = 0;
        for cycle in 0..2000u32 {
            b.clock.advance(1_000_000);
            // CiA 402 enable sequence on drive 0, then a speed.
            {
                let sd = group.subdevice(b.md, 0).unwrap();
                let mut out = sd.outputs_raw_mut();
                let cw: u16 = match cycle {
                    0..=9 => 0x0000,
                    10..=19 => 0x0006,
                    20..=29 => 0x0007,
                    _ => 0x000F,
                };
                out[0..2].copy_from_slice(&cw.to_le_bytes());
                out[2..6].copy_from_slice(&600_000i32.to_le_bytes()); // 600 rpm in 0.001 rpm
            }
            let r = group.tx_rx(b.md).await.expect("tx_rx");
            assert_eq!(r.working_counter, expected_wkc, "cycle {cycle}");
            assert!(r.all_op());
            let sd = group.subdevice(b.md, 5).unwrap();
            let status = u16::from_le_bytes([sd.inputs_raw()[0], sd.inputs_raw()[1]]);
            let t = status & 0x8000 != 0;
            if last_toggle.is_some_and(|l| l != t) {
                toggles += 1;
            }
            last_toggle = Some(t);
        }
        assert!(
            toggles >= 1990,
            "load-cell toggle flips every cycle: {toggles}"
        );
        {
            let sd = group.subdevice(b.md, 0).unwrap();
            let i = sd.inputs_raw();
            let sw = u16::from_le_bytes([i[0], i[1]]);
            assert_eq!(sw & 0x6F, 0x27, "operation enabled, statusword {sw:#06x}");
            let pos = i32::from_le_bytes([i[2], i[3], i[4], i[5]]);
            let vel = i32::from_le_bytes([i[6], i[7], i[8], i[9]]);
            assert_eq!(vel, 600_000);
            // 600 rpm = 10 rev/s = 20480 counts/s for ~1.97 s.
            let expect = 20_480.0 * (2000.0 - 31.0) * 1e-3;
            assert!(
                (f64::from(pos) - expect).abs() < 100.0,
                "position {pos}, expected about {expect}"
            );
            let sd = group.subdevice(b.md, 5).unwrap();
            let i = sd.inputs_raw();
            assert_eq!(i32::from_le_bytes([i[2], i[3], i[4], i[5]]), 60_000);
        }
        let g = group.into_safe_op(b.md).await.expect("OP → SAFE-OP");
        let g = g.into_pre_op(b.md).await.expect("SAFE-OP → PRE-OP");
        g.into_init(b.md).await.expect("PRE-OP → INIT");
    });
    b.transport.stop();
}

#[test]
fn distributed_clocks_and_2000_cycles_with_tx_rx_dc() {
    let b = bench();
    taut_ecemu::install_thread_clock(&b.clock);
    block_on(async {
        let mut group =
            b.md.init_single_group::<MAX_SUBDEVICES, MAX_PDI>(taut_ecemu::thread_clock_now)
                .await
                .expect("init");
        for sd in group.iter(b.md).take(4) {
            remap_epos4(&sd).await.expect("remap");
        }
        for (k, mut sd) in group.iter_mut(b.md).enumerate() {
            assert!(sd.dc_support().any());
            if k != 4 {
                sd.set_dc_sync(DcSync::Sync0);
            }
        }
        let group = group.into_pre_op_pdi(b.md).await.expect("PDI");
        for _ in 0..200 {
            b.clock.advance(1_000_000);
            group.tx_rx_sync_system_time(b.md).await.expect("sync");
        }
        let group = group
            .configure_dc_sync(
                b.md,
                DcConfiguration {
                    start_delay: Duration::from_millis(100),
                    sync0_period: Duration::from_millis(1),
                    sync0_shift: Duration::from_micros(500),
                },
            )
            .await
            .expect("DC sync");
        let group = group.into_safe_op(b.md).await.expect("SAFE-OP");
        let group = group.request_into_op(b.md).await.expect("OP");
        let mut last = None;
        let mut in_op = false;
        for cycle in 0..2100u32 {
            b.clock.advance(1_000_000);
            let r = group.tx_rx_dc(b.md).await.expect("tx_rx_dc");
            if !in_op {
                in_op = r.all_op();
                continue;
            }
            assert_eq!(r.working_counter, 24, "cycle {cycle}");
            let t = r.extra.dc_system_time;
            // ethercrab set the offsets from the simulated clock: DC time is that clock
            // (plus the few frames between the latch and the offset computation).
            let lead = t as i64 - b.clock.now_ns() as i64;
            assert!(
                (0..1_000_000).contains(&lead),
                "DC time leads the clock by {lead} ns"
            );
            if let Some(l) = last {
                let d = t as i64 - l as i64;
                assert!(
                    (d - 1_000_000).abs() < 2_000,
                    "DC time step {d} ns at {cycle}"
                );
            }
            last = Some(t);
        }
        assert!(in_op);
        // Every DC clock agrees with the reference within a few hundred ns.
        let seg = b.transport.lock();
        let now = seg.clock().now_ns();
        let reference = seg.device(0).unwrap().dc().system(now) as i64;
        for k in 1..9 {
            let s = seg.device(k).unwrap().dc().system(now + 500 * k as u64) as i64;
            let delay = i64::from(seg.device(k).unwrap().dc().delay);
            assert!(
                (s - reference - delay).abs() < 500,
                "device {k}: {} ns off",
                s - reference - delay
            );
        }
        // SYNC0 configured on the drives and terminals, not on the coupler.
        for k in 0..9 {
            let active = seg.device(k).unwrap().register(0x0981, 1)[0];
            assert_eq!(active, if k == 4 { 0 } else { 0x03 }, "device {k}");
        }
    });
    b.transport.stop();
}
