"""Mission files: QGC ``.plan`` (JSON) and ``QGC WPL 110`` text (``.waypoints``, ``.txt``).

:func:`read_mission` / :func:`write_mission` pick the format from the file suffix, the way QGC and
Mission Planner do, so callers never have to.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

from mavplan.errors import InputError
from mavplan.formats.kml_out import write_kml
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
    ".kml": write_kml,  # Google Earth: the path only (written, never read back as a mission)
}


def read_mission(path: str | os.PathLike[str]) -> Mission:
    """Read a ``.plan``, ``.waypoints`` or ``.txt`` (QGC WPL) mission file."""
    return _READERS[_suffix(path, _READERS)](path)


def write_mission(path: str | os.PathLike[str], mission: Mission) -> None:
    """Write ``mission`` atomically in the format ``path``'s suffix names (also ``.kml``)."""
    _WRITERS[_suffix(path, _WRITERS)](path, mission)


def _suffix(path: str | os.PathLike[str], table: dict) -> str:
    suffix = Path(path).suffix.lower()
    if suffix not in table:
        shown = f"suffix {suffix!r}" if suffix else "no suffix"
        also = " (or .kml to write the path for Google Earth)" if table is _WRITERS else ""
        raise InputError(
            f"{path}: unknown mission file type ({shown}); use .plan (QGroundControl) or "
            f".waypoints / .txt (QGC WPL 110, Mission Planner){also}"
        )
    return suffix
