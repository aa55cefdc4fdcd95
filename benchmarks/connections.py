"""Micro-benchmark: sweep connections (paper §3.6) and clearance checks on a synthetic city.

A 2000 m × 2000 m AOI with randomly placed, rotated buildings (10–140 m tall, survey altitude
60 m, D_safe 10 m, H_max 150 m). Times the one-off context, connections between random pairs of
free points at sweep-connection distances, and the clearance check of 500-point paths.

    .venv/bin/python benchmarks/connections.py [--buildings 200] [--pairs 300] [--seed 1]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from collections import defaultdict

import numpy as np
from shapely import affinity
from shapely.geometry import Point, box

from mavplan.camera import footprint_imaging
from mavplan.errors import PlanningError
from mavplan.model import Vehicle
from mavplan.planning.clearance import obstacle_set, path_violations, problem_obstacles
from mavplan.planning.free_space import extract_free_space
from mavplan.planning.problem import LocalObstacle, Problem
from mavplan.planning.waypoint_graph import free_space, graph_context, plan_connection

SIDE = 2000.0
ALTITUDE = 60.0


def city(n: int, rng: np.random.Generator) -> list[LocalObstacle]:
    out = []
    for i in range(n):
        x, y = rng.uniform(50, SIDE - 50, 2)
        w, h = rng.uniform(15, 80, 2)
        shape = affinity.rotate(box(x, y, x + w, y + h), rng.uniform(0, 180), origin="centroid")
        out.append(LocalObstacle(shape, float(rng.uniform(10, 140)), f"b{i}"))
    return out


def timed(fn, *args):
    t0 = time.perf_counter()
    result = fn(*args)
    return result, time.perf_counter() - t0


def row(label: str, times: list[float], extra: str = "") -> str:
    if not times:
        return f"{label:<34} {'0':>6}"
    ms = [t * 1e3 for t in times]
    return (
        f"{label:<34} {len(ms):>6} {statistics.mean(ms):>9.2f} {statistics.median(ms):>9.2f} "
        f"{max(ms):>9.2f}  {extra}"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--buildings", type=int, default=200)
    ap.add_argument("--pairs", type=int, default=300)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)

    area = box(0, 0, SIDE, SIDE)
    img = footprint_imaging(40, 30, ALTITUDE, 20, 70)
    vehicle = Vehicle()
    problem = Problem(area, tuple(city(args.buildings, rng)), (0.0, 0.0), img, vehicle)

    model, t_model = timed(extract_free_space, problem)
    space, t_space = timed(free_space, model.flight)
    rule, t_rule = timed(obstacle_set, problem_obstacles(problem), vehicle.d_safe)
    ctx, t_ctx = timed(graph_context, problem, space, rule, model)

    print(
        f"{args.buildings} buildings ({len(problem.blocking_obstacles())} above "
        f"{ALTITUDE:g} m − D_safe), {len(ctx.clusters)} clusters, "
        f"{len(space.vertices)} reflex vertices"
    )
    print(
        f"setup: free space {t_model * 1e3:.0f} ms, FreeSpace {t_space * 1e3:.0f} ms, "
        f"ObstacleSet {t_rule * 1e3:.1f} ms, graph_context {t_ctx * 1e3:.1f} ms"
    )

    region = model.flight
    pairs = []
    while len(pairs) < args.pairs:
        a = rng.uniform(0, SIDE, 2)
        step = rng.uniform(30, 400)
        heading = rng.uniform(0, 2 * math.pi)
        b = a + step * np.array([math.cos(heading), math.sin(heading)])
        if region.covers(Point(a)) and region.covers(Point(b)):
            pairs.append(((*map(float, a), ALTITUDE), (*map(float, b), ALTITUDE)))

    by_option: dict[str, list[float]] = defaultdict(list)
    climbs = []
    failed = 0
    all_times = []
    for a, b in pairs:
        try:
            found, dt = timed(plan_connection, ctx, a, b)
        except PlanningError:
            failed += 1
            continue
        by_option[found.option].append(dt)
        all_times.append(dt)
        if found.option == "top":
            climbs.append(found.climb)
        assert not path_violations(rule, found.points), (a, b, found)

    print()
    print(f"{'':<34} {'n':>6} {'mean ms':>9} {'median':>9} {'max':>9}")
    print(row("connection (all)", all_times, f"{failed} impossible"))
    for option in ("straight", "left", "right", "top", "visibility"):
        extra = f"mean climb {statistics.mean(climbs):.1f} m" if option == "top" and climbs else ""
        print(row(f"  {option}", by_option.get(option, []), extra))

    # Clearance checks: 500-point paths (random walk, 60 m steps, z 20–130 m).
    def walk() -> np.ndarray:
        xy = np.cumsum(rng.normal(0, 60, (500, 2)), axis=0) + SIDE / 2
        return np.column_stack([np.clip(xy, 0, SIDE), rng.uniform(20, 130, 500)])

    def across() -> np.ndarray:  # worst case: 500 segments each crossing much of the city
        return np.column_stack([rng.uniform(0, SIDE, (500, 2)), rng.uniform(20, 130, 500)])

    dense = obstacle_set(city(2000, rng), vehicle.d_safe)
    for label, obstacles, make in (
        (f"path check, {args.buildings} bldg, walk", rule, walk),
        ("path check, 2000 bldg, walk", dense, walk),
        ("path check, 2000 bldg, random jumps", dense, across),
    ):
        times, hits = [], 0
        for _ in range(20):
            found, dt = timed(path_violations, obstacles, make())
            times.append(dt)
            hits += len(found)
        print(row(label, times, f"{hits / 20:.0f} violations/path"))


if __name__ == "__main__":
    main()
