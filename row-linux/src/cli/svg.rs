//! `--svg`: a picture of a run (placeholder until the plotting lands).

use std::path::Path;

use row_sim::{FieldSpec, RunOptions, RunResult};

use super::CliError;

/// Draws `result` of `spec` to `path`.
pub fn write_run(
    path: &Path,
    _spec: &FieldSpec,
    _options: &RunOptions,
    _result: &RunResult,
) -> Result<(), CliError> {
    Err(CliError::Runtime(format!(
        "cannot draw {}: SVG output is not built yet",
        path.display()
    )))
}
