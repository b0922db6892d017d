//! # row-core
//!
//! The row-following pipeline of the reference paper (Baquero Velasquez et al.,
//! *Multi-Sensor Fusion based Robust Row Following for Compact Agricultural Robots*),
//! written for microcontrollers: `#![no_std]`, no heap, no panics on any input.
//!
//! Data flow, one call per scan and one per motion sample:
//!
//! ```text
//! Scan ──► RowFinder ──► RowMeasurement ──► Estimator ──► RowEstimate
//!                                              ▲               │
//!                 gyro ω, wheel v ─────────────┘               ▼
//!                                    DriveCommand ◄── Controller ◄── Guidance
//! ```
//!
//! Frames and signs (docs/frames.md): robot frame x forward, y left, angles
//! counter-clockwise positive, radians. `d_left`/`d_right` are perpendicular
//! distances in metres from the LiDAR centre to the row lines; `heading` is the
//! angle from the row direction to the robot's x axis, positive when the nose
//! points toward the left row; ω positive turns left.
//!
//! Time is always passed in as an [`Instant`] (microseconds); nothing here reads a
//! clock.
//!
//! Every stage sits behind a trait ([`RowFinder`], [`Estimator`], [`Guidance`],
//! [`Controller`]) so that improved stages can be compared with the paper's. The
//! named pipelines of [`PipelineName`] `pl` and `pl-ekf` stay faithful to the paper;
//! `robust` is ours (a parallel-rows finder and a lane filter).
#![no_std]
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::indexing_slicing,
        clippy::panic
    )
)]

#[cfg(test)]
extern crate std;

pub mod acquire;
pub mod angle;
pub mod beam_table;
pub mod config_error;
pub mod estimator;
pub mod field;
pub mod follower;
pub mod guidance;
pub mod pid;
pub mod pilot;
pub mod pipeline;
pub mod row_finder;
pub mod rows;
pub mod scan;
pub mod sensor_stamp;
pub mod text;
pub mod time;

pub use beam_table::BeamTable;
pub use config_error::ConfigError;
pub use estimator::{
    AnyEstimator, Ekf, EkfConfig, Estimator, EstimatorError, LaneFilter, LaneFilterConfig,
    Passthrough, RowEstimate, RowState,
};
pub use field::{
    FieldConfig, FieldEvent, FieldFollower, FieldState, FieldStep, RowEndConfig, TurnPattern,
    TurnSide, TurnStep,
};
pub use follower::{
    DriveCommand, Follower, FollowerConfig, FollowerSettings, InputError, Report, Step,
};
pub use guidance::{Guidance, VectorFieldConfig, VectorFieldGuidance};
pub use pid::{Controller, Pid, PidConfig};
pub use pilot::{Pilot, PilotState, PilotStep};
pub use pipeline::{PipelineEntry, PipelineName, RobustConfig, UnknownPipeline};
pub use row_finder::{
    AnyRowFinder, ClearanceConfig, Corridor, HistogramRowFinder, ParallelFinderConfig,
    ParallelRowFinder, RowFinder, RowFinderConfig, RowMeasurement, SideFit, SideValidator,
    SideVerdict,
};
pub use scan::{BeamGeometry, Scan, ScanError, UST10LX_BEAMS};
pub use sensor_stamp::SensorStamp;
pub use time::Instant;
