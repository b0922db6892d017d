//! Angle helpers (radians).

use core::f32::consts::PI;

/// Wraps an angle in radians into `[-π, π)`. Non-finite input is returned as is
/// (callers reject non-finite values before they reach a filter).
pub fn wrap(angle: f32) -> f32 {
    if !angle.is_finite() {
        return angle;
    }
    let two_pi = 2.0 * PI;
    let wrapped = angle - two_pi * libm::floorf((angle + PI) / two_pi);
    // Rounding can land exactly on +π; fold it back into the half-open range.
    if wrapped >= PI {
        wrapped - two_pi
    } else {
        wrapped
    }
}

/// Degrees to radians.
pub fn deg(degrees: f32) -> f32 {
    degrees * (PI / 180.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wraps_into_half_open_range() {
        assert!((wrap(3.0 * PI) + PI).abs() < 1e-5);
        assert!((wrap(-3.0 * PI) + PI).abs() < 1e-5);
        assert!((wrap(0.5) - 0.5).abs() < 1e-7);
        assert!((wrap(2.0 * PI + 0.25) - 0.25).abs() < 1e-5);
        assert!((wrap(-0.25 - 4.0 * PI) + 0.25).abs() < 1e-5);
        assert!(wrap(f32::NAN).is_nan());
    }

    #[test]
    fn degrees() {
        assert!((deg(180.0) - PI).abs() < 1e-6);
    }
}
