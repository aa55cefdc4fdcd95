"""The first planner: concave areas, holes, coverage on a raster, determinism."""

import math

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from shapely import affinity
from shapely.geometry import LineString, Point, Polygon, box

from mavplan.baselines.grid import GridPlanner
from mavplan.camera import footprint_imaging
from mavplan.metrics import covered_mask, plan_metrics
from mavplan.model import Vehicle
from mavplan.planning.free_space import extract_free_space
from mavplan.planning.free_space.boundary import FIXED_WING_RUN_RADII
from mavplan.planning.problem import LocalObstacle, Problem

U_SHAPE = Polygon(
    [(0, 0), (300, 0), (300, 200), (200, 200), (200, 60), (100, 60), (100, 200), (0, 200)]
)
U_GAP = box(100, 60, 200, 200)
MULTIROTOR = Vehicle()


def raster_coverage(plan, region, step=1.0) -> float:
    minx, miny, maxx, maxy = region.bounds
    gx, gy = np.meshgrid(
        np.arange(minx + step / 2, maxx, step), np.arange(miny + step / 2, maxy, step)
    )
    gx, gy = gx.ravel(), gy.ravel()
    inside = shapely.contains_xy(region, gx, gy)
    return float(covered_mask(plan, gx[inside], gy[inside]).mean())


def problem(
    area,
    obstacles=(),
    home=(-30.0, -30.0),
    footprint=(40, 30),
    overlaps=(20, 70),
    vehicle=MULTIROTOR,
):
    img = footprint_imaging(*footprint, 60.0, *overlaps)
    return Problem(area, tuple(obstacles), home, img, vehicle)


@pytest.mark.parametrize("angle", [0, 10, 45, 90, 137])
def test_u_shape_sweeps_never_cross_the_gap_and_cover_everything(angle):
    area = affinity.rotate(U_SHAPE, angle, origin=(0, 0))
    gap = affinity.rotate(U_GAP, angle, origin=(0, 0))
    p = problem(area)
    plan = GridPlanner().plan(p)
    # A sweep may pass within half a spacing of the area (band centre lines), never deeper into
    # the gap: QGC's transects join the two outer crossings and fly straight over it.
    deep_gap = gap.buffer(-plan.spacing / 2 - 1e-6)
    for s in plan.sweeps:
        assert not LineString([s.a[:2], s.b[:2]]).intersects(deep_gap)
    assert raster_coverage(plan, area) == 1.0


def test_sweeps_follow_the_minimum_width_direction():
    long_thin = affinity.rotate(box(0, 0, 600, 150), 30, origin=(0, 0))
    plan = GridPlanner().plan(problem(long_thin))
    assert plan.direction_deg == pytest.approx(60.0)  # heading: 30° from east = 60° from north
    assert len(plan.sweeps) == math.ceil(150 / 32)


def test_holes_and_tall_buildings_are_flown_around_with_clearance():
    area = box(0, 0, 400, 300)
    tall = LocalObstacle(box(150, 100, 220, 180), 120.0, "tower")
    low = LocalObstacle(box(300, 40, 340, 80), 20.0, "shed")  # 20 + 10 < 60: overflown
    nfz = LocalObstacle(Point(80, 220).buffer(25), math.inf, "nfz")
    p = problem(area, [tall, low, nfz])
    plan = GridPlanner().plan(p)
    for leg in plan.legs:
        line = LineString([q[:2] for q in leg.points])
        for obstacle in (tall, nfz):
            assert line.distance(obstacle.footprint) >= p.vehicle.d_safe - 1e-6, leg.kind
    # The shed is overflown, so its roof is imaged like the ground around it.
    assert any(LineString([s.a[:2], s.b[:2]]).distance(low.footprint) < 5 for s in plan.sweeps)
    assert raster_coverage(plan, extract_free_space(p).free_target) >= 0.999


def test_same_input_same_plan():
    p = problem(affinity.rotate(U_SHAPE, 33, origin=(0, 0)))
    assert GridPlanner().plan(p) == GridPlanner().plan(p)


def test_fixed_wing_gets_lead_in_and_overshoot_aligned_with_each_sweep():
    fw = Vehicle(kind="fixedwing", cruise_speed=15, turn_radius=40)
    plan = GridPlanner().plan(problem(box(0, 0, 500, 200), vehicle=fw, home=(-100, -100)))
    kinds = [leg.kind for leg in plan.legs]
    assert kinds.count("lead_in") == kinds.count("sweep") == kinds.count("overshoot")
    for before, sweep in zip(plan.legs, plan.legs[1:]):
        if sweep.kind == "sweep":
            assert before.kind == "lead_in"
            d_lead = np.subtract(before.end, before.start)[:2]
            d_sweep = np.subtract(sweep.end, sweep.start)[:2]
            assert d_lead[0] * d_sweep[1] - d_lead[1] * d_sweep[0] == pytest.approx(0, abs=1e-6)
            assert np.dot(d_lead, d_sweep) > 0
            assert np.linalg.norm(d_lead) == pytest.approx(FIXED_WING_RUN_RADII * 40.0)


@st.composite
def star_polygons(draw):
    """Random simple polygons: vertices at sorted angles with random radii (often concave)."""
    n = draw(st.integers(5, 12))
    angles = sorted(draw(st.lists(st.floats(0, 2 * math.pi), min_size=n, max_size=n, unique=True)))
    radii = draw(st.lists(st.floats(80, 400), min_size=n, max_size=n))
    pts = [(r * math.cos(a), r * math.sin(a)) for a, r in zip(angles, radii)]
    poly = Polygon(pts)
    if not poly.is_valid or poly.area < 20_000:
        poly = poly.convex_hull
    # Angles drawn almost equal can leave a hull with no area (a line): not an AOI.
    assume(poly.geom_type == "Polygon" and poly.area > 1_000)
    return poly


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(area=star_polygons(), side=st.floats(0, 60), front=st.floats(0, 80))
def test_random_areas_are_fully_covered(area, side, front):
    p = problem(area, home=(0.0, 0.0), overlaps=(side, front))
    plan = GridPlanner().plan(p)
    assert raster_coverage(plan, area, step=2.0) == 1.0
    m = plan_metrics(plan, speed=5.0)
    assert m.sweeps == len(plan.sweeps) > 0
    bound = area.buffer(plan.spacing / 2 + plan.trigger_distance + 4.0)
    for s in plan.sweeps:
        assert bound.covers(LineString([s.a[:2], s.b[:2]]))
