"""From a 3D plan to MAVLink mission items (dialect-neutral, as a ``.plan`` stores them).

Item sequence (``shared/reference/survey-mavlink-notes.md`` §A.3 and §C):

* NAV_TAKEOFF to the takeoff altitude above home, then DO_CHANGE_SPEED to the survey speed and
  DO_SET_CAM_TRIGG_DIST (0, 0, 0): the camera off, whatever a mission flown before left it at;
* a waypoint at every corner of every connection (the detours around obstacles);
* per sweep: a waypoint at its start, DO_SET_CAM_TRIGG_DIST (trigger distance, 0, 1) — param3 = 1
  takes the first photo on the start line — a waypoint at its end, DO_SET_CAM_TRIGG_DIST (0, 0, 1)
  — stop, with one last photo on the end line;
  fixed-wing sweeps have their lead-in / overshoot waypoints around them, the camera on from the
  sweep's start to its end only: the overshoot continues the sweep's line, so the autopilot
  passes the sweep end at its finish line (ArduPlane's turn distance scales with the turn angle,
  0 here) and turns only at the overshoot, which it counts reached up to its turn distance
  early — a camera on along the overshoot would be stopped about there, short of the photos
  planned on it. An ArduPlane sweep end also carries an acceptance radius of its own
  (param2 = ``SWEEP_END_ACCEPTANCE_M``, :attr:`~mavplan.model.Vehicle.flies_to_sweep_ends`): a
  sweep ending at a wall, with no room for an overshoot, is flown to its end too, and the turn
  starts there, as the flown model has it. Fixed-wing trigger distances are the sweep's length in
  equal steps (:func:`evened_trigger`);
* RTL (default) or LAND at home.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
import shapely
from shapely.geometry import Polygon

from ..geodesy import LocalFrame
from ..model import SWEEP_END_ACCEPTANCE_M, Plan, Point3, Vehicle
from .fence import FENCE_STORAGE, fit_fence
from .items import (
    DO_CHANGE_SPEED,
    DO_SET_CAM_TRIGG_DIST,
    FRAME_GLOBAL,
    FRAME_GLOBAL_RELATIVE_ALT,
    FRAME_MISSION,
    MAV_TYPE_FIXED_WING,
    MAV_TYPE_QUADROTOR,
    NAV_LAND,
    NAV_RETURN_TO_LAUNCH,
    NAV_TAKEOFF,
    NAV_WAYPOINT,
    FencePolygon,
    Mission,
    MissionItem,
)

EndAction = Literal["rtl", "land"]
NAN = math.nan
# Fence vertices closer than this to a straight line between their neighbours are dropped: a
# fence is a safety boundary, not a survey line, and autopilots store few fence points.
FENCE_SIMPLIFY_M = 1.0
# Stop distance triggering and take one last photo on the end line (param3 = 1, "trigger once
# immediately": ArduPilot ≥ 4.1, PX4): the sweep's far edge is imaged from its end, so sweeps can
# stop half a footprint short of the area's edge (mavlink PR #746 added param3 for this).
CAMERA_STOP = (0.0, 0.0, 1.0, 0.0)
# Stop distance triggering without a photo (param3 = 0).
CAMERA_OFF = (0.0, 0.0, 0.0, 0.0)
# How much longer than its sweep a fixed wing's trigger steps are in all (evened_trigger):
# more than the sweep's length changes when its ends are written in 1e-7 degrees.
EVEN_TRIGGER_SLACK_M = 0.05
# ArduPlane wants a minimum pitch for NAV_TAKEOFF (param1, degrees); PX4 ignores it.
FIXED_WING_TAKEOFF_PITCH_DEG = 15.0


def build_mission(
    plan: Plan,
    frame: LocalFrame,
    vehicle: Vehicle,
    *,
    home_alt_amsl: float = 0.0,
    end_action: EndAction = "rtl",
    with_fence: bool = True,
) -> Mission:
    """Mission items, fence and planned home for ``plan`` flown by ``vehicle``.

    A plan draped on terrain (``plan.altitude_frame == "amsl"``) is written in
    ``MAV_FRAME_GLOBAL`` (AMSL) throughout: the takeoff climbs to ``home_alt_amsl`` + the
    takeoff height, every waypoint keeps its draped altitude; otherwise altitudes are above
    home (``MAV_FRAME_GLOBAL_RELATIVE_ALT``). Each sweep's trigger distance is
    ``plan.sweep_triggers[k]`` when the plan has them."""
    home_lon, home_lat = _lonlat(frame, [plan.start])[0]
    amsl = plan.altitude_frame == "amsl"
    nav_frame = FRAME_GLOBAL if amsl else FRAME_GLOBAL_RELATIVE_ALT
    base = home_alt_amsl if amsl else 0.0
    takeoff_alt = base + (vehicle.takeoff_altitude or plan.altitude)
    items: list[MissionItem] = [
        MissionItem(
            NAV_TAKEOFF,
            nav_frame,
            (FIXED_WING_TAKEOFF_PITCH_DEG if vehicle.is_fixed_wing else 0.0, 0.0, 0.0, NAN),
            home_lat,
            home_lon,
            takeoff_alt,
        ),
        _command(
            DO_CHANGE_SPEED,
            (0.0 if vehicle.is_fixed_wing else 1.0, vehicle.cruise_speed, -1.0, 0.0),
        ),
        # The camera off before the way to the first sweep: an autopilot keeps the trigger
        # distance of a mission that ended early (RTL mid-sweep), and would photograph on.
        _command(DO_SET_CAM_TRIGG_DIST, CAMERA_OFF),
    ]
    last: Point3 | None = None if takeoff_alt != plan.start[2] else plan.start

    def waypoint(p: Point3, accept: float = 0.0) -> None:
        nonlocal last
        if last is not None and math.dist(p, last) < 1e-6:
            return
        lon, lat = _lonlat(frame, [p])[0]
        items.append(
            MissionItem(NAV_WAYPOINT, nav_frame, (0.0, accept, 0.0, NAN), lat, lon, p[2])
        )
        last = p

    if last is None and plan.launch_heading_deg is None:  # a launch flies on from its climb
        waypoint(plan.start)
    triggers = iter(plan.sweep_triggers)
    # ArduPlane flies to a sweep end written with an acceptance radius of its own, and turns
    # there (the flown model's Vehicle.flies_to_sweep_ends): the camera runs to the end.
    end_accept = SWEEP_END_ACCEPTANCE_M if vehicle.flies_to_sweep_ends else 0.0
    for leg in plan.legs:
        if leg.kind == "sweep":
            waypoint(leg.start)
            distance = next(triggers, plan.trigger_distance)
            if vehicle.is_fixed_wing:
                distance = evened_trigger(_length(leg.points), distance)
            items.append(_command(DO_SET_CAM_TRIGG_DIST, (distance, 0.0, 1.0, 0.0)))
        for p in leg.points[1:-1]:
            waypoint(p)
        if len(leg.points) > 1:
            waypoint(leg.points[-1], end_accept if leg.kind == "sweep" else 0.0)
        if leg.kind == "sweep":
            items.append(_command(DO_SET_CAM_TRIGG_DIST, CAMERA_STOP))
    if end_action == "land":
        items.append(
            MissionItem(NAV_LAND, nav_frame, (0.0, 0.0, 0.0, NAN), home_lat, home_lon, base)
        )
    else:
        items.append(_command(NAV_RETURN_TO_LAUNCH, (0.0, 0.0, 0.0, 0.0)))

    fence, left_out = _fence(plan, frame, vehicle) if with_fence else ((), 0)
    return Mission(
        items=tuple(items),
        home=(round(home_lat, 8), round(home_lon, 8), home_alt_amsl),
        firmware=vehicle.firmware,
        vehicle_type=MAV_TYPE_FIXED_WING if vehicle.is_fixed_wing else MAV_TYPE_QUADROTOR,
        cruise_speed=vehicle.cruise_speed if vehicle.is_fixed_wing else 15.0,
        hover_speed=vehicle.cruise_speed if not vehicle.is_fixed_wing else 5.0,
        fence_polygons=fence,
        # keep-out polygons the autopilot's fence store had no room for (mavplan plan warns)
        metadata={"fence_keep_outs_left_out": left_out} if left_out else {},
    )


def evened_trigger(length: float, trigger_distance: float) -> float:
    """The trigger distance a fixed wing's sweep of ``length`` metres is flown with: the sweep
    cut into as many equal steps as ``trigger_distance`` needs, each rounded up to the
    centimetre after adding :data:`EVEN_TRIGGER_SLACK_M` to the length, so that the steps are
    no longer than ``trigger_distance`` but for that rounding (the overlap holds) and the last
    one ends just past the sweep end.

    The camera's distance trigger fires a little late each time (it checks the distance a
    few times a second), and the trigger-stop item's last photo on the end line is lost when it
    comes within the camera's trigger duration (CAM1_DURATION) of a distance photo: measured
    on ArduPlane SITL, a sweep ending 0.3 m after its last planned distance photo got one
    photo there, not two. With equal steps the stop item's photo is the sweep's last one.

    Examples
    --------
    >>> evened_trigger(141.3, 17.625)
    15.71
    >>> evened_trigger(10.0, 17.625)
    10.06
    """
    if trigger_distance <= 0 or length <= 0:
        return trigger_distance
    steps = max(1, math.ceil(length / trigger_distance - 1e-9))
    return math.ceil((length + EVEN_TRIGGER_SLACK_M) / steps * 100.0) / 100.0


def _length(points) -> float:
    pts = np.asarray(points, float).reshape(-1, 3)
    return float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())


def _command(command: int, params: tuple[float, float, float, float]) -> MissionItem:
    return MissionItem(command, FRAME_MISSION, params)


def _lonlat(frame: LocalFrame, points) -> list[tuple[float, float]]:
    pts = np.asarray(points, float).reshape(-1, 3)
    lon, lat = frame.surface_to_geodetic(pts[:, 0], pts[:, 1])
    return [(float(a), float(b)) for a, b in zip(np.atleast_1d(lon), np.atleast_1d(lat))]


def _fence(plan: Plan, frame: LocalFrame, vehicle: Vehicle) -> tuple[tuple[FencePolygon, ...], int]:
    """Inclusion: the flight boundary grown by D_safe. Exclusion: every keep-out footprint that
    reaches into the boundary (buildings above flight level, no-fly zones, AOI holes), except
    buildings the path climbs over (the waypoint graph's "top" option, paper Eq. 7-8) or passes
    within its tracking margin: fence polygons have no height on PX4 or ArduPilot, so an
    exclusion there would be breached by the planned flight itself. Those buildings are kept
    clear by the planned altitudes alone. Fitted to the fence store of ``vehicle``'s autopilot
    (:func:`mavplan.mission.fence.fit_fence`); also how many keep-outs it had no room for."""
    keep_clear = _keep_clear(plan, vehicle.limits.tracking_margin)
    inclusion = _outer(plan.boundary.buffer(vehicle.d_safe, quad_segs=2))
    if not inclusion.covers(keep_clear):
        inclusion = _outer(shapely.union(inclusion, keep_clear))
    exclusions = [_outer(f, whole=True) for f in plan.keep_out if f.intersects(plan.boundary)]
    if exclusions:
        shapely.prepare(keep_clear)  # one index of the path for all the exclusions
        crossed = shapely.intersects(keep_clear, np.asarray(exclusions, dtype=object))
        exclusions = [e for e, hit in zip(exclusions, crossed) if not hit]
    storage = FENCE_STORAGE[vehicle.firmware, vehicle.kind]
    fitted = fit_fence(inclusion, exclusions, keep_clear, storage)
    polygons = [FencePolygon(_ring_latlon(frame, fitted.inclusion), True)]
    polygons += [FencePolygon(_ring_latlon(frame, e), False) for e in fitted.exclusions]
    return tuple(polygons), fitted.left_out


def _keep_clear(plan: Plan, margin: float):
    """The planned path (home, every leg, RTL's straight line home) grown by ``margin``: what
    the fence holds and no keep-out polygon of it touches."""
    lines = [[(x, y) for x, y, _ in leg.points] for leg in plan.legs if len(leg.points) >= 2]
    lines.append([plan.end[:2], plan.start[:2]])
    path = shapely.MultiLineString([line for line in lines if len(set(line)) >= 2])
    return path.buffer(max(margin, 0.01), quad_segs=4) if not path.is_empty else \
        shapely.Point(plan.start[:2]).buffer(max(margin, 0.01))  # fmt: skip


def _outer(geom, whole: bool = False) -> Polygon:
    """Largest polygon's outer ring, simplified (fence polygons have no holes); ``whole``: grown
    by the simplification's tolerance first, so that the simplified ring still holds all of it
    (a keep-out must not cut into its building)."""
    if geom.geom_type == "MultiPolygon":
        geom = max(geom.geoms, key=lambda g: g.area)
    ring = Polygon(geom.exterior)
    if whole:
        ring = ring.buffer(FENCE_SIMPLIFY_M * 1.01, join_style="mitre", mitre_limit=2.0)
    return Polygon(shapely.simplify(ring, FENCE_SIMPLIFY_M).exterior)


def _ring_latlon(frame: LocalFrame, poly: Polygon) -> tuple[tuple[float, float], ...]:
    coords = np.asarray(poly.exterior.coords)[:-1]
    lon, lat = frame.surface_to_geodetic(coords[:, 0], coords[:, 1])
    return tuple((round(float(a), 8), round(float(b), 8)) for a, b in zip(lat, lon))
