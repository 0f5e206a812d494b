"""A small vehicle side of the mission protocol on pymavlink, with scripted misbehaviour.

MAVSDK's MissionRawServer is the reference vehicle in these tests; it never NACKs,
never alters what it stores and only sends MISSION_REQUEST_INT, always in order.
This vehicle does the things it cannot: announce itself as ArduPilot or PX4, ask
with legacy MISSION_REQUEST, ask out of order and twice, NACK an item, store an item
differently from what it received, require MAVLink 2 signing. It runs in a thread
on a real UDP socket on 127.0.0.1.
"""

from __future__ import annotations

import os
import threading
import time
from dataclasses import dataclass, field, replace

os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil  # noqa: E402
from sim_vehicle import free_udp_port  # noqa: E402

from uavplan.mission.item import MissionItem  # noqa: E402

mavutil.set_dialect("common")
mavlink = mavutil.mavlink


@dataclass
class Script:
    """What the vehicle does differently from a plain, correct autopilot."""

    autopilot: int = mavlink.MAV_AUTOPILOT_GENERIC
    legacy_requests: bool = False  # ask with MISSION_REQUEST instead of _INT
    shuffled_requests: bool = False  # ask for every item twice, last first
    nack_seq: int | None = None  # NACK this seq with nack_result
    nack_result: int = mavlink.MAV_MISSION_INVALID_PARAM1
    alter_seq: int | None = None  # store this seq with z + 5 m
    alter_times: int | None = None  # ... in that many uploads only (None: always)
    stall_seq: int | None = None  # fall silent instead of requesting this seq
    signing_key: bytes | None = None
    boot_seconds: float = 0.0  # report MAV_STATE_BOOT and refuse uploads this long, as ArduPilot
    # after sending this many items of its first download, drop the transfer and ignore
    # requests silently until the next MISSION_REQUEST_LIST (PX4 after its protocol timeout)
    give_up_after: int | None = None
    # answer MISSION_REQUEST_LIST and the first request first with a late
    # MAV_MISSION_INVALID_SEQUENCE NACK (ArduPilot's answer to an item sent ahead, late)
    late_nack: bool = False
    # after sending this many items of its next download, start it again at item 0 with a
    # fresh MISSION_COUNT (PX4 when a repeated MISSION_REQUEST_LIST reaches it), and from
    # then on, as PX4, refuse a request for any item but the next one (or the one before)
    # with MAV_MISSION_ERROR and drop the transfer; refusal_lost: that NACK is lost
    recount_after: int | None = None
    # after sending this many items of its next download, refuse the next request for a
    # new item with MAV_MISSION_ERROR and drop the transfer (PX4 when a late duplicate of
    # an earlier request reaches it)
    refuse_after: int | None = None
    refusal_lost: bool = False
    # final MISSION_ACKs of downloads that are lost: until one of the download's type
    # arrives (or 3 s pass) the vehicle stays in the finished download and, as PX4,
    # answers a MISSION_COUNT for any list with MAV_MISSION_ERROR naming the download's type
    lost_final_acks: int = 0
    lost_clears: int = 0  # MISSION_CLEAR_ALLs that are lost
    # upload: the first request for each of these seqs is lost (asked again 0.5 s later)
    lost_requests: set[int] = field(default_factory=set)
    requests_seen: list[tuple[str, int]] = field(default_factory=list)


class ScriptedVehicle:
    """System 1, component 1 on ``udpin:127.0.0.1:PORT``; stores lists per mission_type."""

    def __init__(self, script: Script | None = None, device: str | None = None) -> None:
        """``device`` is a pymavlink device (``udpout:…``, ``tcpin:…``); default udpin."""
        self.script = script or Script()
        self.port = free_udp_port()
        self.stored: dict[int, list[MissionItem]] = {0: [], 1: [], 2: []}
        self.received_signed: list[bool] = []
        self.acks_received: list[tuple[int, int]] = []  # (result, mission_type)
        self.ignored_requests: list[int] = []  # seqs asked for outside a download
        self.refused_requests: list[int] = []  # seqs a download refused (MAV_MISSION_ERROR)
        self.busy_refusals: list[int] = []  # mission types of counts refused during a download
        self.clears: list[float] = []  # when each MISSION_CLEAR_ALL arrived (monotonic s)
        self.list_requests: list[float] = []  # when each MISSION_REQUEST_LIST arrived
        self.refused_at: list[float] = []  # when each download refusal was sent
        self._conn = mavutil.mavlink_connection(
            device or f"udpin:127.0.0.1:{self.port}", source_system=1, source_component=1
        )
        self._kind = (device or "udpin").split(":")[0]
        if self.script.signing_key is not None:
            self._conn.setup_signing(self.script.signing_key, sign_outgoing=True)
        self._gcs = (255, 190)  # the ground station's ids: where answers go
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    @property
    def url(self) -> str:
        return f"udpout:127.0.0.1:{self.port}"

    def __enter__(self) -> ScriptedVehicle:
        self._thread.start()
        return self

    def __exit__(self, *_exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=2)
        self._conn.close()

    def _booting(self) -> bool:
        return time.monotonic() < self._booted_at

    def _run(self) -> None:
        last_beat = 0.0
        self._booted_at = time.monotonic() + self.script.boot_seconds
        while not self._stop.is_set():
            if time.monotonic() - last_beat > 0.2 and self._peer_known():
                last_beat = time.monotonic()
                state = mavlink.MAV_STATE_BOOT if self._booting() else mavlink.MAV_STATE_STANDBY
                self._conn.mav.heartbeat_send(
                    mavlink.MAV_TYPE_QUADROTOR, self.script.autopilot, 0, 0, state
                )
            msg = self._conn.recv_match(blocking=True, timeout=0.05)
            if msg is None or msg.get_type() == "BAD_DATA":
                continue
            self.received_signed.append(msg.get_signed())
            self._gcs = (msg.get_srcSystem(), msg.get_srcComponent())
            kind = msg.get_type()
            if kind == "MISSION_COUNT" and self._booting():  # "Only 0 items are supported"
                self._ack(mavlink.MAV_MISSION_NO_SPACE, msg.mission_type)
            elif kind == "MISSION_COUNT":
                self._receive(msg.count, msg.mission_type)
            elif kind == "MISSION_REQUEST_LIST":
                self.list_requests.append(time.monotonic())
                self._send(msg.mission_type)
            elif kind == "MISSION_ACK":
                self.acks_received.append((msg.type, msg.mission_type))
            elif kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
                self.ignored_requests.append(msg.seq)
            elif kind == "MISSION_CLEAR_ALL":
                self.clears.append(time.monotonic())
                if self.script.lost_clears:
                    self.script.lost_clears -= 1
                    continue
                self.stored[msg.mission_type] = []
                self._ack(mavlink.MAV_MISSION_ACCEPTED, msg.mission_type)

    def _peer_known(self) -> bool:
        """A listening vehicle talks once the ground station has; others right away."""
        if self._kind == "udpin":
            return bool(self._conn.clients)
        if self._kind == "tcpin":
            return self._conn.port is not None
        return True

    def _ack(self, result: int, mission_type: int) -> None:
        self._conn.mav.mission_ack_send(*self._gcs, result, mission_type)

    def _request(self, seq: int, mission_type: int) -> None:
        script = self.script
        name = "MISSION_REQUEST" if script.legacy_requests else "MISSION_REQUEST_INT"
        script.requests_seen.append((name, seq))
        if seq in script.lost_requests:
            script.lost_requests.discard(seq)
            return
        if script.legacy_requests:
            self._conn.mav.mission_request_send(*self._gcs, seq, mission_type)
        else:
            self._conn.mav.mission_request_int_send(*self._gcs, seq, mission_type)

    def _receive(self, count: int, mission_type: int) -> None:
        script = self.script
        order = list(range(count))
        if script.shuffled_requests:
            order = [seq for pair in zip(reversed(order), reversed(order), strict=True)
                     for seq in pair]
        items: dict[int, MissionItem] = {}
        for seq in order:
            if seq == script.stall_seq:
                return
            for _retry in range(10):
                self._request(seq, mission_type)
                msg = self._item(seq, 0.5)
                if msg is not None:
                    break
            else:
                return  # the ground station went away: abandon the transfer
            if seq == script.nack_seq:
                self._ack(script.nack_result, mission_type)
                return
            item = MissionItem.from_attributes(msg)
            if seq == script.alter_seq and script.alter_times != 0:
                item = replace(item, z=item.z + 5.0)
            items[seq] = item
        self.stored[mission_type] = [items[seq] for seq in range(count)]
        if script.alter_times and script.alter_seq in items:
            script.alter_times -= 1
        self._ack(mavlink.MAV_MISSION_ACCEPTED, mission_type)

    def _item(self, seq: int, timeout: float):
        """The MISSION_ITEM_INT for ``seq`` within ``timeout`` s; items at other seqs
        (sent ahead, or again) are passed over, as autopilots do."""
        end = time.monotonic() + timeout
        while (left := end - time.monotonic()) > 0:
            msg = self._conn.recv_match(type="MISSION_ITEM_INT", blocking=True, timeout=left)
            if msg is not None and msg.seq == seq:
                return msg
        return None

    def _send(self, mission_type: int) -> None:
        items = self.stored[mission_type]
        script = self.script
        give_up, script.give_up_after = script.give_up_after, None
        recount, script.recount_after = script.recount_after, None
        refuse, script.refuse_after = script.refuse_after, None
        sent = 0
        in_sequence: int | None = None  # after a recount: the next seq it answers
        if script.late_nack:
            self._ack(mavlink.MAV_MISSION_INVALID_SEQUENCE, mission_type)
        self._conn.mav.mission_count_send(*self._gcs, len(items), mission_type)
        end = time.monotonic() + 3.0
        while time.monotonic() < end:
            msg = self._conn.recv_match(
                type=["MISSION_REQUEST_INT", "MISSION_ACK", "MISSION_COUNT"], blocking=True,
                timeout=0.1,
            )
            if msg is None:
                continue
            if msg.get_type() == "MISSION_COUNT":  # PX4: "IGN MISSION_COUNT: Busy"
                self.busy_refusals.append(msg.mission_type)
                self._ack(mavlink.MAV_MISSION_ERROR, mission_type)
                continue
            end = time.monotonic() + 3.0  # the transfer times out 3 s after it last heard
            if msg.get_type() == "MISSION_ACK":
                if msg.mission_type != mission_type:
                    continue
                if script.lost_final_acks:
                    script.lost_final_acks -= 1
                    continue
                self.acks_received.append((msg.type, msg.mission_type))
                return
            if sent == give_up:
                self.ignored_requests.append(msg.seq)
                return
            if (sent == refuse and msg.seq >= sent) or (
                    in_sequence is not None and msg.seq not in (in_sequence, in_sequence - 1)):
                self.refused_requests.append(msg.seq)
                self.refused_at.append(time.monotonic())
                if not script.refusal_lost:
                    self._ack(mavlink.MAV_MISSION_ERROR, mission_type)
                return
            if 0 <= msg.seq < len(items):
                if script.late_nack and sent == 0:
                    self._ack(mavlink.MAV_MISSION_INVALID_SEQUENCE, mission_type)
                sent += 1
                it = items[msg.seq]
                self._conn.mav.mission_item_int_send(
                    *self._gcs, it.seq, it.frame, it.command, it.current, it.autocontinue,
                    it.param1, it.param2, it.param3, it.param4, it.x, it.y, it.z, mission_type,
                )
                if in_sequence is not None:
                    in_sequence = max(in_sequence, msg.seq + 1)
                if sent == recount:
                    self._conn.mav.mission_count_send(*self._gcs, len(items), mission_type)
                    in_sequence = 0
