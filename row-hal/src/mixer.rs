//! Skid-steer mixing: `(v, ω)` to left/right wheel speeds.

use row_core::DriveCommand;

/// Left and right wheel ground speeds, m/s, forward positive.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WheelSpeeds {
    /// Left side, m/s.
    pub left: f32,
    /// Right side, m/s.
    pub right: f32,
}

/// Turns a drive command into wheel speeds for a skid-steer robot.
///
/// On soil a skid steer turns as if its track were wider than it is (the
/// wheels scrub sideways); `effective_track_width` includes that factor
/// (commercial robots use 1.1–1.9 × the geometric track).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SkidSteerMixer {
    /// Effective track width, metres.
    pub effective_track_width: f32,
    /// Fastest wheel speed the motors reach, m/s. Commands beyond it are scaled
    /// down as a whole, keeping the turn's curvature.
    pub max_wheel_speed: f32,
}

impl Default for SkidSteerMixer {
    /// A TerraSentia-class robot: 0.27 m between wheel centres × 1.5 for
    /// scrubbing on soil ≈ 0.40 m; hub motors reach ~1.2 m/s.
    fn default() -> Self {
        SkidSteerMixer {
            effective_track_width: 0.40,
            max_wheel_speed: 1.2,
        }
    }
}

impl SkidSteerMixer {
    /// Wheel speeds for `command`. Non-finite commands give standstill.
    pub fn mix(&self, command: DriveCommand) -> WheelSpeeds {
        let (v, w) = (command.speed, command.yaw_rate);
        if !(v.is_finite() && w.is_finite()) {
            return WheelSpeeds::default();
        }
        let half = 0.5 * w * self.effective_track_width;
        let (left, right) = (v - half, v + half);
        let largest = libm::fabsf(left).max(libm::fabsf(right));
        let limit = self.max_wheel_speed;
        if largest > limit && limit > 0.0 {
            let k = limit / largest;
            WheelSpeeds {
                left: left * k,
                right: right * k,
            }
        } else if limit > 0.0 {
            WheelSpeeds { left, right }
        } else {
            WheelSpeeds::default()
        }
    }

    /// The drive command that `wheels` produce (the inverse of [`mix`](Self::mix)
    /// within the limits).
    pub fn unmix(&self, wheels: WheelSpeeds) -> DriveCommand {
        let w = if self.effective_track_width > 0.0 {
            (wheels.right - wheels.left) / self.effective_track_width
        } else {
            0.0
        };
        DriveCommand {
            speed: 0.5 * (wheels.left + wheels.right),
            yaw_rate: w,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn turning_left_speeds_up_the_right_wheels() {
        let m = SkidSteerMixer::default();
        let w = m.mix(DriveCommand {
            speed: 0.7,
            yaw_rate: 1.0,
        });
        assert!(
            (w.left - 0.5).abs() < 1e-6 && (w.right - 0.9).abs() < 1e-6,
            "{w:?}"
        );
    }

    #[test]
    fn saturation_keeps_curvature() {
        let m = SkidSteerMixer::default();
        let cmd = DriveCommand {
            speed: 1.0,
            yaw_rate: 2.0,
        };
        let w = m.mix(cmd);
        assert!((w.right - 1.2).abs() < 1e-6);
        let back = m.unmix(w);
        assert!((back.yaw_rate / back.speed - 2.0).abs() < 1e-4);
    }

    #[test]
    fn non_finite_is_standstill() {
        let m = SkidSteerMixer::default();
        assert_eq!(
            m.mix(DriveCommand {
                speed: f32::NAN,
                yaw_rate: 0.0
            }),
            WheelSpeeds::default()
        );
    }

    proptest! {
        #[test]
        fn within_limits_and_invertible(v in -1.0f32..1.0, w in -3.0f32..3.0) {
            let m = SkidSteerMixer::default();
            let s = m.mix(DriveCommand { speed: v, yaw_rate: w });
            prop_assert!(s.left.abs() <= 1.2 + 1e-5 && s.right.abs() <= 1.2 + 1e-5);
            let back = m.unmix(s);
            if (v.abs() + 0.2 * w.abs()) < 1.19 {
                prop_assert!((back.speed - v).abs() < 1e-4 && (back.yaw_rate - w).abs() < 1e-3);
            }
        }
    }
}
