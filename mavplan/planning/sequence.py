"""Visiting sequence of the footprints' sweeps (paper §3.5, Eq. 3–6) and the fixed-wing gap
pattern (§3.6, Fig. 7b).

The paper orders the sweeps by solving a travelling salesman problem over their endpoints with ant
colony optimisation (ACO, the Ant System): ``l`` ants build tours point by point, choosing the
next point with the probability of Eq. 3 (pheromone ``τ^α`` times visibility ``η^β``, η = 1/d);
after every iteration the pheromone evaporates and each ant deposits ``K/L_k`` on the edges it used
(Eq. 4–6). Here:

* :func:`aco_tour` is that algorithm for a plain closed TSP over an ``(n, n)`` distance matrix.
  All ants step simultaneously: each step gathers an ``(ants, c)`` matrix of Eq. 3 weights (the
  ants' candidate lists, masked by what each ant has visited) and samples it with cumulative sums
  and one uniform per ant, so an iteration is ``n`` numpy steps whatever the number of ants.
* :func:`order_sweeps` is the problem the planner actually has: every sweep flown exactly once,
  from either end, on an open route from home ``p`` to the end point ``q``. An ant standing at the
  exit end of a sweep chooses the *entry end* of an unvisited sweep and leaves from that sweep's
  other end; pheromone lives on (exit end, entry end) pairs and only the connections are counted
  (sweep lengths are the same whatever the order).
* :func:`two_opt`, :func:`or_opt`, :func:`polish_tour` (closed tours) and :func:`polish_sweeps`
  (sweep routes) are deterministic local searches that polish the ants' best tour. They share one
  engine on an open route of *items* that have an entry and an exit node (a TSP city is an item
  whose entry is its exit): reversing a run of items also swaps each item's entry and exit (flies
  each sweep the other way), and the move gains are exact for asymmetric costs too. Routes of
  more than 300 items (large maps: 1000+ sweeps) are 2-opted over neighbour lists (only moves
  that join a node to one of its 24 nearest, O(N k) per pass instead of O(N²)): on 1000–1200
  sweeps of the 2 km random city that polish is 5–8× faster and its routes are as short as the
  all-moves 2-opt's (within ±2 % of the connections, < 0.2 % of the flight path).
* Sweep problems of more than ``_SPARSE_SWEEPS`` (500) sweeps are solved without any
  (2N+2)² array (:class:`_LazyCosts`, :func:`_run_sparse_colony`): a dense matrix of the densest
  2 km map (1776 sweeps) is 100 MB, and with the invalid mask, the pheromone and the partitions
  of full rows the stage was bound by memory bandwidth; at 25 km² (6400 sweeps) the process
  peaked at 6.7 GB. Instead the costs are computed on demand from the node coordinates (or the
  user's cost on the pairs needed), candidate and neighbour lists from a bucket grid, and the
  pheromone lives on the candidate edges (plus the few others the ants deposit on): memory
  O(N k). On that map the stage took
  0.72–0.85× the time (same process, best of 3), its call raised the peak RSS by 53 MB instead
  of 320 MB, and the route's connections were 0.35 % shorter; 6000 random sweeps in a 5 km
  square take 9 s with a 200 MB peak instead of 25 s and 3.5 GB.
* :func:`zamboni_order` is the fixed-wing back-and-forth/Zamboni pattern: consecutive sweeps at
  least ``g`` spacings apart so that every turn is wide enough for the turn radius.

Measured with ``benchmarks/aco_tsp.py`` (random cities in a 1 km square, defaults: 20 ants, 60
iterations; shared 2-vCPU VM): ACO takes 0.1 s for 50 points, 0.2 s for 100, 0.4 s for 200 and
0.6–0.75 s for 400 (sweep problems of N sweeps about 1.5× that: the ants choose among 2N ends).
Unpolished ACO tours are within 1–4 % of 2-opt from the nearest-neighbour tour up to 200 points
and 10 % at 400; polished, they are 2–3 % shorter than 2-opt(NN).

Everything is a plain function of its arguments; the only randomness is a ``numpy`` Generator
seeded from :attr:`AcoParams.seed`, created per call, so the same inputs give the same tour.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

# Cost of a connection from exit points (M, dim) to entry points (M, dim) -> (M,) lengths.
CostFn = Callable[[np.ndarray, np.ndarray], np.ndarray]

# Polishing tries at most this many improving moves per pass (best first; 4× for 2-opt with
# symmetric costs, where stale moves are re-evaluated instead of skipped).
_MOVES_PER_PASS = 64
# A long-route 2-opt reversal of at most this many items marks all their nodes for the next
# don't-look pass (see _apply_by_ends).
_MARK_RUN = 128
# Improvements smaller than this fraction of the typical connection cost are noise.
_REL_TOL = 1e-9
# Visibility η = 1/d uses max(d, this × typical cost) so coincident points get a finite weight.
_REL_EPS = 1e-9
_MAX_OR_OPT_BLOCK = 3
# Or-opt inserts a block only next to one of this many nearest neighbours of its ends.
_NEIGHBOURS = 12
# Routes of more items than this are 2-opted over neighbour lists only (see _sparse_two_opt_pass).
_DENSE_TWO_OPT = 300
_TWO_OPT_NEIGHBOURS = 24


@dataclass(frozen=True)
class AcoParams:
    """Ant colony parameters (paper §3.5, Eq. 3–6).

    * ``alpha`` — α in Eq. 3, the weight of the pheromone trail τ.
    * ``beta`` — β in Eq. 3, the weight of the visibility η = 1/d. β = 5 makes the ants follow
      near points strongly: on random 100/200-city instances (8 each) its unpolished tours were
      2.6 %/5.7 % longer than 2-opt(NN), against 5.2 %/13.9 % for β = 2 and 2.5 %/10.1 % for
      β = 3; after polishing all are within 1 %.
    * ``rho`` — ρ in Eq. 4, the evaporation rate: τ ← (1 − ρ) τ + Δτ. (ρ = 0.3 was about 1 %
      better unpolished on the same instances, and equal after polishing.)
    * ``deposit`` — K in Eq. 6: each ant k adds K/L_k to the edges it used. It is scale free: L_k
      is measured in units of a reference length (the best ant tour of the first iteration), so
      K/L_k ≈ K whatever the units of the distances. The initial trail is τ₀ = l · K (the Ant
      System's τ₀ = l / C_nn in the same units).
    * ``ants`` — l, the number of ants; ``None`` means min(20, n) for n points (or sweeps).
    * ``iterations`` — n_itr, the number of colony iterations.
    * ``elitist`` — e, elitist ants (Dorigo's elitist Ant System, not in the paper): after
      Eq. 4–6 the best-so-far tour also gets e · K/L_best. ``None`` means e = l; 0 is the paper's
      rule exactly. Measured (same instances): e = l shortens unpolished tours by 1–2 %
      (2.6 %/5.7 % over 2-opt(NN) against 3.6 %/7.6 % with e = 0) and is neutral (±1 %) after
      polishing, so it is on by default.
    * ``candidates`` — candidate list length (not in the paper; the standard ACO speed-up of
      Dorigo & Stützle): an ant applies Eq. 3 to the ``candidates`` nearest points (sweeps: the
      ends of about that many sweeps) of where it stands that it has not visited, and to all the
      allowed points only when those are used up. With β = 5 the farther points carry a
      negligible share of Eq. 3 (the tours were as good as with 0), and a step costs O(c) instead
      of O(n). 0 means all allowed points always: the paper's Eq. 3 exactly.
    * ``seed`` — seed of the ``numpy`` Generator (start points and Eq. 3 draws): the same seed
      always gives the same tour.
    """

    alpha: float = 1.0
    beta: float = 5.0
    rho: float = 0.1
    deposit: float = 1.0
    ants: int | None = None
    iterations: int = 60
    elitist: float | None = None
    candidates: int = 24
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
        if self.elitist is not None and not self.elitist >= 0:
            raise ValueError("ACO elitist weight must be >= 0")
        if self.candidates < 0:
            raise ValueError("ACO candidate list size must be >= 0 (0: all points)")

    def ants_for(self, n: int) -> int:
        """The number of ants l used for a problem with ``n`` points (or sweeps)."""
        return self.ants if self.ants is not None else max(1, min(20, n))

    def elitist_for(self, ants: int) -> float:
        """The elitist weight e used with ``ants`` ants."""
        return float(ants) if self.elitist is None else float(self.elitist)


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
    """Median positive cost: the scale of tolerances (robust to forbidding penalties). Large
    matrices (over 2²⁰ entries) use a regular subsample of about 2¹⁸ of them: a scale, not an
    exact statistic, so the median of a strided grid is as good and 10× cheaper."""
    if c.ndim == 2 and c.size > 2**20:
        step = math.ceil(math.sqrt(c.size / 2**18))
        c = c[::step, ::step]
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
    """One ACO problem: ants stand on *rows* (exit states) and choose *entries* (columns).

    ``cost[r, e]`` is the connection cost from row r to entry e and ``invalid[r, e]`` marks
    entries never allowed from row r. A TSP (``paired`` false) has one row and one entry per
    point. Sweeps (``paired``) have the entries 2i, 2i+1 (the ends of sweep i) and the rows
    0..2N−1 (standing at that end) plus row 2N (the start point): entering e uses up both ends of
    its sweep and leaves the ant on row e ^ 1, the sweep's other end.
    """

    cost: np.ndarray
    invalid: np.ndarray
    paired: bool
    closed: bool  # TSP: ants start on a random entry and return to it
    start_row: int  # open route: the row every ant starts from
    to_end: np.ndarray | None  # open route: (R,) cost from a row to the end point
    mirror: bool  # symmetric costs: deposit on (r, e) and (e, r)

    @property
    def n_items(self) -> int:
        """Points or sweeps."""
        m = self.cost.shape[1]
        return m // 2 if self.paired else m

    def exit_row(self, entries: np.ndarray) -> np.ndarray:
        return entries ^ 1 if self.paired else entries


# Eq. 3 weights are floored here so that an ant with an allowed entry always has a positive
# total; the sentinel of the candidate lists weighs less than any real entry.
_MIN_WEIGHT = 1e-300
_SENTINEL_WEIGHT = 1e-305


def _weights(tau: np.ndarray, eta_b: np.ndarray, alpha: float) -> np.ndarray:
    """The numerator of Eq. 3, τ^α η^β (floored at a tiny positive value)."""
    w = tau * eta_b if alpha == 1 else tau**alpha * eta_b
    return np.maximum(w, _MIN_WEIGHT, out=w)


def _fallback(trail, row: int, allowed: np.ndarray, u: float) -> int:
    """Eq. 3 over every allowed entry (``allowed`` (M,) is 1 or 0), for an ant whose candidate
    list is used up."""
    tau, eta_b_row, alpha = trail
    p = _weights(tau[row], eta_b_row(row), alpha)
    p *= allowed
    cs = _acc(p)
    return int(cs.searchsorted(u * cs[-1], side="right"))


@dataclass(frozen=True)
class _Tables:
    """The candidate lists laid out so that a step of all ants is a dozen numpy calls.

    Every ant k owns a block of ``block`` cells of the flat ``allowed`` array, starting at
    ``offset[k]``: cell e is 1 while entry e is allowed, the last cell is the sentinel's (always
    1). ``cells`` has one row per ant and row, ``offset[k] + r``, holding the cells of row r's
    candidates; the row an ant moves to has the same number as the cell it chose (a TSP) or that
    number ^ 1 (sweeps, as the block is even). Slot 0 of every row is the sentinel, lighter than
    any real entry: an ant picks it only when its candidates are used up.
    """

    cand: np.ndarray  # (R, c) candidate entries of each row, nearest first
    eta_b: np.ndarray  # (R, c) their η^β
    block: int
    cells: np.ndarray  # (ants · block, c + 1)
    offset: np.ndarray  # (ants,)
    slot_off: np.ndarray  # (ants,) ant k's offset in a flattened (ants, c + 1) gather


def _tables(
    cand: np.ndarray, eta_b: np.ndarray, m_entries: int, paired: bool, ants: int
) -> _Tables:
    """Tables for the candidate lists ``cand`` (R, c) with Eq. 3 visibilities ``eta_b`` (R, c)
    over ``m_entries`` entries (the dense and the sparse colony alike)."""
    r_rows, width = cand.shape
    block = m_entries + 2 if paired else m_entries + 1  # ≥ rows; even when paired
    sentinel = block - 1
    offset = np.arange(ants) * block
    cells = np.full((block, width + 1), sentinel)  # rows past R only ever hold the sentinel
    cells[:r_rows, 1:] = cand
    return _Tables(
        cand=cand,
        eta_b=eta_b,
        block=block,
        cells=(cells[None] + offset[:, None, None]).reshape(-1, width + 1),
        offset=offset,
        slot_off=np.arange(ants) * (width + 1),
    )


def _construct(
    tab: _Tables,
    tau_cand: np.ndarray,
    alpha: float,
    fallback: Callable[[int, np.ndarray, float], int],
    paired: bool,
    m_entries: int,
    cur: np.ndarray,
    first: np.ndarray | None,
    steps: int,
    draws: np.ndarray,
    picked: np.ndarray | None = None,
) -> np.ndarray:
    """All ants build their tours at once, one Eq. 3 choice per step.

    ``tau_cand`` (R, c) is the trail τ on the candidate edges (with ``tab.eta_b`` the Eq. 3
    numerators); the ants start on rows ``cur``, having used up the entries ``first`` (a TSP:
    the start point); ``draws`` (steps, ants, 1) are the uniforms, one per ant and step. Each
    step gathers the (ants, c) weights of the ants' candidate lists, masks them with the allowed
    cells and samples by cumulative sum; an ant whose candidates are all used up calls
    ``fallback(row, allowed (M,), u)``, Eq. 3 over all its allowed entries. Returns the chosen
    entries, (steps, ants); ``picked`` (steps, ants), if given, receives the slot of each choice
    (1 + its index in the candidate list, 0 for a fallback): the sparse colony deposits there
    without looking the edges up.
    """
    ants = cur.size
    width = tab.cand.shape[1]
    wtab = np.zeros((tab.block, width + 1))
    wtab[:, 0] = _SENTINEL_WEIGHT
    wtab[: tab.cand.shape[0], 1:] = _weights(tau_cand, tab.eta_b, alpha)
    allowed = np.ones(ants * tab.block)
    cells, offset, slot_off = tab.cells, tab.offset, tab.slot_off
    if first is not None:
        allowed[offset + first] = 0.0
    moves = np.empty((steps, ants), np.intp)  # the table rows the ants move to
    at = cur + offset
    for s in range(steps):
        cg = cells.take(at, axis=0)
        pc = wtab.take(cur, axis=0)
        pc *= allowed.take(cg)
        cs = _acc(pc, axis=1)
        if picked is None:
            slot = np.greater(cs, draws[s] * cs[:, -1:]).argmax(axis=1)
            stuck = _min(slot) == 0
            slot += slot_off
        else:  # the same, the slots kept
            chosen = np.greater(cs, draws[s] * cs[:, -1:]).argmax(axis=1, out=picked[s])
            stuck = _min(chosen) == 0
            slot = np.add(chosen, slot_off)
        if paired:
            used = cg.take(slot)  # the cell of the chosen entry
            nxt = np.bitwise_xor(used, 1, out=moves[s])  # the sweep's other end
        else:
            nxt = used = cg.take(slot, out=moves[s])
        if stuck:  # usually a single ant: plain indexing is cheaper than fancy indexing
            for k in (slot == slot_off).nonzero()[0].tolist():
                base = int(offset[k])
                ok = allowed[base : base + m_entries]
                e = fallback(int(cur[k]), ok, float(draws[s, k, 0]))
                used[k] = base + e
                nxt[k] = base + (e ^ 1 if paired else e)
        allowed.put(used, 0.0)
        if paired:
            allowed.put(nxt, 0.0)
        at = nxt
        cur = nxt - offset
    moves -= offset
    return moves ^ 1 if paired else moves


def _run_colony(col: _Colony, params: AcoParams) -> tuple[np.ndarray, int]:
    """Ant System iterations (Eq. 3–6). Returns the best-so-far entry sequence and, for a closed
    tour, its first entry (the ant's random start point, not repeated in the sequence)."""
    rng = np.random.default_rng(params.seed)
    r_rows, m_entries = col.cost.shape
    n_items = col.n_items
    ants = params.ants_for(n_items)
    steps = n_items - 1 if col.closed else n_items

    def key_rows(rows: slice | int) -> np.ndarray:
        # Connection costs with the entries never allowed from each row set to +inf (a copy).
        return np.where(col.invalid[rows], np.inf, col.cost[rows])

    n_invalid = int(col.invalid.sum(axis=1).max())
    width = (2 if col.paired else 1) * params.candidates + n_invalid  # a sweep has two entries
    width = m_entries if params.candidates == 0 else min(m_entries, width)
    cand = np.ascontiguousarray(_smallest_rows(key_rows, r_rows, width))
    typical = _typical(col.cost)

    def visibility(values: np.ndarray) -> np.ndarray:
        # Eq. 3: η = 1/d (scale free), raised to β; only where an ant looks (its candidate list,
        # or one row when the list is used up), not over all (2N)² pairs.
        with np.errstate(divide="ignore", over="ignore"):
            eta = typical / np.maximum(values, _REL_EPS * typical)
            return np.minimum(eta**params.beta, _MAX_VISIBILITY)

    def eta_b_row(row: int) -> np.ndarray:
        return visibility(key_rows(row))

    # The trail is stored as τ / scale: evaporation (Eq. 4) only shrinks ``scale``, and a factor
    # common to all τ cancels in Eq. 3, so the weights use the stored values directly.
    tau = np.full((r_rows, m_entries), float(ants) * params.deposit)
    scale = 1.0

    flat = cand + np.arange(r_rows)[:, None] * m_entries  # candidate cells of the (R, M) arrays
    eta_b = visibility(
        np.where(col.invalid.reshape(-1).take(flat), np.inf, col.cost.reshape(-1).take(flat))
    )
    tab = _tables(cand, eta_b, m_entries, col.paired, ants)
    elite = params.elitist_for(ants)
    best_len = math.inf
    best_rows = best_picks = np.empty(0, np.intp)
    best_first = -1
    ref = 1.0
    for it in range(params.iterations):
        if col.closed:
            first = rng.integers(m_entries, size=ants)
            cur = col.exit_row(first)
        else:
            first = np.full(ants, -1)
            cur = np.full(ants, col.start_row, np.intp)
        draws = rng.random((steps, ants, 1)) * _BELOW_ONE
        trail = (tau, eta_b_row, params.alpha)

        def fallback(row: int, ok: np.ndarray, u: float, trail=trail) -> int:
            return _fallback(trail, row, ok, u)

        picks = _construct(
            tab,
            tau.reshape(-1).take(flat),
            params.alpha,
            fallback,
            col.paired,
            m_entries,
            cur,
            first if col.closed else None,
            steps,
            draws,
        ).T
        if col.closed:
            picks = np.column_stack([picks, first])  # the closing edge back to the start
            rows = col.exit_row(np.column_stack([first, picks[:, :-1]]))
            lengths = col.cost[rows, picks].sum(axis=1)
        else:
            rows = np.column_stack([cur, col.exit_row(picks[:, :-1])])
            lengths = col.cost[rows, picks].sum(axis=1) + col.to_end[col.exit_row(picks[:, -1])]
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
        if elite > 0:
            bonus = elite * params.deposit * ref / max(best_len, 1e-12 * ref) / scale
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
        paired=False,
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
    symmetric: bool | None = None,
) -> tuple[np.ndarray, np.ndarray, int]:
    """2-opt / or-opt on the open route ``start → item 1 → … → item N → end``.

    Item k is entered at node ``entry[k-1]`` and left at ``exit_[k-1]``; the connection cost from
    node a to node b is ``c[a, b]``. Reversing items swaps each one's entry and exit. Every pass
    evaluates all moves of a kind at once (numpy), then applies the best improving ones in turn,
    best first, skipping those that an earlier move of the pass made stale; the result depends on
    nothing but the inputs. Returns the new entry/exit arrays and the number of moves.
    """
    y = entry.astype(np.intp).copy()
    x = exit_.astype(np.intp).copy()
    n = y.size
    if n == 0:
        return y, x, 0
    lazy = isinstance(c, _LazyCosts)
    tol = _REL_TOL * (c.typical if lazy else _typical(c))
    # Connections inside a route never touch the start or end node: only the rest must be.
    m = c.shape[0]
    if symmetric is not None:  # known to the caller
        pass
    elif lazy:
        symmetric = c.symmetric
    elif {start, end} == {m - 2, m - 1}:  # sweeps: a view, no copies of a large matrix
        block = c[: m - 2, : m - 2]
        symmetric = bool(np.array_equal(block, block.T))
    else:
        inner = np.setdiff1d(np.arange(m), [start, end])
        symmetric = bool(np.array_equal(c[np.ix_(inner, inner)], c[np.ix_(inner, inner)].T))
    # Costs on demand have no rows to gather all O(N²) moves from: neighbour-list 2-opt only.
    sparse = two and (n > _DENSE_TWO_OPT or lazy)
    if (oropt or sparse) and nbrs is None:
        if lazy:
            nbrs = c.neighbours()
        elif sparse:
            nbrs = _neighbours(c, start, end, _TWO_OPT_NEIGHBOURS, symmetric)
        else:
            nbrs = _neighbours(c, start, end)
    # 2-opt moves (a, b) need a < b: the others are masked with +inf.
    lower = np.where(np.tri(n + 1, dtype=bool), np.inf, 0.0) if two and not sparse else None
    moves = 0
    while True:
        found = 0
        if two:
            if sparse:
                found += _sparse_two_opt(y, x, start, end, c, tol, nbrs, symmetric)
            else:
                while f := _two_opt_pass(y, x, start, end, c, tol, lower, symmetric):
                    found += f
        if oropt:
            if sparse and symmetric:  # see _or_opt_live
                found += _or_opt_live_converged(y, x, start, end, c, tol, nbrs)
            else:
                while f := _or_opt_pass(y, x, start, end, c, tol, nbrs):
                    found += f
        moves += found
        if found == 0 or not (two and oropt):
            break
    return y, x, moves


def _euclid(
    p: list[np.ndarray], i: np.ndarray | None, q: list[np.ndarray], j: np.ndarray | None
) -> np.ndarray:
    """|p[i] − q[j]| of coordinate arrays (one per axis; an index of None takes the array as
    it is): the squares summed in axis order. The one Euclidean cost of the module
    (:meth:`_LazyCosts._raw` and the polish's move gains), so they agree to the bit."""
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


def _route_views(y, x, start, end, c):
    """xv[j] = exit of item j (item 0 = start), yv[j] = entry of item j+1 (item N+1 = end),
    conn[j] = c[xv[j], yv[j]] (connection j), and prefix sums of reversing each connection."""
    xv = np.concatenate([[start], x])
    yv = np.concatenate([y, [end]])
    if isinstance(c, _LazyCosts) and c.cost_fn is None and y.size:
        # Euclidean: c[xv, yv] has no start/end zero (the start is no entry, the end no exit),
        # and every connection but the first and last costs the same both ways to the bit (the
        # same squares): its reversal adds exactly 0, so the prefix sums are those of two terms.
        conn = _euclid(c.coords_at(xv), None, c.coords_at(yv), None)
        prefix = np.empty(len(conn) + 1)
        prefix[0] = 0.0
        prefix[1:-1] = c[yv[0], xv[0]] - conn[0]
        prefix[-1] = prefix[-2] + (c[yv[-1], xv[-1]] - conn[-1])
        return xv, yv, conn, prefix
    conn = c[xv, yv]
    rev = c[yv, xv] - conn  # flying connection j backwards (from Y_{j+1} to X_j)
    prefix = np.concatenate([[0.0], np.cumsum(rev)])
    return xv, yv, conn, prefix


def _select(delta: np.ndarray, tol: float, most: int = _MOVES_PER_PASS) -> np.ndarray:
    """Flat indices of the ``most`` best improving entries of ``delta``, best first (ties: lowest
    index)."""
    flat = delta.ravel()
    cand = np.flatnonzero(flat < -tol)
    if cand.size > most:
        cand = cand[np.argpartition(flat[cand], most - 1)[:most]]
    return cand[np.lexsort((cand, flat[cand]))]


def _disjoint(spans: list[tuple[int, int]], lo: int, hi: int) -> bool:
    return all(hi <= a or lo >= b for a, b in spans)


def _two_opt_pass(y, x, start, end, c, tol, lower, symmetric) -> int:
    """Reverse items a+1..b (0 ≤ a < b ≤ N): connections a and b are replaced by
    X_a → X_b and Y_{a+1} → Y_{b+1}, the connections inside are flown backwards.

    All moves are evaluated at once; then the best ones are applied in turn. With symmetric
    costs a move's gain depends on its four end nodes only, so each is re-evaluated on the current
    route just before it is applied; otherwise only moves disjoint from those applied are.
    """
    n = y.size
    xv, yv, conn, prefix = _route_views(y, x, start, end, c)
    delta = (
        c.take(xv, axis=0).take(xv, axis=1)
        + c.take(yv, axis=0).take(yv, axis=1)
        - conn[:, None]
        - conn[None, :]
        + prefix[None, : n + 1]
        - prefix[1:, None]
        + lower
    )
    spans: list[tuple[int, int]] = []
    applied = 0
    for flat in _select(delta, tol, 4 * _MOVES_PER_PASS if symmetric else _MOVES_PER_PASS):
        a, b = divmod(int(flat), n + 1)
        if symmetric:
            xa = start if a == 0 else x[a - 1]
            ya, xb = y[a], x[b - 1]
            yb = end if b == n else y[b]
            if c[xa, xb] + c[ya, yb] - c[xa, ya] - c[xb, yb] >= -tol:
                continue
        elif not _disjoint(spans, a, b + 1):
            continue
        spans.append((a, b + 1))
        y[a:b], x[a:b] = x[a:b][::-1].copy(), y[a:b][::-1].copy()
        applied += 1
    return applied


def _sparse_two_opt(y, x, start, end, c, tol, nbrs, symmetric) -> int:
    """:func:`_sparse_two_opt_pass` to convergence. With symmetric costs a move's gain depends
    only on the two connections it replaces, so after the first pass only the connections the
    last pass created are looked at ("don't-look bits"); a full pass confirms the end, so the
    result is as locally optimal as full passes would leave it, for much less work."""
    found = 0
    active = None
    while True:
        f, touched = _sparse_two_opt_pass(y, x, start, end, c, tol, nbrs, symmetric, active)
        found += f
        if f == 0:
            if active is None:
                return found
            active = None
        else:
            active = touched if symmetric else None


def _sparse_two_opt_pass(
    y, x, start, end, c, tol, nbrs, symmetric, active=None
) -> tuple[int, np.ndarray]:
    """:func:`_two_opt_pass` for long routes: only the moves (a, b) one of whose new connections
    (X_a → X_b or Y_{a+1} → Y_{b+1}) joins a node to one of its ``_TWO_OPT_NEIGHBOURS``
    nearest, plus every single-item flip (b = a + 1), are evaluated: O(N k) instead of O(N²) per
    pass. With symmetric costs the best improving moves are applied by their end nodes
    (:func:`_apply_by_ends`); otherwise only those disjoint from the ones applied before them
    in the pass. ``active`` (a node mask) limits the
    moves to those from connections touching an active node. Returns the moves applied and the
    mask of the nodes of the connections they created."""
    n = y.size
    xv, yv, conn, prefix = _route_views(y, x, start, end, c)
    into, out_of = nbrs
    posx = np.full(c.shape[0], -1)
    posx[xv] = np.arange(n + 1)
    posy = np.full(c.shape[0], -1)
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
    a = np.minimum(a_all, b_all)  # duplicates are harmless: the later copy is stale
    b = np.maximum(a_all, b_all)
    if isinstance(c, _LazyCosts) and c.cost_fn is None:
        at_x, at_y = c.coords_at(xv), c.coords_at(yv)
        # The same sums as c[xv[a], xv[b]] + c[yv[a], yv[b]] - ... below, to the bit, from the
        # coordinates at route positions: no node gathers, no start/end test (neither pair has
        # one: a < b, the start is X_0 only, the end Y_N only).
        delta = _euclid(at_x, a, at_x, b)
        delta += _euclid(at_y, a, at_y, b)
        delta -= conn[a]
        delta -= conn[b]
        delta += prefix[b]
        delta -= prefix[a + 1]
    else:
        delta = c[xv[a], xv[b]] + c[yv[a], yv[b]] - conn[a] - conn[b] + prefix[b] - prefix[a + 1]
    if symmetric:
        return _apply_by_ends(y, x, xv, yv, a, b, delta, tol, c.shape[0])
    spans: list[tuple[int, int]] = []
    applied = 0
    touched = np.zeros(c.shape[0], bool)
    for m in _select(delta, tol, _MOVES_PER_PASS):
        a_, b_ = int(a[m]), int(b[m])
        if not _disjoint(spans, a_, b_ + 1):
            continue
        xa = start if a_ == 0 else x[a_ - 1]
        ya, xb = y[a_], x[b_ - 1]
        yb = end if b_ == n else y[b_]
        spans.append((a_, b_ + 1))
        y[a_:b_], x[a_:b_] = x[a_:b_][::-1].copy(), y[a_:b_][::-1].copy()
        touched[[xa, ya, xb, yb]] = True
        applied += 1
    return applied, touched


def _apply_by_ends(y, x, xv, yv, a, b, delta, tol, m) -> tuple[int, np.ndarray]:
    """Apply the ``_MOVES_PER_PASS`` best improving symmetric 2-opt moves (a[k], b[k]) of a
    pass, best first, each identified by its four end nodes rather than by route positions.

    With symmetric costs a move's gain depends only on the two connections it replaces,
    {X_a, Y_a+1} and {X_b, Y_b+1}: while both are still connections of the route and their
    exits X_a, X_b point the same way along it (a reversal covering one of them turns it
    round), the move is valid and gains exactly what it gained at the start of the pass,
    wherever earlier reversals have moved the two. Checking moves at their old positions
    instead rejected nearly all of them once a long reversal had shifted the route (first pass
    of the densest 2 km map: 1684 improving candidates, 24 applied), and the full passes that
    found them again were most of the polish's time. On 28 routes of 500–1750 sweeps this made
    the polish ~30 % faster for 0.15–0.26 % shorter connections (applying every valid move of
    a pass instead of the best 64: faster still, 0.3 % longer).

    Returns the moves applied and the mask of the nodes the next don't-look pass starts from:
    those of the connections they created, and every node of a reversed run of at most
    ``_MARK_RUN`` items. Reversing a run turns its nodes round (exits become entries), which
    makes moves valid that pair them with nodes outside it: marking short runs finds those
    without a full pass (-14 % polish time on 13 maps of 1026-1865 sweeps, -8 % on 12
    colony-started routes of 500-1000, lengths within ±0.07 %); long runs would mark most of
    the route, and the full pass that ends the don't-look phase finds what they leave."""
    n = y.size
    touched = np.zeros(m, bool)
    chosen = _select(delta, tol, _MOVES_PER_PASS)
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
        if hi - lo <= _MARK_RUN:
            touched[new_x] = True
            touched[new_y] = True
        applied += 1
    return applied, touched


def _neighbours(
    c: np.ndarray, start: int, end: int, count: int = _NEIGHBOURS, symmetric: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """For every node v, the ``count`` nodes u with the cheapest c[u, v] (``into``) and w
    with the cheapest c[v, w] (``out_of``): or-opt only inserts next to these (the first
    ``_NEIGHBOURS``), the long-route 2-opt only reconnects to them. ``symmetric``: the costs
    between route nodes are symmetric and ``into`` is ``out_of``."""
    m = c.shape[0]

    def masked(rows: slice, transpose: bool) -> np.ndarray:
        # Rows of c (or of c.T) with no self-connection, nothing leaving the end point and
        # nothing entering the start point (a copy).
        block = np.array(c[:, rows].T if transpose else c[rows], dtype=float)
        r = np.arange(m)[rows]
        block[np.arange(len(r)), r] = np.inf
        if start != end:
            if transpose:
                block[:, end] = np.inf
                block[r == start, :] = np.inf
            else:
                block[r == end, :] = np.inf
                block[:, start] = np.inf
        return block

    k = min(count, m - 1)
    out_of = _smallest_rows(lambda rows: masked(rows, False), m, k)
    if symmetric:  # costs between route nodes are symmetric: one list serves both (long routes)
        return out_of, out_of
    into = _smallest_rows(lambda rows: masked(rows, True), m, k)
    return into, out_of


# Rows per block when lists are taken from a large matrix: blocks of a few MB stay in cache and
# no matrix-sized temporary is made.
_ROW_BLOCK = 256


def _smallest_rows(rows_of, n_rows: int, k: int) -> np.ndarray:
    """:func:`_smallest` of the matrix whose rows ``rows_of(slice)`` returns, block by block."""
    parts = [_smallest(rows_of(slice(r, min(r + _ROW_BLOCK, n_rows))), k)
             for r in range(0, n_rows, _ROW_BLOCK)]  # fmt: skip
    return np.concatenate(parts) if parts else np.empty((0, k), np.intp)


def _smallest(key: np.ndarray, k: int) -> np.ndarray:
    """Column indices of the k smallest entries of each row, in ascending order (ties by index).

    Same result as ``argsort(kind="stable")[:, :k]``, in O(n) per row instead of O(n log n): a
    partition finds each row's k + 1 smallest, which are sorted by (value, index); where the k-th
    and (k+1)-th values tie, the partition may have kept the wrong one of the tied entries, so
    those (rare) rows are sorted in full.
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


def _or_opt_pass(y, x, start, end, c, tol, nbrs) -> int:
    """Move a block of 1–3 consecutive items (items i..j) into connection g, as it is or reversed
    (block order reversed and every item flown the other way). Only connections g one of whose
    new neighbours is in the ``_NEIGHBOURS`` nearest of the block's end are tried.

    The improving moves are applied best first; a move is skipped when its span (the items from
    the block to the gap) overlaps one applied before in the pass. Long routes with symmetric
    costs use :func:`_or_opt_live` instead."""
    delta, firsts, gaps, lengths, reverse = _or_opt_candidates(y, x, start, end, c, tol, nbrs)
    spans: list[tuple[int, int]] = []
    for k in _select(delta, tol):
        i, gap, length, rv = int(firsts[k]), int(gaps[k]), int(lengths[k]), bool(reverse[k])
        j = i + length - 1
        lo, hi = (gap, j + 1) if gap < i - 1 else (i - 1, gap + 1)
        if not _disjoint(spans, lo, hi):
            continue
        spans.append((lo, hi))
        _move_block(y, x, i, j, gap, rv)
    return len(spans)


def _or_opt_candidates(y, x, start, end, c, tol, nbrs, active=None):
    """Every or-opt move of :func:`_or_opt_pass` with its gain on the route as it is:
    (delta, first item i, gap g, block length, reversed) arrays; with ``active`` (a node mask)
    only the blocks one of whose end nodes or their neighbours on the route is active."""
    n = y.size
    xv, yv, conn, prefix = _route_views(y, x, start, end, c)
    into, out_of = nbrs[0][:, :_NEIGHBOURS], nbrs[1][:, :_NEIGHBOURS]
    posx = np.full(c.shape[0], -1)
    posx[xv] = np.arange(n + 1)
    posy = np.full(c.shape[0], -1)
    posy[yv] = np.arange(n + 1)
    # Euclidean costs from the coordinates (_euclid): no pair has the start as its second
    # node or the end as its first, so none is one of _LazyCosts.pairs' zeros.
    euclid = isinstance(c, _LazyCosts) and c.cost_fn is None
    if euclid:
        at_x, at_y, nodes_xy = c.coords_at(xv), c.coords_at(yv), c.axes
    parts = []
    for length in range(1, min(_MAX_OR_OPT_BLOCK, n - 1) + 1):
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
            r = ok // g.shape[1]
            gv = g.ravel().take(ok)
            if euclid:  # c[xv[gv], first[r]] + c[last[r], yv[gv]], the same bits
                dv = _euclid(at_x, gv, nodes_xy, first.take(r))
                dv += _euclid(nodes_xy, last.take(r), at_y, gv)
                dv -= conn[gv]
                dv -= gain[r]
            else:
                dv = c[xv[gv], first[r]] + c[last[r], yv[gv]] - conn[gv] - gain[r]
            dv = dv + (extra[r, 0] if isinstance(extra, np.ndarray) else extra)
            keep = dv < -tol
            parts.append((dv[keep], i[r][keep], gv[keep], length, rev))
    if not parts:
        return (np.empty(0),) * 3 + (np.empty(0, np.intp),) * 2
    return (
        np.concatenate([p[0] for p in parts]),
        np.concatenate([p[1] for p in parts]),
        np.concatenate([p[2] for p in parts]),
        np.concatenate([np.full(p[0].size, p[3]) for p in parts]),
        np.concatenate([np.full(p[0].size, p[4]) for p in parts]),
    )


def _or_opt_live(y, x, start, end, c, tol, nbrs, active=None) -> tuple[int, np.ndarray]:
    """:func:`_or_opt_pass` for long routes with symmetric costs, over the blocks ``active``
    allows (:func:`_or_opt_candidates`): each move's block and gap are found again on the
    current route by their end nodes and the move re-evaluated there, as the long-route 2-opt
    does (with symmetric costs a move's gain depends on those nodes and their current
    neighbours only). A pass then applies nearly every move it found, where spans far apart in
    the route but close on the map overlapped: the densest 2 km map took 11-16 full or-opt
    passes of ~25 ms. Returns the moves applied and the mask of the nodes whose connections
    they changed."""
    n = y.size
    touched = np.zeros(c.shape[0], bool)
    found = _or_opt_candidates(y, x, start, end, c, tol, nbrs, active)
    delta, firsts, gaps, lengths, reverse = found
    if delta.size == 0:
        return 0, touched
    # Each move by its nodes on the route of the pass's start: the block's entry and exit end,
    # and the gap's exit and entry end.
    heads = y[firsts - 1]
    tails = x[firsts + lengths - 2]
    gap_x = np.where(gaps == 0, start, x[np.maximum(gaps - 1, 0)])
    gap_y = np.where(gaps == n, end, y[np.minimum(gaps, n - 1)])
    pair = c.one if isinstance(c, _LazyCosts) else c.item
    m = c.shape[0]
    item_of_entry = np.full(m, -1)
    item_of_exit = np.full(m, -1)
    applied = 0
    stale = True
    for k in _select(delta, tol, delta.size):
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
        if into + pair(xa, yb) - pair(xa, head) - pair(tail, yb) - pair(gx, gy) >= -tol:
            continue
        _move_block(y, x, i, j, gap, rv)
        touched[[xa, head, tail, yb, gx, gy]] = True
        applied += 1
        stale = True
    return applied, touched


def _or_opt_live_converged(y, x, start, end, c, tol, nbrs) -> int:
    """:func:`_or_opt_live` passes to convergence with don't-look bits: after a pass that moved
    blocks, the next looks only at blocks by the nodes whose connections changed and their
    nearest (so the moves into the new gaps are found from the blocks' side too); a full pass
    confirms the end. On 33 captured routes of 500-1865 sweeps: the same routes as full passes
    throughout, polish 5-7 % faster."""
    found = 0
    active = None
    while True:
        moved, touched = _or_opt_live(y, x, start, end, c, tol, nbrs, active)
        found += moved
        if moved == 0:
            if active is None:
                return found
            active = None
        else:
            active = touched.copy()
            active[nbrs[1][touched].ravel()] = True
            active[nbrs[0][touched].ravel()] = True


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
    c = np.zeros((m, m))
    if cost is None:
        # Plain distances written straight into their block of c, one coordinate at a time: no
        # (M², dim) arrays and no block copies (for 1800 sweeps c is 100 MB: each pass counts).
        # Block by block of rows, so that the temporaries stay in cache and c is written once.
        exits = nodes[src]
        step = np.empty((min(_ROW_BLOCK, exits.shape[0]), n_ends))
        for r0 in range(0, exits.shape[0], _ROW_BLOCK):
            r1 = min(r0 + _ROW_BLOCK, exits.shape[0])
            view, tmp = c[r0:r1, :n_ends], step[: r1 - r0]
            for k in range(nodes.shape[1]):
                target = view if k == 0 else tmp
                np.subtract.outer(exits[r0:r1, k], nodes[:n_ends, k], out=target)
                np.multiply(target, target, out=target)
                if k:
                    view += tmp
            np.sqrt(view, out=view)
        c[: n_ends + 1, n_ends + 1] = np.sqrt(((exits - nodes[n_ends + 1]) ** 2).sum(axis=1))
        return c
    else:
        exits, entries = nodes[src], nodes[dst]
        pairs = src.size * dst.size
        # All (exit, entry) pairs, exit-major: np.repeat / np.tile instead of index grids.
        values = cost(np.repeat(exits, dst.size, axis=0), np.tile(entries, (src.size, 1)))
        values = np.asarray(values, dtype=float)
        if values.shape != (pairs,):
            raise ValueError(f"cost must return one length per pair, shape ({pairs},)")
        block = _check_costs(values, "connection cost").reshape(src.size, dst.size)
    # src = 0..2N (ends, start) and dst = ends + end: two slice assignments.
    c[: n_ends + 1, :n_ends] = block[:, :n_ends]
    c[: n_ends + 1, n_ends + 1] = block[:, n_ends]
    return c


# --------------------------------------------------------------------------------------------
# Large sweep problems: costs on demand, candidate-list pheromone (no (2N)² arrays)

# Sweep problems of more than this many sweeps (and candidate lists on) are solved without any
# (2N+2)² matrix: on the densest 2 km map (1776 sweeps) each dense matrix is 100 MB and the stage
# was memory-bandwidth bound; at 25 km² (6400 sweeps) the process peaked at 6.7 GB. Below it the
# dense matrices are under 10 MB and stay in cache, and the sparse path was no faster there
# (400 sweeps, 60 iterations: 1.04–1.09× the dense time; parity at 500–800), so the dense path
# is kept: bit-identical results for the small instances of the tests and benchmark tables.
_SPARSE_SWEEPS = 500
# A colony fallback evaluates a user cost on at most this many of the nearest free ends.
_FALLBACK_USER_COST = 48
# Cells sampled for the typical cost of a sparse problem (a scale, see _typical).
_TYPICAL_SAMPLE = 64


def _nearest(points: np.ndarray, k: int) -> np.ndarray:
    """The ``k`` nearest points (Euclidean; itself included) of every point, nearest first,
    ties by index: (M, k) indices.

    A bucket grid over x, y instead of a k-d tree library: scipy's import alone (0.4 s) cost as
    much as the whole query's savings on the largest maps. Cells hold about k/4 points; each
    occupied cell compares its points with those of the (2r+1)² cells around it (r = 2 first)
    and widens r until the k-th distance of every point is shorter than its distance to the
    outside of the searched block, so the result is exact (z, if any, only adds distance)."""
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
    """:func:`_nearest`'s grid: origin, cell size, shape, the points sorted by cell (``order``)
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
    """:func:`_nearest`'s try of the (2r+1)² cells around each of many cells at once: each
    cell's candidates ascending by index (ties by index in :func:`_smallest`), padded into a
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
        sel = _smallest(d, min(k, d.shape[1]))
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

class _LazyCosts:
    """Connection costs between the nodes of a sweep problem, computed only where asked.

    Nodes as in :func:`_sweep_costs`: 0..2N−1 the sweep ends (end b of sweep i is 2i+b), 2N the
    start and 2N+1 the end point. ``c[a, b]`` (index arrays, broadcast, or two ints) evaluates the
    Euclidean length or the user's ``cost`` on those pairs only, so the local searches, which
    index a cost matrix, run unchanged on it; a pair entering the start or leaving the end is 0,
    as in the dense matrix (such pairs only appear in sums that cancel). ``inf`` from ``cost``
    becomes a fixed penalty larger than any route of finite costs (from the bounding box and a
    sample of costs, not the global maximum, which would need all pairs). Candidate and neighbour
    lists come from a bucket grid over the coordinates (:func:`_nearest`): O(N k) instead of a
    partition of every dense row; with a user ``cost`` the geometric nearest are re-ranked by
    that cost (the candidates are the geometric nearest, which for detour-style costs ≥ the
    distance, like the obstacle-aware one, contain the cheapest).
    """

    def __init__(self, nodes: np.ndarray, cost: CostFn | None) -> None:
        self.nodes = nodes
        m = nodes.shape[0]
        self.shape = (m, m)
        self.n_ends = m - 2
        self.start, self.end = m - 2, m - 1
        self.cost_fn = cost
        self._xs, self._ys = nodes[:, 0].tolist(), nodes[:, 1].tolist()
        self._points = nodes.tolist() if nodes.shape[1] != 2 else None
        # One contiguous array per coordinate: a gather, subtract and multiply per coordinate is
        # 3× faster than reducing (K, dim) rows (numpy reduces a short inner axis slowly).
        self._coords = [np.ascontiguousarray(nodes[:, k]) for k in range(nodes.shape[1])]
        self.penalty = math.inf
        self._nbrs: tuple[np.ndarray, np.ndarray] | None = None
        self._table: tuple[np.ndarray, np.ndarray, np.ndarray | None] | None = None
        self._cache: tuple[np.ndarray, np.ndarray] | None = None  # user cost: sorted keys, values
        self._memo: dict[int, float] = {}  # user cost: single pairs asked by one()
        self._symmetric: bool | None = True if cost is None else None
        grid = np.arange(0, m, max(1, math.ceil(m / _TYPICAL_SAMPLE)))
        a, b = (g.ravel() for g in np.meshgrid(grid, grid, indexing="ij"))
        keep = (a != b) & (b != self.start) & (a != self.end)
        sample = self._raw(a[keep], b[keep])
        finite = sample[np.isfinite(sample)]
        span = nodes.max(axis=0) - nodes.min(axis=0)
        top = max(float(finite.max()) if finite.size else 0.0, float(np.sqrt((span**2).sum())))
        self.penalty = (top + 1.0) * (m + 2) * 10.0
        sample = np.where(np.isinf(sample), self.penalty, sample)
        positive = sample[sample > 0]
        self.typical = float(np.median(positive)) if positive.size else 1.0

    def _raw(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Costs of the pairs (a[k], b[k]) (flat index arrays); ``inf`` → the penalty."""
        if self.cost_fn is None:
            # Σ (a_k − b_k)², summed in coordinate order like ((p − q)²).sum(axis=-1).
            return _euclid(self._coords, a, self._coords, b)
        v = np.array(self.cost_fn(self.nodes[a], self.nodes[b]), dtype=float)
        if v.shape != (a.size,):
            raise ValueError(f"cost must return one length per pair, shape ({a.size},)")
        if np.isnan(v).any():
            raise ValueError("connection cost contains NaN")
        if (v < 0).any():
            raise ValueError("connection cost contains negative costs")
        v[np.isinf(v)] = self.penalty
        return v

    @property
    def axes(self) -> list[np.ndarray]:
        """The nodes' coordinates, one array per axis (for :func:`_euclid`)."""
        return self._coords

    def coords_at(self, nodes: np.ndarray) -> list[np.ndarray]:
        """The coordinates of ``nodes``, one array per axis (for :func:`_euclid`)."""
        return [x.take(nodes) for x in self._coords]

    def pairs(self, a, b) -> np.ndarray:
        """Costs c[a, b] of broadcast index arrays, in their shape."""
        a, b = np.asarray(a, np.intp), np.asarray(b, np.intp)
        if a.shape != b.shape:
            a, b = np.broadcast_arrays(a, b)
        shape = a.shape
        a, b = a.ravel(), b.ravel()
        if self._cache is None:
            v = self._raw(a, b)
        else:
            keys, values = self._cache
            key = a * self.shape[0] + b
            at = np.minimum(np.searchsorted(keys, key), keys.size - 1)
            hit = keys[at] == key
            v = np.where(hit, values[at], 0.0)
            miss = np.flatnonzero(~hit)
            if miss.size:
                v[miss] = self._raw(a[miss], b[miss])
        v[(b == self.start) | (a == self.end)] = 0.0
        return v.reshape(shape)

    def from_node(
        self, a: int, free: np.ndarray | None = None, reach: float = math.inf
    ) -> np.ndarray:
        """c[a, e] for all sweep ends e from node ``a`` (an end or the start): the colony's
        fallback row, without the index broadcasting of :meth:`pairs`.

        With a user cost, the ``_FALLBACK_USER_COST`` nearest of the ends in ``free`` (a 0/1
        mask) within ``reach`` × the nearest free end's distance get that cost where the k-NN
        table knows it, all others their straight distance (a lower bound of detour-style
        costs): a fallback is taken thousands of times, and the user's cost on whole rows of 2N
        ends cost more pairs than the dense matrix (18.7 M against 12.6 M on 1776 sweeps with
        the obstacle-aware cost), and a call per fallback still 2–3 s. Farther ends have a
        negligible weight in Eq. 3 anyway (β = 5: the 48th nearest of uniformly spread ends
        about 1/16000 of the nearest's), and the route lengths L_k use the true costs."""
        total = None
        for x, x0 in zip(self._coords, self.nodes[a].tolist()):
            d = x[: self.n_ends] - x0  # −(x0 − x): the same square as in pairs
            d *= d
            total = d if total is None else np.add(total, d, out=total)
        d = np.sqrt(total, out=total)
        if self.cost_fn is not None:
            live = np.arange(self.n_ends) if free is None else np.flatnonzero(free)
            if live.size:
                live = live[d[live] <= reach * d[live].min()]
                if live.size > _FALLBACK_USER_COST:
                    live = live[np.argpartition(d[live], _FALLBACK_USER_COST - 1)]
                    live = live[:_FALLBACK_USER_COST]
                if self._cache is not None:  # known pairs only: no call of the user's cost
                    keys, values = self._cache
                    key = a * self.shape[0] + live
                    at = np.minimum(np.searchsorted(keys, key), keys.size - 1)
                    hit = keys[at] == key
                    d[live[hit]] = values[at[hit]]
        return d

    def one(self, a: int, b: int) -> float:
        """c[a, b] of one pair; the Euclidean case in plain floats, bit-identical to
        :meth:`pairs` (same squares, same summation order, correctly rounded sqrt) and without
        numpy's per-call overhead: the local searches re-check single moves in Python loops."""
        if b == self.start or a == self.end:
            return 0.0
        if self.cost_fn is not None:
            # The 2-opt re-checks single pairs in a Python loop, the same ones pass after pass:
            # memoised, as a call of the user's cost (or even the table look-up) per pair cost
            # 6 s of 16 on 1776 sweeps with the obstacle-aware cost.
            key = a * self.shape[0] + b
            v = self._memo.get(key)
            if v is None:
                v = self._memo[key] = float(self.pairs(a, b))
            return v
        if self._points is None:
            dx = self._xs[a] - self._xs[b]
            dy = self._ys[a] - self._ys[b]
            return math.sqrt(dx * dx + dy * dy)
        s = 0.0
        for u, v in zip(self._points[a], self._points[b]):
            s += (u - v) * (u - v)
        return math.sqrt(s)

    def __getitem__(self, ix):
        a, b = ix
        if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
            return self.pairs(a, b)
        return self.one(int(a), int(b))

    def _knn(self, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """The ``k`` geometric nearest nodes of every node (:func:`_nearest`), with the
        costs c[v, w] and, for a user cost, c[w, v]. Kept for the largest ``k`` asked (its first
        columns answer a smaller one). A user cost is evaluated here once for all these pairs,
        both ways, and :meth:`pairs` answers from this table: the local searches ask the same
        neighbour pairs pass after pass, and a user cost (an obstacle query) costs far more than
        the look-up."""
        m = self.shape[0]
        k = min(k, m)
        if self._table is None or self._table[0].shape[1] < k:
            idx = _nearest(self.nodes, k)
            rows = np.repeat(np.arange(m), k)
            self._cache = None
            ahead = self._raw(rows, idx.ravel())
            back = None
            if self.cost_fn is not None:
                # Symmetric on every 8th node's pairs (ends only: start and end never swap)?
                # Then c[w, v] = c[v, w] is not asked again: half the calls (1.8 s of the
                # obstacle-aware cost on 1776 sweeps).
                inner = (rows < self.n_ends) & (idx.ravel() < self.n_ends)
                probe = np.flatnonzero(inner & (rows % 8 == 0))
                self._symmetric = bool(
                    np.array_equal(self._raw(idx.ravel()[probe], rows[probe]), ahead[probe])
                )
                back = ahead if self._symmetric else self._raw(idx.ravel(), rows)
                keys = np.concatenate([rows * m + idx.ravel(), idx.ravel() * m + rows])
                sorter = np.argsort(keys, kind="stable")
                self._cache = (keys[sorter], np.concatenate([ahead, back])[sorter])
                back = back.reshape(m, k)
            self._table = (idx, ahead.reshape(m, k), back)
        idx, ahead, back = self._table
        return idx[:, :k], ahead[:, :k], None if back is None else back[:, :k]

    def colony_candidates(self, width: int) -> tuple[np.ndarray, np.ndarray]:
        """Candidate entries (sweep ends) of every colony row (ends, then the start), ``width``
        (or fewer ends exist) cheapest first (ties: lowest index), and their costs; the row's
        own sweep's ends (never allowed, as in the dense colony) cost ``inf``."""
        n_ends = self.n_ends
        width = min(width, n_ends)
        extra = 2 + (width // 2 if self.cost_fn is not None else 0)  # start, end; re-ranking
        idx, ahead, _ = self._knn(width + extra)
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

    def neighbours(self) -> tuple[np.ndarray, np.ndarray]:
        """(into, out_of) lists of the polish, like :func:`_neighbours` with
        ``_TWO_OPT_NEIGHBOURS``: out_of[v] the nodes w ≠ v, start, cheapest c[v, w] first; into[v]
        the nodes u ≠ v, end, cheapest c[u, v]; one list (into is out_of) when the costs are
        symmetric. With a user cost, whether they are is decided on the pairs of every 8th node
        both ways (:meth:`_knn`)."""
        if self._nbrs is not None:
            return self._nbrs
        m = self.shape[0]
        k = min(_TWO_OPT_NEIGHBOURS, m - 1)
        extra = 3 + (k if self.cost_fn is not None else 0)  # self, start, end; re-ranking
        idx, ahead, back = self._knn(k + extra)
        rows = np.broadcast_to(np.arange(m)[:, None], idx.shape)

        def ranked(cost: np.ndarray, bad: np.ndarray) -> np.ndarray:
            order = np.lexsort((idx, np.where(bad, np.inf, cost)), axis=-1)[:, :k]
            return np.ascontiguousarray(np.take_along_axis(idx, order, axis=1))

        out_of = ranked(ahead, (idx == rows) | (idx == self.start))
        if back is None:
            self._nbrs = (out_of, out_of)
            return self._nbrs
        if self._symmetric:
            self._nbrs = (out_of, out_of)
        else:
            self._nbrs = (ranked(back, (idx == rows) | (idx == self.end)), out_of)
        return self._nbrs

    @property
    def symmetric(self) -> bool:
        """Euclidean: always; a user cost: symmetric on every neighbour pair."""
        if self._symmetric is None:
            self.neighbours()
        return bool(self._symmetric)


def _run_sparse_colony(lc: _LazyCosts, params: AcoParams) -> np.ndarray:
    """The sweep colony of :func:`_run_colony` (paper §3.5, Eq. 3–6) with memory O(N·c)
    instead of O(N²): the dense colony's cost, mask and pheromone matrices are (2N+1) × 2N each
    (100 MB apiece for 1776 sweeps), and every step of the ants streamed rows of them.

    The Ant System of Dorigo & Stützle with candidate lists: the pheromone is an (R, c) array on
    the candidate edges (row → one of its ``c`` candidate entries), which is all that Eq. 3 looks
    at while an ant has unvisited candidates. Every other edge has the initial trail τ₀ and
    evaporates with the rest (Eq. 4: the stored trail is τ / scale, so a never deposited value
    stays τ₀), except the few that the ants' deposits reach (Eq. 5–6: fallback choices, and the
    mirror (e, r) of a used (r, e) not on e's list), kept in a small sorted table: without it the
    colony cannot learn its good long jumps, and its unpolished routes were 1–4 % longer after
    60 iterations on 600–1000 sweeps. The fallback, when all of an ant's candidates are visited,
    applies Eq. 3 to all the unvisited ends with their costs computed then, from the
    coordinates: O(N) once in a while instead of (2N)² costs up front. Returns the best-so-far
    entry sequence.
    """
    rng = np.random.default_rng(params.seed)
    n_ends = lc.n_ends
    n_items = n_ends // 2
    ants = params.ants_for(n_items)
    width = min(n_ends, 2 * params.candidates + 2)  # a sweep has two ends; its own two
    cand, cand_cost = lc.colony_candidates(width)
    r_rows, width = cand.shape
    typical = lc.typical
    mirror = lc.symmetric

    # A user cost is evaluated in a fallback only within this factor of the nearest free end's
    # distance: farther, η^β is below 1e-6 of the nearest one's (for costs ≥ the distance).
    reach = 1e6 ** (1.0 / params.beta) if params.beta > 0 else math.inf
    # η ≤ 1/_REL_EPS = 1e9, so for β ≤ 22 η^β ≤ 1e198 needs neither the cap nor an errstate
    # (a sizeable share of a fallback row's cost).
    capped = params.beta > 22

    def visibility(values: np.ndarray) -> np.ndarray:
        eta = np.maximum(values, _REL_EPS * typical)
        np.divide(typical, eta, out=eta)
        if not capped:
            return _power(eta, params.beta)
        with np.errstate(over="ignore"):
            return np.minimum(_power(eta, params.beta), _MAX_VISIBILITY)

    tau = np.full((r_rows, width), float(ants) * params.deposit)
    flat_tau = tau.reshape(-1)
    tau_off = float(ants) * params.deposit  # the stored trail of every non-candidate edge
    scale = 1.0
    # (row, entry) → its cell of tau: one sorted key per candidate edge.
    keys = (np.arange(r_rows)[:, None] * n_ends + cand).ravel()
    sorter = np.argsort(keys, kind="stable")
    sorted_keys = keys[sorter]

    def cells(rows: np.ndarray, entries: np.ndarray) -> np.ndarray:
        key = rows * n_ends + entries
        i = np.minimum(np.searchsorted(sorted_keys, key), sorted_keys.size - 1)
        return np.where(sorted_keys[i] == key, sorter[i], -1)

    # Trail deposited on edges off the candidate lists (fallback choices and the mirrors of
    # candidate edges): sorted keys row · M + entry, and the stored trail above tau_off. It grows
    # by the few such edges the ants use, not as N².
    extra_keys = np.empty(0, np.intp)
    extra_tau = np.empty(0)

    def add_extra(keys: np.ndarray, amount: np.ndarray) -> None:
        nonlocal extra_keys, extra_tau
        if keys.size == 0:
            return
        new_keys, inv = np.unique(keys, return_inverse=True)
        new_tau = np.bincount(inv.ravel(), weights=amount, minlength=new_keys.size)
        at = np.searchsorted(extra_keys, new_keys)
        old = at < extra_keys.size
        old[old] = extra_keys[at[old]] == new_keys[old]
        extra_tau[at[old]] += new_tau[old]
        extra_keys = np.insert(extra_keys, at[~old], new_keys[~old])
        extra_tau = np.insert(extra_tau, at[~old], new_tau[~old])

    def fallback(row: int, ok: np.ndarray, u: float) -> int:
        # Every end at the trail τ₀ (stored tau_off) except the row's candidates (all visited
        # unless the sentinel won its 1e-5 chance) and the off-list edges that got a deposit.
        vis = visibility(lc.from_node(row, ok, reach))
        p = _weights(vis, tau_off**params.alpha, 1.0)
        lo, hi = np.searchsorted(extra_keys, (row * n_ends, (row + 1) * n_ends))
        if hi > lo:
            ends = extra_keys[lo:hi] - row * n_ends
            p[ends] = _weights(tau_off + extra_tau[lo:hi], vis[ends], params.alpha)
        p *= ok
        row_cand = cand[row]
        p[row_cand] = _weights(tau[row], tab.eta_b[row], params.alpha) * ok.take(row_cand)
        cs = _acc(p)
        return int(cs.searchsorted(u * cs[-1], side="right"))

    # (exit r, entry e) and (exit e, entry r) are the same connection when the costs are
    # symmetric: the cell of each candidate edge's mirror, −1 if that is no candidate edge.
    rows_of = np.broadcast_to(np.arange(r_rows)[:, None], cand.shape)
    twin = np.full(cand.size, -1, np.intp)
    inner = (rows_of < n_ends).ravel()
    twin[inner] = cells(cand.ravel()[inner], rows_of.ravel()[inner])
    flat_cost = cand_cost.reshape(-1)

    def deposit(at: np.ndarray, amount: np.ndarray, rows: np.ndarray, picks: np.ndarray) -> None:
        at, amount, rows, picks = (
            a.ravel() for a in np.broadcast_arrays(at, amount, rows, picks)
        )
        back = twin[np.maximum(at, 0)]
        miss = np.flatnonzero(at < 0)
        if miss.size:  # fallback edges: looked up, the forward one a candidate only by chance
            at = at.copy()
            at[miss] = cells(rows[miss], picks[miss])
            back[miss] = cells(picks[miss], np.minimum(rows[miss], n_ends - 1))
        hit = at >= 0
        np.add.at(flat_tau, at[hit], amount[hit])
        off = ~hit
        keys = [rows[off] * n_ends + picks[off]]
        amounts = [amount[off]]
        if mirror:  # the start is no entry: no mirror
            inner = rows < n_ends
            ok = (back >= 0) & inner
            np.add.at(flat_tau, back[ok], amount[ok])
            off = (back < 0) & inner
            keys.append(picks[off] * n_ends + rows[off])
            amounts.append(amount[off])
        add_extra(np.concatenate(keys), np.concatenate(amounts))

    tab = _tables(cand, visibility(cand_cost), n_ends, True, ants)
    elite = params.elitist_for(ants)
    best_len = math.inf
    best_cells = best_rows = best_picks = np.empty(0, np.intp)
    ref = 1.0
    picked = np.empty((n_items, ants), np.intp)
    for it in range(params.iterations):
        cur = np.full(ants, lc.start, np.intp)
        draws = rng.random((n_items, ants, 1)) * _BELOW_ONE
        picks = _construct(
            tab, tau, params.alpha, fallback, True, n_ends, cur, None, n_items, draws, picked
        ).T
        rows = np.column_stack([cur, picks[:, :-1] ^ 1])
        slots = picked.T
        at = np.where(slots > 0, rows * width + slots - 1, -1)  # cells of tau, −1: fallback
        # Candidate edges' costs are in the table; only the fallback edges are computed.
        conn = flat_cost.take(np.maximum(at, 0))
        miss = np.nonzero(at < 0)
        if miss[0].size:
            prev = np.where(miss[1] > 0, picks[miss[0], miss[1] - 1] ^ 1, lc.start)
            conn[miss] = lc.pairs(prev, picks[miss])
        lengths = conn.sum(axis=1) + lc.pairs(picks[:, -1] ^ 1, lc.end)
        k = int(np.argmin(lengths))
        if it == 0:
            ref = float(lengths[k]) if lengths[k] > 0 else 1.0
        if lengths[k] < best_len:
            best_len = float(lengths[k])
            best_cells, best_rows, best_picks = at[k].copy(), rows[k].copy(), picks[k].copy()
        scale *= 1.0 - params.rho
        if scale < 1e-100:
            tau *= scale
            tau_off *= scale
            extra_tau *= scale
            scale = 1.0
        amount = params.deposit * ref / np.maximum(lengths, 1e-12 * ref) / scale
        deposit(at, amount[:, None], rows, picks)
        if elite > 0:
            bonus = elite * params.deposit * ref / max(best_len, 1e-12 * ref) / scale
            deposit(best_cells, np.asarray(bonus), best_rows, picks=best_picks)
    return best_picks


def _power(x: np.ndarray, beta: float) -> np.ndarray:
    """x**beta (x is overwritten); a small whole β (the default 5) by repeated squaring, several
    times cheaper than ``pow`` on the fallback rows of a large colony (equal to within rounding)."""
    if beta != int(beta) or not 1 <= beta <= 16:
        return np.power(x, beta, out=x)
    e = int(beta)
    out = None
    while e:
        if e & 1:
            out = x.copy() if out is None else np.multiply(out, x, out=out)
        e >>= 1
        if e:
            x *= x
    return out


def _greedy_lazy(lc: _LazyCosts) -> np.ndarray:
    """Nearest-neighbour entries over candidate lists; a full scan of the unflown ends (from the
    coordinates) only when all the candidates are flown."""
    # The nearest free end is the first free one in any list of the nearest (or, when all of
    # those are flown, the scan's): the list length changes only how often the scan runs.
    # This one is the polish's table (greedy_polished_sweeps): -17 % greedy time against
    # lists twice as long, the same routes.
    cand, _ = lc.colony_candidates(_TWO_OPT_NEIGHBOURS + 1)
    n_ends = lc.n_ends
    free = np.ones(n_ends, bool)
    cur = lc.start
    out = np.empty(n_ends // 2, np.intp)
    for s in range(out.size):
        row = cand[cur]
        ok = free[row]
        if ok.any():
            e = int(row[ok.argmax()])
        else:
            left = np.flatnonzero(free)
            e = int(left[np.argmin(lc.pairs(cur, left))])
        out[s] = e
        free[e] = free[e ^ 1] = False
        cur = e ^ 1
    return out


def _lazy_for(n: int) -> bool:
    return n > _SPARSE_SWEEPS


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
    (start → first sweep, between sweeps, last sweep → end; the sweeps themselves excluded).
    Past ``_SPARSE_SWEEPS`` sweeps only the N + 1 connections flown are evaluated."""
    nodes = _sweep_nodes(ends, start, end)
    n = nodes.shape[0] // 2 - 1
    c = _LazyCosts(nodes, cost) if _lazy_for(n) else _sweep_costs(ends, start, end, cost)
    entries = _entries_from_order(order, n)
    xv = np.concatenate([[2 * n], entries ^ 1])
    yv = np.concatenate([entries, [2 * n + 1]])
    return float(c[xv, yv].sum())


def _sweep_colony(c: np.ndarray, symmetric: bool | None = None) -> _Colony:
    n_ends = c.shape[0] - 2
    ends_ix = np.arange(n_ends, dtype=np.intp)
    block = c[:n_ends, :n_ends]
    invalid = np.zeros((n_ends + 1, n_ends), bool)
    invalid[ends_ix, ends_ix] = invalid[ends_ix, ends_ix ^ 1] = True  # the sweep just flown
    return _Colony(
        cost=c[: n_ends + 1, :n_ends],
        invalid=invalid,
        paired=True,
        closed=False,
        start_row=n_ends,
        to_end=c[: n_ends + 1, n_ends + 1],
        mirror=bool(np.array_equal(block, block.T)) if symmetric is None else symmetric,
    )


def _polish_entries(
    entries: np.ndarray, c: np.ndarray | _LazyCosts, symmetric: bool | None = None
) -> np.ndarray:
    n_ends = c.shape[0] - 2
    y, _, _ = _polish_route(entries, entries ^ 1, n_ends, n_ends + 1, c, symmetric=symmetric)
    return y


def greedy_sweeps(
    ends: np.ndarray, start: np.ndarray, end: np.ndarray, *, cost: CostFn | None = None
) -> list[tuple[int, bool]]:
    """Nearest-neighbour sweep order: from ``start``, always to the nearest end of an unflown
    sweep (ties: lowest sweep, then end 0). Past ``_SPARSE_SWEEPS`` sweeps the nearest is looked
    up in a k-nearest list (ties: lowest index in it), with a scan of all the unflown ends only
    when the whole list is flown: no (2N)² matrix."""
    nodes = _sweep_nodes(ends, start, end)
    if _lazy_for(nodes.shape[0] // 2 - 1):
        return _order_from_entries(_greedy_lazy(_LazyCosts(nodes, cost)))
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
    one sweep is a single flip (past 300 sweeps only runs whose new connections join an end to
    one of its nearest ends, plus all single flips, are tried). Or-opt moves a run of 1–3
    sweeps elsewhere, as it is or reversed. Start and end stay fixed. Gains are exact for
    asymmetric ``cost`` too. Past ``_SPARSE_SWEEPS`` sweeps the costs are computed on demand
    (only those of the moves tried) and the neighbour lists come from a bucket grid.
    """
    nodes = _sweep_nodes(ends, start, end)
    n = nodes.shape[0] // 2 - 1
    c = _LazyCosts(nodes, cost) if _lazy_for(n) else _sweep_costs(ends, start, end, cost)
    entries = _entries_from_order(order, n)
    return _order_from_entries(_polish_entries(entries, c))


def greedy_polished_sweeps(
    ends: np.ndarray, start: np.ndarray, end: np.ndarray, *, cost: CostFn | None = None
) -> list[tuple[int, bool]]:
    """``polish_sweeps(greedy_sweeps(...))`` on one table of costs: past ``_SPARSE_SWEEPS``
    sweeps the k-nearest lists are found once, for the start's candidates and the polish's
    neighbours alike (densest 2 km map: 0.09 s less of 0.7)."""
    nodes = _sweep_nodes(ends, start, end)
    if not _lazy_for(nodes.shape[0] // 2 - 1):
        order = greedy_sweeps(ends, start, end, cost=cost)
        return polish_sweeps(order, ends, start, end, cost=cost)
    c = _LazyCosts(nodes, cost)
    return _order_from_entries(_polish_entries(_greedy_lazy(c), c))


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
    length (e.g. obstacle-aware lengths; ``inf`` or a huge value forbids a connection). Up to
    ``_SPARSE_SWEEPS`` sweeps it is called once, with all M = (2N+1)² (exit, entry) pairs; past
    that (with candidate lists on) only on the pairs needed: each end's geometric nearest ends
    (both ways, re-ranked by ``cost``), the ants' routes and the polish's moves, so that neither
    memory nor the calls grow as N² (:func:`_run_sparse_colony`). With ``polish`` the ants' best
    route is finished with :func:`polish_sweeps`, which shortened the connections by 1–3 % on 50
    sweeps and 7–20 % on 400 in ``benchmarks/aco_tsp.py``. Deterministic for a given seed.
    """
    params = params or AcoParams()
    nodes = _sweep_nodes(ends, start, end)
    n = nodes.shape[0] // 2 - 1
    if n == 0:
        return []
    if _lazy_for(n) and params.candidates > 0:  # candidates=0 (exact Eq. 3) needs every cost
        lc = _LazyCosts(nodes, cost)
        entries = _run_sparse_colony(lc, params)
        if polish:
            entries = _polish_entries(entries, lc, lc.symmetric)
        return _order_from_entries(entries)
    c = _sweep_costs(ends, start, end, cost)
    # Euclidean lengths are symmetric bit for bit ((a − b)² = (b − a)²): no need to compare the
    # (2N)² matrix with its transpose, twice.
    symmetric = True if cost is None else None
    entries, _ = _run_colony(_sweep_colony(c, symmetric), params)
    if polish:
        entries = _polish_entries(entries, c, symmetric)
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


def _zamboni_blocks(n: int, gap: int) -> list[int]:
    """Consecutive blocks of about 2g+1 sweeps, each a small Zamboni (see :func:`zamboni_order`)."""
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


def _zamboni_racetrack(n: int, gap: int) -> list[int] | None:
    """g passes over the field, pass r flying the sweeps r, r+g, r+2g, … up (r even) or down
    (r odd), so every turn spans exactly g spacings except where one pass hands over to the
    next. Each hand-over is re-ordered among the last w sweeps of one pass and the first w of
    the next (w = 2, else 3, by brute force) for the shortest valid turns. ``None`` when the
    passes are too short for that or a hand-over cannot be fixed."""
    passes = [list(range(r, n, gap)) for r in range(gap)]
    passes = [p if r % 2 == 0 else p[::-1] for r, p in enumerate(passes)]
    if min(len(p) for p in passes) < 7:  # hand-over windows must not overlap
        return None
    order = passes[0]
    for nxt in passes[1:]:
        fixed = _hand_over(order, nxt, gap)
        if fixed is None:
            return None
        order = fixed
    return order


def _hand_over(head: list[int], tail: list[int], gap: int) -> list[int] | None:
    if abs(head[-1] - tail[0]) >= gap:
        return head + tail
    for w in (2, 3):
        before, after = head[-w - 1], tail[w]
        best: tuple[int, tuple[int, ...]] | None = None
        for perm in itertools.permutations(head[-w:] + tail[:w]):
            path = (before, *perm, after)
            steps = [abs(a - b) for a, b in zip(path, path[1:])]
            if min(steps) >= gap and (best is None or sum(steps) < best[0]):
                best = (sum(steps), perm)
        if best is not None:
            return head[:-w] + list(best[1]) + tail[w:]
    return None


def zamboni_order(n: int, gap: int) -> list[int]:
    """Back-and-forth/Zamboni order of ``n`` parallel sweeps (indices in band order) in which
    consecutive sweeps are at least ``gap`` spacings apart (paper §3.6, Fig. 7b: fixed-wing
    turns), every sweep once; the direction simply alternates from sweep to sweep.

    Two patterns are built and the one with the smaller total turn span is returned:

    * Blocks: the sweeps are cut into consecutive blocks of about 2g+1, each flown as a small
      Zamboni (interleaving its lower and upper half). A block of 2k−1 sweeps is flown
      0, k, 1, k+1, …, 2k−2, k−1 and one of 2k sweeps k, 0, k+1, 1, …, 2k−1, k−1, so every turn
      inside spans k or k±1 spacings, and each block ends in its middle, ≥ g + 1 spacings below
      the next block's first sweep. With ⌊n/(2g+1)⌋ blocks (the first one 2g long when the
      parity requires it, the remainder spread two sweeps at a time) turns span g or g + 1
      spacings, at most about 2g + 2, e.g. g = 2: 0, 3, 1, 4, 2, 5, 8, 6, 9, 7.
    * Racetrack (long fields): g passes, pass r flying r, r+g, r+2g, … up or down, the
      brief's 0, 2, 4, …, then back …, 5, 3, 1 for g = 2. Turns span exactly g spacings, except
      at the g − 1 hand-overs between passes, which are re-ordered locally so that they too
      span ≥ g; about n·g in total against the blocks' n·(g + ½).

    For n ≥ 2g every consecutive pair is ≥ g apart. For n < 2g that is impossible (a middle
    sweep has no partner g away); the block interleaving then keeps the turns as wide as the
    field allows. ``gap`` ≤ 1 gives the plain serpentine 0, 1, …, n−1.
    """
    if n < 0:
        raise ValueError("the number of sweeps must be >= 0")
    if gap <= 1 or n <= 2:
        return list(range(n))
    best = _zamboni_blocks(n, gap)
    track = _zamboni_racetrack(n, gap)
    if track is not None:
        span = sum(abs(a - b) for a, b in zip(track, track[1:]))
        if span < sum(abs(a - b) for a, b in zip(best, best[1:])):
            best = track
    return best


Segment2 = tuple[tuple[float, float], tuple[float, float]]


def serpentine(bands: list[list[Segment2]]) -> list[Segment2]:
    """Boustrophedon order: band by band, alternating direction, each sweep flown along it.

    Used by the grid baseline and by the coverage-direction cost (it ranks directions by the
    length of flying their bands in this order)."""
    ordered: list = []
    forward = True
    for band in bands:
        if not band:
            continue
        if forward:
            ordered.extend(band)
        else:
            ordered.extend((b, a) for a, b in reversed(band))
        forward = not forward
    return ordered
