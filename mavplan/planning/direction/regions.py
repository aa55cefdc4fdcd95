"""The regions that take a coverage direction each (§3.3, mavplan's per-region variant)."""

from __future__ import annotations

from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from ..problem import polygons_of

# Regions smaller than this are not given a coverage direction of their own.
MIN_REGION_M2 = 100.0


def direction_regions(
    target: BaseGeometry, per_region: bool = True, min_area: float = MIN_REGION_M2
) -> list[BaseGeometry]:
    """The connected pieces of the ground to image, largest first: obstacles can cut an AOI into
    parts whose shapes prefer different directions.

    Crumbs (a corner cut off by an obstacle) take no direction of their own: coverage completion
    images them.

    Parameters
    ----------
    target : the ground to image.
    per_region : False for the paper's one direction for the whole AOI.
    min_area : pieces smaller than this (m²) take no direction of their own.

    Returns
    -------
    The regions; ``[target]`` when not per region or when no piece is large enough.

    Examples
    --------
    >>> from shapely.geometry import MultiPolygon, box
    >>> [r.area for r in direction_regions(MultiPolygon([box(0, 0, 20, 20), box(30, 0, 60, 20)]))]
    [600.0, 400.0]
    """
    if not per_region:
        return [target]
    pieces: list[Polygon] = [p for p in polygons_of(target) if p.area >= min_area]
    return sorted(pieces, key=lambda p: -p.area) or [target]
