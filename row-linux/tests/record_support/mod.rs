//! A closed-loop simulated run recorded through the recording taps, built
//! from row-sim's public devices the way `row_sim::run_on` drives them (same
//! physics step, sensor clocks and Navigator), without its scoring.

#![allow(dead_code)]

use std::cell::RefCell;
use std::io::{Seek, Write};
use std::rc::Rc;

use row_core::{Follower, FollowerConfig, Instant, PipelineName, Report, UST10LX_BEAMS};
use row_hal::{Navigator, NavigatorConfig};
use row_linux::record::tap::{record_tick, RecordingGyro, RecordingLidar, RecordingOdometry};
use row_linux::record::{GroundTruth, Recorder, RecorderOptions, RowEstimateMsg, RunInfo};
use row_sim::field::stream;
use row_sim::imu::GYRO_PERIOD_US;
use row_sim::odometry::ODOMETRY_PERIOD_US;
use row_sim::run::PHYSICS_STEP_US;
use row_sim::scoring::Truth;
use row_sim::{Field, Robot, RobotParams, SimGyro, SimLidar, SimOdometry};

/// What the simulated run produced, beside the recording.
pub struct SimRun {
    /// Every report of the follower, in order.
    pub reports: Vec<Report>,
    /// Simulated seconds.
    pub seconds: f64,
}

/// Runs `length` metres of lane-a with `pipeline`, recording into `out`.
pub fn record_sim_run<W: Write + Seek>(
    out: W,
    options: RecorderOptions,
    pipeline: PipelineName,
    length: f32,
    seed: u64,
) -> (SimRun, W) {
    let mut spec = row_sim::suite::lane_a();
    spec.length = length;
    let field = Field::generate(&spec, seed);
    let mut config = FollowerConfig::for_lane_width(spec.lane_width);
    config.speed = spec.robot.speed;
    let follower = Follower::<UST10LX_BEAMS>::for_pipeline(pipeline, &config).unwrap();
    let info = RunInfo::new(pipeline.as_str(), &config, "test: lane-a");
    let recorder = Rc::new(RefCell::new(Recorder::new(out, options, &info).unwrap()));

    let layout = &field.layout;
    let start = layout.centre(0.0);
    let (cx, cy) = Robot::centre_for_lidar(start.x, start.y, start.theta);
    let (mut robot, drive) = Robot::new(RobotParams::default(), cx, cy, start.theta);
    let rate = spec.lidar.rate;
    let lidar = SimLidar::new(
        &spec.lidar,
        rate,
        spec.ground_hits_prob,
        stream(seed, &spec.name, 3),
    );
    let gyro = SimGyro::new(0.002, 0.01, stream(seed, &spec.name, 4));
    let mut nav = Navigator::new(
        follower,
        RecordingLidar::new(lidar, recorder.clone()),
        RecordingGyro::new(gyro, recorder.clone()),
        RecordingOdometry::new(SimOdometry::default(), recorder.clone()),
        drive,
        NavigatorConfig::for_scan_rate(rate),
    );
    let scan_period = nav.lidar_mut().inner.period_us();
    let mut rng = stream(seed, &spec.name, 2);
    let dt = PHYSICS_STEP_US as f32 * 1e-6;
    let (mut t_us, mut next_gyro, mut next_odo, mut next_scan) = (0u64, 0u64, 0u64, 0u64);
    let mut lidar_s = 0.0f32;
    let mut scan_truth = None;
    let mut reports = Vec::new();
    let limit_us = ((4.0 * length / spec.robot.speed + 10.0) * 1e6) as u64;
    while t_us < limit_us && lidar_s < length {
        t_us += PHYSICS_STEP_US;
        let now = Instant::from_micros(t_us);
        let (wl, wr) = robot.step(dt, &mut rng);
        nav.odometry_mut().inner.advance(wl, wr);
        if t_us >= next_gyro {
            nav.gyro_mut().inner.measure(now, robot.yaw_rate());
            next_gyro = t_us + GYRO_PERIOD_US;
        }
        if t_us >= next_odo {
            nav.odometry_mut().inner.measure(now);
            next_odo = t_us + ODOMETRY_PERIOD_US;
        }
        let pose = robot.lidar_pose();
        let truth = Truth::at(layout, pose, lidar_s);
        lidar_s = truth.s;
        if t_us >= next_scan {
            nav.lidar_mut().inner.capture(field.scan_scene(), pose, now);
            scan_truth = Some((truth, pose));
            next_scan = t_us + scan_period;
        }
        let tick = nav.poll(now);
        record_tick(&recorder, now, &tick);
        if let (Some(step), Some((truth, pose))) = (&tick.step, scan_truth) {
            let state = row_core::RowState {
                d_left: truth.d_left,
                d_right: truth.d_right,
                heading: truth.heading,
            };
            let gt = GroundTruth {
                state,
                x: pose.x,
                y: pose.y,
                yaw: pose.yaw,
            };
            recorder
                .borrow_mut()
                .truth(now, step.report.stamp, &gt)
                .unwrap();
            reports.push(step.report);
        }
    }
    drop(nav);
    let recorder = Rc::try_unwrap(recorder)
        .ok()
        .expect("the taps are dropped")
        .into_inner();
    let (_, out) = recorder.finish_into_inner().unwrap();
    (
        SimRun {
            reports,
            seconds: t_us as f64 * 1e-6,
        },
        out,
    )
}

/// The recorded `/row_estimate` messages of an MCAP file, in order.
pub fn recorded_estimates(bytes: &[u8]) -> Vec<RowEstimateMsg> {
    use row_linux::record::ros_msgs::RosMessage;
    mcap::MessageStream::new(bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == "/row_estimate")
        .map(|m| RowEstimateMsg::decode(&m.data).unwrap())
        .collect()
}
