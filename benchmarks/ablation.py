"""Which of mavplan's departures from the paper pay off: one change at a time, same maps.

    python benchmarks/ablation.py [--seeds 2]

1500 m × 1500 m AOI, 60 rotated box buildings above flight level (as route_quality.py), 20 m
sweeps. Each row switches one stage of the default planner back to the paper's variant (or, for
the ordering costs, tries the obstacle-aware estimate that measured worse than the paper's
Euclidean costs and is therefore off by default).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

import shapely

sys.path.insert(0, str(Path(__file__).resolve().parent))

from maps import random_city  # noqa: E402

from mavplan.camera import footprint_imaging  # noqa: E402
from mavplan.metrics import plan_metrics  # noqa: E402
from mavplan.model import Vehicle  # noqa: E402
from mavplan.planning.footprint_sweep import DEFAULT, PAPER, FootprintSweepPlanner  # noqa: E402
from mavplan.planning.free_space import extract_free_space  # noqa: E402
from mavplan.planning.problem import Problem  # noqa: E402
from mavplan.planning.sequence import DefaultOrderer  # noqa: E402

VARIANTS = {
    "mavplan (default)": DEFAULT,
    "box obstacles (§3.1 paper)": replace(DEFAULT, obstacle_model="box"),
    "span direction (§3.3 paper)": replace(DEFAULT, direction="span", per_region=False),
    "no coverage completion": replace(DEFAULT, complete_coverage=False),
    "zone-crossing ordering costs": replace(DEFAULT, obstacle_aware_order=True),
    "no 2-opt/or-opt polish": replace(DEFAULT, sequence=DefaultOrderer(polish=None)),
    "paper (all of the above)": PAPER,
}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=2)
    args = ap.parse_args()
    img = footprint_imaging(20.0, 30.0, 60.0, 0.0, 0.0)
    rows = [("variant", "length/LB", "coverage", "sweeps", "turns", "time s")]
    problems = []
    for seed in range(args.seeds):
        area, buildings = random_city(1500, 1500, 60, side=(20, 80), heights=(100, 300), seed=seed)
        lb = (area.area - shapely.union_all([b.footprint for b in buildings]).area) / img.spacing
        p = Problem(area, buildings, (-20.0, -20.0), img, Vehicle(), seed)
        problems.append((p, lb, extract_free_space(p).reachable))
    for name, config in VARIANTS.items():
        out = []
        for p, lb, target in problems:
            t0 = time.perf_counter()
            plan = FootprintSweepPlanner(config).plan(p)
            elapsed = time.perf_counter() - t0
            m = plan_metrics(plan, speed=5.0, target=target, resolution=2.0)
            out.append((m.path_length_m / lb, m.free_space_coverage, m.sweeps, m.turns, elapsed))
        rows.append((
            name,
            f"{statistics.median(o[0] for o in out):.3f}",
            f"{min(o[1] for o in out):.4f}",
            statistics.median(o[2] for o in out),
            statistics.median(o[3] for o in out),
            f"{statistics.median(o[4] for o in out):.2f}",
        ))  # fmt: skip
    widths = [max(len(str(r[i])) for r in rows) for i in range(len(rows[0]))]
    print(f"1500 x 1500 m, 60 buildings, 20 m sweeps, {args.seeds} seeds (median; coverage: worst)")
    for r in rows:
        print("  ".join(str(c).rjust(w) for c, w in zip(r, widths)))


if __name__ == "__main__":
    main()
