"""A UDP relay on loopback between a ground station and a vehicle, that can drop everything.

The vehicle sends to the relay's port; the relay forwards to the ground station's port and
sends the ground station's answers back to wherever the vehicle last sent from. ``drop`` set
means every datagram is discarded, both ways: a link cut. Bounded: the thread stops with the
context manager.
"""

from __future__ import annotations

import contextlib
import selectors
import socket
import threading
from collections.abc import Iterator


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
                    self.gcs_side.sendto(data, self.gcs)
                elif self.vehicle is not None:
                    self.vehicle_side.sendto(data, self.vehicle)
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
