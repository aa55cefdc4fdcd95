"""Turn-aware connections for a fixed wing (issue 15, item 2): Dubins curves between poses.

A sweep is left along its heading and the next one entered along its own; a fixed wing turns no
tighter than its turn radius, so the shortest way between the two poses is a Dubins curve: arc,
straight, arc (LSL, RSR, LSR, RSL) or three arcs (RLR, LRL) at the radius (Dubins 1957; the
closed forms of Shkel & Lumelsky 2001). :class:`DubinsConnections` joins the exit pose of a
sweep to the entry pose of the next by the shortest of them whose track *as flown*
(:func:`.flown.flown_track`) keeps the flown rule (D_safe + the tracking margin horizontally,
D_safe above roofs) and stays in the flight boundary; when none does, by Dubins curves through
the corners of the polyline connection (:func:`_through_corners`: a shortest path over the
corners' poses, headings sampled around each corner's bisector, the corner pushed out from the
zone it rounds); when that fails too, by the polyline itself, as before (the re-planning of
:mod:`..flyable` then pulls back or drops sweeps).

A curve is written as waypoints the autopilot flies as a curve: each arc as the vertices of its
circumscribed polygon, at most :data:`ARC_VERTEX_DEG` degrees of turn apart
(:func:`curve_waypoints`). A fixed wing counts a waypoint reached at its turn-anticipation
distance (for a turn of θ, θ / 90° of its acceptance radius) and turns from there; at 20-30° a
vertex the flown model keeps within 4-8 m of the curve, where one waypoint per 90° cuts 40 m
inside it. Waypoints closer than the waypoint spacing to the one before are left out. The arcs
are planned at :data:`RADIUS_FACTOR` turn radii: the autopilot flies them wider than its
nominal radius.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely

from ...model import Point3, without_repeats
from ..clearance import segments_clear
from ..flown import flown_track
from ..free_space import fixed_wing_run
from ..spacing import spacing_radius
from .base import XY, Connections, Connector
from .context import GraphContext
from .visibility import is_free

# (x, y, heading): heading in radians counter-clockwise from east (ENU x).
Pose = tuple[float, float, float]

# Turn of at most this many degrees between two waypoints of an arc (see the module docstring).
ARC_VERTEX_DEG = 24.0
# Dubins arcs at this many turn radii: ArduPlane SITL (its L1 guidance) flew polygon loops
# planned at 1.1 turn radii 20-40 m wider than planned.
RADIUS_FACTOR = 1.5
# Headings tried at a polyline corner (degrees from its bisector) and how far it is pushed out
# from the zone it rounds (metres), for the curve through corners.
CORNER_HEADINGS_DEG = (0.0, -20.0, 20.0)
CORNER_PUSH_M = (0.0, 12.0)
# A curve through corners may skip this many corners at once.
CORNER_SKIP = 2

_WORDS = ("LSL", "RSR", "LSR", "RSL", "RLR", "LRL")
_TWO_PI = 2.0 * math.pi


def _mod(a: float) -> float:
    return a % _TWO_PI


def dubins_words(start: Pose, end: Pose, radius: float) -> list[tuple[float, str, tuple]]:
    """Every Dubins curve from pose ``start`` to pose ``end`` with turns of ``radius``: (length
    in metres, word, its three segments' lengths in radii — arcs in radians), shortest first.

    Examples
    --------
    >>> [w for _, w, _ in dubins_words((0, 0, 0), (0, 100, math.pi), 50.0)][:1]
    ['LSL']
    >>> round(dubins_words((0, 0, 0), (0, 100, math.pi), 50.0)[0][0], 1)
    157.1
    """
    dx, dy = end[0] - start[0], end[1] - start[1]
    d = math.hypot(dx, dy) / radius
    phi = math.atan2(dy, dx)
    a, b = _mod(start[2] - phi), _mod(end[2] - phi)
    sa, sb, ca, cb = math.sin(a), math.sin(b), math.cos(a), math.cos(b)
    cab = math.cos(a - b)
    out: list[tuple[float, str, tuple]] = []
    for word in _WORDS:
        params = _word(word, a, b, d, sa, sb, ca, cb, cab)
        if params is not None:
            out.append((radius * sum(params), word, params))
    out.sort(key=lambda w: w[0])
    return out


def _word(word, a, b, d, sa, sb, ca, cb, cab) -> tuple[float, float, float] | None:
    """One word's segment lengths (in radii), or None when it does not exist."""
    if word == "LSL":
        p2 = 2 + d * d - 2 * cab + 2 * d * (sa - sb)
        if p2 < 0:
            return None
        tmp = math.atan2(cb - ca, d + sa - sb)
        return _mod(-a + tmp), math.sqrt(p2), _mod(b - tmp)
    if word == "RSR":
        p2 = 2 + d * d - 2 * cab + 2 * d * (sb - sa)
        if p2 < 0:
            return None
        tmp = math.atan2(ca - cb, d - sa + sb)
        return _mod(a - tmp), math.sqrt(p2), _mod(-b + tmp)
    if word == "LSR":
        p2 = -2 + d * d + 2 * cab + 2 * d * (sa + sb)
        if p2 < 0:
            return None
        p = math.sqrt(p2)
        tmp = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p)
        return _mod(-a + tmp), p, _mod(-b + tmp)
    if word == "RSL":
        p2 = -2 + d * d + 2 * cab - 2 * d * (sa + sb)
        if p2 < 0:
            return None
        p = math.sqrt(p2)
        tmp = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, p)
        return _mod(a - tmp), p, _mod(b - tmp)
    if word == "RLR":
        tmp = (6.0 - d * d + 2 * cab + 2 * d * (sa - sb)) / 8.0
        if abs(tmp) > 1:
            return None
        p = _mod(_TWO_PI - math.acos(tmp))
        t = _mod(a - math.atan2(ca - cb, d - sa + sb) + p / 2)
        return t, p, _mod(a - b - t + p)
    tmp = (6.0 - d * d + 2 * cab + 2 * d * (sb - sa)) / 8.0  # LRL
    if abs(tmp) > 1:
        return None
    p = _mod(_TWO_PI - math.acos(tmp))
    t = _mod(-a - math.atan2(ca - cb, d + sa - sb) + p / 2)
    return t, p, _mod(b - a - t + p)


def _step(pose: Pose, kind: str, t: float, radius: float) -> Pose:
    """The pose after a segment of ``kind`` (L, S, R) and length ``t`` radii from ``pose``."""
    x, y, h = pose
    if kind == "S":
        return x + t * radius * math.cos(h), y + t * radius * math.sin(h), h
    side = 1.0 if kind == "L" else -1.0
    cx, cy = x - side * radius * math.sin(h), y + side * radius * math.cos(h)
    g = h + side * t
    return cx + side * radius * math.sin(g), cy - side * radius * math.cos(g), g


def curve_points(
    start: Pose, word: str, params: Sequence[float], radius: float, step_deg: float = 3.0
) -> np.ndarray:
    """(n, 2) points along the Dubins curve ``word`` from ``start``: its arcs every
    ``step_deg`` degrees, its straight by its two ends; the first point is the start.

    Examples
    --------
    >>> pts = curve_points((0, 0, 0), "LSL", (math.pi, 0.0, 0.0), 50.0)
    >>> [round(float(c), 6) + 0.0 for c in pts[-1]]
    [0.0, 100.0]
    """
    out = [(float(start[0]), float(start[1]))]
    pose = start
    for kind, t in zip(word, params):
        n = 1 if kind == "S" else max(1, math.ceil(math.degrees(t) / step_deg))
        for k in range(1, n + 1):
            p = _step(pose, kind, t * k / n, radius)
            out.append((p[0], p[1]))
        pose = _step(pose, kind, t, radius)
    return np.asarray(out)


def curve_waypoints(
    start: Pose, word: str, params: Sequence[float], radius: float,
    step_deg: float = ARC_VERTEX_DEG,
) -> list[XY]:
    """The waypoints a fixed wing flies the Dubins curve ``word`` from ``start`` by, between its
    two ends (not included): each arc as the vertices of its circumscribed polygon, its turn
    split evenly in steps of at most ``step_deg`` degrees; a vertex lies on the tangents of
    the arc at the steps' ends, so that the straight before and after an arc run on into its
    first and last edges.

    Examples
    --------
    >>> pts = curve_waypoints((0, 0, 0), "LSL", (math.pi / 2, 0.0, 0.0), 50.0, step_deg=90.0)
    >>> [round(c, 6) + 0.0 for c in pts[0]]
    [50.0, 0.0]
    """
    out: list[XY] = []
    pose = start
    for kind, t in zip(word, params):
        if kind != "S" and t > 1e-9:
            k = max(1, math.ceil(math.degrees(t) / step_deg - 1e-9))
            half = t / k / 2
            side = 1.0 if kind == "L" else -1.0
            x, y, h = pose
            cx, cy = x - side * radius * math.sin(h), y + side * radius * math.cos(h)
            far = radius / math.cos(half)
            for j in range(k):
                g = h + side * (2 * j + 1) * half
                out.append((cx + side * far * math.sin(g), cy - side * far * math.cos(g)))
        pose = _step(pose, kind, t, radius)
    return out


@dataclass(frozen=True)
class DubinsConnections:
    """A fixed wing's connections as Dubins curves between the poses the path gives: asked
    from a sweep's end ``a`` to the next sweep's start ``b`` with ``headings`` (the heading
    it leaves ``a`` along, the one it enters ``b`` along; None at home), the route returned
    runs on from ``a`` (the overshoot) and into ``b`` (the lead-in) along them, straight runs
    of :func:`.free_space.fixed_wing_run` where the curve between them is clear, shorter
    where only a shorter one is (:data:`RUN_FRACTIONS`). Where no curve is clear (or a
    heading is not known), ``inner``'s polyline between the longest free runs, as the path
    stage plans it without poses (see the module docstring).

    Examples
    --------
    >>> connector = DubinsConnections(ctx, WaypointGraph(ctx)).prepare([])  # doctest: +SKIP
    >>> route = connector(a, b, headings=(0.0, math.pi))  # doctest: +SKIP
    """

    context: GraphContext
    inner: Connections

    def prepare(self, pairs: Sequence[tuple[XY, XY]]) -> Connector:
        """A connector: Dubins curves where both headings are given, else ``inner``'s."""
        inner = self.inner.prepare(pairs)
        ctx = self.context
        run = fixed_wing_run(ctx.problem)
        spacing = spacing_radius(ctx.problem.vehicle)

        def connector(a: Point3, b: Point3, headings=None) -> tuple[Point3, ...]:
            h0, h1 = headings if headings is not None else (None, None)
            z = float(a[2])
            a2, b2 = (float(a[0]), float(a[1])), (float(b[0]), float(b[1]))
            found = None
            if h0 is not None and h1 is not None:
                found = _curve_with_runs(ctx, (*a2, h0), (*b2, h1), run, spacing)
            if found is not None:
                return tuple((float(x), float(y), z) for x, y in found)
            over = a2 if h0 is None else _free_run(ctx, a2, h0, run, spacing)
            lead = b2 if h1 is None else _free_run(ctx, b2, h1 + math.pi, run, spacing)
            route = [tuple(float(c) for c in p) for p in inner((*over, z), (*lead, z))]
            level = all(p[2] == z for p in route)  # a climb over is kept as planned
            if level and h0 is not None and h1 is not None:
                curve = _through_corners(ctx, (*over, h0), (*lead, h1), route)
                route = route if curve is None else [(x, y, z) for x, y in curve]
            return without_repeats([(*a2, z), *route, (*b2, z)], tol=1e-9)

        return connector


# The straight runs tried before and after a curve, in fractions of the fixed-wing run
# (lead-in, overshoot): the lead-in always whole (ArduPlane SITL settles onto a sweep's line
# in about two turn radii: a shorter one photographs the sweep's start banked and beside it).
RUN_FRACTIONS = ((1.0, 1.0), (1.0, 0.5), (1.0, 0.0))


def _curve_with_runs(
    ctx: GraphContext, start: Pose, end: Pose, run: float, spacing: float
) -> list[XY] | None:
    """The route from ``start`` to ``end``: straight on along the start's heading, a clear
    Dubins curve, straight into the end; the runs as long as :data:`RUN_FRACTIONS` allow."""
    for lead, over in RUN_FRACTIONS:
        s = _run_end(start[:2], start[2], over * run)
        e = _run_end(end[:2], end[2] + math.pi, lead * run)
        if not (_free(ctx, start[:2], s) and _free(ctx, e, end[:2])):
            continue
        if 0 < math.dist(start[:2], s) < spacing or 0 < math.dist(e, end[:2]) < spacing:
            continue
        curve = clear_curve(ctx, (*s, start[2]), (*e, end[2]))
        if curve is not None:
            return list(without_repeats([start[:2], *curve, end[:2]], tol=1e-9))
    return None


def _run_end(p: XY, heading: float, length: float) -> XY:
    return (p[0] + length * math.cos(heading), p[1] + length * math.sin(heading))


def _free(ctx: GraphContext, p: XY, q: XY) -> bool:
    return p == q or is_free(ctx.space, p, q)


def _free_run(ctx: GraphContext, p: XY, heading: float, run: float, spacing: float) -> XY:
    """The end of the longest free straight run from ``p`` along ``heading``, ``run`` halved
    up to three times; ``p`` itself when none is free or it would be shorter than
    ``spacing`` (as the path stage's lead-ins and overshoots)."""
    for fraction in (1.0, 0.5, 0.25, 0.125):
        q = _run_end(p, heading, run * fraction)
        if run * fraction >= spacing and is_free(ctx.space, p, q):
            return q
    return p


def _radius(ctx: GraphContext) -> float:
    return RADIUS_FACTOR * ctx.problem.vehicle.turn_radius


def clear_curve(
    ctx: GraphContext, start: Pose, end: Pose, bound: float = math.inf
) -> list[XY] | None:
    """The waypoints (both ends included) of the shortest Dubins curve from ``start`` to
    ``end``, no longer than ``bound``, flown clear (:func:`flown_clear`); None when none is.
    The curves' arcs are tested first, all at once, against the rule and the boundary.

    Examples
    --------
    >>> clear_curve(ctx, (0, 0, 0), (0, 150, math.pi))  # doctest: +SKIP
    [(0.0, 0.0), ..., (0.0, 150.0)]
    """
    radius = _radius(ctx)
    words = [w for w in dubins_words(start, end, radius) if w[0] <= bound]
    if not words:
        return None
    curves = [curve_points(start, word, params, radius, 6.0) for _, word, params in words]
    ok = _curves_clear(ctx, curves)
    spacing = spacing_radius(ctx.problem.vehicle)
    for (_, word, params), fine in zip(words, ok):
        if not fine:
            continue
        route = _spaced([start[:2], *curve_waypoints(start, word, params, radius), end[:2]],
                        spacing)  # fmt: skip
        if flown_clear(ctx, route, start[2], end[2]):
            return route
    return None


def _curves_clear(ctx: GraphContext, curves: Sequence[np.ndarray]) -> list[bool]:
    """Per (n, 2) curve at survey altitude: whether it keeps the rule and the boundary."""
    z = ctx.altitude
    seg_of = np.concatenate([np.full(len(c) - 1, k) for k, c in enumerate(curves)])
    p = np.concatenate([c[:-1] for c in curves])
    q = np.concatenate([c[1:] for c in curves])
    zs = np.full((len(p), 1), z)
    fine = segments_clear(ctx.obstacles, np.hstack([p, zs]), np.hstack([q, zs]))
    inside = shapely.covers(ctx.boundary, shapely.linestrings(np.stack([p, q], axis=1)))
    bad = np.unique(seg_of[~(fine & inside)])
    out = [True] * len(curves)
    for k in bad.tolist():
        out[k] = False
    return out


def _spaced(route: list[XY], spacing: float) -> list[XY]:
    """``route`` without the inner points closer than ``spacing`` to the point kept before
    them, or to its end."""
    out = [route[0]]
    for p in route[1:-1]:
        if math.dist(p, out[-1]) >= spacing and math.dist(p, route[-1]) >= spacing:
            out.append(p)
    out.append(route[-1])
    return [(float(x), float(y)) for x, y in out]


def flown_clear(ctx: GraphContext, route: Sequence[XY], h0: float, h1: float) -> bool:
    """Whether ``route`` at survey altitude, entered along ``h0`` and left along ``h1``, keeps
    the clearance rule as the fixed wing flies it (:func:`.flown.flown_track`) and as planned,
    inside the flight boundary. The straights before and after it (one acceptance radius,
    for the turn anticipation) are the path's, not checked here."""
    vehicle = ctx.problem.vehicle
    run = vehicle.limits.acceptance_radius
    u0, u1 = np.array([math.cos(h0), math.sin(h0)]), np.array([math.cos(h1), math.sin(h1)])
    a, b = np.asarray(route[0], float), np.asarray(route[-1], float)
    z = ctx.altitude
    xy = np.array([a - run * u0, *route, b + run * u1], float)
    track, _ = flown_track(np.column_stack([xy, np.full(len(xy), z)]), vehicle)
    stub = _on_ray(track[:, :2], a, -u0) | _on_ray(track[:, :2], b, u1)
    keep = ~(stub[:-1] & stub[1:])
    p, q = track[:-1][keep], track[1:][keep]
    planned = np.column_stack([xy[1:-1], np.full(len(xy) - 2, z)])
    lines = shapely.linestrings(np.stack([np.concatenate([p, planned[:-1]])[:, :2],
                                          np.concatenate([q, planned[1:]])[:, :2]], axis=1))
    if not shapely.covers(ctx.boundary, shapely.union_all(lines)):
        return False
    return bool(segments_clear(ctx.obstacles, np.concatenate([p, planned[:-1]]),
                               np.concatenate([q, planned[1:]])).all())  # fmt: skip


def _on_ray(points: np.ndarray, origin: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Per point: on the ray from ``origin`` along unit ``u`` (origin included)."""
    d = points - origin
    along = d @ u
    across = d[:, 0] * u[1] - d[:, 1] * u[0]
    return (along >= -1e-6) & (np.abs(across) <= 1e-6)


# A pose has room to turn when the arc of this many degrees on one side of it is clear.
ROOM_TURN_DEG = 90.0


def turn_room(ctx: GraphContext, poses: np.ndarray) -> np.ndarray:
    """For each (x, y, heading) row of ``poses``: whether the fixed wing, flying on along its
    heading from there (straight for 0, ¼, ½ or all of its run,
    :func:`.free_space.fixed_wing_run`, in the flight space), can then turn
    :data:`ROOM_TURN_DEG` degrees to one side or the other on an arc of the Dubins radius that
    keeps the clearance rule inside the flight boundary. No Dubins curve leaves a pose without
    it (every curve but the straight line starts on one of these arcs, after the overshoot).

    Examples
    --------
    >>> turn_room(ctx, np.array([[0.0, 0.0, 0.0]]))  # doctest: +SKIP
    array([ True])
    """
    poses = np.asarray(poses, float).reshape(-1, 3)
    run = fixed_wing_run(ctx.problem)
    ok = np.zeros(len(poses), bool)
    for fraction in (0.0, 0.25, 0.5, 1.0):
        ahead = poses.copy()
        ahead[:, 0] += fraction * run * np.cos(poses[:, 2])
        ahead[:, 1] += fraction * run * np.sin(poses[:, 2])
        straight = np.array([fraction == 0 or is_free(ctx.space, tuple(p[:2]), tuple(q[:2]))
                             for p, q in zip(poses, ahead)])  # fmt: skip
        todo = straight & ~ok
        if todo.any():
            ok[todo] = _arcs_clear(ctx, ahead[todo])
    return ok


def _arcs_clear(ctx: GraphContext, poses: np.ndarray) -> np.ndarray:
    """Per pose: the :data:`ROOM_TURN_DEG` arc to its left or to its right is clear."""
    radius = _radius(ctx)
    steps = max(2, math.ceil(ROOM_TURN_DEG / 6.0))
    t = np.radians(np.linspace(0.0, ROOM_TURN_DEG, steps + 1))
    x, y, h = poses[:, 0:1], poses[:, 1:2], poses[:, 2:3]
    ok = np.zeros(len(poses), bool)
    for side in (1.0, -1.0):
        cx, cy = x - side * radius * np.sin(h), y + side * radius * np.cos(h)
        g = h + side * t[None, :]
        px, py = cx + side * radius * np.sin(g), cy - side * radius * np.cos(g)
        p = np.stack([px[:, :-1], py[:, :-1]], axis=-1).reshape(-1, 2)
        q = np.stack([px[:, 1:], py[:, 1:]], axis=-1).reshape(-1, 2)
        z = np.full((len(p), 1), ctx.altitude)
        fine = segments_clear(ctx.obstacles, np.hstack([p, z]), np.hstack([q, z]))
        fine &= shapely.covers(ctx.boundary, shapely.linestrings(np.stack([p, q], axis=1)))
        ok |= fine.reshape(len(poses), steps).all(axis=1)
    return ok


def _corner_poses(ctx: GraphContext, route: Sequence[Point3]) -> list[list[Pose]]:
    """For each inner corner of the polyline ``route``: candidate poses, pushed out from the
    corner's inside by :data:`CORNER_PUSH_M` and headed along its bisector turned by
    :data:`CORNER_HEADINGS_DEG`."""
    out = []
    for p, c, n in zip(route, route[1:], route[2:]):
        u = np.subtract(c[:2], p[:2])
        w = np.subtract(n[:2], c[:2])
        u, w = u / max(np.hypot(*u), 1e-9), w / max(np.hypot(*w), 1e-9)
        bis = u + w
        heading = math.atan2(bis[1], bis[0]) if np.hypot(*bis) > 1e-9 else math.atan2(u[1], u[0])
        outward = w - u  # points to the inside of the turn; push the other way
        norm = float(np.hypot(*outward))
        away = -outward / norm if norm > 1e-9 else np.zeros(2)
        poses = [(c[0] + push * away[0], c[1] + push * away[1], heading + math.radians(dh))
                 for push in CORNER_PUSH_M for dh in CORNER_HEADINGS_DEG]  # fmt: skip
        out.append(poses)
    return out


def _through_corners(
    ctx: GraphContext, start: Pose, end: Pose, route: Sequence[Point3]
) -> list[XY] | None:
    """Dubins curves from ``start`` through poses at the corners of the polyline ``route`` to
    ``end``: the shortest chain of clear curves (:func:`clear_curve`), a corner's poses
    reached only from an earlier corner's (or the start) at most :data:`CORNER_SKIP` corners
    before; None when no chain is clear."""
    if len(route) < 3:
        return None
    layers = [[start], *_corner_poses(ctx, route), [end]]
    # best[i][j]: (length, waypoints) of the best chain reaching pose j of layer i
    best: list[list[tuple[float, list[XY]] | None]] = [[(0.0, [start[:2]])]]
    best += [[None] * len(layer) for layer in layers[1:]]
    for i in range(1, len(layers)):
        for j, pose in enumerate(layers[i]):
            for k in range(max(0, i - CORNER_SKIP - 1), i):
                for m, came in enumerate(best[k]):
                    if came is None:
                        continue
                    so_far = best[i][j][0] if best[i][j] is not None else math.inf
                    curve = clear_curve(ctx, layers[k][m], pose, so_far - came[0])
                    if curve is None:
                        continue
                    length = came[0] + _polyline_length(curve)
                    if length < so_far:
                        best[i][j] = (length, came[1] + curve[1:])
    return None if best[-1][0] is None else best[-1][0][1]


def _polyline_length(points: Sequence[XY]) -> float:
    return float(sum(math.dist(p, q) for p, q in zip(points, points[1:])))
