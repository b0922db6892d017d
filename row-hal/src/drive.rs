//! The motor side: a drive takes `(v, ω)` commands and can always go neutral.

use embedded_hal::pwm::SetDutyCycle;
use row_core::DriveCommand;

use crate::error::{Error, ErrorKind, ErrorType};
use crate::mixer::{SkidSteerMixer, WheelSpeeds};
use crate::ppm::PpmMapping;

/// Something that moves the robot.
///
/// For driver authors: [`neutral`](Drive::neutral) must put every motor in
/// neutral even if one of them fails, and report the failure afterwards.
pub trait Drive: ErrorType {
    /// Drives with `command`.
    fn drive(&mut self, command: DriveCommand) -> Result<(), Self::Error>;

    /// Stops driving (neutral output).
    fn neutral(&mut self) -> Result<(), Self::Error>;
}

impl<T: Drive + ?Sized> Drive for &mut T {
    fn drive(&mut self, command: DriveCommand) -> Result<(), Self::Error> {
        T::drive(self, command)
    }
    fn neutral(&mut self) -> Result<(), Self::Error> {
        T::neutral(self)
    }
}

/// A failure of one side of a [`PwmDrive`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DriveError<L, R> {
    /// The left channel failed.
    Left(L),
    /// The right channel failed.
    Right(R),
}

impl<L: core::fmt::Debug, R: core::fmt::Debug> Error for DriveError<L, R> {
    fn kind(&self) -> ErrorKind {
        ErrorKind::DeviceFault
    }
}

/// Two PWM channels (left and right motor controllers, VESC PPM input) behind a
/// skid-steer mixer.
#[derive(Debug)]
pub struct PwmDrive<L, R> {
    left: L,
    right: R,
    mixer: SkidSteerMixer,
    left_ppm: PpmMapping,
    right_ppm: PpmMapping,
}

impl<L: SetDutyCycle, R: SetDutyCycle> PwmDrive<L, R> {
    /// A drive over `left` and `right` channels. Nothing is written yet: call
    /// [`Drive::neutral`] at start-up (VESC safe start needs neutral first).
    pub fn new(
        left: L,
        right: R,
        mixer: SkidSteerMixer,
        left_ppm: PpmMapping,
        right_ppm: PpmMapping,
    ) -> Self {
        PwmDrive {
            left,
            right,
            mixer,
            left_ppm,
            right_ppm,
        }
    }

    /// Gives the channels back.
    pub fn release(self) -> (L, R) {
        (self.left, self.right)
    }

    fn write(
        &mut self,
        wheels: WheelSpeeds,
        neutral: bool,
    ) -> Result<(), DriveError<L::Error, R::Error>> {
        let left_max = self.left.max_duty_cycle();
        let right_max = self.right.max_duty_cycle();
        let (ld, rd) = if neutral {
            (
                self.left_ppm.neutral_duty(left_max),
                self.right_ppm.neutral_duty(right_max),
            )
        } else {
            (
                self.left_ppm.duty(wheels.left, left_max),
                self.right_ppm.duty(wheels.right, right_max),
            )
        };
        // Both sides are always written, so a failing left channel cannot keep the
        // right one driving.
        let l = self.left.set_duty_cycle(ld).map_err(DriveError::Left);
        let r = self.right.set_duty_cycle(rd).map_err(DriveError::Right);
        l.and(r)
    }
}

impl<L: SetDutyCycle, R: SetDutyCycle> ErrorType for PwmDrive<L, R> {
    type Error = DriveError<L::Error, R::Error>;
}

impl<L: SetDutyCycle, R: SetDutyCycle> Drive for PwmDrive<L, R> {
    fn drive(&mut self, command: DriveCommand) -> Result<(), Self::Error> {
        let wheels = self.mixer.mix(command);
        self.write(wheels, false)
    }

    fn neutral(&mut self) -> Result<(), Self::Error> {
        self.write(WheelSpeeds::default(), true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use embedded_hal_mock::eh1::pwm::{Mock, Transaction as T};
    use embedded_hal_mock::eh1::MockError;

    /// A drive on the two mock channels with the default mixer and mappings.
    fn default_drive(left: Mock, right: Mock) -> PwmDrive<Mock, Mock> {
        PwmDrive::new(
            left,
            right,
            SkidSteerMixer::default(),
            PpmMapping::default(),
            PpmMapping::default(),
        )
    }

    #[test]
    fn forward_and_neutral_duties() {
        // Full duty 20 000 = 20 ms → 1 unit per µs.
        let left = Mock::new(&[
            T::max_duty_cycle(20_000),
            T::set_duty_cycle(1783), // 0.7 - 0.5·0.1·0.4 = 0.68 m/s → 1500 + 0.68/1.2·500
            T::max_duty_cycle(20_000),
            T::set_duty_cycle(1500),
        ]);
        let right = Mock::new(&[
            T::max_duty_cycle(20_000),
            T::set_duty_cycle(1800), // 0.72 m/s → 1800
            T::max_duty_cycle(20_000),
            T::set_duty_cycle(1500),
        ]);
        let mut drive = default_drive(left, right);
        drive
            .drive(DriveCommand {
                speed: 0.7,
                yaw_rate: 0.1,
            })
            .unwrap();
        drive.neutral().unwrap();
        let (mut l, mut r) = drive.release();
        l.done();
        r.done();
    }

    #[test]
    fn neutral_reaches_the_right_side_even_if_the_left_fails() {
        let left = Mock::new(&[
            T::max_duty_cycle(20_000),
            T::set_duty_cycle(1500).with_error(MockError::Io(std::io::ErrorKind::Other)),
        ]);
        let right = Mock::new(&[T::max_duty_cycle(20_000), T::set_duty_cycle(1500)]);
        let mut drive = default_drive(left, right);
        let err = drive.neutral().unwrap_err();
        assert!(matches!(err, DriveError::Left(_)));
        assert_eq!(err.kind(), ErrorKind::DeviceFault);
        let (mut l, mut r) = drive.release();
        l.done();
        r.done();
    }
}
