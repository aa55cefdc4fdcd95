"""What a ``.plan`` says about the survey it flies: area, camera, altitude, vehicle, home.

A mission's items say where to fly and when to trigger; the camera footprint, overlaps, the
survey area and the planner's settings are in the ``mavplan`` block a plan mavplan wrote carries
(:func:`mavplan.pipeline.survey_metadata`). A post-flight check needs them to place the real
photos' footprints and to plan a re-fly with the same settings; a plan without them (QGC's, one
downloaded from a vehicle) cannot be checked.

Examples
--------
>>> from mavplan.formats import read_mission
>>> s = survey_settings(read_mission("survey.plan"), "survey.plan")    # doctest: +SKIP
>>> s.imaging.footprint_across, s.imaging.altitude                     # doctest: +SKIP
(40.0, 30.0)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import shapely
from shapely.geometry import Polygon

from ..camera import CAMERA_PRESETS, Imaging, camera_imaging, footprint_imaging
from ..errors import InputError
from ..geodesy import frame_at_centroid
from ..mission.builder import EndAction
from ..mission.items import (
    DO_CHANGE_SPEED,
    FRAME_GLOBAL,
    MAV_TYPE_FIXED_WING,
    NAV_LAND,
    NAV_RETURN_TO_LAUNCH,
    NAV_TAKEOFF,
    Mission,
)
from ..model import Area, Obstacle, Vehicle
from ..pipeline import local_problem
from ..planning.free_space import flight_boundary

# Settings older plans do not record: the `mavplan plan` defaults.
FALLBACK_TURN_RADIUS_M = {"multirotor": 0.0, "fixedwing": 50.0}
FALLBACK_D_SAFE_M = 10.0
# A connection flown this much above the survey altitude climbs over a building.
CLIMB_TOLERANCE_M = 0.5


@dataclass(frozen=True)
class SurveySettings:
    """A planned survey's settings, as planned: ``areas`` are the polygons to image (lon, lat;
    one for a survey, one per part for a re-fly), ``keep_out`` the geofence's exclusion
    polygons (lon, lat), ``climbs`` whether the path climbs over buildings (those are not in
    the geofence: the buildings file is needed to avoid them), ``boundary`` the flight boundary
    (lon, lat) a re-fly recorded (its survey's own, ``flight_boundary`` in the block), or None
    (a survey: its areas' own, :func:`flight_region`); ``zones`` the ground the plan kept out
    of as planned (``keep_out_zones`` in the block: buildings flown round with their heights,
    no-fly zones, AOI holes; lon, lat), or None (a plan written before the block held them)."""

    areas: tuple[Polygon, ...]
    imaging: Imaging
    vehicle: Vehicle
    home: tuple[float, float]
    home_alt_amsl: float
    planner: str
    seed: int
    end_action: EndAction
    keep_out: tuple[Polygon, ...]
    climbs: bool
    boundary: Polygon | None = None
    zones: tuple[Obstacle, ...] | None = None

    def keep_out_obstacles(self) -> list[Obstacle]:
        """What the plan kept out of: its ``zones`` as planned when the block holds them (the
        geofence's keep-outs may be enlarged, merged or left out to fit the fence store), else
        the geofence's exclusions as no-fly zones (height infinite)."""
        if self.zones is not None:
            return list(self.zones)
        return [Obstacle(p, math.inf, f"geofence exclusion {k + 1}")
                for k, p in enumerate(self.keep_out)]  # fmt: skip


def survey_settings(mission: Mission, source: str = "<plan>") -> SurveySettings:
    """The settings of the survey ``mission`` flies, from its items and ``mavplan`` block.

    Parameters
    ----------
    mission
        A mission read from a ``.plan`` mavplan wrote.
    source
        The file's name, for error messages.

    Returns
    -------
    SurveySettings

    Raises
    ------
    InputError
        The plan has no camera footprint / altitude or no survey area in its ``mavplan`` block.
    """
    meta = mission.metadata or {}
    imaging = _imaging(meta, source)
    areas = _areas(meta, source)
    fixed_wing = mission.vehicle_type == MAV_TYPE_FIXED_WING
    kind = "fixedwing" if fixed_wing else "multirotor"
    altitude = imaging.altitude
    takeoff = next((it.alt for it in mission.items if it.command == NAV_TAKEOFF), altitude)
    vehicle = Vehicle(
        kind=kind,
        cruise_speed=_speed(mission, fixed_wing),
        turn_radius=_number(meta, "turn_radius_m", FALLBACK_TURN_RADIUS_M[kind]),
        takeoff_altitude=None if math.isclose(takeoff, altitude) else float(takeoff),
        h_min=min(_number(meta, "h_min_m", Vehicle.h_min), altitude),
        h_max=max(_number(meta, "h_max_m", Vehicle.h_max), altitude),
        d_safe=_number(meta, "d_safe_m", FALLBACK_D_SAFE_M),
        firmware=mission.firmware if mission.firmware in ("px4", "ardupilot") else "px4",
        # Plans written before the tracking margin was budgeted were planned without one.
        tracking_margin=_number(meta, "tracking_margin_m", 0.0),
        acceptance_radius=_optional(meta, "acceptance_radius_m"),
        climb_rate=_optional(meta, "climb_rate_mps"),
        sink_rate=_optional(meta, "sink_rate_mps"),
        roof_crossing=bool(meta.get("roof_crossing", True)),
    )
    lat, lon, alt = mission.home
    ends = [it.command for it in mission.items if it.command in (NAV_LAND, NAV_RETURN_TO_LAUNCH)]
    keep_out = tuple(
        Polygon([(b, a) for a, b in fence.vertices])
        for fence in mission.fence_polygons
        if not fence.inclusion and len(fence.vertices) >= 3
    )
    return SurveySettings(
        areas=areas,
        imaging=imaging,
        vehicle=vehicle,
        home=(float(lat), float(lon)),
        home_alt_amsl=float(alt) if math.isfinite(alt) else 0.0,
        planner=str(meta.get("planner", "mavplan")),
        seed=int(_number(meta, "seed", 0)),
        end_action="land" if ends and ends[-1] == NAV_LAND else "rtl",
        keep_out=keep_out,
        climbs=_climbs(mission, altitude),
        boundary=_boundary(meta, source),
        zones=_zones(meta, source),
    )


def _optional(meta: dict, key: str) -> float | None:
    """``meta[key]`` when it is a finite number, else None (the firmware's default)."""
    value = _number(meta, key, math.nan)
    return value if math.isfinite(value) else None


def flight_region(settings: SurveySettings) -> Polygon:
    """The region (lon, lat) the survey's path stays in: the flight boundary a re-fly recorded,
    else the union of its areas' flight boundaries
    (:func:`mavplan.planning.free_space.flight_boundary`: the area grown by half a sweep
    spacing and the end margins, and a corridor to home) — the region the survey was planned in.

    Parameters
    ----------
    settings
        The plan's settings (:func:`survey_settings`).

    Returns
    -------
    Polygon
        lon, lat.

    Examples
    --------
    >>> region = flight_region(survey_settings(read_mission("survey.plan")))   # doctest: +SKIP
    >>> region.covers(survey_settings(read_mission("survey.plan")).areas[0])   # doctest: +SKIP
    True
    """
    if settings.boundary is not None:
        return settings.boundary
    frame = frame_at_centroid(shapely.union_all(list(settings.areas)))
    parts = []
    for area in settings.areas:
        local, problem = local_problem(Area(area), [], settings.imaging, settings.vehicle,
                                       settings.home, settings.seed)  # fmt: skip
        parts.append(frame.geometry_to_enu(local.geometry_to_lonlat(flight_boundary(problem))))
    region = shapely.union_all(parts)
    if region.geom_type != "Polygon":  # parts that only touch at home: one outline
        region = region.buffer(1.0, join_style="mitre")
    return Polygon(frame.geometry_to_lonlat(region).exterior)


def _number(meta: dict, key: str, default: float) -> float:
    value = meta.get(key)
    if isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value):
        return float(value)
    return float(default)


def _imaging(meta: dict, source: str) -> Imaging:
    footprint, altitude = meta.get("footprint_m"), meta.get("altitude_m")
    ok = (
        isinstance(footprint, list)
        and len(footprint) == 2
        and all(isinstance(v, (int, float)) and v > 0 for v in footprint)
        and isinstance(altitude, (int, float))
        and altitude > 0
    )
    if not ok:
        raise InputError(
            f"{source}: the plan has no camera information (footprint and altitude in its "
            "'mavplan' block); check it against the .plan mavplan wrote for the flight"
        )
    across, along = (float(v) for v in footprint)
    side = _overlap(meta, "side_overlap_pct", "spacing_m", across)
    front = _overlap(meta, "front_overlap_pct", "trigger_distance_m", along)
    imaging = footprint_imaging(across, along, float(altitude), side, front)
    camera = CAMERA_PRESETS.get(str(meta.get("camera")))
    if camera is not None:
        # The preset's own figures at this altitude, when they are the plan's (portrait or not).
        for landscape in (True, False):
            candidate = camera_imaging(camera, float(altitude), side, front, landscape)
            if math.isclose(candidate.footprint_across, across, rel_tol=1e-3, abs_tol=0.01):
                return candidate
    gsd = meta.get("gsd_cm")
    return replace(imaging, gsd_cm=float(gsd)) if isinstance(gsd, (int, float)) else imaging


def _overlap(meta: dict, key: str, distance_key: str, size: float) -> float:
    """An overlap in %, from the block or else from the distance it gives (spacing, trigger)."""
    value = meta.get(key)
    if isinstance(value, (int, float)) and 0 <= value < 100:
        return float(value)
    distance = meta.get(distance_key)
    if isinstance(distance, (int, float)) and 0 < distance <= size:
        return 100.0 * (1.0 - distance / size)
    return 0.0


def _areas(meta: dict, source: str) -> tuple[Polygon, ...]:
    """The polygons to image: ``survey_areas`` (a re-fly's parts) or ``aoi``, [lat, lon] rings."""
    rings = meta.get("survey_areas")
    if not isinstance(rings, list) or not rings:
        rings = [meta.get("aoi")]
    what = " has no valid survey area ('aoi' in its 'mavplan' block)"
    return tuple(_ring_polygon(ring, source, what) for ring in rings)


def _boundary(meta: dict, source: str) -> Polygon | None:
    """A re-fly's recorded flight boundary (``flight_boundary``, a [lat, lon] ring), or None."""
    ring = meta.get("flight_boundary")
    if ring is None:
        return None
    what = "'s 'flight_boundary' (in its 'mavplan' block) is not a valid [lat, lon] ring"
    return _ring_polygon(ring, source, what)


def _zones(meta: dict, source: str) -> tuple[Obstacle, ...] | None:
    """The block's ``keep_out_zones`` (:func:`mavplan.pipeline.keep_out_metadata`) as
    obstacles in lon, lat (height None: a no-fly zone), or None when it has none."""
    zones = meta.get("keep_out_zones")
    if zones is None:
        return None
    what = "'s 'keep_out_zones' (in its 'mavplan' block) are not valid zones"
    bad = InputError(f"{source}: the plan{what}; check it against the .plan mavplan wrote for "
                     "the flight")  # fmt: skip
    if not isinstance(zones, list) or not all(isinstance(z, dict) for z in zones):
        raise bad
    out = []
    for zone in zones:
        rings, height, name = zone.get("rings"), zone.get("height_m"), zone.get("name")
        if not isinstance(rings, list) or not rings or not (
                height is None or isinstance(height, (int, float))):  # fmt: skip
            raise bad
        outer, *holes = (_ring_polygon(r, source, what) for r in rings)
        out.append(Obstacle(Polygon(outer.exterior.coords, [h.exterior.coords for h in holes]),
                            math.inf if height is None else float(height),
                            name if isinstance(name, str) else ""))  # fmt: skip
    return tuple(out)


def _ring_polygon(ring, source: str, what: str) -> Polygon:
    """A [lat, lon] ring of the plan's block as a lon/lat polygon; InputError saying ``what``
    when it is not a valid one."""
    try:
        poly = Polygon([(float(lon), float(lat)) for lat, lon in ring])
    except (TypeError, ValueError):
        poly = None
    if poly is None or poly.is_empty or not poly.is_valid or poly.area <= 0:
        raise InputError(
            f"{source}: the plan{what}; check it against the .plan mavplan wrote for the flight"
        )
    return poly


def _speed(mission: Mission, fixed_wing: bool) -> float:
    """The survey speed: the mission's first DO_CHANGE_SPEED, else the plan's vehicle speed."""
    for item in mission.items:
        if item.command == DO_CHANGE_SPEED and item.params[1] > 0:
            return float(item.params[1])
    return float(mission.cruise_speed if fixed_wing else mission.hover_speed)


def _climbs(mission: Mission, altitude: float) -> bool:
    """Whether a waypoint is above the survey altitude (a climb over a building)."""
    home_alt = mission.home[2]
    for item in mission.items:
        if item.is_positional and item.command != NAV_TAKEOFF and math.isfinite(item.alt):
            alt = item.alt - home_alt if item.frame == FRAME_GLOBAL else item.alt
            if alt > altitude + CLIMB_TOLERANCE_M:
                return True
    return False
