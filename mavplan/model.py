"""The things a surveyor names, as small immutable values.

Geodetic inputs (:class:`Area`, :class:`Obstacle`) are in WGS84 with shapely coordinates in
(lon, lat) order, as in GeoJSON. Everything the planner produces (:class:`Sweep`, :class:`Leg`,
:class:`Plan`) is in the local ENU frame of :mod:`mavplan.geodesy`, in metres, z = height above
home.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

from shapely.geometry import Polygon

Point3 = tuple[float, float, float]

VehicleKind = Literal["multirotor", "fixedwing"]
Firmware = Literal["px4", "ardupilot"]
LegKind = Literal["sweep", "connection", "lead_in", "overshoot"]
AltitudeFrame = Literal["home", "amsl"]


@dataclass(frozen=True)
class Area:
    """Area of interest: a WGS84 polygon, coordinates (lon, lat); holes are no-fly."""

    polygon: Polygon
    name: str = "aoi"


@dataclass(frozen=True)
class Obstacle:
    """A building (footprint + height above ground) or a no-fly zone (height = inf)."""

    footprint: Polygon
    height: float
    name: str = ""

    @property
    def is_no_fly_zone(self) -> bool:
        return math.isinf(self.height)


@dataclass(frozen=True)
class Vehicle:
    """What the airframe and autopilot allow.

    ``h_min``/``h_max`` are the paper's altitude limits (§4: 25 m / 150 m) and ``d_safe`` its
    clearance from obstacles (§3.2.2: 10 m).
    """

    kind: VehicleKind = "multirotor"
    cruise_speed: float = 5.0
    turn_radius: float = 0.0
    takeoff_altitude: float | None = None
    h_min: float = 25.0
    h_max: float = 150.0
    d_safe: float = 10.0
    firmware: Firmware = "px4"

    @property
    def is_fixed_wing(self) -> bool:
        return self.kind == "fixedwing"


@dataclass(frozen=True)
class Sweep:
    """A footprint sweep F_i = (a_i, b_i) as a 3D segment flown from a to b (paper Eq. 2)."""

    a: Point3
    b: Point3

    @property
    def midpoint(self) -> Point3:
        return (
            (self.a[0] + self.b[0]) / 2,
            (self.a[1] + self.b[1]) / 2,
            (self.a[2] + self.b[2]) / 2,
        )

    @property
    def length(self) -> float:
        return math.dist(self.a, self.b)

    def reversed(self) -> Sweep:
        return Sweep(self.b, self.a)


@dataclass(frozen=True)
class Leg:
    """One piece of the flight path: a polyline, with the camera on only for ``sweep`` legs."""

    points: tuple[Point3, ...]
    kind: LegKind

    @property
    def start(self) -> Point3:
        return self.points[0]

    @property
    def end(self) -> Point3:
        return self.points[-1]

    @property
    def length(self) -> float:
        return sum(math.dist(p, q) for p, q in zip(self.points, self.points[1:]))


@dataclass(frozen=True)
class Plan:
    """A complete 3D coverage path in ENU: legs in flight order from ``start`` to ``end``.

    ``sweeps`` are the legs of kind ``sweep`` as flown. ``spacing`` is the distance between
    adjacent sweeps and ``trigger_distance`` the camera's distance between photos; ``footprint``
    is (across, along) in metres. ``boundary`` is the region the whole path stays inside (what the
    geofence's inclusion polygon must contain) and ``keep_out`` the raw footprints the vehicle must
    not enter at flight level (buildings above it, no-fly zones, holes of the AOI), all in ENU.
    ``direction_deg`` is the sweep heading, degrees clockwise from north.
    ``altitude_frame`` says what z is: ``"home"`` (height above home, the planner's own frame on
    flat ground) or ``"amsl"`` (a plan draped on a DEM, :mod:`mavplan.planning.terrain`; then
    ``altitude`` is the survey height above the ground). ``sweep_triggers``, when given, is
    each sweep's own trigger distance (in flight order), else every sweep uses
    ``trigger_distance``.
    """

    legs: tuple[Leg, ...]
    start: Point3
    end: Point3
    altitude: float
    spacing: float
    trigger_distance: float
    footprint: tuple[float, float]
    planner: str
    direction_deg: float
    boundary: Polygon
    keep_out: tuple[Polygon, ...] = ()
    altitude_frame: AltitudeFrame = "home"
    sweep_triggers: tuple[float, ...] = ()
    timings: dict[str, float] = field(default_factory=dict, compare=False)

    @property
    def sweeps(self) -> tuple[Sweep, ...]:
        return tuple(Sweep(leg.start, leg.end) for leg in self.legs if leg.kind == "sweep")
