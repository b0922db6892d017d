//! `row-follow sim`: one closed-loop run in the simulated field.

use std::path::PathBuf;

use row_core::PipelineName;
use row_sim::field_file::{MAX_LIDAR_RATE_HZ, MAX_SPEED_MPS, MIN_LIDAR_RATE_HZ, MIN_SPEED_MPS};
use row_sim::{format_table, run, run_with, summarize, Field, RunHooks, RunOptions};

use super::live::LiveSim;
use super::output::note;
use super::sim_record::SimRecorder;
use crate::record::{Recorder, RecorderOptions, RunInfo};

use super::{field_arg, results_json, CliError};

/// Arguments of `sim`.
#[derive(clap::Args, Debug)]
pub struct SimArgs {
    /// A built-in scenario (lane-a, lane-b, sparse-c, sparse-d, cluttered-e,
    /// cluttered-f, production, es1, es2) or a field file (TOML).
    #[arg(long, value_name = "NAME|FILE")]
    pub field: String,
    /// Pipeline: pl or pl-ekf.
    #[arg(long, default_value = "pl-ekf", value_parser = parse_pipeline)]
    pub pipeline: PipelineName,
    /// Seed of the field and of every noise source.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// LiDAR rate, 1 to 100 Hz (default: the field's).
    #[arg(long, value_name = "HZ")]
    pub rate: Option<f32>,
    /// Commanded speed, 0.1 to 1.2 m/s (default: the field's).
    #[arg(long, value_name = "MPS")]
    pub speed: Option<f32>,
    /// Write the results as JSON (`-` for stdout).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Draw the lane, the path and the estimates as SVG.
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
    /// Record the run as MCAP (ROS 2 messages, zstd): scans, gyro, odometry,
    /// commands, estimates, ground truth, transforms.
    #[arg(long, value_name = "FILE.mcap")]
    pub record: Option<PathBuf>,
    /// Serve a read-only live view (Foxglove WebSocket protocol) on ADDR,
    /// e.g. 127.0.0.1:8765; the simulation then runs at real time.
    #[arg(long, value_name = "ADDR")]
    pub live: Option<std::net::SocketAddr>,
    /// Be a ROS 2 world: publish the simulated robot's /scan, /imu/data,
    /// /odom, /clock and /tf_static, drive on /cmd_vel (the command that
    /// follows each scan), and score the run as usual.
    #[arg(long)]
    pub ros2: bool,
    /// With --ros2: read geometry_msgs/msg/TwistStamped on /cmd_vel (each
    /// command matched to its scan by stamp).
    #[arg(long, requires = "ros2")]
    pub cmd_vel_stamped: bool,
    /// With --ros2: the longest wait for the controller's command after a
    /// scan, seconds (none by then: the robot stops for that scan).
    #[arg(long, value_name = "SECONDS", default_value_t = 1.0, requires = "ros2")]
    pub ros2_wait: f32,
    /// With --ros2: ROS arguments, last (`--ros-args -r FROM:=TO …`).
    #[arg(long = "ros-args", num_args = 0.., allow_hyphen_values = true, value_name = "ARG")]
    pub ros: Vec<String>,
}

pub use super::parse_pipeline;

/// Checks an optional flag's value: finite and within `[lo, hi]` `unit`.
pub fn check_within(
    flag: &str,
    v: Option<f32>,
    lo: f32,
    hi: f32,
    unit: &str,
) -> Result<(), CliError> {
    match v {
        Some(x) if !(x.is_finite() && (lo..=hi).contains(&x)) => {
            let shown = if format!("{x}").len() > 12 {
                format!("{x:e}")
            } else {
                format!("{x}")
            };
            Err(CliError::BadInput(format!(
                "--{flag} must lie between {lo} and {hi} {unit}, not {shown}"
            )))
        }
        _ => Ok(()),
    }
}

/// Checks `--rate` (Hz) and `--speed` (m/s) against the limits field files have.
pub fn check_rate_and_speed(rate: Option<f32>, speed: Option<f32>) -> Result<(), CliError> {
    check_within("rate", rate, MIN_LIDAR_RATE_HZ, MAX_LIDAR_RATE_HZ, "Hz")?;
    check_within("speed", speed, MIN_SPEED_MPS, MAX_SPEED_MPS, "m/s")
}

/// The run's options from the command line (a trace only for a picture).
pub(super) fn run_options(args: &SimArgs) -> RunOptions {
    RunOptions {
        pipeline: args.pipeline,
        seed: args.seed,
        rate_hz: args.rate,
        speed_mps: args.speed,
        record_trace: args.svg.is_some(),
    }
}

/// Runs `sim`.
pub fn run_sim(args: &SimArgs) -> Result<(), CliError> {
    check_rate_and_speed(args.rate, args.speed)?;
    if args.ros2 {
        #[cfg(feature = "ros2")]
        return super::sim_ros2::run(args);
        #[cfg(not(feature = "ros2"))]
        return Err(CliError::BadInput(
            "`sim --ros2` is not in this build: it needs the cargo feature `ros2` (on by default)"
                .into(),
        ));
    }
    if !args.ros.is_empty() {
        return Err(CliError::BadInput(
            "--ros-args goes with --ros2 (the simulator as a ROS 2 world)".into(),
        ));
    }
    let spec = field_arg::resolve(&args.field)?;
    let options = run_options(args);
    let bad = |e: row_sim::SimError| CliError::BadInput(format!("field {}: {e}", args.field));
    let mut live = match args.live {
        Some(addr) => {
            let finder = row_core::RowFinderConfig::for_lane_width(spec.lane_width);
            let sim = LiveSim::start(addr, finder).map_err(|e| CliError::Runtime(e.to_string()))?;
            note(format_args!(
                "live view on ws://{} (Foxglove WebSocket; no authentication), running at real time",
                sim.local_addr()
            ));
            Some(sim)
        }
        None => None,
    };
    // A picture of a field of several lanes follows the LiDAR's path
    // through the run's hooks (such runs keep no per-scan trace).
    let mut field_path =
        (args.svg.is_some() && spec.lanes > 1).then(super::svg::PathRecorder::default);
    let result = match (&args.record, live.as_mut(), field_path.as_mut()) {
        (None, None, None) => run(&spec, &options).map_err(bad)?,
        (None, None, Some(path)) => {
            spec.validate()
                .map_err(|e| bad(row_sim::SimError::Field(e)))?;
            let field = Field::generate(&spec, options.seed);
            run_with(&field, &options, path).map_err(bad)?
        }
        (None, Some(live), path) => {
            spec.validate()
                .map_err(|e| bad(row_sim::SimError::Field(e)))?;
            let field = Field::generate(&spec, options.seed);
            match path {
                Some(path) => run_with(&field, &options, &mut Tee(live, path)),
                None => run_with(&field, &options, live),
            }
            .map_err(bad)?
        }
        (Some(path), live, field_path) => {
            spec.validate()
                .map_err(|e| bad(row_sim::SimError::Field(e)))?;
            let info = RunInfo {
                pipeline: options.pipeline.as_str().to_string(),
                lane_width: spec.lane_width,
                speed: options.speed_mps.unwrap_or(spec.robot.speed),
                source: format!("sim {} seed {}", spec.name, options.seed),
            };
            let recorder =
                Recorder::create(path, RecorderOptions::default(), &info).map_err(|e| {
                    CliError::Runtime(format!("cannot record to {}: {e}", path.display()))
                })?;
            let mut hooks = SimRecorder::new(recorder);
            let field = Field::generate(&spec, options.seed);
            let result = match (live, field_path) {
                (Some(live), Some(fp)) => {
                    run_with(&field, &options, &mut Tee(&mut Tee(&mut hooks, live), fp))
                }
                (Some(live), None) => run_with(&field, &options, &mut Tee(&mut hooks, live)),
                (None, Some(fp)) => run_with(&field, &options, &mut Tee(&mut hooks, fp)),
                (None, None) => run_with(&field, &options, &mut hooks),
            }
            .map_err(bad)?;
            hooks.finish().map_err(|e| {
                CliError::Runtime(format!(
                    "cannot finish the recording {}: {e}",
                    path.display()
                ))
            })?;
            result
        }
    };
    if let Some(live) = &live {
        let rate = options.rate_hz.unwrap_or(spec.lidar.rate);
        note(
            live.cost()
                .summary(std::time::Duration::from_secs_f32(1.0 / rate.max(1.0))),
        );
    }
    write_outputs(args, &spec, &options, &result, field_path.as_ref())
}

/// The table, the interventions, and the JSON and SVG files asked for.
pub(super) fn write_outputs(
    args: &SimArgs,
    spec: &row_sim::FieldSpec,
    options: &RunOptions,
    result: &row_sim::RunResult,
    field_path: Option<&super::svg::PathRecorder>,
) -> Result<(), CliError> {
    let mut out = results_json::human_output(args.json.as_deref());
    out.text(&format_table(&summarize(std::slice::from_ref(result))))?;
    for e in &result.events {
        out.line(format_args!(
            "  intervention at {:.1} m ({:.1} s): {:?}, cause {:?}",
            e.s, e.time_s, e.trigger, e.cause
        ))?;
    }
    out.flush()?;
    if let Some(path) = &args.json {
        results_json::write(path, std::slice::from_ref(result))?;
    }
    if let Some(path) = &args.svg {
        match field_path {
            Some(fp) => {
                super::svg::write_field(path, spec, options, result, &fp.samples)?;
            }
            None => super::svg::write_run(path, spec, options, result)?,
        }
    }
    Ok(())
}

/// Two sets of run hooks, called in turn.
struct Tee<'a, A: RunHooks, B: RunHooks>(&'a mut A, &'a mut B);

impl<A: RunHooks, B: RunHooks> RunHooks for Tee<'_, A, B> {
    fn on_scan(
        &mut self,
        stamp: row_core::Instant,
        scan: &row_core::Scan<{ row_core::UST10LX_BEAMS }>,
    ) {
        self.0.on_scan(stamp, scan);
        self.1.on_scan(stamp, scan);
    }
    fn on_yaw_rate(&mut self, stamp: row_core::Instant, rad_s: f32) {
        self.0.on_yaw_rate(stamp, rad_s);
        self.1.on_yaw_rate(stamp, rad_s);
    }
    fn on_speed(&mut self, stamp: row_core::Instant, m_s: f32) {
        self.0.on_speed(stamp, m_s);
        self.1.on_speed(stamp, m_s);
    }
    fn on_tick(&mut self, stamp: row_core::Instant, tick: &row_hal::Tick) {
        self.0.on_tick(stamp, tick);
        self.1.on_tick(stamp, tick);
    }
    fn on_truth(&mut self, stamp: row_core::Instant, truth: &row_sim::TruthSample) {
        self.0.on_truth(stamp, truth);
        self.1.on_truth(stamp, truth);
    }
    fn on_intervention(&mut self, event: &row_sim::InterventionEvent) {
        self.0.on_intervention(event);
        self.1.on_intervention(event);
    }
}
