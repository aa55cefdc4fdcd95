"""Autopilot dialects: what PX4 and ArduPilot expect on the wire (survey-mavlink-notes §C.3).

* ArduPilot: seq 0 is the home position (NAV_WAYPOINT, frame GLOBAL, AMSL), so every item of the
  mission shifts by one.
* PX4: no home item; commands without a position are only parsed in MAV_FRAME_MISSION (2) — sent
  in frame 0 or 3 they are rejected as MAV_MISSION_UNSUPPORTED — and positional items only in
  frames 0/3 (5/6), never the terrain frames 10/11.
"""

from __future__ import annotations

from dataclasses import replace

from ..errors import InputError
from .items import (
    DO_JUMP,
    FRAME_GLOBAL,
    FRAME_GLOBAL_TERRAIN_ALT,
    FRAME_GLOBAL_TERRAIN_ALT_INT,
    FRAME_MISSION,
    NAV_WAYPOINT,
    Mission,
    MissionItem,
)


def home_item(mission: Mission) -> MissionItem:
    lat, lon, alt = mission.home
    return MissionItem(NAV_WAYPOINT, FRAME_GLOBAL, (0.0, 0.0, 0.0, 0.0), lat, lon, alt)


def vehicle_items(mission: Mission, firmware: str) -> list[MissionItem]:
    """The mission list as ``firmware`` ("px4" or "ardupilot") must receive it."""
    if firmware == "ardupilot":
        return [home_item(mission), *mission.items]
    if firmware == "px4":
        return [px4_item(item, n) for n, item in enumerate(mission.items, start=1)]
    raise InputError(f"unknown firmware '{firmware}'; use px4 or ardupilot")


def px4_item(item: MissionItem, index: int) -> MissionItem:
    """``item`` as PX4 takes it: DO commands in frame 2, DO_JUMP targets shifted to PX4's 0-based
    sequence (no home item); terrain frames are refused."""
    if item.command == DO_JUMP:
        item = replace(item, params=(item.params[0] - 1, *item.params[1:]))
    return _px4_frame(item, index)


def _px4_frame(item: MissionItem, index: int) -> MissionItem:
    if item.is_positional:
        if item.frame in (FRAME_GLOBAL_TERRAIN_ALT, FRAME_GLOBAL_TERRAIN_ALT_INT):
            raise InputError(
                f"item {index} (command {item.command}) uses the terrain frame {item.frame}, "
                "which PX4 rejects; re-plan with relative altitudes for PX4"
            )
        return item
    if item.frame != FRAME_MISSION:
        return replace(item, frame=FRAME_MISSION)
    return item
