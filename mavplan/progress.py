"""A progress line on a terminal, for work that takes long enough to wonder about.

Anything that reports progress takes a plain callable ``progress(stage, done, total)`` (stage a
short label such as "uploading mission", ``done`` of ``total`` units); :class:`TextProgress` is
one that draws it. It draws only on a terminal: a log file or a pipe gets nothing, so scripted
use and captured output stay clean. Stdlib only, so planning can use it as well.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import TextIO

Progress = Callable[[str, int, int], None]


def no_progress(_stage: str, _done: int, _total: int) -> None:
    """The progress callable that shows nothing."""


class TextProgress:
    """``stage [#########.........]  412/1200  34%`` rewritten in place on ``stream``.

    A stage's line ends (newline) when it reaches ``total``; redraws are limited to one per
    ``min_interval_s`` unless the percentage or the stage changes. Nothing at all is written
    unless ``stream.isatty()``.
    """

    def __init__(self, stream: TextIO | None = None, width: int = 24,
                 min_interval_s: float = 0.1) -> None:  # fmt: skip
        self.stream = sys.stderr if stream is None else stream
        self.enabled = bool(getattr(self.stream, "isatty", lambda: False)())
        self.width = width
        self.min_interval_s = min_interval_s
        self._open = False  # a line is drawn and not yet ended
        self._last: tuple[str, int] | None = None
        self._last_t = 0.0

    def __call__(self, stage: str, done: int, total: int) -> None:
        if not self.enabled:
            return
        total = max(total, 0)
        done = min(max(done, 0), total)
        pct = 100 if total == 0 else done * 100 // total
        now = time.monotonic()
        finished = done >= total
        if (stage, pct) == self._last and (not finished or not self._open):
            return  # nothing new to draw (a finished stage is drawn once)
        if self._last is not None and self._last[0] == stage and not finished \
                and now - self._last_t < self.min_interval_s:  # fmt: skip
            return
        if self._open and self._last is not None and self._last[0] != stage:
            self.stream.write("\n")
        filled = self.width if total == 0 else self.width * done // total
        bar = "#" * filled + "." * (self.width - filled)
        self.stream.write(f"\r{stage} [{bar}] {done:>{len(str(total))}}/{total} {pct:3d}%")
        self._open = not finished
        if finished:
            self.stream.write("\n")
        self.stream.flush()
        self._last, self._last_t = (stage, pct), now

    def note(self, message: str) -> None:
        """A log line that does not tear the progress line: ends it first."""
        if not self.enabled:
            return
        if self._open:
            self.stream.write("\n")
            self._open = False
            self._last = None
        self.stream.write(message + "\n")
        self.stream.flush()

    def close(self) -> None:
        """End an unfinished line (e.g. when the work failed half-way)."""
        if self.enabled and self._open:
            self.stream.write("\n")
            self.stream.flush()
            self._open = False


def terminal_progress(quiet: bool = False, stream: TextIO | None = None) -> TextProgress | None:
    """A :class:`TextProgress` on ``stream`` (stderr) if it is a terminal and not ``quiet``."""
    bar = TextProgress(stream)
    return bar if bar.enabled and not quiet else None
