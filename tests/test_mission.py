"""Plan → mission items, and the PX4 / ArduPilot dialects of survey-mavlink-notes §C.3."""

import math

import pytest
from shapely.geometry import Point, Polygon, box

from mavplan.baselines.grid import GridPlanner
from mavplan.camera import footprint_imaging
from mavplan.errors import InputError
from mavplan.geodesy import LocalFrame
from mavplan.mission.builder import build_mission
from mavplan.mission.dialect import vehicle_items
from mavplan.mission.items import Mission, MissionItem
from mavplan.model import Vehicle
from mavplan.planning.problem import Problem

FRAME = LocalFrame(60.17, 24.94)


def mission_for(vehicle: Vehicle, **kwargs) -> Mission:
    img = footprint_imaging(40, 30, 60, 20, 70)
    plan = GridPlanner().plan(Problem(box(0, 0, 300, 150), (), (-20.0, -20.0), img, vehicle))
    return build_mission(plan, FRAME, vehicle, **kwargs)


def test_multirotor_item_sequence():
    mission = mission_for(Vehicle(takeoff_altitude=30.0), end_action="land", home_alt_amsl=12.0)
    cmds = [it.command for it in mission.items]
    assert cmds[:3] == [22, 178, 16]  # takeoff to 30 m, speed, climb to 60 m above home
    assert mission.items[0].alt == 30.0 and mission.items[2].alt == 60.0
    assert mission.items[1].params[:2] == (1.0, 5.0)  # ground speed 5 m/s
    assert cmds[-1] == 21 and mission.items[-1].alt == 0.0
    assert mission.home[2] == 12.0
    # Every positional item of the survey is at the survey altitude, relative to home.
    assert {it.alt for it in mission.items if it.command == 16} == {60.0}


def test_fixed_wing_keeps_the_camera_on_through_the_overshoot():
    fw = Vehicle(kind="fixedwing", cruise_speed=16, turn_radius=40)
    items = mission_for(fw).items
    assert items[0].params[0] == 15.0  # takeoff pitch for ArduPlane
    assert items[1].params[:2] == (0.0, 16.0)  # airspeed
    cmds = [it.command for it in items]
    for i, cmd in enumerate(cmds):
        if cmd == 206 and items[i].params[0] > 0:
            # lead-in WP, sweep start WP, 206 on, sweep end WP, overshoot WP, 206 off
            assert cmds[i - 2 : i + 4] == [16, 16, 206, 16, 16, 206]


def test_ardupilot_gets_home_as_seq_0_px4_does_not():
    mission = mission_for(Vehicle())
    ardupilot = vehicle_items(mission, "ardupilot")
    assert ardupilot[0] == MissionItem(16, 0, (0.0, 0.0, 0.0, 0.0), *mission.home)
    assert ardupilot[1:] == list(mission.items)
    assert vehicle_items(mission, "px4") == list(mission.items)


def test_px4_dialect_reframes_do_commands_and_rebases_jumps():
    foreign = Mission(
        items=(
            MissionItem(16, 3, (0, 0, 0, math.nan), 60.1, 24.9, 50),
            MissionItem(178, 3, (1, 5, -1, 0)),  # Mission Planner writes DO items in frame 3
            MissionItem(177, 0, (1, 3, 0, 0)),  # jump to item 1, 3 times
        ),
        home=(60.1, 24.9, 10.0),
    )
    px4 = vehicle_items(foreign, "px4")
    assert [it.frame for it in px4] == [3, 2, 2]
    assert px4[2].params[0] == 0  # PX4 has no home item: item 1 is seq 0
    terrain = Mission(items=(MissionItem(16, 10, (0, 0, 0, 0), 60.1, 24.9, 50),), home=(0, 0, 0))
    with pytest.raises(InputError, match="terrain frame 10, which PX4 rejects"):
        vehicle_items(terrain, "px4")


def test_fence_includes_the_whole_path():
    mission = mission_for(Vehicle())
    inclusion = [p for p in mission.fence_polygons if p.inclusion]
    assert len(inclusion) == 1

    fence = Polygon([(lon, lat) for lat, lon in inclusion[0].vertices])
    for it in mission.items:
        if it.is_positional:
            assert fence.contains(Point(it.lon, it.lat))
