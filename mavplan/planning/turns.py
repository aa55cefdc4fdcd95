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
    track, owner = flown_track(points, problem.vehicle, _exact(problem, legs, leg_of))
    if len(track) < 2:
        return {}
    ok = segments_clear(rule, track[:-1], track[1:])
    mid = (track[:-1, :2] + track[1:, :2]) / 2
    found: dict[int, list[np.ndarray]] = {}
    for j in np.flatnonzero(~ok).tolist():
        k = _owning_connection(legs, leg_of[int(owner[j])])
        if k >= 0:
            found.setdefault(k, []).append(mid[j])
    off_line = max(problem.imaging.spacing / 2, problem.vehicle.limits.tracking_margin)
    for k, start in _missed_entries(legs, track, off_line, problem.vehicle.turn_radius):
        found.setdefault(k, []).append(start)
    return {k: np.asarray(v) for k, v in found.items()}


def _missed_entries(
    legs: Sequence[Leg], track: np.ndarray, off_line: float, radius: float
) -> list[tuple[int, np.ndarray]]:
    """(connection before it, its start) of each sweep whose start the flown track passes
    farther than ``off_line`` from (the turn into it ends beyond its start: its first photos
    are taken beside its line), and of each sweep entered the other way round from the sweep
    before it with their lines closer than two turn radii: a U-turn the aircraft cannot fly
    (:func:`_tight_u_turns`)."""
    out = _tight_u_turns(legs, radius)
    a, b = track[:-1, :2], track[1:, :2]
    d = b - a
    dd = np.maximum((d * d).sum(1), 1e-12)
    for k, leg in enumerate(legs):
        if leg.kind != "sweep" or k == 0:
            continue
        s = np.asarray(leg.start[:2], float)
        t = np.clip(((s - a) * d).sum(1) / dd, 0.0, 1.0)
        if float(np.min(np.hypot(*(a + t[:, None] * d - s).T))) > off_line:
            j = k - 1
            while j >= 0 and legs[j].kind != "connection":
                j -= 1
            if j >= 0:
                out.append((j, s))
    return out


def _tight_u_turns(legs: Sequence[Leg], radius: float) -> list[tuple[int, np.ndarray]]:
    """(connection between them, the second's start) of each two sweeps flown one after the
    other in opposite directions (more than 120° apart) on lines less than 2 · ``radius``
    apart: the turn from one onto the other is tighter than the aircraft turns, and it enters
    the second far beside its line (ArduPlane SITL: 20-60 m beside it, the sweep's photos
    with it) — unless the route between them is :func:`filleted` at the radius (a Dubins
    connection's loop)."""
    sweeps = [k for k, leg in enumerate(legs) if leg.kind == "sweep"]
    out = []
    for i, j in zip(sweeps, sweeps[1:]):
        p, q = np.asarray(legs[i].start[:2], float), np.asarray(legs[i].end[:2], float)
        r, s = np.asarray(legs[j].start[:2], float), np.asarray(legs[j].end[:2], float)
        u, w = _unit2(q - p), _unit2(s - r)
        across = abs(float(u[0] * (r - q)[1] - u[1] * (r - q)[0]))
        if float(np.dot(u, w)) < -0.5 and across < 2 * radius:
            k = next((c for c in range(i + 1, j) if legs[c].kind == "connection"), -1)
            between = [legs[i].end] + [p for leg in legs[i + 1 : j] for p in leg.points]
            if k >= 0 and not filleted([*between, legs[j].start], radius):
                out.append((k, r))
    return out


def filleted(points: Sequence[Point3], radius: float) -> bool:
    """Whether the polyline through ``points`` turns nowhere tighter than ``radius``: at each
    corner of turn θ the tangent fillet of the radius (R · tan(θ/2) either side) fits in the
    legs beside it, shared with the next corner's. Such a route (a turn-aware connection's,
    :mod:`.waypoint_graph.dubins`) loops as wide as the aircraft turns, and the flown track
    shows where it enters the next sweep.

    Examples
    --------
    >>> filleted([(0, 0, 0), (100, 0, 0), (100, 100, 0)], 50.0)
    True
    >>> filleted([(0, 0, 0), (100, 0, 0), (100, 30, 0), (0, 30, 0)], 50.0)
    False
    """
    xy = np.asarray(points, float).reshape(-1, 3)[:, :2]
    keep = np.r_[True, np.hypot(*np.diff(xy, axis=0).T) > 1e-6]
    xy = xy[keep]
    if len(xy) < 3:
        return True
    d = np.diff(xy, axis=0)
    length = np.hypot(d[:, 0], d[:, 1])
    u = d / length[:, None]
    cos = np.clip((u[:-1] * u[1:]).sum(1), -1.0, 1.0)
    tangent = radius * np.tan(np.arccos(cos) / 2)  # at each inner corner
    need = np.zeros(len(length))
    need[:-1] += tangent
    need[1:] += tangent
    return bool(np.all(need <= length + 1e-6))


def _unit2(v: np.ndarray) -> np.ndarray:
    return v / max(float(np.hypot(v[0], v[1])), 1e-12)


def _exact(problem: Problem, legs: Sequence[Leg], leg_of: list[int]) -> np.ndarray:
    """Per point of the flattened path: a sweep end the aircraft flies to before it turns
    (:attr:`~mavplan.model.Vehicle.flies_to_sweep_ends`)."""
    out = np.zeros(len(leg_of), bool)
    if not problem.vehicle.flies_to_sweep_ends:
        return out
    for j, k in enumerate(leg_of):
        nxt = leg_of[j + 1] if j + 1 < len(leg_of) else -2
        out[j] = k >= 0 and legs[k].kind == "sweep" and nxt != k
    return out


def flown_breaches(problem: Problem, legs: Sequence[Leg], d_safe: float) -> tuple[float, int]:
    """(metres, obstacles): how far the flown track of ``legs`` runs within ``d_safe`` of the
    obstacles below their height + ``d_safe`` (0: inside the buildings themselves), and how
    many obstacles it enters so."""
    points, leg_of = _flatten(problem.start, legs)
    track, _ = flown_track(points, problem.vehicle, _exact(problem, legs, leg_of))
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
