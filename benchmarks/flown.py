"""Flown benchmark: the bundled examples and a dense test city, flown by the real autopilots.

    MAVPLAN_SITL_ARDUCOPTER=... MAVPLAN_SITL_ARDUPLANE=... MAVPLAN_SITL_PX4=... \\
        python benchmarks/flown.py [--vehicles arducopter,arduplane,px4] [--cases ...]
                                   [--jobs 3] [--json FILE] [--no-docs]

Each case is planned with ``mavplan plan`` (with its geofence), uploaded verified with
``mavplan upload`` to a fresh SITL of each vehicle (ArduCopter, ArduPlane — the fixed-wing plan —
and PX4 SIH, a quadrotor; ``tests/sitl_vehicles.py``, the builds from ``MAVPLAN_SITL_*`` as in
``docs/upload.md``), flown from the ground until its last waypoint is reached, recorded as a
``.tlog`` of the vehicle's own telemetry and judged by ``mavplan check --obstacles --json``.
Per case and vehicle: planned vs flown path length and time (the plan's estimate to the last
waypoint against the time in the air up to it), photos planned vs taken, the closest approach
of the flown track to a building at flight level (against D_safe) and the ground coverage of
the photos really taken against the plan's.

The cases (:data:`CASES`): the bundled examples with the commands of their READMEs — ``field``,
``concave``, ``flown_block`` and ``helsinki_centre`` clipped to a 222 × 445 m part round Hotelli
Torni (the whole centre is 20.9 km, 70 min of multirotor flight: too long for SITL time) — and
the dense test city ``tests/data/sitl_city/dense-*`` (20 buildings for the multirotors, 12 for
the plane). Simulation speed: ArduPilot 20, PX4 5 (its mission protocol times out on simulated
time). ``--jobs``: vehicles flown at once (one SITL each).

Unless ``--no-docs``, the table goes into the ``flown`` section of ``docs/benchmarks.md`` and
``mavplan preview PLAN --track FLIGHT.tlog`` pictures of the dense city per vehicle into
``docs/img/flown_*.png``.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import contextlib
import json
import math
import multiprocessing
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "benchmarks"))

import shapely  # noqa: E402
from paper_tables import machine, uptime, write_section  # noqa: E402
from shapely.geometry import box, mapping, shape  # noqa: E402
from sitl_flight import (  # noqa: E402
    CITIES,  # fmt: skip
    HOME,
    check,
    city_files,
    cli,
    fly,
    launch_home,
    offset,
    upload,
)
from sitl_vehicles import KINDS, sitl_binary, sitl_vehicle, skip_reason  # noqa: E402

from mavplan.flightlog.analysis import AIRBORNE_M  # noqa: E402
from mavplan.formats import read_mission  # noqa: E402
from mavplan.mission.summary import summarize, time_to_last_waypoint_s  # noqa: E402

DOCS = ROOT / "docs" / "benchmarks.md"
IMG = ROOT / "docs" / "img"
BEGIN, END = "<!-- flown:begin -->", "<!-- flown:end -->"
SPEEDUP = {"arducopter": 20.0, "arduplane": 20.0, "px4": 5.0}
MULTIROTORS = ("arducopter", "px4")
M = ROOT / "missions"


@dataclass(frozen=True)
class Case:
    """One survey to fly: the AOI (``clip``: only its part in this lon/lat box), buildings,
    ``mavplan plan``'s imaging arguments, home (lat, lon, alt AMSL, heading: the plane takes
    off along it) and the vehicles that fly it."""

    name: str
    aoi: Path
    buildings: Path | None
    imaging: tuple[str, ...]
    home: tuple[float, float, float, float]
    kinds: tuple[str, ...] = KINDS
    clip: tuple[float, float, float, float] | None = None
    picture: bool = False


def _beside(aoi: Path, south_m: float = 60.0, west_m: float = 60.0) -> tuple:
    """A home ``south_m`` / ``west_m`` beyond the south-west corner of ``aoi``'s bounds, 10 m
    AMSL, heading north."""
    minx, miny, _, _ = _area(aoi).bounds
    lat, lon = offset((miny, minx), -south_m, -west_m)
    return (round(lat, 7), round(lon, 7), 10.0, 0.0)


def _area(aoi: Path):
    data = json.loads(aoi.read_text())
    if data.get("type") == "FeatureCollection":
        return shapely.union_all([shape(f["geometry"]) for f in data["features"]])
    return shape(data.get("geometry", data))


def _city_imaging(name: str) -> tuple[str, ...]:
    return ("--camera", "sony-a6000-16mm", "--altitude", f"{CITIES[name]['altitude']:g}")


CASES = (
    Case("field", M / "field/aoi.geojson", None,
         ("--camera", "dji-phantom4pro", "--altitude", "80", "--side-overlap", "70",
          "--front-overlap", "75"), _beside(M / "field/aoi.geojson")),
    Case("concave", M / "concave/aoi.geojson", None,
         ("--footprint", "40", "30", "--altitude", "60", "--side-overlap", "20",
          "--front-overlap", "70"), _beside(M / "concave/aoi.geojson")),
    Case("flown_block", M / "flown_block/aoi.geojson", M / "flown_block/buildings.geojson",
         ("--footprint", "40", "30", "--side-overlap", "10", "--front-overlap", "20",
          "--altitude", "30"), (60.1655, 24.9385, 10.0, 0.0)),
    Case("helsinki_centre (clipped)", M / "helsinki_centre/aoi.geojson",
         M / "helsinki_centre/buildings.geojson",
         ("--camera", "sony-a6000-16mm", "--altitude", "60"), (60.1655, 24.9385, 10.0, 0.0),
         clip=(24.9385, 60.1655, 24.9425, 60.1695), kinds=MULTIROTORS),
    # The plane launches from open ground 150 m south of the multirotors' home: from there no
    # launch heading has a clear climb-out (``mavplan plan`` refuses it).
    Case("helsinki_centre (clipped)", M / "helsinki_centre/aoi.geojson",
         M / "helsinki_centre/buildings.geojson",
         ("--camera", "sony-a6000-16mm", "--altitude", "60"), (60.1641525, 24.9385, 10.0, 0.0),
         clip=(24.9385, 60.1655, 24.9425, 60.1695), kinds=("arduplane",)),
    Case("dense test city", *city_files("dense-copter"), _city_imaging("dense-copter"), HOME,
         kinds=MULTIROTORS, picture=True),
    Case("dense test city", *city_files("dense-plane"), _city_imaging("dense-plane"), HOME,
         kinds=("arduplane",), picture=True),
)  # fmt: skip


def case_files(case: Case, kind: str, workdir: Path) -> tuple[Path, Path | None]:
    """The AOI and buildings files ``kind`` flies for ``case`` (a clipped AOI written to
    ``workdir``)."""
    if case.clip is None:
        return case.aoi, case.buildings
    clipped = _area(case.aoi).intersection(box(*case.clip))
    path = workdir / "aoi-clipped.geojson"
    path.write_text(json.dumps({"type": "Feature", "properties": {},
                                "geometry": mapping(clipped)}))  # fmt: skip
    return path, case.buildings


def fly_case(case: Case, kind: str, workdir: Path, picture: Path | None) -> dict:
    """Plan, upload, fly and check ``case`` on a fresh ``kind`` SITL; the row of figures (or
    the first error met, as ``error``)."""
    workdir.mkdir(parents=True, exist_ok=True)
    row: dict = {"case": case.name, "vehicle": kind, "revision": revision()}
    aoi, buildings = case_files(case, kind, workdir)
    plan = workdir / "survey.plan"
    firmware = "px4" if kind == "px4" else "ardupilot"
    home = case.home
    code, _, err = cli("plan", str(aoi), *(["--obstacles", str(buildings)] if buildings else []),
                       *case.imaging, *(["--vehicle", "fixedwing"] if kind == "arduplane" else []),
                       "--firmware", firmware, "--home", f"{home[0]},{home[1]}",
                       "--home-alt", f"{home[2]:g}", "-o", str(plan), "--quiet")  # fmt: skip
    if code != 0:
        return {**row, "error": "plan: " + err.strip().splitlines()[-1]}
    mission = read_mission(plan)
    summary = summarize(mission)
    row.update(items=summary.items, planned_m=summary.path_length_m,
               planned_s=summary.flight_time_s, planned_last_s=time_to_last_waypoint_s(mission),
               fence_items=sum(len(f.vertices) for f in mission.fence_polygons))  # fmt: skip
    start = time.monotonic()
    (workdir / "sitl").mkdir(exist_ok=True)
    row["launch_heading_deg"] = launch_home(plan, home)[3] if kind == "arduplane" else None
    with sitl_vehicle(kind, launch_home(plan, home), workdir / "sitl", SPEEDUP[kind]) as vehicle:
        code, _, err = upload(plan, vehicle)
        if code != 0:
            return {**row, "error": "upload: " + err.strip().splitlines()[-1]}
        timeout = 2 * summary.flight_time_s + 120  # on the vehicle's clock
        flight = fly(vehicle, plan, timeout, workdir / "flight.tlog", 8 * timeout / SPEEDUP[kind])
    row.update(reached=flight.complete, wall_s=time.monotonic() - start,
               flown_last_s=lift_off_to_waypoint_s(flight.tlog, flight.last))
    try:
        result = check(flight.tlog, plan, buildings)
    except AssertionError as e:
        return {**row, "error": f"check: {e}"}
    (workdir / "check.json").write_text(json.dumps(result, indent=1))
    log, a, cov = result["logs"][0], result["closest_approach"], result["coverage"]
    row.update(flown_m=log["track_length_m"], flown_s=log["airborne_s"],
               photos_planned=result["photos"]["planned"], photos_taken=result["photos"]["taken"],
               clearance_m=a["distance_m"] if a else None,
               clearance_at=f"{a['building']} ({a['building_height_m']:g} m) at "
               f"{a['vehicle_alt_m']:.0f} m" if a else "",
               d_safe_m=result["d_safe_m"], coverage_planned=cov["planned_ratio"],
               coverage_flown=cov["ratio"])  # fmt: skip
    if picture is not None:
        obstacles = ["--obstacles", str(buildings)] if buildings else []
        code, _, err = cli("preview", str(plan), *obstacles, "--track", str(flight.tlog),
                           "-o", str(picture))  # fmt: skip
        row["picture"] = picture.name if code == 0 else f"preview failed: {err.strip()}"
        if code == 0:
            _shrink(picture)
    return row


def lift_off_to_waypoint_s(tlog: Path, seq: int) -> float | None:
    """Seconds on the vehicle's clock from lift-off (its first position above AIRBORNE_M) to
    its reaching item ``seq`` (MISSION_ITEM_REACHED, or MISSION_CURRENT moving past it: PX4's
    GCS stream drops most of its MISSION_ITEM_REACHED); None if the log has not both. The
    log's time in the air runs on past that for as long as the harness takes to stop the
    recording (a second of wall time: 20 s of ArduPilot's at speed-up 20)."""
    from pymavlink import mavutil

    log = mavutil.mavlink_connection(str(tlog))
    now = lift = None
    kinds = ["GLOBAL_POSITION_INT", "MISSION_ITEM_REACHED", "MISSION_CURRENT"]
    while (msg := log.recv_match(type=kinds)) is not None:
        if msg.get_type() == "GLOBAL_POSITION_INT":
            now = msg.time_boot_ms / 1000.0
            if lift is None and msg.relative_alt / 1000.0 > AIRBORNE_M:
                lift = now
        elif lift is not None and now is not None and (
                msg.seq > seq if msg.get_type() == "MISSION_CURRENT" else msg.seq >= seq):
            return now - lift
    return None


def _shrink(png: Path) -> None:
    """Re-save ``png`` with a 128-colour palette: a preview with hundreds of translucent photo
    footprints is ~700 kB as true colour, a quarter of that so (Pillow: matplotlib's own)."""
    from PIL import Image

    with Image.open(png) as im:
        small = im.convert("RGB").quantize(128)
    small.save(png, optimize=True)


def fly_vehicle(kind: str, cases: list[Case], scratch: str, pictures: bool) -> list[dict]:
    """Every case ``kind`` flies, one after the other (one SITL at a time)."""
    rows = []
    for k, case in enumerate(cases):
        if kind not in case.kinds:
            continue
        picture = IMG / f"flown_{kind}.png" if pictures and case.picture else None
        t0 = time.monotonic()
        try:
            row = fly_case(case, kind, Path(scratch) / f"{kind}-{k}", picture)
        except Exception as e:  # a SITL that did not boot or arm: a row that says so
            row = {"case": case.name, "vehicle": kind, "revision": revision(),
                   "error": f"{type(e).__name__}: {e}"}
        print(f"{kind:<10} {case.name:<26} {time.monotonic() - t0:6.0f} s  "
              f"{row.get('error') or _short(row)}", flush=True)  # fmt: skip
        rows.append(row)
    return rows


def _short(row: dict) -> str:
    return (f"{'reached' if row['reached'] else 'NOT REACHED'}, "
            f"{row['photos_taken']}/{row['photos_planned']} photos, clearance "
            f"{_num(row['clearance_m'], '{:.2f} m')}, coverage {row['coverage_flown']:.4f}")


def _num(v, fmt: str) -> str:
    return "—" if v is None or (isinstance(v, float) and math.isnan(v)) else fmt.format(v)


def table(rows: list[dict]) -> str:
    """The markdown table of ``rows``."""
    head = ("| case | vehicle | items, fence items | length planned / flown (km) | time planned: "
            "whole mission, to the last waypoint / flown to it (min) | photos planned / "
            "taken | closest approach (m), D_safe | coverage planned / flown | last waypoint |"
            "\n|---|---|---|---|---|---|---|---|---|")
    lines = [head]
    for r in rows:
        if "error" in r:
            lines.append(f"| {r['case']} | {r['vehicle']} | {r.get('items', '—')} | "
                         f"{r['error']} | | | | | |")  # fmt: skip
            continue
        clear = _num(r["clearance_m"], "{:.2f}")
        clear += f" ({r['clearance_at']})" if r["clearance_at"] else " (no building above)"
        below = " **below D_safe**" if r["clearance_m"] is not None and \
            r["clearance_m"] < r["d_safe_m"] else ""  # fmt: skip
        last, flown_last = r.get("planned_last_s"), r.get("flown_last_s")
        ratio = f" ({last / flown_last:.2f})" if last and flown_last else ""
        lines.append(
            f"| {r['case']} | {r['vehicle']} | {r['items']}, {r.get('fence_items', '—')} | "
            f"{r['planned_m'] / 1000:.2f} / {r['flown_m'] / 1000:.2f} | "
            f"{r['planned_s'] / 60:.1f}, {_num(last and last / 60, '{:.1f}')} / "
            f"{_num(flown_last and flown_last / 60, '{:.1f}')}{ratio} | "
            f"{r['photos_planned']} / {r['photos_taken']} | {clear}, {r['d_safe_m']:g}{below} | "
            f"{_num(r['coverage_planned'], '{:.4f}')} / {r['coverage_flown']:.4f} | "
            f"{'reached' if r['reached'] else 'NOT reached'} |")  # fmt: skip
    return "\n".join(lines)


def revision() -> str:
    """The mavplan revision flown: ``git describe`` of the checkout (``-dirty``: changed)."""
    try:
        out = subprocess.run(["git", "-C", str(ROOT), "describe", "--always", "--dirty"],
                             capture_output=True, text=True, check=True)  # fmt: skip
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return out.stdout.strip()


def _machine() -> str:
    m = machine()
    load = uptime().split("load average:")[-1].strip()
    return f"{m['nproc']} cores ({m['cpu']}), load average at the end {load}"


def docs_body(rows: list[dict], argv: list[str], elapsed_s: float | None) -> str:
    pictures = [r for r in rows if str(r.get("picture", "")).endswith(".png")]
    shown = "--jobs 3" if "--rows" in argv else " ".join(argv)
    body = [
        "```sh",
        f"python benchmarks/flown.py {shown}".rstrip(),
        "```",
        "",
        f"mavplan {', '.join(sorted({r.get('revision', '?') for r in rows}))}; {_machine()}"
        + (f"; {elapsed_s / 60:.1f} min wall" if elapsed_s else "")
        + f". Simulation speed ArduPilot "
        f"{SPEEDUP['arducopter']:g}, PX4 {SPEEDUP['px4']:g}. Length flown: the vehicle's own "
        "track (GLOBAL_POSITION_INT) from the mission start to the last waypoint; time flown: "
        "from lift-off to reaching the last waypoint on the vehicle's clock, the plan's "
        "estimate to the same waypoint beside it (`time_to_last_waypoint_s`; in brackets "
        "estimate / flown: above 1 is conservative), the whole mission's (with the way home and "
        "the landing) before it; fence items: the "
        "plan's geofence, uploaded with the mission; coverage: the ground the photos really "
        "taken cover (free-space target of `mavplan check`), against the plan's.",
        "",
        table(rows),
    ]
    if pictures:
        body += ["", "### The flown track over the plan (dense test city)", ""]
        body += [f"![{r['vehicle']}: dense test city, flown](img/{r['picture']})"
                 for r in pictures]  # fmt: skip
    return "\n".join(body)


def _sorted(rows: list[dict]) -> list[dict]:
    names = [c.name for c in CASES]
    return sorted(rows, key=lambda r: (names.index(r["case"]), KINDS.index(r["vehicle"])))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vehicles", default=",".join(KINDS))
    parser.add_argument("--cases", default="", help="comma-separated case names (default all)")
    parser.add_argument("--jobs", type=int, default=1, help="vehicles flown at once")
    parser.add_argument("--json", type=Path, help="write the rows here too")
    parser.add_argument("--workdir", type=Path,
                        help="keep each flight's plan, .tlog and check here (default: a "
                        "temporary directory)")  # fmt: skip
    parser.add_argument("--rows", type=Path, nargs="+",
                        help="fly nothing: write the docs from the rows of earlier --json runs")
    parser.add_argument("--no-docs", action="store_true")
    args = parser.parse_args()
    if args.rows:
        rows = _sorted([r for path in args.rows for r in json.loads(path.read_text())])
        print(table(rows))
        if not args.no_docs:
            write_section(DOCS, BEGIN, END, docs_body(rows, sys.argv[1:], None))
        return
    kinds = [k for k in args.vehicles.split(",") if k]
    for kind in kinds:
        if sitl_binary(kind) is None:
            parser.error(skip_reason(kind).replace("to run the", "to fly the"))
    wanted = {c for c in args.cases.split(",") if c}
    cases = [c for c in CASES if not wanted or c.name in wanted]
    t0 = time.monotonic()
    with contextlib.ExitStack() as stack:
        scratch = str(args.workdir) if args.workdir else stack.enter_context(
            tempfile.TemporaryDirectory(prefix="mavplan-flown-"))  # fmt: skip
        ctx = multiprocessing.get_context("spawn")  # no fork of a process with MAVSDK threads
        with concurrent.futures.ProcessPoolExecutor(max(1, args.jobs), mp_context=ctx) as pool:
            futures = [pool.submit(fly_vehicle, k, cases, scratch, not args.no_docs)
                       for k in kinds]  # fmt: skip
            by_kind = [f.result() for f in futures]
    rows = _sorted([r for rs in by_kind for r in rs])
    elapsed = time.monotonic() - t0
    print(table(rows))
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    if not args.no_docs:
        write_section(DOCS, BEGIN, END, docs_body(rows, sys.argv[1:], elapsed))


if __name__ == "__main__":
    main()
