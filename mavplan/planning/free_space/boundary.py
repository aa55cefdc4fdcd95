"""The flight boundary (§3.2): how far outside the AOI the path may go (the geofence)."""

from __future__ import annotations

import shapely
from shapely.geometry import LineString, Polygon
from shapely.ops import nearest_points

from ..problem import Problem

# A multirotor counts a waypoint as reached within its acceptance radius (ArduCopter WPNAV_RADIUS
# and PX4 NAV_ACC_RAD default to 2 m) and then runs the trigger-stop item, whose photo is taken up
# to that far before the end line: the end photo is planned as if this much short of it.
MULTIROTOR_END_MARGIN_M = 3.0
# Fixed-wing lead-in / overshoot never shorter than this, even for a tiny turn radius.
MIN_FIXED_WING_RUN_M = 10.0
# A fixed wing's lead-in and overshoot in turn radii: ArduPlane SITL, out of the turn onto a
# sweep, was still 8-10 m beside its line (rolled 15-19°) after a lead-in of one turn radius
# and on it after about two.
FIXED_WING_RUN_RADII = 2.0


def flight_margin(problem: Problem) -> float:
    """How far outside the AOI the path may go: half a sweep spacing (sweep lines sit at band
    centres), a metre of rounding, and the fixed-wing lead-in / overshoot."""
    img = problem.imaging
    margin = img.spacing / 2 + MULTIROTOR_END_MARGIN_M + 1.0
    if problem.vehicle.is_fixed_wing:
        margin += fixed_wing_run(problem)
    return margin


def fixed_wing_run(problem: Problem) -> float:
    """A fixed wing's lead-in and overshoot: :data:`FIXED_WING_RUN_RADII` turn radii (room to
    settle on the sweep's line); re-planned as flown (``Vehicle.flown_turns``), at least its
    turn distance, so that it turns after the sweep."""
    v = problem.vehicle
    ahead = v.limits.acceptance_radius if v.flown_turns == "replan" else 0.0
    return max(FIXED_WING_RUN_RADII * v.turn_radius, ahead, MIN_FIXED_WING_RUN_M)


def flight_boundary(problem: Problem) -> Polygon:
    """The region the path stays in: the AOI grown by :func:`flight_margin`, plus a corridor to
    home when home is outside it. The geofence inclusion polygon is built from this.

    A problem with a ``boundary`` (a part of a larger survey) flies within that boundary,
    grown where needed to hold the AOI's own margin and home.

    Parameters
    ----------
    problem
        The planning problem.

    Returns
    -------
    Polygon
        ENU, no holes.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> from mavplan.camera import footprint_imaging
    >>> from mavplan.model import Vehicle
    >>> img, v = footprint_imaging(40, 30, 60), Vehicle()
    >>> own = flight_boundary(Problem(box(0, 0, 100, 100), (), (0.0, 0.0), img, v))
    >>> part = Problem(box(0, 0, 100, 100), (), (0.0, 0.0), img, v,
    ...                boundary=box(-50, -50, 500, 500))
    >>> own.bounds, flight_boundary(part).bounds
    ((-24.0, -24.0, 124.0, 124.0), (-50.0, -50.0, 500.0, 500.0))
    """
    margin = flight_margin(problem)
    outer = Polygon(problem.area.exterior)
    region = outer.buffer(margin, quad_segs=4)
    home = shapely.Point(problem.home)
    if problem.boundary is not None:
        if problem.boundary.covers(region) and problem.boundary.covers(home):
            return problem.boundary
        region = region.union(problem.boundary)
    if not region.covers(home):
        nearest = nearest_points(outer, home)[0]
        corridor = LineString([nearest, home]).buffer(margin, quad_segs=4)
        region = region.union(corridor)
    return shapely.simplify(region, 0.5)
