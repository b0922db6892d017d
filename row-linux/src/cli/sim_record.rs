//! `sim --record FILE.mcap`: the simulator's run hooks into an MCAP recorder,
//! in the order the navigator consumed its inputs, so that `replay` of the
//! file reproduces the run's estimates.

use row_core::{Instant, RowState, Scan, UST10LX_BEAMS};
use row_hal::{Sample, Tick};
use row_sim::{InterventionEvent, RunHooks, TruthSample};

use crate::record::{GroundTruth, RecordError, Recorder};

/// Records a simulated run. The first write error is kept and reported by
/// [`finish`](SimRecorder::finish); the run itself is never disturbed.
pub struct SimRecorder {
    recorder: Recorder,
    error: Option<RecordError>,
}

impl SimRecorder {
    /// Records into `recorder`.
    pub fn new(recorder: Recorder) -> Self {
        SimRecorder {
            recorder,
            error: None,
        }
    }

    fn keep(&mut self, result: Result<(), RecordError>) {
        if let Err(e) = result {
            self.error.get_or_insert(e);
        }
    }

    /// Closes the file (summary, index); the first error of the run if any.
    pub fn finish(self) -> Result<crate::record::RecordingStats, RecordError> {
        let stats = self.recorder.finish()?;
        match self.error {
            Some(e) => Err(e),
            None => Ok(stats),
        }
    }
}

impl RunHooks for SimRecorder {
    fn on_scan(&mut self, stamp: Instant, scan: &Scan<UST10LX_BEAMS>) {
        let r = self.recorder.scan(stamp, scan);
        self.keep(r);
    }

    fn on_yaw_rate(&mut self, stamp: Instant, rad_s: f32) {
        let r = self.recorder.imu(
            stamp,
            Sample {
                stamp,
                value: rad_s,
            },
        );
        self.keep(r);
    }

    fn on_speed(&mut self, stamp: Instant, m_s: f32) {
        let r = self.recorder.odom(stamp, Sample { stamp, value: m_s });
        self.keep(r);
    }

    fn on_tick(&mut self, stamp: Instant, tick: &Tick) {
        if let Some(step) = &tick.step {
            let r = self.recorder.estimate(stamp, &step.report);
            self.keep(r);
        }
        let r = self.recorder.cmd(stamp, tick.command);
        self.keep(r);
    }

    fn on_truth(&mut self, stamp: Instant, t: &TruthSample) {
        let truth = GroundTruth {
            state: RowState {
                d_left: t.d_left,
                d_right: t.d_right,
                heading: t.heading,
            },
            x: t.x,
            y: t.y,
            yaw: t.yaw,
        };
        let r = self.recorder.truth(stamp, stamp, &truth);
        self.keep(r);
    }

    fn on_intervention(&mut self, event: &InterventionEvent) {
        // The run resets the navigator right after: the replay must too.
        let now = Instant::from_micros((event.time_s * 1e6).max(0.0) as u64);
        let r = self.recorder.reset(now);
        self.keep(r);
    }
}
