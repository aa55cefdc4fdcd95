"""The convex-hull environment model (§3.1's "convex obstacles"): each building its hull prism."""

from __future__ import annotations

from dataclasses import dataclass

from ..problem import LocalObstacle
from .base import with_footprint


@dataclass(frozen=True)
class ConvexHull:
    """The convex hull prism of each obstacle.

    Examples
    --------
    >>> from shapely.geometry import Polygon
    >>> o = LocalObstacle(Polygon([(0, 0), (4, 0), (4, 1), (1, 1), (1, 3), (0, 3)]), 20.0)
    >>> ConvexHull().prism(o).footprint.area
    9.0
    """

    name: str = "hull"

    def prism(self, obstacle: LocalObstacle) -> LocalObstacle:
        """The obstacle's convex hull, same height."""
        return with_footprint(obstacle, obstacle.footprint.convex_hull)
