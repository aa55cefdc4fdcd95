"""The BCD baseline: exact cells on shapes whose decomposition is known by hand, cells that tile
the free space, and plans on random cities that are safe, complete and deterministic."""

from __future__ import annotations

import math
import subprocess
import sys
from itertools import combinations
from pathlib import Path

import numpy as np
import pytest
import shapely
from shapely import affinity
from shapely.geometry import LineString, Polygon, box

from mavplan.baselines.bcd import BcdPlanner, decompose
from mavplan.camera import footprint_imaging
from mavplan.cli import main
from mavplan.formats import read_mission
from mavplan.metrics import covered_mask, polyline
from mavplan.model import Vehicle
from mavplan.planners import get_planner
from mavplan.planning.clearance import obstacle_set, path_violations
from mavplan.planning.free_space import extract_free_space
from mavplan.planning.problem import LocalObstacle, Problem

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
from maps import random_city  # noqa: E402

MULTIROTOR = Vehicle()
U_SHAPE = Polygon(
    [(0, 0), (300, 0), (300, 200), (200, 200), (200, 60), (100, 60), (100, 200), (0, 200)]
)
# Arms 100 m wide along +x and +y from the corner (0, 0); the inner corner is (100, 100).
L_SHAPE = Polygon([(0, 0), (300, 0), (300, 100), (100, 100), (100, 300), (0, 300)])


def cells_by_name(decomposition, names: dict[str, Polygon]) -> dict[str, int]:
    """Which cell is which expected polygon (each cell must equal exactly one of them)."""
    found = {}
    for name, want in names.items():
        matches = [i for i, c in enumerate(decomposition.cells)
                   if c.polygon.symmetric_difference(want).area < 1e-6]  # fmt: skip
        assert len(matches) == 1, (name, [c.polygon.wkt for c in decomposition.cells])
        found[name] = matches[0]
    return found


def edges(decomposition) -> set[frozenset[int]]:
    return {frozenset((i, j)) for i, adj in enumerate(decomposition.adjacency) for j in adj}


@pytest.mark.parametrize("turn", [0.0, 27.0, 90.0, 163.0])
def test_rectangle_with_a_square_hole_is_four_cells_around_it(turn):
    """Split at the hole's bottom, merge at its top: below, left, right, above; the two side
    cells each touch the cells below and above, never each other."""
    region = box(0, 0, 300, 200).difference(box(120, 70, 180, 130))
    expected = {
        "below": box(0, 0, 300, 70),
        "left": box(0, 70, 120, 130),
        "right": box(180, 70, 300, 130),
        "above": box(0, 130, 300, 200),
    }

    def turned(g):
        return affinity.rotate(g, turn, origin=(0, 0))

    d = decompose(turned(region), math.radians(turn))
    assert len(d.cells) == 4
    c = cells_by_name(d, {k: turned(v) for k, v in expected.items()})
    pairs = {("below", "left"), ("below", "right"), ("left", "above"), ("right", "above")}
    assert edges(d) == {frozenset((c[a], c[b])) for a, b in pairs}


def test_u_shape_is_three_cells_across_its_arms_and_one_along_them():
    across = decompose(U_SHAPE, 0.0)  # sweeps along x: the gap's bottom edge splits the slice
    c = cells_by_name(across, {"base": box(0, 0, 300, 60), "left": box(0, 60, 100, 200),
                               "right": box(200, 60, 300, 200)})  # fmt: skip
    assert len(across.cells) == 3
    assert edges(across) == {frozenset((c["base"], c["left"])), frozenset((c["base"], c["right"]))}
    # Sweeps along y: every vertical line meets the U in one interval, no critical point.
    along = decompose(U_SHAPE, math.pi / 2)
    assert len(along.cells) == 1 and along.adjacency == (frozenset(),)


def test_l_shape_cells_depend_on_where_its_inner_corner_faces():
    """The L's inner corner (100, 100) is a critical point only when both of its edges leave
    it on the same side of the slice. Sweeping at 135° (the L's minimum-width direction, along
    its hull's diagonal edge) both edges run below the slice: two cells (the arms' ends) merge
    at the corner into the corner cell, cut along the line x + y = 200 through it. Sweeping
    along an arm (0° or 90°) or at 45°, one edge leaves upwards and one downwards: no critical
    point, the whole L is one cell monotone in the sweep direction."""
    d = decompose(L_SHAPE, 3 * math.pi / 4)
    c = cells_by_name(d, {
        "x_arm": Polygon([(200, 0), (300, 0), (300, 100), (100, 100)]),
        "y_arm": Polygon([(0, 200), (100, 100), (100, 300), (0, 300)]),
        "corner": Polygon([(0, 0), (200, 0), (100, 100), (0, 200)]),
    })  # fmt: skip
    assert len(d.cells) == 3
    assert edges(d) == {frozenset((c["x_arm"], c["corner"])), frozenset((c["y_arm"], c["corner"]))}
    for angle in (0.0, math.pi / 4, math.pi / 2):
        assert len(decompose(L_SHAPE, angle).cells) == 1


def random_region(rng: np.random.Generator) -> Polygon:
    """A star-shaped AOI (often concave) with random rotated box holes in it."""
    n = int(rng.integers(5, 12))
    angles = np.sort(rng.uniform(0, 2 * math.pi, n))
    radii = rng.uniform(150, 400, n)
    area = Polygon(np.column_stack([radii * np.cos(angles), radii * np.sin(angles)]))
    if not area.is_valid:
        area = area.convex_hull
    for _ in range(int(rng.integers(0, 10))):
        cx, cy = rng.uniform(-250, 250, 2)
        w, h = rng.uniform(10, 80, 2)
        hole = affinity.rotate(box(cx, cy, cx + w, cy + h), float(rng.uniform(0, 180)))
        area = area.difference(hole)
    return area


def is_monotone(cell: Polygon, angle: float) -> bool:
    """Every line parallel to the sweeps meets the cell in one interval (checked at 50 lines)."""
    r = affinity.rotate(cell, -math.degrees(angle), origin=(0, 0))
    x0, y0, x1, y1 = r.bounds
    for y in np.linspace(y0, y1, 52)[1:-1]:
        hit = r.intersection(LineString([(x0 - 1, y), (x1 + 1, y)]))
        parts = [g for g in getattr(hit, "geoms", [hit]) if g.geom_type == "LineString"]
        if len([g for g in parts if g.length > 1e-6]) > 1:
            return False
    return True


@pytest.mark.parametrize("seed", range(12))
def test_cells_tile_the_region_and_each_is_monotone(seed):
    rng = np.random.default_rng(seed)
    region = random_region(rng)
    angle = float(rng.uniform(0, math.pi))
    d = decompose(region, angle)
    cells = [c.polygon for c in d.cells]
    assert all(c.is_valid and c.area > 0 for c in cells)
    union = shapely.union_all(cells)
    assert union.symmetric_difference(region).area < 1e-6 * region.area
    assert sum(c.area for c in cells) == pytest.approx(region.area, rel=1e-9)  # no overlaps
    assert all(is_monotone(c, angle) for c in cells)
    # Adjacent cells share a cut of positive length; other cells touch at most at points.
    # (Shared length measured on cells grown by 1 µm: rotation leaves float noise on the cuts.)
    grown = [c.buffer(1e-6, quad_segs=1) for c in cells]
    for i, j in combinations(range(len(cells)), 2):
        shared = grown[i].intersection(grown[j]).area / 2e-6
        assert (shared > 1e-3) == (j in d.adjacency[i]), (i, j, shared)


def city_problem(seed: int, turn: float) -> Problem:
    area, buildings = random_city(420, 320, 9, side=(20, 70), heights=(20, 200), seed=seed)
    area = affinity.rotate(area, turn, origin=(0, 0))
    buildings = tuple(LocalObstacle(affinity.rotate(b.footprint, turn, origin=(0, 0)), b.height,
                                    b.name) for b in buildings)  # fmt: skip
    img = footprint_imaging(40, 30, 60, 20, 70)
    home = tuple(np.asarray(area.exterior.coords[0]) + (-30.0, -30.0))
    return Problem(area, buildings, home, img, MULTIROTOR, seed)


def coverage_of(plan, region, step=2.0) -> float:
    minx, miny, maxx, maxy = region.bounds
    gx, gy = (g.ravel() for g in np.meshgrid(np.arange(minx + step / 2, maxx, step),
                                              np.arange(miny + step / 2, maxy, step)))  # fmt: skip
    inside = shapely.contains_xy(region, gx, gy)
    return float(covered_mask(plan, gx[inside], gy[inside]).mean())


@pytest.mark.parametrize("seed, turn", [(0, 0.0), (1, 17.0), (2, 65.0), (3, 90.0), (4, 128.0)])
def test_random_cities_are_safe_complete_and_deterministic(seed, turn):
    problem = city_problem(seed, turn)
    plan = BcdPlanner().plan(problem)
    assert plan.planner == "bcd"
    obstacles = obstacle_set(problem.obstacles, problem.vehicle.d_safe)
    assert path_violations(obstacles, polyline(plan)) == []
    assert coverage_of(plan, extract_free_space(problem).reachable) >= 0.999
    sweeps = [tuple(sorted((s.a[:2], s.b[:2]))) for s in plan.sweeps]
    assert len(sweeps) == len(set(sweeps))  # each sweep flown once
    assert BcdPlanner().plan(problem) == plan
    assert set(plan.timings) == {"free_space", "decomposition", "sweep_fitting", "ordering",
                                 "connections"}  # fmt: skip


def test_cells_are_walked_depth_first_and_each_swept_back_and_forth():
    """Rectangle with a hole, home at its south-west corner: the walk starts in the cell below
    the hole, goes up one side, over the top and down the other side; each cell's sweeps are
    flown one after the other, alternating direction, one spacing apart."""
    area = box(0, 0, 400, 300)
    tower = LocalObstacle(box(170, 120, 230, 180), 150.0)
    img = footprint_imaging(20, 30, 60, 0, 0)
    problem = Problem(area, (tower,), (-20.0, -20.0), img, MULTIROTOR)
    plan = BcdPlanner().plan(problem)
    fs = extract_free_space(problem)
    d = decompose(fs.free_target, 0.0)  # the AOI's minimum width is across x
    assert len(d.cells) == 4
    cell_of = []
    for s in plan.sweeps:
        mid = shapely.Point((s.a[0] + s.b[0]) / 2, (s.a[1] + s.b[1]) / 2)
        cell_of.append(min(range(4), key=lambda i: d.cells[i].polygon.distance(mid)))
    runs = [cell_of[0]] + [b for a, b in zip(cell_of, cell_of[1:]) if b != a]
    assert sorted(runs) == [0, 1, 2, 3]  # each cell flown in one go
    below = min(range(4), key=lambda i: d.cells[i].y_lo)
    above = max(range(4), key=lambda i: d.cells[i].y_hi)
    assert runs[0] == below and runs[2] == above
    for i in range(4):
        mine = [s for s, c in zip(plan.sweeps, cell_of) if c == i]
        dirs = [math.copysign(1, s.b[0] - s.a[0]) for s in mine]
        assert all(p != q for p, q in zip(dirs, dirs[1:]))
        ys = [s.a[1] for s in mine]
        assert all(abs(abs(p - q) - img.spacing) < 1e-6 for p, q in zip(ys, ys[1:]))


def test_planner_registry_knows_bcd_and_planning_does_not_import_baselines():
    assert get_planner("bcd").name == "bcd"

    def baselines_loaded_by(modules: str) -> str:
        listing = "sorted(m for m in sys.modules if m.startswith('mavplan.baselines'))"
        code = f"import sys, {modules}; print({listing})"
        run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             check=True)  # fmt: skip
        return run.stdout.strip()

    # Planning alone never loads the baselines; the pipeline reaches them through the registry.
    planning = "mavplan.planning.footprint_sweep, mavplan.planning.free_space"
    assert baselines_loaded_by(planning) == "[]"
    assert "mavplan.baselines.bcd" in baselines_loaded_by("mavplan.pipeline")


def test_cli_plans_the_concave_example_with_bcd(tmp_path: Path) -> None:
    out = tmp_path / "x.plan"
    args = [str(ROOT / "missions/concave/aoi.geojson"), "--footprint", "40", "30", "--altitude",
            "60", "--side-overlap", "20", "--front-overlap", "70", "--planner", "bcd"]  # fmt: skip
    assert main(["plan", *args, "-o", str(out), "--quiet"]) == 0
    mission = read_mission(out)
    assert len(mission.items) > 10


def test_coverage_completion_only_adds_sweeps_and_stays_safe():
    problem = city_problem(0, 0.0)
    pure, completed = BcdPlanner().plan(problem), BcdPlanner(complete=True).plan(problem)
    key = {tuple(sorted((s.a[:2], s.b[:2]))) for s in pure.sweeps}
    assert key <= {tuple(sorted((s.a[:2], s.b[:2]))) for s in completed.sweeps}
    obstacles = obstacle_set(problem.obstacles, problem.vehicle.d_safe)
    assert path_violations(obstacles, polyline(completed)) == []
    target = extract_free_space(problem).reachable
    assert coverage_of(completed, target) >= coverage_of(pure, target)
