"""Footprint sweep fitting (paper §3.4, Eq. 1–2): sweeps of the footprint width in the free space.

The free space is cut into *bands* one sweep spacing wide, perpendicular to the coverage
direction. Each connected piece of a band gets a sweep on the band's centre line (or on the piece's
own mid-line when the centre line misses it), long enough that its photos image the whole piece:
the band, not the centre line, decides a sweep's extent, so slanted and notched edges between two
lines are imaged too. Lines are split where they leave the area (not joined across a concavity as
QGC's survey does), pieces of one line whose photo grids would overlap are merged into one longer
sweep, and every sweep is clipped to the flight space, so no sweep enters an obstacle's D_safe zone.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import LineString, Polygon, box
from shapely.geometry.base import BaseGeometry

from .problem import polygons_of

XY = tuple[float, float]
Interval = tuple[float, float]


def fit_band_sweeps(
    target: BaseGeometry,
    free: BaseGeometry,
    angle: float,
    spacing: float,
    trigger: float,
    half_along: float,
    end_margin: float,
) -> list[list[tuple[XY, XY]]]:
    """Sweeps per band, band by band across the area, each sweep west-to-east in the rotated frame.

    Works in a frame rotated by −angle about the origin, so sweeps are horizontal lines there.
    """
    deg = math.degrees(angle)
    target_r = affinity.rotate(target, -deg, origin=(0, 0))
    free_r = affinity.rotate(free, -deg, origin=(0, 0))
    shapely.prepare(free_r)
    minx, miny, maxx, maxy = target_r.bounds
    span = maxy - miny
    n_bands = max(1, math.ceil(span / spacing - 1e-9))
    first = miny + (span - (n_bands - 1) * spacing) / 2
    cos_a, sin_a = math.cos(angle), math.sin(angle)

    def unrotate(x: float, y: float) -> XY:
        return (x * cos_a - y * sin_a, x * sin_a + y * cos_a)

    def grid(x0: float, x1: float) -> Interval:
        return _photo_grid(x0, x1, trigger, half_along, end_margin)

    bands: list[list[tuple[XY, XY]]] = []
    for k in range(n_bands):
        yc = first + k * spacing
        strip = box(minx - 1, yc - spacing / 2, maxx + 1, yc + spacing / 2)
        extents = [
            extent
            for piece in polygons_of(target_r.intersection(strip))
            for extent in _sweeps_in_piece(piece, yc, minx - 1, maxx + 1)
        ]
        band_sweeps: list[tuple[float, float, float]] = []
        for y, (x0, x1), anchor in _merge(extents, grid, free_r):
            lo, hi = grid(x0, x1)
            allowed = _free_interval(free_r, y, anchor, minx, maxx, spacing + trigger)
            if allowed is None:
                continue
            lo, hi = max(lo, allowed[0]), min(hi, allowed[1])
            if hi - lo > 1e-6:
                band_sweeps.append((y, lo, hi))
        band_sweeps.sort(key=lambda s: s[1])
        bands.append([(unrotate(lo, y), unrotate(hi, y)) for y, lo, hi in band_sweeps])
    return bands


def _merge(extents, grid, free_r: BaseGeometry):
    """Join extents on the same line whose photo grids would overlap (two crossings of one piece,
    or two pieces close together) into one sweep, when the line between them is free: one longer
    sweep instead of two short ones with a turn between. Sorted, so one pass suffices (a merged
    grid only grows)."""
    merged: list = []
    for y, (x0, x1), anchor in sorted(extents, key=lambda e: (e[0], e[1][0])):
        if merged:
            py, (px0, px1), panchor = merged[-1]
            if py == y and grid(px0, px1)[1] >= grid(x0, x1)[0] - 1e-6:
                joined = (px0, max(px1, x1))
                if free_r.covers(LineString([(grid(*joined)[0], y), (grid(*joined)[1], y)])):
                    merged[-1] = (y, joined, panchor)
                    continue
        merged.append((y, (x0, x1), anchor))
    return merged


def _sweeps_in_piece(piece: Polygon, yc: float, x_lo: float, x_hi: float):
    """(y, (x0, x1), anchor) of the sweeps that image one connected piece of a band; ``anchor``
    is an x on the sweep known to be inside the piece.

    The sweep sits on the band's centre line where that line crosses the piece, otherwise on the
    piece's own mid-line (a sliver of area that the centre line misses). Where the line crosses
    the piece several times (a notch or hole inside the band), each crossing gets a sweep that is
    responsible for the part of the piece nearest to it.
    """
    pminx, pminy, pmaxx, pmaxy = piece.bounds
    y = yc if pminy <= yc <= pmaxy else (pminy + pmaxy) / 2
    crossings = _line_intervals(piece, y, x_lo, x_hi)
    if not crossings:
        y = (pminy + pmaxy) / 2
        crossings = _line_intervals(piece, y, x_lo, x_hi) or [(pminx, pmaxx)]
    cuts = [x_lo] + [(a[1] + b[0]) / 2 for a, b in zip(crossings, crossings[1:])] + [x_hi]
    for (c0, c1), (s0, s1) in zip(zip(cuts, cuts[1:]), crossings):
        part = piece.intersection(box(c0, pminy - 1, c1, pmaxy + 1))
        anchor = (s0 + s1) / 2
        if part.is_empty:
            yield y, (s0, s1), anchor
            continue
        bx0, _, bx1, _ = part.bounds
        yield y, (min(s0, bx0), max(s1, bx1)), anchor


def _line_intervals(geom: BaseGeometry, y: float, x_lo: float, x_hi: float) -> list[Interval]:
    """Sorted x-intervals where the horizontal line at ``y`` lies in ``geom``."""
    hit = geom.intersection(LineString([(x_lo, y), (x_hi, y)]))
    parts = getattr(hit, "geoms", [hit])
    out = []
    for g in parts:
        if g.geom_type == "LineString" and not g.is_empty and g.length > 1e-9:
            xs = np.asarray(g.coords)[:, 0]
            out.append((float(xs.min()), float(xs.max())))
    return sorted(out)


def _photo_grid(x0: float, x1: float, trigger: float, half_along: float, margin: float) -> Interval:
    """Sweep extent [a, b] whose photos cover [x0, x1] whichever end it is flown from.

    Flown from a, photos are taken at a + k·trigger (DO_SET_CAM_TRIGG_DIST param3 = 1 takes the
    first one on a) and each images ±half_along. K = ⌈(L − half_along) / trigger⌉ photos after the
    first reach the far edge; the sweep is then extended symmetrically, if needed, so that the
    K-th photo is at least ``margin`` before the end waypoint (a multirotor counts a waypoint as
    reached within its acceptance radius, and the trigger-stop item runs then). By symmetry the
    same holds flown from b. Needs half_along ≥ margin, true for any real footprint.
    """
    length = x1 - x0
    k = max(0, math.ceil((length - half_along) / trigger - 1e-9))
    extend = max(0.0, k * trigger + margin - length) / 2
    return (x0 - extend, x1 + extend)


def _free_interval(
    free_r: BaseGeometry, y: float, x_mid: float, minx: float, maxx: float, pad: float
) -> Interval | None:
    """The stretch of the line at ``y`` through free space that contains ``x_mid``."""
    intervals = _line_intervals(free_r, y, minx - pad - 1, maxx + pad + 1)
    for lo, hi in intervals:
        if lo - 1e-6 <= x_mid <= hi + 1e-6:
            return (lo, hi)
    return None
