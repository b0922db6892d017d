//! The BNO055 gyro against replayed I2C transactions (embedded-hal-mock). The
//! register sequence is the `bno055` 0.4 crate's: every access first selects
//! register page 0 (`PAGE_ID` 0x07), reads are write-then-read of a register
//! address, writes are `[register, value]`.

use embedded_hal::i2c::{ErrorKind as I2cErrorKind, NoAcknowledgeSource};
use embedded_hal_mock::eh1::delay::NoopDelay;
use embedded_hal_mock::eh1::i2c::{Mock, Transaction as T};
use row_core::Instant;
use row_hal::{Error as _, ErrorKind, Gyro};
use row_linux::devices::bno055_gyro::{
    format_calibration, parse_calibration, BiasConfig, BiasError, Bno055Config, Bno055Error,
    Bno055Gyro, CALIBRATION_SIZE,
};
use row_linux::devices::ManualClock;

mod support;
use support::bno055::{chip_id_read, gyro_read, imu_mode, init, page0, start_sequence, ADDR};

fn config(samples: u32) -> Bno055Config {
    Bno055Config {
        bias: BiasConfig {
            samples,
            ..BiasConfig::default()
        },
        ..Bno055Config::default()
    }
}

/// Starts the gyro on `i2c` with a clock at zero and no real delays.
fn start(
    i2c: Mock,
    cfg: &Bno055Config,
) -> Result<Bno055Gyro<Mock, ManualClock>, Bno055Error<I2cErrorKind>> {
    Bno055Gyro::start(i2c, cfg, ManualClock::default(), &mut NoopDelay)
}

#[test]
fn start_estimates_bias_and_polls_corrected_rate() {
    let mut expected = start_sequence(&[16, 17, 15, 16]);
    expected.extend(gyro_read(16 * 11)); // 11 °/s raw, 10 °/s after the bias
    expected.extend(gyro_read(16));
    let i2c = Mock::new(&expected);
    let clock = ManualClock::new(Instant::from_millis(1_000));
    let mut gyro = Bno055Gyro::start(i2c, &config(4), clock.clone(), &mut NoopDelay).unwrap();
    let bias = gyro.bias();
    assert!((bias.bias - 1f32.to_radians()).abs() < 1e-6, "{bias:?}");
    assert_eq!(bias.samples, 4);

    let s = gyro.poll_yaw_rate().unwrap().unwrap();
    assert_eq!(s.stamp, Instant::from_millis(1_000));
    assert!((s.value - 10f32.to_radians()).abs() < 1e-5, "{}", s.value);
    // Within the 10 ms sample period: nothing read, nothing returned.
    clock.advance(9_999);
    assert_eq!(gyro.poll_yaw_rate().unwrap(), None);
    clock.advance(1);
    let s = gyro.poll_yaw_rate().unwrap().unwrap();
    assert!(s.value.abs() < 1e-6);
    assert_eq!(s.stamp, Instant::from_micros(1_010_000));
    gyro.release().done();
}

#[test]
fn inverted_mounting_flips_the_sign() {
    let mut expected = start_sequence(&[-16, -16]);
    expected.extend(gyro_read(-16 * 5));
    let i2c = Mock::new(&expected);
    let cfg = Bno055Config {
        inverted: true,
        ..config(2)
    };
    let mut gyro = start(i2c, &cfg).unwrap();
    assert!((gyro.bias().bias - 1f32.to_radians()).abs() < 1e-6);
    let s = gyro.poll_yaw_rate().unwrap().unwrap();
    assert!((s.value - 4f32.to_radians()).abs() < 1e-5, "{}", s.value);
    gyro.release().done();
}

#[test]
fn motion_during_start_up_is_refused() {
    // A 20 °/s bump among still samples.
    let expected = start_sequence(&[0, 0, 320, 0]);
    let mut i2c = Mock::new(&expected);
    let err = start(i2c.clone(), &config(4)).unwrap_err();
    assert!(
        matches!(err, Bno055Error::Bias(BiasError::Moving { .. })),
        "{err:?}"
    );
    assert!(err.to_string().contains("moved"), "{err}");
    i2c.done();
}

#[test]
fn the_wrong_chip_is_refused() {
    let expected = chip_id_read(0x42);
    let mut i2c = Mock::new(&expected);
    let err = start(i2c.clone(), &config(1)).unwrap_err();
    assert!(matches!(err, Bno055Error::InvalidChipId(0x42)), "{err:?}");
    assert_eq!(err.kind(), ErrorKind::DeviceFault);
    i2c.done();
}

#[test]
fn the_other_address_and_bad_addresses() {
    let expected = vec![
        T::write(0x29, vec![0x07, 0x00]),
        T::write(0x29, vec![0x07, 0x00]),
        T::write_read(0x29, vec![0x00], vec![0x00]),
    ];
    let mut i2c = Mock::new(&expected);
    let cfg = Bno055Config {
        address: 0x29,
        ..config(1)
    };
    let err = start(i2c.clone(), &cfg).unwrap_err();
    assert!(matches!(err, Bno055Error::InvalidChipId(0)));
    i2c.done();

    let mut unused = Mock::new(&[]);
    let cfg = Bno055Config {
        address: 0x30,
        ..config(1)
    };
    let err = Bno055Gyro::new(unused.clone(), &cfg, ManualClock::default()).unwrap_err();
    assert!(matches!(err, Bno055Error::BadAddress(0x30)));
    unused.done();
}

#[test]
fn a_bus_error_while_polling_is_reported_with_its_kind() {
    let mut expected = start_sequence(&[0]);
    expected.push(page0().with_error(I2cErrorKind::NoAcknowledge(NoAcknowledgeSource::Address)));
    let i2c = Mock::new(&expected);
    let mut gyro = start(i2c, &config(1)).unwrap();
    let err = gyro.poll_yaw_rate().unwrap_err();
    assert!(matches!(err, Bno055Error::I2c(_)));
    assert_eq!(err.kind(), ErrorKind::Disconnected);
    gyro.release().done();
}

fn profile_bytes() -> Vec<u8> {
    (0..CALIBRATION_SIZE as u8)
        .map(|i| i.wrapping_mul(7))
        .collect()
}

#[test]
fn a_saved_profile_is_loaded_at_start_up() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bno055.cal");
    let profile = parse_calibration(
        &profile_bytes()
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect::<Vec<_>>()
            .join(" "),
    )
    .unwrap();
    std::fs::write(&path, format_calibration(&profile)).unwrap();

    let mut expected = init();
    let mut write = vec![0x55];
    write.extend(profile_bytes());
    expected.push(page0());
    expected.push(T::write(ADDR, write));
    expected.extend(imu_mode());
    expected.extend(gyro_read(0));
    let i2c = Mock::new(&expected);
    let cfg = Bno055Config {
        calibration_file: Some(path),
        ..config(1)
    };
    let gyro = start(i2c, &cfg).unwrap();
    assert!(gyro.calibration_loaded());
    gyro.release().done();
}

#[test]
fn a_missing_profile_file_is_skipped_and_a_bad_one_refused() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("none.cal");
    let i2c = Mock::new(&start_sequence(&[0]));
    let cfg = Bno055Config {
        calibration_file: Some(missing),
        ..config(1)
    };
    let gyro = start(i2c, &cfg).unwrap();
    assert!(!gyro.calibration_loaded());
    gyro.release().done();

    let bad = dir.path().join("bad.cal");
    std::fs::write(&bad, "00 11 zz\n").unwrap();
    let mut i2c = Mock::new(&init());
    let cfg = Bno055Config {
        calibration_file: Some(bad.clone()),
        ..config(1)
    };
    let err = start(i2c.clone(), &cfg).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("bad.cal") && msg.contains("zz"), "{msg}");
    i2c.done();
}

#[test]
fn the_profile_is_read_from_the_chip_and_saved() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("saved.cal");
    let mut expected = start_sequence(&[0]);
    // calibration_profile(): page, CONFIG mode, read 22 bytes, back to IMU.
    expected.push(page0());
    expected.push(page0());
    expected.push(T::write(ADDR, vec![0x3D, 0x00]));
    expected.push(T::write_read(ADDR, vec![0x55], profile_bytes()));
    expected.push(page0());
    expected.push(T::write(ADDR, vec![0x3D, 0x08]));
    let i2c = Mock::new(&expected);
    let cfg = Bno055Config {
        calibration_file: Some(path.clone()),
        ..config(1)
    };
    let mut gyro = start(i2c, &cfg).unwrap();
    let written = gyro.save_calibration_profile(None, &mut NoopDelay).unwrap();
    assert_eq!(written, path);
    let text = std::fs::read_to_string(&path).unwrap();
    let back = parse_calibration(&text).unwrap();
    assert_eq!(back.as_bytes(), profile_bytes().as_slice());
    gyro.release().done();
}

mod pure {
    use row_linux::devices::bno055_gyro::{parse_calibration, CALIBRATION_SIZE};
    use row_linux::devices::{BiasConfig, BiasError, BiasEstimator, YawRateConversion};

    #[test]
    fn register_scale_is_16_lsb_per_degree() {
        assert!((YawRateConversion::raw_to_rad_s(16) - 1f32.to_radians()).abs() < 1e-7);
        assert!((YawRateConversion::raw_to_rad_s(-917) + 1.0).abs() < 1e-3);
        let c = YawRateConversion {
            inverted: true,
            bias: 0.01,
        };
        assert!((c.yaw_rate(16) - (-1f32.to_radians() - 0.01)).abs() < 1e-7);
        assert_eq!(
            YawRateConversion::raw_to_rad_s(i16::MIN),
            (-2048f32).to_radians()
        );
    }

    fn estimator(samples: u32) -> BiasEstimator {
        BiasEstimator::new(BiasConfig {
            samples,
            ..BiasConfig::default()
        })
    }

    #[test]
    fn still_noisy_samples_give_their_mean() {
        let mut e = estimator(100);
        for i in 0..100 {
            // ±0.2 °/s of noise around 0.8 °/s.
            let noise = if i % 2 == 0 { 0.2f32 } else { -0.2 };
            e.push((0.8 + noise).to_radians());
            assert_eq!(e.is_complete(), i == 99);
        }
        let b = e.finish().unwrap();
        assert!((b.bias - 0.8f32.to_radians()).abs() < 1e-6);
        assert!((b.sd - 0.2f32.to_radians()).abs() < 1e-5);
    }

    #[test]
    fn every_refusal() {
        let mut e = estimator(3);
        e.push(0.0);
        assert_eq!(
            e.finish(),
            Err(BiasError::TooFewSamples { got: 1, needed: 3 })
        );
        // Steady large spread: the robot is rocking.
        let mut e = estimator(4);
        for r in [-1.0f32, 1.0, -1.0, 1.0] {
            e.push(r.to_radians());
        }
        assert!(matches!(e.finish(), Err(BiasError::Moving { .. })));
        // One bump.
        let mut e = estimator(50);
        for i in 0..50 {
            e.push(if i == 25 { 3f32.to_radians() } else { 0.0 });
        }
        assert!(matches!(e.finish(), Err(BiasError::Moving { .. })));
        // Turning steadily.
        let mut e = estimator(4);
        for _ in 0..4 {
            e.push(10f32.to_radians());
        }
        assert!(matches!(e.finish(), Err(BiasError::Implausible { .. })));
        let mut e = estimator(2);
        e.push(0.0);
        e.push(f32::NAN);
        e.push(0.0);
        assert_eq!(e.finish(), Err(BiasError::NonFinite));
    }

    #[test]
    fn calibration_text_is_checked() {
        let good = vec!["0a"; CALIBRATION_SIZE].join(" ");
        assert_eq!(parse_calibration(&good).unwrap().as_bytes(), [10u8; 22]);
        let commented = format!("# comment\n{good}\n");
        assert!(parse_calibration(&commented).is_ok());
        assert!(parse_calibration("").unwrap_err().contains("0 bytes"));
        let long = vec!["00"; CALIBRATION_SIZE + 1].join(" ");
        assert!(parse_calibration(&long).unwrap_err().contains("more than"));
        assert!(parse_calibration("100").unwrap_err().contains("`100`"));
    }
}
