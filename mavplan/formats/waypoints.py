"""``QGC WPL 110`` text missions (``.waypoints``), the format of Mission Planner and ArduPilot.

One row per item: ``seq current frame command p1 p2 p3 p4 lat lon alt autocontinue``, tab
separated, with row 0 the home position. Readers differ (``shared/reference/
survey-mavlink-notes.md`` §B.2): QGC and MAVSDK want exactly 12 tab-separated fields, pymavlink
splits on any whitespace, Mission Planner on tabs, spaces or commas. The writer emits the strict
form all of them read; the reader is as lenient as Mission Planner about separators.

NaN ("unset / default") is written as ``NaN``, never replaced by 0: 0 is not the default for
every param (NAV_WAYPOINT yaw 0 means "face north", NaN means "keep the autopilot's choice"), and
the literal parses everywhere it was checked: Python ``float`` (pymavlink's MAVWPLoader), Qt's
``QString::toDouble`` (QGC; case-insensitive "nan"), ``std::stod`` (MAVSDK) and .NET
``double.Parse`` with the invariant culture (Mission Planner; its NaN symbol is exactly "NaN").
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import NoReturn

from mavplan.errors import InputError
from mavplan.formats.atomic import write_text_atomic
from mavplan.mission.items import Mission, MissionItem

HEADER_110 = "QGC WPL 110"  # row 0 = planned home (Mission Planner / ArduPilot convention)
HEADER_120 = "QGC WPL 120"  # old QGC: no home row, DO_JUMP param1 counts from 0
DO_JUMP = 177
_FIELDS = (
    "seq", "current", "frame", "command", "param1", "param2", "param3", "param4",
    "lat", "lon", "alt", "autocontinue",
)  # fmt: skip


# --------------------------------------------------------------------------------------- writing


def dumps_waypoints(mission: Mission) -> str:
    """Serialize ``mission`` as ``QGC WPL 110`` text: home row 0, then items from seq 1.

    Items keep their frame and params as they are; a DO_JUMP param1 (1-based item index) is then
    exactly the target's seq. params/lat/lon get 8 decimals (~1 mm; pymavlink's own writer uses 6
    and drifts up to 5e-7°), altitudes 6. LF line endings; every reader accepts them.
    """
    lat, lon, alt = mission.home
    rows = [HEADER_110, f"0\t1\t0\t16\t0\t0\t0\t0\t{_f(lat, 8)}\t{_f(lon, 8)}\t{_f(alt, 6)}\t1"]
    for seq, item in enumerate(mission.items, start=1):
        fields = [str(seq), "0", str(int(item.frame)), str(int(item.command))]
        fields += [_f(p, 8) for p in item.params]
        fields += [_f(item.lat, 8), _f(item.lon, 8), _f(item.alt, 6)]
        fields.append("1" if item.autocontinue else "0")
        rows.append("\t".join(fields))
    return "\n".join(rows) + "\n"


def write_waypoints(path: str | os.PathLike[str], mission: Mission) -> None:
    """Write ``mission`` to ``path`` as ``QGC WPL 110``, atomically."""
    write_text_atomic(path, dumps_waypoints(mission))


def _f(x: float, decimals: int) -> str:
    x = float(x)
    if math.isnan(x):
        return "NaN"
    if math.isinf(x):
        raise ValueError(f"cannot write an infinite value ({x}) to a waypoint file")
    text = f"{x:.{decimals}f}"
    return text.lstrip("-") if float(text) == 0 else text  # no "-0.00000000"


# --------------------------------------------------------------------------------------- reading


def read_waypoints(path: str | os.PathLike[str]) -> Mission:
    """Read a ``QGC WPL 110``/``120`` file; see :func:`loads_waypoints`."""
    source = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8-sig")
    except UnicodeDecodeError:
        _fail(source, "not a QGC WPL waypoint file (not UTF-8 text)")
    except OSError as e:
        _fail(source, f"cannot read: {e.strerror or e}")
    return loads_waypoints(text, source=source)


def loads_waypoints(text: str, *, source: str = "<waypoints>") -> Mission:
    """Parse ``QGC WPL 110`` (row 0 = home) or ``120`` (no home row) text into a :class:`Mission`.

    Accepts CRLF or LF, blank lines and ``#`` comments; fields split on tabs, or on any whitespace
    if a row has no tab. Row 0 of a 110 file becomes ``Mission.home`` (lat, lon, alt AMSL), not an
    item; without a home row the home is (0, 0, 0), as in a plan never given one. Frames are kept
    as written (Mission Planner puts DO commands in frame 3, ArduPilot in 0; re-framing for a given
    autopilot is the dialect's job). A 110 file is taken to be for ArduPilot, whose convention the
    home row is. ``seq`` and ``current`` are not used: rows are items in file order.
    """
    lines = [(n, line.strip().lstrip("\ufeff")) for n, line in enumerate(text.splitlines(), 1)]
    lines = [(n, line) for n, line in lines if line and not line.startswith("#")]
    if not lines:
        _fail(source, f"empty file; expected a first line {HEADER_110!r}")
    header = " ".join(lines[0][1].split())
    if header not in (HEADER_110, HEADER_120):
        _fail(source, _header_problem(header))

    rows = [(n, _parse_row(line, source, n)) for n, line in lines[1:]]
    home = (0.0, 0.0, 0.0)
    if header == HEADER_110 and rows and rows[0][1][0] == 0:
        home_row = rows.pop(0)[1]
        home = (home_row[8], home_row[9], home_row[10])
    jump_offset = 1 if header == HEADER_120 else 0
    items = []
    for _, row in rows:
        command = int(row[3])
        params = (row[4], row[5], row[6], row[7])
        if command == DO_JUMP:
            params = (params[0] + jump_offset,) + params[1:]
        items.append(
            MissionItem(
                command=command,
                frame=int(row[2]),
                params=params,
                lat=row[8],
                lon=row[9],
                alt=row[10],
                autocontinue=row[11] != 0,
            )
        )
    return Mission(
        items=tuple(items),
        home=home,
        firmware="ardupilot" if header == HEADER_110 else "px4",
    )


def _parse_row(line: str, source: str, line_no: int) -> list[float]:
    """12 numbers; the integer columns (seq, current, frame, command, autocontinue) checked."""
    fields = [f.strip() for f in line.split("\t")] if "\t" in line else line.split()
    if len(fields) != 12:
        _fail(source, f"line {line_no}: expected 12 fields, got {len(fields)}", line=True)
    values = []
    for k, field in enumerate(fields):
        name = _FIELDS[k]
        try:
            value = float(field)
        except ValueError:
            _fail(source, f"line {line_no}: {name} is not a number: {field!r}", line=True)
        if k in (0, 1, 2, 3, 11) and not value.is_integer():
            _fail(source, f"line {line_no}: {name} must be an integer, got {field!r}", line=True)
        values.append(value)
    return values


def _header_problem(header: str) -> str:
    """Explain a bad first line, recognising the other text files people pass by mistake."""
    if header.startswith("QGC WPL"):
        return f"unsupported waypoint file {header!r} (expected {HEADER_110!r} or {HEADER_120!r})"
    shown = header if len(header) <= 40 else header[:37] + "..."
    problem = f"not a QGC WPL waypoint file (first line is {shown!r}, expected {HEADER_110!r})"
    parts = header.split()
    if len(parts) == 2 and all(_is_float(p) for p in parts):
        problem += "; it looks like an ArduPilot fence point list (lat lon per line), not a mission"
    return problem


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _fail(source: str, message: str, *, line: bool = False) -> NoReturn:
    # "x.waypoints line 7: ..." reads better than "x.waypoints: line 7: ..."
    raise InputError(f"{source} {message}" if line else f"{source}: {message}")
