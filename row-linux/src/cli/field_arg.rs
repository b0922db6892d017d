//! `--field NAME|FILE`: a built-in scenario or a field file.

use std::path::Path;

use row_sim::{scenario, FieldSpec, SCENARIOS};

use super::CliError;

/// The field a `--field` argument names: a built-in scenario first, else a file.
pub fn resolve(arg: &str) -> Result<FieldSpec, CliError> {
    if let Some(spec) = scenario(arg) {
        return Ok(spec);
    }
    let path = Path::new(arg);
    if !path.exists() {
        return Err(CliError::BadInput(format!(
            "field {arg:?} is neither a built-in scenario ({}) nor an existing file",
            SCENARIOS.join(", ")
        )));
    }
    load_file(path)
}

/// Loads and validates a field file; errors name the file and the key.
pub fn load_file(path: &Path) -> Result<FieldSpec, CliError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        CliError::BadInput(format!("cannot read field file {}: {e}", path.display()))
    })?;
    let spec = FieldSpec::from_toml_str(&text)
        .and_then(|s| s.validate().map(|()| s))
        .map_err(|e| CliError::BadInput(format!("field file {}: {e}", path.display())))?;
    Ok(spec)
}
