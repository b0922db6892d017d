#!/usr/bin/env python3
"""The whole-field table from `row-follow trial --json` results.

    row-follow trial --suite field --pipelines pl-ekf,robust --seeds 20 \\
        --seed-start 100 --json field.json
    python3 scripts/field-table.py field.json

The file may also be a results file of `trial --out` or `trial merge --out`
(a header line, then one run a line), plain or gzip'd.

Per field and pipeline: fields driven to the end without any intervention,
the share of headland turns done without help, the mean time of a done turn
(from the row end to the follower taking the new lane), the row-end
overshoot (LiDAR past the lane's last plant when the end was declared; mean
and largest over every lane end) and the interventions by cause; then the
row ends declared early, over all runs; per pipeline, the share of lane ends
within 1 m past the last plant, the longest done turn and the early row ends.
Standard library only; reads `-` as stdin. scripts/results.py uses the same
functions for docs/results.md.
"""

import gzip
import json
import sys


def load(path) -> list:
    """The runs of a results document or results file, plain or gzip'd
    (`-`: stdin), in run order."""
    if str(path) == "-":
        data = sys.stdin.buffer.read()
    else:
        with open(path, "rb") as f:
            data = f.read()
    if data[:2] == b"\x1f\x8b":
        data = gzip.decompress(data)
    text = data.decode("utf-8")
    first = text.split("\n", 1)[0]
    try:
        header = json.loads(first)
    except ValueError:
        header = None
    if isinstance(header, dict) and str(header.get("format", "")).startswith("rowfollow-trial-results/"):
        # A results file: runs in the order they finished; a last line cut
        # short by a kill is left out, as row-follow does.
        lines = text.split("\n")[1:]
        runs = [json.loads(l) for l in lines[:-1] if l.strip()]
        runs.sort(key=lambda r: r["run"])
        return runs
    doc = json.loads(text)
    return doc["results"] if isinstance(doc, dict) else doc


def table(results: list) -> list:
    """The per-field table, as Markdown lines."""
    groups = {}
    for r in results:
        groups.setdefault((r["scenario"], r["pipeline"]), []).append(r)
    lines = [
        "| field | pipeline | fields clean | turns done | s/turn | overshoot (m) "
        "| interventions: turn / gap / perception / control / bad start |",
        "|---|---|---|---|---|---|---|",
    ]
    for (scenario, pipeline), runs in groups.items():
        clean = sum(
            1 for r in runs if r["interventions"]["total"] == 0 and r["end_of_lane"] == 1
        )
        done = sum(r["turns"]["done"] for r in runs)
        failed = sum(r["turns"]["failed"] for r in runs)
        secs = [t for r in runs for t in r["turn_seconds"]]
        over = [m for r in runs for m in r["end_of_row_overshoot_m"]["lanes"]]
        iv = {k: sum(r["interventions"][k] for r in runs) for k in
              ("turn", "gap", "perception", "control", "bad_start")}
        turns = f"{100.0 * done / (done + failed):.0f} % ({done}/{done + failed})" if done + failed else "\u2013"
        per_turn = f"{sum(secs) / len(secs):.1f}" if secs else "\u2013"
        overshoot = (
            f"{minus(sum(over) / len(over))} / {minus(max(over))}" if over else "\u2013"
        )
        lines.append(
            f"| {scenario} | `{pipeline}` | {clean}/{len(runs)} | {turns} | {per_turn} "
            f"| {overshoot} | {iv['turn']} / {iv['gap']} / {iv['perception']} "
            f"/ {iv['control']} / {iv['bad_start']} |"
        )
    return lines


def totals(results: list) -> list:
    """The early row ends over all runs, then one line per pipeline."""
    early_total = sum(r["row_ends_early"] for r in results)
    lines = [f"Row ends declared early (inside the rows): {early_total}."]
    for pipeline in sorted({r["pipeline"] for r in results}):
        runs = [r for r in results if r["pipeline"] == pipeline]
        over = [m for r in runs for m in r["end_of_row_overshoot_m"]["lanes"]]
        secs = [t for r in runs for t in r["turn_seconds"]]
        early = sum(r["row_ends_early"] for r in runs)
        within = sum(1 for m in over if m <= 1.0)
        share = f"{100.0 * within / len(over):.1f} %" if over else "\u2013"
        longest = f"{max(secs):.1f} s" if secs else "\u2013"
        lines.append(
            f"`{pipeline}`: lane ends within 1 m past the last plant {share} of "
            f"{len(over)}; longest done turn {longest}; row ends declared early {early}."
        )
    return lines


def fre_table(results: list) -> list:
    """The Field Robot Event's scores of the runs that carry them (the FRE
    suite), per field and pipeline: the mean distance driven in the task's
    time, plants touched and interventions per field; empty without any."""
    groups = {}
    for r in results:
        if r.get("fre"):
            groups.setdefault((r["scenario"], r["pipeline"]), []).append(r)
    if not groups:
        return []
    lines = [
        "| field | pipeline | fields without intervention | distance in the task's time (m, mean) "
        "| plants touched (mean / most) | interventions (mean / most) |",
        "|---|---|---|---|---|---|",
    ]
    for (scenario, pipeline), runs in groups.items():
        n = len(runs)
        clean = sum(1 for r in runs if r["fre"]["interventions"] == 0 and r["end_of_lane"] == 1)
        dist = sum(r["fre"]["distance_in_task_m"] for r in runs) / n
        touched = [r["fre"]["plants_touched"] for r in runs]
        iv = [r["fre"]["interventions"] for r in runs]
        lines.append(
            f"| {scenario} | `{pipeline}` | {clean}/{n} | {dist:.1f} "
            f"| {sum(touched) / n:.2f} / {max(touched)} | {sum(iv) / n:.2f} / {max(iv)} |"
        )
    return lines


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    results = load(sys.argv[1])
    seeds = sorted({r["seed"] for r in results})
    if seeds:
        print(f"Seeds {seeds[0]}\u2013{seeds[-1]} ({len(seeds)} per field and pipeline).")
        print()
    print("\n".join(table(results)))
    print()
    print("\n".join(totals(results)))
    fre = fre_table(results)
    if fre:
        print()
        print("\n".join(fre))
    return 0


def minus(x: float) -> str:
    """`x` to two decimals with a typographic minus sign."""
    return f"{x:.2f}".replace("-", "\u2212")


if __name__ == "__main__":
    sys.exit(main())
