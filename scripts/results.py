#!/usr/bin/env python3
"""Writes docs/results.md from the measurements in docs/results-data/.

    python3 scripts/results.py [--check]

scripts/results.sh makes the measurements (trial JSON and printed tables,
callgrind instruction counts, the output of two tests) and then runs this.
Every table is computed from those files; each trial's table is also
recomputed from its JSON and compared with the table the trial printed, so a
difference between this script and `row-follow` stops it. The README's
blocks between `<!-- results:NAME -->` and `<!-- /results -->` are refreshed
from the same figures. `--check` writes nothing and exits 1 when
docs/results.md or the README is not what the data give.

Standard library only (Python 3.11).
"""

import importlib.util
import json
import math
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "docs" / "results-data"
PAGE = ROOT / "docs" / "results.md"
README = ROOT / "README.md"
DASH = "\u2013"

# The reference paper's figures (distance per intervention, metres), beside
# the simulated scenarios they correspond to.
PAPER = [
    ("research farm, lanes A\u2013F, 40 Hz", ["lane-a", "lane-b", "sparse-c", "sparse-d",
                                          "cluttered-e", "cluttered-f"], 51.6, 400.0),
    ("production field, 40 Hz", ["production"], 16.3, 56.1),
    ("ES 1, 40 Hz (5 m plots, 0.5 m alleys)", ["es1"], None, 47.5),
    ("ES 2, 40 Hz (4.8 m sections, 0.8 m rows)", ["es2"], None, 386.9),
]
# The seed sets scripts/results.sh runs by default: the report seeds first.
SEED_SETS = [100, 500, 600, 700]
# Lane B's interventions at 40, 10 and 5 Hz in the paper (one run each).
PAPER_LANE_B = {"pl": (5, 8, 8), "pl-ekf": (2, 2, 2)}


class DataError(Exception):
    """A measurement file is missing or does not agree with itself."""


def field_table():
    """scripts/field-table.py as a module."""
    spec = importlib.util.spec_from_file_location("field_table", ROOT / "scripts" / "field-table.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def read_json(name: str) -> list | None:
    """The runs of DATA/NAME.json or NAME.jsonl (either may be gzip'd), None
    when absent."""
    for suffix in (".json", ".json.gz", ".jsonl", ".jsonl.gz"):
        path = DATA / f"{name}{suffix}"
        if path.exists():
            return field_table().load(path)
    return None


def read_tsv(name: str) -> list:
    path = DATA / f"{name}.tsv"
    if not path.exists():
        raise DataError(f"{path.relative_to(ROOT)} is missing: run scripts/results.sh")
    rows = []
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.strip():
            rows.append(line.split("\t"))
    return rows


def printed(name: str) -> list:
    """What the measurement printed, line by line."""
    path = DATA / f"{name}.txt"
    if not path.exists():
        raise DataError(f"{path.relative_to(ROOT)} is missing: run scripts/results.sh")
    return path.read_text(encoding="utf-8").splitlines()


# The paper-style table, as row-sim's summary computes and prints it.

def summarize(results: list) -> list:
    """Rows per (scenario, rate, pipeline), in order of first appearance;
    sums exact until rounded once (math.fsum), as row-sim sums them."""
    rows = {}
    sums = ("distance_m", "dl", "dr", "h", "lw", "sim_seconds")
    for r in results:
        key = (r["scenario"], r["pipeline"], r["rate_hz"])
        row = rows.get(key)
        if row is None:
            row = rows[key] = {
                "scenario": r["scenario"], "pipeline": r["pipeline"], "rate_hz": r["rate_hz"],
                "runs": 0, "end_of_lane": 0,
                "iv": {k: 0 for k in ("bad_start", "control", "gap", "perception", "total")},
                **{k: [] for k in sums},
            }
        row["runs"] += 1
        row["distance_m"].append(r["distance_m"])
        for k in row["iv"]:
            row["iv"][k] += r["interventions"][k]
        row["end_of_lane"] += r["end_of_lane"]
        row["dl"].append(r["rmse"]["d_left"])
        row["dr"].append(r["rmse"]["d_right"])
        row["h"].append(r["rmse"]["heading_deg"])
        row["lw"].append(r["lane_width_within_5cm"])
        row["sim_seconds"].append(r["sim_seconds"])
    out = list(rows.values())
    for row in out:
        for k in sums:
            row[k] = math.fsum(row[k]) + 0.0
        n = max(row["runs"], 1)
        for k in ("dl", "dr", "h", "lw"):
            row[k] /= n
        total = row["iv"]["total"]
        row["mpi"] = row["distance_m"] / total if total else None
    return out


def rate(hz: float) -> str:
    """A rate as Rust prints an f32: 40, 12.5."""
    return str(int(hz)) if float(hz).is_integer() else repr(hz)


def format_table(rows: list) -> list:
    lines = [
        f"{'scenario':<12} {'Hz':>5} {'pipe':<7} {'runs':>4} {'dist_m':>9} {'bad':>5} "
        f"{'ctrl':>5} {'gap':>5} {'perc':>5} {'total':>5} {'end':>4} {'m/interv':>9} "
        f"{'rmse_dl':>7} {'rmse_dr':>7} {'rmse_h°':>7} {'lw5cm':>6}"
    ]
    for r in rows:
        i = r["iv"]
        mpi = "-" if r["mpi"] is None else f"{r['mpi']:.1f}"
        lines.append(
            f"{r['scenario']:<12} {rate(r['rate_hz']):>5} {r['pipeline']:<7} {r['runs']:>4} "
            f"{r['distance_m']:>9.1f} {i['bad_start']:>5} {i['control']:>5} {i['gap']:>5} "
            f"{i['perception']:>5} {i['total']:>5} {r['end_of_lane']:>4} {mpi:>9} "
            f"{r['dl']:>7.3f} {r['dr']:>7.3f} {r['h']:>7.2f} {r['lw']:>6.3f}"
        )
    return lines


def checked_table(name: str, results: list) -> tuple:
    """The summary rows and the table, after comparing it with the printed one."""
    rows = summarize(results)
    table = format_table(rows)
    shown = printed(name)
    if [l.rstrip() for l in shown[: len(table)]] != [l.rstrip() for l in table]:
        for mine, theirs in zip(table, shown):
            if mine.rstrip() != theirs.rstrip():
                raise DataError(
                    f"docs/results-data/{name}.txt does not match its JSON: the trial printed "
                    f"{theirs.strip()!r}, the JSON gives {mine.strip()!r}"
                )
        raise DataError(f"docs/results-data/{name}.txt is shorter than its JSON's table")
    return rows, table, shown[len(table):]


def pick(rows: list, scenarios: list, pipeline: str, hz: float = 40.0) -> tuple:
    """Distance and interventions summed over scenarios at one rate."""
    chosen = [r for r in rows if r["scenario"] in scenarios and r["pipeline"] == pipeline
              and r["rate_hz"] == hz]
    return sum(r["distance_m"] for r in chosen), sum(r["iv"]["total"] for r in chosen), chosen


def mpi_text(distance: float, n: int) -> str:
    return f"{distance / n:.1f}" if n else f"\u2265 {distance:.0f}"


def ratio_text(a: tuple, b: tuple) -> str:
    """How many times farther per intervention b goes than a; bounds without interventions."""
    (da, na), (db, nb) = a, b
    if na == 0 and nb == 0:
        return DASH
    if nb == 0:
        return f"\u2265 {na * db / da:.1f}\u00d7"
    if na == 0:
        return f"\u2264 {(db / nb) / da:.1f}\u00d7"
    return f"{(db / nb) / (da / na):.1f}\u00d7"


def seeds_of(results: list) -> str:
    seeds = sorted({r["seed"] for r in results})
    return f"{seeds[0]}\u2013{seeds[-1]}" if len(seeds) > 1 else str(seeds[0])


def paper_comparison(rows: list, pipelines_present: set) -> list:
    sims = [p for p in ("pl", "pl-ekf") if p in pipelines_present]
    head = "| where | paper PL | paper PL+EKF | " + " | ".join(f"sim `{p}`" for p in sims) + " |"
    lines = [head, "|---|---|---|" + "---|" * len(sims)]
    for label, scenarios, pl, ekf in PAPER:
        cells = []
        for p in sims:
            d, n, _ = pick(rows, scenarios, p)
            cells.append(mpi_text(d, n))
        paper = [DASH if v is None else f"{v:g}" for v in (pl, ekf)]
        lines.append(f"| {label} | {paper[0]} | {paper[1]} | " + " | ".join(cells) + " |")
    counts = []
    for p in sims:
        ns = [pick(rows, ["lane-b"], p, hz)[1] for hz in (40.0, 10.0, 5.0)]
        runs = pick(rows, ["lane-b"], p)[2]
        counts.append(" / ".join(map(str, ns)) + f" ({runs[0]['runs']} runs)" if runs else DASH)
    lines.append(
        "| lane B, interventions at 40 / 10 / 5 Hz | "
        + " / ".join(map(str, PAPER_LANE_B["pl"])) + " (1 run) | "
        + " / ".join(map(str, PAPER_LANE_B["pl-ekf"])) + " (1 run) | "
        + " | ".join(counts) + " |"
    )
    return lines


def robust_table(base: list, extra: list) -> list:
    """`pl-ekf` against `robust` on the first set, then the ratio on each other set."""
    head = ("| scenario | Hz | `pl-ekf` m/interv (n) | `robust` m/interv (n) | ratio "
            "| heading RMSE `pl-ekf` / `robust` (°) |")
    rule = "|---|---|---|---|---|---|"
    for seeds, _ in extra:
        head += f" seeds {seeds}: ratio (n / n) |"
        rule += "---|"
    lines = [head, rule]
    for r in base:
        if r["pipeline"] != "robust":
            continue
        pe = next((x for x in base if x["pipeline"] == "pl-ekf" and x["scenario"] == r["scenario"]
                   and x["rate_hz"] == r["rate_hz"]), None)
        if pe is None:
            continue
        a = (pe["distance_m"], pe["iv"]["total"])
        b = (r["distance_m"], r["iv"]["total"])
        cells = [
            r["scenario"], rate(r["rate_hz"]),
            f"{mpi_text(*a)} ({a[1]})", f"{mpi_text(*b)} ({b[1]})", ratio_text(a, b),
            f"{pe['h']:.2f} / {r['h']:.2f}",
        ]
        for _, rows in extra:
            ea = [x for x in rows if x["scenario"] == r["scenario"] and x["rate_hz"] == r["rate_hz"]]
            xa = next((x for x in ea if x["pipeline"] == "pl-ekf"), None)
            xb = next((x for x in ea if x["pipeline"] == "robust"), None)
            if xa is None or xb is None:
                cells.append(DASH)
                continue
            pa = (xa["distance_m"], xa["iv"]["total"])
            pb = (xb["distance_m"], xb["iv"]["total"])
            cells.append(f"{ratio_text(pa, pb)} ({pa[1]} / {pb[1]})")
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def per_scan_cost() -> tuple:
    """Instructions per scan per pipeline, from the callgrind totals."""
    rows = read_tsv("per-scan")[1:]
    counts = {}
    for pipeline, scans, instructions in rows:
        if not instructions:
            raise DataError(f"docs/results-data/per-scan.tsv has no count for {pipeline} {scans}")
        counts.setdefault(pipeline, {})[int(scans)] = int(instructions)
    per = {}
    for pipeline, c in counts.items():
        if 1000 not in c or 2000 not in c:
            raise DataError(f"docs/results-data/per-scan.tsv needs 1000 and 2000 scans of {pipeline}")
        per[pipeline] = (c[2000] - c[1000]) / 1000
    return per, counts


def sizes() -> dict:
    """The sizes per-scan prints, by name."""
    text = "\n".join(printed("per-scan-sizes"))
    found = {}
    for name, pattern in (
        ("follower", r"size_of Follower[^:]*: (\d+) bytes"),
        ("scan", r"size_of Scan: (\d+) bytes"),
        ("parallel", r"ParallelRowFinder (\d+) bytes"),
        ("lane_filter", r"LaneFilter (\d+) bytes"),
        ("histogram", r"HistogramRowFinder (\d+) bytes"),
        ("ekf", r"Ekf (\d+) bytes"),
    ):
        m = re.search(pattern, text)
        if m is None:
            raise DataError(f"docs/results-data/per-scan-sizes.txt does not say {name}'s size")
        found[name] = int(m.group(1))
    m = re.search(r"(\d+) ns/scan, ([\d.]+) %", text)
    found["wall"] = (int(m.group(1)), m.group(2)) if m else None
    return found


def cost_table(per: dict) -> list:
    base = per.get("pl-ekf")
    lines = ["| pipeline | instructions per scan | against `pl-ekf` |", "|---|---|---|"]
    for p in ("pl", "pl-ekf", "robust"):
        if p in per:
            share = f"{per[p] / base:.2f}\u00d7" if base else DASH
            lines.append(f"| `{p}` | {per[p]:,.0f} | {share} |")
    return lines


def test_lines(name: str, pattern: str) -> list:
    path = DATA / f"{name}.txt"
    if not path.exists():
        return []
    return [l.strip() for l in path.read_text(encoding="utf-8").splitlines() if re.search(pattern, l)]


def sim_speed():
    """The simulation-speed section and the README's speed table, from
    sim-speed.txt (what scripts/sim-speed.sh printed) and sim-profile.tsv (the
    profile's shares, base against current), or None without them."""
    text_path, prof_path = DATA / "sim-speed.txt", DATA / "sim-profile.tsv"
    if not text_path.exists() or not prof_path.exists():
        return None
    lines = [l.rstrip() for l in text_path.read_text(encoding="utf-8").splitlines() if l.strip()]
    per_core = [l for l in lines if l.startswith("per core")]
    cpu = [l for l in lines if l.startswith("simulated s per CPU s")]
    if not per_core or not cpu:
        raise DataError("docs/results-data/sim-speed.txt lacks the ratios sim-speed.sh prints")
    nums = lambda l: re.findall(r"([0-9.]+)×", l) + re.findall(r"ratio ([0-9.]+)", l)
    (pb, pc, pr), (cb, cc, cr) = nums(per_core[-1]), nums(cpu[-1])
    instr = [l for l in lines if l.startswith("instructions")]
    if not instr:
        raise DataError("docs/results-data/sim-speed.txt lacks the instruction counts")
    ib, ic, ir = re.findall(r"base ([0-9,]+), current ([0-9,]+), ratio ([0-9.]+)", instr[-1])[0]
    rows = read_tsv("sim-profile")
    header, body = rows[0], rows[1:]
    page = [
        "## Simulation speed",
        "",
        "The README's main job against the revision before the simulator's speed-ups,",
        "built and run one after the other on the same machine in one run:",
        "",
        "```sh",
        "scripts/sim-speed.sh ab77970",
        "```",
        "",
        "```",
    ]
    page.extend(lines)
    page.extend([
        "```",
        "",
        "`per core` is what the trial prints (simulated time over the summed wall time",
        "of the runs); on a loaded machine it falls with the load, and so, less, does the",
        "CPU time each binary used (a ratio of the per-core figures far from that of the",
        "CPU times means the load changed between the two runs). The last line,",
        "callgrind's count of the instructions",
        "of one trial (`valgrind --tool=callgrind --callgrind-out-file=/dev/null",
        "row-follow trial --field cluttered-f --pipelines pl,pl-ekf,robust --seeds 1",
        "--threads 1` with each binary), does not depend on the load: it is the measure",
        "to trust on a shared machine. Where the time of a closed-loop run goes, as shares",
        "of the samples of `perf record --call-graph dwarf` over the paper suite with",
        "one seed on one thread (each part with what it calls):",
        "",
        "| " + " | ".join(header) + " |",
        "|" + "---|" * len(header),
    ])
    page.extend("| " + " | ".join(r) + " |" for r in body)
    page.extend([
        "",
        "```sh",
        "cargo build --release -p row-linux --bin row-follow   # the release profile keeps line tables",
        "perf record -F 300 --call-graph dwarf,16384 target/release/row-follow trial --suite paper \\",
        "    --pipelines pl,pl-ekf,robust --seeds 1 --threads 1",
        "perf report --children --sort symbol",
        "```",
        "",
        "The LiDAR model is the larger part of the time: casting the scan, then for every",
        "beam that hit something a dropout draw and a Gaussian range noise sample from the",
        "run's random stream, which must stay as they are for the results to stay the same.",
        "The ray caster's first pass over the circles now works on several circles at once;",
        "the other parts are the same code, and their shares grew as the whole shrank.",
        "",
    ])
    # Not the per-core figures: on a shared machine they follow the load.
    readme = [
        "| | main job, simulated s per CPU s | instructions of a `cluttered-f` trial |",
        "|---|---|---|",
        f"| before (`ab77970`) | {cb}× | {ib} |",
        f"| now | {cc}× | {ic} |",
        f"| speed-up | {cr} | {ir} |",
    ]
    return {"page": page, "readme": readme}


def fmt_int(n: float) -> str:
    return f"{n:,.0f}"


def build() -> tuple:
    """docs/results.md and the README blocks, as text."""
    rev = {k: v for k, v in (r[:2] for r in read_tsv("revision") if len(r) >= 2)}
    commands = {name: cmd for name, cmd in read_tsv("commands")}
    main = read_json("main")
    if main is None:
        raise DataError("docs/results-data/main.json is missing: run scripts/results.sh")
    main_rows, main_table, main_tail = checked_table("main", main)

    paper_sets = []
    for path in sorted(DATA.glob("paper-*.json*")):
        name = path.name.split(".")[0]
        runs = read_json(name)
        rows, table, tail = checked_table(name, runs)
        paper_sets.append((name, runs, rows, table, tail))
    paper_sets.sort(key=lambda s: min(r["seed"] for r in s[1]))
    field_sets = []
    for path in sorted(DATA.glob("field-*.json*")):
        name = path.name.split(".")[0]
        runs = read_json(name)
        _, _, tail = checked_table(name, runs)
        field_sets.append((name, runs, tail))
    per, _ = per_scan_cost()
    sz = sizes()
    ft = field_table()

    out = []
    w = out.append
    w("# Measured results")
    w("")
    w("<!-- Generated by scripts/results.py from docs/results-data/; do not edit by hand. -->")
    w("")
    w("Every figure in this project's documentation comes from this page, and every table")
    w("here is computed by `scripts/results.py` from the files in")
    w("[results-data/](results-data/), which `scripts/results.sh` writes by running the")
    w("commands shown. To measure again at another revision:")
    w("")
    w("```sh")
    w("scripts/results.sh              # every measurement below, then the page (an hour or more)")
    w("python3 scripts/results.py      # the page again from the files already there")
    w("```")
    w("")
    json_bytes = sum(p.stat().st_size for p in DATA.glob("*.json*"))
    w(f"The trials' JSON ({json_bytes / 1e6:.1f} MB) is not committed: `scripts/results.sh` "
      "writes it. The tables the trials printed, the instruction counts and the tests' "
      "output are committed beside it, and this page's tables are checked against them.")
    w("")
    w(f"Measured at revision `{rev.get('revision', '?')}` (code {rev.get('code', '?')}), "
      f"{rev.get('date', '?')}, on {rev.get('machine', '?')}; load average "
      f"{rev.get('load at the start', '?')} at the start"
      + (f" and {rev['load at the end']} at the end" if "load at the end" in rev else "")
      + " (the machine was shared with other builds, so wall times are upper bounds;"
      " instruction counts and simulated results do not depend on load).")
    w("")
    w("## Seeds")
    w("")
    w("A run is fixed by its field, seed, pipeline, rate and speed: the same command gives")
    w("the same figures, bit for bit. Seeds **100\u2013119** are the report seeds of the paper")
    w("and field suites (and seed 7001 of the leaf benchmark): no parameter was tuned on")
    w("them, though earlier versions were measured on them too. Tuning used seeds 0\u201399")
    w("and 200\u2013399 of the paper suite, 0\u201399 and")
    w("200\u2013939 of the field suite and seeds 1\u20136 of the leaf benchmark. Seeds")
    w("500\u2013519, 600\u2013619 and 700\u2013719 of the paper suite are further checks, never")
    w("tuned on; earlier versions of `robust` were run on 500\u2013519 and 600\u2013619. The")
    w("README's main job runs seeds 0\u20134, which are tuning seeds for `robust`.")
    w("")
    w("Columns of the trial tables: distances and interventions summed over the seeds;")
    w("`bad`, `ctrl`, `gap`, `perc` are the interventions by cause (bad start, control,")
    w("gap, perception); `end` the runs that reached the end of the lane; `m/interv` the")
    w("autonomous distance per intervention; RMSE of the estimate against the simulator's")
    w("truth (heading in degrees); `lw5cm` the share of scans whose lane-width estimate is")
    w("within 5 cm of the true width. \"\u2265 d\" stands for a distance driven without any")
    w("intervention. [cli.md](cli.md#the-results-document-of-sim-and-trial) defines every")
    w("field of the JSON.")
    w("")

    w("## The main job (seeds 0\u20134)")
    w("")
    w("```sh")
    w(commands.get("main", "?"))
    w("```")
    w("")
    w("```")
    out.extend(main_table)
    out.extend(l for l in main_tail if l.strip())
    w("```")
    w("")
    w("Beside the reference paper's figures (distance per intervention in metres, the")
    w("research-farm row summed over lanes A\u2013F):")
    w("")
    out.extend(paper_comparison(main_rows, {r["pipeline"] for r in main}))
    w("")
    w("Reading the comparison: the paper's figures are single field days, ours sums over")
    w("seeds, and five seeds give a handful of `pl-ekf` interventions per scenario, so")
    w("each ratio moves by tens of percent with the seed set (the report seeds below")
    w("have twenty). The simulator models no weather, dust, wet leaves, robot faults,")
    w("operator stops or partial runs, so well-kept fields come out easier than real")
    w("ones. Where the paper leaves a choice open, `pl` takes the sensible reading: its")
    w("heading comes from the side whose line is longest for its residual, so a short")
    w("leaf seen by many beams does not set it, which makes it a stronger baseline.")
    w("")

    for i, (name, runs, rows, table, tail) in enumerate(paper_sets):
        seeds = seeds_of(runs)
        if i == 0:
            w(f"## The paper suite on the report seeds {seeds}")
        else:
            w(f"## The paper suite on seeds {seeds}")
        w("")
        w("```sh")
        w(commands.get(name, "?"))
        w("```")
        w("")
        w("```")
        out.extend(table)
        out.extend(l for l in tail if l.strip())
        w("```")
        w("")
        if i == 0:
            present = {r["pipeline"] for r in runs}
            if present & {"pl", "pl-ekf"}:
                w("Beside the reference paper's figures:")
                w("")
                out.extend(paper_comparison(rows, present))
                w("")
    run_starts = {min(r["seed"] for r in s[1]) for s in paper_sets}
    missing = [f"{s}\u2013{s + 19}" for s in SEED_SETS if s not in run_starts]
    if missing:
        w(f"Not run at this revision: the paper suite on seeds {', '.join(missing)} "
          f"(`scripts/results.sh {' '.join(str(s) for s in SEED_SETS)}` runs every set).")
        w("")
    if paper_sets:
        base = paper_sets[0]
        extra = [(seeds_of(s[1]), s[2]) for s in paper_sets[1:]]
        w(f"### `robust` against `pl-ekf`")
        w("")
        w(f"Seeds {seeds_of(base[1])}; the ratio is `robust`'s distance per intervention over")
        w("`pl-ekf`'s (a bound when either had none; n = interventions), and the last columns")
        w("give the same ratio on the other seed sets, from the tables above.")
        w("")
        out.extend(robust_table(base[2], extra))
        w("")

    for name, runs, tail in field_sets:
        w(f"## The field suite on seeds {seeds_of(runs)}")
        w("")
        w("```sh")
        w(commands.get(name, "?"))
        w(f"python3 scripts/field-table.py docs/results-data/{name}.json")
        w("```")
        w("")
        w("`fields clean` = driven to the end of the last lane without any intervention;")
        w("`turns done` = turns that ended with the robot driving its first metre of the right")
        w("lane without help; `s/turn` = mean time from the row end to the follower taking the")
        w("new lane; overshoot = LiDAR past the lane's last plant when the row end was declared,")
        w("mean / largest over every lane end, negative before it.")
        w("")
        out.extend(ft.table(runs))
        w("")
        for line in ft.totals(runs):
            w(line)
            w("")
        tail = [l for l in tail if "real time" in l]
        if tail:
            w(f"The trial's last line: `{tail[-1].strip()}`")
            w("")

    if "picture" in commands:
        w("The README's picture, [pictures/field-serpentine.svg](pictures/field-serpentine.svg):")
        w("")
        w("```sh")
        w(commands["picture"])
        w("```")
        w("")

    w("## Per-scan cost")
    w("")
    w("Instructions per scan (x86-64) of the whole pipeline \u2014 row finder, estimator")
    w("predict and update, guidance, PID \u2014 on 600 fixed simulated scans (seed 0: a")
    w("straight `lane-a`, `cluttered-f`, and `lane-b` driving into its 2 m gap): the")
    w("difference between callgrind's totals for 2000 and for 1000 scans, divided by 1000,")
    w("which removes start-up and the generation of the scans.")
    w("")
    w("```sh")
    w("cargo build --release -p rowfollow-examples --bin per-scan")
    w("valgrind --tool=callgrind --callgrind-out-file=/dev/null target/release/per-scan 1000 PIPELINE")
    w("valgrind --tool=callgrind --callgrind-out-file=/dev/null target/release/per-scan 2000 PIPELINE")
    w("```")
    w("")
    cost = cost_table(per)
    out.extend(cost)
    w("")
    w(f"`{commands.get('per-scan-sizes', 'per-scan 2000 pl-ekf')}` prints the sizes: the "
      f"`Follower` (any pipeline, 1081 beams) is {fmt_int(sz['follower'])} bytes, a `Scan` "
      f"{fmt_int(sz['scan'])}; `pl-ekf`'s `HistogramRowFinder` {fmt_int(sz['histogram'])} and "
      f"`Ekf` {fmt_int(sz['ekf'])}; `robust`'s `ParallelRowFinder` {fmt_int(sz['parallel'])} "
      f"and `LaneFilter` {fmt_int(sz['lane_filter'])}.")
    if sz["wall"]:
        ns, share = sz["wall"]
        w(f"Its wall-clock figure in the same run, on the shared machine: {fmt_int(ns)} ns per "
          f"`pl-ekf` scan, {share} % of the 25 ms scan period at 40 Hz.")
    w("")

    speed = sim_speed()
    if speed:
        out.extend(speed["page"])

    finder = test_lines("finder-properties", r"recovered .* synthetic lanes")
    leaves = test_lines("estimate-leaves", r"^seed \d+ (leaves|clean)")
    if finder or leaves:
        w("## Figures printed by tests")
        w("")
    if finder:
        w("The `pl` finder on 400 ray-cast synthetic lanes drawn from a fixed seed (a side")
        w("within 3 cm, the heading within 2\u00b0):")
        w("")
        w("```sh")
        w(commands.get("finder-properties", "?"))
        w("```")
        w("")
        w("```")
        out.extend(finder)
        w("```")
        w("")
    if leaves:
        w("The leaf benchmark ([robust.md](robust.md#the-leaf-benchmark)): a standing robot,")
        w("six scans per geometry, 200 geometries of seed 7001, with leaves across the scan")
        w("plane and clean; a geometry counts when the sixth estimate is within 3 cm on both")
        w("sides and 2\u00b0 on the heading:")
        w("")
        w("```sh")
        w(commands.get("estimate-leaves", "?"))
        w("```")
        w("")
        w("```")
        out.extend(leaves)
        w("```")
        w("")

    page = "\n".join(out).rstrip() + "\n"
    blocks = {
        "main": ["```"] + main_table + ["```"],
        "cost": cost,
    }
    if speed:
        blocks["speed"] = speed["readme"]
    return page, blocks


def refresh_readme(text: str, blocks: dict) -> str:
    def replace(m):
        name = m.group(1)
        if name not in blocks:
            raise DataError(f"README.md has a results block {name!r} that scripts/results.py does not make")
        return f"<!-- results:{name} -->\n" + "\n".join(blocks[name]) + "\n<!-- /results -->"
    return re.sub(r"<!-- results:([a-z-]+) -->\n.*?<!-- /results -->", replace, text, flags=re.S)


def main() -> int:
    check = sys.argv[1:] == ["--check"]
    if sys.argv[1:] and not check:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    try:
        page, blocks = build()
        readme = refresh_readme(README.read_text(encoding="utf-8"), blocks)
    except (DataError, OSError, ValueError, KeyError) as e:
        print(f"results.py: {e}", file=sys.stderr)
        return 2
    if check:
        stale = [p.name for p, t in ((PAGE, page), (README, readme))
                 if not p.exists() or p.read_text(encoding="utf-8") != t]
        if stale:
            print(f"results.py: {', '.join(stale)} not what docs/results-data/ gives", file=sys.stderr)
            return 1
        return 0
    PAGE.write_text(page, encoding="utf-8")
    README.write_text(readme, encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
