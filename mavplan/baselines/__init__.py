"""Baseline planners the paper's planner is compared against (paper §4), built from the same
stages (free space, sweep ends, collision-free connections) so that only the method differs.

* :mod:`.grid` — QGC-style single-direction grid, serpentine order (``--planner grid``);
* :mod:`.bcd` — boustrophedon cellular decomposition, cells ordered by a depth-first walk of
  their adjacency graph, as BCDH-CPP does (``--planner bcd``).
"""

from __future__ import annotations

from .bcd import BcdPlanner
from .grid import GridPlanner

__all__ = ["BcdPlanner", "GridPlanner"]
