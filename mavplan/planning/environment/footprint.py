"""mavplan's environment model (§3.1): each building the prism of its true footprint.

Courtyards and the inner corners of L- and U-shaped blocks stay ground to image and air to fly
through; measured better than the paper's boxes (``benchmarks/ablation.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..problem import LocalObstacle


@dataclass(frozen=True)
class TrueFootprint:
    """Each obstacle as read: the prism of its footprint.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> o = LocalObstacle(box(0, 0, 1, 1), 20.0)
    >>> TrueFootprint().prism(o) is o
    True
    """

    name: str = "footprint"

    def prism(self, obstacle: LocalObstacle) -> LocalObstacle:
        """The obstacle itself."""
        return obstacle
