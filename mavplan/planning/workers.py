"""Independent pieces of planning work spread over two processes, with the same results as one.

The machines mavplan plans on have two cores or more, and several stages hold lists of
independent, deterministic calls: the connections between consecutive sweeps (path search), the
uncovered pieces of coverage completion. :func:`in_background` runs one call in a forked child
(the visiting sequence, a region's direction fits) while this process does other work; the child
inherits everything in memory (no pickling of geometry or closures), so only its result travels
back, through a pipe. :func:`parallel_map` is built on it: the two processes claim chunks of a
list in turn until none are left.
A caller running other threads (a ground-station GUI, an asyncio loop's executor) is not forked:
its plan is computed in its own process.

Results are the same, in the same order, as ``[fn(x) for x in items]``: an item that fails in
the child is computed again in the parent, and the first failing item in list order raises its
own error. Forking needs Linux; elsewhere, with ``MAVPLAN_WORKERS=1``, or for short lists the
work runs in this process alone. A child dies with its parent, however the parent ends.
"""

from __future__ import annotations

import functools
import gc
import os
import pickle
import select
import signal
import sys
import threading
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import Generic, TypeVar

from ..errors import InputError

T = TypeVar("T")
R = TypeVar("R")

WORKERS_ENV = "MAVPLAN_WORKERS"
# Consecutive items go to the same process in chunks this long: neighbouring connections meet the
# same clusters, whose prepared free spaces each process builds once and reuses.
CHUNK = 16
# At most this many chunk claims (4 bytes each) wait in a pipe: fewer than its 64 KiB buffer.
_MAX_CLAIMS = 8192
# Where a second planning process can be forked at all.
FORKING = sys.platform.startswith("linux") and hasattr(os, "fork")


def worker_count() -> int:
    """Processes planning may use: ``MAVPLAN_WORKERS`` if set (1 = this process only), else
    2 where forking is available and the machine has two cores or more."""
    value = os.environ.get(WORKERS_ENV, "").strip()
    try:
        asked = max(1, int(value)) if value else None
    except ValueError:
        raise InputError(
            f"{WORKERS_ENV}={value!r} is not a whole number; set it to 1 or 2"
        ) from None
    if not FORKING:
        return 1
    if asked is not None:
        return asked
    return 2 if (os.cpu_count() or 1) >= 2 else 1


def parallel_map(
    fn: Callable[[T], R], items: Sequence[T], min_items: int = 2, chunk: int = CHUNK
) -> list[R]:
    """``[fn(x) for x in items]``, shared with a forked child (:func:`in_background`) when
    :func:`worker_count` allows and there are at least ``min_items`` items.

    The two processes claim ``chunk`` consecutive items at a time until none are left: a
    process whose items turn out cheaper takes more of them, so neither waits long for the
    other (as with a fixed every-other-chunk split, where one process's items can all be the
    dear ones). Which process computes an item does not change
    its result."""
    n = len(items)
    if not _may_fork() or n < max(2, min_items):  # a bad MAVPLAN_WORKERS raises either way
        return [fn(x) for x in items]
    chunk = max(chunk, -(-n // _MAX_CLAIMS))
    starts = range(0, n, chunk)
    claims, fill = os.pipe()
    try:
        # Chunk numbers, 4 bytes each, all written before the fork: a read of 4 bytes from a
        # pipe is atomic, so each number is claimed by exactly one process.
        os.write(fill, b"".join(k.to_bytes(4, "little") for k in range(len(starts))))
        os.close(fill)
        fill = -1

        def claimed() -> dict[int, R]:
            out = {}
            while len(number := os.read(claims, 4)) == 4:
                first = starts[int.from_bytes(number, "little")]
                for i in range(first, min(first + chunk, n)):
                    try:
                        out[i] = fn(items[i])
                    except Exception:  # noqa: BLE001 - computed again below, in list order
                        pass
            return out

        with in_background(claimed) as child:
            results = claimed()
            results.update(child.result())
    finally:
        os.close(claims)
        if fill >= 0:
            os.close(fill)
    return [results[i] if i in results else fn(items[i]) for i in range(n)]


def _may_fork() -> bool:
    """Whether a second process may be forked now: :func:`worker_count` allows it, and no other
    thread runs (forking a threaded process can leave the child holding a lock one of them
    held; Python 3.12 warns): a threaded caller plans in this process alone."""
    return worker_count() >= 2 and threading.active_count() == 1


class Background(Generic[R]):
    """``fn()`` computed in a forked child while this process goes on with other work
    (:func:`in_background`); :meth:`result` waits for it and returns what ``fn()`` returns,
    or raises its error (a failing child's call is made again here). Where no child is forked
    (see :func:`parallel_map`) ``fn`` runs in :meth:`result` and :meth:`ready` is true at once:
    nothing to wait for, so a caller filling the wait does nothing extra."""

    def __init__(self, fn: Callable[[], R]) -> None:
        self._fn = fn
        self._pid: int | None = None
        self._fd: int | None = None
        if not _may_fork():
            return
        read_end, write_end = os.pipe()
        parent, die_with_parent = os.getpid(), _parent_death_signal()
        try:
            pid = os.fork()
        except (OSError, DeprecationWarning):
            os.close(read_end)
            os.close(write_end)
            return
        if pid == 0:  # the child: compute, send, leave without any cleanup
            try:
                signal.signal(signal.SIGINT, signal.SIG_IGN)
                die_with_parent()
                if os.getppid() != parent:  # the parent was gone before the request took
                    os._exit(0)
                os.close(read_end)
                try:
                    payload = (True, fn())
                except Exception:  # noqa: BLE001 - the parent computes it again and raises
                    payload = (False, None)
                with os.fdopen(write_end, "wb") as pipe:
                    pipe.write(pickle.dumps(payload, protocol=pickle.HIGHEST_PROTOCOL))
            finally:
                os._exit(0)
        os.close(write_end)
        self._pid, self._fd = pid, read_end

    def ready(self) -> bool:
        """True once :meth:`result` would not wait (the child has answered, or there is none)."""
        return self._fd is None or bool(select.select([self._fd], [], [], 0)[0])

    def result(self) -> R:
        if self._fd is None:
            return self._fn()
        with os.fdopen(self._fd, "rb") as pipe:
            self._fd = None
            data = pipe.read()
        self._reap(kill=False)
        try:
            done, value = pickle.loads(data)
        except Exception:  # noqa: BLE001 - a child that died mid-way: computed here instead
            done, value = False, None
        return value if done else self._fn()

    def _reap(self, kill: bool) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None
        if self._pid is None:
            return
        if kill:
            try:
                os.kill(self._pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        try:
            os.waitpid(self._pid, 0)
        except ChildProcessError:
            pass
        self._pid = None

    def __enter__(self) -> Background[R]:
        return self

    def __exit__(self, *exc) -> None:
        self._reap(kill=True)  # an interrupted caller: the child's answer is not wanted


_PR_SET_PDEATHSIG = 1  # <linux/prctl.h>


@functools.cache
def _parent_death_signal() -> Callable[[], None]:
    """A call that makes the calling (forked) process receive SIGKILL when its parent exits,
    however it exits: a killed ``mavplan plan`` or a benchmark run stopped at its time limit
    (SIGKILL, no clean-up) must not leave a child planning on alone, holding a core. Linux
    prctl(PR_SET_PDEATHSIG); elsewhere (no forking there anyway) a no-op. Loaded once, before
    the first fork."""
    import ctypes  # here: only a forking process needs it

    try:
        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return lambda: None
    prctl.argtypes = [ctypes.c_int, ctypes.c_ulong]

    def request() -> None:
        prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)

    return request


def in_background(fn: Callable[[], R]) -> Background[R]:
    """Start ``fn()`` in a forked child (see :class:`Background`); use as a context manager so
    that a caller interrupted before :meth:`Background.result` leaves no child behind."""
    return Background(fn)


@contextmanager
def collector_paused() -> Iterator[None]:
    """CPython's cyclic garbage collector paused while a plan is computed (a decorator of the
    planners' entry points), then back as it was.

    Planning allocates millions of short-lived points, tuples and arrays and almost no reference
    cycles (a whole plan of a dense city leaves a few hundred objects in cycles), yet the
    collector walks every live container
    each time its allocation counters trip, and in a forked child (:func:`in_background`) that
    walk writes to every inherited object, copying pages the child would otherwise share with
    this process (the effect gc.freeze's documentation describes). Its effect on planning time
    is within noise. Reference counting still frees all that is not in a cycle; the few cycles
    left are collected once the collector is back."""
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()
