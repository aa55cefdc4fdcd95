"""GeoJSON (RFC 7946) documents as a flat list of features with validated polygons.

Areas, buildings and no-fly zones all arrive as GeoJSON, in whatever shape the tool that wrote
them chose: a bare geometry, one Feature or a FeatureCollection. Normalising that here keeps the
readers simple and lets every message point at the offending feature by index and id/name.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from shapely.geometry import Polygon

from mavplan.errors import InputError
from mavplan.inputs.validate import GEOJSON, check_area_limits, polygon_from_rings
from mavplan.model import Area

GEOMETRY_TYPES = frozenset(
    {
        "Point",
        "MultiPoint",
        "LineString",
        "MultiLineString",
        "Polygon",
        "MultiPolygon",
        "GeometryCollection",
    }
)
POLYGON_TYPES = frozenset({"Polygon", "MultiPolygon"})
_WGS84_CRS_MARKERS = ("CRS84", "EPSG::4326", "EPSG:4326")


@dataclass(frozen=True)
class GeoFeature:
    """One feature of a GeoJSON document, remembering where it came from for messages."""

    path: Path
    index: int | None
    geometry: Any
    properties: dict[str, Any] = field(default_factory=dict)
    fid: Any = None

    @property
    def where(self) -> str:
        """``<file>: feature <i> (id '<id>')``: enough for a user to find it in an editor."""
        if self.index is None:
            return str(self.path)
        tag = self._tag()
        return f"{self.path}: feature {self.index}" + (f" ({tag[0]} {tag[1]!r})" if tag else "")

    @property
    def name(self) -> str:
        """The feature's id or name, else ``feature <i>``."""
        tag = self._tag()
        return str(tag[1]) if tag else f"feature {self.index or 0}"

    def _tag(self) -> tuple[str, Any] | None:
        if self.fid is not None:
            return "id", self.fid
        for key in ("id", "name"):
            if self.properties.get(key) is not None:
                return key, self.properties[key]
        return None


def geometry_type(geometry: Any) -> str | None:
    """The geometry's ``type`` member, or None for a null or malformed geometry."""
    if isinstance(geometry, dict) and isinstance(geometry.get("type"), str):
        return geometry["type"]
    return None


def _check_crs(doc: dict[str, Any], path: Path) -> None:
    """Old (2008) GeoJSON may declare a projected CRS; RFC 7946 is always WGS84 lon/lat."""
    crs = doc.get("crs")
    if not isinstance(crs, dict) or crs.get("type") != "name":
        return
    name = str((crs.get("properties") or {}).get("name", ""))
    if name and not any(marker in name.upper() for marker in _WGS84_CRS_MARKERS):
        raise InputError(
            f"{path}: declares CRS {name!r}; mavplan needs WGS84 lon/lat (RFC 7946): "
            "reproject it, e.g. ogr2ogr -t_srs EPSG:4326 out.geojson in.geojson"
        )


def _feature(item: Any, index: int, path: Path) -> GeoFeature:
    if not isinstance(item, dict) or item.get("type") != "Feature":
        raise InputError(f"{path}: feature {index} is not a GeoJSON Feature object")
    properties = item.get("properties")
    if properties is None:
        properties = {}
    if not isinstance(properties, dict):
        raise InputError(f"{path}: feature {index} has 'properties' that are not an object")
    return GeoFeature(path, index, item.get("geometry"), properties, item.get("id"))


def features_of(doc: Any, path: Path) -> list[GeoFeature]:
    """Any GeoJSON document -> its features (a bare geometry becomes one unlabelled feature)."""
    if not isinstance(doc, dict):
        raise InputError(f"{path}: expected a GeoJSON object, found a JSON {type(doc).__name__}")
    _check_crs(doc, path)
    kind = doc.get("type")
    if kind == "FeatureCollection":
        items = doc.get("features")
        if not isinstance(items, list):
            raise InputError(f"{path}: the FeatureCollection has no 'features' list")
        return [_feature(item, i, path) for i, item in enumerate(items)]
    if kind == "Feature":
        return [_feature(doc, 0, path)]
    if kind in GEOMETRY_TYPES:
        return [GeoFeature(path, None, doc)]
    raise InputError(
        f"{path}: not GeoJSON ('type' is {kind!r}); expected a FeatureCollection, "
        "Feature or Polygon"
    )


def polygons_of(feature: GeoFeature) -> list[Polygon]:
    """The feature's Polygon, or each part of its MultiPolygon, validated."""
    where, geometry = feature.where, feature.geometry
    if geometry is None:
        raise InputError(f"{where}: has no geometry (null); give it a Polygon")
    kind = geometry_type(geometry)
    if kind is None:
        raise InputError(f"{where}: malformed geometry (no 'type'); expected a Polygon")
    coordinates = geometry.get("coordinates")
    if kind == "Polygon":
        return [polygon_from_rings(coordinates, where, GEOJSON)]
    if kind == "MultiPolygon":
        if not isinstance(coordinates, list) or not coordinates:
            raise InputError(f"{where}: the geometry is empty; give the polygon's coordinates")
        return [
            polygon_from_rings(part, f"{where}: polygon {j}", GEOJSON)
            for j, part in enumerate(coordinates)
        ]
    raise InputError(f"{where}: found a {kind}; expected a Polygon or MultiPolygon")


def _polygon_count(feature: GeoFeature) -> int:
    coordinates = feature.geometry.get("coordinates")
    if geometry_type(feature.geometry) == "MultiPolygon" and isinstance(coordinates, list):
        return len(coordinates)
    return 1


def _describe_types(features: list[GeoFeature]) -> str:
    counts = Counter(geometry_type(f.geometry) or "no geometry" for f in features)
    return ", ".join(f"{n} {kind}" for kind, n in counts.items())


def _single_polygon_feature(features: list[GeoFeature], path: Path) -> GeoFeature:
    """The one feature holding the area's polygon; anything else is ambiguous, so refuse it."""
    if len(features) == 1:
        candidates = features
    else:
        candidates = [f for f in features if geometry_type(f.geometry) in POLYGON_TYPES]
        if not candidates:
            found = f" (found {_describe_types(features)})" if features else ""
            raise InputError(
                f"{path}: contains no polygon{found}; the area must be one Polygon feature"
            )
    count = sum(_polygon_count(f) for f in candidates if f.geometry is not None)
    if count > 1:
        raise InputError(
            f"{path}: contains {count} polygons; the area must be exactly one polygon: "
            "pass a file with just one (or dissolve them into one)"
        )
    return candidates[0]


def area_from_geojson(doc: Any, path: Path) -> Area:
    """A GeoJSON document holding exactly one polygon -> the survey :class:`Area`."""
    feature = _single_polygon_feature(features_of(doc, path), path)
    polygon = polygons_of(feature)[0]
    check_area_limits(polygon, feature.where)
    name = feature.properties.get("name")
    return Area(polygon, str(name) if name is not None else path.stem)
