"""The real autopilots in ``../shared`` as test vehicles: start, fly, stop (tests only).

Each vehicle runs in its own temporary directory with its own instance number and is
stopped by its own PID. ArduPilot Copter SITL speaks MAVLink on TCP 5760 + 10 N; PX4
SITL (SIH quadrotor) is reached on its API link, UDP 14540 + N, where it sends.
Nothing here is part of the package.
"""

from __future__ import annotations

import itertools
import math
import os
import shutil
import signal
import socket
import struct
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil  # noqa: E402

SHARED = Path(__file__).resolve().parents[1].parent / "shared"
ARDUPILOT = SHARED / "ardupilot"
PX4 = SHARED / "px4"
HOME = (47.397742, 8.545594, 488.0)  # Irchel Park, PX4 SITL's default home
_INSTANCES = itertools.count(20 + os.getpid() % 40)  # fresh ports across runs (TIME_WAIT)


def available() -> bool:
    """Whether both SITL builds are present (they are in ``../shared``)."""
    return (ARDUPILOT / "arducopter").exists() and (PX4 / "bin" / "px4").exists()


def _free_tcp(port: int) -> bool:
    with socket.socket() as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 0)
        try:
            probe.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def _free_udp(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        try:
            probe.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


@dataclass
class Sitl:
    """One running simulator: its URL for uavplan, PID and working directory."""

    autopilot: str
    url: str
    workdir: Path
    process: subprocess.Popen = field(repr=False)

    def stop(self) -> None:
        """SIGTERM to this simulator's own process group, SIGKILL after 5 s."""
        if self.process.poll() is None:
            os.killpg(self.process.pid, signal.SIGTERM)
            try:
                self.process.wait(5)
            except subprocess.TimeoutExpired:
                os.killpg(self.process.pid, signal.SIGKILL)
                self.process.wait(5)

    def log_files(self, pattern: str) -> list[Path]:
        return sorted(self.workdir.rglob(pattern))

    def __enter__(self) -> Sitl:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


def start_ardupilot(tmp: Path, home: tuple[float, float, float] = HOME,
                    speedup: int = 10, terrain: tuple[Path, ...] = ()) -> Sitl:
    """ArduPilot Copter SITL, fresh eeprom (``-w``), on a TCP port nobody holds.
    ``terrain`` (.DAT files) are copied into its ``terrain/`` folder first, where
    AP_Terrain reads its database and the simulator its ground."""
    instance = next(i for i in _INSTANCES if _free_tcp(5760 + 10 * i))
    workdir = Path(tempfile.mkdtemp(prefix=f"ardupilot-{instance}-", dir=tmp))
    if terrain:
        (workdir / "terrain").mkdir()
        for dat in terrain:  # a writable copy: AP_Terrain opens its database read-write
            copy = workdir / "terrain" / Path(dat).name
            shutil.copyfile(dat, copy)
            copy.chmod(0o644)
    lat, lon, alt = home
    with open(workdir / "sitl.out", "wb") as out:
        process = subprocess.Popen(
            [str(ARDUPILOT / "arducopter"), "--model", "+", "--speedup", str(speedup),
             "--defaults", str(ARDUPILOT / "copter.parm"), "--home", f"{lat},{lon},{alt},0",
             "-I", str(instance), "-w"],
            cwd=workdir, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
            start_new_session=True,
        )
    sitl = Sitl("ardupilot", f"tcp:127.0.0.1:{5760 + 10 * instance}", workdir, process)
    _wait_for(lambda: not _free_tcp(5760 + 10 * instance), 10, sitl, "its TCP port")
    return sitl


def _px4_tree(workdir: Path) -> Path:
    """PX4's bin/ and etc/ as its startup expects them: ``px4-*`` command links to ``px4``.

    The read-only copy of ``../shared/px4`` may hold those links as plain files naming
    their target, so a private tree of real links is made in the test's own directory.
    """
    tree = workdir / "px4"
    (tree / "bin").mkdir(parents=True)
    for entry in (PX4 / "bin").iterdir():
        link = tree / "bin" / entry.name
        if entry.name == "px4":
            link.symlink_to(entry)
        elif entry.stat().st_size < 64 and entry.read_text().strip() == "px4":
            link.symlink_to("px4")
        else:
            shutil.copy(entry, link)
    (tree / "etc").symlink_to(PX4 / "etc")
    return tree


def start_px4(tmp: Path, home: tuple[float, float, float] = HOME, speed: float = 1.0) -> Sitl:
    """PX4 SITL (SIH quadrotor, airframe 10040) as ``../shared/px4/start.sh`` starts it."""
    # PX4 sends its API link to 14540 + i only for i <= 9 (14549 beyond); it listens on
    # 18570 + i and 14580 + i.
    instance = next((i for i in range(1, 10)
                     if all(_free_udp(port + i) for port in (14540, 14580, 18570))), None)
    if instance is None:
        raise RuntimeError("no free PX4 instance (1-9)")
    workdir = Path(tempfile.mkdtemp(prefix=f"px4-{instance}-", dir=tmp))
    tree = _px4_tree(workdir)
    lat, lon, alt = home
    env = dict(os.environ, PX4_SYS_AUTOSTART="10040", PX4_SIMULATOR="sihsim",
               PX4_SIM_MODEL="sihsim_quadx", HEADLESS="1", PX4_HOME_LAT=str(lat),
               PX4_HOME_LON=str(lon), PX4_HOME_ALT=str(alt), PX4_SIM_SPEED_FACTOR=str(speed),
               PATH=f"{tree / 'bin'}:{os.environ.get('PATH', '')}")
    with open(workdir / "px4.out", "wb") as out:
        process = subprocess.Popen(
            [str(tree / "bin" / "px4"), "-d", "-i", str(instance), "-w", str(workdir),
             "-s", "etc/init.d-posix/rcS", str(tree / "etc")],
            cwd=workdir, env=env, stdout=out, stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL, start_new_session=True,
        )
    sitl = Sitl("px4", f"udpin:127.0.0.1:{14540 + instance}", workdir, process)
    ready = workdir / "px4.out"
    _wait_for(lambda: b"Ready for takeoff" in ready.read_bytes(), 30, sitl, "'Ready for takeoff'")
    return sitl


def _wait_for(condition, seconds: float, sitl: Sitl, what: str) -> None:
    end = time.monotonic() + seconds
    while not condition():
        if sitl.process.poll() is not None or time.monotonic() > end:
            sitl.stop()
            raise RuntimeError(f"{sitl.autopilot} SITL did not come up ({what}) in {sitl.workdir}")
        time.sleep(0.1)


@dataclass
class Flight:
    """What a flown mission showed: items reached, landed and disarmed, wall seconds."""

    reached: set[int]
    landed: bool
    seconds: float
    tlog: Path


def fly_mission(sitl: Sitl, tlog: Path, timeout: float = 120.0) -> Flight:
    """Arm and fly the uploaded mission in AUTO, recording a telemetry log, until the
    vehicle disarms after landing (what a ground station's operator does).

    ``reached`` holds the file's item numbers the vehicle reported reaching
    (ArduPilot's seqs are one higher: its seq 0 is home).
    """
    conn = mavutil.mavlink_connection(sitl.url, source_system=254, source_component=190)
    with open(tlog, "wb") as log:
        _record_tlog(conn, log)
        try:
            return _fly(conn, sitl.autopilot, tlog, timeout)
        finally:
            conn.close()


def _fly(conn, autopilot: str, tlog: Path, timeout: float) -> Flight:
    start = time.monotonic()
    if conn.wait_heartbeat(timeout=15) is None:
        raise RuntimeError("no heartbeat from the SITL")
    target = (conn.target_system, conn.target_component)
    first = 1 if autopilot == "ardupilot" else 0
    _stream_position(conn, target)
    _arm_and_start(conn, target, autopilot, start + 60)
    reached: set[int] = set()
    was_armed = True
    while time.monotonic() - start < timeout:
        msg = conn.recv_match(type=["MISSION_ITEM_REACHED", "HEARTBEAT"], blocking=True,
                              timeout=0.5)
        if msg is None:
            continue
        if msg.get_type() == "MISSION_ITEM_REACHED":
            reached.add(msg.seq - first)
        elif msg.get_srcSystem() == target[0] and msg.type != mavutil.mavlink.MAV_TYPE_GCS:
            armed = bool(msg.base_mode & mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
            if was_armed and not armed:
                return Flight(reached, True, time.monotonic() - start, tlog)
            was_armed = armed
    return Flight(reached, False, time.monotonic() - start, tlog)


def _record_tlog(conn, log) -> None:
    """Write every message received as MAVProxy and QGC do in a .tlog: a big-endian
    uint64 of microseconds since the epoch, then the raw MAVLink packet.
    (pymavlink's own ``setup_logfile`` records nothing on UDP links.)"""
    post = conn.post_message

    def post_and_record(msg) -> None:
        post(msg)
        if msg.get_type() != "BAD_DATA":
            log.write(struct.pack(">Q", int(msg._timestamp * 1e6)) + msg.get_msgbuf())

    conn.post_message = post_and_record


def _stream_position(conn, target) -> None:
    """GLOBAL_POSITION_INT at 10 Hz (vehicle time) into the log."""
    conn.mav.command_long_send(*target, mavutil.mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                               mavutil.mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 100_000,
                               0, 0, 0, 0, 0)


def _command(conn, target, command: int, *params: float, wait: float = 2.0) -> int | None:
    """Send COMMAND_LONG and return its COMMAND_ACK result (None: no answer)."""
    padded = list(params) + [0.0] * (7 - len(params))
    conn.mav.command_long_send(*target, command, 0, *padded)
    end = time.monotonic() + wait
    while time.monotonic() < end:
        ack = conn.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.2)
        if ack is not None and ack.command == command:
            return ack.result
    return None


def _arm_and_start(conn, target, autopilot: str, deadline: float) -> None:
    mav = mavutil.mavlink
    accepted = mav.MAV_RESULT_ACCEPTED
    if autopilot == "ardupilot":
        guided, auto = 4, 3  # Copter custom modes
        _command(conn, target, mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                 guided)
    while _command(conn, target, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1) != accepted:
        if time.monotonic() > deadline:
            raise RuntimeError("the vehicle never armed (pre-arm checks)")
        time.sleep(0.5)  # pre-arm checks pass once the EKF has settled
    if autopilot == "ardupilot":
        _command(conn, target, mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                 auto)
    if _command(conn, target, mav.MAV_CMD_MISSION_START, 0, 0) != accepted:
        raise RuntimeError("MAV_CMD_MISSION_START was not accepted")


def distance_m(lat1: float, lon1: float, lat2: float, lon2: float) -> float:
    """Small-distance ground distance (m), for test assertions."""
    north = math.radians(lat2 - lat1) * 6_371_000
    east = math.radians(lon2 - lon1) * 6_371_000 * math.cos(math.radians(lat1))
    return math.hypot(north, east)
