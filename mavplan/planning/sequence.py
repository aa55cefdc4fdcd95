"""Visiting sequence of the footprints' sweeps (paper §3.5, Eq. 3–6) and the fixed-wing gap
pattern (§3.6, Fig. 7b).

The paper orders the sweeps by solving a travelling salesman problem over their endpoints with ant
colony optimisation (ACO, the Ant System): ``l`` ants build tours point by point, choosing the
next point with the probability of Eq. 3 (pheromone ``τ^α`` times visibility ``η^β``, η = 1/d);
after every iteration the pheromone evaporates and each ant deposits ``K/L_k`` on the edges it used
(Eq. 4–6). Here:

* :func:`aco_tour` is that algorithm for a plain closed TSP over an ``(n, n)`` distance matrix.
  All ants step simultaneously: one ``(ants, n)`` row of Eq. 3 weights per step, sampled with a
  cumulative sum and one uniform draw per ant, so an iteration costs ``n`` numpy steps whatever the
  number of ants.
* :func:`order_sweeps` is the problem the planner actually has: every sweep flown exactly once,
  from either end, on an open route from home ``p`` to the end point ``q``. An ant standing at the
  exit end of a sweep chooses the *entry end* of an unvisited sweep and leaves from that sweep's
  other end; pheromone lives on (exit end, entry end) pairs and only the connections are counted
  (sweep lengths are the same whatever the order).
* :func:`two_opt`, :func:`or_opt` (closed tours) and :func:`polish_sweeps` (sweep routes) are
  deterministic local searches that polish the ants' best tour. They share one engine on an open
  route of *items* that have an entry and an exit node (a TSP city is an item whose entry is its
  exit): reversing a run of items also swaps each item's entry and exit (flies each sweep the other
  way), and the move gains are exact also for asymmetric costs.
* :func:`zamboni_order` is the fixed-wing back-and-forth/Zamboni pattern: consecutive sweeps at
  least ``g`` spacings apart so that every turn is wide enough for the turn radius.

Everything is a plain function of its arguments; the only randomness is a ``numpy`` Generator
seeded from :attr:`AcoParams.seed`, created per call, so the same inputs give the same tour.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

# Cost of a connection from exit points (M, dim) to entry points (M, dim) -> (M,) lengths.
CostFn = Callable[[np.ndarray, np.ndarray], np.ndarray]

# Polishing applies at most this many non-overlapping improving moves per pass (best first).
_MOVES_PER_PASS = 64
# Improvements smaller than this fraction of the typical connection cost are noise.
_REL_TOL = 1e-9
# Visibility η = 1/d uses max(d, this × typical cost) so coincident points get a finite weight.
_REL_EPS = 1e-9
_MAX_OR_OPT_BLOCK = 3
# Or-opt inserts a block only next to one of this many nearest neighbours of its ends.
_NEIGHBOURS = 12


@dataclass(frozen=True)
class AcoParams:
    """Ant colony parameters (paper §3.5, Eq. 3–6).

    * ``alpha`` — α in Eq. 3, the weight of the pheromone trail τ.
    * ``beta`` — β in Eq. 3, the weight of the visibility η = 1/d. With β = 5 the ants follow
      nearby points strongly; on random 50–400 city instances β = 5 gave tours 2–6 % shorter than
      β = 2 or 3 for the same number of iterations (``benchmarks/aco_tsp.py``).
    * ``rho`` — ρ in Eq. 4, the evaporation rate: τ ← (1 − ρ) τ + Δτ.
    * ``deposit`` — K in Eq. 6: each ant k adds K/L_k to the edges it used. It is scale free: L_k
      is measured in units of a reference length (the best ant tour of the first iteration), so
      K/L_k ≈ K whatever the units of the distances. The initial trail is τ₀ = ``ants`` · K (the
      Ant System's τ₀ = l / C_nn in the same units).
    * ``ants`` — l, the number of ants; ``None`` means min(20, n) for n points (or sweeps).
    * ``iterations`` — n_itr, the number of colony iterations.
    * ``elitist`` — e, optional elitist ants (Dorigo's elitist Ant System, not in the paper):
      after Eq. 4–6 the best-so-far tour gets an extra e · K/L_best. 0 is the paper's rule.
      Measured on the benchmark instances (same 60 iterations × 20 ants): e = 5 shortens
      unpolished tours by 1–4 % on 100–400 cities and is neutral on 50, and after polishing the
      two are within 1 %. The default keeps a small elitist deposit, e = 5.
    * ``candidates`` — size of the candidate lists (not in the paper; Dorigo & Stützle's standard
      speed-up): an ant applies Eq. 3 to the ``candidates`` nearest allowed points of its current
      point, and to all allowed points only when those are used up. With β = 5 the points beyond
      the 20 nearest carry a negligible share of Eq. 3, and the step costs O(c) instead of O(n).
      0 means every allowed point, always (the paper's rule, exactly).
    * ``seed`` — seed of the ``numpy`` Generator (start points and Eq. 3 draws): the same seed
      always gives the same tour.
    """

    alpha: float = 1.0
    beta: float = 5.0
    rho: float = 0.1
    deposit: float = 1.0
    ants: int | None = None
    iterations: int = 60
    elitist: float = 5.0
    candidates: int = 20
    seed: int = 0

    def __post_init__(self) -> None:
        if not (self.alpha >= 0 and self.beta >= 0):
            raise ValueError("ACO alpha and beta must be >= 0")
        if not 0 < self.rho <= 1:
            raise ValueError("ACO rho must be in (0, 1]")
        if not self.deposit > 0:
            raise ValueError("ACO deposit K must be > 0")
        if self.ants is not None and self.ants < 1:
            raise ValueError("ACO needs at least one ant")
        if self.iterations < 1:
            raise ValueError("ACO needs at least one iteration")
        if not self.elitist >= 0:
            raise ValueError("ACO elitist weight must be >= 0")
        if self.candidates < 0:
            raise ValueError("ACO candidate list size must be >= 0 (0: all points)")

    def ants_for(self, n: int) -> int:
        """The number of ants l used for a problem with ``n`` points (or sweeps)."""
        return self.ants if self.ants is not None else max(1, min(20, n))


# --------------------------------------------------------------------------------------------
# Costs


def _check_costs(c: np.ndarray, what: str) -> np.ndarray:
    """Float copy of a cost array; +inf (forbidden) becomes a finite penalty larger than any
    route made of finite costs, so that the arithmetic of the local searches stays exact."""
    c = np.array(c, dtype=float)
    if np.isnan(c).any():
        raise ValueError(f"{what} contains NaN")
    if (c < 0).any():
        raise ValueError(f"{what} contains negative costs")
    inf = np.isinf(c)
    if inf.any():
        finite = c[~inf]
        top = float(finite.max()) if finite.size else 1.0
        c[inf] = (top + 1.0) * (c.shape[0] + 2) * 10.0
    return c


def _typical(c: np.ndarray) -> float:
    """Median positive cost: the scale of tolerances (robust to forbidding penalties)."""
    positive = c[c > 0]
    return float(np.median(positive)) if positive.size else 1.0


def tour_length(tour: np.ndarray, dist: np.ndarray) -> float:
    """Length of the closed tour ``tour`` (a permutation of point indices) under ``dist``."""
    t = np.asarray(tour, dtype=np.intp)
    if t.size < 2:
        return 0.0
    return float(np.asarray(dist, float)[t, np.roll(t, -1)].sum())


def nearest_neighbour_tour(dist: np.ndarray, start: int = 0) -> np.ndarray:
    """Greedy closed tour: from ``start``, always to the nearest unvisited point (ties: lowest
    index)."""
    d = np.asarray(dist, float)
    n = d.shape[0]
    tour = np.empty(n, np.intp)
    free = np.ones(n, bool)
    cur = start
    for k in range(n):
        tour[k] = cur
        free[cur] = False
        if k + 1 < n:
            row = np.where(free, d[cur], np.inf)
            cur = int(np.argmin(row))
    return tour


# --------------------------------------------------------------------------------------------
# Ant colony


_acc = np.add.accumulate
_min = np.minimum.reduce
# Uniform draws are scaled by this so that u · total stays strictly below the total.
_BELOW_ONE = 1.0 - 2.0**-40
# Cap on η^β so that τ^α η^β stays finite for coincident points and large β.
_MAX_VISIBILITY = 1e200


@dataclass(frozen=True)
class _Colony:
    """One ACO problem: ants stand on *rows* (exit states) and choose *entries*.

    ``cost[r, e]`` is the connection cost from row r to entry e and ``invalid[r, e]`` marks
    entries never allowed from row r (the point itself; the ends of the sweep just flown).
    Entering e uses up ``group[e]`` (the sweep; ``None``: the entry itself) and puts the ant on
    row ``exit_row[e]`` (the sweep's other end; ``None``: the entry itself).
    """

    cost: np.ndarray
    invalid: np.ndarray
    group: np.ndarray | None
    exit_row: np.ndarray | None
    n_groups: int
    closed: bool  # TSP: ants start on a random entry and return to it
    start_row: int  # open route: the row every ant starts from
    to_end: np.ndarray | None  # open route: (R,) cost from a row to the end point
    mirror: bool  # symmetric costs: deposit on (r, e) and (e, r)


# Eq. 3 weights are floored here so that an ant with an allowed entry always has a positive
# total; the sentinel of the candidate lists weighs less than any real entry.
_MIN_WEIGHT = 1e-300
_SENTINEL_WEIGHT = 1e-305


def _weights(tau: np.ndarray, eta_b: np.ndarray, alpha: float) -> np.ndarray:
    """The numerator of Eq. 3, τ^α η^β (floored at a tiny positive value)."""
    w = tau * eta_b if alpha == 1 else tau**alpha * eta_b
    return np.maximum(w, _MIN_WEIGHT, out=w)


def _fallback(weights, rows, allowed_groups, group, u) -> np.ndarray:
    """Eq. 3 over every allowed entry, for ants whose candidate list is used up."""
    p = weights.take(rows, axis=0)
    p *= allowed_groups if group is None else allowed_groups[:, group]
    cs = _acc(p, axis=1)
    return np.greater(cs, u * cs[:, -1:]).argmax(axis=1)


def _construct(
    weights: np.ndarray,
    cand: np.ndarray,
    col: _Colony,
    cur: np.ndarray,
    visited: np.ndarray,
    draws: np.ndarray,
) -> np.ndarray:
    """All ants build their tours at once, one Eq. 3 choice per step.

    ``weights`` (R, M) are the Eq. 3 numerators τ^α η^β and ``cand`` (R, c) the candidate
    entries of each row, nearest first; ants start on rows ``cur``; ``visited`` (ants, groups)
    marks the groups already used; ``draws`` (steps, ants, 1) are the uniforms, one per ant and
    step. Each step gathers the (ants, c) candidate weights, masks them with the ants' allowed
    sets and samples by cumulative sum; an ant whose candidates are all used up samples Eq. 3
    over all allowed entries instead. Returns the chosen entries, (steps, ants).

    To keep each step to a dozen numpy calls, every ant k has its own copy of the tables, indexed
    by ``k·R + row``: the flat positions of the candidates' groups in the ants' ``allowed`` array,
    and the table rows the ant moves to. Slot 0 of every row is a sentinel that is always allowed
    and weighs far less than any real candidate, so an ant picks it only when its candidates are
    used up, which is how those ants are found.
    """
    ants, n_groups = visited.shape
    r_rows, width = cand.shape
    group = col.group if col.group is not None else np.arange(weights.shape[1])
    exit_row = col.exit_row if col.exit_row is not None else np.arange(weights.shape[1])
    allowed = np.ones((ants, n_groups + 1))  # the last column is the sentinel's, always 1
    allowed[:, :n_groups] -= visited
    aflat = allowed.reshape(-1)
    aoff = np.arange(ants) * (n_groups + 1)
    row_off = np.arange(ants) * r_rows
    slot_off = np.arange(ants) * (width + 1)
    rows_ix = np.arange(r_rows)[:, None]
    base_w = np.column_stack([np.full(r_rows, _SENTINEL_WEIGHT), weights[rows_ix, cand]])
    cells = np.column_stack([np.full(r_rows, n_groups), group[cand]])
    same = col.group is None and col.exit_row is None
    if same:  # TSP: with one padding row per ant, an ant's cell and its next row coincide
        base_w = np.vstack([base_w, np.zeros((1, width + 1))])
        cells = np.vstack([cells, cells[:1]])
        row_off = aoff
    wtab = np.tile(base_w, (ants, 1))
    gtab = (cells[None] + aoff[:, None, None]).reshape(-1, width + 1)
    if same:
        ntab = gtab
    else:  # the sentinel keeps the ant where it is (the fallback then moves it)
        nxt_rows = np.column_stack([np.arange(r_rows), exit_row[cand]])
        ntab = (nxt_rows[None] + row_off[:, None, None]).reshape(-1, width + 1)
    upper = np.triu(np.ones((width + 1, width + 1)))  # p · upper: row-wise cumulative sums
    moves = np.empty((draws.shape[0], ants), np.intp)  # the table rows the ants move to
    at = cur + row_off
    for s in range(draws.shape[0]):
        cg = gtab.take(at, axis=0)
        pc = wtab.take(at, axis=0)
        pc *= aflat.take(cg)
        cs = np.dot(pc, upper)
        slot = np.greater(cs, draws[s] * cs[:, -1:]).argmax(axis=1)
        stuck = _min(slot) == 0
        slot += slot_off
        if same:
            nxt = used = cg.take(slot, out=moves[s])
        else:
            used = cg.take(slot)  # flat position in ``allowed`` of the chosen group
            nxt = ntab.take(at, axis=0).take(slot, out=moves[s])
        if stuck:
            miss = (slot == slot_off).nonzero()[0]
            rows = at[miss] - row_off[miss]
            u = draws[s][miss]
            e = _fallback(weights, rows, allowed[miss, :n_groups], col.group, u)
            used[miss] = aoff[miss] + group[e]
            nxt[miss] = row_off[miss] + exit_row[e]
        aflat.put(used, 0.0)
        at = nxt
    return _entries_of_moves(moves - row_off, col)


def _entries_of_moves(rows: np.ndarray, col: _Colony) -> np.ndarray:
    """The entries that put the ants on ``rows`` (exit_row is the identity or e ↦ e ^ 1)."""
    if col.exit_row is None:
        return rows
    return col.exit_row[rows]


def _run_colony(col: _Colony, params: AcoParams) -> tuple[np.ndarray, int]:
    """Ant System iterations (Eq. 3–6). Returns the best-so-far entry sequence and, for a closed
    tour, its first entry (the ant's random start point, not repeated in the sequence)."""
    rng = np.random.default_rng(params.seed)
    r_rows, m_entries = col.cost.shape
    ants = params.ants_for(col.n_groups)
    steps = col.n_groups - 1 if col.closed else col.n_groups
    exit_row = col.exit_row if col.exit_row is not None else np.arange(m_entries)

    key = np.where(col.invalid, np.inf, col.cost)
    n_invalid = int(col.invalid.sum(axis=1).max())
    width = m_entries if params.candidates == 0 else min(m_entries, params.candidates + n_invalid)
    cand = np.ascontiguousarray(np.argsort(key, axis=1, kind="stable")[:, :width])
    typical = _typical(col.cost)
    with np.errstate(divide="ignore", over="ignore"):
        eta = typical / np.maximum(key, _REL_EPS * typical)  # Eq. 3: η = 1/d (scale free)
        eta_b = np.minimum(eta**params.beta, _MAX_VISIBILITY)
    # The trail is stored as τ / scale: evaporation (Eq. 4) only shrinks ``scale``, and a factor
    # common to all τ cancels in Eq. 3, so the weights use the stored values directly.
    tau = np.full((r_rows, m_entries), float(ants) * params.deposit)
    scale = 1.0

    ar = np.arange(ants)
    best_len = math.inf
    best_rows = best_picks = np.empty(0, np.intp)
    best_first = -1
    ref = 1.0
    for it in range(params.iterations):
        weights = _weights(tau, eta_b, params.alpha)
        visited = np.zeros((ants, col.n_groups))
        if col.closed:
            first = rng.integers(m_entries, size=ants)
            visited[ar, first if col.group is None else col.group[first]] = 1.0
            cur = exit_row[first]
        else:
            first = np.full(ants, -1)
            cur = np.full(ants, col.start_row, np.intp)
        draws = rng.random((steps, ants, 1)) * _BELOW_ONE
        picks = _construct(weights, cand, col, cur, visited, draws).T  # (ants, steps)
        if col.closed:
            picks = np.column_stack([picks, first])  # the closing edge back to the start
            rows = exit_row[np.column_stack([first, picks[:, :-1]])]
            lengths = col.cost[rows, picks].sum(axis=1)
        else:
            rows = np.column_stack([cur, exit_row[picks[:, :-1]]])
            lengths = col.cost[rows, picks].sum(axis=1) + col.to_end[exit_row[picks[:, -1]]]
        k = int(np.argmin(lengths))
        if it == 0:
            ref = float(lengths[k]) if lengths[k] > 0 else 1.0
        if lengths[k] < best_len:
            best_len = float(lengths[k])
            best_rows, best_picks, best_first = rows[k].copy(), picks[k].copy(), int(first[k])
        # Eq. 4–6: evaporate, then every ant deposits K / L_k (L in units of the reference).
        scale *= 1.0 - params.rho
        if scale < 1e-100:
            tau *= scale
            scale = 1.0
        amount = params.deposit * ref / np.maximum(lengths, 1e-12 * ref) / scale
        _deposit(tau, rows, picks, amount[:, None], col.mirror)
        if params.elitist > 0:
            bonus = params.elitist * params.deposit * ref / max(best_len, 1e-12 * ref) / scale
            _deposit(tau, best_rows, best_picks, bonus, col.mirror)
    if col.closed:
        return best_picks[:-1], best_first
    return best_picks, best_first


def _deposit(tau: np.ndarray, rows, picks, amount, mirror: bool) -> None:
    np.add.at(tau, (rows, picks), amount)
    if mirror:  # (exit r, entry e) and (exit e, entry r) are the same connection
        m_entries = tau.shape[1]
        rows, picks, amount = np.broadcast_arrays(rows, picks, amount)
        ok = rows < m_entries
        np.add.at(tau, (picks[ok], rows[ok]), amount[ok])


def aco_tour(dist: np.ndarray, params: AcoParams | None = None) -> np.ndarray:
    """Closed TSP tour over ``n`` points by the Ant System of §3.5 (Eq. 3–6).

    ``dist`` is an ``(n, n)`` matrix of non-negative costs (symmetric or not; ``inf`` forbids an
    edge; the diagonal is ignored). Each iteration, ``l`` ants start on random points and all take
    their next step at once with the probabilities of Eq. 3 (η = 1/d) over their candidate lists
    (:attr:`AcoParams.candidates`); then the trail evaporates and each ant deposits K/L_k on its
    edges (Eq. 4–6; both directions when ``dist`` is symmetric), plus the optional elitist deposit
    on the best-so-far tour. Returns the best tour found, as a permutation starting at point 0
    (the closing edge back to it is implied). The same ``params.seed`` always gives the same tour.
    """
    params = params or AcoParams()
    d = np.asarray(dist)
    if d.ndim != 2 or d.shape[0] != d.shape[1]:
        raise ValueError(f"aco_tour needs a square distance matrix, got shape {d.shape}")
    n = d.shape[0]
    if n <= 2:
        return np.arange(n, dtype=np.intp)
    d = _check_costs(d, "distance matrix")
    np.fill_diagonal(d, 0.0)
    col = _Colony(
        cost=d,
        invalid=np.eye(n, dtype=bool),
        group=None,
        exit_row=None,
        n_groups=n,
        closed=True,
        start_row=-1,
        to_end=None,
        mirror=bool(np.array_equal(d, d.T)),
    )
    seq, first = _run_colony(col, params)
    tour = np.concatenate([[first], seq]).astype(np.intp)
    return np.roll(tour, -int(np.flatnonzero(tour == 0)[0]))


# --------------------------------------------------------------------------------------------
# Local search on a route of items (entry node, exit node), shared by TSP tours and sweeps


def _polish_route(
    entry: np.ndarray,
    exit_: np.ndarray,
    start: int,
    end: int,
    c: np.ndarray,
    *,
    two: bool = True,
    oropt: bool = True,
    nbrs: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray, int]:
    """2-opt / or-opt on the open route ``start → item 1 → … → item N → end``.

    Item k is entered at node ``entry[k-1]`` and left at ``exit_[k-1]``; the connection cost from
    node a to node b is ``c[a, b]``. Reversing items swaps each one's entry and exit. Every pass
    evaluates all moves of a kind at once (numpy), then applies the best improving moves whose
    spans do not overlap (at most ``_MOVES_PER_PASS``, best first, so the result does not depend
    on anything but the inputs). Returns the new entry/exit arrays and the number of moves.
    """
    y = entry.astype(np.intp).copy()
    x = exit_.astype(np.intp).copy()
    n = y.size
    if n == 0:
        return y, x, 0
    tol = _REL_TOL * _typical(c)
    if oropt and nbrs is None:
        nbrs = _neighbours(c, start, end)
    # 2-opt moves (a, b) need a < b: the others are masked with +inf.
    lower = np.where(np.tri(n + 1, dtype=bool), np.inf, 0.0) if two else None
    moves = 0
    while True:
        found = 0
        if two:
            while f := _two_opt_pass(y, x, start, end, c, tol, lower):
                found += f
        if oropt:
            while f := _or_opt_pass(y, x, start, end, c, tol, nbrs):
                found += f
        moves += found
        if found == 0 or not (two and oropt):
            break
    return y, x, moves


def _route_views(y, x, start, end, c):
    """xv[j] = exit of item j (item 0 = start), yv[j] = entry of item j+1 (item N+1 = end),
    conn[j] = c[xv[j], yv[j]] (connection j), and prefix sums of reversing each connection."""
    xv = np.concatenate([[start], x])
    yv = np.concatenate([y, [end]])
    conn = c[xv, yv]
    rev = c[yv, xv] - conn  # flying connection j backwards (from Y_{j+1} to X_j)
    prefix = np.concatenate([[0.0], np.cumsum(rev)])
    return xv, yv, conn, prefix


def _select(delta: np.ndarray, tol: float) -> np.ndarray:
    """Flat indices of the best improving entries of ``delta``, best first (ties: lowest index)."""
    flat = delta.ravel()
    cand = np.flatnonzero(flat < -tol)
    if cand.size > _MOVES_PER_PASS:
        cand = cand[np.argpartition(flat[cand], _MOVES_PER_PASS - 1)[:_MOVES_PER_PASS]]
    return cand[np.lexsort((cand, flat[cand]))]


def _disjoint(spans: list[tuple[int, int]], lo: int, hi: int) -> bool:
    return all(hi <= a or lo >= b for a, b in spans)


def _two_opt_pass(y, x, start, end, c, tol, lower) -> int:
    """Reverse items a+1..b (0 ≤ a < b ≤ N): connections a and b are replaced by
    X_a → X_b and Y_{a+1} → Y_{b+1}, the connections inside are flown backwards."""
    n = y.size
    xv, yv, conn, prefix = _route_views(y, x, start, end, c)
    delta = (
        c[xv[:, None], xv[None, :]]
        + c[yv[:, None], yv[None, :]]
        - conn[:, None]
        - conn[None, :]
        + prefix[None, : n + 1]
        - prefix[1:, None]
        + lower
    )
    spans: list[tuple[int, int]] = []
    for flat in _select(delta, tol):
        a, b = divmod(int(flat), n + 1)
        if not _disjoint(spans, a, b + 1):
            continue
        spans.append((a, b + 1))
        y[a:b], x[a:b] = x[a:b][::-1].copy(), y[a:b][::-1].copy()
    return len(spans)


def _neighbours(c: np.ndarray, start: int, end: int) -> tuple[np.ndarray, np.ndarray]:
    """For every node v, the ``_NEIGHBOURS`` nodes u with the cheapest c[u, v] (``into``) and w
    with the cheapest c[v, w] (``out_of``): or-opt only inserts next to these."""
    key = np.array(c, dtype=float)
    np.fill_diagonal(key, np.inf)
    if start != end:  # nothing leaves the end point or enters the start point
        key[end, :] = np.inf
        key[:, start] = np.inf
    k = min(_NEIGHBOURS, key.shape[0] - 1)
    out_of = np.argsort(key, axis=1, kind="stable")[:, :k]
    into = np.argsort(key.T, axis=1, kind="stable")[:, :k]
    return into, out_of


def _or_opt_pass(y, x, start, end, c, tol, nbrs) -> int:
    """Move a block of 1–3 consecutive items (items i..j) into connection g, as it is or reversed
    (block order reversed and every item flown the other way). Only connections g one of whose
    new neighbours is in the ``_NEIGHBOURS`` nearest of the block's end are tried."""
    n = y.size
    xv, yv, conn, prefix = _route_views(y, x, start, end, c)
    into, out_of = nbrs
    posx = np.full(c.shape[0], -1)
    posx[xv] = np.arange(n + 1)  # connection leaving each exit node
    posy = np.full(c.shape[0], -1)
    posy[yv] = np.arange(n + 1)  # connection arriving at each entry node
    parts = []
    for length in range(1, min(_MAX_OR_OPT_BLOCK, n - 1) + 1):
        i = np.arange(1, n - length + 2)  # first item of the block
        j = i + length - 1  # last item
        head, tail = yv[i - 1], xv[j]  # Y_i and X_j
        gain = conn[i - 1] + conn[j] - c[xv[i - 1], yv[j]]
        inner = prefix[j] - prefix[i]  # the block's own connections flown backwards
        options = (
            # as it is: X_g → Y_i … X_j → Y_{g+1}
            (0, np.hstack([posx[into[head]], posy[out_of[tail]]]), head, tail, 0.0),
            # reversed: X_g → X_j … Y_i → Y_{g+1}
            (1, np.hstack([posx[into[tail]], posy[out_of[head]]]), tail, head, inner[:, None]),
        )
        for rev, g, first, last, extra in options:
            ok = (g >= 0) & ((g < (i - 1)[:, None]) | (g > j[:, None]))
            g = np.where(ok, g, 0)
            d = c[xv[g], first[:, None]] + c[last[:, None], yv[g]] - conn[g] - gain[:, None]
            d = np.where(ok, d + extra, np.inf)
            parts.append((d.ravel(), np.repeat(i, g.shape[1]), g.ravel(), length, rev))
    if not parts:
        return 0
    delta = np.concatenate([p[0] for p in parts])
    firsts = np.concatenate([p[1] for p in parts])
    gaps = np.concatenate([p[2] for p in parts])
    lengths = np.concatenate([np.full(p[0].size, p[3]) for p in parts])
    reverse = np.concatenate([np.full(p[0].size, p[4]) for p in parts])
    spans: list[tuple[int, int]] = []
    for k in _select(delta, tol):
        i, gap, length, rv = int(firsts[k]), int(gaps[k]), int(lengths[k]), bool(reverse[k])
        j = i + length - 1
        lo, hi = (gap, j + 1) if gap < i - 1 else (i - 1, gap + 1)
        if not _disjoint(spans, lo, hi):
            continue
        spans.append((lo, hi))
        by, bx = y[i - 1 : j].copy(), x[i - 1 : j].copy()
        if rv:
            by, bx = bx[::-1], by[::-1]
        if gap < i - 1:  # items gap+1..i-1 shift right behind the block
            y[gap + length : j], x[gap + length : j] = y[gap : i - 1].copy(), x[gap : i - 1].copy()
            y[gap : gap + length], x[gap : gap + length] = by, bx
        else:  # items j+1..gap shift left in front of the block
            y[i - 1 : gap - length], x[i - 1 : gap - length] = y[j:gap].copy(), x[j:gap].copy()
            y[gap - length : gap], x[gap - length : gap] = by, bx
    return len(spans)


def _polish_closed(tour: np.ndarray, dist: np.ndarray, *, two: bool, oropt: bool) -> np.ndarray:
    """Local search on a closed tour. The open-route engine keeps the first point fixed; a second
    anchor half way round lets or-opt also move blocks through the first point."""
    t = np.asarray(tour, dtype=np.intp)
    n = t.size
    if n < 4:
        return t.copy()
    d = _check_costs(dist, "distance matrix")
    if sorted(t.tolist()) != list(range(d.shape[0])):
        raise ValueError("tour must be a permutation of the points of the distance matrix")
    first = t[0]
    cur = t.copy()
    nbrs = _neighbours(d, 0, 0) if oropt else None
    for round_ in range(2 * n * n + 2):
        s = cur[0]
        body, _, moves = _polish_route(cur[1:], cur[1:], s, s, d, two=two, oropt=oropt, nbrs=nbrs)
        cur = np.roll(np.concatenate([[s], body]), -(n // 2))
        if moves == 0 and round_ > 0:
            break
    return np.roll(cur, -int(np.flatnonzero(cur == first)[0]))


def two_opt(tour: np.ndarray, dist: np.ndarray) -> np.ndarray:
    """2-opt a closed tour to convergence: reverse segments while that shortens the tour.

    Meant for symmetric distances (the 2-opt neighbourhood of a tour); with asymmetric ones the
    gains are still exact (the reversed segment's edges are re-costed) but the neighbourhood is a
    poor one. Each pass evaluates all O(n²) moves with numpy and applies the best non-overlapping
    improving ones; deterministic. Returns the tour starting at the same point as ``tour``.
    """
    return _polish_closed(tour, dist, two=True, oropt=False)


def or_opt(tour: np.ndarray, dist: np.ndarray) -> np.ndarray:
    """Or-opt a closed tour to convergence: move runs of 1–3 consecutive points (as they are or
    reversed) to another place of the tour while that shortens it. Same conventions as
    :func:`two_opt` (meant for symmetric distances, exact gains, deterministic)."""
    return _polish_closed(tour, dist, two=False, oropt=True)


def polish_tour(tour: np.ndarray, dist: np.ndarray) -> np.ndarray:
    """:func:`two_opt` and :func:`or_opt` alternated until neither improves the tour."""
    return _polish_closed(tour, dist, two=True, oropt=True)


# --------------------------------------------------------------------------------------------
# Sweeps


def _euclidean(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.sqrt(((a - b) ** 2).sum(axis=-1))


def _sweep_nodes(ends, start, end) -> np.ndarray:
    e = np.asarray(ends, float)
    if e.ndim != 3 or e.shape[1] != 2 or e.shape[2] not in (2, 3):
        raise ValueError(f"sweep ends must have shape (N, 2, 2) or (N, 2, 3), got {e.shape}")
    dim = e.shape[2]
    s = np.asarray(start, float).reshape(-1)
    q = np.asarray(end, float).reshape(-1)
    if s.shape != (dim,) or q.shape != (dim,):
        raise ValueError(f"start and end must be points of dimension {dim} like the sweep ends")
    nodes = np.vstack([e.reshape(-1, dim), s, q])
    if not np.isfinite(nodes).all():
        raise ValueError("sweep ends, start and end must be finite")
    return nodes


def _sweep_costs(ends, start, end, cost: CostFn | None) -> np.ndarray:
    """(2N+2, 2N+2) connection costs between the nodes 0..2N-1 (end b of sweep i is node 2i+b),
    2N = start and 2N+1 = end. Only exits (ends, start) → entries (ends, end) are evaluated; the
    other entries are 0 and never used."""
    nodes = _sweep_nodes(ends, start, end)
    m = nodes.shape[0]
    n_ends = m - 2
    src = np.r_[0:n_ends, n_ends]
    dst = np.r_[0:n_ends, n_ends + 1]
    ii, jj = np.meshgrid(src, dst, indexing="ij")
    fn = cost or _euclidean
    values = np.asarray(fn(nodes[ii.ravel()], nodes[jj.ravel()]), dtype=float)
    if values.shape != (ii.size,):
        raise ValueError(f"cost must return one length per pair, shape ({ii.size},)")
    c = np.zeros((m, m))
    c[ii, jj] = _check_costs(values, "connection cost").reshape(ii.shape)
    return c


def _order_from_entries(entries: np.ndarray) -> list[tuple[int, bool]]:
    return [(int(e) // 2, bool(e % 2)) for e in entries]


def _entries_from_order(order: list[tuple[int, bool]], n: int) -> np.ndarray:
    idx = [i for i, _ in order]
    if sorted(idx) != list(range(n)):
        raise ValueError("order must fly every sweep exactly once")
    return np.array([2 * i + int(flip) for i, flip in order], dtype=np.intp)


def sweep_connection_length(
    order: list[tuple[int, bool]],
    ends: np.ndarray,
    start: np.ndarray,
    end: np.ndarray,
    *,
    cost: CostFn | None = None,
) -> float:
    """Total connection length of flying the sweeps in ``order`` from ``start`` to ``end``
    (start → first sweep, between sweeps, last sweep → end; the sweeps themselves excluded)."""
    c = _sweep_costs(ends, start, end, cost)
    n = c.shape[0] // 2 - 1
    entries = _entries_from_order(order, n)
    xv = np.concatenate([[2 * n], entries ^ 1])
    yv = np.concatenate([entries, [2 * n + 1]])
    return float(c[xv, yv].sum())


def _sweep_colony(c: np.ndarray) -> _Colony:
    n_ends = c.shape[0] - 2
    ends_ix = np.arange(n_ends, dtype=np.intp)
    block = c[:n_ends, :n_ends]
    invalid = np.zeros((n_ends + 1, n_ends), bool)
    invalid[ends_ix, ends_ix] = invalid[ends_ix, ends_ix ^ 1] = True  # the sweep just flown
    return _Colony(
        cost=c[: n_ends + 1, :n_ends],
        invalid=invalid,
        group=ends_ix // 2,
        exit_row=ends_ix ^ 1,
        n_groups=n_ends // 2,
        closed=False,
        start_row=n_ends,
        to_end=c[: n_ends + 1, n_ends + 1],
        mirror=bool(np.array_equal(block, block.T)),
    )


def _polish_entries(entries: np.ndarray, c: np.ndarray) -> np.ndarray:
    n_ends = c.shape[0] - 2
    y, _, _ = _polish_route(entries, entries ^ 1, n_ends, n_ends + 1, c)
    return y


def greedy_sweeps(
    ends: np.ndarray, start: np.ndarray, end: np.ndarray, *, cost: CostFn | None = None
) -> list[tuple[int, bool]]:
    """Nearest-neighbour sweep order: from ``start``, always to the nearest end of an unflown
    sweep (ties: lowest sweep, then end 0)."""
    c = _sweep_costs(ends, start, end, cost)
    n_ends = c.shape[0] - 2
    free = np.ones(n_ends, bool)
    cur = n_ends
    entries = []
    for _ in range(n_ends // 2):
        e = int(np.argmin(np.where(free, c[cur, :n_ends], np.inf)))
        entries.append(e)
        free[[e, e ^ 1]] = False
        cur = e ^ 1
    return _order_from_entries(np.array(entries, dtype=np.intp))


def polish_sweeps(
    order: list[tuple[int, bool]],
    ends: np.ndarray,
    start: np.ndarray,
    end: np.ndarray,
    *,
    cost: CostFn | None = None,
) -> list[tuple[int, bool]]:
    """Sweep-aware 2-opt and or-opt of a sweep order, to convergence (deterministic).

    2-opt reverses a run of consecutive sweeps, which also flips each one's direction; a run of
    one sweep is a single flip. Or-opt moves a run of 1–3 sweeps elsewhere, as it is or reversed.
    Start and end stay fixed. Gains are exact for asymmetric ``cost`` too.
    """
    c = _sweep_costs(ends, start, end, cost)
    entries = _entries_from_order(order, c.shape[0] // 2 - 1)
    return _order_from_entries(_polish_entries(entries, c))


def order_sweeps(
    ends: np.ndarray,
    start: np.ndarray,
    end: np.ndarray,
    params: AcoParams | None = None,
    *,
    cost: CostFn | None = None,
    polish: bool = True,
) -> list[tuple[int, bool]]:
    """Visiting sequence of the sweeps (paper §3.5): which sweep next and from which end.

    ``ends`` is ``(N, 2, 2)`` or ``(N, 2, 3)``: sweep i runs between ``ends[i, 0]`` and
    ``ends[i, 1]``. The route starts at ``start`` (home p), flies every sweep exactly once from
    either end and finishes at ``end`` (q). Returns ``[(i, reversed), …]`` in flight order, where
    ``reversed`` means sweep i is flown from ``ends[i, 1]`` to ``ends[i, 0]``.

    The ACO of Eq. 3–6 runs over the 2N sweep ends: an ant at the exit end of a sweep (or at p)
    chooses the entry end of an unvisited sweep with the probability of Eq. 3, η = 1/connection
    cost, and then leaves from that sweep's other end; pheromone is laid on (exit end, entry end)
    pairs. All ants start at p; the route length L_k of Eq. 6 counts the connections only, p → …
    → q. ``cost(exits (M, dim), entries (M, dim)) -> (M,)`` replaces the Euclidean connection
    length (e.g. obstacle-aware lengths; ``inf`` or a huge value forbids a connection). With
    ``polish`` the ants' best route is finished with :func:`polish_sweeps`.
    """
    params = params or AcoParams()
    c = _sweep_costs(ends, start, end, cost)
    n = c.shape[0] // 2 - 1
    if n == 0:
        return []
    entries, _ = _run_colony(_sweep_colony(c), params)
    if polish:
        entries = _polish_entries(entries, c)
    return _order_from_entries(entries)


# --------------------------------------------------------------------------------------------
# Fixed-wing gap pattern


def zamboni_gap(turn_radius: float, spacing: float) -> int:
    """The gap g (in sweep spacings) a fixed-wing needs between consecutive sweeps: a U-turn of
    radius R spans 2R, so g = ceil(2R / spacing), at least 1."""
    if spacing <= 0:
        raise ValueError("sweep spacing must be > 0")
    return max(1, math.ceil(2.0 * turn_radius / spacing - 1e-9))


def _zamboni_block(base: int, size: int) -> list[int]:
    """One block of the pattern over sweeps base..base+size-1.

    Odd size 2k−1: 0, k, 1, k+1, …, k−2, 2k−2, k−1 (steps +k, −(k−1)); ends at k−1.
    Even size 2k: k, 0, k+1, 1, …, 2k−1, k−1 (steps −k, +(k+1)); ends at k−1.
    """
    if size % 2:
        k = (size + 1) // 2
        low, high = list(range(k)), list(range(k, size))
        seq = [v for pair in zip(low, high) for v in pair] + [k - 1]
    else:
        k = size // 2
        seq = [v for pair in zip(range(k, size), range(k)) for v in pair]
    return [base + v for v in seq]


def zamboni_order(n: int, gap: int) -> list[int]:
    """Back-and-forth/Zamboni order of ``n`` parallel sweeps (indices in band order) in which
    consecutive sweeps are at least ``gap`` spacings apart (paper §3.6, Fig. 7b: fixed-wing
    turns), every sweep once; the direction simply alternates from sweep to sweep.

    The sweeps are cut into consecutive blocks of about 2g+1 sweeps, each flown as a small
    Zamboni (interleaving its lower and upper half). A block of 2k−1 sweeps is flown
    0, k, 1, k+1, …, 2k−2, k−1 and one of 2k sweeps k, 0, k+1, 1, …, 2k−1, k−1, so every turn
    inside spans k or k±1 spacings; each block ends in its middle, ≥ g + 1 spacings below the
    next block's first sweep. With q = ⌊n/(2g+1)⌋ blocks of 2g+1 (the first one even-sized when
    the parity requires it, the remainder spread two sweeps at a time), every turn spans g or
    g + 1 spacings in the standard blocks and at most about 2g + 2 overall, e.g. g = 2:
    0, 3, 1, 4, 2, 5, 8, 6, 9, 7, …

    For n ≥ 2g every consecutive pair is ≥ g apart. For n < 2g that is impossible (a middle
    sweep has no partner g away); the same interleaving then keeps the turns as wide as the
    field allows. ``gap`` ≤ 1 gives the plain serpentine 0, 1, …, n−1.
    """
    if n < 0:
        raise ValueError("the number of sweeps must be >= 0")
    if gap <= 1 or n <= 2:
        return list(range(n))
    unit = 2 * gap + 1
    blocks = max(1, n // unit)
    if n < unit:
        sizes = [n]
    else:
        sizes = [unit] * blocks
        extra = n - unit * blocks
        if extra % 2:
            sizes[0] -= 1  # the first block even-sized (2g): its entry sweep is in its middle
            extra += 1
        for k in range(extra // 2):
            sizes[k % blocks] += 2
    order: list[int] = []
    base = 0
    for size in sizes:
        order.extend(_zamboni_block(base, size))
        base += size
    return order
