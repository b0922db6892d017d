//! The virtual UST-10LX keeps the sensor's timing, over 127.0.0.1: a
//! rotation every period (25 ms at 40 Hz) stamped at its start, `MD` sending
//! each rotation, `GD` answering each rotation at most once, and `%ST`
//! reporting the state. These tests read raw sensor stamps; they check
//! stamps and orderings, not speed, and every one runs under a deadline.

use std::io::Read;
use std::net::SocketAddr;
use std::time::{Duration, Instant};

use row_linux::scip::emulator::{self, EmulatorConfig, EmulatorHandle, TestPattern};
use row_linux::scip::{Reply, ScanReply, Status, UstState};

mod support;
use support::{within, RawScip};

/// The UST-10LX's scan period at 40 Hz, ms.
const PERIOD_MS: u32 = 25;

/// A 40 Hz emulator and the instant just before it started: its sensor time
/// `s` ms is never earlier than `before + s`.
fn emulator_40hz() -> (EmulatorHandle, Instant) {
    let cfg = EmulatorConfig::new(SocketAddr::from(([127, 0, 0, 1], 0)));
    assert_eq!(cfg.scan_rate_hz, 40.0);
    let before = Instant::now();
    let emu = emulator::start(cfg, TestPattern).expect("emulator starts");
    (emu, before)
}

/// A raw SCIP session with Nagle off, so that each line goes out at once.
fn connect(addr: SocketAddr) -> RawScip {
    let raw = RawScip::connect(addr);
    raw.stream.set_nodelay(true).unwrap();
    raw
}

/// The raw stamp of a scan reply, checked against the test pattern.
fn scan_stamp(bytes: &[u8], status: Status) -> u32 {
    let reply = Reply::parse(bytes).expect("a well-formed reply");
    assert_eq!(reply.status(), status, "{}", String::from_utf8_lossy(bytes));
    let scan = ScanReply::parse(&reply).expect("a scan");
    let stamp = scan.timestamp_ms();
    let mut got = [0.0f32; 1081];
    scan.decode_ranges(&mut got, 20, 30_000).unwrap();
    let mut want = [0.0f32; 1081];
    TestPattern::fill(&mut want, stamp);
    for (a, b) in got.iter().zip(&want) {
        assert!(a.is_nan() && b.is_nan() || (a - b).abs() < 0.0005);
    }
    stamp
}

/// Runs `body` within 20 s on one raw session with a fresh 40 Hz emulator,
/// given the instant just before the emulator started; stops the emulator.
fn with_session(body: impl FnOnce(&mut RawScip, Instant) + Send + 'static) {
    within(Duration::from_secs(20), || {
        let (emu, before) = emulator_40hz();
        let mut raw = connect(emu.local_addr());
        body(&mut raw, before);
        emu.stop();
    });
}

/// The earliest instant at which the rotation stamped `stamp` has completed.
fn completed_no_earlier_than(before: Instant, stamp: u32) -> Instant {
    before + Duration::from_millis(u64::from(stamp + PERIOD_MS))
}

/// The stamp of the next scan reply (with `status`) and when it arrived,
/// checked to be sent once its rotation was complete, never before.
fn next_stamp(raw: &mut RawScip, before: Instant, status: Status) -> (u32, Instant) {
    let (bytes, at) = raw.reply_at();
    let stamp = scan_stamp(&bytes, status);
    assert!(
        at >= completed_no_earlier_than(before, stamp),
        "stamp {stamp}"
    );
    (stamp, at)
}

#[test]
fn md_stamps_are_exactly_one_period_apart() {
    with_session(|raw, before| {
        assert_eq!(raw.ask(b"BM\n"), b"BM\n00P\n\n");
        assert_eq!(raw.ask(b"MD0000108000000\n"), b"MD0000108000000\n00P\n\n");
        let mut stamps = Vec::new();
        for _ in 0..40 {
            stamps.push(next_stamp(raw, before, Status::Data).0);
        }
        let gaps: Vec<u32> = stamps.windows(2).map(|w| w[1] - w[0]).collect();
        eprintln!(
            "MD stamps {:?} .. {:?}, gaps {gaps:?}",
            stamps[0], stamps[39]
        );
        assert!(
            gaps.iter().all(|g| *g == PERIOD_MS),
            "stamp gaps not all {PERIOD_MS} ms: {gaps:?}"
        );
    });
}

#[test]
fn md_with_an_interval_sends_every_nth_rotation() {
    with_session(|raw, _| {
        // Interval 2: one rotation in three; 5 scans.
        assert_eq!(raw.ask(b"MD0000108000205\n"), b"MD0000108000205\n00P\n\n");
        let stamps: Vec<u32> = (0..5)
            .map(|_| scan_stamp(&raw.reply(), Status::Data))
            .collect();
        for w in stamps.windows(2) {
            assert_eq!(w[1] - w[0], 3 * PERIOD_MS, "{stamps:?}");
        }
    });
}

#[test]
fn back_to_back_gds_are_one_rotation_apart() {
    with_session(|raw, before| {
        assert_eq!(raw.ask(b"BM\n"), b"BM\n00P\n\n");
        let mut stamps = Vec::new();
        let mut arrivals = Vec::new();
        for _ in 0..11 {
            // The next GD goes out as soon as the previous reply is in.
            raw.send(b"GD0000108000\n");
            let (stamp, at) = next_stamp(raw, before, Status::Ok);
            stamps.push(stamp);
            arrivals.push(at);
        }
        let gaps: Vec<u32> = stamps.windows(2).map(|w| w[1] - w[0]).collect();
        let waits: Vec<f64> = arrivals
            .windows(2)
            .map(|w| (w[1] - w[0]).as_secs_f64() * 1e3)
            .collect();
        eprintln!("GD stamp gaps {gaps:?} ms, replies {waits:.1?} ms apart");
        // Never the same rotation twice, always whole rotations.
        assert!(
            gaps.iter().all(|g| *g > 0 && g % PERIOD_MS == 0),
            "{gaps:?}"
        );
        // Each GD asked right after the previous reply waits for the next
        // rotation: one period, unless the host delayed the test by more
        // than that.
        let one = gaps.iter().filter(|g| **g == PERIOD_MS).count();
        assert!(
            one >= 8,
            "only {one} of 10 GD pairs one rotation apart: {gaps:?}"
        );
    });
}

#[test]
fn two_gds_in_one_line_batch_get_consecutive_rotations() {
    with_session(|raw, before| {
        // Both GDs and the QT after them arrive together; the second GD waits
        // for a rotation, and QT is answered after it, in order.
        raw.send(b"BM\nGD0000108000;a\nGD0000108000;b\nQT\n");
        assert_eq!(raw.reply(), b"BM\n00P\n\n");
        let (first, _) = raw.reply_at();
        assert!(first.starts_with(b"GD0000108000;a\n"));
        let (second, at) = raw.reply_at();
        assert!(second.starts_with(b"GD0000108000;b\n"));
        let (a, b) = (
            scan_stamp(&first, Status::Ok),
            scan_stamp(&second, Status::Ok),
        );
        assert_eq!(b - a, PERIOD_MS);
        assert!(at >= completed_no_earlier_than(before, b));
        assert_eq!(raw.reply(), b"QT\n00P\n\n");
    });
}

#[test]
fn st_reports_the_state_of_the_session() {
    with_session(|raw, _| {
        let state = |raw: &mut RawScip| {
            let bytes = raw.ask(b"%ST\n");
            UstState::parse(&Reply::parse(&bytes).expect("a well-formed reply"))
                .expect("a state code")
        };
        assert_eq!(raw.ask(b"%ST\n"), b"%ST\n00P\n000@\n\n");
        raw.ask(b"BM\n");
        assert_eq!(raw.ask(b"%ST\n"), b"%ST\n00P\n003C\n\n");
        raw.ask(b"QT\n");
        assert_eq!(state(raw), UstState::Standby);
        raw.ask(b"TM0\n");
        assert_eq!(state(raw), UstState::TimeAdjust);
        raw.ask(b"TM2\n");
        // While streaming, the %ST reply comes between scans.
        raw.ask(b"MD0000108000000\n");
        raw.send(b"%ST\n");
        let st = loop {
            let (bytes, _) = raw.reply_at();
            if bytes.starts_with(b"%ST") {
                break bytes;
            }
            assert!(
                bytes.starts_with(b"MD"),
                "{}",
                String::from_utf8_lossy(&bytes)
            );
        };
        assert_eq!(st, b"%ST\n00P\n004D\n\n");
        raw.send(b"QT\n");
        loop {
            let (bytes, _) = raw.reply_at();
            if bytes.starts_with(b"QT") {
                assert_eq!(bytes, b"QT\n00P\n\n");
                break;
            }
        }
        assert_eq!(state(raw), UstState::Standby);
        // Sleep and reboot are not emulated (docs/emulator.md says why).
        assert_eq!(raw.ask(b"%SL\n"), b"%SL\n0Ee\n\n");
        assert_eq!(raw.ask(b"RB\n"), b"RB\n0Ee\n\n");
        assert_eq!(state(raw), UstState::Standby);
    });
}

#[test]
fn an_idle_session_stops_promptly_and_a_new_client_starts_fresh() {
    within(Duration::from_secs(20), || {
        let (emu, _) = emulator_40hz();
        let addr = emu.local_addr();
        {
            let mut raw = connect(addr);
            raw.ask(b"BM\n");
            assert_eq!(raw.ask(b"%ST\n"), b"%ST\n00P\n003C\n\n");
        }
        // The next client finds the laser off again.
        let mut raw = connect(addr);
        assert_eq!(raw.ask(b"%ST\n"), b"%ST\n00P\n000@\n\n");
        // Stopping with a client connected and idle does not wait for it.
        let start = Instant::now();
        emu.stop();
        assert!(start.elapsed() < Duration::from_secs(1));
        let mut buf = [0u8; 16];
        assert_eq!(raw.stream.read(&mut buf).ok(), Some(0), "connection closed");
    });
}
