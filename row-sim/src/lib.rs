//! # row-sim
//!
//! A closed-loop simulator of a compact robot following a corn row, faithful
//! enough that the reference paper's field findings reproduce in it (see
//! docs/architecture.md). A field file ([`FieldSpec`]) and a seed generate a [`Field`]: rows of
//! stalks with leaves, gaps, curves, weeds, lodged and fallen stalks. The
//! simulated UST-10LX ([`SimLidar`]), gyro ([`SimGyro`]), wheel odometry
//! ([`SimOdometry`]) and PWM motors ([`Robot`]) implement the row-hal traits,
//! and row-hal's `Navigator` runs a named row-core pipeline on them,
//! unmodified. [`run()`] scores one run the paper's way (interventions by
//! cause, distance per intervention); [`run_trial`] runs many on all cores;
//! [`paper_suite`] is the paper's set of scenarios.
//!
//! Everything is deterministic: the same spec, seed and options give the same
//! [`RunResult`], bit for bit.

pub mod acquisition;
pub mod field;
pub mod field_file;
pub mod field_run;
pub mod fre;
pub mod geometry;
pub mod imu;
pub mod layout;
pub mod leaf_scans;
pub mod lidar;
pub mod map_field;
pub mod odometry;
pub mod placement;
pub mod plant_map;
mod range_noise;
pub mod raycast;
mod rig;
pub mod robot;
pub mod run;
mod run_data;
pub mod scoring;
pub mod shard;
pub mod suite;
pub mod summary;
pub mod trial;

pub use field::{Field, FieldGeometry, Stalk};
pub use field_file::{
    Border, Curve, FieldFileError, FieldSpec, Gap, GapsEvery, Ground, LanesSide, LidarSpec,
    Placement, RobotSpec, Side, StartPose,
};
pub use field_run::{run_field, run_field_with};
pub use fre::{fre_suite, FreScore, FreTask, FRE_SCENARIOS};
pub use imu::SimGyro;
pub use lidar::{SensorPose, SimLidar};
pub use odometry::SimOdometry;
pub use plant_map::{Plant, PlantKind, PlantMap, PlantMapError};
pub use raycast::Scene;
pub use robot::{MotorChannel, Robot, RobotParams};
pub use row_core::PipelineName;
pub use run::{
    run, run_on, run_tuned, run_with, run_with_lidar, run_with_pilot, run_with_tuned,
    InterventionEvent, LidarLink, NoHooks, Overshoot, RunHooks, RunOptions, RunResult, RunStop,
    SimError, TracePoint, TruthSample, Tuning, TurnCounts,
};
pub use scoring::{Cause, Interventions, Rmse, Trigger};
pub use suite::{field_suite, paper_suite, scenario, SCENARIOS};
pub use summary::{format_table, summarize, Summary, SummaryRow};
pub use trial::{jobs, run_trial, run_trial_tuned, Job, Progress};
