//! The SCIP 2.0 character encoding.
//!
//! Each character carries 6 bits as `value + 0x30` (so `'0'..='o'`), most
//! significant character first: 2 characters hold 12 bits, 3 hold 18 bits
//! (ranges in mm), 4 hold 24 bits (time stamps in ms).
//!
//! Pure functions; none of them can panic, whatever the bytes.

use crate::error::DecodeError;

/// Largest value one character carries (6 bits).
pub const CHAR_MAX: u8 = 0x3F;

/// Offset added to each 6-bit value to make it printable.
pub const CHAR_OFFSET: u8 = 0x30;

/// Width of an encoded value, in characters.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Width {
    /// 2 characters, 12 bits (`MS`/`GS` ranges).
    Two = 2,
    /// 3 characters, 18 bits (`MD`/`GD`/`ME`/`GE` ranges and intensities, mm).
    Three = 3,
    /// 4 characters, 24 bits (time stamps, ms).
    Four = 4,
}

impl Width {
    /// Number of characters.
    pub const fn chars(self) -> usize {
        self as usize
    }

    /// Largest value this width can carry.
    pub const fn max_value(self) -> u32 {
        (1u32 << (6 * self as u32)) - 1
    }
}

/// Decodes one character into its 6-bit value.
#[inline]
pub fn decode_char(c: u8) -> Result<u8, DecodeError> {
    match c.checked_sub(CHAR_OFFSET) {
        Some(v) if v <= CHAR_MAX => Ok(v),
        _ => Err(DecodeError::BadChar(c)),
    }
}

/// Decodes a value of any number of characters (at most 5, so it fits in 30
/// bits); fails on a character outside `'0'..='o'` or a longer slice.
pub fn decode(chars: &[u8]) -> Result<u32, DecodeError> {
    if chars.len() > 5 {
        return Err(DecodeError::BadLength {
            expected: 5,
            got: chars.len(),
        });
    }
    chars
        .iter()
        .try_fold(0u32, |acc, c| Ok((acc << 6) | u32::from(decode_char(*c)?)))
}

/// One encoded value: up to 4 characters, on the stack.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Encoded {
    chars: [u8; 4],
    len: usize,
}

impl Encoded {
    /// The characters.
    pub fn as_bytes(&self) -> &[u8] {
        self.chars.get(..self.len).unwrap_or(&[])
    }
}

/// Encodes `value` in `width` characters; fails if the value does not fit.
/// To write the characters into a buffer, see [`crate::emit::Writer`].
pub fn encode_value(value: u32, width: Width) -> Result<Encoded, EncodeOverflow> {
    if value > width.max_value() {
        return Err(EncodeOverflow { value, width });
    }
    let mut chars = [0u8; 4];
    let len = width.chars();
    for (k, slot) in chars.iter_mut().take(len).enumerate() {
        let shift = 6 * (len - 1 - k);
        // Masked to 6 bits, so the cast is exact.
        *slot = ((value >> shift) & u32::from(CHAR_MAX)) as u8 + CHAR_OFFSET;
    }
    Ok(Encoded { chars, len })
}

/// Appends `value` encoded in `width` characters to `out`; fails (appending
/// nothing) if the value does not fit.
#[cfg(feature = "alloc")]
pub fn encode(
    value: u32,
    width: Width,
    out: &mut alloc::vec::Vec<u8>,
) -> Result<(), EncodeOverflow> {
    out.extend_from_slice(encode_value(value, width)?.as_bytes());
    Ok(())
}

/// A value too large for the chosen encoding width.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EncodeOverflow {
    /// The value that does not fit.
    pub value: u32,
    /// The width asked for.
    pub width: Width,
}

impl core::fmt::Display for EncodeOverflow {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "value {} does not fit in {} SCIP characters (max {})",
            self.value,
            self.width.chars(),
            self.width.max_value()
        )
    }
}

impl core::error::Error for EncodeOverflow {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spec_examples() {
        // "CB" -> 0x13, 0x12 -> 1234 (2-character example of the SCIP spec).
        assert_eq!(decode(b"CB"), Ok(1234));
        // "1Dh" -> 5432 (3-character example).
        assert_eq!(decode(b"1Dh"), Ok(5432));
        // "m2@0" -> 16_000_000 (4-character example).
        assert_eq!(decode(b"m2@0"), Ok(16_000_000));
    }

    #[test]
    fn encode_matches_decode() {
        let enc = |v, w| encode_value(v, w).unwrap();
        assert_eq!(enc(5432, Width::Three).as_bytes(), b"1Dh");
        assert_eq!(enc(1234, Width::Two).as_bytes(), b"CB");
        assert_eq!(enc(0, Width::Four).as_bytes(), b"0000");
        assert_eq!(
            enc(Width::Four.max_value(), Width::Four).as_bytes(),
            b"oooo"
        );
        for v in [0, 1, 63, 64, 4095, 5432, 262_143] {
            assert_eq!(decode(enc(v, Width::Three).as_bytes()), Ok(v));
        }
    }

    #[test]
    fn overflow_is_an_error() {
        let err = encode_value(4096, Width::Two).unwrap_err();
        assert_eq!(err.value, 4096);
        assert_eq!(err.width, Width::Two);
        assert!(encode_value(1 << 18, Width::Three).is_err());
        assert!(encode_value(1 << 24, Width::Four).is_err());
    }

    #[cfg(feature = "alloc")]
    #[test]
    fn encode_appends() {
        let mut out = b"x".to_vec();
        encode(5432, Width::Three, &mut out).unwrap();
        assert_eq!(out, b"x1Dh");
        assert_eq!(encode(4096, Width::Two, &mut out).unwrap_err().value, 4096);
        assert_eq!(out, b"x1Dh");
        assert_eq!(decode(&out[1..]), Ok(5432));
    }

    #[test]
    fn bad_characters() {
        assert_eq!(decode(b"0/"), Err(DecodeError::BadChar(b'/')));
        assert_eq!(decode(b"p"), Err(DecodeError::BadChar(b'p')));
        assert_eq!(decode(b""), Ok(0));
        assert!(decode(b"000000").is_err());
    }
}
