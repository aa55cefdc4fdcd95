"""The planner's tree shows its pipeline: each paper stage with variants is a subpackage whose
``base.py`` holds the stage's contract, a Protocol the package exports with its input and output
values (timing comments and module lengths: test_architecture.py)."""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Protocol

import pytest

PLANNING = Path(__file__).resolve().parents[1] / "mavplan" / "planning"
# stage package -> (its Protocol, its input value, its output value)
STAGES = {
    "environment": ("ObstacleModel", "LocalObstacle", "LocalObstacle"),
    "free_space": ("FreeSpaceExtractor", "Problem", "FreeSpaceModel"),
    "direction": ("DirectionRanker", "DirectionProblem", "DirectionChoice"),
    "sequence": ("SweepOrderer", "SequenceProblem", "SweepOrder"),
    "waypoint_graph": ("Connections", "GraphContext", "Connection"),
}


@pytest.mark.parametrize("stage", sorted(STAGES))
def test_each_stage_package_exports_its_contract(stage: str) -> None:
    assert (PLANNING / stage / "base.py").is_file()
    package = importlib.import_module(f"mavplan.planning.{stage}")
    protocol, given, returned = STAGES[stage]
    assert Protocol in getattr(package, protocol).__mro__
    if given != "Problem":  # the planning problem is every stage's, from planning.problem
        assert given in package.__all__
    assert returned in package.__all__ and protocol in package.__all__


def test_the_sequence_package_has_its_modules() -> None:
    names = {p.stem for p in (PLANNING / "sequence").glob("*.py")}
    assert {"base", "costs", "aco", "local_search", "greedy", "default", "zamboni"} <= names
