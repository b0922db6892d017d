//! The SCIP 2.0 line checksum.
//!
//! Every status and data line of a reply ends with one checksum character:
//! `((sum of the line's bytes before it) & 0x3F) + 0x30`. In the `KEY:VALUE;c`
//! lines of `PP`, `VV` and `II` the sum leaves out the `;` before the
//! checksum character.
//!
//! Pure functions over bytes; none of them can panic.

/// Checksum character of `bytes`: the low 6 bits of their sum, plus `0x30`.
#[inline]
pub fn checksum(bytes: &[u8]) -> u8 {
    // Only the low 6 bits matter, so a wrapping u8 sum is exact.
    let sum = bytes.iter().fold(0u8, |acc, b| acc.wrapping_add(*b));
    (sum & 0x3F) + 0x30
}

/// True if `line` (without its LF) is at least one byte long and its last byte
/// is the checksum of the bytes before it.
#[inline]
pub fn verify(line: &[u8]) -> bool {
    match line.split_last() {
        Some((sum, body)) => checksum(body) == *sum,
        None => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_lines_from_the_spec() {
        assert_eq!(checksum(b"00"), b'P');
        assert_eq!(checksum(b"99"), b'b');
        assert!(verify(b"00P"));
        assert!(verify(b"99b"));
        assert!(!verify(b"00Q"));
        assert!(!verify(b""));
    }

    #[test]
    fn key_value_lines_leave_out_the_semicolon() {
        // URG-04LX examples from the SCIP 2.0 specification.
        assert_eq!(checksum(b"DMIN:20"), b'4');
        assert_eq!(checksum(b"DMAX:5600"), b'_');
        assert_eq!(checksum(b"AMIN:44"), b'7');
        assert_eq!(checksum(b"SCAN:600"), b'e');
    }

    #[test]
    fn empty_body_sums_to_zero() {
        assert_eq!(checksum(b""), 0x30);
        assert!(verify(b"0"));
    }
}
