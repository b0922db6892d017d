//! The operator's placement: where a person sets the robot down in a lane, at
//! the start and after each intervention, as an error from the place centred
//! between the rows and aligned with them (a field file's `[placement]`).
//!
//! Each placement draws a sideways offset of the LiDAR and a heading error
//! from normals of the configured spreads, clamped at two standard
//! deviations (nobody sets a robot down against a row), from the run's own
//! random stream, so a run is deterministic in its seed and the other
//! streams (field, physics, sensors) are the same with or without it. A
//! placement whose footprint touches a stalk or a fallen plant is drawn again
//! (a person would not put it there), up to [`MAX_DRAWS`] times; then the
//! robot is put down centred and aligned. With both spreads 0 nothing is
//! drawn at all.

use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::field::{stream, Field};
use crate::field_file::Placement;
use crate::geometry::OrientedBox;
use crate::robot::{Robot, LENGTH, WIDTH};

/// Draws per placement before the centred place is taken.
pub const MAX_DRAWS: u32 = 8;
/// Purpose number of the placement's random stream (see [`stream`]).
const STREAM: u64 = 5;

/// The operator placing the robot of one run.
#[derive(Clone, Debug)]
pub struct Operator {
    offset_sd: f32,
    heading_sd: f32,
    rng: ChaCha8Rng,
}

/// A body pose: centre (metres) and yaw (radians).
pub type BodyPose = (f32, f32, f32);

impl Operator {
    /// The operator of a run of `seed` in the field called `name`.
    pub fn new(placement: &Placement, seed: u64, name: &str) -> Self {
        let sd = |v: f32| if v.is_finite() && v > 0.0 { v } else { 0.0 };
        Operator {
            offset_sd: sd(placement.offset_sd),
            heading_sd: sd(placement.heading_sd_deg).to_radians(),
            rng: stream(seed, name, STREAM),
        }
    }

    /// Both spreads are 0: every placement is the centred one.
    pub fn is_exact(&self) -> bool {
        self.offset_sd == 0.0 && self.heading_sd == 0.0
    }

    /// One draw: sideways offset of the LiDAR (metres, left positive) and
    /// heading error (radians, nose toward the left row positive).
    pub fn draw(&mut self) -> (f32, f32) {
        let offset = clamped_normal(&mut self.rng, self.offset_sd);
        let heading = clamped_normal(&mut self.rng, self.heading_sd);
        (offset, heading)
    }

    /// The robot set down by hand where `centred` (the body centred between
    /// the rows and aligned with them) is meant: its LiDAR moved sideways and
    /// the body turned about the LiDAR by one draw, drawn again while the
    /// footprint would touch what the body can touch in `field`.
    pub fn place(&mut self, field: &Field, centred: BodyPose) -> BodyPose {
        if self.is_exact() {
            return centred;
        }
        let (cx, cy, yaw) = centred;
        let (c, s) = (yaw.cos(), yaw.sin());
        let (lx, ly) = (cx + 0.5 * LENGTH * c, cy + 0.5 * LENGTH * s);
        for _ in 0..MAX_DRAWS {
            let (offset, heading) = self.draw();
            let yaw2 = yaw + heading;
            let (x2, y2) = Robot::centre_for_lidar(lx - offset * s, ly + offset * c, yaw2);
            let body = OrientedBox {
                cx: x2,
                cy: y2,
                ux: yaw2.cos(),
                uy: yaw2.sin(),
                half_length: 0.5 * LENGTH,
                half_width: 0.5 * WIDTH,
            };
            if !field.body_scene().touches(&body) {
                return (x2, y2, yaw2);
            }
        }
        centred
    }
}

/// A normal draw of standard deviation `sd`, clamped at two of them (0 when
/// `sd` is 0).
fn clamped_normal(rng: &mut ChaCha8Rng, sd: f32) -> f32 {
    if sd <= 0.0 {
        return 0.0;
    }
    Normal::new(0.0f32, sd).map_or(0.0, |n| n.sample(rng).clamp(-2.0 * sd, 2.0 * sd))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field_file::FieldSpec;
    use crate::scoring::{centred_at, Truth};

    fn spread(values: &[f32]) -> (f32, f32, f32) {
        let n = values.len() as f32;
        let mean = values.iter().sum::<f32>() / n;
        let var = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f32>() / n;
        let max = values.iter().fold(0.0f32, |m, v| m.max(v.abs()));
        (mean, var.sqrt(), max)
    }

    /// The spread of many placements (one per seed) is the configured one:
    /// a normal clamped at 2 σ keeps 0.96 of its standard deviation (its
    /// variance is that of the normal within ±2 σ, 0.9545 − 4 φ(2) = 0.7386
    /// σ², plus the tails put at exactly 2 σ, 4 · 0.0455 = 0.182 σ²: 0.921
    /// σ²). The placements are measured by the simulator's own truth at the
    /// LiDAR.
    #[test]
    fn placements_spread_as_configured() {
        let placement = Placement {
            offset_sd: 0.05,
            heading_sd_deg: 5.0,
        };
        let spec = FieldSpec {
            name: "placement".into(),
            length: 20.0,
            lane_width_sd: 0.0,
            plant_jitter: 0.0,
            leaves_per_plant: 0.0,
            placement,
            ..FieldSpec::default()
        };
        let field = Field::generate(&spec, 1);
        let start = centred_at(&field.layout, 5.0);
        let (mut offsets, mut headings) = (Vec::new(), Vec::new());
        for seed in 0..2000 {
            let mut operator = Operator::new(&placement, seed, &spec.name);
            let (x, y, yaw) = operator.place(&field, (start.x, start.y, start.yaw));
            let (robot, _) = Robot::new(Default::default(), x, y, yaw);
            let truth = Truth::at(&field.layout, robot.lidar_pose(), 5.0);
            offsets.push(truth.cte());
            headings.push(truth.heading.to_degrees());
        }
        let kept = (0.921f32).sqrt();
        let (mean, sd, max) = spread(&offsets);
        assert!(mean.abs() < 0.004, "offset mean {mean}");
        assert!((sd - 0.05 * kept).abs() < 0.003, "offset sd {sd}");
        assert!(max <= 0.1 + 0.005 && max > 0.09, "offset max {max}");
        let (mean, sd, max) = spread(&headings);
        assert!(mean.abs() < 0.4, "heading mean {mean}");
        assert!((sd - 5.0 * kept).abs() < 0.3, "heading sd {sd}");
        assert!(max <= 10.0 + 1e-3 && max > 9.0, "heading max {max}");
    }

    #[test]
    fn deterministic_and_exact_when_off() {
        let spec = FieldSpec {
            name: "placement".into(),
            length: 20.0,
            ..FieldSpec::default()
        };
        let field = Field::generate(&spec, 1);
        let start = centred_at(&field.layout, 5.0);
        let pose = (start.x, start.y, start.yaw);
        let on = Placement {
            offset_sd: 0.05,
            heading_sd_deg: 5.0,
        };
        let a = Operator::new(&on, 7, "placement").place(&field, pose);
        let b = Operator::new(&on, 7, "placement").place(&field, pose);
        assert_eq!(a, b);
        assert_ne!(a, pose);
        let mut off = Operator::new(&Placement::default(), 7, "placement");
        assert!(off.is_exact());
        assert_eq!(off.place(&field, pose), pose);
    }
}
