"""Visits to courtyards imaged from above the roofs (multirotor), ordered and chained.

A visit climbs in place at a survey-altitude point of the path to a level clear of everything
it passes (the courtyards' walls and whatever lies between: top + D_safe + the climb margin),
flies the sweeps of one or more courtyards there
(:func:`.sweep_fitting.from_above.sweeps_from_above`) and descends in place where the path
goes on. A visit either replaces a connection between two sweeps (climb at the one's end,
descend at the other's start: a connection that climbs over the roofs anyway costs little
more) or leaves from a sweep's end and comes back to it.

The visits are placed by cheapest insertion: each courtyard in turn — the one whose cheapest
placement costs least — goes where it adds least to the route, counting the climbs (a new
visit: up and down; a courtyard added to a visit: the detour, and twice the rise of its level
if it needs a higher one), flown in whichever of its serpentine's four orders (either end
first, either side first) makes the detour shortest. Neighbouring courtyards so end up in one
visit with one climb and one descent. The path at survey altitude is left as it was, but for
the connections the visits replace.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from itertools import pairwise

import numpy as np

from ...model import Leg, Point3
from ..clearance import CLIMB_MARGIN_M, ObstacleSet, altitude_clear
from ..problem import Problem
from .base import XY

Sweeps = tuple[tuple[XY, XY], ...]

# Placements of a new visit evaluated exactly per courtyard (the nearest by straight lines).
NEAREST_ANCHORS = 16


@dataclass(frozen=True)
class _Anchor:
    """Where a visit may go: replacing leg ``k`` (a survey-altitude connection from ``p`` to
    ``q``, ``base`` its length) or after leg ``k`` (a sweep ending at ``p`` = ``q``, base 0)."""

    k: int
    replaces: bool
    p: Point3
    q: Point3
    base: float


@dataclass(frozen=True)
class _Yard:
    """One courtyard: its altitude, its serpentine in its four orders, the horizontal length
    of the serpentine and the level its own sweeps and steps need."""

    altitude: float
    orders: tuple[Sweeps, ...]
    inner: float
    level: float


@dataclass
class _Visit:
    """A visit at ``anchor``: the courtyards (yard, order) in flight order at ``level``."""

    anchor: _Anchor
    stops: list[tuple[int, int]] = field(default_factory=list)
    level: float = 0.0


class _Levels:
    """The level clear of a horizontal segment (:func:`altitude_clear` + the climb margin),
    remembered: insertion asks for the same segments again and again."""

    def __init__(self, obstacles: ObstacleSet) -> None:
        self.obstacles = obstacles
        self.known: dict[tuple[XY, XY], float] = {}

    def __call__(self, a: XY, b: XY) -> float:
        if a == b:
            return 0.0
        key = (a, b) if a <= b else (b, a)
        if key not in self.known:
            self.known[key] = altitude_clear(self.obstacles, a, b) + CLIMB_MARGIN_M
        return self.known[key]


def with_roof_pockets(
    problem: Problem,
    legs: tuple[Leg, ...],
    visits: Sequence[tuple[float, list[tuple[XY, XY]]]],
    obstacles: ObstacleSet,
) -> tuple[Leg, ...]:
    """``legs`` with the courtyards of ``visits`` imaged from above the roofs, placed by
    cheapest insertion (the module's docstring); a courtyard needing a level above H_max
    wherever it goes is left out.

    Parameters
    ----------
    problem : the planning problem (survey altitude, H_max).
    legs : the path at survey altitude, from home back home.
    visits : per courtyard, the altitude it is imaged from and its sweeps in serpentine order.
    obstacles : the clearance rule's obstacles (:func:`.assemble.clearance_obstacles`).

    Returns
    -------
    The legs with the visits: per visit a climb-in-place and transit connection, the
    courtyards' sweeps with the transits between them, a transit and descent-in-place
    connection.

    Examples
    --------
    A courtyard beside the path's only connection: the visit replaces it, climbing at the
    first sweep's end and descending at the second's start.

    >>> from shapely.geometry import box
    >>> from mavplan.camera import footprint_imaging
    >>> from mavplan.model import Vehicle
    >>> from mavplan.planning.clearance import obstacle_set
    >>> from mavplan.planning.problem import LocalObstacle
    >>> wall = LocalObstacle(box(40, 0, 50, 10), 25.0)
    >>> p = Problem(box(0, 0, 100, 100), (wall,), (0.0, 0.0), footprint_imaging(20, 30, 30),
    ...             Vehicle(d_safe=10.0))
    >>> legs = (Leg(((0, 0, 30.0), (30, 0, 30.0)), "sweep"),
    ...         Leg(((30, 0, 30.0), (30, 20, 30.0)), "connection"),
    ...         Leg(((30, 20, 30.0), (0, 20, 30.0)), "sweep"))
    >>> out = with_roof_pockets(p, legs, [(35.5, [((45, 5), (46, 5))])],
    ...                         obstacle_set(p.obstacles, 10.0))
    >>> [leg.kind for leg in out]
    ['sweep', 'connection', 'sweep', 'connection', 'sweep']
    >>> out[1].points[:2], out[3].points[-2:]
    (((30.0, 0.0, 30.0), (30.0, 0.0, 35.5)), ((30.0, 20.0, 35.5), (30.0, 20.0, 30.0)))
    """
    levels = _Levels(obstacles)
    yards = [_yard(altitude, sweeps, levels) for altitude, sweeps in visits if sweeps]
    anchors = _anchors(legs, problem.altitude)
    if not yards or not anchors:
        return legs
    placed = _insert(yards, anchors, levels, problem.vehicle.h_max)
    replaced = {v.anchor.k: v for v in placed if v.anchor.replaces}
    after = {v.anchor.k: v for v in placed if not v.anchor.replaces}
    out: list[Leg] = []
    for k, leg in enumerate(legs):
        if k in replaced:
            out.extend(_visit_legs(replaced[k], yards, levels))
            continue
        out.append(leg)
        if k in after:
            out.extend(_visit_legs(after[k], yards, levels))
    return tuple(out)


def _yard(altitude: float, sweeps: Sequence[tuple[XY, XY]], levels: _Levels) -> _Yard:
    """A courtyard's :class:`_Yard`: its serpentine forward, backward, with every sweep turned
    round, and both (one order when it is one sweep turned round)."""
    fwd = tuple((tuple(map(float, a)), tuple(map(float, b))) for a, b in sweeps)
    back = tuple((b, a) for a, b in reversed(fwd))
    turned = tuple((b, a) for a, b in fwd)
    orders = [fwd, back, turned, tuple(reversed(fwd))]
    unique = tuple(dict.fromkeys(orders))
    track = [q for s in fwd for q in s]
    inner = sum(math.dist(a, b) for a, b in pairwise(track))
    level = max([altitude] + [levels(a, b) for a, b in pairwise(track)])
    return _Yard(altitude, unique, inner, level)


def _anchors(legs: tuple[Leg, ...], z: float) -> list[_Anchor]:
    """Every place a visit may go: each connection between two survey-altitude points, and
    each sweep's end at survey altitude."""
    out = []
    for k, leg in enumerate(legs):
        if leg.start[2] != z or leg.end[2] != z:
            continue
        if leg.kind == "connection" and leg.start[:2] != leg.end[:2]:
            out.append(_Anchor(k, True, leg.start, leg.end, leg.length))
        elif leg.kind == "sweep":
            out.append(_Anchor(k, False, leg.end, leg.end, 0.0))
    return out


def _insert(
    yards: list[_Yard], anchors: list[_Anchor], levels: _Levels, h_max: float
) -> list[_Visit]:
    """Cheapest insertion of every courtyard (the module's docstring), then each courtyard
    moved, one at a time, to its cheapest place given the others while that shortens the
    route: the visits."""
    new = [_new_visit_costs(y, anchors, levels, h_max) for y in yards]
    visits: list[_Visit] = []
    _place_in_turn(yards, new, anchors, visits, levels, h_max)
    for _ in range(len(yards)):
        if not any([_moved(i, yards, new, anchors, visits, levels, h_max)
                    for i in range(len(yards))]):  # fmt: skip
            break
    return [v for v in visits if v.stops]


def _place_in_turn(
    yards: list[_Yard],
    new: list[list[tuple[float, int, int, float]]],
    anchors: list[_Anchor],
    visits: list[_Visit],
    levels: _Levels,
    h_max: float,
) -> None:
    """Place every courtyard into ``visits``, the cheapest placement first (one needing a
    level above H_max wherever it goes is left out)."""
    left = set(range(len(yards)))
    while left:
        best = None
        for i in sorted(left):
            choice = _cheapest(i, yards, new, anchors, visits, levels, h_max)
            if choice is not None and (best is None or choice[0] < best[0]):
                best = (*choice, i)
        if best is None:
            return
        _place(best[2], best[1], anchors, visits)
        left.discard(best[2])


def _cheapest(
    i: int,
    yards: list[_Yard],
    new: list[list[tuple[float, int, int, float]]],
    anchors: list[_Anchor],
    visits: list[_Visit],
    levels: _Levels,
    h_max: float,
) -> tuple[float, tuple] | None:
    """(cost, choice) of courtyard ``i``'s cheapest placement: a new visit at a free anchor
    or a place in a visit; None when every one needs a level above ``h_max``."""
    used = {id(v.anchor) for v in visits if v.stops}
    best = None
    for cost, a, order, level in new[i]:
        if id(anchors[a]) not in used:
            best = (cost, ("new", a, order, level))
            break
    for cost, choice in _into_visits(i, yards, visits, levels, h_max):
        if best is None or cost < best[0]:
            best = (cost, choice)
    return best


def _place(i: int, choice: tuple, anchors: list[_Anchor], visits: list[_Visit]) -> None:
    """Put courtyard ``i`` where ``choice`` (:func:`_cheapest`) says."""
    if choice[0] == "new":
        _, a, order, level = choice
        visits.append(_Visit(anchors[a], [(i, order)], level))
    else:
        _, v, pos, order, level = choice
        visits[v].stops.insert(pos, (i, order))
        visits[v].level = level


def _moved(
    i: int,
    yards: list[_Yard],
    new: list[list[tuple[float, int, int, float]]],
    anchors: list[_Anchor],
    visits: list[_Visit],
    levels: _Levels,
    h_max: float,
) -> bool:
    """Move courtyard ``i`` to its cheapest place given the others if that saves more than
    a millimetre; whether it moved."""
    where = [(v, pos) for v, visit in enumerate(visits)
             for pos, (y, _) in enumerate(visit.stops) if y == i]  # fmt: skip
    if not where:
        return False
    v, pos = where[0]
    visit = visits[v]
    before = _cost(visit, yards, levels)
    stop = visit.stops.pop(pos)
    level = visit.level
    visit.level = _level(visit, yards, levels)
    saved = before - (_cost(visit, yards, levels) if visit.stops else 0.0)
    choice = _cheapest(i, yards, new, anchors, visits, levels, h_max)
    if choice is None or choice[0] >= saved - 1e-3:
        visit.stops.insert(pos, stop)
        visit.level = level
        return False
    _place(i, choice[1], anchors, visits)
    return True


def _cost(visit: _Visit, yards: list[_Yard], levels: _Levels) -> float:
    """What ``visit`` adds to the route: up and down, its transits and sweeps, less the
    connection it replaces."""
    a = visit.anchor
    track = _ends(visit, yards)
    transit = sum(math.dist(x[1], y[0]) for x, y in pairwise(track))
    inner = sum(yards[y].inner for y, _ in visit.stops)
    return 2 * visit.level - a.p[2] - a.q[2] + transit + inner - a.base


def _level(visit: _Visit, yards: list[_Yard], levels: _Levels) -> float:
    """The level ``visit`` is flown at: the highest any of its courtyards or transits needs."""
    track = _ends(visit, yards)
    return max([yards[y].level for y, _ in visit.stops]
               + [levels(x[1], y[0]) for x, y in pairwise(track)], default=0.0)  # fmt: skip


def _new_visit_costs(
    yard: _Yard, anchors: list[_Anchor], levels: _Levels, h_max: float
) -> list[tuple[float, int, int, float]]:
    """(cost, anchor, order, level) of a visit to ``yard`` alone at each of its
    :data:`NEAREST_ANCHORS` nearest anchors, cheapest first; none above ``h_max``."""
    p = np.array([a.p[:2] for a in anchors], float)
    q = np.array([a.q[:2] for a in anchors], float)
    base = np.array([a.base for a in anchors], float)
    ends = [(np.array(o[0][0]), np.array(o[-1][1])) for o in yard.orders]
    bound = np.min([np.hypot(*(p - en).T) + np.hypot(*(q - ex).T) for en, ex in ends], axis=0)
    out = []
    for a in np.argsort(bound - base, kind="stable")[:NEAREST_ANCHORS]:
        anchor = anchors[int(a)]
        pa, qa = anchor.p[:2], anchor.q[:2]
        for o, order in enumerate(yard.orders):
            en, ex = order[0][0], order[-1][1]
            level = max(yard.level, levels(pa, en), levels(ex, qa))
            if level > h_max:
                continue
            cost = (2 * level - anchor.p[2] - anchor.q[2] + math.dist(pa, en) + yard.inner
                    + math.dist(ex, qa) - anchor.base)  # fmt: skip
            out.append((cost, int(a), o, level))
    return sorted(out)


def _into_visits(
    i: int, yards: list[_Yard], visits: list[_Visit], levels: _Levels, h_max: float
) -> list[tuple[float, tuple]]:
    """(cost, choice) of adding courtyard ``i`` to each visit at each place in each order:
    the detour plus twice the rise of the visit's level."""
    yard = yards[i]
    out = []
    for v, visit in enumerate(visits):
        if not visit.stops:
            continue  # emptied by a move: its anchor is free for a new visit
        track = _ends(visit, yards)
        for pos in range(len(track) - 1):
            prev, nxt = track[pos][1], track[pos + 1][0]
            for o, order in enumerate(yard.orders):
                en, ex = order[0][0], order[-1][1]
                level = max(visit.level, yard.level, levels(prev, en), levels(ex, nxt))
                if level > h_max:
                    continue
                detour = math.dist(prev, en) + yard.inner + math.dist(ex, nxt)
                cost = detour - math.dist(prev, nxt) + 2 * (level - visit.level)
                out.append((cost, ("into", v, pos, o, level)))
    return out


def _ends(visit: _Visit, yards: list[_Yard]) -> list[tuple[XY, XY]]:
    """(entry, exit) of the visit's start, each of its courtyards in flight order, its end."""
    a = visit.anchor
    p, q = (float(a.p[0]), float(a.p[1])), (float(a.q[0]), float(a.q[1]))
    inner = [(yards[y].orders[o][0][0], yards[y].orders[o][-1][1]) for y, o in visit.stops]
    return [(p, p), *inner, (q, q)]


def _visit_legs(visit: _Visit, yards: list[_Yard], levels: _Levels) -> list[Leg]:
    """The legs of one visit: up at its anchor's start, the courtyards' sweeps at one level
    (the highest any of its segments needs), down at the anchor's end."""
    a = visit.anchor
    sweeps = [s for y, o in visit.stops for s in yards[y].orders[o]]
    start, stop = (float(a.p[0]), float(a.p[1])), (float(a.q[0]), float(a.q[1]))
    track = [start, *(q for s in sweeps for q in s), stop]
    level = max([yards[y].level for y, _ in visit.stops]
                + [levels(p, q) for p, q in pairwise(track)])  # fmt: skip

    def at(q: XY) -> Point3:
        return (float(q[0]), float(q[1]), level)

    legs = [Leg(((*start, float(a.p[2])), at(start), at(sweeps[0][0])), "connection")]
    for i, (p, q) in enumerate(sweeps):
        if i:
            legs.append(Leg((at(sweeps[i - 1][1]), at(p)), "connection"))
        legs.append(Leg((at(p), at(q)), "sweep"))
    legs.append(Leg((at(sweeps[-1][1]), at(stop), (*stop, float(a.q[2]))), "connection"))
    return legs
