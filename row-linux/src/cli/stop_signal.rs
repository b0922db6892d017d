//! SIGINT/SIGTERM as a flag the main loops poll.

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use super::CliError;

/// A flag set by SIGINT or SIGTERM.
pub fn install() -> Result<Arc<AtomicBool>, CliError> {
    let flag = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, Arc::clone(&flag))
            .map_err(|e| CliError::Runtime(format!("cannot install the signal handler: {e}")))?;
    }
    Ok(flag)
}
