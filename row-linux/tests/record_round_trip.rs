//! Round trip: a 30 m simulated run recorded through the taps replays to
//! the same estimates, bit for bit — from the library and from the CLI.

mod record_support;

use std::io::Cursor;

use row_core::PipelineName;
use row_linux::record::{RecordCompression, ReplayInput};
use row_linux::record::{RecorderOptions, ReplayReader, ReplayTopics, Replayer, RunInfo};

use record_support::{record_sim_run, recorded_estimates};

fn replay(bytes: &[u8], pipeline: PipelineName) -> Vec<row_core::Report> {
    let reader = ReplayReader::new(Cursor::new(bytes), ReplayTopics::default()).unwrap();
    let info: RunInfo = reader.run_info().cloned().expect("run info recorded");
    let config = info.apply(row_core::FollowerConfig::default());
    let mut replayer = Replayer::new(pipeline, &config).unwrap();
    let mut out = Vec::new();
    for event in reader {
        let event = event.unwrap();
        if let Some(step) = replayer.feed(&event.input) {
            out.push(step.report);
        }
    }
    assert_eq!(replayer.refusals().stale_scans, 0);
    out
}

fn bits(r: &row_core::Report) -> [u32; 12] {
    let e = &r.estimate;
    let c = e.covariance;
    [
        e.state.d_left.to_bits(),
        e.state.d_right.to_bits(),
        e.state.heading.to_bits(),
        c[0][0].to_bits(),
        c[0][1].to_bits(),
        c[0][2].to_bits(),
        c[1][1].to_bits(),
        c[1][2].to_bits(),
        c[2][2].to_bits(),
        r.measurement.d_left.to_bits(),
        r.measurement.heading.to_bits(),
        u32::from(r.measurement.valid_left) << 1 | u32::from(r.measurement.valid_right),
    ]
}

#[test]
fn a_recorded_30_m_run_replays_to_identical_estimates() {
    for pipeline in [PipelineName::PlEkf, PipelineName::Pl] {
        let (run, out) = record_sim_run(
            Cursor::new(Vec::new()),
            RecorderOptions::default(),
            pipeline,
            30.0,
            7,
        );
        let bytes = out.into_inner();
        assert!(run.reports.len() > 1000, "{} scans", run.reports.len());
        let replayed = replay(&bytes, pipeline);
        assert_eq!(replayed.len(), run.reports.len());
        for (i, (a, b)) in run.reports.iter().zip(&replayed).enumerate() {
            assert_eq!(a.stamp, b.stamp, "scan {i}");
            assert_eq!(bits(a), bits(b), "scan {i} of {pipeline}");
        }
        // The recorded /row_estimate messages are the run's estimates too.
        let recorded = recorded_estimates(&bytes);
        assert_eq!(recorded.len(), run.reports.len());
        for (m, r) in recorded.iter().zip(&run.reports) {
            assert_eq!(m.d_left.to_bits(), r.estimate.state.d_left.to_bits());
            assert_eq!(m.heading.to_bits(), r.estimate.state.heading.to_bits());
            assert_eq!(m.valid_left, r.measurement.valid_left);
        }
    }
}

#[test]
fn every_compression_replays_the_same() {
    let mut previous: Option<Vec<[u32; 12]>> = None;
    for compression in [
        RecordCompression::Zstd,
        RecordCompression::Lz4,
        RecordCompression::None,
    ] {
        let options = RecorderOptions {
            compression,
            chunk_size: 64 * 1024,
            ..Default::default()
        };
        let (run, out) = record_sim_run(
            Cursor::new(Vec::new()),
            options,
            PipelineName::PlEkf,
            5.0,
            1,
        );
        let replayed: Vec<_> = replay(&out.into_inner(), PipelineName::PlEkf)
            .iter()
            .map(bits)
            .collect();
        let original: Vec<_> = run.reports.iter().map(bits).collect();
        assert_eq!(replayed, original, "{compression:?}");
        if let Some(p) = &previous {
            assert_eq!(p, &replayed);
        }
        previous = Some(replayed);
    }
}

#[test]
fn inputs_come_in_log_time_order_with_every_sample() {
    let (run, out) = record_sim_run(
        Cursor::new(Vec::new()),
        RecorderOptions::default(),
        PipelineName::PlEkf,
        3.0,
        2,
    );
    let bytes = out.into_inner();
    let reader = ReplayReader::new(Cursor::new(&bytes[..]), ReplayTopics::default()).unwrap();
    let mut last = 0;
    let (mut scans, mut imu, mut odom) = (0, 0, 0);
    for event in reader {
        let event = event.unwrap();
        assert!(event.log_time >= last);
        last = event.log_time;
        match event.input {
            ReplayInput::Scan(_) => scans += 1,
            ReplayInput::YawRate(_) => imu += 1,
            ReplayInput::Speed(_) => odom += 1,
            ReplayInput::Reset(_) => {}
        }
    }
    assert_eq!(scans, run.reports.len());
    // Gyro at 100 Hz and odometry at 50 Hz against scans at 40 Hz.
    let secs = run.seconds;
    assert!((imu as f64 - 100.0 * secs).abs() < 3.0, "{imu} in {secs} s");
    assert!(
        (odom as f64 - 50.0 * secs).abs() < 3.0,
        "{odom} in {secs} s"
    );
}
