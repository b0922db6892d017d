//! [`Replayer`]: runs a named pipeline on replayed inputs exactly as row-hal's
//! Navigator feeds the follower (gyro and odometry samples as they come, a
//! scan at a time, a reset where the recording has one), so a recording of a
//! run replays to the same estimates, bit for bit.

use row_core::{ConfigError, Follower, FollowerConfig, PipelineName, Step, UST10LX_BEAMS};

use super::reader::ReplayInput;

/// What a replay refused, for the summary.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ReplayRefusals {
    /// Scans not newer than the previous one (the follower skips them).
    pub stale_scans: u64,
    /// Non-finite gyro or odometry samples.
    pub bad_samples: u64,
}

/// A follower fed from a recording.
#[derive(Clone, Debug)]
pub struct Replayer {
    follower: Follower<UST10LX_BEAMS>,
    refusals: ReplayRefusals,
}

impl Replayer {
    /// The follower of `pipeline` with `config`.
    pub fn new(pipeline: PipelineName, config: &FollowerConfig) -> Result<Self, ConfigError> {
        Ok(Replayer {
            follower: Follower::for_pipeline(pipeline, config)?,
            refusals: ReplayRefusals::default(),
        })
    }

    /// Feeds one input; a scan gives the follower's step.
    pub fn feed(&mut self, input: &ReplayInput) -> Option<Step> {
        match input {
            ReplayInput::Scan(scan) => match self.follower.on_scan(scan) {
                Ok(step) => Some(step),
                Err(_) => {
                    self.refusals.stale_scans += 1;
                    None
                }
            },
            ReplayInput::YawRate(s) => {
                if self.follower.on_yaw_rate(s.stamp, s.value).is_err() {
                    self.refusals.bad_samples += 1;
                }
                None
            }
            ReplayInput::Speed(s) => {
                if self.follower.on_speed(s.stamp, s.value).is_err() {
                    self.refusals.bad_samples += 1;
                }
                None
            }
            ReplayInput::Reset(_) => {
                self.follower.reset();
                None
            }
        }
    }

    /// What was refused so far.
    pub fn refusals(&self) -> ReplayRefusals {
        self.refusals
    }
}
