//! The SCIP client against the emulator, over 127.0.0.1 only. Every socket
//! operation has a timeout and every test runs under a deadline, so a hang
//! fails the test instead of stalling the suite.

use std::net::{SocketAddr, TcpStream};
use std::time::Duration;

use row_core::{BeamGeometry, Scan};
use row_linux::scip::codec::parse_time_reply;
use row_linux::scip::emulator::{self, EmulatorConfig, EmulatorHandle, Faults, TestPattern};
use row_linux::scip::{
    ClientConfig, ClientError, Command, DecodeError, Reply, ScanReply, SensorInfo, SensorParams,
    Status, StatusError, Ust10lx, UstState, VersionInfo,
};

mod support;
use support::{within, RawScip};

const BEAMS: usize = 1081;

fn emulator(faults: Faults, rate_hz: f64, stamp_offset_ms: u32) -> EmulatorHandle {
    let mut cfg = EmulatorConfig::new(SocketAddr::from(([127, 0, 0, 1], 0)));
    cfg.scan_rate_hz = rate_hz;
    cfg.faults = faults;
    cfg.stamp_offset_ms = stamp_offset_ms;
    emulator::start(cfg, TestPattern).expect("emulator starts")
}

fn client_config(addr: SocketAddr) -> ClientConfig {
    let mut cfg = ClientConfig::new(addr);
    cfg.connect_timeout = Duration::from_millis(500);
    cfg.read_timeout = Duration::from_millis(500);
    cfg.backoff_initial = Duration::from_millis(10);
    cfg.backoff_max = Duration::from_millis(100);
    cfg
}

/// Checks `scan` against the test pattern for its raw stamp, to the mm.
fn assert_matches_pattern(scan: &Scan<BEAMS>, raw_stamp_ms: u32) {
    let mut expected = [0.0f32; BEAMS];
    TestPattern::fill(&mut expected, raw_stamp_ms);
    for (i, (got, want)) in scan.raw().iter().zip(&expected).enumerate() {
        if want.is_nan() {
            assert!(got.is_nan(), "beam {i}: expected no return, got {got}");
        } else {
            assert!(
                (got - want).abs() < 0.0005,
                "beam {i}: expected {want} m, got {got} m"
            );
        }
    }
}

#[test]
fn reads_200_scans_identical_to_those_served() {
    within(Duration::from_secs(20), || {
        // Start 0.5 s before the 24-bit clock wraps, so the run crosses it.
        let emu = emulator(Faults::default(), 200.0, (1 << 24) - 500);
        let mut client = Ust10lx::connect(client_config(emu.local_addr())).expect("connects");
        let params = client.params().expect("PP read").clone();
        assert_eq!(params, SensorParams::ust10lx());
        let g = client.geometry().expect("geometry");
        assert!((g.angle_min - BeamGeometry::UST10LX.angle_min).abs() < 1e-6);
        assert!((g.angle_increment - BeamGeometry::UST10LX.angle_increment).abs() < 1e-7);

        let mut scan: Scan<BEAMS> = Scan::default();
        let mut last = None;
        let mut wrapped = false;
        for _ in 0..200 {
            let meta = client.read_scan(&mut scan).expect("a clean scan");
            assert_matches_pattern(&scan, meta.raw_stamp_ms);
            assert_eq!(scan.stamp, meta.stamp);
            if let Some((prev_raw, prev_stamp)) = last {
                assert!(meta.stamp > prev_stamp, "stamps increase");
                wrapped |= meta.raw_stamp_ms < prev_raw;
            }
            last = Some((meta.raw_stamp_ms, meta.stamp));
        }
        assert!(wrapped, "the run crossed the 24-bit wrap");
        assert_eq!(client.connects(), 1);
        assert!(scan.valid_count() > 1000);
        client.stop();
        emu.stop();
    });
}

#[test]
fn corrupt_truncated_and_unstable_scans_are_skipped_on_the_same_connection() {
    within(Duration::from_secs(20), || {
        let faults = Faults {
            corrupt_checksum_every: 7,
            truncate_line_every: 11,
            unstable_every: 13,
            ..Faults::default()
        };
        let emu = emulator(faults, 200.0, 0);
        let mut client = Ust10lx::new(client_config(emu.local_addr()));
        let mut scan: Scan<BEAMS> = Scan::default();
        let (mut good, mut corrupt, mut unstable) = (0, 0, 0);
        while good < 100 {
            match client.read_scan(&mut scan) {
                Ok(meta) => {
                    assert_matches_pattern(&scan, meta.raw_stamp_ms);
                    good += 1;
                }
                Err(ClientError::Decode(e)) => {
                    assert!(e.is_corruption(), "{e}");
                    corrupt += 1;
                }
                Err(ClientError::Sensor(StatusError::Unstable)) => unstable += 1,
                Err(e) => panic!("unexpected error: {e}"),
            }
        }
        assert!(corrupt >= 10, "corrupt scans seen: {corrupt}");
        assert!(unstable >= 5, "unstable scans seen: {unstable}");
        assert_eq!(client.connects(), 1, "the connection was kept");
    });
}

#[test]
fn a_server_closing_mid_scan_is_survived_by_reconnecting() {
    within(Duration::from_secs(20), || {
        let faults = Faults {
            close_mid_scan_every: 20,
            ..Faults::default()
        };
        let emu = emulator(faults, 200.0, 0);
        let mut client = Ust10lx::new(client_config(emu.local_addr()));
        let mut scan: Scan<BEAMS> = Scan::default();
        let (mut good, mut dropped) = (0, 0);
        while good < 80 {
            match client.read_scan(&mut scan) {
                Ok(meta) => {
                    assert_matches_pattern(&scan, meta.raw_stamp_ms);
                    good += 1;
                }
                Err(e) if e.disconnected() => dropped += 1,
                // The half scan before the close may frame as a bad reply.
                Err(ClientError::Decode(_)) => {}
                Err(e) => panic!("unexpected error: {e}"),
            }
        }
        assert!(dropped >= 3, "disconnects seen: {dropped}");
        assert!(
            client.connects() >= 4,
            "reconnected {} times",
            client.connects()
        );
        assert!(emu.connections() >= 4);
    });
}

#[test]
fn a_scan_of_the_wrong_size_is_a_typed_error() {
    within(Duration::from_secs(10), || {
        let emu = emulator(Faults::default(), 200.0, 0);
        let mut client = Ust10lx::connect(client_config(emu.local_addr())).expect("connects");
        let mut small: Scan<100> = Scan::default();
        match client.read_scan(&mut small) {
            Err(ClientError::BeamCount { sensor, scan }) => {
                assert_eq!((sensor, scan), (BEAMS, 100));
            }
            other => panic!("expected BeamCount, got {other:?}"),
        }
        assert!(
            small.raw().iter().all(|r| r.is_nan()),
            "scan left unchanged"
        );
        let mut full: Scan<BEAMS> = Scan::default();
        assert!(client.read_scan(&mut full).is_ok());
    });
}

#[test]
fn no_server_gives_a_prompt_error() {
    within(Duration::from_secs(10), || {
        let emu = emulator(Faults::default(), 40.0, 0);
        let addr = emu.local_addr();
        emu.stop();
        let mut client = Ust10lx::new(client_config(addr));
        let mut scan: Scan<BEAMS> = Scan::default();
        for _ in 0..3 {
            let err = client.read_scan(&mut scan).unwrap_err();
            assert!(err.disconnected(), "{err}");
        }
    });
}

fn status_of(bytes: &[u8]) -> Status {
    Reply::parse(bytes).expect("a well-formed reply").status()
}

#[test]
fn the_emulator_answers_like_a_sensor() {
    within(Duration::from_secs(10), || {
        let emu = emulator(Faults::default(), 200.0, 0);
        let mut raw = RawScip::connect(emu.local_addr());

        assert_eq!(raw.ask(b"\n"), b"\n", "a bare LF gets an empty line");
        assert_eq!(raw.ask(b"QT\n"), b"QT\n00P\n\n");
        assert_eq!(raw.ask(b"RS\r\n"), b"RS\n00P\n\n", "CRLF accepted");
        assert_eq!(raw.ask(b"RT\n"), b"RT\n00P\n\n");

        let pp = raw.ask(b"PP\n");
        let pp = SensorParams::parse(&Reply::parse(&pp).unwrap()).unwrap();
        assert_eq!((pp.dmin_mm, pp.dmax_mm, pp.ares), (20, 30_000, 1440));
        assert_eq!(
            (pp.amin, pp.amax, pp.afrt, pp.scan_rpm),
            (0, 1080, 540, 2400)
        );
        let vv = raw.ask(b"VV\n");
        let vv = VersionInfo::parse(&Reply::parse(&vv).unwrap()).unwrap();
        assert_eq!(vv.protocol, "SCIP 2.0");
        let ii = raw.ask(b"II\n");
        let ii = SensorInfo::parse(&Reply::parse(&ii).unwrap()).unwrap();
        assert!(!ii.laser_on());
        // %ST: the three-digit state with its checksum, as a UST sends it.
        assert_eq!(raw.ask(b"%ST\n"), b"%ST\n00P\n000@\n\n", "standby");

        // GD needs the laser.
        assert_eq!(
            status_of(&raw.ask(b"GD0000108000\n")),
            Status::Error(StatusError::LaserOff)
        );
        assert_eq!(raw.ask(b"BM\n"), b"BM\n00P\n\n");
        assert_eq!(raw.ask(b"BM\n"), b"BM\n02R\n\n", "02: already on");
        let st = raw.ask(b"%ST\n");
        assert_eq!(
            UstState::parse(&Reply::parse(&st).unwrap()),
            Ok(UstState::SingleScan)
        );
        let gd = raw.ask(b"GD0000108003;tag\n");
        let reply = Reply::parse(&gd).unwrap();
        assert_eq!(reply.echo(), b"GD0000108003;tag");
        let scan = ScanReply::parse(&reply).unwrap();
        assert_eq!(scan.len(), 361, "cluster 3");
        let ge = raw.ask(b"GE0000108000\n");
        let ge = Reply::parse(&ge).unwrap();
        let ge = ScanReply::parse(&ge).unwrap();
        assert_eq!(ge.intensities().count(), BEAMS);

        // Time adjustment.
        assert_eq!(
            status_of(&raw.ask(b"TM1\n")),
            Status::Error(StatusError::Parameter(4))
        );
        assert_eq!(raw.ask(b"TM0\n"), b"TM0\n00P\n\n");
        assert_eq!(raw.ask(b"%ST\n"), b"%ST\n00P\n002B\n\n", "time adjust");
        assert_eq!(
            status_of(&raw.ask(b"TM0\n")),
            Status::Error(StatusError::Parameter(2))
        );
        let tm1 = raw.ask(b"TM1\n");
        assert!(parse_time_reply(&Reply::parse(&tm1).unwrap()).is_ok());
        assert_eq!(raw.ask(b"TM2\n"), b"TM2\n00P\n\n");
        assert_eq!(
            status_of(&raw.ask(b"TM2\n")),
            Status::Error(StatusError::Parameter(3))
        );

        // Malformed commands.
        assert_eq!(raw.ask(b"XX\n"), b"XX\n0Ee\n\n", "0E: undefined");
        assert_eq!(
            status_of(&raw.ask(b"MD0000108100000\n")),
            Status::Error(StatusError::Parameter(4)),
            "end step beyond AMAX"
        );
        assert_eq!(
            status_of(&raw.ask(b"MD00001080\n")),
            Status::Error(StatusError::Command(
                row_linux::scip::CommandFault::MissingParameters
            ))
        );

        // MD of 3 scans, one in two: ack, then remaining counts 2, 1, 0,
        // every other rotation (5 ms at 200 Hz).
        assert_eq!(raw.ask(b"MD0000108001103\n"), b"MD0000108001103\n00P\n\n");
        let mut last_stamp = None;
        for remaining in [b"02", b"01", b"00"] {
            let bytes = raw.reply();
            let reply = Reply::parse(&bytes).unwrap();
            assert_eq!(reply.status(), Status::Data);
            assert_eq!(&reply.echo()[13..], remaining);
            let scan = ScanReply::parse(&reply).unwrap();
            if let Some(prev) = last_stamp.replace(scan.timestamp_ms()) {
                assert_eq!(scan.timestamp_ms() - prev, 10, "two rotations apart");
            }
            assert!(matches!(scan.command(), Command::Stream { .. }));
            let mut out = [0.0f32; BEAMS];
            scan.decode_ranges(&mut out, 20, 30_000).unwrap();
            let mut expected = [0.0f32; BEAMS];
            TestPattern::fill(&mut expected, scan.timestamp_ms());
            for (a, b) in out.iter().zip(&expected) {
                assert!(a.is_nan() && b.is_nan() || (a - b).abs() < 0.0005);
            }
        }
        // The laser went off after the last scan.
        assert_eq!(
            status_of(&raw.ask(b"GD0000108000\n")),
            Status::Error(StatusError::LaserOff)
        );
        // And no more scans come: the next reply is the one to QT.
        assert_eq!(raw.ask(b"QT\n"), b"QT\n00P\n\n");
        emu.stop();
    });
}

#[test]
fn a_flood_of_input_is_dropped_and_commands_after_it_are_answered() {
    within(Duration::from_secs(10), || {
        let emu = emulator(Faults::default(), 200.0, 0);
        let mut raw = RawScip::connect(emu.local_addr());
        // 200 kB without a line ending, then a command.
        let mut flood = vec![b'x'; 200_000];
        flood.extend_from_slice(b"\nQT\n");
        raw.send(&flood);
        let mut replies = 0;
        loop {
            let bytes = raw.reply();
            replies += 1;
            assert!(replies < 10, "QT not answered");
            if bytes.starts_with(b"QT") {
                assert_eq!(bytes, b"QT\n00P\n\n");
                break;
            }
        }
        emu.stop();
    });
}

#[test]
fn clients_are_served_one_after_another_and_stop_is_prompt() {
    within(Duration::from_secs(10), || {
        let emu = emulator(Faults::default(), 200.0, 0);
        let addr = emu.local_addr();
        for _ in 0..3 {
            let mut raw = RawScip::connect(addr);
            assert_eq!(raw.ask(b"QT\n"), b"QT\n00P\n\n");
        }
        let start = std::time::Instant::now();
        emu.stop();
        assert!(start.elapsed() < Duration::from_secs(1));
        let refused = TcpStream::connect_timeout(&addr, Duration::from_millis(300));
        assert!(refused.is_err(), "no longer listening");
    });
}

#[test]
fn a_decode_error_names_the_fault() {
    // Not networked: the error the client surfaces for a broken checksum.
    let err = Reply::parse(b"QT\n00Q\n\n").unwrap_err();
    assert!(matches!(err, DecodeError::BadChecksum { line: 1, .. }));
    assert!(err.to_string().contains("checksum"));
}

#[test]
fn the_client_recovers_when_the_sensor_comes_back() {
    within(Duration::from_secs(20), || {
        let emu = emulator(Faults::default(), 200.0, 0);
        let addr = emu.local_addr();
        let mut client = Ust10lx::new(client_config(addr));
        let mut scan: Scan<BEAMS> = Scan::default();
        client.read_scan(&mut scan).expect("first scan");
        emu.stop();
        // The sensor is gone: errors, each returned promptly.
        let mut failures = 0;
        while client.read_scan(&mut scan).is_ok() {
            failures += 1;
            assert!(failures < 10, "scans after the server stopped");
        }
        assert!(!client.is_connected());
        // The same address comes back (std sets SO_REUSEADDR on Unix).
        let mut cfg = EmulatorConfig::new(addr);
        cfg.scan_rate_hz = 200.0;
        let _emu = emulator::start(cfg, TestPattern).expect("restarts on the same port");
        let meta = (0..20)
            .find_map(|_| client.read_scan(&mut scan).ok())
            .expect("scans again after the restart");
        assert_matches_pattern(&scan, meta.raw_stamp_ms);
        assert_eq!(client.connects(), 2);
    });
}
