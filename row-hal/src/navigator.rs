//! The Navigator: runs a pilot (a [`Follower`], or the field layer around
//! one) on devices and owns the safety rules.
//!
//! Rules, checked on every [`Navigator::poll`], in every state of the pilot
//! (in a row, mid-turn in the headland, entering a lane):
//! - no scan yet, or the newest *new* scan older than `scan_timeout` → neutral.
//!   A scan is new only if the sensor's own time stamp moved on and its ranges
//!   are not frozen (see [`crate::freshness`]); a repeated scan is neither
//!   given to the follower nor counts as fresh, so a frozen LiDAR stops the
//!   robot like a silent one;
//! - a gyro or encoder that is present but silent for `motion_timeout` → neutral;
//! - while the pilot follows rows: no scan with a valid row for
//!   `row_loss_timeout` → neutral. Off the rows (a headland turn) that rule
//!   is waived and the turn's own bounds hold instead: the headland left
//!   within `headland_timeout`, or neutral until [`Navigator::reset`]; a
//!   pilot that gives a turn up itself ([`PilotState::TurnFailed`]) →
//!   neutral;
//! - the pilot at the end of the rows ([`PilotState::EndOfRow`]) → neutral;
//! - any device error → neutral, reported in the [`Tick`];
//! - a non-finite command → neutral.
//!
//! Motion is commanded only from the pilot's newest command (its newest
//! scan's step, or in the headland its newest motion sample) while every
//! rule holds, so after a stop the robot moves again only once fresh, valid
//! data have arrived.

use row_core::field::FieldEvent;
use row_core::{DriveCommand, Follower, Instant, Pilot, PilotState, Scan, Step};

use crate::drive::Drive;
use crate::error::{Error, ErrorKind};
use crate::freshness::{ScanFreshness, Staleness};
use crate::gyro::Gyro;
use crate::lidar::Lidar;
use crate::odometry::WheelOdometry;

/// Gyro or odometry samples taken per poll at most; the rest wait for the
/// next poll, so a device that always has a sample cannot hang the loop.
pub const MAX_SAMPLES_PER_POLL: usize = 32;

/// Below this forward speed (m/s, by odometry or command) the robot counts as
/// standing for the frozen-ranges check.
pub const MOVING_SPEED: f32 = 0.05;

/// Default headland bound, microseconds: a simulated turn at 0.7 m/s takes
/// 6–12 s; a minute leaves room for a slow one and still stops a lost one.
pub const DEFAULT_HEADLAND_TIMEOUT_US: u64 = 60_000_000;

/// Timeouts and freshness rules of the safety checks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NavigatorConfig {
    /// Nominal time between scans, microseconds: a sensor stamp must advance by
    /// at least half of it for a scan to be new.
    pub scan_period_us: u64,
    /// Consecutive scans with bit-identical ranges, while moving, after which
    /// the LiDAR counts as frozen (0: never).
    pub identical_scans_limit: u32,
    /// Newest scan older than this → stop.
    pub scan_timeout_us: u64,
    /// A present gyro or encoder silent this long → stop.
    pub motion_timeout_us: u64,
    /// No valid row seen this long → stop. Longer than the gaps a row follower
    /// is expected to drive through (the paper's longest was 2 m ≈ 2.9 s at
    /// 0.7 m/s).
    pub row_loss_timeout_us: u64,
    /// Longest stay in the headland, from leaving the rows to following the
    /// next lane's, microseconds: past it the turn counts as lost → stop
    /// until reset.
    pub headland_timeout_us: u64,
}

impl NavigatorConfig {
    /// Timeouts for a LiDAR scanning at `rate_hz`: the scan timeout is four scan
    /// periods but at least 100 ms (100 ms at 40 Hz, 400 ms at 10 Hz, 800 ms at
    /// 5 Hz), so a slow LiDAR still drives.
    pub fn for_scan_rate(rate_hz: f32) -> Self {
        let period_us = if rate_hz.is_finite() && rate_hz > 0.0 {
            1e6 / rate_hz
        } else {
            25_000.0
        };
        // `as` saturates; the product is positive and finite here.
        let scan_timeout_us = ((4.0 * period_us) as u64).max(100_000);
        let scan_period_us = period_us as u64;
        // About one second of scans, at least four.
        let identical_scans_limit = ((1e6 / period_us) as u32).max(4);
        NavigatorConfig {
            scan_period_us,
            identical_scans_limit,
            scan_timeout_us,
            motion_timeout_us: 100_000,
            row_loss_timeout_us: 4_000_000,
            headland_timeout_us: DEFAULT_HEADLAND_TIMEOUT_US,
        }
    }
}

impl Default for NavigatorConfig {
    fn default() -> Self {
        Self::for_scan_rate(40.0)
    }
}

/// Why the navigator holds the robot in neutral.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum StopReason {
    /// No scan has arrived since start or reset.
    NoScanYet,
    /// The newest scan is older than the scan timeout.
    StaleScan,
    /// Scans arrive but none has been new for the scan timeout: the sensor
    /// repeats itself.
    FrozenScan(Staleness),
    /// The gyro has been silent longer than the motion timeout.
    StaleGyro,
    /// The wheel encoders have been silent longer than the motion timeout.
    StaleOdometry,
    /// No valid row for longer than the row-loss timeout.
    RowsLost,
    /// The follower produced a non-finite command.
    InvalidCommand,
    /// A device reported an error this tick.
    DeviceError(ErrorKind),
    /// The pilot is at the end of the rows: nothing left to drive.
    EndOfRow,
    /// The pilot gave a headland turn up.
    TurnFailed,
    /// The robot stayed in the headland longer than the headland timeout.
    TurnTimeout,
}

impl core::fmt::Display for StopReason {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            StopReason::NoScanYet => f.write_str("no scan yet"),
            StopReason::StaleScan => f.write_str("scans are stale"),
            StopReason::FrozenScan(Staleness::RepeatedStamp) => {
                f.write_str("scans are frozen (the sensor time stamp does not advance)")
            }
            StopReason::FrozenScan(Staleness::BackwardStamp) => {
                f.write_str("scans are frozen (the sensor time stamp went backwards)")
            }
            StopReason::FrozenScan(Staleness::IdenticalRanges) => {
                f.write_str("scans are frozen (identical ranges while moving)")
            }
            StopReason::StaleGyro => f.write_str("gyro is silent"),
            StopReason::StaleOdometry => f.write_str("wheel odometry is silent"),
            StopReason::RowsLost => f.write_str("rows lost"),
            StopReason::InvalidCommand => f.write_str("invalid command"),
            StopReason::DeviceError(k) => write!(f, "{k}"),
            StopReason::EndOfRow => f.write_str("end of row"),
            StopReason::TurnFailed => f.write_str("the headland turn failed"),
            StopReason::TurnTimeout => f.write_str("the headland turn took too long"),
        }
    }
}

/// Which device failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NavigatorError {
    /// The LiDAR.
    Lidar(ErrorKind),
    /// The gyro.
    Gyro(ErrorKind),
    /// The wheel encoders.
    Odometry(ErrorKind),
    /// The motor output (it may not have reached neutral).
    Drive(ErrorKind),
}

impl NavigatorError {
    /// The kind of the device error.
    pub fn kind(&self) -> ErrorKind {
        match *self {
            NavigatorError::Lidar(k)
            | NavigatorError::Gyro(k)
            | NavigatorError::Odometry(k)
            | NavigatorError::Drive(k) => k,
        }
    }
}

/// What one poll did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tick {
    /// The command sent to the drive (`STOP` when stopped).
    pub command: DriveCommand,
    /// `None` while driving; why not otherwise.
    pub stopped: Option<StopReason>,
    /// The follower's step if a new scan was processed this poll.
    pub step: Option<Step>,
    /// The first device error of this poll, if any.
    pub error: Option<NavigatorError>,
    /// True if the pilot processed a new scan this poll (in the headland the
    /// follower may not have: then `step` is `None`).
    pub scanned: bool,
    /// What the pilot is doing after this poll.
    pub state: PilotState,
    /// What the field layer noticed at this poll's scan, if anything.
    pub event: Option<FieldEvent>,
}

/// Runs a [`Pilot`] (by default a [`Follower`]) on a LiDAR, a gyro, wheel
/// odometry and a drive.
pub struct Navigator<L, G, O, D, const N: usize = { row_core::UST10LX_BEAMS }, P = Follower<N>> {
    pilot: P,
    lidar: L,
    gyro: G,
    odometry: O,
    drive: D,
    config: NavigatorConfig,
    scan: Scan<N>,
    freshness: ScanFreshness,
    /// Why the newest scans were not new, while none has been since the last
    /// new one.
    rejected: Option<Staleness>,
    speed: f32,
    command: DriveCommand,
    last_scan: Option<Instant>,
    last_gyro: Option<Instant>,
    last_odometry: Option<Instant>,
    last_rows: Option<Instant>,
    started: Option<Instant>,
    /// When the pilot left the rows, while it is in the headland.
    headland_since: Option<Instant>,
    /// The headland timeout passed; cleared by a reset.
    turn_timed_out: bool,
}

fn older_than(now: Instant, then: Option<Instant>, timeout_us: u64) -> bool {
    match then {
        // A stamp from the future (clock skew) counts as fresh, not stale.
        Some(t) => now.micros_since(t).is_some_and(|age| age > timeout_us),
        None => true,
    }
}

impl<L, G, O, D, const N: usize, P> Navigator<L, G, O, D, N, P>
where
    L: Lidar<N>,
    G: Gyro,
    O: WheelOdometry,
    D: Drive,
    P: Pilot<N>,
{
    /// A navigator running `pilot` (a [`Follower`], or a field layer). Nothing
    /// is commanded until [`start`](Self::start) or the first
    /// [`poll`](Self::poll), which both begin with neutral.
    pub fn new(
        pilot: P,
        lidar: L,
        gyro: G,
        odometry: O,
        drive: D,
        config: NavigatorConfig,
    ) -> Self {
        Navigator {
            pilot,
            lidar,
            gyro,
            odometry,
            drive,
            config,
            scan: Scan::default(),
            freshness: ScanFreshness::new(config.scan_period_us, config.identical_scans_limit),
            rejected: None,
            speed: 0.0,
            command: DriveCommand::STOP,
            last_scan: None,
            last_gyro: None,
            last_odometry: None,
            last_rows: None,
            started: None,
            headland_since: None,
            turn_timed_out: false,
        }
    }

    /// Commands neutral (VESC safe start) and starts the clocks at `now`.
    pub fn start(&mut self, now: Instant) -> Result<(), NavigatorError> {
        self.started = Some(now);
        self.stop()
    }

    /// Commands neutral now (shutdown, operator stop).
    pub fn stop(&mut self) -> Result<(), NavigatorError> {
        self.command = DriveCommand::STOP;
        self.drive
            .neutral()
            .map_err(|e| NavigatorError::Drive(e.kind()))
    }

    /// Restarts the pilot and forgets all data, as after an intervention; the
    /// robot stays in neutral until fresh data arrive. The sensor's clock is
    /// not forgotten: a frozen LiDAR stays frozen across a reset.
    pub fn reset(&mut self, now: Instant) -> Result<(), NavigatorError> {
        self.pilot.reset();
        self.forget(now)
    }

    /// As [`reset`](Self::reset), for an operator who put the robot down
    /// where it should be and said so: the pilot [resumes](Pilot::resume)
    /// (a field layer whose turn failed, or timed out here, goes on in the
    /// lane it was turning into) and the data are forgotten, so the robot
    /// waits for fresh data. When the pilot has nothing to resume (a turn
    /// under way, the end of the field) nothing changes and `Ok(false)` is
    /// returned.
    pub fn resume(&mut self, now: Instant) -> Result<bool, NavigatorError> {
        if !self.pilot.resume(self.turn_timed_out) {
            return Ok(false);
        }
        self.forget(now).map(|()| true)
    }

    /// Forgets all data and stops until fresh data arrive (after the pilot
    /// was restarted).
    fn forget(&mut self, now: Instant) -> Result<(), NavigatorError> {
        self.headland_since = None;
        self.turn_timed_out = false;
        self.rejected = None;
        self.last_scan = None;
        self.last_gyro = None;
        self.last_odometry = None;
        self.last_rows = None;
        self.start(now)
    }

    /// Reads every device, runs the follower on a new scan, applies the safety
    /// rules and commands the drive. Call it often (every millisecond or so on a
    /// robot, every simulation step in the simulator).
    pub fn poll(&mut self, now: Instant) -> Tick {
        if self.started.is_none() {
            // First poll: neutral before anything else.
            let _ = self.start(now);
        }
        let mut error: Option<NavigatorError> = None;

        // Motion first, so the follower has integrated up to the scan.
        for _ in 0..MAX_SAMPLES_PER_POLL {
            match self.gyro.poll_yaw_rate() {
                Ok(Some(s)) => {
                    if let Ok(command) = self.pilot.on_yaw_rate(s.stamp, s.value) {
                        self.last_gyro = Some(s.stamp);
                        if let Some(c) = command {
                            self.command = c;
                        }
                    }
                }
                Ok(None) => break,
                Err(e) => {
                    error.get_or_insert(NavigatorError::Gyro(e.kind()));
                    break;
                }
            }
        }
        for _ in 0..MAX_SAMPLES_PER_POLL {
            match self.odometry.poll_speed() {
                Ok(Some(s)) => {
                    if let Ok(command) = self.pilot.on_speed(s.stamp, s.value) {
                        self.last_odometry = Some(s.stamp);
                        self.speed = s.value;
                        if let Some(c) = command {
                            self.command = c;
                        }
                    }
                }
                Ok(None) => break,
                Err(e) => {
                    error.get_or_insert(NavigatorError::Odometry(e.kind()));
                    break;
                }
            }
        }
        let mut step = None;
        let mut scanned = false;
        let mut event = None;
        let moving = if self.odometry.is_present() {
            self.speed.abs() > MOVING_SPEED
        } else {
            self.command.speed.abs() > MOVING_SPEED
        };
        match self.lidar.poll_scan(&mut self.scan) {
            Ok(true) => match self.freshness.judge(&self.scan, moving) {
                Err(why) => self.rejected = Some(why),
                Ok(()) => {
                    self.rejected = None;
                    if let Ok(p) = self.pilot.on_scan(&self.scan) {
                        self.last_scan = Some(self.scan.stamp);
                        if let Some(s) = &p.step {
                            let m = &s.report.measurement;
                            if m.valid_left || m.valid_right {
                                self.last_rows = Some(self.scan.stamp);
                            }
                        }
                        self.command = p.command;
                        step = p.step;
                        event = p.event;
                        scanned = true;
                    }
                }
            },
            Ok(false) => {}
            Err(e) => {
                error.get_or_insert(NavigatorError::Lidar(e.kind()));
            }
        }

        let c = self.config;
        let state = self.pilot.state();
        if state.needs_rows() {
            self.headland_since = None;
        } else {
            // Off the rows none can be lost: the row clock starts again when
            // the pilot follows rows again.
            self.last_rows = Some(now);
            if state.in_headland() {
                let since = *self.headland_since.get_or_insert(now);
                if older_than(now, Some(since), c.headland_timeout_us) {
                    self.turn_timed_out = true;
                }
            }
        }
        let rows_since = self.last_rows.or(self.started);
        let stopped = if let Some(e) = error {
            Some(StopReason::DeviceError(e.kind()))
        } else if self.last_scan.is_none() {
            Some(StopReason::NoScanYet)
        } else if older_than(now, self.last_scan, c.scan_timeout_us) {
            Some(match self.rejected {
                Some(why) => StopReason::FrozenScan(why),
                None => StopReason::StaleScan,
            })
        } else if self.gyro.is_present() && older_than(now, self.last_gyro, c.motion_timeout_us) {
            Some(StopReason::StaleGyro)
        } else if self.odometry.is_present()
            && older_than(now, self.last_odometry, c.motion_timeout_us)
        {
            Some(StopReason::StaleOdometry)
        } else if state == PilotState::EndOfRow {
            Some(StopReason::EndOfRow)
        } else if state == PilotState::TurnFailed {
            Some(StopReason::TurnFailed)
        } else if self.turn_timed_out {
            Some(StopReason::TurnTimeout)
        } else if older_than(now, rows_since, c.row_loss_timeout_us) {
            Some(StopReason::RowsLost)
        } else if !(self.command.speed.is_finite() && self.command.yaw_rate.is_finite()) {
            Some(StopReason::InvalidCommand)
        } else {
            None
        };

        let sent = match stopped {
            None => match self.drive.drive(self.command) {
                Ok(()) => self.command,
                Err(e) => {
                    error.get_or_insert(NavigatorError::Drive(e.kind()));
                    let _ = self.drive.neutral();
                    DriveCommand::STOP
                }
            },
            Some(_) => {
                if let Err(e) = self.drive.neutral() {
                    error.get_or_insert(NavigatorError::Drive(e.kind()));
                }
                DriveCommand::STOP
            }
        };
        let stopped = match (stopped, error) {
            (None, Some(e)) => Some(StopReason::DeviceError(e.kind())),
            (s, _) => s,
        };
        Tick {
            command: sent,
            stopped,
            step,
            error,
            scanned,
            state,
            event,
        }
    }

    /// The pilot.
    pub fn pilot(&self) -> &P {
        &self.pilot
    }

    /// The pilot, to change (an operator putting the robot into another
    /// lane, say). Call [`reset`](Self::reset) afterwards if the robot was
    /// moved.
    pub fn pilot_mut(&mut self) -> &mut P {
        &mut self.pilot
    }

    /// The LiDAR.
    pub fn lidar_mut(&mut self) -> &mut L {
        &mut self.lidar
    }

    /// The gyro.
    pub fn gyro_mut(&mut self) -> &mut G {
        &mut self.gyro
    }

    /// The wheel odometry.
    pub fn odometry_mut(&mut self) -> &mut O {
        &mut self.odometry
    }

    /// The drive.
    pub fn drive_mut(&mut self) -> &mut D {
        &mut self.drive
    }

    /// The devices back.
    pub fn release(self) -> (L, G, O, D) {
        (self.lidar, self.gyro, self.odometry, self.drive)
    }
}

impl<L, G, O, D, const N: usize> Navigator<L, G, O, D, N, Follower<N>> {
    /// The follower.
    pub fn follower(&self) -> &Follower<N> {
        &self.pilot
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::ErrorType;
    use crate::sample::Sample;
    use row_core::{BeamGeometry, FollowerConfig, PipelineName};
    use std::vec::Vec;

    /// Ranges of an ideal lane: two straight walls at ±`half` metres.
    fn lane_scan(half: f32, stamp: Instant) -> Scan {
        let g = BeamGeometry::UST10LX;
        let mut scan = Scan::empty(g);
        for (i, r) in scan.raw_mut().iter_mut().enumerate() {
            let s = libm::sinf(g.angle(i));
            let c = libm::cosf(g.angle(i));
            // Only forward beams hit a wall within 3 m ahead; a row is dotted every 10 cm.
            if c > 0.0 && s.abs() > 1e-3 {
                let d = half / s.abs();
                let x = d * c;
                if x < 3.0 && (x * 10.0).fract() < 0.5 {
                    // Millimetre noise that changes from scan to scan, as a
                    // real sensor's does.
                    let noise = ((i as u64 * 7 + stamp.as_micros() / 25_000) % 5) as f32;
                    *r = d + 1e-3 * noise;
                }
            }
        }
        scan.stamp = stamp;
        scan
    }

    /// A LiDAR that delivers a scan whenever one is queued.
    struct QueueLidar(Vec<Scan>);
    impl ErrorType for QueueLidar {
        type Error = ErrorKind;
    }
    impl Lidar<1081> for QueueLidar {
        fn poll_scan(&mut self, scan: &mut Scan) -> Result<bool, ErrorKind> {
            match self.0.pop() {
                Some(s) => {
                    *scan = s;
                    Ok(true)
                }
                None => Ok(false),
            }
        }
    }

    struct Steady(Option<Instant>, f32);
    impl ErrorType for Steady {
        type Error = ErrorKind;
    }
    impl Gyro for Steady {
        fn poll_yaw_rate(&mut self) -> Result<Option<Sample>, ErrorKind> {
            Ok(self.0.take().map(|stamp| Sample {
                stamp,
                value: self.1,
            }))
        }
    }
    impl WheelOdometry for Steady {
        fn poll_speed(&mut self) -> Result<Option<Sample>, ErrorKind> {
            Ok(self.0.take().map(|stamp| Sample {
                stamp,
                value: self.1,
            }))
        }
    }

    #[derive(Default)]
    struct Recorder(Vec<Option<DriveCommand>>);
    impl ErrorType for Recorder {
        type Error = ErrorKind;
    }
    impl Drive for Recorder {
        fn drive(&mut self, c: DriveCommand) -> Result<(), ErrorKind> {
            self.0.push(Some(c));
            Ok(())
        }
        fn neutral(&mut self) -> Result<(), ErrorKind> {
            self.0.push(None);
            Ok(())
        }
    }

    type Nav = Navigator<QueueLidar, Steady, Steady, Recorder>;

    fn navigator() -> Nav {
        let follower =
            Follower::for_pipeline(PipelineName::PlEkf, &FollowerConfig::default()).unwrap();
        Navigator::new(
            follower,
            QueueLidar(Vec::new()),
            Steady(None, 0.0),
            Steady(None, 0.7),
            Recorder::default(),
            NavigatorConfig::default(),
        )
    }

    /// Feeds fresh gyro, odometry and a scan at `t_ms`, then polls.
    fn feed(nav: &mut Nav, t_ms: u64, scan: bool) -> Tick {
        let t = Instant::from_millis(t_ms);
        nav.gyro.0 = Some(t);
        nav.odometry.0 = Some(t);
        if scan {
            nav.lidar.0.push(lane_scan(0.375, t));
        }
        nav.poll(t)
    }

    #[test]
    fn starts_in_neutral_and_drives_on_fresh_data() {
        let mut nav = navigator();
        let t = nav.poll(Instant::ZERO);
        assert_eq!(t.stopped, Some(StopReason::NoScanYet));
        assert_eq!(nav.drive.0.first(), Some(&None), "neutral comes first");
        let t = feed(&mut nav, 25, true);
        assert_eq!(t.stopped, None, "{t:?}");
        assert!((t.command.speed - 0.7).abs() < 1e-6);
        let m = t.step.unwrap().report.measurement;
        assert!(m.valid_left && m.valid_right, "{m:?}");
    }

    #[test]
    fn stale_scans_stop_the_robot_and_only_fresh_valid_data_restart_it() {
        let mut nav = navigator();
        for k in 1..=40 {
            let t = feed(&mut nav, 25 * k, true);
            assert_eq!(t.stopped, None, "scan {k}: {t:?}");
        }
        // Scans stop at 1000 ms; gyro and odometry continue.
        let mut stopped_at = None;
        for ms in (1001..=1300).step_by(5) {
            let t = feed(&mut nav, ms, false);
            if ms <= 1100 {
                assert_eq!(t.stopped, None, "within the 100 ms timeout at {ms}");
                assert!(t.command.speed > 0.0);
            } else {
                assert_eq!(t.stopped, Some(StopReason::StaleScan), "at {ms}");
                assert_eq!(t.command, DriveCommand::STOP);
                assert_eq!(nav.drive.0.last(), Some(&None), "neutral written at {ms}");
                stopped_at.get_or_insert(ms);
            }
        }
        assert_eq!(stopped_at, Some(1101));
        // A fresh valid scan restarts motion.
        let t = feed(&mut nav, 1305, true);
        assert_eq!(t.stopped, None);
        assert!(t.command.speed > 0.0);
    }

    #[test]
    fn a_frozen_sensor_stops_the_robot_within_the_scan_timeout_and_it_resumes() {
        let mut nav = navigator();
        let stamped = |t_ms: u64, raw: u32| {
            let mut s = lane_scan(0.375, Instant::from_millis(t_ms));
            s.sensor_stamp = Some(row_core::SensorStamp::scip(raw));
            s
        };
        let poll = |nav: &mut Nav, t_ms: u64, scan: Scan| {
            let t = Instant::from_millis(t_ms);
            nav.gyro.0 = Some(t);
            nav.odometry.0 = Some(t);
            nav.lidar.0.push(scan);
            nav.poll(t)
        };
        for k in 1..=20u64 {
            let t = poll(&mut nav, 25 * k, stamped(25 * k, 25 * k as u32));
            assert_eq!(t.stopped, None, "scan {k}");
        }
        // From 525 ms on the sensor re-sends its last frame (stamp 500) on time.
        let mut stopped_at = None;
        for k in 21..=40u64 {
            let t = poll(&mut nav, 25 * k, stamped(25 * k, 500));
            assert!(
                t.step.is_none(),
                "a repeated scan never reaches the follower"
            );
            if t.stopped.is_some() {
                assert_eq!(
                    t.stopped,
                    Some(StopReason::FrozenScan(Staleness::RepeatedStamp))
                );
                assert_eq!(t.command, DriveCommand::STOP);
                stopped_at.get_or_insert(25 * k);
            }
        }
        // The last new scan was at 500 ms; the 100 ms timeout passes after 600.
        assert_eq!(stopped_at, Some(625));
        // The sensor moves on: driving resumes at once.
        let t = poll(&mut nav, 1025, stamped(1025, 1025));
        assert_eq!(t.stopped, None);
        assert!(t.command.speed > 0.0);
    }

    #[test]
    fn silent_gyro_stops() {
        let mut nav = navigator();
        feed(&mut nav, 25, true);
        let t = Instant::from_millis(150);
        nav.odometry.0 = Some(t);
        nav.lidar.0.push(lane_scan(0.375, t));
        let tick = nav.poll(t);
        assert_eq!(tick.stopped, Some(StopReason::StaleGyro));
        assert_eq!(tick.command, DriveCommand::STOP);
    }

    #[test]
    fn lost_rows_stop_after_the_row_loss_timeout() {
        let mut nav = navigator();
        feed(&mut nav, 25, true);
        let mut first_stop = None;
        for k in 2..=200 {
            let t = Instant::from_millis(25 * k);
            nav.gyro.0 = Some(t);
            nav.odometry.0 = Some(t);
            let mut empty = Scan::default();
            empty.stamp = t;
            nav.lidar.0.push(empty);
            let tick = nav.poll(t);
            if tick.stopped.is_some() {
                assert_eq!(tick.stopped, Some(StopReason::RowsLost));
                first_stop.get_or_insert(25 * k);
            } else {
                assert!(first_stop.is_none(), "no restart without valid rows");
            }
        }
        // Last valid rows at 25 ms; the 4 s timeout passes at 4025 ms.
        assert_eq!(first_stop, Some(4050));
    }

    #[test]
    fn device_errors_stop_and_are_reported() {
        struct Broken;
        impl ErrorType for Broken {
            type Error = ErrorKind;
        }
        impl Lidar<1081> for Broken {
            fn poll_scan(&mut self, _: &mut Scan) -> Result<bool, ErrorKind> {
                Err(ErrorKind::Disconnected)
            }
        }
        let follower =
            Follower::for_pipeline(PipelineName::Pl, &FollowerConfig::default()).unwrap();
        let mut nav = Navigator::new(
            follower,
            Broken,
            crate::NoGyro,
            crate::NoOdometry,
            Recorder::default(),
            NavigatorConfig::default(),
        );
        let t = nav.poll(Instant::from_millis(1));
        assert_eq!(
            t.error,
            Some(NavigatorError::Lidar(ErrorKind::Disconnected))
        );
        assert_eq!(
            t.stopped,
            Some(StopReason::DeviceError(ErrorKind::Disconnected))
        );
        assert!(nav.drive.0.iter().all(|c| c.is_none()));
    }

    #[test]
    fn timeouts_scale_with_the_scan_rate() {
        assert_eq!(
            NavigatorConfig::for_scan_rate(40.0).scan_timeout_us,
            100_000
        );
        assert_eq!(
            NavigatorConfig::for_scan_rate(10.0).scan_timeout_us,
            400_000
        );
        assert_eq!(NavigatorConfig::for_scan_rate(5.0).scan_timeout_us, 800_000);
        assert_eq!(
            NavigatorConfig::for_scan_rate(f32::NAN).scan_timeout_us,
            100_000
        );
    }
}
