"""End to end on ArduCopter SITL: plan, upload, download, fly, count photos.

Runs only when ``MAVPLAN_SITL_ARDUCOPTER=/path/to/arducopter`` is set (optional
``MAVPLAN_SITL_DEFAULTS=a.parm,b.parm``); skipped, with the reason shown by ``pytest -ra``,
otherwise. Facts used (issue 4): SITL serves MAVLink on tcp 127.0.0.1:5760 (and 5762 for a second
client), does not finish booting until a client connects, and reports photos as CAMERA_FEEDBACK
only with ``CAM1_TYPE 1`` in a defaults file read at boot.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from mavplan.cli import main
from mavplan.formats import read_mission
from mavplan.vehicle.upload import download_lists

SITL = os.environ.get("MAVPLAN_SITL_ARDUCOPTER")
HOME = (60.1700, 24.9400, 10.0)

pytestmark = pytest.mark.skipif(
    not SITL, reason="set MAVPLAN_SITL_ARDUCOPTER=/path/to/arducopter to run the SITL flight test"
)


def _square_aoi(path: Path) -> None:
    lat, lon, _ = HOME
    d_lat, d_lon = 0.0012, 0.0024  # ~130 m x 130 m, north-east of home
    ring = [[lon + 0.0003, lat + 0.0003], [lon + d_lon, lat + 0.0003], [lon + d_lon, lat + d_lat],
            [lon + 0.0003, lat + d_lat], [lon + 0.0003, lat + 0.0003]]  # fmt: skip
    path.write_text(json.dumps({"type": "Polygon", "coordinates": [ring]}))


def test_arducopter_flies_the_planned_survey(tmp_path: Path) -> None:
    os.environ.setdefault("MAVLINK20", "1")
    from pymavlink import mavutil

    defaults = tmp_path / "camera.parm"
    defaults.write_text("CAM1_TYPE 1\n")
    extra = [p for p in os.environ.get("MAVPLAN_SITL_DEFAULTS", "").split(",") if p]
    home = ",".join(str(v) for v in HOME) + ",0"
    sitl = subprocess.Popen(
        [SITL, "--model", "+", "--speedup", "10", "--defaults", ",".join([*extra, str(defaults)]),
         "--home", home, "-I0"],
        cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    try:
        aoi, plan = tmp_path / "aoi.geojson", tmp_path / "survey.plan"
        _square_aoi(aoi)
        assert main(["plan", str(aoi), "--footprint", "40", "30", "--altitude", "30",
                     "--front-overlap", "50", "--firmware", "ardupilot",
                     "--home", f"{HOME[0]},{HOME[1]}", "--home-alt", str(HOME[2]),
                     "-o", str(plan), "--quiet"]) == 0  # fmt: skip
        url = "tcpout://127.0.0.1:5760"
        assert main(["upload", str(plan), "--connect", url, "--timeout", "60"]) == 0
        sent, onboard = read_mission(plan), download_lists(url, 30)
        assert len(onboard.items) == len(sent.items)
        assert all(a.same_as(b) for a, b in zip(sent.items, onboard.items))

        link = mavutil.mavlink_connection("tcp:127.0.0.1:5762")
        link.wait_heartbeat(timeout=60)
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not link.motors_armed():  # GPS/EKF must settle
            link.set_mode("GUIDED")
            link.arducopter_arm()
            for _ in range(5):  # motors_armed() reads the latest HEARTBEAT
                link.recv_match(type="HEARTBEAT", blocking=True, timeout=1)
        assert link.motors_armed(), "SITL did not arm within 120 s"
        start = mavutil.mavlink.MAV_CMD_MISSION_START
        link.mav.command_long_send(link.target_system, link.target_component, start, 0,
                                   0, 0, 0, 0, 0, 0, 0)  # fmt: skip
        last_seq = len(sent.items)  # ArduPilot: home is seq 0, our items are 1..N
        last_waypoint = max(k for k, it in enumerate(sent.items, start=1) if it.command == 16)
        photos, reached = 0, -1
        deadline = time.monotonic() + 900
        while time.monotonic() < deadline and reached < last_waypoint:
            msg = link.recv_match(type=["CAMERA_FEEDBACK", "MISSION_ITEM_REACHED"], blocking=True,
                                  timeout=5)  # fmt: skip
            if msg is None:
                continue
            if msg.get_type() == "CAMERA_FEEDBACK":
                photos += 1
            else:
                reached = max(reached, msg.seq)
        assert reached >= last_waypoint, f"reached item {reached} of {last_seq}"
        predicted = json.loads(subprocess.run(
            [str(Path(sys.executable).with_name("mavplan")), "info", str(plan), "--json"],
            capture_output=True, text=True, check=True).stdout)["photos"]  # fmt: skip
        assert abs(photos - predicted) <= 0.1 * predicted, (photos, predicted)
    finally:
        sitl.terminate()
        try:
            sitl.wait(timeout=10)
        except subprocess.TimeoutExpired:
            sitl.kill()
