//! The ESC core at the datagram level, with hand-built frames through
//! `Segment::process_frame`: working counters and auto-increment, station addressing,
//! broadcast OR, SII reads, the AL state machine's refusals with their AL status codes,
//! FMMU logical mapping, FRMW, fault injection, and random garbage (no panic).

use taut_ecemu::{Segment, SimClock, SubDevice};

const APRD: u8 = 0x01;
const APWR: u8 = 0x02;
const FPRD: u8 = 0x04;
const FPWR: u8 = 0x05;
const BRD: u8 = 0x07;
const BWR: u8 = 0x08;
const LRD: u8 = 0x0A;
const LWR: u8 = 0x0B;
const LRW: u8 = 0x0C;
const FRMW: u8 = 0x0E;

struct Dg {
    cmd: u8,
    adp: u16,
    ado: u16,
    data: Vec<u8>,
}

fn dg(cmd: u8, adp: u16, ado: u16, data: &[u8]) -> Dg {
    Dg {
        cmd,
        adp,
        ado,
        data: data.to_vec(),
    }
}

fn frame(dgs: &[Dg]) -> Vec<u8> {
    let mut f = vec![0xFF; 6];
    f.extend_from_slice(&[0x10; 6]);
    f.extend_from_slice(&0x88A4u16.to_be_bytes());
    let len: usize = dgs.iter().map(|d| 12 + d.data.len()).sum();
    f.extend_from_slice(&((len as u16) | 0x1000).to_le_bytes());
    for (k, d) in dgs.iter().enumerate() {
        f.push(d.cmd);
        f.push(k as u8);
        f.extend_from_slice(&d.adp.to_le_bytes());
        f.extend_from_slice(&d.ado.to_le_bytes());
        let more = if k + 1 < dgs.len() { 0x8000 } else { 0 };
        f.extend_from_slice(&((d.data.len() as u16) | more).to_le_bytes());
        f.extend_from_slice(&[0, 0]);
        f.extend_from_slice(&d.data);
        f.extend_from_slice(&[0, 0]);
    }
    f
}

/// (adp, data, wkc) of each datagram of a processed frame.
fn parse(f: &[u8]) -> Vec<(u16, Vec<u8>, u16)> {
    let mut out = Vec::new();
    let mut pos = 16;
    loop {
        let adp = u16::from_le_bytes([f[pos + 2], f[pos + 3]]);
        let flags = u16::from_le_bytes([f[pos + 6], f[pos + 7]]);
        let len = usize::from(flags & 0x7FF);
        let data = f[pos + 10..pos + 10 + len].to_vec();
        let wkc = u16::from_le_bytes([f[pos + 10 + len], f[pos + 11 + len]]);
        out.push((adp, data, wkc));
        pos += 12 + len;
        if flags & 0x8000 == 0 {
            return out;
        }
    }
}

fn run(seg: &mut Segment, dgs: &[Dg]) -> Vec<(u16, Vec<u8>, u16)> {
    let mut f = frame(dgs);
    assert!(seg.process_frame(&mut f));
    assert_eq!(f[6], 0x12, "source MAC marked by the first SubDevice");
    parse(&f)
}

fn one(seg: &mut Segment, d: Dg) -> (Vec<u8>, u16) {
    let r = run(seg, &[d]).remove(0);
    (r.1, r.2)
}

fn addressed_segment() -> Segment {
    let mut seg = Segment::paper(SimClock::new(1_000));
    for k in 0..9u16 {
        let (_, wkc) = one(
            &mut seg,
            dg(
                APWR,
                0u16.wrapping_sub(k),
                0x0010,
                &(0x1000 + k).to_le_bytes(),
            ),
        );
        assert_eq!(wkc, 1);
    }
    seg
}

#[test]
fn counting_addressing_and_broadcast() {
    let mut seg = Segment::paper(SimClock::new(1_000));
    let (_, wkc) = one(&mut seg, dg(BRD, 0, 0x0000, &[0]));
    assert_eq!(wkc, 9, "every device counts a BRD");
    let r = run(&mut seg, &[dg(APRD, 0, 0x0000, &[0])]);
    assert_eq!(
        r[0].0, 9,
        "auto-increment address incremented by every device"
    );
    assert_eq!(r[0].2, 1);
    let mut seg = addressed_segment();
    assert_eq!(seg.device(3).unwrap().station_address(), 0x1003);
    let (data, wkc) = one(&mut seg, dg(FPRD, 0x1003, 0x0010, &[0, 0]));
    assert_eq!((u16::from_le_bytes([data[0], data[1]]), wkc), (0x1003, 1));
    let (_, wkc) = one(&mut seg, dg(FPRD, 0x2222, 0x0010, &[0, 0]));
    assert_eq!(wkc, 0, "nobody has station address 0x2222");
    // BRD of the AL status ORs the states: all INIT.
    let (data, wkc) = one(&mut seg, dg(BRD, 0, 0x0130, &[0, 0]));
    assert_eq!((data[0], wkc), (0x01, 9));
    // A silent device does not count.
    seg.set_silent(2, true);
    let (_, wkc) = one(&mut seg, dg(BRD, 0, 0x0000, &[0]));
    assert_eq!(wkc, 8);
    seg.set_silent(2, false);
    // A dropped frame comes back unchanged and `false`.
    seg.drop_frames(1);
    let mut f = frame(&[dg(BRD, 0, 0x0000, &[0])]);
    let before = f.clone();
    assert!(!seg.process_frame(&mut f));
    assert_eq!(f, before);
    assert_eq!(seg.stats().dropped, 1);
}

#[test]
fn sii_reads_through_the_eeprom_interface() {
    let mut seg = addressed_segment();
    let words = seg.device(5).unwrap().eeprom().to_vec();
    for addr in [0x0000u16, 0x0008, 0x0040, 0x0044] {
        let mut req = vec![0x00, 0x01];
        req.extend_from_slice(&addr.to_le_bytes());
        req.extend_from_slice(&[0, 0]);
        let (_, wkc) = one(&mut seg, dg(FPWR, 0x1005, 0x0502, &req));
        assert_eq!(wkc, 1);
        let (ctl, _) = one(&mut seg, dg(FPRD, 0x1005, 0x0502, &[0, 0]));
        assert_eq!(u16::from_le_bytes([ctl[0], ctl[1]]) & 0x8000, 0, "not busy");
        assert_ne!(ctl[0] & 0x40, 0, "8-byte reads");
        let (data, _) = one(&mut seg, dg(FPRD, 0x1005, 0x0508, &[0; 8]));
        for k in 0..4 {
            let w = u16::from_le_bytes([data[2 * k], data[2 * k + 1]]);
            assert_eq!(w, words[usize::from(addr) + k]);
        }
    }
    // Vendor id and product code of the EL3356 at words 8 and 10.
    assert_eq!(words[8], 2);
    assert_eq!(
        u32::from(words[10]) | u32::from(words[11]) << 16,
        0x0D1C_3052
    );
}

fn al(seg: &mut Segment, station: u16, request: u16) -> (u8, u16) {
    one(seg, dg(FPWR, station, 0x0120, &request.to_le_bytes()));
    let (s, _) = one(seg, dg(FPRD, station, 0x0130, &[0; 6]));
    (s[0], u16::from_le_bytes([s[4], s[5]]))
}

fn sm(seg: &mut Segment, station: u16, n: u16, start: u16, len: u16, control: u8) {
    let mut d = start.to_le_bytes().to_vec();
    d.extend_from_slice(&len.to_le_bytes());
    d.extend_from_slice(&[control, 0, u8::from(len > 0), 0]);
    let (_, wkc) = one(seg, dg(FPWR, station, 0x0800 + 8 * n, &d));
    assert_eq!(wkc, 1);
}

fn fmmu(seg: &mut Segment, station: u16, n: u16, logical: u32, len: u16, phys: u16, rw: u8) {
    let mut d = logical.to_le_bytes().to_vec();
    d.extend_from_slice(&len.to_le_bytes());
    d.extend_from_slice(&[0, 7]);
    d.extend_from_slice(&phys.to_le_bytes());
    d.extend_from_slice(&[0, rw, 1, 0, 0, 0]);
    one(seg, dg(FPWR, station, 0x0600 + 16 * n, &d));
}

#[test]
fn al_state_machine_refuses_bad_configurations() {
    let mut seg = addressed_segment();
    let st = 0x1000; // an EPOS4
    // PRE-OP without mailbox sync managers: refused, error 0x0016.
    assert_eq!(al(&mut seg, st, 0x02), (0x11, 0x0016));
    // Without acknowledging, requests are ignored.
    assert_eq!(al(&mut seg, st, 0x02), (0x11, 0x0016));
    assert_eq!(al(&mut seg, st, 0x11), (0x01, 0x0000));
    // INIT → SAFE-OP directly: invalid state change.
    assert_eq!(al(&mut seg, st, 0x04), (0x11, 0x0011));
    assert_eq!(al(&mut seg, st, 0x11), (0x01, 0));
    sm(&mut seg, st, 0, 0x1000, 128, 0x26);
    sm(&mut seg, st, 1, 0x1080, 128, 0x22);
    assert_eq!(al(&mut seg, st, 0x02), (0x02, 0));
    // SAFE-OP without process-data sync managers: invalid output configuration.
    assert_eq!(al(&mut seg, st, 0x04), (0x12, 0x001D));
    assert_eq!(al(&mut seg, st, 0x12), (0x02, 0));
    // Output SM of the wrong size (the default RxPDO is 13 bytes).
    sm(&mut seg, st, 2, 0x1100, 12, 0x64);
    sm(&mut seg, st, 3, 0x1180, 13, 0x20);
    assert_eq!(al(&mut seg, st, 0x04), (0x12, 0x001D));
    assert_eq!(al(&mut seg, st, 0x12), (0x02, 0));
    sm(&mut seg, st, 2, 0x1100, 13, 0x64);
    // Right sizes but no FMMU: still refused.
    assert_eq!(al(&mut seg, st, 0x04), (0x12, 0x001D));
    assert_eq!(al(&mut seg, st, 0x12), (0x02, 0));
    fmmu(&mut seg, st, 0, 0x0001_0000, 13, 0x1100, 0x02);
    fmmu(&mut seg, st, 1, 0x0001_0010, 13, 0x1180, 0x01);
    assert_eq!(al(&mut seg, st, 0x04), (0x04, 0));
    assert_eq!(al(&mut seg, st, 0x08), (0x08, 0));
    // Logical access: LRW counts +1 (read) +2 (write), LRD +1, LWR +1.
    let (_, wkc) = one(&mut seg, dg(LRW, 0x0000, 0x0001, &[0; 0x20]));
    assert_eq!(wkc, 3);
    let (_, wkc) = one(&mut seg, dg(LRD, 0x0010, 0x0001, &[0; 13]));
    assert_eq!(wkc, 1);
    let (_, wkc) = one(&mut seg, dg(LWR, 0x0000, 0x0001, &[0; 13]));
    assert_eq!(wkc, 1);
    // A logical address nobody maps.
    let (_, wkc) = one(&mut seg, dg(LRW, 0x0000, 0x0009, &[0; 8]));
    assert_eq!(wkc, 0);
    // SM watchdog: 100 ms of simulated time without outputs in OP.
    seg.clock().advance(150_000_000);
    let (s, _) = one(&mut seg, dg(FPRD, st, 0x0130, &[0; 6]));
    assert_eq!((s[0], u16::from_le_bytes([s[4], s[5]])), (0x14, 0x001B));
    assert_eq!(al(&mut seg, st, 0x18), (0x08, 0), "acknowledged back to OP");
    // Injected AL error: out of OP until acknowledged.
    assert!(seg.set_al_error(0, 0x04, 0x001A));
    assert_eq!(al(&mut seg, st, 0x08), (0x14, 0x001A));
    assert_eq!(al(&mut seg, st, 0x18), (0x08, 0));
    // BOOT is not supported.
    assert_eq!(al(&mut seg, st, 0x03), (0x18, 0x0013));
}

#[test]
fn frmw_distributes_the_reference_time() {
    let mut seg = addressed_segment();
    let (_, wkc) = one(&mut seg, dg(BWR, 0, 0x0900, &[0; 4]));
    assert_eq!(wkc, 9, "every device latches");
    let (t, wkc) = one(&mut seg, dg(FRMW, 0x1000, 0x0910, &[0; 8]));
    assert_eq!(wkc, 9, "1 read by the reference, 8 writes");
    let reference = u64::from_le_bytes(t.try_into().unwrap());
    assert_eq!(
        reference,
        seg.device(0).unwrap().dc().system(seg.clock().now_ns())
    );
    // Port 1 of every device but the last received the frame back later than port 0.
    for k in 0..9u16 {
        let (p, _) = one(&mut seg, dg(FPRD, 0x1000 + k, 0x0900, &[0; 8]));
        let p0 = u32::from_le_bytes(p[0..4].try_into().unwrap());
        let p1 = u32::from_le_bytes(p[4..8].try_into().unwrap());
        if k < 8 {
            // Twice the hops to the end of the line and back (± drift rounding).
            let loop_ns = i64::from(p1.wrapping_sub(p0));
            let expected = 2 * 500 * i64::from(8 - k);
            assert!((loop_ns - expected).abs() <= 2, "device {k}: {loop_ns} ns");
        } else {
            assert_eq!(p1, 0);
        }
    }
}

#[test]
fn timing_moves_the_simulated_clock() {
    let mut seg = addressed_segment();
    seg.set_timing(taut_ecemu::Timing {
        frame_ns: 10_000,
        cycle_ns: 1_000_000,
    });
    let t0 = seg.clock().now_ns();
    one(&mut seg, dg(BRD, 0, 0x0000, &[0]));
    assert_eq!(seg.clock().now_ns() - t0, 10_000);
    one(&mut seg, dg(LRW, 0, 0, &[0; 8]));
    assert_eq!(seg.clock().now_ns() - t0, 1_010_000);
    seg.inject_delay(300_000);
    one(&mut seg, dg(BRD, 0, 0x0000, &[0]));
    assert_eq!(
        seg.clock().now_ns() - t0,
        1_020_000,
        "delays act on the next cycle"
    );
    one(&mut seg, dg(LRW, 0, 0, &[0; 8]));
    assert_eq!(seg.clock().now_ns() - t0, 2_320_000);
    assert_eq!(seg.stats().cycles, 2);
}

#[test]
fn a_single_device_segment_works() {
    let mut seg = Segment::new(SimClock::new(0));
    seg.push(SubDevice::el3356(1));
    let (_, wkc) = one(&mut seg, dg(BRD, 0, 0x0000, &[0]));
    assert_eq!(wkc, 1);
    assert_eq!(seg.len(), 1);
}

#[test]
fn random_frames_never_panic() {
    let mut seg = addressed_segment();
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    };
    for round in 0..20_000u32 {
        let mut f = if round % 2 == 0 {
            // Well-formed framing, random commands, addresses and data.
            let n = 1 + next() % 4;
            let dgs: Vec<Dg> = (0..n)
                .map(|_| {
                    let len = (next() % 64) as usize;
                    Dg {
                        cmd: (next() % 16) as u8,
                        adp: if next() % 2 == 0 {
                            0x1000 + (next() % 10) as u16
                        } else {
                            next() as u16
                        },
                        ado: next() as u16,
                        data: (0..len).map(|_| next() as u8).collect(),
                    }
                })
                .collect();
            frame(&dgs)
        } else {
            let len = (next() % 200) as usize;
            let mut f: Vec<u8> = (0..len).map(|_| next() as u8).collect();
            if f.len() > 14 {
                f[12] = 0x88;
                f[13] = 0xA4;
            }
            f
        };
        let _ = seg.process_frame(&mut f);
    }
}
