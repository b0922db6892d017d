//! The clock that stamps every device sample.
//!
//! row-core and row-hal never read a clock: the caller passes `now` to
//! [`Navigator::poll`](row_hal::Navigator::poll) and every sample must be
//! stamped in that same clock. [`MonotonicClock`] is Linux `CLOCK_MONOTONIC`
//! in microseconds, the clock the kernel also uses for GPIO edge-event time
//! stamps, so encoder ticks and gyro reads share one time base. Tests use
//! [`ManualClock`].

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use row_core::Instant;

/// A source of monotonic time stamps.
pub trait Clock {
    /// The current time, microseconds since the clock's epoch.
    fn now(&self) -> Instant;
}

impl<C: Clock + ?Sized> Clock for &C {
    fn now(&self) -> Instant {
        C::now(self)
    }
}

/// Linux `CLOCK_MONOTONIC`, microseconds since boot (not counting suspend).
///
/// All copies read the same kernel clock, so the drive loop's `now` and the
/// devices' stamps agree; GPIO edge events stamped by the kernel in
/// `CLOCK_MONOTONIC` nanoseconds convert with [`from_nanos`](Self::from_nanos).
#[derive(Clone, Copy, Debug, Default)]
pub struct MonotonicClock;

impl MonotonicClock {
    /// A kernel `CLOCK_MONOTONIC` time in nanoseconds as an [`Instant`].
    pub fn from_nanos(nanos: u64) -> Instant {
        Instant::from_micros(nanos / 1000)
    }
}

impl Clock for MonotonicClock {
    fn now(&self) -> Instant {
        // CLOCK_MONOTONIC cannot fail on Linux for a valid clock id; should it
        // ever, the epoch makes every sample look stale and the robot stops.
        match nix::time::clock_gettime(nix::time::ClockId::CLOCK_MONOTONIC) {
            Ok(t) => {
                let secs = u64::try_from(t.tv_sec()).unwrap_or(0);
                let micros = u64::try_from(t.tv_nsec()).unwrap_or(0) / 1000;
                Instant::from_micros(secs.saturating_mul(1_000_000).saturating_add(micros))
            }
            Err(_) => Instant::ZERO,
        }
    }
}

/// A clock that moves only when told to: for tests and replay. Clones share
/// the same time.
#[derive(Clone, Debug, Default)]
pub struct ManualClock(Arc<AtomicU64>);

impl ManualClock {
    /// A clock reading `start`.
    pub fn new(start: Instant) -> Self {
        ManualClock(Arc::new(AtomicU64::new(start.as_micros())))
    }

    /// Sets the time.
    pub fn set(&self, now: Instant) {
        self.0.store(now.as_micros(), Ordering::SeqCst);
    }

    /// Moves the time forward by `micros`.
    pub fn advance(&self, micros: u64) {
        let _ = self
            .0
            .fetch_update(Ordering::SeqCst, Ordering::SeqCst, |t| {
                Some(t.saturating_add(micros))
            });
    }
}

impl Clock for ManualClock {
    fn now(&self) -> Instant {
        Instant::from_micros(self.0.load(Ordering::SeqCst))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn monotonic_clock_moves_forward() {
        let c = MonotonicClock;
        let a = c.now();
        std::thread::sleep(std::time::Duration::from_millis(2));
        let b = c.now();
        assert!(a.as_micros() > 0);
        assert!(b.micros_since(a).is_some_and(|d| d >= 2_000), "{a:?} {b:?}");
        assert_eq!(MonotonicClock::from_nanos(1_234_567).as_micros(), 1_234);
    }

    #[test]
    fn manual_clock_is_shared_by_clones() {
        let c = ManualClock::new(Instant::from_millis(5));
        let d = c.clone();
        c.advance(250);
        assert_eq!(d.now().as_micros(), 5_250);
        d.set(Instant::from_micros(9));
        assert_eq!(c.now().as_micros(), 9);
    }
}
