"""Courtyards and pockets walled in by buildings too tall to overfly: reached over the roofs
(the top avoidance of §3.6, climbs and descents as the vehicle flies them) and imaged at survey
altitude where they leave room to fly with D_safe; with ``--no-roof-crossing``
(``Vehicle.roof_crossing=False``) they stay dark, reported as unreachable pockets."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import examples
import pytest
import shapely
from qgc_rules import assert_qgc_plan
from shapely.geometry import box, mapping
from sitl_flight import assert_same_mission

sys.path.insert(0, str(examples.ROOT / "benchmarks"))
from maps import home_of, perimeter_blocks  # noqa: E402

from mavplan.camera import footprint_imaging  # noqa: E402
from mavplan.cli import main  # noqa: E402
from mavplan.formats import read_mission  # noqa: E402
from mavplan.formats.qgc_plan import dumps_plan, loads_plan  # noqa: E402
from mavplan.geodesy import LocalFrame  # noqa: E402
from mavplan.metrics import ground_coverage, plan_metrics, polyline  # noqa: E402
from mavplan.model import Vehicle  # noqa: E402
from mavplan.planners import get_planner  # noqa: E402
from mavplan.planning.clearance import CLIMB_MARGIN_M, obstacle_set, path_violations  # noqa: E402
from mavplan.planning.flown import flown_profile, slopes  # noqa: E402
from mavplan.planning.free_space import extract_free_space  # noqa: E402
from mavplan.planning.problem import LocalObstacle, Problem, polygons_of  # noqa: E402
from mavplan.planning.waypoint_graph import free_space, graph_context, plan_connection  # noqa: E402

D_SAFE = 10.0
ALTITUDE = 30.0
WALL_M = 25.0  # too tall to overfly at 30 m with D_safe 10 m
# A 100 x 100 m block round a 60 x 60 m courtyard, in a 200 x 200 m AOI; home outside.
COURTYARD = box(70, 70, 130, 130)


def block_problem(roof_crossing: bool = True, courtyard=COURTYARD) -> Problem:
    block = box(50, 50, 150, 150).difference(courtyard)
    return Problem(box(0, 0, 200, 200), (LocalObstacle(block, WALL_M, "block"),), (-20.0, -20.0),
                   footprint_imaging(20.0, 30.0, ALTITUDE),
                   Vehicle(d_safe=D_SAFE, roof_crossing=roof_crossing))  # fmt: skip


def measured(problem: Problem, plan):
    return plan_metrics(plan, speed=5.0, space=extract_free_space(problem), d_safe=D_SAFE).ground


def violations(problem: Problem, plan) -> tuple[list, list]:
    """The clearance rule's breaches of the planned path and of the path as flown (climbs and
    descents at the vehicle's rates, a multirotor climbing in place where it must)."""
    obstacles = obstacle_set(problem.obstacles, D_SAFE)
    points = polyline(plan)
    flown = flown_profile(points, *slopes(problem.vehicle), True)
    return path_violations(obstacles, points), path_violations(obstacles, flown)


def test_a_courtyard_is_flown_into_over_the_roofs_and_imaged() -> None:
    """The courtyard's flight space (60 m less a D_safe + margin zone of ~13 m each side) is
    reached over the block's roof; sweeps there image its ground up to half a footprint (10 m)
    beyond it: all of the courtyard but the foot of its walls."""
    problem = block_problem()
    plan = get_planner("mavplan").plan(problem)
    g = measured(problem, plan)
    assert g.ground_coverage >= g.attainable - 0.002
    assert g.dark_unreachable_pockets_m2 == pytest.approx(0, abs=1e-6)
    pocket = extract_free_space(problem).over_roofs
    assert pocket.within(COURTYARD) and pocket.area > 30 * 30
    imaged = COURTYARD.difference(g.dark.beside_walls).difference(g.dark.slivers)
    assert imaged.area >= pocket.buffer(10.0).intersection(COURTYARD).area - 1.0
    # It climbs over the roof (top + D_safe) to get there and back, and keeps clear.
    assert max(p[2] for p in polyline(plan)) >= WALL_M + D_SAFE
    assert violations(problem, plan) == ([], [])
    # Photos are taken in the courtyard.
    assert any(shapely.Point(s.a[:2]).within(COURTYARD) for s in plan.sweeps)


def test_without_roof_crossing_the_courtyard_is_an_unreachable_pocket() -> None:
    problem = block_problem(roof_crossing=False)
    plan = get_planner("mavplan").plan(problem)
    g = measured(problem, plan)
    assert extract_free_space(problem).over_roofs.is_empty
    assert max(p[2] for p in polyline(plan)) == pytest.approx(ALTITUDE)
    assert g.dark_unreachable_pockets_m2 == pytest.approx(COURTYARD.area)
    assert g.ground_m2 - g.attainable_m2 > COURTYARD.area
    assert g.ground_coverage >= g.attainable - 0.002
    assert not any(shapely.Point(s.a[:2]).within(COURTYARD) for s in plan.sweeps)
    assert violations(problem, plan) == ([], [])
    # The paper's planner does not fly into pockets: crossing roofs on, it leaves the courtyard
    # dark though it is attainable, and says so.
    on = block_problem()
    paper = measured(on, get_planner("paper").plan(on))
    assert paper.ground_coverage < paper.attainable - 0.002


NARROW = box(88, 88, 112, 112)


def test_a_courtyard_too_narrow_to_fly_in_is_imaged_from_above_the_roofs() -> None:
    """A 24 x 24 m courtyard leaves no flight space inside two ~13 m zones: it is imaged from
    above the walls (top + D_safe + margin), where the footprint is that much larger, and the
    photos there count only its own ground."""
    problem = block_problem(courtyard=NARROW)
    space = extract_free_space(problem)
    assert space.over_roofs.is_empty
    assert [y.ground.area for y in space.from_above] == [pytest.approx(NARROW.area)]
    plan = get_planner("mavplan").plan(problem)
    g = measured(problem, plan)
    assert g.ground_coverage >= g.attainable - 0.002
    assert g.dark_unreachable_pockets_m2 == pytest.approx(0, abs=1e-6)
    assert g.dark.beside_walls.intersection(NARROW).area < 1e-6
    high = [(s, k) for s, k in zip(plan.sweeps, plan.footprint_scales) if k > 1]
    assert high and all(s.a[2] >= WALL_M + D_SAFE for s, _ in high)
    assert all(shapely.Point(s.a[:2]).within(NARROW) for s, _ in high)
    # Each sweep's trigger distance, the high ones' scaled by height / survey altitude.
    assert plan.sweep_triggers == tuple(plan.trigger_distance * k for k in plan.footprint_scales)
    assert high[0][1] == pytest.approx(high[0][0].a[2] / ALTITUDE)
    assert violations(problem, plan) == ([], [])
    # Without them the courtyard is dark: the photos above it image it.
    survey = tuple(s for s, k in zip(plan.sweeps, plan.footprint_scales) if k == 1)
    without = ground_coverage(survey, plan.trigger_distance, plan.footprint, space, D_SAFE)
    assert without.covered_m2 < g.covered_m2 - 0.99 * NARROW.area


def test_a_narrow_courtyard_is_counted_only_as_far_as_its_own_ground() -> None:
    """The larger footprint above the roofs reaches the roof and the street beyond it; only
    the courtyard's ground counts (the roof is not the job, a wall hides the street)."""
    problem = block_problem(courtyard=NARROW)
    space = extract_free_space(problem)
    plan = get_planner("mavplan").plan(problem)
    high = tuple(s for s, k in zip(plan.sweeps, plan.footprint_scales) if k > 1)
    scales = [k for k in plan.footprint_scales if k > 1]
    alone = ground_coverage(high, plan.trigger_distance, plan.footprint, space, D_SAFE, scales)
    assert alone.covered_m2 == pytest.approx(NARROW.area, abs=1.0)


def test_without_roof_crossing_a_narrow_courtyard_is_an_unreachable_pocket() -> None:
    problem = block_problem(False, courtyard=NARROW)
    assert extract_free_space(problem).from_above == ()
    plan = get_planner("mavplan").plan(problem)
    g = measured(problem, plan)
    assert g.dark_unreachable_pockets_m2 == pytest.approx(NARROW.area)
    assert max(p[2] for p in polyline(plan)) == pytest.approx(ALTITUDE)
    assert plan.sweep_triggers == ()


def test_a_courtyard_behind_a_tower_above_hmax_is_entered_through_its_gate() -> None:
    """A tower too tall to overfly (400 m, H_max 150 m) north of the block, its zone apart
    from the block's: the straight way over the roofs from the ground north of the tower into
    the courtyard crosses the tower, so connections there go round it to the courtyard's gate
    and over the block's roof (25 m) there; the courtyard is imaged, clear of every wall."""
    tower = LocalObstacle(box(40, 190, 160, 210), 400.0, "tower")
    base = block_problem()
    problem = Problem(box(0, 0, 200, 260), (*base.obstacles, tower), base.home, base.imaging,
                      base.vehicle)  # fmt: skip
    space = extract_free_space(problem)
    assert len(space.gates) == 1 and space.gates[0].pocket.within(COURTYARD)
    plan = get_planner("mavplan").plan(problem)
    assert violations(problem, plan) == ([], [])
    g = measured(problem, plan)
    assert g.ground_coverage >= g.attainable - 0.002
    assert g.dark_unreachable_pockets_m2 == pytest.approx(0, abs=1e-6)
    assert max(z for *_, z in polyline(plan)) < tower.height
    # The connection from north of the tower into the courtyard, as the waypoint graph plans it.
    model = space.with_pockets()
    obstacles = obstacle_set(problem.obstacles, D_SAFE)
    ctx = graph_context(problem, free_space(model.flight), obstacles, model=model)
    c = plan_connection(ctx, (100.0, 240.0, ALTITUDE), (100.0, 100.0, ALTITUDE))
    assert c.option == "top" and (*space.gates[0].inside, ALTITUDE) in c.points
    assert path_violations(obstacles, flown_profile(c.points, *slopes(problem.vehicle), True)) == []


def test_a_pocket_walled_in_by_a_cluster_with_a_tower_above_hmax_is_not_reached() -> None:
    """A pocket whose near walls are low (20 and 80 m) but whose every straight way in crosses
    their cluster, which holds a 150 m tower (above H_max less D_safe): no gate, so not reached
    over the roofs, and the plan is the one without roof crossing."""
    buildings = (LocalObstacle(box(0, 24, 8, 32), 150.0), LocalObstacle(box(0, 0, 8, 8), 20.0),
                 LocalObstacle(shapely.Polygon([(24.888, 3.277), (12.465, 49.641),
                                                (-5.888, 44.723), (6.535, -1.641)]), 80.0))
    plans = []
    for roof_crossing in (True, False):
        problem = Problem(box(0, 0, 150, 120), buildings, (125.0, -25.0),
                          footprint_imaging(40.0, 27.0, 60.0, 70, 70),
                          Vehicle(d_safe=D_SAFE, roof_crossing=roof_crossing))  # fmt: skip
        assert extract_free_space(problem).over_roofs.is_empty
        plans.append(get_planner("mavplan").plan(problem))
    assert plans[0].sweeps == plans[1].sweeps
    assert violations(problem, plans[0]) == ([], [])


@pytest.mark.parametrize("altitude", [30.0, 35.0])
def test_on_perimeter_blocks_the_courtyards_are_imaged(altitude: float) -> None:
    area, buildings = perimeter_blocks(400, 300, seed=0)
    plans = {}
    for roof_crossing in (True, False):
        problem = Problem(area, buildings, home_of(area), footprint_imaging(20, 30, altitude),
                          Vehicle(d_safe=D_SAFE, roof_crossing=roof_crossing))  # fmt: skip
        plan = get_planner("mavplan").plan(problem)
        assert violations(problem, plan) == ([], [])
        plans[roof_crossing] = (measured(problem, plan), extract_free_space(problem))
    (on, space), (off, _) = plans[True], plans[False]
    assert not space.over_roofs.is_empty
    assert on.ground_coverage >= on.attainable - 0.002
    assert off.ground_coverage >= off.attainable - 0.002
    assert on.attainable > off.attainable and on.covered_m2 > off.covered_m2
    assert on.dark_unreachable_pockets_m2 < off.dark_unreachable_pockets_m2
    # The pockets' flight space is imaged (what lies beyond it within reach, up to the walls,
    # is the foot of the walls, where the attainable share counts it).
    dark = on.dark.beside_walls.union(on.dark.slivers).union(on.dark.unreachable_pockets)
    pockets = space.over_roofs.intersection(space.target)
    assert pockets.intersection(dark).area < 1e-3 * pockets.area


def _write_block(tmp_path: Path, courtyard=COURTYARD) -> tuple[Path, Path, str]:
    frame = LocalFrame(60.17, 24.94, 0.0)

    def feature(geom, **props) -> dict:
        return {"type": "Feature", "properties": props,
                "geometry": mapping(frame.geometry_to_lonlat(geom))}  # fmt: skip

    aoi, obstacles = tmp_path / "aoi.geojson", tmp_path / "block.geojson"
    aoi.write_text(json.dumps({"type": "FeatureCollection",
                               "features": [feature(box(0, 0, 200, 200))]}))  # fmt: skip
    block = box(50, 50, 150, 150).difference(courtyard)
    obstacles.write_text(json.dumps({"type": "FeatureCollection",
                                     "features": [feature(block, height=WALL_M)]}))  # fmt: skip
    lon, lat = frame.surface_to_geodetic(-20.0, -20.0)
    return aoi, obstacles, f"{float(lat):.7f},{float(lon):.7f}"


def test_the_cli_flies_into_courtyards_unless_told_not_to_cross_roofs(tmp_path, capsys):
    aoi, obstacles, home = _write_block(tmp_path)
    metas = {}
    for extra in ([], ["--no-roof-crossing"]):
        out = tmp_path / f"block{len(extra)}.plan"
        assert main(["plan", str(aoi), "--obstacles", str(obstacles), "--footprint", "20", "30",
                     "--altitude", f"{ALTITUDE:g}", "--home", home, "--dsafe", f"{D_SAFE:g}",
                     "--firmware", "ardupilot", *extra, "-o", str(out)]) == 0  # fmt: skip
        mission = read_mission(out)
        assert_qgc_plan(out.read_text(), mission)
        assert_same_mission(loads_plan(dumps_plan(mission)), mission, "ardupilot")
        metas[bool(extra)] = mission.metadata
        assert main(["info", str(out)]) == 0
        rows = {line[2:].split("  ", 1)[0]: line.split("  ", 2)[-1].strip()
                for line in capsys.readouterr().out.splitlines() if line.startswith("  ")}
        assert rows["roof crossing"].startswith("off" if extra else "on")
        assert rows.get("courtyards flown") == (None if extra else "1 (reached over the roofs)")
    on, off = metas[False], metas[True]
    assert on["roof_crossing"] is True and off["roof_crossing"] is False
    assert on["pockets_flown"] == 1 and "pockets_flown" not in off
    assert on["ground_coverage"] >= on["attainable"] - 0.002
    assert on["dark_ground_m2"]["unreachable_pockets"] == pytest.approx(0, abs=1)
    assert off["dark_ground_m2"]["unreachable_pockets"] > 0.9 * COURTYARD.area
    assert on["ground_coverage"] > off["ground_coverage"]


def _sorties(tmp_path: Path, courtyard) -> list:
    """The block with ``courtyard`` planned with ``--endurance 4.5`` into several sorties: each
    written file passes QGC's rules; their missions, in order."""
    aoi, obstacles, home = _write_block(tmp_path, courtyard)
    out = tmp_path / "s.plan"
    assert main(["plan", str(aoi), "--obstacles", str(obstacles), "--footprint", "20", "30",
                 "--altitude", f"{ALTITUDE:g}", "--home", home, "--endurance", "4.5",
                 "--reserve", "10", "--quiet", "-o", str(out)]) == 0  # fmt: skip
    sorties = sorted(tmp_path.glob("s-*.plan"))
    assert len(sorties) > 1
    missions = []
    for path in sorties:
        missions.append(read_mission(path))
        assert_qgc_plan(path.read_text(), missions[-1])
    return missions


def test_sorties_cut_in_a_courtyard_go_home_over_the_roofs(tmp_path) -> None:
    """A survey cut into sorties: a sortie that ends or starts in the courtyard flies its
    transit over the roof (the planned transits are checked against the clearance rule)."""
    top = []
    for mission in _sorties(tmp_path, COURTYARD):
        top.append(max(it.alt for it in mission.items if it.is_positional))
    assert max(top) >= WALL_M + D_SAFE


def test_the_cli_images_a_narrow_courtyard_from_above_and_says_at_what_gsd(tmp_path, capsys):
    """Written as a .plan: the sweep over the courtyard triggers at the scaled distance, and
    ``info`` says from how high and at what GSD."""
    aoi, obstacles, home = _write_block(tmp_path, NARROW)
    metas = {}
    for extra in ([], ["--no-roof-crossing"]):
        out = tmp_path / f"narrow{len(extra)}.plan"
        assert main(["plan", str(aoi), "--obstacles", str(obstacles), "--camera", "dji-mavic3e",
                     "--altitude", f"{ALTITUDE:g}", "--home", home, "--dsafe", f"{D_SAFE:g}",
                     "--firmware", "ardupilot", *extra, "-o", str(out)]) == 0  # fmt: skip
        mission = read_mission(out)
        assert_qgc_plan(out.read_text(), mission)
        metas[bool(extra)] = meta = mission.metadata
        triggers = [it.params[0] for it in mission.items
                    if it.command == 206 and it.params[0] > 0]  # DO_SET_CAM_TRIGG_DIST starts
        top = max(it.alt for it in mission.items if it.is_positional)
        assert main(["info", str(out)]) == 0
        rows = {line[2:].split("  ", 1)[0]: line.split("  ", 2)[-1].strip()
                for line in capsys.readouterr().out.splitlines() if line.startswith("  ")}
        if extra:
            assert "from_above" not in meta and "courtyards from above" not in rows
            assert triggers == [pytest.approx(meta["trigger_distance_m"], abs=0.01)] * len(triggers)
            continue
        k = top / ALTITUDE
        assert top >= WALL_M + D_SAFE
        assert meta["from_above"]["courtyards"] == 1
        assert meta["from_above"]["gsd_cm"] == pytest.approx(meta["gsd_cm"] * k, rel=1e-3)
        assert max(triggers) == pytest.approx(meta["trigger_distance_m"] * k, rel=1e-3)
        gsd = meta["from_above"]["gsd_cm"]
        assert rows["courtyards from above"] == (
            f"1 at {top:g} m, GSD up to {gsd:g} cm/px (survey {meta['gsd_cm']:g} cm/px)")
    on, off = metas[False], metas[True]
    assert on["dark_ground_m2"]["unreachable_pockets"] == pytest.approx(0, abs=1)
    assert off["dark_ground_m2"]["unreachable_pockets"] == pytest.approx(NARROW.area, abs=1)
    assert on["ground_coverage"] >= on["attainable"] - 0.002


def test_sorties_fly_a_visit_above_the_roofs_whole(tmp_path) -> None:
    """Cut into sorties, no sortie stops or resumes above the roofs: the visit to the narrow
    courtyard is in one sortie, with its own trigger distance."""
    high = []
    for mission in _sorties(tmp_path, NARROW):
        starts = [it.params[0] for it in mission.items if it.command == 206 and it.params[0] > 0]
        if max(it.alt for it in mission.items if it.is_positional) > ALTITUDE:
            high.append(max(starts))
    assert high == [pytest.approx(30.0 * (WALL_M + D_SAFE + CLIMB_MARGIN_M) / ALTITUDE)]


def test_a_square_walled_in_by_d_safe_zones_alone_is_imaged_from_above() -> None:
    """On this map a few squares between blocks hold only a sliver of free space (their
    street gaps closed by the D_safe zones, not by the buildings): not holes of the buildings'
    union, they are imaged from above the roofs too."""
    area, buildings = perimeter_blocks(700, 500, seed=0)
    problem = Problem(area, buildings, home_of(area), footprint_imaging(20, 30, ALTITUDE),
                      Vehicle(d_safe=D_SAFE))  # fmt: skip
    space = extract_free_space(problem)
    raw = shapely.union_all(space.keep_out)
    holes = [shapely.Polygon(r) for part in polygons_of(raw) for r in part.interiors]
    squares = [y for y in space.from_above if not any(h.intersects(y.ground) for h in holes)]
    assert squares
    plan = get_planner("mavplan").plan(problem)
    g = measured(problem, plan)
    assert g.dark_unreachable_pockets_m2 == pytest.approx(0, abs=1.0)
    assert g.ground_coverage >= g.attainable - 0.002
    assert violations(problem, plan) == ([], [])
    off = Problem(area, buildings, home_of(area), footprint_imaging(20, 30, ALTITUDE),
                  Vehicle(d_safe=D_SAFE, roof_crossing=False))  # fmt: skip
    # Without crossing roofs they stay dark.
    d = measured(off, get_planner("mavplan").plan(off)).dark
    dark = shapely.union_all([d.unreachable_pockets, d.beside_walls, d.slivers])
    assert all(dark.intersection(y.ground).area > 0.99 * y.ground.area for y in squares)


# Two courtyards too narrow to fly in, 16 m of roof apart, in one 160 x 100 m block.
TWO_YARDS = (box(80, 88, 104, 112), box(120, 88, 144, 112))


def _two_yard_plan(yards: tuple) -> tuple[Problem, object]:
    block = box(50, 50, 210, 150)
    for yard in yards:
        block = block.difference(yard)
    problem = Problem(box(0, 0, 260, 200), (LocalObstacle(block, WALL_M, "block"),),
                      (-20.0, -20.0), footprint_imaging(20.0, 30.0, ALTITUDE),
                      Vehicle(d_safe=D_SAFE))  # fmt: skip
    return problem, get_planner("mavplan").plan(problem)


def _high_visits(plan) -> int:
    """How many times the path climbs above the survey altitude to fly sweeps up there."""
    visits, high, imaging = 0, False, False
    for leg in plan.legs:
        if leg.kind == "sweep" and leg.start[2] > ALTITUDE + 1e-6:
            imaging = True
        for p in leg.points:
            if p[2] > ALTITUDE + 1e-6 and not high:
                high, imaging = True, leg.kind == "sweep"
            elif p[2] <= ALTITUDE + 1e-6 and high:
                high, visits = False, visits + imaging
    return visits


def test_neighbouring_courtyards_are_imaged_in_one_visit_above_the_roofs() -> None:
    """Both courtyards are imaged from above with one climb and one descent (chained at the
    level above the roofs), and together they cost the route less than the two visits alone
    (as one out-and-back visit per courtyard would not); the same ground, clear of D_safe."""
    lengths = {}
    for name, yards in (("none", ()), ("a", TWO_YARDS[:1]), ("b", TWO_YARDS[1:]),
                        ("both", TWO_YARDS)):
        problem, plan = _two_yard_plan(yards)
        assert violations(problem, plan) == ([], [])
        g = measured(problem, plan)
        assert g.ground_coverage >= g.attainable - 0.002
        assert g.dark_unreachable_pockets_m2 == pytest.approx(0, abs=1e-6)
        assert _high_visits(plan) == (1 if yards else 0)
        lengths[name] = plan_metrics(plan, speed=5.0).path_length_m
    none, a, b, both = lengths["none"], lengths["a"], lengths["b"], lengths["both"]
    assert both - none < (a - none) + (b - none) - 10.0


def test_chained_courtyards_are_each_imaged_from_their_own_altitude() -> None:
    """Two courtyards 37 m of roof apart, walled by buildings of 25 m and 28 m: one visit
    images both, each from its own walls' top + D_safe + the climb margin (no coarser GSD
    over the lower one for the chaining), with the climb between them in place, clear of every
    wall."""
    low, high = box(80, 88, 104, 112), box(141, 88, 165, 112)
    west = LocalObstacle(box(50, 50, 122.5, 150).difference(low), WALL_M, "west")
    east = LocalObstacle(box(122.5, 50, 210, 150).difference(high), 28.0, "east")
    problem = Problem(box(0, 0, 260, 200), (west, east), (-20.0, -20.0),
                      footprint_imaging(20.0, 30.0, ALTITUDE), Vehicle(d_safe=D_SAFE))  # fmt: skip
    space = extract_free_space(problem)
    altitudes = sorted(y.altitude for y in space.from_above)
    assert altitudes == [WALL_M + D_SAFE + CLIMB_MARGIN_M, 28.0 + D_SAFE + CLIMB_MARGIN_M]
    plan = get_planner("mavplan").plan(problem)
    assert _high_visits(plan) == 1
    over = {}
    for s in plan.sweeps:
        for name, yard in (("low", low), ("high", high)):
            if shapely.Point(s.a[:2]).within(yard):
                over.setdefault(name, set()).add(s.a[2])
    assert over == {"low": {altitudes[0]}, "high": {altitudes[1]}}
    assert violations(problem, plan) == ([], [])
    g = measured(problem, plan)
    assert g.ground_coverage >= g.attainable - 0.002
    assert g.dark_unreachable_pockets_m2 == pytest.approx(0, abs=1e-6)
