//! A minimal client of the Foxglove WebSocket protocol (subprotocol
//! `foxglove.sdk.v1`) over tungstenite, for the live-view tests: reads the
//! server's JSON messages, subscribes, and splits binary message data into
//! subscription id and payload. Loopback only; every read has a timeout.
#![allow(dead_code)]

use std::collections::HashMap;
use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};

use serde_json::Value;
use tungstenite::client::IntoClientRequest;
use tungstenite::http::HeaderValue;
use tungstenite::{Message, WebSocket};

pub const SUBPROTOCOL: &str = "foxglove.sdk.v1";

pub struct FoxgloveClient {
    ws: WebSocket<TcpStream>,
    /// Topic → (channel id, JSON of the advertisement).
    pub channels: HashMap<String, (u64, Value)>,
    /// Every JSON message received, in order.
    pub json: Vec<Value>,
}

/// Data for one subscription.
pub struct Data {
    pub subscription: u32,
    pub log_time_ns: u64,
    pub payload: Vec<u8>,
}

impl FoxgloveClient {
    /// One attempt: connects and handshakes within about `limit`, or says
    /// why not (refused, closed, timed out).
    pub fn try_connect(addr: SocketAddr, limit: Duration) -> Result<Self, String> {
        let stream = TcpStream::connect_timeout(&addr, limit).map_err(|e| e.to_string())?;
        stream
            .set_read_timeout(Some(limit))
            .map_err(|e| e.to_string())?;
        let mut request = format!("ws://{addr}/").into_client_request().unwrap();
        request.headers_mut().insert(
            "Sec-WebSocket-Protocol",
            HeaderValue::from_static(SUBPROTOCOL),
        );
        let (ws, _) = tungstenite::client(request, stream).map_err(|e| e.to_string())?;
        ws.get_ref()
            .set_read_timeout(Some(Duration::from_millis(200)))
            .map_err(|e| e.to_string())?;
        Ok(FoxgloveClient {
            ws,
            channels: HashMap::new(),
            json: Vec::new(),
        })
    }

    /// Connects (retrying for up to 5 s while the server starts).
    pub fn connect(addr: SocketAddr) -> Self {
        let deadline = Instant::now() + Duration::from_secs(5);
        let stream = loop {
            match TcpStream::connect_timeout(&addr, Duration::from_millis(500)) {
                Ok(s) => break s,
                Err(e) if Instant::now() < deadline => {
                    eprintln!("connect {addr}: {e}, retrying");
                    std::thread::sleep(Duration::from_millis(50));
                }
                Err(e) => panic!("cannot connect to {addr}: {e}"),
            }
        };
        stream
            .set_read_timeout(Some(Duration::from_millis(200)))
            .unwrap();
        let mut request = format!("ws://{addr}/").into_client_request().unwrap();
        request.headers_mut().insert(
            "Sec-WebSocket-Protocol",
            HeaderValue::from_static(SUBPROTOCOL),
        );
        let (ws, response) = tungstenite::client(request, stream).expect("WebSocket handshake");
        assert_eq!(
            response
                .headers()
                .get("Sec-WebSocket-Protocol")
                .and_then(|v| v.to_str().ok()),
            Some(SUBPROTOCOL)
        );
        FoxgloveClient {
            ws,
            channels: HashMap::new(),
            json: Vec::new(),
        }
    }

    fn note_json(&mut self, v: Value) {
        if v["op"] == "advertise" {
            for c in v["channels"].as_array().cloned().unwrap_or_default() {
                let topic = c["topic"].as_str().unwrap_or_default().to_string();
                let id = c["id"].as_u64().unwrap();
                self.channels.insert(topic, (id, c));
            }
        }
        self.json.push(v);
    }

    /// Reads one message, or `None` on a read timeout.
    fn read(&mut self) -> Option<Message> {
        match self.ws.read() {
            Ok(m) => Some(m),
            Err(tungstenite::Error::Io(e))
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) =>
            {
                None
            }
            Err(e) => panic!("WebSocket read: {e}"),
        }
    }

    /// Reads until `pred` holds for a JSON message, within `limit`.
    pub fn wait_json(&mut self, limit: Duration, pred: impl Fn(&Value) -> bool) -> Option<Value> {
        let deadline = Instant::now() + limit;
        while Instant::now() < deadline {
            if let Some(Message::Text(t)) = self.read() {
                let v: Value = serde_json::from_str(t.as_str()).unwrap();
                self.note_json(v.clone());
                if pred(&v) {
                    return Some(v);
                }
            }
        }
        None
    }

    /// Reads until every topic in `topics` is advertised, within `limit`.
    pub fn wait_for_topics(&mut self, topics: &[&str], limit: Duration) -> bool {
        let deadline = Instant::now() + limit;
        while Instant::now() < deadline {
            if topics.iter().all(|t| self.channels.contains_key(*t)) {
                return true;
            }
            let left = deadline.saturating_duration_since(Instant::now());
            self.wait_json(left.min(Duration::from_millis(200)), |v| {
                v["op"] == "advertise"
            });
        }
        topics.iter().all(|t| self.channels.contains_key(*t))
    }

    pub fn send_json(&mut self, v: Value) {
        self.ws.send(Message::text(v.to_string())).unwrap();
    }

    pub fn send_binary(&mut self, b: Vec<u8>) {
        self.ws.send(Message::binary(b)).unwrap();
    }

    /// Waits for `topic` to be advertised, then subscribes to it.
    pub fn subscribe_when_advertised(&mut self, id: u32, topic: &str) {
        assert!(
            self.wait_for_topics(&[topic], Duration::from_secs(5)),
            "{topic} not advertised"
        );
        self.subscribe(id, topic);
    }

    /// Subscribes to `topic` as subscription `id`.
    pub fn subscribe(&mut self, id: u32, topic: &str) {
        let channel = self.channels[topic].0;
        self.send_json(serde_json::json!({
            "op": "subscribe",
            "subscriptions": [{"id": id, "channelId": channel}],
        }));
    }

    /// Reads until a binary message for `subscription` arrives, within `limit`.
    pub fn wait_data(&mut self, subscription: u32, limit: Duration) -> Option<Data> {
        let deadline = Instant::now() + limit;
        while Instant::now() < deadline {
            match self.read() {
                Some(Message::Binary(b)) => {
                    if let Some(d) = parse_data(&b) {
                        if d.subscription == subscription {
                            return Some(d);
                        }
                    }
                }
                Some(Message::Text(t)) => {
                    let v: Value = serde_json::from_str(t.as_str()).unwrap();
                    self.note_json(v);
                }
                _ => {}
            }
        }
        None
    }

    /// Counts binary messages per subscription for `limit`.
    pub fn count_data(&mut self, limit: Duration) -> HashMap<u32, usize> {
        let mut counts = HashMap::new();
        let deadline = Instant::now() + limit;
        while Instant::now() < deadline {
            if let Some(Message::Binary(b)) = self.read() {
                if let Some(d) = parse_data(&b) {
                    *counts.entry(d.subscription).or_default() += 1;
                }
            }
        }
        counts
    }
}

/// Message data: opcode 1, subscription id (u32 LE), log time (u64 LE ns),
/// payload.
pub fn parse_data(b: &[u8]) -> Option<Data> {
    if b.first() != Some(&1) || b.len() < 13 {
        return None;
    }
    Some(Data {
        subscription: u32::from_le_bytes(b[1..5].try_into().ok()?),
        log_time_ns: u64::from_le_bytes(b[5..13].try_into().ok()?),
        payload: b[13..].to_vec(),
    })
}
