"""How much fence the real autopilots hold: uploads of growing fences until one is refused.

Boots ArduPilot Copter SITL and PX4 SITL from ../shared (fresh eeprom and parameters)
and on each finds by bisection, every fence uploaded with uavplan's mission protocol
and read back:

* the most fence items ``MISSION_COUNT`` accepts (more is ``MAV_MISSION_NO_SPACE``);
* the most exclusion circles, and the most vertices of one exclusion polygon, that the
  vehicle stores and gives back;
* ArduPilot: its fence storage in bytes, from fences of one polygon of n vertices and
  k circles (4 header + 2 + 8 n + 13 k + 1 end marker bytes in AC_PolyFence_loader's
  encoding) between the bounds the two figures above give (the last, as one that fills
  the storage without room for the end marker, may stop the simulator answering);
* PX4: whether polygons and circles count alike (a 64-item fence of squares and circles);

and whether a refused fence leaves the vehicle's earlier fence in place. Prints the
figures beside the model in ``uavplan.link.storage.FENCE_STORES``.

    python scripts/sitl_fence_capacity.py [--autopilot ardupilot|px4|both]
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
import sitl  # noqa: E402

from uavplan.core.errors import LinkTimeoutError, VehicleRejectedError  # noqa: E402
from uavplan.link.deadline import Deadline  # noqa: E402
from uavplan.link.storage import FENCE_STORES  # noqa: E402
from uavplan.link.upload import open_vehicle  # noqa: E402
from uavplan.link.url import parse_url  # noqa: E402
from uavplan.mission.item import (  # noqa: E402
    MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION,
    MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
    MAV_FRAME_GLOBAL,
    MAV_MISSION_TYPE_FENCE,
    MissionItem,
)

LAT, LON = 473977420, 85455940  # 1e-7 deg, SITL home (Irchel Park)
MOST = 4096  # items: the largest count tried


def circles(n: int, first: int = 0) -> list[MissionItem]:
    """``n`` exclusion circles of 5 m radius, 11 m apart along a meridian."""
    return [MissionItem(seq=first + i, frame=MAV_FRAME_GLOBAL,
                        command=MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, param1=5.0,
                        x=LAT + 1000 * i, y=LON, mission_type=MAV_MISSION_TYPE_FENCE)
            for i in range(n)]


def polygon(n: int, first: int = 0, east: int = 0) -> list[MissionItem]:
    """One exclusion polygon: a regular ``n``-gon about 100 m across."""
    return [MissionItem(seq=first + i, frame=MAV_FRAME_GLOBAL,
                        command=MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION, param1=float(n),
                        x=LAT + round(4500 * math.cos(2 * math.pi * i / n)),
                        y=LON + east + round(6500 * math.sin(2 * math.pi * i / n)),
                        mission_type=MAV_MISSION_TYPE_FENCE)
            for i in range(n)]


def numbered(items: list[MissionItem]) -> list[MissionItem]:
    from dataclasses import replace
    return [replace(item, seq=seq) for seq, item in enumerate(items)]


class Probe:
    """One connection to a vehicle; ``try_fence`` uploads a fence and reads it back."""

    def __init__(self, vehicle: sitl.Sitl) -> None:
        self.process = vehicle.process
        self.vehicle = open_vehicle(parse_url(vehicle.url), "pymavlink", Deadline(3600))
        self.uploads = 0

    def try_fence(self, items: list[MissionItem]) -> str:
        """'' when the vehicle holds ``items`` as sent, else its refusal."""
        self.uploads += 1
        try:
            self.vehicle.upload(items, MAV_MISSION_TYPE_FENCE)
        except VehicleRejectedError as err:
            return str(err)
        except LinkTimeoutError as err:
            alive = self.process.poll() is None
            return f"{err} (the SITL {'still runs' if alive else 'exited'})"
        return "" if self.held(items) else "read back different"

    def held(self, items: list[MissionItem]) -> bool:
        back = self.vehicle.download(MAV_MISSION_TYPE_FENCE)
        return [(i.command, i.x, i.y, i.param1) for i in back] == [
            (i.command, i.x, i.y, i.param1) for i in items]


def largest(ok: Callable[[int], bool], low: int, high: int) -> int:
    """The largest n in [low, high] with ok(n), ok monotone (true then false); low - 1 if none."""
    if not ok(low):
        return low - 1
    while low < high:
        middle = (low + high + 1) // 2
        if ok(middle):
            low = middle
        else:
            high = middle - 1
    return low


def measure(autopilot: str, tmp: Path) -> None:
    start = time.monotonic()
    vehicle = (sitl.start_ardupilot if autopilot == "ardupilot" else sitl.start_px4)(tmp)
    try:
        probe = Probe(vehicle)
        said: dict[str, str] = {}

        def fits(items: list[MissionItem], key: str) -> bool:
            refusal = probe.try_fence(items)
            if refusal:
                said[key] = refusal
            return not refusal

        count = largest(lambda n: "NO_SPACE" not in probe.try_fence(circles(n)), 1, MOST)
        most_circles = largest(lambda n: fits(circles(n), "circles"), 1, count)
        most_vertices = largest(lambda n: fits(polygon(n), "polygon"), 3, min(count, 255))
        model = FENCE_STORES[autopilot]
        print(f"{autopilot}: fence items MISSION_COUNT accepts: {count}"
              f" (model {model.max_items})")
        print(f"{autopilot}: exclusion circles held: {most_circles};"
              f" {most_circles + 1}: {said.get('circles', '-')}")
        print(f"{autopilot}: vertices of one exclusion polygon held: {most_vertices};"
              f" {most_vertices + 1}: {said.get('polygon', '-')}")
        earlier = circles(3)
        assert not probe.try_fence(earlier)
        refused = probe.try_fence(circles(most_circles + 1))
        kept = probe.held(earlier)
        print(f"{autopilot}: after a refused fence ({refused}) the earlier fence is"
              f" {'kept' if kept else 'NOT kept'}")
        if autopilot == "ardupilot":
            low = max(5 + 13 * most_circles, 7 + 8 * most_vertices)
            high = min(5 + 13 * (most_circles + 1), 7 + 8 * (most_vertices + 1)) - 1
            stored = low
            for size in range(low + 1, high + 1):
                combo = next(((n, k) for k in range(0, 40) for n in [(size - 7 - 13 * k) / 8]
                              if n >= 3 and n == int(n) and n + k <= count), None)
                if combo is None:
                    continue
                n, k = int(combo[0]), combo[1]
                if fits(numbered(polygon(n) + circles(k)), "bytes"):
                    stored = size
                    print(f"{autopilot}: {n}-gon + {k} circles ({size} bytes): held")
                else:
                    print(f"{autopilot}: {n}-gon + {k} circles ({size} bytes): {said['bytes']}")
                    out = vehicle.workdir / "sitl.out"
                    tail = out.read_text(errors="replace").strip().splitlines()[-3:]
                    print(f"{autopilot}: its console ends: {' | '.join(tail)}")
                    break
            print(f"{autopilot}: fence storage: {stored} bytes (model {model.max_bytes})")
        else:
            mixed = numbered(sum((polygon(4, east=20000 * j) for j in range(12)), [])
                             + circles(count - 48))
            print(f"{autopilot}: {len(mixed)} items as 12 squares + {count - 48} circles:"
                  f" {probe.try_fence(mixed) or 'held'}")
        print(f"{autopilot}: {probe.uploads} uploads, {time.monotonic() - start:.1f} s")
        probe.vehicle.close()
    finally:
        vehicle.stop()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--autopilot", choices=["ardupilot", "px4", "both"], default="both")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        for autopilot in (["ardupilot", "px4"] if args.autopilot == "both" else [args.autopilot]):
            measure(autopilot, Path(folder))


if __name__ == "__main__":
    main()
