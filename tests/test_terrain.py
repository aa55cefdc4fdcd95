"""Terrain following from a DEM (issue 17, item 1).

Every DEM here is made in the test with rasterio (slope, hill, cliff, hole, no CRS, feet, too
small). The written mission is checked against the DEM file itself: the .plan is read back with
the repo's reader, the path its items fly is sampled every 2 m, and the ground there is
interpolated from the raster by this module's own code, not the planner's.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import rasterio
import shapely
from pyproj import Transformer
from rasterio.transform import from_origin
from shapely.geometry import Polygon, box

from mavplan.cli import main
from mavplan.formats import read_mission
from mavplan.geodesy import LocalFrame
from mavplan.mission.flown import flight_pieces
from mavplan.mission.items import (
    DO_SET_CAM_TRIGG_DIST,
    FRAME_GLOBAL,
    FRAME_GLOBAL_RELATIVE_ALT,
    NAV_WAYPOINT,
)
from mavplan.model import Leg, Plan
from mavplan.planning.problem import LocalObstacle
from mavplan.planning.terrain import (
    FlatGround,
    SlopeLimits,
    follow_terrain,
    standing_obstacles,
)

LAT0, LON0 = 60.20, 24.90  # Helsinki; DEMs in ETRS-TM35FIN (EPSG:3067) unless said
TM35 = Transformer.from_crs("EPSG:4326", "EPSG:3067", always_xy=True)
X0, Y0 = TM35.transform(LON0, LAT0)
CELL = 5.0
HALF = 1000.0  # DEMs span ±1 km around the centre
ALT, TOL, HMIN, DSAFE = 60.0, 5.0, 25.0, 10.0


def hill(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """A 90 m hill north-east of the centre on a gentle east-rising plain (x, y: m from it)."""
    return 40 + 0.05 * x + 90 * np.exp(-(((x - 60) / 140) ** 2 + ((y + 20) / 110) ** 2))


def gentle_hill(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """A 25 m hill on the same plain, never steeper than 0.11: a fixed wing at cruise speed
    climbs and sinks as steeply (PX4: 3 / 2 m/s at 15 m/s)."""
    return 40 + 0.05 * x + 25 * np.exp(-(((x - 60) / 350) ** 2 + ((y + 20) / 300) ** 2))


def slope(x, y):
    return 30 + 0.12 * x + 0.05 * y


def cliff(x, y):
    return np.where(x < 15, 40.0, 75.0)


def write_dem(path: Path, func, *, crs: str | None = "EPSG:3067", units: str | None = None,
              rows: slice = slice(None), cols: slice = slice(None), hole=None) -> Path:  # fmt: skip
    """A DEM of ``func`` (metres from the centre → height) on CELL-m cells over ±HALF; ``hole``
    (x0, y0, x1, y1) in metres from the centre gets no data; ``crs="EPSG:4326"`` samples the
    same function on a lon/lat grid; ``rows`` / ``cols`` cut the grid (a DEM too small)."""
    n = int(2 * HALF / CELL)
    if crs == "EPSG:4326":
        dlat = CELL / 111_320.0
        dlon = dlat / math.cos(math.radians(LAT0))
        lon = LON0 - HALF / 111_320.0 / math.cos(math.radians(LAT0)) + dlon * (np.arange(n) + 0.5)
        lat = LAT0 + HALF / 111_320.0 - dlat * (np.arange(n) + 0.5)
        glon, glat = np.meshgrid(lon, lat)
        gx, gy = TM35.transform(glon, glat)
        transform = from_origin(lon[0] - dlon / 2, lat[0] + dlat / 2, dlon, dlat)
    else:
        gx, gy = np.meshgrid(X0 - HALF + CELL * (np.arange(n) + 0.5),
                             Y0 + HALF - CELL * (np.arange(n) + 0.5))  # fmt: skip
        transform = from_origin(X0 - HALF, Y0 + HALF, CELL, CELL)
    x, y = np.asarray(gx) - X0, np.asarray(gy) - Y0
    z = func(x, y).astype("float32")
    if hole is not None:
        x0, y0, x1, y1 = hole
        z[(x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)] = -9999
    z = z[rows, cols]
    col0 = cols.start or 0
    row0 = rows.start or 0
    transform = transform @ rasterio.Affine.translation(col0, row0)
    profile = dict(driver="GTiff", width=z.shape[1], height=z.shape[0], count=1, dtype="float32",
                   transform=transform, nodata=-9999)  # fmt: skip
    if crs is not None:
        profile["crs"] = crs
    with rasterio.open(path, "w", **profile) as dst:
        dst.write(z, 1)
        if units:
            dst.units = (units,)
    return path


def lonlat(x: float, y: float) -> list[float]:
    lon, lat = TM35.transform(X0 + x, Y0 + y, direction="INVERSE")
    return [lon, lat]


def ring(x0, y0, x1, y1) -> list[list[float]]:
    return [lonlat(x0, y0), lonlat(x1, y0), lonlat(x1, y1), lonlat(x0, y1), lonlat(x0, y0)]


@pytest.fixture
def aoi(tmp_path) -> Path:
    """A 400 m × 300 m block around the centre."""
    path = tmp_path / "aoi.geojson"
    path.write_text(json.dumps({"type": "Polygon", "coordinates": [ring(-200, -150, 200, 150)]}))
    return path


BUILDINGS = [  # (x0, y0, x1, y1) m from the centre, height above its ground
    ((40, -40, 80, -10), 45.0),  # on the hill's flank, too tall to overfly
    ((-130, 60, -100, 90), 38.0),  # on the plain: overflown on flat ground (38 + 10 <= 60)
    ((90, 40, 115, 60), 36.0),  # on the hill's steep side, overflown only if the slope allows
]


@pytest.fixture
def buildings(tmp_path) -> Path:
    path = tmp_path / "buildings.geojson"
    features = [{"type": "Feature", "properties": {"height": h},
                 "geometry": {"type": "Polygon", "coordinates": [ring(*b)]}}
                for b, h in BUILDINGS]  # fmt: skip
    path.write_text(json.dumps({"type": "FeatureCollection", "features": features}))
    return path


def plan_cli(tmp_path, aoi, *extra: str, name="out.plan") -> tuple[int, Path]:
    out = tmp_path / name
    code = main(["plan", str(aoi), "--footprint", "40", "30", "--front-overlap", "60",
                 "--altitude", str(ALT), "--hmin", str(HMIN), "--dsafe", str(DSAFE),
                 *extra, "-o", str(out), "--quiet"])  # fmt: skip
    return code, out


class DemFile:
    """The DEM read back with rasterio: bilinear heights at (lon, lat) between cell centres."""

    def __init__(self, path: Path):
        with rasterio.open(path) as src:
            self.z = src.read(1, masked=True).astype(float).filled(np.nan)
            self.inv = ~src.transform
            self.to_dem = Transformer.from_crs("EPSG:4326", src.crs, always_xy=True)

    def at(self, lon, lat) -> np.ndarray:
        X, Y = self.to_dem.transform(np.asarray(lon), np.asarray(lat))
        a, b, c0, d, e, f = self.inv[:6]
        c = a * np.asarray(X) + b * np.asarray(Y) + c0 - 0.5
        r = d * np.asarray(X) + e * np.asarray(Y) + f - 0.5
        c0, r0 = np.floor(c).astype(int), np.floor(r).astype(int)
        tc, tr = c - c0, r - r0
        z = self.z
        return (z[r0, c0] * (1 - tc) * (1 - tr) + z[r0, c0 + 1] * tc * (1 - tr)
                + z[r0 + 1, c0] * (1 - tc) * tr + z[r0 + 1, c0 + 1] * tc * tr)  # fmt: skip


def written_path(plan: Path, dem: Path, step: float = 2.0):
    """The written mission's flown path, every ``step`` m of each leg with a horizontal length:
    per piece (sweep / connection) the ENU points, AMSL altitudes and the DEM's ground there."""
    mission = read_mission(plan)
    lat0, lon0, home_amsl = mission.home
    frame = LocalFrame(lat0, lon0)
    ground = DemFile(dem)
    out = []
    for piece in flight_pieces(mission):
        p = np.asarray(piece.points)
        e, n, _ = frame.to_enu(p[:, 1], p[:, 0], 0.0)
        xs, ys, zs = [], [], []
        for i in range(len(p) - 1):
            d = math.hypot(e[i + 1] - e[i], n[i + 1] - n[i])
            if d < 1e-6:  # the takeoff climb and the landing at home
                continue
            t = np.linspace(0.0, 1.0, int(math.ceil(d / step)) + 1)
            xs.append(e[i] + (e[i + 1] - e[i]) * t)
            ys.append(n[i] + (n[i + 1] - n[i]) * t)
            zs.append(home_amsl + p[i, 2] + (p[i + 1, 2] - p[i, 2]) * t)
        if xs:
            x, y, z = np.concatenate(xs), np.concatenate(ys), np.concatenate(zs)
            lon, lat = frame.surface_to_geodetic(x, y)
            out.append((piece, x, y, z, ground.at(lon, lat)))
    return mission, frame, out


@pytest.mark.parametrize(
    "vehicle, ground, relief", [("multirotor", hill, 60), ("fixedwing", gentle_hill, 25)]
)
def test_hill_sweeps_within_tolerance_and_never_below_hmin(
    tmp_path, aoi, buildings, vehicle, ground, relief
):
    """The acceptance test: on the hill every sweep (fixed-wing: its overshoot too, the camera
    being on) is within the tolerance of --altitude above the DEM, no point of the written path
    below H_min above it, sampled every 2 m of every leg. The fixed wing's hill is one it can
    follow at its climb and sink rates."""
    dem = write_dem(tmp_path / "hill.tif", ground)
    code, out = plan_cli(tmp_path, aoi, "--obstacles", str(buildings), "--terrain", str(dem),
                         "--vehicle", vehicle)  # fmt: skip
    assert code == 0
    mission, frame, pieces = written_path(out, dem)
    sweeps = [hag for piece, *_, z, g in pieces for hag in [z - g] if piece.kind == "sweep"]
    every = np.concatenate([z - g for *_, z, g in pieces])
    assert len(sweeps) >= 8
    for hag in sweeps:
        assert np.all(np.abs(hag - ALT) <= TOL), (hag.min(), hag.max())
    assert every.min() >= HMIN
    # The hill is followed: the flown altitudes span most of its relief, AMSL.
    amsl = np.concatenate([z for *_, z, _g in pieces])
    assert amsl.max() - amsl.min() > relief
    positional = [i for i in mission.items if i.is_positional]
    assert {i.frame for i in positional} == {FRAME_GLOBAL}
    home_ground = DemFile(dem).at(mission.home[1], mission.home[0])
    assert mission.home[2] == pytest.approx(float(home_ground), abs=0.05)


def test_a_plane_on_a_hill_steeper_than_it_can_sink_flies_higher_and_says_so(
    tmp_path, aoi, capsys
):
    """The steep hill (slopes to 0.55) is beyond a fixed wing's 2 m/s sink at 15 m/s: its
    sweeps stay above the band's floor everywhere (never nearer the ground than asked), rise
    above the band where it cannot follow, and `plan` warns with the figures."""
    dem = write_dem(tmp_path / "hill.tif", hill)
    code, out = plan_cli(tmp_path, aoi, "--terrain", str(dem), "--vehicle", "fixedwing")
    assert code == 0
    _, _, pieces = written_path(out, dem)
    sweeps = np.concatenate([z - g for piece, *_, z, g in pieces if piece.kind == "sweep"])
    assert sweeps.min() >= ALT - TOL
    assert sweeps.max() > ALT + TOL
    err = capsys.readouterr().err
    assert "warning: sweeps fly up to" in err and "--terrain-tolerance" in err


def test_each_sweeps_trigger_distance_keeps_the_front_overlap(tmp_path, aoi):
    """Trigger distance from the lowest height above ground on the sweep: at every photo the
    footprint (30 m at 60 m, scaled by the height) overlaps the next by at least 60 %."""
    dem = write_dem(tmp_path / "hill.tif", hill)
    code, out = plan_cli(tmp_path, aoi, "--terrain", str(dem))
    assert code == 0
    _, _, pieces = written_path(out, dem, step=1.0)
    triggers = [p.trigger_distance for p, *_ in pieces if p.kind == "sweep"]
    assert len(set(triggers)) > 1  # the sweeps over the hill differ
    for piece, *_, z, g in pieces:
        if piece.kind == "sweep":
            along = 30.0 * (z - g).min() / ALT
            assert piece.trigger_distance <= along * (1 - 0.60) + 1e-6


def test_buildings_stand_on_the_ground_and_keep_dsafe(tmp_path, aoi, buildings):
    """Every written point within D_safe of a footprint is at least D_safe above its roof:
    the DEM's median under the footprint + the building's height."""
    dem = write_dem(tmp_path / "hill.tif", hill)
    code, out = plan_cli(tmp_path, aoi, "--obstacles", str(buildings), "--terrain", str(dem))
    assert code == 0
    mission, frame, pieces = written_path(out, dem, step=1.0)
    ground = DemFile(dem)
    x = np.concatenate([p[1] for p in pieces])
    y = np.concatenate([p[2] for p in pieces])
    z = np.concatenate([p[3] for p in pieces])
    checked = 0
    for (x0, y0, x1, y1), height in BUILDINGS:
        footprint = frame.geometry_to_enu(Polygon(ring(x0, y0, x1, y1)))
        gx, gy = np.meshgrid(np.linspace(*footprint.bounds[::2], 12),
                             np.linspace(*footprint.bounds[1::2], 12))  # fmt: skip
        lon, lat = frame.surface_to_geodetic(gx.ravel(), gy.ravel())
        top = float(np.median(ground.at(lon, lat))) + height
        near = shapely.distance(footprint, shapely.points(x, y)) < DSAFE
        checked += int(near.sum())
        assert np.all(z[near] >= top + DSAFE - 0.05), (height, z[near].min() - top)
    assert checked > 0  # the path does pass over or beside some of them


def test_slope_in_a_geographic_crs_needs_no_waypoint_inside_a_sweep(tmp_path, aoi):
    """On a plane the ground under a straight sweep is straight: each sweep stays one 3D line
    (start and end waypoints only), within the tolerance, from a DEM in lon/lat (EPSG:4326)."""
    dem = write_dem(tmp_path / "slope.tif", slope, crs="EPSG:4326")
    code, out = plan_cli(tmp_path, aoi, "--terrain", str(dem), "--terrain-tolerance", "2")
    assert code == 0
    mission, _, pieces = written_path(out, dem)
    for piece, *_, z, g in pieces:
        if piece.kind == "sweep":
            assert np.all(np.abs(z - g - ALT) <= 2.0)
    camera_on, inside = False, []
    for item in mission.items:
        if item.command == DO_SET_CAM_TRIGG_DIST:
            camera_on = item.params[0] > 0
            inside.append(0)
        elif camera_on and item.command == NAV_WAYPOINT:
            inside[-1] += 1
    assert inside and max(inside) == 1  # the end waypoint only


def test_cliff_gets_waypoints_and_the_path_stays_above_it(tmp_path, aoi):
    dem = write_dem(tmp_path / "cliff.tif", cliff)
    flat = write_dem(tmp_path / "flat.tif", lambda x, y: np.full_like(x, 40.0))
    code, out = plan_cli(tmp_path, aoi, "--terrain", str(dem))
    assert code == 0
    code, flat_out = plan_cli(tmp_path, aoi, "--terrain", str(flat), name="flat.plan")
    assert code == 0
    mission, _, pieces = written_path(out, dem, step=0.5)
    assert len(mission.items) > len(read_mission(flat_out).items)
    every = np.concatenate([z - g for *_, z, g in pieces])
    assert every.min() >= HMIN
    for piece, *_, z, g in pieces:
        if piece.kind == "sweep":
            assert np.all(np.abs(z - g - ALT) <= TOL), ((z - g).min(), (z - g).max())


def test_without_terrain_the_plan_is_unchanged(tmp_path, aoi, buildings):
    """No --terrain: altitudes above home in frame 3 at --altitude, home at 0 m, no terrain
    block. A DEM flat at 0 m with tolerance 0 flies the very same path, only in AMSL."""
    code, plain = plan_cli(tmp_path, aoi, "--obstacles", str(buildings), name="plain.plan")
    assert code == 0
    flat = write_dem(tmp_path / "zero.tif", lambda x, y: np.zeros_like(x))
    code, draped = plan_cli(tmp_path, aoi, "--obstacles", str(buildings), "--terrain", str(flat),
                            "--terrain-tolerance", "0", name="draped.plan")  # fmt: skip
    assert code == 0
    a, b = read_mission(plain), read_mission(draped)
    assert "terrain" not in a.metadata and "terrain" in b.metadata
    assert a.home[2] == 0.0
    wa = [i for i in a.items if i.is_positional]
    wb = [i for i in b.items if i.is_positional]
    assert {i.frame for i in wa} == {FRAME_GLOBAL_RELATIVE_ALT}
    assert [(i.command, i.lat, i.lon) for i in wa] == [(i.command, i.lat, i.lon) for i in wb]
    assert [i.alt for i in wa] == pytest.approx([i.alt for i in wb], abs=1e-6)


def test_ardupilot_waypoints_are_amsl_with_home_on_the_dem(tmp_path, aoi):
    dem = write_dem(tmp_path / "hill.tif", hill)
    code, out = plan_cli(tmp_path, aoi, "--terrain", str(dem), "--firmware", "ardupilot",
                         name="out.waypoints")  # fmt: skip
    assert code == 0
    mission = read_mission(out)
    assert {i.frame for i in mission.items if i.is_positional} == {FRAME_GLOBAL}
    lat, lon, alt = mission.home
    assert alt == pytest.approx(float(DemFile(dem).at(lon, lat)), abs=0.05)
    takeoff = mission.items[0]
    assert takeoff.alt == pytest.approx(alt + ALT, abs=1e-3)  # home AMSL + the takeoff height


def test_home_alt_given_overrides_the_dem(tmp_path, aoi, capsys):
    dem = write_dem(tmp_path / "hill.tif", hill)
    code, out = plan_cli(tmp_path, aoi, "--terrain", str(dem), "--home-alt", "70")
    assert code == 0
    mission = read_mission(out)
    assert mission.home[2] == 70.0
    assert mission.items[0].alt == pytest.approx(70.0 + ALT)
    capsys.readouterr()
    assert main(["info", str(out)]) == 0
    text = capsys.readouterr().out
    assert f"{ALT:g} m above ground" in text and "hill.tif" in text


def sortie_files(tmp_path: Path, stem: str) -> list[Path]:
    def key(p: Path) -> tuple[int, ...]:
        return tuple(int(t.lstrip("v")) for t in p.stem[len(stem) + 1:].split("-"))

    return sorted(tmp_path.glob(f"{stem}-*.plan"), key=key)


@pytest.mark.parametrize("cut", [("--endurance", "fit"), ("--max-items", "20"),
                                 ("--endurance", "fit", "--vehicles", "2")])  # fmt: skip
def test_sorties_on_the_hill_follow_the_ground_and_fit(tmp_path, aoi, buildings, cut):
    """Cut into sorties, each written sortie sampled every 2 m along its own mission: sweeps
    within the tolerance of --altitude above the DEM, no point below H_min above it, each
    within the endurance (by `info`'s estimate of the file) or the item limit; together they
    take the single mission's photos."""
    from mavplan.mission.summary import summarize

    dem = write_dem(tmp_path / "hill.tif", hill)
    common = ("--obstacles", str(buildings), "--terrain", str(dem))
    code, single = plan_cli(tmp_path, aoi, *common, name="one.plan")
    assert code == 0
    whole = summarize(read_mission(single))
    # An endurance that leaves 40 % of the single mission per sortie (20 % reserve): short
    # enough that the climbs over the hill matter (the first cut's files miss it, and the cut
    # is redone tighter).
    endurance = math.floor(whole.flight_time_s * 0.40 / 0.8 / 60 * 10) / 10
    options = [str(endurance) if o == "fit" else o for o in cut]
    code, out = plan_cli(tmp_path, aoi, *common, *options)
    assert code == 0
    files = sortie_files(tmp_path, "out")
    assert len(files) >= 2 and not out.exists()
    if "--vehicles" in cut:
        assert {f.stem.split("-")[1] for f in files} == {"v1", "v2"}
    photos = 0
    for f in files:
        mission, frame, pieces = written_path(f, dem)
        sweeps = [z - g for piece, *_, z, g in pieces if piece.kind == "sweep"]
        every = np.concatenate([z - g for *_, z, g in pieces])
        assert sweeps, f
        for hag in sweeps:
            assert np.all(np.abs(hag - ALT) <= TOL), (f, hag.min(), hag.max())
        assert every.min() >= HMIN, f
        assert {i.frame for i in mission.items if i.is_positional} == {FRAME_GLOBAL}
        figures = summarize(mission)
        if cut[0] == "--endurance":
            assert figures.flight_time_s <= endurance * 60 * 0.8 + 1e-6, f
        else:
            assert figures.items <= 20, f
        # The sortie's own terrain figures, from its own draping.
        terrain = mission.metadata["terrain"]
        assert terrain["dem"] == "hill.tif"
        assert terrain["sweep_height_above_ground_m"][0] >= ALT - TOL
        photos += figures.photos
    assert whole.photos <= photos <= whole.photos + 2 * len(files)


def test_an_endurance_too_short_for_the_hill_is_one_error_line(tmp_path, aoi, capsys):
    dem = write_dem(tmp_path / "hill.tif", hill)
    code, out = plan_cli(tmp_path, aoi, "--terrain", str(dem), "--endurance", "3")
    err = error_of(capsys, code)
    assert "--endurance 3 min" in err and "raise --endurance" in err
    assert not out.exists() and not list(tmp_path.glob("out-*.plan"))


def test_tolerance_not_below_the_altitude(tmp_path, aoi, capsys):
    dem = write_dem(tmp_path / "hill.tif", hill)
    code, out = plan_cli(tmp_path, aoi, "--terrain", str(dem), "--terrain-tolerance", str(ALT))
    assert "--terrain-tolerance" in error_of(capsys, code)
    assert not out.exists()


def test_preview_shades_the_ground_and_draws_the_profile(tmp_path, aoi, buildings):
    """A flat plan previewed over the hill: its profile goes below the ground; the terrain plan's
    profile stays above H_min. The PNG gets the profile panel (taller), the HTML map the
    hillshade layer and the profile."""
    from mavplan.inputs import read_obstacles
    from mavplan.inputs.terrain import open_dem
    from mavplan.preview.layers import read_layers
    from mavplan.preview.terrain import terrain_layers

    dem = write_dem(tmp_path / "hill.tif", hill)
    assert plan_cli(tmp_path, aoi, "--obstacles", str(buildings), name="flat.plan")[0] == 0
    code, draped = plan_cli(tmp_path, aoi, "--obstacles", str(buildings), "--terrain", str(dem),
                            "--preview", str(tmp_path / "draped.png"))  # fmt: skip
    assert code == 0 and (tmp_path / "draped.png").is_file()
    lowest = {}
    for name in ("flat.plan", "out.plan"):
        layers = read_layers(tmp_path / name)
        t = terrain_layers(read_mission(tmp_path / name), layers.frame, layers.bounds(),
                           open_dem(str(dem)), read_obstacles(str(buildings)))  # fmt: skip
        airborne = (t.distance > 0) & (t.distance < t.distance[-1])
        lowest[name] = float((t.flight - t.ground)[airborne].min())
        assert np.isfinite(t.tops).any()  # the path passes beside or over buildings
    assert lowest["flat.plan"] < 0 < HMIN <= lowest["out.plan"]
    sizes = {}
    for terrain in ((), ("--terrain", str(dem))):
        png = tmp_path / f"p{len(terrain)}.png"
        assert main(["preview", str(tmp_path / "flat.plan"), *terrain, "-o", str(png)]) == 0
        with rasterio.open(png) as img:  # any raster GDAL reads: a PNG too
            sizes[len(terrain)] = img.height
    assert sizes[2] > sizes[0]
    html = tmp_path / "map.html"
    assert main(["preview", str(draped), "--terrain", str(dem), "-o", str(html)]) == 0
    text = html.read_text()
    assert 'id="layer-terrain"' in text and 'id="profile"' in text


def error_of(capsys, code: int) -> str:
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("mavplan: error: ") and "\n" not in err
    return err


def test_dem_too_small_names_the_side(tmp_path, aoi, capsys):
    n = int(2 * HALF / CELL)
    dem = write_dem(tmp_path / "north.tif", hill, rows=slice(0, n // 2 + 5))  # to 25 m south
    code, out = plan_cli(tmp_path, aoi, "--terrain", str(dem))
    err = error_of(capsys, code)
    assert "does not cover the AOI" in err and "south side" in err and "lat " in err
    assert not out.exists()


def test_dem_missing_a_corner_names_the_corner(tmp_path, aoi, capsys):
    n = int(2 * HALF / CELL)
    dem = write_dem(tmp_path / "ne.tif", hill, rows=slice(0, n // 2 + 10),
                    cols=slice(n // 2 - 10, n))  # fmt: skip
    code, out = plan_cli(tmp_path, aoi, "--terrain", str(dem))
    err = error_of(capsys, code)
    assert "south-west corner" in err
    assert not out.exists()


def test_nodata_hole_is_an_error_that_says_where(tmp_path, aoi, capsys):
    dem = write_dem(tmp_path / "hole.tif", hill, hole=(100, 50, 130, 80))
    code, out = plan_cli(tmp_path, aoi, "--terrain", str(dem))
    err = error_of(capsys, code)
    assert "no data" in err
    lat = float(err.split("around lat ")[1].split(",")[0])
    lon = float(err.split(", lon ")[1].split(" ")[0])
    (hole_lon, hole_lat), = [lonlat(115, 65)]  # fmt: skip
    assert abs(lat - hole_lat) < 1e-4 and abs(lon - hole_lon) < 2e-4  # within ~10 m
    assert not out.exists()


@pytest.mark.parametrize(
    ("kind", "expect"),
    [("nocrs", "has no CRS"), ("feet", "in feet"), ("garbage", "cannot read DEM")],
)
def test_bad_dem_files(tmp_path, aoi, capsys, kind, expect):
    path = tmp_path / f"{kind}.tif"
    if kind == "nocrs":
        write_dem(path, hill, crs=None)
    elif kind == "feet":
        write_dem(path, hill, units="ft")
    else:
        path.write_text("not a raster\n")
    code, out = plan_cli(tmp_path, aoi, "--terrain", str(path))
    err = error_of(capsys, code)
    assert expect in err and ";" in err  # the problem, then the fix
    assert not out.exists()


class StepGround:
    """Ground at 0 m, rising to ``height`` at x ≥ ``at`` (a cliff), for the public functions."""

    resolution_m = 1.0

    def __init__(self, at: float, height: float):
        self.at, self.height = at, height

    def heights(self, x, y):
        return np.where(np.asarray(x) >= self.at, self.height, 0.0)


def one_sweep_plan(length: float = 400.0, altitude: float = ALT) -> Plan:
    leg = Leg(((0.0, 0.0, altitude), (length, 0.0, altitude)), "sweep")
    return Plan((leg,), leg.start, leg.end, altitude, 20.0, 10.0, (40.0, 30.0), "test", 90.0,
                box(-10, -10, length + 10, 10))  # fmt: skip


def test_climb_limit_starts_the_climb_before_the_cliff():
    """With a climb limit the profile never climbs steeper than it, and is still at least
    H_min above the ground at the top of the cliff (it started climbing early enough)."""
    ground = StepGround(200.0, 30.0)
    limit = 0.25
    draped, report = follow_terrain(one_sweep_plan(), ground, tolerance=TOL, h_min=HMIN,
                                    along_per_m=0.5, front_overlap=60,
                                    limits=SlopeLimits(climb=limit, sink=0.5))  # fmt: skip
    pts = np.asarray(draped.legs[0].points)
    slopes = np.diff(pts[:, 2]) / np.diff(pts[:, 0])
    assert slopes.max() <= limit + 1e-9
    xs = np.linspace(0, 400, 4001)
    z = np.interp(xs, pts[:, 0], pts[:, 2])
    assert np.all(z - ground.heights(xs, 0 * xs) >= HMIN - 1e-9)
    assert pts[:, 2].max() > 30 + ALT - TOL  # it does climb up the cliff
    assert report.path_hag_min >= HMIN - 1e-9
    unlimited, _ = follow_terrain(one_sweep_plan(), ground, tolerance=TOL, h_min=HMIN,
                                  along_per_m=0.5, front_overlap=60)  # fmt: skip
    steepest = np.diff(np.asarray(unlimited.legs[0].points), axis=0)
    assert (steepest[:, 2] / steepest[:, 0]).max() > limit  # without it, a steeper climb


def test_trigger_distance_follows_the_lowest_height_on_the_sweep():
    draped, report = follow_terrain(one_sweep_plan(), FlatGround(100.0), tolerance=TOL,
                                    h_min=HMIN, along_per_m=0.5, front_overlap=60)  # fmt: skip
    # Flat: the sweep is flown at exactly the altitude, the trigger is the nominal one (less
    # the allowance for the ground between samples: a quarter metre of height, 0.05 m here).
    assert report.sweep_hag == (ALT, ALT)
    assert 0.5 * ALT * 0.4 - 0.06 <= draped.sweep_triggers[0] <= 0.5 * ALT * 0.4
    # Ground waving ±3 m: inside the ±5 m band the sweep flies straight, about 57 m above the
    # crests; the trigger distance is that of the lowest height.
    waves, rep2 = follow_terrain(one_sweep_plan(), WaveGround(), tolerance=TOL, h_min=HMIN,
                                 along_per_m=0.5, front_overlap=60)  # fmt: skip
    assert len(waves.legs[0].points) == 2
    assert ALT - TOL <= rep2.sweep_hag[0] < ALT - 2
    assert waves.sweep_triggers[0] == pytest.approx(0.5 * rep2.sweep_hag[0] * 0.4, abs=0.06)
    assert waves.sweep_triggers[0] <= 0.5 * rep2.sweep_hag[0] * 0.4


class WaveGround:
    resolution_m = 1.0

    def heights(self, x, y):
        return 3.0 * np.sin(np.asarray(x, float) / 10.0)


def test_standing_obstacles_top_is_ground_at_footprint_plus_height():
    """On a plane rising 0.5 m per m east, a 10 m wide building's top is the ground at its
    centre + its height; the planner sees it from the lowest ground within D_safe."""

    class Plane:
        resolution_m = 1.0

        def heights(self, x, y):
            return 0.5 * np.asarray(x, float)

    building = LocalObstacle(box(100, 0, 110, 10), 20.0, "b")
    nfz = LocalObstacle(box(0, 0, 5, 5), math.inf, "nfz")
    s = standing_obstacles((building, nfz), Plane(), d_safe=10.0, tolerance=TOL)
    assert s.tops[0].height == pytest.approx(0.5 * 105 + 20, abs=0.01)
    # Lowest ground within D_safe: x = 90 → 45 m; seen as top − 45 + tolerance.
    assert s.planning[0].height == pytest.approx(0.5 * 105 + 20 - 0.5 * 90 + TOL, abs=0.6)
    assert math.isinf(s.planning[1].height) and math.isinf(s.tops[1].height)
