//! The live view served by the Foxglove SDK (see the [parent module](super)).

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Instant as StdInstant;

use foxglove::messages::{
    line_primitive, Color, LaserScan, LinePrimitive, Point3, Pose, Quaternion, SceneEntity,
    SceneUpdate, Timestamp, Vector3,
};
use foxglove::{Channel, Context, RawChannel, Schema, WebSocketServer, WebSocketServerHandle};
use row_core::{RowFinderConfig, RowState, Scan, Step, UST10LX_BEAMS};
use row_hal::StopReason;
use serde::Serialize;

use super::{
    LiveError, LiveFrame, PublishCost, COMMAND_TOPIC, ESTIMATE_TOPIC, FRAME, ROWS_TOPIC,
    SCAN_TOPIC, STATE_TOPIC,
};

const ESTIMATE_SCHEMA: &str = r#"{"type":"object","properties":{"d_left":{"type":"number","description":"distance to the left row, m"},"d_right":{"type":"number","description":"distance to the right row, m"},"heading":{"type":"number","description":"heading to the rows, rad, positive toward the left row"},"cte":{"type":"number","description":"cross-track error, m, positive left of the centre"},"valid_left":{"type":"boolean"},"valid_right":{"type":"boolean"}}}"#;
const COMMAND_SCHEMA: &str = r#"{"type":"object","properties":{"speed":{"type":"number","description":"forward speed, m/s"},"yaw_rate":{"type":"number","description":"yaw rate, rad/s, positive left"},"motors":{"type":"string","enum":["on","off"]}}}"#;
const STATE_SCHEMA: &str = r#"{"type":"object","properties":{"state":{"type":"string","enum":["driving","stopped"]},"reason":{"type":"string"}}}"#;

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

/// The live view server and its channels.
pub struct LiveView {
    server: Option<WebSocketServerHandle>,
    /// The server holds its context weakly: it lives here.
    _context: Arc<Context>,
    addr: SocketAddr,
    scan: Channel<LaserScan>,
    rows: Channel<SceneUpdate>,
    estimate: Arc<RawChannel>,
    command: Arc<RawChannel>,
    state: Arc<RawChannel>,
    finder: RowFinderConfig,
    scan_msg: LaserScan,
    last_state: Option<(Option<StopReason>, bool)>,
    cost: PublishCost,
}

fn json_channel(
    ctx: &Arc<Context>,
    topic: &str,
    name: &str,
    schema: &'static str,
) -> Result<Arc<RawChannel>, String> {
    ctx.channel_builder(topic)
        .message_encoding("json")
        .schema(Schema::new(name, "jsonschema", schema.as_bytes()))
        .build_raw()
        .map_err(|e| e.to_string())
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

impl LiveView {
    /// Serves the live view on `addr` (port 0: any free port, see
    /// [`local_addr`](Self::local_addr)); `finder` gives the box drawn.
    pub fn start(addr: SocketAddr, finder: RowFinderConfig) -> Result<Self, LiveError> {
        let fail = |message: String| LiveError { addr, message };
        let ctx = Context::new();
        let scan = ctx.channel_builder(SCAN_TOPIC).build::<LaserScan>();
        let rows = ctx.channel_builder(ROWS_TOPIC).build::<SceneUpdate>();
        let estimate = json_channel(
            &ctx,
            ESTIMATE_TOPIC,
            "rowfollow.RowEstimate",
            ESTIMATE_SCHEMA,
        )
        .map_err(fail)?;
        let command =
            json_channel(&ctx, COMMAND_TOPIC, "rowfollow.Command", COMMAND_SCHEMA).map_err(fail)?;
        let state =
            json_channel(&ctx, STATE_TOPIC, "rowfollow.State", STATE_SCHEMA).map_err(fail)?;
        // No capabilities, no listener, no services, no parameter handler:
        // clients can only subscribe.
        let server = WebSocketServer::new()
            .name("row-follow")
            .context(&ctx)
            .bind(addr.ip().to_string(), addr.port())
            .capabilities([])
            .message_backlog_size(64)
            .start_blocking()
            .map_err(|e| fail(e.to_string()))?;
        let local = SocketAddr::new(addr.ip(), server.port());
        Ok(LiveView {
            server: Some(server),
            _context: ctx,
            addr: local,
            scan,
            rows,
            estimate,
            command,
            state,
            finder,
            scan_msg: LaserScan {
                frame_id: FRAME.into(),
                pose: identity_pose(),
                ranges: Vec::with_capacity(UST10LX_BEAMS),
                ..LaserScan::default()
            },
            last_state: None,
            cost: PublishCost::default(),
        })
    }

    /// The address served (with the port chosen if 0 was asked).
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// Clients connected now.
    pub fn clients(&self) -> usize {
        self.server
            .as_ref()
            .map_or(0, WebSocketServerHandle::client_count)
    }

    /// Time spent in [`publish`](Self::publish) so far.
    pub fn cost(&self) -> PublishCost {
        self.cost
    }

    /// Publishes what `frame` holds: the scan, the rows and the estimate when
    /// a scan was processed; the command with every scan and on change; the
    /// state on change and with every scan. Nothing is encoded for a topic no
    /// client subscribes to.
    /// Only publishes that send something are counted in [`cost`](Self::cost).
    pub fn publish(&mut self, frame: &LiveFrame<'_>) {
        let state = (frame.stopped, frame.motors_on);
        let changed = self.last_state != Some(state);
        if frame.scan.is_none() && frame.step.is_none() && !changed {
            return;
        }
        let started = StdInstant::now();
        let stamp = Timestamp::now();
        if let Some(scan) = frame.scan {
            self.publish_scan(scan, stamp);
        }
        if let Some(step) = frame.step {
            self.publish_rows(step, stamp);
            self.publish_estimate(step);
        }
        if frame.step.is_some() || changed {
            self.publish_command(frame);
            self.publish_state(frame);
            self.last_state = Some(state);
        }
        let took = started.elapsed();
        self.cost.frames += 1;
        self.cost.total += took;
        self.cost.max = self.cost.max.max(took);
    }

    fn publish_scan(&mut self, scan: &Scan<UST10LX_BEAMS>, stamp: Timestamp) {
        if !self.scan.has_sinks() {
            return;
        }
        let g = scan.geometry;
        let m = &mut self.scan_msg;
        m.timestamp = Some(stamp);
        m.start_angle = f64::from(g.angle_min);
        m.end_angle = f64::from(g.angle(UST10LX_BEAMS.saturating_sub(1)));
        m.ranges.clear();
        m.ranges.extend(scan.raw().iter().map(|r| f64::from(*r)));
        self.scan.log(m);
    }

    fn publish_rows(&mut self, step: &Step, stamp: Timestamp) {
        if !self.rows.has_sinks() {
            return;
        }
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
        let update = SceneUpdate {
            deletions: Vec::new(),
            entities: vec![
                entity("box", stamp, vec![area]),
                entity("fitted_rows", stamp, fits),
                entity("estimated_rows", stamp, estimated),
            ],
        };
        self.rows.log(&update);
    }

    fn log_json(channel: &RawChannel, msg: &impl Serialize) {
        if !channel.has_sinks() {
            return;
        }
        if let Ok(bytes) = serde_json::to_vec(msg) {
            channel.log(&bytes);
        }
    }

    fn publish_estimate(&self, step: &Step) {
        let e = step.report.estimate.state;
        let m = &step.report.measurement;
        Self::log_json(
            &self.estimate,
            &EstimateMsg {
                d_left: e.d_left,
                d_right: e.d_right,
                heading: e.heading,
                cte: 0.5 * (e.d_right - e.d_left),
                valid_left: m.valid_left,
                valid_right: m.valid_right,
            },
        );
    }

    fn publish_command(&self, frame: &LiveFrame<'_>) {
        Self::log_json(
            &self.command,
            &CommandMsg {
                speed: frame.command.speed,
                yaw_rate: frame.command.yaw_rate,
                motors: if frame.motors_on { "on" } else { "off" },
            },
        );
    }

    fn publish_state(&self, frame: &LiveFrame<'_>) {
        let (state, reason) = match frame.stopped {
            None => ("driving", String::new()),
            Some(r) => ("stopped", r.to_string()),
        };
        Self::log_json(&self.state, &StateMsg { state, reason });
    }
}

impl Drop for LiveView {
    fn drop(&mut self) {
        if let Some(server) = self.server.take() {
            server.stop().wait_blocking();
        }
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
}
