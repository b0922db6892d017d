//! Closed loop through the network: the navigator's scans come from
//! the virtual UST-10LX over loopback TCP through the real SCIP client
//! (`NetworkLidar`), while the gyro, the wheel odometry, the motors and the
//! robot's physics are row-sim's, in this process. `pl-ekf` drives 50 m of a
//! straight lane with no intervention.
//!
//! Simulated time and wall time are decoupled by running in lockstep:
//!
//! * at each LiDAR capture time (in simulated time) the link publishes the
//!   sensor's true pose to the emulator's scan source and asks for one scan;
//! * the scan source (a [`FieldScanSource`] behind a gate), called by the
//!   emulator when a streamed scan is due (its rotation clock is set to
//!   2 kHz, so: as soon as it can), waits until it is asked, then scans the
//!   field from that pose; when nobody asks within [`IDLE`] it serves an
//!   empty scan (no returns) so that the client's read timeout never fires;
//! * the `NetworkLidar` stamps each scan it receives with a [`Clock`] that
//!   reads the simulated time of the scan served last;
//! * the link waits (at most [`SCAN_WAIT`]) until the `NetworkLidar` hands
//!   over a non-empty scan with that stamp, discarding empty and older ones,
//!   and keeps it for the navigator's poll in the same 5 ms step, as the
//!   simulated LiDAR would.
//!
//! The sequence of poses, hence of scans, depends only on the seed, so the run
//! is deterministic. Its wall time is one round trip per scan: the emulator
//! wakes on its rotation clock (a 0.5 ms period here) and on client input
//! without socket timeouts, so a scan costs well under a millisecond of wall
//! time besides the simulation's own work, and the simulated sensor scans at
//! the UST-10LX's [`RATE_HZ`] (some 3,200 scans for the 55 m, in a few
//! seconds). Every wait is bounded and the whole test runs under a deadline.

use std::net::SocketAddr;
use std::sync::{Arc, Condvar, Mutex};
use std::time::Duration;

use row_core::{Instant, Scan, SensorStamp, UST10LX_BEAMS};
use row_hal::{ErrorType, Lidar};
use row_linux::devices::{Clock, LidarLost, NetworkLidar};
use row_linux::scip::emulator::{self, EmulatorConfig};
use row_linux::scip::{ClientConfig, ScanSource};
use row_linux::sim_scans::{Carrier, FieldScanSource};
use row_sim::{
    run_with_lidar, suite, Field, LidarLink, NoHooks, PipelineName, RunOptions, SensorPose,
};

mod support;
use support::within;

/// The simulated LiDAR's scan rate (simulated time).
const RATE_HZ: f32 = 40.0;
/// Longest the scan source waits for a request before serving an empty scan.
const IDLE: Duration = Duration::from_millis(100);
/// Longest the link waits for the scan it asked for.
const SCAN_WAIT: Duration = Duration::from_secs(2);
/// The whole test (it takes about 2 s).
const DEADLINE: Duration = Duration::from_secs(30);

/// Requests and deliveries between the simulation and the scan source.
#[derive(Default)]
struct Lockstep {
    state: Mutex<State>,
    asked: Condvar,
}

#[derive(Default)]
struct State {
    /// Scans asked for, and served, so far.
    requested: u64,
    served: u64,
    /// Simulated time of the scan asked for last, and of the one served last.
    requested_stamp: Instant,
    served_stamp: Instant,
    /// No more requests will come.
    done: bool,
}

impl Lockstep {
    fn request(&self, stamp: Instant) {
        if let Ok(mut s) = self.state.lock() {
            s.requested += 1;
            s.requested_stamp = stamp;
        }
        self.asked.notify_all();
    }

    /// Waits (at most `IDLE`) for a request not yet served; `true` if one came
    /// (it is then marked served).
    fn take_request(&self) -> bool {
        let Ok(guard) = self.state.lock() else {
            return false;
        };
        let Ok((mut s, _)) = self
            .asked
            .wait_timeout_while(guard, IDLE, |s| !s.done && s.requested == s.served)
        else {
            return false;
        };
        if s.requested > s.served {
            s.served = s.requested;
            s.served_stamp = s.requested_stamp;
            true
        } else {
            false
        }
    }

    fn finish(&self) {
        if let Ok(mut s) = self.state.lock() {
            s.done = true;
        }
        self.asked.notify_all();
    }

    fn served_stamp(&self) -> Instant {
        self.state
            .lock()
            .map(|s| s.served_stamp)
            .unwrap_or(Instant::ZERO)
    }
}

/// The emulator's scan source: a field scan from the requested pose when
/// asked, an empty scan otherwise.
struct GatedSource {
    inner: FieldScanSource,
    sync: Arc<Lockstep>,
}

impl ScanSource for GatedSource {
    fn next_scan(&mut self, ranges_m: &mut [f32], stamp_ms: u32) {
        if self.sync.take_request() {
            self.inner.next_scan(ranges_m, stamp_ms);
        } else {
            ranges_m.fill(f32::NAN);
        }
    }
}

/// Stamps received scans with the simulated time of the scan served last.
struct SimClock(Arc<Lockstep>);

impl Clock for SimClock {
    fn now(&self) -> Instant {
        self.0.served_stamp()
    }
}

/// What the navigator polls: the scan the link took from the network LiDAR
/// for the current capture time.
struct LockstepLidar {
    net: NetworkLidar,
    scan: Scan<UST10LX_BEAMS>,
    ready: bool,
}

impl ErrorType for LockstepLidar {
    type Error = LidarLost;
}

impl Lidar<UST10LX_BEAMS> for LockstepLidar {
    fn poll_scan(&mut self, scan: &mut Scan<UST10LX_BEAMS>) -> Result<bool, LidarLost> {
        if !self.ready {
            return Ok(false);
        }
        self.ready = false;
        scan.clone_from(&self.scan);
        // The emulator runs fast-forward, so its sensor stamps count wall
        // time; in lockstep the sensor's clock is the simulated one, as the
        // host clock is (SimClock).
        let ms = scan.stamp.as_micros() / 1000 % (1 << 24);
        scan.sensor_stamp = u32::try_from(ms).ok().map(SensorStamp::scip);
        Ok(true)
    }
}

/// Publishes the pose, asks for a scan, waits for it.
struct NetLink {
    pose: Arc<Mutex<SensorPose>>,
    sync: Arc<Lockstep>,
    buffer: Scan<UST10LX_BEAMS>,
    delivered: u64,
    discarded: u64,
    missed: u64,
    errors: u64,
}

impl LidarLink<LockstepLidar> for NetLink {
    fn capture(&mut self, lidar: &mut LockstepLidar, pose: SensorPose, now: Instant) {
        if let Ok(mut p) = self.pose.lock() {
            *p = pose;
        }
        self.sync.request(now);
        let deadline = std::time::Instant::now() + SCAN_WAIT;
        while std::time::Instant::now() < deadline {
            match lidar.net.poll_scan(&mut self.buffer) {
                Ok(true)
                    if self.buffer.stamp == now
                        && self.buffer.raw().iter().any(|r| r.is_finite()) =>
                {
                    lidar.scan.clone_from(&self.buffer);
                    lidar.ready = true;
                    self.delivered += 1;
                    return;
                }
                // An empty scan or one for an earlier request.
                Ok(true) => self.discarded += 1,
                Ok(false) => std::thread::sleep(Duration::from_micros(50)),
                Err(LidarLost) => {
                    self.errors += 1;
                    std::thread::sleep(Duration::from_millis(1));
                }
            }
        }
        // No scan this time: the navigator sees its scans go stale and stops.
        self.missed += 1;
    }

    fn clear(&mut self, lidar: &mut LockstepLidar) {
        lidar.ready = false;
    }
}

#[test]
fn pl_ekf_drives_fifty_metres_on_scans_from_the_network() {
    within(DEADLINE, || {
        let wall = std::time::Instant::now();
        let mut spec = suite::lane_a();
        spec.length = 55.0;
        spec.lidar.rate = RATE_HZ;
        let seed = 2;
        let field = Field::generate(&spec, seed);
        let options = RunOptions::new(PipelineName::PlEkf, seed);

        let start = field.layout.centre(0.0);
        let pose = Arc::new(Mutex::new(SensorPose {
            x: start.x,
            y: start.y,
            yaw: start.theta,
        }));
        let sync = Arc::new(Lockstep::default());
        let source = GatedSource {
            inner: FieldScanSource::new(&spec, seed, Carrier::Shared(Arc::clone(&pose))),
            sync: Arc::clone(&sync),
        };
        let mut config = EmulatorConfig::new(SocketAddr::from(([127, 0, 0, 1], 0)));
        config.scan_rate_hz = 2000.0;
        let server = emulator::start(config, source).expect("emulator starts");

        let mut client = ClientConfig::new(server.local_addr());
        client.connect_timeout = Duration::from_millis(500);
        client.read_timeout = Duration::from_millis(500);
        client.backoff_initial = Duration::from_millis(10);
        client.backoff_max = Duration::from_millis(100);
        let net = NetworkLidar::spawn(client, SimClock(Arc::clone(&sync))).expect("reader starts");
        let lidar = LockstepLidar {
            net,
            scan: Scan::default(),
            ready: false,
        };
        let mut link = NetLink {
            pose,
            sync: Arc::clone(&sync),
            buffer: Scan::default(),
            delivered: 0,
            discarded: 0,
            missed: 0,
            errors: 0,
        };

        let result = run_with_lidar(&field, &options, &mut NoHooks, lidar, &mut link);

        // Let the source stop waiting, then close the client and the server.
        sync.finish();
        let connections = server.connections();
        server.stop();
        let result = result.expect("the run is configured right");
        let elapsed = wall.elapsed();
        eprintln!(
            "network closed loop: {:.1} m, {} interventions, {} scans delivered, {} discarded, \
             {} missed, {} errors, {:.1} sim s in {:.1} s",
            result.distance_m,
            result.interventions.total,
            link.delivered,
            link.discarded,
            link.missed,
            link.errors,
            result.sim_seconds,
            elapsed.as_secs_f64()
        );
        assert_eq!(link.missed, 0, "scans the network did not deliver in time");
        assert_eq!(connections, 1, "the client reconnected");
        assert_eq!(result.interventions.total, 0, "{:?}", result.events);
        assert_eq!(result.end_of_lane, 1);
        assert!(result.distance_m >= 50.0, "{}", result.distance_m);
        // Every scan the navigator processed came through the network.
        let expected = (result.sim_seconds * f64::from(RATE_HZ)) as u64;
        assert!(
            result.scans + 2 >= expected && result.scans <= link.delivered,
            "{} scans processed, {} delivered, {expected} expected",
            result.scans,
            link.delivered
        );
        assert!(result.rmse.heading_deg < 5.0, "{:?}", result.rmse);
    });
}
