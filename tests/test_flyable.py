"""The plan is what the vehicle can fly (issue 15, item 2): waypoint spacing against the
autopilot's acceptance radius, climbs and descents at the vehicle's rates, a tracking margin in
the clearance budget, and fixed-wing turns checked as flown.

Plans are made through the public pipeline on the benchmarks' seeded dense city maps
(``benchmarks/maps.py``), placed on the globe, and the written missions are checked.
"""

from __future__ import annotations

import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import LineString, Point, box

from mavplan.camera import footprint_imaging
from mavplan.cli import main
from mavplan.formats import read_mission, write_mission
from mavplan.geodesy import LocalFrame
from mavplan.metrics import polyline
from mavplan.mission.items import DO_SET_CAM_TRIGG_DIST
from mavplan.model import Area, Leg, Obstacle, Vehicle
from mavplan.pipeline import plan_survey
from mavplan.planning.clearance import obstacle_set, path_violations, problem_obstacles
from mavplan.planning.flown import flown_profile, flown_track, slopes, turn_anticipation
from mavplan.planning.free_space import extract_free_space
from mavplan.planning.problem import LocalObstacle, Problem
from mavplan.planning.turns import flown_breaches, flown_rule, unflyable
from mavplan.planning.waypoint_graph import (
    DubinsConnections,
    WaypointGraph,
    free_space,
    graph_context,
    plan_connection,
)

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
from maps import home_of, random_city, table1_map  # noqa: E402

FRAME = LocalFrame(60.17, 24.94)
MULTIROTORS = [Vehicle(firmware="px4"), Vehicle(firmware="ardupilot")]
PLANES = [Vehicle("fixedwing", 22.0, 50.0, firmware=f) for f in ("px4", "ardupilot")]


def dense_survey(vehicle: Vehicle, seed: int = 0, altitude: float = 60.0, size=(500, 600)):
    """A survey of a Table 1 map at high density (20 % of the ground under buildings of
    10-300 m, most of them above the survey altitude), placed at 60.17 N, 24.94 E."""
    area, buildings = table1_map(*size, 300.0, "high", seed)
    aoi = Area(FRAME.geometry_to_lonlat(area))
    obstacles = [Obstacle(FRAME.geometry_to_lonlat(b.footprint), b.height, b.name)
                 for b in buildings]  # fmt: skip
    lon, lat = FRAME.surface_to_geodetic(*home_of(area))
    return plan_survey(aoi, obstacles, footprint_imaging(40, 30, altitude, 20, 70), vehicle,
                       home=(float(lat), float(lon)))  # fmt: skip


def positions(mission, frame) -> np.ndarray:
    """(n, 3) local positions (east, north, altitude) of a mission's positional items."""
    items = [it for it in mission.items if it.is_positional]
    e, n, _ = frame.to_enu([it.lon for it in items], [it.lat for it in items], 0.0)
    return np.column_stack([e, n, [it.alt for it in items]])


def close_items(mission, frame, radius: float, sweeps: bool = True) -> list[tuple[int, float]]:
    """Consecutive positional items closer than ``radius`` horizontally (a climb or descent in
    place, at one position, is not a pair: it has no horizontal distance). ``sweeps=False``
    leaves out the pairs that are a sweep (the camera started between them)."""
    step = np.hypot(*np.diff(positions(mission, frame)[:, :2], axis=0).T)
    started, k = set(), -1
    for it in mission.items:
        if it.is_positional:
            k += 1
        elif it.command == DO_SET_CAM_TRIGG_DIST and it.params[0] > 0:
            started.add(k)
    return [(i, float(d)) for i, d in enumerate(step)
            if 1e-3 < d < radius - 1e-3 and (sweeps or i not in started)]  # fmt: skip


def clearance_violations(survey) -> list:
    obstacles = obstacle_set(survey.problem.obstacles, survey.problem.vehicle.d_safe)
    return path_violations(obstacles, polyline(survey.plan))


@pytest.mark.parametrize("vehicle", MULTIROTORS + PLANES, ids=lambda v: f"{v.firmware}-{v.kind}")
@pytest.mark.parametrize("seed", [0, 1])
def test_no_waypoint_is_within_the_acceptance_radius_of_the_one_before(vehicle, seed, tmp_path):
    """PX4 flew away after a waypoint 4 m past a sweep end: every mission written (.plan) and
    read back keeps its consecutive waypoints the autopilot's acceptance radius apart (PX4
    copter 5 m: its trajectory's look-ahead; ArduCopter 2 m: WPNAV_RADIUS; fixed wing 10 m,
    PX4's NAV_ACC_RAD), and the path stays clear."""
    # The plan as fitted (its coverage is the claim here): re-planning a fixed wing's turns may
    # give up some ground (tested below).
    survey = dense_survey(replace(vehicle, flown_turns="report"), seed)
    radius = vehicle.waypoint_spacing
    assert radius == {"multirotor": {"px4": 5.0, "ardupilot": 2.0}, "fixedwing": {"px4": 10.0,
                      "ardupilot": 10.0}}[vehicle.kind][vehicle.firmware]  # fmt: skip
    out = tmp_path / "survey.plan"
    write_mission(out, survey.mission)
    written = read_mission(out)
    assert written.firmware == vehicle.firmware
    # A fixed wing's short sweep that cannot be lengthened stays (the photos need its ends;
    # the autopilot counts its end reached at once and flies on, as the check as flown models).
    assert close_items(written, survey.frame, radius, sweeps=not vehicle.is_fixed_wing) == []
    assert clearance_violations(survey) == []
    assert survey.metrics.free_space_coverage >= 0.999


def test_acceptance_radius_option_spaces_the_written_waypoints(tmp_path):
    """``--acceptance-radius`` overrides the autopilot's default; the file written keeps it."""
    area, buildings = table1_map(500, 600, 300.0, "high", 2)
    aoi = tmp_path / "aoi.geojson"
    obstacles = tmp_path / "buildings.geojson"
    _write_geojson(aoi, [FRAME.geometry_to_lonlat(area)], [{}])
    _write_geojson(obstacles, [FRAME.geometry_to_lonlat(b.footprint) for b in buildings],
                   [{"height": b.height} for b in buildings])  # fmt: skip
    out = tmp_path / "out.plan"
    args = ["plan", str(aoi), "--obstacles", str(obstacles), "--footprint", "40", "30",
            "--altitude", "60", "--side-overlap", "20", "-o", str(out), "--quiet"]  # fmt: skip
    assert main([*args, "--firmware", "ardupilot"]) == 0
    frame = LocalFrame(*_centre(out))
    default = read_mission(out)
    assert close_items(default, frame, 2.0) == []
    assert close_items(default, frame, 8.0) != []  # the dense map has closer ones
    assert main([*args, "--firmware", "ardupilot", "--acceptance-radius", "8"]) == 0
    assert close_items(read_mission(out), frame, 8.0) == []


def _centre(path: Path) -> tuple[float, float]:
    mission = read_mission(path)
    return mission.home[0], mission.home[1]


def _write_geojson(path: Path, polygons, properties) -> None:
    import json

    from shapely.geometry import mapping

    features = [{"type": "Feature", "geometry": mapping(p), "properties": props}
                for p, props in zip(polygons, properties)]  # fmt: skip
    path.write_text(json.dumps({"type": "FeatureCollection", "features": features}))


# --- climbs and descents at the vehicle's rates ----------------------------------------------


def low_city_survey(vehicle: Vehicle, seed: int = 0):
    """30 blocks of 55-100 m at a 60 m survey: most above flight level and low enough to climb
    over (H_max 150 m), placed at 60.17 N, 24.94 E."""
    area, buildings = random_city(600, 500, 30, side=(30, 90), heights=(55, 100), seed=seed)
    aoi = Area(FRAME.geometry_to_lonlat(area))
    obstacles = [Obstacle(FRAME.geometry_to_lonlat(b.footprint), b.height, b.name)
                 for b in buildings]  # fmt: skip
    lon, lat = FRAME.surface_to_geodetic(*home_of(area))
    return plan_survey(aoi, obstacles, footprint_imaging(40, 30, 60, 20, 70), vehicle,
                       home=(float(lat), float(lon)))  # fmt: skip


def steep_legs(mission, frame, vehicle: Vehicle, tol: float = 1e-6) -> tuple[list[int], list[int]]:
    """Consecutive positional items climbing or sinking faster than ``vehicle`` does at cruise
    speed (by more than ``tol`` metres), and those that climb or descend in place (no
    horizontal distance)."""
    p = positions(mission, frame)
    run = np.hypot(*np.diff(p[:, :2], axis=0).T)
    rise = np.diff(p[:, 2])
    climb, sink = slopes(vehicle)
    moving = run > 1e-3
    steep = moving & ((rise > climb * run + tol) | (-rise > sink * run + tol))
    in_place = ~moving & (np.abs(rise) > 1e-3)
    return np.flatnonzero(steep).tolist(), np.flatnonzero(in_place).tolist()


def flown_violations(survey) -> list:
    vehicle = survey.problem.vehicle
    flown = flown_profile(polyline(survey.plan), *slopes(vehicle), not vehicle.is_fixed_wing)
    return path_violations(obstacle_set(survey.problem.obstacles, vehicle.d_safe), flown)


SLOW_CLIMBER = Vehicle(climb_rate=1.0, sink_rate=0.5)


@pytest.mark.parametrize("vehicle", [*MULTIROTORS, SLOW_CLIMBER], ids=["px4", "ardupilot", "slow"])
def test_climbs_over_buildings_are_flown_at_the_vehicles_rates(vehicle):
    """No leg climbs or sinks faster than the vehicle does at cruise speed (ArduCopter
    WPNAV_SPEED_UP/DN 2.5/1.5 m/s, PX4 MPC_Z_V_AUTO_UP/DN 3/1.5 m/s, or --climb-rate /
    --sink-rate); where the slope does not fit before the building, a multirotor climbs in place.
    The path as flown at those rates is clear, and the climbs are there to be checked."""
    survey = low_city_survey(vehicle)
    steep, in_place = steep_legs(survey.mission, survey.frame, vehicle)
    assert steep == []
    assert in_place  # sweeps end at the walls: no room for a slanted climb before them
    assert flown_violations(survey) == []
    assert close_items(survey.mission, survey.frame, vehicle.limits.acceptance_radius) == []


def test_the_check_flies_a_climb_at_the_vehicles_rate_not_as_a_step():
    """The clearance check follows the altitude the vehicle can fly: a leg that climbs 20 m over
    5 m before a block is flown below the block's top + D_safe at its zone, so it is caught,
    though the planned polyline itself is clear."""
    block = LocalObstacle(box(20, -50, 60, 50), 70.0, "block")
    rule = obstacle_set([block], 10.0)
    planned = [(0.0, 0.0, 60.0), (5.0, 0.0, 80.5), (80.0, 0.0, 80.5), (120.0, 0.0, 60.0)]
    assert path_violations(rule, planned) == []
    flown = flown_profile(planned, *slopes(Vehicle()), in_place=True)
    assert [v.obstacle for v in path_violations(rule, flown)] == [0]
    # The same climb in place (a multirotor's way) is clear as flown.
    in_place = [(0.0, 0.0, 60.0), (0.0, 0.0, 80.5), (80.0, 0.0, 80.5), (120.0, 0.0, 60.0)]
    assert path_violations(rule, flown_profile(in_place, *slopes(Vehicle()), True)) == []


def test_a_fixed_wing_climbs_over_only_where_its_climb_fits_before_the_building():
    """ArduPlane climbs at TECS_CLMB_MAX 5 m/s and sinks at TECS_SINK_MIN 2 m/s: at 22 m/s a
    20.5 m climb over a 70 m block needs 90 m before the block's D_safe zone and 226 m after it
    to come down. From 139 m away it climbs over on legs of those slopes at most; from 69 m away
    it cannot (a multirotor climbs in place there)."""
    plane = Vehicle("fixedwing", 22.0, 50.0, firmware="ardupilot")
    block = LocalObstacle(box(250, 20, 350, 380), 70.0)

    def connect(vehicle, x0):
        img = footprint_imaging(40, 30, 60.0, 20, 70)
        problem = Problem(box(0, 0, 800, 400), (block,), (0.0, 0.0), img, vehicle)
        model = extract_free_space(problem)
        rule = obstacle_set(problem_obstacles(problem), vehicle.d_safe)
        ctx = graph_context(problem, free_space(model.flight), rule, model)
        return plan_connection(ctx, (x0, 200.0, 60.0), (700.0, 200.0, 60.0))

    far = connect(plane, 100.0)
    assert far.option == "top"
    climb, sink = slopes(plane)
    for p, q in zip(far.points, far.points[1:]):
        run = math.dist(p[:2], q[:2])
        assert run > 0  # nothing in place
        assert -sink * run - 1e-9 <= q[2] - p[2] <= climb * run + 1e-9
    assert "top" not in dict(connect(plane, 170.0).candidates)
    assert "top" in dict(connect(Vehicle(), 170.0).candidates)


# --- fixed-wing turns as flown ---------------------------------------------------------------


def _closest_to(track: np.ndarray, x: float, y: float) -> float:
    return float(np.min(np.hypot(track[:, 0] - x, track[:, 1] - y)))


def test_a_fixed_wing_turn_starts_at_the_turn_anticipation_distance_and_cuts_the_corner():
    """At a 90° corner a plane of 50 m turn radius that turns 50 m before it flies the tangent
    fillet, R(√2 − 1) = 20.7 m inside the corner; ArduPlane's default turn distance at 22 m/s
    (min(WP_RADIUS 90 m, L1 distance 89.3 m)) turns 39 m earlier and passes 52 m inside it,
    ending on a line parallel to the next leg and closing onto it. A straight path is flown as
    planned."""
    corner = [(0.0, 0.0, 80.0), (300.0, 0.0, 80.0), (300.0, 300.0, 80.0)]
    fillet = Vehicle("fixedwing", 22.0, 50.0, firmware="ardupilot", acceptance_radius=50.0)
    track, owner = flown_track(corner, fillet)
    assert _closest_to(track, 300, 0) == pytest.approx(50 * (math.sqrt(2) - 1), abs=0.1)
    assert track[-1].tolist() == [300.0, 300.0, 80.0]
    assert set(owner.tolist()) == {1, 2}
    plane = Vehicle("fixedwing", 22.0, 50.0, firmware="ardupilot")
    assert plane.limits.acceptance_radius == pytest.approx(17 * 0.75 * 22 / math.pi)
    early = flown_track(corner, plane)[0]
    assert _closest_to(early, 300, 0) == pytest.approx(math.hypot(89.27, 50) - 50, abs=0.2)
    straight = [(0.0, 0.0, 80.0), (100.0, 0.0, 80.0), (300.0, 0.0, 80.0)]
    assert np.allclose(flown_track(straight, plane)[0][:, 1], 0.0)


def test_a_fixed_wing_gentle_turn_is_anticipated_in_proportion_to_its_angle():
    """ArduPlane scales the turn distance by min(θ, 90°) / 90°: a 30° bend is turned at a
    third of the 90° distance; both turns of a zigzag are flown and the climb between them is
    at the plane's climb rate."""
    plane = Vehicle("fixedwing", 22.0, 50.0, firmware="ardupilot", acceptance_radius=60.0)
    assert turn_anticipation(plane, 30.0) == pytest.approx(20.0)
    assert turn_anticipation(plane, 150.0) == pytest.approx(60.0)
    zig = [(0.0, 0.0, 80.0), (300.0, 0.0, 80.0), (600.0, 300.0 * math.tan(math.radians(30)), 120.0)]
    track, _ = flown_track(zig, plane)
    first_off = next(i for i, p in enumerate(track) if abs(p[1]) > 1e-9)
    assert track[first_off - 1][0] == pytest.approx(280.0)
    rise = np.diff(track[:, 2])
    run = np.hypot(*np.diff(track[:, :2], axis=0).T)
    assert np.all(rise <= slopes(plane)[0] * run + 1e-9)


def test_a_dense_city_fixed_wing_survey_flies_closer_to_buildings_than_planned():
    """The clearance check on paper (the polyline) passes a dense-city fixed-wing survey at
    80 m as fitted (``--flown-turns report``); flown with ArduPlane's turns it enters D_safe
    zones: the check as flown is what finds it (issue 15: 13 buildings entered in SITL)."""
    plane = Vehicle("fixedwing", 22.0, 50.0, firmware="ardupilot", flown_turns="report")
    survey = dense_survey(plane, 0, altitude=80.0)
    assert clearance_violations(survey) == []
    metres, entered = flown_breaches(survey.problem, survey.plan.legs, plane.d_safe)
    assert metres > 0 and entered > 0
    assert unflyable(survey.problem, survey.plan.legs)


# --- climb and sink rates through the CLI ----------------------------------------------------


@pytest.mark.parametrize(
    ("options", "rates"),
    [
        (["--firmware", "ardupilot"], (2.5, 1.5)),  # WPNAV_SPEED_UP / _DN
        (["--firmware", "px4"], (3.0, 1.5)),  # MPC_Z_V_AUTO_UP / _DN
        # (the fixed wing's turns are not re-planned as flown: among these buildings above
        # flight level it would drop every sweep)
        (["--firmware", "ardupilot", "--vehicle", "fixedwing", "--flown-turns", "report"],
         (5.0, 2.0)),  # TECS
        (["--firmware", "px4", "--vehicle", "fixedwing", "--flown-turns", "report"],
         (3.0, 2.0)),  # FW_T_*_R_SP
        (["--firmware", "ardupilot", "--climb-rate", "1", "--sink-rate", "0.5"], (1.0, 0.5)),
    ],
)
def test_climb_and_sink_rates_default_to_the_autopilots_and_go_into_the_plan(
    tmp_path, capsys, options, rates
):
    """`mavplan plan` writes the climb and sink rates it planned with (the autopilot's defaults
    per vehicle type, or --climb-rate / --sink-rate) into the plan, `mavplan info` shows them,
    and no leg of the mission climbs or sinks faster than them at cruise speed."""
    area, buildings = random_city(600, 500, 30, side=(30, 90), heights=(55, 100), seed=0)
    aoi, obstacles = tmp_path / "aoi.geojson", tmp_path / "b.geojson"
    _write_geojson(aoi, [FRAME.geometry_to_lonlat(area)], [{}])
    _write_geojson(obstacles, [FRAME.geometry_to_lonlat(b.footprint) for b in buildings],
                   [{"height": b.height} for b in buildings])  # fmt: skip
    out = tmp_path / "out.plan"
    assert main(["plan", str(aoi), "--obstacles", str(obstacles), "--footprint", "40", "30",
                 "--altitude", "60", "--side-overlap", "20", "-o", str(out), "--quiet",
                 *options]) == 0  # fmt: skip
    mission = read_mission(out)
    meta = mission.metadata
    assert (meta["climb_rate_mps"], meta["sink_rate_mps"]) == rates
    capsys.readouterr()
    assert main(["info", str(out)]) == 0
    assert f"{rates[0]:g} / {rates[1]:g} m/s" in capsys.readouterr().out
    speed = mission.cruise_speed if "fixedwing" in options else mission.hover_speed
    vehicle = Vehicle(climb_rate=rates[0], sink_rate=rates[1], cruise_speed=speed)
    frame = LocalFrame(mission.home[0], mission.home[1])
    # Read back from the file: positions rounded to 1e-7° (~1 cm).
    steep, _ = steep_legs(mission, frame, vehicle, tol=0.01)
    assert steep == []


# --- fixed-wing turns re-planned as flown -------------------------------------------------------


def _plane_plan(tmp_path, density: str, turns: str, capsys) -> tuple[dict, str]:
    """`mavplan plan` of a Table 1 map (seed 0) for an ArduPlane at 80 m with ``--flown-turns
    turns``: the written plan's ``flown`` figures and the warnings printed."""
    area, buildings = table1_map(500, 600, 300.0, density, 0)
    aoi, obstacles = tmp_path / "aoi.geojson", tmp_path / "b.geojson"
    _write_geojson(aoi, [FRAME.geometry_to_lonlat(area)], [{}])
    _write_geojson(obstacles, [FRAME.geometry_to_lonlat(b.footprint) for b in buildings],
                   [{"height": b.height} for b in buildings])  # fmt: skip
    out = tmp_path / f"{turns}.plan"
    capsys.readouterr()
    assert main(["plan", str(aoi), "--obstacles", str(obstacles), "--footprint", "60", "45",
                 "--altitude", "80", "--side-overlap", "20", "--vehicle", "fixedwing",
                 "--speed", "22", "--firmware", "ardupilot", "--flown-turns", turns,
                 "-o", str(out), "--quiet"]) == 0  # fmt: skip
    return read_mission(out).metadata, capsys.readouterr().err


def test_a_fixed_wing_plan_reports_where_its_turns_as_flown_enter_d_safe(tmp_path, capsys):
    """By default a fixed-wing plan over a city with buildings above flight level is kept and
    its breaches as flown are reported: metres, buildings, where (lat, lon), and a warning."""
    meta, err = _plane_plan(tmp_path, "low", "report", capsys)
    flown = meta["flown"]
    assert flown["breach_m"] > 0 and flown["buildings"] > 0
    assert len(flown["at"]) == flown["unflyable_connections"] > 0
    lat, lon = flown["at"][0]
    assert abs(lat - 60.17) < 0.01 and abs(lon - 24.94) < 0.02
    assert flown["sweeps_dropped"] == 0
    assert "within D_safe" in err and "--flown-turns replan" in err


def test_replanning_turns_as_flown_never_flies_closer_and_says_what_went_dark(tmp_path, capsys):
    """``--flown-turns replan`` (the default) flies Dubins connections, pulls back or drops
    sweeps whose turns enter D_safe: within 0.5 % of the target when it can, beyond it when it
    must, and then the warning names the share of the target that went dark and the fix. On a
    city with a few buildings above flight level its flown track keeps D_safe all the way,
    where the plan as fitted does not."""
    before, _ = _plane_plan(tmp_path, "low", "report", capsys)
    after, err = _plane_plan(tmp_path, "low", "replan", capsys)
    assert before["flown"]["breach_m"] > 0
    assert after["flown"]["flown_turns"] == "replan"
    assert after["flown"]["breach_m"] == 0 and after["flown"]["unflyable_connections"] == 0
    dark = after["flown"]["replan_dark_share"]
    assert after["flown"]["beyond_budget"] == (dark > 0.005)
    if dark > 0.005:
        assert f"{100 * dark:.1f} % of the target went dark" in err and "fly higher" in err
    else:
        assert after["ground_coverage"] >= before["ground_coverage"] - 0.005 - 1e-4


def test_a_dense_city_no_fixed_wing_can_fly_as_flown_fails_with_one_line_and_no_file(
    tmp_path, capsys
):
    """At 80 m over the dense city every sweep end is against walls of buildings above flight
    level, 50-100 m apart, with no room for the turns of a 50 m radius: re-planned until it is
    flyable as flown, no sweep is left, and `mavplan plan` fails with one line naming the fix,
    exit 2, no file written (`--flown-turns report` still writes the plan as fitted)."""
    area, buildings = table1_map(500, 600, 300.0, "high", 0)
    aoi, obstacles = tmp_path / "aoi.geojson", tmp_path / "b.geojson"
    _write_geojson(aoi, [FRAME.geometry_to_lonlat(area)], [{}])
    _write_geojson(obstacles, [FRAME.geometry_to_lonlat(b.footprint) for b in buildings],
                   [{"height": b.height} for b in buildings])  # fmt: skip
    out = tmp_path / "replan.plan"
    capsys.readouterr()
    assert main(["plan", str(aoi), "--obstacles", str(obstacles), "--footprint", "60", "45",
                 "--altitude", "80", "--side-overlap", "20", "--vehicle", "fixedwing",
                 "--speed", "22", "--firmware", "ardupilot", "-o", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "no sweep here can be flown by a fixed wing as flown" in err and "multirotor" in err
    assert not out.exists()
    assert _plane_plan(tmp_path, "high", "report", capsys)[0]["flown"]["breach_m"] > 0


def test_a_dubins_connection_between_two_sweeps_beside_a_tower_is_flown_clear():
    """Between two sweeps either side of a tower (ArduPlane, turn radius 50 m), the polyline
    connection round the tower's D_safe corners is cut inside by the turns as flown; the Dubins
    connection from the first sweep's exit pose to the second's entry pose keeps the flown
    rule (D_safe + tracking margin) all the way, as the flown model flies its waypoints, and
    enters the second sweep on its line."""
    plane = Vehicle("fixedwing", 22.0, 50.0, firmware="ardupilot")
    towers = (LocalObstacle(box(330, 100, 470, 520), 200.0, "tower"),
              LocalObstacle(box(60, 520, 140, 600), 200.0, "north-west"))  # fmt: skip
    problem = Problem(box(0, 0, 800, 700), towers, (400.0, -100.0),
                      footprint_imaging(60, 45, 80, 20, 70), plane)  # fmt: skip
    model = extract_free_space(problem)
    rule = flown_rule(problem)
    ctx = graph_context(problem, free_space(model.flight), rule, model)
    z = problem.altitude
    end, start = (285.0, 300.0, z), (515.0, 300.0, z)  # north up the first, south down the next

    def flown(connections):
        route = connections.prepare([])(end, start, headings=(math.pi / 2, -math.pi / 2))
        path = [(285.0, 50.0, z), *route, (515.0, 50.0, z)]
        exact = [False, True] + [False] * (len(path) - 2)  # ArduPlane flies to the sweep end
        return flown_track(path, plane, exact)[0]

    assert path_violations(rule, flown(WaypointGraph(ctx)))  # the polyline as flown
    track = flown(DubinsConnections(ctx, WaypointGraph(ctx)))
    assert path_violations(rule, track) == []
    assert LineString(track[:, :2]).distance(Point(515.0, 300.0)) < 2.0  # on its line


@pytest.mark.xfail(strict=True, reason="with Dubins connections and sweep ends pulled back to "
                   "where a 50 m turn fits, the dense city at 80 m has no sweep left that flies "
                   "clear as flown (docs/benchmarks.md, fixed-wing turns as flown): the sweeps "
                   "end against walls")  # fmt: skip
def test_a_dense_city_fixed_wing_plan_is_flyable_as_flown_and_keeps_its_coverage(tmp_path, capsys):
    """The goal: as flown, no metre within D_safe, with most of the ground still imaged."""
    meta, _ = _plane_plan(tmp_path, "high", "replan", capsys)
    assert meta["flown"]["breach_m"] == 0
    assert meta["ground_coverage"] >= 0.9


# --- fixed-wing sweeps flown to their ends, and the default plan over the plane test city -------

SITL_CITY = ROOT / "tests" / "data" / "sitl_city"


def _city_plane_plan(tmp_path, firmware: str, *options: str):
    """`mavplan plan` of the plane test city (tests/data/sitl_city, the SITL flight tests') for a
    fixed wing with the real camera the flight tests use, read back."""
    out = tmp_path / f"city-{firmware}.plan"
    assert main(["plan", str(SITL_CITY / "plane-aoi.geojson"), "--obstacles",
                 str(SITL_CITY / "plane-buildings.geojson"), "--camera", "sony-a6000-16mm",
                 "--altitude", "60", "--vehicle", "fixedwing", "--firmware", firmware,
                 "--home", "60.17,24.94", *options, "-o", str(out), "--quiet"]) == 0  # fmt: skip
    return read_mission(out)


@pytest.mark.parametrize(("firmware", "accept"), [("ardupilot", 1.0), ("px4", 0.0)])
def test_an_arduplane_mission_flies_each_sweep_to_its_end(tmp_path, firmware, accept):
    """ArduPlane counts a waypoint reached a turn distance early unless the item has an
    acceptance radius of its own: every sweep end (the waypoint before the camera stops) carries
    one on ArduPilot, so the camera runs to the end; PX4's items keep 0, as do the others."""
    items = _city_plane_plan(tmp_path, firmware).items
    ends = [i - 1 for i, it in enumerate(items)
            if it.command == DO_SET_CAM_TRIGG_DIST and it.params[0] == 0
            and it.params[2] == 1]  # the stops (not the camera off after the take-off)
    assert ends and all(items[i].command == 16 and items[i].params[1] == accept for i in ends)
    others = [it for i, it in enumerate(items) if it.command == 16 and i not in ends]
    assert others and all(it.params[1] == 0.0 for it in others)


def test_a_turn_at_a_waypoint_flown_to_starts_there_and_swings_wide():
    """A waypoint the plane flies to before turning (``exact``) is passed through, and the turn
    after it swings outside the corner instead of cutting inside it."""
    corner = [(0.0, 0.0, 80.0), (300.0, 0.0, 80.0), (300.0, 300.0, 80.0)]
    plane = Vehicle("fixedwing", 22.0, 50.0, firmware="ardupilot")
    track, _ = flown_track(corner, plane, exact=[False, True, False])
    assert _closest_to(track, 300, 0) == pytest.approx(0.0, abs=1e-6)
    assert track[:, 0].max() > 300 + 40  # swings 50 m wide, then closes onto the leg
    assert track[-1].tolist() == [300.0, 300.0, 80.0]


def test_two_sweeps_flown_one_after_the_other_closer_than_a_u_turn_are_unflyable():
    """Two parallel sweeps 30 m apart flown back to back in opposite directions need a U-turn
    of 15 m radius; a plane of 50 m turn radius enters the second far beside its line: the
    connection between them is unflyable, though no building is near."""
    plane = Vehicle("fixedwing", 22.0, 50.0, firmware="ardupilot")
    far = LocalObstacle(box(2000, 2000, 2050, 2050), 100.0, "far away")
    problem = Problem(box(0, 0, 300, 400), (far,), (150.0, -200.0),
                      footprint_imaging(40, 30, 60, 20, 70), plane)  # fmt: skip
    z = 60.0

    def legs(x2: float):
        return (Leg(((150.0, -200.0, z), (0.0, -100.0, z)), "connection"),
                Leg(((0.0, -100.0, z), (0.0, 0.0, z)), "lead_in"),
                Leg(((0.0, 0.0, z), (0.0, 300.0, z)), "sweep"),
                Leg(((0.0, 300.0, z), (0.0, 400.0, z)), "overshoot"),
                Leg(((0.0, 400.0, z), (x2, 400.0, z)), "connection"),
                Leg(((x2, 400.0, z), (x2, 300.0, z)), "lead_in"),
                Leg(((x2, 300.0, z), (x2, 0.0, z)), "sweep"),
                Leg(((x2, 0.0, z), (150.0, -200.0, z)), "connection"))  # fmt: skip

    assert 4 in unflyable(problem, legs(30.0))
    assert 4 not in unflyable(problem, legs(120.0))


def test_the_default_fixed_wing_plan_of_the_plane_test_city_is_flyable_at_full_coverage(
    tmp_path,
):
    """The plan the ArduPlane flight test flies (tests/test_flight.py): by default re-planned
    as flown — no metre within D_safe, no connection unflyable — with all its ground imaged
    (the two short sweeps between buildings it left out are imaged by their neighbours)."""
    meta = _city_plane_plan(tmp_path, "ardupilot").metadata
    assert meta["flown"]["flown_turns"] == "replan"
    assert meta["flown"]["breach_m"] == 0 and meta["flown"]["unflyable_connections"] == 0
    assert meta["ground_coverage"] >= 0.995
    report = _city_plane_plan(tmp_path, "ardupilot", "--flown-turns", "report").metadata
    assert report["flown"]["breach_m"] > 0  # the plan as it was: the turn into b2
