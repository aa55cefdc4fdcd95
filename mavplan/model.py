"""The things a surveyor names, as small immutable values.

Geodetic inputs (:class:`Area`, :class:`Obstacle`) are in WGS84 with shapely coordinates in
(lon, lat) order, as in GeoJSON. Everything the planner produces (:class:`Sweep`, :class:`Leg`,
:class:`Plan`) is in the local ENU frame of :mod:`mavplan.geodesy`, in metres, z = height above
home.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Literal

from shapely.geometry import Polygon

Point3 = tuple[float, float, float]

VehicleKind = Literal["multirotor", "fixedwing"]
Firmware = Literal["px4", "ardupilot"]
LegKind = Literal["sweep", "connection", "lead_in", "overshoot"]
AltitudeFrame = Literal["home", "amsl"]


def without_repeats(points: Sequence[tuple[float, ...]], tol: float = 0.0) -> tuple:
    """``points`` (2D or 3D) without the ones within ``tol`` of the point kept before them: a
    path's consecutive repeats dropped.

    Parameters
    ----------
    points : the path's points, at least one.
    tol : points at most this far from the previous one kept are repeats (0: equal ones).

    Returns
    -------
    The points kept, in order, as a tuple (the first always).

    Examples
    --------
    >>> without_repeats([(0, 0), (0, 0), (1, 0), (1, 1e-9)], tol=1e-6)
    ((0, 0), (1, 0))
    """
    out = [points[0]]
    for p in points[1:]:
        if math.dist(p, out[-1]) > tol:
            out.append(p)
    return tuple(out)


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
class FlightLimits:
    """How the autopilot flies a mission, in metres and metres per second (see
    :func:`autopilot_defaults`).

    ``acceptance_radius``: how far from a waypoint the autopilot counts it reached (a fixed
    wing: how far before a 90° corner it starts to turn). ``climb_rate`` / ``sink_rate``: the
    vertical speeds it climbs and descends at while flying a mission at cruise speed.
    ``tracking_margin``: how far the flown track may stray from the planned line (corner
    rounding, tracking error; a fixed wing: beyond its flown model, :mod:`.planning.flown`),
    added to D_safe horizontally.
    """

    acceptance_radius: float
    climb_rate: float
    sink_rate: float
    tracking_margin: float


# Horizontal tracking margin the planner adds to D_safe unless told otherwise: ArduCopter SITL
# flew a D_safe 10 m plan 9.63 m from a building at a waypoint corner.
DEFAULT_TRACKING_MARGIN_M = 2.0
# ArduPlane's tracking margin: its L1 guidance comes out of a sharp turn wider than the flown
# model's arc of the turn radius and converges back onto the leg more slowly (ArduPlane SITL,
# after a 135° turn: 7.25 m from a building the flown model kept 12 m from, with 2 m).
ARDUPLANE_TRACKING_MARGIN_M = 8.0
# A fixed wing's consecutive waypoints are kept at least this far apart: PX4's fixed-wing
# NAV_ACC_RAD default.
FIXED_WING_WAYPOINT_SPACING_M = 10.0
# ArduPlane's turn anticipation (AP_L1_Control::turn_distance) is min(WP_RADIUS, L1 distance),
# L1 distance = NAVL1_PERIOD · NAVL1_DAMPING · groundspeed / π (defaults 17 s, 0.75).
_ARDUPLANE_WP_RADIUS_M = 90.0
_ARDUPLANE_L1_PERIOD_S = 17.0
_ARDUPLANE_L1_DAMPING = 0.75


def autopilot_defaults(firmware: Firmware, kind: VehicleKind, cruise_speed: float) -> FlightLimits:
    """The autopilot's own defaults for a mission flown at ``cruise_speed`` (m/s).

    ============  ===========================  =============================  =================
    autopilot     acceptance radius            climb rate                     sink rate
    ============  ===========================  =============================  =================
    ArduCopter    WPNAV_RADIUS 200 cm          WPNAV_SPEED_UP 250 cm/s        WPNAV_SPEED_DN 150
    ArduPlane     min(WP_RADIUS 90 m, L1 dist) TECS_CLMB_MAX 5 m/s            TECS_SINK_MIN 2
    PX4 copter    5 m (see below)              MPC_Z_V_AUTO_UP 3 m/s          MPC_Z_V_AUTO_DN 1.5
    PX4 plane     NAV_ACC_RAD 10 m             FW_T_CLMB_R_SP 3 m/s           FW_T_SINK_R_SP 2
    ============  ===========================  =============================  =================

    PX4's multicopter default NAV_ACC_RAD is 2 m (``rc.mc_defaults``), but its trajectory
    (``PositionSmoothing::_getL1Point``) aims at a point max(NAV_ACC_RAD, 5 m) ahead on the line
    through the previous and the current waypoint, extended past the current one: a waypoint
    closer than that to the previous one, entered in a turn, can be overshot without being
    reached, and the vehicle follows the extended line away (issue 15: a waypoint 4 m after a
    sweep end). Sink rates are the slow ones (TECS_SINK_MIN, not _MAX) so that a planned
    descent is one the aircraft follows without diving. PX4's multicopter climbs in missions at
    MPC_Z_V_AUTO_UP/DN (3 / 1.5 m/s, equal to the MPC_Z_VEL_MAX_UP/DN limits); its fixed wing
    at its target rates FW_T_CLMB_R_SP / FW_T_SINK_R_SP (3 / 2 m/s), below FW_T_CLMB_MAX 5 and
    at FW_T_SINK_MIN 2 (the PX4 build's parameter metadata). The tracking margin is
    :data:`DEFAULT_TRACKING_MARGIN_M`, ArduPlane's :data:`ARDUPLANE_TRACKING_MARGIN_M`.
    """
    fixed_wing = kind == "fixedwing"
    if firmware == "ardupilot" and fixed_wing:
        l1 = _ARDUPLANE_L1_PERIOD_S * _ARDUPLANE_L1_DAMPING * cruise_speed / math.pi
        return FlightLimits(min(_ARDUPLANE_WP_RADIUS_M, l1), 5.0, 2.0, ARDUPLANE_TRACKING_MARGIN_M)
    if firmware == "ardupilot":
        return FlightLimits(2.0, 2.5, 1.5, DEFAULT_TRACKING_MARGIN_M)
    if fixed_wing:
        return FlightLimits(10.0, 3.0, 2.0, DEFAULT_TRACKING_MARGIN_M)
    return FlightLimits(5.0, 3.0, 1.5, DEFAULT_TRACKING_MARGIN_M)


# The acceptance radius (metres) an ArduPlane sweep end is written with
# (Vehicle.flies_to_sweep_ends): reached within it or once past its finish line, never a turn
# distance early.
SWEEP_END_ACCEPTANCE_M = 1.0

# What a fixed-wing plan does with turns that, as flown, enter a D_safe zone.
FlownTurns = Literal["report", "replan"]

@dataclass(frozen=True)
class Vehicle:
    """What the airframe and autopilot allow.

    ``h_min``/``h_max`` are the paper's altitude limits (§4: 25 m / 150 m) and ``d_safe`` its
    clearance from obstacles (§3.2.2: 10 m). ``acceptance_radius``, ``climb_rate``,
    ``sink_rate`` and ``tracking_margin`` override the autopilot's defaults (None: the
    firmware's own, :func:`autopilot_defaults`); :attr:`limits` has the values in force.
    ``flown_turns`` (fixed wing): where the turns as flown take the track into a D_safe zone,
    ``"report"`` it (the plan's ``flown`` figures) or ``"replan"``: pull back the sweep ends
    whose turns breach it and drop the sweeps it cannot fly (:mod:`.planning.flyable`).
    ``roof_crossing``: whether the vehicle may climb over buildings too tall to overfly at
    survey altitude (the paper's top avoidance, §3.6) — on connections, and to reach the
    courtyards and pockets they enclose; False keeps every leg at survey altitude, round
    them, and leaves the pockets dark.
    """

    kind: VehicleKind = "multirotor"
    cruise_speed: float = 5.0
    turn_radius: float = 0.0
    takeoff_altitude: float | None = None
    h_min: float = 25.0
    h_max: float = 150.0
    d_safe: float = 10.0
    firmware: Firmware = "px4"
    acceptance_radius: float | None = None
    climb_rate: float | None = None
    sink_rate: float | None = None
    tracking_margin: float | None = None
    flown_turns: FlownTurns = "replan"
    roof_crossing: bool = True

    @property
    def is_fixed_wing(self) -> bool:
        return self.kind == "fixedwing"

    @property
    def limits(self) -> FlightLimits:
        """The flight limits in force: the overrides given, the autopilot's defaults otherwise."""
        base = autopilot_defaults(self.firmware, self.kind, self.cruise_speed)
        given = {
            "acceptance_radius": self.acceptance_radius,
            "climb_rate": self.climb_rate,
            "sink_rate": self.sink_rate,
            "tracking_margin": self.tracking_margin,
        }
        return replace(base, **{k: float(v) for k, v in given.items() if v is not None})

    @property
    def flies_to_sweep_ends(self) -> bool:
        """Whether the aircraft flies each sweep to its end before it turns: an ArduPlane
        mission gives every sweep end an acceptance radius of its own (NAV_WAYPOINT param2,
        :data:`SWEEP_END_ACCEPTANCE_M`), which replaces the turn anticipation there
        (``Plane::verify_nav_wp``), so the camera runs to the end and the turn starts there.
        PX4's fixed-wing guidance is not known to keep it: there the turn stays anticipated."""
        return self.is_fixed_wing and self.firmware == "ardupilot"

    @property
    def waypoint_spacing(self) -> float:
        """How far apart consecutive waypoints are kept (horizontally): the acceptance radius;
        a fixed wing's at most :data:`FIXED_WING_WAYPOINT_SPACING_M` (its acceptance radius is
        a turn distance, scaled by the turn's angle: ArduPlane counts a closer waypoint
        reached at once and turns for the next, which the check as flown models)."""
        radius = self.limits.acceptance_radius
        return min(radius, FIXED_WING_WAYPOINT_SPACING_M) if self.is_fixed_wing else radius

    @property
    def clearance(self) -> float:
        """The horizontal clearance the planned line keeps: D_safe plus the tracking margin."""
        return self.d_safe + self.limits.tracking_margin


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
    ``trigger_distance``. ``dropped_sweeps``: sweeps a fixed wing could not fly as flown and
    left out (``Vehicle.flown_turns == "replan"``), their ground left dark;
    ``replan_dark_share`` the share of the target that re-planning (sweeps pulled back or
    dropped) left dark.
    ``launch_heading_deg`` (fixed wing): the heading to launch along, degrees clockwise from
    north; the first leg is then its climb-out's straight run (:mod:`.planning.launch`).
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
    dropped_sweeps: int = 0
    replan_dark_share: float = 0.0
    launch_heading_deg: float | None = None
    timings: dict[str, float] = field(default_factory=dict, compare=False)

    @property
    def sweeps(self) -> tuple[Sweep, ...]:
        return tuple(Sweep(leg.start, leg.end) for leg in self.legs if leg.kind == "sweep")

    def above_survey(self, i: int, j: int, points: Sequence[Sequence[float]]) -> bool:
        """Whether ``points[i]`` or ``points[j]`` (a cut's stop and resume; -1: none) is above
        the survey altitude of a flat-ground plan: in a visit to a courtyard imaged from above
        the roofs, which a sortie flies whole (no transit is planned up there).

        Examples
        --------
        >>> from shapely.geometry import box
        >>> leg = Leg(((0, 0, 30.0), (9, 0, 30.0)), "sweep")
        >>> plan = Plan((leg,), leg.start, leg.end, 30.0, 20.0, 30.0, (20.0, 30.0), "x", 0.0,
        ...             box(0, 0, 9, 9))
        >>> points = [(0, 0, 30.0), (0, 0, 35.5)]
        >>> plan.above_survey(1, -1, points), plan.above_survey(0, -1, points)
        (True, False)
        """
        if self.altitude_frame != "home":
            return False
        return any(k >= 0 and points[k][2] > self.altitude + 1e-6 for k in (i, j))

    def retriggered(self) -> Plan:
        """The plan with each sweep's trigger distance its own footprint scale's
        (:attr:`footprint_scales` × ``trigger_distance``) when it has per-sweep triggers on flat
        ground (a part of a plan, cut into sorties, whose courtyards are imaged from above the
        roofs); else the plan itself.

        Examples
        --------
        >>> from shapely.geometry import box
        >>> leg = Leg(((0, 0, 45.0), (9, 0, 45.0)), "sweep")
        >>> Plan((leg,), leg.start, leg.end, 30.0, 20.0, 30.0, (20.0, 30.0), "x", 0.0,
        ...      box(0, 0, 9, 9), sweep_triggers=(30.0, 45.0)).retriggered().sweep_triggers
        (45.0,)
        """
        if not self.sweep_triggers or self.altitude_frame != "home":
            return self
        triggers = tuple(self.trigger_distance * k for k in self.footprint_scales)
        return replace(self, sweep_triggers=triggers)

    @property
    def footprint_scales(self) -> tuple[float, ...]:
        """Per sweep (flight order), its footprint's size relative to ``footprint``: a sweep
        flown above the survey altitude on flat ground (over a courtyard, from above the roofs)
        images a footprint ``z / altitude`` times as long and wide; every other sweep 1.

        Examples
        --------
        >>> from shapely.geometry import box
        >>> legs = (Leg(((0, 0, 30.0), (9, 0, 30.0)), "sweep"),
        ...         Leg(((0, 5, 45.0), (9, 5, 45.0)), "sweep"))
        >>> Plan(legs, legs[0].start, legs[0].end, 30.0, 20.0, 30.0, (20.0, 30.0), "x", 0.0,
        ...      box(0, 0, 9, 9)).footprint_scales
        (1.0, 1.5)
        """
        if self.altitude_frame != "home" or self.altitude <= 0:
            return tuple(1.0 for _ in self.sweeps)
        return tuple(s.a[2] / self.altitude if s.a[2] > self.altitude + 1e-6 else 1.0
                     for s in self.sweeps)  # fmt: skip
