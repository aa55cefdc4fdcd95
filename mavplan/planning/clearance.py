"""The clearance rule (paper §3.2.2, D_safe): one definition for every planner and every test.

A path point (x, y, z) is **unsafe** for an obstacle when both

* its horizontal distance to the obstacle's footprint is *less than* D_safe, and
* ``z < height + D_safe`` (no-fly zones and AOI holes have ``height = inf``: never overflown).

A point exactly D_safe away, or exactly D_safe above the roof, is safe. The horizontal and the
vertical clearance may differ (:func:`obstacle_set`'s ``vertical``): the planner keeps D_safe plus
the vehicle's tracking margin horizontally (:attr:`~mavplan.model.Vehicle.clearance`) and D_safe
above roofs. The test is exact for
straight 3D segments, whose altitude varies linearly: the set of segment parameters t in [0, 1]
where the segment is horizontally within D_safe of a footprint is the union, over the footprint's
edges, of the intervals where the segment crosses each edge's *capsule* (the edge swept by a disk
of radius D_safe: two disks and a rectangle), plus the stretches deep inside the footprint. That
is the true Minkowski sum with a circle, not a polygonal buffer, so the check measures the rule and
not the planner's own conservative inflation (:func:`~mavplan.planning.free_space.inflate`). The
altitude condition cuts each segment to the one interval of t where z(t) < height + D_safe.

Everything is vectorised: one :class:`shapely.STRtree` query (``dwithin``) finds candidate
(segment, obstacle) pairs for a whole polyline, pairs that are high enough are dropped on their
altitude interval alone, and the capsule intervals of all remaining (pair, edge) rows are solved
with numpy in one pass.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

import numpy as np
import shapely
from shapely import STRtree
from shapely.geometry import LineString, Point, Polygon

from ..errors import PlanningError
from ..model import Point3
from .problem import LocalObstacle, Problem

# Violating stretches shorter than this are floating-point noise at a tangency, not flights into a
# D_safe zone (a planner never aims at exactly D_safe: its inflation is larger, see inflate()).
LENGTH_TOLERANCE_M = 1e-6
# Flown this far above top + D_safe when climbing over: the rule is strict, and the altitude an
# autopilot holds over a roof wanders (tests/test_flight.py flies roof crossings and holds the
# track to D_safe above the roofs).
CLIMB_MARGIN_M = 1.5


class Violation(NamedTuple):
    """A breach of the clearance rule: which obstacle, and over how many metres of path (3D)."""

    obstacle: int
    length_m: float


@dataclass(frozen=True, eq=False)
class ObstacleSet:
    """Obstacles prepared for clearance queries (ENU metres).

    ``footprints[i]`` / ``heights[i]`` are obstacle i (``inf`` = no-fly zone); ``d_safe`` is the
    horizontal clearance and ``d_vertical`` the one above roofs; ``tree`` indexes the
    footprints; ``edge_a`` / ``edge_b`` hold every ring edge of every footprint, obstacle i owning
    rows ``edge_start[i] : edge_start[i] + edge_count[i]``.
    """

    footprints: np.ndarray
    heights: np.ndarray
    names: tuple[str, ...]
    d_safe: float
    d_vertical: float
    tree: STRtree
    edge_a: np.ndarray
    edge_b: np.ndarray
    edge_start: np.ndarray
    edge_count: np.ndarray

    def __len__(self) -> int:
        return len(self.heights)

    @cached_property
    def bounds(self) -> np.ndarray:
        """Each footprint's (xmin, ymin, xmax, ymax), for the quick reject of :func:`is_clear`."""
        if len(self.footprints) == 0:
            return np.empty((0, 4))
        return np.asarray(shapely.bounds(self.footprints), float).reshape(-1, 4)


def obstacle_set(
    obstacles: Sequence[LocalObstacle], d_safe: float, vertical: float | None = None
) -> ObstacleSet:
    """Prepare ``obstacles`` (buildings and no-fly zones, ENU) for the rule with D_safe
    ``d_safe`` horizontally and ``vertical`` above roofs (default: ``d_safe`` too)."""
    n = len(obstacles)
    footprints = np.empty(n, dtype=object)
    for i, o in enumerate(obstacles):
        footprints[i] = o.footprint
    heights = np.array([float(o.height) for o in obstacles], dtype=float)
    shapely.prepare(footprints)
    edge_a, edge_b, owner = _edges(footprints)
    edge_count = np.bincount(owner, minlength=n).astype(np.int64)
    edge_start = np.concatenate([[0], np.cumsum(edge_count)[:-1]]).astype(np.int64)
    return ObstacleSet(
        footprints=footprints,
        heights=heights,
        names=tuple(o.name for o in obstacles),
        d_safe=float(d_safe),
        d_vertical=float(d_safe if vertical is None else vertical),
        tree=STRtree(footprints),
        edge_a=edge_a,
        edge_b=edge_b,
        edge_start=edge_start,
        edge_count=edge_count,
    )


def problem_obstacles(problem: Problem) -> tuple[LocalObstacle, ...]:
    """All obstacles of ``problem`` for the rule: its buildings and no-fly zones, and the AOI's
    holes as no-fly zones (height inf), as the free space treats them (paper §3.2.2)."""
    holes = tuple(
        LocalObstacle(Polygon(ring), math.inf, "aoi hole") for ring in problem.area.interiors
    )
    return tuple(problem.obstacles) + holes


def _edges(footprints: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every ring edge (start, end, owning obstacle index), owners non-decreasing."""
    if len(footprints) == 0:
        return np.empty((0, 2)), np.empty((0, 2)), np.empty(0, np.int64)
    parts, part_owner = shapely.get_parts(footprints, return_index=True)
    is_polygon = shapely.get_type_id(parts) == 3
    parts, part_owner = parts[is_polygon], part_owner[is_polygon]
    rings, ring_part = shapely.get_rings(parts, return_index=True)
    coords, coord_ring = shapely.get_coordinates(rings, return_index=True)
    same = coord_ring[1:] == coord_ring[:-1]
    owner = part_owner[ring_part[coord_ring[:-1][same]]]
    order = np.argsort(owner, kind="stable")
    return coords[:-1][same][order], coords[1:][same][order], owner[order].astype(np.int64)


def segment_violations(obstacles: ObstacleSet, p: Point3, q: Point3) -> list[Violation]:
    """Obstacles whose D_safe zone the straight 3D segment p–q enters below height + D_safe,
    with the 3D length of the violating stretch; sorted by obstacle index."""
    return path_violations(obstacles, [p, q])


def path_violations(obstacles: ObstacleSet, points: Sequence[Point3]) -> list[Violation]:
    """Clearance violations of the polyline through ``points`` (3D, ENU): per obstacle, the total
    3D length flown inside its D_safe zone below its height + D_safe; sorted by obstacle index.

    A single point is checked as a point (a violation of length 0 when it is unsafe).
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(pts) == 0 or len(obstacles) == 0:
        return []
    p, q = (pts, pts) if len(pts) == 1 else (pts[:-1], pts[1:])
    seg, obs, length, violated = _pair_violations(obstacles, p, q)
    if not np.any(violated):
        return []
    obs, length = obs[violated], length[violated]
    totals = np.bincount(obs, weights=length, minlength=len(obstacles))
    hit = np.unique(obs)
    return [Violation(int(i), float(totals[i])) for i in hit]


def check_planned_clear(
    rule: ObstacleSet,
    obstacles: Sequence[LocalObstacle],
    points: Sequence[Point3],
    what: str,
    inputs: str = "the input files",
) -> None:
    """The planner's own last check of ``points`` (``what``: e.g. "the planned path") against
    ``rule`` (built from ``obstacles``): raises :class:`~mavplan.errors.PlanningError` naming the
    obstacle whose D_safe zone it runs longest inside; a mavplan bug if it ever fires.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> wall = LocalObstacle(box(0, 0, 10, 10), 50.0, "wall")
    >>> check_planned_clear(obstacle_set([wall], 5.0), [wall], [(-20, 5, 30), (-10, 5, 30)], "x")
    >>> try:
    ...     check_planned_clear(obstacle_set([wall], 5.0), [wall], [(-20, 5, 30), (20, 5, 30)], "x")
    ... except PlanningError as e:
    ...     print(str(e)[:67])
    internal check failed: x runs 20.0 m inside the D_safe zone of wall
    """
    bad = path_violations(rule, points)
    if bad:
        worst = max(bad, key=lambda v: v.length_m)
        name = obstacles[worst.obstacle].name or f"obstacle {worst.obstacle}"
        raise PlanningError(
            f"internal check failed: {what} runs {worst.length_m:.1f} m inside the D_safe zone "
            f"of {name}; nothing was written. This is a mavplan bug: please report it with "
            f"{inputs}"
        )


def is_clear(obstacles: ObstacleSet, points: Sequence[Point3]) -> bool:
    """True when the polyline through ``points`` breaks the clearance rule nowhere.

    Quick accept first: a segment can only break the rule near an obstacle whose footprint's
    bounding box meets the segment's box grown by D_safe and whose height + D_safe is above the
    segment's lowest point (the candidates and altitude test of :func:`path_violations`); when no
    (segment, obstacle) pair passes both, the polyline is clear without the exact zone walk.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(pts) == 0 or len(obstacles) == 0:
        return True
    p, q = (pts, pts) if len(pts) == 1 else (pts[:-1], pts[1:])
    d = obstacles.d_safe
    bounds = obstacles.bounds
    limit = obstacles.heights + obstacles.d_vertical
    lo_xy = np.minimum(p[:, :2], q[:, :2]) - d
    hi_xy = np.maximum(p[:, :2], q[:, :2]) + d
    z_low = np.minimum(p[:, 2], q[:, 2])
    maybe = (
        (lo_xy[:, None, 0] <= bounds[None, :, 2])
        & (hi_xy[:, None, 0] >= bounds[None, :, 0])
        & (lo_xy[:, None, 1] <= bounds[None, :, 3])
        & (hi_xy[:, None, 1] >= bounds[None, :, 1])
        & (z_low[:, None] < limit[None, :])
    )
    seg, obs = np.nonzero(maybe)
    if len(seg) == 0:
        return True
    return not np.any(_pair_violations(obstacles, p, q, (seg, obs))[3])


def segments_clear(obstacles: ObstacleSet, p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """For each independent straight segment p[i]–q[i] (3D), True when it breaks the rule nowhere:
    :func:`is_clear` of many two-point paths in one vectorised pass."""
    p = np.asarray(p, float).reshape(-1, 3)
    q = np.asarray(q, float).reshape(-1, 3)
    ok = np.ones(len(p), bool)
    if len(p) == 0 or len(obstacles) == 0:
        return ok
    seg, _, _, violated = _pair_violations(obstacles, p, q)
    ok[seg[violated]] = False
    return ok


def altitude_clear(obstacles: ObstacleSet, p: Sequence[float], q: Sequence[float]) -> float:
    """Lowest altitude at which the horizontal segment p–q (x, y; z ignored) is clear: the largest
    height + vertical clearance of the obstacles it passes within D_safe of (inf for a no-fly
    zone), 0 if none.
    """
    a, b = (float(p[0]), float(p[1])), (float(q[0]), float(q[1]))
    geom = Point(a) if a == b else LineString([a, b])
    d = obstacles.d_safe
    near = obstacles.tree.query(geom, predicate="dwithin", distance=d)
    if len(near) == 0:
        return 0.0
    inside = shapely.distance(obstacles.footprints[near], geom) < d
    if not np.any(inside):
        return 0.0
    return float(np.max(obstacles.heights[near[inside]]) + obstacles.d_vertical)


def _pair_violations(
    obstacles: ObstacleSet,
    p: np.ndarray,
    q: np.ndarray,
    pairs: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """For every (segment, obstacle) pair within D_safe horizontally: segment index, obstacle
    index, violating 3D length, and whether the pair violates the rule.

    ``pairs`` (segment, obstacle indices) replaces the bounding-box candidates when given; it must
    hold every pair whose boxes meet (extra pairs are harmless).
    """
    d = obstacles.d_safe
    # Horizontally shorter than a nanometre: a point (a hover or a vertical climb).
    flat2d = np.hypot(*(q[:, :2] - p[:, :2]).T) <= 1e-9
    if pairs is None:
        # Candidates by bounding box grown by D_safe; the altitude test below is cheaper than
        # any distance, so it runs before the exact (vectorised) dwithin on what is left.
        lo_xy = np.minimum(p[:, :2], q[:, :2]) - d
        hi_xy = np.maximum(p[:, :2], q[:, :2]) + d
        boxes = shapely.box(lo_xy[:, 0], lo_xy[:, 1], hi_xy[:, 0], hi_xy[:, 1])
        seg, obs = obstacles.tree.query(boxes)
    else:
        seg, obs = pairs

    # Altitude condition: z(t) = z0 + t·dz < H holds on one interval [ta, tb] of t.
    limit = obstacles.heights[obs] + obstacles.d_vertical
    z0 = p[seg, 2]
    dz = q[seg, 2] - z0
    ta = np.zeros(len(seg))
    tb = np.ones(len(seg))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        t_star = (limit - z0) / dz
    rising, falling = dz > 0, dz < 0
    tb[rising] = np.minimum(1.0, t_star[rising])
    ta[falling] = np.maximum(0.0, t_star[falling])
    level_high = (dz == 0) & (z0 >= limit)
    ta[level_high], tb[level_high] = 1.0, 0.0
    low = tb > ta
    seg, obs, ta, tb = seg[low], obs[low], ta[low], tb[low]
    if len(seg) == 0:
        return seg, obs, np.zeros(0), np.zeros(0, bool)
    # Geometries only for the segments still in a pair.
    geoms = np.empty(len(p), dtype=object)
    used = np.zeros(len(p), bool)
    used[seg] = True
    points_needed, lines_needed = used & flat2d, used & ~flat2d
    if np.any(points_needed):
        geoms[points_needed] = shapely.points(p[points_needed, :2])
    if np.any(lines_needed):
        coords = np.stack([p[lines_needed, :2], q[lines_needed, :2]], axis=1)
        geoms[lines_needed] = shapely.linestrings(coords)
    with np.errstate(all="ignore"):  # GEOS flags FP noise on subnormal coordinates
        near = shapely.dwithin(obstacles.footprints[obs], geoms[seg], d)
    seg, obs, ta, tb = seg[near], obs[near], ta[near], tb[near]
    if len(seg) == 0:
        return seg, obs, np.zeros(0), np.zeros(0, bool)

    length3d = np.linalg.norm(q[seg] - p[seg], axis=1)
    measure = np.zeros(len(seg))  # violating fraction of t in [0, 1]
    point_like = flat2d[seg]
    in_zone_point = np.zeros(len(seg), bool)
    if np.any(point_like):
        # Horizontally a point (hover or vertical climb): in the zone for all t or for none.
        near = shapely.distance(obstacles.footprints[obs[point_like]], geoms[seg[point_like]]) < d
        in_zone_point[point_like] = near
        measure[point_like] = np.where(near, tb[point_like] - ta[point_like], 0.0)
    rows = np.flatnonzero(~point_like)
    if len(rows):
        measure[rows] = _zone_measure(
            obstacles, p[seg[rows], :2], q[seg[rows], :2], obs[rows], ta[rows], tb[rows]
        )
    length = measure * length3d
    violated = (length > LENGTH_TOLERANCE_M) | ((length3d == 0) & in_zone_point)
    return seg, obs, length, violated


def _zone_measure(
    obstacles: ObstacleSet,
    p: np.ndarray,
    q: np.ndarray,
    obs: np.ndarray,
    ta: np.ndarray,
    tb: np.ndarray,
) -> np.ndarray:
    """Measure of {t in [ta, tb] : dist(p + t(q − p), footprint) < D_safe} for each row (2D)."""
    m = len(p)
    counts = obstacles.edge_count[obs]
    row = np.repeat(np.arange(m), counts)
    first = np.repeat(np.cumsum(counts) - counts, counts)
    edge = np.repeat(obstacles.edge_start[obs], counts) + (np.arange(len(row)) - first)
    origin, direction = p[row], (q - p)[row]
    lo, hi = _capsule_intervals(
        origin, direction, obstacles.edge_a[edge], obstacles.edge_b[edge], obstacles.d_safe
    )
    lo = np.maximum(lo, ta[row])
    hi = np.minimum(hi, tb[row])
    keep = hi > lo
    row, lo, hi = row[keep], lo[keep], hi[keep]

    # Union of each row's intervals: sort by (row, lo), split where lo passes the running max.
    order = np.lexsort((lo, row))
    row, lo, hi = row[order], lo[order], hi[order]
    run_max = np.maximum.accumulate(hi + 4.0 * row) - 4.0 * row  # rows never mix: t in [0, 1]
    start = np.ones(len(row), bool)
    start[1:] = (row[1:] != row[:-1]) | (lo[1:] > run_max[:-1])
    begins = np.flatnonzero(start)
    merged_row = row[begins]
    merged_lo = lo[begins]
    merged_hi = np.maximum.reduceat(hi, begins) if len(begins) else np.empty(0)
    measure = np.bincount(merged_row, weights=merged_hi - merged_lo, minlength=m).astype(float)

    # Gaps between the merged intervals (and [ta, tb]'s ends) are at least D_safe from every
    # edge, so each lies wholly inside or wholly outside the footprint: test its midpoint.
    ev_t = np.concatenate([ta, merged_lo, merged_hi, tb])
    ev_row = np.concatenate([np.arange(m), merged_row, merged_row, np.arange(m)])
    ev_kind = np.concatenate(
        [np.zeros(m), np.ones(len(merged_lo)), np.full(len(merged_hi), 2.0), np.full(m, 3.0)]
    )
    order = np.lexsort((ev_kind, ev_t, ev_row))
    ev_t, ev_row = ev_t[order], ev_row[order]
    g0, g1, g_row = ev_t[0::2], ev_t[1::2], ev_row[0::2]
    gap = g1 > g0
    if np.any(gap):
        g0, g1, g_row = g0[gap], g1[gap], g_row[gap]
        mid = (g0 + g1) / 2
        xy = p[g_row] + mid[:, None] * (q - p)[g_row]
        inside = shapely.contains_xy(obstacles.footprints[obs[g_row]], xy[:, 0], xy[:, 1])
        measure += np.bincount(g_row, weights=np.where(inside, g1 - g0, 0.0), minlength=m)
    return measure


def _capsule_intervals(
    origin: np.ndarray, direction: np.ndarray, a: np.ndarray, b: np.ndarray, r: float
) -> tuple[np.ndarray, np.ndarray]:
    """Open interval (lo, hi) of t where origin + t·direction is within r of segment a–b.

    The capsule is convex, so its crossing is one interval: the hull of the crossings of its two
    end disks and its rectangle. Rows that miss it get (inf, −inf).
    """
    uu = np.einsum("ij,ij->i", direction, direction)

    def disk(center: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        f = origin - center
        half_b = np.einsum("ij,ij->i", direction, f)
        c = np.einsum("ij,ij->i", f, f) - r * r
        disc = half_b * half_b - uu * c
        root = np.sqrt(np.maximum(disc, 0.0))
        hit = disc > 0
        return (
            np.where(hit, (-half_b - root) / uu, np.inf),
            np.where(hit, (-half_b + root) / uu, -np.inf),
        )

    def slab(f0: np.ndarray, f1: np.ndarray, lo: float | np.ndarray, hi: float | np.ndarray):
        """t where lo < f0 + t·f1 < hi."""
        moving = f1 != 0
        with np.errstate(divide="ignore", invalid="ignore"):
            t1 = (lo - f0) / f1
            t2 = (hi - f0) / f1
        inside = (lo < f0) & (f0 < hi)
        t_lo = np.where(moving, np.minimum(t1, t2), np.where(inside, -np.inf, np.inf))
        t_hi = np.where(moving, np.maximum(t1, t2), np.where(inside, np.inf, -np.inf))
        return t_lo, t_hi

    lo_a, hi_a = disk(a)
    lo_b, hi_b = disk(b)
    e = b - a
    length = np.hypot(e[:, 0], e[:, 1])
    real = length > 0
    unit = np.zeros_like(e)
    unit[real] = e[real] / length[real, None]
    normal = np.stack([-unit[:, 1], unit[:, 0]], axis=1)
    f = origin - a
    s_lo, s_hi = slab(
        np.einsum("ij,ij->i", f, unit), np.einsum("ij,ij->i", direction, unit), 0.0, length
    )
    w_lo, w_hi = slab(
        np.einsum("ij,ij->i", f, normal), np.einsum("ij,ij->i", direction, normal), -r, r
    )
    lo_r = np.where(real, np.maximum(s_lo, w_lo), np.inf)
    hi_r = np.where(real, np.minimum(s_hi, w_hi), -np.inf)
    empty_r = hi_r <= lo_r
    lo_r[empty_r], hi_r[empty_r] = np.inf, -np.inf
    return np.minimum(np.minimum(lo_a, lo_b), lo_r), np.maximum(np.maximum(hi_a, hi_b), hi_r)
