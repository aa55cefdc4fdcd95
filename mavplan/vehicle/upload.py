"""Upload a mission to a vehicle and prove it arrived: MAVSDK 4.x ``mission_raw``.

The vehicle must end up holding either exactly the planned mission (verified by downloading it
back and comparing item by item with what its firmware keeps of each item, :mod:`.echo`) or its
previous mission (backed up first, restored and verified if the upload or the verification
fails). MAVSDK's transfer timeout is 2.5 s, so a link cut of a few seconds fails an upload and
leaves the vehicle with a partial list: hence the retries and the restore
(``shared/reference/mavsdk-notes.md``).
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace

from ..errors import MavplanError
from ..mission.dialect import vehicle_items
from ..mission.items import (
    DO_JUMP,
    FRAME_GLOBAL,
    FRAME_GLOBAL_RELATIVE_ALT,
    FRAME_MISSION,
    MAV_TYPE_FIXED_WING,
    MAV_TYPE_QUADROTOR,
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
from .echo import FENCE, LIST_NAMES, MISSION, RALLY, Storage, dropped_params, e7, list_difference
from .echo import mavlink_name as mavlink_name
from .messages import MAV_MISSION_NO_SPACE, Failure, failure_message
from .messages import refusal_reason as refusal_reason

UPLOAD_TRIES = 3
RETRY_DELAY_S = 3.0
# MISSION_COUNT is a uint16.
MAX_ITEMS = 65535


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


def vehicle_storage(system, detected: str | None) -> Storage:
    """How the vehicle behind ``system`` stores items (:mod:`.echo`): its firmware, and for
    ArduPilot whether it is ArduPlane (a fixed-wing or VTOL heartbeat)."""
    from mavsdk import Vehicle

    return Storage(detected, fixed_wing=system.vehicle_type() == Vehicle.FIXED_WING)


def vehicle_lists(
    url: str, timeout_s: float = 10.0, progress: Progress | None = None
) -> tuple[Storage, dict[int, list[MissionItem]]]:
    """How the vehicle at ``url`` stores items, and its lists as it sends them: MISSION (for
    ArduPilot seq 0 is its home), FENCE, RALLY. ``progress(stage, done, total)`` follows each
    download ("downloading mission", …) as :func:`upload_verified` does."""
    from mavsdk.plugins.mission_raw import MissionRaw, MissionRawResult

    from .link_watch import LinkWatch

    with autopilot_link(url, timeout_s) as (system, detected):
        storage = vehicle_storage(system, detected)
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
    return storage, lists


def download_lists(
    url: str, timeout_s: float = 10.0, progress: Progress | None = None
) -> Mission:
    """The vehicle's mission, geofence and rally points as a :class:`Mission`.

    ArduPilot's item 0 is its home and becomes ``Mission.home``; for other autopilots the home
    is taken from the first positional item (altitude unknown: 0). ``progress(stage, done,
    total)`` follows each list ("downloading mission", …) as :func:`upload_verified` does.
    """
    storage, lists = vehicle_lists(url, timeout_s, progress)
    detected = storage.firmware
    items = lists[MISSION]
    if detected == "ardupilot" and items:
        home_item, items = items[0], items[1:]
        home = (home_item.lat, home_item.lon, home_item.alt)
    else:
        first = next((i for i in items if i.is_positional), None)
        home = (first.lat, first.lon, 0.0) if first else (0.0, 0.0, 0.0)
    if detected == "px4":  # PX4 counts DO_JUMP targets from 0 (no home item), a Mission from 1
        items = [replace(i, params=(i.params[0] + 1, *i.params[1:])) if i.command == DO_JUMP
                 else i for i in items]  # fmt: skip
    return Mission(
        items=tuple(items),
        home=home,
        firmware=detected or "px4",
        vehicle_type=MAV_TYPE_FIXED_WING if storage.fixed_wing else MAV_TYPE_QUADROTOR,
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
    """What was uploaded: dialect, items per list (MISSION, FENCE, RALLY), tries per list, and
    the params set in the plan that this vehicle does not keep (:func:`.echo.dropped_params`)."""

    firmware: str
    counts: dict[int, int]
    tries: dict[int, int]
    not_kept: list[str] = field(default_factory=list)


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
            x, y = e7(it.lat), e7(it.lon)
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


def _finite(v: float) -> float:
    return v if v == v and abs(v) != float("inf") else 0.0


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




class _Session:
    """One upload's link to the vehicle: transfers, verification and the restore."""

    def __init__(self, system, storage: Storage, progress: Progress | None) -> None:
        from mavsdk.plugins.mission_raw import MissionRaw

        from .link_watch import LinkWatch

        self.raw = MissionRaw(system)
        self.watch = LinkWatch(system, system.get_system_id())
        self.storage = storage
        self.progress = progress
        self.backups: dict[int, list[MissionItem]] = {}
        r = self.raw
        self.uploads = {MISSION: r.upload_mission_async, FENCE: r.upload_geofence_async,
                        RALLY: r.upload_rally_points_async}  # fmt: skip
        self.downloads = {MISSION: r.download_mission_async, FENCE: r.download_geofence_async,
                          RALLY: r.download_rallypoints_async}  # fmt: skip

    def home_first(self, kind: int) -> bool:
        """ArduPilot's mission starts with its home (seq 0): the vehicle's own, never ours."""
        return kind == MISSION and self.storage.firmware == "ardupilot"

    def download(self, kind: int, stage: str | None = None,
                 total: int | None = None) -> list[MissionItem] | str:  # fmt: skip
        """The vehicle's list, or the failed result's name."""
        from mavsdk.plugins.mission_raw import MissionRawResult

        result, wire = run_transfer(self.watch, self.downloads[kind], (), kind, upload=False,
                                    stage=stage, total=total, progress=self.progress)  # fmt: skip
        if result == MissionRawResult.SUCCESS:
            return from_wire(wire or [])
        if result == MissionRawResult.NO_MISSION_AVAILABLE:
            return []
        return result.name

    def differs(self, kind: int, sent: list[MissionItem], held: list[MissionItem]) -> str | None:
        return list_difference(sent, held, kind, self.storage, self.home_first(kind))

    def _send(self, kind: int, items: list[MissionItem], stage: str | None) -> Failure | None:
        """Upload ``items`` once (a list of nothing, or of only ArduPilot's home, is a clear)."""
        from mavsdk.plugins.mission_raw import MissionRawError, MissionRawResult

        if len(items) > self.home_first(kind):
            result, _ = run_transfer(self.watch, self.uploads[kind], (to_wire(items, kind),), kind,
                                     upload=True, stage=stage, total=len(items),
                                     progress=self.progress)  # fmt: skip
            if result == MissionRawResult.SUCCESS:
                return None
            ack = self.watch.wait_ack(kind) if result != MissionRawResult.TIMEOUT else None
            ack = ack if ack else None  # 0 = ACCEPTED: not an answer to report
            booting = ack == MAV_MISSION_NO_SPACE and self.watch.booting()
            limit = None
            if ack == MAV_MISSION_NO_SPACE and not booting:
                limit = self.watch.items_supported(wait_s=0.5)
            t = self.watch.transfer(kind)
            requested = t.requested if t.requested >= 0 else None
            return Failure(result.name, ack, requested, limit, booting)
        if kind == MISSION:
            try:
                self.raw.clear_mission()
            except MissionRawError as exc:
                return Failure(exc.result.name)
            return None
        if not self.watch.clear(kind):
            return Failure(f"the vehicle did not acknowledge clearing its {LIST_NAMES[kind]}")
        return None

    def put(self, kind: int, items: list[MissionItem], show: bool = False) -> Failure | None:
        """Upload and verify once; why it failed, or None."""
        name = LIST_NAMES[kind]
        failure = self._send(kind, items, f"uploading {name}" if show else None)
        if failure is not None:
            return failure
        stage = f"verifying {name}" if show and len(items) > self.home_first(kind) else None
        back = self.download(kind, stage, len(items))
        if isinstance(back, str):
            return Failure(back)
        diff = self.differs(kind, items, back)
        return Failure(diff, mismatch=True) if diff else None

    def back_up(self, kinds) -> None:
        for kind in kinds:
            back = self.download(kind)
            if isinstance(back, str):
                raise VehicleError(f"cannot read the vehicle's current {LIST_NAMES[kind]} "
                                   f"({back}); nothing was changed")  # fmt: skip
            self.backups[kind] = back

    def restore(self, failed_kind: int) -> bool:
        """Put every list back as it was, verified; lists the vehicle still holds unchanged
        are only checked."""
        self.watch.wait_quiet(failed_kind)  # let a vehicle still in the transfer time out
        for kind, backup in self.backups.items():
            for attempt in range(UPLOAD_TRIES):
                if attempt:
                    time.sleep(RETRY_DELAY_S)
                now = self.download(kind)
                if not isinstance(now, str) and self.differs(kind, backup, now) is None:
                    break
                if self.put(kind, backup) is None:
                    break
            else:
                return False
        return True

    def upload(self, kind: int, items: list[MissionItem], timeout_s: float,
               log: Callable[[str], None]) -> tuple[Failure | None, int]:  # fmt: skip
        """Upload and verify ``items``, retrying failed transfers: (why it failed or None,
        tries). A vehicle still booting is waited for once, not counted as a retry."""
        failure = None
        boot_wait = False
        attempt = 0
        while attempt < UPLOAD_TRIES + boot_wait:
            attempt += 1
            if attempt > 1 and not (failure and failure.booting):
                # After a timeout the vehicle keeps requesting items for its own 2.5 s; an
                # immediate retry is answered BUSY (mavsdk-notes: 3 s later works).
                time.sleep(RETRY_DELAY_S)
            log(f"uploading {LIST_NAMES[kind]}: {len(items)} items (try {attempt})")
            failure = self.put(kind, items, show=True)
            if failure is None or (failure.booting and boot_wait):
                break
            if failure.booting:
                # ArduPilot answers NO_SPACE until it has booted (issue 4)
                log(f"the vehicle is still booting (NO_SPACE); waiting up to {timeout_s:g} s "
                    "for it to be ready")  # fmt: skip
                boot_wait = True
                if not self.watch.wait_ready(timeout_s):
                    break
            elif failure.refused:
                break
        return failure, attempt

    def close(self) -> None:
        self.watch.close()


def _failure_text(failure: Failure, items: list[MissionItem], kind: int, firmware: str,
                  tries: int, timeout_s: float) -> str:  # fmt: skip
    if failure.booting:
        return (f"the vehicle is still booting after {timeout_s:g} s (heartbeat BOOT/CALIBRATING, "
                "answers NO_SPACE); let it finish starting (ArduPilot SITL needs a ground station "
                "connected) or raise --timeout")  # fmt: skip
    if failure.refused:
        return failure_message(failure, items, kind, firmware)
    return f"{LIST_NAMES[kind]} upload failed after {tries} tries ({failure.reason})"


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

    Each list is downloaded back and compared with what the vehicle's firmware keeps of each
    item (:func:`.echo.list_difference`). ``progress(stage, done, total)`` is told, on the
    calling thread, how far each upload ("uploading mission", …) and each verifying download
    ("verifying mission", …) has got: ``done`` never decreases within a stage and reaches
    ``total`` when the stage succeeds. A vehicle that answers NO_SPACE while its heartbeat says
    BOOT or CALIBRATING is waited for (at most ``timeout_s``) and asked again. Raises
    :class:`VehicleError` naming the refused item or the differing field, and saying which
    state the vehicle is left in: its previous lists (verified) or unknown.
    """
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
        lists = {MISSION: vehicle_items(mission, firmware)}
        if with_fence:
            lists[FENCE] = fence_items(mission)
        if with_rally:
            lists[RALLY] = rally_items(mission)
        session = _Session(system, vehicle_storage(system, detected), progress)
        try:
            not_kept = [n for kind, items in lists.items()
                        for n in dropped_params(items, kind, session.storage)]  # fmt: skip
            if not_kept:
                log("this vehicle does not store " + ", ".join(not_kept))
            session.back_up(lists)
            tries: dict[int, int] = {}
            for kind, items in lists.items():
                if len(items) <= session.home_first(kind) and session.differs(
                    kind, items, session.backups[kind]
                ) is None:
                    tries[kind] = 0  # empty, and empty on the vehicle already
                    continue
                failure, tries[kind] = session.upload(kind, items, timeout_s, log)
                if failure is not None:
                    log(f"{LIST_NAMES[kind]} upload failed ({failure.reason}); restoring the "
                        "previous lists")  # fmt: skip
                    state = (
                        "it holds its previous mission, fence and rally points (verified)"
                        if session.restore(kind)
                        else "restoring its previous lists failed too: its state is unknown — "
                        "clear it before flight"
                    )
                    what = _failure_text(failure, items, kind, firmware, tries[kind], timeout_s)
                    raise VehicleError(f"{what}; {state}")
            # items of the plan: an ArduPilot mission's home item is not one of them
            counts = {k: len(v) - (k == MISSION and firmware == "ardupilot")
                      for k, v in lists.items()}  # fmt: skip
            return UploadReport(firmware, counts, tries, not_kept)
        finally:
            session.close()
