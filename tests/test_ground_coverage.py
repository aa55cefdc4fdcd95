"""Ground coverage: the share of the ground to image under the photos, and why the rest is dark.

Hand-made cases with answers worked out by hand (a tall tower in a square, a courtyard walled in
by a tall block), the relations between the figures on generated perimeter-block maps planned by
every planner, and the figures as `mavplan plan`, `info` and `preview` show them.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import examples
import numpy as np
import pytest
import shapely
from shapely.geometry import box, mapping

sys.path.insert(0, str(examples.ROOT / "benchmarks"))
from maps import PERIMETER_ALTITUDE_M, home_of, perimeter_blocks  # noqa: E402

from mavplan.camera import footprint_imaging  # noqa: E402
from mavplan.cli import main  # noqa: E402
from mavplan.formats import read_mission  # noqa: E402
from mavplan.geodesy import LocalFrame  # noqa: E402
from mavplan.metrics import footprint_union, ground_coverage, plan_metrics  # noqa: E402
from mavplan.model import Sweep, Vehicle  # noqa: E402
from mavplan.planners import get_planner  # noqa: E402
from mavplan.planning.free_space import extract_free_space  # noqa: E402
from mavplan.planning.problem import LocalObstacle, Problem  # noqa: E402
from mavplan.preview.layers import read_layers  # noqa: E402
from mavplan.preview.png import write_png  # noqa: E402
from mavplan.preview.style import COLORS  # noqa: E402

D_SAFE = 10.0
FOOTPRINT = (20.0, 20.0)  # across x along: a square photo, orientation does not matter


def square_problem(*buildings, roof_crossing: bool = True) -> Problem:
    """A 200 x 200 m AOI with tall buildings (100 m: flown round at 60 m), home outside; the
    clearance is D_safe alone (no tracking margin), which the figures below reason with."""
    obstacles = tuple(LocalObstacle(b, 100.0) for b in buildings)
    return Problem(box(0, 0, 200, 200), obstacles, (-20.0, -20.0),
                   footprint_imaging(*FOOTPRINT, 60.0),
                   Vehicle(d_safe=D_SAFE, tracking_margin=0.0,
                           roof_crossing=roof_crossing))  # fmt: skip


def rows(*spec) -> tuple[Sweep, ...]:
    """Sweeps along x at height 60 m: (y, x0, x1) each."""
    return tuple(Sweep((x0, y, 60.0), (x1, y, 60.0)) for y, x0, x1 in spec)


def measure(problem: Problem, sweeps):
    return ground_coverage(sweeps, FOOTPRINT[1], FOOTPRINT, extract_free_space(problem), D_SAFE)


def test_footprint_union_leaves_the_gaps_between_photos_too_far_apart() -> None:
    # Photos at 0, 40, 80 and 100 m (trigger 40 m, end line) with 30 m long footprints: the
    # first two leave a 10 m gap, the last two touch: rectangles -15..15, 25..55, 65..115.
    union = footprint_union(rows((0.0, 0.0, 100.0)), 40.0, (20.0, 30.0))
    assert union.area == pytest.approx(20 * (30 + 30 + 50))
    assert len(shapely.get_parts(union)) == 3
    # A front overlap of 0 % or more: one rectangle from half a footprint before to after.
    assert footprint_union(rows((0.0, 0.0, 100.0)), 30.0, (20.0, 30.0)).equals(
        box(-15, -10, 115, 10))


def test_tower_in_a_square_leaves_the_ground_beside_its_walls_dark() -> None:
    """A 40 x 40 m tower in the middle of a 200 x 200 m square. Sweeps 20 m apart cover every
    row; the two rows level with the tower stop 25 m short of it, so their photos end 15 m
    short: two 15 x 40 m strips beside its walls stay dark, 1200 m² of 38,400 m² of ground."""
    tower = box(80, 80, 120, 120)
    full = [(y, 0.0, 200.0) for y in (10, 30, 50, 70, 130, 150, 170, 190)]
    split = [(y, x0, x1) for y in (90, 110) for x0, x1 in ((0.0, 55.0), (145.0, 200.0))]
    g = measure(square_problem(tower), rows(*full, *split))
    assert g.ground_m2 == pytest.approx(200 * 200 - 40 * 40)
    assert g.dark_beside_walls_m2 == pytest.approx(2 * 15 * 40)
    assert g.dark_unreachable_pockets_m2 == 0 and g.dark_slivers_m2 == pytest.approx(0, abs=1e-6)
    assert g.ground_coverage == pytest.approx(1 - 1200 / 38_400)
    # The foot of the walls is farther than half a footprint (10 m) from the flight space, which
    # keeps D_safe (10 m) plus the inflation's margin: a thin ring round the tower.
    ring = 1 - g.attainable
    assert 0 < ring * g.ground_m2 < 160 * 1.5
    # The dark ground is where it was left: beside the walls, inside the strips.
    strips = box(65, 80, 80, 120).union(box(120, 80, 135, 120))
    assert g.dark.beside_walls.symmetric_difference(strips).area == pytest.approx(0, abs=1e-6)


def test_a_courtyard_walled_in_by_a_tall_block_is_reported_as_an_unreachable_pocket() -> None:
    """A 100 x 100 m block (tall) round a 40 x 40 m courtyard. Sweeps cover everything up to 10 m
    from the block: the 10 m ring round it (4400 m²) is dark beside its walls, and the courtyard
    (1600 m²), free space not connected to home, is an unreachable pocket for a vehicle that
    does not cross roofs."""
    block = box(50, 50, 150, 150).difference(box(80, 80, 120, 120))
    full = [(y, 0.0, 200.0) for y in (10, 30, 170, 190)]
    split = [(y, x0, x1) for y in (50, 70, 90, 110, 130, 150)
             for x0, x1 in ((0.0, 30.0), (170.0, 200.0))]  # fmt: skip
    problem = square_problem(block, roof_crossing=False)
    g = measure(problem, rows(*full, *split))
    assert g.ground_m2 == pytest.approx(40_000 - 8_400)
    assert g.dark_unreachable_pockets_m2 == pytest.approx(40 * 40)
    courtyard = box(80, 80, 120, 120)
    assert g.dark.unreachable_pockets.symmetric_difference(courtyard).area == pytest.approx(
        0, abs=1e-6)
    assert g.dark_beside_walls_m2 == pytest.approx(120 * 120 - 100 * 100)
    assert g.dark_slivers_m2 == pytest.approx(0, abs=1e-6)
    # The courtyard is not attainable; the ground outside the block is, but for the thin ring at
    # the foot of its walls (as round the tower above).
    assert 1600 < g.ground_m2 - g.attainable_m2 < 1600 + 400 * 1.5
    # The planner's own figure does not see the courtyard: its target is the reachable free space.
    space = extract_free_space(problem)
    assert space.reachable.intersection(courtyard).area == 0
    # Crossing the roofs, the vehicle reaches the courtyard: its ground is attainable but for
    # the foot of its walls, and dark beside them while no sweep images it.
    over = measure(square_problem(block), rows(*full, *split))
    assert over.ground_m2 - over.attainable_m2 < 400 * 1.5 + 160 * 1.5
    assert over.dark_unreachable_pockets_m2 == pytest.approx(0, abs=1e-6)
    assert over.dark_m2 == pytest.approx(g.dark_m2)


def test_a_courtyard_behind_a_gateway_too_narrow_to_fly_through_is_a_pocket_too() -> None:
    """The same block with a 6 m gateway through its south side: the courtyard's ground joins the
    street's, but its free space (outside the D_safe ring) is not connected to home. The
    courtyard and the inner end of the gateway are the pocket; the rest of the gateway and the
    ring round the block are beside walls."""
    block = box(50, 50, 150, 150).difference(box(80, 80, 120, 120)).difference(
        box(97, 40, 103, 81))
    full = [(y, 0.0, 200.0) for y in (10, 30, 170, 190)]
    split = [(y, x0, x1) for y in (50, 70, 90, 110, 130, 150)
             for x0, x1 in ((0.0, 30.0), (170.0, 200.0))]  # fmt: skip
    g = measure(square_problem(block, roof_crossing=False), rows(*full, *split))
    gate = 6 * 30
    assert g.dark_m2 == pytest.approx(4400 + 1600 + gate)
    assert 1600 < g.dark_unreachable_pockets_m2 < 1600 + gate / 2
    assert g.dark.unreachable_pockets.within(box(80, 70, 120, 120).buffer(1e-6))
    assert g.dark_beside_walls_m2 > 4400 + gate / 2 and g.dark_slivers_m2 < 1e-6


def test_slivers_are_dark_ground_away_from_every_wall() -> None:
    """No buildings: a 20 m gap between two sweeps' photos in the open is a sliver."""
    problem = square_problem()
    sweeps = rows(*[(y, 0.0, 200.0) for y in (10, 30, 50, 70, 90, 130, 150, 170, 190)])
    g = measure(problem, sweeps)
    assert g.dark_slivers_m2 == pytest.approx(200 * 20)
    assert g.dark_beside_walls_m2 == 0 and g.dark_unreachable_pockets_m2 == 0
    assert g.attainable == 1.0 and g.ground_coverage == pytest.approx(0.9)


@pytest.mark.parametrize("planner", ["mavplan", "paper", "bcd", "grid"])
def test_figures_agree_with_each_other_on_a_perimeter_block_map(planner: str) -> None:
    area, buildings = perimeter_blocks(300, 260, seed=3)
    problem = Problem(area, buildings, home_of(area),
                      footprint_imaging(20.0, 30.0, PERIMETER_ALTITUDE_M), Vehicle(d_safe=D_SAFE))
    plan = get_planner(planner).plan(problem)
    space = extract_free_space(problem)
    m = plan_metrics(plan, speed=5.0, space=space, d_safe=D_SAFE, resolution=1.0)
    g = m.ground
    assert 0 < g.ground_coverage <= 1 and 0 < g.attainable <= 1
    # The dark ground, by reason, is all of the ground the photos miss.
    assert g.dark_m2 == pytest.approx(g.ground_m2 - g.covered_m2, rel=1e-6, abs=1e-3)
    # Pockets are out of reach; courtyards walled in by walls of 25-30 m exist on this map.
    # mavplan images them (flown into or from above the roofs); the others leave them dark.
    assert g.dark_unreachable_pockets_m2 <= g.ground_m2 - g.attainable_m2 + 1e-6
    if planner == "mavplan":
        assert g.dark_unreachable_pockets_m2 == 0
        assert g.ground_coverage >= g.attainable - 0.002
    else:
        assert g.ground_coverage < g.attainable - 0.002
    # The free space is part of the ground: the ground under photos is at least the free
    # space under photos (1 m raster: to a cell's share of its edge).
    free = space.reachable.area * m.free_space_coverage
    assert g.covered_m2 >= free - space.reachable.length * 0.5
    # The courtyards and the ground beside tall walls are ground the planner's target leaves out.
    assert g.ground_coverage < m.free_space_coverage


def test_without_obstacles_ground_and_free_space_coverage_are_one_figure() -> None:
    area, _ = perimeter_blocks(300, 260, seed=3)
    problem = Problem(area, (), home_of(area), footprint_imaging(20.0, 30.0, 35.0),
                      Vehicle(d_safe=D_SAFE))  # fmt: skip
    plan = get_planner("grid").plan(problem)
    m = plan_metrics(plan, speed=5.0, space=extract_free_space(problem), d_safe=D_SAFE,
                     resolution=0.5)  # fmt: skip
    assert m.ground.attainable == 1.0
    assert m.ground.ground_coverage == pytest.approx(m.free_space_coverage, abs=2e-3)
    assert m.ground.dark_beside_walls_m2 == m.ground.dark_unreachable_pockets_m2 == 0


# ------------------------------------------------------------------ the perimeter-block maps


@pytest.mark.parametrize("seed", range(4))
def test_perimeter_block_maps_are_what_their_generator_promises(seed: int) -> None:
    area, buildings = perimeter_blocks(700, 500, seed=seed)
    assert perimeter_blocks(700, 500, seed=seed) == (area, buildings)  # seeded
    assert all(20 <= b.height <= 30 for b in buildings)
    assert all(area.contains(b.footprint) for b in buildings)
    blocks = shapely.get_parts(shapely.union_all([b.footprint for b in buildings]))
    sides = np.array([np.ptp(np.asarray(p.exterior.coords), axis=0) for p in blocks])
    assert ((sides >= 60 - 1e-9) & (sides <= 120 + 1e-9)).all()
    yards = [shapely.Polygon(r) for p in blocks for r in p.interiors]
    assert len(yards) >= len(blocks) // 2  # most are closed rings (a quarter have a gateway)
    for yard in yards:
        w, h = np.ptp(np.asarray(yard.exterior.coords), axis=0)
        assert 20 - 1e-9 <= w <= 50 + 1e-9 and 20 - 1e-9 <= h <= 50 + 1e-9
    # Streets: the gaps between neighbouring blocks are 12-25 m.
    x0 = np.unique(np.round([p.bounds[0] for p in blocks], 6))
    x1 = np.unique(np.round([p.bounds[2] for p in blocks], 6))
    gaps = x0[1:] - x1[:-1]
    assert len(gaps) and ((gaps >= 12 - 1e-9) & (gaps <= 25 + 1e-9)).all()


# ------------------------------------------------------------------ what a user sees


def _write_map(tmp_path: Path, seed: int) -> tuple[Path, Path, str]:
    """A perimeter-block map as GeoJSON files at Helsinki's latitude; home 'lat,lon'."""
    area, buildings = perimeter_blocks(300, 260, seed=seed)
    frame = LocalFrame(60.17, 24.94, 0.0)

    def feature(geom, **props) -> dict:
        return {"type": "Feature", "properties": props,
                "geometry": mapping(frame.geometry_to_lonlat(geom))}  # fmt: skip

    aoi, obstacles = tmp_path / "aoi.geojson", tmp_path / "blocks.geojson"
    aoi.write_text(json.dumps({"type": "FeatureCollection", "features": [feature(area)]}))
    obstacles.write_text(json.dumps({"type": "FeatureCollection", "features": [
        feature(b.footprint, height=b.height) for b in buildings]}))  # fmt: skip
    lon, lat = frame.surface_to_geodetic(*home_of(area))
    return aoi, obstacles, f"{float(lat):.7f},{float(lon):.7f}"


def test_plan_info_and_preview_show_ground_coverage_and_the_dark_ground(tmp_path, capsys):
    aoi, obstacles, home = _write_map(tmp_path, seed=3)
    out = tmp_path / "blocks.plan"
    args = ["plan", str(aoi), "--obstacles", str(obstacles), "--footprint", "20", "30",
            "--altitude", str(PERIMETER_ALTITUDE_M), "--home", home, "-o", str(out)]
    assert main(args) == 0
    printed = capsys.readouterr().out
    meta = read_mission(out).metadata
    assert (f"ground coverage {meta['ground_coverage']:.3f} (attainable "
            f"{meta['attainable']:.3f}), free-space coverage "
            f"{meta['free_space_coverage']:.3f}") in printed  # fmt: skip
    # Courtyards walled in by the blocks stay dark; beside the walls, the wall passes image
    # what a footprint reaches from the flight space. Spot sweeps wedged in a corner shorter
    # than the acceptance radius are shrunk to one position (waypoint spacing): a few m² of
    # free space less.
    assert meta["attainable"] < 1
    assert meta["attainable"] - 0.002 <= meta["ground_coverage"] < 1
    assert 0.999 <= meta["free_space_coverage"] <= 1
    dark = meta["dark_ground_m2"]
    assert dark["unreachable_pockets"] > 0 and dark["beside_walls"] > 0
    assert sum(dark.values()) == pytest.approx(meta["ground_m2"] * (1 - meta["ground_coverage"]),
                                               abs=0.5 + meta["ground_m2"] * 1e-4)  # fmt: skip

    assert main(["info", str(out)]) == 0
    rows = {line[2:].split("  ", 1)[0]: line.split("  ", 2)[-1].strip()
            for line in capsys.readouterr().out.splitlines() if line.startswith("  ")}  # fmt: skip
    assert rows["ground coverage"] == f"{meta['ground_coverage']:.4f}"
    assert rows["attainable"] == f"{meta['attainable']:.4f}"
    assert rows["free-space coverage"] == f"{meta['free_space_coverage']:.4f}"
    assert f"unreachable pockets {dark['unreachable_pockets']:,.0f} m²" in rows["dark ground"]

    # The preview draws the dark ground the block carries, in its own colour per reason.
    layers = read_layers(out, obstacles_path=obstacles)
    drawn = {reason: sum(p.area for p in polys) for reason, polys, _ in layers.dark}
    for reason, area in dark.items():
        if area > 1:
            assert drawn[reason] == pytest.approx(area, rel=0.01)
    assert "ground coverage" in layers.figures.line() and "free space" in layers.figures.line()
    png = tmp_path / "blocks.png"
    write_png(png, layers)
    import matplotlib.image as mpimg

    img = mpimg.imread(png)[..., :3] * 255
    for key in ("dark_unreachable_pockets", "dark_beside_walls"):
        rgb = np.array([int(COLORS[key][i : i + 2], 16) for i in (1, 3, 5)], float)
        assert (np.abs(img - rgb).max(axis=2) <= 12).sum() > 200, key
    html = tmp_path / "blocks.html"
    assert main(["preview", str(out), "-o", str(html)]) == 0
    page = html.read_text()
    assert 'id="layer-dark_unreachable_pockets"' in page and 'fill-rule="evenodd"' in page
    assert "dark ground: unreachable pockets" in page
