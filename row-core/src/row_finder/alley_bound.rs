//! The plot being left, as bounds of the lane the body passes through. At an
//! alley between plots the finder fits the plot ahead, but the body (behind
//! the LiDAR) is still beside the last stalks of the plot it is leaving; when
//! that plot's rows stand inside the new plot's lane, the body must keep
//! between them until its rear is past them. The bound is how far each old
//! row's near faces stand inside the new plot's row on its side (metres),
//! held for a while after the old plot was last seen ahead (the LiDAR is at
//! the front of the body).

use crate::time::Instant;

use super::clearance::Corridor;

/// Old rows standing less far inside the new ones than this are the same
/// row measured twice, metres (face scatter, a plot planted in line).
const SAME_ROW: f32 = 0.02;

/// The last plot's rows as reaches into the lane ahead (see the module docs).
#[derive(Clone, Copy, Debug, Default)]
pub struct AlleyBound {
    held: Option<Held>,
}

/// A bound with the time the old plot was last seen.
#[derive(Clone, Copy, Debug)]
struct Held {
    /// Reach of the old left row inside the new one, metres (0: none).
    left: f32,
    /// Reach of the old right row inside the new one, metres (0: none).
    right: f32,
    at: Instant,
}

/// How far an old row's face at `old` stands inside the new row's face at
/// `new`, both measured inward from the robot's side of that row, metres;
/// 0 when it stands outside or in line (within [`SAME_ROW`]).
fn reach(old: Option<f32>, new: f32) -> Option<f32> {
    let r = new - old?;
    if !r.is_finite() {
        return None;
    }
    Some(if r > SAME_ROW { r } else { 0.0 })
}

impl AlleyBound {
    /// No plot being left.
    pub const fn new() -> Self {
        AlleyBound { held: None }
    }

    /// The plot being left seen at `now`: its rows' near faces stand `old`
    /// metres to the left and right of the robot (each `None` when not
    /// seen), the new plot's at `new` (left, right; metres, both positive
    /// outward). A side not seen keeps the reach it had while that is still
    /// held (seen at most `hold` seconds before); when neither side is
    /// seen nothing changes, so the hold runs out from the last sighting.
    /// With nothing held, a bound begins only if `starts` (the caller's
    /// judgement that this is an alley across both rows).
    pub fn observe(
        &mut self,
        old: (Option<f32>, Option<f32>),
        new: (f32, f32),
        now: Instant,
        hold: f32,
        starts: bool,
    ) {
        let (left, right) = (reach(old.0, new.0), reach(old.1, new.1));
        if left.is_none() && right.is_none() {
            return;
        }
        let live = self
            .held
            .filter(|h| now.seconds_since(h.at).is_some_and(|age| age <= hold));
        if live.is_none() && !starts {
            return;
        }
        let keep = |r: Option<f32>, held: fn(&Held) -> f32| {
            r.or_else(|| live.as_ref().map(held)).unwrap_or(0.0)
        };
        self.held = Some(Held {
            left: keep(left, |h| h.left),
            right: keep(right, |h| h.right),
            at: now,
        });
    }

    /// The reaches (left, right; metres) at `now`, if the old plot was seen
    /// at most `hold` seconds before and one of its rows stands inside.
    pub fn reaches(&self, now: Instant, hold: f32) -> Option<(f32, f32)> {
        let h = self.held?;
        let age = now.seconds_since(h.at)?;
        ((0.0..=hold).contains(&age) && (h.left > 0.0 || h.right > 0.0))
            .then_some((h.left, h.right))
    }

    /// Forgets the plot.
    pub fn reset(&mut self) {
        self.held = None;
    }
}

/// The corridor `obstacles` (if any) in a lane `lane` metres wide, bounded
/// also by the old plot's rows reaching `reaches` (left, right; metres) in:
/// each side's deeper bound. When that leaves less than `min_width` metres
/// the old rows are taken for something else (a misread plot, clutter) and
/// only `obstacles` bound the lane, as the corridor does for clutter.
pub fn bounded(
    obstacles: Option<Corridor>,
    lane: f32,
    reaches: (f32, f32),
    min_width: f32,
) -> Option<Corridor> {
    let (l, r) = obstacles.map_or((0.0, 0.0), |c| (c.left_inset, c.right_inset));
    let (left_inset, right_inset) = (l.max(reaches.0), r.max(reaches.1));
    let width = lane - left_inset - right_inset;
    if width.is_finite() && width >= min_width {
        Some(Corridor {
            left_inset,
            right_inset,
            width,
        })
    } else {
        obstacles
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_old_row_inside_the_new_lane_bounds_it_until_the_hold_ends() {
        let mut b = AlleyBound::new();
        // Old plot's left row 0.30 m left, the new one's 0.42 m: the old row
        // stands 0.12 m inside; the old right row stands outside the new one.
        b.observe(
            (Some(0.30), Some(0.40)),
            (0.42, 0.33),
            Instant::from_millis(0),
            1.0,
            true,
        );
        let (l, r) = b.reaches(Instant::from_millis(500), 1.0).unwrap();
        assert!((l - 0.12).abs() < 1e-6, "{l}");
        assert_eq!(r, 0.0);
        assert_eq!(b.reaches(Instant::from_millis(1100), 1.0), None);
    }

    #[test]
    fn rows_in_line_or_unseen_bound_nothing() {
        let mut b = AlleyBound::new();
        b.observe(
            (Some(0.37), Some(0.38)),
            (0.38, 0.385),
            Instant::from_millis(0),
            1.0,
            true,
        );
        assert_eq!(b.reaches(Instant::from_millis(0), 1.0), None);
        b.observe(
            (None, None),
            (0.5, 0.5),
            Instant::from_millis(25),
            1.0,
            true,
        );
        assert_eq!(b.reaches(Instant::from_millis(25), 1.0), None);
        b.observe(
            (Some(f32::NAN), None),
            (0.5, 0.5),
            Instant::from_millis(50),
            1.0,
            true,
        );
        assert_eq!(b.reaches(Instant::from_millis(50), 1.0), None);
    }

    #[test]
    fn a_side_not_seen_again_keeps_its_reach() {
        let mut b = AlleyBound::new();
        b.observe(
            (Some(0.30), Some(0.30)),
            (0.40, 0.35),
            Instant::from_millis(0),
            1.0,
            true,
        );
        b.observe(
            (None, Some(0.30)),
            (0.40, 0.38),
            Instant::from_millis(25),
            1.0,
            true,
        );
        let (l, r) = b.reaches(Instant::from_millis(25), 1.0).unwrap();
        assert!(
            (l - 0.10).abs() < 1e-6 && (r - 0.08).abs() < 1e-6,
            "{l} {r}"
        );
        b.reset();
        assert_eq!(b.reaches(Instant::from_millis(25), 1.0), None);
    }

    #[test]
    fn the_deeper_bound_of_obstacles_and_old_rows_counts() {
        let obstacles = Corridor {
            left_inset: 0.05,
            right_inset: 0.2,
            width: 0.5,
        };
        let c = bounded(Some(obstacles), 0.75, (0.1, 0.1), 0.4).unwrap();
        assert!((c.left_inset - 0.1).abs() < 1e-6);
        assert!((c.right_inset - 0.2).abs() < 1e-6);
        assert!((c.width - 0.45).abs() < 1e-6);
        let c = bounded(None, 0.75, (0.0, 0.12), 0.4).unwrap();
        assert_eq!(c.left_inset, 0.0);
        assert!((c.width - 0.63).abs() < 1e-6);
        // Old rows that would leave less than the narrowest corridor bound
        // nothing: only the obstacles do.
        assert_eq!(bounded(None, 0.75, (0.2, 0.2), 0.4), None);
        assert_eq!(
            bounded(Some(obstacles), 0.75, (0.2, 0.2), 0.4),
            Some(obstacles)
        );
    }

    #[test]
    fn a_reach_held_past_its_time_is_not_carried_to_a_later_alley() {
        let mut b = AlleyBound::new();
        b.observe(
            (Some(0.30), Some(0.30)),
            (0.40, 0.35),
            Instant::from_millis(0),
            0.6,
            true,
        );
        // Neither old row seen: the hold runs out from the last sighting.
        b.observe(
            (None, None),
            (0.40, 0.35),
            Instant::from_millis(500),
            0.6,
            true,
        );
        assert_eq!(b.reaches(Instant::from_millis(700), 0.6), None);
        // Ten seconds on, another alley shows only its right row: the old
        // left reach is not brought back.
        b.observe(
            (None, Some(0.30)),
            (0.40, 0.38),
            Instant::from_millis(10_000),
            0.6,
            true,
        );
        let (l, r) = b.reaches(Instant::from_millis(10_000), 0.6).unwrap();
        assert_eq!(l, 0.0);
        assert!((r - 0.08).abs() < 1e-6, "{r}");
    }

    #[test]
    fn one_old_row_alone_starts_no_bound_but_keeps_one_going() {
        let mut b = AlleyBound::new();
        // Only the left old row seen ending (a gap in one row): no bound.
        b.observe(
            (Some(0.30), None),
            (0.42, 0.35),
            Instant::from_millis(0),
            0.6,
            false,
        );
        assert_eq!(b.reaches(Instant::from_millis(0), 0.6), None);
        // Both rows seen at an alley: the bound begins; a later scan that
        // sees one of them goes on with it.
        b.observe(
            (Some(0.30), Some(0.30)),
            (0.42, 0.35),
            Instant::from_millis(25),
            0.6,
            true,
        );
        b.observe(
            (Some(0.31), None),
            (0.42, 0.35),
            Instant::from_millis(50),
            0.6,
            false,
        );
        let (l, r) = b.reaches(Instant::from_millis(50), 0.6).unwrap();
        assert!(
            (l - 0.11).abs() < 1e-6 && (r - 0.05).abs() < 1e-6,
            "{l} {r}"
        );
    }
}
