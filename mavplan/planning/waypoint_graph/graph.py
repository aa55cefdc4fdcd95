"""The paper's connections as a variant of the stage (:class:`WaypointGraph`), and Algorithm 1
over sweeps in visiting order (:func:`waypoint_graph`)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from ...model import Point3, Sweep
from .base import XY, Connection
from .context import GraphContext, SearchCache, StraightTests, prepare_straight
from .options import plan_connection


def connection(
    ctx: GraphContext,
    a: Point3,
    b: Point3,
    straight: StraightTests | None = None,
    cache: SearchCache | None = None,
) -> tuple[Point3, ...]:
    """The 3D polyline from sweep end ``a`` to sweep start ``b`` (both at survey altitude). See
    :func:`plan_connection`."""
    return plan_connection(ctx, a, b, exhaustive=False, straight=straight, cache=cache).points


@dataclass(frozen=True)
class WaypointGraph:
    """The paper's connections (Algorithm 1, Eq. 7–8) as the path stage asks for them: prepared
    for the pairs about to be connected (:func:`prepare_straight`), with one
    :class:`SearchCache` for the plan.

    Examples
    --------
    >>> connector = WaypointGraph(ctx).prepare(pairs)  # doctest: +SKIP
    >>> route = connector(a, b)  # doctest: +SKIP
    """

    context: GraphContext

    def prepare(self, pairs: Sequence[tuple[XY, XY]]) -> Callable[..., tuple]:
        """A connector for the plan's connections, its straight lines ``pairs`` tested first
        (``headings`` ignored: a polyline)."""
        z = self.context.altitude
        tests = prepare_straight(self.context, [((*a, z), (*b, z)) for a, b in pairs])
        cache = SearchCache()

        def connector(a: Point3, b: Point3, headings=None) -> tuple[Point3, ...]:
            return connection(self.context, a, b, tests, cache)

        return connector


def waypoint_graph(ctx: GraphContext, sweeps: Sequence[Sweep]) -> tuple[Connection, ...]:
    """Algorithm 1 over sweeps already in visiting order: the connection from each sweep's end to
    the next one's start."""
    cache = SearchCache()
    return tuple(plan_connection(ctx, s.b, t.a, cache=cache) for s, t in zip(sweeps, sweeps[1:]))
