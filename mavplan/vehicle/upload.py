"""Upload a mission to a vehicle and prove it arrived: MAVSDK 4.x ``mission_raw``.

The vehicle must end up holding either exactly the planned mission (verified by downloading it
back and comparing item by item) or its previous mission (backed up first, restored and verified
if the upload or the verification fails). MAVSDK's transfer timeout is 2.5 s, so a link cut of a
few seconds fails an upload and leaves the vehicle with a partial list: hence the retries and the
restore (``shared/reference/mavsdk-notes.md``).
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass

from ..errors import MavplanError
from ..mission.dialect import vehicle_items
from ..mission.items import (
    FRAME_GLOBAL,
    FRAME_GLOBAL_RELATIVE_ALT,
    FRAME_MISSION,
    NAV_FENCE_CIRCLE_EXCLUSION,
    NAV_FENCE_CIRCLE_INCLUSION,
    NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
    NAV_FENCE_POLYGON_VERTEX_INCLUSION,
    NAV_RALLY_POINT,
    FenceCircle,
    FencePolygon,
    Mission,
    MissionItem,
)

MISSION, FENCE, RALLY = 0, 1, 2  # MAV_MISSION_TYPE
LIST_NAMES = {MISSION: "mission", FENCE: "geofence", RALLY: "rally points"}
UPLOAD_TRIES = 3
RETRY_DELAY_S = 3.0
# MISSION_COUNT is a uint16.
MAX_ITEMS = 65535
# Answers that a retry cannot change: the vehicle refuses these items.
REFUSALS = frozenset({"TOO_MANY_MISSION_ITEMS", "UNSUPPORTED", "DENIED", "INVALID_ARGUMENT"})


class VehicleError(MavplanError):
    """The vehicle could not be reached, or refused or garbled the upload."""


@contextlib.contextmanager
def autopilot_link(url: str, timeout_s: float) -> Iterator[tuple[object, str | None]]:
    """A MAVSDK ground station connected to the first autopilot heard on ``url``, and the
    autopilot's firmware as its heartbeat says ("px4", "ardupilot" or None for others)."""
    import mavsdk
    from mavsdk import Autopilot, ComponentType, Configuration, ConnectionResult, Mavsdk

    mavsdk.log_subscribe(lambda *_args: True)  # MAVSDK logs at debug level to stderr by default
    with Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION)) as m:
        result = m.add_any_connection(url)
        if result != ConnectionResult.SUCCESS:
            raise VehicleError(
                f"cannot open {url}: {ConnectionResult(result).name}; check the URL "
                "(udpin://0.0.0.0:14540, tcpout://127.0.0.1:5760, serial:///dev/ttyACM0:57600)"
            )
        system = m.first_autopilot(timeout_s)
        if system is None:
            raise VehicleError(f"no autopilot heard on {url} within {timeout_s:g} s; check the "
                               "link and that the vehicle is powered")  # fmt: skip
        detected = {Autopilot.PX4: "px4", Autopilot.ARDUPILOT: "ardupilot"}.get(
            system.autopilot_type()
        )
        yield system, detected


def download_lists(url: str, timeout_s: float = 10.0) -> Mission:
    """The vehicle's mission, geofence and rally points as a :class:`Mission`.

    ArduPilot's item 0 is its home and becomes ``Mission.home``; for other autopilots the home
    is taken from the first positional item (altitude unknown: 0).
    """
    from mavsdk.plugins.mission_raw import MissionRaw, MissionRawError, MissionRawResult

    with autopilot_link(url, timeout_s) as (system, detected):
        raw = MissionRaw(system)
        lists = {}
        for kind, fetch in ((MISSION, raw.download_mission), (FENCE, raw.download_geofence),
                            (RALLY, raw.download_rallypoints)):  # fmt: skip
            try:
                lists[kind] = from_wire(fetch())
            except MissionRawError as exc:
                if exc.result != MissionRawResult.NO_MISSION_AVAILABLE:
                    raise VehicleError(f"cannot download the vehicle's {LIST_NAMES[kind]} "
                                       f"({exc.result.name})") from None  # fmt: skip
                lists[kind] = []
    items = lists[MISSION]
    if detected == "ardupilot" and items:
        home_item, items = items[0], items[1:]
        home = (home_item.lat, home_item.lon, home_item.alt)
    else:
        first = next((i for i in items if i.is_positional), None)
        home = (first.lat, first.lon, 0.0) if first else (0.0, 0.0, 0.0)
    return Mission(
        items=tuple(items),
        home=home,
        firmware=detected or "px4",
        fence_polygons=_fence_polygons(lists[FENCE]),
        fence_circles=tuple(
            FenceCircle((i.lat, i.lon), i.params[0], i.command == NAV_FENCE_CIRCLE_INCLUSION)
            for i in lists[FENCE]
            if i.command in (NAV_FENCE_CIRCLE_INCLUSION, NAV_FENCE_CIRCLE_EXCLUSION)
        ),
        rally_points=tuple((i.lat, i.lon, i.alt) for i in lists[RALLY]),
    )


def _fence_polygons(items: list[MissionItem]) -> tuple[FencePolygon, ...]:
    """Vertex items back to polygons: runs of the same command, param1 vertices long."""
    polygons = []
    k = 0
    vertex_cmds = (NAV_FENCE_POLYGON_VERTEX_INCLUSION, NAV_FENCE_POLYGON_VERTEX_EXCLUSION)
    while k < len(items):
        item = items[k]
        if item.command not in vertex_cmds:
            k += 1
            continue
        n = max(1, int(item.params[0]))
        run = items[k : k + n]
        inclusion = item.command == NAV_FENCE_POLYGON_VERTEX_INCLUSION
        polygons.append(FencePolygon(tuple((i.lat, i.lon) for i in run), inclusion))
        k += n
    return tuple(polygons)


@dataclass(frozen=True)
class UploadReport:
    firmware: str
    counts: dict[int, int]
    tries: dict[int, int]


def fence_items(mission: Mission) -> list[MissionItem]:
    """Geofence as mission items: one vertex item per polygon vertex, param1 = vertex count."""
    items: list[MissionItem] = []
    for poly in mission.fence_polygons:
        cmd = (
            NAV_FENCE_POLYGON_VERTEX_INCLUSION
            if poly.inclusion
            else NAV_FENCE_POLYGON_VERTEX_EXCLUSION
        )
        n = float(len(poly.vertices))
        items += [MissionItem(cmd, FRAME_GLOBAL, (n, 0.0, 0.0, 0.0), lat, lon, 0.0)
                  for lat, lon in poly.vertices]  # fmt: skip
    for c in mission.fence_circles:
        cmd = NAV_FENCE_CIRCLE_INCLUSION if c.inclusion else NAV_FENCE_CIRCLE_EXCLUSION
        items.append(MissionItem(cmd, FRAME_GLOBAL, (c.radius, 0.0, 0.0, 0.0), *c.center, 0.0))
    return items


def rally_items(mission: Mission) -> list[MissionItem]:
    zero = (0.0, 0.0, 0.0, 0.0)
    return [MissionItem(NAV_RALLY_POINT, FRAME_GLOBAL_RELATIVE_ALT, zero, lat, lon, alt)
            for lat, lon, alt in mission.rally_points]  # fmt: skip


def to_wire(items: list[MissionItem], mission_type: int):
    """mavsdk MissionItem list: MISSION_ITEM_INT fields, lat/lon × 1e7 (frame 2: raw params)."""
    from mavsdk.plugins.mission_raw import MissionItem as WireItem

    out = []
    for seq, it in enumerate(items):
        if it.frame == FRAME_MISSION:
            x, y = int(_finite(it.lat)), int(_finite(it.lon))
        else:
            x, y = _e7(it.lat), _e7(it.lon)
        out.append(WireItem(seq, it.frame, it.command, 1 if seq == 0 else 0, int(it.autocontinue),
                            *it.params, x, y, it.alt, mission_type))  # fmt: skip
    return out


def from_wire(wire) -> list[MissionItem]:
    out = []
    for w in wire:
        scale = 1.0 if w.frame == FRAME_MISSION else 1e-7
        out.append(MissionItem(w.command, w.frame, (w.param1, w.param2, w.param3, w.param4),
                               w.x * scale, w.y * scale, w.z, bool(w.autocontinue)))  # fmt: skip
    return out


def _e7(deg: float) -> int:
    """MAVSDK's rounding (C++ std::round, half away from zero)."""
    v = _finite(deg) * 1e7
    return int(math.copysign(math.floor(abs(v) + 0.5), v))


def _finite(v: float) -> float:
    return 0.0 if not math.isfinite(v) else v


def refusal_reason(reason: str, items: list[MissionItem], firmware: str, name: str) -> str:
    """A one-line account of a refused upload, naming the first item the vehicle cannot take
    where the dialect rules (survey-mavlink-notes §C.3) tell which one it is."""
    if reason == "TOO_MANY_MISSION_ITEMS":
        return (
            f"the vehicle has no room for {len(items)} {name} items (NO_SPACE); split the "
            "area into smaller surveys, or fly higher / with less overlap for fewer sweeps"
        )
    for seq, it in enumerate(items):
        if firmware == "px4" and not it.is_positional and it.frame != FRAME_MISSION:
            return (f"the vehicle refused the {name} ({reason}): item {seq} (command {it.command}) "
                    f"is in frame {it.frame}, PX4 takes commands without a position only in "
                    "frame 2; re-plan or re-save the file for px4")  # fmt: skip
        if firmware == "px4" and it.frame in (10, 11):
            return (f"the vehicle refused the {name} ({reason}): item {seq} (command {it.command}) "
                    "uses a terrain frame, which PX4 rejects")  # fmt: skip
    return (f"the vehicle refused the {name} ({reason}); mavplan cannot tell which item: check the "
            "commands and frames this firmware supports")  # fmt: skip


def first_difference(
    sent: list[MissionItem], got: list[MissionItem], home_first: bool
) -> str | None:
    """Why ``got`` is not ``sent`` (None if it is), compared semantically: float32 params,
    lat/lon within 1e-7°, altitude within 1 cm, equivalent frames; item 0 of an ArduPilot
    mission comes back as the vehicle's own home and is not compared."""
    if len(sent) != len(got):
        return f"the vehicle holds {len(got)} items, {len(sent)} were sent"
    for seq, (a, b) in enumerate(zip(sent, got)):
        if seq == 0 and home_first:
            continue
        if not a.same_as(b, deg_tol=1.01e-7, alt_tol=0.01):
            return f"item {seq} differs: sent command {a.command} {a.params} at " \
                   f"({a.lat:.7f}, {a.lon:.7f}, {a.alt:.2f}), vehicle holds command {b.command} " \
                   f"{b.params} at ({b.lat:.7f}, {b.lon:.7f}, {b.alt:.2f})"  # fmt: skip
    return None


def upload_verified(
    url: str,
    mission: Mission,
    *,
    firmware: str = "auto",
    timeout_s: float = 10.0,
    with_fence: bool = True,
    with_rally: bool = True,
    log: Callable[[str], None] = lambda _msg: None,
) -> UploadReport:
    """Upload ``mission`` (and its fence and rally points) to the vehicle at ``url``, verified.

    Raises :class:`VehicleError` saying which state the vehicle is left in.
    """
    from mavsdk.plugins.mission_raw import MissionRaw, MissionRawError, MissionRawResult

    for label, count in (
        ("mission", len(mission.items) + 1),
        ("geofence", len(fence_items(mission))),
    ):
        if count > MAX_ITEMS:
            raise VehicleError(f"the {label} has {count} items, more than MAVLink's {MAX_ITEMS}; "
                               "split the area into smaller surveys")  # fmt: skip
    with autopilot_link(url, timeout_s) as (system, detected):
        if firmware == "auto":
            firmware = detected or mission.firmware
        elif detected and detected != firmware:
            raise VehicleError(f"the vehicle runs {detected}, not {firmware}; pass "
                               f"--firmware {detected} or --firmware auto")  # fmt: skip
        if detected and detected != mission.firmware and firmware != mission.firmware:
            log(f"converting a {mission.firmware} plan to the {firmware} dialect")
        raw = MissionRaw(system)
        lists = {MISSION: vehicle_items(mission, firmware)}
        if with_fence:
            lists[FENCE] = fence_items(mission)
        if with_rally:
            lists[RALLY] = rally_items(mission)
        ops = {
            MISSION: (raw.upload_mission, raw.download_mission),
            FENCE: (raw.upload_geofence, raw.download_geofence),
            RALLY: (raw.upload_rally_points, raw.download_rallypoints),
        }

        def download(kind: int) -> list[MissionItem]:
            try:
                return from_wire(ops[kind][1]())
            except MissionRawError as exc:
                if exc.result == MissionRawResult.NO_MISSION_AVAILABLE:
                    return []
                raise

        def put(kind: int, items: list[MissionItem]) -> str | None:
            """Upload and verify once; the reason it failed, or None."""
            try:
                if items:
                    ops[kind][0](to_wire(items, kind))
                elif kind == MISSION:
                    raw.clear_mission()
                else:
                    try:  # an empty upload is a clear; MAVSDK may answer it "no mission"
                        ops[kind][0]([])
                    except MissionRawError as exc:
                        if exc.result != MissionRawResult.NO_MISSION_AVAILABLE:
                            raise
                back = download(kind)
            except MissionRawError as exc:
                return f"{exc.result.name}"
            home_first = kind == MISSION and firmware == "ardupilot"
            return first_difference(items, back, home_first=home_first)

        backups: dict[int, list[MissionItem]] = {}
        for kind in lists:
            try:
                backups[kind] = download(kind)
            except MissionRawError as exc:
                name = LIST_NAMES[kind]
                reason = exc.result.name
                raise VehicleError(
                    f"cannot read the vehicle's current {name} ({reason}); nothing was changed"
                ) from None
        tries: dict[int, int] = {}
        for kind, items in lists.items():
            if not items and not backups[kind]:
                tries[kind] = 0
                continue
            reason = None
            for attempt in range(1, UPLOAD_TRIES + 1):
                if attempt > 1:
                    # After a timeout the vehicle keeps requesting items for its own 2.5 s; an
                    # immediate retry is answered BUSY (mavsdk-notes: one 3 s later succeeds).
                    time.sleep(RETRY_DELAY_S)
                log(f"uploading {LIST_NAMES[kind]}: {len(items)} items (try {attempt})")
                reason = put(kind, items)
                tries[kind] = attempt
                if reason is None or reason in REFUSALS:
                    break
            if reason is not None:
                log(f"{LIST_NAMES[kind]} upload failed ({reason}); restoring the previous lists")
                restored = all(put(k, backups[k]) is None for k in lists)
                state = (
                    "it holds its previous mission, fence and rally points (verified)"
                    if restored
                    else "restoring its previous lists failed too: its state is unknown — "
                    "clear it before flight"
                )
                if reason in REFUSALS:
                    what = refusal_reason(reason, items, firmware, LIST_NAMES[kind])
                else:
                    what = f"{LIST_NAMES[kind]} upload failed after {tries[kind]} tries ({reason})"
                raise VehicleError(f"{what}; {state}")
        return UploadReport(firmware, {k: len(v) for k, v in lists.items()}, tries)
