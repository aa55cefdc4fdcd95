"""The contract of the visiting-sequence stage (§3.5): what it orders and what it returns.

:class:`SequenceProblem` is the input value: the sweeps as end points, the start point p (home)
and the end point q, and the cost model (None: Euclidean lengths; or a callback, e.g. an
obstacle-aware length). :class:`SweepOrder` is the output value: which sweep is flown when, and
from which end. A :class:`SweepOrderer` turns one into the other; each variant of the stage is
one (the paper's ant colony, the product's default, nearest neighbour, the fixed-wing gap
pattern), so the composition can take any.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol, TypeVar

import numpy as np

# Cost of a connection from exit points (M, dim) to entry points (M, dim) -> (M,) lengths.
CostFn = Callable[[np.ndarray, np.ndarray], np.ndarray]

P = TypeVar("P")


@dataclass(frozen=True, eq=False)
class SequenceProblem:
    """The sweeps to order, where the route starts and ends, and what a connection costs.

    Parameters
    ----------
    ends : (N, 2, dim) array, dim 2 or 3: sweep i runs between ``ends[i, 0]`` and ``ends[i, 1]``.
    start, end : the route's first and last point (home p and q), of dimension dim.
    cost : ``cost(exits (M, dim), entries (M, dim)) -> (M,)`` connection costs (non-negative;
        ``inf`` forbids a connection), or None for Euclidean lengths.
    bands : for the gap patterns: the number of sweeps of each band line, in band order; the
        first ``sum(bands)`` sweeps are those of the bands, in that order, the rest follow.

    Examples
    --------
    >>> p = SequenceProblem(np.zeros((3, 2, 2)), (0.0, 0.0), (1.0, 0.0))
    >>> p.n, p.nodes.shape
    (3, (8, 2))
    """

    ends: np.ndarray
    start: np.ndarray
    end: np.ndarray
    cost: CostFn | None = None
    bands: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        e = np.asarray(self.ends, float)
        if e.size == 0:
            e = e.reshape(0, 2, np.asarray(self.start).size or 2)
        if e.ndim != 3 or e.shape[1] != 2 or e.shape[2] not in (2, 3):
            raise ValueError(f"sweep ends must have shape (N, 2, 2) or (N, 2, 3), got {e.shape}")
        dim = e.shape[2]
        s = np.asarray(self.start, float).reshape(-1)
        q = np.asarray(self.end, float).reshape(-1)
        if s.shape != (dim,) or q.shape != (dim,):
            raise ValueError(f"start and end must be points of dimension {dim} like the sweep ends")
        if not (np.isfinite(e).all() and np.isfinite(s).all() and np.isfinite(q).all()):
            raise ValueError("sweep ends, start and end must be finite")
        if sum(self.bands) > e.shape[0] or any(b < 0 for b in self.bands):
            raise ValueError("bands must count sweeps of the problem (non-negative, in total <= N)")
        object.__setattr__(self, "ends", e)
        object.__setattr__(self, "start", s)
        object.__setattr__(self, "end", q)
        object.__setattr__(self, "bands", tuple(int(b) for b in self.bands))

    @property
    def n(self) -> int:
        """The number of sweeps."""
        return self.ends.shape[0]

    @property
    def nodes(self) -> np.ndarray:
        """(2N + 2, dim): the sweep ends (end b of sweep i is node 2i + b), start, end."""
        dim = self.ends.shape[2]
        return np.vstack([self.ends.reshape(-1, dim), self.start, self.end])


@dataclass(frozen=True)
class SweepOrder:
    """The visiting sequence: ``index[k]`` is the k-th sweep flown, from ``ends[i, 1]`` to
    ``ends[i, 0]`` when ``reversed[k]`` (the paper's set S, with the direction of each sweep).

    Parameters
    ----------
    index : the sweeps in flight order.
    reversed : per position, whether that sweep is flown from its end 1 to its end 0.

    Examples
    --------
    >>> order = SweepOrder.from_pairs([(1, False), (0, True)])
    >>> order.apply([("a0", "a1"), ("b0", "b1")])
    [('b0', 'b1'), ('a1', 'a0')]
    >>> order.entries.tolist()
    [2, 1]
    """

    index: tuple[int, ...]
    reversed: tuple[bool, ...]

    def __post_init__(self) -> None:
        if len(self.index) != len(self.reversed):
            raise ValueError("a sweep order needs one direction per sweep")

    def __len__(self) -> int:
        return len(self.index)

    @classmethod
    def from_pairs(cls, pairs: Sequence[tuple[int, bool]]) -> SweepOrder:
        """From ``[(sweep, reversed), …]`` in flight order."""
        return cls(tuple(int(i) for i, _ in pairs), tuple(bool(r) for _, r in pairs))

    @classmethod
    def from_entries(cls, entries: np.ndarray) -> SweepOrder:
        """From the entry node of each sweep in flight order (node 2i + b: sweep i, end b)."""
        e = np.asarray(entries, np.intp)
        return cls(tuple((e // 2).tolist()), tuple((e % 2 == 1).tolist()))

    @property
    def entries(self) -> np.ndarray:
        """The entry node of each sweep in flight order (node 2i + b: sweep i, end b)."""
        return 2 * np.asarray(self.index, np.intp).reshape(-1) + np.asarray(self.reversed, np.intp)

    def pairs(self) -> list[tuple[int, bool]]:
        """``[(sweep, reversed), …]`` in flight order."""
        return list(zip(self.index, self.reversed))

    def apply(self, sweeps: Sequence[tuple[P, P]]) -> list[tuple[P, P]]:
        """The sweeps (pairs of end points) in flight order, each from its entry to its exit."""
        return [(sweeps[i][1], sweeps[i][0]) if r else sweeps[i]
                for i, r in zip(self.index, self.reversed)]  # fmt: skip

    def check(self, n: int) -> None:
        """Raise ValueError unless every one of ``n`` sweeps is flown exactly once."""
        if sorted(self.index) != list(range(n)):
            raise ValueError("order must fly every sweep exactly once")


class SweepOrderer(Protocol):
    """A variant of the visiting-sequence stage: a problem in, an order of all its sweeps out.
    Same problem, same order (randomised variants take their seed as a parameter)."""

    def order(self, problem: SequenceProblem) -> SweepOrder:
        """The order in which to fly ``problem``'s sweeps, and the direction of each."""
        ...
