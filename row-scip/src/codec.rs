//! Zero-copy, checked views over SCIP 2.0 replies.
//!
//! A reply is an echo line, a status line (2 characters and a checksum), data
//! lines (each with its own checksum), and an empty line:
//!
//! ```text
//! MD0000108000099\n      echo (remaining scans in place of the count)
//! 99b\n                  status and checksum
//! 0Ab8<\n                time stamp (4 characters, ms) and checksum
//! <64 characters>c\n     data, 64 characters a line, each with checksum
//! <n characters>c\n
//! \n                     terminator
//! ```
//!
//! [`Reply::parse`] checks the framing and every line's checksum once; the
//! typed views built on it ([`ScanReply`], [`parse_time_reply`] and the
//! parameter views of [`crate::params`]) check their content once. After
//! that, **no accessor can panic or fail on any bytes**: every check is done
//! up front and reported as a [`DecodeError`]. There is no I/O and no
//! allocation here; decoding writes into buffers the caller owns.

use crate::checksum::{checksum, verify};
use crate::command::{Command, StepRange};
use crate::encoding::{self, decode_char, Width};
use crate::error::DecodeError;
use crate::status::Status;

/// Line feed, the only line ending a sensor sends.
pub const LF: u8 = b'\n';

/// Most encoded characters on one data line, before the checksum.
pub const MAX_DATA_CHARS: usize = 64;

/// Length of the first complete reply at the front of `buf`, in bytes
/// (including its terminating empty line), or `None` if `buf` holds no
/// complete reply yet. A lone LF (the answer to a bare LF) counts as a reply.
///
/// This is how a stream is framed, and how it resynchronises after bad bytes:
/// whatever was wrong, the next reply starts after the next empty line.
pub fn reply_len(buf: &[u8]) -> Option<usize> {
    if buf.first() == Some(&LF) {
        return Some(1);
    }
    buf.windows(2).position(|w| w == [LF, LF]).map(|i| i + 2)
}

/// How the data lines of a reply carry their checksum.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LineRule {
    /// Checksum over all bytes before the checksum character (scan data,
    /// time, the `%ST` state code).
    Data,
    /// `KEY:VALUE;c`: checksum over the bytes before the `;` (`PP`, `VV`,
    /// `II`).
    KeyValue,
}

impl LineRule {
    /// The rule of the data lines of a reply to the command `echo` starts with.
    pub fn for_echo(echo: &[u8]) -> LineRule {
        let kv = [&b"PP"[..], b"VV", b"II"]
            .iter()
            .any(|code| echo.starts_with(code));
        if kv {
            LineRule::KeyValue
        } else {
            LineRule::Data
        }
    }

    /// The payload of a line this rule has verified (checksum stripped, and for
    /// `KEY:VALUE;c` the `;` too).
    fn payload(self, line: &[u8]) -> &[u8] {
        let keep = match self {
            LineRule::Data => line.len().saturating_sub(1),
            LineRule::KeyValue => line.len().saturating_sub(2),
        };
        line.get(..keep).unwrap_or(&[])
    }

    fn check(self, index: usize, line: &[u8]) -> Result<(), DecodeError> {
        match self {
            LineRule::Data => {
                if line.len() > MAX_DATA_CHARS + 1 {
                    return Err(DecodeError::LineTooLong {
                        line: index,
                        len: line.len(),
                    });
                }
                check_sum(index, line)
            }
            LineRule::KeyValue => match line {
                [body @ .., b';', got] => {
                    let expected = checksum(body);
                    if expected == *got {
                        Ok(())
                    } else {
                        Err(DecodeError::BadChecksum {
                            line: index,
                            expected,
                            got: *got,
                        })
                    }
                }
                _ => Err(DecodeError::BadKeyValue { line: index }),
            },
        }
    }
}

fn check_sum(index: usize, line: &[u8]) -> Result<(), DecodeError> {
    if verify(line) {
        return Ok(());
    }
    let (got, body) = line.split_last().map_or((0, &[][..]), |(g, b)| (*g, b));
    Err(DecodeError::BadChecksum {
        line: index,
        expected: checksum(body),
        got,
    })
}

/// A checked view of one complete reply.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Reply<'a> {
    echo: &'a [u8],
    status: Status,
    /// Data lines, each with checksum and LF; the terminator left out.
    data: &'a [u8],
    rule: LineRule,
}

impl<'a> Reply<'a> {
    /// Checks `bytes`, which must be exactly one reply ending in its empty
    /// line (see [`reply_len`]): an echo, a status line whose checksum
    /// matches, and data lines whose checksums match (by the [`LineRule`] of
    /// the echo; a reply with an error status is always checked as
    /// [`LineRule::Data`]). Data lines of scans and times may be at most 64
    /// characters plus checksum.
    pub fn parse(bytes: &'a [u8]) -> Result<Reply<'a>, DecodeError> {
        if bytes == [LF] {
            return Err(DecodeError::Empty);
        }
        let content = match bytes {
            [] => return Err(DecodeError::Truncated),
            [.., last] if *last != LF => return Err(DecodeError::Truncated),
            [content @ .., LF, LF] => content,
            _ => return Err(DecodeError::MissingTerminator),
        };
        // An empty line before the end would have terminated the reply.
        if content.is_empty() || content.windows(2).any(|w| w == [LF, LF]) {
            return Err(DecodeError::TrailingBytes);
        }
        if content.first() == Some(&LF) {
            return Err(DecodeError::TrailingBytes);
        }
        let mut lines = content.split(|c| *c == LF);
        let echo = lines.next().unwrap_or(&[]);
        let status_line = lines.next().ok_or(DecodeError::MissingStatus)?;
        let status = match status_line {
            [a, b, _] => {
                check_sum(1, status_line)?;
                Status::from_code([*a, *b])
            }
            _ => {
                return Err(DecodeError::BadLength {
                    expected: 3,
                    got: status_line.len(),
                })
            }
        };
        let rule = match status {
            Status::Error(_) => LineRule::Data,
            _ => LineRule::for_echo(echo),
        };
        for (i, line) in lines.enumerate() {
            rule.check(i + 2, line)?;
        }
        // Everything after "echo LF status LF", without the last data line's
        // LF and the terminator.
        let header = echo.len() + 1 + status_line.len() + 1;
        let data = bytes
            .get(header..bytes.len().saturating_sub(2))
            .unwrap_or(&[]);
        Ok(Reply {
            echo,
            status,
            data,
            rule,
        })
    }

    /// The echo line (the command as the sensor received it), without LF.
    pub fn echo(&self) -> &'a [u8] {
        self.echo
    }

    /// The status.
    pub fn status(&self) -> Status {
        self.status
    }

    /// The checksum rule the data lines were verified with.
    pub fn rule(&self) -> LineRule {
        self.rule
    }

    /// The data lines' payloads, checksums (and `;` of `KEY:VALUE;c`) stripped.
    pub fn lines(&self) -> impl Iterator<Item = &'a [u8]> + Clone + 'a {
        let rule = self.rule;
        let data = self.data;
        data.split(|c| *c == LF)
            .take(if data.is_empty() { 0 } else { usize::MAX })
            .map(move |line| rule.payload(line))
    }

    /// Number of data lines.
    pub fn line_count(&self) -> usize {
        self.lines().count()
    }

    /// True for the `00` acknowledgement of `MD`/`ME` (no data lines), which
    /// comes before the streamed scans.
    pub fn is_stream_ack(&self) -> bool {
        self.status == Status::Ok
            && self.data.is_empty()
            && (self.echo.starts_with(b"MD") || self.echo.starts_with(b"ME"))
    }
}

/// The sensor clock of a `TM1` reply, ms (24 bits).
pub fn parse_time_reply(reply: &Reply<'_>) -> Result<u32, DecodeError> {
    if let Status::Error(e) = reply.status() {
        return Err(DecodeError::Status(e));
    }
    let line = reply.lines().next().ok_or(DecodeError::MissingTimestamp)?;
    decode_timestamp(line)
}

fn decode_timestamp(line: &[u8]) -> Result<u32, DecodeError> {
    if line.len() != Width::Four.chars() {
        return Err(DecodeError::BadLength {
            expected: Width::Four.chars(),
            got: line.len(),
        });
    }
    encoding::decode(line)
}

/// A checked view of a scan: the reply to `GD`/`GE`, or one streamed scan of
/// `MD`/`ME` (status `99`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ScanReply<'a> {
    command: Command,
    timestamp_ms: u32,
    /// Data lines after the time stamp, each with checksum and LF.
    data: &'a [u8],
    values: usize,
}

impl<'a> ScanReply<'a> {
    /// Checks that `reply` is a scan: the echo is an `MD`/`ME`/`GD`/`GE`
    /// command, the status is `99` (streamed) or `00` (single), a 4-character
    /// time stamp line follows, every data line but the last has 64
    /// characters, every character is a valid encoding, and the data hold
    /// exactly the values the echo asked for (3 characters each; 6 with
    /// intensities).
    ///
    /// An error status is reported as [`DecodeError::Status`] (e.g. `0M`,
    /// unstable: skip the scan).
    pub fn parse(reply: &Reply<'a>) -> Result<ScanReply<'a>, DecodeError> {
        let command = Command::parse(reply.echo(), u16::MAX)
            .map_err(|_| DecodeError::UnexpectedEcho)?
            .command;
        let (range, intensity, needed) = match command {
            Command::Stream {
                range, intensity, ..
            } => (range, intensity, Status::Data),
            Command::Single { range, intensity } => (range, intensity, Status::Ok),
            _ => return Err(DecodeError::UnexpectedEcho),
        };
        match reply.status() {
            Status::Error(e) => return Err(DecodeError::Status(e)),
            s if s != needed => return Err(DecodeError::UnexpectedEcho),
            _ => {}
        }
        let mut lines = reply.lines();
        let stamp_line = lines.next().ok_or(DecodeError::MissingTimestamp)?;
        let timestamp_ms = decode_timestamp(stamp_line)?;
        let data = reply.data.get(stamp_line.len() + 2..).unwrap_or(&[]);
        let mut chars = 0usize;
        let mut short_line_seen = false;
        for line in lines {
            if short_line_seen {
                // Only the last line may be shorter than 64 characters.
                return Err(DecodeError::BadLength {
                    expected: MAX_DATA_CHARS,
                    got: line.len(),
                });
            }
            short_line_seen = line.len() < MAX_DATA_CHARS;
            if let Some(bad) = line.iter().find(|c| decode_char(**c).is_err()) {
                return Err(DecodeError::BadChar(*bad));
            }
            chars += line.len();
        }
        let per_value = Width::Three.chars() * if intensity { 2 } else { 1 };
        let extra = chars % per_value;
        if extra != 0 {
            return Err(DecodeError::PartialValue { extra });
        }
        let values = chars / per_value;
        if values != range.values() {
            return Err(DecodeError::WrongValueCount {
                expected: range.values(),
                got: values,
            });
        }
        Ok(ScanReply {
            command,
            timestamp_ms,
            data,
            values,
        })
    }

    /// Sensor time stamp of the scan, ms (24 bits, wraps after about 4.66 h;
    /// see [`crate::timestamp::StampUnwrapper`]).
    pub fn timestamp_ms(&self) -> u32 {
        self.timestamp_ms
    }

    /// The command the scan answers, as echoed (for `MD`/`ME`, `count` is the
    /// scans remaining; 0 when streaming forever or at the last scan).
    pub fn command(&self) -> Command {
        self.command
    }

    /// The steps measured.
    pub fn range(&self) -> StepRange {
        match self.command {
            Command::Stream { range, .. } | Command::Single { range, .. } => range,
            // parse() admits only the two kinds above.
            _ => StepRange {
                start: 0,
                end: 0,
                cluster: 0,
            },
        }
    }

    /// True if the scan carries intensities (`ME`/`GE`).
    pub fn has_intensities(&self) -> bool {
        matches!(
            self.command,
            Command::Stream {
                intensity: true,
                ..
            } | Command::Single {
                intensity: true,
                ..
            }
        )
    }

    /// Number of values (beams, after clustering).
    pub fn len(&self) -> usize {
        self.values
    }

    /// True if the scan has no values.
    pub fn is_empty(&self) -> bool {
        self.values == 0
    }

    /// All encoded characters, joined across lines (checksums stripped).
    fn chars(&self) -> impl Iterator<Item = u8> + 'a {
        let data = self.data;
        data.split(|c| *c == LF)
            .take(if data.is_empty() { 0 } else { usize::MAX })
            .flat_map(|line| LineRule::Data.payload(line).iter().copied())
    }

    /// All 3-character values in order (ranges and intensities interleaved
    /// for `ME`/`GE`). A value split across two lines is joined first.
    fn raw_values(&self) -> impl Iterator<Item = u32> + 'a {
        let mut chars = self.chars();
        core::iter::from_fn(move || {
            let a = chars.next()?;
            let b = chars.next()?;
            let c = chars.next()?;
            // parse() checked every character, so decoding cannot fail here.
            Some([a, b, c].iter().fold(0u32, |acc, ch| {
                (acc << 6) | u32::from(decode_char(*ch).unwrap_or(0))
            }))
        })
    }

    /// Ranges in mm as sent, including error codes below DMIN.
    pub fn ranges_mm(&self) -> impl Iterator<Item = u32> + 'a {
        let step = if self.has_intensities() { 2 } else { 1 };
        self.raw_values().step_by(step)
    }

    /// Intensities (no unit), empty unless `ME`/`GE`.
    pub fn intensities(&self) -> impl Iterator<Item = u32> + 'a {
        let n = if self.has_intensities() {
            usize::MAX
        } else {
            0
        };
        self.raw_values().skip(1).step_by(2).take(n)
    }

    /// Writes the ranges into `out` in metres; values outside `[dmin_mm,
    /// dmax_mm]` (error codes, no return) become NaN. Fails, writing nothing,
    /// if `out` does not hold exactly [`Self::len`] values.
    pub fn decode_ranges(
        &self,
        out: &mut [f32],
        dmin_mm: u32,
        dmax_mm: u32,
    ) -> Result<(), DecodeError> {
        if out.len() != self.values {
            return Err(DecodeError::WrongValueCount {
                expected: out.len(),
                got: self.values,
            });
        }
        for (slot, mm) in out.iter_mut().zip(self.ranges_mm()) {
            *slot = if (dmin_mm..=dmax_mm).contains(&mm) {
                mm as f32 * 1e-3
            } else {
                f32::NAN
            };
        }
        Ok(())
    }

    /// Writes the intensities into `out`. Fails, writing nothing, if the scan
    /// has none or `out` does not hold exactly [`Self::len`] values.
    pub fn decode_intensities(&self, out: &mut [u32]) -> Result<(), DecodeError> {
        let have = if self.has_intensities() {
            self.values
        } else {
            0
        };
        if out.len() != have {
            return Err(DecodeError::WrongValueCount {
                expected: out.len(),
                got: have,
            });
        }
        for (slot, v) in out.iter_mut().zip(self.intensities()) {
            *slot = v;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::emit::{emit_scan, scan_reply_len, Writer};
    use crate::status::StatusError;
    use std::vec;
    use std::vec::Vec;

    #[test]
    fn framing() {
        assert_eq!(reply_len(b"\nQT\n00P\n\n"), Some(1));
        assert_eq!(reply_len(b"QT\n00P\n\nBM\n"), Some(8));
        assert_eq!(reply_len(b"QT\n00P\n"), None);
        assert_eq!(reply_len(b""), None);
    }

    #[test]
    fn simple_replies() {
        let r = Reply::parse(b"QT\n00P\n\n").unwrap();
        assert_eq!(r.echo(), b"QT");
        assert_eq!(r.status(), Status::Ok);
        assert_eq!(r.line_count(), 0);
        let r = Reply::parse(b"BM\n02R\n\n").unwrap();
        assert_eq!(r.status(), Status::Error(StatusError::Parameter(2)));
        let r = Reply::parse(b"MD0000108000000\n00P\n\n").unwrap();
        assert!(r.is_stream_ack());
        assert_eq!(Reply::parse(b"\n"), Err(DecodeError::Empty));
    }

    #[test]
    fn framing_errors_are_typed() {
        assert_eq!(Reply::parse(b""), Err(DecodeError::Truncated));
        assert_eq!(Reply::parse(b"QT\n00P"), Err(DecodeError::Truncated));
        assert_eq!(
            Reply::parse(b"QT\n00P\n"),
            Err(DecodeError::MissingTerminator)
        );
        assert_eq!(Reply::parse(b"QT\n\n"), Err(DecodeError::MissingStatus));
        assert_eq!(
            Reply::parse(b"QT\n00P\n\nQT\n00P\n\n"),
            Err(DecodeError::TrailingBytes)
        );
        assert_eq!(
            Reply::parse(b"QT\n00\n\n"),
            Err(DecodeError::BadLength {
                expected: 3,
                got: 2
            })
        );
        assert_eq!(
            Reply::parse(b"QT\n00Q\n\n"),
            Err(DecodeError::BadChecksum {
                line: 1,
                expected: b'P',
                got: b'Q'
            })
        );
        let long = [&b"GD0000000100\n00P\n"[..], &[b'0'; 66], b"\n\n"].concat();
        assert_eq!(
            Reply::parse(&long),
            Err(DecodeError::LineTooLong { line: 2, len: 66 })
        );
    }

    #[test]
    fn time_reply() {
        // 16_000_000 ms = "m2@0"; checksum of "m2@0" is (0x6d+0x32+0x40+0x30)&0x3f
        // = 0x4f & 0x3f = 0x0f -> 0x3f '?'.
        let r = Reply::parse(b"TM1\n00P\nm2@0?\n\n").unwrap();
        assert_eq!(parse_time_reply(&r), Ok(16_000_000));
        let r = Reply::parse(b"TM1\n04T\n\n").unwrap();
        assert_eq!(
            parse_time_reply(&r),
            Err(DecodeError::Status(StatusError::Parameter(4)))
        );
    }

    /// A GD reply of steps 0..=2 with ranges 5432 mm ("1Dh"), 20 mm ("00D"),
    /// and 30001 mm ("7Da"): checksums worked out by hand.
    #[test]
    fn single_scan_by_hand() {
        // stamp "0000" -> sum 0xc0 & 0x3f = 0 -> '0'.
        // data "1Dh00D7Da": 0x31+0x44+0x68+0x30+0x30+0x44+0x37+0x44+0x61 = 0x25d
        // & 0x3f = 0x1d -> 'M'.
        let bytes = b"GD0000000200\n00P\n00000\n1Dh00D7DaM\n\n";
        let reply = Reply::parse(bytes).unwrap();
        let scan = ScanReply::parse(&reply).unwrap();
        assert_eq!(scan.timestamp_ms(), 0);
        assert_eq!(scan.len(), 3);
        assert_eq!(scan.ranges_mm().collect::<Vec<_>>(), [5432, 20, 30001]);
        let mut out = [0.0f32; 3];
        scan.decode_ranges(&mut out, 20, 30000).unwrap();
        assert!((out[0] - 5.432).abs() < 1e-6);
        assert!((out[1] - 0.020).abs() < 1e-6);
        assert!(out[2].is_nan());
        let mut wrong = [0.0f32; 2];
        assert!(scan.decode_ranges(&mut wrong, 20, 30000).is_err());
        assert_eq!(wrong, [0.0; 2]);
    }

    /// 22 values of "1Dh" are 66 characters: the 22nd value is split across
    /// the two data lines ("1" | "Dh").
    #[test]
    fn value_split_across_lines() {
        let all: Vec<u8> = b"1Dh".repeat(22);
        let (first, second) = all.split_at(64);
        assert_eq!(&first[63..], b"1");
        assert_eq!(second, b"Dh");
        let mut bytes = b"MD0000002100001\n99b\n0000".to_vec();
        bytes.push(checksum(b"0000"));
        bytes.push(LF);
        bytes.extend_from_slice(first);
        bytes.push(checksum(first));
        bytes.push(LF);
        bytes.extend_from_slice(second);
        bytes.push(checksum(second));
        bytes.extend_from_slice(b"\n\n");
        let reply = Reply::parse(&bytes).unwrap();
        let scan = ScanReply::parse(&reply).unwrap();
        assert_eq!(scan.len(), 22);
        assert!(scan.ranges_mm().all(|v| v == 5432));
        assert!(matches!(scan.command(), Command::Stream { count: 1, .. }));
    }

    #[test]
    fn intensities_interleave() {
        // GE of steps 0..=1: (1000 mm, 7), (2000 mm, 4095).
        let mut data = Vec::new();
        for v in [1000, 7, 2000, 4095] {
            data.extend_from_slice(encoding::encode_value(v, Width::Three).unwrap().as_bytes());
        }
        let mut bytes = b"GE0000000100\n00P\n00000\n".to_vec();
        bytes.extend_from_slice(&data);
        bytes.push(checksum(&data));
        bytes.extend_from_slice(b"\n\n");
        let reply = Reply::parse(&bytes).unwrap();
        let scan = ScanReply::parse(&reply).unwrap();
        assert_eq!(scan.ranges_mm().collect::<Vec<_>>(), [1000, 2000]);
        assert_eq!(scan.intensities().collect::<Vec<_>>(), [7, 4095]);
        let mut inten = [0u32; 2];
        scan.decode_intensities(&mut inten).unwrap();
        assert_eq!(inten, [7, 4095]);
    }

    #[test]
    fn scan_content_errors() {
        fn scan(b: &[u8]) -> Result<ScanReply<'_>, DecodeError> {
            ScanReply::parse(&Reply::parse(b)?)
        }
        // Unstable scan: status 0M, checksum (0x30+0x4d)&0x3f=0x3d -> 'm'.
        assert_eq!(
            scan(b"MD0000000200000\n0Mm\n\n"),
            Err(DecodeError::Status(StatusError::Unstable))
        );
        // One value short: "1Dh00D" sums to 0x181 -> '1'.
        assert_eq!(
            scan(b"GD0000000200\n00P\n00000\n1Dh00D1\n\n"),
            Err(DecodeError::WrongValueCount {
                expected: 3,
                got: 2
            })
        );
        // A character outside the encoding ('~' with its checksum).
        let mut bad = b"GD0000000000\n00P\n00000\n1D~".to_vec();
        bad.push(checksum(b"1D~"));
        bad.extend_from_slice(b"\n\n");
        assert_eq!(scan(&bad), Err(DecodeError::BadChar(b'~')));
        // Data cut inside a value.
        let mut cut = b"GD0000000000\n00P\n00000\n1D".to_vec();
        cut.push(checksum(b"1D"));
        cut.extend_from_slice(b"\n\n");
        assert_eq!(scan(&cut), Err(DecodeError::PartialValue { extra: 2 }));
        // Not a scan at all.
        assert_eq!(scan(b"QT\n00P\n\n"), Err(DecodeError::UnexpectedEcho));
        // A streamed scan must carry status 99.
        assert_eq!(
            scan(b"MD0000000200000\n00P\n\n"),
            Err(DecodeError::UnexpectedEcho)
        );
        assert_eq!(
            scan(b"GD0000000200\n00P\n\n"),
            Err(DecodeError::MissingTimestamp)
        );
    }

    mod prop {
        use super::super::*;
        use super::{emit_scan, scan_reply_len, vec, Vec, Writer};
        use crate::command::Command;
        use crate::params::{visit_key_values, ParamsView, UstState};
        use proptest::prelude::*;

        fn scan_bytes(ranges: &[u32], intensities: Option<&[u32]>, stamp: u32) -> Vec<u8> {
            let end = u16::try_from(ranges.len() - 1).unwrap();
            let mut echo = [0u8; 16];
            let mut w = Writer::new(&mut echo);
            Command::Stream {
                intensity: intensities.is_some(),
                range: StepRange {
                    start: 0,
                    end,
                    cluster: 1,
                },
                interval: 0,
                count: 0,
            }
            .emit_line(b"", &mut w)
            .unwrap();
            let echo = w.written().strip_suffix(b"\n").unwrap();
            let mut out =
                vec![0u8; scan_reply_len(echo.len(), ranges.len(), intensities.is_some())];
            let mut w = Writer::new(&mut out);
            emit_scan(
                &mut w,
                echo,
                Status::Data,
                stamp,
                ranges.iter().copied(),
                intensities.map(|i| i.iter().copied()),
            )
            .unwrap();
            assert_eq!(w.remaining(), 0);
            out
        }

        proptest! {
            #[test]
            fn encode_decode_round_trip(
                ranges in proptest::collection::vec(0u32..(1 << 18), 1..=1081),
                stamp in 0u32..(1 << 24),
            ) {
                let bytes = scan_bytes(&ranges, None, stamp);
                let reply = Reply::parse(&bytes).unwrap();
                let scan = ScanReply::parse(&reply).unwrap();
                prop_assert_eq!(scan.timestamp_ms(), stamp);
                prop_assert_eq!(scan.ranges_mm().collect::<Vec<_>>(), ranges.clone());
                let mut metres = vec![0.0f32; ranges.len()];
                scan.decode_ranges(&mut metres, 20, 30_000).unwrap();
                for (m, mm) in metres.iter().zip(&ranges) {
                    if (20..=30_000).contains(mm) {
                        prop_assert!((m * 1000.0 - *mm as f32).abs() < 0.01);
                    } else {
                        prop_assert!(m.is_nan());
                    }
                }
            }

            #[test]
            fn intensities_round_trip(
                pairs in proptest::collection::vec((0u32..(1 << 18), 0u32..(1 << 18)), 1..=300),
            ) {
                let (r, i): (Vec<u32>, Vec<u32>) = pairs.into_iter().unzip();
                let bytes = scan_bytes(&r, Some(&i), 7);
                let reply = Reply::parse(&bytes).unwrap();
                let scan = ScanReply::parse(&reply).unwrap();
                prop_assert_eq!(scan.ranges_mm().collect::<Vec<_>>(), r);
                prop_assert_eq!(scan.intensities().collect::<Vec<_>>(), i);
            }

            #[test]
            fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
                every_parser(&bytes);
            }

            #[test]
            fn corrupted_scans_never_panic(
                ranges in proptest::collection::vec(0u32..(1 << 18), 1..100),
                edits in proptest::collection::vec((any::<usize>(), any::<u8>()), 1..4),
                cut in any::<usize>(),
            ) {
                let mut bytes = scan_bytes(&ranges, None, 1);
                for (at, b) in edits {
                    let n = bytes.len();
                    bytes[at % n] = b;
                }
                every_parser(&bytes);
                let n = bytes.len();
                every_parser(&bytes[..cut % n]);
            }
        }

        fn every_parser(bytes: &[u8]) {
            let _ = reply_len(bytes);
            let _ = crate::encoding::decode(bytes);
            let _ = Command::parse(bytes, 1080);
            let mut out = [0.0f32; 1081];
            let mut inten = [0u32; 1081];
            // Also try every framed reply inside the bytes, as the client does.
            let mut rest = bytes;
            while let Some(n) = reply_len(rest) {
                let (one, tail) = rest.split_at(n);
                rest = tail;
                try_reply(one, &mut out, &mut inten);
            }
            try_reply(bytes, &mut out, &mut inten);
        }

        fn try_reply(bytes: &[u8], out: &mut [f32], inten: &mut [u32]) {
            if let Ok(reply) = Reply::parse(bytes) {
                let _ = reply.lines().count();
                let _ = reply.is_stream_ack();
                let _ = parse_time_reply(&reply);
                let _ = ParamsView::parse(&reply)
                    .map(|p| (p.steps(), p.scan_period_us(), p.step_angle(0)));
                for code in [&b"VV"[..], b"II"] {
                    let _ = visit_key_values(&reply, code, |k, v| {
                        assert!(!k.contains(&b'\n') && !v.contains(&b'\n'));
                    });
                }
                let _ = UstState::parse(&reply);
                if let Ok(scan) = ScanReply::parse(&reply) {
                    let n = scan.len().min(out.len());
                    let _ = scan.decode_ranges(&mut out[..n], 20, 30_000);
                    let _ = scan.decode_intensities(&mut inten[..n]);
                    let _ = scan.ranges_mm().count();
                    let _ = scan.intensities().count();
                    let _ = scan.range();
                }
            }
        }
    }
}
