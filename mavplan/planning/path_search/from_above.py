"""Visits to courtyards imaged from above the roofs (multirotor): from the end of the survey
sweep nearest to the courtyard, climb in place to a level clear of everything the visit passes
(the courtyard's walls and whatever lies between: top + D_safe + the climb margin), fly its
sweeps there (:func:`.sweep_fitting.from_above.sweeps_from_above`), come back at that level and
descend in place where the visit began. The path at survey altitude is left as it was."""

from __future__ import annotations

import math
from collections.abc import Sequence
from itertools import pairwise

from ...model import Leg, Point3
from ..clearance import CLIMB_MARGIN_M, ObstacleSet, altitude_clear
from ..problem import Problem
from .base import XY


def with_roof_pockets(
    problem: Problem,
    legs: tuple[Leg, ...],
    visits: Sequence[tuple[float, list[tuple[XY, XY]]]],
    obstacles: ObstacleSet,
) -> tuple[Leg, ...]:
    """``legs`` with a visit to each courtyard of ``visits`` inserted after the survey-altitude
    sweep whose end is nearest to it (a visit needing a level above H_max is left out).

    Parameters
    ----------
    problem : the planning problem (survey altitude, H_max).
    legs : the path at survey altitude, from home back home.
    visits : per courtyard, the altitude it is imaged from and its sweeps in flight order.
    obstacles : the clearance rule's obstacles (:func:`.assemble.clearance_obstacles`).

    Returns
    -------
    The legs with the visits: a climb-in-place and transit connection, the sweeps, a transit
    and descent-in-place connection.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> from mavplan.camera import footprint_imaging
    >>> from mavplan.model import Vehicle
    >>> from mavplan.planning.clearance import obstacle_set
    >>> from mavplan.planning.problem import LocalObstacle
    >>> wall = LocalObstacle(box(40, 0, 50, 10), 25.0)
    >>> p = Problem(box(0, 0, 100, 100), (wall,), (0.0, 0.0), footprint_imaging(20, 30, 30),
    ...             Vehicle(d_safe=10.0))
    >>> legs = (Leg(((0, 0, 30.0), (30, 0, 30.0)), "sweep"),)
    >>> out = with_roof_pockets(p, legs, [(35.5, [((45, 5), (46, 5))])],
    ...                         obstacle_set(p.obstacles, 10.0))
    >>> [leg.kind for leg in out], out[1].points[1], out[-1].points[-1]
    (['sweep', 'connection', 'sweep', 'connection'], (30.0, 0.0, 35.5), (30.0, 0.0, 30.0))
    """
    z = problem.altitude
    stops = [(k, leg.end) for k, leg in enumerate(legs) if leg.kind == "sweep" and leg.end[2] == z]
    after: dict[int, list[Leg]] = {}
    for altitude, sweeps in visits:
        if not stops or not sweeps:
            continue
        k, p = min(stops, key=lambda st: math.dist(st[1][:2], sweeps[0][0])
                   + math.dist(sweeps[-1][1], st[1][:2]))  # fmt: skip
        visit = _visit(p, sweeps, altitude, obstacles, problem.vehicle.h_max)
        after.setdefault(k, []).extend(visit)
    out: list[Leg] = []
    for k, leg in enumerate(legs):
        out.append(leg)
        out.extend(after.get(k, ()))
    return tuple(out)


def _visit(
    p: Point3,
    sweeps: list[tuple[XY, XY]],
    altitude: float,
    obstacles: ObstacleSet,
    h_max: float,
) -> list[Leg]:
    """The legs of one visit from ``p`` (at survey altitude) and back; none when the level clear
    of everything it passes is above ``h_max``."""
    here = (float(p[0]), float(p[1]))
    track = [here, *(q for s in sweeps for q in s), here]
    level = max([altitude] + [altitude_clear(obstacles, a, b) + CLIMB_MARGIN_M
                              for a, b in pairwise(track) if a != b])  # fmt: skip
    if level > h_max:
        return []
    z = float(p[2])

    def at(q: XY) -> Point3:
        return (float(q[0]), float(q[1]), level)

    legs = [Leg(((*here, z), at(here), at(sweeps[0][0])), "connection")]
    for i, (a, b) in enumerate(sweeps):
        if i:
            legs.append(Leg((at(sweeps[i - 1][1]), at(a)), "connection"))
        legs.append(Leg((at(a), at(b)), "sweep"))
    legs.append(Leg((at(sweeps[-1][1]), at(here), (*here, z)), "connection"))
    return legs
