"""The planning stages, in ENU metres. Nothing here imports MAVLink or writes files.

Each planner implements :class:`~mavplan.planning.problem.Planner`; :func:`get_planner` picks one
by the name the CLI and the benchmarks use.
"""

from __future__ import annotations

from collections.abc import Callable

from ..errors import InputError
from .footprint_sweep import PAPER, FootprintSweepPlanner
from .grid import GridPlanner
from .problem import Planner, Problem

PLANNERS: dict[str, Callable[[], Planner]] = {
    "mavplan": FootprintSweepPlanner,
    "paper": lambda: FootprintSweepPlanner(PAPER, "paper"),
    "grid": GridPlanner,
}


def get_planner(name: str) -> Planner:
    try:
        return PLANNERS[name]()
    except KeyError:
        raise InputError(
            f"unknown planner '{name}'; choose one of: {', '.join(sorted(PLANNERS))}"
        ) from None


__all__ = ["PLANNERS", "Planner", "Problem", "get_planner"]
