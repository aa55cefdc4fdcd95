"""Route quality and planning time against the physical bound, all planners in one process.

    python benchmarks/route_quality.py [--seeds 3]

Map (issue 3): a 1500 m × 1500 m AOI with 60 rotated box buildings, 20–80 m sides, all above the
flight level, a 20 m sweep width (footprint 20 × 30 m, no overlap). The physical bound is
LB = (AOI area − building footprints) / sweep spacing: the sweep length a perfect planner would
fly with no connections at all. Time: a 2000 m × 2000 m AOI with 200 buildings.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import shapely

sys.path.insert(0, str(Path(__file__).resolve().parent))

from maps import random_city  # noqa: E402

from mavplan.camera import footprint_imaging  # noqa: E402
from mavplan.metrics import plan_metrics, polyline  # noqa: E402
from mavplan.model import Vehicle  # noqa: E402
from mavplan.planners import get_planner  # noqa: E402
from mavplan.planning.clearance import obstacle_set, path_violations  # noqa: E402
from mavplan.planning.free_space import extract_free_space  # noqa: E402
from mavplan.planning.problem import Problem  # noqa: E402

PLANNERS = ["mavplan", "paper", "bcd", "grid"]


def run(planner: str, problem: Problem) -> dict:
    t0 = time.perf_counter()
    plan = get_planner(planner).plan(problem)
    elapsed = time.perf_counter() - t0
    fs = extract_free_space(problem)
    m = plan_metrics(plan, speed=problem.vehicle.cruise_speed, target=fs.reachable,
                     resolution=2.0)  # fmt: skip
    bad = path_violations(obstacle_set(problem.obstacles, problem.vehicle.d_safe), polyline(plan))
    return {
        "time": elapsed,
        "length": m.path_length_m,
        "coverage": m.free_space_coverage,
        "sweeps": m.sweeps,
        "turns": m.turns,
        "violation_m": sum(length for _, length in bad),
        "timings": plan.timings,
    }


def table(title: str, rows: list[tuple]) -> None:
    print(f"\n{title}")
    widths = [max(len(str(r[i])) for r in rows) for i in range(len(rows[0]))]
    for r in rows:
        print("  ".join(str(c).rjust(w) for c, w in zip(r, widths)))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=3, help="seeds of the 1500 m map")
    ap.add_argument("--time-seeds", type=int, default=5, help="seeds of the 2000 m timing map")
    args = ap.parse_args()
    img = footprint_imaging(20.0, 30.0, 60.0, 0.0, 0.0)
    vehicle = Vehicle(d_safe=10.0)

    results: dict[str, list[dict]] = {p: [] for p in PLANNERS}
    bounds = []
    for seed in range(args.seeds):
        area, buildings = random_city(1500, 1500, 60, side=(20, 80), heights=(100, 300), seed=seed)
        lb = (area.area - shapely.union_all([b.footprint for b in buildings]).area) / img.spacing
        bounds.append(lb)
        problem = Problem(area, buildings, (-20.0, -20.0), img, vehicle, seed)
        for p in PLANNERS:
            results[p].append(run(p, problem) | {"lb": lb})
    rows = [("planner", "length/LB", "length km", "coverage", "sweeps", "turns", "through m",
             "time s")]  # fmt: skip
    for p in PLANNERS:
        rs = results[p]
        rows.append((
            p,
            f"{statistics.median(r['length'] / r['lb'] for r in rs):.3f}",
            f"{statistics.median(r['length'] for r in rs) / 1000:.1f}",
            f"{min(r['coverage'] for r in rs):.4f}",
            statistics.median(r["sweeps"] for r in rs),
            statistics.median(r["turns"] for r in rs),
            f"{max(r['violation_m'] for r in rs):.1f}",
            f"{statistics.median(r['time'] for r in rs):.2f}",
        ))  # fmt: skip
    table(
        f"1500 x 1500 m, 60 buildings above flight level, 20 m sweeps, {args.seeds} seeds "
        f"(median; coverage = worst; LB = {statistics.median(bounds) / 1000:.1f} km)",
        rows,
    )

    times: dict[str, list[float]] = {p: [] for p in PLANNERS}
    stage_times: dict[str, list[float]] = {}
    for seed in range(args.time_seeds):
        area, buildings = random_city(2000, 2000, 200, side=(20, 80), heights=(20, 300), seed=seed)
        problem = Problem(area, buildings, (-20.0, -20.0), img, vehicle, seed)
        for p in PLANNERS:
            t0 = time.perf_counter()
            plan = get_planner(p).plan(problem)
            times[p].append(time.perf_counter() - t0)
            if p == "mavplan":
                for k, v in plan.timings.items():
                    stage_times.setdefault(k, []).append(v)
    rows = [("planner", "median s", "max s")]
    rows += [(p, f"{statistics.median(t):.3f}", f"{max(t):.3f}") for p, t in times.items()]
    table(f"2000 x 2000 m, 200 buildings, 20 m sweeps, {args.time_seeds} seeds: planning time",
          rows)  # fmt: skip
    rows = [("mavplan stage", "median s")]
    rows += [(k, f"{statistics.median(v):.3f}") for k, v in stage_times.items()]
    table("time per stage (2000 x 2000 m)", rows)


if __name__ == "__main__":
    main()
