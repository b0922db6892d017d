//! `row-follow emulate`: a virtual UST-10LX on the network, serving scans of a
//! simulated field (or a static test pattern) over SCIP 2.0, so that the robot
//! software and existing Hokuyo client libraries can be tried without a sensor.

use std::net::SocketAddr;
use std::sync::atomic::Ordering;
use std::time::Duration;

use crate::scip::{emulator, EmulatorConfig, TestPattern};
use crate::sim_scans::{Carrier, FieldScanSource};

use super::sim::check_rate_and_speed;
use super::{field_arg, stop_signal, CliError};

/// Arguments of `emulate`.
#[derive(clap::Args, Debug)]
pub struct EmulateArgs {
    /// The field to scan: a built-in scenario or a field file.
    #[arg(long, value_name = "NAME|FILE", default_value = "lane-a")]
    pub field: String,
    /// Address to listen on (a real sensor answers on port 10940).
    #[arg(long, value_name = "ADDR", default_value = "127.0.0.1:10940")]
    pub listen: SocketAddr,
    /// Serve the static test pattern instead of a field.
    #[arg(long)]
    pub pattern: bool,
    /// Seed of the field and the sensor noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Scan rate, Hz (default: the field's LiDAR rate, 40 Hz).
    #[arg(long, value_name = "HZ")]
    pub rate: Option<f32>,
    /// Speed of the virtual sensor down the lane, m/s (default: the field's).
    #[arg(long, value_name = "MPS")]
    pub speed: Option<f32>,
}

/// Runs `emulate` until SIGINT or SIGTERM.
pub fn run(args: &EmulateArgs) -> Result<(), CliError> {
    check_rate_and_speed(args.rate, args.speed)?;
    let stop = stop_signal::install()?;
    let mut config = EmulatorConfig::new(args.listen);
    let bind_error =
        |e: std::io::Error| CliError::Runtime(format!("cannot listen on {}: {e}", args.listen));
    let handle = if args.pattern {
        if let Some(rate) = args.rate {
            config.scan_rate_hz = f64::from(rate);
        }
        emulator::start(config, TestPattern).map_err(bind_error)?
    } else {
        let spec = field_arg::resolve(&args.field)?;
        config.scan_rate_hz = f64::from(args.rate.unwrap_or(spec.lidar.rate));
        let speed = args.speed.unwrap_or(spec.robot.speed);
        let source =
            FieldScanSource::new(&spec, args.seed, Carrier::Centreline { start: 0.0, speed });
        emulator::start(config, source).map_err(bind_error)?
    };
    eprintln!(
        "row-follow: virtual UST-10LX on {} ({}), stop with Ctrl-C",
        handle.local_addr(),
        if args.pattern {
            "test pattern".to_string()
        } else {
            format!("field {}", args.field)
        }
    );
    while !stop.load(Ordering::Relaxed) {
        std::thread::sleep(Duration::from_millis(50));
    }
    eprintln!(
        "row-follow: served {} scans to {} clients",
        handle.scans_served(),
        handle.connections()
    );
    handle.stop();
    Ok(())
}
