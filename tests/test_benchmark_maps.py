"""The benchmarks' map generators the planner was not tuned on (``benchmarks/maps.py``): a
Manhattan-like grid with towers and a Dutch low-rise district with a few tall blocks are
seeded and hold what their docstrings promise."""

from __future__ import annotations

import sys

import examples
import numpy as np
import pytest
import shapely

sys.path.insert(0, str(examples.ROOT / "benchmarks"))
from maps import grid_towers, lowrise_towers  # noqa: E402


@pytest.mark.parametrize("seed", [100, 101])
def test_grid_with_towers_is_a_turned_grid_of_lots_with_a_few_towers(seed: int) -> None:
    area, buildings = grid_towers(600, 500, seed=seed)
    assert grid_towers(600, 500, seed=seed) == (area, buildings)  # seeded
    assert all(area.covers(b.footprint) and b.footprint.area >= 50 for b in buildings)
    heights = np.array([b.height for b in buildings])
    towers = heights >= 80
    assert ((heights >= 15) & (heights <= 160)).all() and heights[~towers].max() <= 45
    assert 0.03 <= towers.mean() <= 0.2  # a tenth of the lots, drawn
    # The grid is turned by 29 degrees: the buildings' long sides run at 29 or 119 degrees.
    b = max(buildings, key=lambda o: o.footprint.area).footprint
    (x0, y0), (x1, y1) = np.asarray(b.minimum_rotated_rectangle.exterior.coords)[:2]
    assert round(np.degrees(np.arctan2(y1 - y0, x1 - x0)) % 90) in (29, 61)
    assert len(shapely.get_parts(shapely.union_all([o.footprint for o in buildings]))) > 5


@pytest.mark.parametrize("seed", [100, 101])
def test_low_rise_has_rows_of_houses_and_three_to_six_tall_blocks(seed: int) -> None:
    area, buildings = lowrise_towers(600, 500, seed=seed)
    assert lowrise_towers(600, 500, seed=seed) == (area, buildings)  # seeded
    assert all(area.contains(b.footprint) for b in buildings)
    tall = [b for b in buildings if b.height >= 30]
    rows = [b for b in buildings if b.height < 30]
    assert 3 <= len(tall) <= 6 and len(rows) > 40
    assert all(7 <= b.height <= 13 for b in rows) and all(b.height <= 70 for b in tall)
    cleared = shapely.union_all([b.footprint.buffer(3.0) for b in tall])
    assert not any(b.footprint.intersects(cleared) for b in rows)
    depths = [min(np.ptp(np.asarray(b.footprint.exterior.coords), axis=0)) for b in rows]
    assert 8 - 1e-9 <= min(depths) and max(depths) <= 11 + 1e-9
