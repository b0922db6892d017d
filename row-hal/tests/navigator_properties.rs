//! The Navigator under arbitrary devices, mappings, configurations and time
//! stamps: it never panics, never writes a duty outside the mapping's pulse
//! limits, and is in neutral whenever its data are stale.

use proptest::prelude::*;
use row_core::{
    BeamGeometry, DriveCommand, Follower, FollowerConfig, Instant, PipelineName, Scan, SensorStamp,
};
use row_hal::{
    Drive, ErrorKind, ErrorType, Gyro, Lidar, Navigator, NavigatorConfig, PpmMapping, PpmSettings,
    PwmDrive, Sample, SkidSteerMixer, WheelOdometry,
};
use std::cell::RefCell;
use std::collections::VecDeque;
use std::rc::Rc;

/// What a scripted LiDAR delivers at one poll.
#[derive(Clone, Debug)]
enum ScanEvent {
    Nothing,
    Error,
    /// A lane scan with a sensor stamp `advance_ms` after the previous one
    /// (wrapping, so large values step backwards), or no sensor stamp.
    Lane {
        advance_ms: Option<u32>,
        half_width: f32,
    },
    /// Arbitrary ranges.
    Junk {
        ranges: Vec<f32>,
        advance_ms: Option<u32>,
    },
    /// The previous scan again, stamp and all.
    Repeat,
}

#[derive(Clone, Debug)]
enum SampleEvent {
    Nothing,
    Error,
    Some(f32),
    /// More samples than a poll takes (a device that never runs dry).
    Flood(f32),
}

#[derive(Clone, Debug)]
struct Step {
    dt_us: u64,
    scan: ScanEvent,
    gyro: SampleEvent,
    odom: SampleEvent,
}

fn lane(half: f32, stamp: Instant, seed: u64) -> Scan {
    let g = BeamGeometry::UST10LX;
    let mut scan = Scan::empty(g);
    for (i, r) in scan.raw_mut().iter_mut().enumerate() {
        let (s, c) = (libm::sinf(g.angle(i)), libm::cosf(g.angle(i)));
        if c > 0.0 && s.abs() > 1e-3 {
            let d = half / s.abs();
            if d * c < 3.0 && (d * c * 10.0).fract() < 0.5 {
                *r = d + 1e-3 * ((i as u64 * 13 + seed) % 7) as f32;
            }
        }
    }
    scan.stamp = stamp;
    scan
}

struct ScriptLidar {
    next: Option<Result<Scan, ()>>,
}
impl ErrorType for ScriptLidar {
    type Error = ErrorKind;
}
impl Lidar<1081> for ScriptLidar {
    fn poll_scan(&mut self, scan: &mut Scan) -> Result<bool, ErrorKind> {
        match self.next.take() {
            None => Ok(false),
            Some(Err(())) => Err(ErrorKind::Corrupt),
            Some(Ok(s)) => {
                *scan = s;
                Ok(true)
            }
        }
    }
}

struct ScriptSamples {
    queue: VecDeque<Result<Sample, ()>>,
    flood: Option<Sample>,
}
impl ScriptSamples {
    fn poll(&mut self) -> Result<Option<Sample>, ErrorKind> {
        if let Some(s) = self.flood {
            return Ok(Some(s));
        }
        match self.queue.pop_front() {
            None => Ok(None),
            Some(Ok(s)) => Ok(Some(s)),
            Some(Err(())) => Err(ErrorKind::Timeout),
        }
    }
}
impl ErrorType for ScriptSamples {
    type Error = ErrorKind;
}
impl Gyro for ScriptSamples {
    fn poll_yaw_rate(&mut self) -> Result<Option<Sample>, ErrorKind> {
        self.poll()
    }
}
impl WheelOdometry for ScriptSamples {
    fn poll_speed(&mut self) -> Result<Option<Sample>, ErrorKind> {
        self.poll()
    }
}

/// A PWM channel that records every duty written.
#[derive(Clone)]
struct Channel {
    max: u16,
    log: Rc<RefCell<Vec<u16>>>,
}
impl embedded_hal::pwm::ErrorType for Channel {
    type Error = core::convert::Infallible;
}
impl embedded_hal::pwm::SetDutyCycle for Channel {
    fn max_duty_cycle(&self) -> u16 {
        self.max
    }
    fn set_duty_cycle(&mut self, duty: u16) -> Result<(), Self::Error> {
        self.log.borrow_mut().push(duty);
        Ok(())
    }
}

fn any_f32() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => -3.0f32..3.0,
        1 => any::<f32>(),
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
    ]
}

fn scan_event() -> impl Strategy<Value = ScanEvent> {
    let advance = prop_oneof![
        6 => (20u32..30).prop_map(Some),
        1 => Just(Some(0)),
        1 => any::<u32>().prop_map(Some),
        1 => Just(None),
    ];
    prop_oneof![
        3 => Just(ScanEvent::Nothing),
        1 => Just(ScanEvent::Error),
        6 => (advance.clone(), 0.25f32..0.5).prop_map(|(advance_ms, half_width)| ScanEvent::Lane { advance_ms, half_width }),
        1 => (proptest::collection::vec(any_f32(), 1081), advance).prop_map(|(ranges, advance_ms)| ScanEvent::Junk { ranges, advance_ms }),
        3 => Just(ScanEvent::Repeat),
    ]
}

fn sample_event() -> impl Strategy<Value = SampleEvent> {
    prop_oneof![
        2 => Just(SampleEvent::Nothing),
        1 => Just(SampleEvent::Error),
        6 => any_f32().prop_map(SampleEvent::Some),
        1 => any_f32().prop_map(SampleEvent::Flood),
    ]
}

fn step() -> impl Strategy<Value = Step> {
    (
        prop_oneof![8 => 0u64..30_000, 1 => 0u64..2_000_000, 1 => Just(0u64)],
        scan_event(),
        sample_event(),
        sample_event(),
    )
        .prop_map(|(dt_us, scan, gyro, odom)| Step {
            dt_us,
            scan,
            gyro,
            odom,
        })
}

fn settings() -> impl Strategy<Value = PpmSettings> {
    (
        prop_oneof![3 => Just(20_000.0f32), 1 => any_f32().prop_map(|x| x * 10_000.0)],
        prop_oneof![3 => Just(1_500.0f32), 1 => any_f32().prop_map(|x| 1_500.0 + x * 300.0)],
        prop_oneof![3 => Just(500.0f32), 1 => any_f32().prop_map(|x| x * 300.0)],
        prop_oneof![3 => Just(1_000.0f32), 1 => any_f32().prop_map(|x| 1_000.0 + x * 300.0)],
        prop_oneof![3 => Just(2_000.0f32), 1 => any_f32().prop_map(|x| 2_000.0 + x * 300.0)],
        prop_oneof![3 => Just(1.2f32), 1 => any_f32()],
        any::<bool>(),
    )
        .prop_map(
            |(period_us, neutral_us, full_scale_us, min_us, max_us, full_speed, reversed)| {
                PpmSettings {
                    period_us,
                    neutral_us,
                    full_scale_us,
                    min_us,
                    max_us,
                    full_speed,
                    reversed,
                }
            },
        )
}

fn config() -> impl Strategy<Value = NavigatorConfig> {
    prop_oneof![
        3 => prop_oneof![Just(40.0f32), Just(10.0), Just(5.0)].prop_map(NavigatorConfig::for_scan_rate),
        1 => (
            (0u64..200_000, 0u32..100, 0u64..1_000_000, 0u64..1_000_000, 0u64..10_000_000),
            (0u64..1_000_000, 0u32..150, 0u32..100_000),
        ).prop_map(
            |(
                (scan_period_us, identical_scans_limit, scan_timeout_us, motion_timeout_us, row_loss_timeout_us),
                (max_scan_age_us, min_scan_rate_percent, clock_drift_ppm),
            )| {
                NavigatorConfig {
                    scan_period_us,
                    identical_scans_limit,
                    scan_timeout_us,
                    max_scan_age_us,
                    min_scan_rate_percent,
                    clock_drift_ppm,
                    motion_timeout_us,
                    row_loss_timeout_us,
                    headland_timeout_us: row_hal::DEFAULT_HEADLAND_TIMEOUT_US,
                }
            }
        ),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 192,
        failure_persistence: None,
        rng_algorithm: proptest::test_runner::RngAlgorithm::ChaCha,
        ..ProptestConfig::default()
    })]

    #[test]
    fn never_panics_never_leaves_the_pulse_limits_and_stops_on_stale_data(
        left in settings(),
        right in settings(),
        max_duty in prop_oneof![Just(20_000u16), Just(u16::MAX), 1u16..u16::MAX],
        config in config(),
        pipeline in prop_oneof![Just(PipelineName::Pl), Just(PipelineName::PlEkf)],
        steps in proptest::collection::vec(step(), 1..120),
    ) {
        let (Ok(lm), Ok(rm)) = (PpmMapping::new(left), PpmMapping::new(right)) else {
            // Refused settings never reach a motor; nothing more to check.
            return Ok(());
        };
        let (llog, rlog) = (Rc::new(RefCell::new(Vec::new())), Rc::new(RefCell::new(Vec::new())));
        let drive = PwmDrive::new(
            Channel { max: max_duty, log: Rc::clone(&llog) },
            Channel { max: max_duty, log: Rc::clone(&rlog) },
            SkidSteerMixer::default(),
            lm,
            rm,
        );
        let follower = Follower::for_pipeline(pipeline, &FollowerConfig::default()).unwrap();
        let mut nav = Navigator::new(
            follower,
            ScriptLidar { next: None },
            ScriptSamples { queue: VecDeque::new(), flood: None },
            ScriptSamples { queue: VecDeque::new(), flood: None },
            drive,
            config,
        );
        let mut now = 0u64;
        let mut raw_stamp = 5_000u32;
        let mut previous: Option<Scan> = None;
        // Host times of scans whose sensor stamp was never seen before.
        let mut last_new_stamp_at: Option<u64> = None;
        let mut seen_stamps: Vec<u32> = Vec::new();
        let mut last_gyro: Option<u64> = None;
        let mut last_odom: Option<u64> = None;
        let mut seed = 0u64;
        for st in &steps {
            now = now.saturating_add(st.dt_us);
            let t = Instant::from_micros(now);
            seed += 1;
            let delivered: Option<Result<Scan, ()>> = match &st.scan {
                ScanEvent::Nothing => None,
                ScanEvent::Error => Some(Err(())),
                ScanEvent::Repeat => previous.clone().map(|mut s| { s.stamp = t; Ok(s) }),
                ScanEvent::Lane { advance_ms, half_width } => {
                    let mut s = lane(*half_width, t, seed);
                    s.sensor_stamp = advance_ms.map(|a| { raw_stamp = raw_stamp.wrapping_add(a); SensorStamp::scip(raw_stamp) });
                    Some(Ok(s))
                }
                ScanEvent::Junk { ranges, advance_ms } => {
                    let mut s = Scan::empty(BeamGeometry::UST10LX);
                    s.raw_mut().copy_from_slice(ranges);
                    s.stamp = t;
                    s.sensor_stamp = advance_ms.map(|a| { raw_stamp = raw_stamp.wrapping_add(a); SensorStamp::scip(raw_stamp) });
                    Some(Ok(s))
                }
            };
            if let Some(Ok(s)) = &delivered {
                // Only a stamp never delivered before can be a new scan (a scan
                // without a stamp rests on arrival).
                let novel = match s.sensor_stamp {
                    None => true,
                    Some(stamp) => !seen_stamps.contains(&stamp.raw_ms()),
                };
                if novel {
                    last_new_stamp_at = Some(now);
                }
                if let Some(stamp) = s.sensor_stamp {
                    seen_stamps.push(stamp.raw_ms());
                }
                previous = Some(s.clone());
            }
            nav.lidar_mut().next = delivered;
            push_samples(nav.gyro_mut(), &st.gyro, t, &mut last_gyro, now);
            push_samples(nav.odometry_mut(), &st.odom, t, &mut last_odom, now);

            let before = (llog.borrow().len(), rlog.borrow().len());
            let tick = nav.poll(t);

            // Every duty written lies within the mapping's pulse limits.
            for (log, m) in [(&llog, lm), (&rlog, rm)] {
                let lo = m.duty_for_pulse(m.min_us(), max_duty);
                let hi = m.duty_for_pulse(m.max_us(), max_duty);
                for &d in log.borrow().iter() {
                    prop_assert!(lo <= d && d <= hi, "duty {} outside [{}, {}]", d, lo, hi);
                }
            }
            // Motion only from data inside the timeouts.
            let stale = |last: Option<u64>, timeout: u64| last.is_none_or(|l| now - l > timeout);
            let must_stop = stale(last_new_stamp_at, config.scan_timeout_us)
                || stale(last_gyro, config.motion_timeout_us)
                || stale(last_odom, config.motion_timeout_us)
                || matches!(st.scan, ScanEvent::Error)
                || matches!(st.gyro, SampleEvent::Error)
                || matches!(st.odom, SampleEvent::Error);
            if must_stop {
                prop_assert_eq!(tick.command, DriveCommand::STOP, "at {} us: {:?}", now, tick);
                prop_assert!(tick.stopped.is_some());
                let nl = lm.neutral_duty(max_duty);
                let nr = rm.neutral_duty(max_duty);
                let after = (llog.borrow().len(), rlog.borrow().len());
                prop_assert!(after.0 > before.0 && after.1 > before.1, "neutral written");
                prop_assert_eq!(llog.borrow().last().copied(), Some(nl));
                prop_assert_eq!(rlog.borrow().last().copied(), Some(nr));
            }
            if tick.stopped.is_none() {
                prop_assert!(tick.command.speed.is_finite() && tick.command.yaw_rate.is_finite());
            }
        }
    }
}

fn push_samples(
    dev: &mut ScriptSamples,
    ev: &SampleEvent,
    t: Instant,
    last: &mut Option<u64>,
    now: u64,
) {
    dev.flood = None;
    match ev {
        SampleEvent::Nothing => {}
        SampleEvent::Error => dev.queue.push_back(Err(())),
        SampleEvent::Some(v) => {
            dev.queue.push_back(Ok(Sample {
                stamp: t,
                value: *v,
            }));
            if v.is_finite() {
                *last = Some(now);
            }
        }
        SampleEvent::Flood(v) => {
            dev.flood = Some(Sample {
                stamp: t,
                value: *v,
            });
            if v.is_finite() {
                *last = Some(now);
            }
        }
    }
}

#[test]
fn refused_settings_include_inverted_and_nan_limits() {
    let d = PpmSettings::default();
    assert!(PpmMapping::new(PpmSettings {
        min_us: 2_500.0,
        max_us: 1_000.0,
        ..d
    })
    .is_err());
    assert!(PpmMapping::new(PpmSettings {
        min_us: f32::NAN,
        ..d
    })
    .is_err());
    assert!(PpmMapping::new(d).is_ok());
}

#[test]
fn a_device_that_always_has_a_sample_does_not_hang_a_poll() {
    let follower = Follower::for_pipeline(PipelineName::PlEkf, &FollowerConfig::default()).unwrap();
    let t = Instant::from_millis(10);
    let sample = Sample {
        stamp: t,
        value: 0.1,
    };
    struct Drain;
    impl ErrorType for Drain {
        type Error = ErrorKind;
    }
    impl Drive for Drain {
        fn drive(&mut self, _: DriveCommand) -> Result<(), ErrorKind> {
            Ok(())
        }
        fn neutral(&mut self) -> Result<(), ErrorKind> {
            Ok(())
        }
    }
    let mut nav = Navigator::new(
        follower,
        ScriptLidar { next: None },
        ScriptSamples {
            queue: VecDeque::new(),
            flood: Some(sample),
        },
        ScriptSamples {
            queue: VecDeque::new(),
            flood: Some(sample),
        },
        Drain,
        NavigatorConfig::default(),
    );
    // Returns (the loop is bounded) and keeps the robot in neutral.
    let tick = nav.poll(t);
    assert_eq!(tick.command, DriveCommand::STOP);
}
