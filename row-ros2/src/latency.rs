//! Latency percentiles in bounded memory and time: a histogram of 10 µs
//! bins up to 50 ms (one more bin for anything longer), so that the node's
//! control thread neither keeps every value nor sorts them.

/// Bin width, µs.
pub const BIN_US: u64 = 10;

/// Bins below the overflow bin (50 ms in all).
pub const BINS: usize = 5_000;

/// Counts of latencies by 10 µs bin.
#[derive(Clone, Debug)]
pub struct Histogram {
    counts: Vec<u32>,
    total: u64,
}

impl Default for Histogram {
    fn default() -> Self {
        Histogram {
            counts: vec![0; BINS + 1],
            total: 0,
        }
    }
}

impl Histogram {
    /// Counts one latency of `us` microseconds.
    pub fn record(&mut self, us: u64) {
        let bin = usize::try_from(us / BIN_US).map_or(BINS, |b| b.min(BINS));
        if let Some(c) = self.counts.get_mut(bin) {
            *c = c.saturating_add(1);
            self.total += 1;
        }
    }

    /// How many latencies were counted.
    pub fn len(&self) -> u64 {
        self.total
    }

    /// True when nothing was counted.
    pub fn is_empty(&self) -> bool {
        self.total == 0
    }

    /// The `q` quantile (0..1), ms: the upper edge of the bin that holds
    /// it (so at most 10 µs above the true value; 50 ms and more read as
    /// infinity). `None` when empty.
    pub fn quantile_ms(&self, q: f64) -> Option<f64> {
        if self.total == 0 {
            return None;
        }
        // The rank of the quantile, 1-based, at least the first value.
        let rank = ((q.clamp(0.0, 1.0) * self.total as f64).ceil() as u64).max(1);
        let mut seen = 0u64;
        for (i, c) in self.counts.iter().enumerate() {
            seen += u64::from(*c);
            if seen >= rank {
                return Some(if i >= BINS {
                    f64::INFINITY
                } else {
                    ((i as u64 + 1) * BIN_US) as f64 * 1e-3
                });
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn percentiles_of_known_values() {
        let mut h = Histogram::default();
        assert_eq!(h.quantile_ms(0.5), None);
        for us in 1..=1000u64 {
            h.record(us);
        }
        assert_eq!(h.len(), 1000);
        assert!((h.quantile_ms(0.5).unwrap() - 0.5).abs() < 0.011);
        assert!((h.quantile_ms(0.99).unwrap() - 0.99).abs() < 0.011);
        h.record(10_000_000);
        assert_eq!(h.quantile_ms(1.0), Some(f64::INFINITY));
    }

    proptest! {
        #[test]
        fn a_quantile_is_within_a_bin_above_the_sorted_value(
            v in proptest::collection::vec(0u64..60_000, 1..300),
            q in 0.0f64..1.0,
        ) {
            let mut h = Histogram::default();
            for &us in &v {
                h.record(us);
            }
            let mut s = v.clone();
            s.sort_unstable();
            let rank = ((q * s.len() as f64).ceil() as usize).max(1);
            let exact = s[rank - 1];
            let got = h.quantile_ms(q).unwrap();
            if exact >= BINS as u64 * BIN_US {
                prop_assert!(got.is_infinite());
            } else {
                let exact_ms = exact as f64 * 1e-3;
                prop_assert!(got > exact_ms && got <= exact_ms + BIN_US as f64 * 1e-3 + 1e-9,
                    "{got} vs {exact_ms}");
            }
        }
    }
}
