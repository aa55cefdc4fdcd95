"""Footprint sweep fitting (paper §3.4): the contract (:mod:`.base`), band fitting
(:mod:`.bands`), completion of the ground the bands leave dark (:mod:`.completion`), and passes
beside walls (:mod:`.wall_passes`)."""

from .bands import (
    MIN_SWEEP_M,
    EdgeGrid,
    LineCutter,
    band_lines,
    fit_band_sweeps,
    ring_edges,
    ring_segments,
    ring_segments_of,
    rotated_bounds,
    rotated_edges,
    rotated_segments,
    scan_edges,
    scan_interval_lengths,
    scan_intervals,
)
from .base import BandSweeps, SweepFitter, SweepFittingProblem, Sweeps
from .completion import Completion, complete_coverage, sweep_key, sweep_strips, uncovered_parts

__all__ = [
    "MIN_SWEEP_M",
    "BandSweeps",
    "Completion",
    "EdgeGrid",
    "LineCutter",
    "SweepFitter",
    "SweepFittingProblem",
    "Sweeps",
    "band_lines",
    "complete_coverage",
    "fit_band_sweeps",
    "ring_edges",
    "ring_segments",
    "ring_segments_of",
    "rotated_bounds",
    "rotated_edges",
    "rotated_segments",
    "scan_edges",
    "scan_interval_lengths",
    "scan_intervals",
    "sweep_key",
    "sweep_strips",
    "uncovered_parts",
]
