//! The Follower: row finder → estimator → guidance → controller, one call per
//! scan and one per motion sample.

use crate::acquire::{AcquireConfig, Acquired, Acquisition, LaneSearch};
use crate::config_error::{check, positive, ConfigError};
use crate::estimator::{EkfConfig, Estimator, EstimatorError, RowEstimate, RowState};
use crate::guidance::{Guidance, VectorFieldConfig};
use crate::pid::{Controller, PidConfig};
use crate::row_finder::{Corridor, RowFinder, RowFinderConfig, RowMeasurement};
use crate::scan::Scan;
use crate::time::Instant;

/// Everything a named pipeline needs, with the paper's values as defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct FollowerConfig {
    /// Forward speed commanded, m/s (paper: 0.7 m/s).
    pub speed: f32,
    /// Row finder parameters.
    pub finder: RowFinderConfig,
    /// EKF noise (used by `pl-ekf`; `pl` reports `r` as its covariance).
    pub ekf: EkfConfig,
    /// Vector-field guidance.
    pub guidance: VectorFieldConfig,
    /// Heading PID.
    pub pid: PidConfig,
    /// Longest single prediction step, seconds: a longer interval between motion
    /// samples is integrated in steps of at most this length (Euler stays
    /// accurate), and intervals beyond `max_motion_gap` are not integrated.
    pub max_prediction_step: f32,
    /// Longest interval over which held motion inputs are integrated, seconds.
    /// Past it the inputs are considered unknown (the navigator stops the robot
    /// long before).
    pub max_motion_gap: f32,
}

impl Default for FollowerConfig {
    fn default() -> Self {
        FollowerConfig {
            speed: 0.7,
            finder: RowFinderConfig::default(),
            ekf: EkfConfig::default(),
            guidance: VectorFieldConfig::default(),
            pid: PidConfig::default(),
            max_prediction_step: 0.025,
            max_motion_gap: 1.0,
        }
    }
}

impl FollowerConfig {
    /// Defaults for rows planted `lane_width` metres apart.
    pub fn for_lane_width(lane_width: f32) -> Self {
        FollowerConfig {
            finder: RowFinderConfig::for_lane_width(lane_width),
            ..Default::default()
        }
    }

    /// Checks every part; names the first bad field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check(
            self.speed.is_finite() && self.speed >= 0.0 && self.speed <= 5.0,
            "speed",
        )?;
        check(positive(self.max_prediction_step), "max_prediction_step")?;
        check(positive(self.max_motion_gap), "max_motion_gap")?;
        self.finder.validate()?;
        self.ekf.validate()?;
        self.guidance.validate()?;
        self.pid.validate()
    }
}

/// Why an input was refused. Nothing changed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum InputError {
    /// A speed or yaw rate is NaN or infinite.
    NonFinite,
    /// The scan is not newer than the previous one.
    StaleScan,
}

impl core::fmt::Display for InputError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            InputError::NonFinite => "motion sample is not finite",
            InputError::StaleScan => "scan is not newer than the previous one",
        })
    }
}

/// The follower's own settings, apart from its stages.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FollowerSettings {
    /// Forward speed commanded, m/s.
    pub speed: f32,
    /// State assumed at a start or reset.
    pub initial: RowState,
    /// Longest single prediction step, seconds.
    pub max_prediction_step: f32,
    /// Longest interval over which held motion inputs are integrated, seconds.
    pub max_motion_gap: f32,
    /// Largest yaw rate a curvature feed-forward may bring the command to,
    /// rad/s (the controller's own output limit).
    pub max_yaw_rate: f32,
    /// The search for the lane after each start or reset.
    pub acquire: AcquireConfig,
}

impl FollowerConfig {
    /// The settings part of this configuration.
    pub fn settings(&self) -> FollowerSettings {
        FollowerSettings {
            speed: self.speed,
            initial: RowState::centred(self.finder.nominal_lane_width),
            max_prediction_step: self.max_prediction_step,
            max_motion_gap: self.max_motion_gap,
            max_yaw_rate: self.pid.output_limit,
            acquire: AcquireConfig::default(),
        }
    }
}

/// What the robot should do: forward speed and yaw rate.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DriveCommand {
    /// Forward speed, m/s.
    pub speed: f32,
    /// Yaw rate, rad/s, positive turns left.
    pub yaw_rate: f32,
}

impl DriveCommand {
    /// Standing still.
    pub const STOP: DriveCommand = DriveCommand {
        speed: 0.0,
        yaw_rate: 0.0,
    };
}

/// What one scan gave, for logs and scoring.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Report {
    /// The scan's time stamp.
    pub stamp: Instant,
    /// The row finder's measurement.
    pub measurement: RowMeasurement,
    /// The estimate after the update.
    pub estimate: RowEstimate,
    /// Reference heading from the guidance, radians.
    pub reference_heading: f32,
    /// Set if the estimator refused this scan's update (its estimate is then the
    /// prediction alone).
    pub estimator_error: Option<EstimatorError>,
    /// The corridor the guidance steered for (insets from the rows, metres),
    /// if obstacles narrowed the lane.
    pub corridor: Option<Corridor>,
}

/// The result of one scan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    /// The command to send to the motors.
    pub command: DriveCommand,
    /// What led to it.
    pub report: Report,
}

/// `state` with its row distances shortened by the obstacles' reach into the
/// lane (metres): the distances to what the body must pass, not to the rows.
fn narrowed(state: RowState, corridor: Corridor) -> RowState {
    let d_left = state.d_left - corridor.left_inset;
    let d_right = state.d_right - corridor.right_inset;
    if !(d_left.is_finite() && d_right.is_finite()) {
        return state;
    }
    RowState {
        d_left,
        d_right,
        heading: state.heading,
    }
}

/// The row follower, generic over its four stages and the beam count `N`.
///
/// Motion samples (wheel speed, gyro) are held between arrivals and integrated
/// by the estimator up to each new sample or scan time. Time is always passed in.
#[derive(Clone, Debug)]
pub struct Follower<
    const N: usize = { crate::scan::UST10LX_BEAMS },
    F = crate::row_finder::AnyRowFinder<N>,
    E = crate::estimator::AnyEstimator,
    G = crate::guidance::VectorFieldGuidance,
    C = crate::pid::Pid,
> {
    finder: F,
    estimator: E,
    guidance: G,
    controller: C,
    speed: f32,
    initial: RowState,
    max_step: f32,
    max_gap: f32,
    max_yaw_rate: f32,
    search: LaneSearch,
    acquisition: Acquisition,
    held_speed: f32,
    held_yaw_rate: f32,
    predicted_to: Option<Instant>,
    last_scan: Option<Instant>,
}

impl<const N: usize, F, E, G, C> Follower<N, F, E, G, C>
where
    F: RowFinder<N>,
    E: Estimator,
    G: Guidance,
    C: Controller,
{
    /// A follower from its stages and settings.
    pub fn from_parts(
        finder: F,
        estimator: E,
        guidance: G,
        controller: C,
        settings: FollowerSettings,
    ) -> Self {
        let s = settings;
        let acquire = if s.acquire.validate().is_ok() {
            s.acquire
        } else {
            AcquireConfig::default()
        };
        let mut follower = Follower {
            finder,
            estimator,
            guidance,
            controller,
            speed: if s.speed.is_finite() { s.speed } else { 0.0 },
            initial: s.initial,
            max_step: if positive(s.max_prediction_step) {
                s.max_prediction_step
            } else {
                0.025
            },
            max_gap: if positive(s.max_motion_gap) {
                s.max_motion_gap
            } else {
                1.0
            },
            max_yaw_rate: if positive(s.max_yaw_rate) {
                s.max_yaw_rate
            } else {
                1.5
            },
            search: LaneSearch {
                nominal_width: s.initial.lane_width(),
                heading_range: acquire.heading_range,
            },
            acquisition: Acquisition::new(acquire),
            held_speed: 0.0,
            held_yaw_rate: 0.0,
            predicted_to: None,
            last_scan: None,
        };
        follower.reset();
        follower
    }

    /// Restarts as at power-on: centred, aligned, no memory (after an
    /// intervention), and searches for the lane again.
    pub fn reset(&mut self) {
        self.acquisition.reset();
        self.finder.reset();
        self.estimator.reset(self.initial);
        self.controller.reset();
        self.held_speed = 0.0;
        self.held_yaw_rate = 0.0;
        self.predicted_to = None;
        self.last_scan = None;
    }

    /// Restarts as [`reset`](Self::reset) does but without the search for
    /// the lane: for a robot steering into a lane under its own control (a
    /// headland turn's end), not put down in it, whose rows the pipeline's
    /// own finder takes up as the robot enters.
    pub fn reset_tracking(&mut self) {
        self.reset();
        self.acquisition.lock();
    }

    /// Integrates the held motion inputs up to `now`. Samples older than the last
    /// prediction only update the held inputs.
    fn advance(&mut self, now: Instant) {
        let Some(from) = self.predicted_to else {
            self.predicted_to = Some(now);
            return;
        };
        let Some(mut remaining) = now.seconds_since(from) else {
            return;
        };
        self.predicted_to = Some(now);
        if remaining > self.max_gap {
            return;
        }
        // remaining ≤ max_gap, so at most max_gap / max_step steps; the cap only
        // guards against a pathological (tiny) max_step.
        let mut steps = 0u32;
        while remaining > 0.0 && steps < 10_000 {
            let dt = remaining.min(self.max_step);
            // A refused prediction leaves the state as it was; the next scan's
            // update still corrects it.
            let _ = self
                .estimator
                .predict(self.held_speed, self.held_yaw_rate, dt);
            remaining -= dt;
            steps += 1;
        }
    }

    /// A wheel-odometry sample: forward speed in m/s at `now`.
    pub fn on_speed(&mut self, now: Instant, speed: f32) -> Result<(), InputError> {
        self.held_speed = self.motion_sample(now, speed)?;
        Ok(())
    }

    /// A gyro sample: yaw rate in rad/s (positive left) at `now`.
    pub fn on_yaw_rate(&mut self, now: Instant, yaw_rate: f32) -> Result<(), InputError> {
        self.held_yaw_rate = self.motion_sample(now, yaw_rate)?;
        Ok(())
    }

    /// A motion sample's `value` once the estimator has been carried up to
    /// `now` with the values held until then; a non-finite value is refused
    /// before anything moves.
    fn motion_sample(&mut self, now: Instant, value: f32) -> Result<f32, InputError> {
        if !value.is_finite() {
            return Err(InputError::NonFinite);
        }
        self.advance(now);
        Ok(value)
    }

    /// Processes one scan and returns the drive command. A scan not newer than
    /// the previous one is refused.
    pub fn on_scan(&mut self, scan: &Scan<N>) -> Result<Step, InputError> {
        let dt = match self.last_scan {
            Some(prev) => match scan.stamp.seconds_since(prev) {
                Some(dt) if dt > 0.0 => dt,
                _ => return Err(InputError::StaleScan),
            },
            None => 0.0,
        };
        self.last_scan = Some(scan.stamp);
        self.advance(scan.stamp);
        let mut prior = self.estimator.estimate().state;
        let acquiring = !self.acquisition.is_locked();
        if acquiring {
            // Until the lane is locked, each scan is searched for it from
            // scratch; a lane found twice running away from the estimate
            // restarts the estimator and the finder there.
            let found = self.search.find(scan);
            if let Acquired::Restart(lane) = self.acquisition.offer(found, &prior) {
                self.finder.reset();
                self.finder.search_around_estimate();
                self.estimator.reset(lane);
                prior = self.estimator.estimate().state;
            }
        }
        let curvature = self.estimator.curvature();
        if curvature != 0.0 {
            self.finder.predict_curvature(curvature);
        }
        let measurement = self.finder.find_with_prior(scan, &prior);
        if self.finder.new_section() {
            self.estimator.begin_section();
        }
        let estimator_error = self.estimator.update(&measurement).err();
        let estimate = self.estimator.estimate();
        if acquiring {
            self.acquisition.settle(&estimate.state);
        }
        // Obstacles inside the lane narrow it: the guidance then steers for
        // the middle of the free stretch instead of the middle of the rows.
        let corridor = self.finder.corridor();
        let guided = match corridor {
            Some(corridor) => narrowed(estimate.state, corridor),
            None => estimate.state,
        };
        let reference_heading = self.guidance.reference_heading(&guided);
        let yaw_rate = self
            .controller
            .update(reference_heading, estimate.state.heading, dt);
        let yaw_rate = if yaw_rate.is_finite() { yaw_rate } else { 0.0 };
        // An estimator that is unsure slows the robot (never faster than
        // commanded), and one that knows the rows' curvature has the turn they
        // need fed forward. Both hooks default to no change at all.
        let factor = self.estimator.speed_factor();
        let speed = if factor < 1.0 && factor > 0.0 {
            self.speed * factor
        } else {
            self.speed
        };
        let curvature = self.estimator.curvature();
        let feed_forward = speed * curvature;
        let yaw_rate = if curvature != 0.0 && feed_forward.is_finite() {
            (yaw_rate + feed_forward).clamp(-self.max_yaw_rate, self.max_yaw_rate)
        } else {
            yaw_rate
        };
        let command = DriveCommand { speed, yaw_rate };
        Ok(Step {
            command,
            report: Report {
                stamp: scan.stamp,
                measurement,
                estimate,
                reference_heading,
                estimator_error,
                corridor,
            },
        })
    }

    /// The current estimate.
    pub fn estimate(&self) -> RowEstimate {
        self.estimator.estimate()
    }

    /// Forward speed commanded, m/s.
    pub fn speed(&self) -> f32 {
        self.speed
    }

    /// The row finder.
    pub fn finder(&self) -> &F {
        &self.finder
    }

    /// The estimator.
    pub fn estimator(&self) -> &E {
        &self.estimator
    }

    /// This follower with `config` for its acquisition phase (restarted as
    /// after a reset).
    pub fn with_acquisition(mut self, config: AcquireConfig) -> Self {
        let config = if config.validate().is_ok() {
            config
        } else {
            AcquireConfig::default()
        };
        self.search.heading_range = config.heading_range;
        self.acquisition = Acquisition::new(config);
        self.reset();
        self
    }

    /// This follower starting (and restarting after each reset) from
    /// `initial` instead of the centred, aligned lane, if it is finite.
    pub fn with_start(mut self, initial: RowState) -> Self {
        if initial.is_finite() {
            self.initial = initial;
        }
        self.reset();
        self
    }

    /// The lane is locked: the search from scratch after the last start or
    /// reset is over.
    pub fn lane_locked(&self) -> bool {
        self.acquisition.is_locked()
    }
}
