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

use row_core::{DriveCommand, Instant, Pilot, Scan, UST10LX_BEAMS};
use row_hal::{ErrorType, Lidar};

use crate::field::Field;
use crate::field_file::FieldSpec;
use crate::lidar::{period_us, SensorPose, SimLidar};
use crate::rig::{field_lidar, physics_step, untuned, Clock, Rig, Setup};
use crate::scoring::{self, Accuracy, EstimateError, Interventions, Trigger, Truth, STALL_SECONDS};

pub use crate::rig::{Tuning, PHYSICS_STEP_US};
pub use crate::run_data::{
    InterventionEvent, NoHooks, Overshoot, RunHooks, RunOptions, RunResult, RunStop, SimError,
    TracePoint, TruthSample, TurnCounts,
};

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
    let spec = spec.for_seed(options.seed).map_err(SimError::Field)?;
    let field = Field::generate(&spec, options.seed);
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
    let lidar = field_lidar(spec, setup.rate, options.seed);
    let Setup {
        rate,
        speed,
        follower,
    } = setup;
    let setup = LoopSetup {
        rate,
        speed,
        pilot: follower,
    };
    closed_loop(field, options, setup, wall, hooks, lidar, &mut Simulated)
}

/// [`run_with`] with `pilot` in place of the named pipeline: the same
/// field, simulated devices, Navigator and scoring, but every scan and
/// motion sample goes to `pilot` and the drive command comes from it (a
/// controller outside the process, say). Accuracy is scored from the
/// reports of the steps it returns. Single-lane fields only.
pub fn run_with_pilot<P: Pilot<UST10LX_BEAMS>>(
    field: &Field,
    options: &RunOptions,
    hooks: &mut dyn RunHooks,
    pilot: P,
) -> Result<RunResult, SimError> {
    if field.spec.lanes > 1 {
        return Err(SimError::Option(
            "an outside pilot drives single-lane fields only".into(),
        ));
    }
    let wall = std::time::Instant::now();
    let setup = Setup::new(field, options, &untuned)?;
    let spec = &field.spec;
    let lidar = field_lidar(spec, setup.rate, options.seed);
    let setup = LoopSetup {
        rate: setup.rate,
        speed: setup.speed,
        pilot,
    };
    closed_loop(field, options, setup, wall, hooks, lidar, &mut Simulated)
}

/// What the closed loop runs: the LiDAR rate (Hz), the speed (m/s) and the
/// pilot.
struct LoopSetup<P> {
    rate: f32,
    speed: f32,
    pilot: P,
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
    let Setup {
        rate,
        speed,
        follower,
    } = Setup::new(field, options, &untuned)?;
    let lidar = Tapped {
        inner: lidar,
        scan: Scan::default(),
        fresh: false,
    };
    let setup = LoopSetup {
        rate,
        speed,
        pilot: follower,
    };
    closed_loop(field, options, setup, wall, hooks, lidar, &mut Linked(link))
}

/// What every run scores as it goes, in a single lane or a whole field.
#[derive(Default)]
pub(crate) struct Tally {
    /// Interventions so far.
    pub interventions: Interventions,
    /// One record per intervention.
    pub events: Vec<InterventionEvent>,
    /// The estimates' errors against the truth.
    pub accuracy: Accuracy,
    /// Scans the follower took.
    pub scans: u64,
    /// Autonomous distance, m.
    pub distance: f64,
    /// 1 once the (last) lane's end was reached.
    pub end_of_lane: u32,
}

impl Tally {
    /// The run's result after `t_us` simulated microseconds, `wall` its
    /// start on the host: a single lane's (no turns; lanes completed: the
    /// lane's end reached or not).
    pub(crate) fn result(
        self,
        spec: &FieldSpec,
        options: &RunOptions,
        rate: f32,
        speed: f32,
        t_us: u64,
        wall: std::time::Instant,
    ) -> RunResult {
        let total = self.interventions.total;
        let distance = self.distance;
        RunResult {
            scenario: spec.name.clone(),
            pipeline: options.pipeline.as_str().to_string(),
            seed: options.seed,
            rate_hz: rate,
            speed_mps: speed,
            distance_m: distance,
            interventions: self.interventions,
            end_of_lane: self.end_of_lane,
            distance_per_intervention_m: (total > 0).then(|| distance / f64::from(total)),
            rmse: self.accuracy.rmse(),
            lane_width_within_5cm: self.accuracy.lane_width_within(),
            sim_seconds: t_us as f64 * 1e-6,
            wall_seconds: wall.elapsed().as_secs_f64(),
            scans: self.scans,
            lanes_completed: self.end_of_lane,
            turns: TurnCounts::default(),
            turn_seconds: Vec::new(),
            end_of_row_overshoot_m: Overshoot::default(),
            row_ends_early: 0,
            events: self.events,
            stopped: None,
            fre: None,
            trace: None,
        }
    }
}

/// The closed loop, on whichever LiDAR.
fn closed_loop<L: Lidar<UST10LX_BEAMS>, P: Pilot<UST10LX_BEAMS>>(
    field: &Field,
    options: &RunOptions,
    setup: LoopSetup<P>,
    wall: std::time::Instant,
    hooks: &mut dyn RunHooks,
    lidar: L,
    side: &mut dyn LidarSide<L>,
) -> Result<RunResult, SimError> {
    let spec = &field.spec;
    let LoopSetup { rate, speed, pilot } = setup;
    let layout = &field.layout;
    let Rig {
        mut robot,
        mut nav,
        mut physics_rng,
        mut operator,
    } = Rig::at_start(field, options.seed, rate, pilot, lidar);
    let mut clock = Clock::new(period_us(rate));
    let mut last_command: Option<DriveCommand> = None;

    let mut tally = Tally::default();
    let mut trace = options.record_trace.then(Vec::new);

    let start_s = field.start_place().s;
    let mut centre_s = start_s - 0.5 * crate::robot::LENGTH;
    let mut lidar_s = start_s;
    let mut segment_start = start_s;
    let mut last_scan_truth: Option<Truth> = None;
    let mut last_error: Option<EstimateError> = None;
    let mut progress_mark = (0u64, start_s);
    // Generous: four times the time the lane takes at speed, plus a minute.
    let limit_us = ((4.0 * spec.length / speed + 60.0) * 1e6) as u64;

    while clock.t_us < limit_us {
        let now = physics_step(&mut robot, &mut nav, &mut physics_rng, &mut clock, hooks);
        let t_us = clock.t_us;
        let pose = robot.lidar_pose();
        let truth = Truth::at(layout, pose, lidar_s);
        lidar_s = truth.s;
        if clock.scan_due() {
            hooks.on_truth(now, &TruthSample::new(&truth, pose));
            side.capture(nav.lidar_mut(), field, pose, now, hooks);
            last_scan_truth = Some(truth);
        }
        let tick = nav.poll(now);
        side.delivered(nav.lidar_mut(), hooks);
        if tick.step.is_some() || last_command != Some(tick.command) {
            hooks.on_tick(now, &tick);
            last_command = Some(tick.command);
        }
        if let (Some(step), Some(truth)) = (tick.step, last_scan_truth) {
            tally.scans += 1;
            let est = step.report.estimate.state;
            tally
                .accuracy
                .add(est.d_left, est.d_right, est.heading, &truth);
            last_error = Some(EstimateError::between(&est, &truth));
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
            tally.distance += f64::from((lidar_s - segment_start).max(0.0));
            tally.end_of_lane = 1;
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
            tally.interventions.add(cause);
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
            tally.events.push(event);
            tally.distance += f64::from((lidar_s - segment_start).max(0.0));
            let Some(place) = place else {
                // Nothing clear before the lane end: the run is over.
                tally.end_of_lane = 1;
                break;
            };
            let s_new = place.s;
            let (x, y, yaw) = operator.place(field, (place.x, place.y, place.yaw));
            robot.place(x, y, yaw);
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
    Ok(RunResult {
        trace,
        ..tally.result(spec, options, rate, speed, clock.t_us, wall)
    })
}
