"""The visibility fallback of Algorithm 1: the shortest path round the clusters in the way
(:func:`.visibility.connect`), searched round one cluster alone where that suffices."""

from __future__ import annotations

import math
from collections.abc import Sequence

import shapely
from shapely.geometry import Polygon

from ...errors import PlanningError
from ...model import Point3
from .base import _lift
from .context import GraphContext, SearchCache, _met_clusters
from .routes import _flat_clear, _flat_route_ok
from .visibility import (
    FreeSpace,
    TangentGraph,
    connect,
    free_space,
    reusable_graph,
)

# Rounds of adding the clusters a route around some clusters runs into (see _around_cluster).
_AROUND_TRIES = 6


def _visibility_route(ctx: GraphContext, a: Point3, b: Point3) -> tuple[Point3, ...] | None:
    """The shortest path in the 2D free space (:func:`.visibility.connect`), if clear in 3D."""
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
    (:func:`.visibility.tangent_graph`): on a dense map the same clusters are met by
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
    """:func:`_space_around` cluster ``k`` alone, with its :func:`.visibility.reusable_graph`, kept
    in ``cache``: met again and again."""
    found = cache.cluster_spaces.get(k)
    if found is None:
        space = _space_around(ctx, [k])
        found = cache.cluster_spaces[k] = (space, reusable_graph(space))
    return found
