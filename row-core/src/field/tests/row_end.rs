//! The row-end count of one scan and the detector that ends the rows.

use super::*;

#[test]
fn rows_continuing_fill_the_box_ahead() {
    let c = counts(&rows(&[-0.38, 0.38, 1.14, -1.14], -1.0, 20.0, 0.18, None));
    assert!(c.left.planted >= 10 && c.right.planted >= 10, "{c:?}");
    assert!(c.left.holds_row() && c.right.holds_row(), "{c:?}");
    assert!(!c.is_open(&RowEndConfig::default()));
}

#[test]
fn rows_ending_leave_the_box_ahead_open() {
    let c = counts(&rows(&[-0.38, 0.38, 1.14, -1.14], -1.0, 0.9, 0.18, None));
    assert_eq!((c.left.planted, c.right.planted, c.blocked), (0, 0, 0));
    assert!(c.is_open(&RowEndConfig::default()));
    // A stray plant in the headland is not a row.
    let mut p = rows(&[-0.38, 0.38], -1.0, 0.9, 0.18, None);
    p.push((2.5, 0.35));
    let c = counts(&p);
    assert!(c.left.planted <= 1 && c.right.planted == 0, "{c:?}");
    assert!(c.is_open(&RowEndConfig::default()));
}

#[test]
fn beams_through_the_rows_to_the_next_ones_out_do_not_make_open_ground() {
    // The lane's rows missing from 1.2 m to 6 m ahead while the rows beside
    // them go on: the beams toward the lane's rows there reach the next
    // rows out, as they do through a row whose stalks stand apart. That
    // tells nothing of the lane's rows, so it is not open ground.
    let config = RowEndConfig::default();
    let mut p = rows(&[-0.38, 0.38], -1.0, 20.0, 0.18, Some((1.2, 6.0)));
    p.extend(rows(&[1.14, -1.14], -1.0, 20.0, 0.18, None));
    let c = counts(&p);
    assert!(c.left.planted <= 1 && c.right.planted <= 1, "{c:?}");
    assert_eq!(c.band_hidden, [0, 0], "{c:?}");
    let [left, right] = c.band_through;
    assert!(
        2 * left > c.band_bins[0] && 2 * right > c.band_bins[1],
        "{c:?}"
    );
    // Seen (nothing hides the box), but not clearly: not open.
    assert!(c.is_seen(&config), "{c:?}");
    assert!(!c.is_clear(&config) && !c.is_open(&config), "{c:?}");
    // Where every row ends, the beams find nothing beyond: open.
    let c = counts(&rows(&[-0.38, 0.38, 1.14, -1.14], -1.0, 1.2, 0.18, None));
    assert_eq!((c.band_hidden, c.band_through), ([0, 0], [0, 0]), "{c:?}");
    assert!(c.is_open(&config), "{c:?}");
}

#[test]
fn headland_weeds_are_not_rows() {
    // Rows ending 0.5 m into the box, then weeds scattered in both bands
    // (more planted bins than a row's stub) and a stray plant.
    let mut p = rows(&[-0.38, 0.38, 1.14, -1.14], -1.0, 1.4, 0.1, None);
    for (x, y) in [
        (2.1, 0.3),
        (2.6, 0.5),
        (3.3, 0.2),
        (3.9, 0.45),
        (2.3, -0.4),
        (3.0, -0.25),
        (3.6, -0.6),
        (4.2, -0.35),
    ] {
        p.push((x, y));
    }
    let c = counts(&p);
    let config = RowEndConfig::default();
    assert!(c.left.planted >= 4 && c.right.planted >= 4, "{c:?}");
    assert!(c.is_open(&config), "{c:?}");
    // Weeds in a row's stub that follow it closely do not make it longer
    // than they are; far ones do not count at all.
    let c = counts(&rows(&[-0.38, 0.38], -1.0, 2.0, 0.1, None));
    let to = c.left.row_to.unwrap();
    assert!((to - 2.0).abs() <= 0.26, "{c:?}");
}

/// Stalk circles every centimetre from `a` to `b`: a leaf in the scan plane.
fn leaf(a: (f32, f32), b: (f32, f32)) -> Vec<(f32, f32)> {
    let n = 1 + (((b.0 - a.0).hypot(b.1 - a.1)) / 0.01) as usize;
    (0..=n)
        .map(|i| {
            let t = i as f32 / n as f32;
            (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))
        })
        .collect()
}

/// Four rows 0.76 m apart from 1 m behind to `end` m ahead, with leaves
/// reaching from both rows of the lane to its middle 1.05 m and 1.6 m ahead.
fn leafy_rows(end: f32) -> Vec<(f32, f32)> {
    let mut p = rows(&[-0.38, 0.38, 1.14, -1.14], -1.0, end, 0.18, None);
    for x in [1.05, 1.6] {
        p.extend(leaf((x, -0.36), (x + 0.05, -0.02)));
        p.extend(leaf((x, 0.36), (x + 0.05, 0.02)));
    }
    p
}

/// Most of both rows' bands are hidden: the rows are neither seen nor open.
fn assert_mostly_hidden(c: &AheadCount, config: &RowEndConfig) {
    let [left, right] = c.band_hidden;
    assert!(
        2 * left > c.band_bins[0] && 2 * right > c.band_bins[1],
        "{c:?}"
    );
    assert!(!c.is_seen(config) && !c.is_open(config), "{c:?}");
}

#[test]
fn leaves_across_the_lane_hide_the_rows_beyond_them() {
    let config = RowEndConfig::default();
    // The rows go on, but leaves reach from both rows to the lane's middle
    // 1.05 m and 1.6 m ahead: the beams toward the rows further out stop on
    // them, in the lane.
    assert_mostly_hidden(&counts(&leafy_rows(20.0)), &config);
    // The same leaves where the rows have ended leave the ground beyond
    // them hidden too: it does not count as open.
    let p = leafy_rows(0.9);
    let c = counts(&p);
    assert!(!c.is_open(&config), "{c:?}");
    // Bare ground beyond the ends: every beam toward the rows' lines gets
    // there.
    let c = counts(&rows(&[-0.38, 0.38, 1.14, -1.14], -1.0, 0.9, 0.18, None));
    assert_eq!(c.band_bins, [14, 14], "{c:?}");
    assert_eq!(c.band_hidden, [0, 0]);
    assert!(c.is_open(&config));
}

#[test]
fn leaves_hide_the_rows_also_for_a_robot_off_centre_and_turned() {
    // As above, with the LiDAR 8 cm left of the lane's middle and turned
    // 4 degrees toward the left row: the bands follow the estimate, not the
    // scan's axes.
    let config = RowEndConfig::default();
    let (y, yaw) = (0.08f32, 4f32.to_radians());
    let state = RowState {
        d_left: 0.38 - y,
        d_right: 0.38 + y,
        heading: yaw,
    };
    let count = |p: &[(f32, f32)]| {
        let scan = scan_of(p, 0.0, y, yaw, Instant::ZERO);
        let table = BeamTable::new(scan.geometry);
        count_ahead(&scan, &table, &state, &config)
    };
    assert_mostly_hidden(&count(&leafy_rows(20.0)), &config);
    // Bare ground beyond the rows' ends: nothing hidden, open.
    let c = count(&rows(&[-0.38, 0.38, 1.14, -1.14], -1.0, 0.9, 0.18, None));
    assert_eq!(c.band_hidden, [0, 0], "{c:?}");
    assert!(c.is_open(&config), "{c:?}");
}

#[test]
fn a_weed_in_front_of_the_lidar_hides_the_box() {
    let mut p = rows(&[-0.38, 0.38], -1.0, 20.0, 0.18, None);
    p.push((0.08, 0.0));
    let scan = scan_of(&p, 0.0, 0.0, 0.0, Instant::ZERO);
    let table = BeamTable::new(scan.geometry);
    let config = RowEndConfig {
        sector: 0.2,
        ..RowEndConfig::default()
    };
    let c = count_ahead(&scan, &table, &RowState::centred(0.76), &config);
    assert!(c.blocked * 2 > c.sector_beams, "{c:?}");
    assert!(!c.is_open(&config));
}

#[test]
fn a_two_metre_gap_is_not_a_row_end() {
    // The gap starting right at the box, and the robot in its middle.
    for (a, b) in [(0.9, 2.9), (-1.0, 1.0), (0.0, 2.0)] {
        let c = counts(&rows(&[-0.38, 0.38], -2.0, 20.0, 0.18, Some((a, b))));
        assert!(
            c.left.holds_row() && c.right.holds_row(),
            "gap {a}..{b}: {c:?}"
        );
    }
}

fn band(planted: &[usize]) -> BandCount {
    let bins: Vec<(usize, f32)> = planted.iter().map(|&k| (k, 0.4)).collect();
    band_at(&bins)
}

/// 14 bins planted at `(bin, sideways position)`.
fn bins_of(planted: &[(usize, f32)]) -> [Option<f32>; 14] {
    let mut bins = [None; 14];
    for &(k, y) in planted {
        bins[k] = Some(y);
    }
    bins
}

/// A band of 14 bins planted at `(bin, sideways position)`.
fn band_at(planted: &[(usize, f32)]) -> BandCount {
    BandCount::of(&bins_of(planted), &RowEndConfig::default())
}

#[test]
fn a_row_is_a_run_of_planted_bins() {
    // Isolated weeds, however many: no row.
    let b = band(&[0, 2, 4, 7, 9, 12]);
    assert_eq!((b.planted, b.longest_run, b.row_to), (6, 1, None));
    let b = band(&[3, 4, 8, 9]);
    assert_eq!(b.row_to, None);
    // Three in a row are; the row goes on over single empty bins.
    let b = band(&[0, 1, 2, 4, 6, 7, 11]);
    assert_eq!(b.longest_run, 3);
    assert!(
        (b.row_to.unwrap() - (1.0 + 0.25 * 8.0)).abs() < 1e-6,
        "{b:?}"
    );
    // The farthest run counts.
    let b = band(&[0, 1, 2, 9, 10, 11]);
    assert!(
        (b.row_to.unwrap() - (1.0 + 0.25 * 12.0)).abs() < 1e-6,
        "{b:?}"
    );
    // Weeds side by side along the row but scattered across the band are
    // no row; a slanted row (a heading error) still is.
    let b = band_at(&[(4, 0.1), (5, 0.5), (6, 0.25), (7, 0.65)]);
    assert_eq!((b.longest_run, b.row_to), (1, None));
    let b = band_at(&[(4, 0.30), (5, 0.34), (6, 0.38), (7, 0.42)]);
    assert_eq!(b.longest_run, 4);
    // A weed right after a row, off its line, does not carry it on.
    let b = band_at(&[(0, 0.4), (1, 0.4), (2, 0.41), (4, 0.1)]);
    assert!((b.row_to.unwrap() - 1.75).abs() < 1e-6, "{b:?}");
    // A run off the row's line right after its last bin is another row: it
    // starts where it starts, not where the first row did.
    let b = band_at(&[(0, 0.4), (1, 0.4), (2, 0.4), (3, 0.1), (4, 0.1), (5, 0.1)]);
    assert!(
        (b.row_to.unwrap() - (1.0 + 0.25 * 6.0)).abs() < 1e-6,
        "{b:?}"
    );
    assert!(
        (b.row_from.unwrap() - (1.0 + 0.25 * 3.0)).abs() < 1e-6,
        "{b:?}"
    );
}

/// Rows end after 0.5 m of open ground, 0.5 m ahead of the LiDAR.
fn short_open_travel() -> RowEndConfig {
    RowEndConfig {
        open_travel: 0.5,
        lead: 0.5,
        ..RowEndConfig::default()
    }
}

fn seen(left: &[usize], right: &[usize]) -> AheadCount {
    AheadCount {
        left: band(left),
        right: band(right),
        sector_beams: 100,
        blocked: 3,
        band_bins: [14, 14],
        band_hidden: [0, 0],
        band_through: [0, 0],
    }
}

#[test]
fn unclear_scans_show_rows_but_no_open_ground() {
    let config = short_open_travel();
    let mut d = RowEndDetector::new(config);
    // Rows on both sides going on to 1 + 0.25 * 4 = 2 m, three scans.
    let both = seen(&[0, 1, 2, 3], &[0, 1, 2, 3]);
    for _ in 0..3 {
        assert!(!d.on_count(both));
    }
    // Past them, 8 of the right band's 14 bins seen through to the next
    // row out: the ground there is not open, and travel does not count.
    let through = AheadCount {
        band_through: [0, 8],
        ..seen(&[], &[])
    };
    assert!(through.is_seen(&config) && !through.is_clear(&config));
    d.travelled(1.6);
    assert!(!d.on_count(through));
    assert_eq!(d.open_for(), None);
    d.travelled(1.0);
    assert!(!d.on_count(through));
    assert_eq!(d.open_for(), None);
    // Rows held in unclear scans still count: the right row is known to go
    // on to 2.5 m ahead.
    let held = AheadCount {
        band_through: [0, 8],
        ..seen(&[], &[0, 1, 2, 3, 4, 5])
    };
    for _ in 0..3 {
        assert!(!d.on_count(held));
    }
    let right = d.known_ahead()[1].unwrap();
    assert!((right - 2.5).abs() < 1e-5, "{right}");
    assert_eq!(d.open_for(), None);
    // Seen clearly, the same empty bands are open ground.
    d.travelled(0.2);
    assert!(!d.on_count(seen(&[], &[])));
    assert_eq!(d.open_for(), Some(0.0));
    d.travelled(0.3);
    assert!(!d.on_count(through));
    // Travel after an unclear scan does not add to it; after a clear one it
    // does.
    d.travelled(0.4);
    assert_eq!(d.open_for(), Some(0.3));
    assert!(!d.on_count(seen(&[], &[])));
    d.travelled(0.1);
    let open = d.open_for().unwrap();
    assert!((open - 0.4).abs() < 1e-6, "{open}");
}

#[test]
fn the_detector_ends_the_rows_where_they_were_seen_to_stop() {
    let config = short_open_travel();
    let mut d = RowEndDetector::new(config);
    let open = seen(&[5], &[]);
    // Rows on both sides, the right one going on to 1 + 0.25 * 6 = 2.5 m,
    // in three scans running.
    let both = seen(&[0, 1, 2, 3], &[0, 1, 2, 3, 4, 5]);
    for _ in 0..3 {
        assert!(!d.on_count(both));
    }
    assert_eq!(d.open_for(), None);
    d.travelled(0.2);
    // Something right in front of the LiDAR hides the box: nothing learnt.
    let hidden = AheadCount {
        blocked: 60,
        ..open
    };
    assert!(!d.on_count(hidden));
    assert_eq!(d.open_for(), None);
    d.travelled(0.6);
    assert!(!d.on_count(open));
    // 2.5 m from where it was seen, 0.8 m travelled since.
    assert!((d.end_ahead().unwrap() - 1.7).abs() < 1e-5);
    d.travelled(0.5);
    // Open long enough, but the end is still 1.2 m ahead.
    assert!(!d.on_count(open));
    // A row flickering into two scans is not a row.
    let right = seen(&[], &[0, 1, 2]);
    let longer = seen(&[], &[0, 1, 2, 3, 4]);
    assert!(!d.on_count(longer));
    assert!(!d.on_count(right));
    assert!(d.open_for().is_some());
    assert!(!d.on_count(open));
    assert!(!d.on_count(longer));
    assert!(!d.on_count(right));
    assert!(d.open_for().is_some());
    assert!((d.end_ahead().unwrap() - 1.2).abs() < 1e-5);
    // Held in the next scan too, it is: the count restarts, and that row
    // went on to at least 1.75 m ahead, at travel 1.3 + 1.75 = 3.05.
    assert!(!d.on_count(longer));
    assert_eq!(d.open_for(), None);
    d.travelled(0.3);
    assert!(!d.on_count(open));
    d.travelled(0.3);
    // Travel behind a hidden box does not count as open.
    assert!(!d.on_count(hidden));
    d.travelled(0.4);
    assert!(!d.on_count(open));
    assert!((d.open_for().unwrap() - 0.3).abs() < 1e-5);
    d.travelled(0.19);
    assert!(!d.on_count(open));
    assert!((d.end_ahead().unwrap() - (3.05 - 2.49)).abs() < 1e-5);
    d.travelled(0.02);
    // Open long enough, the end 0.54 m ahead: not yet.
    assert!(!d.on_count(open));
    d.travelled(0.08);
    assert!(d.on_count(open));
    assert!((d.end_ahead().unwrap() - (3.05 - 2.59)).abs() < 1e-5);
    d.travelled(f32::NAN);
    assert!(d.ended());
    d.reset();
    assert!(!d.ended());
    assert_eq!(d.end_ahead(), None);
}

#[test]
fn the_last_plants_carry_a_known_row_on() {
    let config = RowEndConfig::default();
    // A row known to end 1.5 m ahead; its last plants, too few for a run,
    // follow it closely up to 2.0 m, a weed stands off at 3 m.
    let mut b = band_at(&[(2, 0.40), (3, 0.42), (8, 0.4)]);
    b.carry(
        &bins_of(&[(2, 0.40), (3, 0.42), (8, 0.4)]),
        1.5,
        None,
        &config,
    );
    assert!((b.carried_to.unwrap() - 2.0).abs() < 1e-6, "{b:?}");
    // One empty bin is bridged, two are not; a bin out of line is not.
    let p = [(1, 0.4), (3, 0.4), (6, 0.4)];
    let mut b = band_at(&p);
    b.carry(&bins_of(&p), 1.25, None, &config);
    assert!((b.carried_to.unwrap() - 2.0).abs() < 1e-6, "{b:?}");
    let p = [(1, 0.4), (2, 0.1)];
    let mut b = band_at(&p);
    b.carry(&bins_of(&p), 1.25, None, &config);
    assert!((b.carried_to.unwrap() - 1.5).abs() < 1e-6, "{b:?}");
    let mut b = band_at(&[]);
    b.carry(&bins_of(&[]), 1.25, None, &config);
    assert_eq!(b.carried_to, None);
    // The row's last plant known 0.4 m left of the band's line: a weed
    // right after it but off its line does not carry it on, however many
    // weeds in line with each other follow; the row's own plants do.
    let p = [(1, 0.15), (2, 0.2), (3, 0.22)];
    let mut b = band_at(&p);
    b.carry(&bins_of(&p), 1.25, Some(0.4), &config);
    assert_eq!(b.carried_to, None, "{b:?}");
    let p = [(1, 0.45), (2, 0.2)];
    let mut b = band_at(&p);
    b.carry(&bins_of(&p), 1.25, Some(0.4), &config);
    assert!((b.carried_to.unwrap() - 1.5).abs() < 1e-6, "{b:?}");
    assert_eq!(b.carried_offset, Some(0.45));

    // In the detector: a row seen to 2.5 m, then its last plants.
    let mut d = RowEndDetector::new(config);
    let row = seen(&[0, 1, 2, 3, 4, 5], &[0, 1, 2, 3, 4, 5]);
    for _ in 0..3 {
        d.on_count(row);
    }
    assert_eq!(d.known_ahead(), [Some(2.5), Some(2.5)]);
    assert_eq!(d.known_offsets(), [Some(0.4), Some(0.4)]);
    d.travelled(1.0);
    let mut tail = seen(&[], &[]);
    tail.right.carried_to = Some(2.0);
    tail.right.carried_offset = Some(0.43);
    d.on_count(tail);
    let [l, r] = d.known_ahead();
    assert!((l.unwrap() - 1.5).abs() < 1e-5 && (r.unwrap() - 2.0).abs() < 1e-5);
    assert_eq!(d.known_offsets(), [Some(0.4), Some(0.43)]);
    assert!((d.end_ahead().unwrap() - 2.0).abs() < 1e-5);
}

#[test]
fn rows_never_seen_never_end() {
    let mut d = RowEndDetector::new(RowEndConfig::default());
    assert!(!d.on_count(seen(&[], &[])));
    d.travelled(5.0);
    assert!(!d.on_count(seen(&[], &[])));
    assert_eq!(d.end_ahead(), None);
    assert_eq!(d.open_for(), Some(5.0));
}
/// A detector that has held both rows to 2.5 m ahead for three scans, then
/// seen the bands open while the LiDAR drove 2.2 m on (the rows' end 0.3 m
/// ahead), and the open count.
/// Counts `open` now and after travelling each of `steps`, metres: the end
/// comes with the last step, not before.
fn ends_after(d: &mut RowEndDetector, open: AheadCount, steps: &[f32]) {
    assert!(!d.on_count(open), "the end before any step");
    for (k, &step) in steps.iter().enumerate() {
        d.travelled(step);
        let last = k + 1 == steps.len();
        assert_eq!(d.on_count(open), last, "step {k} of {steps:?}");
    }
}

fn detector_short_of_the_end(config: RowEndConfig) -> (RowEndDetector, AheadCount) {
    let mut d = RowEndDetector::new(config);
    let row = seen(&[0, 1, 2, 3, 4, 5], &[0, 1, 2, 3, 4, 5]);
    for _ in 0..3 {
        d.on_count(row);
    }
    let open = seen(&[], &[]);
    d.on_count(open);
    d.travelled(2.2);
    (d, open)
}

#[test]
fn a_hidden_box_ends_no_rows_at_their_end() {
    // Rows to 2.5 m ahead; open ground for 2.2 m, the end 0.3 m ahead.
    let (mut d, open) = detector_short_of_the_end(RowEndConfig::default());
    let hidden = AheadCount {
        blocked: 60,
        ..open
    };
    // Hidden right there: the rows may go on behind what hides them.
    assert!(!d.on_count(hidden));
    assert!(!d.ended());
    // Seen open again: ended.
    assert!(d.on_count(open));
    // Hidden once the LiDAR is well past the end: ended all the same.
    d.travelled(0.5);
    assert!(!d.on_count(hidden));
    d.travelled(0.4);
    assert!(d.on_count(hidden));
    assert!((d.end_ahead().unwrap() + 0.6).abs() < 1e-5);
}

#[test]
fn rows_back_in_view_end_no_lane_even_before_they_count() {
    let config = RowEndConfig::default();
    // Rows to 2.5 m ahead, then the bands empty (a leaf hiding the rows
    // further out) while the LiDAR drives to 0.3 m before that end.
    let (mut d, open) = detector_short_of_the_end(config);
    assert!(d.open_for().is_some_and(|o| o >= config.open_travel));
    // The rows come back into view, not yet held for `confirm_scans`
    // scans: not the end.
    let back = seen(&[5, 6, 7, 8, 9, 10], &[6, 7, 8, 9, 10, 11]);
    assert!(!d.on_count(back));
    assert!(!d.ended());
    // Held, they go on.
    assert!(!d.on_count(back));
    assert!(!d.on_count(back));
    assert_eq!(d.open_for(), None);
    // One row seen in one scan and hidden again in the next (whatever hid
    // it still in the way): no end for a quarter metre after, then the end.
    let (mut d2, _) = detector_short_of_the_end(config);
    assert!(!d2.on_count(seen(&[5, 6, 7, 8, 9, 10], &[])));
    ends_after(&mut d2, open, &[0.2, 0.06]);
    // A short line of headland weeds in one scan is no row coming back.
    let (mut d3, _) = detector_short_of_the_end(config);
    assert!(d3.on_count(seen(&[8, 9, 10], &[])));
}

#[test]
fn both_rows_long_in_one_scan_restart_the_open_ground() {
    let config = RowEndConfig::default();
    // Rows to 2.5 m ahead, then open ground while the LiDAR drives 3.5 m:
    // the rows' known end is a metre behind it, so a row in view short of
    // that end holds nothing off.
    let (mut d, open) = detector_short_of_the_end(config);
    d.travelled(1.3);
    assert!(d.end_ahead().is_some_and(|e| e < -0.9));
    // Both rows seen again, long, in one scan (past a leaf, or after a
    // stretch seen at a grazing angle): they go on, not yet counted.
    let back = seen(&[2, 3, 4, 5, 6, 7, 8], &[1, 2, 3, 4, 5, 6, 7, 8, 9]);
    assert!(!d.on_count(back));
    assert_eq!(d.open_for(), None);
    // Known to go on to the far edge of the longer run, 3.5 m ahead.
    let ahead = d.known_ahead();
    assert!(
        ahead[1].is_some_and(|e| (e - 3.5).abs() < 1e-4),
        "{ahead:?}"
    );
    // Open again: a metre more of it, and the LiDAR within half a metre of
    // where the rows were seen to go on to, before the end.
    ends_after(&mut d, open, &[1.0, 1.95, 0.1]);
    // One long row alone, the other band empty, is not enough there.
    let (mut d2, _) = detector_short_of_the_end(config);
    d2.travelled(1.3);
    assert!(d2.on_count(seen(&[2, 3, 4, 5, 6, 7, 8], &[])));
}

#[test]
fn a_long_row_beside_what_hides_the_box_keeps_the_lane_going() {
    let config = RowEndConfig::default();
    // Rows to 2.5 m ahead, then the bands empty for 2.2 m (the heading
    // swung, the rows' plants out of line): the end 0.3 m ahead.
    let (mut d, open) = detector_short_of_the_end(config);
    // A leaf right in front hides the sector ahead, but the right band
    // shows its row in line from 2.0 m to 3.75 m ahead.
    let hidden_row = AheadCount {
        blocked: 60,
        ..seen(&[], &[4, 5, 6, 7, 8, 9, 10])
    };
    assert!(!hidden_row.is_seen(&config));
    assert!(!d.on_count(hidden_row));
    assert_eq!(d.open_for(), None);
    // Seen open in the next scan: not the end, the rows went on.
    assert!(!d.on_count(open));
    assert!((d.end_ahead().unwrap() - 3.75).abs() < 1e-5);
    // Open for a metre more, but that row's end still ahead: not yet; once
    // the LiDAR is within half a metre of it, the end.
    d.travelled(1.0);
    assert!(!d.on_count(open));
    d.travelled(2.3);
    assert!(d.on_count(open));
    // A short line of weeds beside a hidden box is no row going on.
    let (mut d2, open2) = detector_short_of_the_end(config);
    let hidden_weeds = AheadCount {
        blocked: 60,
        ..seen(&[8, 9, 10], &[])
    };
    assert!(!d2.on_count(hidden_weeds));
    assert!(d2.on_count(open2));
}

#[test]
fn rows_ending_well_before_the_previous_lane_need_more_open_ground() {
    let mut ff = field_follower(FieldConfig::default());
    let open = seen(&[], &[]);
    let row = seen(&[0, 1, 2, 3, 4, 5], &[0, 1, 2, 3, 4, 5]);
    let ends_at = |ff: &mut FieldFollower<N>, pos: Option<f32>, open_m: f32| {
        ff.detector.reset();
        ff.lane_pos = pos;
        for _ in 0..3 {
            ff.detector.on_count(row);
        }
        ff.detector.on_count(open);
        // The rows end 2.5 m ahead; the LiDAR drives to 0.2 m before it.
        ff.detector.travelled(2.3);
        if let Some(p) = ff.lane_pos.as_mut() {
            *p += 2.3;
        }
        ff.detector.travelled(open_m - 2.3);
        ff.detector.on_count(open);
        assert!(ff.detector.ended() || open_m < 2.3);
        ff.end_is_plausible()
    };
    // No lane before: any end goes.
    assert!(ends_at(&mut ff, Some(20.0), 2.3));
    // The previous lane's rows ended at 60 m: an end at 42.5 m is taken
    // for a gap until the ground has been open for 2.5 m.
    ff.prior_end = Some(60.0);
    assert!(!ends_at(&mut ff, Some(40.0), 2.3));
    assert!(ends_at(&mut ff, Some(40.0), 2.6));
    // Ends near the previous lane's are taken at once, and without knowing
    // where in the lane the robot is (put down in it), so is any end.
    assert!(ends_at(&mut ff, Some(56.0), 2.3));
    assert!(!ends_at(&mut ff, Some(55.0), 2.3));
    assert!(ends_at(&mut ff, None, 2.3));
}

#[test]
fn short_runs_past_the_expected_end_are_clutter() {
    let config = RowEndConfig::default();
    // Rows known to end 1.5 m ahead (bins 0-1 of three scans), then a run
    // of three bins standing apart, 2.5-3.25 m ahead, in three scans.
    let ends = [0, 1];
    let clutter = seen(&[6, 7, 8], &[]);
    let run = |expected: Option<f32>, later: AheadCount| {
        let mut d = RowEndDetector::new(config);
        d.expect_end(expected);
        let near = seen(&[0, 1, 2, 3], &[0, 1, 2, 3]);
        for _ in 0..3 {
            d.on_count(near);
        }
        d.travelled(0.5);
        d.expect_end(expected.map(|e| e - 0.5));
        d.on_count(seen(&ends, &ends));
        for _ in 0..3 {
            d.on_count(later);
        }
        (d.open_for().is_some(), d.known_ahead()[0])
    };
    // Expected to end 3 m ahead: the short run there is clutter.
    let (open, left) = run(Some(3.5), clutter);
    assert!(open);
    assert!((left.unwrap() - 1.5).abs() < 1e-5, "{left:?}");
    // Not expected to end there, or no expectation: the row goes on.
    for expected in [Some(6.0), None] {
        let (open, left) = run(expected, clutter);
        assert!(!open, "{expected:?}");
        assert!((left.unwrap() - 3.25).abs() < 1e-5, "{left:?}");
    }
    // A long run apart, or one running out of the box, is the row going on.
    for later in [seen(&[6, 7, 8, 9, 10, 11], &[]), seen(&[11, 12, 13], &[])] {
        let (open, _) = run(Some(3.5), later);
        assert!(!open, "{later:?}");
    }
}

#[test]
fn well_past_the_expected_end_only_long_rows_go_on() {
    let config = RowEndConfig::default();
    let mut d = RowEndDetector::new(config);
    // Expected to end 2 m ahead; rows seen to 2.0 m (left) and 2.25 m.
    d.expect_end(Some(2.0));
    for _ in 0..3 {
        d.on_count(seen(&[0, 1, 2, 3], &[0, 1, 2, 3, 4]));
    }
    // A short run joined to the left row's end, out to 3.25 m: beyond the
    // expected end plus a metre, clutter.
    for _ in 0..3 {
        d.on_count(seen(&[4, 5, 6, 7, 8], &[]));
    }
    assert!(d.open_for().is_some());
    let [l, r] = d.known_ahead();
    assert!((l.unwrap() - 2.0).abs() < 1e-5 && (r.unwrap() - 2.25).abs() < 1e-5);
    // Carried on by single bins that far: not either.
    let mut tail = seen(&[], &[]);
    tail.left.carried_to = Some(3.5);
    d.on_count(tail);
    assert!((d.known_ahead()[0].unwrap() - 2.0).abs() < 1e-5);
    // One row's end carried a metre and more past the other's and past the
    // expected end (by clutter the expectation did not know of yet): the
    // rows end at the nearer.
    let mut d = RowEndDetector::new(config);
    for _ in 0..3 {
        d.on_count(seen(&[0, 1, 2, 3], &[0, 1, 2, 3, 4, 5, 6, 7, 8, 9]));
    }
    d.on_count(seen(&[], &[]));
    assert!((d.end_ahead().unwrap() - 3.5).abs() < 1e-5);
    d.expect_end(Some(2.0));
    assert!((d.end_ahead().unwrap() - 2.0).abs() < 1e-5);
}

#[test]
fn short_runs_do_not_carry_a_row_a_metre_past_the_other() {
    let config = RowEndConfig::default();
    let all: Vec<usize> = (0..14).collect();
    // A first lane (nothing expected): both rows run on out of the box to
    // 4.5 m; 3 m on, the left band is empty and the right one shows `later`
    // (2-2.75 m ahead) in three scans; then the box is open for 1 m.
    let run = |later: AheadCount| {
        let mut d = RowEndDetector::new(config);
        for _ in 0..3 {
            d.on_count(seen(&all, &all));
        }
        d.travelled(3.0);
        d.on_count(seen(&[], &[]));
        for _ in 0..3 {
            d.on_count(later);
        }
        d.travelled(1.0);
        d.on_count(seen(&[], &[]));
        d.travelled(1.0);
        let ended = d.on_count(seen(&[], &[]));
        (ended, d.end_ahead())
    };
    // A short run 1.25 m past the left row's end: headland clutter; the
    // rows end with the left one, now 0.5 m behind the LiDAR.
    let (ended, end) = run(seen(&[], &[4, 5, 6]));
    assert!(ended, "{end:?}");
    assert!((end.unwrap() + 0.5).abs() < 1e-5, "{end:?}");
    // The right row itself, seen as a long run that far: it goes on.
    let (ended, end) = run(seen(&[], &[0, 1, 2, 3, 4, 5, 6]));
    assert!(!ended, "{end:?}");
    assert!((end.unwrap() - 0.75).abs() < 1e-5, "{end:?}");
    // Ragged ends, under a metre apart: the farther one.
    let (ended, end) = run(seen(&[], &[2, 3, 4]));
    assert!(!ended || end.unwrap() <= 0.5);
    assert!((end.unwrap() - 0.25).abs() < 1e-5, "{end:?}");
}

/// Rows seen ending 2.5 m ahead, then open ground, the LiDAR driven to
/// 0.2 m short of their end: the detector has ended them.
fn drive_past_rows_ending_ahead(detector: &mut RowEndDetector) {
    let row = seen(&[0, 1, 2, 3, 4, 5], &[0, 1, 2, 3, 4, 5]);
    let open = seen(&[], &[]);
    for _ in 0..3 {
        detector.on_count(row);
    }
    detector.on_count(open);
    detector.travelled(2.3);
    detector.on_count(open);
    assert!(detector.ended());
}

#[test]
fn a_lane_with_a_reset_still_bounds_the_next_lanes_length() {
    let mut ff = field_follower(FieldConfig::default());
    // An operator puts the robot back 30 m into its first lane.
    ff.lane_pos = Some(30.0);
    ff.reset();
    assert_eq!(ff.lane_pos, Some(30.0), "the lane position goes on");
    // In that lane any end goes, as where it is is only a lower bound.
    ff.prior_end = Some(60.0);
    ff.lane_pos = Some(40.0);
    drive_past_rows_ending_ahead(&mut ff.detector);
    assert!(
        ff.end_is_plausible(),
        "a short position must not hold the end off"
    );
    // Its rows end 60 m in by its count: a lower bound for the next lane.
    ff.lane_pos = Some(59.8);
    let state = crate::estimator::RowState {
        d_left: 0.38,
        d_right: 0.38,
        heading: 0.0,
    };
    ff.row_ended(Instant::from_micros(1), &state);
    assert!(ff.prior_end.is_some_and(|e| (e - 60.0).abs() < 0.3));
    assert!(ff.prior_end_short);
    // The next lane, entered from the headland: an end 20 m short of that
    // bound is taken for a gap until the ground has been open 2.5 m.
    ff.lane_pos = Some(37.7);
    ff.lane_pos_short = false;
    ff.detector.reset();
    drive_past_rows_ending_ahead(&mut ff.detector);
    assert!(!ff.end_is_plausible(), "an end 20 m early was taken");
}
