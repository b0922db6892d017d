//! A UST-10LX client over TCP.
//!
//! [`Ust10lx`] connects (with a timeout), runs the start-up sequence of a
//! real sensor — a bare LF, `QT`, `PP` (whose `DMIN`/`DMAX`/`AMIN`/`AMAX`/
//! `AFRT`/`ARES` give the beam geometry and range limits), `BM`, then
//! `MD` over `AMIN..=AMAX` streaming forever — and then reads one scan per
//! [`Ust10lx::read_scan`] call into a caller's [`Scan`], with no allocation
//! per scan (its receive buffer is reused).
//!
//! Errors and what happens next:
//! - A bad checksum or broken framing: that scan is skipped
//!   ([`ClientError::Decode`]); the connection stays up, and reading resumes
//!   at the next reply, since every reply ends with an empty line.
//! - A scan with an error status, e.g. `0M` (unstable): skipped
//!   ([`ClientError::Sensor`]); the connection stays up.
//! - Disconnection, end of stream, or no complete reply within the read
//!   timeout: the connection is dropped ([`ClientError::Io`],
//!   [`ClientError::Closed`], [`ClientError::Timeout`]); the next call
//!   reconnects, first waiting a back-off that doubles with each failed
//!   attempt up to [`ClientConfig::backoff_max`].
//!
//! No call blocks for long: every socket operation has a timeout, and one
//! call makes at most one connection attempt, so it returns within about
//! `backoff_max + connect_timeout + 5 · read_timeout`.
//!
//! Time stamps: a scan's [`Scan::sensor_stamp`] is the raw 24-bit stamp as
//! sent, and its [`Scan::stamp`] the sensor's own 24-bit ms clock,
//! unwrapped into 64 bits by a [`StampUnwrapper`] kept across reconnects (so
//! it never goes backwards), as an [`Instant`] whose epoch is the sensor's
//! clock zero. It is not the host clock: the sensor stamp is taken at step 0
//! of the scan, free of network delay, which is what the estimator wants.
//! [`ScanMeta::received`] gives the host's arrival time too, for callers
//! that need to map one clock to the other. If the sensor reboots, its
//! clock restarts and the unwrapped time jumps forward once.

use std::io::{self, ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::Duration;

use row_core::{BeamGeometry, Instant, Scan, SensorStamp};

use super::codec::{reply_len, Reply, ScanReply};
use super::command::{Command, StepRange};
use super::error::DecodeError;
use super::params::{Params, SensorParams};
use super::status::{Status, StatusError};
use super::timestamp::StampUnwrapper;

/// The sensor's factory address and port.
pub const DEFAULT_ADDR: &str = "192.168.0.10:10940";

/// Longest reply accepted, bytes (a full `ME` scan is about 7 KiB).
pub const MAX_REPLY_LEN: usize = 16 * 1024;

/// Beam geometry of a scan of steps `AMIN..=AMAX` of a sensor with the
/// parameters `p`: beam 0 is step `AMIN`, beams 2π/ARES rad apart, ranges
/// DMIN..DMAX converted to metres.
pub fn beam_geometry<M>(p: &Params<M>) -> BeamGeometry {
    BeamGeometry {
        angle_min: p.step_angle(p.amin),
        angle_increment: p.step_increment(),
        range_min: p.dmin_mm as f32 * 1e-3,
        range_max: p.dmax_mm as f32 * 1e-3,
    }
}

/// Settings of the client.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ClientConfig {
    /// Sensor address (the factory one is [`DEFAULT_ADDR`]).
    pub addr: SocketAddr,
    /// Longest a TCP connect may take.
    pub connect_timeout: Duration,
    /// Longest wait for one complete reply (a scan comes every 25 ms).
    pub read_timeout: Duration,
    /// Wait before the first reconnect attempt after a failed one.
    pub backoff_initial: Duration,
    /// Longest wait between reconnect attempts.
    pub backoff_max: Duration,
}

impl ClientConfig {
    /// Defaults for a sensor at `addr`: connect timeout 1 s, read timeout
    /// 500 ms, back-off from 100 ms doubling to 2 s.
    pub fn new(addr: SocketAddr) -> Self {
        ClientConfig {
            addr,
            connect_timeout: Duration::from_secs(1),
            read_timeout: Duration::from_millis(500),
            backoff_initial: Duration::from_millis(100),
            backoff_max: Duration::from_secs(2),
        }
    }
}

/// What went wrong in a client call.
#[derive(Debug)]
#[non_exhaustive]
pub enum ClientError {
    /// Connecting, reading or writing failed; the connection was dropped and
    /// the next call reconnects.
    Io(io::Error),
    /// The sensor closed the connection; the next call reconnects.
    Closed,
    /// No complete reply within the read timeout; the connection was dropped
    /// and the next call reconnects.
    Timeout,
    /// A reply was corrupt (checksum, framing, characters); it was skipped and
    /// the connection is still usable.
    Decode(DecodeError),
    /// No empty terminator line within [`MAX_REPLY_LEN`] bytes; the bytes were
    /// dropped and reading resumes at the next empty line.
    ReplyTooLong,
    /// The sensor answered with an error status: for a scan (e.g. `0M`,
    /// unstable) it was skipped and the connection is still usable; during
    /// start-up the connection was dropped.
    Sensor(StatusError),
    /// The start-up sequence got a reply it cannot use (e.g. a `PP` reply
    /// that does not parse); the connection was dropped.
    StartUp {
        /// The command being answered, e.g. `"PP"`.
        command: &'static str,
        /// Why its reply was refused.
        error: DecodeError,
    },
    /// The scan buffer does not hold as many beams as the sensor measures;
    /// the scan was skipped.
    BeamCount {
        /// Beams the sensor sends (`AMAX - AMIN + 1`).
        sensor: usize,
        /// Beams the [`Scan`] holds.
        scan: usize,
    },
}

impl ClientError {
    /// True if the connection was dropped (the next call reconnects); false
    /// if only one reply was skipped.
    pub fn disconnected(&self) -> bool {
        matches!(
            self,
            ClientError::Io(_)
                | ClientError::Closed
                | ClientError::Timeout
                | ClientError::StartUp { .. }
        )
    }
}

impl core::fmt::Display for ClientError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ClientError::Io(e) => write!(f, "SCIP connection failed: {e}"),
            ClientError::Closed => f.write_str("sensor closed the connection"),
            ClientError::Timeout => f.write_str("no reply from the sensor in time"),
            ClientError::Decode(e) => write!(f, "corrupt reply skipped: {e}"),
            ClientError::ReplyTooLong => f.write_str("reply longer than 16 KiB skipped"),
            ClientError::Sensor(s) => write!(f, "sensor status {s}"),
            ClientError::StartUp { command, error } => {
                write!(f, "start-up failed at {command}: {error}")
            }
            ClientError::BeamCount { sensor, scan } => {
                write!(f, "sensor sends {sensor} beams, scan holds {scan}")
            }
        }
    }
}

impl std::error::Error for ClientError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ClientError::Io(e) => Some(e),
            ClientError::Decode(e) | ClientError::StartUp { error: e, .. } => Some(e),
            ClientError::Sensor(e) => Some(e),
            _ => None,
        }
    }
}

/// Facts about one scan read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ScanMeta {
    /// The sensor's stamp as sent, ms (24 bits).
    pub raw_stamp_ms: u32,
    /// The stamp unwrapped, as also written into [`Scan::stamp`].
    pub stamp: Instant,
    /// Host time when the scan's last byte was read.
    pub received: std::time::Instant,
}

/// A live connection and its receive buffer.
#[derive(Debug)]
struct Connection {
    stream: TcpStream,
    /// Received bytes not yet consumed; replies are framed from its front.
    rx: Vec<u8>,
}

/// A UST-10LX over SCIP 2.0 / TCP. See the [module docs](self).
#[derive(Debug)]
pub struct Ust10lx {
    config: ClientConfig,
    conn: Option<Connection>,
    params: Option<SensorParams>,
    unwrapper: StampUnwrapper,
    /// Failed connection attempts in a row (sets the back-off).
    failures: u32,
    /// Successful connections, the first included.
    connects: u64,
    tx: Vec<u8>,
}

/// Replies the start-up waits through before giving up on a command.
const MAX_STRAY_REPLIES: usize = 64;

impl Ust10lx {
    /// A client that connects on the first [`Self::read_scan`].
    pub fn new(config: ClientConfig) -> Self {
        Ust10lx {
            config,
            conn: None,
            params: None,
            unwrapper: StampUnwrapper::new(),
            failures: 0,
            connects: 0,
            tx: Vec::with_capacity(64),
        }
    }

    /// Connects and runs the start-up sequence now.
    pub fn connect(config: ClientConfig) -> Result<Self, ClientError> {
        let mut client = Self::new(config);
        client.open()?;
        Ok(client)
    }

    /// The parameters the sensor reported (`PP`), once connected.
    pub fn params(&self) -> Option<&SensorParams> {
        self.params.as_ref()
    }

    /// The beam geometry from the sensor's parameters, once connected.
    pub fn geometry(&self) -> Option<BeamGeometry> {
        self.params.as_ref().map(beam_geometry)
    }

    /// True while connected.
    pub fn is_connected(&self) -> bool {
        self.conn.is_some()
    }

    /// Successful connections so far (the first included; more mean
    /// reconnects).
    pub fn connects(&self) -> u64 {
        self.connects
    }

    /// Sends `QT` (stop, laser off) if connected, and closes the connection.
    pub fn stop(&mut self) {
        if let Some(mut conn) = self.conn.take() {
            self.tx.clear();
            if Command::Quit.emit(&mut self.tx).is_ok() {
                // Best effort: the connection is closed either way.
                let _ = conn.stream.write_all(&self.tx);
            }
        }
    }

    /// Reads the next scan into `scan`: ranges in metres (NaN outside
    /// DMIN..DMAX), the unwrapped sensor stamp, and the sensor's geometry.
    /// `scan` is left unchanged on error. See the [module docs](self) for
    /// which errors keep the connection.
    pub fn read_scan<const N: usize>(
        &mut self,
        scan: &mut Scan<N>,
    ) -> Result<ScanMeta, ClientError> {
        if self.conn.is_none() {
            self.open()?;
        }
        // One deadline for the whole call, however many stray replies come.
        let deadline = std::time::Instant::now() + self.config.read_timeout;
        for _ in 0..MAX_STRAY_REPLIES {
            let n = self.next_reply(deadline)?;
            let received = std::time::Instant::now();
            let result = self.take_scan(n, scan, received);
            if let Some(conn) = self.conn.as_mut() {
                conn.rx.drain(..n.min(conn.rx.len()));
            }
            match result {
                Some(r) => return r,
                None => continue,
            }
        }
        // Only acknowledgements and other replies: the stream is not running.
        self.drop_connection();
        Err(ClientError::Timeout)
    }

    /// Decodes the reply of `n` bytes at the front of the buffer into `scan`;
    /// `None` if it is not a scan (an acknowledgement or an empty reply).
    fn take_scan<const N: usize>(
        &mut self,
        n: usize,
        scan: &mut Scan<N>,
        received: std::time::Instant,
    ) -> Option<Result<ScanMeta, ClientError>> {
        let conn = self.conn.as_ref()?;
        let params = self.params.as_ref()?;
        let bytes = conn.rx.get(..n).unwrap_or(&[]);
        let reply = match Reply::parse(bytes) {
            Ok(r) => r,
            Err(DecodeError::Empty) => return None,
            Err(e) => return Some(Err(ClientError::Decode(e))),
        };
        if reply.is_stream_ack() || !reply.echo().starts_with(b"MD") {
            return None;
        }
        let data = match ScanReply::parse(&reply) {
            Ok(d) => d,
            Err(DecodeError::Status(s)) => return Some(Err(ClientError::Sensor(s))),
            Err(e) => return Some(Err(ClientError::Decode(e))),
        };
        if data.len() != N {
            return Some(Err(ClientError::BeamCount {
                sensor: data.len(),
                scan: N,
            }));
        }
        if let Err(e) = data.decode_ranges(scan.raw_mut(), params.dmin_mm, params.dmax_mm) {
            return Some(Err(ClientError::Decode(e)));
        }
        let raw = data.timestamp_ms();
        let stamp = Instant::from_millis(self.unwrapper.unwrap(raw));
        scan.stamp = stamp;
        scan.sensor_stamp = Some(SensorStamp::scip(raw));
        scan.geometry = beam_geometry(params);
        Some(Ok(ScanMeta {
            raw_stamp_ms: raw,
            stamp,
            received,
        }))
    }

    fn drop_connection(&mut self) {
        self.conn = None;
    }

    /// Length of the next complete reply at the front of the receive
    /// buffer, reading more until one is there or `deadline` passes.
    fn next_reply(&mut self, deadline: std::time::Instant) -> Result<usize, ClientError> {
        let result = loop {
            let Some(conn) = self.conn.as_mut() else {
                return Err(ClientError::Closed);
            };
            if let Some(n) = reply_len(&conn.rx) {
                return Ok(n);
            }
            if conn.rx.len() > MAX_REPLY_LEN {
                // Keep only what follows the last LF: it may be the start of
                // the next reply's terminator.
                let keep = conn
                    .rx
                    .iter()
                    .rposition(|c| *c == b'\n')
                    .map_or(conn.rx.len(), |i| i);
                conn.rx.drain(..keep);
                return Err(ClientError::ReplyTooLong);
            }
            let left = deadline.saturating_duration_since(std::time::Instant::now());
            if left.is_zero() {
                break Err(ClientError::Timeout);
            }
            match read_some(conn, left) {
                Ok(0) => break Err(ClientError::Closed),
                Ok(_) => {}
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(e) => break Err(ClientError::Io(e)),
            }
        };
        self.drop_connection();
        result
    }

    /// Connects (after the back-off, if the last attempt failed) and runs the
    /// start-up sequence.
    fn open(&mut self) -> Result<(), ClientError> {
        if self.failures > 0 {
            std::thread::sleep(self.backoff());
        }
        match self.try_open() {
            Ok(()) => {
                self.failures = 0;
                self.connects += 1;
                Ok(())
            }
            Err(e) => {
                self.failures = self.failures.saturating_add(1);
                self.drop_connection();
                Err(e)
            }
        }
    }

    /// The wait before the next attempt: `backoff_initial · 2^(failures-1)`,
    /// at most `backoff_max`.
    fn backoff(&self) -> Duration {
        let doublings = self.failures.saturating_sub(1).min(16);
        self.config
            .backoff_initial
            .saturating_mul(1 << doublings)
            .min(self.config.backoff_max)
    }

    fn try_open(&mut self) -> Result<(), ClientError> {
        let stream = TcpStream::connect_timeout(&self.config.addr, self.config.connect_timeout)
            .map_err(ClientError::Io)?;
        stream.set_nodelay(true).map_err(ClientError::Io)?;
        stream
            .set_write_timeout(Some(self.config.read_timeout))
            .map_err(ClientError::Io)?;
        self.conn = Some(Connection {
            stream,
            rx: Vec::with_capacity(MAX_REPLY_LEN),
        });
        // A bare LF clears any half-received command in the sensor; QT
        // stops a stream a previous client may have left running.
        self.send(Command::Empty)?;
        self.request(Command::Quit, "QT")?;
        let params = self.request_with(Command::Parameters, "PP", SensorParams::parse)?;
        let (amin, amax) = (params.amin, params.amax);
        self.params = Some(params);
        match self.request(Command::LaserOn, "BM") {
            // 02: the laser was already on.
            Ok(()) | Err(ClientError::Sensor(StatusError::Parameter(2))) => {}
            Err(e) => return Err(e),
        }
        let range = StepRange {
            // PP checked AMIN <= AMAX <= 9999.
            start: u16::try_from(amin).unwrap_or(0),
            end: u16::try_from(amax).unwrap_or(0),
            cluster: 0,
        };
        self.request(
            Command::Stream {
                intensity: false,
                range,
                interval: 0,
                count: 0,
            },
            "MD",
        )
    }

    fn send(&mut self, cmd: Command) -> Result<(), ClientError> {
        self.tx.clear();
        cmd.emit(&mut self.tx).map_err(|_| ClientError::StartUp {
            command: "command",
            error: DecodeError::BadParameters,
        })?;
        let conn = self.conn.as_mut().ok_or(ClientError::Closed)?;
        conn.stream.write_all(&self.tx).map_err(ClientError::Io)
    }

    /// Sends `cmd` and waits for its `00` reply.
    fn request(&mut self, cmd: Command, name: &'static str) -> Result<(), ClientError> {
        self.request_with(cmd, name, |_| Ok(()))
    }

    /// Sends `cmd`, skips replies to other commands (and corrupt ones), and
    /// hands the reply whose echo is `cmd` to `read` if its status is `00`.
    fn request_with<T>(
        &mut self,
        cmd: Command,
        name: &'static str,
        read: impl Fn(&Reply<'_>) -> Result<T, DecodeError>,
    ) -> Result<T, ClientError> {
        self.send(cmd)?;
        // The echo is the line sent, without its LF.
        let mut echo = [0u8; 32];
        let len = self.tx.len().saturating_sub(1).min(echo.len());
        for (e, b) in echo.iter_mut().zip(&self.tx).take(len) {
            *e = *b;
        }
        let echo = echo.get(..len).unwrap_or(&[]);
        let deadline = std::time::Instant::now() + self.config.read_timeout;
        for _ in 0..MAX_STRAY_REPLIES {
            let n = self.next_reply(deadline)?;
            let conn = self.conn.as_mut().ok_or(ClientError::Closed)?;
            let outcome = match Reply::parse(conn.rx.get(..n).unwrap_or(&[])) {
                Ok(r) if r.echo() == echo => Some(match r.status() {
                    Status::Error(s) => Err(ClientError::Sensor(s)),
                    _ => read(&r).map_err(|error| ClientError::StartUp {
                        command: name,
                        error,
                    }),
                }),
                _ => None,
            };
            conn.rx.drain(..n.min(conn.rx.len()));
            if let Some(outcome) = outcome {
                return outcome;
            }
        }
        Err(ClientError::Timeout)
    }
}

impl Drop for Ust10lx {
    fn drop(&mut self) {
        self.stop();
    }
}

/// Reads what is available into the connection's buffer, waiting at most
/// `timeout`.
fn read_some(conn: &mut Connection, timeout: Duration) -> io::Result<usize> {
    // A zero timeout means "block forever" to the socket API: avoid it.
    conn.stream
        .set_read_timeout(Some(timeout.max(Duration::from_millis(1))))?;
    let mut chunk = [0u8; 4096];
    let n = conn.stream.read(&mut chunk)?;
    conn.rx.extend_from_slice(chunk.get(..n).unwrap_or(&[]));
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ust10lx_geometry() {
        let g = beam_geometry(&SensorParams::ust10lx());
        let ust = BeamGeometry::UST10LX;
        assert!((g.angle_min - ust.angle_min).abs() < 1e-6);
        assert!((g.angle_increment - ust.angle_increment).abs() < 1e-7);
        assert!((g.range_min - 0.02).abs() < 1e-7);
        assert!((g.range_max - 30.0).abs() < 1e-4);
        // The borrowed view gives the same geometry.
        assert_eq!(beam_geometry(&crate::scip::params::ParamsView::UST10LX), g);
    }

    #[test]
    fn backoff_doubles_up_to_the_cap() {
        let mut c = Ust10lx::new(ClientConfig::new(([127, 0, 0, 1], 9).into()));
        let waits: Vec<_> = [1, 2, 3, 4, 6, 40]
            .iter()
            .map(|f| {
                c.failures = *f;
                c.backoff().as_millis()
            })
            .collect();
        assert_eq!(waits, [100, 200, 400, 800, 2000, 2000]);
    }

    #[test]
    fn connection_refused_is_an_io_error_and_returns() {
        // Bind then drop a listener to find a port nobody listens on.
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .map(|a| a.port())
            .unwrap();
        let mut cfg = ClientConfig::new(([127, 0, 0, 1], port).into());
        cfg.connect_timeout = Duration::from_millis(200);
        let err = Ust10lx::connect(cfg).unwrap_err();
        assert!(err.disconnected(), "{err}");
    }
}
