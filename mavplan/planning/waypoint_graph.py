"""Connections between consecutive sweeps (paper §3.6, Algorithm 1, Eq. 7–8), in 3D.

Algorithm 1 joins the end of each sweep to the start of the next. When the straight connection
C_i meets an obstacle, three avoidance options are costed and the cheapest is flown (Eq. 7)::

    AOA = min{d_left, d_right, d_top},    d = |a c| + |c d| + |d b|   (Eq. 8)

where c and d are the two intermediate points of each option. Here, for one obstacle *cluster*
(a connected component of the D_safe-enlarged keep-out union, :mod:`.free_space`):

* **left / right**: the taut path from a to b around the cluster's convex hull on that side of the
  directed line a→b — the two tangent points and the hull chain between them (Eq. 8's two
  intermediate points, generalised to polygons). Flown at survey altitude.
* **top**: climb over it. c and d are where the straight segment enters and leaves the enlarged
  cluster; over them the vehicle flies at the cluster's top + D_safe + :data:`CLIMB_MARGIN_M`,
  which must not exceed H_max. The climb a → (c, h) and the descent (d, h) → b are slanted 3D
  legs no steeper than the vehicle climbs and sinks at cruise speed (climb rate / speed), and
  their length (vertical part included) counts in d_top. The climb is complete by c, i.e.
  before the D_safe zone, and the descent begins after d; where that does not fit (or a slanted
  leg still breaks the clearance rule), the climb ends sooner at the full slope, and a
  multirotor climbs (descends) in place, partly or all the way; a fixed wing has no way over.
  The route is checked as flown (:func:`.flown.flown_profile`).

An option is valid only if its path stays in the 2D free space where it flies at survey altitude,
inside the flight boundary everywhere, and breaks the clearance rule
(:mod:`.clearance`) nowhere. When no side option exists or is valid (an endpoint inside the hull,
or the detour hits another cluster or the boundary), the visibility shortest path
(:func:`.connect.connect`) stands in for left and right. When several clusters block the segment,
the candidates are that visibility path and "top over everything": the straight line at
max(:func:`.clearance.altitude_clear`, tallest blocking cluster + D_safe) + margin.

A climbing connection is still a ``"connection"`` :class:`~mavplan.model.Leg`: its points simply
have varying z. :class:`Connection` records which option was taken so metrics and previews can
count and show climbs (:func:`option_counts`).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Literal

import numpy as np
import shapely
from shapely import STRtree
from shapely.geometry import LineString, Polygon
from shapely.geometry.base import BaseGeometry

from ..errors import PlanningError
from ..model import Leg, Point3, Sweep
from .clearance import ObstacleSet, altitude_clear, is_clear, segments_clear
from .connect import (
    FreeSpace,
    TangentGraph,
    connect,
    free_space,
    is_free,
    reusable_graph,
    segments_free,
    tolerant_region,
)
from .flown import flown_profile, slopes
from .free_space import FreeSpaceModel, extract_free_space
from .problem import Problem
from .spacing import spaced, spacing_radius

XY = tuple[float, float]
Option = Literal["straight", "left", "right", "top", "visibility"]
OPTIONS: tuple[Option, ...] = ("straight", "left", "right", "top", "visibility")

# Flown this far above top + D_safe when climbing over (altimeter noise, the rule is strict).
CLIMB_MARGIN_M = 0.5
# A segment must run inside a cluster longer than this to count as blocked by it (not touching).
_MEETS_M = 1e-6
# Points closer than this are the same point when locating a and b on a hull ring.
_ON_RING_M = 1e-6
# A point this far inside a hull's ring is surely not on it (1000 x _ON_RING_M: rounding in
# the two distance computations cannot tell them apart).
_DEEP_M = 1e-3
# Rounds of adding the clusters a route around some clusters runs into (see _around_cluster).
_AROUND_TRIES = 6


@dataclass(frozen=True, eq=False)
class GraphContext:
    """What every connection of one plan needs, built once by :func:`graph_context`.

    ``clusters[k]`` is an enlarged keep-out cluster, ``hulls[k]`` its convex hull and ``tops[k]``
    the height of its tallest member (inf when it holds a no-fly zone or an AOI hole).
    """

    problem: Problem
    space: FreeSpace
    obstacles: ObstacleSet
    clusters: np.ndarray
    hulls: np.ndarray
    tops: np.ndarray
    tree: STRtree
    boundary: BaseGeometry
    altitude: float
    d_safe: float
    h_max: float
    # The flight space grown by the tolerance, prepared: routes are tested against it whole.
    tolerant: BaseGeometry
    # Hull k shrunk by _DEEP_M, prepared (:func:`_deep_inside`).
    cores: np.ndarray


Pair = tuple[Point3, Point3]


@dataclass(frozen=True, eq=False)
class StraightTests:
    """The straight connections of many (a, b) pairs tested in one vectorised pass before they
    are planned (:func:`prepare_straight`): most connections of a survey join neighbouring sweeps
    and are straight, so :func:`plan_connection` then only works on the blocked ones.

    ``clear[(a, b)]`` says whether the straight line is flown; ``met[(a, b)]``, for a blocked
    one, which clusters it runs through. A pair not listed is tested when it is planned.
    """

    clear: Mapping[Pair, bool] = field(default_factory=lambda: MappingProxyType({}))
    met: Mapping[Pair, np.ndarray] = field(default_factory=lambda: MappingProxyType({}))


@dataclass(eq=False)
class SearchCache:
    """What the visibility search builds when it first needs it, kept for the other connections
    of the same plan: each one-cluster free space with its tangent visibility graph
    (:func:`_around_cluster`; on a dense map the same clusters are met connection after
    connection).

    Which clusters a plan needs is decided by the search itself, so this part cannot be prepared
    up front: it is an explicit cache the caller creates for one plan and passes in, not state
    of the frozen :class:`GraphContext`. A fresh cache gives the same connections.
    """

    cluster_spaces: dict[int, tuple[FreeSpace, TangentGraph | None]] = field(default_factory=dict)


@dataclass(frozen=True)
class Connection:
    """One sweep-to-sweep connection: the 3D polyline flown and the option of Eq. 7 it is.

    ``length`` is its 3D length (Eq. 8 for left/right/top), ``climb`` how far its highest point
    is above the higher endpoint (0 unless ``option == "top"``), and ``candidates`` every valid
    option that was costed, with its length, in evaluation order.
    """

    points: tuple[Point3, ...]
    option: Option
    length: float
    climb: float
    candidates: tuple[tuple[Option, float], ...] = ()

    def leg(self) -> Leg:
        """As a path leg (kind ``"connection"`` whatever the option; z varies when climbing)."""
        return Leg(self.points, "connection")


def graph_context(
    problem: Problem,
    free_space_2d: FreeSpace,
    obstacles: ObstacleSet,
    model: FreeSpaceModel | None = None,
) -> GraphContext:
    """Prepare connection queries for ``problem``.

    ``free_space_2d`` is the flight region at survey altitude (``connect.free_space(model.flight)``)
    and ``obstacles`` every obstacle for the clearance rule (``clearance.obstacle_set(
    clearance.problem_obstacles(problem), d_safe)``). ``model`` is the plan's free-space model
    (computed here when not given); its clusters are the blocking obstacles of
    :meth:`Problem.blocking_obstacles` and the AOI holes, enlarged by D_safe and clustered.
    """
    if model is None:
        model = extract_free_space(problem)
    clusters = np.empty(len(model.clusters), dtype=object)
    for i, c in enumerate(model.clusters):
        clusters[i] = c
    holes = [Polygon(ring) for ring in problem.area.interiors]
    blocking = problem.blocking_obstacles()
    members = np.empty(len(holes) + len(blocking), dtype=object)
    for i, fp in enumerate([*holes, *(o.footprint for o in blocking)]):
        members[i] = fp
    member_height = np.array([math.inf] * len(holes) + [o.height for o in blocking], float)
    tree = STRtree(clusters)
    tops = np.full(len(clusters), -math.inf)
    if len(members):
        member, cluster = tree.query(members, predicate="intersects")
        np.maximum.at(tops, cluster, member_height[member])
    tops[np.isneginf(tops)] = math.inf  # a cluster whose members were not found: never overfly
    hulls = shapely.convex_hull(clusters) if len(clusters) else np.empty(0, dtype=object)
    cores = shapely.buffer(hulls, -_DEEP_M, join_style="mitre")
    shapely.prepare(cores)
    shapely.prepare(clusters)
    boundary = model.boundary.buffer(_ON_RING_M)
    shapely.prepare(boundary)
    return GraphContext(
        problem=problem,
        space=free_space_2d,
        obstacles=obstacles,
        clusters=clusters,
        hulls=hulls,
        tops=tops,
        tree=tree,
        boundary=boundary,
        altitude=problem.altitude,
        d_safe=problem.vehicle.d_safe,
        h_max=problem.vehicle.h_max,
        tolerant=tolerant_region(free_space_2d),
        cores=cores,
    )


def connection(
    ctx: GraphContext,
    a: Point3,
    b: Point3,
    straight: StraightTests | None = None,
    cache: SearchCache | None = None,
) -> tuple[Point3, ...]:
    """The 3D polyline from sweep end ``a`` to sweep start ``b`` (both at survey altitude). See
    :func:`plan_connection`."""
    return plan_connection(ctx, a, b, exhaustive=False, straight=straight, cache=cache).points


def prepare_straight(ctx: GraphContext, pairs: Sequence[Pair]) -> StraightTests:
    """The straight connections of ``pairs`` tested in one vectorised pass.

    Parameters
    ----------
    ctx : the plan's waypoint-graph context.
    pairs : (a, b) connections about to be planned, at survey altitude.

    Returns
    -------
    The tests, for :func:`plan_connection`'s ``straight``.

    Examples
    --------
    >>> tests = prepare_straight(ctx, [((0, 0, 60), (10, 0, 60))])  # doctest: +SKIP
    >>> dict(tests.clear)  # doctest: +SKIP
    {((0.0, 0.0, 60.0), (10.0, 0.0, 60.0)): True}
    """
    pairs = [(_p3(a), _p3(b)) for a, b in pairs]
    pairs = [(a, b) for a, b in pairs if a[:2] != b[:2]]
    if not pairs:
        return StraightTests()
    ends = np.asarray(pairs, float)  # (n, 2, 3)
    lines = shapely.linestrings(ends[:, :, :2])
    ok = segments_free(ctx.space, lines)
    rows = np.flatnonzero(ok)
    ok[rows] = segments_clear(ctx.obstacles, ends[rows, 0], ends[rows, 1])
    clear = dict(zip(pairs, ok.tolist()))
    met: dict[Pair, np.ndarray] = {}
    blocked = np.flatnonzero(~ok)
    if len(blocked):
        for k, hit in zip(blocked.tolist(), _met_clusters_many(ctx, lines[blocked])):
            met[pairs[k]] = hit
    return StraightTests(MappingProxyType(clear), MappingProxyType(met))


@dataclass(frozen=True)
class WaypointGraph:
    """The paper's connections (Algorithm 1, Eq. 7–8) as the path stage asks for them: prepared
    for the pairs about to be connected (:func:`prepare_straight`), with one
    :class:`SearchCache` for the plan.

    Examples
    --------
    >>> connector = WaypointGraph(ctx).prepare(pairs)  # doctest: +SKIP
    >>> route = connector(a, b)  # doctest: +SKIP
    """

    context: GraphContext

    def prepare(self, pairs: Sequence[tuple[XY, XY]]) -> Callable[[Point3, Point3], tuple]:
        """A connector for the plan's connections, its straight lines ``pairs`` tested first."""
        z = self.context.altitude
        tests = prepare_straight(self.context, [((*a, z), (*b, z)) for a, b in pairs])
        cache = SearchCache()

        def connector(a: Point3, b: Point3) -> tuple[Point3, ...]:
            return connection(self.context, a, b, tests, cache)

        return connector


def waypoint_graph(ctx: GraphContext, sweeps: Sequence[Sweep]) -> tuple[Connection, ...]:
    """Algorithm 1 over sweeps already in visiting order: the connection from each sweep's end to
    the next one's start."""
    cache = SearchCache()
    return tuple(plan_connection(ctx, s.b, t.a, cache=cache) for s, t in zip(sweeps, sweeps[1:]))


def option_counts(connections: Iterable[Connection]) -> dict[Option, int]:
    """How many connections took each option (every option listed, zeros included)."""
    counted = Counter(c.option for c in connections)
    return {option: counted.get(option, 0) for option in OPTIONS}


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
    if len(met) == 1:
        k = int(met[0])
        sides = [] if _deep_inside(ctx, k, a2, b2) else [
            (option, _lift(route, a[2], b[2]), route)
            for option, route in _side_routes(ctx.hulls[k], a2, b2)
        ]
        if not exhaustive:  # shortest first (stable: left before right on a tie)
            sides.sort(key=lambda side: _length(side[1]))
        for option, points, route in sides:
            if _flat_route_ok(ctx, route, points):
                found.append((option, points))
                if not exhaustive:
                    break
        level = ctx.tops[k] + ctx.d_safe + CLIMB_MARGIN_M
        shortest = _length(found[0][1]) if found else math.inf
        if exhaustive or _top_bound(a, b, level) < shortest:
            top = _top_route(ctx, met, a, b, level)
            if top is not None and (exhaustive or _length(top) < shortest):
                found.append(("top", top))
    if not any(option in ("left", "right") for option, _ in found):
        visibility = _around_cluster(ctx, int(met[0]), a, b, cache) if len(met) == 1 else None
        if visibility is None:
            visibility = _visibility_route(ctx, a, b)
        if visibility is not None:
            found.append(("visibility", visibility))
        if len(met) > 1:
            tallest = float(np.max(ctx.tops[met])) + ctx.d_safe
            level = max(altitude_clear(ctx.obstacles, a, b), tallest) + CLIMB_MARGIN_M
            shortest = _length(visibility) if visibility is not None else math.inf
            if exhaustive or _top_bound(a, b, level) < shortest:
                top = _top_route(ctx, met, a, b, level)
                if top is not None:
                    found.append(("top", top))
    if not found:
        raise PlanningError(
            f"no collision-free connection from ({a[0]:.1f}, {a[1]:.1f}) to ({b[0]:.1f}, "
            f"{b[1]:.1f}) m: not around (free space split) and not over (H_max "
            f"{ctx.h_max:g} m); enlarge the area, raise --hmax or reduce --dsafe"
        )
    costed = tuple((option, _length(points)) for option, points in found)
    best = min(range(len(found)), key=lambda i: costed[i][1])
    return _result(found[best][1], found[best][0], costed)


def _top_bound(a: Point3, b: Point3, level: float) -> float:
    """A lower bound on the length of any route a → up to ``level`` → b: its horizontal parts add
    up to at least |ab| and its vertical ones to the climb plus the descent (Minkowski)."""
    climb = max(0.0, level - a[2]) + max(0.0, level - b[2])
    return math.hypot(math.dist(a[:2], b[:2]), climb)


def _result(points: tuple[Point3, ...], option: Option, costed) -> Connection:
    top = max(p[2] for p in points)
    climb = max(0.0, top - max(points[0][2], points[-1][2]))
    return Connection(points, option, _length(points), climb, costed)


def _met_clusters(ctx: GraphContext, *route: XY) -> np.ndarray:
    """Indices of the clusters the open polyline through ``route`` runs through (not merely
    touches)."""
    return _met_clusters_many(ctx, np.asarray([LineString(route)], dtype=object))[0]


def _met_clusters_many(ctx: GraphContext, lines: np.ndarray) -> list[np.ndarray]:
    """:func:`_met_clusters` of many polylines in one vectorised pass (the tree's bulk query
    lists each line's hits in the order its single query does: checked on 1664 pairs)."""
    line_ix, hit = ctx.tree.query(lines, predicate="intersects")
    inside = shapely.length(shapely.intersection(ctx.clusters[hit], lines[line_ix])) > _MEETS_M
    line_ix, hit = line_ix[inside], hit[inside]
    bounds = np.searchsorted(line_ix, np.arange(len(lines) + 1))  # bulk results are by line
    return [hit[bounds[r] : bounds[r + 1]] for r in range(len(lines))]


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


def _flat_route_ok(ctx: GraphContext, route: list[XY], points: tuple[Point3, ...]) -> bool:
    """A survey-altitude route: in the 2D free space (hence clear by the rule, see
    :func:`_flat_clear`)."""
    if len(route) < 2:
        return False
    if not bool(shapely.covers(ctx.tolerant, LineString(route))):
        return False
    return _flat_clear(ctx, (points,))


def _flat_clear(ctx: GraphContext, routes: Iterable[Sequence[Point3]]) -> bool:
    """Clearance of routes at survey altitude that lie in the 2D flight space: true by
    construction, so not tested again. The flight space excludes the D_safe zone (enlarged for
    chord error) of every obstacle whose top + D_safe is above the survey altitude, and the rule
    protects no other (a lower roof is D_safe below the vehicle); routes that climb are tested
    as they are planned, and :func:`.path_search.assemble_plan` checks every finished path."""
    return all(all(p[2] == ctx.altitude for p in route) or is_clear(ctx.obstacles, route)
               for route in routes)  # fmt: skip


def _visibility_route(ctx: GraphContext, a: Point3, b: Point3) -> tuple[Point3, ...] | None:
    """The shortest path in the 2D free space (:func:`.connect.connect`), if clear in 3D."""
    try:
        route = connect(ctx.space, a[:2], b[:2])
    except PlanningError:
        return None
    points = _lift(route, a[2], b[2])
    return points if _flat_clear(ctx, (points,)) else None


def _around_cluster(
    ctx: GraphContext, k: int, a: Point3, b: Point3, cache: SearchCache
) -> tuple[Point3, ...] | None:
    """The visibility shortest path when cluster ``k`` is the only one in the way, found around
    that cluster alone and, while that path runs into other clusters, around those too (up to
    :data:`_AROUND_TRIES` rounds); None when that does not settle (then the full search decides).

    The region "boundary box minus some clusters" contains the whole free space, so its shortest
    path, when it lies in the free space, is the free space's shortest path too: the same length
    as :func:`_visibility_route` finds, from the corners of a few clusters instead of a window
    of the city's. The one-cluster regions are kept, with their tangent visibility graph
    (:func:`.connect.tangent_graph`): on a dense map the same clusters are met by
    connection after connection, and a query then tests visibility from its two ends only.
    """
    around = [k]
    for _ in range(_AROUND_TRIES):
        if len(around) == 1:
            space, graph = _cluster_space(ctx, k, cache)
        else:
            space = _space_around(ctx, around)
            graph = reusable_graph(space)
        bound = math.inf
        if len(around) == 1:
            # Walking the cluster's ring from a's nearest point to b's, the shorter way round,
            # is a free path of the region: no shortest path is longer, so the search need not
            # look farther.
            ring = ctx.clusters[k].exterior
            ends = shapely.points([a[:2], b[:2]])
            (at_a, at_b), (off_a, off_b) = (shapely.line_locate_point(ring, ends).tolist(),
                                            shapely.distance(ring, ends).tolist())  # fmt: skip
            along = abs(at_a - at_b)
            bound = min(along, ring.length - along) + off_a + off_b + 1e-3
        try:
            # No endpoint tests: the region contains the free space, where a and b are (from
            # a point in an obstacle, nothing is visible: no path, as with the tests).
            route = connect(space, a[:2], b[:2], window=False, bound=bound, graph=graph,
                            ends_free=True)  # fmt: skip
        except PlanningError:
            return None
        points = _lift(route, a[2], b[2])
        if _flat_route_ok(ctx, route, points):
            return points
        new = [int(j) for j in _met_clusters(ctx, *route) if j not in around]
        if not new:  # blocked by something else (the boundary, the 3D rule): no more to add
            return None
        around += new
    return None


def _space_around(ctx: GraphContext, clusters: Sequence[int]) -> FreeSpace:
    """The flight boundary's box (1 m larger) with ``clusters`` as its only holes."""
    x0, y0, x1, y1 = ctx.boundary.bounds
    shell = shapely.box(x0 - 1.0, y0 - 1.0, x1 + 1.0, y1 + 1.0)
    blocked = shapely.union_all([Polygon(ctx.clusters[j].exterior) for j in clusters])
    return free_space(shell.difference(blocked))


def _cluster_space(
    ctx: GraphContext, k: int, cache: SearchCache
) -> tuple[FreeSpace, TangentGraph | None]:
    """:func:`_space_around` cluster ``k`` alone, with its :func:`.connect.reusable_graph`, kept
    in ``cache``: met again and again."""
    found = cache.cluster_spaces.get(k)
    if found is None:
        space = _space_around(ctx, [k])
        found = cache.cluster_spaces[k] = (space, reusable_graph(space))
    return found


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

    if not (is_free(ctx.space, a2, at(tc, 0)[:2]) and is_free(ctx.space, at(td, 0)[:2], b2)):
        return None
    vehicle = ctx.problem.vehicle
    climb, sink = slopes(vehicle)
    in_place = not vehicle.is_fixed_wing
    radius = spacing_radius(vehicle)
    span = float(np.hypot(*u))
    ups = _climbs(a, lambda s, z: at(s / span, z), tc * span, level, climb, radius, in_place)
    downs = _climbs(b, lambda s, z: at(1 - s / span, z), (1 - td) * span, level, sink, radius,
                    in_place)  # fmt: skip
    for up in ups:
        for down in downs:
            points = _dedupe((a, *up, *down[::-1], b))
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


def _lift(route: Sequence[XY], za: float, zb: float) -> tuple[Point3, ...]:
    """A 2D route as 3D points, z going linearly from za to zb with distance flown."""
    xy = [(float(p[0]), float(p[1])) for p in route]
    if za == zb:  # the usual case: a connection at survey altitude
        return tuple((x, y, float(za)) for x, y in xy)
    run = [0.0]
    for p, q in zip(xy, xy[1:]):
        run.append(run[-1] + math.hypot(q[0] - p[0], q[1] - p[1]))
    total = run[-1]
    return tuple((x, y, float(za + (r / total if total > 0 else 0.0) * (zb - za)))
                 for (x, y), r in zip(xy, run))  # fmt: skip


def _dedupe(points: Sequence[Point3]) -> tuple[Point3, ...]:
    out = [points[0]]
    for p in points[1:]:
        if p != out[-1]:
            out.append(p)
    return tuple(out)


def _length(points: Sequence[Point3]) -> float:
    return float(sum(math.dist(p, q) for p, q in zip(points, points[1:])))


def _p3(p: Sequence[float]) -> Point3:
    return (float(p[0]), float(p[1]), float(p[2]))
