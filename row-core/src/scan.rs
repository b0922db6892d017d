//! Fixed-size LiDAR scans.
//!
//! A [`Scan`] owns `N` ranges in metres and the geometry of its beams. Returns
//! that cannot be a distance (0, NaN, ±inf, negative, below `range_min`, above
//! `range_max`) are never used: [`Scan::range`] gives `None` for them.

use crate::sensor_stamp::SensorStamp;
use crate::time::Instant;

/// Beams of a Hokuyo UST-10LX scan: 270° in 0.25° steps.
pub const UST10LX_BEAMS: usize = 1081;

/// Where the beams of a scan point and which ranges are believable.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeamGeometry {
    /// Angle of beam 0 in the robot frame, radians (counter-clockwise positive).
    pub angle_min: f32,
    /// Angle between consecutive beams, radians (positive: beams sweep right to left).
    pub angle_increment: f32,
    /// Shortest believable range, metres.
    pub range_min: f32,
    /// Longest believable range, metres.
    pub range_max: f32,
}

impl BeamGeometry {
    /// The UST-10LX as a real one reports itself: beam `i` at `(i - 540) · 0.25°`,
    /// ranges 0.02–30 m (the rated detection range is 10 m; farther returns are
    /// kept as the sensor sends them).
    pub const UST10LX: BeamGeometry = BeamGeometry {
        angle_min: -135.0 * core::f32::consts::PI / 180.0,
        angle_increment: 0.25 * core::f32::consts::PI / 180.0,
        range_min: 0.02,
        range_max: 30.0,
    };

    /// Angle of beam `i`, radians.
    pub fn angle(&self, i: usize) -> f32 {
        self.angle_min + self.angle_increment * i as f32
    }

    /// Checks that the geometry is usable: finite, a non-zero increment, and
    /// `0 <= range_min < range_max`.
    pub fn validate(&self) -> Result<(), ScanError> {
        let finite = self.angle_min.is_finite()
            && self.angle_increment.is_finite()
            && self.range_min.is_finite()
            && self.range_max.is_finite();
        if !finite || self.angle_increment == 0.0 {
            return Err(ScanError::BadGeometry);
        }
        if !(self.range_min >= 0.0 && self.range_min < self.range_max) {
            return Err(ScanError::BadGeometry);
        }
        Ok(())
    }
}

impl Default for BeamGeometry {
    fn default() -> Self {
        Self::UST10LX
    }
}

/// Errors building or filling a scan.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ScanError {
    /// The number of ranges given is not the scan's beam count.
    WrongBeamCount {
        /// Beams the scan holds.
        expected: usize,
        /// Ranges offered.
        got: usize,
    },
    /// The beam geometry is not finite or not ordered.
    BadGeometry,
}

impl core::fmt::Display for ScanError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ScanError::WrongBeamCount { expected, got } => {
                write!(f, "expected {expected} ranges, got {got}")
            }
            ScanError::BadGeometry => f.write_str("beam geometry is not finite or not ordered"),
        }
    }
}

/// One LiDAR scan: `N` ranges in metres, the time stamp of its first beam and
/// the beam geometry. Stored inline; no allocation.
#[derive(Clone, Debug, PartialEq)]
pub struct Scan<const N: usize = UST10LX_BEAMS> {
    ranges: [f32; N],
    /// Time of the scan, microseconds, in the clock the caller polls with.
    pub stamp: Instant,
    /// The sensor's own time stamp of the scan, if its driver knows it. The
    /// navigator takes a scan as new only when this moves on; `None` leaves
    /// freshness to [`stamp`](Self::stamp) alone.
    pub sensor_stamp: Option<SensorStamp>,
    /// Beam directions and range limits.
    pub geometry: BeamGeometry,
}

impl<const N: usize> Default for Scan<N> {
    fn default() -> Self {
        Self::empty(BeamGeometry::default())
    }
}

impl<const N: usize> Scan<N> {
    /// A scan with no returns (all ranges NaN) at time zero.
    pub const fn empty(geometry: BeamGeometry) -> Self {
        Scan {
            ranges: [f32::NAN; N],
            stamp: Instant::ZERO,
            sensor_stamp: None,
            geometry,
        }
    }

    /// A scan from `N` ranges (metres).
    pub fn new(ranges: [f32; N], stamp: Instant, geometry: BeamGeometry) -> Self {
        Scan {
            ranges,
            stamp,
            sensor_stamp: None,
            geometry,
        }
    }

    /// Copies `ranges` (metres) into the scan and clears its sensor stamp (set
    /// it afterwards if the sensor gave one); fails without changing the scan if
    /// the count is not `N`.
    pub fn fill_from(&mut self, ranges: &[f32], stamp: Instant) -> Result<(), ScanError> {
        if ranges.len() != N {
            return Err(ScanError::WrongBeamCount {
                expected: N,
                got: ranges.len(),
            });
        }
        self.ranges.copy_from_slice(ranges);
        self.stamp = stamp;
        self.sensor_stamp = None;
        Ok(())
    }

    /// Number of beams.
    pub const fn len(&self) -> usize {
        N
    }

    /// True for a scan type with no beams.
    pub const fn is_empty(&self) -> bool {
        N == 0
    }

    /// All raw ranges, metres, including invalid returns.
    pub fn raw(&self) -> &[f32; N] {
        &self.ranges
    }

    /// All raw ranges for writing (a driver fills them in place; no allocation).
    pub fn raw_mut(&mut self) -> &mut [f32; N] {
        &mut self.ranges
    }

    /// Range of beam `i` in metres, or `None` if the beam does not exist or its
    /// return is invalid (0, NaN, ±inf, negative, outside the geometry's limits).
    pub fn range(&self, i: usize) -> Option<f32> {
        let r = *self.ranges.get(i)?;
        self.is_believable(r).then_some(r)
    }

    /// True if `r` (metres) is a usable return for this scan's geometry.
    #[inline]
    pub fn is_believable(&self, r: f32) -> bool {
        // Comparisons with NaN are false, so NaN is rejected here too.
        r > 0.0 && r >= self.geometry.range_min && r <= self.geometry.range_max
    }

    /// Number of usable returns.
    pub fn valid_count(&self) -> usize {
        self.ranges
            .iter()
            .filter(|r| self.is_believable(**r))
            .count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invalid_returns_are_marked() {
        let mut scan: Scan<8> = Scan::empty(BeamGeometry::UST10LX);
        let values = [
            0.0,
            f32::NAN,
            f32::INFINITY,
            -1.0,
            0.01,
            31.0,
            1.5,
            f32::NEG_INFINITY,
        ];
        scan.fill_from(&values, Instant::from_millis(25)).unwrap();
        let valid: std::vec::Vec<_> = (0..8).map(|i| scan.range(i)).collect();
        assert_eq!(valid, [None, None, None, None, None, None, Some(1.5), None]);
        assert_eq!(scan.valid_count(), 1);
        assert_eq!(scan.range(99), None);
        assert_eq!(scan.stamp, Instant::from_millis(25));
    }

    #[test]
    fn wrong_count_is_an_error_and_changes_nothing() {
        let mut scan: Scan<4> = Scan::empty(BeamGeometry::UST10LX);
        let err = scan
            .fill_from(&[1.0; 3], Instant::from_millis(1))
            .unwrap_err();
        assert_eq!(
            err,
            ScanError::WrongBeamCount {
                expected: 4,
                got: 3
            }
        );
        assert!(scan.raw().iter().all(|r| r.is_nan()));
        assert_eq!(scan.stamp, Instant::ZERO);
    }

    #[test]
    fn ust10lx_beam_angles() {
        let g = BeamGeometry::UST10LX;
        assert!((g.angle(540)).abs() < 1e-6);
        assert!((g.angle(0) + 135f32.to_radians()).abs() < 1e-5);
        assert!((g.angle(1080) - 135f32.to_radians()).abs() < 1e-5);
        assert!(g.validate().is_ok());
        let bad = BeamGeometry {
            range_min: 2.0,
            range_max: 1.0,
            ..g
        };
        assert_eq!(bad.validate(), Err(ScanError::BadGeometry));
    }
}
