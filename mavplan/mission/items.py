"""MAVLink mission items as plain values, independent of any MAVLink library.

A :class:`Mission` holds the items as a ``.plan`` stores them: no home item (``Mission.home``
holds it), DO_JUMP param1 = 1-based item index. Missions mavplan builds put positional items in
``MAV_FRAME_GLOBAL_RELATIVE_ALT`` (3) and commands without a position in ``MAV_FRAME_MISSION`` (2);
missions read from files keep their frames. :func:`mavplan.mission.dialect.vehicle_items` turns
that into what a given autopilot expects on the wire (ArduPilot: home as seq 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

# MAV_CMD (common.xml)
NAV_WAYPOINT = 16
NAV_RETURN_TO_LAUNCH = 20
NAV_LAND = 21
NAV_TAKEOFF = 22
DO_JUMP = 177
DO_CHANGE_SPEED = 178
DO_SET_CAM_TRIGG_DIST = 206
NAV_FENCE_POLYGON_VERTEX_INCLUSION = 5001
NAV_FENCE_POLYGON_VERTEX_EXCLUSION = 5002
NAV_FENCE_CIRCLE_INCLUSION = 5003
NAV_FENCE_CIRCLE_EXCLUSION = 5004
NAV_RALLY_POINT = 5100

# MAV_FRAME
FRAME_GLOBAL = 0
FRAME_MISSION = 2
FRAME_GLOBAL_RELATIVE_ALT = 3
FRAME_GLOBAL_INT = 5
FRAME_GLOBAL_RELATIVE_ALT_INT = 6
FRAME_GLOBAL_TERRAIN_ALT = 10
FRAME_GLOBAL_TERRAIN_ALT_INT = 11

# MAV_AUTOPILOT / MAV_TYPE as QGC stores them in a .plan
AUTOPILOT_ARDUPILOT = 3
AUTOPILOT_PX4 = 12
MAV_TYPE_FIXED_WING = 1
MAV_TYPE_QUADROTOR = 2

# Commands whose params 5-7 are a position (the rest are "DO"/"CONDITION" commands).
POSITIONAL_COMMANDS = frozenset(
    {16, 17, 18, 19, 21, 22, 31, 82, 84, 85, 94, 189, 192, 195, 201, 4501}
    | {5000, 5001, 5002, 5003, 5004, 5100}
)
# Frames that mean the same altitude reference (an autopilot may echo the _INT variant or not).
_FRAME_CLASS = {0: 0, 5: 0, 3: 3, 6: 3, 10: 10, 11: 10}


@dataclass(frozen=True)
class MissionItem:
    """One MAVLink mission item: command, frame, params 1-4 and params 5-7 (lat, lon, alt).

    NaN in a param means "unset / autopilot default", as in MAVLink and QGC's ``null``.
    """

    command: int
    frame: int
    params: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    lat: float = 0.0
    lon: float = 0.0
    alt: float = 0.0
    autocontinue: bool = True

    @property
    def is_positional(self) -> bool:
        return self.command in POSITIONAL_COMMANDS

    def same_as(self, other: MissionItem, *, deg_tol: float = 1e-7, alt_tol: float = 0.01) -> bool:
        """Semantic equality: float32 params, lat/lon within ``deg_tol``, alt within ``alt_tol``.

        Positional items must use equivalent frames (3 ≡ 6, 0 ≡ 5, 10 ≡ 11); the frame of a
        command without a position carries no meaning and is not compared.
        """
        if self.command != other.command or self.autocontinue != other.autocontinue:
            return False
        for p, q in zip(self.params, other.params):
            if not _float32_equal(p, q):
                return False
        if self.is_positional:
            if _FRAME_CLASS.get(self.frame, self.frame) != _FRAME_CLASS.get(
                other.frame, other.frame
            ):
                return False
            return (
                _close(self.lat, other.lat, deg_tol)
                and _close(self.lon, other.lon, deg_tol)
                and _close(self.alt, other.alt, alt_tol)
            )
        return True


def _float32_equal(p: float, q: float) -> bool:
    if math.isnan(p) or math.isnan(q):
        return math.isnan(p) and math.isnan(q)
    return abs(p - q) <= max(1e-6, 1e-6 * abs(p))


def _close(p: float, q: float, tol: float) -> bool:
    if math.isnan(p) or math.isnan(q):
        return math.isnan(p) and math.isnan(q)
    return abs(p - q) <= tol + 1e-12


@dataclass(frozen=True)
class FencePolygon:
    """A geofence polygon: vertices (lat, lon), not closed; ``inclusion`` False = keep out."""

    vertices: tuple[tuple[float, float], ...]
    inclusion: bool


@dataclass(frozen=True)
class FenceCircle:
    center: tuple[float, float]
    radius: float
    inclusion: bool


@dataclass(frozen=True)
class Mission:
    """What a ``.plan`` holds: mission items, planned home, geofence and rally points.

    ``home`` is (lat, lon, alt AMSL). ``items`` are dialect-neutral (see module docstring).
    """

    items: tuple[MissionItem, ...]
    home: tuple[float, float, float]
    firmware: str = "px4"
    vehicle_type: int = MAV_TYPE_QUADROTOR
    cruise_speed: float = 15.0
    hover_speed: float = 5.0
    fence_polygons: tuple[FencePolygon, ...] = ()
    fence_circles: tuple[FenceCircle, ...] = ()
    rally_points: tuple[tuple[float, float, float], ...] = ()
    metadata: dict = field(default_factory=dict, compare=False)
