"""Flight tests: ArduCopter, ArduPlane and PX4 SIH fly a city survey, and the flight is judged.

For each vehicle (its build from ``MAVPLAN_SITL_ARDUCOPTER`` / ``_ARDUPLANE`` / ``_PX4``; without
it the vehicle's tests are skipped, with the reason shown by ``pytest -ra``): a survey of a test
city (``tests/data/sitl_city``, written by ``tests/sitl_flight.py``: buildings at and above the
flight level, flown round, and below it) with the real camera preset sony-a6000-16mm at
70 % / 70 % overlap is planned, uploaded with its geofence and two rally points (``mavplan
upload``, verified), downloaded and compared, and flown from the ground until the last
waypoint is reached. The vehicle's own telemetry, recorded as a ``.tlog``, goes through
``mavplan check --obstacles``; the figures are the vehicle's:

* the last waypoint is reached;
* photos taken within 3 % (multirotor) / 5 % (fixed wing) of the plan's count (ArduPlane's
  within one photo: its count is predicted along the track it flies);
* the flown track keeps D_safe from every building under the planner's clearance rule (check's
  closest approach): beside it, and above the roofs it flies over;
* the ground the photos really taken cover is within 0.005 of the plan's coverage.

ArduCopter also flies a perimeter block's courtyard, walls above the flight level, reached
over the roofs (its track held to the clearance rule itself), and is sent home halfway through
the survey: ``mavplan check -o REFLY.plan`` finds
the gaps, and the re-fly, flown, covers them. Simulation speed: ArduPilot 20, PX4 5 (all SITL
tests, ``test_sitl.py`` included, take ~5 minutes on two cores).

Each test records its figures (``record_property``: in the JUnit XML with ``--junitxml``).
"""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from shapely.geometry import Point, Polygon
from sitl_flight import (
    CITIES,
    CITY_DIR,
    HOME,
    assert_same_mission,
    check,
    city_files,
    courtyard_map,
    download,
    fly,
    launch_home,
    plan_survey,
    upload,
    write_cities,
)
from sitl_vehicles import SitlVehicle, sitl_fixture

from mavplan.flightlog.logs import read_flight_log
from mavplan.formats import read_mission
from mavplan.geodesy import LocalFrame
from mavplan.inputs import read_obstacles
from mavplan.mission.summary import summarize
from mavplan.planning.clearance import obstacle_set, path_violations
from mavplan.planning.problem import LocalObstacle

KINDS = ("arducopter", "arduplane", "px4")
# PX4's speed factor also scales its mission protocol's timeouts (see sitl_vehicles.SPEEDUP):
# 10 is what a flight of this size needs to stay short, and what a verified upload still
# survives on two cores.
SPEEDUP = {"arducopter": 20.0, "arduplane": 20.0, "px4": 5.0}


def _home(kind: str, tmp_path_factory) -> tuple[float, float, float, float]:
    """Where the SITL ``kind`` starts: :data:`HOME`; the plane facing the launch heading of
    its city survey's plan (the heading a pilot lines it up on)."""
    if kind != "arduplane":
        return HOME
    d = tmp_path_factory.mktemp("launch")
    aoi, buildings = city_files(CITY[kind])
    plane = SimpleNamespace(kind=kind, firmware="ardupilot")
    plan = plan_survey(aoi, buildings, plane, HOME, CITIES[CITY[kind]]["altitude"],
                       d / "survey.plan", rally=False)  # fmt: skip
    return launch_home(plan, HOME)


vehicle = sitl_fixture(KINDS, _home, speedup=SPEEDUP)
# The test city per vehicle (tests/data/sitl_city/, sitl_flight.CITIES).
CITY = {"arducopter": "copter", "px4": "copter", "arduplane": "plane"}
PHOTO_TOLERANCE = {"arducopter": 0.03, "px4": 0.03, "arduplane": 0.05}
# Tighter than the tolerance, where the prediction models the autopilot's camera
# (ArduPlane: along the track it flies, mavplan.mission.flown.arduplane_photos).
PHOTO_MATCH = {"arduplane": 1}
COVERAGE_TOLERANCE = 0.005


@pytest.fixture(scope="module")
def flown(vehicle: SitlVehicle, tmp_path_factory) -> dict:
    """The city survey for ``vehicle``: planned, uploaded (fence and rally points), downloaded,
    flown and checked, once per vehicle."""
    d = tmp_path_factory.mktemp(f"flight-{vehicle.kind}")
    aoi, buildings = city_files(CITY[vehicle.kind])
    altitude = CITIES[CITY[vehicle.kind]]["altitude"]
    plan = plan_survey(aoi, buildings, vehicle, HOME, altitude, d / "survey.plan")
    sent = read_mission(plan)
    code, out, err = upload(plan, vehicle)
    assert code == 0, err
    held = download(vehicle, d / "held.plan")
    # Budget on the vehicle's clock: twice the plan's flight time, and the time it takes to
    # arm; in wall time, the same at a quarter of the speedup.
    timeout = 2 * summarize(sent).flight_time_s + 120
    flight = fly(vehicle, plan, timeout, d / "flight.tlog", 4 * timeout / SPEEDUP[vehicle.kind])
    result = check(flight.tlog, plan, buildings)
    (d / "check.json").write_text(json.dumps(result, indent=1))  # beside the plan, to look at
    return {"plan": plan, "buildings": buildings, "sent": sent, "held": held, "upload": out,
            "flight": flight, "check": result}  # fmt: skip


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


def test_the_photos_taken_are_the_plans_within_tolerance(
    vehicle: SitlVehicle, flown: dict, record_property
) -> None:
    photos = flown["check"]["photos"]
    taken, planned = photos["taken"], photos["planned"]
    record_property("photos_taken_vs_planned", f"{taken}/{planned}")
    assert flown["flight"].complete
    assert taken == flown["flight"].photos  # the check counts what the vehicle sent
    assert abs(taken - planned) <= PHOTO_TOLERANCE[vehicle.kind] * planned, (taken, planned)
    if vehicle.kind in PHOTO_MATCH:
        assert abs(taken - planned) <= PHOTO_MATCH[vehicle.kind], (taken, planned)


def test_the_flown_track_keeps_d_safe_from_every_building(vehicle: SitlVehicle, flown: dict,
                                                          record_property) -> None:
    data = flown["check"]
    a = data["closest_approach"]
    assert a is not None, "the city has buildings above the flight level: an approach exists"
    record_property("closest_approach_m", f"{a['distance_m']} {a['kind']} ({a['building']}, "
                    f"{a['building_height_m']:g} m, at {a['vehicle_alt_m']} m, {a['position']})")
    assert flown["flight"].complete
    # D_safe beside every building (the criterion at flight level) and above the roofs it
    # crosses: the track checked with the planner's own rule.
    assert a["distance_m"] >= data["d_safe_m"], a
    track, _, _, walls = flown_in_frame(flown["flight"].tlog, flown["buildings"])
    d = data["d_safe_m"]
    assert path_violations(obstacle_set(walls, d, vertical=d), track) == []


def test_the_photos_taken_cover_the_ground_the_plan_covers(
    vehicle: SitlVehicle, flown: dict, record_property
) -> None:
    cov = flown["check"]["coverage"]
    record_property("coverage_flown_vs_planned", f"{cov['ratio']}/{cov['planned_ratio']}")
    assert flown["flight"].complete
    assert abs(cov["ratio"] - cov["planned_ratio"]) <= COVERAGE_TOLERANCE, cov


@pytest.mark.parametrize("vehicle", ["arducopter"], indirect=True)
def test_a_flight_sent_home_halfway_leaves_gaps_that_its_refly_covers(
    vehicle: SitlVehicle, tmp_path: Path, record_property
) -> None:
    """ArduCopter flies the city survey and is sent home (RTL) after half its photos: ``mavplan
    check -o REFLY.plan`` counts the photos the vehicle sent and finds gaps; the re-fly plan,
    uploaded and flown, keeps D_safe, and the two flights together cover the ground the plan
    covers (within the same tolerance as one whole flight)."""
    aoi, buildings = city_files(CITY[vehicle.kind])
    altitude = CITIES[CITY[vehicle.kind]]["altitude"]
    plan = plan_survey(aoi, buildings, vehicle, HOME, altitude, tmp_path / "survey.plan",
                       rally=False)  # fmt: skip
    assert upload(plan, vehicle)[0] == 0
    planned = summarize(read_mission(plan))
    timeout = 2 * planned.flight_time_s + 120
    wall = 4 * timeout / SPEEDUP[vehicle.kind]
    half = fly(vehicle, plan, timeout, tmp_path / "half.tlog", wall,
               stop_after_photos=planned.photos // 2)  # fmt: skip
    assert not half.complete and half.photos >= planned.photos // 2
    refly = tmp_path / "refly.plan"
    first = check(half.tlog, plan, buildings, "-o", str(refly))
    record_property("half_flight", f"{half.photos} photos, coverage {first['coverage']['ratio']}, "
                    f"{len(first['gaps'])} gaps, {first['gap_area_m2']} m²")  # fmt: skip
    assert first["photos"]["taken"] == half.photos
    assert first["gaps"] and first["coverage"]["ratio"] < 0.9
    assert first["refly"]["photos"] > 0 and refly.is_file()

    # Without its geofence: the re-fly plan's fence repeats every building as a keep-out polygon
    # (13 polygons, 97 vertices on this city), more than ArduCopter holds (70).
    code, _, err = upload(refly, vehicle, "--no-fence")
    assert code == 0, err
    again = fly(vehicle, refly, 2 * summarize(read_mission(refly)).flight_time_s + 120,
                tmp_path / "refly.tlog", wall)  # fmt: skip
    assert again.complete, f"the re-fly reached item {again.reached} of {again.last}"
    both = check([half.tlog, again.tlog], plan, buildings)
    cov = both["coverage"]
    record_property("half_and_refly_coverage", f"{cov['ratio']}/{cov['planned_ratio']}")
    assert both["photos"]["taken"] == half.photos + again.photos
    assert abs(cov["ratio"] - cov["planned_ratio"]) <= COVERAGE_TOLERANCE, cov
    alone = check(again.tlog, refly, buildings)
    a = alone["closest_approach"]
    assert a is None or a["distance_m"] >= alone["d_safe_m"], a


@pytest.mark.parametrize("vehicle", ["arducopter"], indirect=True)
def test_a_courtyard_is_flown_into_over_the_roofs_and_imaged(
    vehicle: SitlVehicle, tmp_path: Path, record_property
) -> None:
    """ArduCopter flies a survey of a perimeter block whose walls stand 5 m above the flight
    level round a 60 m courtyard: it climbs over the roof, descends into the courtyard and
    images it. Photos within 3 %; the flown track keeps the clearance rule (within D_safe of a
    wall only at its top + D_safe or higher; below the roofs, in the courtyard, D_safe from the
    walls); the photos taken cover the ground the plan covers, the courtyard's included."""
    altitude = 40.0
    aoi, buildings, yard_ring = courtyard_map(tmp_path, HOME, altitude=altitude)
    plan = plan_survey(aoi, buildings, vehicle, HOME, altitude, tmp_path / "courtyard.plan",
                       rally=False)  # fmt: skip
    sent = read_mission(plan)
    meta = sent.metadata
    assert meta["roof_crossing"] and meta["dark_ground_m2"]["unreachable_pockets"] == 0
    assert meta["ground_coverage"] >= meta["attainable"] - 0.002
    assert upload(plan, vehicle)[0] == 0
    assert_same_mission(sent, download(vehicle, tmp_path / "held.plan"), vehicle.kind)
    timeout = 2 * summarize(sent).flight_time_s + 120
    flight = fly(vehicle, plan, timeout, tmp_path / "courtyard.tlog",
                 4 * timeout / SPEEDUP[vehicle.kind])  # fmt: skip
    assert flight.complete, f"reached item {flight.reached} of {flight.last}"
    result = check(flight.tlog, plan, buildings)
    photos, cov, a = result["photos"], result["coverage"], result["closest_approach"]
    record_property("courtyard", f"{photos['taken']}/{photos['planned']} photos, coverage "
                    f"{cov['ratio']}/{cov['planned_ratio']}, closest approach "
                    f"{a and a['distance_m']} m {a and a['kind']}")  # fmt: skip
    assert abs(photos["taken"] - photos["planned"]) <= PHOTO_TOLERANCE[vehicle.kind] * photos[
        "planned"]
    assert abs(cov["ratio"] - cov["planned_ratio"]) <= COVERAGE_TOLERANCE, cov
    # D_safe from the walls, beside them (below the roofs, in the courtyard) and above them.
    assert a is not None and a["distance_m"] >= result["d_safe_m"], a
    track, lonlat, photo_at, walls = flown_in_frame(flight.tlog, buildings)
    assert path_violations(obstacle_set(walls, result["d_safe_m"]), track) == []
    yard = Polygon(yard_ring)
    in_yard = sum(yard.contains(Point(p)) for p in photo_at)
    record_property("courtyard_photos", in_yard)
    assert in_yard > 0 and any(yard.contains(Point(p)) for p in lonlat)


def flown_in_frame(tlog: Path, buildings: Path):
    """The flown track (e, n, z above home, in the frame at :data:`HOME`) and its (lon, lat),
    the photos' positions (lon, lat) and the buildings (LocalObstacle, ENU) of a flight."""
    log = read_flight_log(tlog)
    frame = LocalFrame(HOME[0], HOME[1], 0.0)
    e, n, _ = frame.to_enu(log.track.lon, log.track.lat, 0.0)
    track = [tuple(p) for p in np.column_stack([e, n, log.track.alt])]
    walls = [LocalObstacle(frame.geometry_to_enu(o.footprint), o.height)
             for o in read_obstacles(buildings)]  # fmt: skip
    lonlat = list(zip(log.track.lon, log.track.lat))
    return track, lonlat, list(zip(log.photos.lon, log.photos.lat)), walls


def test_the_test_cities_in_tests_data_are_what_sitl_flight_writes(tmp_path: Path) -> None:
    """``tests/data/sitl_city`` is reproducible: ``python tests/sitl_flight.py`` writes it."""
    written = write_cities(tmp_path)
    assert len(written) == 2 * len(CITIES)
    for path in written:
        assert path.read_bytes() == (CITY_DIR / path.name).read_bytes(), path.name
