//! Unwrapping the sensor's 24-bit millisecond clock.
//!
//! A UST-10LX stamps each scan with a 24-bit ms counter latched at step 0; it
//! wraps after 2^24 ms (about 4.66 h). [`StampUnwrapper`] turns the stream of
//! wrapped stamps into a monotonic 64-bit count by assuming that less than one
//! full wrap passes between two stamps it sees.

/// Period of the sensor clock, ms.
pub const STAMP_PERIOD_MS: u64 = 1 << 24;

/// Turns wrapping 24-bit sensor stamps into a monotonic millisecond count.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StampUnwrapper {
    last_raw: Option<u32>,
    total_ms: u64,
}

impl StampUnwrapper {
    /// An unwrapper that has seen no stamp yet.
    pub const fn new() -> Self {
        StampUnwrapper {
            last_raw: None,
            total_ms: 0,
        }
    }

    /// The unwrapped time of `raw_ms` (its low 24 bits), ms since the first
    /// stamp's raw value was zero. The first stamp maps to itself; each later
    /// one adds its forward distance modulo 2^24 from the previous one, so the
    /// result never decreases.
    pub fn unwrap(&mut self, raw_ms: u32) -> u64 {
        let raw = u64::from(raw_ms) % STAMP_PERIOD_MS;
        match self.last_raw {
            None => self.total_ms = raw,
            Some(last) => {
                let delta = (raw + STAMP_PERIOD_MS - u64::from(last)) % STAMP_PERIOD_MS;
                self.total_ms = self.total_ms.saturating_add(delta);
            }
        }
        // Reduced modulo 2^24 above, so it fits in a u32.
        self.last_raw = u32::try_from(raw).ok();
        self.total_ms
    }

    /// The last unwrapped time, ms (0 before the first stamp).
    pub fn last(&self) -> u64 {
        self.total_ms
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unwraps_across_the_24_bit_boundary() {
        let mut u = StampUnwrapper::new();
        assert_eq!(u.unwrap(16_777_200), 16_777_200);
        assert_eq!(u.unwrap(16_777_215), 16_777_215);
        assert_eq!(u.unwrap(9), 16_777_225);
        assert_eq!(u.unwrap(34), 16_777_250);
        assert_eq!(u.last(), 16_777_250);
    }

    #[test]
    fn repeated_stamp_does_not_advance_and_high_bits_are_ignored() {
        let mut u = StampUnwrapper::new();
        assert_eq!(u.unwrap(100), 100);
        assert_eq!(u.unwrap(100), 100);
        assert_eq!(u.unwrap(0xFF00_0000 | 125), 125);
    }
}
