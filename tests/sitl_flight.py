"""Survey flights by the real autopilots (SITL), for ``tests/test_flight.py`` and
``benchmarks/flown.py``: a test city, the survey of it, the upload, the flight, the check.

* :func:`city_map` writes a deterministic test city: a rectangular AOI and a grid of box
  buildings whose heights cycle through at, above and below the flight level. The cities the
  flight tests and ``benchmarks/flown.py`` fly (:data:`CITIES`) are in ``tests/data/sitl_city/``,
  written by ``python tests/sitl_flight.py`` (:func:`write_cities`).
* :func:`plan_survey` plans it with ``mavplan plan`` (a real camera preset), with two rally
  points added to the ``.plan``.
* :func:`fly` flies what the vehicle holds (arm, AUTO / mission start) until the last waypoint
  is reached or a timeout, recording the vehicle's own telemetry (``GLOBAL_POSITION_INT``,
  ``CAMERA_FEEDBACK`` / ``CAMERA_IMAGE_CAPTURED``) as a ``.tlog`` that ends there.
* :func:`check` is ``mavplan check FLIGHT.tlog --plan FILE.plan --obstacles F --json``.

Examples
--------
>>> aoi, buildings = city_files("copter")                                     # doctest: +SKIP
>>> plan = plan_survey(aoi, buildings, vehicle, HOME, 40, tmp / "c.plan")  # doctest: +SKIP
>>> flight = fly(vehicle, plan, 300, tmp / "flight.tlog")                  # doctest: +SKIP
>>> check(flight.tlog, plan, buildings)["photos"]                          # doctest: +SKIP
{'taken': 131, 'planned': 131}
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

from sitl_vehicles import SitlVehicle

from mavplan.cli import main
from mavplan.formats import read_mission
from mavplan.mission.dialect import vehicle_items
from mavplan.mission.items import Mission

CAMERA = "sony-a6000-16mm"
# The home every test city is laid out from (lat, lon, alt AMSL, heading: the plane takes off
# north, the cities for it start 350 m north of home).
HOME = (60.1700, 24.9400, 10.0, 0.0)
CITY_DIR = Path(__file__).parent / "data" / "sitl_city"
# The test cities (city_map's arguments): "copter" and "plane" for the flight tests (small:
# CI time), "dense-copter" / "dense-plane" for the flown benchmark (more, closer buildings).
CITIES = {
    "copter": {"altitude": 40.0, "size_m": (240.0, 180.0), "origin_m": (30.0, 30.0),
               "grid": (3, 2)},
    "plane": {"altitude": 60.0, "size_m": (300.0, 200.0), "origin_m": (350.0, -150.0),
              "grid": (2, 2), "building_m": 30.0},
    "dense-copter": {"altitude": 40.0, "size_m": (300.0, 240.0), "origin_m": (30.0, 30.0),
                     "grid": (5, 4), "building_m": 22.0},
    "dense-plane": {"altitude": 60.0, "size_m": (500.0, 400.0), "origin_m": (350.0, -250.0),
                    "grid": (4, 3), "building_m": 30.0},
}  # fmt: skip
# Altitude frames of one class: relative (3 and its _INT 6) and AMSL (0 and its _INT 5).
FRAME_CLASS = {0: 0, 5: 0, 3: 3, 6: 3}
# PX4's GCS link streams at 50 Hz of simulated time that a survey check does not need
# (ATTITUDE, ATTITUDE_QUATERNION, ATTITUDE_TARGET, POSITION_TARGET_LOCAL_NED,
# LOCAL_POSITION_NED, SERVO_OUTPUT_RAW, RC_CHANNELS): off, so that Python keeps up at 10x.
PX4_QUIET = (30, 31, 83, 85, 32, 36, 65)
POSITION_HZ = 5.0
MAV_CMD_SET_MESSAGE_INTERVAL = 511
MAV_CMD_NAV_RETURN_TO_LAUNCH = 20
GLOBAL_POSITION_INT = 33


def offset(home: tuple[float, ...], north_m: float, east_m: float) -> tuple[float, float]:
    """(lat, lon) ``north_m`` / ``east_m`` from ``home`` (flat earth: fine over a km)."""
    lat, lon = home[0], home[1]
    return lat + north_m / 111_320, lon + east_m / (111_320 * math.cos(math.radians(lat)))


def ring(home: tuple[float, ...], n0: float, e0: float, n1: float,
         e1: float) -> list[list[float]]:  # fmt: skip
    """A closed GeoJSON ring [lon, lat] of the box n0..n1 north, e0..e1 east of ``home``."""
    corners = [(n0, e0), (n0, e1), (n1, e1), (n1, e0), (n0, e0)]
    return [[lon, lat] for lat, lon in (offset(home, n, e) for n, e in corners)]


def city_map(directory: Path, home: tuple[float, ...], *, size_m: tuple[float, float],
             altitude: float, origin_m: tuple[float, float] = (30.0, 30.0),
             grid: tuple[int, int] = (2, 2), building_m: float = 25.0,
             name: str = "city") -> tuple[Path, Path]:  # fmt: skip
    """Write a test city: ``NAME-aoi.geojson`` and ``NAME-buildings.geojson`` in ``directory``.

    Parameters
    ----------
    directory
        Where the two files go.
    home
        (lat, lon, ...): the ENU origin of the map.
    size_m
        (east, north) size of the AOI, whose south-west corner is ``origin_m`` (north, east)
        from home.
    altitude
        The survey's flight level: building heights cycle through ``altitude`` (at flight
        level), ``altitude + 15`` (above) and ``altitude - 25`` (overflown), so that every map
        of two buildings or more has one at and one above flight level.
    grid
        (columns, rows) of buildings, each ``building_m`` square, centred in its cell of the
        AOI; odd cells shifted by a fixed fraction so that sweeps do not line up with them.
    name
        The files' prefix.

    Returns
    -------
    (Path, Path)
        The AOI and the buildings (``height`` and ``name`` properties).
    """
    n0, e0 = origin_m
    width, depth = size_m
    aoi = {"type": "Polygon", "coordinates": [ring(home, n0, e0, n0 + depth, e0 + width)]}
    cols, rows = grid
    heights = (altitude, altitude + 15.0, altitude - 25.0)
    features = []
    for k in range(cols * rows):
        c, r = k % cols, k // cols
        shift = 0.15 * building_m if k % 2 else -0.1 * building_m
        ce = e0 + (c + 0.5) * width / cols + shift
        cn = n0 + (r + 0.5) * depth / rows - shift
        h = building_m / 2
        features.append({"type": "Feature",
                         "properties": {"name": f"b{k + 1}", "height": heights[k % 3]},
                         "geometry": {"type": "Polygon",
                                      "coordinates": [ring(home, cn - h, ce - h, cn + h,
                                                           ce + h)]}})  # fmt: skip
    aoi_path = directory / f"{name}-aoi.geojson"
    buildings = directory / f"{name}-buildings.geojson"
    aoi_path.write_text(json.dumps(aoi))
    buildings.write_text(json.dumps({"type": "FeatureCollection", "features": features}))
    return aoi_path, buildings


def courtyard_map(directory: Path, home: tuple[float, ...], *, altitude: float,
                  origin_m: tuple[float, float] = (30.0, 30.0), size_m: float = 160.0,
                  block_m: float = 100.0, yard_m: float = 60.0,
                  above_m: float = 5.0) -> tuple[Path, Path, list[list[float]]]:  # fmt: skip
    """Write a perimeter block round a courtyard: ``courtyard-aoi.geojson`` (a ``size_m``
    square, its south-west corner ``origin_m`` (north, east) from home) and
    ``courtyard-buildings.geojson`` (four buildings ``above_m`` above the flight level
    ``altitude`` round a ``yard_m`` square courtyard, the block ``block_m`` square, centred in
    the AOI) in ``directory``.

    Returns
    -------
    (Path, Path, ring)
        The AOI, the buildings and the courtyard's ring ([lon, lat]).
    """
    n0, e0 = origin_m
    lo, hi = (size_m - block_m) / 2, (size_m + block_m) / 2
    y0, y1 = (size_m - yard_m) / 2, (size_m + yard_m) / 2
    sides = [(lo, lo, y0, hi), (y1, lo, hi, hi), (y0, lo, y1, y0), (y0, y1, y1, hi)]
    features = [{"type": "Feature", "properties": {"name": f"w{k + 1}",
                                                   "height": altitude + above_m},
                 "geometry": {"type": "Polygon", "coordinates": [
                     ring(home, n0 + a, e0 + b, n0 + c, e0 + e)]}}
                for k, (a, b, c, e) in enumerate(sides)]  # fmt: skip
    aoi = directory / "courtyard-aoi.geojson"
    buildings = directory / "courtyard-buildings.geojson"
    aoi.write_text(json.dumps({"type": "Polygon", "coordinates": [
        ring(home, n0, e0, n0 + size_m, e0 + size_m)]}))  # fmt: skip
    buildings.write_text(json.dumps({"type": "FeatureCollection", "features": features}))
    return aoi, buildings, ring(home, n0 + y0, e0 + y0, n0 + y1, e0 + y1)


def city_files(name: str) -> tuple[Path, Path]:
    """The AOI and buildings of the test city ``name`` (:data:`CITIES`) in ``tests/data``."""
    return CITY_DIR / f"{name}-aoi.geojson", CITY_DIR / f"{name}-buildings.geojson"


def write_cities(directory: Path = CITY_DIR) -> list[Path]:
    """Write every test city of :data:`CITIES` (laid out from :data:`HOME`) into
    ``directory``; the files written."""
    directory.mkdir(parents=True, exist_ok=True)
    return [p for name, args in CITIES.items()
            for p in city_map(directory, HOME, name=name, **args)]  # fmt: skip


def launch_home(plan: Path, home: tuple[float, ...]) -> tuple[float, float, float, float]:
    """``home`` (lat, lon, alt AMSL, heading) with the heading the plan's fixed wing launches
    along (its ``mavplan`` block's ``launch_heading_deg``; none: ``home``'s own): the heading
    the SITL plane is armed facing, as a pilot sets it on the field."""
    heading = json.loads(plan.read_text()).get("mavplan", {}).get("launch_heading_deg")
    return (*home[:3], float(home[3] if heading is None else heading))


def plan_survey(aoi: Path, buildings: Path | None, vehicle: SitlVehicle,
                home: tuple[float, ...], altitude: float, out: Path, *extra: str,
                rally: bool = True) -> Path:  # fmt: skip
    """``mavplan plan`` of ``aoi`` for ``vehicle`` (ArduPlane: a fixed-wing survey) with the
    camera :data:`CAMERA` at its default overlaps (70 % / 70 %), plus two rally points.

    Returns
    -------
    Path
        ``out``.
    """
    kind = ["--vehicle", "fixedwing"] if vehicle.kind == "arduplane" else []
    obstacles = ["--obstacles", str(buildings)] if buildings is not None else []
    assert main(["plan", str(aoi), *obstacles, "--camera", CAMERA, "--altitude", f"{altitude:g}",
                 *kind, "--firmware", vehicle.firmware, "--home", f"{home[0]},{home[1]}",
                 "--home-alt", f"{home[2]:g}", *extra, "-o", str(out), "--quiet"]) == 0
    if rally:
        plan = json.loads(out.read_text())
        points = [(*offset(home, -30, -20), 35.5), (*offset(home, 20, -40), 50.0)]
        plan["rallyPoints"] = {"version": 2, "points": [list(p) for p in points]}
        out.write_text(json.dumps(plan, indent=2))
    return out


def cli(*argv: str) -> tuple[int, str, str]:
    """``mavplan ARGV``: exit code, stdout, stderr."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(list(argv))
    return code, out.getvalue(), err.getvalue()


def upload(plan: Path, vehicle: SitlVehicle, *extra: str) -> tuple[int, str, str]:
    """``mavplan upload PLAN --connect URL`` (verified): exit code, stdout, stderr."""
    return cli("upload", str(plan), "--connect", vehicle.url, "--timeout", "60", *extra)


def download(vehicle: SitlVehicle, out: Path) -> Mission:
    """``mavplan download`` into ``out``, read back."""
    code, _, err = cli("download", "--connect", vehicle.url, "-o", str(out), "--quiet",
                       "--timeout", "60")  # fmt: skip
    assert code == 0, err
    return read_mission(out)


def assert_same_mission(sent: Mission, got: Mission, kind: str) -> None:
    """What flies the survey is what was planned: commands, positions (1e-7°), altitudes
    (1 cm), altitude frames, trigger distances, speeds, fence vertices, rally points (ArduPilot
    keeps whole metres of a rally altitude)."""
    assert [i.command for i in got.items] == [i.command for i in sent.items]
    for k, (a, b) in enumerate(zip(sent.items, got.items), start=1):
        where = f"item {k} (command {a.command}): {a} vs {b}"
        if a.is_positional:
            assert abs(a.lat - b.lat) <= 0.51e-7 and abs(a.lon - b.lon) <= 0.51e-7, where
            assert abs(a.alt - b.alt) < 0.01, where
            assert FRAME_CLASS[a.frame] == FRAME_CLASS[b.frame], where
        if a.command == 206:  # DO_SET_CAM_TRIGG_DIST: distance, trigger once at once
            assert math.isclose(a.params[0], b.params[0], rel_tol=1e-6), where
            assert a.params[2] == b.params[2], where
        if a.command == 178:  # DO_CHANGE_SPEED
            assert math.isclose(a.params[1], b.params[1], rel_tol=1e-6), where
    assert [p.inclusion for p in got.fence_polygons] == [p.inclusion for p in sent.fence_polygons]
    for p, q in zip(sent.fence_polygons, got.fence_polygons):
        assert len(p.vertices) == len(q.vertices)
        assert all(abs(a - c) <= 0.51e-7 and abs(b - d) <= 0.51e-7
                   for (a, b), (c, d) in zip(p.vertices, q.vertices))  # fmt: skip
    assert len(got.rally_points) == len(sent.rally_points)
    alt_tol = 1.0 if kind != "px4" else 1e-3
    for (a, b, h), (c, d, g) in zip(sent.rally_points, got.rally_points):
        assert abs(a - c) <= 0.51e-7 and abs(b - d) <= 0.51e-7 and abs(h - g) < alt_tol


def last_waypoint(mission: Mission, firmware: str) -> int:
    """The MISSION_ITEM_REACHED sequence number of the mission's last waypoint on
    ``firmware`` (ArduPilot counts its home as item 0, PX4 has none)."""
    items = vehicle_items(mission, firmware)
    first = 1 if firmware == "ardupilot" else 0
    return max(k for k, it in enumerate(items) if k >= first and it.command == 16)


@dataclass(frozen=True)
class Flight:
    """A flight as the vehicle reported it: ``reached`` the highest MISSION_ITEM_REACHED
    (``-1``: none) against ``last`` the last waypoint's, ``photos`` the photo messages it sent
    (CAMERA_FEEDBACK, or distinct CAMERA_IMAGE_CAPTURED indices), ``wall_s`` the wall time from
    the mission start to the end of the ``tlog``, ``flight_s`` the same on the vehicle's clock."""

    tlog: Path
    last: int
    reached: int
    photos: int
    wall_s: float
    flight_s: float
    texts: tuple[str, ...]

    @property
    def complete(self) -> bool:
        return self.reached >= self.last


def _quiet(vehicle: SitlVehicle) -> None:
    """The streams the check reads, at the rates it needs, on the monitoring link."""
    m = vehicle.monitor
    if vehicle.kind == "px4":
        for msg_id in PX4_QUIET:
            m.command(MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, -1)
    m.command(MAV_CMD_SET_MESSAGE_INTERVAL, GLOBAL_POSITION_INT, 1e6 / POSITION_HZ)


def fly(vehicle: SitlVehicle, plan: Path, timeout_s: float, tlog: Path,
        wall_timeout_s: float | None = None, stop_after_photos: int | None = None) -> Flight:
    """Fly the mission ``vehicle`` holds (uploaded from ``plan``) from the ground until its last
    waypoint is reached, or ``timeout_s`` pass on the vehicle's clock (a loaded machine slows a
    SITL below its speedup: wall time would cut a flight short), or ``wall_timeout_s`` (default
    ``timeout_s``) of wall time; recorded as the ``.tlog`` ``tlog`` from just before the
    mission start to there. ``stop_after_photos``: send it home (RTL) once it has taken that
    many photos, and end there. A vehicle still in the air from an earlier flight (a copter on
    its way home) is first waited for until it has landed and disarmed. Returns what the
    vehicle reported."""
    mission = read_mission(plan)
    last = last_waypoint(mission, vehicle.firmware)
    wait_disarmed(vehicle, wall_timeout_s or timeout_s)
    _quiet(vehicle)
    vehicle.monitor.start_recording(tlog)
    mark = vehicle.monitor.mark()
    start = time.monotonic()
    vehicle.start_mission()
    _wait_reached(vehicle, last, mark, timeout_s, wall_timeout_s or timeout_s, stop_after_photos)
    time.sleep(1.0)  # the last photo messages, if any are still on the way
    vehicle.monitor.stop_recording()
    wall = time.monotonic() - start
    reached = [m.seq for m in vehicle.monitor.since(mark, "MISSION_ITEM_REACHED")]
    boots = [m.time_boot_ms for m in vehicle.monitor.since(mark, "GLOBAL_POSITION_INT")]
    return Flight(tlog=tlog, last=last, reached=max(reached, default=-1),
                  photos=_photos(vehicle, mark), wall_s=wall,
                  flight_s=(boots[-1] - boots[0]) / 1000 if len(boots) > 1 else 0.0,
                  texts=tuple(vehicle.monitor.texts(mark)))  # fmt: skip


def wait_disarmed(vehicle: SitlVehicle, timeout_s: float) -> None:
    """Wait (wall time) until ``vehicle`` is disarmed: landed after an earlier flight."""
    end = time.monotonic() + timeout_s
    while vehicle.monitor.armed() and time.monotonic() < end:
        time.sleep(1.0)


def _photos(vehicle: SitlVehicle, mark: int) -> int:
    m = vehicle.monitor
    captured = {c.image_index for c in m.since(mark, "CAMERA_IMAGE_CAPTURED")}
    return len(m.since(mark, "CAMERA_FEEDBACK")) + len(captured)


def _wait_reached(vehicle: SitlVehicle, last: int, mark: int, timeout_s: float,
                  wall_timeout_s: float, stop_after_photos: int | None) -> None:  # fmt: skip
    """Wait for MISSION_ITEM_REACHED ``last`` (messages from ``mark`` on) until ``timeout_s``
    on the vehicle's clock (time_boot_ms of its positions) or ``wall_timeout_s``; or until
    ``stop_after_photos`` photos, then RTL."""
    m = vehicle.monitor
    wall_end = time.monotonic() + wall_timeout_s
    boot0 = None
    while time.monotonic() < wall_end:
        if m.wait("MISSION_ITEM_REACHED", lambda r: r.seq >= last, 0.5, since=mark) is not None:
            return
        if stop_after_photos is not None and _photos(vehicle, mark) >= stop_after_photos:
            ack = m.command(MAV_CMD_NAV_RETURN_TO_LAUNCH)
            assert ack is not None and ack.result == 0, f"RTL refused: {ack}"
            time.sleep(2.0)  # on its way home: the track leaves the survey
            return
        boots = m.since(mark, "GLOBAL_POSITION_INT")
        if boots:
            boot0 = boots[0].time_boot_ms if boot0 is None else boot0
            if (boots[-1].time_boot_ms - boot0) / 1000 > timeout_s:
                return


def check(tlog: Path | list[Path], plan: Path, buildings: Path | None, *extra: str) -> dict:
    """``mavplan check TLOG... --plan PLAN [--obstacles BUILDINGS] EXTRA... --json``, parsed."""
    logs = [str(t) for t in (tlog if isinstance(tlog, list) else [tlog])]
    obstacles = ["--obstacles", str(buildings)] if buildings is not None else []
    code, out, err = cli("check", *logs, "--plan", str(plan), *obstacles, *extra, "--json")
    assert code == 0, err
    return json.loads(out)


if __name__ == "__main__":
    for written in write_cities():
        print(written)
