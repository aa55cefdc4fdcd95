"""mavplan's candidate directions (§3.3's "tendency of the free spaces"): the AOI's span axes,
its minimum-width direction, and the dominant edge orientations of the free space."""

from __future__ import annotations

import math

import numpy as np
from shapely.geometry.base import BaseGeometry

from ..problem import polygons_of
from ..sweep_fitting import ring_segments_of
from .min_width import minimum_width_direction


def edge_orientations(geoms: list[BaseGeometry], top: int = 3) -> list[float]:
    """The free spaces' tendency (§3.3): dominant orientations of obstacle and boundary edges.

    A length-weighted histogram of edge directions modulo 90° (a street grid has two
    perpendicular families), 1° bins smoothed over ±2°.

    Parameters
    ----------
    geoms : the geometries whose edges vote (every ring of every polygon part).
    top : how many peaks to return.

    Returns
    -------
    Up to ``top`` peaks in radians, strongest first, each as the direction itself (the
    perpendicular is added by the caller).

    Examples
    --------
    >>> from shapely.geometry import box
    >>> edge_orientations([box(0, 0, 100, 10)], top=1)
    [0.0]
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
    """Directions worth evaluating, deduplicated to 1°.

    Parameters
    ----------
    aoi : the region to cover.
    free_geoms : geometries whose edge orientations are candidates (the region, nearby clusters).

    Returns
    -------
    Radians in [0, π): the span axes (the paper's rule) first, then the minimum-width direction,
    then the dominant edge orientations and their perpendiculars.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> candidate_directions(box(0, 0, 100, 50), [box(0, 0, 100, 50)])
    [0.0, 1.5707963267948966]
    """
    raw = [0.0, math.pi / 2, minimum_width_direction(aoi)]
    for theta in edge_orientations(free_geoms):
        raw += [theta, theta + math.pi / 2]
    out: list[float] = []
    for theta in raw:
        theta = float(np.mod(theta, math.pi))
        if all(abs(math.remainder(theta - o, math.pi)) > math.radians(1.0) for o in out):
            out.append(theta)
    return out
