"""The paper's visiting sequence (§3.5, Eq. 3–6): ant colony optimisation over the sweep ends.

Every sweep is flown exactly once, from either end, on an open route from the start p to the
end q. ``l`` ants start at p; an ant standing at the exit end of a sweep chooses the *entry end*
of an unvisited sweep with the probability of Eq. 3 (pheromone ``τ^α`` times visibility
``η^β``, η = 1 / connection cost) and leaves from that sweep's other end. After every iteration
the trail evaporates and each ant deposits ``K/L_k`` on the (exit end, entry end) pairs it used
(Eq. 4–6); L_k counts the connections only (the sweeps' length is the same in any order).

All ants step at once: each step gathers an ``(ants, c)`` matrix of Eq. 3 weights over the
ants' candidate lists (the nearest ends, masked by what each ant has visited) and samples it
with cumulative sums and one uniform per ant. The pheromone lives on the candidate edges, plus
the few others the ants deposit on, so memory is O(N c), not O(N²); an ant whose candidates are
all visited applies Eq. 3 to all unvisited ends (``fallback``), their costs computed then.
``AcoParams(candidates=0)`` makes every end a candidate: the paper's Eq. 3 exactly.

The only randomness is a ``numpy`` Generator seeded from :attr:`AcoParams.seed`, created per
call: the same problem and parameters give the same order.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .base import SequenceProblem, SweepOrder
from .costs import Costs, prepare_costs
from .local_search import LocalSearchParams, polish_route

_acc = np.add.accumulate
_min = np.minimum.reduce
# Uniform draws are scaled by this so that u · total stays strictly below the total.
_BELOW_ONE = 1.0 - 2.0**-40
# Cap on η^β so that τ^α η^β stays finite for coincident points and large β.
_MAX_VISIBILITY = 1e200
# Visibility η = 1/d uses max(d, this × typical cost) so coincident points get a finite weight.
_REL_EPS = 1e-9
# Eq. 3 weights are floored here so that an ant with an allowed entry always has a positive
# total; the sentinel of the candidate lists weighs less than any real entry.
_MIN_WEIGHT = 1e-300
_SENTINEL_WEIGHT = 1e-305
# A fallback evaluates a user cost on at most this many of the nearest free ends.
_FALLBACK_USER_COST = 48


@dataclass(frozen=True)
class AcoParams:
    """Ant colony parameters (paper §3.5, Eq. 3–6).

    * ``alpha`` — α in Eq. 3, the weight of the pheromone trail τ.
    * ``beta`` — β in Eq. 3, the weight of the visibility η = 1/d. β = 5 makes the ants follow
      near ends strongly; it gave shorter unpolished routes than β = 2 or 3
      (``benchmarks/aco_tsp.py --compare``).
    * ``rho`` — ρ in Eq. 4, the evaporation rate: τ ← (1 − ρ) τ + Δτ.
    * ``deposit`` — K in Eq. 6: each ant k adds K/L_k to the edges it used. It is scale free: L_k
      is measured in units of a reference length (the best ant route of the first iteration),
      so K/L_k ≈ K whatever the units of the costs. The initial trail is τ₀ = l · K.
    * ``ants`` — l, the number of ants; ``None`` means min(20, N) for N sweeps.
    * ``iterations`` — n_itr, the number of colony iterations.
    * ``elitist`` — e, elitist ants (Dorigo's elitist Ant System, not in the paper): after
      Eq. 4–6 the best-so-far route also gets e · K/L_best. ``None`` means e = l; 0 is the
      paper's rule exactly.
    * ``candidates`` — candidate list length (not in the paper; the standard ACO speed-up of
      Dorigo & Stützle): an ant applies Eq. 3 to the ends of about this many nearest sweeps
      that it has not visited, and to all unvisited ends only when those are used up. With
      β = 5 the farther ends carry a negligible share of Eq. 3. 0 means all ends always: the
      paper's Eq. 3 exactly.
    * ``seed`` — seed of the ``numpy`` Generator (the Eq. 3 draws): the same seed always gives
      the same route.

    Examples
    --------
    >>> AcoParams(iterations=10).ants_for(8)
    8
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
        """The number of ants l used for a problem with ``n`` sweeps."""
        return self.ants if self.ants is not None else max(1, min(20, n))

    def elitist_for(self, ants: int) -> float:
        """The elitist weight e used with ``ants`` ants."""
        return float(ants) if self.elitist is None else float(self.elitist)

    def width(self, n_ends: int) -> int:
        """The candidate list length over ``n_ends`` sweep ends: a sweep has two ends, and a
        row's list also holds its own sweep's two (never allowed)."""
        return n_ends if self.candidates == 0 else min(n_ends, 2 * self.candidates + 2)


@dataclass(frozen=True)
class AntColony:
    """The paper's orderer (§3.5): the ant colony's best route, optionally polished.

    Parameters
    ----------
    params : the colony's parameters (Eq. 3–6, seed).
    polish : local search applied to the colony's best route (None: the paper's, none).

    Examples
    --------
    >>> ends = np.array([[[0.0, 0.0], [0.0, 50.0]], [[10.0, 0.0], [10.0, 50.0]]])
    >>> AntColony().order(SequenceProblem(ends, (0.0, -10.0), (10.0, -10.0))).pairs()
    [(0, False), (1, True)]
    """

    params: AcoParams = AcoParams()
    polish: LocalSearchParams | None = None

    def order(self, problem: SequenceProblem) -> SweepOrder:
        """The order of ``problem``'s sweeps (see :class:`~.base.SweepOrderer`)."""
        if problem.n == 0:
            return SweepOrder((), ())
        nbrs = self.polish.neighbours_needed() if self.polish is not None else 0
        costs = prepare_costs(problem, self.params.width(2 * problem.n), nbrs)
        entries = colony_route(costs, self.params)
        if self.polish is not None:
            entries = polish_route(entries, costs, self.polish)
        return SweepOrder.from_entries(entries)


def colony_route(costs: Costs, params: AcoParams) -> np.ndarray:
    """The best route the ants found (Ant System iterations, Eq. 3–6).

    Parameters
    ----------
    costs : the prepared cost model, with candidate lists of ``params.width`` ends.
    params : the colony's parameters.

    Returns
    -------
    (N,) the entry node of each sweep in flight order (node 2i + b: sweep i entered at end b).

    Examples
    --------
    >>> ends = np.array([[[0.0, 0.0], [0.0, 50.0]], [[10.0, 0.0], [10.0, 50.0]]])
    >>> problem = SequenceProblem(ends, (0.0, -10.0), (10.0, -10.0))
    >>> colony_route(prepare_costs(problem, 6), AcoParams()).tolist()
    [0, 3]
    """
    rng = np.random.default_rng(params.seed)
    n_items = costs.n_ends // 2
    ants = params.ants_for(n_items)
    cand, cand_cost = costs.candidates(params.width(costs.n_ends))
    trail = _Trail(cand, float(ants) * params.deposit, costs.n_ends, costs.symmetric)
    visibility = _visibility(costs.typical, params.beta)
    tab = _tables(cand, visibility(cand_cost), costs.n_ends, ants)
    reach = 1e6 ** (1.0 / params.beta) if params.beta > 0 else math.inf

    def fallback(row: int, ok: np.ndarray, u: float) -> int:
        vis = visibility(costs.from_node(row, ok, reach, _FALLBACK_USER_COST))
        p = trail.fallback_weights(row, vis, ok, tab.eta_b[row], params.alpha)
        cs = _acc(p)
        return int(cs.searchsorted(u * cs[-1], side="right"))

    elite = params.elitist_for(ants)
    best_len = math.inf
    best = (np.empty(0, np.intp),) * 3  # cells of the trail, rows, picks of the best route
    ref = 1.0
    picked = np.empty((n_items, ants), np.intp)
    flat_cost = cand_cost.reshape(-1)
    for it in range(params.iterations):
        cur = np.full(ants, costs.start, np.intp)
        draws = rng.random((n_items, ants, 1)) * _BELOW_ONE
        picks = _construct(tab, trail.tau, params.alpha, fallback, cur, draws, picked).T
        rows = np.column_stack([cur, picks[:, :-1] ^ 1])
        slots = picked.T
        at = np.where(slots > 0, rows * tab.width + slots - 1, -1)  # cells of tau, −1: fallback
        lengths = _route_lengths(costs, flat_cost, at, picks)
        k = int(np.argmin(lengths))
        if it == 0:
            ref = float(lengths[k]) if lengths[k] > 0 else 1.0
        if lengths[k] < best_len:
            best_len = float(lengths[k])
            best = (at[k].copy(), rows[k].copy(), picks[k].copy())
        trail.evaporate(params.rho)
        amount = params.deposit * ref / np.maximum(lengths, 1e-12 * ref) / trail.scale
        trail.deposit(at, amount[:, None], rows, picks)
        if elite > 0:
            bonus = elite * params.deposit * ref / max(best_len, 1e-12 * ref) / trail.scale
            trail.deposit(best[0], np.asarray(bonus), best[1], best[2])
    return best[2]


def _route_lengths(costs: Costs, flat_cost: np.ndarray, at: np.ndarray, picks: np.ndarray):
    """L_k of every ant's route: the candidate edges' costs from the table, the fallback
    edges' computed, plus the last sweep to the end point."""
    conn = flat_cost.take(np.maximum(at, 0))
    miss = np.nonzero(at < 0)
    if miss[0].size:
        prev = np.where(miss[1] > 0, picks[miss[0], miss[1] - 1] ^ 1, costs.start)
        conn[miss] = costs.pairs(prev, picks[miss])
    return conn.sum(axis=1) + costs.pairs(picks[:, -1] ^ 1, costs.end)


def _visibility(typical: float, beta: float) -> Callable[[np.ndarray], np.ndarray]:
    """Eq. 3's η^β of costs (scale free: η = typical / cost), as a function of the costs."""
    # η ≤ 1/_REL_EPS = 1e9, so for β ≤ 22 η^β ≤ 1e198 needs neither the cap nor an errstate.
    capped = beta > 22

    def visibility(values: np.ndarray) -> np.ndarray:
        eta = np.maximum(values, _REL_EPS * typical)
        np.divide(typical, eta, out=eta)
        if not capped:
            return _power(eta, beta)
        with np.errstate(over="ignore"):
            return np.minimum(_power(eta, beta), _MAX_VISIBILITY)

    return visibility


def _power(x: np.ndarray, beta: float) -> np.ndarray:
    """x**beta (x is overwritten); a small whole β (the default 5) by repeated squaring, which
    is cheaper than ``pow`` on long fallback rows (equal to within rounding)."""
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


def _weights(tau: np.ndarray, eta_b: np.ndarray, alpha: float) -> np.ndarray:
    """The numerator of Eq. 3, τ^α η^β (floored at a tiny positive value)."""
    w = tau * eta_b if alpha == 1 else tau**alpha * eta_b
    return np.maximum(w, _MIN_WEIGHT, out=w)


class _Trail:
    """The pheromone of one colony run (Eq. 4–6), on the candidate edges and the few others.

    ``tau`` (R, c) is the trail on the candidate edges (row → one of its c candidate entries),
    all that Eq. 3 looks at while an ant has unvisited candidates. Every other edge has the
    initial trail and evaporates with the rest, except those the ants' deposits reach (fallback
    choices, and the mirror (e, r) of a used (r, e) not on e's list), kept in a small sorted
    table: without it the colony cannot learn its good long jumps. The stored trail is
    τ / ``scale``: evaporation only shrinks ``scale``, and a factor common to all τ cancels in
    Eq. 3. With symmetric costs (r, e) and (e, r) are the same connection: both get deposits.
    """

    def __init__(self, cand: np.ndarray, tau0: float, n_ends: int, mirror: bool) -> None:
        r_rows, width = cand.shape
        self.tau = np.full((r_rows, width), tau0)
        self.tau_off = tau0  # the stored trail of every non-candidate edge
        self.scale = 1.0
        self.n_ends = n_ends
        self.mirror = mirror
        self.cand = cand
        # (row, entry) → its cell of tau: one sorted key per candidate edge.
        keys = (np.arange(r_rows)[:, None] * n_ends + cand).ravel()
        self.sorter = np.argsort(keys, kind="stable")
        self.sorted_keys = keys[self.sorter]
        # Trail deposited off the candidate lists: sorted keys row · M + entry, and the stored
        # trail above tau_off. It grows by the few such edges the ants use, not as N².
        self.extra_keys = np.empty(0, np.intp)
        self.extra_tau = np.empty(0)
        # The cell of each candidate edge's mirror, −1 if that is no candidate edge.
        rows_of = np.broadcast_to(np.arange(r_rows)[:, None], cand.shape)
        self.twin = np.full(cand.size, -1, np.intp)
        inner = (rows_of < n_ends).ravel()
        self.twin[inner] = self.cells(cand.ravel()[inner], rows_of.ravel()[inner])

    def cells(self, rows: np.ndarray, entries: np.ndarray) -> np.ndarray:
        """The cells of ``tau`` (flat) of the edges (rows, entries); −1 for no candidate edge."""
        key = rows * self.n_ends + entries
        i = np.minimum(np.searchsorted(self.sorted_keys, key), self.sorted_keys.size - 1)
        return np.where(self.sorted_keys[i] == key, self.sorter[i], -1)

    def evaporate(self, rho: float) -> None:
        """Eq. 4's (1 − ρ) on every edge, as a shrinking common scale."""
        self.scale *= 1.0 - rho
        if self.scale < 1e-100:
            self.tau *= self.scale
            self.tau_off *= self.scale
            self.extra_tau *= self.scale
            self.scale = 1.0

    def fallback_weights(
        self, row: int, vis: np.ndarray, ok: np.ndarray, eta_b_row: np.ndarray, alpha: float
    ) -> np.ndarray:
        """Eq. 3 numerators over all ends from ``row`` (``vis`` their η^β), zero where ``ok``
        is 0: every end at the initial trail except the row's candidates and the off-list
        edges that got a deposit."""
        n_ends = self.n_ends
        p = _weights(vis, self.tau_off**alpha, 1.0)
        lo, hi = np.searchsorted(self.extra_keys, (row * n_ends, (row + 1) * n_ends))
        if hi > lo:
            ends = self.extra_keys[lo:hi] - row * n_ends
            p[ends] = _weights(self.tau_off + self.extra_tau[lo:hi], vis[ends], alpha)
        p *= ok
        row_cand = self.cand[row]
        p[row_cand] = _weights(self.tau[row], eta_b_row, alpha) * ok.take(row_cand)
        return p

    def deposit(self, at: np.ndarray, amount, rows: np.ndarray, picks: np.ndarray) -> None:
        """Eq. 5–6: ``amount`` on the edges (rows, picks), whose cells are ``at`` (−1: not a
        candidate edge, looked up here), and on their mirrors when the costs are symmetric."""
        n_ends = self.n_ends
        at, amount, rows, picks = (
            a.ravel() for a in np.broadcast_arrays(at, amount, rows, picks)
        )
        back = self.twin[np.maximum(at, 0)]
        miss = np.flatnonzero(at < 0)
        if miss.size:  # fallback edges: looked up, the forward one a candidate only by chance
            at = at.copy()
            at[miss] = self.cells(rows[miss], picks[miss])
            back[miss] = self.cells(picks[miss], np.minimum(rows[miss], n_ends - 1))
        hit = at >= 0
        flat_tau = self.tau.reshape(-1)
        np.add.at(flat_tau, at[hit], amount[hit])
        off = ~hit
        keys = [rows[off] * n_ends + picks[off]]
        amounts = [amount[off]]
        if self.mirror:  # the start is no entry: no mirror
            inner = rows < n_ends
            ok = (back >= 0) & inner
            np.add.at(flat_tau, back[ok], amount[ok])
            off = (back < 0) & inner
            keys.append(picks[off] * n_ends + rows[off])
            amounts.append(amount[off])
        self._add_extra(np.concatenate(keys), np.concatenate(amounts))

    def _add_extra(self, keys: np.ndarray, amount: np.ndarray) -> None:
        if keys.size == 0:
            return
        new_keys, inv = np.unique(keys, return_inverse=True)
        new_tau = np.bincount(inv.ravel(), weights=amount, minlength=new_keys.size)
        at = np.searchsorted(self.extra_keys, new_keys)
        old = at < self.extra_keys.size
        old[old] = self.extra_keys[at[old]] == new_keys[old]
        self.extra_tau[at[old]] += new_tau[old]
        self.extra_keys = np.insert(self.extra_keys, at[~old], new_keys[~old])
        self.extra_tau = np.insert(self.extra_tau, at[~old], new_tau[~old])


@dataclass(frozen=True)
class _Tables:
    """The candidate lists laid out so that a step of all ants is a dozen numpy calls.

    Every ant k owns a block of ``block`` cells of the flat ``allowed`` array, starting at
    ``offset[k]``: cell e is 1 while entry e is allowed, the last cell is the sentinel's (always
    1). ``cells`` has one row per ant and row, ``offset[k] + r``, holding the cells of row r's
    candidates; the row an ant moves to is the number of the cell it chose ^ 1 (the sweep's
    other end; the block is even). Slot 0 of every row is the sentinel, lighter than any real
    entry: an ant picks it only when its candidates are used up.
    """

    cand: np.ndarray  # (R, c) candidate entries of each row, nearest first
    eta_b: np.ndarray  # (R, c) their η^β
    n_ends: int
    block: int
    cells: np.ndarray  # (ants · block, c + 1)
    offset: np.ndarray  # (ants,)
    slot_off: np.ndarray  # (ants,) ant k's offset in a flattened (ants, c + 1) gather

    @property
    def width(self) -> int:
        return self.cand.shape[1]


def _tables(cand: np.ndarray, eta_b: np.ndarray, n_ends: int, ants: int) -> _Tables:
    """Tables for the candidate lists ``cand`` (R, c) with Eq. 3 visibilities ``eta_b`` (R, c)
    over ``n_ends`` entries."""
    r_rows, width = cand.shape
    block = n_ends + 2  # ≥ rows; even
    sentinel = block - 1
    offset = np.arange(ants) * block
    cells = np.full((block, width + 1), sentinel)  # rows past R only ever hold the sentinel
    cells[:r_rows, 1:] = cand
    return _Tables(
        cand=cand,
        eta_b=eta_b,
        n_ends=n_ends,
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
    cur: np.ndarray,
    draws: np.ndarray,
    picked: np.ndarray,
) -> np.ndarray:
    """All ants build their routes at once, one Eq. 3 choice per step.

    ``tau_cand`` (R, c) is the trail on the candidate edges (with ``tab.eta_b`` the Eq. 3
    numerators); the ants start on rows ``cur``; ``draws`` (steps, ants, 1) are the uniforms,
    one per ant and step. Each step gathers the (ants, c) weights of the ants' candidate lists,
    masks them with the allowed cells and samples by cumulative sum; an ant whose candidates
    are all used up calls ``fallback(row, allowed (2N,), u)``, Eq. 3 over all its allowed
    entries. Returns the chosen entries, (steps, ants); ``picked`` (steps, ants) receives the
    slot of each choice (1 + its index in the candidate list, 0 for a fallback), where the
    trail's deposits go without looking the edges up.
    """
    ants = cur.size
    width = tab.width
    wtab = np.zeros((tab.block, width + 1))
    wtab[:, 0] = _SENTINEL_WEIGHT
    wtab[: tab.cand.shape[0], 1:] = _weights(tau_cand, tab.eta_b, alpha)
    allowed = np.ones(ants * tab.block)
    cells, offset, slot_off = tab.cells, tab.offset, tab.slot_off
    steps = draws.shape[0]
    moves = np.empty((steps, ants), np.intp)  # the table rows the ants move to
    at = cur + offset
    for s in range(steps):
        cg = cells.take(at, axis=0)
        pc = wtab.take(cur, axis=0)
        pc *= allowed.take(cg)
        cs = _acc(pc, axis=1)
        chosen = np.greater(cs, draws[s] * cs[:, -1:]).argmax(axis=1, out=picked[s])
        stuck = _min(chosen) == 0
        slot = np.add(chosen, slot_off)
        used = cg.take(slot)  # the cell of the chosen entry
        nxt = np.bitwise_xor(used, 1, out=moves[s])  # the sweep's other end
        if stuck:  # usually a single ant: plain indexing is cheaper than fancy indexing
            for k in (slot == slot_off).nonzero()[0].tolist():
                base = int(offset[k])
                ok = allowed[base : base + tab.n_ends]
                e = fallback(int(cur[k]), ok, float(draws[s, k, 0]))
                used[k] = base + e
                nxt[k] = base + (e ^ 1)
        allowed.put(used, 0.0)
        allowed.put(nxt, 0.0)
        at = nxt
        cur = nxt - offset
    moves -= offset
    return moves ^ 1
