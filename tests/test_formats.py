"""Mission file formats: QGC .plan and QGC WPL 110, against real sample files and real readers."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import pytest
from examples import SAMPLES
from qgc_rules import assert_qgc_plan

from mavplan.errors import InputError
from mavplan.formats import read_mission, write_mission
from mavplan.formats.atomic import write_text_atomic
from mavplan.formats.qgc_plan import (
    dumps_plan,
    loads_plan,
    read_plan,
    read_plan_polygons,
    write_plan,
)
from mavplan.formats.waypoints import dumps_waypoints, loads_waypoints, read_waypoints
from mavplan.mission.items import FenceCircle, FencePolygon, Mission, MissionItem

NAN = math.nan

# Valid sample plans: file → (number of flattened items, firmware).
VALID_PLANS = {
    "qgc/SectionTest.plan": (5, "px4"),  # legacy V2 items: params[4] + coordinate
    "qgc/TerrainTest-ArduCopter.plan": (11, "ardupilot"),
    "qgc/ce_geofence_home_base.plan": (0, "px4"),  # fence only
    "qgc/simple_square.plan": (5, "px4"),
    "mavsdk/qgroundcontrol_sample.plan": (6, "px4"),
    "mavsdk/qgroundcontrol_sample_with_digicam_control.plan": (1, "ardupilot"),
    "mavsdk/qgroundcontrol_sample_with_survey.plan": (13, "px4"),  # 530 + 12 survey items
    # mission.version 7: QGC never checks it and loads the file; MAVSDK rejects it. We follow
    # QGC, the program the user made the file with.
    "mavsdk/qgroundcontrol_sample_wrong_mission_version.plan": (2, "px4"),
}
# Invalid sample plans: file → text the InputError must contain.
INVALID_PLANS = {
    "mavsdk/qgroundcontrol_sample_wrong_overall_version.plan": "unsupported plan version 42",
    "mavsdk/qgroundcontrol_sample_without_mission.plan": "no 'mission' object",
    # Survey version 9: QGC (2-5) and MAVSDK (5) both reject it.
    "mavsdk/qgroundcontrol_sample_with_survey_wrong_version.plan": "survey version 9",
    # No TransectStyleComplexItem.Items: QGC would re-plan the grid itself, MAVSDK rejects; we
    # cannot reproduce QGC's grid, so reject with the fix (re-save in QGC).
    "mavsdk/qgroundcontrol_sample_with_survey_missing_items.plan": "has no generated items",
    # StructureScan: QGC plans it, MAVSDK rejects it; no item list to flatten, so reject.
    "mavsdk/qgroundcontrol_sample_with_structured_scan.plan": "'StructureScan' is not supported",
}


def sample_mission() -> Mission:
    """Every kind of item and field a writer must carry: NaN params, DO commands, jump, fence."""
    return Mission(
        items=(
            MissionItem(22, 3, (0.0, 0.0, 0.0, NAN), 47.397742, 8.545594, 30.0),
            MissionItem(178, 2, (1.0, 5.5, -1.0, 0.0)),
            MissionItem(16, 3, (0.0, 0.0, 0.0, NAN), 47.39864032, 8.54625755, 30.0),
            MissionItem(206, 2, (14.4787, 0.0, 1.0, 0.0)),
            MissionItem(16, 3, (2.0, 0.5, 0.0, 90.0), 47.398123456789, -8.1234567891, 45.25),
            MissionItem(206, 2, (0.0, 0.0, 0.0, 0.0)),
            MissionItem(16, 0, (0.0, 0.0, 0.0, NAN), 47.3975, 8.5461, 518.5),  # absolute alt
            MissionItem(177, 2, (3.0, 1.0, 0.0, 0.0)),  # DO_JUMP to item 3, once
            MissionItem(2000, 2, (0.0, 0.0, 1.0, 0.0), NAN, NAN, NAN),
            MissionItem(16, 3, (0.0, 0.0, 0.0, NAN), 47.3979, 8.5459, 30.0, autocontinue=False),
            MissionItem(20, 2),
        ),
        home=(47.397742, 8.545594, 488.123),
        firmware="px4",
        cruise_speed=12.5,
        hover_speed=4.0,
        fence_polygons=(
            FencePolygon(
                ((47.399, 8.544), (47.399, 8.548), (47.396, 8.548), (47.396, 8.544)), True
            ),
            FencePolygon(((47.3975, 8.546), (47.3977, 8.546), (47.3976, 8.5465)), False),
        ),
        fence_circles=(FenceCircle((47.3978, 8.5457), 25.0, False),),
        rally_points=((47.3981, 8.5452, 20.0),),
    )


def assert_same_mission(a: Mission, b: Mission, *, fence: bool = True) -> None:
    """Semantic equality: items via same_as plus frames (same_as ignores them), home, extras."""
    assert len(a.items) == len(b.items)
    for k, (x, y) in enumerate(zip(a.items, b.items)):
        assert x.same_as(y), f"item {k + 1}: {x} != {y}"
        assert x.frame == y.frame, f"item {k + 1}: frame {x.frame} != {y.frame}"
    assert a.home == pytest.approx(b.home, abs=1e-6)
    assert a.firmware == b.firmware
    if fence:  # coordinates within the 8-decimal rounding of the writer
        assert [p.inclusion for p in a.fence_polygons] == [p.inclusion for p in b.fence_polygons]
        for p, q in zip(a.fence_polygons, b.fence_polygons):
            assert len(p.vertices) == len(q.vertices)
            for u, v in zip(p.vertices, q.vertices):
                assert u == pytest.approx(v, abs=1e-8)
        assert len(a.fence_circles) == len(b.fence_circles)
        for c, d in zip(a.fence_circles, b.fence_circles):
            assert (c.inclusion, c.radius) == (d.inclusion, pytest.approx(d.radius))
            assert c.center == pytest.approx(d.center, abs=1e-8)
        assert len(a.rally_points) == len(b.rally_points)
        for r, t in zip(a.rally_points, b.rally_points):
            assert r == pytest.approx(t, abs=1e-6)
        assert (a.vehicle_type, a.cruise_speed, a.hover_speed) == (
            b.vehicle_type,
            b.cruise_speed,
            b.hover_speed,
        )


def plan_json(**mission_overrides: object) -> dict:
    """A minimal valid plan as a dict, for malformed-file tests."""
    return {
        "fileType": "Plan",
        "version": 1,
        "groundStation": "test",
        "mission": {
            "version": 2,
            "firmwareType": 12,
            "plannedHomePosition": [47.0, 8.0, 400.0],
            "items": [
                {
                    "type": "SimpleItem",
                    "command": 16,
                    "frame": 3,
                    "params": [0, 0, 0, None, 47.1, 8.1, 30],
                    "autoContinue": True,
                    "doJumpId": 1,
                }
            ],
            **mission_overrides,
        },
        "geoFence": {"version": 2, "polygons": [], "circles": []},
        "rallyPoints": {"version": 2, "points": []},
    }


# ------------------------------------------------------------------------------ .plan samples


def test_every_sample_file_is_classified() -> None:
    """A new sample file must get an expectation here rather than go untested."""
    found = {
        p.relative_to(SAMPLES).as_posix()
        for sub in ("qgc", "mavsdk", "ardupilot")
        for p in (SAMPLES / sub).iterdir()
    }
    assert found == {*VALID_PLANS, *INVALID_PLANS, *WAYPOINT_SAMPLES, *NOT_MISSIONS}


@pytest.mark.parametrize("name", sorted(VALID_PLANS))
def test_valid_sample_plans_load(name: str) -> None:
    n_items, firmware = VALID_PLANS[name]
    mission = read_plan(SAMPLES / name)
    assert len(mission.items) == n_items
    assert mission.firmware == firmware
    assert all(len(item.params) == 4 for item in mission.items)


@pytest.mark.parametrize("name", sorted(INVALID_PLANS))
def test_invalid_sample_plans_raise(name: str) -> None:
    path = SAMPLES / name
    with pytest.raises(InputError, match=INVALID_PLANS[name]) as info:
        read_plan(path)
    message = str(info.value)
    assert message.startswith(f"{path}: ") and "\n" not in message


@pytest.mark.parametrize("name", sorted(VALID_PLANS))
def test_sample_plans_survive_our_round_trip(name: str) -> None:
    mission = read_plan(SAMPLES / name)
    assert_same_mission(loads_plan(dumps_plan(mission)), mission)


def test_survey_sample_flattens_transect_items() -> None:
    plan = SAMPLES / "mavsdk/qgroundcontrol_sample_with_survey.plan"
    mission = read_plan(plan)
    survey = json.loads(plan.read_text())["mission"]["items"][1]["TransectStyleComplexItem"]
    assert [i.command for i in mission.items] == [530] + [it["command"] for it in survey["Items"]]
    first = mission.items[1]
    assert (first.command, first.frame, first.alt) == (16, 3, 50.0)
    assert (first.lat, first.lon) == (47.397705960554916, 8.546339694155481)
    assert math.isnan(first.params[3])
    assert mission.items[2].params == (25.0, 0.0, 1.0, 0.0)  # 206 trigger distance
    assert mission.items[0].params[:2] == (0.0, 2.0) and math.isnan(mission.items[0].params[2])


def test_legacy_v2_items_and_v1_fence_ignored() -> None:
    mission = read_plan(SAMPLES / "qgc/SectionTest.plan")
    takeoff, speed = mission.items[0], mission.items[3]
    assert (takeoff.command, takeoff.lat, takeoff.lon, takeoff.alt) == (
        22,
        47.63311996,
        -122.090763,
        20,
    )
    assert (speed.command, speed.frame, speed.params, speed.alt) == (205, 2, (0, 0, 0, 0), 2.0)
    assert mission.home == (47.633389756176875, -122.09076300000001, 20)
    assert mission.fence_polygons == () and mission.rally_points == ()


def test_fence_polygons_sample() -> None:
    mission = read_plan(SAMPLES / "qgc/ce_geofence_home_base.plan")
    assert [p.inclusion for p in mission.fence_polygons] == [True, False]
    assert mission.fence_polygons[0].vertices[0] == (38.7507608625056, -77.49735908548331)
    assert all(len(p.vertices) == 4 for p in mission.fence_polygons)


def test_terrain_sample_keeps_frames_and_nan_altitude() -> None:
    mission = read_plan(SAMPLES / "qgc/TerrainTest-ArduCopter.plan")
    assert [i.frame for i in mission.items] == [3, 3, 2, 0, 3, 0, 3, 10, 3, 3, 3]
    assert math.isnan(mission.items[5].alt)  # AltitudeMode 3: QGC computes it, file has null


def test_read_plan_polygons() -> None:
    samples = SAMPLES
    survey = read_plan_polygons(samples / "mavsdk/qgroundcontrol_sample_with_survey.plan")
    assert [kind for kind, _ in survey] == ["survey"]
    assert len(survey[0][1]) >= 3 and all(len(v) == 2 for v in survey[0][1])
    # A survey QGC never generated items for is still a usable outline.
    bare = read_plan_polygons(
        samples / "mavsdk/qgroundcontrol_sample_with_survey_missing_items.plan"
    )
    assert bare == survey
    fence = read_plan_polygons(samples / "qgc/ce_geofence_home_base.plan")
    assert [kind for kind, _ in fence] == ["inclusion"]  # the exclusion polygon is not an AOI
    assert fence[0][1][0] == (38.7507608625056, -77.49735908548331)
    assert read_plan_polygons(samples / "qgc/simple_square.plan") == []


# ------------------------------------------------------------------------------ .plan rules


def test_dumps_plan_follows_qgc_rules() -> None:
    plan = assert_qgc_plan(dumps_plan(sample_mission()), sample_mission())
    m = plan["mission"]
    assert (m["version"], m["firmwareType"], m["vehicleType"]) == (2, 12, 2)
    assert (m["cruiseSpeed"], m["hoverSpeed"], m["globalPlanAltitudeMode"]) == (12.5, 4, 1)
    assert m["plannedHomePosition"] == [47.397742, 8.545594, 488.123]
    assert plan["geoFence"]["polygons"][1] == {
        "version": 1,
        "inclusion": False,
        "polygon": [[47.3975, 8.546], [47.3977, 8.546], [47.3976, 8.5465]],
    }
    assert plan["geoFence"]["circles"] == [
        {"version": 1, "inclusion": False, "circle": {"center": [47.3978, 8.5457], "radius": 25}}
    ]
    assert plan["rallyPoints"]["points"] == [[47.3981, 8.5452, 20]]
    assert m["items"][0]["params"] == [0, 0, 0, None, 47.397742, 8.545594, 30]
    assert m["items"][4]["params"][4:6] == [47.39812346, -8.12345679]  # 8 decimals
    assert m["items"][8]["params"][4:] == [None, None, None]


def test_dumps_plan_is_deterministic(tmp_path: Path) -> None:
    text = dumps_plan(sample_mission())
    assert text == dumps_plan(sample_mission()) and text.endswith("}\n")
    assert json.dumps(json.loads(text), indent=4, sort_keys=True) + "\n" == text
    write_plan(tmp_path / "a.plan", sample_mission())
    write_plan(tmp_path / "b.plan", sample_mission())
    assert (tmp_path / "a.plan").read_bytes() == (tmp_path / "b.plan").read_bytes()
    assert (tmp_path / "a.plan").read_text() == text


def test_plan_round_trip() -> None:
    mission = sample_mission()
    assert_same_mission(loads_plan(dumps_plan(mission)), mission)
    ardupilot = Mission(items=mission.items, home=mission.home, firmware="ardupilot")
    again = loads_plan(dumps_plan(ardupilot))
    assert json.loads(dumps_plan(ardupilot))["mission"]["firmwareType"] == 3
    assert_same_mission(again, ardupilot)


def test_do_jump_translates_jump_ids_to_indices() -> None:
    plan = plan_json()
    wp = plan["mission"]["items"][0]
    plan["mission"]["items"] = [
        {**wp, "doJumpId": 10},
        {**wp, "doJumpId": 20},
        {**wp, "command": 177, "frame": 2, "params": [20, 2, 0, 0, 0, 0, 0], "doJumpId": 30},
    ]
    jump = loads_plan(json.dumps(plan)).items[2]
    assert jump.params == (2.0, 2.0, 0.0, 0.0)
    plan["mission"]["items"][2]["params"][0] = 99
    with pytest.raises(InputError, match="DO_JUMP target 99.0 is not the doJumpId of any item"):
        loads_plan(json.dumps(plan), source="j.plan")


def test_legacy_v1_param_keys() -> None:
    plan = plan_json()
    item = plan["mission"]["items"][0]
    del item["params"]
    item.update(param1=5, param2=1, param3=0, param4=None, coordinate=[47.2, 8.2, 25])
    loaded = loads_plan(json.dumps(plan)).items[0]
    assert loaded.params[:3] == (5.0, 1.0, 0.0) and math.isnan(loaded.params[3])
    assert (loaded.lat, loaded.lon, loaded.alt) == (47.2, 8.2, 25.0)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("{not json", r"x\.plan: not a QGC plan file \(invalid JSON at line 1 column 2"),
        ("[1, 2]", "top level is not a JSON object"),
        ('{"fileType": "Foo", "version": 1}', r"fileType is 'Foo', expected 'Plan'\)$"),
        ('{"fileType": "Plan", "version": 2}', "unsupported plan version 2"),
    ],
)
def test_malformed_envelope(text: str, message: str) -> None:
    with pytest.raises(InputError, match=message):
        loads_plan(text, source="x.plan")


def _with_item(**changes: object) -> str:
    plan = plan_json()
    plan["mission"]["items"][0].update(changes)
    return json.dumps(plan)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            _with_item(params=[0, 0, 0, 0, 1, 2]),
            "params must be a list of exactly 7 .* got 6 entries",
        ),
        (_with_item(params=[0, 0, "x", 0, 1, 2, 3]), r"params\[2\] must be a number or null"),
        (_with_item(type="Waypoint"), "unknown item type 'Waypoint'"),
        (_with_item(autoContinue=1), "autoContinue must be true or false"),
        (_with_item(command=16.5), "command must be an integer"),
        (json.dumps(plan_json(items={})), "mission.items is missing or not a list"),
        (json.dumps(plan_json(plannedHomePosition=[1, 2])), r"plannedHomePosition must be \[lat"),
    ],
)
def test_malformed_items(text: str, message: str) -> None:
    with pytest.raises(InputError, match=message) as info:
        loads_plan(text, source="y.plan")
    assert str(info.value).startswith("y.plan: ")


def test_fence_and_rally_versions() -> None:
    plan = plan_json()
    plan["geoFence"] = {"version": 1, "polygon": [[1, 2]]}
    plan["rallyPoints"] = {}
    mission = loads_plan(json.dumps(plan))
    assert mission.fence_polygons == () and mission.rally_points == ()
    del plan["geoFence"], plan["rallyPoints"]
    assert loads_plan(json.dumps(plan)).fence_circles == ()
    plan["geoFence"] = {"version": 3, "polygons": [], "circles": []}
    with pytest.raises(InputError, match="geoFence version 3 is not supported"):
        loads_plan(json.dumps(plan))


def test_unknown_firmware_is_rejected() -> None:
    with pytest.raises(InputError, match="unknown firmware 'apm'"):
        dumps_plan(Mission(items=(), home=(0.0, 0.0, 0.0), firmware="apm"))


# ------------------------------------------------------------------------------ QGC WPL 110

WAYPOINT_SAMPLES = {  # file → (items after the home row, home)
    "ardupilot/TopOfTheWorldShort.waypoints": (23, (64.1624777, -139.8402246, 1108.84)),
    "ardupilot/copter_DO_CHANGE_SPEED_mission.txt": (9, (-35.363262, 149.165237, 584.090027)),
    "ardupilot/copter_terrain_mission.txt": (4, (-35.363262, 149.165237, 985.0)),
    "qgc/MissionPlanner.waypoints.txt": (14, (40.122269, -105.170967, 1543.079956)),
    # MAVSDK treats row 0 of this file as an ordinary takeoff item; QGC, Mission Planner and
    # ArduPilot read row 0 of a WPL 110 file as home, and so do we.
    "mavsdk/mission_planner_sample.txt": (3, (47.3978101, 8.545538, 15.0)),
}


@pytest.mark.parametrize("name", sorted(WAYPOINT_SAMPLES))
def test_waypoint_samples_load(name: str) -> None:
    n_items, home = WAYPOINT_SAMPLES[name]
    mission = read_mission(SAMPLES / name)
    assert len(mission.items) == n_items
    assert mission.home == home
    assert mission.firmware == "ardupilot"


def test_waypoint_sample_details() -> None:
    survey = read_waypoints(SAMPLES / "ardupilot/TopOfTheWorldShort.waypoints")
    trigger = survey.items[2]  # seq 3
    assert (trigger.command, trigger.frame, trigger.params) == (206, 0, (12.68999958, 0, 1, 0))
    assert (survey.items[1].frame, survey.items[1].lat) == (10, 64.1641075)
    mp = read_waypoints(SAMPLES / "qgc/MissionPlanner.waypoints.txt")
    jump = mp.items[6]  # seq 7: DO_JUMP to seq 2 = item index 2 in a Mission
    assert (jump.command, jump.frame, jump.params[:2]) == (177, 3, (2.0, -1.0))


# Sample files that are not missions: file → text the InputError must contain.
NOT_MISSIONS = {
    "ardupilot/fence-in-middle-of-nowhere.txt": "not a QGC WPL waypoint file .*fence point list",
}


@pytest.mark.parametrize("name", sorted(NOT_MISSIONS))
def test_fence_file_is_not_a_mission(name: str) -> None:
    with pytest.raises(InputError, match=NOT_MISSIONS[name]):
        read_mission(SAMPLES / name)


def test_dumps_waypoints_format() -> None:
    text = dumps_waypoints(sample_mission())
    assert "\r" not in text and text.endswith("\n")
    lines = text.splitlines()
    assert lines[0] == "QGC WPL 110"
    assert lines[1] == "0\t1\t0\t16\t0\t0\t0\t0\t47.39774200\t8.54559400\t488.123000\t1"
    assert lines[2] == (
        "1\t0\t3\t22\t0.00000000\t0.00000000\t0.00000000\tNaN\t47.39774200\t8.54559400\t30.000000\t1"
    )
    assert lines[5].split("\t")[4] == "14.47870000"
    assert lines[11].split("\t")[-1] == "0"  # item 10: autocontinue false
    assert all(len(line.split("\t")) == 12 for line in lines[1:])
    assert [int(line.split("\t")[0]) for line in lines[1:]] == list(range(len(lines) - 1))


def test_waypoints_round_trip(tmp_path: Path) -> None:
    mission = Mission(sample_mission().items, sample_mission().home, firmware="ardupilot")
    assert_same_mission(loads_waypoints(dumps_waypoints(mission)), mission)
    write_mission(tmp_path / "m.waypoints", mission)
    write_mission(tmp_path / "n.waypoints", mission)
    assert (tmp_path / "m.waypoints").read_bytes() == (tmp_path / "n.waypoints").read_bytes()
    assert_same_mission(read_mission(tmp_path / "m.waypoints"), mission)


@pytest.fixture
def mavwp():
    """pymavlink's waypoint module, speaking MAVLink 2 (it reads MAVLINK20 at import)."""
    os.environ["MAVLINK20"] = "1"
    from pymavlink import mavutil, mavwp

    assert mavutil.mavlink20()
    return mavwp


def test_pymavlink_loads_our_waypoints(tmp_path: Path, mavwp) -> None:
    mission = sample_mission()
    path = tmp_path / "m.waypoints"
    write_mission(path, mission)
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(path)) == len(mission.items) + 1
    home = loader.wp(0)
    assert (home.seq, home.command, home.frame, home.current) == (0, 16, 0, 1)
    assert (home.x, home.y, home.z) == pytest.approx(mission.home, abs=1e-6)
    for seq, item in enumerate(mission.items, start=1):
        wp = loader.wp(seq)
        got = MissionItem(
            wp.command, wp.frame, (wp.param1, wp.param2, wp.param3, wp.param4),
            wp.x, wp.y, wp.z, bool(wp.autocontinue),
        )  # fmt: skip
        assert got.same_as(item, deg_tol=1e-7), f"seq {seq}: {got} != {item}"
        assert (wp.seq, wp.frame, wp.current) == (seq, item.frame, 0)


def test_waypoints_reader_is_lenient_about_layout() -> None:
    crlf_spaces = (
        "QGC WPL 110\r\n"
        "# comment\r\n"
        "0 1 0 16 0 0 0 0 47.1 8.1 500 1\r\n"
        "\r\n"
        "1  0  3  16  0  0  0  nan  47.2  8.2  30  1\r\n"
    )
    mission = loads_waypoints(crlf_spaces)
    assert mission.home == (47.1, 8.1, 500.0)
    assert len(mission.items) == 1 and math.isnan(mission.items[0].params[3])


def test_wpl_120_has_no_home_row_and_zero_based_jumps() -> None:
    text = (
        "QGC WPL 120\n"
        "0\t1\t3\t16\t0\t0\t0\t0\t47.2\t8.2\t30\t1\n"
        "1\t0\t2\t177\t0\t-1\t0\t0\t0\t0\t0\t1\n"
    )
    mission = loads_waypoints(text)
    assert mission.home == (0.0, 0.0, 0.0) and len(mission.items) == 2
    assert mission.items[1].params[0] == 1.0  # jump to the first item


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t1\n",
            r"^w\.waypoints line 2: expected 12 fields, got 9$",
        ),
        (
            "QGC WPL 110\n\n# c\n0\t1\t0\t16\t0\t0\t0\t0\t1\t2\t3\tx\n",
            "line 4: autocontinue is not a number",
        ),
        (
            "QGC WPL 110\n0\t1\t0\t16.5\t0\t0\t0\t0\t1\t2\t3\t1\n",
            "line 2: command must be an integer",
        ),
        ("QGC WPL 100\n", r"unsupported waypoint file 'QGC WPL 100'"),
        ("<xml/>\n", r"not a QGC WPL waypoint file \(first line is '<xml/>'"),
        ("", "empty file"),
    ],
)
def test_corrupted_waypoints(text: str, message: str) -> None:
    with pytest.raises(InputError, match=message):
        loads_waypoints(text, source="w.waypoints")


# ------------------------------------------------------------------------------ dispatch, I/O


def test_dispatch_on_suffix(tmp_path: Path) -> None:
    plan = sample_mission()
    # WPL carries no firmware, fence or rally; a 110 file reads back as ArduPilot's.
    wpl = Mission(plan.items, plan.home, firmware="ardupilot")
    for name, mission in (("m.plan", plan), ("m.PLAN", plan), ("m.waypoints", wpl), ("m.txt", wpl)):
        write_mission(tmp_path / name, mission)
        assert_same_mission(read_mission(tmp_path / name), mission)
    assert (tmp_path / "m.plan").read_text().startswith("{")
    assert (tmp_path / "m.txt").read_text().startswith("QGC WPL 110\n")
    with pytest.raises(InputError, match=r"m\.kml: unknown mission file type \(suffix '\.kml'\);"):
        read_mission(tmp_path / "m.kml")
    with pytest.raises(InputError, match="no suffix"):
        write_mission(tmp_path / "mission", plan)


def test_missing_file_is_an_input_error(tmp_path: Path) -> None:
    for name in ("nope.plan", "nope.waypoints"):
        with pytest.raises(InputError, match="cannot read: No such file"):
            read_mission(tmp_path / name)


def test_atomic_write_leaves_nothing_when_replace_fails(tmp_path: Path, monkeypatch) -> None:
    target = tmp_path / "m.plan"

    def broken_replace(src: object, dst: object) -> None:
        raise OSError("disk on fire")

    monkeypatch.setattr(os, "replace", broken_replace)
    with pytest.raises(OSError, match="disk on fire"):
        write_plan(target, sample_mission())
    assert list(tmp_path.iterdir()) == []


def test_atomic_write_keeps_old_file_when_writing_fails(tmp_path: Path) -> None:
    target = tmp_path / "m.waypoints"
    target.write_text("old")
    with pytest.raises(UnicodeEncodeError):
        write_text_atomic(target, "QGC WPL 110\n" + "\udcff")  # fails inside the write
    assert list(tmp_path.iterdir()) == [target] and target.read_text() == "old"
    with pytest.raises(ValueError, match="Out of range float"):  # serializer fails first
        write_plan(target, Mission(items=(), home=(0.0, 0.0, math.inf)))
    assert list(tmp_path.iterdir()) == [target] and target.read_text() == "old"


def test_atomic_write_replaces_with_normal_permissions(tmp_path: Path) -> None:
    target = tmp_path / "m.plan"
    target.write_text("old")
    write_text_atomic(target, "new\n")
    assert target.read_bytes() == b"new\n" and list(tmp_path.iterdir()) == [target]
    umask = os.umask(0)
    os.umask(umask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~umask
