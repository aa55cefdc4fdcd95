"""The first planner ("grid"): QGC-style parallel sweeps, done right for concave areas.

Sweeps run in the AOI's minimum-width direction at the camera's spacing. Unlike QGC (which joins
the two farthest intersections of each line, so transects cross concavities), every line is split
where it leaves the area, and each piece is sized from the *band* it is responsible for (the strip
of one spacing width centred on the line), so that slanted or notched edges between two lines are
still imaged. Photos are taken on both end lines of every sweep, so a sweep stops short of the
edge by what its end photo images. Sweeps are flown in serpentine order; connections between them
go around holes and no-fly zones.
"""

from __future__ import annotations

import time

from shapely.geometry import Polygon

from ..errors import PlanningError
from ..model import Plan
from ..planning.connect import free_space
from ..planning.direction import heading_deg, minimum_width_direction
from ..planning.free_space import extract_free_space
from ..planning.path_search import assemble_plan, build_path, edge_reach
from ..planning.problem import Problem
from ..planning.sequence import serpentine
from ..planning.sweep_fitting import fit_band_sweeps

XY = tuple[float, float]


class GridPlanner:
    """Single-direction grid with serpentine order (the QGC-style baseline)."""

    name = "grid"

    def plan(self, problem: Problem) -> Plan:
        return plan_grid(problem)


def plan_grid(problem: Problem) -> Plan:
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    fs = extract_free_space(problem)
    target, free = fs.free_target, fs.flight
    if target.is_empty or target.area < 1.0:
        raise PlanningError(
            "nothing left to survey: obstacles and no-fly zones cover the whole AOI"
        )
    timings["free_space"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    angle = minimum_width_direction(Polygon(problem.area.exterior))
    timings["direction"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    img = problem.imaging
    bands = fit_band_sweeps(target, free, angle, img.spacing, edge_reach(problem))
    timings["sweep_fitting"] = time.perf_counter() - t0
    if not any(bands):
        raise PlanningError("no sweep fits in the free space; lower the altitude or --dsafe")

    t0 = time.perf_counter()
    ordered = serpentine(bands)
    timings["ordering"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    space = free_space(free)
    legs = build_path(problem, ordered, space)
    timings["path_search"] = time.perf_counter() - t0

    return assemble_plan(
        problem,
        legs,
        planner="grid",
        direction_deg=heading_deg(angle),
        boundary=fs.boundary,
        keep_out=fs.keep_out,
        timings=timings,
    )
