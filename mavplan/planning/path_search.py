"""Path search (paper §3.7): the complete 3D path from p through the ordered sweeps to q.

Planners decide *which* sweeps to fly and in *what order*; this stage joins them into a flyable
path: collision-free connections (:mod:`mavplan.planning.connect`), and for fixed-wing vehicles a
lead-in before and an overshoot after each sweep so that the aircraft is aligned with the sweep
before the camera starts (and keeps flying straight until it stops).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass
from itertools import pairwise
from typing import Protocol

import numpy as np
import shapely
from shapely.geometry import LineString

from ..errors import PlanningError
from ..model import Leg, Plan, Point3
from .clearance import ObstacleSet, is_clear, obstacle_set, path_violations, problem_obstacles
from .connect import CORNER_MERGE_FRACTION, FreeSpace, connect, is_free, merge_corners
from .flown import flown_profile, slopes
from .free_space import MULTIROTOR_END_MARGIN_M, FreeSpaceModel, fixed_wing_run
from .problem import Problem
from .spacing import lengthened_sweep, spaced, spaced_route, spacing_radius

XY = tuple[float, float]

def stage_clock() -> tuple[dict[str, float], Callable[[str], None]]:
    """Per-stage wall-clock times for :attr:`Plan.timings`: ``timings, lap = stage_clock()``, then
    ``lap(name)`` after each stage records the time since the previous lap (or the call)."""
    timings: dict[str, float] = {}
    clock = [time.perf_counter()]

    def lap(stage: str) -> None:
        now = time.perf_counter()
        timings[stage] = now - clock[0]
        clock[0] = now

    return timings, lap


def edge_reach(problem: Problem) -> float:
    """How far beyond a sweep's end line its end photo images the ground, for sure.

    Photos are taken on both end lines (DO_SET_CAM_TRIGG_DIST param3 = 1 at start and at stop),
    each imaging half a footprint length ahead. A multirotor's stop photo may come
    MULTIROTOR_END_MARGIN_M early; a fixed-wing keeps the camera on through its overshoot.
    """
    half = problem.imaging.footprint_along / 2
    if problem.vehicle.is_fixed_wing:
        return half
    return max(0.0, half - MULTIROTOR_END_MARGIN_M)


Connector = Callable[[Point3, Point3], Sequence[Point3]]


class Connections(Protocol):
    """How the path joins two points: prepared once for the (from, to) pairs the path is about to
    connect (a variant may test their straight lines in one pass first), then asked pair by
    pair, also for pairs it was not prepared for."""

    def prepare(self, pairs: Sequence[tuple[XY, XY]]) -> Connector:
        """The connector for one path, given the pairs it will ask for."""
        ...


@dataclass(frozen=True)
class PlanarConnections:
    """Connections at survey altitude around every keep-out zone (no climbing): the visibility
    shortest path of :func:`.connect.connect`. The baselines' connections.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> from mavplan.planning.connect import free_space
    >>> space = free_space(box(0, 0, 100, 100).difference(box(40, -1, 60, 80)))
    >>> route = PlanarConnections(space, 30.0).prepare([])((20, 50, 30), (80, 50, 30))
    >>> len(route) > 2
    True
    """

    space: FreeSpace
    z: float

    def prepare(self, pairs: Sequence[tuple[XY, XY]]) -> Connector:
        """A connector over :attr:`space` (nothing to prepare)."""
        space, z = self.space, self.z

        def connector(a: Point3, b: Point3) -> Sequence[Point3]:
            return _lift(connect(space, a[:2], b[:2]), z)

        return connector


def build_path(
    problem: Problem,
    sweeps: list[tuple[XY, XY]],
    space: FreeSpace,
    connections: Connections | None = None,
    turnable: Sequence[bool] = (),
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


def clearance_obstacles(problem: Problem) -> ObstacleSet:
    """Every obstacle of ``problem`` prepared for the clearance rule the planner keeps: D_safe
    plus the tracking margin horizontally (:attr:`~mavplan.model.Vehicle.clearance`), D_safe
    above roofs."""
    vehicle = problem.vehicle
    return obstacle_set(problem_obstacles(problem), vehicle.clearance, vertical=vehicle.d_safe)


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


def merged_corners(
    problem: Problem,
    legs: tuple[Leg, ...],
    space: FreeSpace,
    skip: Collection[int] = (),
) -> tuple[Leg, ...]:
    """The connection legs (but those whose index is in ``skip``) as :func:`merged_routes`
    merges them, all in one batch."""
    picked = [k for k, leg in enumerate(legs) if leg.kind == "connection" and k not in skip]
    routes = merged_routes(problem, [legs[k].points for k in picked], space)
    out = list(legs)
    for k, route in zip(picked, routes):
        if route is not legs[k].points:
            out[k] = Leg(route, "connection")
    return tuple(out)


def merged_routes(
    problem: Problem, routes: Sequence[tuple[Point3, ...]], space: FreeSpace
) -> list[tuple[Point3, ...]]:
    """Connection routes flown at survey altitude with their rounded bends merged into single
    corners (:func:`.connect.merge_corners`, each merge adding at most
    :data:`.connect.CORNER_MERGE_FRACTION` × D_safe), in one batch; the other routes, and
    those with nothing to merge, are returned as they are (the same objects).
    The new stretches are tested against the 2D flight space only: at survey altitude that
    keeps the clearance rule by construction (:func:`assemble_plan` checks the whole path).
    Each route's result depends on that route alone, so batches of any size give the same."""
    z = problem.altitude
    bent = [k for k, route in enumerate(routes)
            if len(route) >= 4 and all(p[2] == z for p in route)]  # fmt: skip
    out = list(routes)
    if not bent:
        return out
    flat = [[p[:2] for p in routes[k]] for k in bent]
    allowance = CORNER_MERGE_FRACTION * problem.vehicle.d_safe
    for k, route in zip(bent, merge_corners(space, flat, allowance)):
        if len(route) < len(routes[k]):
            out[k] = _lift(route, z)
    return out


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


def _lift(points: list[XY], z: float) -> tuple[Point3, ...]:
    return tuple((float(x), float(y), float(z)) for x, y in points)


def assemble_plan(
    problem: Problem,
    legs: tuple[Leg, ...],
    model: FreeSpaceModel,
    *,
    planner: str,
    direction_deg: float,
    timings: dict[str, float],
) -> Plan:
    """The :class:`~mavplan.model.Plan` every planner returns: its legs plus the problem's
    imaging figures, from p back to p, with the flight boundary and keep-out footprints of the
    free-space ``model`` it planned in (the geofence is built from them).

    Every plan is checked against the clearance rule here, whichever planner made it, as the
    vehicle flies it (climbs and descents at its rates, :mod:`.flown`): the stages keep the rule
    by construction (survey-altitude legs stay in the flight space, which excludes every D_safe
    zone the rule protects; climbs are checked as they are planned), and this one vectorised
    pass over the whole path makes sure no mission that breaks it is ever written or uploaded.
    """
    _verify_clearance(problem, legs)
    img = problem.imaging
    return Plan(
        legs=legs,
        start=problem.start,
        end=problem.start,
        altitude=problem.altitude,
        spacing=img.spacing,
        trigger_distance=img.trigger_distance,
        footprint=(img.footprint_across, img.footprint_along),
        planner=planner,
        direction_deg=direction_deg,
        boundary=model.boundary,
        keep_out=model.keep_out,
        timings=timings,
    )


def _verify_clearance(problem: Problem, legs: tuple[Leg, ...]) -> None:
    """Raise :class:`PlanningError` if the path through ``legs``, as flown
    (:func:`.flown.flown_profile`), breaks the clearance rule with the tracking margin
    (:func:`clearance_obstacles`)."""
    obstacles = problem_obstacles(problem)
    points = [problem.start, *(p for leg in legs for p in leg.points)]
    if not obstacles or len(points) < 2:
        return
    vehicle = problem.vehicle
    flown = flown_profile(points, *slopes(vehicle), in_place=not vehicle.is_fixed_wing)
    rule = obstacle_set(obstacles, vehicle.clearance, vertical=vehicle.d_safe)
    bad = path_violations(rule, flown)
    if bad:
        worst = max(bad, key=lambda v: v.length_m)
        name = obstacles[worst.obstacle].name or f"obstacle {worst.obstacle}"
        raise PlanningError(
            f"internal check failed: the planned path runs {worst.length_m:.1f} m inside the "
            f"D_safe zone of {name}; nothing was written. This is a mavplan bug: please report "
            "it with the input files"
        )
