"""A survey too long for one battery, or too many items for one autopilot, cut into sorties.

The planned route is kept as it is and cut into consecutive stretches; each sortie takes off at
home, transits to its stretch, flies it and comes back home (the plan's end action). Every
sortie fits the usable endurance (endurance × (1 − reserve)) by the flight-time estimate
``mavplan info`` prints for the file (:func:`mavplan.mission.summary.summarize`: horizontal
path, turns, climb and descent) and the item limit (the file's items, a home item counted
where the file or the autopilot's dialect has one).

How the route is cut:

* it is read as one polyline from the first sweep's start to the last sweep's end
  (:func:`survey_route`), its *cuts* being where a sortie may stop and the next one resume:
  between two sweeps (the connection between them is then not flown: each sortie flies home
  and back instead), and inside a sweep at each of its photo positions (a multiple of the
  trigger distance from the sweep's start), so the next sortie starts its camera where the last
  one stopped and the photo spacing along the sweep is unbroken; a fixed-wing sortie gets a
  lead-in and an overshoot along the sweep's line there, inside the line the original lead-in,
  sweep and overshoot span (flown, so free);
* the cuts are chosen by dynamic programming (:func:`choose_cuts`): fewest sorties first, then
  least total flight time. Transits are the planner's own collision-free connections at survey
  altitude through the flight space (around every D_safe zone,
  :func:`mavplan.planning.waypoint_graph.connect`), corners merged as the planner merges them
  (multirotor); they are planned lazily: the search starts from straight lines (never longer than
  the real transit, no turns, no corners) and plans the real ones only for the cuts it picks,
  until its choice uses real transits alone, which makes that choice optimal for the real
  transits too;
* each sortie is then built and measured as its file will be; should one exceed a limit (the
  model and the file differ by rounding only), the cut is redone with that limit tightened.

A terrain-following survey is cut in height above ground (its planner's plan, before draping:
transits are then the planner's connections at the survey height above the ground, around the
obstacles as the HAG planner sees them) and each sortie is draped on the ground as the survey
is (``terrain``, :class:`SortieTerrain`) before it is built and measured. The model's climb is
to the route's highest point above home once draped (the ground's rise over home's added to
its heights); the waypoints draping adds, and ground higher under a transit or between the
route's vertices, the model does not see: the check against the file's own figures and the
tightened redo cover them as they cover rounding.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Protocol

import numpy as np

from ..errors import InputError, PlanningError
from ..geodesy import LocalFrame
from ..metrics import (
    takeoff_s,
    turn_angles_deg,
    turn_seconds,
)
from ..model import Leg, Plan, Point3, Vehicle, without_repeats
from ..planning.clearance import (
    check_planned_clear,
    obstacle_set,
    problem_obstacles,
)
from ..planning.free_space import extract_free_space, fixed_wing_run
from ..planning.path_search import clearance_obstacles, merged_routes
from ..planning.problem import Problem, polygons_of
from ..planning.terrain import TerrainReport
from ..planning.waypoint_graph import (
    FreeSpace,
    GraphContext,
    apart,
    connect,
    free_space,
    graph_context,
    plan_connection,
)
from .builder import EndAction, build_mission
from .items import Mission
from .summary import summarize

# Tries at building sorties that fit, each with the limits tightened by what the last one missed
# (draped sorties miss by more than rounding: their climbs with the ground, added waypoints).
FIT_TRIES = 5
DRAPED_FIT_TRIES = 12
# Rounds of the lazy transit search; each plans the real transits of the cuts it picked.
LAZY_ROUNDS = 60
# Points closer than this are one (the builder writes one waypoint for them).
SAME_POINT_M = 1e-6
# A cut inside a sweep is never closer than this to the sweep's ends (a cut there is the cut
# between sweeps, or a zero-length sweep).
MIN_PART_M = 1.0
# Cuts inside a sweep are at photo positions at least this many seconds of flight apart: finer
# cuts would change a sortie's time by less, and make the search slower.
CUT_STEP_S = 5.0
# Sorties per count in the dynamic programme's one number: count × this + seconds.
COUNT_WEIGHT_S = 1e9
# A terrain-following sortie's highest point is looked for along its route and transits every
# this many metres (the model's climb; a DEM cell is usually larger).
RISE_STEP_M = 5.0



class SortieTerrain(Protocol):
    """The terrain stage of a terrain-following survey's sorties (module docstring):
    ``drape(plan)`` a sortie's plan in height above ground → draped on the ground, and what
    draping did; ``rise(x, y)`` the ground's height over home's at ENU points."""

    def drape(self, plan: Plan) -> tuple[Plan, TerrainReport]: ...

    def rise(self, x: np.ndarray, y: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class SortieLimits:
    """What one sortie may take.

    ``endurance_s``: flight time per battery, seconds (None: no limit); ``reserve``: the share of
    it kept in reserve (0.2 = 20 %); ``max_items``: mission items per file (None: no limit);
    ``home_items``: items the file or dialect adds to the mission's (1 for a ``.waypoints``
    home row or ArduPilot's home at seq 0, else 0).

    Examples
    --------
    >>> SortieLimits(endurance_s=1500.0, reserve=0.2).usable_s
    1200.0
    >>> SortieLimits(max_items=150, home_items=1).mission_items
    149
    """

    endurance_s: float | None = None
    reserve: float = 0.2
    max_items: int | None = None
    home_items: int = 0

    @property
    def usable_s(self) -> float:
        """The flight time a sortie may take: endurance × (1 − reserve), or inf."""
        if self.endurance_s is None:
            return math.inf
        return self.endurance_s * (1.0 - self.reserve)

    @property
    def mission_items(self) -> float:
        """Items the mission itself may hold (the limit less the home item), or inf."""
        return math.inf if self.max_items is None else self.max_items - self.home_items

    @property
    def limited(self) -> bool:
        """True when there is a limit at all."""
        return self.endurance_s is not None or self.max_items is not None


def check_limits(limits: SortieLimits) -> None:
    """Raise :class:`InputError` for limits no sortie could keep (a zero or negative endurance
    or item count, a reserve outside [0, 100) %).

    Examples
    --------
    >>> check_limits(SortieLimits(endurance_s=1500.0))
    >>> check_limits(SortieLimits(reserve=1.0))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    mavplan.errors.InputError: --reserve 100 % is outside [0, 100); give the percentage of the ...
    """
    e = limits.endurance_s
    if e is not None and not (math.isfinite(e) and e > 0):
        raise InputError(f"--endurance must be a positive number of minutes, got {e / 60:g}")
    r = limits.reserve
    if not (math.isfinite(r) and 0.0 <= r < 1.0):
        raise InputError(f"--reserve {r * 100:g} % is outside [0, 100); give the percentage "
                         "of the endurance to keep, e.g. --reserve 20")
    n = limits.max_items
    if n is not None and n <= 0:
        raise InputError(f"--max-items must be a positive whole number, got {n}")


@dataclass(frozen=True)
class Sortie:
    """One sortie: its plan (home → transit → its stretch of the route → transit → home), its
    mission, and its flight-time estimate (seconds) and mission items as its file counts them;
    ``terrain``: what draping did to it (a terrain-following survey), else None."""

    plan: Plan
    mission: Mission
    flight_time_s: float
    items: int
    terrain: TerrainReport | None = None


@dataclass(frozen=True)
class Cut:
    """Where a sortie may stop (``stop``: a vertex of the route) and the next resume
    (``resume``); ``tail`` / ``head``: the fixed-wing overshoot flown after ``stop`` and lead-in
    flown before ``resume`` when the cut is inside a sweep (else empty)."""

    stop: int
    resume: int
    tail: tuple[Point3, ...] = ()
    head: tuple[Point3, ...] = ()


@dataclass(frozen=True)
class Route:
    """A plan's route from its first sweep (or lead-in) to its last sweep's end, as one polyline.

    ``points`` (n, 3); per segment (n − 1): ``kinds`` and ``leg_ids`` (the plan leg it belongs
    to); per vertex: ``waypoint`` (False for the points inserted at cuts inside a sweep, which no
    waypoint marks unless a sortie stops or starts there). ``sweeps``: (first, last) vertex of
    each sweep leg. ``cuts``: the first (resume only) and last (stop only) are the route's ends.
    """

    points: np.ndarray
    kinds: tuple[str, ...]
    leg_ids: np.ndarray
    waypoint: np.ndarray
    sweeps: np.ndarray
    cuts: tuple[Cut, ...]


def route_pieces(plan: Plan) -> list[tuple[tuple[Leg, ...], tuple[Leg, ...]]]:
    """The route of ``plan`` as pieces in flight order: (approach, legs), where ``legs`` is a
    sweep with its fixed-wing lead-in and overshoot and ``approach`` the connection legs from the
    previous piece (none for the first: the connections from and to home are left out).

    Examples
    --------
    >>> from shapely.geometry import box
    >>> z = 60.0
    >>> legs = (Leg(((0, 0, z), (0, 10, z)), "connection"), Leg(((0, 10, z), (90, 10, z)), "sweep"),
    ...         Leg(((90, 10, z), (90, 30, z)), "connection"),
    ...         Leg(((90, 30, z), (0, 30, z)), "sweep"), Leg(((0, 30, z), (0, 0, z)), "connection"))
    >>> plan = Plan(legs, (0, 0, z), (0, 0, z), z, 20, 10, (20, 20), "x", 0, box(0, 0, 90, 40))
    >>> [(len(a), legs[0].start, legs[-1].end) for a, legs in route_pieces(plan)]
    [(0, (0, 10, 60.0), (90, 10, 60.0)), (1, (90, 30, 60.0), (0, 30, 60.0))]
    """
    pieces: list[tuple[tuple[Leg, ...], tuple[Leg, ...]]] = []
    approach: list[Leg] = []
    current: list[Leg] = []

    def close() -> None:
        pieces.append((tuple(approach) if pieces else (), tuple(current)))

    for leg in plan.legs:
        if leg.kind == "connection":
            if current:
                close()
                approach, current = [], []
            approach.append(leg)
        elif leg.kind == "lead_in" or (leg.kind == "sweep" and current and
                                       current[-1].kind != "lead_in"):  # fmt: skip
            if current:
                close()
                approach = []
            current = [leg]
        else:
            current.append(leg)
    if current:
        close()
    return pieces


def survey_route(plan: Plan, run: float = 0.0, step: float | None = None) -> Route:
    """``plan``'s route between the connections from and to home as one polyline, and its cuts
    (module docstring): between pieces (:func:`route_pieces`), and inside each sweep at its
    photo positions every ``step`` metres (a multiple of the trigger distance, by default the
    trigger distance itself: :func:`cut_step`), with a fixed-wing lead-in and overshoot of
    ``run`` metres (0: multirotor) along the sweep's line.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> z = 60.0
    >>> legs = (Leg(((0, 0, z), (0, 10, z)), "connection"), Leg(((0, 10, z), (90, 10, z)), "sweep"),
    ...         Leg(((90, 10, z), (90, 30, z)), "connection"),
    ...         Leg(((90, 30, z), (0, 30, z)), "sweep"), Leg(((0, 30, z), (0, 0, z)), "connection"))
    >>> plan = Plan(legs, (0, 0, z), (0, 0, z), z, 20, 40, (20, 20), "x", 0, box(0, 0, 90, 40))
    >>> route = survey_route(plan)
    >>> [(round(x), round(y)) for x, y, _ in route.points]
    [(0, 10), (40, 10), (80, 10), (90, 10), (90, 30), (50, 30), (10, 30), (0, 30)]
    >>> [(c.stop, c.resume) for c in route.cuts]
    [(-1, 0), (1, 1), (2, 2), (3, 4), (5, 5), (6, 6), (7, -1)]
    """
    pieces = route_pieces(plan)
    if not pieces:
        raise PlanningError("the plan has no sweep to cut into sorties")
    index = {id(leg): k for k, leg in enumerate(plan.legs)}
    pts: list[Point3] = []
    kinds: list[str] = []
    ids: list[int] = []
    marked: list[bool] = []
    sweeps: list[tuple[int, int]] = []
    cuts: list[Cut] = []

    def add(p: Sequence[float], kind: str, leg_id: int, waypoint: bool = True) -> int:
        q = (float(p[0]), float(p[1]), float(p[2]))
        if pts and math.dist(pts[-1], q) < SAME_POINT_M:
            marked[-1] = marked[-1] or waypoint
            return len(pts) - 1
        if pts:
            kinds.append(kind)
            ids.append(leg_id)
        pts.append(q)
        marked.append(waypoint)
        return len(pts) - 1

    end = -1
    for approach, legs in pieces:
        for leg in approach:
            for p in leg.points:
                add(p, leg.kind, index[id(leg)])
        start = add(legs[0].start, legs[0].kind, index[id(legs[0])])
        cuts.append(Cut(end, start))
        for k, leg in enumerate(legs):
            leg_id = index[id(leg)]
            if leg.kind == "sweep" and len(leg.points) == 2:
                before = legs[k - 1].length if k > 0 and legs[k - 1].kind == "lead_in" else 0.0
                after = (legs[k + 1].length if k + 1 < len(legs) and legs[k + 1].kind == "overshoot"
                         else 0.0)  # fmt: skip
                first = add(leg.start, "sweep", leg_id)
                cuts += _sweep_cuts(leg, step or plan.trigger_distance, run, before, after,
                                    lambda p, i=leg_id: add(p, "sweep", i, False))  # fmt: skip
                sweeps.append((first, add(leg.end, "sweep", leg_id)))
                continue
            for p in leg.points:
                add(p, leg.kind, leg_id)
            if leg.kind == "sweep":
                sweeps.append((len(pts) - len(leg.points), len(pts) - 1))
        end = len(pts) - 1
    cuts[0] = Cut(-1, cuts[0].resume)
    cuts = [c for c in [*cuts, Cut(end, -1)] if not plan.above_survey(c.stop, c.resume, pts)]
    return Route(np.asarray(pts, float), tuple(kinds), np.asarray(ids, int),
                 np.asarray(marked, bool), np.asarray(sweeps, int).reshape(-1, 2), tuple(cuts))


def _sweep_cuts(leg: Leg, step: float, run: float, before: float, after: float,
                add) -> list[Cut]:  # fmt: skip
    """The cuts inside sweep ``leg`` every ``step`` metres; ``add(point)`` puts a point on the
    route and returns its vertex. A fixed-wing cut (``run`` > 0) gets a lead-in and an overshoot
    along the sweep's line, within the ``before`` / ``after`` metres the plan flies on that line
    before and after the sweep."""
    a, b = np.asarray(leg.start, float), np.asarray(leg.end, float)
    length = float(np.linalg.norm(b - a))
    if length <= 0 or step <= 0:
        return []
    u = (b - a) / length

    def at(s: float) -> Point3:
        p = a + u * s
        return (float(p[0]), float(p[1]), float(p[2]))

    out = []
    for s in np.arange(step, length - MIN_PART_M, step):
        v = add(at(float(s)))
        head = tail = ()
        if run > 0:
            head = (at(max(-before, s - run)),)
            tail = (at(min(length + after, s + run)),)
        out.append(Cut(v, v, tail, head))
    return out


def cut_step(trigger_distance: float, speed: float) -> float:
    """The distance between the cuts inside a sweep: the smallest multiple of the trigger
    distance (so that every cut is at a photo position) that takes :data:`CUT_STEP_S` to fly.

    Examples
    --------
    >>> cut_step(7.5, 5.0)
    30.0
    """
    if trigger_distance <= 0:
        return CUT_STEP_S * speed
    return trigger_distance * max(1, math.ceil(CUT_STEP_S * speed / trigger_distance - 1e-9))


@dataclass(frozen=True)
class RouteCosts:
    """Prefix sums over a :class:`Route` that give any stretch's share of a sortie's flight time
    and items in constant time: horizontal length ``length`` (n), turn seconds ``turns`` (n + 1:
    vertices before k), waypoints ``waypoints`` (n + 1: marked vertices before k);
    ``turn_model``: what the turn seconds depend on (:func:`costs_turns`)."""

    speed: float
    turn_model: tuple[float, bool, str]
    length: np.ndarray
    turns: np.ndarray
    waypoints: np.ndarray


def route_costs(route: Route, vehicle: Vehicle) -> RouteCosts:
    """The :class:`RouteCosts` of ``route`` flown by ``vehicle``."""
    pts = route.points
    seg = np.hypot(*np.diff(pts[:, :2], axis=0).T) if len(pts) > 1 else np.zeros(0)
    per_vertex = _vertex_turns_s(pts, costs_turns(vehicle))
    return RouteCosts(
        speed=vehicle.cruise_speed,
        turn_model=costs_turns(vehicle),
        length=np.concatenate([[0.0], np.cumsum(seg)]),
        turns=np.concatenate([[0.0], np.cumsum(per_vertex)]),
        waypoints=np.concatenate([[0], np.cumsum(route.waypoint)]),
    )


def costs_turns(vehicle: Vehicle) -> tuple[float, bool, str]:
    """What the flight-time estimate's turn seconds depend on: (speed, fixed wing, firmware)."""
    return (vehicle.cruise_speed, vehicle.is_fixed_wing, vehicle.firmware)


def turn_penalty_s(points: Sequence[Sequence[float]], turn_model: tuple[float, bool, str]) -> float:
    """The turn seconds of the flight-time estimate (:func:`mavplan.metrics.flight_time`) over
    the polyline ``points``: :func:`mavplan.metrics.turn_seconds` of each heading change,
    ``turn_model`` being (speed, fixed wing, firmware).

    Examples
    --------
    >>> round(turn_penalty_s([(0, 0, 50), (100, 0, 50), (100, 50, 50)], (5.0, False,
    ...                                                                  "ardupilot")), 2)
    2.24
    """
    angles = turn_angles_deg(np.asarray(points, float).reshape(-1, 3))
    return float(turn_seconds(angles, *turn_model).sum())


def _vertex_turns_s(points: np.ndarray, turn_model: tuple[float, bool, str]) -> np.ndarray:
    """Per vertex, the turn seconds of :func:`turn_penalty_s` charged there (a turn across a
    vertical climb is charged at the climb's foot)."""
    out = np.zeros(len(points))
    if len(points) < 3:
        return out
    d = np.diff(points[:, :2], axis=0)
    moving = np.flatnonzero(np.hypot(d[:, 0], d[:, 1]) > SAME_POINT_M)
    if len(moving) < 2:
        return out
    h = np.arctan2(d[moving, 1], d[moving, 0])
    turn = np.degrees(np.abs((np.diff(h) + np.pi) % (2 * np.pi) - np.pi))
    out[moving[:-1] + 1] = turn_seconds(turn, *turn_model)
    return out


def climb_s(top: float, vehicle: Vehicle) -> float:
    """Take-off climb to ``top`` and the descent from it, seconds (the flight-time estimate's
    :func:`mavplan.metrics.takeoff_s`, the autopilot's sink rate).

    Examples
    --------
    >>> climb_s(30.0, Vehicle(firmware="px4")), climb_s(30.0, Vehicle(firmware="ardupilot"))
    (40.0, 32.0)
    """
    up = takeoff_s(top, vehicle.cruise_speed, vehicle.is_fixed_wing, vehicle.firmware)
    return up + top / vehicle.limits.sink_rate


@dataclass(frozen=True)
class Ends:
    """What the ends of sorties cost, per cut: ``head_s`` / ``head_items``, the flight from
    home to where a sortie resumes at the cut (its transit and lead-in, the turn into the route)
    and its waypoints; ``tail_s`` / ``tail_items``, from where a sortie stops at the cut back
    home (home's waypoint included). ``real``: per cut, whether head and tail come from planned
    transits (else they are lower bounds from straight lines). ``head_top`` / ``tail_top``:
    the highest point of those flights above home once draped (a terrain-following survey;
    else 0)."""

    head_s: np.ndarray
    head_items: np.ndarray
    tail_s: np.ndarray
    tail_items: np.ndarray
    real_head: np.ndarray
    real_tail: np.ndarray
    head_top: np.ndarray
    tail_top: np.ndarray


@dataclass(frozen=True)
class Fixed:
    """What every sortie has: ``items`` (take-off, speed, end action, the home item, a waypoint
    over home when the take-off height is not the survey altitude) and the lowest top of its
    climb, ``top`` (take-off height or survey altitude); :func:`climb_s` of a top h is
    ``climb_s_base + climb_s_per_m · h``."""

    items: int
    top: float
    climb_s_per_m: float
    climb_s_base: float = 0.0


def head_cost(route: Route, costs: RouteCosts, cut: Cut, transit: Sequence[Point3] | None,
              home: Point3) -> tuple[float, int]:  # fmt: skip
    """Seconds and waypoints from ``home`` to the cut's resume vertex: along ``transit`` (None:
    a straight line, without turns: a lower bound) and the cut's lead-in."""
    s = cut.resume
    target = tuple(route.points[s])
    lower = transit is None
    line = _dedup([*(transit or (home, cut.head[0] if cut.head else target)), *cut.head, target])
    seconds = _horizontal(line) / costs.speed
    if not lower and s + 1 < len(route.points):
        seconds += turn_penalty_s([*line, tuple(route.points[s + 1])], costs.turn_model)
    return seconds, len(line) - 2


def tail_cost(route: Route, costs: RouteCosts, cut: Cut, transit: Sequence[Point3] | None,
              home: Point3) -> tuple[float, int]:  # fmt: skip
    """Seconds and waypoints from the cut's stop vertex home: the cut's overshoot, then
    ``transit`` (None: a straight line, a lower bound); home's waypoint included."""
    e = cut.stop
    start = tuple(route.points[e])
    lower = transit is None
    line = _dedup([start, *cut.tail, *(transit or (cut.tail[-1] if cut.tail else start, home))])
    seconds = _horizontal(line) / costs.speed
    if not lower and e >= 1:
        seconds += turn_penalty_s([tuple(route.points[e - 1]), *line], costs.turn_model)
    return seconds, len(line) - 1


@dataclass(frozen=True)
class RouteTable:
    """The route's share of a sortie from cut i to cut j, in terms of the cuts: ``end_s[j] +
    start_s[i]`` seconds (horizontal flight and turns strictly between the two vertices) and
    ``end_items[j] + start_items[i]`` items (waypoints of the vertices, camera on and off per
    sweep flown); ``bound_items[j] <= end_items[j]`` rises with j. ``resume`` / ``stop``: each
    cut's vertices; ``z``: the route's heights, ``flat`` when all are one."""

    resume: np.ndarray
    stop: np.ndarray
    end_s: np.ndarray
    start_s: np.ndarray
    end_items: np.ndarray
    start_items: np.ndarray
    bound_items: np.ndarray
    z: np.ndarray
    flat: bool


def route_table(route: Route, costs: RouteCosts) -> RouteTable:
    """The :class:`RouteTable` of ``route``."""
    cuts = route.cuts
    res = np.array([c.resume for c in cuts[:-1]] + [0])
    stp = np.array([0] + [c.stop for c in cuts[1:]])
    z = route.points[:, 2]
    mark = route.waypoint
    first, last = route.sweeps[:, 0], route.sweeps[:, 1]
    bound = costs.waypoints[stp + 1] + 2 * np.searchsorted(first, stp, "left")
    nxt = np.minimum(res + 1, len(z) - 1)
    return RouteTable(
        resume=res,
        stop=stp,
        end_s=costs.length[stp] / costs.speed + costs.turns[stp],
        start_s=-costs.length[res] / costs.speed - costs.turns[nxt],
        end_items=bound + (~mark[stp]),
        start_items=-costs.waypoints[res] - 2 * np.searchsorted(last, res, "right") + (~mark[res]),
        bound_items=bound,
        z=z,
        flat=bool(np.ptp(z) < SAME_POINT_M) if len(z) else True,
    )


def sortie_costs(table: RouteTable, ends: Ends, fixed: Fixed, i: int,
                 js: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Flight-time estimate (seconds) and items of the sorties from cut ``i`` to each cut of
    ``js`` (ascending, all after i), as their files will count them."""
    seconds = ends.head_s[i] + table.start_s[i] + table.end_s[js] + ends.tail_s[js]
    if table.flat:
        top = np.full(len(js), max(fixed.top, float(table.z.max()) if len(table.z) else 0.0))
    else:
        r = table.resume[i]
        peak = np.maximum.accumulate(table.z[r:table.stop[js[-1]] + 1])[table.stop[js] - r]
        top = np.maximum(peak, fixed.top)
    top = np.maximum(top, np.maximum(ends.head_top[i], ends.tail_top[js]))
    seconds = seconds + fixed.climb_s_base + fixed.climb_s_per_m * top
    items = (fixed.items + ends.head_items[i] + table.start_items[i] + table.end_items[js]
             + ends.tail_items[js])  # fmt: skip
    return seconds, items


def choose_cuts(table: RouteTable, ends: Ends, fixed: Fixed, usable_s: float,
                max_items: float) -> list[tuple[int, int]] | None:  # fmt: skip
    """The sorties (i, j: from cut i to cut j) that cover the route with the fewest sorties,
    then the least total flight time, each within ``usable_s`` and ``max_items``; None if some
    stretch fits no sortie. Dynamic programming over the cuts in route order
    (:func:`sortie_costs`); the search for each i stops at the first j whose route share alone
    breaks a limit (the shares only grow with j)."""
    m = len(table.resume) - 1
    best = np.full(m + 1, math.inf)
    best[0] = 0.0
    prev = np.full(m + 1, -1)
    least_climb = fixed.climb_s_base + fixed.climb_s_per_m * fixed.top
    for i in range(m):
        if not math.isfinite(best[i]):
            continue
        room_s = usable_s - ends.head_s[i] - table.start_s[i] - least_climb
        room_n = max_items - fixed.items - ends.head_items[i] - table.start_items[i]
        hi = min(int(np.searchsorted(table.end_s, room_s + 1e-9, "right")),
                 int(np.searchsorted(table.bound_items, room_n, "right")), m + 1)  # fmt: skip
        js = np.arange(i + 1, hi)
        if not len(js):
            continue
        seconds, items = sortie_costs(table, ends, fixed, i, js)
        value = best[i] + COUNT_WEIGHT_S + seconds
        better = (seconds <= usable_s + 1e-9) & (items <= max_items) & (value < best[js] - 1e-9)
        best[js[better]] = value[better]
        prev[js[better]] = i
    if not math.isfinite(best[m]):
        return None
    out = []
    j = m
    while j > 0:
        out.append((int(prev[j]), j))
        j = int(prev[j])
    return out[::-1]


def _dedup(points: Sequence[Sequence[float]]) -> list[Point3]:
    return list(without_repeats([(float(p[0]), float(p[1]), float(p[2])) for p in points],
                                tol=SAME_POINT_M))


def _horizontal(points: Sequence[Point3]) -> float:
    return sum(math.hypot(q[0] - p[0], q[1] - p[1]) for p, q in zip(points, points[1:]))


def plan_sorties(
    problem: Problem,
    plan: Plan,
    frame: LocalFrame,
    mission: Mission,
    limits: SortieLimits,
    *,
    home_alt_amsl: float = 0.0,
    end_action: EndAction = "rtl",
    terrain: SortieTerrain | None = None,
    with_fence: bool = True,
) -> list[Sortie]:
    """``plan`` (its ``mission`` built by :func:`~mavplan.mission.builder.build_mission`) as
    sorties within ``limits`` (module docstring); the plan itself as one sortie when it fits.

    Parameters
    ----------
    problem : the planned problem (home, vehicle, obstacles: the transits fly round them).
    plan, frame, mission : the survey's plan, ENU frame and mission (with ``terrain``: the plan
        in height above ground, the mission of the draped survey).
    limits : the endurance, reserve and item limit (:class:`SortieLimits`).
    home_alt_amsl, end_action : as for ``build_mission``.
    terrain : for a terrain-following survey, the terrain stage each sortie goes through
        before it is built (module docstring); None on flat ground.

    Returns
    -------
    The sorties in flight order: together they fly every sweep of ``plan``, each photo position
    at least once.

    Raises
    ------
    InputError : limits no sortie can keep (an endurance shorter than the flight to the farthest
        part of the survey and back, an item limit below what one sortie needs).

    Examples
    --------
    >>> from shapely.geometry import box
    >>> from mavplan.camera import footprint_imaging
    >>> from mavplan.geodesy import LocalFrame
    >>> from mavplan.planners import get_planner
    >>> problem = Problem(box(0, 0, 600, 400), (), (-20.0, -20.0), footprint_imaging(40, 30, 60),
    ...                   Vehicle())
    >>> plan = get_planner("mavplan").plan(problem)
    >>> frame = LocalFrame(60.17, 24.94, 0.0)
    >>> mission = build_mission(plan, frame, problem.vehicle)
    >>> round(summarize(mission).flight_time_s / 60, 1)
    24.5
    >>> sorties = plan_sorties(problem, plan, frame, mission, SortieLimits(600.0, 0.2))
    >>> [(round(s.flight_time_s / 60, 1), s.items) for s in sorties]
    [(6.0, 12), (6.5, 12), (7.8, 16), (8.0, 16), (7.9, 12)]
    """
    check_limits(limits)
    whole = summarize(mission)
    if (whole.flight_time_s <= limits.usable_s
            and len(mission.items) <= limits.mission_items):  # fmt: skip
        return [Sortie(plan, mission, whole.flight_time_s, len(mission.items) + limits.home_items)]
    vehicle = problem.vehicle
    route = survey_route(plan, fixed_wing_run(problem) if vehicle.is_fixed_wing else 0.0,
                         cut_step(plan.trigger_distance, vehicle.cruise_speed))
    costs = route_costs(route, vehicle)
    table = route_table(route, costs)
    takeoff = vehicle.takeoff_altitude or plan.altitude
    fixed = Fixed(3 + limits.home_items + (takeoff != plan.altitude), max(takeoff, plan.altitude),
                  climb_s(1.0, vehicle) - climb_s(0.0, vehicle), climb_s(0.0, vehicle))
    transits = Transits(problem, free_space(extract_free_space(problem).flyable))
    if terrain is not None:  # climbs to the route's highest point above home once draped
        pts = route.points
        z = pts[:, 2] + terrain.rise(pts[:, 0], pts[:, 1])
        z[1:] = np.maximum(z[1:], draped_rise(terrain, pts))  # each vertex: its way in too
        table = replace(table, z=z, flat=False)

    def build(room: tuple[float, float]) -> list[Sortie]:
        picked = _pick(route, costs, table, fixed, transits, room, limits, terrain)
        return [build_sortie(problem, plan, frame, route, transits, (i, j), limits,
                             home_alt_amsl=home_alt_amsl, end_action=end_action, terrain=terrain,
                             with_fence=with_fence)
                for i, j in picked]  # fmt: skip

    return fitted(build, limits, FIT_TRIES if terrain is None else DRAPED_FIT_TRIES)


def fitted(build, limits: SortieLimits, tries: int) -> list[Sortie]:
    """The sorties ``build(room)`` cuts within ``room`` (seconds, items for the model), made
    to fit ``limits`` by their files' own figures: the room is first ``limits``' own, and
    tightened by what the worst sortie misses until all fit; then the room between the last
    that missed and the first that fit is bisected (a sortie over one hill should not cost the
    others their room) and the best that fit kept (fewest sorties, then least total time).

    Examples
    --------
    >>> def build(room):  # sorties that miss by 2 s and 3 items of the room they were given
    ...     return [Sortie(None, None, room[0] + 2, int(room[1]) + 3)]
    >>> s = fitted(build, SortieLimits(endurance_s=100.0, reserve=0.0, max_items=20), 5)
    >>> s[0].flight_time_s <= 100, s[0].items
    (True, 20)
    """
    full = (limits.usable_s, limits.mission_items)
    cut = (0.0, 0)  # how much the room is tightened from the full limits
    ok = fail = best = None
    for _ in range(tries):
        sorties = build((full[0] - cut[0], full[1] - cut[1]))
        over_s = max(s.flight_time_s for s in sorties) - limits.usable_s
        over_n = max(s.items for s in sorties) - (limits.max_items or math.inf)
        if over_s <= 1e-6 and over_n <= 0:
            if best is None or _better(sorties, best):
                best = sorties
            if fail is None:
                return best
            ok = cut
        else:
            fail = cut
        if ok is None:
            cut = (cut[0] + (max(0.0, over_s) + 0.01 if over_s > 1e-6 else 0.0),
                   cut[1] + (int(over_n) if over_n > 0 else 0))  # fmt: skip
            continue
        if ok[0] - fail[0] < 1.0 and ok[1] - fail[1] <= 1:
            return best
        cut = ((ok[0] + fail[0]) / 2, (ok[1] + fail[1]) // 2)
    if best is not None:
        return best
    raise PlanningError("could not cut the survey into sorties that fit; this is a mavplan bug: "
                        "please report it with the input files and options")


def _better(a: list[Sortie], b: list[Sortie]) -> bool:
    """Fewer sorties, then less flight time in all."""
    return (len(a), sum(s.flight_time_s for s in a)) < (len(b), sum(s.flight_time_s for s in b))


class Transits:
    """The planned transits between home and points of the route, planned once each: shortest
    connections through the flight space at survey altitude (:func:`connect`), corners merged as
    the planner merges them (multirotor); the way back is the way out reversed. A point in a
    pocket flown into over the roofs (``space`` is the flight space with the pockets,
    ``FreeSpaceModel.flyable``) is joined by the waypoint graph's connection, which climbs."""

    def __init__(self, problem: Problem, space: FreeSpace) -> None:
        self.problem = problem
        self.space = space
        self.home = problem.start
        self.routes: dict[Point3, tuple[Point3, ...]] = {}
        self._context: GraphContext | None = None

    def known(self, p: Sequence[float]) -> tuple[Point3, ...] | None:
        """The planned transit from home to ``p``, or None."""
        return self.routes.get(_p3(p))

    def plan(self, points: Sequence[Sequence[float]]) -> None:
        """Plan the transits from home to ``points`` (in one batch of corner merges)."""
        todo = list(dict.fromkeys(_p3(p) for p in points if _p3(p) not in self.routes))
        if not todo:
            return
        z = self.problem.altitude
        home = self.problem.home
        over = [p for p in todo if self._over_roofs(p)]
        todo = [p for p in todo if p not in over]
        found = []
        for p in todo:
            corners = connect(self.space, home, p[:2])
            found.append(tuple((float(x), float(y), float(z)) for x, y in corners))
        if not self.problem.vehicle.is_fixed_wing:
            found = merged_routes(self.problem, found, self.space)
        for p, route in zip(todo, found):
            self.routes[p] = (self.home, *route[1:-1], p)
        for p in over:
            route = plan_connection(self._graph(), (*home, z), (p[0], p[1], z)).points
            self.routes[p] = (self.home, *route[1:-1], p)

    def _over_roofs(self, p: Point3) -> bool:
        """Whether ``p`` lies in another part of the flight space than home (a pocket)."""
        return len(polygons_of(self.space.region)) > 1 and apart(self._graph(), self.problem.home,
                                                                 p[:2])  # fmt: skip

    def _graph(self) -> GraphContext:
        if self._context is None:
            model = extract_free_space(self.problem).with_pockets()
            self._context = graph_context(self.problem, self.space,
                                          clearance_obstacles(self.problem), model=model)
        return self._context


def _p3(p: Sequence[float]) -> Point3:
    return (float(p[0]), float(p[1]), float(p[2]))


def _resume_point(route: Route, cut: Cut) -> Point3:
    return cut.head[0] if cut.head else _p3(route.points[cut.resume])


def _stop_point(route: Route, cut: Cut) -> Point3:
    return cut.tail[-1] if cut.tail else _p3(route.points[cut.stop])


def _ends(route: Route, costs: RouteCosts, transits: Transits, ends: Ends | None = None,
          terrain: SortieTerrain | None = None) -> Ends:  # fmt: skip
    """Head and tail costs per cut from the transits planned so far (else lower bounds);
    given the ``ends`` of an earlier call, only the cuts whose transits were lower bounds there
    are looked at again. With ``terrain``, the transits' highest points once draped too."""
    m = len(route.cuts)
    first = ends is None
    if ends is None:
        ends = Ends(np.zeros(m), np.zeros(m, int), np.zeros(m), np.zeros(m, int),
                    np.array([c.resume < 0 for c in route.cuts]),
                    np.array([c.stop < 0 for c in route.cuts]),
                    np.zeros(m), np.zeros(m))  # fmt: skip
    home = transits.home
    for k in np.flatnonzero(~(ends.real_head & ends.real_tail)):
        cut = route.cuts[k]
        if not ends.real_head[k]:
            p = _resume_point(route, cut)
            out = transits.known(p)
            if first or out is not None:
                ends.head_s[k], ends.head_items[k] = head_cost(route, costs, cut, out, home)
                ends.real_head[k] = out is not None
                if terrain is not None:
                    ends.head_top[k] = draped_top(terrain, out or (home, p))
        if not ends.real_tail[k]:
            p = _stop_point(route, cut)
            back = transits.known(p)
            if first or back is not None:
                ends.tail_s[k], ends.tail_items[k] = tail_cost(route, costs, cut,
                                                               back and back[::-1], home)
                ends.real_tail[k] = back is not None
                if terrain is not None:
                    ends.tail_top[k] = draped_top(terrain, back or (home, p))
    return ends


def draped_rise(terrain: SortieTerrain, points: np.ndarray) -> np.ndarray:
    """Per segment of the polyline ``points`` (n, 3: ENU, z above the ground), its highest
    point above home once draped: z + the ground's rise over home's, sampled every
    :data:`RISE_STEP_M` metres (n − 1 values).

    Examples
    --------
    >>> class Ramp:  # ground rising 1 m per metre east, home's at 0
    ...     def rise(self, x, y):
    ...         return np.asarray(x, float)
    >>> draped_rise(Ramp(), np.array([[0.0, 0, 60], [20.0, 0, 60], [20.0, 30, 60]])).tolist()
    [80.0, 80.0]
    """
    pts = np.asarray(points, float).reshape(-1, 3)
    if len(pts) < 2:
        return np.zeros(0)
    d = np.hypot(*np.diff(pts[:, :2], axis=0).T)
    counts = np.maximum(1, np.ceil(d / RISE_STEP_M)).astype(int) + 1
    seg = np.repeat(np.arange(len(d)), counts)
    t = (np.arange(len(seg)) - np.repeat(np.cumsum(counts) - counts, counts)) / (counts[seg] - 1)
    xyz = pts[seg] + (pts[seg + 1] - pts[seg]) * t[:, None]
    z = xyz[:, 2] + np.asarray(terrain.rise(xyz[:, 0], xyz[:, 1]), float)
    out = np.full(len(d), -np.inf)
    np.maximum.at(out, seg, z)
    return out


def draped_top(terrain: SortieTerrain, points: Sequence[Sequence[float]]) -> float:
    """The highest point above home of the polyline ``points`` once draped (0 for a point)."""
    rise = draped_rise(terrain, np.asarray(points, float))
    return float(rise.max()) if len(rise) else 0.0


def _pick(route: Route, costs: RouteCosts, table: RouteTable, fixed: Fixed, transits: Transits,
          room: tuple[float, float], limits: SortieLimits,
          terrain: SortieTerrain | None = None) -> list[tuple[int, int]]:  # fmt: skip
    """:func:`choose_cuts` within ``room`` (seconds, items) with lazily planned transits
    (module docstring)."""
    ends = None
    for _ in range(LAZY_ROUNDS):
        ends = _ends(route, costs, transits, ends, terrain)
        picked = choose_cuts(table, ends, fixed, *room)
        if picked is None:
            raise _no_fit(table, ends, fixed, limits, room)
        need = [_resume_point(route, route.cuts[i]) for i, _ in picked if not ends.real_head[i]]
        need += [_stop_point(route, route.cuts[j]) for _, j in picked if not ends.real_tail[j]]
        if not need:
            return picked
        transits.plan(need)
    # Still picking cuts whose transits are unplanned: plan every cut's and choose among them.
    transits.plan([_resume_point(route, c) for c in route.cuts if c.resume >= 0]
                  + [_stop_point(route, c) for c in route.cuts if c.stop >= 0])  # fmt: skip
    ends = _ends(route, costs, transits, ends, terrain)
    picked = choose_cuts(table, ends, fixed, *room)
    if picked is None:
        raise _no_fit(table, ends, fixed, limits, room)
    return picked


def _no_fit(table: RouteTable, ends: Ends, fixed: Fixed, limits: SortieLimits,
            room: tuple[float, float]) -> InputError:  # fmt: skip
    """The error for limits that leave some stretch of the route without a sortie: the one of
    the shortest sorties (from one cut to the next) that breaks a limit by the most. ``room``:
    the limits the model was held to (tighter than ``limits`` by what built sorties missed)."""
    m = len(table.resume) - 1
    seconds, items = np.zeros(m), np.zeros(m)
    for i in range(m):
        s, n = sortie_costs(table, ends, fixed, i, np.array([i + 1]))
        seconds[i], items[i] = s[0], n[0]
    # The model's seconds and items, plus what the built sorties showed it misses.
    seconds += limits.usable_s - room[0]
    items += limits.mission_items - room[1] if math.isfinite(room[1]) else 0
    if seconds.max() > limits.usable_s:
        need = seconds.max() / 60
        end = limits.endurance_s / 60 if limits.endurance_s else math.inf
        return InputError(
            f"--endurance {end:g} min leaves {limits.usable_s / 60:.1f} min per sortie with the "
            f"{limits.reserve * 100:g} % reserve, but the flight from home to the farthest part "
            f"of the survey and back takes {math.ceil(need * 10) / 10:.1f} min; raise --endurance "
            f"to at least "
            f"{math.ceil(10 * need / (1 - limits.reserve)) / 10:g} min or lower --reserve")
    need_n = int(items.max())
    home = " and the home item" if limits.home_items else ""
    return InputError(
        f"--max-items {limits.max_items} is too few: a sortie here needs at least {need_n} items "
        f"(take-off, speed, the transit's waypoints, a sweep with its camera on and off, the "
        f"return{home}); raise --max-items to {need_n} or more")


def build_sortie(problem: Problem, plan: Plan, frame: LocalFrame, route: Route,
                 transits: Transits, cuts: tuple[int, int], limits: SortieLimits, *,
                 home_alt_amsl: float = 0.0, end_action: EndAction = "rtl",
                 terrain: SortieTerrain | None = None,
                 with_fence: bool = True) -> Sortie:  # fmt: skip
    """The sortie from cut ``cuts[0]`` to cut ``cuts[1]`` of ``route``: transit from home, the
    lead-in where it resumes inside a fixed-wing sweep, the route between, the overshoot where
    it stops inside one, transit home; checked against the clearance rule, then (with
    ``terrain``) draped on the ground, and built as ``plan``'s mission is."""
    ci, cj = route.cuts[cuts[0]], route.cuts[cuts[1]]
    p_in, p_out = _resume_point(route, ci), _stop_point(route, cj)
    transits.plan([p_in, p_out])
    legs = [Leg(transits.known(p_in) or (problem.start, p_in), "connection")]
    if ci.head:
        legs.append(Leg((ci.head[0], _p3(route.points[ci.resume])), "lead_in"))
    legs += route_legs(route, ci.resume, cj.stop)
    if cj.tail:
        legs.append(Leg((_p3(route.points[cj.stop]), cj.tail[0]), "overshoot"))
    legs.append(Leg((transits.known(p_out) or (problem.start, p_out))[::-1], "connection"))
    # A sortie flies from home on its own transit: no launch heading of its own (not planned).
    sortie = replace(plan, legs=tuple(legs), timings={}, launch_heading_deg=None).retriggered()
    check_clearance(problem, sortie)
    report = None
    if terrain is not None:
        sortie, report = terrain.drape(sortie)
    mission = build_mission(sortie, frame, problem.vehicle, home_alt_amsl=home_alt_amsl,
                            end_action=end_action, with_fence=with_fence)  # fmt: skip
    figures = summarize(mission)
    return Sortie(sortie, mission, figures.flight_time_s, len(mission.items) + limits.home_items,
                  report)  # fmt: skip


def route_legs(route: Route, start: int, stop: int) -> list[Leg]:
    """The legs of ``route`` from vertex ``start`` to ``stop``: one per plan leg (or the part of
    it in the range), the points inserted at cuts left out but at the two ends."""
    legs = []
    k = start
    while k < stop:
        g = k
        while g + 1 < stop and route.leg_ids[g + 1] == route.leg_ids[k]:
            g += 1
        verts = [v for v in range(k, g + 2) if v in (k, g + 1) or route.waypoint[v]]
        legs.append(Leg(tuple(_p3(route.points[v]) for v in verts), route.kinds[k]))
        k = g + 1
    return legs


def check_clearance(problem: Problem, plan: Plan) -> None:
    """Raise :class:`PlanningError` if ``plan``'s path runs inside an obstacle's D_safe zone
    (the planner's clearance check, :func:`mavplan.planning.clearance.path_violations`)."""
    obstacles = problem_obstacles(problem)
    points = [plan.start, *(p for leg in plan.legs for p in leg.points)]
    if not obstacles or len(points) < 2:
        return
    check_planned_clear(obstacle_set(obstacles, problem.vehicle.d_safe), obstacles, points,
                        "a sortie")

