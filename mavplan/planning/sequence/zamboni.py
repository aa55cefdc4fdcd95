"""Fixed orders: the fixed-wing gap pattern (§3.6, Fig. 7b) and the boustrophedon serpentine.

A fixed wing needs room to turn: consecutive sweeps at least ``g`` spacings apart
(:func:`zamboni_gap`) make every turn wide enough for its turn radius. :func:`zamboni_order`
orders parallel sweeps so; :class:`Zamboni` is that pattern as an orderer of the stage, over
the band lines of a :class:`~.base.SequenceProblem`. :func:`serpentine` is the plain back and
forth over bands (the grid baseline's order, and the coverage-direction cost's).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

from .base import SequenceProblem, SweepOrder

Segment2 = tuple[tuple[float, float], tuple[float, float]]


@dataclass(frozen=True)
class Zamboni:
    """The fixed-wing orderer: the first sweep of each band line in Zamboni order with gap
    ``gap``, directions alternating, then the other sweeps (further sweeps of a band line,
    completion sweeps) in their order, directions alternating.

    Parameters
    ----------
    gap : g, the fewest band spacings between consecutive band sweeps (:func:`zamboni_gap`).

    Examples
    --------
    >>> ends = [[(float(x), 0.0), (float(x), 50.0)] for x in range(0, 50, 10)]
    >>> Zamboni(gap=2).order(SequenceProblem(ends, (0.0, 0.0), (0.0, 0.0), bands=(1,) * 5)).index
    (0, 3, 1, 4, 2)
    """

    gap: int

    def order(self, problem: SequenceProblem) -> SweepOrder:
        """The order of ``problem``'s sweeps (see :class:`~.base.SweepOrderer`)."""
        offsets = list(itertools.accumulate(problem.bands, initial=0))
        main = [offsets[k] for k, size in enumerate(problem.bands) if size]
        rest = [offsets[k] + j for k, size in enumerate(problem.bands) for j in range(1, size)]
        rest += list(range(offsets[-1], problem.n))
        index = [main[i] for i in zamboni_order(len(main), self.gap)] + rest
        flips = [k % 2 == 1 for k in range(len(main))] + [k % 2 == 1 for k in range(len(rest))]
        return SweepOrder(tuple(index), tuple(flips))


def zamboni_gap(turn_radius: float, spacing: float) -> int:
    """The gap g (in sweep spacings) a fixed wing needs between consecutive sweeps: a U-turn of
    radius R spans 2R, so g = ⌈2R / spacing⌉, at least 1.

    Parameters
    ----------
    turn_radius : R in metres.
    spacing : the distance between adjacent sweeps in metres (> 0).

    Returns
    -------
    g ≥ 1.

    Examples
    --------
    >>> zamboni_gap(50.0, 40.0), zamboni_gap(0.0, 40.0)
    (3, 1)
    """
    if spacing <= 0:
        raise ValueError("sweep spacing must be > 0")
    return max(1, math.ceil(2.0 * turn_radius / spacing - 1e-9))


def _zamboni_block(base: int, size: int) -> list[int]:
    """One block of the pattern over sweeps base..base+size-1.

    Odd size 2k−1: 0, k, 1, k+1, …, k−2, 2k−2, k−1 (steps +k, −(k−1)); ends at k−1.
    Even size 2k: k, 0, k+1, 1, …, 2k−1, k−1 (steps −k, +(k+1)); ends at k−1.
    """
    if size % 2:
        k = (size + 1) // 2
        low, high = list(range(k)), list(range(k, size))
        seq = [v for pair in zip(low, high) for v in pair] + [k - 1]
    else:
        k = size // 2
        seq = [v for pair in zip(range(k, size), range(k)) for v in pair]
    return [base + v for v in seq]


def _zamboni_blocks(n: int, gap: int) -> list[int]:
    """Consecutive blocks of about 2g+1 sweeps, each a small Zamboni (see :func:`zamboni_order`)."""
    unit = 2 * gap + 1
    blocks = max(1, n // unit)
    if n < unit:
        sizes = [n]
    else:
        sizes = [unit] * blocks
        extra = n - unit * blocks
        if extra % 2:
            sizes[0] -= 1  # the first block even-sized (2g): its entry sweep is in its middle
            extra += 1
        for k in range(extra // 2):
            sizes[k % blocks] += 2
    order: list[int] = []
    base = 0
    for size in sizes:
        order.extend(_zamboni_block(base, size))
        base += size
    return order


def _zamboni_racetrack(n: int, gap: int) -> list[int] | None:
    """g passes over the field, pass r flying the sweeps r, r+g, r+2g, … up (r even) or down
    (r odd), so every turn spans exactly g spacings except where one pass hands over to the
    next. Each hand-over is re-ordered among the last w sweeps of one pass and the first w of
    the next (w = 2, else 3, by brute force) for the shortest valid turns. ``None`` when the
    passes are too short for that or a hand-over cannot be fixed."""
    passes = [list(range(r, n, gap)) for r in range(gap)]
    passes = [p if r % 2 == 0 else p[::-1] for r, p in enumerate(passes)]
    if min(len(p) for p in passes) < 7:  # hand-over windows must not overlap
        return None
    order = passes[0]
    for nxt in passes[1:]:
        fixed = _hand_over(order, nxt, gap)
        if fixed is None:
            return None
        order = fixed
    return order


def _hand_over(head: list[int], tail: list[int], gap: int) -> list[int] | None:
    if abs(head[-1] - tail[0]) >= gap:
        return head + tail
    for w in (2, 3):
        before, after = head[-w - 1], tail[w]
        best: tuple[int, tuple[int, ...]] | None = None
        for perm in itertools.permutations(head[-w:] + tail[:w]):
            path = (before, *perm, after)
            steps = [abs(a - b) for a, b in zip(path, path[1:])]
            if min(steps) >= gap and (best is None or sum(steps) < best[0]):
                best = (sum(steps), perm)
        if best is not None:
            return head[:-w] + list(best[1]) + tail[w:]
    return None


def zamboni_order(n: int, gap: int) -> list[int]:
    """Back-and-forth/Zamboni order of ``n`` parallel sweeps (indices in band order) in which
    consecutive sweeps are at least ``gap`` spacings apart (paper §3.6, Fig. 7b: fixed-wing
    turns), every sweep once; the direction simply alternates from sweep to sweep.

    Two patterns are built and the one with the smaller total turn span is returned:

    * Blocks: the sweeps are cut into consecutive blocks of about 2g+1, each flown as a small
      Zamboni (interleaving its lower and upper half). A block of 2k−1 sweeps is flown
      0, k, 1, k+1, …, 2k−2, k−1 and one of 2k sweeps k, 0, k+1, 1, …, 2k−1, k−1, so every turn
      inside spans k or k±1 spacings, and each block ends in its middle, ≥ g + 1 spacings below
      the next block's first sweep. With ⌊n/(2g+1)⌋ blocks (the first one 2g long when the
      parity requires it, the remainder spread two sweeps at a time) turns span g or g + 1
      spacings, at most about 2g + 2, e.g. g = 2: 0, 3, 1, 4, 2, 5, 8, 6, 9, 7.
    * Racetrack (long fields): g passes, pass r flying r, r+g, r+2g, … up or down, the
      brief's 0, 2, 4, …, then back …, 5, 3, 1 for g = 2. Turns span exactly g spacings, except
      at the g − 1 hand-overs between passes, which are re-ordered locally so that they too
      span ≥ g; about n·g in total against the blocks' n·(g + ½).

    For n ≥ 2g every consecutive pair is ≥ g apart. For n < 2g that is impossible (a middle
    sweep has no partner g away); the block interleaving then keeps the turns as wide as the
    field allows. ``gap`` ≤ 1 gives the plain serpentine 0, 1, …, n−1.

    Parameters
    ----------
    n : the number of parallel sweeps, numbered in band order.
    gap : g, the fewest spacings between consecutive sweeps.

    Returns
    -------
    The sweep indices in flight order, each once.

    Examples
    --------
    >>> zamboni_order(10, 2)
    [0, 3, 1, 4, 2, 5, 8, 6, 9, 7]
    """
    if n < 0:
        raise ValueError("the number of sweeps must be >= 0")
    if gap <= 1 or n <= 2:
        return list(range(n))
    best = _zamboni_blocks(n, gap)
    track = _zamboni_racetrack(n, gap)
    if track is not None:
        span = sum(abs(a - b) for a, b in zip(track, track[1:]))
        if span < sum(abs(a - b) for a, b in zip(best, best[1:])):
            best = track
    return best


def serpentine(bands: list[list[Segment2]]) -> list[Segment2]:
    """Boustrophedon order: band by band, alternating direction, each sweep flown along it.

    Used by the grid baseline and by the coverage-direction cost (it ranks directions by the
    length of flying their bands in this order).

    Parameters
    ----------
    bands : the sweeps of each band, as (a, b) end points, in band order.

    Returns
    -------
    All sweeps in flight order, each as (entry, exit).

    Examples
    --------
    >>> serpentine([[((0, 0), (0, 9))], [((5, 0), (5, 9))]])
    [((0, 0), (0, 9)), ((5, 9), (5, 0))]
    """
    ordered: list = []
    forward = True
    for band in bands:
        if not band:
            continue
        if forward:
            ordered.extend(band)
        else:
            ordered.extend((b, a) for a, b in reversed(band))
        forward = not forward
    return ordered
