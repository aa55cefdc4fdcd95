"""The geofence of a plan, fitted to what the target autopilot can store.

Autopilots keep few fence items: one MAVLink fence item per polygon vertex (or circle), in a
store of fixed size (:data:`FENCE_STORAGE`). A fence drawn from the flight boundary of a city
survey (rounded corners, a keep-out polygon per building above flight level) can need more
(issue 15: 79 items on the dense test city; ArduCopter holds 70, PX4 64).

:func:`fit_fence` makes the fence fit, in this order, and stops as soon as it does:

1. the inclusion polygon is enclosed by one with fewer vertices (:func:`enclosing_polygon`: it
   only grows, so it still holds the flight boundary grown by D_safe, and with it every point
   of the path and its tracking margin) that stays within :data:`FENCE_MAX_GROWTH_M` of it;
2. keep-out polygons of more than 4 vertices are enclosed by ones with fewer, the same way
   (within :data:`FENCE_MAX_GROWTH_M` of the building, never into the path's tracking margin);
3. keep-out polygons that lie side by side with no planned path between them are merged into
   their convex hull (never where the hull would reach into the path's tracking margin).

4. if it still does not fit, the inclusion polygon and the keep-outs nearest the path that fit
   beside it; the others are left out (:attr:`FittedFence.left_out`: ``mavplan plan`` warns)
   and kept clear by the planned path alone, as buildings the path climbs over always are.

Only when not even the inclusion polygon fits, :class:`~mavplan.errors.PlanningError` names it
and the fix (plan without a geofence).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import shapely
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from ..errors import PlanningError
from ..model import Firmware, VehicleKind
from .items import MAV_TYPE_FIXED_WING, Mission

# How much farther out than the flight boundary grown by D_safe a simplified inclusion fence
# may reach: a fence much wider than the survey would not stop a fly-away near it.
FENCE_MAX_GROWTH_M = 25.0


@dataclass(frozen=True)
class FenceStorage:
    """What an autopilot's geofence store holds.

    ``items``: fence items it accepts (one per polygon vertex or circle); ``bytes``: the size of
    its fence storage area (ArduPilot), None when the item count is the only limit (PX4).

    ArduPilot (``AC_PolyFence_loader``) accepts ``max_items()`` = storage bytes / 8 items and
    writes 4 header bytes, per polygon a type and a count byte and 8 bytes per vertex, per
    circle 13 bytes, and an end marker (``fence_storage_space_required``, ``write_fence``).
    """

    name: str
    items: int
    bytes: int | None = None

    def bytes_needed(self, polygon_vertices: Sequence[int]) -> int:
        """ArduPilot's fence storage bytes for polygons of these vertex counts, end marker
        included.

        Examples
        --------
        >>> FENCE_STORAGE["ardupilot", "multirotor"].bytes_needed([69])
        559
        """
        return 4 + sum(2 + 8 * n for n in polygon_vertices) + 1

    def fits(self, polygon_vertices: Sequence[int]) -> bool:
        """Whether polygons of these vertex counts fit.

        Examples
        --------
        >>> copter = FENCE_STORAGE["ardupilot", "multirotor"]
        >>> copter.fits([69]), copter.fits([70]), copter.fits([23] + [4] * 14)
        (True, False, False)
        """
        if sum(polygon_vertices) > self.items:
            return False
        return self.bytes is None or self.bytes_needed(polygon_vertices) <= self.bytes

    def limit_text(self) -> str:
        """``ArduCopter holds 70 fence items (560 bytes)``."""
        size = f" ({self.bytes} bytes)" if self.bytes else ""
        return f"{self.name} holds {self.items} fence items{size}"


# Fence stores per (firmware, vehicle kind). ArduPilot's fence area is set by
# StorageManager.cpp's layout, the same on every board of 16 KB storage or more (SITL included):
# copter 48 + 256 + 256 bytes, plane (and rover) 160 + 256 + 256 ("Pixhawk ... 70 / 84 fence
# points"); it is an area of its own, not shared with the mission or rally points (a board with
# BRD_SD_FENCE keeps it on the SD card, and holds more). PX4 keeps fence items in dataman,
# DM_KEY_FENCE_POINTS_MAX = 64 (dataman.h), for multicopter and fixed wing alike; also its own
# slot, apart from the mission. Measured with the SITL builds (tests/test_sitl.py): 70, 84, 64.
FENCE_STORAGE: dict[tuple[Firmware, VehicleKind], FenceStorage] = {
    ("ardupilot", "multirotor"): FenceStorage("ArduCopter", 70, 560),
    ("ardupilot", "fixedwing"): FenceStorage("ArduPlane", 84, 672),
    ("px4", "multirotor"): FenceStorage("PX4", 64),
    ("px4", "fixedwing"): FenceStorage("PX4", 64),
}


@dataclass(frozen=True)
class FittedFence:
    """A fence that fits: the inclusion polygon, the keep-out polygons (ENU, no holes) and how
    many keep-outs found no room (``left_out``: they are kept clear by the plan alone)."""

    inclusion: Polygon
    exclusions: list[Polygon]
    left_out: int = 0


def fit_fence(inclusion: Polygon, exclusions: Sequence[Polygon], keep_clear: BaseGeometry,
              storage: FenceStorage) -> FittedFence:  # fmt: skip
    """The inclusion and keep-out polygons (ENU, no holes) that ``storage`` holds.

    Parameters
    ----------
    inclusion
        The inclusion polygon wanted: it holds ``keep_clear``.
    exclusions
        Keep-out polygons wanted, none of them touching ``keep_clear``.
    keep_clear
        The planned path with its tracking margin: inside every fitted inclusion, outside every
        fitted keep-out polygon.
    storage
        The autopilot's fence store.

    Returns
    -------
    FittedFence
        The polygons as given when they fit; else a simplified inclusion holding the given one
        (within :data:`FENCE_MAX_GROWTH_M` of it) and, if that is not enough, simplified and
        then merged keep-outs, each still holding its building; if even that is not enough, the
        fewest-vertex inclusion and the keep-outs nearest the path that fit beside it
        (``left_out`` says how many did not).

    Raises
    ------
    PlanningError
        When not even the inclusion polygon fits.

    Examples
    --------
    >>> from shapely.geometry import Point, box
    >>> round_one = Point(0, 0).buffer(100, quad_segs=32)   # 128 vertices
    >>> px4 = FENCE_STORAGE["px4", "multirotor"]
    >>> fence = fit_fence(round_one, [], Point(0, 0).buffer(5), px4)
    >>> len(fence.inclusion.exterior.coords) - 1, fence.inclusion.buffer(1e-6).covers(round_one)
    (64, True)
    """
    exclusions = list(exclusions)
    if storage.fits([_vertices(inclusion), *(_vertices(e) for e in exclusions)]):
        return FittedFence(inclusion, exclusions)
    shapely.prepare(keep_clear)
    stages = _stages(inclusion, inclusion.buffer(FENCE_MAX_GROWTH_M))
    stuck: set[int] = set()
    while True:
        counts = [_vertices(e) for e in exclusions]
        fitting = [n for n in stages if storage.fits([n, *counts])]
        if fitting:
            return FittedFence(stages[max(fitting)], exclusions)
        simpler = _simpler_keep_out(exclusions, keep_clear, stuck)
        merged = simpler if simpler is not None else _merge_one(exclusions, keep_clear)
        if merged is None:
            break
        exclusions, stuck = merged, (stuck if simpler is not None else set())
    least = stages[min(stages)]
    if not storage.fits([_vertices(least)]):
        raise PlanningError(
            f"the geofence's inclusion polygon needs {_vertices(least)} items, more than "
            f"{storage.limit_text()}; plan with --no-fence and fly without a geofence"
        )
    return _nearest_first(least, exclusions, keep_clear, storage)


def _nearest_first(inclusion: Polygon, exclusions: list[Polygon], keep_clear: BaseGeometry,
                   storage: FenceStorage) -> FittedFence:  # fmt: skip
    """``inclusion`` and, nearest the path first, the keep-outs that still fit beside it."""
    kept: list[Polygon] = []
    for e in sorted(exclusions, key=keep_clear.distance):
        if storage.fits([_vertices(inclusion), *map(_vertices, kept), _vertices(e)]):
            kept.append(e)
    return FittedFence(inclusion, kept, len(exclusions) - len(kept))


def _vertices(polygon: Polygon) -> int:
    return len(polygon.exterior.coords) - 1


def _stages(polygon: Polygon, within: BaseGeometry) -> dict[int, Polygon]:
    """``polygon`` and every enclosure :func:`enclosing_polygon` passes through on its way to
    the fewest vertices it reaches, by vertex count."""
    pts = _ccw(polygon)
    shapely.prepare(within)
    out = {len(pts): Polygon(pts)}
    while len(pts) > 3:
        step = _one_less(pts, within)
        if step is None:
            break
        pts = step
        out[len(pts)] = Polygon(pts)
    return out


def _simpler_keep_out(exclusions: list[Polygon], keep_clear: BaseGeometry,
                      stuck: set[int]) -> list[Polygon] | None:  # fmt: skip
    """``exclusions`` with the one of the most vertices (more than 4, not in ``stuck``) given
    one vertex less — grown, never shrunk, by :func:`enclosing_polygon`'s step, within
    :data:`FENCE_MAX_GROWTH_M` of it and clear of ``keep_clear``; None if none can be. Keep-outs
    that cannot are added to ``stuck``."""
    while True:
        left = [k for k, e in enumerate(exclusions) if _vertices(e) > 4 and k not in stuck]
        if not left:
            return None
        k = max(left, key=lambda i: _vertices(exclusions[i]))
        room = exclusions[k].buffer(FENCE_MAX_GROWTH_M).difference(keep_clear)
        step = _one_less(_ccw(exclusions[k]), room)
        if step is not None:
            return [Polygon(step) if i == k else e for i, e in enumerate(exclusions)]
        stuck.add(k)


def enclosing_polygon(polygon: Polygon, most: int, within: BaseGeometry) -> Polygon | None:
    """A polygon of at most ``most`` vertices that holds ``polygon`` and lies in ``within``:
    ``polygon``'s outer ring with vertices taken away one at a time, each time the one that adds
    the least area — a concave vertex is dropped (its neighbours joined), or an edge between two
    convex vertices is replaced by the point where its neighbouring edges meet — so the result
    only ever grows (up to floating-point rounding of the new corners). None when no step keeps
    it simple and inside ``within``.

    Examples
    --------
    >>> from shapely.geometry import Point
    >>> disc = Point(0, 0).buffer(10, quad_segs=8)          # 32 vertices
    >>> square = enclosing_polygon(disc, 4, Point(0, 0).buffer(20))
    >>> len(square.exterior.coords) - 1, square.buffer(1e-6).covers(disc), disc.area < square.area
    (4, True, True)
    """
    pts = _ccw(polygon)
    shapely.prepare(within)
    while len(pts) > most:
        pts = _one_less(pts, within)
        if pts is None:
            return None
    return Polygon(pts)


def _ccw(polygon: Polygon) -> list[tuple[float, float]]:
    """The outer ring of ``polygon``, counter-clockwise, not closed."""
    ring = shapely.orient_polygons(Polygon(polygon.exterior)).exterior.coords
    return [tuple(p) for p in ring][:-1]


def _one_less(pts: list[tuple[float, float]], within: BaseGeometry) -> list | None:
    """The ring ``pts`` with one vertex taken away at the least added area, still simple and
    inside ``within``; None if no removal is."""
    for _, new in sorted(_removals(pts), key=lambda o: o[0]):
        candidate = Polygon(new)
        if candidate.is_valid and within.covers(candidate):
            return new
    return None


def _removals(pts: list[tuple[float, float]]) -> list[tuple[float, list]]:
    """Every way to take one vertex from the counter-clockwise ring ``pts`` that only adds
    area: (area added, new ring)."""
    n = len(pts)
    out = []
    for i in range(n):
        a, b, c = pts[i - 1], pts[i], pts[(i + 1) % n]
        turn = _cross(a, b, c)
        if turn <= 0:  # concave or straight: join its neighbours
            out.append((-turn / 2, pts[:i] + pts[i + 1:]))
    for i in range(n):
        a, b, c, d = pts[i - 1], pts[i], pts[(i + 1) % n], pts[(i + 2) % n]
        meet = _meet(a, b, c, d)
        if meet is not None and _cross(b, c, meet) < 0:  # the triangle b, meet, c is outside
            j = (i + 1) % n
            new = [meet if k == i else p for k, p in enumerate(pts) if k != j]
            out.append((abs(_cross(b, meet, c)) / 2, new))
    return out


def _cross(a, b, c) -> float:
    """Twice the signed area of the triangle a, b, c (> 0: a left turn at b)."""
    return (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0])


def _meet(a, b, c, d) -> tuple[float, float] | None:
    """Where the line a→b, carried on past b, meets the line d→c carried on past c; None if
    they do not meet ahead of both (parallel, or diverging)."""
    r = (b[0] - a[0], b[1] - a[1])
    s = (c[0] - d[0], c[1] - d[1])
    den = r[0] * s[1] - r[1] * s[0]
    if abs(den) < 1e-12:
        return None
    q = (c[0] - b[0], c[1] - b[1])
    t = (q[0] * s[1] - q[1] * s[0]) / den
    u = (q[0] * r[1] - q[1] * r[0]) / den
    if t <= 0 or u <= 0:
        return None
    return (b[0] + t * r[0], b[1] + t * r[1])


def _merge_one(exclusions: list[Polygon], keep_clear: BaseGeometry) -> list[Polygon] | None:
    """``exclusions`` with the two whose convex hull saves the most items (then adds the least
    area) merged into it, the hull keeping out of ``keep_clear``; None if no two can be."""
    best = None
    for i, a in enumerate(exclusions):
        for j in range(i + 1, len(exclusions)):
            b = exclusions[j]
            if a.distance(b) > FENCE_MAX_GROWTH_M:
                continue
            hull = shapely.union(a, b).convex_hull
            saved = _vertices(a) + _vertices(b) - _vertices(hull)
            if saved <= 0 or keep_clear.intersects(hull):
                continue
            key = (saved, a.area + b.area - hull.area)
            if best is None or key > best[0]:
                best = (key, i, j, hull)
    if best is None:
        return None
    _, i, j, hull = best
    return [e for k, e in enumerate(exclusions) if k not in (i, j)] + [hull]


def fence_warning(mission: Mission) -> str | None:
    """What ``mavplan plan`` warns of when ``mission``'s geofence left keep-out polygons out
    (its ``mavplan`` block's ``fence_keep_outs_left_out``); None when it holds them all.

    Examples
    --------
    >>> fence_warning(Mission(items=(), home=(0.0, 0.0, 0.0))) is None
    True
    """
    left = (mission.metadata or {}).get("fence_keep_outs_left_out")
    if not left:
        return None
    kind: VehicleKind = "fixedwing" if mission.vehicle_type == MAV_TYPE_FIXED_WING else "multirotor"
    firmware: Firmware = "ardupilot" if mission.firmware == "ardupilot" else "px4"
    store = FENCE_STORAGE[firmware, kind].limit_text()
    return (f"the geofence holds the inclusion polygon and the keep-outs nearest the path, not "
            f"{left} more ({store}): those buildings are kept clear by the planned path alone; "
            "plan a smaller area for a fence with all of them, or --no-fence for none")


__all__ = ["FENCE_MAX_GROWTH_M", "FENCE_STORAGE", "FenceStorage", "FittedFence",
           "enclosing_polygon", "fence_warning", "fit_fence"]
