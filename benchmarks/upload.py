"""Upload + verify time on loopback against MAVSDK's mission_raw_server (same process).

    python benchmarks/upload.py

MAVSDK's own measurement (shared/reference/mavsdk-notes.md): ~0.1 s / 0.5 s per leg for 1000 /
5000 items. A verified upload is three legs: download the backup, upload, download to compare.
"""

from __future__ import annotations

import contextlib
import math
import socket
import statistics
import time

import mavsdk
from mavsdk import ComponentType, Configuration, Mavsdk
from mavsdk.plugins.mission_raw_server import MissionRawServer

from mavplan.mission.items import Mission, MissionItem
from mavplan.vehicle.upload import upload_verified


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def vehicle(port: int):
    with Mavsdk(Configuration.create_with_component_type(ComponentType.AUTOPILOT)) as m:
        m.add_any_connection(f"udpout://127.0.0.1:{port}")
        server = MissionRawServer(m.server_component())
        server.subscribe_incoming_mission(lambda *_a: None)
        yield


def mission_of(n: int) -> Mission:
    items = [MissionItem(16, 3, (0.0, 0.0, 0.0, math.nan), 60.17 + k * 1e-5, 24.94, 60.0)
             for k in range(n - 1)] + [MissionItem(20, 2)]  # fmt: skip
    return Mission(items=tuple(items), home=(60.17, 24.94, 0.0))


def main() -> None:
    mavsdk.log_subscribe(lambda *_a: True)
    print("items  runs  median s  max s   (backup download + upload + verify download)")
    for n in (1000, 5000):
        times = []
        for _ in range(3):
            port = free_port()
            with vehicle(port):
                t0 = time.perf_counter()
                upload_verified(f"udpin://127.0.0.1:{port}", mission_of(n), with_fence=False,
                                with_rally=False)  # fmt: skip
                times.append(time.perf_counter() - t0)
        print(f"{n:5d}  {len(times):4d}  {statistics.median(times):8.2f}  {max(times):5.2f}")


if __name__ == "__main__":
    main()
