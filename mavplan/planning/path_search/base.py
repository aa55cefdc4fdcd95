"""The values the path stage passes around: points in the plane, lifted to survey altitude."""

from __future__ import annotations

from ...model import Point3

XY = tuple[float, float]


def _lift(points: list[XY], z: float) -> tuple[Point3, ...]:
    return tuple((float(x), float(y), float(z)) for x, y in points)
