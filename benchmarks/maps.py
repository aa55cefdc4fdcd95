"""Seeded synthetic urban maps for benchmarks, in the local ENU frame (metres, z up).

Every generator is reproducible from its ``seed`` (numpy ``default_rng``); the same seed gives the
same map on any machine.

:func:`random_city` (used by ``route_quality.py``, ``ablation.py``): a ``width`` × ``height``
rectangle with a given *number* of random rotated boxes (kept as it was).

The paper's evaluation (§4) is reproduced with maps of a given *density* (:func:`urban_map`):

* **density** = building-footprint area / AOI area. ``low`` 5 %, ``medium`` 12 %, ``high`` 20 %
  (:data:`DENSITIES`); buildings are added until the fraction is reached (the last one may push
  it up to one building's area over).
* **buildings**: boxes with sides uniform in 20–80 m, rotated uniformly in [0°, 180°), wholly
  inside the AOI, at least 5 m apart (their 2.5 m buffers do not touch); heights uniform in
  [10 m, ``hmax``]. At the benchmarks' 60 m flight level with D_safe 10 m a building of at most
  50 m is overflown (paper §3.2.2, H_min rule), so about 14 % (hmax 300 m) / 10 % (hmax 400 m) of
  the buildings are below the flight level and the altitude rule matters; the rest are flown
  around.

**Table 1 / Table 2 maps** (:data:`TABLE1_SIZES`, :func:`table1_map`): rectangles with the
south-west corner at (0, 0): 500 × 600 and 1000 × 1200 and 1200 × 1400 m with hmax 300 m,
1500 × 1500 and 2000 × 2000 m with hmax 400 m (the paper's "AOI size × height" column), each at
low / medium / high density: 15 maps per seed.

**Table 3 maps** (:data:`SHAPES`, :func:`shape_map`): AOI shapes of 0.8–2.3 km², medium
density (12 %), hmax 300 m:

* ``square``: 1500 × 1500 m;
* ``rectangle``: 1600 × 500 m (aspect 3.2);
* ``convex``: a convex heptagon, vertices at 7 random angles (seeded) on an ellipse with
  semi-axes 850 × 650 m, so its shape changes with the seed;
* ``non-convex``: an L-shape, a 1400 × 1400 m square without its 800 × 800 m north-east
  quarter (1.32 km²), rotated by 20° about its first corner;
* ``irregular``: a star-shaped polygon of 18 vertices at equal angles with radii uniform in
  450–800 m (seeded; many concave corners), with one 150 × 100 m rectangular hole (a no-fly
  courtyard) near its centre.

**Perimeter-block maps** (:func:`perimeter_blocks`, :data:`PERIMETER_SIZES`): a European city
district the planner was not tuned to. A street grid (streets 12–25 m wide) of rectangular blocks
60–120 m on a side, each a closed ring of 4–12 buildings (walls 20–30 m tall, every side cut into
1–3 buildings) round an inner courtyard 20–50 m on a side, at least 8 m of building on each
side of it. A share of the blocks (``gate_share``, 25 %) has a gateway 4–8 m wide through one
side (the courtyard's ground joins the street's, but a vehicle keeping D_safe cannot pass). The
AOI is the district's rectangle, half a street beyond the outer blocks. Flown at
:data:`PERIMETER_ALTITUDE_M` (30 m) with D_safe 10 m every wall is flown round and every closed
courtyard is walled in; at 35 m only walls over 25 m are, and a ring of 4–12 buildings is
rarely all that tall.

Home (the start and end of every path) is 20 m outside the AOI's south-west corner of its
bounding box: ``(minx - 20, miny - 20)`` (:func:`home_of`).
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


DENSITIES: dict[str, float] = {"low": 0.05, "medium": 0.12, "high": 0.20}
TABLE1_SIZES: tuple[tuple[float, float, float], ...] = (
    (500.0, 600.0, 300.0),
    (1000.0, 1200.0, 300.0),
    (1200.0, 1400.0, 300.0),
    (1500.0, 1500.0, 400.0),
    (2000.0, 2000.0, 400.0),
)
SHAPES: tuple[str, ...] = ("square", "rectangle", "convex", "non-convex", "irregular")
SIDE_M = (20.0, 80.0)
MIN_HEIGHT_M = 10.0
MIN_GAP_M = 5.0


def home_of(area: Polygon) -> tuple[float, float]:
    """The benchmarks' home: 20 m outside the AOI's bounding box, south-west."""
    minx, miny, _, _ = area.bounds
    return (minx - 20.0, miny - 20.0)


def urban_map(
    area: Polygon,
    density: float,
    hmax: float,
    *,
    seed: int = 0,
    side: tuple[float, float] = SIDE_M,
    hmin: float = MIN_HEIGHT_M,
    min_gap: float = MIN_GAP_M,
    max_buildings: int | None = None,
) -> tuple[LocalObstacle, ...]:
    """Random rotated boxes inside ``area`` until their footprints cover ``density`` of it.

    Sides uniform in ``side``, orientation uniform, heights uniform in [``hmin``, ``hmax``], at
    least ``min_gap`` apart and wholly inside ``area`` (holes excluded). ``max_buildings`` stops
    earlier (used by the building-count scaling series). Raises ValueError if the density cannot
    be reached after many tries.
    """
    rng = np.random.default_rng(seed)
    minx, miny, maxx, maxy = area.bounds
    shapely.prepare(area)
    goal = density * area.area
    placed: list[Polygon] = []
    grown: list[Polygon] = []
    boxes = np.empty((0, 4))  # bounding boxes of the grown buildings, for a quick reject
    covered = 0.0
    tries = 0
    while covered < goal and (max_buildings is None or len(placed) < max_buildings):
        tries += 1
        if tries > 2000 + 300 * max(1, len(placed)):
            raise ValueError(
                f"could not reach density {density:.2f} in {area.area / 1e6:.2f} km² "
                f"({len(placed)} buildings, {covered / area.area:.3f})"
            )
        w, h = rng.uniform(*side, size=2)
        cx, cy = rng.uniform(minx, maxx), rng.uniform(miny, maxy)
        b = affinity.rotate(
            box(cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2), float(rng.uniform(0, 180))
        )
        if not area.contains(b):
            continue
        g = b.buffer(min_gap / 2, join_style="mitre")
        gx0, gy0, gx1, gy1 = g.bounds
        if len(boxes):
            near = np.flatnonzero(
                (boxes[:, 0] <= gx1) & (boxes[:, 2] >= gx0)
                & (boxes[:, 1] <= gy1) & (boxes[:, 3] >= gy0)
            )  # fmt: skip
            if any(g.intersects(grown[i]) for i in near):
                continue
        placed.append(b)
        grown.append(g)
        boxes = np.vstack([boxes, [gx0, gy0, gx1, gy1]])
        covered += b.area
    heights = rng.uniform(hmin, hmax, size=len(placed))
    return tuple(
        LocalObstacle(b, float(z), f"b{i}") for i, (b, z) in enumerate(zip(placed, heights))
    )


def table1_map(
    width: float, height: float, hmax: float, density: str, seed: int = 0
) -> tuple[Polygon, tuple[LocalObstacle, ...]]:
    """A Table 1 map: ``width`` × ``height`` m rectangle at ``density`` (low / medium / high)."""
    area = box(0.0, 0.0, width, height)
    return area, urban_map(area, DENSITIES[density], hmax, seed=seed)


def shape_aoi(shape: str, seed: int = 0, scale: float = 1.0) -> Polygon:
    """The AOI of a Table 3 map (see the module docstring), lengths times ``scale``."""
    aoi = _shape_aoi(shape, seed)
    return aoi if scale == 1.0 else affinity.scale(aoi, scale, scale, origin=(0, 0))


def _shape_aoi(shape: str, seed: int) -> Polygon:
    rng = np.random.default_rng(10_000 + seed)
    if shape == "square":
        return box(0.0, 0.0, 1500.0, 1500.0)
    if shape == "rectangle":
        return box(0.0, 0.0, 1600.0, 500.0)
    if shape == "convex":
        t = np.sort(rng.uniform(0, 2 * np.pi, size=7))
        return Polygon(np.c_[850 + 850 * np.cos(t), 650 + 650 * np.sin(t)]).convex_hull
    if shape == "non-convex":
        ell = Polygon([(0, 0), (1400, 0), (1400, 600), (600, 600), (600, 1400), (0, 1400)])
        return affinity.rotate(ell, 20.0, origin=(0, 0))
    if shape == "irregular":
        t = np.linspace(0, 2 * np.pi, 18, endpoint=False)
        r = rng.uniform(450.0, 800.0, size=len(t))
        outer = np.c_[800 + r * np.cos(t), 800 + r * np.sin(t)]
        hole = [(725, 750), (875, 750), (875, 850), (725, 850)]
        return Polygon(outer, [hole])
    raise ValueError(f"unknown shape {shape!r}; choose one of {', '.join(SHAPES)}")


def shape_map(
    shape: str, seed: int = 0, scale: float = 1.0
) -> tuple[Polygon, tuple[LocalObstacle, ...]]:
    """A Table 3 map: the AOI of ``shape`` (lengths times ``scale``) at medium density, hmax
    300 m."""
    area = shape_aoi(shape, seed, scale)
    return area, urban_map(area, DENSITIES["medium"], 300.0, seed=seed)


PERIMETER_SIZES: tuple[tuple[float, float], ...] = ((400.0, 300.0), (700.0, 500.0))
PERIMETER_ALTITUDE_M = 30.0


def _spans(rng: np.random.Generator, extent: float, block: tuple[float, float],
           street: tuple[float, float]) -> list[tuple[float, float]]:  # fmt: skip
    """(start, end) of the blocks along one axis: half a street, then block, street, block…
    while a whole block and half a street still fit in ``extent``."""
    spans, at = [], rng.uniform(*street) / 2
    while True:
        size = rng.uniform(*block)
        if at + size + street[0] / 2 > extent:
            return spans
        spans.append((at, at + size))
        at += size + rng.uniform(*street)


def _cuts(rng: np.random.Generator, lo: float, hi: float, parts: int) -> np.ndarray:
    """``parts`` + 1 cut positions from ``lo`` to ``hi``, pieces at least 8 m long."""
    if parts <= 1 or hi - lo < 16.0 * parts:
        return np.array([lo, hi])
    inner = np.sort(rng.uniform(lo + 8.0, hi - 8.0, size=parts - 1))
    keep = np.diff(np.concatenate([[lo], inner])) >= 8.0
    inner = inner[keep & (hi - inner >= 8.0)]
    return np.concatenate([[lo], inner, [hi]])


def perimeter_block(
    rng: np.random.Generator,
    x0: float, y0: float, x1: float, y1: float,
    *,
    courtyard: tuple[float, float] = (20.0, 50.0),
    heights: tuple[float, float] = (20.0, 30.0),
    gate: bool = False,
    min_depth: float = 8.0,
) -> list[tuple[Polygon, float]]:  # fmt: skip
    """One block's buildings (footprint, height): its four sides, each cut into 1–3 buildings,
    round a courtyard; with ``gate`` a 4–8 m gateway through one side."""
    cw = min(rng.uniform(*courtyard), x1 - x0 - 2 * min_depth)
    ch = min(rng.uniform(*courtyard), y1 - y0 - 2 * min_depth)
    cx = rng.uniform(x0 + min_depth, x1 - min_depth - cw)
    cy = rng.uniform(y0 + min_depth, y1 - min_depth - ch)
    sides = [  # (rectangle, along x?)
        ((x0, y0, x1, cy), True), ((x0, cy + ch, x1, y1), True),
        ((x0, cy, cx, cy + ch), False), ((cx + cw, cy, x1, cy + ch), False),
    ]  # fmt: skip
    gated = int(rng.integers(4)) if gate else -1
    out = []
    for k, ((a0, b0, a1, b1), along_x) in enumerate(sides):
        lo, hi = (a0, a1) if along_x else (b0, b1)
        cuts = _cuts(rng, lo, hi, int(rng.integers(1, 4)))
        pieces = list(zip(cuts[:-1], cuts[1:]))
        if k == gated:  # a gateway through this side, facing the courtyard's middle
            mid, half = ((cx + cw / 2) if along_x else (cy + ch / 2)), rng.uniform(2.0, 4.0)
            pieces = [(u, min(v, mid - half)) for u, v in pieces] + [
                (max(u, mid + half), v) for u, v in pieces]  # fmt: skip
        for u, v in pieces:
            if v - u < 1.0:
                continue
            rect = box(u, b0, v, b1) if along_x else box(a0, u, a1, v)
            out.append((rect, float(rng.uniform(*heights))))
    return out


def perimeter_blocks(
    width: float,
    height: float,
    *,
    seed: int = 0,
    block: tuple[float, float] = (60.0, 120.0),
    courtyard: tuple[float, float] = (20.0, 50.0),
    heights: tuple[float, float] = (20.0, 30.0),
    street: tuple[float, float] = (12.0, 25.0),
    gate_share: float = 0.25,
) -> tuple[Polygon, tuple[LocalObstacle, ...]]:
    """A perimeter-block district in a ``width`` × ``height`` m AOI (see the module docstring).

    Examples
    --------
    >>> area, buildings = perimeter_blocks(400, 300, seed=1)
    >>> area.bounds, 30 <= len(buildings) <= 150
    ((0.0, 0.0, 400.0, 300.0), True)
    """
    rng = np.random.default_rng(20_000 + seed)
    area = box(0.0, 0.0, width, height)
    xs, ys = _spans(rng, width, block, street), _spans(rng, height, block, street)
    buildings: list[tuple[Polygon, float]] = []
    for y0, y1 in ys:
        for x0, x1 in xs:
            gate = bool(rng.random() < gate_share)
            buildings += perimeter_block(rng, x0, y0, x1, y1, courtyard=courtyard,
                                         heights=heights, gate=gate)  # fmt: skip
    return area, tuple(
        LocalObstacle(b, z, f"pb{i}") for i, (b, z) in enumerate(buildings)
    )


GRID_ALTITUDE_M = 60.0
LOWRISE_ALTITUDE_M = 25.0


def grid_towers(
    width: float,
    height: float,
    *,
    seed: int = 0,
    block: tuple[float, float] = (60.0, 80.0),
    block_long: tuple[float, float] = (150.0, 250.0),
    street: tuple[float, float] = (18.0, 30.0),
    lot: tuple[float, float] = (15.0, 40.0),
    heights: tuple[float, float] = (15.0, 45.0),
    tower_share: float = 0.1,
    tower_height: tuple[float, float] = (80.0, 160.0),
    angle: float = 29.0,
) -> tuple[Polygon, tuple[LocalObstacle, ...]]:
    """A Manhattan-like grid with towers in a ``width`` × ``height`` m AOI: long blocks (``block``
    deep, ``block_long`` long) between streets, each cut across into lots of ``lot`` width, one
    building per lot and half block deep (two rows back to back, 1 m apart), ``heights`` tall,
    a ``tower_share`` of them towers (``tower_height``); the grid turned by ``angle`` degrees and
    clipped to the AOI (a building whose clipped part is under 50 m² is left out).

    Examples
    --------
    >>> area, buildings = grid_towers(500, 400, seed=1)
    >>> area.bounds, len(buildings) > 50, max(b.height for b in buildings) > 80
    ((0.0, 0.0, 500.0, 400.0), True, True)
    """
    rng = np.random.default_rng(30_000 + seed)
    area = box(0.0, 0.0, width, height)
    reach = float(np.hypot(width, height))
    cx, cy = width / 2, height / 2
    out: list[tuple[Polygon, float]] = []
    for y0, y1 in _spans(rng, 2 * reach, block, street):
        for x0, x1 in _spans(rng, 2 * reach, block_long, street):
            cuts = [x0]
            while cuts[-1] < x1 - lot[0]:
                cuts.append(min(x1, cuts[-1] + rng.uniform(*lot)))
            cuts[-1] = x1
            mid = (y0 + y1) / 2
            for u, v in zip(cuts[:-1], cuts[1:]):
                for b0, b1 in ((y0, mid - 0.5), (mid + 0.5, y1)):
                    tall = rng.random() < tower_share
                    z = rng.uniform(*(tower_height if tall else heights))
                    rect = box(u - reach + cx, b0 - reach + cy, v - reach + cx, b1 - reach + cy)
                    rect = affinity.rotate(rect, angle, origin=(cx, cy)).intersection(area)
                    if rect.area >= 50.0 and rect.geom_type == "Polygon":
                        out.append((rect, float(z)))
    return area, tuple(LocalObstacle(b, z, f"gt{i}") for i, (b, z) in enumerate(out))


def lowrise_towers(
    width: float,
    height: float,
    *,
    seed: int = 0,
    rows: tuple[float, float] = (30.0, 80.0),
    depth: tuple[float, float] = (8.0, 11.0),
    street: tuple[float, float] = (12.0, 20.0),
    garden: tuple[float, float] = (15.0, 25.0),
    heights: tuple[float, float] = (7.0, 13.0),
    towers: tuple[int, int] = (3, 6),
    tower_side: tuple[float, float] = (15.0, 60.0),
    tower_height: tuple[float, float] = (30.0, 70.0),
) -> tuple[Polygon, tuple[LocalObstacle, ...]]:
    """A Dutch low-rise district with a few tall blocks in a ``width`` × ``height`` m AOI:
    terraced rows (``rows`` long, ``depth`` deep, ``heights`` tall) in pairs back to back across
    gardens, between streets, with gaps of 4–10 m between rows along a street; then
    ``towers`` tall blocks (sides ``tower_side``, ``tower_height`` tall, rotated 0–90°) placed
    where they fit wholly inside the AOI, the rows they overlap (grown by 3 m) removed.

    Examples
    --------
    >>> area, buildings = lowrise_towers(500, 400, seed=1)
    >>> tall = [b for b in buildings if b.height >= 30]
    >>> area.bounds, 3 <= len(tall) <= 6, len(buildings) > 40
    ((0.0, 0.0, 500.0, 400.0), True, True)
    """
    rng = np.random.default_rng(40_000 + seed)
    area = box(0.0, 0.0, width, height)
    houses: list[tuple[Polygon, float]] = []
    y = rng.uniform(*street) / 2
    while y + 2 * depth[1] + garden[1] < height:
        d0, d1, g = rng.uniform(*depth), rng.uniform(*depth), rng.uniform(*garden)
        for b0, b1 in ((y, y + d0), (y + d0 + g, y + d0 + g + d1)):
            x = rng.uniform(0.0, 10.0)
            while x + rows[0] <= width:
                x1 = min(width, x + rng.uniform(*rows))
                houses.append((box(x, b0, x1, b1), float(rng.uniform(*heights))))
                x = x1 + rng.uniform(4.0, 10.0)
        y += d0 + g + d1 + rng.uniform(*street)
    tall: list[tuple[Polygon, float]] = []
    for _ in range(200):
        if len(tall) >= int(rng.integers(towers[0], towers[1] + 1)):
            break
        w, h = rng.uniform(*tower_side, size=2)
        px, py = rng.uniform(0, width), rng.uniform(0, height)
        b = affinity.rotate(box(px, py, px + w, py + h), float(rng.uniform(0, 90)), origin=(px, py))
        if area.contains(b) and not any(b.distance(t) < 20.0 for t, _ in tall):
            tall.append((b, float(rng.uniform(*tower_height))))
    cleared = shapely.union_all([t.buffer(3.0) for t, _ in tall]) if tall else Polygon()
    kept = [(b, z) for b, z in houses if not b.intersects(cleared)]
    return area, tuple(
        LocalObstacle(b, z, f"lr{i}") for i, (b, z) in enumerate(kept + tall)
    )
