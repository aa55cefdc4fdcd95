"""What every connection of one plan needs (:class:`GraphContext`, built by :func:`graph_context`),
the straight-line tests prepared for a path's pairs (:class:`StraightTests`) and the cache of
what the search builds on demand (:class:`SearchCache`)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np
import shapely
from shapely import STRtree
from shapely.geometry import LineString, Polygon
from shapely.geometry.base import BaseGeometry

from ..clearance import ObstacleSet, segments_clear
from ..free_space import FreeSpaceModel, PocketGate, extract_free_space
from ..problem import Problem, polygons_of
from .base import XY, Pair, _p3
from .visibility import (
    FreeSpace,
    TangentGraph,
    segments_free,
    tolerant_region,
)

# A segment must run inside a cluster longer than this to count as blocked by it (not touching).
_MEETS_M = 1e-6

# Points closer than this are the same point when locating a and b on a hull ring.
_ON_RING_M = 1e-6

# A point this far inside a hull's ring is surely not on it (1000 x _ON_RING_M: rounding in
# the two distance computations cannot tell them apart).
_DEEP_M = 1e-3

# A point this close to a part of the flight space is in it (the visibility tolerance).
_PART_M = 1e-3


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
    # The flight space's parts, prepared, when it has several (pockets flown into over the
    # roofs, FreeSpaceModel.over_roofs): no path at survey altitude joins two of them.
    parts: np.ndarray = field(default_factory=lambda: np.empty(0, dtype=object))
    # Each pocket's gate (FreeSpaceModel.gates): where a connection into or out of it crosses
    # the roofs when the straight top route does not fly.
    gates: tuple[PocketGate, ...] = ()


def apart(ctx: GraphContext, a2: XY, b2: XY) -> bool:
    """Whether ``a2`` and ``b2`` lie in different parts of the flight space (then only a
    climb over the roofs joins them).

    Examples
    --------
    >>> apart(ctx, (0.0, 0.0), (1.0, 0.0))  # doctest: +SKIP
    False
    """
    if len(ctx.parts) < 2:
        return False
    at_a = shapely.dwithin(ctx.parts, shapely.Point(a2), _PART_M)
    at_b = shapely.dwithin(ctx.parts, shapely.Point(b2), _PART_M)
    return not bool((at_a & at_b).any())


def gate_of(ctx: GraphContext, p2: XY) -> PocketGate | None:
    """The gate of the pocket ``p2`` lies in; None outside every pocket (in the flight space
    connected to home).

    Examples
    --------
    >>> gate_of(ctx, (0.0, 0.0)) is None  # doctest: +SKIP
    True
    """
    here = shapely.Point(p2)
    for gate in ctx.gates:
        if shapely.dwithin(gate.pocket, here, _PART_M):
            return gate
    return None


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
    # The flight boundary as a free space (a pocket's way over everything, when the straight
    # line leaves the boundary).
    boundary: FreeSpace | None = None


def graph_context(
    problem: Problem,
    free_space_2d: FreeSpace,
    obstacles: ObstacleSet,
    model: FreeSpaceModel | None = None,
) -> GraphContext:
    """Prepare connection queries for ``problem``.

    ``free_space_2d`` is the flight region at survey altitude (``free_space(model.flight)``)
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
    parts = np.asarray(polygons_of(free_space_2d.region), dtype=object)
    parts = parts if len(parts) > 1 else np.empty(0, dtype=object)
    shapely.prepare(parts)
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
        parts=parts,
        gates=model.gates if len(parts) else (),
    )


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
