"""Tests of a route at survey altitude against the plan's flight space and clearance rule."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import shapely
from shapely.geometry import LineString

from ...model import Point3
from ..clearance import is_clear
from .base import XY
from .context import GraphContext


def _flat_route_ok(ctx: GraphContext, route: list[XY], points: tuple[Point3, ...]) -> bool:
    """A survey-altitude route: in the 2D free space (hence clear by the rule, see
    :func:`_flat_clear`)."""
    if len(route) < 2:
        return False
    if not bool(shapely.covers(ctx.tolerant, LineString(route))):
        return False
    return _flat_clear(ctx, (points,))


def _flat_clear(ctx: GraphContext, routes: Iterable[Sequence[Point3]]) -> bool:
    """Clearance of routes at survey altitude that lie in the 2D flight space: true by
    construction, so not tested again. The flight space excludes the D_safe zone (enlarged for
    chord error) of every obstacle whose top + D_safe is above the survey altitude, and the rule
    protects no other (a lower roof is D_safe below the vehicle); routes that climb are tested
    as they are planned, and :func:`.path_search.assemble_plan` checks every finished path."""
    return all(all(p[2] == ctx.altitude for p in route) or is_clear(ctx.obstacles, route)
               for route in routes)  # fmt: skip
