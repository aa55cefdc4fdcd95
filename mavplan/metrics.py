"""The paper's evaluation criteria (§4), computed the same way for every planner.

Definitions (stable: benchmarks and the docs rely on them):

* **path length** — 3D length of the flight path from the start p to the end q (takeoff climb and
  landing excluded: they are the same for every planner).
* **turns** — vertices of the flown polyline where the heading changes by more than
  :data:`TURN_THRESHOLD_DEG` (a detour corner counts like a sweep-end turn).
* **photos** — along every sweep, one photo on its start line, one every trigger distance after it
  and one on its end line (DO_SET_CAM_TRIGG_DIST with param3 = 1 at start and at stop).
* **coverage ratio** C_ratio — fraction of the cells of a raster of the target region (the
  reachable free space) whose centre lies under at least one photo footprint.
* **path overlapping** — metres of sweep that re-image ground another sweep already images:
  (Σ area of each sweep's band − area of the union of the bands) / spacing, where a sweep's band is
  the strip one *spacing* wide centred on it, extended by half a footprint at each end. Adjacent
  sweeps at exactly the spacing do not overlap (planned side overlap is not counted), so this
  measures redundant flying only; ``overlap_ratio`` divides it by the total sweep length.
* **estimated flight time** — horizontal path at cruise speed, plus per turn the time to slow down
  and speed up again scaled by the turn angle (θ/180° · v/a), plus climb and descent at
  :data:`CLIMB_RATE_MPS` / :data:`DESCENT_RATE_MPS`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import LineString, box
from shapely.geometry.base import BaseGeometry

from .model import Plan, Sweep

TURN_THRESHOLD_DEG = 10.0
CLIMB_RATE_MPS = 2.5
DESCENT_RATE_MPS = 1.5
MULTIROTOR_ACCEL_MPS2 = 1.0
FIXED_WING_ACCEL_MPS2 = 0.5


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
    coverage_ratio: float | None
    flight_time_s: float

    def as_dict(self) -> dict:
        return asdict(self)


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


def photo_positions(sweeps: tuple[Sweep, ...], trigger_distance: float) -> np.ndarray:
    """(n, 3) positions of the photos along the sweeps (see :func:`photo_offsets`)."""
    out = []
    for s in sweeps:
        a, b = np.asarray(s.a), np.asarray(s.b)
        length = float(np.linalg.norm(b - a))
        t = photo_offsets(length, trigger_distance) / length if length > 0 else np.zeros(1)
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
    for s in plan.sweeps:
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


def covered_mask(plan: Plan, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Which ground points (x, y) lie under at least one photo footprint."""
    across, along = plan.footprint
    covered = np.zeros(len(x), bool)
    for s in plan.sweeps:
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


def flight_time(points: np.ndarray, speed: float, fixed_wing: bool, altitude: float) -> float:
    accel = FIXED_WING_ACCEL_MPS2 if fixed_wing else MULTIROTOR_ACCEL_MPS2
    turns = turn_angles_deg(points)
    turn_penalty = float((turns[turns > TURN_THRESHOLD_DEG] / 180.0).sum()) * speed / accel
    horizontal = path_length(points[:, :2]) if len(points) else 0.0
    return (
        horizontal / speed + turn_penalty + altitude / CLIMB_RATE_MPS + altitude / DESCENT_RATE_MPS
    )


def plan_metrics(
    plan: Plan,
    *,
    speed: float,
    fixed_wing: bool = False,
    target: BaseGeometry | None = None,
    resolution: float | None = None,
) -> PlanMetrics:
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
        photos=len(photo_positions(plan.sweeps, plan.trigger_distance)),
        path_overlap_m=overlap,
        overlap_ratio=overlap / sweep_len if sweep_len > 0 else 0.0,
        coverage_ratio=None if target is None else coverage_ratio(plan, target, resolution),
        flight_time_s=flight_time(pts, speed, fixed_wing, plan.altitude),
    )
