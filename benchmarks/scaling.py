"""How planning time and memory grow: against AOI area and against building count.

    python benchmarks/scaling.py [--seeds 1] [--limit 120] [--planners mavplan bcd] [--no-docs]

Two series (``benchmarks/maps.py``, seeded, 20 × 30 m footprint at 60 m, D_safe 10 m, home 20 m
south-west of the AOI):

* **area**: square AOIs of side 500, 1000, 2000, 3000, 4000, 5000 m at constant (medium, 12 %)
  building-footprint density, boxes of 20–80 m sides, heights 10–300 m (so the building count
  grows with the area: ~12 … ~1200);
* **buildings**: a 2000 × 2000 m AOI with 50, 100, 200, 500, 1000, 2000 boxes of 10–30 m sides
  (smaller than the other maps' so that 2000 fit: 2000 of them cover ~20 % of the AOI, the high
  density), heights 10–300 m.

Every run is a fresh subprocess (``--child``), so that its peak resident memory
(``resource.getrusage(RUSAGE_SELF).ru_maxrss``) is its own: reported are the peak before planning
(interpreter, imports, the map) and the peak at the end; their difference is what planning added.
The time is the wall clock of ``plan()`` (median over ``--seeds``). A run longer than ``--limit``
seconds is killed and the planner's series stops there (reported, not hidden). The growth
exponent k of t ∝ size^k is the least-squares slope of log t against log size over the sizes that
finished (size = AOI area, or building count).

Unless ``--no-docs``, the tables and the log-log plot (``docs/img/scaling.png``) are written into
the generated section of ``docs/benchmarks.md`` between the ``scaling`` markers.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import shlex
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

DOCS = ROOT / "docs" / "benchmarks.md"
IMG = ROOT / "docs" / "img"
BEGIN, END = "<!-- scaling:begin -->", "<!-- scaling:end -->"
AREA_SIDES = (500, 1000, 2000, 3000, 4000, 5000)
BUILDING_COUNTS = (50, 100, 200, 500, 1000, 2000)
COLOURS = {"mavplan": "tab:blue", "bcd": "tab:orange", "grid": "tab:green", "paper": "tab:gray"}


def child(planner: str, series: str, size: int, seed: int) -> None:
    """One run in this process: print a JSON line with the time and the memory peaks."""
    import resource

    from maps import DENSITIES, home_of, urban_map
    from shapely.geometry import box

    from mavplan.camera import footprint_imaging
    from mavplan.model import Vehicle
    from mavplan.planners import get_planner
    from mavplan.planning.problem import Problem

    if series == "area":
        area = box(0.0, 0.0, float(size), float(size))
        buildings = urban_map(area, DENSITIES["medium"], 300.0, seed=seed)
    else:
        area = box(0.0, 0.0, 2000.0, 2000.0)
        buildings = urban_map(area, 1.0, 300.0, seed=seed, side=(10.0, 30.0),
                              max_buildings=size)  # fmt: skip
    img = footprint_imaging(20.0, 30.0, 60.0, 0.0, 0.0)
    problem = Problem(area, buildings, home_of(area), img, Vehicle(d_safe=10.0), seed)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t0 = time.perf_counter()
    plan = get_planner(planner).plan(problem)
    elapsed = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(json.dumps({
        "time": elapsed,
        "rss_before_mb": before / 1024,
        "rss_peak_mb": peak / 1024,
        "buildings": len(buildings),
        "area_km2": area.area / 1e6,
        "sweeps": len(plan.sweeps),
    }))  # fmt: skip


def run_series(planner: str, series: str, sizes, seeds: int, limit: float) -> tuple[list, str]:
    """Runs of one planner over one series; stops at the first size that exceeds ``limit``."""
    rows = []
    note = ""
    for size in sizes:
        runs = []
        for seed in range(seeds):
            cmd = [sys.executable, str(Path(__file__).resolve()), "--child", planner, series,
                   str(size), str(seed)]  # fmt: skip
            try:
                out = subprocess.run(cmd, capture_output=True, text=True, timeout=limit + 30)
            except subprocess.TimeoutExpired:
                note = f"stopped at {size}: a run took > {limit:.0f} s (killed)"
                break
            if out.returncode != 0:
                err = (out.stderr.strip().splitlines() or ["?"])[-1]
                note = f"stopped at {size}: FAILED ({err})"
                break
            r = json.loads(out.stdout.strip().splitlines()[-1])
            runs.append(r)
            print(f"  {planner} {series} {size} seed {seed}: {r['time']:.2f} s, "
                  f"peak {r['rss_peak_mb']:.0f} MB", file=sys.stderr, flush=True)  # fmt: skip
            if r["time"] > limit:
                note = f"stopped after {size}: its run took {r['time']:.0f} s > {limit:.0f} s"
                break
        if runs:
            rows.append({
                "size": size,
                "time": statistics.median(r["time"] for r in runs),
                "rss_before_mb": max(r["rss_before_mb"] for r in runs),
                "rss_peak_mb": max(r["rss_peak_mb"] for r in runs),
                "buildings": statistics.median(r["buildings"] for r in runs),
                "area_km2": runs[0]["area_km2"],
                "sweeps": statistics.median(r["sweeps"] for r in runs),
                "complete": len(runs) == seeds,
            })  # fmt: skip
        if note:
            break
    return rows, note


def exponent(rows: list[dict], key: str) -> float | None:
    pts = [(r[key], r["time"]) for r in rows if r["complete"] and r["time"] > 0]
    if len(pts) < 2:
        return None
    x, y = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
    return float(np.polyfit(x, y, 1)[0])


def md_table(series: str, results: dict[str, tuple[list, str]]) -> str:
    size_head = "AOI side m" if series == "area" else "buildings asked"
    head = ["planner", size_head, "km²", "buildings placed", "sweeps", "time s", "RSS before MB",
            "RSS peak MB", "planning adds MB"]  # fmt: skip
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for planner, (rows, note) in results.items():
        for r in rows:
            lines.append("| " + " | ".join([
                planner, str(r["size"]), f"{r['area_km2']:.2f}", f"{r['buildings']:.0f}",
                f"{r['sweeps']:.0f}", f"{r['time']:.2f}", f"{r['rss_before_mb']:.0f}",
                f"{r['rss_peak_mb']:.0f}", f"{r['rss_peak_mb'] - r['rss_before_mb']:.0f}",
            ]) + " |")  # fmt: skip
        if note:
            lines.append(f"| {planner} | {note} |" + " |" * (len(head) - 2))
    return "\n".join(lines)


def plot(all_results: dict[str, dict[str, tuple[list, str]]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4))
    for ax, (series, results) in zip(axes, all_results.items()):
        key = "area_km2" if series == "area" else "buildings"
        for planner, (rows, _) in results.items():
            if not rows:
                continue
            x = np.array([r[key] for r in rows])
            y = np.array([r["time"] for r in rows])
            k = exponent(rows, key)
            label = planner + (f": t ∝ size^{k:.2f}" if k is not None else "")
            ax.loglog(x, y, "o", color=COLOURS[planner], label=label)
            if k is not None:
                c = np.polyfit(np.log(x), np.log(y), 1)
                xx = np.geomspace(x.min(), x.max(), 50)
                ax.loglog(xx, np.exp(np.polyval(c, np.log(xx))), "-", color=COLOURS[planner],
                          lw=1, alpha=0.7)  # fmt: skip
        ax.set_xlabel("AOI area km² (12 % building density)" if series == "area"
                      else "buildings (2000 × 2000 m AOI, 10–30 m boxes)")  # fmt: skip
        ax.set_ylabel("planning time s")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Planning time, log-log, least-squares growth exponent", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main() -> None:
    if len(sys.argv) > 1 and sys.argv[1] == "--child":
        child(sys.argv[2], sys.argv[3], int(sys.argv[4]), int(sys.argv[5]))
        return
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=1, help="maps per size (median time)")
    ap.add_argument("--limit", type=float, default=120.0, help="seconds a run may take")
    ap.add_argument("--planners", nargs="+", default=["mavplan", "bcd"])
    ap.add_argument("--max-side", type=int, default=max(AREA_SIDES))
    ap.add_argument("--max-buildings", type=int, default=max(BUILDING_COUNTS))
    ap.add_argument("--no-docs", action="store_true")
    args = ap.parse_args()
    sys.path.insert(0, str(ROOT))
    from paper_tables import machine, uptime, write_section

    started = dt.datetime.now(dt.timezone.utc)
    load_before = uptime()
    t0 = time.perf_counter()
    series_sizes = {
        "area": [s for s in AREA_SIDES if s <= args.max_side],
        "buildings": [n for n in BUILDING_COUNTS if n <= args.max_buildings],
    }
    all_results: dict[str, dict[str, tuple[list, str]]] = {}
    for series, sizes in series_sizes.items():
        all_results[series] = {
            p: run_series(p, series, sizes, args.seeds, args.limit) for p in args.planners
        }
    wall = time.perf_counter() - t0
    load_after = uptime()

    text = []
    for series, results in all_results.items():
        key = "area_km2" if series == "area" else "buildings"
        title = ("Planning time against AOI area (square AOIs, 12 % building density)"
                 if series == "area" else
                 "Planning time against building count (2000 × 2000 m AOI)")  # fmt: skip
        exps = []
        for p, (rows, note) in results.items():
            k = exponent(rows, key)
            what = "area" if series == "area" else "buildings"
            kk = "—" if k is None else f"{k:.2f}"
            exps.append(f"{p}: t ∝ {what}^{kk}" + (f" ({note})" if note else ""))
        text += [f"### {title}", "", "Fitted growth exponents: " + "; ".join(exps) + ".", "",
                 md_table(series, results), ""]  # fmt: skip
    for line in text:
        print(line)
    print(f"wall time {wall:.0f} s; load before: {load_before}; after: {load_after}")
    if args.no_docs:
        return
    IMG.mkdir(parents=True, exist_ok=True)
    plot(all_results, IMG / "scaling.png")
    m = machine()
    nice = f"nice -n {os.nice(0)} " if os.nice(0) > 0 else ""
    body = [
        "_Generated by `benchmarks/scaling.py`; do not edit by hand between the markers._",
        "",
        f"* command: `{nice}python benchmarks/scaling.py {shlex.join(sys.argv[1:])}`",
        f"* date: {started:%Y-%m-%d %H:%M} UTC, wall time {wall / 60:.1f} min",
        f"* machine: {m['nproc']} cores ({m['cpu']}), Python {m['python']}, shapely "
        f"{m['shapely']}, numpy {m['numpy']}",
        f"* load (`uptime`) before: `{load_before}`; after: `{load_after}`",
        f"* seeds per size: {args.seeds}; run limit {args.limit:.0f} s",
        "",
        *text,
        "![planning time against size, log-log](img/scaling.png)",
    ]
    write_section(DOCS, BEGIN, END, "\n".join(body))
    print(f"wrote {DOCS.relative_to(ROOT)} and {IMG.relative_to(ROOT)}/scaling.png")


if __name__ == "__main__":
    main()
