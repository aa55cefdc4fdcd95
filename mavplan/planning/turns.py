"""Fixed-wing connections as flown: which of them the aircraft's turns take into a D_safe zone.

A connection is planned as a polyline in the flight space (:mod:`.waypoint_graph`),
hugging the D_safe zones' corners; a fixed wing flies it on arcs of its turn radius, started at
the turn-anticipation distance (:func:`.flown.flown_track`), and cuts inside a corner or swings
wide of a tight bend. :func:`unflyable` names the connections whose flown track (the turns into
and out of them included) breaks the clearance rule; :func:`flown_breaches` measures it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..model import Leg, Point3
from .clearance import ObstacleSet, obstacle_set, path_violations, problem_obstacles, segments_clear
from .flown import flown_track
from .problem import Problem


def flown_rule(problem: Problem) -> ObstacleSet:
    """The clearance rule a fixed wing's flown track keeps: D_safe plus the tracking margin
    horizontally, D_safe above roofs."""
    vehicle = problem.vehicle
    return obstacle_set(problem_obstacles(problem), vehicle.clearance, vertical=vehicle.d_safe)


def unflyable(problem: Problem, legs: Sequence[Leg], rule: ObstacleSet | None = None) -> list[int]:
    """Indices of the connection legs whose flown track (with the turns into and out of them)
    breaks the clearance rule (default :func:`flown_rule`), ascending."""
    rule = rule or flown_rule(problem)
    if len(rule) == 0:
        return []
    points, leg_of = _flatten(problem.start, legs)
    track, owner = flown_track(points, problem.vehicle)
    if len(track) < 2:
        return []
    ok = segments_clear(rule, track[:-1], track[1:])
    return sorted({_owning_connection(legs, leg_of[j]) for j in owner[~ok].tolist()} - {-1})


def flown_breaches(problem: Problem, legs: Sequence[Leg], d_safe: float) -> tuple[float, int]:
    """(metres, obstacles): how far the flown track of ``legs`` runs within ``d_safe`` of the
    obstacles below their height + ``d_safe`` (0: inside the buildings themselves), and how
    many obstacles it enters so."""
    points, _ = _flatten(problem.start, legs)
    track, _ = flown_track(points, problem.vehicle)
    bad = path_violations(obstacle_set(problem_obstacles(problem), d_safe), track)
    return sum(v.length_m for v in bad), len(bad)


def _flatten(start: Point3, legs: Sequence[Leg]) -> tuple[np.ndarray, list[int]]:
    """The path's points from ``start`` (duplicates kept) and the leg each comes from (-1:
    the start)."""
    points = [start]
    leg_of = [-1]
    for k, leg in enumerate(legs):
        points.extend(leg.points)
        leg_of.extend([k] * len(leg.points))
    return np.asarray(points, float), leg_of


def _owning_connection(legs: Sequence[Leg], k: int) -> int:
    """The connection a turn at a point of leg k belongs to: k itself, the next connection after
    a sweep or an overshoot (the turn out of it), the one before a lead-in (the turn into it)."""
    if k < 0:
        return -1
    step = -1 if legs[k].kind == "lead_in" else 1
    j = k
    while 0 <= j < len(legs):
        if legs[j].kind == "connection":
            return j
        j += step
    return -1
