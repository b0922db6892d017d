//! `row-follow drive` behind a fault proxy: the virtual UST-10LX → a loopback
//! proxy → `drive` on a temporary sysfs PWM tree. The proxy passes scans, or
//! applies one fault at a time:
//! - freezes (re-sends the last scan every 25 ms, stamp and all, as a
//!   frozen sensor or a replaying switch would), freezes the ranges only
//!   (the last scan again with advancing stamps), stalls (sends nothing),
//!   drops the connection or sends garbage;
//! - delivers late data: queues scans and delivers them at 20 Hz or at
//!   0.8× the rate, or holds each one 150 ms or 400 ms;
//! - shifts the sensor's clock 5 s back or ahead.
//!
//! For each fault both outputs must read 1.5 ms within 100 ms of the newest
//! data delivered turning 100 ms old (the data's age crossing the limit; for
//! a freeze of the ranges, within 100 ms of the fault beginning), stay there
//! while the fault lasts, and driving must resume once the proxy passes
//! fresh scans again (a clock that jumped is fresh data on a new timeline:
//! driving resumes during the fault). SIGTERM leaves 1.5 ms. The measured
//! times are printed (`cargo test --release -p row-linux --test
//! drive_fault_proxy -- --nocapture`). Loopback only; every wait is bounded.

use std::collections::VecDeque;
use std::io::{Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

mod drive_support;
use drive_support::{
    both, config, fake_pwm, moving, neutral, recorded_states, spawn_drive, start_emulator, wait_for,
};

/// What the proxy does to the stream.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Mode {
    Pass,
    /// The last scan re-sent every 25 ms, unchanged.
    Freeze,
    /// The last scan re-sent every 25 ms with advancing stamps.
    FrozenRanges,
    Stall,
    Drop,
    Garbage,
    /// Every reply queued; the oldest delivered every `every_us`.
    Queue {
        every_us: u64,
    },
    /// Every reply delivered `ms` after it arrived.
    Delay {
        ms: u64,
    },
    /// Every scan's stamp shifted by `ms` (24-bit wrap).
    Jump {
        ms: i64,
    },
}

/// State shared by the proxy's threads.
struct Shared {
    mode: Mutex<Mode>,
    stop: AtomicBool,
    /// The last streamed scan reply passed, re-sent while frozen.
    last_scan: Mutex<Vec<u8>>,
    /// Replies held back (late modes): when each arrived, and its bytes.
    held: Mutex<VecDeque<(Instant, Vec<u8>)>>,
    /// Every scan delivered to the client: when, and when it had arrived
    /// from the sensor.
    delivered: Mutex<Vec<(Instant, Instant)>>,
}

impl Shared {
    fn mode(&self) -> Mode {
        *self.mode.lock().unwrap()
    }

    fn log(&self, reply: &[u8], arrived: Instant) {
        if is_scan(reply) {
            self.delivered
                .lock()
                .unwrap()
                .push((Instant::now(), arrived));
        }
    }
}

/// A streamed scan: the `MD` echo with status 99 and data lines.
fn is_scan(reply: &[u8]) -> bool {
    reply.starts_with(b"MD") && reply.len() > 200
}

/// SCIP's check character of a line.
fn check_char(bytes: &[u8]) -> u8 {
    (bytes.iter().fold(0u8, |a, b| a.wrapping_add(*b)) & 0x3F) + 0x30
}

/// `reply` with its time stamp (the third line: four 6-bit characters and a
/// check character) moved by `shift_ms`, across the 24-bit wrap.
fn shift_stamp(reply: &[u8], shift_ms: i64) -> Vec<u8> {
    let lines: Vec<&[u8]> = reply.split(|b| *b == b'\n').collect();
    let Some(stamp) = lines.get(2).filter(|l| l.len() == 5) else {
        return reply.to_vec();
    };
    let raw = stamp[..4].iter().fold(0u32, |a, c| {
        (a << 6) | u32::from(c.wrapping_sub(0x30) & 0x3F)
    });
    let wrap = 1i64 << 24;
    let shifted = (i64::from(raw) + shift_ms).rem_euclid(wrap) as u32;
    let mut line: Vec<u8> = (0..4)
        .rev()
        .map(|i| ((shifted >> (6 * i)) & 0x3F) as u8 + 0x30)
        .collect();
    line.push(check_char(&line));
    let mut out = Vec::with_capacity(reply.len());
    for (i, l) in lines.iter().enumerate() {
        if i > 0 {
            out.push(b'\n');
        }
        out.extend_from_slice(if i == 2 { &line } else { l });
    }
    out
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
            mode: Mutex::new(Mode::Pass),
            stop: AtomicBool::new(false),
            last_scan: Mutex::new(Vec::new()),
            held: Mutex::new(VecDeque::new()),
            delivered: Mutex::new(Vec::new()),
        });
        let s = Arc::clone(&shared);
        let thread = std::thread::spawn(move || accept_loop(listener, upstream, s));
        Proxy {
            shared,
            addr,
            thread: Some(thread),
        }
    }

    /// Switches the mode; what a late mode still holds is dropped.
    fn set(&self, mode: Mode) -> Instant {
        let mut m = self.shared.mode.lock().unwrap();
        self.shared.held.lock().unwrap().clear();
        *m = mode;
        Instant::now()
    }

    /// When the newest data delivered by `t` had arrived from the sensor.
    fn newest_data_at(&self, t: Instant) -> Option<Instant> {
        let d = self.shared.delivered.lock().unwrap();
        d.iter()
            .filter(|(at, _)| *at <= t)
            .map(|(_, data)| *data)
            .max()
    }

    /// The first moment after `from` at which the newest data delivered is
    /// older than `limit`.
    fn age_crossed(&self, from: Instant, limit: Duration, until: Instant) -> Option<Instant> {
        let d = self.shared.delivered.lock().unwrap().clone();
        let mut t = from;
        while t < until {
            let newest = d
                .iter()
                .filter(|(at, _)| *at <= t)
                .map(|(_, data)| *data)
                .max()?;
            if t.duration_since(newest) > limit {
                return Some(t);
            }
            t += Duration::from_micros(250);
        }
        None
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

/// What the ticker sends every 25 ms in a freezing mode.
fn frozen_frame(shared: &Shared, mode: Mode, k: u32) -> Option<Vec<u8>> {
    let last = shared.last_scan.lock().unwrap().clone();
    match mode {
        Mode::Freeze => Some(last),
        Mode::FrozenRanges => Some(shift_stamp(&last, 25 * i64::from(k))),
        Mode::Garbage => {
            // A scan-sized reply whose bytes are wrong: flipped data
            // characters break every line's checksum.
            let mut f = last;
            let n = f.len();
            for (i, b) in f.iter_mut().enumerate() {
                if i > 30 && i + 3 < n && *b != b'\n' && (i as u32 + k) % 5 == 0 {
                    *b = b'0' + ((*b + 7) % 64);
                }
            }
            Some(f)
        }
        _ => None,
    }
}

/// One client connection: client → upstream copied as is; upstream → client
/// reply by reply (SCIP replies end with an empty line) as the mode says; a
/// ticker re-sends frozen or garbled scans every 25 ms and delivers what a
/// late mode holds when it is due.
fn session(client: TcpStream, upstream: SocketAddr, shared: Arc<Shared>) {
    let Ok(up) = TcpStream::connect_timeout(&upstream, Duration::from_secs(1)) else {
        return;
    };
    let _ = client.set_nodelay(true);
    let _ = up.set_nodelay(true);
    let _ = up.set_read_timeout(Some(Duration::from_millis(5)));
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
                Err(e) if read_timed_out(&e) => {}
                Err(_) => break,
            }
        }
        e1.store(true, Ordering::SeqCst);
    });

    // The ticker.
    let (e2, s2, out2) = (
        Arc::clone(&ended),
        Arc::clone(&shared),
        Arc::clone(&to_client),
    );
    let ticker = std::thread::spawn(move || {
        let mut k: u32 = 0;
        let mut next_frozen = Instant::now();
        let mut next_queued = Instant::now();
        let mut last_mode = Mode::Pass;
        while !e2.load(Ordering::SeqCst) && !s2.stop.load(Ordering::SeqCst) {
            std::thread::sleep(Duration::from_micros(500));
            let now = Instant::now();
            let mode = s2.mode();
            if mode != last_mode {
                // Frozen stamps advance from the last scan passed.
                k = 0;
                last_mode = mode;
            }
            let due: Option<(Instant, Vec<u8>)> = match mode {
                Mode::Drop => {
                    e2.store(true, Ordering::SeqCst);
                    break;
                }
                Mode::Queue { every_us } if now >= next_queued => {
                    next_queued = now + Duration::from_micros(every_us);
                    s2.held.lock().unwrap().pop_front()
                }
                Mode::Delay { ms } => {
                    let mut held = s2.held.lock().unwrap();
                    let ready = held.front().is_some_and(|(at, _)| {
                        now.duration_since(*at) >= Duration::from_millis(ms)
                    });
                    if ready {
                        held.pop_front()
                    } else {
                        None
                    }
                }
                Mode::Freeze | Mode::FrozenRanges | Mode::Garbage if now >= next_frozen => {
                    next_frozen = now + Duration::from_millis(25);
                    k = k.wrapping_add(1);
                    frozen_frame(&s2, mode, k).map(|f| (now, f))
                }
                _ => None,
            };
            if let Some((arrived, frame)) = due {
                let late = matches!(mode, Mode::Queue { .. } | Mode::Delay { .. });
                if !frame.is_empty() && out2.lock().unwrap().write_all(&frame).is_ok() && late {
                    s2.log(&frame, arrived);
                }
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
            Err(e) if read_timed_out(&e) => {}
            Err(_) => break,
        }
        while let Some(end) = pending.windows(2).position(|w| w == b"\n\n") {
            let reply: Vec<u8> = pending.drain(..end + 2).collect();
            let now = Instant::now();
            let mode = shared.mode.lock().unwrap();
            let out = match *mode {
                Mode::Pass => {
                    if is_scan(&reply) {
                        *shared.last_scan.lock().unwrap() = reply.clone();
                    }
                    Some(reply)
                }
                Mode::Jump { ms } => Some(shift_stamp(&reply, ms)),
                Mode::Queue { .. } | Mode::Delay { .. } => {
                    shared.held.lock().unwrap().push_back((now, reply));
                    None
                }
                // Swallowed: frozen, stalled or garbled.
                _ => None,
            };
            drop(mode);
            if let Some(out) = out {
                if to_client.lock().unwrap().write_all(&out).is_err() {
                    ended.store(true, Ordering::SeqCst);
                }
                shared.log(&out, now);
            }
        }
    }
    ended.store(true, Ordering::SeqCst);
    let _ = client.shutdown(Shutdown::Both);
    let _ = up.shutdown(Shutdown::Both);
    let _ = forward.join();
    let _ = ticker.join();
}

/// Samples both outputs every millisecond for `span`: when each sample was
/// taken and whether the robot was commanded to move.
fn watch(root: &Path, span: Duration) -> Vec<(Instant, bool)> {
    let end = Instant::now() + span;
    let mut out = Vec::new();
    while Instant::now() < end {
        if let Some((l, r)) = both(root) {
            out.push((Instant::now(), !neutral(l, r)));
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    out
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

#[test]
fn every_fault_stops_the_motors_within_100_ms_of_the_data_growing_old_and_fresh_data_resume_them() {
    let (dir, root) = fake_pwm();
    let emu = start_emulator("127.0.0.1:0".parse().unwrap());
    let proxy = Proxy::start(emu.local_addr());
    let cfg = config(dir.path(), proxy.addr.port(), &root);
    let recording = dir.path().join("proxy.mcap");
    let mut driver = spawn_drive(&cfg, &recording, false);

    let started = wait_for(&root, Duration::from_secs(10), moving);
    assert!(started.is_some(), "never drove: {:?}", both(&root));
    eprintln!("driving {:?} after start", started.unwrap());

    let limit = Duration::from_millis(100);
    let faults = [
        (Mode::Freeze, 600),
        (Mode::FrozenRanges, 600),
        (Mode::Stall, 600),
        (Mode::Garbage, 600),
        (Mode::Drop, 600),
        (Mode::Queue { every_us: 50_000 }, 1_500),
        (Mode::Queue { every_us: 31_250 }, 1_500),
        (Mode::Delay { ms: 150 }, 1_200),
        (Mode::Delay { ms: 400 }, 1_500),
        (Mode::Jump { ms: -5_000 }, 1_500),
        (Mode::Jump { ms: 5_000 }, 1_500),
    ];
    let mut failures = Vec::new();
    for (fault, span_ms) in faults {
        // Drive for half a second first, on scans passed through.
        std::thread::sleep(Duration::from_millis(500));
        if wait_for(&root, Duration::from_secs(2), moving).is_none() {
            failures.push(format!("not driving before {fault:?}"));
            continue;
        }
        let began = proxy.set(fault);
        let samples = watch(&root, Duration::from_millis(span_ms));
        let ended = proxy.set(Mode::Pass);
        let resumed = wait_for(&root, Duration::from_secs(10), moving);

        let first_neutral = samples.iter().find(|(_, m)| !m).map(|(t, _)| *t);
        let report = |what: &str| format!("{fault:?}: {what}");
        let Some(stopped) = first_neutral else {
            if matches!(fault, Mode::Jump { ms } if ms > 0) {
                // Fresh data on a clock that jumped ahead: it may drive on.
                eprintln!("{fault:?}: drove on, data fresh; driving {resumed:?} after it ended");
                continue;
            }
            failures.push(report("outputs never went neutral"));
            continue;
        };
        // The deadline: 100 ms after the newest data delivered turned
        // 100 ms old (after the fault began, for frozen ranges, whose
        // stamps keep the data young).
        let crossed = if fault == Mode::FrozenRanges {
            Some(began)
        } else {
            proxy.age_crossed(began - limit, limit, ended)
        };
        let since_began = stopped.duration_since(began);
        match crossed {
            Some(c) => {
                let after = stopped.saturating_duration_since(c);
                eprintln!(
                    "{fault:?}: neutral {:.1} ms after the fault began, {:.1} ms after the data turned 100 ms old; driving again {resumed:?} after it ended",
                    ms(since_began),
                    if stopped >= c { ms(after) } else { -ms(c.duration_since(stopped)) },
                );
                if after > limit {
                    failures.push(report(&format!(
                        "neutral {:.1} ms after the limit",
                        ms(after)
                    )));
                }
            }
            None if matches!(fault, Mode::Jump { .. }) => {
                eprintln!(
                    "{fault:?}: neutral {:.1} ms after the fault began (stamps refused until the new timeline holds); driving again {resumed:?} after it ended",
                    ms(since_began)
                );
            }
            None => failures.push(report("the data never grew old, yet the robot stopped")),
        }
        match fault {
            // A clock that jumped is fresh data on a new timeline: driving
            // resumes during the fault, on data younger than the limit.
            Mode::Jump { .. } => {
                let drove_again = samples.iter().any(|(t, m)| *m && *t > stopped);
                if !drove_again {
                    failures.push(report("did not drive again on the new timeline"));
                }
            }
            // It stays neutral while the fault lasts (late data never get
            // younger than half the limit, which driving again needs).
            _ => {
                let moved = samples
                    .iter()
                    .filter(|(t, m)| *m && *t > stopped)
                    .map(|(t, _)| {
                        let age = proxy.newest_data_at(*t).map(|d| ms(t.duration_since(d)));
                        (ms(t.duration_since(began)), age)
                    })
                    .next();
                if let Some((at, age)) = moved {
                    failures.push(report(&format!(
                        "moved again {at:.1} ms into the fault (data {age:?} ms old)"
                    )));
                }
            }
        }
        if resumed.is_none() {
            failures.push(report("did not resume"));
        }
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
    let states = recorded_states(&recording);
    assert!(failures.is_empty(), "{failures:#?}\nstates: {states:#?}");

    // The recording names the reasons for neutral.
    for reason in [
        "neutral: scans are frozen (the sensor time stamp does not advance)",
        "neutral: scans are frozen (identical returns while moving)",
    ] {
        assert!(states.iter().any(|s| s == reason), "{reason}: {states:?}");
    }
    assert!(
        states
            .iter()
            .any(|s| s == "neutral: scans are late (older than the age limit)"),
        "{states:?}"
    );
}

/// A read that found nothing before its timeout (not an error of the stream).
fn read_timed_out(e: &std::io::Error) -> bool {
    matches!(
        e.kind(),
        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
    )
}
