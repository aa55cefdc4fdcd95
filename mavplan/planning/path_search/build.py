"""Path search (§3.7): the complete 3D path from p through the ordered sweeps to q.

Planners decide *which* sweeps to fly and in *what order*; this stage joins them into a flyable
path: collision-free connections (:mod:`mavplan.planning.waypoint_graph`), and for fixed-wing
vehicles a lead-in before and an overshoot after each sweep so that the aircraft is aligned with
the sweep before the camera starts (and keeps flying straight until it stops)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from itertools import pairwise

import numpy as np
import shapely
from shapely.geometry import LineString

from ...model import Leg, Point3
from ..clearance import ObstacleSet, is_clear
from ..free_space import fixed_wing_run
from ..problem import Problem
from ..spacing import lengthened_sweep, spaced, spaced_route, spacing_radius
from ..waypoint_graph.base import Connections
from ..waypoint_graph.planar import PlanarConnections
from ..waypoint_graph.visibility import FreeSpace, is_free
from .assemble import clearance_obstacles
from .base import XY, _lift
from .corners import merged_corners


def build_path(
    problem: Problem,
    sweeps: list[tuple[XY, XY]],
    space: FreeSpace,
    connections: Connections | None = None,
    turnable: Sequence[bool] = (),
    poses: bool = False,
) -> tuple[Leg, ...]:
    """Legs from home through ``sweeps`` (each flown first point → second point) back home.

    ``connections`` join two points at survey altitude by a collision-free polyline (default:
    :class:`PlanarConnections`; the paper's waypoint graph,
    :class:`.waypoint_graph.WaypointGraph`, may climb over obstacles); they are prepared once
    with the (from, to) pairs of the path (multirotor: a fixed wing's lead-in points are only
    known on the way). Connection bends are then merged into corners (:func:`merged_corners`;
    multirotor only).
    A ``turnable`` sweep (a spot sweep that images its ground from any heading,
    :func:`.sweep_fitting.complete_coverage`; multirotor) is turned about its middle to point
    away from the approach's last corner (or the previous sweep's end, when the approach is
    straight), so that the approach runs straight on into it: one turn less.
    Waypoints are kept the vehicle's waypoint spacing apart (:mod:`.spacing`,
    :attr:`~mavplan.model.Vehicle.waypoint_spacing`): sweeps shorter than it are lengthened
    first (a fixed wing's lead-in or overshoot shorter than it left out), connection points
    dropped or moved last.
    ``poses`` (fixed wing): the connections are turn-aware (:class:`.waypoint_graph.
    DubinsConnections`): each is asked from a sweep's end to the next one's start with the
    headings there, and its route holds the overshoot and lead-in (:func:`_posed_legs`).
    """
    z = float(problem.altitude)
    connections = connections or PlanarConnections(space, z)
    fixed_wing = problem.vehicle.is_fixed_wing
    run = fixed_wing_run(problem) if fixed_wing else 0.0
    legs: list[Leg] = []
    here: XY = problem.home
    turns = [k < len(turnable) and bool(turnable[k]) for k in range(len(sweeps))]
    radius = spacing_radius(problem.vehicle)
    if radius > 0:  # in the flight space: connections are planned there from sweep ends
        # (turnable sweeps are lengthened once turned, on the line they are entered along)
        # A fixed wing's short sweep is kept, not shrunk to a point: it flies straight through it
        # between its lead-in and overshoot (no turn for the autopilot to anticipate).
        sweeps = [s if turns[k] else lengthened_sweep(*s, radius, lambda p, q: is_free(space, p, q),
                                                      shrink=not fixed_wing)
                  for k, s in enumerate(sweeps)]  # fmt: skip
    stops = [problem.home, *(p for sweep in sweeps for p in sweep), problem.home]
    pairs = [((float(a[0]), float(a[1])), (float(b[0]), float(b[1])))
             for a, b in zip(stops[::2], stops[1::2])]  # fmt: skip
    connector = connections.prepare([] if fixed_wing else pairs)

    if fixed_wing and poses:
        return _fixed_wing_spaced(problem, _posed_legs(problem, sweeps, connector), space, radius)

    def go_to(target: XY) -> tuple[Point3, ...]:
        """The route from here to ``target``."""
        nonlocal here
        route = tuple(connector((here[0], here[1], z), (target[0], target[1], z)))
        here = target
        return route

    def add_connection(route: tuple[Point3, ...]) -> None:
        if len(route) >= 2 and route[0] != route[-1]:
            legs.append(Leg(tuple((float(x), float(y), float(h)) for x, y, h in route),
                            "connection"))  # fmt: skip

    for k, (a, b) in enumerate(sweeps):
        if fixed_wing:
            lead = _stub(a, _straight_run(space, a, _unit(b, a), run), radius)
            add_connection(go_to(lead))
            if lead != a:
                legs.append(Leg(_lift([lead, a], z), "lead_in"))
        elif turns[k]:
            route, a, b = _turned(space, go_to(a), a, b, z, radius)
            add_connection(route)
        else:
            add_connection(go_to(a))
        legs.append(Leg(_lift([a, b], z), "sweep"))
        here = b
        if fixed_wing:
            over = _stub(b, _straight_run(space, b, _unit(a, b), run), radius)
            if over != b:
                legs.append(Leg(_lift([b, over], z), "overshoot"))
            here = over
    add_connection(go_to(problem.home))
    if fixed_wing:
        return _fixed_wing_spaced(problem, tuple(legs), space, radius)
    merged = merged_corners(problem, tuple(legs), space)
    return spaced_legs(problem, merged, stretch_test(problem, space))


def _posed_legs(problem: Problem, sweeps: list[tuple[XY, XY]], connector) -> tuple[Leg, ...]:
    """A fixed wing's legs through ``sweeps`` with turn-aware connections: each asked from
    the last sweep's end (home first) to the next sweep's start with ``headings`` (leaving,
    entering; None at home), its route's first straight along the leaving heading an
    overshoot and its last along the entering heading a lead-in (:func:`_runs_split`)."""
    z = float(problem.altitude)
    legs: list[Leg] = []
    here, leaving = problem.home, None
    for a, b in [*sweeps, (problem.home, problem.home)]:
        entering = None if (a, b) == (problem.home, problem.home) else _heading(a, b)
        route = tuple(connector((here[0], here[1], z), (a[0], a[1], z),
                                headings=(leaving, entering)))  # fmt: skip
        legs.extend(_runs_split(route, leaving, entering))
        if entering is None:
            break
        legs.append(Leg(_lift([a, b], z), "sweep"))
        here, leaving = b, entering
    return tuple(legs)


def _heading(a: XY, b: XY) -> float:
    """The heading from a to b (radians counter-clockwise from east)."""
    return math.atan2(b[1] - a[1], b[0] - a[0])


def _runs_split(
    route: Sequence[Point3], leaving: float | None, entering: float | None
) -> list[Leg]:
    """``route`` as legs: its first stretch an overshoot when it runs on along ``leaving``, its
    last a lead-in when it runs along ``entering``, the rest the connection."""
    pts = [tuple(float(c) for c in p) for p in route]
    if len(pts) < 2 or pts[0] == pts[-1]:
        return []
    head, tail = [], []
    if leaving is not None and len(pts) >= 3 and _along(pts[0], pts[1], leaving):
        head, pts = [Leg((pts[0], pts[1]), "overshoot")], pts[1:]
    if entering is not None and len(pts) >= 3 and _along(pts[-2], pts[-1], entering):
        tail, pts = [Leg((pts[-2], pts[-1]), "lead_in")], pts[:-1]
    return [*head, Leg(tuple(pts), "connection"), *tail]


def _along(p: Sequence[float], q: Sequence[float], heading: float) -> bool:
    """Whether p → q runs along ``heading`` (within a millionth of a radian)."""
    dx, dy = q[0] - p[0], q[1] - p[1]
    cross = math.cos(heading) * dy - math.sin(heading) * dx
    dot = math.cos(heading) * dx + math.sin(heading) * dy
    return dot > 0 and abs(cross) <= 1e-6 * dot


def _fixed_wing_spaced(
    problem: Problem, legs: tuple[Leg, ...], space: FreeSpace, radius: float
) -> tuple[Leg, ...]:
    """A fixed wing's legs with its connection waypoints ``radius`` apart."""
    # A fixed wing rounds each corner on its turn radius, cutting inside it: several small
    # bends keep it closer to the planned line than one sharp merged corner would. Bends
    # closer together than the waypoint spacing are merged first (a rounded zone corner's
    # chords), then the rest spaced.
    roomy = {k for k, leg in enumerate(legs) if leg.kind != "connection"
             or all(spaced(p, q, radius) for p, q in pairwise(leg.points))}  # fmt: skip
    merged = merged_corners(problem, legs, space, skip=roomy)
    return spaced_legs(problem, merged, stretch_test(problem, space))


def spaced_legs(
    problem: Problem,
    legs: tuple[Leg, ...],
    free: Callable[[Sequence[float], Sequence[float]], bool],
) -> tuple[Leg, ...]:
    """The connection legs at survey altitude with their points dropped or moved so that no
    waypoint is closer than the acceptance radius to the one before it
    (:func:`.spacing.spaced_route`; the sweeps' ends stay), each new stretch passing ``free``
    (:func:`stretch_test`)."""
    radius = spacing_radius(problem.vehicle)
    z = problem.altitude
    out = list(legs)
    for k, leg in enumerate(legs):
        if leg.kind != "connection" or any(p[2] != z for p in leg.points):
            continue
        if all(spaced(p, q, radius) for p, q in zip(leg.points, leg.points[1:])):
            continue
        before = legs[k - 1].start if k > 0 else None
        after = legs[k + 1].end if k + 1 < len(legs) else None
        out[k] = Leg(spaced_route(leg.points, radius, free, before, after), "connection")
    return tuple(out)


def stretch_test(
    problem: Problem, space: FreeSpace
) -> Callable[[Sequence[float], Sequence[float]], bool]:
    """Whether a straight stretch p → q at survey altitude may be flown: in the flight space, or
    in its outline and clear by the rule itself (the flight space's D_safe zones are a little
    larger than the rule's, for the chords of their rounded corners: see
    :func:`.free_space.inflate`). The rule's obstacles are prepared on the first stretch that
    needs them."""
    rule: list[ObstacleSet] = []
    z = problem.altitude

    def free(p: Sequence[float], q: Sequence[float]) -> bool:
        a, b = (float(p[0]), float(p[1])), (float(q[0]), float(q[1]))
        if is_free(space, a, b):
            return True
        if not shapely.covers(space.outer, LineString([a, b]) if a != b else shapely.Point(a)):
            return False
        if not rule:
            rule.append(clearance_obstacles(problem))
        return is_clear(rule[0], [(*a, z), (*b, z)])

    return free


def _turned(
    space: FreeSpace, route: tuple[Point3, ...], a: XY, b: XY, z: float, radius: float = 0.0
) -> tuple[tuple[Point3, ...], XY, XY]:
    """A turnable sweep a → b reached by ``route``, turned about its middle to run straight on
    from the route's last corner when that stays free, and at least ``radius`` long
    (:func:`.spacing.lengthened_sweep`, on the line it is entered along): (the route ending at
    the new start, the new start, the new end)."""
    corner = route[-2][:2] if len(route) >= 2 and route[-2][2] == z else None
    if corner is not None:
        start, end = _pointed_from(space, corner, a, b)
        if is_free(space, corner, start):
            if start == a and end == b and not _straight_on(corner, a, b):
                pass  # pointing along the approach does not fit: lengthened as it is below
            else:
                start, end = lengthened_sweep(
                    start, end, radius,
                    lambda p, q: is_free(space, p, q) and is_free(space, corner, p),
                    shrink=False,
                )  # fmt: skip
                if math.dist(start, end) >= radius - 1e-9:
                    return (*route[:-1], (*start, z)), start, end
                start, end = a, b  # too tight turned: lengthened (or shrunk) as it was

    # Moving the start moves the route's end: only along a last stretch flown level.
    def fits(p: XY, q: XY) -> bool:
        if not is_free(space, p, q):
            return False
        return p == a or (corner is not None and is_free(space, corner, p))

    start, end = lengthened_sweep(a, b, radius, fits)
    if start != a:
        route = (*route[:-1], (*start, z))
    return route, start, end


def _straight_on(corner: XY, a: XY, b: XY) -> bool:
    """Whether a → b carries straight on from corner → a (within a millionth of a radian)."""
    cross = (a[0] - corner[0]) * (b[1] - a[1]) - (a[1] - corner[1]) * (b[0] - a[0])
    dot = (a[0] - corner[0]) * (b[0] - a[0]) + (a[1] - corner[1]) * (b[1] - a[1])
    return dot > 0 and abs(cross) <= 1e-6 * dot


def _pointed_from(space: FreeSpace, here: XY, a: XY, b: XY) -> tuple[XY, XY]:
    """Sweep a–b turned about its middle to point away from ``here``, if still in free space."""
    mx, my = (a[0] + b[0]) / 2, (a[1] + b[1]) / 2
    dx, dy = mx - here[0], my - here[1]
    far = math.hypot(dx, dy)
    if far < 1e-6:
        return a, b
    half = math.dist(a, b) / 2 / far
    a2 = (mx - dx * half, my - dy * half)
    b2 = (mx + dx * half, my + dy * half)
    return (a2, b2) if is_free(space, a2, b2) else (a, b)


def _unit(towards: XY, origin: XY) -> np.ndarray:
    """Unit vector pointing from ``towards`` to ``origin`` (the direction to extend past origin)."""
    v = np.subtract(origin, towards)
    n = float(np.hypot(*v))
    return v / n if n > 0 else np.array([1.0, 0.0])


def _straight_run(space: FreeSpace, origin: XY, direction: np.ndarray, length: float) -> XY:
    """The farthest point up to ``length`` from origin along direction that is reachable in a
    straight line through free space (halving on collision)."""
    for fraction in (1.0, 0.5, 0.25, 0.125):
        p = (
            origin[0] + direction[0] * length * fraction,
            origin[1] + direction[1] * length * fraction,
        )
        if is_free(space, origin, p):
            return (float(p[0]), float(p[1]))
    return origin


def _stub(origin: XY, end: XY, radius: float) -> XY:
    """A fixed wing's lead-in or overshoot end, or ``origin`` (none) when the run the free
    space leaves is shorter than the waypoint spacing ``radius``."""
    return end if math.dist(origin, end) >= radius else origin
