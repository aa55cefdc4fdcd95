"""KML areas, as drawn in Google Earth or exported from a GIS.

Only what an area needs is read: the first ``<Polygon>``'s outer and inner boundaries. Tags are
matched by local name so that files with, without or with an unusual KML namespace all work,
and ``xml.etree`` keeps this free of extra dependencies.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

from mavplan.errors import InputError
from mavplan.inputs.validate import KML, check_area_limits, polygon_from_rings
from mavplan.model import Area

_OTHER_GEOMETRIES = ("Point", "LineString", "LinearRing", "Model", "Track", "MultiTrack")
_COMMA = re.compile(r"\s*,\s*")


def _local(tag: object) -> str:
    return tag.rsplit("}", 1)[-1] if isinstance(tag, str) else ""


def _children(element: ET.Element, name: str) -> list[ET.Element]:
    return [child for child in element if _local(child.tag) == name]


def _number(token: str) -> float | str:
    """A coordinate token as a float; left as text so validation can say what was wrong."""
    try:
        return float(token)
    except ValueError:
        return token


def parse_coordinates(text: str | None) -> list[list[float | str]]:
    """KML ``lon,lat[,alt]`` tuples separated by whitespace (spaces after commas tolerated)."""
    normalised = _COMMA.sub(",", (text or "").strip())
    return [[_number(t) for t in chunk.split(",")] for chunk in normalised.split()]


def _ring_text(boundary: ET.Element) -> list[str | None]:
    rings = []
    for ring in _children(boundary, "LinearRing"):
        coords = _children(ring, "coordinates")
        rings.append((coords[0].text or "") if coords else None)
    return rings


def _first_polygon(root: ET.Element, path: Path) -> ET.Element:
    for element in root.iter():
        if _local(element.tag) == "Polygon":
            return element
    found = sorted({_local(e.tag) for e in root.iter()} & set(_OTHER_GEOMETRIES))
    detail = f" (found {', '.join(found)})" if found else ""
    raise InputError(f"{path}: no <Polygon> in the KML{detail}; the area must be a Polygon")


def area_from_kml(root: ET.Element, path: Path) -> Area:
    """A parsed KML document -> the :class:`Area` of its first Polygon (holes kept)."""
    polygon = _first_polygon(root, path)
    outer = [t for b in _children(polygon, "outerBoundaryIs") for t in _ring_text(b)]
    if not outer or outer[0] is None:
        raise InputError(
            f"{path}: the first <Polygon> has no outerBoundaryIs/LinearRing/coordinates; "
            "give it an outer boundary"
        )
    inner = [t for b in _children(polygon, "innerBoundaryIs") for t in _ring_text(b)]
    rings = [parse_coordinates(text) for text in [outer[0], *inner]]
    shape = polygon_from_rings(rings, f"{path}: first <Polygon>", KML)
    check_area_limits(shape, str(path))
    return Area(shape, path.stem)
