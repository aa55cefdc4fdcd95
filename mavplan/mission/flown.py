"""The path a mission's items fly, read back from the items alone (not from a planner's legs).

Used by every picture of a mission file (the PNG and HTML previews, the KML export), so a
``.plan`` edited in QGC or a ``.waypoints`` from Mission Planner is shown just as faithfully.
The camera is on between a DO_SET_CAM_TRIGG_DIST with a distance and the next one with 0 (the
item pattern of :mod:`mavplan.mission.builder`: WP, 206 [t, 0, 1], WP, 206 [0, 0, 1]); those
stretches are the sweeps, the rest are connections. :func:`arduplane_photos` counts the photos
ArduPlane takes along the track it flies through the items (``mavplan info``'s count for an
ArduPlane plan, :mod:`mavplan.mission.summary`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..geodesy import LocalFrame
from ..metrics import photo_offsets
from ..model import Vehicle
from ..planning.flown import flown_track, turn_anticipation
from .items import (
    DO_SET_CAM_TRIGG_DIST,
    FRAME_GLOBAL,
    FRAME_GLOBAL_INT,
    NAV_LAND,
    NAV_RETURN_TO_LAUNCH,
    NAV_TAKEOFF,
    NAV_WAYPOINT,
    Mission,
)

# ArduPilot's camera checks the distance flown since its last photo this often
# (AP_Camera_Backend::update, called at 50 Hz): a photo is taken at the first check at or past
# the trigger distance, so photos are that check's travel farther apart, on average half of it.
AP_CAMERA_UPDATE_HZ = 50.0

PieceKind = Literal["sweep", "connection"]
LatLonAlt = tuple[float, float, float]


@dataclass(frozen=True)
class PathPiece:
    """A run of the flown path with the camera in one state.

    ``points`` are (lat, lon, alt above home) as the items give them; ``trigger_distance`` is the
    camera's distance between photos on a sweep (0 on a connection).
    """

    kind: PieceKind
    points: tuple[LatLonAlt, ...]
    trigger_distance: float = 0.0


def flight_pieces(mission: Mission) -> list[PathPiece]:
    """The flown path from the mission items, split where the camera goes on or off.

    From home on the ground: the takeoff climb (a fixed wing's with a launch heading: along
    the line to its first waypoint), every positional item in order (items at 0, 0
    mean "here" and are skipped, as in :mod:`mavplan.mission.summary`), then RTL back over home
    (at the last altitude) and down, or LAND. Altitudes are above home: frame 0 (AMSL, as
    ``.waypoints`` store some items) is converted with the home altitude.
    """
    home_lat, home_lon, home_alt = mission.home
    # A fixed wing with a launch heading climbs out along it to the first waypoint (straight
    # ahead, :mod:`mavplan.planning.launch`), not over home.
    launched = mission.metadata.get("launch_heading_deg") is not None
    pieces: list[PathPiece] = []
    current: list[LatLonAlt] = [(home_lat, home_lon, 0.0)]
    kind: PieceKind = "connection"
    trigger = 0.0

    def add(p: LatLonAlt) -> None:
        if p != current[-1]:
            current.append(p)

    def switch(new_kind: PieceKind, new_trigger: float) -> None:
        nonlocal current, kind, trigger
        if new_kind == kind and new_trigger == trigger:
            return
        last = current[-1]
        if len(current) > 1:
            pieces.append(PathPiece(kind, tuple(current), trigger))
        current, kind, trigger = [last], new_kind, new_trigger

    for item in mission.items:
        if item.command == DO_SET_CAM_TRIGG_DIST:
            distance = item.params[0]
            if math.isfinite(distance) and distance > 0:
                switch("sweep", float(distance))
            else:
                switch("connection", 0.0)
        elif item.command in (NAV_RETURN_TO_LAUNCH, NAV_LAND):
            if item.command == NAV_LAND and not (item.lat == 0 and item.lon == 0):
                target = (item.lat, item.lon)
            elif item.command == NAV_LAND:
                target = current[-1][:2]
            else:
                target = (home_lat, home_lon)
            add((target[0], target[1], current[-1][2]))
            add((target[0], target[1], 0.0))
        elif item.command == NAV_TAKEOFF and launched:
            continue
        elif item.is_positional and not (item.lat == 0 and item.lon == 0):
            amsl = item.frame in (FRAME_GLOBAL, FRAME_GLOBAL_INT)
            alt = item.alt - home_alt if amsl else item.alt
            if not math.isfinite(alt):
                alt = current[-1][2]
            add((float(item.lat), float(item.lon), float(alt)))
        elif item.command == NAV_TAKEOFF:
            if not launched:
                add((current[-1][0], current[-1][1], float(item.alt)))
    if len(current) > 1:
        pieces.append(PathPiece(kind, tuple(current), trigger))
    return pieces


def photo_centres(points: np.ndarray, trigger_distance: float) -> np.ndarray:
    """Photo positions along one sweep polyline (n, 3): start, every trigger distance, end
    (:func:`mavplan.metrics.photo_offsets`, as the autopilot takes them).

    Examples
    --------
    >>> photo_centres(np.array([[0.0, 0, 30], [25.0, 0, 30]]), 10.0)[:, 0].tolist()
    [0.0, 10.0, 20.0, 25.0]
    """
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    cumulative = np.concatenate([[0.0], np.cumsum(steps)])
    along = photo_offsets(float(cumulative[-1]), trigger_distance)
    return np.column_stack([np.interp(along, cumulative, points[:, k]) for k in range(3)])


def arduplane_photos(mission: Mission, speed: float, turn_radius: float,
                     acceptance_radius: float | None = None) -> int:
    """How many photos ArduPlane takes flying ``mission`` at ``speed`` (m/s) with its turns
    at ``turn_radius``: AP_Camera (``AP_Camera_Backend``) along the track the aircraft flies
    (:func:`mavplan.planning.flown.flown_track`, :func:`_plane_track`), not along the
    waypoints' polyline.

    A DO_SET_CAM_TRIGG_DIST runs when ArduPlane counts the waypoint before it reached
    (``Plane::verify_nav_wp``): within the item's own acceptance radius (NAV_WAYPOINT param2),
    else within the turn distance of the turn there (:func:`~mavplan.planning.flown.
    turn_anticipation`: 0 straight on), or once past the waypoint's finish line. A sweep start
    reached out of a sharp turn (a short connection before it) is passed off the sweep's line,
    and the aircraft closes onto the line on its way to the sweep end it is flown to: that
    stretch is taken as the straight line from where it passed the start to the end — longer
    than the sweep, so one photo more on test_flight's plane survey's three such sweeps (93
    photos, as ArduPlane SITL took; 90 along the polyline). A photo is taken whenever the
    aircraft is the trigger distance (in a straight line) from the last one, checked
    :data:`AP_CAMERA_UPDATE_HZ` times a second; param3 = 1 takes one at once (also at the
    stop).

    Parameters
    ----------
    mission
        An ArduPlane mission (items, home).
    speed
        The cruise speed (m/s): how far it flies between two camera checks.
    turn_radius
        The aircraft's turn radius (m), as planned (the ``mavplan`` block's ``turn_radius_m``).
    acceptance_radius
        The 90° turn distance (m); None: ArduPlane's default for ``speed``.

    Returns
    -------
    int
        The photos taken, one per CAMERA_FEEDBACK.

    Examples
    --------
    >>> from mavplan.mission.items import MissionItem
    >>> wp = lambda n, r=0.0: MissionItem(16, 3, (0, r, 0, 0), 60.0 + n / 111_320, 25.0, 60.0)
    >>> cam = lambda d: MissionItem(206, 0, (d, 0, 1, 0))
    >>> m = Mission(items=(wp(0), cam(20.0), wp(100, 1.0), cam(0.0)), home=(60.0, 25.0, 0.0),
    ...             vehicle_type=1, firmware="ardupilot")
    >>> arduplane_photos(m, 15.0, 50.0)   # at 0, 20.1, 40.2, 60.3, 80.4 m and the stop at 100
    6
    """
    vehicle = Vehicle("fixedwing", speed, turn_radius, firmware="ardupilot",
                      acceptance_radius=acceptance_radius)  # fmt: skip
    points, reach, exact, marks = _camera_waypoints(mission, vehicle)
    step = speed / AP_CAMERA_UPDATE_HZ
    samples = _resample(_plane_track(points, exact, vehicle), step)
    reached = _reached(samples, points, reach)
    photos, trigger, at, since = 0, 0.0, 0, 0
    for k, distance, once in marks:
        if trigger > 0:
            flown = samples[at : reached[k] + 1]
            if exact[k] and all(_turn_deg(points, j) < 0.5 for j in range(since + 1, k)):
                # Closing onto a sweep from where it passed its start, to the end it is
                # flown to: along the chord (L1 converges onto the line on the way).
                flown = _resample(np.array([samples[at], points[k, :2]]), step)
            photos += _distance_photos(flown, trigger)
        at, trigger, since = reached[k], distance, k
        photos += int(once)
    if trigger > 0:
        photos += _distance_photos(samples[at:], trigger)
    return photos


def _camera_waypoints(mission: Mission, vehicle: Vehicle):
    """(waypoints (n, 3) ENU from home; each one's reach distance: its own acceptance radius
    (param2 > 0: flown to, flown_track's ``exact``) or the turn distance; which are flown to;
    the camera items as (index of the waypoint before them, trigger distance, trigger once))."""
    lat0, lon0, alt0 = mission.home
    frame = LocalFrame(lat0, lon0, 0.0)
    points: list[tuple[float, float, float]] = [(0.0, 0.0, 0.0)]
    radius: list[float] = [math.nan]
    marks: list[tuple[int, float, bool]] = []
    for item in mission.items:
        if item.command == DO_SET_CAM_TRIGG_DIST:
            d = item.params[0] if math.isfinite(item.params[0]) else 0.0
            marks.append((len(points) - 1, max(float(d), 0.0), item.params[2] == 1))
        elif (item.is_positional and item.command != NAV_TAKEOFF
              and not (item.lat == 0 and item.lon == 0)):  # fmt: skip
            e, n, _ = frame.to_enu(item.lon, item.lat, 0.0)
            alt = item.alt - alt0 if item.frame in (FRAME_GLOBAL, FRAME_GLOBAL_INT) else item.alt
            points.append((float(e), float(n), float(alt) if math.isfinite(alt) else 0.0))
            given = item.params[1] if item.command == NAV_WAYPOINT else 0.0
            radius.append(float(given) if math.isfinite(given) and given > 0 else math.nan)
    pts = np.asarray(points)
    reach = np.asarray(radius)
    exact = ~np.isnan(reach)
    for k in np.flatnonzero(~exact):
        reach[k] = turn_anticipation(vehicle, _turn_deg(pts, k))
    return pts, reach, exact, marks


def _plane_track(points: np.ndarray, exact: np.ndarray, vehicle: Vehicle) -> np.ndarray:
    """The track ArduPlane flies through ``points``: :func:`~mavplan.planning.flown.
    flown_track` from each waypoint flown to (``exact``: it is there, or past its finish
    line, before it goes on) to the next, without the waypoints it flies straight on through
    (a sweep start in line with the leg before it: L1 follows the same line on past it, and
    closes onto it out of a turn along the whole line, not just up to that waypoint)."""
    stops = [0, *np.flatnonzero(exact[1:-1]) + 1, len(points) - 1]
    pieces = [points[:1]]
    for a, b in zip(stops[:-1], stops[1:]):
        keep = [k for k in range(a, b + 1) if k in (a, b) or _turn_deg(points, k) >= 0.5]
        pieces.append(flown_track(points[keep], vehicle)[0][1:])
    return np.vstack(pieces)


def _turn_deg(pts: np.ndarray, k: int) -> float:
    """The turn at waypoint k (degrees; 0 at the ends and where a neighbour coincides)."""
    if k == 0 or k + 1 >= len(pts):
        return 0.0
    a, b = pts[k, :2] - pts[k - 1, :2], pts[k + 1, :2] - pts[k, :2]
    if np.hypot(*a) < 1e-6 or np.hypot(*b) < 1e-6:
        return 0.0
    return abs(math.degrees(math.atan2(a[0] * b[1] - a[1] * b[0], float(a @ b))))


def _resample(track: np.ndarray, step: float) -> np.ndarray:
    """The track's horizontal positions every ``step`` metres (and its vertices)."""
    out = [track[:1, :2]]
    for j in range(len(track) - 1):
        a, b = track[j, :2], track[j + 1, :2]
        n = max(1, math.ceil(float(np.hypot(*(b - a))) / step))
        out.append(a + np.arange(1, n + 1)[:, None] / n * (b - a))
    return np.vstack(out)


def _reached(samples: np.ndarray, points: np.ndarray, reach: np.ndarray) -> list[int]:
    """For each waypoint, the index of the sample at which it counts reached, one after the
    other as the mission runs: the first sample from the previous one's within its reach
    distance of it or past its finish line (the line through it square to the leg to it)."""
    out, at = [0], 0
    for k in range(1, len(points)):
        prev = next((p for p in points[k - 1 :: -1] if np.hypot(*(points[k, :2] - p[:2])) > 1e-6),
                    points[k - 1])  # fmt: skip
        rel = samples[at:] - points[k, :2]
        past = rel @ (points[k, :2] - prev[:2]) >= 0
        done = (np.hypot(rel[:, 0], rel[:, 1]) <= reach[k]) | past
        at += int(np.argmax(done)) if done.any() else len(rel) - 1
        out.append(at)
    return out


def _distance_photos(samples: np.ndarray, trigger: float) -> int:
    """Photos along ``samples`` after the first (where the camera was turned on): one whenever
    a sample is ``trigger`` from the last photo, in a straight line (AP_Camera's check)."""
    n, j, last = 0, 0, samples[0]
    while True:
        far = np.hypot(*(samples[j:] - last).T) >= trigger
        if not far.any():
            return n
        j += int(np.argmax(far))
        last, n = samples[j], n + 1


__all__ = ["AP_CAMERA_UPDATE_HZ", "LatLonAlt", "PathPiece", "PieceKind", "arduplane_photos",
           "flight_pieces", "photo_centres"]
