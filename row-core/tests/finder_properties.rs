//! The `pl` row finder on synthetic two-row scans: stalks 18–30 mm every
//! ~0.1 m, lane width 0.55–1.05 m, robot offset within ±40 % of the half-lane,
//! heading within ±15°, 13 mm noise, 1 % dropouts, a few leaves. After a few
//! scans of the same geometry it must recover both distances within 3 cm and
//! the heading within 2° in at least 95 % of the cases.
//!
//! The 400 lanes come from proptest's deterministic generator, so the rate
//! printed (`cargo test -p row-core --test finder_properties -- --nocapture`)
//! is the same on every run and every machine, and moves only when the finder
//! or the generator does.

mod support;

use proptest::prelude::*;
use row_core::{HistogramRowFinder, Instant, RowFinder, RowFinderConfig};
use std::cell::Cell;
use support::{deterministic_runner, Lane, World};

fn lanes() -> impl Strategy<Value = (Lane, u64)> {
    (
        0.55f32..1.05,
        -0.4f32..0.4,
        -15.0f32..15.0,
        0usize..4,
        any::<u64>(),
    )
        .prop_map(|(width, frac, heading_deg, leaves, seed)| {
            let lane = Lane {
                width,
                offset: frac * 0.5 * width,
                heading: heading_deg.to_radians(),
                leaves,
            };
            (lane, seed)
        })
}

/// Runs five scans of one geometry and reports (distance errors, heading error).
fn recover(lane: &Lane, seed: u64) -> (f32, f32, f32) {
    let world = World::generate(lane, seed);
    let mut finder: HistogramRowFinder<1081> =
        HistogramRowFinder::new(RowFinderConfig::default()).unwrap();
    let mut prior = 0.0;
    let mut last = None;
    for k in 0..5u64 {
        let scan = world.scan(lane, seed.wrapping_add(k), Instant::from_millis(25 * k));
        let m = finder.find(&scan, prior);
        prior = m.heading;
        last = Some(m);
    }
    let m = last.unwrap();
    (
        (m.d_left - lane.d_left()).abs(),
        (m.d_right - lane.d_right()).abs(),
        (m.heading - lane.heading).abs().to_degrees(),
    )
}

#[test]
fn recovers_the_rows_in_at_least_95_percent_of_cases() {
    let cases = 400u32;
    let ok = Cell::new(0u32);
    // A fixed generator: the same 400 lanes every time.
    let mut runner = deterministic_runner(cases);
    runner
        .run(&lanes(), |(lane, seed)| {
            let (el, er, eh) = recover(&lane, seed);
            if el <= 0.03 && er <= 0.03 && eh <= 2.0 {
                ok.set(ok.get() + 1);
            }
            Ok(())
        })
        .unwrap();
    let rate = f64::from(ok.get()) / f64::from(cases);
    println!(
        "pl finder recovered {:.1} % of {cases} synthetic lanes ({} of {cases})",
        100.0 * rate,
        ok.get()
    );
    assert!(rate >= 0.95, "recovered only {:.1} %", 100.0 * rate);
}

#[test]
fn a_centred_aligned_robot_is_measured_exactly() {
    let lane = Lane {
        width: 0.76,
        offset: 0.0,
        heading: 0.0,
        leaves: 0,
    };
    let (el, er, eh) = recover(&lane, 7);
    assert!(el < 0.02 && er < 0.02 && eh < 1.0, "{el} {er} {eh}");
}

#[test]
fn an_empty_scan_keeps_the_last_values_and_marks_them_invalid() {
    let lane = Lane {
        width: 0.76,
        offset: 0.1,
        heading: 0.05,
        leaves: 0,
    };
    let world = World::generate(&lane, 3);
    let mut finder: HistogramRowFinder<1081> =
        HistogramRowFinder::new(RowFinderConfig::default()).unwrap();
    let m1 = finder.find(&world.scan(&lane, 3, Instant::ZERO), 0.0);
    assert!(m1.valid_left && m1.valid_right);
    let empty = row_core::Scan::default();
    let m2 = finder.find(&empty, m1.heading);
    assert!(!m2.valid_left && !m2.valid_right && !m2.valid_heading);
    assert_eq!(
        (m2.d_left, m2.d_right, m2.heading),
        (m1.d_left, m1.d_right, m1.heading)
    );
}
