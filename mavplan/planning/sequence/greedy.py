"""Nearest-neighbour visiting sequence: from the start, always to the nearest end of an unflown
sweep, optionally polished by the local search (:mod:`.local_search`).

The nearest free end is the first free one in the node's list of nearest ends (the cost model's
candidate lists), or, when all of those are flown, the cheapest of a scan of all the unflown
ends: no (2N)² matrix.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import SequenceProblem, SweepOrder
from .costs import Costs, prepare_costs
from .local_search import LocalSearchParams, polish_route


@dataclass(frozen=True)
class NearestNeighbour:
    """The greedy orderer, polished unless ``polish`` is None.

    Parameters
    ----------
    polish : the local search applied to the greedy route (None: none).
    lists : length of the lists of nearest ends looked in before a full scan (the route is the
        same whatever the length; it only changes how often the scan runs).

    Examples
    --------
    >>> ends = np.array([[[0.0, 0.0], [0.0, 50.0]], [[10.0, 60.0], [10.0, 0.0]]])
    >>> problem = SequenceProblem(ends, (0.0, -10.0), (0.0, -10.0))
    >>> NearestNeighbour(polish=None).order(problem).pairs()
    [(0, False), (1, False)]
    """

    polish: LocalSearchParams | None = LocalSearchParams()
    lists: int = 25

    def order(self, problem: SequenceProblem) -> SweepOrder:
        """The order of ``problem``'s sweeps (see :class:`~.base.SweepOrderer`)."""
        if problem.n == 0:
            return SweepOrder((), ())
        nbrs = self.polish.neighbours_needed() if self.polish is not None else 0
        costs = prepare_costs(problem, self.lists, nbrs)
        entries = greedy_route(costs, self.lists)
        if self.polish is not None:
            entries = polish_route(entries, costs, self.polish)
        return SweepOrder.from_entries(entries)


def greedy_route(costs: Costs, lists: int = 25) -> np.ndarray:
    """The nearest-neighbour route's entry nodes (ties: the lowest node in the nearest-end list).

    Parameters
    ----------
    costs : the cost model, prepared for candidate lists of ``lists`` ends.
    lists : the length of the candidate lists looked in.

    Returns
    -------
    (N,) the entry node of each sweep in flight order.

    Examples
    --------
    >>> ends = np.array([[[0.0, 0.0], [0.0, 50.0]], [[10.0, 60.0], [10.0, 0.0]]])
    >>> costs = prepare_costs(SequenceProblem(ends, (0.0, -10.0), (0.0, -10.0)), 25)
    >>> greedy_route(costs).tolist()
    [0, 2]
    """
    cand, _ = costs.candidates(lists)
    n_ends = costs.n_ends
    free = np.ones(n_ends, bool)
    cur = costs.start
    out = np.empty(n_ends // 2, np.intp)
    for s in range(out.size):
        row = cand[cur]
        ok = free[row]
        if ok.any():
            e = int(row[ok.argmax()])
        else:
            left = np.flatnonzero(free)
            e = int(left[np.argmin(costs.pairs(cur, left))])
        out[s] = e
        free[e] = free[e ^ 1] = False
        cur = e ^ 1
    return out
