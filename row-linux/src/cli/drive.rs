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

use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::time::Duration;

use row_core::Instant;
use row_hal::{Navigator, PwmDrive, Tick};

use crate::config::{self, DriveConfig};
use crate::devices::{
    Bno055Gyro, Clock, HallEncoders, MonotonicClock, NetworkLidar, Optional, SysfsPwm,
};
use crate::scip::ClientConfig;

use super::{stop_signal, CliError};

/// Arguments of `drive`.
#[derive(clap::Args, Debug)]
pub struct DriveArgs {
    /// Drive configuration (TOML): devices, geometry, pipeline, gains, timeouts.
    #[arg(long, value_name = "FILE")]
    pub config: PathBuf,
}

/// Runs `drive` until SIGINT or SIGTERM.
pub fn run(args: &DriveArgs) -> Result<(), CliError> {
    let cfg = config::load(&args.config).map_err(|e| CliError::BadInput(e.to_string()))?;
    for w in &cfg.warnings {
        eprintln!("row-follow: warning: {w}");
    }
    let stop = stop_signal::install()?;
    drive(&cfg, &stop)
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

/// The drive loop on the devices `cfg` names, until `stop` is set.
pub fn drive(cfg: &DriveConfig, stop: &std::sync::atomic::AtomicBool) -> Result<(), CliError> {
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
            eprintln!("row-follow: estimating the gyro bias, keep the robot still");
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
    let mut nav = Navigator::new(follower, lidar, gyro, encoders, drive, cfg.navigator);
    nav.start(clock.now())
        .map_err(|e| CliError::Runtime(format!("cannot command neutral: {e:?}")))?;
    eprintln!(
        "row-follow: driving with {} (LiDAR {}), stop with Ctrl-C",
        cfg.pipeline, cfg.lidar.address
    );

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
        if let Some(enc) = nav.odometry_mut().as_mut() {
            // Hall sensors on one line give no direction: take the command's.
            enc.set_command(tick.command);
        }
        if tick.step.is_some() {
            stats.scans += 1;
        }
        if tick.stopped != last_stop {
            match tick.stopped {
                Some(reason) => eprintln!("row-follow: neutral: {reason}"),
                None => eprintln!("row-follow: fresh valid data, driving"),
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
            println!("{}", info_line(now, &stats, interval_us as f32 * 1e-6));
            stats.scans = 0;
            next_info = now.plus_micros(interval_us);
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    let result = nav.stop();
    eprintln!("row-follow: stopped, motors neutral");
    result.map_err(|e| CliError::Runtime(format!("could not command neutral at exit: {e:?}")))?;
    Ok(())
}
