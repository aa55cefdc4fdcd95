"""Nearest neighbours of the sweep-ordering nodes: exact k-NN from a bucket grid.

The ant colony's candidate lists and the local searches' neighbour lists are the k nearest
nodes of every node. A bucket grid gives them exactly, ties by index, so they do not depend on
how the search is organised. It is kept over scipy's ``cKDTree``, which gives the same lists
once re-ranked but costs a new dependency and its import in every planning process
(docs/benchmarks.md compares the two on the benchmark maps).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np


def smallest(key: np.ndarray, k: int) -> np.ndarray:
    """Column indices of the ``k`` smallest entries of each row, ascending, ties by index.

    The result of ``argsort(key, kind="stable")[:, :k]`` in O(n) per row instead of
    O(n log n): a partition finds each row's k + 1 smallest, which are sorted by (value, index);
    where the k-th and (k+1)-th values tie, the partition may have kept the wrong one of the
    tied entries, so those (rare) rows are sorted in full.

    Parameters
    ----------
    key : (R, n) array of values (``inf`` allowed).
    k : how many per row; ``k >= n`` sorts whole rows.

    Returns
    -------
    (R, min(k, n)) column indices.

    Examples
    --------
    >>> smallest(np.array([[3.0, 1.0, 1.0, 0.0]]), 3).tolist()
    [[3, 1, 2]]
    """
    n = key.shape[1]
    if k >= n:
        return np.argsort(key, axis=1, kind="stable")
    part = np.argpartition(key, k, axis=1)[:, : k + 1]
    vals = np.take_along_axis(key, part, axis=1)
    order = np.lexsort((part, vals), axis=-1)
    part = np.take_along_axis(part, order, axis=1)
    vals = np.take_along_axis(vals, order, axis=1)
    tied = np.flatnonzero(vals[:, k - 1] == vals[:, k])
    if tied.size:
        part[tied, :k] = np.argsort(key[tied], axis=1, kind="stable")[:, :k]
    return np.ascontiguousarray(part[:, :k])


def k_nearest(points: np.ndarray, k: int) -> np.ndarray:
    """The ``k`` nearest points of every point (Euclidean, itself included), nearest first,
    ties by index.

    Cells of a grid over x, y hold about k/4 points; each occupied cell compares its points
    with those of the (2r+1)² cells around it (r = 2 first) and widens r until the k-th
    distance of every point is shorter than its distance to the outside of the searched block,
    so the result is exact (a z coordinate, if any, only adds distance).

    Parameters
    ----------
    points : (M, dim) coordinates, dim 2 or 3.
    k : neighbours per point (at most M are returned).

    Returns
    -------
    (M, min(k, M)) point indices; column 0 is the point itself unless it coincides with a
    point of lower index.

    Examples
    --------
    >>> k_nearest(np.array([[0.0, 0.0], [5.0, 0.0], [1.0, 0.0]]), 2).tolist()
    [[0, 2], [1, 2], [2, 0]]
    """
    m, dim = points.shape
    k = min(k, m)
    xy = points[:, :2]
    lo = xy.min(axis=0)
    span = xy.max(axis=0) - lo
    occupancy = max(2.0, k / 4)
    h = max(
        math.sqrt(float(span[0] * span[1]) * occupancy / m),
        float(span.max()) * occupancy / m,  # points along a line
        1e-9 * (1.0 + float(np.abs(lo).max())),
    )
    nx, ny = int(span[0] // h) + 1, int(span[1] // h) + 1
    cx = np.minimum(((xy[:, 0] - lo[0]) // h).astype(np.intp), nx - 1)
    cy = np.minimum(((xy[:, 1] - lo[1]) // h).astype(np.intp), ny - 1)
    key = cx * ny + cy
    order = np.argsort(key, kind="stable")
    starts = np.searchsorted(key[order], np.arange(nx * ny + 1))
    cols = [np.ascontiguousarray(points[:, j]) for j in range(dim)]
    slack = 1e-9 * h  # cell membership and block edges may round differently
    out = np.empty((m, k), np.intp)
    grid = _BucketGrid(lo, h, nx, ny, order, starts, cols, slack)
    # All cells at r = 2, then the cells that did not settle (too few points around, or a k-th
    # neighbour farther than the block's edge) at r = 3, and so on: the whole grid settles every
    # cell. Each round is one vectorised pass; the result is the exact k nearest, ties by index,
    # so it does not depend on the round a cell settles in.
    pending, r = np.unique(key), 2
    while pending.size:
        pending = pending[~_nearest_block(grid, pending, k, r, out)]
        r += 1
    return out


# Distance-table entries (points x candidates) at most, and cells at most, per group of
# _nearest_block.
_NEAREST_CHUNK = 2_000_000
_NEAREST_GROUP = 64


class _BucketGrid(NamedTuple):
    """:func:`k_nearest`'s grid: origin, cell size, shape, the points sorted by cell (``order``)
    and where each cell's run starts in it, the coordinate columns, and the rounding slack."""

    lo: np.ndarray
    h: float
    nx: int
    ny: int
    order: np.ndarray
    starts: np.ndarray
    cols: list[np.ndarray]
    slack: float


def _nearest_block(
    grid: _BucketGrid, cells: np.ndarray, k: int, r: int, out: np.ndarray
) -> np.ndarray:
    """:func:`k_nearest`'s try of the (2r+1)² cells around each of many cells at once: each
    cell's candidates ascending by index (ties by index in :func:`smallest`), padded into a
    table per group of cells with about as many candidates. A cell is settled when its block
    holds k points and every point's k-th distance is shorter than its distance to the block's
    outside (or the block is the whole grid); their points' k nearest are written to ``out``.
    Returns which cells settled."""
    lo, h, nx, ny, order, starts, cols, slack = grid
    gx, gy = np.divmod(cells, ny)
    x0, x1 = np.maximum(gx - r, 0), np.minimum(gx + r, nx - 1)
    y0, y1 = np.maximum(gy - r, 0), np.minimum(gy + r, ny - 1)
    # One run of `order` per grid column of the block: cells (i, y0..y1) are consecutive keys.
    col = x0[:, None] + np.arange(2 * r + 1)[None, :]
    inside = col <= x1[:, None]
    col = np.minimum(col, nx - 1)
    run_lo = starts[col * ny + y0[:, None]]
    run_len = np.where(inside, starts[col * ny + y1[:, None] + 1] - run_lo, 0)
    total = run_len.sum(axis=1)
    own = starts[cells + 1] - starts[cells]
    whole = (x0 == 0) & (y0 == 0) & (x1 == nx - 1) & (y1 == ny - 1)
    settled = np.zeros(cells.size, bool)
    by_size = np.argsort(total, kind="stable")
    step = max(1, min(_NEAREST_GROUP, _NEAREST_CHUNK // max(1, int(total.max() * own.max()))))
    for g0 in range(0, cells.size, step):
        g = by_size[g0 : g0 + step]
        lens = run_len[g].ravel()
        flat = np.repeat(run_lo[g].ravel() - (np.cumsum(lens) - lens), lens)
        flat += np.arange(lens.sum())
        row = np.repeat(np.arange(g.size), total[g])
        at = np.arange(row.size) - np.repeat(np.cumsum(total[g]) - total[g], total[g])
        cand = np.full((g.size, int(total[g].max())), order.size, np.intp)  # pads after all
        cand[row, at] = order[flat]
        cand.sort(axis=1)
        mine = own[g]
        q = order[np.repeat(starts[cells[g]] - (np.cumsum(mine) - mine), mine)
                  + np.arange(mine.sum())]  # fmt: skip
        q_row = np.repeat(np.arange(g.size), mine)
        d = None
        for c in cols:
            diff = c[q][:, None] - np.append(c, np.inf)[cand[q_row]]
            diff *= diff
            d = diff if d is None else np.add(d, diff, out=d)
        sel = smallest(d, min(k, d.shape[1]))
        kth = np.sqrt(d[np.arange(q.size), sel[:, -1]])
        qx, qy = cols[0][q], cols[1][q]
        gx0, gx1, gy0, gy1 = x0[g][q_row], x1[g][q_row], y0[g][q_row], y1[g][q_row]
        far = np.full(q.size, np.inf)
        margin = np.minimum.reduce([
            np.where(gx0 > 0, qx - (lo[0] + gx0 * h), far),
            np.where(gx1 < nx - 1, lo[0] + (gx1 + 1) * h - qx, far),
            np.where(gy0 > 0, qy - (lo[1] + gy0 * h), far),
            np.where(gy1 < ny - 1, lo[1] + (gy1 + 1) * h - qy, far),
        ])  # fmt: skip
        short = np.bincount(q_row, weights=kth >= margin - slack, minlength=g.size) > 0
        ok = ((total[g] >= k) | whole[g]) & (whole[g] | ~short)
        keep = ok[q_row]
        if keep.any():
            out[q[keep]] = np.take_along_axis(cand[q_row[keep]], sel[keep], axis=1)
        settled[g] = ok
    return settled
