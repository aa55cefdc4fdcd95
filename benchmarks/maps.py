"""Seeded synthetic urban maps for benchmarks: an AOI with random rotated box buildings.

The paper's experiments (§4, Table 1) use rectangular AOIs with random box buildings of random
heights at low / medium / high density; :func:`random_city` draws such maps in the local ENU frame
(metres), reproducibly from a seed.
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import Polygon, box

from mavplan.planning.problem import LocalObstacle


def random_city(
    width: float,
    height: float,
    n_buildings: int,
    *,
    side: tuple[float, float] = (20.0, 80.0),
    heights: tuple[float, float] = (20.0, 300.0),
    rotated: bool = True,
    min_gap: float = 5.0,
    seed: int = 0,
) -> tuple[Polygon, tuple[LocalObstacle, ...]]:
    """AOI ``width`` × ``height`` m with ``n_buildings`` non-overlapping boxes inside it.

    Sides uniform in ``side``, heights uniform in ``heights``, orientation uniform (or axis-
    aligned), at least ``min_gap`` apart. Raises if the density cannot be met after many tries.
    """
    rng = np.random.default_rng(seed)
    area = box(0.0, 0.0, width, height)
    placed: list[Polygon] = []
    tree_geoms: list[Polygon] = []
    tries = 0
    while len(placed) < n_buildings:
        tries += 1
        if tries > 200 * max(1, n_buildings):
            raise ValueError(f"could not place {n_buildings} buildings in {width} x {height} m")
        w, h = rng.uniform(*side, size=2)
        cx, cy = rng.uniform(0, width), rng.uniform(0, height)
        b = box(cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2)
        if rotated:
            b = affinity.rotate(b, float(rng.uniform(0, 180)), origin="centroid")
        if not area.contains(b):
            continue
        grown = b.buffer(min_gap / 2)
        if tree_geoms and shapely.intersects(np.asarray(tree_geoms, dtype=object), grown).any():
            continue
        placed.append(b)
        tree_geoms.append(grown)
    hs = rng.uniform(*heights, size=n_buildings)
    obstacles = tuple(
        LocalObstacle(b, float(z), f"b{i}") for i, (b, z) in enumerate(zip(placed, hs))
    )
    return area, obstacles
