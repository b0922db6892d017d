//! SCIP 2.0 commands: building the line a host sends, and parsing one (which
//! the emulator does, and which reads the echo of a streamed scan).
//!
//! A command line is the command code, its fixed-width decimal parameters, an
//! optional string tag of at most 16 characters, and LF. Parsing never panics:
//! any bytes give a [`Command`] or a [`CommandError`] that names the status a
//! sensor would answer with. Writing one goes through a [`Writer`] and is
//! all-or-nothing.

use crate::status::{CommandFault, StatusError};
#[cfg(feature = "alloc")]
use crate::writer::append;
use crate::writer::{EmitError, Writer};

pub use crate::error::ParameterOutOfRange;

/// Longest string tag a command may carry, characters.
pub const MAX_TAG_LEN: usize = 16;

/// A span of steps and how many adjacent steps are merged into one value.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct StepRange {
    /// First step (0 ..= 9999).
    pub start: u16,
    /// Last step, inclusive (`start` ..= 9999).
    pub end: u16,
    /// Steps merged into one value (0 ..= 99; 0 and 1 both mean none).
    pub cluster: u8,
}

impl StepRange {
    /// Number of values a reply carries for this range: `ceil((end - start + 1)
    /// / cluster)`, or 0 if `end < start`.
    pub fn values(&self) -> usize {
        let steps = usize::from(self.end)
            .checked_sub(usize::from(self.start))
            .map_or(0, |d| d + 1);
        let cluster = usize::from(self.cluster.max(1));
        steps.div_ceil(cluster)
    }
}

/// Time-adjust control codes of `TM`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TimeControl {
    /// `TM0`: enter time-adjust mode (the laser goes off).
    Enter,
    /// `TM1`: read the sensor's 24-bit millisecond clock.
    Read,
    /// `TM2`: leave time-adjust mode.
    Leave,
}

/// One SCIP 2.0 command.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Command {
    /// A bare LF: the sensor answers with an empty line. Clears a half-sent
    /// command from the sensor's input.
    Empty,
    /// `MD` (ranges) or `ME` (ranges and intensities): stream scans.
    Stream {
        /// `ME` if true, `MD` if false.
        intensity: bool,
        /// Steps to measure.
        range: StepRange,
        /// Scans skipped between two sent (0 ..= 9).
        interval: u8,
        /// Scans to send (1 ..= 99), 0 for forever. In the echo of a streamed
        /// scan this field carries the scans remaining.
        count: u8,
    },
    /// `GD` (ranges) or `GE` (ranges and intensities): one scan; needs `BM`.
    Single {
        /// `GE` if true, `GD` if false.
        intensity: bool,
        /// Steps to measure.
        range: StepRange,
    },
    /// `BM`: laser on.
    LaserOn,
    /// `QT`: stop streaming, laser off.
    Quit,
    /// `RS`: reset all settings.
    Reset,
    /// `RT`: partial reset (UST series).
    PartialReset,
    /// `TM0`/`TM1`/`TM2`: time adjustment.
    Time(TimeControl),
    /// `VV`: version information.
    Version,
    /// `PP`: sensor parameters.
    Parameters,
    /// `II`: sensor state.
    Info,
    /// `%ST` (UST series): sensor state.
    UstState,
}

/// Why a command line was refused, with the status a sensor answers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CommandError {
    /// Unknown command code: status `0E`.
    Undefined,
    /// Too few (or too many) parameter characters: status `0C`.
    WrongLength,
    /// A parameter is not decimal digits, or out of range: status `01`–`07`
    /// (the number), as the command defines.
    Parameter(u8),
    /// The string tag is longer than 16 characters: status `0G`.
    TagTooLong,
    /// The string tag has a control or non-ASCII character: status `0H`.
    TagInvalid,
}

impl CommandError {
    /// The status a sensor replies with.
    pub fn status(self) -> StatusError {
        match self {
            CommandError::Undefined => StatusError::Command(CommandFault::UndefinedCommand),
            CommandError::WrongLength => StatusError::Command(CommandFault::MissingParameters),
            CommandError::Parameter(n) => StatusError::Parameter(n),
            CommandError::TagTooLong => StatusError::Command(CommandFault::TagTooLong),
            CommandError::TagInvalid => StatusError::Command(CommandFault::TagInvalid),
        }
    }
}

impl core::fmt::Display for CommandError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "command refused with status {}", self.status())
    }
}

impl core::error::Error for CommandError {}

/// A parsed command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ParsedCommand<'a> {
    /// The command.
    pub command: Command,
    /// Its string tag (after `;`), empty if none.
    pub tag: &'a [u8],
}

fn put_decimal(
    out: &mut Writer<'_>,
    value: u32,
    digits: u32,
    name: &'static str,
) -> Result<(), EmitError> {
    if value >= 10u32.pow(digits) {
        return Err(ParameterOutOfRange { name, value }.into());
    }
    for k in (0..digits).rev() {
        // A decimal digit, so the cast is exact.
        out.put_byte(b'0' + ((value / 10u32.pow(k)) % 10) as u8)?;
    }
    Ok(())
}

fn check_tag(tag: &[u8]) -> Result<(), ParameterOutOfRange> {
    if tag.len() > MAX_TAG_LEN || !tag.iter().all(|c| c.is_ascii_graphic() || *c == b' ') {
        return Err(ParameterOutOfRange {
            name: "tag",
            value: u32::try_from(tag.len()).unwrap_or(u32::MAX),
        });
    }
    Ok(())
}

/// For a scan command (`MD`/`ME`, `GD`/`GE`): whether it asks for the
/// intensities too (`?E`), and its parameters, which must be `len` bytes.
fn scan_params(body: &[u8], len: usize) -> Result<(bool, &[u8]), CommandError> {
    let params = body.get(2..).unwrap_or(&[]);
    if params.len() != len {
        return Err(CommandError::WrongLength);
    }
    Ok((body.get(1) == Some(&b'E'), params))
}

/// The decimal number in the bytes `at` of a command's parameters, or
/// [`CommandError::Parameter`] with the parameter's number `n` (1 = the
/// first) if they are missing or not digits.
fn decimal_field(params: &[u8], at: core::ops::Range<usize>, n: u8) -> Result<u32, CommandError> {
    params
        .get(at)
        .and_then(parse_decimal)
        .ok_or(CommandError::Parameter(n))
}

fn parse_decimal(digits: &[u8]) -> Option<u32> {
    if digits.is_empty() {
        return None;
    }
    digits.iter().try_fold(0u32, |acc, d| {
        if !d.is_ascii_digit() {
            return None;
        }
        acc.checked_mul(10)?.checked_add(u32::from(d - b'0'))
    })
}

impl Command {
    /// Checks the parameters and `tag` as [`Command::emit_line`] does and
    /// gives the length of the line it writes, LF included, bytes.
    pub fn line_len(&self, tag: &[u8]) -> Result<usize, ParameterOutOfRange> {
        check_tag(tag)?;
        let mut scratch = [0u8; 16];
        let mut w = Writer::new(&mut scratch);
        // The longest body (`MD`/`ME`) is 15 bytes, so the scratch buffer
        // never fills; only a parameter can fail.
        if let Err(EmitError::Parameter(p)) = self.emit_body(&mut w) {
            return Err(p);
        }
        let tag_len = if tag.is_empty() { 0 } else { tag.len() + 1 };
        Ok(w.len() + tag_len + 1)
    }

    /// Writes the command line with the string tag `tag` (`;tag`, left out if
    /// empty), ending in LF. Fails, writing nothing, if a parameter does not
    /// fit its decimal width, the tag is longer than 16 characters or not
    /// printable ASCII, or the buffer is too small (see
    /// [`Command::line_len`]).
    pub fn emit_line(&self, tag: &[u8], out: &mut Writer<'_>) -> Result<(), EmitError> {
        check_tag(tag)?;
        out.atomic(|w| {
            self.emit_body(w)?;
            if !tag.is_empty() {
                w.put_byte(b';')?;
                w.put(tag)?;
            }
            w.put_byte(b'\n')
        })
    }

    fn emit_body(&self, out: &mut Writer<'_>) -> Result<(), EmitError> {
        let range = |out: &mut Writer<'_>, r: &StepRange| {
            put_decimal(out, r.start.into(), 4, "start step")?;
            put_decimal(out, r.end.into(), 4, "end step")?;
            put_decimal(out, r.cluster.into(), 2, "cluster count")
        };
        match self {
            Command::Empty => {}
            Command::Stream {
                intensity,
                range: r,
                interval,
                count,
            } => {
                out.put(if *intensity { b"ME" } else { b"MD" })?;
                range(out, r)?;
                put_decimal(out, (*interval).into(), 1, "scan interval")?;
                put_decimal(out, (*count).into(), 2, "number of scans")?;
            }
            Command::Single {
                intensity,
                range: r,
            } => {
                out.put(if *intensity { b"GE" } else { b"GD" })?;
                range(out, r)?;
            }
            Command::LaserOn => out.put(b"BM")?,
            Command::Quit => out.put(b"QT")?,
            Command::Reset => out.put(b"RS")?,
            Command::PartialReset => out.put(b"RT")?,
            Command::Time(TimeControl::Enter) => out.put(b"TM0")?,
            Command::Time(TimeControl::Read) => out.put(b"TM1")?,
            Command::Time(TimeControl::Leave) => out.put(b"TM2")?,
            Command::Version => out.put(b"VV")?,
            Command::Parameters => out.put(b"PP")?,
            Command::Info => out.put(b"II")?,
            Command::UstState => out.put(b"%ST")?,
        }
        Ok(())
    }

    /// Parses one command line, without its line ending (LF, CR or CRLF).
    ///
    /// An empty line is [`Command::Empty`]. The string tag is what follows the
    /// first `;`. Parameter faults get the status numbers of the `MD`/`GD`
    /// specification: `01` start, `02` end, `03` cluster not numeric, `04` end
    /// step beyond `max_step`, `05` end before start, `06` interval and `07`
    /// number of scans not numeric; `TM` with another control code gets `01`.
    pub fn parse(line: &[u8], max_step: u16) -> Result<ParsedCommand<'_>, CommandError> {
        let (body, tag) = match line.iter().position(|c| *c == b';') {
            Some(i) => (
                line.get(..i).unwrap_or(&[]),
                line.get(i + 1..).unwrap_or(&[]),
            ),
            None => (line, &[][..]),
        };
        if tag.len() > MAX_TAG_LEN {
            return Err(CommandError::TagTooLong);
        }
        if !tag.iter().all(|c| c.is_ascii_graphic() || *c == b' ') {
            return Err(CommandError::TagInvalid);
        }
        let command = Self::parse_body(body, max_step)?;
        Ok(ParsedCommand { command, tag })
    }

    fn parse_body(body: &[u8], max_step: u16) -> Result<Command, CommandError> {
        let exact = |cmd: Command| {
            if body.len() == 2 {
                Ok(cmd)
            } else {
                Err(CommandError::WrongLength)
            }
        };
        match body.get(..2) {
            None if body.is_empty() => Ok(Command::Empty),
            None => Err(CommandError::Undefined),
            Some(b"MD") | Some(b"ME") => {
                let (intensity, params) = scan_params(body, 13)?;
                let range = Self::parse_range(params, max_step)?;
                let interval = decimal_field(params, 10..11, 6)?;
                let count = decimal_field(params, 11..13, 7)?;
                Ok(Command::Stream {
                    intensity,
                    range,
                    // One and two decimal digits: both fit in a u8.
                    interval: u8::try_from(interval).map_err(|_| CommandError::Parameter(6))?,
                    count: u8::try_from(count).map_err(|_| CommandError::Parameter(7))?,
                })
            }
            Some(b"GD") | Some(b"GE") => {
                let (intensity, params) = scan_params(body, 10)?;
                let range = Self::parse_range(params, max_step)?;
                Ok(Command::Single { intensity, range })
            }
            Some(b"BM") => exact(Command::LaserOn),
            Some(b"QT") => exact(Command::Quit),
            Some(b"RS") => exact(Command::Reset),
            Some(b"RT") => exact(Command::PartialReset),
            Some(b"VV") => exact(Command::Version),
            Some(b"PP") => exact(Command::Parameters),
            Some(b"II") => exact(Command::Info),
            Some(b"TM") => match body.get(2..) {
                Some(b"0") => Ok(Command::Time(TimeControl::Enter)),
                Some(b"1") => Ok(Command::Time(TimeControl::Read)),
                Some(b"2") => Ok(Command::Time(TimeControl::Leave)),
                Some([]) | None => Err(CommandError::WrongLength),
                Some(_) => Err(CommandError::Parameter(1)),
            },
            Some(b"%S") if body == b"%ST" => Ok(Command::UstState),
            Some(_) => Err(CommandError::Undefined),
        }
    }

    /// Start (4), end (4), cluster (2) digits at the front of `params`.
    fn parse_range(params: &[u8], max_step: u16) -> Result<StepRange, CommandError> {
        let start = decimal_field(params, 0..4, 1)?;
        let end = decimal_field(params, 4..8, 2)?;
        let cluster = decimal_field(params, 8..10, 3)?;
        if end > u32::from(max_step) {
            return Err(CommandError::Parameter(4));
        }
        if end < start {
            return Err(CommandError::Parameter(5));
        }
        // Four and two decimal digits: the conversions cannot fail.
        let start = u16::try_from(start).map_err(|_| CommandError::Parameter(1))?;
        let end = u16::try_from(end).map_err(|_| CommandError::Parameter(2))?;
        let cluster = u8::try_from(cluster).map_err(|_| CommandError::Parameter(3))?;
        Ok(StepRange {
            start,
            end,
            cluster,
        })
    }
}

/// Appending command lines to a `Vec<u8>` (feature `alloc`).
#[cfg(feature = "alloc")]
impl Command {
    /// Appends the command line, without tag, ending in LF.
    pub fn emit(&self, out: &mut alloc::vec::Vec<u8>) -> Result<(), ParameterOutOfRange> {
        self.emit_tagged(b"", out)
    }

    /// Appends the command line with the string tag `tag` (`;tag`, left out if
    /// empty), ending in LF. Fails, appending nothing, if a parameter does not
    /// fit or the tag is longer than 16 characters or not printable ASCII.
    pub fn emit_tagged(
        &self,
        tag: &[u8],
        out: &mut alloc::vec::Vec<u8>,
    ) -> Result<(), ParameterOutOfRange> {
        let len = self.line_len(tag)?;
        match append(out, len, |w| self.emit_line(tag, w)) {
            Ok(()) => Ok(()),
            Err(EmitError::Parameter(p)) => Err(p),
            // line_len() checked the parameters and sized the buffer.
            Err(_) => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::vec::Vec;

    const FULL: StepRange = StepRange {
        start: 0,
        end: 1080,
        cluster: 0,
    };

    fn tagged(cmd: Command, tag: &[u8]) -> Vec<u8> {
        let mut buf = [0u8; 40];
        let mut w = Writer::new(&mut buf);
        cmd.emit_line(tag, &mut w).unwrap();
        assert_eq!(cmd.line_len(tag), Ok(w.len()));
        w.written().to_vec()
    }

    fn line(cmd: Command) -> Vec<u8> {
        tagged(cmd, b"")
    }

    #[test]
    fn emits_the_start_up_sequence() {
        assert_eq!(line(Command::Empty), b"\n");
        assert_eq!(line(Command::Quit), b"QT\n");
        assert_eq!(line(Command::Parameters), b"PP\n");
        assert_eq!(line(Command::LaserOn), b"BM\n");
        let md = Command::Stream {
            intensity: false,
            range: FULL,
            interval: 0,
            count: 0,
        };
        assert_eq!(line(md), b"MD0000108000000\n");
        let me = Command::Stream {
            intensity: true,
            range: StepRange {
                start: 44,
                end: 725,
                cluster: 1,
            },
            interval: 2,
            count: 15,
        };
        assert_eq!(line(me), b"ME0044072501215\n");
        let gd = Command::Single {
            intensity: false,
            range: FULL,
        };
        assert_eq!(line(gd), b"GD0000108000\n");
        assert_eq!(line(Command::Time(TimeControl::Read)), b"TM1\n");
        assert_eq!(line(Command::UstState), b"%ST\n");
        assert_eq!(tagged(Command::Version, b"abc"), b"VV;abc\n");
    }

    #[test]
    fn out_of_range_parameters_write_nothing() {
        let mut buf = [0u8; 40];
        let mut w = Writer::new(&mut buf);
        w.put(b"x").unwrap();
        let bad = Command::Stream {
            intensity: false,
            range: FULL,
            interval: 10,
            count: 0,
        };
        let err = bad.emit_line(b"", &mut w).unwrap_err();
        assert!(matches!(err, EmitError::Parameter(p) if p.name == "scan interval"));
        assert_eq!(bad.line_len(b"").unwrap_err().name, "scan interval");
        assert_eq!(w.written(), b"x");
        assert!(Command::Quit.emit_line(&[b'a'; 17], &mut w).is_err());
        assert!(Command::Quit.emit_line(b"a\nb", &mut w).is_err());
        assert!(Command::Quit.line_len(b"a\nb").is_err());
        assert_eq!(w.written(), b"x");
    }

    #[test]
    fn a_short_buffer_writes_nothing() {
        let md = Command::Stream {
            intensity: false,
            range: FULL,
            interval: 0,
            count: 0,
        };
        let mut buf = [0u8; 15];
        let mut w = Writer::new(&mut buf);
        assert!(matches!(
            md.emit_line(b"", &mut w),
            Err(EmitError::BufferFull { .. })
        ));
        assert!(w.is_empty());
        let mut buf = [0u8; 16];
        let mut w = Writer::new(&mut buf);
        md.emit_line(b"", &mut w).unwrap();
        assert_eq!(w.written(), b"MD0000108000000\n");
    }

    #[test]
    fn parses_what_it_emits() {
        let cmds = [
            Command::Empty,
            Command::Stream {
                intensity: true,
                range: FULL,
                interval: 9,
                count: 99,
            },
            Command::Single {
                intensity: true,
                range: FULL,
            },
            Command::LaserOn,
            Command::Quit,
            Command::Reset,
            Command::PartialReset,
            Command::Time(TimeControl::Enter),
            Command::Time(TimeControl::Leave),
            Command::Version,
            Command::Parameters,
            Command::Info,
            Command::UstState,
        ];
        for cmd in cmds {
            let out = tagged(cmd, b"t1");
            let text = out.strip_suffix(b"\n").unwrap();
            let parsed = Command::parse(text, 1080).unwrap();
            assert_eq!(parsed.command, cmd);
            assert_eq!(parsed.tag, b"t1");
        }
    }

    #[test]
    fn refusals_carry_the_sensor_status() {
        let err = |l: &[u8]| Command::parse(l, 1080).unwrap_err();
        assert_eq!(err(b"XX"), CommandError::Undefined);
        assert_eq!(err(b"X"), CommandError::Undefined);
        assert_eq!(err(b"MD00001080"), CommandError::WrongLength);
        assert_eq!(err(b"MDx000108000000"), CommandError::Parameter(1));
        assert_eq!(err(b"MD0000x08000000"), CommandError::Parameter(2));
        assert_eq!(err(b"MD000010800x000"), CommandError::Parameter(3));
        assert_eq!(err(b"MD0000108100000"), CommandError::Parameter(4));
        assert_eq!(err(b"MD0500010000000"), CommandError::Parameter(5));
        assert_eq!(err(b"MD0000108000x00"), CommandError::Parameter(6));
        assert_eq!(err(b"MD000010800000x"), CommandError::Parameter(7));
        assert_eq!(err(b"GD00001081000"), CommandError::WrongLength);
        assert_eq!(err(b"BMX"), CommandError::WrongLength);
        assert_eq!(err(b"TM"), CommandError::WrongLength);
        assert_eq!(err(b"TM7"), CommandError::Parameter(1));
        assert_eq!(err(b"QT;12345678901234567"), CommandError::TagTooLong);
        assert_eq!(err(b"QT;a\x01"), CommandError::TagInvalid);
        assert_eq!(err(b"%SX"), CommandError::Undefined);
        assert_eq!(
            CommandError::Undefined.status().code(),
            *b"0E",
            "unknown commands get 0E"
        );
    }

    #[cfg(feature = "alloc")]
    #[test]
    fn appends_lines() {
        let mut out = b"x".to_vec();
        Command::Quit.emit(&mut out).unwrap();
        Command::Version.emit_tagged(b"abc", &mut out).unwrap();
        let md = Command::Stream {
            intensity: false,
            range: FULL,
            interval: 0,
            count: 0,
        };
        md.emit(&mut out).unwrap();
        assert_eq!(out, b"xQT\nVV;abc\nMD0000108000000\n");
    }

    #[cfg(feature = "alloc")]
    #[test]
    fn refusals_append_nothing() {
        let mut out = b"x".to_vec();
        let bad = Command::Stream {
            intensity: false,
            range: FULL,
            interval: 10,
            count: 0,
        };
        assert_eq!(bad.emit(&mut out).unwrap_err().name, "scan interval");
        assert!(Command::Quit.emit_tagged(&[b'a'; 17], &mut out).is_err());
        assert!(Command::Quit.emit_tagged(b"a\nb", &mut out).is_err());
        assert_eq!(out, b"x");
    }

    #[test]
    fn value_counts() {
        assert_eq!(FULL.values(), 1081);
        let c3 = StepRange { cluster: 3, ..FULL };
        assert_eq!(c3.values(), 361);
        let back = StepRange {
            start: 5,
            end: 4,
            cluster: 1,
        };
        assert_eq!(back.values(), 0);
    }
}
