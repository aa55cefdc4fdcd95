"""The path as the vehicle flies it, for the clearance check: altitude at the vehicle's climb and
sink rates, and (fixed wing) turns on arcs.

**Altitude.** Every autopilot here steers the altitude along the straight line between two
waypoints' altitudes (ArduCopter's S-curve and PX4's multicopter trajectory fly the 3D line;
ArduPlane's glide slope and PX4's fixed-wing altitude hold interpolate it), but no faster than
the vehicle climbs or sinks. Flying at cruise speed v, a vehicle that climbs at ``climb_rate``
gains at most climb_rate / v metres per metre flown: on a steeper leg it falls behind the line
and goes on climbing into the next leg (:func:`flown_profile`). That is what a fixed wing does
(TECS_CLMB_MAX, FW_T_CLMB_MAX); a multicopter slows down on a steep leg instead, and the model
is conservative for it. A multicopter climbs or descends in place where two waypoints share
one position; a fixed wing cannot, and its target just moves on to the next waypoint.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..model import Point3, Vehicle

# Positions closer than this horizontally are one position (a climb or descent in place).
SAME_PLACE_M = 1e-6
# Altitude differences below this are "on the line" (floating-point noise).
_ON_LINE_M = 1e-9


def slopes(vehicle: Vehicle) -> tuple[float, float]:
    """(climb, sink) slopes of ``vehicle`` at cruise speed: metres up or down per metre flown."""
    limits = vehicle.limits
    return limits.climb_rate / vehicle.cruise_speed, limits.sink_rate / vehicle.cruise_speed


def flown_profile(
    points: Sequence[Point3] | np.ndarray,
    climb: float,
    sink: float,
    in_place: bool = True,
) -> np.ndarray:
    """The polyline through ``points`` (ENU, z = planned altitude) with the altitude the vehicle
    flies: it follows the line between the waypoints' altitudes, but gains at most ``climb`` and
    loses at most ``sink`` metres per horizontal metre, carrying a shortfall into the next leg.
    Returns (m, 3) points with breakpoints where the flown altitude's slope changes, so that the
    clearance rule (exact for straight 3D segments, :mod:`.clearance`) checks it exactly.

    A leg with no horizontal length is a climb or descent in place when ``in_place`` (a
    multicopter), else nothing (a fixed wing cannot hover: its altitude target moves on).

    Examples
    --------
    >>> flown_profile([(0, 0, 60), (10, 0, 80), (30, 0, 80)], climb=0.5, sink=0.3).tolist()
    [[0.0, 0.0, 60.0], [10.0, 0.0, 65.0], [30.0, 0.0, 75.0]]
    >>> flown_profile([(0, 0, 60), (0, 0, 80), (30, 0, 80)], 0.5, 0.3).tolist()
    [[0.0, 0.0, 60.0], [0.0, 0.0, 80.0], [30.0, 0.0, 80.0]]
    """
    pts = np.asarray(points, float).reshape(-1, 3)
    if len(pts) == 0:
        return pts
    out = [pts[0].copy()]
    z = float(pts[0, 2])
    for p, q in zip(pts[:-1], pts[1:]):
        length = float(np.hypot(q[0] - p[0], q[1] - p[1]))
        if length <= SAME_PLACE_M:
            if in_place:
                z = float(q[2])
                out.append(np.array([q[0], q[1], z]))
            continue
        for s, z_s in _follow(z, float(p[2]), float(q[2]), length, climb, sink):
            f = s / length
            out.append(np.array([p[0] + f * (q[0] - p[0]), p[1] + f * (q[1] - p[1]), z_s]))
        z = float(out[-1][2])
    return np.asarray(out)


def _follow(
    z: float, za: float, zb: float, length: float, climb: float, sink: float
) -> list[tuple[float, float]]:
    """Breakpoints (s, z) after s = 0 of an altitude that starts at z and follows the line from
    za to zb over ``length`` metres, changing by at most ``climb`` up / ``sink`` down per metre
    (last breakpoint at s = length)."""
    g = (zb - za) / length
    out: list[tuple[float, float]] = []
    s = 0.0
    for _ in range(4):  # at most: catch up, then follow (or fall behind) to the end
        gap = za + g * s - z  # line minus vehicle
        if abs(gap) <= _ON_LINE_M:
            rate = min(max(g, -sink), climb)
        else:
            rate = climb if gap > 0 else -sink
        end = length
        if abs(gap) > _ON_LINE_M and rate != g:
            meet = s + gap / (rate - g)  # where z + rate·t meets the line
            if s < meet < length:
                end = meet
        z = z + rate * (end - s)
        if abs(gap) > _ON_LINE_M and end < length:
            z = za + g * end  # on the line again (no drift from the rounding)
        s = end
        out.append((s, z))
        if s >= length:
            break
    return out
