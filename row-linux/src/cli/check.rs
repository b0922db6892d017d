//! `row-follow check --config FILE [--wheels]`: opens every configured device
//! and prints one line per check, with what to fix when it fails.
//!
//! Order: the motor outputs first (opened at neutral, exactly as `drive`
//! opens them, and left at neutral), then the BNO055, the encoders and the
//! LiDAR. Only neutral is ever written: `check` never moves the robot.
//!
//! Lines start with `ok`, `FAIL`, `warn` (worth knowing, not a failure, e.g.
//! no rows in view on the bench) or `skip` (a device the configuration says
//! the robot does not have). Exit code 0 when nothing failed, 1 otherwise, 2
//! for a configuration that does not load.

use std::fmt;
use std::path::PathBuf;
use std::time::{Duration, Instant as StdInstant};

use embedded_hal::delay::DelayNs;
use embedded_hal::i2c::I2c;
use row_core::{BeamGeometry, Scan, UST10LX_BEAMS};
use row_hal::WheelOdometry;

use crate::config::{self, DriveConfig};
use crate::devices::{
    Bno055Config, Bno055Error, Bno055Gyro, Clock, HallEncoderConfig, HallEncoders, MonotonicClock,
    Side, SysfsPwm, SysfsPwmConfig,
};
use crate::scip::{ClientConfig, ClientError, SensorParams, Ust10lx};

use super::output::{note, Out};
use super::CliError;

/// Arguments of `check`.
#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// Drive configuration (TOML), the one `drive` will use.
    #[arg(long, value_name = "FILE")]
    pub config: PathBuf,
    /// Also check that both encoders tick: turn each wheel by hand when asked.
    #[arg(long)]
    pub wheels: bool,
    /// How long to wait for the wheels to be turned, seconds.
    #[arg(long, value_name = "S", default_value_t = 20.0)]
    pub wheels_timeout: f32,
    /// How long to count scans for the rate, seconds.
    #[arg(long, value_name = "S", default_value_t = 1.0)]
    pub rate_window: f32,
}

/// The outcome of one check.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// Passed.
    Ok,
    /// Worth knowing, not a failure.
    Warn,
    /// Failed: `drive` would not work.
    Fail,
    /// Not configured.
    Skip,
}

/// One line of the report.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckLine {
    /// What was checked (`lidar`, `lidar rate`, `imu`, `motors left`, …).
    pub what: String,
    /// The outcome.
    pub verdict: Verdict,
    /// What was found.
    pub found: String,
    /// What to do about it (for a failure or a warning).
    pub fix: Option<String>,
}

impl CheckLine {
    fn new(what: impl Into<String>, verdict: Verdict, found: impl Into<String>) -> Self {
        CheckLine {
            what: what.into(),
            verdict,
            found: found.into(),
            fix: None,
        }
    }

    fn ok(what: impl Into<String>, found: impl Into<String>) -> Self {
        Self::new(what, Verdict::Ok, found)
    }

    fn fail(what: impl Into<String>, found: impl Into<String>, fix: impl Into<String>) -> Self {
        Self::new(what, Verdict::Fail, found).with_fix(fix)
    }

    fn with_fix(mut self, fix: impl Into<String>) -> Self {
        self.fix = Some(fix.into());
        self
    }
}

impl fmt::Display for CheckLine {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let tag = match self.verdict {
            Verdict::Ok => "ok  ",
            Verdict::Warn => "warn",
            Verdict::Fail => "FAIL",
            Verdict::Skip => "skip",
        };
        write!(f, "{tag}  {}: {}", self.what, self.found)?;
        if let Some(fix) = &self.fix {
            write!(f, " -> {fix}")?;
        }
        Ok(())
    }
}

/// Settings of the checks that take time.
#[derive(Clone, Copy, Debug)]
pub struct CheckOptions {
    /// Wait for both wheels to tick.
    pub wheels: bool,
    /// Longest wait for the wheels.
    pub wheels_timeout: Duration,
    /// Time to count scans over.
    pub rate_window: Duration,
}

fn seconds(flag: &str, v: f32, max: f32) -> Result<Duration, CliError> {
    if v.is_finite() && v > 0.0 && v <= max {
        Ok(Duration::from_secs_f32(v))
    } else {
        Err(CliError::BadInput(format!(
            "--{flag} must be above 0 and at most {max} s, not {v}"
        )))
    }
}

/// Runs `check`.
pub fn run(args: &CheckArgs) -> Result<(), CliError> {
    let options = CheckOptions {
        wheels: args.wheels,
        wheels_timeout: seconds("wheels-timeout", args.wheels_timeout, 600.0)?,
        rate_window: seconds("rate-window", args.rate_window, 60.0)?,
    };
    let cfg = config::load(&args.config).map_err(|e| CliError::BadInput(e.to_string()))?;
    for w in &cfg.warnings {
        note(format_args!("warning: {w}"));
    }
    let mut out = Out::new(std::io::stdout(), "stdout");
    let mut failed = Vec::new();
    check_all(&cfg, &options, |line| {
        if line.verdict == Verdict::Fail {
            failed.push(line.what.clone());
        }
        let _ = out.line(&line);
    });
    let _ = out.flush();
    if failed.is_empty() {
        Ok(())
    } else {
        Err(CliError::Runtime(format!(
            "{} check{} failed: {}",
            failed.len(),
            if failed.len() == 1 { "" } else { "s" },
            failed.join(", ")
        )))
    }
}

/// Runs every check on the devices `cfg` names, handing each line to
/// `report` as soon as it is known.
pub fn check_all(cfg: &DriveConfig, options: &CheckOptions, mut report: impl FnMut(CheckLine)) {
    report(check_pwm("motors left", &cfg.motors.left));
    report(check_pwm("motors right", &cfg.motors.right));
    match &cfg.imu {
        Some(imu) => report(check_imu(imu)),
        None => report(CheckLine::new(
            "imu",
            Verdict::Skip,
            "imu = \"none\" (pipeline pl)",
        )),
    }
    match &cfg.encoders {
        Some(enc) => check_encoders(enc, options, &mut report),
        None => report(CheckLine::new(
            "encoders",
            Verdict::Skip,
            "encoders = \"none\" (pipeline pl)",
        )),
    }
    check_lidar(cfg, options.rate_window, &mut report);
}

const OVERLAY: &str = "dtoverlay=pwm-2chan,pin=12,func=4,pin2=13,func2=4";

/// Opens one PWM channel at neutral (as `drive` does), reads the pulse back,
/// and leaves it at neutral.
pub fn check_pwm(what: &str, c: &SysfsPwmConfig) -> CheckLine {
    let dir = c.channel_dir();
    let pwm = match SysfsPwm::open(c) {
        Ok(p) => p,
        Err(e) => {
            let fix = if c.chip_dir().exists() {
                "run as root or give the user write access to the channel (a udev rule for the pwm subsystem), and check the channel number".to_string()
            } else {
                format!(
                    "no {} on this machine: add `{OVERLAY}` to /boot/firmware/config.txt (/boot/config.txt before Bookworm), reboot, and check `ls {}`",
                    c.chip_dir().display(),
                    c.root.display()
                )
            };
            return CheckLine::fail(what, e.to_string(), fix);
        }
    };
    match pwm.read_duty_ns() {
        Ok(ns) if ns == u64::from(c.neutral_ns) => CheckLine::ok(
            what,
            format!(
                "{} exported, {:.0} Hz, holding neutral {:.3} ms",
                dir.display(),
                1e9 / f64::from(c.period_ns.max(1)),
                ns as f64 * 1e-6
            ),
        ),
        Ok(ns) => CheckLine::fail(
            what,
            format!(
                "{} holds {:.3} ms after neutral ({:.3} ms) was written",
                dir.display(),
                ns as f64 * 1e-6,
                f64::from(c.neutral_ns) * 1e-6
            ),
            "another program is driving this channel: stop it (`systemctl stop row-follow`)",
        ),
        Err(e) => CheckLine::fail(what, e.to_string(), "check the channel's sysfs files"),
    }
}

/// Opens the BNO055 on its bus and checks it (see [`check_imu_on`]).
pub fn check_imu(c: &Bno055Config) -> CheckLine {
    match linux_embedded_hal::I2cdev::new(&c.bus) {
        Ok(i2c) => check_imu_on(i2c, c, &mut linux_embedded_hal::Delay),
        Err(e) => CheckLine::fail(
            "imu",
            format!("cannot open {}: {e}", c.bus.display()),
            "enable I2C (`dtparam=i2c_arm=on` and `dtparam=i2c_arm_baudrate=10000` in config.txt, for the BNO055's clock stretching), reboot, and check `ls /dev/i2c-*`; the user needs the i2c group",
        ),
    }
}

/// Starts the BNO055 on `i2c` as `drive` does (reset, calibration profile,
/// IMU mode, gyro bias with the robot still) and reports the chip's
/// calibration status and the bias.
pub fn check_imu_on<I, E>(i2c: I, c: &Bno055Config, delay: &mut impl DelayNs) -> CheckLine
where
    I: I2c<Error = E>,
    E: embedded_hal::i2c::Error + fmt::Debug,
{
    let at = format!("0x{:02x} on {}", c.address, c.bus.display());
    let mut gyro = match Bno055Gyro::start(i2c, c, MonotonicClock, delay) {
        Ok(g) => g,
        Err(e) => {
            let fix = match &e {
                Bno055Error::I2c(_) => format!(
                    "nothing answers at 0x{:02x}: check SDA (GPIO 2), SCL (GPIO 3), 3.3 V and ground; `i2cdetect -y 1` should show 28 or 29 (then set imu.address)",
                    c.address
                ),
                Bno055Error::InvalidChipId(_) => "another chip answers at this address: set imu.address to the BNO055's (0x28 or 0x29)".into(),
                Bno055Error::BadAddress(_) => "set imu.address to 0x28 or 0x29".into(),
                Bno055Error::Bias(_) => "keep the robot still (motors off, nobody touching it) and run the check again".into(),
                Bno055Error::CalibrationFile(_) => "delete or fix the calibration file (imu.calibration_file); it is saved again once the chip is calibrated".into(),
                _ => "check the wiring and the imu section of the configuration".into(),
            };
            return CheckLine::fail("imu", format!("BNO055 {at}: {e}"), fix);
        }
    };
    let bias = gyro.bias();
    let profile = if gyro.calibration_loaded() {
        "calibration profile loaded"
    } else {
        "no calibration profile"
    };
    let status = match gyro.calibration_status() {
        Ok(s) => format!(
            "calibration sys {} gyro {} accel {} mag {} (3 = calibrated)",
            s.sys, s.gyr, s.acc, s.mag
        ),
        Err(e) => {
            return CheckLine::fail(
                "imu",
                format!("BNO055 {at} stopped answering: {e}"),
                "check the wiring; a loose connector often fails under vibration",
            )
        }
    };
    CheckLine::ok(
        "imu",
        format!(
            "BNO055 answers at {at}; {status}, {profile}; gyro bias {:+.3} °/s (sd {:.3} °/s over {} samples, robot still)",
            bias.bias.to_degrees(),
            bias.sd.to_degrees(),
            bias.samples
        ),
    )
}

fn lines(l: &[u32]) -> String {
    l.iter().map(u32::to_string).collect::<Vec<_>>().join(", ")
}

fn check_encoders(
    c: &HallEncoderConfig,
    options: &CheckOptions,
    report: &mut impl FnMut(CheckLine),
) {
    let mut enc = match HallEncoders::open(c) {
        Ok(e) => e,
        Err(e) => {
            report(CheckLine::fail(
                "encoders",
                e.to_string(),
                format!(
                    "check encoders.chip ({}) and the line numbers (BCM GPIO): `gpioinfo` lists them and what holds them; the user needs the gpio group",
                    c.chip.display()
                ),
            ));
            return;
        }
    };
    report(CheckLine::ok(
        "encoders",
        format!(
            "lines {} (left) and {} (right) on {} requested",
            lines(&c.left_lines),
            lines(&c.right_lines),
            c.chip.display()
        ),
    ));
    if !options.wheels {
        return;
    }
    note(format_args!(
        "turn each wheel by hand now (waiting up to {:.0} s)",
        options.wheels_timeout.as_secs_f32()
    ));
    let clock = MonotonicClock;
    let seen = wait_for_wheels(options.wheels_timeout, || {
        enc.poll_speed().map_err(|e| e.to_string())?;
        let now = clock.now();
        let turning = |side| {
            enc.model()
                .side_speed(side, now)
                .is_some_and(|v| v.abs() > 0.0)
        };
        Ok((turning(Side::Left), turning(Side::Right)))
    });
    report(wheels_line(seen, options.wheels_timeout, c));
}

/// What [`wait_for_wheels`] saw.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WheelsSeen {
    /// The left side ticked.
    pub left: bool,
    /// The right side ticked.
    pub right: bool,
    /// Reading the encoders failed.
    pub error: Option<String>,
}

/// Polls `poll` (which says whether each side is turning now) every 5 ms
/// until both sides have turned at least once, `timeout` passes, or `poll`
/// fails.
pub fn wait_for_wheels(
    timeout: Duration,
    mut poll: impl FnMut() -> Result<(bool, bool), String>,
) -> WheelsSeen {
    let deadline = StdInstant::now() + timeout;
    let mut seen = WheelsSeen {
        left: false,
        right: false,
        error: None,
    };
    loop {
        match poll() {
            Ok((l, r)) => {
                seen.left |= l;
                seen.right |= r;
            }
            Err(e) => {
                seen.error = Some(e);
                return seen;
            }
        }
        if (seen.left && seen.right) || StdInstant::now() >= deadline {
            return seen;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn wheels_line(seen: WheelsSeen, timeout: Duration, c: &HallEncoderConfig) -> CheckLine {
    if let Some(e) = seen.error {
        return CheckLine::fail("wheels", e, "check the encoder wiring");
    }
    let missing: Vec<(&str, &[u32])> = [
        ("left", seen.left, c.left_lines.as_slice()),
        ("right", seen.right, c.right_lines.as_slice()),
    ]
    .into_iter()
    .filter(|(_, ok, _)| !ok)
    .map(|(name, _, l)| (name, l))
    .collect();
    if missing.is_empty() {
        return CheckLine::ok("wheels", "both sides ticked while turned by hand");
    }
    let names = missing
        .iter()
        .map(|(n, l)| format!("{n} (line {})", lines(l)))
        .collect::<Vec<_>>()
        .join(" and ");
    CheckLine::fail(
        "wheels",
        format!("no tick from the {names} within {:.0} s", timeout.as_secs_f32()),
        "turn the wheel a full turn; check the sensor's supply, signal wire and magnet gap (`gpiomon` on the line shows edges), and try pull_up = true for open-collector sensors",
    )
}

/// `PP` geometry of a UST-10LX: (AMIN, AMAX, ARES, AFRT).
const UST10LX_STEPS: (u32, u32, u32, u32) = (0, 1080, 1440, 540);

/// One line on the sensor's `PP` geometry.
pub fn geometry_line(p: &SensorParams) -> CheckLine {
    let found = format!(
        "{} steps of {:.3}°, front at step {} (AMIN {}, AMAX {}, ARES {}, AFRT {}; model {:?})",
        p.steps(),
        360.0 / f64::from(p.ares.max(1)),
        p.afrt,
        p.amin,
        p.amax,
        p.ares,
        p.afrt,
        p.model
    );
    if (p.amin, p.amax, p.ares, p.afrt) == UST10LX_STEPS {
        CheckLine::ok("lidar geometry", format!("a UST-10LX's: {found}"))
    } else {
        CheckLine::fail(
            "lidar geometry",
            format!("not a UST-10LX's: {found}"),
            "row-follow reads 1081 steps of 0.25° with the front at step 540 (AMIN 0, AMAX 1080, ARES 1440, AFRT 540): connect a UST-10LX, or check that [lidar] address points at it and not at another sensor",
        )
    }
}

/// One line on the measured scan rate against the configured one.
pub fn rate_line(
    measured_hz: f32,
    configured_hz: f32,
    sensor_rpm: u32,
    window: Duration,
) -> CheckLine {
    let found = format!(
        "{measured_hz:.1} scans/s over {:.1} s (configured {configured_hz} Hz, the sensor reports {:.1} Hz)",
        window.as_secs_f32(),
        sensor_rpm as f32 / 60.0
    );
    if (measured_hz - configured_hz).abs() <= 0.1 * configured_hz {
        CheckLine::ok("lidar rate", found)
    } else {
        CheckLine::fail(
            "lidar rate",
            found,
            format!(
                "set lidar.rate = {:.0} to what the sensor sends, or find what drops scans (a 10 Mb/s link, a busy switch, a loaded Pi: `top`)",
                measured_hz
            ),
        )
    }
}

fn lidar_unreachable(cfg: &DriveConfig, e: &ClientError) -> CheckLine {
    let addr = cfg.lidar.address;
    CheckLine::fail(
        "lidar",
        format!("no UST-10LX at {addr}: {e}"),
        format!(
            "check the sensor's power (green LED) and Ethernet cable; give the Pi's Ethernet an address in the sensor's subnet (e.g. 192.168.0.2/24 for the factory 192.168.0.10) and try `ping {}`; lidar.address and lidar.port must be the sensor's",
            addr.ip()
        ),
    )
}

/// Connects to the LiDAR, checks its geometry, counts scans over `window`
/// and runs the configured pipeline's row finder on the last scan.
pub fn check_lidar(cfg: &DriveConfig, window: Duration, report: &mut impl FnMut(CheckLine)) {
    let mut cc = ClientConfig::new(cfg.lidar.address);
    cc.connect_timeout = cfg.lidar.connect_timeout;
    // A scan every 25 ms: two rate periods (or 0.5 s) is plenty for one reply.
    cc.read_timeout = Duration::from_secs_f32((2.0 / cfg.lidar.rate_hz.max(1.0)).max(0.5));
    let mut client = match Ust10lx::connect(cc) {
        Ok(c) => c,
        Err(e) => {
            report(lidar_unreachable(cfg, &e));
            return;
        }
    };
    let Some(params) = client.params().cloned() else {
        report(CheckLine::fail(
            "lidar",
            "connected but no sensor parameters",
            "power-cycle the sensor",
        ));
        return;
    };
    report(CheckLine::ok(
        "lidar",
        format!("reachable at {}", cfg.lidar.address),
    ));
    let geometry = geometry_line(&params);
    let geometry_ok = geometry.verdict == Verdict::Ok;
    report(geometry);
    if !geometry_ok {
        client.stop();
        return;
    }
    let mut scan = Box::new(Scan::<UST10LX_BEAMS>::empty(BeamGeometry::UST10LX));
    let mut first: Option<StdInstant> = None;
    let mut last = StdInstant::now();
    let mut scans = 0u32;
    let mut errors = 0u32;
    let mut last_error = None;
    let started = StdInstant::now();
    // Bounded: every read returns within the read timeout.
    while started.elapsed() < window + Duration::from_secs(2) {
        match client.read_scan(&mut scan) {
            Ok(meta) => {
                if first.is_none() {
                    first = Some(meta.received);
                } else {
                    scans += 1;
                }
                last = meta.received;
                if first.is_some_and(|f| last.duration_since(f) >= window) {
                    break;
                }
            }
            Err(e) => {
                errors += 1;
                let lost = e.disconnected();
                last_error = Some(e.to_string());
                if lost {
                    break;
                }
            }
        }
    }
    client.stop();
    let Some(first) = first.filter(|_| scans > 0) else {
        report(CheckLine::fail(
            "lidar rate",
            format!(
                "no scans arrived ({})",
                last_error.unwrap_or_else(|| "nothing received".into())
            ),
            "power-cycle the sensor; if another program holds its connection (a second row-follow), stop it",
        ));
        return;
    };
    let span = last.duration_since(first).as_secs_f32().max(1e-3);
    let mut rate = rate_line(
        scans as f32 / span,
        cfg.lidar.rate_hz,
        params.scan_rpm,
        last.duration_since(first),
    );
    if errors > 0 {
        rate.found.push_str(&format!(
            "; {errors} bad replies skipped (last: {})",
            last_error.unwrap_or_default()
        ));
    }
    report(rate);
    report(rows_line(cfg, &scan));
}

/// Runs the configured pipeline on one scan: are both rows in view?
pub fn rows_line(cfg: &DriveConfig, scan: &Scan<UST10LX_BEAMS>) -> CheckLine {
    let mut follower = match cfg.build_follower() {
        Ok(f) => f,
        Err(e) => return CheckLine::fail("rows", e.to_string(), "fix the configuration"),
    };
    let step = match follower.on_scan(scan) {
        Ok(s) => s,
        Err(e) => {
            return CheckLine::fail(
                "rows",
                format!("the pipeline refused the scan: {e:?}"),
                "check the LiDAR's geometry",
            )
        }
    };
    let m = step.report.measurement;
    let side = |valid: bool, fit: &row_core::row_finder::SideFit| {
        if valid {
            format!("at {:.2} m", fit.distance)
        } else {
            format!("not found ({:?})", fit.verdict)
        }
    };
    let found = format!(
        "{} scan points valid; left row {}, right row {}",
        scan.valid_count(),
        side(m.valid_left, &m.left),
        side(m.valid_right, &m.right)
    );
    if m.valid_left && m.valid_right {
        CheckLine::ok(
            "rows",
            format!("{found}; heading {:+.1}°", m.heading.to_degrees()),
        )
    } else {
        CheckLine::new("rows", Verdict::Warn, found).with_fix(format!(
            "fine on the bench; in the field put the robot between two rows, check finder.lane_width ({} m) and the box ({}..{} m ahead, ±{} m), and that the LiDAR is level and unobstructed",
            cfg.follower.finder.nominal_lane_width,
            cfg.follower.finder.box_x_min,
            cfg.follower.finder.box_x_max,
            cfg.follower.finder.box_half_width
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ust10lx_geometry_passes_and_another_fails_with_a_fix() {
        let p = SensorParams::ust10lx();
        let ok = geometry_line(&p);
        assert_eq!(ok.verdict, Verdict::Ok, "{ok}");
        assert!(ok.found.contains("1081 steps of 0.250°"), "{ok}");
        let urg = SensorParams {
            model: "URG-04LX".into(),
            amin: 44,
            amax: 725,
            ares: 1024,
            afrt: 384,
            ..SensorParams::ust10lx()
        };
        let bad = geometry_line(&urg);
        assert_eq!(bad.verdict, Verdict::Fail);
        assert!(bad.found.contains("682 steps"), "{bad}");
        assert!(bad.to_string().contains("AFRT 540"), "{bad}");
    }

    #[test]
    fn the_rate_passes_within_ten_percent() {
        let w = Duration::from_secs(1);
        assert_eq!(rate_line(39.0, 40.0, 2400, w).verdict, Verdict::Ok);
        assert_eq!(rate_line(44.0, 40.0, 2400, w).verdict, Verdict::Ok);
        let slow = rate_line(20.0, 40.0, 2400, w);
        assert_eq!(slow.verdict, Verdict::Fail);
        assert!(slow.to_string().contains("lidar.rate = 20"), "{slow}");
    }

    #[test]
    fn wheels_pass_once_both_sides_turned_not_necessarily_together() {
        let mut polls = [(true, false), (false, false), (false, true)].into_iter();
        let seen = wait_for_wheels(Duration::from_secs(5), || {
            Ok(polls.next().unwrap_or((false, false)))
        });
        assert_eq!(
            seen,
            WheelsSeen {
                left: true,
                right: true,
                error: None
            }
        );
    }

    #[test]
    fn a_wheel_that_never_ticks_fails_within_the_timeout() {
        let started = StdInstant::now();
        let seen = wait_for_wheels(Duration::from_millis(50), || Ok((true, false)));
        assert!(started.elapsed() < Duration::from_secs(2));
        assert!(seen.left && !seen.right);
        let line = wheels_line(
            seen,
            Duration::from_millis(50),
            &HallEncoderConfig::default(),
        );
        assert_eq!(line.verdict, Verdict::Fail);
        assert!(line.found.contains("right (line 27)"), "{line}");
    }

    #[test]
    fn a_failing_read_ends_the_wait() {
        let seen = wait_for_wheels(Duration::from_secs(5), || Err("gone".into()));
        assert_eq!(seen.error.as_deref(), Some("gone"));
    }

    #[test]
    fn lines_print_their_fix() {
        let l = CheckLine::fail("lidar", "no answer", "plug it in");
        assert_eq!(l.to_string(), "FAIL  lidar: no answer -> plug it in");
        assert_eq!(CheckLine::ok("imu", "fine").to_string(), "ok    imu: fine");
    }
}
