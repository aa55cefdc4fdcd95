"""The cost model of the visiting sequence (§3.5): connection costs between sweep ends.

Nodes are numbered as in every orderer of this stage: ``0 .. 2N−1`` are the sweep ends (end b
of sweep i is node ``2i + b``), ``2N`` is the start point and ``2N + 1`` the end point. The cost
of a connection is its Euclidean length, or a user's callback ``cost(exits, entries)`` (for
example an obstacle-aware length; ``inf`` forbids a connection).

:func:`prepare_costs` turns a :class:`~.base.SequenceProblem` into :class:`Costs`, an immutable
value the orderers share: the k nearest nodes of every node (:func:`.nearest.k_nearest`) with
their costs, the scale of the costs and whether they are symmetric. Costs of other pairs are
computed when asked, from the coordinates, so no (2N)² matrix is ever built: memory is O(N k).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .base import CostFn, SequenceProblem, SweepOrder
from .nearest import k_nearest

# Nodes sampled along each axis of the pair grid for the typical cost (a scale, not a statistic).
_TYPICAL_SAMPLE = 64


def euclid(
    p: list[np.ndarray], i: np.ndarray | None, q: list[np.ndarray], j: np.ndarray | None
) -> np.ndarray:
    """|p[i] − q[j]| of coordinate arrays, the squares summed in axis order.

    The one Euclidean cost of the stage (the cost model's and the local searches' move gains),
    so that they agree to the bit.

    Parameters
    ----------
    p, q : coordinate arrays, one per axis.
    i, j : indices into ``p`` and ``q`` (broadcast together), or None to take an array as is.

    Returns
    -------
    The distances, a new array.

    Examples
    --------
    >>> xs, ys = np.array([0.0, 3.0]), np.array([0.0, 4.0])
    >>> euclid([xs, ys], np.array([0]), [xs, ys], np.array([1])).tolist()
    [5.0]
    """
    total = None
    for pk, qk in zip(p, q):
        other = qk if j is None else qk.take(j)
        if i is None:
            d = pk - other
        else:
            d = pk.take(i)
            d -= other
        d *= d
        total = d if total is None else np.add(total, d, out=total)
    return np.sqrt(total, out=total)


@dataclass(frozen=True)
class Costs:
    """Prepared connection costs of one sequence problem (see :func:`prepare_costs`).

    ``c[a, b]`` (index arrays, broadcast, or two ints) is the cost of the connection from node
    a to node b; a pair entering the start or leaving the end is 0 (such pairs only appear in
    sums that cancel). ``inf`` from a user cost becomes ``penalty``, larger than any route of
    finite costs. ``knn[v]`` are the nearest nodes of v (geometric, ties by index), ``ahead``
    their costs c[v, w] and, for a user cost, ``back`` the costs c[w, v]; a user cost's
    answers for these pairs are kept in ``known`` and looked up instead of asked again.
    """

    nodes: np.ndarray
    cost_fn: CostFn | None
    axes: list[np.ndarray] = field(repr=False)
    penalty: float
    typical: float
    symmetric: bool
    knn: np.ndarray = field(repr=False)
    ahead: np.ndarray = field(repr=False)
    back: np.ndarray | None = field(repr=False)
    known: tuple[np.ndarray, np.ndarray] | None = field(repr=False)
    # Plain floats for :meth:`one`, which the local searches call in Python loops.
    xs: list[float] = field(repr=False)
    ys: list[float] = field(repr=False)
    points: list[list[float]] | None = field(repr=False)

    @property
    def shape(self) -> tuple[int, int]:
        m = self.nodes.shape[0]
        return (m, m)

    @property
    def n_ends(self) -> int:
        return self.nodes.shape[0] - 2

    @property
    def start(self) -> int:
        return self.nodes.shape[0] - 2

    @property
    def end(self) -> int:
        return self.nodes.shape[0] - 1

    def coords_at(self, nodes: np.ndarray) -> list[np.ndarray]:
        """The coordinates of ``nodes``, one array per axis (for :func:`euclid`)."""
        return [x.take(nodes) for x in self.axes]

    def raw(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Costs of the pairs (a[k], b[k]) (flat index arrays), asked of the model itself."""
        return _raw(self.nodes, self.axes, self.cost_fn, self.penalty, a, b)

    def pairs(self, a, b) -> np.ndarray:
        """Costs c[a, b] of broadcast index arrays, in their shape."""
        a, b = np.asarray(a, np.intp), np.asarray(b, np.intp)
        if a.shape != b.shape:
            a, b = np.broadcast_arrays(a, b)
        shape = a.shape
        a, b = a.ravel(), b.ravel()
        if self.known is None:
            v = self.raw(a, b)
        else:
            keys, values = self.known
            key = a * self.shape[0] + b
            at = np.minimum(np.searchsorted(keys, key), keys.size - 1)
            hit = keys[at] == key
            v = np.where(hit, values[at], 0.0)
            miss = np.flatnonzero(~hit)
            if miss.size:
                v[miss] = self.raw(a[miss], b[miss])
        v[(b == self.start) | (a == self.end)] = 0.0
        return v.reshape(shape)

    def one(self, a: int, b: int) -> float:
        """c[a, b] of one pair: the Euclidean case in plain floats, bit-identical to
        :meth:`pairs` (same squares, same summation order, correctly rounded sqrt)."""
        if b == self.start or a == self.end:
            return 0.0
        if self.cost_fn is not None:
            return float(self.pairs(a, b))
        if self.points is None:
            dx = self.xs[a] - self.xs[b]
            dy = self.ys[a] - self.ys[b]
            return math.sqrt(dx * dx + dy * dy)
        s = 0.0
        for u, v in zip(self.points[a], self.points[b]):
            s += (u - v) * (u - v)
        return math.sqrt(s)

    def __getitem__(self, ix):
        a, b = ix
        if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
            return self.pairs(a, b)
        return self.one(int(a), int(b))

    def from_node(
        self, a: int, free: np.ndarray | None = None, reach: float = math.inf, most: int = 48
    ) -> np.ndarray:
        """c[a, e] for all sweep ends e from node ``a`` (an end or the start): a colony's
        fallback row.

        With a user cost, only the ``most`` nearest of the ends in ``free`` (a 0/1 mask) within
        ``reach`` × the nearest free end's distance get that cost, where ``known`` has it; all
        others their straight distance (a lower bound of detour-style costs). A fallback is
        taken thousands of times, and farther ends weigh next to nothing in Eq. 3."""
        total = None
        for x, x0 in zip(self.axes, self.nodes[a].tolist()):
            d = x[: self.n_ends] - x0  # −(x0 − x): the same square as in pairs
            d *= d
            total = d if total is None else np.add(total, d, out=total)
        d = np.sqrt(total, out=total)
        if self.cost_fn is not None:
            live = np.arange(self.n_ends) if free is None else np.flatnonzero(free)
            if live.size:
                live = live[d[live] <= reach * d[live].min()]
                if live.size > most:
                    live = live[np.argpartition(d[live], most - 1)][:most]
                if self.known is not None:  # known pairs only: no call of the user's cost
                    keys, values = self.known
                    key = a * self.shape[0] + live
                    at = np.minimum(np.searchsorted(keys, key), keys.size - 1)
                    hit = keys[at] == key
                    d[live[hit]] = values[at[hit]]
        return d

    def candidates(self, width: int) -> tuple[np.ndarray, np.ndarray]:
        """Candidate entries (sweep ends) of every colony row (the ends, then the start),
        ``width`` (or as many as there are ends) cheapest first, ties by index, and their
        costs; the row's own sweep's ends (never allowed) cost ``inf``."""
        n_ends = self.n_ends
        width = min(width, n_ends)
        need = width + 2 + (width // 2 if self.cost_fn is not None else 0)  # start, end; re-rank
        idx, ahead = self._table(need)
        idx, ahead = idx[: n_ends + 1], ahead[: n_ends + 1]
        rows = np.arange(n_ends + 1)[:, None]
        c = np.where((idx >> 1) == (rows >> 1), np.inf, ahead)
        # Start and end are no entries: behind everything (also the own ends, by the index).
        c = np.where(idx >= n_ends, np.inf, c)
        order = np.lexsort((idx, c), axis=-1)[:, :width]
        return (
            np.ascontiguousarray(np.take_along_axis(idx, order, axis=1)),
            np.take_along_axis(c, order, axis=1),
        )

    def neighbours(self, count: int) -> tuple[np.ndarray, np.ndarray]:
        """(into, out_of) neighbour lists of the local searches: out_of[v] the ``count`` nodes
        w ≠ v, start with the cheapest c[v, w]; into[v] the nodes u ≠ v, end with the cheapest
        c[u, v]; one list (into is out_of) when the costs are symmetric."""
        m = self.shape[0]
        k = min(count, m - 1)
        need = k + 3 + (k if self.cost_fn is not None else 0)  # self, start, end; re-ranking
        idx, ahead = self._table(need)
        rows = np.broadcast_to(np.arange(m)[:, None], idx.shape)

        def ranked(cost: np.ndarray, bad: np.ndarray) -> np.ndarray:
            order = np.lexsort((idx, np.where(bad, np.inf, cost)), axis=-1)[:, :k]
            return np.ascontiguousarray(np.take_along_axis(idx, order, axis=1))

        out_of = ranked(ahead, (idx == rows) | (idx == self.start))
        if self.back is None or self.symmetric:
            return out_of, out_of
        back = self.back[:, : idx.shape[1]]
        return ranked(back, (idx == rows) | (idx == self.end)), out_of

    def _table(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """The first ``k`` columns of the nearest-node table and their costs."""
        k = min(k, self.shape[0])
        if self.knn.shape[1] < k:
            raise ValueError(
                f"costs prepared for {self.knn.shape[1]} neighbours, {k} asked; "
                "pass a larger candidates / neighbours to prepare_costs"
            )
        return self.knn[:, :k], self.ahead[:, :k]


def _raw(nodes, axes, cost_fn, penalty, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Costs of the pairs (a[k], b[k]): Euclidean, or the user's with ``inf`` → ``penalty``."""
    if cost_fn is None:
        return euclid(axes, a, axes, b)
    v = np.array(cost_fn(nodes[a], nodes[b]), dtype=float)
    if v.shape != (a.size,):
        raise ValueError(f"cost must return one length per pair, shape ({a.size},)")
    if np.isnan(v).any():
        raise ValueError("connection cost contains NaN")
    if (v < 0).any():
        raise ValueError("connection cost contains negative costs")
    v[np.isinf(v)] = penalty
    return v


def prepare_costs(problem: SequenceProblem, candidates: int = 0, neighbours: int = 0) -> Costs:
    """The cost model of ``problem``, ready for orderers whose widest lists are given.

    Parameters
    ----------
    problem : the sweeps, start, end and cost callback (None: Euclidean).
    candidates : the widest colony candidate list that will be asked (:meth:`Costs.candidates`).
    neighbours : the longest local-search neighbour list that will be asked
        (:meth:`Costs.neighbours`).

    Returns
    -------
    The :class:`Costs`. A user cost is evaluated here on the pairs of each node with its nearest
    nodes, both ways, and whether it is symmetric is decided on those of every 8th node.

    Examples
    --------
    >>> ends = np.array([[[0.0, 0.0], [0.0, 10.0]], [[20.0, 0.0], [20.0, 10.0]]])
    >>> c = prepare_costs(SequenceProblem(ends, (0.0, -5.0), (0.0, -5.0)), neighbours=2)
    >>> float(c[1, 3]), c.symmetric
    (20.0, True)
    """
    nodes = problem.nodes
    m = nodes.shape[0]
    axes = [np.ascontiguousarray(nodes[:, k]) for k in range(nodes.shape[1])]
    fn = problem.cost
    penalty, typical = _scale(nodes, axes, fn)
    user = fn is not None
    k = max(
        min(candidates, m - 2) + 2 + (min(candidates, m - 2) // 2 if user else 0),
        min(neighbours, m - 1) + 3 + (min(neighbours, m - 1) if user else 0),
    )
    idx = k_nearest(nodes, min(k, m))
    k = idx.shape[1]
    rows = np.repeat(np.arange(m), k)
    ahead = _raw(nodes, axes, fn, penalty, rows, idx.ravel())
    symmetric, back, known = True, None, None
    if user:
        # Symmetric on every 8th node's pairs (ends only: start and end never swap)? Then
        # c[w, v] = c[v, w] is not asked again: half the calls.
        inner = (rows < m - 2) & (idx.ravel() < m - 2)
        probe = np.flatnonzero(inner & (rows % 8 == 0))
        back_probe = _raw(nodes, axes, fn, penalty, idx.ravel()[probe], rows[probe])
        symmetric = bool(np.array_equal(back_probe, ahead[probe]))
        back = ahead if symmetric else _raw(nodes, axes, fn, penalty, idx.ravel(), rows)
        keys = np.concatenate([rows * m + idx.ravel(), idx.ravel() * m + rows])
        sorter = np.argsort(keys, kind="stable")
        known = (keys[sorter], np.concatenate([ahead, back])[sorter])
        back = back.reshape(m, k)
    return Costs(
        nodes=nodes,
        cost_fn=fn,
        axes=axes,
        penalty=penalty,
        typical=typical,
        symmetric=symmetric,
        knn=idx,
        ahead=ahead.reshape(m, k),
        back=back,
        known=known,
        xs=nodes[:, 0].tolist(),
        ys=nodes[:, 1].tolist(),
        points=nodes.tolist() if nodes.shape[1] != 2 else None,
    )


def _scale(nodes: np.ndarray, axes: list[np.ndarray], fn: CostFn | None) -> tuple[float, float]:
    """The forbidding penalty (larger than any route of finite costs, from the bounding box and
    a sample of costs, not the global maximum, which would need all pairs) and the typical cost
    (the median positive cost of a regular sample of pairs: the scale of tolerances)."""
    m = nodes.shape[0]
    grid = np.arange(0, m, max(1, math.ceil(m / _TYPICAL_SAMPLE)))
    a, b = (g.ravel() for g in np.meshgrid(grid, grid, indexing="ij"))
    keep = (a != b) & (b != m - 2) & (a != m - 1)
    sample = _raw(nodes, axes, fn, math.inf, a[keep], b[keep])
    finite = sample[np.isfinite(sample)]
    span = nodes.max(axis=0) - nodes.min(axis=0)
    top = max(float(finite.max()) if finite.size else 0.0, float(np.sqrt((span**2).sum())))
    penalty = (top + 1.0) * (m + 2) * 10.0
    sample = np.where(np.isinf(sample), penalty, sample)
    positive = sample[sample > 0]
    return penalty, float(np.median(positive)) if positive.size else 1.0


def connection_length(order: SweepOrder, problem: SequenceProblem) -> float:
    """Total cost of the connections of flying ``problem``'s sweeps in ``order``.

    Start → first sweep, sweep to sweep, last sweep → end; the sweeps themselves are not
    counted (their length is the same in any order). Only the N + 1 connections flown are
    evaluated; a forbidden one (``inf``) counts as the cost model's penalty.

    Parameters
    ----------
    order : an order of all the problem's sweeps.
    problem : the sweeps, start, end and cost model.

    Returns
    -------
    The sum of the connection costs.

    Examples
    --------
    >>> ends = np.array([[[0.0, 0.0], [0.0, 10.0]], [[20.0, 0.0], [20.0, 10.0]]])
    >>> problem = SequenceProblem(ends, (0.0, -5.0), (20.0, -5.0))
    >>> connection_length(SweepOrder.from_pairs([(0, False), (1, True)]), problem)
    30.0
    """
    order.check(problem.n)
    c = prepare_costs(problem)
    entries = order.entries
    xv = np.concatenate([[c.start], entries ^ 1])
    yv = np.concatenate([entries, [c.end]])
    return float(c[xv, yv].sum())
