//! What the live view costs the control loop: the time one
//! `LiveView::publish` takes on a scan of the simulated lane (scan, rows,
//! estimate, command, state), with a subscribed client and with none,
//! printed as a share of the 25 ms scan period. `publish` only hands the
//! frame to the publisher thread, so the client makes little difference.
//! A measurement, not a timed assertion: the checks are on what the client
//! received. Run with `--nocapture` (release build for numbers that mean
//! something) to see it.
#![cfg(feature = "live")]

use std::time::{Duration, Instant};

use row_core::{BeamGeometry, Follower, FollowerConfig, PipelineName, Scan, UST10LX_BEAMS};
use row_linux::cli::live::{LiveFrame, LiveView};
use row_linux::scip::ScanSource;
use row_linux::sim_scans::{Carrier, FieldScanSource};

mod support_ws;
use support_ws::FoxgloveClient;

/// Four seconds of scans at 40 Hz.
const FRAMES: u32 = 160;

fn lane_scans(n: u32) -> Vec<Scan<UST10LX_BEAMS>> {
    let spec = row_sim::scenario("lane-a").unwrap();
    let mut source = FieldScanSource::new(
        &spec,
        2,
        Carrier::Centreline {
            start: 10.0,
            speed: 0.7,
        },
    );
    (0..n)
        .map(|i| {
            let mut ranges = [0f32; UST10LX_BEAMS];
            source.next_scan(&mut ranges, i * 25);
            Scan::new(
                ranges,
                row_core::Instant::from_millis(u64::from(i) * 25),
                BeamGeometry::UST10LX,
            )
        })
        .collect()
}

/// Publishes `scans` at 40 Hz; the mean and longest publish.
fn publish_all(view: &mut LiveView, scans: &[Scan<UST10LX_BEAMS>]) -> (Duration, Duration) {
    let cfg = FollowerConfig::for_lane_width(0.76);
    let mut follower = Follower::for_pipeline(PipelineName::parse("pl").unwrap(), &cfg).unwrap();
    let before = view.cost();
    for scan in scans {
        let step = follower.on_scan(scan).unwrap();
        view.publish(&LiveFrame {
            scan: Some(scan),
            step: Some(&step),
            command: step.command,
            stopped: None,
            motors_on: false,
        });
        std::thread::sleep(Duration::from_millis(25));
    }
    let after = view.cost();
    let n = u32::try_from(after.frames - before.frames).unwrap();
    ((after.total - before.total) / n, after.max)
}

#[test]
fn publishing_costs_a_small_share_of_the_scan_period() {
    let scans = lane_scans(FRAMES);
    let cfg = FollowerConfig::for_lane_width(0.76);
    let mut view = LiveView::start("127.0.0.1:0".parse().unwrap(), cfg.finder).unwrap();
    let addr = view.local_addr();

    let (idle_mean, _) = publish_all(&mut view, &scans[..40]);

    let reader = std::thread::spawn(move || {
        let mut client = FoxgloveClient::connect(addr);
        assert!(client.wait_for_topics(
            &["/scan", "/rows", "/row_estimate", "/cmd", "/state"],
            Duration::from_secs(5)
        ));
        for (id, topic) in ["/scan", "/rows", "/row_estimate", "/cmd", "/state"]
            .iter()
            .enumerate()
        {
            client.subscribe(id as u32 + 1, topic);
        }
        client.count_data(Duration::from_secs(6))
    });
    // Give the client time to subscribe, then publish with it listening.
    let deadline = Instant::now() + Duration::from_secs(5);
    while view.clients() == 0 && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(300));
    let started = Instant::now();
    let (mean, max) = publish_all(&mut view, &scans);
    eprintln!("published {FRAMES} frames in {:?}", started.elapsed());
    let counts = reader.join().unwrap();

    let period = Duration::from_millis(25);
    let share = |d: Duration| d.as_secs_f64() / period.as_secs_f64() * 100.0;
    eprintln!(
        "live view publish, no client: {:.1} µs ({:.3} % of 25 ms)",
        idle_mean.as_secs_f64() * 1e6,
        share(idle_mean)
    );
    eprintln!(
        "live view publish, one client on all five topics: mean {:.1} µs ({:.3} % of 25 ms), longest {:.1} µs ({:.2} %)",
        mean.as_secs_f64() * 1e6,
        share(mean),
        max.as_secs_f64() * 1e6,
        share(max)
    );
    let cost = view.cost();
    eprintln!(
        "received per subscription: {counts:?}; {} of {} frames dropped before the publisher took them",
        cost.dropped, cost.frames
    );
    // The client got (nearly) every scan and row update it subscribed to:
    // at 40 Hz the publisher keeps up.
    for sub in [1, 2, 3] {
        assert!(
            counts.get(&sub).copied().unwrap_or(0) >= (FRAMES * 3 / 4) as usize,
            "{counts:?}"
        );
    }
}
