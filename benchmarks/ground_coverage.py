"""Ground coverage of every planner: the paper's maps, perimeter blocks, real cities.

    python benchmarks/ground_coverage.py [--seeds 2] [--quick] [--planners ...] [--maps ...]
                                         [--no-docs]

What share of the *ground to image* (the AOI minus the footprints flown round, D_safe rings
included; ``mavplan.metrics.ground_coverage``, exact polygons) the photos of each planner's plan
cover, against the share that is *attainable* (within half the footprint's shorter side of the
flight space) and the planners' own figure, the *free-space coverage* (the reachable free space
on a 2 m raster, as ``paper_tables.py``). The dark rest is split by reason: beside walls,
unreachable pockets (courtyards), slivers, as a share of the ground.

Maps (``benchmarks/maps.py``, seeded; seed s is the map's and the planner's seed):

* ``Table 1 low / medium / high``: the paper's rectangles (500 × 600 … 2000 × 2000 m) at one
  density each, flown at 60 m;
* ``Table 3 shapes``: square, rectangle, convex, L-shaped, irregular, medium density, 60 m;
* ``perimeter blocks WxH``: :func:`maps.perimeter_blocks`, flown at 30 m (every wall is flown
  round) and the larger size also at 35 m (walls over 25 m are);
* maps it was not tuned on (seeds from 100): ``grid with towers``: :func:`maps.grid_towers`, a
  Manhattan-like grid (buildings 15–45 m, a tenth towers of 80–160 m) flown at 60 m;
  ``low-rise with tall blocks``: :func:`maps.lowrise_towers`, terraced rows of 7–13 m with 3–6
  blocks of 30–70 m, flown at 25 m;
* real maps: Helsinki centre (``missions/helsinki_centre``) at 60 m and 35 m; Rotterdam
  Delfshaven (``../shared/data/rotterdam_delfshaven``, when present: its licence is not stated,
  so it is read from there, never copied; home 20 m beyond its south-west corner) at 35 m and
  25 m.

Two imaging settings on every map: ``0 %`` — the paper's footprint (F_w 20 m × F_l 30 m), no
overlap; ``camera`` — a sony-a6000-16mm at the map's flight level, 70 % / 70 % overlap (the
defaults). D_safe 10 m. Per (map, setting, planner): the mean over the runs (maps × seeds) of
each figure, the worst ground coverage, and the mean path length.

Unless ``--no-docs``, the tables go into the generated section of ``docs/benchmarks.md``
(between the ``ground_coverage`` markers).
"""

from __future__ import annotations

import argparse
import datetime as dt
import shlex
import statistics
import sys
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

from maps import (  # noqa: E402
    GRID_ALTITUDE_M,
    LOWRISE_ALTITUDE_M,
    PERIMETER_ALTITUDE_M,
    PERIMETER_SIZES,
    SHAPES,
    TABLE1_SIZES,
    grid_towers,
    home_of,
    lowrise_towers,
    perimeter_blocks,
    shape_map,
    table1_map,
)
from paper_tables import uptime, write_section  # noqa: E402

from mavplan.camera import camera_imaging, camera_preset, footprint_imaging  # noqa: E402
from mavplan.metrics import plan_metrics  # noqa: E402
from mavplan.model import Vehicle  # noqa: E402
from mavplan.planners import get_planner  # noqa: E402
from mavplan.planning.free_space import extract_free_space  # noqa: E402
from mavplan.planning.problem import Problem  # noqa: E402

PLANNERS = ("mavplan", "paper", "bcd", "grid")
SETTINGS = ("0 %", "camera")
CAMERA = "sony-a6000-16mm"
D_SAFE_M = 10.0
PAPER_ALTITUDE_M = 60.0
RESOLUTION_M = 2.0
SHARED = ROOT.parent / "shared" / "data"
DOCS = ROOT / "docs" / "benchmarks.md"
BEGIN, END = "<!-- ground_coverage:begin -->", "<!-- ground_coverage:end -->"
DARK = ("beside_walls", "unreachable_pockets", "slivers")
NEW_SEEDS = 100  # the first seed of the maps the planner was not tuned on


@dataclass
class Case:
    """One row family: a name and a function that builds its problems for a setting."""

    name: str
    build: Callable[[str], list[Problem]]  # setting -> its problems
    runs: dict[tuple[str, str], list[dict]] = field(default_factory=dict)
    errors: dict[tuple[str, str], list[str]] = field(default_factory=dict)


def imaging(setting: str, altitude: float):
    if setting == "0 %":
        return footprint_imaging(20.0, 30.0, altitude, 0.0, 0.0)
    return camera_imaging(camera_preset(CAMERA), altitude)


def local(area, buildings, setting: str, altitude: float, seed: int) -> Problem:
    return Problem(area, buildings, home_of(area), imaging(setting, altitude),
                   Vehicle(d_safe=D_SAFE_M), seed)  # fmt: skip


def real(folder: Path, altitude: float, home: tuple[float, float] | None):
    """A real map's problems (one) for a setting, or None when its data is absent."""
    from mavplan.inputs import read_area, read_obstacles
    from mavplan.pipeline import local_problem

    if not (folder / "aoi.geojson").exists():
        return None
    area = read_area(folder / "aoi.geojson")
    obstacles = read_obstacles(folder / "buildings.geojson")

    def build(setting: str) -> list[Problem]:
        img = imaging(setting, altitude)
        _, problem = local_problem(area, obstacles, img, Vehicle(d_safe=D_SAFE_M), home)
        # Without a given home: the synthetic maps' (20 m beyond the AOI's south-west corner).
        return [problem if home else replace(problem, home=home_of(problem.area))]

    return build


def cases(seeds: int, quick: bool) -> list[Case]:
    table1 = TABLE1_SIZES[:2] if quick else TABLE1_SIZES
    scale = 0.4 if quick else 1.0
    out = []
    for density in ("low", "medium", "high"):
        out.append(Case(f"Table 1 {density} ({len(table1)} sizes, 60 m)", lambda st, d=density: [
            local(*table1_map(w, h, hmax, d, s), st, PAPER_ALTITUDE_M, s)
            for w, h, hmax in table1 for s in range(seeds)]))  # fmt: skip
    out.append(Case(f"Table 3 shapes ({len(SHAPES)}, 60 m)", lambda st: [
        local(*shape_map(shape, s, scale), st, PAPER_ALTITUDE_M, s)
        for shape in SHAPES for s in range(seeds)]))  # fmt: skip
    sizes = PERIMETER_SIZES[:1] if quick else PERIMETER_SIZES
    for (w, h), alt in [(size, PERIMETER_ALTITUDE_M) for size in sizes] + [(sizes[-1], 35.0)]:
        out.append(Case(f"perimeter blocks {w:.0f}x{h:.0f} ({alt:.0f} m)",
                        lambda st, w=w, h=h, alt=alt: [
            local(*perimeter_blocks(w, h, seed=s), st, alt, s)
            for s in range(seeds)]))  # fmt: skip
    # Generators the planner was not tuned on, on seeds no other benchmark uses.
    new_size = (400.0, 300.0) if quick else (600.0, 500.0)
    for label, make, alt in (("grid with towers", grid_towers, GRID_ALTITUDE_M),
                             ("low-rise with tall blocks", lowrise_towers, LOWRISE_ALTITUDE_M)):
        out.append(Case(f"{label} {new_size[0]:.0f}x{new_size[1]:.0f} ({alt:.0f} m)",
                        lambda st, make=make, alt=alt: [
            local(*make(*new_size, seed=NEW_SEEDS + s), st, alt, NEW_SEEDS + s)
            for s in range(seeds)]))  # fmt: skip
    for folder, home, alts in (
        (ROOT / "missions" / "helsinki_centre", (60.1655, 24.9385), (60.0, 35.0)),
        (SHARED / "rotterdam_delfshaven", None, (35.0, 25.0)),
    ):
        for alt in alts:
            build = real(folder, alt, home)
            if build is not None:
                name = folder.name.replace("_", " ").capitalize()
                out.append(Case(f"{name} ({alt:.0f} m)", build))
    return out


def run_one(planner: str, problem: Problem) -> dict:
    t0 = time.perf_counter()
    plan = get_planner(planner).plan(problem)
    elapsed = time.perf_counter() - t0
    space = extract_free_space(problem)
    t0 = time.perf_counter()
    m = plan_metrics(plan, speed=problem.vehicle.cruise_speed, space=space,
                     d_safe=problem.vehicle.d_safe, resolution=RESOLUTION_M)  # fmt: skip
    g = m.ground
    return {
        "ground": g.ground_coverage,
        "attainable": g.attainable,
        "free": m.free_space_coverage,
        **{d: getattr(g, f"dark_{d}_m2") / g.ground_m2 for d in DARK},
        "length": m.path_length_m,
        "time": elapsed,
        "metrics_time": time.perf_counter() - t0,
    }


def run(case: Case, planners: tuple[str, ...]) -> None:
    for setting in SETTINGS:
        problems = case.build(setting)
        for planner in planners:
            key = (setting, planner)
            case.runs[key], case.errors[key] = [], []
            for k, problem in enumerate(problems):
                try:
                    case.runs[key].append(run_one(planner, problem))
                except Exception as exc:  # noqa: BLE001 - a failing planner is a result
                    where = traceback.extract_tb(exc.__traceback__)[-1]
                    text = str(exc).split(";")[0]  # the problem, not the advice
                    case.errors[key].append(f"run {k}: {type(exc).__name__}: {text} "
                                            f"({Path(where.filename).name}:{where.lineno})")
            print(f"  {case.name} / {setting} / {planner}: {summary(case, key)}",
                  file=sys.stderr, flush=True)  # fmt: skip


def mean(runs: list[dict], key: str) -> float:
    return statistics.fmean(r[key] for r in runs)


def summary(case: Case, key: tuple[str, str]) -> str:
    runs = case.runs.get(key, [])
    if not runs:
        return "—"
    return (f"{mean(runs, 'ground'):.4f} / {mean(runs, 'attainable'):.4f} / "
            f"{mean(runs, 'free'):.4f}")  # fmt: skip


def main_table(all_cases: list[Case], planners: tuple[str, ...]) -> str:
    """Per map and planner: ground / attainable / free-space coverage in both settings."""
    head = ["map (flight level)", "planner"] + [
        f"{s}: ground / attainable / free space" for s in SETTINGS]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for case in all_cases:
        for planner in planners:
            cells = []
            for setting in SETTINGS:
                key = (setting, planner)
                fails = len(case.errors.get(key, []))
                cells.append(summary(case, key) + (f" ({fails} failed)" if fails else ""))
            lines.append(f"| {case.name} | {planner} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def detail_table(all_cases: list[Case], planners: tuple[str, ...], setting: str) -> str:
    """Per map and planner in one setting: runs, ground coverage mean and worst, dark by
    reason (% of the ground), length."""
    head = ["map", "planner", "runs", "ground (mean)", "ground (worst)", "attainable",
            "free space", "dark beside walls %", "dark pockets %", "dark slivers %", "length km"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for case in all_cases:
        for planner in planners:
            key = (setting, planner)
            runs = case.runs.get(key, [])
            errors = case.errors.get(key, [])
            if runs:
                row = [case.name, planner, str(len(runs)), f"{mean(runs, 'ground'):.4f}",
                       f"{min(r['ground'] for r in runs):.4f}", f"{mean(runs, 'attainable'):.4f}",
                       f"{mean(runs, 'free'):.4f}",
                       *(f"{100 * mean(runs, d):.2f}" for d in DARK),
                       f"{mean(runs, 'length') / 1000:.1f}"]  # fmt: skip
                lines.append("| " + " | ".join(row) + " |")
            for err in errors:
                lines.append(f"| {case.name} | {planner} | FAILED | {err} |" + " |" * 7)
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=2, help="seeds per synthetic map")
    ap.add_argument("--quick", action="store_true",
                    help="1 seed, two Table 1 sizes, Table 3 at 0.4 scale, one perimeter size")
    ap.add_argument("--planners", nargs="+", default=list(PLANNERS), choices=PLANNERS)
    ap.add_argument("--maps", nargs="+", help="only maps whose name contains one of these")
    ap.add_argument("--no-docs", action="store_true", help="print only")
    args = ap.parse_args()
    if args.quick:
        args.seeds = 1
    planners = tuple(p for p in PLANNERS if p in args.planners)
    command = "python benchmarks/ground_coverage.py " + shlex.join(sys.argv[1:])
    started = dt.datetime.now(dt.timezone.utc)
    load_before = uptime()
    t_all = time.perf_counter()
    todo = cases(args.seeds, args.quick)
    if args.maps:
        todo = [c for c in todo if any(s in c.name for s in args.maps)]
    for case in todo:
        run(case, planners)
    wall = time.perf_counter() - t_all
    metric_times = [r["metrics_time"] for c in todo for rs in c.runs.values() for r in rs]
    sections = [("Ground / attainable / free-space coverage (mean over the runs)",
                 main_table(todo, planners))]  # fmt: skip
    sections += [(f"Detail, {s}: dark ground by reason (% of the ground to image)",
                  detail_table(todo, planners, s)) for s in SETTINGS]  # fmt: skip
    for title, table in sections:
        print(f"\n## {title}\n{table}")
    print(f"\nwall time {wall:.0f} s; ground coverage measure: median "
          f"{statistics.median(metric_times):.2f} s, max {max(metric_times):.2f} s per plan")
    if args.no_docs:
        return
    body = [
        "_Generated by `benchmarks/ground_coverage.py`; do not edit by hand between the markers._",
        "",
        f"* command: `{command.strip()}`",
        f"* date: {started:%Y-%m-%d %H:%M} UTC, wall time {wall / 60:.1f} min; load before: "
        f"`{load_before}`, after: `{uptime()}`",
        f"* seeds: {args.seeds} per synthetic map; D_safe {D_SAFE_M:g} m; `0 %`: footprint "
        f"20 × 30 m, no overlap; `camera`: {CAMERA}, 70 % / 70 %",
        f"* the measure itself (`plan_metrics` with the free space, both coverages): median "
        f"{statistics.median(metric_times):.2f} s, max {max(metric_times):.2f} s per plan",
    ]
    for title, table in sections:
        body += ["", f"### {title}", "", table]
    write_section(DOCS, BEGIN, END, "\n".join(body))
    print(f"wrote {DOCS.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
