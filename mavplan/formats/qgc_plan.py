"""QGroundControl ``.plan`` files: write what QGC and MAVSDK load, read what QGC writes.

The rules are those QGC's loader and MAVSDK's importer actually enforce (see
``shared/reference/qgc-plan-format.md``), not the incomplete official page. The writer emits
only the current layout, all SimpleItems, so QGC uploads our items exactly as written (QGC only
re-plans complex items). The reader also takes QGC's legacy item layouts and survey complex items,
whose generated ``Items`` are flattened as MAVSDK does.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any, Literal, NoReturn

from mavplan.errors import InputError
from mavplan.formats.atomic import write_text_atomic
from mavplan.mission.items import (
    AUTOPILOT_ARDUPILOT,
    AUTOPILOT_PX4,
    FRAME_GLOBAL_RELATIVE_ALT,
    MAV_TYPE_QUADROTOR,
    FenceCircle,
    FencePolygon,
    Mission,
    MissionItem,
)

GROUND_STATION = "mavplan"
DO_JUMP = 177
ALT_MODE_RELATIVE = 1  # QGC AltMode "Relative" = MAV_FRAME_GLOBAL_RELATIVE_ALT
_FIRMWARE_TYPES = {"px4": AUTOPILOT_PX4, "ardupilot": AUTOPILOT_ARDUPILOT}
# Survey versions whose generated items live in TransectStyleComplexItem.Items. QGC also reads
# 2 and 3 (a legacy "grid" layout it re-plans on load), which we cannot reproduce.
_SURVEY_ITEM_VERSIONS = (4, 5)
_QGC_SURVEY_VERSIONS = range(2, 6)

PolygonKind = Literal["survey", "inclusion"]
LatLon = tuple[float, float]
# A parsed SimpleItem: the item, its doJumpId (None if absent) and where it is, for messages.
_Parsed = tuple[MissionItem, int | None, str]


# --------------------------------------------------------------------------------------- writing


METADATA_KEY = "mavplan"


def dumps_plan(mission: Mission) -> str:
    """Serialize ``mission`` as a ``.plan`` that QGC and MAVSDK both load.

    Deterministic (sorted keys, fixed rounding), so the same Mission always gives the same bytes
    and plans can be diffed and checked into version control.
    """
    firmware = _FIRMWARE_TYPES.get(mission.firmware)
    if firmware is None:
        raise InputError(
            f"unknown firmware {mission.firmware!r} (expected one of: {', '.join(_FIRMWARE_TYPES)})"
        )
    lat, lon, alt = mission.home
    plan = {
        "fileType": "Plan",
        "version": 1,
        "groundStation": GROUND_STATION,
        "mission": {
            "version": 2,
            "firmwareType": firmware,
            "vehicleType": int(mission.vehicle_type),
            "cruiseSpeed": _num(mission.cruise_speed),
            "hoverSpeed": _num(mission.hover_speed),
            "globalPlanAltitudeMode": ALT_MODE_RELATIVE,
            "plannedHomePosition": [_deg(lat), _deg(lon), _num(alt)],
            "items": [_item_json(item, seq) for seq, item in enumerate(mission.items, start=1)],
        },
        "geoFence": {
            "version": 2,
            "polygons": [
                {
                    "version": 1,
                    "inclusion": bool(p.inclusion),
                    "polygon": [[_deg(a), _deg(b)] for a, b in p.vertices],
                }
                for p in mission.fence_polygons
            ],
            "circles": [
                {
                    "version": 1,
                    "inclusion": bool(c.inclusion),
                    "circle": {
                        "center": [_deg(c.center[0]), _deg(c.center[1])],
                        "radius": _num(c.radius),
                    },
                }
                for c in mission.fence_circles
            ],
        },
        "rallyPoints": {
            "version": 2,
            "points": [[_deg(a), _deg(b), _num(h)] for a, b, h in mission.rally_points],
        },
    }
    if mission.metadata:
        # Survey figures for `mavplan info` (area, GSD, footprint…) that no QGC key holds. QGC and
        # MAVSDK validate only the keys they know and ignore extra top-level keys.
        plan[METADATA_KEY] = mission.metadata
    # allow_nan=False: NaN is already null; an infinity is a bug upstream and must not reach QGC.
    return json.dumps(plan, indent=4, sort_keys=True, allow_nan=False) + "\n"


def write_plan(path: str | os.PathLike[str], mission: Mission) -> None:
    """Write ``mission`` to ``path`` as a ``.plan``, atomically (serialized before opening)."""
    write_text_atomic(path, dumps_plan(mission))


def _item_json(item: MissionItem, seq: int) -> dict[str, Any]:
    """One SimpleItem. ``doJumpId`` = seq, so a DO_JUMP's param1 (a 1-based index) stays valid."""
    obj: dict[str, Any] = {
        "type": "SimpleItem",
        "command": int(item.command),
        "frame": int(item.frame),
        "params": [_num(p) for p in item.params] + [_deg(item.lat), _deg(item.lon), _num(item.alt)],
        "autoContinue": bool(item.autocontinue),
        "doJumpId": seq,
    }
    if item.is_positional and item.frame == FRAME_GLOBAL_RELATIVE_ALT and math.isfinite(item.alt):
        # QGC wants all three or none. AMSLAltAboveTerrain is written as a number, not QGC's own
        # null: a stricter QGC validator rejected null (qgroundcontrol#13762); QGC only uses it
        # for AltitudeMode 3, so the value is not read back for mode 1.
        alt = _num(item.alt)
        obj["AltitudeMode"] = ALT_MODE_RELATIVE
        obj["Altitude"] = alt
        obj["AMSLAltAboveTerrain"] = alt
    return obj


def _deg(x: float) -> float | int | None:
    """Latitude/longitude: 8 decimals (~1 mm), QGC's own precision."""
    return _rounded(x, 8)


def _num(x: float) -> float | int | None:
    """Any other number: 6 decimals, integral values as ints (as QGC writes them)."""
    return _rounded(x, 6)


def _rounded(x: float, ndigits: int) -> float | int | None:
    x = float(x)
    if math.isnan(x):
        return None  # QGC and MAVSDK read null as NaN ("unset / default")
    r = round(x, ndigits)
    return int(r) if r.is_integer() else r


# --------------------------------------------------------------------------------------- reading


def read_plan(path: str | os.PathLike[str]) -> Mission:
    """Read a QGC ``.plan`` file; see :func:`loads_plan`."""
    return loads_plan(_read_text(path), source=str(path))


def loads_plan(text: str, *, source: str = "<plan>") -> Mission:
    """Parse ``.plan`` text into a :class:`Mission`.

    Accepts what QGC loads: current and legacy SimpleItem layouts, survey complex items (their
    generated ``Items`` flattened in place), fence version 2 and rally version 2 (version 1 or
    absent: ignored, as QGC does). DO_JUMP targets are translated from ``doJumpId`` to 1-based item
    indices. ``mission.version`` is not checked (QGC ignores it). Anything QGC would reject, or
    that cannot be turned into plain items, raises :class:`InputError` naming ``source``.
    """
    root = _load_root(text, source)
    mission = root.get("mission")
    if not isinstance(mission, dict):
        _fail(source, "has no 'mission' object; export the plan again from QGroundControl")

    home = _coordinate(mission.get("plannedHomePosition"), 3, source, "mission.plannedHomePosition")
    raw_items = mission.get("items")
    if not isinstance(raw_items, list):
        _fail(source, "mission.items is missing or not a list")

    parsed: list[_Parsed] = []
    for n, obj in enumerate(raw_items, start=1):
        where = f"mission item {n}"
        kind = obj.get("type") if isinstance(obj, dict) else None
        if kind == "SimpleItem":
            parsed.append(_simple_item(obj, source, where))
        elif kind == "ComplexItem":
            parsed.extend(_survey_items(obj, source, where))
        else:
            _fail(
                source,
                f"{where}: unknown item type {_short(kind)} (expected SimpleItem or ComplexItem)",
            )

    firmware = "ardupilot" if mission.get("firmwareType") == AUTOPILOT_ARDUPILOT else "px4"
    polygons, circles = _fence(root.get("geoFence"), source)
    return Mission(
        items=_resolve_jumps(parsed, source),
        home=home,
        firmware=firmware,
        vehicle_type=int(_optional_number(mission, "vehicleType", MAV_TYPE_QUADROTOR, source)),
        cruise_speed=_optional_number(mission, "cruiseSpeed", Mission.cruise_speed, source),
        hover_speed=_optional_number(mission, "hoverSpeed", Mission.hover_speed, source),
        fence_polygons=polygons,
        fence_circles=circles,
        rally_points=_rally(root.get("rallyPoints"), source),
        metadata=dict(root[METADATA_KEY]) if isinstance(root.get(METADATA_KEY), dict) else {},
    )


def read_plan_polygons(path: str | os.PathLike[str]) -> list[tuple[PolygonKind, list[LatLon]]]:
    """Polygons in a plan that can serve as a survey area: survey outlines and inclusion fences.

    Returns ``(kind, [(lat, lon), ...])`` with kind ``"survey"`` or ``"inclusion"``, in file order.
    Only the envelope is validated, not the items, so a survey QGC never generated items for (a
    bare polygon) still yields its outline.
    """
    source = str(path)
    root = _load_root(_read_text(path), source)
    result: list[tuple[PolygonKind, list[LatLon]]] = []
    mission = root.get("mission")
    items = mission.get("items") if isinstance(mission, dict) else None
    for n, obj in enumerate(items if isinstance(items, list) else [], start=1):
        if (
            isinstance(obj, dict)
            and obj.get("type") == "ComplexItem"
            and obj.get("complexItemType") == "survey"
        ):
            result.append(("survey", _vertices(obj.get("polygon"), source, f"mission item {n}")))
    fence = root.get("geoFence")
    for polygon in _fence(fence, source)[0]:
        if polygon.inclusion:
            result.append(("inclusion", list(polygon.vertices)))
    return result


def _read_text(path: str | os.PathLike[str]) -> str:
    try:
        return Path(path).read_text(encoding="utf-8-sig")
    except UnicodeDecodeError:
        _fail(str(path), "not a QGC plan file (not UTF-8 text)")
    except OSError as e:
        _fail(str(path), f"cannot read: {e.strerror or e}")


def _load_root(text: str, source: str) -> dict[str, Any]:
    """Parse JSON and check the envelope QGC checks first: fileType "Plan", version 1."""
    try:
        root = json.loads(text)
    except json.JSONDecodeError as e:
        _fail(
            source,
            f"not a QGC plan file (invalid JSON at line {e.lineno} column {e.colno}: {e.msg})",
        )
    if not isinstance(root, dict):
        _fail(source, "not a QGC plan file (top level is not a JSON object)")
    file_type = root.get("fileType")
    if file_type != "Plan":
        _fail(source, f"not a QGC plan file (fileType is {_short(file_type)}, expected 'Plan')")
    version = root.get("version")
    if version != 1 or isinstance(version, bool):
        _fail(
            source,
            f"unsupported plan version {_short(version)} (QGroundControl reads only "
            "version 1); export the plan again from QGroundControl",
        )
    return root


def _simple_item(obj: dict[str, Any], source: str, where: str) -> _Parsed:
    """One SimpleItem in any QGC layout → (item, doJumpId or None, where)."""
    params = obj.get("params")
    if params is None and all(f"param{i}" in obj for i in range(1, 5)):
        params = [obj[f"param{i}"] for i in range(1, 5)]  # V1: separate param1..param4 keys
    if "coordinate" in obj:  # V2: params 1-4 plus coordinate [lat, lon, alt]
        if not isinstance(params, list) or len(params) != 4:
            _fail(source, f"{where}: legacy item with 'coordinate' needs 4 params")
        params = params + list(_coordinate(obj["coordinate"], 3, source, f"{where}: coordinate"))
    if not isinstance(params, list) or len(params) != 7:
        got = f"{len(params)} entries" if isinstance(params, list) else _short(params)
        _fail(source, f"{where}: params must be a list of exactly 7 numbers or null, got {got}")
    values = [_number_or_nan(p, source, f"{where}: params[{i}]") for i, p in enumerate(params)]
    auto_continue = obj.get("autoContinue")
    if not isinstance(auto_continue, bool):
        _fail(source, f"{where}: autoContinue must be true or false, got {_short(auto_continue)}")
    jump_id = obj.get("doJumpId")
    item = MissionItem(
        command=_integer(obj.get("command"), source, f"{where}: command"),
        frame=_integer(obj.get("frame"), source, f"{where}: frame"),
        params=(values[0], values[1], values[2], values[3]),
        lat=values[4],
        lon=values[5],
        alt=values[6],
        autocontinue=auto_continue,
    )
    return item, None if jump_id is None else _integer(jump_id, source, f"{where}: doJumpId"), where


def _survey_items(obj: dict[str, Any], source: str, where: str) -> list[_Parsed]:
    """A survey's generated items, flattened. Other complex items cannot become plain items."""
    kind = obj.get("complexItemType")
    if kind != "survey":
        _fail(
            source,
            f"{where}: complex item {_short(kind)} is not supported (only 'survey'); "
            "replace it with a survey or waypoints in QGroundControl",
        )
    version = obj.get("version")
    if version not in _SURVEY_ITEM_VERSIONS or isinstance(version, bool):
        if version in _QGC_SURVEY_VERSIONS:
            _fail(
                source,
                f"{where}: survey version {version} is a legacy layout without generated "
                "items; open and save the plan in a current QGroundControl",
            )
        _fail(
            source,
            f"{where}: survey version {_short(version)} is not supported (QGroundControl writes 5)",
        )
    transect = obj.get("TransectStyleComplexItem")
    sub_items = transect.get("Items") if isinstance(transect, dict) else None
    if not isinstance(sub_items, list) or not sub_items:
        _fail(
            source,
            f"{where}: survey has no generated items (TransectStyleComplexItem.Items); "
            "open the plan in QGroundControl and save it again",
        )
    result = []
    for k, sub in enumerate(sub_items):
        sub_where = f"{where} Items[{k}]"
        if not isinstance(sub, dict) or sub.get("type") != "SimpleItem":
            _fail(source, f"{sub_where}: expected a SimpleItem")
        result.append(_simple_item(sub, source, sub_where))
    return result


def _resolve_jumps(parsed: list[_Parsed], source: str) -> tuple[MissionItem, ...]:
    """DO_JUMP param1 in a .plan is the target's doJumpId; a Mission stores the 1-based index."""
    index_of: dict[int, int] = {}
    for index, (_, jump_id, _) in enumerate(parsed, start=1):
        if jump_id is not None:
            index_of.setdefault(jump_id, index)
    items = []
    for item, _, where in parsed:
        if item.command == DO_JUMP:
            target = item.params[0]
            if not target.is_integer() or int(target) not in index_of:
                _fail(
                    source,
                    f"{where}: DO_JUMP target {_short(target)} is not the doJumpId of any item",
                )
            item = MissionItem(
                command=item.command,
                frame=item.frame,
                params=(float(index_of[int(target)]),) + item.params[1:],
                lat=item.lat,
                lon=item.lon,
                alt=item.alt,
                autocontinue=item.autocontinue,
            )
        items.append(item)
    return tuple(items)


def _fence(fence: Any, source: str) -> tuple[tuple[FencePolygon, ...], tuple[FenceCircle, ...]]:
    """geoFence version 2 → polygons and circles; absent or version 1 → none (as QGC)."""
    if fence is None:
        return (), ()
    if not isinstance(fence, dict):
        _fail(source, "geoFence is not a JSON object")
    version = fence.get("version")
    if version is None or version == 1:
        return (), ()
    if version != 2:
        _fail(source, f"geoFence version {_short(version)} is not supported (expected 2)")
    polygons = []
    for n, p in enumerate(_list(fence.get("polygons", []), source, "geoFence.polygons"), start=1):
        where = f"geoFence polygon {n}"
        if not isinstance(p, dict):
            _fail(source, f"{where} is not a JSON object")
        inclusion = p.get("inclusion", True)
        if not isinstance(inclusion, bool):
            _fail(source, f"{where}: inclusion must be true or false")
        polygons.append(FencePolygon(tuple(_vertices(p.get("polygon"), source, where)), inclusion))
    circles = []
    for n, c in enumerate(_list(fence.get("circles", []), source, "geoFence.circles"), start=1):
        where = f"geoFence circle {n}"
        circle = c.get("circle") if isinstance(c, dict) else None
        if not isinstance(circle, dict):
            _fail(source, f"{where}: expected an object with 'circle': {{'center', 'radius'}}")
        inclusion = c.get("inclusion", True)
        if not isinstance(inclusion, bool):
            _fail(source, f"{where}: inclusion must be true or false")
        center = _coordinate(circle.get("center"), 2, source, f"{where}: center")
        radius = _number_or_nan(circle.get("radius"), source, f"{where}: radius")
        circles.append(FenceCircle((center[0], center[1]), radius, inclusion))
    return tuple(polygons), tuple(circles)


def _rally(rally: Any, source: str) -> tuple[tuple[float, float, float], ...]:
    """rallyPoints version 2 → points; absent, empty or version 1 → none (version 1 as QGC)."""
    if rally is None:
        return ()
    if not isinstance(rally, dict):
        _fail(source, "rallyPoints is not a JSON object")
    version = rally.get("version")
    if version is None or version == 1:
        return ()
    if version != 2:
        _fail(source, f"rallyPoints version {_short(version)} is not supported (expected 2)")
    points = _list(rally.get("points", []), source, "rallyPoints.points")
    return tuple(
        _coordinate(p, 3, source, f"rally point {n}") for n, p in enumerate(points, start=1)
    )


def _vertices(value: Any, source: str, where: str) -> list[LatLon]:
    vertices = _list(value, source, f"{where}: polygon")
    return [
        _coordinate(v, 2, source, f"{where}: vertex {k}") for k, v in enumerate(vertices, start=1)
    ]


def _coordinate(value: Any, size: int, source: str, where: str) -> tuple[float, ...]:
    """A QGC geo coordinate: exactly ``size`` entries, [lat, lon] or [lat, lon, alt]; null → NaN."""
    shape = "[lat, lon]" if size == 2 else "[lat, lon, alt]"
    if not isinstance(value, list) or len(value) != size:
        _fail(source, f"{where} must be {shape}, got {_short(value)}")
    return tuple(_number_or_nan(v, source, where) for v in value)


def _list(value: Any, source: str, where: str) -> list[Any]:
    if not isinstance(value, list):
        _fail(source, f"{where} must be a list, got {_short(value)}")
    return value


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _number_or_nan(value: Any, source: str, where: str) -> float:
    if value is None:
        return math.nan
    if not _is_number(value):
        _fail(source, f"{where} must be a number or null, got {_short(value)}")
    return float(value)


def _integer(value: Any, source: str, where: str) -> int:
    if not _is_number(value) or not float(value).is_integer():
        _fail(source, f"{where} must be an integer, got {_short(value)}")
    return int(value)


def _optional_number(obj: dict[str, Any], key: str, default: float, source: str) -> float:
    value = obj.get(key)
    if value is None:
        return default
    if not _is_number(value):
        _fail(source, f"mission.{key} must be a number, got {_short(value)}")
    return float(value)


def _short(value: Any) -> str:
    """repr() for error messages, cut so the message stays on one readable line."""
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _fail(source: str, message: str) -> NoReturn:
    raise InputError(f"{source}: {message}")
