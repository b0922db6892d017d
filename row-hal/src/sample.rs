//! A time-stamped reading.

use row_core::Instant;

/// One reading of a scalar sensor at a time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// When it was measured, in the navigator's clock (microseconds).
    pub stamp: Instant,
    /// The value, in the unit of the trait that produced it.
    pub value: f32,
}
