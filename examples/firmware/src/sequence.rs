//! The embedded input sequence: LiDAR scans with the gyro and wheel-odometry
//! samples between them, in the order they arrived, and its replay through a
//! [`Follower`].
//!
//! This file is compiled twice: into the Cortex-M firmware and into the host's
//! `firmware-sequence` tool (by path), so both sides decode and replay the
//! same bytes with the same code. It needs only `core` and row-core.
//!
//! Layout, little-endian:
//!
//! ```text
//! header  "RFSQ"  version u8 (1)  reserved u8 (0)  beams u16  events u16  scans u16
//! event   tag u8  stamp u32 (microseconds)  payload
//!         'w'  yaw rate   f32, rad/s (positive left)
//!         'v'  speed      f32, m/s
//!         's'  scan       `beams` × u16 ranges in millimetres (0: no return)
//! ```
//!
//! A scan of the UST-10LX (1081 beams) takes 2 167 bytes, a motion sample 9.

use core::fmt;

use row_core::{Follower, InputError, Instant, Scan, Step};

/// First four bytes of a sequence.
pub const MAGIC: [u8; 4] = *b"RFSQ";
/// The layout version this module reads and writes.
pub const VERSION: u8 = 1;
/// Length of the header, bytes.
pub const HEADER_LEN: usize = 12;
/// Tag of a gyro sample.
pub const TAG_YAW_RATE: u8 = b'w';
/// Tag of a wheel-odometry sample.
pub const TAG_SPEED: u8 = b'v';
/// Tag of a scan.
pub const TAG_SCAN: u8 = b's';

/// Why a sequence could not be read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FormatError {
    /// Not a sequence (wrong magic) or a version this code does not read.
    NotASequence,
    /// The bytes end inside the header or an event.
    Truncated,
    /// An event's tag is unknown; its offset in bytes.
    UnknownTag(usize),
    /// The sequence's beam count is not the scan buffer's.
    BeamCount {
        /// Beams in the sequence.
        sequence: usize,
        /// Beams of the scan buffer.
        scan: usize,
    },
    /// Bytes are left after the last announced event.
    TrailingBytes,
}

impl fmt::Display for FormatError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FormatError::NotASequence => f.write_str("not a scan sequence (or another version)"),
            FormatError::Truncated => f.write_str("the sequence ends inside a record"),
            FormatError::UnknownTag(at) => write!(f, "unknown event tag at byte {at}"),
            FormatError::BeamCount { sequence, scan } => {
                write!(f, "the sequence has {sequence} beams, the scan {scan}")
            }
            FormatError::TrailingBytes => f.write_str("bytes after the last event"),
        }
    }
}

/// What the header announces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Header {
    /// Beams per scan.
    pub beams: usize,
    /// Events of every kind.
    pub events: usize,
    /// Scan events among them.
    pub scans: usize,
}

/// One input to the follower.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Event<'a> {
    /// A gyro sample: yaw rate, rad/s, positive left.
    YawRate {
        /// When it was taken.
        stamp: Instant,
        /// Yaw rate, rad/s.
        rad_s: f32,
    },
    /// A wheel-odometry sample: forward speed, m/s.
    Speed {
        /// When it was taken.
        stamp: Instant,
        /// Forward speed, m/s.
        m_s: f32,
    },
    /// A scan: `beams` little-endian u16 ranges in millimetres.
    Scan {
        /// Time of the scan.
        stamp: Instant,
        /// The encoded ranges (2 bytes per beam).
        millimetres: &'a [u8],
    },
}

/// Range in metres of an encoded range in millimetres; 0 (no return) stays
/// 0.0, which no scan believes.
pub fn metres_from_mm(mm: u16) -> f32 {
    f32::from(mm) / 1000.0
}

/// The millimetre code of a range in metres: rounded to the nearest
/// millimetre; no return (NaN, infinite, zero or negative) is 0; a range past
/// 65.534 m is 65 535 (beyond any scan's range limit, so still no return).
pub fn mm_from_metres(r: f32) -> u16 {
    if !(r.is_finite() && r > 0.0) {
        return 0;
    }
    let mm = r * 1000.0 + 0.5;
    if mm >= 65_535.0 {
        u16::MAX
    } else if mm < 1.0 {
        // A positive range below half a millimetre: keep it a (too short)
        // return rather than turning it into "no return".
        1
    } else {
        mm as u16
    }
}

/// Reads the header of `bytes` and returns it with the events after it.
pub fn parse(bytes: &[u8]) -> Result<(Header, Events<'_>), FormatError> {
    let head = bytes.get(..HEADER_LEN).ok_or(FormatError::Truncated)?;
    if head.get(..4) != Some(&MAGIC[..]) || head.get(4) != Some(&VERSION) {
        return Err(FormatError::NotASequence);
    }
    let beams = usize::from(u16_at(head, 6)?);
    let header = Header {
        beams,
        events: usize::from(u16_at(head, 8)?),
        scans: usize::from(u16_at(head, 10)?),
    };
    let rest = bytes.get(HEADER_LEN..).ok_or(FormatError::Truncated)?;
    Ok((
        header,
        Events {
            rest,
            offset: HEADER_LEN,
            beams,
            left: header.events,
        },
    ))
}

fn u16_at(b: &[u8], at: usize) -> Result<u16, FormatError> {
    match b.get(at..at + 2) {
        Some(&[lo, hi]) => Ok(u16::from_le_bytes([lo, hi])),
        _ => Err(FormatError::Truncated),
    }
}

fn u32_at(b: &[u8], at: usize) -> Result<u32, FormatError> {
    match b.get(at..at + 4) {
        Some(&[a, b1, c, d]) => Ok(u32::from_le_bytes([a, b1, c, d])),
        _ => Err(FormatError::Truncated),
    }
}

/// The events of a sequence, in order. After an error it yields nothing more.
#[derive(Clone, Debug)]
pub struct Events<'a> {
    rest: &'a [u8],
    offset: usize,
    beams: usize,
    left: usize,
}

impl<'a> Events<'a> {
    fn take(&mut self) -> Result<Event<'a>, FormatError> {
        let b = self.rest;
        let tag = *b.first().ok_or(FormatError::Truncated)?;
        let stamp = Instant::from_micros(u64::from(u32_at(b, 1)?));
        let (event, len) = match tag {
            TAG_YAW_RATE | TAG_SPEED => {
                let value = f32::from_bits(u32_at(b, 5)?);
                let event = if tag == TAG_YAW_RATE {
                    Event::YawRate {
                        stamp,
                        rad_s: value,
                    }
                } else {
                    Event::Speed { stamp, m_s: value }
                };
                (event, 9)
            }
            TAG_SCAN => {
                let len = 5 + 2 * self.beams;
                let millimetres = b.get(5..len).ok_or(FormatError::Truncated)?;
                (Event::Scan { stamp, millimetres }, len)
            }
            _ => return Err(FormatError::UnknownTag(self.offset)),
        };
        self.rest = b.get(len..).ok_or(FormatError::Truncated)?;
        self.offset += len;
        Ok(event)
    }
}

impl<'a> Iterator for Events<'a> {
    type Item = Result<Event<'a>, FormatError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.left == 0 {
            if self.rest.is_empty() {
                return None;
            }
            self.rest = &[];
            return Some(Err(FormatError::TrailingBytes));
        }
        self.left -= 1;
        let item = self.take();
        if item.is_err() {
            self.left = 0;
            self.rest = &[];
        }
        Some(item)
    }
}

/// Why a replay stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReplayError {
    /// The sequence is malformed.
    Format(FormatError),
    /// The follower refused an input.
    Input(InputError),
}

impl fmt::Display for ReplayError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ReplayError::Format(e) => write!(f, "{e}"),
            ReplayError::Input(e) => write!(f, "the follower refused an input: {e}"),
        }
    }
}

impl From<FormatError> for ReplayError {
    fn from(e: FormatError) -> Self {
        ReplayError::Format(e)
    }
}

impl From<InputError> for ReplayError {
    fn from(e: InputError) -> Self {
        ReplayError::Input(e)
    }
}

/// Decodes the ranges of a scan event into `scan` (metres) and stamps it.
pub fn fill_scan<const N: usize>(
    scan: &mut Scan<N>,
    millimetres: &[u8],
    stamp: Instant,
) -> Result<(), FormatError> {
    if millimetres.len() != 2 * N {
        return Err(FormatError::BeamCount {
            sequence: millimetres.len() / 2,
            scan: N,
        });
    }
    for (r, mm) in scan.raw_mut().iter_mut().zip(millimetres.chunks_exact(2)) {
        let code = match mm {
            &[lo, hi] => u16::from_le_bytes([lo, hi]),
            _ => 0,
        };
        *r = metres_from_mm(code);
    }
    scan.stamp = stamp;
    scan.sensor_stamp = None;
    Ok(())
}

/// Hands one event to `follower` (a scan through the buffer `scan`); returns
/// the step a scan gave.
pub fn feed<const N: usize>(
    follower: &mut Follower<N>,
    scan: &mut Scan<N>,
    event: &Event<'_>,
) -> Result<Option<Step>, ReplayError> {
    match *event {
        Event::YawRate { stamp, rad_s } => follower.on_yaw_rate(stamp, rad_s)?,
        Event::Speed { stamp, m_s } => follower.on_speed(stamp, m_s)?,
        Event::Scan { stamp, millimetres } => {
            fill_scan(scan, millimetres, stamp)?;
            return Ok(Some(follower.on_scan(scan)?));
        }
    }
    Ok(None)
}

/// Writes the line both sides print for scan `index`:
/// `est <index> <stamp µs> <d_left m> <d_right m> <heading rad> <yaw-rate command rad/s>`,
/// each number in the shortest form that reads back to the same `f32`.
pub fn write_estimate<W: fmt::Write>(out: &mut W, index: usize, step: &Step) -> fmt::Result {
    let s = step.report.estimate.state;
    writeln!(
        out,
        "est {index} {} {} {} {} {}",
        step.report.stamp.as_micros(),
        s.d_left,
        s.d_right,
        s.heading,
        step.command.yaw_rate
    )
}
