"""Wall passes: camera-on passes along the D_safe boundary where the sweeps leave the ground
beside a wall dark, flown only where they image something, and always clear of the walls."""

from __future__ import annotations

import sys
from dataclasses import replace

import examples
import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st
from shapely import affinity
from shapely.geometry import Polygon, box

sys.path.insert(0, str(examples.ROOT / "benchmarks"))
from maps import home_of, perimeter_blocks  # noqa: E402

from mavplan.camera import camera_imaging, camera_preset, footprint_imaging  # noqa: E402
from mavplan.metrics import ground_out_of_reach, plan_metrics, polyline  # noqa: E402
from mavplan.model import Vehicle  # noqa: E402
from mavplan.planners import get_planner  # noqa: E402
from mavplan.planning.clearance import obstacle_set, path_violations  # noqa: E402
from mavplan.planning.footprint_sweep import DEFAULT, FootprintSweepPlanner  # noqa: E402
from mavplan.planning.free_space import extract_free_space  # noqa: E402
from mavplan.planning.problem import LocalObstacle, Problem  # noqa: E402

D_SAFE = 10.0
PAPER_FOOTPRINT = footprint_imaging(20.0, 30.0, 60.0)  # F_w x F_l, 0 % overlap
# Wide enough to reach the foot of a wall from the zone's edge (D_safe + tracking margin 2 m).
WIDE_FOOTPRINT = footprint_imaging(30.0, 30.0, 60.0)


def ground(problem: Problem, plan):
    m = plan_metrics(plan, speed=5.0, space=extract_free_space(problem), d_safe=D_SAFE)
    return m.ground


def violations(problem: Problem, plan) -> list:
    return path_violations(obstacle_set(problem.obstacles, D_SAFE), polyline(plan))


def towers_problem(vehicle: Vehicle | None = None) -> Problem:
    """A 300 x 240 m square with two tall towers (flown round at 60 m), one rotated; 30 x 30 m
    photos, no overlap."""
    towers = (LocalObstacle(box(60, 60, 130, 110), 120.0),
              LocalObstacle(affinity.rotate(box(180, 120, 240, 190), 30), 90.0))  # fmt: skip
    return Problem(box(0, 0, 300, 240), towers, (-20.0, -20.0), WIDE_FOOTPRINT,
                   vehicle or Vehicle(d_safe=D_SAFE))  # fmt: skip


def test_wall_passes_image_the_ground_beside_tall_walls_and_keep_clear_of_them() -> None:
    problem = towers_problem()
    without = get_planner("mavplan", wall_passes=False).plan(problem)
    with_passes = get_planner("mavplan").plan(problem)
    g0, g1 = ground(problem, without), ground(problem, with_passes)
    assert g0.ground_coverage < g1.attainable - 0.002  # the sweeps alone leave walls dark
    assert g1.ground_coverage >= g1.attainable - 0.002
    assert g1.dark_beside_walls_m2 < g0.dark_beside_walls_m2
    assert len(with_passes.sweeps) > len(without.sweeps)
    assert violations(problem, with_passes) == []
    # The extra sweeps run along the towers' D_safe zones, just outside them.
    zones = extract_free_space(problem).blocked
    before = {tuple(sorted((s.a[:2], s.b[:2]))) for s in without.sweeps}
    extra = [s for s in with_passes.sweeps if tuple(sorted((s.a[:2], s.b[:2]))) not in before]
    gaps = [zones.distance(shapely.LineString([s.a[:2], s.b[:2]])) for s in extra]
    assert extra and min(gaps) > 0 and np.median(gaps) < 0.5


def test_the_thresholds_decide_which_passes_are_flown() -> None:
    """A pass is flown where it images at least wall_pass_min_dark_photos footprints of dark
    ground (fewer passes for a higher threshold, none above any pass's gain), and the next
    most imaging ones until the ground left dark is within wall_pass_dark_share of the
    ground out of reach."""
    problem = towers_problem()

    def sweeps(photos: float, share: float) -> int:
        config = replace(DEFAULT, wall_pass_min_dark_photos=photos, wall_pass_dark_share=share)
        plan = FootprintSweepPlanner(config).plan(problem)
        assert violations(problem, plan) == []
        return len(plan.sweeps)

    off = len(get_planner("mavplan", wall_passes=False).plan(problem).sweeps)
    by_bar = [sweeps(photos, 1.0) for photos in (0.001, 0.1, 0.5, 1e6)]
    assert by_bar[-1] == off
    assert by_bar == sorted(by_bar, reverse=True) and by_bar[0] > by_bar[2]
    by_share = [sweeps(1e6, share) for share in (0.0, 0.001, 0.01, 1.0)]
    assert by_share == sorted(by_share, reverse=True) and by_share[0] > off


def test_a_zone_side_shorter_than_the_waypoint_spacings_gets_a_pass_across_its_end() -> None:
    """An 11 x 8 m tall building in the AOI's corner: its zone's straight sides are shorter
    than a pass whose ends keep the waypoint spacing inside them, so the pass beside the north
    side runs on along its line past the rounded corner, its end a spacing beyond the side's."""
    vehicle = Vehicle(d_safe=D_SAFE)
    problem = Problem(box(0, 0, 150, 120), (LocalObstacle(box(0, 0, 11, 8), 80.0),),
                      (125.0, -25.0), PAPER_FOOTPRINT, vehicle)  # fmt: skip
    without = get_planner("mavplan", wall_passes=False).plan(problem)
    plan = get_planner("mavplan").plan(problem)
    g0, g1 = ground(problem, without), ground(problem, plan)
    assert g0.ground_coverage < g0.attainable - 0.002 <= g1.ground_coverage
    assert violations(problem, plan) == []
    before = {(s.a[:2], s.b[:2]) for s in without.sweeps}
    extra = [s for s in plan.sweeps if (s.a[:2], s.b[:2]) not in before]
    zone = extract_free_space(problem).blocked
    top = zone.bounds[3]  # the zone's north side, about as long as the building's (11 m)
    side = np.asarray(zone.exterior.coords)
    side_end = side[side[:, 1] > top - 0.01, 0].max()
    north = [s for s in extra if abs(s.a[1] - top) < 0.1 and abs(s.b[1] - top) < 0.1]
    assert north, extra
    east = max(max(s.a[0], s.b[0]) for s in north)
    assert east >= side_end + vehicle.waypoint_spacing


def short_steps(plan, spacing: float) -> int:
    """Consecutive waypoints closer than the waypoint spacing (not at one position)."""
    step = np.hypot(*np.diff(polyline(plan)[:, :2], axis=0).T)
    return int(((step > 1e-3) & (step < spacing - 1e-3)).sum())


def test_a_small_courtyard_flown_into_gets_passes_up_to_its_corners() -> None:
    """A 40 x 40 m courtyard in a 25 m block, flown into over the roofs at 30 m: inside the
    D_safe zones (10 m and the 2 m tracking margin) its flight space is a 16 m square, whose
    sides are shorter than a pass with ends a waypoint spacing inside them at both ends. No
    connection bends at a courtyard's (convex) corners, so its passes run up to them and image
    the ring beside its walls, which one spot sweep in the middle left dark."""
    court = box(80, 80, 120, 120)
    block = LocalObstacle(box(50, 50, 150, 150).difference(court), 25.0, "block")
    vehicle = Vehicle(d_safe=D_SAFE)
    problem = Problem(box(0, 0, 200, 200), (block,), (-20.0, -20.0),
                      footprint_imaging(20.0, 30.0, 30.0), vehicle)  # fmt: skip
    plan = get_planner("mavplan").plan(problem)
    fs = extract_free_space(problem)
    g = ground(problem, plan)
    yard = fs.target.difference(ground_out_of_reach(fs, 10.0)).intersection(court)
    dark = shapely.union_all([g.dark.beside_walls, g.dark.slivers, g.dark.unreachable_pockets])
    assert yard.area > 1000 and dark.intersection(yard).area < 0.01 * yard.area
    assert g.ground_coverage >= g.attainable - 0.002
    assert violations(problem, plan) == []
    assert short_steps(plan, vehicle.waypoint_spacing) == 0


@pytest.mark.parametrize("setting", ["0 %", "camera"])
def test_on_perimeter_blocks_seed_2_ground_coverage_reaches_the_attainable(setting) -> None:
    """Perimeter blocks, 400 x 300 m at 30 m, seed 2: five small courtyards flown into over
    the roofs, each too small for passes with ends a waypoint spacing inside their sides."""
    area, buildings = perimeter_blocks(400, 300, seed=2)
    img = (footprint_imaging(20.0, 30.0, 30.0) if setting == "0 %"
           else camera_imaging(camera_preset("sony-a6000-16mm"), 30.0))  # fmt: skip
    problem = Problem(area, buildings, home_of(area), img, Vehicle(d_safe=D_SAFE), 2)
    plan = get_planner("mavplan").plan(problem)
    g = ground(problem, plan)
    assert g.ground_coverage >= g.attainable - 0.002
    assert violations(problem, plan) == []


def test_a_fixed_wing_flies_no_wall_passes() -> None:
    """Decided: multirotor only (a fixed wing turns at a pass's end beside the wall)."""
    fixed = Vehicle("fixedwing", 15.0, 50.0, d_safe=D_SAFE)
    problem = towers_problem(fixed)
    plan = get_planner("mavplan").plan(problem)
    assert plan == get_planner("mavplan", wall_passes=False).plan(problem)


@st.composite
def small_cities(draw):
    """A random rectangle (rotated) with 1-8 box buildings, each tall or low."""
    w, h = draw(st.floats(150, 400)), draw(st.floats(120, 300))
    angle = draw(st.floats(0, 180))
    buildings = []
    for _ in range(draw(st.integers(1, 8))):
        cx, cy = draw(st.floats(-20, w)), draw(st.floats(-20, h))
        bw, bh = draw(st.floats(8, 60)), draw(st.floats(8, 60))
        b = affinity.rotate(box(cx, cy, cx + bw, cy + bh), draw(st.floats(0, 90)))
        height = draw(st.sampled_from([20.0, 45.0, 80.0, 150.0]))
        buildings.append(LocalObstacle(affinity.rotate(b, angle, origin=(0, 0)), height))
    camera = draw(st.sampled_from(["0 %", "camera"]))
    return affinity.rotate(box(0, 0, w, h), angle, origin=(0, 0)), tuple(buildings), camera


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(city=small_cities())
@example(city=(box(0, 0, 150, 120), (LocalObstacle(box(0, 0, 11, 8), 80.0),), "0 %"))
@example(city=(box(0, 0, 150, 120), (
    LocalObstacle(box(0, 0, 8, 8), 20.0),
    LocalObstacle(Polygon([(17.153, 2.35), (14.65, 18.153), (-1.153, 15.65), (1.35, -0.153)]),
                  150.0)), "camera"))  # fmt: skip
@example(city=(box(0, 0, 150, 120), (LocalObstacle(box(0, 50, 38, 58), 80.0),), "0 %"))
@example(city=(box(0, 0, 150, 120), (
    LocalObstacle(Polygon([(8.069, 4.07), (7.93, 12.069), (-0.069, 11.93), (0.07, 3.931)]), 80.0),
    LocalObstacle(box(0, 4, 12, 12), 80.0), LocalObstacle(box(0, 0, 8, 8), 20.0)), "camera"))
@example(city=(box(0, 0, 150, 120), (
    LocalObstacle(Polygon([(18.001, 16.641), (10.808, 23.588), (-1.001, 11.359),
                           (6.192, 4.412)]), 80.0),
    LocalObstacle(box(1, 0, 10, 8), 45.0),
    LocalObstacle(Polygon([(16.069, 3.097), (15.929, 11.095), (4.931, 10.903),
                           (5.071, 2.905)]), 45.0)), "camera"))  # fmt: skip
@example(city=(box(0, 0, 150, 120), (
    LocalObstacle(box(0, 24, 8, 32), 150.0), LocalObstacle(box(0, 0, 8, 8), 20.0),
    LocalObstacle(Polygon([(24.888, 3.277), (12.465, 49.641), (-5.888, 44.723),
                           (6.535, -1.641)]), 80.0)), "camera"))  # fmt: skip
def test_on_random_maps_ground_coverage_reaches_the_attainable(city) -> None:
    """Ground coverage reaches the attainable less 0.002, clear of the walls. The examples: a
    small tall building in the AOI's corner, whose D_safe zone's straight sides (8 and 11 m)
    are too short to hold a wall pass inside them; a tall one at the corner, whose zone the
    flight boundary cuts, seen from its rounded corners; a long thin one at the AOI's edge,
    whose wall pass runs beside a completion sweep as short as it, a few metres off; clusters
    in the AOI's corner whose best passes end near a sweep's end; a sliver pocket at the
    corner walled in by low buildings clustered with a tower above H_max (no way in over the
    roofs: not reached)."""
    area, buildings, camera = city
    img = PAPER_FOOTPRINT if camera == "0 %" else footprint_imaging(40.0, 27.0, 60.0, 70, 70)
    home = tuple(np.asarray(area.exterior.coords[0]) + (-25.0, -25.0))
    problem = Problem(area, buildings, home, img, Vehicle(d_safe=D_SAFE))
    fs = extract_free_space(problem)
    if not fs.flight.covers(shapely.Point(home)) or fs.reachable.area < 1.0:
        return  # home in an obstacle's zone, or nothing to image: refused (tested elsewhere)
    plan = get_planner("mavplan").plan(problem)
    g = ground(problem, plan)
    event(f"planned ({camera})")
    assert g.ground_coverage >= g.attainable - 0.002
    assert violations(problem, plan) == []


def test_the_cli_turns_wall_passes_off(tmp_path) -> None:
    """`mavplan plan --no-wall-passes` flies the sweeps alone: fewer of them, less ground."""
    import json

    from examples import MISSIONS

    from mavplan.cli import main

    data = MISSIONS / "helsinki_centre"
    blocks = []
    for flag in ([], ["--no-wall-passes"]):
        out = tmp_path / f"h{len(flag)}.plan"
        args = [str(data / "aoi.geojson"), "--obstacles", str(data / "buildings.geojson"),
                "--footprint", "20", "30", "--altitude", "35", "-o", str(out), "--quiet"]
        assert main(["plan", *args, *flag]) == 0
        blocks.append(json.loads(out.read_text())["mavplan"])
    on, off = blocks
    assert on["sweeps"] > off["sweeps"]
    assert on["ground_coverage"] > off["ground_coverage"]
