//! Time stamps. Time is always an argument: nothing in row-core reads a clock.

/// A monotonic time stamp in microseconds since an arbitrary epoch (the device's
/// boot, the start of a simulation or a recording).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Instant(u64);

impl Instant {
    /// The epoch.
    pub const ZERO: Instant = Instant(0);

    /// A time stamp `micros` microseconds after the epoch.
    pub const fn from_micros(micros: u64) -> Self {
        Instant(micros)
    }

    /// A time stamp `millis` milliseconds after the epoch (saturating).
    pub const fn from_millis(millis: u64) -> Self {
        Instant(millis.saturating_mul(1000))
    }

    /// Microseconds since the epoch.
    pub const fn as_micros(self) -> u64 {
        self.0
    }

    /// Microseconds from `earlier` to `self`, or `None` if `earlier` is later.
    pub const fn micros_since(self, earlier: Instant) -> Option<u64> {
        self.0.checked_sub(earlier.0)
    }

    /// Seconds from `earlier` to `self`, or `None` if `earlier` is later.
    pub fn seconds_since(self, earlier: Instant) -> Option<f32> {
        self.micros_since(earlier).map(|us| us as f32 * 1e-6)
    }

    /// This time stamp plus `micros` microseconds (saturating).
    pub const fn plus_micros(self, micros: u64) -> Instant {
        Instant(self.0.saturating_add(micros))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn differences() {
        let a = Instant::from_millis(10);
        let b = Instant::from_micros(12_500);
        assert_eq!(b.micros_since(a), Some(2_500));
        assert_eq!(a.micros_since(b), None);
        assert!((b.seconds_since(a).unwrap_or(0.0) - 0.0025).abs() < 1e-9);
        assert_eq!(Instant::from_millis(u64::MAX).as_micros(), u64::MAX);
        assert_eq!(a.plus_micros(500).as_micros(), 10_500);
    }
}
