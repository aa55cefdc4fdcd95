"""Upload to a real MAVLink vehicle side (MAVSDK's mission_raw_server), verified, and the faults."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from mavsdk_harness import free_udp_port, mission_server

from mavplan.cli import main
from mavplan.formats import read_mission
from mavplan.vehicle.upload import VehicleError, from_wire, upload_verified

ROOT = Path(__file__).resolve().parents[1]
HELSINKI = [
    str(ROOT / "missions/helsinki_centre/aoi.geojson"),
    "--obstacles",
    str(ROOT / "missions/helsinki_centre/buildings.geojson"),
    "--footprint", "40", "30", "--altitude", "60", "--home", "60.1655,24.9385",
]  # fmt: skip


def test_planned_city_mission_uploads_and_verifies(tmp_path: Path) -> None:
    plan = tmp_path / "h.plan"
    assert main(["plan", *HELSINKI, "-o", str(plan), "--quiet"]) == 0
    mission = read_mission(plan)
    port = free_udp_port()
    with mission_server(port) as received:
        report = upload_verified(f"udpin://127.0.0.1:{port}", mission, timeout_s=10)
        deadline = time.monotonic() + 5
        while len(received) < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
    assert report.counts[0] == len(mission.items) > 50
    assert report.counts[1] == sum(len(p.vertices) for p in mission.fence_polygons)
    got = from_wire(received[0])
    assert all(a.same_as(b) for a, b in zip(mission.items, got)) and len(got) == len(mission.items)


def test_no_vehicle_gives_the_timeout_error_promptly() -> None:
    port = free_udp_port()
    from mavplan.mission.items import Mission

    start = time.monotonic()
    with pytest.raises(
        VehicleError, match=r"no autopilot heard on udpin://127.0.0.1:\d+ within 2 s"
    ):
        upload_verified(f"udpin://127.0.0.1:{port}", Mission(items=(), home=(0, 0, 0)), timeout_s=2)
    assert time.monotonic() - start <= 3.0


def test_cli_upload_and_its_timeout_error(tmp_path: Path, capsys) -> None:
    plan = tmp_path / "u.plan"
    concave = str(ROOT / "missions/concave/aoi.geojson")
    assert main(["plan", concave, "--footprint", "40", "30", "--altitude", "60", "-o", str(plan),
                 "--quiet"]) == 0  # fmt: skip
    port = free_udp_port()
    with mission_server(port):
        assert main(["upload", str(plan), "--connect", f"udpin://127.0.0.1:{port}"]) == 0
    assert "uploaded and verified" in capsys.readouterr().out
    port = free_udp_port()
    code = main(["upload", str(plan), "--connect", f"udpin://127.0.0.1:{port}", "--timeout", "1"])
    err = capsys.readouterr().err
    assert (
        code == 2
        and err.startswith("mavplan: error: no autopilot heard on")
        and err.count("\n") == 1
    )


def test_link_cut_during_upload_restores_the_previous_mission(tmp_path: Path) -> None:
    """The relay drops everything while the upload and its retries run, then the link comes back:
    the vehicle must end up with its old mission, verified, and the error must say so."""
    from udp_relay import relay

    from mavplan.mission.items import Mission, MissionItem

    old = Mission(items=(MissionItem(16, 3, (0, 0, 0, 0), 60.17, 24.94, 50.0),
                         MissionItem(20, 2)), home=(60.17, 24.94, 0.0))  # fmt: skip
    plan = tmp_path / "u.plan"
    concave = str(ROOT / "missions/concave/aoi.geojson")
    assert main(["plan", concave, "--footprint", "40", "30", "--altitude", "60", "-o", str(plan),
                 "--quiet"]) == 0  # fmt: skip
    new = read_mission(plan)
    gcs_port = free_udp_port()
    with relay(gcs_port) as link, mission_server(link.port) as received:
        url = f"udpin://127.0.0.1:{gcs_port}"
        upload_verified(url, old, timeout_s=10, with_fence=False, with_rally=False)

        def cut(message: str) -> None:
            if message.startswith("uploading mission"):
                link.drop.set()
            if "restoring" in message:
                link.drop.clear()

        start = time.monotonic()
        with pytest.raises(VehicleError) as err:
            upload_verified(url, new, timeout_s=10, with_fence=False, with_rally=False, log=cut)
        elapsed = time.monotonic() - start
    assert "upload failed after 3 tries (TIMEOUT)" in str(err.value)
    assert "it holds its previous mission, fence and rally points (verified)" in str(err.value)
    assert link.dropped > 0
    assert [(i.command, round(i.lat, 5)) for i in from_wire(received[0])] == [(16, 60.17), (20, 0)]
    assert elapsed < 30


def test_download_reproduces_the_uploaded_plan(tmp_path: Path) -> None:
    plan, back = tmp_path / "h.plan", tmp_path / "back.plan"
    assert main(["plan", *HELSINKI, "-o", str(plan), "--quiet"]) == 0
    port = free_udp_port()
    with mission_server(port):
        url = f"udpin://127.0.0.1:{port}"
        assert main(["upload", str(plan), "--connect", url]) == 0
        assert main(["download", "--connect", url, "-o", str(back)]) == 0
    sent, got = read_mission(plan), read_mission(back)
    assert len(sent.items) == len(got.items)
    assert all(a.same_as(b) for a, b in zip(sent.items, got.items))
    assert [(p.inclusion, len(p.vertices)) for p in got.fence_polygons] == [
        (p.inclusion, len(p.vertices)) for p in sent.fence_polygons
    ]


def test_plan_with_upload_writes_the_file_and_uploads_it(tmp_path: Path) -> None:
    plan = tmp_path / "p.plan"
    port = free_udp_port()
    with mission_server(port) as received:
        args = [
            "plan",
            str(ROOT / "missions/concave/aoi.geojson"),
            "--footprint",
            "40",
            "30",
            "--altitude",
            "60",
            "-o",
            str(plan),
            "--upload",
            f"udpin://127.0.0.1:{port}",
        ]
        assert main(args) == 0  # fmt: skip
    assert [i.command for i in from_wire(received[0])] == [
        i.command for i in read_mission(plan).items
    ]


def test_a_mission_too_long_for_mavlink_is_refused_before_connecting() -> None:
    from mavplan.mission.items import Mission, MissionItem

    huge = Mission(items=(MissionItem(16, 3, (0, 0, 0, 0), 60.1, 24.9, 50.0),) * 65535,
                   home=(60.1, 24.9, 0.0))  # fmt: skip
    start = time.monotonic()
    with pytest.raises(
        VehicleError, match="the mission has 65536 items, more than MAVLink's 65535"
    ):
        upload_verified("udpin://127.0.0.1:9", huge, timeout_s=5)
    assert time.monotonic() - start < 1.0


def test_refusals_name_the_item_a_px4_cannot_take() -> None:
    from mavplan.mission.items import MissionItem
    from mavplan.vehicle.upload import refusal_reason

    items = [MissionItem(16, 3, (0, 0, 0, 0), 60.1, 24.9, 50.0), MissionItem(178, 3, (1, 5, -1, 0))]
    msg = refusal_reason("UNSUPPORTED", items, "px4", "mission")
    assert "item 1 (command 178) is in frame 3" in msg
    assert "no room for 2 mission items" in refusal_reason("TOO_MANY_MISSION_ITEMS", items, "px4",
                                                           "mission")  # fmt: skip
