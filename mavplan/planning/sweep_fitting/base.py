"""The contract of the footprint-sweep-fitting stage (§3.4): sweeps that image a region.

:class:`SweepFittingProblem` is the input value: the ground to image, the space the vehicle may
fly in, the coverage direction, the sweep spacing, and how far a sweep's end photos image beyond
its ends. The output is a list of sweeps (:data:`Sweeps`): straight segments flown with the camera
on. A :class:`SweepFitter` turns one into the other; the stage's steps are fitters of their own:
band fitting (:mod:`.bands`, the paper's Eq. 1–2), completion of what the bands leave dark
(:mod:`.completion`) and passes beside walls (:mod:`.wall_passes`), composed by
:mod:`~mavplan.planning.footprint_sweep`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from shapely.geometry.base import BaseGeometry

XY = tuple[float, float]
Sweep = tuple[XY, XY]
Sweeps = list[Sweep]


@dataclass(frozen=True)
class SweepFittingProblem:
    """What the sweeps are fitted to.

    Parameters
    ----------
    target : the ground to image (ENU metres).
    flight : where the vehicle may fly (no D_safe zone); every sweep lies in it.
    angle : the coverage direction, radians from +x (east).
    spacing : distance between adjacent sweeps (m).
    edge_reach : how far beyond each end a sweep's end photos image the ground (m).

    Examples
    --------
    >>> from shapely.geometry import box
    >>> SweepFittingProblem(box(0, 0, 100, 40), box(-5, -5, 105, 45), 0.0, 20.0, 5.0).spacing
    20.0
    """

    target: BaseGeometry
    flight: BaseGeometry
    angle: float
    spacing: float
    edge_reach: float

    def __post_init__(self) -> None:
        if self.spacing <= 0:
            raise ValueError(f"sweep spacing must be positive, got {self.spacing}")


class SweepFitter(Protocol):
    """Fits sweeps to a problem: ``fit(problem) -> sweeps``."""

    def fit(self, problem: SweepFittingProblem) -> Sweeps: ...


@dataclass(frozen=True)
class BandSweeps:
    """The paper's band fitting (:func:`.bands.fit_band_sweeps`), the bands flattened in order.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> p = SweepFittingProblem(box(0, 0, 100, 40), box(-5, -5, 105, 45), 0.0, 20.0, 5.0)
    >>> [(round(a[1]), round(b[1])) for a, b in BandSweeps().fit(p)]
    [(10, 10), (30, 30)]
    """

    def fit(self, problem: SweepFittingProblem) -> Sweeps:
        from .bands import fit_band_sweeps

        bands = fit_band_sweeps(problem.target, problem.flight, problem.angle, problem.spacing,
                                problem.edge_reach)  # fmt: skip
        return [sweep for band in bands for sweep in band]
