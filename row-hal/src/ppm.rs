//! Wheel speed to RC-style PPM pulses, as VESC motor controllers read them.

/// The numbers of a PPM output, as a configuration gives them; checked by
/// [`PpmMapping::new`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PpmSettings {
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

impl Default for PpmSettings {
    /// VESC defaults: 1.0 ms full reverse, 1.5 ms neutral, 2.0 ms full forward,
    /// 20 ms frames, 1.2 m/s at full scale.
    fn default() -> Self {
        PpmSettings {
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

/// Why [`PpmSettings`] cannot drive a motor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum PpmError {
    /// A number is NaN or infinite.
    NotFinite,
    /// The frame period is not positive.
    PeriodNotPositive,
    /// The full-scale pulse change is not positive.
    FullScaleNotPositive,
    /// The wheel speed at full scale is not positive.
    FullSpeedNotPositive,
    /// The pulses are not ordered `0 ≤ min ≤ neutral ≤ max`.
    PulsesOutOfOrder,
    /// The longest pulse does not fit in the frame period.
    PulseLongerThanPeriod,
}

impl core::fmt::Display for PpmError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            PpmError::NotFinite => "a pulse setting is not a finite number",
            PpmError::PeriodNotPositive => "the PWM period must be positive",
            PpmError::FullScaleNotPositive => "the full-scale pulse change must be positive",
            PpmError::FullSpeedNotPositive => "the wheel speed at full scale must be positive",
            PpmError::PulsesOutOfOrder => "the pulses must satisfy 0 <= min <= neutral <= max",
            PpmError::PulseLongerThanPeriod => "the longest pulse must be shorter than the period",
        })
    }
}

/// Maps a wheel speed to a PPM pulse and a PWM duty cycle: 1.0 ms full reverse,
/// 1.5 ms neutral, 2.0 ms full forward, in 20 ms (50 Hz) frames by default.
///
/// Built only from checked [`PpmSettings`], so every pulse it gives lies in
/// `[min_us, max_us]` whatever speed it is asked for.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PpmMapping {
    s: PpmSettings,
}

impl PpmMapping {
    /// A mapping from `settings`, refused unless every number is finite, the
    /// period, full scale and full speed are positive, `0 ≤ min ≤ neutral ≤
    /// max` and `max < period`.
    pub fn new(settings: PpmSettings) -> Result<Self, PpmError> {
        let s = settings;
        let numbers = [
            s.period_us,
            s.neutral_us,
            s.full_scale_us,
            s.min_us,
            s.max_us,
            s.full_speed,
        ];
        if !numbers.iter().all(|x| x.is_finite()) {
            return Err(PpmError::NotFinite);
        }
        if !(s.period_us > 0.0) {
            return Err(PpmError::PeriodNotPositive);
        }
        if !(s.full_scale_us > 0.0) {
            return Err(PpmError::FullScaleNotPositive);
        }
        if !(s.full_speed > 0.0) {
            return Err(PpmError::FullSpeedNotPositive);
        }
        if !(0.0 <= s.min_us && s.min_us <= s.neutral_us && s.neutral_us <= s.max_us) {
            return Err(PpmError::PulsesOutOfOrder);
        }
        if !(s.max_us < s.period_us) {
            return Err(PpmError::PulseLongerThanPeriod);
        }
        Ok(PpmMapping { s })
    }

    /// The same mapping with the direction flipped or not.
    pub fn with_reversed(self, reversed: bool) -> Self {
        PpmMapping {
            s: PpmSettings { reversed, ..self.s },
        }
    }

    /// The checked settings.
    pub fn settings(&self) -> PpmSettings {
        self.s
    }

    /// Frame period, microseconds.
    pub fn period_us(&self) -> f32 {
        self.s.period_us
    }

    /// Neutral pulse, microseconds.
    pub fn neutral_us(&self) -> f32 {
        self.s.neutral_us
    }

    /// Shortest pulse ever sent, microseconds.
    pub fn min_us(&self) -> f32 {
        self.s.min_us
    }

    /// Longest pulse ever sent, microseconds.
    pub fn max_us(&self) -> f32 {
        self.s.max_us
    }

    /// Pulse width for `speed` (m/s), microseconds, within `[min_us, max_us]`.
    /// Non-finite speeds give neutral.
    pub fn pulse_us(&self, speed: f32) -> f32 {
        let s = &self.s;
        if !speed.is_finite() {
            return s.neutral_us;
        }
        let signed = if s.reversed { -speed } else { speed };
        // `max`/`min` rather than `clamp`: no panic even if the limits were
        // wrong (they are checked finite and ordered at construction).
        // Constant, ordered bounds: `clamp` cannot panic here.
        let fraction = (signed / s.full_speed).clamp(-1.0, 1.0);
        (s.neutral_us + fraction * s.full_scale_us)
            .max(s.min_us)
            .min(s.max_us)
    }

    /// The duty value for a pulse of `pulse_us` on a channel whose full duty is
    /// `max_duty`.
    pub fn duty_for_pulse(&self, pulse_us: f32, max_duty: u16) -> u16 {
        if !pulse_us.is_finite() {
            return 0;
        }
        let duty = libm::roundf(pulse_us / self.s.period_us * f32::from(max_duty));
        // `as` saturates into u16 (and takes NaN to 0).
        duty.max(0.0).min(f32::from(max_duty)) as u16
    }

    /// Duty for `speed` (m/s).
    pub fn duty(&self, speed: f32, max_duty: u16) -> u16 {
        self.duty_for_pulse(self.pulse_us(speed), max_duty)
    }

    /// Duty for neutral.
    pub fn neutral_duty(&self, max_duty: u16) -> u16 {
        self.duty_for_pulse(self.s.neutral_us, max_duty)
    }

    /// The pulse a duty value stands for, microseconds (for reading a channel back).
    pub fn pulse_for_duty(&self, duty: u16, max_duty: u16) -> f32 {
        if max_duty == 0 {
            return 0.0;
        }
        f32::from(duty) / f32::from(max_duty) * self.s.period_us
    }

    /// The wheel speed a pulse stands for, m/s (the inverse of [`pulse_us`](Self::pulse_us)).
    pub fn speed_for_pulse(&self, pulse_us: f32) -> f32 {
        let s = &self.s;
        if !pulse_us.is_finite() {
            return 0.0;
        }
        let fraction = ((pulse_us - s.neutral_us) / s.full_scale_us).clamp(-1.0, 1.0);
        let speed = fraction * s.full_speed;
        if s.reversed {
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
    fn bad_settings_are_refused() {
        let ok = PpmSettings::default();
        let bad = |s: PpmSettings| PpmMapping::new(s).err();
        assert_eq!(bad(ok), None);
        assert_eq!(
            bad(PpmSettings {
                min_us: 2_100.0,
                ..ok
            }),
            Some(PpmError::PulsesOutOfOrder),
            "min > max"
        );
        assert_eq!(
            bad(PpmSettings {
                max_us: f32::NAN,
                ..ok
            }),
            Some(PpmError::NotFinite)
        );
        assert_eq!(
            bad(PpmSettings {
                neutral_us: 900.0,
                ..ok
            }),
            Some(PpmError::PulsesOutOfOrder)
        );
        assert_eq!(
            bad(PpmSettings {
                full_speed: 0.0,
                ..ok
            }),
            Some(PpmError::FullSpeedNotPositive)
        );
        assert_eq!(
            bad(PpmSettings {
                full_scale_us: -1.0,
                ..ok
            }),
            Some(PpmError::FullScaleNotPositive)
        );
        assert_eq!(
            bad(PpmSettings {
                period_us: 0.0,
                ..ok
            }),
            Some(PpmError::PeriodNotPositive)
        );
        assert_eq!(
            bad(PpmSettings {
                period_us: 1_800.0,
                ..ok
            }),
            Some(PpmError::PulseLongerThanPeriod)
        );
    }

    #[test]
    fn any_speed_gives_a_pulse_within_the_limits() {
        let m = PpmMapping::new(PpmSettings {
            min_us: 1_100.0,
            max_us: 1_900.0,
            ..PpmSettings::default()
        })
        .unwrap();
        for v in [
            f32::MIN,
            -1e30,
            -1.3,
            -0.01,
            0.0,
            0.4,
            1.19,
            1e30,
            f32::MAX,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ] {
            let p = m.pulse_us(v);
            assert!((1_100.0..=1_900.0).contains(&p), "{v} -> {p}");
        }
        assert_eq!(m.pulse_us(5.0), 1_900.0);
        assert_eq!(m.pulse_us(-5.0), 1_100.0);
    }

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
        let r = m.with_reversed(true);
        assert_eq!(r.pulse_us(1.2), 1000.0);
        assert!((r.speed_for_pulse(1000.0) - 1.2).abs() < 1e-5);
    }
}
