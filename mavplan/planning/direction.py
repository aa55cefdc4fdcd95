"""Coverage direction (paper §3.3).

The first planner flies parallel to the AOI's minimum-width direction: the number of sweeps is
width / spacing, so the direction that minimises the width perpendicular to the sweeps minimises
sweeps and turns. The minimum width of a polygon is attained with one side of its convex hull on a
caliper (rotating calipers), so only hull edge directions need to be tried.
"""

from __future__ import annotations

import math

import numpy as np
from shapely.geometry.base import BaseGeometry

from .problem import polygons_of
from .sweep_fitting import ring_segments_of


def widths_for_directions(geom: BaseGeometry, angles: np.ndarray) -> np.ndarray:
    """Width of ``geom`` perpendicular to each sweep direction ``angles`` (radians from +x/east)."""
    pts = np.asarray(geom.convex_hull.exterior.coords)
    normals = np.column_stack([-np.sin(angles), np.cos(angles)])  # (k, 2)
    proj = pts @ normals.T  # (n, k)
    return proj.max(axis=0) - proj.min(axis=0)


def minimum_width_direction(geom: BaseGeometry) -> float:
    """Sweep direction (radians from +x/east, in [0, π)) that minimises the swept width.

    Ties (e.g. a square) go to the hull edge direction that also gives the longest extent along
    the sweeps, then to the smallest angle, so the choice is deterministic.
    """
    hull = geom.convex_hull
    if hull.geom_type != "Polygon":
        raise ValueError("a coverage direction needs an area, not a point or a line")
    pts = np.asarray(hull.exterior.coords)
    edges = np.diff(pts, axis=0)
    angles = np.mod(np.arctan2(edges[:, 1], edges[:, 0]), np.pi)
    angles = np.unique(np.round(angles, 12))
    widths = widths_for_directions(hull, angles)
    lengths = widths_for_directions(hull, angles + np.pi / 2)
    order = np.lexsort((angles, -lengths, np.round(widths, 6)))
    return float(angles[order[0]])


def heading_deg(angle_rad: float) -> float:
    """Compass heading (degrees clockwise from north) of an ENU direction angle."""
    return float(np.mod(90.0 - np.degrees(angle_rad), 180.0))


def span_direction(geom: BaseGeometry) -> float:
    """The paper's rule (§3.3): sweeps parallel to the larger of the horizontal span H_s and the
    vertical span V_s of the AOI (of its convex hull, for irregular AOIs): 0 (east) or π/2."""
    minx, miny, maxx, maxy = geom.convex_hull.bounds
    return 0.0 if (maxx - minx) >= (maxy - miny) else math.pi / 2


def edge_orientations(geoms: list[BaseGeometry], top: int = 3) -> list[float]:
    """The free spaces' tendency (§3.3): dominant orientations of obstacle and boundary edges.

    A length-weighted histogram of edge directions modulo 90° (a street grid has two
    perpendicular families), 1° bins smoothed over ±2°; returns the ``top`` peaks in radians,
    each as the direction itself (the perpendicular is added by the caller).
    """
    # Every ring of every polygon part, exterior first, in order: one vectorised pass (a dense
    # region has hundreds of holes, each a Python-level copy when taken ring by ring).
    segments, _ = ring_segments_of([p for g in geoms for p in polygons_of(g)])
    if len(segments) == 0:
        return []
    d = segments[:, 2:] - segments[:, :2]
    length = np.hypot(d[:, 0], d[:, 1])
    angle = np.mod(np.degrees(np.arctan2(d[:, 1], d[:, 0])), 90.0)
    hist = np.bincount(np.round(angle).astype(int) % 90, weights=length, minlength=90)
    smooth = sum(np.roll(hist, k) for k in range(-2, 3))
    peaks = []
    for _ in range(top):
        k = int(np.argmax(smooth))
        if smooth[k] <= 0:
            break
        peaks.append(math.radians(k))
        for j in range(k - 8, k + 9):
            smooth[j % 90] = 0.0
    return peaks


def candidate_directions(aoi: BaseGeometry, free_geoms: list[BaseGeometry]) -> list[float]:
    """Directions worth evaluating (radians in [0, π)): the AOI's span axes (the paper's rule),
    its minimum-width direction, and the dominant edge orientations of the free space and their
    perpendiculars. Deduplicated to 1°."""
    raw = [0.0, math.pi / 2, minimum_width_direction(aoi)]
    for theta in edge_orientations(free_geoms):
        raw += [theta, theta + math.pi / 2]
    out: list[float] = []
    for theta in raw:
        theta = float(np.mod(theta, math.pi))
        if all(abs(math.remainder(theta - o, math.pi)) > math.radians(1.0) for o in out):
            out.append(theta)
    return out
