"""rowfollow's ROS 2 node against another DDS implementation.

(b) An Eclipse Cyclone DDS peer (the `cyclonedds` package, no ROS) publishes
    straight-lane scans, IMU and odometry to `row-follow ros2` and reads its
    /cmd_vel, /row_follow/estimate and /diagnostics: the values, and the
    safety timings (silence, malformed, late and NaN inputs stop the robot
    within 100 ms of the data turning stale or of the bad message; the stop is
    repeated; SIGINT ends with a zero Twist and exit code 0), and the node's
    CPU and memory at 40 Hz.
(c) The bytes the node's writers produce decode with rosbags' ROS 2 Humble
    and Jazzy type stores to the values the Rust side wrote.

Usage: ros2_interop.py ROW_FOLLOW_BINARY CDR_DIR MSG_DIR
Every participant stays on 127.0.0.1 (CYCLONEDDS_URI and ROS_LOCALHOST_ONLY).
"""

import math
import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field

BIN, CDR_DIR, MSG_DIR = sys.argv[1], sys.argv[2], sys.argv[3]
DOMAIN = 150 + os.getpid() % 80
os.environ["CYCLONEDDS_URI"] = (
    "<CycloneDDS><Domain id='any'><General><Interfaces>"
    "<NetworkInterface name='lo'/></Interfaces><AllowMulticast>false</AllowMulticast>"
    "</General><Discovery><ParticipantIndex>auto</ParticipantIndex>"
    "<MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>"
    "<Peers><Peer address='127.0.0.1'/></Peers></Discovery></Domain></CycloneDDS>"
)

failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what, flush=True)
    if not ok:
        failures.append(what)


# ---------------------------------------------------------------- (c) rosbags
def rosbags_checks():
    from rosbags.typesys import Stores, get_typestore, get_types_from_msg

    with open(os.path.join(MSG_DIR, "RowEstimate.msg")) as f:
        est_def = f.read()
    for store in (Stores.ROS2_HUMBLE, Stores.ROS2_JAZZY):
        ts = get_typestore(store)
        ts.register(get_types_from_msg(est_def, "rowfollow_msgs/msg/RowEstimate"))

        def load(pkg, name):
            with open(os.path.join(CDR_DIR, f"{pkg}__msg__{name}.cdr"), "rb") as f:
                return ts.deserialize_cdr(f.read(), f"{pkg}/msg/{name}")

        tag = store.name
        s = load("sensor_msgs", "LaserScan")
        check(s.header.frame_id == "laser" and s.header.stamp.sec == 1_700_000_123
              and s.header.stamp.nanosec == 456_789_000, f"{tag}: LaserScan header")
        r = list(s.ranges)
        check(r[0] == 1.5 and math.isinf(r[1]) and r[1] > 0 and math.isinf(r[2]) and r[2] < 0
              and r[3] == 0.25 and abs(s.range_max - 30.0) < 1e-6 and abs(s.scan_time - 0.025) < 1e-6,
              f"{tag}: LaserScan ranges and limits")
        m = load("sensor_msgs", "Imu")
        check(m.angular_velocity.z == -0.125 and m.orientation_covariance[0] == -1.0
              and m.linear_acceleration.z == 9.81, f"{tag}: Imu")
        o = load("nav_msgs", "Odometry")
        check(o.child_frame_id == "base_link" and o.twist.twist.linear.x == 0.7
              and o.pose.pose.position.x == 12.5 and o.pose.covariance[35] == 0.5, f"{tag}: Odometry")
        t = load("geometry_msgs", "Twist")
        check(t.linear.x == 0.7 and t.angular.z == -0.25, f"{tag}: Twist")
        t = load("geometry_msgs", "TwistStamped")
        check(t.header.frame_id == "base_link" and t.twist.angular.z == 0.25, f"{tag}: TwistStamped")
        c = load("rosgraph_msgs", "Clock")
        check(c.clock.sec == 1_700_000_123, f"{tag}: Clock")
        tf = load("tf2_msgs", "TFMessage")
        check(tf.transforms[0].child_frame_id == "laser" and tf.transforms[0].transform.translation.x == 0.3
              and tf.transforms[0].transform.rotation.w == 1.0, f"{tag}: TFMessage")
        d = load("diagnostic_msgs", "DiagnosticArray")
        st = d.status[0]
        check(st.level == 2 and st.name == "row_follow: navigator" and st.values[0].key == "scan_rate_hz"
              and st.values[0].value == "40.0", f"{tag}: DiagnosticArray")
        e = load("rowfollow_msgs", "RowEstimate")
        check(abs(e.d_left - 0.33) < 1e-6 and abs(e.d_right - 0.43) < 1e-6 and e.valid_left and not e.valid_right
              and e.driving and e.state == "in row 1/2" and abs(e.yaw_rate + 0.2) < 1e-6, f"{tag}: RowEstimate")


# -------------------------------------------------------------- (b) Cyclone DDS
from cyclonedds.core import Qos, Policy
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import array, float32, float64, int32, sequence, uint8, uint32
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32 = 0
    nanosec: uint32 = 0


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@dataclass
class LaserScan(IdlStruct, typename="sensor_msgs::msg::dds_::LaserScan_"):
    header: Header
    angle_min: float32
    angle_max: float32
    angle_increment: float32
    time_increment: float32
    scan_time: float32
    range_min: float32
    range_max: float32
    ranges: sequence[float32]
    intensities: sequence[float32]


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0
    w: float64 = 1.0


@dataclass
class Imu(IdlStruct, typename="sensor_msgs::msg::dds_::Imu_"):
    header: Header
    orientation: Quaternion
    orientation_covariance: array[float64, 9]
    angular_velocity: Vector3
    angular_velocity_covariance: array[float64, 9]
    linear_acceleration: Vector3
    linear_acceleration_covariance: array[float64, 9]


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point
    orientation: Quaternion


@dataclass
class PoseWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::PoseWithCovariance_"):
    pose: Pose
    covariance: array[float64, 36]


@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3
    angular: Vector3


@dataclass
class TwistWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::TwistWithCovariance_"):
    twist: Twist
    covariance: array[float64, 36]


@dataclass
class Odometry(IdlStruct, typename="nav_msgs::msg::dds_::Odometry_"):
    header: Header
    child_frame_id: str
    pose: PoseWithCovariance
    twist: TwistWithCovariance


@dataclass
class KeyValue(IdlStruct, typename="diagnostic_msgs::msg::dds_::KeyValue_"):
    key: str
    value: str


@dataclass
class DiagnosticStatus(IdlStruct, typename="diagnostic_msgs::msg::dds_::DiagnosticStatus_"):
    level: uint8
    name: str
    message: str
    hardware_id: str
    values: sequence[KeyValue]


@dataclass
class DiagnosticArray(IdlStruct, typename="diagnostic_msgs::msg::dds_::DiagnosticArray_"):
    header: Header
    status: sequence[DiagnosticStatus]


@dataclass
class RowEstimate(IdlStruct, typename="rowfollow_msgs::msg::dds_::RowEstimate_"):
    header: Header
    d_left: float32
    d_right: float32
    heading: float32
    cte: float32
    lane_width: float32
    valid_left: bool
    valid_right: bool
    reference_heading: float32
    speed: float32
    yaw_rate: float32
    driving: bool
    stop_reason: str
    state: str


def stamp(t):
    return Header(Time(int(t), int((t - int(t)) * 1e9)), "")


D_LEFT, D_RIGHT = 0.33, 0.43  # the robot 5 cm left of the lane centre


def lane_ranges():
    """Two straight rows of stalks every 5 cm, 1081 beams over ±135°."""
    out = []
    for i in range(1081):
        a = math.radians((i - 540) * 0.25)
        r = math.inf
        s = math.sin(a)
        if abs(s) > 1e-6:
            y = D_LEFT if s > 0 else -D_RIGHT
            d = y / s
            x = d * math.cos(a)
            if 0.0 < d < 10.0 and x > -0.5 and abs((x + 10) % 0.05 - 0.025) < 0.012:
                r = d
        out.append(r)
    return out


class Peer:
    def __init__(self):
        self.dp = DomainParticipant(DOMAIN)
        be = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(5))
        rel = Qos(Policy.Reliability.Reliable(0), Policy.History.KeepLast(50))
        self.scan = DataWriter(self.dp, Topic(self.dp, "rt/scan", LaserScan), be)
        self.imu = DataWriter(self.dp, Topic(self.dp, "rt/imu/data", Imu), be)
        self.odom = DataWriter(self.dp, Topic(self.dp, "rt/odom", Odometry), be)
        self.cmd = DataReader(self.dp, Topic(self.dp, "rt/cmd_vel", Twist), rel)
        self.est = DataReader(self.dp, Topic(self.dp, "rt/row_follow/estimate", RowEstimate), rel)
        self.diag = DataReader(self.dp, Topic(self.dp, "rt/diagnostics", DiagnosticArray), rel)
        self.ranges = lane_ranges()
        self.lock = threading.Lock()
        self.twists = []  # (arrival time, linear.x, angular.z)
        self.estimates = []
        self.diags = []
        self.mode = {"scan": "good", "imu": "good", "odom": True}
        self.last_scan_sent = 0.0
        self.bad_scan_sent = None
        self.bad_imu_sent = None
        self.running = True

    def send_scan(self, t, n):
        # Returns move by a fraction of a millimetre from scan to scan, as a
        # real sensor's do: identical returns while moving mean a frozen LiDAR.
        jit = 0.0005 * (n % 7)
        rs = [r + jit for r in self.ranges]
        stamp_t = t
        mode = self.mode["scan"]
        if mode == "late":
            stamp_t = t - 0.3
        if mode == "malformed":
            rs[100] = 50.0  # beyond range_max: breaks REP 117
        h = stamp(stamp_t)
        h.frame_id = "laser"
        self.scan.write(LaserScan(h, math.radians(-135), math.radians(135), math.radians(0.25),
                                  0.0, 0.025, 0.02, 30.0, rs, []))
        if mode == "malformed" and self.bad_scan_sent is None:
            self.bad_scan_sent = time.time()

    def publisher(self):
        n = 0
        start = time.time()
        # Scans, odometry and IMU samples at 40 Hz each.
        while self.running:
            t = time.time()
            if self.mode["scan"] != "silent":
                self.send_scan(t, n)
                if self.mode["scan"] == "good":
                    self.last_scan_sent = t
            if self.mode["odom"]:
                h = stamp(t)
                h.frame_id = "odom"
                self.odom.write(Odometry(h, "base_link", PoseWithCovariance(Pose(Point(), Quaternion()), [0.0] * 36),
                                         TwistWithCovariance(Twist(Vector3(0.5), Vector3()), [0.0] * 36)))
            z = math.nan if self.mode["imu"] == "nan" else 0.0
            h = stamp(t)
            h.frame_id = "imu_link"
            self.imu.write(Imu(h, Quaternion(), [-1.0] + [0.0] * 8, Vector3(0, 0, z), [0.0] * 9, Vector3(), [0.0] * 9))
            if z != z and self.bad_imu_sent is None:
                self.bad_imu_sent = time.time()
            n += 1
            nxt = start + n * 0.025
            time.sleep(max(0.0, nxt - time.time()))

    def reader(self):
        while self.running:
            now = time.time()
            for s in self.cmd.take(N=100):
                if isinstance(s, Twist):
                    with self.lock:
                        self.twists.append((now, s.linear.x, s.angular.z))
            for s in self.est.take(N=100):
                if isinstance(s, RowEstimate):
                    with self.lock:
                        self.estimates.append(s)
            for s in self.diag.take(N=10):
                if isinstance(s, DiagnosticArray):
                    with self.lock:
                        self.diags.append((now, s))
            time.sleep(0.001)

    def wait_for(self, pred, timeout):
        end = time.time() + timeout
        while time.time() < end:
            with self.lock:
                r = pred()
            if r:
                return r
            time.sleep(0.005)
        return None

    def first_zero_after(self, t0, timeout=1.5):
        return self.wait_for(lambda: next((a for (a, v, w) in self.twists if a > t0 and v == 0.0 and w == 0.0), None), timeout)

    def driving(self, timeout=5.0):
        t0 = time.time()
        return self.wait_for(lambda: next((a for (a, v, w) in self.twists if a > t0 and abs(v - 0.5) < 1e-6), None), timeout)


def proc_stats(pid):
    with open(f"/proc/{pid}/stat") as f:
        parts = f.read().rsplit(")", 1)[1].split()
    ticks = int(parts[11]) + int(parts[12])
    with open(f"/proc/{pid}/status") as f:
        rss = next(int(l.split()[1]) for l in f if l.startswith("VmRSS:"))
    return ticks / os.sysconf("SC_CLK_TCK"), rss


def node_checks():
    env = dict(os.environ, ROS_LOCALHOST_ONLY="1", ROS_DOMAIN_ID=str(DOMAIN))
    node = subprocess.Popen([BIN, "ros2", "--ros-args", "-p", "pipeline:=pl-ekf", "-p", "speed:=0.5",
                             "-p", "lane_width:=0.76"], env=env, stderr=subprocess.PIPE, text=True)
    peer = Peer()
    threads = [threading.Thread(target=peer.publisher, daemon=True), threading.Thread(target=peer.reader, daemon=True)]
    for t in threads:
        t.start()
    try:
        check(peer.driving(timeout=20.0) is not None, "the node drives (linear.x = speed 0.5) on a straight lane")
        time.sleep(2.0)
        with peer.lock:
            est = [e for e in peer.estimates[-20:]]
            tw = [x for x in peer.twists[-20:]]
        if est:
            e = est[-1]
            check(abs(e.d_left - D_LEFT) < 0.04 and abs(e.d_right - D_RIGHT) < 0.04,
                  f"estimate d_left {e.d_left:.3f} d_right {e.d_right:.3f} (rows at {D_LEFT}, {D_RIGHT})")
            check(abs(e.cte - 0.05) < 0.04 and e.driving and e.header.frame_id == "laser", f"estimate cte {e.cte:.3f}, driving")
        else:
            check(False, "estimates arrive")
        check(bool(tw) and all(w < 0 for (_, v, w) in tw if v > 0),
              "left of centre: the yaw rate steers right (negative)")

        # CPU and memory over 10 s at 40 Hz scans, IMU and odometry.
        c0, _ = proc_stats(node.pid)
        t0 = time.time()
        time.sleep(10.0)
        c1, rss = proc_stats(node.pid)
        cpu = 100.0 * (c1 - c0) / (time.time() - t0)
        print(f"bench: node CPU {cpu:.1f}% of one core, RSS {rss / 1024:.1f} MiB at 40 Hz", flush=True)

        # Diagnostics: 1 Hz, driving.
        with peer.lock:
            ds = [d for (_, d) in peer.diags]
        check(len(ds) >= 5, f"diagnostics at 1 Hz ({len(ds)} in about 12 s)")
        if ds:
            st = ds[-1].status[0]
            vals = {kv.key: kv.value for kv in st.values}
            check(st.level == 0 and vals.get("driving") == "true" and 30.0 < float(vals.get("scan_rate_hz", 0)) < 50.0,
                  f"diagnostics: OK, driving, scan rate {vals.get('scan_rate_hz')} Hz")
            print(f"bench: scan to /cmd_vel inside the node p50 {vals.get('scan_to_cmd_vel_p50_ms')} ms, "
                  f"p99 {vals.get('scan_to_cmd_vel_p99_ms')} ms", flush=True)

        # Silence: no scans. Zero within 100 ms of the last scan turning 100 ms old.
        peer.mode["scan"] = "silent"
        time.sleep(0.001)
        last = peer.last_scan_sent
        z = peer.first_zero_after(last)
        check(z is not None and z - last <= 0.200, f"silent /scan: zero Twist {1e3 * ((z or 99) - last):.0f} ms after the last scan (limit 100 + 100)")
        time.sleep(0.6)
        with peer.lock:
            zeros = [a for (a, v, w) in peer.twists if a > (z or 0) and v == 0.0 and w == 0.0]
        check(len(zeros) >= 8, f"the stop is repeated at the command rate ({len(zeros)} zeros in 0.6 s)")
        time.sleep(1.2)
        with peer.lock:
            st = peer.diags[-1][1].status[0]
        vals = {kv.key: kv.value for kv in st.values}
        check(st.level == 2 and vals.get("driving") == "false" and "scan" in vals.get("stop_reason", ""),
              f"diagnostics name the stop: {st.message!r}")

        for mode, what in [("malformed", "a range beyond range_max"), ("late", "scans stamped 300 ms old")]:
            peer.mode["scan"] = "good"
            check(peer.driving(timeout=5.0) is not None, f"drives again before {what}")
            peer.bad_scan_sent = None
            t_bad = time.time()
            peer.mode["scan"] = mode
            z = peer.first_zero_after(t_bad)
            ref = peer.bad_scan_sent or t_bad
            check(z is not None and z - ref <= 0.100 + 0.030, f"{what}: zero Twist {1e3 * ((z or 99) - ref):.0f} ms after the first one")
            if mode == "malformed":
                time.sleep(1.5)
                with peer.lock:
                    st = peer.diags[-1][1].status[0]
                vals = {kv.key: kv.value for kv in st.values}
                check("beam 100 has range 50 m" in vals.get("last_refusal", ""), f"diagnostics: {vals.get('last_refusal')!r}")
        peer.mode["scan"] = "good"
        check(peer.driving(timeout=5.0) is not None, "drives again before a NaN yaw rate")
        peer.bad_imu_sent = None
        t_bad = time.time()
        peer.mode["imu"] = "nan"
        z = peer.first_zero_after(t_bad)
        ref = peer.bad_imu_sent or t_bad
        check(z is not None and z - ref <= 0.100, f"NaN angular_velocity.z: zero Twist {1e3 * ((z or 99) - ref):.0f} ms after it")
        peer.mode["imu"] = "good"
        check(peer.driving(timeout=5.0) is not None, "drives again on good data")

        t_int = time.time()
        node.send_signal(signal.SIGINT)
        rc = node.wait(timeout=10)
        time.sleep(0.3)
        with peer.lock:
            after = [(v, w) for (a, v, w) in peer.twists if a > t_int]
        check(rc == 0, f"SIGINT: exit code {rc}")
        check(bool(after) and after[-1] == (0.0, 0.0), "SIGINT: the last Twist is zero")
    finally:
        peer.running = False
        if node.poll() is None:
            node.kill()
        err = node.stderr.read() if node.stderr else ""
        print("node stderr:", err.strip().replace("\n", "\n  "), flush=True)


rosbags_checks()
node_checks()
print(f"ros2 interop: {len(failures)} failure(s)")
sys.exit(1 if failures else 0)
