"""The planner registry: the names ``--planner`` and the benchmarks take.

It sits above :mod:`mavplan.planning` and :mod:`mavplan.baselines` so that the planning stages
never import the baselines that are built from them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

from .baselines import BcdPlanner, GridPlanner
from .errors import InputError
from .planning.footprint_sweep import PAPER, FootprintSweepPlanner
from .planning.problem import Planner

PLANNERS: dict[str, Callable[[], Planner]] = {
    "mavplan": FootprintSweepPlanner,
    "paper": lambda: FootprintSweepPlanner(PAPER, "paper"),
    "bcd": BcdPlanner,
    "grid": GridPlanner,
}


def get_planner(name: str, *, wall_passes: bool = True) -> Planner:
    """A fresh planner by name; an unknown name is an input error listing the choices.

    Parameters
    ----------
    name : a key of :data:`PLANNERS`.
    wall_passes : False turns ``mavplan``'s wall passes off
        (:mod:`.planning.sweep_fitting.wall_passes`);
        the other planners fly none either way.

    Returns
    -------
    The planner.

    Examples
    --------
    >>> get_planner("mavplan", wall_passes=False).config.wall_passes
    False
    """
    try:
        planner = PLANNERS[name]()
    except KeyError:
        raise InputError(
            f"unknown planner '{name}'; choose one of: {', '.join(sorted(PLANNERS))}"
        ) from None
    if not wall_passes and isinstance(planner, FootprintSweepPlanner):
        planner = FootprintSweepPlanner(replace(planner.config, wall_passes=False), planner.name)
    return planner


__all__ = ["PLANNERS", "get_planner"]
