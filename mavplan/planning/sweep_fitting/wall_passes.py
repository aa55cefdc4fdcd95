"""Wall passes (after §3.4's sweeps): camera-on passes along the D_safe boundary of tall buildings.

The band sweeps and coverage completion image the reachable free space, the paper's target.
The ground inside the D_safe ring round a building too tall to overfly is ground to image too,
but a sweep parallel to the wall passes it at whatever distance the band grid puts it, so a
strip of ring beside the wall stays dark (a footprint reaches half its width into the ring only
from a sweep on the ring's edge). Like the headland passes of field planners, a wall pass flies
the edge of the flight space, where it borders a D_safe zone, but only on the stretches where
its photos image dark ground: a pass along a stretch of boundary, cut to the dark ground's
extent along it, is flown where it images at least ``min_dark_m2`` of ground no sweep images
(the planner asks for :data:`WALL_PASS_MIN_DARK_PHOTOS` of a photo's footprint), and the next
most imaging ones while the ground left dark exceeds the ground out of reach by more than
``max_dark_share`` of the ground. The passes are sweeps for the visiting-sequence stage like
any other.

The boundary is that of the flight space (the D_safe zones, clustered, with the clearance the
free-space stage gave them), so a pass keeps the clearance rule by construction; it runs
:data:`WALL_OFFSET_M` inside that boundary, straight along stretches that deviate from a line
by at most :data:`STRAIGHT_TOL_M`, and is cut to where its line is in the flight space. Its
ends keep the autopilot's waypoint spacing from its stretch's ends where a connection leaving
it bends (a reflex vertex of the flight space; not a courtyard's corner); a stretch too short
for that (a small building's side, a rounded corner's chord) gets its pass across its ends
instead, on along its line past a corner where the zone turns away from it. The spot sweeps
of completion whose ground the passes image are dropped (in a small courtyard the passes
along its sides image what one spot sweep in its middle did).

Multirotor only: a fixed wing rounds the ends of a pass on its turn radius, and here that turn
would be made beside a wall at exactly the clearance (see docs/algorithm.md).
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry
from shapely.geometry.polygon import orient

from ...metrics import ground_out_of_reach
from ..free_space import FreeSpaceModel
from ..problem import polygons_of
from .bands import (
    MIN_SWEEP_M,
    EdgeGrid,
    ring_segments,
    rotated_edges,
    scan_intervals,
)
from .completion import (
    sweep_strips,
)

XY = tuple[float, float]
Segment = tuple[XY, XY]


class WallPasses(NamedTuple):
    """What :func:`wall_passes` adds and takes away: the ``passes``, and ``dropped``, the spot
    sweeps of completion (indices into the sweeps given) they make redundant."""

    passes: list[Segment]
    dropped: list[int]


# A wall pass that images at least this share of one photo's footprint of dark ground is
# flown (the planner's default; wall_passes takes m²): a pass costs its connection, a turn at
# each end and its photos. With the paper's 20 x 30 m footprint a sixth is 100 m², a 10 m strip
# of ring along 10 m of wall; larger photos image more per pass, so the bar rises with them.
WALL_PASS_MIN_DARK_PHOTOS = 1 / 6
WALL_PASS_MIN_DARK_M2 = 100.0
# Passes that image less are flown too, those imaging most first, until the ground left dark
# is at most the ground out of reach plus this share of the ground to image (half the issue's
# tolerance of 0.002 below the attainable).
WALL_PASS_DARK_SHARE = 0.001
# How far inside the flight space's boundary a pass runs (clear of the boundary for the
# scanline and the tests of the path stage; the ground it leaves dark is this wide).
WALL_OFFSET_M = 0.05
# A stretch of boundary is flown as one straight pass if it deviates from a line by at most this
# (less than WALL_OFFSET_M: the offset line stays inside the flight space).
STRAIGHT_TOL_M = 0.02
# Dark pieces smaller than this (m²) do not extend a pass (crumbs between photo rectangles).
CRUMB_M2 = 0.5


def wall_passes(
    fs: FreeSpaceModel,
    sweeps: list[Segment],
    across: float,
    edge_reach: float,
    min_dark_m2: float = WALL_PASS_MIN_DARK_M2,
    max_dark_share: float = WALL_PASS_DARK_SHARE,
    reach: float | None = None,
    end_gap: float = 0.0,
    turnable: Sequence[bool] = (),
) -> WallPasses:
    """Passes along the flight space's boundary with the D_safe zones that image the ground to
    image beside walls which ``sweeps`` leave dark.

    Parameters
    ----------
    fs : the free space (``target`` the ground to image, ``flight`` where the vehicle may fly,
        ``boundary`` the flight boundary, whose edges are not walls).
    sweeps : every sweep so far (band sweeps and completion), (start, end) in ENU metres.
    across : footprint width across the flight direction, metres.
    edge_reach : how far beyond its end line a sweep's end photo images for sure, metres.
    min_dark_m2 : a pass that images at least this much dark ground is flown.
    max_dark_share : passes imaging less are flown too, most imaging first, until the ground
        left dark is at most the ground out of reach (farther than ``reach`` from the flight
        space) plus this share of the ground to image.
    reach : how far from the flight space ground counts as in reach for ``max_dark_share``
        (default ``across`` / 2; the planner gives half the footprint's shorter side, the
        measure of ``attainable`` in :mod:`mavplan.metrics`).
    end_gap : least distance from a pass's end to any other sweep's end (the autopilot's
        waypoint spacing: the path cannot move sweep ends apart); a pass is shortened to keep
        it, none is shorter than it, and one is dropped when less is left.
    turnable : per sweep, whether the path stage may turn it about its middle (a spot sweep
        of completion). The spot sweeps whose ground the passes and the other sweeps image are
        dropped; the passes' ends keep ``end_gap`` from wherever the others' ends may be.

    Returns
    -------
    :class:`WallPasses`: the passes, (start, end) each, in boundary order (none when nothing
    beside a wall is dark), and the spot sweeps they make redundant (with an ``end_gap``).

    Examples
    --------
    A 40 m tower in a 200 m square (tall: flown round) and sweeps every 20 m along x, those
    level with the tower stopped at its D_safe zone (10 m, plus the default 2 m tracking
    margin). The ring round the tower stays dark: south and north the sweeps at y = 50 and 150
    image up to 10 m from their line, east and west the stopped sweeps' end photos 10 m past
    their ends. One pass along each side of the zone images it:

    >>> from shapely.geometry import box
    >>> from mavplan.camera import footprint_imaging
    >>> from mavplan.model import Vehicle
    >>> from mavplan.planning.free_space import extract_free_space
    >>> from mavplan.planning.problem import LocalObstacle, Problem
    >>> tower = LocalObstacle(box(80, 80, 120, 120), 100.0)
    >>> problem = Problem(box(0, 0, 200, 200), (tower,), (-20.0, -20.0),
    ...                   footprint_imaging(20, 20, 60), Vehicle(d_safe=10.0))
    >>> fs = extract_free_space(problem)
    >>> rows = [((0.0, y), (200.0, y)) for y in (10, 30, 50, 150, 170, 190)]
    >>> rows += [((0.0, y), (66.0, y)) for y in (70, 90, 110, 130)]
    >>> rows += [((134.0, y), (200.0, y)) for y in (70, 90, 110, 130)]
    >>> passes = wall_passes(fs, rows, 20.0, 10.0).passes
    >>> len(passes), sorted(round(a[1]) for a, b in passes if abs(a[1] - b[1]) < 1e-6)
    (4, [67, 133])
    """
    dark = _dark_ground(fs.target, sweeps, across, edge_reach)
    if not dark:
        return WallPasses([], [])
    runs, bends = boundary_runs(fs.flight, fs.boundary, end_gap)
    if not len(runs):
        return WallPasses([], [])
    tree = shapely.STRtree(np.asarray(dark, dtype=object))
    pieces = np.asarray(dark, dtype=object)
    spots = [k for k, t in enumerate(turnable[: len(sweeps)]) if t]
    clear = _sweep_ends([s for k, s in enumerate(sweeps) if k not in set(spots)], [], end_gap)
    passes, owner, spans = _passes(fs, runs, bends, pieces, tree, clear, across, edge_reach,
                                   end_gap)  # fmt: skip
    if not passes:
        return WallPasses([], [])
    # The small passes are flown until the ground left dark (by the sweeps' and passes' strips)
    # is at most the ground out of the camera's reach plus the share of the ground: until the
    # kept passes image the excess of the dark ground over that.
    reach = across / 2 if reach is None else reach
    allowed = ground_out_of_reach(fs, reach).area + max_dark_share * fs.target.area
    excess = float(shapely.area(pieces).sum()) - allowed
    kept = _selected(passes, pieces, tree, across, edge_reach, min_dark_m2, excess)
    if end_gap <= 0:
        return WallPasses([passes[k] for k in kept], [])
    chosen = [passes[k] for k in kept]
    dropped, clear = _redundant_spots(fs.target, sweeps, spots, chosen, clear, across,
                                      edge_reach, end_gap)  # fmt: skip
    spaced, _ = _spaced_ends(chosen, [runs[owner[k]] for k in kept],
                             [bends[owner[k]] for k in kept], [spans[k] for k in kept], clear,
                             end_gap)  # fmt: skip
    return WallPasses(spaced, dropped)


def _redundant_spots(
    target: BaseGeometry, sweeps: list[Segment], spots: list[int], passes: list[Segment],
    clear: tuple[np.ndarray, np.ndarray], across: float, edge_reach: float, gap: float,
) -> tuple[list[int], tuple[np.ndarray, np.ndarray]]:  # fmt: skip
    """The spot sweeps (indices into ``sweeps``) whose ground the passes and the other sweeps
    image (their strips: :func:`.completion.sweep_strips`): in a courtyard the passes along its
    sides image what one spot sweep in its middle did, and the spot sweep, which the path stage
    turns about its middle, would leave a pass's end no room. And ``clear``
    (:func:`_sweep_ends`) with the spot sweeps left added, as the path stage may turn them."""
    out = _imaged_spots(target, sweeps, spots, passes, across, edge_reach)
    left = [sweeps[k] for k in spots if k not in set(out)]
    turned = _sweep_ends(left, [True] * len(left), gap)
    return out, (np.vstack([clear[0], turned[0]]), np.concatenate([clear[1], turned[1]]))


def _imaged_spots(
    target: BaseGeometry, sweeps: list[Segment], spots: list[int], passes: list[Segment],
    across: float, edge_reach: float,
) -> list[int]:  # fmt: skip
    """The spot sweeps among ``spots`` whose strip's ground the others' strips image, one by
    one (a spot sweep dropped no longer images the next one's)."""
    if not spots or not passes:
        return []
    strips = sweep_strips(list(sweeps) + list(passes), across, edge_reach)
    tree = shapely.STRtree(strips)
    out: list[int] = []
    for k in spots:
        ground = shapely.intersection(strips[k], target)
        others = [j for j in tree.query(strips[k]).tolist() if j != k and j not in out]
        rest = ground.difference(shapely.union_all(strips[others])) if others else ground
        if rest.area < CRUMB_M2:
            out.append(k)
    return out


def _passes(
    fs: FreeSpaceModel, runs: np.ndarray, bends: np.ndarray, pieces: np.ndarray,
    tree: shapely.STRtree, clear: tuple[np.ndarray, np.ndarray], across: float,
    edge_reach: float, end_gap: float,
) -> tuple[list[Segment], list[int], list[list[tuple[float, float]]]]:  # fmt: skip
    """The candidate passes (:func:`_candidates`) cut to the flight space and, with an
    ``end_gap``, each clear of the sweeps' ends (``clear``: :func:`_sweep_ends`; so that the
    choice sees it as flown); with the run of each and its run's allowed ends
    (:func:`_allowed_ends`). ``bends``: per run, whether a connection may bend at its start
    and at its end (:func:`boundary_runs`)."""
    grid = EdgeGrid(fs.flight)
    # Runs too short to hold a pass inside them (ends end_gap inside it where a connection may
    # bend) may have one across their ends, where the line goes on in the flight space.
    shortest = max(MIN_SWEEP_M, end_gap)
    length = np.hypot(*(runs[:, 2:] - runs[:, :2]).T)
    gaps = bends * end_gap
    short = length < gaps.sum(axis=1) + shortest
    reach_out = np.zeros((len(runs), 2))
    if end_gap > 0 and short.any():
        reach_out[short] = _line_reach(runs[short], grid, fs.flight, 2 * end_gap + shortest)
    candidates, owner = _candidates(runs, gaps, pieces, tree, across, edge_reach, end_gap,
                                    reach_out)  # fmt: skip
    if not candidates:
        return [], [], []
    passes, owner = _in_flight(candidates, owner, fs.flight, grid)
    spans = [_allowed_ends(float(length[r]), end_gap, *gaps[r], *reach_out[r]) for r in owner]
    if end_gap > 0:
        passes, keep = _spaced_ends(passes, [runs[r] for r in owner], [bends[r] for r in owner],
                                    spans, clear, end_gap, alone=True)  # fmt: skip
        owner, spans = [owner[k] for k in keep], [spans[k] for k in keep]
    return passes, owner, spans


def _spaced_ends(
    passes: list[Segment], runs: list[np.ndarray], bends: list[np.ndarray],
    spans: list[list[tuple[float, float]]], clear: tuple[np.ndarray, np.ndarray], gap: float,
    alone: bool = False,
) -> tuple[list[Segment], list[int]]:  # fmt: skip
    """Each pass with its ends moved inwards along it until they are clear of the other
    sweeps' ends (``clear``: :func:`_sweep_ends`), ``gap`` from every end of the passes before
    it (a wall pass runs past the ends of the sweeps that stop at the same boundary) and from
    the ends of its own stretch of boundary where a connection may bend (``runs`` and
    ``bends``, one per pass: a pass across a stretch's end stays across it). A pass that would
    be left shorter than ``gap`` (or MIN_SWEEP_M) has them moved outwards instead, where they
    stay in its stretch's ``spans`` (:func:`_allowed_ends`: a pass beside a short sweep just as
    long, a completion sweep a few metres off the wall, is lengthened past its ends); else it
    is dropped. ``alone``: each clear of the sweeps' ends only, not of the passes before it.
    Returns the passes and the index of each among ``passes``."""
    ends, radii = clear
    out: list[Segment] = []
    index: list[int] = []
    for k, ((a, b), run, bend, allowed) in enumerate(zip(passes, runs, bends, spans)):
        p, q = np.asarray(a, float), np.asarray(b, float)
        length = float(np.hypot(*(q - p)))
        u = (q - p) / length
        corners = np.reshape(run, (2, 2))[np.asarray(bend, bool)]
        near = np.vstack([ends, corners])
        r = np.concatenate([radii, np.full(len(corners), gap)])
        t0 = _clear_of(p, u, near, r)
        t1 = _clear_of(q, -u, near, r)
        if length - t0 - t1 >= max(MIN_SWEEP_M, gap) - 1e-9:  # a pass just that long stays
            p, q = p + u * t0, q - u * t1
        else:
            p = p - u * (_clear_of(p, -u, near, r) if t0 > 0 else 0.0)
            q = q + u * (_clear_of(q, u, near, r) if t1 > 0 else 0.0)
            along = [float((e - run[:2]) @ u) for e in (p, q)]  # on the stretch, from its start
            if not all(any(lo - 1e-9 <= t <= hi + 1e-9 for lo, hi in allowed) for t in along):
                continue
        out.append((tuple(p.tolist()), tuple(q.tolist())))
        index.append(k)
        if not alone:
            ends, radii = np.vstack([ends, p, q]), np.concatenate([radii, [gap, gap]])
    return out, index


def _sweep_ends(
    sweeps: list[Segment], turnable: Sequence[bool], gap: float
) -> tuple[np.ndarray, np.ndarray]:
    """The points a pass's ends keep clear of, and how far: each sweep's ends by ``gap``; of a
    turnable one (the path stage turns a spot sweep about its middle) or one shorter than
    ``gap`` (the path stage lengthens it to ``gap``, about its middle or from one end) its
    middle, by ``gap`` plus the farthest its ends may then be from it."""
    if not sweeps:
        return np.empty((0, 2)), np.empty(0)
    ab = np.asarray(sweeps, float).reshape(-1, 4)
    half = np.hypot(ab[:, 2] - ab[:, 0], ab[:, 3] - ab[:, 1]) / 2
    turns = 2 * half < gap - 1e-9
    turns[: len(turnable)] |= np.asarray(turnable, bool)[: len(ab)]
    reach = np.where(half < gap / 2, gap - half, half)
    fixed = ab[~turns].reshape(-1, 2)
    middles = (ab[turns, :2] + ab[turns, 2:]) / 2
    return (np.vstack([fixed, middles]),
            np.concatenate([np.full(len(fixed), gap), gap + reach[turns]]))  # fmt: skip


def _clear_of(e: np.ndarray, u: np.ndarray, points: np.ndarray, radii: np.ndarray) -> float:
    """How far ``e`` moves along ``u`` until it is its radius from every point (a few rounds:
    a move can bring it near another)."""
    t = 0.0
    for _ in range(8):
        w = e + u * t - points
        d2 = (w * w).sum(axis=1)
        near = np.flatnonzero(d2 < (radii - 1e-9) ** 2)
        if not len(near):
            return t
        along = w[near] @ u
        off2 = d2[near] - along**2
        r2 = radii[near] ** 2
        t += float((-along + np.sqrt(np.maximum(r2 - off2, 0.0))).max()) + 1e-6
    return t


def _dark_ground(
    target: BaseGeometry, sweeps: list[Segment], across: float, edge_reach: float
) -> list[Polygon]:
    """The pieces of ``target`` outside every sweep's strip (what it surely images)."""
    strips = sweep_strips(sweeps, across, edge_reach)
    rest = target if not len(strips) else target.difference(shapely.union_all(strips))
    return [p for p in polygons_of(rest) if p.area >= CRUMB_M2]


def boundary_runs(
    flight: BaseGeometry, boundary: BaseGeometry, gap: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """The straight stretches of the flight space's boundary with the D_safe zones, and at
    which of their ends a connection may bend.

    Each ring of ``flight`` (exteriors counter-clockwise, holes clockwise: the flight space on
    the left) is simplified to within :data:`STRAIGHT_TOL_M` (Douglas-Peucker, from its sharpest
    corner, so no straight side is cut at the ring's first vertex); the simplified edges that do
    not run along the flight boundary's own edge (``boundary``: the AOI grown, where no wall is)
    are the runs. A shortest connection bends only at a *reflex* vertex of the flight space,
    where its ring turns right (away from it: round a zone's corner); at a convex one (a
    courtyard's corner, where two zones meet) none does. A run's end is a bend when a reflex
    vertex of any ring lies within ``gap`` of it (itself included).

    Parameters
    ----------
    flight : where the vehicle may fly.
    boundary : the flight boundary polygon.
    gap : metres (the waypoint spacing a pass's ends keep from a bend).

    Returns
    -------
    Rows (x0, y0, x1, y1), the flight space on the left of each; and per row (start, end),
    True where that end is a bend.

    Examples
    --------
    A courtyard's flight space, a 20 m square: four runs, no bend at any of their ends.

    >>> from shapely.geometry import box
    >>> runs, bends = boundary_runs(box(0, 0, 20, 20), box(-50, -50, 70, 70), 5.0)
    >>> len(runs), bool(bends.any())
    (4, False)
    """
    rings = []
    for part in polygons_of(flight):
        part = orient(part, sign=1.0)
        rings += [part.exterior, *part.interiors]
    rows = [_simplified_edges(np.asarray(r.coords)) for r in rings]
    edges = np.concatenate(rows) if rows else np.empty((0, 4))
    if not len(edges):
        return edges, np.zeros((0, 2), bool)
    mid = shapely.points((edges[:, :2] + edges[:, 2:]) / 2)
    outer = shapely.get_exterior_ring(boundary)
    shapely.prepare(outer)
    keep = shapely.distance(outer, mid) > 10 * STRAIGHT_TOL_M
    length = np.hypot(edges[:, 2] - edges[:, 0], edges[:, 3] - edges[:, 1])
    runs = edges[keep & (length >= MIN_SWEEP_M)]
    reflex = np.concatenate([_reflex_vertices(r) for r in rows]) if rows else np.empty((0, 2))
    ends = shapely.points(runs.reshape(-1, 2))
    bends = np.zeros(len(ends), bool)
    if len(reflex) and len(ends):
        near, _ = shapely.STRtree(shapely.points(reflex)).query(
            ends, predicate="dwithin", distance=max(gap, 1e-6))
        bends[near] = True
    return runs, bends.reshape(-1, 2)


def _reflex_vertices(edges: np.ndarray) -> np.ndarray:
    """The vertices of a closed ring's edges (rows x0, y0, x1, y1, in order, the flight space
    on the left) where it turns right."""
    if not len(edges):
        return np.empty((0, 2))
    d = edges[:, 2:] - edges[:, :2]
    nxt = np.roll(d, -1, axis=0)
    cross = d[:, 0] * nxt[:, 1] - d[:, 1] * nxt[:, 0]
    return edges[cross < 0, 2:]


def _simplified_edges(coords: np.ndarray) -> np.ndarray:
    """The edges of a closed ring simplified to within STRAIGHT_TOL_M, starting at its
    sharpest corner."""
    pts = coords[:-1]
    if len(pts) < 3:
        return np.empty((0, 4))
    prev, nxt = np.roll(pts, 1, axis=0), np.roll(pts, -1, axis=0)
    a, b = pts - prev, nxt - pts
    turn = np.abs(np.arctan2(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0], (a * b).sum(axis=1)))
    start = int(np.argmax(turn))
    ring = np.concatenate([pts[start:], pts[:start], pts[start : start + 1]])
    simple = np.asarray(shapely.simplify(shapely.linestrings(ring), STRAIGHT_TOL_M).coords)
    return np.column_stack([simple[:-1], simple[1:]])


def _candidates(
    runs: np.ndarray, gaps: np.ndarray, pieces: np.ndarray, tree: shapely.STRtree,
    across: float, edge_reach: float, end_gap: float, reach_out: np.ndarray,
) -> tuple[list[Segment], list[int]]:  # fmt: skip
    """For each run, the passes along it that image its dark ground: the dark pieces within
    half a footprint on its wall side, by their extent along the run, joined where less than
    two edge reaches apart (one pass images both), each pass cut to image just that extent
    (inside the run, ``gaps`` (start, end) inside its ends, or across its ends where the run
    is too short: :func:`_across_ends`). Returns the passes and the run of each."""
    p, q = runs[:, :2], runs[:, 2:]
    length = np.hypot(*(q - p).T)
    u = (q - p) / length[:, None]
    n = np.column_stack([-u[:, 1], u[:, 0]])  # towards the flight space
    line_p = p + n * WALL_OFFSET_M
    # The wall side of each pass's strip (the flight side is free space, imaged already).
    lo, hi = np.full(len(runs), -edge_reach), length + edge_reach
    side = WALL_OFFSET_M - across / 2
    rings = np.stack([line_p + u * lo[:, None], line_p + u * hi[:, None],
                      line_p + u * hi[:, None] + n * side, line_p + u * lo[:, None] + n * side],
                     axis=1)  # fmt: skip
    rects = shapely.polygons(rings)
    run_ix, piece_ix = tree.query(rects, predicate="intersects")
    if not len(run_ix):
        return [], []
    seen = shapely.intersection(pieces[piece_ix], rects[run_ix])
    big = shapely.area(seen) >= CRUMB_M2
    run_ix, seen = run_ix[big], seen[big]
    coords, owner = shapely.get_coordinates(seen, return_index=True)
    along = ((coords - line_p[run_ix[owner]]) * u[run_ix[owner]]).sum(axis=1)
    t0 = np.full(len(seen), np.inf)
    t1 = np.full(len(seen), -np.inf)
    np.minimum.at(t0, owner, along)
    np.maximum.at(t1, owner, along)
    out: list[Segment] = []
    owner: list[int] = []
    shortest = max(MIN_SWEEP_M, end_gap)
    for r in np.unique(run_ix).tolist():
        mine = np.flatnonzero(run_ix == r)
        for a, b in _joined(t0[mine], t1[mine], 2 * edge_reach):
            # Ends at least end_gap inside the stretch where it ends at a bend: a connection
            # leaving a pass bends at the boundary's vertex there, which the path cannot move
            # away from the wall.
            g0, g1 = gaps[r].tolist()
            s0, s1 = _cut(a - g0, b - g0, float(length[r]) - g0 - g1, edge_reach, shortest)
            s0, s1 = s0 + g0, s1 + g0
            if s1 <= s0 and end_gap > 0:
                ends = _allowed_ends(float(length[r]), end_gap, g0, g1, *reach_out[r])
                s0, s1 = _across_ends(a, b, ends, edge_reach, shortest)
            if s1 > s0:
                out.append((tuple((line_p[r] + u[r] * s0).tolist()),
                            tuple((line_p[r] + u[r] * s1).tolist())))  # fmt: skip
                owner.append(r)
    return out, owner


def _allowed_ends(
    length: float, gap: float, gap0: float, gap1: float, before: float, after: float
) -> list[tuple[float, float]]:
    """Where along a run [0, length] (extended by ``before`` and ``after`` where its line goes
    on in the flight space) a pass may end: at least ``gap0`` and ``gap1`` from its start and
    its end (``gap`` at a bend, where a connection leaving the pass bends at the boundary's
    vertex; 0 at a courtyard's corner) and ``gap`` from where the line leaves the flight space
    inside the run. Beyond a run's end the line goes on only past a corner where the D_safe
    zone turns away from it (a rounded zone corner), and the first bend of a connection from a
    point there lies on the zone's boundary about as far from it as the run's end is."""
    lo = gap0 if before >= 0 else gap - before
    hi = length - gap1 if after >= 0 else length + after - gap
    inner = (lo, hi)
    spans = [(-before + gap, -gap), inner, (length + gap, length + after - gap)]
    return [(lo, hi) for lo, hi in spans if hi >= lo]


def _across_ends(
    a: float, b: float, ends: list[tuple[float, float]], edge_reach: float, shortest: float
) -> tuple[float, float]:
    """The shortest pass [s0, s1] along a run, at least ``shortest`` long, with both ends in
    ``ends`` (:func:`_allowed_ends`), that images [a, b] (s0 ≤ a + edge_reach, s1 ≥ b −
    edge_reach), or else images most of it; (0, 0) when no two ends are far enough apart.
    For a stretch too short to hold a pass inside it (a small building's side, a rounded
    corner's chord), the pass runs across one or both of its ends."""
    want0, want1 = a + edge_reach, b - edge_reach
    starts = {v for lo, hi in ends for v in (lo, hi, min(max(want0, lo), hi))}
    stops = {v for lo, hi in ends for v in (lo, hi, min(max(want1, lo), hi))}
    best, pick = None, (0.0, 0.0)
    for s0 in sorted(starts):
        for s1 in sorted(stops):
            if s1 - s0 < shortest - 1e-9:
                continue
            dark = max(0.0, s0 - want0) + max(0.0, want1 - s1)  # [a, b] left out
            key = (round(dark, 6), s1 - s0)
            if best is None or key < best:
                best, pick = key, (s0, s1)
    return pick


def _joined(t0: np.ndarray, t1: np.ndarray, gap: float) -> list[tuple[float, float]]:
    """Intervals [t0, t1] merged where less than ``gap`` apart, in order."""
    out: list[list[float]] = []
    for a, b in sorted(zip(t0.tolist(), t1.tolist())):
        if out and a <= out[-1][1] + gap:
            out[-1][1] = max(out[-1][1], b)
        else:
            out.append([a, b])
    return [(a, b) for a, b in out]


def _cut(
    a: float, b: float, length: float, edge_reach: float, shortest: float = MIN_SWEEP_M
) -> tuple[float, float]:
    """The part of a run [0, length] a pass flies to image [a, b] along it: edge_reach inside
    both ends, at least ``shortest`` long (the waypoint spacing: the path would lengthen a
    shorter sweep towards whatever is near it), within the run."""
    s0, s1 = a + edge_reach, b - edge_reach
    if s1 - s0 < shortest:
        mid = (a + b) / 2
        s0, s1 = mid - shortest / 2, mid + shortest / 2
    if length < shortest:
        return 0.0, 0.0
    shift = max(0.0, -s0) - max(0.0, s1 - length)
    s0, s1 = max(0.0, s0 + shift), min(length, s1 + shift)
    return s0, s1


def _line_intervals(
    grid: EdgeGrid, flight: BaseGeometry, a: XY, b: XY, pad: float = 1.0
) -> tuple[list[tuple[float, float]], float, float, float]:
    """The intervals of the line a → b inside ``flight``, in the line's rotated frame (x along
    it at height y): (intervals, angle, y, x0 of a)."""
    angle = math.atan2(b[1] - a[1], b[0] - a[0])
    c, s = math.cos(angle), math.sin(angle)
    x0, x1 = a[0] * c + a[1] * s, b[0] * c + b[1] * s
    y = -a[0] * s + a[1] * c
    window = (min(a[0], b[0]) - pad, min(a[1], b[1]) - pad,
              max(a[0], b[0]) + pad, max(a[1], b[1]) + pad)  # fmt: skip
    found = grid.scanner(window, angle)(y, x0, x1)
    if found is None:  # an edge along the line: the exact way
        local = shapely.make_valid(shapely.clip_by_rect(flight, *window))
        found = scan_intervals(rotated_edges(ring_segments(local), angle), y, x0, x1)
    return found, angle, y, x0


def _line_reach(
    runs: np.ndarray, grid: EdgeGrid, flight: BaseGeometry, most: float
) -> np.ndarray:
    """Per run, how far (up to ``most``) the line a pass along it flies (WALL_OFFSET_M into
    the flight space) goes on inside the flight space before the run's start and past its end,
    on the stretch of it in the flight space through the run's middle: rows (before, after),
    negative where that stretch ends inside the run (at the flight boundary's edge)."""
    out = np.full((len(runs), 2), -np.inf)
    for k, (x0, y0, x1, y1) in enumerate(runs.tolist()):
        length = math.hypot(x1 - x0, y1 - y0)
        ux, uy = (x1 - x0) / length, (y1 - y0) / length
        nx, ny = -uy * WALL_OFFSET_M, ux * WALL_OFFSET_M
        a = (x0 + nx - ux * most, y0 + ny - uy * most)
        b = (x1 + nx + ux * most, y1 + ny + uy * most)
        found, _, _, start = _line_intervals(grid, flight, a, b)
        lo, hi = start + most, start + most + length  # the run's ends along the line
        for f0, f1 in found:
            if f0 <= (lo + hi) / 2 <= f1:
                out[k] = (lo - f0, f1 - hi)
    return np.minimum(out, most)


def _in_flight(
    candidates: list[Segment], owner: list[int], flight: BaseGeometry, grid: EdgeGrid
) -> tuple[list[Segment], list[int]]:
    """Each candidate cut to the parts of its line inside ``flight`` (a pass ending at a sharp
    concave corner of the flight space would poke out of it by its offset), those at least
    MIN_SWEEP_M long, with the run of each."""
    out: list[Segment] = []
    runs: list[int] = []
    for (a, b), r in zip(candidates, owner):
        found, angle, y, _ = _line_intervals(grid, flight, a, b)
        c, s = math.cos(angle), math.sin(angle)
        for f0, f1 in found:
            if f1 - f0 >= MIN_SWEEP_M - 1e-9:
                out.append(((f0 * c - y * s, f0 * s + y * c), (f1 * c - y * s, f1 * s + y * c)))
                runs.append(r)
    if out:
        shapely.prepare(flight)
        ok = shapely.covers(flight, shapely.linestrings(np.asarray(out, float))).tolist()
        out = [seg for seg, keep in zip(out, ok) if keep]
        runs = [r for r, keep in zip(runs, ok) if keep]
    return out, runs


def _selected(
    passes: list[Segment], pieces: np.ndarray, tree: shapely.STRtree, across: float,
    edge_reach: float, min_dark_m2: float, excess_m2: float,
) -> list[int]:  # fmt: skip
    """The passes that each image at least ``min_dark_m2`` of dark ground no pass kept before
    them images (tried by what they image alone, most first: the short passes round a zone's
    rounded corner image much of what the sides' passes do); then, of the others, the one that
    images most of what no kept pass does, and so on, until the kept passes image
    ``excess_m2``. Returns the indices of the kept passes, in order."""
    strips = sweep_strips(passes, across, edge_reach)
    strip_ix, piece_ix = tree.query(strips, predicate="intersects")
    if not len(strip_ix):
        return []
    imaged = np.empty(len(passes), dtype=object)
    imaged[:] = [shapely.Polygon()] * len(passes)
    parts = shapely.intersection(pieces[piece_ix], strips[strip_ix])
    for k in np.unique(strip_ix).tolist():
        imaged[k] = shapely.union_all(parts[strip_ix == k])
    alone = shapely.area(imaged)
    near = shapely.STRtree(strips)
    kept = np.zeros(len(passes), bool)

    def gain(k: int) -> float:
        others = near.query(imaged[k])
        others = others[kept[others]]
        if not len(others):
            return float(alone[k])
        return float(shapely.area(shapely.difference(imaged[k], shapely.union_all(strips[others]))))

    order = np.argsort(-alone, kind="stable").tolist()
    imaged_m2 = 0.0  # by the kept passes, each counted for what no pass kept before images
    for k in order:
        if alone[k] >= min_dark_m2:
            g = gain(k)
            if g >= min_dark_m2:
                kept[k] = True
                imaged_m2 += g
    # Lazy greedy: a gain only shrinks as passes are kept, so a recomputed gain still at the
    # top of the heap is the largest.
    heap = [(-float(alone[k]), k) for k in order if not kept[k] and alone[k] >= CRUMB_M2]
    heapq.heapify(heap)
    while heap and imaged_m2 < excess_m2:
        _, k = heapq.heappop(heap)
        g = gain(k)
        if heap and g < -heap[0][0] - 1e-9:
            heapq.heappush(heap, (-g, k))
            continue
        if g < CRUMB_M2:
            break
        kept[k] = True
        imaged_m2 += g
    return np.flatnonzero(kept).tolist()
