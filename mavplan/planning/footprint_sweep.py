"""The paper's planner ("mavplan"): footprint sweep fitting with an ACO visiting sequence.

Majeed & Lee, "coverage flight path planning based on footprint sweep fitting", §3.1–3.7, one
stage per module or package (this module only composes them):

=====================  ==========================================  ===========================
§3.1 environment       buildings → 3D prisms                       :mod:`.environment` (package)
§3.2 free space        D_safe enlargement, clustering, H_min        :mod:`.free_space` (package)
§3.3 direction         spans H_s/V_s, free-space tendency, cost     :mod:`.direction` (package)
§3.4 sweep fitting     footprint-wide sweeps, completion            :mod:`.sweep_fitting`
                       passes beside walls                          :mod:`.sweep_fitting`
§3.5 visiting order    TSP over sweeps by ant colony optimisation   :mod:`.sequence` (package)
§3.6 waypoint graph    left / right / top avoidance (Eq. 7–8)       :mod:`.waypoint_graph` (package)
§3.7 path search       p → sweeps → q, lead-ins for fixed-wing      :mod:`.path_search` (package)
=====================  ==========================================  ===========================

:data:`PAPER` runs the stages as the paper describes them (box obstacles, direction along the
larger span, ACO on Euclidean distances, no polish, no coverage completion); :data:`DEFAULT`
adds what measured better (true footprints, direction chosen by cost among candidates and per
region, coverage completion, wall passes, pockets reached over the roofs, 2-opt/or-opt polish);
see ``benchmarks/ablation.py``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np
import shapely
import shapely.affinity
from shapely.geometry import Polygon

from ..errors import PlanningError
from ..model import Leg, Plan
from .direction import (
    Bands,
    CostRanked,
    DirectionProblem,
    candidate_directions,
    direction_regions,
    heading_deg,
    span_direction,
    turn_cost_m,
)
from .environment import ObstacleModelName, environment_model
from .flyable import flyable_or_dropped, flyable_path, remembered, with_turn_room
from .free_space import FreeSpaceModel, extract_free_space, require_survey
from .path_search import (
    assemble_plan,
    build_path,
    clearance_obstacles,
    edge_reach,
    stage_clock,
    with_roof_pockets,
)
from .problem import Problem
from .sequence import (
    AntColony,
    DefaultOrderer,
    SequenceProblem,
    SweepOrder,
    SweepOrderer,
    Zamboni,
    zamboni_gap,
)
from .spacing import spacing_radius
from .sweep_fitting import complete_coverage, fit_band_sweeps
from .sweep_fitting.from_above import sweeps_from_above
from .sweep_fitting.wall_passes import (
    WALL_PASS_DARK_SHARE,
    WALL_PASS_MIN_DARK_PHOTOS,
    wall_passes,
)
from .waypoint_graph import (
    DubinsConnections,
    FreeSpace,
    GraphContext,
    WaypointGraph,
    free_space,
    graph_context,
)
from .waypoint_graph.dubins import turn_room

XY = tuple[float, float]
Segment = tuple[XY, XY]



@dataclass(frozen=True)
class SweepPlannerConfig:
    """Choices between the paper's variant of each stage and mavplan's."""

    obstacle_model: ObstacleModelName = "footprint"
    direction: Literal["span", "best"] = "best"
    per_region: bool = True
    complete_coverage: bool = True
    # The visiting-sequence stage (§3.5) of a multirotor; a fixed wing flies the gap pattern.
    sequence: SweepOrderer = field(default_factory=DefaultOrderer)
    # The zone-crossing penalty made routes longer than plain Euclidean costs
    # (benchmarks/ablation.py), so it is off by default; kept to compare.
    obstacle_aware_order: bool = False
    # Camera-on passes along the D_safe boundary where the sweeps leave ground beside a wall
    # dark (multirotor): those imaging at least wall_pass_min_dark_photos footprints of it,
    # then the most imaging others until the ground left dark exceeds the ground out of reach
    # by at most wall_pass_dark_share of the ground (:mod:`.sweep_fitting.wall_passes`).
    wall_passes: bool = True
    wall_pass_min_dark_photos: float = WALL_PASS_MIN_DARK_PHOTOS
    wall_pass_dark_share: float = WALL_PASS_DARK_SHARE
    # Courtyards and other pockets walled in by buildings too tall to overfly: flown into over
    # the roofs (top avoidance, §3.6) and surveyed at survey altitude where the vehicle may
    # cross roofs (Vehicle.roof_crossing; FreeSpaceModel.over_roofs).
    pockets: bool = True


# The share of the target a fixed wing's re-planning as flown (planning/flyable.py) may give up
# to pull back or drop sweeps whose turns it cannot fly; breaches it cannot remove within it
# are reported.
REPLAN_COVERAGE_BUDGET = 0.005

DEFAULT = SweepPlannerConfig()
PAPER = SweepPlannerConfig(
    obstacle_model="box",
    direction="span",
    per_region=False,
    complete_coverage=False,
    sequence=AntColony(),
    obstacle_aware_order=False,
    wall_passes=False,
    pockets=False,
)


class FootprintSweepPlanner:
    """The paper's pipeline; ``name`` is what ``--planner`` takes."""

    def __init__(self, config: SweepPlannerConfig = DEFAULT, name: str = "mavplan") -> None:
        self.config = config
        self.name = name

    def plan(self, problem: Problem) -> Plan:
        return plan_footprint_sweeps(problem, self.config, self.name)


def plan_footprint_sweeps(
    problem: Problem, config: SweepPlannerConfig = DEFAULT, name: str = "mavplan"
) -> Plan:
    timings, lap = stage_clock()

    modelled = environment_model(problem, config.obstacle_model)
    lap("environment")
    fs = extract_free_space(modelled)
    if config.pockets:
        fs = fs.with_pockets()
    require_survey(fs)
    lap("free_space")

    img = problem.imaging
    reach = edge_reach(problem)
    regions = direction_regions(fs.target, config.per_region)
    fitted: list[tuple[float, list[list[Segment]]]] = []
    for region in regions:
        fitted.append(_best_direction(region, fs, problem, config, reach))
    lap("direction")

    bands = [band for _, region_bands in fitted for band in region_bands]
    sweeps = [s for band in bands for s in band]
    turnable = [False] * len(sweeps)  # per sweep: a spot sweep the path may turn

    if config.complete_coverage:
        extra, turns = complete_coverage(
            fs.reachable, fs.flight, sweeps, img.spacing, img.footprint_across, reach
        )
        sweeps += extra
        turnable += turns
    if config.wall_passes and not problem.vehicle.is_fixed_wing:
        photo_m2 = img.footprint_across * img.footprint_along
        found = wall_passes(fs, sweeps, img.footprint_across, reach,
                            config.wall_pass_min_dark_photos * photo_m2,
                            config.wall_pass_dark_share,
                            min(img.footprint_across, img.footprint_along) / 2,
                            spacing_radius(problem.vehicle), turnable)  # fmt: skip
        # Only spot sweeps of completion are dropped: the band sweeps stay the bands' prefix.
        dropped = set(found.dropped)
        keep = [k for k in range(len(sweeps)) if k not in dropped]
        sweeps = [sweeps[k] for k in keep] + found.passes
        turnable = [turnable[k] for k in keep] + [False] * len(found.passes)
    if not sweeps:
        raise PlanningError("no sweep fits in the free space; lower the altitude or --dsafe")
    lap("sweep_fitting")

    # The waypoint graph's context: the flight space prepared for queries, the clearance
    # rule's obstacles, the clusters' hulls and tops.
    space = free_space(fs.flight)
    obstacles = clearance_obstacles(modelled)
    ctx = graph_context(modelled, space, obstacles, model=fs)
    lap("waypoint_graph_setup")
    order = _visiting_sequence(problem, config, bands, sweeps, fs)
    ordered = order.apply(sweeps)
    # A fixed wing flies its gap pattern as ordered: it turns no sweep.
    turnable_in_order = [] if problem.vehicle.is_fixed_wing else [turnable[i] for i in order.index]
    lap("sequence")

    dropped, dark = 0, 0.0
    if problem.vehicle.is_fixed_wing and problem.vehicle.flown_turns == "replan":
        legs, dropped, dark = _replanned_as_flown(problem, ordered, space, ctx, fs)
    else:
        legs = build_path(problem, ordered, space, WaypointGraph(ctx), turnable_in_order)
        if config.pockets and fs.from_above:
            legs = with_roof_pockets(problem, legs, _from_above(problem, fs), obstacles)
    lap("path_search")

    main_direction = fitted[0][0] if fitted else 0.0
    plan = assemble_plan(
        problem, legs, fs, planner=name, direction_deg=heading_deg(main_direction),
        timings=timings,
    )
    if any(k != 1.0 for k in plan.footprint_scales):  # each sweep's trigger distance
        plan = replace(plan, sweep_triggers=tuple(plan.trigger_distance * k
                                                  for k in plan.footprint_scales))  # fmt: skip
    if dropped or dark > 0:
        plan = replace(plan, dropped_sweeps=dropped, replan_dark_share=dark)
    return plan


def _replanned_as_flown(
    problem: Problem, ordered: list[Segment], space: FreeSpace, ctx: GraphContext,
    fs: FreeSpaceModel,
) -> tuple[tuple[Leg, ...], int, float]:
    """A fixed wing's path re-planned until it is flyable as flown (the turns at sweep ends
    need room). First as fitted, with polyline connections, sweep ends pulled back or dropped
    within :data:`REPLAN_COVERAGE_BUDGET` (:func:`.flyable.flyable_path`); what that leaves
    unflyable is planned again turn-aware: sweep ends pulled back until the aircraft has room
    to turn (:func:`.flyable.with_turn_room`), Dubins connections between the sweeps' poses
    where one is flown clear, the budget again, then beyond it until nothing breaks the rule
    (:func:`.flyable.flyable_or_dropped`). The polyline path is kept where it is flyable:
    ArduPlane SITL flies its lead-ins and corners as the flown model does, a Dubins loop of
    its waypoints wider. Returns the legs, the sweeps dropped and the share of the target the
    re-planning left dark."""
    cover = _imaged_ground(problem, fs.target)
    budget = REPLAN_COVERAGE_BUDGET * fs.target.area
    polylines = remembered(WaypointGraph(ctx))
    flyable = flyable_path(problem, ordered, lambda s: build_path(problem, s, space, polylines),
                           cover=cover, budget=budget)  # fmt: skip
    if flyable.breaches:
        routes = remembered(DubinsConnections(ctx, polylines))

        def build(sweeps: list[Segment]) -> tuple[Leg, ...]:
            return build_path(problem, sweeps, space, routes, poses=True)

        roomy, trimmed = with_turn_room(problem, lambda poses: turn_room(ctx, poses), ordered)
        flyable = flyable_path(problem, roomy, build, cover=cover, budget=budget)
        flyable = flyable_or_dropped(problem, replace(flyable, dropped=flyable.dropped + trimmed),
                                     build, cover)  # fmt: skip
    if not any(leg.kind == "sweep" for leg in flyable.legs):
        raise PlanningError(
            "no sweep here can be flown by a fixed wing as flown (its turns enter D_safe "
            "zones); fly above the roofs, use --flown-turns report, or a multirotor"
        )
    dark = max(0.0, cover(list(ordered)) - cover(flyable.sweeps)) / fs.target.area
    return flyable.legs, flyable.dropped, dark


def _from_above(problem: Problem, fs: FreeSpaceModel) -> list[tuple[float, list[Segment]]]:
    """Per courtyard imaged from above the roofs, its altitude and its sweeps there."""
    img = problem.imaging
    footprint = (img.footprint_across, img.footprint_along)
    radius = spacing_radius(problem.vehicle)
    return [(y.altitude, sweeps_from_above(y, problem.altitude, img.spacing, footprint, radius))
            for y in fs.from_above]  # fmt: skip


def _best_direction(
    region: Polygon,
    fs: FreeSpaceModel,
    problem: Problem,
    config: SweepPlannerConfig,
    reach: float,
) -> tuple[float, list[list[Segment]]]:
    spacing = problem.imaging.spacing
    if config.direction == "span":
        angle = span_direction(fs.aoi)
        return angle, fit_band_sweeps(region, fs.flight, angle, spacing, reach, grid=fs.aoi)
    turn_m = turn_cost_m(problem.vehicle.cruise_speed)
    nearby_clusters = [c for c in fs.clusters if c.intersects(region)]
    candidates = candidate_directions(region, [region, *nearby_clusters])

    def fit(k: int) -> list[list[Segment]]:
        # One band grid over the AOI per direction: neighbouring regions' sweeps line up.
        return fit_band_sweeps(region, fs.flight, candidates[k], spacing, reach, grid=fs.aoi)

    def fit_all(shortlist: Sequence[int]) -> list[Bands]:
        return [fit(k) for k in shortlist]

    stage = DirectionProblem(region, tuple(candidates), spacing, reach, turn_m)
    chosen = CostRanked().choose(stage, fit_all)
    return chosen.angle, chosen.bands


def _visiting_sequence(
    problem: Problem,
    config: SweepPlannerConfig,
    bands: list[list[Segment]],
    sweeps: list[Segment],
    fs: FreeSpaceModel,
) -> SweepOrder:
    """Order and direction of the sweeps (§3.5): ``config.sequence`` for a multirotor, the
    Zamboni gap pattern with g = ⌈2R / spacing⌉ for a fixed wing (§3.6, Fig. 7b)."""
    near = max(200.0, 10 * problem.imaging.spacing)
    cost = _obstacle_aware_cost(fs, near) if config.obstacle_aware_order else None
    sizes = tuple(len(band) for band in bands)
    stage = SequenceProblem(np.asarray(sweeps, float), problem.home, problem.home, cost, sizes)
    orderer: SweepOrderer = config.sequence
    if problem.vehicle.is_fixed_wing:
        orderer = Zamboni(zamboni_gap(problem.vehicle.turn_radius, problem.imaging.spacing))
    return orderer.order(stage)


def _imaged_ground(problem: Problem, target: Polygon):
    """The area of ``target`` that a list of sweeps (pairs of end points) images: each sweep's
    footprint strip, the footprint's width across and half its length beyond either end."""
    img = problem.imaging
    half_across, half_along = img.footprint_across / 2, img.footprint_along / 2
    shapely.prepare(target)

    def area(sweeps: list) -> float:
        strips = []
        for a, b in sweeps:
            (ax, ay), (bx, by) = a[:2], b[:2]
            length = math.hypot(bx - ax, by - ay)
            if length <= 0:
                continue
            ux, uy = (bx - ax) / length, (by - ay) / length
            px, py = -uy * half_across, ux * half_across
            sx, sy = ax - ux * half_along, ay - uy * half_along
            ex, ey = bx + ux * half_along, by + uy * half_along
            strips.append(Polygon([(sx + px, sy + py), (ex + px, ey + py), (ex - px, ey - py),
                                   (sx - px, sy - py)]))  # fmt: skip
        if not strips:
            return 0.0
        return float(shapely.intersection(shapely.union_all(strips), target).area)

    return area


def _obstacle_aware_cost(fs: FreeSpaceModel, near_m: float):
    """Connection cost for ordering: the straight distance, plus for every obstacle zone the
    straight line crosses the detour around it, estimated as (π/2 − 1) × the zone's equivalent
    diameter (half way round a round obstacle instead of straight through it).

    Only pairs closer than ``near_m`` are checked: ACO's visibility 1/d makes far transitions
    rare, and checking all (2N)² pairs of a 600-sweep city would cost seconds. Exact detours are
    computed later by the waypoint graph.
    """
    clusters = np.asarray(fs.clusters, dtype=object)
    if len(clusters) == 0:
        return None
    tree = shapely.STRtree(clusters)
    detour = (math.pi / 2 - 1) * 2 * np.sqrt(shapely.area(clusters) / math.pi)

    def cost(exits: np.ndarray, entries: np.ndarray) -> np.ndarray:
        d = np.hypot(*(entries[:, :2] - exits[:, :2]).T)
        near = np.flatnonzero((d <= near_m) & (d > 0))
        if len(near) == 0:
            return d
        lines = shapely.linestrings(np.stack([exits[near, :2], entries[near, :2]], axis=1))
        line_idx, cluster_idx = tree.query(lines, predicate="intersects")
        out = d.copy()
        np.add.at(out, near[line_idx], detour[cluster_idx])
        return out

    return cost
