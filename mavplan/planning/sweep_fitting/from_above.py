"""Sweeps over courtyards too narrow to fly in at survey altitude, flown above the roofs
(:class:`~mavplan.planning.free_space.RoofPocket`): a serpentine along the courtyard's longer
side at its altitude, where the footprint is ``altitude / survey altitude`` times larger.
Footprint and spacing scale with the height; the lines keep half a (scaled) footprint inside
the courtyard's rotated bounding box, so the camera stays above the courtyard."""

from __future__ import annotations

import math

import numpy as np
import shapely

from ..free_space import RoofPocket

XY = tuple[float, float]


def sweeps_from_above(
    pocket: RoofPocket,
    survey_altitude: float,
    spacing: float,
    footprint: tuple[float, float],
    min_length: float,
) -> list[tuple[XY, XY]]:
    """The sweeps imaging ``pocket``'s ground from its altitude, in serpentine order.

    Parameters
    ----------
    pocket : the courtyard and the altitude it is imaged from (m above home).
    survey_altitude : the survey altitude (m) ``spacing`` and ``footprint`` belong to.
    spacing : metres between adjacent sweeps at survey altitude.
    footprint : (across, along) in metres at survey altitude.
    min_length : the shortest sweep (the waypoint spacing): a shorter one is lengthened about
        its middle.

    Returns
    -------
    (start, end) pairs in ENU metres, flown at ``pocket.altitude``.

    Examples
    --------
    A 24 × 20 m courtyard imaged from 45 m, where a 20 × 30 m footprint at 30 m is 30 × 45 m:
    one sweep along its longer side, lengthened to 3 m.

    >>> from shapely.geometry import box
    >>> s = sweeps_from_above(RoofPocket(box(0, 0, 24, 20), 45.0), 30.0, 16.0, (20.0, 30.0), 3.0)
    >>> [tuple(round(v, 6) + 0.0 for v in p) for p in s[0]]
    [(10.5, 10.0), (13.5, 10.0)]
    """
    k = pocket.altitude / survey_altitude
    across, along, step = footprint[0] * k, footprint[1] * k, spacing * k
    centre, u, n, (half_u, half_n) = _axes(pocket.ground)
    rows = 1 if 2 * half_n <= across else math.ceil((2 * half_n - across) / step) + 1
    offsets = [0.0] if rows == 1 else np.linspace(-half_n + across / 2, half_n - across / 2, rows)
    reach = max(half_u - along / 2, min_length / 2)
    out = []
    for i, off in enumerate(offsets):
        mid = centre + n * off
        a, b = mid - u * reach, mid + u * reach
        if i % 2:
            a, b = b, a
        out.append(((float(a[0]), float(a[1])), (float(b[0]), float(b[1]))))
    return out


def _axes(ground) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple[float, float]]:
    """The centre, the unit vectors along and across the longer side of ``ground``'s minimum
    rotated rectangle, and its half length and half width."""
    rect = np.asarray(shapely.minimum_rotated_rectangle(ground).exterior.coords)[:4]
    e1, e2 = rect[1] - rect[0], rect[2] - rect[1]
    if np.hypot(*e1) < np.hypot(*e2):
        e1, e2 = e2, e1
    l1, l2 = float(np.hypot(*e1)), float(np.hypot(*e2))
    u = e1 / l1 if l1 > 0 else np.array([1.0, 0.0])
    if u[0] < -1e-9 or (abs(u[0]) <= 1e-9 and u[1] < 0):
        u = -u  # one orientation for the same rectangle, whichever corner shapely starts at
    n = np.array([-u[1], u[0]])
    return rect.mean(axis=0), u, n, (l1 / 2, l2 / 2)
