"""Two revisions of mavplan planning the same maps in one process, alternating: their time ratio.

A shared virtual machine's speed moves by 2× within an hour, so a time measured at one moment
says little against one measured at another. This script takes both revisions' ``mavplan``
packages (``git archive`` of each, imported as two packages side by side), builds the maps once
and plans each map with both, alternating which goes first, and prints the per-stage medians and
the ratio new / old::

    python benchmarks/compare_revisions.py e3dcc84 HEAD                # the densest 2 km maps
    python benchmarks/compare_revisions.py HEAD~3 HEAD --map 1000:1200:300:medium --seeds 3

Maps are the Table 1 maps of ``benchmarks/maps.py`` (``width:height:max height:density``); the
problem (camera, vehicle, home) is ``paper_tables.synthetic_problem``, from the working tree.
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
from io import BytesIO
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
sys.path.insert(0, str(ROOT))

from maps import table1_map  # noqa: E402
from paper_tables import synthetic_problem  # noqa: E402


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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old", help="git revision to compare against (e.g. a commit or HEAD~1)")
    ap.add_argument("new", help="git revision measured (e.g. HEAD)")
    ap.add_argument("--map", default="2000:2000:400:high", help="width:height:max height:density")
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--rounds", type=int, default=2, help="plans per map and revision")
    ap.add_argument("--planner", default="mavplan")
    args = ap.parse_args()
    w, h, hmax, density = args.map.split(":")
    with tempfile.TemporaryDirectory() as tmp:
        where = Path(tmp)
        export_package(args.old, "mavplan_old", where)
        export_package(args.new, "mavplan_new", where)
        sys.path.insert(0, tmp)
        planners = {
            "old": importlib.import_module("mavplan_old.planners"),
            "new": importlib.import_module("mavplan_new.planners"),
        }
        times: dict[str, dict[str, list[float]]] = {"old": {}, "new": {}}
        for seed in range(args.seeds):
            problem = synthetic_problem(
                *table1_map(float(w), float(h), float(hmax), density, seed), seed
            )
            for r in range(args.rounds):
                for tag in ("old", "new") if (r + seed) % 2 == 0 else ("new", "old"):
                    t = time.perf_counter()
                    plan = planners[tag].get_planner(args.planner).plan(problem)
                    elapsed = time.perf_counter() - t
                    for stage, value in {**plan.timings, "total": elapsed}.items():
                        times[tag].setdefault(stage, []).append(value)
            print(f"  seed {seed} done", file=sys.stderr, flush=True)
    print(f"{args.planner} on {args.map}, {args.seeds} seeds x {args.rounds} rounds, "
          f"medians (s): {args.old} -> {args.new}")  # fmt: skip
    print(f"{'stage':22s} {'old':>8s} {'new':>8s} {'new/old':>8s}")
    for stage in times["new"]:
        old = statistics.median(times["old"].get(stage, [float("nan")]))
        new = statistics.median(times["new"][stage])
        print(f"{stage:22s} {old:8.3f} {new:8.3f} {new / old if old else float('nan'):8.3f}")


if __name__ == "__main__":
    main()
