//! The Hokuyo UST-10LX model: 1081 beams over 270° in 0.25° steps, a
//! configurable rate (40 Hz by default), usable range 0.02–`max_range` (10 m),
//! Gaussian range noise, dropouts (NaN) and no return beyond range. It also
//! puts the ground into the scan plane when the robot pitches on rough ground.

use rand::{Rng, RngCore};
use rand_chacha::ChaCha8Rng;
use rand_distr::Normal;
use row_core::{BeamGeometry, Instant, Scan, SensorStamp, UST10LX_BEAMS};
use row_hal::{ErrorType, Lidar};

use crate::field_file::LidarSpec;
use crate::range_noise::RangeNoise;
use crate::raycast::{Fan, Scene};

/// Shortest range the UST-10LX measures, metres.
pub const MIN_RANGE: f32 = 0.02;

/// Time between scans at `rate_hz`, microseconds.
pub fn period_us(rate_hz: f32) -> u64 {
    (1e6 / f64::from(rate_hz)).round() as u64
}

/// A LiDAR pose in the world: position of the optical centre, metres, and the
/// direction of beam 540, radians.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorPose {
    /// World x, metres.
    pub x: f32,
    /// World y, metres.
    pub y: f32,
    /// Heading, radians.
    pub yaw: f32,
}

/// The simulated UST-10LX. The simulation loop [`capture`](SimLidar::capture)s
/// a scan at the sensor's rate; the navigator then takes it through
/// [`Lidar::poll_scan`].
#[derive(Clone, Debug)]
pub struct SimLidar {
    rate_hz: f32,
    max_range: f32,
    noise: Option<RangeNoise>,
    dropout: f32,
    /// `dropout` as a bound on the top 24 bits of a 32-bit draw: the uniform
    /// `k / 2^24` those bits make is below `dropout` exactly when `k` is
    /// below this.
    dropout_below: u32,
    ground_hits_prob: f32,
    angle_min: f32,
    increment: f32,
    cos: Vec<f32>,
    sin: Vec<f32>,
    /// Per-scan scratch: beam directions in the world and their distances.
    dx: Vec<f32>,
    dy: Vec<f32>,
    hits: Vec<f32>,
    scan: Scan<UST10LX_BEAMS>,
    ready: bool,
    rng: ChaCha8Rng,
    ground_hits: u64,
}

impl SimLidar {
    /// A LiDAR as `spec` describes it, scanning at `rate_hz`, with the
    /// field's chance of ground hits per scan.
    pub fn new(spec: &LidarSpec, rate_hz: f32, ground_hits_prob: f32, rng: ChaCha8Rng) -> Self {
        let g = BeamGeometry::UST10LX;
        let (cos, sin) = (0..UST10LX_BEAMS)
            .map(|i| {
                let a = g.angle(i);
                (a.cos(), a.sin())
            })
            .unzip();
        SimLidar {
            rate_hz,
            max_range: spec.max_range,
            noise: (spec.range_noise > 0.0)
                .then(|| Normal::new(0.0, spec.range_noise).ok())
                .flatten()
                .map(RangeNoise::new),
            dropout: spec.dropout,
            // Exact: scaling by a power of two, then an integer of at most
            // 2^24 + 1 (NaN gives 0: no dropouts, as the comparison would).
            dropout_below: (spec.dropout * 16_777_216.0).ceil().min(16_777_217.0) as u32,
            ground_hits_prob,
            angle_min: g.angle_min,
            increment: g.angle_increment,
            cos,
            sin,
            dx: vec![0.0; UST10LX_BEAMS],
            dy: vec![0.0; UST10LX_BEAMS],
            hits: vec![f32::INFINITY; UST10LX_BEAMS],
            scan: Scan::empty(g),
            ready: false,
            rng,
            ground_hits: 0,
        }
    }

    /// Scan rate, Hz.
    pub fn rate_hz(&self) -> f32 {
        self.rate_hz
    }

    /// Time between scans, microseconds.
    pub fn period_us(&self) -> u64 {
        period_us(self.rate_hz)
    }

    /// Scans with the ground in view so far.
    pub fn ground_hits(&self) -> u64 {
        self.ground_hits
    }

    /// The last scan captured.
    pub fn last_scan(&self) -> &Scan<UST10LX_BEAMS> {
        &self.scan
    }

    /// Forgets a scan not yet taken (after an intervention).
    pub fn clear(&mut self) {
        self.ready = false;
    }

    /// Scans `scene` from `pose` and holds the scan, stamped `stamp`, until
    /// polled.
    pub fn capture(&mut self, scene: &Scene, pose: SensorPose, stamp: Instant) {
        let (cy, sy) = (pose.yaw.cos(), pose.yaw.sin());
        // Pitching on rough ground: the scan plane meets the ground along a line
        // `x = r0 + k·y` ahead (robot frame), k from the roll.
        let ground =
            if self.ground_hits_prob > 0.0 && self.rng.random::<f32>() < self.ground_hits_prob {
                self.ground_hits += 1;
                Some((
                    self.rng.random_range(0.5..3.0f32),
                    self.rng.random_range(-0.35..0.35f32),
                ))
            } else {
                None
            };
        let max = self.max_range;
        // Zipped rather than indexed: no bounds checks, so the loop vectorises.
        let units = self.cos.iter().zip(&self.sin);
        for ((dx, dy), (&cb, &sb)) in self.dx.iter_mut().zip(self.dy.iter_mut()).zip(units) {
            *dx = cb * cy - sb * sy;
            *dy = cb * sy + sb * cy;
        }
        let fan = Fan {
            ox: pose.x,
            oy: pose.y,
            yaw: pose.yaw,
            angle_min: self.angle_min,
            increment: self.increment,
            dx: &self.dx,
            dy: &self.dy,
        };
        scene.cast_fan(&fan, max, &mut self.hits);
        let ranges = self.scan.raw_mut();
        let beams = self.hits.iter().zip(self.cos.iter().zip(&self.sin));
        // The draws, in beam order: a ground hit's jitter, then for a beam
        // that returns its dropout and its range noise.
        let (rng, noise, max) = (&mut self.rng, self.noise.as_ref(), max);
        let dropout = (self.dropout > 0.0).then_some(self.dropout_below);
        let reading = |t: f32, rng: &mut ChaCha8Rng| {
            if dropout.is_some_and(|below| (rng.next_u32() >> 8) < below) {
                return f32::NAN;
            }
            let noisy = t + noise.map_or(0.0, |n| n.sample(rng));
            if noisy >= MIN_RANGE && noisy <= max {
                noisy
            } else {
                f32::NAN
            }
        };
        match ground {
            None => {
                for (r, &t) in ranges.iter_mut().zip(&self.hits) {
                    *r = if t <= max { reading(t, rng) } else { f32::NAN };
                }
            }
            Some((r0, k)) => {
                for (r, (&t, (&cb, &sb))) in ranges.iter_mut().zip(beams) {
                    let mut hit = (t <= max).then_some(t);
                    let denom = cb - k * sb;
                    if denom > 0.05 {
                        let t = r0 / denom;
                        if t < hit.unwrap_or(f32::INFINITY) && t <= max {
                            hit = Some(t + rng.random_range(-0.03..0.03f32));
                        }
                    }
                    *r = hit.map_or(f32::NAN, |t| reading(t, rng));
                }
            }
        }
        self.scan.stamp = stamp;
        // The sensor's own 24-bit millisecond counter, as a UST-10LX sends it
        // (the modulo keeps it below 2^24, so the cast is exact).
        self.scan.sensor_stamp = Some(SensorStamp::scip(
            (stamp.as_micros() / 1000 % (1 << 24)) as u32,
        ));
        self.ready = true;
    }
}

impl ErrorType for SimLidar {
    type Error = core::convert::Infallible;
}

impl Lidar<UST10LX_BEAMS> for SimLidar {
    fn poll_scan(&mut self, scan: &mut Scan<UST10LX_BEAMS>) -> Result<bool, Self::Error> {
        if !self.ready {
            return Ok(false);
        }
        self.ready = false;
        scan.clone_from(&self.scan);
        Ok(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Segment;
    use rand::SeedableRng;

    /// The sensor at the origin, beam 540 along +x.
    const AT_ORIGIN: SensorPose = SensorPose {
        x: 0.0,
        y: 0.0,
        yaw: 0.0,
    };

    /// A 10 m wall across the x axis at `x`, metres (0.2 m grid cells).
    fn wall_ahead(x: f32) -> Scene {
        Scene::new(
            vec![],
            vec![Segment {
                ax: x,
                ay: -5.0,
                bx: x,
                by: 5.0,
            }],
            0.2,
        )
    }

    #[test]
    fn a_wall_ahead_reads_its_distance() {
        let wall = wall_ahead(2.0);
        let spec = LidarSpec {
            range_noise: 0.0,
            dropout: 0.0,
            ..Default::default()
        };
        let mut lidar = SimLidar::new(&spec, 40.0, 0.0, ChaCha8Rng::seed_from_u64(1));
        assert_eq!(lidar.period_us(), 25_000);
        let mut scan = Scan::default();
        assert!(!lidar.poll_scan(&mut scan).unwrap());
        lidar.capture(&wall, AT_ORIGIN, Instant::from_millis(5));
        assert!(lidar.poll_scan(&mut scan).unwrap());
        assert!(
            !lidar.poll_scan(&mut scan).unwrap(),
            "a scan is delivered once"
        );
        assert_eq!(scan.stamp, Instant::from_millis(5));
        assert!((scan.range(540).unwrap() - 2.0).abs() < 1e-4);
        // Beam 720 is 45° left: 2 / cos 45°.
        assert!((scan.range(720).unwrap() - 2.0 * 2f32.sqrt()).abs() < 1e-3);
        // Sideways and backwards: nothing within 10 m.
        assert!(scan.range(900).is_none() && scan.range(0).is_none());
        // Beyond max range: no return.
        let near = LidarSpec {
            max_range: 1.5,
            ..spec
        };
        let mut lidar = SimLidar::new(&near, 40.0, 0.0, ChaCha8Rng::seed_from_u64(1));
        lidar.capture(&wall, AT_ORIGIN, Instant::ZERO);
        assert!(lidar.last_scan().range(540).is_none());
    }

    #[test]
    fn dropout_bound_matches_the_uniform_draw() {
        for dropout in [1e-7f32, 0.001, 0.01, 0.1, 1.0 / 3.0, 0.999_999_9, 1.0, 1.5] {
            let spec = LidarSpec {
                dropout,
                ..Default::default()
            };
            let lidar = SimLidar::new(&spec, 40.0, 0.0, ChaCha8Rng::seed_from_u64(1));
            let below = lidar.dropout_below;
            let ks = [
                0,
                1,
                below.saturating_sub(1),
                below,
                below + 1,
                (1 << 24) - 1,
            ];
            for k in ks.into_iter().filter(|&k| k < 1 << 24) {
                // How rand makes an f32 uniform from the top 24 bits.
                let u = k as f32 * (1.0 / 16_777_216.0);
                assert_eq!(u < dropout, k < below, "dropout {dropout}, k {k}");
            }
        }
    }

    #[test]
    fn noise_dropouts_and_ground_hits() {
        let wall = wall_ahead(5.0);
        let spec = LidarSpec {
            dropout: 0.1,
            ..Default::default()
        };
        let mut lidar = SimLidar::new(&spec, 40.0, 1.0, ChaCha8Rng::seed_from_u64(2));
        lidar.capture(&wall, AT_ORIGIN, Instant::ZERO);
        let s = lidar.last_scan();
        let forward = 360..720;
        let dropped = forward.clone().filter(|&i| s.raw()[i].is_nan()).count();
        assert!((15..70).contains(&dropped), "{dropped}");
        // The ground is hit closer than the wall (r0 < 3 m).
        let short = forward
            .filter(|&i| s.range(i).is_some_and(|r| r < 4.0))
            .count();
        assert!(short > 100, "{short}");
        assert_eq!(lidar.ground_hits(), 1);
    }
}
