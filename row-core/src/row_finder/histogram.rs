//! The reference paper's row finder ("PL"): one pass over the beams into
//! per-side histograms of line sums, then a least-squares line through the
//! peak bins of each side, then validation.

use super::config::{RowFinderConfig, MAX_BINS};
use super::line_fit::{LineFit, LineSums};
use super::validation::SideValidator;
use super::{RowFinder, RowMeasurement, SideFit};
use crate::angle::wrap;
use crate::beam_table::BeamTable;
use crate::config_error::ConfigError;
use crate::rows::SideVerdict;
use crate::scan::Scan;

const LEFT: usize = 0;
const RIGHT: usize = 1;

/// The histogram row finder of the reference paper, for scans of `N` beams.
///
/// Per scan: project each valid beam into the path frame (rotated by the heading
/// prior), keep it if it falls in the box `x ∈ (box_x_min, box_x_max)`,
/// `|y| < box_half_width`, and add it to the running line sums of its side's
/// lateral bin. The peak bin of each side and its neighbours give one
/// least-squares line; the side's distance is the line's perpendicular distance
/// from the LiDAR, its heading the prior minus the line's angle. The heading
/// reported is that of the better-defined valid line (longer along the rows
/// for its residual). Before validation the line is refitted (`trim_passes` times) on
/// the peak-bin points within a residual gate of the previous fit, so that a
/// leaf sharing the peak bins does not bend it; this refinement of the
/// least-squares step is ours. Memory is fixed: `2 · MAX_BINS` line sums, a
/// beam table and the box points of one scan (`17 · N` bytes).
#[derive(Clone, Debug)]
pub struct HistogramRowFinder<const N: usize> {
    config: RowFinderConfig,
    table: BeamTable<N>,
    bins: [[LineSums; MAX_BINS]; 2],
    /// Points kept by the box, path frame (x relative to the box centre), m:
    /// left-side points from index 0 up to `left_end`, right-side points from
    /// `right_start` up to `N` (each beam gives at most one point, so the two
    /// never meet).
    kept_x: [f32; N],
    kept_y: [f32; N],
    /// Histogram bin of each kept point.
    kept_bin: [u8; N],
    left_end: usize,
    right_start: usize,
    trackers: [SideValidator; 2],
    held: Held,
}

/// Values reported while a side or the heading cannot be measured.
#[derive(Clone, Copy, Debug)]
struct Held {
    d_left: f32,
    d_right: f32,
    heading: f32,
}

impl Held {
    fn initial(config: &RowFinderConfig) -> Self {
        let half = 0.5 * config.nominal_lane_width;
        Held {
            d_left: half,
            d_right: half,
            heading: 0.0,
        }
    }
}

impl<const N: usize> HistogramRowFinder<N> {
    /// A finder with `config`, for scans of the default UST-10LX geometry (the
    /// table is rebuilt if a scan brings another geometry).
    pub fn new(config: RowFinderConfig) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(HistogramRowFinder {
            config,
            table: BeamTable::new(crate::scan::BeamGeometry::default()),
            bins: [[LineSums::EMPTY; MAX_BINS]; 2],
            kept_x: [0.0; N],
            kept_y: [0.0; N],
            kept_bin: [0; N],
            left_end: 0,
            right_start: N,
            trackers: [SideValidator::default(); 2],
            held: Held::initial(&config),
        })
    }

    /// The configuration in use.
    pub fn config(&self) -> &RowFinderConfig {
        &self.config
    }

    /// Stage 1, one pass over the beams: projection to the path frame (rotated by
    /// `prior`, radians), box filter and per-side histogram of line sums. Public
    /// so that the stage can be benchmarked alone; [`RowFinder::find`] calls it.
    pub fn project_and_bin(&mut self, scan: &Scan<N>, prior: f32) {
        let c = &self.config;
        let bins = c.bins().min(MAX_BINS);
        for side in self.bins.iter_mut() {
            for b in side.iter_mut().take(bins) {
                *b = LineSums::EMPTY;
            }
        }
        let (sin_p, cos_p) = (libm::sinf(prior), libm::cosf(prior));
        // Only beams that can reach the box: within atan(Dy / x_min) of the rows'
        // direction, widened by the prior.
        let reach = libm::atan2f(c.box_half_width, c.box_x_min) + libm::fabsf(prior);
        let (first, last) = self.table.forward_window(reach.min(core::f32::consts::PI));
        let ranges = scan.raw().get(first..last).unwrap_or(&[]);
        let cos = self.table.cos().get(first..last).unwrap_or(&[]);
        let sin = self.table.sin().get(first..last).unwrap_or(&[]);
        let (x0, x1, dy) = (c.box_x_min, c.box_x_max, c.box_half_width);
        let x_origin = 0.5 * (x0 + x1);
        let inv_bin = 1.0 / c.bin_width;
        let (r_min, r_max) = (scan.geometry.range_min.max(0.0), scan.geometry.range_max);
        let (mut left_end, mut right_start) = (0, N);
        for ((&r, &cb), &sb) in ranges.iter().zip(cos).zip(sin) {
            // Written so that NaN fails the test.
            if !(r > r_min && r <= r_max) {
                continue;
            }
            let (xr, yr) = (r * cb, r * sb);
            let x = xr * cos_p - yr * sin_p;
            let y = xr * sin_p + yr * cos_p;
            let ay = libm::fabsf(y);
            if !(x > x0 && x < x1 && ay < dy) {
                continue;
            }
            let side = if y < 0.0 { RIGHT } else { LEFT };
            let k = (ay * inv_bin) as usize;
            if let Some(bin) = self.bins.get_mut(side).and_then(|s| s.get_mut(k)) {
                bin.push(x - x_origin, y);
                let slot = if side == LEFT {
                    left_end
                } else {
                    right_start.wrapping_sub(1)
                };
                if slot >= left_end && slot < right_start {
                    if let (Some(px), Some(py), Some(pb)) = (
                        self.kept_x.get_mut(slot),
                        self.kept_y.get_mut(slot),
                        self.kept_bin.get_mut(slot),
                    ) {
                        *px = x - x_origin;
                        *py = y;
                        // k < MAX_BINS = 64 fits in a u8.
                        *pb = k as u8;
                        if side == LEFT {
                            left_end += 1;
                        } else {
                            right_start -= 1;
                        }
                    }
                }
            }
        }
        self.left_end = left_end;
        self.right_start = right_start;
    }

    /// Refits the line through the points of bins `[lo, hi)` of `side` that lie
    /// within a residual gate of the previous fit: leaves and clutter that share
    /// the peak bins with the row are dropped from the least-squares fit.
    fn trimmed(&self, side: usize, lo: usize, hi: usize, mut fit: LineFit) -> LineFit {
        let c = &self.config;
        let x_origin = 0.5 * (c.box_x_min + c.box_x_max);
        let range = if side == LEFT {
            0..self.left_end
        } else {
            self.right_start..N
        };
        let (xs, ys, bins) = (
            self.kept_x.get(range.clone()).unwrap_or(&[]),
            self.kept_y.get(range.clone()).unwrap_or(&[]),
            self.kept_bin.get(range).unwrap_or(&[]),
        );
        let (lo, hi) = (lo as u8, hi as u8);
        for _ in 0..c.trim_passes {
            let gate = (c.trim_sigmas * fit.residual_sd)
                .clamp(c.trim_floor, c.max_residual_sd.max(c.trim_floor));
            // The fit is in the un-centred frame; evaluate it at centred x.
            let a = fit.intercept + fit.slope * x_origin;
            let mut sums = LineSums::EMPTY;
            for ((&x, &y), &b) in xs.iter().zip(ys).zip(bins) {
                if b >= lo && b < hi && (y - (a + fit.slope * x)).abs() <= gate {
                    sums.push(x, y);
                }
            }
            match sums.fit(x_origin) {
                Some(f) if f.points >= 2 => fit = f,
                _ => break,
            }
        }
        fit
    }

    /// Line sums of the peak bin of `side` and its neighbours, and the bin range
    /// `[lo, hi)` they cover.
    fn peak_sums(&self, side: usize) -> (LineSums, usize, usize) {
        let bins = self.config.bins().min(MAX_BINS);
        let Some(hist) = self.bins.get(side).and_then(|s| s.get(..bins)) else {
            return (LineSums::EMPTY, 0, 0);
        };
        // First maximum wins: on a tie the bin nearer the robot is taken.
        let mut peak = 0;
        let mut best = 0;
        for (k, b) in hist.iter().enumerate() {
            if b.n > best {
                best = b.n;
                peak = k;
            }
        }
        let mut sums = LineSums::EMPTY;
        if best == 0 {
            return (sums, 0, 0);
        }
        let nb = self.config.peak_neighbours;
        let lo = peak.saturating_sub(nb);
        let hi = peak.saturating_add(nb).saturating_add(1).min(bins);
        if self.config.trim_passes > 0 {
            // The trimmed refit starts from the peak bin alone, the part of the
            // histogram least mixed with leaves, and gathers the row's points
            // from the neighbours by their residual.
            if let Some(b) = hist.get(peak) {
                sums.merge(b);
            }
        } else {
            for b in hist.get(lo..hi).unwrap_or(&[]) {
                sums.merge(b);
            }
        }
        (sums, lo, hi)
    }

    /// Stage 2 for one side (`left` or right), after
    /// [`project_and_bin`](Self::project_and_bin): the least-squares line of the
    /// peak bins with its trimmed refits, in the path frame. `Err(points)` when
    /// no line can be fitted.
    pub fn fit_line(&self, left: bool) -> Result<LineFit, u32> {
        let side = if left { LEFT } else { RIGHT };
        let (sums, lo, hi) = self.peak_sums(side);
        let x_origin = 0.5 * (self.config.box_x_min + self.config.box_x_max);
        match sums.fit(x_origin) {
            Some(fit) => Ok(self.trimmed(side, lo, hi, fit)),
            None => Err(sums.n),
        }
    }

    /// Fits and validates one side.
    fn side(&mut self, side: usize, prior: f32) -> SideFit {
        let fit = match self.fit_line(side == LEFT) {
            Ok(fit) => fit,
            Err(points) => {
                return SideFit {
                    points,
                    ..SideFit::NONE
                }
            }
        };
        let heading = wrap(prior - fit.angle());
        let sign = if side == LEFT { 1.0 } else { -1.0 };
        let config = self.config;
        let verdict = match self.trackers.get_mut(side) {
            Some(t) => t.judge(&fit, sign, heading, prior, &config),
            None => SideVerdict::TooFewPoints,
        };
        SideFit {
            points: fit.points,
            length: fit.length,
            residual_sd: fit.residual_sd,
            distance: fit.distance_to_origin(),
            heading,
            verdict,
        }
    }
}

/// How well a side's line is defined: its length along the rows over its
/// residual (a row spans the box; a leaf is short, however straight and
/// however many beams hit it up close). The residual is floored at 1 cm so a
/// near-perfect short segment cannot win on tightness alone.
fn definition(side: &SideFit) -> f32 {
    side.length / side.residual_sd.max(0.01)
}

/// The better-defined of two sides (ties go to the left).
fn better<'a>(a: &'a SideFit, b: &'a SideFit) -> &'a SideFit {
    if definition(a) >= definition(b) {
        a
    } else {
        b
    }
}

impl<const N: usize> RowFinder<N> for HistogramRowFinder<N> {
    fn find(&mut self, scan: &Scan<N>, heading_prior: f32) -> RowMeasurement {
        let prior = if heading_prior.is_finite() {
            wrap(heading_prior)
        } else {
            self.held.heading
        };
        let geometry_ok = scan.geometry.validate().is_ok();
        if geometry_ok && *self.table.geometry() != scan.geometry {
            self.table.rebuild(scan.geometry);
        }
        let (left, right) = if geometry_ok {
            self.project_and_bin(scan, prior);
            (self.side(LEFT, prior), self.side(RIGHT, prior))
        } else {
            (SideFit::NONE, SideFit::NONE)
        };
        let valid_left = left.verdict == SideVerdict::Valid;
        let valid_right = right.verdict == SideVerdict::Valid;
        if valid_left {
            self.held.d_left = left.distance;
        }
        if valid_right {
            self.held.d_right = right.distance;
        }
        let heading_from = match (valid_left, valid_right) {
            (true, true) => Some(better(&left, &right)),
            (true, false) => Some(&left),
            (false, true) => Some(&right),
            (false, false) => None,
        };
        if let Some(side) = heading_from {
            self.held.heading = side.heading;
        }
        RowMeasurement {
            d_left: self.held.d_left,
            d_right: self.held.d_right,
            heading: self.held.heading,
            valid_left,
            valid_right,
            valid_heading: heading_from.is_some(),
            left,
            right,
        }
    }

    fn reset(&mut self) {
        self.trackers = [SideValidator::default(); 2];
        self.held = Held::initial(&self.config);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scan::BeamGeometry;

    /// Sets the first free beam whose direction gives a point at lateral `y` and
    /// forward distance in `[x_lo, x_hi]`, `count` times, spaced along x.
    fn place(scan: &mut Scan<1081>, y: f32, x_lo: f32, x_hi: f32, count: usize) {
        let g = BeamGeometry::UST10LX;
        for k in 0..count {
            let x_target = x_lo + (x_hi - x_lo) * k as f32 / (count.max(2) - 1) as f32;
            let theta = libm::atan2f(y, x_target);
            let i = libm::roundf((theta - g.angle_min) / g.angle_increment) as usize;
            let s = libm::sinf(g.angle(i));
            scan.raw_mut()[i] = y / s;
        }
    }

    /// A finder with `trim_passes` refits that needs 4 points a side, and a
    /// scan of 10 points at y = 0.42 and 3 off the row at y = 0.47.
    fn row_and_off_row_points(trim_passes: u8) -> (HistogramRowFinder<1081>, Scan<1081>) {
        let config = RowFinderConfig {
            trim_passes,
            min_points: 4,
            ..Default::default()
        };
        let finder = HistogramRowFinder::new(config).unwrap();
        let mut scan: Scan<1081> = Scan::empty(BeamGeometry::UST10LX);
        place(&mut scan, 0.42, 0.3, 1.5, 10);
        place(&mut scan, 0.47, 0.6, 1.2, 3);
        (finder, scan)
    }

    /// By hand: 10 points at y = 0.42 (bin 8 of 0.05 m), 3 at y = 0.47 (bin 9),
    /// 4 at y = 0.27 (bin 5). The peak is bin 8; with its neighbours (7, 9) the
    /// plain paper fit uses 13 points and leaves bin 5 out.
    #[test]
    fn histogram_peak_and_neighbours() {
        let (mut finder, mut scan) = row_and_off_row_points(0);
        place(&mut scan, 0.27, 0.5, 0.65, 4);
        finder.project_and_bin(&scan, 0.0);
        let counts: std::vec::Vec<u32> = finder.bins[LEFT][..10].iter().map(|b| b.n).collect();
        assert_eq!(counts, [0, 0, 0, 0, 0, 4, 0, 0, 10, 3]);
        let (sums, lo, hi) = finder.peak_sums(LEFT);
        assert_eq!((sums.n, lo, hi), (13, 7, 10));
        let m = finder.find(&scan, 0.0);
        assert_eq!(m.left.points, 13);
        assert!(
            m.left.distance > 0.42 && m.left.distance < 0.47,
            "{:?}",
            m.left
        );
        assert_eq!(m.right.points, 0);
        assert!(m.valid_left && !m.valid_right);
    }

    /// With the trimmed refit the three off-row points of bin 9 are gated out
    /// and the line lies on y = 0.42.
    #[test]
    fn trimmed_refit_drops_off_row_points() {
        let (mut finder, scan) = row_and_off_row_points(RowFinderConfig::default().trim_passes);
        let m = finder.find(&scan, 0.0);
        assert_eq!(m.left.points, 10);
        assert!((m.left.distance - 0.42).abs() < 1e-3, "{:?}", m.left);
        assert!(m.heading.abs() < 1e-3);
    }

    #[test]
    fn rotation_by_the_prior_aligns_tilted_rows() {
        // Rows tilted by -0.1 rad in the robot frame = robot heading +0.1 rad.
        let g = BeamGeometry::UST10LX;
        let mut scan: Scan<1081> = Scan::empty(g);
        let phi: f32 = 0.1;
        for (i, r) in scan.raw_mut().iter_mut().enumerate() {
            let a = g.angle(i) + phi; // beam direction in the row frame
            let (s, c) = (libm::sinf(a), libm::cosf(a));
            for wall in [0.35f32, -0.40] {
                if s * wall > 0.0 {
                    let t = wall / s;
                    if t * c > 0.15 && t * c < 1.8 {
                        *r = t;
                    }
                }
            }
        }
        let mut finder: HistogramRowFinder<1081> =
            HistogramRowFinder::new(RowFinderConfig::default()).unwrap();
        let m1 = finder.find(&scan, 0.0);
        assert!((m1.heading - phi).abs() < 2e-3, "{m1:?}");
        let m2 = finder.find(&scan, m1.heading);
        assert!((m2.heading - phi).abs() < 1e-3);
        assert!(
            (m2.d_left - 0.35).abs() < 2e-3 && (m2.d_right - 0.40).abs() < 2e-3,
            "{m2:?}"
        );
    }
}
