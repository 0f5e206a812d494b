"""Consecutive uploads to the real autopilots, starting right after boot: how many verify.

Boots ArduPilot Copter SITL and PX4 SITL from ../shared (fresh parameters and mission
store), then runs ``uavplan upload`` N times against each, cycling through the stacks
(pymavlink, MAVSDK), formats (.plan with fence, .waypoints) and ``--no-fence``; after
every upload ``uavplan download`` reads the vehicle back and compares it with the file
at the resolution the autopilot stores (uavplan.link.storage). Prints one row per
upload and a tally.

    python scripts/sitl_uploads.py [--ardupilot 20] [--px4 10]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from itertools import cycle
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
import sitl  # noqa: E402

from uavplan.link.storage import differences  # noqa: E402
from uavplan.mission.formats import read_mission  # noqa: E402
from uavplan.mission.item import MAV_MISSION_TYPE_FENCE, MAV_MISSION_TYPE_MISSION  # noqa: E402

VARIANTS = [(".plan", "pymavlink", ()), (".waypoints", "mavsdk", ()),
            (".plan", "mavsdk", ()), (".waypoints", "pymavlink", ()),
            (".plan", "pymavlink", ("--no-fence",)), (".plan", "mavsdk", ("--no-fence",))]


def uavplan(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(["uavplan", *args], capture_output=True, text=True, timeout=120)


def held_as_sent(path: Path, downloaded: Path, autopilot: str, fence: bool) -> str:
    """'' when the download equals the file at the vehicle's resolution, else why not."""
    sent, held = read_mission(path), read_mission(downloaded)
    lists = [(MAV_MISSION_TYPE_MISSION, sent.items, held.items)]
    if fence:
        lists.append((MAV_MISSION_TYPE_FENCE, sent.fence, held.fence))
    for mission_type, ours, theirs in lists:
        if len(ours) != len(theirs):
            return f"{len(theirs)} items held, {len(ours)} sent"
        for index, (a, b) in enumerate(zip(ours, theirs, strict=True)):
            changed = differences(a, b, autopilot, mission_type)
            if changed:
                return f"item {index}: {', '.join(changed)}"
    return ""


def run(autopilot: str, count: int, tmp: Path) -> int:
    files = {}
    scenarios = {".plan": "irchel-park.json", ".waypoints": "irchel-park-planar.json"}
    for suffix, scenario in scenarios.items():
        files[suffix] = tmp / f"{autopilot}{suffix}"
        extra = ["--geofence"] if suffix == ".plan" else []
        done = uavplan("plan", str(ROOT / "missions" / scenario), "-q", "--firmware", autopilot,
                       "-o", str(files[suffix]), *extra)
        if done.returncode:
            raise SystemExit(done.stderr)
    boot = time.monotonic()
    vehicle = (sitl.start_ardupilot(tmp) if autopilot == "ardupilot"
               else sitl.start_px4(tmp, speed=1))
    good = 0
    try:
        print(f"{autopilot}: {vehicle.url}, booted in {time.monotonic() - boot:.1f} s")
        for k, (suffix, via, options) in zip(range(1, count + 1), cycle(VARIANTS)):
            start = time.monotonic()
            up = uavplan("upload", str(files[suffix]), "--connect", vehicle.url, "--via", via,
                         "--timeout", "30", *options)
            seconds = time.monotonic() - start
            downloaded = tmp / f"back-{autopilot}-{k}.plan"
            down = uavplan("download", "--connect", vehicle.url, "-o", str(downloaded), "-q")
            fence = suffix == ".plan" and not options
            why = (up.stderr.strip() or "upload failed") if up.returncode else (
                down.stderr.strip() if down.returncode
                else held_as_sent(files[suffix], downloaded, autopilot, fence))
            good += up.returncode == 0 and not why
            lists = "fence" if fence else ("--no-fence" if options else "-")
            label = f"{suffix:<10} {via:<9} {lists:<10}"
            print(f"  {k:2d} {label} exit {up.returncode}  {seconds:5.2f} s"
                  f"  {'read back as sent' if not why else 'FAILED: ' + why}")
    finally:
        vehicle.stop()
    print(f"{autopilot}: {good}/{count} uploads exit 0 and read back as sent")
    return good


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ardupilot", type=int, default=20, help="uploads to ArduPilot")
    parser.add_argument("--px4", type=int, default=10, help="uploads to PX4")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        total = run("ardupilot", args.ardupilot, Path(tmp)) + run("px4", args.px4, Path(tmp))
    sys.exit(0 if total == args.ardupilot + args.px4 else 1)


if __name__ == "__main__":
    main()
