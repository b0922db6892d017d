//! `row-follow neutral --config FILE`: writes the neutral pulse (1.5 ms by
//! default) to both motor outputs and exits.
//!
//! For after a crash or a `kill -9` of `drive`, which leave the outputs at
//! their last pulse: the systemd unit runs it after every exit of the
//! service. A channel already running at the configured period gets the
//! neutral pulse written directly (no gap in the pulses); one that is not
//! set up yet is opened as `drive` opens it (export, period, neutral,
//! enable). Both outputs are always tried, even if the first one fails.

use std::path::PathBuf;

use crate::config;
use crate::devices::{SysfsPwm, SysfsPwmConfig};

use super::output::note;
use super::CliError;

/// Arguments of `neutral`.
#[derive(clap::Args, Debug)]
pub struct NeutralArgs {
    /// Drive configuration (TOML): the motor outputs are taken from it.
    #[arg(long, value_name = "FILE")]
    pub config: PathBuf,
}

fn read_number(path: &std::path::Path) -> Option<u64> {
    std::fs::read_to_string(path).ok()?.trim().parse().ok()
}

/// Writes the neutral pulse to one channel and enables it; the pulse it then
/// holds, ns.
pub fn neutral_channel(c: &SysfsPwmConfig) -> Result<u64, String> {
    let dir = c.channel_dir();
    let duty = dir.join("duty_cycle");
    let running = read_number(&dir.join("period")) == Some(u64::from(c.period_ns));
    if running && c.neutral_ns <= c.period_ns {
        std::fs::write(&duty, c.neutral_ns.to_string())
            .map_err(|e| format!("cannot write {}: {e}", duty.display()))?;
        let enable = dir.join("enable");
        std::fs::write(&enable, "1")
            .map_err(|e| format!("cannot write {}: {e}", enable.display()))?;
    } else {
        // Not set up yet: open writes the period and neutral; dropping it
        // writes neutral again.
        let pwm = SysfsPwm::open(c).map_err(|e| e.to_string())?;
        drop(pwm);
    }
    read_number(&duty).ok_or_else(|| format!("cannot read back {}", duty.display()))
}

/// Runs `neutral`.
pub fn run(args: &NeutralArgs) -> Result<(), CliError> {
    let cfg = config::load(&args.config).map_err(|e| CliError::BadInput(e.to_string()))?;
    let mut failures = Vec::new();
    for (side, c) in [("left", &cfg.motors.left), ("right", &cfg.motors.right)] {
        match neutral_channel(c) {
            Ok(ns) if ns == u64::from(c.neutral_ns) => note(format_args!(
                "{side} output {} at neutral ({:.3} ms)",
                c.channel_dir().display(),
                ns as f64 * 1e-6
            )),
            Ok(ns) => failures.push(format!(
                "{side} output {} holds {ns} ns, not neutral",
                c.channel_dir().display()
            )),
            Err(e) => failures.push(format!("{side} output: {e}")),
        }
    }
    if failures.is_empty() {
        Ok(())
    } else {
        Err(CliError::Runtime(failures.join("; ")))
    }
}
