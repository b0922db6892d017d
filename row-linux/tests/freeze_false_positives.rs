//! How often the frozen-ranges rule (four scans with identical returns
//! while moving) would fire on scans that are not frozen: the simulator's
//! scans of every paper scenario, quantised to the millimetre as the
//! UST-10LX sends them, carried down each lane at 0.7 m/s and at a crawl of
//! 0.05 m/s, and the shipped scan file of a real-sized lane. None may fire;
//! the closest call (the largest share of returns that repeat from one scan
//! to the next) is printed (`-- --nocapture`).

use row_core::{BeamGeometry, Instant, Scan, SensorStamp, UST10LX_BEAMS};
use row_hal::{ScanFreshness, Staleness, DEFAULT_IDENTICAL_SCANS_LIMIT};
use row_linux::scip::ScanSource;
use row_linux::sim_scans::{Carrier, FieldScanSource};

/// Scans judged, scans judged frozen, and the largest share of returns
/// equal to the scan before.
fn judge_all(scans: impl Iterator<Item = Scan<UST10LX_BEAMS>>) -> (usize, usize, f64) {
    let mut freshness = ScanFreshness::new(25_000, DEFAULT_IDENTICAL_SCANS_LIMIT);
    let mut previous: Option<Scan<UST10LX_BEAMS>> = None;
    let (mut judged, mut frozen, mut closest) = (0, 0, 0.0f64);
    for scan in scans {
        judged += 1;
        if freshness.judge(&scan, true) == Err(Staleness::IdenticalRanges) {
            frozen += 1;
        }
        if let Some(p) = &previous {
            let both: Vec<(f32, f32)> = p
                .raw()
                .iter()
                .zip(scan.raw())
                .filter(|(a, b)| a.is_finite() && b.is_finite())
                .map(|(a, b)| (*a, *b))
                .collect();
            if both.len() >= 10 {
                let same = both.iter().filter(|(a, b)| a == b).count();
                closest = closest.max(same as f64 / both.len() as f64);
            }
        }
        previous = Some(scan);
    }
    (judged, frozen, closest)
}

fn millimetres(r: f32) -> f32 {
    if r.is_finite() {
        (r * 1000.0).round() / 1000.0
    } else {
        f32::NAN
    }
}

#[test]
fn simulated_scans_of_every_scenario_never_read_as_frozen() {
    let mut total = 0;
    for name in row_sim::SCENARIOS {
        let spec = row_sim::scenario(name).unwrap();
        for speed in [0.7, 0.05] {
            let mut source =
                FieldScanSource::new(&spec, 11, Carrier::Centreline { start: 2.0, speed });
            let scans = (0..800u32).map(|k| {
                let stamp_ms = 25 * k;
                let mut scan = Scan::empty(BeamGeometry::UST10LX);
                source.next_scan(scan.raw_mut(), stamp_ms);
                for r in scan.raw_mut().iter_mut() {
                    *r = millimetres(*r);
                }
                scan.stamp = Instant::from_millis(u64::from(stamp_ms));
                scan.sensor_stamp = Some(SensorStamp::scip(stamp_ms));
                scan
            });
            let (judged, frozen, closest) = judge_all(scans);
            eprintln!("{name} at {speed} m/s: {judged} scans, {frozen} frozen, at most {:.1} % of returns repeated", closest * 100.0);
            assert_eq!(frozen, 0, "{name} at {speed} m/s");
            assert!(closest < 0.5, "{name} at {speed} m/s: {closest}");
            total += judged;
        }
    }
    eprintln!("{total} simulated scans, none frozen");
}

#[test]
fn the_shipped_scan_file_never_reads_as_frozen() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/data/straight-lane.csv"
    ))
    .unwrap();
    let scans = text.lines().enumerate().map(|(k, line)| {
        let mut scan = Scan::empty(BeamGeometry::UST10LX);
        for (r, v) in scan.raw_mut().iter_mut().zip(line.split(',')) {
            *r = v
                .trim()
                .parse::<f32>()
                .ok()
                .filter(|x| *x > 0.0)
                .unwrap_or(f32::NAN);
        }
        scan.sensor_stamp = Some(SensorStamp::scip(25 * k as u32));
        scan
    });
    let (judged, frozen, closest) = judge_all(scans);
    eprintln!(
        "straight-lane.csv: {judged} scans, {frozen} frozen, at most {:.1} % of returns repeated",
        closest * 100.0
    );
    assert_eq!(judged, 40);
    assert_eq!(frozen, 0);
}

#[test]
fn a_frozen_frame_is_caught_on_the_fourth_scan() {
    let spec = row_sim::scenario("lane-a").unwrap();
    let mut source = FieldScanSource::new(
        &spec,
        11,
        Carrier::Centreline {
            start: 2.0,
            speed: 0.7,
        },
    );
    let mut frame = Scan::empty(BeamGeometry::UST10LX);
    source.next_scan(frame.raw_mut(), 0);
    let scans = (0..6u32).map(|k| {
        let mut s = frame.clone();
        s.sensor_stamp = Some(SensorStamp::scip(25 * k));
        s
    });
    // Scans 0-2 pass, 3, 4 and 5 are frozen.
    assert_eq!(judge_all(scans).1, 3);
}
