//! `sim --live 127.0.0.1:0` serves the Foxglove WebSocket protocol: a client
//! sees the five topics advertised, subscribes, decodes a LaserScan of 1081
//! ranges and a row estimate, and is refused when it tries to publish.
//! Loopback only; every wait is bounded.
#![cfg(feature = "live")]

use std::io::{BufRead, BufReader};
use std::net::SocketAddr;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

use foxglove::messages::{LaserScan, SceneUpdate};
use foxglove::Decode;
use serde_json::{json, Value};

mod support;
mod support_ws;
use support_ws::FoxgloveClient;

struct Killed(Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Starts `row-follow ARGS` and returns it with the address its stderr
/// announces ("live view on ws://ADDR ...").
fn start_live(args: &[&str]) -> (Killed, SocketAddr) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_row-follow"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    let child = Killed(child);
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            eprintln!("row-follow: {line}");
            if let Some(rest) = line.split("live view on ws://").nth(1) {
                let addr = rest.split_whitespace().next().unwrap_or("").to_string();
                let _ = tx.send(addr);
            }
        }
    });
    let addr = rx
        .recv_timeout(Duration::from_secs(20))
        .expect("no live view address announced");
    (child, addr.parse().unwrap())
}

const TOPICS: [&str; 5] = ["/scan", "/rows", "/row_estimate", "/cmd", "/state"];

#[test]
fn a_client_decodes_scans_and_estimates_and_cannot_publish() {
    let (_sim, addr) = start_live(&["sim", "--field", "lane-a", "--live", "127.0.0.1:0"]);
    assert!(addr.ip().is_loopback(), "{addr}");
    let mut client = FoxgloveClient::connect(addr);

    // Server info: no capability at all (no client publishing, services,
    // parameters).
    let info = client
        .wait_json(Duration::from_secs(5), |v| v["op"] == "serverInfo")
        .expect("no serverInfo");
    assert_eq!(info["capabilities"], json!([]), "{info}");
    assert!(
        client.wait_for_topics(&TOPICS, Duration::from_secs(5)),
        "advertised: {:?}, received {:?}",
        client.channels.keys().collect::<Vec<_>>(),
        client.json
    );
    let scan_channel = &client.channels["/scan"].1;
    assert_eq!(scan_channel["schemaName"], "foxglove.LaserScan");
    assert_eq!(scan_channel["encoding"], "protobuf");
    assert_eq!(
        client.channels["/rows"].1["schemaName"],
        "foxglove.SceneUpdate"
    );
    assert_eq!(client.channels["/row_estimate"].1["encoding"], "json");

    client.subscribe(1, "/scan");
    client.subscribe(2, "/row_estimate");
    client.subscribe(3, "/rows");
    client.subscribe(4, "/cmd");

    let data = client
        .wait_data(1, Duration::from_secs(10))
        .expect("no scan within 10 s");
    let scan = LaserScan::decode(data.payload.as_slice()).unwrap();
    assert_eq!(scan.ranges.len(), 1081);
    assert_eq!(scan.frame_id, "lidar");
    // 270° field of view centred ahead.
    assert!(
        (scan.start_angle + 135f64.to_radians()).abs() < 1e-3,
        "{}",
        scan.start_angle
    );
    assert!(
        (scan.end_angle - 135f64.to_radians()).abs() < 1e-3,
        "{}",
        scan.end_angle
    );
    let returns = scan.ranges.iter().filter(|r| r.is_finite()).count();
    assert!(returns > 100, "only {returns} returns");

    let data = client
        .wait_data(2, Duration::from_secs(10))
        .expect("no estimate within 10 s");
    let estimate: Value = serde_json::from_slice(&data.payload).unwrap();
    let (l, r) = (
        estimate["d_left"].as_f64().unwrap(),
        estimate["d_right"].as_f64().unwrap(),
    );
    // lane-a rows are 0.76 m apart; the robot starts near the centre.
    assert!((l + r - 0.76).abs() < 0.15, "{estimate}");
    assert!(
        estimate["heading"].as_f64().unwrap().abs() < 0.3,
        "{estimate}"
    );

    let data = client
        .wait_data(3, Duration::from_secs(10))
        .expect("no rows within 10 s");
    let rows = SceneUpdate::decode(data.payload.as_slice()).unwrap();
    let ids: Vec<_> = rows.entities.iter().map(|e| e.id.as_str()).collect();
    assert_eq!(ids, ["box", "fitted_rows", "estimated_rows"]);

    let data = client
        .wait_data(4, Duration::from_secs(10))
        .expect("no command within 10 s");
    let cmd: Value = serde_json::from_slice(&data.payload).unwrap();
    assert!(
        cmd["speed"].as_f64().is_some() && cmd["yaw_rate"].as_f64().is_some(),
        "{cmd}"
    );

    // Publishing is refused: the server answers an advertise with an error
    // status and keeps serving.
    client.send_json(json!({
        "op": "advertise",
        "channels": [{"id": 7, "topic": "/cmd_override", "encoding": "json", "schemaName": "x"}],
    }));
    let status = client
        .wait_json(Duration::from_secs(5), |v| v["op"] == "status")
        .expect("no answer to the advertise");
    assert_eq!(status["level"], 2, "{status}");
    assert!(
        status["message"]
            .as_str()
            .unwrap()
            .contains("clientPublish"),
        "{status}"
    );
    assert!(client.wait_data(1, Duration::from_secs(5)).is_some());
}

#[test]
fn parameters_services_assets_and_the_connection_graph_are_refused() {
    let (_sim, addr) = start_live(&["sim", "--field", "lane-a", "--live", "127.0.0.1:0"]);
    let mut client = FoxgloveClient::connect(addr);
    assert!(client.wait_for_topics(&TOPICS, Duration::from_secs(5)));
    let asks = [
        (
            json!({"op": "getParameters", "parameterNames": ["speed"]}),
            "parameters",
        ),
        (
            json!({"op": "setParameters", "parameters": [{"name": "speed", "value": 2.0}]}),
            "parameters",
        ),
        (
            json!({"op": "subscribeParameterUpdates", "parameterNames": ["speed"]}),
            "parameters",
        ),
        (
            json!({"op": "fetchAsset", "uri": "file:///etc/passwd", "requestId": 1}),
            "assets",
        ),
        (json!({"op": "subscribeConnectionGraph"}), "connectionGraph"),
    ];
    for (ask, capability) in asks {
        client.send_json(ask.clone());
        let status = client
            .wait_json(Duration::from_secs(5), |v| v["op"] == "status")
            .unwrap_or_else(|| panic!("no answer to {ask}"));
        assert_eq!(status["level"], 2, "{ask}: {status}");
        assert!(
            status["message"].as_str().unwrap().contains(capability),
            "{ask}: {status}"
        );
    }
    // A service call (binary opcode 2) and client message data (opcode 1).
    for (opcode, capability) in [(2u8, "services"), (1u8, "clientPublish")] {
        let mut call = vec![opcode];
        call.extend_from_slice(&[0; 12]);
        client.send_binary(call);
        let status = client
            .wait_json(Duration::from_secs(5), |v| v["op"] == "status")
            .expect("no answer to the binary message");
        assert!(
            status["message"].as_str().unwrap().contains(capability),
            "{status}"
        );
    }
    // Still served.
    client.subscribe(1, "/scan");
    assert!(client.wait_data(1, Duration::from_secs(5)).is_some());
}

#[test]
fn a_client_over_the_limit_is_refused_and_a_silent_connection_closed() {
    let (_sim, addr) = start_live(&["sim", "--field", "lane-a", "--live", "127.0.0.1:0"]);
    // The default limit: four clients.
    let mut four: Vec<_> = (0..4).map(|_| FoxgloveClient::connect(addr)).collect();
    let refused = FoxgloveClient::try_connect(addr, Duration::from_secs(2))
        .err()
        .expect("a fifth client was accepted");
    assert!(refused.contains("503"), "{refused}");
    for c in &mut four {
        c.subscribe_when_advertised(1, "/scan");
        assert!(c.wait_data(1, Duration::from_secs(5)).is_some());
    }
    // One leaves: the next one is served.
    drop(four.pop());
    let started = std::time::Instant::now();
    let fifth = loop {
        match FoxgloveClient::try_connect(addr, Duration::from_secs(2)) {
            Ok(c) => break c,
            Err(e) if started.elapsed() < Duration::from_secs(5) => {
                eprintln!("{e}, retrying");
                std::thread::sleep(Duration::from_millis(50));
            }
            Err(e) => panic!("the freed place was not given: {e}"),
        }
    };
    drop(fifth);

    // A connection that never sends its handshake is closed after 2 s.
    use std::io::Read;
    let mut plain = std::net::TcpStream::connect(addr).unwrap();
    plain
        .set_read_timeout(Some(Duration::from_secs(5)))
        .unwrap();
    let started = std::time::Instant::now();
    let mut buf = [0u8; 16];
    let n = plain.read(&mut buf);
    let took = started.elapsed();
    eprintln!("a connection without a handshake closed after {took:?}: {n:?}");
    assert!(
        matches!(n, Ok(0)) || n.is_err() && took < Duration::from_secs(5),
        "{n:?}"
    );
    assert!(
        took >= Duration::from_millis(1500) && took < Duration::from_secs(4),
        "{took:?}"
    );
}

#[test]
fn the_live_view_is_off_unless_asked() {
    // Without --live nothing listens: a run of a short field finishes
    // without ever announcing an address.
    let out = support::sim(&["--field", "lane-a", "--speed", "1.2"]);
    assert!(out.status.success());
    assert!(!String::from_utf8_lossy(&out.stderr).contains("live view"));
}

#[test]
fn a_bad_live_address_is_bad_input() {
    let out = support::sim(&["--field", "lane-a", "--live", "not-an-address"]);
    assert_eq!(out.status.code(), Some(2));
}
