"""The flight-time estimate (``mavplan info``, the ``.plan``'s figures, the sortie cut) as a plain
function of the mission and the autopilot (issue 15: ArduPlane flew half the estimated time).

Missions here are written item by item, so the expected times follow from the public model:
distance at the mission's speed, the climb and the descent at the autopilot's rates
(:func:`mavplan.model.autopilot_defaults`, :func:`mavplan.metrics.takeoff_s`) and the turns
(:func:`mavplan.metrics.turn_seconds`).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mavplan.geodesy import LocalFrame
from mavplan.metrics import corner_stop_s, takeoff_s, turn_seconds
from mavplan.mission.items import (
    DO_CHANGE_SPEED,
    FRAME_GLOBAL_RELATIVE_ALT,
    FRAME_MISSION,
    MAV_TYPE_FIXED_WING,
    MAV_TYPE_QUADROTOR,
    NAV_RETURN_TO_LAUNCH,
    NAV_TAKEOFF,
    NAV_WAYPOINT,
    Mission,
    MissionItem,
)
from mavplan.mission.summary import summarize, time_to_last_waypoint_s
from mavplan.model import autopilot_defaults

HOME = (60.17, 24.94, 10.0)
FRAME = LocalFrame(HOME[0], HOME[1], 0.0)
ALT = 40.0


def _mission(corners_en: list[tuple[float, float]], speed: float, firmware: str,
             fixed_wing: bool) -> Mission:  # fmt: skip
    """Take off over home to ALT, fly to each (east, north) corner at ALT, RTL."""
    nav = FRAME_GLOBAL_RELATIVE_ALT
    items = [MissionItem(NAV_TAKEOFF, nav, (0, 0, 0, 0), HOME[0], HOME[1], ALT),
             MissionItem(DO_CHANGE_SPEED, FRAME_MISSION, (0 if fixed_wing else 1, speed, -1, 0))]
    for e, n in corners_en:
        lon, lat = FRAME.surface_to_geodetic(np.array([e]), np.array([n]))
        items.append(MissionItem(NAV_WAYPOINT, nav, (0, 0, 0, 0), float(np.atleast_1d(lat)[0]),
                                 float(np.atleast_1d(lon)[0]), ALT))  # fmt: skip
    items.append(MissionItem(NAV_RETURN_TO_LAUNCH, FRAME_MISSION, (0, 0, 0, 0)))
    return Mission(items=tuple(items), home=HOME, firmware=firmware,
                   vehicle_type=MAV_TYPE_FIXED_WING if fixed_wing else MAV_TYPE_QUADROTOR)


def _rates(firmware: str, fixed_wing: bool, speed: float) -> tuple[float, float]:
    """(take-off climb rate, sink rate) of the autopilot, m/s."""
    limits = autopilot_defaults(firmware, "fixedwing" if fixed_wing else "multirotor", speed)
    return ALT / takeoff_s(ALT, speed, fixed_wing, firmware), limits.sink_rate


@pytest.mark.parametrize(("firmware", "fixed_wing", "speed"),
                         [("ardupilot", False, 5.0), ("px4", False, 5.0),
                          ("ardupilot", True, 15.0), ("px4", True, 18.0)])  # fmt: skip
def test_a_straight_mission_is_its_distance_at_speed_and_its_climb_and_descent(
    firmware: str, fixed_wing: bool, speed: float
) -> None:
    """Out 600 m and back along the same line: no turn but the reversal at the far end."""
    mission = _mission([(0.0, 600.0)], speed, firmware, fixed_wing)
    up, down = _rates(firmware, fixed_wing, speed)
    s = summarize(mission)
    length = s.path_length_m - ALT  # the figure counts the take-off climb, not the landing
    reversal = float(turn_seconds(np.array([180.0]), speed, fixed_wing, firmware)[0])
    expected = ALT / up + length / speed + reversal + ALT / down
    assert s.flight_time_s == pytest.approx(expected, rel=1e-6)
    assert length == pytest.approx(1200.0, abs=0.5)
    # to the last waypoint: the climb and the way out only
    assert time_to_last_waypoint_s(mission) == pytest.approx(ALT / up + 600.0 / speed, rel=1e-3)


def test_a_fixed_wing_flies_its_turns_at_cruise_a_multirotor_slows_down_for_them() -> None:
    """A lawnmower of 8 corners: the fixed wing's time is the same as the straight line of
    the same length; each multirotor corner adds the S-curve stop of its autopilot."""
    zigzag = [(0, 300), (50, 300), (50, 0), (100, 0), (100, 300), (150, 300), (150, 0), (200, 0),
              (200, 300)]  # fmt: skip
    plane = summarize(_mission(zigzag, 15.0, "ardupilot", True))
    up, down = _rates("ardupilot", True, 15.0)
    assert plane.flight_time_s == pytest.approx(
        ALT / up + (plane.path_length_m - ALT) / 15.0 + ALT / down, rel=1e-4)
    copter = summarize(_mission(zigzag, 5.0, "ardupilot", False))
    up, down = _rates("ardupilot", False, 5.0)
    straight = ALT / up + (copter.path_length_m - ALT) / 5.0 + ALT / down
    corners = copter.flight_time_s - straight
    # eight 90° corners, and the turn for home at the end (from north to the south-west)
    home_turn = 180.0 - math.degrees(math.atan2(200.0, 300.0))
    angles = np.array([90.0] * 8 + [home_turn])
    assert corners == pytest.approx(float(turn_seconds(angles, 5.0, False, "ardupilot").sum()),
                                    rel=1e-3)  # fmt: skip
    assert corners == pytest.approx((8 * 90 + home_turn) / 180 *
                                    corner_stop_s("ardupilot", False, 5.0), rel=1e-3)  # fmt: skip


def test_px4_waits_for_its_heading_at_a_sharp_turn() -> None:
    """PX4 turns to the next leg at the waypoint: a 90° corner costs more than ArduCopter's
    slow-down, a 5° one nothing, and a larger turn never less than a smaller one."""
    angles = np.array([5.0, 30.0, 90.0, 135.0, 180.0])
    px4 = turn_seconds(angles, 5.0, False, "px4")
    ardu = turn_seconds(angles, 5.0, False, "ardupilot")
    assert px4[0] == ardu[0] == 0.0
    assert px4[2] > ardu[2] and np.all(np.diff(px4) >= 0) and np.all(np.diff(ardu) > 0)
    assert np.all(turn_seconds(angles, 15.0, True, "px4") == 0.0)


def test_the_climb_over_a_building_takes_the_autopilots_climb_rate() -> None:
    """A waypoint 30 m higher, 10 m ahead: the leg takes 30 m at the climb rate, not 10 m at
    cruise speed."""
    flat = _mission([(0.0, 10.0), (0.0, 20.0)], 5.0, "ardupilot", False)
    items = list(flat.items)
    items[3] = MissionItem(NAV_WAYPOINT, items[3].frame, items[3].params, items[3].lat,
                           items[3].lon, ALT + 30.0)  # fmt: skip
    climbing = Mission(items=tuple(items), home=HOME, firmware="ardupilot",
                       vehicle_type=MAV_TYPE_QUADROTOR)
    limits = autopilot_defaults("ardupilot", "multirotor", 5.0)
    extra = summarize(climbing).flight_time_s - summarize(flat).flight_time_s
    # 30 m up instead of 2 s along, and 30 m more to come down at the end
    assert extra == pytest.approx(30 / limits.climb_rate - 10 / 5.0 + 30 / limits.sink_rate,
                                  abs=0.05)
    assert math.isfinite(extra)
