//! The SCIP 2.0 character encoding (see [`row_scip::encoding`]), with
//! [`encode`] appending to a `Vec<u8>`.

pub use row_scip::encoding::*;

/// Appends `value` encoded in `width` characters to `out`; fails (appending
/// nothing) if the value does not fit.
pub fn encode(value: u32, width: Width, out: &mut Vec<u8>) -> Result<(), EncodeOverflow> {
    out.extend_from_slice(encode_value(value, width)?.as_bytes());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encode_appends() {
        let mut out = b"x".to_vec();
        encode(5432, Width::Three, &mut out).unwrap();
        assert_eq!(out, b"x1Dh");
        assert_eq!(encode(4096, Width::Two, &mut out).unwrap_err().value, 4096);
        assert_eq!(out, b"x1Dh");
        assert_eq!(decode(&out[1..]), Ok(5432));
    }
}
