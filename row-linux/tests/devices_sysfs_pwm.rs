//! Sysfs PWM against a temporary folder laid out as the kernel would.

use std::path::Path;
use std::time::Duration;

use embedded_hal::pwm::SetDutyCycle;
use row_core::DriveCommand;
use row_hal::{Drive, PpmMapping, PwmDrive, SkidSteerMixer};
use row_linux::devices::sysfs_pwm::create_fake_pwm_chip;
use row_linux::devices::{SysfsPwm, SysfsPwmConfig, SysfsPwmError};

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap()
}

fn config(root: &Path, channel: u32) -> SysfsPwmConfig {
    SysfsPwmConfig {
        export_timeout: Duration::from_millis(300),
        ..SysfsPwmConfig::new(0, channel).with_root(root)
    }
}

/// A temporary folder holding a fake PWM chip 0 with `channels` exported.
fn chip(channels: &[u32]) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    create_fake_pwm_chip(dir.path(), 0, channels).unwrap();
    dir
}

#[test]
fn open_sets_50_hz_neutral_and_enables() {
    let dir = chip(&[0, 1]);
    let pwm = SysfsPwm::open(&config(dir.path(), 1)).unwrap();
    let ch = dir.path().join("pwmchip0/pwm1");
    assert_eq!(pwm.channel_dir(), ch);
    assert_eq!(read(&ch.join("period")), "20000000");
    assert_eq!(read(&ch.join("duty_cycle")), "1500000");
    assert_eq!(read(&ch.join("enable")), "1");
    assert_eq!(
        read(&dir.path().join("pwmchip0/export")),
        "",
        "already exported"
    );
    assert_eq!(pwm.max_duty_cycle(), 20_000);
    assert_eq!(pwm.read_duty_ns().unwrap(), 1_500_000);
}

#[test]
fn duty_steps_are_microseconds_and_clamped() {
    let dir = chip(&[0]);
    let mut pwm = SysfsPwm::open(&config(dir.path(), 0)).unwrap();
    pwm.set_duty_cycle(2_000).unwrap();
    assert_eq!(pwm.read_duty_ns().unwrap(), 2_000_000);
    pwm.set_duty_cycle(u16::MAX).unwrap();
    assert_eq!(pwm.read_duty_ns().unwrap(), 20_000_000);
    pwm.set_duty_cycle_fraction(1, 4).unwrap();
    assert_eq!(pwm.read_duty_ns().unwrap(), 5_000_000);
    pwm.neutral().unwrap();
    assert_eq!(pwm.read_duty_ns().unwrap(), 1_500_000);
}

#[test]
fn export_is_written_and_the_channel_awaited() {
    let dir = chip(&[]);
    let root = dir.path().to_path_buf();
    // Play the kernel: create pwm0 once "0" is written to export.
    let kernel = std::thread::spawn(move || {
        let chip = root.join("pwmchip0");
        for _ in 0..200 {
            if std::fs::read_to_string(chip.join("export")).unwrap_or_default() == "0" {
                create_fake_pwm_chip(&root, 0, &[0]).unwrap();
                return true;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        false
    });
    let pwm = SysfsPwm::open(&config(dir.path(), 0)).unwrap();
    assert!(kernel.join().unwrap());
    assert_eq!(pwm.read_duty_ns().unwrap(), 1_500_000);
}

#[test]
fn a_channel_that_never_appears_times_out_naming_it() {
    let dir = chip(&[]);
    let err = SysfsPwm::open(&config(dir.path(), 3)).unwrap_err();
    assert!(
        matches!(err, SysfsPwmError::ExportTimeout { .. }),
        "{err:?}"
    );
    assert!(err.to_string().contains("pwmchip0/pwm3"), "{err}");
}

#[test]
fn a_missing_chip_is_an_io_error_with_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let err = SysfsPwm::open(&config(dir.path(), 0)).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, SysfsPwmError::Io { .. }), "{err:?}");
    assert!(
        msg.contains("pwmchip0/export") && msg.contains("export"),
        "{msg}"
    );
}

#[test]
fn bad_configurations_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let mut c = config(dir.path(), 0);
    c.period_ns = 0;
    assert!(matches!(
        SysfsPwm::open(&c),
        Err(SysfsPwmError::InvalidConfig(_))
    ));
    let mut c = config(dir.path(), 0);
    c.neutral_ns = 30_000_000;
    assert!(matches!(
        SysfsPwm::open(&c),
        Err(SysfsPwmError::InvalidConfig(_))
    ));
}

#[test]
fn dropping_leaves_neutral() {
    let dir = chip(&[0]);
    let mut pwm = SysfsPwm::open(&config(dir.path(), 0)).unwrap();
    pwm.set_duty_cycle(1_900).unwrap();
    drop(pwm);
    assert_eq!(
        read(&dir.path().join("pwmchip0/pwm0/duty_cycle")),
        "1500000"
    );
}

#[test]
fn a_pwm_drive_over_two_channels() {
    let dir = chip(&[0, 1]);
    let left = SysfsPwm::open(&config(dir.path(), 0)).unwrap();
    let right = SysfsPwm::open(&config(dir.path(), 1)).unwrap();
    let mut drive = PwmDrive::new(
        left,
        right,
        SkidSteerMixer::default(),
        PpmMapping::default(),
        PpmMapping::default().with_reversed(true),
    );
    drive
        .drive(DriveCommand {
            speed: 0.6,
            yaw_rate: 0.0,
        })
        .unwrap();
    let ch = |m: u32| read(&dir.path().join(format!("pwmchip0/pwm{m}/duty_cycle")));
    assert_eq!(ch(0), "1750000");
    assert_eq!(ch(1), "1250000");
    drive.neutral().unwrap();
    assert_eq!((ch(0), ch(1)), ("1500000".into(), "1500000".into()));
}
