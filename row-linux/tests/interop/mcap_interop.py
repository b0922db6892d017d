#!/usr/bin/env python3
"""MCAP interop between rowfollow and the Python `mcap` / `mcap-ros2-support`
packages (the libraries Foxglove and many ROS 2 tools build on).

  mcap_interop.py write-bag OUT.mcap
      Writes a small ROS 2 bag with the Python package: a robot 5 cm left of
      the centre of a 0.76 m lane, LaserScan (UST-10LX layout) at 40 Hz, Imu
      at 100 Hz, Odometry at 50 Hz, zstd chunks.
  mcap_interop.py check-replay REPLAY.jsonl
      Checks `row-follow replay OUT.mcap` output for that bag.
  mcap_interop.py check-ours OURS.mcap EXPECTED.json
      Decodes every message of a rowfollow recording with the Python
      package and compares each field with the values rowfollow wrote.

Exit status 0 when the check passes; the last line says what was checked.
"""

import json
import math
import struct
import sys

from mcap.reader import make_reader
from mcap.writer import CompressionType
from mcap_ros2.decoder import DecoderFactory
from mcap_ros2.writer import Writer as Ros2Writer

SEP = "=" * 80 + "\n"

TIME = "int32 sec\nuint32 nanosec\n"
HEADER = "builtin_interfaces/Time stamp\nstring frame_id\n"
VECTOR3 = "float64 x\nfloat64 y\nfloat64 z\n"
QUATERNION = "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"


def msgdef(body, deps):
    text = body
    for name, dep in deps:
        text += SEP + "MSG: " + name + "\n" + dep
    return text


HEADER_DEPS = [("std_msgs/Header", HEADER), ("builtin_interfaces/Time", TIME)]

LASER_SCAN = msgdef(
    "std_msgs/Header header\nfloat32 angle_min\nfloat32 angle_max\n"
    "float32 angle_increment\nfloat32 time_increment\nfloat32 scan_time\n"
    "float32 range_min\nfloat32 range_max\nfloat32[] ranges\nfloat32[] intensities\n",
    HEADER_DEPS,
)
IMU = msgdef(
    "std_msgs/Header header\ngeometry_msgs/Quaternion orientation\n"
    "float64[9] orientation_covariance\ngeometry_msgs/Vector3 angular_velocity\n"
    "float64[9] angular_velocity_covariance\ngeometry_msgs/Vector3 linear_acceleration\n"
    "float64[9] linear_acceleration_covariance\n",
    HEADER_DEPS
    + [("geometry_msgs/Quaternion", QUATERNION), ("geometry_msgs/Vector3", VECTOR3)],
)
ODOMETRY = msgdef(
    "std_msgs/Header header\nstring child_frame_id\n"
    "geometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist\n",
    HEADER_DEPS
    + [
        ("geometry_msgs/PoseWithCovariance", "Pose pose\nfloat64[36] covariance\n"),
        ("geometry_msgs/Pose", "Point position\nQuaternion orientation\n"),
        ("geometry_msgs/Point", VECTOR3),
        ("geometry_msgs/Quaternion", QUATERNION),
        ("geometry_msgs/TwistWithCovariance", "Twist twist\nfloat64[36] covariance\n"),
        ("geometry_msgs/Twist", "Vector3 linear\nVector3 angular\n"),
        ("geometry_msgs/Vector3", VECTOR3),
    ],
)

# The bag's robot: 5 cm left of the lane centre, aligned, in a 0.76 m lane.
HALF = 0.38
OFFSET = 0.05
SCANS = 80
T0_NS = 1_700_000_000 * 10**9


def lane_ranges():
    out = []
    for i in range(1081):
        a = math.radians((i - 540) * 0.25)
        s, c = math.sin(a), math.cos(a)
        r = float("nan")
        if c > 0.05 and abs(s) > 1e-3:
            d = (HALF - OFFSET) / s if s > 0 else (HALF + OFFSET) / -s
            x = d * c
            # A stalk every 10 cm along each row, 0.2 m to 3 m ahead.
            if 0.2 < x < 3.0 and (x * 10.0) % 1.0 < 0.5:
                r = d
        out.append(r)
    return out


def stamp(ns):
    return {"sec": ns // 10**9, "nanosec": ns % 10**9}


def vector(z=0.0):
    return {"x": 0.0, "y": 0.0, "z": z}


def identity():
    return {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}


def write_bag(path):
    ranges = lane_ranges()
    with open(path, "wb") as f:
        w = Ros2Writer(output=f, compression=CompressionType.ZSTD)
        scan_s = w.register_msgdef("sensor_msgs/msg/LaserScan", LASER_SCAN)
        imu_s = w.register_msgdef("sensor_msgs/msg/Imu", IMU)
        odom_s = w.register_msgdef("nav_msgs/msg/Odometry", ODOMETRY)

        # A message stamped t, logged log_delay_ns later.
        def put(topic, schema, t, frame_id, fields, log_delay_ns=0):
            message = {"header": {"stamp": stamp(t), "frame_id": frame_id}, **fields}
            logged = t + log_delay_ns
            w.write_message(topic, schema, message, log_time=logged, publish_time=logged)

        step_ns = 5_000_000
        for k in range(SCANS * 5):
            t = T0_NS + k * step_ns
            if k % 2 == 0:
                put("/imu", imu_s, t, "imu_link", {
                    "orientation": identity(),
                    "orientation_covariance": [-1.0] + [0.0] * 8,
                    "angular_velocity": vector(),
                    "angular_velocity_covariance": [0.0] * 9,
                    "linear_acceleration": vector(9.81),
                    "linear_acceleration_covariance": [0.0] * 9,
                })
            if k % 4 == 0:
                put("/odom", odom_s, t, "odom", {
                    "child_frame_id": "base_link",
                    "pose": {
                        "pose": {"position": vector(), "orientation": identity()},
                        "covariance": [0.0] * 36,
                    },
                    "twist": {
                        "twist": {"linear": vector(), "angular": vector()},
                        "covariance": [0.0] * 36,
                    },
                })
            if k % 5 == 0:
                put("/scan", scan_s, t, "laser", log_delay_ns=1000, fields={
                    "angle_min": math.radians(-135.0),
                    "angle_max": math.radians(135.0),
                    "angle_increment": math.radians(0.25),
                    "time_increment": 0.0,
                    "scan_time": 0.025,
                    "range_min": 0.02,
                    "range_max": 30.0,
                    "ranges": ranges,
                    "intensities": [],
                })
        w.finish()
    print(f"wrote {SCANS} scans, Imu and Odometry to {path}")


def check_replay(path):
    lines = [json.loads(l) for l in open(path) if l.strip()]
    assert len(lines) == SCANS + 1, f"{len(lines)} lines, expected {SCANS + 1}"
    summary = lines[-1]["summary"]
    assert summary["scans"] == SCANS, summary
    assert summary["imu_samples"] == SCANS * 5 // 2, summary
    assert summary["odom_samples"] == SCANS * 5 // 4, summary
    for n, l in enumerate(lines[:-1]):
        for key in ("d_left", "d_right", "heading", "valid_left", "valid_right", "speed", "yaw_rate"):
            assert key in l, f"scan {n}: no {key}"
        assert l["valid_left"] and l["valid_right"], f"scan {n}: {l}"
        if n < SCANS // 4:
            continue  # the EKF starts centred and converges first
        # Stalk faces are a little nearer than the row line, so allow 3 cm.
        assert abs(l["d_left"] - (HALF - OFFSET)) < 0.03, f"scan {n}: {l}"
        assert abs(l["d_right"] - (HALF + OFFSET)) < 0.03, f"scan {n}: {l}"
        assert abs(l["heading"]) < math.radians(2.0), f"scan {n}: {l}"
    print(f"replay of the Python bag: {SCANS} scans with the right estimates")


def plain(value):
    """A decoded ROS 2 message as plain dicts, lists and numbers."""
    if isinstance(value, (str, bool, int, float)) or value is None:
        return value
    if isinstance(value, (bytes, bytearray)):
        return list(value)
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if hasattr(value, "__slots__"):
        return {k: plain(getattr(value, k)) for k in value.__slots__}
    if hasattr(value, "__dict__"):
        return {k: plain(v) for k, v in vars(value).items() if not k.startswith("_")}
    try:
        return [plain(v) for v in value]
    except TypeError:
        return value


def same(expected, got, where):
    if isinstance(expected, dict):
        assert isinstance(got, dict), f"{where}: {got!r} is not a message"
        for k, v in expected.items():
            assert k in got, f"{where}: no field {k}"
            same(v, got[k], f"{where}.{k}")
    elif isinstance(expected, list):
        got = list(got)
        assert len(expected) == len(got), f"{where}: {len(got)} items, expected {len(expected)}"
        for i, (e, g) in enumerate(zip(expected, got)):
            same(e, g, f"{where}[{i}]")
    elif isinstance(expected, str) and expected in ("nan", "inf", "-inf"):
        assert isinstance(got, float), f"{where}: {got!r}"
        if expected == "nan":
            assert math.isnan(got), f"{where}: {got!r} is not NaN"
        else:
            assert got == float(expected), f"{where}: {got!r}"
    elif isinstance(expected, float):
        assert isinstance(got, (int, float)), f"{where}: {got!r}"
        assert struct.pack("<d", float(got)) == struct.pack("<d", expected), (
            f"{where}: {got!r} != {expected!r}"
        )
    else:
        assert expected == got, f"{where}: {got!r} != {expected!r}"


def check_ours(path, expected_path):
    expected = json.load(open(expected_path))
    n = 0
    topics = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary is not None, "no summary section"
        assert summary.chunk_indexes, "no chunk indexes"
        assert all(c.compression == "zstd" for c in summary.chunk_indexes), "chunks not zstd"
        header = reader.get_header()
        assert header.profile == "ros2", header.profile
        for schema in summary.schemas.values():
            assert schema.encoding == "ros2msg", schema.encoding
        for channel in summary.channels.values():
            assert channel.message_encoding == "cdr", channel.message_encoding
        for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
            assert n < len(expected), "more messages than written"
            e = expected[n]
            where = f"message {n} on {channel.topic}"
            assert channel.topic == e["topic"], f"{where}: expected {e['topic']}"
            assert schema.name == e["schema"], f"{where}: schema {schema.name}"
            assert message.log_time == e["log_time"], f"{where}: log time"
            same(e["fields"], plain(decoded), where)
            topics[channel.topic] = topics.get(channel.topic, 0) + 1
            n += 1
    assert n == len(expected), f"{n} messages decoded, {len(expected)} written"
    counts = ", ".join(f"{t} {c}" for t, c in sorted(topics.items()))
    print(f"rowfollow recording: all {n} messages decode with the right values ({counts})")


def main(argv):
    if len(argv) == 3 and argv[1] == "write-bag":
        write_bag(argv[2])
    elif len(argv) == 3 and argv[1] == "check-replay":
        check_replay(argv[2])
    elif len(argv) == 4 and argv[1] == "check-ours":
        check_ours(argv[2], argv[3])
    else:
        print(__doc__, file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
