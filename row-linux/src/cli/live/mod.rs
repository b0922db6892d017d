//! `--live ADDR`: a read-only live view over the Foxglove WebSocket protocol
//! (subprotocol `foxglove.sdk.v1`, or its older name
//! `foxglove.websocket.v1`), for the Foxglove app (or any client of the
//! protocol) on the robot's own network. The WebSocket is tungstenite's;
//! the messages and their schemas are the Foxglove SDK's. The SDK's own
//! server is not used: it cannot bound its clients or its handshakes, and
//! its accept loop ends at the first accept error.
//!
//! Topics, all in the LiDAR frame (`lidar`: x forward, y left, metres):
//! - [`SCAN_TOPIC`] `foxglove.LaserScan`: every scan, ranges in metres (beams
//!   outside the sensor's range are NaN);
//! - [`ROWS_TOPIC`] `foxglove.SceneUpdate`: the box the row finder looks in,
//!   the two fitted row lines of the scan (green accepted, red refused) and
//!   the estimate's rows (blue);
//! - [`ESTIMATE_TOPIC`] JSON: the estimate (`d_left`, `d_right` m, `heading`
//!   rad, `cte` m) and which sides the scan measured;
//! - [`COMMAND_TOPIC`] JSON: the commanded `speed` (m/s) and `yaw_rate`
//!   (rad/s), and whether the motors receive it (`motors` `"on"`/`"off"`);
//! - [`STATE_TOPIC`] JSON: `state` (`"driving"`/`"stopped"`) and `reason`.
//!
//! The command and the state go out with every scan the follower processes
//! and whenever they change; a client that subscribes to either is sent the
//! latest at once (a robot stopped for a while still shows why).
//!
//! Read-only: the server advertises no capability, so a client cannot
//! publish (its `advertise` is answered with an error), call services or set
//! parameters. It binds only the address given. There is no authentication
//! and no encryption: serve it on the robot's own network only.
//!
//! The control loop never waits for the view and never works per client:
//! [`LiveView::publish`] copies the frame into a triple buffer (no
//! allocation, no lock) and returns. One publisher thread takes the newest
//! frame (frames it had no time for are dropped, newest wins), encodes each
//! message once and queues it for every subscribed client; the same thread
//! accepts connections, runs the handshakes and writes to the sockets, all
//! non-blocking. Bounds, whatever clients do:
//! - at most [`LiveOptions::max_clients`] clients (default
//!   [`DEFAULT_CLIENTS`]); one more gets HTTP 503;
//! - at most [`MAX_HANDSHAKES`] connections in their handshake, each closed
//!   after [`HANDSHAKE_TIMEOUT`]; a connection beyond them is answered 503
//!   and closed at once;
//! - per client, at most [`CLIENT_QUEUE`] messages queued: a client whose
//!   socket is full has its oldest messages dropped, and one that stays
//!   behind for [`BEHIND_LIMIT`] is disconnected, as is one that sends
//!   nothing (not even the answer to a ping) for [`SILENCE_LIMIT`];
//! - an error accepting a connection (out of file descriptors, …) pauses
//!   accepting for a moment (10 ms, doubling up to 1 s) and accepting goes
//!   on: the listener lasts as long as the program.
//!
//! The server is the `live` cargo feature (on by default). Built without it,
//! `--live` is refused with a sentence saying so.

use std::net::SocketAddr;
use std::time::Duration;
#[cfg(feature = "sim")]
use std::time::Instant as StdInstant;

#[cfg(feature = "sim")]
use row_core::RowFinderConfig;
use row_core::{DriveCommand, Scan, Step, UST10LX_BEAMS};
use row_hal::StopReason;

#[cfg(feature = "live")]
mod connections;
#[cfg(not(feature = "live"))]
mod disabled;
#[cfg(feature = "live")]
mod messages;
#[cfg(feature = "live")]
mod server;
#[cfg(feature = "live")]
mod slot;

#[cfg(not(feature = "live"))]
pub use disabled::LiveView;
#[cfg(feature = "live")]
pub use server::LiveView;

/// The scans, `foxglove.LaserScan`.
pub const SCAN_TOPIC: &str = "/scan";
/// The box, the fitted rows and the estimated rows, `foxglove.SceneUpdate`.
pub const ROWS_TOPIC: &str = "/rows";
/// The row estimate, JSON.
pub const ESTIMATE_TOPIC: &str = "/row_estimate";
/// The command `(v, ω)`, JSON.
pub const COMMAND_TOPIC: &str = "/cmd";
/// Driving or stopped, and why, JSON.
pub const STATE_TOPIC: &str = "/state";
/// The frame every message is in.
pub const FRAME: &str = "lidar";

/// Clients served at once unless configured otherwise.
pub const DEFAULT_CLIENTS: usize = 4;
/// The most clients [`LiveOptions::max_clients`] may allow.
pub const MAX_CLIENTS: usize = 32;
/// Connections in their WebSocket handshake at once; more are refused.
pub const MAX_HANDSHAKES: usize = 16;
/// A connection that has not completed its WebSocket handshake by then is
/// closed.
pub const HANDSHAKE_TIMEOUT: Duration = Duration::from_secs(2);
/// Messages queued per client (about three scans' worth of the five topics).
pub const CLIENT_QUEUE: usize = 16;
/// A client that has had messages dropped and not caught up for this long is
/// disconnected.
pub const BEHIND_LIMIT: Duration = Duration::from_secs(3);
/// Interval of the server's pings.
pub const PING_INTERVAL: Duration = Duration::from_secs(2);
/// A client from which nothing (no message, no pong) has come for this long
/// is disconnected.
pub const SILENCE_LIMIT: Duration = Duration::from_secs(10);

/// How many clients the live view serves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LiveOptions {
    /// Most clients connected at once, 1 to [`MAX_CLIENTS`].
    pub max_clients: usize,
}

impl Default for LiveOptions {
    fn default() -> Self {
        LiveOptions {
            max_clients: DEFAULT_CLIENTS,
        }
    }
}

/// The live view could not start.
#[derive(Debug)]
pub struct LiveError {
    pub(super) addr: SocketAddr,
    pub(super) message: String,
}

impl std::fmt::Display for LiveError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "cannot serve the live view on {}: {}",
            self.addr, self.message
        )
    }
}

impl std::error::Error for LiveError {}

/// What one loop iteration has to show.
#[derive(Clone, Copy, Debug)]
pub struct LiveFrame<'a> {
    /// The scan just processed, if any.
    pub scan: Option<&'a Scan<UST10LX_BEAMS>>,
    /// The follower's step on it, if any.
    pub step: Option<&'a Step>,
    /// The command of this poll (what the motors get, or would get with the
    /// motors off).
    pub command: DriveCommand,
    /// `None` while driving.
    pub stopped: Option<StopReason>,
    /// Whether the command reaches the motors.
    pub motors_on: bool,
}

/// Time the control loop spends publishing, for the report at exit.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PublishCost {
    /// Frames handed to the publisher (a scan, or a change of state).
    pub frames: u64,
    /// Frames the publisher had not taken when the next came: dropped, the
    /// newer one wins.
    pub dropped: u64,
    /// Total time in [`LiveView::publish`].
    pub total: Duration,
    /// Longest single publish.
    pub max: Duration,
}

impl PublishCost {
    /// Mean time per publish (zero before the first).
    pub fn mean(&self) -> Duration {
        if self.frames == 0 {
            Duration::ZERO
        } else {
            self.total / u32::try_from(self.frames).unwrap_or(u32::MAX)
        }
    }

    /// One line: mean and longest publish, and the mean as a share of
    /// `period` (the loop's budget per scan).
    pub fn summary(&self, period: Duration) -> String {
        let share = self.mean().as_secs_f64() / period.as_secs_f64().max(1e-9) * 100.0;
        format!(
            "live view: {} frames handed over ({} dropped, the publisher behind), {:.1} µs each on average ({share:.2} % of the {} ms scan period), longest {:.1} µs",
            self.frames,
            self.dropped,
            self.mean().as_secs_f64() * 1e6,
            period.as_millis(),
            self.max.as_secs_f64() * 1e6,
        )
    }
}

/// The live view as simulator run hooks: each scan is held back until its
/// simulated time has come on the wall clock (the run goes at real time),
/// then shown with the step the navigator made of it.
#[cfg(feature = "sim")]
pub struct LiveSim {
    view: LiveView,
    /// Wall time and simulated time of the first scan.
    origin: Option<(StdInstant, row_core::Instant)>,
    scan: Box<Scan<UST10LX_BEAMS>>,
}

#[cfg(feature = "sim")]
impl LiveSim {
    /// Serves on `addr`; see [`LiveView::start`].
    pub fn start(addr: SocketAddr, finder: RowFinderConfig) -> Result<Self, LiveError> {
        Ok(LiveSim {
            view: LiveView::start(addr, finder)?,
            origin: None,
            scan: Box::new(Scan::empty(row_core::BeamGeometry::UST10LX)),
        })
    }

    /// The address served.
    pub fn local_addr(&self) -> SocketAddr {
        self.view.local_addr()
    }

    /// Time spent publishing.
    pub fn cost(&self) -> PublishCost {
        self.view.cost()
    }

    fn pace(&mut self, stamp: row_core::Instant) {
        let (wall, sim) = *self.origin.get_or_insert((StdInstant::now(), stamp));
        let due = wall + Duration::from_micros(stamp.micros_since(sim).unwrap_or(0));
        let now = StdInstant::now();
        if due > now {
            std::thread::sleep(due - now);
        }
    }
}

#[cfg(feature = "sim")]
impl row_sim::RunHooks for LiveSim {
    fn on_scan(&mut self, stamp: row_core::Instant, scan: &Scan<UST10LX_BEAMS>) {
        self.pace(stamp);
        (*self.scan).clone_from(scan);
    }

    fn on_tick(&mut self, _stamp: row_core::Instant, tick: &row_hal::Tick) {
        self.view.publish(&LiveFrame {
            scan: tick.step.is_some().then_some(&*self.scan),
            step: tick.step.as_ref(),
            command: tick.command,
            stopped: tick.stopped,
            motors_on: true,
        });
    }

    fn on_intervention(&mut self, _event: &row_sim::InterventionEvent) {
        // The run restarts the pipeline; the clock goes on.
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cost_summary_gives_the_share_of_the_period() {
        let cost = PublishCost {
            frames: 4,
            dropped: 1,
            total: Duration::from_micros(1000),
            max: Duration::from_micros(400),
        };
        assert_eq!(cost.mean(), Duration::from_micros(250));
        let s = cost.summary(Duration::from_millis(25));
        assert!(s.contains("1.00 %"), "{s}");
        assert!(s.contains("longest 400.0"), "{s}");
        assert!(s.contains("(1 dropped"), "{s}");
    }
}
