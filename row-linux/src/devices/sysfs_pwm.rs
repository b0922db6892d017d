//! embedded-hal 1.0 [`SetDutyCycle`] over the Linux sysfs PWM interface.
//!
//! The kernel exposes a PWM controller as `<root>/pwmchipN/` (root is
//! `/sys/class/pwm`); writing the channel number `M` to `pwmchipN/export`
//! creates `pwmchipN/pwmM/` with `period` and `duty_cycle` (nanoseconds) and
//! `enable` (`0`/`1`). rppal's PWM only implements embedded-hal 0.2 and
//! linux-embedded-hal has no PWM, hence this driver.
//!
//! [`SysfsPwm::open`] exports the channel if needed, sets the 20 ms (50 Hz)
//! frame of RC/VESC PPM, writes the neutral 1.5 ms pulse and enables the
//! output, so a VESC sees neutral first (safe start).
//! [`max_duty_cycle`](SetDutyCycle::max_duty_cycle) is the period in
//! microseconds (20 000 at 50 Hz: one duty step is 1 µs).
//!
//! Safety: a sysfs PWM keeps its last pulse after the process exits, so the
//! last pulse written must be neutral. Dropping a [`SysfsPwm`] writes neutral;
//! a `kill -9` or `panic = "abort"` cannot, and the VESC then keeps its last
//! command (see the README's safety notes).
//!
//! On a Raspberry Pi enable the controller with the `pwm-2chan` overlay
//! (`dtoverlay=pwm-2chan,pin=12,func=4,pin2=13,func2=4` gives GPIO 12 and 13
//! as `pwmchip0` channels 0 and 1).

use std::fmt;
use std::io;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant as StdInstant};

use embedded_hal::pwm::{ErrorKind as PwmErrorKind, ErrorType, SetDutyCycle};

/// Where the kernel puts PWM controllers.
pub const SYSFS_PWM_ROOT: &str = "/sys/class/pwm";

/// Which sysfs PWM channel to open and how.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SysfsPwmConfig {
    /// The sysfs PWM folder (`/sys/class/pwm`; a temporary folder in tests).
    pub root: PathBuf,
    /// Controller number `N` of `pwmchipN`.
    pub chip: u32,
    /// Channel number `M` of `pwmM`.
    pub channel: u32,
    /// Frame period, nanoseconds (50 Hz RC/VESC PPM: 20 000 000).
    pub period_ns: u32,
    /// Pulse written before enabling and on drop, nanoseconds (VESC neutral:
    /// 1 500 000).
    pub neutral_ns: u32,
    /// How long to wait for the kernel (and udev's permission change) after
    /// exporting the channel.
    pub export_timeout: Duration,
}

impl SysfsPwmConfig {
    /// Channel `channel` of `pwmchip{chip}` under `/sys/class/pwm`, 50 Hz,
    /// neutral 1.5 ms.
    pub fn new(chip: u32, channel: u32) -> Self {
        SysfsPwmConfig {
            root: PathBuf::from(SYSFS_PWM_ROOT),
            chip,
            channel,
            period_ns: 20_000_000,
            neutral_ns: 1_500_000,
            export_timeout: Duration::from_secs(2),
        }
    }

    /// The same channel under another sysfs root.
    pub fn with_root(mut self, root: impl Into<PathBuf>) -> Self {
        self.root = root.into();
        self
    }

    /// `<root>/pwmchipN`.
    pub fn chip_dir(&self) -> PathBuf {
        self.root.join(format!("pwmchip{}", self.chip))
    }

    /// `<root>/pwmchipN/pwmM`.
    pub fn channel_dir(&self) -> PathBuf {
        self.chip_dir().join(format!("pwm{}", self.channel))
    }
}

/// What the driver was doing when a sysfs file failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PwmAction {
    /// Writing the channel number to `export`.
    Export,
    /// Writing `period`.
    SetPeriod,
    /// Writing `duty_cycle`.
    SetDutyCycle,
    /// Writing `enable`.
    Enable,
    /// Reading a file back.
    Read,
}

impl fmt::Display for PwmAction {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            PwmAction::Export => "export the PWM channel through",
            PwmAction::SetPeriod => "set the PWM period in",
            PwmAction::SetDutyCycle => "set the PWM duty cycle in",
            PwmAction::Enable => "enable or disable the PWM output in",
            PwmAction::Read => "read",
        })
    }
}

/// A sysfs PWM failure.
#[derive(Debug)]
#[non_exhaustive]
pub enum SysfsPwmError {
    /// A sysfs file could not be written or read.
    Io {
        /// What was being done.
        action: PwmAction,
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: io::Error,
    },
    /// The channel folder did not appear after exporting.
    ExportTimeout {
        /// The folder that never appeared.
        path: PathBuf,
    },
    /// The configuration cannot work (zero period, neutral beyond the period).
    InvalidConfig(&'static str),
    /// A file held something other than a number.
    Unparsable {
        /// The file.
        path: PathBuf,
    },
}

impl fmt::Display for SysfsPwmError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SysfsPwmError::Io {
                action,
                path,
                source,
            } => write!(f, "cannot {action} {}: {source}", path.display()),
            SysfsPwmError::ExportTimeout { path } => write!(
                f,
                "PWM channel {} did not appear after export (is the PWM overlay enabled?)",
                path.display()
            ),
            SysfsPwmError::InvalidConfig(why) => write!(f, "invalid PWM configuration: {why}"),
            SysfsPwmError::Unparsable { path } => {
                write!(f, "{} does not hold a number", path.display())
            }
        }
    }
}

impl std::error::Error for SysfsPwmError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            SysfsPwmError::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

impl embedded_hal::pwm::Error for SysfsPwmError {
    fn kind(&self) -> PwmErrorKind {
        PwmErrorKind::Other
    }
}

/// One sysfs PWM channel, implementing embedded-hal 1.0 [`SetDutyCycle`].
#[derive(Debug)]
pub struct SysfsPwm {
    channel_dir: PathBuf,
    duty_path: PathBuf,
    period_ns: u32,
    neutral_ns: u32,
    max_duty: u16,
    /// Last duty cycle written successfully, ns: an unchanged command is not
    /// written again (the navigator commands every millisecond).
    written_ns: std::cell::Cell<Option<u64>>,
}

fn write_file(path: &Path, value: &str, action: PwmAction) -> Result<(), SysfsPwmError> {
    // A sysfs attribute takes one whole value per write; `fs::write` opens,
    // writes and closes, which is what the kernel expects.
    std::fs::write(path, value).map_err(|source| SysfsPwmError::Io {
        action,
        path: path.to_path_buf(),
        source,
    })
}

fn read_number(path: &Path) -> Result<u64, SysfsPwmError> {
    let text = std::fs::read_to_string(path).map_err(|source| SysfsPwmError::Io {
        action: PwmAction::Read,
        path: path.to_path_buf(),
        source,
    })?;
    text.trim().parse().map_err(|_| SysfsPwmError::Unparsable {
        path: path.to_path_buf(),
    })
}

/// Duty steps for a period: one per microsecond, at most `u16::MAX`.
fn duty_steps(period_ns: u32) -> u16 {
    u16::try_from(period_ns / 1000).unwrap_or(u16::MAX).max(1)
}

impl SysfsPwm {
    /// Opens a channel: exports it if its folder is missing, waits for the
    /// kernel to create it, sets the period, writes the neutral pulse and
    /// enables the output.
    pub fn open(config: &SysfsPwmConfig) -> Result<Self, SysfsPwmError> {
        if config.period_ns == 0 {
            return Err(SysfsPwmError::InvalidConfig(
                "the period must be above zero",
            ));
        }
        if config.neutral_ns > config.period_ns {
            return Err(SysfsPwmError::InvalidConfig(
                "the neutral pulse must not be longer than the period",
            ));
        }
        let channel_dir = config.channel_dir();
        let duty_path = channel_dir.join("duty_cycle");
        let deadline = StdInstant::now() + config.export_timeout;
        if !channel_dir.exists() {
            write_file(
                &config.chip_dir().join("export"),
                &config.channel.to_string(),
                PwmAction::Export,
            )?;
            while !duty_path.exists() {
                if StdInstant::now() >= deadline {
                    return Err(SysfsPwmError::ExportTimeout { path: channel_dir });
                }
                std::thread::sleep(Duration::from_millis(10));
            }
        }
        // Duty 0 first: the kernel refuses a period shorter than the current
        // duty, and a fresh channel has period 0. Right after export udev may
        // not yet have made the files writable, so retry until the deadline.
        loop {
            match write_file(&duty_path, "0", PwmAction::SetDutyCycle) {
                Ok(()) => break,
                Err(SysfsPwmError::Io { source, .. })
                    if source.kind() == io::ErrorKind::PermissionDenied
                        && StdInstant::now() < deadline =>
                {
                    std::thread::sleep(Duration::from_millis(10));
                }
                Err(e) => return Err(e),
            }
        }
        write_file(
            &channel_dir.join("period"),
            &config.period_ns.to_string(),
            PwmAction::SetPeriod,
        )?;
        let pwm = SysfsPwm {
            duty_path,
            period_ns: config.period_ns,
            neutral_ns: config.neutral_ns,
            max_duty: duty_steps(config.period_ns),
            channel_dir,
            written_ns: std::cell::Cell::new(None),
        };
        pwm.write_duty_ns(u64::from(pwm.neutral_ns))?;
        pwm.set_enabled(true)?;
        Ok(pwm)
    }

    /// Turns the output on or off. Off means no pulses: a VESC stops after
    /// its input timeout (1 s), so prefer [`neutral`](Self::neutral) to stop.
    pub fn set_enabled(&self, on: bool) -> Result<(), SysfsPwmError> {
        write_file(
            &self.channel_dir.join("enable"),
            if on { "1" } else { "0" },
            PwmAction::Enable,
        )
    }

    /// Writes the neutral pulse.
    pub fn neutral(&mut self) -> Result<(), SysfsPwmError> {
        self.write_duty_ns(u64::from(self.neutral_ns))
    }

    /// The channel's folder, `<root>/pwmchipN/pwmM`.
    pub fn channel_dir(&self) -> &Path {
        &self.channel_dir
    }

    /// Frame period, nanoseconds.
    pub fn period_ns(&self) -> u32 {
        self.period_ns
    }

    /// The pulse the kernel holds now, nanoseconds (read back from
    /// `duty_cycle`).
    pub fn read_duty_ns(&self) -> Result<u64, SysfsPwmError> {
        read_number(&self.duty_path)
    }

    /// Nanoseconds for a duty value (clamped to the maximum).
    pub fn duty_to_ns(&self, duty: u16) -> u64 {
        let duty = duty.min(self.max_duty);
        u64::from(duty) * u64::from(self.period_ns) / u64::from(self.max_duty)
    }

    fn write_duty_ns(&self, ns: u64) -> Result<(), SysfsPwmError> {
        write_file(&self.duty_path, &ns.to_string(), PwmAction::SetDutyCycle)?;
        self.written_ns.set(Some(ns));
        Ok(())
    }
}

impl Drop for SysfsPwm {
    fn drop(&mut self) {
        // The hardware keeps the last pulse after we are gone: leave neutral.
        let _ = self.neutral();
    }
}

impl ErrorType for SysfsPwm {
    type Error = SysfsPwmError;
}

impl SetDutyCycle for SysfsPwm {
    fn max_duty_cycle(&self) -> u16 {
        self.max_duty
    }

    /// Writes `duty / max_duty_cycle()` of the period; values above the
    /// maximum are clamped to it.
    fn set_duty_cycle(&mut self, duty: u16) -> Result<(), Self::Error> {
        let ns = self.duty_to_ns(duty);
        if self.written_ns.get() == Some(ns) {
            return Ok(());
        }
        self.write_duty_ns(ns)
    }
}

/// Creates, under `root`, the files the kernel would show for `pwmchip{chip}`
/// with `channels` already exported: `export`, `unexport`, `npwm` and, per
/// channel, `period`, `duty_cycle`, `enable` and `polarity`. For tests (and
/// dry runs) that point [`SysfsPwmConfig::root`] at a temporary folder.
pub fn create_fake_pwm_chip(root: &Path, chip: u32, channels: &[u32]) -> io::Result<()> {
    let chip_dir = root.join(format!("pwmchip{chip}"));
    std::fs::create_dir_all(&chip_dir)?;
    std::fs::write(chip_dir.join("export"), "")?;
    std::fs::write(chip_dir.join("unexport"), "")?;
    let npwm = channels.iter().max().map_or(0, |m| m + 1);
    std::fs::write(chip_dir.join("npwm"), format!("{npwm}\n"))?;
    for m in channels {
        let dir = chip_dir.join(format!("pwm{m}"));
        std::fs::create_dir_all(&dir)?;
        std::fs::write(dir.join("period"), "0\n")?;
        std::fs::write(dir.join("duty_cycle"), "0\n")?;
        std::fs::write(dir.join("enable"), "0\n")?;
        std::fs::write(dir.join("polarity"), "normal\n")?;
    }
    Ok(())
}
