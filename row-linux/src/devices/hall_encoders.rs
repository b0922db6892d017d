//! Hall-effect wheel encoders as [`row_hal::WheelOdometry`], from GPIO edge
//! events (`gpiocdev`, Linux GPIO character device, uAPI v2).
//!
//! Each encoder line gives one edge per magnet passing its sensor; the kernel
//! stamps each edge (`CLOCK_MONOTONIC`, the same clock as
//! [`MonotonicClock`]) and can debounce it. Speed comes from the intervals
//! between ticks ([`TickSpeed`], pure and tested with synthetic time stamps):
//! distance per tick × ticks / time spanned, bounded above by one tick's
//! distance over the time since the last tick (so the speed decays while the
//! wheel slows down) and zero once no tick has come for the timeout.
//!
//! # Direction
//!
//! A single hall line per wheel gives no direction. The sign is taken from the
//! wheel's commanded speed ([`HallEncoders::set_command`] after every drive
//! command): forward while commanded forward, backward while commanded
//! backward, and, while commanded neutral, the last direction (a coasting wheel
//! keeps turning the way it went). A wheel pushed against its command (sliding
//! backwards downhill while commanded forward) is reported with the wrong sign;
//! row following drives forward only, where this does not arise.
//!
//! The odometry emits a sample every `sample_period_us` whether or not a tick
//! came, so a robot standing still reports 0 m/s rather than falling silent
//! (which the [`Navigator`](row_hal::Navigator) treats as a dead sensor).

use std::fmt;
use std::path::PathBuf;
use std::time::Duration;

use gpiocdev::line::{Bias, EdgeDetection, EventClock, Offset};
use gpiocdev::Request;
use row_core::{DriveCommand, Instant};
use row_hal::{ErrorKind, ErrorType, Sample, SkidSteerMixer, WheelOdometry};

use super::clock::{Clock, MonotonicClock};

/// Most ticks a [`TickSpeed`] averages over.
pub const MAX_WINDOW: usize = 16;

/// How ticks become a wheel speed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickConfig {
    /// Counted edges per wheel revolution (magnets × edges counted per magnet).
    pub ticks_per_rev: u32,
    /// Wheel radius, metres.
    pub wheel_radius: f32,
    /// No tick for this long → speed 0, microseconds. At 0.1 m/s with 90
    /// ticks a revolution of a 0.1 m wheel a tick comes every 70 ms.
    pub timeout_us: u64,
    /// Ticks closer than this to the previous one are bounces, microseconds
    /// (on top of the kernel's debounce).
    pub min_interval_us: u64,
    /// Ticks averaged, 2..=[`MAX_WINDOW`] (the speed uses `window - 1`
    /// intervals).
    pub window: usize,
}

impl Default for TickConfig {
    fn default() -> Self {
        TickConfig {
            ticks_per_rev: 90,
            wheel_radius: 0.1,
            timeout_us: 250_000,
            min_interval_us: 500,
            window: 4,
        }
    }
}

impl TickConfig {
    /// Ground distance of one tick, metres.
    pub fn metres_per_tick(&self) -> f32 {
        if self.ticks_per_rev == 0 {
            return 0.0;
        }
        core::f32::consts::TAU * self.wheel_radius / self.ticks_per_rev as f32
    }
}

/// One wheel's speed from its tick time stamps. Pure; no I/O.
#[derive(Clone, Debug)]
pub struct TickSpeed {
    config: TickConfig,
    metres_per_tick: f32,
    /// Tick times, microseconds, oldest first within `len`.
    ticks: [u64; MAX_WINDOW],
    len: usize,
}

impl TickSpeed {
    /// No ticks yet.
    pub fn new(config: TickConfig) -> Self {
        let window = config.window.clamp(2, MAX_WINDOW);
        TickSpeed {
            config: TickConfig { window, ..config },
            metres_per_tick: config.metres_per_tick(),
            ticks: [0; MAX_WINDOW],
            len: 0,
        }
    }

    /// Forgets every tick.
    pub fn reset(&mut self) {
        self.len = 0;
    }

    fn last(&self) -> Option<u64> {
        self.len
            .checked_sub(1)
            .and_then(|i| self.ticks.get(i))
            .copied()
    }

    /// A tick at `at`. Returns false if refused as a bounce or out of order.
    pub fn on_tick(&mut self, at: Instant) -> bool {
        let t = at.as_micros();
        if let Some(last) = self.last() {
            if t < last || t - last < self.config.min_interval_us {
                return false;
            }
            if t - last > self.config.timeout_us {
                // The wheel stood still in between: that interval says nothing
                // about the current speed.
                self.len = 0;
            }
        }
        if self.len == self.config.window {
            self.ticks.copy_within(1..self.len, 0);
            self.len -= 1;
        }
        if let Some(slot) = self.ticks.get_mut(self.len) {
            *slot = t;
            self.len += 1;
        }
        true
    }

    /// Wheel speed magnitude at `now`, m/s (never negative).
    pub fn speed(&self, now: Instant) -> f32 {
        let (Some(first), Some(last)) = (self.ticks.first().copied(), self.last()) else {
            return 0.0;
        };
        let now = now.as_micros().max(last);
        let since_last = now - last;
        if self.len < 2 || since_last > self.config.timeout_us || last <= first {
            return 0.0;
        }
        let intervals = (self.len - 1) as f32;
        let span_s = (last - first) as f32 * 1e-6;
        let speed = intervals * self.metres_per_tick / span_s;
        // No tick for longer than a tick takes at that speed: the wheel is
        // slowing down, and can be no faster than one tick over that time.
        let bound = if since_last > 0 {
            self.metres_per_tick / (since_last as f32 * 1e-6)
        } else {
            f32::INFINITY
        };
        speed.min(bound)
    }
}

/// Which side of the robot a wheel is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// Left.
    Left,
    /// Right.
    Right,
}

/// The robot's forward speed from every wheel's ticks and the commanded
/// directions. Pure; no I/O.
#[derive(Clone, Debug)]
pub struct TickOdometry {
    wheels: Vec<(Side, TickSpeed)>,
    mixer: SkidSteerMixer,
    left_sign: f32,
    right_sign: f32,
}

impl TickOdometry {
    /// Wheels on `sides` (one entry per wheel), all with `config`; `mixer`
    /// turns drive commands into each side's direction.
    pub fn new(sides: &[Side], config: TickConfig, mixer: SkidSteerMixer) -> Self {
        TickOdometry {
            wheels: sides.iter().map(|s| (*s, TickSpeed::new(config))).collect(),
            mixer,
            left_sign: 1.0,
            right_sign: 1.0,
        }
    }

    /// A tick of wheel `index` (in the order given to [`new`](Self::new)).
    /// Unknown indices are ignored.
    pub fn on_tick(&mut self, index: usize, at: Instant) -> bool {
        self.wheels
            .get_mut(index)
            .is_some_and(|(_, w)| w.on_tick(at))
    }

    /// The drive command now in force: sets each side's direction. A side
    /// commanded to (near) zero keeps its last direction.
    pub fn set_command(&mut self, command: DriveCommand) {
        let wheels = self.mixer.mix(command);
        const STILL: f32 = 1e-3;
        if wheels.left.abs() > STILL {
            self.left_sign = wheels.left.signum();
        }
        if wheels.right.abs() > STILL {
            self.right_sign = wheels.right.signum();
        }
    }

    /// Signed speed of one side at `now` (mean of its wheels), m/s, or `None`
    /// if the side has no wheel.
    pub fn side_speed(&self, side: Side, now: Instant) -> Option<f32> {
        let sign = match side {
            Side::Left => self.left_sign,
            Side::Right => self.right_sign,
        };
        let (sum, n) = self
            .wheels
            .iter()
            .filter(|(s, _)| *s == side)
            .fold((0.0f32, 0u32), |(sum, n), (_, w)| {
                (sum + w.speed(now), n + 1)
            });
        (n > 0).then(|| sign * sum / n as f32)
    }

    /// Forward speed at `now`, m/s: the mean of the sides that have wheels.
    pub fn speed(&self, now: Instant) -> f32 {
        match (
            self.side_speed(Side::Left, now),
            self.side_speed(Side::Right, now),
        ) {
            (Some(l), Some(r)) => 0.5 * (l + r),
            (Some(v), None) | (None, Some(v)) => v,
            (None, None) => 0.0,
        }
    }

    /// Forgets every tick (directions are kept).
    pub fn reset(&mut self) {
        for (_, w) in &mut self.wheels {
            w.reset();
        }
    }
}

/// Which edges of the hall signal count as ticks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TickEdge {
    /// Low to high.
    Rising,
    /// High to low (open-collector sensors pull low when a magnet passes).
    Falling,
    /// Both: twice the ticks per magnet (`ticks_per_rev` must count both).
    Both,
}

/// Where the encoders are wired and how to read them.
#[derive(Clone, Debug, PartialEq)]
pub struct HallEncoderConfig {
    /// The GPIO character device (`/dev/gpiochip0` on a Pi 4; the header is
    /// `/dev/gpiochip4` on early Pi 5 kernels, `/dev/gpiochip0` on later ones).
    pub chip: PathBuf,
    /// Line offsets (BCM GPIO numbers on a Pi) of the left wheels' sensors.
    pub left_lines: Vec<u32>,
    /// Line offsets of the right wheels' sensors.
    pub right_lines: Vec<u32>,
    /// Edges counted.
    pub edge: TickEdge,
    /// Enable the SoC's pull-up (open-collector sensors without one).
    pub pull_up: bool,
    /// Kernel debounce period, microseconds (0: none).
    pub debounce_us: u32,
    /// Tick-to-speed parameters.
    pub ticks: TickConfig,
    /// A sample is emitted every this many microseconds (20 000: 50 Hz).
    pub sample_period_us: u64,
    /// Turns drive commands into wheel directions.
    pub mixer: SkidSteerMixer,
}

impl Default for HallEncoderConfig {
    fn default() -> Self {
        HallEncoderConfig {
            chip: PathBuf::from("/dev/gpiochip0"),
            left_lines: vec![17],
            right_lines: vec![27],
            edge: TickEdge::Rising,
            pull_up: false,
            debounce_us: 200,
            ticks: TickConfig::default(),
            sample_period_us: 20_000,
            mixer: SkidSteerMixer::default(),
        }
    }
}

/// A GPIO failure of the encoders.
#[derive(Debug)]
#[non_exhaustive]
pub enum HallEncoderError {
    /// No line was configured, or one line twice.
    BadLines(&'static str),
    /// Requesting the lines failed (chip missing, lines busy, no permission).
    Request {
        /// The chip.
        chip: PathBuf,
        /// Why.
        source: gpiocdev::Error,
    },
    /// Reading edge events failed.
    Read {
        /// The chip.
        chip: PathBuf,
        /// Why.
        source: gpiocdev::Error,
    },
}

impl fmt::Display for HallEncoderError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            HallEncoderError::BadLines(why) => write!(f, "encoder lines: {why}"),
            HallEncoderError::Request { chip, source } => write!(
                f,
                "cannot request the encoder lines on {}: {source}",
                chip.display()
            ),
            HallEncoderError::Read { chip, source } => write!(
                f,
                "cannot read encoder edges from {}: {source}",
                chip.display()
            ),
        }
    }
}

impl std::error::Error for HallEncoderError {}

impl row_hal::Error for HallEncoderError {
    fn kind(&self) -> ErrorKind {
        match self {
            HallEncoderError::Request { .. } | HallEncoderError::Read { .. } => {
                ErrorKind::Disconnected
            }
            HallEncoderError::BadLines(_) => ErrorKind::Other,
        }
    }
}

/// Most edge events handled per poll (a floating line cannot stall the loop).
const MAX_EVENTS_PER_POLL: usize = 256;

/// Hall encoders on GPIO lines.
#[derive(Debug)]
pub struct HallEncoders {
    request: Request,
    chip: PathBuf,
    /// Line offset of each wheel, in [`TickOdometry`] index order.
    offsets: Vec<Offset>,
    model: TickOdometry,
    clock: MonotonicClock,
    sample_period_us: u64,
    last_sample: Option<Instant>,
}

impl HallEncoders {
    /// Requests the lines as inputs with edge detection, kernel debounce and
    /// `CLOCK_MONOTONIC` event stamps.
    pub fn open(config: &HallEncoderConfig) -> Result<Self, HallEncoderError> {
        let mut sides = Vec::new();
        let mut offsets = Vec::new();
        for (side, lines) in [
            (Side::Left, &config.left_lines),
            (Side::Right, &config.right_lines),
        ] {
            for &line in lines {
                if offsets.contains(&line) {
                    return Err(HallEncoderError::BadLines("a line is listed twice"));
                }
                offsets.push(line);
                sides.push(side);
            }
        }
        if offsets.is_empty() {
            return Err(HallEncoderError::BadLines("no encoder line configured"));
        }
        let edge = match config.edge {
            TickEdge::Rising => EdgeDetection::RisingEdge,
            TickEdge::Falling => EdgeDetection::FallingEdge,
            TickEdge::Both => EdgeDetection::BothEdges,
        };
        let mut builder = Request::builder();
        builder
            .on_chip(&config.chip)
            .with_consumer("row-follow-encoders")
            .with_lines(&offsets)
            .as_input()
            .with_edge_detection(edge)
            .with_event_clock(EventClock::Monotonic);
        if config.pull_up {
            builder.with_bias(Bias::PullUp);
        }
        if config.debounce_us > 0 {
            builder.with_debounce_period(Duration::from_micros(u64::from(config.debounce_us)));
        }
        let request = builder
            .request()
            .map_err(|source| HallEncoderError::Request {
                chip: config.chip.clone(),
                source,
            })?;
        Ok(HallEncoders {
            request,
            chip: config.chip.clone(),
            offsets,
            model: TickOdometry::new(&sides, config.ticks, config.mixer),
            clock: MonotonicClock,
            sample_period_us: config.sample_period_us,
            last_sample: None,
        })
    }

    /// The drive command now in force (call after every drive command, e.g.
    /// with [`Tick::command`](row_hal::Tick)): gives the wheels their
    /// direction.
    pub fn set_command(&mut self, command: DriveCommand) {
        self.model.set_command(command);
    }

    /// The tick-to-speed model.
    pub fn model(&self) -> &TickOdometry {
        &self.model
    }

    fn drain_events(&mut self) -> Result<(), HallEncoderError> {
        let read_error = |chip: &PathBuf, source| HallEncoderError::Read {
            chip: chip.clone(),
            source,
        };
        for _ in 0..MAX_EVENTS_PER_POLL {
            if !self
                .request
                .has_edge_event()
                .map_err(|e| read_error(&self.chip, e))?
            {
                break;
            }
            let event = self
                .request
                .read_edge_event()
                .map_err(|e| read_error(&self.chip, e))?;
            if let Some(index) = self.offsets.iter().position(|o| *o == event.offset) {
                self.model
                    .on_tick(index, MonotonicClock::from_nanos(event.timestamp_ns));
            }
        }
        Ok(())
    }
}

impl ErrorType for HallEncoders {
    type Error = HallEncoderError;
}

impl WheelOdometry for HallEncoders {
    fn poll_speed(&mut self) -> Result<Option<Sample>, Self::Error> {
        self.drain_events()?;
        let now = self.clock.now();
        if let Some(last) = self.last_sample {
            if now
                .micros_since(last)
                .is_some_and(|age| age < self.sample_period_us)
            {
                return Ok(None);
            }
        }
        self.last_sample = Some(now);
        Ok(Some(Sample {
            stamp: now,
            value: self.model.speed(now),
        }))
    }
}
