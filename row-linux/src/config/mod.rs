//! The configuration file of `row-follow drive --config FILE`.
//!
//! TOML; unknown keys are errors; every key outside the device tables has the
//! reference paper's value (or ours, documented in row-core) as its default.
//! `lidar` and `motors` are tables, `imu` and `encoders` are tables or the
//! string `"none"`; with either `"none"` the pipeline is `pl` and
//! [`DriveConfig::warnings`] says so. Units: metres, radians, seconds (times),
//! Hz (rates), except the PPM pulse widths, in microseconds as VESC
//! documentation gives them. `row-linux/config/terrasentia.toml` lists every
//! key with its default.
//!
//! Errors ([`ConfigError`]) are one sentence naming the key (`pid.kp`) or the
//! line at fault; the CLI prints them and exits with code 2.

mod drive;
mod error;
mod schema;

use std::path::Path;

use crate::excerpt::{excerpt, QUOTE_LIMIT};
use row_core::text::shorten_quoted;

pub use drive::{
    DriveConfig, LidarConfig, MotorsConfig, DEFAULT_LIDAR_ADDRESS, DEFAULT_LIDAR_PORT,
};
pub use error::{ConfigError, ConfigWarning};

/// Largest configuration file read, bytes: a complete file with comments is
/// a few kilobytes.
pub const MAX_FILE_BYTES: u64 = 1 << 20;

/// 1-based line of a byte offset in `text`.
fn line_of(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    text.as_bytes()
        .get(..end)
        .map_or(0, |b| b.iter().filter(|c| **c == b'\n').count())
        + 1
}

/// serde names Rust types ("expected f32"); say what to write instead.
fn plain_types(message: &str) -> String {
    let mut m = message.to_string();
    for (rust, plain) in [
        ("expected f32", "expected a number"),
        ("expected u8", "expected a whole number from 0 to 255"),
        ("expected u16", "expected a whole number from 0 to 65535"),
        ("expected u32", "expected a whole number, zero or more"),
        ("expected usize", "expected a whole number, zero or more"),
        ("expected a boolean", "expected true or false"),
    ] {
        if let Some(rest) = m.strip_suffix(rust).map(str::to_string) {
            m = format!("{rest}{plain}");
        }
    }
    m
}

/// The value at dotted `key` (`pid.kp`) as the file writes it, on one line
/// (numbers as written, arrays of them bracketed), if the file has it.
fn written_value(text: &str, key: &str) -> Option<String> {
    let root = toml::de::DeTable::parse(text).ok()?;
    let mut table = root.get_ref();
    let mut parts = key.split('.').peekable();
    while let Some(part) = parts.next() {
        let value = table.iter().find(|(k, _)| k.get_ref() == part)?.1;
        if parts.peek().is_none() {
            return Some(one_line(value.get_ref()));
        }
        table = value.get_ref().as_table()?;
    }
    None
}

fn one_line(value: &toml::de::DeValue<'_>) -> String {
    use toml::de::DeValue;
    match value {
        DeValue::Integer(i) => i.as_str().to_string(),
        DeValue::Float(f) => f.as_str().to_string(),
        DeValue::Boolean(b) => b.to_string(),
        DeValue::Array(items) => {
            let items: Vec<String> = items.iter().map(|v| one_line(v.get_ref())).collect();
            format!("[{}]", items.join(", "))
        }
        other => other.type_str().to_string(),
    }
}

/// Parses and checks a drive configuration.
pub fn parse(text: &str) -> Result<DriveConfig, ConfigError> {
    let root = toml::de::DeTable::parse(text).map_err(|e| ConfigError::Syntax {
        line: e.span().map(|s| line_of(text, s.start)),
        message: shorten_quoted(e.message().trim(), QUOTE_LIMIT).to_string(),
    })?;
    let box_half_width_given = root
        .get_ref()
        .iter()
        .find(|(k, _)| k.get_ref() == "finder")
        .and_then(|(_, finder)| finder.get_ref().as_table())
        .is_some_and(|t| t.iter().any(|(k, _)| k.get_ref() == "box_half_width"));
    let deserializer = toml::Deserializer::from(root);
    let raw: schema::RawDriveConfig =
        serde_path_to_error::deserialize(deserializer).map_err(|e| {
            let key = e.path().to_string();
            let inner = e.into_inner();
            ConfigError::Schema {
                key: if key == "." {
                    String::new()
                } else {
                    excerpt(&key)
                },
                line: inner.span().map(|s| line_of(text, s.start)),
                message: shorten_quoted(&plain_types(inner.message().trim()), QUOTE_LIMIT)
                    .to_string(),
            }
        })?;
    drive::resolve(raw, text, box_half_width_given)
}

/// Reads and parses a configuration file; errors name the file.
pub fn load(path: &Path) -> Result<DriveConfig, ConfigError> {
    let in_file = |error| ConfigError::InFile {
        path: path.to_path_buf(),
        error: Box::new(error),
    };
    let read = |source| ConfigError::Read {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::open(path).map_err(read)?;
    let meta = file.metadata().map_err(read)?;
    if meta.is_dir() {
        return Err(in_file(ConfigError::NotAFile {
            what: "a directory",
        }));
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(in_file(ConfigError::TooBig { bytes: meta.len() }));
    }
    let mut text = String::new();
    // At most one byte more than allowed, in case the file grows meanwhile.
    std::io::Read::read_to_string(
        &mut std::io::Read::take(file, MAX_FILE_BYTES + 1),
        &mut text,
    )
    .map_err(read)?;
    if text.len() as u64 > MAX_FILE_BYTES {
        return Err(in_file(ConfigError::TooBig {
            bytes: text.len() as u64,
        }));
    }
    parse(&text).map_err(in_file)
}
