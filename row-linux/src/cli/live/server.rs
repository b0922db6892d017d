//! The control loop's side of the live view (see the [parent module](super)):
//! a frame goes into a triple buffer and the publisher thread
//! ([`super::connections`]) takes it from there.

use std::net::{SocketAddr, TcpListener};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Instant as StdInstant, SystemTime, UNIX_EPOCH};

use row_core::RowFinderConfig;
use row_hal::StopReason;

use super::connections::{self, Shared};
use super::slot::Slot;
use super::{LiveError, LiveFrame, LiveOptions, PublishCost, MAX_CLIENTS};

/// The live view: its publisher thread, and the buffer frames go through.
pub struct LiveView {
    input: triple_buffer::Input<Slot>,
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
    addr: SocketAddr,
    last_state: Option<(Option<StopReason>, bool)>,
    cost: PublishCost,
}

impl LiveView {
    /// Serves the live view on `addr` (port 0: any free port, see
    /// [`local_addr`](Self::local_addr)) with the default options; `finder`
    /// gives the box drawn.
    pub fn start(addr: SocketAddr, finder: RowFinderConfig) -> Result<Self, LiveError> {
        Self::start_with(addr, finder, LiveOptions::default())
    }

    /// Serves the live view on `addr` with `options`.
    pub fn start_with(
        addr: SocketAddr,
        finder: RowFinderConfig,
        options: LiveOptions,
    ) -> Result<Self, LiveError> {
        let fail = |message: String| LiveError { addr, message };
        if !(1..=MAX_CLIENTS).contains(&options.max_clients) {
            return Err(fail(format!(
                "the client limit must be 1 to {MAX_CLIENTS} (got {})",
                options.max_clients
            )));
        }
        let listener = TcpListener::bind(addr).map_err(|e| fail(e.to_string()))?;
        listener
            .set_nonblocking(true)
            .map_err(|e| fail(e.to_string()))?;
        let local = listener.local_addr().map_err(|e| fail(e.to_string()))?;
        let (input, output) = triple_buffer::triple_buffer(&Slot::empty());
        let shared = Arc::new(Shared {
            stop: AtomicBool::new(false),
            clients: AtomicUsize::new(0),
        });
        let s = Arc::clone(&shared);
        let thread = std::thread::Builder::new()
            .name("live-view".into())
            .spawn(move || connections::run(listener, output, &s, finder, options))
            .map_err(|e| fail(format!("cannot start the publisher thread: {e}")))?;
        Ok(LiveView {
            input,
            shared,
            thread: Some(thread),
            addr: local,
            last_state: None,
            cost: PublishCost::default(),
        })
    }

    /// The address served (with the port chosen if 0 was asked).
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// Clients connected now (handshake completed).
    pub fn clients(&self) -> usize {
        self.shared.clients.load(Ordering::Relaxed)
    }

    /// Time spent in [`publish`](Self::publish) so far.
    pub fn cost(&self) -> PublishCost {
        self.cost
    }

    /// Hands `frame` to the publisher when it has something to show: a scan,
    /// a step, or a change of state or motor setting. Never blocks, never
    /// allocates: the frame is copied into the triple buffer; if the
    /// publisher has not taken the previous one yet, that one is dropped.
    /// Only frames handed over are counted in [`cost`](Self::cost).
    pub fn publish(&mut self, frame: &LiveFrame<'_>) {
        let state = (frame.stopped, frame.motors_on);
        let changed = self.last_state != Some(state);
        if frame.scan.is_none() && frame.step.is_none() && !changed {
            return;
        }
        let started = StdInstant::now();
        let slot = self.input.input_buffer_mut();
        slot.has_scan = frame.scan.is_some();
        if let Some(scan) = frame.scan {
            slot.scan.clone_from(scan);
        }
        slot.step = frame.step.copied();
        slot.command = frame.command;
        slot.stopped = frame.stopped;
        slot.motors_on = frame.motors_on;
        slot.stamp_ns = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX));
        if self.input.publish() {
            self.cost.dropped += 1;
        }
        self.last_state = Some(state);
        let took = started.elapsed();
        self.cost.frames += 1;
        self.cost.total += took;
        self.cost.max = self.cost.max.max(took);
    }
}

impl Drop for LiveView {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Relaxed);
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}
