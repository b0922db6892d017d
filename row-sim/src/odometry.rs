//! Wheel odometry from the hub motors' hall sensors at 50 Hz: the mean wheel
//! speed of both sides, counted in whole hall ticks over a sliding window, so
//! it is quantised, and measured at the wheel, so it includes wheel slip (the
//! ground speed is lower).

use row_core::Instant;
use row_hal::{ErrorType, Sample, WheelOdometry};

/// Sample period of the odometry, microseconds (50 Hz).
pub const ODOMETRY_PERIOD_US: u64 = 20_000;
/// Wheel travel per hall tick, metres (90 ticks per 0.6 m wheel turn).
pub const TICK_M: f32 = 0.6 / 90.0;
/// Samples in the sliding window the speed is counted over (100 ms).
const WINDOW: usize = 5;

/// The simulated wheel encoders.
#[derive(Clone, Debug)]
pub struct SimOdometry {
    travelled: [f64; 2],
    history: [[i64; 2]; WINDOW + 1],
    filled: usize,
    pending: Option<Sample>,
}

impl Default for SimOdometry {
    fn default() -> Self {
        SimOdometry {
            travelled: [0.0; 2],
            history: [[0; 2]; WINDOW + 1],
            filled: 0,
            pending: None,
        }
    }
}

impl SimOdometry {
    /// Adds wheel travel (left, right, metres) since the last call; the loop
    /// calls this every physics step.
    pub fn advance(&mut self, left: f32, right: f32) {
        self.travelled[0] += f64::from(left);
        self.travelled[1] += f64::from(right);
    }

    /// Produces a sample at `now` (every [`ODOMETRY_PERIOD_US`]) and returns
    /// it.
    pub fn measure(&mut self, now: Instant) -> Sample {
        let ticks = [
            (self.travelled[0] / f64::from(TICK_M)).floor() as i64,
            (self.travelled[1] / f64::from(TICK_M)).floor() as i64,
        ];
        self.history.rotate_left(1);
        self.history[WINDOW] = ticks;
        self.filled = (self.filled + 1).min(WINDOW + 1);
        let span = self.filled.saturating_sub(1);
        let value = if span == 0 {
            0.0
        } else {
            let old = self.history[WINDOW - span];
            let counted = (ticks[0] - old[0] + ticks[1] - old[1]) as f32 * 0.5;
            counted * TICK_M / (span as f32 * ODOMETRY_PERIOD_US as f32 * 1e-6)
        };
        let sample = Sample { stamp: now, value };
        self.pending = Some(sample);
        sample
    }

    /// Restarts the window (after an intervention, the robot was carried).
    pub fn clear(&mut self) {
        self.filled = 0;
        self.pending = None;
    }
}

impl ErrorType for SimOdometry {
    type Error = core::convert::Infallible;
}

impl WheelOdometry for SimOdometry {
    fn poll_speed(&mut self) -> Result<Option<Sample>, Self::Error> {
        Ok(self.pending.take())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantised_but_unbiased() {
        let mut o = SimOdometry::default();
        let mut values = Vec::new();
        for k in 1..=200u64 {
            for _ in 0..4 {
                o.advance(0.7 * 0.005, 0.7 * 0.005);
            }
            o.measure(Instant::from_millis(20 * k));
            values.push(o.poll_speed().unwrap().unwrap().value);
        }
        let tail = &values[10..];
        let mean = tail.iter().sum::<f32>() / tail.len() as f32;
        assert!((mean - 0.7).abs() < 0.01, "{mean}");
        // Quantised: multiples of half a tick per window.
        let q = TICK_M * 0.5 / 0.1;
        assert!(tail
            .iter()
            .all(|v| ((v / q) - (v / q).round()).abs() < 1e-3));
    }
}
