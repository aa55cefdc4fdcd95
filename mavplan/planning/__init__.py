"""The planning stages, in ENU metres. Nothing here imports MAVLink or writes files.

Each planner implements :class:`~mavplan.planning.problem.Planner`; the registry that picks one
by the name the CLI and the benchmarks use is :mod:`mavplan.planners` (it also holds the
baselines of :mod:`mavplan.baselines`, which depend on these stages, never the reverse).
"""

from __future__ import annotations

from .problem import Planner, Problem

__all__ = ["Planner", "Problem"]
