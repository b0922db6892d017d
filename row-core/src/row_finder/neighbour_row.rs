//! The row beyond an accepted row: when a leaf close to the LiDAR hides one
//! row of the lane, the spacing between the row still seen and its outer
//! neighbour is the lane's width (rows are planted a fixed spacing apart),
//! which places the hidden row better than a nominal width can.
//!
//! One pass over the beams: each return is taken into the frame the rows were
//! fitted in, and its lateral distance beyond the accepted row's line goes
//! into a histogram of 2 cm bins over the spacings allowed. The three
//! adjacent bins holding the most range-weighted points are the neighbour if
//! they hold enough points, spread far enough along the rows and tight
//! enough: the acceptance rules of a row. The histogram lives on the stack
//! for the pass (64 bins of 24 bytes).

use crate::beam_table::BeamTable;
use crate::scan::Scan;

/// Width of a spacing bin, metres.
const BIN: f32 = 0.02;
/// Most spacing bins (1.28 m of spacings).
const BINS: usize = 64;

/// Where to look for the neighbour, in the frame of the fit.
#[derive(Clone, Copy, Debug)]
pub(super) struct NeighbourSearch {
    /// Heading the beams are rotated by, radians.
    pub heading: f32,
    /// Bend the points are straightened by (`y − bend·x²`), 1/m.
    pub bend: f32,
    /// The accepted row's line `y = offset + slope·x`, metres and m/m.
    pub offset: f32,
    /// Slope of that line (dimensionless).
    pub slope: f32,
    /// +1 when the accepted row is the left one (its neighbour lies at
    /// larger `y`), −1 for the right one.
    pub outward: f32,
    /// Smallest and largest spacing looked for, metres along `y`.
    pub spacing: (f32, f32),
    /// Near and far edge of the box along the rows, metres.
    pub x_range: (f32, f32),
    /// Fewest points, shortest extent along the rows (metres) and largest
    /// RMS scatter (metres) of an accepted neighbour.
    pub min_points: u32,
    /// See `min_points`.
    pub min_length: f32,
    /// See `min_points`.
    pub max_sd: f32,
}

/// The neighbour found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct NeighbourRow {
    /// Spacing between the accepted row's line and the neighbour's, metres
    /// along `y` of the fit's frame (the stalks' near faces of both).
    pub spacing: f32,
    /// Points of the neighbour.
    pub points: u32,
    /// Extent of its points along the rows, metres.
    pub length: f32,
    /// RMS scatter of its points about their mean spacing, metres.
    pub residual_sd: f32,
}

/// One bin's sums.
#[derive(Clone, Copy)]
struct Bin {
    w: f32,
    wu: f32,
    wu2: f32,
    points: u32,
    x_min: f32,
    x_max: f32,
}

impl Bin {
    const EMPTY: Bin = Bin {
        w: 0.0,
        wu: 0.0,
        wu2: 0.0,
        points: 0,
        x_min: f32::INFINITY,
        x_max: f32::NEG_INFINITY,
    };

    fn add(&mut self, other: &Bin) {
        self.w += other.w;
        self.wu += other.wu;
        self.wu2 += other.wu2;
        self.points += other.points;
        self.x_min = self.x_min.min(other.x_min);
        self.x_max = self.x_max.max(other.x_max);
    }
}

/// The outer neighbour of the accepted row described by `s`, if the scan
/// shows one.
pub(super) fn find_neighbour<const N: usize>(
    scan: &Scan<N>,
    table: &BeamTable<N>,
    s: &NeighbourSearch,
) -> Option<NeighbourRow> {
    let (lo, hi) = s.spacing;
    if !(lo.is_finite() && hi > lo) {
        return None;
    }
    let bins = (((hi - lo) / BIN) as usize).clamp(1, BINS);
    let mut hist = [Bin::EMPTY; BINS];
    let (sin_p, cos_p) = (libm::sinf(s.heading), libm::cosf(s.heading));
    let (first, last) = table.forward_window(core::f32::consts::FRAC_PI_2 + libm::fabsf(s.heading));
    let ranges = scan.raw().get(first..last).unwrap_or(&[]);
    let cos = table.cos().get(first..last).unwrap_or(&[]);
    let sin = table.sin().get(first..last).unwrap_or(&[]);
    let (r_min, r_max) = (scan.geometry.range_min.max(0.0), scan.geometry.range_max);
    let (x_min, x_max) = s.x_range;
    for ((&r, &cb), &sb) in ranges.iter().zip(cos).zip(sin) {
        if !(r > r_min && r <= r_max) {
            continue;
        }
        let (xr, yr) = (r * cb, r * sb);
        let x = xr * cos_p - yr * sin_p;
        if !(x > x_min && x < x_max) {
            continue;
        }
        let y = xr * sin_p + yr * cos_p - s.bend * x * x;
        let u = s.outward * (y - (s.offset + s.slope * x));
        let k = (u - lo) / BIN;
        if !(k >= 0.0) {
            continue;
        }
        if let Some(b) = hist.get_mut(k as usize).filter(|_| (k as usize) < bins) {
            // Range-weighted, as in the fit: the near beams of a leaf do not
            // outnumber a row.
            b.w += x;
            b.wu += x * u;
            b.wu2 += x * u * u;
            b.points += 1;
            b.x_min = b.x_min.min(x);
            b.x_max = b.x_max.max(x);
        }
    }
    // Three bins together, so that a row straddling two bins is not split.
    let mut best = Bin::EMPTY;
    for k in 0..bins {
        let mut sum = Bin::EMPTY;
        for j in k.saturating_sub(1)..(k + 2).min(bins) {
            if let Some(b) = hist.get(j) {
                sum.add(b);
            }
        }
        if sum.w > best.w {
            best = sum;
        }
    }
    if !(best.w > 0.0) || best.points < s.min_points {
        return None;
    }
    let length = best.x_max - best.x_min;
    let mean = best.wu / best.w;
    let sd = libm::sqrtf((best.wu2 / best.w - mean * mean).max(0.0));
    (length >= s.min_length && sd <= s.max_sd && mean.is_finite()).then_some(NeighbourRow {
        spacing: mean,
        points: best.points,
        length,
        residual_sd: sd,
    })
}

/// A scan of walls `(y, x_from, x_to)` (robot frame, metres), the nearest
/// return along each beam: the test scene of this module and the finder's.
#[cfg(test)]
pub(super) fn wall_pieces(ws: &[(f32, f32, f32)]) -> Scan<1081> {
    let g = crate::scan::BeamGeometry::UST10LX;
    let mut scan: Scan<1081> = Scan::empty(g);
    for (i, r) in scan.raw_mut().iter_mut().enumerate() {
        let a = g.angle(i);
        let (s, c) = (libm::sinf(a), libm::cosf(a));
        for &(wall, from, to) in ws {
            if s * wall > 0.0 {
                let t = wall / s;
                if t * c > from && t * c < to && !(r.is_finite() && *r < t) {
                    *r = t;
                }
            }
        }
    }
    scan
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scan::BeamGeometry;

    fn search(offset: f32, outward: f32) -> NeighbourSearch {
        NeighbourSearch {
            heading: 0.0,
            bend: 0.0,
            offset,
            slope: 0.0,
            outward,
            spacing: (0.375, 1.125),
            x_range: (0.1, 2.2),
            min_points: 8,
            min_length: 0.4,
            max_sd: 0.05,
        }
    }

    #[test]
    fn the_row_beyond_gives_the_spacing() {
        let table = BeamTable::<1081>::new(BeamGeometry::UST10LX);
        // Right row at -0.3 m (seen from 0.6 m on, so that the row beyond
        // shows through), its neighbour 0.65 m farther; the left row is not
        // in the scan.
        let scan = wall_pieces(&[(-0.3, 0.6, 2.0), (-0.95, 0.15, 2.0)]);
        let n = find_neighbour(&scan, &table, &search(-0.3, -1.0)).unwrap();
        assert!((n.spacing - 0.65).abs() < 0.01, "{n:?}");
        assert!(n.points >= 8 && n.length >= 0.4, "{n:?}");
        // Looking beyond the left row, there is nothing.
        assert_eq!(find_neighbour(&scan, &table, &search(0.3, 1.0)), None);
    }

    #[test]
    fn a_spacing_outside_the_window_is_not_taken() {
        let table = BeamTable::<1081>::new(BeamGeometry::UST10LX);
        let scan = wall_pieces(&[(0.3, 0.6, 2.0), (1.6, 0.15, 2.0)]);
        assert_eq!(find_neighbour(&scan, &table, &search(0.3, 1.0)), None);
    }
}
