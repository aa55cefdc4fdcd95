"""What an autopilot keeps of the mission items it stores, and the check after a download.

An autopilot does not store MISSION_ITEM_INT messages: it converts each item into its own
record and builds a new message from that record when a ground station downloads the list.
Whatever the record has no room for comes back as 0, whole-number fields come back truncated,
frames come back normalised. The tables below say, per firmware and command, what comes back
for each of param1..4, the position and the frame; :func:`list_difference` compares what was
sent, passed through those rules, with what the vehicle holds, and names the first field that
differs. The rules come from downloading items sent with fractional, negative and NaN values
to ArduCopter, ArduPlane and PX4 SIH in SITL (``docs/upload.md`` has the measured table), and
agree with ArduPilot's ``AP_Mission::mission_cmd_to_mavlink_int`` and PX4's
``MavlinkMissionManager::format_mavlink_mission_item``.

A command not in the tables is compared field by field as sent (float32): a firmware that
changes one of its fields is reported, naming the field, rather than trusted.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..mission.items import FRAME_MISSION, MissionItem

MISSION, FENCE, RALLY = 0, 1, 2  # MAV_MISSION_TYPE
LIST_NAMES = {MISSION: "mission", FENCE: "geofence", RALLY: "rally points"}
ITEM_NAMES = {MISSION: "mission item", FENCE: "geofence item", RALLY: "rally point"}

# How one param comes back.
F = "f"  # as sent, in float32 (NaN stays NaN)
ZERO = "0"  # not stored: 0
INT = "int"  # a whole number, truncated toward zero (NaN: 0)
INT255 = "int255"  # a whole number, at most 255
SIGN = "sign"  # -1 if negative, else 1 (NaN: 1)
BOOL = "bool"  # 1 if positive, else 0
YAW = "yaw"  # degrees, wrapped into [0, 360) (NaN stays NaN)
ROUND = "round"  # the nearest whole number
_NONE = (ZERO, ZERO, ZERO, ZERO)

# ArduPilot (AP_Mission): param rules per command, Copter / Rover / Sub.
_AP_PARAMS: dict[int, tuple[str, str, str, str]] = {
    16: (INT, ZERO, ZERO, ZERO),  # NAV_WAYPOINT: hold time in whole seconds
    17: (ZERO, ZERO, INT, ZERO),  # NAV_LOITER_UNLIM: radius
    18: (INT, ZERO, INT, BOOL),  # NAV_LOITER_TURNS: turns, radius, exit crosstrack
    19: (INT, ZERO, SIGN, BOOL),  # NAV_LOITER_TIME: time, direction, exit crosstrack
    20: _NONE,  # NAV_RETURN_TO_LAUNCH
    21: (INT, ZERO, ZERO, SIGN),  # NAV_LAND: abort altitude, yaw direction
    22: (INT, ZERO, ZERO, ZERO),  # NAV_TAKEOFF: minimum pitch
    30: (INT, ZERO, ZERO, ZERO),  # NAV_CONTINUE_AND_CHANGE_ALT
    31: (ZERO, INT, ZERO, BOOL),  # NAV_LOITER_TO_ALT: radius, exit crosstrack
    82: (INT, ZERO, ZERO, ZERO),  # NAV_SPLINE_WAYPOINT: hold time
    93: (F, INT, INT, INT),  # NAV_DELAY
    112: (F, ZERO, ZERO, ZERO),  # CONDITION_DELAY
    114: (F, ZERO, ZERO, ZERO),  # CONDITION_DISTANCE
    115: (F, F, INT, INT),  # CONDITION_YAW
    177: (INT, INT, ZERO, ZERO),  # DO_JUMP: target, repeats
    178: (INT, F, F, ZERO),  # DO_CHANGE_SPEED: speed type, speed, throttle
    181: (INT, INT, ZERO, ZERO),  # DO_SET_RELAY
    183: (INT, INT, ZERO, ZERO),  # DO_SET_SERVO
    189: _NONE,  # DO_LAND_START
    195: (INT, ZERO, ZERO, ZERO),  # DO_SET_ROI_LOCATION
    197: (INT, ZERO, ZERO, ZERO),  # DO_SET_ROI_NONE
    201: (INT, ZERO, ZERO, ZERO),  # DO_SET_ROI
    206: (F, ZERO, INT, ZERO),  # DO_SET_CAM_TRIGG_DIST: distance, trigger once now
    207: (INT, ZERO, ZERO, ZERO),  # DO_FENCE_ENABLE
    531: (INT, F, ZERO, ZERO),  # SET_CAMERA_ZOOM
    2000: (INT, F, INT, INT),  # IMAGE_START_CAPTURE
    2500: (INT, ZERO, ZERO, ZERO),  # VIDEO_START_CAPTURE
    5001: (INT, ZERO, ZERO, ZERO),  # NAV_FENCE_POLYGON_VERTEX_INCLUSION: vertex count
    5002: (INT, ZERO, ZERO, ZERO),  # NAV_FENCE_POLYGON_VERTEX_EXCLUSION
    5003: (F, ZERO, ZERO, ZERO),  # NAV_FENCE_CIRCLE_INCLUSION: radius
    5004: (F, ZERO, ZERO, ZERO),  # NAV_FENCE_CIRCLE_EXCLUSION
    5100: _NONE,  # NAV_RALLY_POINT
}
# ArduPlane keeps a waypoint's acceptance radius and pass-by distance (whole metres, ≤ 255).
_AP_PLANE_PARAMS = {16: (ZERO, INT255, INT255, ZERO)}
# Commands ArduPilot stores with a location (AP_Mission::stored_in_location); the others come
# back with position 0 and frame 0.
_AP_LOCATION = frozenset({16, 17, 18, 19, 21, 22, 30, 31, 82, 84, 85, 92, 94, 179, 189, 191,
                          195, 201, 5001, 5002, 5003, 5004, 5100})  # fmt: skip

# PX4 (mission_item_s): items with a position (any frame but MISSION) keep these params ...
_PX4_POSITIONAL: dict[int, tuple[str, str, str, str]] = {
    16: (F, F, ZERO, YAW),  # NAV_WAYPOINT: hold time, acceptance radius, yaw
    17: (ZERO, ZERO, F, YAW),  # NAV_LOITER_UNLIM: radius, yaw
    19: (F, BOOL, F, BOOL),  # NAV_LOITER_TIME
    21: (ZERO, INT, ZERO, YAW),  # NAV_LAND: precision land mode, yaw
    22: (ZERO, ZERO, ZERO, YAW),  # NAV_TAKEOFF: yaw
    31: (BOOL, F, ZERO, BOOL),  # NAV_LOITER_TO_ALT
    84: (ZERO, ZERO, ZERO, YAW),  # NAV_VTOL_TAKEOFF
    85: (ZERO, ZERO, ZERO, YAW),  # NAV_VTOL_LAND
    195: _NONE,  # DO_SET_ROI_LOCATION
    5001: (ROUND, ZERO, ZERO, ZERO),  # fence vertex: vertex count
    5002: (ROUND, ZERO, ZERO, ZERO),
    5003: (F, ZERO, ZERO, ZERO),  # fence circle: radius
    5004: (F, ZERO, ZERO, ZERO),
    5100: _NONE,  # NAV_RALLY_POINT
}
# ... and items in frame MISSION keep all seven fields as sent, DO_JUMP's counts as integers.
_PX4_FRAME_MISSION = {177: (INT, INT, F, F)}
_FENCE_COMMANDS = frozenset({5001, 5002, 5003, 5004})
# Frames that mean the same altitude reference.
_FRAME_CLASS = {0: 0, 5: 0, 3: 3, 6: 3, 10: 10, 11: 10}
PARAM_NAMES = ("param1", "param2", "param3", "param4")


@dataclass(frozen=True)
class Storage:
    """How the vehicle stores items: ``firmware`` "ardupilot", "px4", or None for a vehicle
    that keeps what it is sent (MAVSDK's ``mission_raw_server``); ``fixed_wing`` for ArduPlane."""

    firmware: str | None
    fixed_wing: bool = False


@dataclass(frozen=True)
class _Rules:
    params: tuple[str, str, str, str]
    position: str  # "e7": lat/lon in 1e-7°; "raw": x/y integers as sent; "none": not stored
    altitude: str  # "f": float32; "cm" / "m": whole centimetres / metres; "none": not stored
    frame: str  # "class": equivalent frames compared; "none": not compared
    autocontinue: bool | None  # what it comes back as; None: as sent


def rules(item: MissionItem, kind: int, storage: Storage) -> _Rules:
    """What the vehicle keeps of ``item`` in list ``kind`` (MISSION, FENCE, RALLY)."""
    positional_frame = item.frame != FRAME_MISSION
    if storage.firmware == "ardupilot":
        table = _AP_PLANE_PARAMS if storage.fixed_wing and item.command in _AP_PLANE_PARAMS \
            else _AP_PARAMS  # fmt: skip
        params = table.get(item.command, (F, F, F, F))
        cont = kind == MISSION  # a mission item always comes back "continue", the others never
        if item.command not in _AP_PARAMS:
            return _Rules(params, "e7" if positional_frame else "raw", "f",
                          "class" if positional_frame else "none", cont)  # fmt: skip
        if item.command not in _AP_LOCATION:
            return _Rules(params, "none", "none", "none", cont)
        if kind == FENCE:
            return _Rules(params, "e7", "none", "none", cont)
        return _Rules(params, "e7", "m" if kind == RALLY else "cm", "class", cont)
    if storage.firmware == "px4":
        cont = False if kind == FENCE else None
        if not positional_frame:
            params = _PX4_FRAME_MISSION.get(item.command, (F, F, F, F))
            return _Rules(params, "raw", "f", "none", cont)
        params = _PX4_POSITIONAL.get(item.command, (F, F, F, F))
        frame = "none" if item.command in _FENCE_COMMANDS else "class"
        return _Rules(params, "e7", "f", frame, cont)
    if positional_frame:
        return _Rules((F, F, F, F), "e7", "f", "class" if item.is_positional else "none", None)
    return _Rules((F, F, F, F), "raw", "f", "none", None)


def mavlink_name(enum: str, value: int, prefix: str | None = None) -> str:
    """``value`` as MAVLink names it, without ``prefix`` (default: the enum's name):
    NAV_WAYPOINT, GLOBAL_RELATIVE_ALT; the number if pymavlink's common dialect does not know it."""
    from pymavlink.dialects.v20 import common

    entry = common.enums.get(enum, {}).get(value)
    prefix = enum + "_" if prefix is None else prefix
    if entry is None or not entry.name.startswith(prefix):
        return str(value)
    return entry.name[len(prefix) :]


def _f32(v: float) -> float:
    return float(np.float32(v))


def kept_param(rule: str, v: float) -> float:
    """The value a param sent as ``v`` comes back as under ``rule``."""
    if rule == F:
        return v if math.isnan(v) else _f32(v)
    if rule == ZERO:
        return 0.0
    if rule == SIGN:
        return -1.0 if v < 0 else 1.0
    if rule == BOOL:
        return 1.0 if v > 0 else 0.0
    if rule == YAW:
        return v if math.isnan(v) else _f32(v % 360.0)
    if not math.isfinite(v):
        return 0.0
    if rule == ROUND:
        return float(math.floor(v + 0.5))
    whole = float(math.trunc(_f32(v)))
    return min(whole, 255.0) if rule == INT255 else whole


def kept_altitude(rule: str, z: float) -> float:
    """The altitude an item sent with ``z`` comes back with: whole centimetres (ArduPilot
    stores ``(int)(z * 100.0f)``), whole metres (ArduPilot rally points), float32, or 0."""
    if rule == "none" or not math.isfinite(z):
        return 0.0 if rule == "none" else z
    if rule == "cm":
        return math.trunc(float(np.float32(z) * np.float32(100.0))) / 100.0
    if rule == "m":
        return float(math.trunc(_f32(z)))
    return _f32(z)


def e7(deg: float) -> int:
    """Degrees as MISSION_ITEM_INT's x/y: × 1e7, rounded half away from zero (MAVSDK's
    ``std::round``)."""
    v = deg * 1e7 if math.isfinite(deg) else 0.0
    return int(math.copysign(math.floor(abs(v) + 0.5), v))


def _raw(v: float) -> int:
    return int(v) if math.isfinite(v) else 0


def _same_param(rule: str, want: float, got: float) -> bool:
    if math.isnan(want) or math.isnan(got):
        return math.isnan(want) and math.isnan(got)
    if rule == YAW:
        d = abs(want - got) % 360.0
        return min(d, 360.0 - d) <= 1e-4
    return abs(want - got) <= max(1e-6, 1e-6 * abs(want))


def show(v: float) -> str:
    """A number as the messages print it: 5.0, 25.3, nan."""
    if math.isnan(v):
        return "NaN"
    if v == int(v) and abs(v) < 1e15:
        return f"{v:.1f}"
    return f"{v:.7g}"


def item_difference(sent: MissionItem, held: MissionItem, kind: int,
                    storage: Storage) -> tuple[str, str, str | None, str] | None:  # fmt: skip
    """The first field in which ``held`` is not what the vehicle makes of ``sent``:
    (field, sent value, value the vehicle was expected to keep if it differs, held value)."""
    if sent.command != held.command:
        return ("command", mavlink_name("MAV_CMD", sent.command), None,
                mavlink_name("MAV_CMD", held.command))  # fmt: skip
    r = rules(sent, kind, storage)
    for name, rule, a, b in zip(PARAM_NAMES, r.params, sent.params, held.params):
        want = kept_param(rule, a)
        if not _same_param(rule, want, b):
            return name, show(a), None if _same_param(F, want, a) else show(want), show(b)
    if r.position == "e7":
        for name, a, b in (("latitude", sent.lat, held.lat), ("longitude", sent.lon, held.lon)):
            if e7(a) != e7(b):
                return name, f"{a:.7f}", None, f"{b:.7f}"
    else:
        for name, a, b in (("x (param5)", sent.lat, held.lat), ("y (param6)", sent.lon, held.lon)):
            want = _raw(a) if r.position == "raw" else 0
            if want != _raw(b):
                return name, str(_raw(a)), None if want == _raw(a) else str(want), str(_raw(b))
    alt_want = kept_altitude(r.altitude, sent.alt)
    alt_tol = 0.005 if r.altitude == "cm" else 1e-4 + 1e-6 * abs(alt_want)
    same_alt = math.isnan(alt_want) and math.isnan(held.alt) or abs(alt_want - held.alt) <= alt_tol
    if not same_alt:
        name = "altitude" if r.position == "e7" else "z (param7)"
        shown = None if _same_param(F, alt_want, sent.alt) else show(alt_want)
        return name, show(sent.alt), shown, show(held.alt)
    if r.frame == "class" and _FRAME_CLASS.get(sent.frame, sent.frame) != _FRAME_CLASS.get(
        held.frame, held.frame
    ):
        return ("frame", mavlink_name("MAV_FRAME", sent.frame), None,
                mavlink_name("MAV_FRAME", held.frame))  # fmt: skip
    cont = sent.autocontinue if r.autocontinue is None else r.autocontinue
    if cont != held.autocontinue:
        return "autocontinue", str(int(sent.autocontinue)), None, str(int(held.autocontinue))
    return None


def list_difference(sent: Sequence[MissionItem], held: Sequence[MissionItem], kind: int,
                    storage: Storage, home_first: bool = False) -> str | None:  # fmt: skip
    """Why the vehicle's list ``held`` is not what it makes of ``sent`` (None if it is).

    ``home_first``: item 0 of both is a home position (ArduPilot's mission): the vehicle's
    own, not compared; a list of only a home, or none, is an empty mission.

    Examples
    --------
    >>> wp = MissionItem(16, 3, (0.0, 5.0, 0.0, float("nan")), 60.17, 24.94, 30.0)
    >>> list_difference([wp], [wp], MISSION, Storage("px4")) is None
    True
    >>> held = MissionItem(16, 6, (0.0, 0.0, 0.0, float("nan")), 60.17, 24.94, 30.0)
    >>> list_difference([wp], [held], MISSION, Storage("px4"))
    'mission item 0 (NAV_WAYPOINT): param2 sent 5.0, vehicle holds 0.0'
    """
    start = 1 if home_first else 0
    sent_n, held_n = max(0, len(sent) - start), max(0, len(held) - start)
    if sent_n != held_n:
        noun = {MISSION: "mission items", FENCE: "geofence items", RALLY: "rally points"}[kind]
        extra = " besides its home" if home_first else ""
        return f"the vehicle holds {held_n} {noun}{extra}, {sent_n} were sent"
    for seq in range(start, len(sent)):
        diff = item_difference(sent[seq], held[seq], kind, storage)
        if diff is not None:
            field, a, kept, b = diff
            as_kept = f" (stored as {kept})" if kept is not None else ""
            return (f"{ITEM_NAMES[kind]} {seq} ({mavlink_name('MAV_CMD', sent[seq].command)}): "
                    f"{field} sent {a}{as_kept}, vehicle holds {b}")  # fmt: skip
    return None


def dropped_params(items: Sequence[MissionItem], kind: int, storage: Storage) -> list[str]:
    """Params set in ``items`` (non-zero, not NaN) that the vehicle does not keep, one note
    per command and param: "NAV_WAYPOINT param2 (sent 5.0)"."""
    notes: dict[tuple[int, int], str] = {}
    for it in items:
        r = rules(it, kind, storage)
        for k, (rule, v) in enumerate(zip(r.params, it.params)):
            if rule == ZERO and math.isfinite(v) and v != 0 and (it.command, k) not in notes:
                notes[it.command, k] = (f"{mavlink_name('MAV_CMD', it.command)} "
                                        f"{PARAM_NAMES[k]} (sent {show(v)})")  # fmt: skip
    return list(notes.values())
