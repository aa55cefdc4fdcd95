"""The planning problem in the local frame, and the interface every planner implements.

Planners are interchangeable (paper pipeline, grid, decomposition baselines): each turns a
:class:`Problem` into a :class:`~mavplan.model.Plan`. Nothing here knows about MAVLink or files.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry

from ..camera import Imaging
from ..model import Plan, Point3, Vehicle

# Buffers approximate circles by chords, and GEOS rounds the number of chords of a corner's arc
# to the nearest multiple of its quantum (π/2 / quad_segs): an arc of up to 1.5 quanta is one
# chord, whose middle lies r·cos(1.5 · π/(4q)) from the corner — measured over turn angles of
# 1–179°: 0.8315 r for q = 2 (at 67.5°), 0.9256 r for q = 3 (at 44.5°). Inflating by
# r / cos(1.5 · π/(4q)) (+ 5 cm for float noise) keeps every point of the inflated boundary at
# least r from the obstacle. q = 3 keeps the inflation at 1.082 r (q = 2 would need 1.203 r,
# closing passages) for half again as many vertices a corner, which the path stage merges.
_QUAD_SEGS = 3
_CHORD_FACTOR = 1.0 / math.cos(1.5 * math.pi / (4 * _QUAD_SEGS))


def inflate(geom: BaseGeometry, distance: float) -> BaseGeometry:
    """Obstacle enlargement by D_safe (paper §3.2.2, Fig. 4b), conservative for chord error."""
    if distance <= 0:
        return geom
    return geom.buffer(distance * _CHORD_FACTOR + 0.05, quad_segs=_QUAD_SEGS)


@dataclass(frozen=True)
class LocalObstacle:
    """An obstacle in ENU metres: footprint and height above ground (inf = no-fly zone)."""

    footprint: Polygon
    height: float
    name: str = ""


@dataclass(frozen=True)
class Problem:
    """Everything a planner needs, in the local ENU frame (metres, z up from home).

    ``area`` may have holes (no-fly). ``home`` is the start p and end q of the path (paper §3.1).
    ``boundary``, when given, is the region the path may use: a part of a larger survey (a
    re-fly of its gaps) flies within that survey's own flight boundary, not only round its part
    (:func:`mavplan.planning.free_space.flight_boundary`).
    """

    area: Polygon
    obstacles: tuple[LocalObstacle, ...]
    home: tuple[float, float]
    imaging: Imaging
    vehicle: Vehicle
    seed: int = 0
    boundary: Polygon | None = None

    @property
    def altitude(self) -> float:
        return self.imaging.altitude

    @property
    def start(self) -> Point3:
        return (self.home[0], self.home[1], self.altitude)

    def blocking_obstacles(self) -> tuple[LocalObstacle, ...]:
        """Obstacles the vehicle cannot overfly at survey altitude (paper §3.2.2, H_min rule).

        An obstacle whose top + D_safe is at or below the flight level is overflown (its roof is
        ground to image); taller ones, and no-fly zones, must be flown around.
        """
        level = self.altitude
        return tuple(o for o in self.obstacles if o.height + self.vehicle.d_safe > level)

    def keep_out(self) -> tuple[Polygon, ...]:
        """Raw footprints that are off-limits at flight level: AOI holes, tall obstacles, NFZs."""
        holes = [Polygon(ring) for ring in self.area.interiors]
        return tuple(holes) + tuple(o.footprint for o in self.blocking_obstacles())


class Planner(Protocol):
    """A coverage planner: a name for the CLI and benchmarks, and one pure function."""

    name: str

    def plan(self, problem: Problem) -> Plan: ...


def polygons_of(geom: BaseGeometry) -> list[Polygon]:
    """The polygon parts of any shapely geometry (empty list for empty or lower-dimensional)."""
    if isinstance(geom, Polygon):
        return [] if geom.is_empty else [geom]
    if isinstance(geom, MultiPolygon):
        return [g for g in geom.geoms if not g.is_empty]
    if hasattr(geom, "geoms"):
        return [p for g in geom.geoms for p in polygons_of(g)]
    return []
