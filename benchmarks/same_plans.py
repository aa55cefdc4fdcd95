"""Do two revisions plan the same missions? Route length, sweeps, photos and turns per map.

A refactoring should not change what the planners fly. This script plans the benchmark corpus
(the Table 1 maps, the Table 3 shapes and Helsinki of ``paper_tables.py``, plus Helsinki flown by
a fixed wing) with the ``mavplan`` package of each revision (``git archive``, as
``compare_revisions.py`` does) and prints, per map, seed and planner, the route length, sweeps,
photos and turns of each and whether the flown paths are the same point for point::

    python benchmarks/same_plans.py main HEAD                    # all planners, 2 seeds
    python benchmarks/same_plans.py main HEAD --seeds 5 --planners mavplan paper

Each revision's figures are kept in ``--cache`` (by commit id), so a revision measured once is
not planned again. Times are not compared here (``compare_revisions.py`` does that in one
process, alternating); the figures are those of ``mavplan.metrics`` of each revision.
"""

from __future__ import annotations

import argparse
import hashlib
import importlib
import json
import subprocess
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
sys.path.insert(0, str(ROOT))

from compare_revisions import export_package  # noqa: E402
from maps import DENSITIES, SHAPES, TABLE1_SIZES, shape_map, table1_map  # noqa: E402
from paper_tables import PLANNERS, helsinki_problem, synthetic_problem  # noqa: E402


def corpus(seeds: int):
    """(map name, seed, problem) of the benchmark corpus, built from the working tree."""
    for w, h, hmax in TABLE1_SIZES:
        for density in DENSITIES:
            for seed in range(seeds):
                yield f"{w:.0f}x{h:.0f} {density}", seed, synthetic_problem(
                    *table1_map(w, h, hmax, density, seed), seed
                )
    for shape in SHAPES:
        for seed in range(seeds):
            yield shape, seed, synthetic_problem(*shape_map(shape, seed, 1.0), seed)
    helsinki = helsinki_problem()
    yield "Helsinki", 0, helsinki
    wing = replace(helsinki.vehicle, kind="fixedwing", cruise_speed=18.0, turn_radius=60.0)
    yield "Helsinki fixed-wing", 0, replace(helsinki, vehicle=wing)


def figures(package: str, planners: list[str], seeds: int) -> dict[str, dict]:
    """Per "map/seed/planner": length, sweeps, photos, turns and a digest of the flown path."""
    get_planner = importlib.import_module(f"{package}.planners").get_planner
    metrics = importlib.import_module(f"{package}.metrics")
    out: dict[str, dict] = {}
    for name, seed, problem in corpus(seeds):
        for planner in planners:
            if problem.vehicle.is_fixed_wing and planner != "mavplan":
                continue
            key = f"{name}/{seed}/{planner}"
            try:
                plan = get_planner(planner).plan(problem)
            except Exception as exc:  # noqa: BLE001 - a failing planner is a result
                out[key] = {"error": f"{type(exc).__name__}: {exc}"}
                continue
            points = metrics.polyline(plan)
            out[key] = {
                "length": metrics.path_length(points),
                "sweeps": len(plan.sweeps),
                "photos": len(metrics.photo_positions(plan.sweeps, plan.trigger_distance)),
                "turns": metrics.count_turns(points),
                "path": hashlib.sha1(points.round(3).tobytes()).hexdigest()[:12],
            }
        print(f"  {package}: {name} seed {seed}", file=sys.stderr, flush=True)
    return out


def measured(revision: str, planners: list[str], seeds: int, cache: Path) -> dict[str, dict]:
    """The figures of ``revision``, from the cache or planned now (then cached)."""
    sha = subprocess.run(["git", "-C", str(ROOT), "rev-parse", revision],
                         capture_output=True, text=True, check=True).stdout.strip()  # fmt: skip
    file = cache / f"{sha}.json"
    known = json.loads(file.read_text()) if file.exists() else {}
    wanted = f"seeds={seeds} planners={','.join(sorted(planners))}"
    if known.get("wanted") == wanted:
        return known["figures"]
    with tempfile.TemporaryDirectory() as tmp:
        name = f"mavplan_{sha[:10]}"
        export_package(sha, name, Path(tmp))
        sys.path.insert(0, tmp)
        result = figures(name, planners, seeds)
    cache.mkdir(parents=True, exist_ok=True)
    file.write_text(json.dumps({"wanted": wanted, "figures": result}, indent=1))
    return result


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--planners", nargs="+", default=list(PLANNERS), choices=PLANNERS)
    ap.add_argument("--cache", type=Path, default=Path(tempfile.gettempdir()) / "same_plans")
    args = ap.parse_args()
    old = measured(args.old, args.planners, args.seeds, args.cache)
    new = measured(args.new, args.planners, args.seeds, args.cache)
    print(f"{'map/seed/planner':36s} {'length old':>11s} {'new':>11s} {'new/old':>8s} "
          f"{'sweeps':>11s} {'photos':>11s} {'turns':>9s}  path")  # fmt: skip
    same = 0
    for key in old:
        a, b = old[key], new.get(key, {"error": "missing"})
        if "error" in a or "error" in b:
            print(f"{key:36s} {a.get('error', 'ok')} -> {b.get('error', 'ok')}")
            continue
        equal = a["path"] == b["path"]
        same += equal
        print(
            f"{key:36s} {a['length']:11.1f} {b['length']:11.1f} {b['length'] / a['length']:8.4f} "
            f"{a['sweeps']:>5d}/{b['sweeps']:<5d} {a['photos']:>5d}/{b['photos']:<5d} "
            f"{a['turns']:>4d}/{b['turns']:<4d}  {'same' if equal else 'DIFFERS'}"
        )
    print(f"{same} of {len(old)} plans flown point for point the same")


if __name__ == "__main__":
    main()
