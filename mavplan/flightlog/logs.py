"""Reading flight logs: the vehicle's own track and the photos it reports, from the log alone.

Two kinds of log, both read with pymavlink:

* **telemetry logs** (``.tlog``, what QGC, Mission Planner or pymavlink record from the link):
  records of an 8-byte big-endian microsecond timestamp and one raw MAVLink packet. The track is
  ``GLOBAL_POSITION_INT`` (position, altitude above home in ``relative_alt``); the photos are
  ``CAMERA_FEEDBACK`` (ArduPilot: one per photo really taken) or ``CAMERA_IMAGE_CAPTURED``
  (PX4 and MAVLink cameras). Only the vehicle's messages count: the system that sent the most
  positions (a GCS's own messages, or a second vehicle on the link, are left out).
* **ArduPilot dataflash logs** (``.bin``, written on board): the track is ``POS`` (the EKF's
  position; ``GPS`` when there is no ``POS``), the photos ``CAM`` (the camera's feedback, or the
  trigger when no feedback pin is set) or else ``TRIG``.

Altitudes are metres above home, as the autopilot reports them (``relative_alt``, ``alt_rel``,
``RelHomeAlt``, ``RelAlt``); where a log has only altitudes above sea level they are taken
relative to the home the log records (``HOME_POSITION``, ``ORGN``). Photos reported twice (the
same image index and position) are counted once.

Examples
--------
>>> log = read_flight_log("flight.tlog")                    # doctest: +SKIP
>>> len(log.photos.lat), log.track.alt.max()                # doctest: +SKIP
(77, 30.2)
"""

from __future__ import annotations

import contextlib
import io
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from ..errors import InputError

LogKind = Literal["tlog", "bin"]
TLOG_SUFFIXES = (".tlog", ".mavlink")
BIN_SUFFIXES = (".bin",)
# MAV_AUTOPILOT of the vehicle's HEARTBEAT.
_AUTOPILOTS = {3: "ardupilot", 12: "px4"}
_TLOG_TYPES = ["HEARTBEAT", "GLOBAL_POSITION_INT", "HOME_POSITION", "CAMERA_FEEDBACK",
               "CAMERA_IMAGE_CAPTURED"]  # fmt: skip
_BIN_TYPES = ["POS", "GPS", "CAM", "TRIG", "ORGN"]
# Every dataflash log begins with the FMT record that declares FMT (0xA3 0x95, type 0x80).
DF_FORMAT_RECORD = b"\xa3\x95\x80"


@dataclass(frozen=True)
class Track:
    """The vehicle's positions in time order: ``time_s`` on the log's clock (UNIX seconds: the
    ground station's clock in a ``.tlog``, GPS time in a ``.bin``), ``boot_s`` on the vehicle's
    (seconds since boot), degrees, and metres above home."""

    time_s: np.ndarray
    boot_s: np.ndarray
    lat: np.ndarray
    lon: np.ndarray
    alt: np.ndarray

    def __len__(self) -> int:
        return len(self.time_s)


@dataclass(frozen=True)
class Photos:
    """The photos the vehicle reported, in time order: where each was taken (degrees, metres
    above home), the heading it reports (degrees from north; NaN when the message has none) and
    its image index (-1 when unknown)."""

    time_s: np.ndarray
    lat: np.ndarray
    lon: np.ndarray
    alt: np.ndarray
    yaw_deg: np.ndarray
    index: np.ndarray

    def __len__(self) -> int:
        return len(self.time_s)


@dataclass(frozen=True)
class FlightLog:
    """One flight as its log tells it. ``photo_message`` names the message the photos came from
    (``CAMERA_FEEDBACK``, ``CAMERA_IMAGE_CAPTURED``, ``CAM``, ``TRIG``; None without photos)."""

    path: str
    kind: LogKind
    autopilot: str
    system_id: int
    track: Track
    photos: Photos
    photo_message: str | None


def log_kind(path: str | os.PathLike[str]) -> LogKind:
    """The kind of log ``path``'s suffix names, or a one-line InputError."""
    suffix = Path(path).suffix.lower()
    if suffix in TLOG_SUFFIXES:
        return "tlog"
    if suffix in BIN_SUFFIXES:
        return "bin"
    if suffix == ".ulg":
        raise InputError(f"{path}: PX4 ULog files are not read; give the telemetry log (.tlog) "
                         "the ground station recorded of the flight")  # fmt: skip
    raise InputError(f"{path}: unknown flight log type ({suffix or 'no suffix'}); give a "
                     "telemetry log (.tlog) or an ArduPilot dataflash log (.bin)")  # fmt: skip


def read_flight_log(path: str | os.PathLike[str]) -> FlightLog:
    """Read the track and photos of the flight in ``path`` (``.tlog`` or ``.bin``).

    Parameters
    ----------
    path
        A MAVLink telemetry log (``.tlog``) or an ArduPilot dataflash log (``.bin``).

    Returns
    -------
    FlightLog
        The vehicle's track (at least one position) and the photos it reported (maybe none).

    Raises
    ------
    InputError
        The file is not such a log, or the log holds no position of a vehicle.
    """
    kind = log_kind(path)
    if not Path(path).is_file():
        raise InputError(f"{path}: no such file; check the path of the flight log")
    if Path(path).stat().st_size == 0:
        raise InputError(f"{path}: the file is empty; give the log of a flight")
    return _read_tlog(path) if kind == "tlog" else _read_bin(path)


def _mavutil():
    """pymavlink's mavutil with the MAVLink 2 ``ardupilotmega`` dialect (common included): v2
    packets are what both autopilots send, and a v1 parser would skip them."""
    os.environ.setdefault("MAVLINK20", "1")
    from pymavlink import mavutil

    if mavutil.mavlink.WIRE_PROTOCOL_VERSION != "2.0" or mavutil.current_dialect != "ardupilotmega":
        os.environ["MAVLINK20"] = "1"
        mavutil.set_dialect("ardupilotmega")
    return mavutil


def _read_tlog(path: str | os.PathLike[str]) -> FlightLog:
    mavutil = _mavutil()
    # mavmmaplog directly, not mavlink_connection(): that guesses from the name (a path with
    # "/bin/" in it is executed, one with ":" may become a socket).
    try:
        log = mavutil.mavmmaplog(os.fspath(path))
    except Exception as exc:  # pymavlink raises whatever its parser meets in a foreign file
        raise InputError(f"{path}: not a MAVLink telemetry log ({exc}); give the .tlog the "
                         "ground station recorded") from None  # fmt: skip
    by_system: dict[int, dict[str, list]] = {}
    autopilot: dict[int, int] = {}
    try:
        while (msg := log.recv_match(type=_TLOG_TYPES)) is not None:
            if msg.get_type() == "BAD_DATA":
                continue
            rows = by_system.setdefault(msg.get_srcSystem(), {t: [] for t in _TLOG_TYPES})
            if msg.get_type() == "HEARTBEAT":
                if msg.autopilot in _AUTOPILOTS:
                    autopilot.setdefault(msg.get_srcSystem(), msg.autopilot)
                continue
            rows[msg.get_type()].append((msg._timestamp, msg))
        seen = bool(by_system) or _any_message(log)
    finally:
        log.close()
    if not seen:
        raise InputError(f"{path}: not a MAVLink telemetry log (no MAVLink messages found); "
                         "give the .tlog the ground station recorded")  # fmt: skip
    with_position = {s: len(r["GLOBAL_POSITION_INT"]) for s, r in by_system.items()}
    system = max(with_position, key=with_position.get) if with_position else None
    if system is None or with_position[system] == 0:
        raise InputError(f"{path}: the log has no vehicle position (GLOBAL_POSITION_INT); "
                         "record the vehicle's telemetry with its position stream on")  # fmt: skip
    rows = by_system[system]
    track = _tlog_track(rows["GLOBAL_POSITION_INT"])
    name = _autopilot_name(autopilot.get(system))
    # The message the autopilot reports its photos with first: a log holding both (a MAVLink
    # camera on an ArduPilot vehicle) is read by the autopilot's own.
    readers = {"CAMERA_FEEDBACK": _feedback_photos, "CAMERA_IMAGE_CAPTURED": _captured_photos}
    order = sorted(readers, reverse=name == "px4")
    message = next((m for m in order if rows[m]), None)
    photos = readers[message](rows[message]) if message else _photos([])
    return FlightLog(os.fspath(path), "tlog", name, system, track, _placed(photos, track),
                     message)  # fmt: skip


def _any_message(log, records: int = 500) -> bool:
    """Whether one of the log's first ``records`` parses as a MAVLink message (CRC checked):
    a log of other messages than those read here is still a telemetry log."""
    log.rewind()
    for _ in range(records):
        msg = log.recv_msg()
        if msg is None:
            return False
        if msg.get_type() != "BAD_DATA":
            return True
    return False


def _autopilot_name(code: int | None) -> str:
    return _AUTOPILOTS.get(code, "unknown") if code is not None else "unknown"


def _tlog_track(rows: list) -> Track:
    data = np.array([(t, m.time_boot_ms / 1e3, m.lat / 1e7, m.lon / 1e7, m.relative_alt / 1e3)
                     for t, m in rows if not (m.lat == 0 and m.lon == 0)], float)  # fmt: skip
    if len(data) == 0:
        data = np.zeros((0, 5))
    data = data[np.argsort(data[:, 0], kind="stable")]
    return Track(*(data[:, k] for k in range(5)))


def _feedback_photos(rows: list) -> Photos:
    """CAMERA_FEEDBACK: position in degE7, altitude above home in m, yaw in degrees."""
    return _photos([(t, m.lat / 1e7, m.lng / 1e7, m.alt_rel, m.yaw, m.img_idx,
                     (m.cam_idx, m.img_idx, m.lat, m.lng, m.time_usec))
                    for t, m in rows])  # fmt: skip


def _captured_photos(rows: list) -> Photos:
    """CAMERA_IMAGE_CAPTURED: degE7, relative_alt in mm, heading from the attitude quaternion;
    failed captures (capture_result 0) are no photos."""
    out = []
    for t, m in rows:
        if m.capture_result == 0:
            continue
        out.append((t, m.lat / 1e7, m.lon / 1e7, m.relative_alt / 1e3, _yaw_of(m.q),
                    m.image_index, (m.get_srcComponent(), m.image_index, m.lat, m.lon,
                                    m.time_boot_ms)))  # fmt: skip
    return _photos(out)


def _yaw_of(q) -> float:
    """Heading (degrees from north) of a (w, x, y, z) attitude quaternion; NaN if not one."""
    w, x, y, z = (float(v) for v in q)
    if not math.isclose(w * w + x * x + y * y + z * z, 1.0, abs_tol=0.05):
        return math.nan
    return math.degrees(math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))) % 360.0


def _placed(photos: Photos, track: Track) -> Photos:
    """Photos reported without a position (0, 0: taken before a GNSS fix, or a camera that
    does not know it) placed where the track was at that moment."""
    missing = (photos.lat == 0) & (photos.lon == 0)
    if not missing.any() or len(track) == 0:
        return photos
    at = photos.time_s[missing]
    lat, lon, alt = photos.lat.copy(), photos.lon.copy(), photos.alt.copy()
    lat[missing] = np.interp(at, track.time_s, track.lat)
    lon[missing] = np.interp(at, track.time_s, track.lon)
    alt[missing] = np.interp(at, track.time_s, track.alt)
    return Photos(photos.time_s, lat, lon, alt, photos.yaw_deg, photos.index)


def _photos(rows: list) -> Photos:
    """Photos from (time, lat, lon, alt, yaw, index, identity) rows: repeats of an identity (a
    message resent) dropped, time order."""
    seen: set = set()
    kept = []
    for *values, identity in rows:
        if identity in seen:
            continue
        seen.add(identity)
        kept.append(values)
    data = np.array(kept, float) if kept else np.zeros((0, 6))
    data = data[np.argsort(data[:, 0], kind="stable")]
    return Photos(data[:, 0], data[:, 1], data[:, 2], data[:, 3], data[:, 4],
                  data[:, 5].astype(int))  # fmt: skip


def _read_bin(path: str | os.PathLike[str]) -> FlightLog:
    from pymavlink import DFReader

    with open(path, "rb") as f:
        head = f.read(3)
    if head != DF_FORMAT_RECORD:
        raise InputError(f"{path}: not an ArduPilot dataflash log (it does not begin with a "
                         "format record); give the .bin the autopilot wrote")  # fmt: skip
    rows: dict[str, list] = {t: [] for t in _BIN_TYPES}
    # DFReader prints a line for every byte it cannot parse (a damaged log): kept off stdout.
    with contextlib.redirect_stdout(io.StringIO()):
        try:
            log = DFReader.DFReader_binary(os.fspath(path))
            while (msg := log.recv_match(type=_BIN_TYPES)) is not None:
                rows[msg.get_type()].append((msg._timestamp, msg))
        except Exception as exc:  # DFReader raises whatever its parser meets in a bad file
            raise InputError(f"{path}: cannot read the dataflash log ({exc}); give the .bin "
                             "the autopilot wrote") from None  # fmt: skip
    home_amsl = _bin_home_altitude(rows["ORGN"])
    track = _bin_track(rows["POS"], home_amsl, "POS") or _bin_track(rows["GPS"], home_amsl, "GPS")
    if track is None:
        raise InputError(f"{path}: the log has no vehicle position (POS or GPS messages); "
                         "log the flight with position logging on (LOG_BITMASK)")  # fmt: skip
    cam = rows["CAM"] or rows["TRIG"]
    message = ("CAM" if rows["CAM"] else "TRIG") if cam else None
    photos = _photos([(t, m.Lat, m.Lng, _rel_alt(m, home_amsl, track), _field(m, "Y", "Yaw"),
                       _field(m, "Img", default=-1),
                       (_field(m, "I", default=0), _field(m, "Img", default=-1), m.TimeUS))
                      for t, m in cam])  # fmt: skip
    return FlightLog(os.fspath(path), "bin", "ardupilot", 1, track, _placed(photos, track),
                     message)  # fmt: skip


def _field(msg, *names: str, default: float = math.nan) -> float:
    """The first of ``names`` the message has (field names changed between releases)."""
    for name in names:
        value = getattr(msg, name, None)
        if value is not None:
            return float(value)
    return default


def _bin_home_altitude(origins: list) -> float | None:
    """Home's altitude above sea level: the last ORGN of type 1 (home), else the EKF origin."""
    homes = [m.Alt for _, m in origins if getattr(m, "Type", 0) == 1]
    if homes:
        return float(homes[-1])
    return float(origins[0][1].Alt) if origins else None


def _rel_alt(msg, home_amsl: float | None, track: Track) -> float:
    rel = _field(msg, "RelAlt")
    if math.isfinite(rel):
        return rel
    if home_amsl is not None:
        return float(msg.Alt) - home_amsl
    return float(np.interp(msg._timestamp, track.time_s, track.alt))


def _bin_track(rows: list, home_amsl: float | None, kind: str) -> Track | None:
    """POS (RelHomeAlt: above home) or GPS (fixes of status ≥ 3 only, altitude above sea level)."""
    if kind == "GPS":
        rows = [(t, m) for t, m in rows if getattr(m, "Status", 3) >= 3 and getattr(m, "I", 0) == 0]
    rows = [(t, m) for t, m in rows if not (m.Lat == 0 and m.Lng == 0)]
    if not rows:
        return None
    rel = [_field(m, "RelHomeAlt") for _, m in rows]
    if not all(math.isfinite(r) for r in rel):
        base = home_amsl if home_amsl is not None else float(rows[0][1].Alt)
        rel = [float(m.Alt) - base for _, m in rows]
    data = np.array([(t, m.TimeUS / 1e6, m.Lat, m.Lng, r) for (t, m), r in zip(rows, rel)], float)
    data = data[np.argsort(data[:, 0], kind="stable")]
    return Track(*(data[:, k] for k in range(5)))
