#!/bin/bash
# One shard of a rowfollow trial per Slurm array task, streamed into its own
# results file. submit.sh submits this array and the merge job after it; to
# submit by hand (TRIAL_DIR must be the same for both jobs):
#
#   export TRIAL_DIR=$PWD/trial-paper
#   jid=$(sbatch --parsable --array=0-15 trial.sbatch)
#   sbatch --dependency=afterok:$jid merge.sbatch
#
# Every task finds its shard with `--shard auto`: SLURM_ARRAY_TASK_ID minus
# SLURM_ARRAY_TASK_MIN, of SLURM_ARRAY_TASK_COUNT (so the array must be a
# plain range, no step). A requeued or resubmitted task continues its file
# (--resume) instead of starting over.
#
# Settings (environment, exported by sbatch):
#   ROW_FOLLOW   the binary (default: row-follow on PATH)
#   TRIAL_ARGS   the trial (default: the paper suite, three pipelines, 100 seeds)
#   TRIAL_DIR    where the parts go (default: trial-ARRAY_JOB_ID in the submit directory)
#
#SBATCH --job-name=rowfollow-trial
#SBATCH --array=0-15
#SBATCH --cpus-per-task=4
#SBATCH --mem-per-cpu=1G
#SBATCH --time=02:00:00
#SBATCH --requeue
#SBATCH --output=rowfollow-trial-%A_%a.log
set -euo pipefail

row_follow="${ROW_FOLLOW:-row-follow}"
trial_args="${TRIAL_ARGS:---suite paper --pipelines pl,pl-ekf,robust --seeds 100}"
dir="${TRIAL_DIR:-${SLURM_SUBMIT_DIR:-$PWD}/trial-${SLURM_ARRAY_JOB_ID:?not in a Slurm array job}}"
shard=$((SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN))

mkdir -p "$dir"
# TRIAL_ARGS is a list of words on purpose.
# shellcheck disable=SC2086
exec "$row_follow" trial $trial_args \
    --shard auto \
    --threads "${SLURM_CPUS_PER_TASK:-0}" \
    --out "$dir/part-$shard.jsonl" --resume
