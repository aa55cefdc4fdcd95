"""Fixed-wing plans as flown: breaches of D_safe by the flown track, and what re-planning costs.

    python benchmarks/flown_turns.py [--seeds 0 1] [--densities high medium low] [--no-docs]

Each seed's Table 1 500 × 600 m map at each density (``benchmarks/maps.py`` ``table1_map``, hmax
300 m) is planned through :func:`mavplan.pipeline.plan_survey` for a fixed wing (ArduPlane
defaults, 22 m/s, turn radius 50 m) at 80 m with ``footprint_imaging(60, 45, 80, 20, 70)``,
placed at 60.17 N, 24.94 E. Reported: the flown track's metres inside buildings below their
roofs and inside their D_safe zones (:func:`mavplan.planning.turns.flown_breaches`), the
connections still unflyable (:func:`~mavplan.planning.turns.unflyable`), sweeps, photos,
ground coverage and planning time.

Unless ``--no-docs``, the table goes into ``docs/benchmarks.md`` between the ``flown-turns``
markers.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(ROOT))

from maps import home_of, table1_map  # noqa: E402

from mavplan.camera import footprint_imaging  # noqa: E402
from mavplan.errors import PlanningError  # noqa: E402
from mavplan.geodesy import LocalFrame  # noqa: E402
from mavplan.model import Area, Obstacle, Vehicle  # noqa: E402
from mavplan.pipeline import plan_survey  # noqa: E402
from mavplan.planning.turns import flown_breaches, unflyable  # noqa: E402

FRAME = LocalFrame(60.17, 24.94)
BEGIN, END = "<!-- flown-turns:begin -->", "<!-- flown-turns:end -->"


def measure(seed: int, density: str = "high", turns: str = "report") -> dict:
    """One map's figures with ``--flown-turns`` ``turns`` (see the module docstring)."""
    area, buildings = table1_map(500, 600, 300.0, density, seed)
    aoi = Area(FRAME.geometry_to_lonlat(area))
    obstacles = [Obstacle(FRAME.geometry_to_lonlat(b.footprint), b.height, b.name)
                 for b in buildings]  # fmt: skip
    lon, lat = FRAME.surface_to_geodetic(*home_of(area))
    plane = Vehicle("fixedwing", 22.0, 50.0, firmware="ardupilot", flown_turns=turns)
    t0 = time.perf_counter()
    try:
        survey = plan_survey(aoi, obstacles, footprint_imaging(60, 45, 80, 20, 70), plane,
                             home=(float(lat), float(lon)))  # fmt: skip
    except PlanningError as error:  # every sweep dropped
        return dict.fromkeys(COLUMNS, "–") | {"map": f"{density} {seed}", "turns": turns,
                                              "sweeps": str(error)}  # fmt: skip
    seconds = time.perf_counter() - t0
    legs = survey.plan.legs
    inside, n_inside = flown_breaches(survey.problem, legs, 0.0)
    zones, _ = flown_breaches(survey.problem, legs, plane.d_safe)
    m = survey.metrics
    return {
        "map": f"{density} {seed}", "turns": turns, "inside": f"{inside:.0f} m in {n_inside}",
        "zones": f"{zones:.0f}", "unflyable": len(unflyable(survey.problem, legs)),
        "sweeps": f"{m.sweeps} ({survey.plan.dropped_sweeps} dropped)", "photos": m.photos,
        "coverage": f"{m.ground.ground_coverage:.3f}", "seconds": f"{seconds:.1f}",
    }  # fmt: skip


COLUMNS = {
    "map": "map (density, seed)", "turns": "--flown-turns", "inside": "in buildings (m)",
    "zones": "in D_safe zones (m)", "unflyable": "unflyable connections", "sweeps": "sweeps",
    "photos": "photos", "coverage": "ground coverage", "seconds": "plan time (s)",
}  # fmt: skip


def table(rows: list[dict]) -> str:
    """The Markdown table of :func:`measure` rows."""
    lines = ["| " + " | ".join(COLUMNS.values()) + " |", "|" + "---|" * len(COLUMNS)]
    lines += ["| " + " | ".join(str(r[k]) for k in COLUMNS) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    parser.add_argument("--densities", nargs="+", default=["high", "medium", "low"])
    parser.add_argument("--no-docs", action="store_true")
    args = parser.parse_args()
    rows = [measure(s, d, t) for d in args.densities for s in args.seeds
            for t in ("report", "replan")]  # fmt: skip
    text = table(rows)
    print(text)
    if not args.no_docs:
        doc = ROOT / "docs" / "benchmarks.md"
        old = doc.read_text()
        if BEGIN in old:
            start, end = old.index(BEGIN) + len(BEGIN), old.index(END)
            doc.write_text(old[:start] + "\n" + text + old[end:])


if __name__ == "__main__":
    main()
