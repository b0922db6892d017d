//! What a run takes and gives: its options ([`RunOptions`]), its result
//! ([`RunResult`] with each [`InterventionEvent`]), why it could not be made
//! ([`SimError`]) and the hooks a recorder sees it through ([`RunHooks`]).
//! The lane runs of [`crate::run`] and the field runs of
//! [`crate::field_run`] share them.

use serde::{Deserialize, Serialize};

use row_core::{Instant, PipelineName, Scan, UST10LX_BEAMS};
use row_hal::Tick;

use crate::field_file::FieldFileError;
use crate::lidar::SensorPose;
use crate::scoring::{Cause, EstimateError, Interventions, Rmse, Trigger, Truth};

/// How to run a field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunOptions {
    /// The pipeline to run.
    pub pipeline: PipelineName,
    /// Seed of the field and of every noise source.
    pub seed: u64,
    /// LiDAR rate, Hz (default: the field's `lidar.rate`).
    pub rate_hz: Option<f32>,
    /// Commanded speed, m/s (default: the field's `robot.speed`).
    pub speed_mps: Option<f32>,
    /// Keep the per-scan time series.
    pub record_trace: bool,
}

impl RunOptions {
    /// `pipeline` with `seed`, the field's rate and speed, no trace.
    pub fn new(pipeline: PipelineName, seed: u64) -> Self {
        RunOptions {
            pipeline,
            seed,
            rate_hz: None,
            speed_mps: None,
            record_trace: false,
        }
    }
}

/// Why a run could not be made.
#[derive(Clone, Debug, PartialEq)]
pub enum SimError {
    /// The field spec is invalid.
    Field(FieldFileError),
    /// An option is out of range (names it).
    Option(String),
    /// The pipeline refused its configuration.
    Config(row_core::ConfigError),
}

impl core::fmt::Display for SimError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            SimError::Field(e) => write!(f, "{e}"),
            SimError::Option(m) => f.write_str(m),
            SimError::Config(e) => write!(f, "the pipeline refused its configuration: {e}"),
        }
    }
}

impl std::error::Error for SimError {}

/// One intervention.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize)]
pub struct InterventionEvent {
    /// Simulated time, seconds.
    pub time_s: f64,
    /// Distance of the LiDAR along the lane, metres.
    pub s: f32,
    /// World position of the body centre, metres.
    pub x: f32,
    /// See `x`.
    pub y: f32,
    /// What happened.
    pub trigger: Trigger,
    /// The paper's cause.
    pub cause: Cause,
    /// Error of the latest estimate then, if there was one.
    pub estimate_error: Option<EstimateError>,
    /// Distance of the LiDAR along the lane where the operator put the robot
    /// down again, metres: the first place at least 0.5 m on where the
    /// footprint, centred and aligned, touches nothing. `None` when there was
    /// none before the lane end, which ended the run.
    pub resumed_s: Option<f32>,
}

/// One scan's worth of the time series.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize)]
pub struct TracePoint {
    /// Simulated time, seconds.
    pub t: f64,
    /// Distance along the lane, metres.
    pub s: f32,
    /// LiDAR world x, metres.
    pub x: f32,
    /// LiDAR world y, metres.
    pub y: f32,
    /// Robot yaw, radians.
    pub yaw: f32,
    /// True cross-track error, metres.
    pub cte_true: f32,
    /// Measured (row finder) cross-track error, metres.
    pub cte_measured: f32,
    /// Estimated cross-track error, metres.
    pub cte_estimate: f32,
    /// True heading, radians.
    pub heading_true: f32,
    /// Measured heading, radians.
    pub heading_measured: f32,
    /// Estimated heading, radians.
    pub heading_estimate: f32,
    /// True lane width, metres.
    pub lane_width_true: f32,
    /// Estimated lane width, metres.
    pub lane_width_estimate: f32,
    /// The left side was valid in this scan.
    pub valid_left: bool,
    /// The right side was valid in this scan.
    pub valid_right: bool,
    /// Yaw rate commanded, rad/s.
    pub yaw_rate_command: f32,
    /// Heading the guidance asked for, radians.
    pub reference_heading: f32,
    /// The corridor's insets from the left and right rows, metres (NaN when
    /// the guidance steered on the rows). Not written to the trace's JSON.
    #[serde(skip)]
    pub corridor_insets: (f32, f32),
}

/// The result of one run (field names of the results JSON in docs/cli.md;
/// extra fields added).
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
pub struct RunResult {
    /// Scenario (field) name.
    pub scenario: String,
    /// Pipeline name.
    pub pipeline: String,
    /// Seed.
    pub seed: u64,
    /// LiDAR rate, Hz.
    pub rate_hz: f32,
    /// Commanded speed, m/s.
    pub speed_mps: f32,
    /// Distance driven autonomously along the lane, metres.
    pub distance_m: f64,
    /// Interventions by cause.
    pub interventions: Interventions,
    /// 1 if the robot reached the end of the lane.
    pub end_of_lane: u32,
    /// `distance_m / interventions.total`, `None` without interventions.
    pub distance_per_intervention_m: Option<f64>,
    /// Estimate errors against the truth, over all scans.
    pub rmse: Rmse,
    /// Fraction of lane-width estimates within 5 cm of the true lane width.
    pub lane_width_within_5cm: f64,
    /// Simulated time, seconds.
    pub sim_seconds: f64,
    /// Wall-clock time the run took, seconds (not serialised: it would make
    /// results differ between identical runs).
    #[serde(skip)]
    pub wall_seconds: f64,
    /// Scans processed.
    pub scans: u64,
    /// Lanes whose row end the robot reached on its own (equals
    /// `end_of_lane` in a single-lane run).
    pub lanes_completed: u32,
    /// Headland turns.
    pub turns: TurnCounts,
    /// Time each turn took, from the row end to the follower taking the new
    /// lane, seconds.
    pub turn_seconds: Vec<f64>,
    /// How far the LiDAR was past the last plant of a lane when the field
    /// layer found its end (in the last lane: where it stopped), metres;
    /// negative before it.
    pub end_of_row_overshoot_m: Overshoot,
    /// Row ends declared more than a metre before the last plant.
    pub row_ends_early: u32,
    /// Every intervention, in order.
    pub events: Vec<InterventionEvent>,
    /// Why a whole-field run stopped before the end of its last lane
    /// (absent when it did not).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stopped: Option<RunStop>,
    /// The Field Robot Event's scores of a run of the FRE suite (absent
    /// elsewhere).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fre: Option<crate::fre::FreScore>,
    /// Per-scan time series, when asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub trace: Option<Vec<TracePoint>>,
}

/// Why a whole-field run stopped before its last lane was driven.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RunStop {
    /// More interventions than
    /// [`MAX_FIELD_INTERVENTIONS_PER_LANE`](crate::field_run::MAX_FIELD_INTERVENTIONS_PER_LANE)
    /// per lane of the field.
    InterventionBound,
    /// The simulated time ran out (four times the field's lanes at speed,
    /// plus a minute per lane).
    TimeLimit,
}

/// Headland turns of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize)]
pub struct TurnCounts {
    /// Turns that ended with the follower in the right lane.
    pub done: u32,
    /// Turns that needed the operator (cause `turn`).
    pub failed: u32,
}

/// End-of-row overshoot per lane end, and the largest.
#[derive(Clone, Debug, Default, PartialEq, Deserialize, Serialize)]
pub struct Overshoot {
    /// Per lane end, in order, metres.
    pub lanes: Vec<f32>,
    /// The largest, metres (`None` without a lane end).
    pub max: Option<f32>,
}

impl Overshoot {
    /// Adds one lane end.
    pub fn add(&mut self, metres: f32) {
        self.lanes.push(metres);
        self.max = Some(self.max.map_or(metres, |m| m.max(metres)));
    }
}

/// The true state of the LiDAR at a scan (see [`RunHooks::on_truth`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TruthSample {
    /// Distance along the lane, metres.
    pub s: f32,
    /// Perpendicular distance to the left row line, metres.
    pub d_left: f32,
    /// Perpendicular distance to the right row line, metres.
    pub d_right: f32,
    /// Heading relative to the rows, radians (nose toward the left row
    /// positive).
    pub heading: f32,
    /// World x of the LiDAR, metres.
    pub x: f32,
    /// World y of the LiDAR, metres.
    pub y: f32,
    /// World yaw of the LiDAR (direction of beam 540), radians.
    pub yaw: f32,
}

impl TruthSample {
    /// The truth of the lane at a scan, with the LiDAR's pose in the world.
    pub fn new(truth: &Truth, pose: SensorPose) -> Self {
        TruthSample {
            s: truth.s,
            d_left: truth.d_left,
            d_right: truth.d_right,
            heading: truth.heading,
            x: pose.x,
            y: pose.y,
            yaw: pose.yaw,
        }
    }
}

/// Callbacks of [`run_with`](crate::run::run_with) and [`run_with_lidar`](crate::run::run_with_lidar), for recording a run.
/// Every method does nothing by default; stamps are simulated time, the
/// clock every sample of the run is stamped with. Within one 5 ms physics
/// step they come in this order: `on_yaw_rate`, `on_speed`, `on_truth` and
/// `on_scan` (at a LiDAR capture time), `on_tick`, `on_intervention`.
pub trait RunHooks {
    /// A scan as the LiDAR captured it, before the navigator sees it. (With
    /// [`run_with_lidar`](crate::run::run_with_lidar): as the substituted LiDAR delivered it, right after
    /// the navigator took it and before that poll's `on_tick`.)
    fn on_scan(&mut self, _stamp: Instant, _scan: &Scan<UST10LX_BEAMS>) {}
    /// A gyro sample as the navigator will read it (bias and noise
    /// included), rad/s, positive left.
    fn on_yaw_rate(&mut self, _stamp: Instant, _rad_s: f32) {}
    /// A wheel-odometry speed sample as the navigator will read it, m/s.
    fn on_speed(&mut self, _stamp: Instant, _m_s: f32) {}
    /// A navigator poll that processed a scan or changed the command.
    fn on_tick(&mut self, _stamp: Instant, _tick: &Tick) {}
    /// The truth at each LiDAR capture time.
    fn on_truth(&mut self, _stamp: Instant, _truth: &TruthSample) {}
    /// An intervention, as it is added to the result.
    fn on_intervention(&mut self, _event: &InterventionEvent) {}
}

/// Hooks that do nothing: [`run_with`](crate::run::run_with)`(field, options, &mut NoHooks)` is
/// [`run_on`](crate::run::run_on).
#[derive(Clone, Copy, Debug, Default)]
pub struct NoHooks;

impl RunHooks for NoHooks {}
