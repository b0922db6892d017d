//! `row-follow drive --config FILE`: the real robot.
//!
//! Safety, in order of what happens:
//! - both motor outputs are opened at neutral (VESC safe start) before
//!   anything else, and stay neutral through the gyro's bias estimation;
//! - the navigator commands neutral whenever scans or odometry are older than
//!   the timeout, invalid, or a device fails, and drives again only on fresh
//!   valid data;
//! - SIGINT/SIGTERM end the loop with neutral written;
//! - a panic unwinds through the PWM outputs, whose `Drop` writes neutral.
//!   (A `kill -9` cannot be caught: the VESC's own 1 s input timeout is then
//!   the last line of defence; the systemd unit in `deploy/` runs
//!   `row-follow neutral` after any exit.)
//!
//! With a `[field]` table in the configuration the navigator runs the field
//! layer around the pipeline instead of the pipeline alone: lane after lane
//! with headland turns, the same safety rules in every field state, a stop
//! at the end of the field. The info line then ends with the field state.
//!
//! `--motors off` (observe mode) runs everything the same way — devices,
//! pipeline, navigator, recording, live view — but the drive between the
//! navigator and the outputs writes neutral whatever it is asked
//! ([`GatedDrive`]); the info line and the live view show the command the
//! robot would have been given.

use std::cell::RefCell;
use std::io::{Seek, Write};
use std::path::PathBuf;
use std::rc::Rc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use row_core::{DriveCommand, Instant, Pilot, Scan, UST10LX_BEAMS};
use row_hal::{Drive, ErrorType, Gyro, Lidar, Navigator, PwmDrive, Tick, WheelOdometry};

use crate::config::{self, DriveConfig};
use crate::devices::{
    Bno055Gyro, Clock, HallEncoders, MonotonicClock, NetworkLidar, Optional, SysfsPwm,
};
use crate::record::tap::{
    record_tick, RecordingGyro, RecordingLidar, RecordingOdometry, SharedRecorder,
};
use crate::record::{RecordCompression, Recorder, RecorderOptions, RunInfo};
use crate::scip::ClientConfig;

use super::live::{LiveFrame, LiveOptions, LiveView};
use super::output::{note, Out};
use super::{stop_signal, CliError};

/// Arguments of `drive`.
#[derive(clap::Args, Debug)]
pub struct DriveArgs {
    /// Drive configuration (TOML): devices, geometry, pipeline, gains, timeouts.
    #[arg(long, value_name = "FILE")]
    pub config: PathBuf,
    /// Record scans, gyro, odometry, commands and estimates as MCAP (ROS 2
    /// messages, lz4 chunks: the cheapest to write on a Pi).
    #[arg(long, value_name = "FILE.mcap")]
    pub record: Option<PathBuf>,
    /// `off`: observe mode. Everything runs, but both motor outputs stay at
    /// neutral; the info line shows what would be commanded.
    #[arg(long, value_enum, default_value_t = Motors::On)]
    pub motors: Motors,
    /// Serve a read-only live view (Foxglove WebSocket protocol) on ADDR,
    /// e.g. 0.0.0.0:8765. No authentication: the robot's own network only.
    #[arg(long, value_name = "ADDR")]
    pub live: Option<std::net::SocketAddr>,
}

/// Whether the drive command reaches the motors.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Motors {
    /// The motors get the navigator's command.
    On,
    /// Observe mode: both outputs held at neutral.
    Off,
}

/// What `drive` does besides driving.
#[derive(Clone, Debug)]
pub struct DriveOptions {
    /// Record to this MCAP file.
    pub record: Option<PathBuf>,
    /// Motors on, or observe mode.
    pub motors: Motors,
    /// Serve the live view here.
    pub live: Option<std::net::SocketAddr>,
    /// Set (by SIGUSR1) when an operator has put the robot down where it
    /// should be and wants it to go on: after a failed headland turn, at the
    /// start of the lane it was turning into; in a row, in the row it was in
    /// (a turn under way and the end of the field are left as they are). The
    /// loop clears it.
    pub resume: Option<Arc<AtomicBool>>,
}

/// A drive whose commands reach the motors only with [`Motors::On`]; with
/// [`Motors::Off`] every command, whatever it is, is written as neutral,
/// and the last one asked for is kept ([`would_command`](Self::would_command)).
/// The setting is fixed at construction.
#[derive(Debug)]
pub struct GatedDrive<D> {
    inner: D,
    motors: Motors,
    would: DriveCommand,
}

impl<D> GatedDrive<D> {
    /// Wraps `inner`.
    pub fn new(inner: D, motors: Motors) -> Self {
        GatedDrive {
            inner,
            motors,
            would: DriveCommand::STOP,
        }
    }

    /// Whether commands reach the motors.
    pub fn motors(&self) -> Motors {
        self.motors
    }

    /// The last command asked for (`STOP` after neutral).
    pub fn would_command(&self) -> DriveCommand {
        self.would
    }

    /// The wrapped drive.
    pub fn into_inner(self) -> D {
        self.inner
    }
}

impl<D: Drive> ErrorType for GatedDrive<D> {
    type Error = D::Error;
}

impl<D: Drive> Drive for GatedDrive<D> {
    fn drive(&mut self, command: DriveCommand) -> Result<(), Self::Error> {
        self.would = command;
        match self.motors {
            Motors::On => self.inner.drive(command),
            Motors::Off => self.inner.neutral(),
        }
    }

    fn neutral(&mut self) -> Result<(), Self::Error> {
        self.would = DriveCommand::STOP;
        self.inner.neutral()
    }
}

/// A LiDAR whose newest scan is copied for the live view.
struct ScanTap<L> {
    inner: L,
    last: Option<Rc<RefCell<Box<Scan<UST10LX_BEAMS>>>>>,
}

impl<L: ErrorType> ErrorType for ScanTap<L> {
    type Error = L::Error;
}

impl<L: Lidar<UST10LX_BEAMS>> Lidar<UST10LX_BEAMS> for ScanTap<L> {
    fn poll_scan(&mut self, scan: &mut Scan<UST10LX_BEAMS>) -> Result<bool, Self::Error> {
        let fresh = self.inner.poll_scan(scan)?;
        if fresh {
            if let Some(last) = &self.last {
                (**last.borrow_mut()).clone_from(scan);
            }
        }
        Ok(fresh)
    }
}

/// Runs `drive` until SIGINT or SIGTERM.
pub fn run(args: &DriveArgs) -> Result<(), CliError> {
    let cfg = config::load(&args.config).map_err(|e| CliError::BadInput(e.to_string()))?;
    for w in &cfg.warnings {
        note(format_args!("warning: {w}"));
    }
    let stop = stop_signal::install()?;
    let options = DriveOptions {
        record: args.record.clone(),
        motors: args.motors,
        live: args.live,
        resume: Some(stop_signal::install_resume()?),
    };
    drive(&cfg, &stop, &options)
}

/// Odometry that wants to know the wheel command (hall sensors on one line
/// give no direction: the command's sign is taken).
trait TakesCommand {
    fn set_command(&mut self, command: DriveCommand);
}

impl TakesCommand for Optional<HallEncoders> {
    fn set_command(&mut self, command: DriveCommand) {
        if let Some(enc) = self.as_mut() {
            enc.set_command(command);
        }
    }
}

impl<O: TakesCommand, W: Write + Seek> TakesCommand for RecordingOdometry<O, W> {
    fn set_command(&mut self, command: DriveCommand) {
        self.inner.set_command(command);
    }
}

/// The row estimate of the info line: the follower's last step, or why
/// there is none. In the headland the follower sees no rows, so an
/// estimate from the lane left behind is not shown as if it were current.
fn estimate_text(t: &Tick) -> String {
    match t.step {
        Some(s) => {
            let e = s.report.estimate.state;
            let m = s.report.measurement;
            format!(
                "d_left {:.3} m{} d_right {:.3} m{} heading {:+.1}°",
                e.d_left,
                if m.valid_left { "" } else { "*" },
                e.d_right,
                if m.valid_right { "" } else { "*" },
                e.heading.to_degrees()
            )
        }
        None if t.state.in_headland() => "no row estimate in the headland".into(),
        None => "no new scan".into(),
    }
}

/// Scan rate, data age and the last tick, for the info line.
struct Stats {
    scans: u32,
    /// How old the newest new scan's data are, ms (by the sensor's clock).
    scan_age_ms: Option<u64>,
    last: Option<Tick>,
}

fn info_line(now: Instant, stats: &Stats, seconds: f32, motors: Motors) -> String {
    let rate = stats.scans as f32 / seconds.max(1e-3);
    let Some(t) = stats.last else {
        return format!(
            "t {:.1} s | {rate:.1} scans/s | waiting for the first scan",
            now.as_micros() as f64 * 1e-6
        );
    };
    let state = match t.stopped {
        None => "driving".to_string(),
        Some(reason) => format!("stopped: {reason}"),
    };
    let estimate = estimate_text(&t);
    let age = stats.scan_age_ms.map_or_else(
        || "data age unknown".to_string(),
        |a| format!("data {a} ms old"),
    );
    let verb = match motors {
        Motors::On => "",
        Motors::Off => "would command ",
    };
    let tail = match motors {
        Motors::On => "",
        Motors::Off => " | motors off",
    };
    // Whole-field mode adds where in the field the robot is.
    let field = t
        .state
        .of_field()
        .map(|f| format!(" | {f}"))
        .unwrap_or_default();
    format!(
        "{rate:.1} scans/s | {age} | {estimate} | {verb}v {:.2} m/s ω {:+.2} rad/s | {state}{tail}{field}",
        t.command.speed, t.command.yaw_rate
    )
}

/// The drive loop on the devices `cfg` names, until `stop` is set, with the
/// recording, observe mode and live view of `options`.
pub fn drive(cfg: &DriveConfig, stop: &AtomicBool, options: &DriveOptions) -> Result<(), CliError> {
    let clock = MonotonicClock;
    let open_pwm = |c: &crate::devices::SysfsPwmConfig| {
        SysfsPwm::open(c)
            .map_err(|e| CliError::Runtime(format!("cannot open the motor output: {e}")))
    };
    // Motors first, at neutral.
    let left = open_pwm(&cfg.motors.left)?;
    let right = open_pwm(&cfg.motors.right)?;
    let drive = GatedDrive::new(
        PwmDrive::new(
            left,
            right,
            cfg.mixer,
            cfg.motors.left_ppm,
            cfg.motors.right_ppm,
        ),
        options.motors,
    );
    if options.motors == Motors::Off {
        note(
            "motors off: both outputs stay at neutral, the info line shows what would be commanded",
        );
    }

    let gyro = match &cfg.imu {
        Some(imu) => {
            note("estimating the gyro bias, keep the robot still");
            let g = Bno055Gyro::open(imu, clock)
                .map_err(|e| CliError::Runtime(format!("cannot start the BNO055: {e}")))?;
            Optional::Present(g)
        }
        None => Optional::Absent,
    };
    let encoders = match &cfg.encoders {
        Some(enc) => Optional::Present(
            HallEncoders::open(enc)
                .map_err(|e| CliError::Runtime(format!("cannot open the wheel encoders: {e}")))?,
        ),
        None => Optional::Absent,
    };
    let mut client = ClientConfig::new(cfg.lidar.address);
    client.connect_timeout = cfg.lidar.connect_timeout;
    let lidar = NetworkLidar::spawn(client, clock)
        .map_err(|e| CliError::Runtime(format!("cannot start the LiDAR reader: {e}")))?;
    let field = cfg
        .build_field_follower()
        .map_err(|e| CliError::BadInput(e.to_string()))?;
    let live = match options.live {
        Some(addr) => {
            let options = LiveOptions {
                max_clients: cfg.live_clients,
            };
            let view = LiveView::start_with(addr, cfg.follower.finder, options)
                .map_err(|e| CliError::Runtime(e.to_string()))?;
            note(format_args!(
                "live view on ws://{} (Foxglove WebSocket; no authentication: robot network only)",
                view.local_addr()
            ));
            let last = Rc::new(RefCell::new(Box::new(Scan::empty(
                row_core::BeamGeometry::UST10LX,
            ))));
            Some((view, last))
        }
        None => None,
    };
    let lidar = ScanTap {
        inner: lidar,
        last: live.as_ref().map(|(_, last)| Rc::clone(last)),
    };
    let devices = Devices {
        lidar,
        gyro,
        encoders,
        drive,
    };
    match field {
        Some(field) => {
            note(format_args!(
                "field mode: {} lane(s), the field layer turns in the headland",
                field.planned_lanes()
            ));
            drive_with(field, devices, cfg, stop, options, live)
        }
        None => {
            // Built only when there is no field layer to own it.
            let follower = cfg
                .build_follower()
                .map_err(|e| CliError::BadInput(e.to_string()))?;
            drive_with(follower, devices, cfg, stop, options, live)
        }
    }
}

/// The opened devices, for [`drive_with`].
struct Devices<L, G, O, D> {
    lidar: L,
    gyro: G,
    encoders: O,
    drive: GatedDrive<D>,
}

/// The drive loop with `pilot` (the follower, or the field layer around it)
/// on `devices`, recording if asked.
fn drive_with<P, L, G, O, D>(
    pilot: P,
    devices: Devices<L, G, O, D>,
    cfg: &DriveConfig,
    stop: &AtomicBool,
    options: &DriveOptions,
    mut live: Option<(LiveView, SharedScan)>,
) -> Result<(), CliError>
where
    P: Pilot<UST10LX_BEAMS>,
    L: Lidar<UST10LX_BEAMS>,
    G: Gyro,
    O: WheelOdometry + TakesCommand,
    D: Drive,
{
    let Devices {
        lidar,
        gyro,
        encoders,
        drive,
    } = devices;
    let Some(path) = options.record.as_deref() else {
        let mut nav = Navigator::new(pilot, lidar, gyro, encoders, drive, cfg.navigator);
        let result = run_loop(&mut nav, cfg, stop, options, live.as_mut(), |_, _| {});
        report_live(live.as_ref(), cfg);
        return result;
    };
    let info = RunInfo {
        pipeline: cfg.pipeline.as_str().to_string(),
        lane_width: cfg.follower.finder.nominal_lane_width,
        speed: cfg.follower.speed,
        source: match options.motors {
            Motors::On => "drive".into(),
            Motors::Off => "drive --motors off".into(),
        },
    };
    let record_options = RecorderOptions {
        compression: RecordCompression::Lz4,
        ..RecorderOptions::default()
    };
    let recorder = Recorder::create(path, record_options, &info)
        .map_err(|e| CliError::Runtime(format!("cannot record to {}: {e}", path.display())))?;
    let shared: SharedRecorder<_> = Rc::new(RefCell::new(recorder));
    let mut nav = Navigator::new(
        pilot,
        RecordingLidar::new(lidar, Rc::clone(&shared)),
        RecordingGyro::new(gyro, Rc::clone(&shared)),
        RecordingOdometry::new(encoders, Rc::clone(&shared)),
        drive,
        cfg.navigator,
    );
    let result = run_loop(&mut nav, cfg, stop, options, live.as_mut(), |now, tick| {
        record_tick(&shared, now, tick)
    });
    drop(nav);
    report_live(live.as_ref(), cfg);
    let recorder = Rc::try_unwrap(shared)
        .map_err(|_| CliError::Runtime("the recorder is still in use".into()))?
        .into_inner();
    match recorder.finish() {
        Ok(stats) => note(format_args!("recorded {stats:?} to {}", path.display())),
        Err(e) => note(format_args!(
            "the recording {} is incomplete: {e}",
            path.display()
        )),
    }
    result
}

/// The live view's share of the loop, at exit.
fn report_live(live: Option<&(LiveView, SharedScan)>, cfg: &DriveConfig) {
    if let Some((view, _)) = live {
        let period = Duration::from_secs_f32(1.0 / cfg.lidar.rate_hz.max(1.0));
        note(view.cost().summary(period));
    }
}

/// The newest scan, shared between the [`ScanTap`] and the loop.
type SharedScan = Rc<RefCell<Box<Scan<UST10LX_BEAMS>>>>;

/// Polls the navigator every millisecond until `stop`, with the info line and
/// stop/resume messages; an operator's resume (`options.resume`) restarts the pilot
/// ([`Navigator::resume`]); `after` sees every tick. Ends with neutral.
fn run_loop<L, G, O, D, P>(
    nav: &mut Navigator<L, G, O, GatedDrive<D>, UST10LX_BEAMS, P>,
    cfg: &DriveConfig,
    stop: &AtomicBool,
    options: &DriveOptions,
    mut live: Option<&mut (LiveView, SharedScan)>,
    mut after: impl FnMut(Instant, &Tick),
) -> Result<(), CliError>
where
    L: Lidar<UST10LX_BEAMS>,
    G: Gyro,
    O: WheelOdometry + TakesCommand,
    D: Drive,
    P: Pilot<UST10LX_BEAMS>,
{
    let resume = options.resume.as_deref();
    let motors = nav.drive_mut().motors();
    let clock = MonotonicClock;
    nav.start(clock.now())
        .map_err(|e| CliError::Runtime(format!("cannot command neutral: {e:?}")))?;
    note(format_args!(
        "{} with {} (LiDAR {}), stop with Ctrl-C",
        match motors {
            Motors::On => "driving",
            Motors::Off => "observing",
        },
        cfg.pipeline,
        cfg.lidar.address
    ));
    // The info line is for a person watching: if stdout goes away (or fails)
    // the robot drives on and the lines are dropped.
    let mut info = Out::new(std::io::stdout(), "stdout");
    let interval_us = cfg.info_interval.as_micros().max(1) as u64;
    let mut next_info = clock.now().plus_micros(interval_us);
    let mut stats = Stats {
        scans: 0,
        scan_age_ms: None,
        last: None,
    };
    let mut last_stop: Option<row_hal::StopReason> = None;
    while !stop.load(Ordering::Relaxed) {
        let now = clock.now();
        if resume.is_some_and(|r| r.swap(false, Ordering::Relaxed)) {
            match nav.resume(now) {
                Ok(true) => {
                    note(format_args!(
                        "operator: resumed ({}), neutral until fresh data",
                        nav.pilot().state()
                    ));
                    // As after a start: the next fresh data resume driving.
                    last_stop = Some(row_hal::StopReason::NoScanYet);
                }
                Ok(false) => note(format_args!(
                    "operator: nothing to resume ({})",
                    nav.pilot().state()
                )),
                Err(e) => note(format_args!("operator: resume failed: {e:?}")),
            }
        }
        let tick = nav.poll(now);
        nav.odometry_mut().set_command(tick.command);
        after(now, &tick);
        if let Some((view, last)) = live.as_deref_mut() {
            let scan = last.borrow();
            view.publish(&LiveFrame {
                scan: tick.scanned.then_some(&**scan),
                step: tick.step.as_ref(),
                command: tick.command,
                stopped: tick.stopped,
                motors_on: motors == Motors::On,
            });
        }
        if tick.scanned {
            stats.scans += 1;
        }
        stats.scan_age_ms = nav.scan_age_us(now).map(|a| a / 1000);
        if tick.stopped != last_stop {
            match tick.stopped {
                Some(reason) => note(format_args!("neutral: {reason}")),
                None if motors == Motors::Off => note("fresh valid data, would drive (motors off)"),
                None => note("fresh valid data, driving"),
            }
            last_stop = tick.stopped;
        }
        if tick.step.is_some() || stats.last.is_none() {
            stats.last = Some(tick);
        } else if let Some(last) = stats.last.as_mut() {
            last.command = tick.command;
            last.stopped = tick.stopped;
            last.state = tick.state;
            // A scan the follower did not process (a headland phase): its
            // last estimate is of rows no longer followed.
            if tick.scanned {
                last.step = None;
            }
        }
        if now >= next_info {
            let _ = info.line(info_line(now, &stats, interval_us as f32 * 1e-6, motors));
            stats.scans = 0;
            next_info = now.plus_micros(interval_us);
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    let result = nav.stop();
    note("stopped, motors neutral");
    result.map_err(|e| CliError::Runtime(format!("could not command neutral at exit: {e:?}")))
}

#[cfg(test)]
mod tests {
    use super::*;
    use embedded_hal::pwm::{ErrorType as PwmErrorType, SetDutyCycle};
    use row_hal::{PpmMapping, PpmSettings, SkidSteerMixer};

    /// A PWM channel that keeps every duty written (one step per µs).
    #[derive(Clone, Default)]
    struct Logged(Rc<RefCell<Vec<u16>>>);

    impl PwmErrorType for Logged {
        type Error = core::convert::Infallible;
    }

    impl SetDutyCycle for Logged {
        fn max_duty_cycle(&self) -> u16 {
            20_000
        }
        fn set_duty_cycle(&mut self, duty: u16) -> Result<(), Self::Error> {
            self.0.borrow_mut().push(duty);
            Ok(())
        }
    }

    fn gated(motors: Motors) -> (GatedDrive<PwmDrive<Logged, Logged>>, Logged, Logged) {
        let (l, r) = (Logged::default(), Logged::default());
        let ppm = PpmMapping::new(PpmSettings::default()).unwrap();
        let drive = PwmDrive::new(l.clone(), r.clone(), SkidSteerMixer::default(), ppm, ppm);
        (GatedDrive::new(drive, motors), l, r)
    }

    const COMMANDS: [DriveCommand; 4] = [
        DriveCommand {
            speed: 0.7,
            yaw_rate: 0.0,
        },
        DriveCommand {
            speed: 1.2,
            yaw_rate: 3.0,
        },
        DriveCommand {
            speed: -1.0,
            yaw_rate: -2.0,
        },
        DriveCommand {
            speed: f32::NAN,
            yaw_rate: f32::INFINITY,
        },
    ];

    #[test]
    fn motors_off_writes_neutral_whatever_it_is_asked_and_keeps_the_command() {
        let (mut d, l, r) = gated(Motors::Off);
        for c in COMMANDS {
            d.drive(c).unwrap();
            assert_eq!(d.would_command().speed.to_bits(), c.speed.to_bits());
        }
        d.neutral().unwrap();
        assert_eq!(d.would_command(), DriveCommand::STOP);
        for side in [l, r] {
            let written = side.0.borrow();
            assert_eq!(written.len(), COMMANDS.len() + 1);
            assert!(written.iter().all(|d| *d == 1_500), "{written:?}");
        }
    }

    #[test]
    fn motors_on_passes_the_command_through() {
        let (mut d, l, _) = gated(Motors::On);
        d.drive(COMMANDS[0]).unwrap();
        assert_eq!(d.would_command(), COMMANDS[0]);
        // 0.7 m/s of 1.2 m/s full scale: 1.5 ms + 0.29 ms.
        assert_eq!(l.0.borrow().as_slice(), [1_792]);
    }

    #[test]
    fn the_info_line_shows_no_row_estimate_in_the_headland() {
        use row_core::field::{FieldState, TurnSide, TurnStep};
        use row_core::PilotState;
        let tick = Tick {
            command: COMMANDS[0],
            stopped: None,
            step: None,
            error: None,
            scanned: true,
            state: PilotState::Headland {
                turn: Some(TurnStep {
                    lanes: 2,
                    side: TurnSide::Left,
                }),
                phase: FieldState::Across,
            },
            event: None,
        };
        let line_of = |last: Tick| {
            let stats = Stats {
                scans: 40,
                scan_age_ms: Some(12),
                last: Some(last),
            };
            info_line(Instant::from_millis(5_000), &stats, 1.0, Motors::On)
        };
        let line = line_of(tick);
        assert!(line.contains("no row estimate in the headland"), "{line}");
        assert!(line.contains("40.0 scans/s | data 12 ms old |"), "{line}");
        assert!(line.ends_with("| driving | turning 2L (across)"), "{line}");
        let line = line_of(Tick {
            state: PilotState::InRow { lane: 3, lanes: 10 },
            ..tick
        });
        assert!(line.contains("no new scan"), "{line}");
        assert!(line.ends_with("in row 3/10"), "{line}");
    }
}
