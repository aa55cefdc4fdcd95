"""Plan → mission items, and the PX4 / ArduPilot dialects of survey-mavlink-notes §C.3."""

import math

import numpy as np
import pytest
from shapely.geometry import Point, Polygon, box

from mavplan.baselines.grid import GridPlanner
from mavplan.camera import footprint_imaging
from mavplan.errors import InputError
from mavplan.geodesy import LocalFrame
from mavplan.mission.builder import build_mission
from mavplan.mission.dialect import vehicle_items
from mavplan.mission.items import Mission, MissionItem
from mavplan.mission.summary import summarize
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
    # takeoff to 30 m, speed, camera off (no photo), climb to 60 m above home
    assert cmds[:4] == [22, 178, 206, 16]
    assert mission.items[2].params == (0.0, 0.0, 0.0, 0.0)
    assert mission.items[0].alt == 30.0 and mission.items[3].alt == 60.0
    assert mission.items[1].params[:2] == (1.0, 5.0)  # ground speed 5 m/s
    assert cmds[-1] == 21 and mission.items[-1].alt == 0.0
    assert mission.home[2] == 12.0
    # Every positional item of the survey is at the survey altitude, relative to home.
    assert {it.alt for it in mission.items if it.command == 16} == {60.0}


def _metres(a: MissionItem, b: MissionItem) -> float:
    """Horizontal distance between two positional items (FRAME's ENU)."""
    (ax, ay), (bx, by) = [np.ravel(FRAME.to_enu(i.lon, i.lat, 0.0)[:2]) for i in (a, b)]
    return math.hypot(bx - ax, by - ay)


def test_fixed_wing_photographs_each_sweep_from_start_to_end_in_equal_steps():
    fw = Vehicle(kind="fixedwing", cruise_speed=16, turn_radius=40)
    mission = mission_for(fw)
    items = mission.items
    assert items[0].params[0] == 15.0  # takeoff pitch for ArduPlane
    assert items[1].params[:2] == (0.0, 16.0)  # airspeed
    cmds = [it.command for it in items]
    nominal = footprint_imaging(40, 30, 60, 20, 70).trigger_distance
    on = [i for i, cmd in enumerate(cmds) if cmd == 206 and items[i].params[0] > 0]
    assert on
    photos = 0
    for i in on:
        # lead-in WP, sweep start WP, 206 on, sweep end WP, 206 off (one last photo), overshoot
        assert cmds[i - 2 : i + 4] == [16, 16, 206, 16, 206, 16]
        assert items[i + 2].params[:3] == (0.0, 0.0, 1.0)
        # Whole steps of at most the nominal trigger distance (+ the centimetre rounding), the
        # last ending just past the sweep end: the stop item's photo is the sweep's last.
        length, step = _metres(items[i - 1], items[i + 1]), items[i].params[0]
        assert step <= nominal + 0.02
        steps = math.ceil(length / step)
        assert 0 < steps * step - length <= 0.01 * steps + 0.05
        photos += steps + 1
    assert summarize(mission).photos == photos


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


def _camera_mission(corners: list[tuple[float, float]], kind: int, firmware: str) -> Mission:
    """WPs at the ENU ``corners`` (60 m above home), then a 58.2 m sweep south from (0, 300)
    (the shortest sweep of test_flight's plane survey, and its trigger distance): camera on at
    its start (one photo at once), its end flown to (acceptance radius 1 m, as mavplan writes
    ArduPlane sweep ends), off with one last photo, and on south."""

    def wp(e: float, n: float, radius: float = 0.0) -> MissionItem:
        lon, lat = FRAME.surface_to_geodetic(e, n)
        return MissionItem(16, 3, (0, radius, 0, 0), float(lat), float(lon), 60.0)

    items = [wp(e, n) for e, n in corners] + [
        wp(0, 300), MissionItem(206, 0, (14.57, 0, 1, 0)), wp(0, 241.8, 1.0),
        MissionItem(206, 0, (0.0, 0, 1, 0)), wp(0, 216.8)]  # fmt: skip
    return Mission(items=tuple(items), home=(FRAME.lat0, FRAME.lon0, 0.0), vehicle_type=kind,
                   firmware=firmware, cruise_speed=15.0,
                   metadata={"turn_radius_m": 50.0, "acceptance_radius_m": 60.877})  # fmt: skip


def test_arduplane_photographs_the_track_it_flies_into_a_sweep_out_of_a_sharp_turn():
    """ArduPlane turns the camera on when it passes the sweep start: out of a sharp turn
    100 m before it (test_flight's plane survey, where it took one photo more than the
    sweep's polyline gives), off the sweep's line, so it photographs a longer track than the
    sweep; a sweep entered straight on gets the polyline's count, and a multirotor always does."""
    straight = [(0.0, 500.0)]
    sharp = [(185.1, 58.6), (113.9, 149.9), (0.0, 400.0)]  # north-west, then back south
    plane, copter = (1, "ardupilot"), (2, "ardupilot")
    polyline = 1 + math.floor(58.2 / 14.57) + 1  # at once, every 14.57 m, the stop
    assert summarize(_camera_mission(straight, *plane)).photos == polyline
    assert summarize(_camera_mission(sharp, *copter)).photos == polyline
    assert summarize(_camera_mission(sharp, *plane)).photos == polyline + 1
    # Without the turn radius (a plan from another tool) the polyline's count.
    bare = _camera_mission(sharp, *plane)
    assert summarize(Mission(items=bare.items, home=bare.home, vehicle_type=1,
                             firmware="ardupilot")).photos == polyline  # fmt: skip
