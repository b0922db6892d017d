//! `--field NAME|FILE`: a built-in scenario or a field file.

use std::io::Read;
use std::path::Path;

use row_sim::{field_suite, scenario, FieldSpec, FreTask, SCENARIOS};

use super::CliError;
use crate::excerpt::excerpt;

/// Largest field file read, bytes: every key of a field file with comments
/// fits in a few kilobytes, and a thousand gaps in well under a megabyte.
pub const MAX_FIELD_FILE_BYTES: u64 = 1 << 20;

/// The field a `--field` argument names: a built-in scenario first, else a file.
pub fn resolve(arg: &str) -> Result<FieldSpec, CliError> {
    if let Some(spec) = scenario(arg) {
        return Ok(spec);
    }
    if let Some(spec) = field_suite().into_iter().find(|s| s.name == arg) {
        return Ok(spec);
    }
    if let Some(task) = FreTask::from_name(arg) {
        return Ok(task.spec());
    }
    let path = Path::new(arg);
    if !path.exists() {
        return Err(CliError::BadInput(format!(
            "field {:?} is neither a built-in scenario ({}) nor an existing file",
            excerpt(arg),
            SCENARIOS.join(", ")
        )));
    }
    load_file(path)
}

/// Loads and validates a field file; errors name the file and the key.
pub fn load_file(path: &Path) -> Result<FieldSpec, CliError> {
    let unreadable = |e: std::io::Error| {
        CliError::BadInput(format!("cannot read field file {}: {e}", path.display()))
    };
    let file = std::fs::File::open(path).map_err(unreadable)?;
    let meta = file.metadata().map_err(unreadable)?;
    if meta.is_dir() {
        return Err(CliError::BadInput(format!(
            "field file {} is a directory, not a field file (TOML)",
            path.display()
        )));
    }
    let too_big = |bytes: u64| {
        CliError::BadInput(format!(
            "field file {} is {bytes} bytes long, more than the {MAX_FIELD_FILE_BYTES} bytes a field file may have",
            path.display()
        ))
    };
    if meta.len() > MAX_FIELD_FILE_BYTES {
        return Err(too_big(meta.len()));
    }
    let mut text = String::new();
    // At most one byte more than allowed, in case the file grows meanwhile.
    file.take(MAX_FIELD_FILE_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(unreadable)?;
    if text.len() as u64 > MAX_FIELD_FILE_BYTES {
        return Err(too_big(text.len() as u64));
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    FieldSpec::from_toml_str_in(&text, dir)
        .map_err(|e| CliError::BadInput(format!("field file {}: {e}", path.display())))
}
