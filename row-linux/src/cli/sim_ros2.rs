//! `row-follow sim --ros2`: the simulator as a ROS 2 world. The simulated
//! robot's sensors go out on ROS 2 topics and its drive command comes back
//! on `/cmd_vel`; the field, physics, Navigator and scoring are those of
//! every `sim` run.
//!
//! The run is in lockstep with the controller: at each scan the world
//! publishes `/clock` and the scan and waits (at most `--ros2-wait`) for the
//! next `/cmd_vel` (with `--cmd-vel-stamped`, the one stamped with the scan's
//! time), so simulated time only moves on once the controller has answered,
//! however fast or slow it is. A controller that publishes
//! `/row_follow/estimate` (as `row-follow ros2` does) has its estimate scored
//! for accuracy; after an intervention the world calls its
//! `/row_follow/reset` service if it has one, as the in-process pipeline
//! restarts.

use std::time::Duration;

use row_core::{
    DriveCommand, Instant, Pilot, PilotState, PilotStep, Report, RowEstimate, RowMeasurement,
    RowState, Scan, SideFit, Step, UST10LX_BEAMS,
};
use row_ros2::world::World;
use row_sim::{run_with_pilot, Field, NoHooks};

use super::output::note;
use super::sim::{check_rate_and_speed, run_options, write_outputs, SimArgs};
use super::{field_arg, CliError};

/// Longest wait for a controller to appear.
const DISCOVERY: Duration = Duration::from_secs(30);

/// Longest wait for an estimate once a controller has sent one.
const ESTIMATE_WAIT: Duration = Duration::from_millis(50);

/// Scans over which a controller's estimate is waited for before it is
/// taken to publish none.
const PROBE_SCANS: u32 = 40;

/// A pilot that is a ROS 2 controller somewhere else.
struct RemotePilot {
    world: World,
    wait: Duration,
    period_s: f32,
    /// Dead-reckoned pose for /odom (x, y in m, yaw in rad) and the last
    /// yaw rate, rad/s.
    pose: (f64, f64, f64),
    yaw_rate: f32,
    last_odom: Option<Instant>,
    estimates_seen: bool,
    /// Scans that came without an estimate.
    scans_unanswered: u32,
    /// Scans the controller did not answer in time (shared with the run).
    missed: std::rc::Rc<std::cell::Cell<u64>>,
}

impl RemotePilot {
    fn step_of(&mut self, scan: &Scan<UST10LX_BEAMS>, command: DriveCommand) -> Step {
        // The estimate may arrive just after the command: it is waited for
        // while the controller is known to publish one, and over the first
        // scans, to find out whether it does (one that never does then costs
        // no more wait).
        let wait = if self.estimates_seen || self.scans_unanswered < PROBE_SCANS {
            ESTIMATE_WAIT
        } else {
            Duration::ZERO
        };
        let e = self.world.wait_estimate(scan.stamp, wait);
        if e.is_some() {
            self.estimates_seen = true;
        } else {
            self.scans_unanswered = self.scans_unanswered.saturating_add(1);
        }
        // A controller that reports nothing is trusted to see the rows (its
        // accuracy is then not scored: NaN estimates).
        let (state, valid_left, valid_right, reference_heading) = match &e {
            Some(e) => (
                RowState {
                    d_left: e.d_left,
                    d_right: e.d_right,
                    heading: e.heading,
                },
                e.valid_left,
                e.valid_right,
                e.reference_heading,
            ),
            None => (
                RowState {
                    d_left: f32::NAN,
                    d_right: f32::NAN,
                    heading: f32::NAN,
                },
                true,
                true,
                f32::NAN,
            ),
        };
        Step {
            command,
            report: Report {
                stamp: scan.stamp,
                measurement: RowMeasurement {
                    d_left: state.d_left,
                    d_right: state.d_right,
                    heading: state.heading,
                    valid_left,
                    valid_right,
                    valid_heading: valid_left || valid_right,
                    left: SideFit::NONE,
                    right: SideFit::NONE,
                },
                estimate: RowEstimate {
                    state,
                    covariance: [[0.0; 3]; 3],
                },
                reference_heading,
                estimator_error: None,
                corridor: None,
            },
        }
    }
}

impl Pilot<UST10LX_BEAMS> for RemotePilot {
    fn on_speed(
        &mut self,
        now: Instant,
        speed: f32,
    ) -> Result<Option<DriveCommand>, row_core::InputError> {
        if let Some(dt) = self.last_odom.and_then(|t| now.seconds_since(t)) {
            let (x, y, yaw) = &mut self.pose;
            *yaw += f64::from(self.yaw_rate * dt);
            *x += f64::from(speed * dt) * yaw.cos();
            *y += f64::from(speed * dt) * yaw.sin();
        }
        self.last_odom = Some(now);
        self.world.publish_clock(now);
        self.world.publish_odom(now, speed, self.pose);
        Ok(None)
    }

    fn on_yaw_rate(
        &mut self,
        now: Instant,
        yaw_rate: f32,
    ) -> Result<Option<DriveCommand>, row_core::InputError> {
        self.yaw_rate = yaw_rate;
        self.world.publish_clock(now);
        self.world.publish_imu(now, yaw_rate);
        Ok(None)
    }

    fn on_scan(&mut self, scan: &Scan<UST10LX_BEAMS>) -> Result<PilotStep, row_core::InputError> {
        self.world.drain_commands();
        self.world.publish_clock(scan.stamp);
        self.world
            .publish_scan(scan.stamp, scan.raw(), &scan.geometry, self.period_s);
        let command = match self.world.wait_command(scan.stamp, self.wait) {
            Some(c) => c.command,
            None => {
                self.missed.set(self.missed.get() + 1);
                DriveCommand::STOP
            }
        };
        let step = self.step_of(scan, command);
        Ok(PilotStep {
            command,
            step: Some(step),
            event: None,
        })
    }

    fn reset(&mut self) {
        self.world.drain_commands();
        self.world.request_reset(Duration::from_millis(500));
    }

    fn state(&self) -> PilotState {
        PilotState::InRow { lane: 0, lanes: 0 }
    }
}

/// Runs `sim --ros2`.
pub fn run(args: &SimArgs) -> Result<(), CliError> {
    check_rate_and_speed(args.rate, args.speed)?;
    if !(args.ros2_wait.is_finite() && args.ros2_wait > 0.0 && args.ros2_wait <= 60.0) {
        return Err(CliError::BadInput(format!(
            "--ros2-wait must lie between 0 and 60 s, not {}",
            args.ros2_wait
        )));
    }
    let spec = field_arg::resolve(&args.field)?;
    let bad = |e: row_sim::SimError| CliError::BadInput(format!("field {}: {e}", args.field));
    spec.validate()
        .map_err(|e| bad(row_sim::SimError::Field(e)))?;
    if spec.lanes > 1 {
        return Err(CliError::BadInput(format!(
            "field {}: sim --ros2 drives single-lane fields only (this one has {} lanes)",
            args.field, spec.lanes
        )));
    }
    let ros = row_ros2::args::parse(&super::ros2::ros_tokens(&args.ros), |k| {
        std::env::var(k).ok()
    })
    .map_err(CliError::BadInput)?;
    let world = World::new(&ros, args.cmd_vel_stamped).map_err(CliError::Runtime)?;
    world.publish_tf_static();
    note(format_args!(
        "ROS 2 world on domain {}{}: waiting for a controller reading {} and publishing {}",
        ros.domain_id,
        if ros.localhost_only {
            " (loopback only)"
        } else {
            ""
        },
        ros.topic(row_ros2::node::topics::SCAN),
        ros.topic(row_ros2::node::topics::CMD_VEL)
    ));
    if !world.wait_for_controller(DISCOVERY) {
        return Err(CliError::Runtime(format!(
            "no ROS 2 node read the scans and published commands within {} s",
            DISCOVERY.as_secs()
        )));
    }
    let options = run_options(args);
    let rate = options.rate_hz.unwrap_or(spec.lidar.rate);
    let field = Field::generate(&spec, options.seed);
    let missed = std::rc::Rc::new(std::cell::Cell::new(0u64));
    let pilot = RemotePilot {
        world,
        wait: Duration::from_secs_f32(args.ros2_wait),
        period_s: 1.0 / rate,
        pose: (0.0, 0.0, 0.0),
        yaw_rate: 0.0,
        last_odom: None,
        estimates_seen: false,
        scans_unanswered: 0,
        missed: std::rc::Rc::clone(&missed),
    };
    let result = run_with_pilot(&field, &options, &mut NoHooks, pilot).map_err(bad)?;
    if missed.get() > 0 {
        note(format_args!(
            "the controller left {} scan(s) unanswered within {} s (the robot stopped for them)",
            missed.get(),
            args.ros2_wait
        ));
    }
    write_outputs(args, &spec, &options, &result, None)
}
