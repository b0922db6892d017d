#!/usr/bin/env bash
# Simulation speed of the current code against an earlier revision, on the
# same machine in one run.
#
#   scripts/sim-speed.sh [BASE_REV [ROUNDS [TRIAL ARGUMENTS...]]]
#
# BASE_REV (default: the revision before the simulator's speed-ups) is
# exported (git archive) into target/sim-speed/base and built in release in
# a target directory of its own, deleted once its binary is copied (kept
# for the next run of the same revision); the current work tree is built
# as usual.
# Then both `row-follow` binaries run the same trial, alternating, ROUNDS
# times (default 1; the default trial is the README's main job). It prints
# each run's speed line (simulated time over the runs' wall time, per core),
# the CPU time each binary used, and the ratios current / base. On a machine
# shared with other work, wall times grow with the load; CPU time grows less,
# and the alternation spreads the load over both.
#
# Needs cargo, git and bash.
set -euo pipefail

cd "$(dirname "$0")/.."
base_rev="${1:-ab77970}"
rounds="${2:-1}"
shift $(($# < 2 ? $# : 2))
if [ "$#" -eq 0 ]; then
    set -- trial --suite paper --pipelines pl,pl-ekf,robust --seeds 5
fi
case "$rounds" in
'' | *[!0-9]*)
    echo "sim-speed.sh: ROUNDS must be a whole number, not '$rounds'" >&2
    exit 2
    ;;
esac
if ! base_sha="$(git rev-parse --verify --quiet "$base_rev^{commit}")"; then
    echo "sim-speed.sh: '$base_rev' is not a revision of this repository" >&2
    exit 2
fi

target="${CARGO_TARGET_DIR:-$PWD/target}"
work="$target/sim-speed"
mkdir -p "$work"
tree="$work/base"
if [ "$(cat "$tree/.revision" 2>/dev/null)" != "$base_sha" ]; then
    rm -rf "$tree"
    mkdir -p "$tree"
    git archive "$base_sha" | tar -x -C "$tree"
    echo "$base_sha" >"$tree/.revision"
fi

# build DIR TARGET NAME: builds row-follow from DIR into the target
# directory TARGET and keeps a copy as $work/NAME.
build() {
    (cd "$1" && CARGO_TARGET_DIR="$2" cargo build --quiet --release -p row-linux --bin row-follow)
    cp "$2/release/row-follow" "$work/$3"
}
echo "== building $base_rev ($base_sha) and the current tree" >&2
# The base in a target directory of its own (cargo gives both trees' crates
# the same names, so one directory would hold one build), removed after.
if [ ! -x "$work/row-follow-base" ] || [ "$(cat "$work/base.revision" 2>/dev/null)" != "$base_sha" ]; then
    build "$tree" "$work/target" row-follow-base
    echo "$base_sha" >"$work/base.revision"
    rm -rf "$work/target"
fi
build "$PWD" "$target" row-follow-current
if cmp -s "$work/row-follow-base" "$work/row-follow-current" &&
    ! git diff --quiet "$base_sha" -- row-core row-hal row-sim row-linux; then
    echo "sim-speed.sh: both builds gave the same binary although the code differs" >&2
    exit 1
fi

# run NAME ARGS...: row-follow ARGS with binary NAME; appends its speed line and CPU time.
run() {
    local name="$1" cpu line
    shift
    local out="$work/$name.out"
    TIMEFORMAT='%U %S'
    cpu=$({ time "$work/row-follow-$name" "$@" >"$out" 2>/dev/null; } 2>&1)
    cpu=$(echo "$cpu" | awk '{print $1 + $2}')
    line=$(grep 'real time per core' "$out" | tail -1)
    echo "$name: $line; ${cpu} CPU s"
    echo "$name $(echo "$line" | sed -n 's/.*: \([0-9]*\)× real time per core.*/\1/p') $cpu \
$(echo "$line" | sed -n 's/.*runs, \([0-9]*\) simulated s.*/\1/p')" >>"$work/speeds.txt"
}

: >"$work/speeds.txt"
echo "== row-follow $*" >&2
for _ in $(seq "$rounds"); do
    run base "$@"
    run current "$@"
done
if ! diff <(head -n -1 "$work/base.out") <(head -n -1 "$work/current.out") >/dev/null; then
    echo "sim-speed.sh: the two builds printed different tables (see $work/*.out)" >&2
    exit 1
fi
awk '
    { per[$1] += $2; cpu[$1] += $3; sim[$1] += $4; n[$1]++ }
    END {
        b = per["base"] / n["base"]; c = per["current"] / n["current"]
        bc = sim["base"] / cpu["base"]; cc = sim["current"] / cpu["current"]
        printf "per core, mean of %d rounds: base %.0f×, current %.0f×, ratio %.2f\n", n["base"], b, c, c / b
        printf "simulated s per CPU s: base %.0f×, current %.0f×, ratio %.2f\n", bc, cc, cc / bc
        printf "tables: the same\n"
    }' "$work/speeds.txt"
