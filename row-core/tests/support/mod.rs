//! Synthetic two-row scans for the property tests: stalks (circles) and leaves
//! (segments) ray-cast analytically, with range noise and dropouts.

#![allow(dead_code)]

use std::ops::Range;

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRng, TestRunner};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use row_core::{BeamGeometry, Instant, RowMeasurement, Scan, SideFit};

/// A runner of `cases` cases from a fixed generator (the same cases every
/// run), saving no failures to disk.
pub fn deterministic_runner(cases: u32) -> TestRunner {
    let config = Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    };
    let rng = TestRng::deterministic_rng(config.rng_algorithm);
    TestRunner::new_with_rng(config, rng)
}

/// A straight lane seen from a robot at a lateral offset and heading.
#[derive(Clone, Copy, Debug)]
pub struct Lane {
    /// Row spacing, m.
    pub width: f32,
    /// Robot's lateral position from the lane centre, m, left positive.
    pub offset: f32,
    /// Robot heading relative to the rows, rad, nose toward the left positive.
    pub heading: f32,
    /// Leaves crossing the scan plane.
    pub leaves: usize,
}

impl Lane {
    pub fn d_left(&self) -> f32 {
        0.5 * self.width - self.offset
    }
    pub fn d_right(&self) -> f32 {
        0.5 * self.width + self.offset
    }
}

/// Obstacles of one generated lane, in the world frame (rows along +x, robot at
/// the origin of x).
pub struct World {
    circles: Vec<(f64, f64, f64)>,
    segments: Vec<((f64, f64), (f64, f64))>,
}

impl World {
    pub fn generate(lane: &Lane, seed: u64) -> World {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut circles = Vec::new();
        for side in [1.0f64, -1.0] {
            let y_row = side * 0.5 * lane.width as f64;
            let mut x = -1.0 + rng.random_range(0.0..0.1);
            while x < 4.0 {
                let radius = 0.5 * rng.random_range(0.018..0.030);
                let jitter = rng.random_range(-0.01..0.01);
                circles.push((x, y_row + jitter, radius));
                x += rng.random_range(0.07..0.13);
            }
        }
        let mut segments = Vec::new();
        for _ in 0..lane.leaves {
            let (cx, cy, _) = circles[rng.random_range(0..circles.len())];
            let len = rng.random_range(0.10..0.30);
            // Leaves grow into the lane from their stalk.
            let inward = if cy > 0.0 { -1.0 } else { 1.0 };
            let angle: f64 = rng.random_range(-1.2..1.2);
            let end = (cx + len * angle.sin(), cy + inward * len * angle.cos());
            segments.push(((cx, cy), end));
        }
        World { circles, segments }
    }

    /// Distance along a ray from `(ox, oy)` in direction `(dx, dy)` (unit) to the
    /// nearest obstacle.
    fn cast(&self, ox: f64, oy: f64, dx: f64, dy: f64) -> Option<f64> {
        let mut best = f64::INFINITY;
        for &(cx, cy, r) in &self.circles {
            let (fx, fy) = (ox - cx, oy - cy);
            let b = fx * dx + fy * dy;
            let c = fx * fx + fy * fy - r * r;
            let disc = b * b - c;
            if disc >= 0.0 {
                let t = -b - disc.sqrt();
                if t > 0.0 && t < best {
                    best = t;
                }
            }
        }
        for &((ax, ay), (bx, by)) in &self.segments {
            let (ex, ey) = (bx - ax, by - ay);
            let denom = dx * ey - dy * ex;
            if denom.abs() < 1e-12 {
                continue;
            }
            let (wx, wy) = (ax - ox, ay - oy);
            let t = (wx * ey - wy * ex) / denom;
            let u = (wx * dy - wy * dx) / denom;
            if t > 0.0 && (0.0..=1.0).contains(&u) && t < best {
                best = t;
            }
        }
        best.is_finite().then_some(best)
    }

    /// One UST-10LX scan from a robot at lateral `offset` and `heading`, with
    /// 13 mm range noise and 1 % dropouts drawn from `seed`.
    pub fn scan(&self, lane: &Lane, seed: u64, stamp: Instant) -> Scan {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
        let noise = Normal::new(0.0, 0.013).unwrap();
        let g = BeamGeometry::UST10LX;
        let mut scan = Scan::empty(g);
        for (i, r) in scan.raw_mut().iter_mut().enumerate() {
            let a = lane.heading as f64 + g.angle(i) as f64;
            let hit = self.cast(0.0, lane.offset as f64, a.cos(), a.sin());
            *r = match hit {
                Some(d) if d < 10.0 && !rng.random_bool(0.01) => {
                    (d + noise.sample(&mut rng)) as f32
                }
                _ => f32::NAN,
            };
        }
        scan.stamp = stamp;
        scan
    }
}

/// Hostile inputs for the follower properties: any `f32` with the
/// non-finite and huge values weighted up, and random scan / motion events.
pub mod hostile {
    use proptest::prelude::*;
    use proptest::test_runner::TestCaseError;
    use row_core::{BeamGeometry, Follower, Instant, Scan, Step};

    /// Mostly plausible ranges (0–5 m), often NaN, ±∞, huge or any bits.
    pub fn any_f32() -> impl Strategy<Value = f32> {
        prop_oneof![
            4 => 0.0f32..5.0,
            1 => any::<f32>(),
            1 => Just(f32::NAN),
            1 => Just(f32::INFINITY),
            1 => Just(f32::NEG_INFINITY),
            1 => -1e30f32..1e30,
        ]
    }

    /// One input to a follower, with the time since the last one.
    #[derive(Clone, Debug)]
    pub enum Event {
        /// A scan of 1081 ranges, metres.
        Scan { ranges: Vec<f32>, dt_us: u64 },
        /// A wheel speed, m/s.
        Speed { v: f32, dt_us: u64 },
        /// A yaw rate, rad/s.
        YawRate { w: f32, dt_us: u64 },
    }

    /// Any [`Event`].
    pub fn event() -> impl Strategy<Value = Event> {
        prop_oneof![
            (proptest::collection::vec(any_f32(), 1081), 0u64..200_000)
                .prop_map(|(ranges, dt_us)| Event::Scan { ranges, dt_us }),
            (any_f32(), 0u64..50_000).prop_map(|(v, dt_us)| Event::Speed { v, dt_us }),
            (any_f32(), 0u64..50_000).prop_map(|(w, dt_us)| Event::YawRate { w, dt_us }),
        ]
    }

    /// Feeds `events` to `follower` in order, the clock advanced by each
    /// event's `dt_us`. A scan may be refused only when it comes at the same
    /// time as the event before it; `on_step` checks every step a scan
    /// gives. A motion sample is accepted exactly when it is finite.
    pub fn feed(
        follower: &mut Follower,
        events: Vec<Event>,
        mut on_step: impl FnMut(&Step) -> Result<(), TestCaseError>,
    ) -> Result<(), TestCaseError> {
        let mut now = Instant::ZERO;
        for e in events {
            match e {
                Event::Scan { ranges, dt_us } => {
                    now = now.plus_micros(dt_us);
                    let mut scan: Scan = Scan::empty(BeamGeometry::UST10LX);
                    scan.fill_from(&ranges, now).unwrap();
                    if let Ok(step) = follower.on_scan(&scan) {
                        on_step(&step)?;
                    } else {
                        prop_assert_eq!(dt_us, 0, "only a scan at the same time is refused");
                    }
                }
                Event::Speed { v, dt_us } => {
                    now = now.plus_micros(dt_us);
                    prop_assert_eq!(follower.on_speed(now, v).is_ok(), v.is_finite());
                }
                Event::YawRate { w, dt_us } => {
                    now = now.plus_micros(dt_us);
                    prop_assert_eq!(follower.on_yaw_rate(now, w).is_ok(), w.is_finite());
                }
            }
        }
        Ok(())
    }
}

/// A measurement of both rows and the heading, all valid, without fit
/// details: `z` is (d_left m, d_right m, heading rad).
pub fn measurement(z: (f32, f32, f32)) -> RowMeasurement {
    RowMeasurement {
        d_left: z.0,
        d_right: z.1,
        heading: z.2,
        valid_left: true,
        valid_right: true,
        valid_heading: true,
        left: SideFit::NONE,
        right: SideFit::NONE,
    }
}

/// One input to a row-state filter (EKF or lane filter).
#[derive(Clone, Debug)]
pub enum FilterStep {
    /// Predict with speed `v` m/s and yaw rate `w` rad/s over `dt` s.
    Predict { v: f32, w: f32, dt: f32 },
    /// Update with the measurement (d_left m, d_right m, heading rad).
    Update { z: (f32, f32, f32) },
}

/// Predictions with (v, w, dt) drawn from the ranges of `predict` and
/// updates with z drawn from the ranges of `update`, equally often.
pub fn filter_step(
    predict: (Range<f32>, Range<f32>, Range<f32>),
    update: (Range<f32>, Range<f32>, Range<f32>),
) -> impl Strategy<Value = FilterStep> {
    prop_oneof![
        predict.prop_map(|(v, w, dt)| FilterStep::Predict { v, w, dt }),
        update.prop_map(|z| FilterStep::Update { z }),
    ]
}
