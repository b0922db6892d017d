//! What every closed-loop run is built of: the checked options and the
//! pipeline ([`Setup`]), the simulated robot with the Navigator that drives
//! it ([`Rig`]), and one physics step of the robot, its gyro and its
//! odometry on the simulated clock ([`Rig::step`]).

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use row_core::{Follower, FollowerConfig, Instant, PipelineName, RobustConfig, UST10LX_BEAMS};
use row_hal::{Lidar, Navigator, NavigatorConfig};

use crate::field::{stream, Field};
use crate::field_file::FieldSpec;
use crate::imu::{SimGyro, GYRO_PERIOD_US};
use crate::lidar::SimLidar;
use crate::odometry::{SimOdometry, ODOMETRY_PERIOD_US};
use crate::placement::Operator;
use crate::robot::{Robot, RobotParams, SimDrive};
use crate::run_data::{RunHooks, RunOptions, SimError};

/// Physics step, microseconds.
pub const PHYSICS_STEP_US: u64 = 5_000;

/// The simulated time and when each sensor is next due, microseconds.
pub(crate) struct Clock {
    /// Simulated time since the run began, microseconds.
    pub(crate) t_us: u64,
    next_gyro: u64,
    next_odo: u64,
    next_scan: u64,
    scan_period: u64,
}

impl Clock {
    /// Time 0, every sensor due at once; the LiDAR every `scan_period`
    /// microseconds after.
    pub(crate) fn new(scan_period: u64) -> Self {
        Clock {
            t_us: 0,
            next_gyro: 0,
            next_odo: 0,
            next_scan: 0,
            scan_period,
        }
    }

    /// Whether the LiDAR captures at this step; if so, the next capture is
    /// scheduled.
    pub(crate) fn scan_due(&mut self) -> bool {
        let due = self.t_us >= self.next_scan;
        if due {
            self.next_scan = self.t_us + self.scan_period;
        }
        due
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
        ground: spec.ground,
        ..base
    }
}

/// Changes made to the `robust` pipeline's configuration before each run's
/// follower is built: it is handed the defaults for the field's lane width
/// ([`RobustConfig::for_follower`]). Runs of other pipelines ignore it.
pub type Tuning<'a> = &'a (dyn Fn(&mut RobustConfig) + Sync);

/// The tuning that changes nothing.
pub(crate) fn untuned(_: &mut RobustConfig) {}

/// The field's simulated UST-10LX at `rate` Hz, its noise from the run's
/// `seed` (the stream a run's LiDAR draws from).
pub(crate) fn field_lidar(spec: &FieldSpec, rate: f32, seed: u64) -> SimLidar {
    SimLidar::new(
        &spec.lidar,
        rate,
        spec.ground_hits_prob,
        stream(seed, &spec.name, 3),
    )
}

/// The simulated robot put down at the start of the first lane, the
/// Navigator that drives it with `pilot` on the simulated gyro, odometry and
/// motors, and the random stream of its physics (drawn in this order: robot
/// parameters, gyro bias, then each physics step).
pub(crate) struct Rig<L, P> {
    pub(crate) robot: Robot,
    pub(crate) nav: Navigator<L, SimGyro, SimOdometry, SimDrive, UST10LX_BEAMS, P>,
    pub(crate) physics_rng: ChaCha8Rng,
    /// The operator who put it down, and puts it down after each
    /// intervention.
    pub(crate) operator: Operator,
}

impl<L: Lidar<UST10LX_BEAMS>, P: row_core::Pilot<UST10LX_BEAMS>> Rig<L, P> {
    pub(crate) fn at_start(field: &Field, seed: u64, rate: f32, pilot: P, lidar: L) -> Self {
        let spec = &field.spec;
        let name = &spec.name;
        let mut physics_rng = stream(seed, name, 2);
        let params = robot_params(spec, &mut physics_rng);
        // Put down as after an intervention: centred between the rows there
        // (not on the nominal centreline: a plot's rows may sit to one side),
        // by the operator, as placed by hand.
        let start = field.start_place();
        let mut operator = Operator::new(&spec.placement, seed, name);
        let (x, y, yaw) = operator.place(field, (start.x, start.y, start.yaw));
        let (robot, drive) = Robot::new(params, x, y, yaw);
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
            operator,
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

/// One physics step: the clock advances by [`PHYSICS_STEP_US`], the robot
/// moves, the wheel encoders count, and the gyro and the odometry take the
/// samples that are due (shown to `hooks` as the navigator will read them).
/// Returns the new time.
pub(crate) fn physics_step<L: Lidar<UST10LX_BEAMS>, P: row_core::Pilot<UST10LX_BEAMS>>(
    robot: &mut Robot,
    nav: &mut Navigator<L, SimGyro, SimOdometry, SimDrive, UST10LX_BEAMS, P>,
    physics_rng: &mut ChaCha8Rng,
    clock: &mut Clock,
    hooks: &mut dyn RunHooks,
) -> Instant {
    let dt = PHYSICS_STEP_US as f32 * 1e-6;
    clock.t_us += PHYSICS_STEP_US;
    let t_us = clock.t_us;
    let now = Instant::from_micros(t_us);
    let (wl, wr) = robot.step(dt, physics_rng);
    nav.odometry_mut().advance(wl, wr);
    if t_us >= clock.next_gyro {
        let sample = nav.gyro_mut().measure(now, robot.yaw_rate());
        hooks.on_yaw_rate(now, sample.value);
        clock.next_gyro = t_us + GYRO_PERIOD_US;
    }
    if t_us >= clock.next_odo {
        let sample = nav.odometry_mut().measure(now);
        hooks.on_speed(now, sample.value);
        clock.next_odo = t_us + ODOMETRY_PERIOD_US;
    }
    now
}
