"""The contract of the waypoint-graph stage (§3.6): a connection between two sweeps, and how
the path stage asks for connections (:class:`Connections`, prepared once per path)."""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Literal, Protocol

from ...model import Leg, Point3

XY = tuple[float, float]

Option = Literal["straight", "left", "right", "top", "visibility"]

OPTIONS: tuple[Option, ...] = ("straight", "left", "right", "top", "visibility")

Pair = tuple[Point3, Point3]


@dataclass(frozen=True)
class Connection:
    """One sweep-to-sweep connection: the 3D polyline flown and the option of Eq. 7 it is.

    ``length`` is its 3D length (Eq. 8 for left/right/top), ``climb`` how far its highest point
    is above the higher endpoint (0 unless ``option == "top"``), and ``candidates`` every valid
    option that was costed, with its length, in evaluation order.
    """

    points: tuple[Point3, ...]
    option: Option
    length: float
    climb: float
    candidates: tuple[tuple[Option, float], ...] = ()

    def leg(self) -> Leg:
        """As a path leg (kind ``"connection"`` whatever the option; z varies when climbing)."""
        return Leg(self.points, "connection")


def option_counts(connections: Iterable[Connection]) -> dict[Option, int]:
    """How many connections took each option (every option listed, zeros included)."""
    counted = Counter(c.option for c in connections)
    return {option: counted.get(option, 0) for option in OPTIONS}


def _lift(route: Sequence[XY], za: float, zb: float) -> tuple[Point3, ...]:
    """A 2D route as 3D points, z going linearly from za to zb with distance flown."""
    xy = [(float(p[0]), float(p[1])) for p in route]
    if za == zb:  # the usual case: a connection at survey altitude
        return tuple((x, y, float(za)) for x, y in xy)
    run = [0.0]
    for p, q in zip(xy, xy[1:]):
        run.append(run[-1] + math.hypot(q[0] - p[0], q[1] - p[1]))
    total = run[-1]
    return tuple((x, y, float(za + (r / total if total > 0 else 0.0) * (zb - za)))
                 for (x, y), r in zip(xy, run))  # fmt: skip


def _length(points: Sequence[Point3]) -> float:
    return float(sum(math.dist(p, q) for p, q in zip(points, points[1:])))


def _p3(p: Sequence[float]) -> Point3:
    return (float(p[0]), float(p[1]), float(p[2]))


# Joins two points at survey altitude by a collision-free 3D polyline; a fixed wing's path also
# passes ``headings=(leaving a, entering b)`` (radians counter-clockwise from east), which
# turn-aware connections (:mod:`.dubins`) fly by and the polyline ones ignore.
Connector = Callable[..., Sequence[Point3]]


class Connections(Protocol):
    """How the path joins two points: prepared once for the (from, to) pairs the path is about to
    connect (a variant may test their straight lines in one pass first), then asked pair by
    pair, also for pairs it was not prepared for."""

    def prepare(self, pairs: Sequence[tuple[XY, XY]]) -> Connector:
        """The connector for one path, given the pairs it will ask for."""
        ...
