//! SIGINT/SIGTERM as a flag the main loops poll; SIGUSR1 as the operator's
//! "go on" for `drive`.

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

/// A flag set by SIGUSR1: the operator's "the robot is where it should be, go
/// on" (`kill -USR1 <pid>`, or `systemctl kill -s USR1 row-follow`).
pub fn install_resume() -> Result<Arc<AtomicBool>, CliError> {
    let flag = Arc::new(AtomicBool::new(false));
    signal_hook::flag::register(signal_hook::consts::SIGUSR1, Arc::clone(&flag))
        .map_err(|e| CliError::Runtime(format!("cannot install the signal handler: {e}")))?;
    Ok(flag)
}
