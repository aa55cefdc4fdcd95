"""The package's shape: data flows one way through its layers, with no import circle.

The graph is read from the source with :mod:`ast`, not from what happens to be imported at
run time: an import inside a function or under ``if TYPE_CHECKING:`` is a dependency too (it
only hides a circle from the interpreter). Importing ``mavplan.a.b`` also runs ``mavplan/a``'s
``__init__``, so an edge to a module is an edge to each package above it, except the packages
the importing module itself lives in (those are always being initialised already).

Data flows one way, through these layers (:data:`LAYERS`, lowest first); a module imports only
from its own layer and the ones below:

0. ``errors``, ``geodesy``, ``model``, ``camera``, ``progress`` — plain values and units;
1. ``inputs`` — reading the user's AOI, obstacles and zones;
2. ``planning``, ``metrics`` — the paper's stages in ENU metres, and the criteria of a plan;
3. ``baselines``, ``planners`` — the other planners, composed of the same stages;
4. ``mission`` — MAVLink items from a plan, and the path those items fly;
5. ``formats`` — mission files: ``.plan``, ``.waypoints``, GeoJSON, KML;
6. ``preview``, ``vehicle`` — pictures of a mission file, and uploading one;
7. ``pipeline``, ``flightlog``, ``cli`` — the commands (``flightlog``: a flown survey checked
   against its plan, re-planned by the pipeline).
"""

from __future__ import annotations

import ast
import io
import re
import tokenize
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "mavplan"

LAYERS = (
    ("errors", "geodesy", "model", "camera", "progress"),
    ("inputs",),
    ("planning", "metrics"),
    ("baselines", "planners"),
    ("mission",),
    ("formats",),
    ("preview", "vehicle"),
    ("pipeline", "flightlog", "cli"),
)
# Nothing in the planning stages speaks MAVLink, writes or reads files (a DEM reaches them as a
# GroundModel from mavplan.inputs.terrain) or knows a vehicle link.
PLANNING_MUST_NOT_IMPORT = ("pymavlink", "mavsdk", "rasterio", "mavplan.mission", "mavplan.formats",
                            "mavplan.vehicle", "mavplan.inputs.terrain")  # fmt: skip


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def is_package(path: Path) -> bool:
    return path.name == "__init__.py"


def modules() -> dict[str, Path]:
    return {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def imported_names(path: Path, name: str) -> set[str]:
    """Every module name ``path`` imports, anywhere in the file, relative imports resolved."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    package = name if is_package(path) else name.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                origin = ".".join([*base, node.module] if node.module else base)
            else:
                origin = node.module or ""
            found.add(origin)
            # ``from pkg import sub`` imports the module pkg.sub when there is one.
            found.update(f"{origin}.{alias.name}" for alias in node.names)
    return found


def import_graph() -> dict[str, set[str]]:
    """Module → the mavplan modules it depends on (see the module docstring for the rules)."""
    known = modules()
    graph: dict[str, set[str]] = {}
    for name, path in known.items():
        own = set(ancestors(name)) | ({name} if is_package(path) else set())
        edges: set[str] = set()
        for target in imported_names(path, name):
            if target not in known:
                continue
            edges.update(t for t in (target, *ancestors(target)) if t not in own)
        edges.discard(name)
        graph[name] = edges
    return graph


def ancestors(name: str) -> list[str]:
    parts = name.split(".")
    return [".".join(parts[:k]) for k in range(1, len(parts))]


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import circle as a path ``[a, b, …, a]``, or None (depth-first search)."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return [*path[path.index(nxt) :], nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        path.pop()
        state[node] = 2
        return None

    for start in sorted(graph):
        if start not in state and (cycle := visit(start)):
            return cycle
    return None


def test_cycle_finder_reports_the_circle_and_accepts_a_tree() -> None:
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b", "c"}, "b": {"c"}, "c": set()}) is None


def test_graph_sees_imports_inside_functions_and_relative_ones() -> None:
    graph = import_graph()
    assert "mavplan.planning.problem" in graph["mavplan.planning.free_space.base"]  # from ..problem
    assert "mavplan.formats" in graph["mavplan.preview.layers"]  # imported inside read_layers


def test_no_import_circle() -> None:
    cycle = find_cycle(import_graph())
    assert cycle is None, "import circle: " + " -> ".join(cycle or [])


def layer(name: str) -> int:
    """The layer of module ``mavplan.<top>[.…]`` (a module not in :data:`LAYERS` fails here)."""
    top = name.split(".")[1]
    found = [k for k, names in enumerate(LAYERS) if top in names]
    assert found, f"{name}: add mavplan.{top} to LAYERS in {Path(__file__).name}"
    return found[0]


def test_data_flows_one_way_through_the_layers() -> None:
    upward = sorted(
        f"{name} (layer {layer(name)}) imports {target} (layer {layer(target)})"
        for name, targets in import_graph().items()
        if name != "mavplan"
        for target in targets
        if layer(target) > layer(name)
    )
    assert upward == []


@pytest.mark.parametrize("name", sorted(n for n in modules() if n.startswith("mavplan.planning")))
def test_planning_imports_no_mavlink_files_or_vehicle(name: str) -> None:
    path = modules()[name]
    bad = sorted(
        target
        for target in imported_names(path, name)
        for banned in PLANNING_MUST_NOT_IMPORT
        if target == banned or target.startswith(banned + ".")
    )
    assert bad == [], f"{name} imports {bad}"


MAX_FUNCTION_LINES = 100
MAX_MODULE_LINES = 1000
# Known offenders: none left (the sequence stage's were split on issue 18's branch). An entry
# that no longer offends fails test_known_offenders_still_offend. Nothing is to be added here.
KNOWN_LONG_FUNCTIONS: frozenset[str] = frozenset()
KNOWN_LONG_MODULES: frozenset[str] = frozenset()


def function_lengths(path: Path, name: str) -> dict[str, int]:
    """``module.qualified.function`` → its lines, decorators and docstring included."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    found: dict[str, int] = {}

    def visit(node: ast.AST, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                qualified = f"{prefix}.{child.name}"
                if not isinstance(child, ast.ClassDef):
                    first = min([child.lineno, *(d.lineno for d in child.decorator_list)])
                    found[qualified] = (child.end_lineno or child.lineno) - first + 1
                visit(child, qualified)

    visit(tree, name)
    return found


def test_function_lengths_are_counted_with_decorators_and_nesting(tmp_path: Path) -> None:
    src = tmp_path / "m.py"
    src.write_text("@dec\ndef f():\n    def g():\n        pass\n    return g\n\n"
                   "class C:\n    def h(self):\n        pass\n")  # fmt: skip
    assert function_lengths(src, "m") == {"m.f": 5, "m.f.g": 2, "m.C.h": 2}


def test_no_function_over_100_lines() -> None:
    long = {
        f: n
        for name, path in modules().items()
        for f, n in function_lengths(path, name).items()
        if n > MAX_FUNCTION_LINES and f not in KNOWN_LONG_FUNCTIONS
    }
    assert long == {}, f"functions over {MAX_FUNCTION_LINES} lines: {long}"


def test_no_module_over_1000_lines() -> None:
    long = {
        name: n
        for name, path in modules().items()
        if (n := len(path.read_text(encoding="utf-8").splitlines())) > MAX_MODULE_LINES
        and name not in KNOWN_LONG_MODULES
    }
    assert long == {}, f"modules over {MAX_MODULE_LINES} lines: {long}"


def test_known_offenders_still_offend() -> None:
    """An allowlist entry whose offender has been split is deleted, not kept as a loophole."""
    lengths = {f: n for name, path in modules().items()
               for f, n in function_lengths(path, name).items()}  # fmt: skip
    fixed = sorted(f for f in KNOWN_LONG_FUNCTIONS if lengths.get(f, 0) <= MAX_FUNCTION_LINES)
    fixed += sorted(
        m for m in KNOWN_LONG_MODULES
        if m not in modules()
        or len(modules()[m].read_text(encoding="utf-8").splitlines()) <= MAX_MODULE_LINES
    )  # fmt: skip
    assert fixed == [], f"delete from the allowlists in {Path(__file__).name}: {fixed}"


# A number with a time unit, or an "a -> b" speed-up: a measurement, which belongs in
# benchmarks/ output and docs/benchmarks.md, not in the planner's comments or docstrings.
TIMING = re.compile(r"\d\s*(ms|s|sec|seconds)\b|\d\s*(->|→)\s*\d")


def logged_timings(source: str) -> list[str]:
    """The comments and docstrings of ``source`` that log a timing, as ``line: text``."""
    found = []
    for token in tokenize.generate_tokens(io.StringIO(source).readline):
        is_doc = token.type == tokenize.STRING and token.string.lstrip("rb").startswith('"""')
        if (token.type == tokenize.COMMENT or is_doc) and TIMING.search(token.string):
            found.append(f"{token.start[0]}: {token.string.strip()[:80]}")
    return found


def test_the_timing_pattern_catches_a_logged_timing() -> None:
    assert logged_timings("x = 1  # 1.19 -> 0.82 s on the big map\n")
    assert logged_timings('def f():\n    """Takes 30 ms."""\n')
    assert not logged_timings("x = '3 s'  # (2N + 2)² matrix, k nearest\n")


@pytest.mark.parametrize("name", sorted(n for n in modules() if n.startswith("mavplan.planning")))
def test_no_planning_comment_logs_a_timing(name: str) -> None:
    assert logged_timings(modules()[name].read_text(encoding="utf-8")) == []
