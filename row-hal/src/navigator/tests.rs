use super::*;
use crate::error::ErrorType;
use crate::sample::Sample;
use row_core::{BeamGeometry, FollowerConfig, PipelineName};
use std::vec::Vec;

/// Ranges of an ideal lane: two straight walls at ±`half` metres.
fn lane_scan(half: f32, stamp: Instant) -> Scan {
    let g = BeamGeometry::UST10LX;
    let mut scan = Scan::empty(g);
    for (i, r) in scan.raw_mut().iter_mut().enumerate() {
        let s = libm::sinf(g.angle(i));
        let c = libm::cosf(g.angle(i));
        // Only forward beams hit a wall within 3 m ahead; a row is dotted every 10 cm.
        if c > 0.0 && s.abs() > 1e-3 {
            let d = half / s.abs();
            let x = d * c;
            if x < 3.0 && (x * 10.0).fract() < 0.5 {
                // Millimetre noise that changes from scan to scan, as a
                // real sensor's does.
                let noise = ((i as u64 * 7 + stamp.as_micros() / 25_000) % 5) as f32;
                *r = d + 1e-3 * noise;
            }
        }
    }
    scan.stamp = stamp;
    scan
}

/// A LiDAR that delivers a scan whenever one is queued.
struct QueueLidar(Vec<Scan>);
impl ErrorType for QueueLidar {
    type Error = ErrorKind;
}
impl Lidar<1081> for QueueLidar {
    fn poll_scan(&mut self, scan: &mut Scan) -> Result<bool, ErrorKind> {
        match self.0.pop() {
            Some(s) => {
                *scan = s;
                Ok(true)
            }
            None => Ok(false),
        }
    }
}

struct Steady(Option<Instant>, f32);
impl ErrorType for Steady {
    type Error = ErrorKind;
}
impl Gyro for Steady {
    fn poll_yaw_rate(&mut self) -> Result<Option<Sample>, ErrorKind> {
        Ok(self.0.take().map(|stamp| Sample {
            stamp,
            value: self.1,
        }))
    }
}
impl WheelOdometry for Steady {
    fn poll_speed(&mut self) -> Result<Option<Sample>, ErrorKind> {
        Ok(self.0.take().map(|stamp| Sample {
            stamp,
            value: self.1,
        }))
    }
}

#[derive(Default)]
struct Recorder(Vec<Option<DriveCommand>>);
impl ErrorType for Recorder {
    type Error = ErrorKind;
}
impl Drive for Recorder {
    fn drive(&mut self, c: DriveCommand) -> Result<(), ErrorKind> {
        self.0.push(Some(c));
        Ok(())
    }
    fn neutral(&mut self) -> Result<(), ErrorKind> {
        self.0.push(None);
        Ok(())
    }
}

type Nav = Navigator<QueueLidar, Steady, Steady, Recorder>;

fn navigator() -> Nav {
    let follower = Follower::for_pipeline(PipelineName::PlEkf, &FollowerConfig::default()).unwrap();
    Navigator::new(
        follower,
        QueueLidar(Vec::new()),
        Steady(None, 0.0),
        Steady(None, 0.7),
        Recorder::default(),
        NavigatorConfig::default(),
    )
}

/// Feeds fresh gyro, odometry and a scan at `t_ms`, then polls.
fn feed(nav: &mut Nav, t_ms: u64, scan: bool) -> Tick {
    let t = Instant::from_millis(t_ms);
    nav.gyro.0 = Some(t);
    nav.odometry.0 = Some(t);
    if scan {
        nav.lidar.0.push(lane_scan(0.375, t));
    }
    nav.poll(t)
}

#[test]
fn starts_in_neutral_and_drives_on_fresh_data() {
    let mut nav = navigator();
    let t = nav.poll(Instant::ZERO);
    assert_eq!(t.stopped, Some(StopReason::NoScanYet));
    assert_eq!(nav.drive.0.first(), Some(&None), "neutral comes first");
    let t = feed(&mut nav, 25, true);
    assert_eq!(t.stopped, None, "{t:?}");
    assert!((t.command.speed - 0.7).abs() < 1e-6);
    let m = t.step.unwrap().report.measurement;
    assert!(m.valid_left && m.valid_right, "{m:?}");
}

#[test]
fn stale_scans_stop_the_robot_and_only_fresh_valid_data_restart_it() {
    let mut nav = navigator();
    for k in 1..=40 {
        let t = feed(&mut nav, 25 * k, true);
        assert_eq!(t.stopped, None, "scan {k}: {t:?}");
    }
    // Scans stop at 1000 ms; gyro and odometry continue.
    let mut stopped_at = None;
    for ms in (1001..=1300).step_by(5) {
        let t = feed(&mut nav, ms, false);
        if ms <= 1100 {
            assert_eq!(t.stopped, None, "within the 100 ms timeout at {ms}");
            assert!(t.command.speed > 0.0);
        } else {
            assert_eq!(t.stopped, Some(StopReason::StaleScan), "at {ms}");
            assert_eq!(t.command, DriveCommand::STOP);
            assert_eq!(nav.drive.0.last(), Some(&None), "neutral written at {ms}");
            stopped_at.get_or_insert(ms);
        }
    }
    assert_eq!(stopped_at, Some(1101));
    // A fresh valid scan restarts motion.
    let t = feed(&mut nav, 1305, true);
    assert_eq!(t.stopped, None);
    assert!(t.command.speed > 0.0);
}

#[test]
fn a_frozen_sensor_stops_the_robot_within_the_scan_timeout_and_it_resumes() {
    let mut nav = navigator();
    let stamped = |t_ms: u64, raw: u32| {
        let mut s = lane_scan(0.375, Instant::from_millis(t_ms));
        s.sensor_stamp = Some(row_core::SensorStamp::scip(raw));
        s
    };
    let poll = |nav: &mut Nav, t_ms: u64, scan: Scan| {
        let t = Instant::from_millis(t_ms);
        nav.gyro.0 = Some(t);
        nav.odometry.0 = Some(t);
        nav.lidar.0.push(scan);
        nav.poll(t)
    };
    for k in 1..=20u64 {
        let t = poll(&mut nav, 25 * k, stamped(25 * k, 25 * k as u32));
        assert_eq!(t.stopped, None, "scan {k}");
    }
    // From 525 ms on the sensor re-sends its last frame (stamp 500) on time.
    let mut stopped_at = None;
    for k in 21..=40u64 {
        let t = poll(&mut nav, 25 * k, stamped(25 * k, 500));
        assert!(
            t.step.is_none(),
            "a repeated scan never reaches the follower"
        );
        if t.stopped.is_some() {
            assert_eq!(
                t.stopped,
                Some(StopReason::FrozenScan(Staleness::RepeatedStamp))
            );
            assert_eq!(t.command, DriveCommand::STOP);
            stopped_at.get_or_insert(25 * k);
        }
    }
    // The last new scan was at 500 ms; the 100 ms timeout passes after 600.
    assert_eq!(stopped_at, Some(625));
    // The sensor moves on: driving resumes at once.
    let t = poll(&mut nav, 1025, stamped(1025, 1025));
    assert_eq!(t.stopped, None);
    assert!(t.command.speed > 0.0);
}

/// A lane scan taken by the sensor at `sensor_ms` (its clock reads the
/// host's), delivered at `arrival_ms`.
fn taken_at(sensor_ms: u64, arrival_ms: u64) -> Scan {
    let mut s = lane_scan(0.375, Instant::from_millis(sensor_ms));
    s.stamp = Instant::from_millis(arrival_ms);
    s.sensor_stamp = Some(row_core::SensorStamp::scip((sensor_ms % (1 << 24)) as u32));
    s
}

/// Polls every millisecond from `from_ms` to `to_ms` with fresh gyro and
/// odometry, delivering the scans of `deliveries` (sensor ms, arrival ms)
/// when due; returns per poll the true age of the newest data delivered
/// (ms) and the tick.
fn run_link(
    nav: &mut Nav,
    from_ms: u64,
    to_ms: u64,
    deliveries: &[(u64, u64)],
    newest: &mut u64,
) -> Vec<(u64, u64, Tick)> {
    let mut out = Vec::new();
    for ms in from_ms..to_ms {
        let t = Instant::from_millis(ms);
        nav.gyro.0 = Some(t);
        nav.odometry.0 = Some(t);
        if let Some(&(sensor, _)) = deliveries.iter().find(|(_, a)| *a == ms) {
            nav.lidar.0.push(taken_at(sensor, ms));
            *newest = sensor;
        }
        let tick = nav.poll(t);
        out.push((ms, ms - *newest, tick));
    }
    out
}

/// Every poll whose newest data are older than the limit is neutral.
fn assert_never_drives_on_old_data(ticks: &[(u64, u64, Tick)], limit_ms: u64) {
    for (ms, age, tick) in ticks {
        if *age > limit_ms {
            assert_eq!(
                tick.command,
                DriveCommand::STOP,
                "at {ms} ms, data {age} ms old: {tick:?}"
            );
        }
    }
}

#[test]
fn a_link_that_queues_scans_stops_the_robot_when_the_data_grow_old() {
    // 40 Hz sensor; from 1000 ms on, the link delivers one queued scan
    // every 50 ms (half the rate), then every 31.25 ms (0.8x).
    for delivery_us in [50_000u64, 31_250] {
        let mut nav = navigator();
        let mut d: Vec<(u64, u64)> = (1..40).map(|k| (25 * k, 25 * k)).collect();
        for j in 0..80u64 {
            d.push((1000 + 25 * j, 1000 + j * delivery_us / 1000));
        }
        let mut newest = 0;
        let ticks = run_link(&mut nav, 25, 3000, &d, &mut newest);
        assert_never_drives_on_old_data(&ticks, 100);
        let drove_before = ticks
            .iter()
            .any(|(ms, _, t)| *ms < 1000 && t.stopped.is_none());
        assert!(drove_before);
        let last = ticks.last().unwrap();
        assert!(
            matches!(
                last.2.stopped,
                Some(StopReason::Late(Sensor::Lidar) | StopReason::LowScanRate)
            ),
            "{delivery_us}: {:?}",
            last.2
        );
    }
}

#[test]
fn a_delay_that_starts_mid_run_stops_the_robot_until_fresh_data_return() {
    for delay in [150u64, 400] {
        let mut nav = navigator();
        let mut d: Vec<(u64, u64)> = (1..40).map(|k| (25 * k, 25 * k + 2)).collect();
        // Delayed from 1000 ms to 3000 ms (what is still queued then is
        // dropped), then on time again.
        d.extend(
            (40..120)
                .map(|k| (25 * k, 25 * k + 2 + delay))
                .filter(|&(_, a)| a < 3000),
        );
        d.extend((120..160).map(|k| (25 * k, 25 * k + 2)));
        let mut newest = 0;
        let ticks = run_link(&mut nav, 25, 4000, &d, &mut newest);
        // Ages count from the fastest transfer seen (2 ms here).
        assert_never_drives_on_old_data(&ticks, 102);
        let late = ticks
            .iter()
            .filter(|(ms, _, _)| (1100 + delay..3000).contains(ms))
            .all(|(_, _, t)| t.stopped.is_some());
        assert!(late, "{delay} ms: drove during the delay");
        let resumed = ticks
            .iter()
            .find(|(ms, _, t)| *ms >= 3000 && t.stopped.is_none());
        assert!(resumed.is_some(), "{delay} ms: never drove again");
        assert!(
            resumed.unwrap().0 <= 3100,
            "{delay} ms: resumed at {:?}",
            resumed.unwrap().0
        );
    }
}

#[test]
fn a_slow_sensor_stops_the_robot_by_its_rate() {
    // Stamps and arrivals agree, but only 20 scans a second arrive.
    let mut nav = navigator();
    let d: Vec<(u64, u64)> = (1..100).map(|k| (50 * k, 50 * k)).collect();
    let mut newest = 0;
    let ticks = run_link(&mut nav, 50, 5000, &d, &mut newest);
    let stopped = ticks
        .iter()
        .filter(|(ms, _, _)| *ms > 1000)
        .all(|(_, _, t)| t.stopped == Some(StopReason::LowScanRate));
    assert!(stopped, "{:?}", ticks[1000].2);
    assert_eq!(nav.scan_rate_percent(), Some(50));
}

#[test]
fn a_sensor_clock_that_jumps_back_stops_then_resumes_on_the_new_timeline() {
    let mut nav = navigator();
    let mut d: Vec<(u64, u64)> = (1..40).map(|k| (25 * k, 25 * k + 1)).collect();
    let mut newest = 0;
    let mut ticks = run_link(&mut nav, 25, 1000, &d, &mut newest);
    // From 1000 ms on, stamps read 5 s less (a restarted sensor clock).
    d = (40..120).map(|k| (25 * k, 25 * k + 1)).collect();
    for ms in 1000..3000u64 {
        let t = Instant::from_millis(ms);
        nav.gyro.0 = Some(t);
        nav.odometry.0 = Some(t);
        if let Some(&(sensor, _)) = d.iter().find(|(_, a)| *a == ms) {
            let mut s = taken_at(sensor, ms);
            s.sensor_stamp = Some(row_core::SensorStamp::scip(
                (sensor + (1 << 24) - 5000) as u32 % (1 << 24),
            ));
            nav.lidar.0.push(s);
            newest = sensor;
        }
        ticks.push((ms, ms - newest, nav.poll(t)));
    }
    assert_never_drives_on_old_data(&ticks, 101);
    let stop = ticks
        .iter()
        .find(|(ms, _, t)| *ms > 1000 && t.stopped.is_some())
        .unwrap();
    assert!(stop.0 <= 1100, "stopped at {}", stop.0);
    let resumed = ticks
        .iter()
        .find(|(ms, _, t)| *ms > stop.0 && t.stopped.is_none())
        .unwrap();
    // Eight scans on the new timeline, then fresh.
    assert!(
        resumed.0 <= 1000 + 25 * (u64::from(crate::freshness::RESYNC_SCANS) + 2),
        "resumed at {}",
        resumed.0
    );
    assert!(ticks.last().unwrap().2.stopped.is_none());
}

#[test]
fn four_identical_scans_while_moving_stop_the_robot_at_once() {
    let mut nav = navigator();
    for k in 1..=20 {
        feed(&mut nav, 25 * k, true);
    }
    // The sensor repeats one frame with advancing stamps from 525 ms on.
    let frozen = lane_scan(0.375, Instant::from_millis(525));
    let mut stopped_at = None;
    for k in 21..=40u64 {
        let t = Instant::from_millis(25 * k);
        nav.gyro.0 = Some(t);
        nav.odometry.0 = Some(t);
        let mut s = frozen.clone();
        s.stamp = t;
        s.sensor_stamp = Some(row_core::SensorStamp::scip(25 * k as u32));
        nav.lidar.0.push(s);
        let tick = nav.poll(t);
        if tick.stopped.is_some() {
            assert_eq!(
                tick.stopped,
                Some(StopReason::FrozenScan(Staleness::IdenticalRanges))
            );
            stopped_at.get_or_insert(25 * k);
        } else {
            assert!(stopped_at.is_none(), "drove again at {} ms", 25 * k);
        }
    }
    // Frames at 525, 550, 575 and 600 ms: the fourth stops the robot.
    assert_eq!(stopped_at, Some(600));
}

#[test]
fn a_late_gyro_sample_stops_the_robot_at_once() {
    let mut nav = navigator();
    feed(&mut nav, 25, true);
    let t = Instant::from_millis(50);
    nav.gyro.0 = Some(Instant::ZERO.plus_micros(0));
    nav.odometry.0 = Some(t);
    nav.lidar.0.push(lane_scan(0.375, t));
    // 50 ms old: within the 100 ms limit.
    assert_eq!(nav.poll(t).stopped, None);
    let t = Instant::from_millis(200);
    nav.gyro.0 = Some(Instant::from_millis(60));
    nav.odometry.0 = Some(t);
    nav.lidar.0.push(lane_scan(0.375, t));
    assert_eq!(nav.poll(t).stopped, Some(StopReason::Late(Sensor::Gyro)));
    // Stamped 5 s ahead of the clock: refused too.
    let t = Instant::from_millis(210);
    nav.gyro.0 = Some(Instant::from_millis(5_210));
    nav.odometry.0 = Some(t);
    assert_eq!(
        nav.poll(t).stopped,
        Some(StopReason::AheadOfClock(Sensor::Gyro))
    );
    // A fresh sample: driving again.
    let t = Instant::from_millis(225);
    nav.gyro.0 = Some(t);
    nav.odometry.0 = Some(t);
    nav.lidar.0.push(lane_scan(0.375, t));
    assert_eq!(nav.poll(t).stopped, None);
}

#[test]
fn silent_gyro_stops() {
    let mut nav = navigator();
    feed(&mut nav, 25, true);
    let t = Instant::from_millis(150);
    nav.odometry.0 = Some(t);
    nav.lidar.0.push(lane_scan(0.375, t));
    let tick = nav.poll(t);
    assert_eq!(tick.stopped, Some(StopReason::StaleGyro));
    assert_eq!(tick.command, DriveCommand::STOP);
}

#[test]
fn lost_rows_stop_after_the_row_loss_timeout() {
    let mut nav = navigator();
    feed(&mut nav, 25, true);
    let mut first_stop = None;
    for k in 2..=200 {
        let t = Instant::from_millis(25 * k);
        nav.gyro.0 = Some(t);
        nav.odometry.0 = Some(t);
        let mut empty = Scan::default();
        empty.stamp = t;
        nav.lidar.0.push(empty);
        let tick = nav.poll(t);
        if tick.stopped.is_some() {
            assert_eq!(tick.stopped, Some(StopReason::RowsLost));
            first_stop.get_or_insert(25 * k);
        } else {
            assert!(first_stop.is_none(), "no restart without valid rows");
        }
    }
    // Last valid rows at 25 ms; the 4 s timeout passes at 4025 ms.
    assert_eq!(first_stop, Some(4050));
}

#[test]
fn device_errors_stop_and_are_reported() {
    struct Broken;
    impl ErrorType for Broken {
        type Error = ErrorKind;
    }
    impl Lidar<1081> for Broken {
        fn poll_scan(&mut self, _: &mut Scan) -> Result<bool, ErrorKind> {
            Err(ErrorKind::Disconnected)
        }
    }
    let follower = Follower::for_pipeline(PipelineName::Pl, &FollowerConfig::default()).unwrap();
    let mut nav = Navigator::new(
        follower,
        Broken,
        crate::NoGyro,
        crate::NoOdometry,
        Recorder::default(),
        NavigatorConfig::default(),
    );
    let t = nav.poll(Instant::from_millis(1));
    assert_eq!(
        t.error,
        Some(NavigatorError::Lidar(ErrorKind::Disconnected))
    );
    assert_eq!(
        t.stopped,
        Some(StopReason::DeviceError(ErrorKind::Disconnected))
    );
    assert!(nav.drive.0.iter().all(|c| c.is_none()));
}

#[test]
fn timeouts_scale_with_the_scan_rate() {
    assert_eq!(
        NavigatorConfig::for_scan_rate(40.0).scan_timeout_us,
        100_000
    );
    assert_eq!(
        NavigatorConfig::for_scan_rate(10.0).scan_timeout_us,
        400_000
    );
    assert_eq!(NavigatorConfig::for_scan_rate(5.0).scan_timeout_us, 800_000);
    assert_eq!(
        NavigatorConfig::for_scan_rate(f32::NAN).scan_timeout_us,
        100_000
    );
}

#[test]
fn data_from_before_a_clock_step_back_are_stale_not_fresh() {
    let mut nav = navigator();
    for k in 1..=40 {
        let t = feed(&mut nav, 10_000 + 25 * k, true);
        assert_eq!(t.stopped, None, "scan {k}: {t:?}");
    }
    // The clock is set back 5 s and nothing new comes: the last data lie
    // 5 s ahead of it and must not keep the robot going.
    let t = nav.poll(Instant::from_millis(5_000));
    assert!(t.stopped.is_some(), "{t:?}");
    assert_eq!(t.command, DriveCommand::STOP);
    // A step back within the timeout still stops once the data are that
    // old on the new clock: at most the timeout plus the step.
    let mut nav = navigator();
    for k in 1..=40 {
        feed(&mut nav, 10_000 + 25 * k, true);
    }
    assert_eq!(nav.poll(Instant::from_millis(10_950)).stopped, None);
    assert!(nav.poll(Instant::from_millis(11_101)).stopped.is_some());
}

#[test]
fn a_new_scan_rate_changes_the_timeouts() {
    let mut nav = navigator();
    nav.set_config(NavigatorConfig::for_scan_rate(10.0));
    assert_eq!(nav.config().scan_timeout_us, 400_000);
    // Scans 100 ms apart drive: neither stale nor a low rate.
    let mut last = None;
    for k in 1..=30 {
        last = Some(feed(&mut nav, 100 * k, true));
        for ms in [20, 40, 60, 80] {
            let t = Instant::from_millis(100 * k + ms);
            nav.gyro.0 = Some(t);
            nav.odometry.0 = Some(t);
            let tick = nav.poll(t);
            if k > 10 {
                assert_eq!(tick.stopped, None, "at {} ms: {tick:?}", 100 * k + ms);
            }
        }
    }
    assert_eq!(last.and_then(|t| t.stopped), None);
}
