"""Waypoint spacing: no waypoint closer to the one before it than the autopilot's acceptance radius.

An autopilot counts a waypoint reached within its acceptance radius and then steers for the next
one; a waypoint closer than that to the previous one is no manoeuvre it can fly. PX4's
multicopter trajectory aims at a point up to max(NAV_ACC_RAD, 5 m) ahead on the line through the
previous and the current waypoint, extended past the current one: a waypoint 4 m after a sweep
end, entered in a turn, was overshot without being reached and the vehicle flew on along that line
(issue 15). So consecutive waypoints of a multirotor path are kept at least the acceptance radius
apart horizontally (:attr:`~mavplan.model.FlightLimits.acceptance_radius`); a climb or descent in
place (no horizontal distance) is a manoeuvre every multicopter autopilot flies and stays.

Sweep ends stay where the photos need them: a sweep shorter than the radius is lengthened about
its middle (:func:`lengthened_sweep`: it images a little more), and the points of the connections
between sweeps are dropped or moved (:func:`spaced_route`) while their stretches stay in the
flight space (at survey altitude: clear by the rule, see :mod:`.clearance`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from ..model import Point3, Vehicle

XY = tuple[float, float]
# Kept beyond the spacing: positions are written and sent as 1e-7° integers (up to ~1.6 cm off
# horizontally), so two waypoints exactly the radius apart can arrive closer.
ROUNDING_ALLOWANCE_M = 0.05
# Points closer than this horizontally are one position (a climb or descent in place).
SAME_PLACE_M = 1e-6
# Rounds of repairs a route gets (each repair fixes one pair; the rounds bound pathological
# routes, whose remaining pairs are left for the caller to report).
_REPAIR_ROUNDS = 64
# A corner pushed outwards to clear a zone goes out in steps of this factor, this many times.
_PUSH = 1.25
_PUSH_STEPS = 10


def spacing_radius(vehicle: Vehicle) -> float:
    """The distance the planner keeps consecutive waypoints of ``vehicle`` apart: its
    :attr:`~mavplan.model.Vehicle.waypoint_spacing` and the rounding allowance."""
    return vehicle.waypoint_spacing + ROUNDING_ALLOWANCE_M


def spaced(p: Sequence[float], q: Sequence[float], radius: float) -> bool:
    """Whether q may follow p: at least ``radius`` apart horizontally, or at one position."""
    d = math.hypot(q[0] - p[0], q[1] - p[1])
    return d <= SAME_PLACE_M or d >= radius - 1e-9


def lengthened_sweep(
    a: XY, b: XY, radius: float, free: Callable[[XY, XY], bool], shrink: bool = True
) -> tuple[XY, XY]:
    """Sweep a → b at least ``radius`` long: lengthened about its middle, or from one end when
    the other is against an obstacle, while ``free(a, b)``; when neither fits, shrunk to its
    middle (one position: both its end photos are taken there), or to a when the middle is not
    free (``free(m, m)``), or left as it is (``shrink=False``).

    A longer sweep images all the ground the short one does (its end photos are farther out); a
    shrunk one (a spot sweep of a metre, wedged in a corner of the flight space) images half its
    length less at each end.

    Examples
    --------
    >>> lengthened_sweep((0.0, 0.0), (1.0, 0.0), 5.0, lambda p, q: True)
    ((-2.0, 0.0), (3.0, 0.0))
    """
    length = math.dist(a, b)
    if length >= radius or length <= SAME_PLACE_M:
        return a, b
    ux, uy = (b[0] - a[0]) / length, (b[1] - a[1]) / length
    grow = radius - length
    for back in (grow / 2, 0.0, grow):
        start = (a[0] - ux * back, a[1] - uy * back)
        end = (b[0] + ux * (grow - back), b[1] + uy * (grow - back))
        if free(start, end):
            return start, end
    if not shrink:
        return a, b
    middle = ((a[0] + b[0]) / 2, (a[1] + b[1]) / 2)
    return (middle, middle) if free(middle, middle) else (a, a)


def spaced_route(
    route: Sequence[Point3],
    radius: float,
    free: Callable[[Point3, Point3], bool],
    before: Point3 | None = None,
    after: Point3 | None = None,
) -> tuple[Point3, ...]:
    """``route`` with its inner points dropped or moved so that consecutive points are
    :func:`spaced`, each new stretch passing ``free``; its two ends stay.

    A point too close to the one before it is dropped when the stretch past it is free, else
    pushed on along the line it is reached on to ``radius`` from its predecessor, else slid along
    its next stretch (cutting the corner) to that distance; against the fixed last point the same
    is done to the point before it. Two fixed ends too close with nothing between them get one
    point between them: on the line the next sweep is flown along (``after``: the point after the
    route's end), ``radius`` before its start, or on from the previous sweep (``before``). Pairs
    no repair fits stay as they are (:func:`close_pairs` finds them).

    Examples
    --------
    >>> spaced_route([(0.0, 0.0, 5.0), (0.0, 3.0, 5.0), (20.0, 3.0, 5.0)], 5.0, lambda p, q: True)
    ((0.0, 0.0, 5.0), (20.0, 3.0, 5.0))
    """
    pts = [tuple(map(float, p)) for p in route]
    bad = len(close_pairs(pts, radius))
    for _ in range(_REPAIR_ROUNDS):
        if bad == 0:
            break
        k = close_pairs(pts, radius)[0]
        # The first repair that leaves fewer close pairs, or as many and fewer points (a drop
        # that hands the pair on to the point before): so the rounds end.
        for option in (*_repairs(pts, k, radius, free, before, after),
                       _one_corner(pts, radius, free, before, after)):  # fmt: skip
            if option is None:
                continue
            left = len(close_pairs(option, radius))
            if (left, len(option)) < (bad, len(pts)):
                pts, bad = option, left
                break
        else:
            break  # no repair: leave the rest as it is
    return tuple(pts)


def close_pairs(points: Sequence[Point3], radius: float) -> list[int]:
    """Indices i where points[i + 1] is not :func:`spaced` from points[i]."""
    return [i for i in range(len(points) - 1) if not spaced(points[i], points[i + 1], radius)]


def _repairs(pts, k, radius, free, before, after):
    """Routes with the pair (k, k + 1) repaired (each new stretch free), best first."""
    n = len(pts)
    if k + 1 < n - 1:  # the later point is an inner one: move or drop it
        for new in _moves(pts[k], pts[k + 1], pts[k + 2], radius):
            if all(free(p, q) for p, q in zip([pts[k], *new], [*new, pts[k + 2]])):
                yield pts[: k + 1] + new + pts[k + 2 :]
    elif k > 0:  # the later point is the fixed end: move or drop the inner one before it
        # The same, walked backwards; pushing first keeps the line the end is entered along (a
        # spot sweep turned to carry straight on from it stays so).
        pushed = _pushed(pts[k + 1], pts[k], radius)
        moves = _moves(pts[k + 1], pts[k], pts[k - 1], radius)
        for new in sorted(moves, key=lambda m: not m or m[0] != pushed):
            new = new[::-1]
            if all(free(p, q) for p, q in zip([pts[k - 1], *new], [*new, pts[k + 1]])):
                yield pts[:k] + new + pts[k + 1 :]


def _one_corner(pts, radius, free, before, after):
    """The route's two ends joined through one point instead of its inner points (the shortest
    that fits): one of :func:`_between`'s, or an inner point pushed away from the middle of the
    two ends, in steps, until it is far enough from both and both stretches are free. For the
    ends of sweeps less than two radii apart on either side of a D_safe zone's corner."""
    a, b = pts[0], pts[-1]
    candidates = list(_between(a, b, radius, before, after))
    mx, my = (a[0] + b[0]) / 2, (a[1] + b[1]) / 2
    for p in pts[1:-1]:
        dx, dy = p[0] - mx, p[1] - my
        d = math.hypot(dx, dy)
        if d <= SAME_PLACE_M:
            continue
        ux, uy = dx / d, dy / d
        # From the smallest t with |m − a| ≥ r and |m − b| ≥ r for m = mid + t·u, outwards.
        t = max(max(_exit(mx - e[0], my - e[1], ux, uy, radius) for e in (a, b)), d)
        candidates += [(mx + ux * t * _PUSH**i, my + uy * t * _PUSH**i, p[2])
                       for i in range(_PUSH_STEPS)]  # fmt: skip
    if spaced(a, b, radius) and len(pts) > 2 and free(a, b):
        return [a, b]
    spaced_ones = [m for m in candidates if spaced(a, m, radius) and spaced(m, b, radius)]
    # Shortest first: the first whose stretches are free is the best (free is the costly test).
    spaced_ones.sort(key=lambda m: math.dist(a[:2], m[:2]) + math.dist(m[:2], b[:2]))
    best = next((m for m in spaced_ones if free(a, m) and free(m, b)), None)
    return None if best is None else [a, best, b]


def _exit(fx: float, fy: float, ux: float, uy: float, radius: float) -> float:
    """The t ≥ 0 where (f + t·u) leaves the circle of ``radius`` round the origin (u a unit
    vector; 0 when f is outside already)."""
    b = fx * ux + fy * uy
    c = fx * fx + fy * fy - radius * radius
    if c >= 0:
        return 0.0
    return -b + math.sqrt(b * b - c)


def _moves(fixed: Point3, p: Point3, nxt: Point3, radius: float) -> list[list[Point3]]:
    """Replacements for p, which comes too soon after ``fixed`` on the way to ``nxt``: nothing
    (drop it), p pushed on along fixed → p to ``radius`` from fixed, p slid towards nxt to that
    distance; each a list of 0 or 1 points, those that leave p's successor too close last."""
    out: list[list[Point3]] = [[]]
    pushed = _pushed(fixed, p, radius)
    if pushed is not None:
        out.append([pushed])
    t = _reach_along(fixed, p, nxt, radius)
    if t is not None:
        out.append([(p[0] + t * (nxt[0] - p[0]), p[1] + t * (nxt[1] - p[1]),
                     p[2] + t * (nxt[2] - p[2]))])  # fmt: skip
    # Those far enough from nxt first; the others leave a pair for a later repair.
    return sorted(out, key=lambda m: bool(m) and not spaced(m[0], nxt, radius))


def _pushed(fixed: Point3, p: Point3, radius: float) -> Point3 | None:
    """p moved along the line from ``fixed`` through it to ``radius`` from fixed."""
    d = math.hypot(p[0] - fixed[0], p[1] - fixed[1])
    if d <= SAME_PLACE_M:
        return None
    s = radius / d
    return (fixed[0] + (p[0] - fixed[0]) * s, fixed[1] + (p[1] - fixed[1]) * s, p[2])


def _reach_along(o: Point3, p: Point3, q: Point3, radius: float) -> float | None:
    """The smallest t in [0, 1] where p + t(q − p) is ``radius`` from o (horizontally), if any."""
    fx, fy = p[0] - o[0], p[1] - o[1]
    dx, dy = q[0] - p[0], q[1] - p[1]
    a = dx * dx + dy * dy
    if a <= 0:
        return None
    b = 2 * (fx * dx + fy * dy)
    c = fx * fx + fy * fy - radius * radius
    disc = b * b - 4 * a * c
    if disc < 0:
        return None
    t = (-b + math.sqrt(disc)) / (2 * a)  # p starts inside the circle: the exit root
    return t if 0.0 <= t <= 1.0 else None


def _between(a: Point3, b: Point3, radius: float, before, after) -> list[Point3]:
    """Points to put between two fixed ends too close together: ``radius`` before b on the line
    b → after, ``radius`` on from a on the line before → a, and ``radius`` off the line ab on
    either side."""
    out = []
    for origin, toward, sign in ((b, after, -1.0), (a, before, -1.0)):
        if toward is None:
            continue
        dx, dy = toward[0] - origin[0], toward[1] - origin[1]
        d = math.hypot(dx, dy)
        if d > SAME_PLACE_M:
            out.append((origin[0] + sign * radius * dx / d, origin[1] + sign * radius * dy / d,
                        origin[2]))  # fmt: skip
    dx, dy = b[0] - a[0], b[1] - a[1]
    d = math.hypot(dx, dy)
    if d > SAME_PLACE_M:
        mx, my = (a[0] + b[0]) / 2, (a[1] + b[1]) / 2
        off = math.sqrt(max(radius * radius - d * d / 4, 0.0)) + 1e-6
        for side in (1.0, -1.0):
            out.append((mx - side * dy / d * off, my + side * dx / d * off, a[2]))
    return out
