"""Visits to courtyards imaged from above the roofs (multirotor), ordered and chained.

A visit climbs in place at a survey-altitude point of the path, flies over the roofs to one
or more courtyards, flies each one's sweeps (:func:`.sweep_fitting.from_above.sweeps_from_above`)
at its own level (its walls' top + D_safe + the climb margin, or what its sweeps pass, if
higher), and descends in place where the path goes on. Each transit flies at the level clear
of what it passes, at least the lower of the courtyards it joins; climbs and descents between
are in place. A visit either replaces a connection between two sweeps (climb at the one's
end, descend at the other's start: a connection that climbs over the roofs anyway costs little
more) or leaves from a sweep's end and comes back to it.

The visits are placed by cheapest insertion: each courtyard in turn — the one whose cheapest
placement costs least — goes where it adds least to the route, every climb and descent
counted (a new visit at a free anchor, or a place between two stops of a visit), flown in
whichever of its serpentine's four orders (either end first, either side first) costs least;
then each courtyard is moved to its cheapest place given the others while that shortens the
route. Neighbouring courtyards so end up in one visit with one climb and one descent. The path
at survey altitude is left as it was, but for the connections the visits replace.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from itertools import pairwise

import numpy as np

from ...model import Leg, Point3, without_repeats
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
    """One courtyard: its serpentine in its (up to) four orders, the serpentine's horizontal
    length and the level it is flown at (its altitude, or what its sweeps pass, if higher)."""

    orders: tuple[Sweeps, ...]
    inner: float
    level: float


@dataclass
class _Visit:
    """A visit at ``anchor``: the courtyards (yard, order) in flight order."""

    anchor: _Anchor
    stops: list[tuple[int, int]] = field(default_factory=list)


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
    return _Yard(unique, inner, level)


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
    new = [_new_visit_costs(i, yards, anchors, levels, h_max) for i in range(len(yards))]
    visits: list[_Visit] = []
    left = set(range(len(yards)))
    while left:
        best = None
        for i in sorted(left):
            choice = _cheapest(i, yards, new, anchors, visits, levels, h_max)
            if choice is not None and (best is None or choice[0] < best[0]):
                best = (*choice, i)
        if best is None:
            break  # what is left needs a level above H_max wherever it goes
        _place(best[2], best[1], anchors, visits)
        left.discard(best[2])
    for _ in range(len(yards)):
        if not any([_moved(i, yards, new, anchors, visits, levels, h_max)
                    for i in range(len(yards))]):  # fmt: skip
            break
    return [v for v in visits if v.stops]


def _profile(visit: _Visit, yards: list[_Yard], levels: _Levels) -> list[float]:
    """The levels ``visit`` flies at, in flight order: the transit from its start, the first
    courtyard, the transit on, …, the transit to its end. A courtyard is flown at its own
    level; a transit at the level clear of what it passes, at least the lower of the
    courtyards it joins (no descent to climb again)."""
    ends = _ends(visit, yards)
    own = [yards[y].level for y, _ in visit.stops]
    out = []
    for j, (x, y) in enumerate(pairwise(ends)):
        beside = own[max(j - 1, 0) : j + 1]
        out.append(max(levels(x[1], y[0]), min(beside)))
        if j < len(own):
            out.append(own[j])
    return out


def _cost(visit: _Visit, yards: list[_Yard], levels: _Levels, h_max: float) -> float:
    """What ``visit`` adds to the route: its climbs and descents, transits and sweeps, less
    the connection it replaces; inf if it needs a level above ``h_max``."""
    a = visit.anchor
    heights = [float(a.p[2]), *_profile(visit, yards, levels), float(a.q[2])]
    if max(heights) > h_max:
        return math.inf
    ends = _ends(visit, yards)
    transit = sum(math.dist(x[1], y[0]) for x, y in pairwise(ends))
    inner = sum(yards[y].inner for y, _ in visit.stops)
    vertical = sum(abs(h1 - h0) for h0, h1 in pairwise(heights))
    return vertical + transit + inner - a.base


def _new_visit_costs(
    i: int, yards: list[_Yard], anchors: list[_Anchor], levels: _Levels, h_max: float
) -> list[tuple[float, int, int]]:
    """(cost, anchor, order) of a visit to courtyard ``i`` alone at each of its
    :data:`NEAREST_ANCHORS` nearest anchors, cheapest first; none above ``h_max``."""
    yard = yards[i]
    p = np.array([a.p[:2] for a in anchors], float)
    q = np.array([a.q[:2] for a in anchors], float)
    base = np.array([a.base for a in anchors], float)
    ends = [(np.array(o[0][0]), np.array(o[-1][1])) for o in yard.orders]
    bound = np.min([np.hypot(*(p - en).T) + np.hypot(*(q - ex).T) for en, ex in ends], axis=0)
    out = []
    for a in np.argsort(bound - base, kind="stable")[:NEAREST_ANCHORS]:
        for o in range(len(yard.orders)):
            cost = _cost(_Visit(anchors[int(a)], [(i, o)]), yards, levels, h_max)
            if cost < math.inf:
                out.append((cost, int(a), o))
    return sorted(out)


def _cheapest(
    i: int,
    yards: list[_Yard],
    new: list[list[tuple[float, int, int]]],
    anchors: list[_Anchor],
    visits: list[_Visit],
    levels: _Levels,
    h_max: float,
) -> tuple[float, tuple] | None:
    """(cost, choice) of courtyard ``i``'s cheapest placement: a new visit at a free anchor
    or a place in a visit; None when every one needs a level above ``h_max``."""
    used = {id(v.anchor) for v in visits if v.stops}
    best = None
    for cost, a, order in new[i]:
        if id(anchors[a]) not in used:
            best = (cost, ("new", a, order))
            break
    yard = yards[i]
    for v, visit in enumerate(visits):
        if not visit.stops:
            continue  # emptied by a move: its anchor is free for a new visit
        ends, now = _ends(visit, yards), None
        for pos in range(len(visit.stops) + 1):
            prev, nxt = ends[pos][1], ends[pos + 1][0]
            for o, order in enumerate(yard.orders):
                # The horizontal detour first: the climbs (from the clearance queries, the
                # slow part) are only asked where it leaves the place in the running.
                detour = (math.dist(prev, order[0][0]) + yard.inner
                          + math.dist(order[-1][1], nxt) - math.dist(prev, nxt))  # fmt: skip
                if best is not None and detour >= best[0]:
                    continue
                now = _cost(visit, yards, levels, h_max) if now is None else now
                stops = [*visit.stops[:pos], (i, o), *visit.stops[pos:]]
                cost = _cost(_Visit(visit.anchor, stops), yards, levels, h_max) - now
                if best is None or cost < best[0]:
                    best = (cost, ("into", v, pos, o))
    return best if best is not None and best[0] < math.inf else None


def _place(i: int, choice: tuple, anchors: list[_Anchor], visits: list[_Visit]) -> None:
    """Put courtyard ``i`` where ``choice`` (:func:`_cheapest`) says."""
    if choice[0] == "new":
        _, a, order = choice
        visits.append(_Visit(anchors[a], [(i, order)]))
    else:
        _, v, pos, order = choice
        visits[v].stops.insert(pos, (i, order))


def _moved(
    i: int,
    yards: list[_Yard],
    new: list[list[tuple[float, int, int]]],
    anchors: list[_Anchor],
    visits: list[_Visit],
    levels: _Levels,
    h_max: float,
) -> bool:
    """Move courtyard ``i`` to its cheapest place given the others if that saves more than
    a millimetre; whether it moved."""
    where = [(visit, pos) for visit in visits
             for pos, (y, _) in enumerate(visit.stops) if y == i]  # fmt: skip
    if not where:
        return False
    visit, pos = where[0]
    before = _cost(visit, yards, levels, h_max)
    stop = visit.stops.pop(pos)
    saved = before - (_cost(visit, yards, levels, h_max) if visit.stops else 0.0)
    choice = _cheapest(i, yards, new, anchors, visits, levels, h_max)
    if choice is None or choice[0] >= saved - 1e-3:
        visit.stops.insert(pos, stop)
        return False
    _place(i, choice[1], anchors, visits)
    return True


def _ends(visit: _Visit, yards: list[_Yard]) -> list[tuple[XY, XY]]:
    """(entry, exit) of the visit's start, each of its courtyards in flight order, its end."""
    a = visit.anchor
    p, q = (float(a.p[0]), float(a.p[1])), (float(a.q[0]), float(a.q[1]))
    inner = [(yards[y].orders[o][0][0], yards[y].orders[o][-1][1]) for y, o in visit.stops]
    return [(p, p), *inner, (q, q)]


def _visit_legs(visit: _Visit, yards: list[_Yard], levels: _Levels) -> list[Leg]:
    """The legs of one visit (:func:`_profile`): up in place at its anchor's start, each
    transit and courtyard at its level (climbs and descents in place between), down in place
    at the anchor's end."""
    a = visit.anchor
    heights = _profile(visit, yards, levels)
    ends = _ends(visit, yards)
    path = [(float(a.p[0]), float(a.p[1]), float(a.p[2]))]
    legs: list[Leg] = []
    for j, (y, o) in enumerate(visit.stops):
        t, h = heights[2 * j], heights[2 * j + 1]
        path += [(*ends[j][1], t), (*ends[j + 1][0], t), (*ends[j + 1][0], h)]
        legs.append(Leg(without_repeats(path), "connection"))
        sweeps = yards[y].orders[o]
        for k, (p, q) in enumerate(sweeps):
            if k:
                legs.append(Leg(((*sweeps[k - 1][1], h), (*p, h)), "connection"))
            legs.append(Leg(((*p, h), (*q, h)), "sweep"))
        path = [(*sweeps[-1][1], h)]
    t = heights[-1]
    path += [(*ends[-2][1], t), (*ends[-1][0], t), (*ends[-1][0], float(a.q[2]))]
    legs.append(Leg(without_repeats(path), "connection"))
    return legs

