//! What can be wrong with a drive configuration, and what is worth a warning.

use std::fmt;
use std::path::PathBuf;

use row_core::PipelineName;

/// A configuration that cannot be used. [`Display`](fmt::Display) is one
/// sentence naming the key (dotted, as in the file) or the line at fault.
#[derive(Debug)]
#[non_exhaustive]
pub enum ConfigError {
    /// The file could not be read.
    Read {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The text is not TOML.
    Syntax {
        /// 1-based line of the error, if known.
        line: Option<usize>,
        /// What the TOML parser says.
        message: String,
    },
    /// The TOML does not fit the schema: unknown key, wrong type, missing key.
    Schema {
        /// Dotted key path (`lidar.rate`); empty for the top level.
        key: String,
        /// 1-based line of the error, if known.
        line: Option<usize>,
        /// What does not fit.
        message: String,
    },
    /// A value is out of range or inconsistent with another.
    Invalid {
        /// Dotted key path.
        key: String,
        /// What is wrong, e.g. `must be above zero (got -1)`.
        message: String,
    },
    /// The path names something other than a file (a directory).
    NotAFile {
        /// What it is instead (`a directory`).
        what: &'static str,
    },
    /// The file is larger than any configuration (see
    /// [`MAX_FILE_BYTES`](super::MAX_FILE_BYTES)).
    TooBig {
        /// Its size, bytes.
        bytes: u64,
    },
    /// An error in a named file.
    InFile {
        /// The file.
        path: PathBuf,
        /// The error.
        error: Box<ConfigError>,
    },
}

impl ConfigError {
    /// An out-of-range value.
    pub fn invalid(key: impl Into<String>, message: impl Into<String>) -> Self {
        ConfigError::Invalid {
            key: key.into(),
            message: message.into(),
        }
    }

    /// The dotted key at fault, if the error names one.
    pub fn key(&self) -> Option<&str> {
        match self {
            ConfigError::Schema { key, .. } | ConfigError::Invalid { key, .. } => Some(key),
            ConfigError::InFile { error, .. } => error.key(),
            _ => None,
        }
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ConfigError::Read { path, source } => {
                write!(f, "cannot read config file {}: {source}", path.display())
            }
            ConfigError::Syntax { line, message } => match line {
                Some(l) => write!(f, "line {l}: not valid TOML: {message}"),
                None => write!(f, "not valid TOML: {message}"),
            },
            ConfigError::Schema { key, line, message } => {
                if key.is_empty() {
                    f.write_str("at the top level")?;
                } else {
                    write!(f, "key `{key}`")?;
                }
                if let Some(l) = line {
                    write!(f, " (line {l})")?;
                }
                write!(f, ": {message}")
            }
            ConfigError::Invalid { key, message } => write!(f, "key `{key}` {message}"),
            ConfigError::NotAFile { what } => {
                write!(f, "is {what}, not a configuration file (TOML)")
            }
            ConfigError::TooBig { bytes } => write!(
                f,
                "is {bytes} bytes long, more than the {} bytes a configuration may have",
                super::MAX_FILE_BYTES
            ),
            ConfigError::InFile { path, error } => write!(f, "{}: {error}", path.display()),
        }
    }
}

impl std::error::Error for ConfigError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ConfigError::Read { source, .. } => Some(source),
            ConfigError::InFile { error, .. } => Some(error.as_ref()),
            _ => None,
        }
    }
}

/// Something the configuration made the program do differently from what
/// it says, for the caller to print.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ConfigWarning {
    /// The pipeline asked for needs a gyro and wheel odometry; with one of
    /// them `none` its fallback runs instead.
    PipelineFallback {
        /// The pipeline the file asked for (or the default).
        wanted: PipelineName,
        /// The pipeline that runs.
        fallback: PipelineName,
        /// The missing device's key (`imu`, `encoders` or `imu and encoders`).
        missing: &'static str,
    },
    /// `[field]` is given but a motion sensor is `none`: the field layer
    /// measures the lane's length and steers its turns on wheel odometry and
    /// the gyro, so without them it never finds a row end and only follows
    /// the first lane.
    FieldWithoutMotion {
        /// The missing device's key (`imu`, `encoders` or `imu and encoders`).
        missing: &'static str,
    },
}

impl fmt::Display for ConfigWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ConfigWarning::PipelineFallback {
                wanted,
                fallback,
                missing,
            } => write!(
                f,
                "{missing} set to \"none\": the {wanted} pipeline needs a gyro and wheel odometry, running {fallback} instead"
            ),
            ConfigWarning::FieldWithoutMotion { missing } => write!(
                f,
                "{missing} set to \"none\": [field] needs a gyro and wheel odometry to find the row ends and turn, so only the first lane is followed"
            ),
        }
    }
}
