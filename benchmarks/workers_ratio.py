"""Planning time with a second forked planning process (``MAVPLAN_WORKERS=2``) against one
(``MAVPLAN_WORKERS=1``), on the Table 1 maps and Helsinki, in one process, alternating.

Each map is planned ``--rounds`` times per setting, the setting that goes first alternating
from round to round and map to map, so a host slowing down or speeding up during the run
weighs on both alike. Prints one Markdown row per map: the median seconds of each setting,
their ratio one / two (> 1: the second process pays), and whether both plans are the same
(route length, sweeps, photos)::

    nice -n 10 python benchmarks/workers_ratio.py                       # all Table 1 maps, seed 0
    nice -n 10 python benchmarks/workers_ratio.py --density high --rounds 5
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent))

import numpy as np  # noqa: E402
from maps import DENSITIES, TABLE1_SIZES, table1_map  # noqa: E402
from paper_tables import helsinki_problem, synthetic_problem  # noqa: E402

from mavplan.metrics import photo_positions, polyline  # noqa: E402
from mavplan.planners import get_planner  # noqa: E402
from mavplan.planning.problem import Problem  # noqa: E402
from mavplan.planning.workers import WORKERS_ENV  # noqa: E402


def outcome(problem: Problem, planner: str) -> tuple[float, tuple[float, int, int]]:
    """Seconds to plan ``problem`` and the plan's (route length m, sweeps, photos)."""
    t0 = time.perf_counter()
    plan = get_planner(planner).plan(problem)
    elapsed = time.perf_counter() - t0
    steps = np.diff(polyline(plan), axis=0)
    length = float(np.sqrt((steps**2).sum(axis=1)).sum())
    photos = len(photo_positions(plan.sweeps, plan.trigger_distance))
    return elapsed, (round(length, 3), len(plan.sweeps), photos)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--density", choices=sorted(DENSITIES), action="append")
    ap.add_argument("--rounds", type=int, default=3, help="plans per map and setting")
    ap.add_argument("--planner", default="mavplan")
    ap.add_argument("--no-helsinki", action="store_true")
    args = ap.parse_args()
    densities = args.density or list(DENSITIES)
    maps = [(f"{w:.0f}x{h:.0f}x{m:.0f} {d}", synthetic_problem(*table1_map(w, h, m, d, 0), 0))
            for w, h, m in TABLE1_SIZES for d in densities]  # fmt: skip
    if not args.no_helsinki:
        maps.append(("Helsinki centre", helsinki_problem()))
    print(f"planner {args.planner}, {args.rounds} rounds, {os.cpu_count()} cores")
    print("| map | two processes s | one process s | ratio one / two | same plan |")
    print("|---|---|---|---|---|")
    ratios = []
    for k, (name, problem) in enumerate(maps):
        times: dict[str, list[float]] = {"2": [], "1": []}
        plans: dict[str, set] = {"2": set(), "1": set()}
        for r in range(args.rounds):
            for setting in ("2", "1") if (r + k) % 2 == 0 else ("1", "2"):
                os.environ[WORKERS_ENV] = setting
                elapsed, result = outcome(problem, args.planner)
                times[setting].append(elapsed)
                plans[setting].add(result)
        two, one = statistics.median(times["2"]), statistics.median(times["1"])
        ratios.append(one / two)
        same = "yes" if plans["1"] == plans["2"] and len(plans["1"]) == 1 else "NO"
        print(f"| {name} | {two:.2f} | {one:.2f} | {one / two:.2f} | {same} |", flush=True)
    print(f"\nratio one / two: median {statistics.median(ratios):.2f}, "
          f"min {min(ratios):.2f}, max {max(ratios):.2f}")  # fmt: skip


if __name__ == "__main__":
    main()
