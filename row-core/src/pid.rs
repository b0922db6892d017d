//! Heading controller: PID on `φ_r - φ` giving the yaw-rate command ω.

use crate::angle::wrap;
use crate::config_error::{check, non_negative, positive, ConfigError};

/// A controller from reference and measured heading to a yaw-rate command.
pub trait Controller {
    /// The command ω (rad/s, positive left) for `reference` and `measured`
    /// headings (radians), `dt` seconds after the previous call (0 on the first).
    fn update(&mut self, reference: f32, measured: f32, dt: f32) -> f32;

    /// Forgets the integral and the previous measurement.
    fn reset(&mut self);
}

impl<T: Controller + ?Sized> Controller for &mut T {
    fn update(&mut self, reference: f32, measured: f32, dt: f32) -> f32 {
        T::update(self, reference, measured, dt)
    }
    fn reset(&mut self) {
        T::reset(self)
    }
}

/// PID gains and limits. The paper gives none; ours come from the heading loop:
/// the heading integrates ω (`φ̇ = ω`) behind ~0.1 s of motor lag, so a
/// proportional gain `kp` closes it with time constant `1/kp`. `kp = 2 s⁻¹`
/// settles a heading error in ~0.5 s (0.35 m at 0.7 m/s), far below the 40 Hz
/// update and the lag pole (~10 rad/s), so the loop keeps a wide phase margin.
/// A small `ki` removes steady bias (uneven wheels, gyro offset). `kd` on the
/// measurement damps the lag without kicking on reference steps. ω is limited
/// to ±1.5 rad/s, what a TerraSentia-class skid steer turns at walking speed.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct PidConfig {
    /// Proportional gain, (rad/s) per rad.
    pub kp: f32,
    /// Integral gain, (rad/s) per (rad·s).
    pub ki: f32,
    /// Derivative gain on the measured heading, (rad/s) per (rad/s).
    pub kd: f32,
    /// Largest |integral term| contribution, rad/s (anti-windup clamp).
    pub integral_limit: f32,
    /// Largest |ω| commanded, rad/s.
    pub output_limit: f32,
}

impl Default for PidConfig {
    fn default() -> Self {
        PidConfig {
            kp: 2.0,
            ki: 0.1,
            kd: 0.1,
            integral_limit: 0.3,
            output_limit: 1.5,
        }
    }
}

impl PidConfig {
    /// Checks that gains and limits are finite and not negative (limits positive).
    pub fn validate(&self) -> Result<(), ConfigError> {
        check(non_negative(self.kp), "kp")?;
        check(non_negative(self.ki), "ki")?;
        check(non_negative(self.kd), "kd")?;
        check(non_negative(self.integral_limit), "integral_limit")?;
        check(positive(self.output_limit), "output_limit")?;
        Ok(())
    }
}

/// PID with explicit `dt`, derivative on the measurement, integral clamp and
/// output saturation.
#[derive(Clone, Copy, Debug)]
pub struct Pid {
    config: PidConfig,
    /// Integral term (already multiplied by `ki`), rad/s.
    integral: f32,
    previous: Option<f32>,
}

impl Pid {
    /// A controller with `config`.
    pub fn new(config: PidConfig) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(Pid {
            config,
            integral: 0.0,
            previous: None,
        })
    }

    /// The configuration in use.
    pub fn config(&self) -> &PidConfig {
        &self.config
    }
}

impl Controller for Pid {
    fn update(&mut self, reference: f32, measured: f32, dt: f32) -> f32 {
        let c = &self.config;
        if !(reference.is_finite() && measured.is_finite()) {
            return 0.0;
        }
        let error = wrap(reference - measured);
        let dt_ok = dt.is_finite() && dt > 0.0;
        if dt_ok {
            self.integral =
                (self.integral + c.ki * error * dt).clamp(-c.integral_limit, c.integral_limit);
        }
        let derivative = match (self.previous, dt_ok) {
            (Some(prev), true) => wrap(measured - prev) / dt,
            _ => 0.0,
        };
        self.previous = Some(measured);
        let out = c.kp * error + self.integral - c.kd * derivative;
        if out.is_finite() {
            out.clamp(-c.output_limit, c.output_limit)
        } else {
            0.0
        }
    }

    fn reset(&mut self) {
        self.integral = 0.0;
        self.previous = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn proportional_integral_derivative_by_hand() {
        let mut pid = Pid::new(PidConfig {
            kp: 2.0,
            ki: 1.0,
            kd: 0.5,
            integral_limit: 10.0,
            output_limit: 10.0,
        })
        .unwrap();
        // First call: no dt, so only P: 2·0.1 = 0.2.
        assert!((pid.update(0.1, 0.0, 0.0) - 0.2).abs() < 1e-6);
        // Second: error 0.05, integral 1·0.05·0.1 = 0.005, derivative (0.05-0)/0.1 = 0.5
        // → 0.1 + 0.005 - 0.25 = -0.145.
        assert!((pid.update(0.1, 0.05, 0.1) + 0.145).abs() < 1e-6);
    }

    #[test]
    fn output_and_integral_are_clamped() {
        let mut pid = Pid::new(PidConfig {
            kp: 100.0,
            ki: 100.0,
            kd: 0.0,
            integral_limit: 0.3,
            output_limit: 1.5,
        })
        .unwrap();
        assert_eq!(pid.update(1.0, 0.0, 0.1), 1.5);
        assert_eq!(pid.update(-1.0, 0.0, 0.1), -1.5);
        pid.reset();
        let mut pid2 = Pid::new(PidConfig {
            kp: 0.0,
            ki: 100.0,
            kd: 0.0,
            integral_limit: 0.3,
            output_limit: 1.5,
        })
        .unwrap();
        for _ in 0..100 {
            pid2.update(1.0, 0.0, 0.1);
        }
        assert!((pid2.update(1.0, 0.0, 0.1) - 0.3).abs() < 1e-6);
    }

    #[test]
    fn non_finite_inputs_give_zero() {
        let mut pid = Pid::new(PidConfig::default()).unwrap();
        assert_eq!(pid.update(f32::NAN, 0.0, 0.025), 0.0);
        assert_eq!(pid.update(0.0, f32::INFINITY, 0.025), 0.0);
        assert!(pid.update(0.1, 0.0, f32::NAN).is_finite());
    }

    #[test]
    fn error_wraps_the_short_way() {
        let mut pid = Pid::new(PidConfig {
            kd: 0.0,
            ki: 0.0,
            ..Default::default()
        })
        .unwrap();
        // Reference just past +π, measured just past -π: 0.2 rad apart, not 2π-0.2.
        let w = pid.update(3.04, -3.04, 0.0);
        assert!(w < 0.0 && w > -0.5, "{w}");
    }
}
