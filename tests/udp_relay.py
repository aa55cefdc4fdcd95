"""A UDP relay on loopback between a ground station and a vehicle, that can cut the link or make
the vehicle refuse.

The vehicle sends to the relay's port; the relay forwards to the ground station's port and
sends the ground station's answers back to wherever the vehicle last sent from. ``drop`` set
means every datagram is discarded, both ways: a link cut. Bounded: the thread stops with the
context manager.

Vehicle faults (set before the upload starts; MAVLink 2 decoded and re-encoded with pymavlink,
so the ground station sees real protocol messages from the vehicle's system and component):

- ``refuse_item = (seq, ack_type, mission_type)``: the vehicle asks for item ``seq`` as usual,
  and when the ground station sends it, the vehicle answers MISSION_ACK ``ack_type`` instead of
  storing it — what PX4 and ArduPilot do with an item they cannot take. The item never reaches
  the MAVSDK server, which times out its transfer as a vehicle would.
- ``max_items = n``: a MISSION_COUNT above ``n`` is answered MISSION_ACK NO_SPACE plus the
  STATUSTEXT ArduPilot sends then ("Only n items are supported", GCS_MAVLink
  MissionItemProtocol::handle_mission_count).
- ``boot_for_s = t``: for ``t`` seconds from the first heartbeat the vehicle's heartbeats say
  MAV_STATE_BOOT and every MISSION_COUNT is answered NO_SPACE (ArduPilot before it is ready).
- ``alter_item = (seq, mission_type, field, value)``: item ``seq`` reaches the vehicle with
  MISSION_ITEM_INT ``field`` (param1..4, x, y, z, frame, autocontinue, command) set to ``value``:
  a vehicle that stores something else than it was sent.
"""

from __future__ import annotations

import contextlib
import selectors
import socket
import threading
import time
from collections.abc import Iterator

from pymavlink.dialects.v20 import common as mavlink2

MAV_STATE_BOOT = mavlink2.MAV_STATE_BOOT


class Relay:
    def __init__(self, gcs_port: int) -> None:
        self.vehicle_side = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.vehicle_side.bind(("127.0.0.1", 0))
        self.port = self.vehicle_side.getsockname()[1]
        self.gcs_side = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.gcs_side.bind(("127.0.0.1", 0))
        self.gcs = ("127.0.0.1", gcs_port)
        self.vehicle: tuple[str, int] | None = None
        self.drop = threading.Event()
        self.stop = threading.Event()
        self.dropped = 0
        # vehicle faults
        self.refuse_item: tuple[int, int, int] | None = None
        self.max_items: int | None = None
        self.boot_for_s = 0.0
        self.alter_item: tuple[int, int, str, float] | None = None
        self.altered = 0  # items the relay changed on their way to the vehicle
        self.refused = 0  # MISSION_ACK errors the relay answered for the vehicle
        self.counts_seen: list[int] = []  # MISSION_COUNTs the ground station sent
        self.booting_heartbeats = 0
        self._boot_start: float | None = None
        self._vehicle_ids = (1, 1)
        self._from_vehicle = mavlink2.MAVLink(None)
        self._from_vehicle.robust_parsing = True
        self._from_gcs = mavlink2.MAVLink(None)
        self._from_gcs.robust_parsing = True
        self._seq = 0

    def _faulty(self) -> bool:
        return (self.refuse_item is not None or self.max_items is not None
                or self.boot_for_s > 0 or self.alter_item is not None)  # fmt: skip

    def _booting(self) -> bool:
        start = self._boot_start
        return start is not None and time.monotonic() - start < self.boot_for_s

    def _pack(self, msg, src: tuple[int, int], seq: int | None = None) -> bytes:
        packer = mavlink2.MAVLink(None, srcSystem=src[0], srcComponent=src[1])
        packer.seq = self._seq if seq is None else seq
        self._seq = (self._seq + 1) % 256
        return msg.pack(packer)

    def _ack(self, to, ack_type: int, mission_type: int) -> bytes:
        ack = mavlink2.MAVLink_mission_ack_message(
            to.get_srcSystem(), to.get_srcComponent(), ack_type, mission_type
        )
        self.refused += 1
        return self._pack(ack, self._vehicle_ids)

    def from_vehicle(self, data: bytes) -> bytes:
        """What the ground station gets for a datagram from the vehicle."""
        if not self._faulty():
            return data
        out = []
        for msg in self._from_vehicle.parse_buffer(data) or []:
            if msg.get_type() == "HEARTBEAT" and msg.get_srcComponent() == 1:
                self._vehicle_ids = (msg.get_srcSystem(), msg.get_srcComponent())
                if self._boot_start is None:
                    self._boot_start = time.monotonic()
                if self._booting():
                    self.booting_heartbeats += 1
                    msg.system_status = MAV_STATE_BOOT
                    out.append(self._pack(msg, self._vehicle_ids, msg.get_seq()))
                    continue
            out.append(msg.get_msgbuf())
        return b"".join(out)

    def from_gcs(self, data: bytes) -> tuple[bytes, bytes]:
        """(what the vehicle gets, what the relay answers the ground station in its name)."""
        if not self._faulty():
            return data, b""
        to_vehicle, answers = [], []
        for msg in self._from_gcs.parse_buffer(data) or []:
            kind = msg.get_type()
            if kind == "MISSION_COUNT":
                self.counts_seen.append(msg.count)
                if self._booting() or (self.max_items is not None and msg.count > self.max_items):
                    answers.append(self._ack(msg, mavlink2.MAV_MISSION_NO_SPACE, msg.mission_type))
                    if not self._booting():
                        text = f"Only {self.max_items} items are supported".encode()
                        status = mavlink2.MAVLink_statustext_message(
                            mavlink2.MAV_SEVERITY_WARNING, text, 0, 0
                        )
                        answers.append(self._pack(status, self._vehicle_ids))
                    continue
            if kind == "MISSION_ITEM_INT" and self.refuse_item is not None:
                seq, ack_type, mission_type = self.refuse_item
                if msg.seq == seq and msg.mission_type == mission_type:
                    answers.append(self._ack(msg, ack_type, mission_type))
                    continue
            if kind == "MISSION_ITEM_INT" and self.alter_item is not None:
                seq, mission_type, field, value = self.alter_item
                if msg.seq == seq and msg.mission_type == mission_type:
                    setattr(msg, field, value)
                    self.altered += 1
                    src = (msg.get_srcSystem(), msg.get_srcComponent())
                    to_vehicle.append(self._pack(msg, src, msg.get_seq()))
                    continue
            to_vehicle.append(msg.get_msgbuf())
        return b"".join(to_vehicle), b"".join(answers)

    def run(self) -> None:
        sel = selectors.DefaultSelector()
        sel.register(self.vehicle_side, selectors.EVENT_READ)
        sel.register(self.gcs_side, selectors.EVENT_READ)
        while not self.stop.is_set():
            for key, _ in sel.select(timeout=0.05):
                data, addr = key.fileobj.recvfrom(65535)
                if self.drop.is_set():
                    self.dropped += 1
                    continue
                if key.fileobj is self.vehicle_side:
                    self.vehicle = addr
                    out = self.from_vehicle(data)
                    if out:
                        self.gcs_side.sendto(out, self.gcs)
                elif self.vehicle is not None:
                    out, answer = self.from_gcs(data)
                    if out:
                        self.vehicle_side.sendto(out, self.vehicle)
                    if answer:
                        self.gcs_side.sendto(answer, self.gcs)
        sel.close()


@contextlib.contextmanager
def relay(gcs_port: int) -> Iterator[Relay]:
    r = Relay(gcs_port)
    thread = threading.Thread(target=r.run, daemon=True)
    thread.start()
    try:
        yield r
    finally:
        r.stop.set()
        thread.join(timeout=2)
        r.vehicle_side.close()
        r.gcs_side.close()
