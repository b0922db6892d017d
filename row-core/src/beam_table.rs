//! Precomputed beam directions, so the per-scan loop does no trigonometry.

use crate::scan::BeamGeometry;

/// Unit direction `(cos θᵢ, sin θᵢ)` of every beam of a geometry, computed once.
/// `8 · N` bytes (8.6 kB for a UST-10LX).
#[derive(Clone, Debug)]
pub struct BeamTable<const N: usize> {
    cos: [f32; N],
    sin: [f32; N],
    geometry: BeamGeometry,
}

impl<const N: usize> BeamTable<N> {
    /// Directions of the `N` beams of `geometry`.
    pub fn new(geometry: BeamGeometry) -> Self {
        let mut table = BeamTable {
            cos: [0.0; N],
            sin: [0.0; N],
            geometry,
        };
        table.rebuild(geometry);
        table
    }

    /// Recomputes the table for `geometry` (only when a sensor reports a new one).
    pub fn rebuild(&mut self, geometry: BeamGeometry) {
        for (i, (c, s)) in self.cos.iter_mut().zip(self.sin.iter_mut()).enumerate() {
            let a = geometry.angle(i);
            *c = libm::cosf(a);
            *s = libm::sinf(a);
        }
        self.geometry = geometry;
    }

    /// The geometry the table was built for.
    pub fn geometry(&self) -> &BeamGeometry {
        &self.geometry
    }

    /// Cosines of the beam angles.
    pub fn cos(&self) -> &[f32; N] {
        &self.cos
    }

    /// Sines of the beam angles.
    pub fn sin(&self) -> &[f32; N] {
        &self.sin
    }

    /// Index range `[first, last)` of the beams whose angle lies within
    /// `±half_angle` radians of straight ahead.
    pub fn forward_window(&self, half_angle: f32) -> (usize, usize) {
        let g = &self.geometry;
        if !(half_angle.is_finite() && g.angle_increment.is_finite()) || g.angle_increment == 0.0 {
            return (0, N);
        }
        let a = (-half_angle - g.angle_min) / g.angle_increment;
        let b = (half_angle - g.angle_min) / g.angle_increment;
        let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
        // `as usize` saturates: negatives become 0, huge values usize::MAX.
        let first = (libm::floorf(lo) as usize).min(N);
        let last = ((libm::ceilf(hi) as usize).saturating_add(1)).min(N);
        (first, last.max(first))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directions_match_angles() {
        let t: BeamTable<1081> = BeamTable::new(BeamGeometry::UST10LX);
        assert!((t.cos()[540] - 1.0).abs() < 1e-6);
        assert!(t.sin()[540].abs() < 1e-6);
        assert!((t.sin()[1080] - 135f32.to_radians().sin()).abs() < 1e-5);
        assert!((t.cos()[0] - (-135f32).to_radians().cos()).abs() < 1e-5);
    }

    #[test]
    fn forward_window_covers_the_requested_angles() {
        let t: BeamTable<1081> = BeamTable::new(BeamGeometry::UST10LX);
        let (a, b) = t.forward_window(90f32.to_radians());
        // Beams 180 (-90°) to 900 (+90°) inclusive, with at most one spare beam.
        assert!(
            (179..=180).contains(&a) && (901..=902).contains(&b),
            "{a} {b}"
        );
        assert_eq!(t.forward_window(4.0), (0, 1081));
        assert_eq!(t.forward_window(f32::NAN), (0, 1081));
    }
}
