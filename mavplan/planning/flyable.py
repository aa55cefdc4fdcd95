"""A fixed wing's path re-planned until it is flyable as flown (issue 15, item 2).

The path is planned as a polyline (:func:`.path_search.build_path`); a fixed wing flies it with
turns of its turn radius started at the turn-anticipation distance (:mod:`.flown`), and most of
the flown track's breaches of D_safe are the turns at sweep ends next to walls: a sweep runs up
to the D_safe zone, and the turn out of it (overshoot, then an arc of the turn radius) needs room
the sweep end does not leave. :func:`flyable_path` checks the path as flown
(:func:`.turns.breach_points`) and, round by round, pulls back the sweep ends whose turns breach
it (first flying the sweep the other way round: its turns change side), re-planning the
connections; a sweep pulled back to less than :data:`MIN_SWEEP_RADII` turn radii, or with an end
pulled back :data:`MAX_PULL_RADII` turn radii and still breaching, is dropped (its ground is left
dark, which the coverage figures show). What is still unflyable after :data:`ROUNDS` rounds is
returned, for the plan to report.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..model import Leg, Point3
from .problem import Problem
from .turns import breach_points, flown_breaches
from .waypoint_graph.base import Connections

XY = tuple[float, float]

# Rounds of checking and pulling back; each pulls a breaching sweep end back by STEP_RADII turn
# radii, so a sweep end can retreat ROUNDS · STEP_RADII turn radii before its sweep is dropped.
ROUNDS = 40
STEP_RADII = 0.5
# A sweep shorter than this many turn radii is dropped: its photos are not worth a turn that
# cannot be flown.
MIN_SWEEP_RADII = 0.5
# A sweep end pulled back more than this many turn radii in all, and still breaching, is not
# breaching for want of room at its turn: its sweep is dropped.
MAX_PULL_RADII = 3.0
# A breach within this many turn radii of a sweep end belongs to the turn at that end.
NEAR_END_RADII = 3.0


@dataclass(frozen=True)
class FlyablePath:
    """The re-planned path: its ``legs``, the ``sweeps`` they fly (first → second point, in
    flight order), how many sweeps were ``dropped``, and the connections still unflyable with
    where their flown track breaks the rule (``breaches``: leg index → (n, 2) points)."""

    legs: tuple[Leg, ...]
    sweeps: list[tuple[XY, XY]]
    dropped: int
    breaches: dict[int, np.ndarray]


def flyable_path(
    problem: Problem,
    sweeps: Sequence[tuple[XY, XY]],
    build: Callable[[list[tuple[XY, XY]]], tuple[Leg, ...]],
    rounds: int = ROUNDS,
    cover: Callable[[list[tuple[XY, XY]]], float] | None = None,
    budget: float = 0.0,
) -> FlyablePath:
    """``build(sweeps)`` (the legs from home through the sweeps back home), re-planned with
    sweep ends pulled back until no connection's flown track breaks the clearance rule, or
    ``rounds`` rounds are done (see the module docstring).

    Parameters
    ----------
    problem : the planning problem (its vehicle a fixed wing; a multirotor's path is returned
        as built).
    sweeps : the sweeps in flight order.
    build : plans the legs through a list of sweeps.
    rounds : rounds of re-planning at most.
    cover : the ground (m²) a list of sweeps images; with it, a sweep end is pulled back (or
        its sweep dropped) only while the ground given up in all stays within ``budget`` m²,
        and an end that would cost more is left where it is, its breach reported.

    Returns
    -------
    FlyablePath

    Examples
    --------
    >>> build = lambda s: build_path(problem, s, space)  # doctest: +SKIP
    >>> flyable_path(problem, ordered, build).breaches  # doctest: +SKIP
    {}
    """
    current = [((float(a[0]), float(a[1])), (float(b[0]), float(b[1]))) for a, b in sweeps]
    legs = build(current)
    if not problem.vehicle.is_fixed_wing:
        return FlyablePath(legs, current, 0, {})
    radius = problem.vehicle.turn_radius
    dropped = 0
    turned: set[tuple[XY, XY]] = set()  # sweeps already flown the other way round
    pulled: dict[XY, float] = {}  # how far each sweep end (by its position now) was pulled back
    bad = breach_points(problem, legs)
    frozen: set[XY] = set()  # sweep ends whose pulling back would cost more ground than is left
    left = budget  # ground (m²) the re-planning may still give up
    best = (_zone_metres(problem, legs), legs, current, 0, bad)
    for _ in range(rounds):
        if not bad:
            break
        ends = _breaching_ends(legs, bad, radius)
        before = list(current)
        current, ends = _turned_round(current, ends, turned)
        ends = {(i, e) for i, e in ends if current[i][e] not in frozen}
        if cover is None:
            current, gone = _pulled_back(current, ends, STEP_RADII * radius,
                                         MIN_SWEEP_RADII * radius, pulled, MAX_PULL_RADII * radius)
        else:
            current, gone, left = _pulled_back_within(current, ends, radius, pulled, cover,
                                                      left, frozen)  # fmt: skip
        if current == before:
            break
        dropped += gone
        legs = build(current)
        bad = breach_points(problem, legs)
        metres = _zone_metres(problem, legs)
        if metres <= best[0]:
            best = (metres, legs, current, dropped, bad)
    # A sweep turned round can take another turn into a zone: the round that left the fewest
    # metres within D_safe is kept.
    _, legs, current, dropped, bad = best
    return FlyablePath(legs, current, dropped, bad)


def flyable_or_dropped(
    problem: Problem,
    replanned: FlyablePath,
    build: Callable[[list[tuple[XY, XY]]], tuple[Leg, ...]],
    cover: Callable[[list[tuple[XY, XY]]], float],
) -> FlyablePath:
    """``replanned`` (a :func:`flyable_path` within its budget) made flyable whatever the
    ground it costs: re-planned again with no budget (:func:`flyable_path`), then, round by
    round, of the two sweeps beside each connection still unflyable, the one that images less
    ground (``cover`` of it alone) dropped, until no connection is unflyable. A fixed wing's
    plan never ships with a flown track that breaks the rule; the ground this leaves dark is
    what the plan's coverage and its warning say (with no sweep left, the caller fails).

    Parameters
    ----------
    problem : the planning problem (a fixed wing).
    replanned : the path re-planned within the budget.
    build : plans the legs through a list of sweeps.
    cover : the ground (m²) a list of sweeps images.

    Returns
    -------
    FlyablePath, with no ``breaches`` (or no sweeps).

    Examples
    --------
    >>> flyable_or_dropped(problem, replanned, build, cover).breaches  # doctest: +SKIP
    {}
    """
    if not replanned.breaches:
        return replanned
    again = flyable_path(problem, replanned.sweeps, build)
    legs, current = again.legs, list(again.sweeps)
    dropped, bad = replanned.dropped + again.dropped, again.breaches
    sweep_at = [k for k, leg in enumerate(legs) if leg.kind == "sweep"]
    while bad and current:
        drop = set()
        for k in bad:
            before = sum(1 for j in sweep_at if j < k)  # sweeps flown before connection k
            beside = [i for i in (before - 1, before) if 0 <= i < len(current)]
            drop.add(min(beside, key=lambda i: cover([current[i]])))
        current = [s for i, s in enumerate(current) if i not in drop]
        dropped += len(drop)
        legs = build(current)
        sweep_at = [k for k, leg in enumerate(legs) if leg.kind == "sweep"]
        bad = breach_points(problem, legs)
    return FlyablePath(legs, current, dropped, bad)


# Sweep ends are pulled back in steps of this many metres, up to MAX_PULL_RADII turn radii,
# until the aircraft has room to turn there (with_turn_room).
ROOM_STEP_M = 5.0


def with_turn_room(
    problem: Problem, room: Callable[[np.ndarray], np.ndarray], sweeps: Sequence[tuple[XY, XY]]
) -> tuple[list[tuple[XY, XY]], int]:
    """``sweeps`` with each end pulled back (in :data:`ROOM_STEP_M` steps, up to
    :data:`MAX_PULL_RADII` turn radii) until the fixed wing has room to turn out of it (its
    end) or into it (its start, the turn flown the other way): ``room`` (poses (n, 3): x, y,
    heading → (n,) bool, :func:`.waypoint_graph.dubins.turn_room`). A sweep end against a wall
    has none: every turn out of it enters the wall's D_safe zone, whatever the connection.
    Sweeps left shorter than :data:`MIN_SWEEP_RADII` turn radii, or with an end that has no
    room within the pull, are dropped. Returns the sweeps and how many were dropped.

    Examples
    --------
    >>> with_turn_room(problem, lambda p: np.ones(len(p), bool), sweeps)[1]  # doctest: +SKIP
    0
    """
    radius = problem.vehicle.turn_radius
    pulls = np.arange(0.0, MAX_PULL_RADII * radius + 1e-9, ROOM_STEP_M)
    out: list[tuple[XY, XY]] = []
    for a, b in sweeps:
        length = math.dist(a, b)
        if length <= 0:
            out.append((a, b))
            continue
        u = np.subtract(b, a) / length
        h = math.atan2(u[1], u[0])
        # the end flown on along h, the start flown backwards (the turn into it, reversed)
        ends = np.array(b) - pulls[:, None] * u, np.array(a) + pulls[:, None] * u
        free = [room(np.column_stack([e, np.full(len(pulls), hh)]))
                for e, hh in ((ends[0], h), (ends[1], h + math.pi))]  # fmt: skip
        if not free[0].any() or not free[1].any():
            continue
        cut_b, cut_a = pulls[int(np.argmax(free[0]))], pulls[int(np.argmax(free[1]))]
        if length - cut_a - cut_b < MIN_SWEEP_RADII * radius:
            continue
        a2 = (float(a[0] + cut_a * u[0]), float(a[1] + cut_a * u[1]))
        b2 = (float(b[0] - cut_b * u[0]), float(b[1] - cut_b * u[1]))
        out.append((a2, b2))
    return out, len(sweeps) - len(out)


def _zone_metres(problem: Problem, legs: Sequence[Leg]) -> float:
    """Metres of the flown track within D_safe of the obstacles (:func:`.turns.flown_breaches`)."""
    return flown_breaches(problem, legs, problem.vehicle.d_safe)[0]


def remembered(connections: Connections) -> Connections:
    """``connections`` with the routes they planned kept, keyed by (from, to, headings): the
    rounds of :func:`flyable_path` re-plan only the connections whose ends moved. The memo is
    this value's own (made for one planning run), not hidden state of ``connections``."""
    return _Remembered(connections)


@dataclass(eq=False)
class _Remembered:
    """A memo of planned routes: mutable by design, so not frozen."""

    inner: Connections
    routes: dict = field(default_factory=dict)

    def prepare(self, pairs: Sequence[tuple[XY, XY]]) -> Callable[..., tuple]:
        connect = self.inner.prepare(pairs)

        def connector(a: Point3, b: Point3, headings=None) -> tuple:
            key = (tuple(a), tuple(b), headings)
            if key not in self.routes:
                self.routes[key] = tuple(connect(a, b, headings=headings))
            return self.routes[key]

        return connector


def _breaching_ends(
    legs: Sequence[Leg], bad: dict[int, np.ndarray], radius: float
) -> set[tuple[int, int]]:
    """(sweep index, 0: its start / 1: its end) of the sweep ends whose turns take the flown
    track of a connection in ``bad`` out of the rule: the ends near its breaches, or both ends
    beside it when the breaches are in the connection's own bends."""
    sweep_at = [k for k, leg in enumerate(legs) if leg.kind == "sweep"]
    ends: set[tuple[int, int]] = set()
    for k, points in bad.items():
        before = sum(1 for j in sweep_at if j < k)  # sweeps flown before connection k
        beside = []
        if before > 0:
            beside.append((before - 1, 1, legs[sweep_at[before - 1]].end))
        if before < len(sweep_at):
            beside.append((before, 0, legs[sweep_at[before]].start))
        gaps = [float(np.min(np.hypot(points[:, 0] - p[0], points[:, 1] - p[1])))
                for _, _, p in beside]  # fmt: skip
        if gaps and min(gaps) <= NEAR_END_RADII * radius:  # the turn at the nearest end
            i, e, _ = beside[int(np.argmin(gaps))]
            ends.add((i, e))
        else:  # in the connection's own bends: both ends move, and its route with them
            ends.update((i, e) for i, e, _ in beside)
    return ends


def _turned_round(
    sweeps: list[tuple[XY, XY]], ends: set[tuple[int, int]], turned: set[tuple[XY, XY]]
) -> tuple[list[tuple[XY, XY]], set[tuple[int, int]]]:
    """The sweeps with breaching ends not yet flown the other way round reversed (the turns
    into and out of them change side: one may have room), and the ends left to pull back."""
    out = list(sweeps)
    left = set()
    for i, e in ends:
        a, b = sweeps[i]
        if (a, b) in turned or (b, a) in turned:
            left.add((i, e))
        elif out[i] == (a, b):
            out[i] = (b, a)
            turned.add((b, a))
    return out, left


def _pulled_back_within(
    sweeps: list[tuple[XY, XY]],
    ends: set[tuple[int, int]],
    radius: float,
    pulled: dict[XY, float],
    cover: Callable[[list[tuple[XY, XY]]], float],
    left: float,
    frozen: set[XY],
) -> tuple[list[tuple[XY, XY]], int, float]:
    """:func:`_pulled_back` end by end (last sweep first: a dropped sweep shifts no index still
    to come), each kept only if the ground it gives up (``cover`` before − after) fits in what
    is ``left`` of the budget; an end that does not fit goes into ``frozen``. Returns the
    sweeps, how many were dropped and the budget left."""
    out, gone = list(sweeps), 0
    area = cover(out)
    for i, e in sorted(ends, reverse=True):
        trial_pulled = dict(pulled)
        trial, lost = _pulled_back(out, {(i, e)}, STEP_RADII * radius, MIN_SWEEP_RADII * radius,
                                   trial_pulled, MAX_PULL_RADII * radius)  # fmt: skip
        trial_area = cover(trial)
        if area - trial_area > left + 1e-9:
            frozen.add(out[i][e])
            continue
        left -= max(area - trial_area, 0.0)
        out, area, gone = trial, trial_area, gone + lost
        pulled.clear()
        pulled.update(trial_pulled)
    return out, gone, left


def _pulled_back(
    sweeps: list[tuple[XY, XY]],
    ends: set[tuple[int, int]],
    step: float,
    shortest: float,
    pulled: dict[XY, float],
    farthest: float,
) -> tuple[list[tuple[XY, XY]], int]:
    """``sweeps`` with the given ends moved ``step`` towards the other end, and those left
    shorter than ``shortest``, or with an end pulled back more than ``farthest`` in all
    (``pulled``, updated: the breach is not the turn's), dropped; and how many were dropped."""
    out: list[tuple[XY, XY]] = []
    gone = 0
    for i, (a, b) in enumerate(sweeps):
        length = math.dist(a, b)
        cut = step * (((i, 0) in ends) + ((i, 1) in ends))
        if cut == 0:
            out.append((a, b))
            continue
        far = max(pulled.get(a, 0.0) * ((i, 0) in ends), pulled.get(b, 0.0) * ((i, 1) in ends))
        if length - cut < shortest or far + step > farthest:
            gone += 1
            continue
        ux, uy = (b[0] - a[0]) / length, (b[1] - a[1]) / length
        if (i, 0) in ends:
            a, pulled[a2] = (a2 := (a[0] + step * ux, a[1] + step * uy)), pulled.get(a, 0.0) + step
        if (i, 1) in ends:
            b, pulled[b2] = (b2 := (b[0] - step * ux, b[1] - step * uy)), pulled.get(b, 0.0) + step
        out.append((a, b))
    return out, gone
