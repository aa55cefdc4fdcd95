"""Upload to a real MAVLink vehicle side (MAVSDK's mission_raw_server), verified, and the faults."""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

import pytest
from mavsdk_harness import free_udp_port, mission_server

from mavplan.cli import main
from mavplan.formats import read_mission
from mavplan.vehicle.upload import RETRY_DELAY_S, VehicleError, from_wire, upload_verified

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


# Vehicle faults through the relay: a vehicle that refuses an item, one that is still booting,
# one with room for fewer items than the mission has. The vehicle side is MAVSDK's server; the
# relay answers for it with real MAVLink (tests/udp_relay.py).

MAV_MISSION_UNSUPPORTED_FRAME = 2
MAV_MISSION_INVALID_PARAM1 = 6
OLD_ITEMS = ((16, 60.17), (20, 0.0))


def _old_mission():
    from mavplan.mission.items import Mission, MissionItem

    return Mission(items=(MissionItem(16, 3, (0, 0, 0, 0), 60.17, 24.94, 50.0),
                          MissionItem(20, 2)), home=(60.17, 24.94, 0.0))  # fmt: skip


def _concave(tmp_path: Path):
    plan = tmp_path / "c.plan"
    concave = str(ROOT / "missions/concave/aoi.geojson")
    assert main(["plan", concave, "--footprint", "40", "30", "--altitude", "60", "-o", str(plan),
                 "--quiet"]) == 0  # fmt: skip
    return read_mission(plan)


def _vehicle_holds(url: str):
    """What the vehicle holds, downloaded by a fresh ground station."""
    from mavplan.vehicle.upload import download_lists

    onboard = download_lists(url, timeout_s=5)
    return [(i.command, round(i.lat, 5)) for i in onboard.items], onboard


@pytest.mark.parametrize(
    ("mission_type", "ack", "words"),
    [
        (0, MAV_MISSION_UNSUPPORTED_FRAME,
         "coordinate frame not supported (MAV_MISSION_UNSUPPORTED_FRAME)"),
        (1, MAV_MISSION_INVALID_PARAM1, "param1 is invalid (MAV_MISSION_INVALID_PARAM1)"),
    ],
)  # fmt: skip
def test_a_refused_item_is_named_and_the_vehicle_keeps_its_old_lists(
    tmp_path: Path, mission_type: int, ack: int, words: str
) -> None:
    """The vehicle asks for item N, gets it and answers MISSION_ACK with an error (as PX4 and
    ArduPilot do): the error names seq N and its command as MAVLink spells it, says why and
    what to do, and the vehicle ends up with its previous lists (checked by downloading)."""
    from udp_relay import relay

    from mavplan.mission.dialect import vehicle_items
    from mavplan.vehicle.upload import fence_items

    new = _concave(tmp_path)
    sent = vehicle_items(new, "px4") if mission_type == 0 else fence_items(new)
    # the first camera trigger of the mission, the fourth fence vertex
    seq = next(k for k, i in enumerate(sent) if i.command == 206) if mission_type == 0 else 3
    name = {206: "DO_SET_CAM_TRIGG_DIST", 5001: "NAV_FENCE_POLYGON_VERTEX_INCLUSION"}
    expected_item = f"item {seq} ({name[sent[seq].command]})"
    gcs_port = free_udp_port()
    with relay(gcs_port) as link, mission_server(link.port):
        url = f"udpin://127.0.0.1:{gcs_port}"
        upload_verified(url, _old_mission(), timeout_s=10)
        link.refuse_item = (seq, ack, mission_type)
        with pytest.raises(VehicleError) as err:
            upload_verified(url, new, timeout_s=10)
        link.refuse_item = None
        held, onboard = _vehicle_holds(url)
    msg = str(err.value)
    list_name = "mission" if mission_type == 0 else "geofence"
    assert f"the vehicle refused {list_name} {expected_item}: {words}" in msg
    assert "--firmware" in msg or "param1 = " in msg  # the fix
    assert msg.endswith("it holds its previous mission, fence and rally points (verified)")
    assert link.refused == 1  # refused once: a refusal is not retried
    assert held == [(c, lat) for c, lat in OLD_ITEMS]
    assert onboard.fence_polygons == ()


def test_a_booting_vehicle_is_waited_for_then_the_upload_verifies(tmp_path: Path) -> None:
    """ArduPilot answers NO_SPACE until it has booted: with heartbeats saying BOOT, mavplan
    waits for the vehicle to be ready and uploads again instead of failing."""
    from udp_relay import relay

    new = _concave(tmp_path)
    gcs_port = free_udp_port()
    messages: list[str] = []
    with relay(gcs_port) as link, mission_server(link.port) as received:
        link.boot_for_s = 4.0
        report = upload_verified(f"udpin://127.0.0.1:{gcs_port}", new, timeout_s=10,
                                 log=messages.append)  # fmt: skip
        deadline = time.monotonic() + 5
        while len(received) < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
    assert link.refused >= 1 and link.booting_heartbeats >= 1  # it really was booting
    assert any("still booting" in m for m in messages)
    assert report.tries[0] == 2
    got = from_wire(received[0])
    assert len(got) == len(new.items) and all(a.same_as(b) for a, b in zip(new.items, got))


def test_a_vehicle_that_never_finishes_booting_gives_up_within_the_timeout(tmp_path: Path) -> None:
    from udp_relay import relay

    new = _concave(tmp_path)
    gcs_port = free_udp_port()
    with relay(gcs_port) as link, mission_server(link.port):
        url = f"udpin://127.0.0.1:{gcs_port}"
        upload_verified(url, _old_mission(), timeout_s=10, with_fence=False)
        link.boot_for_s = 1000.0
        start = time.monotonic()
        with pytest.raises(VehicleError, match="still booting after 2 s") as err:
            upload_verified(url, new, timeout_s=2, with_fence=False)
        elapsed = time.monotonic() - start
        link.boot_for_s = 0.0
        held, _ = _vehicle_holds(url)
    assert "(verified)" in str(err.value)
    assert elapsed < 2 + 6  # the wait is bounded by the timeout (+ connect, backup, check)
    assert held == [(c, lat) for c, lat in OLD_ITEMS]


def test_too_many_items_for_the_vehicle_says_its_limit_without_retrying(tmp_path: Path) -> None:
    """An ArduPilot with room for 20 items answers NO_SPACE and says "Only 20 items are
    supported": one clear error with the limit and a fix, no retries, old mission kept."""
    from udp_relay import relay

    new = _concave(tmp_path)
    gcs_port = free_udp_port()
    with relay(gcs_port) as link, mission_server(link.port):
        url = f"udpin://127.0.0.1:{gcs_port}"
        upload_verified(url, _old_mission(), timeout_s=10)
        link.max_items = 20
        start = time.monotonic()
        with pytest.raises(VehicleError) as err:
            upload_verified(url, new, timeout_s=10)
        elapsed = time.monotonic() - start
        link.max_items = None
        held, _ = _vehicle_holds(url)
    msg = str(err.value)
    assert msg.startswith(f"the vehicle holds fewer than {len(new.items)} mission items (it holds "
                          "at most 20); re-plan with fewer items: split the area into smaller "
                          "surveys")  # fmt: skip
    assert msg.endswith("(verified)")
    assert [c for c in link.counts_seen if c > 20] == [len(new.items)]  # asked once
    assert elapsed < RETRY_DELAY_S + 3  # no retry loop burning the timeout
    assert held == [(c, lat) for c, lat in OLD_ITEMS]


def test_progress_rises_per_stage_to_the_total(tmp_path: Path) -> None:
    plan = tmp_path / "h.plan"
    assert main(["plan", *HELSINKI, "-o", str(plan), "--quiet"]) == 0
    mission = read_mission(plan)
    calls: list[tuple[str, int, int]] = []
    port = free_udp_port()
    with mission_server(port):
        upload_verified(f"udpin://127.0.0.1:{port}", mission, timeout_s=10,
                        progress=lambda *a: calls.append(a))  # fmt: skip
    stages = list(dict.fromkeys(s for s, _, _ in calls))
    assert stages == ["uploading mission", "verifying mission",
                      "uploading geofence", "verifying geofence"]  # fmt: skip
    for stage in stages:
        done = [d for s, d, _ in calls if s == stage]
        totals = {t for s, _, t in calls if s == stage}
        assert done == sorted(done) and len(totals) == 1
        assert done[-1] == totals.pop() > 0
    assert {t for s, _, t in calls if s == "uploading mission"} == {len(mission.items)}


def test_the_progress_line_is_drawn_on_a_terminal_only() -> None:
    import io

    from mavplan.progress import TextProgress, terminal_progress

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    tty = Terminal()
    bar = TextProgress(tty, min_interval_s=0.0)
    for k in range(0, 301, 50):
        bar("uploading mission", k, 300)
    bar("verifying mission", 300, 300)
    lines = tty.getvalue().split("\n")
    assert lines[0].endswith("300/300 100%") and "uploading mission" in lines[0]
    assert " 50/300  16%" in lines[0] and lines[1].endswith("verifying mission [" + "#" * 24 +
                                                            "] 300/300 100%")  # fmt: skip
    pipe = io.StringIO()
    TextProgress(pipe)("uploading mission", 1, 2)
    assert pipe.getvalue() == "" and terminal_progress(stream=pipe) is None
    assert terminal_progress(quiet=True, stream=Terminal()) is None


def test_cli_upload_and_download_print_nothing_on_stderr_off_a_terminal(
    tmp_path: Path, capsys
) -> None:
    plan, back = tmp_path / "h.plan", tmp_path / "back.plan"
    assert main(["plan", *HELSINKI, "-o", str(plan), "--quiet"]) == 0
    capsys.readouterr()
    port = free_udp_port()
    with mission_server(port):
        url = f"udpin://127.0.0.1:{port}"
        assert main(["upload", str(plan), "--connect", url]) == 0
        out = capsys.readouterr()
        assert out.err == "" and "uploaded and verified" in out.out
        assert main(["upload", str(plan), "--connect", url, "--quiet"]) == 0
        assert main(["download", "--connect", url, "-o", str(back), "--quiet"]) == 0
    assert capsys.readouterr() == ("", "")
    assert len(read_mission(back).items) == len(read_mission(plan).items)


def test_refusal_messages_name_the_value_or_the_room_the_vehicle_had() -> None:
    """What the relay tests do not reach: an invalid parameter is named with its value, and a
    vehicle that says NO_SPACE after taking N items (PX4, ArduPilot storage full) holds N."""
    from mavplan.mission.items import MissionItem
    from mavplan.vehicle.upload import Failure, failure_message

    items = [MissionItem(16, 3, (0, 0, 0, 0), 60.1, 24.9, 50.0),
             MissionItem(206, 2, (25.5, 0, 1, 0))] * 5  # fmt: skip
    invalid = failure_message(Failure("INVALID_ARGUMENT", 6, 3), items, 0, "px4")
    assert invalid.startswith(
        "the vehicle refused mission item 3 (DO_SET_CAM_TRIGG_DIST): param1 is invalid "
        "(MAV_MISSION_INVALID_PARAM1); param1 = 25.5"
    )
    full = failure_message(Failure("TOO_MANY_MISSION_ITEMS", 4, 7), items, 0, "px4")
    assert full.startswith("the vehicle holds fewer than 10 mission items (it ran out of room at "
                           "mission item 7: it holds at most 7); re-plan with fewer items: split "
                           "the area")  # fmt: skip
    silent = failure_message(Failure("TOO_MANY_MISSION_ITEMS", 4), items, 2, "px4")
    assert silent.startswith("the vehicle holds fewer than 10 rally points (NO_SPACE; it did not "
                             "say how many it holds)") and "--no-rally" in silent  # fmt: skip
    # an ArduPilot mission's seq 0 is its home, not one of the plan's items
    home = [MissionItem(16, 0, (0, 0, 0, 0), 60.1, 24.9, 10.0), *items]
    limit = failure_message(Failure("TOO_MANY_MISSION_ITEMS", 4, 5, 650), home, 0, "ardupilot")
    assert limit.startswith("the vehicle holds fewer than 10 mission items (it holds at most 649 "
                            "besides its home)")  # fmt: skip


# What each autopilot keeps of an item (mavplan.vehicle.echo, measured on the SITLs: the same
# rules are checked against the real builds in tests/test_sitl.py). Verification accepts what
# the firmware really stores and names any other difference, field and both values.

NAN = float("nan")


def _wp(params, alt=47.333, frame=3, lat=60.1701234, lon=24.9405678, autocontinue=True):
    from mavplan.mission.items import MissionItem

    return MissionItem(16, frame, tuple(params), lat, lon, alt, autocontinue)


def test_ardupilot_echo_whole_seconds_centimetres_frame_0_and_dropped_params_is_no_difference():
    from mavplan.mission.items import MissionItem
    from mavplan.vehicle.echo import MISSION, Storage, list_difference

    copter, plane = Storage("ardupilot"), Storage("ardupilot", fixed_wing=True)
    home = MissionItem(16, 0, (0, 0, 0, 0), 60.17, 24.94, 10.0)
    speed = MissionItem(178, 2, (1.0, 5.5, -1.0, 0.0))
    sent = [home, _wp((2.5, 5.0, 3.0, NAN)), speed]
    # as ArduCopter sends them back: its own home, hold time in whole seconds, altitude in
    # whole centimetres (float32), the other params 0, commands without a position in frame 0
    held = [MissionItem(16, 0, (0, 0, 0, 0), 60.1699999, 24.9399999, 10.1),
            _wp((2.0, 0.0, 0.0, 0.0), alt=47.32999801635742),
            MissionItem(178, 0, (1.0, 5.5, -1.0, 0.0))]  # fmt: skip
    assert list_difference(sent, held, MISSION, copter, home_first=True) is None
    lower = [held[0], _wp((2.0, 0.0, 0.0, 0.0), alt=47.32), held[2]]
    assert list_difference(sent, lower, MISSION, copter, home_first=True) == (
        "mission item 1 (NAV_WAYPOINT): altitude sent 47.333 (stored as 47.33), vehicle holds 47.32"
    )
    longer = [held[0], _wp((3.0, 0.0, 0.0, 0.0), alt=47.33), held[2]]
    assert list_difference(sent, longer, MISSION, copter, home_first=True) == (
        "mission item 1 (NAV_WAYPOINT): param1 sent 2.5 (stored as 2.0), vehicle holds 3.0"
    )
    # ArduPlane keeps acceptance radius and pass-by distance (whole metres), not the hold time
    plane_held = [held[0], _wp((0.0, 5.0, 3.0, 0.0), alt=47.33), held[2]]
    assert list_difference(sent, plane_held, MISSION, plane, home_first=True) is None
    assert list_difference(sent, held, MISSION, plane, home_first=True) == (
        "mission item 1 (NAV_WAYPOINT): param1 sent 2.5 (stored as 0.0), vehicle holds 2.0"
    )
    # a fresh ArduPilot's mission is only its home: the same as an empty one
    assert list_difference([home], [], MISSION, copter, home_first=True) is None
    assert list_difference([], held, MISSION, copter, home_first=True) == (
        "the vehicle holds 2 mission items besides its home, 0 were sent"
    )


def test_px4_echo_int_frames_wrapped_yaw_and_fence_autocontinue_is_no_difference():
    from mavplan.mission.items import MissionItem
    from mavplan.vehicle.echo import FENCE, MISSION, RALLY, Storage, list_difference

    px4 = Storage("px4")
    trigger = MissionItem(206, 2, (25.3, 0.0, 1.0, 0.0))
    sent = [_wp((1.5, 5.0, 3.0, -90.0)), trigger]
    held = [_wp((1.5, 5.0, 0.0, 270.0), frame=6), trigger]  # param3 not kept, yaw in [0, 360)
    assert list_difference(sent, held, MISSION, px4) is None
    stopped = [held[0], MissionItem(206, 2, (25.3, 0.0, 0.0, 0.0))]
    assert list_difference(sent, stopped, MISSION, px4) == (
        "mission item 1 (DO_SET_CAM_TRIGG_DIST): param3 sent 1.0, vehicle holds 0.0"
    )
    halted = [_wp((1.5, 5.0, 0.0, 270.0), frame=6, autocontinue=False), trigger]
    assert list_difference(sent, halted, MISSION, px4) == (
        "mission item 0 (NAV_WAYPOINT): autocontinue sent 1, vehicle holds 0"
    )
    vertex = MissionItem(5001, 0, (4.0, 0.0, 0.0, 0.0), 60.17, 24.94)
    assert list_difference([vertex], [replace(vertex, frame=5, autocontinue=False)], FENCE,
                           px4) is None  # fmt: skip
    moved = replace(vertex, frame=5, autocontinue=False, lon=24.9400001)
    assert list_difference([vertex], [moved], FENCE, px4) == (
        "geofence item 0 (NAV_FENCE_POLYGON_VERTEX_INCLUSION): longitude sent 24.9400000, "
        "vehicle holds 24.9400001"
    )
    rally = MissionItem(5100, 3, (0.0, 0.0, 0.0, 0.0), 60.17, 24.94, 45.5)
    assert list_difference([rally], [replace(rally, frame=6)], RALLY, px4) is None
    assert list_difference([rally], [replace(rally, alt=45.0)], RALLY, px4) == (
        "rally point 0 (NAV_RALLY_POINT): altitude sent 45.5, vehicle holds 45.0"
    )


def test_a_vehicle_that_keeps_what_it_is_sent_must_echo_all_of_it():
    """MAVSDK's mission_raw_server (no PX4 / ArduPilot heartbeat) stores items as sent: a NaN
    that comes back 0 is a difference there."""
    from mavplan.vehicle.echo import MISSION, Storage, list_difference

    sent = [_wp((0.0, 0.0, 0.0, NAN)), _wp((0.0, 0.0, 0.0, NAN), lat=60.18)]
    assert list_difference(sent, sent, MISSION, Storage(None)) is None
    zeroed = [sent[0], _wp((0.0, 0.0, 0.0, 0.0), lat=60.18)]
    assert list_difference(sent, zeroed, MISSION, Storage(None)) == (
        "mission item 1 (NAV_WAYPOINT): param4 sent NaN, vehicle holds 0.0"
    )
    assert list_difference(sent, sent[:1], MISSION, Storage(None)) == (
        "the vehicle holds 1 mission items, 2 were sent"
    )


def test_a_vehicle_holding_another_value_than_sent_fails_the_upload_naming_the_field(
    tmp_path: Path,
) -> None:
    """The relay changes one trigger distance on its way to the vehicle, which stores it: the
    upload fails at once (a vehicle that stores a field differently does so again), names the
    item, the field and both values, and the vehicle gets its previous mission back."""
    from udp_relay import relay

    from mavplan.vehicle.echo import show

    new = _concave(tmp_path)
    seq = next(k for k, i in enumerate(new.items) if i.command == 206 and i.params[0] > 0)
    gcs_port = free_udp_port()
    with relay(gcs_port) as link, mission_server(link.port):
        url = f"udpin://127.0.0.1:{gcs_port}"
        upload_verified(url, _old_mission(), timeout_s=10)
        link.alter_item = (seq, 0, "param1", 99.0)
        with pytest.raises(VehicleError) as err:
            upload_verified(url, new, timeout_s=10)
        link.alter_item = None
        held, _ = _vehicle_holds(url)
    assert str(err.value) == (
        f"the vehicle does not hold the mission that was sent: mission item {seq} "
        f"(DO_SET_CAM_TRIGG_DIST): param1 sent {show(new.items[seq].params[0])}, vehicle holds "
        "99.0; it holds its previous mission, fence and rally points (verified)"
    )
    assert link.altered == 1  # not retried
    assert held == [(c, lat) for c, lat in OLD_ITEMS]
