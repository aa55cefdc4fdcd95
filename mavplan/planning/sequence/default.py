"""The product's visiting sequence (``--planner mavplan``): the paper's ant colony, polished by
2-opt and or-opt, with an iteration budget; past ``aco_max_sweeps`` sweeps the polish starts
from the nearest-neighbour route instead of the colony's.

The colony's time grows with ants × iterations × sweeps, and past a few hundred sweeps the
polish recovers what fewer iterations lose, so the iterations are capped at
``aco_budget / N`` (at least ``min_iterations``). Past about a thousand sweeps that leaves the
colony so few iterations that its polished routes were no shorter than the polished
nearest-neighbour route (docs/algorithm.md has the measurements), so that is flown instead.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from .aco import AcoParams, AntColony
from .base import SequenceProblem, SweepOrder
from .greedy import NearestNeighbour
from .local_search import LocalSearchParams


@dataclass(frozen=True)
class DefaultOrderer:
    """mavplan's orderer.

    Parameters
    ----------
    aco : the colony's parameters (its ``iterations`` before the budget).
    polish : the local search of the route (None: none, and no nearest-neighbour start).
    aco_budget : cap on iterations × sweeps (0: the ``aco`` iterations whatever the size).
    min_iterations : the fewest iterations the budget leaves.
    aco_max_sweeps : past this many sweeps (0: never) the polish starts from the
        nearest-neighbour route.

    Examples
    --------
    >>> DefaultOrderer().iterations(400), DefaultOrderer().iterations(10)
    (8, 60)
    """

    aco: AcoParams = AcoParams()
    polish: LocalSearchParams | None = LocalSearchParams()
    aco_budget: int = 3200
    min_iterations: int = 3
    aco_max_sweeps: int = 1000

    def iterations(self, n: int) -> int:
        """The colony iterations for ``n`` sweeps."""
        if self.aco_budget and self.aco.iterations * n > self.aco_budget:
            return max(self.min_iterations, self.aco_budget // n)
        return self.aco.iterations

    def order(self, problem: SequenceProblem) -> SweepOrder:
        """The order of ``problem``'s sweeps (see :class:`~.base.SweepOrderer`)."""
        n = problem.n
        if self.polish is not None and self.aco_max_sweeps and n > self.aco_max_sweeps:
            return NearestNeighbour(self.polish).order(problem)
        params = replace(self.aco, iterations=self.iterations(n))
        return AntColony(params, self.polish).order(problem)
