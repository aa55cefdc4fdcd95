"""Sweep connections (paper §3.6, Eq. 7–8) and the clearance rule they are checked against."""

import math
import time
from dataclasses import replace

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely import affinity
from shapely.geometry import LineString, Point, Polygon, box
from shapely.ops import nearest_points

from mavplan.camera import footprint_imaging
from mavplan.errors import PlanningError
from mavplan.model import Leg, Sweep, Vehicle
from mavplan.planning.clearance import (
    Violation,
    altitude_clear,
    is_clear,
    obstacle_set,
    path_violations,
    problem_obstacles,
    segment_violations,
)
from mavplan.planning.flown import flown_profile, slopes
from mavplan.planning.free_space import extract_free_space
from mavplan.planning.path_search import CORNER_MERGE_FRACTION, merge_corners, merged_corners
from mavplan.planning.problem import LocalObstacle, Problem
from mavplan.planning.waypoint_graph import (
    CLIMB_MARGIN_M,
    connect,
    connection,
    free_space,
    graph_context,
    option_counts,
    plan_connection,
    waypoint_graph,
)
from mavplan.planning.waypoint_graph.options import _deep_inside, _side_routes

ALT = 60.0
D = 10.0
AREA = box(0, 0, 600, 400)
MULTIROTOR = Vehicle()


def context(obstacles, area=AREA, vehicle=MULTIROTOR):
    img = footprint_imaging(40, 30, ALT, 20, 70)
    problem = Problem(area, tuple(obstacles), (0.0, 0.0), img, vehicle)
    model = extract_free_space(problem)
    rule = obstacle_set(problem_obstacles(problem), vehicle.d_safe)
    return graph_context(problem, free_space(model.flight), rule, model)


def assert_safe(ctx, found):
    """The connection keeps the rule as flown (climbs at the vehicle's rate), H_max, and (where
    flat) the 2D free space."""
    vehicle = ctx.problem.vehicle
    flown = flown_profile(found.points, *slopes(vehicle), not vehicle.is_fixed_wing)
    assert path_violations(ctx.obstacles, flown) == []
    assert max(p[2] for p in found.points) <= ctx.h_max + 1e-9
    xy = [p[:2] for p in found.points]
    if found.option == "top":
        assert ctx.boundary.covers(LineString(xy))
    elif len(set(xy)) > 1:
        assert ctx.tolerant.covers(LineString(xy))


# --- clearance rule -------------------------------------------------------------------------


BLOCK = LocalObstacle(box(0, 0, 20, 20), 50.0, "block")


def test_slanted_segment_dipping_below_the_roof_is_caught_over_the_exact_stretch():
    rule = obstacle_set([BLOCK], D)
    # Descends from 70 m to 40 m over x = −30 … 50; below 60 m (roof + D_safe) from x = −10/3,
    # in the D_safe zone (x < 30) up to x = 30.
    found = segment_violations(rule, (-30, 10, 70), (50, 10, 40))
    assert [v.obstacle for v in found] == [0]
    expected = (30 + 10 / 3) * math.hypot(80, 30) / 80
    assert found[0].length_m == pytest.approx(expected, rel=1e-9)
    # Both ends above 60 m: a straight segment cannot dip in between.
    assert segment_violations(rule, (-30, 10, 75), (50, 10, 61)) == []
    # Exactly roof + D_safe is safe (the rule is strict).
    assert segment_violations(rule, (-30, 10, 60), (50, 10, 60)) == []
    assert segment_violations(rule, (-30, 10, 59.99), (50, 10, 59.99)) != []


@pytest.mark.parametrize("bearing_deg", [45.0, 30.0, 5.6, 84.4])
def test_corner_clearance_is_a_true_circle(bearing_deg):
    rule = obstacle_set([BLOCK], D)
    ux, uy = math.cos(math.radians(bearing_deg)), math.sin(math.radians(bearing_deg))
    for r, unsafe in ((9.99, True), (10.01, False)):
        c = (20 + r * ux, 20 + r * uy, 30.0)
        assert bool(segment_violations(rule, c, c)) is unsafe, r
        # A segment tangent to the circle of radius r around the corner, through c.
        p = (c[0] - 20 * uy, c[1] + 20 * ux, 30.0)
        q = (c[0] + 20 * uy, c[1] - 20 * ux, 30.0)
        found = segment_violations(rule, p, q)
        assert bool(found) is unsafe, r
        if unsafe:  # the chord of the true circle, not of a polygonal buffer
            assert found[0].length_m == pytest.approx(2 * math.sqrt(D**2 - r**2), rel=1e-6)


def test_d_safe_inflation_keeps_d_safe_at_every_corner_angle():
    """The enlarged obstacle's boundary is nowhere closer than D_safe to the footprint, whatever
    the corner's turn: GEOS draws an arc of up to 1.5 quanta as one chord (a 67.5° turn at
    quad_segs = 2 put the boundary at 0.83 D_safe before the factor accounted for it)."""
    from mavplan.planning.free_space import inflate

    for turn in np.arange(1.0, 180.0, 0.5):
        half = math.radians(180.0 - turn) / 2
        wedge = Polygon([(0, 0), (100 * math.cos(half), 100 * math.sin(half)),
                         (100 * math.cos(half), -100 * math.sin(half))])  # fmt: skip
        ring = np.asarray(inflate(wedge, D).exterior.coords)
        t = np.linspace(0.0, 1.0, 21)[:, None, None]
        samples = (ring[:-1] + t * (ring[1:] - ring[:-1])).reshape(-1, 2)
        assert shapely.distance(wedge, shapely.points(samples)).min() >= D, turn


def test_exact_circle_catches_what_a_polygonal_buffer_misses():
    # quad_segs=8 puts buffer vertices every 11.25°; mid-chord the polygon lies 4.8 cm inside the
    # circle, so a point 9.99 m from the corner there is outside the buffer yet unsafe.
    bearing = math.radians(11.25 / 2)
    c = (20 + 9.99 * math.cos(bearing), 20 + 9.99 * math.sin(bearing))
    assert not BLOCK.footprint.buffer(D, quad_segs=8).contains(Point(c))
    assert segment_violations(obstacle_set([BLOCK], D), (*c, 30.0), (*c, 30.0))


def test_no_fly_zones_have_no_ceiling():
    nfz = LocalObstacle(box(-30, -30, 30, 30).difference(BLOCK.footprint), math.inf, "nfz")
    rule = obstacle_set([BLOCK, nfz], D)
    # 5 m above its north edge, 5000 m up: the edge plus two corner chords of the D_safe circle.
    assert segment_violations(rule, (-50, 35, 5000), (50, 35, 5000)) == [
        Violation(1, pytest.approx(60 + 2 * math.sqrt(D**2 - 5**2)))
    ]
    assert segment_violations(rule, (-50, 41, 20), (50, 41, 20)) == []
    # Vertical climb beside the NFZ: every metre of it violates.
    assert segment_violations(rule, (0, 35, 0), (0, 35, 400)) == [Violation(1, 400.0)]
    assert altitude_clear(rule, (-50, 35), (50, 35)) == math.inf


def test_vertical_segments_points_and_interiors():
    rule = obstacle_set([BLOCK], D)
    # Vertical climb 5 m from the wall, 20 → 80 m: in violation up to 60 m.
    assert segment_violations(rule, (25, 10, 20), (25, 10, 80)) == [Violation(0, 40.0)]
    assert path_violations(rule, [(25, 10, 20)]) == [Violation(0, 0.0)]
    assert path_violations(rule, [(25, 10, 61)]) == []
    big = obstacle_set([LocalObstacle(box(0, 0, 1000, 1000), 30.0)], D)
    # Deep inside a footprint, hundreds of metres from any edge.
    found = segment_violations(big, (400, 400, 10), (600, 500, 10))
    assert found == [Violation(0, pytest.approx(math.hypot(200, 100)))]


def test_courtyard_is_free_beyond_d_safe_from_its_walls():
    ring = Polygon(box(0, 0, 200, 200).exterior.coords, [box(50, 50, 150, 150).exterior.coords])
    rule = obstacle_set([LocalObstacle(ring, 30.0)], D)
    assert segment_violations(rule, (70, 100, 10), (130, 100, 10)) == []
    assert segment_violations(rule, (55, 100, 10), (130, 100, 10)) == [
        Violation(0, pytest.approx(5.0))
    ]
    assert segment_violations(rule, (-20, 100, 10), (220, 100, 10)) == [
        Violation(0, pytest.approx(140.0))
    ]


def test_altitude_clear_is_the_highest_roof_in_reach_plus_d_safe():
    rule = obstacle_set(
        [BLOCK, LocalObstacle(box(100, 0, 120, 20), 30.0), LocalObstacle(box(0, 60, 20, 80), 90)],
        D,
    )
    assert altitude_clear(rule, (-20, 25), (140, 25)) == 60.0  # 5 m from both, 40 m from the tall
    assert altitude_clear(rule, (-20, 30.01), (140, 30.01)) == 0.0
    assert altitude_clear(rule, (-20, 52), (140, 52)) == 100.0  # 8 m from the tall one
    level = altitude_clear(rule, (-20, 25), (140, 25))
    assert is_clear(rule, [(-20, 25, level), (140, 25, level)])
    assert not is_clear(rule, [(-20, 25, level - 0.01), (140, 25, level - 0.01)])


def _random_footprint(x, y, w, h, angle, round_):
    shape = box(x, y, x + w, y + h)
    if round_:
        shape = Point(x, y).buffer(w / 2, quad_segs=5)
    return affinity.rotate(shape, angle, origin="centroid")


@settings(max_examples=50, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.floats(-60, 60),
            st.floats(-60, 60),
            st.floats(2, 50),
            st.floats(2, 50),
            st.floats(0, 90),
            st.booleans(),
            st.floats(0, 80),
        ),
        min_size=1,
        max_size=4,
    ),
    st.tuples(*[st.floats(-100, 100)] * 4, st.floats(0, 120), st.floats(0, 120)),
)
def test_exact_lengths_match_dense_sampling(shapes, seg):
    obstacles = [
        LocalObstacle(_random_footprint(x, y, w, h, ang, rnd), height)
        for x, y, w, h, ang, rnd, height in shapes
    ]
    rule = obstacle_set(obstacles, D)
    p = np.array([seg[0], seg[1], seg[4]])
    q = np.array([seg[2], seg[3], seg[5]])
    n = 4000
    t = (np.arange(n) + 0.5) / n
    samples = p + t[:, None] * (q - p)
    length = float(np.linalg.norm(q - p))
    found = dict(path_violations(rule, [tuple(p), tuple(q)]))
    for i, o in enumerate(obstacles):
        dist = shapely.distance(o.footprint, shapely.points(samples[:, :2]))
        unsafe = (dist < D) & (samples[:, 2] < o.height + D)
        sampled = unsafe.mean() * length
        # Each violating stretch's ends are resolved to one sample; a few stretches at most.
        assert found.get(i, 0.0) == pytest.approx(sampled, abs=8 * length / n + 1e-6)


def test_a_long_path_against_two_thousand_buildings_checks_in_well_under_a_second():
    rng = np.random.default_rng(7)
    buildings = []
    for _ in range(2000):
        x, y = rng.uniform(0, 2000, 2)
        w, h = rng.uniform(10, 40, 2)
        shape = affinity.rotate(box(x, y, x + w, y + h), rng.uniform(0, 90))
        buildings.append(LocalObstacle(shape, rng.uniform(5, 120)))
    rule = obstacle_set(buildings, D)
    xy = np.cumsum(rng.normal(0, 60, (500, 2)), axis=0) + 1000
    path = np.column_stack([xy, rng.uniform(20, 130, 500)])
    t0 = time.perf_counter()
    path_violations(rule, path)
    assert time.perf_counter() - t0 < 1.0


# --- connections (Algorithm 1, Eq. 7) -------------------------------------------------------


def test_clear_segment_is_straight():
    ctx = context([LocalObstacle(box(250, 150, 350, 230), 120.0)])
    found = plan_connection(ctx, (100, 50, ALT), (500, 60, ALT))
    assert found.option == "straight"
    assert found.points == ((100, 50, ALT), (500, 60, ALT))
    assert found.climb == 0.0


def test_overflown_low_building_does_not_block():
    ctx = context([LocalObstacle(box(250, 150, 350, 230), ALT - D)])  # top + D_safe = altitude
    assert plan_connection(ctx, (150, 200, ALT), (450, 200, ALT)).option == "straight"


def test_asymmetric_box_is_passed_on_its_nearer_side():
    # The line y = 200 crosses the box 30 m from its north face and 50 m from its south face.
    ctx = context([LocalObstacle(box(250, 150, 350, 230), 120.0)])
    east = plan_connection(ctx, (150, 200, ALT), (450, 200, ALT))
    costs = dict(east.candidates)
    assert east.option == "left"  # heading east, north is on the left
    assert costs["left"] < costs["right"] < costs["top"]
    assert all(p[1] >= 200 for p in east.points)
    assert all(p[2] == ALT for p in east.points)
    west = plan_connection(ctx, (450, 200, ALT), (150, 200, ALT))
    assert west.option == "right"
    assert west.length == pytest.approx(east.length)
    # Eq. 8: the detour hugs the zone of D_safe plus the tracking margin (at most the
    # inflation's chord factor beyond it).
    gap = LineString([p[:2] for p in east.points]).distance(box(250, 150, 350, 230))
    assert MULTIROTOR.clearance <= gap < 1.1 * MULTIROTOR.clearance


def test_wide_low_obstacle_is_climbed_over_when_that_is_shorter():
    ctx = context([LocalObstacle(box(250, 20, 350, 380), 70.0)])
    found = plan_connection(ctx, (150, 200, ALT), (450, 200, ALT))
    assert found.option == "top"
    costs = dict(found.candidates)
    assert costs["top"] < min(costs["left"], costs["right"])
    level = 70.0 + D + CLIMB_MARGIN_M
    assert found.climb == pytest.approx(level - ALT)
    a, c, d, b = found.points
    assert c[2] == d[2] == level
    # c and d are the entry and exit of the D_safe zone: the climb is complete before it.
    assert c[0] < 250 - D and d[0] > 350 + D
    assert found.length == pytest.approx(math.dist(a, c) + math.dist(c, d) + math.dist(d, b))
    assert_safe(ctx, found)


def test_climb_ends_earlier_when_the_slanted_leg_would_clip_an_obstacle():
    # A mast the 2D free space does not know of (only the rule's obstacle set has it), under the
    # slanted climb: 30 m from a the climb is at ~67 m, below the mast's 62 + D_safe. Climbing
    # is no steeper than the vehicle's climb rate over its speed (PX4: 3 m/s at 5 m/s), which
    # is still too low at the mast's zone edge (x = 168): the multirotor climbs in place at a.
    ctx = context([LocalObstacle(box(250, 20, 350, 380), 70.0)])
    mast = LocalObstacle(box(178, 198, 182, 202), 62.0, "mast")
    rule = obstacle_set((*problem_obstacles(ctx.problem), mast), D)
    ctx = graph_context(ctx.problem, ctx.space, rule)
    found = plan_connection(ctx, (150, 200, ALT), (450, 200, ALT))
    assert found.option == "top"
    level = 70.0 + D + CLIMB_MARGIN_M
    climb_end = next(p for p in found.points if p[2] == pytest.approx(level))
    assert climb_end[0] < 178 - D
    assert_safe(ctx, found)
    # A vehicle that climbs faster ends its slanted climb at full slope before the mast's zone.
    quick = replace(ctx.problem, vehicle=Vehicle(climb_rate=10.0))
    ctx = graph_context(quick, ctx.space, rule)
    found = plan_connection(ctx, (150, 200, ALT), (450, 200, ALT))
    a, climb_end = found.points[:2]
    assert climb_end[2] == pytest.approx(level)
    assert 150 < climb_end[0] < 178 - D
    assert (level - ALT) / (climb_end[0] - a[0]) == pytest.approx(10.0 / 5.0)
    assert_safe(ctx, found)


def test_top_is_rejected_above_h_max():
    ctx = context([LocalObstacle(box(250, 20, 350, 380), 70.0)], vehicle=Vehicle(h_max=75.0))
    found = plan_connection(ctx, (150, 200, ALT), (450, 200, ALT))
    assert found.option in ("left", "right")
    assert "top" not in dict(found.candidates)
    assert found.climb == 0.0
    assert_safe(ctx, found)


def test_no_fly_zone_is_never_overflown():
    ctx = context([LocalObstacle(box(250, 20, 350, 380), math.inf)])
    found = plan_connection(ctx, (150, 200, ALT), (450, 200, ALT))
    assert found.option in ("left", "right")
    assert_safe(ctx, found)


def test_two_blocking_obstacles_fall_back_to_the_visibility_path():
    ctx = context(
        [LocalObstacle(box(200, 150, 260, 250), 140.0), LocalObstacle(box(340, 150, 400, 250), 140)]
    )
    found = plan_connection(ctx, (100, 200, ALT), (500, 200, ALT))
    assert found.option == "visibility"  # 140 + 10.5 > H_max: no way over
    assert_safe(ctx, found)


def test_two_low_wide_obstacles_are_climbed_over_together():
    ctx = context(
        [LocalObstacle(box(200, 20, 260, 380), 70.0), LocalObstacle(box(340, 20, 400, 380), 80.0)]
    )
    found = plan_connection(ctx, (100, 200, ALT), (500, 200, ALT))
    assert found.option == "top"
    assert {o for o, _ in found.candidates} == {"top", "visibility"}
    assert max(p[2] for p in found.points) == pytest.approx(80 + D + CLIMB_MARGIN_M)
    assert_safe(ctx, found)


def test_endpoint_inside_the_hull_uses_the_visibility_path_for_the_sides():
    u_shape = Polygon(
        [(200, 100), (400, 100), (400, 300), (360, 300), (360, 140), (240, 140), (240, 300),
         (200, 300)]
    )  # fmt: skip
    ctx = context([LocalObstacle(u_shape, 120.0)], vehicle=Vehicle(h_max=100.0))
    found = plan_connection(ctx, (300, 250, ALT), (300, 20, ALT))  # from inside the U
    assert found.option == "visibility"
    assert_safe(ctx, found)
    # Found around the U alone, it is still the shortest path in the whole free space.
    whole = connect(ctx.space, (300, 250), (300, 20), window=False)
    assert found.length == pytest.approx(LineString(whole).length)
    assert max(p[1] for p in found.points) >= 300 + D  # out through the U's mouth
    ctx = context([LocalObstacle(u_shape, 80.0)])
    found = plan_connection(ctx, (300, 250, ALT), (300, 20, ALT))
    assert found.option == "top"
    assert {o for o, _ in found.candidates} == {"top", "visibility"}
    assert_safe(ctx, found)


def test_points_deep_in_a_hull_have_no_side_routes_and_points_on_its_ring_have():
    """The quick test that skips the side routes agrees with building them."""
    u_shape = Polygon(
        [(200, 100), (400, 100), (400, 300), (360, 300), (360, 140), (240, 140), (240, 300),
         (200, 300)]
    )  # fmt: skip
    ctx = context([LocalObstacle(u_shape, 120.0)])
    hull = ctx.hulls[0]
    far = (300.0, 20.0)
    ring = shapely.get_coordinates(hull.exterior)[:-1]
    on_ring = [tuple(v) for v in ring] + [tuple((ring[i] + ring[i + 1]) / 2) for i in range(3)]
    grid = [(float(x), float(y)) for x in range(180, 430, 7) for y in range(80, 330, 7)]
    deep = [p for p in grid if _deep_inside(ctx, 0, p, far)]
    assert 50 < len(deep) < len(grid)
    assert all(_side_routes(hull, p, far) == [] for p in deep)
    assert not any(_deep_inside(ctx, 0, p, far) for p in on_ring)
    # Outside the hull, with the hull in the way to b: a extreme point of the hull of both.
    behind = [p for p in grid if not hull.buffer(1e-3).covers(Point(p))
              and LineString([p, far]).crosses(hull)]  # fmt: skip
    assert behind and all(len(_side_routes(hull, p, far)) == 2 for p in behind)


def test_cluster_spaces_kept_between_connections_give_the_connections_of_fresh_contexts():
    u_shape = Polygon(
        [(200, 100), (400, 100), (400, 300), (360, 300), (360, 140), (240, 140), (240, 300),
         (200, 300)]
    )  # fmt: skip
    towers = [LocalObstacle(u_shape, 120.0), LocalObstacle(box(460, 120, 520, 260), 150.0),
              LocalObstacle(box(60, 250, 140, 330), 150.0)]  # fmt: skip
    pairs = [((300, 250, ALT), (300, 20, ALT)), ((430, 190, ALT), (560, 200, ALT)),
             ((100, 200, ALT), (100, 380, ALT)), ((20, 300, ALT), (180, 290, ALT)),
             ((300, 250, ALT), (300, 20, ALT))]  # fmt: skip
    fresh = [plan_connection(context(towers, vehicle=Vehicle(h_max=100.0)), a, b)
             for a, b in pairs]  # fmt: skip
    assert {c.option for c in fresh} >= {"visibility"}
    kept = context(towers, vehicle=Vehicle(h_max=100.0))
    assert [plan_connection(kept, a, b) for a, b in pairs] == fresh


def merged(ctx, found):
    """The connection as the planner flies it: its bends merged into corners."""
    legs = merged_corners(ctx.problem, (Leg(found.points, "connection"),), ctx.space)
    return legs[0].points


def test_a_detour_turns_once_at_each_corner_it_passes():
    # Around the long side of a tower: two building corners, so two turns (the D_safe zone's
    # rounded corners alone give three bends each), still clear, and at most the allowance longer.
    for angle, corners in ((0, 2), (30, 1)):  # rotated by 30° the taut path passes one corner
        ctx = context([LocalObstacle(affinity.rotate(box(250, 170, 350, 230), angle), 140.0)])
        found = plan_connection(ctx, (150, 200, ALT), (450, 200, ALT))
        assert found.option in ("left", "right") and len(found.points) > 2 + corners
        flown = merged(ctx, found)
        assert len(flown) == 2 + corners
        assert (flown[0], flown[-1]) == (found.points[0], found.points[-1])
        assert path_violations(ctx.obstacles, flown) == []
        assert ctx.tolerant.covers(LineString([p[:2] for p in flown]))
        allowance = (len(found.points) - len(flown)) * CORNER_MERGE_FRACTION * D
        assert found.length < LineString(flown).length <= found.length + allowance


def test_merge_corners_takes_the_mitre_point_only_where_it_is_free_and_cheap():
    bend = [(0.0, 0.0), (10.0, 0.0), (14.0, 4.0), (14.0, 14.0)]  # two 45° bends
    s_bend = [(0.0, 0.0), (10.0, 0.0), (14.0, 4.0), (24.0, 4.0)]  # no mitre point
    open_space = free_space(box(-1, -1, 20, 20))
    assert merge_corners(open_space, [bend, s_bend], 3.0) == [
        [(0.0, 0.0), (14.0, 0.0), (14.0, 14.0)], s_bend
    ]
    # The corner would add 4 + 4 − 5.66 = 2.34 m: over a 2 m allowance it stays rounded.
    assert merge_corners(open_space, [bend], 2.0) == [bend]
    # Something in the way of the mitre point, or a clearance veto: rounded too.
    blocked = free_space(box(-1, -1, 20, 20).difference(box(13.5, -0.5, 14.5, 0.5)))
    assert merge_corners(blocked, [bend], 3.0) == [bend]
    veto = lambda stretches: np.zeros(len(stretches), bool)  # noqa: E731
    assert merge_corners(open_space, [bend], 3.0, veto) == [bend]


def _merge_one_by_one(space, routes, max_added):
    """merge_corners as first written: one merge per route per round, each tested alone."""
    from mavplan.planning.path_search.corners import _mitre
    from mavplan.planning.waypoint_graph import is_free

    out = []
    for route in routes:
        route, i = [tuple(map(float, p)) for p in route], 1
        while i + 2 < len(route):
            corner = _mitre(route[i - 1], route[i], route[i + 1], route[i + 2])
            added = (math.dist(route[i], corner) + math.dist(corner, route[i + 1])
                     - math.dist(route[i], route[i + 1])) if corner else math.inf  # fmt: skip
            if added <= max_added and is_free(space, route[i], corner) and is_free(
                space, corner, route[i + 1]
            ):
                route[i : i + 2] = [corner]
            else:
                i += 1
        out.append(route)
    return out


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_corners_merged_in_chains_are_those_merged_one_at_a_time(seed):
    """Rounded corners (many bends) around towers, some mitre points blocked by a neighbour."""
    rng = np.random.default_rng(seed)
    towers = [box(x, y, x + 30, y + 30) for x, y in rng.uniform(20, 350, (6, 2))]
    space = free_space(box(-50, -50, 450, 450).difference(shapely.union_all(towers)))
    routes = []
    for tower in towers:
        ring = shapely.get_coordinates(tower.buffer(rng.uniform(3, 12), quad_segs=4).exterior)
        k = int(rng.integers(0, len(ring) - 8))
        routes.append([tuple(p) for p in ring[k : k + int(rng.integers(4, 9))]])
    for max_added in (0.5, 3.0, 50.0):
        one_by_one = _merge_one_by_one(space, routes, max_added)
        assert merge_corners(space, routes, max_added) == one_by_one


def test_side_blocked_by_a_neighbour_is_not_taken():
    # The north detour's first tangent would cross a second tower (a cluster of its own, clear of
    # the straight line); too tall to climb over, so only south remains.
    tower = LocalObstacle(box(250, 170, 350, 230), 140.0)
    neighbour = LocalObstacle(box(185, 218, 195, 228), 140.0)
    ctx = context([tower, neighbour])
    found = plan_connection(ctx, (150, 200, ALT), (450, 200, ALT))
    assert "left" not in dict(found.candidates)
    assert found.option == "right"
    assert_safe(ctx, found)


def test_connection_and_waypoint_graph_join_sweeps():
    ctx = context([LocalObstacle(box(250, 150, 350, 230), 120.0)])
    around = connection(ctx, (150, 200, ALT), (450, 200, ALT))
    assert around == plan_connection(ctx, (150, 200, ALT), (450, 200, ALT)).points
    assert len(around) > 2
    assert connection(ctx, (100, 50, ALT), (500, 60, ALT)) == ((100, 50, ALT), (500, 60, ALT))
    sweeps = [
        Sweep((20, 200, ALT), (150, 200, ALT)),
        Sweep((450, 200, ALT), (580, 200, ALT)),
        Sweep((580, 50, ALT), (20, 50, ALT)),
    ]
    joined = waypoint_graph(ctx, sweeps)
    assert [c.option for c in joined] == ["left", "straight"]
    assert joined[0].leg().kind == "connection"
    assert option_counts(joined) == {
        "straight": 1, "left": 1, "right": 0, "top": 0, "visibility": 0
    }  # fmt: skip


def test_line_leaving_the_flight_boundary_goes_round_the_corner_not_over_it():
    l_shape = Polygon([(0, 0), (600, 0), (600, 100), (100, 100), (100, 600), (0, 600)])
    ctx = context([], area=l_shape)
    found = plan_connection(ctx, (550, 50, ALT), (50, 550, ALT))
    assert found.option == "visibility"
    assert len(found.points) == 3
    assert_safe(ctx, found)


def test_endpoint_in_a_d_safe_zone_is_an_error():
    ctx = context([LocalObstacle(box(250, 150, 350, 230), 140.0)])
    with pytest.raises(PlanningError, match="no collision-free connection"):
        plan_connection(ctx, (245, 200, ALT), (450, 200, ALT))


@settings(max_examples=50, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.floats(80, 520),
            st.floats(60, 340),
            st.floats(10, 120),
            st.floats(10, 120),
            st.floats(0, 90),
            st.one_of(st.floats(55, 160), st.just(math.inf)),
        ),
        min_size=1,
        max_size=3,
    ),
    st.tuples(*[st.floats(0, 1)] * 4),
    st.sampled_from([90.0, 150.0]),
)
def test_every_connection_keeps_the_clearance_rule(boxes, ends, h_max):
    obstacles = [
        LocalObstacle(affinity.rotate(box(x, y, x + w, y + h), ang, origin="centroid"), height)
        for x, y, w, h, ang, height in boxes
    ]
    ctx = context(obstacles, vehicle=Vehicle(h_max=h_max))
    region = ctx.space.region

    def in_free(u, v):
        p = Point(u * 600, v * 400)
        return nearest_points(region, p)[0] if not region.covers(p) else p

    a, b = in_free(*ends[:2]), in_free(*ends[2:])
    try:
        found = plan_connection(ctx, (a.x, a.y, ALT), (b.x, b.y, ALT))
    except PlanningError:
        return  # free space split and no way over: reported, not flown
    assert found.points[0] == (a.x, a.y, ALT) and found.points[-1] == (b.x, b.y, ALT)
    assert_safe(ctx, found)
    if found.candidates:  # Eq. 7: the cheapest valid option
        assert found.length == pytest.approx(min(cost for _, cost in found.candidates))
    # The planner's lazy evaluation (shortest first, hopeless options skipped) flies the same.
    lazy = plan_connection(ctx, (a.x, a.y, ALT), (b.x, b.y, ALT), exhaustive=False)
    assert (lazy.option, lazy.points) == (found.option, found.points)


def test_is_clear_agrees_with_path_violations_near_obstacles():
    """is_clear's quick accept never hides a violation: same verdict as the exact measure."""
    towers = [
        LocalObstacle(box(100, 100, 160, 140), 80.0, "a"),
        LocalObstacle(Polygon([(300, 100), (360, 130), (320, 190)]), 40.0, "b"),
        LocalObstacle(box(420, 250, 470, 300), math.inf, "nfz"),
    ]
    rule = obstacle_set(towers, D)
    rng = np.random.default_rng(7)
    for _ in range(400):
        k = int(rng.integers(1, 4))
        pts = np.column_stack([rng.uniform(50, 520, (k, 2)), rng.uniform(0, 120, k)])
        if k > 1 and rng.random() < 0.3:
            pts[1, :2] = pts[0, :2]  # a vertical climb
        points = [tuple(p) for p in pts]
        assert is_clear(rule, points) == (path_violations(rule, points) == [])


def test_windowed_visibility_search_matches_the_unbounded_one():
    """The bounded A* of a connect window returns the whole region's shortest path; so do a
    search given a bound, right or wrong (a wrong one: searched again without it), and a reused
    space's precomputed tangent graph."""
    from mavplan.planning.waypoint_graph import visibility as C

    blocks = [
        box(100 + 80 * i, 60 + 50 * (i % 3), 140 + 80 * i, 300 - 30 * (i % 2)) for i in range(5)
    ]
    region = box(0, 0, 600, 400).difference(shapely.union_all(blocks))
    a, b = (20.0, 200.0), (580.0, 180.0)
    space = C.free_space(region)
    exact = C.connect(space, a, b, window=False)
    length = LineString(exact).length
    assert len(exact) > 2 and length > math.dist(a, b) + 1.0  # a detour round the blocks
    assert C.connect(space, a, b) == exact
    for bound in (length, length + 50.0, length - 1.0):
        assert C.connect(space, a, b, window=False, bound=bound) == exact
    reused = C.free_space(region)
    graph = C.tangent_graph(reused)
    for _ in range(2):
        assert C.connect(reused, a, b, window=False, graph=graph) == exact
        assert C.connect(reused, a, b, window=False, bound=length, graph=graph) == exact
    with pytest.raises(PlanningError, match="no collision-free connection"):
        C.connect(C.free_space(box(0, 0, 600, 400).difference(box(290, -1, 310, 401))), a, b)


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    n=st.integers(1, 8),
)
def test_tangent_filter_keeps_the_shortest_path(seed, n):
    """Relaxing only segments that touch the boundary at both ends (the tangent visibility graph)
    finds paths exactly as short as relaxing every visible segment, round concave blocks too."""
    from dataclasses import replace

    from mavplan.planning.waypoint_graph import visibility as C

    rng = np.random.default_rng(seed)
    blocks = []
    for _ in range(n):
        x, y = rng.uniform(60, 520), rng.uniform(60, 320)
        w, h = rng.uniform(20, 90, 2)
        shape = box(x, y, x + w, y + h)
        if rng.random() < 0.5:  # a U: the block with a notch
            shape = shape.difference(box(x + w / 3, y + h / 3, x + 2 * w / 3, y + h + 1))
        blocks.append(affinity.rotate(shape, rng.uniform(0, 90)))
    region = box(0, 0, 600, 400).difference(shapely.union_all(blocks).buffer(3, quad_segs=2))
    space = C.free_space(region)
    unfiltered = replace(space, neighbours=np.full_like(space.neighbours, np.nan))
    for _ in range(4):
        a, b = (tuple(rng.uniform((0, 0), (600, 400))) for _ in range(2))
        if not (C.is_free(space, a, a) and C.is_free(space, b, b)):
            continue
        try:
            every = LineString(C.connect(unfiltered, a, b, window=False)).length
        except PlanningError:
            with pytest.raises(PlanningError):
                C.connect(space, a, b, window=False)
            with pytest.raises(PlanningError):
                C.connect(space, a, b, window=False, graph=C.reusable_graph(space))
            continue
        whole = C.connect(space, a, b, window=False)
        assert LineString(whole).length == pytest.approx(every, abs=1e-6)
        assert LineString(C.connect(space, a, b)).length == pytest.approx(every, abs=1e-6)
        # precomputed graph: the very same path
        assert C.connect(space, a, b, window=False, graph=C.reusable_graph(space)) == whole


def test_a_path_through_a_building_never_becomes_a_plan():
    """Whatever a planner hands over, assemble_plan refuses a path that breaks the rule."""
    from mavplan.planning.path_search import assemble_plan

    tower = LocalObstacle(box(250, 170, 350, 230), 140.0, "tower")
    ctx = context([tower])
    model = extract_free_space(ctx.problem)
    through = (Leg(((150.0, 200.0, ALT), (450.0, 200.0, ALT)), "sweep"),)
    with pytest.raises(PlanningError, match="inside the D_safe zone of tower"):
        assemble_plan(ctx.problem, through, model, planner="x", direction_deg=0.0, timings={})
    around = plan_connection(ctx, (150, 200, ALT), (450, 200, ALT))
    plan = assemble_plan(ctx.problem, (Leg(around.points, "connection"),), model, planner="x",
                         direction_deg=0.0, timings={})  # fmt: skip
    assert plan.legs[0].points == around.points


def test_corners_are_merged_for_multirotors_and_a_fixed_wings_bends_spaced():
    # A fixed wing rounds each corner on its turn radius (cutting inside it): it keeps the
    # zone's chord bends, which stay closer to the planned line than one sharp corner, but no
    # two of its waypoints closer than its waypoint spacing (10 m: PX4's NAV_ACC_RAD).
    from mavplan.planning.path_search import build_path

    tower = LocalObstacle(box(250, 170, 350, 230), 140.0)
    sweeps = [((100.0, 200.0), (150.0, 200.0)), ((450.0, 200.0), (500.0, 200.0))]
    bends = {}
    plane = Vehicle(kind="fixedwing", turn_radius=20.0)
    for vehicle in (MULTIROTOR, plane):
        ctx = context([tower], vehicle=vehicle)
        legs = build_path(ctx.problem, sweeps, ctx.space)
        connections = [leg for leg in legs if leg.kind == "connection"]
        detour = next(leg for leg in connections if leg.start[0] < 250 < 350 < leg.end[0])
        bends[vehicle.kind] = len(detour.points) - 2
        assert path_violations(ctx.obstacles, detour.points) == []
        steps = [math.dist(p[:2], q[:2]) for p, q in zip(detour.points, detour.points[1:])]
        assert min(steps) >= vehicle.waypoint_spacing
    assert plane.waypoint_spacing == 10.0
    assert bends["multirotor"] == 2 <= bends["fixedwing"]


def test_a_path_through_a_d_safe_zone_is_never_handed_on():
    """The final check every planner's plan passes (assemble_plan): a path that runs through a
    zone raises, naming the obstacle and the metres inside it; a clear one passes."""
    from mavplan.planning.path_search.assemble import _verify_clearance

    tower = LocalObstacle(box(1000, 40, 1010, 60), 200.0, "tower")
    problem = Problem(box(0, 0, 2000, 100), (tower,), (0.0, 0.0),
                      footprint_imaging(40, 30, ALT, 20, 70), MULTIROTOR)  # fmt: skip
    _verify_clearance(problem, (Leg(((0.0, 5.0, ALT), (2000.0, 5.0, ALT)), "connection"),))
    # Inside the zone for 10 m of tower and 2 × (D_safe 10 m + the tracking margin 2 m).
    through = tuple((2000.0 * k / 4000, 50.0, ALT) for k in range(4001))
    with pytest.raises(PlanningError, match=r"runs 34\.0 m inside the D_safe zone of tower"):
        _verify_clearance(problem, (Leg(through, "connection"),))


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_reflex_vertices_are_the_corners_turning_away_from_the_free_side(seed):
    """The search bends only at reflex corners: concave corners of the outer rings, convex
    corners of the holes (a ring walked with the free side on its left turns right there),
    each with its two ring neighbours; a point where rings touch is listed once, its
    neighbours unknown (NaN). Checked ring by ring against the turn of every vertex."""
    from mavplan.planning.waypoint_graph.visibility import _reflex_vertices

    rng = np.random.default_rng(seed)
    region = box(0, 0, 500, 400).difference(box(200, -1, 300, 150))  # a notch: concave corners
    for _ in range(int(rng.integers(0, 12))):
        x, y = rng.uniform(0, 440), rng.uniform(160, 290)
        hole = affinity.rotate(box(x, y, x + rng.uniform(5, 40), y + rng.uniform(5, 40)),
                               rng.uniform(0, 90))  # fmt: skip
        region = region.difference(hole)
    region = region.union(box(600, 0, 620, 20).difference(box(605, 5, 610, 10)))  # two parts
    # Two holes touching at a corner: a point of two rings, reflex in both.
    touching = shapely.union_all([box(450, 350, 470, 370), box(470, 370, 490, 390)])
    region = region.difference(touching)
    points, neighbours = _reflex_vertices(region)
    expected: dict[tuple[float, float], list] = {}
    for poly in getattr(region, "geoms", [region]):
        poly = shapely.geometry.polygon.orient(poly, 1.0)
        for ring in (poly.exterior, *poly.interiors):
            pts = list(ring.coords)[:-1]
            for k, p in enumerate(pts):
                before, after = pts[k - 1], pts[(k + 1) % len(pts)]
                turn = (p[0] - before[0]) * (after[1] - p[1]) - (p[1] - before[1]) * (
                    after[0] - p[0]
                )
                if turn < 0:
                    expected.setdefault(p, []).append((before, after))
    assert sorted(map(tuple, points.tolist())) == sorted(expected)
    assert points.tolist() == sorted(points.tolist())
    for p, around in zip(map(tuple, points.tolist()), neighbours.tolist()):
        if len(expected[p]) > 1:
            assert np.isnan(around).all()
        else:
            assert [tuple(q) for q in around] == list(expected[p][0])
    assert len(expected[(470.0, 370.0)]) == 2
