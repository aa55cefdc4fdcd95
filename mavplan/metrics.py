"""The paper's evaluation criteria (§4), computed the same way for every planner.

Definitions (stable: benchmarks and the docs rely on them):

* **path length** — 3D length of the flight path from the start p to the end q (takeoff climb and
  landing excluded: they are the same for every planner).
* **turns** — vertices of the flown polyline where the heading changes by more than
  :data:`TURN_THRESHOLD_DEG` (a detour corner counts like a sweep-end turn).
* **photos** — along every sweep, one photo on its start line, one every trigger distance after it
  and one on its end line (DO_SET_CAM_TRIGG_DIST with param3 = 1 at start and at stop).
* **free-space coverage** (the paper's C_ratio) — fraction of the cells of a raster of the target
  region (the reachable free space: the AOI outside every D_safe zone, within reach of where the
  vehicle may fly, the pockets it reaches over the roofs included) whose centre lies under at
  least one photo footprint. A planning figure: the D_safe rings round tall buildings are not
  in it.
* **ground coverage** — share of the *ground to image* (the AOI minus the footprints the plan
  flies round: buildings too tall to overfly, no-fly zones, the AOI's holes; D_safe rings
  included) under the union of the photo footprints, measured exactly (polygons, not a raster).
  **attainable** is the share of that ground within half the footprint's shorter side of where
  the vehicle may fly (the free space at flight level connected to home, and the pockets it
  reaches over the roofs unless :attr:`~mavplan.model.Vehicle.roof_crossing` is off:
  ``FreeSpaceModel.flyable``). The rest of the
  ground, **dark**, is split by reason (:class:`GroundCoverage`): *unreachable pockets* (ground
  out of reach in a courtyard enclosed by keep-out footprints, or in a piece that holds free
  space not connected to home, within a D_safe ring of it), *beside walls* (within D_safe +
  half the footprint's longer side of a keep-out footprint), *slivers* (the rest).
* **path overlapping** — metres of sweep that re-image ground another sweep already images:
  (Σ area of each sweep's band − area of the union of the bands) / spacing, where a sweep's band is
  the strip one *spacing* wide centred on it, extended by half a footprint at each end. Adjacent
  sweeps at exactly the spacing do not overlap (planned side overlap is not counted), so this
  measures redundant flying only; ``overlap_ratio`` divides it by the total sweep length.
* **estimated flight time** — every segment at the longer of its horizontal length at cruise
  speed and its climb or descent at the autopilot's vertical rates, plus per turn of a
  multirotor the time to slow down and speed up again scaled by the turn angle (θ/180° ·
  :func:`corner_stop_s`, from the autopilot's acceleration and jerk limits); a fixed wing flies
  its turns at cruise speed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, fields
from typing import TYPE_CHECKING

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import LineString, box
from shapely.geometry.base import BaseGeometry

from .model import Plan, Sweep
from .planning.problem import polygons_of, snapped_polygons

if TYPE_CHECKING:
    from .planning.free_space import FreeSpaceModel

TURN_THRESHOLD_DEG = 10.0
MULTIROTOR_ACCEL_MPS2 = 1.0
# The reasons dark ground is told apart by (fields of DarkGround), and how they read.
DARK_REASONS: dict[str, str] = {
    "beside_walls": "beside walls",
    "unreachable_pockets": "unreachable pockets",
    "slivers": "slivers",
}
# A pocket's ground reaches this many D_safe from its free space: the far corner of the D_safe
# ring round its walls (the ring is at most 1.1 D_safe wide, the corner √2 times that).
POCKET_RING_FACTOR = 1.6
# Tolerance the flight space is simplified by before it is grown by half a footprint (attainable).
FLIGHT_SIMPLIFY_M = 0.1


@dataclass(frozen=True)
class PlanMetrics:
    path_length_m: float
    sweep_length_m: float
    connection_length_m: float
    turns: int
    sweeps: int
    photos: int
    path_overlap_m: float
    overlap_ratio: float
    free_space_coverage: float | None
    flight_time_s: float
    ground: GroundCoverage | None = None

    def as_dict(self) -> dict:
        """Every figure, ground coverage's flattened in (no geometry)."""
        data = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "ground"}
        if self.ground is not None:
            data |= self.ground.as_dict()
        return data


@dataclass(frozen=True)
class DarkGround:
    """The ground to image that no photo covers, by reason (ENU shapely geometries)."""

    beside_walls: BaseGeometry
    unreachable_pockets: BaseGeometry
    slivers: BaseGeometry


@dataclass(frozen=True)
class GroundCoverage:
    """How much of the ground to image the photos cover (see the module docstring).

    Areas in m²: ``ground_m2`` the ground to image, ``covered_m2`` its part under a photo,
    ``attainable_m2`` its part within reach of the flight space, and the dark rest by reason.
    ``dark`` holds the dark ground's geometry (for previews); it is not a figure.
    """

    ground_m2: float
    covered_m2: float
    attainable_m2: float
    dark_beside_walls_m2: float
    dark_unreachable_pockets_m2: float
    dark_slivers_m2: float
    dark: DarkGround | None = field(default=None, compare=False, repr=False)

    @property
    def ground_coverage(self) -> float:
        """Share of the ground to image under a photo footprint."""
        return self.covered_m2 / self.ground_m2 if self.ground_m2 > 0 else 1.0

    @property
    def attainable(self) -> float:
        """Share of the ground to image within reach of where the vehicle may fly."""
        return self.attainable_m2 / self.ground_m2 if self.ground_m2 > 0 else 1.0

    @property
    def dark_m2(self) -> float:
        return self.dark_beside_walls_m2 + self.dark_unreachable_pockets_m2 + self.dark_slivers_m2

    def as_dict(self) -> dict:
        data = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "dark"}
        return data | {"ground_coverage": self.ground_coverage, "attainable": self.attainable}


def polyline(plan: Plan) -> np.ndarray:
    """The whole flown path as one (n, 3) array, consecutive duplicates removed."""
    pts = [plan.start]
    for leg in plan.legs:
        pts.extend(leg.points)
    arr = np.asarray(pts, float)
    keep = np.ones(len(arr), bool)
    keep[1:] = np.linalg.norm(np.diff(arr, axis=0), axis=1) > 1e-6
    return arr[keep]


def path_length(points: np.ndarray) -> float:
    if len(points) < 2:
        return 0.0
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())


def turn_angles_deg(points: np.ndarray) -> np.ndarray:
    """Heading change at every interior vertex of a polyline (horizontal plane), degrees."""
    if len(points) < 3:
        return np.zeros(0)
    d = np.diff(points[:, :2], axis=0)
    d = d[np.linalg.norm(d, axis=1) > 1e-6]
    if len(d) < 2:
        return np.zeros(0)
    h = np.arctan2(d[:, 1], d[:, 0])
    turn = np.abs((np.diff(h) + np.pi) % (2 * np.pi) - np.pi)
    return np.degrees(turn)


def count_turns(points: np.ndarray) -> int:
    return int((turn_angles_deg(points) > TURN_THRESHOLD_DEG).sum())


def photo_offsets(length: float, trigger_distance: float) -> np.ndarray:
    """Distances along a sweep of its photos: one on the start line, one every trigger distance,
    one on the end line (the trigger-stop item's "trigger once"), as the autopilot takes them."""
    if trigger_distance <= 0 or length <= 0:
        return np.zeros(1) if length <= 0 else np.array([0.0, length])
    along = np.arange(0.0, length, trigger_distance)
    if length - along[-1] > 1e-6:
        along = np.append(along, length)
    return along


def photo_positions(
    sweeps: tuple[Sweep, ...], trigger_distance: float | Sequence[float]
) -> np.ndarray:
    """(n, 3) positions of the photos along the sweeps (see :func:`photo_offsets`);
    ``trigger_distance`` one for all, or each sweep's own."""
    out = []
    each = (trigger_distance if isinstance(trigger_distance, Sequence)
            else [trigger_distance] * len(sweeps))  # fmt: skip
    for s, trigger in zip(sweeps, each):
        a, b = np.asarray(s.a), np.asarray(s.b)
        length = float(np.linalg.norm(b - a))
        t = photo_offsets(length, trigger) / length if length > 0 else np.zeros(1)
        out.append(a + np.outer(t, b - a))
    return np.vstack(out) if out else np.zeros((0, 3))


def photo_footprints(
    sweeps: tuple[Sweep, ...], trigger_distance: float, footprint: tuple[float, float]
) -> list[BaseGeometry]:
    """Ground rectangles (across × along, oriented with the sweep) of every photo."""
    across, along = footprint
    shapes = []
    for s in sweeps:
        heading = math.degrees(math.atan2(s.b[1] - s.a[1], s.b[0] - s.a[0]))
        rect = box(-along / 2, -across / 2, along / 2, across / 2)
        rect = affinity.rotate(rect, heading, origin=(0, 0))
        for p in photo_positions((s,), trigger_distance):
            shapes.append(affinity.translate(rect, p[0], p[1]))
    return shapes


def coverage_ratio(plan: Plan, target: BaseGeometry, resolution: float | None = None) -> float:
    """C_ratio: share of raster cells of ``target`` whose centre is under a photo footprint.

    Each sweep tests only the raster cells in its footprint strip's bounding box (the same test
    as :func:`covered_mask`, so the same figure), not every cell of the map: a 2000 m city of
    ~1800 sweeps on a 2 m raster takes a fraction of a second instead of seconds.
    """
    if target.is_empty:
        return 1.0
    if resolution is None:
        resolution = max(0.5, min(plan.footprint) / 10)
    minx, miny, maxx, maxy = target.bounds
    xs = np.arange(minx + resolution / 2, maxx, resolution)
    ys = np.arange(miny + resolution / 2, maxy, resolution)
    gx, gy = np.meshgrid(xs, ys)
    inside = shapely.contains_xy(target, gx.ravel(), gy.ravel()).reshape(gx.shape)
    if not inside.any():
        return 1.0
    covered = np.zeros(gx.shape, bool)
    across, along = plan.footprint
    reach = math.hypot(across / 2, along / 2)  # farthest a photo images from its centre
    for s in survey_level_sweeps(plan):
        a, b = np.asarray(s.a[:2], float), np.asarray(s.b[:2], float)
        lo, hi = np.minimum(a, b) - reach, np.maximum(a, b) + reach
        i0, i1 = np.searchsorted(xs, lo[0]), np.searchsorted(xs, hi[0], side="right")
        j0, j1 = np.searchsorted(ys, lo[1]), np.searchsorted(ys, hi[1], side="right")
        if i0 >= i1 or j0 >= j1:
            continue
        sub_x, sub_y = gx[j0:j1, i0:i1].ravel(), gy[j0:j1, i0:i1].ravel()
        covered[j0:j1, i0:i1] |= _imaged_by(s, sub_x, sub_y, across, along,
                                            plan.trigger_distance).reshape(j1 - j0, i1 - i0)
    return float(covered[inside].mean())


def survey_level_sweeps(plan: Plan) -> tuple[Sweep, ...]:
    """The sweeps of ``plan`` flown at survey altitude: not those over courtyards from above the
    roofs (:attr:`~mavplan.model.Plan.footprint_scales` > 1), which image only the courtyard's
    ground, never the free space.

    Examples
    --------
    >>> from mavplan.model import Leg
    >>> leg = Leg(((0, 0, 30.0), (9, 0, 30.0)), "sweep")
    >>> len(survey_level_sweeps(Plan((leg,), leg.start, leg.end, 30.0, 20.0, 30.0, (20.0, 30.0),
    ...                                "x", 0.0, box(0, 0, 9, 9))))
    1
    """
    return tuple(s for s, k in zip(plan.sweeps, plan.footprint_scales) if k == 1.0)


def covered_mask(plan: Plan, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Which ground points (x, y) lie under at least one photo footprint taken at survey
    altitude (:func:`survey_level_sweeps`)."""
    across, along = plan.footprint
    covered = np.zeros(len(x), bool)
    for s in survey_level_sweeps(plan):
        covered |= _imaged_by(s, x, y, across, along, plan.trigger_distance)
    return covered


def _imaged_by(
    s: Sweep, x: np.ndarray, y: np.ndarray, across: float, along: float, trigger: float
) -> np.ndarray:
    """Points under a photo of sweep ``s``, in the sweep's own frame (u along, v across): a
    point is imaged when |v| ≤ across/2 and the nearest photo along the sweep is within along/2
    of it."""
    a = np.asarray(s.a[:2])
    d = np.asarray(s.b[:2]) - a
    length = float(np.hypot(*d))
    ux, uy = (d / length) if length > 0 else (1.0, 0.0)
    px, py = x - a[0], y - a[1]
    v = -px * uy + py * ux
    near = np.abs(v) <= across / 2
    u = px[near] * ux + py[near] * uy
    offsets = photo_offsets(length, trigger)
    j = np.clip(np.searchsorted(offsets, u), 1, max(1, len(offsets) - 1))
    nearest = np.minimum(
        np.abs(u - offsets[j - 1]), np.abs(u - offsets[np.minimum(j, len(offsets) - 1)])
    )
    out = np.zeros(len(x), bool)
    out[np.flatnonzero(near)[nearest <= along / 2]] = True
    return out


def footprint_union(
    sweeps: tuple[Sweep, ...], trigger_distance: float, footprint: tuple[float, float]
) -> BaseGeometry:
    """The ground under at least one photo: the union of every photo's footprint rectangle.

    Photos of a sweep no farther apart than the footprint's length touch, so a run of them is one
    rectangle; a sweep whose trigger distance is at most the footprint length (any front overlap
    ≥ 0) is a single one, from half a footprint before its first photo to half after its last.

    Parameters
    ----------
    sweeps : the sweeps as flown (camera on from ``a`` to ``b``).
    trigger_distance : metres between photos (:func:`photo_offsets`).
    footprint : (across, along) in metres.

    Returns
    -------
    A (Multi)Polygon in the sweeps' frame.

    Examples
    --------
    >>> s = Sweep((0.0, 0.0, 60.0), (100.0, 0.0, 60.0))
    >>> footprint_union((s,), 30.0, (20.0, 30.0)).bounds
    (-15.0, -10.0, 115.0, 10.0)
    """
    across, along = footprint
    if not sweeps:
        return shapely.Polygon()
    ends = np.array([(s.a[0], s.a[1], s.b[0], s.b[1]) for s in sweeps], float)
    a, d = ends[:, :2], ends[:, 2:] - ends[:, :2]
    length = np.hypot(d[:, 0], d[:, 1])
    u = np.where(length[:, None] > 0, d / np.maximum(length, 1e-12)[:, None], [1.0, 0.0])
    # A sweep whose photos touch is one rectangle; the others (trigger distance longer than
    # the footprint) are split where two photos leave a gap.
    touching = (length <= along) | ((trigger_distance > 0) & (trigger_distance <= along + 1e-9))
    k = np.flatnonzero(touching)
    rows, lo, hi = [k], [np.full(len(k), -along / 2)], [length[k] + along / 2]
    for i in np.flatnonzero(~touching):
        offsets = photo_offsets(float(length[i]), trigger_distance)
        cut = np.flatnonzero(np.diff(offsets) > along + 1e-9)
        rows.append(np.full(len(cut) + 1, i))
        lo.append(offsets[np.concatenate([[0], cut + 1])] - along / 2)
        hi.append(offsets[np.concatenate([cut, [len(offsets) - 1]])] + along / 2)
    row = np.concatenate(rows)
    o, u = a[row], u[row]
    lo, hi = np.concatenate(lo)[:, None], np.concatenate(hi)[:, None]
    n = np.column_stack([-u[:, 1], u[:, 0]]) * (across / 2)
    corners = np.stack([o + u * lo - n, o + u * hi - n, o + u * hi + n, o + u * lo + n], axis=1)
    # In flight order the rectangles zigzag across the map; sorted west to east GEOS's cascaded
    # union merges neighbours first, keeping its intermediate shapes small.
    order = np.argsort(corners[:, :, 0].mean(axis=1), kind="stable")
    return shapely.union_all(snapped_polygons(corners[order]))


def ground_coverage(
    sweeps: tuple[Sweep, ...],
    trigger_distance: float,
    footprint: tuple[float, float],
    space: FreeSpaceModel,
    d_safe: float,
    scales: Sequence[float] = (),
) -> GroundCoverage:
    """Ground coverage, attainable ground and the dark ground by reason (module docstring).

    Parameters
    ----------
    sweeps, trigger_distance, footprint : the photos, as :func:`footprint_union` takes them.
    scales : per sweep, its footprint's and trigger distance's scale
        (:attr:`~mavplan.model.Plan.footprint_scales`; none given: 1). A sweep above the survey
        altitude images only the ground of the courtyards imaged from above
        (``space.from_above``): the rest under its larger footprint is roof, or ground a wall
        hides.
    space : the problem's free space (:func:`mavplan.planning.free_space.extract_free_space`):
        ``target`` is the ground to image, ``flyable`` where the vehicle may fly, ``free_target``
        the AOI outside every D_safe zone, ``keep_out`` the footprints flown round.
    d_safe : the clearance, metres (the "beside walls" zone reaches D_safe + half the
        footprint's longer side from a keep-out footprint).

    Returns
    -------
    :class:`GroundCoverage`, its ``dark`` geometry included.

    Examples
    --------
    One 20 × 20 m tall building in a 100 × 100 m square, flown round with D_safe 5 m; the two
    sweeps beside it stop 15 m short of its walls, so a 5 m strip on either side stays dark:

    >>> from mavplan.camera import footprint_imaging
    >>> from mavplan.model import Vehicle
    >>> from mavplan.planning.free_space import extract_free_space
    >>> from mavplan.planning.problem import LocalObstacle, Problem
    >>> tower = LocalObstacle(box(40, 40, 60, 60), 100.0)
    >>> problem = Problem(box(0, 0, 100, 100), (tower,), (-10.0, -10.0),
    ...                   footprint_imaging(20, 20, 60), Vehicle(d_safe=5.0))
    >>> rows = [((0, y), (100, y)) for y in (10, 30, 70, 90)] + [((0, 50), (25, 50)),
    ...                                                         ((75, 50), (100, 50))]
    >>> sweeps = tuple(Sweep((*a, 60.0), (*b, 60.0)) for a, b in rows)
    >>> g = ground_coverage(sweeps, 20.0, (20.0, 20.0), extract_free_space(problem), 5.0)
    >>> round(g.ground_m2), round(g.dark_beside_walls_m2), round(g.ground_coverage, 4)
    (9600, 200, 0.9792)
    >>> g.attainable, g.dark_unreachable_pockets_m2, g.dark_slivers_m2
    (1.0, 0.0, 0.0)
    """
    ground = space.target
    if ground.is_empty:
        empty = shapely.Polygon()
        return GroundCoverage(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, DarkGround(empty, empty, empty))
    photos = _photographed(sweeps, trigger_distance, footprint, space, scales)
    dark = ground.difference(photos)
    near, far = min(footprint) / 2, max(footprint) / 2
    out_of_reach = ground_out_of_reach(space, near)
    walls = shapely.union_all(space.keep_out) if space.keep_out else shapely.Polygon()
    pockets = _pocket_ground(out_of_reach, space.free_target, walls, d_safe, space.over_roofs)
    in_pockets, rest = _split(dark, pockets)
    near_walls = walls.buffer(d_safe + far, quad_segs=4) if space.keep_out else walls
    beside, slivers = _split(rest, near_walls)
    return GroundCoverage(
        ground_m2=ground.area,
        covered_m2=ground.area - dark.area,
        attainable_m2=ground.area - out_of_reach.area,
        dark_beside_walls_m2=beside.area,
        dark_unreachable_pockets_m2=in_pockets.area,
        dark_slivers_m2=slivers.area,
        dark=DarkGround(beside, in_pockets, slivers),
    )


def _photographed(
    sweeps: tuple[Sweep, ...],
    trigger_distance: float,
    footprint: tuple[float, float],
    space: FreeSpaceModel,
    scales: Sequence[float],
) -> BaseGeometry:
    """The ground under a photo: the survey-altitude sweeps' footprints, and those of the
    sweeps flown higher (scale > 1: footprint and trigger distance scaled) within the
    courtyards imaged from above."""
    scales = list(scales) or [1.0] * len(sweeps)
    low = tuple(s for s, k in zip(sweeps, scales) if k == 1.0)
    parts = [footprint_union(low, trigger_distance, footprint)]
    yards = shapely.union_all([y.ground for y in space.from_above]) if space.from_above else None
    for k in sorted(set(scales) - {1.0}):
        if yards is None:
            break
        high = tuple(s for s, j in zip(sweeps, scales) if j == k)
        scaled = (footprint[0] * k, footprint[1] * k)
        parts.append(footprint_union(high, trigger_distance * k, scaled).intersection(yards))
    return parts[0] if len(parts) == 1 else shapely.union_all(parts)


def ground_out_of_reach(space: FreeSpaceModel, reach: float) -> BaseGeometry:
    """The ground to image farther than ``reach`` from where the vehicle may fly (the flight
    space and the pockets it reaches over the roofs, ``space.flyable``), less the courtyards it
    images from above the roofs (``space.from_above``); ``attainable`` is the rest, with
    ``reach`` half the footprint's shorter side.

    Parameters
    ----------
    space : the problem's free space (``target``, ``flyable``).
    reach : metres.

    Returns
    -------
    A (Multi)Polygon, part of ``space.target``.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> space = SimpleNamespace(target=box(0, 0, 30, 10), flyable=box(0, 0, 10, 10))
    >>> round(ground_out_of_reach(space, 10.0).area)
    100
    """
    # The flight space's boundary has centimetre-long segments (the closing of passages
    # narrower than MIN_PASSAGE_M) that make growing it slow; simplified by FLIGHT_SIMPLIFY_M
    # first (far below the footprint's size), the attainable area barely moves.
    flight = shapely.simplify(space.flyable, FLIGHT_SIMPLIFY_M)
    out = space.target.difference(flight.buffer(reach, quad_segs=4))
    yards = getattr(space, "from_above", ())
    return out.difference(shapely.union_all([y.ground for y in yards])) if yards else out


def _pocket_ground(
    out_of_reach: BaseGeometry,
    free_target: BaseGeometry,
    walls: BaseGeometry,
    d_safe: float,
    over_roofs: BaseGeometry,
) -> BaseGeometry:
    """The ground of the pockets, out of the camera's reach: courtyards enclosed by the keep-out
    footprints ``walls`` (holes of their union) that the vehicle does not fly into over the
    roofs (``over_roofs``: in those, the ground out of reach is the foot of their walls), and
    pieces of ``out_of_reach`` that hold free space (which then is not connected to home: a
    courtyard behind a gateway too narrow to fly through), within a D_safe ring's reach of that
    free space (which keeps the foot of the outer wall out, where such a gateway joins it to the
    courtyard's ground)."""
    rings = [shapely.Polygon(ring) for part in polygons_of(walls) for ring in part.interiors]
    yards = shapely.MultiPolygon([y for y in rings if not y.intersects(over_roofs)])
    pieces = np.asarray(polygons_of(out_of_reach), dtype=object)
    if not len(pieces):
        return shapely.Polygon()
    enclosed = out_of_reach.intersection(yards) if not yards.is_empty else shapely.Polygon()
    walled = shapely.Polygon()
    if not free_target.is_empty:
        shapely.prepare(free_target)
        walled = shapely.MultiPolygon(list(pieces[shapely.intersects(free_target, pieces)]))
    if not walled.is_empty:
        free = walled.intersection(shapely.clip_by_rect(free_target, *walled.bounds))
        walled = walled.intersection(free.buffer(POCKET_RING_FACTOR * d_safe + 0.1, quad_segs=4))
    return shapely.union_all([enclosed, walled])


def _split(geom: BaseGeometry, region: BaseGeometry) -> tuple[BaseGeometry, BaseGeometry]:
    """(``geom`` ∩ ``region``, ``geom`` − ``region``). Piece by piece: most pieces of dark ground
    lie wholly inside or outside a region, and one overlay of the few that straddle it is much
    cheaper than overlaying every piece."""
    pieces = np.asarray(polygons_of(geom), dtype=object)
    if region.is_empty or not len(pieces):
        return shapely.Polygon(), geom
    shapely.prepare(region)
    inside = shapely.covers(region, pieces)
    apart = ~shapely.intersects(region, pieces)
    mixed = shapely.MultiPolygon(list(pieces[~(inside | apart)]))
    # The pieces are disjoint: put together, not unioned.
    return (
        shapely.MultiPolygon([*pieces[inside], *polygons_of(mixed.intersection(region))]),
        shapely.MultiPolygon([*pieces[apart], *polygons_of(mixed.difference(region))]),
    )


def path_overlap(plan: Plan) -> float:
    """Metres of redundant sweep (see module docstring)."""
    sweeps = plan.sweeps
    if not sweeps:
        return 0.0
    half_along = plan.footprint[1] / 2
    bands = []
    for s in sweeps:
        a, b = np.asarray(s.a[:2]), np.asarray(s.b[:2])
        d = b - a
        n = float(np.linalg.norm(d))
        u = d / n if n > 0 else np.array([1.0, 0.0])
        line = LineString([a - u * half_along, b + u * half_along])
        bands.append(line.buffer(plan.spacing / 2, cap_style="flat"))
    total = sum(band.area for band in bands)
    union = shapely.union_all(bands).area
    return max(0.0, (total - union) / plan.spacing)


# S-curve limits of a multirotor's waypoint navigation (horizontal acceleration m/s², jerk
# m/s³), the autopilots' defaults: ArduCopter WPNAV_ACCEL 250 cm/s², WPNAV_JERK 1 m/s³; PX4
# MPC_ACC_HOR 3 m/s², MPC_JERK_AUTO 4 m/s³.
MULTIROTOR_SCURVE = {"ardupilot": (2.5, 1.0), "px4": (3.0, 4.0)}


def corner_stop_s(firmware: str, fixed_wing: bool, speed: float) -> float:
    """Seconds a full stop at a waypoint and the speed-up after it add to flying through at
    ``speed``: a jerk-limited (S-curve) change of speed by ``speed`` takes t = v/A + A/J, or
    2·√(v/J) when it never reaches A, and covers v·t/2, so the stop and the start lose t/2
    each. A fixed wing does not slow down for a turn: 0.

    Examples
    --------
    >>> round(corner_stop_s("ardupilot", False, 5.0), 2), round(corner_stop_s("px4", False, 5.0), 2)
    (4.47, 2.42)
    >>> corner_stop_s("ardupilot", True, 22.0)
    0.0
    """
    if fixed_wing:
        return 0.0
    accel, jerk = MULTIROTOR_SCURVE.get(firmware, MULTIROTOR_SCURVE["px4"])
    if speed >= accel * accel / jerk:
        return speed / accel + accel / jerk
    return 2.0 * math.sqrt(speed / jerk)


# Climb rate of a multirotor's take-off where it differs from its mission climb rate: PX4's
# MPC_TKO_SPEED (1.5 m/s; ArduCopter takes off at WPNAV_SPEED_UP, its climb rate).
TAKEOFF_RATE_MPS = {"px4": 1.5}


def takeoff_s(rise: float, speed: float, fixed_wing: bool, firmware: str) -> float:
    """Seconds of the take-off climb by ``rise`` metres.

    A multirotor climbs over home at its take-off rate (:data:`TAKEOFF_RATE_MPS`, else its
    climb rate); a fixed wing at its climb rate (flying on while it climbs; the way from where
    it levels off to the first waypoint is not counted).

    Examples
    --------
    >>> takeoff_s(30.0, 5.0, False, "px4"), takeoff_s(30.0, 5.0, False, "ardupilot")
    (20.0, 12.0)
    >>> takeoff_s(30.0, 15.0, True, "ardupilot")   # TECS_CLMB_MAX 5 m/s
    6.0
    """
    from .model import autopilot_defaults

    kind = "fixedwing" if fixed_wing else "multirotor"
    climb = autopilot_defaults(firmware, kind, speed).climb_rate
    return rise / (climb if fixed_wing else TAKEOFF_RATE_MPS.get(firmware, climb))


# PX4 holds a multirotor at each waypoint until it heads within MIS_YAW_ERR (12°) of the next
# leg (MPC_YAW_MODE 0: towards the waypoint; MIS_YAW_TMT -1: no timeout), turning at up to
# MPC_YAWRAUTO_MAX (60 °/s) with MPC_YAWRAUTO_ACC (20 °/s²): the PX4 build's parameter metadata.
PX4_YAW_ERR_DEG = 12.0
PX4_YAW_RATE_DPS = 60.0
PX4_YAW_ACCEL_DPS2 = 20.0


def turn_seconds(angles_deg: np.ndarray, speed: float, fixed_wing: bool,
                 firmware: str) -> np.ndarray:  # fmt: skip
    """Seconds each heading change (degrees) adds to flying straight on at ``speed``.

    Below :data:`TURN_THRESHOLD_DEG`: none. A fixed wing flies its turns at cruise speed:
    none. ArduCopter slows down into a turn: θ/180° of :func:`corner_stop_s`. PX4 stops at the
    waypoint and turns to the next leg before going on (:data:`PX4_YAW_ERR_DEG`): the longer of
    the full stop and the yaw (rate- and acceleration-limited) to within the yaw error; a turn
    smaller than that error costs what ArduCopter's does.

    Examples
    --------
    >>> [round(float(t), 2) for t in turn_seconds(np.array([5.0, 90, 180]), 5.0, False, "px4")]
    [0.0, 3.95, 5.8]
    >>> [round(float(t), 2) for t in turn_seconds(np.array([90.0]), 5.0, False, "ardupilot")]
    [2.24]
    """
    angles = np.asarray(angles_deg, float)
    stop = corner_stop_s(firmware, fixed_wing, speed)
    out = np.where(angles > TURN_THRESHOLD_DEG, angles / 180.0 * stop, 0.0)
    if firmware == "px4" and not fixed_wing:
        yaw = np.maximum(angles - PX4_YAW_ERR_DEG, 0.0)
        rate, accel = PX4_YAW_RATE_DPS, PX4_YAW_ACCEL_DPS2
        # beyond rate²/accel degrees the yaw reaches its full rate
        yaw_s = np.where(yaw >= rate * rate / accel, yaw / rate + rate / accel,
                         2.0 * np.sqrt(yaw / accel))  # fmt: skip
        out = np.where(angles > max(TURN_THRESHOLD_DEG, PX4_YAW_ERR_DEG),
                       np.maximum(stop, yaw_s), out)  # fmt: skip
    return out


def flight_time(points: np.ndarray, speed: float, fixed_wing: bool, altitude: float,
                firmware: str = "px4") -> float:  # fmt: skip
    """Seconds to fly the polyline ``points`` (n, 3), plus a climb to ``altitude`` and the
    descent from it (0 when ``points`` hold the take-off and the landing).

    Each segment takes the longest of its horizontal length at ``speed`` and its climb or
    descent at the autopilot's own vertical rates (:func:`mavplan.model.autopilot_defaults`);
    each heading change adds :func:`turn_seconds` (a multirotor slows down into a turn, PX4
    also turns to the next leg at the waypoint; a fixed wing flies it at cruise speed).

    Examples
    --------
    >>> pts = np.array([[0.0, 0, 0], [0, 0, 50], [100, 0, 50], [100, 100, 50]])
    >>> round(flight_time(pts, 5.0, False, 0.0, "ardupilot"), 2)   # 20 s up, 40 s, one 90° turn
    62.24
    >>> round(flight_time(pts, 15.0, True, 0.0, "ardupilot"), 2)   # ArduPlane climbs at 5 m/s
    23.33
    """
    from .model import autopilot_defaults

    limits = autopilot_defaults(firmware, "fixedwing" if fixed_wing else "multirotor", speed)
    seconds = altitude / limits.climb_rate + altitude / limits.sink_rate
    if len(points) < 2:
        return seconds
    step = np.diff(np.asarray(points, float), axis=0)
    horizontal = np.hypot(step[:, 0], step[:, 1]) / speed
    vertical = np.where(step[:, 2] > 0, step[:, 2] / limits.climb_rate,
                        -step[:, 2] / limits.sink_rate)  # fmt: skip
    turn_penalty = float(turn_seconds(turn_angles_deg(points), speed, fixed_wing, firmware).sum())
    return seconds + float(np.maximum(horizontal, vertical).sum()) + turn_penalty


def photo_triggers(plan: Plan) -> tuple[float, ...]:
    """Each sweep's trigger distance as the photo count takes it: the planning trigger
    distance scaled by the sweep's :attr:`~mavplan.model.Plan.footprint_scales` (a sweep over a
    courtyard from above the roofs triggers that much less often).

    Examples
    --------
    >>> from mavplan.model import Leg
    >>> leg = Leg(((0, 0, 45.0), (9, 0, 45.0)), "sweep")
    >>> photo_triggers(Plan((leg,), leg.start, leg.end, 30.0, 20.0, 30.0, (20.0, 30.0), "x",
    ...                     0.0, box(0, 0, 9, 9)))
    (45.0,)
    """
    return tuple(plan.trigger_distance * k for k in plan.footprint_scales)


def plan_metrics(
    plan: Plan,
    *,
    speed: float,
    fixed_wing: bool = False,
    target: BaseGeometry | None = None,
    resolution: float | None = None,
    space: FreeSpaceModel | None = None,
    d_safe: float = 0.0,
    firmware: str = "px4",
) -> PlanMetrics:
    """The figures of ``plan``. ``target``: the region of the free-space coverage (raster of
    ``resolution`` m); ``space`` (the problem's free space, with the clearance ``d_safe``):
    ground coverage too, and ``target`` defaults to its reachable free space (the pockets the
    vehicle reaches over the roofs included)."""
    if space is not None and target is None:
        target = space.reachable_all
    pts = polyline(plan)
    sweep_len = sum(leg.length for leg in plan.legs if leg.kind == "sweep")
    total = path_length(pts)
    overlap = path_overlap(plan)
    return PlanMetrics(
        path_length_m=total,
        sweep_length_m=sweep_len,
        connection_length_m=total - sweep_len,
        turns=count_turns(pts),
        sweeps=len(plan.sweeps),
        photos=len(photo_positions(plan.sweeps, photo_triggers(plan))),
        path_overlap_m=overlap,
        overlap_ratio=overlap / sweep_len if sweep_len > 0 else 0.0,
        free_space_coverage=None if target is None else coverage_ratio(plan, target, resolution),
        flight_time_s=flight_time(pts, speed, fixed_wing, plan.altitude, firmware),
        ground=None if space is None else ground_coverage(
            plan.sweeps, plan.trigger_distance, plan.footprint, space, d_safe,
            plan.footprint_scales),
    )  # fmt: skip
