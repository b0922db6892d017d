//! Lane acquisition: finding the lane from any pose a robot may be put down
//! in, before the pipeline tracks it.
//!
//! A pipeline's finder searches for the rows along the heading its estimator
//! predicts and near where it predicts them, and its estimator trusts that
//! prediction: right for tracking, slow from a start far from the centred,
//! aligned state the pipeline assumes (rows 15° off the predicted heading
//! leave the finder's gates within a metre, and the lines it fits are pulled
//! toward the prediction). After a start or reset the follower therefore
//! searches each scan for the lane on its own ([`LaneSearch`]): over every
//! heading within [`AcquireConfig::heading_range`] of the rows it projects
//! the points ahead into the rows' frame and takes the heading and the pair
//! of rows, one each side, a plausible lane width apart, that gather the
//! most stalks (each point weighted by its range, so that a stalk counts the
//! same near and far, and a leaf close to the LiDAR does not outnumber a
//! row). When two scans in a row give the same lane and the estimate is
//! elsewhere, the estimator and the finder restart from that lane; once the
//! estimate has agreed with the search for [`AcquireConfig::lock_scans`]
//! scans (or after [`AcquireConfig::max_scans`]), the lane is locked and the
//! pipeline tracks it as before, with no search. A start already centred and
//! aligned locks without a restart, so the pipeline runs as it would without
//! acquisition.

use nalgebra::{Matrix3, Vector3};

use crate::angle::wrap;
use crate::config_error::{check, positive, ConfigError};
use crate::rows::RowState;
use crate::scan::Scan;

/// Lateral bins per side of the search histogram.
const BINS: usize = 64;
/// Narrowest lateral bin, metres.
const MIN_BIN: f32 = 0.02;
/// Near and far edge of the stretch ahead searched, metres.
const X_RANGE: (f32, f32) = (0.15, 2.5);
/// Lane widths searched, as fractions of the nominal one.
const WIDTH_RANGE: (f32, f32) = (0.7, 1.3);
/// Nearest a row may be to the LiDAR, as a fraction of the nominal lane
/// width: a robot put down in the lane has its body between the rows (a row
/// nearer is a leaf or a weed).
const NEAREST_ROW: f32 = 0.15;
/// Length of a cell along the rows, metres: a row has points in most cells
/// of the stretch ahead, a leaf in a few.
const CELL: f32 = 0.1;
/// Step of the coarse heading search, radians (2°).
const COARSE_STEP: f32 = 2.0 * core::f32::consts::PI / 180.0;
/// Step of the fine search around the coarse best, radians (0.5°).
const FINE_STEP: f32 = 0.5 * core::f32::consts::PI / 180.0;
/// Gates of the least-squares refits that end the search, metres.
const REFINE_GATES: [f32; 3] = [0.08, 0.05, 0.035];
/// Fewest points of a row in its window for the lane to count.
const MIN_POINTS: u32 = 8;
/// Mean stalk radius, metres: the points lie on the stalks' near faces, the
/// distances are to the planting lines.
const STALK_RADIUS: f32 = 0.012;
/// Largest range weight, metres (a point's weight is its range).
const MAX_WEIGHT: f32 = 3.0;

/// Parameters of the acquisition phase.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct AcquireConfig {
    /// Search for the lane after each start or reset (default on). Off, the
    /// pipeline starts from the centred, aligned lane and tracks from there.
    pub enabled: bool,
    /// Largest heading to the rows searched, radians (default 20°, 0.349).
    pub heading_range: f32,
    /// Largest difference in heading between the search and the estimate
    /// for them to agree, radians (default 2°, 0.0349).
    pub agree_heading: f32,
    /// Largest difference in either row distance for them to agree, metres
    /// (default 0.04).
    pub agree_distance: f32,
    /// Consecutive scans the estimate must agree with the search for the
    /// lane to be locked (default 5).
    pub lock_scans: u16,
    /// Scans after which the lane is locked whatever the search says
    /// (default 80, 2 s at 40 Hz).
    pub max_scans: u16,
}

/// The returns of `scan` as points in the frame of rows at heading `phi`
/// (radians): `(range, x, y)` in metres, x along the rows, for each beam
/// with a range within the scan's limits, pointing ahead in that frame (a
/// beam pointing behind cannot reach the stretch ahead) and landing within
/// `X_RANGE` along the rows.
fn points_ahead<const N: usize>(
    scan: &Scan<N>,
    phi: f32,
) -> impl Iterator<Item = (f32, f32, f32)> + '_ {
    let g = &scan.geometry;
    let (r_min, r_max) = (g.range_min.max(0.0), g.range_max);
    scan.raw().iter().enumerate().filter_map(move |(i, &r)| {
        if !(r > r_min && r <= r_max) {
            return None;
        }
        let a = g.angle(i) + phi;
        if !(libm::fabsf(a) < core::f32::consts::FRAC_PI_2) {
            return None;
        }
        let (s, c) = libm::sincosf(a);
        let (x, y) = (r * c, r * s);
        (x > X_RANGE.0 && x < X_RANGE.1).then_some((r, x, y))
    })
}

impl Default for AcquireConfig {
    fn default() -> Self {
        AcquireConfig {
            enabled: true,
            heading_range: 20.0 * core::f32::consts::PI / 180.0,
            agree_heading: 2.0 * core::f32::consts::PI / 180.0,
            agree_distance: 0.04,
            lock_scans: 5,
            max_scans: 80,
        }
    }
}

impl AcquireConfig {
    /// Checks every value; names the first bad field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check(
            positive(self.heading_range) && self.heading_range <= 0.8,
            "heading_range",
        )?;
        check(positive(self.agree_heading), "agree_heading")?;
        check(positive(self.agree_distance), "agree_distance")?;
        check(self.lock_scans >= 1, "lock_scans")?;
        Ok(())
    }
}

/// The per-scan search for the lane from scratch (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaneSearch {
    /// Nominal lane width, metres.
    pub nominal_width: f32,
    /// Largest heading searched, radians.
    pub heading_range: f32,
}

/// One side's histogram: weight, weighted lateral sum, count and the cells
/// along the rows with a point, per bin.
#[derive(Clone, Copy)]
struct Side {
    w: [f32; BINS],
    wy: [f32; BINS],
    n: [u16; BINS],
    cells: [u32; BINS],
}

/// The three bins around one: their weight, weighted lateral sum, count and
/// the number of cells along the rows with a point.
#[derive(Clone, Copy)]
struct Window {
    w: f32,
    wy: f32,
    n: u32,
    cells: u32,
}

impl Side {
    const EMPTY: Side = Side {
        w: [0.0; BINS],
        wy: [0.0; BINS],
        n: [0; BINS],
        cells: [0; BINS],
    };

    /// The three bins around `k`.
    fn window(&self, k: usize) -> Window {
        let lo = k.saturating_sub(1);
        let hi = (k + 2).min(BINS);
        let mut out = Window {
            w: 0.0,
            wy: 0.0,
            n: 0,
            cells: 0,
        };
        let mut cells = 0u32;
        for j in lo..hi {
            out.w += self.w.get(j).copied().unwrap_or(0.0);
            out.wy += self.wy.get(j).copied().unwrap_or(0.0);
            out.n += u32::from(self.n.get(j).copied().unwrap_or(0));
            cells |= self.cells.get(j).copied().unwrap_or(0);
        }
        out.cells = cells.count_ones();
        out
    }
}

/// The best lane at one heading: its score and row distances (metres).
#[derive(Clone, Copy, Debug)]
struct Best {
    score: f32,
    d_left: f32,
    d_right: f32,
}

impl LaneSearch {
    /// The lane in `scan`: heading to the rows (radians) and distances to
    /// the two planting lines (metres), or `None` when no pair of rows a
    /// plausible width apart is seen.
    pub fn find<const N: usize>(&self, scan: &Scan<N>) -> Option<RowState> {
        let w0 = self.nominal_width;
        if scan.geometry.validate().is_err() || !positive(w0) || !positive(self.heading_range) {
            return None;
        }
        let coarse = (self.heading_range / COARSE_STEP) as i32;
        let mut best: Option<(f32, Best)> = None;
        let consider = |phi: f32, best: &mut Option<(f32, Best)>| {
            if let Some(b) = self.at_heading(scan, phi) {
                if best.map_or(true, |(_, o)| b.score > o.score) {
                    *best = Some((phi, b));
                }
            }
        };
        for k in -coarse..=coarse {
            consider(k as f32 * COARSE_STEP, &mut best);
        }
        let (centre, _) = best?;
        let fine = (COARSE_STEP / FINE_STEP) as i32;
        for k in -fine..=fine {
            if k != 0 {
                consider(centre + k as f32 * FINE_STEP, &mut best);
            }
        }
        let (phi, b) = best?;
        let mut lane = RowState {
            d_left: b.d_left,
            d_right: b.d_right,
            heading: wrap(phi),
        };
        // The histogram places the rows to a bin and the heading to where
        // they stop gathering more cells; a least-squares fit of both rows
        // with one heading, on the points near them, places them exactly.
        for gate in REFINE_GATES {
            match self.refined(scan, &lane, gate) {
                Some(next) => lane = next,
                None => break,
            }
        }
        Some(lane)
    }

    /// The lane refitted on the points within `gate` metres of the rows of
    /// `lane`: two parallel lines sharing one slope, each point weighted by
    /// its range. `None` when a row has too few points there.
    fn refined<const N: usize>(
        &self,
        scan: &Scan<N>,
        lane: &RowState,
        gate: f32,
    ) -> Option<RowState> {
        let (faces_l, faces_r) = (lane.d_left - STALK_RADIUS, lane.d_right - STALK_RADIUS);
        // Weighted sums per row: w, w x, w y, w x², w x y; and counts.
        let mut sums = [[0.0f32; 5]; 2];
        let mut counts = [0u32; 2];
        for (r, x, y) in points_ahead(scan, lane.heading) {
            let side = if libm::fabsf(y - faces_l) < gate {
                0
            } else if libm::fabsf(y + faces_r) < gate {
                1
            } else {
                continue;
            };
            let w = r.min(MAX_WEIGHT);
            if let (Some(sm), Some(n)) = (sums.get_mut(side), counts.get_mut(side)) {
                sm[0] += w;
                sm[1] += w * x;
                sm[2] += w * y;
                sm[3] += w * x * x;
                sm[4] += w * x * y;
                *n += 1;
            }
        }
        let [l, r] = sums;
        if counts.iter().any(|&n| n < MIN_POINTS) {
            return None;
        }
        // Unknowns: the left line's intercept, the right line's, the slope.
        let m = Matrix3::new(l[0], 0.0, l[1], 0.0, r[0], r[1], l[1], r[1], l[3] + r[3]);
        let b = Vector3::new(l[2], r[2], l[4] + r[4]);
        let p = m.cholesky()?.solve(&b);
        let norm = libm::sqrtf(1.0 + p.z * p.z);
        let next = RowState {
            d_left: p.x / norm + STALK_RADIUS,
            d_right: -p.y / norm + STALK_RADIUS,
            heading: wrap(lane.heading - libm::atanf(p.z)),
        };
        let plausible = next.is_finite()
            && next.d_left > 0.0
            && next.d_right > 0.0
            && libm::fabsf(wrap(next.heading - lane.heading)) < 4.0 * COARSE_STEP;
        plausible.then_some(next)
    }

    /// The best lane with the rows at heading `phi` (radians) and its score
    /// (cells along the rows with a point, both rows together, times 1000,
    /// plus their points' weight), for studying the search.
    pub fn score_at<const N: usize>(&self, scan: &Scan<N>, phi: f32) -> Option<(f32, RowState)> {
        self.at_heading(scan, phi).map(|b| {
            (
                b.score,
                RowState {
                    d_left: b.d_left,
                    d_right: b.d_right,
                    heading: phi,
                },
            )
        })
    }

    /// The best pair of rows with the points rotated into the frame of rows
    /// at heading `phi` (radians).
    fn at_heading<const N: usize>(&self, scan: &Scan<N>, phi: f32) -> Option<Best> {
        let w0 = self.nominal_width;
        let reach = WIDTH_RANGE.1 * w0;
        let bin = (reach / BINS as f32).max(MIN_BIN);
        let inv_bin = 1.0 / bin;
        let mut sides = [Side::EMPTY; 2];
        for (r, x, y) in points_ahead(scan, phi) {
            let ay = libm::fabsf(y);
            let k = (ay * inv_bin) as usize;
            let side = usize::from(y < 0.0);
            let Some(h) = sides.get_mut(side) else {
                continue;
            };
            if let (Some(w), Some(wy), Some(n), Some(cells)) = (
                h.w.get_mut(k),
                h.wy.get_mut(k),
                h.n.get_mut(k),
                h.cells.get_mut(k),
            ) {
                let weight = r.min(MAX_WEIGHT);
                *w += weight;
                *wy += weight * ay;
                *n = n.saturating_add(1);
                // At most 24 cells of 0.1 m over the 2.35 m searched.
                let cell = (((x - X_RANGE.0) / CELL) as u32).min(31);
                *cells |= 1 << cell;
            }
        }
        let [left, right] = &sides;
        let (lo, hi) = (WIDTH_RANGE.0 * w0, WIDTH_RANGE.1 * w0);
        let nearest = ((NEAREST_ROW * w0 * inv_bin) as usize).max(1);
        let mut best: Option<Best> = None;
        for i in nearest..BINS {
            let l = left.window(i);
            if l.n < MIN_POINTS {
                continue;
            }
            for j in nearest..BINS {
                let width = (i + j + 1) as f32 * bin;
                if width < lo || width > hi {
                    continue;
                }
                let r = right.window(j);
                if r.n < MIN_POINTS {
                    continue;
                }
                // Rows reach along the whole stretch, leaves and weeds do
                // not: the cells with points count first, the weight breaks
                // ties.
                let score = (l.cells + r.cells) as f32 * 1000.0 + l.w + r.w;
                if best.map_or(true, |b| score > b.score) {
                    best = Some(Best {
                        score,
                        d_left: l.wy / l.w + STALK_RADIUS,
                        d_right: r.wy / r.w + STALK_RADIUS,
                    });
                }
            }
        }
        best
    }
}

/// Where the acquisition phase stands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Acquisition {
    config: AcquireConfig,
    /// Scans since the start or reset.
    scans: u16,
    /// Consecutive scans the estimate agreed with the search.
    agreeing: u16,
    /// The last scan's search result.
    last: Option<RowState>,
    /// The lane is locked: no more searching.
    locked: bool,
}

/// What the follower should do with this scan's search.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Acquired {
    /// Nothing: track as usual.
    Track,
    /// Restart the estimator and the finder from this lane.
    Restart(RowState),
}

impl Acquisition {
    /// The phase after a start, with `config`.
    pub fn new(config: AcquireConfig) -> Self {
        Acquisition {
            config,
            scans: 0,
            agreeing: 0,
            last: None,
            locked: !config.enabled,
        }
    }

    /// Begins again (a start or reset).
    pub fn reset(&mut self) {
        *self = Acquisition::new(self.config);
    }

    /// Ends the phase at once: no search until the next reset.
    pub fn lock(&mut self) {
        self.locked = true;
    }

    /// The lane is locked (or acquisition is off).
    pub fn is_locked(&self) -> bool {
        self.locked
    }

    /// `a` and `b` describe the same lane within the agreement limits.
    fn agree(&self, a: &RowState, b: &RowState) -> bool {
        let c = &self.config;
        libm::fabsf(wrap(a.heading - b.heading)) <= c.agree_heading
            && libm::fabsf(a.d_left - b.d_left) <= c.agree_distance
            && libm::fabsf(a.d_right - b.d_right) <= c.agree_distance
    }

    /// This scan's search result `found` against the estimate `prior`
    /// before the update: a restart when the search found the same lane
    /// twice running and the estimate is elsewhere.
    pub fn offer(&mut self, found: Option<RowState>, prior: &RowState) -> Acquired {
        let previous = self.last;
        self.last = found;
        self.scans = self.scans.saturating_add(1);
        match (found, previous) {
            (Some(f), Some(p)) if self.agree(&f, &p) && !self.agree(&f, prior) => {
                self.agreeing = 0;
                Acquired::Restart(f)
            }
            _ => Acquired::Track,
        }
    }

    /// The estimate after this scan's update: counts toward the lock.
    pub fn settle(&mut self, estimate: &RowState) {
        let agrees = self.last.is_some_and(|f| self.agree(&f, estimate));
        self.agreeing = if agrees {
            self.agreeing.saturating_add(1)
        } else {
            0
        };
        if self.agreeing >= self.config.lock_scans || self.scans >= self.config.max_scans {
            self.locked = true;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scan::BeamGeometry;

    /// Two walls of posts 0.1 m apart along rows at `d_left`, `d_right`, the
    /// LiDAR at heading `phi` to them: exact ranges to the post centres.
    fn posts(d_left: f32, d_right: f32, phi: f32) -> Scan<1081> {
        let g = BeamGeometry::UST10LX;
        let mut scan: Scan<1081> = Scan::empty(g);
        for k in 0..25 {
            let along = 0.2 + 0.1 * k as f32;
            for lateral in [d_left, -d_right] {
                // The post in the robot frame: rotate the rows' frame by -phi.
                let (s, c) = libm::sincosf(-phi);
                let (x, y) = (along * c - lateral * s, along * s + lateral * c);
                let theta = libm::atan2f(y, x);
                let i = libm::roundf((theta - g.angle_min) / g.angle_increment) as usize;
                let r = libm::sqrtf(x * x + y * y);
                for j in i.saturating_sub(1)..=(i + 1).min(1080) {
                    scan.raw_mut()[j] = r;
                }
            }
        }
        scan
    }

    #[test]
    fn finds_heading_and_rows_far_from_aligned() {
        let search = LaneSearch {
            nominal_width: 0.75,
            heading_range: 20f32.to_radians(),
        };
        for (dl, dr, deg) in [
            (0.3f32, 0.45f32, 12.0f32),
            (0.5, 0.32, -15.0),
            (0.36, 0.39, 0.0),
        ] {
            let found = search.find(&posts(dl, dr, deg.to_radians())).unwrap();
            assert!(
                (found.heading.to_degrees() - deg).abs() <= 0.6,
                "{deg}: {found:?}"
            );
            assert!(
                (found.d_left - STALK_RADIUS - dl).abs() < 0.02,
                "{dl}: {found:?}"
            );
            assert!(
                (found.d_right - STALK_RADIUS - dr).abs() < 0.02,
                "{dr}: {found:?}"
            );
        }
    }

    #[test]
    fn nothing_without_two_rows() {
        let search = LaneSearch {
            nominal_width: 0.75,
            heading_range: 20f32.to_radians(),
        };
        let empty: Scan<1081> = Scan::empty(BeamGeometry::UST10LX);
        assert_eq!(search.find(&empty), None);
        // One row only: no lane.
        let mut one = posts(0.35, 0.4, 0.0);
        for (i, r) in one.raw_mut().iter_mut().enumerate() {
            if BeamGeometry::UST10LX.angle(i) < 0.0 {
                *r = f32::NAN;
            }
        }
        assert_eq!(search.find(&one), None);
    }

    #[test]
    fn restarts_once_confirmed_then_locks() {
        let mut a = Acquisition::new(AcquireConfig::default());
        let centred = RowState::centred(0.75);
        let lane = RowState {
            d_left: 0.25,
            d_right: 0.5,
            heading: 0.2,
        };
        assert_eq!(a.offer(Some(lane), &centred), Acquired::Track);
        a.settle(&centred);
        assert_eq!(a.offer(Some(lane), &centred), Acquired::Restart(lane));
        for _ in 0..5 {
            assert!(!a.is_locked());
            assert_eq!(a.offer(Some(lane), &lane), Acquired::Track);
            a.settle(&lane);
        }
        assert!(a.is_locked());
        a.reset();
        assert!(!a.is_locked());
        let off = Acquisition::new(AcquireConfig {
            enabled: false,
            ..Default::default()
        });
        assert!(off.is_locked());
    }

    #[test]
    fn locks_after_max_scans_whatever_the_search() {
        let mut a = Acquisition::new(AcquireConfig {
            max_scans: 3,
            ..Default::default()
        });
        let centred = RowState::centred(0.75);
        for _ in 0..3 {
            assert!(!a.is_locked());
            a.offer(None, &centred);
            a.settle(&centred);
        }
        assert!(a.is_locked());
    }
}
