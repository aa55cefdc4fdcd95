"""A survey shared among several vehicles flying at once from the same home.

The sorties of :mod:`mavplan.mission.sorties` are shared out so that the last vehicle lands as
early as possible (least makespan; each vehicle flies its sorties one after the other, battery
changes not counted). When there are fewer sorties than vehicles, the route is cut into at most
that many sorties with the shortest longest one instead, one per vehicle.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

from ..errors import InputError
from ..geodesy import LocalFrame
from ..model import Plan
from ..planning.problem import Problem
from .builder import EndAction
from .items import Mission
from .sorties import Sortie, SortieLimits, SortieTerrain, plan_sorties

# The bisection for the shortest longest sortie stops this close to it (share of its length).
BISECTION_SHARE = 0.005
# Sorties up to this many are shared among vehicles by an exact search; more by LPT.
EXACT_ASSIGNMENT_MAX = 14


def assign_sorties(times: Sequence[float], vehicles: int) -> list[list[int]]:
    """The sorties (their flight times ``times``) shared among ``vehicles`` flying at once, so
    that the last one lands as early as possible (least makespan: each vehicle flies its sorties
    one after the other). Exact (branch and bound from the LPT schedule) up to
    :data:`EXACT_ASSIGNMENT_MAX` sorties, else LPT (longest first to the least loaded, at most
    4/3 of the optimum). Each vehicle's sorties are in route order.

    Parameters
    ----------
    times : each sortie's flight time.
    vehicles : how many vehicles fly (≥ 1).

    Returns
    -------
    Per vehicle, the indices of its sorties (a vehicle may get none).

    Examples
    --------
    >>> assign_sorties([10, 8, 7, 6, 5], 2)
    [[0, 1], [2, 3, 4]]
    """
    n = len(times)
    order = sorted(range(n), key=lambda k: -times[k])
    load = [0.0] * vehicles
    best = [0] * n
    for k in order:  # LPT: the start, and the bound the exact search must beat
        v = min(range(vehicles), key=lambda u: (load[u], u))
        best[k] = v
        load[v] += times[k]
    best_span = max(load) if n else 0.0
    if 1 < vehicles and n <= EXACT_ASSIGNMENT_MAX:
        best, best_span = _exact_assignment(times, vehicles, order, best, best_span)
    out: list[list[int]] = [[] for _ in range(vehicles)]
    for k in range(n):
        out[best[k]].append(k)
    return out


def _exact_assignment(times, vehicles, order, best, best_span):
    """Branch and bound over the vehicles of each sortie, longest first; vehicles with equal
    loads are interchangeable, so only the first of them is tried."""
    load = [0.0] * vehicles
    pick = [0] * len(times)
    found = [list(best), best_span]
    lower = max(max(times, default=0.0), sum(times) / vehicles)

    def search(depth: int) -> bool:
        if depth == len(order):
            span = max(load)
            if span < found[1] - 1e-9:
                found[0], found[1] = list(pick), span
            return found[1] <= lower + 1e-9
        k = order[depth]
        tried = set()
        for v in range(vehicles):
            if load[v] in tried or load[v] + times[k] >= found[1] - 1e-9:
                continue
            tried.add(load[v])
            load[v] += times[k]
            pick[k] = v
            if search(depth + 1):
                return True
            load[v] -= times[k]
        return False

    search(0)
    return found[0], found[1]


def plan_fleet(
    problem: Problem,
    plan: Plan,
    frame: LocalFrame,
    mission: Mission,
    limits: SortieLimits,
    vehicles: int,
    *,
    home_alt_amsl: float = 0.0,
    end_action: EndAction = "rtl",
    terrain: SortieTerrain | None = None,
) -> list[list[Sortie]]:
    """``plan`` flown by ``vehicles`` vehicles at once from the same home, each within
    ``limits``: per vehicle its sorties, in flight order, so that the last one lands as early
    as possible.

    The sorties are :func:`plan_sorties`'; when they are fewer than the vehicles, the route is
    instead cut into at most ``vehicles`` sorties with the shortest longest one (a bisection
    over the time limit of :func:`.sorties.choose_cuts`), one per vehicle. They are shared out by
    :func:`assign_sorties`. Vehicles flying at the same time are not kept apart from each
    other: give them different altitudes or times where their paths cross. ``terrain``: as for
    :func:`plan_sorties` (a terrain-following survey).

    Examples
    --------
    >>> from shapely.geometry import box
    >>> from mavplan.camera import footprint_imaging
    >>> from mavplan.mission.builder import build_mission
    >>> from mavplan.model import Vehicle
    >>> from mavplan.planners import get_planner
    >>> problem = Problem(box(0, 0, 600, 400), (), (-20.0, -20.0), footprint_imaging(40, 30, 60),
    ...                   Vehicle())
    >>> plan = get_planner("mavplan").plan(problem)
    >>> frame = LocalFrame(60.17, 24.94, 0.0)
    >>> fleet = plan_fleet(problem, plan, frame, build_mission(plan, frame, problem.vehicle),
    ...                    SortieLimits(), 3)
    >>> [len(f) for f in fleet]
    [1, 1, 1]
    """
    if vehicles < 1:
        raise InputError(f"--vehicles must be a positive whole number, got {vehicles}")
    sorties = plan_sorties(problem, plan, frame, mission, limits, home_alt_amsl=home_alt_amsl,
                           end_action=end_action, terrain=terrain)  # fmt: skip
    if 1 < len(sorties) < vehicles or (len(sorties) == 1 and vehicles > 1):
        sorties = _shortest_longest(problem, plan, frame, mission, limits, vehicles,
                                    sorties, home_alt_amsl, end_action, terrain)  # fmt: skip
    shares = assign_sorties([s.flight_time_s for s in sorties], vehicles)
    return [[sorties[k] for k in share] for share in shares]


def _shortest_longest(problem, plan, frame, mission, limits, vehicles, sorties, home_alt_amsl,
                      end_action, terrain=None) -> list[Sortie]:  # fmt: skip
    """At most ``vehicles`` sorties within ``limits`` whose longest is shortest: the least time
    limit (to 0.5 %) under which :func:`.sorties.plan_sorties` needs no more sorties."""
    hi = max(s.flight_time_s for s in sorties)
    lo = 0.0
    best = sorties
    while hi - lo > max(1.0, BISECTION_SHARE * hi):
        mid = (lo + hi) / 2
        try:
            cut = plan_sorties(problem, plan, frame, mission,
                               replace(limits, endurance_s=mid, reserve=0.0),
                               home_alt_amsl=home_alt_amsl, end_action=end_action,
                               terrain=terrain)  # fmt: skip
        except InputError:
            cut = None
        if cut is not None and len(cut) <= vehicles:
            best, hi = cut, max(s.flight_time_s for s in cut)
        else:
            lo = mid
    return best
