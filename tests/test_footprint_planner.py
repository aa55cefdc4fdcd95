"""The paper's planner on random cities and on the real maps: safe, complete, deterministic."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from examples import DATA, MISSIONS
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from shapely import affinity
from shapely.geometry import Polygon, box

from mavplan.camera import footprint_imaging
from mavplan.inputs import read_area, read_obstacles
from mavplan.metrics import TURN_THRESHOLD_DEG, covered_mask, polyline
from mavplan.model import Vehicle
from mavplan.pipeline import plan_survey
from mavplan.planning.clearance import obstacle_set, path_violations
from mavplan.planning.footprint_sweep import PAPER, FootprintSweepPlanner
from mavplan.planning.free_space import extract_free_space
from mavplan.planning.problem import LocalObstacle, Problem

# Real city blocks (tests/data/SOURCES.md): Helsinki's mid-rise centre, Kotka's low-rise suburb.
CITIES = {"helsinki_centre": MISSIONS / "helsinki_centre", "kotka_karhula": DATA / "kotka_karhula"}
MULTIROTOR = Vehicle()


def coverage_of(plan, region, step=2.0) -> float:
    minx, miny, maxx, maxy = region.bounds
    xs = np.arange(minx + step / 2, maxx, step)
    ys = np.arange(miny + step / 2, maxy, step)
    gx, gy = (g.ravel() for g in np.meshgrid(xs, ys))
    inside = shapely.contains_xy(region, gx, gy)
    if not inside.any():
        return 1.0
    return float(covered_mask(plan, gx[inside], gy[inside]).mean())


def violations(problem: Problem, plan) -> list:
    return path_violations(obstacle_set(problem.obstacles, problem.vehicle.d_safe), polyline(plan))


@st.composite
def cities(draw):
    """A random AOI (rotated rectangle or convex polygon) with random box buildings."""
    w = draw(st.floats(200, 600))
    h = draw(st.floats(150, 500))
    area = affinity.rotate(box(0, 0, w, h), draw(st.floats(0, 180)), origin=(0, 0))
    n = draw(st.integers(0, 12))
    buildings = []
    for _ in range(n):
        cx = draw(st.floats(-100, w + 50))
        cy = draw(st.floats(-100, h + 50))
        bw, bh = draw(st.floats(8, 70)), draw(st.floats(8, 70))
        b = affinity.rotate(box(cx, cy, cx + bw, cy + bh), draw(st.floats(0, 90)))
        b = affinity.rotate(b, 0, origin=(0, 0))
        buildings.append(LocalObstacle(b, draw(st.sampled_from([5.0, 30.0, 45.0, 80.0, 200.0]))))
    seed = draw(st.integers(0, 3))
    return area, tuple(buildings), seed


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(city=cities())
def test_random_cities_are_safe_complete_and_deterministic(city):
    area, buildings, seed = city
    img = footprint_imaging(40, 30, 60, 20, 70)
    home = tuple(np.asarray(area.exterior.coords[0]) + (-30.0, -30.0))
    problem = Problem(area, buildings, home, img, MULTIROTOR, seed)
    fs = extract_free_space(problem)
    free_home = shapely.Point(home)
    if not fs.flight.covers(free_home):
        return  # home inside an obstacle zone: the planner refuses it (tested elsewhere)
    plan = FootprintSweepPlanner().plan(problem)
    assert violations(problem, plan) == []
    assert coverage_of(plan, fs.reachable) >= 0.999
    # every sweep flown exactly once: sweeps are distinct segments
    sweeps = [tuple(sorted((s.a[:2], s.b[:2]))) for s in plan.sweeps]
    assert len(sweeps) == len(set(sweeps))
    assert FootprintSweepPlanner().plan(problem) == plan


def test_paper_variant_runs_and_is_safe():
    area = box(0, 0, 500, 400)
    towers = (
        LocalObstacle(box(100, 100, 160, 170), 120.0),
        LocalObstacle(box(300, 220, 380, 260), 90.0),
    )
    img = footprint_imaging(20, 30, 60)
    problem = Problem(area, towers, (-20.0, -20.0), img, MULTIROTOR, 1)
    plan = FootprintSweepPlanner(PAPER, "paper").plan(problem)
    assert plan.planner == "paper"
    assert violations(problem, plan) == []


def test_a_large_survey_is_ordered_from_the_nearest_neighbour_route():
    """Past aco_max_sweeps (lowered here to 20 sweeps) the order starts from the
    nearest-neighbour route: a different route, still complete, safe and repeatable."""
    from dataclasses import replace

    from mavplan.planning import footprint_sweep as fsw
    from mavplan.planning.sequence import DefaultOrderer

    area = box(0, 0, 600, 500)
    towers = tuple(LocalObstacle(box(x, y, x + 40, y + 30), 120.0)
                   for x, y in [(100, 80), (300, 260), (450, 100), (200, 380)])  # fmt: skip
    problem = Problem(area, towers, (-20.0, -20.0), footprint_imaging(40, 30, 60, 20, 70),
                      MULTIROTOR, 0)  # fmt: skip
    large = replace(fsw.DEFAULT, sequence=DefaultOrderer(aco_max_sweeps=20))
    colony = FootprintSweepPlanner().plan(problem)
    nearest = FootprintSweepPlanner(large).plan(problem)
    assert sum(leg.kind == "sweep" for leg in nearest.legs) > 20
    assert [leg.points for leg in nearest.legs] != [leg.points for leg in colony.legs]
    assert [leg.points for leg in FootprintSweepPlanner(large).plan(problem).legs] == [
        leg.points for leg in nearest.legs
    ]
    assert violations(problem, nearest) == []
    assert coverage_of(nearest, extract_free_space(problem).reachable) >= 0.999


@pytest.mark.parametrize("city", sorted(CITIES))
def test_real_city_blocks_at_60m(city):
    data = CITIES[city]
    area = read_area(data / "aoi.geojson")
    buildings = read_obstacles(data / "buildings.geojson")
    survey = plan_survey(
        area, buildings, footprint_imaging(40, 30, 60), Vehicle(d_safe=10.0), planner="mavplan"
    )
    problem, plan = survey.problem, survey.plan
    assert violations(problem, plan) == []
    tall = [o.footprint for o in problem.obstacles if o.height > 60.0]
    ground = Polygon(problem.area.exterior)
    if tall:
        ground = ground.difference(shapely.union_all(tall))
    assert coverage_of(plan, ground) >= 0.99
    assert math.isfinite(survey.metrics.path_length_m)


def test_fixed_wing_flies_zamboni_so_no_turn_is_tighter_than_its_radius():
    fw = Vehicle(kind="fixedwing", cruise_speed=16.0, turn_radius=45.0)
    img = footprint_imaging(40, 30, 80, 20, 70)  # spacing 32 m → gap g = ⌈90 / 32⌉ = 3
    problem = Problem(box(0, 0, 600, 320), (), (-50.0, -50.0), img, fw, 0)
    plan = FootprintSweepPlanner().plan(problem)
    sweeps = plan.sweeps
    assert len(sweeps) == 10
    offsets = [abs(a.a[1] - b.a[1]) for a, b in zip(sweeps, sweeps[1:])]
    # Every turn between consecutive sweeps spans at least 2R, except where the field is too
    # narrow to allow it (zamboni_order's documented end cases).
    assert sum(o >= 2 * fw.turn_radius - 1e-6 for o in offsets) >= len(offsets) - 2
    # Consecutive sweeps alternate direction (back and forth).
    dirs = [math.copysign(1, s.b[0] - s.a[0]) for s in sweeps]
    assert all(d1 != d2 for d1, d2 in zip(dirs, dirs[1:]))
    assert violations(problem, plan) == []


def dense_city(seed: int, n: int = 40, side: float = 500.0):
    """Rotated box buildings, most too tall to overfly, packed into a square AOI."""
    rng = np.random.default_rng(seed)
    found: list[LocalObstacle] = []
    while len(found) < n:
        w, h = rng.uniform(20, 60, 2)
        cx, cy = rng.uniform(40, side - 40, 2)
        b = affinity.rotate(box(cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2), rng.uniform(0, 90))
        if all(b.distance(o.footprint) > 5 for o in found):
            found.append(LocalObstacle(b, float(rng.uniform(10, 300))))
    return box(0, 0, side, side), tuple(found)


def test_spot_sweeps_point_along_their_approach_and_still_image_their_ground():
    # Sweeps 20 m apart with a 20 m footprint (no side overlap) leave slivers by slanted walls
    # that coverage completion images with 1 m spot sweeps; those imaging their ground from any
    # heading are flown straight on from their approach (a straight hop or a detour's last leg).
    # Spots are lengthened to the acceptance radius on the line they are entered along (or,
    # wedged in a corner, shrunk to one position, which makes no turn of its own); moving the
    # corners for waypoint spacing can leave the approach a few degrees off, less than a turn.
    # (Wall passes off: short ones are not spots, and are flown along their wall.)
    from dataclasses import replace

    from mavplan.planning import footprint_sweep as fsw

    area, buildings = dense_city(3)
    problem = Problem(area, buildings, (-20.0, -20.0), footprint_imaging(20, 30, 60, 0, 0),
                      MULTIROTOR, 0)  # fmt: skip
    plan = FootprintSweepPlanner(replace(fsw.DEFAULT, wall_passes=False)).plan(problem)
    legs = plan.legs
    from mavplan.planning.spacing import spacing_radius

    radius = spacing_radius(MULTIROTOR)  # the acceptance radius and the rounding allowance
    spots = [
        k for k, leg in enumerate(legs)
        if leg.kind == "sweep" and 1e-6 < math.dist(leg.start[:2], leg.end[:2]) < radius + 1e-6
    ]  # fmt: skip
    assert spots

    def heading(p, q):
        return math.atan2(q[1] - p[1], q[0] - p[0])

    straight_on = 0
    for k in spots:
        before = legs[k - 1].points
        turn = heading(before[-2], before[-1]) - heading(legs[k].start, legs[k].end)
        turn = abs((turn + math.pi) % (2 * math.pi) - math.pi)
        straight_on += turn < math.radians(TURN_THRESHOLD_DEG)
    assert straight_on >= 2 * len(spots) // 3
    fs = extract_free_space(problem)
    assert coverage_of(plan, fs.reachable, step=1.0) >= 0.9995
    assert violations(problem, plan) == []


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_band_pieces_scanned_at_once_give_the_lines_one_at_a_time(seed):
    """The band fit scans every piece's line in one vectorised pass; it must give exactly the
    lines of the one-piece-at-a-time scan (notched pieces, pieces the centre line misses)."""
    from mavplan.planning.sweep_fitting import bands as sf

    rng = np.random.default_rng(seed)
    shapes = []
    for _ in range(12):
        x, y = rng.uniform(0, 400, 2)
        w, h = rng.uniform(5, 60, 2)
        shape = box(x, y, x + w, y + h)
        if rng.random() < 0.5:  # a notch: the line crosses the piece twice
            shape = shape.difference(box(x + w / 3, y + h / 4, x + 2 * w / 3, y + h + 1))
        shapes.append(affinity.rotate(shape, rng.uniform(0, 90)))
    pieces = [p for s in shapes for p in sf.polygons_of(s)]
    centres = np.asarray([p.bounds[1] + rng.uniform(-0.5, 1.5) * (p.bounds[3] - p.bounds[1])
                          for p in pieces])  # fmt: skip
    x_lo, x_hi = -100.0, 600.0
    at_once = sf._piece_lines(pieces, centres, x_lo, x_hi)
    edges = sf._scan_edges_of(pieces)
    one_by_one = [list(sf._sweeps_in_piece(p, e, float(c), x_lo, x_hi))
                  for p, e, c in zip(pieces, edges, centres)]  # fmt: skip
    assert at_once == one_by_one


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_scanlines_at_once_give_the_intervals_line_by_line(seed):
    """The direction estimate scans all band lines of a region in one pass: the same interval
    lengths, in the same order, as scanning the lines one by one (holes, lines through
    vertices, lines missing the region)."""
    from mavplan.planning.sweep_fitting import bands as sf

    rng = np.random.default_rng(seed)
    region = box(0, 0, 500, 300)
    for _ in range(10):
        x, y = rng.uniform(0, 480, 2)
        region = region.difference(affinity.rotate(box(x, y, x + 30, y + 25), rng.uniform(0, 90)))
    edges = sf.rotated_edges(sf.ring_segments(region), rng.uniform(0, math.pi))
    ys = np.sort(np.concatenate([rng.uniform(-400, 600, 40), edges[:5, 1], [edges[:, 1].min()]]))
    x_lo, x_hi = -700.0, 700.0
    one_by_one = [b - a for y in ys for a, b in sf.scan_intervals(edges, float(y), x_lo, x_hi)]
    assert sf.scan_interval_lengths(edges, ys, x_lo, x_hi).tolist() == one_by_one


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000), deg=st.floats(-360, 360))
def test_rotated_bounds_are_those_of_the_rotated_geometry(seed, deg):
    from mavplan.planning.sweep_fitting import bands as sf

    rng = np.random.default_rng(seed)
    piece = Polygon(rng.uniform(-3000, 3000, (int(rng.integers(3, 12)), 2))).convex_hull
    for angle in (deg, 0.0, 90.0, -90.0, 180.0):
        rotated = affinity.rotate(piece, angle, origin=(0, 0))
        assert sf.rotated_bounds(piece, angle) == rotated.bounds


def test_a_band_line_gives_each_sweep_the_free_intervals_it_reaches():
    from mavplan.planning.sweep_fitting import bands as sf

    rng = np.random.default_rng(3)
    region = box(0, 0, 900, 100)
    for x in rng.uniform(0, 880, 25):
        region = region.difference(box(x, 20, x + rng.uniform(2, 15), 80))
    cutter = sf.LineCutter(region, -10.0, 910.0)
    cut = cutter.intervals(50.0)
    assert len(cut) > 10
    for lo, hi in rng.uniform(-20, 920, (200, 2)):
        lo, hi = min(lo, hi), max(lo, hi)
        assert cutter.meeting(50.0, lo, hi) == [(a, b) for a, b in cut if b >= lo and a <= hi]
    assert cutter.meeting(50.0, *cut[3]) == [cut[3]]  # touching ends count


def _city_flight_space(rng, size=800.0, n=120):
    """A flight space like a city's: an area less many rotated, D_safe-rounded buildings."""
    holes = []
    for _ in range(n):
        x, y = rng.uniform(0, size, 2)
        w, h = rng.uniform(5, 50, 2)
        holes.append(
            affinity.rotate(box(x, y, x + w, y + h), rng.choice([0.0, 90.0, rng.uniform(0, 90)]))
        )
    holes = shapely.buffer(np.asarray(holes, dtype=object), rng.uniform(2, 10), quad_segs=4)
    return box(0, 0, size, size).difference(shapely.union_all(holes))


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_an_edge_grid_window_scans_as_the_region_clipped_to_it(seed):
    """Completion scans lines through small windows of a city's flight space from a grid of its
    edges: the same intervals as scanning the region clipped to the window (lines at any
    angle, windows at the area's sides and over holes, lines through vertices and along edges,
    where the grid declines and the caller clips)."""
    from mavplan.planning.sweep_fitting import bands as sf

    rng = np.random.default_rng(seed)
    region = _city_flight_space(rng)
    grid = sf.EdgeGrid(region, cell=float(rng.choice([16.0, 64.0, 200.0])))
    segments = sf.ring_segments(region)
    checked = declined = 0
    for _ in range(40):
        x, y = rng.uniform(-50, 800, 2)
        window = (x, y, x + rng.uniform(1, 200), y + rng.uniform(1, 200))
        lo = np.minimum(segments[:, :2], segments[:, 2:])
        hi = np.maximum(segments[:, :2], segments[:, 2:])
        meets = ((lo[:, 0] <= window[2]) & (hi[:, 0] >= window[0])
                 & (lo[:, 1] <= window[3]) & (hi[:, 1] >= window[1]))  # fmt: skip
        assert sorted(map(tuple, grid.near(window).tolist())) == sorted(
            map(tuple, segments[meets].tolist()))  # fmt: skip
        angle = float(rng.choice([0.0, math.pi / 2, rng.uniform(0, math.pi)]))
        clipped = shapely.make_valid(shapely.clip_by_rect(region, *window))
        edges = sf.rotated_edges(sf.ring_segments(clipped), angle)
        scan = grid.scanner(window, angle)
        near = sf.rotated_edges(grid.near(window), angle)
        # Lines anywhere, and through the window's vertices (of edges at any angle or along it).
        ys = [*rng.uniform(-1200, 1200, 5), *(near[:3, 1] if len(near) else [])]
        for line in ys:
            lo_x, hi_x = sorted(rng.uniform(-1200, 1200, 2))
            got = scan(float(line), lo_x, hi_x)
            if got is None:
                declined += 1
                continue
            want = sf.scan_intervals(edges, float(line), lo_x, hi_x)
            assert len(got) == len(want)
            assert np.allclose(np.asarray(got).reshape(-1, 2), np.asarray(want).reshape(-1, 2),
                               rtol=0, atol=1e-7)  # fmt: skip
            checked += 1
    assert checked > 100
    # A line along a building's side at 0 or 90 degrees: declined, not guessed.
    side = next(s for s in segments if s[1] == s[3] and abs(s[2] - s[0]) > 5)
    window = (min(s for s in side[[0, 2]]) - 5, side[1] - 5, max(side[[0, 2]]) + 5, side[1] + 5)
    assert grid.scanner(window, 0.0)(float(side[1]), -1e4, 1e4) is None


@pytest.mark.parametrize("seed", [0, 1])
def test_a_completion_rounds_remainder_piece_by_piece_is_the_remainder_of_the_union(seed):
    """Each uncovered piece less the strips over it is what the union of the pieces less the
    union of the strips leaves (strips over no piece, over one, and over several)."""
    from mavplan.planning.sweep_fitting import completion as sf

    rng = np.random.default_rng(seed)
    pieces = []
    for _ in range(40):
        x, y = rng.uniform(0, 1000, 2)
        w, h = rng.uniform(2, 30, 2)
        pieces.append(affinity.rotate(box(x, y, x + w, y + h), rng.uniform(0, 90)))
    pieces = sf.polygons_of(shapely.union_all(pieces))  # disjoint, as completion's are
    sweeps = [((x, y), (x + dx, y + dy)) for x, y, dx, dy in zip(
        rng.uniform(0, 1000, 60), rng.uniform(0, 1000, 60), rng.uniform(-20, 20, 60),
        rng.uniform(-20, 20, 60))]  # fmt: skip
    strips = sf.sweep_strips(sweeps, 15.0, 3.0)
    assert shapely.STRtree(strips).query(np.asarray(pieces, dtype=object)).size > 0
    expected = sf._uncovered(shapely.union_all(pieces), strips)
    got = sf._uncovered_pieces(pieces, strips)
    assert got.symmetric_difference(expected).area < 1e-6 * expected.area
    assert 0 < expected.area < shapely.union_all(pieces).area


def test_edge_orientations_find_a_rotated_street_grid_in_holes_and_parts():
    """The free space's tendency (§3.3) from every ring: a block's holes, a multipolygon's
    parts; lines and empty geometries are not areas and count for nothing."""
    import shapely
    from shapely.geometry import LineString, MultiPolygon

    from mavplan.planning.direction import edge_orientations

    towers = [box(x, y, x + 30, y + 12) for x in range(0, 400, 50) for y in range(0, 400, 40)]
    block = affinity.rotate(box(-50, -50, 450, 450).difference(shapely.union_all(towers)), 20,
                            origin=(0, 0))  # fmt: skip
    part = affinity.rotate(MultiPolygon([box(600, 0, 700, 5), box(800, 0, 900, 5)]), 20,
                           origin=(0, 0))  # fmt: skip
    noise = [LineString([(0, 0), (1000, 137)]), Polygon()]
    peaks = edge_orientations([block, part, *noise])
    # The grid's two directions fold onto 20° mod 90; the ±2° smoothing makes a plateau of
    # equal bins 18-22 for edges all at exactly 20°, whose first bin is taken.
    assert 18 <= round(math.degrees(peaks[0])) <= 22
    assert edge_orientations(noise) == []


def test_ring_segments_are_every_rings_edges_in_ring_order():
    """Each polygon's exterior then its interiors, every edge from one vertex to the next
    (the closing one included); lines and points in a collection have none."""
    from shapely.geometry import GeometryCollection, LineString, MultiPolygon

    from mavplan.planning.sweep_fitting import bands as sf

    courtyard = box(0, 0, 40, 30).difference(box(10, 10, 20, 20)).difference(box(25, 5, 35, 15))
    region = GeometryCollection([MultiPolygon([courtyard, box(50, 0, 60, 10)]),
                                 LineString([(0, 0), (5, 5)])])  # fmt: skip
    expected = []
    for poly in (courtyard, box(50, 0, 60, 10)):
        for ring in (poly.exterior, *poly.interiors):
            c = list(ring.coords)
            expected += [(*c[k], *c[k + 1]) for k in range(len(c) - 1)]
    assert [tuple(r) for r in sf.ring_segments(region).tolist()] == expected
    assert sf.ring_segments(Polygon()).shape == (0, 4)


@pytest.mark.parametrize("planner", ["mavplan", "bcd"])
def test_a_city_plans_the_same_twice_in_float_coordinates(planner):
    """A plan is a function of its problem (seeded), and its points are floats even where the
    altitude was given as an int."""
    from mavplan.planners import get_planner

    rng = np.random.default_rng(8)
    towers = []
    for _ in range(60):
        x, y = rng.uniform(0, 700, 2)
        w, h = rng.uniform(10, 45, 2)
        towers.append(LocalObstacle(box(x, y, x + w, y + h), float(rng.choice([30.0, 150.0]))))
    problem = Problem(box(0, 0, 700, 550), tuple(towers), (-40.0, -40.0),
                      footprint_imaging(40, 30, 60, 20, 70), Vehicle(), 0)  # fmt: skip
    first, second = (get_planner(planner).plan(problem) for _ in range(2))
    assert [(leg.kind, leg.points) for leg in first.legs] == [
        (leg.kind, leg.points) for leg in second.legs
    ]
    assert any(leg.kind == "connection" and len(leg.points) > 2 for leg in first.legs)
    assert {type(c) for leg in first.legs for p in leg.points for c in p} == {float}


def two_regions(d_safe: float = 2.0):
    """A 200 x 100 m AOI cut in two by a tall wall (x 95-105) across it; the flight space goes
    round the wall's ends (D_safe 2 m), so both regions are flown."""
    wall = LocalObstacle(box(95, -5, 105, 105), 100.0)
    problem = Problem(box(0, 0, 200, 100), (wall,), (-20.0, -20.0),
                      footprint_imaging(20, 30, 60), Vehicle(d_safe=d_safe))  # fmt: skip
    return problem, extract_free_space(problem)


def test_regions_on_one_band_grid_continue_each_others_spacing():
    """Each region fitted on its own centres its bands on its own span (95 m: lines 7.5 m in
    from its side), so the lines beside the wall are 25 m apart across it; on the AOI's grid
    every line of both regions is on one 20 m lattice, and each region is still imaged."""
    from mavplan.planning.sweep_fitting import fit_band_sweeps, sweep_strips

    problem, fs = two_regions()
    regions = sorted(shapely.get_parts(fs.target), key=lambda p: p.bounds[0])
    assert len(regions) == 2
    reach = 12.0

    def xs(grid):
        found = []
        for region in regions:
            bands = fit_band_sweeps(region, fs.flight, math.pi / 2, 20.0, reach, grid=grid)
            found.append(sorted({round(a[0], 6) for band in bands for a, _ in band}))
        return found

    own_left, own_right = xs(None)
    assert own_right[0] - own_left[-1] != pytest.approx(20.0)
    left, right = xs(fs.aoi)
    lattice = np.asarray(left + right)
    assert np.allclose((lattice - lattice[0]) / 20.0, np.round((lattice - lattice[0]) / 20.0))
    assert right[0] - left[-1] == pytest.approx(20.0)
    for region in regions:
        bands = fit_band_sweeps(region, fs.flight, math.pi / 2, 20.0, reach, grid=fs.aoi)
        strips = sweep_strips([s for band in bands for s in band], 20.0, reach)
        assert region.intersection(fs.reachable).difference(shapely.union_all(strips)).area < 1.0


def test_photos_of_sweeps_one_footprint_apart_are_all_in_their_union():
    """At 0 % side overlap neighbouring photo rectangles share their long edges but for float
    noise; their union must still hold every one of them (a 500 x 600 m Table 1 map without
    completion, where GEOS once dropped a 60 m wide strip of three whole sweeps)."""
    import sys
    from dataclasses import replace

    from examples import ROOT

    from mavplan.metrics import footprint_union
    from mavplan.planning import footprint_sweep as fsw

    sys.path.insert(0, str(ROOT / "benchmarks"))
    from maps import home_of, table1_map

    area, buildings = table1_map(500, 600, 300, "low", 0)
    problem = Problem(area, buildings, home_of(area), footprint_imaging(20, 30, 60),
                      Vehicle(d_safe=10.0))  # fmt: skip
    plan = FootprintSweepPlanner(replace(fsw.DEFAULT, complete_coverage=False)).plan(problem)
    union = footprint_union(plan.sweeps, plan.trigger_distance, plan.footprint)
    each = [footprint_union((s,), plan.trigger_distance, plan.footprint) for s in plan.sweeps]
    missing = shapely.difference(np.asarray(each, dtype=object), union)
    assert float(shapely.area(missing).max()) < 1e-3
