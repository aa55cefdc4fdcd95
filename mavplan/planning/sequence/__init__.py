"""§3.5 of the paper: the visiting sequence of the footprints' sweeps, as one stage.

Input :class:`SequenceProblem` (sweep end points, start, end, cost model), output
:class:`SweepOrder` (index and direction per sweep), contract :class:`SweepOrderer`. Variants:

=====================  ======================================================  ===============
:class:`AntColony`     the paper's ACO over the sweep ends (Eq. 3–6)          :mod:`.aco`
:class:`DefaultOrderer`  mavplan's: ACO with an iteration budget + polish, or  :mod:`.default`
                       the polished nearest-neighbour route past 1000 sweeps
:class:`NearestNeighbour`  greedy, optionally polished                        :mod:`.greedy`
:class:`Zamboni`       fixed-wing gap g pattern (§3.6, Fig. 7b)                :mod:`.zamboni`
=====================  ======================================================  ===============

Shared parts: the cost model (:mod:`.costs`, nearest neighbours from :mod:`.nearest`) and the
local search, one 2-opt and one or-opt (:mod:`.local_search`). Nothing here forks or keeps
state between calls: the same problem gives the same order.
"""

from .aco import AcoParams, AntColony, colony_route
from .base import CostFn, SequenceProblem, SweepOrder, SweepOrderer
from .costs import Costs, connection_length, prepare_costs
from .default import DefaultOrderer
from .greedy import NearestNeighbour, greedy_route
from .local_search import LocalSearchParams, polish, polish_route
from .nearest import k_nearest
from .zamboni import Zamboni, serpentine, zamboni_gap, zamboni_order

__all__ = [
    "AcoParams",
    "AntColony",
    "CostFn",
    "Costs",
    "DefaultOrderer",
    "LocalSearchParams",
    "NearestNeighbour",
    "SequenceProblem",
    "SweepOrder",
    "SweepOrderer",
    "Zamboni",
    "colony_route",
    "connection_length",
    "greedy_route",
    "k_nearest",
    "polish",
    "polish_route",
    "prepare_costs",
    "serpentine",
    "zamboni_gap",
    "zamboni_order",
]
