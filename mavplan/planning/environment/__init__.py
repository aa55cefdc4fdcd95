"""§3.1 of the paper: the environment model, buildings as 3D prisms, as one stage.

Input and output value :class:`~mavplan.planning.problem.LocalObstacle` (as read → as
modelled), contract :class:`ObstacleModel`, applied to a whole problem by
:func:`environment_model`. Variants:

=====================  ============================================  ===============
:class:`TrueFootprint`  the true footprint prism (mavplan's default)  :mod:`.footprint`
:class:`ConvexHull`    the convex hull prism                         :mod:`.hull`
:class:`BoundingBox`   the paper's axis-aligned 8-vertex box         :mod:`.box`
=====================  ============================================  ===============
"""

from __future__ import annotations

from typing import Literal

from ..problem import LocalObstacle, Problem
from .base import ObstacleModel, model_environment, prism_vertices
from .box import BoundingBox
from .footprint import TrueFootprint
from .hull import ConvexHull

ObstacleModelName = Literal["footprint", "hull", "box"]
OBSTACLE_MODELS: dict[str, ObstacleModel] = {
    m.name: m for m in (TrueFootprint(), ConvexHull(), BoundingBox())
}


def obstacle_model(model: ObstacleModelName | ObstacleModel) -> ObstacleModel:
    """The variant called ``model`` (a variant is returned as it is).

    Parameters
    ----------
    model : ``"footprint"``, ``"hull"``, ``"box"``, or an :class:`ObstacleModel`.

    Returns
    -------
    The variant.

    Examples
    --------
    >>> obstacle_model("box")
    BoundingBox(name='box')
    """
    if not isinstance(model, str):
        return model
    if model not in OBSTACLE_MODELS:
        known = ", ".join(sorted(OBSTACLE_MODELS))
        raise ValueError(f"unknown obstacle model {model!r}; choose one of {known}")
    return OBSTACLE_MODELS[model]


def environment_model(
    problem: Problem, model: ObstacleModelName | ObstacleModel = "footprint"
) -> Problem:
    """``problem`` with its obstacles modelled as ``model`` prisms (see :func:`model_environment`).

    Parameters
    ----------
    problem : the planning problem.
    model : a variant or its name.

    Returns
    -------
    The problem with modelled obstacles.

    Examples
    --------
    >>> from shapely.geometry import Polygon, box
    >>> from mavplan.camera import Imaging
    >>> from mavplan.model import Vehicle
    >>> ell = LocalObstacle(Polygon([(0, 0), (4, 0), (4, 1), (1, 1), (1, 3), (0, 3)]), 20.0)
    >>> p = Problem(box(-9, -9, 9, 9), (ell,), (0.0, 0.0), Imaging(40, 20, 30, 0, 0), Vehicle())
    >>> environment_model(p, "box").obstacles[0].footprint.area
    12.0
    """
    return model_environment(problem, obstacle_model(model))


__all__ = [
    "OBSTACLE_MODELS",
    "BoundingBox",
    "ConvexHull",
    "LocalObstacle",
    "ObstacleModel",
    "ObstacleModelName",
    "TrueFootprint",
    "environment_model",
    "model_environment",
    "obstacle_model",
    "prism_vertices",
]
