//! Writing SCIP 2.0 replies, as a sensor (or a virtual one) sends them: echo,
//! status with checksum, encoded data split into lines of 64 characters each
//! with its checksum, `KEY:VALUE;c` lines, and the empty terminator line.
//!
//! Everything is written through a [`Writer`], a cursor over a caller's
//! `&mut [u8]` that can be reset and reused from reply to reply. The `*_len`
//! functions give the exact size of a reply, so a buffer can be sized first.
//!
//! With the feature `alloc`, `vec` has the same emitters appending to a
//! `Vec<u8>` instead.
//!
//! Nothing here can panic (the `*_len` functions saturate at `usize::MAX`
//! rather than overflow). Every emitter is all-or-nothing: if the bytes do
//! not fit, it writes none of them and returns [`EmitError::BufferFull`].

use crate::checksum::checksum;
use crate::codec::{LF, MAX_DATA_CHARS};
use crate::encoding::{encode_value, Width};
use crate::status::Status;

pub use crate::writer::{EmitError, Writer};

#[cfg(feature = "alloc")]
pub mod vec;

/// Length of the echo line of `echo_len` bytes, with its LF.
pub const fn echo_len(echo_len: usize) -> usize {
    echo_len.saturating_add(1)
}

/// Length of a status line: two characters, checksum, LF.
pub const STATUS_LEN: usize = 4;

/// Length of a time stamp line: four characters, checksum, LF.
pub const TIMESTAMP_LEN: usize = 6;

/// Length of a whole reply without data lines (echo of `echo_len` bytes,
/// status, terminator).
pub const fn simple_reply_len(echo_len: usize) -> usize {
    echo_len.saturating_add(1 + STATUS_LEN + 1)
}

/// Length of a data block of `chars` encoded characters: lines of 64
/// characters, the last one shorter, each with checksum and LF.
pub const fn data_block_len(chars: usize) -> usize {
    chars.saturating_add(2 * chars.div_ceil(MAX_DATA_CHARS))
}

/// Length of a whole scan reply (see [`emit_scan`]) with an echo of
/// `echo_len` bytes and `values` values, each with its intensity if
/// `intensities`.
pub const fn scan_reply_len(echo_len: usize, values: usize, intensities: bool) -> usize {
    let per_value = if intensities { 6 } else { 3 };
    let data = data_block_len(values.saturating_mul(per_value));
    echo_len
        .saturating_add(1 + STATUS_LEN + TIMESTAMP_LEN + 1)
        .saturating_add(data)
}

/// Writes the echo line: `line` (the command as received, without its line
/// ending) and LF.
pub fn emit_echo(out: &mut Writer<'_>, line: &[u8]) -> Result<(), EmitError> {
    out.atomic(|w| {
        w.put(line)?;
        w.put_byte(LF)
    })
}

/// Writes the status line: two characters, checksum, LF.
pub fn emit_status(out: &mut Writer<'_>, status: Status) -> Result<(), EmitError> {
    let [a, b] = status.code();
    out.put(&[a, b, checksum(&[a, b]), LF])
}

/// Writes the empty line that ends every reply.
pub fn emit_end(out: &mut Writer<'_>) -> Result<(), EmitError> {
    out.put_byte(LF)
}

/// Writes a whole reply with no data lines: echo, status, terminator.
pub fn emit_simple_reply(
    out: &mut Writer<'_>,
    echo: &[u8],
    status: Status,
) -> Result<(), EmitError> {
    out.atomic(|w| {
        emit_echo(w, echo)?;
        emit_status(w, status)?;
        emit_end(w)
    })
}

/// Writes one data line: `payload`, its checksum, LF.
pub fn emit_data_line(out: &mut Writer<'_>, payload: &[u8]) -> Result<(), EmitError> {
    out.atomic(|w| {
        w.put(payload)?;
        w.put(&[checksum(payload), LF])
    })
}

/// Writes a `KEY:VALUE;c` line; the checksum leaves out the `;`.
pub fn emit_key_value(out: &mut Writer<'_>, key: &[u8], value: &[u8]) -> Result<(), EmitError> {
    out.atomic(|w| {
        let start = w.len();
        w.put(key)?;
        w.put_byte(b':')?;
        w.put(value)?;
        let sum = checksum(w.since(start));
        w.put(&[b';', sum, LF])
    })
}

/// Writes a `KEY:VALUE;c` line whose value is `value` in decimal digits.
pub fn emit_key_number(out: &mut Writer<'_>, key: &[u8], value: u32) -> Result<(), EmitError> {
    let mut digits = [0u8; 10];
    let mut start = digits.len();
    let mut rest = value;
    // At least one digit; a u32 has at most 10.
    while let Some(slot) = start.checked_sub(1).and_then(|i| digits.get_mut(i)) {
        // A decimal digit, so the cast is exact.
        *slot = b'0' + (rest % 10) as u8;
        start -= 1;
        rest /= 10;
        if rest == 0 {
            break;
        }
    }
    emit_key_value(out, key, digits.get(start..).unwrap_or(&[]))
}

/// Writes the time stamp line: the low 24 bits of `stamp_ms` in 4
/// characters, checksum, LF.
pub fn emit_timestamp(out: &mut Writer<'_>, stamp_ms: u32) -> Result<(), EmitError> {
    // Masked to 24 bits, so it always fits in 4 characters.
    let encoded = encode_value(stamp_ms & Width::Four.max_value(), Width::Four)?;
    out.atomic(|w| emit_data_line(w, encoded.as_bytes()))
}

/// Writes encoded values as data lines of at most 64 characters, each with
/// its checksum; a value may be split across two lines, as a sensor does.
///
/// The block keeps only the state of the line being filled, not the buffer,
/// so one block may be written through several writers in turn (a caller
/// with a growing buffer writes a value at a time). Call
/// [`DataBlock::finish`] to close the last line.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DataBlock {
    /// Characters on the line being filled (0 ..= 63).
    line_chars: usize,
    /// Their sum, for the checksum.
    line_sum: u8,
}

impl DataBlock {
    /// Most bytes one [`DataBlock::push`] writes: 4 characters and a line
    /// end (checksum and LF).
    pub const MAX_PUSH_LEN: usize = 6;

    /// A block with nothing written yet.
    pub const fn new() -> Self {
        DataBlock {
            line_chars: 0,
            line_sum: 0,
        }
    }

    /// Writes `value` in `width` characters; fails, writing nothing and
    /// leaving the block as it was, if it does not fit its width or the
    /// buffer.
    pub fn push(
        &mut self,
        out: &mut Writer<'_>,
        value: u32,
        width: Width,
    ) -> Result<(), EmitError> {
        let encoded = encode_value(value, width)?;
        let mut next = *self;
        out.atomic(|w| {
            for c in encoded.as_bytes() {
                w.put_byte(*c)?;
                next.line_chars += 1;
                next.line_sum = next.line_sum.wrapping_add(*c);
                if next.line_chars == MAX_DATA_CHARS {
                    next.close_line(w)?;
                }
            }
            Ok(())
        })?;
        *self = next;
        Ok(())
    }

    fn close_line(&mut self, out: &mut Writer<'_>) -> Result<(), EmitError> {
        // The checksum of a line is its sum's low 6 bits plus 0x30.
        out.put(&[(self.line_sum & 0x3F) + 0x30, LF])?;
        *self = DataBlock::new();
        Ok(())
    }

    /// Closes the last, partly filled line (if any). On failure nothing was
    /// written and the block is still open.
    pub fn finish(&mut self, out: &mut Writer<'_>) -> Result<(), EmitError> {
        if self.line_chars > 0 {
            let mut next = *self;
            next.close_line(out)?;
            *self = next;
        }
        Ok(())
    }
}

/// Writes a whole scan reply: echo, status (`99` for `MD`/`ME`, `00` for
/// `GD`/`GE`), time stamp, the values (ranges in mm, each followed by its
/// intensity if `intensities` is given) and the terminator. Each value must
/// fit in 18 bits; a larger one is written as the largest 18-bit value.
/// [`scan_reply_len`] gives the size needed; if the buffer is smaller,
/// nothing is written.
pub fn emit_scan<R, I>(
    out: &mut Writer<'_>,
    echo: &[u8],
    status: Status,
    stamp_ms: u32,
    ranges_mm: R,
    intensities: Option<I>,
) -> Result<(), EmitError>
where
    R: IntoIterator<Item = u32>,
    I: IntoIterator<Item = u32>,
{
    let max = Width::Three.max_value();
    out.atomic(|w| {
        emit_echo(w, echo)?;
        emit_status(w, status)?;
        emit_timestamp(w, stamp_ms)?;
        let mut block = DataBlock::new();
        match intensities {
            Some(intensities) => {
                for (r, i) in ranges_mm.into_iter().zip(intensities) {
                    block.push(w, r.min(max), Width::Three)?;
                    block.push(w, i.min(max), Width::Three)?;
                }
            }
            None => {
                for r in ranges_mm {
                    block.push(w, r.min(max), Width::Three)?;
                }
            }
        }
        block.finish(w)?;
        emit_end(w)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::{Reply, ScanReply};

    /// The echo of a scan of the 22 [`split_values`].
    pub(super) const SPLIT_ECHO: &[u8] = b"MD0000002100000";
    /// No intensities, typed for the emitters.
    pub(super) const NO_INTENSITIES: Option<[u32; 0]> = None;

    /// 22 ranges of 5432 mm, three characters each: the last one is split
    /// across the first two data lines of 64 characters.
    pub(super) fn split_values() -> impl Iterator<Item = u32> {
        core::iter::repeat(5432).take(22)
    }

    /// Checks a reply of the 22 [`split_values`] stamped 25 ms: its first
    /// data line is 64 characters, the second starts with the rest of a value
    /// split there.
    pub(super) fn assert_split_values_reply(out: &[u8]) {
        let text = core::str::from_utf8(out).unwrap();
        let lines: std::vec::Vec<&str> = text.split('\n').collect();
        assert_eq!(lines[3].len(), 65);
        assert_eq!(&lines[3][63..64], "1");
        assert_eq!(&lines[4][..2], "Dh");
        let reply = Reply::parse(out).unwrap();
        let scan = ScanReply::parse(&reply).unwrap();
        assert_eq!(scan.timestamp_ms(), 25);
        assert!(scan.ranges_mm().all(|v| v == 5432));
        assert_eq!(scan.len(), 22);
    }

    #[test]
    fn status_lines() {
        let mut buf = [0u8; 16];
        let mut w = Writer::new(&mut buf);
        emit_simple_reply(&mut w, b"QT", Status::Ok).unwrap();
        assert_eq!(w.written(), b"QT\n00P\n\n");
        assert_eq!(w.len(), simple_reply_len(2));
        w.clear();
        emit_status(&mut w, Status::Data).unwrap();
        assert_eq!(w.written(), b"99b\n");
    }

    #[test]
    fn key_value_lines() {
        let mut buf = [0u8; 32];
        let mut w = Writer::new(&mut buf);
        emit_key_value(&mut w, b"DMIN", b"20").unwrap();
        assert_eq!(w.written(), b"DMIN:20;4\n");
        w.clear();
        emit_key_number(&mut w, b"DMAX", 5600).unwrap();
        assert_eq!(w.written(), b"DMAX:5600;_\n");
        w.clear();
        emit_key_number(&mut w, b"AMIN", 0).unwrap();
        // "AMIN:0" sums to 0x18f: checksum 0x0f + 0x30 = '?'.
        assert_eq!(w.written(), b"AMIN:0;?\n");
        w.clear();
        emit_key_number(&mut w, b"X", u32::MAX).unwrap();
        let sum = checksum(b"X:4294967295");
        assert_eq!(w.written(), [&b"X:4294967295;"[..], &[sum, LF]].concat());
    }

    #[test]
    fn lines_of_64_with_split_values() {
        let mut buf = [0u8; 128];
        let mut w = Writer::new(&mut buf);
        emit_scan(
            &mut w,
            SPLIT_ECHO,
            Status::Data,
            25,
            split_values(),
            NO_INTENSITIES,
        )
        .unwrap();
        let out = w.into_written();
        assert_eq!(out.len(), scan_reply_len(15, 22, false));
        assert_split_values_reply(out);
    }

    #[test]
    fn exact_multiple_of_64_has_no_empty_line() {
        let mut buf = [0u8; 80];
        let mut w = Writer::new(&mut buf);
        let mut block = DataBlock::new();
        for _ in 0..32 {
            block.push(&mut w, 1234, Width::Two).unwrap();
        }
        block.finish(&mut w).unwrap();
        assert_eq!(w.len(), 66);
        assert_eq!(w.len(), data_block_len(64));
        assert_eq!(w.written().last(), Some(&LF));
    }

    #[test]
    fn lengths() {
        assert_eq!(data_block_len(0), 0);
        assert_eq!(data_block_len(1), 3);
        assert_eq!(data_block_len(65), 69);
        // A full UST-10LX scan: 3243 characters on 51 lines.
        assert_eq!(scan_reply_len(15, 1081, false), 16 + 4 + 6 + 3243 + 102 + 1);
        assert_eq!(scan_reply_len(usize::MAX, usize::MAX, true), usize::MAX);
        assert_eq!(simple_reply_len(usize::MAX), usize::MAX);
    }

    #[test]
    fn a_full_buffer_writes_nothing() {
        let mut buf = [0u8; 7];
        let mut w = Writer::new(&mut buf);
        w.put(b"ab").unwrap();
        // The echo fits, the status line does not: the echo is taken back.
        assert_eq!(
            emit_simple_reply(&mut w, b"QT", Status::Ok),
            Err(EmitError::BufferFull {
                needed: 4,
                available: 2
            })
        );
        assert_eq!(w.written(), b"ab");
        assert!(emit_key_value(&mut w, b"DMIN", b"20").is_err());
        assert_eq!(w.written(), b"ab");
        // One byte short of a whole scan: nothing of it is written.
        let need = scan_reply_len(15, 22, false);
        let mut big = [0u8; 256];
        let mut w = Writer::new(&mut big[..need - 1]);
        let ranges = core::iter::repeat(5432).take(22);
        let r = emit_scan(
            &mut w,
            b"MD0000002100000",
            Status::Data,
            0,
            ranges,
            None::<[u32; 0]>,
        );
        assert!(matches!(r, Err(EmitError::BufferFull { .. })));
        assert!(w.is_empty());
    }

    #[test]
    fn a_block_survives_a_failed_push() {
        // Room for 63 characters: the 22nd value does not fit, and the block
        // continues where it stood once there is room.
        let mut buf = [0u8; 72];
        let (first, second) = buf.split_at_mut(63);
        let mut block = DataBlock::new();
        let mut w = Writer::new(first);
        for _ in 0..21 {
            block.push(&mut w, 5432, Width::Three).unwrap();
        }
        assert!(block.push(&mut w, 5432, Width::Three).is_err());
        assert_eq!(w.len(), 63);
        let mut w2 = Writer::new(second);
        block.push(&mut w2, 5432, Width::Three).unwrap();
        block.finish(&mut w2).unwrap();
        // "1" closes the 64-character line, then "Dh" opens the next.
        assert_eq!(w2.written()[0], b'1');
        assert_eq!(w2.written()[2], LF);
        assert_eq!(&w2.written()[3..5], b"Dh");
        assert_eq!(w2.len(), 1 + 2 + 2 + 2);
        assert!(block.push(&mut w2, 1 << 18, Width::Three).is_err());
    }

    mod prop {
        use super::*;
        use proptest::prelude::*;

        proptest! {
            /// Whatever the room left, a scan is written whole (the same bytes
            /// as with room to spare) or not at all.
            #[test]
            fn all_or_nothing_at_any_size(
                ranges in proptest::collection::vec(any::<u32>(), 0..120),
                with_intensities in any::<bool>(),
                room in 0usize..900,
            ) {
                let echo = b"ME0000108000000";
                let emit = |w: &mut Writer<'_>| {
                    emit_scan(
                        w,
                        echo,
                        Status::Data,
                        7,
                        ranges.iter().copied(),
                        with_intensities.then_some(ranges.iter().map(|r| r / 2)),
                    )
                };
                let mut big = [0u8; 1024];
                let mut w = Writer::new(&mut big);
                emit(&mut w).unwrap();
                let full = w.written().to_vec();
                prop_assert_eq!(full.len(), scan_reply_len(echo.len(), ranges.len(), with_intensities));
                let mut small = [0u8; 1024];
                let mut w = Writer::new(&mut small[..room]);
                match emit(&mut w) {
                    Ok(()) => prop_assert_eq!(w.written(), &full[..]),
                    Err(EmitError::BufferFull { .. }) => {
                        prop_assert!(room < full.len());
                        prop_assert!(w.is_empty());
                    }
                    Err(e) => prop_assert!(false, "{e}"),
                }
            }
        }
    }
}
