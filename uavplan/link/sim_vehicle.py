"""A simulated vehicle: MAVSDK's ``MissionRawServer`` as an autopilot in a child process.

The child listens on ``udpin://127.0.0.1:PORT`` and reports every mission it
receives (and every ``MISSION_CLEAR_ALL``) as one JSON line on stdout; it serves
stored lists back on download, so uploads can be verified against it. It exits
when its stdin closes. Used by the tests and scripts; to try ``uavplan upload``
by hand::

    python -m uavplan.link.sim_vehicle 14550 &
    uavplan upload mission.plan --connect udpout:127.0.0.1:14550
"""

from __future__ import annotations

import json
import queue
import socket
import subprocess
import sys
import threading
import time
from typing import Any

from ..mission.item import MissionItem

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
    """Supervises the child: start, restart when it died or went deaf, collect reports."""

    def __init__(self, port: int = 0) -> None:
        self.port = port
        self._process: subprocess.Popen[str] | None = None
        self._events: queue.Queue[dict[str, Any]] = queue.Queue()

    @property
    def url(self) -> str:
        """What ``uavplan upload --connect`` takes to reach this vehicle."""
        return f"udpout:127.0.0.1:{self.port}"

    def start(self) -> SimVehicle:
        if not self.port:
            self.port = free_udp_port()
        self._events = queue.Queue()
        self._process = subprocess.Popen(
            [sys.executable, "-m", "uavplan.link.sim_vehicle", str(self.port)],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
            text=True, bufsize=1,
        )
        threading.Thread(target=self._read, args=(self._process,), daemon=True).start()
        event = self.next_event(START_TIMEOUT)
        if event is None or event.get("event") != "ready":
            self.stop()
            raise RuntimeError(f"simulated vehicle did not start on port {self.port}")
        return self

    def alive(self) -> bool:
        return self._process is not None and self._process.poll() is None

    def restart(self) -> SimVehicle:
        """A fresh vehicle on a fresh port (the old one may still hold a stuck transfer)."""
        self.stop()
        self.port = 0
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
        events = self._events
        for line in process.stdout or ():
            try:
                events.put(json.loads(line))
            except json.JSONDecodeError:
                continue  # MAVSDK's own prints

    def next_event(self, timeout: float) -> dict[str, Any] | None:
        try:
            return self._events.get(timeout=timeout)
        except queue.Empty:
            return None

    def forget(self) -> None:
        """Drop reports received so far."""
        while self.next_event(0) is not None:
            pass

    def received(self, mission_type: int, timeout: float = 3.0) -> tuple[str, list[MissionItem]]:
        """The next upload of ``mission_type`` the vehicle reported: (result name, items).

        The server reports fence and rally uploads on the same callback as missions,
        so reports are told apart by their items' ``mission_type``. A result other
        than ``SUCCESS`` (e.g. ``TIMEOUT``) comes with the partial list it got.
        """
        end = time.monotonic() + timeout
        while (event := self.next_event(max(0.0, end - time.monotonic()))) is not None:
            if event.get("event") != "incoming":
                continue
            items = [MissionItem(**item) for item in event["items"]]
            if all(item.mission_type == mission_type for item in items):
                return event["result"], items
        raise TimeoutError(f"the vehicle reported no upload of mission_type {mission_type}")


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
