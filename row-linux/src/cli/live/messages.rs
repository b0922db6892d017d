//! What the live view sends: the channel advertisements and server info
//! (built once), and the messages of a frame, each encoded once whatever
//! the number of clients.

use std::borrow::Cow;

use base64::prelude::{Engine, BASE64_STANDARD};
use bytes::{Bytes, BytesMut};
use foxglove::messages::{
    line_primitive, Color, LaserScan, LinePrimitive, Point3, Pose, Quaternion, SceneEntity,
    SceneUpdate, Timestamp, Vector3,
};
use foxglove::Encode;
use row_core::{RowFinderConfig, RowState, Scan, Step, UST10LX_BEAMS};
use row_hal::StopReason;
use serde::Serialize;
use serde_json::json;

use super::slot::Slot;
use super::{COMMAND_TOPIC, ESTIMATE_TOPIC, FRAME, ROWS_TOPIC, SCAN_TOPIC, STATE_TOPIC};

const ESTIMATE_SCHEMA: &str = r#"{"type":"object","properties":{"d_left":{"type":"number","description":"distance to the left row, m"},"d_right":{"type":"number","description":"distance to the right row, m"},"heading":{"type":"number","description":"heading to the rows, rad, positive toward the left row"},"cte":{"type":"number","description":"cross-track error, m, positive left of the centre"},"valid_left":{"type":"boolean"},"valid_right":{"type":"boolean"}}}"#;
const COMMAND_SCHEMA: &str = r#"{"type":"object","properties":{"speed":{"type":"number","description":"forward speed, m/s"},"yaw_rate":{"type":"number","description":"yaw rate, rad/s, positive left"},"motors":{"type":"string","enum":["on","off"]}}}"#;
const STATE_SCHEMA: &str = r#"{"type":"object","properties":{"state":{"type":"string","enum":["driving","stopped"]},"reason":{"type":"string"}}}"#;

/// The channels, in the order of their ids (channel id = index + 1).
pub(super) const CHANNELS: usize = 5;
pub(super) const SCAN: usize = 0;
pub(super) const ROWS: usize = 1;
pub(super) const ESTIMATE: usize = 2;
pub(super) const COMMAND: usize = 3;
pub(super) const STATE: usize = 4;

/// The channel index of a channel id sent by a client.
pub(super) fn channel_index(id: u64) -> Option<usize> {
    let i = usize::try_from(id.checked_sub(1)?).ok()?;
    (i < CHANNELS).then_some(i)
}

/// The channel id advertised for a channel index.
pub(super) fn channel_id(index: usize) -> u64 {
    index as u64 + 1
}

/// One message of a frame, encoded: what every subscribed client is sent
/// (the payload is shared, not copied per client).
#[derive(Clone, Debug)]
pub(super) struct Outgoing {
    /// The channel index.
    pub channel: usize,
    /// Wall time of the frame, ns since the Unix epoch.
    pub log_time: u64,
    pub payload: Bytes,
}

#[derive(Serialize)]
struct EstimateMsg {
    d_left: f32,
    d_right: f32,
    heading: f32,
    cte: f32,
    valid_left: bool,
    valid_right: bool,
}

#[derive(Serialize)]
struct CommandMsg {
    speed: f32,
    yaw_rate: f32,
    motors: &'static str,
}

#[derive(Serialize)]
struct StateMsg {
    state: &'static str,
    reason: String,
}

fn colour(r: f64, g: f64, b: f64, a: f64) -> Option<Color> {
    Some(Color { r, g, b, a })
}

fn point(x: f32, y: f32) -> Point3 {
    Point3 {
        x: f64::from(x),
        y: f64::from(y),
        z: 0.0,
    }
}

fn identity_pose() -> Option<Pose> {
    Some(Pose {
        position: Some(Vector3 {
            x: 0.0,
            y: 0.0,
            z: 0.0,
        }),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }),
    })
}

fn line(kind: line_primitive::Type, points: Vec<Point3>, color: Option<Color>) -> LinePrimitive {
    LinePrimitive {
        r#type: kind as i32,
        pose: identity_pose(),
        thickness: 0.02,
        scale_invariant: false,
        points,
        color,
        colors: Vec::new(),
        indices: Vec::new(),
    }
}

/// A row `distance` metres to the left (negative: right) of the LiDAR, seen
/// at `heading` (positive: the nose turned toward the left row), from `x0`
/// to `x1` metres along the row.
fn row_line(distance: f32, heading: f32, x0: f32, x1: f32) -> Option<[Point3; 2]> {
    if !(distance.is_finite() && heading.is_finite()) {
        return None;
    }
    // Along the row (cos h, -sin h); toward the left row (sin h, cos h).
    let (s, c) = heading.sin_cos();
    let at = |t: f32| point(distance * s + t * c, distance * c - t * s);
    Some([at(x0), at(x1)])
}

fn entity(id: &str, stamp: Timestamp, lines: Vec<LinePrimitive>) -> SceneEntity {
    SceneEntity {
        timestamp: Some(stamp),
        frame_id: FRAME.into(),
        id: id.into(),
        lifetime: None,
        frame_locked: true,
        metadata: Vec::new(),
        arrows: Vec::new(),
        cubes: Vec::new(),
        spheres: Vec::new(),
        cylinders: Vec::new(),
        lines,
        triangles: Vec::new(),
        texts: Vec::new(),
        models: Vec::new(),
    }
}

/// A channel's advertisement: topic, encoding and schema (protobuf schemas
/// base64-encoded, as the protocol has them in JSON).
fn advertisement(index: usize, topic: &str, schema: Option<foxglove::Schema>) -> serde_json::Value {
    let (encoding, name, schema_encoding, data) = match schema {
        Some(s) if s.encoding == "protobuf" => (
            "protobuf",
            s.name,
            s.encoding,
            BASE64_STANDARD.encode(&s.data),
        ),
        Some(s) => (
            "json",
            s.name,
            s.encoding,
            String::from_utf8_lossy(&s.data).into_owned(),
        ),
        None => ("json", String::new(), String::new(), String::new()),
    };
    json!({
        "id": channel_id(index),
        "topic": topic,
        "encoding": encoding,
        "schemaName": name,
        "schemaEncoding": schema_encoding,
        "schema": data,
    })
}

fn json_schema(name: &str, schema: &'static str) -> Option<foxglove::Schema> {
    Some(foxglove::Schema {
        name: name.into(),
        encoding: "jsonschema".into(),
        data: Cow::Borrowed(schema.as_bytes()),
    })
}

/// The `serverInfo` message: no capability at all.
pub(super) fn server_info(session: u64) -> String {
    json!({
        "op": "serverInfo",
        "name": "row-follow",
        "capabilities": [],
        "sessionId": session.to_string(),
    })
    .to_string()
}

/// The `advertise` message of the five channels.
pub(super) fn advertise() -> String {
    json!({
        "op": "advertise",
        "channels": [
            advertisement(SCAN, SCAN_TOPIC, LaserScan::get_schema()),
            advertisement(ROWS, ROWS_TOPIC, SceneUpdate::get_schema()),
            advertisement(ESTIMATE, ESTIMATE_TOPIC, json_schema("rowfollow.RowEstimate", ESTIMATE_SCHEMA)),
            advertisement(COMMAND, COMMAND_TOPIC, json_schema("rowfollow.Command", COMMAND_SCHEMA)),
            advertisement(STATE, STATE_TOPIC, json_schema("rowfollow.State", STATE_SCHEMA)),
        ],
    })
    .to_string()
}

/// A `status` message (level 0 info, 1 warning, 2 error).
pub(super) fn status(level: u8, message: &str) -> String {
    json!({"op": "status", "level": level, "message": message}).to_string()
}

/// Encodes frames into messages, keeping what it can between them.
pub(super) struct Encoder {
    finder: RowFinderConfig,
    scan_msg: LaserScan,
    /// The state and motor setting last sent.
    last_state: Option<(Option<StopReason>, bool)>,
    /// The command and the state last encoded, for a client that
    /// subscribes after them.
    latest_command: Option<Outgoing>,
    latest_state: Option<Outgoing>,
}

fn protobuf(msg: &impl Encode) -> Option<Bytes> {
    let mut buf = BytesMut::with_capacity(msg.encoded_len().unwrap_or(1024));
    msg.encode(&mut buf).ok()?;
    Some(buf.freeze())
}

fn to_json(msg: &impl Serialize) -> Option<Bytes> {
    serde_json::to_vec(msg).ok().map(Bytes::from)
}

impl Encoder {
    pub(super) fn new(finder: RowFinderConfig) -> Self {
        Encoder {
            finder,
            scan_msg: LaserScan {
                frame_id: FRAME.into(),
                pose: identity_pose(),
                ranges: Vec::with_capacity(UST10LX_BEAMS),
                ..LaserScan::default()
            },
            last_state: None,
            latest_command: None,
            latest_state: None,
        }
    }

    /// The last command or state encoded (`channel` [`COMMAND`] or
    /// [`STATE`]), for a client that has just subscribed to it: a robot
    /// stopped long ago still shows why.
    pub(super) fn latest(&self, channel: usize) -> Option<&Outgoing> {
        match channel {
            COMMAND => self.latest_command.as_ref(),
            STATE => self.latest_state.as_ref(),
            _ => None,
        }
    }

    /// The messages of `slot` for the channels `wanted` (a bit per channel
    /// index): the scan, the rows and the estimate when a scan was
    /// processed; the command and the state with every step and whenever
    /// they change (these two are small and always encoded, to be kept as
    /// the [`latest`](Self::latest)). Each is encoded once.
    pub(super) fn encode(&mut self, slot: &Slot, wanted: u8, out: &mut Vec<Outgoing>) {
        out.clear();
        let nanos = slot.stamp_ns;
        let stamp = Timestamp::new(
            u32::try_from(nanos / 1_000_000_000).unwrap_or(u32::MAX),
            (nanos % 1_000_000_000) as u32,
        );
        let want = |c: usize| wanted & (1 << c) != 0;
        let mut push = |channel: usize, payload: Option<Bytes>| {
            if let Some(payload) = payload {
                out.push(Outgoing {
                    channel,
                    log_time: nanos,
                    payload,
                });
            }
        };
        if slot.has_scan && want(SCAN) {
            push(SCAN, self.scan(&slot.scan, stamp));
        }
        if let Some(step) = &slot.step {
            if want(ROWS) {
                push(ROWS, protobuf(&self.rows(step, stamp)));
            }
            if want(ESTIMATE) {
                push(ESTIMATE, to_json(&estimate(step)));
            }
        }
        let state = (slot.stopped, slot.motors_on);
        if slot.step.is_some() || self.last_state != Some(state) {
            let command = to_json(&CommandMsg {
                speed: slot.command.speed,
                yaw_rate: slot.command.yaw_rate,
                motors: if slot.motors_on { "on" } else { "off" },
            });
            let (name, reason) = match slot.stopped {
                None => ("driving", String::new()),
                Some(r) => ("stopped", r.to_string()),
            };
            let state_msg = to_json(&StateMsg {
                state: name,
                reason,
            });
            let keep = |channel: usize, payload: Option<Bytes>| {
                payload.map(|payload| Outgoing {
                    channel,
                    log_time: nanos,
                    payload,
                })
            };
            self.latest_command = keep(COMMAND, command).or(self.latest_command.take());
            self.latest_state = keep(STATE, state_msg).or(self.latest_state.take());
            for latest in [&self.latest_command, &self.latest_state]
                .into_iter()
                .flatten()
            {
                if want(latest.channel) {
                    out.push(latest.clone());
                }
            }
            self.last_state = Some(state);
        }
    }

    fn scan(&mut self, scan: &Scan<UST10LX_BEAMS>, stamp: Timestamp) -> Option<Bytes> {
        let g = scan.geometry;
        let m = &mut self.scan_msg;
        m.timestamp = Some(stamp);
        m.start_angle = f64::from(g.angle_min);
        m.end_angle = f64::from(g.angle(UST10LX_BEAMS.saturating_sub(1)));
        m.ranges.clear();
        m.ranges.extend(scan.raw().iter().map(|r| f64::from(*r)));
        protobuf(m)
    }

    fn rows(&self, step: &Step, stamp: Timestamp) -> SceneUpdate {
        let f = &self.finder;
        let (x0, x1, w) = (f.box_x_min, f.box_x_max, f.box_half_width);
        let area = line(
            line_primitive::Type::LineLoop,
            vec![point(x0, w), point(x1, w), point(x1, -w), point(x0, -w)],
            colour(0.6, 0.6, 0.6, 1.0),
        );
        let m = &step.report.measurement;
        let mut fits = Vec::with_capacity(2);
        for (fit, sign, valid) in [
            (&m.left, 1.0, m.valid_left),
            (&m.right, -1.0, m.valid_right),
        ] {
            if let Some(p) = row_line(sign * fit.distance, fit.heading, x0, x1) {
                let c = if valid {
                    colour(0.1, 0.8, 0.2, 1.0)
                } else {
                    colour(0.9, 0.2, 0.1, 1.0)
                };
                fits.push(line(line_primitive::Type::LineStrip, p.to_vec(), c));
            }
        }
        let RowState {
            d_left,
            d_right,
            heading,
        } = step.report.estimate.state;
        let blue = colour(0.2, 0.4, 1.0, 0.8);
        let estimated = [d_left, -d_right]
            .into_iter()
            .filter_map(|d| row_line(d, heading, x0, x1))
            .map(|p| line(line_primitive::Type::LineStrip, p.to_vec(), blue))
            .collect();
        SceneUpdate {
            deletions: Vec::new(),
            entities: vec![
                entity("box", stamp, vec![area]),
                entity("fitted_rows", stamp, fits),
                entity("estimated_rows", stamp, estimated),
            ],
        }
    }
}

fn estimate(step: &Step) -> EstimateMsg {
    let e = step.report.estimate.state;
    let m = &step.report.measurement;
    EstimateMsg {
        d_left: e.d_left,
        d_right: e.d_right,
        heading: e.heading,
        cte: 0.5 * (e.d_right - e.d_left),
        valid_left: m.valid_left,
        valid_right: m.valid_right,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_straight_ahead_lie_at_their_distance() {
        let p = row_line(0.4, 0.0, 0.1, 1.9).unwrap();
        assert!((p[0].x - 0.1).abs() < 1e-6 && (p[0].y - 0.4).abs() < 1e-6);
        assert!((p[1].x - 1.9).abs() < 1e-6 && (p[1].y - 0.4).abs() < 1e-6);
        let r = row_line(-0.35, 0.0, 0.1, 1.9).unwrap();
        assert!((r[1].y + 0.35).abs() < 1e-6);
    }

    #[test]
    fn a_nose_turned_left_sees_the_rows_turn_right() {
        // Heading 0.2 rad toward the left row: further along, the left row
        // comes closer to the LiDAR's x axis.
        let p = row_line(0.4, 0.2, 0.0, 1.0).unwrap();
        assert!(p[1].y < p[0].y, "{p:?}");
        // The perpendicular distance from the LiDAR stays 0.4 m.
        let (dx, dy) = (p[1].x - p[0].x, p[1].y - p[0].y);
        let cross = (p[0].x * dy - p[0].y * dx).abs() / (dx * dx + dy * dy).sqrt();
        assert!((cross - 0.4).abs() < 1e-5, "{cross}");
    }

    #[test]
    fn no_line_for_a_side_without_a_fit() {
        assert!(row_line(f32::NAN, 0.0, 0.1, 1.9).is_none());
        assert!(row_line(0.4, f32::NAN, 0.1, 1.9).is_none());
    }

    #[test]
    fn channel_ids_map_to_the_five_channels_and_nothing_else() {
        assert_eq!(channel_index(0), None);
        assert_eq!(channel_index(1), Some(SCAN));
        assert_eq!(channel_index(5), Some(STATE));
        assert_eq!(channel_index(6), None);
        assert_eq!(channel_index(u64::MAX), None);
        for i in 0..CHANNELS {
            assert_eq!(channel_index(channel_id(i)), Some(i));
        }
    }

    #[test]
    fn the_advertisement_carries_the_protobuf_schemas_in_base64() {
        let v: serde_json::Value = serde_json::from_str(&advertise()).unwrap();
        let channels = v["channels"].as_array().unwrap();
        assert_eq!(channels.len(), CHANNELS);
        assert_eq!(channels[0]["topic"], SCAN_TOPIC);
        assert_eq!(channels[0]["schemaName"], "foxglove.LaserScan");
        let schema = channels[0]["schema"].as_str().unwrap();
        assert!(!BASE64_STANDARD.decode(schema).unwrap().is_empty());
        assert_eq!(channels[2]["encoding"], "json");
        assert_eq!(channels[2]["schemaEncoding"], "jsonschema");
    }

    #[test]
    fn the_state_goes_out_on_change_and_with_every_step_only() {
        let mut enc = Encoder::new(RowFinderConfig::default());
        let mut slot = Slot::empty();
        let mut out = Vec::new();
        let all = 0b1_1111;
        enc.encode(&slot, all, &mut out);
        let channels = |out: &Vec<Outgoing>| out.iter().map(|o| o.channel).collect::<Vec<_>>();
        // The first frame: its state is new.
        assert_eq!(channels(&out), [COMMAND, STATE]);
        enc.encode(&slot, all, &mut out);
        assert!(out.is_empty());
        slot.stopped = Some(StopReason::NoScanYet);
        enc.encode(&slot, all, &mut out);
        assert_eq!(channels(&out), [COMMAND, STATE]);
        let state: serde_json::Value = serde_json::from_slice(&out[1].payload).unwrap();
        assert_eq!(state["state"], "stopped");
        // A scan goes out only to a channel someone wants.
        slot.has_scan = true;
        enc.encode(&slot, 1 << STATE, &mut out);
        assert!(out.is_empty());
        enc.encode(&slot, all, &mut out);
        assert_eq!(channels(&out), [SCAN]);
        let scan = <LaserScan as foxglove::Decode>::decode(out[0].payload.as_ref()).unwrap();
        assert_eq!(scan.ranges.len(), UST10LX_BEAMS);
        // The latest state is kept for a client that subscribes later, even
        // when nobody wanted it as it went out.
        slot.stopped = Some(StopReason::StaleScan);
        enc.encode(&slot, 0, &mut out);
        assert!(out.is_empty());
        let latest = enc.latest(STATE).unwrap();
        let state: serde_json::Value = serde_json::from_slice(&latest.payload).unwrap();
        assert_eq!(state["reason"], StopReason::StaleScan.to_string());
        assert_eq!(enc.latest(COMMAND).unwrap().channel, COMMAND);
        assert!(enc.latest(SCAN).is_none());
    }
}
