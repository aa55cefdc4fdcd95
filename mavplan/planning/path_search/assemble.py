"""The plan every planner returns (§3.7's output): legs assembled with the problem's figures,
checked against the clearance rule as flown; the per-stage clock and the sweep ends' reach."""

from __future__ import annotations

import time
from collections.abc import Callable

from ...model import Leg, Plan
from ..clearance import (
    ObstacleSet,
    check_planned_clear,
    obstacle_set,
    problem_obstacles,
)
from ..flown import flown_profile, slopes
from ..free_space import MULTIROTOR_END_MARGIN_M, FreeSpaceModel
from ..problem import Problem


def stage_clock() -> tuple[dict[str, float], Callable[[str], None]]:
    """Per-stage wall-clock times for :attr:`Plan.timings`: ``timings, lap = stage_clock()``, then
    ``lap(name)`` after each stage records the time since the previous lap (or the call)."""
    timings: dict[str, float] = {}
    clock = [time.perf_counter()]

    def lap(stage: str) -> None:
        now = time.perf_counter()
        timings[stage] = now - clock[0]
        clock[0] = now

    return timings, lap


def edge_reach(problem: Problem) -> float:
    """How far beyond a sweep's end line its end photo images the ground, for sure.

    Photos are taken on both end lines (DO_SET_CAM_TRIGG_DIST param3 = 1 at start and at stop),
    each imaging half a footprint length ahead. A multirotor's stop photo may come
    MULTIROTOR_END_MARGIN_M early; a fixed-wing keeps the camera on through its overshoot.
    """
    half = problem.imaging.footprint_along / 2
    if problem.vehicle.is_fixed_wing:
        return half
    return max(0.0, half - MULTIROTOR_END_MARGIN_M)


def clearance_obstacles(problem: Problem) -> ObstacleSet:
    """Every obstacle of ``problem`` prepared for the clearance rule the planner keeps: D_safe
    plus the tracking margin horizontally (:attr:`~mavplan.model.Vehicle.clearance`), D_safe
    above roofs."""
    vehicle = problem.vehicle
    return obstacle_set(problem_obstacles(problem), vehicle.clearance, vertical=vehicle.d_safe)


def assemble_plan(
    problem: Problem,
    legs: tuple[Leg, ...],
    model: FreeSpaceModel,
    *,
    planner: str,
    direction_deg: float,
    timings: dict[str, float],
) -> Plan:
    """The :class:`~mavplan.model.Plan` every planner returns: its legs plus the problem's
    imaging figures, from p back to p, with the flight boundary and keep-out footprints of the
    free-space ``model`` it planned in (the geofence is built from them).

    Every plan is checked against the clearance rule here, whichever planner made it, as the
    vehicle flies it (climbs and descents at its rates, :mod:`.flown`): the stages keep the rule
    by construction (survey-altitude legs stay in the flight space, which excludes every D_safe
    zone the rule protects; climbs are checked as they are planned), and this one vectorised
    pass over the whole path makes sure no mission that breaks it is ever written or uploaded.
    """
    _verify_clearance(problem, legs)
    img = problem.imaging
    return Plan(
        legs=legs,
        start=problem.start,
        end=problem.start,
        altitude=problem.altitude,
        spacing=img.spacing,
        trigger_distance=img.trigger_distance,
        footprint=(img.footprint_across, img.footprint_along),
        planner=planner,
        direction_deg=direction_deg,
        boundary=model.boundary,
        keep_out=model.keep_out,
        timings=timings,
    )


def _verify_clearance(problem: Problem, legs: tuple[Leg, ...]) -> None:
    """Raise :class:`PlanningError` if the path through ``legs``, as flown
    (:func:`.flown.flown_profile`), breaks the clearance rule with the tracking margin
    (:func:`clearance_obstacles`)."""
    obstacles = problem_obstacles(problem)
    points = [problem.start, *(p for leg in legs for p in leg.points)]
    if not obstacles or len(points) < 2:
        return
    vehicle = problem.vehicle
    flown = flown_profile(points, *slopes(vehicle), in_place=not vehicle.is_fixed_wing)
    rule = obstacle_set(obstacles, vehicle.clearance, vertical=vehicle.d_safe)
    check_planned_clear(rule, obstacles, flown, "the planned path")
