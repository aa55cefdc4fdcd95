"""``mavplan check`` and ``mavplan preview --track`` on real flight logs of a small city survey.

The logs are written as autopilots and ground stations write them (``tests/flightlogs.py``): a
``.tlog`` of MAVLink 2 packets from pymavlink's encoder, a dataflash ``.bin``. The flights fly
the planned path; one stops halfway (the gaps), one flies past a building at a known distance.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import time
from pathlib import Path

import examples
import numpy as np
import pytest
import shapely
from flight_recorder import Recorder, arducopter, px4_build, px4_sih
from flightlogs import Flight, simulated_flight, straight_flight, write_bin, write_tlog
from shapely.geometry import Polygon, box, shape
from shapely.geometry.base import BaseGeometry

from mavplan.camera import camera_imaging, camera_preset
from mavplan.cli import main
from mavplan.flightlog.logs import read_flight_log
from mavplan.formats import read_mission
from mavplan.geodesy import LocalFrame
from mavplan.inputs import read_area, read_obstacles
from mavplan.metrics import photo_offsets
from mavplan.mission.dialect import vehicle_items
from mavplan.mission.flown import flight_pieces
from mavplan.mission.summary import summarize
from mavplan.model import Vehicle
from mavplan.pipeline import local_problem
from mavplan.planning.clearance import obstacle_set, path_violations, problem_obstacles
from mavplan.planning.problem import LocalObstacle

HOME = (60.17, 24.94)
FRAME = LocalFrame(*HOME)
TOWER = (130.0, 80.0, 170.0, 120.0)  # ENU metres from home, 45 m tall: flown around at 40 m
SHED = (40.0, 140.0, 60.0, 160.0)  # 8 m: overflown
SURVEY = ["--footprint", "40", "30", "--side-overlap", "10", "--front-overlap", "20",
          "--altitude", "40", "--home", f"{HOME[0]},{HOME[1]}"]  # fmt: skip


def _ring(x0: float, y0: float, x1: float, y1: float) -> list[list[float]]:
    lon, lat = FRAME.surface_to_geodetic(np.array([x0, x1, x1, x0, x0]),
                                         np.array([y0, y0, y1, y1, y0]))  # fmt: skip
    return [[float(a), float(b)] for a, b in zip(lon, lat)]


def cli(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(list(argv))
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def city(tmp_path_factory) -> dict[str, Path]:
    """A 300 × 200 m block with a 45 m tower in it, and the survey of it at 40 m."""
    d = tmp_path_factory.mktemp("city")
    aoi, buildings, plan = d / "aoi.geojson", d / "buildings.geojson", d / "survey.plan"
    aoi.write_text(json.dumps({"type": "Polygon", "coordinates": [_ring(0, 0, 300, 200)]}))
    features = [{"type": "Feature", "properties": {"name": name, "height": h},
                 "geometry": {"type": "Polygon", "coordinates": [_ring(*xy)]}}
                for name, h, xy in (("tower", 45.0, TOWER), ("shed", 8.0, SHED))]  # fmt: skip
    buildings.write_text(json.dumps({"type": "FeatureCollection", "features": features}))
    assert main(["plan", str(aoi), "--obstacles", str(buildings), *SURVEY, "-o", str(plan),
                 "--quiet"]) == 0  # fmt: skip
    return {"dir": d, "aoi": aoi, "buildings": buildings, "plan": plan}


def checked(*argv: str) -> dict:
    code, out, err = cli("check", *argv, "--json")
    assert code == 0, err
    return json.loads(out)


def predicted_footprints(plan: Path, frame: LocalFrame) -> list[Polygon]:
    """The photo footprints a plan predicts, from its items alone: along each sweep one photo on
    the start line, one every trigger distance, one on the end line; across × along, oriented
    with the sweep."""
    mission = read_mission(plan)
    across, along = mission.metadata["footprint_m"]
    shapes = []
    for piece in flight_pieces(mission):
        if piece.kind != "sweep":
            continue
        pts = np.asarray(piece.points)
        e, n, _ = frame.to_enu(pts[:, 1], pts[:, 0], 0.0)
        a, b = np.array([e[0], n[0]]), np.array([e[-1], n[-1]])
        length = float(np.hypot(*(b - a)))
        u = (b - a) / length
        v = np.array([-u[1], u[0]])
        for s in photo_offsets(length, piece.trigger_distance):
            c = a + s * u
            corners = ((1, 1), (1, -1), (-1, -1), (-1, 1))
            shapes.append(Polygon([c + du * along / 2 * u + dv * across / 2 * v
                                   for du, dv in corners]))  # fmt: skip
    return shapes


def test_a_full_flight_reports_the_photos_in_its_log_and_no_gaps(city, tmp_path: Path) -> None:
    mission = read_mission(city["plan"])
    flight = simulated_flight(mission)
    log = tmp_path / "full.tlog"
    write_tlog(log, flight, autopilot="ardupilot")
    data = checked(str(log), "--plan", str(city["plan"]))
    assert data["photos"]["taken"] == len(flight.photos) > 20
    planned = json.loads(cli("info", str(city["plan"]), "--json")[1])["photos"]
    assert data["photos"]["planned"] == planned
    assert data["logs"][0]["photo_message"] == "CAMERA_FEEDBACK"
    assert data["logs"][0]["autopilot"] == "ardupilot"
    assert data["coverage"]["ratio"] >= 0.999
    assert data["gaps"] == []
    code, out, _ = cli("check", str(log), "--plan", str(city["plan"]))
    assert code == 0
    assert f"{len(flight.photos)} taken (CAMERA_FEEDBACK), {planned} planned" in out
    assert "gaps              none" in out


def test_photos_without_a_position_are_placed_on_the_track(city, tmp_path: Path) -> None:
    flight = simulated_flight(read_mission(city["plan"]), stop_at=0.6)
    placed, blind = tmp_path / "placed.tlog", tmp_path / "blind.tlog"
    write_tlog(placed, flight)
    write_tlog(blind, flight, photo_positions=False)  # (0, 0) in every CAMERA_FEEDBACK
    a = checked(str(placed), "--plan", str(city["plan"]))
    b = checked(str(blind), "--plan", str(city["plan"]))
    assert b["photos"]["taken"] == a["photos"]["taken"] == len(flight.photos)
    assert b["coverage"]["ratio"] == pytest.approx(a["coverage"]["ratio"], abs=0.005)


def test_a_flight_stopped_halfway_has_gaps_that_the_refly_plan_covers(city, tmp_path) -> None:
    mission = read_mission(city["plan"])
    half = simulated_flight(mission, stop_at=0.5)
    log, refly = tmp_path / "half.tlog", tmp_path / "refly.plan"
    write_tlog(log, half, autopilot="px4", resend=True)  # each photo message sent twice
    data = checked(str(log), "--plan", str(city["plan"]), "--obstacles",
                   str(city["buildings"]), "-o", str(refly))  # fmt: skip
    assert data["photos"]["taken"] == len(half.photos)
    assert data["logs"][0]["photo_message"] == "CAMERA_IMAGE_CAPTURED"
    cov = data["coverage"]
    assert 0.3 < cov["ratio"] < 0.8
    assert data["gaps"]
    gaps = shapely.union_all([shape(g["geometry"]) for g in data["gaps"]])
    gap_m2 = sum(g["area_m2"] for g in data["gaps"])
    # The gaps are the uncovered ground (less slivers under 1 m wide).
    uncovered = cov["target_m2"] - cov["covered_m2"]
    assert gap_m2 == pytest.approx(data["gap_area_m2"], abs=1.0)
    assert 0.98 * uncovered <= gap_m2 <= uncovered + 1.0
    # The re-fly plan's predicted footprints cover the gaps.
    local = FRAME.geometry_to_enu(gaps)
    left = local.difference(shapely.union_all(predicted_footprints(refly, FRAME)))
    assert left.area <= 0.002 * local.area, (left.area, local.area)
    assert data["refly"]["file"] == str(refly) and data["refly"]["photos"] > 0
    # Same camera, altitude and vehicle as the survey.
    survey, again = read_mission(city["plan"]).metadata, read_mission(refly).metadata
    for key in ("footprint_m", "altitude_m", "side_overlap_pct", "front_overlap_pct", "d_safe_m",
                "turn_radius_m", "h_min_m", "h_max_m", "seed", "planner"):
        assert again[key] == survey[key]
    a, b = read_mission(city["plan"]), read_mission(refly)
    assert (b.firmware, b.vehicle_type, b.home) == (a.firmware, a.vehicle_type, a.home)
    speed = [it.params[1] for it in a.items if it.command == 178]
    assert [it.params[1] for it in b.items if it.command == 178] == speed[:1]
    assert again["refly_of"] == city["plan"].name


def test_the_half_flight_and_its_refly_together_cover_the_survey(city, tmp_path) -> None:
    mission = read_mission(city["plan"])
    half, refly = tmp_path / "half.tlog", tmp_path / "refly.plan"
    write_tlog(half, simulated_flight(mission, stop_at=0.5))
    checked(str(half), "--plan", str(city["plan"]), "--obstacles", str(city["buildings"]),
            "-o", str(refly))  # fmt: skip
    second = tmp_path / "refly.tlog"
    write_tlog(second, simulated_flight(read_mission(refly)))
    both = checked(str(half), str(second), "--plan", str(city["plan"]))
    assert both["gaps"] == [] and both["coverage"]["ratio"] >= 0.999
    # The re-fly keeps D_safe from the tower it flies round (its flown track, checked).
    alone = checked(str(second), "--plan", str(refly), "--obstacles", str(city["buildings"]))
    approach = alone["closest_approach"]
    assert approach["building"] == "tower"
    assert approach["distance_m"] >= alone["d_safe_m"] - 0.05
    assert not approach["below_d_safe"]


def test_a_dataflash_log_reads_as_its_telemetry_log(city, tmp_path: Path) -> None:
    half = simulated_flight(read_mission(city["plan"]), stop_at=0.4)
    tlog, dataflash = tmp_path / "f.tlog", tmp_path / "00000007.BIN"
    write_tlog(tlog, half)
    write_bin(dataflash, half)
    a = checked(str(tlog), "--plan", str(city["plan"]))
    b = checked(str(dataflash), "--plan", str(city["plan"]))
    assert b["logs"][0]["kind"] == "bin" and b["logs"][0]["photo_message"] == "CAM"
    assert b["photos"]["taken"] == a["photos"]["taken"] == len(half.photos)
    assert b["coverage"]["ratio"] == pytest.approx(a["coverage"]["ratio"], abs=2e-4)
    assert len(b["gaps"]) == len(a["gaps"])


def test_closest_approach_to_a_building_above_the_vehicle(city, tmp_path: Path) -> None:
    """A line north at x = 118 m, 30 m up, passes 12 m from the 45 m tower's west wall."""
    flight = straight_flight(FRAME, (118.0, -20.0), (118.0, 220.0), alt=30.0, speed=5.0)
    log = tmp_path / "pass.tlog"
    write_tlog(log, flight)
    data = checked(str(log), "--plan", str(city["plan"]), "--obstacles", str(city["buildings"]))
    a = data["closest_approach"]
    assert a["building"] == "tower" and a["building_height_m"] == 45.0
    assert a["distance_m"] == pytest.approx(12.0, abs=0.05)
    assert a["vehicle_alt_m"] == pytest.approx(30.0, abs=0.01)
    # Level with the wall from y = 80 to 120 m: 100 to 140 m along the line, at 5 m/s (the
    # vehicle's clock starts 30 s before the log).
    assert 100 / 5 - 0.3 <= a["boot_s"] - 30.0 <= 140 / 5 + 0.3
    assert a["time_utc"] is not None and not a["below_d_safe"]
    code, out, _ = cli("check", str(log), "--plan", str(city["plan"]), "--obstacles",
                       str(city["buildings"]))  # fmt: skip
    assert "closest approach  12.00 m beside tower (45 m tall) at 30.0 m above home" in out
    assert a["kind"] == "beside" and a["horizontal_m"] == pytest.approx(12.0, abs=0.05)


def test_a_building_flown_over_is_approached_from_above(city, tmp_path: Path) -> None:
    """The clearance rule's vertical D_safe: straight over the 8 m shed at 30 m, the closest
    approach is 22 m above its roof (the tower is 80 m east); over the 45 m tower at 60 m, 15 m
    above its roof; at 50 m, 5 m above it — closer than D_safe, though no roof is above the
    vehicle."""
    log = tmp_path / "over.tlog"
    for line, alt, building, above in (((50.0, 100.0), 30.0, "shed", 22.0),
                                       ((150.0, -20.0), 60.0, "tower", 15.0),
                                       ((150.0, -20.0), 50.0, "tower", 5.0)):  # fmt: skip
        write_tlog(log, straight_flight(FRAME, line, (line[0], 220.0), alt=alt))
        data = checked(str(log), "--plan", str(city["plan"]), "--obstacles",
                       str(city["buildings"]))  # fmt: skip
        a = data["closest_approach"]
        assert (a["building"], a["kind"]) == (building, "above"), a
        assert a["distance_m"] == pytest.approx(above, abs=0.05)
        assert a["above_roof_m"] == pytest.approx(above, abs=0.05) and a["horizontal_m"] == 0
        assert a["below_d_safe"] == (above < data["d_safe_m"])
    code, out, _ = cli("check", str(log), "--plan", str(city["plan"]), "--obstacles",
                       str(city["buildings"]))  # fmt: skip
    assert code == 0
    assert "closest approach  5.00 m above the roof of tower (45 m tall) at 50.0 m" in out
    assert "closer than D_safe" in out


def test_the_closest_approach_is_where_the_track_keeps_the_rule_least(city, tmp_path) -> None:
    """The approach is the largest D_safe the flown track keeps under the planner's own rule
    (planning.clearance): just below it the track is clear, just above it not."""
    flight = straight_flight(FRAME, (118.0, -20.0), (150.0, 220.0), alt=47.0)
    log = tmp_path / "slant.tlog"
    write_tlog(log, flight)
    a = checked(str(log), "--plan", str(city["plan"]), "--obstacles",
                str(city["buildings"]))["closest_approach"]  # fmt: skip
    flown = read_flight_log(log).track
    e, n, _ = FRAME.to_enu(flown.lon, flown.lat, 0.0)
    track = np.column_stack([e, n, flown.alt])
    walls = [LocalObstacle(FRAME.geometry_to_enu(o.footprint), o.height)
             for o in read_obstacles(city["buildings"])]  # fmt: skip
    d = a["distance_m"]
    assert 0 < d < 10 and a["building"] == "tower"  # over its corner, 2 m above the roof
    assert path_violations(obstacle_set(walls, d - 0.01), track) == []
    assert path_violations(obstacle_set(walls, d + 0.01), track) != []


def test_the_roof_home_is_on_is_no_approach(city, tmp_path: Path) -> None:
    """Home on a 20 m roof (the Helsinki example's home is): the vehicle starts inside that
    footprint, below its top (heights are above home); the closest approach is the shed's
    (the nearest building left: the track's end is 89 m from it, 131 m from the tower)."""
    data = json.loads(city["buildings"].read_text())
    data["features"].append({"type": "Feature", "properties": {"name": "roof", "height": 20.0},
                             "geometry": {"type": "Polygon",
                                          "coordinates": [_ring(-10, -10, 10, 10)]}})  # fmt: skip
    buildings, log = tmp_path / "buildings.geojson", tmp_path / "low.tlog"
    buildings.write_text(json.dumps(data))
    write_tlog(log, straight_flight(FRAME, (0.0, -5.0), (0.0, 60.0), alt=10.0))
    a = checked(str(log), "--plan", str(city["plan"]), "--obstacles", str(buildings))
    assert a["closest_approach"]["building"] == "shed"
    assert a["closest_approach"]["distance_m"] == pytest.approx(math.hypot(40, 80), abs=0.05)


def test_the_climb_at_home_is_no_approach(city, tmp_path: Path) -> None:
    """Home 5 m from a 20 m building: the vertical climb there (where the user put home; the
    plan's path starts at home at its take-off altitude) is not judged; flying on north at
    30 m past the building, 10 m above its roof, is."""
    data = json.loads(city["buildings"].read_text())
    data["features"].append({"type": "Feature", "properties": {"name": "hall", "height": 20.0},
                             "geometry": {"type": "Polygon",
                                          "coordinates": [_ring(5, -5, 15, 5)]}})  # fmt: skip
    buildings, log = tmp_path / "buildings.geojson", tmp_path / "climb.tlog"
    buildings.write_text(json.dumps(data))
    xyz = np.array([[0.0, 0.0, z] for z in np.arange(0.0, 30.1, 1.0)]
                   + [[0.0, y, 30.0] for y in np.arange(1.0, 60.1, 1.0)])  # fmt: skip
    lon, lat = FRAME.surface_to_geodetic(xyz[:, 0], xyz[:, 1])
    t = 1_766_390_400.0 + np.arange(len(xyz))
    samples = np.column_stack([t, lat, lon, xyz[:, 2], np.zeros(len(xyz))])
    write_tlog(log, Flight(samples, np.zeros((0, 5)), (*HOME, 0.0)))
    a = checked(str(log), "--plan", str(city["plan"]), "--obstacles",
                str(buildings))["closest_approach"]  # fmt: skip
    assert (a["building"], a["kind"]) == ("hall", "above"), a
    assert a["distance_m"] == pytest.approx(10.0, abs=0.05) and a["horizontal_m"] > 3.0


def _without_camera(plan: Path, out: Path) -> Path:
    data = json.loads(plan.read_text())
    data.pop("mavplan")
    out.write_text(json.dumps(data))
    return out


@pytest.mark.parametrize("case", ["text", "no-position", "ulog", "missing", "no-camera",
                                  "waypoints", "bin-noise", "bin-no-position",
                                  "bad-zones"])  # fmt: skip
def test_bad_input_is_one_error_line_and_no_refly_file(city, tmp_path, case) -> None:
    mission = read_mission(city["plan"])
    log, plan = tmp_path / "flight.tlog", city["plan"]
    write_tlog(log, simulated_flight(mission, stop_at=0.5))
    if case == "text":
        log.write_text("not a log at all\n" * 50)
    elif case == "no-position":
        flight = simulated_flight(mission, stop_at=0.5)
        write_tlog(log, flight, positions=False)
    elif case == "ulog":
        log = tmp_path / "flight.ulg"
        log.write_bytes(b"ULog\x01\x12\x35")
    elif case == "missing":
        log = tmp_path / "nowhere.tlog"
    elif case == "bin-noise":  # no dataflash log: DFReader would print a line per byte
        log = tmp_path / "00000001.BIN"
        log.write_bytes(np.random.default_rng(0).bytes(20_000))
    elif case == "bin-no-position":
        log = tmp_path / "00000001.BIN"
        write_bin(log, simulated_flight(mission, stop_at=0.5), positions=False)
    elif case == "no-camera":
        plan = _without_camera(plan, tmp_path / "bare.plan")
    elif case == "bad-zones":
        data = json.loads(plan.read_text())
        data["mavplan"]["keep_out_zones"] = [{"rings": [[[60.17, 24.94]]], "height_m": 9.0}]
        plan = tmp_path / "zones.plan"
        plan.write_text(json.dumps(data))
    elif case == "waypoints":
        plan = tmp_path / "survey.waypoints"
        assert main(["plan", str(city["aoi"]), *SURVEY, "-o", str(plan), "--quiet"]) == 0
    refly = tmp_path / "refly.plan"
    code, out, err = cli("check", str(log), "--plan", str(plan), "-o", str(refly))
    assert code == 2 and out == ""
    assert err.startswith("mavplan: error: ") and err.count("\n") == 1, err
    assert not refly.exists()
    if case == "bad-zones":
        assert "'keep_out_zones'" in err


def test_refly_of_a_plan_that_climbs_needs_the_buildings_its_block_does_not_hold(
    tmp_path: Path,
) -> None:
    """The Helsinki survey climbs over Hotelli Torni, which its geofence cannot hold: a plan
    whose block holds no keep-out zones (one written before it did) needs the buildings for a
    re-fly; with them in its block (``keep_out_zones``, the tower with its height) it needs none,
    and the re-fly keeps the clearance rule from the tower."""
    plan = tmp_path / "helsinki.plan"
    assert main(["plan", *examples.HELSINKI, "-o", str(plan), "--quiet"]) == 0
    data = json.loads(plan.read_text())
    zones = data["mavplan"].pop("keep_out_zones")
    assert [z["height_m"] for z in zones] == [70.0]  # Hotelli Torni (way/123525580)
    older = tmp_path / "older.plan"
    older.write_text(json.dumps(data))
    log, refly = tmp_path / "h.tlog", tmp_path / "refly.plan"
    write_tlog(log, simulated_flight(read_mission(plan), stop_at=0.9, rate_hz=1.0))
    code, _, err = cli("check", str(log), "--plan", str(older), "-o", str(refly))
    assert code == 2 and "--obstacles" in err and not refly.exists()
    code, out, _ = cli("check", str(log), "--plan", str(older))  # the check itself needs none
    assert code == 0 and "not checked (give the buildings with --obstacles)" in out
    code, _, err = cli("check", str(log), "--plan", str(plan), "-o", str(refly))
    assert code == 0 and refly.is_file(), err
    mission = read_mission(refly)
    frame = LocalFrame(*mission.home[:2])
    walls = [LocalObstacle(frame.geometry_to_enu(o.footprint), o.height)
             for o in read_obstacles(examples.HELSINKI_BUILDINGS)]  # fmt: skip
    assert path_violations(obstacle_set(walls, 10.0), _flown_path(refly, frame)) == []


def _flown_path(plan: Path, frame: LocalFrame) -> list[tuple[float, float, float]]:
    """The path ``plan``'s items fly, ENU in ``frame`` (z above home), from the take-off height
    to the return over home (the climb and descent at home are where the user put home)."""
    points = []
    for piece in flight_pieces(read_mission(plan)):
        lat, lon, alt = np.asarray(piece.points, float).T
        e, n, _ = frame.to_enu(lon, lat, 0.0)
        points += [tuple(p) for p in np.column_stack([e, n, alt])]
    return points[1:-1]


@pytest.mark.parametrize("stop_at", [0.5, 0.8])
def test_helsinki_refly_reaches_gaps_cut_off_from_home_by_a_tower(tmp_path, stop_at) -> None:
    """Stopped past half-way, the Helsinki survey leaves its northern rows: their own margin and
    corridor to home pass Hotelli Torni (flown round at 60 m), which cuts them off; the re-fly
    flies within the survey's own flight boundary, as the survey reached them."""
    plan, log, refly = tmp_path / "h.plan", tmp_path / "h.tlog", tmp_path / "r.plan"
    assert main(["plan", *examples.HELSINKI, "-o", str(plan), "--quiet"]) == 0
    write_tlog(log, simulated_flight(read_mission(plan), stop_at=stop_at, rate_hz=1.0))
    data = checked(str(log), "--plan", str(plan), "--obstacles", str(examples.HELSINKI_BUILDINGS),
                   "-o", str(refly))  # fmt: skip
    assert refly.exists() and data["refly"]["photos"] > 0
    home = read_mission(plan).home
    frame = LocalFrame(home[0], home[1])
    gaps = frame.geometry_to_enu(shapely.union_all([shape(g["geometry"]) for g in data["gaps"]]))
    assert gaps.area > 20_000
    # The re-fly's photos cover the gaps.
    left = gaps.difference(shapely.union_all(predicted_footprints(refly, frame)))
    assert left.area <= 0.01 * gaps.area, (left.area, gaps.area)
    # Its written path keeps the clearance rule from every building and stays in the survey's
    # geofence.
    vehicle = Vehicle(d_safe=read_mission(plan).metadata["d_safe_m"])
    imaging = camera_imaging(camera_preset("sony-a6000-16mm"), 60.0)
    _, problem = local_problem(read_area(examples.MISSIONS / "helsinki_centre/aoi.geojson"),
                               read_obstacles(examples.HELSINKI_BUILDINGS), imaging, vehicle,
                               (home[0], home[1]))  # fmt: skip
    path = _flown_path(refly, frame)
    assert path_violations(obstacle_set(problem_obstacles(problem), vehicle.d_safe), path) == []
    fence = next(f for f in read_mission(plan).fence_polygons if f.inclusion)
    inside = frame.geometry_to_enu(Polygon([(lon, lat) for lat, lon in fence.vertices]))
    assert inside.buffer(0.5).covers(shapely.LineString([p[:2] for p in path]))
    # Flown, the re-fly completes the survey.
    second = tmp_path / "r.tlog"
    write_tlog(second, simulated_flight(read_mission(refly), rate_hz=1.0))
    both = checked(str(log), str(second), "--plan", str(plan))
    assert both["coverage"]["ratio"] >= 0.99 and both["gaps"] == []
    # Checked against itself, the re-fly's target is its areas' ground, reached as it was
    # planned (in the survey's boundary it records): its own flight covers it.
    alone = checked(str(second), "--plan", str(refly), "--obstacles",
                    str(examples.HELSINKI_BUILDINGS))
    assert alone["coverage"]["target_m2"] >= gaps.area
    assert alone["coverage"]["ratio"] >= 0.99 and alone["gaps"] == []


def test_preview_draws_the_flown_track_and_real_footprints(city, tmp_path: Path) -> None:
    half = simulated_flight(read_mission(city["plan"]), stop_at=0.5)
    log = tmp_path / "half.tlog"
    write_tlog(log, half)
    png, page = tmp_path / "p.png", tmp_path / "p.html"
    assert cli("preview", str(city["plan"]), "--track", str(log), "-o", str(png))[0] == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert cli("preview", str(city["plan"]), "--track", str(log), "-o", str(page))[0] == 0
    html = page.read_text()
    data = json.loads(html.split('id="mavplan-layers">')[1].split("</script>")[0])
    assert len(data["footprints"]["features"]) == len(half.photos)
    assert data["shots"]["features"][0]["properties"]["count"] == len(half.photos)
    track = data["track"]["features"][0]["geometry"]["coordinates"]
    assert len(track) > 100 and max(p[2] for p in track) == pytest.approx(40.0, abs=0.01)
    assert 'id="layer-track"' in html and 'id="layer-footprints"' in html
    # The footprints drawn are those the check measures: they cover what it says is covered.
    drawn = shapely.union_all([shape(f["geometry"]) for f in data["footprints"]["features"]])
    aoi = shape(json.loads(city["aoi"].read_text()))
    ratio = checked(str(log), "--plan", str(city["plan"]))["coverage"]["ratio"]
    assert FRAME.geometry_to_enu(aoi.intersection(drawn)).area / FRAME.geometry_to_enu(
        aoi).area == pytest.approx(ratio, abs=0.03)


def test_a_second_vehicle_on_the_link_is_not_counted(city, tmp_path: Path) -> None:
    mission = read_mission(city["plan"])
    mine, other = simulated_flight(mission, stop_at=0.6), simulated_flight(mission, stop_at=0.2)
    a, b = tmp_path / "a.tlog", tmp_path / "b.tlog"
    write_tlog(a, mine, system=1)
    write_tlog(b, other, system=2)
    both = tmp_path / "both.tlog"
    both.write_bytes(a.read_bytes() + b.read_bytes())
    data = checked(str(both), "--plan", str(city["plan"]))
    assert data["logs"][0]["system_id"] == 1
    assert data["photos"]["taken"] == len(mine.photos)


def test_coverage_of_footprints_by_area_not_raster() -> None:
    from mavplan.flightlog import ground_coverage

    c = ground_coverage(box(0, 0, 100, 10), [box(0, 0, 50, 10), box(50.4, 0, 100, 10)])
    assert c.ratio == pytest.approx(0.996)
    assert c.gaps == ()  # a 0.4 m sliver is within GNSS accuracy: not a gap


# --- A survey flown in sorties: `plan --endurance` cuts the city survey into three batteries
# (4.5 min each by the flight-time estimate, which counts PX4 turning to each next leg).
SORTIES = ["--endurance", "4.5", "--reserve", "0"]


@pytest.fixture(scope="module")
def sorties(city) -> dict:
    """The city survey as three sortie files (and as two vehicles' three), and a full flight
    of each sortie."""
    d = city["dir"] / "sorties"
    d.mkdir()
    out = d / "s.plan"
    common = [str(city["aoi"]), "--obstacles", str(city["buildings"]), *SURVEY, *SORTIES]
    assert main(["plan", *common, "-o", str(out), "--quiet"]) == 0
    files = sorted(d.glob("s-*.plan"))
    assert len(files) == 3, files
    assert main(["plan", *common, "--vehicles", "2", "-o", str(d / "v.plan"), "--quiet"]) == 0
    fleet = sorted(d.glob("v-v*-*.plan"))
    full = []
    for k, plan in enumerate(files, 1):
        full.append(d / f"full-{k}.tlog")
        write_tlog(full[-1], simulated_flight(read_mission(plan)))
    return {"dir": d, "plans": files, "fleet": fleet, "full": full}


def _enu_gaps(data: dict) -> BaseGeometry:
    return FRAME.geometry_to_enu(shapely.union_all([shape(g["geometry"]) for g in data["gaps"]]))


def test_one_sortie_is_checked_against_its_share_not_the_whole_survey(city, sorties) -> None:
    plan, log = sorties["plans"][1], sorties["full"][1]
    data = checked(str(log), "--plan", str(plan))
    planned = json.loads(cli("info", str(plan), "--json")[1])["photos"]
    assert data["scope"] == "sortie"
    assert data["photos"]["planned"] == planned == data["photos"]["taken"]
    assert data["coverage"]["ratio"] >= 0.999 and data["gaps"] == []
    # Its share: the survey's ground under its own planned photos, a part of the whole.
    whole = checked(str(log), "--plan", str(city["plan"]))
    assert whole["scope"] == "plan" and whole["coverage"]["ratio"] < 0.6
    aoi = FRAME.geometry_to_enu(shape(json.loads(city["aoi"].read_text())))
    under = aoi.intersection(shapely.union_all(predicted_footprints(plan, FRAME)))
    share = data["coverage"]["target_m2"]
    keep_out = aoi.area - whole["coverage"]["target_m2"]  # the tower's D_safe zone
    assert under.area - keep_out - 1.0 <= share <= under.area + 1.0
    assert share < 0.6 * whole["coverage"]["target_m2"]
    assert data["sorties"][0]["sortie"] == [2, 3] and data["sorties"][0]["share_m2"] == share
    code, out, _ = cli("check", str(log), "--plan", str(plan))
    assert code == 0 and "(sortie 2 of 3: its share of the survey)" in out


def test_a_half_flown_sortie_refly_images_only_its_own_gaps(city, sorties, tmp_path) -> None:
    plan = sorties["plans"][1]
    log, refly, refly_all = tmp_path / "half.tlog", tmp_path / "r.plan", tmp_path / "all.plan"
    write_tlog(log, simulated_flight(read_mission(plan), stop_at=0.5))
    data = checked(str(log), "--plan", str(plan), "-o", str(refly))
    assert 0.2 < data["coverage"]["ratio"] < 0.8
    gaps = _enu_gaps(data)
    own = shapely.union_all(predicted_footprints(plan, FRAME))
    assert gaps.difference(own).area <= 0.001 * gaps.area
    left = gaps.difference(shapely.union_all(predicted_footprints(refly, FRAME)))
    assert left.area <= 0.002 * gaps.area, (left.area, gaps.area)
    block = read_mission(refly).metadata
    assert "sortie" not in block and block["refly_of"] == plan.name
    # Against the whole plan, the other sorties' ground (not flown yet) would be re-flown too.
    whole = checked(str(log), "--plan", str(city["plan"]), "-o", str(refly_all))
    assert whole["gap_area_m2"] > 3 * data["gap_area_m2"]
    assert 0 < data["refly"]["photos"] < 0.5 * whole["refly"]["photos"]


def test_every_sortie_file_checks_the_whole_survey_from_all_photos(city, sorties, tmp_path):
    plans, full = sorties["plans"], sorties["full"]
    half, refly = tmp_path / "half-2.tlog", tmp_path / "refly.plan"
    write_tlog(half, simulated_flight(read_mission(plans[1]), stop_at=0.5))
    logs = [str(full[0]), str(half), str(full[2])]
    data = checked(*logs, "--plan", *map(str, plans), "-o", str(refly))
    again = checked(*logs, "--plan", *map(str, reversed(plans)))
    whole = checked(*logs, "--plan", str(city["plan"]))
    assert data["scope"] == again["scope"] == "survey"
    # The same target and ground covered as the unsplit plan's check of the same photos.
    for key in ("target_m2", "covered_m2"):
        assert data["coverage"][key] == pytest.approx(whole["coverage"][key], abs=1.0)
        assert again["coverage"][key] == data["coverage"][key]
    # A cut inside a sweep photographs the cut point in both sorties: one photo more per cut.
    cuts = sum(summarize(read_mission(p)).sweeps for p in plans)
    cuts -= summarize(read_mission(city["plan"])).sweeps
    planned = whole["photos"]["planned"]
    assert planned <= data["photos"]["planned"] <= planned + cuts
    assert data["coverage"]["planned_ratio"] >= 0.999
    # Each sortie's share, covered by the photos of all the logs.
    ratios = [s["ratio"] for s in data["sorties"]]
    assert [s["sortie"] for s in data["sorties"]] == [[1, 3], [2, 3], [3, 3]]
    assert ratios[0] >= 0.999 and ratios[2] >= 0.999 and ratios[1] < 0.9
    assert _enu_gaps(data).area == pytest.approx(_enu_gaps(whole).area, rel=0.01)
    # The re-fly's flight with the three: the survey is covered.
    second = tmp_path / "refly.tlog"
    write_tlog(second, simulated_flight(read_mission(refly)))
    done = checked(*logs, str(second), "--plan", *map(str, plans))
    assert done["gaps"] == [] and done["coverage"]["ratio"] >= 0.999
    code, out, _ = cli("check", *logs, "--plan", *map(str, plans))
    assert code == 0 and "(the whole survey, 3 sorties; planned 1.000)" in out
    assert "sortie 2 of 3     s-2.plan: " in out


def test_some_sortie_files_are_checked_against_their_shares(sorties) -> None:
    plans, full = sorties["plans"], sorties["full"]
    one = [checked(str(log), "--plan", str(p)) for p, log in zip(plans[:2], full[:2])]
    both = checked(*map(str, full[:2]), "--plan", *map(str, plans[:2]))
    assert both["scope"] == "sorties"
    shares = [d["coverage"]["target_m2"] for d in one]
    assert max(shares) < both["coverage"]["target_m2"] <= sum(shares)
    assert both["coverage"]["ratio"] >= 0.999
    assert both["photos"]["planned"] == sum(d["photos"]["planned"] for d in one)


def test_a_fleet_s_sortie_files_make_up_its_survey(sorties) -> None:
    fleet = [str(p) for p in sorties["fleet"]]
    assert [Path(p).name for p in fleet] == ["v-v1-1.plan", "v-v2-1.plan", "v-v2-2.plan"]
    logs = []
    for plan in fleet:
        logs.append(str(sorties["dir"] / (Path(plan).stem + ".tlog")))
        write_tlog(Path(logs[-1]), simulated_flight(read_mission(plan)))
    assert checked(*logs, "--plan", *fleet)["scope"] == "survey"
    assert checked(*logs[1:], "--plan", *fleet[1:])["scope"] == "sorties"
    code, out, _ = cli("check", logs[0], "--plan", fleet[0])
    assert code == 0 and "(vehicle 1, sortie 1 of 1: its share of the survey)" in out


@pytest.mark.parametrize("case", ["twice", "whole plan", "other survey", "two cuts"])
def test_sortie_files_of_no_one_survey_are_one_error_line(city, sorties, tmp_path, case):
    plans = [str(p) for p in sorties["plans"]]
    if case == "twice":
        copy = tmp_path / "copy.plan"
        copy.write_text(Path(plans[1]).read_text())
        plans.append(str(copy))
    elif case == "whole plan":
        plans.append(str(city["plan"]))
    elif case == "other survey":
        args = [str(city["aoi"]), *SURVEY[:-4], "--altitude", "50", *SURVEY[-2:], *SORTIES]
        assert main(["plan", *args, "-o", str(tmp_path / "o.plan"), "--quiet"]) == 0
        plans.append(str(tmp_path / "o-1.plan"))
    else:
        plans.append(str(sorties["fleet"][1]))
    refly = tmp_path / "refly.plan"
    code, out, err = cli("check", str(sorties["full"][0]), "--plan", *plans, "-o", str(refly))
    assert code == 2 and out == ""
    assert err.startswith("mavplan: error: ") and err.count("\n") == 1, err
    assert not refly.exists()


PX4 = os.environ.get("MAVPLAN_SITL_PX4")
PX4_INSTANCE = 5  # its own ports: GCS link UDP 18575, API link 14545
PX4_HOME = (60.1655, 24.9385, 10.0)


@pytest.mark.skipif(not PX4, reason="set MAVPLAN_SITL_PX4 (PX4 SIH build: directory, bin/px4 "
                    "or its .tar.gz) to check a real SITL flight")  # fmt: skip
def test_check_of_a_px4_sitl_flight_stopped_halfway(tmp_path: Path) -> None:
    """PX4 SIH flies a small survey, is sent home halfway; its own telemetry, recorded as a GCS
    records it, is checked: the photos it sent, the gaps, a re-fly plan covering them, which it
    then flies."""
    aoi, plan = tmp_path / "aoi.geojson", tmp_path / "survey.plan"
    _rectangle_aoi(aoi, PX4_HOME, (20.0, 20.0, 180.0, 130.0))
    assert main(["plan", str(aoi), "--footprint", "40", "30", "--side-overlap", "10",
                 "--front-overlap", "20", "--altitude", "30", "--home",
                 f"{PX4_HOME[0]},{PX4_HOME[1]}", "--home-alt", str(PX4_HOME[2]), "-o", str(plan),
                 "--quiet"]) == 0  # fmt: skip
    planned = json.loads(cli("info", str(plan), "--json")[1])["photos"]
    build = px4_build(PX4, tmp_path)
    half, second, refly = tmp_path / "half.tlog", tmp_path / "refly.tlog", tmp_path / "refly.plan"
    with px4_sih(build, tmp_path / "px4", PX4_INSTANCE, PX4_HOME):
        rec = Recorder(f"udpout:127.0.0.1:{18570 + PX4_INSTANCE}", half, 1 + PX4_INSTANCE)
        try:
            rec.start().quiet()
            sent = _fly(rec, plan, stop_after_photos=planned // 2)
            rec.record_to(tmp_path / "between.tlog")
            data = checked(str(half), "--plan", str(plan), "-o", str(refly))
            rec.record_to(second)
            _fly(rec, refly)
        finally:
            rec.close()
    assert data["photos"]["taken"] == sent and data["photos"]["planned"] == planned
    assert data["gaps"] and data["coverage"]["ratio"] < 0.8
    frame = LocalFrame(*PX4_HOME[:2])
    gaps = frame.geometry_to_enu(shapely.union_all([shape(g["geometry"]) for g in data["gaps"]]))
    left = gaps.difference(shapely.union_all(predicted_footprints(refly, frame)))
    assert left.area <= 0.002 * gaps.area, (left.area, gaps.area)
    both = checked(str(half), str(second), "--plan", str(plan))
    # Together they image what the half flight missed; what is left is where the vehicle was
    # still turning (yawing) while it took a sweep's first or last photo.
    assert both["coverage"]["ratio"] >= 0.97
    assert both["gap_area_m2"] <= 0.25 * data["gap_area_m2"]


def _fly(rec: Recorder, plan: Path, stop_after_photos: int | None = None) -> int:
    """Upload ``plan`` (mavplan upload on the API link), fly it in AUTO.MISSION, send the vehicle
    home (RTL) after ``stop_after_photos`` photos; wait until it has landed and disarmed.
    Returns the photos the vehicle reported."""
    url = f"udpin://0.0.0.0:{14540 + PX4_INSTANCE}"
    rec.wait(lambda: rec.home, 60, "a home position")
    assert main(["upload", str(plan), "--connect", url, "--no-fence", "--timeout", "60",
                 "--quiet"]) == 0  # fmt: skip
    before = len(rec.photos)
    deadline = time.monotonic() + 60
    while not rec.armed and time.monotonic() < deadline:
        rec.command(176, 1, 4, 4)  # MAV_CMD_DO_SET_MODE: custom, AUTO, MISSION
        rec.command(400, 1)  # arm
        time.sleep(1.0)
    assert rec.armed, f"PX4 did not arm: {rec.texts[-5:]}"
    if stop_after_photos is not None:
        rec.wait(lambda: len(rec.photos) - before >= stop_after_photos, 240, "half the photos")
        rec.command(20)  # MAV_CMD_NAV_RETURN_TO_LAUNCH
    rec.wait(lambda: not rec.armed, 300, "landed and disarmed")
    time.sleep(0.5)
    return len(rec.photos) - before


COPTER = os.environ.get("MAVPLAN_SITL_ARDUCOPTER")
COPTER_INSTANCE = 5  # -I5: MAVLink on TCP 5810


@pytest.mark.skipif(not COPTER, reason="set MAVPLAN_SITL_ARDUCOPTER=/path/to/arducopter to check "
                    "a real SITL flight")  # fmt: skip
def test_check_of_an_arducopter_sitl_flight_stopped_halfway(tmp_path: Path) -> None:
    """ArduCopter SITL flies a small survey and is sent home (RTL) after half its photos; its
    telemetry log and its own dataflash log are checked: both count the photos it sent (the
    camera goes on triggering by distance on the way home) and find the same gaps, and the
    re-fly plan covers them."""
    aoi, plan = tmp_path / "aoi.geojson", tmp_path / "survey.plan"
    _rectangle_aoi(aoi, PX4_HOME, (20.0, 20.0, 180.0, 130.0))
    assert main(["plan", str(aoi), "--footprint", "40", "30", "--side-overlap", "10",
                 "--front-overlap", "20", "--altitude", "30", "--firmware", "ardupilot",
                 "--home", f"{PX4_HOME[0]},{PX4_HOME[1]}", "--home-alt", str(PX4_HOME[2]),
                 "-o", str(plan), "--quiet"]) == 0  # fmt: skip
    planned = json.loads(cli("info", str(plan), "--json")[1])["photos"]
    tlog, run = tmp_path / "flight.tlog", tmp_path / "copter"
    with arducopter(COPTER, run, COPTER_INSTANCE, PX4_HOME):
        rec = Recorder(f"tcp:127.0.0.1:{5760 + 10 * COPTER_INSTANCE}", tlog, 1)
        try:
            rec.start().stream(33, 5)  # GLOBAL_POSITION_INT at 5 Hz: ArduPilot sends on request
            items = vehicle_items(read_mission(plan), "ardupilot")
            deadline = time.monotonic() + 60
            while True:  # MAV_MISSION_NO_SPACE until the vehicle has a home (item 0)
                try:
                    rec.upload(items)
                    break
                except RuntimeError:
                    if time.monotonic() > deadline:
                        raise
                    time.sleep(1.0)
            # Armed on the ground, a copter disarms after DISARM_DELAY (sim time: a wall second
            # is many at speedup), so the mission starts at once, again after any disarm.
            deadline = time.monotonic() + 120
            while rec.feedback == 0 and time.monotonic() < deadline:
                if not rec.armed:  # the EKF must settle first
                    rec.command(176, 1, 4)  # GUIDED
                    rec.command(400, 1)  # arm
                    time.sleep(0.2)
                    if rec.armed:
                        rec.command(300)  # MAV_CMD_MISSION_START
                time.sleep(0.2)
            assert rec.feedback > 0, f"ArduCopter did not start the survey: {rec.texts[-8:]}"
            rec.wait(lambda: rec.feedback >= planned // 2, 240, "half the photos")
            rec.command(20)  # MAV_CMD_NAV_RETURN_TO_LAUNCH
            rec.wait(lambda: not rec.armed, 240, "landed and disarmed")
            time.sleep(1.0)
            sent = rec.feedback
        finally:
            rec.close()
    dataflash = sorted(run.glob("logs/*.BIN"))[-1]
    refly = tmp_path / "refly.plan"
    a = checked(str(tlog), "--plan", str(plan), "-o", str(refly))
    b = checked(str(dataflash), "--plan", str(plan))
    assert a["photos"]["taken"] == b["photos"]["taken"] == sent >= planned // 2
    assert (a["logs"][0]["photo_message"], b["logs"][0]["photo_message"]) == ("CAMERA_FEEDBACK",
                                                                              "CAM")  # fmt: skip
    assert b["coverage"]["ratio"] == pytest.approx(a["coverage"]["ratio"], abs=0.01)
    assert a["gaps"] and a["coverage"]["ratio"] < 0.9
    frame = LocalFrame(*PX4_HOME[:2])
    gaps = frame.geometry_to_enu(shapely.union_all([shape(g["geometry"]) for g in a["gaps"]]))
    left = gaps.difference(shapely.union_all(predicted_footprints(refly, frame)))
    assert left.area <= 0.002 * gaps.area, (left.area, gaps.area)


def _rectangle_aoi(path: Path, home, box_m) -> None:
    """A rectangle (x0, y0, x1, y1 metres east / north of ``home``) as a GeoJSON AOI."""
    frame = LocalFrame(*home[:2])
    x0, y0, x1, y1 = box_m
    lon, lat = frame.surface_to_geodetic(np.array([x0, x1, x1, x0, x0]),
                                         np.array([y0, y0, y1, y1, y0]))  # fmt: skip
    path.write_text(json.dumps({"type": "Polygon",
                                "coordinates": [[[a, b] for a, b in zip(lon, lat)]]}))  # fmt: skip


def test_a_recorded_px4_flight_is_judged_by_the_planners_clearance_rule() -> None:
    """``missions/flown_block/full.tlog`` (PX4 SIH's own telemetry): its closest approach is
    beside the 50 m tower (it flies round it at 30 m), not above the 12 m hall it flies over
    (18 m above that roof), and it is the largest D_safe the track keeps under the planner's
    rule."""
    block = examples.MISSIONS / "flown_block"
    log, buildings = block / "full.tlog", block / "buildings.geojson"
    data = checked(str(log), "--plan", str(block / "survey.plan"), "--obstacles", str(buildings))
    a = data["closest_approach"]
    assert (a["building"], a["kind"]) == ("tower", "beside") and a["below_d_safe"], a
    flown = read_flight_log(log).track
    frame = LocalFrame(*read_mission(block / "survey.plan").home[:2])
    e, n, _ = frame.to_enu(flown.lon, flown.lat, 0.0)
    walls = [LocalObstacle(frame.geometry_to_enu(o.footprint), o.height)
             for o in read_obstacles(buildings)]  # fmt: skip
    airborne = np.column_stack([e, n, flown.alt])[flown.alt > 1.0]
    assert path_violations(obstacle_set(walls, a["distance_m"] - 0.01), airborne) == []
    assert path_violations(obstacle_set(walls, a["distance_m"] + 0.01), airborne) != []


@pytest.fixture(scope="module")
def round_towers(tmp_path_factory) -> dict[str, Path]:
    """A 300 × 200 m block with ten round 60 m towers (32 vertices each, flown round at 40 m),
    planned for PX4: their keep-outs do not fit its 64-item fence store, so the plan's geofence
    holds them enlarged (fewer vertices, :mod:`mavplan.mission.fence`)."""
    d = tmp_path_factory.mktemp("towers")
    aoi, buildings, plan = d / "aoi.geojson", d / "towers.geojson", d / "towers.plan"
    aoi.write_text(json.dumps({"type": "Polygon", "coordinates": [_ring(0, 0, 300, 200)]}))
    features = []
    centres = [(x, y) for y in (50.0, 150.0) for x in (30.0, 90.0, 150.0, 210.0, 270.0)]
    for k, (x, y) in enumerate(centres):
        ring = np.asarray(shapely.Point(x, y).buffer(12.0, quad_segs=8).exterior.coords)
        lon, lat = FRAME.surface_to_geodetic(ring[:, 0], ring[:, 1])
        features.append({"type": "Feature", "properties": {"name": f"tower {k + 1}", "height": 60},
                         "geometry": {"type": "Polygon",
                                      "coordinates": [np.column_stack([lon, lat]).tolist()]}})
    buildings.write_text(json.dumps({"type": "FeatureCollection", "features": features}))
    assert main(["plan", str(aoi), "--obstacles", str(buildings), *SURVEY, "--firmware", "px4",
                 "-o", str(plan), "--quiet"]) == 0  # fmt: skip
    return {"dir": d, "buildings": buildings, "plan": plan}


def test_the_fence_keep_outs_hold_the_towers_whole(round_towers) -> None:
    """Enlarged to fit the fence store or not, the keep-outs of the plan's geofence cover every
    tower they fence off: the vehicle's fence never lets it into a building's corner."""
    data = json.loads(round_towers["plan"].read_text())
    keep_outs = [p["polygon"] for p in data["geoFence"]["polygons"] if not p["inclusion"]]
    fence = shapely.union_all([FRAME.geometry_to_enu(Polygon([(lon, lat) for lat, lon in ring]))
                               for ring in keep_outs])  # fmt: skip
    towers = [FRAME.geometry_to_enu(shape(f["geometry"]))
              for f in json.loads(round_towers["buildings"].read_text())["features"]]
    fenced = [t for t in towers if t.intersects(fence)]
    assert len(fenced) >= 5
    assert all(fence.buffer(1e-6).covers(t) for t in fenced)


def _fence_not_zones_m2(plan: Path) -> float:
    """m² of ground the geofence's keep-outs and the block's keep-out zones disagree on."""
    data = json.loads(plan.read_text())

    def union(rings) -> BaseGeometry:
        return shapely.union_all([FRAME.geometry_to_enu(Polygon([(lon, lat) for lat, lon in r]))
                                  for r in rings])  # fmt: skip

    zones = union(z["rings"][0] for z in data["mavplan"]["keep_out_zones"])
    fence = union(p["polygon"] for p in data["geoFence"]["polygons"] if not p["inclusion"])
    return float(shapely.symmetric_difference(zones, fence).area)


def test_check_and_refly_keep_out_of_the_plans_own_zones_not_its_simplified_fence(
    round_towers, tmp_path: Path
) -> None:
    """The towers' geofence keep-outs are reshaped to fit PX4's store (hexagons); check and its
    re-fly read the towers as planned from the plan's block (``keep_out_zones``): the ground to
    image, the gaps and the re-fly are those of a check given the towers themselves, and not
    those of the fence's (a plan without the zones in its block)."""
    plan, buildings = round_towers["plan"], round_towers["buildings"]
    assert _fence_not_zones_m2(plan) > 100  # the fence's keep-outs are not the towers
    data = json.loads(plan.read_text())
    data["mavplan"].pop("keep_out_zones")
    older = tmp_path / "older.plan"
    older.write_text(json.dumps(data))
    log = tmp_path / "half.tlog"
    write_tlog(log, simulated_flight(read_mission(plan), stop_at=0.5))
    runs = {}
    for name, p, extra in (("zones", plan, ()), ("towers", plan, ("--obstacles", str(buildings))),
                           ("fence", older, ())):  # fmt: skip
        runs[name] = checked(str(log), "--plan", str(p), "-o", str(tmp_path / f"{name}.plan"),
                             *extra)  # fmt: skip
    zones, towers, fence = runs["zones"], runs["towers"], runs["fence"]
    assert zones["coverage"]["target"] == "reachable AOI (the plan's keep-out zones)"
    for key in ("target_m2", "covered_m2"):
        assert zones["coverage"][key] == pytest.approx(towers["coverage"][key], abs=2.0)
        assert fence["coverage"][key] != pytest.approx(zones["coverage"][key], abs=20)
    assert zones["gap_area_m2"] == pytest.approx(towers["gap_area_m2"], abs=2.0)
    # The re-fly images the same gaps as fully (its path may differ: the check given the towers
    # plans round each of them twice, as a zone and as a building).
    assert zones["refly"]["photos"] == towers["refly"]["photos"]
    assert zones["refly"]["gap_coverage"] == towers["refly"]["gap_coverage"]
    # The whole flight: the ground covered is the plan's own measure.
    full = tmp_path / "full.tlog"
    write_tlog(full, simulated_flight(read_mission(plan)))
    whole = checked(str(full), "--plan", str(plan))
    assert whole["coverage"]["target_m2"] == zones["coverage"]["target_m2"]
    assert whole["coverage"]["ratio"] == pytest.approx(whole["coverage"]["planned_ratio"],
                                                       abs=0.005)  # fmt: skip
