#!/bin/sh
# Regenerates docs/results.md from measurements made at the current revision.
#
#   scripts/results.sh [SEED_START...]    (default: 100 500 600 700)
#
# Builds `row-follow` and `per-scan` in release, runs the README's main job,
# the paper suite on the first seed set (20 seeds from the first SEED_START,
# every pipeline) and the field suite on it, draws the README's picture,
# counts instructions per scan with callgrind, runs the two tests that print
# a figure, then the paper suite on the other seed sets (`pl-ekf` and
# `robust`), and writes every output into docs/results-data/. A measurement
# cut short leaves no JSON and is left out of the page. Then
# scripts/results.py turns those files into docs/results.md and refreshes the
# README's tables; `python3 scripts/results.py` alone regenerates the page
# from the files already there.
#
# Needs cargo, valgrind, python3 (3.11, standard library only) and git. The
# trials use every core; on two cores shared with other builds the whole run
# took well over an hour.
set -eu

cd "$(dirname "$0")/.."
target="${CARGO_TARGET_DIR:-target}"
out=docs/results-data
mkdir -p "$out"
if [ "$#" -eq 0 ]; then
    set -- 100 500 600 700
fi

cargo build --release -p row-linux --bin row-follow
cargo build --release -p rowfollow-examples --bin per-scan
rf="$target/release/row-follow"
per_scan="$target/release/per-scan"

# Where and on what this was measured.
{
    printf 'revision\t%s\n' "$(git rev-parse HEAD)"
    if [ -n "$(git status --porcelain -- . ':!docs' ':!README.md' ':!CHANGELOG.md' ':!scripts')" ]; then
        printf 'code\tmodified against the revision\n'
    else
        printf 'code\tas committed\n'
    fi
    printf 'date\t%s\n' "$(date -u +%Y-%m-%d)"
    printf 'machine\t%s, %s cores\n' "$(uname -m)" "$(nproc)"
    printf 'load at the start\t%s\n' "$(cut -d' ' -f1-3 /proc/loadavg)"
} >"$out/revision.tsv"

# One line per measurement: name, then the command as a reader would type it.
commands="$out/commands.tsv"
: >"$commands"

# run NAME COMMAND...: runs a row-follow command, keeps what it printed.
run() {
    name="$1"
    shift
    printf '%s\t%s\n' "$name" "row-follow $*" >>"$commands"
    echo "== $name: row-follow $*" >&2
    "$rf" "$@" >"$out/$name.txt"
}

run main trial --suite paper --pipelines pl,pl-ekf,robust --seeds 5 --json "$out/main.json"
# The first report set with every pipeline (the paper's two beside robust), and
# the field suite on it.
first="$1"
shift
run "paper-$first" trial --suite paper --pipelines pl,pl-ekf,robust --seeds 20 \
    --seed-start "$first" --json "$out/paper-$first.json"
run "field-$first" trial --suite field --pipelines pl-ekf,robust --seeds 20 \
    --seed-start "$first" --json "$out/field-$first.json"

# The README's picture: the serpentine, robust, the first seed of the first set.
"$rf" sim --field field-serpentine --pipeline robust --seed "$first" \
    --svg docs/pictures/field-serpentine.svg >/dev/null
printf '%s\t%s\n' picture "row-follow sim --field field-serpentine --pipeline robust --seed $first --svg docs/pictures/field-serpentine.svg" >>"$commands"

# Instructions per scan: the difference between 2000 and 1000 scans removes
# start-up and the generation of the scans.
cost="$out/per-scan.tsv"
printf 'pipeline\tscans\tinstructions\n' >"$cost"
for p in pl pl-ekf robust; do
    for n in 1000 2000; do
        collected=$(valgrind --tool=callgrind --callgrind-out-file=/dev/null \
            "$per_scan" "$n" "$p" 2>&1 >/dev/null | sed -n 's/.*Collected : *\([0-9]*\).*/\1/p')
        printf '%s\t%s\t%s\n' "$p" "$n" "$collected" >>"$cost"
    done
done
printf '%s\t%s\n' per-scan "valgrind --tool=callgrind --callgrind-out-file=/dev/null target/release/per-scan N PIPELINE" >>"$commands"
"$per_scan" 2000 pl-ekf >"$out/per-scan-sizes.txt"
printf '%s\t%s\n' per-scan-sizes "target/release/per-scan 2000 pl-ekf" >>"$commands"

# The tests that print a figure.
cargo test -p row-core --test finder_properties -- --nocapture >"$out/finder-properties.txt"
printf '%s\t%s\n' finder-properties "cargo test -p row-core --test finder_properties -- --nocapture" >>"$commands"
cargo test --release -p row-linux --test estimate_leaves -- --nocapture >"$out/estimate-leaves.txt"
printf '%s\t%s\n' estimate-leaves "cargo test --release -p row-linux --test estimate_leaves -- --nocapture" >>"$commands"

# The other seed sets, pl-ekf against robust.
for start in "$@"; do
    run "paper-$start" trial --suite paper --pipelines pl-ekf,robust --seeds 20 \
        --seed-start "$start" --json "$out/paper-$start.json"
done

printf 'load at the end\t%s\n' "$(cut -d' ' -f1-3 /proc/loadavg)" >>"$out/revision.tsv"

python3 scripts/results.py
