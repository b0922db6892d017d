//! Free space in the lane: returns that lie inside the lane, off both rows —
//! a fallen stalk reaching in from a row, a plant out of line — bound the
//! stretch of lane the body can pass through. The tracker keeps, in the lane's
//! own frame, how far such returns reach in on each side in the stretch just
//! ahead — the deepest reach at which they still spread along the rows, so
//! that a lone return does not count — and remembers it for a while after it has left the LiDAR's view
//! (the LiDAR sits at the front of the body, so an obstacle is passed by the
//! rear half of the body after it is last seen).
//!
//! Obstacles are kept as their reach in from the faces they were measured
//! from (metres). A return at lateral `y` (robot frame, left positive) of a
//! robot `d_left` from the left face reaches `d_left - y` in from it. When
//! those faces are the centred lane the rows are searched in, they move
//! with the robot, so a kept reach is as the robot saw it then; handed to
//! the guidance between other faces ([`ClearanceTracker::guide_between`]),
//! it is re-based each scan by the faces' difference in that scan.

use crate::config_error::{check, positive, ConfigError};
use crate::time::Instant;

/// A return reaching at most this much less far in than the held bound is
/// taken for the same obstacle seen again, metres.
const RESIGHT: f32 = 0.05;

/// Parameters of the [`ClearanceTracker`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClearanceConfig {
    /// Track obstacles inside the lane and hand the guidance the free
    /// corridor between them (default on). Off, the corridor is always the
    /// whole lane and the robot keeps to the lane's middle whatever reaches
    /// into it: for a lane known to be clear, or one whose in-lane returns
    /// are plants the body pushes aside (a cover crop between the rows),
    /// where steering around them would only make the robot weave.
    pub enabled: bool,
    /// Farthest return ahead of the LiDAR that bounds the corridor, metres.
    /// Default 1.2.
    pub look_ahead: f32,
    /// A return counts as inside the lane when it lies this far inside the
    /// predicted row, metres (stalk scatter, row wander and range noise stay
    /// outside it). Default 0.08.
    pub row_margin: f32,
    /// How long the deepest reach bounds the corridor after it was last
    /// seen, seconds (about the time the body takes to pass an obstacle): a
    /// deeper one replaces it at once, a shallower one once it has expired.
    /// Seeing it again (a reach up to 5 cm shallower) restarts the time.
    /// Default 0.8.
    pub hold: f32,
    /// Narrowest corridor worth steering into, metres: a narrower one is
    /// taken for clutter the body pushes aside (leaves, grass) and ignored.
    /// Default 0.40.
    pub min_width: f32,
    /// Least spread along the rows of the returns inside the lane for them
    /// to bound the corridor, metres (a weed or a leaning stalk is a few
    /// returns close together). Default 0.1.
    pub min_extent: f32,
    /// When both sides together leave less than `min_width`, a side whose
    /// longest object spans at least this far along the rows (metres) and
    /// more than `solid_ratio` times the other side's longest still bounds
    /// the corridor, and the other side is ignored: a fallen stalk lies
    /// along the row for half a metre or more, while a leaf (at most
    /// 0.45 m long, at any angle) or a lodged stalk opposite is short and
    /// bends away from the body. 0: both are ignored, as clutter. Default 0.4.
    pub solid_span: f32,
    /// How many times the other side's longest object the kept side's must
    /// span (see `solid_span`), a ratio of at least 1 (so that only one side
    /// can be the solid one). Default 1.5.
    pub solid_ratio: f32,
    /// When positive, the kept side's long object must also lie along the
    /// rows: from its first return to its last it comes at most this far
    /// into the lane per metre along them. A stalk broken at the base lies
    /// along its row, propped up by its neighbours; a leaf that long crosses
    /// the lane more steeply, and so does a leaf followed on through the
    /// plant it grows on when that plant leans into the lane. Default 0:
    /// any long object keeps its side. Set it (about 0.36, i.e. 20°) where
    /// long leaves lean into the lane, late in the season, so that such a
    /// leaf is not taken for a fallen stalk and the robot does not steer
    /// around it into the other row's leaves.
    pub solid_slope: f32,
}

impl Default for ClearanceConfig {
    fn default() -> Self {
        ClearanceConfig {
            enabled: true,
            look_ahead: 1.2,
            row_margin: 0.08,
            hold: 0.8,
            min_width: 0.40,
            min_extent: 0.1,
            solid_span: 0.4,
            solid_ratio: 1.5,
            solid_slope: 0.0,
        }
    }
}

impl ClearanceConfig {
    /// Checks every value; names the first bad field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check(positive(self.look_ahead), "clearance.look_ahead")?;
        check(positive(self.row_margin), "clearance.row_margin")?;
        check(self.hold.is_finite() && self.hold >= 0.0, "clearance.hold")?;
        check(positive(self.min_width), "clearance.min_width")?;
        check(
            self.min_extent.is_finite() && self.min_extent >= 0.0,
            "clearance.min_extent",
        )?;
        check(
            self.solid_span.is_finite() && self.solid_span >= 0.0,
            "clearance.solid_span",
        )?;
        check(
            self.solid_ratio.is_finite() && self.solid_ratio >= 1.0,
            "clearance.solid_ratio",
        )?;
        check(
            self.solid_slope.is_finite() && self.solid_slope >= 0.0,
            "clearance.solid_slope",
        )?;
        Ok(())
    }
}

/// How far obstacles reach into the lane from each row, metres (0: nothing
/// inside the lane on that side). The body should stay between them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Corridor {
    /// Reach of the innermost obstacle from the left row's face the
    /// guidance narrows, metres.
    pub left_inset: f32,
    /// Reach of the innermost obstacle from the right row's face the
    /// guidance narrows, metres.
    pub right_inset: f32,
    /// Free width between them, metres.
    pub width: f32,
}

/// Largest gap between neighbouring intruding returns of one object, metres
/// (the finder links the returns of one object the same way).
const OBJECT_LINK: f32 = 0.06;

/// Depths into the lane at which a side's spread along the rows is
/// tracked: bin `k` holds the returns reaching at least `margin + k ·
/// REACH_STEP` metres in.
const REACH_BINS: usize = 24;
/// Step between the tracked depths, metres.
const REACH_STEP: f32 = 0.02;

/// One side's bound: for each depth bin, where along the rows the returns
/// of that depth lie in this scan (the deepest depth
/// whose returns spread enough bounds the corridor: a lone deep return —
/// the ground seen across the lane, a leaf tip — does not); and the bound
/// held from earlier scans with the time it was seen.
#[derive(Clone, Copy, Debug)]
struct SideBound {
    x_min: [f32; REACH_BINS],
    x_max: [f32; REACH_BINS],
    held: Option<Held>,
    /// The object being followed along the beams: its first and last
    /// intruding returns (x, y), metres.
    run: Option<((f32, f32), (f32, f32))>,
    /// Longest span along the rows of this scan's objects, metres.
    span: f32,
    /// The same of the objects that lie along the rows (see
    /// `ClearanceConfig::solid_slope`), metres.
    lying: f32,
}

/// A bound kept in memory.
#[derive(Clone, Copy, Debug)]
struct Held {
    /// Reach into the lane, metres.
    reach: f32,
    /// When it was seen.
    at: Instant,
    /// Longest span along the rows of one object of its side while it was
    /// seen, metres.
    span: f32,
    /// The same of the objects that lie along the rows, metres.
    lying: f32,
}

impl SideBound {
    const OPEN: SideBound = SideBound {
        x_min: [f32::INFINITY; REACH_BINS],
        x_max: [f32::NEG_INFINITY; REACH_BINS],
        held: None,
        run: None,
        span: 0.0,
        lying: 0.0,
    };

    /// Follows an intruding return at `(x, y)`: it continues the object if
    /// within `link` of its last return, else starts another.
    #[inline]
    fn follow(&mut self, x: f32, y: f32, link: f32, slope: f32) {
        self.run = match self.run {
            Some((first, (lx, ly))) if (x - lx) * (x - lx) + (y - ly) * (y - ly) <= link * link => {
                Some((first, (x, y)))
            }
            run => {
                self.close_run(run, slope);
                Some(((x, y), (x, y)))
            }
        };
    }

    /// Ends the object `run`: its span along the rows, and whether it lies
    /// along them (comes at most `slope` into the lane per metre along).
    fn close_run(&mut self, run: Option<((f32, f32), (f32, f32))>, slope: f32) {
        if let Some(((x0, y0), (x1, y1))) = run {
            let span = libm::fabsf(x1 - x0);
            self.span = self.span.max(span);
            if slope <= 0.0 || libm::fabsf(y1 - y0) <= slope * span {
                self.lying = self.lying.max(span);
            }
        }
    }

    /// A return `x` metres ahead reaching `depth` metres past the margin:
    /// kept in the bin of its own depth (each bin's spread is made
    /// cumulative, over the deeper bins too, when the scan is closed).
    #[inline]
    fn offer(&mut self, x: f32, depth: f32) {
        let k = ((depth / REACH_STEP) as usize).min(REACH_BINS - 1);
        if let (Some(lo), Some(hi)) = (self.x_min.get_mut(k), self.x_max.get_mut(k)) {
            *lo = lo.min(x);
            *hi = hi.max(x);
        }
    }

    /// The deepest bin whose returns, with all deeper ones, spread at least
    /// `min_extent` metres along the rows.
    fn deepest_spread(&self, min_extent: f32) -> Option<usize> {
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        for k in (0..REACH_BINS).rev() {
            if let (Some(l), Some(h)) = (self.x_min.get(k), self.x_max.get(k)) {
                lo = lo.min(*l);
                hi = hi.max(*h);
            }
            if hi - lo >= min_extent {
                return Some(k);
            }
        }
        None
    }

    /// Closes a scan at `now`: what intruded in it counts if it spread at
    /// least `min_extent` metres along the rows (a fallen stalk, not a weed
    /// or a leaning stalk's few returns); the held bound, after `hold`
    /// seconds of memory.
    fn finish(&mut self, now: Instant, c: &ClearanceConfig) -> Option<Held> {
        let (hold, min_extent, margin) = (c.hold, c.min_extent, c.row_margin);
        self.close_run(self.run, c.solid_slope);
        let (span, lying) = (self.span, self.lying);
        let seen = self.deepest_spread(min_extent).map(|k| Held {
            reach: margin + k as f32 * REACH_STEP,
            at: now,
            span,
            lying,
        });
        *self = SideBound {
            held: self.held,
            ..SideBound::OPEN
        };
        let held = self.held.filter(|h| {
            now.seconds_since(h.at)
                .is_some_and(|age| (0.0..=hold).contains(&age))
        });
        self.held = match (held, seen) {
            // The same obstacle seen again: held from now on.
            (Some(h), Some(s)) if h.reach >= s.reach && h.reach - s.reach <= RESIGHT => {
                Some(Held {
                    at: now,
                    span: h.span.max(s.span),
                    lying: h.lying.max(s.lying),
                    ..h
                })
            }
            (Some(h), Some(s)) if h.reach >= s.reach => Some(h),
            (_, Some(s)) => Some(s),
            (h, None) => h,
        };
        self.held
    }
}

/// Tracks the obstacles inside the lane, scan by scan (see the module docs).
/// Fixed size, no allocation.
#[derive(Clone, Debug)]
pub struct ClearanceTracker {
    config: ClearanceConfig,
    /// Predicted distances to the rows of the scan being gathered, metres.
    d_left: f32,
    d_right: f32,
    /// Near faces of the rows the guidance narrows by the corridor (left,
    /// right; metres from the LiDAR): the reaches are handed over as insets
    /// from these.
    guided: (f32, f32),
    sides: [SideBound; 2],
    corridor: Option<Corridor>,
}

impl ClearanceTracker {
    /// A tracker with nothing seen yet.
    pub fn new(config: ClearanceConfig) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(ClearanceTracker {
            config,
            d_left: 0.0,
            d_right: 0.0,
            guided: (0.0, 0.0),
            sides: [SideBound::OPEN; 2],
            corridor: None,
        })
    }

    /// Starts a scan seen by a robot `d_left` and `d_right` metres from the
    /// rows' near faces the obstacles' reach is measured from.
    pub fn begin(&mut self, d_left: f32, d_right: f32) {
        self.d_left = d_left;
        self.d_right = d_right;
        self.guided = (d_left, d_right);
    }

    /// After [`ClearanceTracker::begin`]: the guidance narrows rows whose
    /// near faces stand `left` and `right` metres from the LiDAR. An obstacle
    /// keeps its place across the lane, so its inset from such a face is its
    /// reach less how far that face stands inside the one it was measured
    /// from (0 when the obstacle stands outside the guided face); a guided
    /// face standing outside the measured one keeps the reach as measured
    /// (moving away from an obstacle then lessens its reach as measured,
    /// which keeps the robot from swerving far for a leaf). The free width,
    /// the long-object rule included, is judged between the guided faces.
    pub fn guide_between(&mut self, left: f32, right: f32) {
        self.guided = (left, right);
    }

    /// Offers a return `x` metres ahead of the LiDAR and `y` metres to its
    /// left, in the rows' frame.
    #[inline]
    pub fn offer(&mut self, x: f32, y: f32) {
        if !(self.config.enabled && x > 0.0 && x < self.config.look_ahead) {
            return;
        }
        let m = self.config.row_margin;
        let (from_left, from_right) = (self.d_left - y, self.d_right + y);
        // Each return belongs to the nearer row's half of the lane.
        let side = if from_left <= from_right { 0 } else { 1 };
        let inward = from_left.min(from_right);
        if inward > m {
            if let Some(s) = self.sides.get_mut(side) {
                s.offer(x, inward - m);
                s.follow(x, y, OBJECT_LINK, self.config.solid_slope);
            }
        }
    }

    /// Ends the scan taken at `now`.
    pub fn finish(&mut self, now: Instant) {
        let c = self.config;
        let [l, r] = &mut self.sides;
        let left = l.finish(now, &c);
        let right = r.finish(now, &c);
        let lane = self.guided.0 + self.guided.1;
        let shift = (
            (self.d_left - self.guided.0).max(0.0),
            (self.d_right - self.guided.1).max(0.0),
        );
        let corridor = |left: Option<Held>, right: Option<Held>| {
            let left_inset = left.map_or(0.0, |h| (h.reach - shift.0).max(0.0));
            let right_inset = right.map_or(0.0, |h| (h.reach - shift.1).max(0.0));
            Corridor {
                left_inset,
                right_inset,
                width: lane - left_inset - right_inset,
            }
        };
        self.corridor = match (left, right) {
            (None, None) => None,
            (Some(l), Some(r)) => {
                let both = corridor(left, right);
                let solid = |a: Held, b: Held| {
                    c.solid_span > 0.0
                        && a.lying >= c.solid_span
                        && a.lying > c.solid_ratio * b.span
                };
                if both.width >= c.min_width {
                    Some(both)
                } else if solid(l, r) {
                    Some(corridor(left, None))
                } else if solid(r, l) {
                    Some(corridor(None, right))
                } else {
                    Some(both)
                }
            }
            _ => Some(corridor(left, right)),
        };
    }

    /// The corridor after the last scan: `None` when nothing narrows the
    /// lane, or when what does leaves less than `min_width` (clutter).
    pub fn corridor(&self) -> Option<Corridor> {
        self.corridor.filter(|c| {
            c.width.is_finite()
                && c.width >= self.config.min_width
                && (c.left_inset > 0.0 || c.right_inset > 0.0)
        })
    }

    /// Width between the near faces of the rows the last scan's corridor is
    /// handed over for (those given to [`ClearanceTracker::begin`], or to
    /// [`ClearanceTracker::guide_between`]), metres.
    pub fn lane(&self) -> f32 {
        self.guided.0 + self.guided.1
    }

    /// Forgets every obstacle.
    pub fn reset(&mut self) {
        self.sides = [SideBound::OPEN; 2];
        self.corridor = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tracker() -> ClearanceTracker {
        ClearanceTracker::new(ClearanceConfig::default()).unwrap()
    }

    #[test]
    fn an_open_lane_has_no_corridor() {
        let mut t = tracker();
        t.begin(0.38, 0.38);
        for i in 0..20 {
            let x = 0.05 * i as f32;
            t.offer(x, 0.38);
            t.offer(x, -0.37);
        }
        t.finish(Instant::from_millis(0));
        assert_eq!(t.corridor(), None);
    }

    #[test]
    fn a_stalk_reaching_in_from_the_left_narrows_the_corridor() {
        let mut t = tracker();
        // Robot 5 cm left of centre: u = 0.05.
        t.begin(0.33, 0.43);
        for i in 0..10 {
            // A stalk from the left row reaching to 0.15 m left of centre.
            let u = 0.38 - 0.023 * i as f32;
            t.offer(0.3 + 0.05 * i as f32, u - 0.05);
        }
        t.finish(Instant::from_millis(0));
        let c = t.corridor().unwrap();
        // The returns reaching 0.16 m in or more (i = 7..9) spread 0.1 m
        // along the rows; the deeper ones (i = 8, 9) only 0.05 m.
        assert!((c.left_inset - 0.16).abs() < 1e-5, "{c:?}");
        assert_eq!(c.right_inset, 0.0);
        assert!((c.width - (0.76 - 0.16)).abs() < 1e-5, "{c:?}");
    }

    #[test]
    fn switched_off_the_corridor_is_always_the_lane() {
        let stalk = |t: &mut ClearanceTracker| {
            t.begin(0.38, 0.38);
            for i in 0..10 {
                t.offer(0.3 + 0.05 * i as f32, 0.2);
            }
            t.finish(Instant::from_millis(0));
            t.corridor()
        };
        assert!(stalk(&mut tracker()).is_some());
        let mut off = ClearanceTracker::new(ClearanceConfig {
            enabled: false,
            ..Default::default()
        })
        .unwrap();
        assert_eq!(stalk(&mut off), None);
    }

    #[test]
    fn insets_are_handed_over_from_the_guided_faces_inside_the_measured_ones() {
        // Measured from a centred lane of 0.76 m (faces 0.368 m out), guided
        // between the faces of a 0.55 m lane (0.263 m out): the obstacle
        // 0.145 m left of the LiDAR reaches 0.22 m in from the measured face
        // but only 0.115 m from the guided one.
        let obstacle = |t: &mut ClearanceTracker, y: f32| {
            for i in 0..6 {
                t.offer(0.3 + 0.04 * i as f32, y);
            }
            t.finish(Instant::from_millis(0));
            t.corridor()
        };
        let mut t = tracker();
        t.begin(0.368, 0.368);
        t.guide_between(0.263, 0.263);
        let c = obstacle(&mut t, 0.145).unwrap();
        assert!((c.left_inset - 0.115).abs() < 1e-5, "{c:?}");
        assert_eq!(c.right_inset, 0.0);
        assert!((c.width - (0.526 - 0.115)).abs() < 1e-5, "{c:?}");
        assert!((t.lane() - 0.526).abs() < 1e-6);
        // Measured and guided alike, the same obstacle narrows by its reach.
        let mut t = tracker();
        t.begin(0.368, 0.368);
        let c = obstacle(&mut t, 0.145).unwrap();
        assert!((c.left_inset - 0.22).abs() < 1e-5, "{c:?}");
        // 4 cm farther in it would leave 0.37 m between the guided faces,
        // less than the narrowest corridor: clutter, ignored.
        let mut t = tracker();
        t.begin(0.368, 0.368);
        t.guide_between(0.263, 0.263);
        assert_eq!(obstacle(&mut t, 0.105), None);
        // A guided face outside the measured one (a wide lane) keeps the
        // reach as it was measured.
        let mut t = tracker();
        t.begin(0.368, 0.368);
        t.guide_between(0.45, 0.45);
        let c = obstacle(&mut t, 0.145).unwrap();
        assert!((c.left_inset - 0.22).abs() < 1e-5, "{c:?}");
        assert!((c.width - (0.9 - 0.22)).abs() < 1e-5, "{c:?}");
        // An obstacle reaching no farther than the guided face is none.
        let mut t = tracker();
        t.begin(0.368, 0.368);
        t.guide_between(0.2, 0.263);
        assert_eq!(obstacle(&mut t, 0.25), None);
    }

    #[test]
    fn an_obstacle_is_held_then_forgotten() {
        let mut t = tracker();
        t.begin(0.38, 0.38);
        t.offer(0.5, 0.1);
        t.offer(0.6, 0.12);
        t.finish(Instant::from_millis(0));
        let seen = t.corridor().unwrap().left_inset;
        assert!((seen - 0.26).abs() < 1e-5, "{seen}");
        // The robot has moved 5 cm right: the obstacle still reaches as far
        // in from the row.
        t.begin(0.43, 0.33);
        t.finish(Instant::from_millis(500));
        assert_eq!(t.corridor().unwrap().left_inset, seen);
        t.begin(0.38, 0.38);
        t.finish(Instant::from_millis(900));
        assert_eq!(t.corridor(), None);
    }

    #[test]
    fn an_obstacle_in_view_is_held_from_when_it_was_last_seen() {
        let mut t = tracker();
        // In view for 1.5 s, reaching 0.26 m, then a little less.
        for k in 0..=60 {
            let reach = if k < 30 { 0.26 } else { 0.23 };
            t.begin(0.38, 0.38);
            t.offer(0.5, 0.38 - reach);
            t.offer(0.7, 0.38 - reach);
            t.finish(Instant::from_millis(25 * k));
        }
        // Out of view: still held 0.7 s after it was last seen at 1.5 s.
        t.begin(0.38, 0.38);
        t.finish(Instant::from_millis(2200));
        let held = t.corridor().unwrap().left_inset;
        assert!((held - 0.26).abs() < 1e-5, "{held}");
        t.begin(0.38, 0.38);
        t.finish(Instant::from_millis(2400));
        assert_eq!(t.corridor(), None);
        // A much shallower return is another obstacle: it does not keep a
        // deep bound alive.
        t.begin(0.38, 0.38);
        t.offer(0.5, 0.12);
        t.offer(0.7, 0.12);
        t.finish(Instant::from_millis(3000));
        for k in 1..=40 {
            t.begin(0.38, 0.38);
            t.offer(0.5, 0.26);
            t.offer(0.7, 0.26);
            t.finish(Instant::from_millis(3000 + 25 * k));
        }
        let inset = t.corridor().unwrap().left_inset;
        assert!((inset - 0.12).abs() < 1e-5, "{inset}");
    }

    #[test]
    fn a_single_return_a_weed_or_a_corridor_too_narrow_is_ignored() {
        let mut t = tracker();
        t.begin(0.38, 0.38);
        t.offer(0.5, 0.1);
        t.finish(Instant::from_millis(0));
        assert_eq!(t.corridor(), None);
        // A weed: several returns, but within 5 cm along the rows.
        t.begin(0.38, 0.38);
        for (x, y) in [(0.50, 0.10), (0.52, 0.09), (0.55, 0.11)] {
            t.offer(x, y);
        }
        t.finish(Instant::from_millis(25));
        assert_eq!(t.corridor(), None);
        // Long obstacles on both sides, reaching 0.33 m and 0.28 m into a
        // 0.76 m lane, leave 0.15 m: too narrow for the body, so clutter.
        t.reset();
        t.begin(0.38, 0.38);
        for x in [0.3, 0.5, 0.7] {
            t.offer(x, 0.05);
            t.offer(x, -0.1);
        }
        t.finish(Instant::from_millis(50));
        assert_eq!(t.corridor(), None);
    }

    /// Offers the returns of a straight object from `(x0, y0)` to `(x1, y1)`
    /// (robot frame, metres), one every 2 cm.
    fn offer_line(t: &mut ClearanceTracker, (x0, y0): (f32, f32), (x1, y1): (f32, f32)) {
        let n = (libm::hypotf(x1 - x0, y1 - y0) / 0.02) as usize;
        for i in 0..=n {
            let f = i as f32 / n.max(1) as f32;
            t.offer(x0 + f * (x1 - x0), y0 + f * (y1 - y0));
        }
    }

    #[test]
    fn a_long_obstacle_still_bounds_a_corridor_that_short_ones_opposite_make_too_narrow() {
        let mut t = tracker();
        t.begin(0.38, 0.38);
        // A fallen stalk from the left row, 0.8 m along it, reaching 0.24 m
        // in; a leaf in the right half, 0.15 m along the rows, 0.26 m in:
        // together they leave 0.32 m.
        offer_line(&mut t, (0.2, 0.38), (1.0, 0.14));
        offer_line(&mut t, (0.5, -0.12), (0.65, -0.12));
        t.finish(Instant::from_millis(0));
        let c = t.corridor().unwrap();
        assert!(c.left_inset > 0.15 && c.left_inset < 0.25, "{c:?}");
        assert_eq!(c.right_inset, 0.0);
        // Switched off, the narrow corridor is dropped as clutter.
        let mut off = ClearanceTracker::new(ClearanceConfig {
            solid_span: 0.0,
            ..Default::default()
        })
        .unwrap();
        off.begin(0.38, 0.38);
        offer_line(&mut off, (0.2, 0.38), (1.0, 0.14));
        offer_line(&mut off, (0.5, -0.12), (0.65, -0.12));
        off.finish(Instant::from_millis(0));
        assert_eq!(off.corridor(), None);
    }

    #[test]
    fn with_the_slope_test_a_fallen_stalk_keeps_its_side_a_leaf_as_long_does_not() {
        // A slope of 0.36 (20°). `side` 1: the long object on the left, the
        // short one on the right; -1: mirrored.
        for side in [1.0f32, -1.0] {
            let corridor = |long: ((f32, f32), (f32, f32))| {
                let mut t = ClearanceTracker::new(ClearanceConfig {
                    solid_slope: 0.36,
                    ..Default::default()
                })
                .unwrap();
                t.begin(0.38, 0.38);
                let ((x0, y0), (x1, y1)) = long;
                offer_line(&mut t, (x0, side * y0), (x1, side * y1));
                // Opposite: 0.15 m along the rows, 0.26 m in.
                offer_line(&mut t, (0.5, -side * 0.12), (0.65, -side * 0.12));
                t.finish(Instant::from_millis(0));
                t.corridor()
            };
            // A stalk broken at the base, from the row 0.8 m along it and
            // 0.24 m in (about 17°): it keeps its side.
            let c = corridor(((0.2, 0.38), (1.0, 0.14))).unwrap();
            let (kept, other) = if side > 0.0 {
                (c.left_inset, c.right_inset)
            } else {
                (c.right_inset, c.left_inset)
            };
            assert!(kept > 0.15 && kept < 0.25, "{side} {c:?}");
            assert_eq!(other, 0.0, "{side} {c:?}");
            // A 0.45 m leaf on a plant that leans 0.14 m into the lane,
            // crossing it at 22°: 0.42 m along the rows, as long as the
            // stalk's bound needs, but 0.17 m into the lane over them. Both
            // sides together leave 0.19 m: clutter, ignored.
            assert_eq!(corridor(((0.30, 0.24), (0.72, 0.07))), None, "{side}");
            // Without the slope test (the default) the leaf keeps its side.
            let mut t = tracker();
            t.begin(0.38, 0.38);
            offer_line(&mut t, (0.30, side * 0.24), (0.72, side * 0.07));
            offer_line(&mut t, (0.5, -side * 0.12), (0.65, -side * 0.12));
            t.finish(Instant::from_millis(0));
            assert!(t.corridor().is_some(), "{side}");
        }
    }

    #[test]
    fn two_long_obstacles_that_leave_too_little_are_both_ignored() {
        let mut t = tracker();
        t.begin(0.38, 0.38);
        offer_line(&mut t, (0.2, 0.38), (1.0, 0.14));
        offer_line(&mut t, (0.3, -0.12), (0.8, -0.12));
        t.finish(Instant::from_millis(0));
        assert_eq!(t.corridor(), None);
    }

    #[test]
    fn a_lone_deep_return_does_not_deepen_the_bound() {
        let mut t = tracker();
        t.begin(0.38, 0.38);
        // A fallen stalk along the left row, 0.12 m in, over half a metre…
        for i in 0..10 {
            t.offer(0.3 + 0.05 * i as f32, 0.26);
        }
        // …and the ground seen across the lane at one distance.
        for y in [0.0, 0.02, 0.05] {
            t.offer(0.9, y);
        }
        t.finish(Instant::from_millis(0));
        let c = t.corridor().unwrap();
        assert!((c.left_inset - 0.12).abs() < 1e-5, "{c:?}");
        assert_eq!(c.right_inset, 0.0);
    }

    #[test]
    fn returns_behind_or_far_ahead_do_not_count() {
        let mut t = tracker();
        t.begin(0.38, 0.38);
        for x in [-0.1, 1.3, 2.0] {
            t.offer(x, 0.1);
            t.offer(x, 0.11);
        }
        t.finish(Instant::from_millis(0));
        assert_eq!(t.corridor(), None);
    }
}
