"""The whole job as one function: geodetic inputs → local problem → plan → mission.

The CLI, the tests and the benchmarks all go through :func:`plan_survey`, so what a user runs is
what is tested and measured.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, replace

import numpy as np
import shapely
from shapely.geometry import Point, Polygon
from shapely.geometry.base import BaseGeometry

from . import __version__
from .camera import Imaging
from .errors import InputError, PlanningError
from .geodesy import LocalFrame, frame_at_centroid
from .inputs.terrain import Dem
from .metrics import DARK_REASONS, PlanMetrics, plan_metrics
from .mission.builder import EndAction, build_mission
from .mission.fleet import plan_fleet
from .mission.items import Mission
from .mission.sorties import Sortie, SortieLimits, plan_sorties
from .model import Area, Leg, Obstacle, Plan, Vehicle
from .planners import get_planner
from .planning.direction import minimum_width_direction, widths_for_directions
from .planning.footprint_sweep import REPLAN_COVERAGE_BUDGET
from .planning.free_space import (
    FreeSpaceModel,
    extract_free_space,
    flight_boundary,
    flight_margin,
)
from .planning.launch import Launch, choose_launch, climb_out, climb_run, closest_approach
from .planning.problem import LocalObstacle, Problem, polygons_of
from .planning.terrain import (
    GroundModel,
    StandingObstacles,
    TerrainReport,
    follow_terrain,
    slope_limits,
    standing_obstacles,
    terrain_imaging,
)
from .planning.turns import flown_report, flown_rule
from .progress import Progress

# A planning stage that runs longer than this shows a progress line (on a terminal).
STAGE_PROGRESS_AFTER_S = 1.0

# Obstacles farther than this from the AOI cannot matter: the flight boundary is the AOI grown by
# about one footprint, far less than this.
NEARBY_OBSTACLE_M = 500.0
# The dark ground a .plan carries for previews: simplified by this, pieces under this left out.
DARK_SIMPLIFY_M = 0.1
DARK_MIN_PIECE_M2 = 0.01


@dataclass(frozen=True)
class Survey:
    """Everything one planning run produced, for writers, ``info`` and tests."""

    frame: LocalFrame
    problem: Problem
    plan: Plan
    mission: Mission
    metrics: PlanMetrics
    terrain: TerrainSurvey | None = None


@dataclass(frozen=True)
class TerrainSurvey:
    """What terrain following used and did: the ground, the obstacles standing on it (their
    tops AMSL), the draping report, home's ground height and the tolerance; ``plan`` is the
    plan before draping (height above ground: sorties are cut from it) and ``imaging`` the
    camera at the survey altitude (each sortie is draped with it again)."""

    ground: GroundModel
    obstacles: StandingObstacles
    report: TerrainReport
    home_ground: float
    tolerance: float
    plan: Plan
    imaging: Imaging


def local_problem(
    area: Area,
    obstacles: list[Obstacle],
    imaging: Imaging,
    vehicle: Vehicle,
    home: tuple[float, float] | None = None,
    seed: int = 0,
    boundary: Polygon | None = None,
) -> tuple[LocalFrame, Problem]:
    """Project the inputs into the ENU frame at the AOI's centroid and check they make sense.

    ``home`` is (lat, lon); by default the AOI's first vertex (QGC's survey entry corner).
    ``boundary`` (lon, lat), when given, is the region the path may use (a re-fly flies within
    its survey's own flight boundary, :attr:`Problem.boundary`); the obstacles kept are those
    near the AOI or in that region.
    """
    _check_altitude(imaging.altitude, vehicle)
    frame = frame_at_centroid(area.polygon)
    local_area = frame.geometry_to_enu(area.polygon)
    local_boundary = None if boundary is None else frame.geometry_to_enu(boundary)
    # One vectorised transform for all footprints (a call per geometry repeats its set-up).
    footprints = frame.geometry_to_enu(np.array([o.footprint for o in obstacles], dtype=object))
    region = local_area if local_boundary is None else local_area.union(local_boundary)
    if home is None:
        lon, lat = area.polygon.exterior.coords[0][:2]
    else:
        lat, lon = home
    e, n, _ = frame.to_enu(lon, lat, 0.0)
    near_region = region.buffer(NEARBY_OBSTACLE_M)
    if vehicle.is_fixed_wing:  # the climb-out from home, wherever home is (planning.launch)
        near_region = near_region.union(Point(float(e), float(n)).buffer(launch_reach(vehicle,
                                                                        imaging.altitude)))
    near = shapely.intersects(footprints, near_region) if obstacles else []
    local_obstacles = tuple(
        LocalObstacle(fp, o.height, o.name)
        for o, fp, keep in zip(obstacles, footprints, near)
        if keep
    )
    problem = Problem(local_area, local_obstacles, (float(e), float(n)), imaging, vehicle, seed,
                      local_boundary)  # fmt: skip
    _check_footprint(problem)
    return frame, problem


def plan_survey(
    area: Area,
    obstacles: list[Obstacle],
    imaging: Imaging,
    vehicle: Vehicle,
    *,
    home: tuple[float, float] | None = None,
    home_alt_amsl: float | None = None,
    planner: str = "mavplan",
    seed: int = 0,
    end_action: EndAction = "rtl",
    progress: Progress | None = None,
    progress_after_s: float = STAGE_PROGRESS_AFTER_S,
    dem: Dem | None = None,
    terrain_tolerance: float = 5.0,
    boundary: Polygon | None = None,
    wall_passes: bool = True,
    with_fence: bool = True,
) -> Survey:
    """Plan ``area`` and build its mission. ``progress(stage, done, total)`` (e.g. a
    :class:`~mavplan.progress.TextProgress`) hears of the stages that run longer than
    ``progress_after_s`` (:class:`StageProgress`): the planner is one stage, its inner steps
    report nothing.

    With a ``dem`` (:func:`mavplan.inputs.terrain.open_dem`) the altitude is above the ground:
    the plan follows the terrain within ``terrain_tolerance`` metres and the mission is written
    in AMSL, home at the DEM's height there unless ``home_alt_amsl`` is given (default 0 without
    a DEM). ``boundary`` (lon, lat): the region the path may use, for a part of a larger
    survey (:func:`local_problem`). ``wall_passes=False`` turns mavplan's passes beside walls
    off (:func:`~mavplan.planners.get_planner`). ``with_fence=False``: a mission without a
    geofence (one that fits the autopilot's fence store is written otherwise,
    :func:`mavplan.mission.fence.fit_fence`)."""
    stages = StageProgress(progress, total=4, after_s=progress_after_s)
    t0 = time.perf_counter()
    with stages("reading inputs"):
        if dem is None:
            frame, problem = local_problem(area, obstacles, imaging, vehicle, home, seed,
                                           boundary)  # fmt: skip
        else:
            frame, problem, ground, standing = terrain_problem(
                area, obstacles, imaging, vehicle, home, seed, dem, terrain_tolerance, boundary
            )
    setup = time.perf_counter() - t0
    with stages(f"planning ({planner})"):
        plan = get_planner(planner, wall_passes=wall_passes).plan(problem)
    plan.timings["inputs"] = setup
    if vehicle.is_fixed_wing and dem is None:
        plan = with_launch(problem, plan, frame)
    terrain = None
    if dem is not None:
        t0 = time.perf_counter()
        plan, terrain = drape_plan(plan, problem, imaging, ground, standing, terrain_tolerance)
        plan.timings["terrain"] = time.perf_counter() - t0
        if home_alt_amsl is None:
            home_alt_amsl = terrain.home_ground
    t0 = time.perf_counter()
    with stages("mission items"):
        mission = build_mission(
            plan, frame, vehicle, home_alt_amsl=home_alt_amsl or 0.0, end_action=end_action,
            with_fence=with_fence,
        )
    plan.timings["mission"] = time.perf_counter() - t0
    with stages("coverage check"):
        space = extract_free_space(problem)
        metrics = plan_metrics(
            plan,
            speed=vehicle.cruise_speed,
            fixed_wing=vehicle.is_fixed_wing,
            firmware=vehicle.firmware,
            space=space,
            d_safe=vehicle.clearance,
        )
    metadata = survey_metadata(problem, plan, metrics, area, frame, space)
    if terrain is not None:
        metadata["terrain"] = terrain_metadata(terrain, dem.name)
    mission = replace(mission, metadata={**mission.metadata, **metadata})
    return Survey(frame, problem, plan, mission, metrics, terrain)


def with_launch(problem: Problem, plan: Plan, frame: LocalFrame) -> Plan:
    """``plan`` (a fixed wing's) with its launch heading
    (:func:`~mavplan.planning.launch.choose_launch`) and the climb-out's straight run as its
    first leg, so that the mission flies it (a waypoint at the climb's end, straight ahead)
    and the path's checks see it.

    Raises
    ------
    PlanningError
        No launch heading has a clear climb-out from home.

    Examples
    --------
    >>> with_launch(problem, plan, frame).launch_heading_deg  # doctest: +SKIP
    0.0
    """
    launch = _launch(problem, plan)
    if launch is None:
        vehicle = problem.vehicle
        takeoff = vehicle.takeoff_altitude or plan.altitude
        lon, lat = frame.surface_to_geodetic(plan.start[0], plan.start[1])
        raise PlanningError(
            f"no clear fixed-wing climb-out from home at {float(lat):.5f},{float(lon):.5f}: on "
            f"every launch heading the {climb_run(vehicle, takeoff):.0f} m climb to {takeoff:g} m "
            f"passes within {vehicle.clearance:g} m of a building above it; move --home to open "
            "ground, give the aircraft's steeper --climb-rate, or fly a multirotor"
        )
    run = Leg((plan.start, launch.end), "connection")
    legs = list(plan.legs)
    if legs and len(legs[0].points) >= 2 and legs[0].start == plan.start:
        # The mission flies on from the climb's end (the first leg's start, home, is no
        # waypoint): so does the path the checks as flown see.
        legs[0] = Leg((launch.end, *legs[0].points[1:]), legs[0].kind)
    return replace(plan, legs=(run, *legs), launch_heading_deg=launch.heading_deg)


def launch_reach(vehicle: Vehicle, altitude: float) -> float:
    """How far from home a fixed wing's climb-out and its turn can reach: the climb run
    (:func:`~mavplan.planning.launch.climb_run`) plus a turn's diameter and the clearance.

    Examples
    --------
    >>> launch_reach(Vehicle("fixedwing", 15.0, 50.0, firmware="ardupilot"), 60.0)
    338.0
    """
    takeoff = vehicle.takeoff_altitude or altitude
    return climb_run(vehicle, takeoff) + 2 * vehicle.turn_radius + vehicle.clearance


def _launch(problem: Problem, plan: Plan) -> Launch | None:
    """The launch of ``plan`` from its start, turning onto its first two waypoints."""
    start = plan.start
    ahead = [p for leg in plan.legs for p in leg.points if math.dist(p[:2], start[:2]) > 1e-6]
    takeoff = problem.vehicle.takeoff_altitude or plan.altitude
    rule = flown_rule(problem)
    return choose_launch(start[:2], takeoff, ahead[:2] or [start], problem.vehicle, rule)


def launch_metadata(problem: Problem, plan: Plan) -> dict:
    """The launch figures for the plan's ``mavplan`` block: the heading, the climb-out's length
    and its closest approach to a building above it (None: no building near).

    Examples
    --------
    >>> sorted(launch_metadata(problem, plan))  # doctest: +SKIP
    ['clearance_m', 'climb_out_m', 'heading_deg']
    """
    first = plan.legs[0]
    ahead = [p for leg in plan.legs[1:] for p in leg.points
             if math.dist(p[:2], first.end[:2]) > 1e-6][:2]  # fmt: skip
    _, track = climb_out(plan.start[:2], plan.launch_heading_deg, first.end[2], ahead,
                         problem.vehicle)  # fmt: skip
    clearance = closest_approach(flown_rule(problem), track)
    return {
        "heading_deg": plan.launch_heading_deg,
        "climb_out_m": round(climb_run(problem.vehicle, first.end[2]), 1),
        "clearance_m": round(clearance, 2) if math.isfinite(clearance) else None,
    }


def terrain_problem(
    area: Area,
    obstacles: list[Obstacle],
    imaging: Imaging,
    vehicle: Vehicle,
    home: tuple[float, float] | None,
    seed: int,
    dem: Dem,
    tolerance: float,
    boundary: Polygon | None = None,
) -> tuple[LocalFrame, Problem, GroundModel, StandingObstacles]:
    """The problem in height above ground: the footprint at the lowest height a sweep may fly,
    the ground read from ``dem`` over the flight region (+ D_safe), the obstacles standing on
    it (:mod:`mavplan.planning.terrain`).

    Parameters
    ----------
    area, obstacles, imaging, vehicle, home, seed : as for :func:`plan_survey`.
    dem : the opened DEM. tolerance : the terrain tolerance (m).
    boundary : the region the path may use, or None (:func:`local_problem`).

    Returns
    -------
    (frame, problem in HAG space, ground, obstacles standing on it)

    Examples
    --------
    ``tests/test_terrain.py`` (through ``plan_survey`` and the CLI).
    """
    from .inputs.terrain import prepare_ground

    low = terrain_imaging(imaging, tolerance, vehicle.h_min)
    frame, problem = local_problem(area, obstacles, low, vehicle, home, seed, boundary)
    margin = flight_margin(problem) + vehicle.d_safe + 1.0
    region = flight_boundary(problem).buffer(vehicle.d_safe + 1.0, quad_segs=4)
    what = f"the AOI plus a {margin:.0f} m margin" + (" and the way to home" if home else "")
    ground = prepare_ground(dem, frame, region, what)
    standing = standing_obstacles(problem.obstacles, ground, vehicle.d_safe, tolerance)
    return frame, replace(problem, obstacles=standing.planning), ground, standing


def drape_plan(
    plan: Plan,
    problem: Problem,
    imaging: Imaging,
    ground: GroundModel,
    standing: StandingObstacles,
    tolerance: float,
) -> tuple[Plan, TerrainSurvey]:
    """``plan`` (height above ground) draped on ``ground`` (AMSL), checked against the
    obstacles' real tops; ``imaging`` is the camera at the survey altitude (trigger distances).

    Parameters
    ----------
    plan, problem : the planner's plan and the HAG problem it solved.
    imaging : the camera at the survey altitude. ground, standing : from
        :func:`terrain_problem`. tolerance : the terrain tolerance (m).

    Returns
    -------
    (draped plan, TerrainSurvey)

    Examples
    --------
    ``tests/test_terrain.py`` (through ``plan_survey`` and the CLI).
    """
    vehicle = problem.vehicle
    draped, report = follow_terrain(
        plan, ground, tolerance=tolerance, h_min=vehicle.h_min,
        along_per_m=imaging.footprint_along / imaging.altitude,
        front_overlap=imaging.front_overlap, limits=slope_limits(vehicle),
        tops=standing.tops + tuple(LocalObstacle(Polygon(r), math.inf, "aoi hole")
                                   for r in problem.area.interiors),
        d_safe=vehicle.d_safe,
    )  # fmt: skip
    home_ground = float(ground.heights(np.array([problem.home[0]]), np.array([problem.home[1]]))[0])
    return draped, TerrainSurvey(ground, standing, report, home_ground, tolerance, plan, imaging)


def terrain_metadata(terrain: TerrainSurvey, dem_name: str) -> dict:
    """The terrain figures a ``.plan`` keeps in its ``mavplan`` block (``terrain`` key).

    Parameters
    ----------
    terrain : what draping did. dem_name : the name of the DEM it used.

    Returns
    -------
    dict (see ``docs/formats.md``, terrain following).

    Examples
    --------
    ``mavplan info FILE --json`` shows it under ``survey.terrain``.
    """
    rep = terrain.report

    def pair(values: tuple[float, float]) -> list[float]:
        return [round(float(v), 2) for v in values]

    triggers = rep.sweep_triggers or (0.0,)
    return {
        "dem": dem_name,
        "tolerance_m": round(terrain.tolerance, 3),
        "home_ground_amsl_m": round(terrain.home_ground, 2),
        "ground_amsl_m": pair(rep.ground_range),
        "sweep_height_above_ground_m": pair(rep.sweep_hag),
        "path_height_above_ground_min_m": round(rep.path_hag_min, 2),
        "waypoints_added": rep.waypoints_added,
        "trigger_distance_m": pair((min(triggers), max(triggers))),
    }


# The figures of a survey's block that describe the whole survey, not one of its sorties.
WHOLE_SURVEY_KEYS = ("sweeps", "photos", "free_space_coverage", "turns", "path_overlap_m",
                     "planned_path_length_m", "ground_coverage", "attainable", "ground_m2",
                     "dark_ground_m2", "dark_ground", "pockets_flown", "from_above")  # fmt: skip


def survey_sorties(
    survey: Survey,
    limits: SortieLimits,
    *,
    home_alt_amsl: float = 0.0,
    end_action: EndAction = "rtl",
) -> list[Sortie]:
    """``survey`` cut into sorties within ``limits``
    (:func:`mavplan.mission.sorties.plan_sorties`); one sortie, the survey's own mission, when
    it fits. Each sortie's ``mavplan`` block is the survey's, with ``sortie`` [k, of n] and
    without the figures of the whole survey (coverage, photos, dark ground); a
    terrain-following survey is cut in height above ground and each sortie draped
    (:class:`SortieDrape`), its block's ``terrain`` figures its own.

    Parameters
    ----------
    survey : the planned survey (:func:`plan_survey`).
    limits : the endurance, reserve and item limit.
    home_alt_amsl, end_action : as for the survey's mission.

    Returns
    -------
    The sorties in flight order.

    Examples
    --------
    ``tests/test_sorties.py`` and ``tests/test_terrain.py`` (through the CLI).
    """
    plan, terrain = _cut_plan(survey)
    sorties = plan_sorties(survey.problem, plan, survey.frame, survey.mission, limits,
                           home_alt_amsl=home_alt_amsl, end_action=end_action,
                           terrain=terrain,
                           with_fence=bool(survey.mission.fence_polygons))  # fmt: skip
    if len(sorties) == 1:
        return [replace(sorties[0], plan=survey.plan, mission=survey.mission)]
    return [_labelled(survey, s, sortie=[k, len(sorties)]) for k, s in enumerate(sorties, 1)]


def survey_fleet(
    survey: Survey,
    limits: SortieLimits,
    vehicles: int,
    *,
    home_alt_amsl: float = 0.0,
    end_action: EndAction = "rtl",
) -> list[list[Sortie]]:
    """``survey`` shared among ``vehicles`` flying at once (:func:`mavplan.mission.fleet.
    plan_fleet`): per vehicle its sorties, each with ``vehicle`` [v, of K] and ``sortie``
    [k, of that vehicle's n] in its block (as :func:`survey_sorties` writes it)."""
    plan, terrain = _cut_plan(survey)
    fleet = plan_fleet(survey.problem, plan, survey.frame, survey.mission, limits, vehicles,
                       home_alt_amsl=home_alt_amsl, end_action=end_action,
                       terrain=terrain)  # fmt: skip
    return [[_labelled(survey, s, vehicle=[v, len(fleet)], sortie=[k, len(own)])
             for k, s in enumerate(own, 1)] for v, own in enumerate(fleet, 1)]  # fmt: skip


@dataclass(frozen=True)
class SortieDrape:
    """The terrain stage of a terrain-following survey's sorties
    (:class:`mavplan.mission.sorties.SortieTerrain`): a sortie's plan in height above ground
    draped as the survey was (:func:`drape_plan`: its ground, camera, tolerance, obstacles).

    Examples
    --------
    >>> stage = SortieDrape(survey.problem, survey.terrain)     # doctest: +SKIP
    >>> stage.drape(survey.terrain.plan)[0].altitude_frame      # doctest: +SKIP
    'amsl'
    """

    problem: Problem
    terrain: TerrainSurvey

    def drape(self, plan: Plan) -> tuple[Plan, TerrainReport]:
        """``plan`` draped, and what draping did."""
        t = self.terrain
        draped, again = drape_plan(plan, self.problem, t.imaging, t.ground, t.obstacles,
                                   t.tolerance)  # fmt: skip
        return draped, again.report

    def rise(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """The ground's height over home's at ENU (x, y)."""
        return self.terrain.ground.heights(np.asarray(x), np.asarray(y)) - self.terrain.home_ground


def _cut_plan(survey: Survey) -> tuple[Plan, SortieDrape | None]:
    """The plan sorties are cut from (before draping, for a terrain-following survey) and the
    stage each sortie then goes through."""
    if survey.terrain is None:
        return survey.plan, None
    return survey.terrain.plan, SortieDrape(survey.problem, survey.terrain)


def _labelled(survey: Survey, one: Sortie, **labels: list[int]) -> Sortie:
    """``one`` with the survey's block, less its whole-survey figures, plus ``labels``; a draped
    sortie's ``terrain`` figures are its own."""
    base = {k: v for k, v in survey.mission.metadata.items() if k not in WHOLE_SURVEY_KEYS}
    if one.terrain is not None and survey.terrain is not None:
        own = replace(survey.terrain, report=one.terrain)
        base["terrain"] = terrain_metadata(own, str(base.get("terrain", {}).get("dem", "")))
    return replace(one, mission=replace(one.mission, metadata={**base, **labels}))


class StageProgress:
    """Stages of a job on a progress line, each drawn only once it has run ``after_s``.

    ``with stages("planning"): ...`` runs one stage; a stage still running after ``after_s``
    (1 s) is drawn as ``planning [######..................] 1/4  25%`` (stages done of
    ``total``), and drawn again when it ends, so quick jobs print nothing. The first draw comes
    from a timer thread; the lock keeps it from racing the stage's end, and ``progress`` is
    never called by two threads at once.
    """

    def __init__(self, progress: Progress | None, total: int, after_s: float | None = None):
        self.progress = progress
        self.total = total
        self.after_s = STAGE_PROGRESS_AFTER_S if after_s is None else after_s
        self.done = 0
        self._lock = threading.Lock()

    @contextmanager
    def __call__(self, name: str) -> Iterator[None]:
        if self.progress is None:
            yield
            self.done += 1
            return
        state = {"drawn": False, "ended": False}

        def show() -> None:
            with self._lock:
                if not state["ended"]:
                    self.progress(name, self.done, self.total)
                    state["drawn"] = True

        timer = threading.Timer(self.after_s, show)
        timer.daemon = True
        timer.start()
        try:
            yield
        finally:
            with self._lock:
                state["ended"] = True
                timer.cancel()
            self.done += 1
            if state["drawn"]:
                self.progress(name, self.done, self.total)


def survey_metadata(
    problem: Problem,
    plan: Plan,
    metrics: PlanMetrics,
    area: Area | None = None,
    frame: LocalFrame | None = None,
    space: FreeSpaceModel | None = None,
) -> dict:
    """What a mission file cannot say in MAVLink terms but a surveyor wants to see again.

    With ground coverage in ``metrics``: its figures, and with ``frame`` (the plan's ENU frame)
    the dark ground's polygons by reason (``dark_ground``, [lat, lon] rings, outer ring first)
    for previews. With the problem's free ``space``: how many pockets (courtyards) the plan
    flies into over the roofs (``pockets_flown``, when it could reach any)."""
    img = problem.imaging
    limits = problem.vehicle.limits

    def r(x: float, nd: int = 3) -> float:
        return round(float(x), nd)

    data = {
        "mavplan_version": __version__,
        "planner": plan.planner,
        "seed": problem.seed,
        "area_m2": r(problem.area.area, 1),
        "altitude_m": r(img.altitude),
        "footprint_m": [r(img.footprint_across), r(img.footprint_along)],
        "side_overlap_pct": r(img.side_overlap),
        "front_overlap_pct": r(img.front_overlap),
        "spacing_m": r(img.spacing),
        "trigger_distance_m": r(img.trigger_distance),
        "direction_deg": r(plan.direction_deg, 2),
        "d_safe_m": r(problem.vehicle.d_safe),
        # The vehicle settings the items do not hold, for a re-plan with the same (mavplan check).
        "turn_radius_m": r(problem.vehicle.turn_radius),
        "h_min_m": r(problem.vehicle.h_min),
        "h_max_m": r(problem.vehicle.h_max),
        # How the autopilot flies it, as planned (issue 15: the plan is what the vehicle can fly).
        "tracking_margin_m": r(limits.tracking_margin),
        "acceptance_radius_m": r(limits.acceptance_radius),
        "climb_rate_mps": r(limits.climb_rate),
        "sink_rate_mps": r(limits.sink_rate),
        # Whether it climbs over buildings too tall to overfly (connections, courtyards).
        "roof_crossing": problem.vehicle.roof_crossing,
        "sweeps": metrics.sweeps,
        "photos": metrics.photos,
        "free_space_coverage": r(metrics.free_space_coverage or 0.0, 4),
        "turns": metrics.turns,
        "path_overlap_m": r(metrics.path_overlap_m, 1),
        "planned_path_length_m": r(metrics.path_length_m, 1),
        "obstacles_blocking": len(problem.blocking_obstacles()),
    }
    if space is not None and not space.over_roofs.is_empty:
        data["pockets_flown"] = pockets_flown(plan, space.over_roofs)
    if space is not None and space.from_above:
        data["from_above"] = from_above_metadata(plan, space, img.gsd_cm)
    ground = metrics.ground
    if ground is not None:
        data["ground_coverage"] = r(ground.ground_coverage, 4)
        data["attainable"] = r(ground.attainable, 4)
        data["ground_m2"] = r(ground.ground_m2, 1)
        data["dark_ground_m2"] = {reason: r(getattr(ground, f"dark_{reason}_m2"), 1)
                                  for reason in DARK_REASONS}  # fmt: skip
        if frame is not None and ground.dark is not None:
            data["dark_ground"] = {reason: latlon_polygons(getattr(ground.dark, reason), frame)
                                   for reason in DARK_REASONS}  # fmt: skip
    if problem.vehicle.is_fixed_wing and plan.altitude_frame == "home":
        data["flown"] = flown_metadata(problem, plan, frame)
    if plan.launch_heading_deg is not None:
        data["launch_heading_deg"] = plan.launch_heading_deg
        data["launch"] = launch_metadata(problem, plan)
    if frame is not None:
        data["keep_out_zones"] = keep_out_metadata(problem, plan, frame)
    if area is not None:  # [lat, lon] like every polygon in a .plan; outer ring only
        data["aoi"] = [[round(lat, 8), round(lon, 8)] for lon, lat in area.polygon.exterior.coords]
    if img.gsd_cm is not None:
        data["gsd_cm"] = r(img.gsd_cm, 4)
    if img.camera is not None:
        data["camera"] = img.camera.name
    return data


def keep_out_metadata(problem: Problem, plan: Plan, frame: LocalFrame) -> list[dict]:
    """The ground the plan keeps out of, as planned, for ``mavplan check`` and its re-fly
    (the geofence's keep-outs may be enlarged, merged or left out to fit the autopilot's
    fence store, :mod:`mavplan.mission.fence`): every building flown round and no-fly zone
    (:meth:`~mavplan.planning.problem.Problem.blocking_obstacles`) and AOI hole within D_safe
    of the flight boundary, each ``{"rings": [outer, holes…] of [lat, lon], "height_m": metres
    above the ground or None (a no-fly zone, an AOI hole), "name": …}``.

    Parameters
    ----------
    problem, plan
        The planned survey (ENU in ``frame``).
    frame
        The plan's ENU frame.

    Returns
    -------
    list of dict
        One entry per polygon kept out of, for the ``mavplan`` block.

    Examples
    --------
    >>> zones = keep_out_metadata(problem, plan, frame)        # doctest: +SKIP
    >>> zones[0]["height_m"], len(zones[0]["rings"][0])         # doctest: +SKIP
    (55.0, 5)
    """
    near = plan.boundary.buffer(problem.vehicle.d_safe)
    holes = [LocalObstacle(Polygon(ring), math.inf, "aoi hole") for ring in problem.area.interiors]
    out = []
    for zone in [*problem.blocking_obstacles(), *holes]:
        for poly in polygons_of(zone.footprint):
            if not poly.intersects(near):
                continue
            rings = []
            for ring in (poly.exterior, *poly.interiors):
                coords = np.asarray(ring.coords)
                lon, lat = frame.surface_to_geodetic(coords[:, 0], coords[:, 1])
                rings.append([[round(float(a), 8), round(float(b), 8)]
                              for a, b in zip(np.atleast_1d(lat), np.atleast_1d(lon))])  # fmt: skip
            height = None if math.isinf(zone.height) else round(float(zone.height), 3)
            out.append({"rings": rings, "height_m": height, "name": zone.name})
    return out


def from_above_metadata(plan: Plan, space: FreeSpaceModel, gsd_cm: float | None) -> dict:
    """The courtyards ``plan`` images from above the roofs (``space.from_above``): how many
    (``courtyards``), the lowest and highest altitude of their sweeps (``altitude_m``) and the
    coarsest GSD there (``gsd_cm``: the survey's ``gsd_cm`` × height / survey altitude; left out
    without a GSD).

    Examples
    --------
    >>> from shapely.geometry import box
    >>> from mavplan.model import Leg
    >>> from types import SimpleNamespace
    >>> from mavplan.planning.free_space import RoofPocket
    >>> leg = Leg(((1.0, 1.0, 45.0), (2.0, 1.0, 45.0)), "sweep")
    >>> plan = Plan((leg,), leg.start, leg.end, 30.0, 20.0, 30.0, (20.0, 30.0), "x", 0.0,
    ...             box(0, 0, 9, 9))
    >>> space = SimpleNamespace(from_above=(RoofPocket(box(0, 0, 3, 3), 45.0),))
    >>> from_above_metadata(plan, space, 0.8)
    {'courtyards': 1, 'altitude_m': [45.0, 45.0], 'gsd_cm': 1.2}
    """
    grounds = shapely.union_all([y.ground for y in space.from_above])
    data: dict = {"courtyards": pockets_flown(plan, grounds)}
    high = [(s.a[2], k) for s, k in zip(plan.sweeps, plan.footprint_scales) if k > 1]
    if high:
        data["altitude_m"] = [round(min(z for z, _ in high), 1), round(max(z for z, _ in high), 1)]
        if gsd_cm is not None:
            data["gsd_cm"] = round(gsd_cm * max(k for _, k in high), 4)
    return data


def pockets_flown(plan: Plan, pockets: BaseGeometry) -> int:
    """How many of the ``pockets`` (the flight space reached over the roofs) hold a sweep of
    ``plan``.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> from mavplan.model import Leg
    >>> leg = Leg(((1.0, 1.0, 30.0), (2.0, 1.0, 30.0)), "sweep")
    >>> plan = Plan((leg,), leg.start, leg.end, 30.0, 20.0, 30.0, (20.0, 30.0), "x", 0.0,
    ...             box(0, 0, 9, 9))
    >>> pockets_flown(plan, shapely.MultiPolygon([box(0, 0, 3, 3), box(5, 5, 8, 8)]))
    1
    """
    parts = np.asarray(polygons_of(pockets), dtype=object)
    if not len(parts) or not plan.sweeps:
        return 0
    mids = shapely.points([s.midpoint[:2] for s in plan.sweeps])
    _, part = shapely.STRtree(parts).query(mids, predicate="within")
    return len(set(part.tolist()))


def flown_metadata(problem: Problem, plan: Plan, frame: LocalFrame | None) -> dict:
    """A fixed wing's path as flown (:func:`~mavplan.planning.turns.flown_report`): the metres
    of its flown track within D_safe of buildings and inside them, and where (``at``: [lat, lon]
    of a point of each unflyable connection, given ``frame``)."""
    report = flown_report(problem, plan.legs)
    out = {
        "breach_m": round(report["breach_m"], 1),
        "inside_buildings_m": round(report["inside_m"], 1),
        "buildings": report["obstacles"],
        "unflyable_connections": len(report["connections"]),
        "flown_turns": problem.vehicle.flown_turns,
        "sweeps_dropped": plan.dropped_sweeps,
        "replan_dark_share": round(plan.replan_dark_share, 4),
        "beyond_budget": plan.replan_dark_share > REPLAN_COVERAGE_BUDGET + 1e-9,
    }
    if frame is not None and report["at"]:
        xs, ys = zip(*report["at"])
        lon, lat = frame.surface_to_geodetic(np.asarray(xs), np.asarray(ys))
        out["at"] = [[round(float(a), 7), round(float(o), 7)]
                     for a, o in zip(np.atleast_1d(lat), np.atleast_1d(lon))]  # fmt: skip
    return out


def latlon_polygons(geom, frame: LocalFrame) -> list[list[list[list[float]]]]:
    """The polygons of an ENU geometry as [lat, lon] rings (outer ring, then holes), for a file.

    Simplified by :data:`DARK_SIMPLIFY_M` and without pieces under :data:`DARK_MIN_PIECE_M2`
    (float noise of the polygon operations): a drawing, not a measurement."""
    parts = [p for p in polygons_of(shapely.simplify(geom, DARK_SIMPLIFY_M))
             if p.area >= DARK_MIN_PIECE_M2]  # fmt: skip
    out = []
    for poly in polygons_of(frame.geometry_to_lonlat(shapely.MultiPolygon(parts))):
        rings = [poly.exterior, *poly.interiors]
        out.append([[[round(lat, 8), round(lon, 8)] for lon, lat in ring.coords] for ring in rings])
    return out


def _check_altitude(altitude: float, vehicle: Vehicle) -> None:
    if not math.isfinite(altitude) or altitude <= 0:
        raise InputError(f"altitude must be a positive number of metres, got {altitude}")
    if altitude > vehicle.h_max:
        raise InputError(
            f"altitude {altitude:g} m is above H_max {vehicle.h_max:g} m; fly lower or raise --hmax"
        )
    if altitude < vehicle.h_min:
        raise InputError(
            f"altitude {altitude:g} m is below H_min {vehicle.h_min:g} m; "
            "fly higher or lower --hmin"
        )


def _check_footprint(problem: Problem) -> None:
    """Refuse a footprint that swallows the whole AOI (one photo would do; likely a unit slip)."""
    outer = Polygon(problem.area.exterior)
    angle = minimum_width_direction(outer)
    width, length = widths_for_directions(outer, np.array([angle, angle + math.pi / 2]))
    img = problem.imaging
    if img.footprint_across >= width and img.footprint_along >= length:
        raise InputError(
            f"the camera footprint ({img.footprint_across:.0f} x {img.footprint_along:.0f} m) is "
            f"larger than the AOI ({width:.0f} x {length:.0f} m); fly lower or use a larger area"
        )
    if outer.distance(Point(problem.home)) > 20_000:
        raise InputError("home is more than 20 km from the AOI; check --home (LAT,LON)")
