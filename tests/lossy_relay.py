"""A bad radio link between a ground station and a SITL: a lossy UDP relay on 127.0.0.1.

The vehicle sends to ``vehicle_port`` (ArduPilot ``--serial1 udpclient:127.0.0.1:PORT``,
a PX4 MAVLink instance started with ``-o PORT``); the ground station connects to
:attr:`LossyRelay.url` (``udpout``). Each datagram, each way, is dropped with
probability ``loss``, otherwise sent twice with probability ``duplicate``, and each copy
held back 5-30 ms with probability ``reorder`` so that later datagrams overtake it. The
same seed gives the same decisions for the same datagram sequence. Both peers must be
on 127.0.0.1 (anything else is dropped), and the relay stops by itself after
``lifetime`` seconds. Test-only.
"""

from __future__ import annotations

import contextlib
import heapq
import random
import select
import socket
import threading
import time
from dataclasses import dataclass, field

LOOPBACK = "127.0.0.1"
HOLD_BACK = (0.005, 0.030)  # s: how long a reordered datagram is held back
MAX_DATAGRAM = 65535


@dataclass
class RelayCounts:
    """Datagrams per direction ("up" = to the vehicle): seen, dropped, duplicated, reordered."""

    seen: dict[str, int] = field(default_factory=lambda: {"up": 0, "down": 0})
    dropped: dict[str, int] = field(default_factory=lambda: {"up": 0, "down": 0})
    duplicated: dict[str, int] = field(default_factory=lambda: {"up": 0, "down": 0})
    reordered: dict[str, int] = field(default_factory=lambda: {"up": 0, "down": 0})


class LossyRelay:
    """Relay between a ground station (:attr:`url`) and a vehicle sending to ``vehicle_port``."""

    def __init__(self, vehicle_port: int, loss: float = 0.2, duplicate: float = 0.05,
                 reorder: float = 0.05, seed: int = 1, lifetime: float = 300.0) -> None:
        self.loss, self.duplicate, self.reorder = loss, duplicate, reorder
        self.counts = RelayCounts()
        self._random = random.Random(seed)
        self._lifetime = lifetime
        self._vehicle_side = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._vehicle_side.bind((LOOPBACK, vehicle_port))
        self._ground_side = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._ground_side.bind((LOOPBACK, 0))
        self.port = self._ground_side.getsockname()[1]
        self._peer: dict[str, tuple[str, int] | None] = {"up": None, "down": None}
        self._queue: list[tuple[float, int, str, bytes]] = []
        self._order = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    @property
    def url(self) -> str:
        """How a ground station connects through the relay."""
        return f"udpout:{LOOPBACK}:{self.port}"

    def start(self) -> LossyRelay:
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2)
        self._vehicle_side.close()
        self._ground_side.close()

    def __enter__(self) -> LossyRelay:
        return self.start()

    def __exit__(self, *_exc: object) -> None:
        self.stop()

    def _run(self) -> None:
        sides = {self._ground_side: "up", self._vehicle_side: "down"}
        end = time.monotonic() + self._lifetime
        while not self._stop.is_set() and time.monotonic() < end:
            now = time.monotonic()
            while self._queue and self._queue[0][0] <= now:
                _, _, direction, data = heapq.heappop(self._queue)
                self._deliver(direction, data)
            wait = 0.05 if not self._queue else max(0.0, self._queue[0][0] - now)
            readable, _, _ = select.select(list(sides), [], [], min(wait, 0.05))
            for sock in readable:
                try:
                    data, source = sock.recvfrom(MAX_DATAGRAM)
                except OSError:  # ICMP port unreachable from a peer not up yet
                    continue
                if source[0] != LOOPBACK:
                    continue
                direction = sides[sock]
                # the sender of "up" traffic is the ground station, of "down" the vehicle
                self._peer["down" if direction == "up" else "up"] = source
                self._fault(direction, data)

    def _fault(self, direction: str, data: bytes) -> None:
        rng, counts = self._random, self.counts
        counts.seen[direction] += 1
        if rng.random() < self.loss:
            counts.dropped[direction] += 1
            return
        copies = 1
        if rng.random() < self.duplicate:
            counts.duplicated[direction] += 1
            copies = 2
        for _copy in range(copies):
            delay = 0.0
            if rng.random() < self.reorder:
                counts.reordered[direction] += 1
                delay = rng.uniform(*HOLD_BACK)
            self._order += 1
            heapq.heappush(self._queue, (time.monotonic() + delay, self._order, direction, data))

    def _deliver(self, direction: str, data: bytes) -> None:
        peer = self._peer[direction]
        if peer is None:
            return
        sock = self._vehicle_side if direction == "up" else self._ground_side
        with contextlib.suppress(OSError):  # the peer went away: a radio would lose this too
            sock.sendto(data, peer)
