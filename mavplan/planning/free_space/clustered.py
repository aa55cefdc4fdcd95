"""The free space of the paper (§3.2) as mavplan computes it: keep-out zones enlarged and clustered.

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

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from ..clearance import CLIMB_MARGIN_M
from ..problem import Problem, polygons_of
from .base import FreeSpaceModel, PocketGate, RoofPocket
from .boundary import flight_boundary
from .inflation import inflate

# Enlarged obstacles closer than this are one cluster: a gap that narrow between two D_safe zones
# is not a passage worth planning through (GPS error alone is ~1-2 m).
MIN_PASSAGE_M = 2.0
# A courtyard too narrow to fly in is imaged from above the roofs when at least this much of its
# ground is out of the camera's reach at survey altitude (smaller enclosed gaps are not worth a
# climb over the roofs)...
MIN_YARD_DARK_M2 = 20.0
# ... and its ground fills at least this share of its convex hull: from a nadir camera over a
# convex courtyard no wall hides its ground; round the corner of an L-shaped one, one would.
MIN_YARD_CONVEXITY = 0.9


@dataclass(frozen=True)
class ClusteredFreeSpace:
    """The free-space stage: keep-out footprints enlarged by D_safe and clustered, passages
    narrower than ``min_passage`` closed (0: only overlapping zones merge, as in the paper).

    Examples
    --------
    >>> ClusteredFreeSpace().min_passage
    2.0
    """

    min_passage: float = MIN_PASSAGE_M
    min_yard_dark_m2: float = MIN_YARD_DARK_M2
    min_yard_convexity: float = MIN_YARD_CONVEXITY

    def extract(self, problem: Problem) -> FreeSpaceModel:
        """:func:`extract_free_space` of ``problem``."""
        return extract_free_space(
            problem, self.min_passage, self.min_yard_dark_m2, self.min_yard_convexity
        )


def extract_free_space(
    problem: Problem,
    min_passage: float = MIN_PASSAGE_M,
    min_yard_dark_m2: float = MIN_YARD_DARK_M2,
    min_yard_convexity: float = MIN_YARD_CONVEXITY,
) -> FreeSpaceModel:
    """The free-space model of ``problem`` (see the module docstring).

    Parameters
    ----------
    problem : the (modelled) planning problem.
    min_passage : enlarged obstacles closer than this (m) are one cluster.
    min_yard_dark_m2, min_yard_convexity : a courtyard too narrow to fly in is imaged from above
        the roofs (``from_above``) when this much of its ground (m²) is out of reach at survey
        altitude and its ground fills this share of its convex hull.

    Returns
    -------
    The model every later stage plans in.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> from mavplan.camera import Imaging
    >>> from mavplan.model import Vehicle
    >>> from mavplan.planning.problem import LocalObstacle
    >>> tower = LocalObstacle(box(40, 40, 60, 60), 100.0)
    >>> p = Problem(box(0, 0, 100, 100), (tower,), (0.0, 0.0), Imaging(40, 20, 30, 0, 0), Vehicle())
    >>> fs = extract_free_space(p)
    >>> len(fs.clusters), fs.target.area
    (1, 9600.0)
    """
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
    over_roofs: BaseGeometry = Polygon()
    gates: list[PocketGate] = []
    from_above: tuple[RoofPocket, ...] = ()
    if keep_out:
        flight, pockets = _home_component(boundary.difference(blocked), problem.home)
        free_target = aoi.difference(blocked)
        reachable = _within_reach(free_target, flight, pockets, reach)
        gates = _reached_over_roofs(problem, pockets, min_passage, flight, blocked, boundary)
        reached = [g.pocket for g in gates]
        over_roofs = shapely.union_all(reached) if reached else Polygon()
        others = [p for p in pockets if not any(p is r for r in reached)]
        reachable_over_roofs = (
            _within_reach(free_target, flight.union(over_roofs), others, reach)
            if reached else reachable
        )  # fmt: skip
        yards = _imaged_from_above(problem, raw, flight.union(over_roofs), reach, min_passage,
                                   others)  # fmt: skip
        from_above = tuple(y for y in yards if _worth_imaging(y.ground, flight.union(over_roofs),
                                                              reach, min_yard_dark_m2,
                                                              min_yard_convexity))  # fmt: skip
    else:
        flight, free_target, reachable = boundary, aoi, aoi
        reachable_over_roofs = reachable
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
        over_roofs=over_roofs,
        reachable_over_roofs=reachable_over_roofs,
        gates=tuple(gates),
        from_above=from_above,
    )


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


def _reached_over_roofs(
    problem: Problem,
    pockets: list[Polygon],
    min_passage: float,
    flight: BaseGeometry,
    blocked: BaseGeometry,
    boundary: Polygon,
) -> list[PocketGate]:
    """The gates of the pockets a multirotor reaches over the roofs (§3.6's top avoidance):
    every keep-out footprint walling it in (within the clearance and a closed passage of it) is
    a building whose top + D_safe + :data:`~mavplan.planning.clearance.CLIMB_MARGIN_M` is within
    H_max — not a no-fly zone or a hole of the AOI —, it is at least ``min_passage`` wide
    somewhere (the free space's own rule for a passage; narrower slivers are left out), and it
    has a :class:`PocketGate` (:func:`_gate`: the walls low enough to overfly are not enough if
    every straight way in also crosses a taller member of their cluster). Empty when the vehicle
    does not cross roofs (:attr:`~mavplan.model.Vehicle.roof_crossing`) or is a fixed wing (it
    cannot descend into a courtyard and turn there)."""
    v = problem.vehicle
    if not pockets or not v.roof_crossing or v.is_fixed_wing:
        return []
    holes = [Polygon(ring) for ring in problem.area.interiors]
    blocking = problem.blocking_obstacles()
    walls = np.asarray([*holes, *(o.footprint for o in blocking)], dtype=object)
    heights = np.array([math.inf] * len(holes) + [o.height for o in blocking], float)
    ceiling = v.h_max - v.d_safe - CLIMB_MARGIN_M
    tree = shapely.STRtree(walls)
    near = v.clearance * 1.2 + min_passage + 1.0  # the inflation's factor, rounded up
    room = min_passage / 2
    clusters = _cluster_tops(blocked, tree, heights)
    reached = []
    for pocket in pockets:
        if pocket.buffer(-room, quad_segs=2).is_empty:
            continue  # a sliver, narrower than a passage everywhere
        around = tree.query(pocket, predicate="dwithin", distance=near)
        if len(around) and float(heights[around].max()) <= ceiling:
            gate = _gate(pocket, flight, clusters, boundary, ceiling)
            if gate is not None:
                reached.append(gate)
    return reached


def _cluster_tops(
    blocked: BaseGeometry, walls: shapely.STRtree, heights: np.ndarray
) -> tuple[shapely.STRtree, np.ndarray, np.ndarray]:
    """The clusters of ``blocked`` (a tree over them, the array) and each one's top: its tallest
    member wall (inf when none is found, as the waypoint graph takes it)."""
    parts = np.asarray(polygons_of(blocked), dtype=object)
    tops = np.full(len(parts), -math.inf)
    if len(parts):
        cluster, member = walls.query(parts, predicate="intersects")
        np.maximum.at(tops, cluster, heights[member])
    tops[np.isneginf(tops)] = math.inf
    return shapely.STRtree(parts), parts, tops


# Points this far apart on the pocket's ring (and the flight space's ring near it) are the
# candidate gate ends; at most this many candidate lines are tested, shortest first.
_GATE_STEP_M = 2.0
_GATE_TRIES = 400


def _gate(
    pocket: Polygon,
    flight: BaseGeometry,
    clusters: tuple[shapely.STRtree, np.ndarray, np.ndarray],
    boundary: Polygon,
    ceiling: float,
) -> PocketGate | None:
    """The shortest straight way found between ``flight`` and ``pocket`` that stays inside the
    flight ``boundary`` and crosses only clusters whose top is at most ``ceiling``: candidates
    join each point of the pocket's ring (every :data:`_GATE_STEP_M`) to its nearest point of
    the flight space, and each point of the flight space's ring near the pocket to its nearest
    point of the pocket. None when no candidate is clear."""
    tree, parts, tops = clusters
    gap = float(pocket.distance(flight))
    x0, y0, x1, y1 = pocket.bounds
    grow = 2 * gap + _GATE_STEP_M
    local = shapely.clip_by_rect(flight, x0 - grow, y0 - grow, x1 + grow, y1 + grow)
    if local.is_empty:
        return None
    ins = shapely.points(shapely.get_coordinates(shapely.segmentize(pocket.exterior, _GATE_STEP_M)))
    outs = shapely.points(shapely.get_coordinates(shapely.segmentize(
        shapely.boundary(local), _GATE_STEP_M)))  # fmt: skip
    lines = np.concatenate([
        shapely.shortest_line(ins, local), shapely.shortest_line(outs, pocket)
    ])  # fmt: skip
    lines = lines[np.argsort(shapely.length(lines), kind="stable")][:_GATE_TRIES]
    for line in lines:
        ends = shapely.get_coordinates(line)
        if len(ends) < 2 or not boundary.covers(line):
            continue
        hit = tree.query(line, predicate="intersects")
        inside = shapely.length(shapely.intersection(parts[hit], line)) > 1e-6
        if len(hit[inside]) and float(tops[hit[inside]].max()) <= ceiling:
            flies_from_pocket = pocket.distance(shapely.Point(ends[0])) < 1e-6
            p, q = (ends[1], ends[0]) if flies_from_pocket else (ends[0], ends[1])
            return PocketGate(pocket, (float(p[0]), float(p[1])), (float(q[0]), float(q[1])))
    return None


def _within_reach(
    free_target: BaseGeometry, flight: BaseGeometry, pockets: list[Polygon], reach: float
) -> BaseGeometry:
    """``free_target`` ∩ (``flight`` grown by ``reach``), computed pocket by pocket.

    The AOI lies inside the flight boundary, so the free target is the flight space plus the
    pockets; only a pocket can hold ground farther than ``reach`` from the flight space, and the
    flight space within ``reach`` of a pocket lies in the pocket's bounding box grown by
    ``reach``. Growing just that clip instead of the whole flight space (thousands of ring
    vertices on a dense map) gives the same set for much less work."""
    unreachable = []
    for pocket in pockets:
        x0, y0, x1, y1 = pocket.bounds
        near = shapely.clip_by_rect(flight, x0 - reach, y0 - reach, x1 + reach, y1 + reach)
        unreachable.append(pocket.difference(near.buffer(reach, quad_segs=4)))
    if not unreachable:
        return free_target
    return free_target.difference(shapely.union_all(unreachable))


def _imaged_from_above(
    problem: Problem,
    raw: BaseGeometry,
    flyable: BaseGeometry,
    reach: float,
    min_passage: float,
    unreached: list[Polygon],
) -> list[RoofPocket]:
    """The courtyards a multirotor crossing roofs may image from above: holes of the keep-out
    footprints' union ``raw`` holding no flight space (``flyable``), and the ground out of reach
    round the ``unreached`` pockets (free space walled in by D_safe zones, too narrow to fly
    in) — where every keep-out footprint walling it in is a building (not a no-fly zone or a
    hole of the AOI) and its tallest wall's top + D_safe +
    :data:`~mavplan.planning.clearance.CLIMB_MARGIN_M` is within H_max: the altitude it is
    imaged from (at least the survey altitude)."""
    v = problem.vehicle
    if not v.roof_crossing or v.is_fixed_wing:
        return []
    aoi = Polygon(problem.area.exterior)
    near = v.clearance * 1.2 + min_passage + 1.0  # the inflation's factor, rounded up
    holes_of_raw = [Polygon(ring) for part in polygons_of(raw) for ring in part.interiors]
    yards = [y.intersection(aoi).difference(raw) for y in holes_of_raw
             if not y.intersects(flyable)]  # fmt: skip
    for pocket in unreached:
        if any(pocket.intersects(y) for y in holes_of_raw):
            continue  # inside a courtyard: imaged with it
        x0, y0, x1, y1 = pocket.buffer(near).bounds
        out_of_reach = shapely.clip_by_rect(aoi, x0, y0, x1, y1).difference(raw).difference(
            shapely.clip_by_rect(flyable, x0 - reach, y0 - reach, x1 + reach, y1 + reach)
            .buffer(reach, quad_segs=4))  # fmt: skip
        yards.append(out_of_reach.intersection(pocket.buffer(near, quad_segs=4)))
    if not yards:
        return []
    holes = [Polygon(ring) for ring in problem.area.interiors]
    blocking = problem.blocking_obstacles()
    walls = np.asarray([*holes, *(o.footprint for o in blocking)], dtype=object)
    heights = np.array([math.inf] * len(holes) + [o.height for o in blocking], float)
    tree = shapely.STRtree(walls)
    out = []
    for ground in yards:
        around = tree.query(ground, predicate="dwithin", distance=near)
        if not len(around) or ground.is_empty:
            continue
        altitude = float(heights[around].max()) + v.d_safe + CLIMB_MARGIN_M
        if altitude <= v.h_max:
            out.append(RoofPocket(ground, max(altitude, problem.altitude)))
    return out


def _worth_imaging(
    ground: BaseGeometry,
    flyable: BaseGeometry,
    reach: float,
    min_dark_m2: float,
    min_convexity: float,
) -> bool:
    """Whether a courtyard's ``ground`` is worth a climb over the roofs: more than
    ``min_dark_m2`` of it farther than ``reach`` from ``flyable``, and convex enough
    (``min_convexity`` of its hull) that a camera above it sees it all."""
    if ground.area < min_dark_m2 or ground.area < min_convexity * ground.convex_hull.area:
        return False
    x0, y0, x1, y1 = ground.bounds
    near = shapely.clip_by_rect(flyable, x0 - reach, y0 - reach, x1 + reach, y1 + reach)
    return ground.difference(near.buffer(reach, quad_segs=4)).area >= min_dark_m2
