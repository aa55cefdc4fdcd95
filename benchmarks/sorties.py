"""Sorties: how many, and how much longer in all, than the lower bound.

    python benchmarks/sorties.py [--quick] [--no-docs]

A survey too long for one battery is cut into sorties (``mavplan plan --endurance``,
:func:`mavplan.pipeline.survey_sorties`); each flies home and back, so the sorties together
take longer than the single mission. Per (map, limit): the single mission's estimated flight
time T, the usable endurance U = endurance × (1 − 20 % reserve), the lower bound ⌈T / U⌉ on the
sortie count, the count k mavplan gives, the sorties' total flight time against T, and the time
the cutting took (after planning). For an item limit N: the lower bound ⌈items / N⌉ likewise
(the items every sortie repeats, take-off, speed and return, are not in it).

Maps: the bundled examples (``missions/``, their README's options), the Helsinki example with
77 % side overlap (the ~95 min survey of issue 17) and flown by a fixed-wing at 33 m (~800
items), and a benchmark map: the Table 1 1000 × 1200 m rectangle at medium density
(``benchmarks/maps.py``, seed 0), home 20 m beyond its south-west corner, footprint 20 × 30 m at
60 m (the paper's). Times are the estimate ``mavplan info`` prints (path at the survey speed,
turns, climb and descent).

For several vehicles (``--vehicles K``, :func:`mavplan.mission.fleet.plan_fleet`) on the
Helsinki multirotor surveys: when the last vehicle lands, against max(total / K, longest
sortie).

Unless ``--no-docs``, the table goes into ``docs/benchmarks.md`` between the ``sorties`` markers.
"""

from __future__ import annotations

import argparse
import datetime as dt
import math
import shlex
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

from maps import home_of, table1_map  # noqa: E402
from paper_tables import uptime, write_section  # noqa: E402

from mavplan.camera import camera_imaging, camera_preset, footprint_imaging  # noqa: E402
from mavplan.errors import InputError  # noqa: E402
from mavplan.geodesy import LocalFrame  # noqa: E402
from mavplan.inputs import read_area, read_obstacles  # noqa: E402
from mavplan.mission.builder import build_mission  # noqa: E402
from mavplan.mission.fleet import plan_fleet  # noqa: E402
from mavplan.mission.sorties import SortieLimits, plan_sorties  # noqa: E402
from mavplan.mission.summary import summarize  # noqa: E402
from mavplan.model import Vehicle  # noqa: E402
from mavplan.pipeline import plan_survey  # noqa: E402
from mavplan.planners import get_planner  # noqa: E402
from mavplan.planning.problem import Problem  # noqa: E402

DOCS = ROOT / "docs" / "benchmarks.md"
BEGIN, END = "<!-- sorties:begin -->", "<!-- sorties:end -->"
MISSIONS = ROOT / "missions"
HELSINKI_HOME = (60.1655, 24.9385)
RESERVE = 0.2
ENDURANCES_MIN = (10.0, 20.0, 30.0)
MAX_ITEMS = (150, 300)
MULTIROTOR = Vehicle()


def example(folder: str, imaging, vehicle: Vehicle = MULTIROTOR, home=None, home_alt=0.0,
            buildings: bool = True):  # fmt: skip
    """A bundled example planned as its README plans it: (problem, plan, frame, mission)."""
    path = MISSIONS / folder
    obstacles = read_obstacles(path / "buildings.geojson") if buildings else []
    survey = plan_survey(read_area(path / "aoi.geojson"), obstacles, imaging, vehicle,
                         home=home, home_alt_amsl=home_alt)  # fmt: skip
    return survey.problem, survey.plan, survey.frame, survey.mission


def benchmark_map():
    """The Table 1 1000 × 1200 m medium-density map, seed 0, planned by mavplan."""
    area, buildings = table1_map(1000.0, 1200.0, 300.0, "medium", seed=0)
    problem = Problem(area, buildings, home_of(area), footprint_imaging(20.0, 30.0, 60.0),
                      Vehicle(d_safe=10.0), 0)  # fmt: skip
    plan = get_planner("mavplan").plan(problem)
    frame = LocalFrame(60.17, 24.94, 0.0)
    return problem, plan, frame, build_mission(plan, frame, problem.vehicle)


def cases(quick: bool):
    sony = camera_preset("sony-a6000-16mm")
    out = [
        ("helsinki_centre, 60 m", lambda: example(
            "helsinki_centre", camera_imaging(sony, 60.0), home=HELSINKI_HOME)),
        ("helsinki_centre, 60 m, 77 % side", lambda: example(
            "helsinki_centre", camera_imaging(sony, 60.0, side_overlap=77.0),
            home=HELSINKI_HOME)),
        ("helsinki_centre, fixed-wing 33 m", lambda: example(
            "helsinki_centre", camera_imaging(sony, 33.0), Vehicle("fixedwing", 15.0, 50.0),
            home=HELSINKI_HOME)),
        ("Table 1 1000 × 1200 medium", benchmark_map),
    ]  # fmt: skip
    if not quick:
        out += [
            ("concave", lambda: example("concave", footprint_imaging(40, 30, 60, 20, 70),
                                        buildings=False)),
            ("field", lambda: example("field", camera_imaging(
                camera_preset("dji-phantom4pro"), 80.0, side_overlap=70, front_overlap=75),
                buildings=False)),
            ("flown_block", lambda: example("flown_block", footprint_imaging(40, 30, 30, 10, 20),
                                            home=HELSINKI_HOME, home_alt=10.0)),
        ]  # fmt: skip
    return out


def rows_of(name: str, survey) -> list[list[str]]:
    problem, plan, frame, mission = survey
    whole = summarize(mission)
    rows = []
    limits = [SortieLimits(e * 60, RESERVE) for e in ENDURANCES_MIN]
    if problem.vehicle.is_fixed_wing:
        limits = [SortieLimits(max_items=n) for n in MAX_ITEMS] + limits
    for limit in limits:
        t0 = time.perf_counter()
        try:
            sorties = plan_sorties(problem, plan, frame, mission, limit)
        except InputError as exc:  # a limit too tight for this map: say so in the table
            print(f"{name}: {exc}", flush=True)
            continue
        took = time.perf_counter() - t0
        total = sum(s.flight_time_s for s in sorties)
        if limit.max_items is not None:
            what = f"≤ {limit.max_items} items"
            bound = math.ceil(len(mission.items) / limit.max_items)
        else:
            what = f"{limit.endurance_s / 60:g} min (U {limit.usable_s / 60:g})"
            bound = math.ceil(whole.flight_time_s / limit.usable_s)
        rows.append([name, f"{whole.flight_time_s / 60:.1f}", str(len(mission.items)), what,
                     str(bound), str(len(sorties)), f"{total / 60:.1f}",
                     f"{total / whole.flight_time_s:.2f}",
                     f"{max(s.flight_time_s for s in sorties) / 60:.1f}",
                     str(max(s.items for s in sorties)), f"{took:.2f}"])  # fmt: skip
        print(" | ".join(rows[-1]), flush=True)
    return rows


VEHICLES = (2, 3)
FLEET_HEADER = ["map", "limit", "vehicles", "sorties", "last lands (min)",
                "lower bound (min)", "ratio", "sharing (s)"]  # fmt: skip


def fleet_rows_of(name: str, survey) -> list[list[str]]:
    """Per number of vehicles: when the last lands against max(total / K, longest sortie), or
    without a limit T / K."""
    problem, plan, frame, mission = survey
    rows = []
    for endurance in (None, 20.0):
        limit = SortieLimits(endurance * 60 if endurance else None, RESERVE)
        for k in VEHICLES:
            t0 = time.perf_counter()
            fleet = plan_fleet(problem, plan, frame, mission, limit, k)
            took = time.perf_counter() - t0
            times = [s.flight_time_s for own in fleet for s in own]
            span = max(sum(s.flight_time_s for s in own) for own in fleet)
            # With a limit: of these sorties; without: the single mission shared K ways.
            bound = (max(sum(times) / k, max(times)) if endurance
                     else summarize(mission).flight_time_s / k)  # fmt: skip
            rows.append([name, f"{endurance:g} min" if endurance else "none", str(k),
                         str(len(times)), f"{span / 60:.1f}", f"{bound / 60:.1f}",
                         f"{span / bound:.3f}", f"{took:.2f}"])  # fmt: skip
            print(" | ".join(rows[-1]), flush=True)
    return rows


HEADER = ["map", "T (min)", "items", "limit", "lower bound", "sorties", "total (min)",
          "total / T", "longest (min)", "most items", "cutting (s)"]  # fmt: skip


def table(rows: list[list[str]], header: list[str] = HEADER) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in rows])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="the Helsinki and Table 1 maps only")
    ap.add_argument("--no-docs", action="store_true", help="print only")
    args = ap.parse_args()
    command = "python benchmarks/sorties.py " + shlex.join(sys.argv[1:])
    started, load_before = dt.datetime.now(dt.timezone.utc), uptime()
    t0 = time.perf_counter()
    rows, fleet = [], []
    for name, build in cases(args.quick):
        survey = build()
        rows += rows_of(name, survey)
        if name.startswith("helsinki_centre, 60 m"):
            fleet += fleet_rows_of(name, survey)
    wall = time.perf_counter() - t0
    text = "\n\n".join([
        table(rows),
        "Several vehicles flying at once (`--vehicles K`): when the last lands, against the lower "
        "bound max(total / K, longest sortie) of the same sorties (without a limit: T / K, the "
        "single mission shared K ways with no flight home and back).",
        table(fleet, FLEET_HEADER)])  # fmt: skip
    print(text)
    if args.no_docs:
        return
    body = [
        "_Generated by `benchmarks/sorties.py`; do not edit by hand between the markers._",
        "",
        f"* command: `{command.strip()}`",
        f"* date: {started:%Y-%m-%d %H:%M} UTC, wall time {wall:.0f} s; load before: "
        f"`{load_before}`, after: `{uptime()}`",
        f"* reserve {RESERVE * 100:g} %; T: the single mission's estimated flight time; lower "
        "bound: ⌈T / U⌉ (⌈items / N⌉ for an item limit); total / T: what flying home and back "
        "between sorties costs",
        "",
        text,
    ]
    write_section(DOCS, BEGIN, END, "\n".join(body))
    print(f"wrote {DOCS.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
