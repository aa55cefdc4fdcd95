"""The visiting-sequence package stays readable: short functions, modules well under 1,000 lines,
and no comment logging a measured time (measurements live in docs/benchmarks.md)."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "mavplan" / "planning" / "sequence"
MODULES = sorted(PACKAGE.glob("*.py"))
# A number with a time unit, or an "a -> b" speed-up, in a comment.
TIMING = re.compile(r"#.*(\d\s*(ms|s|sec|seconds)\b|\d\s*(->|→)\s*\d)")


def test_the_package_has_its_modules() -> None:
    names = {p.stem for p in MODULES}
    assert {"base", "costs", "aco", "local_search", "greedy", "default", "zamboni"} <= names


@pytest.mark.parametrize("module", MODULES, ids=lambda p: p.name)
def test_functions_are_at_most_100_lines_and_modules_under_1000(module: Path) -> None:
    source = module.read_text()
    assert source.count("\n") < 1000
    long = [
        (node.name, node.end_lineno - node.lineno + 1)
        for node in ast.walk(ast.parse(source))
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
        and node.end_lineno - node.lineno + 1 > 100
    ]
    assert long == []


@pytest.mark.parametrize("module", MODULES, ids=lambda p: p.name)
def test_no_comment_logs_a_timing(module: Path) -> None:
    hits = [line for line in module.read_text().splitlines() if TIMING.search(line)]
    assert hits == []


def test_the_timing_pattern_catches_a_logged_timing() -> None:
    assert TIMING.search("x = 1  # 1.19 -> 0.82 s on the big map")
    assert TIMING.search("# takes 30 ms")
    assert not TIMING.search("# (2N + 2)² matrix, k nearest")
