"""A simulated vehicle: MAVSDK's ``MissionRawServer`` as an autopilot in a child process.

The child listens on ``udpin://127.0.0.1:PORT`` and reports every mission it
receives (and every ``MISSION_CLEAR_ALL``) as one JSON line on stdout; it serves
stored lists back on download, so uploads can be verified against it. It exits
when its stdin closes. Used by the tests and scripts; to try ``uavplan upload``
by hand::

    python tests/sim_vehicle.py 14550 &
    uavplan upload mission.plan --connect udpout:127.0.0.1:14550
"""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import threading
import time
from typing import Any

from uavplan.mission.item import MissionItem

ITEM_FIELDS = (
    "seq", "frame", "command", "current", "autocontinue", "param1", "param2",
    "param3", "param4", "x", "y", "z", "mission_type",
)
START_TIMEOUT = 10.0  # s


def free_udp_port() -> int:
    """A UDP port on 127.0.0.1 that was free a moment ago (bind port 0, read, close)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


class SimVehicle:
    """Supervises the child: start, restart when it died or went deaf, collect reports.

    Every upload the server reports is kept per ``mission_type`` (the server reports
    fence and rally uploads on the same callback as missions, so reports are told
    apart by their items' ``mission_type``).
    """

    def __init__(self, port: int = 0) -> None:
        self.port = port
        self._process: subprocess.Popen[str] | None = None
        self._ready = threading.Event()
        self._changed = threading.Condition()
        self.reports: dict[int, list[tuple[str, list[MissionItem]]]] = {}
        self.clears: list[int] = []
        self._taken: dict[int, int] = {}

    @property
    def url(self) -> str:
        """What ``uavplan upload --connect`` takes to reach this vehicle."""
        return f"udpout:127.0.0.1:{self.port}"

    def start(self) -> SimVehicle:
        if not self.port:
            self.port = free_udp_port()
        self._ready.clear()
        self._process = subprocess.Popen(
            [sys.executable, __file__, str(self.port)],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
            text=True, bufsize=1,
        )
        threading.Thread(target=self._read, args=(self._process,), daemon=True).start()
        if not self._ready.wait(START_TIMEOUT):
            self.stop()
            raise RuntimeError(f"simulated vehicle did not start on port {self.port}")
        return self

    def alive(self) -> bool:
        return self._process is not None and self._process.poll() is None

    def restart(self) -> SimVehicle:
        """A fresh vehicle on a fresh port (the old one may still hold a stuck transfer)."""
        self.stop()
        self.port = 0
        self.forget()
        return self.start()

    def stop(self) -> None:
        process, self._process = self._process, None
        if process is None:
            return
        if process.stdin:
            process.stdin.close()
        try:
            process.wait(timeout=3)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()

    def __enter__(self) -> SimVehicle:
        return self.start()

    def __exit__(self, *_exc: object) -> None:
        self.stop()

    def _read(self, process: subprocess.Popen[str]) -> None:
        for line in process.stdout or ():
            try:
                event = json.loads(line)
            except json.JSONDecodeError:
                continue  # MAVSDK's own prints
            if event.get("event") == "ready":
                self._ready.set()
            with self._changed:
                if event.get("event") == "incoming":
                    items = [MissionItem(**item) for item in event["items"]]
                    kinds = {item.mission_type for item in items} or {-1}
                    for kind in kinds:
                        self.reports.setdefault(kind, []).append((event["result"], items))
                elif event.get("event") == "clear":
                    self.clears.append(event["mission_type"])
                self._changed.notify_all()

    def forget(self) -> None:
        """Drop reports received so far."""
        with self._changed:
            self.reports.clear()
            self.clears.clear()
            self._taken.clear()

    def received(self, mission_type: int, timeout: float = 3.0) -> tuple[str, list[MissionItem]]:
        """The next complete upload of ``mission_type`` the vehicle reported: (result, items).

        Reports of transfers it did not finish (``TIMEOUT`` with the partial list it
        got, ``BUSY`` for a second MISSION_COUNT during a transfer) are skipped; they
        stay in :attr:`reports`.
        """
        end = time.monotonic() + timeout
        with self._changed:
            while True:
                reports = self.reports.get(mission_type, [])
                taken = self._taken.get(mission_type, 0)
                for index in range(taken, len(reports)):
                    self._taken[mission_type] = index + 1
                    if reports[index][0] == "SUCCESS":
                        return reports[index]
                left = end - time.monotonic()
                if left <= 0:
                    raise TimeoutError(
                        f"the vehicle reported no upload of mission_type {mission_type}")
                self._changed.wait(left)

    def latest(self, mission_type: int, settle: float = 0.3) -> list[MissionItem] | None:
        """The last complete upload of ``mission_type`` after ``settle`` s, or ``None``."""
        time.sleep(settle)
        with self._changed:
            done = [items for result, items in self.reports.get(mission_type, [])
                    if result == "SUCCESS"]
        return done[-1] if done else None


def main(port: int) -> None:
    """Child side: run the server until stdin closes."""
    from mavsdk import ComponentType, Configuration, Mavsdk
    from mavsdk.plugins.mission_raw_server import MissionRawServer

    def report(event: dict[str, Any]) -> None:
        print(json.dumps(event), flush=True)

    def on_mission(result: Any, plan: Any, _user: Any) -> None:
        items = [{name: getattr(item, name) for name in ITEM_FIELDS} for item in plan.mission_items]
        report({"event": "incoming", "result": result.name, "items": items})

    with Mavsdk(Configuration.create_with_component_type(ComponentType.AUTOPILOT)) as mavsdk:
        mavsdk.add_any_connection(f"udpin://127.0.0.1:{port}")
        server = MissionRawServer(mavsdk.server_component())
        server.subscribe_incoming_mission(on_mission)
        server.subscribe_clear_all(lambda mission_type, _u: report(
            {"event": "clear", "mission_type": mission_type}))
        report({"event": "ready", "port": port})
        sys.stdin.read()
        server.destroy()


if __name__ == "__main__":
    main(int(sys.argv[1]))
