//! `row-follow drive --motors off` (observe mode) against the virtual
//! UST-10LX on a lane and a temporary sysfs PWM folder: the pipeline runs and
//! the info line shows the command it would give, while both outputs never
//! hold anything but neutral (or the 0 a fresh channel has before it is
//! opened). With `--live` the live view serves the run and its cost is
//! reported at exit. Loopback only; every wait is bounded.
#![cfg(feature = "live")]

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod drive_support;
use drive_support::{both, rig, wait_for, Driver, NEUTRAL_NS};

mod support_ws;
use support_ws::FoxgloveClient;

#[test]
fn observe_mode_runs_the_lane_and_writes_only_neutral() {
    let (_dir, root, emu, cfg) = rig();
    // A free port for the live view.
    let live = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap();
    let child = Command::new(env!("CARGO_BIN_EXE_row-follow"))
        .args([
            "drive",
            "--config",
            cfg.to_str().unwrap(),
            "--motors",
            "off",
            "--live",
            &live.to_string(),
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut driver = Driver(child);

    let opened = wait_for(&root, Duration::from_secs(5), |l, r| l > 0 && r > 0);
    assert!(opened.is_some(), "outputs never written: {:?}", both(&root));

    // A live client while it runs: the command it would give is there.
    let mut client = FoxgloveClient::connect(live);
    assert!(client.wait_for_topics(&["/cmd"], Duration::from_secs(5)));
    client.subscribe(1, "/cmd");

    // Watch both outputs for 3 s (about 120 scans, driving the whole time
    // if the motors were on): every value seen is neutral.
    let mut seen = std::collections::BTreeSet::new();
    let start = Instant::now();
    let mut reads = 0u32;
    while start.elapsed() < Duration::from_secs(3) {
        if let Some((l, r)) = both(&root) {
            seen.insert(l);
            seen.insert(r);
            reads += 1;
        }
        std::thread::sleep(Duration::from_micros(300));
    }
    eprintln!("{reads} reads, values {seen:?}");
    assert!(reads > 1000, "only {reads} reads");
    assert!(
        seen.iter().all(|v| *v == NEUTRAL_NS || *v == 0),
        "a non-neutral pulse was written: {seen:?}"
    );

    let data = client
        .wait_data(1, Duration::from_secs(5))
        .expect("no command on the live view");
    let cmd: serde_json::Value = serde_json::from_slice(&data.payload).unwrap();
    assert_eq!(cmd["motors"], "off", "{cmd}");
    drop(client);

    let status = driver.terminate();
    assert!(status.success(), "{status:?}");
    assert_eq!(both(&root), Some((NEUTRAL_NS, NEUTRAL_NS)));

    let (stdout, stderr) = driver.output();
    // The pipeline ran and would have driven at the configured 0.7 m/s.
    let driving: Vec<_> = stdout
        .lines()
        .filter(|l| l.contains("would command v 0.70 m/s") && l.contains("| driving | motors off"))
        .collect();
    assert!(driving.len() >= 3, "info lines:\n{stdout}");
    assert!(stderr.contains("observing with pl"), "{stderr}");
    assert!(stderr.contains("would drive (motors off)"), "{stderr}");
    // The live view's cost, measured in the loop.
    let cost = stderr
        .lines()
        .find(|l| l.contains("live view:") && l.contains("% of the 25 ms scan period"));
    assert!(cost.is_some(), "{stderr}");
    eprintln!("measured: {}", cost.unwrap_or_default());
    emu.stop();
}
