"""Checks every input file and polygon passes before the planner sees it.

The planner works in a flat local frame and trusts its polygons, so a bad coordinate or a bowtie
polygon would surface much later as a baffling planning failure. These checks catch the usual
mistakes at the door (swapped lat/lon, projected metres, unclosed or crossing outlines, an area
too large for the local frame) and raise one-line :class:`~mavplan.errors.InputError` messages
that name the file, the place in it and the fix.
"""

from __future__ import annotations

import json
import math
import re
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pyproj import Geod
from shapely.geometry import Polygon
from shapely.validation import explain_validity

from mavplan.errors import InputError

LonLat = tuple[float, float]

MAX_AREA_KM2 = 100.0
"""Largest AOI accepted: beyond this the flat local frame's distortion is no longer negligible."""

MAX_EXTENT_KM = 20.0
"""Widest AOI accepted (east-west or north-south), for the same reason."""

_GEOD = Geod(ellps="WGS84")
_PROJECTED_LIMIT = 360.0
_FIX_GEOMETRY = "fix the outline (e.g. QGIS 'Fix geometries') and try again"
_SPLIT_AREA = (
    "the planner's flat local frame grows less accurate with distance, "
    "so split the area into smaller ones and plan each separately"
)


@dataclass(frozen=True)
class CoordOrder:
    """How a file format orders a position, so that messages can say what it expects."""

    fmt: str
    lat_first: bool
    wants: str


GEOJSON = CoordOrder("GeoJSON", lat_first=False, wants="[lon, lat]")
KML = CoordOrder("KML", lat_first=False, wants="lon,lat[,alt]")
QGC_PLAN = CoordOrder("QGC .plan", lat_first=True, wants="[lat, lon]")


# --- files -------------------------------------------------------------------------------------


def read_bytes(path: Path) -> bytes:
    """Read a whole input file, turning OS errors into a message that names the file."""
    if not path.exists():
        raise InputError(f"{path}: no such file; check the path")
    if path.is_dir():
        raise InputError(f"{path}: is a directory; pass a file")
    try:
        return path.read_bytes()
    except OSError as exc:
        raise InputError(f"{path}: cannot read the file ({exc.strerror or exc})") from exc


def decode_utf8(path: Path, data: bytes) -> str:
    """Decode as UTF-8 (a BOM is tolerated), because GeoJSON and .plan files must be UTF-8."""
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(
            f"{path}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start}); "
            "save it as UTF-8"
        ) from exc


def load_json(path: Path) -> Any:
    """Parse a JSON file, reporting where the syntax breaks."""
    text = decode_utf8(path, read_bytes(path))
    if not text.strip():
        raise InputError(f"{path}: the file is empty; expected JSON")
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(
            f"{path}: not valid JSON ({exc.msg} at line {exc.lineno} column {exc.colno})"
        ) from exc


_XML_ENCODING = re.compile(rb"""^\s*<\?xml[^>]*encoding\s*=\s*["']([A-Za-z0-9._-]+)["']""")


def load_xml(path: Path) -> ET.Element:
    """Parse an XML file; UTF-8 unless its declaration names another encoding."""
    data = read_bytes(path)
    declared = _XML_ENCODING.match(data.lstrip(b"\xef\xbb\xbf"))
    if declared is None or declared.group(1).lower() in (b"utf-8", b"utf8"):
        decode_utf8(path, data)
    if not data.strip():
        raise InputError(f"{path}: the file is empty; expected XML")
    try:
        return ET.fromstring(data)
    except ET.ParseError as exc:
        raise InputError(f"{path}: not valid XML ({exc})") from exc


# --- coordinates -------------------------------------------------------------------------------


def _ring_label(ring_index: int) -> str:
    return "the outer ring" if ring_index == 0 else f"hole {ring_index}"


def _is_number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _show(position: Sequence[Any]) -> str:
    return "[" + ", ".join(repr(v) for v in position) + "]"


def _range_problem(lon: float, lat: float) -> str | None:
    problems = []
    if not -90.0 <= lat <= 90.0:
        problems.append(f"latitude {lat!r} is outside [-90, 90]")
    if not -180.0 <= lon <= 180.0:
        problems.append(f"longitude {lon!r} is outside [-180, 180]")
    return " and ".join(problems) or None


def _range_hint(first: float, second: float, order: CoordOrder) -> str:
    """Guess why a position is out of range; only claim a swap when swapping would fix it."""
    lon, lat = (first, second) if order.lat_first else (second, first)  # the swapped reading
    if _range_problem(lon, lat) is None:
        actual = "lon, lat" if order.lat_first else "lat, lon"
        return f"looks like ({actual}) order; {order.fmt} wants {order.wants}"
    if max(abs(first), abs(second)) > _PROJECTED_LIMIT:
        return (
            "these look like projected coordinates (metres): reproject to WGS84 lon/lat (EPSG:4326)"
        )
    return f"coordinates must be WGS84 degrees, {order.fmt} wants {order.wants}"


def check_position(position: Any, where: str, label: str, order: CoordOrder) -> LonLat:
    """One position -> (lon, lat): numbers, finite, in range, with a hint when it is not."""
    if not isinstance(position, (list, tuple)) or len(position) < 2:
        raise InputError(
            f"{where}: {label} is {position!r}; each position needs two numbers, "
            f"{order.fmt} wants {order.wants}"
        )
    first, second = position[0], position[1]
    for value in (first, second):
        if not _is_number(value):
            raise InputError(
                f"{where}: {label} {_show(position)}: {value!r} is not a number; "
                f"{order.fmt} wants {order.wants} in degrees"
            )
        if not math.isfinite(value):
            raise InputError(
                f"{where}: {label} {_show(position)}: coordinates must be finite numbers, "
                f"found {value!r}"
            )
    lat, lon = (first, second) if order.lat_first else (second, first)
    problem = _range_problem(lon, lat)
    if problem is not None:
        raise InputError(
            f"{where}: {label} {_show(position)}: {problem}; {_range_hint(first, second, order)}"
        )
    return float(lon), float(lat)


def check_ring(ring: Any, where: str, ring_index: int, order: CoordOrder) -> list[LonLat]:
    """A ring of positions -> (lon, lat) list with at least 3 distinct vertices."""
    name = _ring_label(ring_index)
    if not isinstance(ring, (list, tuple)):
        raise InputError(f"{where}: {name} is {ring!r}, not a list of positions")
    if not ring:
        raise InputError(f"{where}: {name} is empty; give the polygon's coordinates")
    points = [check_position(p, where, f"point {k} of {name}", order) for k, p in enumerate(ring)]
    distinct = len(set(points))
    if distinct < 3:
        raise InputError(
            f"{where}: {name} has {distinct} distinct vertices; a polygon needs at least 3"
        )
    return points


def polygon_from_rings(rings: Any, where: str, order: CoordOrder) -> Polygon:
    """Validated rings (outer first, then holes) -> a valid shapely polygon in (lon, lat)."""
    if not isinstance(rings, (list, tuple)) or not rings:
        raise InputError(f"{where}: the geometry is empty; give the polygon's coordinates")
    checked = [check_ring(ring, where, i, order) for i, ring in enumerate(rings)]
    return check_polygon(Polygon(checked[0], checked[1:]), where)


# --- polygons ----------------------------------------------------------------------------------

_LOCATED = re.compile(r"^(?P<reason>.*?)\s*\[(?P<x>\S+) (?P<y>\S+)\]\s*$")


def _describe_invalidity(polygon: Polygon) -> str:
    """shapely's reason, with its "[x y]" location spelled out as lat/lon for a human."""
    explanation = explain_validity(polygon)
    match = _LOCATED.match(explanation)
    if match is None:
        return explanation.lower()
    reason = match["reason"][:1].lower() + match["reason"][1:]
    try:
        lon, lat = float(match["x"]), float(match["y"])
    except ValueError:
        return explanation.lower()
    return f"{reason} near lat {lat:.5f}, lon {lon:.5f}"


def check_polygon(polygon: Polygon, where: str) -> Polygon:
    """Reject empty, flat and invalid (e.g. self-intersecting) polygons, saying where."""
    if polygon.is_empty:
        raise InputError(f"{where}: the geometry is empty; give the polygon's coordinates")
    if polygon.exterior.convex_hull.area == 0.0:
        raise InputError(
            f"{where}: the polygon has zero area (all vertices on one line); {_FIX_GEOMETRY}"
        )
    if not polygon.is_valid:
        raise InputError(
            f"{where}: the polygon is invalid: {_describe_invalidity(polygon)}; {_FIX_GEOMETRY}"
        )
    return polygon


def _widths_km(polygon: Polygon) -> tuple[float, float]:
    """East-west and north-south extent of the bounding box, geodesic, in km."""
    min_lon, min_lat, max_lon, max_lat = polygon.bounds
    lats = [min_lat, max_lat] + ([0.0] if min_lat < 0.0 < max_lat else [])
    east_west = max(_GEOD.inv(min_lon, lat, max_lon, lat)[2] for lat in lats)
    north_south = _GEOD.inv(min_lon, min_lat, min_lon, max_lat)[2]
    return east_west / 1000.0, north_south / 1000.0


def check_area_limits(polygon: Polygon, where: str) -> Polygon:
    """Refuse an AOI so large that the planner's local tangent-plane frame would distort it."""
    min_lon, _, max_lon, _ = polygon.bounds
    if max_lon - min_lon > 180.0:
        raise InputError(
            f"{where}: the area spans {max_lon - min_lon:.0f} degrees of longitude (or crosses "
            f"the antimeridian); {_SPLIT_AREA}"
        )
    area_km2 = abs(_GEOD.geometry_area_perimeter(polygon)[0]) / 1e6
    if area_km2 > MAX_AREA_KM2:
        raise InputError(
            f"{where}: the area is {area_km2:.1f} km² (limit {MAX_AREA_KM2:.0f} km²); {_SPLIT_AREA}"
        )
    east_west, north_south = _widths_km(polygon)
    for extent, direction in ((east_west, "east-west"), (north_south, "north-south")):
        if extent > MAX_EXTENT_KM:
            raise InputError(
                f"{where}: the area is {extent:.1f} km wide {direction} "
                f"(limit {MAX_EXTENT_KM:.0f} km); {_SPLIT_AREA}"
            )
    return polygon
