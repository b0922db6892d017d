//! The publisher thread: accepts connections, runs their WebSocket
//! handshakes, answers the clients' requests and sends them the frames the
//! control loop hands over, all on non-blocking sockets, with the bounds
//! the [parent module](super) lists.

use std::collections::VecDeque;
use std::io::{ErrorKind, Write};
use std::net::{TcpListener, TcpStream};
use std::os::fd::AsFd;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use nix::poll::{PollFd, PollFlags, PollTimeout};
use row_core::RowFinderConfig;
use serde::Deserialize;
use tungstenite::handshake::server::{Callback, ErrorResponse, Request, Response, ServerHandshake};
use tungstenite::handshake::{HandshakeError, MidHandshake};
use tungstenite::http::{HeaderValue, StatusCode};
use tungstenite::protocol::WebSocketConfig;
use tungstenite::{Message, Utf8Bytes, WebSocket};

use super::messages::{self, Encoder, Outgoing, CHANNELS};
use super::slot::Slot;
use super::{
    LiveOptions, BEHIND_LIMIT, CLIENT_QUEUE, HANDSHAKE_TIMEOUT, MAX_HANDSHAKES, PING_INTERVAL,
    SILENCE_LIMIT,
};
use crate::cli::output::note;

/// The subprotocols served, preferred first. `foxglove.websocket.v1` is the
/// older name of the same protocol, still spoken by older clients.
const SUBPROTOCOLS: [&str; 2] = ["foxglove.sdk.v1", "foxglove.websocket.v1"];

/// Longest wait for a socket before the newest frame is looked at again.
const POLL_INTERVAL: Duration = Duration::from_millis(5);
/// Connections accepted per round at most, so frames keep going out during
/// a flood of connections.
const ACCEPTS_PER_ROUND: usize = 64;
/// Messages read from one client per round at most.
const READS_PER_ROUND: usize = 16;
/// The first pause after an accept error; it doubles up to
/// [`MAX_ACCEPT_PAUSE`] while the errors go on.
const FIRST_ACCEPT_PAUSE: Duration = Duration::from_millis(10);
const MAX_ACCEPT_PAUSE: Duration = Duration::from_secs(1);
/// The largest message a client may send (its requests are small JSON).
const MAX_CLIENT_MESSAGE: usize = 64 * 1024;
/// The most the WebSocket may hold unsent for a client (a frame in flight
/// and replies); a client that lets more build up is disconnected.
const MAX_UNSENT: usize = 512 * 1024;
/// Kernel send buffer of a client's socket: bounds what a client that does
/// not read holds in the kernel, and lets it fall behind (and go) in well
/// under a second instead of after megabytes.
const SEND_BUFFER: usize = 128 * 1024;
/// The answer to a connection refused before its handshake.
const REFUSED: &[u8] =
    b"HTTP/1.1 503 Service Unavailable\r\nConnection: close\r\nContent-Length: 0\r\n\r\n";

/// What the control loop's side and the publisher thread share.
pub(super) struct Shared {
    /// Set when the live view is dropped: the thread ends.
    pub stop: AtomicBool,
    /// Clients connected (handshake completed).
    pub clients: AtomicUsize,
}

fn ws_config() -> WebSocketConfig {
    WebSocketConfig::default()
        .read_buffer_size(4096)
        .write_buffer_size(0)
        .max_write_buffer_size(MAX_UNSENT)
        .max_message_size(Some(MAX_CLIENT_MESSAGE))
        .max_frame_size(Some(MAX_CLIENT_MESSAGE))
}

/// Picks the subprotocol and refuses a client over the limit, at the moment
/// its request has arrived.
struct Gate {
    shared: Arc<Shared>,
    max_clients: usize,
}

fn refusal(status: StatusCode, text: String) -> ErrorResponse {
    let mut r = ErrorResponse::new(Some(text));
    *r.status_mut() = status;
    r
}

impl Callback for Gate {
    fn on_request(
        self,
        request: &Request,
        mut response: Response,
    ) -> Result<Response, ErrorResponse> {
        let offered: Vec<&str> = request
            .headers()
            .get_all("sec-websocket-protocol")
            .iter()
            .flat_map(|h| h.to_str().unwrap_or_default().split(','))
            .map(str::trim)
            .collect();
        let Some(chosen) = SUBPROTOCOLS.iter().find(|p| offered.contains(p)) else {
            return Err(refusal(
                StatusCode::BAD_REQUEST,
                format!("the live view speaks the subprotocol {}", SUBPROTOCOLS[0]),
            ));
        };
        if self.shared.clients.load(Ordering::Relaxed) >= self.max_clients {
            return Err(refusal(
                StatusCode::SERVICE_UNAVAILABLE,
                format!("the live view serves at most {} clients", self.max_clients),
            ));
        }
        response
            .headers_mut()
            .insert("sec-websocket-protocol", HeaderValue::from_static(chosen));
        Ok(response)
    }
}

/// A connection in its handshake.
struct Pending {
    mid: MidHandshake<ServerHandshake<TcpStream, Gate>>,
    deadline: Instant,
}

/// A request of a client, as far as the server reads it.
#[derive(Deserialize)]
struct SubscribeMsg {
    subscriptions: Vec<Subscription>,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct Subscription {
    id: u32,
    channel_id: u64,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct UnsubscribeMsg {
    subscription_ids: Vec<u32>,
}

/// A connected client.
struct Client {
    ws: WebSocket<TcpStream>,
    /// The subscription id for each channel, if subscribed.
    subscriptions: [Option<u32>; CHANNELS],
    queue: VecDeque<Outgoing>,
    /// The socket took less than was written: nothing more is written
    /// until it has taken the rest.
    blocked: bool,
    /// Since when messages have been dropped for this client without it
    /// catching up.
    behind_since: Option<Instant>,
    last_heard: Instant,
    next_ping: Instant,
    /// Bits of the channels subscribed since the last round: they are sent
    /// the latest command and state at once.
    fresh: u8,
}

/// Why a client is disconnected.
#[derive(Debug)]
enum Gone {
    Closed,
    Behind,
    Silent,
}

impl Client {
    fn new(ws: WebSocket<TcpStream>, now: Instant) -> Self {
        Client {
            ws,
            subscriptions: [None; CHANNELS],
            queue: VecDeque::with_capacity(CLIENT_QUEUE),
            blocked: false,
            behind_since: None,
            last_heard: now,
            next_ping: now + PING_INTERVAL,
            fresh: 0,
        }
    }

    /// Bits of the channels subscribed.
    fn wanted(&self) -> u8 {
        self.subscriptions
            .iter()
            .enumerate()
            .filter(|(_, s)| s.is_some())
            .fold(0, |m, (i, _)| m | (1 << i))
    }

    /// Queues `out` if subscribed; a full queue drops its oldest message.
    fn enqueue(&mut self, out: &Outgoing, now: Instant) {
        if self.subscriptions[out.channel].is_none() {
            return;
        }
        if self.queue.len() >= CLIENT_QUEUE {
            self.queue.pop_front();
            self.behind_since.get_or_insert(now);
        }
        self.queue.push_back(out.clone());
    }

    /// Writes `msg`. When the socket is full the message is kept by the
    /// WebSocket (to go out once the socket takes it) and the client is
    /// marked blocked.
    fn write(&mut self, msg: Message) -> Result<(), Gone> {
        match self.ws.write(msg) {
            Ok(()) => Ok(()),
            Err(tungstenite::Error::Io(e)) if e.kind() == ErrorKind::WouldBlock => {
                self.blocked = true;
                Ok(())
            }
            Err(_) => Err(Gone::Closed),
        }
    }

    fn status(&mut self, level: u8, text: &str) -> Result<(), Gone> {
        self.write(Message::text(messages::status(level, text)))
    }

    /// One round: reads the client's requests, writes what is queued, pings,
    /// and says whether the client has to go.
    fn service(&mut self, now: Instant) -> Result<(), Gone> {
        for _ in 0..READS_PER_ROUND {
            match self.ws.read() {
                Ok(msg) => {
                    self.last_heard = now;
                    self.handle(msg)?;
                }
                Err(tungstenite::Error::Io(e)) if e.kind() == ErrorKind::WouldBlock => break,
                Err(_) => return Err(Gone::Closed),
            }
        }
        if self.blocked {
            match self.ws.flush() {
                Ok(()) => self.blocked = false,
                Err(tungstenite::Error::Io(e)) if e.kind() == ErrorKind::WouldBlock => {}
                Err(_) => return Err(Gone::Closed),
            }
        }
        while !self.blocked {
            let Some(out) = self.queue.pop_front() else {
                break;
            };
            // Unsubscribed since it was queued: not sent.
            let Some(id) = self.subscriptions[out.channel] else {
                continue;
            };
            let mut data = Vec::with_capacity(13 + out.payload.len());
            data.push(1);
            data.extend_from_slice(&id.to_le_bytes());
            data.extend_from_slice(&out.log_time.to_le_bytes());
            data.extend_from_slice(&out.payload);
            self.write(Message::binary(data))?;
        }
        if self.queue.is_empty() && !self.blocked {
            self.behind_since = None;
        }
        if self
            .behind_since
            .is_some_and(|t| now.duration_since(t) > BEHIND_LIMIT)
        {
            return Err(Gone::Behind);
        }
        if now.duration_since(self.last_heard) > SILENCE_LIMIT {
            return Err(Gone::Silent);
        }
        if now >= self.next_ping {
            self.next_ping = now + PING_INTERVAL;
            self.write(Message::Ping(Default::default()))?;
        }
        Ok(())
    }

    /// Answers one message of the client: subscriptions are kept; anything
    /// that would need a capability is refused with an error status.
    fn handle(&mut self, msg: Message) -> Result<(), Gone> {
        match msg {
            Message::Text(text) => self.handle_json(text.as_str()),
            Message::Binary(b) => match b.first() {
                Some(1) => self.status(2, &refused("clientPublish", "publishing")),
                Some(2) => self.status(2, &refused("services", "service calls")),
                _ => self.status(2, "unknown binary message"),
            },
            // Pings are answered by the WebSocket itself; a close is
            // answered there too and ends the connection on the next read.
            _ => Ok(()),
        }
    }

    fn handle_json(&mut self, text: &str) -> Result<(), Gone> {
        let Ok(value) = serde_json::from_str::<serde_json::Value>(text) else {
            return self.status(2, "a message that is not JSON");
        };
        let op = value["op"].as_str().unwrap_or_default().to_string();
        match op.as_str() {
            "subscribe" => match serde_json::from_value::<SubscribeMsg>(value) {
                Ok(m) => {
                    for s in m.subscriptions {
                        self.subscribe(s)?;
                    }
                    Ok(())
                }
                Err(e) => self.status(2, &format!("a subscribe that cannot be read: {e}")),
            },
            "unsubscribe" => match serde_json::from_value::<UnsubscribeMsg>(value) {
                Ok(m) => {
                    for slot in &mut self.subscriptions {
                        if slot.is_some_and(|id| m.subscription_ids.contains(&id)) {
                            *slot = None;
                        }
                    }
                    Ok(())
                }
                Err(e) => self.status(2, &format!("an unsubscribe that cannot be read: {e}")),
            },
            "advertise" | "unadvertise" => self.status(2, &refused("clientPublish", "publishing")),
            "getParameters"
            | "setParameters"
            | "subscribeParameterUpdates"
            | "unsubscribeParameterUpdates" => self.status(2, &refused("parameters", "parameters")),
            "subscribeConnectionGraph" | "unsubscribeConnectionGraph" => {
                self.status(2, &refused("connectionGraph", "the connection graph"))
            }
            "fetchAsset" => self.status(2, &refused("assets", "assets")),
            _ => self.status(
                2,
                &format!("unknown operation {:?}", crate::excerpt::excerpt(&op)),
            ),
        }
    }

    fn subscribe(&mut self, s: Subscription) -> Result<(), Gone> {
        let Some(channel) = messages::channel_index(s.channel_id) else {
            return self.status(1, &format!("channel {} is not advertised", s.channel_id));
        };
        if self.subscriptions.contains(&Some(s.id)) {
            return self.status(1, &format!("subscription id {} is already in use", s.id));
        }
        if self.subscriptions[channel].is_some() {
            return self.status(
                1,
                &format!("channel {} is already subscribed", s.channel_id),
            );
        }
        self.subscriptions[channel] = Some(s.id);
        self.fresh |= 1 << channel;
        Ok(())
    }
}

fn refused(capability: &str, what: &str) -> String {
    format!("the live view is read-only: no {what} (the server has no {capability} capability)")
}

/// The publisher's state.
struct Server {
    listener: TcpListener,
    shared: Arc<Shared>,
    options: LiveOptions,
    pending: Vec<Pending>,
    clients: Vec<Client>,
    server_info: Utf8Bytes,
    advertise: Utf8Bytes,
    /// Accepting waits until then after an accept error.
    accept_paused_until: Option<Instant>,
    accept_pause: Duration,
}

impl Server {
    /// Accepts what is waiting, up to [`ACCEPTS_PER_ROUND`].
    fn accept(&mut self, now: Instant) {
        if self.accept_paused_until.is_some_and(|t| now < t) {
            return;
        }
        self.accept_paused_until = None;
        for _ in 0..ACCEPTS_PER_ROUND {
            match self.listener.accept() {
                Ok((stream, _)) => {
                    self.accept_pause = FIRST_ACCEPT_PAUSE;
                    self.admit(stream, now);
                }
                Err(e) if e.kind() == ErrorKind::WouldBlock => return,
                // The peer gave up between its connect and the accept.
                Err(e)
                    if matches!(
                        e.kind(),
                        ErrorKind::Interrupted
                            | ErrorKind::ConnectionAborted
                            | ErrorKind::ConnectionReset
                    ) => {}
                // Out of file descriptors or memory, or worse: wait and go
                // on. The connections wait in the kernel's backlog.
                Err(e) => {
                    if self.accept_pause == FIRST_ACCEPT_PAUSE {
                        note(format_args!(
                            "live view: cannot accept a connection ({e}); accepting again in a moment"
                        ));
                    }
                    self.accept_paused_until = Some(now + self.accept_pause);
                    self.accept_pause = (self.accept_pause * 2).min(MAX_ACCEPT_PAUSE);
                    return;
                }
            }
        }
    }

    /// Starts the handshake of a new connection, or refuses it when too many
    /// are in their handshake.
    fn admit(&mut self, mut stream: TcpStream, now: Instant) {
        if stream.set_nonblocking(true).is_err() {
            return;
        }
        let _ = stream.set_nodelay(true);
        let _ =
            nix::sys::socket::setsockopt(&stream, nix::sys::socket::sockopt::SndBuf, &SEND_BUFFER);
        if self.pending.len() >= MAX_HANDSHAKES {
            // One try, never waiting; closed either way.
            let _ = stream.write(REFUSED);
            return;
        }
        let gate = Gate {
            shared: Arc::clone(&self.shared),
            max_clients: self.options.max_clients,
        };
        match tungstenite::accept_hdr_with_config(stream, gate, Some(ws_config())) {
            Ok(ws) => self.register(ws, now),
            Err(HandshakeError::Interrupted(mid)) => self.pending.push(Pending {
                mid,
                deadline: now + HANDSHAKE_TIMEOUT,
            }),
            Err(HandshakeError::Failure(_)) => {}
        }
    }

    /// Moves the handshakes on; drops those past their deadline.
    fn handshakes(&mut self, now: Instant) {
        for p in std::mem::take(&mut self.pending) {
            if now >= p.deadline {
                continue;
            }
            match p.mid.handshake() {
                Ok(ws) => self.register(ws, now),
                Err(HandshakeError::Interrupted(mid)) => self.pending.push(Pending {
                    mid,
                    deadline: p.deadline,
                }),
                Err(HandshakeError::Failure(_)) => {}
            }
        }
    }

    /// A client whose handshake is done: it is sent the server info and the
    /// channels.
    fn register(&mut self, ws: WebSocket<TcpStream>, now: Instant) {
        if self.clients.len() >= self.options.max_clients {
            return;
        }
        let mut client = Client::new(ws, now);
        let hello = client
            .write(Message::Text(self.server_info.clone()))
            .and_then(|()| client.write(Message::Text(self.advertise.clone())));
        if hello.is_ok() {
            self.clients.push(client);
            self.shared
                .clients
                .store(self.clients.len(), Ordering::Relaxed);
        }
    }

    /// Waits until a socket is ready or [`POLL_INTERVAL`] has passed.
    fn wait(&self) {
        let mut fds = Vec::with_capacity(1 + self.pending.len() + self.clients.len());
        if self.accept_paused_until.is_none() {
            fds.push(PollFd::new(self.listener.as_fd(), PollFlags::POLLIN));
        }
        for p in &self.pending {
            fds.push(PollFd::new(
                p.mid.get_ref().get_ref().as_fd(),
                PollFlags::POLLIN,
            ));
        }
        for c in &self.clients {
            let mut flags = PollFlags::POLLIN;
            if c.blocked {
                flags |= PollFlags::POLLOUT;
            }
            fds.push(PollFd::new(c.ws.get_ref().as_fd(), flags));
        }
        let timeout = PollTimeout::try_from(POLL_INTERVAL).unwrap_or(PollTimeout::ZERO);
        if nix::poll::poll(&mut fds, timeout).is_err() {
            // Interrupted, or out of memory: wait the interval instead.
            std::thread::sleep(POLL_INTERVAL);
        }
    }
}

/// The publisher thread's loop, until the live view is dropped.
pub(super) fn run(
    listener: TcpListener,
    mut frames: triple_buffer::Output<Slot>,
    shared: &Arc<Shared>,
    finder: RowFinderConfig,
    options: LiveOptions,
) {
    let session = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let mut server = Server {
        listener,
        shared: Arc::clone(shared),
        options,
        pending: Vec::with_capacity(MAX_HANDSHAKES),
        clients: Vec::with_capacity(options.max_clients),
        server_info: messages::server_info(session).into(),
        advertise: messages::advertise().into(),
        accept_paused_until: None,
        accept_pause: FIRST_ACCEPT_PAUSE,
    };
    let mut encoder = Encoder::new(finder);
    let mut out = Vec::with_capacity(CHANNELS);
    while !shared.stop.load(Ordering::Relaxed) {
        server.wait();
        let now = Instant::now();
        server.accept(now);
        server.handshakes(now);
        if frames.update() {
            let wanted = server.clients.iter().fold(0, |m, c| m | c.wanted());
            encoder.encode(frames.peek_output_buffer(), wanted, &mut out);
            for c in &mut server.clients {
                for o in &out {
                    c.enqueue(o, now);
                }
            }
        }
        for c in &mut server.clients {
            for channel in [messages::COMMAND, messages::STATE] {
                if c.fresh & (1 << channel) != 0 {
                    if let Some(latest) = encoder.latest(channel) {
                        c.enqueue(latest, now);
                    }
                }
            }
            c.fresh = 0;
        }
        let before = server.clients.len();
        server.clients.retain_mut(|c| match c.service(now) {
            Ok(()) => true,
            Err(Gone::Closed) => false,
            Err(why) => {
                let peer = c.ws.get_ref().peer_addr().ok();
                let _ = c.ws.get_mut().shutdown(std::net::Shutdown::Both);
                note(format_args!(
                    "live view: disconnected {}: {}",
                    peer.map_or_else(|| "a client".into(), |p| p.to_string()),
                    match why {
                        Gone::Behind => "it stayed behind",
                        _ => "it went silent",
                    }
                ));
                false
            }
        });
        if server.clients.len() != before {
            shared
                .clients
                .store(server.clients.len(), Ordering::Relaxed);
        }
    }
}
