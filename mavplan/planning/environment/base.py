"""The contract of the environment-model stage (§3.1): which prism stands for each building.

The input value is a :class:`~mavplan.planning.problem.LocalObstacle` (a footprint in ENU
metres and a height above ground, from the elevation data), the output value the
:class:`~mavplan.planning.problem.LocalObstacle` the later stages plan around: the prism of the
model's shape over the same height. An :class:`ObstacleModel` turns one into the other; each
variant of the stage is one (the paper's box, the convex hull, the true footprint), and
:func:`model_environment` applies one to every obstacle of a problem. No-fly zones are prisms
of unbounded height in every model.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Protocol

from shapely.geometry import Polygon

from ..problem import LocalObstacle, Problem


class ObstacleModel(Protocol):
    """A variant of the environment model: one obstacle in, its modelled prism out.

    ``name`` is what :class:`~mavplan.planning.footprint_sweep.SweepPlannerConfig` and the
    benchmarks call it.
    """

    name: str

    def prism(self, obstacle: LocalObstacle) -> LocalObstacle:
        """The obstacle as this model's prism (same height and name, modelled footprint)."""
        ...


def with_footprint(obstacle: LocalObstacle, shape: Polygon) -> LocalObstacle:
    """``obstacle`` with its footprint replaced by the exterior of ``shape`` (no holes: a prism
    of the model is solid)."""
    return replace(obstacle, footprint=Polygon(shape.exterior))


def model_environment(problem: Problem, model: ObstacleModel) -> Problem:
    """``problem`` with every obstacle replaced by ``model``'s prism of it.

    Parameters
    ----------
    problem : the planning problem, obstacles as read.
    model : the variant of the stage.

    Returns
    -------
    The same problem with modelled obstacles; ``problem`` itself when the model changes none.

    Examples
    --------
    >>> from shapely.geometry import Polygon
    >>> from mavplan.planning.environment import BoundingBox
    >>> o = LocalObstacle(Polygon([(0, 0), (4, 0), (0, 3)]), 20.0)
    >>> BoundingBox().prism(o).footprint.bounds
    (0.0, 0.0, 4.0, 3.0)
    """
    modelled = tuple(model.prism(o) for o in problem.obstacles)
    if all(m is o for m, o in zip(modelled, problem.obstacles)):
        return problem
    return replace(problem, obstacles=modelled)


def prism_vertices(obstacle: LocalObstacle) -> list[tuple[float, float, float]]:
    """The 3D vertices of an obstacle's prism (8 for a box, as the paper's matrix O_i).

    Parameters
    ----------
    obstacle : a modelled obstacle.

    Returns
    -------
    The footprint's ring at ground level, then at the obstacle's height.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> len(prism_vertices(LocalObstacle(box(0, 0, 1, 1), 10.0)))
    8
    """
    ring = list(obstacle.footprint.exterior.coords)[:-1]
    return [(x, y, 0.0) for x, y in ring] + [(x, y, obstacle.height) for x, y in ring]
