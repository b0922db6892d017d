//! The Navigator: runs a pilot (a [`Follower`], or the field layer around
//! one) on devices and owns the safety rules.
//!
//! Rules, checked on every [`Navigator::poll`], in every state of the pilot
//! (in a row, mid-turn in the headland, entering a lane):
//! - no scan yet, or the data of the newest *new* scan older than
//!   `scan_timeout` → neutral. A scan is new only if the sensor's own time
//!   stamp moved on and its ranges are not frozen (see [`crate::freshness`]);
//!   a repeated scan is neither given to the follower nor counts as fresh, so
//!   a frozen LiDAR stops the robot like a silent one. Four scans with
//!   identical returns while moving stop it at once;
//! - how old a scan's data are is measured by the sensor's clock mapped onto
//!   the host's (see [`crate::sensor_clock`]), not by when the scan arrived:
//!   a scan whose data were older than `max_scan_age` when it arrived is not
//!   given to the follower and stops the robot at once, so a link that
//!   queues scans cannot drive it on where the rows were. After a stop for
//!   stale or late scans, only a scan younger than half of `max_scan_age`
//!   drives again, so a link hovering at the limit does not start and stop
//!   the robot scan by scan;
//! - new scans arriving at less than `min_scan_rate_percent` of the
//!   configured rate (over the last [`RATE_WINDOW`](crate::scan_rate::RATE_WINDOW) of them) → neutral;
//! - a gyro or encoder that is present but silent for `motion_timeout` →
//!   neutral; one of their samples older than `motion_timeout` when polled, or
//!   stamped further than that ahead of the clock, is not given to the pilot
//!   and stops the robot at once;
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
use crate::scan_rate::ScanRate;
use crate::sensor_clock::{SensorClock, DEFAULT_CLOCK_DRIFT_PPM};

/// Gyro or odometry samples taken per poll at most; the rest wait for the
/// next poll, so a device that always has a sample cannot hang the loop.
pub const MAX_SAMPLES_PER_POLL: usize = 32;

/// Below this forward speed (m/s, by odometry or command) the robot counts as
/// standing for the frozen-ranges check.
pub const MOVING_SPEED: f32 = 0.05;

/// Default headland bound, microseconds: a simulated turn at 0.7 m/s takes
/// 6–12 s; a minute leaves room for a slow one and still stops a lost one.
pub const DEFAULT_HEADLAND_TIMEOUT_US: u64 = 60_000_000;

/// Default lowest rate of new scans, percent of the configured rate.
pub const DEFAULT_MIN_SCAN_RATE_PERCENT: u32 = 75;

/// Default repeats of the same returns that make a LiDAR frozen: the fourth
/// identical scan in a row (100 ms at 40 Hz).
pub const DEFAULT_IDENTICAL_SCANS_LIMIT: u32 = 3;

/// Timeouts and freshness rules of the safety checks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NavigatorConfig {
    /// Nominal time between scans, microseconds: a sensor stamp must advance by
    /// at least half of it for a scan to be new.
    pub scan_period_us: u64,
    /// Scans in a row whose returns repeat those of the scan before, while
    /// moving, after which the LiDAR counts as frozen and the robot stops at
    /// once (3: the fourth identical scan; 0: never).
    pub identical_scans_limit: u32,
    /// Data of the newest new scan older than this → stop, microseconds.
    pub scan_timeout_us: u64,
    /// A scan whose data were older than this when it arrived (beyond the
    /// link's fastest transfer) → stop at once, microseconds.
    pub max_scan_age_us: u64,
    /// New scans arriving at less than this percentage of one per
    /// `scan_period_us` → stop (0: never).
    pub min_scan_rate_percent: u32,
    /// How fast the estimate of the sensor clock's offset may creep, parts
    /// per million of host time (see [`crate::sensor_clock`]).
    pub clock_drift_ppm: u32,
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
        NavigatorConfig {
            scan_period_us,
            identical_scans_limit: DEFAULT_IDENTICAL_SCANS_LIMIT,
            scan_timeout_us,
            max_scan_age_us: scan_timeout_us,
            min_scan_rate_percent: DEFAULT_MIN_SCAN_RATE_PERCENT,
            clock_drift_ppm: DEFAULT_CLOCK_DRIFT_PPM,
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

/// A device whose samples the navigator judges by age.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sensor {
    /// The LiDAR.
    Lidar,
    /// The gyro.
    Gyro,
    /// The wheel encoders.
    Odometry,
}

impl core::fmt::Display for Sensor {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Sensor::Lidar => "scans",
            Sensor::Gyro => "gyro samples",
            Sensor::Odometry => "wheel odometry samples",
        })
    }
}

/// Why the navigator holds the robot in neutral.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum StopReason {
    /// No scan has arrived since start or reset.
    NoScanYet,
    /// The data of the newest new scan are older than the scan timeout.
    StaleScan,
    /// The newest sample of a sensor was older than its age limit when it
    /// arrived (for scans, by the sensor's clock; the figure is
    /// [`Navigator::scan_age_us`]).
    Late(Sensor),
    /// The newest sample of a sensor was stamped further ahead of the
    /// navigator's clock than its age limit.
    AheadOfClock(Sensor),
    /// New scans arrive at less than the configured lowest rate (the figure
    /// is [`Navigator::scan_rate_percent`]).
    LowScanRate,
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
            StopReason::Late(sensor) => write!(f, "{sensor} are late (older than the age limit)"),
            StopReason::AheadOfClock(sensor) => {
                write!(f, "{sensor} are stamped ahead of the clock")
            }
            StopReason::LowScanRate => f.write_str("scans arrive below the lowest rate"),
            StopReason::FrozenScan(Staleness::RepeatedStamp) => {
                f.write_str("scans are frozen (the sensor time stamp does not advance)")
            }
            StopReason::FrozenScan(Staleness::BackwardStamp) => {
                f.write_str("scans are frozen (the sensor time stamp went backwards)")
            }
            StopReason::FrozenScan(Staleness::IdenticalRanges) => {
                f.write_str("scans are frozen (identical returns while moving)")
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
    /// The LiDAR's clock mapped onto the navigator's (kept across resets: it
    /// belongs to the link, not to the run).
    sensor_clock: SensorClock,
    scan_rate: ScanRate,
    /// Why the newest sample of each sensor was refused by age, until one is
    /// taken.
    scan_age_refusal: Option<StopReason>,
    /// Stopped for stale or late scans: the next scan must be younger than
    /// half the age limit to drive again.
    awaiting_fresh_scan: bool,
    gyro_age_refusal: Option<StopReason>,
    odometry_age_refusal: Option<StopReason>,
    speed: f32,
    command: DriveCommand,
    /// When the data of the newest new scan were taken (not when it arrived).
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

/// Judges the age at `now` of data taken at `taken`: `None` when it is within
/// `limit_us` (a stamp up to `limit_us` ahead of `now` is a device that read
/// its clock after the caller did), else why not.
fn age_refusal(sensor: Sensor, now: Instant, taken: Instant, limit_us: u64) -> Option<StopReason> {
    match now.micros_since(taken) {
        Some(age) if age > limit_us => Some(StopReason::Late(sensor)),
        Some(_) => None,
        None => match taken.micros_since(now) {
            Some(ahead) if ahead > limit_us => Some(StopReason::AheadOfClock(sensor)),
            _ => None,
        },
    }
}

/// Takes up to [`MAX_SAMPLES_PER_POLL`] samples from `next`: a sample within
/// `limit_us` of `now` goes to `take`, an older one (or one stamped further
/// ahead) is left out and `refusal` says why until a good one comes. A drive
/// command `take` returns (the pilot's answer to the sample) becomes
/// `command`. Returns the kind of the device's error, which ends the reading.
fn drain_samples<E: crate::error::Error>(
    sensor: Sensor,
    now: Instant,
    limit_us: u64,
    refusal: &mut Option<StopReason>,
    command: &mut DriveCommand,
    mut next: impl FnMut() -> Result<Option<crate::sample::Sample>, E>,
    mut take: impl FnMut(crate::sample::Sample) -> Option<DriveCommand>,
) -> Option<ErrorKind> {
    for _ in 0..MAX_SAMPLES_PER_POLL {
        match next() {
            Ok(Some(s)) => {
                *refusal = age_refusal(sensor, now, s.stamp, limit_us);
                if refusal.is_none() {
                    if let Some(c) = take(s) {
                        *command = c;
                    }
                }
            }
            Ok(None) => return None,
            Err(e) => return Some(e.kind()),
        }
    }
    None
}

fn older_than(now: Instant, then: Option<Instant>, timeout_us: u64) -> bool {
    match then {
        // A stamp a little ahead (clock skew) counts as fresh; one further
        // ahead than the timeout says the clock stepped back since, and
        // data from before the step cannot be judged: stale.
        Some(t) => match now.micros_since(t) {
            Some(age) => age > timeout_us,
            None => t.micros_since(now).is_some_and(|ahead| ahead > timeout_us),
        },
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
            sensor_clock: SensorClock::new(config.clock_drift_ppm),
            scan_rate: ScanRate::new(),
            scan_age_refusal: None,
            awaiting_fresh_scan: false,
            gyro_age_refusal: None,
            odometry_age_refusal: None,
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

    /// The timeouts in use.
    pub fn config(&self) -> NavigatorConfig {
        self.config
    }

    /// Changes the timeouts and the scan period (a LiDAR whose rate is
    /// learnt after the start); the judges of scan freshness and scan rate
    /// start again.
    pub fn set_config(&mut self, config: NavigatorConfig) {
        self.config = config;
        self.freshness = ScanFreshness::new(config.scan_period_us, config.identical_scans_limit);
        self.scan_rate.clear();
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
        self.scan_rate.clear();
        self.scan_age_refusal = None;
        self.awaiting_fresh_scan = false;
        self.gyro_age_refusal = None;
        self.odometry_age_refusal = None;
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
        let limit_us = self.config.motion_timeout_us;
        let gyro = drain_samples(
            Sensor::Gyro,
            now,
            limit_us,
            &mut self.gyro_age_refusal,
            &mut self.command,
            || self.gyro.poll_yaw_rate(),
            |s| {
                let command = self.pilot.on_yaw_rate(s.stamp, s.value).ok()?;
                self.last_gyro = Some(s.stamp);
                command
            },
        );
        if let Some(k) = gyro {
            error.get_or_insert(NavigatorError::Gyro(k));
        }
        let odometry = drain_samples(
            Sensor::Odometry,
            now,
            limit_us,
            &mut self.odometry_age_refusal,
            &mut self.command,
            || self.odometry.poll_speed(),
            |s| {
                let command = self.pilot.on_speed(s.stamp, s.value).ok()?;
                self.last_odometry = Some(s.stamp);
                self.speed = s.value;
                command
            },
        );
        if let Some(k) = odometry {
            error.get_or_insert(NavigatorError::Odometry(k));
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
                    let arrival = self.scan.stamp;
                    let age_at_arrival = match self.scan.sensor_stamp {
                        Some(stamp) => self.sensor_clock.observe(stamp, arrival),
                        None => 0,
                    };
                    let taken =
                        Instant::from_micros(arrival.as_micros().saturating_sub(age_at_arrival));
                    let c = self.config;
                    self.scan_rate.record(arrival, c.scan_timeout_us);
                    let limit_us = if self.awaiting_fresh_scan {
                        c.max_scan_age_us / 2
                    } else {
                        c.max_scan_age_us
                    };
                    self.scan_age_refusal = age_refusal(Sensor::Lidar, now, taken, limit_us);
                    let pilot = if self.scan_age_refusal.is_none() {
                        self.pilot.on_scan(&self.scan).ok()
                    } else {
                        None
                    };
                    if let Some(p) = pilot {
                        self.last_scan = Some(taken);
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
                // A LiDAR that failed (a lost connection, a power cycle) may
                // come back with another clock: its offset is learnt again.
                self.sensor_clock.reset();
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
        let rate = self.scan_rate.percent_of(c.scan_period_us);
        let stopped = if let Some(e) = error {
            Some(StopReason::DeviceError(e.kind()))
        } else if let Some(refusal) = self.scan_age_refusal {
            Some(refusal)
        } else if self.rejected == Some(Staleness::IdenticalRanges) {
            Some(StopReason::FrozenScan(Staleness::IdenticalRanges))
        } else if self.last_scan.is_none() {
            Some(StopReason::NoScanYet)
        } else if older_than(now, self.last_scan, c.scan_timeout_us) {
            Some(match self.rejected {
                Some(why) => StopReason::FrozenScan(why),
                None => StopReason::StaleScan,
            })
        } else if rate.is_some_and(|p| p < c.min_scan_rate_percent) {
            Some(StopReason::LowScanRate)
        } else if let Some(refusal) = self.gyro_age_refusal.or(self.odometry_age_refusal) {
            Some(refusal)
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

        if matches!(
            stopped,
            Some(StopReason::StaleScan | StopReason::Late(Sensor::Lidar))
        ) {
            self.awaiting_fresh_scan = true;
        } else if self.scan_age_refusal.is_none() && scanned {
            self.awaiting_fresh_scan = false;
        }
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

    /// How old the data of the newest new scan are at `now`, microseconds
    /// (`None` before the first one since start or reset, or while its
    /// stamp lies ahead of `now`).
    pub fn scan_age_us(&self, now: Instant) -> Option<u64> {
        self.last_scan.and_then(|t| now.micros_since(t))
    }

    /// The rate of new scans over the last [`RATE_WINDOW`](crate::scan_rate::RATE_WINDOW) of them, percent
    /// of the configured rate (`None` until that many have arrived).
    pub fn scan_rate_percent(&self) -> Option<u32> {
        self.scan_rate.percent_of(self.config.scan_period_us)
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
mod tests;
