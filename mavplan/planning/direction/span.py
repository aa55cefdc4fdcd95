"""The paper's direction rule (§3.3): sweeps along the larger span of the AOI."""

from __future__ import annotations

import math

from shapely.geometry.base import BaseGeometry


def span_direction(geom: BaseGeometry) -> float:
    """Sweeps parallel to the larger of the horizontal span H_s and the vertical span V_s of the
    AOI (of its convex hull, for irregular AOIs).

    Parameters
    ----------
    geom : the AOI.

    Returns
    -------
    0 (east) or π/2 (north); east on a tie.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> span_direction(box(0, 0, 100, 50)), span_direction(box(0, 0, 50, 100))
    (0.0, 1.5707963267948966)
    """
    minx, miny, maxx, maxy = geom.convex_hull.bounds
    return 0.0 if (maxx - minx) >= (maxy - miny) else math.pi / 2
