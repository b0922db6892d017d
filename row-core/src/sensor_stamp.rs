//! Time stamps in a sensor's own clock.
//!
//! A LiDAR stamps each scan with a counter of its own (the UST-10LX: 24 bits of
//! milliseconds, wrapping after about 4.66 h). That counter is what tells a new
//! scan from a repeated one: a frozen sensor, or a network device re-sending an
//! old frame, delivers scans that arrive on time but whose sensor stamp does not
//! move. [`SensorStamp`] keeps the raw value with the width of its counter so
//! that forward distances can be taken across the wrap.

/// A raw sensor time stamp: milliseconds on a counter of `bits` bits that wraps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SensorStamp {
    raw_ms: u32,
    bits: u8,
}

impl SensorStamp {
    /// Width of the SCIP 2.0 (Hokuyo UST/URG) time stamp counter, bits.
    pub const SCIP_BITS: u8 = 24;

    /// A stamp of `raw_ms` milliseconds on a counter of `bits` bits. `bits` is
    /// taken into 1..=32; `raw_ms` is reduced to its low `bits` bits.
    pub const fn new(raw_ms: u32, bits: u8) -> Self {
        let bits = if bits == 0 {
            1
        } else if bits > 32 {
            32
        } else {
            bits
        };
        SensorStamp {
            raw_ms: raw_ms & mask(bits),
            bits,
        }
    }

    /// A SCIP 2.0 stamp (24-bit milliseconds).
    pub const fn scip(raw_ms: u32) -> Self {
        Self::new(raw_ms, Self::SCIP_BITS)
    }

    /// The counter value, milliseconds.
    pub const fn raw_ms(&self) -> u32 {
        self.raw_ms
    }

    /// Width of the counter, bits.
    pub const fn bits(&self) -> u8 {
        self.bits
    }

    /// Milliseconds from `earlier` forward to `self`, across the wrap.
    ///
    /// `None` when `self` lies behind `earlier` (a forward distance of half the
    /// counter's range or more is read as a step backwards) or when the two
    /// stamps come from counters of different widths. Equal stamps give
    /// `Some(0)`.
    pub const fn advance_since(&self, earlier: SensorStamp) -> Option<u32> {
        if self.bits != earlier.bits {
            return None;
        }
        let m = mask(self.bits);
        let delta = self.raw_ms.wrapping_sub(earlier.raw_ms) & m;
        // Half the range: m / 2 + 1 (no overflow for any width up to 32 bits).
        if delta > m / 2 {
            None
        } else {
            Some(delta)
        }
    }
}

/// The low `bits` bits set (`bits` in 1..=32).
const fn mask(bits: u8) -> u32 {
    if bits >= 32 {
        u32::MAX
    } else {
        (1u32 << bits) - 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forward_distance_across_the_24_bit_wrap() {
        let before = SensorStamp::scip(16_777_200);
        let after = SensorStamp::scip(9);
        assert_eq!(after.advance_since(before), Some(25));
        assert_eq!(before.advance_since(after), None, "backwards");
        assert_eq!(after.advance_since(after), Some(0));
    }

    #[test]
    fn raw_values_are_reduced_to_the_counter_width() {
        assert_eq!(SensorStamp::scip(0x0100_0005).raw_ms(), 5);
        assert_eq!(SensorStamp::new(7, 0).bits(), 1);
        assert_eq!(SensorStamp::new(7, 0).raw_ms(), 1);
        assert_eq!(SensorStamp::new(u32::MAX, 40).raw_ms(), u32::MAX);
    }

    #[test]
    fn half_the_range_or_more_is_backwards() {
        let zero = SensorStamp::scip(0);
        assert_eq!(
            SensorStamp::scip((1 << 23) - 1).advance_since(zero),
            Some((1 << 23) - 1)
        );
        assert_eq!(SensorStamp::scip(1 << 23).advance_since(zero), None);
        let a = SensorStamp::new(10, 32);
        let b = SensorStamp::new(5, 32);
        assert_eq!(a.advance_since(b), Some(5));
        assert_eq!(b.advance_since(a), None);
    }

    #[test]
    fn counters_of_different_widths_do_not_compare() {
        assert_eq!(
            SensorStamp::new(10, 16).advance_since(SensorStamp::scip(5)),
            None
        );
    }
}
