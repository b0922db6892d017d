//! Parameters of the histogram row finder.

use crate::config_error::{check, non_negative, positive, ConfigError};

/// Checks a row finder's box: `x_min` ≥ 0 m, `x_max` finite and beyond it,
/// a positive half-width (metres); names the first bad field.
pub(crate) fn check_box(x_min: f32, x_max: f32, half_width: f32) -> Result<(), ConfigError> {
    check(non_negative(x_min), "box_x_min")?;
    check(x_max.is_finite() && x_max > x_min, "box_x_max")?;
    check(positive(half_width), "box_half_width")
}

/// Most histogram bins per side (bounds the finder's memory).
pub const MAX_BINS: usize = 64;

/// Narrowest nominal row spacing accepted, metres.
pub const MIN_LANE_WIDTH: f32 = 0.2;

/// Widest nominal row spacing accepted, metres.
pub const MAX_LANE_WIDTH: f32 = 3.0;

/// Parameters of [`HistogramRowFinder`](super::HistogramRowFinder). Defaults are
/// the reference paper's where it gives them (box, bin width, nominal lane width)
/// and our choices, explained, where it does not.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct RowFinderConfig {
    /// Nominal row spacing, metres (paper: 0.75 m), 0.2 to 3 m. Used for the
    /// initial state and the plausibility limits. Config files call it
    /// `lane_width`.
    #[cfg_attr(feature = "serde", serde(rename = "lane_width"))]
    pub nominal_lane_width: f32,
    /// Near edge of the box ahead of the LiDAR, metres (paper: 0.1 m; points
    /// behind are ignored).
    pub box_x_min: f32,
    /// Far edge of the box, metres (paper: 1.9 m).
    pub box_x_max: f32,
    /// Half-width `Dy` of the box, metres: one nominal lane width, so that the
    /// lane's own rows are in and the neighbours' mostly out.
    pub box_half_width: f32,
    /// Width of a histogram bin of the lateral coordinate, metres (paper: 0.05 m).
    pub bin_width: f32,
    /// Bins either side of the peak whose points join the fit (paper: the peak
    /// and its neighbours, so 1).
    pub peak_neighbours: usize,
    /// Fewest points for a line. A 25 mm stalk at 1 m gives ~6 beams; 8 points
    /// need at least two stalks.
    pub min_points: u32,
    /// Shortest accepted line along the rows, metres: 0.3 m spans ≥3 plants at the
    /// paper's 0.1 m spacing, so a single leaf or stalk cannot pass as a row.
    pub min_line_length: f32,
    /// Largest accepted RMS residual, metres: stalks are 18–30 mm wide and placed
    /// within a few cm; a spread above 6 cm means the points are not one row.
    pub max_residual_sd: f32,
    /// Largest accepted change of a side's distance from its last valid value
    /// between scans, metres. At 0.7 m/s and 40 Hz the robot moves 17.5 mm a scan.
    pub max_distance_jump: f32,
    /// Largest accepted angle of a fitted line from the rotated x axis (i.e. from
    /// the heading prior), radians, above 0 and at most π/2. Rows are straight
    /// over the box; a line tilted more than this is leaves or clutter.
    pub max_line_tilt: f32,
    /// Residual-gated refits of each line (0 = the plain least-squares fit).
    pub trim_passes: u8,
    /// Gate of a refit in standard deviations of the previous fit's residual.
    pub trim_sigmas: f32,
    /// Smallest gate, metres (stalk radius plus placement and range noise).
    pub trim_floor: f32,
    /// Consecutive scans a side may be rejected for a jump or tilt before the
    /// finder accepts the new line anyway (so a wrong last value cannot lock the
    /// side out for ever). 10 scans = 0.25 s at 40 Hz.
    pub reacquire_after: u8,
}

impl Default for RowFinderConfig {
    fn default() -> Self {
        Self::for_lane_width(0.75)
    }
}

impl RowFinderConfig {
    /// Defaults for rows planted `lane_width` metres apart: the nominal width and
    /// the box half-width follow it.
    pub fn for_lane_width(lane_width: f32) -> Self {
        RowFinderConfig {
            nominal_lane_width: lane_width,
            box_x_min: 0.1,
            box_x_max: 1.9,
            box_half_width: lane_width,
            bin_width: 0.05,
            peak_neighbours: 1,
            min_points: 8,
            min_line_length: 0.3,
            max_residual_sd: 0.06,
            max_distance_jump: 0.15,
            max_line_tilt: 20.0 * core::f32::consts::PI / 180.0,
            trim_passes: 2,
            trim_sigmas: 2.5,
            trim_floor: 0.03,
            reacquire_after: 10,
        }
    }

    /// Histogram bins per side for this configuration.
    pub fn bins(&self) -> usize {
        let bins = libm::ceilf(self.box_half_width / self.bin_width);
        // `as` saturates; non-finite or negative values become 0 and are refused by
        // `validate`.
        bins as usize
    }

    /// Checks that every value is finite and in range; names the first field
    /// that is not.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check(
            (MIN_LANE_WIDTH..=MAX_LANE_WIDTH).contains(&self.nominal_lane_width),
            "nominal_lane_width",
        )?;
        check_box(self.box_x_min, self.box_x_max, self.box_half_width)?;
        check(positive(self.bin_width), "bin_width")?;
        check(self.bins() > 0 && self.bins() <= MAX_BINS, "bin_width")?;
        check(self.peak_neighbours < MAX_BINS, "peak_neighbours")?;
        check(self.min_points >= 2, "min_points")?;
        check(non_negative(self.min_line_length), "min_line_length")?;
        check(positive(self.max_residual_sd), "max_residual_sd")?;
        check(positive(self.max_distance_jump), "max_distance_jump")?;
        check(
            positive(self.max_line_tilt) && self.max_line_tilt <= core::f32::consts::FRAC_PI_2,
            "max_line_tilt",
        )?;
        check(self.trim_passes <= 8, "trim_passes")?;
        check(positive(self.trim_sigmas), "trim_sigmas")?;
        check(positive(self.trim_floor), "trim_floor")?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_follow_the_lane_width() {
        let c = RowFinderConfig::default();
        assert_eq!(c.validate(), Ok(()));
        assert_eq!(c.bins(), 15);
        let wide = RowFinderConfig::for_lane_width(1.0);
        assert_eq!(wide.box_half_width, 1.0);
        assert_eq!(wide.bins(), 20);
    }

    #[test]
    fn bad_values_are_named() {
        let c = RowFinderConfig {
            bin_width: 0.001,
            ..Default::default()
        };
        assert_eq!(c.validate(), Err(ConfigError { field: "bin_width" }));
        let c = RowFinderConfig {
            box_x_max: 0.05,
            ..Default::default()
        };
        assert_eq!(c.validate(), Err(ConfigError { field: "box_x_max" }));
        let c = RowFinderConfig {
            nominal_lane_width: f32::NAN,
            ..Default::default()
        };
        assert_eq!(
            c.validate(),
            Err(ConfigError {
                field: "nominal_lane_width"
            })
        );
    }
}
