"""Read the survey area from whichever file the surveyor has: GeoJSON, KML or a QGC plan.

The format is chosen by suffix, because that is what users see and what they will fix when the
guess is wrong; a ``.json`` file that is really a QGC plan is still recognised by its content.
"""

from __future__ import annotations

import os
from pathlib import Path

from mavplan.errors import InputError
from mavplan.inputs.geojson import area_from_geojson
from mavplan.inputs.kml import area_from_kml
from mavplan.inputs.qgc import area_from_plan, is_plan
from mavplan.inputs.validate import load_json, load_xml
from mavplan.model import Area

GEOJSON_SUFFIXES = (".geojson", ".json")
KML_SUFFIXES = (".kml",)
PLAN_SUFFIXES = (".plan",)
SUPPORTED = ".geojson/.json (GeoJSON), .kml (KML) or .plan (QGroundControl)"


def _read_json_area(path: Path) -> Area:
    doc = load_json(path)
    return area_from_plan(doc, path) if is_plan(doc) else area_from_geojson(doc, path)


def read_area(path: str | os.PathLike[str]) -> Area:
    """Read and validate an area of interest; holes in the polygon are kept as no-fly.

    Raises :class:`~mavplan.errors.InputError` (one line: file, problem, fix) for an unsupported
    suffix, an unreadable or malformed file, or a polygon the planner cannot use.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix in GEOJSON_SUFFIXES:
        return _read_json_area(path)
    if suffix in KML_SUFFIXES:
        return area_from_kml(load_xml(path), path)
    if suffix in PLAN_SUFFIXES:
        return area_from_plan(load_json(path), path)
    hint = " (a .kmz is a zip: unzip it and pass the doc.kml inside)" if suffix == ".kmz" else ""
    raise InputError(
        f"{path}: unsupported area file type {suffix or '(no suffix)'!r}; use {SUPPORTED}{hint}"
    )
