"""A re-fly mission: the gaps a flight left, planned again with the survey's own settings.

The gaps (ENU polygons) are grown by a margin (the vehicle does not fly its lines to the
decimetre), merged where they lie within one footprint width of each other (one survey over the
ground between is cheaper than two trips), their holes filled (a hole in a survey area is a
no-fly zone to the planner) and, where one is smaller than the camera footprint, grown until the
footprint fits. Each part is then planned by :func:`mavplan.pipeline.plan_survey` — same camera,
altitude, overlaps, vehicle, home, planner and seed, around the same obstacles and within the
survey's own flight boundary (:func:`.survey.flight_region`: a gap's own margin and corridor to
home may be cut by a building the survey flew round) — and the parts' paths are flown one after
the other in one mission: each runs from home back to home, so the mission passes over home (at
survey altitude) between two parts, and every connection is one the planner checked.

Examples
--------
>>> survey = refly_survey(gaps, frame, settings, obstacles)    # doctest: +SKIP
>>> survey.mission.items[0].command                            # doctest: +SKIP
22
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
import shapely
from shapely.geometry import Point, Polygon

from ..camera import Imaging
from ..geodesy import LocalFrame
from ..metrics import PlanMetrics, plan_metrics
from ..mission.builder import build_mission
from ..mission.items import Mission
from ..model import Area, Leg, Obstacle, Plan
from ..pipeline import plan_survey
from ..planning.direction import minimum_width_direction, widths_for_directions
from ..planning.problem import polygons_of
from .survey import SurveySettings, flight_region

# How far past a gap's edge a re-fly images: tracking error and GNSS drift of the first flight.
REFLY_MARGIN_M = 2.0
# Re-fly area outlines are simplified this much (the gaps' edges are stair-stepped by the
# footprints around them); the margin is larger.
SIMPLIFY_M = 0.5


@dataclass(frozen=True)
class Refly:
    """A re-fly mission and what it was planned over: ``areas`` (ENU, in ``frame``)."""

    mission: Mission
    plan: Plan
    metrics: PlanMetrics
    frame: LocalFrame
    areas: tuple[Polygon, ...]


def refly_areas(
    gaps: Sequence[Polygon], imaging: Imaging, margin_m: float = REFLY_MARGIN_M
) -> list[Polygon]:
    """The survey areas (ENU, no holes) that image ``gaps`` with a ``margin_m`` to spare.

    Parameters
    ----------
    gaps
        Uncovered ground, ENU polygons.
    imaging
        The survey's camera at its altitude (the footprint decides what is "near" and "small").
    margin_m
        How far past each gap's edge to image.

    Returns
    -------
    list of Polygon
        Disjoint areas, each larger than one footprint, largest first.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> from mavplan.camera import footprint_imaging
    >>> areas = refly_areas([box(0, 0, 100, 50), box(103, 0, 110, 5)],
    ...                     footprint_imaging(40, 30, 30))
    >>> len(areas), areas[0].contains(box(0, 0, 110, 50))
    (1, True)
    """
    if not gaps:
        return []
    reach = imaging.footprint_across / 2
    grown = shapely.union_all([g.buffer(margin_m, join_style="mitre") for g in gaps])
    # A closing merges parts less than one footprint width apart.
    closed = grown.buffer(reach, join_style="mitre").buffer(-reach, join_style="mitre")
    merged = shapely.union_all([grown, closed])
    areas = []
    for part in polygons_of(merged):
        outline = Polygon(part.exterior)
        outline = shapely.simplify(outline, SIMPLIFY_M).buffer(0)
        areas.append(_fit_footprint(outline, imaging))
    areas = polygons_of(shapely.union_all(areas))  # growing may have joined some
    return sorted((Polygon(a.exterior) for a in areas), key=lambda a: -a.area)


def _fit_footprint(area: Polygon, imaging: Imaging) -> Polygon:
    """``area``, grown until the camera footprint no longer swallows it (the planner refuses an
    area one photo would image: it is a sign of a unit slip in a plan, not here)."""
    across, along = imaging.footprint_across, imaging.footprint_along
    for _ in range(4):
        angle = minimum_width_direction(area)
        width, length = widths_for_directions(area, np.array([angle, angle + math.pi / 2]))
        if across < width or along < length:
            return area
        grow = max(0.0, min(across - width, along - length)) / 2 + 0.5
        area = area.buffer(grow, join_style="mitre")
    return area


def refly_survey(
    gaps: Sequence[Polygon],
    frame: LocalFrame,
    settings: SurveySettings,
    obstacles: list[Obstacle],
    *,
    margin_m: float = REFLY_MARGIN_M,
    metadata: dict | None = None,
) -> Refly:
    """Plan a mission that images ``gaps`` (ENU in ``frame``) with ``settings``.

    Parameters
    ----------
    gaps
        The gaps a flight left (:func:`mavplan.flightlog.analysis.ground_coverage`).
    frame
        The ENU frame the gaps are in.
    settings
        The surveyed plan's settings (:func:`mavplan.flightlog.survey.survey_settings`).
    obstacles
        Buildings and no-fly zones to avoid (geodetic, as read from files).
    margin_m
        How far past each gap's edge to image.
    metadata
        The surveyed plan's ``mavplan`` block: kept (camera, overlaps…) and updated with the
        re-fly's figures, its ``survey_areas`` and ``refly_gaps_m2``.

    Returns
    -------
    Refly

    Raises
    ------
    PlanningError
        No path reaches a gap (walled in by obstacles).
    """
    areas = refly_areas(gaps, settings.imaging, margin_m)
    if not areas:
        raise ValueError("no gaps to re-fly")
    home = Point(frame.to_enu(settings.home[1], settings.home[0], 0.0)[0:2])
    areas.sort(key=lambda a: (round(a.distance(home), 1), -a.area))
    # The survey's own flight boundary: a gap cut off from home by a building within its own
    # margin is still reached the way the survey reached it.
    region = flight_region(settings)
    plans = []
    for area in areas:
        survey = plan_survey(
            Area(frame.geometry_to_lonlat(area), "re-fly"),
            obstacles,
            settings.imaging,
            settings.vehicle,
            home=settings.home,
            home_alt_amsl=settings.home_alt_amsl,
            planner=settings.planner,
            seed=settings.seed,
            end_action=settings.end_action,
            boundary=region,
        )
        plans.append(_reframed(survey.plan, survey.frame, frame))
    plan = _chained(plans)
    mission = build_mission(plan, frame, settings.vehicle, home_alt_amsl=settings.home_alt_amsl,
                            end_action=settings.end_action)  # fmt: skip
    target = shapely.union_all(list(gaps))
    metrics = plan_metrics(plan, speed=settings.vehicle.cruise_speed,
                           fixed_wing=settings.vehicle.is_fixed_wing, target=target)  # fmt: skip
    meta = _metadata(dict(metadata or {}), plan, metrics, frame, areas, float(target.area))
    return Refly(replace(mission, metadata=meta), plan, metrics, frame, tuple(areas))


def _reframed(plan: Plan, src: LocalFrame, dst: LocalFrame) -> Plan:
    """``plan`` (ENU in ``src``) in ENU of ``dst``: the same places on the ground."""

    def points(pts) -> tuple:
        arr = np.asarray(pts, float).reshape(-1, 3)
        lon, lat = src.surface_to_geodetic(arr[:, 0], arr[:, 1])
        e, n, _ = dst.to_enu(lon, lat, 0.0)
        return tuple((float(x), float(y), float(z)) for x, y, z in zip(e, n, arr[:, 2]))

    def geometry(g):
        return dst.geometry_to_enu(src.geometry_to_lonlat(g))

    return replace(
        plan,
        legs=tuple(Leg(points(leg.points), leg.kind) for leg in plan.legs),
        start=points([plan.start])[0],
        end=points([plan.end])[0],
        boundary=geometry(plan.boundary),
        keep_out=tuple(geometry(k) for k in plan.keep_out),
    )


def _chained(plans: list[Plan]) -> Plan:
    """One plan flying ``plans`` one after the other (each from home back to home)."""
    first = plans[0]
    home = first.start
    legs = []
    for plan in plans:
        legs += list(plan.legs)
    boundary = shapely.union_all([p.boundary for p in plans])
    if boundary.geom_type != "Polygon":  # parts that only touch at home: one outline
        boundary = boundary.buffer(1.0, join_style="mitre")
    keep_out: dict[bytes, Polygon] = {}
    for plan in plans:
        for k in plan.keep_out:
            keep_out.setdefault(shapely.to_wkb(shapely.normalize(k.buffer(0))), k)
    return replace(first, legs=tuple(legs), start=home, end=home, boundary=boundary,
                   keep_out=tuple(keep_out.values()))  # fmt: skip


def _metadata(meta: dict, plan: Plan, metrics: PlanMetrics, frame: LocalFrame,
              areas: list[Polygon], gaps_m2: float) -> dict:  # fmt: skip
    """The surveyed plan's ``mavplan`` block with the re-fly's own figures and areas."""

    def ring(poly: Polygon) -> list[list[float]]:
        coords = np.asarray(poly.exterior.coords)
        lon, lat = frame.surface_to_geodetic(coords[:, 0], coords[:, 1])
        return [[round(float(a), 8), round(float(b), 8)] for a, b in zip(lat, lon)]

    rings = [ring(a) for a in areas]
    meta.update(
        area_m2=round(sum(a.area for a in areas), 1),
        sweeps=metrics.sweeps,
        photos=metrics.photos,
        free_space_coverage=round(metrics.free_space_coverage or 0.0, 4),
        turns=metrics.turns,
        path_overlap_m=round(metrics.path_overlap_m, 1),
        planned_path_length_m=round(metrics.path_length_m, 1),
        aoi=ring(max(areas, key=lambda a: a.area)),
        survey_areas=rings,
        flight_boundary=ring(Polygon(plan.boundary.exterior)),
        refly_gaps_m2=round(gaps_m2, 1),
    )
    return meta
