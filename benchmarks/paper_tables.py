"""The paper's evaluation (§4, Tables 1–3) reproduced: every planner on every map, in one process.

    python benchmarks/paper_tables.py [--seeds 5] [--paper-seeds N] [--quick] [--no-docs]

Planners: ``mavplan`` (default), ``paper`` (each stage as published), ``bcd`` (boustrophedon
cellular decomposition, the BCDH-CPP-like baseline) and ``grid`` (QGC-style serpentine), all from
:func:`mavplan.planners.get_planner`, run one after the other on the same :class:`Problem`.

Maps (``benchmarks/maps.py``, seeded): Table 1 / 2 — five rectangular AOIs (500 × 600 … 2000 ×
2000 m) at low / medium / high building density; Table 3 — five AOI shapes at medium density;
plus the real Helsinki centre map (``missions/helsinki_centre``) with a real camera
(sony-a6000-16mm at 60 m, 70 % / 70 % overlap). Synthetic maps use the paper's footprint: sweep
width F_w = 20 m, footprint length F_l = 30 m, no overlap, at 60 m, D_safe 10 m. Seed s is both
the map's seed and the planner's (ACO) seed.

Per (map, planner), over the seeds: median planning time (wall clock of ``plan()``), mean path
length, turns, path overlapping, sweeps, photos (docs/metrics.md), worst free-space coverage (of
the reachable free space, ``plan_metrics(..., space=free space, resolution=2.0)``), worst ground
coverage (of the AOI minus the footprints flown round, exact; ``benchmarks/ground_coverage.py``
has its detail), and the worst clearance breach (metres of path inside a D_safe zone,
``path_violations`` with ``obstacle_set(problem_obstacles(problem), d_safe)``; must be 0).
Ratios mavplan / baseline are per map, then averaged over maps. A planner that raises on a map is
reported as failed with its error.

Unless ``--no-docs``, the tables and PNG plots (``docs/img/``) are written into the generated
section of ``docs/benchmarks.md`` (between the ``paper_tables`` markers).
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import platform
import shlex
import statistics
import subprocess
import sys
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import shapely

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

from maps import (  # noqa: E402
    DENSITIES,
    SHAPES,
    TABLE1_SIZES,
    home_of,
    shape_map,
    table1_map,
)

from mavplan.camera import camera_imaging, camera_preset, footprint_imaging  # noqa: E402
from mavplan.metrics import plan_metrics, polyline  # noqa: E402
from mavplan.model import Plan, Vehicle  # noqa: E402
from mavplan.planners import get_planner  # noqa: E402
from mavplan.planning.clearance import (  # noqa: E402
    obstacle_set,
    path_violations,
    problem_obstacles,
)
from mavplan.planning.free_space import extract_free_space  # noqa: E402
from mavplan.planning.problem import Problem  # noqa: E402

PLANNERS = ("mavplan", "bcd", "grid", "paper")
BASELINES = ("bcd", "grid", "paper")
ALTITUDE_M = 60.0
D_SAFE_M = 10.0
COVERAGE_RESOLUTION_M = 2.0
DOCS = ROOT / "docs" / "benchmarks.md"
IMG = ROOT / "docs" / "img"
BEGIN, END = "<!-- paper_tables:begin -->", "<!-- paper_tables:end -->"
COLOURS = {"mavplan": "tab:blue", "bcd": "tab:orange", "grid": "tab:green", "paper": "tab:gray"}
# (key, label, how the seeds are combined, format)
METRICS = (
    ("time", "time s (median)", "median", "{:.2f}"),
    ("length", "length m", "mean", "{:,.0f}"),
    ("turns", "turns", "mean", "{:.0f}"),
    ("overlap", "overlap m", "mean", "{:,.0f}"),
    ("sweeps", "sweeps", "mean", "{:.0f}"),
    ("photos", "photos", "mean", "{:.0f}"),
    ("coverage", "free-space coverage (worst)", "min", "{:.4f}"),
    ("ground", "ground coverage (worst)", "min", "{:.4f}"),
    ("through", "through m (worst)", "max", "{:.1f}"),
)


@dataclass
class Cell:
    """One (map, planner): the per-seed runs and the errors of the seeds that failed."""

    runs: list[dict] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)

    def value(self, key: str, seeds: set[int] | None = None) -> float | None:
        """The seeds' runs combined as METRICS says (only ``seeds`` if given)."""
        how = {m[0]: m[2] for m in METRICS}[key]
        xs = [r[key] for r in self.runs if seeds is None or r["seed"] in seeds]
        if not xs:
            return None
        return {"median": statistics.median, "mean": statistics.fmean, "min": min, "max": max}[
            how
        ](xs)


@dataclass
class MapCase:
    table: str  # "1" (Tables 1 and 2), "3" or "real"
    name: str
    problems: list[Problem]
    targets: list = field(default_factory=list)  # each problem's free space
    cells: dict[str, Cell] = field(default_factory=dict)
    example: dict[str, Plan] = field(default_factory=dict)  # seed 0's plan per planner


# ---------------------------------------------------------------------------------------------
# Running


def synthetic_problem(area, buildings, seed: int) -> Problem:
    img = footprint_imaging(20.0, 30.0, ALTITUDE_M, 0.0, 0.0)
    return Problem(area, buildings, home_of(area), img, Vehicle(d_safe=D_SAFE_M), seed)


def helsinki_problem() -> Problem:
    from mavplan.inputs import read_area, read_obstacles
    from mavplan.pipeline import local_problem

    d = ROOT / "missions" / "helsinki_centre"
    area = read_area(d / "aoi.geojson")
    obstacles = read_obstacles(d / "buildings.geojson")
    img = camera_imaging(camera_preset("sony-a6000-16mm"), ALTITUDE_M)
    _, problem = local_problem(area, obstacles, img, Vehicle(d_safe=D_SAFE_M), (60.1655, 24.9385))
    return problem


def run_one(planner: str, problem: Problem, space) -> tuple[dict, Plan]:
    t0 = time.perf_counter()
    plan = get_planner(planner).plan(problem)
    elapsed = time.perf_counter() - t0
    m = plan_metrics(plan, speed=problem.vehicle.cruise_speed, space=space,
                     d_safe=problem.vehicle.d_safe, resolution=COVERAGE_RESOLUTION_M)  # fmt: skip
    rule = obstacle_set(problem_obstacles(problem), problem.vehicle.d_safe)
    bad = path_violations(rule, polyline(plan))
    return {
        "time": elapsed,
        "length": m.path_length_m,
        "turns": m.turns,
        "overlap": m.path_overlap_m,
        "sweeps": m.sweeps,
        "photos": m.photos,
        "coverage": m.free_space_coverage,
        "ground": m.ground.ground_coverage,
        "through": sum(v.length_m for v in bad),
        "timings": dict(plan.timings),
    }, plan


def run_case(case: MapCase, planners: tuple[str, ...], paper_seeds: int) -> None:
    for planner in planners:
        case.cells[planner] = Cell()
    for seed, (problem, space) in enumerate(zip(case.problems, case.targets)):
        for planner in planners:
            if planner == "paper" and seed >= paper_seeds:
                continue
            cell = case.cells[planner]
            try:
                result, plan = run_one(planner, problem, space)
            except Exception as exc:  # noqa: BLE001 - a failing planner is a result
                where = traceback.extract_tb(exc.__traceback__)[-1]
                cell.errors.append(
                    f"seed {seed}: {type(exc).__name__}: {exc} "
                    f"({Path(where.filename).name}:{where.lineno})"
                )
                continue
            cell.runs.append(result | {"seed": seed})
            if seed == 0:
                case.example[planner] = plan
        done = ", ".join(
            f"{p} {case.cells[p].runs[-1]['time']:.1f}s"
            for p in planners
            if case.cells[p].runs and len(case.cells[p].runs) + len(case.cells[p].errors) > seed
        )
        print(f"  {case.name} seed {seed}: {done}", file=sys.stderr, flush=True)


def build_cases(args) -> list[MapCase]:
    cases = []
    sizes = TABLE1_SIZES[:2] if args.quick else TABLE1_SIZES
    for w, h, hmax in sizes:
        for density in DENSITIES:
            name = f"{w:.0f}x{h:.0f}x{hmax:.0f} {density}"
            problems = [
                synthetic_problem(*table1_map(w, h, hmax, density, seed), seed)
                for seed in range(args.seeds)
            ]
            cases.append(MapCase("1", name, problems))
    scale = 0.4 if args.quick else 1.0
    for shape in SHAPES:
        problems = [
            synthetic_problem(*shape_map(shape, seed, scale), seed) for seed in range(args.seeds)
        ]
        cases.append(MapCase("3", shape, problems))
    if not args.no_helsinki:
        cases.append(MapCase("real", "Helsinki centre (a6000 16 mm, 60 m)", [helsinki_problem()]))
    if args.maps:
        cases = [c for c in cases if any(s in c.name for s in args.maps)]
    for c in cases:
        c.targets = [extract_free_space(p) for p in c.problems]
    return cases


# ---------------------------------------------------------------------------------------------
# Tables


def fmt(v: float | None, spec: str) -> str:
    return "—" if v is None else spec.format(v)


def ratio(case: MapCase, key: str, base: str) -> float | None:
    """mavplan's figure over the baseline's, on the seeds both planned (the paper variant may
    have run on fewer)."""
    mine, theirs = case.cells.get("mavplan", Cell()), case.cells.get(base, Cell())
    common = {r["seed"] for r in mine.runs} & {r["seed"] for r in theirs.runs}
    a, b = mine.value(key, common), theirs.value(key, common)
    # Below a metre of overlap (or a millisecond) the baseline's figure is ~0: no ratio.
    if a is None or b is None or b <= (1.0 if key == "overlap" else 1e-3 if key == "time" else 0):
        return None
    return a / b


def map_info(case: MapCase) -> str:
    p = case.problems[0]
    blocking = len(p.blocking_obstacles())
    frac = shapely.union_all([o.footprint for o in p.obstacles]).area / p.area.area
    return (
        f"{p.area.area / 1e6:.2f} km², {len(p.obstacles)} buildings "
        f"({frac:.0%} of the AOI, {len(p.obstacles) - blocking} overflown), seed 0"
    )


def metric_table(cases: list[MapCase], planners: tuple[str, ...], keys: tuple[str, ...]) -> str:
    """Markdown: one row per (map, planner), one column per metric."""
    spec = {m[0]: m for m in METRICS}
    head = ["map", "planner", "runs"] + [spec[k][1] for k in keys]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for case in cases:
        for planner in planners:
            cell = case.cells.get(planner)
            if cell is None:
                continue
            row = [case.name, planner, str(len(cell.runs))]
            row += [fmt(cell.value(k), spec[k][3]) for k in keys]
            lines.append("| " + " | ".join(row) + " |")
            for err in cell.errors:
                pad = " |" * (len(keys) - 1)
                lines.append(f"| {case.name} | {planner} | FAILED | {err} |{pad}")
    return "\n".join(lines)


RATIO_KEYS = ("time", "length", "turns", "overlap", "sweeps", "photos", "coverage", "ground")


def ratio_sections(label: str, cases: list[MapCase], bases: tuple[str, ...]):
    return [
        (f"{label} ratios mavplan / {b} (< 1: mavplan lower)", ratio_table(cases, (b,), RATIO_KEYS))
        for b in bases
    ]


def ratio_table(cases: list[MapCase], bases: tuple[str, ...], keys: tuple[str, ...]) -> str:
    """Markdown: mavplan / baseline per map and the mean over maps (< 1: mavplan is lower)."""
    spec = {m[0]: m for m in METRICS}
    head = ["map"] + [
        spec[k][1].split(" (")[0] + (f" m/{b}" if len(bases) > 1 else "")
        for b in bases
        for k in keys
    ]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    sums: dict[tuple[str, str], list[float]] = {}
    for case in cases:
        row = [case.name]
        for b in bases:
            for k in keys:
                r = ratio(case, k, b)
                row.append(fmt(r, "{:.3f}"))
                if r is not None:
                    sums.setdefault((b, k), []).append(r)
        lines.append("| " + " | ".join(row) + " |")
    row = ["**mean**"]
    for b in bases:
        for k in keys:
            xs = sums.get((b, k))
            row.append(f"**{statistics.fmean(xs):.3f}**" if xs else "—")
    lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def mean_ratio(cases: list[MapCase], key: str, base: str) -> float | None:
    xs = [r for c in cases if (r := ratio(c, key, base)) is not None]
    return statistics.fmean(xs) if xs else None


def print_md(text: str) -> None:
    """Markdown tables to the terminal, columns aligned."""
    rows = [line for line in text.splitlines()]
    cells = [[c.strip() for c in r.strip("|").split("|")] for r in rows if not r.startswith("|--")]
    cells = [r for r in cells if r]
    n = max(len(r) for r in cells)
    cells = [r + [""] * (n - len(r)) for r in cells]
    widths = [max(len(r[i]) for r in cells) for i in range(n)]
    for r in cells:
        print("  ".join(c.rjust(w) if i else c.ljust(w) for i, (c, w) in enumerate(zip(r, widths))))


# ---------------------------------------------------------------------------------------------
# Plots


def bar_chart(cases, planners, keys, path: Path, title: str) -> None:
    import matplotlib.pyplot as plt

    spec = {m[0]: m for m in METRICS}
    fig, axes = plt.subplots(len(keys), 1, figsize=(max(8, 0.8 * len(cases) + 3), 2.6 * len(keys)),
                             squeeze=False)  # fmt: skip
    x = np.arange(len(cases))
    w = 0.8 / len(planners)
    for ax, key in zip(axes[:, 0], keys):
        for i, planner in enumerate(planners):
            ys = [c.cells[planner].value(key) if planner in c.cells else None for c in cases]
            ys = [np.nan if y is None else y for y in ys]
            ax.bar(x + (i - (len(planners) - 1) / 2) * w, ys, w, label=planner,
                   color=COLOURS[planner])  # fmt: skip
        ax.set_ylabel(spec[key][1])
        ax.set_xticks(x, [c.name for c in cases], rotation=30, ha="right", fontsize=8)
        ax.grid(axis="y", alpha=0.3)
    axes[0, 0].legend(ncol=len(planners), fontsize=8)
    axes[0, 0].set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def side_by_side(case: MapCase, planners, path: Path) -> None:
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon as Patch

    problem = case.problems[0]
    shown = [p for p in planners if p in case.example]
    fig, axes = plt.subplots(1, len(shown), figsize=(4.6 * len(shown), 5.2), squeeze=False)
    level = problem.altitude - problem.vehicle.d_safe
    for ax, planner in zip(axes[0], shown):
        plan = case.example[planner]
        ax.add_patch(Patch(np.asarray(problem.area.exterior.coords), fill=False, lw=1.2,
                           ec="black"))  # fmt: skip
        for ring in problem.area.interiors:
            ax.add_patch(Patch(np.asarray(ring.coords), fc="black", alpha=0.4))
        for o in problem.obstacles:
            tall = o.height > level
            ax.add_patch(Patch(np.asarray(o.footprint.exterior.coords), lw=0,
                               fc="dimgray" if tall else "silver",
                               alpha=0.9 if tall else 0.6))  # fmt: skip
        for leg in plan.legs:
            xy = np.asarray(leg.points)[:, :2]
            if leg.kind == "sweep":
                ax.plot(xy[:, 0], xy[:, 1], color="tab:blue", lw=0.7)
            else:
                ax.plot(xy[:, 0], xy[:, 1], color="tab:red", lw=0.6, alpha=0.8)
        r = case.cells[planner].runs[0]
        ax.set_title(f"{planner}: {r['length'] / 1000:.1f} km, {r['turns']} turns,\n"
                     f"{r['sweeps']} sweeps, ground {r['ground']:.4f}, free space "
                     f"{r['coverage']:.4f}", fontsize=9)  # fmt: skip
        ax.set_aspect("equal")
        ax.autoscale_view()
        ax.tick_params(labelsize=7)
    fig.suptitle(f"{case.name}, seed 0 — blue: sweeps (camera on), red: connections; "
                 f"dark: buildings above the flight level, light: overflown",
                 fontsize=9)  # fmt: skip
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


# ---------------------------------------------------------------------------------------------
# Machine and docs


def fresh_process_times(seeds: int, rounds: int = 2) -> list[float]:
    """mavplan's time on the 2000 x 2000 m high-density maps as a user gets it: a new process
    (``mavplan plan`` plans one survey per process, where this run's own process has grown with
    every plan before). Returns the sorted per-map medians over ``rounds``."""
    out = subprocess.run(
        [sys.executable, __file__, "--time-largest", str(seeds), str(rounds)],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    return json.loads(out.stdout.strip().splitlines()[-1])


def _time_largest(seeds: int, rounds: int) -> None:
    w, h, hmax = TABLE1_SIZES[-1]
    problems = [synthetic_problem(*table1_map(w, h, hmax, "high", s), s) for s in range(seeds)]
    times: list[list[float]] = [[] for _ in problems]
    for _ in range(rounds):
        for k, problem in enumerate(problems):
            t = time.perf_counter()
            get_planner("mavplan").plan(problem)
            times[k].append(time.perf_counter() - t)
    print(json.dumps(sorted(statistics.median(v) for v in times)))


def machine() -> dict:
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        nproc = subprocess.run(["nproc"], capture_output=True, text=True).stdout.strip()
    except OSError:
        nproc = str(os.cpu_count())
    return {
        "nproc": nproc,
        "cpu": cpu,
        "python": platform.python_version(),
        "shapely": shapely.__version__,
        "numpy": np.__version__,
    }


def host_speed() -> str:
    """This host's speed right now, to read absolute times against: a virtual machine's host
    varies (on ours by 2-3x over an hour), and planning is partly memory-bandwidth bound."""
    block = np.ones(25_000_000)  # 200 MB
    block.copy()  # first touch: page faults, not bandwidth
    t0 = time.perf_counter()
    block.copy()
    copy_gbs = block.nbytes / (time.perf_counter() - t0) / 1e9
    t0 = time.perf_counter()
    total = 0
    for i in range(3_000_000):
        total += i
    loop = time.perf_counter() - t0
    return f"memory copy {copy_gbs:.1f} GB/s, a 3M-step Python loop {loop:.2f} s"


def uptime() -> str:
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    except OSError:
        return "load average: " + ", ".join(f"{x:.2f}" for x in os.getloadavg())


def write_section(path: Path, begin: str, end: str, body: str) -> None:
    """Replace the text between ``begin`` and ``end`` in ``path`` (append the pair if absent)."""
    text = path.read_text() if path.exists() else "# Benchmarks\n"
    block = f"{begin}\n{body.rstrip()}\n{end}"
    if begin in text and end in text:
        pre, rest = text.split(begin, 1)
        _, post = rest.split(end, 1)
        text = pre + block + post
    else:
        text = text.rstrip() + "\n\n" + block + "\n"
    path.write_text(text)


# ---------------------------------------------------------------------------------------------


def main() -> None:
    if len(sys.argv) == 4 and sys.argv[1] == "--time-largest":  # fresh_process_times' child
        _time_largest(int(sys.argv[2]), int(sys.argv[3]))
        return
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=5, help="seeds (maps) per synthetic map kind")
    ap.add_argument("--paper-seeds", type=int, default=None,
                    help="the (slow) paper variant on the first N seeds only (default: all)")
    ap.add_argument("--quick", action="store_true",
                    help="1 seed, the two smallest Table 1 sizes, Table 3 shapes at 0.4 scale")
    ap.add_argument("--planners", nargs="+", default=list(PLANNERS), choices=PLANNERS)
    ap.add_argument("--maps", nargs="+", help="only maps whose name contains one of these")
    ap.add_argument("--no-helsinki", action="store_true")
    ap.add_argument("--no-docs", action="store_true", help="print only")
    args = ap.parse_args()
    if args.quick:
        args.seeds = 1
    paper_seeds = args.seeds if args.paper_seeds is None else args.paper_seeds
    planners = tuple(p for p in PLANNERS if p in args.planners)
    bases = tuple(b for b in BASELINES if b in planners)
    command = "python benchmarks/paper_tables.py " + shlex.join(sys.argv[1:])
    started = dt.datetime.now(dt.timezone.utc)
    load_before = uptime()
    speed_before = host_speed()
    t_all = time.perf_counter()

    cases = build_cases(args)
    for case in cases:
        run_case(case, planners, paper_seeds if case.table != "real" else 1)
    wall = time.perf_counter() - t_all
    load_after = uptime()
    speed_after = host_speed()

    t1 = [c for c in cases if c.table == "1"]
    t3 = [c for c in cases if c.table == "3"]
    real = [c for c in cases if c.table == "real"]
    all_keys = ("time", "length", "turns", "overlap", "sweeps", "photos", "coverage", "ground",
                "through")
    sections: list[tuple[str, str]] = []
    if t1:
        sections.append(("Table 1 equivalent: rectangular AOIs × building density (time, length, "
                         "turns, coverage, clearance)",
                         metric_table(t1, planners, all_keys)))  # fmt: skip
        sections.append(("Table 2 equivalent: path overlapping (m) on the Table 1 maps",
                         metric_table(t1, planners, ("overlap",))))  # fmt: skip
        sections += ratio_sections("Table 1/2", t1, bases)
    if t3:
        sections.append(("Table 3 equivalent: AOI shapes, medium density",
                         metric_table(t3, planners, all_keys)))  # fmt: skip
        sections += ratio_sections("Table 3", t3, bases)
    if real:
        sections.append(("Real map: Helsinki centre, sony-a6000-16mm at 60 m, 70 %/70 % overlap",
                         metric_table(real, planners, all_keys)))  # fmt: skip
        sections += ratio_sections("Helsinki", real, bases)

    # Acceptance figures.
    summary = []
    if t1 and "bcd" in planners:
        for key in ("length", "turns"):
            r = mean_ratio(t1, key, "bcd")
            if r is not None:
                verdict = "≤ 1: at most bcd's" if r <= 1.0 else "> 1: MORE than bcd's"
                summary.append(f"Table 1 maps: mavplan / bcd {key}, mean over the maps = "
                               f"{r:.3f} ({verdict} on average)")  # fmt: skip
    if t1 or t3:
        covs = [r["coverage"] for c in t1 + t3 for r in c.cells["mavplan"].runs]
        if covs:
            summary.append(f"mavplan free-space coverage, worst over all synthetic runs: "
                           f"{min(covs):.4f}")  # fmt: skip
    through = {p: max((r["through"] for c in cases for r in c.cells[p].runs), default=None)
               for p in planners}  # fmt: skip
    summary.append("clearance, worst metres of path inside a D_safe zone: "
                   + ", ".join(f"{p} {fmt(v, '{:.1f}')}" for p, v in through.items()))  # fmt: skip
    failures = [(c.name, p, e) for c in cases for p, cell in c.cells.items() for e in cell.errors]
    summary.append(f"failed runs: {len(failures)}")
    big = [c for c in t1 if c.name.startswith("2000x2000") and c.name.endswith("high")]
    if big:
        cell = big[0].cells["mavplan"]
        times = sorted(r["time"] for r in cell.runs)
        if times:
            med = statistics.median(times)
            summary.append(f"2000x2000 high density: mavplan median {med:.2f} s "
                           f"over {len(times)} seeds ({', '.join(f'{t:.2f}' for t in times)}); "
                           f"goal ≤ 2 s")  # fmt: skip
            stages: dict[str, list[float]] = {}
            for r in cell.runs:
                for k, v in r["timings"].items():
                    stages.setdefault(k, []).append(v)
            summary.append("  its stages (median s): " + ", ".join(
                f"{k} {statistics.median(v):.2f}" for k, v in stages.items()))  # fmt: skip
        for p in planners:
            if p != "mavplan" and big[0].cells[p].runs:
                ts = [r["time"] for r in big[0].cells[p].runs]
                summary.append(f"  {p}: median {statistics.median(ts):.2f} s")
        ts = fresh_process_times(len(big[0].problems))
        summary.append(f"  mavplan in a new process: median "
                       f"{statistics.median(ts):.2f} s ({', '.join(f'{t:.2f}' for t in ts)})")

    for title, table in sections:
        print(f"\n## {title}")
        print_md(table)
    print("\n## Summary")
    for line in summary:
        print(line)
    for name, p, e in failures:
        print(f"FAILED {name} / {p}: {e}")
    print(f"\nwall time {wall:.0f} s; load before: {load_before}; after: {load_after}")
    print(f"host speed before: {speed_before}; after: {speed_after}")

    if args.no_docs:
        return
    import matplotlib

    matplotlib.use("Agg")
    IMG.mkdir(parents=True, exist_ok=True)
    plots = []
    if t1:
        bar_chart(t1, planners, ("time", "length", "turns"), IMG / "table1.png",
                  "Table 1 maps: median time, mean path length, mean turns")  # fmt: skip
        bar_chart(t1, planners, ("overlap",), IMG / "table2.png",
                  "Table 2: mean path overlapping (m)")  # fmt: skip
        plots += [("Table 1", "table1.png"), ("Table 2", "table2.png")]
        mid = next((c for c in t1 if c.name.startswith("1000x1200") and "medium" in c.name), t1[0])
        side_by_side(mid, planners, IMG / "plans_table1.png")
        plots.append((f"{mid.name}, seed 0, one plan per planner", "plans_table1.png"))
    if t3:
        bar_chart(t3, planners, ("time", "length", "turns", "overlap"), IMG / "table3.png",
                  "Table 3 shapes: median time, mean path length, turns, overlapping")  # fmt: skip
        plots.append(("Table 3", "table3.png"))
        irr = next((c for c in t3 if c.name == "irregular"), t3[-1])
        side_by_side(irr, planners, IMG / "plans_table3.png")
        plots.append((f"{irr.name} AOI, seed 0, one plan per planner", "plans_table3.png"))
    if real:
        side_by_side(real[0], planners, IMG / "plans_helsinki.png")
        plots.append(("Helsinki centre, one plan per planner", "plans_helsinki.png"))

    m = machine()
    nice = f"nice -n {os.nice(0)} " if os.nice(0) > 0 else ""
    info = {c.name: map_info(c) for c in cases}
    body = [
        "_Generated by `benchmarks/paper_tables.py`; do not edit by hand between the markers._",
        "",
        f"* command: `{nice}{command.strip()}`",
        f"* date: {started:%Y-%m-%d %H:%M} UTC, wall time {wall / 60:.1f} min",
        f"* machine: {m['nproc']} cores ({m['cpu']}), Python {m['python']}, shapely "
        f"{m['shapely']}, numpy {m['numpy']}",
        f"* load (`uptime`) before: `{load_before}`; after: `{load_after}`",
        f"* host speed before: {speed_before}; after: {speed_after}",
        f"* seeds: {args.seeds} per synthetic map (paper variant: {min(paper_seeds, args.seeds)}); "
        f"Helsinki: 1 run",
        "* aggregation over seeds: time median, coverages worst, clearance worst, the rest mean",
        "",
        "Maps (seed 0):",
        "",
    ]
    body += [f"* {name}: {text}" for name, text in info.items()]
    body += ["", "### Summary", ""] + [f"* {line.strip()}" for line in summary]
    body += [f"* FAILED {n} / {p}: {e}" for n, p, e in failures]
    for title, table in sections:
        body += ["", f"### {title}", "", table]
    body += ["", "### Plots", ""]
    body += [f"{title}:\n\n![{title}](img/{png})\n" for title, png in plots]
    write_section(DOCS, BEGIN, END, "\n".join(body))
    print(f"wrote {DOCS.relative_to(ROOT)} and {len(plots)} plots in {IMG.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
