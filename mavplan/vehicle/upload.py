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
import threading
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
from ..progress import Progress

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


def download_lists(
    url: str, timeout_s: float = 10.0, progress: Progress | None = None
) -> Mission:
    """The vehicle's mission, geofence and rally points as a :class:`Mission`.

    ArduPilot's item 0 is its home and becomes ``Mission.home``; for other autopilots the home
    is taken from the first positional item (altitude unknown: 0). ``progress(stage, done,
    total)`` follows each list ("downloading mission", …) as :func:`upload_verified` does.
    """
    from mavsdk.plugins.mission_raw import MissionRaw, MissionRawResult

    from .link_watch import LinkWatch

    with autopilot_link(url, timeout_s) as (system, detected):
        raw = MissionRaw(system)
        watch = LinkWatch(system, system.get_system_id())
        lists = {}
        try:
            for kind, fetch in ((MISSION, raw.download_mission_async),
                                (FENCE, raw.download_geofence_async),
                                (RALLY, raw.download_rallypoints_async)):  # fmt: skip
                result, wire = run_transfer(watch, fetch, (), kind, upload=False,
                                            stage=f"downloading {LIST_NAMES[kind]}",
                                            progress=progress)  # fmt: skip
                if result == MissionRawResult.SUCCESS:
                    lists[kind] = from_wire(wire or [])
                elif result == MissionRawResult.NO_MISSION_AVAILABLE:
                    lists[kind] = []
                else:
                    raise VehicleError(
                        f"cannot download the vehicle's {LIST_NAMES[kind]} ({result.name}); "
                        "check the link and try again"
                    )
        finally:
            watch.close()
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


@dataclass(frozen=True)
class Failure:
    """Why one upload, or its verification, of one list failed."""

    reason: str  # MissionRawResult name, or what the verification found
    ack: int | None = None  # MISSION_ACK error type the vehicle answered, if one was heard
    seq: int | None = None  # highest item the vehicle had asked for when it answered
    supported: int | None = None  # item limit the vehicle stated (STATUSTEXT), if any
    booting: bool = False  # NO_SPACE while the heartbeat says BOOT / CALIBRATING

    @property
    def refused(self) -> bool:
        """A retry cannot change this answer."""
        if self.ack is not None:
            return self.ack in REFUSED_ACKS
        return self.reason in REFUSALS


# MAV_MISSION_RESULT (common.xml): what the vehicle said, in words, and which are refusals.
ACK_WORDS = {
    1: "generic error",
    2: "coordinate frame not supported",
    3: "command not supported",
    4: "no space for the items",
    5: "a parameter is invalid",
    6: "param1 is invalid",
    7: "param2 is invalid",
    8: "param3 is invalid",
    9: "param4 is invalid",
    10: "x / latitude is invalid",
    11: "y / longitude is invalid",
    12: "param7 / altitude is invalid",
    13: "item out of sequence",
    14: "not accepting missions from this ground station",
    15: "operation cancelled",
}
MAV_MISSION_NO_SPACE = 4
MAV_MISSION_DENIED = 14
REFUSED_ACKS = frozenset({2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 14})


def mavlink_name(enum: str, value: int, prefix: str | None = None) -> str:
    """``value`` as MAVLink names it, without ``prefix`` (default: the enum's name):
    NAV_WAYPOINT, GLOBAL_RELATIVE_ALT; the number if pymavlink's common dialect does not know it."""
    from pymavlink.dialects.v20 import common

    entry = common.enums.get(enum, {}).get(value)
    prefix = enum + "_" if prefix is None else prefix
    if entry is None or not entry.name.startswith(prefix):
        return str(value)
    return entry.name[len(prefix) :]


def _fix_for(failure: Failure, item: MissionItem) -> str:
    cmd = mavlink_name("MAV_CMD", item.command)
    ack = failure.ack
    if ack == 2:
        frame = mavlink_name("MAV_FRAME", item.frame)
        return (f"this vehicle does not take {cmd} in frame {frame}: plan or re-save the file "
                "for its firmware (--firmware px4|ardupilot)")  # fmt: skip
    if ack == 3:
        return (f"this vehicle does not support {cmd}: plan for its firmware "
                "(--firmware px4|ardupilot) or leave the command out")  # fmt: skip
    if ack is not None and 6 <= ack <= 12:
        values = (*item.params, item.lat, item.lon, item.alt)
        names = ("param1", "param2", "param3", "param4", "latitude", "longitude", "altitude")
        k = ack - 6
        return (f"{names[k]} = {values[k]:g} is out of range for this vehicle: change the "
                "planning option that sets it, or check the vehicle's parameters")  # fmt: skip
    if ack == MAV_MISSION_DENIED:
        return ("the vehicle takes no mission now (another ground station may be uploading, "
                "or it is flying the mission): wait or disconnect the other one, then upload "
                "again")  # fmt: skip
    return "check the item's command, frame and parameters against the firmware's documentation"


def _no_room_fix(kind: int) -> str:
    return {
        MISSION: "split the area into smaller surveys, or fly higher / with less overlap for "
        "fewer sweeps",
        FENCE: "simplify the obstacles and no-fly zones (fewer vertices) or upload with --no-fence",
        RALLY: "use fewer rally points or upload with --no-rally",
    }[kind]


def failure_message(failure: Failure, items: list[MissionItem], kind: int, firmware: str) -> str:
    """One line on a refused upload: the item and command the vehicle refused (the highest seq
    it had requested, :mod:`.link_watch`), the reason in words and the fix; for NO_SPACE the
    vehicle's limit where it stated one."""
    name = LIST_NAMES[kind]
    n = len(items)
    if failure.ack == MAV_MISSION_NO_SPACE or failure.reason == "TOO_MANY_MISSION_ITEMS":
        noun = {MISSION: "mission items", FENCE: "geofence items", RALLY: "rally points"}[kind]
        this = {MISSION: "this mission", FENCE: "this geofence", RALLY: "the plan"}[kind]
        if failure.supported is not None:
            what = f"the vehicle holds at most {failure.supported} {noun}, {this} has {n}"
        elif failure.seq is not None and 0 < failure.seq < n:
            what = (f"the vehicle ran out of room at {name} item {failure.seq}: it holds at most "
                    f"{failure.seq} {noun}, {this} has {n}")  # fmt: skip
        else:
            what = (f"the vehicle has no room for {n} {noun} (NO_SPACE; it did not say how many "
                    "it holds)")  # fmt: skip
        return f"{what}; {_no_room_fix(kind)}"
    if failure.ack == MAV_MISSION_DENIED and failure.seq is None:
        return (f"the vehicle refused the {name} (MAV_MISSION_DENIED): it takes no mission now "
                "(another ground station may be uploading, or it is flying the mission); wait "
                "or disconnect the other one, then upload again")  # fmt: skip
    if failure.ack is not None and failure.seq is not None and 0 <= failure.seq < n:
        item = items[failure.seq]
        ack_name = mavlink_name("MAV_MISSION_RESULT", failure.ack, prefix="")
        return (f"the vehicle refused {name} item {failure.seq} "
                f"({mavlink_name('MAV_CMD', item.command)}): {ACK_WORDS.get(failure.ack, '?')} "
                f"({ack_name}); {_fix_for(failure, item)}")  # fmt: skip
    return refusal_reason(failure.reason, items, firmware, name)


TRANSFER_STALL_S = 30.0  # MAVSDK gives up after 2.5 s without an answer; this only guards a hang


def run_transfer(watch, start, args: tuple, kind: int, *, upload: bool, stage: str | None = None,
                 total: int | None = None, progress: Progress | None = None):  # fmt: skip
    """Run one async MAVSDK transfer (``start(*args, callback)``) and wait for it on this thread,
    telling ``progress`` how many items the vehicle has asked for (upload) or sent (download;
    ``total`` None: the count the vehicle announced). Returns (result, downloaded items)."""
    from mavsdk.plugins.mission_raw import MissionRawResult

    done = threading.Event()
    box: list = []

    def finished(result, *rest) -> None:  # MAVSDK's thread
        box.append((result, rest[0] if len(rest) > 1 else None))
        done.set()

    watch.begin(kind)
    start(*args, finished)
    shown, last_change = -1, time.monotonic()
    while not done.wait(0.05):
        t = watch.transfer(kind)
        n = t.requested if upload else t.received
        if n > shown:
            shown, last_change = n, time.monotonic()
            of = total if total is not None else t.count
            if progress and stage and of:
                progress(stage, min(max(n, 0), of), of)
        elif time.monotonic() - last_change > TRANSFER_STALL_S:
            raise VehicleError(
                f"the {LIST_NAMES[kind]} transfer stalled for {TRANSFER_STALL_S:g} s; "
                "check the link, then download the vehicle's lists to see its state"
            )
    result, items = box[0]
    if result == MissionRawResult.SUCCESS and progress and stage:
        of = total if total is not None else len(items or [])
        if of:  # an empty list is no stage to show
            progress(stage, of, of)
    return result, items


def upload_verified(
    url: str,
    mission: Mission,
    *,
    firmware: str = "auto",
    timeout_s: float = 10.0,
    with_fence: bool = True,
    with_rally: bool = True,
    log: Callable[[str], None] = lambda _msg: None,
    progress: Progress | None = None,
) -> UploadReport:
    """Upload ``mission`` (and its fence and rally points) to the vehicle at ``url``, verified.

    ``progress(stage, done, total)`` is told, on the calling thread, how far each upload
    ("uploading mission", …) and each verifying download ("verifying mission", …) has got:
    ``done`` never decreases within a stage and reaches ``total`` when the stage succeeds.
    A vehicle that answers NO_SPACE while its heartbeat says BOOT or CALIBRATING is waited for
    (at most ``timeout_s``) and asked again. Raises :class:`VehicleError` naming the refused
    item, where the vehicle refused one, and saying which state the vehicle is left in.
    """
    from mavsdk.plugins.mission_raw import MissionRaw, MissionRawError, MissionRawResult

    from .link_watch import LinkWatch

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
        watch = LinkWatch(system, system.get_system_id())
        try:
            lists = {MISSION: vehicle_items(mission, firmware)}
            if with_fence:
                lists[FENCE] = fence_items(mission)
            if with_rally:
                lists[RALLY] = rally_items(mission)
            uploads = {MISSION: raw.upload_mission_async, FENCE: raw.upload_geofence_async,
                       RALLY: raw.upload_rally_points_async}  # fmt: skip
            downloads = {MISSION: raw.download_mission_async, FENCE: raw.download_geofence_async,
                         RALLY: raw.download_rallypoints_async}  # fmt: skip

            def download(kind: int, stage: str | None = None, total: int | None = None):
                """The vehicle's list, or the failed result's name."""
                result, wire = run_transfer(watch, downloads[kind], (), kind, upload=False,
                                            stage=stage, total=total,
                                            progress=progress)  # fmt: skip
                if result == MissionRawResult.SUCCESS:
                    return from_wire(wire or [])
                if result == MissionRawResult.NO_MISSION_AVAILABLE:
                    return []
                return result.name

            def put(kind: int, items: list[MissionItem], show: bool = False) -> Failure | None:
                """Upload and verify once; why it failed, or None."""
                name = LIST_NAMES[kind]
                if items:
                    stage = f"uploading {name}" if show else None
                    result, _ = run_transfer(watch, uploads[kind], (to_wire(items, kind),), kind,
                                             upload=True, stage=stage, total=len(items),
                                             progress=progress)  # fmt: skip
                    if result != MissionRawResult.SUCCESS:
                        ack = None
                        if result != MissionRawResult.TIMEOUT:
                            ack = watch.wait_ack(kind)
                        t = watch.transfer(kind)
                        ack = ack if ack else None  # 0 = ACCEPTED: not an answer to report
                        booting = ack == MAV_MISSION_NO_SPACE and watch.booting()
                        limit = None
                        if ack == MAV_MISSION_NO_SPACE and not booting:
                            limit = watch.items_supported(wait_s=0.5)
                        requested = t.requested if t.requested >= 0 else None
                        return Failure(result.name, ack, requested, limit, booting)
                elif kind == MISSION:
                    try:
                        raw.clear_mission()
                    except MissionRawError as exc:
                        return Failure(exc.result.name)
                elif not watch.clear(kind):
                    return Failure(f"the vehicle did not acknowledge clearing its {name}")
                back = download(kind, f"verifying {name}" if show and items else None, len(items))
                if isinstance(back, str):
                    return Failure(back)
                home_first = kind == MISSION and firmware == "ardupilot"
                diff = first_difference(items, back, home_first=home_first)
                return Failure(diff) if diff else None

            backups: dict[int, list[MissionItem]] = {}
            for kind in lists:
                back = download(kind)
                if isinstance(back, str):
                    raise VehicleError(f"cannot read the vehicle's current {LIST_NAMES[kind]} "
                                       f"({back}); nothing was changed")  # fmt: skip
                backups[kind] = back

            def restore(failed_kind: int) -> bool:
                """Put every list back as it was, verified; lists the vehicle still holds
                unchanged are only checked."""
                watch.wait_quiet(failed_kind)  # let a vehicle still in the transfer time out
                for kind in lists:
                    home_first = kind == MISSION and firmware == "ardupilot"
                    for attempt in range(UPLOAD_TRIES):
                        if attempt:
                            time.sleep(RETRY_DELAY_S)
                        now = download(kind)
                        if not isinstance(now, str) and first_difference(
                            backups[kind], now, home_first=home_first
                        ) is None:
                            break
                        if put(kind, backups[kind]) is None:
                            break
                    else:
                        return False
                return True

            tries: dict[int, int] = {}
            for kind, items in lists.items():
                if not items and not backups[kind]:
                    tries[kind] = 0
                    continue
                failure = None
                boot_wait = False  # one wait for a booting vehicle, not counted as a retry
                attempt = 0
                while attempt < UPLOAD_TRIES + boot_wait:
                    attempt += 1
                    if attempt > 1 and not (failure and failure.booting):
                        # After a timeout the vehicle keeps requesting items for its own 2.5 s;
                        # an immediate retry is answered BUSY (mavsdk-notes: 3 s later works).
                        time.sleep(RETRY_DELAY_S)
                    log(f"uploading {LIST_NAMES[kind]}: {len(items)} items (try {attempt})")
                    failure = put(kind, items, show=True)
                    tries[kind] = attempt
                    if failure is None or (failure.booting and boot_wait):
                        break
                    if failure.booting:
                        # ArduPilot answers NO_SPACE until it has booted (issue 4)
                        log(f"the vehicle is still booting (NO_SPACE); waiting up to "
                            f"{timeout_s:g} s for it to be ready")  # fmt: skip
                        boot_wait = True
                        if not watch.wait_ready(timeout_s):
                            break
                    elif failure.refused:
                        break
                if failure is not None:
                    name = LIST_NAMES[kind]
                    log(f"{name} upload failed ({failure.reason}); restoring the previous lists")
                    restored = restore(kind)
                    state = (
                        "it holds its previous mission, fence and rally points (verified)"
                        if restored
                        else "restoring its previous lists failed too: its state is unknown — "
                        "clear it before flight"
                    )
                    if failure.booting:
                        what = (f"the vehicle is still booting after {timeout_s:g} s (heartbeat "
                                "BOOT/CALIBRATING, answers NO_SPACE); let it finish starting "
                                "(ArduPilot SITL needs a ground station connected) or raise "
                                "--timeout")  # fmt: skip
                    elif failure.refused:
                        what = failure_message(failure, items, kind, firmware)
                    else:
                        what = f"{name} upload failed after {tries[kind]} tries ({failure.reason})"
                    raise VehicleError(f"{what}; {state}")
            return UploadReport(firmware, {k: len(v) for k, v in lists.items()}, tries)
        finally:
            watch.close()
