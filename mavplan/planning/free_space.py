"""AOI and free space (paper §3.2): what must be imaged and where the vehicle may fly.

Computed once per plan and handed to every later stage:

* obstacles whose top + D_safe is at or below the survey altitude are overflown (their roofs are
  ground to image); taller ones, no-fly zones and holes of the AOI are *keep-out* footprints;
* keep-out footprints are enlarged by D_safe (Fig. 4b), plus the vehicle's tracking margin
  (:attr:`~mavplan.model.Vehicle.clearance`), and *clustered*: enlarged shapes that
  overlap, or leave a passage narrower than ``min_passage`` between them, become one obstacle;
* obstacles crossing or touching the AOI boundary (Fig. 3) need no special case: the ground to
  image is the AOI minus the keep-out footprints, and the vehicle may fly around them outside the
  AOI within the flight boundary (the geofence).
"""

from __future__ import annotations

from dataclasses import dataclass

import shapely
from shapely.geometry import LineString, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.ops import nearest_points

from ..errors import PlanningError
from .problem import Problem, inflate, polygons_of

# A multirotor counts a waypoint as reached within its acceptance radius (ArduCopter WPNAV_RADIUS
# and PX4 NAV_ACC_RAD default to 2 m) and then runs the trigger-stop item, whose photo is taken up
# to that far before the end line: the end photo is planned as if this much short of it.
MULTIROTOR_END_MARGIN_M = 3.0
# Fixed-wing lead-in / overshoot never shorter than this, even for a tiny turn radius.
MIN_FIXED_WING_RUN_M = 10.0
# Enlarged obstacles closer than this are one cluster: a gap that narrow between two D_safe zones
# is not a passage worth planning through (GPS error alone is ~1-2 m).
MIN_PASSAGE_M = 2.0


@dataclass(frozen=True)
class FreeSpaceModel:
    """The free-space geometry of one problem, in ENU metres.

    ``target``: ground to image (AOI minus keep-out footprints). ``reachable``: the reachable free
    space, the paper's coverage target — the AOI outside every D_safe zone, within half the
    footprint's smaller side of ``flight`` (the rings inside D_safe zones are imaged where sweeps
    pass by, but a footprint narrower than 2·D_safe cannot reach the foot of a wall).
    ``flight``: where legs at survey altitude may go: the part of (boundary minus clusters)
    connected to home — a pocket walled in by obstacles is not flown into. ``free_target``:
    the part of the AOI outside every cluster (where sweeps fit without touching an obstacle).
    """

    aoi: Polygon
    keep_out: tuple[Polygon, ...]
    clusters: tuple[Polygon, ...]
    blocked: BaseGeometry
    boundary: Polygon
    flight: BaseGeometry
    target: BaseGeometry
    reachable: BaseGeometry
    free_target: BaseGeometry


def extract_free_space(problem: Problem, min_passage: float = MIN_PASSAGE_M) -> FreeSpaceModel:
    aoi = Polygon(problem.area.exterior)
    keep_out = problem.keep_out()
    if keep_out:
        raw = shapely.union_all(keep_out)
        enlarged = inflate(raw, problem.vehicle.clearance)
        if min_passage > 0:
            # Morphological closing: fills passages narrower than min_passage, keeps the rest.
            enlarged = enlarged.buffer(min_passage / 2, quad_segs=2).buffer(
                -min_passage / 2, quad_segs=2
            )
        blocked = shapely.make_valid(enlarged)
        target = aoi.difference(raw)
    else:
        blocked = Polygon()
        target = aoi
    boundary = flight_boundary(problem)
    reach = min(problem.imaging.footprint_across, problem.imaging.footprint_along) / 2
    if keep_out:
        flight, pockets = _home_component(boundary.difference(blocked), problem.home)
        free_target = aoi.difference(blocked)
        reachable = _within_reach(free_target, flight, pockets, reach)
    else:
        flight, free_target, reachable = boundary, aoi, aoi
    return FreeSpaceModel(
        aoi=aoi,
        keep_out=keep_out,
        clusters=tuple(polygons_of(blocked)),
        blocked=blocked,
        boundary=boundary,
        flight=flight,
        target=target,
        reachable=reachable,
        free_target=free_target,
    )


def flight_margin(problem: Problem) -> float:
    """How far outside the AOI the path may go: half a sweep spacing (sweep lines sit at band
    centres), a metre of rounding, and the fixed-wing lead-in / overshoot."""
    img = problem.imaging
    margin = img.spacing / 2 + MULTIROTOR_END_MARGIN_M + 1.0
    if problem.vehicle.is_fixed_wing:
        margin += fixed_wing_run(problem)
    return margin


def fixed_wing_run(problem: Problem) -> float:
    return max(problem.vehicle.turn_radius, MIN_FIXED_WING_RUN_M)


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


def _home_component(
    region: BaseGeometry, home: tuple[float, float]
) -> tuple[BaseGeometry, list[Polygon]]:
    """The connected part of ``region`` that holds (or, failing that, is nearest to) home, and
    the other parts (pockets walled in by obstacles)."""
    parts = polygons_of(region)
    if len(parts) <= 1:
        return region, []
    here = shapely.Point(home)
    nearest = min(range(len(parts)), key=lambda i: parts[i].distance(here))
    return parts[nearest], parts[:nearest] + parts[nearest + 1 :]


def _within_reach(
    free_target: BaseGeometry, flight: BaseGeometry, pockets: list[Polygon], reach: float
) -> BaseGeometry:
    """``free_target`` ∩ (``flight`` grown by ``reach``), computed pocket by pocket.

    The AOI lies inside the flight boundary, so the free target is the flight space plus the
    pockets; only a pocket can hold ground farther than ``reach`` from the flight space, and the
    flight space within ``reach`` of a pocket lies in the pocket's bounding box grown by
    ``reach``. Growing just that clip instead of the whole flight space (thousands of ring
    vertices on a dense map) is the same set, ~0.3 s less on the densest 2 km map."""
    unreachable = []
    for pocket in pockets:
        x0, y0, x1, y1 = pocket.bounds
        near = shapely.clip_by_rect(flight, x0 - reach, y0 - reach, x1 + reach, y1 + reach)
        unreachable.append(pocket.difference(near.buffer(reach, quad_segs=4)))
    if not unreachable:
        return free_target
    return free_target.difference(shapely.union_all(unreachable))


def require_survey(model: FreeSpaceModel) -> None:
    """Raise the planners' one error for an AOI with nothing left to image (every planner checks
    the same thing: the reachable ground to image, not the raw AOI)."""
    if model.reachable.is_empty or model.reachable.area < 1.0:
        raise PlanningError(
            "nothing left to survey: obstacles and no-fly zones cover the whole AOI"
        )
