//! Typed errors of the SCIP codec: framing, characters, checksums, content,
//! and a command parameter that cannot be written.

use crate::status::StatusError;

/// Why a reply's bytes were rejected. Every variant names what was wrong, so a
/// bad reply is reported, never guessed at.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum DecodeError {
    /// The bytes end before the reply does (the last line has no LF).
    Truncated,
    /// The reply's lines end without the empty line that terminates every reply.
    MissingTerminator,
    /// Bytes follow the empty terminator line (more than one reply was given).
    TrailingBytes,
    /// The reply is the lone LF a sensor sends for a bare LF command; it has
    /// no echo and no status. Not a fault on the wire; callers skip it.
    Empty,
    /// The reply has an echo but no status line.
    MissingStatus,
    /// A character is not valid where it stands (e.g. not in `'0'..='o'` in
    /// encoded data, or a control character inside a line).
    BadChar(u8),
    /// A line's checksum character does not match its bytes.
    BadChecksum {
        /// Line number within the reply, 0 being the echo.
        line: usize,
        /// Checksum computed from the line's bytes.
        expected: u8,
        /// Checksum character received.
        got: u8,
    },
    /// A field or line has the wrong length.
    BadLength {
        /// Expected length, bytes.
        expected: usize,
        /// Length received, bytes.
        got: usize,
    },
    /// A data line is longer than the 64 characters plus checksum SCIP allows.
    LineTooLong {
        /// Line number within the reply, 0 being the echo.
        line: usize,
        /// Length of the line without its LF, bytes.
        len: usize,
    },
    /// A reply of this kind has no time stamp line where one must be.
    MissingTimestamp,
    /// The encoded data do not split into whole values (a value is cut short).
    PartialValue {
        /// Characters left over after the last whole value.
        extra: usize,
    },
    /// The number of values does not match what the echo asked for, or the
    /// buffer given to receive them.
    WrongValueCount {
        /// Values expected.
        expected: usize,
        /// Values present.
        got: usize,
    },
    /// The echo is not the command this reply was expected to answer.
    UnexpectedEcho,
    /// The status is an error or not the one this reply kind needs.
    Status(StatusError),
    /// A `KEY:VALUE;c` line has no `:` or no `;`.
    BadKeyValue {
        /// Line number within the reply, 0 being the echo.
        line: usize,
    },
    /// A parameter reply lacks a key it must have.
    MissingKey(&'static str),
    /// A parameter that must be a decimal number is not one.
    BadNumber(&'static str),
    /// The parameters are inconsistent (e.g. `AMIN > AMAX`, `ARES == 0`).
    BadParameters,
}

impl core::fmt::Display for DecodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            DecodeError::Truncated => f.write_str("reply truncated (last line has no LF)"),
            DecodeError::MissingTerminator => f.write_str("reply lacks its empty terminator line"),
            DecodeError::TrailingBytes => f.write_str("bytes after the reply's terminator"),
            DecodeError::Empty => f.write_str("empty reply (answer to a bare LF)"),
            DecodeError::MissingStatus => f.write_str("reply has no status line"),
            DecodeError::BadChar(c) => write!(f, "invalid character 0x{c:02x}"),
            DecodeError::BadChecksum {
                line,
                expected,
                got,
            } => write!(
                f,
                "checksum mismatch on line {line}: expected 0x{expected:02x}, got 0x{got:02x}"
            ),
            DecodeError::BadLength { expected, got } => {
                write!(f, "wrong length: expected {expected} bytes, got {got}")
            }
            DecodeError::LineTooLong { line, len } => {
                write!(f, "line {line} is {len} bytes long (at most 65 allowed)")
            }
            DecodeError::MissingTimestamp => f.write_str("reply has no time stamp line"),
            DecodeError::PartialValue { extra } => {
                write!(f, "encoded data end {extra} characters into a value")
            }
            DecodeError::WrongValueCount { expected, got } => {
                write!(f, "expected {expected} values, got {got}")
            }
            DecodeError::UnexpectedEcho => f.write_str("echo does not match the command sent"),
            DecodeError::Status(s) => write!(f, "sensor status: {s}"),
            DecodeError::BadKeyValue { line } => {
                write!(f, "line {line} is not a KEY:VALUE;c line")
            }
            DecodeError::MissingKey(k) => write!(f, "parameter {k} missing"),
            DecodeError::BadNumber(k) => write!(f, "parameter {k} is not a decimal number"),
            DecodeError::BadParameters => f.write_str("sensor parameters are inconsistent"),
        }
    }
}

impl core::error::Error for DecodeError {}

impl DecodeError {
    /// True for errors of the bytes on the wire (framing, characters,
    /// checksums), as opposed to a well-formed reply with unwanted content.
    pub fn is_corruption(&self) -> bool {
        matches!(
            self,
            DecodeError::Truncated
                | DecodeError::MissingTerminator
                | DecodeError::TrailingBytes
                | DecodeError::MissingStatus
                | DecodeError::BadChar(_)
                | DecodeError::BadChecksum { .. }
                | DecodeError::BadLength { .. }
                | DecodeError::LineTooLong { .. }
                | DecodeError::MissingTimestamp
                | DecodeError::PartialValue { .. }
                | DecodeError::BadKeyValue { .. }
        )
    }
}

/// A parameter of a command does not fit its fixed decimal width, so the
/// command cannot be written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ParameterOutOfRange {
    /// Name of the parameter.
    pub name: &'static str,
    /// Its value.
    pub value: u32,
}

impl core::fmt::Display for ParameterOutOfRange {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "command parameter {} = {} is out of range",
            self.name, self.value
        )
    }
}

impl core::error::Error for ParameterOutOfRange {}
