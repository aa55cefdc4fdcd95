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

from shapely.geometry import Polygon

from ..errors import PlanningError
from ..model import Plan
from ..planning.direction import heading_deg, minimum_width_direction
from ..planning.free_space import extract_free_space, require_survey
from ..planning.path_search import assemble_plan, build_path, edge_reach, stage_clock
from ..planning.problem import Problem
from ..planning.sequence import serpentine
from ..planning.sweep_fitting import fit_band_sweeps
from ..planning.waypoint_graph import free_space

XY = tuple[float, float]


class GridPlanner:
    """Single-direction grid with serpentine order (the QGC-style baseline)."""

    name = "grid"

    def plan(self, problem: Problem) -> Plan:
        return plan_grid(problem)


def plan_grid(problem: Problem) -> Plan:
    timings, lap = stage_clock()
    fs = extract_free_space(problem)
    require_survey(fs)
    lap("free_space")

    angle = minimum_width_direction(Polygon(problem.area.exterior))
    lap("direction")

    img = problem.imaging
    bands = fit_band_sweeps(fs.free_target, fs.flight, angle, img.spacing, edge_reach(problem))
    if not any(bands):
        raise PlanningError("no sweep fits in the free space; lower the altitude or --dsafe")
    lap("sweep_fitting")

    ordered = serpentine(bands)
    lap("ordering")

    legs = build_path(problem, ordered, free_space(fs.flight))
    lap("path_search")

    return assemble_plan(
        problem, legs, fs, planner="grid", direction_deg=heading_deg(angle), timings=timings
    )
