"""A pymavlink MAVLink 2 connection to one vehicle: heartbeats both ways, bounded waits.

A link that fails under us (TCP connection refused, reset or closed by the vehicle, a
serial device unplugged) is a :class:`LinkTimeoutError` (exit 6) with one line; a
device that cannot be opened at all is an :class:`InputError` (exit 2).
"""

from __future__ import annotations

import os
import time
from collections import deque
from typing import Any, NoReturn

from ..core.errors import InputError, LinkTimeoutError
from .deadline import Deadline
from .url import LinkUrl
from .wire import autopilot_from_heartbeat

# mission_type is a MAVLink 2 extension field: pymavlink must speak MAVLink 2.
os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil  # noqa: E402

mavutil.set_dialect("common")
mavlink = mavutil.mavlink

GCS_SYSTEM_ID = 255
GCS_COMPONENT_ID = mavlink.MAV_COMP_ID_MISSIONPLANNER
HEARTBEAT_PERIOD = 1.0  # s
VEHICLE_WAIT = 10.0  # s: longest wait for the vehicle's first heartbeat (capped by the deadline)
POLL_SLICE = 0.05  # s: longest single blocking read, so heartbeats stay on time
KEPT_TEXTS = 8  # the vehicle's latest STATUSTEXT warnings kept to explain a refusal


class MavlinkLink:
    """One open connection; :meth:`wait_vehicle` finds the autopilot to talk to."""

    def __init__(self, url: LinkUrl, deadline: Deadline, signing_key: bytes | None = None):
        self.url = url
        self.deadline = deadline
        self.target_system = 0
        self.target_component = 0
        self.autopilot = "generic"
        try:
            self.conn = mavutil.mavlink_connection(
                url.pymavlink_device(), baud=url.baud, source_system=GCS_SYSTEM_ID,
                source_component=GCS_COMPONENT_ID, autoreconnect=False, retries=0,
            )
        except OSError as err:  # serial.SerialException is an OSError too
            reason = err.strerror or str(err)
            if url.scheme == "tcp":
                raise LinkTimeoutError(f"no vehicle at {url}: {reason}") from None
            raise InputError(f"cannot open {url}: {reason}") from None
        # pymavlink prints and reconnects when a TCP peer goes away; we end the command.
        self.conn.handle_disconnect = self.conn.handle_eof = self._closed_by_vehicle
        self._write = self.conn.write
        self.conn.write = self._checked_write
        if signing_key is not None:
            self.conn.setup_signing(signing_key, sign_outgoing=True)
        self._last_heartbeat = 0.0
        self.texts: deque[str] = deque(maxlen=KEPT_TEXTS)  # vehicle's warnings, oldest first

    @property
    def mav(self) -> Any:
        """The pymavlink encoder: ``link.mav.mission_count_send(...)`` etc."""
        return self.conn.mav

    def wait_vehicle(self) -> str:
        """Wait for a booted autopilot; return "ardupilot", "px4" or "generic".

        The first autopilot ``HEARTBEAT`` names the vehicle. While its ``system_status``
        is ``MAV_STATE_BOOT`` its mission store is not ready (ArduPilot then refuses any
        upload with ``MAV_MISSION_NO_SPACE``, "Only 0 items are supported"), so the
        wait goes on until it reports another state.
        """
        wait = min(VEHICLE_WAIT, self.deadline.remaining())
        end = time.monotonic() + wait
        while True:
            msg = self.recv({"HEARTBEAT"}, end - time.monotonic(), any_source=True)
            if msg is None:
                if self.target_system:
                    raise LinkTimeoutError(
                        f"vehicle on {self.url} still booting after {wait:.3g} s"
                        " (HEARTBEAT system_status MAV_STATE_BOOT)"
                    )
                raise LinkTimeoutError(
                    f"no vehicle: no autopilot heartbeat on {self.url} within {wait:.3g} s"
                )
            if self.target_system and not self._from_vehicle(msg):
                continue
            if msg.type != mavlink.MAV_TYPE_GCS and msg.autopilot != mavlink.MAV_AUTOPILOT_INVALID:
                self.target_system = msg.get_srcSystem()
                self.target_component = msg.get_srcComponent()
                self.autopilot = autopilot_from_heartbeat(msg.autopilot)
                if msg.system_status != mavlink.MAV_STATE_BOOT:
                    return self.autopilot

    def recv(self, types: set[str], timeout: float, any_source: bool = False) -> Any | None:
        """The next message of one of ``types`` from the vehicle, or ``None`` after ``timeout``.

        Never waits past the deadline. Sends our GCS heartbeat every second meanwhile,
        which also tells a ``udpin`` vehicle where we are. The vehicle's ``STATUSTEXT``
        warnings met on the way are kept in :attr:`texts` (they say why it refuses).
        """
        end = time.monotonic() + min(timeout, self.deadline.remaining())
        wanted = [*types, "STATUSTEXT"]
        while True:
            self._heartbeat_if_due()
            left = end - time.monotonic()
            if left <= 0:
                return None
            try:
                msg = self.conn.recv_match(
                    type=wanted, blocking=True, timeout=min(left, POLL_SLICE)
                )
            except OSError as err:
                self._closed_by_vehicle(err)
            if msg is None:
                continue
            if msg.get_type() == "STATUSTEXT" and "STATUSTEXT" not in types:
                if self._from_vehicle(msg) and msg.severity <= mavlink.MAV_SEVERITY_WARNING:
                    self.texts.append(msg.text)
                continue
            if any_source or self._from_vehicle(msg):
                return msg

    def _from_vehicle(self, msg: Any) -> bool:
        return (msg.get_srcSystem() == self.target_system
                and msg.get_srcComponent() == self.target_component)

    def _heartbeat_if_due(self) -> None:
        now = time.monotonic()
        if now - self._last_heartbeat >= HEARTBEAT_PERIOD:
            self._last_heartbeat = now
            self.conn.mav.heartbeat_send(
                mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0
            )

    def _checked_write(self, buf: bytes) -> None:
        try:
            self._write(buf)
        except OSError as err:
            self._closed_by_vehicle(err)

    def _closed_by_vehicle(self, err: OSError | None = None) -> NoReturn:
        reason = (err.strerror or str(err)) if err is not None else "connection closed"
        raise LinkTimeoutError(f"link lost: {self.url}: {reason}")

    def close(self) -> None:
        self.conn.close()
