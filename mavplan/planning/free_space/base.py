"""The contract of the free-space stage (§3.2): what must be imaged and where the vehicle may fly.

The input value is the (modelled) :class:`~mavplan.planning.problem.Problem`, the output value a
:class:`FreeSpaceModel`; a :class:`FreeSpaceExtractor` turns one into the other. The model is
computed once per plan and handed to every later stage.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from ...errors import PlanningError
from ..problem import Problem


@dataclass(frozen=True)
class FreeSpaceModel:
    """The free-space geometry of one problem, in ENU metres.

    ``target``: ground to image (AOI minus keep-out footprints). ``reachable``: the reachable free
    space, the paper's coverage target — the AOI outside every D_safe zone, within half the
    footprint's smaller side of ``flight`` (the rings inside D_safe zones are imaged where sweeps
    pass by, but a footprint narrower than 2·D_safe cannot reach the foot of a wall).
    ``flight``: where legs at survey altitude may go: the part of (boundary minus clusters)
    connected to home — a pocket walled in by obstacles is not flown into. ``free_target``:
    the part of the AOI outside every cluster (where sweeps fit without touching an obstacle).
    """

    aoi: Polygon
    keep_out: tuple[Polygon, ...]
    clusters: tuple[Polygon, ...]
    blocked: BaseGeometry
    boundary: Polygon
    flight: BaseGeometry
    target: BaseGeometry
    reachable: BaseGeometry
    free_target: BaseGeometry


class FreeSpaceExtractor(Protocol):
    """A variant of the free-space stage: a problem in, its free-space model out."""

    def extract(self, problem: Problem) -> FreeSpaceModel:
        """The free space of ``problem``."""
        ...


def require_survey(model: FreeSpaceModel) -> None:
    """Raise the planners' one error for an AOI with nothing left to image (every planner checks
    the same thing: the reachable ground to image, not the raw AOI)."""
    if model.reachable.is_empty or model.reachable.area < 1.0:
        raise PlanningError(
            "nothing left to survey: obstacles and no-fly zones cover the whole AOI"
        )
