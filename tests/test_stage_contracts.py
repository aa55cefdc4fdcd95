"""The environment (§3.1) and direction (§3.3) stages through their contracts."""

from __future__ import annotations

import math

import pytest
from shapely.geometry import Polygon, box

from mavplan.planning.direction import (
    CostRanked,
    DirectionProblem,
    candidate_directions,
    direction_regions,
    span_direction,
)
from mavplan.planning.environment import (
    OBSTACLE_MODELS,
    BoundingBox,
    ConvexHull,
    TrueFootprint,
    obstacle_model,
)
from mavplan.planning.problem import LocalObstacle

ELL = LocalObstacle(Polygon([(0, 0), (4, 0), (4, 1), (1, 1), (1, 3), (0, 3)]), 25.0, "ell")


@pytest.mark.parametrize(
    ("model", "area"), [(TrueFootprint(), 6.0), (ConvexHull(), 9.0), (BoundingBox(), 12.0)]
)
def test_each_obstacle_model_keeps_height_and_name_and_models_the_footprint(model, area):
    prism = model.prism(ELL)
    assert prism.footprint.area == pytest.approx(area)
    assert (prism.height, prism.name) == (25.0, "ell")
    assert prism.footprint.covers(ELL.footprint)


def test_obstacle_models_are_found_by_the_names_the_config_uses():
    assert sorted(OBSTACLE_MODELS) == ["box", "footprint", "hull"]
    assert obstacle_model("hull") == ConvexHull()
    with pytest.raises(ValueError, match="unknown obstacle model 'lidar'"):
        obstacle_model("lidar")


def _fit_along(region: Polygon, spacing: float):
    """Sweeps across ``region`` (a box) for candidates 0 (east) and 1 (north), one per band."""
    minx, miny, maxx, maxy = region.bounds

    def fit(ks):
        out = []
        for k in ks:
            if k == 0:
                ys = [miny + spacing * (i + 0.5) for i in range(int((maxy - miny) / spacing))]
                out.append([[((minx, y), (maxx, y))] for y in ys])
            else:
                xs = [minx + spacing * (i + 0.5) for i in range(int((maxx - minx) / spacing))]
                out.append([[((x, miny), (x, maxy))] for x in xs])
        return out

    return fit


@pytest.mark.parametrize(("w", "h", "expected"), [(400, 80, 0.0), (80, 400, math.pi / 2)])
def test_cost_ranking_picks_the_direction_of_fewer_turns(w, h, expected):
    region = box(0, 0, w, h)
    stage = DirectionProblem(region, (0.0, math.pi / 2), 20.0, 5.0, 10.0)
    choice = CostRanked().choose(stage, _fit_along(region, 20.0))
    assert choice.angle == expected
    assert len(choice.bands) == min(w, h) // 20


def test_cost_ranking_fits_only_the_shortlist():
    region = box(0, 0, 400, 80)
    candidates = tuple(math.radians(d) for d in (0, 90, 30, 60))
    asked: list[int] = []

    def fit(ks):
        asked.extend(ks)
        return _fit_along(region, 20.0)([0 if k == 0 else 1 for k in ks])

    CostRanked(shortlist=0, always=2).choose(DirectionProblem(region, candidates, 20, 5, 10), fit)
    assert asked == [0, 1]


def test_direction_problem_rejects_no_candidates():
    with pytest.raises(ValueError, match="at least one candidate"):
        DirectionProblem(box(0, 0, 1, 1), (), 20.0, 5.0, 10.0)


def test_candidates_start_with_the_paper_span_axes_and_regions_are_largest_first():
    rotated = Polygon([(0, 0), (100, 58), (80, 92), (-20, 34)])
    found = candidate_directions(rotated, [rotated])
    assert found[:2] == [0.0, math.pi / 2]
    assert any(abs(math.remainder(a - math.radians(30), math.pi)) < 0.02 for a in found)
    assert span_direction(box(0, 0, 10, 50)) == math.pi / 2
    parts = box(0, 0, 10, 10).union(box(20, 0, 50, 10)).union(box(60, 0, 65, 1))
    assert [r.area for r in direction_regions(parts, min_area=50)] == [300.0, 100.0]
    assert direction_regions(parts, per_region=False) == [parts]
