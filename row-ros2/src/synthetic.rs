//! A synthetic lane for exercising the node without the simulator: the
//! UST-10LX's 1081 ranges of two rows of stalks `half` metres to either
//! side, with millimetre noise that changes from scan to scan (a real
//! sensor's ranges never repeat, and the node refuses frozen ones).

use row_core::{BeamGeometry, UST10LX_BEAMS};

/// Ranges (m; NaN: no return) of scan number `k` in a straight lane
/// `2 * half` metres wide, stalks every 10 cm up to 3 m ahead.
pub fn lane_ranges(half: f32, k: u64) -> Vec<f32> {
    let g = BeamGeometry::UST10LX;
    (0..UST10LX_BEAMS)
        .map(|i| {
            let (s, c) = g.angle(i).sin_cos();
            if c <= 0.0 || s.abs() < 1e-3 {
                return f32::NAN;
            }
            let d = half / s.abs();
            let x = d * c;
            if x < 3.0 && (x * 10.0).fract() < 0.5 {
                let noise = ((i as u64 * 7 + k) % 5) as f32;
                d + 1e-3 * noise
            } else {
                f32::NAN
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_lane_has_returns_on_both_sides_and_changes_between_scans() {
        let a = lane_ranges(0.38, 0);
        let b = lane_ranges(0.38, 1);
        assert_eq!(a.len(), UST10LX_BEAMS);
        let g = BeamGeometry::UST10LX;
        let left = (0..UST10LX_BEAMS)
            .filter(|&i| g.angle(i) > 0.0 && a[i].is_finite())
            .count();
        let right = (0..UST10LX_BEAMS)
            .filter(|&i| g.angle(i) < 0.0 && a[i].is_finite())
            .count();
        assert!(left > 50 && right > 50, "{left} {right}");
        assert_ne!(
            a.iter().map(|r| r.to_bits()).collect::<Vec<_>>(),
            b.iter().map(|r| r.to_bits()).collect::<Vec<_>>()
        );
    }
}
