//! Recording taps: row-hal device wrappers that hand every scan and sample
//! the [`Navigator`](row_hal::Navigator) takes from a device to a shared
//! [`Recorder`], in the order the follower consumes them.
//!
//! The drive loop wraps its devices in these and, after each
//! `Navigator::poll`, records the tick's command and report
//! ([`record_tick`]); nothing else changes. A recording failure never
//! disturbs the devices: the recorder keeps its first error and
//! [`Recorder::finish`] returns it.

use std::cell::RefCell;
use std::io::{Seek, Write};
use std::rc::Rc;

use row_core::{Instant, Scan};
use row_hal::{ErrorType, Gyro, Lidar, Sample, Tick, WheelOdometry};

use super::recorder::Recorder;

/// A recorder shared between the taps and the loop.
pub type SharedRecorder<W> = Rc<RefCell<Recorder<W>>>;

/// A LiDAR whose scans are recorded (log time: the scan's stamp).
pub struct RecordingLidar<L, W: Write + Seek> {
    /// The wrapped device.
    pub inner: L,
    recorder: SharedRecorder<W>,
}

/// A gyro whose samples are recorded (log time: the sample's stamp).
pub struct RecordingGyro<G, W: Write + Seek> {
    /// The wrapped device.
    pub inner: G,
    recorder: SharedRecorder<W>,
}

/// Wheel odometry whose samples are recorded (log time: the sample's stamp).
pub struct RecordingOdometry<O, W: Write + Seek> {
    /// The wrapped device.
    pub inner: O,
    recorder: SharedRecorder<W>,
}

impl<L, W: Write + Seek> RecordingLidar<L, W> {
    /// Wraps `inner`.
    pub fn new(inner: L, recorder: SharedRecorder<W>) -> Self {
        RecordingLidar { inner, recorder }
    }
}

impl<G, W: Write + Seek> RecordingGyro<G, W> {
    /// Wraps `inner`.
    pub fn new(inner: G, recorder: SharedRecorder<W>) -> Self {
        RecordingGyro { inner, recorder }
    }
}

impl<O, W: Write + Seek> RecordingOdometry<O, W> {
    /// Wraps `inner`.
    pub fn new(inner: O, recorder: SharedRecorder<W>) -> Self {
        RecordingOdometry { inner, recorder }
    }
}

impl<L: ErrorType, W: Write + Seek> ErrorType for RecordingLidar<L, W> {
    type Error = L::Error;
}

impl<G: ErrorType, W: Write + Seek> ErrorType for RecordingGyro<G, W> {
    type Error = G::Error;
}

impl<O: ErrorType, W: Write + Seek> ErrorType for RecordingOdometry<O, W> {
    type Error = O::Error;
}

impl<const N: usize, L: Lidar<N>, W: Write + Seek> Lidar<N> for RecordingLidar<L, W> {
    fn poll_scan(&mut self, scan: &mut Scan<N>) -> Result<bool, Self::Error> {
        let ready = self.inner.poll_scan(scan)?;
        if ready {
            // A failed write is kept by the recorder for `finish`.
            let _ = self.recorder.borrow_mut().scan(scan.stamp, scan);
        }
        Ok(ready)
    }
}

impl<G: Gyro, W: Write + Seek> Gyro for RecordingGyro<G, W> {
    fn poll_yaw_rate(&mut self) -> Result<Option<Sample>, Self::Error> {
        let sample = self.inner.poll_yaw_rate()?;
        if let Some(s) = sample {
            let _ = self.recorder.borrow_mut().imu(s.stamp, s);
        }
        Ok(sample)
    }

    fn is_present(&self) -> bool {
        self.inner.is_present()
    }
}

impl<O: WheelOdometry, W: Write + Seek> WheelOdometry for RecordingOdometry<O, W> {
    fn poll_speed(&mut self) -> Result<Option<Sample>, Self::Error> {
        let sample = self.inner.poll_speed()?;
        if let Some(s) = sample {
            let _ = self.recorder.borrow_mut().odom(s.stamp, s);
        }
        Ok(sample)
    }

    fn is_present(&self) -> bool {
        self.inner.is_present()
    }
}

/// Records what one `Navigator::poll` at `now` produced: the follower's
/// report for a new scan (with its transforms) and the command sent.
pub fn record_tick<W: Write + Seek>(recorder: &SharedRecorder<W>, now: Instant, tick: &Tick) {
    let mut r = recorder.borrow_mut();
    let _ = r.field_state(now, tick.stopped, tick.state.of_field());
    if let Some(step) = &tick.step {
        let _ = r.estimate(now, &step.report);
        let _ = r.cmd(now, tick.command);
    }
}
