//! The rate at which new scans arrive, against the configured one.
//!
//! A LiDAR or link that delivers fewer scans than configured leaves the
//! follower's filter predicting over longer and longer steps, and a link
//! that queues them delivers old data on time. The rate is measured over
//! the last [`RATE_WINDOW`] new scans by their arrival; until that many have
//! arrived since a start or a gap longer than the scan timeout (the stale
//! rule's business) it gives no verdict.

use row_core::Instant;

/// New scans over which the arrival rate is measured: 0.4 s at 40 Hz, long
/// enough that one or two scans lost by the sensor do not count as slow.
pub const RATE_WINDOW: usize = 16;

/// Arrival times of the newest new scans.
#[derive(Clone, Copy, Debug)]
pub struct ScanRate {
    arrivals: [Instant; RATE_WINDOW],
    /// How many of `arrivals` hold a time (at most [`RATE_WINDOW`]).
    len: usize,
    /// Where the next arrival goes.
    next: usize,
}

impl ScanRate {
    /// No arrivals yet.
    pub const fn new() -> Self {
        ScanRate {
            arrivals: [Instant::ZERO; RATE_WINDOW],
            len: 0,
            next: 0,
        }
    }

    /// Forgets every arrival.
    pub fn clear(&mut self) {
        *self = ScanRate::new();
    }

    /// Takes the arrival of a new scan; an arrival more than `gap_us` after
    /// the one before starts the window again.
    pub fn record(&mut self, arrival: Instant, gap_us: u64) {
        if let Some(newest) = self.newest() {
            let within_gap = matches!(arrival.micros_since(newest), Some(d) if d <= gap_us);
            if !within_gap {
                self.clear();
            }
        }
        if let Some(slot) = self.arrivals.get_mut(self.next) {
            *slot = arrival;
        }
        self.next = (self.next + 1) % RATE_WINDOW;
        self.len = (self.len + 1).min(RATE_WINDOW);
    }

    fn newest(&self) -> Option<Instant> {
        if self.len == 0 {
            return None;
        }
        let i = (self.next + RATE_WINDOW - 1) % RATE_WINDOW;
        self.arrivals.get(i).copied()
    }

    /// The arrival rate as a percentage of one scan per `period_us`, once the
    /// window is full (`None` before). Saturates at `u32::MAX`.
    pub fn percent_of(&self, period_us: u64) -> Option<u32> {
        if self.len < RATE_WINDOW {
            return None;
        }
        // Full: the oldest arrival is where the next one goes.
        let oldest = self.arrivals.get(self.next).copied()?;
        let span_us = self.newest()?.micros_since(oldest)?;
        let expected_us = period_us.saturating_mul((RATE_WINDOW - 1) as u64);
        let percent = expected_us.saturating_mul(100) / span_us.max(1);
        Some(u32::try_from(percent).unwrap_or(u32::MAX))
    }
}

impl Default for ScanRate {
    fn default() -> Self {
        ScanRate::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fill(rate: &mut ScanRate, from_us: u64, step_us: u64, n: u64) {
        for k in 0..n {
            rate.record(Instant::from_micros(from_us + k * step_us), 100_000);
        }
    }

    #[test]
    fn no_verdict_until_the_window_is_full() {
        let mut r = ScanRate::new();
        fill(&mut r, 0, 25_000, RATE_WINDOW as u64 - 1);
        assert_eq!(r.percent_of(25_000), None);
        r.record(Instant::from_micros(25_000 * 15), 100_000);
        assert_eq!(r.percent_of(25_000), Some(100));
    }

    #[test]
    fn the_rate_is_measured_against_the_configured_period() {
        for (step, percent) in [(25_000, 100), (50_000, 50), (31_250, 80), (20_000, 125)] {
            let mut r = ScanRate::new();
            fill(&mut r, 1_000_000, step, 40);
            assert_eq!(r.percent_of(25_000), Some(percent), "every {step} µs");
        }
    }

    #[test]
    fn two_lost_scans_in_the_window_stay_above_three_quarters() {
        let mut r = ScanRate::new();
        let mut t = 0;
        for k in 0..40u64 {
            // Scans 30 and 31 were lost by the sensor.
            t += if k == 32 { 75_000 } else { 25_000 };
            r.record(Instant::from_micros(t), 100_000);
        }
        let p = r.percent_of(25_000).unwrap();
        assert!((75..100).contains(&p), "{p}");
    }

    #[test]
    fn a_gap_longer_than_the_timeout_starts_the_window_again() {
        let mut r = ScanRate::new();
        fill(&mut r, 0, 25_000, 40);
        r.record(Instant::from_micros(40 * 25_000 + 500_000), 100_000);
        assert_eq!(r.percent_of(25_000), None);
        // A stamp from before the newest starts again too.
        fill(&mut r, 10_000_000, 25_000, 16);
        r.record(Instant::from_micros(1_000), 100_000);
        assert_eq!(r.percent_of(25_000), None);
    }
}
