//! Writing SCIP 2.0 replies, as a sensor (or the emulator) sends them: echo,
//! status with checksum, encoded data split into lines of 64 characters each
//! with its checksum, `KEY:VALUE;c` lines, and the empty terminator line.
//!
//! Everything is appended to a caller's `Vec<u8>`, which can be reused from
//! reply to reply. Nothing here can panic.

use super::checksum::checksum;
use super::codec::{LF, MAX_DATA_CHARS};
use super::encoding::{encode, encode_value, EncodeOverflow, Width};
use super::status::Status;

/// Appends the echo line: `line` (the command as received, without its line
/// ending) and LF.
pub fn emit_echo(out: &mut Vec<u8>, line: &[u8]) {
    out.extend_from_slice(line);
    out.push(LF);
}

/// Appends the status line: two characters, checksum, LF.
pub fn emit_status(out: &mut Vec<u8>, status: Status) {
    let code = status.code();
    out.extend_from_slice(&code);
    out.push(checksum(&code));
    out.push(LF);
}

/// Appends the empty line that ends every reply.
pub fn emit_end(out: &mut Vec<u8>) {
    out.push(LF);
}

/// Appends a whole reply with no data lines: echo, status, terminator.
pub fn emit_simple_reply(out: &mut Vec<u8>, echo: &[u8], status: Status) {
    emit_echo(out, echo);
    emit_status(out, status);
    emit_end(out);
}

/// Appends one data line: `payload`, its checksum, LF.
pub fn emit_data_line(out: &mut Vec<u8>, payload: &[u8]) {
    out.extend_from_slice(payload);
    out.push(checksum(payload));
    out.push(LF);
}

/// Appends a `KEY:VALUE;c` line; the checksum leaves out the `;`.
pub fn emit_key_value(out: &mut Vec<u8>, key: &[u8], value: &[u8]) {
    let start = out.len();
    out.extend_from_slice(key);
    out.push(b':');
    out.extend_from_slice(value);
    let sum = checksum(out.get(start..).unwrap_or(&[]));
    out.push(b';');
    out.push(sum);
    out.push(LF);
}

/// Appends the time stamp line: the low 24 bits of `stamp_ms` in 4
/// characters, checksum, LF.
pub fn emit_timestamp(out: &mut Vec<u8>, stamp_ms: u32) {
    let start = out.len();
    // Masked to 24 bits, so it always fits in 4 characters.
    let _ = encode(stamp_ms & Width::Four.max_value(), Width::Four, out);
    let sum = checksum(out.get(start..).unwrap_or(&[]));
    out.push(sum);
    out.push(LF);
}

/// Writes encoded values as data lines of at most 64 characters, each with
/// its checksum; a value may be split across two lines, as a sensor does.
/// Call [`BlockWriter::finish`] to close the last line.
#[derive(Debug)]
pub struct BlockWriter<'o> {
    out: &'o mut Vec<u8>,
    line_start: usize,
}

impl<'o> BlockWriter<'o> {
    /// Starts a data block at the end of `out`.
    pub fn new(out: &'o mut Vec<u8>) -> Self {
        let line_start = out.len();
        BlockWriter { out, line_start }
    }

    /// Appends `value` in `width` characters; fails, appending nothing, if it
    /// does not fit.
    pub fn push(&mut self, value: u32, width: Width) -> Result<(), EncodeOverflow> {
        let encoded = encode_value(value, width)?;
        for c in encoded.as_bytes() {
            self.out.push(*c);
            if self.out.len() - self.line_start == MAX_DATA_CHARS {
                self.close_line();
            }
        }
        Ok(())
    }

    fn close_line(&mut self) {
        let sum = checksum(self.out.get(self.line_start..).unwrap_or(&[]));
        self.out.push(sum);
        self.out.push(LF);
        self.line_start = self.out.len();
    }

    /// Closes the last, partly filled line (if any).
    pub fn finish(mut self) {
        if self.out.len() > self.line_start {
            self.close_line();
        }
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
    use crate::scip::codec::{Reply, ScanReply};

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
        let mut out = Vec::new();
        emit_key_value(&mut out, b"DMIN", b"20");
        assert_eq!(out, b"DMIN:20;4\n");
    }

    #[test]
    fn lines_of_64_with_split_values() {
        let mut out = Vec::new();
        emit_scan(
            &mut out,
            b"MD0000002100000",
            Status::Data,
            25,
            core::iter::repeat(5432).take(22),
            None::<[u32; 0]>,
        );
        let text = core::str::from_utf8(&out).unwrap();
        let lines: Vec<&str> = text.split('\n').collect();
        assert_eq!(lines[3].len(), 65);
        assert_eq!(&lines[3][63..64], "1");
        assert_eq!(&lines[4][..2], "Dh");
        let reply = Reply::parse(&out).unwrap();
        let scan = ScanReply::parse(&reply).unwrap();
        assert_eq!(scan.timestamp_ms(), 25);
        assert!(scan.ranges_mm().all(|v| v == 5432));
        assert_eq!(scan.len(), 22);
    }

    #[test]
    fn exact_multiple_of_64_has_no_empty_line() {
        let mut out = Vec::new();
        let mut block = BlockWriter::new(&mut out);
        for _ in 0..32 {
            block.push(1234, Width::Two).unwrap();
        }
        block.finish();
        assert_eq!(out.len(), 66);
        assert_eq!(out.last(), Some(&LF));
    }
}
