//! Arbitrary bytes into every SCIP 2.0 parser, as the client meets them: each
//! framed reply inside the bytes, then the bytes as one reply. No panic.
//! The codec is row-scip; its owned parameter structs (feature `alloc`) are
//! parsed too, since the client uses them, with the client's beam geometry.
#![no_main]

use libfuzzer_sys::fuzz_target;
use row_linux::scip::beam_geometry;
use row_scip::{
    encoding, params::visit_key_values, parse_time_reply, reply_len, Command, ParamsView, Reply,
    ScanReply, SensorInfo, SensorParams, UstState, VersionInfo,
};

fn try_reply(bytes: &[u8], ranges: &mut [f32; 1081], intensities: &mut [u32; 1081]) {
    let Ok(reply) = Reply::parse(bytes) else { return };
    let _ = reply.lines().count();
    let _ = reply.is_stream_ack();
    let _ = parse_time_reply(&reply);
    if let Ok(p) = ParamsView::parse(&reply) {
        let _ = (p.steps(), p.scan_period_us(), p.step_angle(p.amax));
    }
    if let Ok(p) = SensorParams::parse(&reply) {
        let _ = (beam_geometry(&p), p.steps(), p.scan_period_us());
    }
    let _ = visit_key_values(&reply, b"II", |_, _| {});
    let _ = VersionInfo::parse(&reply);
    let _ = SensorInfo::parse(&reply);
    let _ = UstState::parse(&reply);
    if let Ok(scan) = ScanReply::parse(&reply) {
        let n = scan.len().min(ranges.len());
        let _ = scan.decode_ranges(&mut ranges[..n], 20, 30_000);
        let _ = scan.decode_intensities(&mut intensities[..n]);
        let decoded: Vec<u32> = scan.ranges_mm().collect();
        assert!(decoded.len() <= 1 << 20);
        let _ = scan.timestamp_ms();
        let _ = scan.range();
        // Decoded metres are NaN or inside [DMIN, DMAX].
        for r in &ranges[..n] {
            assert!(r.is_nan() || (0.02..=30.0).contains(r), "{r}");
        }
    }
}

fuzz_target!(|bytes: &[u8]| {
    let _ = encoding::decode(bytes);
    let _ = Command::parse(bytes, 1080);
    let mut ranges = [0.0f32; 1081];
    let mut intensities = [0u32; 1081];
    let mut rest = bytes;
    while let Some(n) = reply_len(rest) {
        assert!(n > 0 && n <= rest.len());
        let (one, tail) = rest.split_at(n);
        try_reply(one, &mut ranges, &mut intensities);
        rest = tail;
    }
    try_reply(bytes, &mut ranges, &mut intensities);
});
