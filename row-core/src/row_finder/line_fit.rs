//! Least-squares line fit from running sums, so that points can be accumulated
//! in one pass over the beams and never stored.

/// Running sums of points `(x, y)` for a least-squares fit of `y = a + m·x`
/// (metres). `x` is stored relative to `x_origin` to keep `f32` sums well
/// conditioned.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LineSums {
    /// Number of points.
    pub n: u32,
    sx: f32,
    sy: f32,
    sxx: f32,
    sxy: f32,
    syy: f32,
    /// Smallest `x` seen (relative to the origin), metres.
    x_min: f32,
    /// Largest `x` seen (relative to the origin), metres.
    x_max: f32,
}

/// A fitted line `y = intercept + slope · x` in the frame the points were given in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineFit {
    /// Points used.
    pub points: u32,
    /// `y` at `x = 0`, metres.
    pub intercept: f32,
    /// `dy/dx`, dimensionless.
    pub slope: f32,
    /// Root-mean-square vertical residual, metres.
    pub residual_sd: f32,
    /// Extent of the points along x, metres.
    pub length: f32,
}

impl LineFit {
    /// Angle of the line from the x axis, radians in `(-π/2, π/2)`.
    pub fn angle(&self) -> f32 {
        libm::atanf(self.slope)
    }

    /// Perpendicular distance from the origin to the line, metres.
    pub fn distance_to_origin(&self) -> f32 {
        libm::fabsf(self.intercept) / libm::sqrtf(1.0 + self.slope * self.slope)
    }
}

impl LineSums {
    /// Empty sums.
    pub const EMPTY: LineSums = LineSums {
        n: 0,
        sx: 0.0,
        sy: 0.0,
        sxx: 0.0,
        sxy: 0.0,
        syy: 0.0,
        x_min: f32::INFINITY,
        x_max: f32::NEG_INFINITY,
    };

    /// Adds a point whose `x` is already relative to the origin.
    #[inline]
    pub fn push(&mut self, x: f32, y: f32) {
        self.n = self.n.saturating_add(1);
        self.sx += x;
        self.sy += y;
        self.sxx += x * x;
        self.sxy += x * y;
        self.syy += y * y;
        // Plain comparisons: points are finite here, and `f32::min` pays for NaN.
        if x < self.x_min {
            self.x_min = x;
        }
        if x > self.x_max {
            self.x_max = x;
        }
    }

    /// Adds another set of sums with the same origin.
    pub fn merge(&mut self, other: &LineSums) {
        self.n = self.n.saturating_add(other.n);
        self.sx += other.sx;
        self.sy += other.sy;
        self.sxx += other.sxx;
        self.sxy += other.sxy;
        self.syy += other.syy;
        self.x_min = self.x_min.min(other.x_min);
        self.x_max = self.x_max.max(other.x_max);
    }

    /// The least-squares line, with `x_origin` (metres) added back so the result
    /// is in the points' original frame. `None` with fewer than two points, all
    /// points at one `x`, or non-finite sums.
    pub fn fit(&self, x_origin: f32) -> Option<LineFit> {
        if self.n < 2 {
            return None;
        }
        let n = self.n as f32;
        let mx = self.sx / n;
        let my = self.sy / n;
        let sxx = self.sxx - self.sx * mx;
        let sxy = self.sxy - self.sx * my;
        let syy = self.syy - self.sy * my;
        // A vertical spread this small cannot define a slope.
        if !(sxx > 1e-9 * n) {
            return None;
        }
        let slope = sxy / sxx;
        let centred_intercept = my - slope * mx;
        let residual_var = ((syy - slope * sxy) / n).max(0.0);
        let fit = LineFit {
            points: self.n,
            intercept: centred_intercept - slope * x_origin,
            slope,
            residual_sd: libm::sqrtf(residual_var),
            length: self.x_max - self.x_min,
        };
        let finite =
            fit.intercept.is_finite() && fit.slope.is_finite() && fit.residual_sd.is_finite();
        finite.then_some(fit)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hand-computed: points (1,1), (2,2), (3,2), (4,3) → slope 0.6, intercept 0.5,
    /// residuals (-0.1, 0.3, -0.3, 0.1) → RMS √0.05.
    #[test]
    fn hand_computed_fit() {
        let mut s = LineSums::EMPTY;
        for (x, y) in [(1.0, 1.0), (2.0, 2.0), (3.0, 2.0), (4.0, 3.0)] {
            s.push(x, y);
        }
        let f = s.fit(0.0).unwrap();
        assert!((f.slope - 0.6).abs() < 1e-5, "{f:?}");
        assert!((f.intercept - 0.5).abs() < 1e-5, "{f:?}");
        assert!((f.residual_sd - 0.05f32.sqrt()).abs() < 1e-5, "{f:?}");
        assert!((f.length - 3.0).abs() < 1e-6);
    }

    #[test]
    fn origin_shift_gives_the_same_line() {
        // Same points, with x stored relative to 2.5.
        let mut s = LineSums::EMPTY;
        for (x, y) in [(1.0, 1.0), (2.0, 2.0), (3.0, 2.0), (4.0, 3.0)] {
            s.push(x - 2.5, y);
        }
        let f = s.fit(2.5).unwrap();
        assert!((f.slope - 0.6).abs() < 1e-5);
        assert!((f.intercept - 0.5).abs() < 1e-5);
    }

    #[test]
    fn merged_sums_equal_one_pass() {
        let pts = [
            (0.1, 0.4),
            (0.5, 0.41),
            (0.9, 0.39),
            (1.3, 0.42),
            (1.7, 0.40),
        ];
        let mut all = LineSums::EMPTY;
        let (mut a, mut b) = (LineSums::EMPTY, LineSums::EMPTY);
        for (i, (x, y)) in pts.iter().enumerate() {
            all.push(*x, *y);
            if i % 2 == 0 {
                a.push(*x, *y)
            } else {
                b.push(*x, *y)
            }
        }
        a.merge(&b);
        let (fa, fb) = (a.fit(0.0).unwrap(), all.fit(0.0).unwrap());
        assert!((fa.slope - fb.slope).abs() < 1e-6);
        assert!((fa.intercept - fb.intercept).abs() < 1e-6);
        assert_eq!(fa.points, 5);
    }

    #[test]
    fn distance_and_angle() {
        // y = 1 + x: 45°, distance 1/√2.
        let f = LineFit {
            points: 2,
            intercept: 1.0,
            slope: 1.0,
            residual_sd: 0.0,
            length: 1.0,
        };
        assert!((f.angle() - core::f32::consts::FRAC_PI_4).abs() < 1e-6);
        assert!((f.distance_to_origin() - core::f32::consts::FRAC_1_SQRT_2).abs() < 1e-6);
    }

    #[test]
    fn degenerate_inputs_give_none() {
        let mut s = LineSums::EMPTY;
        assert!(s.fit(0.0).is_none());
        s.push(1.0, 1.0);
        assert!(s.fit(0.0).is_none());
        s.push(1.0, 2.0); // same x: vertical line
        assert!(s.fit(0.0).is_none());
    }
}
