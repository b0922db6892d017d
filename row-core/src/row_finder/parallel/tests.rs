//! Tests of the parallel-rows finder on walls of points.

use super::*;
use crate::row_finder::neighbour_row::wall_pieces;

/// The finder for walls of points, which have no stalk radius.
fn wall_finder() -> ParallelRowFinder<1081> {
    ParallelRowFinder::new(ParallelFinderConfig {
        stalk_radius: 0.0,
        ..Default::default()
    })
    .unwrap()
}

/// A scan of two straight walls of points at `y = d_left` and `y = -d_right`
/// in the row frame, seen by a robot at heading `phi`.
fn walls(d_left: f32, d_right: f32, phi: f32) -> Scan<1081> {
    let g = BeamGeometry::UST10LX;
    let mut scan: Scan<1081> = Scan::empty(g);
    for (i, r) in scan.raw_mut().iter_mut().enumerate() {
        let a = g.angle(i) + phi;
        let (s, c) = (libm::sinf(a), libm::cosf(a));
        for wall in [d_left, -d_right] {
            if s * wall > 0.0 {
                let t = wall / s;
                if t * c > 0.15 && t * c < 2.0 {
                    *r = t;
                }
            }
        }
    }
    scan
}

#[test]
fn straight_rows_are_found_with_heading() {
    let mut f = wall_finder();
    let scan = walls(0.33, 0.42, 0.08);
    let mut prior = RowState {
        d_left: 0.375,
        d_right: 0.375,
        heading: 0.0,
    };
    // One scan moves the heading most of the way from the prior (the
    // slope ridge holds the rest back); fed back, it converges.
    let first = f.find_with_prior(&scan, &prior);
    assert!(first.heading > 0.05 && first.heading < 0.08, "{first:?}");
    for _ in 0..5 {
        let m = f.find_with_prior(&scan, &prior);
        prior = m.state();
    }
    let m = f.find_with_prior(&scan, &prior);
    assert!(m.valid_left && m.valid_right, "{m:?}");
    assert!((m.heading - 0.08).abs() < 0.01, "{m:?}");
    assert!((m.d_left - 0.33).abs() < 0.01, "{m:?}");
    assert!((m.d_right - 0.42).abs() < 0.01, "{m:?}");
}

#[test]
fn a_tilted_leaf_does_not_turn_the_heading() {
    let mut f = wall_finder();
    let mut scan = walls(0.375, 0.375, 0.0);
    // A leaf from (0.3, 0.36) to (0.8, 0.15): dense, close, tilted 23°.
    let g = BeamGeometry::UST10LX;
    for i in 0..1081 {
        let a = g.angle(i);
        let (s, c) = (libm::sinf(a), libm::cosf(a));
        // Intersect the beam with the segment.
        let (x0, y0, x1, y1) = (0.3f32, 0.36f32, 0.8f32, 0.15f32);
        let (dx, dy) = (x1 - x0, y1 - y0);
        let den = c * dy - s * dx;
        if den.abs() < 1e-6 {
            continue;
        }
        let t = (x0 * dy - y0 * dx) / den;
        let u = (x0 * s - y0 * c) / den;
        if t > 0.0 && (0.0..=1.0).contains(&u) && t < scan.raw()[i].min(100.0) {
            scan.raw_mut()[i] = t;
        }
    }
    let m = f.find_with_prior(&scan, &RowState::centred(0.75));
    assert!(m.valid_right, "{m:?}");
    assert!(m.heading.abs() < 0.02, "{m:?}");
    assert!((m.d_right - 0.375).abs() < 0.02, "{m:?}");
}

#[test]
fn one_row_alone_is_measured_and_the_other_is_held() {
    let mut f = wall_finder();
    let scan = walls(0.35, 50.0, 0.0);
    let prior = RowState {
        d_left: 0.36,
        d_right: 0.39,
        heading: 0.0,
    };
    let m = f.find_with_prior(&scan, &prior);
    assert!(m.valid_left && !m.valid_right, "{m:?}");
    assert!((m.d_left - 0.35).abs() < 0.01);
    assert_eq!(m.d_right, 0.39);
    assert!(m.heading.abs() < 0.01);
}

#[test]
fn a_hidden_row_is_placed_from_the_row_beyond_the_other() {
    let mut f = wall_finder();
    // Left row at 0.30 m (seen from 0.6 m on, so that the row beyond
    // shows through), its neighbour 0.62 m farther; no right row.
    let scan = wall_pieces(&[(0.30, 0.6, 2.0), (0.92, 0.15, 2.0)]);
    let prior = RowState::centred(0.75);
    let m = f.find_with_prior(&scan, &prior);
    assert!(m.valid_left && m.valid_right, "{m:?}");
    assert_eq!(m.left.verdict, SideVerdict::Valid);
    assert_eq!(m.right.verdict, SideVerdict::FromNeighbour);
    assert!((m.d_left - 0.30).abs() < 0.01, "{m:?}");
    assert!((m.d_right - 0.32).abs() < 0.015, "{m:?}");
    // Only while the rows are being found: later the filter's width holds.
    for _ in 0..REFINE_SCANS {
        f.find_with_prior(&scan, &prior);
    }
    let m = f.find_with_prior(&scan, &prior);
    assert!(m.valid_left && !m.valid_right, "{m:?}");
    assert_eq!(m.d_right, prior.d_right);
}

/// The corridor after one scan of `pieces` (walls: offset, start, end,
/// metres), the finder expecting the plot being left: rows 0.30 m left
/// and 0.40 m right.
fn corridor_past_an_alley(
    pieces: &[(f32, f32, f32)],
    config: ParallelFinderConfig,
) -> Option<Corridor> {
    let prior = RowState {
        d_left: 0.30,
        d_right: 0.40,
        heading: 0.0,
    };
    let mut f = ParallelRowFinder::<1081>::new(ParallelFinderConfig {
        stalk_radius: 0.0,
        ..config
    })
    .unwrap();
    f.find_with_prior(&wall_pieces(pieces), &prior);
    f.corridor()
}

/// The plot being left ends 0.6 m ahead (rows 0.30 m left, 0.40 m right);
/// the next plot stands from 1.1 m to 2.1 m, rows 0.42 m left, 0.33 m right.
const ALLEY: [(f32, f32, f32); 4] = [
    (0.30, 0.12, 0.6),
    (-0.40, 0.12, 0.6),
    (0.42, 1.1, 2.1),
    (-0.33, 1.1, 2.1),
];

#[test]
fn past_an_alley_the_old_plots_row_inside_the_new_lane_bounds_the_corridor() {
    // The plot being left ends 0.6 m ahead; the next plot from 1.1 m:
    // rows 0.42 m left, 0.33 m right. Its left row stands 0.12 m outside
    // the old one.
    let alley = ALLEY;
    let c = corridor_past_an_alley(&alley, ParallelFinderConfig::default()).unwrap();
    assert!(c.left_inset > 0.08 && c.left_inset < 0.14, "{c:?}");
    assert_eq!(c.right_inset, 0.0, "{c:?}");
    // Without the alley cut nothing past the alley is told apart.
    let off = ParallelFinderConfig {
        alley_cut: false,
        ..Default::default()
    };
    assert_eq!(corridor_past_an_alley(&alley, off), None);
}

#[test]
fn an_alley_starts_a_new_section_unless_the_cut_is_off() {
    let alley = wall_pieces(&ALLEY);
    let prior = RowState {
        d_left: 0.30,
        d_right: 0.40,
        heading: 0.0,
    };
    let section = |alley_cut: bool| {
        let mut f = ParallelRowFinder::<1081>::new(ParallelFinderConfig {
            stalk_radius: 0.0,
            alley_cut,
            ..Default::default()
        })
        .unwrap();
        f.find_with_prior(&alley, &prior);
        f.new_section()
    };
    assert!(section(true));
    assert!(!section(false));
}

#[test]
fn an_old_row_ending_on_one_side_only_bounds_nothing() {
    // As above, but the plot being left shows only its left row (a gap
    // in one row, not an alley across both): no bound begins.
    let gap = [(0.30, 0.12, 0.6), (0.42, 1.1, 2.1), (-0.33, 1.1, 2.1)];
    assert_eq!(
        corridor_past_an_alley(&gap, ParallelFinderConfig::default()),
        None
    );
}

#[test]
fn both_old_rows_ending_and_one_row_ahead_found_start_no_bound() {
    // Both rows of the plot being left end 0.6 m ahead; of the plot
    // ahead only the left row is long enough to be accepted (the right
    // one shows 0.2 m, as when leaves hide it).
    let alley = [
        (0.30, 0.12, 0.6),
        (-0.40, 0.12, 0.6),
        (0.42, 1.1, 2.1),
        (-0.33, 1.1, 1.3),
    ];
    // Both rows ahead must be found: nothing bounds the lane.
    assert_eq!(
        corridor_past_an_alley(&alley, ParallelFinderConfig::default()),
        None
    );
}

#[test]
fn a_narrow_lane_known_to_the_estimator_has_no_corridor() {
    // A lane 0.50 m wide where 0.76 m is nominal, the robot centred and
    // knowing it. Measured from the centred nominal lane, each row's own
    // points reach into it; handed over from the estimator's rows, they
    // reach nowhere.
    let walls = [(0.25, 0.12, 2.1), (-0.25, 0.12, 2.1)];
    let prior = RowState::centred(0.5);
    let mut f = wall_finder();
    f.find_with_prior(&wall_pieces(&walls), &prior);
    assert_eq!(f.corridor(), None);
}

#[test]
fn an_empty_scan_is_invalid_and_finite() {
    let mut f = wall_finder();
    let scan: Scan<1081> = Scan::empty(BeamGeometry::UST10LX);
    let m = f.find(&scan, 0.1);
    assert!(!m.valid_left && !m.valid_right && !m.valid_heading);
    assert!(m.d_left.is_finite() && m.d_right.is_finite() && m.heading.is_finite());
    assert!((m.heading - 0.1).abs() < 1e-6);
}

#[test]
fn bad_config_is_named() {
    let c = ParallelFinderConfig {
        max_gate: 0.01,
        ..Default::default()
    };
    assert_eq!(
        ParallelRowFinder::<16>::new(c).err(),
        Some(ConfigError { field: "max_gate" })
    );
}
