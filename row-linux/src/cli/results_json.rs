//! The `{"results": [...]}` document of `sim` and `trial`.

use std::path::Path;

use row_sim::RunResult;
use serde::Serialize;

use super::output::Out;
use super::CliError;

#[derive(Serialize)]
struct Document<'a> {
    results: &'a [RunResult],
}

/// Writes `results` to `path` (`-` for stdout; a closed stdout is quietly
/// skipped) as the results document.
/// Per-scan traces are left out; they belong in recordings and pictures.
pub fn write(path: &Path, results: &[RunResult]) -> Result<(), CliError> {
    let lean: Vec<RunResult> = results
        .iter()
        .map(|r| RunResult {
            trace: None,
            ..r.clone()
        })
        .collect();
    let json = serde_json::to_string_pretty(&Document { results: &lean })
        .map_err(|e| CliError::Runtime(format!("cannot encode results: {e}")))?;
    if path == Path::new("-") {
        let mut out = Out::stdout();
        out.line(json)?;
        return out.flush();
    }
    std::fs::write(path, json + "\n")
        .map_err(|e| CliError::Runtime(format!("cannot write {}: {e}", path.display())))
}

/// Where the human-readable report goes: stdout, or stderr when the JSON
/// document itself is written to stdout (`--json -`), so the two never mix.
pub fn human_output(json: Option<&Path>) -> Out<Box<dyn std::io::Write>> {
    Out::boxed(json == Some(Path::new("-")))
}
