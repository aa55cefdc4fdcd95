"""Real autopilots for tests and benchmarks: ArduCopter, ArduPlane and PX4 SIH in SITL.

Where the builds are (set by ``.ci/run`` when ``../shared/sitl`` is beside the repository):

* ``MAVPLAN_SITL_ARDUCOPTER`` / ``MAVPLAN_SITL_ARDUPLANE``: the SITL binaries. Their defaults
  files are ``MAVPLAN_SITL_ARDUCOPTER_DEFAULTS`` / ``MAVPLAN_SITL_ARDUPLANE_DEFAULTS`` (comma
  separated ``.parm`` paths); unset, the ``copter.parm`` / ``plane.parm`` and ``camera.parm``
  beside the binary, those of them that exist.
* ``MAVPLAN_SITL_PX4``: ``px4-sih.tar.gz`` or an unpacked build directory (``bin/px4``,
  ``etc/``). A tarball is unpacked once into ``MAVPLAN_SITL_CACHE`` (default
  ``~/.cache/mavplan/sitl``), keyed by its size and modification time.

A test asks for a vehicle with a fixture made by :func:`sitl_fixture`; without the variable the
test is skipped with the reason (``pytest -ra`` shows it). Each vehicle runs in a fresh scratch
directory on a free instance number: the ports of every candidate instance are probed and the
number is held with a lock file, so concurrent test runs on one machine never share a vehicle.
The process started is stopped by its PID when the fixture ends (or the test process dies:
``PR_SET_PDEATHSIG``), never by name.

Links, per vehicle (``SitlVehicle``):

* ``url``: the MAVSDK URL for ``mavplan upload`` / ``download`` (ArduPilot: ``tcpout`` to
  SERIAL1, 5762 + 10·N; PX4: ``udpin`` on its onboard/API link, 14540 + N — all PX4 instances
  send their GCS link to UDP 14550, so that port is never used here).
* ``monitor``: a :class:`Monitor`, a pymavlink link held open for the vehicle's life (ArduPilot:
  SERIAL0, 5760 + 10·N, which also lets SITL boot; PX4: its GCS link, UDP 18570 + N, which
  answers whoever sent to it last), read on a thread; ``start_recording`` / ``stop_recording``
  write what it receives as a ``.tlog`` (a flight's own log, from its start to its end).
* ``start_mission()``: what each firmware needs to fly its mission (copter: GUIDED, arm,
  MISSION_START; plane: AUTO, arm; PX4: DO_SET_MODE 1, 4, 4 — AUTO.MISSION — and arm).
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import shutil
import socket
import struct
import subprocess
import sys
import tarfile
import tempfile
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import pytest

os.environ.setdefault("MAVLINK20", "1")

KINDS = ("arducopter", "arduplane", "px4")
ENV = {"arducopter": "MAVPLAN_SITL_ARDUCOPTER", "arduplane": "MAVPLAN_SITL_ARDUPLANE",
       "px4": "MAVPLAN_SITL_PX4"}  # fmt: skip
DEFAULT_PARMS = {"arducopter": ("copter.parm", "camera.parm"),
                 "arduplane": ("plane.parm", "camera.parm")}  # fmt: skip
MODELS = {"arducopter": "+", "arduplane": "plane"}
# Simulation speed: ArduPilot 10. PX4's mission protocol times out on simulated time (5 s
# without an answer, a re-request every 0.25 s: MavlinkMissionManager), so at speed factor N
# a ground station has 1/N of that in wall time; on a loaded 2-core machine uploads then time
# out already at 4, hence 1 for PX4 unless a test needs it faster (a flight: upload first,
# on an idle machine, or keep the mission short).
SPEEDUP = {"arducopter": 10.0, "arduplane": 10.0, "px4": 1.0}
# Candidate instance numbers: away from the 0..9 people pick by hand for ArduPilot; PX4 has
# per-instance onboard ports only for 0..9 (14540 + N; above 9 they share 14549).
ARDUPILOT_INSTANCES = range(20, 60)
PX4_INSTANCES = (9, 8, 7, 6, 5, 4, 3, 2, 1)
LOCK_DIR = Path(tempfile.gettempdir()) / "mavplan-sitl-locks"
BOOT_TIMEOUT_S = 120.0
PX4_ONBOARD_PORT, PX4_GCS_LOCAL_PORT = 14540, 18570
ARDUPILOT_SERIAL0 = 5760


def sitl_binary(kind: str) -> str | None:
    """The build for ``kind`` from its environment variable, or None (then tests skip)."""
    value = os.environ.get(ENV[kind], "").strip()
    return value or None


def skip_reason(kind: str) -> str:
    return (f"set {ENV[kind]}=/path/to/{'px4-sih.tar.gz' if kind == 'px4' else kind} to run "
            f"the {kind} SITL tests (.ci/run does when ../shared/sitl exists)")  # fmt: skip


def defaults_files(kind: str, binary: str) -> list[str]:
    """The ``.parm`` files ArduPilot SITL boots with (see the module docstring)."""
    given = os.environ.get(f"{ENV[kind]}_DEFAULTS")
    if given is not None:
        return [p for p in given.split(",") if p.strip()]
    here = Path(binary).resolve().parent
    return [str(here / name) for name in DEFAULT_PARMS[kind] if (here / name).is_file()]


# ---- instance numbers: probed ports + a lock file held while the vehicle runs ----


def ports_of(kind: str, n: int) -> list[tuple[int, int]]:
    """(socket type, port) the vehicle of instance ``n`` binds (PX4: ``etc/init.d-posix``
    ``px4-rc.mavlink``; ArduPilot: SERIAL0..2 TCP ports and its RC input UDP port)."""
    tcp, udp = socket.SOCK_STREAM, socket.SOCK_DGRAM
    if kind == "px4":
        return [(udp, 14540 + n), (udp, 14580 + n), (udp, 18570 + n), (udp, 14280 + n),
                (udp, 14030 + n), (udp, 13030 + n), (udp, 13280 + n), (udp, 19450 + n),
                (udp, 19410 + n)]  # fmt: skip
    base = ARDUPILOT_SERIAL0 + 10 * n
    return [(tcp, base), (tcp, base + 2), (tcp, base + 3), (udp, 5501 + 10 * n)]


def _port_free(sock_type: int, port: int) -> bool:
    with socket.socket(socket.AF_INET, sock_type) as s:
        try:
            s.bind(("0.0.0.0", port))
        except OSError:
            return False
    return True


@contextlib.contextmanager
def free_instance(kind: str) -> Iterator[int]:
    """An instance number whose ports are free, locked for this process until exit."""
    LOCK_DIR.mkdir(exist_ok=True)
    family = "px4" if kind == "px4" else "ardupilot"
    for n in PX4_INSTANCES if kind == "px4" else ARDUPILOT_INSTANCES:
        lock = open(LOCK_DIR / f"{family}-{n}.lock", "w")  # noqa: SIM115 - held until exit
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            lock.close()
            continue
        if not all(_port_free(t, p) for t, p in ports_of(kind, n)):
            lock.close()
            continue
        try:
            yield n
        finally:
            lock.close()
        return
    pytest.fail(f"no free {family} SITL instance: every candidate's ports are taken")


# ---- PX4 build directory ----


def px4_build_dir(source: str) -> Path:
    """The unpacked PX4 build directory for ``source`` (a directory, or a tarball unpacked
    once into the cache: concurrent runs wait for each other's unpacking)."""
    src = Path(source)
    if src.is_dir():
        return src
    st = src.stat()
    cache = Path(os.environ.get("MAVPLAN_SITL_CACHE", Path.home() / ".cache/mavplan/sitl"))
    target = cache / f"px4-{st.st_size}-{int(st.st_mtime)}"
    cache.mkdir(parents=True, exist_ok=True)
    with open(cache / "unpack.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not (target / "bin" / "px4").is_file():
            scratch = Path(tempfile.mkdtemp(dir=cache, prefix="unpacking-"))
            with tarfile.open(src) as tar:
                tar.extractall(scratch, filter="tar")
            shutil.rmtree(target, ignore_errors=True)
            scratch.rename(target)
    return target


# ---- the monitoring link ----


@dataclass
class Monitor:
    """A pymavlink link to the vehicle read on a background thread.

    Every message received is kept (``messages``) in arrival order; ``wait`` waits for one
    that matches. The thread sends a GCS heartbeat every second. Between
    :meth:`start_recording` and :meth:`stop_recording` it also records what it receives as a
    telemetry log (pymavlink's ``.tlog`` format: big-endian µs timestamp + MAVLink frame).
    """

    device: str
    messages: list = field(default_factory=list)

    def __post_init__(self) -> None:
        from pymavlink import mavutil

        self.mavutil = mavutil
        self.link = mavutil.mavlink_connection(self.device, source_system=255,
                                               source_component=190)  # fmt: skip
        # Written here, not by pymavlink's own logfile, which its UDP links never write.
        self.tlog: Path | None = None
        self._log = None
        self._log_lock = threading.Lock()
        self.target: tuple[int, int] | None = None
        self._cond = threading.Condition()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True, name="sitl-monitor")
        self._thread.start()

    def _run(self) -> None:
        last_beat = 0.0
        while not self._stop.is_set():
            now = time.monotonic()
            if now - last_beat >= 1.0:
                last_beat = now
                with contextlib.suppress(OSError):
                    self.link.mav.heartbeat_send(6, 8, 0, 0, 4)  # GCS, INVALID autopilot, ACTIVE
            try:
                msg = self.link.recv_match(blocking=True, timeout=0.2)
            except (OSError, ConnectionError):
                time.sleep(0.2)
                continue
            if msg is None or msg.get_type() == "BAD_DATA":
                continue
            with self._log_lock:
                if self._log is not None:
                    self._log.write(struct.pack(">Q", int(time.time() * 1e6)) + msg.get_msgbuf())
            with self._cond:
                if (self.target is None and msg.get_type() == "HEARTBEAT"
                        and msg.autopilot != 8 and msg.type != 6):  # fmt: skip
                    self.target = (msg.get_srcSystem(), msg.get_srcComponent())
                self.messages.append(msg)
                self._cond.notify_all()

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5)
        with contextlib.suppress(OSError):
            self.link.close()
        self.stop_recording()

    def start_recording(self, path: Path) -> None:
        """Record what the link receives from now on as the ``.tlog`` ``path`` (a new file)."""
        self.stop_recording()
        with self._log_lock:
            self._log = open(path, "wb")  # noqa: SIM115 - closed by stop_recording
            self.tlog = path

    def stop_recording(self) -> None:
        """End the ``.tlog`` (a flight's log ends where the flight ended); messages are still
        kept in ``messages``."""
        with self._log_lock:
            log, self._log = self._log, None
        if log is not None:
            log.close()

    def wait(self, types: str | tuple[str, ...], where: Callable = lambda _m: True,
             timeout_s: float = 10.0, since: int | None = None):  # fmt: skip
        """The first message of ``types`` matching ``where`` received at index ``since`` or
        later (default: from now on); None after ``timeout_s``."""
        types = (types,) if isinstance(types, str) else types
        deadline = time.monotonic() + timeout_s
        with self._cond:
            k = len(self.messages) if since is None else since
            while True:
                while k < len(self.messages):
                    m = self.messages[k]
                    k += 1
                    if m.get_type() in types and where(m):
                        return m
                left = deadline - time.monotonic()
                if left <= 0:
                    return None
                self._cond.wait(left)

    def mark(self) -> int:
        """Index of the next message to arrive (for ``wait(since=…)`` / ``since``)."""
        with self._cond:
            return len(self.messages)

    def since(self, mark: int, types: str | tuple[str, ...]) -> list:
        types = (types,) if isinstance(types, str) else types
        with self._cond:
            return [m for m in self.messages[mark:] if m.get_type() in types]

    def texts(self, mark: int = 0) -> list[str]:
        return [m.text for m in self.since(mark, "STATUSTEXT")]

    def command(self, command: int, *params: float, timeout_s: float = 3.0):
        """Send COMMAND_LONG to the autopilot and return its COMMAND_ACK (None if none came)."""
        sysid, compid = self.target or (1, 1)
        p = [*params, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0][:7]
        mark = self.mark()
        self.link.mav.command_long_send(sysid, compid, command, 0, *p)
        return self.wait("COMMAND_ACK", lambda m: m.command == command, timeout_s, since=mark)

    def stream(self, message: str, rate_hz: float) -> bool:
        """Ask for ``message`` (e.g. "GLOBAL_POSITION_INT") at ``rate_hz`` on this link
        (MAV_CMD_SET_MESSAGE_INTERVAL); whether the autopilot accepted."""
        mavlink = self.mavutil.mavlink
        msg_id = getattr(mavlink, f"MAVLINK_MSG_ID_{message}")
        ack = self.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 1e6 / rate_hz)
        return ack is not None and ack.result == 0

    def armed(self, timeout_s: float = 2.0) -> bool:
        beat = self.wait("HEARTBEAT", lambda m: (m.get_srcSystem(), m.get_srcComponent())
                         == self.target, timeout_s)  # fmt: skip
        return bool(beat and beat.base_mode & 128)  # MAV_MODE_FLAG_SAFETY_ARMED


# ---- the vehicle ----


@dataclass
class SitlVehicle:
    kind: str
    instance: int
    home: tuple[float, float, float, float]  # lat, lon, alt AMSL, heading
    workdir: Path
    process: subprocess.Popen
    url: str
    monitor: Monitor

    @property
    def firmware(self) -> str:
        return "px4" if self.kind == "px4" else "ardupilot"

    def wait_ready(self, timeout_s: float = BOOT_TIMEOUT_S) -> None:
        """Wait for a position fix and a home (ArduPilot: mission item 0 then exists)."""
        deadline = time.monotonic() + timeout_s
        mavlink = self.monitor.mavutil.mavlink
        while time.monotonic() < deadline:
            self._check_alive()
            if self.monitor.target is not None:
                self.monitor.command(mavlink.MAV_CMD_REQUEST_MESSAGE,
                                     mavlink.MAVLINK_MSG_ID_HOME_POSITION, timeout_s=1.0)
                if self.monitor.wait("HOME_POSITION", timeout_s=1.0, since=0) is not None:
                    return
            else:
                time.sleep(0.5)
        raise TimeoutError(f"{self.kind} SITL (instance {self.instance}) had no home after "
                           f"{timeout_s:g} s; its output: {self.workdir / 'sitl.log'}")

    def _check_alive(self) -> None:
        if self.process.poll() is not None:
            raise RuntimeError(f"{self.kind} SITL exited with {self.process.returncode}; its "
                               f"output: {self.workdir / 'sitl.log'}")

    def arm(self, timeout_s: float = 90.0) -> None:
        """Arm, retrying while the autopilot's pre-arm checks fail (EKF settling)."""
        mavlink = self.monitor.mavutil.mavlink
        mark = self.monitor.mark()
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            self._check_alive()
            ack = self.monitor.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
            if ack is not None and ack.result == 0 and self.monitor.armed(3.0):
                return
            time.sleep(1.0)
        texts = "; ".join(self.monitor.texts(mark)[-5:])
        raise TimeoutError(f"{self.kind} did not arm within {timeout_s:g} s ({texts})")

    def set_mode(self, *params: float) -> None:
        ack = self.monitor.command(self.monitor.mavutil.mavlink.MAV_CMD_DO_SET_MODE, *params)
        if ack is None or ack.result != 0:
            raise RuntimeError(f"{self.kind} refused mode {params}: {ack}")

    def start_mission(self, timeout_s: float = 90.0) -> None:
        """Fly the uploaded mission: copter GUIDED + arm + MISSION_START, plane AUTO + arm,
        PX4 AUTO.MISSION (DO_SET_MODE 1, 4, 4) + arm."""
        mavlink = self.monitor.mavutil.mavlink
        if self.kind == "arducopter":
            self.set_mode(1, 4)  # GUIDED
            self.arm(timeout_s)
            ack = self.monitor.command(mavlink.MAV_CMD_MISSION_START, 0, 0)
            if ack is None or ack.result != 0:
                raise RuntimeError(f"MISSION_START refused: {ack}")
        elif self.kind == "arduplane":
            self.set_mode(1, 10)  # AUTO
            self.arm(timeout_s)
        else:
            self.set_mode(1, 4, 4)  # AUTO.MISSION
            self.arm(timeout_s)

    def stop(self) -> None:
        self.monitor.close()
        stop_process(self.process)


def stop_process(process: subprocess.Popen) -> None:
    """Stop the process started here, by its PID: SIGTERM, then SIGKILL after 10 s."""
    if process.poll() is None:
        process.terminate()
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait(timeout=10)


# Runs the SITL with PR_SET_PDEATHSIG set, so it gets SIGTERM if the test process dies: a fresh
# single-threaded interpreter sets it and execs the SITL (it survives exec). Not preexec_fn:
# this process has MAVSDK's threads, and code between fork and exec could deadlock on a lock
# one of them held.
_LAUNCHER = ("import ctypes, os, signal, sys; "
             "ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM); "
             "os.execv(sys.argv[1], sys.argv[1:])")  # fmt: skip


def _command(kind: str, source: str, n: int, home: tuple, workdir: Path,
             speedup: float) -> tuple[list, dict]:  # fmt: skip
    env = dict(os.environ)
    if kind == "px4":
        build = px4_build_dir(source)
        env.update(PX4_SIM_MODEL="sihsim_quadx", PX4_HOME_LAT=str(home[0]),
                   PX4_HOME_LON=str(home[1]), PX4_HOME_ALT=str(home[2]),
                   PX4_SIM_SPEED_FACTOR=f"{speedup:g}", PX4_PARAM_TRIG_MODE="4")  # fmt: skip
        return [str(build / "bin/px4"), "-i", str(n), "-d", "-w", str(workdir),
                str(build / "etc")], env  # fmt: skip
    defaults = ",".join(defaults_files(kind, source))
    cmd = [source, "--model", MODELS[kind], "--speedup", f"{speedup:g}",
           "--home", ",".join(f"{v:g}" for v in home), "-I", str(n)]  # fmt: skip
    if defaults:
        cmd += ["--defaults", defaults]
    return cmd, env


@contextlib.contextmanager
def sitl_vehicle(kind: str, home: tuple[float, float, float, float], workdir: Path,
                 speedup: float | None = None) -> Iterator[SitlVehicle]:  # fmt: skip
    """Start the ``kind`` SITL at ``home`` (lat, lon, alt AMSL, heading) in ``workdir`` (fresh,
    empty) at ``speedup`` (default :data:`SPEEDUP`), wait until it has a home, and stop it on
    exit whatever happened."""
    source = sitl_binary(kind)
    if source is None:
        pytest.skip(skip_reason(kind))
    with free_instance(kind) as n:
        cmd, env = _command(kind, source, n, home, workdir, speedup or SPEEDUP[kind])
        log = open(workdir / "sitl.log", "wb")  # noqa: SIM115 - closed below
        process = subprocess.Popen([sys.executable, "-c", _LAUNCHER, *cmd], cwd=workdir, env=env,
                                   stdout=log, stderr=subprocess.STDOUT,
                                   stdin=subprocess.DEVNULL)  # fmt: skip
        monitor = None
        try:
            if kind == "px4":
                url = f"udpin://127.0.0.1:{PX4_ONBOARD_PORT + n}"
                monitor = Monitor(f"udpout:127.0.0.1:{PX4_GCS_LOCAL_PORT + n}")
            else:
                url = f"tcpout://127.0.0.1:{ARDUPILOT_SERIAL0 + 10 * n + 2}"
                monitor = _tcp_monitor(ARDUPILOT_SERIAL0 + 10 * n, process)
            vehicle = SitlVehicle(kind, n, home, workdir, process, url, monitor)
            vehicle.wait_ready()
            yield vehicle
        finally:
            if monitor is not None:
                monitor.close()
            stop_process(process)
            log.close()


def _tcp_monitor(port: int, process: subprocess.Popen) -> Monitor:
    """ArduPilot SITL listens on SERIAL0 a moment after it starts: connect when it does."""
    deadline = time.monotonic() + 30
    while True:
        if process.poll() is not None:
            raise RuntimeError(f"SITL exited with {process.returncode} before listening")
        with socket.socket() as probe:
            if probe.connect_ex(("127.0.0.1", port)) == 0:
                break
        if time.monotonic() > deadline:
            raise TimeoutError(f"SITL did not listen on tcp {port} within 30 s")
        time.sleep(0.2)
    return Monitor(f"tcp:127.0.0.1:{port}")


def sitl_fixture(kinds: str | Sequence[str], home,
                 scope: str = "module",
                 speedup: float | dict[str, float] | None = None):  # fmt: skip
    """A pytest fixture giving a booted :class:`SitlVehicle` at ``home``, started once per
    ``scope``: of one kind, or parametrized over several (tests then run grouped by vehicle,
    one SITL at a time). A kind whose build is not configured is skipped with the reason.
    ``speedup``: one for all kinds, or per kind (a kind not named: :data:`SPEEDUP`).
    ``home``: (lat, lon, alt AMSL, heading), or a function of (kind, tmp_path_factory) giving
    it (e.g. the heading a plane is to launch along, from its plan)."""
    kinds = (kinds,) if isinstance(kinds, str) else tuple(kinds)

    @pytest.fixture(scope=scope, params=kinds, ids=kinds)
    def vehicle(request, tmp_path_factory) -> Iterator[SitlVehicle]:
        kind = request.param
        if sitl_binary(kind) is None:
            pytest.skip(skip_reason(kind))
        workdir = tmp_path_factory.mktemp(f"sitl-{kind}")
        speed = speedup.get(kind) if isinstance(speedup, dict) else speedup
        where = home(kind, tmp_path_factory) if callable(home) else home
        with sitl_vehicle(kind, where, workdir, speed) as v:
            yield v

    return vehicle
