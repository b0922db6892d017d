// Longer than most files here: about 920 lines of code, most of it the
// server's one loop over sessions, commands and the replies it sends (one
// concept, read together), and 140 lines of tests.
//! A virtual UST-10LX: a SCIP 2.0 server over TCP that answers like the
//! sensor, so that this crate's client and other Hokuyo client libraries can
//! run against a simulation.
//!
//! - Serves one client at a time; when it disconnects, accepts the next, with
//!   a fresh sensor state.
//! - Timing follows a rotation clock, as the sensor's mirror turns: rotation
//!   `k` starts `k` scan periods (25 ms at 40 Hz) after the server starts and
//!   is stamped at its start with a 24-bit millisecond clock that starts at
//!   [`EmulatorConfig::stamp_offset_ms`]. Its scan comes from a
//!   [`ScanSource`], asked with that stamp when the scan is sent.
//! - `MD`/`ME` send each rotation as it completes (every `interval + 1`th),
//!   so stamps of consecutive scans differ by exactly one period. A stream
//!   that falls behind (a scan source that blocks, a busy host) sends the
//!   rotations it missed, stamps unchanged, unless it is more than a second
//!   behind; then it skips to the newest.
//! - `GD`/`GE` answer the newest completed rotation measured with the laser
//!   on, each rotation at most once: a second `GD` within one rotation waits
//!   until the next rotation completes (and the commands after it wait too).
//! - Client input is read by a thread of its own that blocks on the socket;
//!   the session wakes on input or when the next rotation it needs
//!   completes, so commands are answered at once and scans leave on time,
//!   with no socket timeout in between and no busy polling.
//! - Answers the start-up sequence of a real sensor: a bare LF (an empty
//!   line back), `QT`, `RS`, `RT`, `BM` (`00`, or `02` if the laser is already
//!   on), `PP`/`VV`/`II`, `%ST` (the three-digit state: `000` standby, `002`
//!   time adjustment, `003` laser on, `004` streaming), `TM0`/`TM1`/`TM2`
//!   (`02`/`03`/`04` on mode conflicts, `01` for another control code),
//!   `GD`/`GE` (`10` if the laser is off), `MD`/`ME` (a `00` acknowledgement,
//!   then one `99` scan every `interval + 1` rotations with the remaining
//!   count in the echo; count `00` streams until `QT`; the laser goes off
//!   after the last scan).
//! - Malformed commands get the status the SCIP 2.0 specification lists
//!   (see [`CommandError`](super::command::CommandError)): `0E` unknown
//!   command, `0C` wrong parameter length, `01`–`07` faulty parameter, `0G`/`0H`
//!   bad string tag. Choices the specification leaves open, made here: in
//!   time-adjust mode `BM`, `MD`/`ME` and `GD`/`GE` are refused with `0B`;
//!   the first rotation measured after the laser goes on is the first that
//!   starts after it; a return outside DMIN..DMAX is sent as
//!   [`NO_RETURN_MM`].
//! - [`Faults`] inject errors for tests: a wrong checksum, a truncated line,
//!   an unstable (`0M`) scan, or the connection closed in the middle of a scan.
//!
//! Stop it with [`EmulatorHandle::stop`] or by dropping the handle.

use std::io::{self, ErrorKind, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, TryRecvError};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::command::{Command, StepRange, TimeControl};
use super::emit::vec::{
    emit_echo, emit_end, emit_scan, emit_simple_reply, emit_status, emit_timestamp,
};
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
    /// `stamp_ms` is the sensor time of the scan (24 bits, ms): the start of
    /// its rotation. Called when the scan is sent.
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
    /// Rotations (scans) per second, Hz: 40 for a UST-10LX, a scan every
    /// 25 ms.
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
/// The longest a connected session waits before looking at the stop flag.
const SESSION_POLL: Duration = Duration::from_millis(20);

/// How far a stream may fall behind the rotation clock (a blocking scan
/// source, a busy host) and still catch up by sending every missed rotation;
/// beyond this it skips to the latest one.
const MAX_BACKLOG: Duration = Duration::from_secs(1);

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

/// The sensor's rotation clock. Rotation `k` starts `k` periods after the
/// server started and ends when rotation `k + 1` starts; its time stamp is
/// the 24-bit ms clock at its start (step 0), so stamps of consecutive
/// rotations are one period apart, whenever the scans are sent.
#[derive(Clone, Copy, Debug)]
struct RotationClock {
    started: Instant,
    period_ns: u64,
    offset_ms: u32,
}

impl RotationClock {
    fn new(rate_hz: f64, offset_ms: u32) -> Self {
        // A positive, finite rate (checked by `start`): the cast saturates.
        let period_ns = ((1e9 / rate_hz).round() as u64).max(1);
        RotationClock {
            started: Instant::now(),
            period_ns,
            offset_ms,
        }
    }

    /// The rotation in progress at `t`.
    fn rotation_at(&self, t: Instant) -> u64 {
        let ns = t.saturating_duration_since(self.started).as_nanos();
        u64::try_from(ns / u128::from(self.period_ns)).unwrap_or(u64::MAX)
    }

    /// The newest rotation completed at `t`, if any.
    fn completed_at(&self, t: Instant) -> Option<u64> {
        self.rotation_at(t).checked_sub(1)
    }

    /// When rotation `k` starts (`None` beyond the range of `Instant`).
    fn start_of(&self, k: u64) -> Option<Instant> {
        self.started
            .checked_add(Duration::from_nanos(k.saturating_mul(self.period_ns)))
    }

    /// The stamp of rotation `k`, ms, 24 bits.
    fn stamp(&self, k: u64) -> u32 {
        let ms = u128::from(k) * u128::from(self.period_ns) / 1_000_000;
        mask24(ms.wrapping_add(u128::from(self.offset_ms)))
    }

    /// The sensor clock now, ms, 24 bits.
    fn now_ms(&self) -> u32 {
        let ms = self.started.elapsed().as_millis();
        mask24(ms.wrapping_add(u128::from(self.offset_ms)))
    }

    /// Rotations in [`MAX_BACKLOG`].
    fn max_backlog(&self) -> u64 {
        u64::try_from(MAX_BACKLOG.as_nanos() / u128::from(self.period_ns)).unwrap_or(u64::MAX)
    }
}

fn mask24(ms: u128) -> u32 {
    // Masked to 24 bits: the cast is exact.
    (ms & 0x00FF_FFFF) as u32
}

/// An `MD`/`ME` in progress.
#[derive(Clone, Debug)]
struct Stream {
    intensity: bool,
    range: StepRange,
    interval: u8,
    /// Scans still to send; `None` streams forever.
    remaining: Option<u8>,
    /// The rotation to send next.
    next: u64,
    /// The echo up to (not including) the count: code and 11 digits.
    echo_head: Vec<u8>,
    /// `;tag` as received, or empty.
    echo_tail: Vec<u8>,
}

/// A `GD`/`GE` waiting for its rotation to complete.
#[derive(Clone, Debug)]
struct PendingSingle {
    line: Vec<u8>,
    intensity: bool,
    range: StepRange,
    rotation: u64,
}

/// Per-connection sensor state.
#[derive(Debug, Default)]
struct Session {
    laser_on: bool,
    /// The first rotation measured with the laser on for the whole turn.
    first_lit: u64,
    time_adjust: bool,
    stream: Option<Stream>,
    /// The rotation last sent for a `GD`/`GE`: each is sent at most once.
    last_single: Option<u64>,
    /// Commands after it wait until it is answered, as on the sensor.
    pending: Option<PendingSingle>,
    /// A CR ended the last line; a LF right after it belongs to it.
    after_cr: bool,
}

impl Session {
    /// The state `%ST` reports.
    fn state(&self) -> UstState {
        if self.time_adjust {
            UstState::TimeAdjust
        } else if self.stream.is_some() {
            UstState::MultiScan
        } else if self.laser_on {
            UstState::SingleScan
        } else {
            UstState::Standby
        }
    }

    /// Turns the laser on (if it is off) during rotation `now`.
    fn light(&mut self, now: u64) {
        if !self.laser_on {
            self.laser_on = true;
            self.first_lit = now.saturating_add(1);
        }
    }
}

struct Server {
    config: EmulatorConfig,
    source: Box<dyn ScanSource>,
    stop: Arc<AtomicBool>,
    counters: Arc<Counters>,
    clock: RotationClock,
    /// Buffers reused for every scan: ranges per step (m), intensities.
    ranges: Vec<f32>,
    intensities: Vec<u32>,
    out: Vec<u8>,
    echo: Vec<u8>,
    /// Per-value buffers for `ME`/`GE` replies.
    value_ranges: Vec<u32>,
    value_intensities: Vec<u32>,
}

/// What the connection loop does after a streamed scan.
enum Next {
    Continue,
    Close,
}

/// Chunks of client input the reader may hold for the session; beyond them
/// it stops reading, and TCP holds back a client that floods the sensor.
const INPUT_CHUNKS: usize = 64;

/// Reads from the client on its own thread, blocking with no timeout, and
/// hands the bytes to the session; ends (dropping its sender) when the client
/// closes, the session shuts the socket down or drops the receiver.
fn spawn_reader(mut stream: TcpStream) -> io::Result<(Receiver<Vec<u8>>, JoinHandle<()>)> {
    let (tx, rx) = mpsc::sync_channel(INPUT_CHUNKS);
    let thread = std::thread::Builder::new()
        .name("scip-emulator-rx".to_owned())
        .spawn(move || {
            let mut buf = [0u8; 512];
            loop {
                match stream.read(&mut buf) {
                    Ok(0) => return,
                    Ok(n) => {
                        let chunk = buf.get(..n).unwrap_or(&[]).to_vec();
                        if tx.send(chunk).is_err() {
                            return;
                        }
                    }
                    Err(e) if e.kind() == ErrorKind::Interrupted => {}
                    Err(_) => return,
                }
            }
        })?;
    Ok((rx, thread))
}

impl Server {
    fn new(
        config: EmulatorConfig,
        source: Box<dyn ScanSource>,
        stop: Arc<AtomicBool>,
        counters: Arc<Counters>,
    ) -> Self {
        let steps = config.params.steps();
        let clock = RotationClock::new(config.scan_rate_hz, config.stamp_offset_ms);
        Server {
            config,
            source,
            stop,
            counters,
            clock,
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

    /// Serves one client until it disconnects, a write fails, a fault closes
    /// the connection or the server stops; then closes the socket and joins
    /// the reader.
    fn serve(&mut self, stream: TcpStream) -> io::Result<()> {
        stream.set_nonblocking(false)?;
        stream.set_nodelay(true)?;
        stream.set_write_timeout(Some(self.config.write_timeout))?;
        let (rx, reader) = spawn_reader(stream.try_clone()?)?;
        let mut stream = stream;
        let result = self.session(&mut stream, &rx);
        // Wakes the reader's blocking read or send, so that it ends.
        let _ = stream.shutdown(Shutdown::Both);
        drop(rx);
        // The reader does not panic; if it did, there is nothing to add.
        let _ = reader.join();
        result
    }

    /// The connection loop: waits for client input or the next rotation due
    /// (a streamed scan, a waiting `GD`), whichever comes first.
    fn session(&mut self, stream: &mut TcpStream, rx: &Receiver<Vec<u8>>) -> io::Result<()> {
        let mut s = Session::default();
        let mut input: Vec<u8> = Vec::with_capacity(256);
        while !self.stopped() {
            let now = Instant::now();
            let completed = self.clock.completed_at(now);
            self.out.clear();
            // A waiting GD/GE whose rotation is complete.
            if let Some(p) = s.pending.take() {
                if completed.is_some_and(|c| c >= p.rotation) {
                    self.answer_single(&p.line, p.intensity, p.range, p.rotation, &mut s);
                } else {
                    s.pending = Some(p);
                }
            }
            // Commands, in order, until one has to wait for a rotation.
            while s.pending.is_none() {
                let Some(line) = take_line(&mut input, &mut s.after_cr) else {
                    break;
                };
                self.handle(&line, &mut s, now);
            }
            if input.len() > 1024 {
                // No line ending in 1 KiB: not SCIP; drop it rather than grow.
                input.clear();
            }
            if !self.out.is_empty() {
                stream.write_all(&self.out)?;
            }
            // A streamed scan whose rotation is complete.
            let due = s.stream.as_ref().map(|st| st.next);
            if let (Some(next), Some(done)) = (due, completed) {
                if done >= next {
                    let rotation = if done - next > self.clock.max_backlog() {
                        done
                    } else {
                        next
                    };
                    if let Next::Close = self.stream_scan(&mut s, rotation, stream)? {
                        return Ok(());
                    }
                    // More may be due already: look again without waiting.
                    match rx.try_recv() {
                        Ok(bytes) => input.extend_from_slice(&bytes),
                        Err(TryRecvError::Empty) => {}
                        Err(TryRecvError::Disconnected) => return Ok(()),
                    }
                    continue;
                }
            }
            // Sleep until the next rotation that matters completes, or input.
            let wake = [due, s.pending.as_ref().map(|p| p.rotation)]
                .into_iter()
                .flatten()
                .min()
                .and_then(|r| self.clock.start_of(r.saturating_add(1)));
            let wait = wake.map_or(SESSION_POLL, |w| {
                w.saturating_duration_since(Instant::now())
                    .min(SESSION_POLL)
            });
            match rx.recv_timeout(wait) {
                Ok(bytes) => input.extend_from_slice(&bytes),
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => return Ok(()),
            }
        }
        Ok(())
    }

    /// Sends rotation `rotation` of the stream in progress.
    fn stream_scan(
        &mut self,
        session: &mut Session,
        rotation: u64,
        stream: &mut TcpStream,
    ) -> io::Result<Next> {
        let Some(st) = session.stream.as_mut() else {
            return Ok(Next::Continue);
        };
        st.next = rotation.saturating_add(u64::from(st.interval) + 1);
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
            self.emit_measurement(&echo, Status::Data, intensity, range, rotation);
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

    /// Appends the `GD`/`GE` reply carrying rotation `rotation`.
    fn answer_single(
        &mut self,
        line: &[u8],
        intensity: bool,
        range: StepRange,
        rotation: u64,
        s: &mut Session,
    ) {
        s.last_single = Some(rotation);
        self.emit_measurement(line, Status::Ok, intensity, range, rotation);
    }

    /// Appends a scan reply for `range`: the scan of rotation `rotation`.
    fn emit_measurement(
        &mut self,
        echo: &[u8],
        status: Status,
        intensity: bool,
        range: StepRange,
        rotation: u64,
    ) {
        let stamp = self.clock.stamp(rotation);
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

    /// Answers one command line (without its line ending) into `self.out`,
    /// received at `now`; a `GD`/`GE` whose rotation is not complete yet is
    /// left in `s.pending` instead.
    fn handle(&mut self, line: &[u8], s: &mut Session, now: Instant) {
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
        let rotation = self.clock.rotation_at(now);
        match parsed.command {
            Command::Empty => emit_end(&mut self.out),
            Command::Stream {
                intensity,
                range,
                interval,
                count,
            } => {
                s.light(rotation);
                s.stream = Some(Stream {
                    intensity,
                    range,
                    interval,
                    remaining: (count > 0).then_some(count),
                    // The rotation under way if the laser was on already.
                    next: rotation.max(s.first_lit),
                    echo_head: line.get(..13).unwrap_or(line).to_vec(),
                    echo_tail: line.get(15..).unwrap_or(&[]).to_vec(),
                });
                emit_simple_reply(&mut self.out, line, ok);
            }
            Command::Single { intensity, range } => {
                if !s.laser_on {
                    emit_simple_reply(&mut self.out, line, err(StatusError::LaserOff));
                    return;
                }
                // The newest complete rotation not sent yet, measured with
                // the laser on; if there is none, the next one to complete.
                let fresh = s
                    .last_single
                    .map_or(s.first_lit, |l| l.saturating_add(1).max(s.first_lit));
                match rotation.checked_sub(1) {
                    Some(done) if done >= fresh => {
                        self.answer_single(line, intensity, range, done, s);
                    }
                    _ => {
                        s.pending = Some(PendingSingle {
                            line: line.to_vec(),
                            intensity,
                            range,
                            rotation: fresh,
                        });
                    }
                }
            }
            Command::LaserOn => {
                let status = if s.laser_on {
                    err(StatusError::Parameter(2))
                } else {
                    ok
                };
                s.light(rotation);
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
                            let now = self.clock.now_ms();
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
                    time: Some(format!("{:06X}", self.clock.now_ms())),
                    status: "Stable 000 no error.".to_owned(),
                };
                emit_echo(&mut self.out, line);
                emit_status(&mut self.out, ok);
                info.emit(&mut self.out);
                emit_end(&mut self.out);
            }
            Command::UstState => {
                emit_echo(&mut self.out, line);
                emit_status(&mut self.out, ok);
                s.state().emit(&mut self.out);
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
mod tests;
