"""Two revisions of mavplan planning the same maps in one process, alternating: their time ratio.

A shared virtual machine's speed moves by 2× within an hour, so a time measured at one moment
says little against one measured at another. This script takes both revisions' ``mavplan``
packages (``git archive`` of each, imported as two packages side by side), builds the maps once
and plans each map with both, alternating which goes first, and prints the per-stage medians and
the ratio new / old of every map and planner, then a summary (total, and the sequence stage:
``sequence``, or the baselines' ``ordering``)::

    python benchmarks/compare_revisions.py e3dcc84 HEAD                # the densest 2 km maps
    python benchmarks/compare_revisions.py HEAD~3 HEAD --map 1000:1200:300:medium --seeds 3
    python benchmarks/compare_revisions.py main HEAD --map 500:600:300:low irregular helsinki \\
        --planner mavplan paper bcd grid --seeds 2

A map is a Table 1 map of ``benchmarks/maps.py`` (``width:height:max height:density``), a
Table 3 shape (``square``, ``rectangle``, ``convex``, ``non-convex``, ``irregular``) or
``helsinki`` (the real map of ``paper_tables.py``, one seed); the problem (camera, vehicle, home)
is that of ``paper_tables.py``, from the working tree.
"""

from __future__ import annotations

import argparse
import importlib
import re
import shutil
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from collections.abc import Iterator
from io import BytesIO
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
sys.path.insert(0, str(ROOT))

from maps import DENSITIES, SHAPES, shape_map, table1_map  # noqa: E402
from paper_tables import PLANNERS, helsinki_problem, synthetic_problem  # noqa: E402


def export_package(revision: str, name: str, into: Path) -> None:
    """The ``mavplan`` package of ``revision`` as package ``name`` under ``into``."""
    data = subprocess.run(
        ["git", "-C", str(ROOT), "archive", revision, "mavplan"],
        capture_output=True, check=True,
    ).stdout  # fmt: skip
    with tarfile.open(fileobj=BytesIO(data)) as tar:
        tar.extractall(into, filter="data")
    shutil.move(into / "mavplan", into / name)
    for path in (into / name).rglob("*.py"):
        text = path.read_text()
        renamed = re.sub(r"\bmavplan(?=\.|\s+import)", name, text)
        if renamed != text:
            path.write_text(renamed)


def problems(spec: str, seeds: int) -> Iterator[tuple[int, object]]:
    """(seed, problem) of the map ``spec`` (see the module docstring)."""
    if spec == "helsinki":
        yield 0, helsinki_problem()
        return
    for seed in range(seeds):
        if spec in SHAPES:
            yield seed, synthetic_problem(*shape_map(spec, seed), seed)
            continue
        w, h, hmax, density = spec.split(":")
        area = table1_map(float(w), float(h), float(hmax), density, seed)
        yield seed, synthetic_problem(*area, seed)


def valid_map(spec: str) -> bool:
    """Whether ``spec`` names a map :func:`problems` can build."""
    if spec == "helsinki" or spec in SHAPES:
        return True
    parts = spec.split(":")
    try:
        return len(parts) == 4 and all(float(v) > 0 for v in parts[:3]) and parts[3] in DENSITIES
    except ValueError:
        return False


def timed(planners: dict, planner: str, spec: str, seeds: int, rounds: int) -> dict:
    """Per revision tag and stage, the times of ``rounds`` plans of each seed of ``spec``."""
    times: dict[str, dict[str, list[float]]] = {"old": {}, "new": {}}
    for seed, problem in problems(spec, seeds):
        for r in range(rounds):
            for tag in ("old", "new") if (r + seed) % 2 == 0 else ("new", "old"):
                t = time.perf_counter()
                plan = planners[tag].get_planner(planner).plan(problem)
                elapsed = time.perf_counter() - t
                for stage, value in {**plan.timings, "total": elapsed}.items():
                    times[tag].setdefault(stage, []).append(value)
        print(f"  {planner} on {spec}: seed {seed} done", file=sys.stderr, flush=True)
    return times


def median_ratio(times: dict, stage: str) -> tuple[float, float, float]:
    """Old and new median of ``stage`` and their ratio new / old (nan where missing)."""
    old = statistics.median(times["old"].get(stage, [float("nan")]))
    new = statistics.median(times["new"].get(stage, [float("nan")]))
    return old, new, new / old if old else float("nan")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old", help="git revision to compare against (e.g. a commit or HEAD~1)")
    ap.add_argument("new", help="git revision measured (e.g. HEAD)")
    ap.add_argument("--map", nargs="+", default=["2000:2000:400:high"],
                    help="width:height:max height:density, a shape, or helsinki")  # fmt: skip
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--rounds", type=int, default=2, help="plans per map and revision")
    ap.add_argument("--planner", nargs="+", default=["mavplan"], choices=PLANNERS)
    args = ap.parse_args()
    for spec in args.map:
        if not valid_map(spec):
            ap.error(f"map {spec!r}: give width:height:max height:density (density "
                     f"{'/'.join(DENSITIES)}), one of {', '.join(SHAPES)} or helsinki")  # fmt: skip
    summary = []
    with tempfile.TemporaryDirectory() as tmp:
        where = Path(tmp)
        export_package(args.old, "mavplan_old", where)
        export_package(args.new, "mavplan_new", where)
        sys.path.insert(0, tmp)
        planners = {
            "old": importlib.import_module("mavplan_old.planners"),
            "new": importlib.import_module("mavplan_new.planners"),
        }
        for spec in args.map:
            for planner in args.planner:
                times = timed(planners, planner, spec, args.seeds, args.rounds)
                print(f"{planner} on {spec}, {args.seeds} seeds x {args.rounds} rounds, "
                      f"medians (s): {args.old} -> {args.new}")  # fmt: skip
                print(f"{'stage':22s} {'old':>8s} {'new':>8s} {'new/old':>8s}")
                for stage in times["new"]:
                    old, new, ratio = median_ratio(times, stage)
                    print(f"{stage:22s} {old:8.3f} {new:8.3f} {ratio:8.3f}")
                order = "sequence" if "sequence" in times["new"] else "ordering"
                summary.append((spec, planner, median_ratio(times, "total"),
                                median_ratio(times, order)))  # fmt: skip
    print(f"\nsummary, medians (s): {args.old} -> {args.new}")
    print(f"{'map':22s} {'planner':8s} {'total old':>9s} {'new':>8s} {'new/old':>8s} "
          f"{'sequence old':>12s} {'new':>8s} {'new/old':>8s}")  # fmt: skip
    for spec, planner, total, seq in summary:
        print(f"{spec:22s} {planner:8s} {total[0]:9.3f} {total[1]:8.3f} {total[2]:8.3f} "
              f"{seq[0]:12.3f} {seq[1]:8.3f} {seq[2]:8.3f}")  # fmt: skip


if __name__ == "__main__":
    main()
