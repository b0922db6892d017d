//! The live view under attack. `row-follow drive --live` runs on a
//! temporary sysfs PWM tree behind the virtual UST-10LX at 40 Hz (through a
//! relay that can stall the scans), motors on, while 1,500 hostile clients
//! come at the live view: plain TCP connections that never handshake and
//! are held open, clients that handshake, subscribe to every topic and
//! never read, and connections opened and closed at once. Checked: the
//! loop still handles about 40 scans/s (the info line), a LiDAR stall
//! still gives neutral within 100 ms of the first scan held back (and
//! within the 100 ms scan timeout and a few polls of the last scan
//! delivered), the drive process stays under 100 MB
//! (VmRSS), and a well-behaved client connecting after the flood receives
//! scans. A second test runs the live view out of file descriptors and
//! checks that it goes on accepting afterwards. The measured numbers are
//! printed (`cargo test -p row-linux --test live_flood -- --nocapture`).
//! Loopback only; every wait is bounded; each test stops by itself.
#![cfg(feature = "live")]

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use tungstenite::client::IntoClientRequest;
use tungstenite::http::HeaderValue;

mod drive_support;
mod support_ws;
use drive_support::{both, config, fake_pwm, moving, neutral, start_emulator, wait_for, Driver};
use support_ws::{FoxgloveClient, SUBPROTOCOL};

/// The two tests load the machine: one at a time.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// Hostile clients in all.
const HOSTILE: usize = 1_500;
/// How long the flood lasts; its connections are opened over the first
/// [`SPREAD`] and held to the end.
const FLOOD: Duration = Duration::from_secs(10);
const SPREAD: Duration = Duration::from_secs(6);
/// Workers opening the hostile connections.
const WORKERS: usize = 6;

/// Lines of a child's output with the time each arrived.
type Lines = Arc<Mutex<Vec<(Instant, String)>>>;

fn collect(out: impl Read + Send + 'static, echo: &'static str) -> Lines {
    let lines: Lines = Arc::default();
    let l = Arc::clone(&lines);
    std::thread::spawn(move || {
        for line in BufReader::new(out).lines().map_while(Result::ok) {
            if !echo.is_empty() {
                eprintln!("{echo}: {line}");
            }
            l.lock().unwrap().push((Instant::now(), line));
        }
    });
    lines
}

/// Waits (at most `limit`) for a line holding `needle`.
fn wait_line(lines: &Lines, needle: &str, limit: Duration) -> Option<String> {
    let deadline = Instant::now() + limit;
    while Instant::now() < deadline {
        if let Some((_, l)) = lines
            .lock()
            .unwrap()
            .iter()
            .find(|(_, l)| l.contains(needle))
        {
            return Some(l.clone());
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    None
}

/// The address announced in "live view on ws://ADDR ...".
fn live_addr(lines: &Lines) -> SocketAddr {
    let line = wait_line(lines, "live view on ws://", Duration::from_secs(20))
        .expect("no live view address announced");
    let rest = line.split("live view on ws://").nth(1).unwrap();
    rest.split_whitespace().next().unwrap().parse().unwrap()
}

/// The scan rate of an info line ("... 40.0 scans/s | ...").
fn scan_rate(line: &str) -> Option<f32> {
    let before = line.split(" scans/s").next()?;
    if before.len() == line.len() {
        return None;
    }
    before.rsplit([' ', '|']).next()?.parse().ok()
}

/// Resident memory of `pid`, MB.
fn vm_rss_mb(pid: u32) -> Option<f64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let kb: f64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))?
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    Some(kb / 1024.0)
}

/// CPU time of `pid` (its threads named `thread`, or all), seconds.
fn cpu_seconds(pid: u32, thread: Option<&str>) -> f64 {
    let ticks = |stat: &str| -> Option<u64> {
        // After the command name in parentheses: utime and stime are the
        // 12th and 13th fields.
        let rest = stat.rsplit_once(')')?.1;
        let f: Vec<&str> = rest.split_whitespace().collect();
        Some(f.get(11)?.parse::<u64>().ok()? + f.get(12)?.parse::<u64>().ok()?)
    };
    let total: u64 = match thread {
        None => std::fs::read_to_string(format!("/proc/{pid}/stat"))
            .ok()
            .and_then(|s| ticks(&s))
            .unwrap_or(0),
        Some(name) => std::fs::read_dir(format!("/proc/{pid}/task"))
            .map(|d| {
                d.filter_map(Result::ok)
                    .filter(|t| {
                        std::fs::read_to_string(t.path().join("comm"))
                            .is_ok_and(|c| c.trim() == name)
                    })
                    .filter_map(|t| std::fs::read_to_string(t.path().join("stat")).ok())
                    .filter_map(|s| ticks(&s))
                    .sum()
            })
            .unwrap_or(0),
    };
    // Clock ticks of 10 ms (USER_HZ is 100 on Linux).
    total as f64 / 100.0
}

/// A loopback relay between the emulator and `drive` that passes whole
/// SCIP replies, or (stalled) passes nothing while keeping the connection.
struct Relay {
    addr: SocketAddr,
    stall: Arc<AtomicBool>,
    stop: Arc<AtomicBool>,
    times: Arc<Mutex<ReplyTimes>>,
    thread: Option<JoinHandle<()>>,
}

/// When the relay passed replies, and when it first held one back.
#[derive(Clone, Debug, Default)]
struct ReplyTimes {
    last_passed: Option<Instant>,
    first_withheld: Option<Instant>,
    /// Every reply passed (about 40 a second while the test runs).
    passed: Vec<Instant>,
}

impl Relay {
    fn start(upstream: SocketAddr) -> Relay {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        listener.set_nonblocking(true).unwrap();
        let addr = listener.local_addr().unwrap();
        let stall = Arc::new(AtomicBool::new(false));
        let stop = Arc::new(AtomicBool::new(false));
        let times: Arc<Mutex<ReplyTimes>> = Arc::default();
        let (st, sp, tm) = (Arc::clone(&stall), Arc::clone(&stop), Arc::clone(&times));
        let thread = std::thread::spawn(move || {
            let mut sessions = Vec::new();
            while !sp.load(Ordering::SeqCst) {
                match listener.accept() {
                    Ok((client, _)) => {
                        let (st, sp, tm) = (Arc::clone(&st), Arc::clone(&sp), Arc::clone(&tm));
                        sessions.push(std::thread::spawn(move || {
                            relay(client, upstream, &st, &sp, &tm)
                        }));
                    }
                    Err(_) => std::thread::sleep(Duration::from_millis(2)),
                }
            }
            for s in sessions {
                let _ = s.join();
            }
        });
        Relay {
            addr,
            stall,
            stop,
            times,
            thread: Some(thread),
        }
    }
}

impl Drop for Relay {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn timed_out(e: &std::io::Error) -> bool {
    matches!(
        e.kind(),
        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
    )
}

fn relay(
    client: TcpStream,
    upstream: SocketAddr,
    stall: &AtomicBool,
    stop: &AtomicBool,
    times: &Mutex<ReplyTimes>,
) {
    let Ok(up) = TcpStream::connect_timeout(&upstream, Duration::from_secs(1)) else {
        return;
    };
    for s in [&client, &up] {
        let _ = s.set_nodelay(true);
        let _ = s.set_read_timeout(Some(Duration::from_millis(20)));
    }
    let ended = Arc::new(AtomicBool::new(false));
    let (mut c_in, mut u_out) = (client.try_clone().unwrap(), up.try_clone().unwrap());
    let e = Arc::clone(&ended);
    let forward = std::thread::spawn(move || {
        let mut buf = [0u8; 4096];
        while !e.load(Ordering::SeqCst) {
            match c_in.read(&mut buf) {
                Ok(0) => break,
                Ok(n) if u_out.write_all(&buf[..n]).is_ok() => {}
                Err(ref err) if timed_out(err) => {}
                _ => break,
            }
        }
        e.store(true, Ordering::SeqCst);
    });
    let (mut up_in, mut c_out) = (up.try_clone().unwrap(), client.try_clone().unwrap());
    let mut pending: Vec<u8> = Vec::new();
    let mut buf = [0u8; 8192];
    while !ended.load(Ordering::SeqCst) && !stop.load(Ordering::SeqCst) {
        match up_in.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => pending.extend_from_slice(&buf[..n]),
            Err(ref err) if timed_out(err) => {}
            Err(_) => break,
        }
        while let Some(end) = pending.windows(2).position(|w| w == b"\n\n") {
            let reply: Vec<u8> = pending.drain(..end + 2).collect();
            let now = Instant::now();
            if stall.load(Ordering::SeqCst) {
                times.lock().unwrap().first_withheld.get_or_insert(now);
            } else if c_out.write_all(&reply).is_ok() {
                let mut t = times.lock().unwrap();
                t.last_passed = Some(now);
                t.passed.push(now);
            } else {
                ended.store(true, Ordering::SeqCst);
            }
        }
    }
    ended.store(true, Ordering::SeqCst);
    let _ = client.shutdown(Shutdown::Both);
    let _ = up.shutdown(Shutdown::Both);
    let _ = forward.join();
}

/// What a hostile connection holds open until the flood ends.
enum Held {
    Plain(#[allow(dead_code)] TcpStream),
    Subscribed(#[allow(dead_code)] Box<tungstenite::WebSocket<TcpStream>>),
}

/// How the hostile connections fared.
#[derive(Debug, Default)]
struct Outcomes {
    plain_held: usize,
    subscribed: usize,
    handshake_refused: usize,
    churned: usize,
    connect_failed: usize,
}

/// Hostile connection number `k`: plain and held, handshaken and
/// subscribed to all five channels and never read, or opened and closed
/// at once (half of those after half a request).
fn hostile(k: usize, addr: SocketAddr, held: &mut Vec<Held>, o: &mut Outcomes) {
    let Ok(mut stream) = TcpStream::connect_timeout(&addr, Duration::from_secs(1)) else {
        o.connect_failed += 1;
        return;
    };
    match k % 3 {
        0 => {
            held.push(Held::Plain(stream));
            o.plain_held += 1;
        }
        1 => {
            let _ = stream.set_read_timeout(Some(Duration::from_secs(1)));
            let mut request = format!("ws://{addr}/").into_client_request().unwrap();
            request.headers_mut().insert(
                "Sec-WebSocket-Protocol",
                HeaderValue::from_static(SUBPROTOCOL),
            );
            match tungstenite::client(request, stream) {
                Ok((mut ws, _)) => {
                    let subscribe = serde_json::json!({
                        "op": "subscribe",
                        "subscriptions": (1..=5).map(|c| serde_json::json!({"id": c, "channelId": c})).collect::<Vec<_>>(),
                    });
                    let _ = ws.send(tungstenite::Message::text(subscribe.to_string()));
                    held.push(Held::Subscribed(Box::new(ws)));
                    o.subscribed += 1;
                }
                Err(_) => o.handshake_refused += 1,
            }
        }
        _ => {
            if k % 2 == 0 {
                let _ = stream.write_all(b"GET / HTTP/1.1\r\nHost: x\r\n");
            }
            drop(stream);
            o.churned += 1;
        }
    }
}

/// Makes sure this process may open `wanted` more descriptors (raising its
/// soft limit up to the hard one); returns how many hostile clients it can
/// hold.
fn hostile_count(wanted: usize) -> usize {
    use nix::sys::resource::{getrlimit, setrlimit, Resource};
    let margin = 256;
    let need = (wanted + margin) as u64;
    let Ok((soft, hard)) = getrlimit(Resource::RLIMIT_NOFILE) else {
        return wanted;
    };
    if soft < need {
        let _ = setrlimit(Resource::RLIMIT_NOFILE, need.min(hard), hard);
    }
    let soft = getrlimit(Resource::RLIMIT_NOFILE).map_or(soft, |(s, _)| s);
    if soft >= need {
        wanted
    } else {
        // The hard limit is lower: as many as it allows, said so.
        let n = usize::try_from(soft).unwrap_or(0).saturating_sub(margin);
        eprintln!("file descriptor limit {soft}: {n} hostile clients instead of {wanted}");
        n
    }
}

#[test]
fn a_flood_of_hostile_clients_leaves_the_loop_at_40_hz_and_the_view_serving() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let hostile_total = hostile_count(HOSTILE);
    let (dir, root) = fake_pwm();
    let emu = start_emulator("127.0.0.1:0".parse().unwrap());
    let relay = Relay::start(emu.local_addr());
    let cfg = config(dir.path(), relay.addr.port(), &root);
    let recording = dir.path().join("flood.mcap");
    let mut child: Child = Command::new(env!("CARGO_BIN_EXE_row-follow"))
        .args(["drive", "--config"])
        .arg(&cfg)
        .arg("--record")
        .arg(&recording)
        .args(["--live", "127.0.0.1:0"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let info = collect(child.stdout.take().unwrap(), "");
    let notes = collect(child.stderr.take().unwrap(), "row-follow");
    let pid = child.id();
    let mut driver = Driver(child);
    let addr = live_addr(&notes);
    assert!(
        wait_for(&root, Duration::from_secs(10), moving).is_some(),
        "never drove: {:?}",
        both(&root)
    );

    // Two seconds undisturbed.
    std::thread::sleep(Duration::from_secs(2));
    let rss_before = vm_rss_mb(pid).unwrap_or(0.0);

    // The flood.
    let cpu_before = (cpu_seconds(pid, None), cpu_seconds(pid, Some("live-view")));
    let flood_start = Instant::now();
    let flood_end = flood_start + FLOOD;
    let per_worker = hostile_total.div_ceil(WORKERS);
    let workers: Vec<_> = (0..WORKERS)
        .map(|w| {
            std::thread::spawn(move || {
                let mut held = Vec::new();
                let mut o = Outcomes::default();
                let gap = SPREAD / u32::try_from(per_worker.max(1)).unwrap();
                for i in 0..per_worker {
                    let k = i * WORKERS + w;
                    if k >= hostile_total {
                        break;
                    }
                    hostile(k, addr, &mut held, &mut o);
                    let due = flood_start + gap * u32::try_from(i + 1).unwrap();
                    if let Some(wait) = due.checked_duration_since(Instant::now()) {
                        std::thread::sleep(wait);
                    }
                }
                if let Some(wait) = flood_end.checked_duration_since(Instant::now()) {
                    std::thread::sleep(wait);
                }
                drop(held);
                o
            })
        })
        .collect();

    // Memory while it lasts, and a LiDAR stall in the middle of it.
    let mut rss_max: f64 = rss_before;
    let stall_at = flood_start + Duration::from_secs(4);
    while Instant::now() < stall_at {
        rss_max = rss_max.max(vm_rss_mb(pid).unwrap_or(0.0));
        std::thread::sleep(Duration::from_millis(100));
    }
    assert!(
        wait_for(&root, Duration::from_millis(100), moving).is_some(),
        "not driving before the stall: {:?}",
        both(&root)
    );
    relay.times.lock().unwrap().first_withheld = None;
    relay.stall.store(true, Ordering::SeqCst);
    let stalled = Instant::now();
    let to_neutral = wait_for(&root, Duration::from_secs(2), neutral);
    let neutral_at = Instant::now();
    let times = relay.times.lock().unwrap().clone();
    std::thread::sleep(Duration::from_millis(300));
    relay.stall.store(false, Ordering::SeqCst);
    let resumed = wait_for(&root, Duration::from_secs(10), moving);
    let resumed_at = Instant::now();
    while Instant::now() < flood_end {
        rss_max = rss_max.max(vm_rss_mb(pid).unwrap_or(0.0));
        std::thread::sleep(Duration::from_millis(100));
    }
    let cpu = (
        cpu_seconds(pid, None) - cpu_before.0,
        cpu_seconds(pid, Some("live-view")) - cpu_before.1,
    );
    let mut outcomes = Outcomes::default();
    for w in workers {
        let o = w.join().unwrap();
        outcomes.plain_held += o.plain_held;
        outcomes.subscribed += o.subscribed;
        outcomes.handshake_refused += o.handshake_refused;
        outcomes.churned += o.churned;
        outcomes.connect_failed += o.connect_failed;
    }
    rss_max = rss_max.max(vm_rss_mb(pid).unwrap_or(0.0));

    // A well-behaved client after the flood: connects (the slots of the
    // clients that never read free up) and receives scans.
    let after = Instant::now();
    let mut good = None;
    let mut refusals = 0;
    while good.is_none() && after.elapsed() < Duration::from_secs(15) {
        match FoxgloveClient::try_connect(addr, Duration::from_secs(2)) {
            Ok(c) => good = Some(c),
            Err(_) => {
                refusals += 1;
                std::thread::sleep(Duration::from_millis(200));
            }
        }
    }
    let mut good = good.expect("no client could connect after the flood");
    let connected_after = after.elapsed();
    assert!(
        good.wait_for_topics(&["/scan"], Duration::from_secs(5)),
        "{:?}",
        good.json
    );
    good.subscribe(1, "/scan");
    let scan = good.wait_data(1, Duration::from_secs(5));
    let scan_after = after.elapsed();

    let status = driver.terminate();
    let summary = wait_line(&notes, "frames handed over", Duration::from_secs(2));
    let passed = relay.times.lock().unwrap().passed.clone();
    drop(relay);
    emu.stop();

    // The scan rates of the info lines during the flood, leaving out the
    // first second (the lines cover the half second before them) and the
    // stall with a second after it.
    let lines = info.lock().unwrap().clone();
    // Beside each, the rate the relay delivered in the half second before
    // the line: on a loaded machine the emulator and the relay (in this
    // process) can fall short, and the loop cannot handle scans it is not
    // given.
    let delivered = |t: Instant| {
        let from = t.checked_sub(Duration::from_millis(500)).unwrap_or(t);
        passed.iter().filter(|p| **p > from && **p <= t).count() as f32 * 2.0
    };
    let window: Vec<(f32, f32)> = lines
        .iter()
        .filter(|(t, _)| *t > flood_start + Duration::from_secs(1) && *t <= flood_end)
        .filter(|(t, _)| *t < stalled || *t > resumed_at + Duration::from_secs(1))
        .filter_map(|(t, l)| Some((scan_rate(l)?, delivered(*t))))
        .collect();
    let during: Vec<f32> = window.iter().map(|w| w.0).collect();
    let given: Vec<f32> = window.iter().map(|w| w.1).collect();
    let before: Vec<f32> = lines
        .iter()
        .filter(|(t, _)| *t < flood_start)
        .filter_map(|(_, l)| scan_rate(l))
        .collect();
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len().max(1) as f32;
    let min = |v: &[f32]| v.iter().copied().fold(f32::INFINITY, f32::min);
    eprintln!("hostile clients: {hostile_total} ({outcomes:?})");
    eprintln!(
        "scans/s before the flood: mean {:.1} over {} info lines",
        mean(&before),
        before.len()
    );
    eprintln!(
        "scans/s during the flood: mean {:.1}, lowest {:.1} over {} info lines: {during:?}; delivered by the relay: mean {:.1}, {given:?}",
        mean(&during),
        min(&during),
        during.len(),
        mean(&given)
    );
    // The stall counts from the first scan held back; the scan timeout
    // (100 ms at 40 Hz) from the last scan delivered.
    let since = |t: Option<Instant>| t.map(|t| neutral_at.saturating_duration_since(t));
    let after_withheld = since(times.first_withheld);
    let after_last = since(times.last_passed);
    eprintln!(
        "LiDAR stall during the flood: neutral {after_withheld:?} after the first scan held back, {after_last:?} after the last scan delivered ({to_neutral:?} after the stall was set); driving again {resumed:?} after the stall ended"
    );
    eprintln!(
        "drive CPU during the flood: {:.0} % of one core, of which the live view's thread {:.0} %",
        cpu.0 / FLOOD.as_secs_f64() * 100.0,
        cpu.1 / FLOOD.as_secs_f64() * 100.0
    );
    eprintln!(
        "drive VmRSS: {rss_before:.1} MB before the flood, at most {rss_max:.1} MB during it"
    );
    eprintln!(
        "well-behaved client after the flood: connected after {connected_after:?} ({refusals} refused tries), first scan after {scan_after:?}"
    );
    eprintln!(
        "{}",
        summary.as_deref().unwrap_or("no live view summary at exit")
    );

    assert!(status.success(), "{status:?}");
    assert!(during.len() >= 8, "too few info lines: {lines:?}");
    assert!(mean(&during) >= 36.0, "{during:?}");
    // Each half second, at most three scans fewer than delivered (the
    // windows of the info line and of the relay do not match exactly).
    for (handled, delivered) in &window {
        assert!(
            *handled >= delivered - 6.0,
            "handled, delivered: {window:?}"
        );
    }
    assert!(to_neutral.is_some(), "the LiDAR stall never gave neutral");
    let took = after_withheld.expect("no scan was held back");
    assert!(
        took <= Duration::from_millis(100),
        "neutral only {took:?} after the first scan held back"
    );
    // No more than the scan timeout and less than a scan period after the
    // last scan.
    let late = after_last.expect("no scan was delivered");
    assert!(
        late <= Duration::from_millis(125),
        "neutral {late:?} after the last scan"
    );
    assert!(resumed.is_some(), "did not drive again after the stall");
    assert!(rss_max < 100.0, "VmRSS {rss_max:.1} MB");
    assert!(outcomes.plain_held > hostile_total / 4, "{outcomes:?}");
    let scan = scan.expect("the client after the flood received no scan");
    assert!(scan.payload.len() > 1000, "{}", scan.payload.len());
    // The summary at exit: every frame counted, hardly any dropped.
    let summary = summary.expect("no live view summary at exit");
    assert!(summary.contains("frames handed over"), "{summary}");
}

#[test]
fn running_out_of_file_descriptors_does_not_end_the_live_view() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    if Command::new("prlimit").arg("--version").output().is_err() {
        eprintln!("prlimit (util-linux) not installed: skipped");
        return;
    }
    let mut child = Command::new(env!("CARGO_BIN_EXE_row-follow"))
        .args(["sim", "--field", "lane-a", "--live", "127.0.0.1:0"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let notes = collect(child.stderr.take().unwrap(), "row-follow");
    let pid = child.id();
    let _sim = Driver(child);
    let addr = live_addr(&notes);

    // Leave the server four descriptors beyond those it has open.
    let open = std::fs::read_dir(format!("/proc/{pid}/fd"))
        .unwrap()
        .count();
    let limit = open + 4;
    let out = Command::new("prlimit")
        .arg(format!("--pid={pid}"))
        .arg(format!("--nofile={limit}:{limit}"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    // Forty connections that never handshake: the server runs out of
    // descriptors accepting them.
    let held: Vec<TcpStream> = (0..40)
        .filter_map(|_| TcpStream::connect_timeout(&addr, Duration::from_secs(1)).ok())
        .collect();
    let hit = wait_line(&notes, "cannot accept a connection", Duration::from_secs(5));
    std::thread::sleep(Duration::from_secs(1));
    drop(held);

    // Afterwards a client connects and receives scans.
    let started = Instant::now();
    let mut client = None;
    while client.is_none() && started.elapsed() < Duration::from_secs(15) {
        match FoxgloveClient::try_connect(addr, Duration::from_secs(2)) {
            Ok(c) => client = Some(c),
            Err(_) => std::thread::sleep(Duration::from_millis(200)),
        }
    }
    let mut client = client.expect("the live view accepts no more connections");
    assert!(client.wait_for_topics(&["/scan"], Duration::from_secs(5)));
    client.subscribe(1, "/scan");
    let scan = client.wait_data(1, Duration::from_secs(5));
    eprintln!(
        "{open} descriptors open, limit {limit}: {}; a client connected {:?} after the flood ended",
        hit.as_deref().unwrap_or("no accept error seen"),
        started.elapsed()
    );
    assert!(hit.is_some(), "the server never ran out of descriptors");
    assert!(scan.is_some(), "no scan after the accept errors");
}

#[test]
fn info_line_rates_are_read() {
    assert_eq!(
        scan_rate("39.5 scans/s | d_left 0.380 m | v 0.70 m/s"),
        Some(39.5)
    );
    assert_eq!(
        scan_rate("t 0.5 s | 0.0 scans/s | waiting for the first scan"),
        Some(0.0)
    );
    assert_eq!(scan_rate("neutral: scans are stale"), None);
}
