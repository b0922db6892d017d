#!/bin/bash
# Submits a sharded trial: the array job of SHARDS tasks (trial.sbatch) and
# the merge job that starts once every task has succeeded (merge.sbatch).
#
#   deploy/cluster/slurm/submit.sh DIR SHARDS [TRIAL ARGS...]
#   deploy/cluster/slurm/submit.sh "$PWD/sweep" 32 --suite paper --pipelines pl-ekf,robust --seeds 400
#
# Without TRIAL ARGS the trial is trial.sbatch's default. The table ends up in
# DIR/table.txt.
set -euo pipefail

if [ "$#" -lt 2 ]; then
    echo "usage: $0 DIR SHARDS [TRIAL ARGS...]" >&2
    exit 2
fi
dir="$1"
shards="$2"
shift 2
case "$shards" in
'' | *[!0-9]* | 0)
    echo "$0: SHARDS must be a whole number of at least 1, not \"$shards\"" >&2
    exit 2
    ;;
esac
here="$(cd "$(dirname "$0")" && pwd)"
mkdir -p "$dir"
export TRIAL_DIR="$dir"
if [ "$#" -gt 0 ]; then
    export TRIAL_ARGS="$*"
fi
array=$(sbatch --parsable --array="0-$((shards - 1))" "$here/trial.sbatch")
array="${array%%;*}"
merge=$(sbatch --parsable --dependency="afterok:$array" "$here/merge.sbatch")
echo "trial array job $array ($shards shards), merge job $merge; the table will be in $dir/table.txt"
