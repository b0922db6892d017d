//! The gyro of the IMU (a BNO055 on the TerraSentia): yaw rate at 100 Hz with
//! a constant bias and white noise.

use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use row_core::Instant;
use row_hal::{ErrorType, Gyro, Sample};

/// Sample period of the gyro, microseconds (100 Hz).
pub const GYRO_PERIOD_US: u64 = 10_000;

/// The simulated gyro: the loop calls [`measure`](SimGyro::measure) every
/// [`GYRO_PERIOD_US`]; the navigator takes the sample through [`Gyro`].
#[derive(Clone, Debug)]
pub struct SimGyro {
    bias: f32,
    noise: Normal<f32>,
    pending: Option<Sample>,
    rng: ChaCha8Rng,
}

impl SimGyro {
    /// A gyro with `bias` (rad/s) and white noise of `noise_sd` (rad/s).
    pub fn new(bias: f32, noise_sd: f32, rng: ChaCha8Rng) -> Self {
        SimGyro {
            bias,
            noise: Normal::new(0.0, noise_sd.max(0.0))
                .unwrap_or(Normal::new(0.0, 0.0).expect("zero sd")),
            pending: None,
            rng,
        }
    }

    /// The bias, rad/s.
    pub fn bias(&self) -> f32 {
        self.bias
    }

    /// Measures the true yaw rate (rad/s, positive left) at `now`; returns
    /// the sample the navigator will read.
    pub fn measure(&mut self, now: Instant, true_rate: f32) -> Sample {
        let value = true_rate + self.bias + self.noise.sample(&mut self.rng);
        let sample = Sample { stamp: now, value };
        self.pending = Some(sample);
        sample
    }

    /// Drops a sample not yet taken.
    pub fn clear(&mut self) {
        self.pending = None;
    }
}

impl ErrorType for SimGyro {
    type Error = core::convert::Infallible;
}

impl Gyro for SimGyro {
    fn poll_yaw_rate(&mut self) -> Result<Option<Sample>, Self::Error> {
        Ok(self.pending.take())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn bias_and_noise() {
        let mut g = SimGyro::new(0.01, 0.005, ChaCha8Rng::seed_from_u64(1));
        let mut sum = 0.0;
        for k in 0..1000 {
            g.measure(Instant::from_millis(10 * k), 0.5);
            let s = g.poll_yaw_rate().unwrap().unwrap();
            assert_eq!(s.stamp, Instant::from_millis(10 * k));
            sum += s.value;
        }
        assert!((sum / 1000.0 - 0.51).abs() < 0.001);
        assert!(g.poll_yaw_rate().unwrap().is_none());
    }
}
