"""Record a real SITL flight as a ground station does: every MAVLink message the vehicle sends
on its GCS link, written to a ``.tlog`` as it arrives (8-byte big-endian microsecond timestamp +
the raw packet, what pymavlink's ``setup_logfile`` writes), while the test flies the vehicle.

:func:`px4_sih` starts PX4 with its SIH simulator (instance ``-i N``: its own ports, see
``etc/init.d-posix/px4-rc.mavlink``: the GCS link listens on UDP 18570+N and answers whoever
talks to it; the API link sends to UDP 14540+N, where MAVSDK listens with ``udpin``).
"""

from __future__ import annotations

import contextlib
import os
import struct
import subprocess
import tarfile
import threading
import time
from collections.abc import Iterator
from pathlib import Path

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

# Streams PX4's GCS link sends at 50 Hz of simulated time that a survey check does not need:
# ATTITUDE, ATTITUDE_QUATERNION, ATTITUDE_TARGET, POSITION_TARGET_LOCAL_NED, LOCAL_POSITION_NED,
# SERVO_OUTPUT_RAW, RC_CHANNELS. Off, and GLOBAL_POSITION_INT at 5 Hz: less for Python to parse
# at 10x simulation speed on a busy machine.
_QUIET = {30: 0, 31: 0, 83: 0, 85: 0, 32: 0, 36: 0, 65: 0, 33: 5}


def px4_build(source: str, scratch: Path) -> Path:
    """The PX4 build directory from ``MAVPLAN_SITL_PX4``: the build's ``.tar.gz`` (unpacked into
    ``scratch``), the build directory, or its ``bin/px4``."""
    path = Path(source)
    if path.is_file() and path.name.endswith((".tar.gz", ".tgz")):
        target = scratch / "px4"
        target.mkdir(exist_ok=True)
        with tarfile.open(path) as tar:
            tar.extractall(target, filter="tar")
        return target
    return path.parent.parent if path.is_file() else path


@contextlib.contextmanager
def arducopter(binary: str, workdir: Path, instance: int, home: tuple[float, float, float],
               speed: float = 10.0) -> Iterator[subprocess.Popen]:  # fmt: skip
    """ArduCopter SITL (``+`` quad) in ``workdir`` (fresh: it keeps ``eeprom.bin`` and writes
    ``logs/*.BIN`` there), with the ``copter.parm`` and ``camera.parm`` beside the binary (or
    ``MAVPLAN_SITL_ARDUCOPTER_DEFAULTS``); MAVLink on TCP 5760 + 10·instance, where it waits
    for a client before it boots. Stopped by its PID afterwards."""
    given = os.environ.get("MAVPLAN_SITL_ARDUCOPTER_DEFAULTS")
    here = Path(binary).resolve().parent
    parms = (given.split(",") if given else
             [str(here / n) for n in ("copter.parm", "camera.parm") if (here / n).is_file()])
    workdir.mkdir(parents=True, exist_ok=True)
    args = [binary, "--model", "+", "--speedup", str(speed), "--home",
            ",".join(str(v) for v in home) + ",0", f"-I{instance}"]
    if parms:
        args += ["--defaults", ",".join(parms)]
    with open(workdir / "sitl.log", "wb") as out:
        proc = subprocess.Popen(args, cwd=workdir, stdout=out, stderr=subprocess.STDOUT)
        try:
            yield proc
        finally:
            _stop(proc)


@contextlib.contextmanager
def px4_sih(build: Path, workdir: Path, instance: int, home: tuple[float, float, float],
            speed: float = 10.0) -> Iterator[subprocess.Popen]:  # fmt: skip
    """PX4 SIH running in ``workdir`` (fresh: it keeps parameters and missions there); stopped
    by its PID afterwards."""
    env = dict(os.environ, PX4_SIM_MODEL="sihsim_quadx", PX4_HOME_LAT=str(home[0]),
               PX4_HOME_LON=str(home[1]), PX4_HOME_ALT=str(home[2]),
               PX4_SIM_SPEED_FACTOR=str(speed), PX4_PARAM_TRIG_MODE="4")  # fmt: skip
    workdir.mkdir(parents=True, exist_ok=True)
    with open(workdir / "px4.log", "wb") as out:
        proc = subprocess.Popen([str(build / "bin/px4"), "-d", "-i", str(instance), "-w",
                                 str(workdir), str(build / "etc")], cwd=workdir, env=env,
                                stdout=out, stderr=subprocess.STDOUT)  # fmt: skip
        try:
            yield proc
        finally:
            _stop(proc)


class Recorder:
    """A GCS link to one vehicle, recording what it receives to ``tlog`` from a thread.

    ``photos`` (image indices of CAMERA_IMAGE_CAPTURED, or the count of CAMERA_FEEDBACK),
    ``reached`` (highest MISSION_ITEM_REACHED), ``armed``, ``home`` and ``texts`` (STATUSTEXT)
    are what the vehicle said so far.
    """

    def __init__(self, url: str, tlog: Path, system: int) -> None:
        self.link = mavutil.mavlink_connection(url, source_system=245, source_component=190)
        self.system = system
        self.file = open(tlog, "wb")
        self.photos: set[int] = set()
        self.feedback = 0
        self.reached = -1
        self.armed = False
        self.home = False  # HOME_POSITION heard: the estimator has a position
        self.texts: list[str] = []
        self._upload: list = []
        self.upload_result: int | None = None
        self._stop = threading.Event()
        self._send = threading.Lock()  # one writer at a time on the link
        self._files = threading.Lock()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def start(self, timeout: float = 60.0) -> Recorder:
        """Say hello until the vehicle's heartbeat comes, then record in the background."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            self.link.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS,
                                         mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            msg = self.link.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
            if msg is not None and msg.get_srcSystem() == self.system:
                break
        else:
            raise TimeoutError(f"no heartbeat from system {self.system} within {timeout} s")
        self.link.target_system, self.link.target_component = self.system, 1
        self._thread.start()
        return self

    def quiet(self) -> None:
        """Turn PX4's high-rate streams down (MAV_CMD_SET_MESSAGE_INTERVAL)."""
        for msg_id, hz in _QUIET.items():
            self.command(511, msg_id, 1e6 / hz if hz else -1)

    def stream(self, msg_id: int, hz: float) -> None:
        """Ask for message ``msg_id`` at ``hz`` (ArduPilot sends GLOBAL_POSITION_INT only to a
        GCS that asks for it)."""
        self.command(511, msg_id, 1e6 / hz)

    def command(self, command: int, *params: float) -> None:
        p = list(params) + [0.0] * (7 - len(params))
        with self._send:
            self.link.mav.command_long_send(self.system, 1, command, 0, *p)

    def _run(self) -> None:
        last_beat = 0.0
        while not self._stop.is_set():
            if time.monotonic() - last_beat > 1.0:  # a GCS heartbeat keeps the link alive
                with self._send:
                    self.link.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS,
                                                 mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
                last_beat = time.monotonic()
            msg = self.link.recv_msg()
            if msg is None:
                time.sleep(0.002)
                continue
            if msg.get_type() == "BAD_DATA":
                continue
            with self._files:
                self.file.write(struct.pack(">Q", int(time.time() * 1e6)) + msg.get_msgbuf())
            if msg.get_srcSystem() != self.system:
                continue
            kind = msg.get_type()
            if kind in ("MISSION_REQUEST", "MISSION_REQUEST_INT") and self._upload:
                self._send_item(msg.seq)
            elif kind == "MISSION_ACK" and self._upload:
                self.upload_result = msg.type
            elif kind == "CAMERA_IMAGE_CAPTURED":
                self.photos.add(msg.image_index)
            elif kind == "CAMERA_FEEDBACK":
                self.feedback += 1
            elif kind == "MISSION_ITEM_REACHED":
                self.reached = max(self.reached, msg.seq)
            elif kind == "HEARTBEAT" and msg.get_srcComponent() == 1:
                self.armed = bool(msg.base_mode & mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
            elif kind == "HOME_POSITION":
                self.home = True
            elif kind == "STATUSTEXT":
                self.texts.append(msg.text)

    def upload(self, items: list, timeout: float = 30.0) -> None:
        """Upload mission ``items`` (:class:`mavplan.mission.items.MissionItem`, in the
        vehicle's own dialect) with the MAVLink mission protocol: MISSION_COUNT, an item for
        each request, until the MISSION_ACK; raise unless it is MAV_MISSION_ACCEPTED."""
        self._upload, self.upload_result = list(items), None
        with self._send:
            self.link.mav.mission_count_send(self.system, 1, len(items), 0)
        self.wait(lambda: self.upload_result is not None, timeout, "the mission ACK")
        self._upload = []
        if self.upload_result != 0:
            raise RuntimeError(f"mission upload refused: MAV_MISSION_RESULT {self.upload_result}")

    def _send_item(self, seq: int) -> None:
        it = self._upload[seq]

        def p(x: float) -> float:
            return 0.0 if x != x else x  # NaN ("unset") as ArduPilot keeps it

        with self._send:
            self.link.mav.mission_item_int_send(
                self.system, 1, seq, it.frame, it.command, 0, int(it.autocontinue),
                *(p(v) for v in it.params), int(round(p(it.lat) * 1e7)),
                int(round(p(it.lon) * 1e7)), p(it.alt), 0)

    def wait(self, condition, timeout: float, what: str) -> None:
        deadline = time.monotonic() + timeout
        while not condition():
            if time.monotonic() > deadline:
                raise TimeoutError(f"{what} within {timeout} s; vehicle said: {self.texts[-8:]}")
            time.sleep(0.05)

    def record_to(self, tlog: Path) -> None:
        """Go on recording into a new file (a second flight, same link: PX4's GCS link answers
        the first address that talked to it)."""
        with self._files:
            self.file.close()
            self.file = open(tlog, "wb")

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=5)
        self.file.close()
        self.link.close()


def _stop(proc: subprocess.Popen) -> None:
    """Terminate ``proc``; kill it if it has not exited 15 s later."""
    proc.terminate()
    try:
        proc.wait(timeout=15)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
