"""§3.3 of the paper: the coverage direction of each region, as one stage.

Input :class:`DirectionProblem` (a region, its candidate directions, spacing, reach, turn
cost), output :class:`DirectionChoice` (the direction and the region's sweeps fitted along it),
contract :class:`DirectionRanker` (given a function that fits candidates). Parts:

========================  ===============================================  ================
:func:`span_direction`    the paper's rule: along the larger span H_s/V_s   :mod:`.span`
:func:`candidate_directions`  mavplan's candidates: span axes, minimum      :mod:`.tendency`
                          width, the free space's dominant edge directions
:func:`minimum_width_direction`  rotating calipers (also the baselines')   :mod:`.min_width`
:class:`CostRanked`       mavplan's ranker: shortlist by estimate, fit,     :mod:`.ranked`
                          choose by serpentine length + U-turns
:func:`direction_cost`    the named cost and its quick estimate             :mod:`.cost`
:func:`direction_regions`  the regions that take a direction each           :mod:`.regions`
========================  ===============================================  ================
"""

from .base import (
    Bands,
    DirectionChoice,
    DirectionProblem,
    DirectionRanker,
    FitFn,
    heading_deg,
)
from .cost import direction_cost, estimated_direction_cost, turn_cost_m
from .min_width import minimum_width_direction, widths_for_directions
from .ranked import CostRanked
from .regions import MIN_REGION_M2, direction_regions
from .span import span_direction
from .tendency import candidate_directions, edge_orientations

__all__ = [
    "MIN_REGION_M2",
    "Bands",
    "CostRanked",
    "DirectionChoice",
    "DirectionProblem",
    "DirectionRanker",
    "FitFn",
    "candidate_directions",
    "direction_cost",
    "direction_regions",
    "edge_orientations",
    "estimated_direction_cost",
    "heading_deg",
    "minimum_width_direction",
    "span_direction",
    "turn_cost_m",
    "widths_for_directions",
]
