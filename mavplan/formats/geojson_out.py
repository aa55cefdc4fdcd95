"""GeoJSON export of a plan for any GIS: the flight path, the sweeps, the photo positions.

RFC 7946: coordinates are [lon, lat, alt] with alt in metres above home, or AMSL for a plan
that follows terrain (the ``altitude_ref`` property says which, since GeoJSON has no vertical
datum of its own).
"""

from __future__ import annotations

import json

import numpy as np

from ..geodesy import LocalFrame
from ..metrics import photo_positions, photo_triggers
from ..model import Plan
from .atomic import write_text_atomic


def _coords(frame: LocalFrame, points) -> list[list[float]]:
    pts = np.asarray(points, float).reshape(-1, 3)
    lon, lat = frame.surface_to_geodetic(pts[:, 0], pts[:, 1])
    return [
        [round(float(a), 8), round(float(b), 8), round(float(z), 2)]
        for a, b, z in zip(lon, lat, pts[:, 2])
    ]


_ALTITUDE_REF = {"home": "relative to home", "amsl": "AMSL"}


def plan_geojson(plan: Plan, frame: LocalFrame) -> dict:
    features = []
    path = [plan.start] + [p for leg in plan.legs for p in leg.points]
    ref = _ALTITUDE_REF[plan.altitude_frame]
    features.append(
        _feature(
            "LineString",
            _coords(frame, path),
            {"layer": "path", "planner": plan.planner, "altitude_ref": ref},
        )
    )
    for i, leg in enumerate(plan.legs):
        props = {"layer": leg.kind, "leg": i, "length_m": round(leg.length, 2)}
        features.append(_feature("LineString", _coords(frame, leg.points), props))
    photos = photo_positions(plan.sweeps, photo_triggers(plan))
    for i, c in enumerate(_coords(frame, photos) if len(photos) else []):
        features.append(_feature("Point", c, {"layer": "photo", "photo": i}))
    for i, fp in enumerate(plan.keep_out):
        ring = np.asarray(fp.exterior.coords)
        lon, lat = frame.surface_to_geodetic(ring[:, 0], ring[:, 1])
        coords = [[round(float(a), 8), round(float(b), 8)] for a, b in zip(lon, lat)]
        features.append(_feature("Polygon", [coords], {"layer": "keep_out", "index": i}))
    return {"type": "FeatureCollection", "features": features}


def _feature(kind: str, coords, props: dict) -> dict:
    return {
        "type": "Feature",
        "properties": props,
        "geometry": {"type": kind, "coordinates": coords},
    }


def dumps_geojson(plan: Plan, frame: LocalFrame) -> str:
    data = plan_geojson(plan, frame)
    return json.dumps(data, sort_keys=True, allow_nan=False) + "\n"


def write_geojson(path, plan: Plan, frame: LocalFrame) -> None:
    write_text_atomic(path, dumps_geojson(plan, frame))


__all__ = ["dumps_geojson", "plan_geojson", "write_geojson"]
