"""uavplan's mission protocol over MAVSDK's connection, through its ``MavlinkDirect`` plugin.

Where MAVSDK's own ``MissionRaw`` transfer gives up on a lossy link (it resends a
few times on fixed timeouts, then reports TIMEOUT or PROTOCOL_ERROR), ``--via mavsdk``
falls back to :class:`uavplan.link.protocol.MissionProtocol` running on this link: the
same MAVSDK connection and system, messages passed as JSON fields. It offers what the
protocol uses of :class:`uavplan.link.connection.MavlinkLink`: ``mav.<message>_send``,
``recv``, ``deadline``, the target ids and ``autopilot``.
"""

from __future__ import annotations

import json
import math
import queue
import time
from collections import deque
from typing import Any

from mavsdk.plugins.mavlink_direct import MavlinkDirect, MavlinkMessage
from pymavlink.dialects.v20 import common as mavlink

from .deadline import Deadline

RECEIVED = ("MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK", "MISSION_COUNT",
            "MISSION_ITEM_INT", "STATUSTEXT")
KEPT_TEXTS = 8  # the vehicle's latest STATUSTEXT warnings kept to explain a refusal


class DirectMessage:
    """A received message: its fields as attributes, pymavlink's accessors."""

    def __init__(self, message: MavlinkMessage) -> None:
        fields = json.loads(message.fields_json, parse_constant=float)
        # MAVSDK writes a NaN float field as null
        self.__dict__.update({k: math.nan if v is None else v for k, v in fields.items()})
        self._type = message.message_name
        self._source = (message.system_id, message.component_id)

    def get_type(self) -> str:
        return self._type

    def get_srcSystem(self) -> int:  # noqa: N802 (pymavlink's name)
        return self._source[0]

    def get_srcComponent(self) -> int:  # noqa: N802
        return self._source[1]


class _Encoder:
    """``mission_count_send(target_system, target_component, count, mission_type)`` and the
    like, for any message of the common dialect, with pymavlink's argument order."""

    def __init__(self, direct: MavlinkDirect, target: tuple[int, int]) -> None:
        self._direct = direct
        self._target = target

    def __getattr__(self, name: str) -> Any:
        if not name.endswith("_send"):
            raise AttributeError(name)
        message_class = getattr(mavlink, f"MAVLink_{name[:-len('_send')]}_message")

        def send(*args: Any) -> None:
            fields = dict(zip(message_class.fieldnames, args, strict=False))
            self._direct.send_message(MavlinkMessage(
                message_name=message_class.msgname, system_id=0, component_id=0,
                target_system_id=self._target[0], target_component_id=self._target[1],
                fields_json=json.dumps({k: _plain(v) for k, v in fields.items()}),
            ))

        return send


def _plain(value: Any) -> Any:
    """JSON has no NaN: MAVSDK reads ``null`` in a float field as NaN."""
    if isinstance(value, float) and not math.isfinite(value):
        return None if math.isnan(value) else value
    return value


class DirectLink:
    """The mission-protocol side of one MAVSDK system (``target`` = its autopilot ids)."""

    def __init__(self, direct: MavlinkDirect, target: tuple[int, int], autopilot: str,
                 deadline: Deadline) -> None:
        self.deadline = deadline
        self.target_system, self.target_component = target
        self.autopilot = autopilot
        self.mav = _Encoder(direct, target)
        self._direct = direct
        self._inbox: queue.Queue[DirectMessage] = queue.Queue()
        self.texts: deque[str] = deque(maxlen=KEPT_TEXTS)  # vehicle's warnings, oldest first
        self._subscriptions = [direct.subscribe_message(name, self._received)
                               for name in RECEIVED]

    def _received(self, message: MavlinkMessage, _user_data: Any) -> None:
        msg = DirectMessage(message)
        if msg.get_type() == "STATUSTEXT":
            if msg.severity <= mavlink.MAV_SEVERITY_WARNING:
                self.texts.append(msg.text)
            return
        self._inbox.put(msg)

    def recv(self, types: set[str], timeout: float) -> Any | None:
        """The next message of one of ``types`` from the vehicle, or ``None`` after
        ``timeout`` (s; never past the deadline)."""
        end = time.monotonic() + min(timeout, self.deadline.remaining())
        while (left := end - time.monotonic()) > 0:
            try:
                msg = self._inbox.get(timeout=left)
            except queue.Empty:
                return None
            if msg.get_type() in types and msg.get_srcSystem() == self.target_system:
                return msg
        return None

    def drain(self) -> None:
        """Forget every message received so far."""
        with self._inbox.mutex:
            self._inbox.queue.clear()

    def close(self) -> None:
        """Stop listening (the MAVSDK connection itself stays open)."""
        for subscription in self._subscriptions:
            self._direct.unsubscribe_message(subscription)
        self._subscriptions = []
