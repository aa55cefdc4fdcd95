"""Planning time with and without terrain following, on large AOIs, in one run.

    python benchmarks/terrain.py [--repeats 3] [--cells 2 10] [--no-docs]

Maps (both through :func:`mavplan.pipeline.plan_survey`, the path the CLI takes):

* **helsinki**: ``missions/helsinki_centre`` (446 OSM buildings, ~0.8 km²), sony-a6000-16mm at
  60 m, 70 % / 70 % overlap, home 60.1655, 24.9385;
* **table1-2000**: the Table 1 map 2000 × 2000 m at medium density (seed 0, 206 buildings,
  hmax 400 m; ``benchmarks/maps.py``), 20 × 30 m footprint at 60 m, placed at 60.2 N, 24.9 E.

The DEM is generated (seeded): 14 Gaussian hills of 20–90 m and 150–600 m radius on a plain
rising 1 m per 100 m east, in ETRS-TM35FIN (EPSG:3067), with ``--cells`` metres per cell (2 m:
a national lidar DEM; 10 m; 30 m: SRTM), covering the AOI + 1 km, written to a temporary
GeoTIFF. Each repeat plans every map without terrain and with each DEM, alternating, so the
ratios compare runs minutes apart on the same host; reported is the best of the repeats (the
least disturbed by other load on the host) of the wall clock of ``plan_survey`` and of its
stages (reading inputs and the DEM, planning, draping, mission items), the items and the
waypoints draping added, and the host's load average before and after.

Unless ``--no-docs``, the table goes into ``docs/benchmarks.md`` between the ``terrain`` markers.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(ROOT))

DOCS = ROOT / "docs" / "benchmarks.md"
BEGIN, END = "<!-- terrain:begin -->", "<!-- terrain:end -->"
STAGES = ("wall_s", "inputs_s", "planning_s", "terrain_s", "mission_s")


def hill_dem(path: Path, bounds_lonlat, cell: float, seed: int = 0) -> Path:
    """A seeded hilly DEM (EPSG:3067) over ``bounds_lonlat`` (lon0, lat0, lon1, lat1) + 1 km."""
    import rasterio
    from pyproj import Transformer
    from rasterio.transform import from_origin

    to_tm = Transformer.from_crs("EPSG:4326", "EPSG:3067", always_xy=True)
    lon0, lat0, lon1, lat1 = bounds_lonlat
    xs, ys = to_tm.transform([lon0, lon1, lon0, lon1], [lat0, lat0, lat1, lat1])
    x0, x1 = min(xs) - 1000, max(xs) + 1000
    y0, y1 = min(ys) - 1000, max(ys) + 1000
    cols, rows = int((x1 - x0) / cell) + 1, int((y1 - y0) / cell) + 1
    rng = np.random.default_rng(seed)
    x = x0 + cell * (np.arange(cols) + 0.5)
    y = y1 - cell * (np.arange(rows) + 0.5)
    z = np.zeros((rows, cols), np.float32)
    z += (0.01 * (x - x0))[None, :].astype(np.float32) + 20
    for _ in range(14):
        cx, cy = rng.uniform(x0 + 500, x1 - 500), rng.uniform(y0 + 500, y1 - 500)
        h, r = rng.uniform(20, 90), rng.uniform(150, 600)
        gx = np.exp(-(((x - cx) / r) ** 2)).astype(np.float32)
        gy = np.exp(-(((y - cy) / r) ** 2)).astype(np.float32)
        z += h * gy[:, None] * gx[None, :]
    with rasterio.open(path, "w", driver="GTiff", width=cols, height=rows, count=1,
                       dtype="float32", crs="EPSG:3067", transform=from_origin(x0, y1, cell, cell),
                       compress="deflate", tiled=True) as dst:  # fmt: skip
        dst.write(z, 1)
    return path


def helsinki():
    from mavplan.camera import camera_imaging, camera_preset
    from mavplan.inputs import read_area, read_obstacles

    base = ROOT / "missions" / "helsinki_centre"
    area = read_area(str(base / "aoi.geojson"))
    obstacles = read_obstacles(str(base / "buildings.geojson"), "height", 9.0)
    imaging = camera_imaging(camera_preset("sony-a6000-16mm"), 60.0)
    return area, obstacles, imaging, (60.1655, 24.9385)


def table1_2000():
    from maps import home_of, table1_map

    from mavplan.camera import footprint_imaging
    from mavplan.geodesy import LocalFrame
    from mavplan.model import Area, Obstacle

    local_area, buildings = table1_map(2000, 2000, 400, "medium", seed=0)
    frame = LocalFrame(60.2, 24.9)
    centre = local_area.centroid

    def to_geo(geom):
        from shapely import affinity

        return frame.geometry_to_lonlat(affinity.translate(geom, -centre.x, -centre.y))

    area = Area(to_geo(local_area))
    obstacles = [Obstacle(to_geo(b.footprint), b.height, b.name) for b in buildings]
    hx, hy = home_of(local_area)
    lon, lat = frame.surface_to_geodetic(hx - centre.x, hy - centre.y)
    return area, obstacles, footprint_imaging(20, 30, 60.0), (float(lat), float(lon))


MAPS = {"helsinki": helsinki, "table1-2000": table1_2000}


def run_once(inputs, dem_path) -> dict:
    from mavplan.inputs.terrain import open_dem
    from mavplan.model import Vehicle
    from mavplan.pipeline import plan_survey

    area, obstacles, imaging, home = inputs
    t0 = time.perf_counter()
    dem = open_dem(str(dem_path)) if dem_path else None
    survey = plan_survey(area, obstacles, imaging, Vehicle(), home=home, dem=dem)
    wall = time.perf_counter() - t0
    t = survey.plan.timings
    out = {
        "wall_s": wall,
        "inputs_s": t.get("inputs", 0.0),
        "terrain_s": t.get("terrain", 0.0),
        "mission_s": t.get("mission", 0.0),
        "planning_s": sum(v for k, v in t.items() if k not in ("inputs", "terrain", "mission")),
        "items": len(survey.mission.items),
        "sweeps": survey.metrics.sweeps,
        "length_km": survey.metrics.path_length_m / 1000,
    }
    if survey.terrain is not None:
        rep = survey.terrain.report
        out["added"] = rep.waypoints_added
        out["hag"] = rep.sweep_hag
        out["relief"] = rep.ground_range[1] - rep.ground_range[0]
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--cells", type=float, nargs="+", default=[2.0, 10.0, 30.0])
    ap.add_argument("--maps", nargs="+", default=list(MAPS), choices=list(MAPS))
    ap.add_argument("--no-docs", action="store_true")
    args = ap.parse_args()
    load_before = os.getloadavg()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.maps:
            inputs = MAPS[name]()
            lon0, lat0, lon1, lat1 = inputs[0].polygon.bounds
            dems = {cell: hill_dem(Path(tmp) / f"{name}-{cell:g}.tif", (lon0, lat0, lon1, lat1),
                                   cell) for cell in args.cells}  # fmt: skip
            variants = [("flat", None)] + [(f"DEM {c:g} m", p) for c, p in dems.items()]
            runs: dict[str, list[dict]] = {v: [] for v, _ in variants}
            for _ in range(args.repeats):
                for label, path in variants:
                    runs[label].append(run_once(inputs, path))
                    print(name, label, json.dumps(runs[label][-1], default=float), flush=True)
            flat = min(r["wall_s"] for r in runs["flat"])
            for label, _ in variants:
                rs = runs[label]
                best = {k: min(r[k] for r in rs) for k in STAGES}
                rows.append((name, label, best, rs[0], best["wall_s"] / flat))
    table = md_table(rows, args.repeats, (load_before, os.getloadavg()))
    print(table)
    if not args.no_docs:
        write_docs(table)


def md_table(rows, repeats: int, load) -> str:
    when = dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    lines = [
        f"Run {when}, best of {repeats} (`python benchmarks/terrain.py --repeats {repeats}`; "
        f"host load average {load[0][0]:.1f} before, {load[1][0]:.1f} after, on 2 cores). wall "
        "= `plan_survey` end to end, × flat its ratio to the same map without terrain; inputs = "
        "reading the inputs (with a DEM: reading and checking its window, standing the buildings "
        "on it); planning = the planner; drape = following the terrain (sampling, profile, "
        "clearance check against the real roofs); mission = the items.",
        "",
        "| map | ground | wall (s) | × flat | inputs (s) | planning (s) | drape (s) | mission (s) "
        "| sweeps | items | waypoints added | relief (m) | sweep height above ground (m) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, label, best, first, ratio in rows:
        terrain = "relief" in first
        drape = f"{best['terrain_s']:.2f}" if terrain else "–"
        added = str(first["added"]) if terrain else "–"
        relief = f"{first['relief']:.0f}" if terrain else "–"
        hag = f"{first['hag'][0]:.1f}–{first['hag'][1]:.1f}" if terrain else "–"
        lines.append(
            f"| {name} | {label} | {best['wall_s']:.2f} | {ratio:.2f} | {best['inputs_s']:.2f} | "
            f"{best['planning_s']:.2f} | {drape} | {best['mission_s']:.2f} | {first['sweeps']} | "
            f"{first['items']} | {added} | {relief} | {hag} |"
        )
    return "\n".join(lines)


def write_docs(table: str) -> None:
    text = DOCS.read_text()
    block = f"{BEGIN}\n{table}\n{END}"
    if BEGIN in text:
        head, rest = text.split(BEGIN, 1)
        text = head + block + rest.split(END, 1)[1]
    else:
        text = text.rstrip() + "\n\n## Terrain following (generated)\n\n" + block + "\n"
    DOCS.write_text(text)


if __name__ == "__main__":
    main()
