//! The validation step: decides per side whether this scan's line is believable.

use super::config::RowFinderConfig;
use super::line_fit::LineFit;
use crate::angle::wrap;
use crate::rows::SideVerdict;

/// The validation step for one side, with its memory (last valid distance and
/// the candidate being reacquired).
#[derive(Clone, Copy, Debug, Default)]
pub struct SideValidator {
    /// Last accepted distance, metres.
    last_valid: Option<f32>,
    /// Last rejected-but-plausible candidate `(distance m, heading rad)`.
    candidate: Option<(f32, f32)>,
    /// Consecutive scans with a consistent rejected candidate.
    rejections: u8,
}

impl SideValidator {
    /// The last accepted distance, metres.
    pub fn last_valid(&self) -> Option<f32> {
        self.last_valid
    }

    /// Judges `fit` for a side whose line must have an intercept of sign
    /// `side_sign` (+1 left, -1 right). `heading` is the heading the line implies
    /// and `heading_prior` the one the points were rotated by (radians).
    pub fn judge(
        &mut self,
        fit: &LineFit,
        side_sign: f32,
        heading: f32,
        heading_prior: f32,
        config: &RowFinderConfig,
    ) -> SideVerdict {
        let distance = fit.distance_to_origin();
        if fit.points < config.min_points {
            return SideVerdict::TooFewPoints;
        }
        if !(fit.length >= config.min_line_length) {
            return SideVerdict::TooShort;
        }
        if !(fit.residual_sd <= config.max_residual_sd) {
            return SideVerdict::TooSpread;
        }
        let right_side = fit.intercept * side_sign > 0.0;
        if !(right_side && distance > 0.0 && distance < config.box_half_width) {
            return SideVerdict::OutOfRange;
        }
        let tilted = libm::fabsf(wrap(heading - heading_prior)) > config.max_line_tilt;
        let jumped = self
            .last_valid
            .is_some_and(|last| libm::fabsf(distance - last) > config.max_distance_jump);
        if tilted || jumped {
            // A wrong last value must not lock the side out for ever: a new line
            // seen consistently for long enough is accepted.
            let consistent = self.candidate.is_some_and(|(d, h)| {
                libm::fabsf(distance - d) <= config.max_distance_jump
                    && libm::fabsf(wrap(heading - h)) <= config.max_line_tilt
            });
            self.rejections = if consistent {
                self.rejections.saturating_add(1)
            } else {
                1
            };
            self.candidate = Some((distance, heading));
            if self.rejections <= config.reacquire_after {
                return if tilted {
                    SideVerdict::Tilted
                } else {
                    SideVerdict::Jumped
                };
            }
        }
        self.last_valid = Some(distance);
        self.candidate = None;
        self.rejections = 0;
        SideVerdict::Valid
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(intercept: f32, points: u32, length: f32, residual_sd: f32) -> LineFit {
        LineFit {
            points,
            intercept,
            slope: 0.0,
            residual_sd,
            length,
        }
    }

    #[test]
    fn each_rule_rejects() {
        let c = RowFinderConfig::default();
        let mut t = SideValidator::default();
        assert_eq!(
            t.judge(&line(0.4, 3, 1.0, 0.01), 1.0, 0.0, 0.0, &c),
            SideVerdict::TooFewPoints
        );
        assert_eq!(
            t.judge(&line(0.4, 30, 0.1, 0.01), 1.0, 0.0, 0.0, &c),
            SideVerdict::TooShort
        );
        assert_eq!(
            t.judge(&line(0.4, 30, 1.0, 0.2), 1.0, 0.0, 0.0, &c),
            SideVerdict::TooSpread
        );
        assert_eq!(
            t.judge(&line(-0.4, 30, 1.0, 0.01), 1.0, 0.0, 0.0, &c),
            SideVerdict::OutOfRange
        );
        assert_eq!(
            t.judge(&line(0.4, 30, 1.0, 0.01), 1.0, 0.5, 0.0, &c),
            SideVerdict::Tilted
        );
        assert_eq!(t.last_valid(), None);
        assert_eq!(
            t.judge(&line(0.4, 30, 1.0, 0.01), 1.0, 0.0, 0.0, &c),
            SideVerdict::Valid
        );
        assert_eq!(t.last_valid(), Some(0.4));
        assert_eq!(
            t.judge(&line(0.6, 30, 1.0, 0.01), 1.0, 0.0, 0.0, &c),
            SideVerdict::Jumped
        );
        assert_eq!(t.last_valid(), Some(0.4));
    }

    #[test]
    fn a_consistent_new_line_is_reacquired() {
        let c = RowFinderConfig::default();
        let mut t = SideValidator {
            last_valid: Some(0.2),
            ..Default::default()
        };
        for _ in 0..c.reacquire_after {
            assert_eq!(
                t.judge(&line(0.5, 30, 1.0, 0.01), 1.0, 0.0, 0.0, &c),
                SideVerdict::Jumped
            );
        }
        assert_eq!(
            t.judge(&line(0.5, 30, 1.0, 0.01), 1.0, 0.0, 0.0, &c),
            SideVerdict::Valid
        );
        assert_eq!(t.last_valid(), Some(0.5));
    }

    #[test]
    fn inconsistent_candidates_restart_the_count() {
        let c = RowFinderConfig::default();
        let mut t = SideValidator {
            last_valid: Some(0.1),
            ..Default::default()
        };
        for i in 0..(3 * c.reacquire_after) {
            let d = if i % 2 == 0 { 0.4 } else { 0.65 };
            assert_ne!(
                t.judge(&line(d, 30, 1.0, 0.01), 1.0, 0.0, 0.0, &c),
                SideVerdict::Valid
            );
        }
    }
}
