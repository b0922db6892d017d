//! Writing SCIP 2.0 replies into a growing `Vec<u8>` (feature `alloc`), as a
//! virtual sensor does: the emitters of [`crate::emit`] (which write into a
//! fixed `&mut [u8]`) with the buffer sized for them. The bytes are the same.
//!
//! Everything is appended to a caller's `Vec<u8>`, which can be reused from
//! reply to reply. Nothing here can panic.

use alloc::vec::Vec;

use crate::emit::{
    self as slice, echo_len, simple_reply_len, DataBlock, STATUS_LEN, TIMESTAMP_LEN,
};
use crate::encoding::{EncodeOverflow, Width};
use crate::status::Status;
use crate::writer::{append, EmitError};

/// Appends the echo line: `line` (the command as received, without its line
/// ending) and LF.
pub fn emit_echo(out: &mut Vec<u8>, line: &[u8]) {
    // Sized exactly, so the write cannot fail.
    let _ = append(out, echo_len(line.len()), |w| slice::emit_echo(w, line));
}

/// Appends the status line: two characters, checksum, LF.
pub fn emit_status(out: &mut Vec<u8>, status: Status) {
    let _ = append(out, STATUS_LEN, |w| slice::emit_status(w, status));
}

/// Appends the empty line that ends every reply.
pub fn emit_end(out: &mut Vec<u8>) {
    let _ = append(out, 1, slice::emit_end);
}

/// Appends a whole reply with no data lines: echo, status, terminator.
pub fn emit_simple_reply(out: &mut Vec<u8>, echo: &[u8], status: Status) {
    let _ = append(out, simple_reply_len(echo.len()), |w| {
        slice::emit_simple_reply(w, echo, status)
    });
}

/// Appends one data line: `payload`, its checksum, LF.
pub fn emit_data_line(out: &mut Vec<u8>, payload: &[u8]) {
    let _ = append(out, payload.len().saturating_add(2), |w| {
        slice::emit_data_line(w, payload)
    });
}

/// Appends a `KEY:VALUE;c` line; the checksum leaves out the `;`.
pub fn emit_key_value(out: &mut Vec<u8>, key: &[u8], value: &[u8]) {
    let _ = append(
        out,
        key.len().saturating_add(value.len()).saturating_add(4),
        |w| slice::emit_key_value(w, key, value),
    );
}

/// Appends the time stamp line: the low 24 bits of `stamp_ms` in 4
/// characters, checksum, LF.
pub fn emit_timestamp(out: &mut Vec<u8>, stamp_ms: u32) {
    let _ = append(out, TIMESTAMP_LEN, |w| slice::emit_timestamp(w, stamp_ms));
}

/// Writes encoded values as data lines of at most 64 characters, each with
/// its checksum; a value may be split across two lines, as a sensor does.
/// Call [`BlockWriter::finish`] to close the last line.
#[derive(Debug)]
pub struct BlockWriter<'o> {
    out: &'o mut Vec<u8>,
    block: DataBlock,
}

impl<'o> BlockWriter<'o> {
    /// Starts a data block at the end of `out`.
    pub fn new(out: &'o mut Vec<u8>) -> Self {
        BlockWriter {
            out,
            block: DataBlock::new(),
        }
    }

    /// Appends `value` in `width` characters; fails, appending nothing, if it
    /// does not fit.
    pub fn push(&mut self, value: u32, width: Width) -> Result<(), EncodeOverflow> {
        let block = &mut self.block;
        match append(self.out, DataBlock::MAX_PUSH_LEN, |w| {
            block.push(w, value, width)
        }) {
            Err(EmitError::Overflow(e)) => Err(e),
            // Room for the longest push was made, so the buffer never fills.
            _ => Ok(()),
        }
    }

    /// Closes the last, partly filled line (if any).
    pub fn finish(mut self) {
        let block = &mut self.block;
        let _ = append(self.out, 2, |w| block.finish(w));
    }
}

/// Appends a whole scan reply: echo, status (`99` for `MD`/`ME`, `00` for
/// `GD`/`GE`), time stamp, the values (ranges in mm, each followed by its
/// intensity if `intensities` is given) and the terminator. Each value must
/// fit in 18 bits; a larger one is written as the largest 18-bit value.
pub fn emit_scan<R, I>(
    out: &mut Vec<u8>,
    echo: &[u8],
    status: Status,
    stamp_ms: u32,
    ranges_mm: R,
    intensities: Option<I>,
) where
    R: IntoIterator<Item = u32>,
    I: IntoIterator<Item = u32>,
{
    let max = Width::Three.max_value();
    emit_echo(out, echo);
    emit_status(out, status);
    emit_timestamp(out, stamp_ms);
    let mut block = BlockWriter::new(out);
    // Values are clamped to 18 bits first, so push() cannot fail.
    match intensities {
        Some(intensities) => {
            for (r, i) in ranges_mm.into_iter().zip(intensities) {
                let _ = block.push(r.min(max), Width::Three);
                let _ = block.push(i.min(max), Width::Three);
            }
        }
        None => {
            for r in ranges_mm {
                let _ = block.push(r.min(max), Width::Three);
            }
        }
    }
    block.finish();
    emit_end(out);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::LF;
    use crate::emit::scan_reply_len;
    use crate::emit::tests::{split_values, NO_INTENSITIES, SPLIT_ECHO};
    use crate::writer::Writer;
    use std::vec;

    #[test]
    fn status_lines() {
        let mut out = Vec::new();
        emit_simple_reply(&mut out, b"QT", Status::Ok);
        assert_eq!(out, b"QT\n00P\n\n");
        out.clear();
        emit_status(&mut out, Status::Data);
        assert_eq!(out, b"99b\n");
    }

    #[test]
    fn key_value_line() {
        let mut out = b"x".to_vec();
        emit_key_value(&mut out, b"DMIN", b"20");
        assert_eq!(out, b"xDMIN:20;4\n");
    }

    #[test]
    fn lines_of_64_with_split_values() {
        let mut out = Vec::new();
        emit_scan(
            &mut out,
            SPLIT_ECHO,
            Status::Data,
            25,
            split_values(),
            NO_INTENSITIES,
        );
        crate::emit::tests::assert_split_values_reply(&out);
    }

    #[test]
    fn same_bytes_as_the_slice_emitter() {
        let ranges: Vec<u32> = (0..1081).map(|i| 20 + i * 27).collect();
        let intensities: Vec<u32> = (0..1081).map(|i| i * 3).collect();
        for with_intensities in [false, true] {
            let echo: &[u8] = if with_intensities {
                b"ME0000108000000"
            } else {
                b"MD0000108000000"
            };
            let ranges = || ranges.iter().copied();
            let intensities = || with_intensities.then_some(intensities.iter().copied());
            let mut grown = b"prefix".to_vec();
            emit_scan(
                &mut grown,
                echo,
                Status::Data,
                0xABCDE,
                ranges(),
                intensities(),
            );
            let mut fixed = vec![0u8; scan_reply_len(echo.len(), 1081, with_intensities)];
            let mut w = Writer::new(&mut fixed);
            slice::emit_scan(&mut w, echo, Status::Data, 0xABCDE, ranges(), intensities()).unwrap();
            assert_eq!(w.remaining(), 0);
            assert_eq!(&grown[..6], b"prefix");
            assert_eq!(&grown[6..], &fixed[..]);
        }
    }

    #[test]
    fn exact_multiple_of_64_has_no_empty_line() {
        let mut out = Vec::new();
        let mut block = BlockWriter::new(&mut out);
        for _ in 0..32 {
            block.push(1234, Width::Two).unwrap();
        }
        assert_eq!(block.push(4096, Width::Two).unwrap_err().value, 4096);
        block.finish();
        assert_eq!(out.len(), 66);
        assert_eq!(out.last(), Some(&LF));
    }
}
