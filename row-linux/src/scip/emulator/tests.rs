use super::*;

#[test]
fn line_endings() {
    let mut cr = false;
    let mut input = b"QT\r\nBM\rPP\n\nVV".to_vec();
    let mut lines = Vec::new();
    while let Some(l) = take_line(&mut input, &mut cr) {
        lines.push(l);
    }
    assert_eq!(lines, [&b"QT"[..], b"BM", b"PP", b""]);
    assert_eq!(input, b"VV");
    // CR at the end of one read, LF at the start of the next.
    let mut input = b"QT\r".to_vec();
    assert_eq!(take_line(&mut input, &mut cr).unwrap(), b"QT");
    input.extend_from_slice(b"\nBM\n");
    assert_eq!(take_line(&mut input, &mut cr).unwrap(), b"BM");
    assert!(input.is_empty());
}

fn server_at_40hz() -> (Server, Instant) {
    let config = EmulatorConfig::new(SocketAddr::from(([127, 0, 0, 1], 0)));
    let stop = Arc::new(AtomicBool::new(false));
    let server = Server::new(config, Box::new(TestPattern), stop, Arc::default());
    let t0 = server.clock.started;
    (server, t0)
}

fn ms(t0: Instant, ms: u64) -> Instant {
    t0 + Duration::from_millis(ms)
}

/// The stamp of the scan reply in `out`, if there is one.
fn reply_stamp(out: &[u8]) -> Option<u32> {
    use crate::scip::codec::{Reply, ScanReply};
    let reply = Reply::parse(out).ok()?;
    Some(ScanReply::parse(&reply).ok()?.timestamp_ms())
}

#[test]
fn rotation_clock_stamps_each_rotation_at_its_start() {
    let (server, t0) = server_at_40hz();
    let c = server.clock;
    assert_eq!(c.period_ns, 25_000_000);
    assert_eq!(c.rotation_at(t0), 0);
    assert_eq!(c.rotation_at(ms(t0, 24)), 0);
    assert_eq!(c.rotation_at(ms(t0, 25)), 1);
    assert_eq!(c.completed_at(ms(t0, 24)), None);
    assert_eq!(c.completed_at(ms(t0, 60)), Some(1));
    assert_eq!((c.stamp(0), c.stamp(1), c.stamp(40)), (0, 25, 1000));
    assert_eq!(c.start_of(4), Some(ms(t0, 100)));
    // The 24-bit clock wraps; 1 s of backlog is 40 rotations.
    let wrap = RotationClock {
        offset_ms: (1 << 24) - 30,
        ..c
    };
    assert_eq!((wrap.stamp(1), wrap.stamp(2)), ((1 << 24) - 5, 20));
    assert_eq!(c.max_backlog(), 40);
    // A rate that does not divide a millisecond: stamps are floored.
    let fast = RotationClock::new(2000.0, 0);
    assert_eq!((fast.stamp(1), fast.stamp(2), fast.stamp(3)), (0, 1, 1));
}

#[test]
fn gd_answers_each_rotation_once_and_only_lit_ones() {
    let (mut server, t0) = server_at_40hz();
    let mut s = Session::default();
    let ask = |server: &mut Server, s: &mut Session, line: &[u8], at: u64| {
        server.out.clear();
        server.handle(line, s, ms(t0, at));
        server.out.clone()
    };
    // BM during rotation 0: rotation 1 is the first measured lit.
    assert_eq!(ask(&mut server, &mut s, b"BM", 10), b"BM\n00P\n\n");
    assert_eq!(s.state(), UstState::SingleScan);
    // During rotation 1 nothing lit is complete: the GD waits for 1.
    assert!(ask(&mut server, &mut s, b"GD0000108000", 30).is_empty());
    assert_eq!(s.pending.take().map(|p| p.rotation), Some(1));
    // During rotation 2: rotation 1 at once.
    let out = ask(&mut server, &mut s, b"GD0000108000", 60);
    assert_eq!(reply_stamp(&out), Some(25));
    // Again within rotation 2: waits for rotation 2.
    assert!(ask(&mut server, &mut s, b"GD0000108000", 70).is_empty());
    assert_eq!(s.pending.take().map(|p| p.rotation), Some(2));
    // Laser off, and on again during rotation 6: rotation 5, complete
    // but not lit throughout, is not served; the GD waits for 7.
    ask(&mut server, &mut s, b"QT", 100);
    assert_eq!(s.state(), UstState::Standby);
    ask(&mut server, &mut s, b"BM", 160);
    assert!(ask(&mut server, &mut s, b"GD0000108000", 170).is_empty());
    assert_eq!(s.pending.as_ref().map(|p| p.rotation), Some(7));
}

#[test]
fn md_starts_with_the_rotation_under_way_if_the_laser_is_on() {
    let (mut server, t0) = server_at_40hz();
    let mut s = Session::default();
    server.handle(b"MD0000108000000", &mut s, ms(t0, 40));
    assert_eq!(s.stream.as_ref().map(|st| st.next), Some(2));
    assert_eq!(s.state(), UstState::MultiScan);
    let mut s = Session::default();
    server.handle(b"BM", &mut s, ms(t0, 40));
    server.handle(b"MD0000108000000", &mut s, ms(t0, 90));
    assert_eq!(s.stream.as_ref().map(|st| st.next), Some(3));
}

#[test]
fn metres_to_mm() {
    assert_eq!(to_mm(1.2345, 20, 30_000), Some(1235));
    assert_eq!(to_mm(0.019, 20, 30_000), None);
    assert_eq!(to_mm(30.0, 20, 30_000), Some(30_000));
    assert_eq!(to_mm(f32::NAN, 20, 30_000), None);
    assert_eq!(to_mm(-1.0, 20, 30_000), None);
    assert_eq!(to_mm(f32::INFINITY, 20, 30_000), None);
}

#[test]
fn faults_break_the_first_data_line() {
    use crate::scip::codec::{Reply, ScanReply};
    let mut out = Vec::new();
    let echo = b"MD0000108000000";
    emit_scan(
        &mut out,
        echo,
        Status::Data,
        5,
        (0..1081).map(|i| 1000 + i),
        None::<[u32; 0]>,
    );
    assert!(ScanReply::parse(&Reply::parse(&out).unwrap()).is_ok());
    let mut bad = out.clone();
    corrupt_first_data_checksum(&mut bad);
    assert!(matches!(
        Reply::parse(&bad),
        Err(crate::scip::DecodeError::BadChecksum { line: 3, .. })
    ));
    let mut cut = out.clone();
    truncate_first_data_line(&mut cut);
    let r = Reply::parse(&cut).and_then(|r| ScanReply::parse(&r).map(|_| ()));
    assert!(r.is_err());
}
