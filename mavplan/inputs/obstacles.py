"""Buildings and no-fly zones from GeoJSON, as :class:`~mavplan.model.Obstacle` values.

A building without a usable height cannot be cleared safely, so a missing height is an error
that names the feature, unless the user explicitly opts into a default for all of them.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

from mavplan.errors import InputError
from mavplan.inputs.geojson import GeoFeature, features_of, polygons_of
from mavplan.inputs.validate import load_json
from mavplan.model import Obstacle

_MAX_LISTED_PROPERTIES = 8


def _as_number(value: Any) -> float | None:
    """A JSON number or numeric string as float; None when it is neither."""
    if isinstance(value, bool):
        return None
    if isinstance(value, (int, float)):
        return float(value)
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return None
    return None


def _fix(height_key: str) -> str:
    return (
        f"give it a {height_key!r} property in metres, choose another key with --height-key, "
        "or pass --default-height M"
    )


def _missing_height(feature: GeoFeature, height_key: str) -> InputError:
    props = feature.properties
    if height_key not in props:
        keys = list(props)[:_MAX_LISTED_PROPERTIES]
        more = ", ..." if len(props) > len(keys) else ""
        listed = f" (its properties: {', '.join(keys)}{more})" if keys else ""
        problem = f"has no {height_key!r} property{listed}"
    elif props[height_key] is None:
        problem = f"has {height_key!r}: null"
    else:
        problem = f"has {height_key!r}: {props[height_key]!r}, not a number"
    return InputError(f"{feature.where}: {problem}; {_fix(height_key)}")


def _check_height(height: float, subject: str) -> float:
    """Reject heights no building has; ``subject`` names where it came from."""
    if math.isnan(height):
        raise InputError(f"{subject} is NaN; give a height in metres above ground")
    if height < 0:
        raise InputError(
            f"{subject} is {height:g} m, negative; heights are metres above ground (>= 0)"
        )
    if math.isinf(height):
        raise InputError(
            f"{subject} is infinite; give buildings a finite height and put no-fly zones "
            "in a separate no-fly-zone file"
        )
    return height


def _height(feature: GeoFeature, height_key: str, default_height: float | None) -> float:
    height = _as_number(feature.properties.get(height_key))
    if height is None:
        if default_height is None:
            raise _missing_height(feature, height_key)
        return float(default_height)
    return _check_height(height, f"{feature.where}: {height_key!r}")


def read_obstacles(
    path: str | os.PathLike[str],
    height_key: str = "height",
    default_height: float | None = None,
) -> list[Obstacle]:
    """Read building footprints with heights (m above ground) from GeoJSON polygons.

    A MultiPolygon feature gives one :class:`Obstacle` per part, all with the feature's name
    (its ``id``, or ``id``/``name`` property, else ``feature <i>``) and height. Features whose
    height is missing, null or not a number fall back to ``default_height`` if it is given and
    are an :class:`~mavplan.errors.InputError` otherwise, so that no building is silently
    flown through.
    """
    path = Path(path)
    if default_height is not None:
        _check_height(float(default_height), "--default-height")
    obstacles = []
    for feature in features_of(load_json(path), path):
        footprints = polygons_of(feature)
        height = _height(feature, height_key, default_height)
        obstacles.extend(Obstacle(p, height, feature.name) for p in footprints)
    return obstacles


def read_no_fly_zones(path: str | os.PathLike[str]) -> list[Obstacle]:
    """Read no-fly zones from GeoJSON polygons: obstacles of infinite height, never overflown."""
    path = Path(path)
    return [
        Obstacle(polygon, math.inf, feature.name)
        for feature in features_of(load_json(path), path)
        for polygon in polygons_of(feature)
    ]
