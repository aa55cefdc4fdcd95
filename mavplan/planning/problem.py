"""The planning problem in the local frame, and the interface every planner implements.

Planners are interchangeable (paper pipeline, grid, decomposition baselines): each turns a
:class:`Problem` into a :class:`~mavplan.model.Plan`. Nothing here knows about MAVLink or files.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry

from ..camera import Imaging
from ..model import Plan, Point3, Vehicle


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


# Coordinates of photo and strip rectangles are rounded to this (see snapped_polygons).
SNAP_M = 1e-6


def snapped_polygons(rings: np.ndarray) -> np.ndarray:
    """Polygons from rings (an array of shape (n, k, 2)), their coordinates rounded to
    :data:`SNAP_M`.

    Rectangles of sweeps one spacing apart (0 % side overlap) share their long edges but for
    float noise (edges 1e-14 m apart). GEOS's union of many such rectangles can come out valid
    but without some of them (with GEOS 3.14, whole sweeps' strips went missing); rounded,
    nearly coinciding edges coincide exactly, which it unites right (uniting on a precision
    grid instead, ``grid_size``, is exact too but slower).

    Parameters
    ----------
    rings : closed or open rings, one per polygon.

    Returns
    -------
    An object array of polygons.

    Examples
    --------
    >>> snapped_polygons(np.array([[(0, 0), (1, 0), (1, 1e-9 + 1), (0, 1)]]))[0].bounds
    (0.0, 0.0, 1.0, 1.0)
    """
    return shapely.polygons(np.round(np.asarray(rings, float) / SNAP_M) * SNAP_M)


def polygons_of(geom: BaseGeometry) -> list[Polygon]:
    """The polygon parts of any shapely geometry (empty list for empty or lower-dimensional)."""
    if isinstance(geom, Polygon):
        return [] if geom.is_empty else [geom]
    if isinstance(geom, MultiPolygon):
        return [g for g in geom.geoms if not g.is_empty]
    if hasattr(geom, "geoms"):
        return [p for g in geom.geoms for p in polygons_of(g)]
    return []
