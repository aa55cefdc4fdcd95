"""Mission files: QGC ``.plan`` (JSON) and ``QGC WPL 110`` text (``.waypoints``, ``.txt``).

:func:`read_mission` / :func:`write_mission` pick the format from the file suffix, the way QGC and
Mission Planner do, so callers never have to.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

from mavplan.errors import InputError
from mavplan.formats.qgc_plan import read_plan, write_plan
from mavplan.formats.waypoints import read_waypoints, write_waypoints
from mavplan.mission.items import Mission

_READERS: dict[str, Callable[[str | os.PathLike[str]], Mission]] = {
    ".plan": read_plan,
    ".waypoints": read_waypoints,
    ".txt": read_waypoints,
}
_WRITERS: dict[str, Callable[[str | os.PathLike[str], Mission], None]] = {
    ".plan": write_plan,
    ".waypoints": write_waypoints,
    ".txt": write_waypoints,
}


def read_mission(path: str | os.PathLike[str]) -> Mission:
    """Read a ``.plan``, ``.waypoints`` or ``.txt`` (QGC WPL) mission file."""
    return _READERS[_suffix(path)](path)


def write_mission(path: str | os.PathLike[str], mission: Mission) -> None:
    """Write ``mission`` atomically in the format ``path``'s suffix names."""
    _WRITERS[_suffix(path)](path, mission)


def _suffix(path: str | os.PathLike[str]) -> str:
    suffix = Path(path).suffix.lower()
    if suffix not in _READERS:
        shown = f"suffix {suffix!r}" if suffix else "no suffix"
        raise InputError(
            f"{path}: unknown mission file type ({shown}); use .plan (QGroundControl) or "
            ".waypoints / .txt (QGC WPL 110, Mission Planner)"
        )
    return suffix
