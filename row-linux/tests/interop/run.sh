#!/usr/bin/env bash
# MCAP interop with the Python `mcap` and `mcap-ros2-support` packages:
#  1. a bag written by the Python package (LaserScan, Imu, Odometry) replays
#     with `row-follow replay` to the right estimates;
#  2. every message of a rowfollow recording decodes with the Python package
#     with the values rowfollow wrote.
# Call from anywhere: bash row-linux/tests/interop/run.sh
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)"
cd "$ROOT"
TARGET="${CARGO_TARGET_DIR:-$ROOT/target}"
VENV="$TARGET/interop-venv"
OUT="$TARGET/interop"
SCRIPT="$ROOT/row-linux/tests/interop/mcap_interop.py"
mkdir -p "$OUT"

if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV"
fi
"$VENV/bin/pip" install --quiet --disable-pip-version-check mcap mcap-ros2-support
PY="$VENV/bin/python"

cargo build --quiet -p row-linux --bin row-follow
BIN="$TARGET/debug/row-follow"

passed=0
failed=0
check() {
  local name="$1"
  shift
  if "$@"; then
    passed=$((passed + 1))
  else
    echo "interop: FAILED: $name" >&2
    failed=$((failed + 1))
  fi
}

replay_python_bag() {
  "$PY" "$SCRIPT" write-bag "$OUT/python.mcap" &&
    "$BIN" replay "$OUT/python.mcap" >"$OUT/python.replay.jsonl" &&
    "$PY" "$SCRIPT" check-replay "$OUT/python.replay.jsonl"
}

decode_our_recording() {
  # The test writes into cargo's CARGO_TARGET_TMPDIR (target/tmp).
  cargo test --quiet -p row-linux --test record_interop \
    write_interop_recording >/dev/null &&
    "$PY" "$SCRIPT" check-ours "$TARGET/tmp/interop/ours.mcap" "$TARGET/tmp/interop/ours.expected.json"
}

check "replay a bag written by the Python mcap package" replay_python_bag
check "decode a rowfollow recording with mcap-ros2-support" decode_our_recording

echo "mcap interop: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
