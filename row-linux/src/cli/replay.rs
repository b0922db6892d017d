//! `row-follow replay FILE.mcap`: runs a pipeline on a recording's scans,
//! gyro and odometry in recorded time order — a rowfollow recording (`sim`
//! or `drive --record`) or a ROS 2 bag (rosbag2 MCAP).
//!
//! Prints one JSON object per scan (`t`, the `estimate` fields `d_left`,
//! `d_right`, `heading`, `valid_left`, `valid_right`, and the command
//! `speed`, `yaw_rate`), then one `{"summary": …}` object. A rowfollow
//! recording carries its follower settings (lane width, speed, pipeline), so
//! replaying it with the same pipeline reproduces its estimates exactly;
//! other bags use the defaults. A file that is truncated, not MCAP, lacks a
//! topic or holds the wrong type on it exits 2 with one sentence.

use std::path::{Path, PathBuf};

use row_core::{FollowerConfig, PipelineName, Step};
use serde::Serialize;

use super::output::{note, Out};
use super::parse_pipeline;
use super::svg::{write_series, SeriesPoint};
use super::CliError;
use crate::record::{ReadCounts, ReplayError, ReplayInput, ReplayReader, ReplayTopics, Replayer};

/// Arguments of `replay`.
#[derive(clap::Args, Debug)]
pub struct ReplayArgs {
    /// The recording (MCAP).
    #[arg(value_name = "FILE.mcap")]
    pub file: PathBuf,
    /// Pipeline: pl or pl-ekf (default: the recording's, else pl-ekf).
    #[arg(long, value_parser = parse_pipeline)]
    pub pipeline: Option<PipelineName>,
    /// Topic of the sensor_msgs/msg/LaserScan messages.
    #[arg(long, value_name = "T", default_value = "/scan")]
    pub scan_topic: String,
    /// Topic of the sensor_msgs/msg/Imu messages (default /imu; replayed
    /// without gyro if the file has no /imu).
    #[arg(long, value_name = "T")]
    pub imu_topic: Option<String>,
    /// Topic of the nav_msgs/msg/Odometry messages (default /odom; replayed
    /// without wheel speed if the file has no /odom).
    #[arg(long, value_name = "T")]
    pub odom_topic: Option<String>,
    /// Also write the series and the summary as one JSON document (`-` for stdout).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Draw cross-track error and heading against time as SVG.
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
    /// Replay a recording that was cut short (a power cut, a full disk) up
    /// to its last whole chunk, saying on stderr where it stopped.
    #[arg(long)]
    pub salvage: bool,
}

/// One output line per scan.
#[derive(Serialize, Debug, Clone, Copy, PartialEq)]
pub struct ReplayLine {
    /// Scan time stamp, seconds.
    pub t: f64,
    /// Estimated distance to the left row, metres.
    pub d_left: f32,
    /// Estimated distance to the right row, metres.
    pub d_right: f32,
    /// Estimated heading relative to the rows, radians.
    pub heading: f32,
    /// The left row was measured in this scan.
    pub valid_left: bool,
    /// The right row was measured in this scan.
    pub valid_right: bool,
    /// Commanded forward speed, m/s.
    pub speed: f32,
    /// Commanded yaw rate, rad/s (positive left).
    pub yaw_rate: f32,
}

impl ReplayLine {
    fn of(step: &Step) -> Self {
        let r = &step.report;
        let s = r.estimate.state;
        ReplayLine {
            t: r.stamp.as_micros() as f64 * 1e-6,
            d_left: s.d_left,
            d_right: s.d_right,
            heading: s.heading,
            valid_left: r.measurement.valid_left,
            valid_right: r.measurement.valid_right,
            speed: step.command.speed,
            yaw_rate: step.command.yaw_rate,
        }
    }
}

/// The closing summary.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct ReplaySummary {
    /// The recording.
    pub file: String,
    /// Pipeline run.
    pub pipeline: String,
    /// Lane width and speed came from the recording (else defaults).
    pub settings_from_recording: bool,
    /// Scans the follower processed.
    pub scans: u64,
    /// Scans resampled onto the 1081-beam geometry.
    pub scans_resampled: u64,
    /// Scans refused as not newer than the previous one.
    pub stale_scans: u64,
    /// Gyro samples fed.
    pub imu_samples: u64,
    /// Odometry samples fed.
    pub odom_samples: u64,
    /// Non-finite samples refused.
    pub bad_samples: u64,
    /// Follower resets replayed.
    pub resets: u64,
    /// Time from the first to the last scan, seconds.
    pub duration_s: f64,
    /// Fraction of scans with the left row measured.
    pub valid_left_fraction: f64,
    /// Fraction of scans with the right row measured.
    pub valid_right_fraction: f64,
}

#[derive(Serialize)]
struct SummaryLine<'a> {
    summary: &'a ReplaySummary,
}

#[derive(Serialize)]
struct JsonDocument<'a> {
    scans: &'a [ReplayLine],
    summary: &'a ReplaySummary,
}

fn replay_error(file: &Path, e: ReplayError) -> CliError {
    match e {
        ReplayError::Io(m) => CliError::Runtime(format!("cannot read {}: {m}", file.display())),
        e @ ReplayError::Truncated { .. } => CliError::BadInput(format!(
            "{}: {e}; `replay --salvage` replays it up to its last whole chunk",
            file.display()
        )),
        other => CliError::BadInput(format!("{}: {other}", file.display())),
    }
}

fn encode_error(e: serde_json::Error) -> CliError {
    CliError::Runtime(format!("cannot encode the output: {e}"))
}

/// Refuses what cannot be a recording before it is opened.
fn check_file(file: &Path) -> Result<(), CliError> {
    match std::fs::metadata(file) {
        Ok(m) if m.is_dir() => {
            // A ROS 2 bag is a directory holding the .mcap: point at it.
            let inside = std::fs::read_dir(file).ok().and_then(|entries| {
                entries
                    .take(1000)
                    .filter_map(Result::ok)
                    .map(|e| e.path())
                    .find(|p| p.extension().is_some_and(|x| x == "mcap"))
            });
            let hint = match inside {
                Some(p) => format!(" (this one holds {})", p.display()),
                None => String::new(),
            };
            Err(CliError::BadInput(format!(
                "{} is a directory, but replay expects a recording file (.mcap, as written by `sim --record` or `drive --record`, or the .mcap inside a ROS 2 bag directory){hint}",
                file.display()
            )))
        }
        Ok(m) if !m.is_file() => Err(CliError::BadInput(format!(
            "{} is not a regular file; replay expects one recording file (.mcap)",
            file.display()
        ))),
        Ok(_) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Err(CliError::BadInput(format!(
            "{}: no such recording file",
            file.display()
        ))),
        Err(e) => Err(CliError::BadInput(format!(
            "cannot read the recording {}: {e}",
            file.display()
        ))),
    }
}

/// Runs `replay`.
pub fn run(args: &ReplayArgs) -> Result<(), CliError> {
    let file = &args.file;
    check_file(file)?;
    let topics = ReplayTopics {
        scan: args.scan_topic.clone(),
        imu: args.imu_topic.clone().unwrap_or_else(|| "/imu".into()),
        odom: args.odom_topic.clone().unwrap_or_else(|| "/odom".into()),
        require_imu: args.imu_topic.is_some(),
        require_odom: args.odom_topic.is_some(),
    };
    if args.salvage {
        let (reader, point) =
            ReplayReader::open_salvaged(file, topics).map_err(|e| replay_error(file, e))?;
        let cut = if point.whole_end == point.file_size || point.data_complete {
            "whole: its data ends with its last record".to_string()
        } else {
            format!(
                "cut short at byte {}: reading up to byte {}, the end of its last whole record ({} chunks or loose messages)",
                point.file_size, point.whole_end, point.data_records
            )
        };
        note(format_args!("salvaging {}: {cut}", file.display()));
        let counts = replay(args, reader)?;
        let span = counts.log_span.map_or_else(
            || "no message".to_string(),
            |(a, b)| {
                format!(
                    "log time {:.3} s to {:.3} s ({:.3} s)",
                    a as f64 * 1e-9,
                    b as f64 * 1e-9,
                    b.saturating_sub(a) as f64 * 1e-9
                )
            },
        );
        note(format_args!(
            "salvaged {}: {} messages ({} scans) up to byte {} of {}, {span}",
            file.display(),
            counts.messages,
            counts.scans,
            point.whole_end,
            point.file_size
        ));
        return Ok(());
    }
    let reader = ReplayReader::open(file, topics).map_err(|e| replay_error(file, e))?;
    replay(args, reader).map(|_| ())
}

/// Replays what `reader` reads; what it read.
fn replay<R: std::io::Read>(
    args: &ReplayArgs,
    reader: ReplayReader<R>,
) -> Result<ReadCounts, CliError> {
    let file = &args.file;
    let info = reader.run_info().cloned();
    let pipeline = args
        .pipeline
        .or_else(|| {
            info.as_ref()
                .and_then(|i| PipelineName::parse(&i.pipeline).ok())
        })
        .unwrap_or(PipelineName::PlEkf);
    let config = match &info {
        Some(i) => i.apply(FollowerConfig::default()),
        None => FollowerConfig::default(),
    };
    let mut replayer = Replayer::new(pipeline, &config).map_err(|e| {
        CliError::BadInput(format!(
            "{}: the recorded follower settings are refused: {e}",
            file.display()
        ))
    })?;

    let mut out = Out::stdout();
    let keep = args.json.is_some() || args.svg.is_some();
    let mut lines = Vec::new();
    let mut series = Vec::new();
    let mut restart = false;
    let (mut scans, mut left, mut right) = (0u64, 0u64, 0u64);
    let (mut first_t, mut last_t) = (None, 0.0f64);
    let mut reader = reader;
    for event in reader.by_ref() {
        let event = event.map_err(|e| replay_error(file, e))?;
        if let ReplayInput::Reset(_) = event.input {
            restart = true;
        }
        let Some(step) = replayer.feed(&event.input) else {
            continue;
        };
        let line = ReplayLine::of(&step);
        scans += 1;
        left += u64::from(line.valid_left);
        right += u64::from(line.valid_right);
        first_t.get_or_insert(line.t);
        last_t = line.t;
        out.line(serde_json::to_string(&line).map_err(encode_error)?)?;
        if out.is_closed() && !keep {
            // Nobody reads the lines and nothing else is asked for: stop.
            return Ok(reader.counts());
        }
        if keep {
            lines.push(line);
        }
        if args.svg.is_some() {
            let m = &step.report.measurement;
            series.push(SeriesPoint {
                t: line.t,
                cte_true: None,
                cte_measured: m.cte(),
                cte_estimate: step.report.estimate.state.cte(),
                heading_true: None,
                heading_measured: m.heading,
                heading_estimate: line.heading,
                valid_left: line.valid_left,
                valid_right: line.valid_right,
                in_gap: false,
                restart: std::mem::take(&mut restart),
            });
        }
    }
    let counts = reader.counts();
    let refusals = replayer.refusals();
    let fraction = |n: u64| {
        if scans > 0 {
            n as f64 / scans as f64
        } else {
            0.0
        }
    };
    let summary = ReplaySummary {
        file: file.display().to_string(),
        pipeline: pipeline.as_str().to_owned(),
        settings_from_recording: info.is_some(),
        scans,
        scans_resampled: counts.scans_resampled,
        stale_scans: refusals.stale_scans,
        imu_samples: counts.imu,
        odom_samples: counts.odom,
        bad_samples: refusals.bad_samples,
        resets: counts.resets,
        duration_s: first_t.map_or(0.0, |f| last_t - f),
        valid_left_fraction: fraction(left),
        valid_right_fraction: fraction(right),
    };
    out.line(serde_json::to_string(&SummaryLine { summary: &summary }).map_err(encode_error)?)?;
    out.flush()?;
    if counts.imu == 0 {
        note(format_args!(
            "note: {} has no gyro messages; replayed with yaw rate 0.",
            file.display()
        ));
    }
    if counts.odom == 0 {
        note(format_args!(
            "note: {} has no odometry messages; replayed with speed 0.",
            file.display()
        ));
    }
    if let Some(path) = &args.json {
        let doc = JsonDocument {
            scans: &lines,
            summary: &summary,
        };
        let text = serde_json::to_string(&doc).map_err(encode_error)?;
        if path.as_os_str() == "-" {
            out.line(text)?;
            out.flush()?;
        } else {
            std::fs::write(path, text + "\n")
                .map_err(|e| CliError::Runtime(format!("cannot write {}: {e}", path.display())))?;
        }
    }
    if let Some(path) = &args.svg {
        let title = format!("replay of {} ({})", file.display(), pipeline.as_str());
        write_series(path, &title, &series)?;
    }
    Ok(counts)
}
