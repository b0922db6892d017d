//! `run_with` (hooks) and `run_with_lidar` (a substituted LiDAR).

use row_core::{Instant, Scan, UST10LX_BEAMS};
use row_hal::Tick;
use row_sim::field::stream;
use row_sim::{
    run_on, run_with, run_with_lidar, suite, Field, InterventionEvent, LidarLink, PipelineName,
    RunHooks, RunOptions, RunResult, SensorPose, SimLidar, TruthSample,
};

#[derive(Default)]
struct Counts {
    scans: Vec<Instant>,
    yaw_rates: u64,
    speeds: u64,
    ticks: u64,
    steps: u64,
    truths: Vec<(Instant, TruthSample)>,
    events: Vec<InterventionEvent>,
    order_ok: bool,
    last: Instant,
}

impl Counts {
    fn at(&mut self, stamp: Instant) {
        self.order_ok &= stamp >= self.last;
        self.last = stamp;
    }
}

impl RunHooks for Counts {
    fn on_scan(&mut self, stamp: Instant, scan: &Scan<UST10LX_BEAMS>) {
        self.at(stamp);
        assert_eq!(scan.stamp, stamp);
        self.scans.push(stamp);
    }
    fn on_yaw_rate(&mut self, stamp: Instant, rad_s: f32) {
        self.at(stamp);
        assert!(rad_s.is_finite());
        self.yaw_rates += 1;
    }
    fn on_speed(&mut self, stamp: Instant, m_s: f32) {
        self.at(stamp);
        assert!(m_s.is_finite());
        self.speeds += 1;
    }
    fn on_tick(&mut self, stamp: Instant, tick: &Tick) {
        self.at(stamp);
        self.ticks += 1;
        self.steps += u64::from(tick.step.is_some());
    }
    fn on_truth(&mut self, stamp: Instant, truth: &TruthSample) {
        self.at(stamp);
        self.truths.push((stamp, *truth));
    }
    fn on_intervention(&mut self, event: &InterventionEvent) {
        self.events.push(*event);
    }
}

fn json(r: &RunResult) -> String {
    serde_json::to_string(r).unwrap()
}

/// lane-b's first 60 m at 5 Hz with `pl` and seed 0: gaps and two
/// interventions.
fn gappy() -> Field {
    let mut spec = suite::lane_b();
    spec.length = 60.0;
    spec.gaps.retain(|g| g.at + g.length < 59.0);
    spec.lidar.rate = 5.0;
    // A dense canopy, so that `pl` needs interventions (and resets) here.
    spec.leaves_per_plant = 0.5;
    spec.validate().unwrap();
    Field::generate(&spec, SEED)
}

const SEED: u64 = 0;

#[test]
fn hooks_see_every_sample_and_change_nothing() {
    let field = gappy();
    let options = RunOptions {
        record_trace: true,
        ..RunOptions::new(PipelineName::Pl, SEED)
    };
    let plain = run_on(&field, &options).unwrap();
    let mut counts = Counts {
        order_ok: true,
        ..Default::default()
    };
    let hooked = run_with(&field, &options, &mut counts).unwrap();
    assert_eq!(json(&plain), json(&hooked));
    assert!(counts.order_ok, "stamps go backwards");
    // Gyro at 100 Hz, odometry at 50 Hz, scans at 5 Hz, over the run.
    let secs = plain.sim_seconds;
    assert!((counts.yaw_rates as f64 - 100.0 * secs).abs() <= 2.0);
    assert!((counts.speeds as f64 - 50.0 * secs).abs() <= 2.0);
    assert!((counts.scans.len() as f64 - 5.0 * secs).abs() <= 2.0 + plain.events.len() as f64);
    // A truth sample per scan, at the same stamps; a tick per processed scan.
    assert_eq!(counts.truths.len(), counts.scans.len());
    assert!(counts
        .truths
        .iter()
        .zip(&counts.scans)
        .all(|(t, s)| t.0 == *s));
    assert_eq!(counts.steps, plain.scans);
    assert!(counts.ticks >= counts.steps);
    assert_eq!(counts.events, plain.events);
    // The truth follows the lane.
    let (_, last) = counts.truths.last().unwrap();
    assert!(last.s > 50.0 && (last.d_left + last.d_right - 0.76).abs() < 0.2);
}

/// A "substituted" LiDAR that is the simulated one, fed the same way: the
/// run must come out exactly as the plain one.
struct SameModel<'a> {
    field: &'a Field,
    captures: u64,
    clears: u64,
}

impl LidarLink<SimLidar> for SameModel<'_> {
    fn capture(&mut self, lidar: &mut SimLidar, pose: SensorPose, now: Instant) {
        lidar.capture(self.field.scan_scene(), pose, now);
        self.captures += 1;
    }
    fn clear(&mut self, lidar: &mut SimLidar) {
        lidar.clear();
        self.clears += 1;
    }
}

#[test]
fn a_substituted_lidar_fed_like_the_simulated_one_gives_the_same_run() {
    let field = gappy();
    let spec = &field.spec;
    let options = RunOptions {
        record_trace: true,
        ..RunOptions::new(PipelineName::Pl, SEED)
    };
    let plain = run_on(&field, &options).unwrap();
    assert!(!plain.events.is_empty(), "the test wants an intervention");
    let lidar = SimLidar::new(
        &spec.lidar,
        spec.lidar.rate,
        spec.ground_hits_prob,
        stream(options.seed, &spec.name, 3),
    );
    let mut link = SameModel {
        field: &field,
        captures: 0,
        clears: 0,
    };
    let mut counts = Counts {
        order_ok: true,
        ..Default::default()
    };
    let linked = run_with_lidar(&field, &options, &mut counts, lidar, &mut link).unwrap();
    assert_eq!(json(&plain), json(&linked));
    assert_eq!(link.clears, plain.events.len() as u64);
    assert_eq!(link.captures, counts.truths.len() as u64);
    // on_scan sees each scan the navigator took.
    assert_eq!(counts.scans.len() as u64, plain.scans);
}
