"""Terrain following: the ground under the plan, buildings standing on it, and a plan draped on it.

The planner's stages work in *height above ground* (HAG): z of a planned leg is the height above
the ground below it, obstacles' heights are heights above the ground the path flies over. On flat
ground (:class:`FlatGround`, today's behaviour) that is the height above home. With a DEM the
pipeline

1. plans with the footprint at the lowest height above ground a sweep may fly
   (:func:`terrain_imaging`: ``altitude − tolerance``), so side overlap never drops below the asked
   one;
2. stands every building on the ground (:func:`standing_obstacles`): its top is the ground at its
   footprint (the median of the DEM under it) + its height, and the height the planner sees is
   that top over the *lowest* ground within D_safe of it, plus the tolerance, so the rule the
   planner keeps in HAG space keeps D_safe over the real roof after draping;
3. drapes the HAG plan on the ground (:func:`follow_terrain`): along every leg the ground is
   sampled finely and the flown altitude (AMSL) is the fewest straight pieces that keep the
   height above ground within ``tolerance`` of the planned height at every sample, and at least
   H_min — with the vehicle's climb and sink limits where it has them (:func:`slope_limits`).
   Waypoints are added where the pieces meet. Each sweep's trigger distance follows from the
   lowest height above ground on it, so front overlap never drops below the asked one.

Nothing here reads a file: the ground is any object with :class:`GroundModel`'s ``heights``
(:class:`mavplan.inputs.terrain.Ground` for a DEM).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Protocol

import numpy as np
import shapely
from shapely.geometry import Polygon

from ..camera import Imaging
from ..errors import InputError, PlanningError
from ..model import Leg, Plan, Point3, Vehicle
from .clearance import check_planned_clear, obstacle_set
from .problem import LocalObstacle

# The profile is kept this much inside the tolerance band (at most a quarter of it), so that the
# altitudes rounded in the file and the ground between samples stay within the tolerance.
BAND_MARGIN_M = 0.5
# Ground samples along the path: at most this far apart, and at most a quarter of a DEM cell.
MAX_SAMPLE_STEP_M = 1.0
# Ground under a building's footprint and within D_safe of it: sampled on a grid this fine at
# most (and a DEM cell at least, when the cells are coarser than that).
FOOTPRINT_SAMPLE_M = 2.0
# Grid points inside one footprint at most (a large one is sampled coarser inside; its
# boundary keeps the fine step).
MAX_FOOTPRINT_SAMPLES = 100
# At most this many samples replace one interval where the ground is steep (a cliff).
MAX_REFINE = 64


class GroundModel(Protocol):
    """The ground's height at ENU points: ``heights(x, y)`` → z (same shape; NaN = unknown).

    ``resolution_m`` is the horizontal detail of the data (a DEM's cell size): the ground is
    sampled finer than that along the path.
    """

    resolution_m: float

    def heights(self, x: np.ndarray, y: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class FlatGround:
    """Ground at one height everywhere (``z``): without a DEM, the ground is home's.

    Examples
    --------
    >>> FlatGround(12.0).heights(np.array([0.0, 5.0]), np.array([1.0, 2.0])).tolist()
    [12.0, 12.0]
    """

    z: float = 0.0
    resolution_m: float = math.inf

    def heights(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return np.full(np.shape(x), float(self.z))


@dataclass(frozen=True)
class SlopeLimits:
    """Steepest climb and descent the vehicle flies, in metres per horizontal metre (None: any)."""

    climb: float | None = None
    sink: float | None = None


def slope_limits(vehicle: Vehicle) -> SlopeLimits:
    """The vehicle's climb / sink limits as slopes at its cruise speed.

    A fixed wing flies at its cruise speed and climbs / sinks at most at the rates in force
    (:attr:`~mavplan.model.Vehicle.limits`: the ones given, else the autopilot's defaults),
    so its profile over the ground is limited to rate / speed. A multirotor has no slope
    limit: ArduCopter and PX4 fly the straight 3D line between waypoints and slow down along
    it until its vertical speed is within their limits.

    Examples
    --------
    >>> slope_limits(Vehicle(kind="fixedwing", cruise_speed=20.0, climb_rate=5.0, sink_rate=2.0))
    SlopeLimits(climb=0.25, sink=0.1)
    >>> slope_limits(Vehicle())
    SlopeLimits(climb=None, sink=None)
    """
    if not vehicle.is_fixed_wing:
        return SlopeLimits(None, None)
    limits = vehicle.limits
    speed = vehicle.cruise_speed

    def slope(rate: float) -> float | None:
        return None if rate <= 0 else float(rate) / speed

    return SlopeLimits(slope(limits.climb_rate), slope(limits.sink_rate))


def terrain_imaging(imaging: Imaging, tolerance: float, h_min: float = 0.0) -> Imaging:
    """``imaging`` with the footprint it has at the lowest height above ground a sweep may fly
    (``altitude − tolerance``, not below ``h_min``), the altitude kept: sweeps spaced by that
    footprint keep at least the asked side overlap anywhere in the band.

    Parameters
    ----------
    imaging : the camera at the survey altitude (above ground).
    tolerance : metres the height above ground may differ from the altitude.
    h_min : the lowest height above ground the vehicle flies.

    Returns
    -------
    Imaging whose footprint (and so spacing and trigger distance) is scaled by
    ``lowest / altitude``.

    Examples
    --------
    >>> from mavplan.camera import footprint_imaging
    >>> terrain_imaging(footprint_imaging(40, 30, 60), 6).footprint_across
    36.0
    """
    altitude = imaging.altitude
    if not 0 <= tolerance < altitude:
        raise InputError(
            f"terrain tolerance {tolerance:g} m must be at least 0 and less than the altitude "
            f"({altitude:g} m); give a smaller --terrain-tolerance"
        )
    scale = max(altitude - tolerance, h_min) / altitude
    return replace(
        imaging,
        footprint_across=imaging.footprint_across * scale,
        footprint_along=imaging.footprint_along * scale,
    )


@dataclass(frozen=True)
class StandingObstacles:
    """Obstacles on the ground: ``planning`` as the HAG planner sees them, ``tops`` with their
    top above the ground datum (AMSL for a DEM; inf for no-fly zones), ``ground`` the ground
    height at each footprint (median of the samples under it)."""

    planning: tuple[LocalObstacle, ...]
    tops: tuple[LocalObstacle, ...]
    ground: tuple[float, ...]


def standing_obstacles(
    obstacles: tuple[LocalObstacle, ...], ground: GroundModel, d_safe: float, tolerance: float
) -> StandingObstacles:
    """Stand each obstacle on the ground at its footprint.

    Its top is the median ground under the footprint + its height. The planner, which keeps
    D_safe in height above the ground below the path, is given the height of that top over the
    lowest ground within D_safe of the footprint, plus ``tolerance`` (the draped path may fly
    that much below the planned height): where the draped path is at least the planned height −
    ``tolerance`` above the ground, it is at least D_safe above the roof.

    Parameters
    ----------
    obstacles : buildings (height above their ground) and no-fly zones (inf), ENU.
    ground : the ground model.
    d_safe : the clearance kept from obstacles.
    tolerance : how far below its planned height above ground the draped path may fly.

    Returns
    -------
    StandingObstacles; an obstacle with no ground known near it (outside the DEM area, so
    beyond the flight boundary) keeps its height (+ tolerance) and stands on ground 0.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> s = standing_obstacles((LocalObstacle(box(0, 0, 10, 10), 20.0),), FlatGround(5.0), 10, 2)
    >>> s.planning[0].height, s.tops[0].height
    (22.0, 25.0)
    """
    finite = [i for i, o in enumerate(obstacles) if math.isfinite(o.height)]
    under = _sampled(ground, [obstacles[i].footprint for i in finite], np.nanmedian)
    grown = shapely.buffer(np.asarray([obstacles[i].footprint for i in finite], dtype=object),
                           d_safe, quad_segs=4)  # fmt: skip
    near = _sampled(ground, list(grown), np.nanmin)
    planning, tops, grounds = list(obstacles), list(obstacles), [0.0] * len(obstacles)
    for k, i in enumerate(finite):
        o = obstacles[i]
        base, low = under[k], near[k]
        if not math.isfinite(base):
            base, low = 0.0, 0.0
        top = base + o.height
        planning[i] = replace(o, height=top - min(low, base) + tolerance)
        tops[i] = replace(o, height=top)
        grounds[i] = base
    return StandingObstacles(tuple(planning), tuple(tops), tuple(grounds))


def _sampled(ground: GroundModel, polygons: list[Polygon], reduce) -> list[float]:
    """``reduce`` (nanmedian / nanmin) of the ground in each polygon: at its boundary (every
    grid step: the lowest ground of a slope or a hilltop's flank is there), its centroid and a
    grid of at most :data:`MAX_FOOTPRINT_SAMPLES` points inside (a hollow); NaN where none is
    known. One ground query for all polygons."""
    if not polygons:
        return []
    res = ground.resolution_m
    step = max(FOOTPRINT_SAMPLE_M, min(res, 10.0)) if math.isfinite(res) else FOOTPRINT_SAMPLE_M
    geoms = np.asarray(polygons, dtype=object)
    bounds = shapely.bounds(geoms)
    w, h = bounds[:, 2] - bounds[:, 0], bounds[:, 3] - bounds[:, 1]
    steps = np.maximum(step, np.sqrt(w * h / MAX_FOOTPRINT_SAMPLES))
    nx = np.maximum(1, np.ceil(w / steps)).astype(int)
    ny = np.maximum(1, np.ceil(h / steps)).astype(int)
    owner = np.repeat(np.arange(len(geoms)), nx * ny)
    local = np.arange(len(owner)) - np.repeat(np.cumsum(nx * ny) - nx * ny, nx * ny)
    gx = bounds[owner, 0] + steps[owner] * (local % nx[owner] + 0.5)
    gy = bounds[owner, 1] + steps[owner] * (local // nx[owner] + 0.5)
    inside = shapely.contains_xy(geoms[owner], gx, gy)
    rings = shapely.segmentize(shapely.get_exterior_ring(geoms), step)
    ring, ring_owner = shapely.get_coordinates(rings, return_index=True)
    centre = shapely.get_coordinates(shapely.centroid(geoms))
    xs = np.concatenate([gx[inside], ring[:, 0], centre[:, 0]])
    ys = np.concatenate([gy[inside], ring[:, 1], centre[:, 1]])
    who = np.concatenate([owner[inside], ring_owner, np.arange(len(geoms))])
    order = np.argsort(who, kind="stable")
    z = np.asarray(ground.heights(xs[order], ys[order]), float)
    groups = np.split(z, np.cumsum(np.bincount(who, minlength=len(geoms)))[:-1])
    return [float(reduce(v)) if np.isfinite(v).any() else math.nan for v in groups]


@dataclass(frozen=True)
class TerrainReport:
    """What draping did: heights above ground on the sweeps (min, max) and on the whole path
    (min), the waypoints it added, the ground's range under the path, each sweep's trigger
    distance."""

    sweep_hag: tuple[float, float]
    path_hag_min: float
    waypoints_added: int
    ground_range: tuple[float, float]
    sweep_triggers: tuple[float, ...]


@dataclass(frozen=True)
class _Samples:
    """The path sampled along its horizontal length: per sample its distance ``s``, position,
    planned HAG ``zp``, ground ``g``, the segment it lies on; ``vertex`` marks the path's own
    vertices; ``runs`` are index ranges between vertical segments."""

    s: np.ndarray
    x: np.ndarray
    y: np.ndarray
    zp: np.ndarray
    g: np.ndarray
    segment: np.ndarray
    vertex: np.ndarray
    runs: tuple[tuple[int, int], ...]


def follow_terrain(
    plan: Plan,
    ground: GroundModel,
    *,
    tolerance: float,
    h_min: float,
    along_per_m: float,
    front_overlap: float,
    limits: SlopeLimits = SlopeLimits(),
    tops: tuple[LocalObstacle, ...] = (),
    d_safe: float = 0.0,
) -> tuple[Plan, TerrainReport]:
    """Drape the HAG ``plan`` on ``ground``: the same horizontal path, altitudes above the
    ground datum (AMSL for a DEM), waypoints added where the ground changes.

    Parameters
    ----------
    plan : a planner's plan, z = height above the ground below (the problem's HAG space).
    ground : the ground model.
    tolerance : the height above ground stays within this of the planned height (m).
    h_min : and never below this (m).
    along_per_m : the camera footprint's length along the track per metre of height above
        ground (for each sweep's trigger distance).
    front_overlap : percent, for the trigger distance.
    limits : the vehicle's steepest climb and descent (slopes), if it has them.
    tops : the obstacles with their tops above the datum (:class:`StandingObstacles`), checked
        with ``d_safe`` against the draped path (the clearance rule, exactly).

    Returns
    -------
    (plan, report): the plan's ``altitude_frame`` is ``"amsl"``, its ``sweep_triggers`` the
    trigger distance of each sweep from the lowest height above ground on it.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> leg = Leg(((0.0, 0.0, 60.0), (100.0, 0.0, 60.0)), "sweep")
    >>> flat = Plan((leg,), leg.start, leg.end, 60.0, 20.0, 10.0, (40.0, 30.0), "x", 0.0,
    ...             box(-10, -10, 110, 10))
    >>> draped, report = follow_terrain(flat, FlatGround(100.0), tolerance=5, h_min=25,
    ...                                 along_per_m=0.5, front_overlap=70)
    >>> draped.legs[0].points, report.sweep_triggers
    (((0.0, 0.0, 160.0), (100.0, 0.0, 160.0)), (8.96,))
    """
    margin = min(BAND_MARGIN_M, tolerance / 4)
    band = tolerance - margin
    vertices, leg_of_segment = _polyline(plan)
    step = min(MAX_SAMPLE_STEP_M, ground.resolution_m / 4)
    smp = _sample(vertices, ground, step, margin)
    bad = ~np.isfinite(smp.g)
    if bad.any():
        raise PlanningError(
            f"the ground is unknown under the path at ({smp.x[bad][0]:.0f}, "
            f"{smp.y[bad][0]:.0f}) m from the AOI's centre; give a DEM that covers it"
        )
    target = smp.g + smp.zp
    lo = smp.g + np.maximum(smp.zp - band, h_min)
    hi = np.maximum(smp.g + smp.zp + band, lo)
    z = np.empty_like(target)
    breaks = np.zeros(len(z), bool)
    for a, b in smp.runs:
        idx, zb = _fit_profile(smp.s[a:b], lo[a:b], hi[a:b], target[a:b], limits,
                               smp.vertex[a:b])  # fmt: skip
        z[a:b] = np.interp(smp.s[a:b], smp.s[a:b][idx], zb)
        breaks[a + idx] = True
    draped_legs = _draped_legs(plan, smp, z, breaks, leg_of_segment)
    hag = z - smp.g
    low, high = _sweep_extremes(plan, smp, hag, leg_of_segment)
    # The ground between samples may be up to margin / 2 nearer (see _sample).
    triggers = tuple(
        math.floor(along_per_m * (h - margin / 2) * (100 - front_overlap)) / 100 for h in low
    )
    report = TerrainReport(
        sweep_hag=(float(low.min()), float(high.max())) if len(low) else (math.nan, math.nan),
        path_hag_min=float(hag.min()),
        waypoints_added=int((breaks & ~smp.vertex).sum()),
        ground_range=(float(smp.g.min()), float(smp.g.max())),
        sweep_triggers=triggers,
    )
    first, last = draped_legs[0].start, draped_legs[-1].end
    draped = replace(plan, legs=draped_legs, start=first, end=last, altitude_frame="amsl",
                     sweep_triggers=triggers)  # fmt: skip
    if tops:
        _check_tops(draped, tops, d_safe)
    return draped, report


def _polyline(plan: Plan) -> tuple[np.ndarray, np.ndarray]:
    """The path's vertices in flight order (consecutive duplicates dropped) and, per segment,
    the index of the leg it belongs to."""
    pts: list[Point3] = [plan.start]
    owner: list[int] = []
    for k, leg in enumerate(plan.legs):
        for p in leg.points:
            if math.dist(p, pts[-1]) > 1e-9:
                pts.append(p)
                owner.append(k)
    return np.asarray(pts, float), np.asarray(owner, int)


def _sample(vertices: np.ndarray, ground: GroundModel, step: float, margin: float) -> _Samples:
    """Samples every ``step`` metres (at most) of each segment, its first vertex included, and
    the last vertex; a vertical segment (no horizontal length) ends a run.

    Between samples the profile is straight and the ground may not be (a cliff in the DEM is a
    ramp one cell wide, with a kink at each end): where the ground changes by more than
    ``2 · margin`` from one sample to the next, that interval is sampled finer, so that the
    ground between samples strays less than ``margin / 2`` from the straight line through them.
    """
    d = np.hypot(*np.diff(vertices[:, :2], axis=0).T)
    counts = np.where(d > 1e-9, np.maximum(1, np.ceil(d / step)).astype(int), 1)
    segment = np.repeat(np.arange(len(d)), counts)
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])
    t = (np.arange(len(segment)) - first[segment]) / counts[segment]
    g = _ground_at(vertices, segment, t, ground)
    # Intervals to refine: each sample to the next (the next segment's start counts as t = 1).
    t_next = np.where(np.r_[segment[1:] == segment[:-1], False], np.r_[t[1:], 1.0], 1.0)
    g_next = np.r_[g[1:], ground.heights(vertices[-1:, 0], vertices[-1:, 1])]
    rise = np.nan_to_num(np.abs(g_next - g))
    unit = 2 * max(margin, 0.1)
    extra = np.where(d[segment] > 1e-9, np.clip(np.ceil(rise / unit), 1, MAX_REFINE), 1)
    extra = extra.astype(int)
    if (extra > 1).any():
        rep = np.repeat(np.arange(len(t)), extra)
        j = np.arange(len(rep)) - np.repeat(np.cumsum(extra) - extra, extra)
        t = t[rep] + (t_next[rep] - t[rep]) * j / extra[rep]
        segment = segment[rep]
        g_new = _ground_at(vertices, segment, t, ground)
        g = np.where(j == 0, g[rep], g_new)
    p, q = vertices[segment], vertices[segment + 1]
    xyz = np.vstack([p + (q - p) * t[:, None], vertices[-1]])
    g = np.r_[g, g_next[-1]]
    vertex = np.r_[t == 0, True]
    segment = np.r_[segment, len(d) - 1]
    s_seg = np.concatenate([[0.0], np.cumsum(d)])
    s = np.r_[s_seg[segment[:-1]] + d[segment[:-1]] * t, s_seg[-1]]
    # Vertical segments: the sample at their start ends a run, the next run begins at their end.
    starts = np.flatnonzero(vertex)
    cuts = sorted({int(starts[v]) + 1 for v in np.flatnonzero(d <= 1e-9)})
    bounds = [0, *cuts, len(xyz)]
    runs = tuple((a, b) for a, b in zip(bounds, bounds[1:]) if b > a)
    return _Samples(s, xyz[:, 0], xyz[:, 1], xyz[:, 2], g, segment, vertex, runs)


def _ground_at(vertices: np.ndarray, segment: np.ndarray, t: np.ndarray, ground) -> np.ndarray:
    p, q = vertices[segment], vertices[segment + 1]
    xy = p[:, :2] + (q[:, :2] - p[:, :2]) * t[:, None]
    return np.asarray(ground.heights(xy[:, 0], xy[:, 1]), float)


def _fit_profile(
    s: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    target: np.ndarray,
    limits: SlopeLimits,
    vertex: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """The fewest-pieces (greedy) piecewise-linear z(s) with lo ≤ z ≤ hi at every sample.

    From an anchor, a straight piece is extended while some slope keeps it in every sample's
    band so far (the feasible slopes narrow to an interval). Where the next sample would empty
    the interval, the piece ends — at the path's last vertex in it when it has one (a waypoint
    there anyway: no waypoint added, and a straight sweep stays one piece), else at the last
    sample — with the slope nearest the target's, and the next piece starts there. With slope
    limits the bands are first narrowed to what the vehicle can fly (a climb starts early
    enough before rising ground); where even that cannot stay in the band, staying above its
    floor wins. Returns the break samples' indices and z there.
    """
    lo_a, hi_a = _slope_limited(s, lo, hi, limits)
    s_min = -limits.sink if limits.sink is not None else -math.inf
    s_max = limits.climb if limits.climb is not None else math.inf
    # Plain lists: this loop visits every sample one by one, and indexing a list avoids
    # numpy's per-scalar overhead.
    S, LO, HI, T, V = (a.tolist() for a in (s, lo_a, hi_a, target, vertex))
    n = len(S)
    za = min(max(T[0], LO[0]), HI[0])
    idx, zs = [0], [za]
    a, mlo, mhi = 0, s_min, s_max
    # The latest vertex sample in the current piece and the feasible slopes up to it.
    vk, vlo, vhi = -1, s_min, s_max
    j = 1
    while j < n:
        ds = S[j] - S[a]
        nlo = (LO[j] - za) / ds
        nhi = (HI[j] - za) / ds
        if nlo < mlo:
            nlo = mlo
        if nhi > mhi:
            nhi = mhi
        if nlo <= nhi:
            mlo, mhi = nlo, nhi
            if V[j]:
                vk, vlo, vhi = j, mlo, mhi
            j += 1
            continue
        if vk > a:
            k, klo, khi = vk, vlo, vhi
        else:
            k, klo, khi = j - 1, mlo, mhi
        if k == a:  # rounding at a one-sample piece: take the sample's band as it is
            za = min(max(za, LO[j]), HI[j])
            a, mlo, mhi, vk = j, s_min, s_max, -1
            idx.append(j)
            zs.append(za)
            j += 1
            continue
        slope = min(max((T[k] - za) / (S[k] - S[a]), klo), khi)
        za = za + slope * (S[k] - S[a])
        a, mlo, mhi, vk = k, s_min, s_max, -1
        idx.append(k)
        zs.append(za)
        j = k + 1
    if idx[-1] != n - 1:
        slope = min(max((T[-1] - za) / (S[-1] - S[a]), mlo), mhi)
        idx.append(n - 1)
        zs.append(za + slope * (S[-1] - S[a]))
    return np.asarray(idx), np.asarray(zs)


def _slope_limited(
    s: np.ndarray, lo: np.ndarray, hi: np.ndarray, limits: SlopeLimits
) -> tuple[np.ndarray, np.ndarray]:
    """The band narrowed to what a vehicle with these climb / sink slopes can follow: the floor
    raised so that rising ground ahead can be climbed in time (and falling ground not left too
    fast), the ceiling lowered likewise; the floor wins where the two cross."""
    if limits.climb is None and limits.sink is None:
        return lo, hi
    climb = limits.climb if limits.climb is not None else math.inf
    sink = limits.sink if limits.sink is not None else math.inf
    lo, hi = lo.copy(), hi.copy()
    ds = np.diff(s)
    for i in range(len(s) - 2, -1, -1):  # reach the next floor climbing at most `climb`
        lo[i] = max(lo[i], lo[i + 1] - climb * ds[i])
        hi[i] = min(hi[i], hi[i + 1] + sink * ds[i])
    for i in range(1, len(s)):  # and leave the last floor sinking at most `sink`
        lo[i] = max(lo[i], lo[i - 1] - sink * ds[i - 1])
        hi[i] = min(hi[i], hi[i - 1] + climb * ds[i - 1])
    return lo, np.maximum(hi, lo)


def _draped_legs(
    plan: Plan, smp: _Samples, z: np.ndarray, breaks: np.ndarray, leg_of_segment: np.ndarray
) -> tuple[Leg, ...]:
    """The plan's legs with every vertex at its draped z and the profile's breaks inserted.

    Samples come in flight order, so the kept samples of leg k are one slice of them; the leg
    ends where the next leg's first sample (its own last vertex) is."""
    kept = np.flatnonzero(smp.vertex | breaks)
    owner = leg_of_segment[smp.segment[kept]]
    points = [(float(smp.x[i]), float(smp.y[i]), float(z[i])) for i in kept]
    legs = []
    for k, leg in enumerate(plan.legs):
        lo = int(np.searchsorted(owner, k, "left"))
        hi = int(np.searchsorted(owner, k, "right"))
        end = min(hi, len(points) - 1)
        pts = list(dict.fromkeys(points[lo:hi] + [points[end]]))
        legs.append(Leg(tuple(pts * 2 if len(pts) == 1 else pts), leg.kind))
    return tuple(legs)


def _sweep_of_segment(plan: Plan, leg_of_segment: np.ndarray) -> np.ndarray:
    """Per segment: the index of the sweep it belongs to, or −1."""
    number = -np.ones(len(plan.legs), int)
    sweeps = [k for k, leg in enumerate(plan.legs) if leg.kind == "sweep"]
    number[sweeps] = np.arange(len(sweeps))
    return number[leg_of_segment]


def _sweep_extremes(
    plan: Plan, smp: _Samples, hag: np.ndarray, leg_of_segment: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Lowest and highest height above ground on each sweep (its end vertex included: the
    sample after each of its samples)."""
    sweep_of = _sweep_of_segment(plan, leg_of_segment)[smp.segment]
    after = np.concatenate([[-1], sweep_of[:-1]])
    count = len(plan.sweeps)
    low, high = np.full(count, np.inf), np.full(count, -np.inf)
    for owner in (sweep_of, after):
        m = owner >= 0
        np.minimum.at(low, owner[m], hag[m])
        np.maximum.at(high, owner[m], hag[m])
    return low, high


def _check_tops(plan: Plan, tops: tuple[LocalObstacle, ...], d_safe: float) -> None:
    """The clearance rule against the buildings' real tops: no draped point within D_safe of a
    footprint lower than its top + D_safe (a mavplan bug if it ever fails)."""
    points = [plan.start, *(p for leg in plan.legs for p in leg.points)]
    check_planned_clear(obstacle_set(tops, d_safe), tops, points,
                        "the terrain-following path", "the input files and the DEM")
