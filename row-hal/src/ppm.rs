//! Wheel speed to RC-style PPM pulses, as VESC motor controllers read them.

/// Maps a wheel speed to a PPM pulse and a PWM duty cycle: 1.0 ms full reverse,
/// 1.5 ms neutral, 2.0 ms full forward, in 20 ms (50 Hz) frames.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PpmMapping {
    /// Frame period, microseconds (50 Hz: 20 000).
    pub period_us: f32,
    /// Neutral pulse, microseconds.
    pub neutral_us: f32,
    /// Pulse change from neutral to full speed, microseconds.
    pub full_scale_us: f32,
    /// Shortest pulse ever sent, microseconds.
    pub min_us: f32,
    /// Longest pulse ever sent, microseconds.
    pub max_us: f32,
    /// Wheel speed at full scale, m/s.
    pub full_speed: f32,
    /// Flip the direction (a motor mounted mirrored).
    pub reversed: bool,
}

impl Default for PpmMapping {
    fn default() -> Self {
        PpmMapping {
            period_us: 20_000.0,
            neutral_us: 1_500.0,
            full_scale_us: 500.0,
            min_us: 1_000.0,
            max_us: 2_000.0,
            full_speed: 1.2,
            reversed: false,
        }
    }
}

impl PpmMapping {
    /// Pulse width for `speed` (m/s), microseconds, within `[min_us, max_us]`.
    /// Non-finite speeds give neutral.
    pub fn pulse_us(&self, speed: f32) -> f32 {
        if !(speed.is_finite() && self.full_speed > 0.0) {
            return self.neutral_us;
        }
        let signed = if self.reversed { -speed } else { speed };
        let fraction = (signed / self.full_speed).clamp(-1.0, 1.0);
        (self.neutral_us + fraction * self.full_scale_us).clamp(self.min_us, self.max_us)
    }

    /// The duty value for a pulse of `pulse_us` on a channel whose full duty is
    /// `max_duty`.
    pub fn duty_for_pulse(&self, pulse_us: f32, max_duty: u16) -> u16 {
        if !(self.period_us > 0.0 && pulse_us.is_finite()) {
            return 0;
        }
        let duty = libm::roundf(pulse_us / self.period_us * f32::from(max_duty));
        // `as` saturates into u16.
        duty.clamp(0.0, f32::from(max_duty)) as u16
    }

    /// Duty for `speed` (m/s).
    pub fn duty(&self, speed: f32, max_duty: u16) -> u16 {
        self.duty_for_pulse(self.pulse_us(speed), max_duty)
    }

    /// Duty for neutral.
    pub fn neutral_duty(&self, max_duty: u16) -> u16 {
        self.duty_for_pulse(self.neutral_us, max_duty)
    }

    /// The pulse a duty value stands for, microseconds (for reading a channel back).
    pub fn pulse_for_duty(&self, duty: u16, max_duty: u16) -> f32 {
        if max_duty == 0 {
            return 0.0;
        }
        f32::from(duty) / f32::from(max_duty) * self.period_us
    }

    /// The wheel speed a pulse stands for, m/s (the inverse of [`pulse_us`](Self::pulse_us)).
    pub fn speed_for_pulse(&self, pulse_us: f32) -> f32 {
        if !(self.full_scale_us > 0.0 && pulse_us.is_finite()) {
            return 0.0;
        }
        let fraction = ((pulse_us - self.neutral_us) / self.full_scale_us).clamp(-1.0, 1.0);
        let speed = fraction * self.full_speed;
        if self.reversed {
            -speed
        } else {
            speed
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vesc_pulses() {
        let m = PpmMapping::default();
        assert_eq!(m.pulse_us(0.0), 1500.0);
        assert_eq!(m.pulse_us(1.2), 2000.0);
        assert_eq!(m.pulse_us(-5.0), 1000.0);
        assert_eq!(m.pulse_us(f32::NAN), 1500.0);
        assert!((m.pulse_us(0.6) - 1750.0).abs() < 1e-3);
        // 1.5 ms of 20 ms = 7.5 % of 20 000 = 1500.
        assert_eq!(m.neutral_duty(20_000), 1500);
        assert_eq!(m.duty(1.2, 20_000), 2000);
        assert_eq!(m.duty(0.0, u16::MAX), 4915);
        assert!((m.speed_for_pulse(m.pulse_us(0.3)) - 0.3).abs() < 1e-5);
        let r = PpmMapping {
            reversed: true,
            ..m
        };
        assert_eq!(r.pulse_us(1.2), 1000.0);
        assert!((r.speed_for_pulse(1000.0) - 1.2).abs() < 1e-5);
    }
}
