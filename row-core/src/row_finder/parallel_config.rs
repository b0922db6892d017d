//! The parameters of the parallel-rows finder ([`ParallelRowFinder`]), with
//! their defaults and their checks.
//!
//! [`ParallelRowFinder`]: super::ParallelRowFinder

use super::clearance::ClearanceConfig;
use super::config::check_box;
use crate::config_error::{check, non_negative, positive, ConfigError};

/// Parameters of [`ParallelRowFinder`](super::ParallelRowFinder).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParallelFinderConfig {
    /// Nominal row spacing, metres: the search starts from a lane this wide.
    /// Default: the lane width it is made for.
    pub nominal_lane_width: f32,
    /// Near edge of the box ahead of the LiDAR, metres. Default 0.1.
    pub box_x_min: f32,
    /// Far edge of the box, metres. Default 2.2.
    pub box_x_max: f32,
    /// Largest lateral distance of a kept point, metres.
    /// Default: the lane width.
    pub box_half_width: f32,
    /// Half-width of the search gate around each predicted row, metres.
    /// Default 0.15.
    pub gate: f32,
    /// Widening of the gate per scan with no accepted row, metres.
    /// Default 0.005.
    pub gate_growth: f32,
    /// Widest gate, metres. Default 0.3.
    pub max_gate: f32,
    /// Final scale of Tukey's biweight, metres: residuals beyond it get no
    /// weight (a stalk's radius plus its placement scatter and range noise).
    /// Default 0.05.
    pub tukey_scale: f32,
    /// Reweighting iterations (at least 1). Default 4.
    pub iterations: u8,
    /// Ridge pulling each row's offset toward its prediction, as the weight
    /// of one point: `(σ_point / σ_offset)²` with σ_point ≈ 2 cm the scatter of
    /// a point about its row and σ_offset the prior's uncertainty
    /// (dimensionless; 0.05 ≈ 9 cm). Default 0.05.
    pub offset_prior: f32,
    /// Ridge pulling the slope toward the predicted heading, `(σ_point /
    /// σ_slope)²` (dimensionless; 2 ≈ 0.014 rad: the predicted heading, carried
    /// by the gyro, is better than one scan's lines). Default 2.0.
    pub slope_prior: f32,
    /// Fewest inlier points for a side to be accepted. Default 8.
    pub min_points: u32,
    /// Shortest accepted extent of a side's inliers along the rows, metres.
    /// Default 0.4.
    pub min_line_length: f32,
    /// Shortest accepted extent of a side whose other side is accepted,
    /// metres. Default 0.2.
    pub min_paired_length: f32,
    /// Largest accepted RMS residual of a side's inliers, metres. Default 0.05.
    pub max_residual_sd: f32,
    /// Largest curvature term `q` (`y'' / 2`), 1/m: a curve tighter than a
    /// radius of `1 / (2 q)` is clamped. Default 0.1.
    pub max_curvature_term: f32,
    /// Shortest stretch along the rows with no point on either row that is
    /// taken as an alley between plots, metres: the points before it belong to
    /// a plot the robot is leaving, and only those after it are fitted, so
    /// that a plot planted to one side is followed before it is reached.
    /// Default 0.3.
    pub alley_min: f32,
    /// Least extent of points beyond an alley for the cut to be made, metres.
    /// Default 0.5.
    pub alley_far_min: f32,
    /// Cut at alleys (default on): fit only the points past the last
    /// alley, start a new section for the estimator at a wide one, and keep
    /// the body inside the rows of the plot being left until its rear has
    /// passed them. Off, every gated point is fitted and sections are never
    /// told apart: for a field planted as one continuous plot, where a gap
    /// across both rows (plants missing on both sides at once) is no alley
    /// and should not reset what the estimator knows of the lane.
    pub alley_cut: bool,
    /// Shortest alley that starts a new section for the estimator, metres.
    /// Default 0.4.
    pub section_min_gap: f32,
    /// How long the plot being left bounds the lane after it was last seen
    /// ahead, seconds (about the time the rear of the body takes to pass its
    /// last stalks). Past an alley the body is kept inside the rows of the
    /// plot being left as well as the plot ahead, where the old rows stand
    /// inside the new lane; the bound starts only where both old rows are
    /// seen ending before the alley and both rows ahead are found (an alley
    /// crosses every row, while a gap in one plot's rows often leaves one
    /// row going on). Default 0.6.
    pub alley_hold: f32,
    /// Scans without any alley cut before another new section is believed.
    /// Default 40.
    pub section_quiet: u16,
    /// Obstacles inside the lane, for the corridor the guidance steers in.
    /// Default: `ClearanceConfig::default()`.
    pub clearance: ClearanceConfig,
    /// Largest extent of one object that counts fully, metres: beams in a
    /// row whose returns lie within `object_link` of each other are one
    /// object, and the points of an object wider than this (a leaf, not a
    /// stalk) are weighted by `object_size / extent`, so that a leaf counts
    /// about as much as one stalk however many beams it returns. Default 0.06.
    pub object_size: f32,
    /// Extent beyond which an object is no leaf (a wall of plants, a
    /// continuous row) and counts fully again, metres. Default 0.6.
    pub object_max: f32,
    /// Largest distance between the returns of neighbouring beams on one
    /// object, metres. Default 0.06.
    pub object_link: f32,
    /// Difference between the fitted and the predicted heading above which
    /// the rows are searched for again along the fitted heading, radians
    /// (infinite: never). Default 1° (0.01745 rad).
    pub refine_heading: f32,
    /// Mean stalk radius at scan height, metres: the rows are fitted through
    /// the stalks' near faces, and the distances are given to the planting
    /// lines, this much farther (0: to the faces). Default 0.012.
    pub stalk_radius: f32,
}

impl ParallelFinderConfig {
    /// Defaults for rows planted `lane_width` metres apart.
    pub fn for_lane_width(lane_width: f32) -> Self {
        ParallelFinderConfig {
            nominal_lane_width: lane_width,
            box_x_min: 0.1,
            box_x_max: 2.2,
            box_half_width: lane_width,
            gate: 0.15,
            gate_growth: 0.005,
            max_gate: 0.3,
            tukey_scale: 0.05,
            iterations: 4,
            offset_prior: 0.05,
            slope_prior: 2.0,
            min_points: 8,
            min_line_length: 0.4,
            min_paired_length: 0.2,
            max_residual_sd: 0.05,
            max_curvature_term: 0.1,
            alley_min: 0.3,
            alley_far_min: 0.5,
            alley_cut: true,
            section_min_gap: 0.4,
            alley_hold: 0.6,
            section_quiet: 40,
            clearance: ClearanceConfig::default(),
            object_size: 0.06,
            object_max: 0.6,
            object_link: 0.06,
            refine_heading: 1.0f32.to_radians(),
            stalk_radius: 0.012,
        }
    }

    /// Checks every value; names the first bad field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check(positive(self.nominal_lane_width), "nominal_lane_width")?;
        check_box(self.box_x_min, self.box_x_max, self.box_half_width)?;
        check(positive(self.gate), "gate")?;
        check(non_negative(self.gate_growth), "gate_growth")?;
        check(
            self.max_gate.is_finite() && self.max_gate >= self.gate,
            "max_gate",
        )?;
        check(positive(self.tukey_scale), "tukey_scale")?;
        check(self.iterations >= 1 && self.iterations <= 16, "iterations")?;
        check(positive(self.offset_prior), "offset_prior")?;
        check(positive(self.slope_prior), "slope_prior")?;
        check(self.min_points >= 2, "min_points")?;
        check(non_negative(self.min_line_length), "min_line_length")?;
        check(non_negative(self.min_paired_length), "min_paired_length")?;
        check(positive(self.max_residual_sd), "max_residual_sd")?;
        check(non_negative(self.max_curvature_term), "max_curvature_term")?;
        check(positive(self.alley_min), "alley_min")?;
        check(non_negative(self.alley_far_min), "alley_far_min")?;
        check(positive(self.section_min_gap), "section_min_gap")?;
        check(non_negative(self.alley_hold), "alley_hold")?;
        self.clearance.validate()?;
        check(positive(self.object_size), "object_size")?;
        check(positive(self.object_link), "object_link")?;
        check(positive(self.refine_heading), "refine_heading")?;
        check(
            self.object_max.is_finite() && self.object_max >= self.object_size,
            "object_max",
        )?;
        check(
            non_negative(self.stalk_radius) && self.stalk_radius < 0.5 * self.box_half_width,
            "stalk_radius",
        )?;
        Ok(())
    }
}

impl Default for ParallelFinderConfig {
    fn default() -> Self {
        Self::for_lane_width(0.75)
    }
}
