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
    pub nominal_lane_width: f32,
    /// Near edge of the box ahead of the LiDAR, metres.
    pub box_x_min: f32,
    /// Far edge of the box, metres.
    pub box_x_max: f32,
    /// Largest lateral distance of a kept point, metres.
    pub box_half_width: f32,
    /// Half-width of the search gate around each predicted row, metres.
    pub gate: f32,
    /// Widening of the gate per scan with no accepted row, metres.
    pub gate_growth: f32,
    /// Widest gate, metres.
    pub max_gate: f32,
    /// Final scale of Tukey's biweight, metres: residuals beyond it get no
    /// weight (a stalk's radius plus its placement scatter and range noise).
    pub tukey_scale: f32,
    /// Reweighting iterations (at least 1).
    pub iterations: u8,
    /// Ridge pulling each row's offset toward its prediction, as the weight
    /// of one point: `(σ_point / σ_offset)²` with σ_point ≈ 2 cm the scatter of
    /// a point about its row and σ_offset the prior's uncertainty
    /// (dimensionless; 0.05 ≈ 9 cm).
    pub offset_prior: f32,
    /// Ridge pulling the slope toward the predicted heading, `(σ_point /
    /// σ_slope)²` (dimensionless; 2 ≈ 0.014 rad: the predicted heading, carried
    /// by the gyro, is better than one scan's lines).
    pub slope_prior: f32,
    /// Ridge pulling the curvature term toward the last one found,
    /// `(σ_point / σ_q)²` with σ_q in 1/m (dimensionless; 20 ≈ 0.0045 /m per
    /// scan, so the term follows a curve over a few dozen scans).
    pub curvature_prior: f32,
    /// Fewest inlier points for a side to be accepted.
    pub min_points: u32,
    /// Shortest accepted extent of a side's inliers along the rows, metres.
    pub min_line_length: f32,
    /// Shortest accepted extent of a side whose other side is accepted,
    /// metres.
    pub min_paired_length: f32,
    /// Largest accepted RMS residual of a side's inliers, metres.
    pub max_residual_sd: f32,
    /// Largest curvature term `q` (`y'' / 2`), 1/m: a curve tighter than a
    /// radius of `1 / (2 q)` is clamped.
    pub max_curvature_term: f32,
    /// Search around the predicted rows (off: around a centred lane of the
    /// nominal width, like a fixed box split). Off by default: measured on
    /// the tuning seeds 200-299, the paper suite had 72 interventions
    /// without it against 106 with it (fewest in clutter and at 10 and
    /// 5 Hz); each side's gate, the robust weights and the corridor keep
    /// the fit on its row.
    pub use_prior: bool,
    /// Measure the obstacles' reach into the lane (the corridor's insets and
    /// the lane width its bounds are checked against) from the estimator's
    /// rows, which the guidance narrows by the insets. Off, as shipped: from
    /// the faces the rows are searched at, the centred lane of nominal width
    /// (the same as the estimator's rows with `use_prior`). Measured on the
    /// tuning seeds 200-299 before `corridor_in_estimate_frame`, the paper
    /// suite had 109 interventions with it against 72 without (why was not
    /// traced; a likely reason is that a row's own scattered stalks then
    /// reach past the margin more often).
    pub corridor_from_estimate: bool,
    /// Hand the guidance the obstacles' reach from the estimator's rows,
    /// which it narrows: an obstacle keeps its place across the lane, so
    /// where the estimator's face stands inside the face the reach was
    /// measured from (a lane narrower than the nominal one, the robot off
    /// its middle) the inset shrinks by the difference, and the free width
    /// (`clearance.min_width`, the long-object rule) is judged between the
    /// estimator's faces. A face standing outside keeps the reach measured:
    /// moving away from an obstacle then lessens its measured reach, which
    /// keeps the robot from swerving far for a leaf. Off: the reach is
    /// applied to the estimator's rows as measured, and in a 0.55 m lane a
    /// reach measured 0.2 m in from the nominal lane's face puts the robot
    /// 10 cm off the middle, against the other row. Tuning seeds 200-399,
    /// the paper suite: 137 interventions without it, 111 with it (es1 41
    /// against 21, production 75 against 71); seeds 0-69, production 23
    /// against 20 and es1 16 against 9.
    pub corridor_in_estimate_frame: bool,
    /// Reweight robustly (off: one plain least-squares fit of the gated points).
    pub robust: bool,
    /// Fit the curvature term (off: straight parallel lines). Off by default:
    /// over a 2 m box the term is poorly defined by one scan and trades off
    /// against the heading; the lane filter learns the curvature from the
    /// heading and the gyro instead (measured better on the tuning seeds).
    pub fit_curvature: bool,
    /// Weight each point by its range (off: every beam counts the same).
    pub range_weighting: bool,
    /// Shortest stretch along the rows with no point on either row that is
    /// taken as an alley between plots, metres: the points before it belong to
    /// a plot the robot is leaving, and only those after it are fitted, so
    /// that a plot planted to one side is followed before it is reached.
    pub alley_min: f32,
    /// Least extent of points beyond an alley for the cut to be made, metres.
    pub alley_far_min: f32,
    /// Cut at alleys (off: every gated point is fitted).
    pub alley_cut: bool,
    /// Shortest alley that starts a new section for the estimator, metres.
    pub section_min_gap: f32,
    /// Past an alley, keep the body inside the rows of the plot being left
    /// as well as the plot ahead, where the old rows stand inside the new
    /// lane (off: only the plot ahead bounds the lane).
    pub alley_bound: bool,
    /// How long the plot being left bounds the lane after it was last seen
    /// ahead, seconds (about the time the rear of the body takes to pass its
    /// last stalks).
    pub alley_hold: f32,
    /// The plot being left starts to bound the lane only where both its
    /// rows are seen ending before the alley and both rows ahead are found:
    /// an alley crosses every row, while a gap in the rows of one plot
    /// (stalks missing or lying flat) often leaves one row going on (off:
    /// one row seen ending suffices).
    pub alley_both_rows: bool,
    /// With `alley_both_rows`, both old rows seen ending and one row ahead
    /// found suffice (leaves or a short stretch of the new plot in view
    /// often leave one row ahead unaccepted while the robot already steers
    /// for the row that is); only the old row on the side whose row ahead
    /// was accepted then bounds the lane. Off as shipped, both rows ahead
    /// must be found: on the tuning seeds 200-299, before
    /// `corridor_in_estimate_frame`, it took the paper suite from 72 to 64
    /// interventions, but with it the field layer ended two first lanes of
    /// `lane-b-field` 97 and 175 m early. The 175 m one was traced to beams
    /// seen through a porous row, which the row-end detector now takes for
    /// telling nothing; the switch was not measured again since.
    pub alley_one_ahead: bool,
    /// Scans without any alley cut before another new section is believed.
    pub section_quiet: u16,
    /// Search and fit along the estimator's curvature when it gives one
    /// (off: along the last fit's curvature term, or straight).
    pub use_curvature_prior: bool,
    /// Obstacles inside the lane, for the corridor the guidance steers in.
    pub clearance: ClearanceConfig,
    /// Largest extent of one object that counts fully, metres: beams in a
    /// row whose returns lie within `object_link` of each other are one
    /// object, and the points of an object wider than this (a leaf, not a
    /// stalk) are weighted by `object_size / extent`, so that a leaf counts
    /// about as much as one stalk however many beams it returns.
    pub object_size: f32,
    /// Extent beyond which an object is no leaf (a wall of plants, a
    /// continuous row) and counts fully again, metres.
    pub object_max: f32,
    /// Largest distance between the returns of neighbouring beams on one
    /// object, metres.
    pub object_link: f32,
    /// Weight points by the extent of their object (off: every point of a
    /// leaf counts like a point of a stalk).
    pub object_weighting: bool,
    /// Difference between the fitted and the predicted heading above which
    /// the rows are searched for again along the fitted heading, radians
    /// (infinite: never).
    pub refine_heading: f32,
    /// Mean stalk radius at scan height, metres: the rows are fitted through
    /// the stalks' near faces, and the distances are given to the planting
    /// lines, this much farther (0: to the faces).
    pub stalk_radius: f32,
    /// While the rows are being found (the first scans after a reset), place
    /// a row that is not seen from the spacing between the other row and
    /// that row's outer neighbour (off: the hidden row is the lane filter's,
    /// from the nominal width).
    pub infer_hidden_row: bool,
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
            curvature_prior: 20.0,
            min_points: 8,
            min_line_length: 0.4,
            min_paired_length: 0.2,
            max_residual_sd: 0.05,
            max_curvature_term: 0.1,
            use_prior: false,
            corridor_from_estimate: false,
            corridor_in_estimate_frame: true,
            robust: true,
            fit_curvature: false,
            range_weighting: true,
            alley_min: 0.3,
            alley_far_min: 0.5,
            alley_cut: true,
            section_min_gap: 0.4,
            alley_bound: true,
            alley_hold: 0.6,
            alley_both_rows: true,
            alley_one_ahead: false,
            section_quiet: 40,
            use_curvature_prior: true,
            clearance: ClearanceConfig::default(),
            object_size: 0.06,
            object_max: 0.6,
            object_link: 0.06,
            object_weighting: true,
            refine_heading: 1.0f32.to_radians(),
            stalk_radius: 0.012,
            infer_hidden_row: true,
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
        check(positive(self.curvature_prior), "curvature_prior")?;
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
