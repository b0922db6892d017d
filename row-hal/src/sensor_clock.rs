//! How old a scan's data are: the LiDAR's clock mapped onto the host's.
//!
//! A scan is stamped with the host's clock when it arrives, which says how
//! recent the *delivery* is, not the data: a link that queues scans delivers
//! them on time while what they show falls further and further behind. The
//! sensor's own stamp says when it measured, on its own clock. For every scan,
//! `arrival − sensor time` is the transfer delay plus the (unknown) difference
//! of the two clocks; its smallest value seen is the fastest transfer, so
//! `arrival − sensor time − that minimum` is how much longer than the fastest
//! this scan took: its age beyond the link's own latency.
//!
//! The two clocks run at slightly different rates (crystal tolerance, an NTP
//! slew of the host clock of up to 500 ppm), so the minimum is allowed to
//! creep upwards by a drift allowance per second of host time; a clock that
//! runs the other way needs no allowance, the minimum follows it at once.
//! The allowance is also how fast a delay that stays forever is absorbed:
//! at 1000 ppm, a link that adds 400 ms and keeps adding it reads as 400 ms
//! late at first and as 100 ms late after 300 s. This is the estimator of
//! urg_library's time adjustment and of the ROS Hokuyo drivers, in the form
//! of a running minimum.

use row_core::{Instant, SensorStamp};

/// Default drift allowance, parts per million of host time: above a
/// crystal's tolerance plus the largest NTP slew of the host clock.
pub const DEFAULT_CLOCK_DRIFT_PPM: u32 = 1_000;

/// The sensor-to-host clock offset of one LiDAR, estimated from its scans.
#[derive(Clone, Copy, Debug)]
pub struct SensorClock {
    drift_ppm: u32,
    /// The newest stamp taken.
    last_stamp: Option<SensorStamp>,
    /// Sensor time of `last_stamp` on an unwrapped timeline, microseconds.
    sensor_us: i64,
    /// The smallest `arrival − sensor time` seen, with the drift allowance
    /// added since, microseconds.
    offset_us: Option<i64>,
    /// Host arrival time of the newest stamp taken.
    last_arrival: Instant,
}

impl SensorClock {
    /// A clock whose offset may creep upwards by `drift_ppm` microseconds per
    /// second of host time.
    pub const fn new(drift_ppm: u32) -> Self {
        SensorClock {
            drift_ppm,
            last_stamp: None,
            sensor_us: 0,
            offset_us: None,
            last_arrival: Instant::ZERO,
        }
    }

    /// Forgets the offset and the timeline (a restarted sensor).
    pub fn reset(&mut self) {
        *self = SensorClock::new(self.drift_ppm);
    }

    /// Takes a scan's sensor stamp and its host arrival time, and returns
    /// the age of its data at arrival, microseconds (0 for the fastest
    /// transfer seen so far). A stamp behind the one before starts a new
    /// timeline: its scan is taken as the fastest.
    pub fn observe(&mut self, stamp: SensorStamp, arrival: Instant) -> u64 {
        let advance = self.last_stamp.map(|last| stamp.advance_since(last));
        match advance {
            Some(Some(ms)) => self.sensor_us = self.sensor_us.saturating_add(i64::from(ms) * 1000),
            Some(None) => self.reset(),
            None => {}
        }
        // `as` is exact below 2^63 µs (292,000 years of uptime).
        let sample = (arrival.as_micros() as i64).saturating_sub(self.sensor_us);
        let offset = match self.offset_us {
            None => sample,
            Some(o) => {
                let host_us = arrival.micros_since(self.last_arrival).unwrap_or(0);
                let allowance = host_us.saturating_mul(u64::from(self.drift_ppm)) / 1_000_000;
                let allowance = i64::try_from(allowance).unwrap_or(i64::MAX);
                o.saturating_add(allowance).min(sample)
            }
        };
        self.last_stamp = Some(stamp);
        self.last_arrival = arrival;
        self.offset_us = Some(offset);
        u64::try_from(sample.saturating_sub(offset)).unwrap_or(0)
    }
}

impl Default for SensorClock {
    fn default() -> Self {
        SensorClock::new(DEFAULT_CLOCK_DRIFT_PPM)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Scan `k` of a 40 Hz sensor whose clock reads `skew_ms` behind the
    /// host's, delivered `delay_ms` after it was taken.
    fn scan(clock: &mut SensorClock, k: u64, skew_ms: u64, delay_ms: u64) -> u64 {
        let sensor_ms = 25 * k;
        let stamp = SensorStamp::scip(((sensor_ms) % (1 << 24)) as u32);
        clock.observe(stamp, Instant::from_millis(sensor_ms + skew_ms + delay_ms))
    }

    #[test]
    fn a_steady_link_is_fresh_whatever_the_clocks_offset() {
        for skew in [0, 7, 123_456] {
            let mut c = SensorClock::default();
            for k in 0..400 {
                // Jitter of up to 3 ms on a fixed 5 ms latency.
                let age = scan(&mut c, k, skew, 5 + (k * 7) % 4);
                assert!(age <= 3_000, "skew {skew}, scan {k}: age {age} µs");
            }
        }
    }

    #[test]
    fn a_queue_that_delivers_at_half_the_rate_ages_by_a_period_per_scan() {
        let mut c = SensorClock::default();
        for k in 0..40 {
            assert_eq!(scan(&mut c, k, 50, 2), 0);
        }
        // From scan 40 on, scan k is delivered at 1000 + 50 (k − 40) ms.
        let ages: std::vec::Vec<u64> = (40..48u64)
            .map(|k| {
                let sensor_ms = 25 * k;
                let arrival = 1_000 + 52 + 50 * (k - 40) + 50;
                c.observe(
                    SensorStamp::scip(sensor_ms as u32),
                    Instant::from_millis(arrival),
                )
            })
            .collect();
        for w in ages.windows(2) {
            // 25 ms per scan, less the drift allowance of 50 µs per 50 ms.
            let grew = w[1] as i64 - w[0] as i64;
            assert!((24_900..=25_000).contains(&grew), "{ages:?}");
        }
    }

    #[test]
    fn a_delay_that_starts_is_seen_at_once_and_absorbed_only_at_the_drift_rate() {
        let mut c = SensorClock::new(1_000);
        for k in 0..40 {
            scan(&mut c, k, 0, 1);
        }
        // 400 ms more from scan 40 on, for ten minutes.
        let first = scan(&mut c, 40, 0, 401);
        assert!((399_000..=400_000).contains(&first), "{first}");
        let mut after_60_s = 0;
        let mut after_300_s = 0;
        for k in 41..(40 + 24_000) {
            let age = scan(&mut c, k, 0, 401);
            if k == 40 + 2_400 {
                after_60_s = age;
            }
            if k == 40 + 12_000 {
                after_300_s = age;
            }
        }
        // 1 ms per second of host time.
        assert!((339_000..=341_000).contains(&after_60_s), "{after_60_s}");
        assert!((99_000..=101_000).contains(&after_300_s), "{after_300_s}");
    }

    #[test]
    fn a_sensor_clock_that_runs_fast_or_slow_within_the_allowance_stays_fresh() {
        for ppm in [-800i64, -200, 200, 800] {
            let mut c = SensorClock::new(1_000);
            let mut worst = 0;
            for k in 0..48_000u64 {
                // Twenty minutes of scans; the host clock gains `ppm`.
                let host_us = (25_000 * k) as i64 + (25_000 * k) as i64 * ppm / 1_000_000;
                let stamp = SensorStamp::scip(((25 * k) % (1 << 24)) as u32);
                let age = c.observe(stamp, Instant::from_micros(10_000_000 + host_us as u64));
                worst = worst.max(age);
            }
            assert!(worst <= 1_000, "{ppm} ppm: worst age {worst} µs");
        }
    }

    #[test]
    fn the_24_bit_wrap_continues_the_timeline_and_a_restart_begins_a_new_one() {
        let mut c = SensorClock::default();
        let top = (1u32 << 24) - 50;
        for k in 0..4u32 {
            let stamp = SensorStamp::scip((top + 25 * k) & ((1 << 24) - 1));
            let age = c.observe(stamp, Instant::from_millis(1_000 + 25 * u64::from(k)));
            assert_eq!(age, 0, "across the wrap, scan {k}");
        }
        // The sensor restarts from 0 a second later: a new timeline, fresh.
        assert_eq!(
            c.observe(SensorStamp::scip(0), Instant::from_millis(2_000)),
            0
        );
        assert_eq!(
            c.observe(SensorStamp::scip(25), Instant::from_millis(2_125)),
            99_875,
            "then 100 ms later than the fastest, less 125 µs of drift allowance"
        );
    }

    #[test]
    fn a_forward_jump_of_the_sensor_clock_reads_as_fresh() {
        let mut c = SensorClock::default();
        for k in 0..10 {
            scan(&mut c, k, 0, 3);
        }
        // The stamps jump 10 s ahead: the minimum follows at once.
        let stamp = SensorStamp::scip(25 * 10 + 10_000);
        assert_eq!(c.observe(stamp, Instant::from_millis(253)), 0);
        let stamp = SensorStamp::scip(25 * 11 + 10_000);
        assert_eq!(c.observe(stamp, Instant::from_millis(278)), 0);
    }
}
