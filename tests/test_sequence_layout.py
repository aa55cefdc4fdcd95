"""The visiting-sequence package: its modules, and no comment logging a measured time
(measurements live in docs/benchmarks.md; function and module lengths: test_architecture.py)."""

from __future__ import annotations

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
def test_no_comment_logs_a_timing(module: Path) -> None:
    hits = [line for line in module.read_text().splitlines() if TIMING.search(line)]
    assert hits == []


def test_the_timing_pattern_catches_a_logged_timing() -> None:
    assert TIMING.search("x = 1  # 1.19 -> 0.82 s on the big map")
    assert TIMING.search("# takes 30 ms")
    assert not TIMING.search("# (2N + 2)² matrix, k nearest")
