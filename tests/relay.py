"""A seeded UDP relay on 127.0.0.1 that loses, duplicates, reorders and delays packets.

Put it between a ground station and a vehicle to test the mission protocol over a
bad link: the ground side sends to ``relay.port``, the relay forwards to the
vehicle's port and relays the answers back. The same seed gives the same fault
decisions for the same packet sequence.
"""

from __future__ import annotations

import heapq
import random
import select
import socket
import threading
import time
from dataclasses import dataclass, field

MAX_DATAGRAM = 65535
EXTRA_REORDER_DELAY = (0.005, 0.030)  # s: how long a reordered packet is held back


@dataclass(frozen=True)
class Faults:
    """Per-direction fault rates (probabilities 0–1) and a delay range in seconds."""

    loss: float = 0.0
    duplicate: float = 0.0
    reorder: float = 0.0
    delay: tuple[float, float] = (0.0, 0.0)


@dataclass
class RelayStats:
    """Packets seen and what was done to them, per direction ("up" = to the vehicle)."""

    received: dict[str, int] = field(default_factory=lambda: {"up": 0, "down": 0})
    dropped: dict[str, int] = field(default_factory=lambda: {"up": 0, "down": 0})
    duplicated: dict[str, int] = field(default_factory=lambda: {"up": 0, "down": 0})
    reordered: dict[str, int] = field(default_factory=lambda: {"up": 0, "down": 0})


class UdpRelay:
    """Relay between ground (``port``) and the vehicle at 127.0.0.1:``vehicle_port``.

    ``dead = True`` drops everything from then on, like a link that died; so does
    reaching ``cut_after`` packets (both directions counted).
    """

    def __init__(self, vehicle_port: int, up: Faults | None = None,
                 down: Faults | None = None, seed: int = 0, cut_after: int | None = None) -> None:
        self.vehicle = ("127.0.0.1", vehicle_port)
        self.faults = {"up": up or Faults(), "down": down or Faults()}
        self.dead = False
        self.cut_after = cut_after
        self.stats = RelayStats()
        self._random = random.Random(seed)
        self._ground: tuple[str, int] | None = None
        self._front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._front.bind(("127.0.0.1", 0))
        self._back = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._back.bind(("127.0.0.1", 0))
        self.port = self._front.getsockname()[1]
        self._queue: list[tuple[float, int, str, bytes]] = []
        self._counter = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    @property
    def url(self) -> str:
        """The connection URL a ground station uses to go through the relay."""
        return f"udpout:127.0.0.1:{self.port}"

    def start(self) -> UdpRelay:
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2)
        self._front.close()
        self._back.close()

    def __enter__(self) -> UdpRelay:
        return self.start()

    def __exit__(self, *_exc: object) -> None:
        self.stop()

    def _run(self) -> None:
        sockets = {self._front: "up", self._back: "down"}
        while not self._stop.is_set():
            now = time.monotonic()
            while self._queue and self._queue[0][0] <= now:
                _, _, direction, data = heapq.heappop(self._queue)
                self._deliver(direction, data)
            wait = 0.05 if not self._queue else max(0.0, self._queue[0][0] - now)
            readable, _, _ = select.select(list(sockets), [], [], min(wait, 0.05))
            for sock in readable:
                data, source = sock.recvfrom(MAX_DATAGRAM)
                direction = sockets[sock]
                if direction == "up":
                    self._ground = source
                self._inject(direction, data)

    def _inject(self, direction: str, data: bytes) -> None:
        faults, rng, stats = self.faults[direction], self._random, self.stats
        stats.received[direction] += 1
        if self.cut_after is not None and sum(stats.received.values()) > self.cut_after:
            self.dead = True
        if self.dead or rng.random() < faults.loss:
            stats.dropped[direction] += 1
            return
        copies = 1
        if rng.random() < faults.duplicate:
            stats.duplicated[direction] += 1
            copies = 2
        for _ in range(copies):
            delay = rng.uniform(*faults.delay)
            if rng.random() < faults.reorder:
                stats.reordered[direction] += 1
                delay += rng.uniform(*EXTRA_REORDER_DELAY)
            self._counter += 1
            heapq.heappush(self._queue, (time.monotonic() + delay, self._counter, direction, data))

    def _deliver(self, direction: str, data: bytes) -> None:
        if self.dead:
            return
        if direction == "up":
            self._back.sendto(data, self.vehicle)
        elif self._ground is not None:
            self._front.sendto(data, self._ground)
