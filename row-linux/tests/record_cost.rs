//! What recording costs: time per scan and file size per minute of driving.
//! A measurement, not a check (no timed assertions); run it in release mode:
//!
//! ```text
//! cargo test --release -p row-linux --test record_cost -- --ignored --nocapture
//! ```
//!
//! A minute of simulated driving on lane-a (40 Hz scans, gyro at 100 Hz,
//! odometry at 50 Hz) is recorded once, read back, and its inputs and the
//! replayed reports are written again through a fresh [`Recorder`] to a file,
//! timing only the recorder calls, as the drive loop would make them.

mod record_support;

use std::io::Cursor;
use std::time::Instant as Clock;

use row_core::{FollowerConfig, PipelineName};
use row_linux::record::{
    GroundTruth, RecordCompression, Recorder, RecorderOptions, ReplayInput, ReplayReader,
    ReplayTopics, Replayer, RunInfo,
};

#[test]
#[ignore = "a measurement; run with --release --ignored --nocapture"]
fn recording_cost_per_scan_and_size_per_minute() {
    let (run, out) = record_support::record_sim_run(
        Cursor::new(Vec::new()),
        RecorderOptions::default(),
        PipelineName::PlEkf,
        42.0,
        5,
    );
    let bytes = out.into_inner();
    let events: Vec<_> = ReplayReader::new(Cursor::new(&bytes[..]), ReplayTopics::default())
        .unwrap()
        .map(Result::unwrap)
        .collect();
    let config = FollowerConfig::for_lane_width(0.76);
    let dir = tempfile::tempdir().unwrap();
    for compression in [
        RecordCompression::Zstd,
        RecordCompression::Lz4,
        RecordCompression::None,
    ] {
        let mut replayer = Replayer::new(PipelineName::PlEkf, &config).unwrap();
        let path = dir.path().join("cost.mcap");
        let options = RecorderOptions {
            compression,
            ..Default::default()
        };
        let info = RunInfo::new("pl-ekf", &config, "cost");
        let mut rec = Recorder::create(&path, options, &info).unwrap();
        let (mut total_ns, mut worst_ns, mut scans) = (0u128, 0u128, 0u64);
        let mut per_scan_ns = 0u128;
        for e in &events {
            let step = replayer.feed(&e.input);
            let clock = Clock::now();
            match &e.input {
                ReplayInput::Scan(s) => rec.scan(s.stamp, s).unwrap(),
                ReplayInput::YawRate(s) => rec.imu(s.stamp, *s).unwrap(),
                ReplayInput::Speed(s) => rec.odom(s.stamp, *s).unwrap(),
                ReplayInput::Reset(t) => rec.reset(*t).unwrap(),
            }
            if let Some(step) = step {
                let now = step.report.stamp;
                rec.estimate(now, &step.report).unwrap();
                rec.cmd(now, step.command).unwrap();
                let truth = GroundTruth {
                    state: step.report.estimate.state,
                    x: 0.0,
                    y: 0.0,
                    yaw: 0.0,
                };
                rec.truth(now, now, &truth).unwrap();
            }
            let ns = clock.elapsed().as_nanos();
            total_ns += ns;
            per_scan_ns += ns;
            if matches!(e.input, ReplayInput::Scan(_)) {
                // Everything since the previous scan belongs to this period.
                worst_ns = worst_ns.max(per_scan_ns);
                per_scan_ns = 0;
                scans += 1;
            }
        }
        let clock = Clock::now();
        let stats = rec.finish().unwrap();
        let finish_ns = clock.elapsed().as_nanos();
        let mean = total_ns as f64 / scans as f64;
        let minutes = stats.duration_s / 60.0;
        println!(
            "{compression:?}: {scans} scans in {:.1} s: mean {:.0} ns per scan period ({:.2} % of 25 ms), \
             worst period {:.0} µs, finish {:.1} ms; {:.2} MB per minute ({} bytes, {} messages)",
            run.seconds,
            mean,
            mean / 25e6 * 100.0,
            worst_ns as f64 / 1e3,
            finish_ns as f64 / 1e6,
            stats.bytes as f64 / 1e6 / minutes,
            stats.bytes,
            stats.messages
        );
    }
}
