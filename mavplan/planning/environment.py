"""Environment model (paper §3.1): buildings as 3D obstacles.

The paper models every building as a convex prism with eight vertices, O_i = the box
[x_min, x_max] × [y_min, y_max] × [0, h] of its elevation data. That over-approximates L-, U- and
courtyard-shaped city blocks, which costs coverage (the yard is never imaged) and path length
(detours around air). mavplan keeps the choice:

* ``"box"`` — the paper's axis-aligned 8-vertex box;
* ``"hull"`` — the convex hull prism (the paper's "convex obstacles");
* ``"footprint"`` — the true footprint prism (default: measured better, see benchmarks).

No-fly zones are prisms of unbounded height in every model.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Literal

from shapely.geometry import Polygon, box

from .problem import LocalObstacle, Problem

ObstacleModel = Literal["footprint", "hull", "box"]


def model_obstacle(obstacle: LocalObstacle, model: ObstacleModel) -> LocalObstacle:
    if model == "footprint":
        return obstacle
    if model == "hull":
        shape = obstacle.footprint.convex_hull
    elif model == "box":
        shape = box(*obstacle.footprint.bounds)
    else:
        raise ValueError(f"unknown obstacle model {model!r}")
    return replace(obstacle, footprint=Polygon(shape.exterior))


def environment_model(problem: Problem, model: ObstacleModel = "footprint") -> Problem:
    """``problem`` with its obstacles modelled as ``model`` prisms."""
    if model == "footprint":
        return problem
    return replace(problem, obstacles=tuple(model_obstacle(o, model) for o in problem.obstacles))


def prism_vertices(obstacle: LocalObstacle) -> list[tuple[float, float, float]]:
    """The 3D vertices of an obstacle's prism (8 for a box, as the paper's matrix O_i)."""
    ring = list(obstacle.footprint.exterior.coords)[:-1]
    return [(x, y, 0.0) for x, y in ring] + [(x, y, obstacle.height) for x, y in ring]
