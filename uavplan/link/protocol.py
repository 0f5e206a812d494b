"""The MAVLink mission protocol, ground side: upload, download and clear.

Follows https://mavlink.io/en/services/mission.html for each ``mission_type``
(mission, fence, rally). Timeouts and retries are the spec's: 1.5 s for the first
answer of a transfer (resent at most 5 times), 250 ms per item on download (at most 5
re-requests); on upload the vehicle drives the re-requests, so two silent 1.5 s
periods mean it gave up. A transfer that fails is cancelled with
``MISSION_ACK(MAV_MISSION_OPERATION_CANCELLED)`` so the vehicle does not wait for it.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager, suppress
from typing import Any

from ..core.errors import LinkTimeoutError, VehicleRejectedError
from ..mission.item import (
    MAV_MISSION_TYPE_FENCE,
    MAV_MISSION_TYPE_MISSION,
    MAV_MISSION_TYPE_RALLY,
    MissionItem,
)
from .connection import MavlinkLink, mavlink

STEP_TIMEOUT = 1.5  # s: waiting for MISSION_COUNT, the first request or an ACK
ITEM_TIMEOUT = 0.25  # s: waiting for the next item or request
MAX_RETRIES = 5
SILENT_VEHICLE_RETRIES = 2  # upload: a vehicle re-requests by itself; silence this long = gone
REASON_WAIT = 0.5  # s: after a refusal, for the STATUSTEXT that says why (ArduPilot sends it next)
PROBE_AFTER = 2  # download: unanswered retries of an item before stepping back
MAX_PROBES = 6  # download: steps back (1, 2, 4 … 32 items) before giving up

KIND = {
    MAV_MISSION_TYPE_MISSION: "mission",
    MAV_MISSION_TYPE_FENCE: "fence",
    MAV_MISSION_TYPE_RALLY: "rally",
}

Progress = Callable[[int, int], None]


class AckLostError(LinkTimeoutError):
    """Every item was sent but the final ``MISSION_ACK`` never came: read back to know."""


def result_name(result: int) -> str:
    """``MAV_MISSION_RESULT`` value → its name, e.g. 5 → ``MAV_MISSION_INVALID_PARAM1``."""
    entry = mavlink.enums["MAV_MISSION_RESULT"].get(result)
    return entry.name if entry is not None else f"MAV_MISSION_RESULT {result}"


class MissionProtocol:
    """Mission transfers with the vehicle behind ``link`` (after ``wait_vehicle``)."""

    def __init__(self, link: MavlinkLink) -> None:
        self.link = link

    @property
    def autopilot(self) -> str:
        """The vehicle's autopilot family, from its HEARTBEAT."""
        return self.link.autopilot

    def close(self) -> None:
        self.link.close()

    # ---- upload -------------------------------------------------------------------

    def upload(
        self, items: list[MissionItem], mission_type: int, first_index: int = 0,
        progress: Progress | None = None, copies: int = 1,
    ) -> None:
        """Send ``items`` (wire numbering, seq 0..n-1) as the vehicle's ``mission_type`` list.

        Answers every ``MISSION_REQUEST_INT`` and legacy ``MISSION_REQUEST`` with
        ``MISSION_ITEM_INT``, in whatever order and as often as the vehicle asks.
        ``first_index`` is the wire seq of the file's item 0 (1 on ArduPilot, where
        seq 0 is home), used only to name items in errors. ``copies`` > 1 answers each
        request with that many copies of the item, for lossy links to vehicles that
        give up after a few re-requests; a ``MAV_MISSION_INVALID_SEQUENCE`` NACK (what
        some vehicles say to a duplicate) does not end the transfer.
        Raises :class:`VehicleRejectedError` on a NACK, :class:`LinkTimeoutError` when
        the vehicle falls silent, :class:`AckLostError` if only the final ACK is missing.
        """
        with self._cancelled_on_failure(mission_type):
            self._upload(items, mission_type, first_index, progress, copies)

    def _upload(self, items: list[MissionItem], mission_type: int, first_index: int,
                progress: Progress | None, copies: int) -> None:
        kind = KIND[mission_type]
        count = len(items)
        link = self.link
        link.texts.clear()
        self._send_count(count, mission_type)
        last_seq: int | None = None
        highest = -1
        retries = 0
        while True:
            msg = link.recv({"MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"}, STEP_TIMEOUT)
            if msg is None:
                retries += 1
                if retries > SILENT_VEHICLE_RETRIES or link.deadline.expired():
                    if link.deadline.expired():
                        raise LinkTimeoutError(self._out_of_time(kind))
                    if highest == count - 1:
                        raise AckLostError(
                            f"link timeout: the vehicle did not acknowledge the {kind} upload"
                        )
                    raise LinkTimeoutError(self._silence(kind, last_seq, count, first_index))
                if last_seq is None:
                    self._send_count(count, mission_type)
                else:
                    self._send_item(items[last_seq])
                continue
            if getattr(msg, "mission_type", mission_type) != mission_type:
                continue
            if msg.get_type() == "MISSION_ACK":
                if msg.type == mavlink.MAV_MISSION_ACCEPTED:
                    if highest == count - 1:
                        return
                    continue  # a stale ACK from an earlier transfer
                if msg.type == mavlink.MAV_MISSION_INVALID_SEQUENCE:
                    continue  # a duplicate or late item; the vehicle asks again
                raise VehicleRejectedError(
                    self._nack(kind, msg.type, last_seq, count, first_index) + self._reason()
                )
            if not 0 <= msg.seq < count:
                continue
            for _copy in range(copies):
                self._send_item(items[msg.seq])
            last_seq = msg.seq
            retries = 0
            if msg.seq > highest:
                highest = msg.seq
                if progress is not None:
                    progress(highest + 1, count)

    def _send_count(self, count: int, mission_type: int) -> None:
        link = self.link
        link.mav.mission_count_send(
            link.target_system, link.target_component, count, mission_type
        )

    def _send_item(self, item: MissionItem) -> None:
        link = self.link
        link.mav.mission_item_int_send(
            link.target_system, link.target_component, item.seq, item.frame, item.command,
            item.current, item.autocontinue, item.param1, item.param2, item.param3,
            item.param4, item.x, item.y, item.z, item.mission_type,
        )

    # ---- download -----------------------------------------------------------------

    def download(self, mission_type: int, progress: Progress | None = None) -> list[MissionItem]:
        """The vehicle's ``mission_type`` list, wire numbering (seq 0..n-1).

        Requests items in sequence, keeps duplicates and out-of-order items it gets,
        and always ends with ``MISSION_ACK`` (also for a count of 0). When the vehicle
        ignores an item's request twice, earlier items are requested (1, 2, 4 … back):
        a vehicle whose transfer state went back — MissionRawServer does after a late
        duplicate request — answers those, and the download walks on from there.
        """
        with self._cancelled_on_failure(mission_type):
            return self._download(mission_type, progress)

    def _download(self, mission_type: int, progress: Progress | None) -> list[MissionItem]:
        kind = KIND[mission_type]
        count = self._request_count(mission_type, kind)
        received: dict[int, MissionItem] = {}
        cursor = 0  # the item requested now; advances when the vehicle answers it
        asked = cursor
        retries = probes = 0
        if count:
            self._request_item(cursor, mission_type)
        while len(received) < count:
            msg = self.link.recv({"MISSION_ITEM_INT", "MISSION_ACK"}, ITEM_TIMEOUT)
            if msg is None:
                retries += 1
                if retries > PROBE_AFTER:
                    probes += 1
                    asked = max(0, cursor - 2 ** (probes - 1))
                if self.link.deadline.expired() or probes > MAX_PROBES or (probes and cursor == 0):
                    if self.link.deadline.expired():
                        raise LinkTimeoutError(self._out_of_time(kind))
                    raise LinkTimeoutError(
                        f"link timeout: {kind} item {cursor} of {count} did not arrive"
                        f" after {retries} requests"
                    )
                self._request_item(asked, mission_type)
                continue
            if msg.mission_type != mission_type:
                continue
            if msg.get_type() == "MISSION_ACK":
                if msg.type == mavlink.MAV_MISSION_ACCEPTED:
                    continue
                if probes:
                    continue  # an answer to a probe, not to the download
                raise VehicleRejectedError(
                    f"vehicle refused to send {kind} item {cursor}: {result_name(msg.type)}"
                )
            if 0 <= msg.seq < count and msg.seq not in received:
                received[msg.seq] = MissionItem.from_attributes(msg)
                if progress is not None:
                    progress(len(received), count)
            if msg.seq == asked and len(received) < count:
                cursor = asked = msg.seq + 1
                retries = probes = 0
                self._request_item(cursor, mission_type)
        self._ack(mission_type, mavlink.MAV_MISSION_ACCEPTED)
        return [received[seq] for seq in range(count)]

    def _request_count(self, mission_type: int, kind: str) -> int:
        link = self.link
        msg = self._ask(
            lambda: link.mav.mission_request_list_send(
                link.target_system, link.target_component, mission_type),
            {"MISSION_COUNT", "MISSION_ACK"}, mission_type,
            stale=_late_ack,
        )
        if msg is None:
            raise LinkTimeoutError(f"link timeout: the vehicle did not send its {kind} count")
        if msg.get_type() == "MISSION_COUNT":
            return msg.count
        raise VehicleRejectedError(
            f"vehicle refused to send its {kind} list: {result_name(msg.type)}"
        )

    def _request_item(self, seq: int, mission_type: int) -> None:
        link = self.link
        link.mav.mission_request_int_send(
            link.target_system, link.target_component, seq, mission_type
        )

    # ---- clear --------------------------------------------------------------------

    def clear(self, mission_type: int) -> None:
        """Delete the vehicle's ``mission_type`` list (``MISSION_CLEAR_ALL``)."""
        kind = KIND[mission_type]
        link = self.link
        msg = self._ask(
            lambda: link.mav.mission_clear_all_send(
                link.target_system, link.target_component, mission_type),
            {"MISSION_ACK"}, mission_type,
        )
        if msg is None:
            raise LinkTimeoutError(
                f"link timeout: the vehicle did not confirm clearing its {kind}")
        if msg.type != mavlink.MAV_MISSION_ACCEPTED:
            raise VehicleRejectedError(
                f"vehicle refused to clear its {kind} list: {result_name(msg.type)}"
            )

    # ---- shared -------------------------------------------------------------------

    def _ask(self, send: Callable[[], None], wanted: set[str], mission_type: int,
             stale: Callable[[Any], bool] = lambda _msg: False) -> Any:
        """Send, then wait STEP_TIMEOUT for a ``wanted`` reply of ``mission_type``; resend
        up to MAX_RETRIES times. The reply, or None when the vehicle stayed silent.
        Replies ``stale`` says belong to an earlier exchange (a late ACK) are skipped."""
        for _attempt in range(MAX_RETRIES + 1):
            send()
            msg = self.link.recv(wanted, STEP_TIMEOUT)
            while msg is not None and (msg.mission_type != mission_type or stale(msg)):
                msg = self.link.recv(wanted, STEP_TIMEOUT)
            if msg is not None:
                return msg
            if self.link.deadline.expired():
                return None
        return None

    def _ack(self, mission_type: int, result: int) -> None:
        link = self.link
        link.mav.mission_ack_send(
            link.target_system, link.target_component, result, mission_type
        )

    def _cancel(self, mission_type: int) -> None:
        self._ack(mission_type, mavlink.MAV_MISSION_OPERATION_CANCELLED)

    @contextmanager
    def _cancelled_on_failure(self, mission_type: int) -> Iterator[None]:
        """Cancel the transfer if it ends in any exception, Ctrl-C included."""
        try:
            yield
        except BaseException:
            with suppress(OSError):
                self._cancel(mission_type)
            raise

    def _reason(self) -> str:
        """The vehicle's own words for a refusal, e.g. ' (vehicle: "Fence exceeds storage
        size")': its warnings since the transfer began, or the first within REASON_WAIT."""
        link = self.link
        if not link.texts:
            end = time.monotonic() + min(REASON_WAIT, link.deadline.remaining())
            while not link.texts and time.monotonic() < end:
                msg = link.recv({"STATUSTEXT"}, end - time.monotonic())
                if msg is not None and msg.severity <= mavlink.MAV_SEVERITY_WARNING:
                    link.texts.append(msg.text)
        said = "; ".join(dict.fromkeys(link.texts))
        return f' (vehicle: "{said}")' if said else ""

    def _out_of_time(self, kind: str) -> str:
        return (f"link timeout: gave up after {self.link.deadline.seconds:g} s"
                f" (--timeout) during the {kind} transfer")

    @staticmethod
    def _silence(kind: str, last_seq: int | None, count: int, first_index: int) -> str:
        if last_seq is None:
            return f"link timeout: the vehicle never requested {kind} items ({count} to send)"
        return (
            f"link timeout: the vehicle stopped requesting {kind} items after"
            f" {_name(kind, last_seq, first_index)} of {count - first_index}"
        )

    @staticmethod
    def _nack(kind: str, result: int, last_seq: int | None, count: int, first_index: int) -> str:
        if last_seq is None:
            where = f"the {kind} ({count - first_index} items)"
        else:
            where = _name(kind, last_seq, first_index)
        return f"vehicle rejected {where}: {result_name(result)}"


def _late_ack(msg: Any) -> bool:
    """An ACCEPTED ``MISSION_ACK`` answers an earlier transfer or clear, not a request."""
    return msg.get_type() == "MISSION_ACK" and msg.type == mavlink.MAV_MISSION_ACCEPTED


def _name(kind: str, seq: int, first_index: int) -> str:
    """How an error names the item at wire ``seq``: "mission item 3", "home item (seq 0)"."""
    if seq < first_index:
        return f"home item (seq {seq})"
    return f"{kind} item {seq - first_index}"

