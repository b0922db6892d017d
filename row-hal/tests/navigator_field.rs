//! The navigator hosting a field layer: the row-loss rule waits while the
//! robot turns in the headland, the headland bound stops a turn that never
//! ends, the end of the rows stops the robot, and the staleness rules hold
//! mid-turn as in a row.

use row_core::field::{FieldEvent, FieldState, TurnSide, TurnStep};
use row_core::{
    DriveCommand, FieldConfig, FieldFollower, Follower, FollowerConfig, InputError, Instant, Pilot,
    PilotState, PilotStep, PipelineName, Scan, TurnPattern,
};
use row_hal::{
    Drive, ErrorKind, ErrorType, Gyro, Lidar, Navigator, NavigatorConfig, Sample, StopReason,
    WheelOdometry,
};

/// A pilot whose state the test sets; it commands `command` from every
/// motion sample off the rows and from every scan.
struct Scripted {
    state: PilotState,
    command: DriveCommand,
    resets: u32,
    resumes: u32,
}

impl Pilot<1081> for Scripted {
    fn on_speed(&mut self, _: Instant, _: f32) -> Result<Option<DriveCommand>, InputError> {
        Ok((!self.state.needs_rows()).then_some(self.command))
    }
    fn on_yaw_rate(&mut self, _: Instant, _: f32) -> Result<Option<DriveCommand>, InputError> {
        Ok((!self.state.needs_rows()).then_some(self.command))
    }
    fn on_scan(&mut self, _: &Scan) -> Result<PilotStep, InputError> {
        // Never a row finder's step: no valid row is ever seen.
        Ok(PilotStep {
            command: self.command,
            step: None,
            event: None,
        })
    }
    fn reset(&mut self) {
        self.resets += 1;
        self.state = PilotState::InRow { lane: 1, lanes: 3 };
    }
    fn resume(&mut self, turn_lost: bool) -> bool {
        // Only a lost turn is resumed, in the lane it was turning into.
        if !turn_lost {
            return false;
        }
        self.resumes += 1;
        self.state = PilotState::InRow { lane: 2, lanes: 3 };
        true
    }
    fn state(&self) -> PilotState {
        self.state
    }
}

struct OneScan(Option<Scan>);
impl ErrorType for OneScan {
    type Error = ErrorKind;
}
impl Lidar<1081> for OneScan {
    fn poll_scan(&mut self, scan: &mut Scan) -> Result<bool, ErrorKind> {
        match self.0.take() {
            Some(s) => {
                *scan = s;
                Ok(true)
            }
            None => Ok(false),
        }
    }
}

struct OneSample(Option<Sample>);
impl ErrorType for OneSample {
    type Error = ErrorKind;
}
impl Gyro for OneSample {
    fn poll_yaw_rate(&mut self) -> Result<Option<Sample>, ErrorKind> {
        Ok(self.0.take())
    }
}
impl WheelOdometry for OneSample {
    fn poll_speed(&mut self) -> Result<Option<Sample>, ErrorKind> {
        Ok(self.0.take())
    }
}

#[derive(Default)]
struct Last(Option<DriveCommand>);
impl ErrorType for Last {
    type Error = ErrorKind;
}
impl Drive for Last {
    fn drive(&mut self, c: DriveCommand) -> Result<(), ErrorKind> {
        self.0 = Some(c);
        Ok(())
    }
    fn neutral(&mut self) -> Result<(), ErrorKind> {
        self.0 = Some(DriveCommand::STOP);
        Ok(())
    }
}

const TURNING: DriveCommand = DriveCommand {
    speed: 0.4,
    yaw_rate: 0.67,
};

const TURN: PilotState = PilotState::Headland {
    turn: Some(TurnStep {
        lanes: 1,
        side: TurnSide::Left,
    }),
    phase: FieldState::FirstTurn,
};

type Nav<P> = Navigator<OneScan, OneSample, OneSample, Last, 1081, P>;

fn scripted(state: PilotState) -> Nav<Scripted> {
    Navigator::new(
        Scripted {
            state,
            command: TURNING,
            resets: 0,
            resumes: 0,
        },
        OneScan(None),
        OneSample(None),
        OneSample(None),
        Last::default(),
        NavigatorConfig::default(),
    )
}

/// Fresh gyro and odometry at `ms`, a scan too when `scan`, then a poll.
fn feed<P: Pilot<1081>>(nav: &mut Nav<P>, ms: u64, scan: Option<Scan>) -> row_hal::Tick {
    let t = Instant::from_millis(ms);
    *nav.gyro_mut() = OneSample(Some(Sample {
        stamp: t,
        value: 0.0,
    }));
    *nav.odometry_mut() = OneSample(Some(Sample {
        stamp: t,
        value: 0.4,
    }));
    nav.lidar_mut().0 = scan.map(|mut s| {
        s.stamp = t;
        s
    });
    nav.poll(t)
}

fn empty() -> Scan {
    Scan::default()
}

/// Polls at `t` with an empty scan stamped `t` waiting, the motion sensors
/// left as they are.
fn poll_with_empty_scan<P: Pilot<1081>>(nav: &mut Nav<P>, t: Instant) -> row_hal::Tick {
    let mut scan = empty();
    scan.stamp = t;
    nav.lidar_mut().0 = Some(scan);
    nav.poll(t)
}

#[test]
fn a_turn_is_not_stopped_by_the_row_loss_rule() {
    let mut nav = scripted(TURN);
    // 20 s in the headland without a single valid row: five times the
    // row-loss timeout, a third of the headland bound.
    for k in 1..=800u64 {
        let tick = feed(&mut nav, 25 * k, Some(empty()));
        assert_eq!(tick.stopped, None, "at {} ms: {tick:?}", 25 * k);
        assert_eq!(tick.command, TURNING);
        assert_eq!(tick.state, TURN);
        assert!(tick.scanned && tick.step.is_none());
    }
    assert_eq!(nav.drive_mut().0, Some(TURNING));
}

#[test]
fn a_turn_that_never_ends_is_stopped_and_stays_stopped_until_reset() {
    let mut nav = scripted(TURN);
    let bound_ms = NavigatorConfig::default().headland_timeout_us / 1000;
    let mut first_stop = None;
    // Motion every 5 ms, a scan every 25 ms.
    for ms in (5..=bound_ms + 2_000).step_by(5) {
        let tick = feed(&mut nav, ms, (ms % 25 == 0).then(empty));
        if ms < 25 {
            assert_eq!(tick.stopped, Some(StopReason::NoScanYet));
            continue;
        }
        match tick.stopped {
            None => assert!(first_stop.is_none(), "no restart at {ms} ms"),
            Some(r) => {
                assert_eq!(r, StopReason::TurnTimeout, "at {ms} ms");
                assert_eq!(tick.command, DriveCommand::STOP);
                first_stop.get_or_insert(ms);
            }
        }
    }
    // The headland clock starts at the first poll (5 ms).
    assert_eq!(first_stop, Some(bound_ms + 10));
    // Back in a row on its own: still stopped, the turn was lost.
    nav.pilot_mut().state = PilotState::InRow { lane: 2, lanes: 3 };
    let tick = feed(&mut nav, bound_ms + 2_025, Some(empty()));
    assert_eq!(tick.stopped, Some(StopReason::TurnTimeout));
    // The operator restarts it.
    nav.reset(Instant::from_millis(bound_ms + 2_030)).unwrap();
    assert_eq!(nav.pilot().resets, 1);
    let tick = feed(&mut nav, bound_ms + 2_050, Some(empty()));
    assert_eq!(tick.stopped, None, "{tick:?}");
}

#[test]
fn an_operator_resumes_a_timed_out_turn_in_the_lane_it_was_turning_into() {
    let mut nav = scripted(TURN);
    let bound_ms = NavigatorConfig::default().headland_timeout_us / 1000;
    let mut ms = 0;
    while ms <= bound_ms + 100 {
        ms += 25;
        feed(&mut nav, ms, Some(empty()));
    }
    let tick = feed(&mut nav, ms + 25, Some(empty()));
    assert_eq!(tick.stopped, Some(StopReason::TurnTimeout));
    // The navigator tells the pilot the turn was lost.
    assert!(nav.resume(Instant::from_millis(ms + 30)).unwrap());
    assert_eq!((nav.pilot().resumes, nav.pilot().resets), (1, 0));
    // Neutral until fresh data, then on in the lane the turn went to.
    let tick = feed(&mut nav, ms + 50, Some(empty()));
    assert_eq!(tick.stopped, None, "{tick:?}");
    assert_eq!(tick.state, PilotState::InRow { lane: 2, lanes: 3 });
}

#[test]
fn a_resume_the_pilot_declines_changes_nothing() {
    let mut nav = scripted(TURN);
    for k in 1..=40u64 {
        assert_eq!(feed(&mut nav, 25 * k, Some(empty())).stopped, None);
    }
    // A turn under way: the pilot has nothing to resume, the robot drives on.
    assert!(!nav.resume(Instant::from_millis(1_010)).unwrap());
    assert_eq!(nav.pilot().resumes, 0);
    let tick = feed(&mut nav, 1_025, Some(empty()));
    assert_eq!(tick.stopped, None, "{tick:?}");
    assert_eq!(tick.state, TURN);
}

#[test]
fn rows_are_lost_again_once_the_turn_is_over() {
    let mut nav = scripted(TURN);
    for k in 1..=400u64 {
        assert_eq!(feed(&mut nav, 25 * k, Some(empty())).stopped, None);
    }
    // In the new lane at 10 s; no valid row from there on.
    nav.pilot_mut().state = PilotState::InRow { lane: 2, lanes: 3 };
    let mut first_stop = None;
    for k in 401..=700u64 {
        let tick = feed(&mut nav, 25 * k, Some(empty()));
        if let Some(r) = tick.stopped {
            assert_eq!(r, StopReason::RowsLost);
            first_stop.get_or_insert(25 * k);
        }
    }
    // The row clock started again at the last headland poll (10 000 ms).
    assert_eq!(first_stop, Some(14_025));
}

#[test]
fn the_end_of_the_rows_and_a_given_up_turn_stop() {
    for (state, reason) in [
        (PilotState::EndOfRow, StopReason::EndOfRow),
        (PilotState::TurnFailed, StopReason::TurnFailed),
    ] {
        let mut nav = scripted(state);
        for k in 1..=10u64 {
            let tick = feed(&mut nav, 25 * k, Some(empty()));
            assert_eq!(tick.stopped, Some(reason));
            assert_eq!(tick.command, DriveCommand::STOP);
            assert_eq!(nav.drive_mut().0, Some(DriveCommand::STOP));
        }
    }
}

#[test]
fn stale_scans_and_silent_motion_stop_a_turn() {
    let mut nav = scripted(TURN);
    for k in 1..=40u64 {
        assert_eq!(feed(&mut nav, 25 * k, Some(empty())).stopped, None);
    }
    // Scans stop at 1000 ms; motion goes on and keeps steering the turn.
    let mut stopped_at = None;
    for ms in (1005..=1200).step_by(5) {
        let tick = feed(&mut nav, ms, None);
        if ms <= 1100 {
            assert_eq!(tick.stopped, None, "at {ms}");
            assert_eq!(tick.command, TURNING);
        } else {
            assert_eq!(tick.stopped, Some(StopReason::StaleScan), "at {ms}");
            assert_eq!(tick.command, DriveCommand::STOP);
            stopped_at.get_or_insert(ms);
        }
    }
    assert_eq!(stopped_at, Some(1105));
    // Scans again, but the gyro falls silent mid-turn.
    assert_eq!(feed(&mut nav, 1225, Some(empty())).stopped, None);
    let t = Instant::from_millis(1400);
    *nav.odometry_mut() = OneSample(Some(Sample {
        stamp: t,
        value: 0.4,
    }));
    let tick = poll_with_empty_scan(&mut nav, t);
    assert_eq!(tick.stopped, Some(StopReason::StaleGyro));
    assert_eq!(tick.command, DriveCommand::STOP);
}

/// Ranges of an ideal lane (rows at ±`half` metres, a plant every 10 cm)
/// up to `reach` metres ahead.
fn lane(half: f32, reach: f32, stamp: Instant, seed: u64) -> Scan {
    let g = row_core::BeamGeometry::UST10LX;
    let mut scan = Scan::empty(g);
    for (i, r) in scan.raw_mut().iter_mut().enumerate() {
        let (s, c) = (libm::sinf(g.angle(i)), libm::cosf(g.angle(i)));
        if c > 0.0 && s.abs() > 1e-3 {
            let d = half / s.abs();
            let x = d * c;
            if x < reach && (x * 10.0).fract() < 0.5 {
                *r = d + 1e-3 * ((i as u64 * 13 + seed) % 7) as f32;
            }
        }
    }
    scan.stamp = stamp;
    scan
}

/// A field layer for three lanes, `1L` then `1R`, that may find the row end
/// after a metre.
pub fn field_follower() -> FieldFollower {
    let follower = Follower::for_pipeline(PipelineName::PlEkf, &FollowerConfig::default()).unwrap();
    let config = FieldConfig {
        lanes: 3,
        pattern: TurnPattern::parse(["1L", "1R"]).unwrap(),
        min_row_travel: 1.0,
        ..FieldConfig::default()
    };
    FieldFollower::new(follower, config).unwrap()
}

/// A robot that does exactly what it is told, seen by a field layer in the
/// navigator: rows around it in a lane, nothing in the headland, rows again
/// once it enters the next lane. Returns every state seen and every event.
fn ideal_field_drive(
    nav: &mut Nav<FieldFollower>,
    seconds: u64,
) -> (Vec<PilotState>, Vec<FieldEvent>) {
    let mut states = Vec::new();
    let mut events = Vec::new();
    let mut command = DriveCommand::STOP;
    let mut in_lane_m = 0.0f32;
    for ms in (5..=seconds * 1000).step_by(5) {
        let t = Instant::from_millis(ms);
        *nav.gyro_mut() = OneSample(Some(Sample {
            stamp: t,
            value: command.yaw_rate,
        }));
        *nav.odometry_mut() = OneSample(Some(Sample {
            stamp: t,
            value: command.speed,
        }));
        let state = nav.pilot().state();
        if state == FieldState::InRow {
            in_lane_m += command.speed * 0.005;
        } else {
            in_lane_m = 0.0;
        }
        if ms % 25 == 0 {
            // Rows for 3 m of a lane, then open ground; rows ahead when
            // entering.
            let reach = match state {
                FieldState::InRow => (3.0 - in_lane_m).max(0.0) + 0.5,
                FieldState::Enter => 3.0,
                _ => 0.0,
            };
            nav.lidar_mut().0 = Some(lane(0.38, reach, t, ms));
        }
        let tick = nav.poll(t);
        command = tick.command;
        if states.last() != Some(&tick.state) {
            states.push(tick.state);
        }
        events.extend(tick.event);
        if ms >= 25 && (tick.state.needs_rows() || tick.state.in_headland()) {
            assert_eq!(tick.stopped, None, "at {ms} ms in {}: {tick:?}", tick.state);
        }
    }
    (states, events)
}

#[test]
fn a_field_layer_drives_three_lanes_through_the_navigator_and_stops_at_the_end() {
    let mut nav: Nav<FieldFollower> = Navigator::new(
        field_follower(),
        OneScan(None),
        OneSample(None),
        OneSample(None),
        Last::default(),
        NavigatorConfig::default(),
    );
    let (states, events) = ideal_field_drive(&mut nav, 90);
    let labels: Vec<String> = states.iter().map(|s| s.to_string()).collect();
    let joined = labels.join(" → ");
    for want in [
        "in row 1/3",
        "turning 1L (out)",
        "turning 1L (first_turn)",
        "turning 1L (across)",
        "turning 1L (second_turn)",
        "turning 1L (enter)",
        "in row 2/3",
        "turning 1R (first_turn)",
        "in row 3/3",
        "to the row end",
        "end of row",
    ] {
        assert!(
            labels.iter().any(|l| l == want),
            "{want} missing in {joined}"
        );
    }
    assert_eq!(states.last(), Some(&PilotState::EndOfRow), "{joined}");
    assert_eq!(
        events,
        [
            FieldEvent::RowEnd,
            FieldEvent::LaneEntered,
            FieldEvent::RowEnd,
            FieldEvent::LaneEntered,
            FieldEvent::LastRowEnd,
            FieldEvent::EndOfField
        ]
    );
    assert_eq!(nav.pilot().turns_done(), 2);
    assert_eq!(nav.drive_mut().0, Some(DriveCommand::STOP));
    let tick = feed(&mut nav, 90_005, None);
    assert_eq!(tick.stopped, Some(StopReason::EndOfRow));
}

mod stale_in_every_state {
    use super::*;
    use proptest::prelude::*;

    /// What goes wrong at one 5 ms step of the ideal field drive.
    #[derive(Clone, Copy, Debug)]
    struct Trouble {
        /// Silence of the LiDAR from here, in steps.
        scan_gap: u32,
        gyro_gap: u32,
        odometry_gap: u32,
        /// The LiDAR reports an error at this step.
        lidar_error: bool,
    }

    fn trouble() -> impl Strategy<Value = Trouble> {
        (
            prop_oneof![30 => Just(0u32), 1 => 1u32..80],
            prop_oneof![60 => Just(0u32), 1 => 1u32..40],
            prop_oneof![60 => Just(0u32), 1 => 1u32..40],
            prop::bool::weighted(0.003),
        )
            .prop_map(|(scan_gap, gyro_gap, odometry_gap, lidar_error)| Trouble {
                scan_gap,
                gyro_gap,
                odometry_gap,
                lidar_error,
            })
    }

    struct MaybeLidar {
        scan: Option<Scan>,
        error: bool,
    }
    impl ErrorType for MaybeLidar {
        type Error = ErrorKind;
    }
    impl Lidar<1081> for MaybeLidar {
        fn poll_scan(&mut self, scan: &mut Scan) -> Result<bool, ErrorKind> {
            if std::mem::take(&mut self.error) {
                return Err(ErrorKind::Disconnected);
            }
            match self.scan.take() {
                Some(s) => {
                    *scan = s;
                    Ok(true)
                }
                None => Ok(false),
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig {
            cases: 48,
            failure_persistence: None,
            rng_algorithm: proptest::test_runner::RngAlgorithm::ChaCha,
            ..ProptestConfig::default()
        })]

        /// The ideal field drive with devices falling silent and failing at
        /// random: in every field state, data older than their timeout give
        /// neutral at once, and every command sent is finite and within the
        /// follower's and the turn's limits.
        #[test]
        fn stale_data_give_neutral_in_every_field_state(
            troubles in proptest::collection::vec(trouble(), 6_000),
        ) {
            let config = NavigatorConfig::default();
            let mut nav = Navigator::new(
                field_follower(),
                MaybeLidar { scan: None, error: false },
                OneSample(None),
                OneSample(None),
                Last::default(),
                config,
            );
            let (max_speed, max_yaw_rate) = {
                let f = FollowerConfig::default();
                let c = nav.pilot().config();
                (f.speed.max(c.turn_speed), f.pid.output_limit.max(c.max_yaw_rate))
            };
            let mut command = DriveCommand::STOP;
            let mut in_lane_m = 0.0f32;
            let (mut scan_gap, mut gyro_gap, mut odometry_gap) = (0u32, 0u32, 0u32);
            let (mut last_scan, mut last_gyro, mut last_odometry) = (None::<u64>, None::<u64>, None::<u64>);
            let mut stale_seen_in: Vec<FieldState> = Vec::new();
            for (k, tr) in troubles.iter().enumerate() {
                let ms = 5 * (k as u64 + 1);
                let t = Instant::from_millis(ms);
                scan_gap = scan_gap.saturating_sub(1).max(tr.scan_gap);
                gyro_gap = gyro_gap.saturating_sub(1).max(tr.gyro_gap);
                odometry_gap = odometry_gap.saturating_sub(1).max(tr.odometry_gap);
                if gyro_gap == 0 {
                    *nav.gyro_mut() = OneSample(Some(Sample { stamp: t, value: command.yaw_rate }));
                    last_gyro = Some(ms);
                }
                if odometry_gap == 0 {
                    *nav.odometry_mut() = OneSample(Some(Sample { stamp: t, value: command.speed }));
                    last_odometry = Some(ms);
                }
                let state = nav.pilot().state();
                if state == FieldState::InRow {
                    in_lane_m += command.speed * 0.005;
                } else {
                    in_lane_m = 0.0;
                }
                if ms % 25 == 0 && scan_gap == 0 {
                    let reach = match state {
                        FieldState::InRow => (3.0 - in_lane_m).max(0.0) + 0.5,
                        FieldState::Enter => 3.0,
                        _ => 0.0,
                    };
                    nav.lidar_mut().scan = Some(lane(0.38, reach, t, ms));
                    last_scan = Some(ms);
                }
                nav.lidar_mut().error = tr.lidar_error;
                let tick = nav.poll(t);
                command = tick.command;

                let old = |last: Option<u64>, timeout_us: u64| {
                    last.is_none_or(|l| (ms - l) * 1000 > timeout_us)
                };
                let stale = old(last_scan, config.scan_timeout_us)
                    || old(last_gyro, config.motion_timeout_us)
                    || old(last_odometry, config.motion_timeout_us)
                    || tr.lidar_error;
                if stale {
                    prop_assert_eq!(tick.command, DriveCommand::STOP, "at {} ms in {}: {:?}", ms, tick.state, tick);
                    prop_assert!(tick.stopped.is_some());
                    prop_assert_eq!(nav.drive_mut().0, Some(DriveCommand::STOP));
                    if !stale_seen_in.contains(&state) {
                        stale_seen_in.push(state);
                    }
                }
                if matches!(tick.state, PilotState::EndOfRow | PilotState::TurnFailed) {
                    prop_assert_eq!(tick.command, DriveCommand::STOP);
                }
                prop_assert!(tick.command.speed.is_finite() && tick.command.yaw_rate.is_finite());
                prop_assert!(tick.command.speed.abs() <= max_speed + 1e-6, "{:?}", tick);
                prop_assert!(tick.command.yaw_rate.abs() <= max_yaw_rate + 1e-6, "{:?}", tick);
                if tick.state.in_headland() {
                    prop_assert_ne!(tick.stopped, Some(StopReason::RowsLost));
                }
            }
            // The drive reached the headland: the rules were checked off the
            // rows, not only in the first lane.
            prop_assert!(
                nav.pilot().lanes_done() >= 1,
                "stale in {:?}, state {:?}", stale_seen_in, nav.pilot().state()
            );
        }
    }
}

#[test]
fn stale_data_stop_every_headland_phase_backing_up_included() {
    const BACKING: DriveCommand = DriveCommand {
        speed: -0.4,
        yaw_rate: 0.1,
    };
    for phase in [
        FieldState::Out,
        FieldState::Back,
        FieldState::FirstTurn,
        FieldState::Across,
        FieldState::SecondTurn,
        FieldState::Enter,
    ] {
        let state = PilotState::Headland {
            turn: Some(TurnStep {
                lanes: 2,
                side: TurnSide::Right,
            }),
            phase,
        };
        let mut nav = scripted(state);
        let command = if phase == FieldState::Back {
            BACKING
        } else {
            TURNING
        };
        nav.pilot_mut().command = command;
        for k in 1..=40u64 {
            let tick = feed(&mut nav, 25 * k, Some(empty()));
            assert_eq!(tick.stopped, None, "{phase:?}");
            assert_eq!(tick.command, command, "{phase:?}");
        }
        // Scans stop at 1000 ms: neutral once they are older than the
        // timeout, in this phase as in a row, reversing or not.
        let mut stopped_at = None;
        for ms in (1005..=1200).step_by(5) {
            let tick = feed(&mut nav, ms, None);
            if tick.stopped.is_some() {
                assert_eq!(tick.stopped, Some(StopReason::StaleScan), "{phase:?} {ms}");
                assert_eq!(tick.command, DriveCommand::STOP);
                assert_eq!(nav.drive_mut().0, Some(DriveCommand::STOP));
                stopped_at.get_or_insert(ms);
            } else {
                // Once stopped, it stays stopped until scans come again.
                assert_eq!(stopped_at, None, "{phase:?} {ms}");
                assert_eq!(tick.command, command, "{phase:?} {ms}");
            }
        }
        assert_eq!(stopped_at, Some(1105), "{phase:?}");
        // Scans again; then the odometry falls silent, then the gyro.
        assert_eq!(feed(&mut nav, 1225, Some(empty())).stopped, None);
        for (ms, silent, reason) in [
            (1400, "odometry", StopReason::StaleOdometry),
            (1600, "gyro", StopReason::StaleGyro),
        ] {
            // 175 ms after the last sample of the device falling silent.
            let t = Instant::from_millis(ms);
            let fresh = Sample {
                stamp: t,
                value: 0.4,
            };
            *nav.gyro_mut() = OneSample((silent != "gyro").then_some(fresh));
            *nav.odometry_mut() = OneSample((silent != "odometry").then_some(fresh));
            let tick = poll_with_empty_scan(&mut nav, t);
            assert_eq!(tick.stopped, Some(reason), "{phase:?} {silent}");
            assert_eq!(tick.command, DriveCommand::STOP);
            assert_eq!(feed(&mut nav, ms + 25, Some(empty())).stopped, None);
            assert_eq!(nav.drive_mut().0, Some(command), "{phase:?}");
        }
    }
}
