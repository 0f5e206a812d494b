"""The MAVLink mission protocol, ground side: upload, download and clear.

Follows https://mavlink.io/en/services/mission.html for each ``mission_type``
(mission, fence, rally), made to finish over a lossy link and a busy machine:

* Every wait follows the link's measured round trip (:mod:`uavplan.link.roundtrip`):
  the spec's 1.5 s until the first answer, then smoothed RTT + 4 deviations, at least
  0.1 s, doubling per retry up to 4 times that (and 1.5 s). On upload a request that
  comes later than the vehicle asks again by itself (:data:`REREQUEST`) is not timed.
* A message left unanswered is resent, up to :data:`RETRIES` times (the spec's 5 lose
  one transfer in ~50 at 20 % loss each way; 10 lose one in ~10⁵). On upload the
  vehicle drives: a silent vehicle gets the last item again, and the one after it
  (a vehicle takes an item only at the seq it waits for and ignores any other, so the
  spare costs nothing and stands in for a lost request); a vehicle silent for
  :data:`SILENCE` has given up, in either direction (PX4 drops a transfer that heard
  nothing for 5 s of its own clock, 1.25 s at SIH speed factor 4, and then ignores
  requests without a word).
* ArduPilot takes an item whenever it is the one it waits for, and answers every
  request: an upload sends :data:`WINDOW` items ahead of its requests, a download asks
  for that many at once (600 items: one round trip per window, not per item).
* A transfer the vehicle aborts (``MAV_MISSION_ERROR``, ``MAV_MISSION_OPERATION_CANCELLED``,
  or its own timeout: it falls silent) is started again from ``MISSION_COUNT`` /
  ``MISSION_REQUEST_LIST``, up to :data:`RESTARTS` times; any other NACK is the
  vehicle's judgement and ends the transfer. Everything stays within the deadline.
* PX4 (v1.16 ``MavlinkMissionManager``) answers a download's requests only in sequence
  (the next item or the one before; any other ends the transfer with
  ``MAV_MISSION_ERROR``, and it is idle at once), starts a download again at item 0
  with a fresh ``MISSION_COUNT`` when a repeated ``MISSION_REQUEST_LIST`` reaches it
  (the request then on its way is refused), and stays in a finished download until a
  ``MISSION_ACK`` reaches it, answering a ``MISSION_COUNT`` for any list meanwhile with
  ``MAV_MISSION_ERROR`` naming the download's type. A download restarts on such a
  count, after one round-trip timeout (not the 8 an ArduPilot busy receiving a list
  needs); an upload refused that way cancels the other transfer and counts again.
* A transfer that fails is cancelled with ``MISSION_ACK(MAV_MISSION_OPERATION_CANCELLED)``
  so the vehicle does not wait for it.

:attr:`MissionProtocol.stats` counts messages sent, resends and restarts.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager, suppress
from dataclasses import dataclass
from typing import Any

from ..core.errors import LinkTimeoutError, VehicleRejectedError
from ..mission.item import (
    MAV_MISSION_TYPE_FENCE,
    MAV_MISSION_TYPE_MISSION,
    MAV_MISSION_TYPE_RALLY,
    MissionItem,
)
from .connection import MavlinkLink, mavlink
from .roundtrip import CEILING, RoundTrip

RETRIES = 10  # resends of one unanswered message
ACK_RETRIES = 3  # upload: resends of the last item while only the final ACK is missing
RESTARTS = 4  # whole transfers started again after the vehicle aborted one
SILENT_RESTARTS = 1  # upload: ... of which after the vehicle fell silent
SILENCE = 3.0  # s: a vehicle silent this long has given up the transfer (or the link is gone)
ABORT_RTOS = 8  # after an abort: RTOs (at least 0.8 s) to wait for a request (upload),
# or for a vehicle busy receiving a list to finish it (download, MAV_MISSION_DENIED)
FINAL_ACK_COPIES = 3  # download: the closing ACK, sent 3 times (0.8 % all lost at 20 %)
WINDOW = 16  # ArduPilot: items asked for (download) or sent ahead (upload) at once
REORDERED = 3  # download: answers to later requests that overtake a missing item: lost
# s: a vehicle asks again by itself this long after a request it got no answer to (PX4
# v1.16 0.25 s of its clock, ArduPilot 1 s, MissionRawServer 0.5 s); a request later than
# that may answer nothing we sent and is not timed (Karn's rule)
REREQUEST = {"px4": 0.25, "ardupilot": 1.0}
REASON_WAIT = 0.5  # s: after a refusal, for the STATUSTEXT that says why (ArduPilot sends it next)
# What a vehicle says when it abandons a transfer, or is busy with one (ArduPilot denies
# while receiving, e.g. a list a duplicated MISSION_COUNT started again): start again.
ABORTS = {mavlink.MAV_MISSION_ERROR, mavlink.MAV_MISSION_OPERATION_CANCELLED,
          mavlink.MAV_MISSION_DENIED}
LATE_ACKS = {mavlink.MAV_MISSION_ACCEPTED, mavlink.MAV_MISSION_INVALID_SEQUENCE}
REQUEST_TYPES = {"MISSION_REQUEST_INT", "MISSION_REQUEST"}
REQUESTS = REQUEST_TYPES | {"MISSION_ACK"}

KIND = {
    MAV_MISSION_TYPE_MISSION: "mission",
    MAV_MISSION_TYPE_FENCE: "fence",
    MAV_MISSION_TYPE_RALLY: "rally",
}

Progress = Callable[[int, int], None]


class AckLostError(LinkTimeoutError):
    """Every item was sent but the final ``MISSION_ACK`` never came: read back to know."""


class EndRejectedError(AckLostError):
    """``MAV_MISSION_ERROR`` after the last item: a refusal of the list, unless the
    read-back shows the vehicle holds it (then it answered a resent item)."""


class _Ahead:
    """When each item of an upload went out (on request, or ahead of the vehicle's
    requests), and how many to send ahead now: the vehicle drops every item after one
    that was lost, so the width starts at 1, grows by one with each new request and
    falls back to 1 when a lost item is asked for again (go-back-N, TCP's additive
    increase: a clean link soon runs :data:`WINDOW` wide, a lossy one stays narrow)."""

    def __init__(self) -> None:
        self.sent: dict[int, float] = {}  # seq -> when last sent (monotonic s)
        self.once: dict[int, float] = {}  # ... of those sent only once; -1: the count
        self.requested: set[int] = set()  # seqs the vehicle asked for
        self.width = 1

    def reset(self, count_sent_at: float) -> None:
        """A transfer (re)started with a ``MISSION_COUNT`` sent at ``count_sent_at``."""
        self.sent.clear()
        self.requested.clear()
        self.once = {-1: count_sent_at}
        self.width = 1

    def requested_now(self, seq: int, limit: int) -> float | None:
        """The vehicle asks for ``seq``: adapt the width (at most ``limit``; asked for
        again, the item was lost); the round trip (s) of item ``seq - 1`` (or the count)
        this first request answers, if that was sent once."""
        self.width = 1 if seq in self.requested else min(limit, self.width + 1)
        return self.answered(seq)

    def note_sent(self, seq: int, at: float, again: bool) -> None:
        self.sent[seq] = at
        if again:
            self.once.pop(seq, None)
        else:
            self.once[seq] = at

    def answered(self, seq: int) -> float | None:
        """A request for ``seq`` came: the round trip (s) of item ``seq - 1`` (or the
        count) it answers, if this is its first request and that was sent once."""
        first = seq not in self.requested
        self.requested.add(seq)
        sent = self.once.get(seq - 1)
        return time.monotonic() - sent if first and sent is not None else None


class _Aborted(Exception):
    """The vehicle abandoned a download: ``why`` is the error to raise if no restart is
    left; ``busy``: it is busy with another transfer (wait longer before asking again)."""

    def __init__(self, why: LinkTimeoutError | VehicleRejectedError, busy: bool = False) -> None:
        super().__init__(str(why))
        self.why = why
        self.busy = busy


@dataclass
class LinkStats:
    """What the transfers on one link cost: messages sent, resends, restarts."""

    sent: int = 0
    resent: int = 0
    restarts: int = 0


def result_name(result: int) -> str:
    """``MAV_MISSION_RESULT`` value → its name, e.g. 5 → ``MAV_MISSION_INVALID_PARAM1``."""
    entry = mavlink.enums["MAV_MISSION_RESULT"].get(result)
    return entry.name if entry is not None else f"MAV_MISSION_RESULT {result}"


class MissionProtocol:
    """Mission transfers with the vehicle behind ``link`` (after ``wait_vehicle``)."""

    def __init__(self, link: MavlinkLink) -> None:
        self.link = link
        self.rtt = RoundTrip()
        self.stats = LinkStats()
        self.served: dict[int, list[MissionItem]] = {}  # lists uploaded, per mission type
        self.fallbacks: list[str] = []  # --via mavsdk: what MAVSDK failed at, so this took over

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
        request with that many copies of the item. A ``MAV_MISSION_INVALID_SEQUENCE``
        NACK (what vehicles say to a duplicate) does not end the transfer; an abort
        starts it again (see the module docstring).
        Raises :class:`VehicleRejectedError` on a NACK, :class:`LinkTimeoutError` when
        the vehicle falls silent, :class:`AckLostError` if only the final ACK is missing.
        """
        self.served.pop(mission_type, None)
        with self._cancelled_on_failure(mission_type):
            try:
                self._upload(items, mission_type, first_index, progress, copies)
            except AckLostError:
                self.served[mission_type] = items
                raise
        self.served[mission_type] = items

    def _upload(self, items: list[MissionItem], mission_type: int, first_index: int,
                progress: Progress | None, copies: int) -> None:
        kind = KIND[mission_type]
        count = len(items)
        link = self.link
        link.texts.clear()
        restarts = silent_restarts = 0
        shown = 0
        abort: int | None = None  # the result of an abort not yet followed by a request
        last_seq: int | None = None  # the item last sent on request
        highest = -1  # the highest item requested
        sent_last = False  # whether the last item went out (on request or as a spare)
        retry = 0
        # ArduPilot takes any item at the seq it waits for: send WINDOW ahead of its request
        window = WINDOW if self.autopilot == "ardupilot" else 1
        rerequest = REREQUEST.get(self.autopilot, REREQUEST["px4"])
        ahead = _Ahead()
        sent_at = heard_at = self._send_count(count, mission_type)
        ahead.reset(sent_at)
        released = False  # whether another list's transfer holding the vehicle was cancelled
        while True:
            wait = self._abort_wait() if abort is not None else self.rtt.timeout(retry)
            msg = self._recv(REQUESTS, wait, mission_type)
            if msg is None:
                if link.deadline.expired():
                    raise LinkTimeoutError(self._out_of_time(kind))
                retry += 1
                silent = time.monotonic() - heard_at > SILENCE
                # only the final ACK is missing once the vehicle asked for the last item
                # (or, one at a time, the last went out as a spare); sent ahead, it may
                # still wait for an earlier one
                if sent_last and abort is None and (window == 1 or highest == count - 1):
                    if retry > ACK_RETRIES:
                        raise AckLostError(
                            f"link timeout: the vehicle did not acknowledge the {kind} upload")
                    sent_at = self._resend(items[highest])  # PX4 acknowledges it again
                    continue
                if abort is None and not silent:
                    if last_seq is None:
                        sent_at = self._send_count(count, mission_type, resend=True)
                        ahead.once.pop(-1, None)
                    else:  # the item was lost, or the request for the next one: send
                        # it again, and the next one as a spare
                        sent_at = self._push(items, last_seq, 2, copies, ahead, again=True)
                        sent_last = sent_last or count - 1 in ahead.sent
                        ahead.width = 1
                    continue
                # The vehicle aborted, or fell silent long enough to have given up.
                restarts += 1
                silent_restarts += abort is None
                if restarts > RESTARTS or silent_restarts > SILENT_RESTARTS:
                    if abort is not None:
                        raise VehicleRejectedError(
                            self._nack(kind, abort, last_seq, count, first_index)
                            + self._reason())
                    raise LinkTimeoutError(self._silence(kind, last_seq, count, first_index))
                self.stats.restarts += 1
                abort, last_seq, highest, sent_last, retry = None, None, -1, False, 0
                released = False
                sent_at = heard_at = self._send_count(count, mission_type)
                ahead.reset(sent_at)
                continue
            other = getattr(msg, "mission_type", mission_type)
            if other != mission_type:
                if (not released and last_seq is None and other in KIND
                        and msg.get_type() == "MISSION_ACK" and msg.type in ABORTS):
                    # PX4 held by another list's transfer (a download whose last ACK was
                    # lost) refuses the count naming that list: end it, count again
                    released = True
                    self._cancel(other)
                    sent_at = self._send_count(count, mission_type, resend=True)
                    ahead.once.pop(-1, None)
                continue
            heard_at = time.monotonic()
            if msg.get_type() == "MISSION_ACK":
                result = msg.type
                if result == mavlink.MAV_MISSION_ACCEPTED:
                    if sent_last:
                        return  # (the read-back proves it)
                    continue  # a stale ACK from an earlier transfer
                if result == mavlink.MAV_MISSION_INVALID_SEQUENCE:
                    continue  # a duplicate or late item; the vehicle asks again
                if result not in ABORTS:
                    raise VehicleRejectedError(
                        self._nack(kind, result, last_seq, count, first_index) + self._reason())
                if sent_last and result == mavlink.MAV_MISSION_ERROR:
                    # the vehicle's verdict on the whole list (ArduPilot: "Fence exceeds
                    # storage size"), or its answer to an item sent again after it was done
                    raise EndRejectedError(
                        self._nack(kind, result, count - 1, count, first_index)
                        + self._reason())
                abort, retry = result, 0  # wait a while: does the vehicle still ask?
                continue
            if not 0 <= msg.seq < count:
                continue
            seq = msg.seq
            if window == 1:
                expected = 0 if last_seq is None else last_seq + 1
                took = time.monotonic() - sent_at
                if retry == 0 and seq == expected and took < rerequest:
                    self.rtt.sample(took)  # answers our last send, sent once
                for _copy in range(copies):
                    sent_at = self._send_item(items[seq])
                ahead.note_sent(seq, sent_at, again=seq in ahead.sent)
            else:
                repeat = seq in ahead.requested
                took = ahead.requested_now(seq, window)
                if took is not None and took < rerequest:
                    self.rtt.sample(took)
                sent_at = self._push(items, seq, ahead.width, copies, ahead, again=repeat)
            last_seq, abort, retry = seq, None, 0
            highest = max(highest, seq)
            sent_last = sent_last or seq == count - 1 or count - 1 in ahead.sent
            if progress is not None and highest + 1 > shown:
                shown = highest + 1
                progress(shown, count)

    def _push(self, items: list[MissionItem], seq: int, width: int, copies: int,
              ahead: _Ahead, again: bool = False) -> float:
        """The vehicle asked for ``seq`` (``again``: asked before, or silent): send items
        ``seq`` .. ``seq + width - 1`` that it cannot have, the last send time. An item
        sent after the one before it went out last is on its way, in order (its request
        an echo of that earlier item); any other, and all when ``again``, goes out."""
        last = time.monotonic()
        for at in range(seq, min(len(items), seq + width)):
            when = ahead.sent.get(at)
            if not again and when is not None and when > ahead.sent.get(at - 1, -1.0):
                continue
            for _copy in range(copies):
                last = self._send_item(items[at], resend=when is not None)
            ahead.note_sent(at, last, again=when is not None)
            again = False  # the rest follow the one just sent
        return last

    def _send_count(self, count: int, mission_type: int, resend: bool = False) -> float:
        link = self.link
        link.mav.mission_count_send(
            link.target_system, link.target_component, count, mission_type
        )
        return self._count_sent(resend)

    def _send_item(self, item: MissionItem, resend: bool = False) -> float:
        link = self.link
        link.mav.mission_item_int_send(
            link.target_system, link.target_component, item.seq, item.frame, item.command,
            item.current, item.autocontinue, item.param1, item.param2, item.param3,
            item.param4, item.x, item.y, item.z, item.mission_type,
        )
        return self._count_sent(resend)

    def _resend(self, item: MissionItem) -> float:
        return self._send_item(item, resend=True)

    def _count_sent(self, resend: bool) -> float:
        """Count one message sent; its send time (monotonic s)."""
        self.stats.sent += 1
        self.stats.resent += resend
        return time.monotonic()

    # ---- download -----------------------------------------------------------------

    def download(self, mission_type: int, progress: Progress | None = None) -> list[MissionItem]:
        """The vehicle's ``mission_type`` list, wire numbering (seq 0..n-1).

        Requests the items in sequence, each until it arrives: on ArduPilot (which answers
        every ``MISSION_REQUEST_INT``, whatever it asks for) :data:`WINDOW` at a time, an
        item missing behind one that arrived asked for again at once; elsewhere one at a
        time (PX4 answers nothing else). Keeps duplicates and late items it gets, and
        always ends with ``MISSION_ACK`` (also for a count of 0). A download the vehicle
        abandons (an error ACK, an item it stops answering, or, one at a time, a fresh
        count after items arrived: it started again at item 0) is started again from the
        count, keeping nothing from before, up to :data:`RESTARTS` times.
        """
        with self._cancelled_on_failure(mission_type):
            for restart in range(RESTARTS + 1):
                try:
                    return self._download(mission_type, progress)
                except _Aborted as aborted:
                    if restart == RESTARTS or self.link.deadline.expired():
                        raise aborted.why from None
                    self.stats.restarts += 1
                    # late answers drain meanwhile, stray requests are served
                    self._recv(set(), self._abort_wait() if aborted.busy else self.rtt.timeout())
        raise AssertionError("unreachable: the last restart returns or raises")

    def _download(self, mission_type: int, progress: Progress | None) -> list[MissionItem]:
        kind = KIND[mission_type]
        count = self._request_count(mission_type, kind)
        window = WINDOW if self.autopilot == "ardupilot" else 1
        received: dict[int, MissionItem] = {}
        asked: dict[int, float] = {}  # seq -> when last requested (monotonic s)
        resent: set[int] = set()  # requested more than once: not timed (Karn)
        passed: dict[int, int] = {}  # seq -> answers to later requests since it was asked
        cursor = 0  # the lowest item not yet received
        retry = 0
        heard_at = time.monotonic()  # the vehicle's last answer in this transfer

        def ask(seq: int, again: bool = False) -> None:
            asked[seq] = self._request_item(seq, mission_type, resend=again)
            passed.pop(seq, None)
            if again:
                resent.add(seq)

        def top_up() -> None:  # request what the window holds and was never asked for
            for seq in range(cursor, min(count, cursor + window)):
                if seq not in received and seq not in asked:
                    ask(seq)

        top_up()
        while len(received) < count:
            msg = self._recv({"MISSION_ITEM_INT", "MISSION_ACK", "MISSION_COUNT"},
                             self.rtt.timeout(retry))
            if msg is None:
                if self.link.deadline.expired():
                    raise LinkTimeoutError(self._out_of_time(kind))
                retry += 1
                # A vehicle silent this long has dropped the transfer (PX4 after its
                # protocol timeout ignores requests without a word): start again.
                if retry > RETRIES or time.monotonic() - heard_at > SILENCE:
                    raise _Aborted(LinkTimeoutError(
                        f"link timeout: {kind} item {cursor} of {count} did not arrive"
                        f" after {retry} requests"))
                for seq in range(cursor, min(count, cursor + window)):
                    if seq not in received:
                        ask(seq, again=True)
                continue
            if msg.mission_type != mission_type:
                continue
            heard_at = time.monotonic()
            if msg.get_type() == "MISSION_COUNT":
                # PX4 started the transfer again at item 0 (a repeated MISSION_REQUEST_LIST
                # reached it) and refuses the request on its way; before any item, the
                # count is a duplicate, and PX4 waits for item 0 either way
                if window == 1 and received:
                    raise _Aborted(LinkTimeoutError(
                        f"link timeout: the vehicle kept starting its {kind} list again"))
                continue
            if msg.get_type() == "MISSION_ACK":
                if _late_ack(msg):
                    continue  # a late answer to an earlier transfer
                why = VehicleRejectedError(
                    f"vehicle refused to send {kind} item {cursor}: {result_name(msg.type)}")
                if msg.type in ABORTS:
                    raise _Aborted(why, busy=msg.type == mavlink.MAV_MISSION_DENIED)
                raise why
            seq = msg.seq
            if not 0 <= seq < count or seq in received:
                continue  # a duplicate, or a late answer to a resent request
            received[seq] = MissionItem.from_attributes(msg)
            if seq not in resent and seq in asked:
                self.rtt.sample(time.monotonic() - asked[seq])
            if progress is not None:
                progress(len(received), count)
            # The vehicle answers in the order asked: an item asked before this one and
            # still missing, passed by REORDERED answers asked after it, was lost (its
            # request or its answer): ask for it again now (TCP's fast retransmit).
            for gap in range(cursor, seq):
                if gap not in received and asked.get(gap, 0.0) <= asked.get(seq, 0.0):
                    passed[gap] = passed.get(gap, 0) + 1
                    if passed[gap] >= REORDERED:
                        passed[gap] = 0
                        ask(gap, again=True)
            while cursor in received:
                cursor += 1
            retry = 0
            top_up()
        self.downloaded(mission_type)
        return [received[seq] for seq in range(count)]

    def downloaded(self, mission_type: int, copies: int = FINAL_ACK_COPIES) -> None:
        """End a download of ``mission_type`` with ``copies`` ``MISSION_ACK(ACCEPTED)``
        (PX4 refuses every other transfer until one reaches it or its 5 s timeout ends)."""
        for _copy in range(copies):
            self._ack(mission_type, mavlink.MAV_MISSION_ACCEPTED)

    def _request_count(self, mission_type: int, kind: str) -> int:
        link = self.link
        msg = self._ask(
            lambda: link.mav.mission_request_list_send(
                link.target_system, link.target_component, mission_type),
            {"MISSION_COUNT", "MISSION_ACK"}, mission_type,
            stale=_late_ack,
        )
        if msg is None:
            if link.deadline.expired():
                raise LinkTimeoutError(self._out_of_time(kind))
            raise LinkTimeoutError(f"link timeout: the vehicle did not send its {kind} count")
        if msg.get_type() == "MISSION_COUNT":
            return msg.count
        why = VehicleRejectedError(
            f"vehicle refused to send its {kind} list: {result_name(msg.type)}")
        if msg.type in ABORTS:
            raise _Aborted(why, busy=msg.type == mavlink.MAV_MISSION_DENIED)
        raise why

    def _request_item(self, seq: int, mission_type: int, resend: bool = False) -> float:
        link = self.link
        link.mav.mission_request_int_send(
            link.target_system, link.target_component, seq, mission_type
        )
        return self._count_sent(resend)

    # ---- clear --------------------------------------------------------------------

    def clear(self, mission_type: int) -> None:
        """Delete the vehicle's ``mission_type`` list (``MISSION_CLEAR_ALL``)."""
        kind = KIND[mission_type]
        link = self.link
        msg = self._ask(
            lambda: link.mav.mission_clear_all_send(
                link.target_system, link.target_component, mission_type),
            {"MISSION_ACK"}, mission_type,
            stale=lambda ack: ack.type == mavlink.MAV_MISSION_INVALID_SEQUENCE,  # see _late_ack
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
        """Send, then wait one round-trip timeout for a ``wanted`` reply of
        ``mission_type``; resend up to RETRIES times. The reply, or None when the
        vehicle stayed silent. Replies ``stale`` says belong to an earlier exchange (a
        late ACK) are skipped."""
        for retry in range(RETRIES + 1):
            send()
            sent_at = self._count_sent(resend=retry > 0)
            end = sent_at + self.rtt.timeout(retry)
            while (left := end - time.monotonic()) > 0 and not self.link.deadline.expired():
                msg = self._recv(wanted, left)
                if msg is None or msg.mission_type != mission_type or stale(msg):
                    continue
                if retry == 0:
                    self.rtt.sample(time.monotonic() - sent_at)
                return msg
            if self.link.deadline.expired():
                return None
        return None

    def _recv(self, types: set[str], timeout: float, uploading: int | None = None) -> Any:
        """The next message of ``types`` within ``timeout`` (s), or None. Meanwhile a
        request for an item of a list uploaded before (not the ``uploading`` one) is
        answered: a duplicated ``MISSION_COUNT`` that reached the vehicle after the
        transfer makes it ask for the whole list again, and it refuses every other
        transfer (ArduPilot ``MAV_MISSION_DENIED``, PX4 ``MAV_MISSION_ERROR``) until
        it has it or times out (ArduPilot 8 s, PX4 5 s)."""
        end = time.monotonic() + timeout
        while (left := end - time.monotonic()) > 0:
            msg = self.link.recv(types | REQUEST_TYPES, left)
            if msg is None:
                return None
            if msg.get_type() in REQUEST_TYPES and msg.mission_type != uploading:
                stray = self.served.get(msg.mission_type, [])
                if 0 <= msg.seq < len(stray):
                    self._send_item(stray[msg.seq])
                continue
            return msg
        return None

    def _abort_wait(self) -> float:
        """How long (s) to wait after an abort: :data:`ABORT_RTOS` round-trip timeouts."""
        return min(CEILING, ABORT_RTOS * self.rtt.timeout())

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
    """A ``MISSION_ACK`` that answers an earlier transfer or clear, not a download's
    request: ACCEPTED, or ``MAV_MISSION_INVALID_SEQUENCE`` (ArduPilot's answer to an
    item sent ahead of its requests that it no longer waited for; never to a request
    within the count)."""
    return msg.get_type() == "MISSION_ACK" and msg.type in LATE_ACKS


def _name(kind: str, seq: int, first_index: int) -> str:
    """How an error names the item at wire ``seq``: "mission item 3", "home item (seq 0)"."""
    if seq < first_index:
        return f"home item (seq {seq})"
    return f"{kind} item {seq - first_index}"

