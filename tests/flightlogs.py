"""Real flight logs for tests, written the way autopilots and ground stations write them.

* ``.tlog``: records of an 8-byte big-endian microsecond timestamp and one raw MAVLink 2 packet,
  packed by pymavlink's own encoder (``MAVLink.pack``), as QGC / MAVProxy record the link.
* ``.bin``: ArduPilot's dataflash format (``0xA3 0x95`` + message id + packed fields, each type
  declared by an ``FMT`` message first), with the ``FMT`` of ArduPilot's ``POS``, ``GPS``,
  ``ORGN``, ``CAM`` and ``TRIG`` (``libraries/AP_Logger/LogStructure.h``, ``AP_Camera``).

:func:`simulated_flight` flies a mission's path (as its items give it,
:func:`mavplan.mission.flown.flight_pieces`) at a steady speed, photographing where the camera
is on as the autopilot does (start line, every trigger distance, end line), optionally stopping
at a share of the path and flying straight home: the vehicle's samples and photos.
"""

from __future__ import annotations

import math
import os
import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np

os.environ.setdefault("MAVLINK20", "1")
from pymavlink.dialects.v20 import ardupilotmega as mavlink2  # noqa: E402

from mavplan.geodesy import LocalFrame  # noqa: E402
from mavplan.metrics import photo_offsets  # noqa: E402
from mavplan.mission.flown import flight_pieces  # noqa: E402
from mavplan.mission.items import Mission  # noqa: E402

T0 = 1_766_390_400.0  # the log clock's start (UNIX s)


@dataclass(frozen=True)
class Flight:
    """Samples (t, lat, lon, alt above home, heading) and photos (t, lat, lon, alt, yaw)."""

    samples: np.ndarray
    photos: np.ndarray
    home: tuple[float, float, float]


def simulated_flight(mission: Mission, *, speed: float = 5.0, rate_hz: float = 4.0,
                     stop_at: float = 1.0) -> Flight:  # fmt: skip
    """Fly ``mission``'s path at ``speed``, sampled at ``rate_hz``, stopping after ``stop_at``
    of the path's length (then straight home at the altitude reached, and down)."""
    lat0, lon0, alt0 = mission.home
    frame = LocalFrame(lat0, lon0, 0.0)
    path, photo_at, photo_yaw = [], [], []
    travelled = 0.0
    for piece in flight_pieces(mission):
        pts = np.asarray(piece.points, float)
        e, n, _ = frame.to_enu(pts[:, 1], pts[:, 0], 0.0)
        enu = np.column_stack([e, n, pts[:, 2]])
        steps = np.linalg.norm(np.diff(enu, axis=0), axis=1)
        cum = np.concatenate([[0.0], np.cumsum(steps)])
        if piece.kind == "sweep":  # the vehicle faces along the sweep (yaw to next waypoint)
            along = photo_offsets(float(cum[-1]), piece.trigger_distance)
            photo_at += list(travelled + along)
            photo_yaw += [math.degrees(math.atan2(*(enu[-1, :2] - enu[0, :2]))) % 360] * len(along)
        path += [(travelled + c, *p) for c, p in zip(cum, enu)]
        travelled += float(cum[-1])
    path = np.array(path)
    stop = stop_at * travelled
    if stop_at < 1.0:
        here = np.array([np.interp(stop, path[:, 0], path[:, k]) for k in (1, 2, 3)])
        kept = path[path[:, 0] < stop]
        back = float(np.hypot(*here[:2]))
        path = np.vstack([kept, [stop, *here], [stop + back, 0.0, 0.0, here[2]],
                          [stop + back + here[2], 0.0, 0.0, 0.0]])  # fmt: skip
        photo_yaw = [y for d, y in zip(photo_at, photo_yaw) if d <= stop + 1e-9]
        photo_at = [d for d in photo_at if d <= stop + 1e-9]
    s = np.arange(0.0, path[-1, 0], speed / rate_hz)
    xyz = np.column_stack([np.interp(s, path[:, 0], path[:, k]) for k in (1, 2, 3)])
    heading = _headings(xyz)
    shots = np.array(photo_at, float)
    shot_xyz = np.column_stack([np.interp(shots, path[:, 0], path[:, k]) for k in (1, 2, 3)])
    samples = _geodetic(frame, T0 + s / speed, xyz, heading)
    photos = _geodetic(frame, T0 + shots / speed, shot_xyz, np.array(photo_yaw, float))
    return Flight(samples, photos, (lat0, lon0, alt0))


def straight_flight(frame: LocalFrame, start, end, *, alt: float, speed: float = 5.0,
                    rate_hz: float = 4.0) -> Flight:  # fmt: skip
    """A flight along one straight line (ENU metres in ``frame``) at ``alt``, no photos."""
    a, b = np.asarray(start, float), np.asarray(end, float)
    length = float(np.hypot(*(b - a)))
    s = np.arange(0.0, length + 1e-9, speed / rate_hz)
    xy = a + np.outer(s / length, b - a)
    xyz = np.column_stack([xy, np.full(len(s), alt)])
    heading = np.full(len(s), math.degrees(math.atan2(*(b - a))) % 360)
    samples = _geodetic(frame, T0 + s / speed, xyz, heading)
    return Flight(samples, np.zeros((0, 5)), (frame.lat0, frame.lon0, 0.0))


def _headings(xyz: np.ndarray) -> np.ndarray:
    d = np.diff(xyz[:, :2], axis=0, append=xyz[-1:, :2])
    d[-1] = d[-2] if len(d) > 1 else d[-1]
    return np.degrees(np.arctan2(d[:, 0], d[:, 1])) % 360


def _geodetic(frame: LocalFrame, t, xyz, heading) -> np.ndarray:
    lon, lat = frame.surface_to_geodetic(xyz[:, 0], xyz[:, 1])
    return np.column_stack([t, np.atleast_1d(lat), np.atleast_1d(lon), xyz[:, 2], heading])


# ---------------------------------------------------------------------------------------- .tlog


def write_tlog(path: Path, flight: Flight, *, autopilot: str = "ardupilot", system: int = 1,
               resend: bool = False, positions: bool = True,
               photo_positions: bool = True) -> None:  # fmt: skip
    """Write ``flight`` as a ground station records it: the vehicle's HEARTBEAT (1 Hz),
    GLOBAL_POSITION_INT per sample (unless not ``positions``), one photo message per photo
    (CAMERA_FEEDBACK for ArduPilot, CAMERA_IMAGE_CAPTURED from the camera component for PX4;
    each twice with ``resend``, as a camera answers a GCS that asks again), and the GCS's own
    heartbeats. Without ``photo_positions`` the photo messages say (0, 0), as a camera
    without a position does."""
    vehicle = mavlink2.MAVLink(None, srcSystem=system, srcComponent=1)
    camera = mavlink2.MAVLink(None, srcSystem=system, srcComponent=100)
    gcs = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)
    ap = (mavlink2.MAV_AUTOPILOT_ARDUPILOTMEGA if autopilot == "ardupilot"
          else mavlink2.MAV_AUTOPILOT_PX4)  # fmt: skip
    lat0, lon0, alt0 = flight.home
    t0 = flight.samples[0, 0]
    records: list[tuple[float, bytes]] = []
    for k in range(int(flight.samples[-1, 0] - t0) + 1):
        hb = mavlink2.MAVLink_heartbeat_message(mavlink2.MAV_TYPE_QUADROTOR, ap, 0, 0, 4, 3)
        records.append((t0 + k, hb.pack(vehicle)))
        g = mavlink2.MAVLink_heartbeat_message(mavlink2.MAV_TYPE_GCS,
                                               mavlink2.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3)
        records.append((t0 + k + 0.5, g.pack(gcs)))
    for t, lat, lon, alt, heading in flight.samples if positions else ():
        boot_ms = int((t - t0 + 30.0) * 1000)
        m = mavlink2.MAVLink_global_position_int_message(
            boot_ms, _e7(lat), _e7(lon), int((alt + alt0) * 1000), int(alt * 1000), 0, 0, 0,
            int(heading * 100) % 36000)
        records.append((t, m.pack(vehicle)))
    for k, (t, lat, lon, alt, yaw) in enumerate(flight.photos):
        if not photo_positions:
            lat = lon = 0.0
        if autopilot == "ardupilot":
            m = mavlink2.MAVLink_camera_feedback_message(
                int(t * 1e6), 0, 0, k + 1, _e7(lat), _e7(lon), alt + alt0, alt, 0.0, 0.0,
                float(yaw), 0.0, 0, k + 1)
            records += [(t + 0.01, m.pack(vehicle))] * (2 if resend else 1)
        else:
            half = math.radians(yaw) / 2
            q = [math.cos(half), 0.0, 0.0, math.sin(half)]
            m = mavlink2.MAVLink_camera_image_captured_message(
                int((t - t0 + 30.0) * 1000), int(t * 1e6), 0, _e7(lat), _e7(lon),
                int((alt + alt0) * 1000), int(alt * 1000), q, k, 1, b"")
            records += [(t + 0.01, m.pack(camera))] * (2 if resend else 1)
    records.sort(key=lambda r: r[0])
    with open(path, "wb") as f:
        for t, packet in records:
            f.write(struct.pack(">Q", int(round(t * 1e6))) + packet)


def _e7(deg: float) -> int:
    return int(round(deg * 1e7))


# ----------------------------------------------------------------------------------------- .bin

# (id, name, struct format, DF format letters, columns), as ArduPilot declares them.
_DF_TYPES = {
    "POS": (155, "QLLfff", "QLLfff", "TimeUS,Lat,Lng,Alt,RelHomeAlt,RelOriginAlt"),
    "ORGN": (156, "QBiii", "QBLLe", "TimeUS,Type,Lat,Lng,Alt"),
    "CAM": (157, "QBHIHiiiiihhH", "QBHIHLLeeeccC",
            "TimeUS,I,Img,GPSTime,GPSWeek,Lat,Lng,Alt,RelAlt,GPSAlt,R,P,Y"),
}


def write_bin(path: Path, flight: Flight, *, positions: bool = True) -> None:
    """Write ``flight`` as an ArduPilot dataflash log: FMT declarations, ORGN (home), POS per
    sample (unless not ``positions``), CAM per photo. Times are microseconds since boot."""
    lat0, lon0, alt0 = flight.home
    t0 = flight.samples[0, 0] - 30.0
    out = bytearray()
    out += _fmt(128, 89, "FMT", "BBnNZ", "Type,Length,Name,Format,Columns")
    for name, (mid, fmt, letters, cols) in _DF_TYPES.items():
        out += _fmt(mid, 3 + struct.calcsize("<" + fmt), name, letters, cols)
    out += _df("ORGN", 0, 1, _e7(lat0), _e7(lon0), int(alt0 * 100))
    for t, lat, lon, alt, _ in flight.samples if positions else ():
        out += _df("POS", int((t - t0) * 1e6), _e7(lat), _e7(lon), alt + alt0, alt, alt)
    for k, (t, lat, lon, alt, yaw) in enumerate(flight.photos):
        out += _df("CAM", int((t - t0) * 1e6), 0, k + 1, 0, 0, _e7(lat), _e7(lon),
                   int((alt + alt0) * 100), int(alt * 100), int((alt + alt0) * 100), 0, 0,
                   int(yaw * 100) % 36000)  # fmt: skip
    Path(path).write_bytes(bytes(out))


def _fmt(mid: int, length: int, name: str, letters: str, cols: str) -> bytes:
    return b"\xa3\x95\x80" + struct.pack("<BB4s16s64s", mid, length, name.encode(),
                                          letters.encode(), cols.encode())  # fmt: skip


def _df(name: str, *values) -> bytes:
    mid, fmt, _, _ = _DF_TYPES[name]
    return bytes([0xA3, 0x95, mid]) + struct.pack("<" + fmt, *values)
