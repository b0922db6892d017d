//! The node's inputs and output as row-hal devices, so that every message
//! reaches the pilot through the Navigator and its safety rules exactly as
//! the robot's own devices do: a LiDAR whose scans are the mapped
//! `/scan` messages, a gyro of `/imu/data`, wheel odometry of `/odom`, and
//! a drive that keeps the command for `/cmd_vel`. A message the node
//! refused (malformed) is the device's error ([`ErrorKind::Corrupt`]) at
//! the next poll: the Navigator stops.

use std::collections::VecDeque;

use row_core::{DriveCommand, Scan, UST10LX_BEAMS};
use row_hal::{Drive, ErrorKind, ErrorType, Gyro, Lidar, Sample, WheelOdometry};

/// Most samples queued between polls (older ones are dropped).
const MAX_QUEUED: usize = 64;

/// Scans from `/scan`.
pub struct TopicLidar {
    pending: Option<Box<Scan<UST10LX_BEAMS>>>,
    spare: Box<Scan<UST10LX_BEAMS>>,
    refused: bool,
}

impl Default for TopicLidar {
    fn default() -> Self {
        TopicLidar {
            pending: None,
            spare: Box::new(Scan::default()),
            refused: false,
        }
    }
}

impl TopicLidar {
    /// A buffer to map the next scan into.
    pub fn buffer(&mut self) -> &mut Scan<UST10LX_BEAMS> {
        &mut self.spare
    }

    /// The buffer's scan is ready for the next poll.
    pub fn deliver(&mut self) {
        let next = std::mem::replace(&mut self.spare, Box::new(Scan::default()));
        self.pending = Some(next);
    }

    /// The last message was refused: an error at the next poll.
    pub fn refuse(&mut self) {
        self.pending = None;
        self.refused = true;
    }
}

impl ErrorType for TopicLidar {
    type Error = ErrorKind;
}

impl Lidar<UST10LX_BEAMS> for TopicLidar {
    fn poll_scan(&mut self, scan: &mut Scan<UST10LX_BEAMS>) -> Result<bool, ErrorKind> {
        if std::mem::take(&mut self.refused) {
            return Err(ErrorKind::Corrupt);
        }
        match self.pending.take() {
            Some(s) => {
                scan.clone_from(&s);
                self.spare = s;
                Ok(true)
            }
            None => Ok(false),
        }
    }
}

/// Samples from a topic (the gyro's yaw rate in rad/s, or the forward
/// speed in m/s); a refused message is an error in its place.
#[derive(Default)]
pub struct TopicSamples {
    queue: VecDeque<Result<Sample, ErrorKind>>,
}

impl TopicSamples {
    /// Queues a sample.
    pub fn push(&mut self, sample: Sample) {
        self.push_result(Ok(sample));
    }

    /// Queues a refusal.
    pub fn refuse(&mut self) {
        self.push_result(Err(ErrorKind::Corrupt));
    }

    fn push_result(&mut self, r: Result<Sample, ErrorKind>) {
        if self.queue.len() >= MAX_QUEUED {
            self.queue.pop_front();
        }
        self.queue.push_back(r);
    }

    fn next(&mut self) -> Result<Option<Sample>, ErrorKind> {
        self.queue.pop_front().transpose()
    }
}

impl ErrorType for TopicSamples {
    type Error = ErrorKind;
}

impl Gyro for TopicSamples {
    fn poll_yaw_rate(&mut self) -> Result<Option<Sample>, ErrorKind> {
        self.next()
    }
}

/// `/odom`'s forward speeds.
#[derive(Default)]
pub struct TopicOdometry(pub TopicSamples);

impl ErrorType for TopicOdometry {
    type Error = ErrorKind;
}

impl WheelOdometry for TopicOdometry {
    fn poll_speed(&mut self) -> Result<Option<Sample>, ErrorKind> {
        self.0.next()
    }
}

/// Keeps the Navigator's command for `/cmd_vel` (`STOP` after neutral).
#[derive(Default)]
pub struct TwistDrive {
    /// The last command.
    pub command: DriveCommand,
}

impl ErrorType for TwistDrive {
    type Error = core::convert::Infallible;
}

impl Drive for TwistDrive {
    fn drive(&mut self, command: DriveCommand) -> Result<(), Self::Error> {
        self.command = command;
        Ok(())
    }

    fn neutral(&mut self) -> Result<(), Self::Error> {
        self.command = DriveCommand::STOP;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use row_core::Instant;

    #[test]
    fn a_refusal_is_an_error_once_and_samples_keep_their_order() {
        let mut lidar = TopicLidar::default();
        let mut scan = Scan::default();
        assert_eq!(lidar.poll_scan(&mut scan), Ok(false));
        lidar.buffer().stamp = Instant::from_millis(7);
        lidar.deliver();
        lidar.refuse();
        assert_eq!(lidar.poll_scan(&mut scan), Err(ErrorKind::Corrupt));
        assert_eq!(lidar.poll_scan(&mut scan), Ok(false));
        lidar.buffer().stamp = Instant::from_millis(9);
        lidar.deliver();
        assert_eq!(lidar.poll_scan(&mut scan), Ok(true));
        assert_eq!(scan.stamp, Instant::from_millis(9));

        let mut g = TopicSamples::default();
        let s = |ms| Sample {
            stamp: Instant::from_millis(ms),
            value: 0.1,
        };
        g.push(s(1));
        g.refuse();
        g.push(s(2));
        assert_eq!(g.poll_yaw_rate(), Ok(Some(s(1))));
        assert_eq!(g.poll_yaw_rate(), Err(ErrorKind::Corrupt));
        assert_eq!(g.poll_yaw_rate(), Ok(Some(s(2))));
        assert_eq!(g.poll_yaw_rate(), Ok(None));
    }
}
