"""The decomposition baseline ("bcd"): boustrophedon cellular decomposition, as BCDH-CPP does.

The paper (§2, §4) compares footprint sweep fitting against decomposition-based planners: the
free space is cut into cells at the obstacles' critical points (Choset's boustrophedon cellular
decomposition), each cell is covered by its own back-and-forth sweeps, and the cells are visited
in the order of a walk of their adjacency graph (BCDH-CPP: an Eulerian circuit of the cells; a
depth-first walk from the cell nearest home is such a circuit over the walk's tree, each cell swept
when first reached and passed through when backtracking).

Everything except the method is shared with the other planners, so that only the method differs:

* the area to image and the flight space are ``free_target`` and ``flight`` of
  :func:`~mavplan.planning.free_space.extract_free_space`, exactly as the grid baseline uses them;
* one global sweep direction, the AOI's minimum-width direction (as the grid baseline);
* a sweep images its band, and stops short of its end edge by what its end photo images
  (:func:`~mavplan.planning.path_search.edge_reach`), as in :mod:`~mavplan.planning.sweep_fitting`;
* BCD alone, as published: no coverage completion. Cells thinner than a lane already image
  more than they need, so it reaches ≥ 0.999 of the reachable free space on random cities;
  ``BcdPlanner(complete=True)`` adds mavplan's completion sweeps (each flown with the cell it
  lies in) where a comparison at coverage 1.0 is wanted;
* collision-free connections and the plan are :func:`~mavplan.planning.path_search.build_path` /
  :func:`~mavplan.planning.path_search.assemble_plan`, as for the grid baseline.

No visiting-sequence optimisation (ACO, 2-opt) is used: within a cell the sweeps are flown in
boustrophedon order from the end nearest the vehicle, between cells the walk decides.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from ..errors import PlanningError
from ..model import Plan
from ..planning.direction import heading_deg, minimum_width_direction
from ..planning.free_space import extract_free_space, require_survey
from ..planning.path_search import (
    assemble_plan,
    build_path,
    edge_reach,
    stage_clock,
)
from ..planning.problem import Problem, polygons_of
from ..planning.sweep_fitting import MIN_SWEEP_M, LineCutter, complete_coverage, sweep_key
from ..planning.waypoint_graph import free_space

XY = tuple[float, float]
Segment = tuple[XY, XY]

# Vertex heights (across the sweeps) closer than this are one event, and two intervals that
# overlap by less than this only touch at a point (no passage between them).
EVENT_EPS_M = 1e-6


# ---------------------------------------------------------------------------------------------
# Decomposition


@dataclass(frozen=True, eq=False)
class Cell:
    """One cell of the decomposition, monotone in the sweep direction: every line parallel to
    the sweeps meets it in one interval.

    ``polygon`` is in ENU metres. ``slabs`` describes it in the frame rotated by −angle (sweeps
    horizontal) as a stack of trapezoids, one row (y0, y1, xl0, xr0, xl1, xr1) per slab between
    two consecutive event heights: left and right x at the bottom y0 and at the top y1.
    """

    polygon: Polygon
    slabs: np.ndarray = field(repr=False)

    @property
    def y_lo(self) -> float:
        return float(self.slabs[0, 0])

    @property
    def y_hi(self) -> float:
        return float(self.slabs[-1, 1])

    def extent(self, ya: float, yb: float) -> tuple[float, float]:
        """Smallest and largest rotated x of the cell between heights ``ya`` and ``yb``."""
        s = self.slabs
        rows = s[(s[:, 1] >= ya) & (s[:, 0] <= yb)]
        if len(rows) == 0:
            return self.crossing(min(max((ya + yb) / 2, self.y_lo), self.y_hi))
        ta = np.maximum(rows[:, 0], ya)
        tb = np.minimum(rows[:, 1], yb)
        left = min(_lerp(rows, 2, 4, ta).min(), _lerp(rows, 2, 4, tb).min())
        right = max(_lerp(rows, 3, 5, ta).max(), _lerp(rows, 3, 5, tb).max())
        return float(left), float(right)

    def crossing(self, y: float) -> tuple[float, float]:
        """The interval where the line at rotated height ``y`` crosses the cell."""
        s = self.slabs
        rows = s[(s[:, 0] <= y) & (y <= s[:, 1])]
        if len(rows) == 0:
            rows = s[[0]] if y < self.y_lo else s[[-1]]
            y = min(max(y, self.y_lo), self.y_hi)
        t = np.full(len(rows), y)
        return float(_lerp(rows, 2, 4, t).min()), float(_lerp(rows, 3, 5, t).max())


@dataclass(frozen=True)
class Decomposition:
    """Cells (ordered by their lowest rotated y, then x) and which cells share a boundary.

    ``adjacency[i]`` holds the cells that touch cell i along a cut line (a segment of positive
    length across which the vehicle can pass from one cell to the other).
    """

    angle: float
    cells: tuple[Cell, ...]
    adjacency: tuple[frozenset[int], ...]


def _lerp(rows: np.ndarray, bottom: int, top: int, y: np.ndarray) -> np.ndarray:
    """x of a trapezoid side (columns ``bottom`` at y0, ``top`` at y1) at heights ``y``."""
    h = rows[:, 1] - rows[:, 0]
    f = np.where(h > 0, (y - rows[:, 0]) / np.where(h > 0, h, 1.0), 0.0)
    return rows[:, bottom] + f * (rows[:, top] - rows[:, bottom])


def _rotate(xy: np.ndarray, angle: float) -> np.ndarray:
    """ENU → frame rotated by −angle about the origin (sweeps along +x)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.column_stack([xy[:, 0] * c + xy[:, 1] * s, -xy[:, 0] * s + xy[:, 1] * c])


def _unrotate(xy: np.ndarray, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.column_stack([xy[:, 0] * c - xy[:, 1] * s, xy[:, 0] * s + xy[:, 1] * c])


def decompose(region: BaseGeometry, angle: float) -> Decomposition:
    """Boustrophedon cellular decomposition (Choset 2000) of ``region`` for sweeps at ``angle``
    (radians from east).

    A slice parallel to the sweeps is moved across the region. Between two consecutive vertex
    heights it crosses the same edges, so the region there is a row of trapezoids; a trapezoid
    continues the cell below it when the two touch each other and nothing else. Cells therefore
    begin and end only where the slice's connectivity changes — IN (a new interval appears),
    OUT (one vanishes), split (one becomes two: the bottom of a hole) and merge (two become one:
    the top of a hole) — at the critical points of the outer ring and of the holes; at every
    other vertex the cell just bends (or widens, at an edge parallel to the sweeps). Exact: the
    cells tile the region, and every cell is monotone in the sweep direction.
    """
    parts = polygons_of(region)
    rings = [np.asarray(r.coords)[:, :2] for p in parts for r in (p.exterior, *p.interiors)]
    if not rings:
        return Decomposition(angle, (), ())
    segs = np.concatenate([np.column_stack([r[:-1], r[1:]]) for r in rings])
    a = _rotate(segs[:, :2], angle)
    b = _rotate(segs[:, 2:], angle)
    lv = _event_levels(a, b)
    slab, xb, xt = _slab_crossings(a, b, lv)
    cell_rows, adjacency = _sweep_slabs(lv, slab, xb, xt)
    cells = []
    for rows in cell_rows:
        slabs = np.asarray(rows, float)
        cells.append(Cell(_cell_polygon(slabs, angle), slabs))
    return Decomposition(angle, tuple(cells), tuple(frozenset(s) for s in adjacency))


def _event_levels(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Event heights: the edges' end heights (rotated frame), those closer than EVENT_EPS_M
    snapped to one."""
    ys = np.sort(np.concatenate([a[:, 1], b[:, 1]]))
    keep = np.concatenate([[True], np.diff(ys) > 0])
    ys = ys[keep]
    levels = [float(ys[0])]
    for y in ys[1:]:
        if y - levels[-1] > EVENT_EPS_M:
            levels.append(float(y))
    return np.asarray(levels)


def _slab_crossings(a: np.ndarray, b: np.ndarray, lv: np.ndarray):
    """Where each slanted edge ``a``-``b`` crosses the slabs between the levels ``lv``: per
    crossing its slab and its x at the slab's bottom and top, sorted by slab then by x."""
    ia = np.searchsorted(lv, a[:, 1], side="right") - 1
    ib = np.searchsorted(lv, b[:, 1], side="right") - 1
    slanted = ia != ib  # edges parallel to the sweeps never cross a slab
    a, b, ia, ib = a[slanted], b[slanted], ia[slanted], ib[slanted]
    up = ia < ib
    lo_pt = np.where(up[:, None], a, b)
    hi_pt = np.where(up[:, None], b, a)
    k0 = np.minimum(ia, ib)
    k1 = np.maximum(ia, ib)
    # The edge between its snapped end heights (moves its ends by < EVENT_EPS_M across).
    ey0, ey1 = lv[k0], lv[k1]
    dxdy = (hi_pt[:, 0] - lo_pt[:, 0]) / (ey1 - ey0)

    # Each edge crosses the slabs k0 .. k1-1: one row per (slab, edge) crossing, sorted by slab
    # and then by x at mid-slab (edges do not cross inside a slab), so that consecutive pairs
    # in a slab are the left and right sides of its trapezoids (even-odd rule).
    counts = k1 - k0
    edge = np.repeat(np.arange(len(k0)), counts)
    first = np.cumsum(counts) - counts
    slab = np.repeat(k0, counts) + (np.arange(len(edge)) - np.repeat(first, counts))
    x0, y0e, slope = lo_pt[edge, 0], ey0[edge], dxdy[edge]
    xb = x0 + (lv[slab] - y0e) * slope
    xt = x0 + (lv[slab + 1] - y0e) * slope
    order = np.lexsort((xb + xt, slab))
    return slab[order], xb[order], xt[order]


def _sweep_slabs(lv: np.ndarray, slab: np.ndarray, xb: np.ndarray, xt: np.ndarray):
    """Sweep the slabs bottom-up; each trapezoid either continues the cell below or opens one.
    Returns each cell's rows ``(y0, y1, xl0, xr0, xl1, xr1)`` and the cells' adjacency."""
    bounds = np.searchsorted(slab, np.arange(len(lv)))
    cell_rows: list[list[tuple[float, ...]]] = []
    adjacency: list[set[int]] = []
    prev: list[tuple[float, float, int]] = []  # tops of the slab below: (xl1, xr1, cell)
    for k in range(len(lv) - 1):
        y0, y1 = float(lv[k]), float(lv[k + 1])
        lo, hi = int(bounds[k]), int(bounds[k + 1])
        hi = lo + (hi - lo) // 2 * 2
        bot, top = xb[lo:hi].tolist(), xt[lo:hi].tolist()
        traps = [(bot[i], bot[i + 1], top[i], top[i + 1]) for i in range(0, hi - lo, 2)]
        below = _contacts([(p[0], p[1]) for p in prev], [(t[0], t[1]) for t in traps])
        up_count = [0] * len(prev)
        for js in below:
            for j in js:
                up_count[j] += 1
        cur: list[tuple[float, float, int]] = []
        for t, js in zip(traps, below):
            if len(js) == 1 and up_count[js[0]] == 1:
                cell = prev[js[0]][2]
            else:
                cell = len(cell_rows)
                cell_rows.append([])
                adjacency.append(set())
                for j in js:
                    other = prev[j][2]
                    adjacency[cell].add(other)
                    adjacency[other].add(cell)
            cell_rows[cell].append((y0, y1, t[0], t[1], t[2], t[3]))
            cur.append((t[2], t[3], cell))
        prev = cur
    return cell_rows, adjacency


def _contacts(tops: list[tuple[float, float]], bottoms: list[tuple[float, float]]):
    """For each bottom interval, the indices of the top intervals (of the slab below) it
    overlaps by more than EVENT_EPS_M. Both lists are sorted and disjoint: a two-pointer walk."""
    out: list[list[int]] = [[] for _ in bottoms]
    i = 0
    for j, (b0, b1) in enumerate(bottoms):
        while i < len(tops) and tops[i][1] <= b0 + EVENT_EPS_M:
            i += 1
        m = i
        while m < len(tops) and tops[m][0] < b1 - EVENT_EPS_M:
            if min(tops[m][1], b1) - max(tops[m][0], b0) > EVENT_EPS_M:
                out[j].append(m)
            m += 1
    return out


def _cell_polygon(slabs: np.ndarray, angle: float) -> Polygon:
    """The cell's outline in ENU: up its right side, down its left side."""
    right = np.column_stack([slabs[:, [3, 5]].ravel(), slabs[:, [0, 1]].ravel()])
    left = np.column_stack([slabs[:, [2, 4]].ravel(), slabs[:, [0, 1]].ravel()])[::-1]
    ring = np.concatenate([right, left])
    same = np.all(np.abs(np.diff(ring, axis=0, append=ring[:1])) < 1e-12, axis=1)
    ring = ring[~same]
    return Polygon(_unrotate(ring, angle))


# ---------------------------------------------------------------------------------------------
# Sweeps inside the cells


def cell_lanes(
    cell: Cell,
    cutter: LineCutter,
    spacing: float,
    reach: float,
    angle: float,
) -> list[list[Segment]]:
    """The cell's sweeps, lane by lane in increasing rotated y, each lane's sweeps along +x.

    Lanes are one spacing apart, centred in the cell (⌈height / spacing⌉ of them). A lane images
    its band of the cell: it runs from ``reach`` inside the band's leftmost point to ``reach``
    inside its rightmost (the end photos image the rest), clipped to the stretch of flight space
    on which the lane crosses this cell.
    """
    h = cell.y_hi - cell.y_lo
    n = max(1, math.ceil(h / spacing - 1e-9))
    first = cell.y_lo + (h - (n - 1) * spacing) / 2
    lanes: list[list[Segment]] = []
    for yc in first + spacing * np.arange(n):
        yc = float(yc)
        x0, x1 = cell.extent(yc - spacing / 2, yc + spacing / 2)
        lo, hi = x0 + reach, x1 - reach
        if hi - lo < MIN_SWEEP_M:
            mid = (x0 + x1) / 2
            lo, hi = mid - MIN_SWEEP_M / 2, mid + MIN_SWEEP_M / 2
        left, right = cell.crossing(yc)
        lane: list[tuple[float, float]] = []
        for f0, f1 in cutter.intervals(yc):
            if f1 < left - EVENT_EPS_M or f0 > right + EVENT_EPS_M:
                continue  # another stretch of the line: another cell's
            sa, sb = max(lo, f0), min(hi, f1)
            if sb - sa >= MIN_SWEEP_M - 1e-9:
                lane.append((sa, sb))
            elif f1 - f0 >= MIN_SWEEP_M:
                # Less than a sweep's length here: the nearest free metre still images it.
                c = min(max((sa + sb) / 2, f0 + MIN_SWEEP_M / 2), f1 - MIN_SWEEP_M / 2)
                lane.append((c - MIN_SWEEP_M / 2, c + MIN_SWEEP_M / 2))
        if lane:
            pts = np.asarray([[(sa, yc), (sb, yc)] for sa, sb in lane], float).reshape(-1, 2)
            enu = _unrotate(pts, angle)
            lanes.append([(_xy(enu[2 * i]), _xy(enu[2 * i + 1])) for i in range(len(lane))])
    return lanes


def _xy(p: np.ndarray) -> XY:
    return (float(p[0]), float(p[1]))


def _assign_extra(
    decomposition: Decomposition,
    lanes: list[list[list[Segment]]],
    extra: list[Segment],
) -> None:
    """Give each completion sweep to the cell holding its midpoint (else the nearest cell), in
    the lane nearest to it, so that it is flown with that cell."""
    if not extra:
        return
    angle = decomposition.angle
    polys = np.asarray([c.polygon for c in decomposition.cells], dtype=object)
    tree = shapely.STRtree(polys)
    mids = np.asarray([((a[0] + b[0]) / 2, (a[1] + b[1]) / 2) for a, b in extra], float)
    points = shapely.points(mids)
    rot_mid = _rotate(mids, angle)
    for k, (seg, point) in enumerate(zip(extra, points)):
        hits = tree.query(point, predicate="intersects")
        cell = int(hits.min()) if len(hits) else int(tree.nearest(point))
        ends = _rotate(np.asarray(seg, float), angle)
        if ends[1, 0] < ends[0, 0]:
            seg = (seg[1], seg[0])  # along +x, like the lanes
        cell_lanes_ = lanes[cell]
        if not cell_lanes_:
            cell_lanes_.append([seg])
            continue
        lane_y = [_rotate(np.asarray([lane[0][0]], float), angle)[0, 1] for lane in cell_lanes_]
        j = int(np.argmin(np.abs(np.asarray(lane_y) - rot_mid[k, 1])))
        cell_lanes_[j].append(seg)
    for cell_lanes_ in lanes:
        for lane in cell_lanes_:
            lane.sort(key=lambda s: float(_rotate(np.asarray(s, float), angle)[:, 0].sum()))


# ---------------------------------------------------------------------------------------------
# Order: depth-first walk of the adjacency graph, boustrophedon inside each cell


def boustrophedon(lanes: list[list[Segment]], from_top: bool, backward: bool) -> list[Segment]:
    """A cell's sweeps flown back and forth: lane by lane from the bottom (or top) lane, the
    first lane along +x (or −x), each next lane the other way."""
    seq = lanes[::-1] if from_top else lanes
    out: list[Segment] = []
    reverse = backward
    for lane in seq:
        if reverse:
            out.extend((b, a) for a, b in reversed(lane))
        else:
            out.extend(lane)
        reverse = not reverse
    return out


def _cell_tours(lanes: list[list[Segment]]) -> list[list[Segment]]:
    """The four ways to sweep a cell: from either end lane, starting either way along it."""
    return [boustrophedon(lanes, top, back) for top in (False, True) for back in (False, True)]


def order_cells(
    decomposition: Decomposition, lanes: list[list[list[Segment]]], home: XY
) -> list[Segment]:
    """Sweeps in the order of a depth-first walk of the cell adjacency graph (BCDH-CPP).

    The walk starts at the cell whose sweeps can begin nearest home; from each cell it goes on
    to the unvisited neighbour whose sweeps can begin nearest to where the vehicle is, and
    backtracks through visited cells when none is left. Cells are swept when first reached, in
    boustrophedon order from the entry nearest the vehicle. Cells with nothing to fly (no
    reachable ground) are walked through; a part of the free space no cut line reaches is walked
    next from the nearest cell.
    """
    n = len(decomposition.cells)
    tours = [_cell_tours(c) if c else [] for c in lanes]
    entries = [np.asarray([t[0][0] for t in ts], float) if ts else None for ts in tours]

    def distance(cell: int, pos: XY) -> float:
        e = entries[cell]
        if e is None:
            return float(decomposition.cells[cell].polygon.distance(shapely.Point(pos)))
        return float(np.hypot(e[:, 0] - pos[0], e[:, 1] - pos[1]).min())

    ordered: list[Segment] = []
    visited = [False] * n
    pos = home
    remaining = {i for i in range(n) if tours[i]}

    def visit(cell: int) -> None:
        nonlocal pos
        visited[cell] = True
        if not tours[cell]:
            return
        remaining.discard(cell)
        e = entries[cell]
        best = int(np.argmin(np.hypot(e[:, 0] - pos[0], e[:, 1] - pos[1])))
        ordered.extend(tours[cell][best])
        pos = ordered[-1][1]

    while remaining:
        start = min(remaining, key=lambda c: (distance(c, pos), c))
        visit(start)
        stack = [start]
        while stack:
            here = stack[-1]
            options = [c for c in decomposition.adjacency[here] if not visited[c]]
            if not options:
                stack.pop()
                continue
            nxt = min(options, key=lambda c: (distance(c, pos), c))
            visit(nxt)
            stack.append(nxt)
    return ordered


# ---------------------------------------------------------------------------------------------
# The planner


class BcdPlanner:
    """Boustrophedon cellular decomposition with a depth-first cell walk (the BCDH-CPP baseline).

    ``complete``: also run mavplan's coverage completion on ground the cells' sweeps leave dark
    (off by default: the baseline is the published method).
    """

    name = "bcd"

    def __init__(self, complete: bool = False) -> None:
        self.complete = complete

    def plan(self, problem: Problem) -> Plan:
        return plan_bcd(problem, complete=self.complete)


def plan_bcd(problem: Problem, complete: bool = False) -> Plan:
    """The BCD baseline's plan for ``problem`` (see the module docstring)."""
    timings, lap = stage_clock()

    fs = extract_free_space(problem)
    require_survey(fs)
    target, flight = fs.free_target, fs.flight
    lap("free_space")

    angle = minimum_width_direction(Polygon(problem.area.exterior))
    decomposition = decompose(target, angle)
    lap("decomposition")

    img = problem.imaging
    reach = edge_reach(problem)
    flight_r = affinity.rotate(flight, -math.degrees(angle), origin=(0, 0))
    minx, _, maxx, _ = flight_r.bounds
    cutter = LineCutter(flight_r, minx - 1.0, maxx + 1.0)
    lanes = [cell_lanes(c, cutter, img.spacing, reach, angle) for c in decomposition.cells]
    turnable: set[tuple] = set()
    if complete:
        sweeps = [s for cell in lanes for lane in cell for s in lane]
        extra, turns = complete_coverage(
            fs.reachable, flight, sweeps, img.spacing, img.footprint_across, reach
        )
        turnable = {sweep_key(s) for s, free in zip(extra, turns) if free}
        _assign_extra(decomposition, lanes, extra)
    if not any(lanes):
        raise PlanningError("no sweep fits in the free space; lower the altitude or --dsafe")
    lap("sweep_fitting")

    ordered = order_cells(decomposition, lanes, problem.home)
    space = free_space(flight)
    turnable_in_order = [sweep_key(s) in turnable for s in ordered]
    lap("ordering")

    legs = build_path(problem, ordered, space, turnable=turnable_in_order)
    lap("connections")

    return assemble_plan(
        problem, legs, fs, planner="bcd", direction_deg=heading_deg(angle), timings=timings
    )
