"""The contract of the free-space stage (§3.2): what must be imaged and where the vehicle may fly.

The input value is the (modelled) :class:`~mavplan.planning.problem.Problem`, the output value a
:class:`FreeSpaceModel`; a :class:`FreeSpaceExtractor` turns one into the other. The model is
computed once per plan and handed to every later stage.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Protocol

from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from ...errors import PlanningError
from ..problem import Problem


@dataclass(frozen=True)
class RoofPocket:
    """A courtyard (or a square whose street gaps the D_safe zones close) too narrow to fly in
    at survey altitude, imaged from above the roofs: ``ground``, its ground to image, and
    ``altitude``, the lowest level clear of every wall round it (the tallest one's top + D_safe
    + the climb margin), metres above home.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> RoofPocket(box(0, 0, 20, 20), 35.5).altitude
    35.5
    """

    ground: BaseGeometry
    altitude: float


@dataclass(frozen=True)
class PocketGate:
    """Where the vehicle crosses the roofs into a pocket (and out of it): ``outside`` a point of
    the flight space connected to home, ``inside`` a point of the pocket, joined by the shortest
    straight line found inside the flight boundary whose crossed clusters' tops + D_safe + the
    climb margin are within H_max (the top route's level over them).

    Examples
    --------
    >>> from shapely.geometry import box
    >>> PocketGate(box(0, 0, 10, 10), (-20.0, 5.0), (0.0, 5.0)).inside
    (0.0, 5.0)
    """

    pocket: Polygon
    outside: tuple[float, float]
    inside: tuple[float, float]


@dataclass(frozen=True)
class FreeSpaceModel:
    """The free-space geometry of one problem, in ENU metres.

    ``target``: ground to image (AOI minus keep-out footprints). ``reachable``: the reachable free
    space, the paper's coverage target — the AOI outside every D_safe zone, within half the
    footprint's smaller side of ``flight`` (the rings inside D_safe zones are imaged where sweeps
    pass by, but a footprint narrower than 2·D_safe cannot reach the foot of a wall).
    ``flight``: where legs at survey altitude may go: the part of (boundary minus clusters)
    connected to home, without crossing a roof. ``free_target``: the part of the AOI outside
    every cluster (where sweeps fit without touching an obstacle). ``over_roofs``: the flight
    space of the *pockets* (courtyards and other free space walled in by obstacles too tall to
    overfly) the vehicle reaches over the roofs (the top avoidance of §3.6, when
    :attr:`~mavplan.model.Vehicle.roof_crossing` and the walls' tops + D_safe are within
    H_max); empty otherwise. ``reachable_over_roofs``: ``reachable`` with those pockets flown.
    ``gates``: one :class:`PocketGate` per pocket in ``over_roofs`` (a pocket with no gate is
    not reached).
    A planner that surveys the pockets plans in :meth:`with_pockets`. ``from_above``: the
    courtyards (and squares) too narrow to fly in at survey altitude that a multirotor crossing
    roofs images from above them (:class:`RoofPocket`); empty otherwise.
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
    over_roofs: BaseGeometry = Polygon()
    reachable_over_roofs: BaseGeometry | None = None
    gates: tuple[PocketGate, ...] = ()
    from_above: tuple[RoofPocket, ...] = ()

    @property
    def flyable(self) -> BaseGeometry:
        """Everywhere the vehicle may fly at survey altitude: ``flight`` and the pockets it
        reaches over the roofs (what ``attainable`` is measured from)."""
        return self.flight if self.over_roofs.is_empty else self.flight.union(self.over_roofs)

    @property
    def reachable_all(self) -> BaseGeometry:
        """The reachable free space, the pockets reached over the roofs included (the target
        the free-space coverage of every planner is measured on)."""
        return self.reachable if self.reachable_over_roofs is None else self.reachable_over_roofs

    def with_pockets(self) -> FreeSpaceModel:
        """The model with the pockets reached over the roofs flown like the rest: ``flight``
        is :attr:`flyable`, ``reachable`` is ``reachable_over_roofs``.

        Examples
        --------
        >>> from shapely.geometry import box
        >>> m = FreeSpaceModel(box(0, 0, 1, 1), (), (), Polygon(), box(0, 0, 1, 1),
        ...                    box(0, 0, 1, 1), box(0, 0, 1, 1), box(0, 0, 1, 1), box(0, 0, 1, 1))
        >>> m.with_pockets() is m
        True
        """
        if self.over_roofs.is_empty:
            return self
        return replace(self, flight=self.flyable, reachable=self.reachable_all)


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
