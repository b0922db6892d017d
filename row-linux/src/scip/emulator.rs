//! A virtual UST-10LX: a SCIP 2.0 server over TCP that answers like the
//! sensor, so that this crate's client and other Hokuyo client libraries can
//! run against a simulation.
//!
//! - Serves one client at a time; when it disconnects, accepts the next.
//! - Scans come from a [`ScanSource`] at the scan rate (40 Hz by default),
//!   stamped with a 24-bit millisecond clock that starts at
//!   [`EmulatorConfig::stamp_offset_ms`] when the server starts.
//! - Answers the start-up sequence of a real sensor: a bare LF (an empty
//!   line back), `QT`, `RS`, `RT`, `BM` (`00`, or `02` if the laser is already
//!   on), `PP`/`VV`/`II`/`%ST`, `TM0`/`TM1`/`TM2` (`02`/`03`/`04` on mode
//!   conflicts, `01` for another control code), `GD`/`GE` (`10` if the laser
//!   is off), `MD`/`ME` (a `00` acknowledgement, then one `99` scan every
//!   `interval + 1` scans with the remaining count in the echo; count `00`
//!   streams until `QT`; the laser goes off after the last scan).
//! - Malformed commands get the status the SCIP 2.0 specification lists
//!   (see [`CommandError`](super::command::CommandError)): `0E` unknown
//!   command, `0C` wrong parameter length, `01`–`07` faulty parameter, `0G`/`0H`
//!   bad string tag. Choices the specification leaves open, made here: in
//!   time-adjust mode `BM`, `MD`/`ME` and `GD`/`GE` are refused with `0B`;
//!   the laser and time-adjust state reset when a client disconnects; a
//!   return outside DMIN..DMAX is sent as [`NO_RETURN_MM`]; the `%ST` reply
//!   is one `STAT` line (its real keys are not published).
//! - [`Faults`] inject errors for tests: a wrong checksum, a truncated line,
//!   an unstable (`0M`) scan, or the connection closed in the middle of a scan.
//!
//! Stop it with [`EmulatorHandle::stop`] or by dropping the handle.

use std::io::{self, ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::command::{Command, StepRange, TimeControl};
use super::emit::{emit_echo, emit_end, emit_scan, emit_simple_reply, emit_status, emit_timestamp};
use super::params::{SensorInfo, SensorParams, UstState, VersionInfo};
use super::status::{CommandFault, Status, StatusError};

/// Range code sent for a step with no return (mm). Some drivers report that a
/// UST-10LX sends 65533 for "no return"; any value outside DMIN..DMAX reads as
/// no return, so clients do not depend on the exact code.
pub const NO_RETURN_MM: u32 = 65_533;

/// Where the emulator's scans come from: something row-sim can implement.
pub trait ScanSource: Send {
    /// Fills `ranges_m` with one scan: one range per step `AMIN..=AMAX`, in
    /// metres; NaN, infinities or values outside DMIN..DMAX mean no return.
    /// `stamp_ms` is the sensor time of the scan (24 bits, ms).
    fn next_scan(&mut self, ranges_m: &mut [f32], stamp_ms: u32);

    /// Fills `out` with the intensities (no unit, 18 bits at most) of the
    /// scan just made, for `ME`/`GE`. By default: 0 for no return, else a
    /// value falling off with range.
    fn intensities(&mut self, ranges_m: &[f32], out: &mut [u32]) {
        for (o, r) in out.iter_mut().zip(ranges_m) {
            *o = if r.is_finite() && *r > 0.0 {
                // Saturating float-to-int cast; a rough 1/r fall-off.
                (4000.0 / (1.0 + r)) as u32
            } else {
                0
            };
        }
    }
}

/// A static, deterministic test pattern: a function of the step and the
/// scan's time stamp, so a test can recompute what was served.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TestPattern;

impl TestPattern {
    /// The range of `step` in the scan stamped `stamp_ms`, mm, or `None` for
    /// no return (every 97th step). Values lie in 500..9500 mm.
    pub fn range_mm(step: usize, stamp_ms: u32) -> Option<u32> {
        if step % 97 == 96 {
            return None;
        }
        let s = (step as u64).wrapping_mul(37) + u64::from(stamp_ms);
        // Below 9000, so it fits in a u32.
        Some(500 + (s % 9000) as u32)
    }

    /// The whole scan stamped `stamp_ms`, metres (NaN for no return).
    pub fn fill(out: &mut [f32], stamp_ms: u32) {
        for (step, o) in out.iter_mut().enumerate() {
            *o = Self::range_mm(step, stamp_ms).map_or(f32::NAN, |mm| mm as f32 * 1e-3);
        }
    }
}

impl ScanSource for TestPattern {
    fn next_scan(&mut self, ranges_m: &mut [f32], stamp_ms: u32) {
        Self::fill(ranges_m, stamp_ms);
    }
}

/// Errors injected into streamed scans, for tests. Each field is a period
/// counted over all streamed scans of the server's life (scan 1, 2, …): 0
/// never, `n` every `n`th scan. When several hit the same scan, the first in
/// this list wins.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Faults {
    /// Send half the scan, then close the connection.
    pub close_mid_scan_every: u32,
    /// Send status `0M` (unstable) instead of the scan.
    pub unstable_every: u32,
    /// Cut 10 characters out of the first data line (its checksum kept).
    pub truncate_line_every: u32,
    /// Change the checksum character of the first data line.
    pub corrupt_checksum_every: u32,
}

/// Settings of the emulator.
#[derive(Clone, Debug, PartialEq)]
pub struct EmulatorConfig {
    /// Address to listen on, e.g. `127.0.0.1:0` (any free port) or
    /// `0.0.0.0:10940` (the sensor's port).
    pub listen: SocketAddr,
    /// Scans per second (40 for a UST-10LX).
    pub scan_rate_hz: f64,
    /// What `PP` reports; also the steps and range limits served.
    pub params: SensorParams,
    /// What `VV` reports.
    pub version: VersionInfo,
    /// Sensor clock at start-up, ms (to test the 24-bit wrap).
    pub stamp_offset_ms: u32,
    /// Injected errors.
    pub faults: Faults,
    /// Longest a write to a client may block before the client is dropped.
    pub write_timeout: Duration,
}

impl EmulatorConfig {
    /// A UST-10LX at 40 Hz listening on `listen`, without faults.
    pub fn new(listen: SocketAddr) -> Self {
        EmulatorConfig {
            listen,
            scan_rate_hz: 40.0,
            params: SensorParams::ust10lx(),
            version: VersionInfo {
                vendor: "Hokuyo Automatic Co., Ltd.".to_owned(),
                product: "SOKUIKI Sensor UST-10LX".to_owned(),
                firmware: "rowfollow emulator".to_owned(),
                protocol: "SCIP 2.0".to_owned(),
                serial: "H0000000".to_owned(),
            },
            stamp_offset_ms: 0,
            faults: Faults::default(),
            write_timeout: Duration::from_secs(1),
        }
    }
}

/// A running emulator. Dropping it stops the server and joins its thread.
#[derive(Debug)]
pub struct EmulatorHandle {
    addr: SocketAddr,
    stop: Arc<AtomicBool>,
    counters: Arc<Counters>,
    thread: Option<JoinHandle<()>>,
}

#[derive(Debug, Default)]
struct Counters {
    scans: AtomicU64,
    connections: AtomicU64,
}

impl EmulatorHandle {
    /// The address the server listens on (with the real port if 0 was asked).
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// Streamed scans sent so far (faulty ones included).
    pub fn scans_served(&self) -> u64 {
        self.counters.scans.load(Ordering::Relaxed)
    }

    /// Client connections accepted so far.
    pub fn connections(&self) -> u64 {
        self.counters.connections.load(Ordering::Relaxed)
    }

    /// Stops the server: closes the client connection and the listener, and
    /// waits (at most a few tens of ms) for the thread to end.
    pub fn stop(mut self) {
        self.shutdown();
    }

    fn shutdown(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            // A panic in the server thread has already been reported; there
            // is nothing more to do with it here.
            let _ = t.join();
        }
    }
}

impl Drop for EmulatorHandle {
    fn drop(&mut self) {
        self.shutdown();
    }
}

/// How often the idle server looks for a new client or a stop request.
const POLL: Duration = Duration::from_millis(5);

/// Starts an emulator serving `source` with `config`; returns once it
/// listens.
pub fn start<S: ScanSource + 'static>(
    config: EmulatorConfig,
    source: S,
) -> io::Result<EmulatorHandle> {
    if !(config.scan_rate_hz.is_finite() && config.scan_rate_hz > 0.0) {
        return Err(io::Error::new(
            ErrorKind::InvalidInput,
            "scan rate must be a positive number of Hz",
        ));
    }
    let listener = TcpListener::bind(config.listen)?;
    listener.set_nonblocking(true)?;
    let addr = listener.local_addr()?;
    let stop = Arc::new(AtomicBool::new(false));
    let counters = Arc::new(Counters::default());
    let mut server = Server::new(config, Box::new(source), stop.clone(), counters.clone());
    let thread = std::thread::Builder::new()
        .name("scip-emulator".to_owned())
        .spawn(move || server.run(&listener))?;
    Ok(EmulatorHandle {
        addr,
        stop,
        counters,
        thread: Some(thread),
    })
}

/// An `MD`/`ME` in progress.
#[derive(Clone, Debug)]
struct Stream {
    intensity: bool,
    range: StepRange,
    interval: u8,
    /// Scans still to send; `None` streams forever.
    remaining: Option<u8>,
    /// Scans to skip before the next one is sent.
    skip: u8,
    /// The echo up to (not including) the count: code and 11 digits.
    echo_head: Vec<u8>,
    /// `;tag` as received, or empty.
    echo_tail: Vec<u8>,
}

/// Per-connection sensor state.
#[derive(Debug, Default)]
struct Session {
    laser_on: bool,
    time_adjust: bool,
    stream: Option<Stream>,
    /// A CR ended the last line; a LF right after it belongs to it.
    after_cr: bool,
}

struct Server {
    config: EmulatorConfig,
    source: Box<dyn ScanSource>,
    stop: Arc<AtomicBool>,
    counters: Arc<Counters>,
    started: Instant,
    period: Duration,
    /// Buffers reused for every scan: ranges per step (m), intensities.
    ranges: Vec<f32>,
    intensities: Vec<u32>,
    out: Vec<u8>,
    echo: Vec<u8>,
    /// Per-value buffers for `ME`/`GE` replies.
    value_ranges: Vec<u32>,
    value_intensities: Vec<u32>,
}

/// What the connection loop does after handling input or a scan.
enum Next {
    Continue,
    Close,
}

impl Server {
    fn new(
        config: EmulatorConfig,
        source: Box<dyn ScanSource>,
        stop: Arc<AtomicBool>,
        counters: Arc<Counters>,
    ) -> Self {
        let steps = config.params.steps();
        let period = Duration::from_secs_f64(1.0 / config.scan_rate_hz);
        Server {
            config,
            source,
            stop,
            counters,
            started: Instant::now(),
            period,
            ranges: vec![f32::NAN; steps],
            intensities: vec![0; steps],
            out: Vec::with_capacity(16 * 1024),
            echo: Vec::with_capacity(32),
            value_ranges: Vec::with_capacity(steps),
            value_intensities: Vec::with_capacity(steps),
        }
    }

    fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    fn run(&mut self, listener: &TcpListener) {
        while !self.stopped() {
            match listener.accept() {
                Ok((stream, _)) => {
                    self.counters.connections.fetch_add(1, Ordering::Relaxed);
                    // Errors only end this client's session.
                    let _ = self.serve(stream);
                }
                Err(_) => std::thread::sleep(POLL),
            }
        }
    }

    /// Sensor clock now, ms, 24 bits.
    fn stamp_ms(&self) -> u32 {
        let ms = self.started.elapsed().as_millis() as u64 + u64::from(self.config.stamp_offset_ms);
        // Masked to 24 bits: the cast is exact.
        (ms & 0x00FF_FFFF) as u32
    }

    fn serve(&mut self, mut stream: TcpStream) -> io::Result<()> {
        stream.set_nonblocking(false)?;
        stream.set_nodelay(true)?;
        stream.set_write_timeout(Some(self.config.write_timeout))?;
        let mut session = Session::default();
        let mut input: Vec<u8> = Vec::with_capacity(256);
        let mut buf = [0u8; 512];
        let mut next_tick = Instant::now() + self.period;
        while !self.stopped() {
            let wait = next_tick
                .saturating_duration_since(Instant::now())
                .clamp(Duration::from_millis(1), POLL * 4);
            stream.set_read_timeout(Some(wait))?;
            match stream.read(&mut buf) {
                Ok(0) => return Ok(()),
                Ok(n) => input.extend_from_slice(buf.get(..n).unwrap_or(&[])),
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(e) => return Err(e),
            }
            self.out.clear();
            while let Some(line) = take_line(&mut input, &mut session.after_cr) {
                self.handle(&line, &mut session);
            }
            if input.len() > 1024 {
                // No line ending in 1 KiB: not SCIP; drop it rather than grow.
                input.clear();
            }
            if !self.out.is_empty() {
                stream.write_all(&self.out)?;
            }
            let now = Instant::now();
            if now >= next_tick {
                next_tick += self.period;
                if next_tick < now {
                    // Fell behind (a slow client): skip the missed scans.
                    next_tick = now + self.period;
                }
                if let Next::Close = self.tick(&mut session, &mut stream)? {
                    return Ok(());
                }
            }
        }
        Ok(())
    }

    /// One scan period: sends a streamed scan if one is due.
    fn tick(&mut self, session: &mut Session, stream: &mut TcpStream) -> io::Result<Next> {
        let Some(st) = session.stream.as_mut() else {
            return Ok(Next::Continue);
        };
        if st.skip > 0 {
            st.skip -= 1;
            return Ok(Next::Continue);
        }
        st.skip = st.interval;
        let remaining = match st.remaining {
            Some(r) => r.saturating_sub(1),
            None => 0,
        };
        // Reuse the echo buffer: no allocation per scan.
        let mut echo = std::mem::take(&mut self.echo);
        echo.clear();
        echo.extend_from_slice(&st.echo_head);
        echo.push(b'0' + remaining / 10 % 10);
        echo.push(b'0' + remaining % 10);
        echo.extend_from_slice(&st.echo_tail);
        let (intensity, range) = (st.intensity, st.range);
        if st.remaining.is_some() {
            st.remaining = Some(remaining);
            if remaining == 0 {
                // The last scan of a counted request: the laser goes off.
                session.stream = None;
                session.laser_on = false;
            }
        }
        let n = self.counters.scans.fetch_add(1, Ordering::Relaxed) + 1;
        let every = |k: u32| k != 0 && n % u64::from(k) == 0;
        let faults = self.config.faults;
        self.out.clear();
        if every(faults.unstable_every) {
            emit_simple_reply(&mut self.out, &echo, Status::Error(StatusError::Unstable));
        } else {
            self.emit_measurement(&echo, Status::Data, intensity, range);
            if every(faults.truncate_line_every) {
                truncate_first_data_line(&mut self.out);
            } else if every(faults.corrupt_checksum_every) {
                corrupt_first_data_checksum(&mut self.out);
            }
        }
        self.echo = echo;
        if every(faults.close_mid_scan_every) {
            let half = self.out.get(..self.out.len() / 2).unwrap_or(&[]);
            stream.write_all(half)?;
            return Ok(Next::Close);
        }
        stream.write_all(&self.out)?;
        Ok(Next::Continue)
    }

    /// Appends a scan reply for `range`, measured now.
    fn emit_measurement(&mut self, echo: &[u8], status: Status, intensity: bool, range: StepRange) {
        let stamp = self.stamp_ms();
        self.source.next_scan(&mut self.ranges, stamp);
        if intensity {
            self.source.intensities(&self.ranges, &mut self.intensities);
        }
        let p = &self.config.params;
        let (dmin, dmax) = (p.dmin_mm, p.dmax_mm);
        let amin = usize::try_from(p.amin).unwrap_or(usize::MAX);
        let ranges = &self.ranges;
        let intensities = &self.intensities;
        let cluster = usize::from(range.cluster.max(1));
        let start = usize::from(range.start);
        let end = usize::from(range.end);
        // Per value: the shortest valid return of its cluster, as the sensor
        // does, with the intensity of that step.
        let values = (start..=end).step_by(cluster).map(move |first| {
            let last = (first + cluster - 1).min(end);
            (first..=last)
                .filter_map(|step| {
                    let i = step.checked_sub(amin)?;
                    let mm = to_mm(*ranges.get(i)?, dmin, dmax)?;
                    Some((mm, intensities.get(i).copied().unwrap_or(0)))
                })
                .min_by_key(|(mm, _)| *mm)
                .unwrap_or((NO_RETURN_MM, 0))
        });
        if intensity {
            // Reused buffers: no allocation per scan once they have grown.
            self.value_ranges.clear();
            self.value_intensities.clear();
            for (r, i) in values {
                self.value_ranges.push(r);
                self.value_intensities.push(i);
            }
            emit_scan(
                &mut self.out,
                echo,
                status,
                stamp,
                self.value_ranges.iter().copied(),
                Some(self.value_intensities.iter().copied()),
            );
        } else {
            emit_scan(
                &mut self.out,
                echo,
                status,
                stamp,
                values.map(|(mm, _)| mm),
                None::<[u32; 0]>,
            );
        }
    }

    /// Answers one command line (without its line ending) into `self.out`.
    fn handle(&mut self, line: &[u8], s: &mut Session) {
        let max_step = u16::try_from(self.config.params.amax).unwrap_or(u16::MAX);
        let parsed = match Command::parse(line, max_step) {
            Ok(p) => p,
            Err(e) => {
                emit_simple_reply(&mut self.out, line, Status::Error(e.status()));
                return;
            }
        };
        let ok = Status::Ok;
        let err = Status::Error;
        let busy = err(StatusError::Command(CommandFault::Busy));
        let measuring = matches!(
            parsed.command,
            Command::LaserOn | Command::Stream { .. } | Command::Single { .. }
        );
        if s.time_adjust && measuring {
            emit_simple_reply(&mut self.out, line, busy);
            return;
        }
        match parsed.command {
            Command::Empty => emit_end(&mut self.out),
            Command::Stream {
                intensity,
                range,
                interval,
                count,
            } => {
                s.laser_on = true;
                s.stream = Some(Stream {
                    intensity,
                    range,
                    interval,
                    remaining: (count > 0).then_some(count),
                    skip: 0,
                    echo_head: line.get(..13).unwrap_or(line).to_vec(),
                    echo_tail: line.get(15..).unwrap_or(&[]).to_vec(),
                });
                emit_simple_reply(&mut self.out, line, ok);
            }
            Command::Single { intensity, range } => {
                if s.laser_on {
                    self.emit_measurement(line, ok, intensity, range);
                } else {
                    emit_simple_reply(&mut self.out, line, err(StatusError::LaserOff));
                }
            }
            Command::LaserOn => {
                let status = if s.laser_on {
                    err(StatusError::Parameter(2))
                } else {
                    ok
                };
                s.laser_on = true;
                emit_simple_reply(&mut self.out, line, status);
            }
            Command::Quit | Command::Reset | Command::PartialReset => {
                s.stream = None;
                s.laser_on = false;
                if parsed.command != Command::Quit {
                    s.time_adjust = false;
                }
                emit_simple_reply(&mut self.out, line, ok);
            }
            Command::Time(tc) => {
                let status = match (tc, s.time_adjust) {
                    (TimeControl::Enter, true) => err(StatusError::Parameter(2)),
                    (TimeControl::Leave, false) => err(StatusError::Parameter(3)),
                    (TimeControl::Read, false) => err(StatusError::Parameter(4)),
                    _ => ok,
                };
                emit_echo(&mut self.out, line);
                emit_status(&mut self.out, status);
                if status == ok {
                    match tc {
                        TimeControl::Enter => {
                            s.time_adjust = true;
                            s.stream = None;
                            s.laser_on = false;
                        }
                        TimeControl::Leave => s.time_adjust = false,
                        TimeControl::Read => {
                            let now = self.stamp_ms();
                            emit_timestamp(&mut self.out, now);
                        }
                    }
                }
                emit_end(&mut self.out);
            }
            Command::Version => {
                emit_echo(&mut self.out, line);
                emit_status(&mut self.out, ok);
                self.config.version.emit(&mut self.out);
                emit_end(&mut self.out);
            }
            Command::Parameters => {
                emit_echo(&mut self.out, line);
                emit_status(&mut self.out, ok);
                self.config.params.emit(&mut self.out);
                emit_end(&mut self.out);
            }
            Command::Info => {
                let p = &self.config.params;
                let info = SensorInfo {
                    model: Some(p.model.clone()),
                    laser: if s.laser_on { "ON" } else { "OFF" }.to_owned(),
                    scan_speed: Some(format!("{}[rpm]", p.scan_rpm)),
                    measure_mode: Some(
                        if s.stream.is_some() {
                            "Measuring by Sensitive Mode"
                        } else {
                            "Idle"
                        }
                        .to_owned(),
                    ),
                    bit_rate: Some("Ethernet 100 [Mbps]".to_owned()),
                    time: Some(format!("{:06X}", self.stamp_ms())),
                    status: "Stable 000 no error.".to_owned(),
                };
                emit_echo(&mut self.out, line);
                emit_status(&mut self.out, ok);
                info.emit(&mut self.out);
                emit_end(&mut self.out);
            }
            Command::UstState => {
                let st = UstState {
                    pairs: vec![("STAT".to_owned(), "000 Sensor works well.".to_owned())],
                };
                emit_echo(&mut self.out, line);
                emit_status(&mut self.out, ok);
                st.emit(&mut self.out);
                emit_end(&mut self.out);
            }
        }
    }
}

/// Converts a range in metres to the mm the sensor sends, or `None` for no
/// return (not finite, or outside `dmin_mm..=dmax_mm` once rounded).
fn to_mm(r: f32, dmin_mm: u32, dmax_mm: u32) -> Option<u32> {
    if !r.is_finite() {
        return None;
    }
    let mm = (f64::from(r) * 1000.0).round();
    // Checked against u32 limits before the cast.
    (mm >= f64::from(dmin_mm) && mm <= f64::from(dmax_mm)).then_some(mm as u32)
}

/// Takes the first complete line (ended by LF, CR or CRLF) off `input`.
fn take_line(input: &mut Vec<u8>, after_cr: &mut bool) -> Option<Vec<u8>> {
    if *after_cr && input.first() == Some(&b'\n') {
        input.remove(0);
    }
    *after_cr = false;
    let end = input.iter().position(|c| *c == b'\n' || *c == b'\r')?;
    *after_cr = input.get(end) == Some(&b'\r');
    let mut line: Vec<u8> = input.drain(..=end).collect();
    line.pop();
    if *after_cr && input.first() == Some(&b'\n') {
        input.remove(0);
        *after_cr = false;
    }
    Some(line)
}

/// Byte range of the first data line after echo, status and time stamp.
fn first_data_line(out: &[u8]) -> Option<(usize, usize)> {
    let mut starts = out
        .iter()
        .enumerate()
        .filter(|(_, c)| **c == b'\n')
        .map(|(i, _)| i + 1);
    let start = starts.nth(2)?;
    let end = starts.next()?.checked_sub(1)?;
    (end > start).then_some((start, end))
}

fn truncate_first_data_line(out: &mut Vec<u8>) {
    if let Some((start, end)) = first_data_line(out) {
        let cut_end = (start + 10).min(end.saturating_sub(1));
        if cut_end > start {
            out.drain(start..cut_end);
        }
    }
}

fn corrupt_first_data_checksum(out: &mut [u8]) {
    if let Some((_, end)) = first_data_line(out) {
        if let Some(c) = end.checked_sub(1).and_then(|i| out.get_mut(i)) {
            // Another checksum character: still printable, certainly wrong.
            *c = ((c.wrapping_sub(0x30) + 1) & 0x3F) + 0x30;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_endings() {
        let mut cr = false;
        let mut input = b"QT\r\nBM\rPP\n\nVV".to_vec();
        let mut lines = Vec::new();
        while let Some(l) = take_line(&mut input, &mut cr) {
            lines.push(l);
        }
        assert_eq!(lines, [&b"QT"[..], b"BM", b"PP", b""]);
        assert_eq!(input, b"VV");
        // CR at the end of one read, LF at the start of the next.
        let mut input = b"QT\r".to_vec();
        assert_eq!(take_line(&mut input, &mut cr).unwrap(), b"QT");
        input.extend_from_slice(b"\nBM\n");
        assert_eq!(take_line(&mut input, &mut cr).unwrap(), b"BM");
        assert!(input.is_empty());
    }

    #[test]
    fn metres_to_mm() {
        assert_eq!(to_mm(1.2345, 20, 30_000), Some(1235));
        assert_eq!(to_mm(0.019, 20, 30_000), None);
        assert_eq!(to_mm(30.0, 20, 30_000), Some(30_000));
        assert_eq!(to_mm(f32::NAN, 20, 30_000), None);
        assert_eq!(to_mm(-1.0, 20, 30_000), None);
        assert_eq!(to_mm(f32::INFINITY, 20, 30_000), None);
    }

    #[test]
    fn faults_break_the_first_data_line() {
        use crate::scip::codec::{Reply, ScanReply};
        let mut out = Vec::new();
        let echo = b"MD0000108000000";
        emit_scan(
            &mut out,
            echo,
            Status::Data,
            5,
            (0..1081).map(|i| 1000 + i),
            None::<[u32; 0]>,
        );
        assert!(ScanReply::parse(&Reply::parse(&out).unwrap()).is_ok());
        let mut bad = out.clone();
        corrupt_first_data_checksum(&mut bad);
        assert!(matches!(
            Reply::parse(&bad),
            Err(crate::scip::DecodeError::BadChecksum { line: 3, .. })
        ));
        let mut cut = out.clone();
        truncate_first_data_line(&mut cut);
        let r = Reply::parse(&cut).and_then(|r| ScanReply::parse(&r).map(|_| ()));
        assert!(r.is_err());
    }
}
