"""Terrain from a DEM: any GDAL raster (GeoTIFF, SRTM ``.hgt``, …) in any CRS, read with rasterio.

:func:`open_dem` checks the file (readable, has a CRS, heights in metres) before any planning;
:func:`prepare_ground` reads the part under the flight region once, checks that it covers that
region without holes (errors say where), and returns a :class:`Ground`: an immutable value
holding that window of heights, which the planning stages query through
:class:`~mavplan.planning.terrain.GroundModel` (``heights(x, y)`` at ENU points). A query point
is taken to the DEM's CRS with pyproj (ENU → WGS84 → DEM CRS) and the height is interpolated
bilinearly between the four nearest cell centres, so the written mission can be checked against
the same file with any GDAL tool.

Heights are taken as metres above mean sea level (SRTM's and most national DEMs' orthometric
heights), the altitude reference of MAVLink's ``MAV_FRAME_GLOBAL``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
import shapely
from pyproj import CRS, Transformer
from shapely.geometry import Polygon, box

from ..errors import InputError
from ..geodesy import LocalFrame

# Band units meaning metres, and feet (any flavour), as GDAL drivers spell them.
METRE_UNITS = frozenset({"", "m", "metre", "meter", "metres", "meters"})
FEET_UNITS = frozenset({"ft", "foot", "feet", "us-ft", "ft_us", "us survey foot", "us_survey_foot",
                        "international foot", "foot_us", "us foot"})  # fmt: skip
# Region edges are densified to this before they are taken to the DEM's CRS (curved there).
DENSIFY_M = 20.0
# Metres per degree of latitude (for a geographic DEM's cell size).
M_PER_DEG = 111_320.0
COMPASS = ("east", "north-east", "north", "north-west", "west", "south-west", "south",
           "south-east")  # fmt: skip


@dataclass(frozen=True)
class Dem:
    """An opened, checked DEM file: its CRS, bounds (DEM CRS), cell size and band 1's units."""

    path: str
    crs_wkt: str
    bounds: tuple[float, float, float, float]
    cell: tuple[float, float]
    units: str

    @property
    def name(self) -> str:
        return Path(self.path).name


def open_dem(path: str) -> Dem:
    """Check that ``path`` is a DEM mavplan can use: a raster GDAL reads, with a CRS and heights
    in metres.

    Parameters
    ----------
    path : a GeoTIFF, SRTM ``.hgt`` or any other GDAL raster; band 1 is the height.

    Returns
    -------
    Dem

    Raises
    ------
    InputError : unreadable file, no CRS, heights in feet or in an unknown unit.

    Examples
    --------
    >>> open_dem("missing.tif")
    Traceback (most recent call last):
    ...
    mavplan.errors.InputError: DEM 'missing.tif' does not exist; check the path given to --terrain
    """
    import rasterio
    from rasterio.errors import RasterioIOError

    if not Path(path).exists():
        raise InputError(f"DEM '{path}' does not exist; check the path given to --terrain")
    try:
        with rasterio.open(path) as src:
            crs, bounds, res, units = src.crs, tuple(src.bounds), src.res, src.units[0] or ""
    except RasterioIOError as exc:
        reason = str(exc).splitlines()[0].split(": ")[-1].rstrip(".")
        raise InputError(f"cannot read DEM '{path}' ({reason}); give a GeoTIFF, SRTM .hgt or "
                         "another raster GDAL reads") from None  # fmt: skip
    if crs is None:
        raise InputError(
            f"DEM '{path}' has no CRS, so its cells cannot be placed; assign one "
            "(e.g. gdal_edit.py -a_srs EPSG:4326 FILE) or export it with its CRS"
        )
    unit = units.strip().lower()
    if unit in FEET_UNITS:
        raise InputError(
            f"DEM '{path}' has heights in feet ('{units}'); convert them to metres "
            "(e.g. gdal_calc.py -A FILE --calc='A*0.3048' --outfile DEM_M.tif)"
        )
    if unit not in METRE_UNITS:
        raise InputError(
            f"DEM '{path}' has heights in '{units}', not metres; convert them to "
            "metres or set the band's unit to 'metre' if they already are"
        )
    return Dem(str(path), crs.to_wkt(), bounds, (float(res[0]), float(res[1])), units)


@dataclass(frozen=True, eq=False)
class Ground:
    """The ground from a DEM window, queried at ENU points of ``frame`` (see module docstring).

    ``z[row, col]`` are the window's heights (NaN = no data), ``to_pixel`` the affine map
    (a, b, c, d, e, f) from DEM CRS (X, Y) to fractional (col, row) of the window, cell corners
    at integers; ``resolution_m`` the cell size in metres; ``name`` the DEM's file name.
    """

    frame: LocalFrame
    crs_wkt: str
    z: np.ndarray = field(repr=False)
    to_pixel: tuple[float, float, float, float, float, float]
    resolution_m: float
    name: str = ""

    @cached_property
    def _to_dem(self) -> Transformer:
        return Transformer.from_crs(CRS.from_epsg(4326), CRS.from_wkt(self.crs_wkt),
                                    always_xy=True)  # fmt: skip

    def heights(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Ground heights (m AMSL) at ENU points (x, y); NaN outside the window or on no data.

        Examples
        --------
        See ``tests/test_terrain.py`` (a DEM is a file).
        """
        lon, lat = self.lonlat(np.asarray(x, float), np.asarray(y, float))
        return self.heights_lonlat(lon, lat)

    def lonlat(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """WGS84 (lon, lat) of ENU surface points (the tangent plane's drop put back).

        Examples
        --------
        See ``tests/test_terrain.py`` (a Ground comes from a DEM file).
        """
        up = -(x**2 + y**2) / (2 * 6_371_000.0)
        lon, lat, _ = self.frame.to_geodetic(x, y, up)
        return lon, lat

    def heights_lonlat(self, lon: np.ndarray, lat: np.ndarray) -> np.ndarray:
        """Ground heights at WGS84 (lon, lat), bilinear between cell centres; NaN outside.

        Examples
        --------
        See ``tests/test_terrain.py`` (a Ground comes from a DEM file).
        """
        lon, lat = np.asarray(lon, float), np.asarray(lat, float)
        if lon.size == 0:
            return np.zeros(lon.shape)
        X, Y = self._to_dem.transform(lon, lat)
        a, b, c, d, e, f = self.to_pixel
        col = a * X + b * Y + c - 0.5
        row = d * X + e * Y + f - 0.5
        return bilinear(self.z, np.asarray(col), np.asarray(row))


def bilinear(z: np.ndarray, col: np.ndarray, row: np.ndarray) -> np.ndarray:
    """``z`` interpolated at fractional (col, row) of cell centres; within half a cell of the
    edge the edge value is used, beyond it (and next to no data) NaN.

    Parameters
    ----------
    z : (rows, cols) heights, NaN = no data.
    col, row : fractional indices of cell centres (0 = the first centre).

    Returns
    -------
    np.ndarray of heights, the shape of ``col``.

    Examples
    --------
    >>> bilinear(np.array([[0.0, 10.0], [20.0, 30.0]]), np.array([0.5]), np.array([0.5]))
    array([15.])
    """
    rows, cols = z.shape
    inside = (col >= -0.5) & (col <= cols - 0.5) & (row >= -0.5) & (row <= rows - 0.5)
    cc = np.clip(col, 0, cols - 1)
    rr = np.clip(row, 0, rows - 1)
    c0 = np.clip(np.floor(cc).astype(int), 0, max(cols - 2, 0))
    r0 = np.clip(np.floor(rr).astype(int), 0, max(rows - 2, 0))
    c1, r1 = np.minimum(c0 + 1, cols - 1), np.minimum(r0 + 1, rows - 1)
    tc, tr = np.clip(cc - c0, 0, 1), np.clip(rr - r0, 0, 1)
    top = z[r0, c0] * (1 - tc) + z[r0, c1] * tc
    bottom = z[r1, c0] * (1 - tc) + z[r1, c1] * tc
    out = top * (1 - tr) + bottom * tr
    return np.where(inside, out, np.nan)


def prepare_ground(dem: Dem, frame: LocalFrame, region: Polygon, what: str) -> Ground:
    """Read the DEM under ``region`` (ENU polygon of ``frame``) into a :class:`Ground`.

    Parameters
    ----------
    dem : the opened DEM.
    frame : the plan's ENU frame.
    region : where the ground must be known (the flight region, ENU).
    what : the region as the user knows it, for errors ("the AOI plus a 35 m margin").

    Returns
    -------
    Ground over the region's bounding box (and a cell or two more).

    Raises
    ------
    InputError : the DEM does not cover ``region`` (which side, and the lat/lon range it should
        cover), or has no data somewhere in it (where).
    """
    import rasterio
    from rasterio.windows import Window, from_bounds

    to_dem = Transformer.from_crs(CRS.from_epsg(4326), CRS.from_wkt(dem.crs_wkt), always_xy=True)
    lonlat = frame.geometry_to_lonlat(shapely.segmentize(region, DENSIFY_M))
    in_dem = shapely.transform(lonlat, lambda xy: np.column_stack(to_dem.transform(*xy.T)))
    _check_extent(dem, frame, region, lonlat, in_dem, what)
    with rasterio.open(dem.path) as src:
        full = Window(0, 0, src.width, src.height)
        w = from_bounds(*in_dem.bounds, transform=src.transform)
        c0, r0 = math.floor(w.col_off) - 2, math.floor(w.row_off) - 2
        c1, r1 = math.ceil(w.col_off + w.width) + 2, math.ceil(w.row_off + w.height) + 2
        window = Window(c0, r0, c1 - c0, r1 - r0).intersection(full)
        band = src.read(1, window=window, masked=True).astype(float)
        scale, offset = src.scales[0], src.offsets[0]
        affine = src.window_transform(window)
    z = np.ma.filled(band * scale + offset, np.nan)
    z.setflags(write=False)
    inv = ~affine
    ground = Ground(frame, dem.crs_wkt, z, (inv.a, inv.b, inv.c, inv.d, inv.e, inv.f),
                    _cell_metres(dem, frame), dem.name)  # fmt: skip
    _check_holes(dem, ground, affine, in_dem, what)
    return ground


def _cell_metres(dem: Dem, frame: LocalFrame) -> float:
    crs = CRS.from_wkt(dem.crs_wkt)
    dx, dy = dem.cell
    if crs.is_geographic:
        return min(dx * M_PER_DEG * math.cos(math.radians(frame.lat0)), dy * M_PER_DEG)
    factor = crs.axis_info[0].unit_conversion_factor if crs.axis_info else 1.0
    return min(dx, dy) * factor


def _check_extent(dem: Dem, frame: LocalFrame, region: Polygon, lonlat: Polygon,
                  in_dem: Polygon, what: str) -> None:  # fmt: skip
    """Refuse a DEM whose extent misses part of ``region``: say on which side, and how much."""
    extent = box(*dem.bounds)
    missing = in_dem.difference(extent)
    if missing.area <= 1e-9 * max(in_dem.area, 1e-12):
        return
    lon0, lat0, lon1, lat1 = lonlat.bounds
    need = f"lat {lat0:.5f}..{lat1:.5f}, lon {lon0:.5f}..{lon1:.5f}"
    if not in_dem.intersects(extent):
        raise InputError(f"DEM '{dem.name}' does not overlap {what} at all (is its CRS right?); "
                         f"give a DEM that covers {need}")  # fmt: skip
    # Where the missing part is, seen from the region's centre, in ENU metres.
    from_dem = Transformer.from_crs(CRS.from_wkt(dem.crs_wkt), CRS.from_epsg(4326),
                                    always_xy=True)  # fmt: skip
    gone = shapely.transform(missing, lambda xy: np.column_stack(from_dem.transform(*xy.T)))
    gone_enu = frame.geometry_to_enu(gone)
    c = region.centroid
    g = gone_enu.centroid
    sector = int(round(math.degrees(math.atan2(g.y - c.y, g.x - c.x)) / 45.0)) % 8
    where = shapely.Point(gone.representative_point())
    share = gone_enu.area / max(region.area, 1e-9)
    raise InputError(
        f"DEM '{dem.name}' does not cover {what}: it stops short on the {COMPASS[sector]} "
        f"{'corner' if sector % 2 else 'side'} "
        f"({share:.0%} of it uncovered, e.g. at lat {where.y:.5f}, lon {where.x:.5f}); give a "
        f"DEM that covers {need}"
    )


def _check_holes(dem: Dem, ground: Ground, affine, in_dem: Polygon, what: str) -> None:
    """Refuse no-data cells whose value a point of ``in_dem`` would interpolate from."""
    rows, cols = np.nonzero(np.isnan(ground.z))
    if not len(rows):
        return
    X = affine.a * (cols + 0.5) + affine.b * (rows + 0.5) + affine.c
    Y = affine.d * (cols + 0.5) + affine.e * (rows + 0.5) + affine.f
    reach = 1.5 * max(abs(affine.a), abs(affine.e), abs(affine.b), abs(affine.d))
    near = shapely.dwithin(in_dem, shapely.points(np.asarray(X), np.asarray(Y)), reach)
    if not near.any():
        return
    from_dem = Transformer.from_crs(CRS.from_wkt(dem.crs_wkt), CRS.from_epsg(4326),
                                    always_xy=True)  # fmt: skip
    lon, lat = from_dem.transform(np.asarray(X)[near], np.asarray(Y)[near])
    raise InputError(
        f"DEM '{dem.name}' has no data in {int(near.sum())} cells inside {what}, around lat "
        f"{np.median(lat):.5f}, lon {np.median(lon):.5f} (lat {lat.min():.5f}..{lat.max():.5f}, "
        f"lon {lon.min():.5f}..{lon.max():.5f}); fill the hole (e.g. gdal_fillnodata.py) or give "
        "a DEM without holes there"
    )
