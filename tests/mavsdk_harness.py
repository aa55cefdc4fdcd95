"""A real vehicle-side mission protocol for tests: MAVSDK's MissionRawServer, in this process.

:func:`vehicle_link` starts two MAVSDK instances talking MAVLink over UDP loopback: a vehicle
(``ComponentType.AUTOPILOT`` with a ``MissionRawServer``) and a ground station whose
``MissionRaw`` plugin imports and uploads. What the server's incoming-mission callback receives is
what an independent implementation of the protocol got from us — no SITL needed.

The server identifies as a GENERIC autopilot, so MAVSDK applies no PX4/ArduPilot dialect rules
(e.g. no ArduPilot home at seq 0): check dialects on the items you build, not here.
"""

from __future__ import annotations

import contextlib
import faulthandler
import math
import queue
import socket
import struct
from collections.abc import Iterator, Sequence
from typing import Any

import mavsdk
from mavsdk import ComponentType, Configuration, ConnectionResult, Mavsdk
from mavsdk.plugins.mission_raw import MissionImportData, MissionRaw
from mavsdk.plugins.mission_raw_server import MissionRawServer, MissionRawServerResult

MISSION, FENCE, RALLY = 0, 1, 2  # MAV_MISSION_TYPE
FRAME_MISSION = 2
NAN = math.nan


def _silent(level: Any, message: str, file: str | None, line: int) -> bool:
    return True  # True = handled: suppresses MAVSDK's default debug output to stderr


def free_udp_port() -> int:
    """A UDP port on 127.0.0.1 that was free just now (one per link, so tests never collide)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class VehicleLink:
    """The ground-station end of a :func:`vehicle_link`, plus what the vehicle end received."""

    def __init__(self, mission_raw: MissionRaw, timeout_s: float) -> None:
        self.mission_raw = mission_raw
        self.timeout_s = timeout_s
        self._received: dict[int, queue.Queue[tuple[MissionRawServerResult, list[Any]]]] = {
            t: queue.Queue() for t in (MISSION, FENCE, RALLY)
        }

    def on_incoming(self, result: MissionRawServerResult, plan: Any, _user_data: Any) -> None:
        """Server callback, on MAVSDK's thread: only queue (a blocking MAVSDK call here hangs)."""
        items = list(plan.mission_items)
        if items:
            self._received[items[0].mission_type].put((result, items))

    def import_plan(self, plan_text: str) -> MissionImportData:
        """MAVSDK's own .plan importer (needs a connected system, hence here)."""
        return self.mission_raw.import_qgroundcontrol_mission_from_string(plan_text)

    def upload(self, items: Sequence[Any], mission_type: int = MISSION) -> list[Any]:
        """Upload ``items`` (non-empty; an empty upload is a clear) and return what the vehicle got.

        Raises ``MissionRawError`` if the transfer fails and ``TimeoutError`` if the vehicle
        reports nothing within ``timeout_s``.
        """
        if not items:
            raise ValueError("nothing to upload (an empty upload clears the vehicle's list)")
        upload = {
            MISSION: self.mission_raw.upload_mission,
            FENCE: self.mission_raw.upload_geofence,
            RALLY: self.mission_raw.upload_rally_points,
        }[mission_type]
        upload(list(items))  # blocking; MAVSDK times out after 5 × 0.5 s without answers
        try:
            result, received = self._received[mission_type].get(timeout=self.timeout_s)
        except queue.Empty:
            raise TimeoutError(f"vehicle reported no mission_type {mission_type} upload") from None
        if result != MissionRawServerResult.SUCCESS:
            raise AssertionError(f"vehicle side reported {result.name}")
        return received


@contextlib.contextmanager
def vehicle_link(timeout_s: float = 5.0, watchdog_s: float = 20.0) -> Iterator[VehicleLink]:
    """Vehicle + ground station over UDP loopback on a fresh port; both torn down on exit.

    Every wait has a timeout, and a faulthandler watchdog kills the process (with a traceback)
    after ``watchdog_s`` in case a MAVSDK call blocks for good: a hung test run is worse than a
    failed one.
    """
    mavsdk.log_subscribe(_silent)
    port = free_udp_port()
    faulthandler.dump_traceback_later(watchdog_s, exit=True)
    try:
        vehicle_config = Configuration.create_with_component_type(ComponentType.AUTOPILOT)
        with Mavsdk(vehicle_config) as vehicle:
            _connect(vehicle, f"udpout://127.0.0.1:{port}")
            server = MissionRawServer(vehicle.server_component())
            gcs_config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
            with Mavsdk(gcs_config) as gcs:
                _connect(gcs, f"udpin://127.0.0.1:{port}")
                system = gcs.first_autopilot(timeout_s)
                if system is None:
                    raise TimeoutError(f"no vehicle heartbeat on udp {port} within {timeout_s} s")
                link = VehicleLink(MissionRaw(system), timeout_s)
                server.subscribe_incoming_mission(link.on_incoming)
                yield link
    finally:
        faulthandler.cancel_dump_traceback_later()


@contextlib.contextmanager
def mission_server(port: int) -> Iterator[dict[int, list[Any]]]:
    """MAVSDK as the autopilot on ``udpout://127.0.0.1:port``: it stores what it is sent and
    serves downloads. Yields the latest list received per mission type (for a ground station
    under test that connects by itself, e.g. ``mavplan upload``)."""
    mavsdk.log_subscribe(_silent)
    received: dict[int, list[Any]] = {}

    def on_incoming(_result: Any, plan: Any, _ud: Any) -> None:
        items = list(plan.mission_items)
        if items:
            received[items[0].mission_type] = items

    with Mavsdk(Configuration.create_with_component_type(ComponentType.AUTOPILOT)) as vehicle:
        _connect(vehicle, f"udpout://127.0.0.1:{port}")
        server = MissionRawServer(vehicle.server_component())
        server.subscribe_incoming_mission(on_incoming)
        yield received


def _connect(instance: Mavsdk, url: str) -> None:
    result = instance.add_any_connection(url)
    if result != ConnectionResult.SUCCESS:
        raise ConnectionError(f"{url}: {ConnectionResult(result).name}")


# What the wire does to our numbers, to compare a file with what the vehicle received.


def f32(x: float) -> float:
    """What survives a MAVLink float field."""
    return struct.unpack("<f", struct.pack("<f", x))[0]


def same_f32(got: float, want: float | None) -> bool:
    want = NAN if want is None else float(want)
    return math.isnan(got) and math.isnan(want) or got == f32(want)


def wire_xy(value: float | None, frame: int) -> int:
    """x/y of MISSION_ITEM_INT as MAVSDK computes them from a .plan (1e7 except frame 2)."""
    if value is None:
        return 0
    return int(value) if frame == FRAME_MISSION else round_half_away(value * 1e7)


def round_half_away(x: float) -> int:
    """C++ std::round (MAVSDK's), not Python's round-half-to-even: 85465760.5 → 85465761."""
    return int(math.copysign(math.floor(abs(x) + 0.5), x))


def assert_received_equals_file(received: list[Any], file_items: list[dict[str, Any]]) -> None:
    assert len(received) == len(file_items)
    for seq, (got, item) in enumerate(zip(received, file_items)):
        where = f"seq {seq} ({item['command']})"
        assert (got.seq, got.mission_type) == (seq, MISSION), where
        assert (got.command, got.frame) == (item["command"], item["frame"]), where
        assert got.autocontinue == int(item["autoContinue"]), where
        params = item["params"]
        for k in range(4):
            assert same_f32(getattr(got, f"param{k + 1}"), params[k]), f"{where} param{k + 1}"
        assert (got.x, got.y) == (wire_xy(params[4], got.frame), wire_xy(params[5], got.frame))
        assert same_f32(got.z, params[6]), f"{where} z"
