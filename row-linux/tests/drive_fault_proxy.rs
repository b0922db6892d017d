//! `row-follow drive` behind a fault proxy: the virtual UST-10LX → a loopback
//! proxy that passes, freezes (re-sends the last scan every 25 ms, as a frozen
//! sensor or a replaying switch would), stalls (sends nothing), drops the
//! connection or sends garbage → `drive` on a temporary sysfs PWM tree.
//!
//! For each fault both outputs must read 1.5 ms within 200 ms, stay there
//! while the fault lasts, and driving must resume once the proxy passes
//! scans again; SIGTERM leaves 1.5 ms. The measured times are printed
//! (`cargo test -p row-linux --test drive_fault_proxy -- --nocapture`).
//! Loopback only; every wait is bounded.

use std::io::{Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use row_linux::devices::sysfs_pwm::create_fake_pwm_chip;

mod drive_support;
use drive_support::{
    both, config, moving, neutral, recorded_states, spawn_drive, start_emulator, wait_for,
};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
enum Mode {
    Pass = 0,
    Freeze = 1,
    Stall = 2,
    Drop = 3,
    Garbage = 4,
}

impl Mode {
    fn from_u8(v: u8) -> Mode {
        match v {
            1 => Mode::Freeze,
            2 => Mode::Stall,
            3 => Mode::Drop,
            4 => Mode::Garbage,
            _ => Mode::Pass,
        }
    }
}

/// State shared by the proxy's threads.
struct Shared {
    mode: AtomicU8,
    stop: AtomicBool,
    /// The last streamed scan reply forwarded, re-sent while frozen.
    last_scan: Mutex<Vec<u8>>,
}

impl Shared {
    fn mode(&self) -> Mode {
        Mode::from_u8(self.mode.load(Ordering::SeqCst))
    }
}

/// The proxy: accepts the client, connects upstream, and between them
/// applies the current [`Mode`].
struct Proxy {
    shared: Arc<Shared>,
    addr: SocketAddr,
    thread: Option<JoinHandle<()>>,
}

impl Proxy {
    fn start(upstream: SocketAddr) -> Proxy {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        listener.set_nonblocking(true).unwrap();
        let addr = listener.local_addr().unwrap();
        let shared = Arc::new(Shared {
            mode: AtomicU8::new(Mode::Pass as u8),
            stop: AtomicBool::new(false),
            last_scan: Mutex::new(Vec::new()),
        });
        let s = Arc::clone(&shared);
        let thread = std::thread::spawn(move || accept_loop(listener, upstream, s));
        Proxy {
            shared,
            addr,
            thread: Some(thread),
        }
    }

    fn set(&self, mode: Mode) {
        self.shared.mode.store(mode as u8, Ordering::SeqCst);
    }
}

impl Drop for Proxy {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn accept_loop(listener: TcpListener, upstream: SocketAddr, shared: Arc<Shared>) {
    let mut sessions: Vec<JoinHandle<()>> = Vec::new();
    while !shared.stop.load(Ordering::SeqCst) {
        match listener.accept() {
            Ok((client, _)) => {
                if shared.mode() == Mode::Drop {
                    // Refuse while dropping: closed at once.
                    drop(client);
                    continue;
                }
                let s = Arc::clone(&shared);
                sessions.push(std::thread::spawn(move || session(client, upstream, s)));
            }
            Err(_) => std::thread::sleep(Duration::from_millis(2)),
        }
    }
    for t in sessions {
        let _ = t.join();
    }
}

/// One client connection: client → upstream copied as is; upstream → client
/// reply by reply (SCIP replies end with an empty line) as the mode says; a
/// ticker re-sends the last scan while frozen and garbage while garbling.
fn session(client: TcpStream, upstream: SocketAddr, shared: Arc<Shared>) {
    let Ok(up) = TcpStream::connect_timeout(&upstream, Duration::from_secs(1)) else {
        return;
    };
    let _ = client.set_nodelay(true);
    let _ = up.set_nodelay(true);
    let _ = up.set_read_timeout(Some(Duration::from_millis(20)));
    let _ = client.set_read_timeout(Some(Duration::from_millis(20)));
    let to_client = Arc::new(Mutex::new(client.try_clone().unwrap()));
    let ended = Arc::new(AtomicBool::new(false));

    // Client → upstream.
    let (mut c_in, mut u_out) = (client.try_clone().unwrap(), up.try_clone().unwrap());
    let (e1, s1) = (Arc::clone(&ended), Arc::clone(&shared));
    let forward = std::thread::spawn(move || {
        let mut buf = [0u8; 4096];
        while !e1.load(Ordering::SeqCst) && !s1.stop.load(Ordering::SeqCst) {
            match c_in.read(&mut buf) {
                Ok(0) => break,
                Ok(n) => {
                    if u_out.write_all(&buf[..n]).is_err() {
                        break;
                    }
                }
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                    ) => {}
                Err(_) => break,
            }
        }
        e1.store(true, Ordering::SeqCst);
    });

    // The ticker: frozen and garbage frames every 25 ms; drops the session.
    let (e2, s2, out2) = (
        Arc::clone(&ended),
        Arc::clone(&shared),
        Arc::clone(&to_client),
    );
    let ticker = std::thread::spawn(move || {
        let mut k: u32 = 0;
        while !e2.load(Ordering::SeqCst) && !s2.stop.load(Ordering::SeqCst) {
            std::thread::sleep(Duration::from_millis(25));
            k = k.wrapping_add(1);
            let frame = match s2.mode() {
                Mode::Freeze => s2.last_scan.lock().unwrap().clone(),
                Mode::Garbage => {
                    // A scan-sized reply whose bytes are wrong: flipped data
                    // characters break every line's checksum.
                    let mut f = s2.last_scan.lock().unwrap().clone();
                    let n = f.len();
                    for (i, b) in f.iter_mut().enumerate() {
                        if i > 30 && i + 3 < n && *b != b'\n' && (i as u32 + k) % 5 == 0 {
                            *b = b'0' + ((*b + 7) % 64);
                        }
                    }
                    f
                }
                Mode::Drop => {
                    e2.store(true, Ordering::SeqCst);
                    break;
                }
                Mode::Pass | Mode::Stall => continue,
            };
            if !frame.is_empty() {
                let _ = out2.lock().unwrap().write_all(&frame);
            }
        }
    });

    // Upstream → client.
    let mut up_in = up.try_clone().unwrap();
    let mut pending: Vec<u8> = Vec::new();
    let mut buf = [0u8; 8192];
    while !ended.load(Ordering::SeqCst) && !shared.stop.load(Ordering::SeqCst) {
        match up_in.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => pending.extend_from_slice(&buf[..n]),
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) => {}
            Err(_) => break,
        }
        while let Some(end) = pending.windows(2).position(|w| w == b"\n\n") {
            let reply: Vec<u8> = pending.drain(..end + 2).collect();
            // A streamed scan: the `MD` echo with status 99 and data lines.
            let is_scan = reply.starts_with(b"MD") && reply.len() > 200;
            if shared.mode() == Mode::Pass {
                if is_scan {
                    *shared.last_scan.lock().unwrap() = reply.clone();
                }
                if to_client.lock().unwrap().write_all(&reply).is_err() {
                    ended.store(true, Ordering::SeqCst);
                }
            }
            // Otherwise the reply is swallowed: frozen, stalled or garbled.
        }
    }
    ended.store(true, Ordering::SeqCst);
    let _ = client.shutdown(Shutdown::Both);
    let _ = up.shutdown(Shutdown::Both);
    let _ = forward.join();
    let _ = ticker.join();
}

#[test]
fn frozen_stalled_dropped_or_garbled_scans_stop_the_motors_and_fresh_ones_resume_them() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("pwm");
    create_fake_pwm_chip(&root, 0, &[0, 1]).unwrap();
    let emu = start_emulator("127.0.0.1:0".parse().unwrap());
    let proxy = Proxy::start(emu.local_addr());
    let cfg = config(dir.path(), proxy.addr.port(), &root);
    let recording = dir.path().join("proxy.mcap");
    let mut driver = spawn_drive(&cfg, &recording, false);

    let started = wait_for(&root, Duration::from_secs(10), moving);
    assert!(started.is_some(), "never drove: {:?}", both(&root));
    eprintln!("driving {:?} after start", started.unwrap());

    for fault in [Mode::Freeze, Mode::Stall, Mode::Garbage, Mode::Drop] {
        // Drive for half a second first, on scans passed through.
        std::thread::sleep(Duration::from_millis(500));
        assert!(
            wait_for(&root, Duration::from_millis(100), moving).is_some(),
            "not driving before {fault:?}: {:?}",
            both(&root)
        );
        proxy.set(fault);
        let took = wait_for(&root, Duration::from_secs(2), neutral)
            .unwrap_or_else(|| panic!("{fault:?}: outputs never went neutral: {:?}", both(&root)));
        // It stays neutral while the fault lasts.
        std::thread::sleep(Duration::from_millis(400));
        assert_eq!(
            both(&root).map(|(l, r)| neutral(l, r)),
            Some(true),
            "{fault:?}: moved again during the fault"
        );
        proxy.set(Mode::Pass);
        let resumed = wait_for(&root, Duration::from_secs(10), moving);
        eprintln!("{fault:?}: both outputs neutral {took:?} after the fault began; driving again {resumed:?} after it ended");
        assert!(
            took <= Duration::from_millis(200),
            "{fault:?}: neutral only after {took:?}"
        );
        assert!(
            resumed.is_some(),
            "{fault:?}: did not resume: {:?}",
            both(&root)
        );
    }

    let status = driver.terminate();
    assert!(status.success(), "{status:?}");
    assert_eq!(
        both(&root).map(|(l, r)| neutral(l, r)),
        Some(true),
        "SIGTERM left {:?}",
        both(&root)
    );
    drop(proxy);
    emu.stop();

    // The recording names the frozen sensor as the reason for neutral.
    let states = recorded_states(&recording);
    assert!(
        states
            .iter()
            .any(|s| s == "neutral: scans are frozen (the sensor time stamp does not advance)"),
        "{states:?}"
    );
}
