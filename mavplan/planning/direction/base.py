"""The contract of the coverage-direction stage (§3.3): which way the sweeps of a region run.

:class:`DirectionProblem` is the input value: the region to cover, the candidate directions
worth considering (see :mod:`.tendency`), the sweep spacing, the distance a sweep stops short of
an edge, and what a U-turn costs. :class:`DirectionChoice` is the output value: the direction
and the region's sweeps fitted along it (§3.4, band by band). A :class:`DirectionRanker` turns
one into the other, given a function that fits candidates in full; the sweep fitting stays the
caller's (:mod:`~mavplan.planning.sweep_fitting`), so a ranker only decides which candidates to
fit and which fit wins.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from shapely.geometry import Polygon

XY = tuple[float, float]
Segment = tuple[XY, XY]
# Sweeps band by band: the sweeps of each band line, in band order.
Bands = list[list[Segment]]
# Fits the candidates of these indices in full, in the order given: one Bands each.
FitFn = Callable[[Sequence[int]], list[Bands]]


@dataclass(frozen=True)
class DirectionProblem:
    """A region and the directions its sweeps may take.

    Parameters
    ----------
    region : the ground to image that takes one direction.
    candidates : directions in radians from +x (east), in [0, π), in order of preference on ties.
    spacing : distance between adjacent sweeps (m).
    reach : how far short of an edge a sweep stops (m).
    turn_m : a U-turn in metres of straight flight (see :func:`.cost.turn_cost_m`).

    Examples
    --------
    >>> from shapely.geometry import box
    >>> DirectionProblem(box(0, 0, 100, 50), (0.0, 1.5708), 20.0, 5.0, 10.0).candidates
    (0.0, 1.5708)
    """

    region: Polygon
    candidates: tuple[float, ...]
    spacing: float
    reach: float
    turn_m: float

    def __post_init__(self) -> None:
        if not self.candidates:
            raise ValueError("a coverage direction needs at least one candidate direction")
        if self.spacing <= 0:
            raise ValueError(f"sweep spacing must be positive, got {self.spacing}")


@dataclass(frozen=True)
class DirectionChoice:
    """The chosen direction (radians from +x, in [0, π)), its sweeps band by band, and the
    cost the ranker gave it (m)."""

    angle: float
    bands: Bands
    cost: float


class DirectionRanker(Protocol):
    """A variant of the direction stage: a problem and a way to fit candidates in, the chosen
    direction with its sweeps out. Same problem, same choice."""

    def choose(self, problem: DirectionProblem, fit: FitFn) -> DirectionChoice:
        """The direction to fly ``problem.region`` in, fitting candidates with ``fit``."""
        ...


def heading_deg(angle_rad: float) -> float:
    """Compass heading (degrees clockwise from north, in [0, 180)) of an ENU direction angle.

    Parameters
    ----------
    angle_rad : direction in radians from +x (east), counter-clockwise.

    Returns
    -------
    The heading of the sweep line (a line: modulo 180°).

    Examples
    --------
    >>> heading_deg(0.0), heading_deg(np.pi / 2)
    (90.0, 0.0)
    """
    return float(np.mod(90.0 - np.degrees(angle_rad), 180.0))
