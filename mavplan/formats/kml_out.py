"""KML export of a mission's flight path, for a look in Google Earth (OGC KML 2.2).

The path is the one the items fly (:func:`mavplan.mission.flown.flight_pieces`: takeoff, every
positional item, RTL or LAND), split where the camera goes on or off: sweeps and connections are
separate, separately styled LineStrings in two folders, each Placemark numbered in flight order
(``ExtendedData`` ``order``). The AOI (from the file's ``mavplan`` block) and the keep-out fence
polygons are clamped to the ground. Coordinates are the items' own, 8 decimals like a ``.plan``.

Altitudes: ``relativeToGround`` is the mission's "above home", right where the ground is as high
as home; ``absolute`` adds the home altitude AMSL (``--home-alt``), right over terrain that is not
flat, but only if that altitude is the true one. By default the mode is ``absolute`` when the
mission has a home altitude other than 0, else ``relativeToGround``.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from typing import Literal

from ..errors import InputError
from ..mission.flown import flight_pieces
from ..mission.items import Mission
from ..mission.summary import key_figures
from .atomic import write_text_atomic

AltitudeMode = Literal["absolute", "relativeToGround"]
KML_NS = "http://www.opengis.net/kml/2.2"
# KML colours are aabbggrr; the same palette as the preview (mavplan.preview.style).
_STYLES = {
    "sweep": {"line": ("ffc06515", 3.0)},
    "connection": {"line": ("ffaa248e", 2.0)},
    "aoi": {"line": ("ff327d2e", 2.5), "poly": ("33327d2e", None)},
    "keep_out": {"line": ("ff2828c6", 2.0), "poly": ("662828c6", None)},
}


def mission_kml(
    mission: Mission, *, altitude_mode: AltitudeMode | None = None, name: str = "mavplan mission"
) -> str:
    """The KML document for ``mission`` as text (UTF-8, with an XML declaration)."""
    home_lat, home_lon, home_alt = mission.home
    if altitude_mode is None:
        altitude_mode = "absolute" if home_alt != 0 else "relativeToGround"
    if altitude_mode not in ("absolute", "relativeToGround"):
        raise InputError(
            f"unknown KML altitude mode {altitude_mode!r}; use 'absolute' or 'relativeToGround'"
        )
    offset = home_alt if altitude_mode == "absolute" else 0.0

    ET.register_namespace("", KML_NS)
    kml = ET.Element(f"{{{KML_NS}}}kml")
    doc = _sub(kml, "Document")
    _sub(doc, "name", name)
    _sub(doc, "description", _description(mission, altitude_mode))
    for style_id, parts in _STYLES.items():
        style = _sub(doc, "Style", id=style_id)
        if "line" in parts:
            line = _sub(style, "LineStyle")
            _sub(line, "color", parts["line"][0])
            _sub(line, "width", f"{parts['line'][1]:g}")
        poly = _sub(style, "PolyStyle")
        if "poly" in parts:
            _sub(poly, "color", parts["poly"][0])
        else:
            _sub(poly, "fill", "0")

    pieces = flight_pieces(mission)
    folders = {
        "sweep": _folder(doc, "Sweeps (camera on)"),
        "connection": _folder(doc, "Connections (camera off)"),
    }
    counts = {"sweep": 0, "connection": 0}
    for order, piece in enumerate(pieces):
        counts[piece.kind] += 1
        mark = _sub(folders[piece.kind], "Placemark")
        _sub(mark, "name", f"{piece.kind} {counts[piece.kind]}")
        if piece.kind == "sweep":
            _sub(mark, "description", f"camera on, a photo every {piece.trigger_distance:g} m")
        _sub(mark, "styleUrl", f"#{piece.kind}")
        data = _sub(mark, "ExtendedData")
        _sub(_sub(data, "Data", name="order"), "value", str(order))
        ls = _sub(mark, "LineString")
        _sub(ls, "altitudeMode", altitude_mode)
        _sub(ls, "coordinates", _coordinates(piece.points, offset))

    outlines = _folder(doc, "Area and keep-out zones")
    aoi = (mission.metadata or {}).get("aoi")
    if isinstance(aoi, list) and len(aoi) >= 3:
        _polygon(outlines, "area of interest", "aoi", [(p[0], p[1]) for p in aoi])
    for i, fence in enumerate(f for f in mission.fence_polygons if not f.inclusion):
        _polygon(outlines, f"keep-out {i + 1} (fence exclusion)", "keep_out", fence.vertices)

    home = _sub(doc, "Placemark")
    _sub(home, "name", "home")
    point = _sub(home, "Point")
    _sub(point, "altitudeMode", "clampToGround")
    _sub(point, "coordinates", _coordinates([(home_lat, home_lon, 0.0)], 0.0))

    ET.indent(kml, space=" ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(kml, "unicode") + "\n"


def write_kml(
    path: str | os.PathLike[str], mission: Mission, *, altitude_mode: AltitudeMode | None = None
) -> None:
    """Write the KML of ``mission`` atomically (see :func:`mission_kml`)."""
    text = mission_kml(mission, altitude_mode=altitude_mode, name=os.path.basename(path))
    write_text_atomic(path, text)


def _description(mission: Mission, altitude_mode: str) -> str:
    figures = key_figures(mission)
    if altitude_mode == "absolute":
        ref = f"absolute: home at {mission.home[2]:g} m AMSL + height above home"
    else:
        ref = "relative to ground: metres above home"
    return f"{figures.line()}. Altitudes {ref}."


def _coordinates(points, offset: float) -> str:
    """KML's "lon,lat,alt" tuples, space-separated."""
    return " ".join(f"{lon:.8f},{lat:.8f},{alt + offset:.2f}" for lat, lon, alt in points)


def _polygon(parent: ET.Element, name: str, style: str, latlon) -> None:
    ring = list(latlon)
    if ring[0] != ring[-1]:
        ring.append(ring[0])
    mark = _sub(parent, "Placemark")
    _sub(mark, "name", name)
    _sub(mark, "styleUrl", f"#{style}")
    poly = _sub(mark, "Polygon")
    _sub(poly, "tessellate", "1")
    _sub(poly, "altitudeMode", "clampToGround")
    linear = _sub(_sub(poly, "outerBoundaryIs"), "LinearRing")
    _sub(linear, "coordinates", _coordinates([(a, b, 0.0) for a, b in ring], 0.0))


def _folder(parent: ET.Element, name: str) -> ET.Element:
    folder = _sub(parent, "Folder")
    _sub(folder, "name", name)
    return folder


def _sub(parent: ET.Element, tag: str, text: str | None = None, **attrib: str) -> ET.Element:
    element = ET.SubElement(parent, f"{{{KML_NS}}}{tag}", attrib)
    if text is not None:
        element.text = text
    return element


__all__ = ["mission_kml", "write_kml"]
