"""Crash-safe file output.

A mission file that is half written is worse than none: QGC or a flight controller may load a
truncated list and fly it. So every writer goes through :func:`write_text_atomic`, which makes the
new content appear under the target name all at once or not at all.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path

# The process umask, read once at import (reading it means setting it, which is not thread-safe,
# so it is not done per call). mkstemp creates files 0600; the output gets the usual 0666 & ~umask.
_UMASK = os.umask(0o022)
os.umask(_UMASK)


def write_text_atomic(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8, newlines untranslated) to ``path`` atomically (see
    :func:`write_bytes_atomic`)."""
    write_bytes_atomic(path, text.encode("utf-8"))


def write_bytes_atomic(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically.

    The bytes go to a temporary file in the target's directory (same file system, so the final
    rename is atomic), are flushed and fsynced, then renamed over the target with
    :func:`os.replace`. On any exception the temporary file is removed and the exception
    re-raised; an existing target is then left untouched.
    """
    target = Path(path)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp_name, 0o666 & ~_UMASK)
        os.replace(tmp_name, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp_name)
        raise
    _fsync_directory(target.parent)


def _fsync_directory(directory: Path) -> None:
    """Persist the rename itself (POSIX); without it a power cut can still lose the new name."""
    if os.name != "posix":
        return
    dir_fd = os.open(directory, os.O_RDONLY)
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)


def write_all_atomic(
    outputs: Sequence[tuple[str | os.PathLike[str], Callable[[Path], None]]],
) -> None:
    """Write several files so that all of them appear, or none.

    Each ``(path, write)`` pair's ``write`` is called with a path of the same name in a
    temporary directory beside the targets; once every one has succeeded, the files are moved
    into place. On any exception nothing new is left behind (files already moved are removed)
    and the exception is re-raised.

    Parameters
    ----------
    outputs : the target paths, each with the function that writes its file.

    Examples
    --------
    >>> import tempfile
    >>> d = Path(tempfile.mkdtemp())
    >>> write_all_atomic([(d / n, lambda p: p.write_text("x")) for n in ("a-1.plan", "a-2.plan")])
    >>> sorted(p.name for p in d.iterdir())
    ['a-1.plan', 'a-2.plan']
    """
    targets = [Path(path) for path, _ in outputs]
    if not targets:
        return
    parents = {t.resolve().parent for t in targets}
    staging = Path(tempfile.mkdtemp(prefix=".mavplan-", dir=targets[0].resolve().parent))
    moved: list[Path] = []
    try:
        staged = []
        for target, (_, write) in zip(targets, outputs):
            write(staging / target.name)
            staged.append((staging / target.name, target))
        for source, target in staged:
            os.replace(source, target)
            moved.append(target)
    except BaseException:
        for target in moved:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(target)
        raise
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    for parent in parents:
        _fsync_directory(parent)
