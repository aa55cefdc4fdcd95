"""The baselines' connections as a variant of the stage: the visibility shortest path at survey
altitude (no climbing)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ...model import Point3
from .base import XY, Connector, _lift
from .visibility import FreeSpace, connect


@dataclass(frozen=True)
class PlanarConnections:
    """Connections at survey altitude around every keep-out zone (no climbing): the visibility
    shortest path of :func:`.visibility.connect`. The baselines' connections.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> from mavplan.planning.waypoint_graph import free_space
    >>> space = free_space(box(0, 0, 100, 100).difference(box(40, -1, 60, 80)))
    >>> route = PlanarConnections(space, 30.0).prepare([])((20, 50, 30), (80, 50, 30))
    >>> len(route) > 2
    True
    """

    space: FreeSpace
    z: float

    def prepare(self, pairs: Sequence[tuple[XY, XY]]) -> Connector:
        """A connector over :attr:`space` (nothing to prepare)."""
        space, z = self.space, self.z

        def connector(a: Point3, b: Point3, headings=None) -> Sequence[Point3]:
            return _lift(connect(space, a[:2], b[:2]), z, z)

        return connector
