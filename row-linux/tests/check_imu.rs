//! The BNO055 part of `row-follow check` against replayed I2C transactions
//! (embedded-hal-mock; the register sequence is the `bno055` 0.4 crate's, as
//! in devices_bno055.rs): a chip that answers passes with its calibration
//! status and gyro bias; another chip, or a robot that moves while the bias
//! is measured, fails with what to do.

use embedded_hal_mock::eh1::delay::NoopDelay;
use embedded_hal_mock::eh1::i2c::{Mock, Transaction as T};
use row_linux::cli::check::{check_imu_on, Verdict};
use row_linux::devices::bno055_gyro::{BiasConfig, Bno055Config};

mod support;
use support::bno055::{chip_id_read, page0, start_sequence, ADDR};

fn config(samples: u32) -> Bno055Config {
    Bno055Config {
        bias: BiasConfig {
            samples,
            ..BiasConfig::default()
        },
        calibration_file: None,
        ..Bno055Config::default()
    }
}

#[test]
fn a_chip_that_answers_passes_with_its_calibration_and_bias() {
    let mut t = start_sequence(&[16, 17, 15, 16]);
    // CALIB_STAT: sys 1, gyro 3, accel 2, mag 0.
    t.extend([
        page0(),
        T::write_read(ADDR, vec![0x35], vec![0b01_11_10_00]),
    ]);
    let mut i2c = Mock::new(&t);
    let line = check_imu_on(i2c.clone(), &config(4), &mut NoopDelay);
    assert_eq!(line.verdict, Verdict::Ok, "{line}");
    assert!(
        line.found
            .contains("calibration sys 1 gyro 3 accel 2 mag 0"),
        "{line}"
    );
    // 16 LSB = 1 °/s.
    assert!(line.found.contains("gyro bias +1.000 °/s"), "{line}");
    assert!(line.found.contains("4 samples"), "{line}");
    i2c.done();
}

#[test]
fn another_chip_fails_with_the_address_to_set() {
    let t = chip_id_read(0x42);
    let mut i2c = Mock::new(&t);
    let line = check_imu_on(i2c.clone(), &config(1), &mut NoopDelay);
    assert_eq!(line.verdict, Verdict::Fail);
    assert!(
        line.fix.as_deref().unwrap_or("").contains("imu.address"),
        "{line}"
    );
    i2c.done();
}

#[test]
fn moving_during_the_bias_fails_and_says_keep_still() {
    // 0, 160, 0, 160: ±5 °/s swings.
    let t = start_sequence(&[0, 160, 0, 160]);
    let mut i2c = Mock::new(&t);
    let line = check_imu_on(i2c.clone(), &config(4), &mut NoopDelay);
    assert_eq!(line.verdict, Verdict::Fail, "{line}");
    assert!(
        line.fix
            .as_deref()
            .unwrap_or("")
            .contains("keep the robot still"),
        "{line}"
    );
    i2c.done();
}
