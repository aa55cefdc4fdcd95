"""Flight tests: ArduCopter, ArduPlane and PX4 SIH fly a city survey, and the flight is judged.

For each vehicle (its build from ``MAVPLAN_SITL_ARDUCOPTER`` / ``_ARDUPLANE`` / ``_PX4``; without
it the vehicle's tests are skipped, with the reason shown by ``pytest -ra``): a survey of a test
city (``tests/sitl_flight.py``: buildings at and above the flight level, one below) with the
real camera preset sony-a6000-16mm at 70 % / 70 % overlap is planned, uploaded with its
geofence and two rally points (``mavplan upload``, verified), downloaded and compared, and
flown from the ground until the last waypoint is reached. The vehicle's own telemetry, recorded
as a ``.tlog``, goes through ``mavplan check --obstacles``; the figures are the vehicle's:

* the last waypoint is reached;
* photos taken within 3 % (multirotor) / 5 % (fixed wing) of the plan's count;
* the flown track keeps D_safe from every building at flight level (check's closest approach);
* the ground the photos really taken cover is within 0.005 of the plan's coverage.

Each test records its figures (``record_property``: in the JUnit XML with ``--junitxml``).
"""

from __future__ import annotations

import pytest
from sitl_flight import (
    assert_same_mission,
    check,
    city_map,
    download,
    fly,
    plan_survey,
    upload,
)
from sitl_vehicles import SitlVehicle, sitl_fixture

from mavplan.formats import read_mission
from mavplan.mission.summary import summarize

HOME = (60.1700, 24.9400, 10.0, 0.0)  # lat, lon, alt AMSL, heading (the plane takes off north)
KINDS = ("arducopter", "arduplane", "px4")
# PX4's speed factor also scales its mission protocol's timeouts (see sitl_vehicles.SPEEDUP):
# 10 is what a flight of this size needs to stay short, and what a verified upload still
# survives on two cores.
SPEEDUP = {"arducopter": 10.0, "arduplane": 10.0, "px4": 10.0}
vehicle = sitl_fixture(KINDS, HOME, tlog=True, speedup=SPEEDUP)
# The survey per vehicle: flight level, AOI (east × north, its south-west corner north/east of
# home), buildings (columns × rows). The plane takes off north and climbs before the AOI.
CITY = {
    "multirotor": {"altitude": 40.0, "size_m": (160.0, 120.0), "origin_m": (30.0, 30.0),
                   "grid": (2, 2)},
    "fixedwing": {"altitude": 60.0, "size_m": (300.0, 200.0), "origin_m": (350.0, -150.0),
                  "grid": (2, 2), "building_m": 30.0},
}  # fmt: skip
PHOTO_TOLERANCE = {"arducopter": 0.03, "px4": 0.03, "arduplane": 0.05}
COVERAGE_TOLERANCE = 0.005


def _kind(v: SitlVehicle) -> str:
    return "fixedwing" if v.kind == "arduplane" else "multirotor"


@pytest.fixture(scope="module")
def flown(vehicle: SitlVehicle, tmp_path_factory) -> dict:
    """The city survey for ``vehicle``: planned, uploaded (fence and rally points), downloaded,
    flown and checked, once per vehicle."""
    d = tmp_path_factory.mktemp(f"flight-{vehicle.kind}")
    city = CITY[_kind(vehicle)]
    aoi, buildings = city_map(d, HOME, **city)
    plan = plan_survey(aoi, buildings, vehicle, HOME, city["altitude"], d / "survey.plan")
    sent = read_mission(plan)
    code, out, err = upload(plan, vehicle)
    assert code == 0, err
    held = download(vehicle, d / "held.plan")
    # Wall-clock budget: three times the plan's flight time at the simulation speed, and the
    # time a vehicle takes to arm.
    timeout = 3 * summarize(sent).flight_time_s / SPEEDUP[vehicle.kind] + 90
    flight = fly(vehicle, plan, timeout)
    return {"plan": plan, "buildings": buildings, "sent": sent, "held": held, "upload": out,
            "flight": flight, "check": check(flight.tlog, plan, buildings)}  # fmt: skip


def test_the_survey_uploads_verified_with_fence_and_rally_and_downloads_the_same(
    vehicle: SitlVehicle, flown: dict
) -> None:
    sent = flown["sent"]
    assert sent.fence_polygons and len(sent.rally_points) == 2
    fence_n = sum(len(p.vertices) for p in sent.fence_polygons)
    counts = f"{len(sent.items)} mission items, {fence_n} fence items, 2 rally points"
    assert flown["upload"].strip().endswith(f"uploaded and verified ({vehicle.firmware}): {counts}")
    assert_same_mission(sent, flown["held"], vehicle.kind)


def test_the_vehicle_reaches_the_last_waypoint(vehicle: SitlVehicle, flown: dict,
                                               record_property) -> None:  # fmt: skip
    f = flown["flight"]
    record_property("flight", f"{f.flight_s:.0f} s simulated, {f.wall_s:.0f} s wall")
    assert f.complete, (f"{vehicle.kind} reached item {f.reached} of {f.last} "
                        f"(last messages: {f.texts[-5:]})")  # fmt: skip


def test_the_photos_taken_are_the_plans_within_tolerance(vehicle: SitlVehicle, flown: dict,
                                                         record_property) -> None:  # fmt: skip
    photos = flown["check"]["photos"]
    taken, planned = photos["taken"], photos["planned"]
    record_property("photos_taken_vs_planned", f"{taken}/{planned}")
    assert flown["flight"].complete
    assert taken == flown["flight"].photos  # the check counts what the vehicle sent
    assert abs(taken - planned) <= PHOTO_TOLERANCE[vehicle.kind] * planned, (taken, planned)


def test_the_flown_track_keeps_d_safe_from_every_building(vehicle: SitlVehicle, flown: dict,
                                                          record_property) -> None:  # fmt: skip
    data = flown["check"]
    a = data["closest_approach"]
    assert a is not None, "the city has buildings above the flight level: an approach exists"
    record_property("closest_approach_m", f"{a['distance_m']} ({a['building']}, "
                    f"{a['building_height_m']:g} m, at {a['vehicle_alt_m']} m, {a['position']})")
    assert flown["flight"].complete
    assert a["distance_m"] >= data["d_safe_m"], a


def test_the_photos_taken_cover_the_ground_the_plan_covers(vehicle: SitlVehicle, flown: dict,
                                                           record_property) -> None:  # fmt: skip
    cov = flown["check"]["coverage"]
    record_property("coverage_flown_vs_planned", f"{cov['ratio']}/{cov['planned_ratio']}")
    assert flown["flight"].complete
    assert abs(cov["ratio"] - cov["planned_ratio"]) <= COVERAGE_TOLERANCE, cov
