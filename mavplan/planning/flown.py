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

**Fixed-wing turns** (:func:`flown_track`). A fixed wing does not fly through a corner: its
autopilot counts the waypoint reached at the turn-anticipation distance before it and turns onto
the next leg from there. ArduPlane's ``AP_L1_Control::turn_distance`` is min(WP_RADIUS, L1
distance) · min(θ, 90°) / 90° for a turn of θ (L1 distance = NAVL1_PERIOD · NAVL1_DAMPING ·
groundspeed / π); PX4's fixed-wing guidance switches similarly early. The model: at that
distance before the corner (or where the previous turn left it, when the leg is shorter) the
aircraft turns at its turn radius through θ, then closes onto the next leg on a straight line to
the point a 90° turn-anticipation distance ahead on it. A turn that starts earlier than the
tangent fillet cuts inside the corner; a sharp one that starts later swings wide of it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..model import Point3, Vehicle

# Fixed-wing turn arcs are flown as chords of at most this angle (degrees): a 50 m turn radius
# is then within 0.1 m of the arc.
ARC_STEP_DEG = 3.0
# Turns of less than this many degrees are flown as straight on.
_STRAIGHT_DEG = 0.5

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


def turn_anticipation(vehicle: Vehicle, turn_deg: float) -> float:
    """How far before a corner of ``turn_deg`` degrees ``vehicle`` (fixed wing) counts it
    reached and turns: its acceptance radius (the 90° distance, :func:`.autopilot_defaults`)
    scaled by min(θ, 90°) / 90°, as ArduPlane's ``AP_L1_Control::turn_distance``."""
    return vehicle.limits.acceptance_radius * min(abs(turn_deg), 90.0) / 90.0


def flown_track(
    points: Sequence[Point3] | np.ndarray,
    vehicle: Vehicle,
    exact: Sequence[bool] | np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The polyline a fixed wing flies through ``points`` (ENU), horizontally: turns on arcs of
    its turn radius started at the turn-anticipation distance (:func:`turn_anticipation`), and
    the altitude it flies along that track (:func:`flown_profile` of the planned altitudes).
    ``exact`` (per point): the waypoints the aircraft flies to before it turns (its own
    acceptance radius, :attr:`~mavplan.model.Vehicle.flies_to_sweep_ends`): the turn there
    starts at the waypoint, and a sharp one swings wide past it.

    Returns (the (m, 3) track, for each of its m − 1 segments the index of the waypoint it is
    flown towards or turns at, in ``points`` with consecutive duplicates kept).

    Examples
    --------
    >>> plane = Vehicle("fixedwing", 20.0, 50.0, acceptance_radius=50.0)
    >>> track, at = flown_track([(0, 0, 80), (200, 0, 80), (200, 200, 80)], plane)
    >>> round(float(np.min(np.hypot(track[:, 0] - 200, track[:, 1]))), 1)  # cuts the corner
    20.7
    """
    pts = np.asarray(points, float).reshape(-1, 3)
    if len(pts) < 3 or vehicle.turn_radius <= 0:
        return flown_profile(pts, *slopes(vehicle), in_place=False), np.arange(max(len(pts) - 1, 0))
    at = np.zeros(len(pts), bool) if exact is None else np.asarray(exact, bool)
    xy, z_at, owner = _turns(pts, vehicle, at)
    planned = np.column_stack([xy, z_at])
    return _profile_keeping(planned, owner, vehicle)


def _turns(
    pts: np.ndarray, vehicle: Vehicle, exact: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Horizontal track points, the planned altitude at each, and the waypoint each segment
    after a point is flown towards (see :func:`flown_track`)."""
    radius = vehicle.turn_radius
    ahead = vehicle.limits.acceptance_radius
    keep = [0] + [i for i in range(1, len(pts)) if np.hypot(*(pts[i, :2] - pts[i - 1, :2])) > 1e-6]
    w = pts[keep]
    out: list[np.ndarray] = [w[0, :2]]
    z_out: list[float] = [float(w[0, 2])]
    owner: list[int] = []
    pos = w[0, :2].copy()
    for i in range(1, len(w) - 1):
        u_in = _unit(w[i, :2] - w[i - 1, :2])
        u_out = _unit(w[i + 1, :2] - w[i, :2])
        cross = u_in[0] * u_out[1] - u_in[1] * u_out[0]
        theta = math.atan2(cross, float(np.dot(u_in, u_out)))
        if abs(math.degrees(theta)) < _STRAIGHT_DEG:
            continue
        d = 0.0 if exact[keep[i]] else turn_anticipation(vehicle, math.degrees(theta))
        run = max(0.0, float(np.dot(w[i, :2] - pos, u_in)) - d)
        start = pos + run * u_in
        if run > 0:
            out.append(start)
            z_out.append(_z_on(w[i - 1], w[i], start))
            owner.append(keep[i])
        arc = _arc(start, u_in, theta, radius)
        out.extend(arc)
        z_out.extend([float(w[i, 2])] * len(arc))
        owner.extend([keep[i]] * len(arc))
        end = arc[-1]
        along = float(np.dot(end - w[i, :2], u_out))
        foot = w[i, :2] + along * u_out
        leg = float(np.hypot(*(w[i + 1, :2] - w[i, :2])))
        if np.hypot(*(end - foot)) > 1e-3 and along < leg:
            aim = w[i, :2] + min(along + ahead, leg) * u_out
            out.append(aim)
            z_out.append(_z_on(w[i], w[i + 1], aim))
            owner.append(keep[i + 1])
            pos = aim
        else:
            pos = end
    out.append(w[-1, :2])
    z_out.append(float(w[-1, 2]))
    owner.append(keep[-1])
    return np.asarray(out), np.asarray(z_out), np.asarray(owner)


def _profile_keeping(planned: np.ndarray, owner: np.ndarray, vehicle: Vehicle):
    """:func:`flown_profile` of the track, with the owner of each segment carried onto the
    profile's extra breakpoints."""
    climb, sink = slopes(vehicle)
    track = [planned[0]]
    owners: list[int] = []
    for k in range(len(planned) - 1):
        seg = planned[k : k + 2].copy()
        seg[0, 2] = track[-1][2]
        piece = _follow_from(seg, float(planned[k, 2]), climb, sink)
        track.extend(piece)
        owners.extend([int(owner[k])] * len(piece))
    return np.asarray(track), np.asarray(owners, int)


def _follow_from(seg: np.ndarray, z_planned: float, climb: float, sink: float) -> list[np.ndarray]:
    """Breakpoints after seg[0] of an altitude starting at seg[0, 2] and following the planned
    line from ``z_planned`` to seg[1, 2]."""
    p, q = seg
    length = float(np.hypot(q[0] - p[0], q[1] - p[1]))
    if length <= SAME_PLACE_M:
        return [np.array([q[0], q[1], p[2]])]
    out = []
    for s, z_s in _follow(float(p[2]), z_planned, float(q[2]), length, climb, sink):
        f = s / length
        out.append(np.array([p[0] + f * (q[0] - p[0]), p[1] + f * (q[1] - p[1]), z_s]))
    return out


def _arc(start: np.ndarray, heading: np.ndarray, theta: float, radius: float) -> list[np.ndarray]:
    """Points after ``start`` of a turn of ``theta`` radians (positive: left) at ``radius``,
    entered along ``heading`` (unit)."""
    side = 1.0 if theta > 0 else -1.0
    normal = side * np.array([-heading[1], heading[0]])
    centre = start + radius * normal
    steps = max(1, math.ceil(abs(math.degrees(theta)) / ARC_STEP_DEG))
    out = []
    for k in range(1, steps + 1):
        a = theta * k / steps
        c, s = math.cos(a), math.sin(a)
        r = start - centre
        out.append(centre + np.array([c * r[0] - s * r[1], s * r[0] + c * r[1]]))
    return out


def _z_on(p: np.ndarray, q: np.ndarray, x: np.ndarray) -> float:
    """The planned altitude at x's projection onto the leg p → q."""
    d = q[:2] - p[:2]
    t = float(np.clip(np.dot(x - p[:2], d) / max(float(np.dot(d, d)), 1e-12), 0.0, 1.0))
    return float(p[2] + t * (q[2] - p[2]))


def _unit(v: np.ndarray) -> np.ndarray:
    return v / max(float(np.hypot(v[0], v[1])), 1e-12)
