//! A TerraSentia-like robot: 0.54 m × 0.32 m, the LiDAR at the front centre,
//! skid-steer kinematics with first-order motor lag, wheel slip and yaw
//! disturbances from rough ground, and soft spots where one side's wheels
//! sink and lose grip (the `[ground]` table). Its motors are simulated embedded-hal
//! [`SetDutyCycle`] channels, so the navigator drives it through row-hal's
//! real [`PwmDrive`]: the duty becomes a PPM pulse, the pulse a wheel speed
//! ([`PpmMapping::speed_for_pulse`]).

use std::cell::Cell;
use std::rc::Rc;

use embedded_hal::pwm::{ErrorType as PwmErrorType, SetDutyCycle};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use row_hal::{PpmMapping, PwmDrive, SkidSteerMixer};

use crate::field_file::Ground;
use crate::geometry::OrientedBox;
use crate::lidar::SensorPose;

/// Robot length, metres.
pub const LENGTH: f32 = 0.54;
/// Robot width, metres.
pub const WIDTH: f32 = 0.32;
/// Full duty of the simulated PWM channels (1 unit per µs of a 20 ms frame).
pub const MAX_DUTY: u16 = 20_000;

/// One simulated PWM output: the duty written by the drive, read by the motor.
#[derive(Clone, Debug)]
pub struct MotorChannel {
    duty: Rc<Cell<u16>>,
}

impl PwmErrorType for MotorChannel {
    type Error = core::convert::Infallible;
}

impl SetDutyCycle for MotorChannel {
    fn max_duty_cycle(&self) -> u16 {
        MAX_DUTY
    }

    fn set_duty_cycle(&mut self, duty: u16) -> Result<(), Self::Error> {
        self.duty.set(duty.min(MAX_DUTY));
        Ok(())
    }
}

/// The drive the navigator gets.
pub type SimDrive = PwmDrive<MotorChannel, MotorChannel>;

/// Physical parameters of the robot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotParams {
    /// Time constant of the wheel speed following its command, seconds.
    pub motor_lag: f32,
    /// Effective track width of the real robot on this soil, metres (the
    /// mixer's nominal value is 0.40 m; the truth differs a little).
    pub effective_track: f32,
    /// Mean longitudinal slip (fraction of wheel speed lost).
    pub slip_mean: f32,
    /// Standard deviation of the slowly varying slip.
    pub slip_sd: f32,
    /// Standard deviation of the yaw-rate disturbance from bumps, rad/s.
    pub yaw_disturbance_sd: f32,
    /// Correlation time of slip and disturbance, seconds.
    pub disturbance_time: f32,
    /// Soft spots under the wheels (none: no random draw is made for them,
    /// so the physics stream is the same as without).
    pub ground: Ground,
}

impl Default for RobotParams {
    fn default() -> Self {
        RobotParams {
            motor_lag: 0.1,
            effective_track: 0.40,
            slip_mean: 0.03,
            slip_sd: 0.015,
            yaw_disturbance_sd: 0.05,
            disturbance_time: 0.4,
            ground: Ground::default(),
        }
    }
}

/// The robot's state in the world.
#[derive(Clone, Debug)]
pub struct Robot {
    params: RobotParams,
    /// Body centre, world x, metres.
    pub x: f32,
    /// Body centre, world y, metres.
    pub y: f32,
    /// Heading, radians.
    pub yaw: f32,
    wheel: [f32; 2],
    slip_noise: f32,
    yaw_noise: f32,
    yaw_rate: f32,
    speed: f32,
    duty: [Rc<Cell<u16>>; 2],
    ppm: PpmMapping,
    soft: Option<SoftSpot>,
}

/// A soft spot the robot is crossing: which side sinks (0 left, 1 right),
/// the distance still to go over it (metres) and the grip left on that side.
#[derive(Clone, Copy, Debug, PartialEq)]
struct SoftSpot {
    side: usize,
    left_m: f32,
    grip: f32,
}

/// A uniform draw from `[a, b]` (`a` when the range is empty).
fn uniform(rng: &mut ChaCha8Rng, [a, b]: [f32; 2]) -> f32 {
    if b > a {
        rng.random_range(a..=b)
    } else {
        a
    }
}

impl Robot {
    /// A robot at rest with its body centre at `(x, y)` heading `yaw`, and the
    /// drive that commands it.
    pub fn new(params: RobotParams, x: f32, y: f32, yaw: f32) -> (Robot, SimDrive) {
        let ppm = PpmMapping::default();
        let neutral = ppm.neutral_duty(MAX_DUTY);
        let duty = [Rc::new(Cell::new(neutral)), Rc::new(Cell::new(neutral))];
        let drive = PwmDrive::new(
            MotorChannel {
                duty: duty[0].clone(),
            },
            MotorChannel {
                duty: duty[1].clone(),
            },
            SkidSteerMixer::default(),
            ppm,
            ppm,
        );
        let robot = Robot {
            params,
            x,
            y,
            yaw,
            wheel: [0.0; 2],
            slip_noise: 0.0,
            yaw_noise: 0.0,
            yaw_rate: 0.0,
            speed: 0.0,
            duty,
            ppm,
            soft: None,
        };
        (robot, drive)
    }

    /// Carries the robot to a new pose and stops its wheels (an intervention).
    pub fn place(&mut self, x: f32, y: f32, yaw: f32) {
        self.x = x;
        self.y = y;
        self.yaw = yaw;
        self.wheel = [0.0; 2];
        self.yaw_rate = 0.0;
        self.speed = 0.0;
        self.soft = None;
    }

    /// Whether a wheel side is in a soft spot now.
    pub fn in_soft_spot(&self) -> bool {
        self.soft.is_some()
    }

    /// The soft spot under the robot after driving `travel` metres: the one
    /// it is in shrinks, and a new one begins with chance `rate · travel`.
    /// Returns the grip of each side (1: full).
    fn soft_grip(&mut self, travel: f32, rng: &mut ChaCha8Rng) -> [f32; 2] {
        let p = self.params.ground;
        let per_m = 0.01 * p.soft_spots_per_100m;
        if per_m <= 0.0 {
            return [1.0; 2];
        }
        if let Some(spot) = &mut self.soft {
            spot.left_m -= travel;
            if spot.left_m <= 0.0 {
                self.soft = None;
            }
        } else if rng.random::<f32>() < per_m * travel {
            self.soft = Some(SoftSpot {
                side: usize::from(rng.random::<bool>()),
                left_m: uniform(rng, p.soft_spot_length),
                grip: uniform(rng, p.soft_spot_grip),
            });
        }
        let mut grip = [1.0; 2];
        if let Some(spot) = self.soft {
            grip[spot.side] = spot.grip;
        }
        grip
    }

    /// Wheel speed commanded on a side by its PWM channel, m/s.
    fn commanded(&self, side: usize) -> f32 {
        let pulse = self.ppm.pulse_for_duty(self.duty[side].get(), MAX_DUTY);
        self.ppm.speed_for_pulse(pulse)
    }

    /// Advances `dt` seconds. Returns the wheel travel (left, right), metres,
    /// for the encoders.
    pub fn step(&mut self, dt: f32, rng: &mut ChaCha8Rng) -> (f32, f32) {
        let p = self.params;
        let a = (dt / p.motor_lag.max(dt)).min(1.0);
        for side in 0..2 {
            let target = self.commanded(side);
            self.wheel[side] += a * (target - self.wheel[side]);
        }
        // Ornstein–Uhlenbeck processes for slip and yaw bumps.
        let decay = (-dt / p.disturbance_time).exp();
        let kick = (1.0 - decay * decay).sqrt();
        let n1: f32 = StandardNormal.sample(rng);
        let n2: f32 = StandardNormal.sample(rng);
        self.slip_noise = decay * self.slip_noise + kick * n1;
        self.yaw_noise = decay * self.yaw_noise + kick * n2;
        let slip = (p.slip_mean + p.slip_sd * self.slip_noise).clamp(0.0, 0.5);
        let [l, r] = self.wheel;
        let moving = (0.5 * (l.abs() + r.abs())).min(1.0) / 0.7;
        // A sinking side's wheels spin: the encoders count their turns, the
        // ground moves by the grip's share of them.
        let [gl, gr] = self.soft_grip(self.speed.abs() * dt, rng);
        let (gl_speed, gr_speed) = (l * gl, r * gr);
        self.speed = 0.5 * (gl_speed + gr_speed) * (1.0 - slip);
        self.yaw_rate = (gr_speed - gl_speed) / p.effective_track * (1.0 - slip)
            + p.yaw_disturbance_sd * self.yaw_noise * moving.min(1.5);
        let mid = self.yaw + 0.5 * self.yaw_rate * dt;
        self.x += self.speed * mid.cos() * dt;
        self.y += self.speed * mid.sin() * dt;
        self.yaw += self.yaw_rate * dt;
        (l * dt, r * dt)
    }

    /// True yaw rate, rad/s.
    pub fn yaw_rate(&self) -> f32 {
        self.yaw_rate
    }

    /// True ground speed, m/s.
    pub fn speed(&self) -> f32 {
        self.speed
    }

    /// The LiDAR's pose: front centre of the body.
    pub fn lidar_pose(&self) -> SensorPose {
        SensorPose {
            x: self.x + 0.5 * LENGTH * self.yaw.cos(),
            y: self.y + 0.5 * LENGTH * self.yaw.sin(),
            yaw: self.yaw,
        }
    }

    /// Body centre for a LiDAR at `(x, y)` heading `yaw`.
    pub fn centre_for_lidar(x: f32, y: f32, yaw: f32) -> (f32, f32) {
        (x - 0.5 * LENGTH * yaw.cos(), y - 0.5 * LENGTH * yaw.sin())
    }

    /// The footprint.
    pub fn footprint(&self) -> OrientedBox {
        Self::footprint_at(self.x, self.y, self.yaw)
    }

    /// The footprint of a robot centred at `(x, y)` (metres) heading `yaw`
    /// (radians).
    pub fn footprint_at(x: f32, y: f32, yaw: f32) -> OrientedBox {
        OrientedBox {
            cx: x,
            cy: y,
            ux: yaw.cos(),
            uy: yaw.sin(),
            half_length: 0.5 * LENGTH,
            half_width: 0.5 * WIDTH,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use row_core::DriveCommand;
    use row_hal::Drive;

    #[test]
    fn drives_through_pwm_with_lag() {
        let params = RobotParams {
            slip_mean: 0.0,
            slip_sd: 0.0,
            yaw_disturbance_sd: 0.0,
            ..Default::default()
        };
        let (mut robot, mut drive) = Robot::new(params, 0.0, 0.0, 0.0);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        drive.neutral().unwrap();
        robot.step(0.005, &mut rng);
        assert_eq!(robot.speed(), 0.0);
        drive
            .drive(DriveCommand {
                speed: 0.7,
                yaw_rate: 0.0,
            })
            .unwrap();
        robot.step(0.005, &mut rng);
        assert!(
            robot.speed() > 0.0 && robot.speed() < 0.1,
            "lagged: {}",
            robot.speed()
        );
        for _ in 0..200 {
            robot.step(0.005, &mut rng);
        }
        assert!((robot.speed() - 0.7).abs() < 0.005, "{}", robot.speed());
        assert!(robot.y.abs() < 1e-6 && robot.x > 0.6);
        drive
            .drive(DriveCommand {
                speed: 0.7,
                yaw_rate: 0.5,
            })
            .unwrap();
        for _ in 0..200 {
            robot.step(0.005, &mut rng);
        }
        assert!(
            (robot.yaw_rate() - 0.5).abs() < 0.01,
            "{}",
            robot.yaw_rate()
        );
        let l = robot.lidar_pose();
        assert!(((l.x - robot.x).hypot(l.y - robot.y) - 0.27).abs() < 1e-5);
    }

    fn quiet(soft_spots_per_m: f32, grip: [f32; 2]) -> RobotParams {
        RobotParams {
            slip_mean: 0.0,
            slip_sd: 0.0,
            yaw_disturbance_sd: 0.0,
            ground: Ground {
                soft_spots_per_100m: 100.0 * soft_spots_per_m,
                soft_spot_length: [0.5, 0.5],
                soft_spot_grip: grip,
            },
            ..Default::default()
        }
    }

    /// Drives `metres` straight ahead as commanded; returns the robot, the
    /// encoders' travel and the physics stream after it.
    fn drive_straight(params: RobotParams, seconds: f32) -> (Robot, f32, ChaCha8Rng) {
        let (mut robot, mut drive) = Robot::new(params, 0.0, 0.0, 0.0);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        drive
            .drive(DriveCommand {
                speed: 0.7,
                yaw_rate: 0.0,
            })
            .unwrap();
        let mut counted = 0.0;
        for _ in 0..(seconds / 0.005) as usize {
            let (l, r) = robot.step(0.005, &mut rng);
            counted += 0.5 * (l + r);
        }
        (robot, counted, rng)
    }

    /// A stalled side turns the robot toward it while the encoders count
    /// the commanded travel; without soft spots no random draw is made.
    #[test]
    fn soft_spots_turn_the_robot_and_fool_the_encoders() {
        use rand::RngCore;
        let (robot, counted, mut rng) = drive_straight(quiet(0.0, [0.0, 0.0]), 2.0);
        assert!(robot.yaw.abs() < 1e-6 && !robot.in_soft_spot());
        let mut fresh = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..800 {
            // Two normals per step, as without the key.
            let _: f32 = StandardNormal.sample(&mut fresh);
        }
        assert_eq!(rng.next_u64(), fresh.next_u64());
        assert!((robot.x - counted).abs() < 1e-3);
        // Three soft spots a metre, the sinking side stalled: the robot
        // swings off straight and the ground travel falls behind the
        // encoders'.
        let (robot, counted, _) = drive_straight(quiet(3.0, [0.0, 0.0]), 2.0);
        assert!(robot.yaw.abs() > 0.3, "yaw {}", robot.yaw);
        let travel = robot.x.hypot(robot.y);
        assert!(travel < 0.9 * counted, "{travel} of {counted}");
        // Full grip: the spots change nothing.
        let (robot, _, _) = drive_straight(quiet(3.0, [1.0, 1.0]), 2.0);
        assert!(robot.yaw.abs() < 1e-6, "yaw {}", robot.yaw);
    }
}
