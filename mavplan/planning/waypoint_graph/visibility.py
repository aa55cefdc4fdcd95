"""Collision-free connections between two points of the free space (paper §3.6 fallback).

When a straight connection between sweeps is blocked, the shortest path around polygonal
obstacles bends only at reflex vertices of the free space (convex corners of obstacles, concave
corners of the boundary), so the search runs A* over those vertices with visibility tested lazily
and vectorised (one shapely call per expanded node).
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry

from ...errors import PlanningError
from ..problem import polygons_of

XY = tuple[float, float]

# Search window (see connect): first major axis = stretch · |ab| + slack; doubled per try. Most
# detours of a city survey are a few metres longer than |ab|, so a small first window is usually
# enough; a larger one only costs corners.
WINDOW_STRETCH = 1.5
WINDOW_SLACK_M = 50.0
WINDOW_TRIES = 5
# Visibility is tested against the free region grown by this much so that segments running along
# its boundary, or ending on a vertex, are not rejected by floating-point noise.
_TOLERANCE_M = 1e-6
# A windowed search ignores nodes whose A* estimate exceeds the window's reach by more than this:
# a route that long would be rejected anyway (floating-point sums differ by far less).
_BOUND_SLACK_M = 1e-6
# A space queried again and again (one cluster's) gets its whole tangent visibility graph
# (:func:`tangent_graph`) precomputed when it has at most this many corners (pairs tested: n²/2).
GRAPH_MAX_VERTICES = 600


@dataclass(frozen=True)
class FreeSpace:
    """A free region prepared for connection queries.

    A segment lies in the region iff it lies in the union of the parts' outer rings (``outer``)
    and meets the interior of no hole: testing holes through an STRtree only looks at the few
    holes near each segment, where testing the region as one polygon with hundreds of holes
    walks all of their edges for every segment.
    """

    region: BaseGeometry
    outer: BaseGeometry
    holes: np.ndarray
    hole_tree: shapely.STRtree
    vertices: np.ndarray
    # Each vertex's neighbours on its ring, (n, 2, 2): a shortest path bends at a vertex only
    # along a line that touches the boundary there (see _tangent); NaN where a point is a vertex
    # of several rings (no filter).
    neighbours: np.ndarray = field(default_factory=lambda: np.empty((0, 2, 2)))


# Row v of a tangent visibility graph: (2 + w, |vw|) per neighbour w, ascending (see
# :func:`tangent_graph`).
TangentGraph = list[list[tuple[int, float]]]


def ring_edges(space: FreeSpace) -> tuple[np.ndarray, np.ndarray]:
    """Each vertex's two ring edges as vectors from it, (n, 2, 2), and their lengths (n, 2):
    what :func:`_taut` looks at (NaN where a point is a vertex of several rings)."""
    edges = space.neighbours - space.vertices[:, None, :]
    return edges, np.hypot(edges[:, :, 0], edges[:, :, 1])


def tangent_graph(space: FreeSpace) -> TangentGraph:
    """The tangent visibility graph over the space's vertices, for a space queried again and
    again (:func:`connect`'s ``graph``).

    Every pair that sees the other and whose line touches the boundary at both ends without
    cutting into it (see :func:`_taut`). Computed in one vectorised pass over the n²/2 pairs;
    lists, because a search walks a handful of neighbours per node, fewer than numpy's per-call
    overhead pays for.

    Parameters
    ----------
    space : a prepared free region.

    Returns
    -------
    Row v lists (2 + w, |vw|) per neighbour w, ascending: the node numbers of a search, where a
    and b are nodes 0 and 1.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> rows = tangent_graph(free_space(box(0, 0, 10, 10).difference(box(4, 4, 6, 6))))
    >>> len(rows), sorted(len(r) for r in rows)
    (4, [2, 2, 2, 2])
    """
    n = len(space.vertices)
    i, j = np.triu_indices(n, 1)
    d = space.vertices[j] - space.vertices[i]
    dist = np.hypot(d[:, 0], d[:, 1])
    edges, lengths = ring_edges(space)
    keep = _taut_pairs(d, dist, edges[i], lengths[i], edges[j], lengths[j])
    i, j, dist = i[keep], j[keep], dist[keep]
    if len(i):
        ends = np.stack([space.vertices[i], space.vertices[j]], axis=1)
        seen = segments_free(space, shapely.linestrings(ends))
        i, j, dist = i[seen], j[seen], dist[seen]
    rows = np.concatenate([i, j])
    cols = np.concatenate([j, i])
    lens = np.concatenate([dist, dist])
    order = np.lexsort((cols, rows))
    pairs = list(zip((cols[order] + 2).tolist(), lens[order].tolist()))
    starts = np.concatenate([[0], np.cumsum(np.bincount(rows, minlength=n))]).tolist()
    return [pairs[starts[v] : starts[v + 1]] for v in range(n)]


def reusable_graph(space: FreeSpace) -> TangentGraph | None:
    """:func:`tangent_graph` of a space with at most :data:`GRAPH_MAX_VERTICES` corners, else
    None (searching such a space vertex by vertex is cheaper than building its graph).

    Parameters
    ----------
    space : a prepared free region.

    Returns
    -------
    The graph, or None.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> reusable_graph(free_space(box(0, 0, 10, 10))) is not None
    True
    """
    return tangent_graph(space) if len(space.vertices) <= GRAPH_MAX_VERTICES else None


def tolerant_region(space: FreeSpace) -> BaseGeometry:
    """The region grown by the tolerance, prepared, for ``covers`` tests of whole routes.

    Parameters
    ----------
    space : a prepared free region.

    Returns
    -------
    The grown region.

    Examples
    --------
    >>> from shapely.geometry import LineString, box
    >>> tolerant_region(free_space(box(0, 0, 10, 10))).covers(LineString([(0, 0), (10, 0)]))
    True
    """
    grown = space.region.buffer(_TOLERANCE_M)
    shapely.prepare(grown)
    return grown


def free_space(region: BaseGeometry) -> FreeSpace:
    """Prepare ``region`` (polygons with holes, ENU metres) for :func:`connect`."""
    parts = polygons_of(region)
    outer = shapely.union_all([Polygon(p.exterior) for p in parts]) if parts else Polygon()
    outer = outer.buffer(_TOLERANCE_M, quad_segs=1)
    shapely.prepare(outer)
    rings = [Polygon(r) for p in parts for r in p.interiors]
    if len(parts) > 1 and rings:
        # A part may lie in another's hole (a courtyard flown into over the roofs): the
        # obstacles are what no part covers, a hole with that part cut out.
        rings = polygons_of(shapely.union_all(rings).difference(shapely.union_all(parts)))
    holes = shapely.buffer(np.asarray(rings, dtype=object), -_TOLERANCE_M, quad_segs=1)
    holes = holes[~shapely.is_empty(holes)] if len(rings) else np.empty(0, dtype=object)
    shapely.prepare(holes)
    vertices, neighbours = _reflex_vertices(region)
    return FreeSpace(region, outer, holes, shapely.STRtree(holes), vertices, neighbours)


def segments_free(space: FreeSpace, lines: np.ndarray) -> np.ndarray:
    """For each line, True if it lies in the free region (vectorised)."""
    ok = np.asarray(shapely.covers(space.outer, lines), bool)
    if len(space.holes) == 1 and ok.any():  # one obstacle (connect around one cluster): no tree
        ok &= ~np.asarray(shapely.intersects(space.holes[0], lines), bool)
    elif len(space.holes) and ok.any():
        candidates = np.flatnonzero(ok)
        # Bounding boxes from the tree, then the exact test with the holes prepared (an STRtree
        # predicate would prepare the lines instead: many one-use preparations, not a few reused).
        line_idx, hole_idx = space.hole_tree.query(lines[candidates])
        if len(line_idx):
            hit = shapely.intersects(space.holes[hole_idx], lines[candidates][line_idx])
            ok[candidates[np.unique(line_idx[hit])]] = False
    return ok


def _reflex_vertices(region: BaseGeometry) -> tuple[np.ndarray, np.ndarray]:
    """Vertices where the free region's boundary turns away from the free side, and their two
    neighbours on the ring ((n, 2, 2); NaN for a point that is a vertex of several rings).

    All rings at once (a city's flight space has hundreds): each ring oriented with the free
    side on its left, every vertex's turn from its ring neighbours' coordinates."""
    parts = polygons_of(region)
    if not parts:
        return np.empty((0, 2)), np.empty((0, 2, 2))
    oriented = shapely.orient_polygons(np.asarray(parts, dtype=object))  # free side on the left
    coords, ring = shapely.get_coordinates(shapely.get_rings(oriented), return_index=True)
    # Each ring's points without the closing one, and its neighbours round the ring.
    first = np.flatnonzero(np.r_[True, ring[1:] != ring[:-1]])
    size = np.diff(np.r_[first, len(ring)]) - 1
    keep = size >= 3
    first, size = first[keep], size[keep]
    if len(first) == 0:
        return np.empty((0, 2)), np.empty((0, 2, 2))
    start = np.repeat(first, size)
    offset = np.arange(size.sum()) - np.repeat(np.cumsum(size) - size, size)
    length = np.repeat(size, size)
    pts = coords[start + offset]
    prev = coords[start + (offset - 1) % length]
    nxt = coords[start + (offset + 1) % length]
    d1 = pts - prev
    d2 = nxt - pts
    cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    reflex = np.flatnonzero(cross < 0)
    if len(reflex) == 0:
        return np.empty((0, 2)), np.empty((0, 2, 2))
    found = pts[reflex]
    around = np.stack([prev[reflex], nxt[reflex]], axis=1)
    # np.unique(found, axis=0, return_index=True, return_counts=True), without its structured
    # view: rows in lexicographic order, each with its first occurrence and count.
    order = np.lexsort((found[:, 1], found[:, 0]))
    rows = found[order]
    new = np.r_[True, (rows[1:] != rows[:-1]).any(axis=1)]
    starts = np.flatnonzero(new)
    counts = np.diff(np.r_[starts, len(rows)])
    points = rows[starts]
    neighbours = around[order[starts]]
    neighbours[counts > 1] = np.nan
    return points, neighbours


def _taut(
    d: np.ndarray,
    dist: np.ndarray,
    edges: np.ndarray,
    lengths: np.ndarray,
    u_edges: np.ndarray,
    u_lengths: np.ndarray,
) -> np.ndarray:
    """For segments u → v (``d`` = v − u, (m, 2), of length ``dist``), True when the line cuts
    into the boundary neither at v (v's ring edges ``edges`` (m, 2, 2), as vectors from v, of
    ``lengths``) nor at u (``u_edges`` (2, 2), ``u_lengths``): at each end both ring neighbours
    lie on one side of the line (or on it).

    A shortest path around polygonal obstacles bends only where it wraps a reflex vertex, so
    each of its segments touches the boundary at both ends (the tangent visibility graph): a
    segment that crosses the boundary's corner at v would have to turn back into the obstacle
    to bend there. Skipping the other segments leaves every shortest path in the graph and
    spares their visibility tests (most pairs of a large cluster's corners).
    The side of a neighbour w of v is the sign of d × (w − u) = d × (w − v). NaN edges (no
    ring known) pass.
    """
    ok = ~_cuts(d[:, None, 0] * edges[:, :, 1] - d[:, None, 1] * edges[:, :, 0],
                1e-9 * dist[:, None] * lengths)  # fmt: skip
    if not np.isnan(u_lengths).any():
        ok &= ~_cuts(d[:, None, 0] * u_edges[None, :, 1] - d[:, None, 1] * u_edges[None, :, 0],
                     1e-9 * dist[:, None] * u_lengths[None, :])  # fmt: skip
    return ok


def _taut_pairs(
    d: np.ndarray,
    dist: np.ndarray,
    u_edges: np.ndarray,
    u_lengths: np.ndarray,
    v_edges: np.ndarray,
    v_lengths: np.ndarray,
) -> np.ndarray:
    """:func:`_taut` for m segments u → v with their own ring edges at both ends ((m, 2, 2))."""
    ok = ~_cuts(d[:, None, 0] * v_edges[:, :, 1] - d[:, None, 1] * v_edges[:, :, 0],
                1e-9 * dist[:, None] * v_lengths)  # fmt: skip
    ok &= ~_cuts(d[:, None, 0] * u_edges[:, :, 1] - d[:, None, 1] * u_edges[:, :, 0],
                 1e-9 * dist[:, None] * u_lengths)  # fmt: skip
    return ok


def _cuts(sides: np.ndarray, tol: np.ndarray) -> np.ndarray:
    """Rows whose two sides (m, 2) are strictly of opposite sign (beyond ``tol``)."""
    return ((sides[:, 0] > tol[:, 0]) & (sides[:, 1] < -tol[:, 1])) | (
        (sides[:, 0] < -tol[:, 0]) & (sides[:, 1] > tol[:, 1])
    )


def is_free(space: FreeSpace, a: XY, b: XY) -> bool:
    """True if the straight segment a–b stays in the free region."""
    geom = Point(a) if a == b else LineString([a, b])
    return bool(segments_free(space, np.asarray([geom], dtype=object))[0])


def connect(
    space: FreeSpace,
    a: XY,
    b: XY,
    window: bool = True,
    bound: float = math.inf,
    graph: TangentGraph | None = None,
    ends_free: bool = False,
) -> list[XY]:
    """Shortest polyline from ``a`` to ``b`` inside the free region, endpoints included.

    ``window=False`` searches the whole region at once: the choice for a small region. ``bound``
    (the length of some path known to be free) lets that search skip corners farther than it.
    ``graph`` (with ``window=False``: the :func:`tangent_graph` of a space kept and queried
    again, such as one cluster's) is searched instead of the space's corners: a query then
    tests visibility from a and b only; the same path.

    The search runs first in an elliptical window around a and b: every path from a to b no
    longer than L lies in the ellipse with foci a, b and major axis L, so a shortest path found in
    (free region ∩ a polygon containing that ellipse) that is no longer than L is the shortest in
    the whole region. The window spares the search the thousands of corners far away; L doubles
    until the criterion holds, the whole region being the last resort.

    ``ends_free``: the caller knows both points lie in the region (its endpoint tests are
    skipped; a point outside it would still find no path, as nothing is visible from there).

    Raises :class:`PlanningError` when either point is outside the free region or no path exists.
    """
    if is_free(space, a, b):
        return [a, b]
    for label, p in () if ends_free else (("start", a), ("end", b)):
        if not is_free(space, p, p):
            raise PlanningError(
                f"connection {label} point ({p[0]:.1f}, {p[1]:.1f}) m is inside an obstacle's "
                "D_safe zone or outside the flight area; move home or reduce --dsafe"
            )
    if not window:

        def search(limit: float = math.inf) -> list[XY]:
            if graph is not None:
                return _search_graph(space, graph, a, b, bound=limit, a_sees_b=False)
            return _search(space, a, b, bound=limit)

        if math.isfinite(bound):
            try:
                return search(bound + _BOUND_SLACK_M)
            except PlanningError:
                pass  # the bound was not a free path's length after all: search unbounded
        return search()
    reach = WINDOW_STRETCH * math.dist(a, b) + WINDOW_SLACK_M
    for _ in range(WINDOW_TRIES):
        window = ellipse_cover(a, b, reach)
        # clip_by_rect first: intersecting the window with the whole city's free space walks
        # every hole; clipping to the window's box is a cheap linear pass.
        near = shapely.clip_by_rect(space.region, *window.bounds)
        local = free_space(shapely.make_valid(near).intersection(window))
        try:
            found = _search(local, a, b, bound=reach + _BOUND_SLACK_M)
        except PlanningError:
            found = None
        if found is not None and _length(found) <= reach:
            return found
        reach *= 2
    return _search(space, a, b)


def ellipse_cover(a: XY, b: XY, reach: float, sides: int = 32) -> Polygon:
    """A polygon containing the ellipse of foci a, b and major axis ``reach`` (> |ab|): the
    affine image of a regular polygon circumscribing the unit circle."""
    half = math.dist(a, b) / 2
    major = reach / 2
    minor = math.sqrt(max(major**2 - half**2, 0.0))
    phi = np.linspace(0, 2 * math.pi, sides, endpoint=False)
    grow = 1 / math.cos(math.pi / sides)
    x = major * grow * np.cos(phi)
    y = minor * grow * np.sin(phi)
    angle = math.atan2(b[1] - a[1], b[0] - a[0])
    cx, cy = (a[0] + b[0]) / 2, (a[1] + b[1]) / 2
    cos_t, sin_t = math.cos(angle), math.sin(angle)
    return Polygon(np.column_stack([cx + x * cos_t - y * sin_t, cy + x * sin_t + y * cos_t]))


def _length(route: list[XY]) -> float:
    return float(sum(math.dist(p, q) for p, q in zip(route, route[1:])))


def _search(space: FreeSpace, a: XY, b: XY, bound: float = math.inf) -> list[XY]:
    """A* over the reflex vertices of ``space`` (both endpoints known to be free).

    Expanding u relaxes the nodes it could improve (open, reached more cheaply through u) along
    a taut line (:func:`_taut`) that it sees: visibility, the dear test, is asked for those
    candidates only. With ``bound``, nodes whose estimate g + h exceeds it are not relaxed: they
    would be popped after the goal whenever the shortest path is no longer than ``bound``, so
    that path is returned unchanged, and when it is longer the search raises
    :class:`PlanningError` (no path within the bound).
    """
    nodes = np.vstack([np.asarray([a, b], float), space.vertices])
    around = np.concatenate([np.full((2, 2, 2), np.nan), space.neighbours])
    if len(around) != len(nodes):  # a FreeSpace built without neighbours: no filter
        around = np.full((len(nodes), 2, 2), np.nan)
    edges = around - nodes[:, None, :]  # ring edges as vectors from each vertex
    lengths = np.hypot(edges[:, :, 0], edges[:, :, 1])
    goal = nodes[1]
    dist_to_goal = np.hypot(nodes[:, 0] - goal[0], nodes[:, 1] - goal[1])
    best = np.full(len(nodes), math.inf)
    closed = np.zeros(len(nodes), bool)

    def relax(u: int) -> list[tuple[int, float]]:
        steps = np.hypot(nodes[:, 0] - nodes[u, 0], nodes[:, 1] - nodes[u, 1])
        candidate = best[u] + steps
        improve = np.flatnonzero(
            ~closed & (candidate < best - 1e-9) & (candidate + dist_to_goal <= bound)
        )
        if len(improve):
            improve = improve[
                _taut(
                    nodes[improve] - nodes[u],
                    steps[improve],
                    edges[improve],
                    lengths[improve],
                    edges[u],
                    lengths[u],
                )
            ]
        if len(improve):
            improve = improve[_visible_mask(space, nodes[u], nodes[improve])]
        return [(int(v), candidate[v]) for v in improve]

    return _astar(a, b, nodes, dist_to_goal, best, closed, relax)


def _search_graph(
    space: FreeSpace,
    graph: TangentGraph,
    a: XY,
    b: XY,
    bound: float = math.inf,
    a_sees_b: bool | None = None,
) -> list[XY]:
    """:func:`_search` over the space's precomputed :func:`tangent_graph` ``graph``: the
    same nodes relaxed in the same order, so the same path, with visibility tested from a and b
    only (``a_sees_b``: whether a sees b, if the caller has tested it)."""
    nodes = np.vstack([np.asarray([a, b], float), space.vertices])
    edges, ring_lengths = ring_edges(space)
    n = len(space.vertices)
    # Segments from a to each vertex and from each vertex to b: visible, and taut at the vertex
    # (a and b are not on a ring, so nothing to test at their end).
    ends = {}
    for end in (0, 1):
        d = space.vertices - nodes[end] if end == 0 else nodes[1] - space.vertices
        dist = np.hypot(d[:, 0], d[:, 1])
        ok = ~_cuts(d[:, None, 0] * edges[:, :, 1] - d[:, None, 1] * edges[:, :, 0],
                    1e-9 * dist[:, None] * ring_lengths)  # fmt: skip
        rows = np.flatnonzero(ok)
        ok[rows] = _visible_mask(space, nodes[end], space.vertices[rows])
        ends[end] = (ok, dist)
    sees_b = ends[1][0].tolist()
    to_b = ends[1][1].tolist()
    from_a = [(int(v) + 2, float(ends[0][1][v])) for v in np.flatnonzero(ends[0][0])]
    if is_free(space, a, b) if a_sees_b is None else a_sees_b:
        from_a.insert(0, (1, float(np.hypot(*(nodes[1] - nodes[0])))))
    # np.hypot as in _search, whose sums and so ties this search repeats bit for bit.
    h = np.hypot(*(nodes - nodes[1]).T).tolist()
    best = [math.inf] * (n + 2)
    closed = [False] * (n + 2)

    def relax(u: int):
        if u == 0:
            out = from_a
        else:  # b first, as the all-nodes search takes them in index order
            out = graph[u - 2]
            if sees_b[u - 2]:
                out = [(1, to_b[u - 2]), *out]
        here = best[u]
        for v, step in out:
            c = here + step
            if not closed[v] and c < best[v] - 1e-9 and c + h[v] <= bound:
                yield v, c

    return _astar(a, b, nodes, h, best, closed, relax)


def _astar(a: XY, b: XY, nodes: np.ndarray, h, best, closed, relax) -> list[XY]:
    """The A* loop of both searches, from node 0 (a) to node 1 (b) of ``nodes``: ``h`` the
    estimates, ``best`` and ``closed`` the caller's tables (numpy arrays for the vectorised
    search, lists for the graph search), ``relax(u)`` the (node, cost) pairs an expansion of u
    improves, read lazily (each is recorded before the next is asked for)."""
    parent = np.full(len(nodes), -1)
    best[0] = 0.0
    heap = [(h[0], 0)]
    while heap:
        _, u = heapq.heappop(heap)
        if closed[u]:
            continue
        if u == 1:
            return _unwind(nodes, parent)
        closed[u] = True
        for v, c in relax(u):
            best[v] = c
            parent[v] = u
            heapq.heappush(heap, (c + h[v], v))
    raise _no_path(a, b)


def _no_path(a: XY, b: XY) -> PlanningError:
    return PlanningError(
        f"no collision-free connection from ({a[0]:.1f}, {a[1]:.1f}) to ({b[0]:.1f}, {b[1]:.1f}) m:"
        " the free space is split by obstacles; enlarge the area or reduce --dsafe"
    )


def _visible_mask(space: FreeSpace, origin: np.ndarray, targets: np.ndarray) -> np.ndarray:
    if len(targets) == 0:
        return np.zeros(0, bool)
    coords = np.empty((len(targets), 2, 2))
    coords[:, 0] = origin
    coords[:, 1] = targets
    same = (targets[:, 0] == origin[0]) & (targets[:, 1] == origin[1])
    coords[same, 1] += 1e-9  # a zero-length line is invalid; the node itself is masked later
    return segments_free(space, shapely.linestrings(coords))


def _unwind(nodes: np.ndarray, parent: np.ndarray) -> list[XY]:
    path = []
    v = 1
    while v != -1:
        path.append((float(nodes[v, 0]), float(nodes[v, 1])))
        v = parent[v]
    return path[::-1]
