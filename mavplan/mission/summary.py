"""Figures of a mission as stored in a file: what ``mavplan info`` prints.

Works on any mission (ours, QGC's, Mission Planner's), from the items alone: the flown polyline is
the positional items in order, the camera is on between a DO_SET_CAM_TRIGG_DIST with a distance
and the next one with 0, and photos are counted along that stretch as the autopilot takes them.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ..geodesy import LocalFrame
from ..metrics import CLIMB_RATE_MPS, DESCENT_RATE_MPS, flight_time
from .items import (
    DO_CHANGE_SPEED,
    DO_SET_CAM_TRIGG_DIST,
    FRAME_GLOBAL,
    MAV_TYPE_FIXED_WING,
    NAV_LAND,
    NAV_RETURN_TO_LAUNCH,
    NAV_TAKEOFF,
    Mission,
)


@dataclass(frozen=True)
class MissionSummary:
    items: int
    waypoints: int
    sweeps: int
    photos: int
    path_length_m: float
    flight_time_s: float
    speed_mps: float
    max_altitude_m: float
    firmware: str
    fence_polygons: int
    rally_points: int

    def as_dict(self) -> dict:
        return asdict(self)


def summarize(mission: Mission) -> MissionSummary:
    lat0, lon0, alt0 = mission.home
    frame = LocalFrame(lat0, lon0, 0.0)
    fixed_wing = mission.vehicle_type == MAV_TYPE_FIXED_WING
    speed = mission.cruise_speed if fixed_wing else mission.hover_speed
    points: list[tuple[float, float, float]] = [(0.0, 0.0, 0.0)]
    trigger = 0.0
    trigger_from: int | None = None
    photos = 0
    sweeps = 0
    waypoints = 0
    cumulative = [0.0]

    def stop_camera() -> None:
        nonlocal photos, trigger_from
        if trigger_from is not None and trigger > 0:
            photos += int(math.floor((cumulative[-1] - cumulative[trigger_from]) / trigger + 1e-9))
        trigger_from = None

    for item in mission.items:
        if item.command == DO_SET_CAM_TRIGG_DIST:
            if trigger_from is not None and item.params[0] == 0 and item.params[2] == 1:
                photos += 1  # the stop item's "trigger once" photo
            stop_camera()
            trigger = item.params[0]
            if trigger > 0:
                sweeps += 1
                trigger_from = len(points) - 1
                if item.params[2] == 1:
                    photos += 1
        elif item.command == DO_CHANGE_SPEED and item.params[1] > 0:
            speed = item.params[1]
        elif item.command in (NAV_RETURN_TO_LAUNCH, NAV_LAND):
            _append(points, cumulative, (0.0, 0.0, points[-1][2]))
        elif item.is_positional and not (item.lat == 0 and item.lon == 0):
            e, n, _ = frame.to_enu(item.lon, item.lat, 0.0)
            alt = item.alt - alt0 if item.frame == FRAME_GLOBAL else item.alt
            _append(points, cumulative, (float(e), float(n), alt))
            if item.command != NAV_TAKEOFF:
                waypoints += 1
        elif item.command == NAV_TAKEOFF:
            _append(points, cumulative, (0.0, 0.0, item.alt))
    stop_camera()
    arr = np.asarray(points)
    max_alt = float(arr[:, 2].max()) if len(arr) else 0.0
    length = cumulative[-1]
    time_s = flight_time(arr[1:], speed, fixed_wing, 0.0) if len(arr) > 2 else 0.0
    time_s += max_alt / CLIMB_RATE_MPS + max_alt / DESCENT_RATE_MPS
    return MissionSummary(
        items=len(mission.items),
        waypoints=waypoints,
        sweeps=sweeps,
        photos=photos,
        path_length_m=length,
        flight_time_s=time_s,
        speed_mps=speed,
        max_altitude_m=max_alt,
        firmware=mission.firmware,
        fence_polygons=len(mission.fence_polygons),
        rally_points=len(mission.rally_points),
    )


def _append(points: list, cumulative: list, p: tuple[float, float, float]) -> None:
    cumulative.append(cumulative[-1] + math.dist(points[-1], p))
    points.append(p)
