"""Upload speed over loopback: a 500-item mission to MAVSDK's MissionRawServer.

Times ``upload_mission`` (connect, wait for the vehicle's heartbeat, upload,
download and compare) via pymavlink and via MAVSDK, and the transfer alone
(upload + read-back on an open connection, without the heartbeat wait).

    python scripts/bench_upload.py [--items 500] [--repeat 3]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))  # test doubles

from fault_injection import climbing_mission
from sim_vehicle import SimVehicle

from uavplan.link.deadline import Deadline
from uavplan.link.upload import VIAS, open_vehicle, upload_mission
from uavplan.link.url import parse_url
from uavplan.link.verify import verify_items
from uavplan.mission.item import MAV_MISSION_TYPE_MISSION


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--items", type=int, default=500, help="mission items [500]")
    parser.add_argument("--repeat", type=int, default=3, help="runs per path [3]")
    args = parser.parse_args()
    planned = climbing_mission(args.items)
    print(f"{args.items}-item mission, loopback UDP, vehicle MAVSDK MissionRawServer")
    with SimVehicle() as vehicle:
        url = parse_url(vehicle.url)
        for via in VIAS:
            whole = []
            for _ in range(args.repeat):
                report = upload_mission(planned, url, via=via, timeout=30)
                whole.append(report.seconds)
            transfer = []
            connected = open_vehicle(url, via, Deadline(30))
            try:
                for _ in range(args.repeat):
                    start = time.monotonic()
                    connected.upload(planned.items, MAV_MISSION_TYPE_MISSION)
                    verify_items(planned.items, connected.download(MAV_MISSION_TYPE_MISSION),
                                 "mission", connected.autopilot, MAV_MISSION_TYPE_MISSION)
                    transfer.append(time.monotonic() - start)
            finally:
                connected.close()
            print(f"{via:>9}: upload_mission (connect + upload + verify) median"
                  f" {statistics.median(whole):.2f} s, max {max(whole):.2f} s;"
                  f" upload + read-back alone median {statistics.median(transfer):.3f} s"
                  f" ({2 * args.items / statistics.median(transfer):.0f} items/s, up and back)")


if __name__ == "__main__":
    main()
