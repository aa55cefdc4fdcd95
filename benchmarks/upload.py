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


def seen_by(calls: list):
    """A progress callback that only records its calls."""
    return lambda stage, done, total: calls.append((stage, done, total))


def main() -> None:
    mavsdk.log_subscribe(lambda *_a: True)
    print("items  progress  runs  median s  max s  progress calls   "
          "(backup download + upload + verify download)")  # fmt: skip
    for n in (1000, 5000):
        for with_progress in (False, True):
            times, calls = [], []
            for _ in range(3):
                seen: list[tuple[str, int, int]] = []
                port = free_port()
                with vehicle(port):
                    t0 = time.perf_counter()
                    upload_verified(f"udpin://127.0.0.1:{port}", mission_of(n), with_fence=False,
                                    with_rally=False,
                                    progress=seen_by(seen) if with_progress else None)  # fmt: skip
                    times.append(time.perf_counter() - t0)
                calls.append(len(seen))
            print(f"{n:5d}  {'yes' if with_progress else 'no':>8}  {len(times):4d}  "
                  f"{statistics.median(times):8.2f}  {max(times):5.2f}  "
                  f"{statistics.median(calls):14.0f}")  # fmt: skip


if __name__ == "__main__":
    main()
