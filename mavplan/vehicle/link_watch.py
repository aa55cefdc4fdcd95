"""What the vehicle says on the link that MAVSDK's ``mission_raw`` does not pass on.

``mission_raw`` reports a refused upload as one result code: UNSUPPORTED_FRAME and UNSUPPORTED
both arrive as UNSUPPORTED, INVALID and INVALID_PARAM1..7 as INVALID_ARGUMENT, and never with
the item the vehicle refused (MAVSDK ``mavlink_mission_transfer_client.cpp``,
``process_mission_ack``). The heartbeat's ``system_status`` (is the vehicle still booting?) and
the vehicle's STATUSTEXTs ("Only 700 items are supported", ArduPilot) are not exposed either.

:class:`LinkWatch` listens to the same MAVSDK link through the ``mavlink_direct`` plugin (one
UDP port cannot have a second listener) and keeps, per mission type: the highest seq the vehicle
requested in the current transfer (the item a refusal is about: PX4 and ArduPilot request item
N, receive it, then answer MISSION_ACK with the error), the MISSION_ACK type, and how many items
the vehicle has sent in a download. MAVSDK calls these subscriptions on its own thread, slightly
after ``mission_raw`` returns; the waits below account for that.
"""

from __future__ import annotations

import json
import re
import threading
import time
from dataclasses import dataclass, field

# MAV_STATE (common.xml): a vehicle that is not ready yet says BOOT or CALIBRATING.
MAV_STATE_BOOT, MAV_STATE_CALIBRATING, MAV_STATE_STANDBY = 1, 2, 3
NOT_READY = frozenset({MAV_STATE_BOOT, MAV_STATE_CALIBRATING})
_MESSAGES = ("HEARTBEAT", "MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK",
             "MISSION_COUNT", "MISSION_ITEM_INT", "STATUSTEXT")  # fmt: skip
_ITEMS_SUPPORTED = re.compile(r"(\d+)\s+items", re.IGNORECASE)


@dataclass
class _Transfer:
    requested: int = -1  # highest seq the vehicle asked for
    last_request_t: float = 0.0
    ack: int | None = None  # MISSION_ACK type from the vehicle
    count: int | None = None  # MISSION_COUNT from the vehicle (a download's length)
    received: int = 0  # items the vehicle sent us (highest seq + 1)
    texts: list[str] = field(default_factory=list)


class LinkWatch:
    """Listens to one autopilot (``system_id``, component 1) on a MAVSDK ``System``."""

    def __init__(self, system: object, system_id: int) -> None:
        from mavsdk.plugins.mavlink_direct import MavlinkDirect

        self._sysid = system_id
        self._cond = threading.Condition()
        self._transfers: dict[int, _Transfer] = {}
        self._texts: list[str] = []
        self.status: int | None = None  # latest heartbeat system_status
        self.heartbeats = 0
        self._direct = MavlinkDirect(system)
        for name in _MESSAGES:
            self._direct.subscribe_message(name, self._on_message)

    def close(self) -> None:
        self._direct.destroy()

    def clear(self, kind: int, tries: int = 3, timeout_s: float = 1.0) -> bool:
        """Empty the vehicle's list of ``kind`` the protocol's way, MISSION_COUNT 0, and wait
        for its MISSION_ACK ACCEPTED. MAVSDK's ``mission_raw`` can only clear the mission: an
        empty geofence or rally upload is refused locally and nothing is sent."""
        from mavsdk.plugins.mavlink_direct import MavlinkMessage

        fields = {"target_system": self._sysid, "target_component": 1, "count": 0,
                  "mission_type": kind, "opaque_id": 0}  # fmt: skip
        for _ in range(tries):
            self.begin(kind)
            self._direct.send_message(MavlinkMessage("MISSION_COUNT", 0, 0, self._sysid, 1,
                                                     json.dumps(fields)))  # fmt: skip
            ack = self.wait_ack(kind, timeout_s)
            if ack is not None:
                return ack == 0
        return False

    def _on_message(self, msg, _user_data) -> None:
        """MAVSDK's thread: decode and store, nothing blocking."""
        if msg.system_id != self._sysid:
            return
        try:
            fields = json.loads(msg.fields_json)
        except ValueError:
            return
        name = msg.message_name
        with self._cond:
            if name == "HEARTBEAT":
                if msg.component_id == 1:
                    self.status = int(fields.get("system_status", 0))
                    self.heartbeats += 1
            elif name == "STATUSTEXT":
                self._texts.append(str(fields.get("text", "")))
            else:
                t = self._transfers.setdefault(int(fields.get("mission_type", 0)), _Transfer())
                if name in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
                    t.requested = max(t.requested, int(fields["seq"]))
                    t.last_request_t = time.monotonic()
                elif name == "MISSION_ACK":
                    t.ack = int(fields["type"])
                elif name == "MISSION_COUNT":
                    t.count = int(fields["count"])
                elif name == "MISSION_ITEM_INT":
                    t.received = max(t.received, int(fields["seq"]) + 1)
            self._cond.notify_all()

    def begin(self, kind: int) -> None:
        """Forget what an earlier transfer of this mission type left behind."""
        with self._cond:
            self._transfers[kind] = _Transfer()
            self._texts = []

    def transfer(self, kind: int) -> _Transfer:
        with self._cond:
            t = self._transfers.setdefault(kind, _Transfer())
            return _Transfer(t.requested, t.last_request_t, t.ack, t.count, t.received,
                             list(self._texts))  # fmt: skip

    def wait_ack(self, kind: int, timeout_s: float = 1.0) -> int | None:
        """The MISSION_ACK type the vehicle answered in this transfer (None if none came)."""
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while self._transfers.get(kind, _Transfer()).ack is None:
                left = deadline - time.monotonic()
                if left <= 0:
                    return None
                self._cond.wait(left)
            return self._transfers[kind].ack

    def items_supported(self, wait_s: float = 0.0) -> int | None:
        """The item limit a STATUSTEXT of this transfer stated, if any (ArduPilot sends
        "Only N items are supported" just after its NO_SPACE): waits up to ``wait_s`` for it."""
        deadline = time.monotonic() + wait_s
        with self._cond:
            while True:
                for text in self._texts:
                    m = _ITEMS_SUPPORTED.search(text)
                    if m:
                        return int(m.group(1))
                left = deadline - time.monotonic()
                if left <= 0:
                    return None
                self._cond.wait(left)

    def booting(self, timeout_s: float = 1.5) -> bool:
        """Whether the vehicle's latest heartbeat says it is not ready (BOOT, CALIBRATING);
        waits up to ``timeout_s`` for a first heartbeat if none was heard yet."""
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while self.status is None and time.monotonic() < deadline:
                self._cond.wait(deadline - time.monotonic())
            return self.status in NOT_READY

    def wait_ready(self, timeout_s: float) -> bool:
        """Wait for a heartbeat that no longer says BOOT or CALIBRATING."""
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while self.status is None or self.status in NOT_READY:
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self._cond.wait(left)
            return True

    def wait_quiet(self, kind: int, quiet_s: float = 0.8, timeout_s: float = 4.0) -> None:
        """Wait until the vehicle stops asking for items of ``kind`` (a vehicle side still in
        its transfer answers a new upload BUSY until its own timeout), at most ``timeout_s``."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            last = self.transfer(kind).last_request_t
            idle = time.monotonic() - last
            if idle >= quiet_s:
                return
            time.sleep(min(quiet_s - idle, max(0.0, deadline - time.monotonic())))
