//! The resolved drive configuration: defaults filled in, every value checked,
//! and the types the devices, the follower and the navigator take.

use crate::excerpt::excerpt;
use std::net::{IpAddr, SocketAddr};
use std::path::PathBuf;
use std::time::Duration;

use row_core::field::TurnSide;
use row_core::{FieldConfig, FieldFollower, Follower, FollowerConfig, PipelineName, TurnPattern};
use row_hal::{NavigatorConfig, PpmMapping, PpmSettings, SkidSteerMixer};

use super::error::{ConfigError, ConfigWarning};
use super::schema::{Device, RawDriveConfig, RawEncoders, RawField, RawImu, RawMotors};
use crate::devices::bno055_gyro::{BiasConfig, Bno055Config};
use crate::devices::hall_encoders::{HallEncoderConfig, TickConfig, TickEdge};
use crate::devices::sysfs_pwm::{SysfsPwmConfig, SYSFS_PWM_ROOT};

/// Default Hokuyo UST-10LX address.
pub const DEFAULT_LIDAR_ADDRESS: &str = "192.168.0.10";
/// Default SCIP 2.0 TCP port.
pub const DEFAULT_LIDAR_PORT: u16 = 10940;

/// Where the LiDAR is and how fast it scans.
#[derive(Clone, Debug, PartialEq)]
pub struct LidarConfig {
    /// The sensor's (or emulator's) TCP address.
    pub address: SocketAddr,
    /// Scan rate, Hz (the timeouts scale with it).
    pub rate_hz: f32,
    /// Connect timeout.
    pub connect_timeout: Duration,
}

/// The two motor outputs.
#[derive(Clone, Debug, PartialEq)]
pub struct MotorsConfig {
    /// Left VESC's PWM channel.
    pub left: SysfsPwmConfig,
    /// Right VESC's PWM channel.
    pub right: SysfsPwmConfig,
    /// Left wheel speed → pulse.
    pub left_ppm: PpmMapping,
    /// Right wheel speed → pulse.
    pub right_ppm: PpmMapping,
}

/// Everything `row-follow drive` needs, checked.
#[derive(Clone, Debug, PartialEq)]
pub struct DriveConfig {
    /// The pipeline to run (forced to `pl` without gyro or encoders).
    pub pipeline: PipelineName,
    /// Seconds between info lines.
    pub info_interval: Duration,
    /// The LiDAR.
    pub lidar: LidarConfig,
    /// The BNO055, or `None` for `imu = "none"`.
    pub imu: Option<Bno055Config>,
    /// The hall encoders, or `None` for `encoders = "none"`.
    pub encoders: Option<HallEncoderConfig>,
    /// The motor outputs.
    pub motors: MotorsConfig,
    /// `(v, ω)` → wheel speeds.
    pub mixer: SkidSteerMixer,
    /// The follower's parameters (speed, finder, EKF, guidance, PID).
    pub follower: FollowerConfig,
    /// The navigator's safety timeouts.
    pub navigator: NavigatorConfig,
    /// Whole-field mode (`[field]`), or `None` to follow one lane.
    pub field: Option<FieldConfig>,
    /// Most live-view clients connected at once (`[live] clients`).
    pub live_clients: usize,
    /// What the caller should tell the user.
    pub warnings: Vec<ConfigWarning>,
}

impl DriveConfig {
    /// The follower of the configured pipeline.
    pub fn build_follower(&self) -> Result<Follower, ConfigError> {
        Follower::for_pipeline(self.pipeline, &self.follower).map_err(|e| {
            let key = core_key(e.field);
            let rule = core_rule(&key);
            ConfigError::invalid(key, rule)
        })
    }

    /// The field layer around the configured pipeline, when `[field]` is
    /// given.
    pub fn build_field_follower(&self) -> Result<Option<FieldFollower>, ConfigError> {
        let Some(field) = self.field else {
            return Ok(None);
        };
        let follower = self.build_follower()?;
        FieldFollower::new(follower, field)
            .map(Some)
            .map_err(|e| field_error(None, e, false))
    }
}

/// A field-layer check that failed, named by its key in the file, with the
/// accepted range from row-core's bounds and the value as written (when the
/// file is at hand; "the default" for a key it leaves out).
fn field_error(text: Option<&str>, error: row_core::ConfigError, row_end: bool) -> ConfigError {
    use row_core::field::bounds::{field_bound, row_end_bound};
    let (key, bound) = if row_end {
        (
            format!("field.row_end.{}", error.field),
            row_end_bound(error.field),
        )
    } else {
        (field_key(error.field), field_bound(error.field))
    };
    let got = text.map(|t| {
        super::written_value(t, &key).map_or_else(|| "the default".to_string(), |v| excerpt(&v))
    });
    let rule = match bound {
        Some(b) => {
            let unit = if b.unit.is_empty() {
                String::new()
            } else {
                format!(" {}", b.unit)
            };
            let range = if b.above_min {
                format!("must be above {} and at most {}{unit}", b.min, b.max)
            } else {
                format!("must be between {} and {}{unit}", b.min, b.max)
            };
            if b.also.is_empty() {
                range
            } else {
                format!("{range}, {}", b.also)
            }
        }
        None => "is out of range or not finite".to_string(),
    };
    match got {
        Some(v) => ConfigError::invalid(key, format!("{rule} (got {v})")),
        None => ConfigError::invalid(key, rule),
    }
}

/// The file's key for a row-core field-layer config field name (the
/// end-of-row settings are checked on their own first, in `resolve_field`).
fn field_key(field: &str) -> String {
    match field {
        "lane_width" => "finder.lane_width".into(),
        _ => format!("field.{field}"),
    }
}

impl From<&DriveConfig> for FollowerConfig {
    fn from(c: &DriveConfig) -> Self {
        c.follower
    }
}

impl From<&DriveConfig> for NavigatorConfig {
    fn from(c: &DriveConfig) -> Self {
        c.navigator
    }
}

impl From<&DriveConfig> for SkidSteerMixer {
    fn from(c: &DriveConfig) -> Self {
        c.mixer
    }
}

/// The file's key for a row-core config field name.
fn core_key(field: &str) -> String {
    let section = match field {
        "speed" => return "speed".into(),
        "max_prediction_step" => return "prediction.max_step".into(),
        "max_motion_gap" => return "prediction.max_motion_gap".into(),
        "nominal_lane_width" => return "finder.lane_width".into(),
        "q" | "r" | "q_period" | "initial_variance" => "ekf",
        "b" | "c" | "e" | "d_ref" => "guidance",
        "kp" | "ki" | "kd" | "integral_limit" | "output_limit" => "pid",
        _ => "finder",
    };
    format!("{section}.{field}")
}

fn fmt_value(v: f32) -> String {
    format!("{v}")
}

/// A finite value above zero.
fn positive(key: &str, v: f32) -> Result<f32, ConfigError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(ConfigError::invalid(
            key,
            format!("must be a finite number above zero (got {})", fmt_value(v)),
        ))
    }
}

/// A finite value at or above zero.
fn non_negative(key: &str, v: f32) -> Result<f32, ConfigError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(ConfigError::invalid(
            key,
            format!(
                "must be a finite number, zero or more (got {})",
                fmt_value(v)
            ),
        ))
    }
}

/// A finite value in `[lo, hi]`.
fn within(key: &str, v: f32, lo: f32, hi: f32) -> Result<f32, ConfigError> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(ConfigError::invalid(
            key,
            format!("must be between {lo} and {hi} (got {})", fmt_value(v)),
        ))
    }
}

/// Seconds (positive, at most `max_s`) to microseconds.
fn seconds_us(key: &str, v: f32, max_s: f32) -> Result<u64, ConfigError> {
    let s = positive(key, v)?;
    if s > max_s {
        return Err(ConfigError::invalid(
            key,
            format!("must be at most {max_s} s (got {})", fmt_value(v)),
        ));
    }
    // Positive and bounded: the cast cannot saturate.
    Ok((f64::from(s) * 1e6).round() as u64)
}

fn seconds(key: &str, v: f32, max_s: f32) -> Result<Duration, ConfigError> {
    seconds_us(key, v, max_s).map(Duration::from_micros)
}

/// Resolves and checks the file's contents; `text` is the file, for quoting
/// values in errors.
pub(crate) fn resolve(
    raw: RawDriveConfig,
    text: &str,
    box_half_width_given: bool,
) -> Result<DriveConfig, ConfigError> {
    let requested = match raw.pipeline.as_deref() {
        None => None,
        Some(name) => Some(PipelineName::parse(name).map_err(|e| {
            ConfigError::invalid("pipeline", format!("{e}: got \"{}\"", excerpt(name)))
        })?),
    };
    let info_interval = seconds("info_interval", raw.info_interval, 3600.0)?;

    // LiDAR.
    let l = &raw.lidar;
    let host = l.address.as_deref().unwrap_or(DEFAULT_LIDAR_ADDRESS);
    let ip: IpAddr = host.parse().map_err(|_| {
        ConfigError::invalid(
            "lidar.address",
            format!(
                "must be an IP address such as 192.168.0.10 (got \"{}\")",
                excerpt(host)
            ),
        )
    })?;
    let port = l.port.unwrap_or(DEFAULT_LIDAR_PORT);
    if port == 0 {
        return Err(ConfigError::invalid("lidar.port", "must not be 0"));
    }
    let rate_hz = within("lidar.rate", l.rate.unwrap_or(40.0), 1.0, 100.0)?;
    let lidar = LidarConfig {
        address: SocketAddr::new(ip, port),
        rate_hz,
        connect_timeout: seconds(
            "lidar.connect_timeout",
            l.connect_timeout.unwrap_or(2.0),
            60.0,
        )?,
    };

    // Geometry and mixing.
    let g = &raw.geometry;
    let track_width = within(
        "geometry.track_width",
        g.track_width.unwrap_or(0.27),
        0.05,
        3.0,
    )?;
    let factor = within(
        "geometry.track_width_factor",
        g.track_width_factor.unwrap_or(1.5),
        1.0,
        3.0,
    )?;
    let max_wheel_speed = within(
        "geometry.max_wheel_speed",
        g.max_wheel_speed.unwrap_or(1.2),
        0.01,
        10.0,
    )?;
    let mixer = SkidSteerMixer {
        effective_track_width: track_width * factor,
        max_wheel_speed,
    };
    let wheel_radius = within(
        "geometry.wheel_radius",
        g.wheel_radius.unwrap_or(0.1),
        0.01,
        2.0,
    )?;
    let ticks_per_rev = g.ticks_per_rev.unwrap_or(90);
    if ticks_per_rev == 0 {
        return Err(ConfigError::invalid(
            "geometry.ticks_per_rev",
            "must be at least 1",
        ));
    }

    let motors = resolve_motors(&raw.motors)?;

    let imu = match &raw.imu {
        Device::None => None,
        Device::Some(i) => Some(resolve_imu(i)?),
    };
    let encoders = match &raw.encoders {
        Device::None => None,
        Device::Some(e) => Some(resolve_encoders(e, wheel_radius, ticks_per_rev, mixer)?),
    };

    // Pipeline: one that fuses motion needs both motion sensors; without them
    // its registered fallback runs.
    let missing = match (imu.is_none(), encoders.is_none()) {
        (true, true) => Some("imu and encoders"),
        (true, false) => Some("imu"),
        (false, true) => Some("encoders"),
        (false, false) => None,
    };
    let mut warnings = Vec::new();
    let wanted = requested.unwrap_or(PipelineName::PlEkf);
    let pipeline = match missing {
        Some(missing) if wanted.needs_motion_sensors() => {
            let fallback = wanted.entry().fallback;
            warnings.push(ConfigWarning::PipelineFallback {
                wanted,
                fallback,
                missing,
            });
            fallback
        }
        _ => wanted,
    };

    let follower = resolve_follower(&raw, box_half_width_given).map_err(|e| core_error(text, e))?;
    let navigator = resolve_timeouts(&raw, rate_hz, imu.as_ref(), encoders.as_ref())?;

    let field = match &raw.field {
        None => None,
        Some(f) => Some(resolve_field(f, &follower, text)?),
    };
    if let Some(f) = &field {
        confirm_within_row_loss(f, rate_hz, &navigator)?;
    }
    if let (Some(_), Some(missing)) = (field, missing) {
        warnings.push(ConfigWarning::FieldWithoutMotion { missing });
    }

    let live_clients = resolve_live_clients(raw.live.clients)?;

    if follower.speed > max_wheel_speed {
        return Err(ConfigError::invalid(
            "speed",
            format!(
                "({} m/s) must not exceed geometry.max_wheel_speed ({} m/s)",
                follower.speed, max_wheel_speed
            ),
        ));
    }

    Ok(DriveConfig {
        pipeline,
        info_interval,
        lidar,
        imu,
        encoders,
        motors,
        mixer,
        follower,
        navigator,
        field,
        live_clients,
        warnings,
    })
}

/// `[live] clients`: 1 to the live view's maximum, its default if absent.
fn resolve_live_clients(clients: Option<i64>) -> Result<usize, ConfigError> {
    use crate::cli::live::{DEFAULT_CLIENTS, MAX_CLIENTS};
    let Some(n) = clients else {
        return Ok(DEFAULT_CLIENTS);
    };
    usize::try_from(n)
        .ok()
        .filter(|n| (1..=MAX_CLIENTS).contains(n))
        .ok_or_else(|| {
            ConfigError::invalid(
                "live.clients",
                format!("must be between 1 and {MAX_CLIENTS} (got {n})"),
            )
        })
}

/// A row seen again after a gap must count (`confirm_scans` scans running)
/// before the navigator stops for row loss, or every gap ends the run.
fn confirm_within_row_loss(
    field: &FieldConfig,
    rate_hz: f32,
    navigator: &NavigatorConfig,
) -> Result<(), ConfigError> {
    let scans = field.row_end.confirm_scans;
    let confirm_s = f64::from(scans) / f64::from(rate_hz);
    let row_loss_s = navigator.row_loss_timeout_us as f64 * 1e-6;
    if confirm_s < row_loss_s {
        return Ok(());
    }
    Err(ConfigError::invalid(
        "field.row_end.confirm_scans",
        format!(
            "({scans} scans, {confirm_s} s at lidar.rate = {rate_hz} Hz) must take less than timeouts.row_loss ({row_loss_s} s)"
        ),
    ))
}

/// `[field]` over row-core's defaults, checked by row-core.
fn resolve_field(
    f: &RawField,
    follower: &FollowerConfig,
    text: &str,
) -> Result<FieldConfig, ConfigError> {
    let d = FieldConfig::default();
    let steps = f.pattern.as_deref().unwrap_or(&[]);
    let mut pattern = TurnPattern::default();
    for (i, text) in steps.iter().enumerate() {
        let step = row_core::TurnStep::parse(text).map_err(|e| {
            ConfigError::invalid(
                format!("field.pattern[{i}]"),
                format!(
                    "is not a turn such as \"1L\" or \"2R\": {e} (got \"{}\")",
                    excerpt(text)
                ),
            )
        })?;
        pattern
            .push(step)
            .map_err(|e| ConfigError::invalid("field.pattern", e.to_string()))?;
    }
    pattern.serpentine_first = match f.first_turn.as_deref().unwrap_or("left") {
        "left" => TurnSide::Left,
        "right" => TurnSide::Right,
        other => {
            return Err(ConfigError::invalid(
                "field.first_turn",
                format!("must be \"left\" or \"right\" (got \"{}\")", excerpt(other)),
            ))
        }
    };
    let lanes = f
        .lanes
        .unwrap_or(if pattern.is_serpentine() { d.lanes } else { 0 });
    if pattern.is_serpentine() && lanes == 0 {
        return Err(ConfigError::invalid(
            "field.lanes",
            "must be at least 1 for a serpentine (no field.pattern)",
        ));
    }
    let row_end = f.row_end.unwrap_or_default();
    row_end
        .validate()
        .map_err(|e| field_error(Some(text), e, true))?;
    // Fields the file has no key for keep row-core's defaults.
    #[allow(clippy::needless_update)]
    let config = FieldConfig {
        lane_width: follower.finder.nominal_lane_width,
        headland: f.headland.unwrap_or(d.headland),
        lanes,
        pattern,
        row_end,
        turn_speed: f.turn_speed.unwrap_or(d.turn_speed),
        max_turn_radius: f.max_turn_radius.unwrap_or(d.max_turn_radius),
        max_yaw_rate: f.max_yaw_rate.unwrap_or(d.max_yaw_rate),
        robot_length: f.robot_length.unwrap_or(d.robot_length),
        robot_width: f.robot_width.unwrap_or(d.robot_width),
        lidar_ahead: f.lidar_ahead.unwrap_or(d.lidar_ahead),
        clearance: f.clearance.unwrap_or(d.clearance),
        min_row_travel: f.min_row_travel.unwrap_or(d.min_row_travel),
        entry_scans: f.entry_scans.unwrap_or(d.entry_scans),
        entry_depth: f.entry_depth.unwrap_or(d.entry_depth),
        phase_timeout: f.phase_timeout.unwrap_or(d.phase_timeout),
        max_back_up: f.max_back_up.unwrap_or(d.max_back_up),
        ..d
    };
    config
        .validate()
        .map_err(|e| field_error(Some(text), e, false))?;
    Ok(config)
}

fn resolve_motors(m: &RawMotors) -> Result<MotorsConfig, ConfigError> {
    let root = m
        .root
        .clone()
        .unwrap_or_else(|| PathBuf::from(SYSFS_PWM_ROOT));
    let chip = m.chip.unwrap_or(0);
    let left_channel = m.left_channel.unwrap_or(0);
    let right_channel = m.right_channel.unwrap_or(1);
    if left_channel == right_channel {
        return Err(ConfigError::invalid(
            "motors.right_channel",
            format!("must differ from motors.left_channel (both are {left_channel})"),
        ));
    }
    let period_us = within(
        "motors.period_us",
        m.period_us.unwrap_or(20_000.0),
        2_500.0,
        60_000.0,
    )?;
    let neutral_us = within(
        "motors.neutral_us",
        m.neutral_us.unwrap_or(1_500.0),
        500.0,
        2_500.0,
    )?;
    let full_scale_us = within(
        "motors.full_scale_us",
        m.full_scale_us.unwrap_or(500.0),
        1.0,
        1_000.0,
    )?;
    let min_us = within("motors.min_us", m.min_us.unwrap_or(1_000.0), 500.0, 2_500.0)?;
    let max_us = within("motors.max_us", m.max_us.unwrap_or(2_000.0), 500.0, 2_500.0)?;
    if !(min_us <= neutral_us && neutral_us <= max_us) {
        return Err(ConfigError::invalid(
            "motors.neutral_us",
            format!("({neutral_us} µs) must lie between motors.min_us ({min_us}) and motors.max_us ({max_us})"),
        ));
    }
    if max_us >= period_us {
        return Err(ConfigError::invalid(
            "motors.max_us",
            format!("({max_us} µs) must be shorter than motors.period_us ({period_us})"),
        ));
    }
    let full_speed = within("motors.full_speed", m.full_speed.unwrap_or(1.2), 0.01, 10.0)?;
    let export_timeout = seconds(
        "motors.export_timeout",
        m.export_timeout.unwrap_or(2.0),
        60.0,
    )?;
    let ppm = PpmMapping::new(PpmSettings {
        period_us,
        neutral_us,
        full_scale_us,
        min_us,
        max_us,
        full_speed,
        reversed: false,
    })
    .map_err(|e| ConfigError::invalid("motors", e.to_string()))?;
    let pwm = |channel| SysfsPwmConfig {
        root: root.clone(),
        chip,
        channel,
        // Whole µs in, so the product is exact and far below u32::MAX.
        period_ns: (period_us * 1000.0).round() as u32,
        neutral_ns: (neutral_us * 1000.0).round() as u32,
        export_timeout,
    };
    Ok(MotorsConfig {
        left: pwm(left_channel),
        right: pwm(right_channel),
        left_ppm: ppm.with_reversed(m.left_reversed.unwrap_or(false)),
        right_ppm: ppm.with_reversed(m.right_reversed.unwrap_or(false)),
    })
}

fn resolve_imu(i: &RawImu) -> Result<Bno055Config, ConfigError> {
    let d = Bno055Config::default();
    let address = i.address.unwrap_or(d.address);
    if address != 0x28 && address != 0x29 {
        return Err(ConfigError::invalid(
            "imu.address",
            format!("must be 0x28 or 0x29 (got {address:#04x})"),
        ));
    }
    let bias_samples = i.bias_samples.unwrap_or(d.bias.samples);
    if !(10..=10_000).contains(&bias_samples) {
        return Err(ConfigError::invalid(
            "imu.bias_samples",
            format!("must be between 10 and 10000 (got {bias_samples})"),
        ));
    }
    Ok(Bno055Config {
        bus: i.bus.clone().unwrap_or(d.bus),
        address,
        inverted: i.inverted.unwrap_or(false),
        sample_period_us: seconds_us("imu.sample_period", i.sample_period.unwrap_or(0.01), 1.0)?,
        calibration_file: i.calibration_file.clone(),
        bias: BiasConfig {
            samples: bias_samples,
            max_sd: positive("imu.bias_max_sd", i.bias_max_sd.unwrap_or(d.bias.max_sd))?,
            max_deviation: positive(
                "imu.bias_max_deviation",
                i.bias_max_deviation.unwrap_or(d.bias.max_deviation),
            )?,
            max_bias: positive("imu.bias_max", i.bias_max.unwrap_or(d.bias.max_bias))?,
        },
    })
}

fn resolve_encoders(
    e: &RawEncoders,
    wheel_radius: f32,
    ticks_per_rev: u32,
    mixer: SkidSteerMixer,
) -> Result<HallEncoderConfig, ConfigError> {
    let d = HallEncoderConfig::default();
    let left_lines = e.left_lines.clone().unwrap_or(d.left_lines);
    let right_lines = e.right_lines.clone().unwrap_or(d.right_lines);
    if left_lines.is_empty() && right_lines.is_empty() {
        return Err(ConfigError::invalid(
            "encoders.left_lines",
            "and encoders.right_lines must not both be empty (use encoders = \"none\")",
        ));
    }
    let mut seen = Vec::new();
    for (key, lines) in [
        ("encoders.left_lines", &left_lines),
        ("encoders.right_lines", &right_lines),
    ] {
        for l in lines {
            if seen.contains(l) {
                return Err(ConfigError::invalid(key, format!("lists line {l} twice")));
            }
            seen.push(*l);
        }
    }
    let edge = match e.edge.as_deref().unwrap_or("rising") {
        "rising" => TickEdge::Rising,
        "falling" => TickEdge::Falling,
        "both" => TickEdge::Both,
        other => {
            return Err(ConfigError::invalid(
                "encoders.edge",
                format!(
                    "must be \"rising\", \"falling\" or \"both\" (got \"{}\")",
                    excerpt(other)
                ),
            ))
        }
    };
    let debounce = non_negative("encoders.debounce", e.debounce.unwrap_or(0.0002))?;
    if debounce > 0.1 {
        return Err(ConfigError::invalid(
            "encoders.debounce",
            format!("must be at most 0.1 s (got {debounce})"),
        ));
    }
    let min_interval = non_negative("encoders.min_interval", e.min_interval.unwrap_or(0.0005))?;
    let timeout_us = seconds_us("encoders.timeout", e.timeout.unwrap_or(0.25), 10.0)?;
    let min_interval_us = (f64::from(min_interval) * 1e6).round() as u64;
    if min_interval_us >= timeout_us {
        return Err(ConfigError::invalid(
            "encoders.min_interval",
            "must be shorter than encoders.timeout",
        ));
    }
    let window = e.window.unwrap_or(4);
    if !(2..=crate::devices::hall_encoders::MAX_WINDOW).contains(&window) {
        return Err(ConfigError::invalid(
            "encoders.window",
            format!(
                "must be between 2 and {} (got {window})",
                crate::devices::hall_encoders::MAX_WINDOW
            ),
        ));
    }
    Ok(HallEncoderConfig {
        chip: e.chip.clone().unwrap_or(d.chip),
        left_lines,
        right_lines,
        edge,
        pull_up: e.pull_up.unwrap_or(false),
        debounce_us: (f64::from(debounce) * 1e6).round() as u32,
        ticks: TickConfig {
            ticks_per_rev,
            wheel_radius,
            timeout_us,
            min_interval_us,
            window,
        },
        sample_period_us: seconds_us(
            "encoders.sample_period",
            e.sample_period.unwrap_or(0.02),
            1.0,
        )?,
        mixer,
    })
}

/// The follower's settings as written; row-core's own checks decide what is
/// acceptable. Without `finder.box_half_width` the box follows `lane_width`,
/// as row-core's `RowFinderConfig::for_lane_width` does.
fn resolve_follower(
    raw: &RawDriveConfig,
    box_half_width_given: bool,
) -> Result<FollowerConfig, row_core::ConfigError> {
    let mut finder = raw.finder;
    if !box_half_width_given {
        finder.box_half_width = finder.nominal_lane_width;
    }
    let config = FollowerConfig {
        speed: raw.speed,
        finder,
        ekf: raw.ekf,
        guidance: raw.guidance,
        pid: raw.pid,
        max_prediction_step: raw.prediction.max_step,
        max_motion_gap: raw.prediction.max_motion_gap,
    };
    config.validate()?;
    Ok(config)
}

/// A row-core check that failed, named by its key in the file, with the value
/// as written there (or "the default" for a key the file leaves out).
fn core_error(text: &str, error: row_core::ConfigError) -> ConfigError {
    let key = core_key(error.field);
    let written =
        super::written_value(text, &key).map_or_else(|| "the default".to_string(), |v| excerpt(&v));
    ConfigError::invalid(key.clone(), format!("{} (got {written})", core_rule(&key)))
}

/// What row-core's follower checks accept for a key of the file, as the end
/// of a sentence (each rule as its `validate` states it).
fn core_rule(key: &str) -> String {
    use row_core::row_finder::{MAX_BINS, MAX_LANE_WIDTH, MIN_LANE_WIDTH};
    let above = "must be a finite number above 0";
    let zero_or_more = "must be a finite number, 0 or more";
    match key {
        "speed" => "must be between 0 and 5 m/s".into(),
        "prediction.max_step" | "prediction.max_motion_gap" => format!("{above} s"),
        "finder.lane_width" => {
            format!("must be between {MIN_LANE_WIDTH} and {MAX_LANE_WIDTH} m")
        }
        "finder.box_x_min" => format!("{zero_or_more} m"),
        "finder.box_x_max" => "must be a finite number beyond finder.box_x_min, in m".into(),
        "finder.box_half_width" => format!("{above} m"),
        "finder.bin_width" => {
            format!("{above} m that cuts finder.box_half_width into at most {MAX_BINS} bins")
        }
        "finder.peak_neighbours" => format!("must be below {MAX_BINS}"),
        "finder.min_points" => "must be at least 2".into(),
        "finder.min_line_length" => format!("{zero_or_more} m"),
        "finder.max_residual_sd" | "finder.max_distance_jump" | "finder.trim_floor" => {
            format!("{above} m")
        }
        "finder.trim_sigmas" | "ekf.q_period" | "guidance.c" | "guidance.e" => above.into(),
        "finder.max_line_tilt" => "must be above 0 and at most 1.5708 rad (a right angle)".into(),
        "finder.trim_passes" => "must be between 0 and 8".into(),
        "ekf.q" | "ekf.r" | "ekf.initial_variance" => {
            "must hold only finite numbers above 0".into()
        }
        "guidance.b" => format!("{above}, with c · b^c · e^c above 0 too"),
        "guidance.d_ref" => "must be between -1 and 1 m".into(),
        "pid.kp" | "pid.ki" | "pid.kd" | "pid.integral_limit" => zero_or_more.into(),
        "pid.output_limit" => above.into(),
        _ => "is out of range or not finite".into(),
    }
}

/// Microseconds in seconds, for a message.
fn us_in_s(us: u64) -> f64 {
    us as f64 * 1e-6
}

/// The error of the timeout `key`, `value_us` µs, for being shorter than
/// `rule` says (the rule names its own length).
fn too_short(key: &str, value_us: u64, rule: &str) -> ConfigError {
    ConfigError::invalid(
        key,
        format!("({} s) must be at least {rule}", us_in_s(value_us)),
    )
}

fn resolve_timeouts(
    raw: &RawDriveConfig,
    rate_hz: f32,
    imu: Option<&Bno055Config>,
    encoders: Option<&HallEncoderConfig>,
) -> Result<NavigatorConfig, ConfigError> {
    let t = &raw.timeouts;
    let scaled = NavigatorConfig::for_scan_rate(rate_hz);
    // The timeout `timeouts.NAME` as given (seconds, at most `max_s`), else
    // the one scaled to the rate.
    let timeout = |name: &str, given: Option<f32>, max_s: f32, scaled_us: u64| {
        given.map_or(Ok(scaled_us), |s| {
            seconds_us(&format!("timeouts.{name}"), s, max_s)
        })
    };
    let scan_timeout_us = timeout("scan", t.scan, 10.0, scaled.scan_timeout_us)?;
    let period_us = (1e6 / f64::from(rate_hz)) as u64;
    if scan_timeout_us < 2 * period_us {
        let rule = format!(
            "two scan periods at lidar.rate = {rate_hz} Hz ({} s)",
            us_in_s(2 * period_us)
        );
        return Err(too_short("timeouts.scan", scan_timeout_us, &rule));
    }
    let max_scan_age_us = timeout("scan_age", t.scan_age, 10.0, scaled.max_scan_age_us)?;
    if max_scan_age_us < period_us {
        let rule = format!(
            "one scan period at lidar.rate = {rate_hz} Hz ({} s), at most 10 s",
            us_in_s(period_us)
        );
        return Err(too_short("timeouts.scan_age", max_scan_age_us, &rule));
    }
    let min_scan_rate_percent = match t.min_scan_rate {
        // Within [0, 1]: the product rounds into 0..=100.
        Some(f) => (within("timeouts.min_scan_rate", f, 0.0, 1.0)? * 100.0).round() as u32,
        None => scaled.min_scan_rate_percent,
    };
    let motion_timeout_us = timeout("motion", t.motion, 10.0, scaled.motion_timeout_us)?;
    for (key, period) in [
        ("imu.sample_period", imu.map(|i| i.sample_period_us)),
        (
            "encoders.sample_period",
            encoders.map(|e| e.sample_period_us),
        ),
    ] {
        if let Some(p) = period.filter(|p| motion_timeout_us < 2 * p) {
            let rule = format!("twice {key} ({} s)", us_in_s(p));
            return Err(too_short("timeouts.motion", motion_timeout_us, &rule));
        }
    }
    let row_loss_timeout_us = timeout("row_loss", t.row_loss, 60.0, scaled.row_loss_timeout_us)?;
    let headland_timeout_us = timeout("headland", t.headland, 600.0, scaled.headland_timeout_us)?;
    Ok(NavigatorConfig {
        headland_timeout_us,
        scan_timeout_us,
        max_scan_age_us,
        min_scan_rate_percent,
        clock_drift_ppm: scaled.clock_drift_ppm,
        scan_period_us: scaled.scan_period_us,
        identical_scans_limit: scaled.identical_scans_limit,
        motion_timeout_us,
        row_loss_timeout_us,
    })
}
