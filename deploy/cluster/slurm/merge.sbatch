#!/bin/bash
# Merges the parts the array job trial.sbatch wrote (submit it with
# --dependency=afterok:ARRAY_JOB_ID, as submit.sh does): checks that they are
# of one build and trial and that no run is missing or there twice, then
# writes the table (table.txt, as one process running the whole trial prints
# it), every run's results (results.json) and the merged results file
# (results.jsonl) into TRIAL_DIR.
#
#SBATCH --job-name=rowfollow-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --time=00:30:00
#SBATCH --output=rowfollow-merge-%j.log
set -euo pipefail

row_follow="${ROW_FOLLOW:-row-follow}"
dir="${TRIAL_DIR:?set TRIAL_DIR to the directory of the trial job}"

"$row_follow" trial merge "$dir"/part-*.jsonl \
    --json "$dir/results.json" --out "$dir/results.jsonl" >"$dir/table.txt"
cat "$dir/table.txt"
