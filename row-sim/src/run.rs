//! One closed-loop run: a generated field, the simulated devices, row-hal's
//! Navigator running the named pipeline unmodified, and the scoring.
//!
//! Physics advances in fixed 5 ms steps; the gyro samples at 100 Hz, the
//! odometry at 50 Hz, the LiDAR at its rate, each on its own clock. After every
//! step the navigator is polled, exactly as on the robot.
//!
//! After an intervention the simulated operator carries the robot on: it is
//! put down centred in the lane and aligned with the rows at the first place,
//! at least half a metre further along, where its footprint touches nothing
//! ([`scoring::reset_place`]), and the pipeline restarts there as at the
//! start. The carried stretch does not count as driven; if nothing is clear
//! before the lane end, the run ends as it would there.
//!
//! [`run_with`] is the same loop with [`RunHooks`] called as things happen
//! (scans, gyro and odometry samples, navigator ticks, the truth,
//! interventions), for a recorder; [`run_with_lidar`] runs it with another
//! LiDAR in place of the simulated one (a real client talking to an emulator
//! of the sensor, say), told where the sensor is at each capture time through
//! a [`LidarLink`]. [`run_tuned`] runs the `robust` pipeline with changes to
//! its configuration (a [`Tuning`]), for studies of what its parts do.

use serde::Serialize;

use rand::Rng;
use rand_distr::{Distribution, Normal};
use row_core::{
    DriveCommand, Follower, FollowerConfig, Instant, PipelineName, RobustConfig, Scan,
    UST10LX_BEAMS,
};
use row_hal::{ErrorType, Lidar, Navigator, NavigatorConfig, Tick};

use crate::field::{stream, Field};
use crate::field_file::{FieldFileError, FieldSpec};
use crate::imu::{SimGyro, GYRO_PERIOD_US};
use crate::lidar::{period_us, SensorPose, SimLidar};
use crate::odometry::{SimOdometry, ODOMETRY_PERIOD_US};
use crate::robot::{Robot, RobotParams, SimDrive};
use crate::scoring::{
    self, Accuracy, Cause, EstimateError, Interventions, Rmse, Trigger, Truth, STALL_SECONDS,
};
use rand_chacha::ChaCha8Rng;

/// Physics step, microseconds.
pub const PHYSICS_STEP_US: u64 = 5_000;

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
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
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
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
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
#[derive(Clone, Debug, PartialEq, Serialize)]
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
    /// Per-scan time series, when asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub trace: Option<Vec<TracePoint>>,
}

/// Headland turns of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct TurnCounts {
    /// Turns that ended with the follower in the right lane.
    pub done: u32,
    /// Turns that needed the operator (cause `turn`).
    pub failed: u32,
}

/// End-of-row overshoot per lane end, and the largest.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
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

/// Callbacks of [`run_with`] and [`run_with_lidar`], for recording a run.
/// Every method does nothing by default; stamps are simulated time, the
/// clock every sample of the run is stamped with. Within one 5 ms physics
/// step they come in this order: `on_yaw_rate`, `on_speed`, `on_truth` and
/// `on_scan` (at a LiDAR capture time), `on_tick`, `on_intervention`.
pub trait RunHooks {
    /// A scan as the LiDAR captured it, before the navigator sees it. (With
    /// [`run_with_lidar`]: as the substituted LiDAR delivered it, right after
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

/// Hooks that do nothing: [`run_with`]`(field, options, &mut NoHooks)` is
/// [`run_on`].
#[derive(Clone, Copy, Debug, Default)]
pub struct NoHooks;

impl RunHooks for NoHooks {}

/// Stands between the simulation and a substituted LiDAR in
/// [`run_with_lidar`].
///
/// At every LiDAR capture time (the sensor's rate, in simulated time) the
/// loop calls [`capture`](LidarLink::capture) with the LiDAR's true pose and
/// the simulated time; the link makes a scan from that pose reach `lidar`
/// (for a network LiDAR fed by an emulator of the sensor: hand the pose to the
/// emulator and wait, bounded, until the scan is in). The navigator then polls
/// `lidar` as usual in the same step; the scan it takes should be stamped
/// `now` (in simulated time) for the staleness rules to hold.
pub trait LidarLink<L> {
    /// A scan is due from `pose` at simulated time `now`.
    fn capture(&mut self, lidar: &mut L, pose: SensorPose, now: Instant);
    /// After an intervention the pipeline restarts: forget any scan not yet
    /// taken. Does nothing by default.
    fn clear(&mut self, _lidar: &mut L) {}
}

/// How the loop makes scans happen: the simulated UST-10LX, or a substituted
/// LiDAR through a [`LidarLink`].
trait LidarSide<L> {
    fn capture(
        &mut self,
        lidar: &mut L,
        field: &Field,
        pose: SensorPose,
        now: Instant,
        hooks: &mut dyn RunHooks,
    );
    /// After a poll: report a scan the navigator took, if not done already.
    fn delivered(&mut self, lidar: &mut L, hooks: &mut dyn RunHooks);
    fn clear(&mut self, lidar: &mut L);
}

struct Simulated;

impl LidarSide<SimLidar> for Simulated {
    fn capture(
        &mut self,
        lidar: &mut SimLidar,
        field: &Field,
        pose: SensorPose,
        now: Instant,
        hooks: &mut dyn RunHooks,
    ) {
        lidar.capture(field.scan_scene(), pose, now);
        hooks.on_scan(now, lidar.last_scan());
    }

    fn delivered(&mut self, _lidar: &mut SimLidar, _hooks: &mut dyn RunHooks) {}

    fn clear(&mut self, lidar: &mut SimLidar) {
        lidar.clear();
    }
}

/// A substituted LiDAR with a copy of the last scan it delivered, for
/// [`RunHooks::on_scan`].
struct Tapped<L> {
    inner: L,
    scan: Scan<UST10LX_BEAMS>,
    fresh: bool,
}

impl<L: ErrorType> ErrorType for Tapped<L> {
    type Error = L::Error;
}

impl<L: Lidar<UST10LX_BEAMS>> Lidar<UST10LX_BEAMS> for Tapped<L> {
    fn poll_scan(&mut self, scan: &mut Scan<UST10LX_BEAMS>) -> Result<bool, Self::Error> {
        let got = self.inner.poll_scan(scan)?;
        if got {
            self.scan.clone_from(scan);
            self.fresh = true;
        }
        Ok(got)
    }
}

struct Linked<'a, L>(&'a mut dyn LidarLink<L>);

impl<L: Lidar<UST10LX_BEAMS>> LidarSide<Tapped<L>> for Linked<'_, L> {
    fn capture(
        &mut self,
        lidar: &mut Tapped<L>,
        _field: &Field,
        pose: SensorPose,
        now: Instant,
        _hooks: &mut dyn RunHooks,
    ) {
        self.0.capture(&mut lidar.inner, pose, now);
    }

    fn delivered(&mut self, lidar: &mut Tapped<L>, hooks: &mut dyn RunHooks) {
        if lidar.fresh {
            lidar.fresh = false;
            hooks.on_scan(lidar.scan.stamp, &lidar.scan);
        }
    }

    fn clear(&mut self, lidar: &mut Tapped<L>) {
        self.0.clear(&mut lidar.inner);
        lidar.fresh = false;
    }
}

/// Robot parameters for a field: rough ground (the fields whose pitching
/// brings the ground into view) also knocks the heading about more.
pub(crate) fn robot_params(spec: &FieldSpec, rng: &mut impl Rng) -> RobotParams {
    let base = RobotParams::default();
    RobotParams {
        effective_track: base.effective_track * rng.random_range(0.92..1.08f32),
        yaw_disturbance_sd: base.yaw_disturbance_sd + 0.6 * spec.ground_hits_prob,
        slip_mean: base.slip_mean + 0.2 * spec.ground_hits_prob,
        ..base
    }
}

/// Changes made to the `robust` pipeline's configuration before each run's
/// follower is built: it is handed the defaults for the field's lane width
/// ([`RobustConfig::for_follower`]). Runs of other pipelines ignore it.
pub type Tuning<'a> = &'a (dyn Fn(&mut RobustConfig) + Sync);

/// The tuning that changes nothing.
pub(crate) fn untuned(_: &mut RobustConfig) {}

/// Runs `spec` with `options`.
pub fn run(spec: &FieldSpec, options: &RunOptions) -> Result<RunResult, SimError> {
    run_tuned(spec, options, &untuned)
}

/// [`run`] with `tune` applied to the `robust` pipeline's configuration
/// (see [`Tuning`]); a configuration it leaves invalid is
/// [`SimError::Config`], naming the field.
pub fn run_tuned(
    spec: &FieldSpec,
    options: &RunOptions,
    tune: Tuning<'_>,
) -> Result<RunResult, SimError> {
    spec.validate().map_err(SimError::Field)?;
    let field = Field::generate(spec, options.seed);
    run_with_tuned(&field, options, &mut NoHooks, tune)
}

/// Runs an already generated field (see [`Field::generate`]) with `options`.
pub fn run_on(field: &Field, options: &RunOptions) -> Result<RunResult, SimError> {
    run_with(field, options, &mut NoHooks)
}

/// [`run_on`], calling `hooks` as the run goes (see [`RunHooks`]). The
/// result is the same as `run_on`'s, whatever the hooks do.
pub fn run_with(
    field: &Field,
    options: &RunOptions,
    hooks: &mut dyn RunHooks,
) -> Result<RunResult, SimError> {
    run_with_tuned(field, options, hooks, &untuned)
}

/// [`run_with`] with `tune` applied to the `robust` pipeline's
/// configuration (see [`Tuning`]).
pub fn run_with_tuned(
    field: &Field,
    options: &RunOptions,
    hooks: &mut dyn RunHooks,
    tune: Tuning<'_>,
) -> Result<RunResult, SimError> {
    if field.spec.lanes > 1 {
        return crate::field_run::run_field_tuned(field, options, hooks, tune);
    }
    let wall = std::time::Instant::now();
    let setup = Setup::new(field, options, tune)?;
    let spec = &field.spec;
    let lidar = SimLidar::new(
        &spec.lidar,
        setup.rate,
        spec.ground_hits_prob,
        stream(options.seed, &spec.name, 3),
    );
    closed_loop(field, options, setup, wall, hooks, lidar, &mut Simulated)
}

/// [`run_with`] with `lidar` in place of the simulated UST-10LX: the same
/// field, physics, gyro, odometry, motors and scoring, but the navigator
/// polls `lidar`, and at each LiDAR capture time (`options.rate_hz` or the
/// field's rate, in simulated time) `link` is told the sensor's true pose so
/// that a scan from there reaches `lidar` (see [`LidarLink`]). On an
/// intervention `link.clear` is called where the simulated LiDAR would drop a
/// scan not yet taken. `hooks.on_scan` sees each scan the navigator takes.
pub fn run_with_lidar<L: Lidar<UST10LX_BEAMS>>(
    field: &Field,
    options: &RunOptions,
    hooks: &mut dyn RunHooks,
    lidar: L,
    link: &mut dyn LidarLink<L>,
) -> Result<RunResult, SimError> {
    let wall = std::time::Instant::now();
    let setup = Setup::new(field, options, &untuned)?;
    let lidar = Tapped {
        inner: lidar,
        scan: Scan::default(),
        fresh: false,
    };
    closed_loop(field, options, setup, wall, hooks, lidar, &mut Linked(link))
}

/// The simulated robot put down at the start of the first lane, the
/// Navigator that drives it with `pilot` on the simulated gyro, odometry and
/// motors, and the random stream of its physics (drawn in this order: robot
/// parameters, gyro bias, then each physics step).
pub(crate) struct Rig<L, P> {
    pub(crate) robot: Robot,
    pub(crate) nav: Navigator<L, SimGyro, SimOdometry, SimDrive, UST10LX_BEAMS, P>,
    pub(crate) physics_rng: ChaCha8Rng,
}

impl<L: Lidar<UST10LX_BEAMS>, P: row_core::Pilot<UST10LX_BEAMS>> Rig<L, P> {
    pub(crate) fn at_start(field: &Field, seed: u64, rate: f32, pilot: P, lidar: L) -> Self {
        let spec = &field.spec;
        let name = &spec.name;
        let mut physics_rng = stream(seed, name, 2);
        let params = robot_params(spec, &mut physics_rng);
        // Put down as after an intervention: centred between the rows there
        // (not on the nominal centreline: a plot's rows may sit to one side).
        let start = scoring::centred_at(&field.layout, 0.0);
        let (robot, drive) = Robot::new(params, start.x, start.y, start.yaw);
        let bias = Normal::new(0.0f32, 0.003).map_or(0.0, |n| n.sample(&mut physics_rng));
        let gyro = SimGyro::new(bias, 0.01, stream(seed, name, 4));
        let nav = Navigator::new(
            pilot,
            lidar,
            gyro,
            SimOdometry::default(),
            drive,
            NavigatorConfig::for_scan_rate(rate),
        );
        Rig {
            robot,
            nav,
            physics_rng,
        }
    }
}

/// What a run needs besides its LiDAR: checked options and the pipeline.
pub(crate) struct Setup {
    pub(crate) rate: f32,
    pub(crate) speed: f32,
    pub(crate) follower: Follower<UST10LX_BEAMS>,
}

impl Setup {
    pub(crate) fn new(
        field: &Field,
        options: &RunOptions,
        tune: Tuning<'_>,
    ) -> Result<Setup, SimError> {
        let spec = &field.spec;
        let rate = options.rate_hz.unwrap_or(spec.lidar.rate);
        if !(rate.is_finite() && rate > 0.0 && rate <= 200.0) {
            return Err(SimError::Option(format!(
                "the LiDAR rate must be greater than 0 and at most 200 Hz, not {rate}"
            )));
        }
        let speed = options.speed_mps.unwrap_or(spec.robot.speed);
        if !(speed.is_finite() && speed > 0.0 && speed <= 1.2) {
            return Err(SimError::Option(format!(
                "the speed must be greater than 0 and at most 1.2 m/s, not {speed}"
            )));
        }
        let mut config = FollowerConfig::for_lane_width(spec.lane_width);
        config.speed = speed;
        let follower = match options.pipeline {
            PipelineName::Robust => {
                let mut robust = RobustConfig::for_follower(&config);
                tune(&mut robust);
                Follower::<UST10LX_BEAMS>::robust(&config, &robust)
            }
            pipeline => Follower::<UST10LX_BEAMS>::for_pipeline(pipeline, &config),
        }
        .map_err(SimError::Config)?;
        Ok(Setup {
            rate,
            speed,
            follower,
        })
    }
}

/// The closed loop, on whichever LiDAR.
fn closed_loop<L: Lidar<UST10LX_BEAMS>>(
    field: &Field,
    options: &RunOptions,
    setup: Setup,
    wall: std::time::Instant,
    hooks: &mut dyn RunHooks,
    lidar: L,
    side: &mut dyn LidarSide<L>,
) -> Result<RunResult, SimError> {
    let spec = &field.spec;
    let Setup {
        rate,
        speed,
        follower,
    } = setup;
    let layout = &field.layout;
    let Rig {
        mut robot,
        mut nav,
        mut physics_rng,
    } = Rig::at_start(field, options.seed, rate, follower, lidar);
    let scan_period = period_us(rate);
    let mut last_command: Option<DriveCommand> = None;

    let mut interventions = Interventions::default();
    let mut events = Vec::new();
    let mut accuracy = Accuracy::default();
    let mut trace = options.record_trace.then(Vec::new);
    let mut scans = 0u64;

    let mut t_us: u64 = 0;
    let (mut next_gyro, mut next_odo, mut next_scan) = (0u64, 0u64, 0u64);
    let mut centre_s = -0.5 * crate::robot::LENGTH;
    let mut lidar_s = 0.0f32;
    let mut segment_start = 0.0f32;
    let mut distance = 0.0f64;
    let mut end_of_lane = 0;
    let mut last_scan_truth: Option<Truth> = None;
    let mut last_error: Option<EstimateError> = None;
    let mut progress_mark = (0u64, 0.0f32);
    // Generous: four times the time the lane takes at speed, plus a minute.
    let limit_us = ((4.0 * spec.length / speed + 60.0) * 1e6) as u64;
    let dt = PHYSICS_STEP_US as f32 * 1e-6;

    while t_us < limit_us {
        t_us += PHYSICS_STEP_US;
        let now = Instant::from_micros(t_us);
        let (wl, wr) = robot.step(dt, &mut physics_rng);
        nav.odometry_mut().advance(wl, wr);
        if t_us >= next_gyro {
            let sample = nav.gyro_mut().measure(now, robot.yaw_rate());
            hooks.on_yaw_rate(now, sample.value);
            next_gyro = t_us + GYRO_PERIOD_US;
        }
        if t_us >= next_odo {
            let sample = nav.odometry_mut().measure(now);
            hooks.on_speed(now, sample.value);
            next_odo = t_us + ODOMETRY_PERIOD_US;
        }
        let pose = robot.lidar_pose();
        let truth = Truth::at(layout, pose, lidar_s);
        lidar_s = truth.s;
        if t_us >= next_scan {
            hooks.on_truth(
                now,
                &TruthSample {
                    s: truth.s,
                    d_left: truth.d_left,
                    d_right: truth.d_right,
                    heading: truth.heading,
                    x: pose.x,
                    y: pose.y,
                    yaw: pose.yaw,
                },
            );
            side.capture(nav.lidar_mut(), field, pose, now, hooks);
            last_scan_truth = Some(truth);
            next_scan = t_us + scan_period;
        }
        let tick = nav.poll(now);
        side.delivered(nav.lidar_mut(), hooks);
        if tick.step.is_some() || last_command != Some(tick.command) {
            hooks.on_tick(now, &tick);
            last_command = Some(tick.command);
        }
        if let (Some(step), Some(truth)) = (tick.step, last_scan_truth) {
            scans += 1;
            let est = step.report.estimate.state;
            accuracy.add(est.d_left, est.d_right, est.heading, &truth);
            last_error = Some(EstimateError {
                cte: est.cte() - truth.cte(),
                heading: scoring::wrap(est.heading - truth.heading),
            });
            if let Some(tr) = trace.as_mut() {
                let m = &step.report.measurement;
                tr.push(TracePoint {
                    t: t_us as f64 * 1e-6,
                    s: truth.s,
                    x: pose.x,
                    y: pose.y,
                    yaw: pose.yaw,
                    cte_true: truth.cte(),
                    cte_measured: m.cte(),
                    cte_estimate: est.cte(),
                    heading_true: truth.heading,
                    heading_measured: m.heading,
                    heading_estimate: est.heading,
                    lane_width_true: truth.lane_width(),
                    lane_width_estimate: est.lane_width(),
                    valid_left: m.valid_left,
                    valid_right: m.valid_right,
                    yaw_rate_command: step.command.yaw_rate,
                    reference_heading: step.report.reference_heading,
                    corridor_insets: step
                        .report
                        .corridor
                        .map_or((f32::NAN, f32::NAN), |c| (c.left_inset, c.right_inset)),
                });
            }
        }
        if lidar_s >= spec.length {
            distance += f64::from((lidar_s - segment_start).max(0.0));
            end_of_lane = 1;
            break;
        }
        let (mut trig, s_body) = scoring::trigger(field, &robot, centre_s);
        centre_s = s_body;
        if lidar_s > progress_mark.1 + 0.1 {
            progress_mark = (t_us, lidar_s);
        } else if trig.is_none() && (t_us - progress_mark.0) as f32 * 1e-6 > STALL_SECONDS {
            trig = Some(Trigger::Stalled);
        }
        if let Some(trigger) = trig {
            let cause = scoring::cause(layout, lidar_s, lidar_s - segment_start, last_error);
            interventions.add(cause);
            // The operator carries the robot on past what it touched.
            let place = scoring::reset_place(field, lidar_s.max(segment_start));
            let event = InterventionEvent {
                time_s: t_us as f64 * 1e-6,
                s: lidar_s,
                x: robot.x,
                y: robot.y,
                trigger,
                cause,
                estimate_error: last_error,
                resumed_s: place.map(|p| p.s),
            };
            hooks.on_intervention(&event);
            events.push(event);
            distance += f64::from((lidar_s - segment_start).max(0.0));
            let Some(place) = place else {
                // Nothing clear before the lane end: the run is over.
                end_of_lane = 1;
                break;
            };
            let s_new = place.s;
            robot.place(place.x, place.y, place.yaw);
            centre_s = s_new - 0.5 * crate::robot::LENGTH;
            lidar_s = s_new;
            segment_start = s_new;
            progress_mark = (t_us, s_new);
            last_error = None;
            last_scan_truth = None;
            side.clear(nav.lidar_mut());
            nav.gyro_mut().clear();
            nav.odometry_mut().clear();
            let _ = nav.reset(now);
        }
    }
    let total = interventions.total;
    Ok(RunResult {
        scenario: spec.name.clone(),
        pipeline: options.pipeline.as_str().to_string(),
        seed: options.seed,
        rate_hz: rate,
        speed_mps: speed,
        distance_m: distance,
        interventions,
        end_of_lane,
        distance_per_intervention_m: (total > 0).then(|| distance / f64::from(total)),
        rmse: accuracy.rmse(),
        lane_width_within_5cm: accuracy.lane_width_within(),
        sim_seconds: t_us as f64 * 1e-6,
        wall_seconds: wall.elapsed().as_secs_f64(),
        scans,
        lanes_completed: end_of_lane,
        turns: TurnCounts::default(),
        turn_seconds: Vec::new(),
        end_of_row_overshoot_m: Overshoot::default(),
        row_ends_early: 0,
        events,
        trace,
    })
}
