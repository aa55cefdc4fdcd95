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
from shapely.geometry import LineString, Point
from shapely.geometry.base import BaseGeometry

from ..errors import PlanningError
from .problem import polygons_of

XY = tuple[float, float]

# Visibility is tested against the free region grown by this much so that segments running along
# its boundary, or ending on a vertex, are not rejected by floating-point noise.
_TOLERANCE_M = 1e-6


@dataclass(frozen=True)
class FreeSpace:
    """A free region prepared for connection queries."""

    region: BaseGeometry
    tolerant: BaseGeometry
    vertices: np.ndarray
    _visibility: dict = field(default_factory=dict, compare=False, repr=False)


def free_space(region: BaseGeometry) -> FreeSpace:
    """Prepare ``region`` (polygons with holes, ENU metres) for :func:`connect`."""
    tolerant = region.buffer(_TOLERANCE_M)
    shapely.prepare(tolerant)
    return FreeSpace(region, tolerant, _reflex_vertices(region))


def _reflex_vertices(region: BaseGeometry) -> np.ndarray:
    """Vertices where the free region's boundary turns away from the free side."""
    found = []
    for poly in polygons_of(region):
        poly = shapely.geometry.polygon.orient(poly, sign=1.0)  # free side on the left of rings
        for ring in [poly.exterior, *poly.interiors]:
            pts = np.asarray(ring.coords)[:-1]
            if len(pts) < 3:
                continue
            prev = np.roll(pts, 1, axis=0)
            nxt = np.roll(pts, -1, axis=0)
            d1 = pts - prev
            d2 = nxt - pts
            cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
            found.append(pts[cross < 0])
    if not found:
        return np.empty((0, 2))
    return np.unique(np.concatenate(found), axis=0)


def is_free(space: FreeSpace, a: XY, b: XY) -> bool:
    """True if the straight segment a–b stays in the free region."""
    if a == b:
        return bool(shapely.covers(space.tolerant, Point(a)))
    return bool(shapely.covers(space.tolerant, LineString([a, b])))


def connect(space: FreeSpace, a: XY, b: XY) -> list[XY]:
    """Shortest polyline from ``a`` to ``b`` inside the free region, endpoints included.

    Raises :class:`PlanningError` when either point is outside the free region or no path exists.
    """
    if is_free(space, a, b):
        return [a, b]
    for label, p in (("start", a), ("end", b)):
        if not shapely.covers(space.tolerant, Point(p)):
            raise PlanningError(
                f"connection {label} point ({p[0]:.1f}, {p[1]:.1f}) m is inside an obstacle's "
                "D_safe zone or outside the flight area; move home or reduce --dsafe"
            )
    nodes = np.vstack([np.asarray([a, b], float), space.vertices])
    goal = nodes[1]
    dist_to_goal = np.hypot(nodes[:, 0] - goal[0], nodes[:, 1] - goal[1])
    best = np.full(len(nodes), math.inf)
    parent = np.full(len(nodes), -1)
    best[0] = 0.0
    heap = [(dist_to_goal[0], 0)]
    closed = np.zeros(len(nodes), bool)
    while heap:
        _, u = heapq.heappop(heap)
        if closed[u]:
            continue
        if u == 1:
            return _unwind(nodes, parent)
        closed[u] = True
        visible = _visible_from(space, nodes, u)
        steps = np.hypot(nodes[:, 0] - nodes[u, 0], nodes[:, 1] - nodes[u, 1])
        candidate = best[u] + steps
        improve = visible & ~closed & (candidate < best - 1e-9)
        for v in np.flatnonzero(improve):
            best[v] = candidate[v]
            parent[v] = u
            heapq.heappush(heap, (candidate[v] + dist_to_goal[v], int(v)))
    raise PlanningError(
        f"no collision-free connection from ({a[0]:.1f}, {a[1]:.1f}) to ({b[0]:.1f}, {b[1]:.1f}) m:"
        " the free space is split by obstacles; enlarge the area or reduce --dsafe"
    )


def _visible_from(space: FreeSpace, nodes: np.ndarray, u: int) -> np.ndarray:
    """Boolean mask of nodes visible from node ``u`` (vertex rows are cached across queries)."""
    key = tuple(nodes[u])
    n_vertices = len(space.vertices)
    cached = space._visibility.get(key) if u >= 2 else None
    if cached is None:
        targets = nodes[2:]
        cached = _visible_mask(space, nodes[u], targets)
        if u >= 2:
            space._visibility[key] = cached
    ends = _visible_mask(space, nodes[u], nodes[:2])
    mask = np.empty(len(nodes), bool)
    mask[:2] = ends
    mask[2:] = cached[:n_vertices]
    mask[u] = False
    return mask


def _visible_mask(space: FreeSpace, origin: np.ndarray, targets: np.ndarray) -> np.ndarray:
    if len(targets) == 0:
        return np.zeros(0, bool)
    coords = np.empty((len(targets), 2, 2))
    coords[:, 0] = origin
    coords[:, 1] = targets
    same = np.all(targets == origin, axis=1)
    coords[same, 1] += 1e-9  # a zero-length line is invalid; the node itself is masked later
    lines = shapely.linestrings(coords)
    return np.asarray(shapely.covers(space.tolerant, lines), bool)


def _unwind(nodes: np.ndarray, parent: np.ndarray) -> list[XY]:
    path = []
    v = 1
    while v != -1:
        path.append((float(nodes[v, 0]), float(nodes[v, 1])))
        v = parent[v]
    return path[::-1]
