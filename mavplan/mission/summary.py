"""Figures of a mission as stored in a file: what ``mavplan info`` prints.

Works on any mission (ours, QGC's, Mission Planner's), from the items alone: the flown polyline is
the positional items in order, the camera is on between a DO_SET_CAM_TRIGG_DIST with a distance
and the next one with 0, and photos are counted along that stretch as the autopilot takes them:
one at each item with param3 = 1, one every trigger distance along the polyline between. An
ArduPlane plan mavplan wrote (its turn radius in the ``mavplan`` block) counts them along the
track the aircraft flies instead (:func:`mavplan.mission.flown.arduplane_photos`): it passes a
sweep start reached out of a sharp turn off the sweep's line and photographs a longer track.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

import numpy as np

from ..geodesy import LocalFrame
from ..metrics import DARK_REASONS, flight_time, takeoff_s
from ..model import autopilot_defaults
from .flown import arduplane_photos
from .items import (
    DO_CHANGE_SPEED,
    DO_SET_CAM_TRIGG_DIST,
    FRAME_GLOBAL,
    MAV_TYPE_FIXED_WING,
    NAV_LAND,
    NAV_RETURN_TO_LAUNCH,
    NAV_TAKEOFF,
    NAV_WAYPOINT,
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
    turn_radius = (mission.metadata or {}).get("turn_radius_m")
    if fixed_wing and mission.firmware == "ardupilot" and _is_number(turn_radius):
        given = mission.metadata.get("acceptance_radius_m")
        photos = arduplane_photos(mission, speed, float(turn_radius),
                                  float(given) if _is_number(given) else None)  # fmt: skip
    arr = np.asarray(points)
    max_alt = float(arr[:, 2].max()) if len(arr) else 0.0
    length = cumulative[-1]
    time_s = mission_time(arr, speed, fixed_wing, mission.firmware)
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


def mission_time(points: np.ndarray, speed: float, fixed_wing: bool, firmware: str) -> float:
    """Seconds from lift-off at home to touch-down: the flown polyline ``points`` (from home on
    the ground, :func:`summarize`'s) at ``speed`` (:func:`mavplan.metrics.flight_time`), then
    down from its last altitude at the autopilot's sink rate (the landing after RTL or LAND; a
    fixed wing's too, after it circles home).

    Examples
    --------
    >>> pts = np.array([[0.0, 0, 0], [0, 0, 30], [300, 0, 30], [0, 0, 30]])
    >>> round(mission_time(pts, 15.0, True, "ardupilot"), 1)   # 6 s up, 40 s, 15 s down
    61.0
    """
    if len(points) < 2:
        return 0.0
    landed = np.vstack([points, [[*points[-1, :2], 0.0]]])
    return flight_time_to_end(landed, speed, fixed_wing, firmware)


def flight_time_to_end(points: np.ndarray, speed: float, fixed_wing: bool,
                       firmware: str) -> float:  # fmt: skip
    """Seconds along ``points`` (from home on the ground): a first vertical segment is the
    take-off (:func:`mavplan.metrics.takeoff_s`); the rest is
    :func:`mavplan.metrics.flight_time`.

    Examples
    --------
    >>> pts = np.array([[0.0, 0, 0], [0, 0, 30], [100, 0, 30]])
    >>> flight_time_to_end(pts, 5.0, False, "px4")   # 20 s up at PX4's 1.5 m/s, 20 s along
    40.0
    """
    rise = float(points[1, 2] - points[0, 2])
    if np.hypot(*(points[1, :2] - points[0, :2])) < SAME_POINT_M and rise > 0:
        up = takeoff_s(rise, speed, fixed_wing, firmware)
        return up + flight_time(points[1:], speed, fixed_wing, 0.0, firmware)
    return flight_time(points, speed, fixed_wing, 0.0, firmware)


def time_to_last_waypoint_s(mission: Mission) -> float:
    """The flight-time estimate of :func:`summarize` from lift-off to the mission's last
    waypoint (not the way home after it, nor the landing): what a flight log's time in the air
    up to that waypoint is compared with.

    Examples
    --------
    >>> from mavplan.mission.items import MissionItem
    >>> m = Mission(items=(MissionItem(22, 3, (0, 0, 0, 0), 60.0, 25.0, 30.0),
    ...                    MissionItem(16, 3, (0, 0, 0, 0), 60.0009, 25.0, 30.0),
    ...                    MissionItem(20, 2, (0, 0, 0, 0))), home=(60.0, 25.0, 0.0))
    >>> round(time_to_last_waypoint_s(m))   # PX4: 20 s up, 100 m at 5 m/s
    40
    """
    last = max((k for k, it in enumerate(mission.items) if it.command == NAV_WAYPOINT),
               default=None)  # fmt: skip
    if last is None:
        return 0.0
    cut = summarize(replace(mission, items=mission.items[: last + 1]))
    kind = "fixedwing" if mission.vehicle_type == MAV_TYPE_FIXED_WING else "multirotor"
    sink = autopilot_defaults(mission.firmware, kind, cut.speed_mps).sink_rate
    return cut.flight_time_s - _last_altitude(mission, last) / sink


def _last_altitude(mission: Mission, k: int) -> float:
    item = mission.items[k]
    return item.alt - mission.home[2] if item.frame == FRAME_GLOBAL else item.alt


# Points closer than this are one: a waypoint at home and the RTL that follows it differ by the
# rounding of the home position (8 decimals, ~1 mm), and that millimetre would count as a turn.
SAME_POINT_M = 0.01


def _is_number(value) -> bool:
    return (isinstance(value, (int, float)) and not isinstance(value, bool)
            and math.isfinite(value) and value >= 0)  # fmt: skip


def _append(points: list, cumulative: list, p: tuple[float, float, float]) -> None:
    if math.dist(points[-1], p) < SAME_POINT_M:
        return
    cumulative.append(cumulative[-1] + math.dist(points[-1], p))
    points.append(p)


def dark_ground_text(areas: dict | None) -> str | None:
    """``2,690 m²: beside walls 1,228 m², unreachable pockets 1,462 m², slivers 0 m²`` from the
    ``mavplan`` block's ``dark_ground_m2`` (None without one)."""
    if not isinstance(areas, dict):
        return None
    parts = [(label, areas[key]) for key, label in DARK_REASONS.items()
             if isinstance(areas.get(key), (int, float))]  # fmt: skip
    total = sum(v for _, v in parts)
    return f"{total:,.0f} m²: " + ", ".join(f"{label} {v:,.0f} m²" for label, v in parts)


def from_above_text(meta: dict) -> str | None:
    """The courtyards a plan images from above the roofs (the ``mavplan`` block's
    ``from_above``), on one line.

    Parameters
    ----------
    meta : the ``mavplan`` block.

    Returns
    -------
    str, or None when the plan images none from above.

    Examples
    --------
    >>> from_above_text({"gsd_cm": 0.8, "from_above": {"courtyards": 2, "altitude_m": [35.5, 40.5],
    ...                                                 "gsd_cm": 1.08}})
    '2 at 35.5–40.5 m, GSD up to 1.08 cm/px (survey 0.8 cm/px)'
    >>> from_above_text({"from_above": {"courtyards": 1, "altitude_m": [35.5, 35.5]}})
    '1 at 35.5 m'
    """
    block = meta.get("from_above")
    if not isinstance(block, dict) or not isinstance(block.get("courtyards"), int):
        return None
    text = str(block["courtyards"])
    lo, hi = (block.get("altitude_m") or [None, None])[:2]
    if isinstance(lo, (int, float)) and isinstance(hi, (int, float)):
        text += f" at {lo:g} m" if lo == hi else f" at {lo:g}–{hi:g} m"
    if isinstance(block.get("gsd_cm"), (int, float)):
        text += f", GSD up to {block['gsd_cm']:g} cm/px"
        if isinstance(meta.get("gsd_cm"), (int, float)):
            text += f" (survey {meta['gsd_cm']:g} cm/px)"
    return text


def terrain_text(terrain) -> str | None:
    """The ``terrain`` object of a ``mavplan`` block (a plan that follows a DEM), on one line.

    Parameters
    ----------
    terrain : the block's ``terrain`` value (or None).

    Returns
    -------
    str, or None when the plan does not follow terrain.

    Examples
    --------
    >>> terrain_text(None) is None
    True
    """
    if not isinstance(terrain, dict):
        return None
    try:
        h, g, d = (terrain[k] for k in ("sweep_height_above_ground_m", "ground_amsl_m",
                                        "trigger_distance_m"))  # fmt: skip
        return (f"{terrain['dem']} ± {terrain['tolerance_m']:g} m: sweeps {h[0]:.1f}-{h[1]:.1f} m "
                f"above ground, ground {g[0]:.0f}-{g[1]:.0f} m AMSL, "
                f"{terrain['waypoints_added']} waypoints added, trigger {d[0]:g}-{d[1]:g} m")
    except (KeyError, TypeError, IndexError, ValueError):
        return "(unreadable)"


def launch_text(launch: dict | None) -> str | None:
    """``info``'s launch row: the heading a fixed wing is armed facing, and its climb-out.

    Examples
    --------
    >>> launch_text({"heading_deg": 345.0, "climb_out_m": 220.0, "clearance_m": 19.5})[:40]
    "345° (into the wind is the pilot's call;"
    """
    if not launch:
        return None
    near = launch.get("clearance_m")
    to = f", {near:g} m from the nearest building" if near is not None else ""
    return (f"{launch['heading_deg']:g}° (into the wind is the pilot's call; clear climb-out "
            f"{launch['climb_out_m']:g} m{to})")


def info_table(mission: Mission, file: str = "") -> str:
    """``mavplan info``'s text: aligned ``label  value`` rows in groups (mission, survey,
    vehicle, timings). The survey group comes from the ``mavplan`` block, so a mission mavplan
    did not write (QGC's, Mission Planner's, one downloaded from a vehicle) has none."""
    s = summarize(mission)
    meta = mission.metadata
    fixed_wing = mission.vehicle_type == MAV_TYPE_FIXED_WING
    lat, lon, alt = mission.home

    def m(key: str, fmt: str = "{}") -> str | None:
        value = meta.get(key)
        if value is None:
            return None
        if isinstance(value, list):
            return " x ".join(fmt.format(v) for v in value)
        return fmt.format(value)

    groups: list[tuple[str, list[tuple[str, str | None]]]] = [
        ("mission", [
            ("file", file or None),
            ("sortie", f"{meta['sortie'][0]} of {meta['sortie'][1]}"
             if isinstance(meta.get("sortie"), list) and len(meta["sortie"]) == 2 else None),
            ("firmware", s.firmware),
            ("mission items", str(s.items)),
            ("waypoints", str(s.waypoints)),
            ("sweeps (camera on)", str(s.sweeps)),
            ("photos", str(s.photos)),
            ("path length", f"{s.path_length_m / 1000:.3f} km"),
            ("max altitude", f"{s.max_altitude_m:.1f} m above home"),
            ("fence polygons", str(s.fence_polygons)),
            ("rally points", str(s.rally_points)),
        ]),
        ("survey", [
            ("planner", m("planner")),
            ("camera", m("camera")),
            ("area", m("area_m2", "{:,.0f} m²")),
            ("altitude", m("altitude_m", "{:g} m above " + ("ground" if "terrain" in meta
                                                              else "home"))),
            ("terrain", terrain_text(meta.get("terrain"))),
            ("GSD", m("gsd_cm", "{:g} cm/px")),
            ("footprint", (m("footprint_m", "{:g}") or "") + " m (across x along)"
             if "footprint_m" in meta else None),
            ("overlap", f"{meta['side_overlap_pct']:g} % side, {meta['front_overlap_pct']:g} % "
             "front" if "side_overlap_pct" in meta and "front_overlap_pct" in meta else None),
            ("sweep spacing", m("spacing_m", "{:g} m")),
            ("trigger distance", m("trigger_distance_m", "{:g} m")),
            ("sweep heading", m("direction_deg", "{:g}° from north")),
            ("ground to image", m("ground_m2", "{:,.0f} m²")),
            ("ground coverage", m("ground_coverage", "{:.4f}")),
            ("attainable", m("attainable", "{:.4f}")),
            ("dark ground", dark_ground_text(meta.get("dark_ground_m2"))),
            ("courtyards flown", m("pockets_flown", "{} (reached over the roofs)")),
            ("courtyards from above", from_above_text(meta)),
            ("free-space coverage", m("free_space_coverage", "{:.4f}")),
            ("turns", m("turns")),
            ("path overlapping", m("path_overlap_m", "{:g} m")),
            ("blocking obstacles", m("obstacles_blocking")),
            ("seed", m("seed")),
        ]),
        ("vehicle", [
            ("type", "fixed-wing" if fixed_wing else "multirotor"),
            ("speed", f"{s.speed_mps:.1f} m/s"),
            ("home", f"{lat:.7f}, {lon:.7f}, {alt:g} m AMSL"),
            ("launch heading", launch_text(meta.get("launch"))),
            ("D_safe", m("d_safe_m", "{:g} m")),
            ("tracking margin", m("tracking_margin_m", "{:g} m (added to D_safe)")),
            ("acceptance radius", m("acceptance_radius_m", "{:g} m")),
            ("climb / sink", f"{meta['climb_rate_mps']:g} / {meta['sink_rate_mps']:g} m/s"
             if "climb_rate_mps" in meta and "sink_rate_mps" in meta else None),
            ("roof crossing", ("on: climbs over tall buildings, into courtyards"
                               if meta["roof_crossing"] else "off: round tall buildings only")
             if "roof_crossing" in meta else None),
        ]),
        ("timings", [
            ("est. flight time", f"{s.flight_time_s / 60:.1f} min"),
            ("photo interval", f"{meta['trigger_distance_m'] / s.speed_mps:.1f} s"
             if meta.get("trigger_distance_m") and s.speed_mps > 0 else None),
        ]),
    ]  # fmt: skip
    shown = [(title, [(k, v) for k, v in rows if v is not None]) for title, rows in groups]
    shown = [(title, rows) for title, rows in shown if rows]
    width = max(len(k) for _, rows in shown for k, _ in rows)
    lines: list[str] = []
    for title, rows in shown:
        lines.append(title)
        lines += [f"  {k:<{width}}  {v}" for k, v in rows]
    return "\n".join(lines)


@dataclass(frozen=True)
class KeyFigures:
    """The numbers a surveyor checks before flying (title block of the PNG, header of the map)."""

    path_length_m: float
    photos: int
    flight_time_s: float
    sweeps: int
    ground_coverage: float | None = None
    attainable: float | None = None
    free_space_coverage: float | None = None
    altitude_m: float | None = None
    gsd_cm: float | None = None
    camera: str | None = None
    planner: str | None = None
    max_altitude_m: float = 0.0

    def line(self) -> str:
        """One line, e.g. ``20.79 km · 1138 photos · ~72.9 min · ground coverage 0.974
        (attainable 0.978) · free space 1.000 · 30 sweeps``."""
        parts = [
            f"{self.path_length_m / 1000:.2f} km",
            f"{self.photos} photos",
            f"~{self.flight_time_s / 60:.1f} min",
        ]
        if self.ground_coverage is not None:
            parts.append(f"ground coverage {self.ground_coverage:.3f}" + (
                f" (attainable {self.attainable:.3f})" if self.attainable is not None else ""))
        if self.free_space_coverage is not None:
            parts.append(f"free space {self.free_space_coverage:.3f}")
        if self.ground_coverage is None and self.free_space_coverage is None:
            parts.append("coverage n/a")
        parts.append(f"{self.sweeps} sweeps")
        return " · ".join(parts)

    def detail(self) -> str:
        """Second line: altitude, GSD, camera, planner (what is known)."""
        parts = []
        if self.altitude_m is not None:
            parts.append(f"survey altitude {self.altitude_m:g} m")
        parts.append(f"max {self.max_altitude_m:.1f} m above home")
        if self.gsd_cm is not None:
            parts.append(f"GSD {self.gsd_cm:.2f} cm/px")
        if self.camera:
            parts.append(self.camera)
        if self.planner:
            parts.append(f"planner {self.planner}")
        return " · ".join(parts)


def key_figures(mission: Mission, altitude_m: float | None = None) -> KeyFigures:
    """The mission's :class:`KeyFigures`: the flown figures of :func:`summarize`, the ground and
    free-space coverage, GSD, camera and planner of its ``mavplan`` block when it has one."""
    summary = summarize(mission)
    meta = mission.metadata or {}

    def figure(key: str) -> float | None:
        value = meta.get(key)
        return float(value) if isinstance(value, (int, float)) else None

    return KeyFigures(
        path_length_m=summary.path_length_m,
        photos=summary.photos,
        flight_time_s=summary.flight_time_s,
        sweeps=summary.sweeps,
        ground_coverage=figure("ground_coverage"),
        attainable=figure("attainable"),
        free_space_coverage=figure("free_space_coverage"),
        altitude_m=float(altitude_m) if altitude_m is not None else None,
        gsd_cm=meta.get("gsd_cm"),
        camera=meta.get("camera"),
        planner=meta.get("planner"),
        max_altitude_m=summary.max_altitude_m,
    )
