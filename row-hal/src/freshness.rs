//! Telling a new scan from a repeated one.
//!
//! Arrival time alone cannot tell a frozen LiDAR from a working one: a sensor
//! stuck on one rotation, or a switch or proxy re-sending the last frame,
//! delivers scans on time that show an old world. Two checks catch it:
//! - the sensor's own time stamp must move on by at least half a scan period
//!   from the last scan taken as new (a repeated or backwards stamp is
//!   stale). After a sensor restart its counter starts again from zero; the new
//!   timeline is taken once [`RESYNC_SCANS`] scans in a row have each advanced
//!   from the one before, which a replay of old frames never does;
//! - a run of scans whose returns are bit-identical while the robot is moving
//!   (four scans, 100 ms at 40 Hz, by default). Real ranges carry noise on
//!   every beam and change as the robot moves, so they never repeat exactly:
//!   with the UST-10LX's millimetre resolution and ~13 mm noise, one beam
//!   repeats its value with a chance of about 1 in 45, and the check needs
//!   every one of at least [`MIN_RETURNS`] returns to repeat, three times.
//!   Beams with no return are left out (open headland has few returns and
//!   many empty beams, identical from anywhere); a scan with fewer than
//!   [`MIN_RETURNS`] returns is not judged. A standing robot in a
//!   noise-free simulation does see identical scans, so the check applies
//!   only while moving, but once it has fired it holds until the ranges
//!   change: stopping the robot does not make a frozen sensor fresh.

use row_core::{Scan, SensorStamp};

/// Consecutive scans that must advance among themselves before a stamp that
/// went backwards (a restarted sensor) is believed.
pub const RESYNC_SCANS: u8 = 8;

/// Scans with fewer believable returns than this are not checked for being
/// identical.
pub const MIN_RETURNS: usize = 10;

/// Why a scan is not new.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Staleness {
    /// The sensor stamp did not move on (by at least half a scan period).
    RepeatedStamp,
    /// The sensor stamp went backwards.
    BackwardStamp,
    /// The returns have been bit-identical for too many scans while moving.
    IdenticalRanges,
}

/// The judge of scan freshness; one per LiDAR.
#[derive(Clone, Copy, Debug)]
pub struct ScanFreshness {
    min_advance_ms: u32,
    identical_limit: u32,
    last_accepted: Option<SensorStamp>,
    last_received: Option<SensorStamp>,
    consistent: u8,
    last_hash: Option<u64>,
    identical_run: u32,
    /// The identical-ranges check fired and the ranges have not changed since.
    frozen: bool,
}

impl ScanFreshness {
    /// A judge for scans `period_us` microseconds apart: a stamp must advance by
    /// at least half a period (and at least 1 ms); a scan whose returns repeat
    /// those of the scan before for the `identical_limit`-th time in a row
    /// while moving is frozen (3: the fourth identical scan; 0 turns that
    /// check off).
    pub fn new(period_us: u64, identical_limit: u32) -> Self {
        let half_ms = period_us / 2_000;
        ScanFreshness {
            min_advance_ms: u32::try_from(half_ms).unwrap_or(u32::MAX).max(1),
            identical_limit,
            last_accepted: None,
            last_received: None,
            consistent: 0,
            last_hash: None,
            identical_run: 0,
            frozen: false,
        }
    }

    /// Forgets every scan seen (after a reset).
    pub fn reset(&mut self) {
        self.last_accepted = None;
        self.last_received = None;
        self.consistent = 0;
        self.last_hash = None;
        self.identical_run = 0;
        self.frozen = false;
    }

    /// Judges `scan`; `moving` says whether the robot is moving (by odometry,
    /// or by its command where it has no odometry). `Ok` for a new scan.
    pub fn judge<const N: usize>(&mut self, scan: &Scan<N>, moving: bool) -> Result<(), Staleness> {
        let stamp = self.judge_stamp(scan.sensor_stamp);
        let ranges = self.judge_ranges(scan, moving);
        stamp.and(ranges)
    }

    fn judge_stamp(&mut self, stamp: Option<SensorStamp>) -> Result<(), Staleness> {
        let Some(s) = stamp else {
            // No sensor clock: freshness rests on the arrival time alone.
            return Ok(());
        };
        let min = self.min_advance_ms;
        let advanced =
            |from: Option<SensorStamp>| from.map(|f| s.advance_since(f).map(|d| d >= min));
        let verdict = match advanced(self.last_accepted) {
            None | Some(Some(true)) => Ok(()),
            Some(Some(false)) => Err(Staleness::RepeatedStamp),
            Some(None) => Err(Staleness::BackwardStamp),
        };
        // Count scans that advance from the one received just before: a
        // restarted sensor builds such a run, a replayed frame breaks it.
        self.consistent = match advanced(self.last_received) {
            Some(Some(true)) => self.consistent.saturating_add(1),
            _ => 0,
        };
        self.last_received = Some(s);
        match verdict {
            Ok(()) => {
                self.last_accepted = Some(s);
                Ok(())
            }
            Err(_) if self.consistent >= RESYNC_SCANS => {
                self.last_accepted = Some(s);
                Ok(())
            }
            Err(e) => Err(e),
        }
    }

    fn judge_ranges<const N: usize>(
        &mut self,
        scan: &Scan<N>,
        moving: bool,
    ) -> Result<(), Staleness> {
        // A scan with (almost) no returns says nothing: open ground looks the
        // same from everywhere.
        if self.identical_limit == 0 || scan.valid_count() < MIN_RETURNS {
            self.last_hash = None;
            self.identical_run = 0;
            self.frozen = false;
            return Ok(());
        }
        let hash = returns_hash(scan.raw());
        self.identical_run = if self.last_hash == Some(hash) {
            self.identical_run.saturating_add(1)
        } else {
            self.frozen = false;
            0
        };
        self.last_hash = Some(hash);
        if self.identical_run >= self.identical_limit && (moving || self.frozen) {
            self.frozen = true;
            Err(Staleness::IdenticalRanges)
        } else {
            Ok(())
        }
    }
}

/// FNV-1a style over the returns' bit patterns, a whole 32-bit word per step
/// (a quarter of the work of a byte-wise hash, on every scan), in
/// [`HASH_LANES`] independent chains, one per residue of the beam index, so
/// that the multiplications do not wait on each other (one chain over 1081
/// beams was a long serial run of multiplies, on every scan). A beam with no
/// return (not finite, or not positive) is hashed as one fixed word, so
/// which beams returned still counts but not what "no return" was written
/// as: equal returns, equal hashes; a 64-bit collision between two different
/// noisy scans is not a concern.
fn returns_hash(ranges: &[f32]) -> u64 {
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    const NO_RETURN: u64 = 0x1_0000_0000;
    let word = |r: &f32| {
        if r.is_finite() && *r > 0.0 {
            u64::from(r.to_bits())
        } else {
            NO_RETURN
        }
    };
    let mut lanes = [0xcbf2_9ce4_8422_2325u64; HASH_LANES];
    let mut chunks = ranges.chunks_exact(HASH_LANES);
    for chunk in &mut chunks {
        for (h, r) in lanes.iter_mut().zip(chunk) {
            *h = (*h ^ word(r)).wrapping_mul(PRIME);
        }
    }
    for (h, r) in lanes.iter_mut().zip(chunks.remainder()) {
        *h = (*h ^ word(r)).wrapping_mul(PRIME);
    }
    // The lanes in turn, as FNV over their words: a permutation of the
    // ranges between lanes still changes the hash.
    lanes.iter().fold(0xcbf2_9ce4_8422_2325u64, |acc, &h| {
        (acc ^ h).wrapping_mul(PRIME)
    })
}

/// Independent hash chains in [`returns_hash`].
const HASH_LANES: usize = 4;

#[cfg(test)]
mod tests {
    use super::*;
    use row_core::Instant;
    use std::vec::Vec;

    fn scan(stamp_ms: Option<u32>, salt: f32) -> Scan<16> {
        let mut s = Scan::new([1.0 + salt; 16], Instant::ZERO, Default::default());
        s.sensor_stamp = stamp_ms.map(SensorStamp::scip);
        s
    }

    #[test]
    fn the_hash_sees_every_beam_and_their_order() {
        // 11 beams: two whole rounds of the lanes and a remainder of three.
        let base: [f32; 11] = core::array::from_fn(|i| 1.0 + i as f32 * 0.01);
        let h = returns_hash(&base);
        assert_eq!(h, returns_hash(&base), "equal ranges, equal hashes");
        for i in 0..base.len() {
            let mut changed = base;
            changed[i] = f32::from_bits(changed[i].to_bits() ^ 1);
            assert_ne!(h, returns_hash(&changed), "beam {i} changed by one ulp");
            let mut dropped = base;
            dropped[i] = f32::NAN;
            assert_ne!(h, returns_hash(&dropped), "beam {i} dropped");
        }
        let mut swapped = base;
        swapped.swap(0, 1);
        assert_ne!(
            h,
            returns_hash(&swapped),
            "beams 0 and 1 swapped (two lanes)"
        );
        let mut swapped = base;
        swapped.swap(0, 4);
        assert_ne!(
            h,
            returns_hash(&swapped),
            "beams 0 and 4 swapped (one lane)"
        );
        assert_ne!(returns_hash(&base[..10]), h, "one beam fewer");
    }

    /// A judge of 40 Hz scans that has passed scans of the sensor stamps
    /// `stamps` (ms), each of them fresh.
    fn fresh_after(stamps: &[u32]) -> ScanFreshness {
        let mut f = ScanFreshness::new(25_000, 0);
        for &ms in stamps {
            assert_eq!(f.judge(&scan(Some(ms), 0.0), true), Ok(()), "{ms} ms");
        }
        f
    }

    #[test]
    fn a_repeated_stamp_is_stale_and_a_moving_one_fresh() {
        let mut f = fresh_after(&[100, 125]);
        for _ in 0..50 {
            assert_eq!(
                f.judge(&scan(Some(125), 0.0), true),
                Err(Staleness::RepeatedStamp)
            );
        }
        // Too small a step is a repeat too (half a period is 12 ms).
        assert_eq!(
            f.judge(&scan(Some(130), 0.0), true),
            Err(Staleness::RepeatedStamp)
        );
        assert_eq!(f.judge(&scan(Some(150), 0.0), true), Ok(()));
        // A dropped scan or two is fine.
        assert_eq!(f.judge(&scan(Some(225), 0.0), true), Ok(()));
    }

    #[test]
    fn the_24_bit_wrap_is_not_a_step_back() {
        let top = (1u32 << 24) - 10;
        let mut f = fresh_after(&[top, 15]);
        assert_eq!(
            f.judge(&scan(Some(top), 0.0), true),
            Err(Staleness::BackwardStamp)
        );
    }

    #[test]
    fn alternating_old_frames_never_pass_but_a_restarted_sensor_does() {
        let mut f = fresh_after(&[1000, 1025]);
        // A switch replaying the last two frames in turn.
        for k in 0..40 {
            let s = if k % 2 == 0 { 1000 } else { 1025 };
            assert!(f.judge(&scan(Some(s), 0.0), true).is_err(), "replay {k}");
        }
        // The sensor restarts at 0 and counts on: stale until RESYNC_SCANS
        // consecutive advances, then fresh.
        let mut first_fresh = None;
        for k in 0..20u32 {
            if f.judge(&scan(Some(25 * k), 0.0), true).is_ok() {
                first_fresh.get_or_insert(k);
            }
        }
        assert_eq!(first_fresh, Some(u32::from(RESYNC_SCANS)));
    }

    #[test]
    fn identical_ranges_are_frozen_only_while_moving() {
        let mut f = ScanFreshness::new(25_000, 40);
        for k in 0..100u32 {
            // Standing still: identical scans are what a noise-free world gives.
            assert_eq!(f.judge(&scan(Some(25 * k), 0.0), false), Ok(()));
        }
        let mut f = ScanFreshness::new(25_000, 40);
        let mut first_frozen = None;
        for k in 0..100u32 {
            if f.judge(&scan(Some(25 * k), 0.0), true) == Err(Staleness::IdenticalRanges) {
                first_frozen.get_or_insert(k);
            }
        }
        assert_eq!(first_frozen, Some(40));
        // One changed range ends the run.
        assert_eq!(f.judge(&scan(Some(5000), 0.5), true), Ok(()));
    }

    #[test]
    fn a_frozen_sensor_stays_frozen_once_the_robot_has_stopped() {
        let mut f = ScanFreshness::new(25_000, 3);
        let verdicts: Vec<_> = (0..8u32)
            .map(|k| f.judge(&scan(Some(25 * k), 0.0), k < 4))
            .collect();
        // The fourth identical scan, while moving, is frozen; standing after
        // it (k >= 4) does not make the same ranges fresh.
        assert_eq!(verdicts[..3], [Ok(()), Ok(()), Ok(())]);
        assert!(verdicts[3..]
            .iter()
            .all(|v| *v == Err(Staleness::IdenticalRanges)));
        // New ranges are fresh at once, moving or not.
        assert_eq!(f.judge(&scan(Some(500), 0.25), false), Ok(()));
        // Identical scans while standing, never frozen.
        for k in 0..10u32 {
            assert_eq!(f.judge(&scan(Some(600 + 25 * k), 0.25), false), Ok(()));
        }
    }

    #[test]
    fn beams_with_no_return_are_judged_only_by_having_none() {
        // However "no return" is written (NaN, 0, infinity), it is the same.
        let mut a = [1.5f32; 16];
        let mut b = a;
        a[3] = f32::NAN;
        b[3] = 0.0;
        assert_eq!(returns_hash(&a), returns_hash(&b));
        b[3] = f32::INFINITY;
        assert_eq!(returns_hash(&a), returns_hash(&b));
        // A beam that returns where the other has none is a difference.
        b[3] = 1.5;
        assert_ne!(returns_hash(&a), returns_hash(&b));
    }

    #[test]
    fn scans_without_a_sensor_stamp_rest_on_arrival() {
        let mut f = ScanFreshness::new(25_000, 0);
        for k in 0..5 {
            assert_eq!(f.judge(&scan(None, k as f32), true), Ok(()));
        }
    }
}
