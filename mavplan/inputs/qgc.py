"""Areas from QGroundControl ``.plan`` files, so a survey drawn in QGC can be replanned here.

The area is the AOI a mavplan plan records, else the polygon of the plan's Survey item, else its
first inclusion geofence.
QGC writes positions as ``[lat, lon]``, the reverse of GeoJSON. The JSON is read here directly:
the writer in :mod:`mavplan.formats` is a separate concern and may change independently.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from mavplan.errors import InputError
from mavplan.inputs.validate import QGC_PLAN, check_area_limits, polygon_from_rings
from mavplan.model import Area

SURVEY_TYPE = "survey"
GEOFENCE_VERSION = 2


def is_plan(doc: Any) -> bool:
    """Whether a JSON document is a QGC plan (so a ``.json`` file can be one too)."""
    return isinstance(doc, dict) and doc.get("fileType") == "Plan"


def _dict(value: Any) -> dict[str, Any]:
    return value if isinstance(value, dict) else {}


def _list(value: Any) -> list[Any]:
    return value if isinstance(value, list) else []


def _survey_rings(doc: dict[str, Any], path: Path) -> tuple[list[Any], str] | None:
    items = _list(_dict(doc.get("mission")).get("items"))
    surveys = [
        (k, item)
        for k, item in enumerate(items)
        if isinstance(item, dict)
        and item.get("type") == "ComplexItem"
        and item.get("complexItemType") == SURVEY_TYPE
    ]
    if len(surveys) > 1:
        raise InputError(
            f"{path}: contains {len(surveys)} survey items; the area must be one polygon: "
            "keep one survey in the plan (or pass its area as GeoJSON)"
        )
    if not surveys:
        return None
    k, item = surveys[0]
    return [item.get("polygon")], f"{path}: mission item {k} (survey)"


def _geofence_rings(doc: dict[str, Any], path: Path) -> tuple[list[Any], str] | None:
    fence = _dict(doc.get("geoFence"))
    polygons = _list(fence.get("polygons"))
    if not polygons:
        return None
    if fence.get("version") != GEOFENCE_VERSION:
        raise InputError(
            f"{path}: geoFence version {fence.get('version')!r} is not supported "
            f"(expected {GEOFENCE_VERSION}); re-save the plan with a current QGroundControl"
        )
    for k, fence_polygon in enumerate(polygons):
        if isinstance(fence_polygon, dict) and fence_polygon.get("inclusion") is True:
            return [fence_polygon.get("polygon")], f"{path}: geoFence polygon {k}"
    return None


def _mavplan_rings(doc: dict[str, Any], path: Path) -> tuple[list[Any], str] | None:
    """The exact AOI a mavplan-written plan was planned from (its fence is the AOI + margin)."""
    aoi = _dict(doc.get("mavplan")).get("aoi")
    if not aoi:
        return None
    return [aoi], f"{path}: mavplan.aoi"


def area_from_plan(doc: Any, path: Path) -> Area:
    """A QGC plan -> the :class:`Area` of its survey polygon or first inclusion geofence."""
    if not is_plan(doc):
        raise InputError(
            f'{path}: not a QGroundControl plan (no "fileType": "Plan"); '
            "save the mission from QGroundControl's Plan view"
        )
    found = _mavplan_rings(doc, path) or _survey_rings(doc, path) or _geofence_rings(doc, path)
    if found is None:
        raise InputError(
            f"{path}: has no survey polygon and no inclusion geofence polygon; add a Survey "
            "item or an inclusion geofence in QGroundControl"
        )
    rings, where = found
    polygon = polygon_from_rings(rings, where, QGC_PLAN)
    check_area_limits(polygon, where)
    return Area(polygon, path.stem)
