"""The paper's environment model (§3.1): every building an 8-vertex axis-aligned box.

O_i = [x_min, x_max] × [y_min, y_max] × [0, h] of the building's elevation data. It
over-approximates L-, U- and courtyard-shaped city blocks, which costs coverage (the yard is
never imaged) and path length (detours around air); ``--planner paper`` uses it.
"""

from __future__ import annotations

from dataclasses import dataclass

from shapely.geometry import box

from ..problem import LocalObstacle
from .base import with_footprint


@dataclass(frozen=True)
class BoundingBox:
    """The axis-aligned bounding box prism of each obstacle.

    Examples
    --------
    >>> from shapely.geometry import Polygon
    >>> o = LocalObstacle(Polygon([(0, 0), (4, 0), (4, 1), (1, 1), (1, 3), (0, 3)]), 20.0)
    >>> BoundingBox().prism(o).footprint.area
    12.0
    """

    name: str = "box"

    def prism(self, obstacle: LocalObstacle) -> LocalObstacle:
        """The obstacle's axis-aligned bounding box, same height."""
        return with_footprint(obstacle, box(*obstacle.footprint.bounds))
