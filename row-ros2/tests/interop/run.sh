#!/usr/bin/env bash
# ROS 2 interop of rowfollow's node with other implementations, on loopback:
#  (b) an Eclipse Cyclone DDS peer (the `cyclonedds` Python package) drives
#      `row-follow ros2` and checks its commands, estimates, diagnostics and
#      safety timings, and measures its CPU and memory at 40 Hz;
#  (c) the node's message bytes decode with rosbags' Humble and Jazzy types.
# Call from anywhere: bash row-ros2/tests/interop/run.sh
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)"
cd "$ROOT"
TARGET="${CARGO_TARGET_DIR:-$ROOT/target}"
VENV="$TARGET/ros2-venv"

if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV"
fi
"$VENV/bin/pip" install --quiet --disable-pip-version-check cyclonedds rosbags

cargo build --quiet -p row-linux --bin row-follow
cargo test --quiet -p row-ros2 --test cdr_bytes
timeout 300 "$VENV/bin/python" "$ROOT/row-ros2/tests/interop/ros2_interop.py" \
  "$TARGET/debug/row-follow" "$TARGET/tmp/ros2-cdr" "$ROOT/rowfollow_msgs/msg"
