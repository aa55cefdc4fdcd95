"""mavplan's direction ranker (§3.3): candidates shortlisted by estimate, fitted, ranked by cost.

The first ``always`` candidates (the span axes and the minimum-width direction, as
:func:`.tendency.candidate_directions` orders them) are always fitted: the centre-line estimate
undervalues slanted band ends, which favours diagonals. Of the others the ``shortlist`` with the
lowest estimates are fitted too; the fitted direction of least :func:`.cost.direction_cost` wins
(on a tie, the earlier candidate).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..sweep_fitting import ring_segments
from .base import DirectionChoice, DirectionProblem, FitFn
from .cost import direction_cost, estimated_direction_cost


@dataclass(frozen=True)
class CostRanked:
    """Shortlist by :func:`.cost.estimated_direction_cost`, choose by :func:`.cost.direction_cost`.

    Parameters
    ----------
    shortlist : how many candidates of lowest estimate are fitted besides the ``always`` ones.
    always : how many leading candidates are fitted whatever their estimate.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> region = box(0, 0, 200, 40)
    >>> def fit(ks):  # one sweep per 20 m band across the box, along each candidate
    ...     return [[[((0, 10), (200, 10))], [((0, 30), (200, 30))]] if k == 0 else
    ...             [[((10 + 20 * i, 0), (10 + 20 * i, 40))] for i in range(10)] for k in ks]
    >>> choice = CostRanked().choose(DirectionProblem(region, (0.0, 1.5708), 20, 5, 10), fit)
    >>> choice.angle, len(choice.bands)
    (0.0, 2)
    """

    shortlist: int = 2
    always: int = 3

    def shortlisted(self, problem: DirectionProblem) -> list[int]:
        """The indices of the candidates to fit in full, ascending."""
        segments = ring_segments(problem.region)
        estimates = [
            estimated_direction_cost(segments, a, problem.spacing, problem.reach, problem.turn_m)
            for a in problem.candidates
        ]
        always = range(min(self.always, len(problem.candidates)))
        return sorted(set(always) | set(np.argsort(estimates)[: self.shortlist].tolist()))

    def choose(self, problem: DirectionProblem, fit: FitFn) -> DirectionChoice:
        """The shortlisted candidate whose fitted sweeps cost least."""
        shortlist = self.shortlisted(problem)
        best: DirectionChoice | None = None
        for k, bands in zip(shortlist, fit(shortlist)):
            cost = direction_cost(bands, problem.turn_m)
            if best is None or cost < best.cost - 1e-6:
                best = DirectionChoice(problem.candidates[k], bands, cost)
        assert best is not None
        return best
