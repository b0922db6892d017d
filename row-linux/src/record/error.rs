//! Errors of recording and replaying, each a sentence for the user.

use std::fmt;

/// Writing a recording failed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum RecordError {
    /// The file could not be created or written.
    Io(String),
    /// The MCAP writer refused (its message).
    Mcap(String),
}

impl fmt::Display for RecordError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RecordError::Io(m) => write!(f, "cannot write the recording: {m}"),
            RecordError::Mcap(m) => write!(f, "cannot write the recording as MCAP: {m}"),
        }
    }
}

impl std::error::Error for RecordError {}

impl From<mcap::McapError> for RecordError {
    fn from(e: mcap::McapError) -> Self {
        match e {
            mcap::McapError::Io(io) => RecordError::Io(io.to_string()),
            other => RecordError::Mcap(other.to_string()),
        }
    }
}

/// A recording could not be replayed. Every case but [`ReplayError::Io`] is
/// bad input (the file, not the machine, is at fault).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ReplayError {
    /// Reading the file failed.
    Io(String),
    /// The file is not MCAP, or a record in it is corrupt.
    Corrupt(String),
    /// The file starts as MCAP but ends without its summary and end magic:
    /// cut short (a power cut, a full disk, a killed recorder).
    Truncated {
        /// Its size, bytes.
        size: u64,
    },
    /// A required topic is not in the file.
    MissingTopic {
        /// The topic asked for.
        topic: String,
        /// What it is needed for (`scans`, `gyro`, `odometry`).
        role: &'static str,
        /// The topics the file has.
        available: Vec<String>,
    },
    /// A topic's schema or message encoding is not the one expected.
    WrongSchema {
        /// The topic.
        topic: String,
        /// The type expected.
        expected: &'static str,
        /// What the file declares (schema name and message encoding).
        found: String,
    },
    /// A message could not be decoded.
    BadMessage {
        /// The topic.
        topic: String,
        /// Its log time, nanoseconds.
        log_time: u64,
        /// Why.
        reason: String,
    },
    /// A scan's geometry cannot be mapped onto the row finder's beams.
    Geometry {
        /// The topic.
        topic: String,
        /// Why.
        reason: String,
    },
}

impl fmt::Display for ReplayError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ReplayError::Io(m) => write!(f, "cannot read the recording: {m}"),
            ReplayError::Corrupt(m) => {
                write!(f, "the recording is not a complete MCAP file ({m})")
            }
            ReplayError::Truncated { size } => write!(
                f,
                "the recording is cut short: it ends at byte {size} without the MCAP summary and end magic"
            ),
            ReplayError::MissingTopic {
                topic,
                role,
                available,
            } => {
                let list = if available.is_empty() {
                    "none".to_owned()
                } else {
                    available.join(", ")
                };
                write!(
                    f,
                    "the recording has no topic {topic} for {role} (topics in it: {list})"
                )
            }
            ReplayError::WrongSchema {
                topic,
                expected,
                found,
            } => write!(
                f,
                "topic {topic} holds {found}, not {expected} in cdr encoding"
            ),
            ReplayError::BadMessage {
                topic,
                log_time,
                reason,
            } => write!(
                f,
                "a message on {topic} at log time {log_time} ns cannot be decoded: {reason}"
            ),
            ReplayError::Geometry { topic, reason } => {
                write!(f, "the scans on {topic} cannot be used: {reason}")
            }
        }
    }
}

impl std::error::Error for ReplayError {}
