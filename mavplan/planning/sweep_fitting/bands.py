"""Footprint sweep fitting (paper §3.4, Eq. 1–2): sweeps of the footprint width in the free space.

The free space is cut into *bands* one sweep spacing wide, perpendicular to the coverage
direction. Each connected piece of a band gets a sweep on the band's centre line (or on the piece's
own mid-line when the centre line misses it), long enough that its photos image the whole piece:
the band, not the centre line, decides a sweep's extent, so slanted and notched edges between two
lines are imaged too. Lines are split where they leave the area (not joined across a concavity as
QGC's survey does), collinear pieces close together are merged into one longer sweep, and every
sweep is clipped to the flight space, so no sweep enters an obstacle's D_safe zone.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable

import numpy as np
import shapely
import shapely.errors
from shapely import affinity
from shapely.geometry import LineString, Polygon
from shapely.geometry.base import BaseGeometry

from ..problem import polygons_of

XY = tuple[float, float]
Interval = tuple[float, float]


# Shortest sweep: even a sliver gets a real segment (a direction for its photo footprints).
MIN_SWEEP_M = 1.0


def fit_band_sweeps(
    target: BaseGeometry,
    flight: BaseGeometry,
    angle: float,
    spacing: float,
    edge_reach: float,
    merge_gap: float | None = None,
    grid: BaseGeometry | None = None,
) -> list[list[tuple[XY, XY]]]:
    """Sweeps per band, band by band across ``target``, each sweep west-to-east in the rotated
    frame (rotated by −angle about the origin, so sweeps are horizontal lines there).

    The bands are one spacing apart, centred on ``target``'s span across the direction, or, with
    ``grid`` (the AOI), those of the grid centred on ``grid``'s span (:func:`band_lines`) that
    meet ``target``: regions fitted with the same grid and direction then continue each other's
    spacing, so at 0 % overlap their sweeps leave no sliver between them. A region's edge band
    may then hold only a thin part of it; its sweep lies on the band's centre line where that
    crosses the part, else on the part's own mid-line, inside the region and the band either way.

    A sweep images ``edge_reach`` metres beyond each of its ends (photos are taken on both end
    lines: DO_SET_CAM_TRIGG_DIST param3 = 1 at start and stop), so it runs from x0 + edge_reach to
    x1 − edge_reach of the band piece it covers; it is split where its line leaves ``flight`` (an
    obstacle's D_safe zone), each part still imaging ``edge_reach`` past the obstacle's zone edge.
    Collinear sweeps less than ``merge_gap`` apart (default: one spacing) are joined when the line
    between them is free: one longer sweep instead of two sweeps and a turn.
    """
    merge_gap = spacing if merge_gap is None else merge_gap
    deg = math.degrees(angle)
    target_r = affinity.rotate(target, -deg, origin=(0, 0))
    flight_r = affinity.rotate(flight, -deg, origin=(0, 0))
    shapely.prepare(flight_r)
    minx, miny, maxx, maxy = target_r.bounds
    centres = band_lines(miny, maxy, spacing, None if grid is None else
                         rotated_bounds(grid, -deg)[1::2])  # fmt: skip
    cos_a, sin_a = math.cos(angle), math.sin(angle)
    x_lo, x_hi = minx - spacing - 1, maxx + spacing + 1

    def unrotate(x: float, y: float) -> XY:
        return (x * cos_a - y * sin_a, x * sin_a + y * cos_a)

    strips = shapely.box(minx - 1, centres - spacing / 2, maxx + 1, centres + spacing / 2)
    # clip_by_rect is a linear pass per band, far cheaper than a general intersection of a
    # city-sized polygon with each strip; its output may be invalid (it says so), hence make_valid.
    pieces_per_band = [_clip(target_r, strip) for strip in strips]
    bands: list[list[tuple[XY, XY]]] = []
    free_lines = LineCutter(flight_r, x_lo, x_hi)
    band_pieces = [polygons_of(g) for g in pieces_per_band]
    all_pieces = [p for ps in band_pieces for p in ps]
    piece_centres = np.repeat(centres, [len(ps) for ps in band_pieces])
    lines = iter(_piece_lines(all_pieces, piece_centres, x_lo, x_hi))
    for pieces in band_pieces:
        sweeps: list[tuple[float, float, float]] = []
        for _ in pieces:
            for y, (x0, x1) in next(lines):
                lo, hi = x0 + edge_reach, x1 - edge_reach
                if hi - lo < MIN_SWEEP_M:
                    mid = (x0 + x1) / 2
                    lo, hi = mid - MIN_SWEEP_M / 2, mid + MIN_SWEEP_M / 2
                for f0, f1 in free_lines.meeting(y, lo, hi):
                    a, b = max(lo, f0), min(hi, f1)
                    if b - a >= MIN_SWEEP_M - 1e-9:
                        sweeps.append((y, a, b))
                    elif b >= a and f1 - f0 >= MIN_SWEEP_M:
                        # Overlap shorter than a sweep: the nearest free metre still images it.
                        c = min(max((a + b) / 2, f0 + MIN_SWEEP_M / 2), f1 - MIN_SWEEP_M / 2)
                        sweeps.append((y, c - MIN_SWEEP_M / 2, c + MIN_SWEEP_M / 2))
        merged = _merge(sweeps, flight_r, merge_gap)
        bands.append([(unrotate(a, y), unrotate(b, y)) for y, a, b in merged])
    return bands


def band_lines(
    lo: float, hi: float, spacing: float, grid: tuple[float, float] | None = None
) -> np.ndarray:
    """Centre lines (heights in the rotated frame) of the bands that cover [lo, hi].

    Without ``grid``: ⌈(hi − lo) / spacing⌉ bands centred on [lo, hi]. With ``grid`` (lo, hi of a
    larger span, the AOI's): the bands of the grid centred that way on ``grid``, from the first
    whose band reaches above ``lo`` to the last that starts below ``hi`` — the same lines for
    every region inside the grid's span.

    Parameters
    ----------
    lo, hi : the span to cover.
    spacing : band height.
    grid : the span the band grid is centred on, or None for [lo, hi] itself.

    Returns
    -------
    The centre heights, ascending (at least one).

    Examples
    --------
    >>> band_lines(0.0, 50.0, 20.0).tolist()
    [5.0, 25.0, 45.0]
    >>> band_lines(30.0, 50.0, 20.0, grid=(0.0, 50.0)).tolist()
    [25.0, 45.0]
    """
    g0, g1 = (lo, hi) if grid is None else grid
    n_grid = max(1, math.ceil((g1 - g0) / spacing - 1e-9))
    origin = g0 + ((g1 - g0) - (n_grid - 1) * spacing) / 2
    if grid is None:
        return origin + spacing * np.arange(n_grid)
    # Band k spans origin + (k ± 1/2) · spacing; tolerances keep a band that only touches the
    # span (an exact tiling) out.
    first = math.floor((lo - origin) / spacing - 0.5 + 1e-9) + 1
    last = math.ceil((hi - origin) / spacing + 0.5 - 1e-9) - 1
    return origin + spacing * np.arange(first, max(first, last) + 1)


class LineCutter:
    """Inside x-intervals of horizontal lines through a region with many holes, fast.

    A scanline over the region's ring edges: a line at height y crosses the edges whose y-range
    holds it (half-open, so a vertex on the line counts once), and by the even-odd rule the sorted
    crossings pair up into the inside intervals. The edges are binned by height, so a line only
    looks at the edges of its bin, where a GEOS line-polygon intersection walks every hole's
    edges and builds geometries.
    """

    def __init__(self, region: BaseGeometry, x_lo: float, x_hi: float) -> None:
        self.edges = ring_edges(region)
        self.x_lo, self.x_hi = x_lo, x_hi
        self.cache: dict[float, list[Interval]] = {}
        self.ends: dict[float, list[float]] = {}  # the intervals' right ends, for bisection
        e = self.edges
        n_bins = max(1, min(1024, len(e) // 8))
        self.y0 = float(e[:, 1].min()) if len(e) else 0.0
        span = float(e[:, 3].max()) - self.y0 if len(e) else 1.0
        self.bin_h = max(span / n_bins, 1e-9)
        self.n_bins = n_bins
        if len(e) == 0:
            self.indptr, self.members = np.zeros(2, np.intp), np.zeros(0, np.intp)
            return
        first = self._bin(e[:, 1])
        last = self._bin(e[:, 3])
        counts = last - first + 1
        owner = np.repeat(np.arange(len(e)), counts)
        start = np.repeat(np.cumsum(counts) - counts, counts)
        bins = np.repeat(first, counts) + (np.arange(len(owner)) - start)
        order = np.argsort(bins, kind="stable")
        self.members = owner[order]
        self.indptr = np.concatenate([[0], np.cumsum(np.bincount(bins, minlength=n_bins))])

    def _bin(self, y: np.ndarray) -> np.ndarray:
        return np.clip(((y - self.y0) / self.bin_h).astype(np.intp), 0, self.n_bins - 1)

    def intervals(self, y: float) -> list[Interval]:
        if y not in self.cache:
            k = int(self._bin(np.asarray(y)))
            near = self.edges[self.members[self.indptr[k] : self.indptr[k + 1]]]
            found = scan_intervals(near, y, self.x_lo, self.x_hi)
            self.cache[y] = found
            self.ends[y] = [x1 for _, x1 in found]
        return self.cache[y]

    def meeting(self, y: float, lo: float, hi: float) -> list[Interval]:
        """The :meth:`intervals` at height y that reach [lo, hi] (x1 >= lo and x0 <= hi), in
        order: a band line of a dense city is cut into dozens of intervals, and each of its
        pieces' sweeps meets one or two (the intervals are sorted and disjoint, so those with
        x1 >= lo start at a bisection)."""
        found = self.intervals(y)
        out = []
        for k in range(bisect.bisect_left(self.ends[y], lo), len(found)):
            if found[k][0] > hi:
                break
            out.append(found[k])
        return out


class EdgeGrid:
    """The ring edges of a region (a city's flight space) on a square grid, for scanlines through
    small windows of it (:meth:`scanner`).

    Completion scans a line or two through a small window around each of hundreds of uncovered
    pieces. Clipping the region to each window (clip_by_rect, make_valid, the clip's rings) walks
    every hole of the city each time, most of a piece's work on a dense map.
    Here a window's edges are a few slices of arrays sorted by cell, and whether the line is
    inside the region is one point-in-polygon test (the region prepared).
    """

    def __init__(self, region: BaseGeometry, cell: float = 64.0) -> None:
        self.region = region
        shapely.prepare(region)
        s = ring_segments(region)
        lo, hi = np.minimum(s[:, :2], s[:, 2:]), np.maximum(s[:, :2], s[:, 2:])
        self.cell = cell
        self.origin = lo.min(axis=0).tolist() if len(s) else [0.0, 0.0]
        # An edge no longer than a cell is filed under the cell of its low corner only (no
        # duplicates to remove); the few longer ones (the area's sides) are tested every time.
        short = ((hi - lo) <= cell).all(axis=1)
        self.long = s[~short], lo[~short], hi[~short]
        c = np.floor((lo[short] - np.asarray(self.origin)) / cell).astype(np.intp)
        self.nx = int(c[:, 0].max()) + 1 if len(c) else 1
        self.ny = int(c[:, 1].max()) + 1 if len(c) else 1
        key = c[:, 1] * self.nx + c[:, 0]
        order = np.argsort(key, kind="stable")
        self.short = s[short][order], lo[short][order], hi[short][order]
        counts = np.bincount(key, minlength=self.nx * self.ny)
        self.indptr = np.concatenate([[0], np.cumsum(counts)]).tolist()

    def near(self, window: tuple[float, float, float, float]) -> np.ndarray:
        """The edges (x0, y0, x1, y1) whose bounding box meets ``window`` (minx, miny, maxx,
        maxy)."""
        x0, y0, x1, y1 = window
        ox, oy = self.origin
        # A short edge meeting the window has its low corner at most one cell below or left of it.
        i0 = max(math.floor((x0 - ox) / self.cell) - 1, 0)
        j0 = max(math.floor((y0 - oy) / self.cell) - 1, 0)
        i1 = min(math.floor((x1 - ox) / self.cell), self.nx - 1)
        j1 = min(math.floor((y1 - oy) / self.cell), self.ny - 1)
        groups = [self.long]
        if i0 <= i1 and j0 <= j1:
            at, nx = self.indptr, self.nx
            spans = [(at[j * nx + i0], at[j * nx + i1 + 1]) for j in range(j0, j1 + 1)]
            groups.append(tuple(np.concatenate([a[p:q] for p, q in spans]) for a in self.short))
        found = []
        for seg, lo, hi in groups:
            meets = (lo[:, 0] <= x1) & (hi[:, 0] >= x0) & (lo[:, 1] <= y1) & (hi[:, 1] >= y0)
            found.append(seg[meets])
        return np.concatenate(found[::-1])

    def scanner(
        self, window: tuple[float, float, float, float], angle: float
    ) -> Callable[[float, float, float], list[Interval] | None]:
        """``scan(y, lo, hi)``: :func:`scan_intervals` of the region clipped to ``window``
        (minx, miny, maxx, maxy) in the frame rotated by −angle, i.e. the x-intervals within
        [lo, hi] where the line at height y is inside both; None when an edge runs along the
        line (inside or not is then a matter of rounding: the caller clips instead)."""
        c, s = math.cos(angle), math.sin(angle)
        rotated = rotated_segments(self.near(window), angle)
        ry0, ry1 = rotated[:, 1], rotated[:, 3]
        edges = scan_edges(rotated)  # the crossings as scan_intervals computes them

        def scan(y: float, lo: float, hi: float) -> list[Interval] | None:
            t0, t1 = lo, hi
            # The window's part of the line, per axis: (x, y) → (x c − y s, x s + y c).
            for k, w0, w1, off in (
                (c, window[0], window[2], -y * s),
                (s, window[1], window[3], y * c),
            ):
                if abs(k) < 1e-12:
                    if not w0 <= off <= w1:
                        return []
                    continue
                a, b = (w0 - off) / k, (w1 - off) / k
                t0, t1 = max(t0, min(a, b)), min(t1, max(a, b))
            if t1 - t0 <= 1e-9:
                return []
            if ((np.abs(ry0 - y) < 1e-7) & (np.abs(ry1 - y) < 1e-7)).any():
                return None
            e = edges[(edges[:, 1] <= y) & (y < edges[:, 3])]
            xs = e[:, 0] + (y - e[:, 1]) * (e[:, 2] - e[:, 0]) / (e[:, 3] - e[:, 1])
            bounds = [t0, *np.sort(xs[(xs > t0) & (xs < t1)]).tolist(), t1]
            # Inside or not alternates from gap to gap: ask in the middle of the widest, the
            # point farthest from the crossings.
            widest = max(range(len(bounds) - 1), key=lambda k: bounds[k + 1] - bounds[k])
            m = (bounds[widest] + bounds[widest + 1]) / 2
            inside = bool(shapely.contains_xy(self.region, m * c - y * s, m * s + y * c))
            first = (widest + (0 if inside else 1)) % 2
            return [
                (bounds[k], bounds[k + 1])
                for k in range(first, len(bounds) - 1, 2)
                if bounds[k + 1] - bounds[k] > 1e-9
            ]

        return scan


def rotated_bounds(geom: BaseGeometry, deg: float) -> tuple[float, float, float, float]:
    """``affinity.rotate(geom, deg, origin=(0, 0)).bounds`` without building the rotated
    geometry: the same products and sums on the coordinates (shapely's 2D affine transform,
    its near-zero sine and cosine set to 0), so the same bounds to the bit, in a tenth of the
    time (completion asks for them for every uncovered piece)."""
    angle = deg * math.pi / 180.0
    cosp, sinp = math.cos(angle), math.sin(angle)
    if abs(cosp) < 2.5e-16:
        cosp = 0.0
    if abs(sinp) < 2.5e-16:
        sinp = 0.0
    x, y = shapely.get_coordinates(geom).T
    xp = cosp * x + -sinp * y + 0.0
    yp = sinp * x + cosp * y + 0.0
    return float(xp.min()), float(yp.min()), float(xp.max()), float(yp.max())


def ring_segments(geom: BaseGeometry) -> np.ndarray:
    """All edges of all rings of ``geom`` as rows (x0, y0, x1, y1), ring by ring (each polygon's
    exterior, then its interiors), in one vectorised pass (a city's flight space has hundreds
    of rings)."""
    return ring_segments_of(polygons_of(geom))[0]


def ring_segments_of(polygons: list[Polygon]) -> tuple[np.ndarray, np.ndarray]:
    """:func:`ring_segments` of many polygons at once, and for each edge its polygon's index."""
    if not polygons:
        return np.empty((0, 4)), np.empty(0, np.intp)
    rings, owner = shapely.get_rings(np.asarray(polygons, dtype=object), return_index=True)
    coords, ring = shapely.get_coordinates(rings, return_index=True)
    same = ring[1:] == ring[:-1]
    return np.column_stack([coords[:-1], coords[1:]])[same], owner[ring[:-1][same]]


def scan_edges(segments: np.ndarray) -> np.ndarray:
    """The segments a horizontal scanline can cross: non-horizontal, oriented so y0 < y1."""
    e = segments[segments[:, 1] != segments[:, 3]]
    flip = e[:, 1] > e[:, 3]
    e[flip] = e[flip][:, [2, 3, 0, 1]]
    return e


def ring_edges(geom: BaseGeometry) -> np.ndarray:
    """``scan_edges`` of all rings of ``geom``."""
    return scan_edges(ring_segments(geom))


def rotated_segments(segments: np.ndarray, angle: float) -> np.ndarray:
    """``segments`` (x0, y0, x1, y1) rotated by −angle about the origin."""
    c, s = math.cos(angle), math.sin(angle)
    x0 = segments[:, 0] * c + segments[:, 1] * s
    y0 = -segments[:, 0] * s + segments[:, 1] * c
    x1 = segments[:, 2] * c + segments[:, 3] * s
    y1 = -segments[:, 2] * s + segments[:, 3] * c
    return np.column_stack([x0, y0, x1, y1])


def rotated_edges(segments: np.ndarray, angle: float) -> np.ndarray:
    """``scan_edges`` of the geometry rotated by −angle about the origin, from its
    ``ring_segments`` (all of them: an edge horizontal before the rotation is not after it)."""
    return scan_edges(rotated_segments(segments, angle))


def scan_intervals(edges: np.ndarray, y: float, x_lo: float, x_hi: float) -> list[Interval]:
    """Sorted x-intervals, within [x_lo, x_hi], where the line at height ``y`` is inside the
    region whose ``ring_edges`` these are."""
    hit = (edges[:, 1] <= y) & (y < edges[:, 3])
    if not hit.any():
        return []
    e = edges[hit]
    xs = np.sort(e[:, 0] + (y - e[:, 1]) * (e[:, 2] - e[:, 0]) / (e[:, 3] - e[:, 1]))
    lo = np.clip(xs[0::2], x_lo, x_hi)
    hi = np.clip(xs[1::2], x_lo, x_hi)
    keep = hi - lo > 1e-9
    return list(zip(lo[keep].tolist(), hi[keep].tolist()))


def scan_interval_lengths(
    edges: np.ndarray, ys: np.ndarray, x_lo: float, x_hi: float
) -> np.ndarray:
    """The lengths of :func:`scan_intervals` at every height of ``ys`` (ascending), line by
    line and left to right, in one vectorised pass: each edge is paired with the lines its
    half-open y-range holds (two binary searches), so the crossings are those of the per-line
    test, computed by the same formula."""
    first = np.searchsorted(ys, edges[:, 1], "left")  # first line with y >= the edge's y0
    stop = np.searchsorted(ys, edges[:, 3], "left")  # first line with y >= its y1
    counts = np.maximum(stop - first, 0)
    owner = np.repeat(np.arange(len(edges)), counts)
    offset = np.arange(len(owner)) - np.repeat(np.cumsum(counts) - counts, counts)
    line = np.repeat(first, counts) + offset
    e = edges[owner]
    y = ys[line]
    xs = e[:, 0] + (y - e[:, 1]) * (e[:, 2] - e[:, 0]) / (e[:, 3] - e[:, 1])
    _, lo, hi = _paired_crossings(xs, line, x_lo, x_hi)
    return hi - lo


def _paired_crossings(
    xs: np.ndarray, owner: np.ndarray, x_lo: float, x_hi: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The inside intervals from scanline crossings ``xs`` of many lines at once (``owner``:
    each crossing's line): sorted along each line they pair up 0-1, 2-3, … (even-odd rule),
    clipped to [x_lo, x_hi], empty ones dropped. Returns (owner, lo, hi), by owner then x."""
    order = np.lexsort((xs, owner))
    xs, owner = xs[order], owner[order]
    rank = np.arange(len(owner)) - np.searchsorted(owner, owner)  # rank along its line
    k = np.flatnonzero(rank % 2 == 0)
    k = k[k + 1 < len(owner)]
    k = k[owner[k + 1] == owner[k]]
    lo = np.clip(xs[k], x_lo, x_hi)
    hi = np.clip(xs[k + 1], x_lo, x_hi)
    keep = hi - lo > 1e-9
    return owner[k][keep], lo[keep], hi[keep]


def _clip(geom: BaseGeometry, strip: Polygon) -> BaseGeometry:
    try:
        return shapely.make_valid(shapely.clip_by_rect(geom, *strip.bounds))
    except shapely.errors.GEOSException:  # degenerate slivers: the exact operation copes
        return geom.intersection(strip)


def _merge(sweeps: list[tuple[float, float, float]], flight_r: BaseGeometry, gap: float):
    """Join overlapping or nearly touching collinear sweeps when the line between them is free."""
    merged: list[tuple[float, float, float]] = []
    for y, a, b in sorted(sweeps):
        if merged:
            py, pa, pb = merged[-1]
            if py == y and a <= pb + gap:
                if a <= pb or flight_r.covers(LineString([(pb, y), (a, y)])):
                    merged[-1] = (y, pa, max(pb, b))
                    continue
        merged.append((y, a, b))
    return sorted(merged, key=lambda s: s[1])


def _scan_edges_of(polygons: list[Polygon]) -> list[np.ndarray]:
    """:func:`ring_edges` of each polygon, for many small polygons in one vectorised pass."""
    if not polygons:
        return []
    segments, seg_owner = ring_segments_of(polygons)
    keep = segments[:, 1] != segments[:, 3]
    edges = scan_edges(segments)
    splits = np.searchsorted(seg_owner[keep], np.arange(1, len(polygons)))
    return np.split(edges, splits)


def _piece_lines(
    pieces: list[Polygon], centres: np.ndarray, x_lo: float, x_hi: float
) -> list[list[tuple[float, Interval]]]:
    """:func:`_sweeps_in_piece` of every piece (band centre line ``centres[k]`` for piece k), with
    the scanlines of all pieces computed in one vectorised pass (a band fit of a dense 2 km map
    has ~2000 pieces: one small numpy call chain each cost more than the rest of the fit)."""
    if not pieces:
        return []
    bounds = shapely.bounds(np.asarray(pieces, dtype=object))
    edge_list = _scan_edges_of(pieces)
    inside = (bounds[:, 1] <= centres) & (centres <= bounds[:, 3])
    mid = (bounds[:, 1] + bounds[:, 3]) / 2
    ys = np.where(inside, centres, mid)
    crossings = _scan_intervals_many(edge_list, ys, x_lo, x_hi)
    again = [k for k in range(len(pieces)) if not crossings[k] and inside[k]]
    if again:  # the centre line misses the piece: its own mid-line
        redo = _scan_intervals_many([edge_list[k] for k in again], mid[again], x_lo, x_hi)
        for k, found in zip(again, redo):
            ys[k] = mid[k]
            crossings[k] = found
    out = []
    for k, found in enumerate(crossings):
        pminx, _, pmaxx, _ = bounds[k].tolist()
        if not found:
            ys[k] = mid[k]
            found = [(pminx, pmaxx)]
        out.append(_piece_sweeps(float(ys[k]), found, pminx, pmaxx, x_lo, x_hi))
    return out


def _scan_intervals_many(
    edge_list: list[np.ndarray], ys: np.ndarray, x_lo: float, x_hi: float
) -> list[list[Interval]]:
    """:func:`scan_intervals` of each edge set ``edge_list[k]`` at height ``ys[k]``, at once."""
    counts = np.fromiter((len(e) for e in edge_list), np.intp, len(edge_list))
    result: list[list[Interval]] = [[] for _ in edge_list]
    if counts.sum() == 0:
        return result
    edges = np.concatenate(edge_list)
    owner = np.repeat(np.arange(len(edge_list)), counts)
    y = np.asarray(ys, float)[owner]
    hit = (edges[:, 1] <= y) & (y < edges[:, 3])
    e, owner, y = edges[hit], owner[hit], y[hit]
    xs = e[:, 0] + (y - e[:, 1]) * (e[:, 2] - e[:, 0]) / (e[:, 3] - e[:, 1])
    owners, lo, hi = _paired_crossings(xs, owner, x_lo, x_hi)
    for o, a, b in zip(owners.tolist(), lo.tolist(), hi.tolist()):
        result[o].append((a, b))
    return result


def _piece_sweeps(
    y: float, crossings: list[Interval], pminx: float, pmaxx: float, x_lo: float, x_hi: float
) -> list[tuple[float, Interval]]:
    """The lines of one piece from its crossings at height y (see :func:`_sweeps_in_piece`). The
    part of the piece between two cuts spans x from max(c0, pminx) to min(c1, pmaxx): a connected
    piece's x-projection is the interval [pminx, pmaxx]."""
    cuts = [x_lo] + [(a[1] + b[0]) / 2 for a, b in zip(crossings, crossings[1:])] + [x_hi]
    return [(y, (min(s0, max(c0, pminx)), max(s1, min(c1, pmaxx))))
            for (c0, c1), (s0, s1) in zip(zip(cuts, cuts[1:]), crossings)]  # fmt: skip


def _sweeps_in_piece(piece: Polygon, edges: np.ndarray, yc: float, x_lo: float, x_hi: float):
    """(y, (x0, x1)) of the lines that image one connected piece of a band.

    The sweep sits on the band's centre line where that line crosses the piece, otherwise on the
    piece's own mid-line (a sliver of area that the centre line misses). Where the line crosses
    the piece several times (a notch or hole inside the band), each crossing gets a sweep that is
    responsible for the part of the piece nearest to it.

    One piece at a time, the rule as stated; the band fit runs :func:`_piece_lines`, which
    scans all pieces at once (and is tested against this).
    """
    pminx, pminy, pmaxx, pmaxy = piece.bounds
    y = yc if pminy <= yc <= pmaxy else (pminy + pmaxy) / 2
    crossings = scan_intervals(edges, y, x_lo, x_hi)
    if not crossings:
        y = (pminy + pmaxy) / 2
        crossings = scan_intervals(edges, y, x_lo, x_hi) or [(pminx, pmaxx)]
    return _piece_sweeps(y, crossings, pminx, pmaxx, x_lo, x_hi)
