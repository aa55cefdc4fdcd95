"""Issue 16's acceptance per plan: ground coverage against attainable − 0.002, metres flown
inside D_safe zones, waypoint-spacing steps, and the route length against another revision's.

    python benchmarks/ground_bar.py [--quick] [--against main] [--maps NAME ...]
                                    [--seeds N] [--first-seed S]

Plans ``mavplan`` on the maps of ``ground_coverage.py`` (both settings; ``--quick`` its quick
set; ``--seeds`` per synthetic map, default 2, 1 with ``--quick``; ``--first-seed`` skips the
seeds below it and the real maps, e.g. ``--seeds 6 --first-seed 2`` for seeds 2-5) with this
tree's package and, with ``--against REV``, with REV's (``git archive`` of its ``mavplan`` into
a temporary directory, planned in a subprocess with that directory first on ``sys.path``; the
maps are this tree's ``benchmarks/`` either way). Per plan: ground coverage / attainable of
each, the route ratio, metres inside D_safe zones (``clearance.path_violations``) and steps
shorter than the vehicle's waypoint spacing; then how many plans are below the bar and the
median and largest route ratio.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
BAR = 0.002


def rows(quick: bool, maps: list[str] | None, seeds: int, first: int) -> None:
    """Plan every map with the importable ``mavplan``; one JSON line per plan on stdout."""
    import numpy as np

    sys.path.insert(0, str(HERE))
    import ground_coverage as gc

    from mavplan.metrics import plan_metrics, polyline
    from mavplan.planners import get_planner
    from mavplan.planning.clearance import obstacle_set, path_violations
    from mavplan.planning.free_space import extract_free_space

    for case in gc.cases(seeds, quick):
        if maps and not any(m in case.name for m in maps):
            continue
        for setting in gc.SETTINGS:
            for k, problem in enumerate(case.build(setting)):
                if k < first:  # k is the seed on the seeded maps, which are built per seed
                    continue
                plan = get_planner("mavplan").plan(problem)
                v = problem.vehicle
                m = plan_metrics(plan, speed=v.cruise_speed, space=extract_free_space(problem),
                                 d_safe=v.d_safe)  # fmt: skip
                pts = polyline(plan)
                inside = path_violations(obstacle_set(problem.obstacles, v.d_safe), pts)
                step = np.hypot(*np.diff(pts[:, :2], axis=0).T)
                short = int(((step > 1e-3) & (step < v.waypoint_spacing - 1e-3)).sum())
                print(json.dumps({"map": case.name, "setting": setting, "run": k,
                                  "ground": m.ground.ground_coverage,
                                  "attainable": m.ground.attainable, "length": m.path_length_m,
                                  "inside_m": sum(x.length_m for x in inside), "short": short}),
                      flush=True)  # fmt: skip


def planned(package_dir: Path | None, args: list[str]) -> list[dict]:
    """The rows of this tree's package (None) or of the one in ``package_dir``."""
    env = dict(os.environ)
    if package_dir is not None:
        env["PYTHONPATH"] = os.pathsep.join([str(package_dir), env.get("PYTHONPATH", "")])
    out = subprocess.run([sys.executable, __file__, "--rows", *args], env=env, check=True,
                         capture_output=True, text=True).stdout  # fmt: skip
    return [json.loads(line) for line in out.splitlines() if line.startswith("{")]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--against", help="a revision to compare the route length with")
    ap.add_argument("--maps", nargs="+", help="only maps whose name contains one of these")
    ap.add_argument("--seeds", type=int, help="seeds per synthetic map (default 2; --quick 1)")
    ap.add_argument("--first-seed", type=int, default=0, help="plan only from this seed on")
    ap.add_argument("--rows", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args()
    seeds = a.seeds or (1 if a.quick else 2)
    passed = (["--quick"] if a.quick else []) + (["--maps", *a.maps] if a.maps else [])
    passed += ["--seeds", str(seeds), "--first-seed", str(a.first_seed)]
    if a.rows:
        return rows(a.quick, a.maps, seeds, a.first_seed)
    new = planned(None, passed)
    old: dict = {}
    if a.against:
        with tempfile.TemporaryDirectory() as tmp:
            data = subprocess.run(["git", "-C", str(ROOT), "archive", a.against, "mavplan"],
                                  capture_output=True, check=True).stdout  # fmt: skip
            tarfile.open(fileobj=io.BytesIO(data)).extractall(tmp, filter="data")
            old = {(r["map"], r["setting"], r["run"]): r for r in planned(Path(tmp), passed)}
    ratios, below = [], 0
    for r in new:
        o = old.get((r["map"], r["setting"], r["run"]))
        short = r["ground"] < r["attainable"] - BAR
        below += short
        ratio = r["length"] / o["length"] if o else float("nan")
        ratios += [ratio] if o else []
        before = f"{o['ground']:.4f} / {o['attainable']:.4f}" if o else "—"
        steps = f"{o['short']} → {r['short']}" if o else f"{r['short']}"
        print(f"{r['map'][:42]:42s} {r['setting']:7s} {r['run']:2d}  {before:>17s} → "
              f"{r['ground']:.4f} / {r['attainable']:.4f}  route {ratio:.3f}  inside "
              f"{r['inside_m']:.1f} m  short steps {steps}{'  BELOW' if short else ''}")
    old_steps = f"{sum(o['short'] for o in old.values())} → " if old else ""
    print(f"\n{len(new)} plans; below attainable − {BAR}: {below}; inside D_safe zones "
          f"{sum(r['inside_m'] for r in new):.1f} m; short steps {old_steps}"
          f"{sum(r['short'] for r in new)}"
          + (f"; route / {a.against}: median {statistics.median(ratios):.3f}, "
             f"max {max(ratios):.3f}" if ratios else ""))  # fmt: skip


if __name__ == "__main__":
    main()
