"""Obstacle enlargement by D_safe (§3.2.2, Fig. 4b), conservative for the chords of a buffer."""

from __future__ import annotations

import math

from shapely.geometry.base import BaseGeometry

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
    """Obstacle enlargement by D_safe (paper §3.2.2, Fig. 4b), conservative for chord error.

    Parameters
    ----------
    geom : the footprints to enlarge.
    distance : the clearance (m); 0 or less returns ``geom``.

    Returns
    -------
    The enlarged geometry: every point of its boundary at least ``distance`` from ``geom``.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> grown = inflate(box(0, 0, 10, 10), 5.0)
    >>> bool(grown.exterior.distance(box(0, 0, 10, 10)) >= 5.0)
    True
    """
    if distance <= 0:
        return geom
    return geom.buffer(distance * _CHORD_FACTOR + 0.05, quad_segs=_QUAD_SEGS)
