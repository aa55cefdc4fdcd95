"""The real autopilots as the judge: ArduCopter, ArduPlane and PX4 SIH in SITL.

Each vehicle boots once for this module (``tests/sitl_vehicles.py``; tests run grouped by
vehicle, one SITL at a time) and is skipped, with the reason shown by ``pytest -ra``, when its
build is not configured (``MAVPLAN_SITL_ARDUCOPTER``, ``_ARDUPLANE``, ``_PX4``; ``.ci/run`` sets
them from ``../shared/sitl``). On each: a city survey planned here (a small AOI with three
buildings, one above flight level) with its geofence and two rally points uploads verified,
downloads back as the same mission, a refused upload (NO_SPACE) leaves the previous lists, and
a change of one field in what the vehicle holds is reported by name. The dense test city, whose
fence is fitted to each vehicle's store, uploads verified too. ArduCopter also flies it.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import pytest
from sitl_flight import CITIES, assert_same_mission, city_files, plan_survey
from sitl_vehicles import SitlVehicle, sitl_fixture

from mavplan.cli import main
from mavplan.formats import read_mission, write_mission
from mavplan.mission.dialect import vehicle_items
from mavplan.mission.fence import FENCE_STORAGE
from mavplan.mission.items import FencePolygon, Mission, MissionItem
from mavplan.mission.summary import summarize
from mavplan.vehicle.echo import FENCE, MISSION, RALLY, list_difference, show
from mavplan.vehicle.upload import fence_items, rally_items, vehicle_lists

HOME = (60.1700, 24.9400, 10.0, 0.0)  # lat, lon, alt AMSL, heading (the plane takes off north)
KINDS = ("arducopter", "arduplane", "px4")
vehicle = sitl_fixture(KINDS, HOME)
# Items each autopilot holds at most (measured on these builds): more is refused with NO_SPACE.
TOO_MANY_MISSION_ITEMS = 700  # ArduCopter holds 649 besides its home, ArduPlane 654
TOO_MANY_FENCE_VERTICES = 100  # ArduCopter holds 70, ArduPlane 84, PX4 64


def _offset(north_m: float, east_m: float) -> tuple[float, float]:
    lat, lon = HOME[0], HOME[1]
    return lat + north_m / 111_320, lon + east_m / (111_320 * math.cos(math.radians(lat)))


def _rect(n0: float, e0: float, n1: float, e1: float) -> list[list[float]]:
    corners = [_offset(n0, e0), _offset(n0, e1), _offset(n1, e1), _offset(n1, e0), _offset(n0, e0)]
    return [[lon, lat] for lat, lon in corners]


@pytest.fixture(scope="module")
def city(tmp_path_factory) -> Path:
    """A 250 m x 200 m AOI north-east of home and three buildings: 18 m and 30 m (flown over
    at 40 m) and 70 m (flown around, and a keep-out polygon of the geofence)."""
    d = tmp_path_factory.mktemp("city")
    aoi = {"type": "Polygon", "coordinates": [_rect(40, 40, 240, 290)]}
    (d / "aoi.geojson").write_text(json.dumps(aoi))
    buildings = [((80, 80, 110, 120), 18.0), ((150, 180, 190, 215), 30.0),
                 ((100, 200, 130, 240), 70.0)]  # fmt: skip
    features = [{"type": "Feature", "properties": {"height": h},
                 "geometry": {"type": "Polygon", "coordinates": [_rect(*r)]}}
                for r, h in buildings]  # fmt: skip
    (d / "buildings.geojson").write_text(json.dumps({"type": "FeatureCollection",
                                                     "features": features}))  # fmt: skip
    return d


def _plan(city: Path, v: SitlVehicle, out: Path, rally: bool = True) -> Path:
    """The city survey for ``v`` (ArduPlane: the fixed-wing plan), with two rally points."""
    kind = ["--vehicle", "fixedwing"] if v.kind == "arduplane" else []
    assert main(["plan", str(city / "aoi.geojson"), "--obstacles", str(city / "buildings.geojson"),
                 "--footprint", "40", "30", "--altitude", "40", *kind, "--firmware", v.firmware,
                 "--home", f"{HOME[0]},{HOME[1]}", "--home-alt", str(HOME[2]),
                 "-o", str(out), "--quiet"]) == 0  # fmt: skip
    if rally:
        plan = json.loads(out.read_text())
        points = [(*_offset(-30, -20), 35.5), (*_offset(20, -40), 50.0)]
        plan["rallyPoints"] = {"version": 2, "points": [list(p) for p in points]}
        out.write_text(json.dumps(plan, indent=2))
    return out


def _upload(plan: Path, v: SitlVehicle, *extra: str) -> int:
    return main(["upload", str(plan), "--connect", v.url, "--timeout", "60", *extra])


def _download(v: SitlVehicle, out: Path) -> Mission:
    assert main(["download", "--connect", v.url, "-o", str(out), "--quiet", "--timeout", "60"]) == 0
    return read_mission(out)


def _with_big_fence(mission: Mission) -> Mission:
    """``mission`` with a fence of more vertices than any of the three autopilots holds."""
    n = TOO_MANY_FENCE_VERTICES
    ring = tuple(_offset(300 * math.sin(2 * math.pi * k / n), 300 * math.cos(2 * math.pi * k / n))
                 for k in range(n))  # fmt: skip
    return replace(mission, fence_polygons=(FencePolygon(ring, True),))


# Tests run in this order on each vehicle: the first one finds it fresh (never uploaded to).


def test_a_fresh_vehicle_gets_its_empty_lists_back_when_an_upload_is_refused(
    vehicle: SitlVehicle, city: Path, tmp_path: Path, capsys
) -> None:
    """The mission goes up and verifies, the fence is refused (NO_SPACE): the vehicle must be
    put back to what it held before — nothing — and say so (it failed on ArduCopter: a fresh
    ArduPilot's mission is only its home item)."""
    before = _download(vehicle, tmp_path / "before.plan")
    assert (len(before.items), before.fence_polygons, before.rally_points) == (0, (), ())
    big = tmp_path / "big.plan"
    write_mission(big, _with_big_fence(read_mission(_plan(city, vehicle, tmp_path / "c.plan"))))
    capsys.readouterr()
    assert _upload(big, vehicle) == 2
    err = capsys.readouterr().err
    fewer = f"mavplan: error: the vehicle holds fewer than {TOO_MANY_FENCE_VERTICES} geofence items"
    assert err.startswith(f"{fewer} (it holds at most") or err.startswith(f"{fewer} (NO_SPACE;")
    assert "re-plan with fewer items" in err
    assert err.rstrip().endswith("it holds its previous mission, fence and rally points (verified)")
    after = _download(vehicle, tmp_path / "after.plan")
    assert (len(after.items), after.fence_polygons, after.rally_points) == (0, (), ())


def test_city_mission_uploads_verified_and_downloads_the_same(
    vehicle: SitlVehicle, city: Path, tmp_path: Path, capsys
) -> None:
    plan = _plan(city, vehicle, tmp_path / "city.plan")
    sent = read_mission(plan)
    assert sent.fence_polygons and len(sent.rally_points) == 2
    capsys.readouterr()
    assert _upload(plan, vehicle) == 0
    out = capsys.readouterr().out
    fence_n = sum(len(p.vertices) for p in sent.fence_polygons)
    counts = f"{len(sent.items)} mission items, {fence_n} fence items, 2 rally points"
    assert out.strip().endswith(f"uploaded and verified ({vehicle.firmware}): {counts}")
    assert_same_mission(sent, _download(vehicle, tmp_path / "back.plan"), vehicle.kind)


def test_the_dense_city_goes_up_with_its_geofence_fitted_to_the_vehicle(
    vehicle: SitlVehicle, tmp_path: Path, capsys
) -> None:
    """The dense test city (14 buildings above flight level at 40 m: 79 fence items as a
    rounded boundary and a keep-out box per building, more than ArduCopter or PX4 holds) is
    planned with its fence fitted to the vehicle's store, uploaded with it and verified."""
    aoi, buildings = city_files("dense-copter")
    plan = plan_survey(aoi, buildings, vehicle, HOME, CITIES["dense-copter"]["altitude"],
                       tmp_path / "dense.plan")  # fmt: skip
    sent = read_mission(plan)
    kind = "fixedwing" if vehicle.kind == "arduplane" else "multirotor"
    counts = [len(p.vertices) for p in sent.fence_polygons]
    assert FENCE_STORAGE[vehicle.firmware, kind].fits(counts)
    assert sum(not p.inclusion for p in sent.fence_polygons) >= 10
    capsys.readouterr()
    assert _upload(plan, vehicle) == 0
    out = capsys.readouterr().out
    assert f"{sum(counts)} fence items, 2 rally points" in out.strip().splitlines()[-1]
    assert_same_mission(sent, _download(vehicle, tmp_path / "back.plan"), vehicle.kind)


def test_a_changed_field_in_what_the_vehicle_holds_is_reported(
    vehicle: SitlVehicle, city: Path, tmp_path: Path
) -> None:
    """The comparison accepts what this firmware really echoes, and still names a change of
    any one field: each held list (downloaded from the vehicle) is altered in one field."""
    mission = read_mission(_plan(city, vehicle, tmp_path / "city.plan"))
    assert _upload(tmp_path / "city.plan", vehicle) == 0
    storage, held = vehicle_lists(vehicle.url, 60)
    sent = {MISSION: vehicle_items(mission, vehicle.firmware), FENCE: fence_items(mission),
            RALLY: rally_items(mission)}  # fmt: skip
    home = vehicle.firmware == "ardupilot"
    for kind in sent:
        assert list_difference(sent[kind], held[kind], kind, storage, home and kind == 0) is None

    items = sent[MISSION]
    trigger = next(k for k, i in enumerate(items) if i.command == 206 and i.params[0] > 0)
    waypoint = next(k for k, i in enumerate(items) if i.command == 16 and k > 0)
    speed = next(k for k, i in enumerate(items) if i.command == 178)

    def changed(item: MissionItem, field: str, value) -> MissionItem:
        if field.startswith("param"):
            params = list(item.params)
            params[int(field[-1]) - 1] = value
            return replace(item, params=tuple(params))
        return replace(item, **{field: value})

    cases = [  # list, seq, field as the message names it, MissionItem field, new value
        (MISSION, trigger, "param1", "param1", held[MISSION][trigger].params[0] + 0.5),
        (MISSION, speed, "param2", "param2", held[MISSION][speed].params[1] + 1.0),
        (MISSION, waypoint, "latitude", "lat", held[MISSION][waypoint].lat + 1e-7),
        (MISSION, waypoint, "altitude", "alt", held[MISSION][waypoint].alt + 0.05),
        (MISSION, waypoint, "frame", "frame", 0),
        (MISSION, waypoint, "command", "command", 17),
        (FENCE, 2, "longitude", "lon", held[FENCE][2].lon - 1e-7),
        (FENCE, 0, "param1", "param1", held[FENCE][0].params[0] + 1),
        (RALLY, 1, "altitude", "alt", held[RALLY][1].alt + 1.0),
    ]
    names = {MISSION: "mission item", FENCE: "geofence item", RALLY: "rally point"}
    for kind, seq, field, attr, value in cases:
        lst = list(held[kind])
        lst[seq] = changed(lst[seq], attr, value)
        msg = list_difference(sent[kind], lst, kind, storage, home and kind == 0)
        assert msg is not None and msg.startswith(f"{names[kind]} {seq} ("), (field, msg)
        assert f"): {field} sent " in msg, (field, msg)
        if attr in ("param1", "param2", "alt"):
            assert msg.endswith(f"vehicle holds {show(value)}"), (field, msg)


def test_a_refused_upload_leaves_the_previous_mission(
    vehicle: SitlVehicle, city: Path, tmp_path: Path, capsys
) -> None:
    """NO_SPACE: ArduPilot for a mission of 700 items (ArduCopter refuses 650 and more), every
    autopilot for a fence of 100 vertices (checked after the mission went up): the vehicle
    keeps the city survey, downloaded and compared."""
    plan = _plan(city, vehicle, tmp_path / "city.plan")
    sent = read_mission(plan)
    assert _upload(plan, vehicle) == 0
    too_big = [("fence", _with_big_fence(sent))]
    if vehicle.firmware == "ardupilot":
        lat, lon, _ = sent.home
        many = tuple(MissionItem(16, 3, (0.0, 0.0, 0.0, 0.0), lat + 1e-5 * (k % 50), lon, 30.0)
                     for k in range(TOO_MANY_MISSION_ITEMS))  # fmt: skip
        too_big.insert(0, ("mission", replace(sent, items=many)))
    for what, mission in too_big:
        path = tmp_path / f"too-big-{what}.plan"
        write_mission(path, mission)
        capsys.readouterr()
        assert _upload(path, vehicle) == 2, what
        err = capsys.readouterr().err
        if what == "mission":
            fewer = f"the vehicle holds fewer than {TOO_MANY_MISSION_ITEMS} mission items"
            assert err.startswith(f"mavplan: error: {fewer} (it holds at most "), err
            assert "besides its home); re-plan with fewer items: split the area" in err, err
        else:
            assert f"the vehicle holds fewer than {TOO_MANY_FENCE_VERTICES} geofence items" in err
        assert err.rstrip().endswith("previous mission, fence and rally points (verified)"), err
        assert_same_mission(sent, _download(vehicle, tmp_path / "back.plan"), vehicle.kind)


@pytest.mark.parametrize("vehicle", ["arducopter"], indirect=True)
def test_arducopter_flies_the_survey_and_takes_the_photos(
    vehicle: SitlVehicle, city: Path, tmp_path: Path, record_property
) -> None:
    """Arm, fly, last waypoint reached, one CAMERA_FEEDBACK per photo taken (± 10 % of the
    plan's count; the tighter flight checks with clearance live with the flight tests)."""
    plan = _plan(city, vehicle, tmp_path / "city.plan", rally=False)
    assert _upload(plan, vehicle, "--no-fence") == 0
    sent = read_mission(plan)
    last_waypoint = max(k for k, it in enumerate(sent.items, start=1) if it.command == 16)
    mark = vehicle.monitor.mark()
    vehicle.start_mission()
    reached = vehicle.monitor.wait(
        "MISSION_ITEM_REACHED", lambda m: m.seq >= last_waypoint, timeout_s=400, since=mark
    )
    assert reached is not None, f"last waypoint {last_waypoint} not reached: " \
        f"{[m.seq for m in vehicle.monitor.since(mark, 'MISSION_ITEM_REACHED')][-3:]}"  # fmt: skip
    photos = len(vehicle.monitor.since(mark, "CAMERA_FEEDBACK"))
    predicted = summarize(sent).photos
    record_property("photos_taken_vs_planned", f"{photos}/{predicted}")
    assert abs(photos - predicted) <= 0.1 * predicted, (photos, predicted)
