"""Local search of a sweep route: one 2-opt and one or-opt, alternated to convergence.

A route is ``start → sweep → … → sweep → end``; sweep k is entered at node ``y[k]`` and left at
``x[k] = y[k] ^ 1`` (nodes as in :mod:`.costs`). Reversing a run of sweeps also swaps each
one's entry and exit (flies each the other way), and the move gains are exact for asymmetric
costs too. Both searches are deterministic: the result depends on nothing but the inputs.

* **2-opt** reverses the sweeps between two connections. Only moves that join a node to one of
  its ``neighbours`` nearest, plus every single flip, are evaluated (O(N k) a pass, not O(N²)).
  The best improving moves of a pass are applied best first; with symmetric costs by their four
  end nodes (a move's gain depends on those only, wherever earlier reversals have moved them),
  otherwise only those disjoint from the moves applied before them. After the first pass only
  moves from the connections the last pass created are looked at ("don't-look bits"), and a
  full pass confirms the end.
* **Or-opt** moves a block of 1 to ``max_block`` consecutive sweeps into another connection, as
  it is or reversed, next to one of the ``or_opt_neighbours`` nearest of its ends. Each move is
  found again on the current route by its end nodes and re-evaluated there before it is
  applied, with don't-look bits and a confirming full pass as for the 2-opt.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .base import SequenceProblem, SweepOrder
from .costs import Costs, euclid, prepare_costs

# Improvements smaller than this fraction of the typical connection cost are noise.
_REL_TOL = 1e-9


@dataclass(frozen=True)
class LocalSearchParams:
    """What the polish does.

    * ``two_opt``, ``or_opt`` — which searches run (alternated until neither improves).
    * ``neighbours`` — 2-opt only tries moves that join a node to one of this many nearest.
    * ``or_opt_neighbours`` — or-opt only inserts a block next to one of this many nearest of
      its ends.
    * ``max_block`` — or-opt moves blocks of 1 to this many sweeps.
    * ``moves_per_pass`` — a pass applies at most this many of its best improving moves.
    * ``mark_run`` — a 2-opt reversal of at most this many sweeps marks all their nodes for the
      next don't-look pass (reversing turns them round, which makes new moves valid).

    Examples
    --------
    >>> LocalSearchParams(neighbours=8).neighbours_needed()
    12
    """

    two_opt: bool = True
    or_opt: bool = True
    neighbours: int = 24
    or_opt_neighbours: int = 12
    max_block: int = 3
    moves_per_pass: int = 64
    mark_run: int = 128

    def __post_init__(self) -> None:
        if min(self.neighbours, self.or_opt_neighbours, self.max_block) < 1:
            raise ValueError("local search lists and blocks must hold at least one item")
        if self.moves_per_pass < 1 or self.mark_run < 0:
            raise ValueError("moves_per_pass must be >= 1 and mark_run >= 0")

    def neighbours_needed(self) -> int:
        """The neighbour list length the cost model must be prepared for."""
        return max(self.neighbours, self.or_opt_neighbours)


def polish(
    order: SweepOrder, problem: SequenceProblem, params: LocalSearchParams | None = None
) -> SweepOrder:
    """2-opt and or-opt of a sweep order, to convergence; start and end stay fixed.

    Parameters
    ----------
    order : an order of all of ``problem``'s sweeps.
    problem : the sweeps, start, end and cost model.
    params : what the search does (default :class:`LocalSearchParams`).

    Returns
    -------
    The polished order: never costlier than ``order``.

    Examples
    --------
    >>> ends = np.array([[[0.0, 0.0], [0.0, 50.0]], [[10.0, 0.0], [10.0, 50.0]]])
    >>> problem = SequenceProblem(ends, (0.0, -10.0), (10.0, -10.0))
    >>> polish(SweepOrder.from_pairs([(0, False), (1, False)]), problem).pairs()
    [(0, False), (1, True)]
    """
    params = params or LocalSearchParams()
    order.check(problem.n)
    costs = prepare_costs(problem, neighbours=params.neighbours_needed())
    return SweepOrder.from_entries(polish_route(order.entries, costs, params))


def polish_route(entries: np.ndarray, costs: Costs, params: LocalSearchParams) -> np.ndarray:
    """The local search on a route given by its entry nodes (see :func:`polish`).

    Parameters
    ----------
    entries : (N,) the entry node of each sweep in flight order.
    costs : the cost model, prepared for ``params.neighbours_needed()`` neighbours.
    params : what the search does.

    Returns
    -------
    (N,) the entry nodes of the polished route.

    Examples
    --------
    >>> ends = np.array([[[0.0, 0.0], [0.0, 50.0]], [[10.0, 0.0], [10.0, 50.0]]])
    >>> costs = prepare_costs(SequenceProblem(ends, (0.0, -10.0), (10.0, -10.0)), neighbours=24)
    >>> polish_route(np.array([0, 2]), costs, LocalSearchParams()).tolist()
    [0, 3]
    """
    y = np.asarray(entries, np.intp).copy()
    x = y ^ 1
    if y.size == 0:
        return y
    route = _Route(costs, costs.start, costs.end, _REL_TOL * costs.typical, costs.symmetric)
    nbrs = costs.neighbours(params.neighbours_needed())
    into, out_of = (nbrs[k][:, : params.neighbours] for k in (0, 1))
    two = (out_of, out_of) if nbrs[0] is nbrs[1] else (into, out_of)  # one list: symmetric
    while True:
        found = 0
        if params.two_opt:
            found += _two_opt(y, x, route, two, params)
        if params.or_opt:
            found += _or_opt(y, x, route, nbrs, params)
        if found == 0 or not (params.two_opt and params.or_opt):
            break
    return y


@dataclass(frozen=True)
class _Route:
    """What every pass of one polish shares: the costs, the route's fixed start and end node,
    the tolerance of an improvement, whether the costs are symmetric, and ``pair(a, b)``, the
    cost of one pair (for a user cost memoised for this polish: the same pairs are re-checked
    pass after pass)."""

    c: Costs
    start: int
    end: int
    tol: float
    symmetric: bool
    pair: Callable[[int, int], float] = None  # type: ignore[assignment]

    def __post_init__(self) -> None:
        if self.c.cost_fn is None:
            object.__setattr__(self, "pair", self.c.one)
            return
        memo: dict[tuple[int, int], float] = {}

        def pair(a: int, b: int) -> float:
            v = memo.get((a, b))
            if v is None:
                v = memo[(a, b)] = self.c.one(a, b)
            return v

        object.__setattr__(self, "pair", pair)


def _route_views(y, x, r: _Route):
    """xv[j] = exit of item j (item 0 = start), yv[j] = entry of item j+1 (item N+1 = end),
    conn[j] = c[xv[j], yv[j]] (connection j), and prefix sums of reversing each connection."""
    c = r.c
    xv = np.concatenate([[r.start], x])
    yv = np.concatenate([y, [r.end]])
    if c.cost_fn is None and y.size:
        # Euclidean: c[xv, yv] has no start/end zero (the start is no entry, the end no exit),
        # and every connection but the first and last costs the same both ways to the bit (the
        # same squares): its reversal adds exactly 0, so the prefix sums are those of two terms.
        conn = euclid(c.coords_at(xv), None, c.coords_at(yv), None)
        prefix = np.empty(len(conn) + 1)
        prefix[0] = 0.0
        prefix[1:-1] = c[yv[0], xv[0]] - conn[0]
        prefix[-1] = prefix[-2] + (c[yv[-1], xv[-1]] - conn[-1])
        return xv, yv, conn, prefix
    conn = c[xv, yv]
    rev = c[yv, xv] - conn  # flying connection j backwards (from Y_{j+1} to X_j)
    prefix = np.concatenate([[0.0], np.cumsum(rev)])
    return xv, yv, conn, prefix


def _select(delta: np.ndarray, tol: float, most: int) -> np.ndarray:
    """Flat indices of the ``most`` best improving entries of ``delta``, best first (ties:
    lowest index)."""
    flat = delta.ravel()
    cand = np.flatnonzero(flat < -tol)
    if cand.size > most:
        cand = cand[np.argpartition(flat[cand], most - 1)[:most]]
    return cand[np.lexsort((cand, flat[cand]))]


def _disjoint(spans: list[tuple[int, int]], lo: int, hi: int) -> bool:
    return all(hi <= a or lo >= b for a, b in spans)


# --------------------------------------------------------------------------------------------
# 2-opt


def _to_convergence(run_pass, widen) -> int:
    """Passes of ``run_pass(active)`` until one finds nothing with every node looked at: after a
    pass that changed the route, the next looks only at ``widen(touched)`` (don't-look bits, or
    ``None`` for a full pass); a full pass confirms the end. Returns the moves found."""
    found = 0
    active = None
    while True:
        moved, touched = run_pass(active)
        found += moved
        if moved == 0:
            if active is None:
                return found
            active = None
        else:
            active = widen(touched)


def _two_opt(y, x, r: _Route, nbrs, params: LocalSearchParams) -> int:
    """2-opt passes to convergence, with don't-look bits after the first pass when the costs
    are symmetric (a move's gain then depends only on the two connections it replaces)."""
    return _to_convergence(
        lambda active: _two_opt_pass(y, x, r, nbrs, params, active),
        lambda touched: touched if r.symmetric else None,
    )


def _two_opt_moves(xv, yv, n: int, nbrs, active):
    """The moves (a, b), a < b, of a pass: reverse items a+1..b, replacing connections a and b
    by X_a → X_b and Y_{a+1} → Y_{b+1}. Those one of whose new connections joins a node to a
    neighbour, plus every single-item flip (b = a + 1); with ``active`` (a node mask) only from
    connections touching an active node."""
    into, out_of = nbrs
    m = into.shape[0]
    posx = np.full(m, -1)
    posx[xv] = np.arange(n + 1)
    posy = np.full(m, -1)
    posy[yv] = np.arange(n + 1)
    conn_ix = np.arange(n + 1)
    if active is None:
        flips = conn_ix[:-1]
        look = conn_ix
    else:
        hot = active[xv] | active[yv]
        flips = np.flatnonzero(hot[:-1] | hot[1:])
        look = np.flatnonzero(hot)
    k = out_of.shape[1]
    a_parts = [flips]
    b_parts = [flips + 1]
    for pos, nodes in ((posx, xv), (posy, yv)):
        for table in (out_of,) if into is out_of else (out_of, into):
            other = pos[table[nodes[look]]]  # (m, k): the connection of each neighbour, or -1
            a_parts.append(np.repeat(look, k))
            b_parts.append(other.ravel())
    a_all = np.concatenate(a_parts)
    b_all = np.concatenate(b_parts)
    keep = np.flatnonzero((b_all >= 0) & (b_all != a_all))
    a_all, b_all = a_all.take(keep), b_all.take(keep)
    # Duplicates are harmless: the later copy is stale.
    return np.minimum(a_all, b_all), np.maximum(a_all, b_all)


def _two_opt_pass(y, x, r: _Route, nbrs, params, active=None) -> tuple[int, np.ndarray]:
    """One 2-opt pass over the moves of :func:`_two_opt_moves`. Returns the moves applied and
    the mask of the nodes the next don't-look pass starts from."""
    n = y.size
    c = r.c
    xv, yv, conn, prefix = _route_views(y, x, r)
    a, b = _two_opt_moves(xv, yv, n, nbrs, active)
    if c.cost_fn is None:
        at_x, at_y = c.coords_at(xv), c.coords_at(yv)
        # The same sums as c[xv[a], xv[b]] + c[yv[a], yv[b]] - ... below, to the bit, from the
        # coordinates at route positions: no node gathers, no start/end test (neither pair has
        # one: a < b, the start is X_0 only, the end Y_N only).
        delta = euclid(at_x, a, at_x, b)
        delta += euclid(at_y, a, at_y, b)
        delta -= conn[a]
        delta -= conn[b]
        delta += prefix[b]
        delta -= prefix[a + 1]
    else:
        delta = c[xv[a], xv[b]] + c[yv[a], yv[b]] - conn[a] - conn[b] + prefix[b] - prefix[a + 1]
    if r.symmetric:
        return _apply_by_ends(y, x, xv, yv, a, b, delta, r.tol, c.shape[0], params)
    spans: list[tuple[int, int]] = []
    applied = 0
    touched = np.zeros(c.shape[0], bool)
    for k in _select(delta, r.tol, params.moves_per_pass):
        a_, b_ = int(a[k]), int(b[k])
        if not _disjoint(spans, a_, b_ + 1):
            continue
        xa = r.start if a_ == 0 else x[a_ - 1]
        ya, xb = y[a_], x[b_ - 1]
        yb = r.end if b_ == n else y[b_]
        spans.append((a_, b_ + 1))
        y[a_:b_], x[a_:b_] = x[a_:b_][::-1].copy(), y[a_:b_][::-1].copy()
        touched[[xa, ya, xb, yb]] = True
        applied += 1
    return applied, touched


def _apply_by_ends(y, x, xv, yv, a, b, delta, tol, m, params) -> tuple[int, np.ndarray]:
    """Apply the best improving symmetric 2-opt moves (a[k], b[k]) of a pass, best first, each
    identified by its four end nodes rather than by route positions.

    With symmetric costs a move's gain depends only on the two connections it replaces,
    {X_a, Y_a+1} and {X_b, Y_b+1}: while both are still connections of the route and their
    exits X_a, X_b point the same way along it (a reversal covering one of them turns it
    round), the move is valid and gains exactly what it gained at the start of the pass,
    wherever earlier reversals have moved the two. Checking moves at their old positions
    instead would reject nearly all of them once a long reversal has shifted the route.

    Returns the moves applied and the mask of the nodes the next don't-look pass starts from:
    those of the connections they created, and every node of a reversed run of at most
    ``params.mark_run`` items (reversing a run turns its nodes round, which makes moves valid
    that pair them with nodes outside it; long runs would mark most of the route, and the full
    pass that ends the don't-look phase finds what they leave)."""
    n = y.size
    touched = np.zeros(m, bool)
    chosen = _select(delta, tol, params.moves_per_pass)
    if chosen.size == 0:
        return 0, touched
    # Each node's connection: its position j (connection j runs X_j -> Y_j+1), its partner,
    # and whether it is the connection's exit (X) end.
    where = np.empty(m, np.intp)
    partner = np.empty(m, np.intp)
    is_exit = np.zeros(m, bool)
    conn = np.arange(n + 1)
    where[xv], where[yv] = conn, conn
    partner[xv], partner[yv] = yv, xv
    is_exit[xv] = True
    ends = np.stack([xv[a[chosen]], yv[a[chosen]], xv[b[chosen]], yv[b[chosen]]], axis=1)
    applied = 0
    for xa, ya, xb, yb in ends.tolist():
        if partner[xa] != ya or partner[xb] != yb or is_exit[xa] != is_exit[xb]:
            continue
        lo, hi = sorted((int(where[xa]), int(where[xb])))
        # Reverse items lo+1..hi: connections lo+1..hi-1 are flown backwards, lo and hi join
        # X_lo to X_hi and Y_lo+1 to Y_hi+1.
        y[lo:hi], x[lo:hi] = x[lo:hi][::-1].copy(), y[lo:hi][::-1].copy()
        new_x = np.concatenate([[xv[lo]], x[lo:hi]])  # X_lo .. X_hi
        new_y = np.concatenate([y[lo:hi], [yv[hi]]])  # Y_lo+1 .. Y_hi+1
        xv[lo : hi + 1], yv[lo : hi + 1] = new_x, new_y
        where[new_x], where[new_y] = conn[lo : hi + 1], conn[lo : hi + 1]
        partner[new_x], partner[new_y] = new_y, new_x
        is_exit[new_x], is_exit[new_y] = True, False
        touched[[xa, ya, xb, yb]] = True
        if hi - lo <= params.mark_run:
            touched[new_x] = True
            touched[new_y] = True
        applied += 1
    return applied, touched


# --------------------------------------------------------------------------------------------
# Or-opt


def _or_opt(y, x, r: _Route, nbrs, params: LocalSearchParams) -> int:
    """:func:`_or_opt_pass` passes to convergence with don't-look bits: after a pass that moved
    blocks, the next looks only at blocks by the nodes whose connections changed and their
    nearest in ``nbrs`` (so the moves into the new gaps are found from the blocks' side too); a
    full pass confirms the end."""

    def widen(touched: np.ndarray) -> np.ndarray:
        active = touched.copy()
        active[nbrs[1][touched].ravel()] = True
        active[nbrs[0][touched].ravel()] = True
        return active

    return _to_convergence(lambda active: _or_opt_pass(y, x, r, nbrs, params, active), widen)


def _or_opt_candidates(y, x, r: _Route, nbrs, params: LocalSearchParams, active=None):
    """Every improving or-opt move with its gain on the route as it is: (delta, first item i,
    gap g, block length, reversed) arrays. A block of items i..j goes into connection g, next
    to one of the neighbours of its ends; with ``active`` (a node mask) only the blocks one of
    whose end nodes or their neighbours on the route is active."""
    n = y.size
    c = r.c
    xv, yv, conn, prefix = _route_views(y, x, r)
    into, out_of = (nbrs[k][:, : params.or_opt_neighbours] for k in (0, 1))
    posx = np.full(c.shape[0], -1)
    posx[xv] = np.arange(n + 1)
    posy = np.full(c.shape[0], -1)
    posy[yv] = np.arange(n + 1)
    # Euclidean costs from the coordinates (euclid): no pair has the start as its second
    # node or the end as its first, so none is one of Costs.pairs' zeros.
    plain = c.cost_fn is None
    at_x, at_y, nodes_xy = c.coords_at(xv), c.coords_at(yv), c.axes
    parts = []
    for length in range(1, min(params.max_block, n - 1) + 1):
        i = np.arange(1, n - length + 2)
        j = i + length - 1
        if active is not None:
            near = active[xv[i - 1]] | active[yv[i - 1]] | active[xv[j]] | active[yv[j]]
            i, j = i[near], j[near]
        head, tail = yv[i - 1], xv[j]
        gain = conn[i - 1] + conn[j] - c[xv[i - 1], yv[j]]
        inner = prefix[j] - prefix[i]
        options = (
            (0, np.hstack([posx[into[head]], posy[out_of[tail]]]), head, tail, 0.0),
            (1, np.hstack([posx[into[tail]], posy[out_of[head]]]), tail, head, inner[:, None]),
        )
        for rev, g, first, last, extra in options:
            ok = np.flatnonzero((g >= 0) & ((g < (i - 1)[:, None]) | (g > j[:, None])))
            k = ok // g.shape[1]
            gv = g.ravel().take(ok)
            if plain:  # c[xv[gv], first[k]] + c[last[k], yv[gv]], the same bits
                dv = euclid(at_x, gv, nodes_xy, first.take(k))
                dv += euclid(nodes_xy, last.take(k), at_y, gv)
                dv -= conn[gv]
                dv -= gain[k]
            else:
                dv = c[xv[gv], first[k]] + c[last[k], yv[gv]] - conn[gv] - gain[k]
            dv = dv + (extra[k, 0] if isinstance(extra, np.ndarray) else extra)
            keep = dv < -r.tol
            parts.append((dv[keep], i[k][keep], gv[keep], length, rev))
    if not parts:
        return (np.empty(0),) * 3 + (np.empty(0, np.intp),) * 2
    return (
        np.concatenate([p[0] for p in parts]),
        np.concatenate([p[1] for p in parts]),
        np.concatenate([p[2] for p in parts]),
        np.concatenate([np.full(p[0].size, p[3]) for p in parts]),
        np.concatenate([np.full(p[0].size, p[4]) for p in parts]),
    )


def _or_opt_pass(y, x, r: _Route, nbrs, params, active=None) -> tuple[int, np.ndarray]:
    """One or-opt pass over the blocks ``active`` allows (:func:`_or_opt_candidates`), best
    first: each move's block and gap are found again on the current route by their end nodes
    and the move re-evaluated there (its gain depends on those nodes, their current neighbours
    and, reversed with asymmetric costs, the block's own connections). Returns the moves
    applied and the mask of the nodes whose connections they changed."""
    n = y.size
    start, end, pair = r.start, r.end, r.pair
    touched = np.zeros(r.c.shape[0], bool)
    delta, firsts, gaps, lengths, reverse = _or_opt_candidates(y, x, r, nbrs, params, active)
    if delta.size == 0:
        return 0, touched
    # Each move by its nodes on the route of the pass's start: the block's entry and exit end,
    # and the gap's exit and entry end.
    heads = y[firsts - 1]
    tails = x[firsts + lengths - 2]
    gap_x = np.where(gaps == 0, start, x[np.maximum(gaps - 1, 0)])
    gap_y = np.where(gaps == n, end, y[np.minimum(gaps, n - 1)])
    m = r.c.shape[0]
    item_of_entry = np.full(m, -1)
    item_of_exit = np.full(m, -1)
    applied = 0
    stale = True
    for k in _select(delta, r.tol, delta.size):
        if stale:  # item numbers (1..n) of the entry and exit ends on the current route
            item_of_entry[y] = np.arange(1, n + 1)
            item_of_exit[x] = np.arange(1, n + 1)
            stale = False
        head, tail, gx, gy = int(heads[k]), int(tails[k]), int(gap_x[k]), int(gap_y[k])
        length, rv = int(lengths[k]), bool(reverse[k])
        i = int(item_of_entry[head])
        j = i + length - 1
        if i < 1 or j > n or x[j - 1] != tail:
            continue
        gap = 0 if gx == start else int(item_of_exit[gx])
        if gap < 0 or (end if gap == n else y[gap]) != gy or i - 1 <= gap <= j:
            continue
        xa = start if i == 1 else int(x[i - 2])
        yb = end if j == n else int(y[j])
        into = pair(gx, tail) + pair(head, gy) if rv else pair(gx, head) + pair(tail, gy)
        gain = into + pair(xa, yb) - pair(xa, head) - pair(tail, yb) - pair(gx, gy)
        if rv and not r.symmetric:  # the block's own connections, flown backwards
            gain += sum(pair(int(y[t]), int(x[t - 1])) - pair(int(x[t - 1]), int(y[t]))
                        for t in range(i, j))  # fmt: skip
        if gain >= -r.tol:
            continue
        _move_block(y, x, i, j, gap, rv)
        touched[[xa, head, tail, yb, gx, gy]] = True
        applied += 1
        stale = True
    return applied, touched


def _move_block(y, x, i: int, j: int, gap: int, rv: bool) -> None:
    """Items i..j into connection ``gap`` (outside i-1..j), reversed if ``rv``."""
    length = j - i + 1
    by, bx = y[i - 1 : j].copy(), x[i - 1 : j].copy()
    if rv:
        by, bx = bx[::-1], by[::-1]
    if gap < i - 1:  # items gap+1..i-1 shift right behind the block
        y[gap + length : j], x[gap + length : j] = y[gap : i - 1].copy(), x[gap : i - 1].copy()
        y[gap : gap + length], x[gap : gap + length] = by, bx
    else:  # items j+1..gap shift left in front of the block
        y[i - 1 : gap - length], x[i - 1 : gap - length] = y[j:gap].copy(), x[j:gap].copy()
        y[gap - length : gap], x[gap - length : gap] = by, bx
