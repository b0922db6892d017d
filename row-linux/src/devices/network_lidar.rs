//! The UST-10LX over the network as a non-blocking [`row_hal::Lidar`].
//!
//! A reader thread owns the SCIP client (which blocks on the socket and
//! reconnects with backoff) and leaves the newest complete scan in a one-slot
//! mailbox; [`poll_scan`](row_hal::Lidar::poll_scan) takes it without waiting.
//! Scans are stamped with the host clock on arrival, the clock the navigator
//! polls with, so the staleness rules compare like with like; the sensor's own
//! 24-bit stamp goes along as [`Scan::sensor_stamp`], by which the navigator
//! tells a new scan from a frame sent again. A scan skipped
//! for corruption simply never arrives; a lost sensor is reported as
//! [`ErrorKind::Disconnected`] until it is back.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

use row_core::{Scan, UST10LX_BEAMS};
use row_hal::{ErrorKind, ErrorType, Lidar};

use super::clock::Clock;
use crate::scip::{ClientConfig, Ust10lx};

/// One-slot mailbox (scans are inline arrays: nothing here allocates).
#[derive(Default)]
struct Mailbox {
    scan: Scan<UST10LX_BEAMS>,
    fresh: bool,
    connected: bool,
    scans: u64,
    skipped: u64,
}

/// The network LiDAR. Dropping it stops the reader thread and the sensor (QT).
pub struct NetworkLidar {
    mailbox: Arc<Mutex<Mailbox>>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl NetworkLidar {
    /// Starts the reader thread for the sensor at `config.addr`, stamping
    /// scans with `clock`.
    pub fn spawn<C: Clock + Send + 'static>(
        config: ClientConfig,
        clock: C,
    ) -> std::io::Result<Self> {
        let mailbox = Arc::new(Mutex::new(Mailbox::default()));
        let stop = Arc::new(AtomicBool::new(false));
        let (m, s) = (Arc::clone(&mailbox), Arc::clone(&stop));
        let thread = std::thread::Builder::new()
            .name("ust10lx".into())
            .spawn(move || {
                let mut client = Ust10lx::new(config);
                let mut scan: Scan<UST10LX_BEAMS> = Scan::default();
                while !s.load(Ordering::Relaxed) {
                    let result = client.read_scan(&mut scan);
                    let stamp = clock.now();
                    let Ok(mut slot) = m.lock() else { break };
                    match result {
                        Ok(_) => {
                            // The client left the sensor's stamp in
                            // `scan.sensor_stamp`; only the host stamp changes.
                            scan.stamp = stamp;
                            // Newest wins: an unread older scan is simply replaced.
                            slot.scan.clone_from(&scan);
                            slot.fresh = true;
                            slot.connected = true;
                            slot.scans += 1;
                        }
                        Err(e) => {
                            slot.connected = !e.disconnected();
                            slot.skipped += 1;
                        }
                    }
                }
                client.stop();
            })?;
        Ok(NetworkLidar {
            mailbox,
            stop,
            thread: Some(thread),
        })
    }

    /// Scans received and scans skipped (corrupt or refused) so far.
    pub fn counts(&self) -> (u64, u64) {
        self.mailbox
            .lock()
            .map(|m| (m.scans, m.skipped))
            .unwrap_or((0, 0))
    }
}

impl Drop for NetworkLidar {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The network LiDAR is unreachable (or its reader thread died).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LidarLost;

impl row_hal::Error for LidarLost {
    fn kind(&self) -> ErrorKind {
        ErrorKind::Disconnected
    }
}

impl ErrorType for NetworkLidar {
    type Error = LidarLost;
}

impl Lidar<UST10LX_BEAMS> for NetworkLidar {
    fn poll_scan(&mut self, scan: &mut Scan<UST10LX_BEAMS>) -> Result<bool, LidarLost> {
        let Ok(mut slot) = self.mailbox.lock() else {
            return Err(LidarLost);
        };
        if slot.fresh {
            scan.clone_from(&slot.scan);
            slot.fresh = false;
            return Ok(true);
        }
        // Before the first answer the sensor is still starting, not lost.
        if slot.connected || (slot.scans == 0 && slot.skipped == 0) {
            Ok(false)
        } else {
            Err(LidarLost)
        }
    }
}
