//! The lane as the robot sees it: the state every estimator tracks
//! ([`RowState`]) and what a row finder measured in one scan
//! ([`RowMeasurement`], one [`SideFit`] per row with its [`SideVerdict`]).
//! Row finders produce these and estimators consume them; both modules
//! re-export them.

/// The state every estimator tracks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RowState {
    /// Distance to the left row, metres.
    pub d_left: f32,
    /// Distance to the right row, metres.
    pub d_right: f32,
    /// Heading relative to the rows, radians (nose toward the left row positive).
    pub heading: f32,
}

impl RowState {
    /// Centred in a lane `lane_width` metres wide and aligned with it.
    pub fn centred(lane_width: f32) -> Self {
        RowState {
            d_left: 0.5 * lane_width,
            d_right: 0.5 * lane_width,
            heading: 0.0,
        }
    }

    /// Cross-track error `0.5 (d_right - d_left)`, metres.
    pub fn cte(&self) -> f32 {
        0.5 * (self.d_right - self.d_left)
    }

    /// Lane width `d_left + d_right`, metres.
    pub fn lane_width(&self) -> f32 {
        self.d_left + self.d_right
    }

    /// True if every component is finite.
    pub fn is_finite(&self) -> bool {
        self.d_left.is_finite() && self.d_right.is_finite() && self.heading.is_finite()
    }
}

/// What the finder made of one side of the lane in one scan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SideFit {
    /// Points in the peak bins (0 when the side had none).
    pub points: u32,
    /// Extent of the fitted points along the rows, metres.
    pub length: f32,
    /// RMS residual of the line, metres (NaN when no line was fitted).
    pub residual_sd: f32,
    /// Perpendicular distance from the LiDAR to the fitted line, metres (NaN when
    /// no line was fitted).
    pub distance: f32,
    /// Heading the line implies, radians (NaN when no line was fitted).
    pub heading: f32,
    /// Whether the side was accepted, and if not why.
    pub verdict: SideVerdict,
}

impl SideFit {
    /// A side with nothing to fit.
    pub const NONE: SideFit = SideFit {
        points: 0,
        length: 0.0,
        residual_sd: f32::NAN,
        distance: f32::NAN,
        heading: f32::NAN,
        verdict: SideVerdict::TooFewPoints,
    };
}

/// The rows as one scan measured them, with the paper's hold rule applied: a side
/// that fails validation reports its last valid distance, and the heading is the
/// last valid one when neither side is valid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RowMeasurement {
    /// Distance to the left row, metres (positive).
    pub d_left: f32,
    /// Distance to the right row, metres (positive).
    pub d_right: f32,
    /// Heading relative to the rows, radians, positive with the nose toward the
    /// left row.
    pub heading: f32,
    /// The left distance comes from this scan.
    pub valid_left: bool,
    /// The right distance comes from this scan.
    pub valid_right: bool,
    /// The heading comes from this scan (at least one side is valid).
    pub valid_heading: bool,
    /// Details of the left fit.
    pub left: SideFit,
    /// Details of the right fit.
    pub right: SideFit,
}

impl RowMeasurement {
    /// The measured distances (metres) and heading (radians) as a state,
    /// whether or not each came from this scan.
    pub fn state(&self) -> RowState {
        RowState {
            d_left: self.d_left,
            d_right: self.d_right,
            heading: self.heading,
        }
    }

    /// Cross-track error `0.5 (d_right - d_left)`, metres, positive when the robot
    /// is left of the lane centre.
    pub fn cte(&self) -> f32 {
        0.5 * (self.d_right - self.d_left)
    }

    /// Lane width `d_left + d_right`, metres.
    pub fn lane_width(&self) -> f32 {
        self.d_left + self.d_right
    }
}

/// Why a side was accepted or rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum SideVerdict {
    /// The line is accepted.
    Valid,
    /// Too few points in the peak bins.
    TooFewPoints,
    /// The points span too short a length along the rows.
    TooShort,
    /// The points scatter too far from their line.
    TooSpread,
    /// The line lies on the wrong side of the LiDAR or outside the box.
    OutOfRange,
    /// The distance moved too far from its last valid value.
    Jumped,
    /// The line is tilted too far from the heading prior.
    Tilted,
    /// The row itself is hidden; its distance is the other row's plus the
    /// spacing between that row and its outer neighbour.
    FromNeighbour,
}
