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
    return sorted(breach_points(problem, legs, rule))


def breach_points(
    problem: Problem, legs: Sequence[Leg], rule: ObstacleSet | None = None
) -> dict[int, np.ndarray]:
    """For each connection leg whose flown track breaks the clearance rule (default
    :func:`flown_rule`), the (n, 2) midpoints of its flown segments that break it: where the
    plane leaves the rule, for the re-planning (:mod:`.flyable`) to tell a sweep end's turn from
    a connection's own bends."""
    rule = rule or flown_rule(problem)
    if len(rule) == 0:
        return {}
    points, leg_of = _flatten(problem.start, legs)
    track, owner = flown_track(points, problem.vehicle)
    if len(track) < 2:
        return {}
    ok = segments_clear(rule, track[:-1], track[1:])
    mid = (track[:-1, :2] + track[1:, :2]) / 2
    found: dict[int, list[np.ndarray]] = {}
    for j in np.flatnonzero(~ok).tolist():
        k = _owning_connection(legs, leg_of[int(owner[j])])
        if k >= 0:
            found.setdefault(k, []).append(mid[j])
    return {k: np.asarray(v) for k, v in found.items()}


def flown_breaches(problem: Problem, legs: Sequence[Leg], d_safe: float) -> tuple[float, int]:
    """(metres, obstacles): how far the flown track of ``legs`` runs within ``d_safe`` of the
    obstacles below their height + ``d_safe`` (0: inside the buildings themselves), and how
    many obstacles it enters so."""
    points, _ = _flatten(problem.start, legs)
    track, _ = flown_track(points, problem.vehicle)
    bad = path_violations(obstacle_set(problem_obstacles(problem), d_safe), track)
    return sum(v.length_m for v in bad), len(bad)


def flown_report(problem: Problem, legs: Sequence[Leg]) -> dict:
    """What a fixed wing's path still breaks as flown, for the plan to report: metres of flown
    track within D_safe of the obstacles (``breach_m``) and inside them (``inside_m``), how many
    obstacles (``obstacles``), the unflyable connection legs (``connections``) and one ENU point
    (x, y) of each (``at``).

    Examples
    --------
    >>> sorted(flown_report(problem, survey.plan.legs))  # doctest: +SKIP
    ['at', 'breach_m', 'connections', 'inside_m', 'obstacles']
    """
    zone_m, entered = flown_breaches(problem, legs, problem.vehicle.d_safe)
    inside_m, _ = flown_breaches(problem, legs, 0.0)
    bad = breach_points(problem, legs)
    return {
        "breach_m": float(zone_m),
        "inside_m": float(inside_m),
        "obstacles": int(entered),
        "connections": sorted(bad),
        "at": [tuple(float(c) for c in bad[k][len(bad[k]) // 2]) for k in sorted(bad)],
    }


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
