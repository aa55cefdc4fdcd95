"""One corner per building corner: a connection's rounded bends merged into single corners."""

from __future__ import annotations

import math
from collections.abc import Callable, Collection, Sequence

import numpy as np
import shapely

from ...model import Leg, Point3
from ..problem import Problem
from ..waypoint_graph.visibility import FreeSpace, segments_free
from .base import XY, _lift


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
    corners (:func:`merge_corners`, each merge adding at most
    :data:`CORNER_MERGE_FRACTION` × D_safe), in one batch; the other routes, and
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


# A bend of a detour is flown as one corner (see merge_corners) when that adds at most this
# fraction of D_safe to the route: most of the turns an unlimited merge takes out, for a fraction
# of its added length (the trade-off on the Table 1 maps: docs/algorithm.md, "One corner per
# building corner").
CORNER_MERGE_FRACTION = 0.3


def merge_corners(
    space: FreeSpace,
    routes: Sequence[Sequence[XY]],
    max_added: float,
    stretches_ok: Callable[[np.ndarray], np.ndarray] | None = None,
) -> list[list[XY]]:
    """Each route with consecutive bends turning the same way replaced by one corner where the
    two straight legs around them meet (their mitre point), while the route stays in the free
    region (and passes ``stretches_ok``: (m, 2, 2) segment ends -> (m,) bool) and each merge
    adds at most ``max_added`` metres; endpoints stay.

    Shortest paths wrap an enlarged obstacle's rounded corner (D_safe inflation, chords of at
    most 45°, see :func:`.free_space.inflate`) in several bends, which makes as many turns, and
    mission items, of one corner. The mitre point lies outside the rounded zone, so the merged
    corner keeps at least D_safe from the obstacle, and a vehicle that cuts the corner (waypoint
    acceptance, trajectory smoothing) cuts back towards the zone's boundary instead of into it.

    Per route, bends are merged left to right, a new corner trying the next bend too; a merge
    whose stretches are not free is skipped and the next bend tried. Which merges come next
    depends on the free-space tests only through those skips, so each round takes every
    route's whole chain of merges as if all passed, tests all their stretches (only the two from
    the old bends to the mitre point are new: the rest of the new legs is the old legs) in one
    vectorised call, and keeps each chain up to its first failure: the same corners as testing
    merge by merge, in about two rounds instead of one per merge (a rounded D_safe corner is
    five or six merges).
    """
    pts = [[(float(p[0]), float(p[1])) for p in route] for route in routes]
    at = [1] * len(pts)
    active = [r for r in range(len(pts)) if len(pts[r]) >= 4]
    while active:
        chains: list[tuple[int, list[tuple[int, XY]]]] = []
        stretches: list[tuple[XY, XY]] = []
        for r in active:
            route, i = list(pts[r]), at[r]
            chain: list[tuple[int, XY]] = []
            while i + 2 < len(route):
                corner = _mitre(route[i - 1], route[i], route[i + 1], route[i + 2])
                if corner is not None and (
                    math.dist(route[i], corner) + math.dist(corner, route[i + 1])
                    - math.dist(route[i], route[i + 1]) <= max_added
                ):  # fmt: skip
                    chain.append((i, corner))
                    stretches += [(route[i], corner), (corner, route[i + 1])]
                    route[i : i + 2] = [corner]  # as if merged: the next try is from it
                else:
                    i += 1
            at[r] = i
            if chain:
                chains.append((r, chain))
        if not chains:
            break
        flat = np.asarray(stretches, float)
        ok = segments_free(space, shapely.linestrings(flat))
        if stretches_ok is not None and ok.any():
            rows = np.flatnonzero(ok)
            ok[rows] = stretches_ok(flat[rows])
        passed = ok.reshape(-1, 2).all(axis=1).tolist()
        active = []
        k = 0
        for r, chain in chains:
            kept = 0
            while kept < len(chain) and passed[k + kept]:
                kept += 1
            route = pts[r]
            for i, corner in chain[:kept]:
                route[i : i + 2] = [corner]
            if kept < len(chain):  # a merge that failed: skip that bend, go on after it
                at[r] = chain[kept][0] + 1
                if at[r] + 2 < len(route):
                    active.append(r)
            k += len(chain)
    return pts


def _mitre(p0: XY, p1: XY, p2: XY, p3: XY) -> XY | None:
    """Where the line p0→p1 carried on meets the line p3→p2 carried back, when both bends at p1
    and p2 turn the same way; None otherwise (parallel legs, an S-bend)."""
    d1 = (p1[0] - p0[0], p1[1] - p0[1])
    d2 = (p3[0] - p2[0], p3[1] - p2[1])
    e = (p2[0] - p1[0], p2[1] - p1[1])
    den = d1[0] * d2[1] - d1[1] * d2[0]
    turn1 = d1[0] * e[1] - d1[1] * e[0]
    turn2 = e[0] * d2[1] - e[1] * d2[0]
    if abs(den) < 1e-12 or turn1 * turn2 <= 0:
        return None
    t = turn2 / den  # p1 + t·d1 = p2 − s·d2
    s = turn1 / den
    if t <= 0 or s <= 0:
        return None
    return (p1[0] + t * d1[0], p1[1] + t * d1[1])
