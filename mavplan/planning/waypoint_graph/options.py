"""Algorithm 1, lines 4–8, and Eq. 7–8: a connection straight when clear, else the cheapest
valid option of left, right, top and the visibility path."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon
from shapely.geometry.base import BaseGeometry

from ...errors import PlanningError
from ...model import Point3, without_repeats
from ..clearance import CLIMB_MARGIN_M, altitude_clear, is_clear
from ..flown import flown_profile, slopes
from ..spacing import spaced, spacing_radius
from .around import _around_cluster, _visibility_route
from .base import XY, Connection, Option, _length, _lift, _p3
from .context import (
    _ON_RING_M,
    GraphContext,
    SearchCache,
    StraightTests,
    _met_clusters,
    apart,
    gate_of,
)
from .routes import _flat_clear, _flat_route_ok
from .visibility import connect, free_space, is_free


def plan_connection(
    ctx: GraphContext,
    a: Point3,
    b: Point3,
    exhaustive: bool = True,
    straight: StraightTests | None = None,
    cache: SearchCache | None = None,
) -> Connection:
    """Algorithm 1, lines 4–8: straight when clear, else the cheapest valid option (Eq. 7).

    ``exhaustive`` validates every option so that ``candidates`` lists them all (for reports and
    tests); otherwise options are validated shortest first and those that cannot win are skipped
    (a top route is at least :func:`_top_bound` long) — the same connection, less work.

    Raises :class:`PlanningError` when no option is valid (an endpoint in a D_safe zone, or the
    free space split with no way over).
    """
    a = _p3(a)
    b = _p3(b)
    a2, b2 = a[:2], b[:2]
    if a2 == b2:
        return _result((a, b), "straight", ())
    straight = straight or StraightTests()
    cache = cache if cache is not None else SearchCache()
    known = straight.clear.get((a, b))
    if known is None:
        known = is_free(ctx.space, a2, b2) and _flat_clear(ctx, ((a, b),))
    if known:
        return _result((a, b), "straight", ())

    met = straight.met.get((a, b))
    if met is None:
        met = _met_clusters(ctx, a2, b2)
    found: list[tuple[Option, tuple[Point3, ...]]] = []
    # A pilot who will not fly over roofs (Vehicle.roof_crossing) gets no top option.
    over_roofs = ctx.problem.vehicle.roof_crossing
    if len(met) == 1:
        k = int(met[0])
        sides = (
            []
            if _deep_inside(ctx, k, a2, b2)
            else [
                (option, _lift(route, a[2], b[2]), route)
                for option, route in _side_routes(ctx.hulls[k], a2, b2)
            ]
        )
        if not exhaustive:  # shortest first (stable: left before right on a tie)
            sides.sort(key=lambda side: _length(side[1]))
        for option, points, route in sides:
            if _flat_route_ok(ctx, route, points):
                found.append((option, points))
                if not exhaustive:
                    break
        level = ctx.tops[k] + ctx.d_safe + CLIMB_MARGIN_M
        shortest = _length(found[0][1]) if found else math.inf
        if over_roofs and (exhaustive or _top_bound(a, b, level) < shortest):
            top = _top_route(ctx, met, a, b, level)
            if top is not None and (exhaustive or _length(top) < shortest):
                found.append(("top", top))
    if not any(option in ("left", "right") for option, _ in found):
        found += _fallbacks(ctx, met, a, b, cache, exhaustive)
    if not found and over_roofs and apart(ctx, a2, b2):
        over = _over_everything(ctx, a, b, cache) or _through_gates(ctx, a, b, cache)
        if over is not None:
            found.append(("top", over))
    if not found:
        raise PlanningError(
            f"no collision-free connection from ({a[0]:.1f}, {a[1]:.1f}) to ({b[0]:.1f}, "
            f"{b[1]:.1f}) m: not around (free space split) and not over (H_max "
            f"{ctx.h_max:g} m); enlarge the area, raise --hmax or reduce --dsafe"
        )
    costed = tuple((option, _length(points)) for option, points in found)
    best = min(range(len(found)), key=lambda i: costed[i][1])
    return _result(found[best][1], found[best][0], costed)


def _fallbacks(
    ctx: GraphContext,
    met: np.ndarray,
    a: Point3,
    b: Point3,
    cache: SearchCache,
    exhaustive: bool,
) -> list[tuple[Option, tuple[Point3, ...]]]:
    """Where neither side option is valid: the visibility path (round the one cluster met, else
    through the whole free space) and, when several clusters are met, "top over everything"."""
    found: list[tuple[Option, tuple[Point3, ...]]] = []
    visibility = None
    # Between a pocket flown into over the roofs and the rest there is no way round.
    if not apart(ctx, a[:2], b[:2]):
        visibility = _around_cluster(ctx, int(met[0]), a, b, cache) if len(met) == 1 else None
        if visibility is None:
            visibility = _visibility_route(ctx, a, b)
    if visibility is not None:
        found.append(("visibility", visibility))
    if len(met) > 1 and ctx.problem.vehicle.roof_crossing:
        tallest = float(np.max(ctx.tops[met])) + ctx.d_safe
        level = max(altitude_clear(ctx.obstacles, a, b), tallest) + CLIMB_MARGIN_M
        shortest = _length(visibility) if visibility is not None else math.inf
        if exhaustive or _top_bound(a, b, level) < shortest:
            top = _top_route(ctx, met, a, b, level)
            if top is not None:
                found.append(("top", top))
    return found


def _over_everything(
    ctx: GraphContext, a: Point3, b: Point3, cache: SearchCache
) -> tuple[Point3, ...] | None:
    """A pocket's way out (or in) where the straight top route leaves the flight boundary (a
    concave AOI): climb in place at a, follow the shortest path inside the flight boundary at
    the lowest level clear of every obstacle along it (+ :data:`CLIMB_MARGIN_M`), descend in
    place at b; None above H_max, or if it breaks the clearance rule as flown."""
    if cache.boundary is None:
        cache.boundary = free_space(ctx.boundary)
    corners = connect(cache.boundary, a[:2], b[:2])
    if len(corners) < 2:
        return None
    level = max(altitude_clear(ctx.obstacles, p, q) for p, q in zip(corners, corners[1:]))
    level = max(level + CLIMB_MARGIN_M, a[2], b[2])
    if not math.isfinite(level) or level > ctx.h_max + 1e-9:
        return None
    points = without_repeats((a, *_lift(corners, level, level), b))
    vehicle = ctx.problem.vehicle
    radius = spacing_radius(vehicle)
    if not all(spaced(p, q, radius) for p, q in zip(points, points[1:])):
        return None
    flown = flown_profile(points, *slopes(vehicle), True)
    return points if is_clear(ctx.obstacles, flown) else None


def _through_gates(
    ctx: GraphContext, a: Point3, b: Point3, cache: SearchCache
) -> tuple[Point3, ...] | None:
    """A connection into or out of a pocket (or from one to another) whose straight top route
    does not fly: inside the pocket to its gate, over the roofs at the gate (:func:`_over_gate`)
    to the flight space connected to home, the ordinary connection there (to the other
    pocket's gate and over it), each part as :func:`plan_connection` plans it; the whole route
    checked as flown. None when a part fails or a and b are in the same part."""
    za, zb = a[2], b[2]
    exit_gate, entry_gate = gate_of(ctx, a[:2]), gate_of(ctx, b[:2])
    if exit_gate is entry_gate:
        return None
    stops: list[tuple[Point3, bool]] = [(a, False)]  # (point, reached from the last over roofs)
    if exit_gate is not None:
        stops += [((*exit_gate.inside, za), False), ((*exit_gate.outside, za), True)]
    if entry_gate is not None:
        stops += [((*entry_gate.outside, zb), False), ((*entry_gate.inside, zb), True)]
    stops.append((b, False))
    points: list[Point3] = [a]
    for (p, _), (q, over) in zip(stops, stops[1:]):
        p, q = _p3(p), _p3(q)
        leg = _over_gate(ctx, p, q) if over else _within_part(ctx, p, q, cache)
        if leg is None:
            return None
        points += leg[1:]
    route = without_repeats(tuple(points))
    vehicle = ctx.problem.vehicle
    flown = flown_profile(route, *slopes(vehicle), not vehicle.is_fixed_wing)
    return route if is_clear(ctx.obstacles, flown) else None


def _within_part(
    ctx: GraphContext, a: Point3, b: Point3, cache: SearchCache
) -> tuple[Point3, ...] | None:
    """The ordinary connection between two points of one part of the flight space (None when
    they are in two, or it fails)."""
    if apart(ctx, a[:2], b[:2]):
        return None
    try:
        return plan_connection(ctx, a, b, exhaustive=False, cache=cache).points
    except PlanningError:
        return None


def _over_gate(ctx: GraphContext, a: Point3, b: Point3) -> tuple[Point3, ...] | None:
    """The top route across a pocket's gate: over the clusters the gate crosses, at the tallest
    one's top + D_safe (or higher where lower obstacles along it ask) + the climb margin."""
    met = _met_clusters(ctx, a[:2], b[:2])
    if len(met) == 0:
        return (a, b) if _flat_clear(ctx, ((a, b),)) else None
    tallest = float(np.max(ctx.tops[met])) + ctx.d_safe
    level = max(altitude_clear(ctx.obstacles, a, b), tallest) + CLIMB_MARGIN_M
    return _top_route(ctx, met, a, b, level)


def _top_bound(a: Point3, b: Point3, level: float) -> float:
    """A lower bound on the length of any route a → up to ``level`` → b: its horizontal parts add
    up to at least |ab| and its vertical ones to the climb plus the descent (Minkowski)."""
    climb = max(0.0, level - a[2]) + max(0.0, level - b[2])
    return math.hypot(math.dist(a[:2], b[:2]), climb)


def _result(points: tuple[Point3, ...], option: Option, costed) -> Connection:
    top = max(p[2] for p in points)
    climb = max(0.0, top - max(points[0][2], points[-1][2]))
    return Connection(points, option, _length(points), climb, costed)


def _deep_inside(ctx: GraphContext, k: int, a2: XY, b2: XY) -> bool:
    """Whether a or b lies in cluster ``k``'s hull farther than :data:`_DEEP_M` from its ring:
    then :func:`_side_routes` has none (its routes start and end on the ring), known without
    building the hull of the hull and a, b. Half of a dense city's blocked connections start or
    end in a cluster's concave bay."""
    core = ctx.cores[k]
    return bool(shapely.contains_xy(core, *a2) or shapely.contains_xy(core, *b2))


def _side_routes(hull: BaseGeometry, a2: XY, b2: XY) -> list[tuple[Option, list[XY]]]:
    """The taut paths a → b around the convex ``hull``: (``"left"``, …) passes it on the left of
    the directed line a→b, (``"right"``, …) on the right. Empty when a or b is inside the hull.

    Both are chains of the convex hull of the cluster's hull and {a, b}: a and b lie on its ring
    exactly when they are outside the hull, and the two arcs between them are the two detours.
    """
    if not isinstance(hull, Polygon) or hull.is_empty:
        return []
    corners = shapely.get_coordinates(hull.exterior)[:-1]
    # The hull of a line through the points is the hull of the points (GEOS takes the unique
    # coordinates of any geometry), and a line is much cheaper to build than a multipoint.
    combined = shapely.convex_hull(shapely.linestrings(np.vstack([corners, [a2, b2]])))
    if not isinstance(combined, Polygon):
        return []
    closed = shapely.get_coordinates(combined)
    if not shapely.is_ccw(combined.exterior):  # what orient(combined, 1.0) would reverse
        closed = closed[::-1]
    ring = list(map(tuple, closed[:-1].tolist()))
    ia = _insert_on_ring(ring, a2)
    if ia is None:
        return []
    ib = _insert_on_ring(ring, b2)
    if ib is None:
        return []
    ia = ring.index(a2)  # insertion of b may have shifted a
    n = len(ring)
    ccw = [ring[(ia + i) % n] for i in range((ib - ia) % n + 1)]
    cw = [ring[(ia - i) % n] for i in range((ia - ib) % n + 1)]
    # Walking a counter-clockwise ring the hull is on the left: from a to b the CCW arc is the
    # detour on the right of a→b.
    return [("left", cw), ("right", ccw)]


def _insert_on_ring(ring: list[XY], p: XY) -> int | None:
    """Index of ``p`` in ``ring`` (snapping a vertex to p, or inserting p into the edge it lies
    on); None when p is not on the ring (inside the hull).

    Plain floats: a hull ring has a few dozen vertices, fewer than numpy's per-call overhead
    pays for."""
    try:  # a vertex of the ring (a and b are, where outside the hull and not on an edge)
        return ring.index(p)  # as the nearest-vertex search below would find it: at 0 m
    except ValueError:
        pass
    px, py = p
    nearest, best = 0, math.inf
    for i, (x, y) in enumerate(ring):
        d = math.hypot(x - px, y - py)
        if d < best:
            nearest, best = i, d
    if best <= _ON_RING_M:
        ring[nearest] = p
        return nearest
    n = len(ring)
    edge, best = 0, math.inf
    for j in range(n):  # distance from p to edge j -> j + 1 (the closing edge included)
        ax, ay = ring[j]
        bx, by = ring[j + 1] if j + 1 < n else ring[0]
        dx, dy = bx - ax, by - ay
        wx, wy = px - ax, py - ay
        t = min(max((wx * dx + wy * dy) / max(dx * dx + dy * dy, 1e-300), 0.0), 1.0)
        d = math.hypot(wx - t * dx, wy - t * dy)
        if d < best:
            edge, best = j, d
    if best > _ON_RING_M:
        return None
    ring.insert(edge + 1, p)
    return edge + 1


def _top_route(
    ctx: GraphContext, met: np.ndarray, a: Point3, b: Point3, level: float
) -> tuple[Point3, ...] | None:
    """a → climb → over the clusters ``met`` at ``level`` → descend → b, or None if not allowed.

    c and d are the first entry into and last exit from the met clusters along a→b (Eq. 8's
    intermediate points); before c and after d the route is in free space horizontally. The
    climb is at most the vehicle's climb slope (:func:`.flown.slopes`) and done by c, the
    descent at most its sink slope and begun after d (:func:`_climbs`); the route is checked as
    flown (:func:`.flown.flown_profile`), its waypoints the acceptance radius apart (multirotor).
    """
    if not math.isfinite(level) or level > ctx.h_max + 1e-9:
        return None
    a2, b2 = a[:2], b[:2]
    line = LineString([a2, b2])
    if not ctx.boundary.covers(line):
        return None
    crossed = shapely.get_coordinates(shapely.intersection(ctx.clusters[met], line))
    if len(crossed) == 0:
        return None
    u = np.subtract(b2, a2)
    t = (crossed - a2) @ u / float(u @ u)
    tc, td = float(np.clip(t.min(), 0.0, 1.0)), float(np.clip(t.max(), 0.0, 1.0))

    def at(s: float, z: float) -> Point3:
        return (float(a2[0] + s * u[0]), float(a2[1] + s * u[1]), float(z))

    vehicle = ctx.problem.vehicle
    in_place = not vehicle.is_fixed_wing
    # At survey altitude a → c and d → b must stay in the free space; where one does not (an
    # end in a narrow pocket, the line leaving it before the walls), a multirotor climbs
    # (descends) there in place, the whole way.
    free_a, free_b = is_free(ctx.space, a2, at(tc, 0)[:2]), is_free(ctx.space, at(td, 0)[:2], b2)
    if not ((free_a and free_b) or in_place):
        return None
    climb, sink = slopes(vehicle)
    radius = spacing_radius(vehicle)
    span = float(np.hypot(*u))
    ups = (
        _climbs(a, lambda s, z: at(s / span, z), tc * span, level, climb, radius, in_place)
        if free_a else [[(a[0], a[1], float(level))]]
    )  # fmt: skip
    downs = (
        _climbs(b, lambda s, z: at(1 - s / span, z), (1 - td) * span, level, sink, radius,
                in_place)
        if free_b else [[(b[0], b[1], float(level))]]
    )  # fmt: skip
    for up in ups:
        for down in downs:
            points = without_repeats((a, *up, *down[::-1], b))
            if all(spaced(p, q, radius) for p, q in zip(points, points[1:])) and is_clear(
                ctx.obstacles, flown_profile(points, climb, sink, in_place)
            ):
                return points
    return None


def _climbs(
    end: Point3,
    along: Callable[[float, float], Point3],
    run: float,
    level: float,
    slope: float,
    radius: float,
    in_place: bool,
) -> list[list[Point3]]:
    """Ways up from ``end`` to ``level`` within ``run`` metres (``along(s, z)``: the point s
    metres from end towards the cluster), each the points after end up to the first at
    ``level``, best first: a climb ending at the cluster's zone (the gentlest), one at the full
    ``slope`` (level soonest: clear of lower obstacles on the way), and where neither fits (or
    clears) and the vehicle can (``in_place``), a climb in place, partly or all the way. A
    descent is the same walked backwards from the other end. Slanted climbs shorter than
    ``radius`` (the acceptance radius) are not offered."""
    level = float(level)
    rise = level - end[2]
    out: list[list[Point3]] = []
    if rise <= 0:
        return [[]]
    steepest = rise / slope if slope > 0 else math.inf
    for s in (run, steepest):
        if steepest <= s <= run and s >= radius:
            out.append([along(s, level)])
    if in_place:
        partial = level - slope * run
        if end[2] < partial < level and run >= radius:
            out.append([(end[0], end[1], float(partial)), along(run, level)])
        out.append([(end[0], end[1], level)])
    return out
