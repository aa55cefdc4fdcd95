"""The sweep-ordering nodes' k nearest neighbours: mavplan's bucket grid against scipy's cKDTree.

The visiting-sequence stage asks, once per plan, for the k nearest nodes of every sweep end
(:func:`mavplan.planning.sequence.k_nearest`; the colony's candidate lists and the local
searches' neighbour lists come from it). This script records the nodes and k that
``--planner mavplan`` asks for on the benchmark maps (one seed of each Table 1 map and
Helsinki), then answers the same queries with the grid and with ``scipy.spatial.cKDTree``
(its order made exact the same way: by distance, ties by index), and prints per map the
median time of each, how many rows the two give differently, and the time a fresh process
takes to import ``scipy.spatial``::

    python benchmarks/nearest_neighbours.py            # needs scipy (pip install scipy)
    python benchmarks/nearest_neighbours.py --rounds 9
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
sys.path.insert(0, str(ROOT))

from maps import DENSITIES, TABLE1_SIZES, table1_map  # noqa: E402
from paper_tables import helsinki_problem, synthetic_problem  # noqa: E402

import mavplan.planning.sequence.costs as costs  # noqa: E402
from mavplan.planners import get_planner  # noqa: E402
from mavplan.planning.sequence import k_nearest  # noqa: E402


def recorded_queries() -> list[tuple[str, np.ndarray, int]]:
    """(map, nodes, k) of each k-nearest query ``--planner mavplan`` makes on the maps."""
    asked: list[tuple[np.ndarray, int]] = []

    def record(points: np.ndarray, k: int) -> np.ndarray:
        asked.append((points.copy(), k))
        return k_nearest(points, k)

    costs.k_nearest = record  # a benchmark's probe: which queries the planner makes
    out = []
    maps = [(f"{w:.0f}x{h:.0f} {d}", lambda w=w, h=h, m=m, d=d: synthetic_problem(
        *table1_map(w, h, m, d, 0), 0)) for w, h, m in TABLE1_SIZES for d in DENSITIES]  # fmt: skip
    maps.append(("Helsinki", helsinki_problem))
    for name, make in maps:
        asked.clear()
        get_planner("mavplan").plan(make())
        out += [(name, points, k) for points, k in asked]
        print(f"  recorded {name}", file=sys.stderr, flush=True)
    costs.k_nearest = k_nearest
    return out


def kdtree_nearest(points: np.ndarray, k: int) -> np.ndarray:
    """The k nearest by cKDTree, ordered by (distance, index) like :func:`k_nearest`: one more
    neighbour is asked and the distances are recomputed as the grid computes them, so that a
    tie at the k-th place is seen; such rows take every point within reach and keep the
    lowest indices."""
    from scipy.spatial import cKDTree

    m = len(points)
    k = min(k, m)
    extra = min(k + 1, m)
    tree = cKDTree(points)
    _, idx = tree.query(points, extra)
    idx = idx.reshape(m, -1)
    d2 = ((points[idx] - points[:, None, :]) ** 2).sum(axis=2)
    order = np.lexsort((idx, d2), axis=-1)
    idx = np.take_along_axis(idx, order, axis=1)
    d2 = np.take_along_axis(d2, order, axis=1)
    tied = np.flatnonzero(d2[:, k - 1] >= d2[:, -1] * (1 - 1e-9)) if extra > k else []
    for row in tied:
        near = np.asarray(tree.query_ball_point(points[row], np.sqrt(d2[row, -1]) * (1 + 1e-9)))
        dist = ((points[near] - points[row]) ** 2).sum(axis=1)
        idx[row, :k] = near[np.lexsort((near, dist))][:k]
    return idx[:, :k]


def median_time(fn, points: np.ndarray, k: int, rounds: int) -> tuple[float, np.ndarray]:
    times, result = [], None
    for _ in range(rounds):
        t = time.perf_counter()
        result = fn(points, k)
        times.append(time.perf_counter() - t)
    return statistics.median(times), result


def import_time() -> float:
    """Seconds a fresh interpreter takes to import scipy.spatial (median of 5)."""
    code = "import time; t=time.perf_counter(); import scipy.spatial; print(time.perf_counter()-t)"
    runs = [float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                                 check=True).stdout) for _ in range(5)]  # fmt: skip
    return statistics.median(runs)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    queries = recorded_queries()
    kdtree_nearest(np.random.default_rng(0).random((50, 2)), 5)  # scipy imported before timing
    print(f"{'map':20s} {'nodes':>6s} {'k':>3s} {'grid s':>8s} {'cKDTree s':>9s} "
          f"{'kd/grid':>7s} {'rows differing':>14s}")  # fmt: skip
    sums = [0.0, 0.0]
    for name, points, k in queries:
        tg, grid = median_time(k_nearest, points, k, args.rounds)
        tk, tree = median_time(kdtree_nearest, points, k, args.rounds)
        sums[0] += tg
        sums[1] += tk
        differ = int((grid != tree).any(axis=1).sum())
        print(f"{name:20s} {len(points):6d} {k:3d} {tg:8.4f} {tk:9.4f} {tk / tg:7.2f} "
              f"{differ:14d}")  # fmt: skip
    print(f"{'all':20s} {'':6s} {'':3s} {sums[0]:8.4f} {sums[1]:9.4f} {sums[1] / sums[0]:7.2f}")
    print(f"import scipy.spatial in a fresh process: {import_time():.3f} s")


if __name__ == "__main__":
    main()
