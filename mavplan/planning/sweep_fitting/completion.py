"""Complete coverage (paper §3.4, completed): the ground the band sweeps leave dark gets sweeps too.

The photo strips of the band sweeps are subtracted from the ground to image; what is left and wide
enough to matter gets sweeps of its own (:func:`complete_coverage`), along its long axis, or a
spot sweep where a piece is smaller than one photo.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import shapely
import shapely.errors
from shapely import affinity
from shapely.geometry import Polygon, box
from shapely.geometry.base import BaseGeometry
from shapely.ops import nearest_points

from ..problem import polygons_of, snapped_polygons
from .bands import (
    MIN_SWEEP_M,
    XY,
    EdgeGrid,
    fit_band_sweeps,
    ring_segments,
    rotated_bounds,
    rotated_edges,
    scan_intervals,
)


def sweep_strips(sweeps: list[tuple[XY, XY]], across: float, edge_reach: float) -> np.ndarray:
    """Ground each sweep surely images: its segment grown by ``edge_reach`` at both ends and by
    half the footprint width across (photos are at most one trigger distance ≤ footprint length
    apart, so they image a continuous strip)."""
    if not sweeps:
        return np.empty(0, dtype=object)
    ends = np.asarray(sweeps, float)  # (n, 2, 2)
    d = ends[:, 1] - ends[:, 0]
    length = np.hypot(d[:, 0], d[:, 1])
    u = d / np.where(length > 0, length, 1.0)[:, None]
    u[length == 0] = (1.0, 0.0)
    n = np.column_stack([-u[:, 1], u[:, 0]]) * (across / 2)
    a = ends[:, 0] - u * edge_reach
    b = ends[:, 1] + u * edge_reach
    rings = np.stack([a - n, b - n, b + n, a + n, a - n], axis=1)
    return snapped_polygons(rings)


def uncovered_parts(
    target: BaseGeometry, strips: np.ndarray, min_width: float = 0.5
) -> list[Polygon]:
    """Pieces of ``target`` outside every strip, ignoring slivers thinner than ``min_width``."""
    return _thick_pieces(_uncovered(target, strips), min_width)


def _uncovered(target: BaseGeometry, strips: np.ndarray) -> BaseGeometry:
    return target if len(strips) == 0 else target.difference(shapely.union_all(strips))


def _uncovered_pieces(pieces: list[Polygon], strips: np.ndarray) -> BaseGeometry:
    """:func:`_uncovered` of the union of ``pieces``, which are disjoint: each piece less the
    strips that meet it (a completion round's strips are short, each meeting a piece or two),
    instead of one difference of two unions of hundreds of parts."""
    parts = np.asarray(pieces, dtype=object)
    if len(strips) == 0 or len(parts) == 0:
        return shapely.GeometryCollection(list(parts))
    piece_ix, strip_ix = shapely.STRtree(strips).query(parts, predicate="intersects")
    out = parts.copy()
    hits = np.bincount(piece_ix, minlength=len(parts))
    single = hits[piece_ix] == 1
    # One strip over a piece: all such differences in one vectorised call.
    out[piece_ix[single]] = shapely.difference(parts[piece_ix[single]], strips[strip_ix[single]])
    for k in np.flatnonzero(hits > 1).tolist():
        out[k] = parts[k].difference(shapely.union_all(strips[strip_ix[piece_ix == k]]))
    return shapely.GeometryCollection([p for g in out for p in polygons_of(g)])


def _thick_pieces(rest: BaseGeometry, min_width: float) -> list[Polygon]:
    pieces = polygons_of(rest)
    if not pieces:
        return []
    thick = ~shapely.is_empty(shapely.buffer(np.asarray(pieces, dtype=object), -min_width / 2))
    return [p for p, keep in zip(pieces, thick) if keep]


def complete_coverage(
    target: BaseGeometry,
    flight: BaseGeometry,
    sweeps: list[tuple[XY, XY]],
    spacing: float,
    across: float,
    edge_reach: float,
    rounds: int = 3,
) -> Completion:
    """Extra sweeps until every reachable point of ``target`` lies under a photo (§3.4's claim of
    a coverage ratio of 1.0, made true by construction rather than assumed).

    Band fitting leaves gaps where a band's centre line runs inside an obstacle's D_safe zone
    while the band's outer part is still ground to image (slivers along walls). Each uncovered
    piece gets sweeps along its own long axis: band fitting of the piece when a band line is
    free, else the free line nearest to the piece's middle within half a footprint width.

    A shortest (spot) sweep whose strip images nothing still dark beyond the largest disk the
    strip holds at any heading is marked turnable: the path may fly it in any direction
    (:func:`.path_search.build_path` points it along the approach, which saves a turn).
    """
    extra: list[tuple[XY, XY]] = []
    turnable: list[bool] = []  # per sweep of extra
    seen = {sweep_key(s) for s in sweeps}
    inner: list[BaseGeometry] = []  # the flight space shrunk for spot sweeps, when first needed

    def sweeps_for(piece: Polygon) -> list[tuple[XY, XY]]:
        angle, width = _long_axis(piece)
        found: list[tuple[XY, XY]] = []
        if width >= spacing:
            found = [s for band in fit_band_sweeps(piece, flight, angle, spacing, edge_reach)
                     for s in band]  # fmt: skip
        if not found:
            found = _nearest_free_line(piece, grid[0], angle, across, edge_reach)
        if not found:
            # A corner or a sliver beside a wall: image it with short sweeps from wherever in
            # free space a footprint, along or across the piece, holds all of it.
            if not inner:
                inner.append(flight.buffer(-MIN_SWEEP_M / 2 - 1e-6, quad_segs=2))
            found = _spot_sweeps(piece, inner[0], (angle, angle + math.pi / 2), across,
                                 edge_reach)  # fmt: skip
        return found

    # What is still uncovered only shrinks: each round subtracts just the new sweeps' strips
    # from the previous remainder instead of re-uniting every strip of the plan.
    rest = _uncovered(target, sweep_strips(sweeps, across, edge_reach))
    grid: list[EdgeGrid] = []
    for _ in range(rounds):
        pieces = _thick_pieces(rest, 0.5)
        if not pieces:
            break
        if not grid:
            grid.append(EdgeGrid(flight))
        added = [s for piece in pieces for s in sweeps_for(piece)]
        # Two pieces can call for the same spot, and a piece no sweep can image comes back every
        # round: keep each sweep once.
        unique = []
        for s in added:
            key = sweep_key(s)
            if key not in seen:
                seen.add(key)
                unique.append(s)
        added = unique
        if not added:
            break
        extra.extend(added)
        turnable.extend(_images_any_heading(added, pieces, across, edge_reach).tolist())
        rest = _uncovered_pieces(pieces, sweep_strips(added, across, edge_reach))
    return Completion(extra, tuple(turnable))


class Completion(NamedTuple):
    """What :func:`complete_coverage` adds: ``sweeps``, and for each whether it is ``turnable``
    (a spot sweep that images what it is for from any heading)."""

    sweeps: list[tuple[XY, XY]]
    turnable: tuple[bool, ...]


def _images_any_heading(
    sweeps: list[tuple[XY, XY]], dark: list[Polygon], across: float, edge_reach: float
) -> np.ndarray:
    """For each sweep, True when it is a shortest sweep and the still-dark ground (``dark``
    pieces) its strip images lies within the disk round its middle that the strip contains at
    every heading (vectorised: one tree query and one intersection for all)."""
    ends = np.asarray(sweeps, float).reshape(-1, 2, 2)
    length = np.hypot(*(ends[:, 1] - ends[:, 0]).T)
    free = np.zeros(len(ends), bool)
    spot = np.flatnonzero(length <= MIN_SWEEP_M + 1e-6)
    if len(spot) == 0 or not dark:
        return free
    pieces = np.asarray(dark, dtype=object)
    strips = sweep_strips([sweeps[k] for k in spot], across, edge_reach)
    strip_idx, piece_idx = shapely.STRtree(pieces).query(strips)
    imaged = shapely.intersection(pieces[piece_idx], strips[strip_idx])
    coords, which = shapely.get_coordinates(imaged, return_index=True)
    owner = strip_idx[which]
    centre = ends[spot].mean(axis=1)
    far = np.full(len(spot), -np.inf)
    np.maximum.at(far, owner, np.hypot(*(coords - centre[owner]).T))
    radius = np.minimum(length[spot] / 2 + edge_reach, across / 2)
    free[spot] = (far > -np.inf) & (far <= radius - 1e-6)
    return free


def sweep_key(sweep: tuple[XY, XY]) -> tuple:
    """A sweep regardless of its direction, to the millimetre (to find it again once ordered)."""
    (ax, ay), (bx, by) = sweep
    a, b = (round(ax, 3), round(ay, 3)), (round(bx, 3), round(by, 3))
    return (a, b) if a <= b else (b, a)


def _long_axis(piece: Polygon) -> tuple[float, float]:
    """Direction (radians) of the piece's longest side of its minimum rotated rectangle, and the
    rectangle's width across that direction."""
    rect = piece.minimum_rotated_rectangle
    if rect.geom_type != "Polygon":
        return 0.0, 0.0
    c = np.asarray(rect.exterior.coords)
    e1, e2 = c[1] - c[0], c[2] - c[1]
    long, short = (e1, e2) if np.hypot(*e1) >= np.hypot(*e2) else (e2, e1)
    return float(np.mod(np.arctan2(long[1], long[0]), np.pi)), float(np.hypot(*short))


def _nearest_free_line(
    piece: Polygon, grid: EdgeGrid, angle: float, across: float, edge_reach: float
) -> list[tuple[XY, XY]]:
    """A sweep on the free line closest to the piece's middle (offsets tried 0, ±1, ±2 … m up to
    half a footprint width), spanning the piece's extent along that line, within the piece's
    bounding box grown by a footprint width and the edge reach (``grid``: the flight space's
    edges)."""
    deg = math.degrees(angle)
    x0, y0, x1, y1 = rotated_bounds(piece, -deg)
    mid = (y0 + y1) / 2
    reach = across / 2 - (y1 - y0) / 2
    if reach < 0:
        return []
    steps = np.arange(0.0, reach + 1e-9, 1.0)
    ys = np.concatenate([[mid], (mid + steps[1:, None] * np.array([1, -1])).ravel()])
    lo, hi = x0 + edge_reach, x1 - edge_reach
    if hi - lo < MIN_SWEEP_M:
        lo, hi = (x0 + x1) / 2 - MIN_SWEEP_M / 2, (x0 + x1) / 2 + MIN_SWEEP_M / 2
    cos_a, sin_a = math.cos(angle), math.sin(angle)

    def unrotate(x: float, y: float) -> XY:
        return (x * cos_a - y * sin_a, x * sin_a + y * cos_a)

    px0, py0, px1, py1 = piece.bounds
    pad = across + edge_reach + 1.0
    window = (px0 - pad, py0 - pad, px1 + pad, py1 + pad)
    scan = grid.scanner(window, angle)
    for y in ys:
        found = scan(float(y), lo, hi)
        if found is None:  # an edge along the line: clip the region, the exact way
            local = shapely.make_valid(shapely.clip_by_rect(grid.region, *window))
            found = scan_intervals(rotated_edges(ring_segments(local), angle), float(y), lo, hi)
        parts = [(a, b) for a, b in found if b - a >= MIN_SWEEP_M - 1e-9]
        if parts:
            a, b = max(parts, key=lambda ab: ab[1] - ab[0])
            return [(unrotate(a, float(y)), unrotate(b, float(y)))]
    return []


def _spot_sweeps(
    piece: Polygon,
    flight_inner: BaseGeometry,
    angles: tuple[float, ...],
    across: float,
    edge_reach: float,
    depth: int = 5,
) -> list[tuple[XY, XY]]:
    """Shortest sweeps (MIN_SWEEP_M) whose strip contains ``piece``, centred where the strip fits
    in free space; a piece no single strip can hold is halved (up to ``depth`` times) and each
    half tried again.

    A strip centred at c (half sizes MIN_SWEEP_M/2 + edge_reach along, across/2 across, rotated by
    the angle) holds the piece iff c lies in the intersection of such strips centred at the
    piece's vertices: in the rotated frame, a box. Its part inside ``flight_inner`` (the flight
    space shrunk by half a sweep, so the whole sweep is free) is where to fly.
    """
    half_x = MIN_SWEEP_M / 2 + edge_reach
    half_y = across / 2
    for angle in angles:
        deg = math.degrees(angle)
        x0, y0, x1, y1 = rotated_bounds(piece, -deg)
        centres = box(x1 - half_x, y1 - half_y, x0 + half_x, y0 + half_y)
        if x1 - x0 >= 2 * half_x or y1 - y0 >= 2 * half_y:
            continue
        centres = affinity.rotate(centres, deg, origin=(0, 0))
        rect = centres.bounds
        if rect[0] >= rect[2] or rect[1] >= rect[3]:
            # A piece exactly one strip wide leaves a box of centres of no width: GEOS refuses
            # to clip by it, so clip by a nanometre more.
            rect = (rect[0] - 1e-9, rect[1] - 1e-9, rect[2] + 1e-9, rect[3] + 1e-9)
        spots = centres.intersection(shapely.clip_by_rect(flight_inner, *rect))
        if spots.is_empty:
            continue
        c = nearest_points(spots, piece.centroid)[0]
        u = (math.cos(angle) * MIN_SWEEP_M / 2, math.sin(angle) * MIN_SWEEP_M / 2)
        return [((c.x - u[0], c.y - u[1]), (c.x + u[0], c.y + u[1]))]
    if depth == 0:
        return []
    minx, miny, maxx, maxy = piece.bounds
    if maxx - minx >= maxy - miny:
        mid = (minx + maxx) / 2
        halves = (box(minx - 1, miny - 1, mid, maxy + 1), box(mid, miny - 1, maxx + 1, maxy + 1))
    else:
        mid = (miny + maxy) / 2
        halves = (box(minx - 1, miny - 1, maxx + 1, mid), box(minx - 1, mid, maxx + 1, maxy + 1))
    found: list[tuple[XY, XY]] = []
    for half in halves:
        for part in polygons_of(piece.intersection(half)):
            if part.area > 1e-3:
                found += _spot_sweeps(part, flight_inner, angles, across, edge_reach, depth - 1)
    return found
