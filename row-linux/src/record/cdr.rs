//! The ROS 2 wire format: OMG CDR (XCDR1, "plain CDR") with its 4-byte
//! encapsulation header, as rosbag2 stores messages in MCAP.
//!
//! Primitives are aligned to their own size, counted from the first byte after
//! the encapsulation header. [`CdrWriter`] always writes little-endian
//! (`CDR_LE`, header `00 01 00 00`); [`CdrReader`] reads either byte order.
//!
//! The reader is a checked cursor: every accessor returns a `Result`, none can
//! panic on any input, and sequence lengths are checked against the bytes left
//! before anything is allocated, so hostile lengths cannot exhaust memory.

use std::fmt;

/// Why a CDR payload could not be decoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CdrError {
    /// The payload ended inside a field.
    Truncated,
    /// The encapsulation header is not CDR_BE or CDR_LE (options like XCDR2
    /// and parameter lists are not used by ROS 2 bags).
    UnsupportedEncapsulation(u8),
    /// A string is not NUL-terminated UTF-8.
    BadString,
    /// A bool byte is neither 0 nor 1.
    BadBool,
}

impl fmt::Display for CdrError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CdrError::Truncated => f.write_str("the CDR payload ends inside a field"),
            CdrError::UnsupportedEncapsulation(k) => {
                write!(f, "CDR encapsulation kind {k} is not plain CDR")
            }
            CdrError::BadString => f.write_str("a CDR string is not NUL-terminated UTF-8"),
            CdrError::BadBool => f.write_str("a CDR bool is neither 0 nor 1"),
        }
    }
}

impl std::error::Error for CdrError {}

const HEADER_LEN: usize = 4;

/// Appends a little-endian CDR message to a byte vector.
#[derive(Debug)]
pub struct CdrWriter<'a> {
    out: &'a mut Vec<u8>,
    start: usize,
}

impl<'a> CdrWriter<'a> {
    /// Starts a message at the end of `out` (usually empty) with the CDR_LE
    /// encapsulation header.
    pub fn new(out: &'a mut Vec<u8>) -> Self {
        out.extend_from_slice(&[0x00, 0x01, 0x00, 0x00]);
        let start = out.len();
        CdrWriter { out, start }
    }

    fn align(&mut self, n: usize) {
        let pos = self.out.len() - self.start;
        let pad = (n - pos % n) % n;
        self.out.resize(self.out.len() + pad, 0);
    }

    /// A primitive of `N` bytes, aligned to its size as CDR wants.
    fn aligned<const N: usize>(&mut self, bytes: [u8; N]) {
        self.align(N);
        self.out.extend_from_slice(&bytes);
    }

    /// An `octet`/`uint8`.
    pub fn u8(&mut self, v: u8) {
        self.out.push(v);
    }

    /// A `bool` (one byte, 0 or 1).
    pub fn bool(&mut self, v: bool) {
        self.out.push(u8::from(v));
    }

    /// An `int32`.
    pub fn i32(&mut self, v: i32) {
        self.aligned(v.to_le_bytes());
    }

    /// A `uint32`.
    pub fn u32(&mut self, v: u32) {
        self.aligned(v.to_le_bytes());
    }

    /// A `float32`.
    pub fn f32(&mut self, v: f32) {
        self.aligned(v.to_le_bytes());
    }

    /// A `float64`.
    pub fn f64(&mut self, v: f64) {
        self.aligned(v.to_le_bytes());
    }

    /// A `string`: length including the NUL, bytes, NUL.
    pub fn string(&mut self, s: &str) {
        self.u32(len_u32(s.len() + 1));
        self.out.extend_from_slice(s.as_bytes());
        self.out.push(0);
    }

    /// A sequence length (`T[]`); the elements follow.
    pub fn seq_len(&mut self, n: usize) {
        self.u32(len_u32(n));
    }

    /// A `float32[]` sequence.
    pub fn f32_seq(&mut self, values: &[f32]) {
        self.seq_len(values.len());
        self.out.reserve(values.len() * 4);
        for v in values {
            self.out.extend_from_slice(&v.to_le_bytes());
        }
    }

    /// A fixed `float64[N]` array (no length on the wire).
    pub fn f64_array(&mut self, values: &[f64]) {
        for v in values {
            self.f64(*v);
        }
    }
}

/// Lengths beyond `u32::MAX` cannot be written in CDR; nothing we write comes
/// near (a scan is a few thousand beams), so saturate rather than panic.
fn len_u32(n: usize) -> u32 {
    u32::try_from(n).unwrap_or(u32::MAX)
}

/// A checked cursor over one CDR message (encapsulation header included).
#[derive(Clone, Debug)]
pub struct CdrReader<'a> {
    body: &'a [u8],
    pos: usize,
    little_endian: bool,
}

impl<'a> CdrReader<'a> {
    /// Checks the encapsulation header of `payload`.
    pub fn new(payload: &'a [u8]) -> Result<Self, CdrError> {
        let (header, body) = payload
            .split_at_checked(HEADER_LEN)
            .ok_or(CdrError::Truncated)?;
        let little_endian = match (header.first(), header.get(1)) {
            (Some(0), Some(0)) => false,
            (Some(0), Some(1)) => true,
            (_, Some(k)) => return Err(CdrError::UnsupportedEncapsulation(*k)),
            _ => return Err(CdrError::Truncated),
        };
        Ok(CdrReader {
            body,
            pos: 0,
            little_endian,
        })
    }

    /// Bytes not yet read.
    pub fn remaining(&self) -> usize {
        self.body.len().saturating_sub(self.pos)
    }

    fn take<const K: usize>(&mut self) -> Result<[u8; K], CdrError> {
        // Align to the primitive's size (1, 4 or 8), relative to the body.
        let aligned = self.pos.div_ceil(K.max(1)) * K.max(1);
        let end = aligned.checked_add(K).ok_or(CdrError::Truncated)?;
        let bytes = self.body.get(aligned..end).ok_or(CdrError::Truncated)?;
        let mut out = [0u8; K];
        out.copy_from_slice(bytes);
        if !self.little_endian {
            out.reverse();
        }
        self.pos = end;
        Ok(out)
    }

    /// A `uint8`.
    pub fn u8(&mut self) -> Result<u8, CdrError> {
        Ok(self.take::<1>()?[0])
    }

    /// A `bool`.
    pub fn bool(&mut self) -> Result<bool, CdrError> {
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            _ => Err(CdrError::BadBool),
        }
    }

    /// An `int32`.
    pub fn i32(&mut self) -> Result<i32, CdrError> {
        Ok(i32::from_le_bytes(self.take::<4>()?))
    }

    /// A `uint32`.
    pub fn u32(&mut self) -> Result<u32, CdrError> {
        Ok(u32::from_le_bytes(self.take::<4>()?))
    }

    /// A `float32`.
    pub fn f32(&mut self) -> Result<f32, CdrError> {
        Ok(f32::from_le_bytes(self.take::<4>()?))
    }

    /// A `float64`.
    pub fn f64(&mut self) -> Result<f64, CdrError> {
        Ok(f64::from_le_bytes(self.take::<8>()?))
    }

    /// A `string` (the terminating NUL is dropped).
    pub fn string(&mut self) -> Result<String, CdrError> {
        let n = self.u32()? as usize;
        let end = self.pos.checked_add(n).ok_or(CdrError::Truncated)?;
        let bytes = self.body.get(self.pos..end).ok_or(CdrError::Truncated)?;
        self.pos = end;
        // Writers put a NUL after the text; an empty CDR string may be length 0.
        let text = match bytes.split_last() {
            Some((0, text)) => text,
            None => &[],
            Some(_) => return Err(CdrError::BadString),
        };
        std::str::from_utf8(text)
            .map(str::to_owned)
            .map_err(|_| CdrError::BadString)
    }

    /// A sequence length, checked against the bytes left assuming each element
    /// takes at least `min_element_bytes`.
    pub fn seq_len(&mut self, min_element_bytes: usize) -> Result<usize, CdrError> {
        let n = self.u32()? as usize;
        if n.saturating_mul(min_element_bytes.max(1)) > self.remaining() {
            return Err(CdrError::Truncated);
        }
        Ok(n)
    }

    /// A `float32[]` sequence into `out` (cleared first).
    pub fn f32_seq_into(&mut self, out: &mut Vec<f32>) -> Result<(), CdrError> {
        let n = self.seq_len(4)?;
        out.clear();
        out.reserve(n);
        for _ in 0..n {
            out.push(self.f32()?);
        }
        Ok(())
    }

    /// Skips a `float32[]` sequence.
    pub fn skip_f32_seq(&mut self) -> Result<(), CdrError> {
        let n = self.seq_len(4)?;
        if n > 0 {
            self.f32()?;
            let rest = (n - 1) * 4;
            let end = self.pos.checked_add(rest).ok_or(CdrError::Truncated)?;
            if end > self.body.len() {
                return Err(CdrError::Truncated);
            }
            self.pos = end;
        }
        Ok(())
    }

    /// A fixed `float64[K]` array.
    pub fn f64_array<const K: usize>(&mut self) -> Result<[f64; K], CdrError> {
        let mut out = [0.0; K];
        for v in &mut out {
            *v = self.f64()?;
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alignment_counts_from_after_the_header() {
        let mut buf = Vec::new();
        let mut w = CdrWriter::new(&mut buf);
        w.u8(7);
        w.f64(1.5);
        w.string("ab");
        w.f32(2.0);
        // header, u8, 7 pad, f64, len, "ab\0", 1 pad, f32
        let mut expected = vec![0, 1, 0, 0, 7, 0, 0, 0, 0, 0, 0, 0];
        expected.extend_from_slice(&1.5f64.to_le_bytes());
        expected.extend_from_slice(&[3, 0, 0, 0, b'a', b'b', 0, 0]);
        expected.extend_from_slice(&2.0f32.to_le_bytes());
        assert_eq!(buf, expected);
        let mut r = CdrReader::new(&buf).unwrap();
        assert_eq!(r.u8(), Ok(7));
        assert_eq!(r.f64(), Ok(1.5));
        assert_eq!(r.string().as_deref(), Ok("ab"));
        assert_eq!(r.f32(), Ok(2.0));
        assert_eq!(r.u8(), Err(CdrError::Truncated));
    }

    #[test]
    fn big_endian_is_read() {
        let mut buf = vec![0, 0, 0, 0];
        buf.extend_from_slice(&0x0102_0304u32.to_be_bytes());
        let mut r = CdrReader::new(&buf).unwrap();
        assert_eq!(r.u32(), Ok(0x0102_0304));
    }

    #[test]
    fn hostile_lengths_are_errors_not_allocations() {
        let mut buf = vec![0, 1, 0, 0];
        buf.extend_from_slice(&u32::MAX.to_le_bytes());
        let mut out = Vec::new();
        assert_eq!(
            CdrReader::new(&buf).unwrap().f32_seq_into(&mut out),
            Err(CdrError::Truncated)
        );
        assert_eq!(
            CdrReader::new(&buf).unwrap().string(),
            Err(CdrError::Truncated)
        );
        assert_eq!(CdrReader::new(&[0, 1]).err(), Some(CdrError::Truncated));
        assert_eq!(
            CdrReader::new(&[0, 9, 0, 0]).err(),
            Some(CdrError::UnsupportedEncapsulation(9))
        );
    }
}
