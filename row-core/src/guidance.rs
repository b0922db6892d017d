//! The Local Goal Generator: a vector field on the lateral error that gives the
//! heading to hold.
//!
//! The reference paper shapes the approach to the lane centre with
//! `f(e_d) = (b / |e_d / e|)^c`. Its printed `φ_r = arctan(df/dx)` is the tangent's
//! angle from the *lateral* axis and tends to ±90° at the centre; the heading
//! relative to the rows is its complement,
//! `tan |φ_r| = 1 / |f'(e_d)| = |e_d|^(c+1) / (c · b^c · e^c)`,
//! signed toward the lane centre (the sign of `e_d`). Near the centre the
//! reference is almost zero (a dead band, no weaving); far from it the reference
//! grows toward, never reaching, 90°.

use crate::config_error::{check, positive, ConfigError};
use crate::estimator::RowState;

/// Turns an estimate into a reference heading.
pub trait Guidance {
    /// Heading to hold, radians, positive toward the left row.
    fn reference_heading(&self, estimate: &RowState) -> f32;
}

impl<T: Guidance + ?Sized> Guidance for &T {
    fn reference_heading(&self, estimate: &RowState) -> f32 {
        T::reference_heading(self, estimate)
    }
}

/// Parameters of the vector field (the paper's `b = 3.8`, `c = 0.55`, `e = 0.7`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct VectorFieldConfig {
    /// Scale of the trajectory `b` (the paper's "curve smoothness"), m^(c)/m^(c).
    pub b: f32,
    /// Exponent `c` (the paper's "dead band"), dimensionless.
    pub c: f32,
    /// Width constant `e`, metres.
    pub e: f32,
    /// Reference offset from the lane centre `d_ref`, metres, at most 1 m either
    /// way (0: drive the centre).
    pub d_ref: f32,
}

impl Default for VectorFieldConfig {
    fn default() -> Self {
        VectorFieldConfig {
            b: 3.8,
            c: 0.55,
            e: 0.7,
            d_ref: 0.0,
        }
    }
}

impl VectorFieldConfig {
    /// Checks that `b`, `c`, `e` are finite and positive and `d_ref` within 1 m.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check(positive(self.b), "b")?;
        check(positive(self.c), "c")?;
        check(positive(self.e), "e")?;
        check((-1.0..=1.0).contains(&self.d_ref), "d_ref")?;
        Ok(())
    }
}

/// The paper's vector-field guidance with the corrected heading formula.
#[derive(Clone, Copy, Debug)]
pub struct VectorFieldGuidance {
    config: VectorFieldConfig,
    /// `c · b^c · e^c`, computed once.
    denominator: f32,
    /// Linear term added inside the arctangent, rad per metre of error (0
    /// for the paper's field).
    lateral_gain: f32,
}

impl VectorFieldGuidance {
    /// Guidance with `config`.
    pub fn new(config: VectorFieldConfig) -> Result<Self, ConfigError> {
        config.validate()?;
        let c = config.c;
        let denominator = c * libm::powf(config.b, c) * libm::powf(config.e, c);
        check(positive(denominator), "b")?;
        Ok(VectorFieldGuidance {
            config,
            denominator,
            lateral_gain: 0.0,
        })
    }

    /// This guidance with a linear term `k · |e_d|` (rad/m, finite and not
    /// negative) added to the field inside the arctangent. The paper's field
    /// grows as `|e_d|^1.55` and so barely steers at a few centimetres; a
    /// lane only a little wider than the body, or an obstacle to pass, needs
    /// those centimetres corrected within a metre or two.
    pub fn with_lateral_gain(mut self, k: f32) -> Result<Self, ConfigError> {
        check(k.is_finite() && k >= 0.0, "lateral_gain")?;
        self.lateral_gain = k;
        Ok(self)
    }

    /// Reference heading for a lateral error `e_d = d_ref - cte` (metres).
    pub fn heading_for_error(&self, e_d: f32) -> f32 {
        if !e_d.is_finite() {
            return 0.0;
        }
        let field = libm::powf(libm::fabsf(e_d), self.config.c + 1.0) / self.denominator;
        // The zero gain leaves the paper's expression exactly as it was.
        let magnitude = if self.lateral_gain > 0.0 {
            libm::atanf(field + self.lateral_gain * libm::fabsf(e_d))
        } else {
            libm::atanf(field)
        };
        if e_d < 0.0 {
            -magnitude
        } else {
            magnitude
        }
    }
}

impl Guidance for VectorFieldGuidance {
    fn reference_heading(&self, estimate: &RowState) -> f32 {
        self.heading_for_error(self.config.d_ref - estimate.cte())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn paper() -> VectorFieldGuidance {
        VectorFieldGuidance::new(VectorFieldConfig::default()).unwrap()
    }

    /// By hand: c·b^c·e^c = 0.55 · 3.8^0.55 · 0.7^0.55 = 0.55 · 2.083920 · 0.821872
    /// = 0.941993. e_d = 0.1: 0.1^1.55 = 0.028184 → atan(0.029920) = 0.029910 rad.
    /// e_d = 0.3: 0.3^1.55 = 0.154717 → atan(0.164244) = 0.162791 rad.
    /// e_d = 1.0: atan(1/0.941993) = 0.815259 rad.
    #[test]
    fn hand_computed_values() {
        let g = paper();
        assert!(
            (g.denominator - 0.941_993).abs() < 1e-4,
            "{}",
            g.denominator
        );
        assert!((g.heading_for_error(0.1) - 0.029_910).abs() < 2e-5);
        assert!((g.heading_for_error(0.3) - 0.162_791).abs() < 1e-4);
        assert!((g.heading_for_error(-0.3) + 0.162_791).abs() < 1e-4);
        assert!((g.heading_for_error(1.0) - 0.815_259).abs() < 1e-4);
        assert_eq!(g.heading_for_error(0.0), 0.0);
        assert_eq!(g.heading_for_error(f32::NAN), 0.0);
    }

    /// With k = 0.8 rad/m at e_d = 0.05: 0.05^1.55 / 0.941993 = 0.010217,
    /// + 0.04 → atan(0.050217) = 0.050175 rad, against 0.010217 rad without.
    #[test]
    fn the_lateral_gain_adds_a_linear_term() {
        let g = paper().with_lateral_gain(0.8).unwrap();
        assert!((g.heading_for_error(0.05) - 0.050_175).abs() < 2e-5);
        assert!((g.heading_for_error(-0.05) + 0.050_175).abs() < 2e-5);
        assert!((paper().heading_for_error(0.05) - 0.010_217).abs() < 2e-5);
        assert_eq!(
            paper()
                .with_lateral_gain(0.0)
                .unwrap()
                .heading_for_error(0.3),
            paper().heading_for_error(0.3)
        );
        assert!(paper().with_lateral_gain(-1.0).is_err());
        assert!(paper().with_lateral_gain(f32::NAN).is_err());
    }

    #[test]
    fn robot_left_of_centre_is_steered_right() {
        // d_left small → robot left of centre → cte > 0 → e_d < 0 → turn right.
        let s = RowState {
            d_left: 0.2,
            d_right: 0.55,
            heading: 0.0,
        };
        assert!(s.cte() > 0.0);
        assert!(paper().reference_heading(&s) < 0.0);
    }

    proptest! {
        #[test]
        fn tends_to_zero_at_the_centre(e in 0.0f32..1e-3) {
            prop_assert!(paper().heading_for_error(e).abs() < 1e-4);
        }

        #[test]
        fn grows_monotonically_and_stays_below_90_degrees(a in 0.0f32..10.0, b in 0.0f32..10.0) {
            let g = paper();
            let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
            prop_assert!(g.heading_for_error(lo) <= g.heading_for_error(hi));
            prop_assert!(g.heading_for_error(hi) < core::f32::consts::FRAC_PI_2);
            prop_assert!(g.heading_for_error(-hi) > -core::f32::consts::FRAC_PI_2);
        }

        #[test]
        fn steers_toward_the_centre(e in -5.0f32..5.0) {
            let r = paper().heading_for_error(e);
            prop_assert!(r * e >= 0.0);
            prop_assert_eq!(r, -paper().heading_for_error(-e));
        }
    }
}
