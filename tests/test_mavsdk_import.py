"""Our .plan through MAVSDK, a second real consumer: its importer, then a real mission upload.

MAVSDK's ground-station side imports the text we write (``import_qgroundcontrol_mission_from_
string``: its own .plan rules, stricter than QGC's on versions) and uploads it with the MAVLink
mission protocol to MAVSDK's vehicle-side MissionRawServer (see ``mavsdk_harness``). The vehicle
must end up with exactly the items in our file.
"""

from __future__ import annotations

import json
import math

from examples import SAMPLES
from mavsdk_harness import (
    FENCE,
    RALLY,
    assert_received_equals_file,
    same_f32,
    vehicle_link,
    wire_xy,
)

from mavplan.formats.qgc_plan import dumps_plan, read_plan
from mavplan.mission.items import FenceCircle, FencePolygon, Mission, MissionItem

NAN = math.nan


def hand_built_mission() -> Mission:
    """Takeoff, survey legs with camera trigger start/stop, a speed change, RTL; home, fence."""
    return Mission(
        items=(
            MissionItem(22, 3, (0.0, 0.0, 0.0, NAN), 47.397742, 8.545594, 30.0),
            MissionItem(178, 2, (1.0, 6.0, -1.0, 0.0)),
            MissionItem(16, 3, (0.0, 0.0, 0.0, NAN), 47.39720301, 8.54657605, 50.0),
            MissionItem(206, 2, (14.4787, 0.0, 1.0, 0.0)),
            MissionItem(16, 3, (0.0, 0.0, 0.0, NAN), 47.39819116, 8.54657605, 50.0),
            MissionItem(16, 3, (0.0, 0.0, 0.0, NAN), 47.39819116, 8.54692109, 50.0),
            MissionItem(16, 3, (0.0, 0.0, 0.0, NAN), 47.39729284, -8.54692109, 52.5),
            MissionItem(206, 2, (0.0, 0.0, 0.0, 0.0)),
            MissionItem(20, 2),
        ),
        home=(47.397742, 8.545594, 488.0),
        firmware="px4",
        fence_polygons=(
            FencePolygon(((47.3995, 8.5440), (47.3995, 8.5480), (47.3965, 8.5480)), True),
        ),
        fence_circles=(FenceCircle((47.3978, 8.5457), 25.0, False),),
        rally_points=((47.3981, 8.5452, 20.0),),
    )


def test_vehicle_receives_exactly_our_plan() -> None:
    mission = hand_built_mission()
    text = dumps_plan(mission)
    plan = json.loads(text)
    with vehicle_link() as link:
        imported = link.import_plan(text)
        received = link.upload(imported.mission_items)
        fence = link.upload(imported.geofence_items, FENCE)
        rally = link.upload(imported.rally_items, RALLY)

    assert_received_equals_file(received, plan["mission"]["items"])
    # And back in mavplan terms: the vehicle holds the Mission we started from.
    for got, item in zip(received, mission.items):
        back = MissionItem(
            got.command, got.frame, (got.param1, got.param2, got.param3, got.param4),
            got.x / 1e7, got.y / 1e7, got.z, bool(got.autocontinue),
        )  # fmt: skip
        assert back.same_as(item), f"{back} != {item}"

    # Fence: one 5001 per vertex (param1 = vertex count), the exclusion circle as 5004.
    assert [(i.command, i.frame, i.param1) for i in fence] == [(5001, 0, 3.0)] * 3 + [
        (5004, 0, 25.0)
    ]
    vertices = mission.fence_polygons[0].vertices + (mission.fence_circles[0].center,)
    assert [(i.x, i.y) for i in fence] == [(wire_xy(a, 0), wire_xy(b, 0)) for a, b in vertices]
    assert [(i.command, i.frame, i.x, i.y, i.z) for i in rally] == [
        (5100, 3, 473981000, 85452000, 20.0)
    ]


def test_our_rewrite_of_a_qgc_survey_imports_like_the_original() -> None:
    """Flattening a survey ourselves gives MAVSDK the same items as QGC's complex item did."""
    original_path = SAMPLES / "mavsdk/qgroundcontrol_sample_with_survey.plan"
    ours = dumps_plan(read_plan(original_path))
    with vehicle_link() as link:
        original = link.import_plan(original_path.read_text()).mission_items
        rewritten = link.import_plan(ours).mission_items
        received = link.upload(rewritten)

    assert len(original) == len(rewritten) == 13
    for a, b in zip(original, rewritten):
        assert (a.seq, a.command, a.frame, a.autocontinue) == (
            b.seq,
            b.command,
            b.frame,
            b.autocontinue,
        )
        for k in range(1, 5):
            assert same_f32(getattr(b, f"param{k}"), getattr(a, f"param{k}"))
        assert same_f32(b.z, a.z)
        # we round to 8 decimals (~1 mm): at most one 1e-7° unit of difference
        assert abs(a.x - b.x) <= 1 and abs(a.y - b.y) <= 1
    assert_received_equals_file(received, json.loads(ours)["mission"]["items"])
