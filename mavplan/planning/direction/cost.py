"""What a coverage direction costs (§3.3): the figure candidates are ranked by.

:func:`direction_cost` is the named cost of a fitted direction; :func:`estimated_direction_cost`
a quick estimate from the band centre lines alone, to shortlist directions before fitting them.
"""

from __future__ import annotations

import math

import numpy as np
from shapely.geometry import Polygon

from ...metrics import MULTIROTOR_ACCEL_MPS2
from ..sequence import serpentine
from ..sweep_fitting import ring_segments, rotated_edges, scan_interval_lengths
from .base import Bands


def turn_cost_m(cruise_speed: float) -> float:
    """A U-turn at the end of a sweep in metres of straight flight.

    The flight-time model of :mod:`mavplan.metrics` charges θ/180° · v/a seconds per turn, i.e.
    v²/a metres for 180°.

    Parameters
    ----------
    cruise_speed : the vehicle's speed v (m/s).

    Returns
    -------
    v² / a (m).

    Examples
    --------
    >>> round(turn_cost_m(5.0), 3) == round(25 / MULTIROTOR_ACCEL_MPS2, 3)
    True
    """
    return cruise_speed * cruise_speed / MULTIROTOR_ACCEL_MPS2


def direction_cost(bands: Bands, turn_m: float) -> float:
    """Named cost of a coverage direction: the length of flying its sweeps band by band in
    serpentine order, plus one U-turn (``turn_m``) per transition.

    The visiting-sequence stage then does better than serpentine, but the ranking of directions
    is what matters here.

    Parameters
    ----------
    bands : the fitted sweeps, band by band.
    turn_m : a U-turn in metres.

    Returns
    -------
    The cost in metres.

    Examples
    --------
    >>> direction_cost([[((0, 0), (10, 0))], [((0, 5), (10, 5))]], 2.0)
    27.0
    """
    ordered = serpentine(bands)
    length = sum(math.dist(a, b) for a, b in ordered)
    length += sum(math.dist(p[1], q[0]) for p, q in zip(ordered, ordered[1:]))
    return length + max(0, len(ordered) - 1) * turn_m


def estimated_direction_cost(
    region: Polygon | np.ndarray, angle: float, spacing: float, reach: float, turn_m: float
) -> float:
    """A quick estimate of :func:`direction_cost`, from the band centre lines alone.

    Each piece of a centre line inside the region stands for one sweep, ``reach`` shorter at
    both ends, and costs one spacing of transition and one U-turn.

    Parameters
    ----------
    region : the region, or its ring segments (``sweep_fitting.ring_segments``).
    angle : the direction (radians from +x).
    spacing, reach, turn_m : as in :class:`~.base.DirectionProblem`.

    Returns
    -------
    The estimate in metres.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> estimated_direction_cost(box(0, 0, 100, 40), 0.0, 20.0, 5.0, 10.0)
    240.0
    """
    segments = region if isinstance(region, np.ndarray) else ring_segments(region)
    e = rotated_edges(segments, angle)
    if len(e) == 0:
        return 0.0
    minx, maxx = float(min(e[:, 0].min(), e[:, 2].min())), float(max(e[:, 0].max(), e[:, 2].max()))
    miny, maxy = float(e[:, 1].min()), float(e[:, 3].max())
    n_bands = max(1, math.ceil((maxy - miny) / spacing - 1e-9))
    ys = miny + ((maxy - miny) - (n_bands - 1) * spacing) / 2 + spacing * np.arange(n_bands)
    lengths = scan_interval_lengths(e, ys, minx - 1, maxx + 1)
    lengths = lengths[lengths > 0]
    sweeps = len(lengths)
    length = float(np.maximum(lengths - 2 * reach, 1.0).sum())
    return length + sweeps * (spacing + turn_m)
