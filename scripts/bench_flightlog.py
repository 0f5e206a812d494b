"""check-flight speed and memory on a long telemetry log (issue 19's goal: a 1-hour,
50 MB tlog judged in <= 10 s and <= 300 MB on one core).

Writes a MAVProxy-style tlog of one hour (seed 1): GLOBAL_POSITION_INT at 10 Hz and
GPS_RAW_INT at 5 Hz flying the bundled mission's route (``missions/irchel-park.plan``)
back and forth at 5 m/s from take-off to landing, between 33 other packets per tenth
of a second of the kinds an ArduPilot streams (ATTITUDE, VFR_HUD, RAW_IMU, ...), and
100 bytes of junk every 10 minutes. Then runs ``uavplan check-flight LOG
missions/irchel-park.json`` as its own process pinned to one core, and prints its wall
time, CPU time and peak resident memory (ru_maxrss), and the report's first lines.

Run: ``python scripts/bench_flightlog.py [--minutes 60] [--keep PATH]``.
"""

from __future__ import annotations

import argparse
import os
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pymap3d

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from uavplan.mission.formats import read_mission  # noqa: E402
from uavplan.mission.safety import flown_route  # noqa: E402
from uavplan.world.scenario import load_scenario  # noqa: E402

BOOT_UNIX = 1_760_000_000.0
SPEED = 5.0  # m/s
RATE = 10.0  # Hz of GLOBAL_POSITION_INT


def flight_points(minutes: float) -> tuple[np.ndarray, np.ndarray]:
    """Times (s since boot) and local ENU points (m) of the generated flight."""
    scenario = load_scenario(ROOT / "missions" / "irchel-park.json")
    route = flown_route(read_mission(ROOT / "missions" / "irchel-park.plan"), scenario).points
    air = route[1:-1]  # the legs at altitude, take-off and landing left aside
    there_and_back = np.vstack([air, air[::-1][1:]])
    lap = float(np.linalg.norm(np.diff(there_and_back, axis=0), axis=1).sum())
    laps = int((minutes * 60.0 - 20.0) * SPEED // lap)  # whole laps that fit, landed in time
    path = np.vstack([route[:1], *([there_and_back[:-1]] * laps), air[:1], route[:1]])
    legs = np.linalg.norm(np.diff(path, axis=0), axis=1)
    arrive = np.concatenate([[0.0], np.cumsum(legs) / SPEED])
    times = np.arange(0.0, minutes * 60.0, 1.0 / RATE)
    local = np.column_stack([np.interp(times, arrive, path[:, i]) for i in range(3)])
    return times + 5.0, local, scenario.origin


def write_tlog(path: Path, minutes: float) -> int:
    """The generated hour (module docstring) at ``path``; returns its size in bytes."""
    from pymavlink.dialects.v20 import ardupilotmega as mavlink

    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    times, local, origin = flight_points(minutes)
    lat, lon, alt = pymap3d.enu2geodetic(local[:, 0], local[:, 1], local[:, 2],
                                         origin.lat, origin.lon, origin.alt)
    rng = np.random.default_rng(1)
    filler = [
        mav.attitude_encode(0, 0.01, 0.02, 1.0, 0.0, 0.0, 0.0),
        mav.vfr_hud_encode(5.0, 5.0, 90, 50, 20.0, 0.0),
        mav.raw_imu_encode(0, 1, 2, 1000, 3, 4, 5, 6, 7, 8),
        mav.scaled_pressure_encode(0, 1013.0, 0.1, 2000),
        mav.servo_output_raw_encode(0, 0, *([1500] * 8)),
        mav.rc_channels_encode(0, 16, *([1500] * 18), 255),
        mav.sys_status_encode(1, 1, 1, 500, 12000, 1000, 90, 0, 0, 0, 0, 0, 0),
        mav.ahrs_encode(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        mav.nav_controller_output_encode(0.0, 0.0, 90, 90, 10, 0.0, 0.0, 0.0),
        mav.vibration_encode(0, 0.1, 0.1, 0.1, 0, 0, 0),
        mav.local_position_ned_encode(0, 1.0, 2.0, -10.0, 0.0, 0.0, 0.0),
        mav.named_value_float_encode(0, b"AOA", 1.0),
        mav.named_value_float_encode(0, b"SSA", 1.0),
    ]
    packets = [m.pack(mav) for m in filler] * 2 + [m.pack(mav) for m in filler[:7]]  # ~1.4 kB
    out = bytearray()
    gps_every = int(RATE // 5)
    for i, t in enumerate(times):
        stamp = struct.pack(">Q", int(round((BOOT_UNIX + t) * 1e6)))
        ms = int(round(t * 1e3))
        rel = alt[i] - alt[0]
        out += stamp + mav.global_position_int_encode(
            ms, int(round(lat[i] * 1e7)), int(round(lon[i] * 1e7)), int(round(alt[i] * 1e3)),
            int(round(rel * 1e3)), 0, 0, 0, 65535).pack(mav)
        if i % gps_every == 0:
            out += stamp + mav.gps_raw_int_encode(
                int(t * 1e6), 3, int(round(lat[i] * 1e7)), int(round(lon[i] * 1e7)),
                int(round(alt[i] * 1e3)), 80, 120, 500, 9000, 12).pack(mav)
        for packet in packets:
            out += stamp + packet
        if i % int(600 * RATE) == 300:
            out += rng.integers(0, 256, 100, dtype=np.uint8).tobytes()
    path.write_bytes(bytes(out))
    return len(out)


def judge(path: Path) -> tuple[float, float, float, int, str]:
    """Wall s, CPU s, peak RSS MB, exit code and stdout of check-flight on ``path``."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1",
               MKL_NUM_THREADS="1")
    command = [sys.executable, "-m", "uavplan", "check-flight", str(path),
               str(ROOT / "missions" / "irchel-park.json")]
    start = time.perf_counter()
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                               env=env, cwd=ROOT,
                               preexec_fn=lambda: os.sched_setaffinity(0, {0}))
    _, status, usage = os.wait4(process.pid, 0)
    wall = time.perf_counter() - start
    output = process.stdout.read().decode()
    return (wall, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024,
            os.waitstatus_to_exitcode(status), output)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=60.0)
    parser.add_argument("--keep", type=Path, help="write the log here and keep it")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        path = args.keep or Path(folder) / "hour.tlog"
        began = time.perf_counter()
        size = write_tlog(path, args.minutes)
        print(f"log: {args.minutes:g} min, {size / 1e6:.1f} MB, {int(args.minutes * 60 * RATE):,}"
              f" GLOBAL_POSITION_INT (written in {time.perf_counter() - began:.1f} s)")
        wall, cpu, rss, code, output = judge(path)
        print(f"check-flight: {wall:.2f} s wall, {cpu:.2f} s CPU on one core, peak RSS"
              f" {rss:.0f} MB, exit {code} (goal: <= 10 s, <= 300 MB)")
        for line in output.splitlines()[:4]:
            print(f"  {line[:160]}")



if __name__ == "__main__":
    main()
