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
//!   the last line of defence.)

use std::cell::RefCell;
use std::io::{Seek, Write};
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use row_core::{DriveCommand, Instant, UST10LX_BEAMS};
use row_hal::{Drive, Gyro, Lidar, Navigator, PwmDrive, Tick, WheelOdometry};

use crate::config::{self, DriveConfig};
use crate::devices::{
    Bno055Gyro, Clock, HallEncoders, MonotonicClock, NetworkLidar, Optional, SysfsPwm,
};
use crate::record::tap::{
    record_tick, RecordingGyro, RecordingLidar, RecordingOdometry, SharedRecorder,
};
use crate::record::{RecordCompression, Recorder, RecorderOptions, RunInfo};
use crate::scip::ClientConfig;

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
}

/// Runs `drive` until SIGINT or SIGTERM.
pub fn run(args: &DriveArgs) -> Result<(), CliError> {
    let cfg = config::load(&args.config).map_err(|e| CliError::BadInput(e.to_string()))?;
    for w in &cfg.warnings {
        note(format_args!("warning: {w}"));
    }
    let stop = stop_signal::install()?;
    drive(&cfg, &stop, args.record.as_deref())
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

/// Scan rate and the last tick, for the info line.
struct Stats {
    scans: u32,
    last: Option<Tick>,
}

fn info_line(now: Instant, stats: &Stats, seconds: f32) -> String {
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
    let estimate = t
        .step
        .map(|s| {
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
        })
        .unwrap_or_else(|| "no new scan".into());
    format!(
        "{rate:.1} scans/s | {estimate} | v {:.2} m/s ω {:+.2} rad/s | {state}",
        t.command.speed, t.command.yaw_rate
    )
}

/// The drive loop on the devices `cfg` names, until `stop` is set; records to
/// `record` if given.
pub fn drive(cfg: &DriveConfig, stop: &AtomicBool, record: Option<&Path>) -> Result<(), CliError> {
    let clock = MonotonicClock;
    let open_pwm = |c: &crate::devices::SysfsPwmConfig| {
        SysfsPwm::open(c)
            .map_err(|e| CliError::Runtime(format!("cannot open the motor output: {e}")))
    };
    // Motors first, at neutral.
    let left = open_pwm(&cfg.motors.left)?;
    let right = open_pwm(&cfg.motors.right)?;
    let drive = PwmDrive::new(
        left,
        right,
        cfg.mixer,
        cfg.motors.left_ppm,
        cfg.motors.right_ppm,
    );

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
    let follower = cfg
        .build_follower()
        .map_err(|e| CliError::BadInput(e.to_string()))?;
    let Some(path) = record else {
        let mut nav = Navigator::new(follower, lidar, gyro, encoders, drive, cfg.navigator);
        return run_loop(&mut nav, cfg, stop, |_, _| {});
    };
    let info = RunInfo {
        pipeline: cfg.pipeline.as_str().to_string(),
        lane_width: cfg.follower.finder.nominal_lane_width,
        speed: cfg.follower.speed,
        source: "drive".into(),
    };
    let options = RecorderOptions {
        compression: RecordCompression::Lz4,
        ..RecorderOptions::default()
    };
    let recorder = Recorder::create(path, options, &info)
        .map_err(|e| CliError::Runtime(format!("cannot record to {}: {e}", path.display())))?;
    let shared: SharedRecorder<_> = Rc::new(RefCell::new(recorder));
    let mut nav = Navigator::new(
        follower,
        RecordingLidar::new(lidar, Rc::clone(&shared)),
        RecordingGyro::new(gyro, Rc::clone(&shared)),
        RecordingOdometry::new(encoders, Rc::clone(&shared)),
        drive,
        cfg.navigator,
    );
    let result = run_loop(&mut nav, cfg, stop, |now, tick| {
        record_tick(&shared, now, tick)
    });
    drop(nav);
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

/// Polls the navigator every millisecond until `stop`, with the info line and
/// stop/resume messages; `after` sees every tick. Ends with neutral.
fn run_loop<L, G, O, D>(
    nav: &mut Navigator<L, G, O, D>,
    cfg: &DriveConfig,
    stop: &AtomicBool,
    mut after: impl FnMut(Instant, &Tick),
) -> Result<(), CliError>
where
    L: Lidar<UST10LX_BEAMS>,
    G: Gyro,
    O: WheelOdometry + TakesCommand,
    D: Drive,
{
    let clock = MonotonicClock;
    nav.start(clock.now())
        .map_err(|e| CliError::Runtime(format!("cannot command neutral: {e:?}")))?;
    note(format_args!(
        "driving with {} (LiDAR {}), stop with Ctrl-C",
        cfg.pipeline, cfg.lidar.address
    ));
    // The info line is for a person watching: if stdout goes away (or fails)
    // the robot drives on and the lines are dropped.
    let mut info = Out::new(std::io::stdout(), "stdout");
    let interval_us = cfg.info_interval.as_micros().max(1) as u64;
    let mut next_info = clock.now().plus_micros(interval_us);
    let mut stats = Stats {
        scans: 0,
        last: None,
    };
    let mut last_stop: Option<row_hal::StopReason> = None;
    while !stop.load(Ordering::Relaxed) {
        let now = clock.now();
        let tick = nav.poll(now);
        nav.odometry_mut().set_command(tick.command);
        after(now, &tick);
        if tick.step.is_some() {
            stats.scans += 1;
        }
        if tick.stopped != last_stop {
            match tick.stopped {
                Some(reason) => note(format_args!("neutral: {reason}")),
                None => note("fresh valid data, driving"),
            }
            last_stop = tick.stopped;
        }
        if tick.step.is_some() || stats.last.is_none() {
            stats.last = Some(tick);
        } else if let Some(last) = stats.last.as_mut() {
            last.command = tick.command;
            last.stopped = tick.stopped;
        }
        if now >= next_info {
            let _ = info.line(info_line(now, &stats, interval_us as f32 * 1e-6));
            stats.scans = 0;
            next_info = now.plus_micros(interval_us);
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    let result = nav.stop();
    note("stopped, motors neutral");
    result.map_err(|e| CliError::Runtime(format!("could not command neutral at exit: {e:?}")))
}
