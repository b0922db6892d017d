#!/usr/bin/env bash
# Regenerates the generated files that are checked in, deliberately, after a
# change that is meant to move them. CI never runs this: the ordinary tests
# compare against (golden results) or exercise the generators of (fuzz seeds)
# these files without writing into the source tree.
#
#   scripts/regenerate-fixtures.sh            everything below
#   scripts/regenerate-fixtures.sh golden     row-sim/tests/golden/suite.json
#   scripts/regenerate-fixtures.sh fuzz-seeds fuzz/corpus/{scip_decode,field_file,scan_pipeline}/seed-*
#
# Then review `git diff` and commit the files with the change that moved them.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

what=("$@")
if [ ${#what[@]} -eq 0 ]; then
  what=(golden fuzz-seeds)
fi

for w in "${what[@]}"; do
  case "$w" in
    golden)
      cargo test -p row-sim --test golden_suite -- --ignored --nocapture write_the_golden_results
      ;;
    fuzz-seeds)
      cargo test -p row-linux --test fuzz_seeds -- --ignored --nocapture write_the_fuzz_seeds
      ;;
    *)
      echo "regenerate-fixtures: unknown set '$w' (golden, fuzz-seeds)" >&2
      exit 2
      ;;
  esac
done

git status --short -- row-sim/tests/golden fuzz/corpus
