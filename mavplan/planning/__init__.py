"""The planning stages, in ENU metres. Nothing here imports MAVLink or writes files.

Each planner implements :class:`~mavplan.planning.problem.Planner`; :func:`get_planner` picks one
by the name the CLI and the benchmarks use.
"""

from __future__ import annotations

from ..errors import InputError
from .grid import GridPlanner
from .problem import Planner, Problem

PLANNERS: dict[str, type] = {"grid": GridPlanner}


def get_planner(name: str) -> Planner:
    try:
        return PLANNERS[name]()
    except KeyError:
        raise InputError(
            f"unknown planner '{name}'; choose one of: {', '.join(sorted(PLANNERS))}"
        ) from None


__all__ = ["PLANNERS", "Planner", "Problem", "get_planner"]
