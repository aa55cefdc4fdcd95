"""The minimum-width direction: the sweep direction that minimises the number of sweeps.

The number of sweeps is width / spacing, so the direction that minimises the width
perpendicular to the sweeps minimises sweeps and turns. The minimum width of a polygon is
attained with one side of its convex hull on a caliper (rotating calipers), so only hull edge
directions need to be tried. Used as a candidate by :mod:`.tendency` and as the direction of the
baselines and of a re-fly.
"""

from __future__ import annotations

import numpy as np
from shapely.geometry.base import BaseGeometry


def widths_for_directions(geom: BaseGeometry, angles: np.ndarray) -> np.ndarray:
    """Width of ``geom`` perpendicular to each sweep direction.

    Parameters
    ----------
    geom : any geometry with an area (its convex hull is measured).
    angles : sweep directions in radians from +x (east).

    Returns
    -------
    One width (m) per direction.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> widths_for_directions(box(0, 0, 100, 50), np.array([0.0, np.pi / 2])).round(6).tolist()
    [50.0, 100.0]
    """
    pts = np.asarray(geom.convex_hull.exterior.coords)
    normals = np.column_stack([-np.sin(angles), np.cos(angles)])  # (k, 2)
    proj = pts @ normals.T  # (n, k)
    return proj.max(axis=0) - proj.min(axis=0)


def minimum_width_direction(geom: BaseGeometry) -> float:
    """Sweep direction (radians from +x/east, in [0, π)) that minimises the swept width.

    Ties (e.g. a square) go to the hull edge direction that also gives the longest extent along
    the sweeps, then to the smallest angle, so the choice is deterministic.

    Parameters
    ----------
    geom : a geometry with an area.

    Returns
    -------
    The direction in radians.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> round(minimum_width_direction(box(0, 0, 50, 100)), 6)
    1.570796
    """
    hull = geom.convex_hull
    if hull.geom_type != "Polygon":
        raise ValueError("a coverage direction needs an area, not a point or a line")
    pts = np.asarray(hull.exterior.coords)
    edges = np.diff(pts, axis=0)
    angles = np.mod(np.arctan2(edges[:, 1], edges[:, 0]), np.pi)
    angles = np.unique(np.round(angles, 12))
    widths = widths_for_directions(hull, angles)
    lengths = widths_for_directions(hull, angles + np.pi / 2)
    order = np.lexsort((angles, -lengths, np.round(widths, 6)))
    return float(angles[order[0]])
