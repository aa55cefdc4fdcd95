"""The path a mission's items fly, read back from the items alone (not from a planner's legs).

Used by every picture of a mission file (the PNG and HTML previews, the KML export), so a
``.plan`` edited in QGC or a ``.waypoints`` from Mission Planner is shown just as faithfully.
The camera is on between a DO_SET_CAM_TRIGG_DIST with a distance and the next one with 0 (the
item pattern of :mod:`mavplan.mission.builder`: WP, 206 [t, 0, 1], WP, 206 [0, 0, 1]); those
stretches are the sweeps, the rest are connections.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..metrics import photo_offsets
from .items import (
    DO_SET_CAM_TRIGG_DIST,
    FRAME_GLOBAL,
    FRAME_GLOBAL_INT,
    NAV_LAND,
    NAV_RETURN_TO_LAUNCH,
    NAV_TAKEOFF,
    Mission,
)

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


__all__ = ["LatLonAlt", "PathPiece", "PieceKind", "flight_pieces", "photo_centres"]
